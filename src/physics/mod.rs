//! The physics: pure, safe, and testable without FMI.
//!
//! - [`chain`]: the finite-segment chain, its loads, the O(n) tension solve, the top force;
//! - [`implicit`]: the linearized dynamics for implicit steps, solved block tridiagonal in O(n);
//! - [`links`]: the tridiagonal link system shared by the dynamics and the projections;
//! - [`kane`]: the seed paper's dense planar Kane formulation, the reference for tests;
//! - [`equilibrium`]: the steady initial shape;
//! - [`atmosphere`]: constant density or ISA-1976.

pub mod atmosphere;
pub mod chain;
pub mod equilibrium;
pub mod implicit;
pub mod kane;
pub mod links;
