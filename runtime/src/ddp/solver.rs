//! The workspace and the iteration: derivatives along the trajectory, the backward pass
//! (gap-aware, optionally second order, optionally box-constrained), the forward pass with gap
//! closing, the line search and the regularisation schedule.

use nalgebra::{SMatrix, SVector};

use super::DdpError;
use super::error::Argument;
use super::knot::{self, KnotInput, KnotOutput};
use super::report::{
    Flow, IterationLog, Observer, Options, Profile, Quantity, Solution, Status, Stopwatch,
    Unobserved,
};
#[cfg(feature = "std")]
use super::storage::Heap;
use super::storage::{Fixed, IterationRecord, Storage};
use crate::model::ode::StageSensitivities;
use crate::model::{
    Dynamics, MaybeSecondOrder, SecondOrderDynamics, StageCost, StageDerivatives, TerminalCost,
    TerminalDerivatives,
};

/// Box bounds on every control: `lower <= u_t <= upper` componentwise (an infinite entry
/// leaves that side free).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlBounds<const NU: usize> {
    /// Lower bounds.
    pub lower: SVector<f64, NU>,
    /// Upper bounds.
    pub upper: SVector<f64, NU>,
}

impl<const NU: usize> ControlBounds<NU> {
    /// `u` projected on the box, componentwise.
    pub fn project(&self, u: &SVector<f64, NU>) -> SVector<f64, NU> {
        u.zip_zip_map(&self.lower, &self.upper, |v, l, h| v.max(l).min(h))
    }
}

/// The optimal-control problem: `min sum_t l(x_t, u_t, t) + lf(x_T)` subject to
/// `x_{t+1} = F(x_t, u_t)`, `x_0` given, and optionally box bounds on the controls.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a, M, C, T, const NU: usize> {
    /// The dynamics `F`.
    pub dynamics: &'a M,
    /// The stage cost `l`.
    pub cost: &'a C,
    /// The terminal cost `lf`.
    pub terminal: &'a T,
    /// Control bounds (`None`: unconstrained).
    pub bounds: Option<ControlBounds<NU>>,
}

impl<'a, M, C, T, const NU: usize> Problem<'a, M, C, T, NU> {
    /// An unconstrained problem.
    pub fn new(dynamics: &'a M, cost: &'a C, terminal: &'a T) -> Self {
        Self {
            dynamics,
            cost,
            terminal,
            bounds: None,
        }
    }

    /// The same problem with control bounds.
    pub fn with_bounds(mut self, lower: SVector<f64, NU>, upper: SVector<f64, NU>) -> Self {
        self.bounds = Some(ControlBounds { lower, upper });
        self
    }

    /// The same costs and bounds on other dynamics (the second-order part of the same model,
    /// [`MaybeSecondOrder::second_order`]).
    fn on<'d, D>(&self, dynamics: &'d D) -> Problem<'d, D, C, T, NU>
    where
        'a: 'd,
    {
        Problem {
            dynamics,
            cost: self.cost,
            terminal: self.terminal,
            bounds: self.bounds,
        }
    }
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum WarmStart<'a, const NX: usize, const NU: usize> {
    /// Zero controls (projected on the bounds), rolled out from `x0`.
    Zero,
    /// The solver's own last trajectory, states and controls, as a multiple-shooting start
    /// (its first gap `x0 - x_0` closes along the iterations): a re-solve from a nearby `x0`
    /// or with changed weights, without copying anything out. Before any solve that
    /// trajectory is all zeros.
    Last,
    /// Controls `u_0 .. u_{T-1}`, rolled out from `x0` (single shooting: no gaps).
    Controls(&'a [SVector<f64, NU>]),
    /// A state trajectory `x_0 .. x_T` and controls that need not be dynamically consistent
    /// (multiple shooting, as Crocoddyl's FDDP): the gaps `F(x_t, u_t) - x_{t+1}` and
    /// `x0 - x_0` close along the iterations (a full step closes them all).
    Trajectory {
        /// States, `T + 1` of them.
        states: &'a [SVector<f64, NX>],
        /// Controls, `T` of them.
        controls: &'a [SVector<f64, NU>],
    },
}

/// How the second-order dynamics term enters the backward pass.
trait Curvature<const NX: usize, const NU: usize, M> {
    /// Whether [`Curvature::add`] adds anything (DDP), so that a Gauss-Newton fallback differs.
    const SECOND_ORDER: bool;

    /// Whether [`Curvature::linearize`] keeps stage sensitivities for [`Curvature::add`].
    fn keeps(&self, m: &M) -> bool;

    /// The step and its Jacobians at `(x, u)`, keeping in `kept` (where given) what `add`
    /// will use at the same point.
    fn linearize(
        &self,
        m: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
        kept: Option<&mut StageSensitivities<NX, NU>>,
    ) -> SVector<f64, NX>;

    /// Adds the Hessian blocks of `lambda' F` at `(x, u)` to the `Q` blocks (`Q_ux` as its
    /// transpose `Q_xu`, the layout of [`knot`]), from what `linearize` kept where given.
    #[allow(clippy::too_many_arguments)]
    fn add(
        &self,
        m: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        kept: Option<&StageSensitivities<NX, NU>>,
        qxx: &mut SMatrix<f64, NX, NX>,
        qxu: &mut SMatrix<f64, NX, NU>,
        quu: &mut SMatrix<f64, NU, NU>,
    );
}

/// iLQR: first-order dynamics.
struct FirstOrder;

impl<const NX: usize, const NU: usize, M: Dynamics<NX, NU>> Curvature<NX, NU, M> for FirstOrder {
    const SECOND_ORDER: bool = false;

    fn keeps(&self, _: &M) -> bool {
        false
    }

    #[inline(always)]
    fn linearize(
        &self,
        m: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
        _: Option<&mut StageSensitivities<NX, NU>>,
    ) -> SVector<f64, NX> {
        m.linearize(x, u, fx, fu)
    }

