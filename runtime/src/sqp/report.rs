//! What an SQP solve is told ([`Options`], [`Hessian`]) and what it says ([`Status`],
//! [`Solution`], one [`IterationLog`] per iteration).

use core::fmt;

use super::SqpError;
use crate::ddp::error::first_invalid;
use crate::ddp::{NotConverged, Quantity, Setting};
use crate::qp;

/// Which Hessian of the Lagrangian the QP gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hessian {
    /// The costs' exact Hessians plus the dynamics' `lambda`-Hessian weighted by the
    /// dynamics multipliers (the exact Lagrangian Hessian but for the constraints'
    /// curvature, which the first-order constraint traits do not give: exact for linear
    /// constraints such as bounds and tracks). Needs
    /// [`crate::model::SecondOrderDynamics`].
    Exact,
    /// The costs' Hessians only (Gauss-Newton; with costs wrapped in
    /// [`crate::ddp::GaussNewton`], the residual Gauss-Newton `J' W J`). Any
    /// [`crate::model::Dynamics`].
    GaussNewton,
}

/// The settings of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The most SQP iterations (QP solves with their line search).
    pub max_iterations: usize,
    /// Converged when the largest entry of the Lagrangian's gradient is at most this times
    /// `max(1, largest multiplier)` ...
    pub tol_stationarity: f64,
    /// ... the largest violation (dynamics defects, `x0 - x_0`, constraint rows, bounds) at
    /// most this (absolute) ...
    pub tol_primal: f64,
    /// ... and the largest `|multiplier * slack|` of an inequality side at most this.
    pub tol_complementarity: f64,
    /// Armijo's fraction of the merit's directional derivative a step must achieve, in
    /// (0, 1/2).
    pub armijo: f64,
    /// The step-length factor per rejected trial, in (0, 1).
    pub shrink: f64,
    /// The shortest step tried before the solve ends [`Status::LineSearchFailed`].
    pub min_step: f64,
    /// The l1 merit's penalty is raised to at least this factor times the largest QP
    /// multiplier (> 1: then the QP step is a descent direction of the merit).
    pub penalty_margin: f64,
    /// When a QP's Riccati factorisation finds it not convex ([`qp::Status::NotConvex`]):
    /// with [`Hessian::Exact`] the iteration's QP gets the Gauss-Newton Hessian instead;
    /// if that is not convex either (or with [`Hessian::GaussNewton`]), `delta I` is added to every stage's `[Q S'; S R]` and the terminal `Q`, `delta`
    /// starting at this times `max(1, largest Hessian entry)` ...
    pub shift_initial: f64,
    /// ... and growing by this factor per retry ...
    pub shift_factor: f64,
    /// ... up to this times the scale, beyond which the solve ends [`Status::Qp`] with the
    /// QP's [`qp::Status::NotConvex`].
    pub shift_max: f64,
    /// When a QP is infeasible (the linearised constraints have no common point), its
    /// violated constraints (defects, the initial gap, violated bounds and rows) are scaled
    /// by this factor and it is solved again, repeatedly (Vardi's relaxation: the step then
    /// removes that fraction of the violation; at a small enough fraction the zero step is
    /// feasible) ...
    pub relaxation: f64,
    /// ... while the fraction stays at least this; below it the solve ends [`Status::Qp`]
    /// with the QP's infeasibility certificate.
    pub min_relaxation: f64,
    /// The Levenberg (proximal) term `(mu / 2) |dz|^2` in the QP's cost: when the line search
    /// would cut a step below this length, `mu` grows and the QP is solved again (the QP
    /// model was trusted too far: on the rocket, steps of several radians in the thrust
    /// angle) ...
    pub proximal_cut: f64,
    /// ... from this value (0 disables the term) ...
    pub proximal_min: f64,
    /// ... by this factor per retry, up to ...
    pub proximal_max: f64,
    /// ... this; after a full step it shrinks by `proximal_factor`, to zero below
    /// `proximal_min` (the term vanishes near a solution: the rate is Newton's).
    pub proximal_factor: f64,
    /// When the full step fails the merit test, first try a second-order correction: the
    /// QP solved once more with its constants shifted by the constraints' values at the
    /// trial point (their curvature, which the linearisation missed), its step taken whole
    /// if it passes the same test, else the ordinary backtracking on the first step
    /// (against the Maratos effect: the l1 merit rejecting full steps near a solution).
    /// The log's `soc` column says when it was taken ([`Solution::corrections`]). Tried
    /// only on the exact Hessian's QP (with [`Hessian::Exact`], not on its Gauss-Newton
    /// fallback) and when the full step did not lower the violation. Off by default: it
    /// takes the pendulum with a soft rate bound priced at ten times its multiplier from
    /// 100 iterations without converging (steps cut to 1/64) to 35, and that bound at 1.5
    /// times from 52 to 37, but the same bound at a tenth of its multiplier from 24 to 36;
    /// the rocket (25), the cart-pole track (9) and the swing-up (23) keep their counts.
    pub second_order_correction: bool,
    /// The options of every QP solve.
    pub qp: qp::Options,
    /// Keep an [`IterationLog`] per iteration ([`super::Sqp::log`]).
    pub log: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tol_stationarity: 1e-8,
            tol_primal: 1e-10,
            tol_complementarity: 1e-9,
            armijo: 1e-4,
            shrink: 0.5,
            min_step: 1e-8,
            penalty_margin: 1.5,
            shift_initial: 1e-8,
            shift_factor: 10.0,
            shift_max: 1e8,
            relaxation: 0.25,
            min_relaxation: 1e-4,
            proximal_cut: 0.01,
            proximal_min: 1e-4,
            proximal_max: 1e8,
            proximal_factor: 10.0,
            second_order_correction: false,
            qp: qp::Options {
                log: false,
                ..qp::Options::default()
            },
            log: true,
        }
    }
}

