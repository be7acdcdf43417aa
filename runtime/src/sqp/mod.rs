//! Multiple-shooting sequential quadratic programming on the [`mod@crate::model`] traits: states
//! and controls are both decision variables, the dynamics are equality constraints
//! `F(x_t, u_t) - x_{t+1} = 0`, and every iteration solves the optimal-control QP of
//! [`crate::qp`] (a Riccati-structured interior-point method, `O(T (nx + nu)^3)`) in the step
//! `(dx, du)`.
//!
//! # The problem
//!
//! ```text
//! minimise   sum_{t<T} l(x_t, u_t, t) + lf(x_T)
//! subject to x_{t+1} = F(x_t, u_t),  x_0 = x0,
//!            c(x_t, u_t, t) (= or <=) 0   (t < T),   c_T(x_T) (= or <=) 0,
//!            x_lower <= x_t <= x_upper   (t = 1 ..= T),   u_lower <= u_t <= u_upper
//! ```
//!
//! as a [`Problem`]: any [`crate::model::Dynamics`], [`crate::model::StageCost`],
//! [`crate::model::TerminalCost`], [`crate::model::StageConstraint`] and
//! [`crate::model::TerminalConstraint`] (rows of [`crate::model::ConstraintKind`]), with
//! [`Bounds`] on states and controls.
//!
//! # One iteration
//!
//! 1. **Linearise** at the iterate `z = (x, u)`: the QP's knot `t` gets `A = F_x`,
//!    `B = F_u`, the defect `b = F(x_t, u_t) - x_{t+1}` as its affine term, the cost's
//!    gradient, the constraint rows `c + c_x dx + c_u du (= or <=) 0` and the bounds shifted
//!    by the iterate; the initial condition is `dx_0 = x0 - x_0`. So a guess need not be
//!    dynamically consistent ([`crate::ddp::WarmStart::Trajectory`]: a guessed path, not a
//!    rollout), and a full step closes every defect of affine dynamics.
//! 2. **The Hessian** ([`Hessian`]): [`Hessian::Exact`] is the costs' Hessians plus the
//!    dynamics' `lambda`-Hessian ([`crate::model::SecondOrderDynamics`]) weighted by the
//!    current dynamics multipliers; the constraints' curvature is not included (their traits
//!    are first order), which is exact for linear constraints (bounds, tracks, linear
//!    terminal conditions) and costs the superlinear rate otherwise. [`Hessian::GaussNewton`]
//!    keeps the costs' Hessians only.
//! 3. **Convexification through the Riccati factorisation.** The QP is solved with the
//!    Hessian as it is: its interior-point Newton steps factorise `R_t + B_t' P_{t+1} B_t`
//!    stage by stage, which is positive definite exactly when the Hessian reduced to the
//!    dynamics' null space is (a stage block `[Q S'; S R]` may be indefinite without harm).
//!    When a factorisation fails the QP reports [`crate::qp::Status::NotConvex`]; then this
//!    iteration's QP gets the Gauss-Newton Hessian (the costs' only; the log's `hessian`
//!    column says `gauss-newton`), and if that is not convex (or unbounded) either,
//!    `delta I` is added to every stage's block and the terminal `Q`, `delta` from
//!    [`Options::shift_initial`] times the largest Hessian entry, growing by
//!    [`Options::shift_factor`] until the QP solves (the `shift` column;
//!    [`Solution::convexified`] counts both). On the cart-pole track the exact Hessian is
//!    not convex at one of 9 iterations; shifting it there instead (the first version)
//!    left 100 iterations of short steps.
//!    An infeasible linearisation (linearised constraints with no common point) is solved
//!    again with its violated constraints scaled by [`Options::relaxation`] (Vardi's
//!    relaxation: the zero step is feasible in the limit; the `relax` column).
//! 4. **Globalisation: an l1 merit line search.** `phi(z) = J(z) + nu V(z)` with `V` the
//!    summed violations (defects, `x0 - x_0`, rows, bounds); the penalty `nu` is raised to
//!    [`Options::penalty_margin`] times the QP's largest multiplier (never lowered), which
//!    makes the QP step a descent direction with directional derivative at most
//!    `grad J' dz - theta nu V(z)` (`theta` the relaxation, 1 unless relaxed; Nocedal &
//!    Wright, Numerical Optimization, 18.29). Backtracking
//!    from `alpha = 1` by [`Options::shrink`] to the first step meeting Armijo's condition
//!    with [`Options::armijo`]; the multipliers are the QP's (a full dual step).
//!    **A second-order correction** ([`Options::second_order_correction`], off by default;
//!    Nocedal & Wright 18.3, Ipopt's SOC). Near a solution the l1 merit can reject full steps
//!    for the constraints' curvature alone (the Maratos effect): the linearisation's error
//!    in the defects grows with `|dz|^2`, and with a large penalty it outweighs the cost's
//!    decrease. When the exact Hessian's full step is rejected with the violation no smaller
//!    than at the iterate, the QP is solved once more with the same Hessian and Jacobians
//!    and its constants (each knot's defect, the stage and terminal rows; the bounds are
//!    linear) shifted by the constraints' values at `z + dz` minus their linearisation's
//!    there; that step is taken whole if it passes the same Armijo test, else the
//!    backtracking on `dz` goes on (the first QP's step, multipliers and constants restored
//!    from a per-knot buffer of the workspace). The log's `soc` column and
//!    [`Solution::corrections`] say when. A Gauss-Newton step is not Newton's: its rejection
//!    is no Maratos effect, and correcting it cost the rocket 3 iterations. On the pendulum
//!    with a soft rate bound priced at ten times its multiplier, where the plain search cuts
//!    every step near the solution to 1/64 and ends at the iteration limit, it converges in
//!    35 iterations (as the hard problem); it is off by default because the same bound at a
//!    tenth of its multiplier then takes 36 iterations instead of 24.
//!    **A Levenberg term.** When the search would cut the step below
//!    [`Options::proximal_cut`] the QP model is trusted too far: `(mu / 2) |dz|^2` is added
//!    to the QP's cost (`mu` from [`Options::proximal_min`], times
//!    [`Options::proximal_factor`] per retry) and the QP solved again from the same
//!    linearisation; after each full step `mu` shrinks by that factor, to zero below its
//!    smallest value (the Newton rate near a solution; the log's `levenberg` column). With
//!    no running cost and a linear terminal cost (the rocket) the first QP's objective is
//!    linear: the smallest shift that bounds it gives a huge step no length of which
//!    decreases the merit, and only this term gets the solve going.
//! 5. **Convergence** on the KKT residuals at the iterate: the Lagrangian's gradient
//!    (relative to the largest multiplier), the largest violation (absolute) and the
//!    complementarity `|multiplier * slack|`, tested before each QP.
//!
//! # Statuses and errors
//!
//! [`Status::Converged`], [`Status::IterationLimit`], [`Status::Qp`] (the QP's own status:
//! an infeasible linearisation with its Farkas certificate, an iteration limit, a QP not
//! convex even at the largest shift), [`Status::LineSearchFailed`] and
//! [`Status::NonFinite`] (the model returned NaN or infinity, naming what and where).
//! Malformed input (lengths, NaN guesses or bounds, inverted bounds, too many constraint
//! rows for the workspace, options) is an [`SqpError`] before any work.
//!
//! # Storage
//!
//! [`Sqp`] is generic over [`crate::ddp::Storage`] as the DDP solver and the QP are:
//! [`Sqp::new`] on the heap, [`Sqp::fixed`] inline.
//!
//! # Example
//!
//! A double integrator steered from rest at 1 to the origin with `|u| <= 0.5` and the
//! velocity bounded by 0.3, from a straight line of states (not a rollout):
//!
//! ```
//! use costate::ddp::WarmStart;
//! use costate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
//! use costate::nalgebra::{SMatrix, SVector, matrix, vector};
//! use costate::sqp::{Hessian, Options, Problem, Sqp};
//!
//! let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
//! let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
//! let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
//! let problem = Problem::new(&m, &cost, &terminal)
//!     .with_control_bounds(vector![-0.5], vector![0.5])
//!     .with_state_bounds(vector![f64::NEG_INFINITY, -0.3], vector![f64::INFINITY, 0.3]);
//! let x0 = vector![1.0, 0.0];
//! let states: Vec<_> = (0..=50).map(|t| x0 * (1.0 - t as f64 / 50.0)).collect();
//! let controls = vec![SVector::zeros(); 50];
//! let mut sqp = Sqp::<2, 1, 0>::new(50);
//! let warm = WarmStart::Trajectory { states: &states, controls: &controls };
//! let sol = sqp.solve(Hessian::Exact, &problem, &x0, warm, &Options::default())?;
//! assert!(sol.converged() && sol.violation <= 1e-10);
//! assert!(sqp.states().iter().all(|x| x[1].abs() <= 0.3 + 1e-9));
//! # Ok::<(), costate::sqp::SqpError>(())
//! ```

mod error;
mod problem;
mod realtime;
mod report;
mod solver;

pub use error::SqpError;
pub use problem::{Bounds, Problem};
pub use realtime::RealTimeSqp;
pub use report::{Hessian, IterationLog, Options, Solution, Status};
pub use solver::Sqp;