    #[inline(always)]
    fn add(
        &self,
        _: &M,
        _: &SVector<f64, NX>,
        _: &SVector<f64, NU>,
        _: &SVector<f64, NX>,
        _: Option<&StageSensitivities<NX, NU>>,
        _: &mut SMatrix<f64, NX, NX>,
        _: &mut SMatrix<f64, NX, NU>,
        _: &mut SMatrix<f64, NU, NU>,
    ) {
    }
}

/// DDP: the lambda-contracted second-order term.
struct SecondOrder;

impl<const NX: usize, const NU: usize, M: SecondOrderDynamics<NX, NU>> Curvature<NX, NU, M>
    for SecondOrder
{
    const SECOND_ORDER: bool = true;

    fn keeps(&self, m: &M) -> bool {
        m.keeps_stage_sensitivities()
    }

    #[inline(always)]
    fn linearize(
        &self,
        m: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
        kept: Option<&mut StageSensitivities<NX, NU>>,
    ) -> SVector<f64, NX> {
        match kept {
            Some(kept) => m.linearize_keeping(x, u, fx, fu, kept),
            None => m.linearize(x, u, fx, fu),
        }
    }

    #[inline(always)]
    fn add(
        &self,
        m: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        kept: Option<&StageSensitivities<NX, NU>>,
        qxx: &mut SMatrix<f64, NX, NX>,
        qxu: &mut SMatrix<f64, NX, NU>,
        quu: &mut SMatrix<f64, NU, NU>,
    ) {
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        match kept {
            Some(kept) => m.lambda_hessian_kept(x, u, lambda, kept, &mut hxx, &mut hux, &mut huu),
            None => m.lambda_hessian(x, u, lambda, &mut hxx, &mut hux, &mut huu),
        }
        *qxx += hxx;
        *qxu += hux.transpose();
        *quu += huu;
    }
}

/// The curvature term at one knot, for the backward kernel: a struct rather than a closure so
/// that `add` (with the lambda-Hessian's sweep, which the models' methods inline) is inlined
/// into the kernel's vectorised build, where a closure was left out of line at the baseline.
struct KnotCurvature<'a, H, M, const NX: usize, const NU: usize> {
    /// `None` where the term does not apply (iLQR's step).
    curvature: Option<&'a H>,
    m: &'a M,
    x: &'a SVector<f64, NX>,
    u: &'a SVector<f64, NU>,
    kept: Option<&'a StageSensitivities<NX, NU>>,
}

impl<H: Curvature<NX, NU, M>, M, const NX: usize, const NU: usize> knot::AddCurvature<NX, NU>
    for KnotCurvature<'_, H, M, NX, NU>
{
    #[inline(always)]
    fn add(
        self,
        lambda: &SVector<f64, NX>,
        qxx: &mut SMatrix<f64, NX, NX>,
        qxu: &mut SMatrix<f64, NX, NU>,
        quu: &mut SMatrix<f64, NU, NU>,
    ) {
        if let Some(c) = self.curvature {
            c.add(self.m, self.x, self.u, lambda, self.kept, qxx, qxu, quu);
        }
    }
}

/// Which of the two solvers runs ([`Solver::solve`], each MPC step). The method is a value,
/// so the dynamics' traits cannot be checked against it at compile time: the model declares
/// its derivatives through [`MaybeSecondOrder`] instead, and [`Method::Ddp`] on a model
/// without the second-order part is [`DdpError::SecondOrderUnavailable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// iLQR: first-order dynamics (any [`MaybeSecondOrder`], with or without the second-order
    /// part).
    Ilqr,
    /// DDP: with the second-order dynamics term (a [`MaybeSecondOrder`] whose `second_order`
    /// is `Some`: every [`SecondOrderDynamics`]).
    Ddp,
}

impl Method {
    /// Both, DDP first.
    pub const BOTH: [Method; 2] = [Method::Ddp, Method::Ilqr];

    /// `"DDP"` or `"iLQR"`, for logs and titles.
    pub fn name(self) -> &'static str {
        match self {
            Method::Ddp => "DDP",
            Method::Ilqr => "iLQR",
        }
    }

    /// `"ddp"` or `"ilqr"`, for file names and keys.
    pub fn key(self) -> &'static str {
        match self {
            Method::Ddp => "ddp",
            Method::Ilqr => "ilqr",
        }
    }
    /// Whether this method can run on `dynamics`: [`DdpError::SecondOrderUnavailable`] for
    /// [`Method::Ddp`] on a model without second derivatives. The solvers that take a method
    /// at run time check it before they change anything.
    pub(crate) fn runs_on<const NX: usize, const NU: usize>(
        self,
        dynamics: &impl MaybeSecondOrder<NX, NU>,
    ) -> Result<(), DdpError> {
        match (self, dynamics.second_order()) {
            (Method::Ddp, None) => Err(DdpError::SecondOrderUnavailable),
            _ => Ok(()),
        }
    }
}

