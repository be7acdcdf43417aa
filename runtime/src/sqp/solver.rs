//! The workspace [`Sqp`] and the iteration: linearise at the iterate, test the KKT residuals,
//! solve the QP (convexified when its Riccati factorisation says it is not convex), and
//! search along its step on the l1 merit.

use nalgebra::{SMatrix, SVector};

use super::SqpError;
use super::problem::{Bounds, Problem};
use super::report::{Hessian, IterationLog, Options, Solution, Status};
#[cfg(feature = "std")]
use crate::ddp::Heap;
use crate::ddp::{Argument, Fixed, IterationRecord, Quantity, Storage, WarmStart};
use crate::model::{
    ConstraintKind, Dynamics, SecondOrderDynamics, StageConstraint, StageCost, StageDerivatives,
    TerminalConstraint, TerminalCost, TerminalDerivatives,
};
use crate::qp::{self, InitialState, Knot, OcpQp, Penalty, Qp, Rows, Sides, Start};

/// The SQP workspace for horizon `T`: the iterate (states, controls and the multipliers of
/// the dynamics and of every row), the trial iterate of the line search, the QP (written in
/// place at every iteration) and its interior-point workspace, and the log; allocated once
/// ([`Sqp::new`] on the heap, [`Sqp::fixed`] inline), a solve allocates nothing (the log
/// reserves its capacity once per solve).
///
/// `NC` is the number of general rows of the QP per knot: at least the stage constraint's
/// and the terminal constraint's row counts (a solve checks it,
/// [`SqpError::TooManyRows`]); unused rows cost nothing.
#[derive(Debug, Clone)]
pub struct Sqp<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    pub(super) xs: S::Buf<SVector<f64, NX>>,
    pub(super) us: S::Buf<SVector<f64, NU>>,
    pub(super) xs_try: S::Buf<SVector<f64, NX>>,
    pub(super) us_try: S::Buf<SVector<f64, NU>>,
    /// `pis[t]`: the multiplier of the defect `F(x_{t-1}, u_{t-1}) - x_t` (`pis[0] = 0`).
    pub(super) pis: S::Buf<SVector<f64, NX>>,
    /// The multipliers of the bounds and rows per knot, as the QP's.
    pub(super) lambda: S::Buf<Rows<NX, NU, NC>>,
    pub(super) problem: OcpQp<NX, NU, NC, S>,
    pub(super) qp: Qp<NX, NU, NC, S>,
    /// Per knot, the QP's step and constants a second-order correction overwrites, kept to
    /// fall back to (allocated once with the rest).
    pub(super) saved: S::Buf<Saved<NX, NU, NC>>,
    pub(super) log: S::Log<IterationLog>,
}

/// One knot of the QP's step (primal and dual) and of the QP's constants (defect, row
/// bounds), saved while a second-order correction solves the QP again with the constants
/// shifted, and written back if the corrected step is rejected.
#[derive(Debug, Clone, Copy)]
pub(super) struct Saved<const NX: usize, const NU: usize, const NC: usize> {
    dx: SVector<f64, NX>,
    du: SVector<f64, NU>,
    pi: SVector<f64, NX>,
    lambda: Rows<NX, NU, NC>,
    f: SVector<f64, NX>,
    g_lower: SVector<f64, NC>,
    g_upper: SVector<f64, NC>,
}

