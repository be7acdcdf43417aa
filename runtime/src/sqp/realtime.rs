//! Real-time iterations for MPC ([`RealTimeSqp`]): one SQP iteration per control step, split
//! into a preparation phase before the state is measured and a feedback phase after.

use nalgebra::{SMatrix, SVector};

use super::solver::{CostsOnly, Curvature, Kkt, Lagrangian, QpStep};
use super::{Hessian, Options, Problem, Solution, Sqp, SqpError, Status};
#[cfg(feature = "std")]
use crate::ddp::Heap;
use crate::ddp::{Argument, Fixed, Storage, WarmStart};
use crate::model::{
    Dynamics, SecondOrderDynamics, StageConstraint, StageCost, TerminalConstraint, TerminalCost,
};
#[cfg(feature = "std")]
use crate::mpc::ClosedLoop;
use crate::mpc::{MpcStep, StepReport};
use crate::qp::{self, InitialState};

/// A receding-horizon controller by real-time iterations (SQP-RTI: Diehl, Bock, Schlöder et
/// al., "Real-time optimization and nonlinear model predictive control of processes
/// governed by differential-algebraic equations", J. Process Control 2002; acados's
/// `SQP_RTI`): instead of solving each step's problem to convergence, it takes one
/// multiple-shooting SQP iteration per control step from the last step's iterate shifted
/// by one knot. The iterate tracks the moving optimum over the steps (a contraction while
/// the sampling is fast against the nonlinearity), and each step costs one linearisation
/// and one QP.
///
/// # One step
///
/// 1. **Preparation** ([`RealTimeSqp::prepare`]), before the state is measured: the shifted
///    iterate is linearised, which writes the whole QP (costs' gradients and Hessians with
///    the dynamics' curvature weighted by the shifted multipliers, Jacobians, defects,
///    constraint rows and boxes) but its initial gap.
/// 2. **Feedback** ([`RealTimeSqp::feedback`]), once `x` is measured: the QP's initial gap
///    becomes `x - x_0` and the QP is solved, with the SQP's fallbacks ([`Sqp`]: the
///    Gauss-Newton QP where the exact one is not convex, a diagonal shift, Vardi's relaxation
///    of an infeasible linearisation). The **full step** is taken, without a line search (no
///    merit function is needed near the solution manifold, and the step time stays bounded),
///    the multipliers are the QP's, and the control is the new iterate's `u_0`, whose `x_0`
///    is now `x`. The iterate is then shifted by one knot: `x_1 .. x_T, F(x_T, u_{T-1})`,
///    `u_1 .. u_{T-1}, u_{T-1}`, and the multipliers likewise.
///
/// [`RealTimeSqp::step`] is the two in the order a loop runs them: feedback, then the next
/// step's preparation (a real-time loop applies the control between the two, so its
/// latency is the feedback alone).
///
/// The first step (and the first after [`RealTimeSqp::reset`] or after a step whose QP or
/// model failed) has no iterate to track: it runs [`Sqp::solve`] to convergence from the
/// guess ([`RealTimeSqp::set_initial_trajectory`], else zero controls rolled out, or the
/// last iterate after a failure), as acados users converge the first problem before
/// switching to RTI.
///
/// # What a step returns
///
/// [`MpcStep`] with the control, the gain `K_0` of the QP's last Newton system
/// ([`crate::qp::Qp::gains`]: near `x`, the QP's `u_0` moves by `K_0 dx`) and a
/// [`Solution`] describing the point the step linearised at: its cost, its residuals (the
/// violation counting the initial gap `x - x_0`), and the status
/// - [`Status::Converged`] when that point was already a KKT point to the options'
///   tolerances (the full step then changes it by about nothing; a step on a steady
///   trajectory),
/// - [`Status::IterationLimit`] for the one iteration a real-time step takes otherwise,
/// - [`Status::Qp`] when the QP failed (the control is then the shifted iterate's `u_0`,
///   and the next step solves to convergence), or [`Status::NonFinite`] from the model.
///
/// # Example
///
/// The double integrator of [`crate::sqp`]'s example held at the origin under `|u| <= 0.5`
/// and `|v| <= 0.3`:
///
/// ```
/// use costate::model::{Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost};
/// use costate::nalgebra::{SMatrix, SVector, matrix, vector};
/// use costate::sqp::{Hessian, Options, Problem, RealTimeSqp};
///
/// let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
/// let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
/// let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
/// let problem = Problem::new(&m, &cost, &terminal)
///     .with_control_bounds(vector![-0.5], vector![0.5])
///     .with_state_bounds(vector![f64::NEG_INFINITY, -0.3], vector![f64::INFINITY, 0.3]);
/// let mut mpc = RealTimeSqp::<2, 1, 0>::new(30, Hessian::Exact, Options::default());
/// let run = mpc.closed_loop(&problem, &vector![1.0, 0.0], 80, |x, u, _| m.step(x, u))?;
/// assert!(run.states.last().unwrap().norm() < 1e-2);
/// assert!(run.states.iter().all(|x| x[1].abs() <= 0.3 + 1e-9));
/// # Ok::<(), costate::sqp::SqpError>(())
/// ```
#[derive(Debug, Clone)]
pub struct RealTimeSqp<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    sqp: Sqp<NX, NU, NC, S>,
    hessian: Hessian,
    options: Options,
    phase: Phase,
}

