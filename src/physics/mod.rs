//! The physics: pure, safe, and testable without FMI.
//!
//! - [`chain`]: the finite-segment chain, its loads, the O(n) tension solve, the top force;
//! - [`implicit`]: the linearized dynamics for implicit steps, solved block tridiagonal in O(n);
//! - [`links`]: the tridiagonal link system shared by the dynamics and the projections;
//! - [`kane`]: the seed paper's dense planar Kane formulation, the reference for tests;
//! - [`equilibrium`]: the steady initial shape;
//! - [`atmosphere`]: constant density or ISA-1976;
//! - [`loads`]: gravity and the drag laws, written once for every level;
//! - [`elastic`]: the elastic tension-only segments (the `elastic` level);
//! - [`towed_cable`]: the continuous steady towed-cable shape (the `quasi_static` level).

pub mod atmosphere;
pub mod chain;
pub mod elastic;
pub mod equilibrium;
pub mod implicit;
pub mod kane;
pub mod links;
pub mod loads;
pub mod towed_cable;
