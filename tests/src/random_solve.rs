//! The solvers fuzzed on the random models of [`crate::random`]: one [`Scenario`] (horizon,
//! weights from 1e-12 to 1e12, bounds that touch or cross, NaN or infinite values injected
//! into the model's outputs at a chosen call, warm starts, MPC steps) run by iLQR or DDP, or
//! with [`Constraints`] by the augmented Lagrangian around them (random rows, or rows built
//! around a rollout so that a feasible point exists: [`Feasible`]), then the promise checked:
//! no panic, and no non-finite trajectory, gain or cost behind a status that does not say
//! `NonFinite`; what the solve ended in is returned ([`Outcome`]) for the tallies.

use std::cell::Cell;

use costate::ddp::{
    AlOptions, AlSolver, AlStatus, DdpError, Method, Options, Problem, Solver, Status, WarmStart,
};
use costate::model::{
    ConstraintKind, Dynamics, QuadraticCost, QuadraticTerminalCost, SecondOrderDynamics,
    StageConstraint, TerminalConstraint,
};
use costate::mpc::Mpc;
use costate::nalgebra::{SMatrix, SVector};
use costate_fuzz::Rng;

/// Which model output an injected value replaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// The next state of `step` (rollouts, line search).
    Step,
    /// The next state and `fx` of `linearize` (the derivative pass).
    Jacobian,
    /// `hxx` of `lambda_hessian` (DDP's backward pass).
    Hessian,
}

/// A value the model returns once, at its `at`-th call of that output.
#[derive(Debug, Clone, Copy)]
pub struct Injection {
    /// Which output.
    pub output: Output,
    /// At which call (counted from the solve's start).
    pub at: usize,
    /// NaN or an infinity.
    pub value: f64,
}

/// Control bounds of a scenario.
#[derive(Debug, Clone, Copy)]
pub enum Bounds {
    /// None.
    Free,
    /// `lower <= u <= upper`, symmetric about 0 with half-width `w`.
    Box(f64),
    /// `lower == upper == v`: touching.
    Touching(f64),
    /// `lower = v + 1 > upper = v`: crossing, which must be a typed error.
    Crossing(f64),
}

/// One fuzzing case.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The seed of the initial state, targets and warm start.
    pub seed: u64,
    /// `T`.
    pub horizon: usize,
    /// iLQR or DDP.
    pub method: Method,
    /// The state weight `Q = q I`.
    pub q: f64,
    /// The control weight `R = r I`.
    pub r: f64,
    /// The terminal weight.
    pub qf: f64,
    /// The control bounds.
    pub bounds: Bounds,
    /// A value injected into the model, if any.
    pub injection: Option<Injection>,
    /// A random state trajectory as the warm start (multiple shooting) instead of zero controls.
    pub trajectory_start: bool,
    /// Iteration budget.
    pub max_iterations: usize,
    /// MPC steps after the solve (0: none).
    pub mpc_steps: usize,
    /// Stage and terminal constraints: the solve is the augmented Lagrangian's (and no MPC).
    pub constraints: Option<Constraints>,
}

/// The constraints of an augmented-Lagrangian case: three stage rows, `x_0 <= upper`,
/// `lower <= x_0` (touching when equal, crossing when `lower > upper`) and a seeded linear
/// row `w_x' x + w_u' u = offset` (or `<=`), and one terminal row on the last state.
#[derive(Debug, Clone, Copy)]
pub struct Constraints {
    /// The lower bound on `x_0`.
    pub lower: f64,
    /// The upper bound on `x_0`.
    pub upper: f64,
    /// The linear row's kind: an equality, or an inequality.
    pub linear_equality: bool,
    /// `x_T[NX - 1] = target` (or `<= target`).
    pub target: f64,
    /// The terminal row's kind.
    pub terminal_equality: bool,
    /// A NaN or infinite value a constraint returns once, at its `at`-th evaluation (stage and
    /// terminal, values and Jacobians counted together).
    pub injection: Option<(usize, f64)>,
    /// [`AlOptions::initial_penalty`].
    pub penalty: f64,
    /// [`AlOptions::max_outer_iterations`].
    pub max_outer_iterations: usize,
    /// The rows built around a rollout instead (`lower`, `upper` and `target` unused).
    pub feasible: Option<Feasible>,
}

/// The rows of [`Constraints`] built around a rollout `x̄, ū` of the model from `x_0` under
/// seeded controls, so that a feasible point exists: `x_0`'s bounds `below` under the
/// rollout's smallest `x̄_t[0]` and `above` over its largest (0: touching it), the linear row's
/// offset at `t` its value `w_x' x̄_t + w_u' ū_t` there, and the terminal row's target the
/// rollout's last `x̄_T[NX - 1]` (`slack` above it for an inequality).
#[derive(Debug, Clone, Copy)]
pub struct Feasible {
    /// The size of the rollout's controls (uniform in `[-control, control]`).
    pub control: f64,
    /// The lower bound's margin.
    pub below: f64,
    /// The upper bound's margin.
    pub above: f64,
    /// The terminal inequality's margin.
    pub slack: f64,
}

