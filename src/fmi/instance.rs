//! One FMU instance: the standard's state machine, the variable values, and the simulation.
//!
//! Every operation returns `Result<Status, Failure>`; the boundary in `functions.rs` turns it
//! into an fmi2Status and a log line in one place.

use super::logger::Logger;
use super::types::Status;
use crate::error::ModelError;
use crate::params::{AtmosphereKind, InitMode, Parameters};
use crate::simulation::{Inputs, Simulation};
use crate::variables::{Causality, Initial, Type, Variability, Vr};

/// The states of the FMI 2.0 Co-Simulation state machine, as bits for masks.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
}

/// Allowed-state masks per function (FMI 2.0, section 4.2.4, as the Reference FMUs read it).
#[allow(missing_docs)]
pub mod mask {
    use super::State::*;
    const fn m(states: &[super::State]) -> u32 {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i] as u32;
            i += 1;
        }
        bits
    }
    pub const SET_DEBUG_LOGGING: u32 = m(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepInProgress,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ]);
    pub const FREE_INSTANCE: u32 = m(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ]);
    pub const SETUP_EXPERIMENT: u32 = m(&[Instantiated]);
    pub const ENTER_INITIALIZATION_MODE: u32 = m(&[Instantiated]);
    pub const EXIT_INITIALIZATION_MODE: u32 = m(&[InitializationMode]);
    pub const TERMINATE: u32 = m(&[StepComplete, StepFailed]);
    pub const RESET: u32 = FREE_INSTANCE;
    pub const GET: u32 = m(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ]);
    pub const SET: u32 = m(&[Instantiated, InitializationMode, StepComplete]);
    pub const FMU_STATE: u32 = FREE_INSTANCE;
    pub const DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_INPUT_DERIVATIVES: u32 = m(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET_OUTPUT_DERIVATIVES: u32 =
        m(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    pub const DO_STEP: u32 = m(&[StepComplete]);
    pub const CANCEL_STEP: u32 = m(&[StepInProgress]);
    pub const GET_STATUS: u32 = m(&[StepComplete, StepInProgress, StepFailed, Terminated]);
}

/// A refused call: the status to return and the message to log.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// fmi2Discard, fmi2Error or fmi2Fatal.
    pub status: Status,
    /// What was wrong, for the log.
    pub message: String,
}

impl Failure {
    /// An fmi2Error with a message.
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Error,
            message: message.into(),
        }
    }
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Self {
        let status = match e {
            ModelError::StepFailed { .. } => Status::Discard,
            _ => Status::Error,
        };
        Failure {
            status,
            message: e.to_string(),
        }
    }
}

/// What the boundary gets back from every operation.
pub type FmiResult = Result<Status, Failure>;

/// Everything an FMU state snapshot must restore.
#[derive(Clone)]
pub struct Snapshot {
    state: State,
    params: Parameters,
    inputs: Inputs,
    sim: Option<Simulation>,
    start_time: f64,
    stop_time: Option<f64>,
}

/// One instance.
pub struct Instance {
    /// Copied instance name.
    pub name: String,
    /// Copied resource location (unused by the model; kept for diagnostics).
    pub resource_location: String,
    /// The master's logger.
    pub logger: Logger,
    /// Current state of the state machine.
    pub state: State,
    params: Parameters,
    inputs: Inputs,
    /// The running simulation (after initialization), or a provisional one in initialization
    /// mode, rebuilt when a parameter or input changes.
    sim: Option<Simulation>,
    start_time: f64,
    stop_time: Option<f64>,
    /// Addresses of the FMU states this instance handed out and has not freed.
    pub live_states: Vec<usize>,
}

