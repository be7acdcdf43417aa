//! costate: optimal control in Rust.
//!
//! This is the crate users depend on. Solvers return results that say what happened and
//! errors as typed values, never a panic or a silent NaN.
//!
//! Available now:
//! - [`mod@model`]: the model traits (dynamics with `fx`, `fu`, the lambda-contracted second-order
//!   blocks and the parameter Jacobian; stage and terminal costs, also as weighted residuals),
//!   built-in linear dynamics and quadratic costs, and a finite-difference checker for
//!   hand-written derivatives; and the [`macro@model`] attribute, `#[costate::model]`, that
//!   declares a model as ordinary Rust and writes those implementations with exact
//!   derivatives generated at compile time.
//! - [`ddp`]: iLQR, DDP and FDDP-style multiple shooting on the model traits, with control
//!   bounds (box-QP backward pass), the regularisation schedule of Tassa et al. and a
//!   per-iteration log; state and terminal constraints (equalities and inequalities) by an
//!   augmented-Lagrangian outer loop ([`ddp::constrained`]).
//! - [`lqr`]: the LQR and Riccati family: finite-horizon time-varying LQR (nalgebra fixed-size
//!   and faer versions), DARE and CARE with gains, ZOH discretisation by the matrix
//!   exponential, the Kalman filter and LQG.
//! - [`adp`]: approximate dynamic programming for LQ problems: Hewer, value iteration, Kleinman, ADHDP Q-learning, IRL / CT HDP, the H-infinity game (GARE and Q-learning).
//! - [`dp`]: finite-state, finite-action dynamic programming: a sparse (CSR) transition
//!   table, finite-horizon backward induction, value and policy iteration for discounted
//!   MDPs without allocation per sweep, and tabular Q-learning (recorded or simulated episodes,
//!   epsilon-greedy).
//! - [`hjb`]: HJB by value-function approximation: polynomial bases with exact gradients, policy iteration for control-affine systems, bounded controls, fixed-final-time HJB.
//!
//! - [`mpc`]: receding-horizon control on iLQR / DDP with a shifted warm start (the
//!   measured state enters as the first gap), real-time iteration caps, and a closed-loop
//!   runner against a plant that may differ from the model, with solve times.
//!
//! - `batch` (the `parallel` feature): many independent problems solved across cores on
//!   rayon, one workspace per worker, the results bit for bit those of serial solves.
//!
//! - [`learn`]: iLQR on time-varying linear models learned from a black-box simulator:
//!   rollouts of the maximum-entropy stochastic controller `N(K (x - x_t) + u_t, s Q_uu^-1)`,
//!   ridge least-squares fits of `x+ = A_t x + B_t u + D_t` per step (with a prior from the
//!   neighbouring step), a line search on real rollouts (guided policy search's local models).
//!
//! # Without `std`
//!
//! With `default-features = false` the crate is `#![no_std]` and needs no `alloc`: what
//! remains is [`mod@model`] (and the `#[costate::model]` attribute, whose kernels then call
//! [`libm`]), and [`ddp`] and [`mpc`] on [`ddp::Fixed`] storage: iLQR, DDP and MPC whose
//! horizon is a const generic and whose workspace is a plain value the caller owns (see
//! [`ddp`]'s "Storage" section; the workspace crate `costate-embedded` runs an MPC step so).
//! The `std` feature adds heap storage ([`ddp::Heap`], the `new(horizon)` constructors), the
//! augmented Lagrangian, [`mpc::Mpc::closed_loop`], and `dp` (without Q-learning): the lean
//! build, on nalgebra alone.
//!
//! # Features
//!
//! The default, `full`, is `std` and every module. The modules on dense linear algebra (faer)
//! and random numbers (rand) are features of their own names, so that a user of the DSL,
//! `ddp` and `mpc` builds neither: `lqr` (faer), `adp` and `hjb` (both on `lqr`), `learn`
//! (`lqr` and rand) and `qlearning` (`dp`'s Q-learning, rand). The lean build is
//! `costate = { version = "..", default-features = false, features = ["std"] }`. `parallel`
//! (not in `full`) adds `batch` and rayon.
//!
//! Start with the [`guide`]: a model declared, checked, solved by DDP and run under MPC.
//! [`prelude`] gathers the traits and types most programs use.
//!
//! The matrix crates of the public API are re-exported as [`nalgebra`] and [`faer`], so a
//! user names the versions costate was built with.

