//! What the solver is told (options) and what it tells back (status, solution, iteration log).

use core::fmt;
use core::time::Duration;

/// The regularisation `mu` of `Q_uu + mu I` and how it moves between iterations ([`RegularizationRule`]:
/// by default the schedule of Tassa, Erez & Todorov (2012), or Crocoddyl's by step length).
/// A `mu` above `max` ends the solve as [`Status::RegularizationLimit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regularization {
    /// `mu` at the first iteration (0: the first step is the plain Newton step, which solves
    /// a linear-quadratic problem exactly).
    pub initial: f64,
    /// The smallest non-zero `mu`.
    pub min: f64,
    /// The largest `mu` before the solve gives up.
    pub max: f64,
    /// The growth factor `delta_0` (> 1).
    pub factor: f64,
    /// How `mu` moves.
    pub rule: RegularizationRule,
}

impl Default for Regularization {
    fn default() -> Self {
        Self {
            initial: 0.0,
            min: 1e-8,
            max: 1e10,
            factor: 2.0,
            rule: RegularizationRule::Adaptive,
        }
    }
}

/// How the regularisation moves between iterations. On a backward pass whose `Q_uu + mu I`
/// is not positive definite both raise `mu` and repeat the pass; they differ after the line
/// search.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum RegularizationRule {
    /// Tassa, Erez & Todorov (2012): on a failure (an indefinite `Q_uu + mu I`, or a line
    /// search that finds no acceptable step) the factor `delta` grows to `max(factor, delta *
    /// factor)` and `mu <- max(min, mu * delta)`; on an accepted step of any length `delta <-
    /// min(1 / factor, delta / factor)` and `mu <- mu * delta`, set to 0 once below `min`.
    Adaptive,
    /// Crocoddyl's `SolverDDP` / `SolverFDDP`: `mu <- mu / factor` (at least `min`) after an
    /// accepted step longer than `decrease_above`, `mu <- max(min, mu * factor)` after a step
    /// of at most `increase_at_or_below` (the step is still taken) or none, unchanged in
    /// between; an indefinite `Q_uu + mu I` raises `mu` by `factor`. With Crocoddyl's
    /// thresholds ([`RegularizationRule::CROCODDYL`]), its factor and its step lengths, a solve follows
    /// Crocoddyl's regularisation by design.
    StepLength {
        /// Lower `mu` after an accepted step longer than this (Crocoddyl's `th_stepdec`).
        decrease_above: f64,
        /// Raise `mu` after a step of at most this, or none (Crocoddyl's `th_stepinc`).
        increase_at_or_below: f64,
    },
}

impl RegularizationRule {
    /// Crocoddyl 3's thresholds: lower after steps longer than 0.5, raise at 0.01.
    pub const CROCODDYL: RegularizationRule = RegularizationRule::StepLength {
        decrease_above: 0.5,
        increase_at_or_below: 0.01,
    };
}

/// Where the regularisation stands in a solve: `mu` and Tassa's growth factor `delta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Schedule {
    pub(crate) mu: f64,
    delta: f64,
}

impl Regularization {
    /// The schedule at the first iteration.
    pub(crate) fn start(&self) -> Schedule {
        Schedule {
            mu: self.initial,
            delta: 1.0,
        }
    }

    /// `s` after a backward pass whose `Q_uu + mu I` was not positive definite, or a line
    /// search that took no step (the solve ends once `mu` passes `max`).
    pub(crate) fn raised(&self, s: Schedule) -> Schedule {
        match self.rule {
            RegularizationRule::Adaptive => {
                let delta = s.delta.max(1.0) * self.factor;
                Schedule {
                    mu: (s.mu * delta).max(self.min),
                    delta,
                }
            }
            RegularizationRule::StepLength { .. } => Schedule {
                mu: (s.mu * self.factor).max(self.min),
                delta: s.delta,
            },
        }
    }

