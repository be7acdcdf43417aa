//! Model-predictive control: at every sampling instant, solve the optimal-control problem over
//! a receding horizon from the measured state with iLQR / DDP ([`crate::ddp`]), apply the
//! first control, and keep the rest of the solution as the next solve's warm start.
//!
//! # The warm start
//!
//! After a solve at time `k`, the trajectory `(x_0 .. x_T, u_0 .. u_{T-1})` is shifted by one
//! knot: `x_1 .. x_T, F(x_T, u_{T-1})` and `u_1 .. u_{T-1}, u_{T-1}` (the last control
//! repeated, its state rolled out, so the shift of a rollout is a rollout from `x_1`). At
//! `k + 1`, before the solve, that trajectory is rolled out from the *measured* state `x`
//! under the previous solve's feedback, `u_t <- u_t + K_{t+1} (x_t - x_t^shifted)` (projected
//! on the bounds): where the plant did what the model predicted this changes nothing; where
//! it did not (model mismatch, noise, a push) it starts the solve from a trajectory without
//! gaps near the previous one, so its first iteration is already DDP's, with the
//! second-order term (from the shifted trajectory itself, whose first gap `x - x_1` is open,
//! the first iteration would be iLQR's whatever the method: with `max_iterations = 1` DDP
//! would be iLQR). It saves a fifth of the iterations on the examples' cart-pole MPC
//! (`docs/ddp.md`). Should the rollout turn non-finite it stops,
//! and the solve closes the one gap left. The first solve (or one after [`Mpc::reset`]) starts
//! from zero controls rolled out, or from the guess of [`Mpc::with_initial_controls`] or
//! [`Mpc::with_initial_trajectory`].
//!
//! # What a step returns
//!
//! [`MpcStep`]: the control to apply, `u_0 + K_0 (x - x_0)` for the measured state `x`
//! (which is `u_0` once the solve closed its first gap, and the solution's feedback from
//! `x_0` to `x` while an iteration cap left it open), the feedback gain `K_0` of the first knot
//! (so a faster inner loop can apply `u + K_0 (x - x_0)` between solves), and the solver's
//! [`Solution`]. A step whose solve did not converge still returns the best control found
//! (real-time iteration caps [`Options::max_iterations`] on purpose); its status says so.
//!
//! # Closed loop
//!
//! [`Mpc::closed_loop`] runs the controller against a plant, a closure that may differ from
//! the model (parameters, noise, pushes), and reports the plant trajectory, the closed-loop
//! cost (the stage cost of every applied step plus the terminal cost of the last state) and
//! the median and worst solve time per step (`std` only).
//!
//! # Under state constraints
//!
//! [`ConstrainedMpc`] is the same receding horizon on the augmented-Lagrangian
//! [`AlSolver`] ([`crate::ddp::constrained`]): the trajectory is shifted as above and so are
//! the multipliers (one knot, the last repeated), which the next step starts from as
//! [`AlOptions::multipliers`] says. The constraints hold on the *predicted* trajectory to
//! the options' tolerance; the plant, which the prediction does not know exactly, can go
//! past them by what the mismatch moves it in one step (0.35 mm on the cart-pole's 0.3 m
//! track, `examples/examples/mpc_cartpole_track.rs`). A state-only row at the first knot
//! constrains the measured state, which no control moves: leave it out (the example's
//! `CartTrack` holds its rows inactive at knot 0). Kept in, a push that carries the plant
//! past the limit makes that row unsatisfiable, the penalty climbs to its maximum, and with
//! [`MultiplierStart::KeptWithPenalty`] the next steps inherit a penalty of `1e10` under which
//! no inner step is accepted (measured on the example: `docs/ddp.md`).
//!
//! # By real-time iterations
//!
//! [`RealTimeSqp`] (from [`crate::sqp`]) is the receding horizon by multiple-shooting SQP with
//! one iteration per step (SQP-RTI): state and control bounds and general constraints go into
//! each step's QP as they are, with no outer loop, and a step costs one linearisation and one
//! QP. Its steps are [`MpcStep`]s too, and [`RealTimeSqp::closed_loop`] runs this module's
//! loop.
//!
//! # Without `std`
//!
//! `Mpc<NX, NU, S>` takes the storage of [`crate::ddp::Solver`] (see [`crate::ddp`]'s
//! "Storage"): [`Mpc::fixed`] builds a controller on [`Fixed`] storage, a plain value with no
//! allocation, for `no_std` targets ([`ConstrainedMpc::fixed`] likewise); configure it in place ([`Mpc::set_initial_trajectory`]).
//!
//! ```
//! use costate::ddp::{Method, Options};
//! use costate::model::{Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost};
//! use costate::mpc::Mpc;
//! use costate::nalgebra::{matrix, vector, SMatrix};
//!
//! // a double integrator held at the origin from an offset, horizon 20
//! let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
//! let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
//! let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, Default::default());
//! let problem = costate::ddp::Problem::new(&m, &cost, &terminal);
//! let mut mpc = Mpc::<2, 1>::new(20, Method::Ilqr, Options::default());
//! let run = mpc.closed_loop(&problem, &vector![1.0, 0.0], 50, |x, u, _| m.step(x, u))?;
//! assert!(run.states.last().unwrap().norm() < 0.05);
//! # Ok::<(), costate::ddp::DdpError>(())
//! ```