impl<const NX: usize, const NU: usize, const NC: usize> Saved<NX, NU, NC> {
    fn zero() -> Self {
        Self {
            dx: SVector::zeros(),
            du: SVector::zeros(),
            pi: SVector::zeros(),
            lambda: zero_rows(),
            f: SVector::zeros(),
            g_lower: SVector::zeros(),
            g_upper: SVector::zeros(),
        }
    }
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize, const NC: usize> Sqp<NX, NU, NC, Heap> {
    /// A workspace on the heap for `horizon` controls.
    pub fn new(horizon: usize) -> Self {
        Self::with_horizon(horizon)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, const KNOTS: usize>
    Sqp<NX, NU, NC, Fixed<KNOTS>>
{
    /// A workspace inline for `KNOTS` knots (horizon `KNOTS - 1`), no allocation.
    pub fn fixed() -> Self {
        Self::with_horizon(KNOTS.saturating_sub(1))
    }
}

/// How the dynamics' curvature enters the QP's Hessian ([`Hessian`]).
pub(super) trait Curvature<const NX: usize, const NU: usize, M> {
    /// Whether [`Curvature::add`] adds anything (so that a Gauss-Newton fallback differs).
    const SECOND_ORDER: bool;

    /// Adds the Hessian of `pi' F` at `(x, u)` to the knot's cost blocks.
    fn add<const NC: usize>(
        &self,
        m: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        pi: &SVector<f64, NX>,
        knot: &mut Knot<NX, NU, NC>,
    );
}

/// [`Hessian::GaussNewton`]: nothing added.
pub(super) struct CostsOnly;

impl<const NX: usize, const NU: usize, M> Curvature<NX, NU, M> for CostsOnly {
    const SECOND_ORDER: bool = false;

    fn add<const NC: usize>(
        &self,
        _: &M,
        _: &SVector<f64, NX>,
        _: &SVector<f64, NU>,
        _: &SVector<f64, NX>,
        _: &mut Knot<NX, NU, NC>,
    ) {
    }
}

/// [`Hessian::Exact`]: the dynamics' `lambda`-Hessian with the dynamics multipliers.
pub(super) struct Lagrangian;

impl<const NX: usize, const NU: usize, M: SecondOrderDynamics<NX, NU>> Curvature<NX, NU, M>
    for Lagrangian
{
    const SECOND_ORDER: bool = true;

    fn add<const NC: usize>(
        &self,
        m: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        pi: &SVector<f64, NX>,
        knot: &mut Knot<NX, NU, NC>,
    ) {
        if m.constant_jacobians() {
            return;
        }
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        m.lambda_hessian(x, u, pi, &mut hxx, &mut hux, &mut huu);
        knot.lxx += hxx;
        knot.lux += hux;
        knot.luu += huu;
    }
}

/// The residuals of the first-order optimality conditions at the iterate, with what the
/// merit needs.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Kkt {
    /// The objective: the costs and the price of the soft bounds' violations.
    pub(super) cost: f64,
    /// That price alone.
    pub(super) soft: f64,
    /// The largest entry of the Lagrangian's gradient.
    pub(super) stationarity: f64,
    /// The largest violation.
    pub(super) violation: f64,
    /// The summed violations (the l1 merit's constraint term).
    pub(super) l1: f64,
    /// The largest `|multiplier * slack|`.
    pub(super) complementarity: f64,
    /// The largest multiplier.
    pub(super) multipliers: f64,
}

/// What a solve counts along the way.
#[derive(Debug, Clone, Copy, Default)]
struct Counters {
    iterations: usize,
    qp_iterations: usize,
    penalty: f64,
    convexified: usize,
    corrections: usize,
}

impl Counters {
    fn solution(&self, status: Status, kkt: &Kkt) -> Solution {
        Solution {
            status,
            cost: kkt.cost,
            iterations: self.iterations,
            qp_iterations: self.qp_iterations,
            violation: kkt.violation,
            stationarity: kkt.stationarity,
            complementarity: kkt.complementarity,
            penalty: self.penalty,
            convexified: self.convexified,
            corrections: self.corrections,
        }
    }
}

/// One linearisation's QP after [`Sqp::convexified_qp`]'s fallbacks.
pub(super) struct QpStep {
    /// The last QP solve's report.
    pub(super) report: qp::Report,
    /// The largest diagonal shift applied (0: none).
    pub(super) shift: f64,
    /// Interior-point iterations over the tries.
    pub(super) iterations: usize,
    /// Whether the Gauss-Newton QP replaced the exact one.
    pub(super) gauss_newton: bool,
    /// The relaxation of the constraints (1: none).
    pub(super) theta: f64,
}

/// The violations of rows `c` of `kinds`: (summed, largest).
fn row_violation<const N: usize>(kinds: &[ConstraintKind; N], c: &SVector<f64, N>) -> (f64, f64) {
    let (mut sum, mut max) = (0.0, 0.0f64);
    for i in 0..N {
        let v = kinds[i].violation(c[i]);
        sum += v;
        max = max.max(v);
    }
    (sum, max)
}

/// Writes the rows `c + cx dx + cu du` (`= 0` or `<= 0` as `kinds` say) into the first `N`
/// general rows of `knot`, the others unbounded.
fn write_rows<const NX: usize, const NU: usize, const NC: usize, const N: usize>(
    knot: &mut Knot<NX, NU, NC>,
    kinds: &[ConstraintKind; N],
    c: &SVector<f64, N>,
    cx: &SMatrix<f64, N, NX>,
    cu: Option<&SMatrix<f64, N, NU>>,
) {
    knot.d.fill(0.0);
    knot.e.fill(0.0);
    knot.g_lower.fill(f64::NEG_INFINITY);
    knot.g_upper.fill(f64::INFINITY);
    knot.d.fixed_rows_mut::<N>(0).copy_from(cx);
    if let Some(cu) = cu {
        knot.e.fixed_rows_mut::<N>(0).copy_from(cu);
    }
    for i in 0..N {
        knot.g_upper[i] = -c[i];
        if kinds[i] == ConstraintKind::Equality {
            knot.g_lower[i] = -c[i];
        }
    }
}

/// Writes the box `bounds` around `v` (in the QP's step variables) into `lower`, `upper`.
fn write_box<const N: usize>(
    bounds: &Bounds<N>,
    v: &SVector<f64, N>,
    lower: &mut SVector<f64, N>,
    upper: &mut SVector<f64, N>,
) {
    *lower = bounds.lower - v;
    *upper = bounds.upper - v;
}

/// Adds one box's (or row block's) contribution to the residuals: its complementarity, its
/// multipliers; returns `lambda_upper - lambda_lower`, the gradient coefficient. The bounds
/// are in step variables (the slack at the iterate is `-lower`, `upper`). A soft side
/// (`penalty`) is complementary in both of its conditions: `lambda slack = 0` where it holds,
/// and `lambda = l1 + l2 sigma` (its violation's price) where it is violated by `sigma`.
fn sides<const N: usize>(
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
    penalty: &Penalty<N>,
    lambda: &Sides<N>,
    kkt: &mut Kkt,
) -> SVector<f64, N> {
    for i in 0..N {
        for (slack, l) in [(-lower[i], lambda.lower[i]), (upper[i], lambda.upper[i])] {
            if !slack.is_finite() {
                continue;
            }
            let gap = if penalty.is_soft(i) && slack < 0.0 {
                let sigma = -slack;
                (penalty.l1[i] + penalty.l2[i] * sigma - l).abs() * sigma
            } else {
                (l * slack).abs()
            };
            kkt.complementarity = kkt.complementarity.max(gap);
            kkt.multipliers = kkt.multipliers.max(l.abs());
        }
    }
    lambda.upper - lambda.lower
}

impl<const NX: usize, const NU: usize, const NC: usize, S: Storage> Sqp<NX, NU, NC, S> {
    fn with_horizon(n: usize) -> Self {
        Self {
            xs: S::buffer(n + 1, SVector::zeros()),
            us: S::buffer(n, SVector::zeros()),
            xs_try: S::buffer(n + 1, SVector::zeros()),
            us_try: S::buffer(n, SVector::zeros()),
            pis: S::buffer(n + 1, SVector::zeros()),
            lambda: S::buffer(n + 1, zero_rows()),
            problem: OcpQp::with_horizon(n),
            qp: Qp::with_horizon(n),
            saved: S::buffer(n + 1, Saved::zero()),
            log: Default::default(),
        }
    }

    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.us.len()
    }

    /// The states `x_0 .. x_T` of the last solve.
    pub fn states(&self) -> &[SVector<f64, NX>] {
        &self.xs
    }

    /// The controls `u_0 .. u_{T-1}` of the last solve.
    pub fn controls(&self) -> &[SVector<f64, NU>] {
        &self.us
    }

    /// The multipliers of the dynamics: entry `t` is that of `F(x_{t-1}, u_{t-1}) - x_t = 0`
    /// (entry 0 is zero).
    pub fn costates(&self) -> &[SVector<f64, NX>] {
        &self.pis
    }

    /// The multipliers of the bounds and rows per knot (the QP's layout: the general rows
    /// hold the stage constraint's rows at `t < T`, the terminal constraint's at `T`; for a
    /// row `c <= 0` the upper side's).
    pub fn multipliers(&self) -> &[Rows<NX, NU, NC>] {
        &self.lambda
    }

    /// The per-iteration log of the last solve (with [`Options::log`]; every iteration on
    /// the heap, the last one for [`Fixed`]).
    pub fn log(&self) -> &[IterationLog] {
        self.log.entries()
    }

    /// Solves `problem` from `x0` with the Hessian `hessian`, starting from `warm`: a
    /// state and control guess ([`WarmStart::Trajectory`], any path, not necessarily
    /// dynamically consistent: the defects are constraints of the QP) or controls rolled
    /// out from `x0` ([`WarmStart::Controls`]). The multipliers start at zero.
    pub fn solve<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &mut self,
        hessian: Hessian,
        problem: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, SqpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
    {
        match hessian {
            Hessian::Exact => self.run(problem, x0, warm, options, &Lagrangian),
            Hessian::GaussNewton => self.run(problem, x0, warm, options, &CostsOnly),
        }
    }

    /// [`Sqp::solve`] with [`Hessian::GaussNewton`], for dynamics without second
    /// derivatives.
    pub fn gauss_newton<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &mut self,
        problem: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, SqpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
    {
        self.run(problem, x0, warm, options, &CostsOnly)
    }

    /// Checks the input; `rows` are the stage and terminal constraints' row counts.
    pub(super) fn validate<M, C, T, K, KT>(
        &self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        warm: &WarmStart<'_, NX, NU>,
        options: &Options,
        rows: [usize; 2],
    ) -> Result<(), SqpError> {
        let n = self.horizon();
        if n == 0 {
            return Err(SqpError::EmptyHorizon);
        }
        options.validate()?;
        for (what, rows) in [Quantity::StageConstraint, Quantity::TerminalConstraint]
            .into_iter()
            .zip(rows)
        {
            if rows > NC {
                return Err(SqpError::TooManyRows {
                    what,
                    rows,
                    capacity: NC,
                });
            }
        }
        let finite =
            |what: Argument, knot: usize, v: &[f64]| match v.iter().position(|e| !e.is_finite()) {
                Some(index) => Err(SqpError::NonFinite { what, knot, index }),
                None => Ok(()),
            };
        finite(Argument::InitialState, 0, x0.as_slice())?;
        let check_length = |what: Argument, expected: usize, got: usize| {
            if expected == got {
                Ok(())
            } else {
                Err(SqpError::LengthMismatch {
                    what,
                    expected,
                    got,
                })
            }
        };
        let controls = match warm {
            // nothing given to check (the workspace's own trajectory, or zeros)
            WarmStart::Zero | WarmStart::Last => &[][..],
            WarmStart::Controls(us) => us,
            WarmStart::Trajectory { states, controls } => {
                check_length(Argument::States, n + 1, states.len())?;
                for (t, x) in states.iter().enumerate() {
                    finite(Argument::States, t, x.as_slice())?;
                }
                controls
            }
        };
        if !matches!(warm, WarmStart::Zero | WarmStart::Last) {
            check_length(Argument::Controls, n, controls.len())?;
        }
        for (t, u) in controls.iter().enumerate() {
            finite(Argument::Controls, t, u.as_slice())?;
        }
        check_bounds(Argument::StateBounds, &p.state_bounds)?;
        qp::check_penalty(qp::Field::StateBounds, 0, &p.state_penalty)?;
        check_bounds(Argument::ControlBounds, &p.control_bounds)
    }

    fn run<M, C, T, K, KT, H, const NCS: usize, const NCT: usize>(
        &mut self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
        curvature: &H,
    ) -> Result<Solution, SqpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
        H: Curvature<NX, NU, M>,
    {
        self.validate(p, x0, &warm, options, [NCS, NCT])?;
        let n = self.horizon();
        // the controls, and whether the states are their rollout (the last solve's trajectory
        // is already in the workspace)
        let rollout = match warm {
            WarmStart::Zero => {
                self.us.fill(SVector::zeros());
                true
            }
            WarmStart::Controls(us) => {
                self.us.copy_from_slice(us);
                true
            }
            WarmStart::Trajectory { states, controls } => {
                self.xs.copy_from_slice(states);
                self.us.copy_from_slice(controls);
                false
            }
            WarmStart::Last => false,
        };
        if rollout {
            self.xs[0] = *x0;
            for t in 0..n {
                self.xs[t + 1] = p.dynamics.step(&self.xs[t], &self.us[t]);
            }
        }
        self.pis.fill(SVector::zeros());
        self.lambda.fill(zero_rows());
        self.log.start(if options.log {
            options.max_iterations
        } else {
            0
        });
        let mut run = Counters::default();
        // the Levenberg (proximal) weight: `(proximal / 2) |dz|^2` added to every QP's cost
        let mut proximal = 0.0;
        loop {
            let kkt = match self.linearise(p, x0, curvature) {
                Ok(kkt) => kkt,
                Err(status) => return Ok(run.solution(status, &Kkt::default())),
            };
            if kkt.stationarity <= options.tol_stationarity * kkt.multipliers.max(1.0)
                && kkt.violation <= options.tol_primal
                && kkt.complementarity <= options.tol_complementarity
            {
                return Ok(run.solution(Status::Converged, &kkt));
            }
            if run.iterations == options.max_iterations {
                return Ok(run.solution(Status::IterationLimit, &kkt));
            }
            run.iterations += 1;
            let iteration = run.iterations;

            self.problem.x0 = InitialState::Fixed(x0 - self.xs[0]);
            self.add_diagonal(proximal);
            let QpStep {
                mut report,
                mut shift,
                mut iterations,
                gauss_newton,
                theta,
            } = match self.convexified_qp(p, x0, curvature, options, proximal)? {
                Ok(step) => step,
                Err(status) => return Ok(run.solution(status, &kkt)),
            };
            if shift > 0.0 || gauss_newton {
                run.convexified += 1;
            }

            // the l1 merit: the penalty above the QP's multipliers makes the step a descent
            // direction, with slope at most grad' dz - penalty * theta * l1 (Nocedal & Wright
            // 18.29; theta < 1 for a relaxed QP). A step cut below `proximal_cut` is a QP
            // model trusted too far: the Levenberg term grows and the QP is solved again.
            let merit_floor = |merit: f64| 16.0 * f64::EPSILON * merit.abs().max(1.0);
            // whether the accepted step is the second-order corrected one
            let mut soc = false;
            let (cost, alpha, step, penalty) = loop {
                if report.status != qp::Status::Solved {
                    run.qp_iterations += iterations;
                    let status = Status::Qp {
                        status: report.status,
                        iteration,
                    };
                    return Ok(run.solution(status, &kkt));
                }
                let penalty = run
                    .penalty
                    .max(options.penalty_margin * self.qp_multipliers());
                run.penalty = penalty;
                let (slope, step) = self.slope(kkt.soft);
                let slope = slope - penalty * theta * kkt.l1;
                let merit = kkt.cost + penalty * kkt.l1;
                let floor = merit_floor(merit);
                let can_grow = options.proximal_min > 0.0 && proximal < options.proximal_max;
                let mut alpha = 1.0;
                let accepted = loop {
                    self.trial(alpha);
                    let trial = self.evaluate(p, x0);
                    if let Some((cost, l1)) = trial
                        && cost + penalty * l1 <= merit + options.armijo * alpha * slope + floor
                    {
                        break Some(cost);
                    }
                    // the full step rejected with the violation no smaller than at the
                    // iterate (Ipopt's test): the constraints' curvature (Maratos) is what
                    // the merit saw, so first the step corrected for it at alpha = 1, on the
                    // same test. Only for the exact Hessian's QP: a Gauss-Newton step is not
                    // Newton's, the merit's rejection of it is no Maratos effect, and
                    // correcting those cost the rocket 3 iterations (its fallback QPs) and
                    // the Gauss-Newton swing-up its convergence within 100. Not for a
                    // relaxed QP, whose step does not aim at feasibility, nor from a
                    // non-finite trial (no constraint values there)
                    if alpha == 1.0
                        && options.second_order_correction
                        && H::SECOND_ORDER
                        && !gauss_newton
                        && theta == 1.0
                        && trial.is_some_and(|(_, l1)| l1 >= kkt.l1)
                    {
                        let target = merit + options.armijo * slope + floor;
                        let (corrected, i) =
                            self.second_order_correction(p, x0, options, |c, l1| {
                                c + penalty * l1 <= target
                            })?;
                        iterations += i;
                        if let Some(cost) = corrected {
                            soc = true;
                            break Some(cost);
                        }
                    }
                    alpha *= options.shrink;
                    if (can_grow && alpha < options.proximal_cut) || alpha < options.min_step {
                        break None;
                    }
                };
                if let Some(cost) = accepted {
                    break (cost, alpha, step, penalty);
                }
                if !can_grow {
                    run.qp_iterations += iterations;
                    return Ok(run.solution(Status::LineSearchFailed, &kkt));
                }
                let grown = (proximal * options.proximal_factor).max(options.proximal_min);
                self.add_diagonal(grown - proximal);
                proximal = grown;
                let (r, s, i) = self.solve_qp(options, true)?;
                (report, shift, iterations) = (r, shift.max(s), iterations + i);
            };
            run.qp_iterations += iterations;
            run.corrections += usize::from(soc);
            // a full step: the QP model is trusted, the Levenberg term shrinks (to zero
            // below iterations smallest value, for the Newton rate near the solution)
            let levenberg = proximal;
            if alpha == 1.0 {
                proximal /= options.proximal_factor;
                if proximal < options.proximal_min {
                    proximal = 0.0;
                }
            }
            self.accept();
            if options.log {
                self.log.record(IterationLog {
                    iteration,
                    cost,
                    violation: kkt.violation,
                    stationarity: kkt.stationarity,
                    complementarity: kkt.complementarity,
                    step,
                    alpha,
                    qp_iterations: iterations,
                    penalty,
                    shift,
                    proximal: levenberg,
                    relaxation: theta,
                    gauss_newton,
                    second_order: soc,
                });
            }
        }
    }

    /// The second-order correction (Nocedal & Wright, Numerical Optimization, 18.3; Ipopt's
    /// SOC): the QP solved again with the same Hessian and Jacobians, its constants (each
    /// knot's defect, the stage and terminal rows) shifted by what the constraints are at
    /// the trial point `z + dz` (in `xs_try`, `us_try`) minus what the linearisation
    /// predicted there. Its step `dz'` keeps the QP's model of the constraints to first
    /// order and their values at `z + dz` to second, so where the full step failed the merit
    /// only through the constraints' curvature, `z + dz'` passes it. The bounds are linear
    /// in the variables: nothing to correct. `accept(cost, l1)` is the merit test at the
    /// corrected trial; `Some(cost)` when it passes (the trial iterate and the QP's
    /// solution are then the corrected ones), else the QP's step, multipliers and constants
    /// are as they were. Also returns the correction's interior-point iterations.
    fn second_order_correction<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &mut self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        options: &Options,
        accept: impl Fn(f64, f64) -> bool,
    ) -> Result<(Option<f64>, usize), SqpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
    {
        let n = self.horizon();
        let (dxs, dus) = (self.qp.states(), self.qp.controls());
        let (pis, lambda) = (self.qp.costates(), self.qp.multipliers());
        let knots = self.problem.knots_mut();
        let mut finite = true;
        for t in 0..=n {
            let (saved, k) = (&mut self.saved[t], &mut knots[t]);
            saved.dx = dxs[t];
            saved.pi = pis[t];
            saved.lambda = lambda[t];
            saved.f = k.f;
            saved.g_lower = k.g_lower;
            saved.g_upper = k.g_upper;
            let (x, dx) = (&self.xs_try[t], &dxs[t]);
            // the rows' values at the trial minus their linearisation's there: the QP's
            // row `i` holds `-c_i` as its upper bound (and lower, for an equality)
            let row_shift = |k: &mut Knot<NX, NU, NC>,
                             rows: usize,
                             value: &[f64],
                             linear: &SVector<f64, NC>| {
                for i in 0..rows {
                    let delta = value[i] - (linear[i] - k.g_upper[i]);
                    k.g_upper[i] -= delta;
                    if k.g_lower[i].is_finite() {
                        k.g_lower[i] -= delta;
                    }
                }
            };
            if t < n {
                let (u, du) = (&self.us_try[t], &dus[t]);
                saved.du = *du;
                // the defect at the trial, `F(x + dx, u + du) - (x' + dx')`, minus the
                // QP's `f + A dx + B du - dx'`
                let defect = p.dynamics.step(x, u) - self.xs_try[t + 1];
                let predicted = k.f + k.a * dx + k.b * du - dxs[t + 1];
                let c = p.stage_constraint.value(t, x, u);
                finite &= defect.iter().chain(c.iter()).all(|v| v.is_finite());
                k.f += defect - predicted;
                let linear = k.d * dx + k.e * du;
                row_shift(k, NCS, c.as_slice(), &linear);
            } else {
                let c = p.terminal_constraint.value(x);
                finite &= c.iter().all(|v| v.is_finite());
                let linear = k.d * dx;
                row_shift(k, NCT, c.as_slice(), &linear);
            }
        }
        let mut result = None;
        let mut iterations = 0;
        if finite {
            let report = self.qp.solve(&self.problem, &options.qp, Start::Cold)?;
            iterations = report.iterations;
            if report.status == qp::Status::Solved {
                self.trial(1.0);
                result = self
                    .evaluate(p, x0)
                    .filter(|&(cost, l1)| accept(cost, l1))
                    .map(|(cost, _)| cost);
            }
        }
        // the QP's constants as the linearisation wrote them, and, if the correction is
        // not taken, its step and multipliers, for the backtracking on `dz`
        let restore = result.is_none();
        for (t, (saved, k)) in self.saved.iter().zip(self.problem.knots_mut()).enumerate() {
            k.f = saved.f;
            k.g_lower = saved.g_lower;
            k.g_upper = saved.g_upper;
            if restore {
                self.qp.states_mut()[t] = saved.dx;
                self.qp.costates_mut()[t] = saved.pi;
                self.qp.multipliers_mut()[t] = saved.lambda;
                if t < n {
                    self.qp.controls_mut()[t] = saved.du;
                }
            }
        }
        Ok((result, iterations))
    }

