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
//! # Measured (2 shared, noisy cores, Xeon @ 2.6 GHz with AVX-512, single thread)
//!
//! `python3 scripts/compare_riccati.py --runs 3` runs SciPy 1.17 / python-control 0.10.2 (SLICOT)
//! and `cargo bench -p costate --bench lqr` interleaved, three times, and prints the ratios of
//! the medians. On the peer's random systems (m = n/4), time relative to SciPy /
//! python-control was (medians of three interleaved runs): DARE 0.008 / 0.037 (n = 4, 3.4 µs),
//! 0.023 / 0.086 (n = 16, 32 µs), 0.034 / 0.085 (n = 64, 0.74 ms), 0.040 / 0.088 (n = 256,
//! 50 ms); CARE 0.009 / 0.065 (n = 4, 4.4 µs), 0.047 / 0.21 (n = 16, 54 µs), 0.072 / 0.19
//! (n = 64, 1.3 ms), 0.044 / 0.27 (n = 256, 68 ms). Before the small-n work of [`riccati`]
//! (plain norms, own small LU, the shifts and stopping rules there) one run gave DARE 8.6 µs /
//! 86 µs / 3.1 ms / 100 ms and CARE 7.4 µs / 165 µs / 3.6 ms / 165 ms. The goals (<= 0.5x SciPy
//! and <= 1x python-control at n = 64, 256; <= 0.05x SciPy at n <= 16) are met; the CARE at
//! n = 16 only narrowly, as SciPy's own time there swings between runs (1.04 / 1.35 / 1.16 ms,
//! ratios 0.040-0.054). Its Newton refinement (the residual after doubling is ~1e-13 there,
//! above the default `refine_above` of 1e-14) was made leaner (see [`riccati`]): CARE n = 16
//! 65 -> 59 µs in an interleaved before/after criterion run (the earlier figure was 59 µs in a
//! quieter run; 0.053x SciPy).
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

pub use error::LqrError;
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
