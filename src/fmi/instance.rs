//! One FMU instance: the standard's state machine, the variable values, and the simulation.
//!
//! Every operation returns `Result<Status, Failure>`; the boundary in `functions.rs` turns it
//! into an fmi2Status and a log line in one place.

use nalgebra::Vector3;

use super::logger::Logger;
use super::types::Status;
use crate::bytes::{ByteReader, ByteWriter, frame, unframe};
use crate::error::ModelError;
use crate::params::{AtmosphereKind, InitMode, Parameters, SolverMethod, TetherLevel};
use crate::simulation::{InputRates, Inputs, Simulation};
use crate::variables::{
    Causality, Initial, Type, VARIABLES, Variability, Vr, check_choice, output_rate_value,
    output_value, shape_point_of,
};

/// True when every input's value reference is below 64: fmi2SetReal marks the inputs it sets
/// in a u64 by value reference (no allocation), so inputs must keep the low references; the
/// variables beyond (outputs, parameters, locals) are never marked.
const fn inputs_fit_the_mask() -> bool {
    let mut i = 0;
    while i < VARIABLES.len() {
        if matches!(VARIABLES[i].causality, Causality::Input) && VARIABLES[i].vr as u32 >= 64 {
            return false;
        }
        i += 1;
    }
    true
}
const _: () = assert!(inputs_fit_the_mask());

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
    rates: InputRates,
    sim: Option<Simulation>,
    start_time: f64,
    stop_time: Option<f64>,
}

impl Snapshot {
    /// The serialized form: a framed, versioned, checksummed byte string bound to this build's
    /// GUID (see [`crate::bytes::frame`]).
    pub fn serialize(&self, guid: &str) -> Vec<u8> {
        let mut w = ByteWriter::default();
        w.u64(self.state as u64);
        self.params.encode(&mut w);
        self.inputs.encode(&mut w);
        for v in [self.rates.jerk, self.rates.snap, self.rates.wind_rate] {
            v.iter().for_each(|&x| w.f64(x));
        }
        w.f64(self.start_time);
        w.opt_f64(self.stop_time);
        w.bool(self.sim.is_some());
        if let Some(sim) = &self.sim {
            sim.encode(&mut w);
        }
        frame(guid, &w.bytes)
    }

    /// Reads a serialized state, refusing anything truncated, corrupted or foreign.
    pub fn deserialize(bytes: &[u8], guid: &str) -> Result<Snapshot, String> {
        let payload = unframe(guid, bytes)?;
        let mut r = ByteReader::new(payload);
        let state = match r.u64()? {
            s if s == State::Instantiated as u64 => State::Instantiated,
            s if s == State::InitializationMode as u64 => State::InitializationMode,
            s if s == State::StepComplete as u64 => State::StepComplete,
            s if s == State::StepFailed as u64 => State::StepFailed,
            s if s == State::StepCanceled as u64 => State::StepCanceled,
            s if s == State::Terminated as u64 => State::Terminated,
            s if s == State::Error as u64 => State::Error,
            s => return Err(format!("unknown instance state {s}")),
        };
        let params = Parameters::decode(&mut r)?;
        let inputs = Inputs::decode(&mut r)?;
        let mut v = [0.0; 9];
        for x in v.iter_mut() {
            *x = r.f64()?;
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err("input derivatives must be finite".into());
        }
        let rates = InputRates {
            jerk: Vector3::new(v[0], v[1], v[2]),
            snap: Vector3::new(v[3], v[4], v[5]),
            wind_rate: Vector3::new(v[6], v[7], v[8]),
        };
        let start_time = r.f64()?;
        let stop_time = r.opt_f64()?;
        let sim = if r.bool()? {
            Some(Simulation::decode(&mut r)?)
        } else {
            None
        };
        r.finish()?;
        if !start_time.is_finite() {
            return Err("start time must be finite".into());
        }
        Ok(Snapshot {
            state,
            params,
            inputs,
            rates,
            sim,
            start_time,
            stop_time,
        })
    }
}

/// One instance.
pub struct Instance {
    /// Copied instance name.
    pub name: String,
    /// This build's GUID, computed once at fmi2Instantiate (it binds serialized states).
    pub guid: String,
    /// Copied resource location (unused by the model; kept for diagnostics).
    pub resource_location: String,
    /// The master's logger.
    pub logger: Logger,
    /// Current state of the state machine.
    pub state: State,
    params: Parameters,
    inputs: Inputs,
    /// Input derivatives for the next fmi2DoStep (cleared by it).
    rates: InputRates,
    /// The running simulation (after initialization), or a provisional one in initialization
    /// mode, rebuilt when a parameter or input changes.
    sim: Option<Simulation>,
    start_time: f64,
    stop_time: Option<f64>,
    /// Addresses of the FMU states this instance handed out and has not freed.
    pub live_states: Vec<usize>,
}