/// The iLQR / DDP / FDDP solver: a workspace for one horizon `T`, built once and reused by
/// every solve (the iterations allocate nothing). Its buffers live where the [`Storage`] `S`
/// puts them: on the heap by default ([`Solver::new`] takes the horizon; `std` only), or inline
/// for a horizon fixed at compile time ([`Fixed`], [`Solver::fixed`]; also without `std`).
#[derive(Debug, Clone)]
pub struct Solver<
    const NX: usize,
    const NU: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    xs: S::Buf<SVector<f64, NX>>,
    us: S::Buf<SVector<f64, NU>>,
    xs_try: S::Buf<SVector<f64, NX>>,
    us_try: S::Buf<SVector<f64, NU>>,
    /// `gaps[0] = x0 - x_0`, `gaps[t + 1] = F(x_t, u_t) - x_{t+1}`.
    gaps: S::Buf<SVector<f64, NX>>,
    fx: S::Buf<SMatrix<f64, NX, NX>>,
    fu: S::Buf<SMatrix<f64, NX, NU>>,
    stage: S::Buf<StageDerivatives<NX, NU>>,
    /// The model's Jacobians are constant: the last derivative sweep wrote `fx[0]`, `fu[0]`
    /// only, and every knot reads those.
    shared_jacobians: bool,
    /// The stage cost's Hessians are constant: the last sweep wrote them into `stage[0]` only
    /// (the gradients at every knot), and every knot reads them there.
    shared_hessians: bool,
    terminal: TerminalDerivatives<NX>,
    gains: S::Buf<SMatrix<f64, NU, NX>>,
    feedforwards: S::Buf<SVector<f64, NU>>,
    vx: S::Buf<SVector<f64, NX>>,
    vxx: S::Buf<SMatrix<f64, NX, NX>>,
    clamped: S::Buf<[bool; NU]>,
    /// Each knot's stage sensitivities from the derivative pass, for the lambda-Hessians of
    /// the backward passes (DDP on a model that keeps them; built at its first such solve).
    kept: S::Kept<StageSensitivities<NX, NU>>,
    /// Whether the solve under way keeps them.
    keeping: bool,
    /// [`Options::regularize_value_hessian`] of the solve under way.
    regularize_value: bool,
    log: S::Log<IterationLog>,
    profile: Profile,
}

