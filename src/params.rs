//! Parameters of the FMU, with their defaults (the seed paper's scene) and valid ranges.

use crate::bytes::{ByteReader, ByteWriter};
use crate::error::ModelError;
use crate::physics::atmosphere::Atmosphere;
use crate::physics::chain::ChainProperties;

/// How the air density is modelled (`env.atmosphere`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AtmosphereKind {
    /// `env.air_density` everywhere.
    Constant = 1,
    /// ISA-1976 at each node's altitude.
    Isa = 2,
}

/// How the chain starts (`init.mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitMode {
    /// The steady shape under the initial inputs.
    Equilibrium = 1,
    /// Straight down, moving with the airship.
    Hanging = 2,
}

/// The time integrator (`solver.method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverMethod {
    /// Per communication step: explicit where its stability bound allows the whole step in
    /// one go (few or heavy segments, short steps) or where the tolerance keeps the steps
    /// within that bound anyway, implicit otherwise.
    Auto = 1,
    /// Linearly implicit Rosenbrock-W (ROS2 at `solver.tolerance` >= 1e-5, else ROS34PW2):
    /// damps the chain's fast modes, so its step follows the accuracy of the slow motion.
    Implicit = 2,
    /// Explicit Dormand-Prince 5(4): resolves every mode (step below 0.9 / omega_max).
    Explicit = 3,
}

/// The fidelity level of the tether (`model.tether`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TetherLevel {
    /// Rigid links between lumped masses (the seed paper's model).
    Rigid = 1,
    /// Tension-only elastic segments between the same lumped masses.
    Elastic = 2,
    /// The steady shape of the continuous tether at each communication point.
    QuasiStatic = 3,
}

/// The option of a choice parameter with a given code (its discriminant).
macro_rules! from_code {
    ($t:ident: $($v:ident),+) => {
        impl $t {
            /// The option with this code, if it is one.
            pub fn from_code(code: i32) -> Option<Self> {
                [$($t::$v),+].into_iter().find(|o| *o as i32 == code)
            }
        }
    };
}
from_code!(TetherLevel: Rigid, Elastic, QuasiStatic);
from_code!(AtmosphereKind: Constant, Isa);
from_code!(InitMode: Equilibrium, Hanging);
from_code!(SolverMethod: Auto, Implicit, Explicit);

/// Default `tether.axial_stiffness` EA, N: a 3 mm aramid or UHMWPE line (E about 85 GPa on
/// a 7 mm^2 section).
pub const DEFAULT_AXIAL_STIFFNESS: f64 = 6e5;

/// Default `tether.axial_damping` BA, N s: a damping ratio of 2 % on the paper's body-bounce
/// mode (omega = sqrt(EA / (L M)) = 7.8 rad/s at 550 m and 18 kg; zeta = BA omega / (2 EA) for
/// a Kelvin-Voigt segment), within the 2-5 % loss ratio of synthetic ropes; the mesh modes
/// (thousands of rad/s) come out overdamped, as numerical modes should.
pub const DEFAULT_AXIAL_DAMPING: f64 = 3000.0;

/// Default `solver.max_work`, segment evaluations per communication step: about 11 s of CPU
/// at the 55 ns a segment evaluation takes on this project's 2-core test machine, and about
/// 1500 times what the paper's hover needs per simulated second at 2000 segments (40
/// evaluations and 10 implicit steps, 1.4e5 units).
pub const DEFAULT_MAX_WORK: f64 = 2e8;

/// Largest accepted segment count: beyond it one evaluation's memory and time make no sense
/// for a co-simulation unit (2000 segments already resolve a 550 m tether to 0.3 m).
pub const MAX_SEGMENTS: i32 = 100_000;

