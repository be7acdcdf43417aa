//! The Bellman backups over a [`TransitionTable`]: one pass over the table per sweep, every
//! action of a state in one go (its rows are adjacent), writing into caller-owned buffers so a
//! sweep allocates nothing.
//!
//! ```text
//! greedy:  out[s] = max_a  r(s, a) + discount * sum_s' P(s' | s, a) values[s']     (policy[s] = argmax)
//! fixed:   out[s] =        r(s, pi(s)) + discount * sum_s' P(s' | s, pi(s)) values[s']
//! ```
//!
//! Sweeps are Jacobi (`out` and `values` are different buffers), so the values after `k`
//! sweeps do not depend on the state order and equal a vectorised `R + discount * P @ v`
//! followed by a maximum over each state's actions. Each row's sum runs over its successors in
//! stored order starting from `0.0`, as a CSR matrix-vector product does. Ties go to the
//! lowest action index. Every sweep returns the sup-norm change `max_s |out[s] - values[s]|`,
//! which is NaN-propagating: non-finite input values are reported as
//! [`DpError::NonFiniteValue`], not passed on.

use super::table::{Probability, Successor, TransitionTable};
use super::{Buffer, DpError, Index, Setting};

/// `discount` is finite and in `[0, 1]` (`upper_open`: in `[0, 1)`).
pub(crate) fn check_discount(discount: f64, upper_open: bool) -> Result<(), DpError> {
    let ok = if upper_open {
        (0.0..1.0).contains(&discount)
    } else {
        (0.0..=1.0).contains(&discount)
    };
    if ok {
        Ok(())
    } else if upper_open {
        Err(DpError::InvalidOption {
            option: Setting::Discount,
            requirement: "must be in [0, 1) for an infinite horizon",
        })
    } else {
        Err(DpError::InvalidOption {
            option: Setting::Discount,
            requirement: "must be in [0, 1]",
        })
    }
}

fn check_len(what: Buffer, len: usize, n_states: usize) -> Result<(), DpError> {
    if len == n_states {
        Ok(())
    } else {
        Err(DpError::LengthMismatch {
            what,
            len,
            expected: n_states,
        })
    }
}

/// The error for a NaN residual: the first state whose input value is not finite.
fn non_finite(values: &[f64]) -> DpError {
    let state = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
    DpError::NonFiniteValue { state }
}

/// `r + discount * sum p v[s']` over one row.
#[inline(always)]
fn row_backup<P: Probability>(
    reward: f64,
    row: &[Successor<P>],
    values: &[f64],
    discount: f64,
) -> f64 {
    let mut acc = 0.0;
    for e in row {
        acc += e.probability.to_f64() * values[e.state as usize];
    }
    reward + discount * acc
}

/// `max(res, |a - b|)`, NaN-propagating (a NaN once seen stays).
#[inline(always)]
fn sup(res: f64, a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    if d <= res || res.is_nan() { res } else { d }
}

/// The greedy backup of every state of a uniform table (`na` actions of `K` successors each);
/// `POLICY` says whether `policy` receives the argmax. `K` is a constant so the row's sum is
/// unrolled; without `POLICY` the maximum is branch-free (`maxsd`), as the argmax of random
/// rewards is unpredictable.
#[inline(always)]
fn greedy_uniform<P: Probability, const K: usize, const POLICY: bool>(
    t: &TransitionTable<P>,
    na: usize,
    discount: f64,
    values: &[f64],
    out: &mut [f64],
    policy: &mut [u32],
) -> f64 {
    let (mut res, mut probe) = (0.0, 0.0);
    let states = t
        .entries()
        .chunks_exact(na * K)
        .zip(t.rewards().chunks_exact(na))
        .zip(out.iter_mut().zip(values));
    for (s, ((entries, rewards), (o, &v))) in states.enumerate() {
        let rows = entries.as_chunks::<K>().0;
        let (mut best, mut arg) = (f64::NEG_INFINITY, 0);
        for (a, (row, &r)) in rows.iter().zip(rewards).enumerate() {
            let q = row_backup(r, row, values, discount);
            // selects, not f64::max or a branch (the argmax of random rewards is
            // unpredictable): q is NaN only if an input value is, and the residual, which
            // includes |out[s] - values[s]| for every s, reports that
            let better = q > best;
            best = if better { q } else { best };
            if POLICY {
                arg = if better { a } else { arg };
            }
        }
        *o = best;
        let d = (best - v).abs();
        res = if d > res { d } else { res };
        probe += d;
        if POLICY {
            policy[s] = arg as u32;
        }
    }
    // the sum of the changes is NaN exactly when one of them is (the max above drops NaN)
    if probe.is_nan() { f64::NAN } else { res }
}

