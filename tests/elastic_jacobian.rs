//! The elastic tether's linearization for implicit steps (`ElasticChain::linearize`, `factor`,
//! `solve_linear`) against central differences of `ElasticChain::evaluate`.
//!
//! The solve replaces b by x = (I - beta J)^-1 b for the Jacobian J of y' = (v, a(r, v)). J is
//! recovered column by column: X = (I - beta J)^-1 from the solves of all unit vectors, then
//! J = (I - X^-1) / beta, and compared with finite differences:
//!
//! - in vacuum J must be the whole Jacobian (springs, dampers, the tension-only switch, the
//!   payout's strain-rate term and thrust), planar and spatial, taut, partly slack, paid out,
//!   with and without damping, but for the payout thrust's turning with segment 1, which it
//!   leaves out (1e-8 of the columns, resolved by a check of its own);
//! - with drag its velocity columns must be whole (dampers and drag), and its position columns
//!   those of the springs alone (it leaves out the drag's turning with the segments);
//! - the block elimination must solve (I - beta J) x = b at a stiff step (beta^2 EA / (m l0)
//!   ~4e4), checked against the finite-difference J;
//! - on the paper's tether `factor` must succeed and `solve_linear` stay finite from
//!   beta = 1e-6 s to 10 s, and `factor` must report a singular pivot instead of panicking.
//!
//! Run with `cargo test --release --test elastic_jacobian -- --nocapture` to see the measured
//! errors.

use nalgebra::{DMatrix, DVector};
use tether::params::Parameters;
use tether::physics::atmosphere::Atmosphere;
use tether::physics::chain::{Attachment, ChainProperties, Vector, up};
use tether::physics::elastic::{ElasticChain, Elasticity};

/// Unstretched segment length, m.
const L0: f64 = 5.5;
/// Tether mass per unit length, kg/m.
const MU: f64 = 0.0054545;
/// Axial stiffness, N.
const EA: f64 = 6e5;
/// Axial damping, N s.
const BA: f64 = 3000.0;
/// Segments of the finite-difference tests.
const N: usize = 6;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// Xorshift64*: a tiny deterministic generator, so every run checks the same states.
struct XorShift(u64);

impl XorShift {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    fn vector<const D: usize>(&mut self, scale: f64) -> Vector<D> {
        Vector::<D>::from_fn(|_, _| self.range(-scale, scale))
    }
}

/// The paper's tether and body (drag constants included), with the test's linear density and
/// a constant density; without any air load unless `drag`.
fn props(drag: bool) -> ChainProperties {
    let mut p = Parameters::default().chain_properties();
    p.linear_density = MU;
    p.body_mass = 18.0;
    p.atmosphere = Atmosphere::Constant(1.2);
    if drag {
        p.cd_normal = 1.2;
        p.cd_tangential = 0.01;
        p.body_cd_area = 0.05;
    } else {
        p.cd_normal = 0.0;
        p.cd_tangential = 0.0;
        p.body_cd_area = 0.0;
    }
    p
}

/// How a segment of the test state is set.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Seg {
    /// Stretched by 3e-3..6e-3 strain, stretching or shortening at up to 0.5 m/s.
    Taut,
    /// Compressed by 1 % to 5 %: no tension.
    Slack,
    /// Stretched by 1e-3 but shortening at 2 m/s: with damping the spring-damper would push,
    /// so it carries no tension either (with BA = 0 it is simply taut).
    Retracting,
}

const TAUT: [Seg; N] = [Seg::Taut; N];
const MIXED: [Seg; N] = [
    Seg::Taut,
    Seg::Slack,
    Seg::Taut,
    Seg::Retracting,
    Seg::Slack,
    Seg::Taut,
];
/// Slack at the top, where the payout acts.
const SLACK_TOP: [Seg; N] = [
    Seg::Slack,
    Seg::Taut,
    Seg::Taut,
    Seg::Slack,
    Seg::Taut,
    Seg::Taut,
];

/// A test configuration: the chain with its attachment, wind and state y = (r, v).
struct Case<const D: usize> {
    chain: ElasticChain<D>,
    att: Attachment<D>,
    wind: Vector<D>,
    y: Vec<f64>,
}