/// Where the controller is between steps.
#[derive(Debug, Clone, Copy)]
enum Phase {
    /// No iterate to track: the next step solves to convergence, from the trajectory in the
    /// workspace (`trajectory`) or from zero controls rolled out.
    Cold { trajectory: bool },
    /// The iterate shifted for the next step, not yet linearised.
    Shifted,
    /// The shifted iterate linearised: the QP is written but for its initial gap.
    Prepared(Kkt),
    /// The linearisation of the shifted iterate was not finite.
    Failed(Status),
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize, const NC: usize> RealTimeSqp<NX, NU, NC, Heap> {
    /// A controller over `horizon` knots on the heap, iterating with `hessian` and
    /// `options` (whose `max_iterations` bounds only the converged first step).
    pub fn new(horizon: usize, hessian: Hessian, options: Options) -> Self {
        Self::around(Sqp::new(horizon), hessian, options)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, const KNOTS: usize>
    RealTimeSqp<NX, NU, NC, Fixed<KNOTS>>
{
    /// [`RealTimeSqp::new`] inline for `KNOTS` knots (horizon `KNOTS - 1`): no allocation,
    /// for `no_std` targets.
    pub fn fixed(hessian: Hessian, options: Options) -> Self {
        Self::around(Sqp::fixed(), hessian, options)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, S: Storage> RealTimeSqp<NX, NU, NC, S> {
    fn around(sqp: Sqp<NX, NU, NC, S>, hessian: Hessian, options: Options) -> Self {
        Self {
            sqp,
            hessian,
            options,
            phase: Phase::Cold { trajectory: false },
        }
    }

    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.sqp.horizon()
    }

    /// The options each step iterates with.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// The SQP workspace: the iterate after the last step (shifted), its multipliers, and
    /// the first step's log.
    pub fn sqp(&self) -> &Sqp<NX, NU, NC, S> {
        &self.sqp
    }

    /// Sets the guess the first step solves from: a state and control path, not
    /// necessarily dynamically consistent (multiple shooting).
    pub fn set_initial_trajectory(
        &mut self,
        states: &[SVector<f64, NX>],
        controls: &[SVector<f64, NU>],
    ) -> Result<(), SqpError> {
        let n = self.horizon();
        for (what, expected, got) in [
            (Argument::States, n + 1, states.len()),
            (Argument::Controls, n, controls.len()),
        ] {
            if expected != got {
                return Err(SqpError::LengthMismatch {
                    what,
                    expected,
                    got,
                });
            }
        }
        self.sqp.xs.copy_from_slice(states);
        self.sqp.us.copy_from_slice(controls);
        self.phase = Phase::Cold { trajectory: true };
        Ok(())
    }

    /// Forgets the iterate: the next step solves to convergence from zero controls rolled
    /// out from its measured state.
    pub fn reset(&mut self) {
        self.phase = Phase::Cold { trajectory: false };
    }

    /// The preparation phase: linearises the shifted iterate (nothing to do before the
    /// first step, or twice). [`RealTimeSqp::feedback`] prepares first if this was not
    /// called.
    pub fn prepare<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &mut self,
        problem: &Problem<'_, M, C, T, NX, NU, K, KT>,
    ) where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
    {
        if let Phase::Shifted = self.phase {
            // a failed linearisation is kept in the phase for the feedback to report
            let _ = match self.hessian {
                Hessian::Exact => self.prepared(problem, &Lagrangian),
                Hessian::GaussNewton => self.prepared(problem, &CostsOnly),
            };
        }
    }

    /// The feedback phase from the measured state `x`: the QP with the initial gap
    /// `x - x_0`, its full step, the control, and the shift (the first step: a solve to
    /// convergence). Malformed input (a non-finite `x`, bounds, options, too many rows) is
    /// an [`SqpError`] and changes nothing.
    pub fn feedback<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &mut self,
        problem: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x: &SVector<f64, NX>,
    ) -> Result<MpcStep<NX, NU, Solution>, SqpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
    {
        match self.hessian {
            Hessian::Exact => self.feedback_with(problem, x, &Lagrangian),
            Hessian::GaussNewton => self.feedback_with(problem, x, &CostsOnly),
        }
    }

    /// One step: [`RealTimeSqp::feedback`], then [`RealTimeSqp::prepare`] for the next.
    pub fn step<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &mut self,
        problem: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x: &SVector<f64, NX>,
    ) -> Result<MpcStep<NX, NU, Solution>, SqpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
    {
        let step = self.feedback(problem, x)?;
        self.prepare(problem);
        Ok(step)
    }

    /// [`crate::mpc::Mpc::closed_loop`] by real-time iterations: `steps` steps against
    /// `plant(x, u, k) -> x+` from `x0`, each step timed whole (feedback and preparation).
    #[cfg(feature = "std")]
    pub fn closed_loop<M, C, T, K, KT, const NCS: usize, const NCT: usize>(
        &mut self,
        problem: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x0: &SVector<f64, NX>,
        steps: usize,
        plant: impl FnMut(&SVector<f64, NX>, &SVector<f64, NU>, usize) -> SVector<f64, NX>,
    ) -> Result<ClosedLoop<NX, NU>, SqpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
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

    /// The linearisation of the iterate for this step: the prepared one, or made now.
    fn prepared<M, C, T, K, KT, H, const NCS: usize, const NCT: usize>(
        &mut self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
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
        match self.phase {
            Phase::Prepared(kkt) => Ok(kkt),
            Phase::Failed(status) => Err(status),
            Phase::Cold { .. } | Phase::Shifted => {
                // the initial gap is not known yet: the residuals are those with x = x_0
                let x0 = self.sqp.xs[0];
                let kkt = self.sqp.linearise(p, &x0, curvature);
                self.phase = match kkt {
                    Ok(kkt) => Phase::Prepared(kkt),
                    Err(status) => Phase::Failed(status),
                };
                kkt
            }
        }
    }

    fn feedback_with<M, C, T, K, KT, H, const NCS: usize, const NCT: usize>(
        &mut self,
        p: &Problem<'_, M, C, T, NX, NU, K, KT>,
        x: &SVector<f64, NX>,
        curvature: &H,
    ) -> Result<MpcStep<NX, NU, Solution>, SqpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        K: StageConstraint<NX, NU, NCS>,
        KT: TerminalConstraint<NX, NCT>,
        H: Curvature<NX, NU, M>,
    {
        let options = self.options;
        if let Phase::Cold { trajectory } = self.phase {
            let warm = if trajectory {
                WarmStart::Last
            } else {
                WarmStart::Zero
            };
            let solution = self.sqp.solve(self.hessian, p, x, warm, &options)?;
            let failed = !matches!(
                solution.status,
                Status::Converged | Status::IterationLimit | Status::LineSearchFailed
            );
            return Ok(self.shift(solution, p.dynamics, failed));
        }
        self.sqp
            .validate(p, x, &WarmStart::Last, &options, [NCS, NCT])?;
        let kkt = match self.prepared(p, curvature) {
            Ok(kkt) => kkt,
            Err(status) => {
                let solution = unstepped(status, &Kkt::default());
                return Ok(self.shift(solution, p.dynamics, true));
            }
        };
        let gap = x - self.sqp.xs[0];
        let kkt = Kkt {
            violation: kkt.violation.max(gap.amax()),
            ..kkt
        };
        self.sqp.problem.x0 = InitialState::Fixed(gap);
        let QpStep {
            report,
            shift,
            iterations,
            gauss_newton,
            ..
        } = match self.sqp.convexified_qp(p, x, curvature, &options, 0.0)? {
            Ok(step) => step,
            Err(status) => {
                return Ok(self.shift(unstepped(status, &kkt), p.dynamics, true));
            }
        };
        let mut solution = Solution {
            status: Status::IterationLimit,
            cost: kkt.cost,
            iterations: 1,
            qp_iterations: iterations,
            violation: kkt.violation,
            stationarity: kkt.stationarity,
            complementarity: kkt.complementarity,
            penalty: 0.0,
            convexified: usize::from(shift > 0.0 || gauss_newton),
            corrections: 0,
        };
        if report.status != qp::Status::Solved {
            solution.status = Status::Qp {
                status: report.status,
                iteration: 1,
            };
            return Ok(self.shift(solution, p.dynamics, true));
        }
        if kkt.stationarity <= options.tol_stationarity * kkt.multipliers.max(1.0)
            && kkt.violation <= options.tol_primal
            && kkt.complementarity <= options.tol_complementarity
        {
            solution.status = Status::Converged;
        }
        self.sqp.trial(1.0);
        self.sqp.accept();
        Ok(self.shift(solution, p.dynamics, false))
    }

    /// The control and gain of the iterate's first knot, then the iterate and its
    /// multipliers shifted by one knot (the last control and multipliers repeated, the last
    /// state rolled out). After a `failed` step the next one solves to convergence from the
    /// shifted iterate.
    fn shift<M: Dynamics<NX, NU>>(
        &mut self,
        solution: Solution,
        dynamics: &M,
        failed: bool,
    ) -> MpcStep<NX, NU, Solution> {
        let s = &mut self.sqp;
        let n = s.us.len();
        let control = s.us[0];
        let gain = if failed {
            SMatrix::zeros()
        } else {
            s.qp.gains()[0]
        };
        s.xs.copy_within(1.., 0);
        s.us.copy_within(1.., 0);
        let tail = dynamics.step(&s.xs[n - 1], &s.us[n - 1]);
        if tail.iter().all(|v| v.is_finite()) {
            s.xs[n] = tail;
        }
        // pis[t] belongs to the defect into knot t: knot 0 has none
        s.pis.copy_within(2.., 1);
        s.lambda.copy_within(1.., 0);
        self.phase = if failed {
            Phase::Cold { trajectory: true }
        } else {
            Phase::Shifted
        };
        MpcStep {
            control,
            gain,
            solution,
        }
    }
}

/// A step that took no QP step: `status`, with the residuals of the point it stopped at.
fn unstepped(status: Status, kkt: &Kkt) -> Solution {
    Solution {
        status,
        cost: kkt.cost,
        iterations: 0,
        qp_iterations: 0,
        violation: kkt.violation,
        stationarity: kkt.stationarity,
        complementarity: kkt.complementarity,
        penalty: 0.0,
        convexified: 0,
        corrections: 0,
    }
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