/// The input value a value reference names, if it names an input.
fn input_slot(inputs: &mut Inputs, v: Vr) -> Option<&mut f64> {
    Some(match v {
        Vr::AirshipX => &mut inputs.position.x,
        Vr::AirshipY => &mut inputs.position.y,
        Vr::AirshipZ => &mut inputs.position.z,
        Vr::AirshipVx => &mut inputs.velocity.x,
        Vr::AirshipVy => &mut inputs.velocity.y,
        Vr::AirshipVz => &mut inputs.velocity.z,
        Vr::AirshipAx => &mut inputs.acceleration.x,
        Vr::AirshipAy => &mut inputs.acceleration.y,
        Vr::AirshipAz => &mut inputs.acceleration.z,
        Vr::WindVx => &mut inputs.wind.x,
        Vr::WindVy => &mut inputs.wind.y,
        Vr::WindVz => &mut inputs.wind.z,
        Vr::WinchRate => &mut inputs.winch_rate,
        _ => return None,
    })
}

/// The Real parameter a value reference names, if it names one (tether.length included: its
/// start value is the initial length).
fn real_parameter_slot(p: &mut Parameters, v: Vr) -> Option<&mut f64> {
    Some(match v {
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
        Vr::TetherAxialStiffness => &mut p.axial_stiffness,
        Vr::TetherAxialDamping => &mut p.axial_damping,
        Vr::SolverMaxWork => &mut p.max_work,
        _ => return None,
    })
}

/// How far a master's communication point may differ from the FMU's time `now` (s) before a
/// step of `h` (s) is refused: the round-off of clocks that add steps or count nanoseconds
/// (a few ulps of the time), and never as much as a thousandth of the step, so a repeated or
/// skipped point is always caught.
pub fn time_tolerance(now: f64, h: f64) -> f64 {
    let ulps = 16.0 * f64::EPSILON * now.abs().max(1.0);
    ulps.min(1e-3 * h).max(f64::MIN_POSITIVE)
}