#![cfg_attr(not(feature = "std"), no_std)]
// docs.rs (`[package.metadata.docs.rs]`: every feature, `--cfg docsrs`, nightly) marks each
// item that needs a feature (`std`, `lqr`, ..) with it: nightly's `doc_cfg` derives the marks
// from the `#[cfg]`s themselves. Stable builds never see the attribute.
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "adp")]
pub mod adp;
#[cfg(feature = "parallel")]
pub mod batch;
#[cfg(feature = "lqr")]
mod check;
pub mod ddp;
#[cfg(feature = "std")]
pub mod dp;
#[cfg(feature = "std")]
pub mod guide;
#[cfg(feature = "hjb")]
pub mod hjb;
#[cfg(feature = "learn")]
pub mod learn;
#[cfg(feature = "lqr")]
pub mod lqr;
pub mod model;
pub mod mpc;
pub mod prelude;
pub mod qp;
mod simd;
#[cfg(feature = "std")]
mod splitmix;
pub mod sqp;

/// The `#[costate::model]` attribute: declares a model as Rust and emits its exact derivatives
/// (the attribute and the [`mod@model`] module of traits live in different namespaces).
pub use costate_model_dsl::model;

/// Expands to its input when costate is built with the `hjb` feature and to nothing without:
/// how the code `#[costate::model]` writes implements `hjb`'s traits (control-affine models)
/// without seeing the feature (a proc macro cannot, and Cargo's feature unification may give
/// the macro crate features this crate has not).
#[doc(hidden)]
#[cfg(feature = "hjb")]
#[macro_export]
macro_rules! __hjb_only {
    ($($item:item)*) => { $($item)* };
}

/// Without `hjb` (the lean `std` build, and `no_std`): the items are dropped.
#[doc(hidden)]
#[cfg(not(feature = "hjb"))]
#[macro_export]
macro_rules! __hjb_only {
    ($($item:item)*) => {};
}

/// The body of a kernel `#[costate::model]` writes: its fused variant or its plain one, as
/// [`model::kernels`] decides (here, where the target's features and this crate's `std` are
/// known). With `std` on x86-64 the fused variant may run compiled for AVX2 + FMA.
#[doc(hidden)]
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[macro_export]
macro_rules! __kernel_variant {
    ($fused:expr, $plain:expr) => {
        match $crate::model::kernels::kernel_variant() {
            $crate::model::kernels::KernelVariant::Native => $fused,
            $crate::model::kernels::KernelVariant::Dispatched(fma) => fma.run(
                #[inline(always)]
                || $fused,
            ),
            $crate::model::kernels::KernelVariant::Plain => $plain,
        }
    };
}

/// Without `std` or off x86-64: the fused variant where the target has hardware FMA.
#[doc(hidden)]
#[cfg(not(all(feature = "std", target_arch = "x86_64")))]
#[macro_export]
macro_rules! __kernel_variant {
    ($fused:expr, $plain:expr) => {
        match $crate::model::kernels::kernel_variant() {
            $crate::model::kernels::KernelVariant::Native => $fused,
            $crate::model::kernels::KernelVariant::Plain => $plain,
        }
    };
}

/// The matrix crate of the public API, re-exported so that users (and the code the
/// `#[costate::model]` macro writes) name the version costate was built with.
pub use nalgebra;

/// The math library of the code `#[costate::model]` writes where it does not call f64's
/// methods: its fused variant (targets with hardware FMA), and every kernel without the
/// `std` feature.
pub use libm;

/// The dense linear-algebra crate that `lqr`'s Riccati, matrix-exponential and Kalman
/// functions take, re-exported for the same reason (the `lqr` feature).
#[cfg(feature = "lqr")]
pub use faer;
