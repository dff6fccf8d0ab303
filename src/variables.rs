//! The variable table: the single source of truth for names, value references, types,
//! causalities, units and start values. modelDescription.xml is generated from it, and the
//! FMI boundary resolves value references through [`Vr`], so the two cannot disagree.

use crate::params::Parameters;
use crate::simulation::{OutputRates, Outputs};

/// Value references. The discriminant is the value reference and the table index.
#[allow(missing_docs)]
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vr {
    AirshipX,
    AirshipY,
    AirshipZ,
    AirshipVx,
    AirshipVy,
    AirshipVz,
    AirshipAx,
    AirshipAy,
    AirshipAz,
    WindVx,
    WindVy,
    WindVz,
    WinchRate,
    BodyX,
    BodyY,
    BodyZ,
    BodyVx,
    BodyVy,
    BodyVz,
    TopFx,
    TopFy,
    TopFz,
    TopTension,
    TetherLength,
    TetherMinTension,
    TetherLinearDensity,
    TetherDiameter,
    TetherCdNormal,
    TetherCdTangential,
    BodyMass,
    BodyCdArea,
    EnvGravity,
    EnvAirDensity,
    SolverTolerance,
    TetherSegments,
    EnvAtmosphere,
    InitMode,
    ModelPlanar,
    SolverEvaluations,
    SolverLengthError,
    WinchMinLength,
    WinchMaxLength,
    WinchRemeshEvents,
    WinchRemeshJump,
    SolverMaxSteps,
    SolverMethod,
    ModelTether,
    TetherAxialStiffness,
    TetherAxialDamping,
    TetherMaxTension,
    TetherSlackSegments,
    SolverMaxWork,
    TetherShape0X,
    TetherShape0Y,
    TetherShape0Z,
    TetherShape1X,
    TetherShape1Y,
    TetherShape1Z,
    TetherShape2X,
    TetherShape2Y,
    TetherShape2Z,
    TetherShape3X,
    TetherShape3Y,
    TetherShape3Z,
    TetherShape4X,
    TetherShape4Y,
    TetherShape4Z,
    TetherShape5X,
    TetherShape5Y,
    TetherShape5Z,
    TetherShape6X,
    TetherShape6Y,
    TetherShape6Z,
    TetherShape7X,
    TetherShape7Y,
    TetherShape7Z,
    TetherShape8X,
    TetherShape8Y,
    TetherShape8Z,
    TetherShape9X,
    TetherShape9Y,
    TetherShape9Z,
    TetherShape10X,
    TetherShape10Y,
    TetherShape10Z,
    TopMeanFx,
    TopMeanFy,
    TopMeanFz,
}

impl Vr {
    /// The value reference for a raw number, if it names a variable.
    pub fn from_u32(vr: u32) -> Option<Vr> {
        VARIABLES.get(vr as usize).map(|v| v.vr)
    }

    /// This variable's row in the table.
    pub fn info(self) -> &'static Variable {
        &VARIABLES[self as usize]
    }
}

/// FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    /// fmi2Real.
    Real,
    /// fmi2Integer (choice parameters too: their codes are in [`Variable::choices`], since
    /// OSP libcosim and Ecos cannot set Enumerations).
    Integer,
    /// fmi2Boolean.
    Boolean,
}

/// `env.atmosphere`'s codes (see [`crate::params::AtmosphereKind`]).
pub const ATMOSPHERE: &[Choice] = &[
    ("constant", 1, "env.air_density everywhere"),
    ("isa", 2, "ISA-1976 density at each node's altitude"),
];

/// `init.mode`'s codes (see [`crate::params::InitMode`]).
pub const INIT_MODE: &[Choice] = &[
    ("equilibrium", 1, "steady shape under the initial inputs"),
    ("hanging", 2, "straight down, moving with the airship"),
];

/// `solver.method`'s codes (see [`crate::params::SolverMethod`]).
pub const SOLVER_METHOD: &[Choice] = &[
    (
        "auto",
        1,
        "per communication step: explicit where its stability bound 0.9 / omega_max allows the whole step or the tolerance keeps the steps below it anyway, else implicit",
    ),
    (
        "implicit",
        2,
        "linearly implicit Rosenbrock-W, L-stable: ROS2 (order 2) at solver.tolerance >= 1e-5, ROS34PW2 (order 3) below; damps the chain's fast modes",
    ),
    (
        "explicit",
        3,
        "Dormand-Prince 5(4): resolves every mode, step below 0.9 / omega_max",
    ),
];

