//! One tether simulation, free of FMI types: parameters and inputs in, outputs out, stepped
//! between communication points. The FMI boundary wraps exactly one of these per instance.

use nalgebra::{Matrix3, Vector3};

use crate::bytes::{ByteReader, ByteWriter};
use crate::error::ModelError;
use crate::integrator::{
    Dopri5, IntegrationError, Linearized, Rosenbrock, Stats, System, rosenbrock,
};
use crate::params::{InitMode, Parameters, SolverMethod};
use crate::payout::{Event, Winch};
use crate::physics::chain::{Attachment, Chain, Vector};
use crate::physics::equilibrium;

/// The airship's motion and the air, at one communication point (inertial frame, z up).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// Attachment position, m.
    pub position: Vector3<f64>,
    /// Attachment velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Attachment acceleration, m/s^2.
    pub acceleration: Vector3<f64>,
    /// Uniform wind (air velocity), m/s.
    pub wind: Vector3<f64>,
    /// Winch payout speed, m/s (> 0 pays out).
    pub winch_rate: f64,
}

impl Inputs {
    /// Appends the inputs to a serialized FMU state.
    pub fn encode(&self, w: &mut ByteWriter) {
        for v in [self.position, self.velocity, self.acceleration, self.wind] {
            v.iter().for_each(|&x| w.f64(x));
        }
        w.f64(self.winch_rate);
    }

    /// Reads inputs back, refusing non-finite values.
    pub fn decode(r: &mut ByteReader) -> Result<Self, String> {
        let mut v = [0.0; 13];
        for x in v.iter_mut() {
            *x = r.f64()?;
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err("inputs must be finite".into());
        }
        Ok(Inputs {
            position: Vector3::new(v[0], v[1], v[2]),
            velocity: Vector3::new(v[3], v[4], v[5]),
            acceleration: Vector3::new(v[6], v[7], v[8]),
            wind: Vector3::new(v[9], v[10], v[11]),
            winch_rate: v[12],
        })
    }
}

/// What the FMU reports at a communication point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// End body position, m.
    pub body_position: Vector3<f64>,
    /// End body velocity, m/s.
    pub body_velocity: Vector3<f64>,
    /// Force of the tether on the airship at the attachment, N.
    pub top_force: Vector3<f64>,
    /// Its magnitude, N.
    pub top_tension: f64,
    /// Deployed length, m.
    pub length: f64,
    /// Smallest link tension, N (< 0: the rigid model pushes).
    pub min_tension: f64,
}

/// Time derivatives of the outputs (fmi2GetRealOutputDerivatives, order 1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OutputRates {
    /// d(body position)/dt, m/s.
    pub body_velocity: Vector3<f64>,
    /// d(body velocity)/dt, m/s^2.
    pub body_acceleration: Vector3<f64>,
    /// d(top force)/dt, N/s.
    pub top_force: Vector3<f64>,
    /// d(top tension)/dt, N/s.
    pub top_tension: f64,
    /// d(deployed length)/dt, m/s.
    pub length: f64,
    /// d(smallest link tension)/dt, N/s (where the smallest link does not change).
    pub min_tension: f64,
}

/// Moves every node of a flat position vector by `delta` (m).
fn translate<const D: usize>(pos: &mut [f64], delta: &Vector<D>) {
    if delta.iter().all(|&d| d == 0.0) {
        return;
    }
    for node in pos.chunks_exact_mut(D) {
        for (x, d) in node.iter_mut().zip(delta.iter()) {
            *x += d;
        }
    }
}

/// Maps a 3-D vector into the model's space (planar: (x, z)).
fn embed<const D: usize>(v: &Vector3<f64>) -> Vector<D> {
    let mut out = Vector::<D>::zeros();
    if D == 2 {
        out[0] = v.x;
        out[1] = v.z;
    } else {
        out.copy_from_slice(v.as_slice());
    }
    out
}

/// Maps a vector of the model's space back to 3-D (planar: y = 0).
fn lift<const D: usize>(v: &Vector<D>) -> Vector3<f64> {
    if D == 2 {
        Vector3::new(v[0], 0.0, v[1])
    } else {
        Vector3::from_column_slice(v.as_slice())
    }
}

/// The chain, its state and its stepper, for one dimension of motion.
#[derive(Clone, Debug)]
struct Engine<const D: usize> {
    chain: Chain<D>,
    /// Positions (first D n entries, m) and velocities (last D n entries, m/s) of nodes 1..n.
    y: Vec<f64>,
    /// A copy of the state for outputs at changed inputs.
    scratch: Vec<f64>,
    /// Scratch for the absolute state while integrating in relative coordinates.
    absolute: Vec<f64>,
    acc: Vec<f64>,
    stepper: Stepper,
    /// Largest relative link-length error at the end of the last step, against the
    /// attachment motion that step integrated with (the constraint drift left after projection).
    drift: f64,
    /// The attachment position the state is consistent with (where the last step, or the
    /// initialization, left it), m.
    anchor: Vector<D>,
}

