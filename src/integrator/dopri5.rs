//! Adaptive explicit Runge-Kutta integration (Dormand-Prince 5(4)) with a projection hook.
//!
//! The stepper takes as many internal steps as its error control needs between two
//! communication points and lands exactly on the end time. After every accepted step the
//! system may project the state (the chain puts its links back to their exact lengths), and the
//! derivative is re-evaluated at the projected state, so projection never leaves a stale slope.
//! The step size proposed at the end of one call is kept for the next.

// Index loops over several arrays of one length read plainer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::{
    DEFAULT_BUDGET, IntegrationError, Memory, Method, Quadrand, QuadrandCheck, Stats, System, axpy,
    drive,
};

// Dormand-Prince 5(4) coefficients (Hairer, Norsett & Wanner, Solving ODEs I, table 5.2).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus fourth-order weights: the local error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// The Dormand-Prince stepper with its scratch space and step-size memory.
#[derive(Clone, Debug, Default)]
pub struct Dopri5 {
    k: [Vec<f64>; 7],
    /// The system's quadrand at each stage (beside `k`).
    g: [Quadrand; 7],
    stage: Vec<f64>,
    /// Scratch: a stage's weighted sum of slopes, then the error estimate.
    sum: Vec<f64>,
    scale: Vec<f64>,
    /// Step size to try first in the next call, s (0: choose one).
    pub next_step: f64,
    /// The step the error control asked for after the last accepted full step, before the
    /// stability bound of [`System::max_step`] clips it, s (0: none yet). Above the bound it
    /// says the bound, not the accuracy, set the step.
    pub accuracy_step: f64,
    /// Error ratio of the last accepted step (for the PI controller).
    pub last_error: f64,
    /// The top force's error control (see [`QuadrandCheck`]).
    pub check: QuadrandCheck,
    /// Work done so far.
    pub stats: Stats,
    /// Internal steps (accepted or rejected) still allowed; the caller refills it, for
    /// example once per communication step.
    pub budget: u64,
    /// The integral of the system's quadrand over the accepted steps since the caller last
    /// cleared it (see [`Memory::integral`]).
    pub integral: Quadrand,
}

impl Dopri5 {
    /// A stepper with no history.
    pub fn new() -> Self {
        Dopri5 {
            last_error: 1e-4,
            check: QuadrandCheck::default(),
            budget: DEFAULT_BUDGET,
            ..Default::default()
        }
    }

    fn resize(&mut self, n: usize) {
        for k in self.k.iter_mut() {
            k.resize(n, 0.0);
        }
        self.stage.resize(n, 0.0);
        self.sum.resize(n, 0.0);
        self.scale.resize(n, 0.0);
    }

