//! The model seam: every tether level implements [`TetherModel`], and the simulation, the
//! FMI layer, the variable table and state serialization see only that.
//!
//! - [`io`]: the inputs, outputs and input derivatives every level shares;
//! - [`dynamic`]: the dynamic levels' shared engine (state, events, outputs) over a
//!   [`dynamic::NodeModel`], the node dynamics a dynamic level supplies;
//! - [`stepper`]: the integrators and the rule that picks one, shared by the dynamic levels;
//! - [`rigid`], [`elastic`]: the two dynamic levels' node models;
//! - [`quasi_static`]: the steady continuous shape at each communication point.
//!
//! A new level is a module here, a variant of [`crate::params::TetherLevel`] (with its row in
//! the variable table's choices) and one arm in [`build`] and [`decode`]; nothing in
//! `src/fmi/` changes.

pub mod dynamic;
pub mod elastic;
pub mod io;
pub mod quasi_static;
pub mod rigid;
pub mod stepper;

use nalgebra::{Matrix3, Vector3};

use crate::bytes::{ByteReader, ByteWriter};
use crate::error::ModelError;
use crate::integrator::Stats;
use crate::params::{Parameters, TetherLevel};
use crate::payout::Winch;
use crate::physics::chain::Chain;
use crate::physics::elastic::ElasticChain;
use io::{InputRates, Inputs, OutputRates, Outputs};

/// Points of the shape a level reports: s / L = k / (SHAPE_POINTS - 1), k = 0 .. 10.
pub const SHAPE_POINTS: usize = 11;

/// The shape points' fractions of the deployed length, k / (SHAPE_POINTS - 1).
pub fn shape_fraction(k: usize) -> f64 {
    k as f64 / (SHAPE_POINTS - 1) as f64
}

/// One tether level: its state between communication points, stepped by the simulation.
pub trait TetherModel: std::fmt::Debug + Send {
    /// The outputs at the current state for the inputs `inputs`.
    fn outputs(&mut self, inputs: &Inputs, winch: &Winch) -> Outputs;
    /// Time derivatives of the outputs for the inputs and their derivatives.
    fn output_rates(&mut self, inputs: &Inputs, rates: &InputRates, winch: &Winch) -> OutputRates;
    /// dF_top / d(airship acceleration), kg: minus the apparent mass the airship feels.
    fn top_force_by_acceleration(&mut self, inputs: &Inputs, winch: &Winch) -> Matrix3<f64>;
    /// Advances from `t` by `h` (s) under the inputs and their derivatives, to the relative
    /// accuracy `tol`; on failure the state is valid at the time the error reports.
    fn step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &Inputs,
        rates: &InputRates,
        tol: f64,
        winch: &mut Winch,
    ) -> Result<(), ModelError>;
    /// Takes over the tunable parameters.
    fn set_tunables(&mut self, params: &Parameters);
    /// The budgets of one communication step: internal steps, and work in segment
    /// evaluations (see `solver.max_work`).
    fn set_budget(&mut self, steps: u64, work: u64);
    /// Work done so far.
    fn stats(&self) -> Stats;
    /// Largest relative constraint (link-length) error of the state (0 without constraints).
    fn length_error(&self) -> f64;
    /// Positions of nodes 1..n as 3-D vectors, m (the level's discrete shape).
    fn node_positions(&self) -> Vec<Vector3<f64>>;
    /// The tether's shape at the current state for the inputs `inputs`, as the outputs see it
    /// (the last point is the body's position output): the points at s / L =
    /// [`shape_fraction`] of the deployed (unstretched) length from the attachment, m. A
    /// discrete level interpolates linearly between its nodes in the material coordinate (its
    /// own shape is that polygon); the points go into `points`, nothing is allocated.
    fn shape(&mut self, inputs: &Inputs, winch: &Winch, points: &mut [Vector3<f64>; SHAPE_POINTS]);
    /// Mechanical energy of the state, J.
    fn energy(&self) -> f64;
    /// Momentum of the tether and the body, kg m/s: every node's, the lump at the attachment
    /// (node 0) moving with the attachment the state is consistent with; `None` where the
    /// level keeps no node velocities (the quasi-static shape).
    fn momentum(&self) -> Option<Vector3<f64>> {
        None
    }
    /// Appends the state to a serialized FMU state (read back by [`decode`]).
    fn encode(&self, w: &mut ByteWriter);
    /// Saves the state into `backup`, which then holds what [`TetherModel::encode`] writes
    /// (the default: all of it, every time).
    fn save(&self, backup: &mut Backup) {
        backup.save(|w| self.encode(w), None, |_| {});
    }
    /// A boxed copy (FMU states hold copies).
    fn clone_box(&self) -> Box<dyn TetherModel>;
    /// Refuses, at initialization, a scene outside the level's validated envelope, naming the
    /// quantity, its value and the limit (the default: every scene is inside).
    fn check_envelope(
        &mut self,
        _params: &Parameters,
        _inputs: &Inputs,
        _winch: &Winch,
    ) -> Result<(), ModelError> {
        Ok(())
    }
}

