//! The model traits: what the `#[costate::model]` macro implements and the trajectory
//! solvers consume. Hand-written implementations are first-class too; [`check`] tells
//! whether their derivatives are right.
//!
//! | trait | what | used by |
//! |---|---|---|
//! | [`Dynamics`] | discrete map `x+ = F(x, u)`, its Jacobians `fx`, `fu` | iLQR, DDP, MPC, linearisation for LQR |
//! | [`SecondOrderDynamics`] | the blocks `hxx, hux, huu` of the Hessian of `lambda' F` | DDP |
//! | [`Parameters`] | run-time parameters `p` (masses, lengths) as one vector: read, replace, name | both parametric traits below |
//! | [`ParametricDynamics`] | the Jacobian `fp = dF/dp` of a model with [`Parameters`] | system identification, sensitivities |
//! | [`ode::Ode`], [`ode::SecondOrderOde`], [`ode::ParametricOde`] | a continuous model `xdot = f(x, u)`: `f_x`, `f_u`, the Hessian of `mu' f`, `f_p`; [`ode::Discretised`] integrates it (Euler, semi-implicit Euler, RK4) into the three traits above, with sensitivities through the stages | the macro's `derivatives = stages`, hand-written continuous models |
//! | [`StageCost`], [`TerminalCost`] | `l(x, u, t)`, `lf(x)`: value, gradient, exact Hessian | every solver |
//! | [`StageResidual`], [`TerminalResidual`] | costs written as `0.5 r' W r`: `r`, its Jacobians, `W`, the Gauss-Newton Hessian | iLQR with Gauss-Newton Hessians |
//! | [`StageConstraint`], [`TerminalConstraint`] | `c(x, u, t)`, `c_T(x)`: rows `= 0` or `<= 0` ([`ConstraintKind`]), Jacobians | the augmented Lagrangian of [`crate::ddp`] |
//! | [`PerKnot`] | a slice of costs or constraints, one per knot (a reference trajectory), as one; the window MPC slides | every solver, [`crate::mpc`] tracking |
//!
//! Built-in implementations: [`LinearDynamics`] (`x+ = A x + B u + c`), [`QuadraticCost`] and
//! [`QuadraticTerminalCost`] (tracking costs).
//!
//! # Conventions
//! - Sizes are const generic parameters (`NX` states, `NU` controls, `NP` parameters, `NR`
//!   residuals), so a solver generic over a model sizes its per-knot arrays by them; all
//!   vectors and matrices are nalgebra's fixed-size [`SVector`](nalgebra::SVector) and
//!   [`SMatrix`](nalgebra::SMatrix) on the stack.
//! - Derivatives are written into `&mut` outputs (every entry, so a solver can reuse its
//!   workspace without clearing it), and values are returned. Symmetric blocks are written in
//!   full; mixed blocks are `d2/du dx`, of shape `NU x NX`.
//! - The derivatives are those of the discrete map the solver uses. A continuous model
//!   discretised by RK4 is differentiated through the RK4 step, not approximated by
//!   `I + dt * df/dx`.
//! - A cost owns its run-time inputs (targets, weights, references) and is given the knot
//!   index `t`.
//! - Implementations do not allocate or panic. A model that cannot be evaluated at a point
//!   returns non-finite values, which solvers report as a typed error.
//!
//! # A hand-written model
//!
//! A pendulum `theta'' = -(g / l) sin(theta) + u`, discretised by explicit Euler with
//! `dt = 0.05`, its derivatives written by hand and checked:
//!
//! ```
//! use costate::model::{check, Dynamics, SecondOrderDynamics};
//! use nalgebra::{SMatrix, SVector, vector};
//!
//! struct Pendulum { g_over_l: f64, dt: f64 }
//!
//! impl Dynamics<2, 1> for Pendulum {
//!     const STATE_NAMES: [&'static str; 2] = ["theta", "omega"];
//!     const CONTROL_NAMES: [&'static str; 1] = ["torque"];
//!
//!     fn step(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
//!         vector![x[0] + self.dt * x[1], x[1] + self.dt * (-self.g_over_l * x[0].sin() + u[0])]
//!     }
//!
//!     fn linearize(
//!         &self,
//!         x: &SVector<f64, 2>,
//!         u: &SVector<f64, 1>,
//!         fx: &mut SMatrix<f64, 2, 2>,
//!         fu: &mut SMatrix<f64, 2, 1>,
//!     ) -> SVector<f64, 2> {
//!         *fx = SMatrix::<f64, 2, 2>::new(1.0, self.dt, -self.dt * self.g_over_l * x[0].cos(), 1.0);
//!         *fu = SMatrix::<f64, 2, 1>::new(0.0, self.dt);
//!         self.step(x, u)
//!     }
//! }
//!
//! impl SecondOrderDynamics<2, 1> for Pendulum {
//!     fn lambda_hessian(
//!         &self,
//!         x: &SVector<f64, 2>,
//!         _u: &SVector<f64, 1>,
//!         lambda: &SVector<f64, 2>,
//!         hxx: &mut SMatrix<f64, 2, 2>,
//!         hux: &mut SMatrix<f64, 1, 2>,
//!         huu: &mut SMatrix<f64, 1, 1>,
//!     ) {
//!         *hxx = SMatrix::<f64, 2, 2>::new(
//!             lambda[1] * self.dt * self.g_over_l * x[0].sin(), 0.0,
//!             0.0, 0.0,
//!         );
//!         hux.fill(0.0);
//!         huu.fill(0.0);
//!     }
//! }
//!
//! let p = Pendulum { g_over_l: 9.81, dt: 0.05 };
//! let (x, u, lambda) = (vector![0.4, -1.2], vector![0.7], vector![1.5, -2.0]);
//! let opts = check::FdOptions::default();
//! check::dynamics(&p, &x, &u, &opts).unwrap().ensure(1e-6).unwrap();
//! check::second_order(&p, &x, &u, &lambda, &opts).unwrap().ensure(1e-6).unwrap();
//! ```

mod capability;
pub mod check;
mod constraint;
mod cost;
mod dynamics;
pub mod kernels;
pub mod ode;
mod parameters;
mod per_knot;
mod products;

pub use capability::{FirstOrder, MaybeSecondOrder, NoSecondOrder};
pub use constraint::{ConstraintKind, StageConstraint, TerminalConstraint, Unconstrained};
pub use cost::{
    QuadraticCost, QuadraticTerminalCost, StageCost, StageDerivatives, StageResidual, TerminalCost,
    TerminalDerivatives, TerminalResidual,
};
pub use dynamics::{Dynamics, LinearDynamics, ParametricDynamics, SecondOrderDynamics};
pub use parameters::Parameters;
pub use per_knot::{PerKnot, PerKnotError};