    /// `s` after the line search accepted a step of length `alpha` (which raises `mu` for a
    /// short step under [`RegularizationRule::StepLength`]).
    pub(crate) fn after_step(&self, s: Schedule, alpha: f64) -> Schedule {
        match self.rule {
            RegularizationRule::Adaptive => {
                let delta = (s.delta / self.factor).min(1.0 / self.factor);
                let mu = s.mu * delta;
                Schedule {
                    mu: if mu < self.min { 0.0 } else { mu },
                    delta,
                }
            }
            RegularizationRule::StepLength {
                decrease_above,
                increase_at_or_below,
            } => {
                if alpha > decrease_above {
                    Schedule {
                        mu: (s.mu / self.factor).max(self.min),
                        delta: s.delta,
                    }
                } else if alpha <= increase_at_or_below {
                    self.raised(s)
                } else {
                    s
                }
            }
        }
    }
}

/// The backtracking line search on the expected reduction: step lengths `1, shrink,
/// shrink^2, ...` down to `min_step`, accepting the first with
/// `actual reduction >= acceptance * expected reduction` (Armijo-like).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearch {
    /// The step-length factor per trial, in (0, 1).
    pub shrink: f64,
    /// The shortest step tried.
    pub min_step: f64,
    /// The fraction of the expected reduction a step must achieve, in (0, 1).
    pub acceptance: f64,
    /// With gaps, the model may predict an increase of the cost (closing gaps costs); such a
    /// step is accepted if the actual increase is at most this multiple of the predicted one
    /// (Crocoddyl's FDDP uses 2).
    pub infeasible_acceptance: f64,
}

impl Default for LineSearch {
    fn default() -> Self {
        Self {
            shrink: 0.5,
            min_step: 1e-4,
            acceptance: 0.1,
            infeasible_acceptance: 2.0,
        }
    }
}

/// Options of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The most iterations (backward pass plus line search).
    pub max_iterations: usize,
    /// Converged when the expected reduction of a full step is below this (absolute) ...
    pub reduction_tolerance: f64,
    /// ... and the largest `|Q_u|` entry over the knots (free directions only, under bounds)
    /// is below this, with the gaps closed.
    pub gradient_tolerance: f64,
    /// The largest gap (infinity norm) counted as closed.
    pub gap_tolerance: f64,
    /// The regularisation schedule.
    pub regularization: Regularization,
    /// The line search.
    pub line_search: LineSearch,
    /// DDP only: when `Q_uu` with the second-order dynamics term is not positive definite at
    /// the current regularisation, take this iteration's Gauss-Newton (iLQR) step instead of
    /// raising the regularisation; the regularisation is raised only if that step's `Q_uu` is
    /// indefinite too. Off by default: it pays where the indefiniteness comes from a
    /// trajectory far from the optimum and Gauss-Newton is a good global method there, and it
    /// hurts where Gauss-Newton has little curvature. Measured (the examples, DDP
    /// iterations without / with): cart-pole swing-up 65 / 35 (2.8 / 1.2 ms), 7-link chain
    /// 13 / 5; planar quadrotor 16 / 50 (the regularised DDP step was the better one), and
    /// the rocket's augmented Lagrangian ends `Infeasible` at `r_T` = 1.09 after 1,380 inner
    /// iterations instead of converging to 1.5253 in 42 (a terminal-only objective, where
    /// Gauss-Newton has almost no curvature and stalls).
    pub gauss_newton_fallback: bool,
    /// Add the regularisation `mu` to the diagonal of every `V_xx` as well as to `Q_uu`'s
    /// (Crocoddyl's `preg`), so that an indefinite `Q_xx` (DDP's second-order term) does not
    /// pass into `V_xx` unchecked. Off by default: it pays from state warm starts and costs
    /// a little from the examples' own control starts. Measured (iterations off / on, the
    /// examples' problems and options, default `gauss_newton_fallback` unless said):
    /// from their own starts DDP on the cart-pole swing-up 66 / 68, the 7-link chain 13 / 11,
    /// the planar quadrotor 16 / 21, the 2-link arm 16 / 15, the unicycle (T = 100) 15 / 16,
    /// the rocket's augmented Lagrangian 42 / 50 inner iterations (iLQR unchanged on all but
    /// the rocket, which ends `IterationLimit` either way); from a straight line of states to
    /// the target (FDDP) the quadrotor 45 / 11 (DDP) and 58 / 23 (iLQR), the cart-pole 27 / 20
    /// (DDP; 22 / 13 with the fallback), the unicycle 12 / 10, the chain and the arm unchanged;
    /// the cart-pole MPC and its cart-track variant unchanged (162 DDP iterations over 160
    /// steps), as their solves rarely regularise.
    pub regularize_value_hessian: bool,
    /// End the solve with [`Status::TimeLimit`] once this much wall time has passed, checked
    /// after each iteration (so a solve overruns it by at most one iteration). `None` by
    /// default. It needs a clock: without the `std` feature a limit is refused as an invalid
    /// option.
    pub time_limit: Option<Duration>,
    /// Record an [`IterationLog`] per iteration (off by default; the log is the one
    /// allocation of a solve, reserved before the first iteration, so with it on
    /// `max_iterations` may be at most [`Options::MAX_LOGGED_ITERATIONS`]).
    pub log: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            reduction_tolerance: 1e-10,
            gradient_tolerance: 1e-6,
            gap_tolerance: 1e-10,
            regularization: Regularization::default(),
            line_search: LineSearch::default(),
            gauss_newton_fallback: false,
            regularize_value_hessian: false,
            time_limit: None,
            log: false,
        }
    }
}

