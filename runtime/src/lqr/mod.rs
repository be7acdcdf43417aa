//! The LQR and Riccati family: finite-horizon time-varying LQR, DARE and CARE with their gains,
//! zero-order-hold discretisation, the Kalman filter and LQG.
//!
//! | item | what | size |
//! |---|---|---|
//! | [`finite::FiniteHorizonLqr`] | finite-horizon LQR, affine dynamics, cross terms (seed 001) | fixed (nalgebra `SMatrix`) |
//! | [`finite_dense::DenseFiniteHorizonLqr`] | the same on faer | run-time (faer `Mat`) |
//! | [`riccati::dare`], [`riccati::dlqr`] | discrete algebraic Riccati equation, discrete LQR gain | faer |
//! | [`riccati::care`], [`riccati::lqr`] | continuous algebraic Riccati equation, continuous LQR gain | faer |
//! | [`expm::expm`], [`expm::zoh`] | matrix exponential (Padé 13, scaling and squaring), ZOH discretisation | faer |
//! | [`kalman::KalmanFilter`], [`kalman::steady_state_kalman`] | Kalman filter, steady-state gain by the dual DARE | nalgebra / faer |
//! | [`kalman::Lqg`] | LQR gain on the Kalman estimate, with set-point tracking | nalgebra |
//!
//! Conventions everywhere: `u = K x` (the gain carries its minus sign), matrices are `f64`.
//!
//! Errors are [`LqrError`] values: dimension mismatch, non-finite input, `R` not positive
//! definite, not stabilizable, not detectable, a singular matrix, no convergence. No solver
//! panics on bad numbers or returns a NaN.

mod error;

pub mod expm;
pub mod finite;
pub mod finite_dense;
pub mod kalman;

pub mod riccati;

pub use error::LqrError;
