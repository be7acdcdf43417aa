//! Approximate dynamic programming for linear-quadratic problems (seed 002): the iterations
//! that learn the Riccati solution, with and without the system matrices.
//!
//! | item | method | needs | converges |
//! |---|---|---|---|
//! | [`lq::hewer`] | DT policy iteration (Hewer 1971) | `A`, `B`, stabilizing `K0` | quadratically |
//! | [`lq::dt_value_iteration`] | DT value iteration / HDP (Lancaster & Rodman) | `A`, `B` | linearly |
//! | [`lq::kleinman`] | CT policy iteration (Kleinman 1968) | `A`, `B`, stabilizing `K0` | quadratically |
//! | [`qlearning::QLearningLqr`] | ADHDP Q-learning / Q policy iteration (Werbos; Bradtke, Ydstie & Barto 1994) | data `(x, u, x+)` only | linearly / quadratically |
//! | [`irl::IrlLearner`] | IRL policy iteration / CT HDP (Vrabie et al. 2009) | data `(x(t), x(t+T), cost)` and `B` | quadratically / linearly |
//! | [`hinf::gare`] | DT zero-sum game Riccati equation (GARE) | `A`, `B`, `E` | (value iteration + Newton) |
//! | [`hinf::HinfQLearning`] | H-infinity Q-learning (Al-Tamimi, Lewis & Abu-Khalaf 2007) | data `(x, u, w, x+)` only | linearly |
//!
//! Conventions: `u = K x` (the gain carries its sign), costs `x'Qx + u'Ru`, value `V(x) = x'Px`.
//! The data-driven learners use the quadratic Kronecker basis ([`linalg::quad_features`]) and
//! solve each update by rank-revealing least squares: data without excitation is reported as
//! [`AdpError::RankDeficient`], never solved by a pseudo-inverse. Simulated plants and probing
//! noise to drive the learners are in [`plant`].

mod error;

pub mod hinf;
pub mod irl;
pub mod linalg;
pub mod lq;
pub mod plant;
pub mod qlearning;

pub use error::{AdpError, GameFailure, Measure, Setting};

/// How an iteration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The relative change of the iterate fell below the tolerance.
    Converged,
    /// The iteration limit was reached first (the last iterate is returned).
    IterationLimit,
}
