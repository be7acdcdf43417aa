//! Functions emitted by costate-codegen from a build script, for benchmarks and for the test
//! that emitted Rust computes what the interpreter computes.
//!
//! `build.rs` builds the reference models of `costate_codegen::models` and writes, per model,
//! `<model>_step`, `<model>_jac` and `<model>_lamhess` into `OUT_DIR`; they are included here.
//! Criterion benchmarks live in `benches/`, the comparison with CasADi's generated C in
//! `scripts/compare_codegen.py`.

//! # Measured (2026-12-12, `python3 scripts/compare_codegen.py`, one quiet 2-core machine)
//!
//! ns per call, medians of alternating runs, against CasADi 3.8.2's generated C built with
//! `gcc -O3 -march=native` (ours: rustc 1.95, baseline x86-64, no FMA):
//!
//! | function | ours | CasADi | ratio | with libm | ratio | ops ours / CasADi |
//! |---|---|---|---|---|---|---|
//! | cart-pole Jacobian | 95.6 | 110.7 | 0.86 | 86.3 | 0.78 | 434 / 500 |
//! | cart-pole lambda-Hessian | 190.2 | 275.3 | 0.69 | 201.8 | 0.73 | 1137 / 1289 |
//! | arm Jacobian | 233.8 | 265.8 | 0.88 | 215.9 | 0.81 | 860 / 1107 |
//! | arm lambda-Hessian | 453.3 | 612.6 | 0.74 | 396.8 | 0.65 | 2956 / 3174 |
//! | rocket Jacobian | 77.7 | 87.2 | 0.89 | 70.4 | 0.81 | 341 / 423 |
//! | rocket lambda-Hessian | 157.9 | 235.1 | 0.67 | 144.0 | 0.61 | 1087 / 1203 |
//!
//! Time follows the operation count closely (a separate experiment: the cart-pole Jacobian by
//! forward mode, 434 ops, 82 ns; by reverse mode, 493 ops, 111 ns). The Hessians gain from
//! emitting the lower triangle only; inlining polynomial sine and cosine instead of calling
//! libm made the Jacobian slower, and `-C target-cpu=native` did not change it.

#![allow(missing_docs)] // the generated items carry their own doc comments

include!(concat!(env!("OUT_DIR"), "/emitted.rs"));

/// The libm crate's functions, except `fma`, which is `f64::mul_add` here: libm 0.2's `fma`
/// is an out-of-line call (it detects the CPU at run time), which would give back everything
/// fusing gains. The `_libm_fma` variants call into this module.
pub mod math {
    pub use libm::*;

    /// `a * b + c` rounded once, inline (one instruction on a target with FMA).
    #[inline(always)]
    pub fn fma(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}