/// What a case's solve ended in (for the tallies of `tests/fuzz_solvers.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// `Converged` (an augmented Lagrangian's within its constraint tolerance).
    Converged,
    /// Another status, or a typed error for crossing bounds.
    Stopped,
    /// Not run: the rollout a [`Feasible`] case is built around left the finite numbers.
    Skipped,
}

fn kind(equality: bool) -> ConstraintKind {
    if equality {
        ConstraintKind::Equality
    } else {
        ConstraintKind::Inequality
    }
}

/// [`Constraints`] evaluated, with the injection.
struct RandomConstraints<const NX: usize, const NU: usize> {
    c: Constraints,
    /// The bounds on `x_0` and the terminal row's target.
    lower: f64,
    upper: f64,
    target: f64,
    w_x: SVector<f64, NX>,
    w_u: SVector<f64, NU>,
    /// The linear row's offset at each stage.
    offsets: Vec<f64>,
    calls: Cell<usize>,
}

impl<const NX: usize, const NU: usize> RandomConstraints<NX, NU> {
    /// The stage rows at `(x, u)`, without the injection.
    fn stage(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, 3> {
        let linear = self.w_x.dot(x) + self.w_u.dot(u) - self.offsets[t];
        SVector::from([x[0] - self.upper, self.lower - x[0], linear])
    }

    fn terminal(&self, x: &SVector<f64, NX>) -> SVector<f64, 1> {
        SVector::from([x[NX - 1] - self.target])
    }

    /// `v`, or the injected value in every row at the injected evaluation.
    fn injected<const NC: usize>(&self, v: SVector<f64, NC>) -> SVector<f64, NC> {
        let n = self.calls.get();
        self.calls.set(n + 1);
        match self.c.injection {
            Some((at, value)) if at == n => SVector::repeat(value),
            _ => v,
        }
    }

    /// The largest violation of the trajectory `xs`, `us` (as [`AlSolution::violation`]
    /// defines it).
    fn violation(&self, xs: &[SVector<f64, NX>], us: &[SVector<f64, NU>]) -> f64 {
        let kinds = StageConstraint::kinds(self);
        let row = |kind: ConstraintKind, c: f64| match kind {
            ConstraintKind::Equality => c.abs(),
            ConstraintKind::Inequality => c.max(0.0),
        };
        let stage = xs.iter().zip(us).enumerate().flat_map(|(t, (x, u))| {
            let c = self.stage(t, x, u);
            (0..3).map(move |i| row(kinds[i], c[i]))
        });
        let terminal = xs
            .last()
            .map(|x| row(TerminalConstraint::kinds(self)[0], self.terminal(x)[0]));
        stage.chain(terminal).fold(0.0, f64::max)
    }
}

impl<const NX: usize, const NU: usize> StageConstraint<NX, NU, 3> for RandomConstraints<NX, NU> {
    fn kinds(&self) -> [ConstraintKind; 3] {
        [
            ConstraintKind::Inequality,
            ConstraintKind::Inequality,
            kind(self.c.linear_equality),
        ]
    }

    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, 3> {
        self.injected(self.stage(t, x, u))
    }

    fn jacobians(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        cx: &mut SMatrix<f64, 3, NX>,
        cu: &mut SMatrix<f64, 3, NU>,
    ) -> SVector<f64, 3> {
        cx.fill(0.0);
        cu.fill(0.0);
        cx[(0, 0)] = 1.0;
        cx[(1, 0)] = -1.0;
        cx.row_mut(2).copy_from(&self.w_x.transpose());
        cu.row_mut(2).copy_from(&self.w_u.transpose());
        self.injected(self.stage(t, x, u))
    }
}

impl<const NX: usize, const NU: usize> TerminalConstraint<NX, 1> for RandomConstraints<NX, NU> {
    fn kinds(&self) -> [ConstraintKind; 1] {
        [kind(self.c.terminal_equality)]
    }

    fn value(&self, x: &SVector<f64, NX>) -> SVector<f64, 1> {
        self.injected(self.terminal(x))
    }

    fn jacobian(&self, x: &SVector<f64, NX>, cx: &mut SMatrix<f64, 1, NX>) -> SVector<f64, 1> {
        cx.fill(0.0);
        cx[(0, NX - 1)] = 1.0;
        self.injected(self.terminal(x))
    }
}

/// The model with a value injected into one output at one call.
struct Injected<'m, M> {
    model: &'m M,
    injection: Option<Injection>,
    calls: [Cell<usize>; 3],
}