impl Options {
    /// The largest `max_iterations` a logged solve takes: the log reserves an entry per
    /// iteration up front (about 80 MB at this bound), and a reservation beyond the address
    /// space would panic or abort.
    pub const MAX_LOGGED_ITERATIONS: usize = 1 << 20;

    pub(crate) fn validate(&self) -> Result<(), super::DdpError> {
        use super::Setting;
        let r = &self.regularization;
        let l = &self.line_search;
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let tolerance = |v: f64| v >= 0.0 && v.is_finite();
        let checks = [
            (
                !self.log || self.max_iterations <= Self::MAX_LOGGED_ITERATIONS,
                Setting::MaxIterations,
                "with log on, at most Options::MAX_LOGGED_ITERATIONS (2^20)",
            ),
            (
                tolerance(self.reduction_tolerance),
                Setting::ReductionTolerance,
                "finite and >= 0",
            ),
            (
                tolerance(self.gradient_tolerance),
                Setting::GradientTolerance,
                "finite and >= 0",
            ),
            (
                tolerance(self.gap_tolerance),
                Setting::GapTolerance,
                "finite and >= 0",
            ),
            (
                pos(r.min) && pos(r.max) && r.min <= r.max,
                Setting::Regularization,
                "need 0 < min <= max, both finite",
            ),
            (
                r.initial >= 0.0 && r.initial <= r.max,
                Setting::Regularization,
                "initial must be in [0, max]",
            ),
            (
                r.factor.is_finite() && r.factor > 1.0,
                Setting::Regularization,
                "factor must be finite and > 1",
            ),
            (
                match r.rule {
                    RegularizationRule::Adaptive => true,
                    RegularizationRule::StepLength {
                        decrease_above: dec,
                        increase_at_or_below: inc,
                    } => (0.0..1.0).contains(&inc) && inc <= dec && dec < 1.0,
                },
                Setting::Regularization,
                "a step-length rule needs 0 <= increase_at_or_below <= decrease_above < 1",
            ),
            (
                l.shrink > 0.0 && l.shrink < 1.0,
                Setting::LineSearch,
                "shrink must be in (0, 1)",
            ),
            (
                pos(l.min_step) && l.min_step <= 1.0,
                Setting::LineSearch,
                "min_step must be in (0, 1]",
            ),
            (
                l.acceptance > 0.0 && l.acceptance < 1.0,
                Setting::LineSearch,
                "acceptance must be in (0, 1)",
            ),
            (
                l.infeasible_acceptance.is_finite() && l.infeasible_acceptance >= 1.0,
                Setting::LineSearch,
                "infeasible_acceptance must be finite and >= 1",
            ),
            (
                cfg!(feature = "std") || self.time_limit.is_none(),
                Setting::TimeLimit,
                "a time limit needs the `std` feature's clock",
            ),
        ];
        super::error::first_invalid(checks, super::error::invalid_option)
    }
}

