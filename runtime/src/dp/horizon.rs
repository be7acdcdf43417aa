//! Finite-horizon backward induction (seed 000): from the terminal values `V_N`, step back one
//! stage at a time,
//!
//! ```text
//! V_t(s) = max_a r(s, a) + discount * sum_s' P(s' | s, a) V_{t+1}(s'),   pi_t(s) = argmax,
//! ```
//!
//! for `t = N-1 .. 0`, keeping the value and the policy of every stage. The table is the same
//! at every stage (a staged graph with time-invariant edges, as the lecture's five-state
//! example); `discount` may be 1. Ties go to the lowest action index. Rewards are maximised;
//! for costs, store `-cost`.

use super::sweep::check_discount;
use super::table::{Probability, TransitionTable};
use super::{Buffer, DpError, Index, Payoff};

/// Values and policies of every stage of a finite-horizon problem.
#[derive(Debug, Clone, PartialEq)]
pub struct StagedSolution {
    /// `values[t][s] = V_t(s)` for `t = 0..=N` (`values[N]` the terminal values).
    pub values: Vec<Vec<f64>>,
    /// `policy[t][s] = pi_t(s)` (action index) for `t = 0..N`.
    pub policy: Vec<Vec<u32>>,
}

impl StagedSolution {
    /// The horizon `N`.
    pub fn horizon(&self) -> usize {
        self.policy.len()
    }

    /// The most likely path from `start` at stage 0 under the optimal policy: `N + 1` states,
    /// each the most probable successor of the last (the lowest index among equals); for a
    /// deterministic table, the optimal path.
    pub fn path<P: Probability>(
        &self,
        table: &TransitionTable<P>,
        start: usize,
    ) -> Result<Vec<usize>, DpError> {
        if start >= table.n_states() {
            return Err(DpError::BadIndex {
                what: Index::StartState,
                index: start,
                len: table.n_states(),
            });
        }
        let mut path = Vec::with_capacity(self.horizon() + 1);
        path.push(start);
        let mut s = start;
        for stage in &self.policy {
            let (_, row) = table.row(s, stage[s] as usize)?;
            let mut next = row[0];
            for e in &row[1..] {
                if e.probability.to_f64() > next.probability.to_f64() {
                    next = *e;
                }
            }
            s = next.state as usize;
            path.push(s);
        }
        Ok(path)
    }
}

/// Backward induction over `horizon` stages from the terminal values `terminal`
/// (one per state, finite).
pub fn backward_induction<P: Probability>(
    table: &TransitionTable<P>,
    horizon: usize,
    discount: f64,
    terminal: &[f64],
) -> Result<StagedSolution, DpError> {
    check_discount(discount, false)?;
    let n = table.n_states();
    if terminal.len() != n {
        return Err(DpError::LengthMismatch {
            what: Buffer::Terminal,
            len: terminal.len(),
            expected: n,
        });
    }
    if let Some(s) = terminal.iter().position(|v| !v.is_finite()) {
        return Err(DpError::NonFiniteReward {
            what: Payoff::TerminalValue,
            state: s,
            action: 0,
            value: terminal[s],
        });
    }
    let mut values = vec![vec![0.0; n]; horizon + 1];
    let mut policy = vec![vec![0; n]; horizon];
    values[horizon].copy_from_slice(terminal);
    for t in (0..horizon).rev() {
        let (now, later) = values.split_at_mut(t + 1);
        table.bellman_sweep_with_policy(discount, &later[0], &mut now[t], &mut policy[t])?;
    }
    Ok(StagedSolution { values, policy })
}
