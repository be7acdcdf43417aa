//! costate: optimal control in Rust.
//!
//! This is the crate users depend on. It holds the model traits and the solvers, and will
//! re-export the `#[costate::model]` macro once the DSL lands. Solvers return results that say
//! what happened and errors as typed values, never a panic or a silent NaN.
//!
//! Available now:
//! - [`lqr`]: the LQR and Riccati family: finite-horizon time-varying LQR (nalgebra fixed-size
//!   and faer versions), DARE and CARE with gains, ZOH discretisation by the matrix
//!   exponential, the Kalman filter and LQG.
//! - [`adp`]: approximate dynamic programming for LQ problems: Hewer, value iteration, Kleinman, ADHDP Q-learning, IRL / CT HDP, the H-infinity game (GARE and Q-learning).
//! - [`hjb`]: HJB by value-function approximation: polynomial bases with exact gradients, policy iteration for control-affine systems, bounded controls, fixed-final-time HJB.

pub mod adp;
pub mod hjb;
pub mod lqr;
pub mod model;

/// The `#[costate::model]` attribute: declares a model as Rust and emits its exact derivatives
/// (the attribute and the [`mod@model`] module of traits live in different namespaces).
pub use costate_model_dsl::model;
/// The linear-algebra crate of the model traits, re-exported so generated code can name it.
pub use nalgebra;