/// The integrators of an engine and the rule that picks one (`solver.method`).
#[derive(Clone, Debug)]
struct Stepper {
    method: SolverMethod,
    explicit: Dopri5,
    implicit: Rosenbrock,
    /// Evaluations made to choose (Auto).
    choosing: u64,
    /// The integrator Auto used last (its step memory decides the next choice).
    last_explicit: Option<bool>,
    f0: Vec<f64>,
}

/// From this `solver.tolerance` up the implicit integrator uses ROS2 (two stages, order 2),
/// below it ROS34PW2 (four stages, order 3). On the paper's hover (100 segments, 0.1 s steps)
/// ROS2 takes one step per communication step up to here (2 evaluations, body within 1.2 mm of
/// the converged solution) where ROS34PW2 takes one of 4 evaluations; at 1e-6 ROS2 needs 57
/// evaluations per simulated second to ROS34PW2's 40, and at 1e-7 147 to 43.
pub const ROS2_FROM_TOLERANCE: f64 = 1e-5;

impl Stepper {
    fn new(method: SolverMethod, tolerance: f64) -> Self {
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
        }
    }

    fn integrate<const D: usize>(
        &mut self,
        sys: &mut StepSystem<'_, D>,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: f64,
    ) -> Result<(), IntegrationError> {
        match self.method {
            SolverMethod::Explicit => self.explicit.integrate(sys, t0, t1, y, tol),
            SolverMethod::Implicit => self.implicit.integrate(sys, t0, t1, y, tol),
            SolverMethod::Auto => {
                if t1 <= t0 {
                    return Ok(());
                }
                // The choice depends on the state and the step-size memories alone (so a
                // restored state replays it).
                self.f0.resize(y.len(), 0.0);
                sys.rhs(t0, y, &mut self.f0);
                self.choosing += 1;
                let explicit = self.explicit_is_cheaper(sys.max_step(), t1 - t0);
                self.last_explicit = Some(explicit);
                if explicit {
                    self.explicit
                        .integrate_from(sys, t0, t1, y, tol, Some(&self.f0))
                } else {
                    self.implicit
                        .integrate_from(sys, t0, t1, y, tol, Some(&self.f0))
                }
            }
        }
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
    fn stats(&self) -> Stats {
        let (a, b) = (self.explicit.stats, self.implicit.stats);
        Stats {
            evaluations: a.evaluations + b.evaluations + self.choosing,
            accepted: a.accepted + b.accepted,
            rejected: a.rejected + b.rejected,
        }
    }

    fn encode(&self, w: &mut ByteWriter) {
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
            for c in [s.evaluations, s.accepted, s.rejected] {
                w.u64(c);
            }
        }
        w.u64(self.choosing);
        w.f64(self.explicit.accuracy_step);
        w.u64(match self.last_explicit {
            None => 0,
            Some(false) => 1,
            Some(true) => 2,
        });
    }

    fn decode(params: &Parameters, r: &mut ByteReader) -> Result<Self, String> {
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
        Ok(st)
    }

    fn set_budget(&mut self, budget: u64) {
        self.explicit.budget = budget;
        self.implicit.budget = budget;
    }
}

/// Time derivatives of the inputs for the next step (fmi2SetRealInputDerivatives).
///
/// Inside a step of length h from t, with tau in [0, h], the attachment moves as
/// p + v tau + a tau^2/2 + j tau^3/6 + s tau^4/24 (velocity and acceleration its derivatives),
/// and the wind is w + w' tau. Derivatives of the position and velocity inputs are implied by
/// the velocity and acceleration inputs and are not needed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InputRates {
    /// Attachment jerk (first derivative of the acceleration inputs), m/s^3.
    pub jerk: Vector3<f64>,
    /// Attachment snap (second derivative of the acceleration inputs), m/s^4.
    pub snap: Vector3<f64>,
    /// Rate of change of the wind, m/s^2.
    pub wind_rate: Vector3<f64>,
}

/// The attachment and wind over one communication step, in the model's space.
#[derive(Clone, Copy, Debug)]
struct Motion<const D: usize> {
    att: Attachment<D>,
    jerk: Vector<D>,
    snap: Vector<D>,
    wind: Vector<D>,
    wind_rate: Vector<D>,
}