/// A choice parameter: an Integer, fixed, its range the codes 1..=len (each `choices` list
/// numbers its options from 1).
const fn choice(
    vr: Vr,
    name: &'static str,
    description: &'static str,
    choices: &'static [Choice],
) -> Variable {
    Variable {
        vr,
        name,
        ty: Type::Integer,
        causality: C::Parameter,
        variability: V::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        min: Some(1.0),
        max: Some(choices.len() as f64),
        description,
        depends_on: &[],
        choices,
    }
}

/// FMI causality.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

/// FMI variability.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI `initial` attribute (None: not given, as for inputs).
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

/// One row of the table.
#[derive(Debug)]
pub struct Variable {
    /// Value reference (also the table index).
    pub vr: Vr,
    /// Structured name, as in the interface.
    pub name: &'static str,
    /// Base type.
    pub ty: Type,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, where the XML gives one.
    pub initial: Option<Initial>,
    /// Unit (declared in UnitDefinitions), if physical.
    pub unit: Option<&'static str>,
    /// Smallest valid value, where one exists.
    pub min: Option<f64>,
    /// Largest valid value, where one exists.
    pub max: Option<f64>,
    /// One-line meaning.
    pub description: &'static str,
    /// Inputs an output depends on directly (outputs only).
    pub depends_on: &'static [Vr],
    /// The codes of a choice parameter (an Integer whose values name options), else empty.
    pub choices: &'static [Choice],
}

/// One option of a choice parameter: (name, code, meaning).
pub type Choice = (&'static str, i32, &'static str);

/// `model.tether`'s codes (see [`crate::params::TetherLevel`]).
pub const TETHER_LEVEL: &[Choice] = &[
    (
        "rigid",
        1,
        "rigid links between lumped masses (the seed paper's model)",
    ),
    (
        "elastic",
        2,
        "tension-only elastic segments (EA, BA) between the same lumped masses: stretch, slack, snap loads",
    ),
    (
        "quasi_static",
        3,
        "steady shape of the continuous tether at each communication point: no dynamics, cost independent of tether.segments",
    ),
];

/// Checks `x` against a choice parameter's codes; the error names every valid code.
pub fn check_choice(v: &Variable, x: i32) -> Result<(), String> {
    if v.choices.is_empty() || v.choices.iter().any(|c| c.1 == x) {
        return Ok(());
    }
    let names: Vec<String> = v
        .choices
        .iter()
        .map(|(n, c, _)| format!("{c} ({n})"))
        .collect();
    let (last, rest) = names.split_last().expect("a choice parameter has choices");
    let list = if rest.is_empty() {
        last.clone()
    } else {
        format!("{} or {last}", rest.join(", "))
    };
    Err(format!("{} = {x} is out of range: valid is {list}", v.name))
}

/// The value of an output variable among `o`, where `v` is one.
pub fn output_value(o: &Outputs, v: Vr) -> Option<f64> {
    Some(match v {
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
        Vr::TopMeanFx => o.top_mean_force.x,
        Vr::TopMeanFy => o.top_mean_force.y,
        Vr::TopMeanFz => o.top_mean_force.z,
        Vr::TetherLength => o.length,
        Vr::TetherMinTension => o.min_tension,
        Vr::TetherMaxTension => o.max_tension,
        Vr::TetherSlackSegments => o.slack_segments as f64,
        _ => return None,
    })
}

/// The first time derivative of an output variable among `r`, where `v` is a Real output.
pub fn output_rate_value(r: &OutputRates, v: Vr) -> Option<f64> {
    Some(match v {
        Vr::BodyX => r.body_velocity.x,
        Vr::BodyY => r.body_velocity.y,
        Vr::BodyZ => r.body_velocity.z,
        Vr::BodyVx => r.body_acceleration.x,
        Vr::BodyVy => r.body_acceleration.y,
        Vr::BodyVz => r.body_acceleration.z,
        Vr::TopFx => r.top_force.x,
        Vr::TopFy => r.top_force.y,
        Vr::TopFz => r.top_force.z,
        Vr::TopTension => r.top_tension,
        Vr::TetherLength => r.length,
        Vr::TetherMinTension => r.min_tension,
        Vr::TetherMaxTension => r.max_tension,
        // The mean over the last step stays as it is until the next step ends.
        Vr::TopMeanFx | Vr::TopMeanFy | Vr::TopMeanFz => 0.0,
        _ => return None,
    })
}