    /// Solves the QP that [`Sqp::linearise`] wrote (with its initial gap and any proximal
    /// term already in): not convex with the dynamics' curvature, this iteration's
    /// Gauss-Newton QP instead (the costs' Hessians only, convex for convex costs; shifted
    /// only if still not); an infeasible linearisation, solved again aiming at the fraction
    /// `theta` of the violation (Vardi's relaxation), down to where the zero step is
    /// feasible. `Err(status)`: the model turned non-finite in the Gauss-Newton
    /// re-linearisation.
    pub(super) fn convexified_qp<M, C, T, K, KT, H, const NCS: usize, const NCT: usize>(
        &mut self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        _: &H,
        options: &Options,
        proximal: f64,
    ) -> Result<Result<QpStep, Status>, SqpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
        H: Curvature<NX, NU, M>,
    {
        let (mut report, mut shift, mut iterations) = self.solve_qp(options, !H::SECOND_ORDER)?;
        let mut gauss_newton = false;
        if H::SECOND_ORDER
            && matches!(
                report.status,
                qp::Status::NotConvex { .. } | qp::Status::DualInfeasible { .. }
            )
        {
            if let Err(status) = self.linearise(p, x0, &CostsOnly) {
                return Ok(Err(status));
            }
            self.add_diagonal(proximal);
            gauss_newton = true;
            let (r, s, i) = self.solve_qp(options, true)?;
            (report, shift, iterations) = (r, s, iterations + i);
        }
        let mut theta = 1.0;
        while matches!(report.status, qp::Status::PrimalInfeasible { .. })
            && theta * options.relaxation >= options.min_relaxation
        {
            self.relax(options.relaxation);
            theta *= options.relaxation;
            let (r, s, i) = self.solve_qp(options, true)?;
            (report, shift, iterations) = (r, shift.max(s), iterations + i);
        }
        Ok(Ok(QpStep {
            report,
            shift,
            iterations,
            gauss_newton,
            theta,
        }))
    }