impl<const D: usize> Motion<D> {
    fn new(inputs: &Inputs, rates: &InputRates) -> Self {
        Motion {
            att: attachment(inputs),
            jerk: embed(&rates.jerk),
            snap: embed(&rates.snap),
            wind: embed(&inputs.wind),
            wind_rate: embed(&rates.wind_rate),
        }
    }

    /// The attachment `tau` seconds into the step.
    fn attachment(&self, tau: f64) -> Attachment<D> {
        let (j, s) = (self.jerk, self.snap);
        let mut a = self.att.advanced(tau);
        a.position += j * (tau * tau * tau / 6.0) + s * (tau * tau * tau * tau / 24.0);
        a.velocity += j * (0.5 * tau * tau) + s * (tau * tau * tau / 6.0);
        a.acceleration += j * tau + s * (0.5 * tau * tau);
        a
    }

    /// The wind `tau` seconds into the step, m/s.
    fn wind(&self, tau: f64) -> Vector<D> {
        self.wind + self.wind_rate * tau
    }
}

/// The right-hand side of one communication step from `t0`, in coordinates relative to the
/// attachment: the integrator's state is z = (r_i - r_0(t), v_i - v_0(t)).
///
/// In absolute coordinates the attachment's motion enters the dynamics through the stiff
/// links, as an explicit time dependence that a Rosenbrock-W method (whose Jacobian has no
/// time column) would feel as a stiff forcing; relative to the attachment it is only the
/// uniform inertial load -a_0(t) (plus the slow drag and density terms). The Jacobian with
/// respect to z is the same as with respect to the absolute state.
struct StepSystem<'a, const D: usize> {
    chain: &'a mut Chain<D>,
    motion: Motion<D>,
    t0: f64,
    pos_scale: f64,
    vel_scale: f64,
    /// First-link length at `top_t0`, m, and its constant rate, m/s.
    top_length: f64,
    top_t0: f64,
    top_rate: f64,
    /// Scratch for the absolute state.
    absolute: &'a mut Vec<f64>,
}

/// Adds (sign 1) or removes (sign -1) the attachment's position and velocity from a flat
/// state (positions then velocities) in place.
fn shift<const D: usize>(y: &mut [f64], att: &Attachment<D>, sign: f64) {
    let m = y.len() / 2;
    let (pos, vel) = y.split_at_mut(m);
    for (chunk_p, chunk_v) in pos.chunks_exact_mut(D).zip(vel.chunks_exact_mut(D)) {
        for c in 0..D {
            chunk_p[c] += sign * att.position[c];
            chunk_v[c] += sign * att.velocity[c];
        }
    }
}

impl<const D: usize> StepSystem<'_, D> {
    /// Puts the first link at its length at time `t` and returns the attachment there.
    fn at(&mut self, t: f64) -> Attachment<D> {
        let l1 = self.top_length + self.top_rate * (t - self.top_t0);
        self.chain.set_top(l1, self.top_rate, 0.0);
        self.motion.attachment(t - self.t0)
    }

    /// The attachment at `t` with the absolute state of `z` in `self.absolute`.
    fn absolute(&mut self, t: f64, z: &[f64]) -> Attachment<D> {
        let att = self.at(t);
        self.absolute.clear();
        self.absolute.extend_from_slice(z);
        shift(self.absolute, &att, 1.0);
        att
    }
}

impl<const D: usize> System for StepSystem<'_, D> {
    fn dim(&self) -> usize {
        2 * D * self.chain.links()
    }
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let m = D * self.chain.links();
        let att = self.absolute(t, z);
        let wind = self.motion.wind(t - self.t0);
        let (pos, vel) = self.absolute.split_at(m);
        let (dpos, dvel) = dz.split_at_mut(m);
        dpos.copy_from_slice(&z[m..]);
        self.chain.evaluate(&att, &wind, pos, vel, dvel);
        for chunk in dvel.chunks_exact_mut(D) {
            for (x, a) in chunk.iter_mut().zip(att.acceleration.iter()) {
                *x -= a;
            }
        }
    }
    fn project(&mut self, t: f64, z: &mut [f64]) {
        let m = D * self.chain.links();
        let att = self.absolute(t, z);
        let (pos, vel) = self.absolute.split_at_mut(m);
        self.chain.project(&att, pos, vel);
        z.copy_from_slice(self.absolute);
        shift(z, &att, -1.0);
    }
    fn max_step(&self) -> f64 {
        crate::integrator::STABLE_OMEGA_H / self.chain.max_frequency()
    }
    fn scale(&self, s: &mut [f64]) {
        let m = D * self.chain.links();
        s[..m].iter_mut().for_each(|x| *x = self.pos_scale);
        s[m..].iter_mut().for_each(|x| *x = self.vel_scale);
    }
}

