//! One tether simulation, free of FMI types: parameters and inputs in, outputs out, stepped
//! between communication points. The FMI boundary wraps exactly one of these per instance.

use nalgebra::Vector3;

use crate::error::ModelError;
use crate::integrator::{Dopri5, Stats, System};
use crate::params::{InitMode, Parameters};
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
    acc: Vec<f64>,
    stepper: Dopri5,
    /// Largest relative link-length error at the end of the last step, against the
    /// attachment motion that step integrated with (the constraint drift left after projection).
    drift: f64,
}

/// The right-hand side of one communication step: the attachment moves with constant
/// acceleration from its state at `t0`.
struct StepSystem<'a, const D: usize> {
    chain: &'a mut Chain<D>,
    att0: Attachment<D>,
    t0: f64,
    wind: Vector<D>,
    pos_scale: f64,
    vel_scale: f64,
    /// First-link length at `top_t0`, m, and its constant rate, m/s.
    top_length: f64,
    top_t0: f64,
    top_rate: f64,
}

impl<const D: usize> StepSystem<'_, D> {
    /// Puts the first link at its length at time `t` and returns the attachment there.
    fn at(&mut self, t: f64) -> Attachment<D> {
        let l1 = self.top_length + self.top_rate * (t - self.top_t0);
        self.chain.set_top(l1, self.top_rate, 0.0);
        self.att0.advanced(t - self.t0)
    }
}

impl<const D: usize> System for StepSystem<'_, D> {
    fn dim(&self) -> usize {
        2 * D * self.chain.links()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let m = D * self.chain.links();
        let att = self.at(t);
        let (pos, vel) = y.split_at(m);
        let (dpos, dvel) = dy.split_at_mut(m);
        dpos.copy_from_slice(vel);
        self.chain.evaluate(&att, &self.wind, pos, vel, dvel);
    }
    fn project(&mut self, t: f64, y: &mut [f64]) {
        let m = D * self.chain.links();
        let att = self.at(t);
        let (pos, vel) = y.split_at_mut(m);
        self.chain.project(&att, pos, vel);
    }
    fn scale(&self, s: &mut [f64]) {
        let m = D * self.chain.links();
        s[..m].iter_mut().for_each(|x| *x = self.pos_scale);
        s[m..].iter_mut().for_each(|x| *x = self.vel_scale);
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
            acc: vec![0.0; D * n],
            y,
            stepper: Dopri5::new(),
            drift,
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

    fn node_positions(&self) -> Vec<Vector3<f64>> {
        (0..self.chain.links())
            .map(|k| lift(&crate::physics::chain::node::<D>(&self.y, k)))
            .collect()
    }

    /// Projects the state onto the constraints at the attachment `att`.
    fn project(&mut self, att: &Attachment<D>) {
        let m = D * self.chain.links();
        let (pos, vel) = self.y.split_at_mut(m);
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
    fn apply(
        &mut self,
        event: Event,
        att: &Attachment<D>,
        wind: &Vector<D>,
        winch: &mut Winch,
        notices: &mut Vec<String>,
    ) {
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
                    notices.push(format!(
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
        tol: f64,
        winch: &mut Winch,
        notices: &mut Vec<String>,
    ) -> Result<(), ModelError> {
        let att0 = attachment::<D>(inputs);
        let wind = embed::<D>(&inputs.wind);
        let mut tau = 0.0;
        loop {
            let length = self.chain.total_length();
            let rate = winch.effective_rate(inputs.winch_rate, length);
            if rate != 0.0 {
                winch.at_limit = false;
            }
            let l1 = self.chain.lengths()[0];
            self.chain.set_top(l1, rate, 0.0);
            let att = att0.advanced(tau);
            self.project(&att);
            let next = winch.next_event(l1, length, self.chain.links(), rate);
            let (end, event) = match next {
                Some((dt, event)) if tau + dt.max(0.0) < h => (tau + dt.max(0.0), Some(event)),
                _ => (h, None),
            };
            if end > tau {
                let mut sys = StepSystem {
                    att0,
                    t0: t,
                    wind,
                    pos_scale: length,
                    vel_scale: (self.chain.properties().gravity * length).sqrt().max(1.0),
                    top_length: l1,
                    top_t0: t + tau,
                    top_rate: rate,
                    chain: &mut self.chain,
                };
                let t_end = if end == h { t + h } else { t + end };
                let result = self
                    .stepper
                    .integrate(&mut sys, t + tau, t_end, &mut self.y, tol);
                let reached = result.map_or_else(|e| e.time(), |()| t_end);
                let att_end = sys.at(reached);
                let m = D * self.chain.links();
                self.drift = self.chain.length_error(&att_end, &self.y[..m]);
                result.map_err(|e| ModelError::StepFailed {
                    time: e.time(),
                    reason: e.to_string(),
                })?;
            }
            match event {
                Some(event) => {
                    tau = end;
                    self.apply(event, &att0.advanced(tau), &wind, winch, notices);
                }
                None => return Ok(()),
            }
        }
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
    /// Warnings raised by the last step, for the caller to log.
    notices: Vec<String>,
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
        };
        Ok(Simulation {
            params,
            engine,
            time: start_time,
            inputs,
            cached: None,
            winch,
            notices: Vec::new(),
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

    /// Advances from the current time by `h` seconds with the current inputs.
    ///
    /// On failure the state is kept at the last time the integrator reached, which the error
    /// reports, and the simulation time is set to it.
    pub fn step(&mut self, h: f64) -> Result<(), ModelError> {
        let (t, tol, inputs) = (self.time, self.params.tolerance, self.inputs);
        self.cached = None;
        let (winch, notices) = (&mut self.winch, &mut self.notices);
        let result = dispatch!(&mut self.engine, e => e.step(t, h, &inputs, tol, winch, notices));
        match &result {
            Ok(()) => self.time = t + h,
            Err(ModelError::StepFailed { time, .. }) => self.time = *time,
            Err(_) => {}
        }
        if result.is_ok() {
            let o = self.outputs();
            if o.min_tension < 0.0 && !self.winch.slack {
                self.notices.push(format!(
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

    /// Takes the warnings raised since the last call (winch limits, slack episodes).
    pub fn take_notices(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notices)
    }

    /// Re-meshing events so far, and the largest relative jump in top tension one caused.
    pub fn remesh(&self) -> (u64, f64) {
        (self.winch.remesh_events, self.winch.remesh_jump)
    }

    /// Work done by the integrator so far.
    pub fn stats(&self) -> Stats {
        dispatch!(&self.engine, e => e.stepper.stats)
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
