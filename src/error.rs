//! The one error type of the model, with enough context for a log line that says what was
//! wrong. The FMI boundary maps each kind to an fmi2Status in one place.

use std::fmt;

/// Everything that can go wrong below the FMI boundary.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// A parameter value outside its valid range.
    InvalidParameter {
        /// Variable name, as in modelDescription.xml.
        name: &'static str,
        /// The refused value, as text.
        value: String,
        /// The valid range, in words.
        range: String,
    },
    /// Parameters that are valid one by one but not together.
    InconsistentParameters(String),
    /// A non-finite input value.
    NonFiniteInput {
        /// Variable name.
        name: &'static str,
        /// The refused value.
        value: f64,
    },
    /// The steady initial shape could not be solved.
    Initialization(String),
    /// The integrator could not complete a step; the state is valid at `time`.
    StepFailed {
        /// Last time the state is valid at, s.
        time: f64,
        /// What stopped it.
        reason: String,
    },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::InvalidParameter { name, value, range } => {
                write!(f, "{name} = {value} is out of range: valid is {range}")
            }
            ModelError::InconsistentParameters(why) => write!(f, "inconsistent parameters: {why}"),
            ModelError::NonFiniteInput { name, value } => {
                write!(f, "input {name} = {value} refused: inputs must be finite")
            }
            ModelError::Initialization(why) => write!(f, "initialization failed: {why}"),
            ModelError::StepFailed { time, reason } => {
                write!(f, "step failed at t = {time} s: {reason}")
            }
        }
    }
}

impl std::error::Error for ModelError {}