impl<const D: usize> Linearized for StepSystem<'_, D> {
    fn linearize(&mut self, t: f64, _z: &[f64], dz: &[f64]) {
        let m = D * self.chain.links();
        // Called right after rhs(t, z) (the trait's contract), which left z's absolute state
        // in the scratch and the chain's evaluation there; the accelerations go after it.
        debug_assert_eq!(self.absolute.len(), 2 * m);
        let att = self.at(t);
        let wind = self.motion.wind(t - self.t0);
        self.absolute.extend_from_slice(&dz[m..]);
        for chunk in self.absolute[2 * m..].chunks_exact_mut(D) {
            for (x, a) in chunk.iter_mut().zip(att.acceleration.iter()) {
                *x += a;
            }
        }
        let (pos, rest) = self.absolute.split_at(m);
        let (vel, acc) = rest.split_at(m);
        self.chain.linearize(&att, &wind, pos, vel, acc);
    }
    fn factor(&mut self, beta: f64) -> bool {
        self.chain.factor(beta).is_ok()
    }
    fn solve(&mut self, x: &mut [f64]) {
        let m = D * self.chain.links();
        let (pos, vel) = x.split_at_mut(m);
        self.chain.solve_linear(pos, vel);
    }
}

fn attachment<const D: usize>(inputs: &Inputs) -> Attachment<D> {
    Attachment {
        position: embed(&inputs.position),
        velocity: embed(&inputs.velocity),
        acceleration: embed(&inputs.acceleration),
    }
}

impl<const D: usize> Engine<D> {
    fn new(params: &Parameters, inputs: &Inputs) -> Result<Self, ModelError> {
        let n = params.segments as usize;
        let l = params.length / n as f64;
        let chain = Chain::<D>::new(params.chain_properties(), vec![l; n]);
        let mut y = vec![0.0; 2 * D * n];
        let att = attachment::<D>(inputs);
        let wind = embed::<D>(&inputs.wind);
        {
            let (pos, vel) = y.split_at_mut(D * n);
            match params.init_mode {
                InitMode::Hanging => equilibrium::hanging(&chain, &att, pos, vel),
                InitMode::Equilibrium => equilibrium::solve(&chain, &att, &wind, pos, vel)
                    .map_err(|e| ModelError::Initialization(e.to_string()))?,
            }
        }
        let drift = chain.length_error(&att, &y[..D * n]);
        Ok(Engine {
            chain,
            scratch: y.clone(),
            absolute: y.clone(),
            acc: vec![0.0; D * n],
            y,
            stepper: Stepper::new(params.method, params.tolerance),
            drift,
            anchor: att.position,
        })
    }

    fn outputs(&mut self, inputs: &Inputs, winch: &Winch) -> Outputs {
        let m = D * self.chain.links();
        let att = attachment::<D>(inputs);
        let rate = winch.effective_rate(inputs.winch_rate, self.chain.total_length());
        self.chain.set_top(self.chain.lengths()[0], rate, 0.0);
        let wind = embed::<D>(&inputs.wind);
        self.scratch.copy_from_slice(&self.y);
        let (pos, vel) = self.scratch.split_at_mut(m);
        translate(pos, &(att.position - self.anchor));
        self.chain.project(&att, pos, vel);
        self.chain.evaluate(&att, &wind, pos, vel, &mut self.acc);
        let top = lift(&self.chain.top_force(&att));
        let last = self.chain.links() - 1;
        Outputs {
            body_position: lift(&crate::physics::chain::node::<D>(pos, last)),
            body_velocity: lift(&crate::physics::chain::node::<D>(vel, last)),
            top_force: top,
            top_tension: top.norm(),
            length: self.chain.total_length(),
            min_tension: self.chain.min_tension(),
        }
    }