/// A slanted tether with random transverse perturbations of each segment and random node
/// velocities, its segments set as `segs` says, damping `ba`, paid out at `rate` (m/s).
fn case<const D: usize>(seed: u64, segs: &[Seg], drag: bool, ba: f64, rate: f64) -> Case<D> {
    let n = segs.len();
    let mut rng = XorShift(seed);
    let mut chain = ElasticChain::<D>::new(
        props(drag),
        Elasticity {
            stiffness: EA,
            damping: ba,
        },
        vec![L0; n],
    );
    chain.set_top(L0, rate, 0.0);
    let mut att = Attachment::<D>::at_rest(up::<D>() * 15.0);
    att.velocity = rng.vector::<D>(0.5);
    att.acceleration = rng.vector::<D>(0.3);
    let mut wind = Vector::<D>::zeros();
    wind[0] = 8.0;
    wind[D - 1] = 1.0;
    let mut slant = -up::<D>();
    slant[0] = 0.4;
    let mut y = vec![0.0; 2 * D * n];
    let (mut r, mut v) = (att.position, att.velocity);
    for (k, seg) in segs.iter().enumerate() {
        let e = (slant + rng.vector::<D>(0.3)).normalize();
        let mut w = rng.vector::<D>(0.5);
        let strain = match seg {
            Seg::Taut => rng.range(3e-3, 6e-3),
            Seg::Slack => rng.range(-0.05, -0.01),
            Seg::Retracting => {
                w -= e * (e.dot(&w) + 2.0);
                1e-3
            }
        };
        r += e * (L0 * (1.0 + strain));
        v += w;
        y[D * k..D * k + D].copy_from_slice(r.as_slice());
        y[D * n + D * k..D * n + D * k + D].copy_from_slice(v.as_slice());
    }
    let mut c = Case {
        chain,
        att,
        wind,
        y,
    };
    // The state must be what it was meant to be, clear of the tension switches.
    let y = c.y.clone();
    let _ = c.f(&y);
    for (k, seg) in segs.iter().enumerate() {
        let t = c.chain.tensions()[k];
        let taut = *seg == Seg::Taut || (*seg == Seg::Retracting && ba == 0.0);
        assert_eq!(t > 0.0, taut, "segment {k} ({seg:?}): tension {t}");
        if taut {
            assert!(t > 300.0, "segment {k} too close to slack: {t} N");
        }
    }
    c
}

impl<const D: usize> Case<D> {
    fn dim(&self) -> usize {
        self.y.len()
    }

    /// y' = (v, a(r, v)).
    fn f(&mut self, y: &[f64]) -> Vec<f64> {
        let m = y.len() / 2;
        let mut out = vec![0.0; 2 * m];
        out[..m].copy_from_slice(&y[m..]);
        let (pos, vel) = y.split_at(m);
        self.chain
            .evaluate(&self.att, &self.wind, pos, vel, &mut out[m..]);
        out
    }

    /// Evaluates, linearizes and factors at the state for the step `beta` (s).
    fn factor(&mut self, beta: f64) -> bool {
        let y = self.y.clone();
        let _ = self.f(&y);
        let m = y.len() / 2;
        self.chain.linearize(&self.att, &self.wind, &y[m..]);
        self.chain.factor(beta)
    }

    /// x = (I - beta J)^-1 b with the last factorization.
    fn solve(&mut self, b: &[f64]) -> Vec<f64> {
        let mut x = b.to_vec();
        let m = x.len() / 2;
        let (pos, vel) = x.split_at_mut(m);
        self.chain.solve_linear(pos, vel);
        x
    }

    /// J recovered from the solves of all unit vectors at the step `beta` (s).
    fn recovered(&mut self, beta: f64) -> DMatrix<f64> {
        assert!(self.factor(beta), "factor({beta}) failed");
        let dim = self.dim();
        let mut x = DMatrix::<f64>::zeros(dim, dim);
        for j in 0..dim {
            let mut b = vec![0.0; dim];
            b[j] = 1.0;
            x.set_column(j, &DVector::from_vec(self.solve(&b)));
        }
        let w = x.try_inverse().expect("(I - beta J)^-1 invertible");
        (DMatrix::<f64>::identity(dim, dim) - w) / beta
    }