/// The greedy backup of every state (`policy`, when given, receives the argmax).
fn greedy<P: Probability>(
    t: &TransitionTable<P>,
    discount: f64,
    values: &[f64],
    out: &mut [f64],
    mut policy: Option<&mut [u32]>,
) -> f64 {
    if let Some((na, k)) = t.uniform_shape() {
        macro_rules! dispatch {
            ($($k:literal)*) => {
                match (k, policy) {
                    $(
                        // four actions (grids) as a constant too, so a state unrolls fully
                        ($k, Some(p)) if na == 4 => {
                            return greedy_uniform::<P, $k, true>(t, 4, discount, values, out, p)
                        }
                        ($k, None) if na == 4 => {
                            return greedy_uniform::<P, $k, false>(t, 4, discount, values, out, &mut [])
                        }
                        ($k, Some(p)) => {
                            return greedy_uniform::<P, $k, true>(t, na, discount, values, out, p)
                        }
                        ($k, None) => {
                            return greedy_uniform::<P, $k, false>(t, na, discount, values, out, &mut [])
                        }
                    )*
                    (_, p) => policy = p,
                }
            };
        }
        dispatch!(1 2 3 4 5 6 7 8);
    }
    let mut res = 0.0;
    let (action_start, entry_start) = (t.action_start(), t.entry_start());
    let (entries, rewards) = (t.entries(), t.rewards());
    for s in 0..t.n_states() {
        let (a0, a1) = (action_start[s] as usize, action_start[s + 1] as usize);
        let (mut best, mut arg) = (f64::NEG_INFINITY, 0);
        for row in a0..a1 {
            let (e0, e1) = (entry_start[row] as usize, entry_start[row + 1] as usize);
            let q = row_backup(rewards[row], &entries[e0..e1], values, discount);
            if q > best {
                (best, arg) = (q, row - a0);
            }
        }
        out[s] = best;
        res = sup(res, best, values[s]);
        if let Some(p) = policy.as_deref_mut() {
            p[s] = arg as u32;
        }
    }
    res
}

/// A sweep's residual, or the non-finite input that made it non-finite.
fn finite_residual(res: f64, values: &[f64]) -> Result<f64, DpError> {
    if res.is_finite() {
        Ok(res)
    } else {
        Err(non_finite(values))
    }
}

impl<P: Probability> TransitionTable<P> {
    /// The checks every sweep makes: the discount in `[0, 1]`, and one entry per state in
    /// each named vector.
    fn check_sweep(&self, discount: f64, vectors: &[(Buffer, usize)]) -> Result<(), DpError> {
        check_discount(discount, false)?;
        vectors
            .iter()
            .try_for_each(|&(what, len)| check_len(what, len, self.n_states()))
    }

    /// One greedy Bellman sweep (see the [module docs](self)) from `values` into `out`;
    /// returns `max_s |out[s] - values[s]|`. `discount` may be 1 (finite horizons).
    pub fn bellman_sweep(
        &self,
        discount: f64,
        values: &[f64],
        out: &mut [f64],
    ) -> Result<f64, DpError> {
        self.check_sweep(
            discount,
            &[(Buffer::Values, values.len()), (Buffer::Out, out.len())],
        )?;
        finite_residual(greedy(self, discount, values, out, None), values)
    }

    /// [`TransitionTable::bellman_sweep`] that also writes the greedy action of every state
    /// (the lowest index among ties) into `policy`.
    pub fn bellman_sweep_with_policy(
        &self,
        discount: f64,
        values: &[f64],
        out: &mut [f64],
        policy: &mut [u32],
    ) -> Result<f64, DpError> {
        self.check_sweep(
            discount,
            &[
                (Buffer::Values, values.len()),
                (Buffer::Out, out.len()),
                (Buffer::Policy, policy.len()),
            ],
        )?;
        finite_residual(greedy(self, discount, values, out, Some(policy)), values)
    }

    /// One policy-evaluation sweep: the backup of the action `policy[s]` in every state;
    /// returns `max_s |out[s] - values[s]|`. An action out of range is [`DpError::BadIndex`].
    pub fn policy_sweep(
        &self,
        discount: f64,
        policy: &[u32],
        values: &[f64],
        out: &mut [f64],
    ) -> Result<f64, DpError> {
        self.check_sweep(
            discount,
            &[
                (Buffer::Values, values.len()),
                (Buffer::Out, out.len()),
                (Buffer::Policy, policy.len()),
            ],
        )?;
        let (action_start, entry_start) = (self.action_start(), self.entry_start());
        let (entries, rewards) = (self.entries(), self.rewards());
        let mut res = 0.0;
        for s in 0..self.n_states() {
            let (a0, a1) = (action_start[s] as usize, action_start[s + 1] as usize);
            let row = a0 + policy[s] as usize;
            if row >= a1 {
                return Err(DpError::BadIndex {
                    what: Index::Action,
                    index: policy[s] as usize,
                    len: a1 - a0,
                });
            }
            let (e0, e1) = (entry_start[row] as usize, entry_start[row + 1] as usize);
            out[s] = row_backup(rewards[row], &entries[e0..e1], values, discount);
            res = sup(res, out[s], values[s]);
        }
        finite_residual(res, values)
    }

    /// The value of `action` in `state` under `values`: `r + discount * sum p v[s']`.
    pub fn action_value(
        &self,
        discount: f64,
        values: &[f64],
        state: usize,
        action: usize,
    ) -> Result<f64, DpError> {
        self.check_sweep(discount, &[(Buffer::Values, values.len())])?;
        let (r, row) = self.row(state, action)?;
        Ok(row_backup(r, row, values, discount))
    }
}
