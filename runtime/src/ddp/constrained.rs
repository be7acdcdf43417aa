//! State and terminal constraints by an augmented-Lagrangian outer loop around the iLQR / DDP
//! [`Solver`], as ALTRO does (Howell, Jackson & Manchester 2019).
//!
//! The constraints are [`StageConstraint`] `c(x_t, u_t, t)` (`NC` rows, knots `0 .. T-1`)
//! and [`TerminalConstraint`] `c_T(x_T)` (`NCT` rows), each row an equality `c_i = 0` or an
//! inequality `c_i <= 0` ([`ConstraintKind`]). Control bounds stay with the inner solver's
//! box QP ([`super::Problem::with_bounds`]).
//!
//! # The outer loop
//!
//! With multipliers `lambda` (one per row and knot) and a penalty `rho` (one for all rows:
//! ALTRO keeps one per constraint; a single one keeps the schedule and the log simple, and
//! the multipliers do the per-row work), every row adds the Powell-Hestenes-Rockafellar term
//! to the cost of its knot:
//!
//! ```text
//! equality:    lambda c + rho/2 c^2                          gradient (lambda + rho c) c'
//! inequality:  (max(0, lambda + rho c)^2 - lambda^2) / (2 rho)  gradient max(0, lambda + rho c) c'
//! ```
//!
//! (an inequality is penalised like an equality while `lambda + rho c > 0`, its active set,
//! and is constant otherwise; the term is once continuously differentiable, so the inner line
//! search sees a smooth cost). Its Hessian is taken Gauss-Newton, `rho c'_z c_z` over the
//! active rows (the second derivatives of `c` are left out, as ALTRO does), and added to the
//! cost Hessians by the wrappers [`AugmentedStageCost`] and [`AugmentedTerminalCost`], so the
//! inner solve is the unchanged [`Solver::ilqr`] or [`Solver::ddp`] on a wrapped cost. Each
//! outer iteration
//!
//! 1. solves the inner problem from the previous trajectory: while the constraints are
//!    violated to [`AlOptions::loose_reduction_tolerance`] and a gradient tolerance of
//!    [`AlOptions::loose_gradient_tolerance`] or a tenth of the previous violation,
//!    whichever is smaller (loose at first, tightening with the violation, so that the inner
//!    solve after a multiplier update still moves, below the tight tolerance if the
//!    violation is below ten times it: an inner solve stopped by the tight gradient
//!    tolerance before its first step would leave the outer loop only raising `rho`), and to [`AlOptions::inner`]'s own
//!    (tight) tolerances once the previous outer iteration met
//!    [`AlOptions::constraint_tolerance`];
//! 2. updates the multipliers to `lambda <- lambda + rho c` (equalities) and
//!    `lambda <- max(0, lambda + rho c)` (inequalities), which is the gradient coefficient
//!    above, i.e. the multiplier for which the inner solution is stationary;
//! 3. multiplies `rho` by [`AlOptions::penalty_factor`] if the largest violation did not drop
//!    below [`AlOptions::violation_decrease`] times the previous one.
//!
//! It stops as [`AlStatus::Converged`] after a tight inner solve (or a loose one whose last
//! backward pass already met the tight tolerances) that converged with the
//! largest violation at most [`AlOptions::constraint_tolerance`]; as [`AlStatus::Infeasible`]
//! when `rho` should grow beyond [`AlOptions::max_penalty`]; as [`AlStatus::IterationLimit`]
//! after [`AlOptions::max_outer_iterations`]; and with the inner status
//! ([`AlStatus::Inner`]) if an inner solve diverged or met a non-finite value.
//!
//! A solve starts from zero multipliers and [`AlOptions::initial_penalty`] unless
//! [`AlOptions::multipliers`] keeps those of the last solve ([`MultiplierStart`]; a receding
//! horizon shifts them by one knot first, [`AlSolver::shift_multipliers`]); the
//! multipliers it ends with are [`AlSolver::multipliers`] and
//! [`AlSolver::terminal_multipliers`] (estimates of the Lagrange multipliers, `>= 0` for
//! inequalities, zero where an inequality is inactive).
//!
//! # iLQR and DDP here
//!
//! A problem whose objective lives only in the terminal cost (the rocket of the examples
//! maximises the final radius, `lf = -r`, with no stage cost) gives Gauss-Newton iLQR no
//! curvature along the trajectory except the penalty's `rho c_x' c_x` at the end: `Q_uu` is
//! `F_u' V_xx F_u` alone, the curvature of the dynamics weighted by the co-state is missing,
//! and the steps are poor. DDP adds the Hessian of `V_x' F`, which is that curvature. On the
//! rocket (`examples/examples/rocket.rs`) the loop around DDP converges in 13 outer and 42
//! DDP iterations; around Gauss-Newton iLQR every inner solve ends at its iteration limit,
//! and with 500 iterations per inner solve the loop ends [`AlStatus::Infeasible`] after
//! 3,733 of them, still 1e-4 from the orbit conditions.
//!
//! # Errors and statuses
//!
//! Options out of range (a penalty `<= 0` or NaN, a factor `<= 1`, `max_penalty <
//! initial_penalty`, a constraint tolerance `<= 0`, no outer iteration, ...) are
//! [`DdpError::InvalidOption`], and the inner solver's input checks (horizon, warm-start
//! lengths, NaN `x0`, states, controls or bounds) its [`DdpError`]s, before any work. A
//! constraint that evaluates to NaN or infinity is, like a model that does, a status:
//! [`AlStatus::NonFinite`] naming the constraint and the knot.
//!
//! # Allocation
//!
//! [`AlSolver::new`] allocates the inner [`Solver`], the multipliers and the trajectory the
//! next outer iteration starts from; a solve allocates nothing (with [`AlOptions::log`], the
//! outer log reserves its capacity once per solve). [`AlSolver::fixed`] keeps all of it
//! inline ([`Fixed`] storage, as [`Solver::fixed`]): no allocation at all, so it runs without
//! `std` and `alloc`, its outer log keeping the last outer iteration. The iLQR-or-DDP choice
//! is a [`Method`] ([`AlSolver::solve`]), as for [`Solver::solve`]; [`AlSolver::ilqr`] also
//! takes dynamics without second-order derivatives.
//!
//! ```
//! use costate::ddp::{AlOptions, AlSolver, Problem, WarmStart};
//! use costate::model::{
//!     ConstraintKind, LinearDynamics, QuadraticCost, QuadraticTerminalCost, TerminalConstraint,
//!     Unconstrained,
//! };
//! use nalgebra::{matrix, vector, SMatrix, SVector};
//!
//! /// The final position must be 1.
//! struct Reach;
//! impl TerminalConstraint<2, 1> for Reach {
//!     fn kinds(&self) -> [ConstraintKind; 1] { [ConstraintKind::Equality] }
//!     fn value(&self, x: &SVector<f64, 2>) -> SVector<f64, 1> { vector![x[0] - 1.0] }
//!     fn jacobian(&self, x: &SVector<f64, 2>, cx: &mut SMatrix<f64, 1, 2>) -> SVector<f64, 1> {
//!         *cx = matrix![1.0, 0.0];
//!         self.value(x)
//!     }
//! }
//!
//! let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
//! let cost = QuadraticCost::new(SMatrix::identity() * 0.01, SMatrix::identity() * 0.1);
//! let terminal = QuadraticTerminalCost::new(SMatrix::zeros(), SVector::zeros());
//! let mut solver = AlSolver::<2, 1, 0, 1>::new(50);
//! let us = vec![SVector::zeros(); 50];
//! let sol = solver.ddp(
//!     &Problem::new(&m, &cost, &terminal).with_constraints(&Unconstrained, &Reach),
//!     &vector![0.0, 0.0],
//!     WarmStart::Controls(&us),
//!     &AlOptions::default(),
//! )?;
//! assert!(sol.converged() && sol.violation <= 1e-8);
//! assert!((solver.solver().states()[50][0] - 1.0).abs() <= 1e-8);
//! # Ok::<(), costate::ddp::DdpError>(())
//! ```