impl Options {
    pub(crate) fn validate(&self) -> Result<(), SqpError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let tolerance = "finite and > 0";
        let checks = [
            (
                self.max_iterations > 0,
                Setting::MaxIterations,
                "at least 1",
            ),
            (
                positive(self.tol_stationarity),
                Setting::TolStationarity,
                tolerance,
            ),
            (positive(self.tol_primal), Setting::TolPrimal, tolerance),
            (
                positive(self.tol_complementarity),
                Setting::TolComplementarity,
                tolerance,
            ),
            (
                self.armijo > 0.0 && self.armijo < 0.5,
                Setting::Armijo,
                "in (0, 0.5)",
            ),
            (
                self.shrink > 0.0 && self.shrink < 1.0,
                Setting::Shrink,
                "in (0, 1)",
            ),
            (
                positive(self.min_step) && self.min_step <= 1.0,
                Setting::MinStep,
                "in (0, 1]",
            ),
            (
                self.penalty_margin.is_finite() && self.penalty_margin > 1.0,
                Setting::PenaltyMargin,
                "finite and > 1",
            ),
            (
                positive(self.shift_initial)
                    && self.shift_factor.is_finite()
                    && self.shift_factor > 1.0
                    && self.shift_max.is_finite()
                    && self.shift_max >= self.shift_initial,
                Setting::Shift,
                "need 0 < shift_initial <= shift_max finite and shift_factor > 1",
            ),
            (
                self.relaxation > 0.0
                    && self.relaxation < 1.0
                    && self.min_relaxation > 0.0
                    && self.min_relaxation <= 1.0,
                Setting::Relaxation,
                "relaxation in (0, 1) and min_relaxation in (0, 1]",
            ),
            (
                self.proximal_cut > 0.0
                    && self.proximal_cut <= 1.0
                    && self.proximal_min >= 0.0
                    && self.proximal_max.is_finite()
                    && self.proximal_max >= self.proximal_min
                    && self.proximal_factor.is_finite()
                    && self.proximal_factor > 1.0,
                Setting::Proximal,
                "need proximal_cut in (0, 1], 0 <= proximal_min <= proximal_max finite, proximal_factor > 1",
            ),
        ];
        first_invalid(checks, |option, requirement| SqpError::InvalidOption {
            option,
            requirement,
        })?;
        self.qp.check()?;
        Ok(())
    }
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Status {
    /// The KKT residuals are within [`Options`]' tolerances.
    Converged,
    /// [`Options::max_iterations`] ran out first.
    IterationLimit,
    /// A QP did not solve: infeasible linearised constraints even relaxed to
    /// [`Options::min_relaxation`] (with the QP's Farkas certificate), unbounded, its iteration limit, or not convex even at the largest shift.
    Qp {
        /// The QP's status.
        status: qp::Status,
        /// The SQP iteration whose QP it was (1-based).
        iteration: usize,
    },
    /// No step length down to [`Options::min_step`] decreased the merit enough.
    LineSearchFailed,
    /// The model (dynamics, a cost, a constraint, or a derivative) returned NaN or infinity
    /// at the current iterate; the iterate is left at the last finite one.
    NonFinite {
        /// [`Quantity::Dynamics`], [`Quantity::StageCost`], [`Quantity::TerminalCost`],
        /// [`Quantity::StageConstraint`] or [`Quantity::TerminalConstraint`].
        what: Quantity,
        /// The knot.
        knot: usize,
    },
}

