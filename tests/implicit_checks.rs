//! The linearization behind the implicit integrator (`Chain::linearize`, `factor`,
//! `solve_linear`) against finite differences of the full constrained dynamics, and the
//! Rosenbrock-W integrator against the explicit one on the chain.
//!
//! The Jacobian J the chain hands the integrator is recovered column by column from its solves
//! (W^-1 applied to unit vectors, inverted, J = (I - W) / beta) and compared with central
//! differences of `Chain::evaluate`: in vacuum J must be the full Jacobian; with drag, its
//! velocity columns must be (it leaves out only the drag's dependence on positions).

use nalgebra::{DMatrix, DVector};
use tether::bytes::{ByteReader, ByteWriter};
use tether::integrator::CHECK_EVERY;
use tether::integrator::rosenbrock::MAX_JACOBIAN_AGE;
use tether::params::{Parameters, SolverMethod};
use tether::physics::atmosphere::Atmosphere;
use tether::physics::chain::{Attachment, Chain, ChainProperties, Vector};
use tether::simulation::{Inputs, Simulation};

const G: f64 = 9.80665;

fn props(drag: bool) -> ChainProperties {
    ChainProperties {
        linear_density: 0.05,
        diameter: 0.02,
        cd_normal: if drag { 1.2 } else { 0.0 },
        cd_tangential: if drag { 0.05 } else { 0.0 },
        body_mass: 3.0,
        body_cd_area: if drag { 0.3 } else { 0.0 },
        gravity: G,
        atmosphere: Atmosphere::Isa,
    }
}

/// A curved, moving chain on its constraint manifold (link velocities normal to the links).
fn state<const D: usize>(chain: &Chain<D>, att: &Attachment<D>) -> Vec<f64> {
    let n = chain.links();
    let mut y = vec![0.0; 2 * D * n];
    let (mut r, mut v) = (att.position, att.velocity);
    for k in 0..n {
        let a = 0.5 + 0.3 * k as f64;
        let mut e = Vector::<D>::zeros();
        e[0] = a.sin();
        e[D - 1] = -a.cos();
        if D == 3 {
            e[1] = 0.3 * (1.3 * a).sin();
        }
        let e = e.normalize();
        let mut w = Vector::<D>::zeros();
        w[0] = 0.4 + 0.1 * k as f64;
        w[D - 1] = -0.2;
        if D == 3 {
            w[1] = 0.3;
        }
        let w = w - e * e.dot(&w); // keeps |r_k - r_(k-1)| constant
        r += e * chain.lengths()[k];
        v += w;
        y[D * k..D * k + D].copy_from_slice(r.as_slice());
        y[D * n + D * k..D * n + D * k + D].copy_from_slice(v.as_slice());
    }
    y
}

fn f<const D: usize>(
    chain: &mut Chain<D>,
    att: &Attachment<D>,
    wind: &Vector<D>,
    y: &[f64],
) -> Vec<f64> {
    let m = y.len() / 2;
    let mut out = vec![0.0; 2 * m];
    out[..m].copy_from_slice(&y[m..]);
    let (pos, vel) = y.split_at(m);
    chain.evaluate(att, wind, pos, vel, &mut out[m..]);
    out
}