#[cfg(feature = "std")]
use std::time::Instant;

use nalgebra::{SMatrix, SVector};

#[cfg(feature = "std")]
use crate::ddp::Heap;
use crate::ddp::{
    AlOptions, AlSolution, AlSolver, AlStatus, Argument, ConstrainedProblem, ControlBounds,
    DdpError, Fixed, Method, MultiplierStart, Options, Problem, Solution, Solver, Status, Storage,
    WarmStart,
};
use crate::model::{
    Dynamics, MaybeSecondOrder, StageConstraint, StageCost, TerminalConstraint, TerminalCost,
};
pub use crate::sqp::RealTimeSqp;

/// What one MPC step computed; `R` is the solver's account of the solve ([`Solution`], or
/// [`AlSolution`] for [`ConstrainedMpc`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[must_use = "the step's control is meant to be applied"]
#[non_exhaustive]
pub struct MpcStep<const NX: usize, const NU: usize, R = Solution> {
    /// The control to apply now: `u_0 + K_0 (x - x_0)` of the solution at the measured state
    /// `x`, projected on the bounds (`u_0` once the first gap is closed).
    pub control: SVector<f64, NU>,
    /// The feedback gain of the first knot: near the measured state `x`, the solution's
    /// control at a state `x + dx` is about `control + gain dx`.
    pub gain: SMatrix<f64, NU, NX>,
    /// The solver's account of the solve (status, iterations, cost of the horizon).
    pub solution: R,
}

/// What a closed loop reads from a step's solve: its iterations and whether it converged.
pub trait StepReport {
    /// The iterations of the solve (inner iterations over all inner solves for [`AlSolution`]).
    fn iterations(&self) -> usize;
    /// Whether the solve converged.
    fn converged(&self) -> bool;
    /// Whether the solve left a usable trajectory to warm-start the next one from.
    fn usable(&self) -> bool;
}

impl StepReport for Solution {
    fn iterations(&self) -> usize {
        self.iterations
    }

    fn converged(&self) -> bool {
        Solution::converged(self)
    }

    fn usable(&self) -> bool {
        !matches!(self.status, Status::NonFinite { .. })
    }
}

impl StepReport for AlSolution {
    fn iterations(&self) -> usize {
        self.iterations
    }

    fn converged(&self) -> bool {
        AlSolution::converged(self)
    }

    fn usable(&self) -> bool {
        !matches!(
            self.status,
            AlStatus::Inner(Status::NonFinite { .. }) | AlStatus::NonFinite { .. }
        )
    }
}