use core::fmt;

use nalgebra::{SMatrix, SVector};

use super::DdpError;
use super::error::Setting;
use super::report::{NotConverged, Options, Profile, Quantity, Solution, Status};
use super::solver::{ControlBounds, Method, Problem, Solver, WarmStart};
#[cfg(feature = "std")]
use super::storage::Heap;
use super::storage::{Fixed, IterationRecord, Storage};
use crate::model::{
    ConstraintKind, Dynamics, MaybeSecondOrder, SecondOrderDynamics, StageConstraint, StageCost,
    StageDerivatives, TerminalConstraint, TerminalCost, TerminalDerivatives,
};

/// A [`Problem`] with stage and terminal constraints, built by [`Problem::with_constraints`].
#[derive(Debug, Clone, Copy)]
pub struct ConstrainedProblem<'a, M, C, T, K, KT, const NU: usize> {
    /// The unconstrained problem (dynamics, costs, control bounds).
    pub problem: Problem<'a, M, C, T, NU>,
    /// The stage constraint `c(x_t, u_t, t)`.
    pub stage: &'a K,
    /// The terminal constraint `c_T(x_T)`.
    pub terminal: &'a KT,
}

impl<'a, M, C, T, const NU: usize> Problem<'a, M, C, T, NU> {
    /// The same problem with a stage and a terminal constraint (use
    /// [`crate::model::Unconstrained`] for the one there is not), solved by [`AlSolver`].
    pub fn with_constraints<K, KT>(
        self,
        stage: &'a K,
        terminal: &'a KT,
    ) -> ConstrainedProblem<'a, M, C, T, K, KT, NU> {
        ConstrainedProblem {
            problem: self,
            stage,
            terminal,
        }
    }
}