    /// Writes the QP at the iterate: the costs' gradients and Hessians (plus the dynamics'
    /// curvature), the Jacobians, the defects, the constraint rows and the boxes, all in step
    /// variables; returns the KKT residuals there, or the status naming what was not finite.
    pub(super) fn linearise<M, C, T, K, KT, H, const NCS: usize, const NCT: usize>(
        &mut self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        curvature: &H,
    ) -> Result<Kkt, Status>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
        H: Curvature<NX, NU, M>,
    {
        let n = self.horizon();
        let stage_kinds = p.stage_constraint.kinds();
        let terminal_kinds = p.terminal_constraint.kinds();
        let non_finite = |what, knot| Status::NonFinite { what, knot };
        let finite = |v: &[f64]| v.iter().all(|e| e.is_finite());
        let mut kkt = Kkt::default();
        let gap = x0 - self.xs[0];
        kkt.violation = gap.amax();
        kkt.l1 = gap.abs().sum();
        let mut d = StageDerivatives::default();
        let (mut cx, mut cu) = (SMatrix::<f64, NCS, NX>::zeros(), SMatrix::zeros());
        for t in 0..n {
            let (x, u) = (&self.xs[t], &self.us[t]);
            let knot = self.problem.knot_mut(t);
            let next = p.dynamics.linearize(x, u, &mut knot.a, &mut knot.b);
            if !(finite(next.as_slice()) && finite(knot.a.as_slice()) && finite(knot.b.as_slice()))
            {
                return Err(non_finite(Quantity::Dynamics, t));
            }
            knot.f = next - self.xs[t + 1];
            kkt.violation = kkt.violation.max(knot.f.amax());
            kkt.l1 += knot.f.abs().sum();
            let value = p.cost.derivatives(t, x, u, &mut d);
            knot.lxx = d.lxx;
            knot.lux = d.lux;
            knot.luu = d.luu;
            knot.lx = d.lx;
            knot.lu = d.lu;
            curvature.add(p.dynamics, x, u, &self.pis[t + 1], knot);
            let stage = [
                value,
                knot.lxx.amax(),
                knot.lux.amax(),
                knot.luu.amax(),
                knot.lx.amax(),
                knot.lu.amax(),
            ];
            if !finite(&stage) {
                return Err(non_finite(Quantity::StageCost, t));
            }
            kkt.cost += value;
            let c = p.stage_constraint.jacobians(t, x, u, &mut cx, &mut cu);
            if !(finite(c.as_slice()) && finite(cx.as_slice()) && finite(cu.as_slice())) {
                return Err(non_finite(Quantity::StageConstraint, t));
            }
            let (sum, max) = row_violation(&stage_kinds, &c);
            write_rows(knot, &stage_kinds, &c, &cx, Some(&cu));
            write_box(&p.control_bounds, u, &mut knot.u_lower, &mut knot.u_upper);
            knot.x_penalty = p.state_penalty;
            let (hard, price) = if t == 0 {
                knot.x_lower.fill(f64::NEG_INFINITY);
                knot.x_upper.fill(f64::INFINITY);
                (0.0, 0.0)
            } else {
                write_box(&p.state_bounds, x, &mut knot.x_lower, &mut knot.x_upper);
                p.state_bounds.priced(x, &p.state_penalty)
            };
            kkt.l1 += sum + p.control_bounds.violation(u) + hard;
            kkt.soft += price;
            kkt.violation = kkt.violation.max(max).max(box_max(knot));
        }
        let x = &self.xs[n];
        let mut d = TerminalDerivatives::default();
        let value = p.terminal.derivatives(x, &mut d);
        if !(value.is_finite() && finite(d.lx.as_slice()) && finite(d.lxx.as_slice())) {
            return Err(non_finite(Quantity::TerminalCost, n));
        }
        kkt.cost += value;
        let mut cx = SMatrix::<f64, NCT, NX>::zeros();
        let c = p.terminal_constraint.jacobian(x, &mut cx);
        if !(finite(c.as_slice()) && finite(cx.as_slice())) {
            return Err(non_finite(Quantity::TerminalConstraint, n));
        }
        let (sum, max) = row_violation(&terminal_kinds, &c);
        let knot = self.problem.knot_mut(n);
        knot.lxx = d.lxx;
        knot.lx = d.lx;
        write_rows(knot, &terminal_kinds, &c, &cx, None);
        write_box(&p.state_bounds, x, &mut knot.x_lower, &mut knot.x_upper);
        knot.x_penalty = p.state_penalty;
        let (hard, price) = p.state_bounds.priced(x, &p.state_penalty);
        kkt.l1 += sum + hard;
        kkt.soft += price;
        kkt.violation = kkt.violation.max(max).max(box_max(knot));
        kkt.cost += kkt.soft;
        self.residuals(&mut kkt);
        Ok(kkt)
    }