/// The record of a closed-loop run.
#[cfg(feature = "std")]
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ClosedLoop<const NX: usize, const NU: usize> {
    /// Plant states `x_0 .. x_N` (`N + 1` of them).
    pub states: Vec<SVector<f64, NX>>,
    /// Applied controls `u_0 .. u_{N-1}`.
    pub controls: Vec<SVector<f64, NU>>,
    /// Solver iterations per step (inner iterations over all inner solves under
    /// [`ConstrainedMpc`]).
    pub iterations: Vec<usize>,
    /// Steps whose solve did not converge (capped iterations count here).
    pub unconverged: usize,
    /// `sum_k l(0, x_k, u_k) + lf(x_N)` along the plant's trajectory.
    pub cost: f64,
    /// Wall time of each step's solve (milliseconds).
    pub solve_ms: Vec<f64>,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize> ClosedLoop<NX, NU> {
    /// The median solve time per step (milliseconds).
    pub fn median_solve_ms(&self) -> f64 {
        let mut t = self.solve_ms.clone();
        t.sort_by(f64::total_cmp);
        t.get(t.len() / 2).copied().unwrap_or(f64::NAN)
    }

    /// The worst solve time per step (milliseconds).
    pub fn worst_solve_ms(&self) -> f64 {
        self.solve_ms.iter().copied().fold(f64::NAN, f64::max)
    }

    /// Runs `steps` steps of `step(x) -> MpcStep` against `plant(x, u, k) -> x+` from `x0`,
    /// timing each step and summing the problem's stage costs and the final terminal cost:
    /// the loop of [`Mpc::closed_loop`], [`ConstrainedMpc::closed_loop`] and
    /// [`crate::sqp::RealTimeSqp::closed_loop`].
    pub(crate) fn run<R: StepReport, E>(
        cost: &impl StageCost<NX, NU>,
        terminal: &impl TerminalCost<NX>,
        x0: &SVector<f64, NX>,
        steps: usize,
        mut step: impl FnMut(&SVector<f64, NX>) -> Result<MpcStep<NX, NU, R>, E>,
        mut plant: impl FnMut(&SVector<f64, NX>, &SVector<f64, NU>, usize) -> SVector<f64, NX>,
    ) -> Result<Self, E> {
        let mut run = ClosedLoop {
            states: Vec::with_capacity(steps + 1),
            controls: Vec::with_capacity(steps),
            iterations: Vec::with_capacity(steps),
            unconverged: 0,
            cost: 0.0,
            solve_ms: Vec::with_capacity(steps),
        };
        let mut x = *x0;
        run.states.push(x);
        for k in 0..steps {
            let start = Instant::now();
            let s = step(&x)?;
            run.solve_ms.push(start.elapsed().as_secs_f64() * 1e3);
            run.iterations.push(s.solution.iterations());
            if !s.solution.converged() {
                run.unconverged += 1;
            }
            run.cost += cost.value(0, &x, &s.control);
            x = plant(&x, &s.control, k);
            run.controls.push(s.control);
            run.states.push(x);
        }
        run.cost += terminal.value(&x);
        Ok(run)
    }
}

/// The receding horizon's warm start, shared by [`Mpc`] and [`ConstrainedMpc`]: the last
/// solution shifted by one knot, or before there is one the first solve's guess.
#[derive(Debug, Clone)]
struct Receding<const NX: usize, const NU: usize, S: Storage> {
    states: S::Buf<SVector<f64, NX>>,
    controls: S::Buf<SVector<f64, NU>>,
    initial_controls: S::Buf<SVector<f64, NU>>,
    /// The states of the first solve's guess, used if `initial_is_trajectory`.
    initial_states: S::Buf<SVector<f64, NX>>,
    /// Whether the first solve's guess is a trajectory (multiple shooting).
    initial_is_trajectory: bool,
    warm: bool,
}

impl<const NX: usize, const NU: usize, S: Storage> Receding<NX, NU, S> {
    fn new(n: usize) -> Self {
        Self {
            states: S::buffer(n + 1, SVector::zeros()),
            controls: S::buffer(n, SVector::zeros()),
            initial_controls: S::buffer(n, SVector::zeros()),
            initial_states: S::buffer(n + 1, SVector::zeros()),
            initial_is_trajectory: false,
            warm: false,
        }
    }

    fn horizon(&self) -> usize {
        self.controls.len()
    }

    fn set_initial_controls(&mut self, controls: &[SVector<f64, NU>]) -> Result<(), DdpError> {
        check_length(Argument::Controls, controls.len(), self.horizon())?;
        self.initial_controls.copy_from_slice(controls);
        self.initial_is_trajectory = false;
        Ok(())
    }

    fn set_initial_trajectory(
        &mut self,
        states: &[SVector<f64, NX>],
        controls: &[SVector<f64, NU>],
    ) -> Result<(), DdpError> {
        check_length(Argument::States, states.len(), self.horizon() + 1)?;
        check_length(Argument::Controls, controls.len(), self.horizon())?;
        self.initial_controls.copy_from_slice(controls);
        self.initial_states.copy_from_slice(states);
        self.initial_is_trajectory = true;
        Ok(())
    }

    /// The shifted trajectory once there is one, else the initial guess. With `feedback`
    /// (the gains of the solve the trajectory was shifted from, still in the solver, the
    /// dynamics and the bounds), the shifted trajectory is first replaced by its closed-loop rollout from the measured
    /// state `x`, `u_t = u_t + K_{t+1} (x_t - x_t^shifted)` projected on the bounds: a
    /// trajectory without gaps, so the first iteration already takes DDP's second-order term.
    /// Should the rollout turn non-finite, it stops there and the shifted knots from there on
    /// are kept (one gap, which the solve closes).
    fn start<M: Dynamics<NX, NU>>(
        &mut self,
        feedback: (&[SMatrix<f64, NU, NX>], &M, Option<&ControlBounds<NU>>),
        x: &SVector<f64, NX>,
    ) -> WarmStart<'_, NX, NU> {
        let measured = x.iter().all(|v| v.is_finite());
        if self.warm && measured {
            let (gains, dynamics, bounds) = feedback;
            let n = self.controls.len();
            let mut next = *x;
            for t in 0..n {
                let shifted = self.states[t];
                self.states[t] = next;
                // the gain of the knot this one was before the shift (the last repeated)
                let gain = &gains[(t + 1).min(n - 1)];
                let mut u = self.controls[t] + gain * (next - shifted);
                if let Some(b) = bounds {
                    u = b.project(&u);
                }
                let step = dynamics.step(&next, &u);
                if !(u.iter().all(|v| v.is_finite()) && step.iter().all(|v| v.is_finite())) {
                    break;
                }
                self.controls[t] = u;
                next = step;
                if t + 1 == n {
                    self.states[n] = next;
                }
            }
        }
        match (self.warm, self.initial_is_trajectory) {
            (true, _) => WarmStart::Trajectory {
                states: &self.states,
                controls: &self.controls,
            },
            (false, true) => WarmStart::Trajectory {
                states: &self.initial_states,
                controls: &self.initial_controls,
            },
            (false, false) => WarmStart::Controls(&self.initial_controls),
        }
    }

    /// The control for the measured state `x` and the first gain of `solver`'s solution,
    /// and the solution shifted by one knot into the warm start (a solve that ended on
    /// non-finite values leaves no usable warm start). The control is
    /// `u_0 + K_0 (x - x_0)`, projected on the bounds: `u_0` belongs to `x_0`, which is `x`
    /// only once the first gap is closed (a solve stopped by its iteration cap after a step
    /// shorter than 1 leaves it open). The shifted trajectory is `x_1 .. x_T` and
    /// `u_1 .. u_{T-1}` with the last control repeated and its state rolled out,
    /// `x_{T+1} = F(x_T, u_{T-1})`: a rollout from `x_1` wherever the solution was one.
    fn shift<R: StepReport, M: Dynamics<NX, NU>>(
        &mut self,
        solver: &Solver<NX, NU, S>,
        solution: R,
        dynamics: &M,
        bounds: Option<&ControlBounds<NU>>,
        x: &SVector<f64, NX>,
    ) -> MpcStep<NX, NU, R> {
        let (xs, us) = (solver.states(), solver.controls());
        let n = us.len();
        self.states[..n].copy_from_slice(&xs[1..]);
        self.controls[..n - 1].copy_from_slice(&us[1..]);
        self.controls[n - 1] = us[n - 1];
        let tail = dynamics.step(&xs[n], &us[n - 1]);
        self.states[n] = if tail.iter().all(|v| v.is_finite()) {
            tail
        } else {
            xs[n]
        };
        self.warm = solution.usable();
        let gain = solver.gains()[0];
        let mut control = us[0] + gain * (x - xs[0]);
        if let Some(b) = bounds {
            control = b.project(&control);
        }
        if !control.iter().all(|v| v.is_finite()) {
            control = us[0];
        }
        MpcStep {
            control,
            gain,
            solution,
        }
    }
}