impl<M> Injected<'_, M> {
    /// Whether this call of `output` is the injected one (and counts it).
    fn hit(&self, output: Output) -> Option<f64> {
        let i = output as usize;
        let n = self.calls[i].get();
        self.calls[i].set(n + 1);
        self.injection
            .filter(|inj| inj.output == output && inj.at == n)
            .map(|inj| inj.value)
    }
}

impl<M: Dynamics<NX, NU>, const NX: usize, const NU: usize> Dynamics<NX, NU> for Injected<'_, M> {
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        let next = self.model.step(x, u);
        match self.hit(Output::Step) {
            Some(v) => SVector::repeat(v),
            None => next,
        }
    }

    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        let next = self.model.linearize(x, u, fx, fu);
        match self.hit(Output::Jacobian) {
            Some(v) => {
                fx[(0, 0)] = v;
                SVector::repeat(v)
            }
            None => next,
        }
    }
}

impl<M: SecondOrderDynamics<NX, NU>, const NX: usize, const NU: usize> SecondOrderDynamics<NX, NU>
    for Injected<'_, M>
{
    fn lambda_hessian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        self.model.lambda_hessian(x, u, lambda, hxx, hux, huu);
        if let Some(v) = self.hit(Output::Hessian) {
            hxx[(0, 0)] = v;
        }
    }
}

fn vector<const N: usize>(rng: &mut Rng, scale: f64) -> SVector<f64, N> {
    SVector::from_fn(|_, _| rng.uniform(-scale, scale))
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|e| e.is_finite())
}

/// `Err` if a state, control or gain is not finite (behind the solution `what`).
fn check_finite<const NX: usize, const NU: usize>(
    states: &[SVector<f64, NX>],
    controls: &[SVector<f64, NU>],
    gains: &[SMatrix<f64, NU, NX>],
    what: &str,
) -> Result<(), String> {
    if !states.iter().all(|x| finite(x.as_slice()))
        || !controls.iter().all(|u| finite(u.as_slice()))
    {
        return Err(format!("a non-finite trajectory behind {what}"));
    }
    if !gains.iter().all(|k| finite(k.as_slice())) {
        return Err(format!("a non-finite gain behind {what}"));
    }
    Ok(())
}

/// The rows of `c` for a horizon of `horizon` (around a rollout from `x0` for a
/// [`Feasible`] case: `None` when that rollout is not finite).
fn rows<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    c: Constraints,
    x0: &SVector<f64, NX>,
    horizon: usize,
    rng: &mut Rng,
) -> Option<RandomConstraints<NX, NU>> {
    let (w_x, w_u) = (vector(rng, 1.0), vector(rng, 1.0));
    let offset = rng.uniform(-1.0, 1.0);
    let mut rows = RandomConstraints {
        c,
        lower: c.lower,
        upper: c.upper,
        target: c.target,
        w_x,
        w_u,
        offsets: vec![offset; horizon],
        calls: Cell::new(0),
    };
    let Some(f) = c.feasible else {
        return Some(rows);
    };
    let mut x = *x0;
    let (mut lo, mut hi) = (x[0], x[0]);
    for offset in &mut rows.offsets {
        let u: SVector<f64, NU> = vector(rng, f.control);
        *offset = w_x.dot(&x) + w_u.dot(&u);
        (lo, hi) = (lo.min(x[0]), hi.max(x[0]));
        x = model.step(&x, &u);
        if !finite(x.as_slice()) || x.amax() > 1e6 {
            return None;
        }
    }
    rows.lower = lo - f.below;
    rows.upper = hi + f.above;
    rows.target = x[NX - 1] + if c.terminal_equality { 0.0 } else { f.slack };
    Some(rows)
}