    /// Time derivatives of the outputs at the current state, inputs and input derivatives.
    ///
    /// Body position and velocity rates are exact (velocity, acceleration). The force rates
    /// are central differences along the trajectory over +-1e-6 s: exact to O(1e-12 s^2)
    /// times the force's third time derivative.
    fn output_rates(&mut self, inputs: &Inputs, rates: &InputRates, winch: &Winch) -> OutputRates {
        const DT: f64 = 1e-6;
        let m = D * self.chain.links();
        let motion = Motion::<D>::new(inputs, rates);
        let rate = winch.effective_rate(inputs.winch_rate, self.chain.total_length());
        let l1 = self.chain.lengths()[0];
        let att = motion.attachment(0.0);
        self.chain.set_top(l1, rate, 0.0);
        self.scratch.copy_from_slice(&self.y);
        {
            let (pos, vel) = self.scratch.split_at_mut(m);
            translate(pos, &(att.position - self.anchor));
            self.chain.project(&att, pos, vel);
            self.chain
                .evaluate(&att, &motion.wind(0.0), pos, vel, &mut self.acc);
        }
        let last = self.chain.links() - 1;
        let body_velocity = lift(&crate::physics::chain::node::<D>(&self.scratch[m..], last));
        let body_acceleration = lift(&crate::physics::chain::node::<D>(&self.acc, last));
        let base = self.scratch.clone();
        let acc = self.acc.clone();
        let mut sample = |sign: f64| {
            let tau = sign * DT;
            let mut y = base.clone();
            for i in 0..m {
                y[i] += tau * base[m + i];
                y[m + i] += tau * acc[i];
            }
            let att = motion.attachment(tau);
            self.chain.set_top(l1 + rate * tau, rate, 0.0);
            let (pos, vel) = y.split_at(m);
            self.chain
                .evaluate(&att, &motion.wind(tau), pos, vel, &mut self.acc);
            let f = lift(&self.chain.top_force(&att));
            (f, f.norm(), self.chain.min_tension())
        };
        let (f_plus, t_plus, min_plus) = sample(1.0);
        let (f_minus, t_minus, min_minus) = sample(-1.0);
        self.chain.set_top(l1, rate, 0.0);
        OutputRates {
            body_velocity,
            body_acceleration,
            top_force: (f_plus - f_minus) / (2.0 * DT),
            top_tension: (t_plus - t_minus) / (2.0 * DT),
            length: rate,
            min_tension: (min_plus - min_minus) / (2.0 * DT),
        }
    }

    /// dF_top/da_0 (3 x 3, kg) at the current state and inputs.
    fn top_force_by_acceleration(&mut self, inputs: &Inputs, winch: &Winch) -> Matrix3<f64> {
        self.outputs(inputs, winch);
        let m_ax = self.chain.axial_apparent_mass();
        let (pos, _) = self.scratch.split_at(D * self.chain.links());
        let att = attachment::<D>(inputs);
        let e = lift(&(crate::physics::chain::node::<D>(pos, 0) - att.position).normalize());
        let m0 = self.chain.masses()[0];
        let mut jac = -(e * e.transpose()) * m_ax;
        for k in 0..3 {
            if D == 3 || k != 1 {
                jac[(k, k)] -= m0;
            }
        }
        jac
    }

    fn node_positions(&self) -> Vec<Vector3<f64>> {
        (0..self.chain.links())
            .map(|k| lift(&crate::physics::chain::node::<D>(&self.y, k)))
            .collect()
    }

    /// Projects the state onto the constraints at the attachment `att`.
    ///
    /// A mismatch between `att` and the attachment position the state was consistent with
    /// (an input the master set away from where the last step ended) first moves the whole
    /// chain with it, so that a jump of any size keeps the chain's shape; the projection
    /// then only removes drift and takes up the velocity mismatch (an impulse).
    fn project(&mut self, att: &Attachment<D>) {
        let m = D * self.chain.links();
        let (pos, vel) = self.y.split_at_mut(m);
        translate(pos, &(att.position - self.anchor));
        self.anchor = att.position;
        self.chain.project(att, pos, vel);
    }

    /// Top tension (N) of the current state at attachment `att`.
    fn top_tension(&mut self, att: &Attachment<D>, wind: &Vector<D>) -> f64 {
        let m = D * self.chain.links();
        let (pos, vel) = self.y.split_at(m);
        self.chain.evaluate(att, wind, pos, vel, &mut self.acc);
        self.chain.top_force(att).norm()
    }

    /// Applies a re-meshing or limit event at the attachment state `att`, and records the
    /// relative jump in top tension a re-meshing causes.
    fn apply(&mut self, event: Event, att: &Attachment<D>, wind: &Vector<D>, winch: &mut Winch) {
        let before = self.top_tension(att, wind);
        let m = D * self.chain.links();
        match event {
            Event::Split => {
                let top = self.chain.lengths()[0] - winch.nominal;
                let (pos, vel) = self.chain.split_top(top, att, &self.y[..m], &self.y[m..]);
                self.y = [pos, vel].concat();
            }
            Event::Merge => {
                let (pos, vel) = self.chain.merge_top(&self.y[..m], &self.y[m..]);
                self.y = [pos, vel].concat();
            }
            Event::Limit(limit) => {
                // Land the deployed length on the limit exactly and hold the winch there.
                let others: f64 = self.chain.lengths()[1..].iter().sum();
                self.chain.set_top(limit - others, 0.0, 0.0);
                if !winch.at_limit {
                    winch.at_limit = true;
                    winch.notices.push(format!(
                        "winch stopped: the deployed length reached {limit} m (winch.min_length = {} m, \
                         winch.max_length = {} m); the winch rate is ignored while it would go further",
                        winch.min_length, winch.max_length
                    ));
                }
            }
        }
        let n = self.chain.links();
        self.scratch.resize(2 * D * n, 0.0);
        self.acc.resize(D * n, 0.0);
        self.project(att);
        if event != Event::Split && event != Event::Merge {
            return;
        }
        let after = self.top_tension(att, wind);
        winch.remesh_events += 1;
        winch.remesh_jump = winch
            .remesh_jump
            .max((after - before).abs() / before.abs().max(1e-300));
    }