/// A receding-horizon controller: the iLQR / DDP workspace and the shifted warm start, both
/// built once; a step allocates nothing. The buffers live where the [`Storage`] `S` puts
/// them, as for [`Solver`]: on the heap ([`Mpc::new`], `std` only) or inline for a horizon
/// fixed at compile time ([`Fixed`], [`Mpc::fixed`], also without `std`: the controller is
/// then a plain value the caller owns).
#[derive(Debug, Clone)]
pub struct Mpc<
    const NX: usize,
    const NU: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    solver: Solver<NX, NU, S>,
    method: Method,
    options: Options,
    receding: Receding<NX, NU, S>,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize> Mpc<NX, NU, Heap> {
    /// A controller over `horizon` knots running `method` with `options` at every step (cap
    /// `max_iterations` for a bounded step time); the first solve starts from zero controls.
    pub fn new(horizon: usize, method: Method, options: Options) -> Self {
        Self::with_horizon(Solver::new(horizon), method, options)
    }
}

impl<const NX: usize, const NU: usize, const KNOTS: usize, const KEPT: usize>
    Mpc<NX, NU, Fixed<KNOTS, KEPT>>
{
    /// [`Mpc::new`] inline for `KNOTS` knots, horizon `T = KNOTS - 1` (see [`Solver::fixed`]):
    /// no allocation, for `no_std` targets.
    pub fn fixed(method: Method, options: Options) -> Self {
        Self::with_horizon(Solver::fixed(), method, options)
    }
}