/// What one backward pass found.
#[derive(Debug, Clone, Copy, Default)]
struct Backward {
    /// The linear term of the expected reduction (`d1` of `alpha d1 + alpha^2 d2 / 2`), gaps
    /// not yet counted.
    dg: f64,
    /// The quadratic term, gaps not yet counted.
    dq: f64,
    gradient: f64,
    clamped: usize,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize> Solver<NX, NU, Heap> {
    /// A workspace on the heap for `horizon` controls (`horizon + 1` states).
    pub fn new(horizon: usize) -> Self {
        Self::with_horizon(horizon)
    }
}

impl<const NX: usize, const NU: usize, const KNOTS: usize, const KEPT: usize>
    Solver<NX, NU, Fixed<KNOTS, KEPT>>
{
    /// A workspace inline for `KNOTS` knots: horizon `T = KNOTS - 1` (`Solver::<4, 1,
    /// Fixed<51>>::fixed()` solves over 50 controls). No allocation; `KNOTS < 2` leaves no
    /// control, which a solve reports as [`DdpError::EmptyHorizon`].
    pub fn fixed() -> Self {
        Self::with_horizon(KNOTS.saturating_sub(1))
    }
}

impl<const NX: usize, const NU: usize, const KNOTS: usize, const KEPT: usize> Default
    for Solver<NX, NU, Fixed<KNOTS, KEPT>>
{
    fn default() -> Self {
        Self::fixed()
    }
}

impl<const NX: usize, const NU: usize, S: Storage> Solver<NX, NU, S> {
    /// A workspace for `n` controls (`n + 1` states) in `S`'s buffers.
    fn with_horizon(n: usize) -> Self {
        Self {
            xs: S::buffer(n + 1, SVector::zeros()),
            us: S::buffer(n, SVector::zeros()),
            xs_try: S::buffer(n + 1, SVector::zeros()),
            us_try: S::buffer(n, SVector::zeros()),
            gaps: S::buffer(n + 1, SVector::zeros()),
            fx: S::buffer(n, SMatrix::zeros()),
            fu: S::buffer(n, SMatrix::zeros()),
            stage: S::buffer(n, StageDerivatives::default()),
            shared_jacobians: false,
            shared_hessians: false,
            terminal: TerminalDerivatives::default(),
            gains: S::buffer(n, SMatrix::zeros()),
            feedforwards: S::buffer(n, SVector::zeros()),
            vx: S::buffer(n + 1, SVector::zeros()),
            vxx: S::buffer(n + 1, SMatrix::zeros()),
            clamped: S::buffer(n, [false; NU]),
            kept: S::kept(0, StageSensitivities::default()),
            keeping: false,
            regularize_value: false,
            log: Default::default(),
            profile: Profile::default(),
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

    /// The gaps of the last solve: `x0 - x_0`, then `F(x_t, u_t) - x_{t+1}` (zero once a step
    /// closed them; gaps counted as closed by [`Options::gap_tolerance`] keep their size until
    /// the next step).
    pub fn gaps(&self) -> &[SVector<f64, NX>] {
        &self.gaps
    }

    /// The feedback gains `K_t` of the last backward pass (the local policy is
    /// `u = u_t + K_t (x - x_t)` at convergence).
    pub fn gains(&self) -> &[SMatrix<f64, NU, NX>] {
        &self.gains
    }

    /// The feedforward steps `k_t` of the last backward pass.
    pub fn feedforwards(&self) -> &[SVector<f64, NU>] {
        &self.feedforwards
    }

    /// The value gradients `V_x` at the knots `0 .. T` from the last backward pass.
    pub fn value_gradients(&self) -> &[SVector<f64, NX>] {
        &self.vx
    }

    /// The value Hessians `V_xx` at the knots `0 .. T` from the last backward pass.
    pub fn value_hessians(&self) -> &[SMatrix<f64, NX, NX>] {
        &self.vxx
    }

    /// Which control components were clamped at a bound in the last backward pass, per knot.
    pub fn clamped(&self) -> &[[bool; NU]] {
        &self.clamped
    }

    /// The per-iteration log of the last solve (empty unless [`Options::log`]; every
    /// iteration on the heap, the last one for [`Fixed`] storage).
    pub fn log(&self) -> &[IterationLog] {
        self.log.entries()
    }

    /// Where the last solve spent its work and time (phase times need `std`).
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// iLQR: the backward pass with first-order dynamics and the cost's own Hessians (exact,
    /// or Gauss-Newton through [`super::GaussNewton`]).
    pub fn ilqr<M, C, T>(
        &mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        self.run(problem, x0, warm, options, &FirstOrder, &mut Unobserved)
    }

    /// DDP: iLQR plus the second-order dynamics term (the Hessian of `lambda' F` with
    /// `lambda` the gap-corrected value gradient of the next knot).
    pub fn ddp<M, C, T>(
        &mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        self.run(problem, x0, warm, options, &SecondOrder, &mut Unobserved)
    }

    /// [`Solver::ilqr`] or [`Solver::ddp`], as `method` says, on any dynamics that declare
    /// whether they have second derivatives ([`MaybeSecondOrder`]: every
    /// [`SecondOrderDynamics`], and first-order models such as [`crate::model::FirstOrder`]).
    /// [`Method::Ddp`] on a model without them is [`DdpError::SecondOrderUnavailable`], before
    /// any work; on one with them it is [`Solver::ddp`], the same code.
    pub fn solve<M, C, T>(
        &mut self,
        method: Method,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError>
    where
        M: MaybeSecondOrder<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        self.observe(Unobserved)
            .solve(method, problem, x0, warm, options)
    }

    /// These solves with `observer` called after every iteration (with the iteration's log
    /// entry, whether or not [`Options::log`] records it): it can print progress, record
    /// what it likes, or stop the solve ([`Flow::Stop`] ends it as [`Status::Stopped`]).
    ///
    /// ```
    /// use costate::ddp::{Flow, Options, Problem, Solver, Status, WarmStart};
    /// use costate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
    /// use nalgebra::{matrix, vector, SMatrix, SVector};
    ///
    /// let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
    /// let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
    /// let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
    /// let problem = Problem::new(&m, &cost, &terminal);
    /// let mut solver = Solver::<2, 1>::new(50);
    /// let mut costs = Vec::new();
    /// let sol = solver
    ///     .observe(|entry: &costate::ddp::IterationLog| {
    ///         costs.push(entry.cost);
    ///         Flow::Stop // after the first iteration
    ///     })
    ///     .ilqr(&problem, &vector![1.0, 0.0], WarmStart::Zero, &Options::default())?;
    /// assert_eq!(sol.status, Status::Stopped);
    /// assert_eq!(costs.len(), 1);
    /// # Ok::<(), costate::ddp::DdpError>(())
    /// ```
    pub fn observe<O: Observer>(&mut self, observer: O) -> Observed<'_, NX, NU, S, O> {
        Observed {
            solver: self,
            observer,
        }
    }

    fn validate(
        &self,
        bounds: &Option<ControlBounds<NU>>,
        x0: &SVector<f64, NX>,
        warm: &WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<(), DdpError> {
        let n = self.horizon();
        if n == 0 {
            return Err(DdpError::EmptyHorizon);
        }
        options.validate()?;
        let finite =
            |what: Argument, knot: usize, v: &[f64]| match v.iter().position(|e| !e.is_finite()) {
                Some(index) => Err(DdpError::NonFinite { what, knot, index }),
                None => Ok(()),
            };
        finite(Argument::InitialState, 0, x0.as_slice())?;
        let controls = match warm {
            WarmStart::Zero | WarmStart::Last => &[][..],
            WarmStart::Controls(us) => us,
            WarmStart::Trajectory { states, controls } => {
                if states.len() != n + 1 {
                    return Err(DdpError::LengthMismatch {
                        what: Argument::States,
                        expected: n + 1,
                        got: states.len(),
                    });
                }
                for (t, x) in states.iter().enumerate() {
                    finite(Argument::States, t, x.as_slice())?;
                }
                controls
            }
        };
        let given = !matches!(warm, WarmStart::Zero | WarmStart::Last);
        if given && controls.len() != n {
            return Err(DdpError::LengthMismatch {
                what: Argument::Controls,
                expected: n,
                got: controls.len(),
            });
        }
        for (t, u) in controls.iter().enumerate() {
            finite(Argument::Controls, t, u.as_slice())?;
        }
        if let Some(b) = bounds {
            for i in 0..NU {
                let (lo, hi) = (b.lower[i], b.upper[i]);
                if lo.is_nan() || hi.is_nan() || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                    return Err(DdpError::NonFinite {
                        what: Argument::ControlBounds,
                        knot: 0,
                        index: i,
                    });
                }
                if lo > hi {
                    return Err(DdpError::InvertedBounds {
                        index: i,
                        lower: lo,
                        upper: hi,
                    });
                }
            }
        }
        Ok(())
    }

    /// One solve, profiled.
    fn run<M, C, T, H, O>(
        &mut self,
        p: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
        curvature: &H,
        observer: &mut O,
    ) -> Result<Solution, DdpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        H: Curvature<NX, NU, M>,
        O: Observer,
    {
        let clock = Stopwatch::start();
        self.profile = Profile::default();
        // the whole solve in the widest build the CPU runs: the sweeps inline the models'
        // small fixed-size products (the rollouts, the costs, the gradients), which the
        // target's baseline build leaves to two-wide scalar-latency code
        let isa = knot::Isa::detect();
        let result = isa.vectorize(Iterate {
            solver: self,
            isa,
            p,
            x0,
            warm,
            options,
            curvature,
            observer,
        });
        self.profile.total = clock.elapsed();
        result
    }

    /// The iterations, in the build `isa` (which the backward passes' kernels use too).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn iterate<M, C, T, H, O>(
        &mut self,
        isa: knot::Isa,
        p: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
        curvature: &H,
        observer: &mut O,
    ) -> Result<Solution, DdpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        H: Curvature<NX, NU, M>,
        O: Observer,
    {
        let started = Stopwatch::start();
        self.validate(&p.bounds, x0, &warm, options)?;
        self.regularize_value = options.regularize_value_hessian;
        let n = self.horizon();
        self.keeping = curvature.keeps(p.dynamics) && self.keep_sensitivities(n);
        self.log.start(if options.log {
            options.max_iterations
        } else {
            0
        });
        let project = |u: &SVector<f64, NU>| match &p.bounds {
            Some(b) => b.project(u),
            None => *u,
        };
        for k in self.feedforwards.iter_mut() {
            *k = SVector::zeros();
        }
        for g in self.gains.iter_mut() {
            *g = SMatrix::zeros();
        }
        // the controls (projected on the bounds), and whether the states are their rollout
        let rollout = match warm {
            WarmStart::Zero => {
                self.us.fill(project(&SVector::zeros()));
                true
            }
            WarmStart::Controls(us) => {
                for (dst, u) in self.us.iter_mut().zip(us) {
                    *dst = project(u);
                }
                true
            }
            WarmStart::Trajectory { states, controls } => {
                for (dst, u) in self.us.iter_mut().zip(controls) {
                    *dst = project(u);
                }
                self.xs.copy_from_slice(states);
                false
            }
            WarmStart::Last => {
                for u in self.us.iter_mut() {
                    *u = project(u);
                }
                false
            }
        };
        if rollout {
            self.xs[0] = *x0;
            for t in 0..n {
                self.xs[t + 1] = p.dynamics.step(&self.xs[t], &self.us[t]);
            }
        }
        let mut feasible = rollout;
        for g in self.gaps.iter_mut() {
            *g = SVector::zeros();
        }
        let reg = options.regularization;
        let ls = options.line_search;
        let mut schedule = reg.start();
        let initial = self.cost_of(p, &self.xs, &self.us);
        let mut solution = Solution {
            status: Status::IterationLimit,
            cost: *initial.as_ref().unwrap_or(&f64::NAN),
            iterations: 0,
            expected_reduction: f64::NAN,
            gradient: f64::NAN,
            regularization: schedule.mu,
            max_gap: 0.0,
            clamped: 0,
        };
        if let Err((what, knot)) = initial {
            solution.status = Status::NonFinite { what, knot };
            return Ok(solution);
        }
        for iteration in 0..=options.max_iterations {
            let clock = Stopwatch::start();
            let derivatives = self.derivatives(p, x0, feasible, curvature);
            self.profile.derivatives += clock.elapsed();
            self.profile.derivative_passes += 1;
            if let Err((what, knot)) = derivatives {
                solution.status = Status::NonFinite { what, knot };
                return Ok(solution);
            }
            // the true gaps of the trajectory in `xs`, `us`: the buffer is zero for a rollout,
            // and keeps gaps counted as closed by the tolerance until a step replaces the
            // trajectory by a rollout (the passes read it only while the gaps are open)
            let max_gap = self.gaps.iter().map(|g| g.amax()).fold(0.0, f64::max);
            if max_gap <= options.gap_tolerance {
                feasible = true;
            }
            solution.max_gap = max_gap;
            // backward pass, regularised until Q_uu is positive definite; a DDP pass with a
            // second-order term falls back to the Gauss-Newton step first (module docs)
            let curved = H::SECOND_ORDER && self.second_order_applies(feasible);
            let fallback = curved && options.gauss_newton_fallback;
            let mut second_order;
            let bw = loop {
                let clock = Stopwatch::start();
                let mu = schedule.mu;
                let mut pass = self.backward(isa, p, curvature, mu, feasible);
                self.profile.backward_passes += 1;
                second_order = curved;
                if pass.is_err() && fallback {
                    pass = self.backward(isa, p, &FirstOrder, mu, feasible);
                    self.profile.backward_passes += 1;
                    self.profile.gauss_newton_steps += usize::from(pass.is_ok());
                    second_order = false;
                }
                // a non-finite value function that even the largest mu leaves non-finite (the
                // Q blocks themselves overflow, or are NaN) is cured by no regularisation:
                // say so now instead of after a pass per increase of mu
                if let Err((knot::Failure::NonFinite, _)) = pass {
                    let largest = if second_order {
                        self.backward(isa, p, curvature, reg.max, feasible)
                    } else {
                        self.backward(isa, p, &FirstOrder, reg.max, feasible)
                    };
                    self.profile.backward_passes += 1;
                    if let Err((knot::Failure::NonFinite, knot)) = largest {
                        self.profile.backward += clock.elapsed();
                        solution.regularization = mu;
                        solution.status = Status::NonFinite {
                            what: Quantity::ValueFunction,
                            knot,
                        };
                        return Ok(solution);
                    }
                }
                self.profile.backward += clock.elapsed();
                match pass {
                    Ok(bw) => break Some(bw),
                    Err(_) => {
                        schedule = reg.raised(schedule);
                        if schedule.mu > reg.max {
                            break None;
                        }
                    }
                }
            };
            solution.regularization = schedule.mu;
            let Some(bw) = bw else {
                solution.status = Status::RegularizationLimit;
                return Ok(solution);
            };
            let (dg, dq) = self.reduction_terms(&bw, feasible);
            // before the forward pass the trial trajectory is unknown: the gap-free model
            let full_step = self.expected(dg, dq, 1.0, false);
            solution.expected_reduction = full_step;
            solution.gradient = bw.gradient;
            solution.clamped = bw.clamped;
            if feasible
                && full_step.abs() <= options.reduction_tolerance
                && bw.gradient <= options.gradient_tolerance
            {
                solution.status = Status::Converged;
                return Ok(solution);
            }
            if iteration == options.max_iterations {
                break;
            }
            // line search
            let current = solution.cost;
            let mut alpha = 1.0;
            let mut accepted = None;
            while alpha >= ls.min_step {
                let clock = Stopwatch::start();
                let trial = self.forward(p, alpha, feasible, x0);
                self.profile.forward += clock.elapsed();
                self.profile.rollouts += 1;
                let expected = self.expected(dg, dq, alpha, !feasible);
                if let Some(trial_cost) = trial {
                    let actual = current - trial_cost;
                    // a predicted change below the rounding of the cost cannot be checked
                    // against the actual one: accept the step unless the cost clearly rose
                    let noise = 16.0 * f64::EPSILON * current.abs().max(trial_cost.abs());
                    let ok = if expected.abs() <= noise {
                        actual >= -noise
                    } else if expected >= 0.0 {
                        actual >= ls.acceptance * expected
                    } else {
                        !feasible && actual >= ls.infeasible_acceptance * expected
                    };
                    if ok {
                        accepted = Some(trial_cost);
                        break;
                    }
                }
                alpha *= ls.shrink;
            }
            let step = if let Some(c) = accepted {
                core::mem::swap(&mut self.xs, &mut self.xs_try);
                core::mem::swap(&mut self.us, &mut self.us_try);
                solution.cost = c;
                solution.iterations += 1;
                if feasible || alpha == 1.0 {
                    // the trial was a rollout from x0 (or closed every gap)
                    if max_gap > 0.0 {
                        for g in self.gaps.iter_mut() {
                            *g = SVector::zeros();
                        }
                    }
                    feasible = true;
                }
                schedule = reg.after_step(schedule, alpha);
                alpha
            } else {
                schedule = reg.raised(schedule);
                if schedule.mu > reg.max {
                    solution.status = Status::RegularizationLimit;
                    solution.regularization = schedule.mu;
                    return Ok(solution);
                }
                0.0
            };
            let entry = IterationLog {
                iteration: iteration + 1,
                cost: solution.cost,
                expected_reduction: full_step,
                step,
                regularization: solution.regularization,
                gradient: bw.gradient,
                max_gap: if step == 0.0 {
                    max_gap
                } else if feasible {
                    0.0
                } else {
                    max_gap * (1.0 - step)
                },
                clamped: bw.clamped,
                second_order,
            };
            if options.log {
                self.log.record(entry);
            }
            if observer.iteration(&entry) == Flow::Stop {
                solution.status = Status::Stopped;
                return Ok(solution);
            }
            if schedule.mu > reg.max {
                // a short step raised it past the limit ([`RegularizationRule::StepLength`])
                solution.status = Status::RegularizationLimit;
                solution.regularization = schedule.mu;
                return Ok(solution);
            }
            if options
                .time_limit
                .is_some_and(|limit| started.elapsed() >= limit)
            {
                solution.status = Status::TimeLimit;
                return Ok(solution);
            }
        }
        solution.status = Status::IterationLimit;
        Ok(solution)
    }