    /// Integrates `y` from `t0` to `t1` with local error control to relative `tol`.
    ///
    /// On error, `y` holds the solution at the time the error reports.
    pub fn integrate<S: System>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: f64,
    ) -> Result<(), IntegrationError> {
        self.integrate_from(sys, t0, t1, y, tol, None)
    }

    /// As [`Dopri5::integrate`], with f(t0, y) and the system's quadrand there already
    /// evaluated by the caller (`f0`, not counted here) when given.
    pub fn integrate_from<S: System>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: f64,
        f0: Option<(&[f64], Quadrand)>,
    ) -> Result<(), IntegrationError> {
        drive(self, sys, t0, t1, y, tol, f0)
    }

    /// One trial step from (t, y) of size h; leaves the fifth-order result in `stage` and
    /// returns the error ratio (<= 1 accepts). Uses k[0] = f(t, y).
    fn trial<S: System>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], tol: f64) -> f64 {
        // Whole-vector passes, in the same order of operations per component as a loop over
        // the stages inside a loop over components (the same bits), without bounds checks.
        let weighted = |sum: &mut [f64], k: &[Vec<f64>], weights: &[f64]| {
            sum.iter_mut().for_each(|x| *x = 0.0);
            for (kj, a) in k.iter().zip(weights) {
                for (x, kji) in sum.iter_mut().zip(kj) {
                    *x += a * kji;
                }
            }
        };
        for s in 1..7 {
            weighted(&mut self.sum, &self.k[..s], &A[s][..s]);
            for ((st, yi), acc) in self.stage.iter_mut().zip(y).zip(&self.sum) {
                *st = yi + h * acc;
            }
            let (_, after) = self.k.split_at_mut(s);
            sys.rhs(t + C[s] * h, &self.stage, &mut after[0]);
            self.g[s] = sys.quadrand();
            self.stats.evaluations += 1;
        }
        // stage holds y5 (the seventh stage's input is the fifth-order solution).
        sys.scale(&mut self.scale);
        weighted(&mut self.sum, &self.k, &E);
        let mut worst: f64 = 0.0;
        let mut finite = true;
        for ((e, scale), next) in self.sum.iter_mut().zip(&self.scale).zip(&self.stage) {
            // The error estimate itself stays in `sum` (for `error_estimate`).
            *e *= h;
            let r = e.abs() / (tol * scale);
            finite &= !r.is_nan() && next.is_finite();
            worst = worst.max(r);
        }
        if !finite {
            return f64::INFINITY;
        }
        worst
    }

    /// Hairer's starting step: a step with an explicit Euler error estimate near the tolerance.
    fn initial_step<S: System>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
        tol: f64,
        span: f64,
    ) -> f64 {
        let n = y.len();
        sys.scale(&mut self.scale);
        let (mut d0, mut d1): (f64, f64) = (0.0, 0.0);
        for i in 0..n {
            d0 = d0.max((y[i] / self.scale[i]).abs());
            d1 = d1.max((self.k[0][i] / self.scale[i]).abs());
        }
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(span);
        for i in 0..n {
            self.stage[i] = y[i] + h0 * self.k[0][i];
        }
        let (first, rest) = self.k.split_at_mut(1);
        sys.rhs(t + h0, &self.stage, &mut rest[0]);
        self.stats.evaluations += 1;
        let mut d2: f64 = 0.0;
        for i in 0..n {
            d2 = d2.max(((rest[0][i] - first[0][i]) / self.scale[i]).abs() / h0);
        }
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (tol / d1.max(d2)).powf(0.2) * 0.1
        };
        (100.0 * h0).min(h1).min(span)
    }
}

impl Dopri5 {
    /// h times the stage quadrands weighted by `w` (the first stages' weights where `w` is
    /// shorter than the seven stages).
    fn quadrature(&self, h: f64, w: &[f64]) -> Quadrand {
        let mut sum = [0.0; 3];
        for (g, wi) in self.g.iter().zip(w) {
            axpy(h * wi, g, &mut sum);
        }
        sum
    }
}

