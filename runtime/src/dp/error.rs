//! The typed errors of the discrete dynamic-programming solvers.

/// Why a transition table could not be built or a DP / Q-learning computation could not run.
///
/// Tables are checked once, when [`super::TransitionTable`] is built; the solvers then check
/// only their own arguments (discount, horizon, options, buffer lengths) and what a simulator
/// returns. A failure is one of these values, never a panic and never a silent NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DpError {
    /// The table has no states, a state has no actions, or an action has no successors (or a
    /// gridworld or a Q table would have no cells).
    #[error("empty transition table: {what}")]
    Empty {
        /// What is empty.
        what: Empty,
    },
    /// A buffer passed to a solver, or a solver's workspace, does not have one entry per state
    /// of the table (or of the Q table).
    #[error("{what} has {len} entries, the {} {expected} states", .what.owner())]
    LengthMismatch {
        /// Which buffer.
        what: Buffer,
        /// Its length.
        len: usize,
        /// The number of states it must have.
        expected: usize,
    },
    /// An offset array given to [`super::TransitionTable::from_csr`] does not index its rows
    /// or entries.
    #[error("inconsistent table: {what} {fault}")]
    BadOffsets {
        /// Which array.
        what: Offsets,
        /// What is wrong with it.
        fault: OffsetFault,
    },
    /// [`super::TableBuilder::action`] was given a state before the last one it was given
    /// (states come in increasing order).
    #[error("state {state} added after state {after}")]
    StateOrder {
        /// The state given.
        state: usize,
        /// The state of the builder's last row.
        after: usize,
    },
    /// A table given to `TableSimulator::new` (feature `qlearning`) has states with different numbers of
    /// actions, which a `QTable` cannot hold.
    #[error(
        "state {state} has {actions} actions, state 0 {expected}: a Q table needs the same number"
    )]
    UnequalActions {
        /// The first state whose number differs from state 0's.
        state: usize,
        /// Its number of actions.
        actions: usize,
        /// State 0's number of actions.
        expected: usize,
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

/// What a [`DpError::Empty`] found empty; its `Display` says which, with the numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Empty {
    /// A table of no states.
    NoStates,
    /// A state without actions.
    NoActions {
        /// The state.
        state: usize,
    },
    /// A (state, action) row without successors.
    NoSuccessors {
        /// The state.
        state: usize,
        /// The action (its index within the state).
        action: usize,
    },
    /// A gridworld of `width x height` cells, one of them 0
    /// ([`super::gridworld::stochastic_gridworld`]).
    Grid {
        /// The width given.
        width: usize,
        /// The height given.
        height: usize,
    },
    /// A `QTable` of `states x actions` pairs, one of them 0 (`QTable::new`).
    QTable {
        /// The states given.
        states: usize,
        /// The actions given.
        actions: usize,
    },
}

impl core::fmt::Display for Empty {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Empty::NoStates => f.write_str("no states"),
            Empty::NoActions { state } => write!(f, "state {state} has no actions"),
            Empty::NoSuccessors { state, action } => {
                write!(f, "state {state}, action {action} has no successors")
            }
            Empty::Grid { width, height } => write!(f, "a {width} x {height} grid"),
            Empty::QTable { states, actions } => {
                write!(f, "Q table of {states} states x {actions} actions")
            }
        }
    }
}

/// The buffer a [`DpError::LengthMismatch`] names; its `Display` is the argument's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Buffer {
    /// `values` of a sweep or of [`super::TransitionTable::action_value`].
    Values,
    /// `out` of a sweep.
    Out,
    /// `policy` of a sweep.
    Policy,
    /// `terminal` of [`super::backward_induction`].
    Terminal,
    /// The workspace of a [`super::ValueIteration`] or [`super::PolicyIteration`] (the
    /// states it was made for).
    Workspace,
    /// `out` of `QTable::state_values`, one entry per state of the Q table.
    StateValues,
}

impl Buffer {
    /// What the buffer must have one entry per state of.
    fn owner(self) -> &'static str {
        match self {
            Buffer::StateValues => "Q table",
            _ => "table",
        }
    }
}

impl core::fmt::Display for Buffer {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Buffer::Values => "values",
            Buffer::Out | Buffer::StateValues => "out",
            Buffer::Policy => "policy",
            Buffer::Terminal => "terminal",
            Buffer::Workspace => "workspace",
        })
    }
}

/// The offset array of a [`DpError::BadOffsets`]; its `Display` is the argument's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Offsets {
    /// `action_start`, the first row of each state.
    ActionStart,
    /// `entry_start`, the first successor of each row.
    EntryStart,
}

impl core::fmt::Display for Offsets {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Offsets::ActionStart => "action_start",
            Offsets::EntryStart => "entry_start",
        })
    }
}

/// What is wrong with the offsets of a [`DpError::BadOffsets`]; its `Display` says it with the
/// numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum OffsetFault {
    /// The array has the wrong number of offsets.
    Count {
        /// Its length.
        len: usize,
        /// One more than the states (`action_start`) or the rows (`entry_start`).
        expected: usize,
    },
    /// The array does not run from 0 to the number of rows (`action_start`) or entries
    /// (`entry_start`).
    Ends {
        /// Its first offset.
        first: usize,
        /// Its last offset.
        last: usize,
        /// The number of rows or entries, which the last offset must equal.
        expected_last: usize,
    },
    /// The offsets decrease.
    Decreases {
        /// The first offset greater than its successor.
        after: usize,
    },
}

impl core::fmt::Display for OffsetFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            OffsetFault::Count { len, expected } => {
                write!(f, "has {len} offsets, expected {expected}")
            }
            OffsetFault::Ends {
                first,
                last,
                expected_last,
            } => write!(
                f,
                "runs from {first} to {last}, expected 0 to {expected_last}"
            ),
            OffsetFault::Decreases { after } => write!(f, "decreases after offset {after}"),
        }
    }
}