/// (J recovered from the chain's solves, J by central differences), both dense.
fn jacobians<const D: usize>(n: usize, drag: bool, rate: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut chain = Chain::<D>::new(props(drag), vec![2.0; n]);
    chain.set_top(2.0, rate, 0.0);
    let mut att = Attachment::<D>::at_rest(Vector::<D>::zeros());
    att.position[D - 1] = 3000.0;
    att.velocity[0] = 0.7;
    att.acceleration[0] = -0.3;
    let mut wind = Vector::<D>::zeros();
    wind[0] = 6.0;
    let y = state(&chain, &att);
    let dim = y.len();
    let m = dim / 2;
    let f0 = f(&mut chain, &att, &wind, &y);
    chain.linearize(&att, &wind, &y[..m], &y[m..], &f0[m..]);
    let beta = 0.05;
    chain.factor(beta).expect("nonsingular");
    let mut w_inv = DMatrix::<f64>::zeros(dim, dim);
    for j in 0..dim {
        let mut x = vec![0.0; dim];
        x[j] = 1.0;
        let (pos, vel) = x.split_at_mut(m);
        chain.solve_linear(pos, vel);
        w_inv.set_column(j, &DVector::from_vec(x));
    }
    let w = w_inv.try_inverse().expect("invertible");
    let j_chain = (DMatrix::<f64>::identity(dim, dim) - w) / beta;
    let mut j_fd = DMatrix::<f64>::zeros(dim, dim);
    for j in 0..dim {
        let h = 1e-6 * if j < m { 1.0 } else { 0.1 };
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[j] += h;
        ym[j] -= h;
        let (fp, fm) = (
            f(&mut chain, &att, &wind, &yp),
            f(&mut chain, &att, &wind, &ym),
        );
        for i in 0..dim {
            j_fd[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    (j_chain, j_fd)
}

/// Largest difference over the given columns, each relative to its own largest entry (with a
/// floor of 1e-9 of the whole matrix's for columns that are all but zero).
fn worst(a: &DMatrix<f64>, b: &DMatrix<f64>, cols: std::ops::Range<usize>) -> f64 {
    let floor = 1e-9 * b.amax();
    cols.map(|j| (a.column(j) - b.column(j)).amax() / b.column(j).amax().max(floor))
        .fold(0.0, f64::max)
}

/// In vacuum the chain's J is the Jacobian of the constrained dynamics (tension coupling,
/// geometric stiffness, the |v_k - v_(k-1)|^2 terms), planar and spatial; during payout its
/// velocity columns also hold the thrust's damping (it leaves out only the thrust's turning
/// with link 1). Central differences with h = 1e-6 are good to a few 1e-7 relative here.
#[test]
fn vacuum_jacobian_is_exact() {
    let (a, b) = jacobians::<2>(5, false, 0.0);
    let e2 = worst(&a, &b, 0..a.ncols());
    let (a, b) = jacobians::<3>(4, false, 0.0);
    let e3 = worst(&a, &b, 0..a.ncols());
    let (a, b) = jacobians::<3>(4, false, 0.8);
    let m = a.ncols() / 2;
    let ep = worst(&a, &b, m..2 * m);
    println!(
        "vacuum J vs finite differences: planar {e2:.2e}, spatial {e3:.2e}, payout velocity columns {ep:.2e}"
    );
    assert!(e2 < 1e-6 && e3 < 1e-6 && ep < 1e-6, "{e2:e} {e3:e} {ep:e}");
}

/// With drag, the velocity columns of J are exact (drag damping of links and body).
#[test]
fn drag_velocity_columns_are_exact() {
    let (a, b) = jacobians::<3>(4, true, 0.0);
    let m = a.ncols() / 2;
    let ev = worst(&a, &b, m..2 * m);
    println!("drag: velocity columns {ev:.2e}");
    assert!(ev < 1e-6, "{ev:e}");
}

#[path = "../examples/common/circle.rs"]
mod circle;
use circle::circle;

/// The planar hover in 100 segments with the implicit integrator at `tol`, after `steps`
/// communication steps of 0.1 s.
fn hover_sim(tol: f64, steps: usize) -> Simulation {
    let params = Parameters {
        segments: 100,
        planar: true,
        tolerance: tol,
        method: SolverMethod::Implicit,
        ..Default::default()
    };
    let mut sim = Simulation::new(params, circle(0.0).0, 0.0).unwrap();
    for k in 0..steps {
        let (inputs, rates) = circle(k as f64 * 0.1);
        sim.set_inputs(inputs);
        sim.step_with(0.1, &rates).unwrap();
    }
    sim
}

/// The paper's planar hover (airship on a 5 m circle, 40 s period, at 3000 m; 0.1 s
/// communication steps with exact jerk and snap) for `stop` seconds: body positions at each
/// communication point and the work done.
fn hover(
    n: i32,
    method: SolverMethod,
    tol: f64,
    stop: f64,
) -> (Vec<nalgebra::Vector3<f64>>, tether::integrator::Stats) {
    let params = Parameters {
        segments: n,
        planar: true,
        tolerance: tol,
        method,
        ..Default::default()
    };
    let mut sim = Simulation::new(params, circle(0.0).0, 0.0).unwrap();
    let steps = (stop / 0.1).round() as usize;
    let mut body = Vec::new();
    for k in 0..steps {
        let (inputs, rates) = circle(k as f64 * 0.1);
        sim.set_inputs(inputs);
        sim.step_with(0.1, &rates).unwrap();
        body.push(sim.outputs().body_position);
    }
    (body, sim.stats())
}

/// The steps whose top-force error is checked in `steps` steps of a scene whose force error
/// stays far below the tolerance: the first, then one in every `CHECK_EVERY`.
fn force_checks(steps: u64) -> u64 {
    1 + (steps - 1) / CHECK_EVERY
}

fn max_difference(a: &[nalgebra::Vector3<f64>], b: &[nalgebra::Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

/// Against the explicit integrator at tolerance 1e-10 (which resolves every mode), the
/// Rosenbrock-W integrator at the default tolerance 1e-6 follows the body to 1e-4 m over 60 s,
/// with one internal step per 0.1 s communication step whatever the segment count: exactly
/// 4 evaluations each (three stages, and one at the end, which the outputs use and the next
/// step starts from: the master's inputs continue the motion to 2e-9 m/s, within a thousandth
/// of the velocity tolerance), plus one at the start of each of the steps that linearize
/// afresh (one in 20), and two for each check of the top force's error (the first step's and
/// one in every `CHECK_EVERY`: the hover's force error stays far below its tolerance), none
/// rejected. The explicit integrator needs a step below
/// 0.9 / omega_max, i.e. evaluations in proportion to n.
#[test]
fn implicit_hover_matches_explicit_reference_at_n_independent_cost() {
    let mut explicit_work = Vec::new();
    for n in [25, 100] {
        let (reference, explicit) = hover(n, SolverMethod::Explicit, 1e-10, 60.0);
        explicit_work.push(explicit.evaluations);
        let (body, implicit) = hover(n, SolverMethod::Implicit, 1e-6, 60.0);
        let err = max_difference(&body, &reference);
        println!(
            "n {n}: implicit {implicit:?}, explicit {explicit:?}, body difference {err:.2e} m"
        );
        assert!(err < 1e-4, "n {n}: {err:e}");
        assert_eq!(implicit.rejected, 0);
        assert_eq!(implicit.accepted, 600);
        // One linearization serves MAX_JACOBIAN_AGE = 20 steps (issue 13).
        assert_eq!(implicit.linearizations, 600 / MAX_JACOBIAN_AGE);
        assert_eq!(
            implicit.evaluations,
            4 * 600 + implicit.linearizations + 2 * force_checks(600)
        );
    }
    // 4x the segments: about 4x the explicit work (its step bound scales as 1/n).
    assert!(explicit_work[1] > 3 * explicit_work[0], "{explicit_work:?}");
}

/// `auto` takes the explicit integrator where its stability bound allows a whole
/// communication step (5 heavy 110 m segments: omega_max ~ 3.5 rad/s) and the implicit one
/// where it does not (100 segments: ~70 rad/s), and gives the same trajectory as the
/// integrator it picked.
#[test]
fn auto_picks_by_the_stability_bound() {
    let (a, sa) = hover(5, SolverMethod::Auto, 1e-6, 20.0);
    let (e, se) = hover(5, SolverMethod::Explicit, 1e-6, 20.0);
    assert_eq!(a, e);
    assert_eq!(sa, se);
    for tol in [1e-6, 1e-7] {
        let (a, sa) = hover(100, SolverMethod::Auto, tol, 60.0);
        let (i, si) = hover(100, SolverMethod::Implicit, tol, 60.0);
        assert_eq!(a, i, "tol {tol}");
        assert_eq!(sa, si, "tol {tol}");
    }
}

/// Issue 13: the linearization an implicit step keeps for later points is part of the FMU
/// state. A simulation serialized while it holds a linearization from earlier points and
/// read back continues bit for bit as the original does (over the next relinearization too); one that
/// took a fresh linearization instead would differ at the tolerance's scale, not round-off.
#[test]
fn issue_13_held_linearization_travels_with_the_state() {
    use nalgebra::Vector3;
    let params = Parameters {
        segments: 40,
        method: SolverMethod::Implicit,
        ..Default::default()
    };
    let at = |t: f64| Inputs {
        position: Vector3::new(5.0 * (0.2 * t).sin(), 2.0 * t, 3000.0),
        velocity: Vector3::new((0.2 * t).cos(), 2.0, 0.0),
        wind: Vector3::new(4.0, 1.0, 0.0),
        ..Default::default()
    };
    let mut sim = Simulation::new(params, at(0.0), 0.0).unwrap();
    for k in 0..(MAX_JACOBIAN_AGE + 7) {
        sim.set_inputs(at(k as f64 * 0.1));
        sim.step(0.1).unwrap();
    }
    // Linearizations were kept for later points (a rejected step takes a fresh one).
    let st = sim.stats();
    assert!(2 * st.linearizations < st.accepted, "{st:?}");
    let mut w = ByteWriter::default();
    sim.encode(&mut w);
    let mut r = ByteReader::new(&w.bytes);
    let mut copy = Simulation::decode(&mut r).expect("decodes");
    r.finish().unwrap();
    for k in (MAX_JACOBIAN_AGE + 7)..(2 * MAX_JACOBIAN_AGE + 10) {
        for s in [&mut sim, &mut copy] {
            s.set_inputs(at(k as f64 * 0.1));
            s.step(0.1).unwrap();
        }
        let (a, b) = (sim.outputs(), copy.outputs());
        assert_eq!(a, b, "step {k}: the decoded simulation diverged");
        assert_eq!(sim.node_positions(), copy.node_positions(), "step {k}");
    }
    assert_eq!(sim.stats(), copy.stats());
}

/// Issue 13: where the master's inputs continue the FMU's own motion (the hover's exact
/// jerk and snap at tolerance 1e-3), each step starts from the evaluation the last one ended
/// with: ROS2 then costs exactly two evaluations per step (its second stage and the end),
/// plus a fresh start wherever the linearization is renewed (every 20 steps) and two per
/// check of the top force (see `force_checks`), and the body
/// follows the explicit reference as closely as with fresh starts (1.5e-3 m measured; the
/// bound is the tolerance times the 550 m tether, over 60 s). A state read back mid-run
/// continues bit for bit, so the held end evaluation travels with it.
#[test]
fn issue_13_end_evaluation_starts_the_next_step() {
    let (reference, _) = hover(100, SolverMethod::Explicit, 1e-10, 60.0);
    let (body, stats) = hover(100, SolverMethod::Implicit, 1e-3, 60.0);
    assert_eq!(stats.rejected, 0);
    assert_eq!(stats.accepted, 600);
    assert_eq!(stats.linearizations, 600 / MAX_JACOBIAN_AGE);
    assert_eq!(
        stats.evaluations,
        2 * 600 + stats.linearizations + 2 * force_checks(600)
    );
    let err = max_difference(&body, &reference);
    assert!(err < 1e-3 * 550.0, "{err:e}");

    let first = hover_sim(1e-3, 137);
    let mut w = ByteWriter::default();
    first.encode(&mut w);
    let mut r = ByteReader::new(&w.bytes);
    let decoded = Simulation::decode(&mut r).expect("decodes");
    r.finish().unwrap();
    let mut runs = [first, decoded];
    for k in 137..260 {
        let (inputs, rates) = circle(k as f64 * 0.1);
        for s in runs.iter_mut() {
            s.set_inputs(inputs);
            s.step_with(0.1, &rates).unwrap();
        }
        assert_eq!(runs[0].outputs(), runs[1].outputs(), "step {k}");
    }
    assert_eq!(runs[0].stats(), runs[1].stats());
}