    /// The Lagrangian's gradient and the complementarity at the iterate, from the QP's data
    /// (written by [`Sqp::linearise`]) and the multipliers.
    pub(super) fn residuals(&self, kkt: &mut Kkt) {
        let n = self.horizon();
        let knots = self.problem.knots();
        for t in 0..=n {
            let (k, l) = (&knots[t], &self.lambda[t]);
            let mut gx = k.lx - self.pis[t];
            gx += sides(&k.x_lower, &k.x_upper, &k.x_penalty, &l.x, kkt);
            let rows = sides(&k.g_lower, &k.g_upper, &k.g_penalty, &l.g, kkt);
            gx += k.d.tr_mul(&rows);
            kkt.multipliers = kkt.multipliers.max(self.pis[t].amax());
            if t < n {
                gx += k.a.tr_mul(&self.pis[t + 1]);
                let mut gu = k.lu + k.b.tr_mul(&self.pis[t + 1]) + k.e.tr_mul(&rows);
                gu += sides(&k.u_lower, &k.u_upper, &k.u_penalty, &l.u, kkt);
                kkt.stationarity = kkt.stationarity.max(gu.amax());
            }
            // x_0 is fixed: its gradient has no condition
            if t > 0 {
                kkt.stationarity = kkt.stationarity.max(gx.amax());
            }
        }
    }