/// All parameters, named as in the interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// `tether.segments`: segments of the initial length.
    pub segments: i32,
    /// `tether.length`: initial deployed length, m.
    pub length: f64,
    /// `tether.linear_density`: kg/m (the paper's 0.03 kg per 5.5 m).
    pub linear_density: f64,
    /// `tether.diameter`: aerodynamic diameter, m.
    pub diameter: f64,
    /// `tether.cd_normal`: cross-flow drag coefficient.
    pub cd_normal: f64,
    /// `tether.cd_tangential`: skin-friction coefficient.
    pub cd_tangential: f64,
    /// `body.mass`: end body mass, kg.
    pub body_mass: f64,
    /// `body.cd_area`: drag coefficient times area, m^2.
    pub body_cd_area: f64,
    /// `env.gravity`: m/s^2.
    pub gravity: f64,
    /// `env.atmosphere`.
    pub atmosphere: AtmosphereKind,
    /// `env.air_density`: kg/m^3, used with the constant atmosphere.
    pub air_density: f64,
    /// `model.planar`: restrict the motion to the x-z plane.
    pub planar: bool,
    /// `init.mode`.
    pub init_mode: InitMode,
    /// `solver.tolerance`: relative accuracy target of the internal integration.
    pub tolerance: f64,
    /// `winch.min_length`: deployed length at which reel-in stops, m.
    pub min_length: f64,
    /// `winch.max_length`: deployed length at which payout stops, m.
    pub max_length: f64,
    /// `solver.max_steps`: internal steps allowed in one communication step (then
    /// fmi2Discard): a bound on the time one fmi2DoStep can take.
    pub max_steps: i32,
    /// `solver.method`: the time integrator.
    pub method: SolverMethod,
    /// `model.tether`: the fidelity level.
    pub level: TetherLevel,
    /// `tether.axial_stiffness`: EA of the elastic level, N.
    pub axial_stiffness: f64,
    /// `tether.axial_damping`: BA of the elastic level, N s.
    pub axial_damping: f64,
    /// `solver.max_work`: segment evaluations allowed in one communication step (then
    /// fmi2Discard): a bound on the wall time of one fmi2DoStep whatever the segment count.
    pub max_work: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            segments: 100,
            length: 550.0,
            linear_density: 0.03 / 5.5,
            diameter: 0.003,
            cd_normal: 1.2,
            cd_tangential: 0.01,
            body_mass: 18.0,
            body_cd_area: 0.05,
            gravity: 9.80665,
            atmosphere: AtmosphereKind::Isa,
            air_density: 1.225,
            planar: false,
            init_mode: InitMode::Equilibrium,
            tolerance: 1e-6,
            min_length: 1.0,
            max_length: 10_000.0,
            max_steps: 1_000_000,
            method: SolverMethod::Auto,
            level: TetherLevel::Rigid,
            axial_stiffness: DEFAULT_AXIAL_STIFFNESS,
            axial_damping: DEFAULT_AXIAL_DAMPING,
            max_work: DEFAULT_MAX_WORK,
        }
    }
}

impl Parameters {
    /// Checks the combinations that single-value ranges cannot.
    pub fn check_consistency(&self) -> Result<(), ModelError> {
        if !(self.min_length <= self.length && self.length <= self.max_length) {
            return Err(ModelError::InconsistentParameters(format!(
                "tether.length = {} m must lie between winch.min_length = {} m and winch.max_length = {} m",
                self.length, self.min_length, self.max_length
            )));
        }
        if self.segments > 1 && self.linear_density <= 0.0 {
            return Err(ModelError::InconsistentParameters(format!(
                "tether.linear_density = {} with tether.segments = {}: inner nodes would be massless; \
                 use tether.linear_density > 0 or tether.segments = 1",
                self.linear_density, self.segments
            )));
        }
        if self.level == TetherLevel::Elastic && self.axial_stiffness <= 0.0 {
            return Err(ModelError::InconsistentParameters(format!(
                "tether.axial_stiffness = {} with model.tether = 2 (elastic): the segments would carry no load",
                self.axial_stiffness
            )));
        }
        if self.body_mass <= 0.0 && self.linear_density <= 0.0 {
            return Err(ModelError::InconsistentParameters(
                "body.mass and tether.linear_density are both 0: the chain has no mass".into(),
            ));
        }
        Ok(())
    }