/// The outcome of a solve. The trajectory and multipliers are read from the workspace
/// ([`super::Sqp::states`], [`super::Sqp::controls`], [`super::Sqp::costates`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[must_use = "a solve can end without converging: check `status` or call `ensure_converged`"]
#[non_exhaustive]
pub struct Solution {
    /// How it ended.
    pub status: Status,
    /// The objective of the final iterate: stage plus terminal cost, plus the price of soft
    /// bounds' violations ([`super::Problem::with_soft_state_bounds`]).
    pub cost: f64,
    /// SQP iterations that took a step.
    pub iterations: usize,
    /// Interior-point iterations over all QP solves.
    pub qp_iterations: usize,
    /// The largest violation at the final iterate: defects, `x0 - x_0`, constraint rows,
    /// hard bounds (a soft bound's violation is priced in `cost` instead).
    pub violation: f64,
    /// The largest entry of the Lagrangian's gradient at the final iterate.
    pub stationarity: f64,
    /// The largest `|multiplier * slack|` at the final iterate.
    pub complementarity: f64,
    /// The l1 merit's final penalty.
    pub penalty: f64,
    /// Iterations whose QP was convexified by a shift.
    pub convexified: usize,
    /// Iterations that took the second-order corrected step
    /// ([`Options::second_order_correction`]).
    pub corrections: usize,
}

impl Solution {
    /// `status == Status::Converged`.
    pub fn converged(&self) -> bool {
        self.status == Status::Converged
    }

    /// The solution if it converged, else [`NotConverged`] holding it, as the DDP solver's
    /// ([`crate::ddp::Solution::ensure_converged`]): `sqp.solve(..)?.ensure_converged()?`.
    pub fn ensure_converged(self) -> Result<Self, NotConverged<Self>> {
        if self.converged() {
            Ok(self)
        } else {
            Err(NotConverged(self))
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Converged => f.write_str("converged"),
            Status::IterationLimit => f.write_str("iteration limit reached"),
            Status::Qp { status, iteration } => {
                write!(f, "the QP of iteration {iteration} failed: {status}")
            }
            Status::LineSearchFailed => {
                f.write_str("line search failed (no step decreased the merit enough)")
            }
            Status::NonFinite { what, knot } => write!(f, "non-finite {what} at knot {knot}"),
        }
    }
}

impl fmt::Display for Solution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} after {} iterations ({} QP iterations): cost {:.9e}, violation {:.2e}, stationarity {:.2e}, complementarity {:.2e}",
            self.status,
            self.iterations,
            self.qp_iterations,
            self.cost,
            self.violation,
            self.stationarity,
            self.complementarity
        )
    }
}

/// One SQP iteration, as the log records it; its `Display` is one line under
/// [`IterationLog::HEADER`]. The residuals are those at the iterate the step starts from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationLog {
    /// The iteration (1-based).
    pub iteration: usize,
    /// The cost after the step.
    pub cost: f64,
    /// The largest violation before the step.
    pub violation: f64,
    /// The largest entry of the Lagrangian's gradient before the step.
    pub stationarity: f64,
    /// The largest `|multiplier * slack|` before the step.
    pub complementarity: f64,
    /// The QP step's largest entry `|dz|_inf`.
    pub step: f64,
    /// The step length accepted.
    pub alpha: f64,
    /// The QP's interior-point iterations (over its retries, if convexified).
    pub qp_iterations: usize,
    /// The merit's penalty.
    pub penalty: f64,
    /// The shift `delta` added to the Hessian (0: the QP was convex as it was).
    pub shift: f64,
    /// The Levenberg term's weight `mu` in the QP of the accepted step
    /// ([`Options::proximal_cut`]; 0: none).
    pub proximal: f64,
    /// The fraction of the violation the QP's constraints asked to remove (1: all; less
    /// when the linearisation was infeasible and relaxed, [`Options::relaxation`]).
    pub relaxation: f64,
    /// Whether the QP had the Gauss-Newton Hessian because the exact one was not convex
    /// ([`Hessian::Exact`] only).
    pub gauss_newton: bool,
    /// Whether the step taken is the second-order corrected one
    /// ([`Options::second_order_correction`]; then `alpha` is 1).
    pub second_order: bool,
}

impl IterationLog {
    /// The column header matching the `Display` line.
    pub const HEADER: &'static str = " iter         cost   violation  stationary  complement       step   alpha  qp it   penalty     shift  levenberg  relax  soc  hessian";
}

impl fmt::Display for IterationLog {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:5} {:12.6e} {:11.3e} {:11.3e} {:11.3e} {:10.3e} {:7.4} {:6} {:9.2e} {:9.2e} {:10.2e} {:6.0e}  {:3}  {}",
            self.iteration,
            self.cost,
            self.violation,
            self.stationarity,
            self.complementarity,
            self.step,
            self.alpha,
            self.qp_iterations,
            self.penalty,
            self.shift,
            self.proximal,
            self.relaxation,
            if self.second_order { "yes" } else { "no" },
            if self.gauss_newton {
                "gauss-newton"
            } else {
                "exact"
            }
        )
    }
}
