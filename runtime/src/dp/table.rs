//! The sparse transition table of a finite MDP: a two-level CSR (states -> actions -> successors).
//!
//! Row `k` is one (state, action) pair; the rows of state `s` are
//! `action_start[s] .. action_start[s + 1]` (so states may have different numbers of actions),
//! and the successors of row `k` are `entries[entry_start[k] .. entry_start[k + 1]]`, each a
//! `u32` state index interleaved with its probability (one cache line holds eight `f32`
//! entries), with one expected reward `r(s, a)` per row in `f64`. Indices are `u32`: a table
//! may hold up to `u32::MAX` rows and entries. Duplicate successors in a row are allowed (their
//! probabilities add).
//!
//! The table is checked once, when built ([`TransitionTable::from_csr`] or [`TableBuilder`]):
//! every state has an action, every row a successor, indices in range, probabilities finite,
//! in `[0, 1]` and summing to one within [`Probability::SUM_TOLERANCE`], rewards finite. The
//! sweeps then need no checks in their inner loops.

use super::{Count, DpError, Empty, Index, OffsetFault, Offsets, Payoff};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// The stored precision of transition probabilities: `f32` (half the bytes per entry, for
/// sweeps limited by memory bandwidth) or `f64`. Values and rewards are always `f64`, and every
/// product and sum is taken in `f64`: an `f32` table is an exact `f64` computation on the
/// probabilities as rounded to `f32`.
pub trait Probability: sealed::Sealed + Copy + Default + PartialEq + Send + Sync + 'static {
    /// The accepted `|sum - 1|` of a row's probabilities, summed in `f64`: `1e-5` for `f32`
    /// (rounding each of up to a few hundred probabilities to `f32` moves their sum by at
    /// most `k * 2^-24`), `1e-9` for `f64` (a few ulps of decimal probabilities, far below
    /// any modelling error).
    const SUM_TOLERANCE: f64;
    /// The value in `f64` (exact).
    fn to_f64(self) -> f64;
    /// The nearest representable value.
    fn from_f64(value: f64) -> Self;
}

impl Probability for f32 {
    const SUM_TOLERANCE: f64 = 1e-5;
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value as f32
    }
}

impl Probability for f64 {
    const SUM_TOLERANCE: f64 = 1e-9;
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value
    }
}

/// One successor of a (state, action) row: the next state and its probability.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Successor<P> {
    /// Index of the next state.
    pub state: u32,
    /// `P(next = state | s, a)`.
    pub probability: P,
}

/// The arrays of a [`TransitionTable`] (see the [module docs](self) for their meaning).
#[derive(Debug, Clone, Copy)]
pub struct CsrView<'a, P> {
    /// First row of each state, `n_states + 1` offsets.
    pub action_start: &'a [u32],
    /// First successor of each row, `n_rows + 1` offsets.
    pub entry_start: &'a [u32],
    /// The successors of all rows.
    pub entries: &'a [Successor<P>],
    /// The expected reward of each row.
    pub rewards: &'a [f64],
}

/// A checked finite MDP: states, their actions, stochastic successors and expected rewards
/// (see the [module docs](self) for the layout).
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionTable<P: Probability = f64> {
    n_states: usize,
    action_start: Vec<u32>,
    entry_start: Vec<u32>,
    entries: Vec<Successor<P>>,
    rewards: Vec<f64>,
    /// `Some((actions, successors))` when every state has the same number of actions and every
    /// row the same number of successors: the sweeps then walk fixed-size chunks and need not
    /// read the offsets.
    uniform: Option<(usize, usize)>,
}

fn to_u32(what: Count, n: usize) -> Result<u32, DpError> {
    u32::try_from(n).map_err(|_| DpError::TooLarge { what })
}

fn offsets_ok(what: Offsets, start: &[u32], len: usize, items: usize) -> Result<(), DpError> {
    let fault = if start.len() != len + 1 {
        OffsetFault::Count {
            len: start.len(),
            expected: len + 1,
        }
    } else if start[0] != 0 || start[len] as usize != items {
        OffsetFault::Ends {
            first: start[0] as usize,
            last: start[len] as usize,
            expected_last: items,
        }
    } else if let Some(after) = start.windows(2).position(|w| w[1] < w[0]) {
        OffsetFault::Decreases { after }
    } else {
        return Ok(());
    };
    Err(DpError::BadOffsets { what, fault })
}

