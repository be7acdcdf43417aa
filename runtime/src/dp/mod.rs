//! Finite-state, finite-action dynamic programming (seeds 000 and 004): backward induction on
//! staged graphs, value and policy iteration for discounted MDPs with stochastic transitions
//! stored sparsely, and tabular Q-learning (the `qlearning` feature, on rand).
//!
//! The items are re-exported here; each module's docs say more: [`table`] the layout and what
//! is checked, [`sweep`] the backups, [`infinite`] the stopping rules, [`qlearning`] which
//! update order and initialisation reproduce seed 004's worked values.
//!
//! | item | what | seed |
//! |---|---|---|
//! | [`TransitionTable`], [`TableBuilder`] | the checked MDP: two-level CSR, `u32` indices, `f32` or `f64` probabilities, `f64` rewards | |
//! | [`TransitionTable::bellman_sweep`], [`TransitionTable::policy_sweep`] | one allocation-free Jacobi Bellman backup over all states | |
//! | [`backward_induction`] | finite horizon: value and policy per stage | 000 (the five-state graph) |
//! | [`ValueIteration`], [`PolicyIteration`] | discounted infinite horizon, workspace allocated once | |
//! | [`QTable`], [`q_learning`], [`TableSimulator`] | TD updates on recorded or simulated episodes, epsilon-greedy | 004 (the TD gridworld) |
//! | [`gridworld::stochastic_gridworld`] | a seeded stochastic gridworld defined by an integer hash (tests, benchmarks, SciPy comparison) | |
//!
//! ```
//! use costate::dp::{TableBuilder, backward_induction};
//! // state 0 may stay (reward 0) or move to 1 (reward 1); state 1 stays, earning 2 a stage
//! let mut b = TableBuilder::new(2);
//! b.action(0, 0.0, [(0, 1.0)])?;
//! b.action(0, 1.0, [(1, 1.0)])?;
//! b.action(1, 2.0, [(1, 1.0)])?;
//! let table = b.build()?;
//! let s = backward_induction(&table, 3, 1.0, &[0.0, 0.0])?;
//! assert_eq!(s.values[0], [5.0, 6.0]);
//! assert_eq!(s.policy[0][0], 1); // move at once
//! # Ok::<(), costate::dp::DpError>(())
//! ```
//!
//! Conventions: rewards are maximised (for costs, store `-cost`); an action is an index into
//! its state's actions (states may have different numbers of actions); a policy is one `u32`
//! action per state; ties go to the lowest action index. A table is checked once when built:
//! empty or inconsistent arrays, probabilities outside `[0, 1]` or whose row sums differ from
//! one by more than [`Probability::SUM_TOLERANCE`] (`1e-9` for `f64`, `1e-5` for `f32`), bad
//! indices and NaN or infinite rewards are [`DpError`] values.
//!
//! Speed: a sweep is one pass over the table, every action of a state together (uniform
//! tables, such as grids, walk fixed-size chunks with the successor count and four actions as
//! constants, and a branch-free maximum). Each `f32` successor takes 8 bytes (`u32` index and
//! probability interleaved), an `f64` one 16 (with padding), a reward 8; with `f32`
//! probabilities every product and sum is still taken in `f64`. Measured against SciPy's CSR
//! product and against the memory-bandwidth bound: `docs/dp.md`.

mod error;

pub mod gridworld;
pub mod horizon;
pub mod infinite;
#[cfg(feature = "qlearning")]
pub mod qlearning;
pub mod sweep;
pub mod table;

pub use error::{Buffer, Count, DpError, Empty, Index, OffsetFault, Offsets, Payoff, Setting};
pub use horizon::{StagedSolution, backward_induction};
pub use infinite::{
    Iteration, Options, Policy, PolicyIteration, Report, Status, Value, ValueIteration,
};
#[cfg(feature = "qlearning")]
pub use qlearning::{
    LearningRate, Outcome, QLearningOptions, QLearningReport, QTable, Simulator, TableSimulator,
    Transition, UpdateOrder, q_learning,
};
pub use table::{CsrView, Probability, Successor, TableBuilder, TransitionTable};