/// A part of the model: what turned NaN or infinite ([`Status::NonFinite`],
/// [`super::AlStatus::NonFinite`], [`crate::sqp::Status::NonFinite`]), or which constraint
/// has too many rows ([`crate::sqp::SqpError::TooManyRows`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Quantity {
    /// The model's step or its derivatives.
    Dynamics,
    /// The stage cost or its derivatives.
    StageCost,
    /// The terminal cost or its derivatives.
    TerminalCost,
    /// The value function of the backward pass (`V_x`, `V_xx`, or the `Q` blocks).
    ValueFunction,
    /// A stage constraint (of the augmented Lagrangian, or the SQP's).
    StageConstraint,
    /// A terminal constraint (of the augmented Lagrangian, or the SQP's).
    TerminalConstraint,
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quantity::Dynamics => "dynamics",
            Quantity::StageCost => "stage cost",
            Quantity::TerminalCost => "terminal cost",
            Quantity::ValueFunction => "value function",
            Quantity::StageConstraint => "stage constraint",
            Quantity::TerminalConstraint => "terminal constraint",
        })
    }
}

/// How a solve ended. Only [`Status::Converged`] is a solution to the tolerances; every other
/// status still leaves the best trajectory found in the solver (a capped real-time solve uses
/// it on purpose), and [`Solution::ensure_converged`] turns them into an error for `?`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Status {
    /// The gaps are closed and the expected reduction and the gradient are within tolerance.
    Converged,
    /// `max_iterations` ran out first.
    IterationLimit,
    /// [`Options::time_limit`] ran out first (checked after each iteration).
    TimeLimit,
    /// The observer ([`super::Solver::observe`]) asked to stop after an iteration.
    Stopped,
    /// The regularisation `mu` rose past [`Regularization::max`]: neither a positive-definite
    /// `Q_uu` nor a step that lowers the cost was found (a cost unbounded below along the
    /// trajectory, a model the local quadratic model does not describe, or tolerances below
    /// the cost's rounding). Was `Diverged`, which the trajectory need not have done.
    RegularizationLimit,
    /// The model returned a NaN or infinite value (or derivative) at the current trajectory,
    /// or the value function there is non-finite at a knot even with the largest
    /// regularisation (an overflow no `mu` cures, or NaN second derivatives); the trajectory
    /// is left at the last point where everything was finite.
    NonFinite {
        /// What was non-finite.
        what: Quantity,
        /// The knot.
        knot: usize,
    },
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Converged => f.write_str("converged"),
            Status::IterationLimit => f.write_str("iteration limit reached"),
            Status::TimeLimit => f.write_str("time limit reached"),
            Status::Stopped => f.write_str("stopped by the observer"),
            Status::RegularizationLimit => {
                f.write_str("regularization limit reached (no descent step found)")
            }
            Status::NonFinite { what, knot } => write!(f, "non-finite {what} at knot {knot}"),
        }
    }
}

