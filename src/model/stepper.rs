//! The integrators of a dynamic tether level and the rule that picks one per communication
//! step (`solver.method`): the one driver every dynamic level shares.

use crate::bytes::{ByteReader, ByteWriter};
use crate::integrator::{
    self as integrator, Dopri5, IntegrationError, Linearized, Quadrand, QuadrandCheck, Rosenbrock,
    Stats, rosenbrock,
};
use crate::params::{Parameters, SolverMethod};

/// What the caller knows of the first point of an integration: its slope f(t0, y0), and the
/// system's largest explicit step (s) and fastest transverse mode (rad/s) there.
#[derive(Clone, Copy, Debug)]
pub struct Start<'a> {
    /// f(t0, y0).
    pub slope: &'a [f64],
    /// The system's quadrand at (t0, y0) (see [`crate::integrator::System::quadrand`]).
    pub quadrand: Quadrand,
    /// [`crate::integrator::System::max_step`] at the point, s.
    pub max_step: f64,
    /// The fastest transverse mode there, rad/s.
    pub omega: f64,
}

impl Start<'static> {
    /// No first point known.
    pub const NONE: Start<'static> = Start {
        slope: &[],
        quadrand: [0.0; 3],
        max_step: 0.0,
        omega: 0.0,
    };
}

/// The integrators of an engine and the rule that picks one (`solver.method`).
#[derive(Clone, Debug)]
pub struct Stepper {
    method: SolverMethod,
    explicit: Dopri5,
    implicit: Rosenbrock,
    /// Evaluations made to choose (Auto).
    choosing: u64,
    /// The integrator Auto used last (its step memory decides the next choice).
    last_explicit: Option<bool>,
    f0: Vec<f64>,
    /// The system's quadrand beside `f0`.
    g0: Quadrand,
}

/// From this `solver.tolerance` up the implicit integrator uses ROS2 (two stages, order 2),
/// below it ROS34PW2 (four stages, order 3). On the paper's hover (100 segments, 0.1 s steps)
/// ROS2 takes one step per communication step up to here (2 evaluations, body within 1.2 mm of
/// the converged solution) where ROS34PW2 takes one of 4 evaluations; at 1e-6 ROS2 needs 57
/// evaluations per simulated second to ROS34PW2's 40, and at 1e-7 147 to 43.
///
/// Where ROS34PW2 would be cheaper at equal accuracy (issue 13, `examples/peer_accuracy.rs`
/// and the bench scenes at 100 segments, each scheme forced at each tolerance): on the MoorDyn
/// peer's hover (constant density, body error against 400 segments at 1e-9 over 400..600 s,
/// of which 4.0e-4 m is the 100-segment discretization) ROS34PW2 at 1e-4 is within the peer's
/// 5e-4 m (4.00e-4, 4 evaluations and 301k instructions per step) for 11 % less than at 1e-6
/// (4.03e-4, 5 evaluations, 340k: its step's end no longer continues the inputs closely
/// enough to start the next), where ROS2 stays at 1.48e-3 m down to 1e-5 and needs 3e-7 (89
/// evaluations per simulated second). But on the drop (against 100 segments at 1e-9) ROS2 at
/// 1e-4 is 9.1e-4 m off for 295 evaluations per simulated second where ROS34PW2 is 8.7e-3 m
/// off for 152 and 3.7e-3 m for 313 at 1e-5, and on the station keeping and the tow the
/// discretization error hides the difference while ROS34PW2 costs 1.5 times the CPU: so the
/// switch stays here. A three-stage scheme saves a stage but cannot be a W-method of order 3
/// (no three-stage one is); ROS3Pw (Rang & Angermann 2005; W-order 2, R(inf) = -0.73) at 1e-4
/// met the hover's 5e-4 m with 246k-255k instructions per step only with the Jacobian held
/// for at most 5-10 points (5.3e-4 m at 20), took 2.8 steps per communication step at 1e-6,
/// was 5.8e-2 m off on the drop at 1e-4 and left the tow's top tension 1.1e-4 off after the
/// gust (ROS34PW2 3.1e-5).
pub const ROS2_FROM_TOLERANCE: f64 = 1e-5;

