//! The `#[costate::model]` procedural macro: a model declared as ordinary Rust in an inline
//! module becomes, at compile time, a struct implementing the `costate::model` traits with
//! exact first and second derivatives.
//!
//! Use it through the runtime crate, as `#[costate::model]`; the guide to the grammar is on
//! [`macro@model`]. The pipeline is one module per phase: `parse` (the module into a model,
//! with the declaration checks), `build` (the interpreter of bodies into a
//! [`costate_codegen::Graph`]), `expand` (differentiation and emission); errors are collected
//! in `errors` and reported together, each at its token.

mod affine;
mod build;
mod errors;
mod expand;
mod kernel;
mod lagrangian;
mod parse;
mod robot;
mod urdf;

#[cfg(test)]
mod fuzz;
#[cfg(test)]
mod tests;

/// Declares a model: dynamics and costs written as Rust, with exact derivatives generated
/// at compile time.
///
/// # Grammar
///
/// The attribute goes on an inline module (valid Rust, so rustfmt and rust-analyzer work on
/// it). Its one option, `#[costate::model(crate = ctl)]`, names the runtime crate where the
/// dependency is renamed (`ctl = { package = "costate", .. }`): the emitted code then names
/// that path instead of `::costate`. The module holds:
///
/// - `#[state] pub struct State { pub p: f64, pub q: [f64; 2], .. }`: the state, of `f64`
///   fields and fixed-size `[f64; N]` arrays (entries in declaration order, arrays
///   flattened). `#[control]` declares the control the same way.
/// - `#[params] pub struct Params { #[default = 1.0] pub m: f64, .. }` (a default is an f64
///   constant expression, as for consts, or one naming a const in scope): **run-time**
///   parameters of the dynamics. This struct *is* the model: it implements the traits, its
///   fields are `pub` and its `Default` uses the declared defaults (0.0 where none is
///   given), so a mass can change without recompiling. The model type is always reachable
///   as `Model`: with `#[params]` it is `pub type Model = Params;`, without them a unit
///   `struct Model`, so adding parameters renames nothing.
/// - `const G: f64 = 9.81;`: **compile-time** constants, folded into the expressions (an f64
///   constant expression: float literals, earlier f64 consts, `std::f64::consts::*`, `N as
///   f64` of a usize const, `+ - * /`, e.g. `const W: f64 = 2.0 * std::f64::consts::PI;`);
///   `const N: usize = 3;` gives array lengths and loop bounds.
/// - `#[dynamics(continuous, integrator = rk4, dt = 0.05)] fn f(x: &State, u: &Control, p:
///   &Params) -> State`: the state derivative, discretised by `rk4`, `euler` or
///   `semi_implicit_euler` (the state is positions then velocities; the velocities step
///   first, then the positions with the new velocities; in stage mode, where the first half
///   of the returned state is the velocities themselves, one evaluation of the ODE's
///   kernels per step, not two). `#[dynamics(discrete)]` declares
///   the step itself (`#[dynamics(discrete, dt = 0.1)]` states its sampling period). `p` may
///   be left out. Continuous dynamics take `derivatives = unrolled` or `derivatives = stages`
///   (see [Derivatives of continuous dynamics](#derivatives-of-continuous-dynamics));
///   without it the macro chooses by the size of the ODE. `dt` is emitted as `pub const DT:
///   f64`, which bodies may read; it is an f64 constant expression as for consts, or one
///   naming a const the macro cannot see (`dt = super::STEP`): the compiler then evaluates
///   it, the emitted `const _: () = assert!(DT > 0.0 ..)` refuses a step that is not
///   positive, and the derivatives go through the run-time integrator (`derivatives =
///   stages`; `unrolled` folds `dt` into the expressions and needs its value). A step the
///   macro can evaluate and that is not positive is a compile error on it.
/// - Mechanical systems by their Lagrangian, instead of a state derivative:
///   `#[kinetic_energy] fn t(x: &State, p: &Params) -> f64` (`T(q, qd)`), `#[potential_energy]
///   fn v(x: &State, p: &Params) -> f64` (`V(q)`) and, as the dynamics fn, the generalised
///   forces (actuation, damping): `#[dynamics(lagrangian, integrator = rk4, dt = 0.01)] fn
///   forces(x: &State, u: &Control, p: &Params) -> [f64; N]` (`p` may be left out of each).
///   The state is the positions `q`, its first half, then the velocities `qd`, its second
///   half, field by field the same shapes (`q: [f64; N], qd: [f64; N]`, or `p, theta, v,
///   omega`): `x.qd[i]` is the rate of `x.q[i]`. The macro derives Lagrange's equations
///   `d/dt dT/dqd - dT/dq + dV/dq = Q`: the mass matrix `M(q) = d^2 T / dqd^2`, the Coriolis
///   and centrifugal terms `(d^2 T / dqd dq) qd - dT/dq`, gravity `dV/dq`, and `qdd = M^-1 (Q
///   - ..)` by a straight-line `L D L'` (no pivoting: `M` must be positive definite, as a
///   physical `T`'s is); `(qd, qdd)` is then stepped and differentiated as a continuous
///   body's would be. It checks that `V` reads no velocity, that `T` is quadratic in the
///   velocities (`M` free of them) and that no velocity lacks inertia, and emits the derived
///   state derivative as `rate(x, u, p)`, which the plain `step` integrates, and on the model
///   type `mass_matrix(&q)` (`M(q)`, kernel `mass_matrix`: a Cholesky factorisation of it is
///   the run-time definiteness check) and `inverse_dynamics(&x, &qdd)` (the generalised forces
///   `M(q) qdd + (d^2 T / dqd dq) qd - dT/dq + dV/dq` that give the accelerations `qdd`,
///   kernel `inverse_dynamics`). That reference is
///   then the macro's own evaluation, so check such a model against a closed form or a
///   conservation law (`tests/tests/dsl_models.rs` does both).
/// - A **robot from its URDF**, instead of the state, control, parameters and dynamics:
///   `#[robot(urdf = "robots/ur5.urdf", integrator = rk4, dt = 0.01)] pub struct Ur5;` (see
///   [A robot from its URDF](#a-robot-from-its-urdf)).
/// - `#[stage_cost] fn l(x: &State, u: &Control, c: &Inputs) -> f64` and `#[terminal_cost]
///   fn lf(x: &State, c: &Inputs) -> f64`, where `Inputs` is a `#[cost_inputs]` struct (a
///   target, weights; fields with `#[default = ..]`) or left out. Each cost is implemented
///   on a type named after its fn (`fn running_cost` -> `RunningCost`), whatever its
///   inputs: a unit struct without them, else `RunningCost { pub inputs: Inputs }` (and
///   `RunningCost::new(inputs)`); both are `Default`, so adding `#[cost_inputs]` renames
///   nothing, and one inputs struct may serve several costs. A body does not read the knot
///   index `t`: a reference trajectory is one cost value per knot, made one cost by
///   `costate::model::PerKnot` (knot `t` reads entry `start + t`; `PerKnot::window(&refs, k,
///   horizon)` is MPC step `k`'s, a typed error when `refs` is too short for the horizon).
/// - Costs by their **residual**, for Gauss-Newton: `#[stage_residual(weights = [1.0, 0.1])]
///   fn r(x: &State, u: &Control, c: &Inputs) -> [f64; N]` and `#[terminal_residual(weights
///   = w)] fn rf(x: &State, c: &Inputs) -> [f64; N]` (inputs optional). The cost is `0.5 r' W
///   r` with `W` diagonal: `weights = [..]` gives its `N` entries (float literals or f64
///   consts, not negative), `weights = w` names a `[f64; N]` field of the inputs (run-time
///   weights). The type (named after the fn, as for any cost) implements `StageCost` / `TerminalCost` with
///   the exact Hessian of `0.5 r' W r` and `StageResidual` / `TerminalResidual` (`r`, its
///   Jacobians, `W`), which `costate::ddp::GaussNewton` turns into the Gauss-Newton cost.
/// - Constraints, for the augmented Lagrangian of `costate::ddp` (and any solver of the
///   `costate::model` constraint traits): `#[stage_constraint(le)] fn limits(x: &State, u:
///   &Control, c: &Inputs) -> [f64; N]` and `#[terminal_constraint(eq)] fn end(x: &State, c:
///   &Inputs) -> [f64; N]` (the inputs argument optional, as for the costs). The body ends
///   with the `N` rows `[c0, c1, ..]`; the attribute says what they ask: `eq` (every row `c_i
///   = 0`), `le` (every row `c_i <= 0`) or `kinds = [eq, le, ..]` (one per row, in order). A
///   bound `lo <= g <= hi` is two `le` rows, `lo - g` and `g - hi`. The type that implements
///   `StageConstraint<NX, NU, N>` / `TerminalConstraint<NX, N>` (with the exact Jacobians)
///   is named after the fn as a cost's is (`fn circular_orbit` -> `CircularOrbit`, with an
///   `inputs` field where it reads some). A row that depends
///   on neither the state nor the control (a stage row) or not on the state (a terminal row)
///   is a compile error on it: no solver could change it. (The kinds go in the attribute so
///   that the body stays the plain `[f64; N]` fn the macro keeps as the reference.)
/// - Instead of `#[dynamics]`, a **control-affine** system `xdot = f(x) + g(x) u` for
///   `costate::hjb`: `#[drift] fn f(x: &State, p: &Params) -> State`, `#[input_gain] fn g(x:
///   &State, p: &Params) -> [[f64; NU]; NX]` (row `i` holds the gains of `xdot_i` on each
///   control) and `#[state_cost] fn q(x: &State, p: &Params) -> f64` (`Q(x)`), all three
///   functions of the state alone (`p` may be left out). The model type then implements
///   `hjb::ControlAffine` and `hjb::ControlAffineJacobians` (`df/dx`, `dg_j/dx`). Given the
///   options of continuous dynamics, `#[drift(integrator = rk4, dt = 0.05)]` (also
///   `derivatives = ..`), the same model is the continuous dynamics `xdot = f(x) + g(x) u` as
///   well: stepped, differentiated and implemented for the trajectory solvers as a
///   `#[dynamics(continuous, ..)]` body is, with its costs and constraints and a plain `rate(x,
///   u, p)` that its plain `step` integrates.
/// - `#[basis] fn phi(x: &State) -> [f64; K]`: a value-function basis for `V(x) = W' phi(x)`,
///   in any model; a unit struct named after it (`fn monomials` -> `Monomials`) implements
///   `hjb::basis::Basis` with the exact gradients.
/// - helper fns, called from the bodies (inlined), and `use` items.
///
/// Bodies are a subset of Rust that also compiles as plain f64 code (the macro keeps the
/// user's functions as the reference implementation): `let` (also `let mut`, tuples,
/// type annotations), `+ - * /`, unary `-`, compound assignment to `let mut` locals and their
/// elements, float literals, `usize` integers for indices and loop bounds (`i as f64`
/// converts), the f64 methods `sin cos tan tanh sinh cosh asin acos atan exp ln log10 log2
/// sqrt abs recip sin_cos powi powf atan2 min max hypot mul_add`, `std::f64::consts::*`,
/// field access, arrays `[a, b]`, `[0.0; N]` and constant indices, struct literals naming
/// every field, calls of the model's fns (no recursion), `if`/`else` on one comparison (a
/// select; both branches are built; a comparison of integers is decided at compile time),
/// and `for i in A..B` with constant bounds (unrolled).
///
/// # What it emits
///
/// The module with the user's items (structs gain `Debug, Clone, Copy, PartialEq`, state and
/// control `Default`), `NX`, `NU`, `NP`, `DT` (where the model states a step), `Model`, a
/// type per cost, residual and constraint named after its fn, per struct `LEN`, `NAMES`, `to_array`,
/// `from_array` (and nalgebra `to_vector`, `from_vector`), the plain discrete `step(x, u,
/// p)` (and, for a Lagrangian model, its state derivative `rate(x, u, p)`), a `kernels` module of straight-line functions, and implementations of
/// `costate::model::{Dynamics, SecondOrderDynamics, ParametricDynamics, Parameters,
/// StageCost, TerminalCost}` (the parametric two where the model has `#[params]`, the last two
/// for each cost) and `{StageConstraint, TerminalConstraint}`
/// (for each constraint: kernels `{name}_value` and `{name}_jacobians`) and
/// `{StageResidual, TerminalResidual}` (for each residual cost: kernels `{name}_residual`
/// and `{name}_residual_jacobians`) that call them. A control-affine model gets
/// kernels `drift`, `drift_jacobian`, `input_gain`, `input_gain_jacobian`, `state_cost` and
/// each basis `basis_{name}` instead, and the `hjb` implementations; `hjb` needs the
/// runtime's `std`, so without it those implementations are left out (the kernels stay).
///
/// Each kernel writes the nalgebra matrices the trait methods are handed (symmetric blocks:
/// the lower triangle computed once, stored in both triangles), and `kernels::{NAME}_OPS` is
/// its operation count. Continuous dynamics are interpreted once and applied at each
/// integrator stage by substitution. Every kernel comes twice: `{name}_fused` with fused
/// multiply-adds, the fast variant where the hardware has FMA, and `{name}_plain`, bit for bit
/// what the engine's interpreter computes; `{name}` runs one of them as
/// `costate::model::kernels` decides: a default x86-64 build runs the fused one compiled for
/// AVX2 + FMA where the CPU has them (chosen once per process), `-C target-cpu=native` inlines
/// it, and `COSTATE_PLAIN_KERNELS=1` forces the plain one. A kernel large enough to be split
/// into parts (over `costate_codegen::DEFAULT_MAX_STATEMENTS` statements) keeps one variant
/// per build, chosen by the target's features. Both call `f64`'s methods (`mul_add`, `sin`,
/// ..), or libm's functions when the runtime's `std` feature is off (for `no_std` targets).
/// Nothing needs configuring.
///
/// # Derivatives of continuous dynamics
///
/// Both ways give the exact derivatives of the same discrete step (tested equal to 1e-12 on
/// the cart-pole, the 2-link arm and the chain):
///
/// - `derivatives = unrolled`: the integrator's step is built from the ODE applied at each
///   stage, and the step itself is differentiated (kernels `step`, `linearize`,
///   `lambda_hessian`, `parameter_jacobian`). Subexpressions are shared across stages, so it
///   is the fastest per call for small models, but the generated code and the expansion grow
///   with the ODE composed with itself four times (RK4).
/// - `derivatives = stages`: only the ODE's kernels are generated (`rate`, `rate_jacobians`,
///   `rate_lambda_hessian`, `rate_parameter_jacobian`; the model implements
///   `costate::model::ode::{Ode, SecondOrderOde, ParametricOde}` and, once for both
///   families, `costate::model::Parameters`), and the dynamics traits
///   call the runtime integrator, which propagates forward sensitivities through the stages
///   and, for the second order, the stages' adjoints (`costate::model::ode` has the method).
///   The generated code is that of one ODE evaluation and its derivatives.
///
/// **The default rule**: stage mode when the ODE (the `rate` kernel) takes more than 45
/// operations, unrolled otherwise. Measured (`model-dsl/src/tests.rs`'s
/// `derivatives_modes`, `tests/benches/derivative_modes.rs`; release-built macro, on a loaded
/// 2-core machine):
///
/// | model (ODE ops) | expansion unrolled / stages | `linearize` ns unrolled / stages | `lambda_hessian` ns unrolled / stages |
/// |---|---|---|---|
/// | cart-pole (26) | 0.44 / 0.10 s | 100 / 271 | 163 / 513 |
/// | 2-link arm, closed form (33) | 0.59 / 0.08 s | 187 / 329 | 370 / 678 |
/// | 2-link chain (57) | 1.17 / 0.09 s | 236 / 371 | 1,478 / 1,255 |
/// | 3-link chain (130) | 4.68 / 0.42 s | 998 / 1,271 | 6,287 / 2,303 |
/// | 7-link chain (862) | not run (~4x per link) / 4.6 s | | |
///
/// The small models are 1.8-3.1x faster per call unrolled, and expand in well under a second
/// either way. From the 2-link chain written by its mass matrix on, stage mode's
/// `lambda_hessian` (what DDP calls per knot) is faster (1.2x at 2 links, 2.7x at 3), its
/// `linearize` at most 1.6x slower, and its expansion 10x shorter, while the unrolled
/// expansion grows about 4x per link. (Expansion times of one run with the macro optimised;
/// `cargo build` compiles proc macros without optimisation by default, which multiplies
/// them. Bench medians of one criterion run on a loaded machine.) With stage mode the 7-link
/// chain with its second-order terms builds (`cargo build --release` of a crate holding it,
/// after an edit) in 11 s of CPU. The cart-pole (26), the closed-form arm (33) and the
/// rocket stay unrolled, so their op counts and snapshots are unchanged. Override the rule
/// either way with `derivatives = ..`.
///
/// # A robot from its URDF
///
/// ```ignore
/// #[costate::model]
/// pub mod ur5 {
///     /// The arm; its run-time parameters are gravity.
///     #[robot(urdf = "robots/ur5.urdf", integrator = rk4, dt = 0.01)]
///     pub struct Ur5;
///     #[terminal_cost]
///     pub fn reach(x: &State) -> f64 {
///         let p = frame_position("ee_link", x);
///         0.5 * ((p[0] - 0.4).powi(2) + (p[1] - 0.2).powi(2) + (p[2] - 0.5).powi(2))
///     }
/// }
/// ```
///
/// The attribute goes on a unit struct, which becomes the model (its `#[params]`: `gravity:
/// [f64; 3]`, default `[0.0, 0.0, -9.81]`). The path is relative to the declaring crate's
/// `CARGO_MANIFEST_DIR`, the file is read at expansion time and `include_bytes!`d, so cargo
/// rebuilds when it changes. `payload = "tool0"` adds a payload at that frame: the params
/// gain `payload_mass: f64` (kg, default 0: no payload) and `payload_com: [f64; 3]` (its
/// centre of mass in the frame's coordinates, m, default 0), after `gravity` and in that
/// order, and the dynamics carry a point mass there, added to the inertia of the body the
/// frame is fixed to, so a model can be run with the load it holds and `ParametricDynamics`'
/// Jacobian covers its mass and centre. A name that is not a frame of the URDF is a compile
/// error on it listing the frames; a frame on the fixed base (which would change nothing) is
/// an error too; a robot without `payload` expands exactly as before. Why this spelling:
/// which frame carries the load is structure, known when the model is written (as the URDF
/// is), while what it weighs and where it sits are values that change at run time (as
/// gravity does), so the frame is an option of `#[robot]` and the mass and centre are fields
/// of the one params struct beside `gravity`, flat `f64`s and arrays as every params field
/// is. `gravity_torque(x)` in a cost body is the robot's without payload (a cost does not
/// read the params). The other options are those of `#[dynamics(continuous, ..)]`
/// (`integrator`, `dt`, `derivatives`); stage mode is what the default rule gives any arm
/// (its ODE takes thousands of operations). The macro writes, from the movable joints
/// (revolute, continuous, prismatic; fixed joints merged) in tree order:
/// `#[state] struct State { q: [f64; N], v: [f64; N] }`, `#[control] struct Control { tau:
/// [f64; N] }`, the constants `JOINTS` (names), `POSITION_LOWER`, `POSITION_UPPER`,
/// `VELOCITY_LIMIT`, `EFFORT_LIMIT` (`[f64; N]`, infinite where the URDF gives no bound),
/// `FRAMES`, and `fn joint_forces(x, u) -> [f64; N]`, the generalised forces: `tau` less each
/// joint's `<dynamics>` viscous damping `damping v` and Coulomb friction smoothed as
/// `friction tanh(v / 0.01)` (a sign would have no derivative at rest). The accelerations are
/// `qdd = M(q)^-1 (joint_forces - C(q, v) v - g(q))` by CRBA + `L D L'` over the URDF's
/// constants, which needs fewer operations than the ABA for the accelerations and their
/// lambda-Hessian on the arms measured (`costate_codegen::rigid`'s `aba.rs`); the model gets
/// the plain `rate(x, u, p)` its `step` integrates, as a Lagrangian one does.
///
/// Why this spelling: a robot *is* its state, control, parameters and dynamics, so one item
/// declares them all and the rest of the grammar (costs, `#[cost_inputs]`, helpers,
/// `derivatives = ..`) applies unchanged to what it writes; putting it on the parameters
/// struct names the model type as every other form does (`Ur5: Dynamics<12, 6>`). An
/// attribute on the module (`#[costate::model(robot = ..)]`) would set the robot apart from
/// the items it generates, and a `#[dynamics(robot, ..)]` fn would make the user declare the
/// state and control that the URDF already fixes.
///
/// In bodies, `frame_position("ee_link", x)` is the frame's origin in the world (`[f64; 3]`)
/// at the state's positions, with exact derivatives; a name that is not a frame of the URDF
/// is a compile error on it, listing the frames. In the plain code the macro keeps, the call
/// becomes `frame_position(Frame(k), x)`, the emitted fn over a `Frame` (an index that is
/// always valid; `Frame::named` looks one up at run time). The other calls a robot's bodies
/// may make, each an emitted fn of the same name too:
/// - `frame_rotation("f", x) -> [[f64; 3]; 3]`: the frame's rotation in the world, by rows (its
///   axes are the columns; Pinocchio's `oMf.rotation`).
/// - `frame_velocity("f", x) -> [f64; 6]`: the frame's velocity in world-aligned axes at its
///   origin, linear then angular (Pinocchio's `LOCAL_WORLD_ALIGNED`): the origin's velocity
///   in the world and the angular velocity in the world.
/// - `orientation_error("f", x, target) -> [f64; 3]` and `orientation_distance("f", x, target)
///   -> f64`, for `target` a rotation as `[[f64; 3]; 3]` by rows or its 9 entries row by row
///   (a `[f64; 9]` field of `#[cost_inputs]`): with `E = target' R` the rotation by `theta`
///   about `a`, the error is the vee of `E`'s skew part, `sin(theta) a` (the SO(3) log
///   `theta a` to first order: a residual for tracking near the target), and the distance
///   `1 - cos(theta)` (zero only at the target, `theta^2 / 2` near it). Both are smooth with
///   exact derivatives everywhere, unlike the log at the target and at `pi`; at `theta = pi`
///   the error vanishes again, so `|e|^2` has a false minimum at the opposite orientation,
///   while the distance has its maximum there: weigh far orientations by the distance.
/// - `placement_error("f", x, rotation, position) -> [f64; 6]`, for a target placement
///   (`rotation` as above, `position` a `[f64; 3]`): Pinocchio's `log6(M*^-1 M)` of the frame's
///   placement `M` relative to the target `M*`, the linear part `V(w)^-1 d` first and then the
///   angular part `w = theta a` (the SO(3) log of `target' R`); `0.5 |e|^2` of it is Crocoddyl's
///   frame placement cost. Exact in value and derivatives from the target itself (a Taylor
///   branch within about 1e-2 rad, where the closed forms are 0/0) to near `pi` (the axis
///   from the rotation's symmetric part within about 1e-2 of `pi`); at `theta = pi` exactly
///   the log has two values and no derivative (`costate_codegen::rigid::placement_error`).
///   The plain twin `placement_log(rotation, translation)` is the log of a placement.
/// - `gravity_torque(x) -> [f64; N]`: the torques that hold the positions against the default
///   gravity `[0.0, 0.0, -9.81]` (RNEA at `v = a = 0`), a control reference (`u.tau[i] -
///   g[i]`). A cost does not read the dynamics' parameters, so a model run under another
///   gravity should not use it.
///
/// # Example
///
/// ```ignore
/// #[costate::model]
/// pub mod unicycle {
///     #[state]
///     pub struct State { pub x: f64, pub y: f64, pub th: f64 }
///     #[control]
///     pub struct Control { pub v: f64, pub w: f64 }
///     #[cost_inputs]
///     pub struct Weights { #[default = 10.0] pub state: f64, #[default = 1.0] pub control: f64 }
///
///     #[dynamics(discrete, dt = 0.1)]
///     pub fn next(s: &State, u: &Control) -> State {
///         let (sin, cos) = s.th.sin_cos();
///         State { x: s.x + DT * u.v * cos, y: s.y + DT * u.v * sin, th: s.th + DT * u.w }
///     }
///     #[stage_cost]
///     pub fn running(s: &State, u: &Control, w: &Weights) -> f64 {
///         0.5 * w.state.powi(2) * (s.x.powi(2) + s.y.powi(2) + s.th.powi(2))
///             + 0.5 * w.control.powi(2) * (u.v.powi(2) + u.w.powi(2))
///     }
/// }
/// // unicycle::Model: Dynamics<3, 2> + SecondOrderDynamics<3, 2>;
/// // unicycle::Running { inputs: Weights }: StageCost<3, 2>; unicycle::step(&x, &u) is the
/// // plain f64 step.
/// ```
///
/// A damped pendulum by its Lagrangian (`theta = 0` hanging down):
///
/// ```ignore
/// #[costate::model]
/// pub mod pendulum {
///     #[state]
///     pub struct State { pub theta: f64, pub omega: f64 }
///     #[control]
///     pub struct Control { pub tau: f64 }
///     #[params]
///     pub struct Pendulum { #[default = 1.0] pub m: f64, #[default = 1.0] pub l: f64, #[default = 0.1] pub b: f64 }
///
///     #[kinetic_energy]
///     pub fn kinetic(x: &State, p: &Pendulum) -> f64 { 0.5 * p.m * (p.l * x.omega).powi(2) }
///     #[potential_energy]
///     pub fn potential(x: &State, p: &Pendulum) -> f64 { -p.m * 9.81 * p.l * x.theta.cos() }
///     #[dynamics(lagrangian, integrator = semi_implicit_euler, dt = 0.02)]
///     pub fn forces(x: &State, u: &Control, p: &Pendulum) -> [f64; 1] { [u.tau - p.b * x.omega] }
/// }
/// // pendulum::rate(&x, &u, &p) is the derived (omega, (tau - b omega - m g l sin theta) / (m l^2)).
/// ```
///
/// # Errors
///
/// Every mistake is a compile error at its token with a sentence saying what is allowed
/// instead (for example ``integer literal where an f64 is needed: write it with a decimal
/// point, e.g. `2.0` `` under the `2` of `2 * u.f`); all errors of a model are reported
/// together, and the module is still emitted with its structs and consts, so code using them
/// adds no second wave of errors. `tests/dsl-ui/ui/` in the repository pins every message.
#[proc_macro_attribute]
pub fn model(
    attr: proc_macro::TokenStream,
    item: proc_macro::TokenStream,
) -> proc_macro::TokenStream {
    expand::expand(attr.into(), item.into()).into()
}
