//! The LQR and Riccati family: finite-horizon time-varying LQR, DARE and CARE with their gains,
//! zero-order-hold discretisation, the Kalman filter and LQG.
//!
//! Every item below is also at the module level (`costate::lqr::{dare, dlqr, care, lqr,
//! FiniteHorizonLqr, ...}`).
//!
//! | item | what | size |
//! |---|---|---|
//! | [`finite::FiniteHorizonLqr`] | finite-horizon LQR, affine dynamics, cross terms (seed 001) | fixed (nalgebra `SMatrix`) |
//! | [`finite_dense::DenseFiniteHorizonLqr`] | the same on faer | run-time (faer `Mat`) |
//! | [`riccati::dare`], [`riccati::care`] | discrete / continuous algebraic Riccati equations and their gains (`u = K x`) | any [`MatrixInput`] in, faer out |
//! | [`riccati::dlqr`], [`riccati::lqr`] | the LQR designs in MATLAB's, python-control's and Drake's convention, **`u = -K x`** ([`riccati::LqrGain::k_matlab`]) | any [`MatrixInput`] in, faer out |
//! | [`fixed::dare`], [`fixed::dlqr`], [`fixed::care`], [`fixed::lqr`] | the same four on the DSL's fixed-size Jacobians, the same numbers | nalgebra `SMatrix` in, `SMatrix` out |
//! | [`riccati::dare_generalized`], [`riccati::care_generalized`] | the same with cross weight `S` and descriptor `E` (SciPy's `s`, `e`) | any [`MatrixInput`] in (`S`, `E` as faer views), faer out |
//! | [`lyapunov::lyapunov`], [`lyapunov::stein`], [`lyapunov::sylvester`] | continuous / discrete Lyapunov and Sylvester equations (Bartels–Stewart, Smith doubling), residuals | any [`MatrixInput`] in, nalgebra out |
//! | [`expm::expm`], [`expm::zoh`] | matrix exponential (Padé 13, scaling and squaring), ZOH discretisation | any [`MatrixInput`] in, faer out |
//! | [`kalman::KalmanFilter`], [`kalman::steady_state_kalman`] | Kalman filter, steady-state gain by the dual DARE | nalgebra / faer |
//! | [`kalman::Lqg`] | LQR gain on the Kalman estimate, with set-point tracking | nalgebra |
//!
//! Matrices: every dense solver takes [`MatrixInput`], a nalgebra matrix (`DMatrix`, `SMatrix`,
//! so the DSL's Jacobians go in as they are) or a faer one, read in place; results are faer
//! `Mat`s, the layout the solvers compute in, and [`ToNalgebra`] converts one in a call
//! ([`matrix`] says why). For fixed sizes, [`fixed`] returns `SMatrix`es directly.
//!
//! Conventions: one sign, `u = K x` (the gain carries its minus sign; seed 001's form, and that
//! of [`crate::ddp`], [`crate::mpc`] and [`finite`]): every field named `k` means it. The
//! designs named after MATLAB's, python-control's and Drake's functions, [`riccati::lqr`] and
//! [`riccati::dlqr`] (and their [`fixed`] twins), return those tools' matrix, whose law is
//! `u = -K x`, in a field named for it, [`LqrGain::k_matlab`], so code ported from them keeps
//! its numbers and cannot mistake them for costate's `K`. Both gain types apply their law with
//! `control(&x)` ([`RiccatiSolution::control`], [`LqrGain::control`]), the one way to get `u`
//! without handling a sign. Matrices are `f64`.
//!
//! ```
//! use costate::lqr::{ToNalgebra, dare};
//! use nalgebra::{DMatrix, dmatrix};
//! // the double integrator sampled at 0.1 s
//! let a = dmatrix![1.0, 0.1; 0.0, 1.0];
//! let b = dmatrix![0.005; 0.1];
//! let s = dare(&a, &b, DMatrix::<f64>::identity(2, 2), dmatrix![0.1])?;
//! assert!(s.residual < 1e-12);
//! let k = s.k.to_nalgebra(); // u = K x
//! let closed = &a + &b * &k;
//! assert!(closed.complex_eigenvalues().iter().all(|l| l.norm() < 1.0));
//! # Ok::<(), costate::lqr::LqrError>(())
//! ```
//!
//! Measured against SciPy and python-control (times per size, the goals, the finite-horizon
//! pass): `docs/lqr.md`.
//!
//! Errors are [`LqrError`] values: dimension mismatch, non-finite input, `R` not positive
//! definite, `Q` not positive semidefinite (when that is why a solve failed), not stabilizable,
//! not detectable, a singular matrix or equation, no convergence.
//! The argument variants are the crate's shared vocabulary: [`crate::adp`] and [`crate::hjb`]
//! report wrong shapes and non-finite data with the same values (inside `AdpError::Lqr`). No solver
//! panics on bad numbers or returns a NaN.

mod dense;
mod error;
mod lu;

pub mod expm;
pub mod finite;
pub mod finite_dense;
pub mod fixed;
pub mod kalman;
pub mod lyapunov;
pub mod matrix;

pub mod riccati;
mod schur;

pub use error::{Equation, LqrError, Operand};
pub use expm::{expm, zoh};
pub use finite::{FiniteHorizonLqr, Stage, Terminal};
pub use finite_dense::{DenseFiniteHorizonLqr, DenseStage, DenseTerminal};
pub use fixed::{FixedLqrGain, FixedRiccatiSolution};
pub use kalman::{KalmanFilter, Lqg, SteadyStateKalman, set_point, steady_state_kalman};
pub use lyapunov::{LyapunovSolution, lyapunov, stein, sylvester};
pub use matrix::{MatrixInput, ToNalgebra};
pub use riccati::{
    LqrGain, RiccatiOptions, RiccatiSolution, RiccatiSolver, care, care_generalized, care_residual,
    dare, dare_generalized, dare_residual, dlqr, lqr,
};