    /// J by central differences of `evaluate`, dividing by the steps actually taken (after
    /// the rounding of y +- h). Positions step by 1e-6 of the segment length: the round-off of
    /// the ~6e4 m/s^2 tension accelerations over 2 h and the h^2 curvature of e = d / l are then
    /// both ~1e-10 of a column's largest entry (~EA / (l0 m) = 4e6 1/s^2). Velocities step by
    /// 1e-3 m/s: a velocity column's largest entry can be the 1 of dr/dt = v, and 1e-7 m/s would
    /// leave the same round-off at ~1e-5 of it; a is linear in v but for the drag, whose
    /// curvature over 1e-3 m/s at ~8 m/s is ~1e-9.
    fn finite_difference(&mut self) -> DMatrix<f64> {
        let dim = self.dim();
        let m = dim / 2;
        let mut j_fd = DMatrix::<f64>::zeros(dim, dim);
        let y = self.y.clone();
        for j in 0..dim {
            let h = if j < m { 1e-6 * L0 } else { 1e-3 };
            let (mut yp, mut ym) = (y.clone(), y.clone());
            yp[j] += h;
            ym[j] -= h;
            let step = yp[j] - ym[j];
            let (fp, fm) = (self.f(&yp), self.f(&ym));
            for i in 0..dim {
                j_fd[(i, j)] = (fp[i] - fm[i]) / step;
            }
        }
        j_fd
    }
}

/// Largest difference over the given columns, each relative to its own largest entry in `b`,
/// with a floor of 1e-9 of the whole of `b` for columns that are zero (a node between two
/// slack segments does not feel its own position); NaN counts as infinite.
fn worst(a: &DMatrix<f64>, b: &DMatrix<f64>, cols: std::ops::Range<usize>) -> f64 {
    let floor = 1e-9 * b.amax();
    cols.map(|j| (a.column(j) - b.column(j)).amax() / b.column(j).amax().max(floor))
        .fold(0.0, |acc: f64, e| {
            if e.is_nan() {
                f64::INFINITY
            } else {
                acc.max(e)
            }
        })
}

/// A random vector of `dim` entries in [-1, 1).
fn random(rng: &mut XorShift, dim: usize) -> Vec<f64> {
    (0..dim).map(|_| rng.range(-1.0, 1.0)).collect()
}

/// The step at which J is recovered, s: small against the axial period (2 pi / 3e3 s), so that
/// (I - beta J) stays well conditioned and J = (I - X^-1) / beta loses little.
const BETA: f64 = 1e-4;

// ---------------------------------------------------------------------------------------------
// 1. Vacuum: J is the whole Jacobian
// ---------------------------------------------------------------------------------------------

/// The largest column error of the recovered J against central differences, in vacuum.
fn vacuum_error<const D: usize>(seed: u64, segs: &[Seg], ba: f64, rate: f64) -> f64 {
    let mut c = case::<D>(seed, segs, false, ba, rate);
    let j = c.recovered(BETA);
    let j_fd = c.finite_difference();
    worst(&j, &j_fd, 0..c.dim())
}