impl<const NX: usize, const NU: usize, S: Storage> Mpc<NX, NU, S> {
    /// The controller around `solver`, with warm-start buffers of its horizon.
    fn with_horizon(solver: Solver<NX, NU, S>, method: Method, options: Options) -> Self {
        let n = solver.horizon();
        Self {
            solver,
            method,
            options,
            receding: Receding::new(n),
        }
    }

    /// The first solve (and the first after [`Mpc::reset`]) starts from these controls, rolled
    /// out from the measured state. Fails if `controls` does not have the horizon's length.
    pub fn with_initial_controls(
        mut self,
        controls: &[SVector<f64, NU>],
    ) -> Result<Self, DdpError> {
        self.set_initial_controls(controls)?;
        Ok(self)
    }

    /// [`Mpc::with_initial_controls`] in place (a [`Fixed`] controller is large: this moves
    /// nothing); on an error the guess is left as it was.
    pub fn set_initial_controls(&mut self, controls: &[SVector<f64, NU>]) -> Result<(), DdpError> {
        self.receding.set_initial_controls(controls)
    }

    /// The first solve (and the first after [`Mpc::reset`]) starts from this trajectory, which
    /// need not be dynamically consistent nor start at the measured state (multiple shooting:
    /// the gaps close in the first full step). A state trajectory is often a far better guess
    /// than controls: sitting at the target (`states` all equal to it, zero controls)
    /// stabilises an inverted pendulum from a tilt in two iterations where the rollout of zero
    /// force falls over first. Fails on lengths other than `T + 1` states and `T` controls.
    pub fn with_initial_trajectory(
        mut self,
        states: &[SVector<f64, NX>],
        controls: &[SVector<f64, NU>],
    ) -> Result<Self, DdpError> {
        self.set_initial_trajectory(states, controls)?;
        Ok(self)
    }