/// The augmented-Lagrangian terms of one constraint block at one point: the added cost, the
/// gradient coefficients (the updated multipliers) and the Gauss-Newton weights per row.
fn penalty_terms<const NC: usize>(
    kinds: &[ConstraintKind; NC],
    c: &SVector<f64, NC>,
    lambda: &SVector<f64, NC>,
    rho: f64,
) -> (f64, SVector<f64, NC>, SVector<f64, NC>) {
    let (mut value, mut g, mut w) = (0.0, SVector::zeros(), SVector::zeros());
    for i in 0..NC {
        let s = lambda[i] + rho * c[i];
        if kinds[i] == ConstraintKind::Equality || s > 0.0 {
            value += lambda[i] * c[i] + 0.5 * rho * c[i] * c[i];
            g[i] = s;
            w[i] = rho;
        } else {
            value -= 0.5 * lambda[i] * lambda[i] / rho;
        }
    }
    (value, g, w)
}

/// Scales row `i` of `m` by `w[i]`.
fn scale_rows<const R: usize, const C: usize>(
    w: &SVector<f64, R>,
    m: &SMatrix<f64, R, C>,
) -> SMatrix<f64, R, C> {
    let mut out = *m;
    for i in 0..R {
        out.row_mut(i).scale_mut(w[i]);
    }
    out
}

/// A stage cost plus the augmented-Lagrangian terms of a stage constraint (see the module
/// docs), with Gauss-Newton curvature of the penalty: what the inner solve of [`AlSolver`]
/// minimises. A knot without a multiplier (`t >= multipliers.len()`) uses zero.
#[derive(Debug, Clone, Copy)]
pub struct AugmentedStageCost<'a, C, K, const NC: usize> {
    /// The user's stage cost.
    pub cost: &'a C,
    /// The constraint.
    pub constraint: &'a K,
    /// The multipliers `lambda_t`, one per knot.
    pub multipliers: &'a [SVector<f64, NC>],
    /// The penalty `rho` (> 0).
    pub penalty: f64,
}

impl<'a, C, K, const NC: usize> AugmentedStageCost<'a, C, K, NC> {
    fn multiplier(&self, t: usize) -> SVector<f64, NC> {
        self.multipliers
            .get(t)
            .copied()
            .unwrap_or_else(SVector::zeros)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, C, K> StageCost<NX, NU>
    for AugmentedStageCost<'_, C, K, NC>
where
    C: StageCost<NX, NU>,
    K: StageConstraint<NX, NU, NC>,
{
    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64 {
        let c = self.constraint.value(t, x, u);
        let kinds = self.constraint.kinds();
        self.cost.value(t, x, u) + penalty_terms(&kinds, &c, &self.multiplier(t), self.penalty).0
    }

    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        let l = self.cost.derivatives(t, x, u, d);
        let (mut cx, mut cu) = (SMatrix::zeros(), SMatrix::zeros());
        let c = self.constraint.jacobians(t, x, u, &mut cx, &mut cu);
        let kinds = self.constraint.kinds();
        let (p, g, w) = penalty_terms(&kinds, &c, &self.multiplier(t), self.penalty);
        let (wcx, wcu) = (scale_rows(&w, &cx), scale_rows(&w, &cu));
        d.lx += cx.tr_mul(&g);
        d.lu += cu.tr_mul(&g);
        d.lxx += cx.tr_mul(&wcx);
        d.lux += cu.tr_mul(&wcx);
        d.luu += cu.tr_mul(&wcu);
        l + p
    }
}

/// A terminal cost plus the augmented-Lagrangian terms of a terminal constraint, with
/// Gauss-Newton curvature of the penalty.
#[derive(Debug, Clone, Copy)]
pub struct AugmentedTerminalCost<'a, T, K, const NC: usize> {
    /// The user's terminal cost.
    pub cost: &'a T,
    /// The constraint.
    pub constraint: &'a K,
    /// The multipliers `lambda_T`.
    pub multipliers: SVector<f64, NC>,
    /// The penalty `rho` (> 0).
    pub penalty: f64,
}

impl<const NX: usize, const NC: usize, T, K> TerminalCost<NX>
    for AugmentedTerminalCost<'_, T, K, NC>
where
    T: TerminalCost<NX>,
    K: TerminalConstraint<NX, NC>,
{
    fn value(&self, x: &SVector<f64, NX>) -> f64 {
        let c = self.constraint.value(x);
        let kinds = self.constraint.kinds();
        self.cost.value(x) + penalty_terms(&kinds, &c, &self.multipliers, self.penalty).0
    }

    fn derivatives(&self, x: &SVector<f64, NX>, d: &mut TerminalDerivatives<NX>) -> f64 {
        let l = self.cost.derivatives(x, d);
        let mut cx = SMatrix::zeros();
        let c = self.constraint.jacobian(x, &mut cx);
        let kinds = self.constraint.kinds();
        let (p, g, w) = penalty_terms(&kinds, &c, &self.multipliers, self.penalty);
        d.lx += cx.tr_mul(&g);
        d.lxx += cx.tr_mul(&scale_rows(&w, &cx));
        l + p
    }
}