/// A number as a person writes it: integers plainly, others in the shorter of the two notations.
fn number(x: f64) -> String {
    let m = x.abs();
    if x.is_finite() && x == x.trunc() && m < 1e4 {
        format!("{}", x as i64)
    } else if !x.is_finite() || (m > 1e-2 && m < 1e4) {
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
    pub fn new(name: String, guid: String, resource_location: String, logger: Logger) -> Self {
        Instance {
            name,
            guid,
            resource_location,
            logger,
            state: State::Instantiated,
            params: Parameters::default(),
            inputs: Inputs::default(),
            rates: InputRates::default(),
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
        self.rates = InputRates::default();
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
        let (mut i, mut p) = (self.inputs, self.params);
        if let Some(x) = input_slot(&mut i, v) {
            return Ok(*x);
        }
        if v != Vr::TetherLength
            && let Some(x) = real_parameter_slot(&mut p, v)
        {
            return Ok(*x);
        }
        Ok(match v {
            Vr::TetherLength
                if matches!(self.state, State::Instantiated | State::InitializationMode) =>
            {
                p.length
            }
            Vr::SolverLengthError => self.simulation()?.length_error(),
            Vr::WinchRemeshJump => self.simulation()?.remesh().1,
            _ => match shape_point_of(v) {
                Some((k, axis)) => self.simulation()?.shape()[k][axis],
                None => output_value(&self.simulation()?.outputs(), v)
                    .expect("every other Real is an output"),
            },
        })
    }

    /// Reads one Integer (a choice parameter's code included).
    pub fn get_integer(&mut self, vr: u32) -> Result<i32, Failure> {
        let v = Self::expect_type(vr, "Integer")?;
        Ok(match v {
            Vr::TetherSegments => self.params.segments,
            Vr::SolverMaxSteps => self.params.max_steps,
            Vr::EnvAtmosphere => self.params.atmosphere as i32,
            Vr::SolverMethod => self.params.method as i32,
            Vr::InitMode => self.params.init_mode as i32,
            Vr::ModelTether => self.params.level as i32,
            Vr::TetherSlackSegments => self.simulation()?.outputs().slack_segments as i32,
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
        // Which inputs this call sets, by value reference (a mask: no allocation here).
        let mut set = 0u64;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::expect_type(vr, "Real")?;
            self.settable(v)?;
            if v.info().causality == Causality::Input && !x.is_finite() {
                return Err(ModelError::NonFiniteInput {
                    name: v.info().name,
                    value: x,
                }
                .into());
            }
            Self::check_range(v, x)?;
            let slot = match input_slot(&mut i, v) {
                Some(slot) => {
                    set |= 1 << (v as u32);
                    slot
                }
                None => real_parameter_slot(&mut p, v).expect("settable() refused the others"),
            };
            *slot = x;
        }
        self.commit(p, i, set);
        Ok(Status::Ok)
    }

    /// Sets several Integers (choice codes included) at once, all checked first.
    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> FmiResult {
        let mut p = self.params;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::expect_type(vr, "Integer")?;
            self.settable(v)?;
            check_choice(v.info(), x).map_err(Failure::error)?;
            match v {
                Vr::ModelTether => p.level = TetherLevel::from_code(x).expect("checked above"),
                Vr::TetherSegments => {
                    Self::check_range(v, x as f64)?;
                    p.segments = x;
                }
                Vr::SolverMaxSteps => {
                    Self::check_range(v, x as f64)?;
                    p.max_steps = x;
                }
                Vr::SolverMethod => p.method = SolverMethod::from_code(x).expect("checked above"),
                Vr::EnvAtmosphere => {
                    p.atmosphere = AtmosphereKind::from_code(x).expect("checked above")
                }
                Vr::InitMode => p.init_mode = InitMode::from_code(x).expect("checked above"),
                _ => unreachable!("settable() refused the others"),
            }
        }
        self.commit(p, self.inputs, 0);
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
        self.commit(p, self.inputs, 0);
        Ok(Status::Ok)
    }

    /// Takes checked values into effect. `set` marks (bit = value reference) the input
    /// components the master set;
    /// after initialization only those replace the simulation's attachment state, while the
    /// others keep following the motion of the last step.
    fn commit(&mut self, params: Parameters, inputs: Inputs, set: u64) {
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
                    let (mut effective, mut given) = (*sim.inputs(), inputs);
                    let inputs = VARIABLES.iter().filter(|v| v.causality == Causality::Input);
                    for v in inputs.map(|v| v.vr) {
                        if set & (1 << (v as u32)) != 0 {
                            let x = *input_slot(&mut given, v).expect("only inputs are listed");
                            *input_slot(&mut effective, v).expect("only inputs are listed") = x;
                        }
                    }
                    sim.set_inputs(effective);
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
        if !t.is_finite() || (t - now).abs() > time_tolerance(now, h) {
            let what = if t < now {
                "a repeated or earlier communication point"
            } else {
                "a skipped interval"
            };
            return Err(Failure::error(format!(
                "currentCommunicationPoint = {t} s does not match the FMU's time {now} s \
                 ({what}: they differ by {} s, more than the round-off of a master's clock)",
                number(t - now)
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
        sim.align_time(t);
        let rates = std::mem::take(&mut self.rates);
        match sim.step_with(h, &rates) {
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

    /// fmi2SetRealInputDerivatives: all values checked before any takes effect.
    ///
    /// Used: order 1 and 2 of the acceleration inputs (jerk, snap) and order 1 of the wind.
    /// Accepted and not needed: derivatives of position and velocity inputs (the velocity and
    /// acceleration inputs already give them), higher orders, and those of winch.rate (the
    /// winch rate is held constant over a step).
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> FmiResult {
        let mut rates = self.rates;
        for ((&vr, &order), &x) in vrs.iter().zip(orders).zip(values) {
            let v = Self::expect_type(vr, "Real")?;
            if v.info().causality != Causality::Input {
                return Err(Failure::error(format!(
                    "{} is not an input",
                    value_name(vr)
                )));
            }
            if order < 1 {
                return Err(Failure::error(format!(
                    "order {order} for {} must be >= 1",
                    v.info().name
                )));
            }
            if !x.is_finite() {
                return Err(Failure::error(format!(
                    "derivative of order {order} of {} = {x} refused: it must be finite",
                    v.info().name
                )));
            }
            let slot = match (v, order) {
                (Vr::AirshipAx, 1) => Some(&mut rates.jerk.x),
                (Vr::AirshipAy, 1) => Some(&mut rates.jerk.y),
                (Vr::AirshipAz, 1) => Some(&mut rates.jerk.z),
                (Vr::AirshipAx, 2) => Some(&mut rates.snap.x),
                (Vr::AirshipAy, 2) => Some(&mut rates.snap.y),
                (Vr::AirshipAz, 2) => Some(&mut rates.snap.z),
                (Vr::WindVx, 1) => Some(&mut rates.wind_rate.x),
                (Vr::WindVy, 1) => Some(&mut rates.wind_rate.y),
                (Vr::WindVz, 1) => Some(&mut rates.wind_rate.z),
                _ => None,
            };
            if let Some(slot) = slot {
                *slot = x;
            }
        }
        self.rates = rates;
        Ok(Status::Ok)
    }

    /// fmi2GetRealOutputDerivatives (order 1 only).
    pub fn output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> FmiResult {
        let rates = self.rates;
        let r = self.simulation()?.output_rates(&rates);
        for ((&vr, &order), o) in vrs.iter().zip(orders).zip(out.iter_mut()) {
            let v = Self::expect_type(vr, "Real")?;
            if v.info().causality != Causality::Output {
                return Err(Failure::error(format!(
                    "{} is not an output",
                    value_name(vr)
                )));
            }
            if order != 1 {
                return Err(Failure::error(format!(
                    "order {order} for {}: maxOutputDerivativeOrder is 1",
                    v.info().name
                )));
            }
            *o = output_rate_value(&r, v).expect("every Real output has a rate");
        }
        Ok(Status::Ok)
    }

    /// fmi2GetDirectionalDerivative: d(outputs)/d(inputs) along `dv_known`.
    ///
    /// The top force's response to the airship acceleration is analytic (minus the apparent
    /// mass, from the link system); every other partial is a central difference of the output
    /// map at the current state (the acceleration parts of it are linear, so those differences
    /// are exact to round-off).
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        out: &mut [f64],
    ) -> FmiResult {
        let mut known = Vec::with_capacity(knowns.len());
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = Self::expect_type(vr, "Real")?;
            if v.info().causality != Causality::Input {
                return Err(Failure::error(format!(
                    "known {} is not an input",
                    value_name(vr)
                )));
            }
            if !dv.is_finite() {
                return Err(Failure::error(format!(
                    "dvKnown for {} = {dv} must be finite",
                    v.info().name
                )));
            }
            known.push((v, dv));
        }
        let mut wanted = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            let v = Self::expect_type(vr, "Real")?;
            if v.info().causality != Causality::Output {
                return Err(Failure::error(format!(
                    "unknown {} is not an output",
                    value_name(vr)
                )));
            }
            wanted.push(v);
        }
        let is_acc = |v: Vr| matches!(v, Vr::AirshipAx | Vr::AirshipAy | Vr::AirshipAz);
        let sim = self.simulation()?;
        let base = *sim.inputs();
        let shifted = |part: &dyn Fn(Vr) -> bool, eps: f64| {
            let mut inp = base;
            for &(v, dv) in &known {
                if part(v) {
                    *input_slot(&mut inp, v).expect("knowns are inputs") += eps * dv;
                }
            }
            inp
        };
        let central = |sim: &mut Simulation, part: &dyn Fn(Vr) -> bool| -> Vec<f64> {
            // An absolute step of 1e-6 (m, m/s, m/s^2) in the largest component: truncation
            // O(1e-12) of the third derivative, round-off about 1e-16 |x| / 1e-6.
            let size = known
                .iter()
                .filter(|(v, _)| part(*v))
                .fold(0.0f64, |m, &(_, dv)| m.max(dv.abs()));
            if size == 0.0 {
                return vec![0.0; wanted.len()];
            }
            let eps = 1e-6 / size;
            let plus = sim.outputs_at(&shifted(part, eps));
            let minus = sim.outputs_at(&shifted(part, -eps));
            let value = |o, v| output_value(o, v).expect("unknowns are outputs");
            wanted
                .iter()
                .map(|&v| (value(&plus, v) - value(&minus, v)) / (2.0 * eps))
                .collect()
        };
        let rest = central(sim, &|v| !is_acc(v));
        let by_acc = central(sim, &is_acc);
        let mut da = Vector3::zeros();
        for &(v, dv) in &known {
            match v {
                Vr::AirshipAx => da.x += dv,
                Vr::AirshipAy => da.y += dv,
                Vr::AirshipAz => da.z += dv,
                _ => {}
            }
        }
        let df = sim.top_force_by_acceleration() * da;
        let force = sim.outputs().top_force;
        for (k, (o, v)) in out.iter_mut().zip(&wanted).enumerate() {
            *o = rest[k]
                + match v {
                    Vr::TopFx => df.x,
                    Vr::TopFy => df.y,
                    Vr::TopFz => df.z,
                    Vr::TopTension if force.norm() > 0.0 => force.dot(&df) / force.norm(),
                    _ => by_acc[k],
                };
        }
        Ok(Status::Ok)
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
            rates: self.rates,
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
        self.rates = s.rates;
        self.sim = s.sim.clone();
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
    }
}