use Causality as C;
use Variability as V;

/// The inputs every body output depends on at once, whatever the level: the airship's
/// altitude (the ISA density along the quasi-static shape), velocity and acceleration and the
/// wind (the loads of the quasi-static shape; the rigid chain's projection takes up velocity
/// mismatches). A component of the body's position also follows the same component of the
/// airship's position (the rigid chain moves with it, the elastic one absorbs the master's
/// small mismatches), and its velocity the winch rate (the rigid chain's projection, the
/// quasi-static shape's end). `tests/model_structure.rs` observes each of these.
macro_rules! body_dependencies {
    ($($extra:ident),*) => {
        &[
            $(Vr::$extra,)*
            Vr::AirshipZ,
            Vr::AirshipVx,
            Vr::AirshipVy,
            Vr::AirshipVz,
            Vr::AirshipAx,
            Vr::AirshipAy,
            Vr::AirshipAz,
            Vr::WindVx,
            Vr::WindVy,
            Vr::WindVz,
        ]
    };
}
const BODY_X: &[Vr] = body_dependencies!(AirshipX);
const BODY_Y: &[Vr] = body_dependencies!(AirshipY);
const BODY_Z: &[Vr] = body_dependencies!();
const BODY_VELOCITY: &[Vr] = body_dependencies!(WinchRate);
/// Every input (the top force and the tensions depend on each at once).
const ALL_INPUTS: &[Vr] = body_dependencies!(AirshipX, AirshipY, WinchRate);

/// Input bounds: far beyond any airship, tight enough that link vectors of centimetres keep
/// their precision as differences of absolute positions (ulp(1e7 m) = 2e-9 m).
const POSITION_BOUND: f64 = 1e7;
/// Velocity bound for airship and wind, m/s.
const VELOCITY_BOUND: f64 = 1e4;
/// Acceleration bound, m/s^2 (about 1000 g).
const ACCELERATION_BOUND: f64 = 1e4;

const fn input(
    vr: Vr,
    name: &'static str,
    unit: &'static str,
    description: &'static str,
) -> Variable {
    let bound = match unit.as_bytes() {
        b"m" => POSITION_BOUND,
        b"m/s" => VELOCITY_BOUND,
        _ => ACCELERATION_BOUND,
    };
    Variable {
        vr,
        name,
        ty: Type::Real,
        causality: C::Input,
        variability: V::Continuous,
        initial: None,
        unit: Some(unit),
        min: Some(-bound),
        max: Some(bound),
        description,
        depends_on: &[],
        choices: &[],
    }
}

const fn output(
    vr: Vr,
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    depends_on: &'static [Vr],
) -> Variable {
    Variable {
        vr,
        name,
        ty: Type::Real,
        causality: C::Output,
        variability: V::Continuous,
        initial: Some(Initial::Calculated),
        unit: Some(unit),
        min: None,
        max: None,
        description,
        depends_on,
        choices: &[],
    }
}

const fn parameter(
    vr: Vr,
    name: &'static str,
    variability: V,
    unit: Option<&'static str>,
    min: f64,
    max: f64,
    description: &'static str,
) -> Variable {
    Variable {
        vr,
        name,
        ty: Type::Real,
        causality: C::Parameter,
        variability,
        initial: Some(Initial::Exact),
        unit,
        min: Some(min),
        max: Some(max),
        description,
        depends_on: &[],
        choices: &[],
    }
}

const fn local(
    vr: Vr,
    name: &'static str,
    ty: Type,
    variability: V,
    description: &'static str,
) -> Variable {
    Variable {
        vr,
        name,
        ty,
        causality: C::Local,
        variability,
        initial: Some(Initial::Calculated),
        unit: None,
        min: None,
        max: None,
        description,
        depends_on: &[],
        choices: &[],
    }
}

/// A point of the tether's shape (a Real local in metres): `tether.shape[k].x|y|z` at
/// s / L = k / 10 along the deployed (unstretched) length, interpolated along the level's
/// discrete shape; computed when read (see [`shape_point_of`]).
const fn shape_point(vr: Vr, name: &'static str, description: &'static str) -> Variable {
    Variable {
        vr,
        name,
        ty: Type::Real,
        causality: C::Local,
        variability: V::Continuous,
        initial: Some(Initial::Calculated),
        unit: Some("m"),
        min: None,
        max: None,
        description,
        depends_on: &[],
        choices: &[],
    }
}