/// Options of a constrained solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlOptions {
    /// The options of every inner solve: its tolerances are the tight ones of the final inner
    /// solves, its `max_iterations` caps each inner solve, and its `log` records the last
    /// inner solve's log ([`Solver::log`] through [`AlSolver::solver`]).
    pub inner: Options,
    /// The inner `reduction_tolerance` while the constraints are violated (at least the tight
    /// one).
    pub loose_reduction_tolerance: f64,
    /// The inner `gradient_tolerance` while the constraints are violated, lowered to a tenth of
    /// the previous violation when that is smaller: so below the tight one once the violation
    /// is below ten times it (a loose solve must still move after a multiplier update; see
    /// the module docs).
    pub loose_gradient_tolerance: f64,
    /// The largest violation accepted (`|c_i|` for equalities, `max(0, c_i)` for
    /// inequalities), > 0.
    pub constraint_tolerance: f64,
    /// `rho` at the first outer iteration, > 0.
    pub initial_penalty: f64,
    /// The growth factor `phi` of `rho`, > 1.
    pub penalty_factor: f64,
    /// The largest `rho`: a violation that still does not drop at it ends the solve as
    /// [`AlStatus::Infeasible`].
    pub max_penalty: f64,
    /// `rho` grows unless the largest violation drops below this fraction of the previous
    /// one, in (0, 1).
    pub violation_decrease: f64,
    /// The most outer iterations (inner solves), >= 1.
    pub max_outer_iterations: usize,
    /// Record an [`OuterIterationLog`] per outer iteration (off by default).
    pub log: bool,
    /// Where the multipliers and the penalty start (from zero by default; a receding
    /// horizon keeps the shifted ones, [`crate::mpc::ConstrainedMpc`]).
    pub multipliers: MultiplierStart,
}

/// Where a constrained solve's multipliers and penalty start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MultiplierStart {
    /// Zero multipliers and [`AlOptions::initial_penalty`]: a solve from scratch.
    #[default]
    Zero,
    /// The multipliers the workspace holds (the last solve's, or those shifted by
    /// [`AlSolver::shift_multipliers`]), with the penalty restarted at
    /// [`AlOptions::initial_penalty`].
    Kept,
    /// The multipliers the workspace holds and the last solve's final penalty.
    KeptWithPenalty,
}

impl Default for AlOptions {
    fn default() -> Self {
        Self {
            inner: Options::default(),
            loose_reduction_tolerance: 1e-4,
            loose_gradient_tolerance: 1e-3,
            constraint_tolerance: 1e-8,
            initial_penalty: 1.0,
            penalty_factor: 10.0,
            max_penalty: 1e10,
            violation_decrease: 0.25,
            max_outer_iterations: 30,
            log: false,
            multipliers: MultiplierStart::Zero,
        }
    }
}

impl AlOptions {
    fn validate(&self) -> Result<(), DdpError> {
        self.inner.validate()?;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let checks = [
            (
                nonneg(self.loose_reduction_tolerance) && nonneg(self.loose_gradient_tolerance),
                Setting::LooseTolerances,
                "finite and >= 0",
            ),
            (
                pos(self.constraint_tolerance),
                Setting::ConstraintTolerance,
                "finite and > 0",
            ),
            (
                pos(self.initial_penalty),
                Setting::InitialPenalty,
                "finite and > 0",
            ),
            (
                self.penalty_factor.is_finite() && self.penalty_factor > 1.0,
                Setting::PenaltyFactor,
                "finite and > 1",
            ),
            (
                pos(self.max_penalty) && self.max_penalty >= self.initial_penalty,
                Setting::MaxPenalty,
                "finite and >= initial_penalty",
            ),
            (
                self.violation_decrease > 0.0 && self.violation_decrease < 1.0,
                Setting::ViolationDecrease,
                "in (0, 1)",
            ),
            (
                self.max_outer_iterations >= 1,
                Setting::MaxOuterIterations,
                ">= 1",
            ),
            (
                !self.log || self.max_outer_iterations <= Options::MAX_LOGGED_ITERATIONS,
                Setting::MaxOuterIterations,
                "with log on, at most Options::MAX_LOGGED_ITERATIONS (2^20)",
            ),
        ];
        super::error::first_invalid(checks, super::error::invalid_option)
    }

    /// The inner options of an outer iteration: the tight ones, or the loose ones with the
    /// gradient tolerance also at most a tenth of the previous violation, which can be below
    /// the tight one (when [`AlOptions::constraint_tolerance`] is far below the tight gradient
    /// tolerance). After a multiplier update the inner gradient is of the order of `rho |c|`
    /// times the constraint's sensitivity to the controls: a fixed tolerance above it (the
    /// loose one, or even the tight one) would end the inner solve before its first step, and
    /// the outer loop would only raise `rho`. Measured with the floor `max(.., tight)` the
    /// issue 22 review asked about: the stacked linear-quadratic terminal equality of
    /// `tests/ddp_constrained.rs` (constraint tolerance 1e-10, tight gradient 1e-6) took 18
    /// outer iterations and a penalty of 1e6 instead of at most 15, and the rocket of the
    /// examples 17 outer iterations instead of 12 (43 inner instead of 42), so there is none.
    fn inner_options(&self, tight: bool, previous_violation: f64) -> Options {
        if tight {
            return self.inner;
        }
        Options {
            reduction_tolerance: self
                .loose_reduction_tolerance
                .max(self.inner.reduction_tolerance),
            gradient_tolerance: self.loose_gradient_tolerance.min(0.1 * previous_violation),
            ..self.inner
        }
    }
}

