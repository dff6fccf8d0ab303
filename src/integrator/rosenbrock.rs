//! Linearly implicit Rosenbrock-W methods: ROS34PW2 (Rang & Angermann 2005; four stages, order
//! 3 with an embedded order-2 solution, L-stable and stiffly accurate) and ROS2 (two stages,
//! order 2, L-stable, the linearly implicit Euler step as its embedded solution).
//!
//! A W-method keeps its order for any approximation J of the Jacobian (J only decides what is
//! treated implicitly), so the chain can hand it the exact linearization of its stiff link
//! forces and leave out slow terms. A step costs one factorization of I - gamma h J and, per
//! stage, one solve and (after the first) one right-hand side: ROS34PW2 three new right-hand
//! sides and four solves, ROS2 one and two. Modes faster than 1/h are damped, not resolved,
//! and the step follows the accuracy of the motion that matters, not the fastest mode.
//!
//! Implemented in the transformed variables u_i = sum_j gamma_ij k_j (Hairer & Wanner, Solving
//! ODEs II, section IV.7), which need only solves with I - gamma h J:
//!
//! ```text
//! (I - gamma h J) u_i = gamma h f(t + alpha_i h, y + sum_j at_ij u_j) + gamma sum_j c_ij u_j
//! y_new = y + sum_j m_j u_j
//! ```
//!
//! with at = A G^-1, c = diag(1/gamma) - G^-1, m = b G^-1 (G the full lower triangular gamma
//! table). Time enters as an autonomous component with zero Jacobian column, which a W-method
//! allows.

// Index loops over several arrays of one length read plainer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::{
    Copied, DEFAULT_BUDGET, IntegrationError, Linearized, Memory, Method, Quadrand, QuadrandCheck,
    Scaled, Stats, Zero, axpy, drive, lincomb,
};

/// Most stages of a scheme here.
const S: usize = 4;

/// A Rosenbrock-W scheme in the standard form of Hairer & Wanner (A, the full lower
/// triangular gamma table G with constant diagonal, weights b and embedded weights).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scheme {
    /// Name, for logs and benchmarks.
    pub name: &'static str,
    /// Number of stages (<= 4).
    pub stages: usize,
    /// Order of the embedded solution: the local error estimate is O(h^(order + 1)).
    pub embedded_order: u32,
    a: [[f64; S]; S],
    g: [[f64; S]; S],
    b: [f64; S],
    b_embedded: [f64; S],
}

/// The diagonal of ROS34PW2's gamma table.
const G4: f64 = 4.358_665_215_084_59e-1;

/// ROS34PW2 (Rang & Angermann, BIT 45 (2005)): four stages, order 3 with an embedded order-2
/// solution, a W-method (order 3 for any Jacobian approximation), L-stable and stiffly
/// accurate.
pub const ROS34PW2: Scheme = Scheme {
    name: "ROS34PW2",
    stages: 4,
    embedded_order: 2,
    a: [
        [0.0; S],
        [8.717_330_430_169_18e-1, 0.0, 0.0, 0.0],
        [
            8.445_706_001_536_942e-1,
            -1.129_906_423_648_418_5e-1,
            0.0,
            0.0,
        ],
        [0.0, 0.0, 1.0, 0.0],
    ],
    g: [
        [G4, 0.0, 0.0, 0.0],
        [-8.717_330_430_169_18e-1, G4, 0.0, 0.0],
        [-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, G4, 0.0],
        [
            2.421_238_070_609_535e-1,
            -1.223_250_583_904_514_7,
            5.452_602_553_351_021e-1,
            G4,
        ],
    ],
    b: [
        2.421_238_070_609_535e-1,
        -1.223_250_583_904_514_7,
        1.545_260_255_335_102,
        G4,
    ],
    b_embedded: [
        3.781_090_314_581_937e-1,
        -9.604_229_221_242_318e-2,
        0.5,
        2.179_332_607_542_295e-1,
    ],
};