impl<P: Probability> TransitionTable<P> {
    /// A table from its CSR arrays (see the [module docs](self)): `action_start` has
    /// `n_states + 1` offsets into the rows, `entry_start` one more than there are rows,
    /// `entries` the successors and `rewards` one expected reward per row. Every property
    /// the solvers rely on is checked here.
    pub fn from_csr(
        n_states: usize,
        action_start: Vec<u32>,
        entry_start: Vec<u32>,
        entries: Vec<Successor<P>>,
        rewards: Vec<f64>,
    ) -> Result<Self, DpError> {
        if n_states == 0 {
            return Err(DpError::Empty {
                what: Empty::NoStates,
            });
        }
        to_u32(Count::States, n_states)?;
        to_u32(Count::Entries, entries.len())?;
        let rows = rewards.len();
        to_u32(Count::Rows, rows)?;
        offsets_ok(Offsets::ActionStart, &action_start, n_states, rows)?;
        offsets_ok(Offsets::EntryStart, &entry_start, rows, entries.len())?;
        let mut uniform = Some((
            action_start[1] as usize,
            entry_start.get(1).copied().unwrap_or(0) as usize,
        ));
        for s in 0..n_states {
            let (a0, a1) = (action_start[s] as usize, action_start[s + 1] as usize);
            if a1 == a0 {
                return Err(DpError::Empty {
                    what: Empty::NoActions { state: s },
                });
            }
            if uniform.is_some_and(|(na, _)| na != a1 - a0) {
                uniform = None;
            }
            for row in a0..a1 {
                let action = row - a0;
                let (e0, e1) = (entry_start[row] as usize, entry_start[row + 1] as usize);
                if e1 == e0 {
                    return Err(DpError::Empty {
                        what: Empty::NoSuccessors { state: s, action },
                    });
                }
                if uniform.is_some_and(|(_, k)| k != e1 - e0) {
                    uniform = None;
                }
                if !rewards[row].is_finite() {
                    return Err(DpError::NonFiniteReward {
                        what: Payoff::Reward,
                        state: s,
                        action,
                        value: rewards[row],
                    });
                }
                let mut sum = 0.0;
                for e in &entries[e0..e1] {
                    let p = e.probability.to_f64();
                    // `!(p >= 0 && p <= 1)` also rejects NaN
                    if !(0.0..=1.0).contains(&p) {
                        return Err(DpError::BadProbability {
                            state: s,
                            action,
                            value: p,
                        });
                    }
                    if e.state as usize >= n_states {
                        return Err(DpError::BadIndex {
                            what: Index::SuccessorState,
                            index: e.state as usize,
                            len: n_states,
                        });
                    }
                    sum += p;
                }
                if (sum - 1.0).abs() > P::SUM_TOLERANCE {
                    return Err(DpError::ProbabilitySum {
                        state: s,
                        action,
                        sum,
                        tolerance: P::SUM_TOLERANCE,
                    });
                }
            }
        }
        Ok(Self {
            n_states,
            action_start,
            entry_start,
            entries,
            rewards,
            uniform,
        })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of (state, action) rows.
    pub fn n_rows(&self) -> usize {
        self.rewards.len()
    }

    /// Number of stored successors (the non-zeros of the transition matrix).
    pub fn n_entries(&self) -> usize {
        self.entries.len()
    }

    /// Number of actions of `state` (panics if `state >= n_states()`, like slice indexing).
    pub fn n_actions(&self, state: usize) -> usize {
        (self.action_start[state + 1] - self.action_start[state]) as usize
    }

    /// `Some((actions, successors))` when every state has the same number of actions and every
    /// row the same number of successors.
    pub fn uniform_shape(&self) -> Option<(usize, usize)> {
        self.uniform
    }

    /// The expected reward and the successors of `action` in `state`, or
    /// [`DpError::BadIndex`].
    pub fn row(&self, state: usize, action: usize) -> Result<(f64, &[Successor<P>]), DpError> {
        let k = self.row_index(state, action)?;
        let (e0, e1) = (
            self.entry_start[k] as usize,
            self.entry_start[k + 1] as usize,
        );
        Ok((self.rewards[k], &self.entries[e0..e1]))
    }

    /// The row index of `(state, action)`, checked.
    pub(crate) fn row_index(&self, state: usize, action: usize) -> Result<usize, DpError> {
        if state >= self.n_states {
            return Err(DpError::BadIndex {
                what: Index::State,
                index: state,
                len: self.n_states,
            });
        }
        let n = self.n_actions(state);
        if action >= n {
            return Err(DpError::BadIndex {
                what: Index::Action,
                index: action,
                len: n,
            });
        }
        Ok(self.action_start[state] as usize + action)
    }

    /// The CSR arrays, for exporting the table (to SciPy, say) without a copy.
    pub fn as_csr(&self) -> CsrView<'_, P> {
        CsrView {
            action_start: &self.action_start,
            entry_start: &self.entry_start,
            entries: &self.entries,
            rewards: &self.rewards,
        }
    }

