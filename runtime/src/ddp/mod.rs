//! iLQR, DDP and FDDP-style multiple shooting on the [`mod@crate::model`] traits, with control
//! bounds: one backward / forward machinery, one [`Solver`] workspace per horizon (on the heap,
//! or fixed-size for `no_std`: "Storage" below); state and
//! terminal constraints by an augmented-Lagrangian outer loop around it ([`constrained`]).
//!
//! One module rather than `ilqr` and `ddp`: the two differ only in whether the backward pass
//! adds the second-order dynamics term, so [`Solver::ilqr`] and [`Solver::ddp`] are two entry
//! points of one iteration (the term is a type parameter, so iLQR carries no run-time cost for
//! it).
//!
//! A method chosen at run time ([`Solver::solve`] with a [`Method`], [`crate::mpc::Mpc`],
//! [`AlSolver::solve`]) cannot be checked against the model's traits by the compiler, so the
//! model declares its derivatives instead ([`crate::model::MaybeSecondOrder`]; acados
//! likewise takes `hessian_approx`, exact or Gauss-Newton, as a solver option and checks it
//! against the model and cost it is given when the solver is built): every
//! [`crate::model::SecondOrderDynamics`] has the second-order part by a blanket
//! implementation, a first-order model declares that it has none (or is wrapped in
//! [`crate::model::FirstOrder`]), [`Method::Ilqr`] runs on both, and [`Method::Ddp`] on a
//! first-order model is [`DdpError::SecondOrderUnavailable`] before any work. On a
//! second-order model the dispatch resolves to [`Solver::ddp`] itself, the same compiled
//! iteration (the `ddp_by_method` bench measures it).
//!
//! # The iteration
//!
//! Along the current trajectory `(x_t, u_t)` with gaps `f_0 = x0 - x_0`,
//! `f_{t+1} = F(x_t, u_t) - x_{t+1}` (zero for a rollout), the backward pass from
//! `V_x = lf_x`, `V_xx = lf_xx` at `T` computes, for `t = T-1 .. 0`,
//!
//! ```text
//! v+   = V_x' + V_xx' f_{t+1}                 (gradient where the dynamics land)
//! Q_x  = l_x + F_x' v+          Q_u  = l_u + F_u' v+
//! Q_xx = l_xx + F_x' V_xx' F_x  Q_ux = l_ux + F_u' V_xx' F_x   Q_uu = l_uu + F_u' V_xx' F_u
//!        (+ the blocks of d2(v+' F), DDP only)
//! k = -(Q_uu + mu I)^{-1} Q_u,  K = -(Q_uu + mu I)^{-1} Q_ux   (box QP under bounds)
//! V_x  = Q_x + K' Q_uu k + K' Q_u + Q_ux' k
//! V_xx = Q_xx + K' Q_uu K + K' Q_ux + Q_ux' K
//! ```
//!
//! (for a linear-quadratic problem this is [`crate::lqr::finite`]'s recursion about the
//! trajectory, so with `mu = 0` one step reaches the optimum). The forward pass of length
//! `alpha` rolls `u = u_t + alpha k_t + K_t (x - x_t)` through the dynamics, keeping `(1 -
//! alpha)` of each gap (Crocoddyl's FDDP, Mastalli et al. 2020): a full step closes every gap,
//! a shorter one shrinks them. The expected reduction `alpha d1 + alpha^2 d2 / 2` has
//! `d1 = -sum Q_u'k - sum (V_x + V_xx f)'f + dv`, `d2 = -sum k'Q_uu k + sum f'V_xx f - 2 dv`,
//! where `dv = -sum f_t' V_xx,t (x_try,t - x_t)` is zero for a rollout (on a linear-quadratic
//! problem the full step's is exactly the cost of the infeasible start less the optimum).
//! DDP adds its second-order term only once the gaps are closed: along an inconsistent
//! trajectory the value gradient is no multiplier of a feasible point, and it can grow large
//! enough backwards through unstable dynamics that `lambda' F_uu` keeps `Q_uu` indefinite for
//! every regularisation (the cart-pole from a straight-line warm start did); until then the
//! step is iLQR's. A step is accepted when the actual reduction is at least
//! [`LineSearch::acceptance`] times the expected one (or, when the expected change is below
//! the rounding of the cost and so cannot be compared with the actual one, when the cost did
//! not clearly rise).
//!
//! The regularisation `mu` follows Tassa, Erez & Todorov (2012) ([`Regularization`]), or
//! Crocoddyl's rule by step length ([`RegularizationRule::CROCODDYL`]). Far from
//! the optimum DDP's second-order term can leave `Q_uu` indefinite at many iterations, and
//! each then costs a pass per regularisation increase and a step damped by a large `mu`;
//! with [`Options::gauss_newton_fallback`] such an iteration takes the Gauss-Newton step
//! instead (positive definite whenever the cost's Hessians are and `V_xx` stays
//! semidefinite), and `mu` grows only if that fails too, so DDP runs as iLQR until its own
//! `Q_uu` is positive definite and converges as DDP from there. Off by default, as it only
//! pays where Gauss-Newton is a good global method (the option's docs give the measurements;
//! the log's last column says which step each iteration took). Control
//! bounds are handled as in Tassa, Mansard & Todorov (2014): `k` solves a box-constrained QP by
//! projected Newton, `K` is zero in the clamped rows, and the forward pass projects onto the
//! box, so no returned control violates a bound ([`Solver::clamped`] says which are active).
//!
//! # Errors and statuses
//!
//! Malformed input (horizon 0, warm starts of the wrong length, NaN or infinite `x0`, states,
//! controls or bounds, `lower > upper`, options out of range, [`Method::Ddp`] on a model
//! without second derivatives) is a [`DdpError`] before any work, naming its input by an
//! [`Argument`] and an option by a [`Setting`] (enums shared with [`crate::sqp`] and
//! [`crate::qp`]).
//! What happens to a well-formed problem is [`Solution::status`]: [`Status::Converged`],
//! [`Status::IterationLimit`], [`Status::TimeLimit`] ([`Options::time_limit`]),
//! [`Status::Stopped`] (an [`Observer`] asked to), [`Status::RegularizationLimit`] (no descent
//! step even at the largest regularisation) or [`Status::NonFinite`] (the model returned NaN or
//! infinity at the trajectory reached; trial steps with non-finite values are simply rejected
//! by the line search). A solve's `Ok` is not a converged solve: [`Solution`] is
//! `#[must_use]`, and [`Solution::ensure_converged`] makes every other status an error for `?`:
//!
//! ```compile_fail
//! #![deny(unused_must_use)]
//! # use costate::ddp::{Options, Problem, Solver, WarmStart};
//! # use costate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
//! # use nalgebra::{matrix, vector, SMatrix, SVector};
//! # fn main() -> Result<(), costate::ddp::DdpError> {
//! # let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
//! # let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
//! # let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
//! let mut solver = Solver::<2, 1>::new(50);
//! let problem = Problem::new(&m, &cost, &terminal);
//! // error: unused `Solution` that must be used (the status is never looked at)
//! solver.ddp(&problem, &vector![1.0, 0.0], WarmStart::Zero, &Options::default())?;
//! # Ok(())
//! # }
//! ```
//!
//! # Watching and stopping a solve
//!
//! [`Solver::observe`] runs a solve with an [`Observer`] (a closure `FnMut(&IterationLog) ->
//! Flow` is one) called after every iteration, which can end it with [`Flow::Stop`]; and
//! [`Options::time_limit`] ends a solve after a wall-clock budget (`std` only).
//!
//! # Constraints
//!
//! Equality and inequality constraints on states and controls along the trajectory
//! ([`crate::model::StageConstraint`]) and on the final state
//! ([`crate::model::TerminalConstraint`]) go through [`Problem::with_constraints`] to
//! [`AlSolver::ilqr`] or [`AlSolver::ddp`]: an augmented-Lagrangian outer loop (as ALTRO)
//! whose inner solves are this module's iLQR / DDP on the cost plus the penalty terms
//! ([`AugmentedStageCost`], [`AugmentedTerminalCost`]), with multiplier and penalty updates
//! and the violation in its log ([`OuterIterationLog`]). The method, its statuses and why DDP
//! converges where Gauss-Newton iLQR stalls on terminal-only objectives are in [`constrained`].
//!
//! # Allocation
//!
//! [`Solver::new`] allocates the per-knot storage; a solve allocates nothing (with
//! [`Options::log`] on, the log reserves its capacity once per solve).
//!
//! # Storage, and `no_std`
//!
//! The solver is one code generic over where its buffers live, `Solver<NX, NU, S: Storage>`
//! (and [`crate::mpc::Mpc`] likewise): [`Heap`] (the default; `Vec`s sized by
//! [`Solver::new`]`(horizon)`; needs the `std` feature) or [`Fixed<KNOTS>`](Fixed) (arrays
//! inline, sized at compile time; no allocation, so it builds with the `std` feature off, in
//! a `#![no_std]` crate without `alloc`). A [`Storage`] names a buffer type per element type
//! (a generic associated type: `Vec<T>`, or [`FixedBuf<T, KNOTS>`](FixedBuf)) that
//! dereferences to the slice of the knots in use, so every line of the iteration indexes,
//! iterates and copies buffers the same way for both.
//!
//! `Fixed` counts knots, not controls: `Solver::<4, 1, Fixed<41>>::fixed()` has horizon 40
//! (stable Rust cannot write the `[x; T + 1]` of the states for a const `T`, so the capacity
//! is the number of states and the control buffers leave one slot unused). The workspace is a
//! plain value: `size_of::<Solver<NX, NU, Fixed<K>>>()` is about `8 K (5 NX + 4 NU + 3 NX^2
//! + 3 NX NU + NU^2)` bytes (for the cart-pole's 4 states, 1 control and 41 knots 28 KB; with the MPC's warm start the `costate-embedded` controller is 31.7 KB, and the whole
//! no_std process that runs two MPC steps with it peaks at 38.4 KB of stack by valgrind's
//! massif, 40-45 KiB by bisecting `ulimit -s`, where an empty C `main` takes 7.5 KB and
//! 12-16 KiB: `embedded/stack.sh`; its constrained controller, [`AlSolver`] inside
//! [`crate::mpc::ConstrainedMpc`] with the track's 2 rows, is 34.3 KB, and running one
//! constrained step after those two, in the next frame, raises the peak to 41.4 KB, 47 KiB). Place it where it may live: a `main` frame, a `static`, a task's
//! state; build it in place and configure it with the `&mut` setters
//! ([`crate::mpc::Mpc::set_initial_trajectory`]) rather than the consuming builders, which
//! move it. An accepted step swaps the trial and current trajectories by copying `Fixed`
//! buffers (a pointer swap with `Heap`).
//!
//! What `Fixed` changes: the per-iteration logs keep only the last iteration
//! ([`LastIteration`]; the [`Solution`] has the final numbers; the same for the augmented
//! Lagrangian's outer log, [`AlSolver::fixed`]); [`crate::mpc::Mpc::closed_loop`] is `std`
//! only. Without `std`,
//! float functions go through libm (nalgebra's `libm` feature, the DSL's libm kernels).
//!
//! ```
//! use costate::ddp::{Options, Problem, Solver, WarmStart};
//! use costate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
//! use nalgebra::{matrix, vector, SMatrix, SVector};
//!
//! // a double integrator steered to the origin
//! let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
//! let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
//! let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
//! let mut solver = Solver::<2, 1>::new(50);
//! let sol = solver
//!     .ilqr(
//!         &Problem::new(&m, &cost, &terminal),
//!         &vector![1.0, 0.0],
//!         WarmStart::Zero,
//!         &Options::default(),
//!     )?
//!     .ensure_converged()?;
//! assert_eq!(sol.iterations, 1);
//! println!("{sol}"); // converged after 1 iterations: cost ...
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod boxqp;
pub mod constrained;
pub(crate) mod error;
mod gauss_newton;
#[doc(hidden)]
pub mod knot;
mod report;
mod solver;
mod storage;

pub use constrained::{
    AlOptions, AlSolution, AlSolver, AlStatus, AugmentedStageCost, AugmentedTerminalCost,
    ConstrainedProblem, MultiplierStart, OuterIterationLog,
};
pub use error::{Argument, DdpError, Setting};
pub use gauss_newton::GaussNewton;
pub use report::{
    Flow, IterationLog, LineSearch, NotConverged, Observer, Options, Profile, Quantity,
    Regularization, RegularizationRule, Solution, Status,
};
pub use solver::{ControlBounds, Method, Observed, Problem, Solver, WarmStart};
#[cfg(feature = "std")]
pub use storage::Heap;
pub use storage::{Fixed, FixedBuf, IterationRecord, LastIteration, Storage};