    /// Solves the QP in the workspace, and (if `shift`) shifts its Hessian by `delta I`
    /// while the Riccati factorisation finds it not convex or it is unbounded (a linear
    /// objective, as the rocket's first QP with zero multipliers: the shift is then a
    /// proximal term); returns the report, the shift
    /// (0: none) and the interior-point iterations over the tries.
    fn solve_qp(
        &mut self,
        options: &Options,
        shift: bool,
    ) -> Result<(qp::Report, f64, usize), SqpError> {
        let n = self.horizon();
        let mut report = self.qp.solve(&self.problem, &options.qp, Start::Cold)?;
        let mut iterations = report.iterations;
        let unbounded = |s: &qp::Status| {
            matches!(
                s,
                qp::Status::NotConvex { .. } | qp::Status::DualInfeasible { .. }
            )
        };
        if !shift || !unbounded(&report.status) {
            return Ok((report, 0.0, iterations));
        }
        let scale = self
            .problem
            .knots()
            .iter()
            .enumerate()
            .map(|(t, k)| {
                let stage = if t < n {
                    k.lux.amax().max(k.luu.amax())
                } else {
                    0.0
                };
                k.lxx.amax().max(stage)
            })
            .fold(1.0, f64::max);
        let (mut shift, mut applied) = (options.shift_initial * scale, 0.0);
        loop {
            self.add_diagonal(shift - applied);
            applied = shift;
            report = self.qp.solve(&self.problem, &options.qp, Start::Cold)?;
            iterations += report.iterations;
            if !unbounded(&report.status)
                || shift * options.shift_factor > options.shift_max * scale
            {
                return Ok((report, shift, iterations));
            }
            shift *= options.shift_factor;
        }
    }

    /// Adds `delta I` to every stage's Hessian block and the terminal one.
    fn add_diagonal(&mut self, delta: f64) {
        if delta == 0.0 {
            return;
        }
        let n = self.horizon();
        for (t, k) in self.problem.knots_mut().iter_mut().enumerate() {
            for i in 0..NX {
                k.lxx[(i, i)] += delta;
            }
            if t < n {
                for i in 0..NU {
                    k.luu[(i, i)] += delta;
                }
            }
        }
    }

    /// Scales the QP's violated constraints by `factor`: the defects, the initial gap, and
    /// the bounds (in step variables) a zero step violates, so that the zero step becomes
    /// feasible as the scaling goes to zero.
    fn relax(&mut self, factor: f64) {
        let n = self.horizon();
        if let InitialState::Fixed(gap) = &mut self.problem.x0 {
            *gap *= factor;
        }
        // a soft row is never what makes the QP infeasible
        let shrink = |lower: &mut [f64], upper: &mut [f64], l1: &[f64]| {
            for ((lo, hi), l1) in lower.iter_mut().zip(upper.iter_mut()).zip(l1) {
                if l1.is_finite() {
                    continue;
                }
                if *lo > 0.0 {
                    *lo *= factor;
                }
                if *hi < 0.0 {
                    *hi *= factor;
                }
            }
        };
        for (t, k) in self.problem.knots_mut().iter_mut().enumerate() {
            if t < n {
                k.f *= factor;
                shrink(
                    k.u_lower.as_mut_slice(),
                    k.u_upper.as_mut_slice(),
                    k.u_penalty.l1.as_slice(),
                );
            }
            shrink(
                k.x_lower.as_mut_slice(),
                k.x_upper.as_mut_slice(),
                k.x_penalty.l1.as_slice(),
            );
            shrink(
                k.g_lower.as_mut_slice(),
                k.g_upper.as_mut_slice(),
                k.g_penalty.l1.as_slice(),
            );
        }
    }