/// In vacuum the only loads are gravity, the springs, the dampers and the payout: the
/// acceleration is a(r, v) = M^-1 (F_g + K-part + C-part + thrust) with every term written out in
/// the linearization (G = e dT/dd + T P / l, H = BA e e^T / l0, zero on a slack segment, and
/// the thrust's damping mu l0' / 2 on node 1). Nothing is left out but the thrust's turning
/// with segment 1 (see below), ~1e-8 of its column at 0.8 m/s: J must match central
/// differences to their own accuracy, ~1e-9 of each column.
#[test]
fn vacuum_jacobian_is_exact() {
    let cases: [(&str, f64); 12] = [
        ("planar, taut", vacuum_error::<2>(1, &TAUT, BA, 0.0)),
        ("spatial, taut", vacuum_error::<3>(2, &TAUT, BA, 0.0)),
        (
            "planar, taut, BA = 0",
            vacuum_error::<2>(3, &TAUT, 0.0, 0.0),
        ),
        (
            "spatial, taut, BA = 0",
            vacuum_error::<3>(4, &TAUT, 0.0, 0.0),
        ),
        ("planar, slack", vacuum_error::<2>(5, &MIXED, BA, 0.0)),
        ("spatial, slack", vacuum_error::<3>(6, &MIXED, BA, 0.0)),
        (
            "spatial, slack, BA = 0",
            vacuum_error::<3>(7, &MIXED, 0.0, 0.0),
        ),
        ("planar, payout", vacuum_error::<2>(8, &TAUT, BA, 0.8)),
        ("spatial, payout", vacuum_error::<3>(9, &TAUT, BA, 0.8)),
        (
            "spatial, payout, BA = 0",
            vacuum_error::<3>(10, &TAUT, 0.0, 0.8),
        ),
        (
            "spatial, payout, slack",
            vacuum_error::<3>(11, &MIXED, BA, 0.8),
        ),
        (
            "planar, payout, slack top",
            vacuum_error::<2>(12, &SLACK_TOP, BA, 0.8),
        ),
    ];
    for (label, e) in cases {
        println!("vacuum J vs finite differences, {label}: {e:.2e}");
    }
    for (label, e) in cases {
        assert!(e < 1e-6, "{label}: {e:e}");
    }
}

/// The one term the vacuum J leaves out: the payout thrust (mu l0' / 2)(v_0 + l0' e_1 - v_1)
/// on node 1 turns with segment 1, d/dr_1 = (mu l0'^2 / 2) P / l. At 3 m/s it is ~0.15 1/s^2
/// against ~4e6 in the same column, far below the tolerance above, but the differences resolve
/// it: node 1's position block of J must differ from them by that term or by nothing (should it
/// be added), to 1 % of it, and the rest of J must match as before.
#[test]
fn payout_thrust_turning_is_all_that_is_left_out() {
    let rate = 3.0;
    let mut c = case::<3>(13, &TAUT, false, 0.0, rate);
    let j = c.recovered(BETA);
    let j_fd = c.finite_difference();
    let m = c.dim() / 2;
    let d = &j - &j_fd;
    let block = d.view((m, 0), (3, 3)).into_owned();
    let r1 = Vector::<3>::from_column_slice(&c.y[..3]);
    let seg = r1 - c.att.position;
    let (l, e) = (seg.norm(), seg.normalize());
    let p = nalgebra::Matrix3::<f64>::identity() - e * e.transpose();
    let turning = p * (0.5 * MU * rate * rate / (l * c.chain.masses()[1]));
    let without = (&block + turning).amax() / turning.amax();
    let with = block.amax() / turning.amax();
    let mut left_out = j_fd.clone();
    let reduced = left_out.view((m, 0), (3, 3)) - turning;
    left_out.view_mut((m, 0), (3, 3)).copy_from(&reduced);
    let rest_error = worst(&j, &left_out, 0..2 * m).min(worst(&j, &j_fd, 0..2 * m));
    println!(
        "payout at {rate} m/s: thrust turning {:.3e} 1/s^2; node 1 block of J - J_fd is \
         -turning to {without:.1e} of it (turning included: {with:.1e}); whole J {rest_error:.2e}",
        turning.amax()
    );
    assert!(without.min(with) < 1e-2, "{without:e} {with:e}");
    assert!(rest_error < 1e-6, "{rest_error:e}");
}

// ---------------------------------------------------------------------------------------------
// 2. Drag: velocity columns whole, position columns the springs'
// ---------------------------------------------------------------------------------------------

/// (velocity-column error against the differences with drag, position-column error against
/// the differences without drag, position-column difference from those with drag).
fn drag_errors<const D: usize>(seed: u64, segs: &[Seg], ba: f64, rate: f64) -> (f64, f64, f64) {
    let mut c = case::<D>(seed, segs, true, ba, rate);
    let j = c.recovered(BETA);
    let j_drag = c.finite_difference();
    let mut springs = case::<D>(seed, segs, false, ba, rate);
    assert_eq!(springs.y, c.y);
    let j_springs = springs.finite_difference();
    let m = c.dim() / 2;
    (
        worst(&j, &j_drag, m..2 * m),
        worst(&j, &j_springs, 0..m),
        worst(&j, &j_drag, 0..m),
    )
}