/// The diagonal of ROS2's gamma table, 1 - 1/sqrt(2).
const G2: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// ROS2 (Verwer, Spee, Blom & Hundsdorfer 1999, with gamma = 1 - 1/sqrt(2)): two stages,
/// order 2 for any Jacobian approximation, L-stable; the embedded solution is the linearly
/// implicit Euler step (order 1). From the W-order conditions b1 + b2 = 1, b2 a21 = 1/2,
/// gamma + b2 gamma21 = 0 and R(inf) = 0 with a21 = 1, b = (1/2, 1/2): gamma21 = -2 gamma and
/// 2 gamma^2 - 4 gamma + 1 = 0.
pub const ROS2: Scheme = Scheme {
    name: "ROS2",
    stages: 2,
    embedded_order: 1,
    a: [[0.0; S], [1.0, 0.0, 0.0, 0.0], [0.0; S], [0.0; S]],
    g: [
        [G2, 0.0, 0.0, 0.0],
        [-2.0 * G2, G2, 0.0, 0.0],
        [0.0; S],
        [0.0; S],
    ],
    b: [0.5, 0.5, 0.0, 0.0],
    b_embedded: [1.0, 0.0, 0.0, 0.0],
};

/// A scheme's coefficients in the transformed variables.
#[derive(Clone, Debug, PartialEq)]
struct Tableau {
    stages: usize,
    gamma: f64,
    /// Exponent of the step-size controller, 1 / (embedded order + 1).
    exponent: f64,
    at: [[f64; S]; S],
    c: [[f64; S]; S],
    m: [f64; S],
    /// m less the embedded method's weights: the local error estimate.
    e: [f64; S],
    alpha: [f64; S],
    /// Row sums of G, gamma_i: the weight of h f_t in stage i (for non-autonomous systems).
    gamma_sum: [f64; S],
}

impl Tableau {
    fn new(scheme: &Scheme) -> Self {
        let s = scheme.stages;
        let g = &scheme.g;
        // Inverse of the lower triangular G by forward substitution.
        let mut gi = [[0.0; S]; S];
        for j in 0..s {
            for i in j..s {
                let mut acc = if i == j { 1.0 } else { 0.0 };
                for k in j..i {
                    acc -= g[i][k] * gi[k][j];
                }
                gi[i][j] = acc / g[i][i];
            }
        }
        let mut t = Tableau {
            stages: s,
            gamma: g[0][0],
            exponent: 1.0 / (scheme.embedded_order as f64 + 1.0),
            at: [[0.0; S]; S],
            c: [[0.0; S]; S],
            m: [0.0; S],
            e: [0.0; S],
            alpha: [0.0; S],
            gamma_sum: [0.0; S],
        };
        for i in 0..s {
            for j in 0..s {
                t.at[i][j] = (0..s).map(|k| scheme.a[i][k] * gi[k][j]).sum();
                t.c[i][j] = if i == j { 0.0 } else { -gi[i][j] };
            }
            t.m[i] = (0..s).map(|k| scheme.b[k] * gi[k][i]).sum();
            let embedded: f64 = (0..s).map(|k| scheme.b_embedded[k] * gi[k][i]).sum();
            t.e[i] = t.m[i] - embedded;
            t.alpha[i] = scheme.a[i].iter().sum();
            t.gamma_sum[i] = g[i][..=i].iter().sum();
        }
        t
    }
}

/// The Rosenbrock-W stepper with its scratch space and step-size memory.
#[derive(Clone, Debug)]
pub struct Rosenbrock {
    tab: Tableau,
    u: [Vec<f64>; S],
    /// The system's quadrand at each stage, then (in `step_integral`) its stage increments.
    g: [Quadrand; S],
    /// The quadrand's linearization applied to each stage's solved increment (see
    /// [`Rosenbrock::quadrature`]).
    gu: [Quadrand; S],
    f0: Vec<f64>,
    f: Vec<f64>,
    /// df/dt at the current point, where the system gives it (`has_ft`).
    ft: Vec<f64>,
    has_ft: bool,
    stage: Vec<f64>,
    scale: Vec<f64>,
    /// Step size to try first in the next call, s (0: the whole interval).
    pub next_step: f64,
    /// Error ratio of the last accepted step (for the PI controller).
    pub last_error: f64,
    /// The top force's error control (see [`QuadrandCheck`]).
    pub check: QuadrandCheck,
    /// Work done so far.
    pub stats: Stats,
    /// Internal steps (accepted or rejected) still allowed; the caller refills it, for
    /// example once per communication step.
    pub budget: u64,
    /// Points passed since the linearization the system holds was taken there (0: taken at
    /// the current point; `age_limit` or more: take a new one at the next point).
    pub jacobian_age: u64,
    /// The most points a linearization serves now (1 to [`MAX_JACOBIAN_AGE`]): halved to
    /// below the age of one whose step was rejected, and grown by one each time one serves
    /// its full term, so a scene whose stiff modes a held Jacobian cannot follow for long (the
    /// paper's tether in 12 800 segments, omega h ~ 900) settles where it can.
    pub age_limit: u64,
    /// Factorizations in the last trial step (0 when it solved with the one held).
    factored: u64,
    /// The integral of the system's quadrand over the accepted steps since the caller last
    /// cleared it (see [`Memory::integral`]).
    pub integral: Quadrand,
}