    /// The total cost of a trajectory, or what was non-finite and where.
    #[inline(always)]
    fn cost_of<M, C, T>(
        &self,
        p: &Problem<'_, M, C, T, NU>,
        xs: &[SVector<f64, NX>],
        us: &[SVector<f64, NU>],
    ) -> Result<f64, (Quantity, usize)>
    where
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        let n = us.len();
        let mut cost = 0.0;
        for t in 0..n {
            if !xs[t].iter().all(|v| v.is_finite()) {
                return Err((Quantity::Dynamics, t.saturating_sub(1)));
            }
            let l = p.cost.value(t, &xs[t], &us[t]);
            if !l.is_finite() {
                return Err((Quantity::StageCost, t));
            }
            cost += l;
        }
        if !xs[n].iter().all(|v| v.is_finite()) {
            return Err((Quantity::Dynamics, n - 1));
        }
        let lf = p.terminal.value(&xs[n]);
        if !lf.is_finite() {
            return Err((Quantity::TerminalCost, n));
        }
        Ok(cost + lf)
    }

    /// Whether DDP's second-order term enters the backward pass along the current trajectory:
    /// only with its gaps closed (see `backward`), and never for constant Jacobians,
    /// which are affine dynamics whose term is zero (DDP's step is iLQR's, without asking the
    /// model for zeros at every knot).
    fn second_order_applies(&self, feasible: bool) -> bool {
        feasible && !self.shared_jacobians
    }

