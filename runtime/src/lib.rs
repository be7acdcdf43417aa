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
mod check;
pub mod hjb;
pub mod lqr;