/// The outcome of a solve with the numbers to check it by. The trajectory and the gains are
/// read from the solver ([`super::Solver::states`], [`super::Solver::controls`], ...).
#[derive(Debug, Clone, Copy, PartialEq)]
#[must_use = "a solve can end without converging: check `status` or call `ensure_converged`"]
#[non_exhaustive]
pub struct Solution {
    /// How it ended.
    pub status: Status,
    /// The cost of the final trajectory (stage costs plus terminal cost; with open gaps, of
    /// the infeasible trajectory).
    pub cost: f64,
    /// Iterations that took a step (a linear-quadratic problem converges after 1).
    pub iterations: usize,
    /// The expected reduction of a full step at the final trajectory.
    pub expected_reduction: f64,
    /// The largest `|Q_u|` entry (free directions) at the final trajectory.
    pub gradient: f64,
    /// The final regularisation `mu`.
    pub regularization: f64,
    /// The largest gap (infinity norm) of the final trajectory, [`super::Solver::states`]
    /// with [`super::Solver::controls`]: 0 for a rollout, and the gaps' true size when they
    /// were counted as closed by [`Options::gap_tolerance`] (at most it) and no step has been
    /// taken since.
    pub max_gap: f64,
    /// How many control components are clamped at a bound, summed over the knots, in the
    /// last backward pass.
    pub clamped: usize,
}

impl Solution {
    /// `status == Status::Converged`.
    pub fn converged(&self) -> bool {
        self.status == Status::Converged
    }

    /// The solution if it converged, else [`NotConverged`] holding it: `?` then stops at a
    /// solve that ended for any other reason (`solver.ddp(..)?.ensure_converged()?`).
    pub fn ensure_converged(self) -> Result<Self, NotConverged<Self>> {
        if self.converged() {
            Ok(self)
        } else {
            Err(NotConverged(self))
        }
    }
}

impl fmt::Display for Solution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} after {} iterations: cost {:.9e}, gradient {:.2e}, expected reduction {:.2e}, max gap {:.2e}",
            self.status,
            self.iterations,
            self.cost,
            self.gradient,
            self.expected_reduction,
            self.max_gap
        )
    }
}

/// A solve that ended with a status other than converged, as an error
/// ([`Solution::ensure_converged`], [`super::AlSolution::ensure_converged`]); it holds the
/// solution, whose trajectory is still in the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotConverged<S>(pub S);

impl<S: fmt::Display> fmt::Display for NotConverged<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the solve did not converge: {}", self.0)
    }
}

impl<S: fmt::Display + fmt::Debug> core::error::Error for NotConverged<S> {}

/// What an observer tells the solver after an iteration ([`Observer`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on iterating.
    Continue,
    /// End the solve now with [`Status::Stopped`] (the trajectory after this iteration).
    Stop,
}

/// Watches a solve: called after every iteration with that iteration's log entry (whether or
/// not [`Options::log`] records it), and may stop the solve. A closure
/// `FnMut(&IterationLog) -> Flow` is one. See [`super::Solver::observe`].
pub trait Observer {
    /// Called after each iteration.
    fn iteration(&mut self, entry: &IterationLog) -> Flow;
}

impl<F: FnMut(&IterationLog) -> Flow> Observer for F {
    fn iteration(&mut self, entry: &IterationLog) -> Flow {
        self(entry)
    }
}

/// No observer: the plain solves ([`super::Solver::ddp`], ...) build no log entry for it.
pub(crate) struct Unobserved;

impl Observer for Unobserved {
    #[inline(always)]
    fn iteration(&mut self, _: &IterationLog) -> Flow {
        Flow::Continue
    }
}