    /// Whether the kept buffer can hold a record for each of the `n` knots, built now if it
    /// does not yet ([`Heap`]: at the first solve that keeps; [`Fixed`]: only if its `KEPT`
    /// covers the horizon, so a workspace that cannot keep never builds a record).
    fn keep_sensitivities(&mut self, n: usize) -> bool {
        if S::kept_capacity() < n {
            return false;
        }
        if self.kept.len() != n {
            self.kept = S::kept(n, StageSensitivities::default());
        }
        true
    }

    /// Derivatives of the model and the costs along the trajectory, and the gaps (unless the
    /// trajectory is a rollout, whose gaps are zero by construction). Constant Jacobians
    /// ([`Dynamics::constant_jacobians`]) and constant cost Hessians
    /// ([`StageCost::constant_hessians`]) are written once, at the first knot, and shared by
    /// all: the same numbers as a sweep that writes them everywhere, without copying them
    /// `T` times an iteration.
    #[inline(always)]
    fn derivatives<M, C, T, H>(
        &mut self,
        p: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        feasible: bool,
        curvature: &H,
    ) -> Result<(), (Quantity, usize)>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        H: Curvature<NX, NU, M>,
    {
        let n = self.horizon();
        let finite = |s: &[f64]| s.iter().all(|v| v.is_finite());
        if !feasible {
            self.gaps[0] = x0 - self.xs[0];
        }
        self.shared_jacobians = p.dynamics.constant_jacobians();
        self.shared_hessians = p.cost.constant_hessians();
        for t in 0..n {
            let (x, u) = (&self.xs[t], &self.us[t]);
            if t == 0 || !self.shared_jacobians {
                let kept = self.keeping.then(|| &mut self.kept[t]);
                let next =
                    curvature.linearize(p.dynamics, x, u, &mut self.fx[t], &mut self.fu[t], kept);
                if !(finite(next.as_slice())
                    && finite(self.fx[t].as_slice())
                    && finite(self.fu[t].as_slice()))
                {
                    return Err((Quantity::Dynamics, t));
                }
                if !feasible {
                    self.gaps[t + 1] = next - self.xs[t + 1];
                }
            } else if !feasible {
                // (a rollout's states were checked as it ran: only the gaps need a step)
                let next = p.dynamics.step(x, u);
                if !finite(next.as_slice()) {
                    return Err((Quantity::Dynamics, t));
                }
                self.gaps[t + 1] = next - self.xs[t + 1];
            }
            let d = &mut self.stage[t];
            let hessians = t == 0 || !self.shared_hessians;
            let l = if hessians {
                p.cost.derivatives(t, x, u, d)
            } else {
                p.cost.gradient(t, x, u, d)
            };
            if !(l.is_finite()
                && finite(d.lx.as_slice())
                && finite(d.lu.as_slice())
                && (!hessians
                    || finite(d.lxx.as_slice())
                        && finite(d.lux.as_slice())
                        && finite(d.luu.as_slice())))
            {
                return Err((Quantity::StageCost, t));
            }
            if hessians && self.shared_hessians {
                // the symmetric part the backward pass reads of l_xx, formed once for all
                // knots (the kernel's own arithmetic, so the same numbers)
                for c in 0..NX {
                    for r in c + 1..NX {
                        let s = 0.5 * (d.lxx[(r, c)] + d.lxx[(c, r)]);
                        d.lxx[(r, c)] = s;
                        d.lxx[(c, r)] = s;
                    }
                }
            }
        }
        let lf = p.terminal.derivatives(&self.xs[n], &mut self.terminal);
        if !(lf.is_finite()
            && finite(self.terminal.lx.as_slice())
            && finite(self.terminal.lxx.as_slice()))
        {
            return Err((Quantity::TerminalCost, n));
        }
        Ok(())
    }

