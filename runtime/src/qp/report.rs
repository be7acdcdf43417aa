//! What a QP solve is told ([`Options`], [`Start`]) and what it says ([`Status`],
//! [`Report`], one [`IterationLog`] per iteration).

use core::fmt;

use super::QpError;
use crate::ddp::Setting;
use crate::ddp::error::first_invalid;

/// The solver's settings; [`Options::default`] is tight enough to meet the peers at a
/// relative `1e-8` in the objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The most interior-point iterations of a solve (each one factorisation, two solves).
    pub max_iterations: usize,
    /// Solved when the largest primal residual (dynamics, constraint rows with their slacks)
    /// is at most this times `max(1, largest |f|, largest finite |bound|)`.
    pub tol_primal: f64,
    /// Solved when the largest entry of the Lagrangian's gradient is at most this times
    /// the largest of `1`, `|lx|`, `|lu|` and its two parts at the iterate, the cost's
    /// gradient `|H z + h|` and the constraints' `|M' y|` (relative, as Clarabel's and
    /// PIQP's tests are: an active bound's multiplier of 100 cannot be met to `1e-10`
    /// absolutely, its rounding alone is `1e-14` of it per product).
    pub tol_dual: f64,
    /// Solved when the duality gap `s'lambda` (the sum over all bounded sides) is at most
    /// this times `max(1, |objective|)`. The gap, not the mean `mu`, bounds how far the
    /// objective is from the optimum, and with it (by the Hessian's curvature) the
    /// controls: the peers' relative gap tolerance.
    pub tol_gap: f64,
    /// The fraction of the step to the boundary that is taken (`0 < tau < 1`); the step to
    /// the boundary is `1 - mu`-close when that is larger (so the last steps are nearly full).
    pub fraction_to_boundary: f64,
    /// Added to the diagonal of each `R_t + B_t' P B_t` (and of the free `x_0`'s `P_0`) in
    /// the Newton matrix only, so the converged point is unchanged; keeps the Riccati
    /// factorisation defined where a control has neither cost nor bound (and makes an
    /// unbounded direction show as a long step, which the dual infeasibility test reads).
    /// When a factorisation fails nonetheless (rounding near the boundary, where barrier
    /// weights span many orders of magnitude), it is retried with 100 times more, up to
    /// `1e-6` times the dual scale; a `Q_uu` still not positive definite then is
    /// [`Status::NotConvex`].
    pub regularization: f64,
    /// The relative threshold of both infeasibility certificates (see [`Status`]).
    pub tol_infeasible: f64,
    /// With [`Start::PrimalDual`], slacks and multipliers are raised to at least this
    /// (an interior point needs them positive, and a warm start from a converged solve has
    /// inactive multipliers at nearly zero).
    pub warm_floor: f64,
    /// The most rounds of iterative refinement of each corrector step (0: none). Near the
    /// solution the barrier weights of active rows reach `1 / mu` (1e14 and more at tight
    /// tolerances) and the Riccati solve's rounding through them leaves a residual in the
    /// Newton equations that a full step carries into the next iterate's dual residual; a
    /// round computes that residual from the unfactorised data and solves for its correction
    /// with the same factor (HPIPM's `itref`). Rounds run only while the residual is above a
    /// tenth of the tolerances (and above a thousandth of the iterate's own residuals), stop
    /// when one does not lower it, and are skipped without computing the residual while a
    /// bound on the solve's rounding (`eps` times the largest weight times the step) is below
    /// that; [`IterationLog::refinements`] counts them.
    pub refinement: usize,
    /// Once `mu` is at its floor (where the corrector stops aiming lower), a solve that has not
    /// improved its distance to the tolerances (the largest of the three residuals relative to
    /// its tolerance) for this many iterations is [`Status::Stalled`], with the best iterate
    /// of that phase in the workspace. At least 1.
    pub stall_iterations: usize,
    /// Keep the per-iteration log ([`super::Qp::log`]).
    pub log: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tol_primal: 1e-10,
            tol_dual: 1e-10,
            tol_gap: 1e-10,
            fraction_to_boundary: 0.995,
            regularization: 1e-12,
            tol_infeasible: 1e-8,
            warm_floor: 1e-3,
            refinement: 3,
            stall_iterations: 5,
            log: true,
        }
    }
}

