//! The names most programs need, in one import: `use costate::prelude::*;`.
//!
//! The model traits (so their methods are in scope), the built-in models and costs, the
//! trajectory solvers (iLQR / DDP, the augmented Lagrangian for constraints) and their problem
//! description, the MPC controller, the fixed-size matrix types, and the `#[costate::model]`
//! attribute.
//!
//! ```
//! use costate::prelude::*;
//!
//! let plant = LinearDynamics::new(SMatrix::<f64, 1, 1>::new(1.0), SMatrix::<f64, 1, 1>::new(1.0));
//! let x: SVector<f64, 1> = plant.step(&SVector::from([1.0]), &SVector::from([-0.5]));
//! assert_eq!(x[0], 0.5);
//! ```

pub use crate::ddp::AlSolver;
pub use crate::ddp::{Fixed, Method, Options, Problem, Solver, Status, WarmStart};
pub use crate::model;
pub use crate::model::{
    ConstraintKind, Dynamics, LinearDynamics, Parameters, ParametricDynamics, QuadraticCost,
    QuadraticTerminalCost, SecondOrderDynamics, StageConstraint, StageCost, StageResidual,
    TerminalConstraint, TerminalCost, TerminalResidual,
};
pub use crate::mpc::Mpc;
pub use nalgebra::{SMatrix, SVector};
