//! The guide: from a model written as Rust to a swing-up and a receding-horizon controller.
//!
//! Every code block here compiles and runs as a test, so the guide cannot drift from the API.
//! The grammar itself (what a model may contain, which Rust a body may use, what the macro
//! emits) is the reference on the attribute, [`macro@crate::model`].
//!
//! # 1. Declare a model
//!
//! A model is an inline module under `#[costate::model]`: valid Rust, so rustfmt formats it and
//! rust-analyzer navigates it. Structs take roles by attribute (`#[state]`, `#[control]`,
//! `#[params]`, `#[cost_inputs]`); functions are the dynamics and the costs. Here a damped
//! pendulum, continuous, stepped by semi-implicit Euler, with a mass that can change at run
//! time, and a swing-up task whose target and weights are run-time inputs. The names the
//! macro gives do not move as a model grows: the model is `pendulum::Model` (here the
//! `#[params]` struct `Pendulum`), each cost a type named after its fn (`Running`, `Terminal`,
//! holding the `Task` they read as `inputs`), the step `pendulum::DT`:
//!
//! ```
//! #[costate::model]
//! pub mod pendulum {
//!     #[state]
//!     pub struct State { pub theta: f64, pub omega: f64 }
//!     #[control]
//!     pub struct Control { pub tau: f64 }
//!
//!     /// The model: run-time parameters with defaults (change `m` without recompiling).
//!     #[params]
//!     pub struct Pendulum {
//!         #[default = 1.0] pub m: f64,
//!         #[default = 1.0] pub l: f64,
//!         #[default = 0.1] pub b: f64,
//!     }
//!     /// A compile-time constant, folded into the derivatives.
//!     pub const G: f64 = 9.81;
//!
//!     /// What the costs read at run time.
//!     #[cost_inputs]
//!     pub struct Task {
//!         #[default = [std::f64::consts::PI, 0.0]] pub target: [f64; 2],
//!         #[default = 0.1] pub r: f64,
//!     }
//!
//!     #[dynamics(continuous, integrator = semi_implicit_euler, dt = 0.02)]
//!     pub fn f(x: &State, u: &Control, p: &Pendulum) -> State {
//!         let inertia = p.m * p.l.powi(2);
//!         State {
//!             theta: x.omega,
//!             omega: (u.tau - p.b * x.omega - p.m * G * p.l * x.theta.sin()) / inertia,
//!         }
//!     }
//!
//!     #[stage_cost]
//!     pub fn running(x: &State, u: &Control, task: &Task) -> f64 {
//!         let e = x.theta - task.target[0];
//!         0.5 * (0.01 * e.powi(2) + 0.01 * x.omega.powi(2) + task.r * u.tau.powi(2))
//!     }
//!
//!     #[terminal_cost]
//!     pub fn terminal(x: &State, task: &Task) -> f64 {
//!         let (e0, e1) = (x.theta - task.target[0], x.omega - task.target[1]);
//!         0.5 * (1000.0 * e0.powi(2) + 100.0 * e1.powi(2))
//!     }
//! }
//!
//! use costate::prelude::*;
//! use pendulum::{Model, Pendulum, Running, Task, Terminal};
//!
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     let model = Model::default();
//!     // the costs of the default task (`Running::new(Task { .. })` for another)
//!     let (running, terminal) = (Running::default(), Terminal::default());
//!     assert_eq!(running.inputs, Task::default());
//!
//!     // 2. What the macro wrote: sizes, names, the step, the plain f64 step, exact derivatives.
//!     assert_eq!((pendulum::NX, pendulum::NU, pendulum::DT), (2, 1, 0.02));
//!     assert_eq!(<Pendulum as Dynamics<2, 1>>::STATE_NAMES, ["theta", "omega"]);
//!     let (x, u) = (SVector::from([0.3, -0.2]), SVector::from([0.5]));
//!     assert_eq!(
//!         model.step(&x, &u),
//!         pendulum::step(&pendulum::State::from_vector(&x), &pendulum::Control::from_vector(&u), &model)
//!             .to_vector()
//!     );
//!
//!     // 3. Check derivatives against central differences (worth doing for hand-written ones).
//!     let opts = model::check::FdOptions::default();
//!     model::check::dynamics(&model, &x, &u, &opts)?.ensure(1e-6)?;
//!     model::check::second_order(&model, &x, &u, &SVector::from([1.0, -2.0]), &opts)?.ensure(1e-6)?;
//!     // the run-time parameters as one vector (`Parameters`), as system identification moves
//!     // them, and their Jacobian `dF/dp`
//!     assert_eq!(<Pendulum as Parameters<3>>::PARAMETER_NAMES, ["m", "l", "b"]);
//!     assert_eq!(model.parameters(), SVector::from([1.0, 1.0, 0.1]));
//!     model::check::parameters(&model, &x, &u, &opts)?.ensure(1e-6)?;
//!
//!     // 4. Solve: a torque-limited swing-up by DDP (iLQR: `solver.ilqr`), 250 knots.
//!     let horizon = 250;
//!     let limit = SVector::from([3.0]);
//!     let problem = Problem::new(&model, &running, &terminal).with_bounds(-limit, limit);
//!     let mut solver = Solver::<2, 1>::new(horizon); // the workspace, reused by every solve
//!     let x0 = SVector::zeros(); // hanging down at rest
//!     // `?` on the solve refuses malformed input; `ensure_converged` refuses a solve that
//!     // ended for any other reason than convergence (its status says which)
//!     let solution = solver
//!         .ddp(&problem, &x0, WarmStart::Zero, &Options::default())?
//!         .ensure_converged()?;
//!     println!("{solution}");
//!     let end = solver.states()[horizon];
//!     assert!((end[0] - std::f64::consts::PI).abs() < 0.05 && end[1].abs() < 0.1);
//!     assert!(solver.controls().iter().all(|u| u[0].abs() <= 3.0));
//!
//!     // 5. Receding horizon: a heavier plant than the model, one warm-started solve per step.
//!     let plant = Pendulum { m: 1.2, ..Pendulum::default() };
//!     let mut mpc = Mpc::new(horizon, Method::Ddp, Options::default())
//!         .with_initial_controls(solver.controls())?;
//!     let mut x = x0;
//!     for _ in 0..5 {
//!         let step = mpc.step(&problem, &x)?;
//!         x = plant.step(&x, &step.control);
//!     }
//!     assert!(x.iter().all(|v| v.is_finite()));
//!     Ok(())
//! }
//! ```
//!
//! With `Options { log: true, .. }` the solver records one [`crate::ddp::IterationLog`] per
//! iteration ([`crate::ddp::Solver::log`]; its `Display` is a line under
//! [`crate::ddp::IterationLog::HEADER`]): cost, expected reduction, step length,
//! regularisation, gradient, gaps, clamped controls, and whether the step used DDP's
//! second-order term (`2nd`) or the Gauss-Newton one (`1st`). The examples print it (`cargo run --release -p
//! costate-examples --example pendulum`).
//!
//! # 6. A robot from its URDF
//!
//! A manipulator is declared by its URDF inside the same module, with costs over its frames.
//! The macro reads the file at compile time (the path relative to the declaring crate's
//! `Cargo.toml`; editing the file rebuilds), and writes the state `q, v` and the torques `tau`
//! of the movable joints in tree order, the URDF's limits as constants (`EFFORT_LIMIT`, ...),
//! the forward dynamics by spatial algebra (CRBA and a straight-line `L D L'`, checked against
//! Pinocchio 4.0.0 to 1e-12) and their exact derivatives. In cost bodies, `frame_position`,
//! `frame_rotation`, `frame_velocity`, `orientation_error` (`sin(theta) a`, zero at the
//! target), `orientation_distance` (`1 - cos(theta)`), `placement_error` (the SE(3) log of the
//! frame's placement relative to a target placement, Crocoddyl's frame placement residual) and
//! `gravity_torque` read the robot, a frame by its URDF name (a name the URDF lacks is a
//! compile error listing the frames):
//!
//! ```ignore
//! #[costate::model]
//! pub mod panda {
//!     #[robot(urdf = "robots/panda.urdf", integrator = semi_implicit_euler, dt = 0.01)]
//!     pub struct Panda;
//!
//!     #[cost_inputs]
//!     pub struct Reach {
//!         #[default = [0.45, -0.3, 0.35]]
//!         pub position: [f64; 3],
//!         #[default = [0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]]
//!         pub rotation: [f64; 9],
//!     }
//!
//!     #[stage_cost]
//!     pub fn running(x: &State, u: &Control, c: &Reach) -> f64 {
//!         let p = frame_position("panda_hand_tcp", x);
//!         let g = gravity_torque(x); // the torques that hold the arm still
//!         let mut effort = 0.0;
//!         for i in 0..7 {
//!             effort += 0.5 * (u.tau[i] - g[i]).powi(2);
//!         }
//!         0.5 * ((p[0] - c.position[0]).powi(2) + (p[1] - c.position[1]).powi(2)
//!             + (p[2] - c.position[2]).powi(2))
//!             + 0.1 * orientation_distance("panda_hand_tcp", x, c.rotation)
//!             + 1e-3 * effort
//!     }
//!     // #[terminal_cost] likewise
//! }
//! ```
//!
//! The whole task, with the torques bounded by `EFFORT_LIMIT`, is the repository's
//! `examples/src/models/panda.rs`, solved by DDP in `examples/examples/panda_reach.rs` (which CI
//! runs). Robot models are large: their derivative kernels run to thousands of statements (the
//! Panda takes 8-12 s to expand), and DDP's second-order term dominates their solves (the
//! backward passes are 78% of `panda_reach`'s time).
//!
//! # 7. Without the macro
//!
//! The solvers take any implementation of the [`crate::model`](mod@crate::model) traits: a model written by hand,
//! generated elsewhere, or linear ([`crate::model::LinearDynamics`],
//! [`crate::model::QuadraticCost`]). The sizes are const generic parameters
//! (`Dynamics<NX, NU>`), so a solver's arrays are sized at compile time; the
//! [`crate::model::check`] functions above tell a hand-written derivative's wrong block and entry.
//!
//! # 8. Reading the errors
//!
//! **In a model**, every mistake is a compile error under the token that caused it, with a
//! sentence saying what is allowed instead, and all of a model's mistakes come in one build:
//!
//! ```text
//! error: integer literal where an f64 is needed: write it with a decimal point, e.g. `2.0`
//!   --> src/model.rs:18:28
//!    |
//! 18 |         State { p: x.v, v: 2 * u.f }
//!    |                            ^
//! ```
//!
//! - *Something outside the subset* (`x.p.cbrt()`, a closure, a macro, `return`, a call of a
//!   function outside the model): the message lists what is supported there; rewrite it with
//!   those (`x.p.powf(1.0 / 3.0)`), or move the helper into the model.
//! - *A declaration that does not fit its role* (a state field without a derivative, a
//!   derivative for a non-state, a non-`f64` field, a discrete model with an integrator):
//!   the span is the declaration; the message names the role's rule.
//! - *Loops and indices* must be constant: `for i in 0..N` with `const N: usize`, `a[i]`
//!   inside it. A bound read from a parameter is refused at the bound.
//! - Because the module is still emitted with its structs and consts after an error, code that
//!   uses the model adds no second wave of errors: fix the first message first.
//!
//! Every message is pinned by a test (`tests/dsl-ui/ui/` in the repository, one file per mistake).
//!
//! **From a solver**, bad input is a typed error, never a panic or a NaN: wrong sizes, NaN or
//! infinite states and controls, bounds with lower > upper, a model returning non-finite
//! values ([`crate::ddp::DdpError`], [`crate::sqp::SqpError`] and [`crate::qp::QpError`] name
//! which and where by enums, [`crate::ddp::Argument`], [`crate::ddp::Quantity`],
//! [`crate::ddp::Setting`], [`crate::qp::Field`], so a program can match on them; their
//! `Display` is the sentence). A method chosen at run time is checked against the model at run
//! time: `solver.solve(Method::Ilqr, ..)` and an [`crate::mpc::Mpc`] built with it take any
//! model that declares its derivatives ([`crate::model::MaybeSecondOrder`]: every
//! second-order model, and a first-order one that says so or is wrapped in
//! [`crate::model::FirstOrder`]), and [`crate::ddp::Method::Ddp`] on a first-order model is
//! [`crate::ddp::DdpError::SecondOrderUnavailable`] rather than a missing trait bound. A solve
//! that runs but does not
//! succeed returns its [`crate::ddp::Status`] (converged, iteration or time limit, stopped by an
//! observer, regularisation limit, a non-finite model value at a knot) with the numbers in
//! [`crate::ddp::Solution`], which prints as one line and must be used;
//! [`crate::ddp::Solution::ensure_converged`] makes anything but convergence an error for `?`.
//! To watch a solve as it runs, or stop it, pass a closure to [`crate::ddp::Solver::observe`]. The Riccati and Lyapunov solvers report structural
//! causes ([`crate::lqr::LqrError::NotStabilizable`] with the eigenvalue, ...).
//!
//! # 8. DDP or SQP
//!
//! [`crate::ddp`] (iLQR / DDP / FDDP) when the constraints are control boxes, costs or
//! moderately accurate terminal conditions ([`crate::ddp::constrained`]'s augmented
//! Lagrangian) and the start is a control sequence: every iterate is a rollout, an iteration
//! one backward and one forward sweep, and [`crate::mpc`] warm-starts it per control step.
//! [`crate::sqp`] (multiple shooting on the Riccati QP of [`crate::qp`]) when state bounds,
//! stage rows or equality terminal conditions must hold to 1e-10 without a penalty schedule,
//! or when a guessed state path is a better start than a rollout. Measured in the examples:
//! the cart-pole on a track (`cartpole_track`) converges by SQP in 9 iterations to violation
//! 2e-15; the rocket's orbit conditions as equalities (`rocket_sqp`) in 25 SQP iterations
//! to Ipopt's optimum, where the augmented Lagrangian takes 13 outer loops around 42 DDP
//! iterations (`rocket`).
//!
//! # Where next
//!
//! The examples (`examples/examples/` in the repository) solve the cart-pole swing-up, the
//! pendulum, Crocoddyl's unicycle, the 2-link arm, the rocket's orbit transfer with terminal
//! constraints ([`crate::ddp::constrained`]), MPC under pushes, and the LQR balance from the
//! model's Jacobians; each ends with a `RESULT {json}` line the tests check.
