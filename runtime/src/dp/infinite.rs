//! Discounted infinite-horizon MDPs: value iteration and policy iteration over a
//! [`TransitionTable`], maximising the expected discounted reward
//! `V(s) = max_a r(s, a) + discount * sum_s' P(s' | s, a) V(s')` (for costs, store `-cost`).
//!
//! Both solvers own their workspace (two value vectors and a policy), allocated once by `new`;
//! `solve` then sweeps without allocating, whatever the number of sweeps.
//!
//! Stopping: value iteration stops when a sweep changes no value by more than `tolerance`
//! (`|v_{k+1} - v_k|_inf <= tolerance`); then `|v_{k+1} - V*|_inf` is at most
//! `discount / (1 - discount)` times the tolerance, reported as [`Report::error_bound`]. Policy
//! iteration evaluates each policy by the same Jacobi sweeps with the action fixed, to the same
//! bound, and switches a state's action only when it gains more than twice the evaluation's
//! error bound (so an inexact evaluation cannot make it cycle between near-equal actions); it
//! stops when no state switches.

use core::marker::PhantomData;

use super::sweep::check_discount;
use super::table::{Probability, TransitionTable};
use super::{Buffer, DpError, Setting};

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The stopping rule held.
    Converged,
    /// The sweep (or improvement) limit was reached first; the last iterate is kept.
    IterationLimit,
}

/// Options of [`ValueIteration`] and [`PolicyIteration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Stop when a sweep changes no value by more than this. Default `1e-10`.
    pub tolerance: f64,
    /// Limit on the Bellman sweeps (value iteration) or on the evaluation sweeps per policy
    /// (policy iteration). Default `100_000`.
    pub max_sweeps: usize,
    /// Limit on the policy improvements (policy iteration only). Default `1_000`.
    pub max_improvements: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_sweeps: 100_000,
            max_improvements: 1_000,
        }
    }
}

impl Options {
    fn check(&self) -> Result<(), DpError> {
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            return Err(DpError::InvalidOption {
                option: Setting::Tolerance,
                requirement: "must be finite and >= 0",
            });
        }
        Ok(())
    }
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// How it ended.
    pub status: Status,
    /// Bellman sweeps (value iteration) or evaluation sweeps in total (policy iteration).
    pub sweeps: usize,
    /// Policy improvements (0 for value iteration).
    pub improvements: usize,
    /// The sup-norm change of the last sweep.
    pub residual: f64,
    /// `discount / (1 - discount) * residual`: a bound on `|v - V*|_inf` (value iteration) or
    /// on the evaluation error `|v - V_pi|_inf` (policy iteration).
    pub error_bound: f64,
}

fn check_workspace<P: Probability>(n: usize, table: &TransitionTable<P>) -> Result<(), DpError> {
    if n == table.n_states() {
        Ok(())
    } else {
        Err(DpError::LengthMismatch {
            what: Buffer::Workspace,
            len: n,
            expected: table.n_states(),
        })
    }
}

/// The workspace of value and policy iteration, which differ only in `solve` (the marker
/// `K`): the iterate, the next one and the policy, allocated once by [`Iteration::new`].
#[derive(Debug, Clone)]
pub struct Iteration<K> {
    values: Vec<f64>,
    next: Vec<f64>,
    policy: Vec<u32>,
    kind: PhantomData<K>,
}

/// The marker of [`ValueIteration`].
#[derive(Debug, Clone, Copy)]
pub struct Value;

/// The marker of [`PolicyIteration`].
#[derive(Debug, Clone, Copy)]
pub struct Policy;

/// Value iteration: Jacobi Bellman sweeps from an initial guess (zero unless set with
/// [`Iteration::values_mut`]) until the change is below the tolerance.
pub type ValueIteration = Iteration<Value>;

/// Policy iteration (Howard): evaluate the current policy by fixed-action sweeps, improve it
/// greedily, until no state switches. Starts from the greedy policy of the initial values
/// (zero unless set with [`Iteration::values_mut`]).
pub type PolicyIteration = Iteration<Policy>;

impl<K> Iteration<K> {
    /// The workspace for `n_states` states, values zero.
    pub fn new(n_states: usize) -> Self {
        Self {
            values: vec![0.0; n_states],
            next: vec![0.0; n_states],
            policy: vec![0; n_states],
            kind: PhantomData,
        }
    }

