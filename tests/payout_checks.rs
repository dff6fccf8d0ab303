//! Payout and reel-in (the seed's variable first segment, `spec/model.md`, "Payout"): the O(n)
//! solver against the dense Kane reference with l'_1 and l''_1, the split and merge re-meshing
//! of the first link, the constant-speed payout check, the deployed length as the integral of
//! the winch rate, the winch limits and their warnings, extreme rates, and FMU state
//! save/restore across re-meshing events.
//!
//! Run with `cargo test --release --test payout_checks -- --nocapture` to see the measured
//! numbers.

use nalgebra::{DMatrix, Vector2, Vector3};
use tether::bytes::{ByteReader, ByteWriter};
use tether::params::{InitMode, Parameters};
use tether::payout::{MERGE_BELOW, SPLIT_ABOVE};
use tether::physics::atmosphere::Atmosphere;
use tether::physics::chain::{Attachment, Chain, ChainProperties, Vector, node};
use tether::physics::kane::PlanarKane;
use tether::simulation::{Inputs, Outputs, Simulation};

const G: f64 = 9.80665;
const EPS: f64 = f64::EPSILON;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// SplitMix64: deterministic, so every run checks the same states.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    /// Either sign, magnitude uniform in [lo, hi).
    fn signed(&mut self, lo: f64, hi: f64) -> f64 {
        let m = self.range(lo, hi);
        if self.next_u64() & 1 == 0 { m } else { -m }
    }
    fn vector<const D: usize>(&mut self, scale: f64) -> Vector<D> {
        Vector::<D>::from_fn(|_, _| self.range(-scale, scale))
    }
    fn unit<const D: usize>(&mut self) -> Vector<D> {
        loop {
            let v = self.vector::<D>(1.0);
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

/// Tether and body with strong air loads, so that drag is a sizeable part of every node force.
fn draggy(linear_density: f64, body_mass: f64, atmosphere: Atmosphere) -> ChainProperties {
    ChainProperties {
        linear_density,
        diameter: 0.02,
        cd_normal: 1.2,
        cd_tangential: 0.05,
        body_mass,
        body_cd_area: 0.3,
        gravity: G,
        atmosphere,
    }
}

/// A state on the constraint manifold of `chain` (whose first link has rate
/// `chain.top_rate()`) with link directions `dirs`: velocities
/// v_k = v_{k-1} + l'_k e_k + w_k with w_k a random vector normal to e_k, of size up to `speed`.
fn state_along<const D: usize>(
    rng: &mut Rng,
    chain: &Chain<D>,
    att: &Attachment<D>,
    dirs: &[Vector<D>],
    speed: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = chain.links();
    let mut pos = vec![0.0; D * n];
    let mut vel = vec![0.0; D * n];
    let (mut r, mut v) = (att.position, att.velocity);
    for k in 0..n {
        let e = dirs[k];
        let w = rng.vector::<D>(speed);
        let w = w - e * e.dot(&w);
        let rate = if k == 0 { chain.top_rate() } else { 0.0 };
        r += e * chain.lengths()[k];
        v += e * rate + w;
        pos[D * k..D * k + D].copy_from_slice(r.as_slice());
        vel[D * k..D * k + D].copy_from_slice(v.as_slice());
    }
    (pos, vel)
}

/// A random state on the constraint manifold with random link directions.
fn random_state<const D: usize>(
    rng: &mut Rng,
    chain: &Chain<D>,
    att: &Attachment<D>,
    speed: f64,
) -> (Vec<f64>, Vec<f64>) {
    let dirs: Vec<Vector<D>> = (0..chain.links()).map(|_| rng.unit::<D>()).collect();
    state_along(rng, chain, att, &dirs, speed)
}

/// Largest residuals of the position constraints |r_k - r_{k-1}| = l_k (m) and of the velocity
/// constraints e_k . (v_k - v_{k-1}) = l'_k (m/s; l'_1 = `chain.top_rate()`, others 0).
fn constraint_residuals<const D: usize>(
    chain: &Chain<D>,
    att: &Attachment<D>,
    pos: &[f64],
    vel: &[f64],
) -> (f64, f64) {
    let (mut rp, mut vp) = (att.position, att.velocity);
    let (mut worst_p, mut worst_v): (f64, f64) = (0.0, 0.0);
    for k in 0..chain.links() {
        let (r, v) = (node::<D>(pos, k), node::<D>(vel, k));
        let d = r - rp;
        let rate = if k == 0 { chain.top_rate() } else { 0.0 };
        worst_p = worst_p.max((d.norm() - chain.lengths()[k]).abs());
        worst_v = worst_v.max((d.normalize().dot(&(v - vp)) - rate).abs());
        rp = r;
        vp = v;
    }
    (worst_p, worst_v)
}

/// Largest coordinate magnitude among the attachment and the nodes, m (the scale of the
/// rounding of positions).
fn coordinate_scale<const D: usize>(att: &Attachment<D>, pos: &[f64]) -> f64 {
    pos.iter().fold(att.position.amax(), |a, x| a.max(x.abs()))
}

/// The seed paper's tether and body without any air load.
fn vacuum() -> Parameters {
    Parameters {
        cd_normal: 0.0,
        cd_tangential: 0.0,
        body_cd_area: 0.0,
        ..Parameters::default()
    }
}

fn inputs(position: Vector3<f64>, velocity: Vector3<f64>, wind: Vector3<f64>, rate: f64) -> Inputs {
    Inputs {
        position,
        velocity,
        acceleration: Vector3::zeros(),
        wind,
        winch_rate: rate,
    }
}

/// Steps `sim` by `h` at winch rate `rate`, the attachment moving at constant velocity
/// (its position input advanced exactly so that inputs stay consistent with the motion).
fn step_at(sim: &mut Simulation, rate: f64, h: f64) {
    let mut i = *sim.inputs();
    i.winch_rate = rate;
    sim.set_inputs(i);
    sim.step(h)
        .unwrap_or_else(|e| panic!("step at t = {} failed: {e}", sim.time()));
    i.position += i.velocity * h;
    sim.set_inputs(i);
}

fn all_finite(o: &Outputs) -> bool {
    o.body_position.iter().all(|x| x.is_finite())
        && o.body_velocity.iter().all(|x| x.is_finite())
        && o.top_force.iter().all(|x| x.is_finite())
        && o.top_tension.is_finite()
        && o.length.is_finite()
        && o.min_tension.is_finite()
}

/// Every output as raw bits, for bit-identity comparisons.
fn bits(o: &Outputs) -> Vec<u64> {
    let mut v: Vec<f64> = Vec::new();
    v.extend(o.body_position.iter());
    v.extend(o.body_velocity.iter());
    v.extend(o.top_force.iter());
    v.extend([o.top_tension, o.length, o.min_tension]);
    v.iter().map(|x| x.to_bits()).collect()
}

fn is_limit_notice(m: &str) -> bool {
    m.contains("winch stopped")
}

fn is_slack_notice(m: &str) -> bool {
    m.contains("min_tension") && m.contains("pushing")
}

// ---------------------------------------------------------------------------------------------
// 1. Dense Kane vs the O(n) solver with payout and reel-in
// ---------------------------------------------------------------------------------------------

/// With l'_1 != 0 and l''_1 != 0 (both signs) and drag on, the O(n) solver reproduces the
/// dense Kane theta'' and tensions, the momentum flux of paid-out material on node 1 being the
/// spec's (mu l'_1/2)(v_exit - v_1) while paying out and nothing while reeling in.
#[test]
fn kane_matches_fast_solver_with_variable_first_link() {
    let mut rng = Rng(0x9a70_0001);
    let (mut worst_acc, mut worst_t, mut worst_flux, mut worst_cond): (f64, f64, f64, f64) =
        (0.0, 0.0, 0.0, 0.0);
    let mut worst_ratio: f64 = 0.0;
    let (mut paying, mut reeling) = (0, 0);
    for case in 0..300usize {
        let n = 1 + case % 10;
        let nominal = rng.range(0.5, 6.0);
        let mut lengths: Vec<f64> = vec![nominal; n];
        // The first link anywhere in (and a little beyond) the re-meshing band.
        lengths[0] = nominal * rng.range(0.8 * MERGE_BELOW, 1.1 * SPLIT_ABOVE);
        let atmosphere = if case % 2 == 0 {
            Atmosphere::Isa
        } else {
            Atmosphere::Constant(rng.range(0.5, 1.3))
        };
        let mu = rng.range(0.005, 0.5);
        let props = draggy(mu, rng.range(0.0, 20.0), atmosphere);
        let rate = rng.signed(0.2, 8.0);
        let accel = rng.signed(0.1, 3.0);
        if rate > 0.0 {
            paying += 1;
        } else {
            reeling += 1;
        }
        let mut chain = Chain::<2>::new(props, lengths.clone());
        chain.set_top(lengths[0], rate, accel);
        let mut length_dot = vec![0.0; n];
        let mut length_ddot = vec![0.0; n];
        length_dot[0] = rate;
        length_ddot[0] = accel;
        let spread = [1e-3, 0.5, std::f64::consts::PI][case % 3];
        let omega = (G / nominal).sqrt();
        let kane = PlanarKane {
            theta: (0..n).map(|_| rng.range(-spread, spread)).collect(),
            theta_dot: (0..n)
                .map(|_| rng.range(-2.0, 2.0) * omega * spread.min(1.0))
                .collect(),
            length: lengths.clone(),
            length_dot,
            length_ddot,
            mass: chain.masses()[1..].to_vec(),
        };
        let att = Attachment {
            position: Vector2::new(rng.range(-100.0, 100.0), rng.range(100.0, 3000.0)),
            velocity: rng.vector::<2>(20.0),
            acceleration: rng.vector::<2>(3.0),
        };
        let wind = rng.vector::<2>(15.0);
        let (p, v) = kane.nodes(att.position, att.velocity);
        let pos: Vec<f64> = p.iter().flat_map(|r| [r.x, r.y]).collect();
        let vel: Vec<f64> = v.iter().flat_map(|r| [r.x, r.y]).collect();
        let mut acc = vec![0.0; 2 * n];
        chain.evaluate(&att, &wind, &pos, &vel, &mut acc);
        let forces: Vec<Vector2<f64>> = chain.forces()[1..].to_vec();

        // The flux force, independently: the same state with l'_1 = 0 has the same masses,
        // gravity and drag; the difference must be (mu l'/2)(v_exit - v_1) on node 1 while
        // paying out (v_exit = v_0 + l'_1 e_1) and nothing anywhere else, or while reeling in.
        let mut still = chain.clone();
        still.set_top(lengths[0], 0.0, 0.0);
        let mut acc0 = vec![0.0; 2 * n];
        still.evaluate(&att, &wind, &pos, &vel, &mut acc0);
        let v_exit = att.velocity + kane.e(0) * rate;
        let flux = if rate > 0.0 {
            (v_exit - v[0]) * (0.5 * mu * rate)
        } else {
            Vector2::zeros()
        };
        // v_exit - v_1 = -l_1 theta'_1 u_1: the thrust is transverse to the top link.
        let flux_analytic = if rate > 0.0 {
            -kane.u(0) * (0.5 * mu * rate * lengths[0] * kane.theta_dot[0])
        } else {
            Vector2::zeros()
        };
        let f_scale = forces.iter().fold(0.0f64, |a, f| a.max(f.norm()));
        let flux_err = (chain.forces()[1] - still.forces()[1] - flux)
            .norm()
            .max((flux - flux_analytic).norm());
        // Round-off: of the forces (f_scale), and of the flux (mu |l'|/2)(v_exit - v_1), a
        // difference of velocities of size |v_0| + |l'| + |v_1| with e_1 recovered from node
        // coordinates of size x (relative error x eps / l_1).
        let x = att.position.amax() + lengths.iter().sum::<f64>();
        let flux_scale = 0.5 * mu * rate.abs() * (att.velocity.norm() + rate.abs() + v[0].norm());
        let flux_bound = 8.0 * EPS * (f_scale + flux_scale * (1.0 + x / lengths[0]));
        assert!(
            flux_err <= flux_bound,
            "case {case}: flux force off by {flux_err:e} N (bound {flux_bound:e} N)"
        );
        for i in (0..=n).filter(|&i| i != 1) {
            assert_eq!(
                chain.forces()[i],
                still.forces()[i],
                "case {case}: l'_1 changed the force on node {i}"
            );
        }
        worst_flux = worst_flux.max(flux_err / (f_scale + flux_scale));

        // Dense Kane theta'' with the same external forces F_1..F_n (flux included).
        let dense = kane.theta_ddot(&forces, att.acceleration);
        let mut a_prev = att.acceleration;
        let (mut err_acc, mut scale_acc, mut err_len): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let a = node::<2>(&acc, k);
            let da = a - a_prev;
            // a_k - a_{k-1} = (l''_k - l_k theta'_k^2) e_k + (l_k theta''_k + 2 l'_k theta'_k) u_k.
            let fast =
                (kane.u(k).dot(&da) - 2.0 * kane.length_dot[k] * kane.theta_dot[k]) / lengths[k];
            let along = kane.length_ddot[k] - lengths[k] * kane.theta_dot[k].powi(2);
            err_len = err_len.max((kane.e(k).dot(&da) - along).abs());
            err_acc = err_acc.max((fast - dense[k]).abs());
            scale_acc = scale_acc.max(dense[k].abs());
            a_prev = a;
        }
        let l_min = lengths.iter().copied().fold(f64::INFINITY, f64::min);
        let scale_acc = scale_acc.max(G / l_min);

        // Dense tensions: T_k = e_k . sum_{i>=k} (F_i - m_i a_i), a_i from theta''.
        let mut a = att.acceleration;
        let mut a_dense = Vec::with_capacity(n);
        for j in 0..n {
            let (l, ld, ldd, w) = (
                lengths[j],
                kane.length_dot[j],
                kane.length_ddot[j],
                kane.theta_dot[j],
            );
            a += kane.e(j) * (ldd - l * w * w) + kane.u(j) * (l * dense[j] + 2.0 * ld * w);
            a_dense.push(a);
        }
        let mut below = Vector2::zeros();
        let (mut err_t, mut scale_t): (f64, f64) = (0.0, 0.0);
        for k in (0..n).rev() {
            below += forces[k] - a_dense[k] * kane.mass[k];
            let t_dense = kane.e(k).dot(&below);
            err_t = err_t.max((chain.tensions()[k] - t_dense).abs());
            scale_t = scale_t.max(t_dense.abs()).max(forces[k].norm());
        }

        let s: Vec<f64> = (0..n).map(|k| kane.mass[k..].iter().sum()).collect();
        let m = DMatrix::from_fn(n, n, |j, k| {
            s[j.max(k)] * lengths[j] * lengths[k] * (kane.theta[j] - kane.theta[k]).cos()
        });
        let sv = m.singular_values();
        let cond = sv.max() / sv.min();
        // Both sides solve one well-posed linear problem in different coordinates. The dense
        // LU's relative error is bounded by about cond(M) times its backward error (a few n
        // eps); the Thomas solve adds O(n eps). Allow 8 n cond(M) eps, floored at 1e-13
        // (rounding of the right-hand side terms, which can cancel).
        let bound = (8.0 * n as f64 * cond * EPS).max(1e-13);
        let (rel_acc, rel_t) = (err_acc / scale_acc, err_t / scale_t);
        let rel_len = err_len / (scale_acc * l_min);
        assert!(
            rel_acc < bound,
            "case {case} (n = {n}, l'_1 = {rate}, l''_1 = {accel}): theta'' rel error {rel_acc:e} \
             > {bound:e} (cond {cond:e})"
        );
        assert!(
            rel_t < bound,
            "case {case} (n = {n}, l'_1 = {rate}, l''_1 = {accel}): tension rel error {rel_t:e} \
             > {bound:e} (cond {cond:e})"
        );
        // The constraint e_k . (a_k - a_{k-1}) = l''_k - l_k theta'_k^2 (with l''_1 on link 1).
        assert!(
            rel_len < bound,
            "case {case}: length-acceleration constraint off by {rel_len:e}"
        );
        worst_acc = worst_acc.max(rel_acc);
        worst_t = worst_t.max(rel_t);
        worst_cond = worst_cond.max(cond);
        worst_ratio = worst_ratio.max(rel_acc.max(rel_t) / (cond * EPS));
    }
    assert!(paying > 100 && reeling > 100);
    println!(
        "Kane vs O(n) with l'_1, l''_1 != 0, drag on, 300 states ({paying} paying out): theta'' rel \
         err {worst_acc:.2e}, tension rel err {worst_t:.2e}, worst cond(M) {worst_cond:.1e}, \
         worst err/(cond eps) {worst_ratio:.2e}, flux force rel err {worst_flux:.1e}"
    );
}

// ---------------------------------------------------------------------------------------------
// 2. Split
// ---------------------------------------------------------------------------------------------

fn check_split<const D: usize>(rng: &mut Rng) -> (f64, f64, f64) {
    let (mut worst_mom, mut worst_p, mut worst_v): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for case in 0..200usize {
        let n = 1 + case % 8;
        let nominal = rng.range(0.5, 8.0);
        let mut lengths = vec![nominal; n];
        // Half the cases as Simulation splits (l_1 at the band edge, `top` = l_1 - nominal),
        // half anywhere along the link.
        let (l1, top) = if case % 2 == 0 {
            let l1 = SPLIT_ABOVE * nominal;
            (l1, l1 - nominal)
        } else {
            let l1 = nominal * rng.range(0.5, 2.0);
            (l1, l1 * rng.range(0.05, 0.95))
        };
        lengths[0] = l1;
        let props = draggy(rng.range(0.002, 0.5), rng.range(0.0, 20.0), Atmosphere::Isa);
        let mut chain = Chain::<D>::new(props, lengths.clone());
        let rate = rng.range(0.1, 15.0);
        chain.set_top(l1, rate, 0.0);
        // At altitude (coordinates up to 3 km) and, for sharper round-off bounds, near the
        // origin.
        let mut position = rng.vector::<D>(200.0);
        position[D - 1] = rng.range(100.0, 3000.0);
        if case % 4 >= 2 {
            position = rng.vector::<D>(1.0);
        }
        let att = Attachment {
            position,
            velocity: rng.vector::<D>(20.0),
            acceleration: rng.vector::<D>(2.0),
        };
        let speed = rng.range(0.0, 10.0);
        let (pos, vel) = random_state(rng, &chain, &att, speed);
        let (pre_p, pre_v) = constraint_residuals(&chain, &att, &pos, &vel);
        let p_before = chain.momentum_with_top(&att, &pos, &vel);
        let mass_before: f64 = chain.masses().iter().sum();
        let length_before = chain.total_length();
        let r1 = node::<D>(&pos, 0);

        let (new_pos, new_vel) = chain.split_top(top, &att, &pos, &vel);

        // Geometry: the old nodes are untouched (bit for bit), in position and velocity.
        assert_eq!(chain.links(), n + 1);
        assert_eq!(
            &new_pos[D..],
            &pos[..],
            "case {case}: old node positions moved"
        );
        assert_eq!(
            &new_vel[D..],
            &vel[..],
            "case {case}: old node velocities changed"
        );
        // The new node lies on the old link line, at distance `top` from the attachment.
        let x = coordinate_scale(&att, &pos);
        let e = (r1 - att.position).normalize();
        let d = node::<D>(&new_pos, 0) - att.position;
        let off_line = (d - e * e.dot(&d)).norm();
        let along = e.dot(&d);
        // Rounding of coordinates of magnitude x: a few x eps.
        assert!(
            off_line <= 8.0 * x * EPS,
            "case {case}: new node {off_line:e} m off the old link line"
        );
        assert!(
            (along - top).abs() <= 8.0 * x * EPS,
            "case {case}: new node at {along} m along the link, not {top} m"
        );
        // Lengths: [top, l_1 - top, l_2, ...], their sum unchanged up to the rounding of
        // l_1 - top and of the re-ordered sum (a few ulps of the total).
        assert_eq!(chain.lengths()[0], top);
        assert_eq!(chain.lengths()[1], l1 - top);
        assert_eq!(&chain.lengths()[2..], &lengths[1..]);
        let dl = (chain.total_length() - length_before).abs();
        assert!(
            dl <= 4.0 * EPS * length_before,
            "case {case}: deployed length changed by {dl:e} m"
        );
        let dm = (chain.masses().iter().sum::<f64>() - mass_before).abs();
        assert!(
            dm <= 4.0 * (n as f64 + 2.0) * EPS * mass_before,
            "case {case}: mass changed by {dm:e}"
        );
        assert_eq!(
            chain.top_rate(),
            rate,
            "the split must keep the payout rate"
        );
        // Momentum (node 0's half link moving with the exit velocity included) is conserved
        // algebraically. Its rounding: a few eps of sum m_i |v_i|, plus that of the exit
        // velocity's unit vector, which momentum_with_top recovers from node coordinates of
        // size x, before over l_1 and after over the new top link (x eps / l_min).
        let p_after = chain.momentum_with_top(&att, &new_pos, &new_vel);
        let l_min = chain
            .lengths()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let p_scale: f64 = chain.masses()[0] * (att.velocity.norm() + rate)
            + (0..=n)
                .map(|k| chain.masses()[k + 1] * node::<D>(&new_vel, k).norm())
                .sum::<f64>();
        let dp = (p_after - p_before).norm() / p_scale;
        let dp_bound = 16.0 * (n as f64 + 2.0) * EPS * (1.0 + x / l_min);
        assert!(
            dp <= dp_bound,
            "case {case}: momentum changed by {dp:e} relative (bound {dp_bound:e})"
        );
        worst_mom = worst_mom.max(dp / (EPS * (1.0 + x / l_min)));
        // The new state satisfies both constraints: link 1 (length `top`) grows at l'_1, link 2
        // (length l_1 - top) is rigid. Positions round at x eps, so a length is off by up to a
        // few x eps; a velocity residual by a few eps times the velocities involved over the
        // link (the unit vector's rounding x eps / l times the speed).
        let (post_p, post_v) = constraint_residuals(&chain, &att, &new_pos, &new_vel);
        let v_scale = new_vel
            .iter()
            .fold(att.velocity.amax() + rate, |a, v| a.max(v.abs()));
        let p_bound = 16.0 * x * EPS + pre_p;
        let v_bound = 16.0 * v_scale * (x / l_min) * EPS + pre_v;
        assert!(
            post_p <= p_bound,
            "case {case}: length residual {post_p:e} m after split (before {pre_p:e})"
        );
        assert!(
            post_v <= v_bound,
            "case {case}: length-rate residual {post_v:e} m/s after split (before {pre_v:e})"
        );
        worst_p = worst_p.max(post_p / (x * EPS));
        worst_v = worst_v.max(post_v / (v_scale * (x / l_min) * EPS));
        // And the projection has (next to) nothing left to do.
        let (mut pp, mut vv) = (new_pos.clone(), new_vel.clone());
        let first_error = chain.project(&att, &mut pp, &mut vv);
        assert!(
            first_error <= 32.0 * x * EPS / l_min,
            "case {case}: projection found a relative length error {first_error:e} after split"
        );
        let moved = pp
            .iter()
            .zip(&new_pos)
            .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        assert!(
            moved <= 32.0 * x * EPS,
            "case {case}: projection moved a node by {moved:e} m"
        );
    }
    (worst_mom, worst_p, worst_v)
}

/// split_top keeps the geometry and the deployed length, conserves momentum_with_top, and
/// leaves a state on the new constraint manifold (position and velocity), in 2-D and 3-D.
#[test]
fn split_keeps_geometry_length_momentum_and_constraints() {
    let mut rng = Rng(0x9a70_0002);
    let (m2, p2, v2) = check_split::<2>(&mut rng);
    let (m3, p3, v3) = check_split::<3>(&mut rng);
    println!(
        "split: momentum change up to {:.1} (planar) {:.1} (spatial) eps (1 + x/l_min); length residual up to \
         {:.1} x eps, rate residual up to {:.1} (x eps v / l)",
        m2,
        m3,
        p2.max(p3),
        v2.max(v3)
    );
}

// ---------------------------------------------------------------------------------------------
// 3. Merge
// ---------------------------------------------------------------------------------------------

/// Returns the worst relative momentum change across merge + projection, the worst relative
/// momentum change of the free nodes normal to link 1 across the projection alone, and the
/// largest relative node displacement by the projection.
fn check_merge<const D: usize>(
    rng: &mut Rng,
    needed_more: &mut usize,
    worst_one_call: &mut f64,
) -> ([f64; 3], f64, f64) {
    let (mut worst_dp, mut worst_normal, mut worst_moved) = ([0.0f64; 3], 0.0f64, 0.0f64);
    for case in 0..200usize {
        let n = 2 + case % 8;
        let nominal = rng.range(0.5, 8.0);
        let mut lengths: Vec<f64> = (0..n).map(|_| nominal * rng.range(0.9, 1.1)).collect();
        lengths[0] = if case % 2 == 0 {
            MERGE_BELOW * nominal
        } else {
            nominal * rng.range(0.1, 1.5)
        };
        let props = draggy(rng.range(0.002, 0.5), rng.range(0.0, 20.0), Atmosphere::Isa);
        let mut chain = Chain::<D>::new(props, lengths.clone());
        let rate = -rng.range(0.1, 15.0);
        chain.set_top(lengths[0], rate, 0.0);
        let mut position = rng.vector::<D>(200.0);
        position[D - 1] = rng.range(100.0, 3000.0);
        let att = Attachment {
            position,
            velocity: rng.vector::<D>(20.0),
            acceleration: rng.vector::<D>(2.0),
        };
        // Three families: near-straight (the usual case, the top links of a tensioned
        // tether), kinked (links 1 and 2 up to 90 degrees apart, the rest anywhere), and
        // folded (every direction random: node 2 may lie close to the attachment, so the merged
        // link is far from its length).
        let speed = rng.range(0.0, 10.0);
        let family = case % 3;
        let dirs: Vec<Vector<D>> = match family {
            0 => {
                let e0 = rng.unit::<D>();
                (0..n)
                    .map(|_| (e0 + rng.vector::<D>(0.05)).normalize())
                    .collect()
            }
            1 => {
                let e0 = rng.unit::<D>();
                let mut d: Vec<Vector<D>> = (0..n).map(|_| rng.unit::<D>()).collect();
                d[0] = e0;
                while d[1].dot(&e0) < 0.0 {
                    d[1] = rng.unit::<D>();
                }
                d
            }
            _ => (0..n).map(|_| rng.unit::<D>()).collect(),
        };
        let (pos, vel) = state_along(rng, &chain, &att, &dirs, speed);
        let p_before = chain.momentum_with_top(&att, &pos, &vel);
        let mass_before: f64 = chain.masses().iter().sum();
        let length_before = chain.total_length();
        let (mut new_pos, mut new_vel) = chain.merge_top(&pos, &vel);
        assert_eq!(chain.links(), n - 1);
        // Exactly: the sum of the merged lengths is the first partial sum of the old ones.
        assert_eq!(
            chain.total_length().to_bits(),
            length_before.to_bits(),
            "case {case}: merge changed the deployed length"
        );
        assert_eq!(chain.lengths()[0], lengths[0] + lengths[1]);
        assert_eq!(&chain.lengths()[1..], &lengths[2..]);
        assert_eq!(chain.top_rate(), rate);
        let dm = (chain.masses().iter().sum::<f64>() - mass_before).abs();
        assert!(
            dm <= 4.0 * (n as f64 + 2.0) * EPS * mass_before,
            "case {case}: mass changed by {dm:e}"
        );
        let (merged_p, merged_v) = (new_pos.clone(), new_vel.clone());
        let p_merged = chain.momentum(&new_vel);
        // Simulation projects once after a merge. A folded top can need a second call (one
        // call is 8 Newton iterations); count those, and allow them only for that family.
        let mut calls = 1;
        chain.project(&att, &mut new_pos, &mut new_vel);
        while family == 2 && calls < 4 && chain.length_error(&att, &new_pos) > 1e-12 {
            let left = chain.length_error(&att, &new_pos);
            *worst_one_call = worst_one_call.max(left);
            chain.project(&att, &mut new_pos, &mut new_vel);
            calls += 1;
        }
        if calls > 1 {
            *needed_more += 1;
        }
        let x = coordinate_scale(&att, &new_pos);
        let l_min = chain
            .lengths()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let (res_p, res_v) = constraint_residuals(&chain, &att, &new_pos, &new_vel);
        let v_scale = new_vel
            .iter()
            .fold(att.velocity.amax() + rate.abs(), |a, v| a.max(v.abs()));
        // After the projection (Newton to 1e-15 relative in the squared lengths, then rounding
        // of coordinates of size x): a few x eps in length, and in rate a few eps times the
        // speeds over the link.
        assert!(
            res_p <= 16.0 * x * EPS,
            "case {case}: length residual {res_p:e} m after merge + projection"
        );
        assert!(
            res_v <= 16.0 * v_scale * (x / l_min) * EPS,
            "case {case}: length-rate residual {res_v:e} m/s after merge + projection"
        );
        // The projection's velocity change is M^-1 J^T lambda: its net momentum is the impulse
        // of link 1 alone, along e_1. (The velocity projection is linear, so this holds to
        // round-off of sum m |v|.)
        let dp_proj = chain.momentum(&new_vel) - p_merged;
        let e1 = (node::<D>(&new_pos, 0) - att.position).normalize();
        let p_scale: f64 = chain.masses()[0] * (att.velocity.norm() + rate.abs())
            + (0..n - 1)
                .map(|k| chain.masses()[k + 1] * node::<D>(&merged_v, k).norm())
                .sum::<f64>();
        // (Only for one projection call: a second call projects along other directions.)
        if calls == 1 {
            let normal = (dp_proj - e1 * e1.dot(&dp_proj)).norm() / p_scale;
            assert!(
                normal <= 64.0 * n as f64 * EPS * (x / l_min),
                "case {case}: the projection's impulse has a component {normal:e} normal to link 1"
            );
            worst_normal = worst_normal.max(normal / (EPS * x / l_min));
        }
        let moved = new_pos
            .iter()
            .zip(&merged_p)
            .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        worst_moved = worst_moved.max(moved / chain.lengths()[0]);
        let p_after = chain.momentum_with_top(&att, &new_pos, &new_vel);
        let dp = (p_after - p_before).norm() / p_scale;
        assert!(dp.is_finite());
        worst_dp[family] = worst_dp[family].max(dp);
    }
    (worst_dp, worst_normal, worst_moved)
}

/// merge_top keeps the deployed length bit for bit; after the projection the state is on the
/// constraint manifold, and the projection's net impulse acts along link 1. The momentum
/// change across the merge (which is not momentum-conserving: the removed node's momentum is
/// redistributed and the kink straightened impulsively) is reported.
#[test]
fn merge_keeps_length_exactly_and_projection_restores_constraints() {
    let mut rng = Rng(0x9a70_0003);
    let (mut needed_more, mut worst_one_call) = (0, 0.0);
    let (d2, n2, m2) = check_merge::<2>(&mut rng, &mut needed_more, &mut worst_one_call);
    let (d3, n3, m3) = check_merge::<3>(&mut rng, &mut needed_more, &mut worst_one_call);
    println!(
        "merge + projection: momentum change (of sum m|v|) up to {:.1e} near-straight, {:.1e} \
         kinked, {:.1e} folded (planar), {:.1e} / {:.1e} / {:.1e} (spatial); projection impulse \
         normal to link 1 up to {:.1e} eps x / l_min; nodes moved up to {:.2} (planar) {:.2} \
         (spatial) of the merged link; {needed_more} of 132 folded states needed more than one \
         projection call (largest relative length error left by one call {worst_one_call:.1e})",
        d2[0],
        d2[1],
        d2[2],
        d3[0],
        d3[1],
        d3[2],
        n2.max(n3),
        m2,
        m3
    );
}

/// Through Simulation: reeling in while towing (drag on, chain inclined) merges at the
/// expected lengths, and the largest relative change in top tension across a merge is small.
#[test]
fn merges_during_reel_in_report_their_tension_jump() {
    for planar in [false, true] {
        let params = Parameters {
            segments: 10,
            length: 50.0,
            planar,
            init_mode: InitMode::Equilibrium,
            tolerance: 1e-8,
            ..Parameters::default()
        };
        let mut sim = Simulation::new(
            params,
            inputs(
                Vector3::new(0.0, 0.0, 1000.0),
                Vector3::new(8.0, 0.0, 0.0),
                Vector3::new(0.0, 0.0, 0.0),
                -1.5,
            ),
            0.0,
        )
        .expect("simulation");
        for _ in 0..200 {
            step_at(&mut sim, -1.5, 0.1);
            assert!(all_finite(&sim.outputs()));
        }
        let (events, jump) = sim.remesh();
        // 30 m reeled in from 10 links of 5 m: first merge after 2.5 m, then one per 5 m.
        assert_eq!(events, 6, "planar {planar}: {events} merges");
        assert_eq!(sim.node_positions().len(), 4);
        println!(
            "reel-in at 1.5 m/s while towing at 8 m/s, planar {planar}: {events} merges, largest top-tension jump {:.3} %",
            100.0 * jump
        );
        assert!(
            jump < 0.05,
            "planar {planar}: a merge jumped the top tension by {jump}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Constant-rate payout straight down
// ---------------------------------------------------------------------------------------------

/// Paying out (and reeling in) straight down at constant speed, no drag, airship still: top
/// tension = g (M + mu L(t)) at every communication point to 1e-6 relative at solver.tolerance
/// 1e-9, planar and spatial, with step sizes that put re-meshing events inside steps and at
/// their ends.
#[test]
fn constant_rate_payout_keeps_top_tension_at_airborne_weight() {
    let mut worst: f64 = 0.0;
    for planar in [false, true] {
        for (rate, h) in [(2.0, 0.3), (2.0, 0.55), (-2.0, 0.3), (7.0, 0.1)] {
            let params = Parameters {
                segments: 10,
                length: 55.0,
                planar,
                init_mode: InitMode::Hanging,
                tolerance: 1e-9,
                ..vacuum()
            };
            let mut sim = Simulation::new(
                params,
                inputs(
                    Vector3::new(3.0, -2.0, 800.0),
                    Vector3::zeros(),
                    Vector3::zeros(),
                    rate,
                ),
                0.0,
            )
            .expect("simulation");
            let steps = (10.0f64 / h).round() as usize;
            let (mut events_seen, mut err_at_event): (u64, f64) = (0, 0.0);
            for k in 1..=steps {
                step_at(&mut sim, rate, h);
                let o = sim.outputs();
                let w = G * (params.body_mass + params.linear_density * o.length);
                let err = (o.top_tension - w).abs() / w;
                let dir = (o.top_force + Vector3::new(0.0, 0.0, w)).norm() / w;
                // The issue's acceptance: 1e-6 relative at solver.tolerance 1e-9.
                assert!(
                    err < 1e-6 && dir < 1e-6,
                    "planar {planar}, rate {rate}, h {h}, t = {}: top force {:?} vs weight {w} \
                     (rel {err:e})",
                    sim.time(),
                    o.top_force
                );
                // Deployed length is the integral of the rate.
                let expect = params.length + rate * h * k as f64;
                assert!(
                    (o.length - expect).abs() < 1e-9 * expect,
                    "length {} vs {expect}",
                    o.length
                );
                assert!(o.min_tension > 0.0);
                let (events, _) = sim.remesh();
                if events > events_seen {
                    events_seen = events;
                    err_at_event = err_at_event.max(err);
                }
                worst = worst.max(err).max(dir);
            }
            let (events, jump) = sim.remesh();
            // Expected count: paying out, l_1 = 5.5 grows to 8.8 (first split at 3.3 m paid
            // out), then a split per 5.5 m; reeling in, l_1 shrinks to 2.75 (first merge at
            // 2.75 m), then one per 5.5 m.
            // Events strictly inside the run are counted; one that falls on the last
            // communication point (to round-off) may be applied there or at the start of the
            // next step.
            let moved = (rate * h * steps as f64).abs();
            let first = if rate > 0.0 { 3.3 } else { 2.75 };
            let x = (moved - first) / 5.5;
            let inside = if x >= 0.0 { 1 + x.floor() as u64 } else { 0 };
            let on_end = (x - x.round()).abs() < 1e-9;
            assert!(
                events == inside || (on_end && events + 1 == inside),
                "planar {planar}, rate {rate}, h {h}: {events} re-meshing events, expected {inside}"
            );
            assert!(events >= 3, "too few events to test anything: {events}");
            assert!(
                jump < 1e-6,
                "planar {planar}, rate {rate}: a re-mesh jumped the top tension by {jump:e}"
            );
            let notices = sim.take_notices();
            assert!(notices.is_empty(), "unexpected notices {notices:?}");
            println!(
                "straight payout planar {planar} rate {rate} m/s h {h} s: {events} events, worst \
                 top-tension error at an event {err_at_event:.1e}, remesh jump {jump:.1e}"
            );
        }
    }
    println!("straight payout / reel-in: worst relative top-force error {worst:.2e}");
}

// ---------------------------------------------------------------------------------------------
// 5. Deployed length is the integral of the rate
// ---------------------------------------------------------------------------------------------

/// Over a run with a rate that changes every step (both signs, splits and merges on the way),
/// the deployed length equals L_0 + sum rate_k h_k to round-off.
#[test]
fn deployed_length_is_the_integral_of_the_winch_rate() {
    for planar in [false, true] {
        let params = Parameters {
            segments: 20,
            length: 100.0,
            planar,
            min_length: 1.0,
            max_length: 1000.0,
            ..Parameters::default()
        };
        let mut sim = Simulation::new(
            params,
            inputs(
                Vector3::new(0.0, 0.0, 1500.0),
                Vector3::new(10.0, 0.0, 0.0),
                Vector3::new(3.0, 1.0, 0.0),
                0.0,
            ),
            0.0,
        )
        .expect("simulation");
        let mut rng = Rng(0x9a70_0005);
        let mut integral = params.length;
        let (mut worst, mut worst_bound): (f64, f64) = (0.0, 0.0);
        let (mut ops, mut rate_sum_t) = (0usize, 0.0f64);
        let mut rate: f64 = 0.0;
        let (mut splits_seen, mut prev_n) = (0, sim.node_positions().len());
        let mut merges_seen = 0;
        for k in 0..600 {
            // A random walk in the rate, pushed back towards 100 m.
            rate = (rate + rng.range(-1.0, 1.0) - 0.01 * (integral - 100.0)).clamp(-4.0, 4.0);
            let h = [0.1, 0.05, 0.17, 0.1][k % 4];
            step_at(&mut sim, rate, h);
            integral += rate * h;
            let o = sim.outputs();
            assert!(all_finite(&o));
            let n = sim.node_positions().len();
            if n > prev_n {
                splits_seen += n - prev_n;
            } else {
                merges_seen += prev_n - n;
            }
            prev_n = n;
            ops += 1;
            rate_sum_t += rate.abs() * sim.time();
            // Each step rounds l_1 = l_1(t_0) + rate (t - t_0) with t of size t_k (error up to
            // eps (L + |rate| t_k)), re-sums the lengths, and the reference sum rounds once:
            // allow 4 eps per step of (L_max + |rate| t).
            let bound = 4.0 * EPS * (ops as f64 * 200.0 + rate_sum_t);
            let err = (o.length - integral).abs();
            assert!(
                err <= bound,
                "planar {planar}, step {k}, t = {}: length {} vs integral {integral} ({err:e} > {bound:e})",
                sim.time(),
                o.length
            );
            worst = worst.max(err);
            worst_bound = bound;
        }
        let (events, _) = sim.remesh();
        assert!(
            splits_seen >= 3 && merges_seen >= 3,
            "{splits_seen} splits, {merges_seen} merges"
        );
        assert!(events as usize >= splits_seen + merges_seen);
        println!(
            "length integral, planar {planar}: {events} events ({splits_seen} net splits, {merges_seen} \
             net merges), worst |L - integral| {worst:.1e} m (bound at the end {worst_bound:.1e} m)"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Limits
// ---------------------------------------------------------------------------------------------

/// Reel-in stops at winch.min_length and payout at winch.max_length, each with one warning per
/// episode; reversing the rate at a limit works at once, and a new episode warns again.
#[test]
fn winch_limits_stop_the_winch_and_warn_once_per_episode() {
    for planar in [false, true] {
        let params = Parameters {
            segments: 10,
            length: 50.0,
            planar,
            min_length: 20.0,
            max_length: 80.0,
            ..Parameters::default()
        };
        let mut sim = Simulation::new(
            params,
            inputs(
                Vector3::new(0.0, 0.0, 1000.0),
                Vector3::new(5.0, 0.0, 0.0),
                Vector3::new(2.0, 0.0, 0.0),
                0.0,
            ),
            0.0,
        )
        .expect("simulation");
        let h = 0.1;
        let mut limit_notices: Vec<String> = Vec::new();
        // Runs `steps` steps at `rate`, returns the lengths, and collects limit notices.
        let run = |sim: &mut Simulation, rate: f64, steps: usize, notes: &mut Vec<String>| {
            let mut lengths = Vec::new();
            for _ in 0..steps {
                step_at(sim, rate, h);
                let o = sim.outputs();
                assert!(all_finite(&o));
                lengths.push(o.length);
                notes.extend(
                    sim.take_notices()
                        .into_iter()
                        .filter(|m| is_limit_notice(m)),
                );
            }
            lengths
        };
        // Limits land to round-off of the re-summed lengths.
        let at = |l: f64, limit: f64| (l - limit).abs() <= 16.0 * EPS * limit;

        // 3.3 m/s: the limits fall inside steps (reaching one exactly at a communication
        // point is the next test).
        let r = 3.3;
        // Reel in: 30 m in 9.09 s, inside the 91st step; run 15 s.
        let l = run(&mut sim, -r, 150, &mut limit_notices);
        assert!(
            l.iter().all(|&x| x >= 20.0 * (1.0 - 1e-15)),
            "went below min_length: {}",
            l.iter().fold(f64::INFINITY, |a, &b| a.min(b))
        );
        let first_at = l
            .iter()
            .position(|&x| at(x, 20.0))
            .expect("reached min_length");
        assert_eq!(
            first_at, 90,
            "min_length reached in step {first_at}, expected at 9.09 s"
        );
        assert!(
            l[first_at..].iter().all(|&x| x == l[first_at]),
            "the winch went on after the limit"
        );
        assert_eq!(limit_notices.len(), 1, "planar {planar}: {limit_notices:?}");
        assert!(limit_notices[0].contains("20 m"), "{}", limit_notices[0]);
        // Still asking to reel in: no new warning.
        run(&mut sim, -r, 20, &mut limit_notices);
        assert_eq!(limit_notices.len(), 1);
        // Reverse: pays out from the first step on.
        let l = run(&mut sim, r, 1, &mut limit_notices);
        assert!(
            (l[0] - 20.33).abs() < 1e-9,
            "reversal from min_length: length {}",
            l[0]
        );
        // Pay out to the upper limit (59.67 m more in 18.08 s) and beyond.
        let l = run(&mut sim, r, 250, &mut limit_notices);
        assert!(l.iter().all(|&x| x <= 80.0 * (1.0 + 1e-15)));
        let first_at = l
            .iter()
            .position(|&x| at(x, 80.0))
            .expect("reached max_length");
        assert_eq!(first_at, 180, "max_length reached in step {first_at}");
        assert!(l[first_at..].iter().all(|&x| x == l[first_at]));
        assert_eq!(limit_notices.len(), 2, "planar {planar}: {limit_notices:?}");
        assert!(limit_notices[1].contains("80 m"), "{}", limit_notices[1]);
        // Reverse and reel in to min_length again: a new episode, a new warning.
        let l = run(&mut sim, -r, 1, &mut limit_notices);
        assert!(
            (l[0] - 79.67).abs() < 1e-9,
            "reversal from max_length: length {}",
            l[0]
        );
        let l = run(&mut sim, -r, 250, &mut limit_notices);
        assert!(at(*l.last().unwrap(), 20.0));
        assert_eq!(limit_notices.len(), 3, "planar {planar}: {limit_notices:?}");
        assert!(limit_notices[2].contains("20 m"));
        // And the upper limit once more.
        let l = run(&mut sim, r, 250, &mut limit_notices);
        assert!(at(*l.last().unwrap(), 80.0));
        assert_eq!(limit_notices.len(), 4, "planar {planar}: {limit_notices:?}");
        assert!(limit_notices[3].contains("80 m"));
        let (events, jump) = sim.remesh();
        println!(
            "limits, planar {planar}: 4 limit episodes, 4 warnings, {events} re-mesh events, \
             largest jump {:.3} %",
            100.0 * jump
        );
    }
}

/// A limit reached exactly at a communication point (here 30 m at 3 m/s in ten 1 s steps)
/// must stop the winch with the same warning, and land the length on the limit.
///
/// Regression: a limit reached within round-off at the end of a step used to stop the winch
/// silently (the next step saw an effective rate of 0 and never applied the Limit event).
#[test]
fn limit_reached_at_a_communication_point_warns() {
    for (rate, limit) in [(-3.0, 20.0), (3.0, 80.0)] {
        let params = Parameters {
            segments: 10,
            length: 50.0,
            min_length: 20.0,
            max_length: 80.0,
            ..Parameters::default()
        };
        let mut sim = Simulation::new(
            params,
            inputs(
                Vector3::new(0.0, 0.0, 1000.0),
                Vector3::zeros(),
                Vector3::zeros(),
                rate,
            ),
            0.0,
        )
        .expect("simulation");
        let mut notices = Vec::new();
        for _ in 0..15 {
            step_at(&mut sim, rate, 1.0);
            notices.extend(sim.take_notices());
        }
        let length = sim.outputs().length;
        assert!(
            (length - limit).abs() <= 16.0 * EPS * limit,
            "rate {rate}: length {length} after the limit {limit}"
        );
        let stops = notices.iter().filter(|m| is_limit_notice(m)).count();
        assert_eq!(
            stops, 1,
            "rate {rate}: {stops} 'winch stopped' warnings at the {limit} m limit: {notices:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Extremes
// ---------------------------------------------------------------------------------------------

/// Reel-in at 50 m/s from 100 m to the 1 m minimum, and payout at 50 m/s: every output stays
/// finite; where the body cannot follow the payout, min_tension goes negative and exactly one
/// notice says so per episode.
#[test]
fn extreme_rates_stay_finite_and_slack_warns_once_per_episode() {
    for planar in [false, true] {
        // Reel-in: 99 m at 50 m/s in 1.98 s. Steps of 0.025 s keep the limits inside steps
        // (see `limit_reached_at_a_communication_point_warns`).
        let h = 0.025;
        let params = Parameters {
            segments: 20,
            length: 100.0,
            planar,
            min_length: 1.0,
            max_length: 401.0,
            ..Parameters::default()
        };
        let start = inputs(
            Vector3::new(0.0, 0.0, 2000.0),
            Vector3::new(10.0, 0.0, 0.0),
            Vector3::new(4.0, 2.0, 0.0),
            0.0,
        );
        let mut sim = Simulation::new(params, start, 0.0).expect("simulation");
        let mut limit = 0;
        for _ in 0..120 {
            step_at(&mut sim, -50.0, h);
            let o = sim.outputs();
            assert!(all_finite(&o), "reel-in at t = {}: {o:?}", sim.time());
            limit += sim
                .take_notices()
                .iter()
                .filter(|m| is_limit_notice(m))
                .count();
        }
        let o = sim.outputs();
        assert!(
            (o.length - 1.0).abs() <= 4.0 * EPS,
            "final length {}",
            o.length
        );
        assert_eq!(sim.node_positions().len(), 1, "one link left at 1 m");
        assert_eq!(limit, 1, "min_length warnings");
        // 20 links of 5 m: 19 merges (the first after 2.5 m, then one per 5 m).
        assert_eq!(sim.remesh().0, 19);
        let body_distance = (o.body_position - sim.inputs().position).norm();
        assert!(
            (body_distance - 1.0).abs() < 1e-9,
            "body at {body_distance} m from the attachment"
        );
        println!(
            "reel-in at 50 m/s, planar {planar}: 1 m reached, {:?}, remesh {:?}",
            sim.stats(),
            sim.remesh()
        );

        // Payout at 50 m/s from 100 m for 8 s (the 401 m limit after 6.02 s), reel in 2 s at
        // 17 m/s, pay out 2 s at 50 m/s (the limit again after 0.68 s).
        let mut sim = Simulation::new(params, start, 0.0).expect("simulation");
        let (mut episodes, mut slack_notes, mut was_slack, mut min_seen) =
            (0, 0, false, f64::INFINITY);
        let mut limit = 0;
        let schedule: [(f64, usize); 3] = [(50.0, 320), (-17.0, 80), (50.0, 80)];
        for &(rate, steps) in &schedule {
            for _ in 0..steps {
                step_at(&mut sim, rate, h);
                let o = sim.outputs();
                assert!(all_finite(&o), "payout at t = {}: {o:?}", sim.time());
                let slack = o.min_tension < 0.0;
                if slack && !was_slack {
                    episodes += 1;
                }
                was_slack = slack;
                min_seen = min_seen.min(o.min_tension);
                let notes = sim.take_notices();
                slack_notes += notes.iter().filter(|m| is_slack_notice(m)).count();
                limit += notes.iter().filter(|m| is_limit_notice(m)).count();
            }
        }
        assert_eq!(limit, 2, "planar {planar}: max_length warnings");
        assert!(
            min_seen < 0.0,
            "the body followed a 50 m/s payout from rest? min tension {min_seen}"
        );
        assert!(episodes >= 1);
        assert_eq!(
            slack_notes, episodes,
            "planar {planar}: {slack_notes} slack notices for {episodes} episodes"
        );
        let o = sim.outputs();
        assert!(
            (o.length - 401.0).abs() <= 16.0 * EPS * 401.0,
            "length {}",
            o.length
        );
        println!(
            "payout at 50 m/s, planar {planar}: min tension {min_seen:.1} N, {episodes} slack \
             episodes with {slack_notes} notices, {:?}, remesh {:?}",
            sim.stats(),
            sim.remesh()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 8. State save/restore across re-meshing
// ---------------------------------------------------------------------------------------------

/// A record of everything observable after a step, bit for bit.
fn observe(sim: &mut Simulation) -> (Vec<u64>, (u64, u64), Vec<u64>, u64) {
    let o = sim.outputs();
    let (events, jump) = sim.remesh();
    let nodes: Vec<u64> = sim
        .node_positions()
        .iter()
        .flat_map(|r| r.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect();
    (
        bits(&o),
        (events, jump.to_bits()),
        nodes,
        sim.stats().evaluations,
    )
}

fn encode(sim: &Simulation) -> Vec<u8> {
    let mut w = ByteWriter::default();
    sim.encode(&mut w);
    w.bytes
}

fn decode(bytes: &[u8]) -> Simulation {
    let mut r = ByteReader::new(bytes);
    let sim = Simulation::decode(&mut r).expect("decodes");
    r.finish().expect("every byte read");
    sim
}

/// Restoring a state taken before a split (by Clone and by encode/decode) and stepping again
/// gives bit-identical results through splits and merges.
#[test]
fn state_restore_across_remeshing_is_bit_identical() {
    for planar in [false, true] {
        let params = Parameters {
            segments: 10,
            length: 55.0,
            planar,
            ..Parameters::default()
        };
        let start = inputs(
            Vector3::new(0.0, 0.0, 1200.0),
            Vector3::new(6.0, 0.0, 0.0),
            Vector3::new(2.0, -1.0, 0.0),
            2.0,
        );
        // Payout at 2 m/s splits first at t = 1.65 s; h = 0.55 puts it at a step end, then
        // 0.1 steps put later events inside steps (2 splits by 5.35 s). The schedule then
        // stops the winch for 0.5 s and reels in at 4 m/s for 5.5 s (22 m: 4 merges).
        let schedule: Vec<(f64, f64)> = (0..100)
            .map(|k| {
                let h = if k < 3 { 0.55 } else { 0.1 };
                let rate = if k < 40 {
                    2.0
                } else if k < 45 {
                    0.0
                } else {
                    -4.0
                };
                (rate, h)
            })
            .collect();
        for save_after in [1usize, 3] {
            let mut sim = Simulation::new(params, start, 0.0).expect("simulation");
            for &(rate, h) in &schedule[..save_after] {
                step_at(&mut sim, rate, h);
            }
            let events_at_save = sim.remesh().0;
            let cloned = sim.clone();
            let bytes = encode(&sim);
            let decoded = decode(&bytes);
            assert_eq!(encode(&decoded), bytes, "encode(decode(s)) differs from s");
            let mut runs = [sim, cloned, decoded];
            let mut records: Vec<Vec<_>> = vec![Vec::new(); 3];
            let (mut splits, mut merges) = (0, 0);
            for (sim, record) in runs.iter_mut().zip(records.iter_mut()) {
                let mut links = sim.node_positions().len();
                for &(rate, h) in &schedule[save_after..] {
                    step_at(sim, rate, h);
                    record.push(observe(sim));
                    let now = sim.node_positions().len();
                    splits += now.saturating_sub(links);
                    merges += links.saturating_sub(now);
                    links = now;
                }
            }
            let (events, _) = runs[0].remesh();
            // Counted over the three runs.
            assert!(
                splits >= 3 * 2 && merges >= 3 * 4,
                "planar {planar}: {splits} splits and {merges} merges over the three runs"
            );
            assert_eq!(events - events_at_save, (splits + merges) as u64 / 3);
            assert_eq!(
                records[0], records[1],
                "planar {planar}: the clone diverged"
            );
            assert_eq!(
                records[0], records[2],
                "planar {planar}: the decoded state diverged"
            );
            assert_eq!(encode(&runs[0]), encode(&runs[2]));
            println!(
                "state restore, planar {planar}, saved at t = {:.2} s with {events_at_save} events: \
                 {} events after, {} steps bit-identical (clone and decode)",
                schedule[..save_after].iter().map(|s| s.1).sum::<f64>(),
                events - events_at_save,
                records[0].len()
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Regression: a winch started at initialization
// ---------------------------------------------------------------------------------------------

/// The state's velocities satisfy a payout speed of their own (the anchor's), whatever rate
/// an evaluation at other inputs left in the chain. Before, reading the outputs of a chain
/// initialized at rest under a winch rate of 2 m/s set the chain's rate, the first step then
/// took the state as paid out already and skipped the impulse that starts the payout: the
/// first step ended 2e-4 off its first link's length, which the projection removed and no
/// tolerance saw. On the hover at tolerance 1e-10 the top force after 0.1 s was 3.5e-4 of
/// the weight away between one step and 100 steps of 1 ms, and the answer moved by 1e-4 of
/// the weight per decade of tolerance down to 1e-14. Now: outputs read or not, the same bits;
/// the step size changes nothing beyond the integration error (measured up to 5.3e-11 of the
/// weight at tolerance 1e-10; 1e-9 allowed, as for the mean force's comparison on this
/// scene). Fails with the chain's rate in place of the anchor's (checked).
#[test]
fn issue_10_a_winch_started_at_initialization_gives_its_impulse() {
    let p = Parameters {
        segments: 20,
        method: tether::params::SolverMethod::Explicit,
        tolerance: 1e-10,
        ..Parameters::default()
    };
    let (r, w) = (5.0, 2.0 * std::f64::consts::PI / 40.0);
    let start = Inputs {
        position: Vector3::new(r, 0.0, 3000.0),
        velocity: Vector3::new(0.0, 0.0, r * w),
        acceleration: Vector3::new(-r * w * w, 0.0, 0.0),
        wind: Vector3::new(5.0, 0.0, 0.0),
        winch_rate: 2.0,
    };
    let weight = p.gravity * (p.body_mass + p.linear_density * p.length);
    let encoded = |sim: &Simulation| {
        let mut w = ByteWriter::default();
        sim.encode(&mut w);
        w.bytes
    };
    let mut read = Simulation::new(p, start, 0.0).unwrap();
    let mut unread = Simulation::new(p, start, 0.0).unwrap();
    let mut fine = Simulation::new(p, start, 0.0).unwrap();
    // Outputs read at init, and at another winch rate (the master trying one), leave no trace.
    read.outputs();
    read.set_inputs(Inputs {
        winch_rate: -1.0,
        ..start
    });
    read.outputs();
    read.set_inputs(start);
    read.outputs();
    fine.outputs();
    for k in 0..5 {
        read.step(0.1).unwrap();
        unread.step(0.1).unwrap();
        for _ in 0..100 {
            fine.step(1e-3).unwrap();
        }
        assert_eq!(encoded(&read), encoded(&unread), "step {k}");
        let (a, b) = (read.outputs().top_force, fine.outputs().top_force);
        let err = (a - b).norm() / weight;
        assert!(
            err < 1e-9,
            "step {k}: top force {a:?} after 0.1 s steps, {b:?} after 1 ms steps ({err:e} of the weight)"
        );
    }
}