    /// The largest multiplier of the QP's solution (dynamics and every hard bounded side;
    /// a soft side's is at most its price, which the objective already holds).
    fn qp_multipliers(&self) -> f64 {
        let mut max = 0.0f64;
        for pi in self.qp.costates() {
            max = max.max(pi.amax());
        }
        for (l, k) in self.qp.multipliers().iter().zip(self.problem.knots()) {
            max = max
                .max(hard_max(&l.x, &k.x_penalty))
                .max(hard_max(&l.u, &k.u_penalty))
                .max(hard_max(&l.g, &k.g_penalty));
        }
        max
    }

    /// The objective's slope along the QP's step, and `|dz|_inf`: the costs' directional
    /// derivative `grad' dz`, and for the soft bounds' price (`soft` at the iterate, convex
    /// and piecewise smooth) its change in the QP's model, which bounds its directional
    /// derivative from above (so Armijo's test stays satisfiable).
    fn slope(&self, soft: f64) -> (f64, f64) {
        let n = self.horizon();
        let knots = self.problem.knots();
        let (dxs, dus) = (self.qp.states(), self.qp.controls());
        let (mut slope, mut step) = (knots[n].lx.dot(&dxs[n]), dxs[n].amax());
        for t in 0..n {
            slope += knots[t].lx.dot(&dxs[t]) + knots[t].lu.dot(&dus[t]);
            step = step.max(dxs[t].amax()).max(dus[t].amax());
        }
        if soft > 0.0
            || knots
                .iter()
                .any(|k| (0..NX).any(|i| k.x_penalty.is_soft(i)))
        {
            let mut model = 0.0;
            for (k, v) in knots.iter().zip(self.qp.violations()) {
                for i in (0..NX).filter(|&i| k.x_penalty.is_soft(i)) {
                    model += k.x_penalty.cost(i, v.x.lower[i]) + k.x_penalty.cost(i, v.x.upper[i]);
                }
            }
            slope += model - soft;
        }
        (slope, step)
    }

    /// The trial iterate `z + alpha dz`.
    pub(super) fn trial(&mut self, alpha: f64) {
        for (x, (x0, dx)) in self
            .xs_try
            .iter_mut()
            .zip(self.xs.iter().zip(self.qp.states()))
        {
            *x = x0 + dx * alpha;
        }
        for (u, (u0, du)) in self
            .us_try
            .iter_mut()
            .zip(self.us.iter().zip(self.qp.controls()))
        {
            *u = u0 + du * alpha;
        }
    }

    /// The cost and the l1 violation of the trial iterate (`None`: not finite).
    fn evaluate<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
    ) -> Option<(f64, f64)>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
    {
        let n = self.horizon();
        let (xs, us) = (&self.xs_try, &self.us_try);
        let stage_kinds = p.stage_constraint.kinds();
        let mut l1 = (x0 - xs[0]).abs().sum();
        let mut cost = 0.0;
        for t in 0..n {
            let (x, u) = (&xs[t], &us[t]);
            l1 += (p.dynamics.step(x, u) - xs[t + 1]).abs().sum();
            l1 += row_violation(&stage_kinds, &p.stage_constraint.value(t, x, u)).0;
            l1 += p.control_bounds.violation(u);
            if t > 0 {
                let (hard, price) = p.state_bounds.priced(x, &p.state_penalty);
                l1 += hard;
                cost += price;
            }
            cost += p.cost.value(t, x, u);
        }
        let x = &xs[n];
        l1 += row_violation(
            &p.terminal_constraint.kinds(),
            &p.terminal_constraint.value(x),
        )
        .0;
        let (hard, price) = p.state_bounds.priced(x, &p.state_penalty);
        l1 += hard;
        cost += price + p.terminal.value(x);
        (cost.is_finite() && l1.is_finite()).then_some((cost, l1))
    }

    /// Takes the trial iterate and the QP's multipliers whole (a full dual step: the QP's
    /// multipliers are the best estimate at the new point whatever the primal step length;
    /// moving them by `alpha` too left the exact Hessian weighted by stale multipliers and
    /// the steps short on the cart-pole track).
    pub(super) fn accept(&mut self) {
        self.xs.copy_from_slice(&self.xs_try);
        self.us.copy_from_slice(&self.us_try);
        self.pis.copy_from_slice(self.qp.costates());
        self.lambda.copy_from_slice(self.qp.multipliers());
    }
}

/// The largest violation of a knot's boxes and rows (in step variables, at the iterate:
/// `lower > 0` or `upper < 0`).
fn box_max<const NX: usize, const NU: usize, const NC: usize>(k: &Knot<NX, NU, NC>) -> f64 {
    let mut max = 0.0f64;
    for (lower, upper, l1) in [
        (
            k.x_lower.as_slice(),
            k.x_upper.as_slice(),
            k.x_penalty.l1.as_slice(),
        ),
        (
            k.u_lower.as_slice(),
            k.u_upper.as_slice(),
            k.u_penalty.l1.as_slice(),
        ),
        (
            k.g_lower.as_slice(),
            k.g_upper.as_slice(),
            k.g_penalty.l1.as_slice(),
        ),
    ] {
        for ((lo, hi), l1) in lower.iter().zip(upper).zip(l1) {
            // a soft row's violation is priced in the objective, not a violation
            if !l1.is_finite() {
                max = max.max(*lo).max(-hi);
            }
        }
    }
    max
}

fn zero_rows<const NX: usize, const NU: usize, const NC: usize>() -> Rows<NX, NU, NC> {
    fn zero<const N: usize>() -> Sides<N> {
        Sides {
            lower: SVector::zeros(),
            upper: SVector::zeros(),
        }
    }
    Rows {
        x: zero(),
        u: zero(),
        g: zero(),
    }
}

/// The largest multiplier of the hard rows among `sides`.
fn hard_max<const N: usize>(sides: &Sides<N>, penalty: &Penalty<N>) -> f64 {
    (0..N)
        .filter(|&i| !penalty.is_soft(i))
        .map(|i| sides.lower[i].abs().max(sides.upper[i].abs()))
        .fold(0.0, f64::max)
}

