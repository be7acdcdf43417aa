//! The typed errors of the discrete dynamic-programming solvers.

/// Why a transition table could not be built or a DP / Q-learning computation could not run.
///
/// Tables are checked once, when [`super::TransitionTable`] is built; the solvers then check
/// only their own arguments (discount, horizon, options, buffer lengths) and what a simulator
/// returns. A failure is one of these values, never a panic and never a silent NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DpError {
    /// The table has no states, a state has no actions, or an action has no successors.
    #[error("empty transition table: {what}")]
    Empty {
        /// What is empty (`"no states"`, `"state 3 has no actions"`, ...).
        what: String,
    },
    /// The arrays of a table, or a buffer passed to a solver, do not fit together.
    #[error("inconsistent table or buffer: {what}")]
    Inconsistent {
        /// What does not fit (`"values has 4 entries, the table 5 states"`, ...).
        what: String,
    },
    /// The probabilities of a (state, action) row do not sum to one within
    /// [`super::Probability::SUM_TOLERANCE`] (sums taken in `f64`).
    #[error(
        "probabilities of state {state}, action {action} sum to {sum} (tolerance {tolerance:e})"
    )]
    ProbabilitySum {
        /// The state.
        state: usize,
        /// The action (its index within the state).
        action: usize,
        /// The sum of the row's probabilities.
        sum: f64,
        /// The accepted `|sum - 1|`.
        tolerance: f64,
    },
    /// A probability is negative or not finite.
    #[error("probability {value} of state {state}, action {action} is not in [0, 1]")]
    BadProbability {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
        /// The offending value.
        value: f64,
    },
    /// A state or action index is out of range.
    #[error("{what} index {index} out of range (there are {len})")]
    BadIndex {
        /// Which index.
        what: Index,
        /// The index given.
        index: usize,
        /// The number of valid indices.
        len: usize,
    },
    /// A reward (or terminal value) is NaN or infinite.
    #[error("{what} of state {state}, action {action} is not finite: {value}")]
    NonFiniteReward {
        /// [`Payoff::Reward`] or [`Payoff::TerminalValue`].
        what: Payoff,
        /// The state.
        state: usize,
        /// The action (0 for a terminal value).
        action: usize,
        /// The offending value.
        value: f64,
    },
    /// A value vector given to a sweep (or computed from it) is not finite at `state`.
    #[error("value of state {state} is not finite")]
    NonFiniteValue {
        /// The first state whose value is NaN or infinite.
        state: usize,
    },
    /// The table is too large for its `u32` indices (more than `u32::MAX` rows or entries).
    #[error("table too large for u32 indices: {what}")]
    TooLarge {
        /// What overflowed.
        what: Count,
    },
    /// An option or argument is out of its domain (a discount outside `[0, 1)`, a learning rate
    /// outside `(0, 1]`, a negative tolerance, ...).
    #[error("invalid option `{option}`: {requirement}")]
    InvalidOption {
        /// Which option or argument.
        option: Setting,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

/// The kind of index a [`DpError::BadIndex`] names; its `Display` is that name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Index {
    /// A state given to a table, a builder or a Q-learning step.
    State,
    /// A successor state of a table's entry.
    SuccessorState,
    /// The start state of a rollout or an episode.
    StartState,
    /// The next state a simulator returned.
    NextState,
    /// An action (its index within its state).
    Action,
}

impl core::fmt::Display for Index {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Index::State => "state",
            Index::SuccessorState => "successor state",
            Index::StartState => "start state",
            Index::NextState => "next state",
            Index::Action => "action",
        })
    }
}

/// What a [`DpError::NonFiniteReward`] found not finite; its `Display` is its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Payoff {
    /// The reward of a (state, action) row, or one a simulator returned.
    Reward,
    /// The terminal value of a finite-horizon problem.
    TerminalValue,
}

impl core::fmt::Display for Payoff {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Payoff::Reward => "reward",
            Payoff::TerminalValue => "terminal value",
        })
    }
}

/// The count that overflowed `u32` in a [`DpError::TooLarge`]; its `Display` is its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Count {
    /// The states of a table.
    States,
    /// Its (state, action) rows.
    Rows,
    /// Its successor entries.
    Entries,
    /// The entries of a Q table (states x actions).
    QTable,
}

impl core::fmt::Display for Count {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Count::States => "states",
            Count::Rows => "rows",
            Count::Entries => "entries",
            Count::QTable => "Q table",
        })
    }
}

/// An option or argument of a DP or Q-learning solver, by its name
/// ([`DpError::InvalidOption`]); its `Display` is that name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Setting {
    /// The discount factor.
    Discount,
    /// `tolerance` of [`super::Options`].
    Tolerance,
    /// A constant learning rate of [`super::LearningRate`].
    LearningRate,
    /// The power of [`super::LearningRate::Visits`].
    LearningRatePower,
    /// `epsilon` of [`super::QLearningOptions`], the exploration probability.
    Epsilon,
}

impl core::fmt::Display for Setting {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Setting::Discount => "discount",
            Setting::Tolerance => "tolerance",
            Setting::LearningRate => "learning rate",
            Setting::LearningRatePower => "learning-rate power",
            Setting::Epsilon => "epsilon",
        })
    }
}