    /// The initial values (before `solve`), the last iterate (value iteration) or the final
    /// policy's evaluated values (policy iteration) after.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// See [`Iteration::values_mut`].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The greedy policy of the last sweep (value iteration) or the final policy (policy
    /// iteration), an action index per state.
    pub fn policy(&self) -> &[u32] {
        &self.policy
    }

    /// The checks of a solve; returns the error bound `discount / (1 - discount) r` of a
    /// sweep that changed no value by more than `r`.
    fn start<P: Probability>(
        &self,
        table: &TransitionTable<P>,
        discount: f64,
        options: &Options,
    ) -> Result<impl Fn(f64) -> f64 + use<K, P>, DpError> {
        check_discount(discount, true)?;
        options.check()?;
        check_workspace(self.values.len(), table)?;
        Ok(move |r: f64| discount / (1.0 - discount) * r)
    }
}

impl Iteration<Value> {
    /// Runs value iteration on `table` with `discount` in `[0, 1)`.
    pub fn solve<P: Probability>(
        &mut self,
        table: &TransitionTable<P>,
        discount: f64,
        options: &Options,
    ) -> Result<Report, DpError> {
        let bound = self.start(table, discount, options)?;
        let mut residual = f64::INFINITY;
        for sweep in 1..=options.max_sweeps {
            residual = table.bellman_sweep_with_policy(
                discount,
                &self.values,
                &mut self.next,
                &mut self.policy,
            )?;
            std::mem::swap(&mut self.values, &mut self.next);
            if residual <= options.tolerance {
                return Ok(Report {
                    status: Status::Converged,
                    sweeps: sweep,
                    improvements: 0,
                    residual,
                    error_bound: bound(residual),
                });
            }
        }
        Ok(Report {
            status: Status::IterationLimit,
            sweeps: options.max_sweeps,
            improvements: 0,
            residual,
            error_bound: bound(residual),
        })
    }
}

impl Iteration<Policy> {
    /// Evaluates `self.policy` into `self.values`; returns `(sweeps, residual)`.
    fn evaluate<P: Probability>(
        &mut self,
        table: &TransitionTable<P>,
        discount: f64,
        options: &Options,
    ) -> Result<(usize, f64), DpError> {
        let mut residual = f64::INFINITY;
        for sweep in 1..=options.max_sweeps {
            residual = table.policy_sweep(discount, &self.policy, &self.values, &mut self.next)?;
            std::mem::swap(&mut self.values, &mut self.next);
            if residual <= options.tolerance {
                return Ok((sweep, residual));
            }
        }
        Ok((options.max_sweeps, residual))
    }

    /// Runs policy iteration on `table` with `discount` in `[0, 1)`.
    pub fn solve<P: Probability>(
        &mut self,
        table: &TransitionTable<P>,
        discount: f64,
        options: &Options,
    ) -> Result<Report, DpError> {
        let bound = self.start(table, discount, options)?;
        // the first policy: greedy on the initial values
        table.bellman_sweep_with_policy(
            discount,
            &self.values,
            &mut self.next,
            &mut self.policy,
        )?;
        let (mut sweeps, mut improvements) = (0, 0);
        loop {
            let (n, residual) = self.evaluate(table, discount, options)?;
            sweeps += n;
            let report = |status| Report {
                status,
                sweeps,
                improvements,
                residual,
                error_bound: bound(residual),
            };
            if residual > options.tolerance {
                return Ok(report(Status::IterationLimit));
            }
            let margin = 2.0 * bound(residual);
            let mut switched = false;
            for s in 0..table.n_states() {
                let current = self.policy[s];
                let kept = table.action_value(discount, &self.values, s, current as usize)?;
                let (mut best, mut arg) = (kept, current);
                for a in 0..table.n_actions(s) {
                    let q = table.action_value(discount, &self.values, s, a)?;
                    if q > best {
                        (best, arg) = (q, a as u32);
                    }
                }
                if best > kept + margin {
                    self.policy[s] = arg;
                    switched = true;
                }
            }
            if !switched {
                return Ok(report(Status::Converged));
            }
            if improvements == options.max_improvements {
                return Ok(report(Status::IterationLimit));
            }
            improvements += 1;
        }
    }
}