/// Where the last solve spent its work and time: how many backward passes and rollouts it
/// ran, and the wall time of each phase. The times need a clock: with the `std` feature they
/// are measured (two clock reads per phase call, tens of nanoseconds against microseconds);
/// without it they stay zero and only the counts are kept.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[non_exhaustive]
pub struct Profile {
    /// The whole solve, from the argument checks to the returned status.
    pub total: Duration,
    /// Evaluating the derivatives of the dynamics and the costs along the trajectory, once
    /// per iteration.
    pub derivatives: Duration,
    /// The backward passes, those repeated with a larger regularisation included.
    pub backward: Duration,
    /// The line searches' rollouts, each with the cost of its trial trajectory.
    pub forward: Duration,
    /// Derivative evaluations along the trajectory (one per iteration).
    pub derivative_passes: usize,
    /// Backward passes run: one per iteration plus one per regularisation increase and one per
    /// Gauss-Newton fallback ([`Options::gauss_newton_fallback`]).
    pub backward_passes: usize,
    /// DDP iterations that took the Gauss-Newton step because the second-order `Q_uu` was
    /// indefinite (counted with the passes above).
    pub gauss_newton_steps: usize,
    /// Rollouts the line searches ran (one per step length tried).
    pub rollouts: usize,
}

impl Profile {
    /// Adds `other`'s counts and times to this one (the augmented Lagrangian sums its inner
    /// solves' profiles so).
    pub fn accumulate(&mut self, other: &Profile) {
        self.total += other.total;
        self.derivatives += other.derivatives;
        self.backward += other.backward;
        self.forward += other.forward;
        self.derivative_passes += other.derivative_passes;
        self.backward_passes += other.backward_passes;
        self.gauss_newton_steps += other.gauss_newton_steps;
        self.rollouts += other.rollouts;
    }

    /// The time outside the three phases: the initial rollout and cost, the checks, the
    /// expected reductions and the bookkeeping.
    pub fn other(&self) -> Duration {
        self.total
            .saturating_sub(self.derivatives + self.backward + self.forward)
    }
}

/// A clock for [`Profile`]: `std`'s monotonic clock, or nothing without `std`.
#[derive(Clone, Copy)]
pub(crate) struct Stopwatch {
    #[cfg(feature = "std")]
    start: std::time::Instant,
}

impl Stopwatch {
    pub(crate) fn start() -> Self {
        Self {
            #[cfg(feature = "std")]
            start: std::time::Instant::now(),
        }
    }

    /// The time since [`Stopwatch::start`] (zero without `std`).
    pub(crate) fn elapsed(&self) -> Duration {
        #[cfg(feature = "std")]
        {
            self.start.elapsed()
        }
        #[cfg(not(feature = "std"))]
        {
            Duration::ZERO
        }
    }
}

/// One iteration, as the per-iteration log records it. Its `Display` is one line under
/// [`IterationLog::HEADER`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct IterationLog {
    /// The iteration (1-based).
    pub iteration: usize,
    /// The cost after the iteration.
    pub cost: f64,
    /// The expected reduction of a full step, from the backward pass of this iteration.
    pub expected_reduction: f64,
    /// The accepted step length (0 if the line search failed).
    pub step: f64,
    /// `mu` used in the backward pass.
    pub regularization: f64,
    /// The largest `|Q_u|` entry (free directions) before the step.
    pub gradient: f64,
    /// The largest gap after the iteration.
    pub max_gap: f64,
    /// Clamped control components in the backward pass.
    pub clamped: usize,
    /// Whether the step used the second-order dynamics term (DDP's step; `false` for iLQR,
    /// with open gaps, and for a Gauss-Newton fallback).
    pub second_order: bool,
}

impl IterationLog {
    /// The column header matching the `Display` line.
    pub const HEADER: &'static str =
        " iter         cost   exp. reduct.   step       reg   gradient       gaps  clamped  order";
}

impl fmt::Display for IterationLog {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:5} {:12.6e} {:14.6e} {:6.4} {:9.2e} {:10.3e} {:10.3e} {:8} {:>6}",
            self.iteration,
            self.cost,
            self.expected_reduction,
            self.step,
            self.regularization,
            self.gradient,
            self.max_gap,
            self.clamped,
            if self.second_order { "2nd" } else { "1st" }
        )
    }
}