/// The state a failed step returns to (see `Simulation::step_with`): a model's encoding
/// ([`TetherModel::encode`]) kept in two parts, a head written at every save and a tail the
/// model ends its encoding with and rewrites only when the tail's version changes. The rigid
/// level's tail is its held linearization, three quarters of the bytes, which stays the same
/// for up to 20 steps: saving it anew before every step was 9 % of a hover step's
/// instructions at 1e-3 (issue 13). The buffers keep their capacity, so a save allocates
/// nothing once they have grown; a copy starts empty (a copy of a simulation is an FMU
/// state, which holds no backup).
#[derive(Debug, Default)]
pub struct Backup {
    head: Vec<u8>,
    tail: Vec<u8>,
    /// The version of the model's tail that `tail` holds; None if not known.
    version: Option<u64>,
}

impl Clone for Backup {
    fn clone(&self) -> Self {
        Backup::default()
    }
}

impl Backup {
    /// Writes the head with `head`, and the tail with `tail` unless the tail held is of
    /// `version` (None: the model gives no version, so the tail is always written).
    /// `version` must change whenever what `tail` writes could: a model keeps it strictly
    /// increasing over its lifetime.
    pub fn save(
        &mut self,
        head: impl FnOnce(&mut ByteWriter),
        version: Option<u64>,
        tail: impl FnOnce(&mut ByteWriter),
    ) {
        let mut w = ByteWriter {
            bytes: std::mem::take(&mut self.head),
        };
        w.bytes.clear();
        head(&mut w);
        self.head = w.bytes;
        if version.is_none() || version != self.version {
            let mut w = ByteWriter {
                bytes: std::mem::take(&mut self.tail),
            };
            w.bytes.clear();
            tail(&mut w);
            self.tail = w.bytes;
            self.version = version;
        }
    }

    /// The saved encoding, head and tail joined (for [`decode`]).
    pub fn joined(&self) -> Vec<u8> {
        [self.head.as_slice(), self.tail.as_slice()].concat()
    }

    /// The version of the model's tail that the tail held is of (None: not known).
    pub fn version(&self) -> Option<u64> {
        self.version
    }

    /// Forgets which version the tail is of: to be called when the model saved is replaced
    /// (a new model's versions start again).
    pub fn forget(&mut self) {
        self.version = None;
    }
}

impl Clone for Box<dyn TetherModel> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// The level `model.tether` selects, initialized under `inputs`.
pub fn build(params: &Parameters, inputs: &Inputs) -> Result<Box<dyn TetherModel>, ModelError> {
    match params.level {
        TetherLevel::Rigid => dynamic::build::<Chain<2>, Chain<3>>(params, inputs),
        TetherLevel::Elastic => dynamic::build::<ElasticChain<2>, ElasticChain<3>>(params, inputs),
        TetherLevel::QuasiStatic => quasi_static::build(params, inputs),
    }
}

/// The level `model.tether` selects, read back from a serialized state.
pub fn decode(params: &Parameters, r: &mut ByteReader) -> Result<Box<dyn TetherModel>, String> {
    match params.level {
        TetherLevel::Rigid => dynamic::decode::<Chain<2>, Chain<3>>(params, r),
        TetherLevel::Elastic => dynamic::decode::<ElasticChain<2>, ElasticChain<3>>(params, r),
        TetherLevel::QuasiStatic => quasi_static::decode(params, r),
    }
}