/// A number as a person writes it: integers plainly, others in the shorter of the two notations.
fn number(x: f64) -> String {
    if x.is_finite() && x == x.trunc() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn value_name(vr: u32) -> String {
    match Vr::from_u32(vr) {
        Some(v) => format!("{} (value reference {vr})", v.info().name),
        None => format!("value reference {vr}"),
    }
}

impl Instance {
    /// A new instance in the Instantiated state with default values.
    pub fn new(name: String, resource_location: String, logger: Logger) -> Self {
        Instance {
            name,
            resource_location,
            logger,
            state: State::Instantiated,
            params: Parameters::default(),
            inputs: Inputs::default(),
            sim: None,
            start_time: 0.0,
            stop_time: None,
            live_states: Vec::new(),
        }
    }

    /// Checks that `self.state` is in `allowed`.
    pub fn allow(&self, function: &str, allowed: u32) -> Result<(), Failure> {
        if self.state as u32 & allowed == 0 {
            let _ = function;
            return Err(Failure::error(format!(
                "illegal call sequence (instance is in state {:?})",
                self.state
            )));
        }
        Ok(())
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> FmiResult {
        if !start.is_finite() {
            return Err(Failure::error(format!(
                "startTime = {start} must be finite"
            )));
        }
        if let Some(s) = stop
            && (s.is_nan() || s < start)
        {
            return Err(Failure::error(format!(
                "stopTime = {s} must be finite and >= startTime = {start}"
            )));
        }
        if let Some(t) = tolerance {
            self.logger.event(&format!(
                "fmi2SetupExperiment: the master's tolerance {t:e} is not used; solver.tolerance governs the integration"
            ));
        }
        self.start_time = start;
        self.stop_time = stop.filter(|s| s.is_finite());
        Ok(Status::Ok)
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) -> FmiResult {
        self.state = State::InitializationMode;
        self.sim = None;
        Ok(Status::Ok)
    }

    fn build(&self) -> Result<Simulation, Failure> {
        Simulation::new(self.params, self.inputs, self.start_time).map_err(Failure::from)
    }

    /// fmi2ExitInitializationMode: the initial state is solved here.
    pub fn exit_initialization(&mut self) -> FmiResult {
        if self.sim.is_none() {
            self.sim = Some(self.build()?);
        }
        self.state = State::StepComplete;
        self.logger.event(&format!(
            "initialized: {} segments, {} model, {:?} start",
            self.params.segments,
            if self.params.planar {
                "planar"
            } else {
                "spatial"
            },
            self.params.init_mode
        ));
        Ok(Status::Ok)
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> FmiResult {
        self.state = State::Terminated;
        Ok(Status::Ok)
    }

    /// fmi2Reset: back to Instantiated with all defaults.
    pub fn reset(&mut self) -> FmiResult {
        self.state = State::Instantiated;
        self.params = Parameters::default();
        self.inputs = Inputs::default();
        self.sim = None;
        self.start_time = 0.0;
        self.stop_time = None;
        Ok(Status::Ok)
    }

    /// The simulation for reading outputs (built on demand in initialization mode).
    fn simulation(&mut self) -> Result<&mut Simulation, Failure> {
        if self.sim.is_none() {
            self.sim = Some(self.build()?);
        }
        Ok(self.sim.as_mut().expect("just built"))
    }

    fn expect_type(vr: u32, want: &str) -> Result<Vr, Failure> {
        let v = Vr::from_u32(vr)
            .ok_or_else(|| Failure::error(format!("unknown value reference {vr}")))?;
        let ty = match v.info().ty {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
            Type::Enumeration(_) => "Integer",
        };
        if ty != want {
            return Err(Failure::error(format!(
                "{} is of type {ty}, not {want}",
                value_name(vr)
            )));
        }
        Ok(v)
    }

    /// Reads one Real.
    pub fn get_real(&mut self, vr: u32) -> Result<f64, Failure> {
        let v = Self::expect_type(vr, "Real")?;
        let p = &self.params;
        let i = &self.inputs;
        Ok(match v {
            Vr::AirshipX => i.position.x,
            Vr::AirshipY => i.position.y,
            Vr::AirshipZ => i.position.z,
            Vr::AirshipVx => i.velocity.x,
            Vr::AirshipVy => i.velocity.y,
            Vr::AirshipVz => i.velocity.z,
            Vr::AirshipAx => i.acceleration.x,
            Vr::AirshipAy => i.acceleration.y,
            Vr::AirshipAz => i.acceleration.z,
            Vr::WindVx => i.wind.x,
            Vr::WindVy => i.wind.y,
            Vr::WindVz => i.wind.z,
            Vr::WinchRate => i.winch_rate,
            Vr::TetherLinearDensity => p.linear_density,
            Vr::TetherDiameter => p.diameter,
            Vr::TetherCdNormal => p.cd_normal,
            Vr::TetherCdTangential => p.cd_tangential,
            Vr::BodyMass => p.body_mass,
            Vr::BodyCdArea => p.body_cd_area,
            Vr::EnvGravity => p.gravity,
            Vr::EnvAirDensity => p.air_density,
            Vr::SolverTolerance => p.tolerance,
            Vr::WinchMinLength => p.min_length,
            Vr::WinchMaxLength => p.max_length,
            Vr::TetherLength
                if matches!(self.state, State::Instantiated | State::InitializationMode) =>
            {
                p.length
            }
            Vr::SolverLengthError => self.simulation()?.length_error(),
            Vr::WinchRemeshJump => self.simulation()?.remesh().1,
            _ => {
                let o = self.simulation()?.outputs();
                match v {
                    Vr::BodyX => o.body_position.x,
                    Vr::BodyY => o.body_position.y,
                    Vr::BodyZ => o.body_position.z,
                    Vr::BodyVx => o.body_velocity.x,
                    Vr::BodyVy => o.body_velocity.y,
                    Vr::BodyVz => o.body_velocity.z,
                    Vr::TopFx => o.top_force.x,
                    Vr::TopFy => o.top_force.y,
                    Vr::TopFz => o.top_force.z,
                    Vr::TopTension => o.top_tension,
                    Vr::TetherLength => o.length,
                    Vr::TetherMinTension => o.min_tension,
                    _ => unreachable!("every Real is listed above"),
                }
            }
        })
    }

    /// Reads one Integer or Enumeration.
    pub fn get_integer(&mut self, vr: u32) -> Result<i32, Failure> {
        let v = Self::expect_type(vr, "Integer")?;
        Ok(match v {
            Vr::TetherSegments => self.params.segments,
            Vr::EnvAtmosphere => self.params.atmosphere as i32,
            Vr::InitMode => self.params.init_mode as i32,
            Vr::WinchRemeshEvents => self.simulation()?.remesh().0.min(i32::MAX as u64) as i32,
            Vr::SolverEvaluations => {
                self.simulation()?.stats().evaluations.min(i32::MAX as u64) as i32
            }
            _ => unreachable!("every Integer is listed above"),
        })
    }

    /// Reads one Boolean.
    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, Failure> {
        let v = Self::expect_type(vr, "Boolean")?;
        Ok(match v {
            Vr::ModelPlanar => self.params.planar,
            _ => unreachable!("every Boolean is listed above"),
        })
    }

    /// Checks that a variable may be set in the current state.
    fn settable(&self, v: Vr) -> Result<(), Failure> {
        let info = v.info();
        let before_init = matches!(self.state, State::Instantiated | State::InitializationMode);
        let ok = match (info.causality, info.variability) {
            (Causality::Input, _) => true,
            (Causality::Parameter, Variability::Tunable) => true,
            (Causality::Parameter, Variability::Fixed) => before_init,
            (Causality::Output, _) if info.initial == Some(Initial::Exact) => before_init,
            _ => false,
        };
        if ok {
            return Ok(());
        }
        let why = match info.causality {
            Causality::Parameter | Causality::Output if info.initial == Some(Initial::Exact) => {
                "it is fixed and can only be set before fmi2ExitInitializationMode"
            }
            _ => "it is computed by the FMU",
        };
        Err(Failure::error(format!("cannot set {}: {why}", info.name)))
    }

    fn check_range(v: Vr, x: f64) -> Result<(), Failure> {
        let info = v.info();
        let lo = info.min.unwrap_or(f64::NEG_INFINITY);
        let hi = info.max.unwrap_or(f64::INFINITY);
        if x.is_finite() && x >= lo && x <= hi {
            return Ok(());
        }
        let range = match (info.min, info.max) {
            (Some(a), Some(b)) => format!("[{}, {}]", number(a), number(b)),
            _ => "any finite value".into(),
        };
        Err(ModelError::InvalidParameter {
            name: info.name,
            value: number(x),
            range,
        }
        .into())
    }

    /// Sets several Reals at once: all are checked before any takes effect.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> FmiResult {
        let (mut p, mut i) = (self.params, self.inputs);
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::expect_type(vr, "Real")?;
            self.settable(v)?;
            if v.info().causality == Causality::Input {
                if !x.is_finite() {
                    return Err(ModelError::NonFiniteInput {
                        name: v.info().name,
                        value: x,
                    }
                    .into());
                }
            } else {
                Self::check_range(v, x)?;
            }
            let slot: &mut f64 = match v {
                Vr::AirshipX => &mut i.position.x,
                Vr::AirshipY => &mut i.position.y,
                Vr::AirshipZ => &mut i.position.z,
                Vr::AirshipVx => &mut i.velocity.x,
                Vr::AirshipVy => &mut i.velocity.y,
                Vr::AirshipVz => &mut i.velocity.z,
                Vr::AirshipAx => &mut i.acceleration.x,
                Vr::AirshipAy => &mut i.acceleration.y,
                Vr::AirshipAz => &mut i.acceleration.z,
                Vr::WindVx => &mut i.wind.x,
                Vr::WindVy => &mut i.wind.y,
                Vr::WindVz => &mut i.wind.z,
                Vr::WinchRate => &mut i.winch_rate,
                Vr::TetherLength => &mut p.length,
                Vr::TetherLinearDensity => &mut p.linear_density,
                Vr::TetherDiameter => &mut p.diameter,
                Vr::TetherCdNormal => &mut p.cd_normal,
                Vr::TetherCdTangential => &mut p.cd_tangential,
                Vr::BodyMass => &mut p.body_mass,
                Vr::BodyCdArea => &mut p.body_cd_area,
                Vr::EnvGravity => &mut p.gravity,
                Vr::EnvAirDensity => &mut p.air_density,
                Vr::SolverTolerance => &mut p.tolerance,
                Vr::WinchMinLength => &mut p.min_length,
                Vr::WinchMaxLength => &mut p.max_length,
                _ => unreachable!("settable() refused the others"),
            };
            *slot = x;
        }
        self.commit(p, i);
        Ok(Status::Ok)
    }

    /// Sets several Integers or Enumerations at once, all checked first.
    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> FmiResult {
        let mut p = self.params;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::expect_type(vr, "Integer")?;
            self.settable(v)?;
            match v {
                Vr::TetherSegments => {
                    Self::check_range(v, x as f64)?;
                    p.segments = x;
                }
                Vr::EnvAtmosphere => {
                    p.atmosphere = match x {
                        1 => AtmosphereKind::Constant,
                        2 => AtmosphereKind::Isa,
                        _ => {
                            return Err(Failure::error(format!(
                                "env.atmosphere = {x} is out of range: valid is 1 (constant) or 2 (isa)"
                            )));
                        }
                    }
                }
                Vr::InitMode => {
                    p.init_mode = match x {
                        1 => InitMode::Equilibrium,
                        2 => InitMode::Hanging,
                        _ => {
                            return Err(Failure::error(format!(
                                "init.mode = {x} is out of range: valid is 1 (equilibrium) or 2 (hanging)"
                            )));
                        }
                    }
                }
                _ => unreachable!("settable() refused the others"),
            }
        }
        self.commit(p, self.inputs);
        Ok(Status::Ok)
    }

    /// Sets several Booleans at once, all checked first.
    pub fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> FmiResult {
        let mut p = self.params;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::expect_type(vr, "Boolean")?;
            self.settable(v)?;
            match v {
                Vr::ModelPlanar => p.planar = x,
                _ => unreachable!("settable() refused the others"),
            }
        }
        self.commit(p, self.inputs);
        Ok(Status::Ok)
    }

    fn commit(&mut self, params: Parameters, inputs: Inputs) {
        let changed_params = params != self.params;
        self.params = params;
        self.inputs = inputs;
        match self.state {
            State::Instantiated | State::InitializationMode => {
                if changed_params || self.sim.as_ref().is_some_and(|s| *s.inputs() != inputs) {
                    self.sim = None;
                }
            }
            _ => {
                if let Some(sim) = self.sim.as_mut() {
                    if changed_params {
                        sim.set_tunables(&params);
                    }
                    sim.set_inputs(inputs);
                }
            }
        }
    }

    /// fmi2DoStep.
    pub fn do_step(&mut self, t: f64, h: f64) -> FmiResult {
        if !(h > 0.0 && h.is_finite()) {
            return Err(Failure::error(format!(
                "communicationStepSize = {h} must be positive and finite"
            )));
        }
        let sim = self
            .sim
            .as_mut()
            .ok_or_else(|| Failure::error("no simulation"))?;
        let now = sim.time();
        if !t.is_finite() || (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(Failure::error(format!(
                "currentCommunicationPoint = {t} s does not match the FMU's time {now} s"
            )));
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + 1e-9 * stop.abs().max(1.0)
        {
            return Err(Failure::error(format!(
                "t + h = {} s is past stopTime = {stop} s",
                t + h
            )));
        }
        match sim.step(h) {
            Ok(()) => {
                let notices = sim.take_notices();
                for n in &notices {
                    self.logger
                        .status(Status::Warning, &format!("fmi2DoStep: {n}"));
                }
                Ok(if notices.is_empty() {
                    Status::Ok
                } else {
                    Status::Warning
                })
            }
            Err(e) => {
                self.state = State::StepFailed;
                Err(e.into())
            }
        }
    }

    /// fmi2LastSuccessfulTime.
    pub fn last_successful_time(&self) -> f64 {
        self.sim.as_ref().map_or(self.start_time, |s| s.time())
    }

    /// Copies everything an FMU state restores.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            state: self.state,
            params: self.params,
            inputs: self.inputs,
            sim: self.sim.clone(),
            start_time: self.start_time,
            stop_time: self.stop_time,
        }
    }

    /// Restores a snapshot.
    pub fn restore(&mut self, s: &Snapshot) {
        self.state = s.state;
        self.params = s.params;
        self.inputs = s.inputs;
        self.sim = s.sim.clone();
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
    }
}