/// The most points a linearization serves, the one it was taken at included, where the
/// system allows keeping it ([`Linearized::reuses_linearization`]); a rejected step from an
/// older one takes a new one at once. A W-method keeps its order for any Jacobian
/// approximation, so the age costs only the error constant's growth as the tensions and
/// link directions move away from the held ones. Measured on the paper's planar hover (100
/// segments, 0.1 s steps; `cargo run --release --example hover_scene -- 100 TOL`), body
/// error against the converged run at tolerance 1e-3 / 1e-6: every point 1.45e-3 / 1.48e-5
/// m; age 5 1.46e-3 / 1.51e-5; 20 1.53e-3 / 1.53e-5; 100 2.56e-3 / 5.5e-5 m. Instructions
/// per step at 1e-3 (callgrind): 306k linearizing at every point, 265k at 20 (with the
/// linearization in the saved state), and 100 saves only 1 % more.
pub const MAX_JACOBIAN_AGE: u64 = 20;

/// The first `count` stage vectors with their coefficients `coef(j)`, as [`lincomb`] takes
/// them.
fn weighted(count: usize, coef: impl Fn(usize) -> f64, stages: &[Vec<f64>]) -> [(f64, &[f64]); S] {
    let mut terms: [(f64, &[f64]); S] = [(0.0, &[]); S];
    for (j, term) in terms.iter_mut().enumerate().take(count) {
        *term = (coef(j), &stages[j]);
    }
    terms
}

impl Default for Rosenbrock {
    fn default() -> Self {
        Self::new()
    }
}

impl Rosenbrock {
    /// The stage recursion of `trial` for the quadrand as a component whose row of J is the
    /// system's [`Linearized::quadrand_direction`] G and whose column is zero (nothing
    /// depends on it; a W-method keeps its order for that J): u_i = gamma h g_i + gamma h G
    /// u_i(state) + gamma sum_j c_ij u_j, the integral sum_i w_i u_i with the weights `w`
    /// (the method's m, or its estimate's e). (The f_t term is left out: the time column of
    /// that J is zero.)
    fn quadrature(&self, h: f64, w: &[f64; S]) -> Quadrand {
        let gamma = self.tab.gamma;
        let mut u = [[0.0; 3]; S];
        let mut sum = [0.0; 3];
        for i in 0..self.tab.stages {
            let mut ui = [0.0; 3];
            axpy(gamma * h, &self.g[i], &mut ui);
            axpy(gamma * h, &self.gu[i], &mut ui);
            for j in 0..i {
                axpy(gamma * self.tab.c[i][j], &u[j], &mut ui);
            }
            axpy(w[i], &ui, &mut sum);
            u[i] = ui;
        }
        sum
    }

    /// A ROS34PW2 stepper with no history.
    pub fn new() -> Self {
        Self::with(&ROS34PW2)
    }

    /// A stepper of the given scheme with no history.
    pub fn with(scheme: &Scheme) -> Self {
        Rosenbrock {
            tab: Tableau::new(scheme),
            u: Default::default(),
            g: Default::default(),
            gu: Default::default(),
            f0: Vec::new(),
            f: Vec::new(),
            ft: Vec::new(),
            has_ft: false,
            stage: Vec::new(),
            scale: Vec::new(),
            next_step: 0.0,
            last_error: 1e-4,
            check: QuadrandCheck::default(),
            stats: Stats::default(),
            budget: DEFAULT_BUDGET,
            jacobian_age: MAX_JACOBIAN_AGE,
            age_limit: MAX_JACOBIAN_AGE,
            factored: 0,
            integral: [0.0; 3],
        }
    }