/// Where `v` is a shape point: (k, component), the point tether.shape[k] (s / L = k / 10)
/// and the axis (0 x, 1 y, 2 z).
pub fn shape_point_of(v: Vr) -> Option<(usize, usize)> {
    let first = Vr::TetherShape0X as usize;
    let i = (v as usize).checked_sub(first)?;
    (i < 3 * crate::model::SHAPE_POINTS).then_some((i / 3, i % 3))
}

/// Every variable, indexed by value reference.
pub const VARIABLES: &[Variable] = &[
    input(
        Vr::AirshipX,
        "airship.x",
        "m",
        "attachment point position, x",
    ),
    input(
        Vr::AirshipY,
        "airship.y",
        "m",
        "attachment point position, y",
    ),
    input(
        Vr::AirshipZ,
        "airship.z",
        "m",
        "attachment point altitude above mean sea level",
    ),
    input(
        Vr::AirshipVx,
        "airship.vx",
        "m/s",
        "attachment point velocity, x",
    ),
    input(
        Vr::AirshipVy,
        "airship.vy",
        "m/s",
        "attachment point velocity, y",
    ),
    input(
        Vr::AirshipVz,
        "airship.vz",
        "m/s",
        "attachment point velocity, z",
    ),
    input(
        Vr::AirshipAx,
        "airship.ax",
        "m/s2",
        "attachment point acceleration, x",
    ),
    input(
        Vr::AirshipAy,
        "airship.ay",
        "m/s2",
        "attachment point acceleration, y",
    ),
    input(
        Vr::AirshipAz,
        "airship.az",
        "m/s2",
        "attachment point acceleration, z",
    ),
    input(
        Vr::WindVx,
        "wind.vx",
        "m/s",
        "uniform wind (air velocity), x",
    ),
    input(
        Vr::WindVy,
        "wind.vy",
        "m/s",
        "uniform wind (air velocity), y",
    ),
    input(
        Vr::WindVz,
        "wind.vz",
        "m/s",
        "uniform wind (air velocity), z",
    ),
    input(
        Vr::WinchRate,
        "winch.rate",
        "m/s",
        "payout speed, > 0 pays out, < 0 reels in",
    ),
    output(Vr::BodyX, "body.x", "m", "end body position, x", BODY_X),
    output(Vr::BodyY, "body.y", "m", "end body position, y", BODY_Y),
    output(Vr::BodyZ, "body.z", "m", "end body altitude", BODY_Z),
    output(
        Vr::BodyVx,
        "body.vx",
        "m/s",
        "end body velocity, x",
        BODY_VELOCITY,
    ),
    output(
        Vr::BodyVy,
        "body.vy",
        "m/s",
        "end body velocity, y",
        BODY_VELOCITY,
    ),
    output(
        Vr::BodyVz,
        "body.vz",
        "m/s",
        "end body velocity, z",
        BODY_VELOCITY,
    ),
    output(
        Vr::TopFx,
        "top.fx",
        "N",
        "force of the tether on the airship at the attachment, x",
        ALL_INPUTS,
    ),
    output(
        Vr::TopFy,
        "top.fy",
        "N",
        "force of the tether on the airship at the attachment, y",
        ALL_INPUTS,
    ),
    output(
        Vr::TopFz,
        "top.fz",
        "N",
        "force of the tether on the airship at the attachment, z",
        ALL_INPUTS,
    ),
    output(
        Vr::TopTension,
        "top.tension",
        "N",
        "magnitude of the top force",
        ALL_INPUTS,
    ),
    Variable {
        vr: Vr::TetherLength,
        name: "tether.length",
        ty: Type::Real,
        causality: C::Output,
        variability: V::Continuous,
        initial: Some(Initial::Exact),
        unit: Some("m"),
        min: Some(1e-3),
        max: Some(1e6),
        description: "deployed (unstretched) length; its start value is the initial length",
        depends_on: &[],
        choices: &[],
    },
    output(
        Vr::TetherMinTension,
        "tether.min_tension",
        "N",
        "smallest link tension; < 0: the rigid model is pushing (slack)",
        ALL_INPUTS,
    ),
    parameter(
        Vr::TetherLinearDensity,
        "tether.linear_density",
        V::Fixed,
        Some("kg/m"),
        0.0,
        1e4,
        "tether mass per unit length (0.03 kg per 5.5 m, the paper's)",
    ),
    parameter(
        Vr::TetherDiameter,
        "tether.diameter",
        V::Fixed,
        Some("m"),
        0.0,
        10.0,
        "aerodynamic diameter",
    ),
    parameter(
        Vr::TetherCdNormal,
        "tether.cd_normal",
        V::Tunable,
        None,
        0.0,
        100.0,
        "cross-flow drag coefficient",
    ),
    parameter(
        Vr::TetherCdTangential,
        "tether.cd_tangential",
        V::Tunable,
        None,
        0.0,
        100.0,
        "skin-friction coefficient",
    ),
    parameter(
        Vr::BodyMass,
        "body.mass",
        V::Fixed,
        Some("kg"),
        0.0,
        1e7,
        "end body mass",
    ),
    parameter(
        Vr::BodyCdArea,
        "body.cd_area",
        V::Tunable,
        Some("m2"),
        0.0,
        1e4,
        "end body drag coefficient times reference area",
    ),
    parameter(
        Vr::EnvGravity,
        "env.gravity",
        V::Fixed,
        Some("m/s2"),
        0.0,
        1e3,
        "gravitational acceleration, along -z",
    ),
    parameter(
        Vr::EnvAirDensity,
        "env.air_density",
        V::Tunable,
        Some("kg/m3"),
        0.0,
        1e4,
        "air density when env.atmosphere = constant",
    ),
    parameter(
        Vr::SolverTolerance,
        "solver.tolerance",
        V::Fixed,
        None,
        1e-12,
        1e-2,
        "relative accuracy target of the internal integration",
    ),
    Variable {
        vr: Vr::TetherSegments,
        name: "tether.segments",
        ty: Type::Integer,
        causality: C::Parameter,
        variability: V::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        min: Some(1.0),
        max: Some(crate::params::MAX_SEGMENTS as f64),
        description: "segments of the initial length (nominal segment length = tether.length / tether.segments)",
        depends_on: &[],
        choices: &[],
    },
    choice(
        Vr::EnvAtmosphere,
        "env.atmosphere",
        "air density model",
        ATMOSPHERE,
    ),
    choice(Vr::InitMode, "init.mode", "initial shape", INIT_MODE),
    Variable {
        vr: Vr::ModelPlanar,
        name: "model.planar",
        ty: Type::Boolean,
        causality: C::Parameter,
        variability: V::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        min: None,
        max: None,
        description: "restrict the tether to the x-z plane (the paper's model)",
        depends_on: &[],
        choices: &[],
    },
    local(
        Vr::SolverEvaluations,
        "solver.evaluations",
        Type::Integer,
        V::Discrete,
        "right-hand-side evaluations since initialization (saturates at 2^31-1)",
    ),
    local(
        Vr::SolverLengthError,
        "solver.length_error",
        Type::Real,
        V::Continuous,
        "largest relative link-length error of the state (constraint drift)",
    ),
    parameter(
        Vr::WinchMinLength,
        "winch.min_length",
        V::Fixed,
        Some("m"),
        1e-3,
        1e6,
        "deployed length at which reel-in stops (with one warning)",
    ),
    parameter(
        Vr::WinchMaxLength,
        "winch.max_length",
        V::Fixed,
        Some("m"),
        1e-3,
        1e6,
        "deployed length at which payout stops (with one warning)",
    ),
    local(
        Vr::WinchRemeshEvents,
        "winch.remesh_events",
        Type::Integer,
        V::Discrete,
        "splits and merges of the first segment so far",
    ),
    local(
        Vr::WinchRemeshJump,
        "winch.remesh_jump",
        Type::Real,
        V::Continuous,
        "largest relative jump in top tension caused by a split or merge so far",
    ),
    Variable {
        vr: Vr::SolverMaxSteps,
        name: "solver.max_steps",
        ty: Type::Integer,
        causality: C::Parameter,
        variability: V::Tunable,
        initial: Some(Initial::Exact),
        unit: None,
        min: Some(1.0),
        max: Some(1e9),
        description: "internal steps allowed in one communication step before fmi2Discard (bounds the time of one fmi2DoStep)",
        depends_on: &[],
        choices: &[],
    },
    choice(
        Vr::SolverMethod,
        "solver.method",
        "time integrator",
        SOLVER_METHOD,
    ),
    choice(
        Vr::ModelTether,
        "model.tether",
        "fidelity level of the tether",
        TETHER_LEVEL,
    ),
    parameter(
        Vr::TetherAxialStiffness,
        "tether.axial_stiffness",
        V::Fixed,
        Some("N"),
        1e-3,
        1e12,
        "axial stiffness EA of the elastic level (6e5 N: a 3 mm aramid or UHMWPE line)",
    ),
    parameter(
        Vr::TetherAxialDamping,
        "tether.axial_damping",
        V::Tunable,
        Some("N.s"),
        0.0,
        1e12,
        "axial damping BA of the elastic level: tension BA (strain rate) while taut, never pushing (3000 N s: 2 % of critical on the paper's body-bounce mode)",
    ),
    output(
        Vr::TetherMaxTension,
        "tether.max_tension",
        "N",
        "largest segment tension (where snap loads show)",
        ALL_INPUTS,
    ),
    Variable {
        vr: Vr::TetherSlackSegments,
        name: "tether.slack_segments",
        ty: Type::Integer,
        causality: C::Output,
        variability: V::Discrete,
        initial: Some(Initial::Calculated),
        unit: None,
        min: None,
        max: None,
        description: "segments at zero tension (elastic level; 0 for the rigid and quasi-static levels)",
        depends_on: ALL_INPUTS,
        choices: &[],
    },
    parameter(
        Vr::SolverMaxWork,
        "solver.max_work",
        V::Tunable,
        None,
        1e3,
        1e15,
        "work allowed in one communication step before fmi2Discard, in segment evaluations (an evaluation of n segments counts n, the linear algebra of an implicit trial step 8 n; 2e8 is about 11 s of CPU): bounds the wall time of one fmi2DoStep",
    ),
    shape_point(
        Vr::TetherShape0X,
        "tether.shape[0].x",
        "tether point at s / L = 0.0 of the deployed length (the attachment), x",
    ),
    shape_point(
        Vr::TetherShape0Y,
        "tether.shape[0].y",
        "tether point at s / L = 0.0 of the deployed length (the attachment), y",
    ),
    shape_point(
        Vr::TetherShape0Z,
        "tether.shape[0].z",
        "tether point at s / L = 0.0 of the deployed length (the attachment), z",
    ),
    shape_point(
        Vr::TetherShape1X,
        "tether.shape[1].x",
        "tether point at s / L = 0.1 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape1Y,
        "tether.shape[1].y",
        "tether point at s / L = 0.1 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape1Z,
        "tether.shape[1].z",
        "tether point at s / L = 0.1 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape2X,
        "tether.shape[2].x",
        "tether point at s / L = 0.2 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape2Y,
        "tether.shape[2].y",
        "tether point at s / L = 0.2 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape2Z,
        "tether.shape[2].z",
        "tether point at s / L = 0.2 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape3X,
        "tether.shape[3].x",
        "tether point at s / L = 0.3 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape3Y,
        "tether.shape[3].y",
        "tether point at s / L = 0.3 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape3Z,
        "tether.shape[3].z",
        "tether point at s / L = 0.3 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape4X,
        "tether.shape[4].x",
        "tether point at s / L = 0.4 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape4Y,
        "tether.shape[4].y",
        "tether point at s / L = 0.4 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape4Z,
        "tether.shape[4].z",
        "tether point at s / L = 0.4 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape5X,
        "tether.shape[5].x",
        "tether point at s / L = 0.5 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape5Y,
        "tether.shape[5].y",
        "tether point at s / L = 0.5 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape5Z,
        "tether.shape[5].z",
        "tether point at s / L = 0.5 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape6X,
        "tether.shape[6].x",
        "tether point at s / L = 0.6 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape6Y,
        "tether.shape[6].y",
        "tether point at s / L = 0.6 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape6Z,
        "tether.shape[6].z",
        "tether point at s / L = 0.6 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape7X,
        "tether.shape[7].x",
        "tether point at s / L = 0.7 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape7Y,
        "tether.shape[7].y",
        "tether point at s / L = 0.7 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape7Z,
        "tether.shape[7].z",
        "tether point at s / L = 0.7 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape8X,
        "tether.shape[8].x",
        "tether point at s / L = 0.8 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape8Y,
        "tether.shape[8].y",
        "tether point at s / L = 0.8 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape8Z,
        "tether.shape[8].z",
        "tether point at s / L = 0.8 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape9X,
        "tether.shape[9].x",
        "tether point at s / L = 0.9 of the deployed length, x",
    ),
    shape_point(
        Vr::TetherShape9Y,
        "tether.shape[9].y",
        "tether point at s / L = 0.9 of the deployed length, y",
    ),
    shape_point(
        Vr::TetherShape9Z,
        "tether.shape[9].z",
        "tether point at s / L = 0.9 of the deployed length, z",
    ),
    shape_point(
        Vr::TetherShape10X,
        "tether.shape[10].x",
        "tether point at s / L = 1.0 of the deployed length (the body), x",
    ),
    shape_point(
        Vr::TetherShape10Y,
        "tether.shape[10].y",
        "tether point at s / L = 1.0 of the deployed length (the body), y",
    ),
    shape_point(
        Vr::TetherShape10Z,
        "tether.shape[10].z",
        "tether point at s / L = 1.0 of the deployed length (the body), z",
    ),
    mean_force(Vr::TopMeanFx, "top.mean_fx", MEAN_FORCE_X),
    mean_force(Vr::TopMeanFy, "top.mean_fy", MEAN_FORCE_Y),
    mean_force(Vr::TopMeanFz, "top.mean_fz", MEAN_FORCE_Z),
];