impl Stepper {
    /// The integrators for a method and tolerance, with empty step memories.
    pub fn new(method: SolverMethod, tolerance: f64) -> Self {
        let scheme = if tolerance >= ROS2_FROM_TOLERANCE {
            &rosenbrock::ROS2
        } else {
            &rosenbrock::ROS34PW2
        };
        Stepper {
            method,
            explicit: Dopri5::new(),
            implicit: Rosenbrock::with(scheme),
            choosing: 0,
            last_explicit: None,
            f0: Vec::new(),
            g0: [0.0; 3],
        }
    }

    /// Integrates `y` from `t0` to `t1` (s) with the integrator `solver.method` selects,
    /// with the slope at the first point handed in where the caller has it (`start`;
    /// [`Start::NONE`] otherwise). It is used where nothing else at that point needs the
    /// system's own last evaluation: by the implicit integrator when it keeps its held
    /// linearization there (the explicit one's step bound, and a fresh linearization, read
    /// the evaluation, so they get one).
    pub fn integrate<S: Linearized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: f64,
        start: Start<'_>,
    ) -> Result<(), IntegrationError> {
        let given = !y.is_empty() && start.slope.len() == y.len();
        match self.method {
            SolverMethod::Explicit => self.explicit.integrate(sys, t0, t1, y, tol),
            SolverMethod::Implicit => {
                let slope = (given && self.implicit.keeps_linearization(sys))
                    .then_some((start.slope, start.quadrand));
                self.implicit.integrate_from(sys, t0, t1, y, tol, slope)
            }
            SolverMethod::Auto => {
                if t1 <= t0 {
                    return Ok(());
                }
                // The choice depends on the state and the step-size memories alone (so a
                // restored state replays it).
                let cap = if given {
                    start.max_step
                } else {
                    self.evaluate_start(sys, t0, y);
                    sys.max_step()
                };
                let explicit = self.explicit_is_cheaper(cap, t1 - t0);
                self.last_explicit = Some(explicit);
                if explicit {
                    // The implicit integrator linearizes afresh when it is next used.
                    self.implicit.jacobian_age = rosenbrock::MAX_JACOBIAN_AGE;
                    if given {
                        self.evaluate_start(sys, t0, y);
                    }
                    self.explicit
                        .integrate_from(sys, t0, t1, y, tol, Some((&self.f0, self.g0)))
                } else {
                    let slope = if !given {
                        (&self.f0[..], self.g0)
                    } else if self.implicit.keeps_linearization(sys) {
                        (start.slope, start.quadrand)
                    } else {
                        self.evaluate_start(sys, t0, y);
                        (&self.f0[..], self.g0)
                    };
                    self.implicit
                        .integrate_from(sys, t0, t1, y, tol, Some(slope))
                }
            }
        }
    }

    /// Evaluates f(t0, y) into `f0` (counted as choosing work).
    fn evaluate_start<S: Linearized>(&mut self, sys: &mut S, t0: f64, y: &[f64]) {
        self.f0.resize(y.len(), 0.0);
        sys.rhs(t0, y, &mut self.f0);
        self.g0 = sys.quadrand();
        self.choosing += 1;
    }

    /// The integral of the system's quadrand over the steps both integrators accepted since
    /// the last call (units of the quadrand times s), and clears it.
    pub fn take_integral(&mut self) -> Quadrand {
        let (a, b) = (self.explicit.integral, self.implicit.integral);
        self.explicit.integral = [0.0; 3];
        self.implicit.integral = [0.0; 3];
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }

    /// Adds `impulse` (units of the quadrand times s) to the integral that
    /// [`Stepper::take_integral`] returns next: an impulse the system's quadrand took outside
    /// the integrators (a projection's).
    pub fn add_integral(&mut self, impulse: Quadrand) {
        for (a, b) in self.explicit.integral.iter_mut().zip(impulse) {
            *a += b;
        }
    }

    /// Counts an evaluation made for the integration outside the integrators (the one at a
    /// step's end that the next step starts from).
    pub fn count_evaluation(&mut self) {
        self.choosing += 1;
    }

    /// Whether the explicit integrator is the better one for a step of `span` (s) when its
    /// stability bound is `cap` (s): when the bound allows the whole step, or when the
    /// integrator used last asks for a step within the bound (the tolerance, not the fast
    /// modes, limits the step: there the explicit integrator's higher order wins; for the
    /// explicit one this is the step its error control asked for before the bound clipped
    /// it). Otherwise the fast modes would limit it and the implicit one is used.
    fn explicit_is_cheaper(&self, cap: f64, span: f64) -> bool {
        let within = |h: f64| h > 0.0 && h <= cap;
        cap >= span
            || match self.last_explicit {
                Some(true) => within(self.explicit.accuracy_step),
                Some(false) => within(self.implicit.next_step),
                None => false,
            }
    }

    /// Work done by both integrators.
    pub fn stats(&self) -> Stats {
        let (a, b) = (self.explicit.stats, self.implicit.stats);
        Stats {
            evaluations: a.evaluations + b.evaluations + self.choosing,
            accepted: a.accepted + b.accepted,
            rejected: a.rejected + b.rejected,
            linearizations: a.linearizations + b.linearizations,
        }
    }

    /// Appends the step memories and counters to a serialized state.
    pub fn encode(&self, w: &mut ByteWriter) {
        for (next, last, s) in [
            (
                self.explicit.next_step,
                self.explicit.last_error,
                self.explicit.stats,
            ),
            (
                self.implicit.next_step,
                self.implicit.last_error,
                self.implicit.stats,
            ),
        ] {
            w.f64(next);
            w.f64(last);
            for c in [s.evaluations, s.accepted, s.rejected, s.linearizations] {
                w.u64(c);
            }
        }
        w.u64(self.choosing);
        w.u64(self.implicit.jacobian_age);
        w.u64(self.implicit.age_limit);
        w.f64(self.explicit.accuracy_step);
        w.u64(match self.last_explicit {
            None => 0,
            Some(false) => 1,
            Some(true) => 2,
        });
        for check in [self.explicit.check, self.implicit.check] {
            w.f64(check.gain);
            w.u64(check.unchecked);
        }
    }

    /// Reads step memories and counters back.
    pub fn decode(params: &Parameters, r: &mut ByteReader) -> Result<Self, String> {
        let mut st = Stepper::new(params.method, params.tolerance);
        let read = |r: &mut ByteReader| -> Result<(f64, f64, Stats), String> {
            let (next, last) = (r.f64()?, r.f64()?);
            if !(next.is_finite() && next >= 0.0 && last.is_finite() && last > 0.0) {
                return Err("step-size memory out of range".into());
            }
            let stats = Stats {
                evaluations: r.u64()?,
                accepted: r.u64()?,
                rejected: r.u64()?,
                linearizations: r.u64()?,
            };
            Ok((next, last, stats))
        };
        (
            st.explicit.next_step,
            st.explicit.last_error,
            st.explicit.stats,
        ) = read(r)?;
        (
            st.implicit.next_step,
            st.implicit.last_error,
            st.implicit.stats,
        ) = read(r)?;
        st.choosing = r.u64()?;
        st.implicit.jacobian_age = r.u64()?;
        st.implicit.age_limit = r.u64()?;
        if !(1..=rosenbrock::MAX_JACOBIAN_AGE).contains(&st.implicit.age_limit) {
            return Err("linearization age limit out of range".into());
        }
        st.explicit.accuracy_step = r.f64()?;
        if !(st.explicit.accuracy_step.is_finite() && st.explicit.accuracy_step >= 0.0) {
            return Err("step-size memory out of range".into());
        }
        st.last_explicit = match r.u64()? {
            0 => None,
            1 => Some(false),
            2 => Some(true),
            x => return Err(format!("integrator choice {x} is not one")),
        };
        for check in [&mut st.explicit.check, &mut st.implicit.check] {
            let (gain, unchecked) = (r.f64()?, r.u64()?);
            if gain.is_nan() || gain < 0.0 || unchecked >= integrator::CHECK_EVERY {
                return Err("top-force check memory out of range".into());
            }
            *check = QuadrandCheck { gain, unchecked };
        }
        Ok(st)
    }

    /// Sets the step budget of both integrators.
    pub fn set_budget(&mut self, budget: u64) {
        self.explicit.budget = budget;
        self.implicit.budget = budget;
    }
}
