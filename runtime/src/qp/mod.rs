//! The optimal-control QP, stage by stage, solved by a primal-dual interior-point method
//! whose Newton systems are Riccati recursions over the stages (as HPIPM does for acados):
//! `O(T (nx + nu)^3)` per iteration, where a generic sparse QP solver does not see the
//! structure.
//!
//! # The problem
//!
//! ```text
//! minimise   sum_{t<T} 0.5 x_t'Q_t x_t + u_t'S_t x_t + 0.5 u_t'R_t u_t + q_t'x_t + r_t'u_t
//!            + 0.5 x_T'Q_T x_T + q_T'x_T
//! subject to x_{t+1} = A_t x_t + B_t u_t + b_t,     x_0 = x0 (or free),
//!            x_lower <= x_t <= x_upper,   u_lower <= u_t <= u_upper,
//!            g_lower <= D_t x_t + E_t u_t <= g_upper     (at T: g_lower <= D_T x_T <= g_upper)
//! ```
//!
//! with `[Q S'; S R]` positive semidefinite per stage and infinite bounds for free sides
//! (equal bounds are equalities, such as terminal conditions). Any bound may be soft: violated
//! at a price ([`Penalty`], an exact l1 weight and a quadratic one, per row). [`OcpQp`] holds it, one
//! [`Knot`] per time step, allocated once: a caller (an SQP) writes each knot's Jacobians and
//! Hessians in place through [`OcpQp::knot_mut`] and solves again, without copying.
//!
//! # The solver
//!
//! [`Qp`] is the workspace: the iterate, the residuals and the Riccati factor, allocated
//! once. [`Qp::solve`] runs Mehrotra's predictor-corrector ([`mod@ipm`]); each iteration
//! factorises the barrier-augmented Newton matrix once by a backward Riccati recursion and
//! solves it twice ([`mod@riccati`]). Near the solution, where the barrier weights of active
//! rows reach `1e14` and more, the corrector step is refined iteratively (its residual from the
//! unfactorised data solved for again with the same factor, [`Options::refinement`]). The
//! solution stays in the workspace, where the next solve can start from it
//! ([`Start::Primal`], [`Start::PrimalDual`]). How it ended is a [`Status`]:
//! [`Status::Solved`], [`Status::PrimalInfeasible`] and [`Status::DualInfeasible`] with the
//! measured certificate, [`Status::IterationLimit`], [`Status::Stalled`] (tolerances below
//! what the arithmetic resolves: the best iterate is returned), [`Status::NotConvex`],
//! [`Status::NonFinite`]; malformed input is a [`QpError`].
//!
//! # Storage
//!
//! Both [`OcpQp`] and [`Qp`] are generic over [`crate::ddp::Storage`], like the DDP
//! solver: [`crate::ddp::Heap`] (`new(horizon)`, `std`) or [`crate::ddp::Fixed<KNOTS>`]
//! (`fixed()`, inline, no allocation: builds without `std`).
//!
//! # Example
//!
//! A double integrator driven from rest at 1 to the origin in 20 steps with `|u| <= 0.2`:
//!
//! ```
//! use costate::nalgebra::{matrix, vector};
//! use costate::qp::{InitialState, OcpQp, Options, Qp, Start, Status};
//!
//! let horizon = 20;
//! let mut problem = OcpQp::<2, 1, 0>::new(horizon);
//! problem.x0 = InitialState::Fixed(vector![1.0, 0.0]);
//! for knot in problem.knots_mut() {
//!     knot.a = matrix![1.0, 0.1; 0.0, 1.0];
//!     knot.b = matrix![0.005; 0.1];
//!     knot.lxx = matrix![1.0, 0.0; 0.0, 0.1];
//!     knot.luu = matrix![0.01];
//!     knot.u_lower = vector![-0.2];
//!     knot.u_upper = vector![0.2];
//! }
//! let mut qp = Qp::<2, 1, 0>::new(horizon);
//! let report = qp.solve(&problem, &Options::default(), Start::Cold).unwrap();
//! assert_eq!(report.status, Status::Solved);
//! assert!(qp.controls().iter().all(|u| u[0].abs() <= 0.2 + 1e-9));
//! assert!((qp.controls()[0][0] + 0.2).abs() < 1e-6); // the bound is active at first
//! ```

mod error;
pub mod ipm;
mod problem;
mod report;
pub mod riccati;
#[cfg(feature = "adp")]
#[doc(hidden)]
pub mod seeded;

pub use error::{Field, QpError};
pub use ipm::{Qp, Rows, Sides};
pub(crate) use problem::check_penalty;
pub use problem::{InitialState, Knot, OcpQp, Penalty};
pub use report::{IterationLog, Options, Report, Start, Status};