    /// Integrates from t to t + h, stopping at each re-meshing and limit event on the way.
    fn step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &Inputs,
        rates: &InputRates,
        tol: f64,
        winch: &mut Winch,
    ) -> Result<(), ModelError> {
        let motion = Motion::<D>::new(inputs, rates);
        let mut tau = 0.0;
        loop {
            let length = self.chain.total_length();
            let rate = winch.effective_rate(inputs.winch_rate, length);
            if rate != 0.0 {
                winch.at_limit = false;
            }
            let l1 = self.chain.lengths()[0];
            self.chain.set_top(l1, rate, 0.0);
            let att = motion.attachment(tau);
            self.project(&att);
            if rate == 0.0 && inputs.winch_rate != 0.0 && !winch.at_limit {
                // The limit was reached exactly at the end of the last step: stop here.
                let limit = if inputs.winch_rate < 0.0 {
                    winch.min_length
                } else {
                    winch.max_length
                };
                self.apply(Event::Limit(limit), &att, &motion.wind(tau), winch);
                continue;
            }
            let next = winch.next_event(l1, length, self.chain.links(), rate);
            let (end, event) = match next {
                Some((dt, event)) if tau + dt.max(0.0) < h => (tau + dt.max(0.0), Some(event)),
                _ => (h, None),
            };
            if end > tau {
                let mut sys = StepSystem {
                    motion,
                    t0: t,
                    pos_scale: length,
                    vel_scale: (self.chain.properties().gravity * length).sqrt().max(1.0),
                    top_length: l1,
                    top_t0: t + tau,
                    top_rate: rate,
                    chain: &mut self.chain,
                    absolute: &mut self.absolute,
                };
                let t_end = if end == h { t + h } else { t + end };
                shift(&mut self.y, &att, -1.0);
                let result = self
                    .stepper
                    .integrate(&mut sys, t + tau, t_end, &mut self.y, tol);
                let reached = result.map_or_else(|e| e.time(), |()| t_end);
                let att_end = sys.at(reached);
                shift(&mut self.y, &att_end, 1.0);
                let m = D * self.chain.links();
                self.drift = self.chain.length_error(&att_end, &self.y[..m]);
                self.anchor = att_end.position;
                result.map_err(|e| ModelError::StepFailed {
                    time: e.time(),
                    reason: e.to_string(),
                })?;
            }
            match event {
                Some(event) => {
                    tau = end;
                    let (att, wind) = (motion.attachment(tau), motion.wind(tau));
                    self.apply(event, &att, &wind, winch);
                }
                None => return Ok(()),
            }
        }
    }
}

impl<const D: usize> Engine<D> {
    fn encode(&self, w: &mut ByteWriter) {
        w.f64s(self.chain.lengths());
        w.f64(self.chain.top_rate());
        w.f64(self.chain.top_accel());
        w.f64s(&self.y);
        w.f64(self.drift);
        self.anchor.iter().for_each(|&x| w.f64(x));
        self.stepper.encode(w);
    }

    fn decode(params: &Parameters, r: &mut ByteReader) -> Result<Self, String> {
        let lengths = r.f64s()?;
        if lengths.is_empty() || lengths.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err("link lengths must be positive and finite".into());
        }
        let (rate, accel) = (r.f64()?, r.f64()?);
        let y = r.f64s()?;
        let n = lengths.len();
        if y.len() != 2 * D * n || y.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "state vector of {} numbers does not fit {n} links",
                y.len()
            ));
        }
        let mut chain = Chain::<D>::new(params.chain_properties(), lengths);
        chain.set_top(chain.lengths()[0], rate, accel);
        let drift = r.f64()?;
        let mut anchor = Vector::<D>::zeros();
        for x in anchor.iter_mut() {
            *x = r.f64()?;
        }
        if !anchor.iter().all(|x| x.is_finite()) {
            return Err("attachment anchor must be finite".into());
        }
        let stepper = Stepper::decode(params, r)?;
        Ok(Engine {
            chain,
            scratch: y.clone(),
            absolute: y.clone(),
            acc: vec![0.0; D * n],
            y,
            stepper,
            drift,
            anchor,
        })
    }
}