    /// [`Mpc::with_initial_trajectory`] in place (moves nothing); on an error the guess is
    /// left as it was.
    pub fn set_initial_trajectory(
        &mut self,
        states: &[SVector<f64, NX>],
        controls: &[SVector<f64, NU>],
    ) -> Result<(), DdpError> {
        self.receding.set_initial_trajectory(states, controls)
    }

    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.receding.horizon()
    }

    /// The options each step solves with.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Forgets the warm start: the next step starts from the initial controls again.
    pub fn reset(&mut self) {
        self.receding.warm = false;
    }

    /// The solver of the last step, for its trajectory, gains and log.
    pub fn solver(&self) -> &Solver<NX, NU, S> {
        &self.solver
    }

    /// One step from the measured state `x`: solve, shift the solution into the next warm
    /// start, and return the control to apply. Malformed input (a NaN state, ...) is a
    /// [`DdpError`]; the warm start is then left as it was. The dynamics need second
    /// derivatives only under [`Method::Ddp`] (see [`Solver::solve`]): under it, a model
    /// without them ([`MaybeSecondOrder::second_order`] `None`) is
    /// [`DdpError::SecondOrderUnavailable`].
    pub fn step<M, C, T>(
        &mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x: &SVector<f64, NX>,
    ) -> Result<MpcStep<NX, NU>, DdpError>
    where
        M: MaybeSecondOrder<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        self.method.runs_on(problem.dynamics)?;
        let feedback = (
            self.solver.gains(),
            problem.dynamics,
            problem.bounds.as_ref(),
        );
        let warm = self.receding.start(feedback, x);
        let solution = self
            .solver
            .solve(self.method, problem, x, warm, &self.options)?;
        Ok(self.receding.shift(
            &self.solver,
            solution,
            problem.dynamics,
            problem.bounds.as_ref(),
            x,
        ))
    }

    /// [`Mpc::step`] always by iLQR, whatever [`Method`] the controller was built with, on any
    /// [`Dynamics`] (also one that does not implement [`MaybeSecondOrder`]).
    pub fn step_first_order<M, C, T>(
        &mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x: &SVector<f64, NX>,
    ) -> Result<MpcStep<NX, NU>, DdpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        let feedback = (
            self.solver.gains(),
            problem.dynamics,
            problem.bounds.as_ref(),
        );
        let warm = self.receding.start(feedback, x);
        let solution = self.solver.ilqr(problem, x, warm, &self.options)?;
        Ok(self.receding.shift(
            &self.solver,
            solution,
            problem.dynamics,
            problem.bounds.as_ref(),
            x,
        ))
    }

    /// Runs `steps` MPC steps (each a [`Mpc::step`]; [`Mpc::closed_loop_first_order`] for
    /// iLQR on dynamics that do not implement [`MaybeSecondOrder`]) against `plant(x, u, k) -> x+` from `x0` (the plant may differ
    /// from the problem's model: other parameters, noise, pushes at given `k`), timing each
    /// solve. Stops at the first [`DdpError`] (a plant that returned NaN, for one). `std`
    /// only (it records the run in `Vec`s and reads the clock).
    #[cfg(feature = "std")]
    pub fn closed_loop<M, C, T>(
        &mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        steps: usize,
        plant: impl FnMut(&SVector<f64, NX>, &SVector<f64, NU>, usize) -> SVector<f64, NX>,
    ) -> Result<ClosedLoop<NX, NU>, DdpError>
    where
        M: MaybeSecondOrder<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        ClosedLoop::run(
            problem.cost,
            problem.terminal,
            x0,
            steps,
            |x| self.step(problem, x),
            plant,
        )
    }

    /// [`Mpc::closed_loop`] by iLQR on any [`Dynamics`] (a learned model, a simulator's
    /// Jacobians): every step is [`Mpc::step_first_order`], iLQR whatever [`Method`] the
    /// controller was built with.
    #[cfg(feature = "std")]
    pub fn closed_loop_first_order<M, C, T>(
        &mut self,
        problem: &Problem<'_, M, C, T, NU>,
        x0: &SVector<f64, NX>,
        steps: usize,
        plant: impl FnMut(&SVector<f64, NX>, &SVector<f64, NU>, usize) -> SVector<f64, NX>,
    ) -> Result<ClosedLoop<NX, NU>, DdpError>
    where
        M: Dynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        ClosedLoop::run(
            problem.cost,
            problem.terminal,
            x0,
            steps,
            |x| self.step_first_order(problem, x),
            plant,
        )
    }
}