    /// The bytes of the table one sweep reads: the successors and rewards, plus the offsets
    /// unless the shape is uniform (then the sweep does not read them). The value vectors are
    /// not included (8 bytes per state read, 8 written).
    pub fn bytes_per_sweep(&self) -> usize {
        let data = self.entries.len() * std::mem::size_of::<Successor<P>>()
            + self.rewards.len() * std::mem::size_of::<f64>();
        if self.uniform.is_some() {
            data
        } else {
            data + (self.action_start.len() + self.entry_start.len()) * std::mem::size_of::<u32>()
        }
    }

    pub(crate) fn action_start(&self) -> &[u32] {
        &self.action_start
    }

    pub(crate) fn entry_start(&self) -> &[u32] {
        &self.entry_start
    }

    pub(crate) fn entries(&self) -> &[Successor<P>] {
        &self.entries
    }

    pub(crate) fn rewards(&self) -> &[f64] {
        &self.rewards
    }
}

/// Builds a [`TransitionTable`] action by action, states in increasing order.
///
/// ```
/// use costate::dp::TableBuilder;
/// // two states; state 0 can stay (reward 0) or move to 1 (reward 1); state 1 is absorbing
/// let mut b = TableBuilder::<f64>::new(2);
/// b.action(0, 0.0, [(0, 1.0)])?;
/// b.action(0, 1.0, [(1, 0.9), (0, 0.1)])?;
/// b.action(1, 0.0, [(1, 1.0)])?;
/// let table = b.build()?;
/// assert_eq!(table.n_rows(), 3);
/// # Ok::<(), costate::dp::DpError>(())
/// ```
#[derive(Debug, Clone)]
pub struct TableBuilder<P: Probability = f64> {
    n_states: usize,
    action_start: Vec<u32>,
    entry_start: Vec<u32>,
    entries: Vec<Successor<P>>,
    rewards: Vec<f64>,
}

impl<P: Probability> TableBuilder<P> {
    /// A builder for `n_states` states.
    pub fn new(n_states: usize) -> Self {
        Self::with_capacity(n_states, 0, 0)
    }

    /// A builder with room for `rows` (state, action) pairs and `entries` successors.
    pub fn with_capacity(n_states: usize, rows: usize, entries: usize) -> Self {
        let mut action_start = Vec::with_capacity(n_states + 1);
        action_start.push(0);
        let mut entry_start = Vec::with_capacity(rows + 1);
        entry_start.push(0);
        Self {
            n_states,
            action_start,
            entry_start,
            entries: Vec::with_capacity(entries),
            rewards: Vec::with_capacity(rows),
        }
    }

    /// Appends the next action of `state` with expected reward `reward` and the successors
    /// `(next_state, probability)`. States must come in increasing order (a state skipped has
    /// no actions, which [`TableBuilder::build`] reports); the rows are checked by `build`.
    pub fn action(
        &mut self,
        state: usize,
        reward: f64,
        successors: impl IntoIterator<Item = (usize, P)>,
    ) -> Result<&mut Self, DpError> {
        let current = self.action_start.len() - 1;
        if state >= self.n_states {
            return Err(DpError::BadIndex {
                what: Index::State,
                index: state,
                len: self.n_states,
            });
        }
        if state < current {
            return Err(DpError::StateOrder {
                state,
                after: current,
            });
        }
        let rows = to_u32(Count::Rows, self.rewards.len())?;
        while self.action_start.len() <= state {
            self.action_start.push(rows);
        }
        for (next, probability) in successors {
            // an index beyond u32 is out of range for any table: report it as such
            let next = u32::try_from(next).map_err(|_| DpError::BadIndex {
                what: Index::SuccessorState,
                index: next,
                len: self.n_states,
            })?;
            self.entries.push(Successor {
                state: next,
                probability,
            });
        }
        self.rewards.push(reward);
        self.entry_start
            .push(to_u32(Count::Entries, self.entries.len())?);
        Ok(self)
    }

    /// The checked table (see [`TransitionTable::from_csr`] for what is checked).
    pub fn build(mut self) -> Result<TransitionTable<P>, DpError> {
        let rows = to_u32(Count::Rows, self.rewards.len())?;
        while self.action_start.len() <= self.n_states {
            self.action_start.push(rows);
        }
        TransitionTable::from_csr(
            self.n_states,
            self.action_start,
            self.entry_start,
            self.entries,
            self.rewards,
        )
    }
}