/// A component of the mean top force over the last step: a discrete Real output (it changes
/// only when a step ends, so its time derivative between communication points is 0).
const fn mean_force(vr: Vr, name: &'static str, description: &'static str) -> Variable {
    Variable {
        variability: V::Discrete,
        ..output(vr, name, "N", description, MEAN_FORCE_DEPENDENCIES)
    }
}

/// What the mean top force over a step means (one sentence per component).
macro_rules! mean_force_description {
    ($c:literal) => {
        concat!(
            "mean over the last communication step of the force of the tether on the airship (its impulse over the step / the step; before the first step, the force at initialization), ",
            $c
        )
    };
}
const MEAN_FORCE_X: &str = mean_force_description!("x");
const MEAN_FORCE_Y: &str = mean_force_description!("y");
const MEAN_FORCE_Z: &str = mean_force_description!("z");
/// The mean over the step that ended at a communication point depends on no input set there
/// (nor, before the first step, does the force at initialization it stands for).
const MEAN_FORCE_DEPENDENCIES: &[Vr] = &[];

/// Start value of a variable as it appears in the XML, from the default parameters.
pub fn start_value(vr: Vr) -> Option<String> {
    let p = Parameters::default();
    let real = |x: f64| Some(format_real(x));
    match vr {
        v if v.info().causality == C::Input => real(0.0),
        Vr::TetherLength => real(p.length),
        Vr::TetherLinearDensity => real(p.linear_density),
        Vr::TetherDiameter => real(p.diameter),
        Vr::TetherCdNormal => real(p.cd_normal),
        Vr::TetherCdTangential => real(p.cd_tangential),
        Vr::BodyMass => real(p.body_mass),
        Vr::BodyCdArea => real(p.body_cd_area),
        Vr::EnvGravity => real(p.gravity),
        Vr::EnvAirDensity => real(p.air_density),
        Vr::SolverTolerance => real(p.tolerance),
        Vr::WinchMinLength => real(p.min_length),
        Vr::WinchMaxLength => real(p.max_length),
        Vr::TetherSegments => Some(p.segments.to_string()),
        Vr::SolverMaxSteps => Some(p.max_steps.to_string()),
        Vr::EnvAtmosphere => Some((p.atmosphere as i32).to_string()),
        Vr::InitMode => Some((p.init_mode as i32).to_string()),
        Vr::ModelPlanar => Some(p.planar.to_string()),
        Vr::SolverMethod => Some((p.method as i32).to_string()),
        Vr::ModelTether => Some((p.level as i32).to_string()),
        Vr::TetherAxialStiffness => real(p.axial_stiffness),
        Vr::TetherAxialDamping => real(p.axial_damping),
        Vr::SolverMaxWork => real(p.max_work),
        _ => None,
    }
}