/// Runs `scenario` on `model`: `Err` with what broke the promise.
pub fn run<M, const NX: usize, const NU: usize>(model: &M, s: &Scenario) -> Result<Outcome, String>
where
    M: SecondOrderDynamics<NX, NU>,
{
    let mut rng = Rng::new(s.seed);
    let x0: SVector<f64, NX> = vector(&mut rng, 1.0);
    let mut cost = QuadraticCost::new(
        SMatrix::<f64, NX, NX>::identity() * s.q,
        SMatrix::<f64, NU, NU>::identity() * s.r,
    );
    cost.x_ref = vector(&mut rng, 1.0);
    let terminal = QuadraticTerminalCost::new(SMatrix::identity() * s.qf, vector(&mut rng, 1.0));
    let injected = Injected {
        model,
        injection: s.injection,
        calls: Default::default(),
    };
    let mut problem = Problem::new(&injected, &cost, &terminal);
    match s.bounds {
        Bounds::Free => {}
        Bounds::Box(w) => problem = problem.with_bounds(SVector::repeat(-w), SVector::repeat(w)),
        Bounds::Touching(v) => {
            problem = problem.with_bounds(SVector::repeat(v), SVector::repeat(v))
        }
        Bounds::Crossing(v) => {
            problem = problem.with_bounds(SVector::repeat(v + 1.0), SVector::repeat(v))
        }
    }
    let options = Options {
        max_iterations: s.max_iterations,
        ..Options::default()
    };
    let states: Vec<SVector<f64, NX>> = (0..=s.horizon).map(|_| vector(&mut rng, 1.0)).collect();
    let controls: Vec<SVector<f64, NU>> = (0..s.horizon)
        .map(|_| {
            if s.trajectory_start {
                vector(&mut rng, 1.0)
            } else {
                SVector::zeros()
            }
        })
        .collect();
    let warm = if s.trajectory_start {
        WarmStart::Trajectory {
            states: &states,
            controls: &controls,
        }
    } else {
        WarmStart::Controls(&controls)
    };
    let crossing = matches!(s.bounds, Bounds::Crossing(_));
    if let Some(c) = s.constraints {
        let Some(constraints) = rows(model, c, &x0, s.horizon, &mut rng) else {
            return Ok(Outcome::Skipped);
        };
        let problem = problem.with_constraints(&constraints, &constraints);
        let options = AlOptions {
            inner: options,
            initial_penalty: c.penalty,
            max_penalty: AlOptions::default().max_penalty.max(c.penalty),
            max_outer_iterations: c.max_outer_iterations,
            ..AlOptions::default()
        };
        let mut al = AlSolver::<NX, NU, 3, 1>::new(s.horizon);
        let solution = match al.solve(s.method, &problem, &x0, warm, &options) {
            Err(DdpError::InvertedBounds { .. }) if crossing => return Ok(Outcome::Stopped),
            Err(e) => return Err(format!("a typed error for valid input: {e:?}")),
            Ok(_) if crossing => return Err("crossing control bounds were accepted".into()),
            Ok(solution) => solution,
        };
        let what = format!("{solution:?}");
        let non_finite = matches!(
            solution.status,
            AlStatus::NonFinite { .. } | AlStatus::Inner(Status::NonFinite { .. })
        );
        let inner = al.solver();
        if !non_finite {
            check_finite(inner.states(), inner.controls(), inner.gains(), &what)?;
            if !al.multipliers().iter().all(|l| finite(l.as_slice()))
                || !finite(al.terminal_multipliers().as_slice())
            {
                return Err(format!("non-finite multipliers behind {what}"));
            }
        }
        if solution.converged() {
            if !solution.cost.is_finite() {
                return Err(format!("a non-finite cost behind {what}"));
            }
            let violation = constraints.violation(inner.states(), inner.controls());
            if violation > options.constraint_tolerance {
                return Err(format!("a violation of {violation:e} behind {what}"));
            }
            return Ok(Outcome::Converged);
        }
        return Ok(Outcome::Stopped);
    }
    let mut solver = Solver::<NX, NU>::new(s.horizon);
    let result = solver.solve(s.method, &problem, &x0, warm, &options);
    let solution = match result {
        Err(DdpError::InvertedBounds { .. }) if crossing => return Ok(Outcome::Stopped),
        Err(e) => return Err(format!("a typed error for valid input: {e:?}")),
        Ok(_) if crossing => return Err("crossing bounds were accepted".into()),
        Ok(solution) => solution,
    };
    let what = format!("{:?}", solution);
    if !matches!(solution.status, Status::NonFinite { .. }) {
        check_finite(solver.states(), solver.controls(), solver.gains(), &what)?;
    }
    if solution.status == Status::Converged && !solution.cost.is_finite() {
        return Err(format!("a non-finite cost behind {what}"));
    }
    let outcome = if solution.status == Status::Converged {
        Outcome::Converged
    } else {
        Outcome::Stopped
    };
    if s.mpc_steps == 0 {
        return Ok(outcome);
    }
    let mut mpc = Mpc::<NX, NU>::new(s.horizon, s.method, options);
    let mut x = x0;
    for k in 0..s.mpc_steps {
        let step = mpc
            .step(&problem, &x)
            .map_err(|e| format!("MPC step {k}: a typed error for valid input: {e:?}"))?;
        let non_finite = matches!(step.solution.status, Status::NonFinite { .. });
        let control_finite = finite(step.control.as_slice()) && finite(step.gain.as_slice());
        if !non_finite && !control_finite {
            return Err(format!(
                "MPC step {k}: a non-finite control or gain behind {step:?}"
            ));
        }
        let next = model.step(&x, &step.control);
        if !finite(next.as_slice()) || !finite(step.control.as_slice()) {
            break; // the random plant left the box: nothing more to ask of the controller
        }
        x = next;
    }
    Ok(outcome)
}