impl<S: System> Method<S> for Dopri5 {
    fn resize(&mut self, n: usize) {
        Dopri5::resize(self, n);
    }
    fn slope(&mut self) -> &mut [f64] {
        &mut self.k[0]
    }
    fn slope_quadrand(&mut self) -> &mut Quadrand {
        &mut self.g[0]
    }
    /// The fifth-order weights (the seventh stage's row of A) on the stage values.
    fn step_integral(&self, h: f64) -> Quadrand {
        self.quadrature(h, &A[6])
    }
    /// The estimate's weights E (fifth-order less fourth-order) on the stage values.
    fn step_integral_error(&self, h: f64) -> Quadrand {
        self.quadrature(h, &E)
    }
    fn first_step(&mut self, sys: &mut S, t: f64, y: &[f64], tol: f64, span: f64) -> f64 {
        self.initial_step(sys, t, y, tol, span)
    }
    fn step_cap(&self, sys: &S) -> f64 {
        sys.max_step()
    }
    fn attempt(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], tol: f64) -> f64 {
        self.trial(sys, t, h, y, tol)
    }
    fn result(&self) -> &[f64] {
        &self.stage
    }
    fn error_estimate(&self) -> &[f64] {
        &self.sum
    }
    fn exponent(&self) -> f64 {
        0.2
    }
    /// A step taken at its full proposal was limited by accuracy (or the stability bound),
    /// not by landing: its successor is the accuracy-driven step `auto` reads.
    fn accepted_step(&mut self, h: f64, h_try: f64, next: f64) {
        if h_try >= h {
            self.accuracy_step = next;
        }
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
pub(super) mod tests {
    use super::*;

    /// y' = -y and the harmonic oscillator, against their exact solutions.
    pub(in crate::integrator) struct Oscillator;
    impl System for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
        fn scale(&self, s: &mut [f64]) {
            s.iter_mut().for_each(|x| *x = 1.0);
        }
    }

    #[test]
    fn oscillator_error_follows_tolerance() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut y = [1.0, 0.0];
            let mut st = Dopri5::new();
            for k in 0..100 {
                st.integrate(
                    &mut Oscillator,
                    k as f64 * 0.1,
                    (k + 1) as f64 * 0.1,
                    &mut y,
                    tol,
                )
                .unwrap();
            }
            let err = ((y[0] - 10f64.cos()).powi(2) + (y[1] + 10f64.sin()).powi(2)).sqrt();
            // Local error per unit step <= tol; over ten time units the global error stays
            // within a small multiple of tol * t.
            assert!(err < 20.0 * tol * 10.0, "tol {tol}: error {err}");
            assert!(err > 0.0);
        }
    }

    /// Counts: one evaluation at the start of a call, six per attempted step, one after each
    /// accepted step that is not the last (Dormand-Prince without first-same-as-last reuse,
    /// because the projection may move the state).
    #[test]
    fn evaluation_count_is_exact() {
        let mut y = [1.0, 0.0];
        let mut st = Dopri5::new();
        st.next_step = 0.25;
        st.integrate(&mut Oscillator, 0.0, 1.0, &mut y, 1e-3)
            .unwrap();
        let s = st.stats;
        assert_eq!(
            s.evaluations,
            1 + 6 * (s.accepted + s.rejected) + (s.accepted - 1)
        );
    }

    /// Under a stability bound, with a last step shortened to land on the end time, the step
    /// memory still says that the bound, not the accuracy, set the steps (accuracy_step above
    /// the bound), while the next call starts within the bound. Regression: `auto` read the
    /// clipped proposal and stayed on the explicit integrator of a stiff chain (74 instead
    /// of 50 evaluations per simulated second on the hover at tolerance 1e-7).
    #[test]
    fn step_memory_tells_a_stability_bound_from_accuracy() {
        /// The oscillator under a stability bound of 0.01 s.
        struct Capped;
        impl System for Capped {
            fn dim(&self) -> usize {
                Oscillator.dim()
            }
            fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
                Oscillator.rhs(t, y, dy);
            }
            fn scale(&self, s: &mut [f64]) {
                Oscillator.scale(s);
            }
            fn max_step(&self) -> f64 {
                0.01
            }
        }
        let mut y = [1.0, 0.0];
        let mut st = Dopri5::new();
        for k in 0..10 {
            st.integrate(
                &mut Capped,
                k as f64 * 0.105,
                (k + 1) as f64 * 0.105,
                &mut y,
                1e-3,
            )
            .unwrap();
        }
        assert!(st.accuracy_step > 0.01, "{}", st.accuracy_step);
        assert!(st.next_step <= 0.01 + 1e-15, "{}", st.next_step);
    }

    /// A tiny (but not sliver) interval, as left between an event and the end of a
    /// communication step, does not collapse the step memory. Regression: the next call
    /// started from a 1e-13 s step and the reel-in scene ended in fmi2Discard ("integration
    /// step fell to 8.5e-14 s").
    #[test]
    fn a_tiny_interval_keeps_the_step_memory() {
        let mut y = [1.0, 0.0];
        let mut st = Dopri5::new();
        st.integrate(&mut Oscillator, 0.0, 1.0, &mut y, 1e-6)
            .unwrap();
        let before = st.next_step;
        st.integrate(&mut Oscillator, 1.0, 1.0 + 1e-11, &mut y, 1e-6)
            .unwrap();
        assert!(st.next_step >= before, "{} -> {}", before, st.next_step);
        st.integrate(&mut Oscillator, 1.0 + 1e-11, 2.0, &mut y, 1e-6)
            .unwrap();
        let err = ((y[0] - 2f64.cos()).powi(2) + (y[1] + 2f64.sin()).powi(2)).sqrt();
        assert!(err < 1e-5, "{err:e}");
    }

    #[test]
    fn lands_exactly_on_end_time() {
        /// y' = 1, remembering the time of the last accepted step.
        struct Clock(f64);
        impl System for Clock {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = 1.0;
            }
            fn project(&mut self, t: f64, _y: &mut [f64]) {
                self.0 = t;
            }
            fn scale(&self, s: &mut [f64]) {
                s[0] = 1.0;
            }
        }
        let mut y = [0.0];
        let mut st = Dopri5::new();
        st.next_step = 0.07;
        let mut clock = Clock(0.0);
        st.integrate(&mut clock, 0.0, 0.3, &mut y, 1e-6).unwrap();
        assert_eq!(clock.0, 0.3);
        assert!((y[0] - 0.3).abs() < 1e-15);
    }
}