/// How a constrained solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum AlStatus {
    /// A tight inner solve (or a loose one that already met the tight tolerances) converged
    /// with every constraint within tolerance.
    Converged,
    /// The violation did not drop enough even at the largest penalty: the constraints are
    /// probably infeasible (or the inner solver cannot reach them).
    Infeasible,
    /// `max_outer_iterations` ran out first.
    IterationLimit,
    /// An inner solve ended [`Status::RegularizationLimit`], [`Status::NonFinite`] (a NaN
    /// [`Quantity::StageCost`] may come from the constraint term), or [`Status::TimeLimit`]
    /// (the inner options' limit bounds each inner solve and ends the outer loop).
    Inner(Status),
    /// A constraint was NaN or infinite at the trajectory reached.
    NonFinite {
        /// [`Quantity::StageConstraint`] or [`Quantity::TerminalConstraint`].
        what: Quantity,
        /// The knot.
        knot: usize,
    },
}

/// The outcome of a constrained solve. The trajectory and gains are read from the inner
/// solver ([`AlSolver::solver`]), the multipliers from [`AlSolver::multipliers`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[must_use = "a constrained solve can end without converging: check `status` or call `ensure_converged`"]
#[non_exhaustive]
pub struct AlSolution {
    /// How it ended.
    pub status: AlStatus,
    /// The user's cost (stage plus terminal, without the penalty terms) of the final
    /// trajectory.
    pub cost: f64,
    /// The largest violation of any row at any knot of the final trajectory.
    pub violation: f64,
    /// Outer iterations (inner solves) run.
    pub outer_iterations: usize,
    /// Inner iterations over all inner solves.
    pub iterations: usize,
    /// The final penalty `rho`.
    pub penalty: f64,
    /// The last inner solve's solution (its cost includes the penalty terms).
    pub inner: Solution,
    /// The inner solves' [`Solver::profile`]s summed: where the whole constrained solve spent
    /// its work and time (the multiplier updates not counted).
    pub profile: Profile,
}

impl AlSolution {
    /// `status == AlStatus::Converged`.
    pub fn converged(&self) -> bool {
        self.status == AlStatus::Converged
    }

    /// The solution if it converged, else [`NotConverged`] holding it (for `?`).
    // the error is the solution itself, no larger than the `Ok`; boxing it would need `alloc`
    #[allow(clippy::result_large_err)]
    pub fn ensure_converged(self) -> Result<Self, NotConverged<Self>> {
        if self.converged() {
            Ok(self)
        } else {
            Err(NotConverged(self))
        }
    }
}

impl fmt::Display for AlStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AlStatus::Converged => f.write_str("converged"),
            AlStatus::Infeasible => {
                f.write_str("infeasible (the violation did not drop at the largest penalty)")
            }
            AlStatus::IterationLimit => f.write_str("outer iteration limit reached"),
            AlStatus::Inner(status) => write!(f, "inner solve ended: {status}"),
            AlStatus::NonFinite { what, knot } => write!(f, "non-finite {what} at knot {knot}"),
        }
    }
}

impl fmt::Display for AlSolution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} after {} outer and {} inner iterations: cost {:.9e}, violation {:.2e}, penalty {:.1e}",
            self.status,
            self.outer_iterations,
            self.iterations,
            self.cost,
            self.violation,
            self.penalty
        )
    }
}

/// One outer iteration as the log records it; its `Display` is one line under
/// [`OuterIterationLog::HEADER`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct OuterIterationLog {
    /// The outer iteration (1-based).
    pub iteration: usize,
    /// Inner iterations of this outer iteration.
    pub inner_iterations: usize,
    /// How the inner solve ended.
    pub inner_status: Status,
    /// Whether the inner solve used the tight tolerances.
    pub tight: bool,
    /// The user's cost after the inner solve.
    pub cost: f64,
    /// The largest violation after the inner solve.
    pub violation: f64,
    /// `rho` of the inner solve.
    pub penalty: f64,
}

impl OuterIterationLog {
    /// The column header matching the `Display` line.
    pub const HEADER: &'static str =
        "outer  inner         cost    violation    penalty  tol    inner status";
}

impl fmt::Display for OuterIterationLog {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let status = match self.inner_status {
            Status::Converged => "converged",
            Status::IterationLimit => "iteration-limit",
            Status::TimeLimit => "time-limit",
            Status::Stopped => "stopped",
            Status::RegularizationLimit => "reg-limit",
            Status::NonFinite { .. } => "non-finite",
        };
        write!(
            f,
            "{:5} {:6} {:12.6e} {:12.4e} {:10.2e}  {:5}  {}",
            self.iteration,
            self.inner_iterations,
            self.cost,
            self.violation,
            self.penalty,
            if self.tight { "tight" } else { "loose" },
            status
        )
    }
}