    /// The physical constants for the chain.
    pub fn chain_properties(&self) -> ChainProperties {
        ChainProperties {
            linear_density: self.linear_density,
            diameter: self.diameter,
            cd_normal: self.cd_normal,
            cd_tangential: self.cd_tangential,
            body_mass: self.body_mass,
            body_cd_area: self.body_cd_area,
            gravity: self.gravity,
            atmosphere: self.atmosphere_model(),
        }
    }

    /// The density model selected by `env.atmosphere` and `env.air_density`.
    pub fn atmosphere_model(&self) -> Atmosphere {
        match self.atmosphere {
            AtmosphereKind::Constant => Atmosphere::Constant(self.air_density),
            AtmosphereKind::Isa => Atmosphere::Isa,
        }
    }
}

impl Parameters {
    /// Appends the parameters to a serialized FMU state.
    pub fn encode(&self, w: &mut ByteWriter) {
        w.u64(self.segments as u64);
        for x in [
            self.length,
            self.linear_density,
            self.diameter,
            self.cd_normal,
            self.cd_tangential,
            self.body_mass,
            self.body_cd_area,
            self.gravity,
            self.air_density,
            self.tolerance,
            self.min_length,
            self.max_length,
        ] {
            w.f64(x);
        }
        w.u64(self.atmosphere as u64);
        w.bool(self.planar);
        w.u64(self.init_mode as u64);
        w.u64(self.max_steps as u64);
        w.u64(self.method as u64);
        w.u64(self.level as u64);
        w.f64(self.axial_stiffness);
        w.f64(self.axial_damping);
        w.f64(self.max_work);
    }

    /// Reads parameters back from a serialized FMU state, checking each value's range (not
    /// their consistency: before initialization an instance may hold an inconsistent set,
    /// which fmi2ExitInitializationMode refuses).
    pub fn decode(r: &mut ByteReader) -> Result<Self, String> {
        let segments = r.u64()?;
        if !(1..=MAX_SEGMENTS as u64).contains(&segments) {
            return Err(format!("tether.segments = {segments} is out of range"));
        }
        let mut x = [0.0; 15];
        let finite = |r: &mut ByteReader| -> Result<f64, String> {
            let v = r.f64()?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err("a parameter is not finite".into())
            }
        };
        for v in x[..12].iter_mut() {
            *v = finite(r)?;
        }
        let code = |r: &mut ByteReader| r.u64().map(|c| i32::try_from(c).unwrap_or(-1));
        let c = code(r)?;
        let atmosphere = AtmosphereKind::from_code(c)
            .ok_or_else(|| format!("env.atmosphere = {c} is not an item"))?;
        let planar = r.bool()?;
        let c = code(r)?;
        let init_mode =
            InitMode::from_code(c).ok_or_else(|| format!("init.mode = {c} is not an item"))?;
        let max_steps = r.u64()?;
        if !(1..=i32::MAX as u64).contains(&max_steps) {
            return Err(format!("solver.max_steps = {max_steps} is out of range"));
        }
        let c = code(r)?;
        let method = SolverMethod::from_code(c)
            .ok_or_else(|| format!("solver.method = {c} is not an item"))?;
        let c = code(r)?;
        let level = TetherLevel::from_code(c)
            .ok_or_else(|| format!("model.tether = {c} is not an item"))?;
        x[12] = finite(r)?;
        x[13] = finite(r)?;
        x[14] = finite(r)?;
        let p = Parameters {
            segments: segments as i32,
            length: x[0],
            linear_density: x[1],
            diameter: x[2],
            cd_normal: x[3],
            cd_tangential: x[4],
            body_mass: x[5],
            body_cd_area: x[6],
            gravity: x[7],
            air_density: x[8],
            tolerance: x[9],
            min_length: x[10],
            max_length: x[11],
            axial_stiffness: x[12],
            axial_damping: x[13],
            max_work: x[14],
            level,
            atmosphere,
            planar,
            init_mode,
            max_steps: max_steps as i32,
            method,
        };
        if x.iter().any(|&v| v < 0.0) || p.length <= 0.0 || !(1e-12..=1e-2).contains(&p.tolerance) {
            return Err("a parameter is out of its range".into());
        }
        Ok(p)
    }
}