    /// The backward pass with regularisation `mu`; the knot that failed and why, if a
    /// `Q_uu + mu I` (or its free block, under bounds) is not positive definite or something
    /// is not finite (see [`knot::Failure`]).
    #[inline(always)]
    fn backward<M, C, T, H>(
        &mut self,
        isa: knot::Isa,
        p: &Problem<'_, M, C, T, NU>,
        curvature: &H,
        mu: f64,
        feasible: bool,
    ) -> Result<Backward, (knot::Failure, usize)>
    where
        H: Curvature<NX, NU, M>,
    {
        let n = self.horizon();
        self.vx[n] = self.terminal.lx;
        self.vxx[n] = self.terminal.lxx;
        // V_xx + mu I, as Crocoddyl's `preg` ([`Options::regularize_value_hessian`])
        let value_mu = if self.regularize_value { mu } else { 0.0 };
        if value_mu != 0.0 {
            for i in 0..NX {
                self.vxx[n][(i, i)] += value_mu;
            }
        }
        let mut out = Backward::default();
        let second_order = self.second_order_applies(feasible);
        let mut scratch = knot::Scratch::default();
        let jacobians = |t: usize| if self.shared_jacobians { 0 } else { t };
        let hessians = |t: usize| if self.shared_hessians { 0 } else { t };
        for t in (0..n).rev() {
            // knot t is written, knot t + 1 read
            let (vx, vx_after) = self.vx.split_at_mut(t + 1);
            let (vxx, vxx_after) = self.vxx.split_at_mut(t + 1);
            let input = KnotInput {
                vx_next: &vx_after[0],
                vxx_next: &vxx_after[0],
                gap: (!feasible).then_some(&self.gaps[t + 1]),
                fx: &self.fx[jacobians(t)],
                fu: &self.fu[jacobians(t)],
                gradient: &self.stage[t],
                hessians: &self.stage[hessians(t)],
                lxx_symmetric: self.shared_hessians,
                mu,
                bounds: p.bounds.as_ref().map(|b| (b, &self.us[t])),
            };
            // DDP's second-order term only once the gaps are closed: along an inconsistent
            // trajectory v+ is no multiplier of a feasible point, and it can be large enough
            // (V_xx grows backwards through unstable dynamics) that `lambda' F_uu` keeps
            // Q_uu indefinite for every regularisation; meanwhile the step is iLQR's
            let add = KnotCurvature {
                curvature: second_order.then_some(curvature),
                m: p.dynamics,
                x: &self.xs[t],
                u: &self.us[t],
                kept: self.keeping.then(|| &self.kept[t]),
            };
            let output = KnotOutput {
                vx: &mut vx[t],
                vxx: &mut vxx[t],
                k: &mut self.feedforwards[t],
                gain: &mut self.gains[t],
                clamped: &mut self.clamped[t],
            };
            let knot =
                knot::backward(isa, &input, add, output, &mut scratch).map_err(|e| (e, t))?;
            if value_mu != 0.0 {
                for i in 0..NX {
                    vxx[t][(i, i)] += value_mu;
                }
            }
            out.dg += knot.dg;
            out.dq += knot.dq;
            out.gradient = out.gradient.max(knot.gradient);
            out.clamped += knot.clamped;
        }
        Ok(out)
    }

    /// The linear and quadratic terms `(d1, d2)` of the expected reduction after the
    /// backward pass `bw`, the open gaps' terms added.
    fn reduction_terms(&self, bw: &Backward, feasible: bool) -> (f64, f64) {
        let (mut dg, mut dq) = (bw.dg, bw.dq);
        if !feasible {
            // closing gap f_t moves x_t by f_t: the cost changes by V_x'f + f'V_xx f / 2,
            // so the linear term takes the gradient where the dynamics land,
            // V_x + V_xx f (Crocoddyl stores its V_x so), and the quadratic term the rest
            for t in 0..self.xs.len() {
                let vxx_f = self.vxx[t] * self.gaps[t];
                dg -= (self.vx[t] + vxx_f).dot(&self.gaps[t]);
                dq += self.gaps[t].dot(&vxx_f);
            }
        }
        (dg, dq)
    }