    fn resize(&mut self, n: usize) {
        for u in self.u.iter_mut() {
            u.resize(n, 0.0);
        }
        for v in [
            &mut self.f0,
            &mut self.f,
            &mut self.ft,
            &mut self.stage,
            &mut self.scale,
        ] {
            v.resize(n, 0.0);
        }
    }

    /// Integrates `y` from `t0` to `t1` with local error control to relative `tol`.
    ///
    /// On error, `y` holds the solution at the time the error reports.
    pub fn integrate<S2: Linearized>(
        &mut self,
        sys: &mut S2,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: f64,
    ) -> Result<(), IntegrationError> {
        self.integrate_from(sys, t0, t1, y, tol, None)
    }

    /// As [`Rosenbrock::integrate`], with f(t0, y) and the system's quadrand there already
    /// evaluated by the caller (`f0`, not counted here) when given; unless the integrator keeps its held linearization at t0
    /// ([`Rosenbrock::keeps_linearization`]), the system's last evaluation must be that one
    /// (a fresh linearization reads it).
    pub fn integrate_from<S2: Linearized>(
        &mut self,
        sys: &mut S2,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: f64,
        f0: Option<(&[f64], Quadrand)>,
    ) -> Result<(), IntegrationError> {
        drive(self, sys, t0, t1, y, tol, f0)
    }

    /// Whether the next point keeps the linearization the system holds (it is young enough
    /// and the system allows it there).
    pub fn keeps_linearization<S2: Linearized>(&self, sys: &S2) -> bool {
        self.young() && sys.reuses_linearization()
    }

    /// Whether the held linearization may serve one more point by its age.
    fn young(&self) -> bool {
        self.jacobian_age + 1 < self.age_limit
    }

    /// One trial step from (t, y) of size h; leaves the result in `stage` and returns the
    /// error ratio (<= 1 accepts). Uses f0 = f(t, y) and the linearization at (t, y).
    fn trial<S2: Linearized>(&mut self, sys: &mut S2, t: f64, h: f64, y: &[f64], tol: f64) -> f64 {
        let gamma = self.tab.gamma;
        self.factored = 0;
        if !sys.factored_for(gamma * h) {
            self.factored = 1;
            if !sys.factor(gamma * h) {
                return f64::INFINITY;
            }
        }
        // Each combination is one pass over the components, summing the stages in order
        // (see `lincomb`), without bounds checks in the inner loops.
        for i in 0..self.tab.stages {
            if i > 0 {
                let terms = weighted(i, |j| self.tab.at[i][j], &self.u);
                lincomb(&mut self.stage, Copied(y), &terms[..i]);
                sys.rhs(t + self.tab.alpha[i] * h, &self.stage, &mut self.f);
                self.g[i] = sys.quadrand();
                self.stats.evaluations += 1;
            }
            let (done, rest) = self.u.split_at_mut(i);
            let ui = &mut rest[0];
            let f = if i == 0 { &self.f0 } else { &self.f };
            let terms = weighted(i, |j| gamma * self.tab.c[i][j], done);
            lincomb(ui, Scaled(gamma * h, f), &terms[..i]);
            if self.has_ft {
                // Non-autonomous: the stage carries gamma_i h f_t (Hairer & Wanner IV.7.25),
                // scaled by gamma h like the rest of the right-hand side.
                let w = gamma * self.tab.gamma_sum[i] * h * h;
                for (u, ft) in ui.iter_mut().zip(&self.ft) {
                    *u += w * ft;
                }
            }
            sys.solve(ui);
            self.gu[i] = sys.quadrand_direction(ui);
        }
        sys.scale(&mut self.scale);
        // The solution into `stage`, the error estimate into `f` (free now).
        let stages = self.tab.stages;
        let terms = weighted(stages, |j| self.tab.m[j], &self.u);
        lincomb(&mut self.stage, Copied(y), &terms[..stages]);
        let terms = weighted(stages, |j| self.tab.e[j], &self.u);
        lincomb(&mut self.f, Zero, &terms[..stages]);
        let mut worst: f64 = 0.0;
        let mut finite = true;
        for ((next, err), scale) in self.stage.iter().zip(&self.f).zip(&self.scale) {
            let r = err.abs() / (tol * scale);
            finite &= !r.is_nan() && next.is_finite();
            worst = worst.max(r);
        }
        if !finite {
            return f64::INFINITY;
        }
        worst
    }
}

