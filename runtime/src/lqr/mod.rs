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
//! # Measured (2 shared, noisy cores, Xeon @ 2.6 GHz with AVX-512, single thread)
//!
//! `python3 scripts/compare_riccati.py` runs SciPy 1.17 / python-control 0.10.2 (SLICOT) and
//! `cargo bench -p costate --bench lqr` in the same run and prints the ratios. In one such run,
//! on the peer's random systems (m = n/4), time relative to SciPy / python-control was:
//! DARE 0.018 / 0.10 (n = 4, 8.6 µs), 0.055 / 0.14 (n = 16, 86 µs), 0.14 / 0.22 (n = 64,
//! 3.1 ms), 0.062 / 0.14 (n = 256, 100 ms); CARE 0.013 / 0.09 (n = 4, 7.4 µs), 0.11 / 0.36
//! (n = 16, 165 µs), 0.17 / 0.36 (n = 64, 3.6 ms), 0.089 / 0.54 (n = 256, 165 ms). The goals
//! (<= 0.5x SciPy and <= 1x python-control at n = 64, 256; <= 0.05x SciPy at n <= 16) are met
//! except at n = 16, where faer's small-matrix LU / triangular-solve overheads dominate.
//! Agreement with SciPy's P: relative error below 1e-12 at every size
//! (`runtime/tests/riccati.rs`).
//!
//! The finite-horizon backward pass (n = 12, m = 4, N = 1000, affine and cross terms, 11,957
//! flop per step) took 2.3-3.8 ms in either version across runs (3-5 GFLOP/s, 4-6 % of one
//! core's 83 GFLOP/s AVX-512 peak): at these sizes the step is bound by latency and
//! small-matrix overheads, not arithmetic, and the fixed-size and faer versions were within the
//! machine's run-to-run noise of each other, so the crossover for this kernel lies at or below
//! n = 12 (nalgebra's `SMatrix` code is compiled for baseline x86-64, faer dispatches to
//! AVX2/AVX-512 at run time).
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