/// Shortest decimal text that reads back as the same f64.
pub fn format_real(x: f64) -> String {
    format!("{x:?}")
}

/// Display units, as (unit, display unit, factor): the display value is factor x the value
/// in the unit (FMI 2.0, 2.2.2). Declared in the XML's UnitDefinitions.
pub const DISPLAY_UNITS: &[(&str, &str, f64)] = &[("m", "km", 1e-3), ("N", "kN", 1e-3)];

/// The unit a tool shows a variable in by default, where engineers read it in another than
/// its SI unit: kN for the top force and the tensions, km for the altitudes (the interface has
/// no angles, so no deg). Each is one of [`DISPLAY_UNITS`] for the variable's unit.
pub fn display_unit(vr: Vr) -> Option<&'static str> {
    match vr {
        Vr::AirshipZ | Vr::BodyZ => Some("km"),
        Vr::TopFx
        | Vr::TopFy
        | Vr::TopFz
        | Vr::TopTension
        | Vr::TopMeanFx
        | Vr::TopMeanFy
        | Vr::TopMeanFz
        | Vr::TetherMinTension
        | Vr::TetherMaxTension => Some("kN"),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// fmi2GetRealOutputDerivatives answers for every Real output (it relies on this).
    #[test]
    fn every_real_output_has_a_rate() {
        for v in VARIABLES {
            if v.causality == C::Output && v.ty == Type::Real {
                assert!(
                    output_rate_value(&OutputRates::default(), v.vr).is_some(),
                    "{}",
                    v.name
                );
            }
        }
    }

    #[test]
    fn display_units_are_declared_for_their_unit() {
        for v in VARIABLES {
            if let Some(d) = display_unit(v.vr) {
                assert!(
                    DISPLAY_UNITS
                        .iter()
                        .any(|(u, n, _)| Some(*u) == v.unit && *n == d),
                    "{}: display unit {d} is not declared for unit {:?}",
                    v.name,
                    v.unit
                );
            }
        }
    }

    #[test]
    fn table_index_is_the_value_reference() {
        for (i, v) in VARIABLES.iter().enumerate() {
            assert_eq!(v.vr as usize, i, "{}", v.name);
        }
    }

    #[test]
    fn names_are_unique() {
        let mut names: Vec<_> = VARIABLES.iter().map(|v| v.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), VARIABLES.len());
    }

    /// Each choice parameter's codes in the table and the options the model knows are the
    /// same set, numbered from 1, and the declared range covers exactly them.
    #[test]
    fn choice_codes_match_the_options() {
        use crate::params::{AtmosphereKind, InitMode, SolverMethod, TetherLevel};
        type IsOption = fn(i32) -> bool;
        let known: [(Vr, IsOption); 4] = [
            (Vr::ModelTether, |c| TetherLevel::from_code(c).is_some()),
            (Vr::EnvAtmosphere, |c| {
                AtmosphereKind::from_code(c).is_some()
            }),
            (Vr::InitMode, |c| InitMode::from_code(c).is_some()),
            (Vr::SolverMethod, |c| SolverMethod::from_code(c).is_some()),
        ];
        for (vr, is_option) in known {
            let v = vr.info();
            for code in -1..10 {
                let listed = v.choices.iter().any(|c| c.1 == code);
                assert_eq!(is_option(code), listed, "{} code {code}", v.name);
            }
            for (k, c) in v.choices.iter().enumerate() {
                assert_eq!(c.1, k as i32 + 1, "{}", v.name);
            }
            assert_eq!(v.ty, Type::Integer);
            assert_eq!((v.min, v.max), (Some(1.0), Some(v.choices.len() as f64)));
        }
        let with_choices = VARIABLES.iter().filter(|v| !v.choices.is_empty()).count();
        assert_eq!(
            with_choices,
            known.len(),
            "a choice parameter without this check"
        );
    }

    #[test]
    fn dependencies_are_inputs() {
        for v in VARIABLES {
            for d in v.depends_on {
                assert_eq!(
                    d.info().causality,
                    C::Input,
                    "{} depends on {}",
                    v.name,
                    d.info().name
                );
            }
        }
    }

    /// The shape points' rows follow `shape_point_of`: tether.shape[k].x, .y, .z at k / 10.
    #[test]
    fn shape_points_are_named_by_their_fraction() {
        let shape: Vec<_> = VARIABLES
            .iter()
            .filter(|v| v.name.starts_with("tether.shape["))
            .collect();
        assert_eq!(shape.len(), 3 * crate::model::SHAPE_POINTS);
        for v in shape {
            let (k, c) = shape_point_of(v.vr).expect("a shape point");
            assert_eq!(v.name, format!("tether.shape[{k}].{}", ["x", "y", "z"][c]));
            assert_eq!(
                (v.ty, v.causality, v.unit),
                (Type::Real, C::Local, Some("m"))
            );
        }
        assert_eq!(shape_point_of(Vr::SolverMaxWork), None);
        assert_eq!(shape_point_of(Vr::BodyX), None);
    }
}