impl<S: Linearized> Method<S> for Rosenbrock {
    fn resize(&mut self, n: usize) {
        Rosenbrock::resize(self, n);
    }
    fn slope(&mut self) -> &mut [f64] {
        &mut self.f0
    }
    fn slope_quadrand(&mut self) -> &mut Quadrand {
        &mut self.g[0]
    }
    /// The stage recursion of `trial` for the quadrand ([`Rosenbrock::quadrature`] with the
    /// weights m).
    fn step_integral(&self, h: f64) -> Quadrand {
        self.quadrature(h, &self.tab.m)
    }
    /// The same recursion with the estimate's weights (m less the embedded method's).
    fn step_integral_error(&self, h: f64) -> Quadrand {
        self.quadrature(h, &self.tab.e)
    }
    /// Linearizes at the new point, or keeps the linearization held while it is young
    /// enough and the system allows it.
    fn at_point(&mut self, sys: &mut S, t: f64, y: &[f64]) {
        // Asked once: the system's answer costs a pass over the chain.
        let reusable = sys.reuses_linearization();
        if self.young() && reusable {
            self.jacobian_age += 1;
        } else {
            if reusable && self.jacobian_age + 1 == self.age_limit {
                // The held one served its full term without a rejection.
                self.age_limit = (self.age_limit + 1).min(MAX_JACOBIAN_AGE);
            }
            sys.linearize(t, y, &self.f0);
            self.stats.linearizations += 1;
            self.jacobian_age = 0;
        }
        self.has_ft = sys.time_derivative(t, y, &self.f0, &mut self.ft);
        if self.has_ft {
            self.stats.evaluations += 1;
        }
    }
    /// A step rejected with a linearization from an earlier point: the retry linearizes at
    /// this one (after evaluating f here again, which the linearization is taken from).
    fn rejected_at(&mut self, sys: &mut S, t: f64, y: &[f64]) {
        if self.jacobian_age > 0 {
            self.age_limit = (self.jacobian_age / 2).max(1);
            sys.rhs(t, y, &mut self.f0);
            self.stats.evaluations += 1;
            self.jacobian_age = MAX_JACOBIAN_AGE;
            self.at_point(sys, t, y);
        }
    }
    /// The whole span: the implicit method's step follows the accuracy of the slow motion,
    /// and a rejection shortens it.
    fn first_step(&mut self, _sys: &mut S, _t: f64, _y: &[f64], _tol: f64, span: f64) -> f64 {
        span
    }
    fn attempt(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], tol: f64) -> f64 {
        self.trial(sys, t, h, y, tol)
    }
    fn result(&self) -> &[f64] {
        &self.stage
    }
    fn error_estimate(&self) -> &[f64] {
        &self.f
    }
    fn exponent(&self) -> f64 {
        self.tab.exponent
    }
    fn factorizations_per_attempt(&self) -> u64 {
        self.factored
    }
    fn memory(&mut self) -> Memory<'_> {
        Memory {
            next_step: &mut self.next_step,
            last_error: &mut self.last_error,
            stats: &mut self.stats,
            budget: &mut self.budget,
            integral: &mut self.integral,
            check: &mut self.check,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::System;

    /// y' = A y with a stiff and a slow oscillatory block; the solves use the exact Jacobian.
    struct Linear {
        stiff: f64,
        beta: f64,
    }

    /// y' = -y + sin(3 t) + y^2 / 4 (non-autonomous and nonlinear), solved with a wrong
    /// Jacobian: `jac` times the true linear part -1 (0: no Jacobian at all).
    struct Forced {
        jac: f64,
        beta: f64,
    }
    impl System for Forced {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = -y[0] + (3.0 * t).sin() + 0.25 * y[0] * y[0];
        }
        fn scale(&self, s: &mut [f64]) {
            s[0] = 1.0;
        }
    }
    impl Linearized for Forced {
        fn linearize(&mut self, _t: f64, _y: &[f64], _dy: &[f64]) {}
        fn factor(&mut self, beta: f64) -> bool {
            self.beta = beta;
            true
        }
        fn solve(&mut self, x: &mut [f64]) {
            x[0] /= 1.0 + self.beta * self.jac;
        }
    }

    /// The W property the chain relies on: the order holds with any Jacobian approximation
    /// (none, half, the exact linear part without the nonlinear term) and with time entering
    /// only through f (the stage times alpha_i h). Reference: the same problem with 1e5
    /// steps of ROS34PW2 (error below 1e-15).
    #[test]
    fn order_holds_for_any_jacobian_and_forcing() {
        let run = |scheme: &Scheme, jac: f64, steps: usize| {
            let mut sys = Forced { jac, beta: 0.0 };
            let mut y = [0.5];
            let mut st = Rosenbrock::with(scheme);
            let h = 2.0 / steps as f64;
            for k in 0..steps {
                st.next_step = h;
                st.integrate(&mut sys, k as f64 * h, (k + 1) as f64 * h, &mut y, 1e3)
                    .unwrap();
            }
            y[0]
        };
        let exact = run(&ROS34PW2, 1.0, 100_000);
        for (scheme, expected) in [(ROS34PW2, 3.0), (ROS2, 2.0)] {
            for jac in [0.0, 0.5, 1.0] {
                let (e1, e2) = (
                    (run(&scheme, jac, 40) - exact).abs(),
                    (run(&scheme, jac, 80) - exact).abs(),
                );
                let order = (e1 / e2).log2();
                // At least the method's order (a lucky J may cancel the leading error term).
                assert!(
                    order > expected - 0.25,
                    "{} with J = {jac} x exact: order {order} ({e1:e}, {e2:e})",
                    scheme.name
                );
            }
        }
    }
    impl System for Linear {
        fn dim(&self) -> usize {
            3
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -y[0];
            dy[2] = -self.stiff * (y[2] - y[0]);
        }
        fn scale(&self, s: &mut [f64]) {
            s.iter_mut().for_each(|x| *x = 1.0);
        }
    }
    impl Linearized for Linear {
        fn linearize(&mut self, _t: f64, _y: &[f64], _dy: &[f64]) {}
        fn factor(&mut self, beta: f64) -> bool {
            self.beta = beta;
            true
        }
        fn solve(&mut self, x: &mut [f64]) {
            // (I - beta A) z = x with A = [[0,1,0],[-1,0,0],[s,0,-s]].
            let b = self.beta;
            let det = 1.0 + b * b;
            let z0 = (x[0] + b * x[1]) / det;
            let z1 = (x[1] - b * x[0]) / det;
            let z2 = (x[2] + b * self.stiff * z0) / (1.0 + b * self.stiff);
            x[0] = z0;
            x[1] = z1;
            x[2] = z2;
        }
    }

    /// Residuals of a scheme's W-order conditions up to order 3 for weights `b` (Steihaug &
    /// Wolfbrandt 1979; Hairer & Wanner IV.7): with alpha = A 1, g = G 1 (the diagonal
    /// included), b 1 - 1; b alpha - 1/2, b g; b alpha^2 - 1/3, b A alpha - 1/6, b A g,
    /// b G alpha, b G g. An order-p W-method satisfies those of order <= p for any J; with the
    /// exact Jacobian only their sums per classical tree must vanish (b (alpha + g) - 1/2 and
    /// the sum of the last four); with J - f_y = O(h) the classical ones and b g.
    fn w_residuals(sc: &Scheme, b: &[f64; S]) -> [f64; 8] {
        let n = sc.stages;
        let alpha: Vec<f64> = (0..n).map(|i| sc.a[i].iter().sum()).collect();
        let g: Vec<f64> = (0..n).map(|i| sc.g[i].iter().sum()).collect();
        let dot = |x: &[f64]| -> f64 { (0..n).map(|i| b[i] * x[i]).sum() };
        let times = |m: &[[f64; S]; S], x: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| (0..n).map(|j| m[i][j] * x[j]).sum())
                .collect()
        };
        let sq: Vec<f64> = alpha.iter().map(|a| a * a).collect();
        [
            dot(&[1.0; S][..n]) - 1.0,
            dot(&alpha) - 0.5,
            dot(&g),
            dot(&sq) - 1.0 / 3.0,
            dot(&times(&sc.a, &alpha)) - 1.0 / 6.0,
            dot(&times(&sc.a, &g)),
            dot(&times(&sc.g, &alpha)),
            dot(&times(&sc.g, &g)),
        ]
    }

    /// The stability function at infinity, R(inf) = 1 - b (A + G)^-1 1, for weights `b`.
    fn r_inf(sc: &Scheme, b: &[f64; S]) -> f64 {
        let mut x = [0.0; S];
        for i in 0..sc.stages {
            let below: f64 = (0..i).map(|j| (sc.a[i][j] + sc.g[i][j]) * x[j]).sum();
            x[i] = (1.0 - below) / sc.g[i][i];
        }
        1.0 - (0..sc.stages).map(|i| b[i] * x[i]).sum::<f64>()
    }

    /// The tables as published: each scheme's W-order, its classical order, R(inf) of the
    /// solution and of the embedded one, and stiff accuracy where claimed.
    #[test]
    fn order_conditions_and_stability() {
        let zero = |r: &[f64], what: &str| {
            for (k, x) in r.iter().enumerate() {
                assert!(x.abs() < 1e-15, "{what}: condition {k} off by {x:e}");
            }
        };
        // ROS34PW2: W-order 3, embedded W-order 2, L-stable (embedded R(inf) 0.48, as PETSc
        // states), stiffly accurate (the last row of A + G is b).
        zero(&w_residuals(&ROS34PW2, &ROS34PW2.b), "ROS34PW2");
        zero(
            &w_residuals(&ROS34PW2, &ROS34PW2.b_embedded)[..3],
            "ROS34PW2 embedded",
        );
        assert!(r_inf(&ROS34PW2, &ROS34PW2.b).abs() < 1e-14);
        assert!((r_inf(&ROS34PW2, &ROS34PW2.b_embedded) + 0.478_349_767).abs() < 1e-8);
        let (a, g, b) = (ROS34PW2.a, ROS34PW2.g, ROS34PW2.b);
        for j in 0..S {
            assert!(
                (a[3][j] + g[3][j] - b[j]).abs() < 1e-14,
                "stiffly accurate {j}"
            );
        }
        assert_eq!(Tableau::new(&ROS34PW2).alpha[3], 1.0);
        // ROS2: W-order 2, L-stable; the embedded Euler step W-order 1.
        zero(&w_residuals(&ROS2, &ROS2.b)[..3], "ROS2");
        zero(&w_residuals(&ROS2, &ROS2.b_embedded)[..1], "ROS2 embedded");
        assert!(r_inf(&ROS2, &ROS2.b).abs() < 1e-14);
        for sc in [ROS34PW2, ROS2] {
            assert_eq!(sc.g[0][0], Tableau::new(&sc).gamma, "{}", sc.name);
            for i in 0..sc.stages {
                assert_eq!(sc.g[i][i], sc.g[0][0], "{}: constant diagonal", sc.name);
            }
        }
    }

    /// Why no scheme here saves ROS34PW2's fourth stage: no three-stage method is a W-method
    /// of order 3. With J = 0 the scheme is the explicit method (A, b), so A, b must be of
    /// order 3 (b3 a32 c2 = 1/6 with alpha = (0, c2, c3)); then b A g = 0 forces
    /// g21 = -3 gamma c2, b G alpha = 0 forces g32 = -gamma / (2 b3 c2), b g = 0 fixes g31,
    /// and b G g = b3 g32 g21 - gamma^2 = gamma^2 / 2, never 0. Checked on two third-order
    /// explicit methods (Kutta's and Heun's) with ROS34PW2's gamma.
    #[test]
    fn no_three_stage_w_method_of_order_3() {
        let gamma = G4;
        // (c2, c3, a32, b): a31 = c3 - a32.
        for (c2, c3, a32, b) in [
            (0.5, 1.0, 2.0, [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0]),
            (1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, [0.25, 0.0, 0.75]),
        ] {
            let g21 = -3.0 * gamma * c2;
            let g32 = -gamma / (2.0 * b[2] * c2);
            let g31 = (-gamma - b[1] * g21) / b[2] - g32;
            let sc = Scheme {
                name: "three stages",
                stages: 3,
                embedded_order: 2,
                a: [
                    [0.0; S],
                    [c2, 0.0, 0.0, 0.0],
                    [c3 - a32, a32, 0.0, 0.0],
                    [0.0; S],
                ],
                g: [
                    [gamma, 0.0, 0.0, 0.0],
                    [g21, gamma, 0.0, 0.0],
                    [g31, g32, gamma, 0.0],
                    [0.0; S],
                ],
                b: [b[0], b[1], b[2], 0.0],
                b_embedded: [1.0, 0.0, 0.0, 0.0],
            };
            let r = w_residuals(&sc, &sc.b);
            for (k, x) in r[..7].iter().enumerate() {
                assert!(x.abs() < 1e-14, "c2 = {c2}: condition {k} off by {x:e}");
            }
            assert!(
                (r[7] - 0.5 * gamma * gamma).abs() < 1e-14,
                "b G g = {} for c2 = {c2}",
                r[7]
            );
        }
    }

    /// Order 3 (ROS34PW2) and 2 (ROS2): halving a fixed step divides the error at t = 1 by
    /// about 8 and 4.
    #[test]
    fn convergence_orders() {
        for (scheme, expected) in [(ROS34PW2, 3.0), (ROS2, 2.0)] {
            let run = |steps: usize| {
                let mut sys = Linear {
                    stiff: 0.0,
                    beta: 0.0,
                };
                let mut y = [1.0, 0.0, 0.0];
                let mut st = Rosenbrock::with(&scheme);
                for k in 0..steps {
                    let h = 1.0 / steps as f64;
                    st.next_step = h;
                    st.integrate(&mut sys, k as f64 * h, (k + 1) as f64 * h, &mut y, 1e3)
                        .unwrap();
                }
                ((y[0] - 1f64.cos()).powi(2) + (y[1] + 1f64.sin()).powi(2)).sqrt()
            };
            let (e1, e2) = (run(20), run(40));
            let order = (e1 / e2).log2();
            assert!(
                (order - expected).abs() < 0.2,
                "{}: order {order}: {e1:e} {e2:e}",
                scheme.name
            );
        }
    }

    /// A mode with stiffness 1e8 and communication steps of 0.1 s: stable, the slow part
    /// accurate, the stiff component on its slow manifold, and about as many steps as with
    /// a stiffness of 1 (an explicit method would need 1e8 times more).
    #[test]
    fn stiff_mode_is_damped_not_resolved() {
        let run = |stiff: f64| {
            let mut sys = Linear { stiff, beta: 0.0 };
            let mut y = [1.0, 0.0, 1.0];
            let mut st = Rosenbrock::new();
            for k in 0..100 {
                st.integrate(&mut sys, k as f64 * 0.1, (k + 1) as f64 * 0.1, &mut y, 1e-6)
                    .unwrap();
            }
            let err = ((y[0] - 10f64.cos()).powi(2) + (y[1] + 10f64.sin()).powi(2)).sqrt();
            (err, y, st.stats)
        };
        let (err, y, stiff) = run(1e8);
        let (_, _, mild) = run(1.0);
        assert!(err < 1e-4, "slow error {err:e}");
        assert!(
            (y[2] - y[0]).abs() < 1e-7,
            "stiff component off its manifold"
        );
        assert!(
            stiff.accepted + stiff.rejected < 2 * (mild.accepted + mild.rejected),
            "{stiff:?} vs {mild:?}"
        );
    }

    /// Counts: one evaluation at the start of a call, three per attempted step, one after each
    /// accepted step that is not the last.
    #[test]
    fn evaluation_count_is_exact() {
        let mut sys = Linear {
            stiff: 10.0,
            beta: 0.0,
        };
        let mut y = [1.0, 0.0, 0.0];
        let mut st = Rosenbrock::new();
        st.next_step = 0.25;
        st.integrate(&mut sys, 0.0, 3.0, &mut y, 1e-6).unwrap();
        let s = st.stats;
        assert!(s.accepted > 1);
        assert_eq!(
            s.evaluations,
            1 + 3 * (s.accepted + s.rejected) + (s.accepted - 1)
        );
    }
}