/// A receding-horizon controller under state and terminal constraints: [`Mpc`] with the
/// augmented-Lagrangian [`AlSolver`] in place of the plain solver. Besides the trajectory, the
/// multipliers are warm-started: after each step they are shifted by one knot like the
/// trajectory (the last repeated, [`AlSolver::shift_multipliers`]), and the next step starts
/// from them as [`AlOptions::multipliers`] says ([`MultiplierStart::Kept`]: the shifted
/// multipliers with the penalty restarted; `KeptWithPenalty` also keeps the penalty; `Zero`
/// starts every step cold). The first step (and the first after [`ConstrainedMpc::reset`])
/// starts from zero multipliers.
///
/// Which start is cheapest, measured on the cart-pole MPC held within a 0.3 m cart track
/// (`examples/examples/mpc_cartpole_track.rs`; 160 steps, DDP, at most 5 inner and 8 outer
/// iterations per step): cold multipliers took 333 inner iterations, the shifted ones with
/// the penalty restarted 283, the shifted ones with the penalty kept 232, so `KeptWithPenalty`
/// converges in the fewest (the test `examples/tests/mpc_cartpole_track.rs` asserts that
/// both kept starts beat the cold one). Keeping the penalty is no free lunch in general: a
/// penalty left large by one hard step makes the next inner problems stiffer (with 4 outer
/// iterations per step it overran the track less but cost twice as much), so measure on
/// your problem.
#[derive(Debug, Clone)]
pub struct ConstrainedMpc<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const NCT: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    solver: AlSolver<NX, NU, NC, NCT, S>,
    method: Method,
    options: AlOptions,
    receding: Receding<NX, NU, S>,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize, const NC: usize, const NCT: usize>
    ConstrainedMpc<NX, NU, NC, NCT, Heap>
{
    /// A controller over `horizon` knots running the augmented Lagrangian around `method`
    /// with `options` at every step (cap `options.inner.max_iterations` and
    /// `max_outer_iterations` for a bounded step time).
    pub fn new(horizon: usize, method: Method, options: AlOptions) -> Self {
        Self::around(AlSolver::new(horizon), method, options)
    }
}

impl<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    const NCT: usize,
    const KNOTS: usize,
    const KEPT: usize,