#[derive(Clone, Debug)]
enum AnyEngine {
    Planar(Engine<2>),
    Spatial(Engine<3>),
}

macro_rules! dispatch {
    ($self:expr, $e:ident => $body:expr) => {
        match $self {
            AnyEngine::Planar($e) => $body,
            AnyEngine::Spatial($e) => $body,
        }
    };
}

/// A running tether simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    params: Parameters,
    engine: AnyEngine,
    time: f64,
    inputs: Inputs,
    cached: Option<Outputs>,
    winch: Winch,
}

impl Simulation {
    /// Builds the chain and its initial state at `start_time` (s) under `inputs`.
    pub fn new(params: Parameters, inputs: Inputs, start_time: f64) -> Result<Self, ModelError> {
        params.check_consistency()?;
        let engine = if params.planar {
            AnyEngine::Planar(Engine::new(&params, &inputs)?)
        } else {
            AnyEngine::Spatial(Engine::new(&params, &inputs)?)
        };
        let winch = Winch {
            nominal: params.length / params.segments as f64,
            min_length: params.min_length,
            max_length: params.max_length,
            at_limit: false,
            slack: false,
            remesh_events: 0,
            remesh_jump: 0.0,
            notices: Vec::new(),
        };
        Ok(Simulation {
            params,
            engine,
            time: start_time,
            inputs,
            cached: None,
            winch,
        })
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The parameters in use.
    pub fn parameters(&self) -> &Parameters {
        &self.params
    }

    /// The inputs in use.
    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    /// Replaces the inputs (all values must be finite; checked by the caller's variable table).
    pub fn set_inputs(&mut self, inputs: Inputs) {
        if inputs != self.inputs {
            self.inputs = inputs;
            self.cached = None;
        }
    }

    /// Changes the tunable parameters (drag coefficients, constant density).
    pub fn set_tunables(&mut self, params: &Parameters) {
        self.params.cd_normal = params.cd_normal;
        self.params.cd_tangential = params.cd_tangential;
        self.params.body_cd_area = params.body_cd_area;
        self.params.air_density = params.air_density;
        self.params.max_steps = params.max_steps;
        let atm = self.params.atmosphere_model();
        let p = self.params;
        dispatch!(&mut self.engine, e => e.chain.set_tunables(p.cd_normal, p.cd_tangential, p.body_cd_area, atm));
        self.cached = None;
    }

    /// The outputs at the current time and inputs.
    pub fn outputs(&mut self) -> Outputs {
        if let Some(o) = self.cached {
            return o;
        }
        let inputs = self.inputs;
        let winch = &self.winch;
        let o = dispatch!(&mut self.engine, e => e.outputs(&inputs, winch));
        self.cached = Some(o);
        o
    }

    /// Advances from the current time by `h` seconds with the current inputs and no input
    /// derivatives.
    pub fn step(&mut self, h: f64) -> Result<(), ModelError> {
        self.step_with(h, &InputRates::default())
    }

    /// Advances from the current time by `h` seconds with the current inputs and the input
    /// derivatives `rates`.
    ///
    /// On failure the state is kept at the last time the integrator reached, which the error
    /// reports, and the simulation time is set to it.
    pub fn step_with(&mut self, h: f64, rates: &InputRates) -> Result<(), ModelError> {
        let (t, tol, inputs) = (self.time, self.params.tolerance, self.inputs);
        self.cached = None;
        let budget = self.params.max_steps as u64;
        dispatch!(&mut self.engine, e => e.stepper.set_budget(budget));
        let winch = &mut self.winch;
        let result = dispatch!(&mut self.engine, e => e.step(t, h, &inputs, rates, tol, winch));
        match &result {
            Ok(()) => self.time = t + h,
            Err(ModelError::StepFailed { time, .. }) => self.time = *time,
            Err(_) => {}
        }
        self.advance_inputs(self.time - t, rates);
        if result.is_ok() {
            let o = self.outputs();
            if o.min_tension < 0.0 && !self.winch.slack {
                self.winch.notices.push(format!(
                    "tether.min_tension = {:.6} N < 0 at t = {} s: the rigid model is pushing (a real \
                     tether would go slack; for example the body cannot fall as fast as the winch \
                     pays out)",
                    o.min_tension, self.time
                ));
            }
            self.winch.slack = o.min_tension < 0.0;
        }
        result
    }

    /// Appends everything that determines the future of this simulation to a serialized
    /// FMU state (the output cache and pending warnings are transient and left out).
    pub fn encode(&self, w: &mut ByteWriter) {
        self.params.encode(w);
        w.f64(self.time);
        self.inputs.encode(w);
        let k = &self.winch;
        w.f64(k.nominal);
        w.bool(k.at_limit);
        w.bool(k.slack);
        w.u64(k.remesh_events);
        w.f64(k.remesh_jump);
        dispatch!(&self.engine, e => e.encode(w));
    }

    /// Reads a simulation back from a serialized FMU state, checking every value.
    pub fn decode(r: &mut ByteReader) -> Result<Self, String> {
        let params = Parameters::decode(r)?;
        params.check_consistency().map_err(|e| e.to_string())?;
        let time = r.f64()?;
        if !time.is_finite() {
            return Err("time must be finite".into());
        }
        let inputs = Inputs::decode(r)?;
        let winch = Winch {
            nominal: r.f64()?,
            min_length: params.min_length,
            max_length: params.max_length,
            at_limit: r.bool()?,
            slack: r.bool()?,
            remesh_events: r.u64()?,
            remesh_jump: r.f64()?,
            notices: Vec::new(),
        };
        if !(winch.nominal.is_finite() && winch.nominal > 0.0) {
            return Err("nominal segment length must be positive".into());
        }
        let engine = if params.planar {
            AnyEngine::Planar(Engine::decode(&params, r)?)
        } else {
            AnyEngine::Spatial(Engine::decode(&params, r)?)
        };
        Ok(Simulation {
            params,
            engine,
            time,
            inputs,
            cached: None,
            winch,
        })
    }

    /// The outputs for other inputs at the current state, without disturbing the cache.
    pub fn outputs_at(&mut self, inputs: &Inputs) -> Outputs {
        let winch = &self.winch;
        dispatch!(&mut self.engine, e => e.outputs(inputs, winch))
    }

    /// Time derivatives of the outputs at the current time, given the input derivatives.
    pub fn output_rates(&mut self, rates: &InputRates) -> OutputRates {
        let (inputs, winch) = (self.inputs, &self.winch);
        dispatch!(&mut self.engine, e => e.output_rates(&inputs, rates, winch))
    }

    /// dF_top/d(airship acceleration), kg: minus the apparent mass the airship feels.
    pub fn top_force_by_acceleration(&mut self) -> Matrix3<f64> {
        let (inputs, winch) = (self.inputs, &self.winch);
        dispatch!(&mut self.engine, e => e.top_force_by_acceleration(&inputs, winch))
    }

    /// Moves the attachment and wind inputs along the motion of a step of `tau` seconds, so
    /// that inputs the master does not set again continue that motion.
    fn advance_inputs(&mut self, tau: f64, rates: &InputRates) {
        let i = &mut self.inputs;
        let (a, j, s) = (i.acceleration, rates.jerk, rates.snap);
        let (t2, t3, t4) = (tau * tau, tau * tau * tau, tau * tau * tau * tau);
        i.position += i.velocity * tau + a * (t2 / 2.0) + j * (t3 / 6.0) + s * (t4 / 24.0);
        i.velocity += a * tau + j * (t2 / 2.0) + s * (t3 / 6.0);
        i.acceleration += j * tau + s * (t2 / 2.0);
        i.wind += rates.wind_rate * tau;
    }

    /// Takes the warnings raised since the last call (winch limits, slack episodes).
    pub fn take_notices(&mut self) -> Vec<String> {
        std::mem::take(&mut self.winch.notices)
    }

    /// Re-meshing events so far, and the largest relative jump in top tension one caused.
    pub fn remesh(&self) -> (u64, f64) {
        (self.winch.remesh_events, self.winch.remesh_jump)
    }

    /// Work done by the integrator so far.
    pub fn stats(&self) -> Stats {
        dispatch!(&self.engine, e => e.stepper.stats())
    }

    /// Largest relative link-length error at the end of the last step (constraint drift),
    /// measured against the attachment motion that step integrated with.
    pub fn length_error(&self) -> f64 {
        dispatch!(&self.engine, e => e.drift)
    }

    /// Node positions of nodes 1..n as 3-D vectors, m.
    pub fn node_positions(&self) -> Vec<Vector3<f64>> {
        dispatch!(&self.engine, e => e.node_positions())
    }

    /// Kinetic plus potential energy of the free nodes, J.
    pub fn energy(&self) -> f64 {
        dispatch!(&self.engine, e => {
            let m = e.y.len() / 2;
            e.chain.energy(&e.y[..m], &e.y[m..])
        })
    }
}