impl Options {
    pub(crate) fn check(&self) -> Result<(), QpError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let tolerance = "finite and > 0";
        let checks = [
            (
                self.max_iterations > 0,
                Setting::MaxIterations,
                "at least 1",
            ),
            (positive(self.tol_primal), Setting::TolPrimal, tolerance),
            (positive(self.tol_dual), Setting::TolDual, tolerance),
            (positive(self.tol_gap), Setting::TolGap, tolerance),
            (
                self.fraction_to_boundary > 0.0 && self.fraction_to_boundary < 1.0,
                Setting::FractionToBoundary,
                "in (0, 1)",
            ),
            (
                self.regularization.is_finite() && self.regularization >= 0.0,
                Setting::Regularization,
                "finite and >= 0",
            ),
            (
                positive(self.tol_infeasible),
                Setting::TolInfeasible,
                tolerance,
            ),
            (positive(self.warm_floor), Setting::WarmFloor, tolerance),
            (
                self.stall_iterations > 0,
                Setting::StallIterations,
                "at least 1",
            ),
        ];
        first_invalid(checks, |option, requirement| QpError::InvalidOption {
            option,
            requirement,
        })
    }
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// States and controls zero (the fixed `x0` at knot 0), slacks from them (at least 1),
    /// multipliers 1.
    Cold,
    /// The states and controls in the workspace (the last solution, or what
    /// [`super::Qp::states_mut`] / [`super::Qp::controls_mut`] wrote); slacks and
    /// multipliers as [`Start::Cold`].
    Primal,
    /// The whole iterate in the workspace: states, controls, costates, slacks and
    /// multipliers (the last solve's, shifted or not), slacks and multipliers raised to
    /// [`Options::warm_floor`].
    PrimalDual,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Status {
    /// The tolerances of [`Options`] are met.
    Solved,
    /// A Farkas certificate: multipliers `y = (pi, lambda) != 0` with the constraints'
    /// transpose `M' y` small and the bound value negative, so no point meets the
    /// constraints. Both numbers are divided by `|y|_inf`.
    PrimalInfeasible {
        /// `|M' y|_inf / |y|_inf` (at most [`Options::tol_infeasible`]).
        residual: f64,
        /// `(-sum pi_{t+1}' f_t + sum lambda_upper' g_upper - sum lambda_lower' g_lower) / |y|_inf`
        /// (at most `-tol_infeasible`; the fixed `x0` enters through `f_0`).
        farkas: f64,
    },
    /// A ray `d != 0` of the constraints' recession cone along which the cost falls without
    /// bound: `H d = 0`, `M d = 0`, `h' d < 0`. Numbers divided by `|d|_inf`.
    DualInfeasible {
        /// `max(|H d|_inf, |M d|_inf, the bound rows' violation of the cone) / |d|_inf`.
        residual: f64,
        /// `h' d / |d|_inf` (at most `-tol_infeasible`).
        slope: f64,
    },
    /// [`Options::max_iterations`] reached first. If `mu` had reached its floor by then, the
    /// workspace holds the best iterate since (as [`Status::Stalled`]), else the last.
    IterationLimit,
    /// No progress is possible: `mu` is at its floor and for
    /// [`Options::stall_iterations`] iterations the distance to the tolerances did not
    /// improve on its best (the rounding of the data and of the Newton solve is above the
    /// tolerances asked for). The workspace holds that best iterate, the report its
    /// residuals.
    Stalled {
        /// The iteration of the iterate returned.
        iteration: usize,
    },
    /// A Riccati step met a `R_t + B_t' P B_t` (or a free `x_0`'s `P_0`) that is not positive
    /// definite at knot `knot`: the QP is not convex there.
    NotConvex {
        /// The knot.
        knot: usize,
    },
    /// A residual became NaN or infinite (data of extreme scale).
    NonFinite,
}

/// One interior-point iteration, as [`super::Qp::log`] keeps it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct IterationLog {
    /// The iteration, from 0 (the starting point's residuals).
    pub iteration: usize,
    /// The objective at the iterate.
    pub cost: f64,
    /// The mean complementarity `s'lambda / m` at the iterate.
    pub mu: f64,
    /// The largest primal residual at the iterate.
    pub primal: f64,
    /// The largest dual residual at the iterate.
    pub dual: f64,
    /// The predictor's step length (0 at the last row, where no step is taken).
    pub alpha_affine: f64,
    /// Mehrotra's centring `sigma = (mu_affine / mu)^3`.
    pub sigma: f64,
    /// The step length taken.
    pub alpha: f64,
    /// The rounds of iterative refinement kept on that step's corrector
    /// ([`Options::refinement`]).
    pub refinements: usize,
}

/// The outcome of a solve (the solution itself stays in the workspace: [`super::Qp::states`],
/// [`super::Qp::controls`], the multipliers).
#[derive(Debug, Clone, Copy, PartialEq)]
#[must_use = "a QP solve can end infeasible or at its iteration limit: check `status`"]
#[non_exhaustive]
pub struct Report {
    /// How it ended.
    pub status: Status,
    /// Iterations taken (factorisations).
    pub iterations: usize,
    /// The objective at the final iterate.
    pub cost: f64,
    /// The largest primal residual at the final iterate.
    pub primal: f64,
    /// The largest dual residual at the final iterate.
    pub dual: f64,
    /// The final mean complementarity.
    pub mu: f64,
}

impl Report {
    /// `status == Status::Solved`.
    pub fn solved(&self) -> bool {
        self.status == Status::Solved
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Solved => f.write_str("solved"),
            Status::PrimalInfeasible { residual, farkas } => write!(
                f,
                "primal infeasible (Farkas certificate: residual {residual:.2e}, bound {farkas:.2e})"
            ),
            Status::DualInfeasible { residual, slope } => write!(
                f,
                "dual infeasible (unbounded ray: residual {residual:.2e}, slope {slope:.2e})"
            ),
            Status::IterationLimit => f.write_str("iteration limit reached"),
            Status::Stalled { iteration } => write!(
                f,
                "stalled at the rounding floor (best iterate, from iteration {iteration}, returned)"
            ),
            Status::NotConvex { knot } => write!(f, "not convex at knot {knot}"),
            Status::NonFinite => f.write_str("non-finite residual"),
        }
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} after {} iterations: cost {:.9e}, primal {:.2e}, dual {:.2e}, mu {:.2e}",
            self.status, self.iterations, self.cost, self.primal, self.dual, self.mu
        )
    }
}
