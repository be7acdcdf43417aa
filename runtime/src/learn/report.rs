//! What [`super::LearnedIlqr`] is told (options) and tells back (status, solution, log).

use core::fmt;

use super::{LearnError, Setting};
use crate::ddp::error::first_invalid;

/// Where the slope of each step's fit is shrunk to (see [`super::fit`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Prior {
    /// Plain ridge regression: towards zero.
    Zero,
    /// Towards the fit of the next step `t + 1` of the same iteration (the steps are fitted
    /// from the last backwards; the last one shrinks towards its own fit of the previous
    /// iteration, towards zero in the first). Neighbouring steps of a
    /// smooth trajectory have similar Jacobians, so a step whose samples leave a direction
    /// unexplored (the state at `t = 0` when every rollout starts at `x0`) borrows it from
    /// its neighbour rather than from zero.
    #[default]
    NeighbouringStep,
}

/// Options of [`super::LearnedIlqr`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Stochastic rollouts per iteration (the deterministic nominal rollout is a further
    /// sample of every fit).
    pub samples: usize,
    /// `s` in the sampling covariance `Sigma_t = s Q_uu,t^-1`. `s = 1` is the
    /// maximum-entropy controller of guided policy search; a smaller `s` explores less, so
    /// the fits see less of the dynamics' curvature and the slope approaches the Jacobian
    /// (see the module docs for what limits that).
    pub noise_scale: f64,
    /// The control standard deviation of the first iteration's samples, before any `Q_uu`
    /// is known (in the controls' units).
    pub initial_control_std: f64,
    /// The standard deviation of the sampled initial states around `x0` (every component,
    /// in the states' units). With 0 every rollout starts at `x0`, so `A_0` is not
    /// identifiable from data: it comes from the prior (and with `ridge = 0` the first fit
    /// is rank-deficient).
    pub initial_state_std: f64,
    /// The ridge weight of the fits, in pseudo-samples (see [`super::fit`]).
    pub ridge: f64,
    /// What the fits shrink towards.
    pub prior: Prior,
    /// The most outer iterations (sample, fit, backward pass, line search).
    pub max_iterations: usize,
    /// Converged when the reduction the fitted models predict for a full step is below
    /// `tolerance * |cost|` with the regularisation at its floor.
    pub tolerance: f64,
    /// The smallest `mu` added to `C_uu` (the floor the schedule returns to).
    pub mu_min: f64,
    /// The largest `mu` before the solve gives up ([`super::Status::Stalled`]).
    pub mu_max: f64,
    /// The factor by which `mu` grows on a failed step and shrinks on an accepted one (> 1).
    pub mu_factor: f64,
    /// Step lengths tried per line search: `1, 1/2, ..., 2^-(n-1)`.
    pub line_search_steps: usize,
    /// The fraction of the predicted reduction a real rollout must achieve, in [0, 1).
    pub acceptance: f64,
    /// The seed of the sampling noise (a solve is reproducible).
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            samples: 10,
            noise_scale: 1.0,
            initial_control_std: 0.1,
            initial_state_std: 0.0,
            ridge: 1e-3,
            prior: Prior::NeighbouringStep,
            max_iterations: 200,
            tolerance: 1e-8,
            mu_min: 1e-6,
            mu_max: 1e8,
            mu_factor: 10.0,
            line_search_steps: 10,
            acceptance: 1e-4,
            seed: 0,
        }
    }
}

impl Options {
    /// The first option out of its range, as [`LearnError::InvalidOption`].
    pub(crate) fn check(&self) -> Result<(), LearnError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        first_invalid(
            [
                (self.samples >= 1, Setting::Samples, "must be >= 1"),
                (
                    positive(self.noise_scale),
                    Setting::NoiseScale,
                    "must be finite and > 0",
                ),
                (
                    positive(self.initial_control_std),
                    Setting::InitialControlStd,
                    "must be finite and > 0",
                ),
                (
                    non_negative(self.initial_state_std),
                    Setting::InitialStateStd,
                    "must be finite and >= 0",
                ),
                (
                    non_negative(self.ridge),
                    Setting::Ridge,
                    "must be finite and >= 0",
                ),
                (
                    non_negative(self.tolerance),
                    Setting::Tolerance,
                    "must be finite and >= 0",
                ),
                (
                    positive(self.mu_min) && positive(self.mu_max) && self.mu_min <= self.mu_max,
                    Setting::Mu,
                    "must be finite, > 0 and mu_min <= mu_max",
                ),
                (
                    self.mu_factor.is_finite() && self.mu_factor > 1.0,
                    Setting::MuFactor,
                    "must be finite and > 1",
                ),
                (
                    self.line_search_steps >= 1,
                    Setting::LineSearchSteps,
                    "must be >= 1",
                ),
                (
                    self.acceptance.is_finite() && (0.0..1.0).contains(&self.acceptance),
                    Setting::Acceptance,
                    "must be in [0, 1)",
                ),
            ],
            |option, requirement| LearnError::InvalidOption {
                option,
                requirement,
            },
        )
    }
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The fitted models predict no further reduction (see [`Options::tolerance`]).
    Converged,
    /// [`Options::max_iterations`] ran out first.
    IterationLimit,
    /// The regularisation passed [`Options::mu_max`]: no step the fitted models propose
    /// lowers the real cost.
    Stalled,
}

/// One outer iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationLog {
    /// The iteration (1-based).
    pub iteration: usize,
    /// The real cost of the nominal trajectory the models were fitted around.
    pub cost: f64,
    /// Simulator rollouts so far (nominal, samples and line-search trials).
    pub rollouts: usize,
    /// The fits' unexplained fraction `sqrt(sum residual_ss / sum total_ss)` over the steps.
    pub fit_residual: f64,
    /// The cost change the fitted models predict for a full step (<= 0).
    pub predicted: f64,
    /// The accepted step length (0: none accepted, or converged without a step).
    pub step: f64,
    /// The real cost after the step.
    pub cost_after: f64,
    /// The regularisation `mu` of the backward pass.
    pub mu: f64,
}

impl IterationLog {
    /// The column header matching the [`fmt::Display`] of a log line.
    pub const HEADER: &'static str =
        " iter         cost  rollouts  fit_resid    predicted   step   cost_after        mu";
}

impl fmt::Display for IterationLog {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:5} {:12.6e} {:9} {:10.3e} {:12.4e} {:6.4} {:12.6e} {:9.2e}",
            self.iteration,
            self.cost,
            self.rollouts,
            self.fit_residual,
            self.predicted,
            self.step,
            self.cost_after,
            self.mu
        )
    }
}

/// The outcome of a solve; the trajectory, gains, covariances and models are read from the
/// solver.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// How it ended.
    pub status: Status,
    /// The real cost of the final nominal trajectory.
    pub cost: f64,
    /// Outer iterations run.
    pub iterations: usize,
    /// Simulator rollouts used in all.
    pub rollouts: usize,
    /// One entry per outer iteration.
    pub log: Vec<IterationLog>,
}

impl Solution {
    /// Whether the solve converged.
    pub fn converged(&self) -> bool {
        self.status == Status::Converged
    }
}
