//! How well a communication step resolved the top force (issue 10): estimates, in tolerance
//! units, of the errors of the instantaneous top force and of the step's mean force, from the
//! integrator's own error estimates, and the warning a step gives when either is large.
//!
//! The tolerance controls the state's local error. The top force is a function of the state
//! whose sensitivity can be far larger than the state's scale suggests: a rigid chain whose
//! short links whip carries a tension that swings by its own size within a step, so the
//! phase error the tolerance allows in its fast modes becomes a tension error thousands of
//! tolerances large, while the body stays within the tolerance; an elastic chain stepped
//! implicitly far beyond its axial period leaves force oscillations the error norm does not
//! see in the positions. Measured over the property run (`tests/envelope.rs`, 400 scenes,
//! 2183 doSteps against the same scene at a hundredth of the tolerance), 86 steps had the
//! top tension or the mean force off by more than 100 tolerances (up to 2.5e4); each
//! estimate below flagged all of them at 30, and 220 of the other 2097 steps too (most with
//! errors of 10 to 100 tolerances).
//!
//! - The mean force: the impulse's error estimates of the accepted steps (each method's
//!   embedded weights on the quadrand, free) summed, over tolerance x max(|mean|, weight) x
//!   the step.
//! - The top force: its change when the state moves by the error estimate of the last step
//!   taken at full size (a directional sensitivity, per unit error ratio) times the sum of
//!   the step's error ratios (a bound on the state error the step added), over tolerance x
//!   max(|F|, weight). It costs two evaluations, and is made only where the error ratios sum
//!   to at least [`SENSITIVITY_FROM`] (a doStep of many internal steps): a scene resolved in
//!   a few internal steps per communication step (the paper's hover takes one) pays nothing.

/// Error estimates of a communication step's top force, in tolerance units (error over
/// `solver.tolerance` x max(|force|, total weight)); 0 where not estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceResolution {
    /// The instantaneous top force at the step's end (`top.tension`, `top.fx/fy/fz`).
    pub force: f64,
    /// The mean top force over the step (`top.mean_fx/fy/fz`).
    pub mean: f64,
}

/// The estimate (tolerance units) from which a step warns: a factor 3 below the property
/// run's criterion of 100, the margin an order-of-magnitude estimate needs (it caught every
/// step beyond 100 there).
pub const WARN_AT: f64 = 30.0;

/// The sum of a step's error ratios from which the top force's sensitivity is measured (two
/// evaluations): below it the step added at most ten tolerances of state error. Every step
/// the property run found beyond 100 tolerances had at least this sum or a large mean-force
/// estimate.
pub const SENSITIVITY_FROM: f64 = 10.0;

impl ForceResolution {
    /// The mean force's estimate: `impulse_error` (N s, the summed error estimates) over
    /// `tol` x max(|`mean`|, `weight`) (N) x the step `h` (s).
    pub fn mean_units(impulse_error: f64, tol: f64, mean: f64, weight: f64, h: f64) -> f64 {
        impulse_error / (tol * mean.max(weight) * h)
    }

    /// The top force's estimate: the force change `change` (N) along the error estimate
    /// whose ratio was `ratio`, per unit ratio, times the step's summed ratios `error_sum`,
    /// over `tol` x max(|`force`|, `weight`) (N).
    pub fn force_units(
        change: f64,
        ratio: f64,
        error_sum: f64,
        tol: f64,
        force: f64,
        weight: f64,
    ) -> f64 {
        change / ratio.max(f64::MIN_POSITIVE) * error_sum / (tol * force.max(weight))
    }

    /// The warning for a step whose estimates reach [`WARN_AT`], with what they mean in N.
    pub fn notice(&self, tol: f64, force: f64, mean: f64, weight: f64) -> Option<String> {
        if self.force.max(self.mean) < WARN_AT {
            return None;
        }
        Some(format!(
            "the top force is resolved only to about {:.0} x solver.tolerance ({:.3e} N) and \
             the mean top force over the step to about {:.0} x ({:.3e} N), estimated from the \
             integrator's error estimates (warned from {WARN_AT}): the tether moves faster \
             than the tolerance resolves its force; a tighter solver.tolerance or a shorter \
             communication step resolves it (the body's position stays within the tolerance)",
            self.force,
            self.force * tol * force.max(weight),
            self.mean,
            self.mean * tol * mean.max(weight),
        ))
    }
}