/// Which inner solver an outer loop runs: a [`Method`] (iLQR or DDP, for dynamics with
/// second-order derivatives) or [`FirstOrderOnly`] (iLQR on any [`Dynamics`]), so one loop
/// serves every entry point with the bounds each needs on the dynamics.
trait InnerSolve<const NX: usize, const NU: usize, M> {
    fn solve<C: StageCost<NX, NU>, T: TerminalCost<NX>, S: Storage>(
        &self,
        solver: &mut Solver<NX, NU, S>,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError>;
}

impl<const NX: usize, const NU: usize, M: MaybeSecondOrder<NX, NU>> InnerSolve<NX, NU, M>
    for Method
{
    fn solve<C: StageCost<NX, NU>, T: TerminalCost<NX>, S: Storage>(
        &self,
        solver: &mut Solver<NX, NU, S>,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError> {
        solver.solve(*self, problem, x0, warm, options)
    }
}

/// iLQR on dynamics without second-order derivatives.
struct FirstOrderOnly;

impl<const NX: usize, const NU: usize, M: Dynamics<NX, NU>> InnerSolve<NX, NU, M>
    for FirstOrderOnly
{
    fn solve<C: StageCost<NX, NU>, T: TerminalCost<NX>, S: Storage>(
        &self,
        solver: &mut Solver<NX, NU, S>,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError> {
        solver.ilqr(problem, x0, warm, options)
    }
}

/// The augmented-Lagrangian solver for `NC` stage-constraint rows and `NCT` terminal rows: the
/// inner [`Solver`] for one horizon, the multipliers and the trajectory the next outer
/// iteration starts from, built once. Like [`Solver`] it is generic over where its buffers
/// live ([`Storage`]): on the heap ([`AlSolver::new`], `std` only) or inline for a horizon
/// fixed at compile time ([`AlSolver::fixed`], also without `std` and `alloc`; its outer log
/// keeps the last outer iteration).
#[derive(Debug, Clone)]
pub struct AlSolver<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const NCT: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    solver: Solver<NX, NU, S>,
    multipliers: S::Buf<SVector<f64, NC>>,
    terminal_multipliers: SVector<f64, NCT>,
    /// The final penalty of the last solve ([`MultiplierStart::KeptWithPenalty`] starts there).
    penalty: Option<f64>,
    xs: S::Buf<SVector<f64, NX>>,
    us: S::Buf<SVector<f64, NU>>,
    log: S::Log<OuterIterationLog>,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize, const NC: usize, const NCT: usize>
    AlSolver<NX, NU, NC, NCT, Heap>
{
    /// A workspace on the heap for `horizon` controls.
    pub fn new(horizon: usize) -> Self {
        Self::around(Solver::new(horizon))
    }
}

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const NCT: usize,
    const KNOTS: usize,
    const KEPT: usize,
> AlSolver<NX, NU, NC, NCT, Fixed<KNOTS, KEPT>>
{
    /// A workspace inline for `KNOTS` knots, horizon `T = KNOTS - 1` (see [`Solver::fixed`]):
    /// no allocation.
    pub fn fixed() -> Self {
        Self::around(Solver::fixed())
    }
}

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const NCT: usize,
    const KNOTS: usize,
    const KEPT: usize,
> Default for AlSolver<NX, NU, NC, NCT, Fixed<KNOTS, KEPT>>
{
    fn default() -> Self {
        Self::fixed()
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, const NCT: usize, S: Storage>
    AlSolver<NX, NU, NC, NCT, S>
{
    /// The outer loop around `solver`, with buffers of its horizon.
    fn around(solver: Solver<NX, NU, S>) -> Self {
        let n = solver.horizon();
        Self {
            solver,
            multipliers: S::buffer(n, SVector::zeros()),
            terminal_multipliers: SVector::zeros(),
            penalty: None,
            xs: S::buffer(n + 1, SVector::zeros()),
            us: S::buffer(n, SVector::zeros()),
            log: Default::default(),
        }
    }

    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.solver.horizon()
    }

    /// The inner solver: the trajectory, gains and inner log of the last solve.
    pub fn solver(&self) -> &Solver<NX, NU, S> {
        &self.solver
    }

    /// The stage multipliers `lambda_0 .. lambda_{T-1}` after the last solve (estimates of the
    /// constraints' Lagrange multipliers; `>= 0` for inequalities).
    pub fn multipliers(&self) -> &[SVector<f64, NC>] {
        &self.multipliers
    }

    /// The terminal multipliers after the last solve.
    pub fn terminal_multipliers(&self) -> &SVector<f64, NCT> {
        &self.terminal_multipliers
    }

    /// The final penalty `rho` of the last solve (`None` before the first).
    pub fn penalty(&self) -> Option<f64> {
        self.penalty
    }

    /// Shifts the stage multipliers by one knot, `lambda_1 .. lambda_{T-1}, lambda_{T-1}` (the
    /// last repeated), as a receding horizon shifts its trajectory; the terminal ones stay.
    /// The next solve with [`MultiplierStart::Kept`] starts from them.
    pub fn shift_multipliers(&mut self) {
        let n = self.multipliers.len();
        if n > 1 {
            self.multipliers.copy_within(1.., 0);
        }
    }

    /// The outer log of the last solve (empty unless [`AlOptions::log`]; every outer
    /// iteration on the heap, the last one for [`Fixed`] storage).
    pub fn log(&self) -> &[OuterIterationLog] {
        self.log.entries()
    }

    /// The augmented Lagrangian around iLQR ([`Solver::ilqr`]), for any [`Dynamics`].
    pub fn ilqr<M, C, T, K, KT>(
        &mut self,
        problem: &ConstrainedProblem<'_, M, C, T, K, KT, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &AlOptions,
    ) -> Result<AlSolution, DdpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NC>,
        KT: TerminalConstraint<NX, NCT>,
    {
        self.run(&FirstOrderOnly, problem, x0, warm, options)
    }

    /// The augmented Lagrangian around DDP ([`Solver::ddp`]).
    pub fn ddp<M, C, T, K, KT>(
        &mut self,
        problem: &ConstrainedProblem<'_, M, C, T, K, KT, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &AlOptions,
    ) -> Result<AlSolution, DdpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NC>,
        KT: TerminalConstraint<NX, NCT>,
    {
        self.run(&Method::Ddp, problem, x0, warm, options)
    }

    /// The augmented Lagrangian around [`Solver::solve`]`(method, ..)`: any dynamics that
    /// declare their derivatives ([`MaybeSecondOrder`]), [`Method::Ddp`] on a model without
    /// second derivatives being [`DdpError::SecondOrderUnavailable`] before any work.
    pub fn solve<M, C, T, K, KT>(
        &mut self,
        method: Method,
        problem: &ConstrainedProblem<'_, M, C, T, K, KT, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &AlOptions,
    ) -> Result<AlSolution, DdpError>
    where
        M: MaybeSecondOrder<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NC>,
        KT: TerminalConstraint<NX, NCT>,
    {
        method.runs_on(problem.problem.dynamics)?;
        self.run(&method, problem, x0, warm, options)
    }

    fn run<M, C, T, K, KT>(
        &mut self,
        method: &impl InnerSolve<NX, NU, M>,
        p: &ConstrainedProblem<'_, M, C, T, K, KT, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        o: &AlOptions,
    ) -> Result<AlSolution, DdpError>
    where
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NC>,
        KT: TerminalConstraint<NX, NCT>,
    {
        o.validate()?;
        self.log
            .start(if o.log { o.max_outer_iterations } else { 0 });
        let mut rho = o.initial_penalty;
        match o.multipliers {
            MultiplierStart::Zero => {
                for l in self.multipliers.iter_mut() {
                    *l = SVector::zeros();
                }
                self.terminal_multipliers = SVector::zeros();
            }
            MultiplierStart::Kept => {}
            MultiplierStart::KeptWithPenalty => {
                if let Some(last) = self.penalty {
                    rho = last.clamp(o.initial_penalty, o.max_penalty);
                }
            }
        }
        let mut previous = f64::INFINITY;
        let mut tight = false;
        let mut out = AlSolution {
            status: AlStatus::IterationLimit,
            cost: f64::NAN,
            violation: f64::NAN,
            outer_iterations: 0,
            iterations: 0,
            penalty: rho,
            inner: Solution {
                status: Status::IterationLimit,
                cost: f64::NAN,
                iterations: 0,
                expected_reduction: f64::NAN,
                gradient: f64::NAN,
                regularization: f64::NAN,
                max_gap: f64::NAN,
                clamped: 0,
            },
            profile: Profile::default(),
        };
        for outer in 1..=o.max_outer_iterations {
            let stage = AugmentedStageCost {
                cost: p.problem.cost,
                constraint: p.stage,
                multipliers: &self.multipliers,
                penalty: rho,
            };
            let terminal = AugmentedTerminalCost {
                cost: p.problem.terminal,
                constraint: p.terminal,
                multipliers: self.terminal_multipliers,
                penalty: rho,
            };
            let bounds: Option<ControlBounds<NU>> = p.problem.bounds;
            let inner_problem = Problem {
                dynamics: p.problem.dynamics,
                cost: &stage,
                terminal: &terminal,
                bounds,
            };
            // from the user's warm start first, then from where the last inner solve ended
            // (with its gaps, if it left some open)
            let start = if outer == 1 {
                warm
            } else if out.inner.max_gap == 0.0 {
                WarmStart::Controls(&self.us)
            } else {
                WarmStart::Trajectory {
                    states: &self.xs,
                    controls: &self.us,
                }
            };
            let inner = method.solve(
                &mut self.solver,
                &inner_problem,
                x0,
                start,
                &o.inner_options(tight, previous),
            )?;
            self.xs.copy_from_slice(self.solver.states());
            self.us.copy_from_slice(self.solver.controls());
            out.profile.accumulate(self.solver.profile());
            out.inner = inner;
            out.outer_iterations = outer;
            out.iterations += inner.iterations;
            out.penalty = rho;
            self.penalty = Some(rho);
            let measured = self.update(p, rho);
            let (cost, violation) = match measured {
                Ok(v) => v,
                Err((what, knot)) => {
                    out.status = AlStatus::NonFinite { what, knot };
                    return Ok(out);
                }
            };
            out.cost = cost;
            out.violation = violation;
            if o.log {
                self.log.record(OuterIterationLog {
                    iteration: outer,
                    inner_iterations: inner.iterations,
                    inner_status: inner.status,
                    tight,
                    cost,
                    violation,
                    penalty: rho,
                });
            }
            if matches!(
                inner.status,
                Status::RegularizationLimit
                    | Status::NonFinite { .. }
                    | Status::TimeLimit
                    | Status::Stopped
            ) {
                out.status = AlStatus::Inner(inner.status);
                return Ok(out);
            }
            // a loose inner solve whose last backward pass already met the tight tolerances is
            // as good as a tight one: no second solve
            let met_tight = inner.converged()
                && (tight
                    || (inner.expected_reduction.abs() <= o.inner.reduction_tolerance
                        && inner.gradient <= o.inner.gradient_tolerance));
            if met_tight && violation <= o.constraint_tolerance {
                out.status = AlStatus::Converged;
                return Ok(out);
            }
            if violation > o.constraint_tolerance && violation > o.violation_decrease * previous {
                if rho >= o.max_penalty {
                    out.status = AlStatus::Infeasible;
                    return Ok(out);
                }
                rho = (rho * o.penalty_factor).min(o.max_penalty);
            }
            previous = violation;
            tight = violation <= o.constraint_tolerance;
        }
        out.status = AlStatus::IterationLimit;
        Ok(out)
    }

    /// At the inner solver's trajectory: the user's cost and the largest violation, with the
    /// multipliers updated to `proj(lambda + rho c)`; or which constraint was non-finite.
    fn update<M, C, T, K, KT>(
        &mut self,
        p: &ConstrainedProblem<'_, M, C, T, K, KT, NU>,
        rho: f64,
    ) -> Result<(f64, f64), (Quantity, usize)>
    where
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NC>,
        KT: TerminalConstraint<NX, NCT>,
    {
        let (xs, us) = (self.solver.states(), self.solver.controls());
        let n = us.len();
        let mut cost = 0.0;
        let mut violation: f64 = 0.0;
        let kinds = p.stage.kinds();
        for t in 0..n {
            cost += p.problem.cost.value(t, &xs[t], &us[t]);
            let c = p.stage.value(t, &xs[t], &us[t]);
            if !c.iter().all(|v| v.is_finite()) {
                return Err((Quantity::StageConstraint, t));
            }
            for i in 0..NC {
                violation = violation.max(kinds[i].violation(c[i]));
            }
            self.multipliers[t] = penalty_terms(&kinds, &c, &self.multipliers[t], rho).1;
        }
        cost += p.problem.terminal.value(&xs[n]);
        let kinds = p.terminal.kinds();
        let c = p.terminal.value(&xs[n]);
        if !c.iter().all(|v| v.is_finite()) {
            return Err((Quantity::TerminalConstraint, n));
        }
        for i in 0..NCT {
            violation = violation.max(kinds[i].violation(c[i]));
        }
        self.terminal_multipliers = penalty_terms(&kinds, &c, &self.terminal_multipliers, rho).1;
        Ok((cost, violation))
    }
}

#[cfg(test)]
mod tests {
    use super::AlOptions;

    /// The loose inner tolerances as documented: the reduction tolerance at least the tight
    /// one, the gradient tolerance the loose one or a tenth of the previous violation,
    /// whichever is smaller, even below the tight one (the field's docs said "at least the
    /// tight one", which the rule never was; a floor there measured worse, see
    /// `inner_options`).
    #[test]
    fn the_loose_tolerances_are_what_their_docs_say() {
        let o = AlOptions {
            loose_reduction_tolerance: 1e-12,
            ..AlOptions::default()
        };
        for violation in [1.0, 1e-3, 1e-5, 1e-7, 1e-9, 1e-12, 0.0] {
            let loose = o.inner_options(false, violation);
            assert_eq!(
                loose.gradient_tolerance,
                o.loose_gradient_tolerance.min(0.1 * violation)
            );
            assert_eq!(
                loose.gradient_tolerance < o.inner.gradient_tolerance,
                0.1 * violation < o.inner.gradient_tolerance
            );
            assert_eq!(loose.reduction_tolerance, o.inner.reduction_tolerance);
        }
        assert_eq!(o.inner_options(true, 1e-9), o.inner);
    }
}