/// With drag (constant density, wind (8, 0, 1) m/s) the velocity columns of J hold the
/// dampers, the segment drag (a quarter of each segment's drag derivative on each of its end
/// nodes, off the diagonal too) and the body drag, all exact. The position columns leave out
/// the drag's dependence on the segment directions and lengths, so they are compared with the
/// differences of the springs alone (the same state without drag). Run at BA = 0 too, where
/// the drag is all there is in the velocity columns.
#[test]
fn drag_velocity_columns_and_spring_position_columns_are_exact() {
    let cases: [(&str, (f64, f64, f64)); 6] = [
        ("planar, taut", drag_errors::<2>(21, &TAUT, BA, 0.0)),
        ("spatial, taut", drag_errors::<3>(22, &TAUT, BA, 0.0)),
        (
            "spatial, taut, BA = 0",
            drag_errors::<3>(23, &TAUT, 0.0, 0.0),
        ),
        (
            "planar, slack, BA = 0",
            drag_errors::<2>(24, &MIXED, 0.0, 0.0),
        ),
        ("spatial, slack", drag_errors::<3>(25, &MIXED, BA, 0.0)),
        ("spatial, payout", drag_errors::<3>(26, &TAUT, BA, 0.8)),
    ];
    for (label, (ev, ep, ed)) in cases {
        println!(
            "drag, {label}: velocity columns {ev:.2e}, position columns vs springs {ep:.2e} \
             (vs springs and drag {ed:.2e})"
        );
    }
    for (label, (ev, ep, _)) in cases {
        assert!(ev < 1e-6 && ep < 1e-6, "{label}: {ev:e} {ep:e}");
    }
}

// ---------------------------------------------------------------------------------------------
// 3. The block elimination at a stiff step
// ---------------------------------------------------------------------------------------------

/// The solve's errors at beta = 0.1 s for random b against W = I - beta J_fd: (componentwise
/// backward error max_i |W x - b|_i / (|b| + |W| |x|)_i, difference from W^-1 b by dense LU
/// relative to its largest entry, plain residual |W x - b| / |b|).
fn stiff_errors<const D: usize>(seed: u64, segs: &[Seg], ba: f64, rate: f64) -> (f64, f64, f64) {
    let beta = 0.1;
    let mut c = case::<D>(seed, segs, false, ba, rate);
    let j_fd = c.finite_difference();
    assert!(c.factor(beta), "factor({beta}) failed");
    let dim = c.dim();
    let w = DMatrix::<f64>::identity(dim, dim) - j_fd * beta;
    let lu = w.clone().lu();
    let w_abs = w.abs();
    let mut rng = XorShift(seed.wrapping_mul(7919));
    let (mut backward, mut forward, mut residual): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for _ in 0..8 {
        let b = DVector::from_vec(random(&mut rng, dim));
        let x = DVector::from_vec(c.solve(b.as_slice()));
        let r = &w * &x - &b;
        let scale = b.abs() + &w_abs * x.abs();
        backward = (0..dim)
            .map(|i| r[i].abs() / scale[i])
            .fold(backward, f64::max);
        let dense = lu.solve(&b).expect("W invertible");
        forward = forward.max((&x - &dense).amax() / dense.amax());
        residual = residual.max(r.amax() / b.amax());
    }
    (backward, forward, residual)
}