> ConstrainedMpc<NX, NU, NC, NCT, Fixed<KNOTS, KEPT>>
{
    /// [`ConstrainedMpc::new`] inline for `KNOTS` knots, horizon `T = KNOTS - 1`: no
    /// allocation, for `no_std` targets.
    pub fn fixed(method: Method, options: AlOptions) -> Self {
        Self::around(AlSolver::fixed(), method, options)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, const NCT: usize, S: Storage>
    ConstrainedMpc<NX, NU, NC, NCT, S>
{
    fn around(solver: AlSolver<NX, NU, NC, NCT, S>, method: Method, options: AlOptions) -> Self {
        let n = solver.horizon();
        Self {
            solver,
            method,
            options,
            receding: Receding::new(n),
        }
    }

    /// [`Mpc::set_initial_controls`].
    pub fn set_initial_controls(&mut self, controls: &[SVector<f64, NU>]) -> Result<(), DdpError> {
        self.receding.set_initial_controls(controls)
    }

    /// [`Mpc::set_initial_trajectory`].
    pub fn set_initial_trajectory(
        &mut self,
        states: &[SVector<f64, NX>],
        controls: &[SVector<f64, NU>],
    ) -> Result<(), DdpError> {
        self.receding.set_initial_trajectory(states, controls)
    }

    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.receding.horizon()
    }

    /// The options each step solves with.
    pub fn options(&self) -> &AlOptions {
        &self.options
    }

    /// Forgets the warm start: the next step starts from the initial guess and zero
    /// multipliers.
    pub fn reset(&mut self) {
        self.receding.warm = false;
    }

    /// The augmented-Lagrangian solver of the last step, for its trajectory, multipliers and
    /// logs.
    pub fn solver(&self) -> &AlSolver<NX, NU, NC, NCT, S> {
        &self.solver
    }

    /// One step from the measured state `x`: solve from the shifted trajectory and
    /// multipliers, shift both, and return the control to apply. Malformed input (and
    /// [`Method::Ddp`] on dynamics without second derivatives, as for [`Mpc::step`]) is a
    /// [`DdpError`]; the warm start is then left as it was.
    pub fn step<M, C, T, K, KT>(
        &mut self,
        problem: &ConstrainedProblem<'_, M, C, T, K, KT, NU>,
        x: &SVector<f64, NX>,
    ) -> Result<MpcStep<NX, NU, AlSolution>, DdpError>
    where
        M: MaybeSecondOrder<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NC>,
        KT: TerminalConstraint<NX, NCT>,
    {
        self.method.runs_on(problem.problem.dynamics)?;
        let options = AlOptions {
            multipliers: if self.receding.warm {
                self.options.multipliers
            } else {
                MultiplierStart::Zero
            },
            ..self.options
        };
        let inner = &problem.problem;
        let feedback = (
            self.solver.solver().gains(),
            inner.dynamics,
            inner.bounds.as_ref(),
        );
        let warm = self.receding.start(feedback, x);
        let solution = self.solver.solve(self.method, problem, x, warm, &options)?;
        self.solver.shift_multipliers();
        Ok(self.receding.shift(
            self.solver.solver(),
            solution,
            inner.dynamics,
            inner.bounds.as_ref(),
            x,
        ))
    }

    /// [`Mpc::closed_loop`] under the constraints: the closed-loop cost is the user's
    /// (without the penalty terms), the iterations per step the inner ones over all outer
    /// iterations.
    #[cfg(feature = "std")]
    pub fn closed_loop<M, C, T, K, KT>(
        &mut self,
        problem: &ConstrainedProblem<'_, M, C, T, K, KT, NU>,
        x0: &SVector<f64, NX>,
        steps: usize,
        plant: impl FnMut(&SVector<f64, NX>, &SVector<f64, NU>, usize) -> SVector<f64, NX>,
    ) -> Result<ClosedLoop<NX, NU>, DdpError>
    where
        M: MaybeSecondOrder<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NC>,
        KT: TerminalConstraint<NX, NCT>,
    {
        ClosedLoop::run(
            problem.problem.cost,
            problem.problem.terminal,
            x0,
            steps,
            |x| self.step(problem, x),
            plant,
        )
    }
}

fn check_length(what: Argument, got: usize, expected: usize) -> Result<(), DdpError> {
    if got == expected {
        Ok(())
    } else {
        Err(DdpError::LengthMismatch {
            what,
            expected,
            got,
        })
    }
}