    /// The expected reduction of a step of length `alpha`: `alpha d1 + alpha^2 d2 / 2`, with
    /// the gap terms of the trial trajectory in `xs_try` if `with_trial` (open gaps).
    fn expected(&self, dg: f64, dq: f64, alpha: f64, with_trial: bool) -> f64 {
        let mut dv = 0.0;
        if with_trial {
            // dv = -sum f_t' V_xx,t (x_t - x_try,t), as Crocoddyl's `SolverFDDP` (its
            // `diff(xs_try, xs)` is `xs - xs_try`): with this sign the model is exact at
            // alpha = 1 and has the actual reduction's slope there
            for t in 0..self.xs.len() {
                let dx = self.xs[t] - self.xs_try[t];
                dv -= self.gaps[t].dot(&(self.vxx[t] * dx));
            }
        }
        alpha * (dg + dv) + 0.5 * alpha * alpha * (dq - 2.0 * dv)
    }

    /// The forward pass of length `alpha` into `xs_try`, `us_try`: the policy
    /// `u = u_t + alpha k_t + K_t (x - x_t)`, projected on the bounds, with the gaps shrunk to
    /// `(1 - alpha)` of their size. Its cost, or `None` if anything became non-finite.
    #[inline(always)]
    fn forward<M, C, T>(
        &mut self,
        p: &Problem<'_, M, C, T, NU>,
        alpha: f64,
        feasible: bool,
        x0: &SVector<f64, NX>,
    ) -> Option<f64>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        let n = self.horizon();
        let keep = 1.0 - alpha;
        self.xs_try[0] = if feasible {
            *x0
        } else {
            x0 - self.gaps[0] * keep
        };
        let mut cost = 0.0;
        for t in 0..n {
            let dx = self.xs_try[t] - self.xs[t];
            let mut u = self.us[t] + self.feedforwards[t] * alpha + self.gains[t] * dx;
            if let Some(b) = &p.bounds {
                u = b.project(&u);
            }
            self.us_try[t] = u;
            cost += p.cost.value(t, &self.xs_try[t], &u);
            let next = p.dynamics.step(&self.xs_try[t], &u);
            self.xs_try[t + 1] = if feasible {
                next
            } else {
                next - self.gaps[t + 1] * keep
            };
            if !(cost.is_finite() && self.xs_try[t + 1].iter().all(|v| v.is_finite())) {
                return None;
            }
        }
        cost += p.terminal.value(&self.xs_try[n]);
        cost.is_finite().then_some(cost)
    }
}

/// [`Solver::iterate`] as a call [`knot::Isa::vectorize`] inlines into its build (an
/// `#[inline(always)]` closure there was left out of line: a quarter of the LQ solve ran in
/// its baseline body, `perf record`).
struct Iterate<'s, 'p, 'm, 'w, M, C, T, H, O, const NX: usize, const NU: usize, S: Storage> {
    solver: &'s mut Solver<NX, NU, S>,
    isa: knot::Isa,
    p: &'p Problem<'m, M, C, T, NU>,
    x0: &'p SVector<f64, NX>,
    warm: WarmStart<'w, NX, NU>,
    options: &'p Options,
    curvature: &'p H,
    observer: &'p mut O,
}

impl<M, C, T, H, O, const NX: usize, const NU: usize, S> pulp::NullaryFnOnce
    for Iterate<'_, '_, '_, '_, M, C, T, H, O, NX, NU, S>
where
    M: Dynamics<NX, NU>,
    C: StageCost<NX, NU>,
    T: TerminalCost<NX>,
    H: Curvature<NX, NU, M>,
    O: Observer,
    S: Storage,
{
    type Output = Result<Solution, DdpError>;

    #[inline(always)]
    fn call(self) -> Self::Output {
        let Self {
            solver,
            isa,
            p,
            x0,
            warm,
            options,
            curvature,
            observer,
        } = self;
        solver.iterate(isa, p, x0, warm, options, curvature, observer)
    }
}

/// A solver borrowed with an observer ([`Solver::observe`]): the same three solves, each
/// calling the observer after every iteration.
pub struct Observed<'s, const NX: usize, const NU: usize, S: Storage, O> {
    solver: &'s mut Solver<NX, NU, S>,
    observer: O,
}

impl<const NX: usize, const NU: usize, S: Storage, O: Observer> Observed<'_, NX, NU, S, O> {
    /// [`Solver::ilqr`], observed.
    pub fn ilqr<M, C, T>(
        mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        (self.solver).run(problem, x0, warm, options, &FirstOrder, &mut self.observer)
    }

    /// [`Solver::ddp`], observed.
    pub fn ddp<M, C, T>(
        mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        (self.solver).run(problem, x0, warm, options, &SecondOrder, &mut self.observer)
    }

    /// [`Solver::solve`], observed.
    pub fn solve<M, C, T>(
        self,
        method: Method,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        warm: WarmStart<'_, NX, NU>,
        options: &Options,
    ) -> Result<Solution, DdpError>
    where
        M: MaybeSecondOrder<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        match method {
            Method::Ilqr => self.ilqr(problem, x0, warm, options),
            Method::Ddp => match problem.dynamics.second_order() {
                Some(dynamics) => self.ddp(&problem.on(dynamics), x0, warm, options),
                None => Err(DdpError::SecondOrderUnavailable),
            },
        }
    }
}

#[cfg(test)]
#[path = "expected_tests.rs"]
mod expected_tests;