/// At beta = 0.1 s the axial term beta^2 EA / (m l0) of the eliminated system is ~4e4 times
/// the mass: the block elimination must still solve (I - beta J) x = b for J by differences.
///
/// The plain residual |W x - b| / |b| cannot show this to 1e-6: W's entries reach
/// beta EA / (l0 m) ~ 4e5 and the differences' round-off on them (~1e-10 of that) times |x| ~ 10
/// leaves ~1e-5 whatever the solve. The componentwise backward error (the smallest relative
/// change of W's entries and b's that x solves exactly, Oettli-Prager) is free of that scale,
/// and so is the comparison with the dense solve of the same W: a change of 1e-4 in one
/// 3 x 3 block of J moves them to 1e-6..5e-5 and 4e-5..0.6 on these states.
#[test]
fn stiff_solve_satisfies_the_system() {
    let cases: [(&str, (f64, f64, f64)); 5] = [
        ("planar, taut", stiff_errors::<2>(31, &TAUT, BA, 0.0)),
        ("spatial, taut", stiff_errors::<3>(32, &TAUT, BA, 0.0)),
        (
            "spatial, taut, BA = 0",
            stiff_errors::<3>(33, &TAUT, 0.0, 0.0),
        ),
        ("spatial, slack", stiff_errors::<3>(34, &MIXED, BA, 0.0)),
        (
            "planar, payout, slack",
            stiff_errors::<2>(35, &MIXED, BA, 0.8),
        ),
    ];
    for (label, (backward, forward, residual)) in cases {
        println!(
            "stiff solve (beta 0.1 s), {label}: componentwise backward error {backward:.2e}, \
             vs dense solve {forward:.2e} (plain residual {residual:.2e})"
        );
    }
    for (label, (backward, forward, _)) in cases {
        assert!(
            backward < 1e-8 && forward < 1e-6,
            "{label}: {backward:e} {forward:e}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Factorization on the paper's tether, and its failure
// ---------------------------------------------------------------------------------------------

/// The paper's default tether (100 segments of 5.5 m, EA 6e5 N, BA 3000 N s, ISA at 3000 m,
/// drag) in a perturbed, moving, partly slack state.
fn paper_case<const D: usize>(seed: u64) -> Case<D> {
    let p = Parameters::default();
    let n = p.segments as usize;
    let l0 = p.length / n as f64;
    let mut rng = XorShift(seed);
    let chain = ElasticChain::<D>::new(
        p.chain_properties(),
        Elasticity {
            stiffness: p.axial_stiffness,
            damping: p.axial_damping,
        },
        vec![l0; n],
    );
    let mut att = Attachment::<D>::at_rest(up::<D>() * 3000.0);
    att.velocity = rng.vector::<D>(1.0);
    let mut wind = Vector::<D>::zeros();
    wind[0] = 8.0;
    wind[D - 1] = 1.0;
    let mut slant = -up::<D>();
    slant[0] = 0.3;
    let mut y = vec![0.0; 2 * D * n];
    let (mut r, mut v) = (att.position, att.velocity);
    for k in 0..n {
        let e = (slant + rng.vector::<D>(0.2)).normalize();
        let strain = if k % 7 == 3 {
            -0.02
        } else {
            rng.range(1e-4, 5e-3)
        };
        r += e * (l0 * (1.0 + strain));
        v += rng.vector::<D>(0.3);
        y[D * k..D * k + D].copy_from_slice(r.as_slice());
        y[D * n + D * k..D * n + D * k + D].copy_from_slice(v.as_slice());
    }
    Case {
        chain,
        att,
        wind,
        y,
    }
}

/// For beta from 1e-6 s to 10 s `factor` succeeds and the solves of random b are finite; at
/// beta = 0 the solve is the identity.
fn paper_factor_and_solve<const D: usize>(seed: u64) -> usize {
    let mut c = paper_case::<D>(seed);
    let dim = c.dim();
    let mut rng = XorShift(seed + 1);
    let mut checked = 0;
    for decade in -6..=1 {
        for mantissa in [1.0, 3.0] {
            let beta = mantissa * 10f64.powi(decade);
            if beta > 10.0 {
                continue;
            }
            assert!(c.factor(beta), "D = {D}: factor({beta}) failed");
            for _ in 0..3 {
                let b = random(&mut rng, dim);
                let x = c.solve(&b);
                assert!(
                    x.iter().all(|v| v.is_finite()),
                    "D = {D}, beta {beta}: solution not finite"
                );
                let m = dim / 2;
                // The position part is b_r + beta x_v.
                for i in 0..m {
                    let expected = b[i] + beta * x[m + i];
                    assert!((x[i] - expected).abs() <= 1e-12 * (1.0 + expected.abs()));
                }
            }
            checked += 1;
        }
    }
    assert!(c.factor(0.0), "D = {D}: factor(0) failed");
    let b = random(&mut rng, dim);
    let x = c.solve(&b);
    let e = x
        .iter()
        .zip(&b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        e < 1e-14,
        "D = {D}: beta = 0 solve is not the identity: {e:e}"
    );
    checked
}

#[test]
fn paper_tether_factors_from_1e_6_to_10_seconds() {
    let n2 = paper_factor_and_solve::<2>(41);
    let n3 = paper_factor_and_solve::<3>(42);
    println!("paper tether: factor and solve finite at {n2} (planar) and {n3} (spatial) steps");
}

/// A singular pivot is reported, not a panic: a massless node under a slack segment in vacuum
/// has a zero pivot block at any beta, and a NaN beta gives non-finite pivots.
#[test]
fn factor_reports_singular_pivots() {
    let mut p = props(false);
    p.linear_density = 0.0;
    p.body_mass = 0.0;
    let mut chain = ElasticChain::<3>::new(
        p,
        Elasticity {
            stiffness: EA,
            damping: BA,
        },
        vec![L0],
    );
    let att = Attachment::<3>::at_rest(up::<3>() * 15.0);
    let pos = [0.0, 0.0, 15.0 - 0.9 * L0];
    let vel = [0.0; 3];
    let mut acc = [0.0; 3];
    chain.evaluate(&att, &Vector::<3>::zeros(), &pos, &vel, &mut acc);
    chain.linearize(&att, &Vector::<3>::zeros(), &vel);
    assert!(
        !chain.factor(0.1),
        "massless slack node: factor should fail"
    );

    let mut c = case::<3>(51, &TAUT, true, BA, 0.0);
    assert!(!c.factor(f64::NAN), "NaN beta: factor should fail");
    assert!(c.factor(0.1), "factor after a failure");
}

// ---------------------------------------------------------------------------------------------
// 5. The top force's linearization (the implicit quadrature of the mean force)
// ---------------------------------------------------------------------------------------------

/// `top_force_direction` (the row of J the implicit method integrates the top force with)
/// against central differences of `top_force` along random state increments: in vacuum it is
/// the whole derivative (segment 1's spring and damper; node 0 rides with the attachment), to
/// the differences' own accuracy (~1e-9 of the force's change); with segment 1 slack it is 0,
/// as the force's own change is. Planar and spatial, with and without damping.
#[test]
fn top_force_direction_is_the_top_force_derivative() {
    fn error<const D: usize>(seed: u64, segs: &[Seg], ba: f64) -> f64 {
        let mut c = case::<D>(seed, segs, false, ba, 0.0);
        assert!(c.factor(BETA));
        let (att, dim) = (c.att, c.dim());
        let m = dim / 2;
        let mut rng = XorShift(seed ^ 0x5eed);
        let mut worst: f64 = 0.0;
        for _ in 0..4 {
            // Positions by 1e-6 of a segment, velocities by 1e-3 m/s (as `finite_difference`).
            let mut u = random(&mut rng, dim);
            u[..m].iter_mut().for_each(|x| *x *= 1e-6 * L0);
            u[m..].iter_mut().for_each(|x| *x *= 1e-3);
            let linear = c.chain.top_force_direction(&u[..m], &u[m..]);
            let y = c.y.clone();
            let mut force = |s: f64| {
                let z: Vec<f64> = y.iter().zip(&u).map(|(a, b)| a + s * b).collect();
                let _ = c.f(&z);
                c.chain.top_force(&att)
            };
            let diff = (force(1.0) - force(-1.0)) * 0.5;
            let scale = diff.amax().max(1e-9 * EA * 1e-6);
            worst = worst.max((linear - diff).amax() / scale);
        }
        worst
    }
    for (name, segs) in [
        ("taut", &TAUT),
        ("mixed", &MIXED),
        ("slack top", &SLACK_TOP),
    ] {
        for ba in [BA, 0.0] {
            let (e2, e3) = (error::<2>(7, segs, ba), error::<3>(11, segs, ba));
            println!("{name}, BA = {ba}: planar {e2:.2e}, spatial {e3:.2e}");
            // Measured 1.3e-10 to 2e-9.
            assert!(e2 < 1e-8 && e3 < 1e-8, "{name}, BA = {ba}: {e2:e} {e3:e}");
        }
    }
}
