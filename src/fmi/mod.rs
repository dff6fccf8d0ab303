//! The FMI 2.0 Co-Simulation boundary: the only module with unsafe code.
//!
//! - [`types`]: the standard's C types, under their standard names;
//! - [`logger`]: the master's logger callback and the log categories;
//! - [`instance`]: the state machine, variable access and FMU states, in safe Rust;
//! - [`functions`]: the exported `fmi2*` entry points, each behind `catch_unwind`.
#![allow(unsafe_code)]

pub mod functions;
pub mod instance;
pub mod logger;
pub mod types;