/// `b` (the bounds `what`) has no NaN and no pair with `lower > upper`.
fn check_bounds<const N: usize>(what: Argument, b: &Bounds<N>) -> Result<(), SqpError> {
    for i in 0..N {
        let (lo, hi) = (b.lower[i], b.upper[i]);
        if lo.is_nan() || hi.is_nan() {
            return Err(SqpError::NonFinite {
                what,
                knot: 0,
                index: i,
            });
        }
        if lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(SqpError::InvertedBounds {
                what,
                index: i,
                lower: lo,
                upper: hi,
            });
        }
    }
    Ok(())
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use nalgebra::{SMatrix, SVector, matrix, vector};

    use super::{CostsOnly, Sqp};
    use crate::model::{
        ConstraintKind, Dynamics, QuadraticCost, QuadraticTerminalCost, StageConstraint,
    };
    use crate::qp::{self, InitialState, Start};
    use crate::sqp::{Options, Problem};

    /// `x+ = x + 0.1 sin(u) + 0.05 x^2`: curved in both variables.
    struct Curved;

    impl Dynamics<1, 1> for Curved {
        fn step(&self, x: &SVector<f64, 1>, u: &SVector<f64, 1>) -> SVector<f64, 1> {
            vector![x[0] + 0.1 * u[0].sin() + 0.05 * x[0] * x[0]]
        }

        fn linearize(
            &self,
            x: &SVector<f64, 1>,
            u: &SVector<f64, 1>,
            fx: &mut SMatrix<f64, 1, 1>,
            fu: &mut SMatrix<f64, 1, 1>,
        ) -> SVector<f64, 1> {
            *fx = matrix![1.0 + 0.1 * x[0]];
            *fu = matrix![0.1 * u[0].cos()];
            self.step(x, u)
        }
    }

    /// `x^2 + u^2 = 1` at every knot: a curved stage row.
    struct Circle;

    impl StageConstraint<1, 1, 1> for Circle {
        fn kinds(&self) -> [ConstraintKind; 1] {
            [ConstraintKind::Equality]
        }

        fn value(&self, _: usize, x: &SVector<f64, 1>, u: &SVector<f64, 1>) -> SVector<f64, 1> {
            vector![x[0] * x[0] + u[0] * u[0] - 1.0]
        }

        fn jacobians(
            &self,
            t: usize,
            x: &SVector<f64, 1>,
            u: &SVector<f64, 1>,
            cx: &mut SMatrix<f64, 1, 1>,
            cu: &mut SMatrix<f64, 1, 1>,
        ) -> SVector<f64, 1> {
            *cx = matrix![2.0 * x[0]];
            *cu = matrix![2.0 * u[0]];
            self.value(t, x, u)
        }
    }

    /// The second-order correction on a small step from a point near the feasible set: the
    /// corrected trial violates the curved defects and rows by a fraction of what the plain
    /// full step does (the linearisation's error is second order, the corrected one's
    /// third), and whether the corrected step is taken or not, the QP's constants are the
    /// linearisation's again bit for bit; a rejected one leaves the QP's step and
    /// multipliers as they were, for the backtracking.
    #[test]
    fn a_second_order_correction_removes_the_curvature_error_and_restores_the_qp() {
        let horizon = 3;
        let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity());
        let terminal = QuadraticTerminalCost::new(SMatrix::identity(), SVector::zeros());
        let p = Problem::new(&Curved, &cost, &terminal)
            .with_constraints(&Circle, &crate::model::Unconstrained);
        let x0 = vector![0.3];
        let options = Options::default();
        let mut sqp = Sqp::<1, 1, 1>::new(horizon);
        // a guess near the circle and near the dynamics (as many rows as variables: the
        // step is the constraints' Newton step, small with the guess's error)
        sqp.xs[0] = x0;
        for t in 0..horizon {
            sqp.us[t] = vector![(1.0 - sqp.xs[t][0].powi(2)).sqrt() + 0.01];
            sqp.xs[t + 1] = Curved.step(&sqp.xs[t], &sqp.us[t]) + vector![0.01];
        }
        sqp.linearise(&p, &x0, &CostsOnly).unwrap();
        sqp.problem.x0 = InitialState::Fixed(x0 - sqp.xs[0]);
        let report = sqp
            .qp
            .solve(&sqp.problem, &options.qp, Start::Cold)
            .unwrap();
        assert_eq!(report.status, qp::Status::Solved);
        let step = (sqp.qp.states().to_vec(), sqp.qp.controls().to_vec());
        let duals = (sqp.qp.costates().to_vec(), sqp.qp.multipliers().to_vec());
        let constants: Vec<_> = sqp
            .problem
            .knots()
            .iter()
            .map(|k| (k.f, k.g_lower, k.g_upper))
            .collect();
        let check_constants = |sqp: &Sqp<1, 1, 1>| {
            for (k, c) in sqp.problem.knots().iter().zip(&constants) {
                assert_eq!((k.f, k.g_lower, k.g_upper), *c);
            }
        };
        sqp.trial(1.0);
        let (_, plain) = sqp.evaluate(&p, &x0).unwrap();

        let (rejected, iterations) = sqp
            .second_order_correction(&p, &x0, &options, |_, _| false)
            .unwrap();
        assert!(rejected.is_none() && iterations > 0);
        check_constants(&sqp);
        assert_eq!((sqp.qp.states().to_vec(), sqp.qp.controls().to_vec()), step);
        assert_eq!(
            (sqp.qp.costates().to_vec(), sqp.qp.multipliers().to_vec()),
            duals
        );

        sqp.trial(1.0);
        let violation = std::cell::Cell::new(f64::NAN);
        let (taken, _) = sqp
            .second_order_correction(&p, &x0, &options, |_, l1| {
                violation.set(l1);
                true
            })
            .unwrap();
        assert!(taken.is_some());
        check_constants(&sqp);
        assert!(sqp.qp.states() != &step.0[..]);
        let corrected = violation.get();
        assert!(
            plain > 1e-4,
            "the full step's curvature error is visible: {plain}"
        );
        println!("violation: {corrected} corrected, {plain} plain");
        // measured: 2.8e-6 against 7.3e-4
        assert!(corrected < 0.01 * plain, "{corrected} against {plain}");
    }
}
