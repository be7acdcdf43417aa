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
//! `gcc -O3 -march=native` (its default, which contracts into FMA; "no FMA" is the same C with
//! `-ffp-contract=off`). Ours: rustc 1.95 with `-C target-cpu=native`, in four variants: plain,
//! `_fma` (fused multiply-adds), `_libm` (math from the libm crate) and `_libm_fma` (both).
//!
//! | function | CasADi | no FMA | plain | `_fma` | `_libm` | `_libm_fma` | ratio `_fma` | ratio `_libm_fma` | ops ours / CasADi |
//! |---|---|---|---|---|---|---|---|---|---|
//! | cart-pole Jacobian | 111.0 | 145.3 | 103.8 | 85.7 | 83.7 | 73.7 | 0.77 | 0.66 | 379 / 500 |
//! | cart-pole lambda-Hessian | 274.1 | 290.1 | 178.7 | 147.8 | 161.5 | 137.1 | 0.54 | 0.50 | 1049 / 1289 |
//! | arm Jacobian | 267.9 | 277.6 | 206.3 | 171.4 | 193.5 | 148.0 | 0.64 | 0.55 | 860 / 1107 |
//! | arm lambda-Hessian | 607.4 | 628.6 | 399.6 | 325.6 | 359.8 | 299.2 | 0.54 | 0.49 | 2814 / 3174 |
//! | rocket Jacobian | 86.7 | 91.5 | 60.4 | 50.9 | 55.4 | 45.9 | 0.59 | 0.53 | 337 / 423 |
//! | rocket lambda-Hessian | 235.0 | 250.7 | 128.9 | 110.2 | 125.9 | 101.0 | 0.47 | 0.43 | 1049 / 1203 |
//!
//! Like for like, plain against CasADi without FMA: 0.71, 0.62, 0.74, 0.64, 0.66, 0.51.
//!
//! - **What the time is made of.** The cart-pole step spends most of its time in glibc's
//!   `sincos`, which both sides call (LLVM and gcc both merge `sin` and `cos` of one argument):
//!   with the four calls replaced by a multiplication, the step falls from 58 to 16.5 ns and
//!   the Jacobian from 88 to 48 ns. So the cart-pole Jacobian with std math cannot go much
//!   below 0.77x; the libm crate's `sincos` is faster here, which gives 0.66x.
//! - **FMA.** gcc contracts `a * b + c` by default, rustc never does; fusing (opt-in, since
//!   without hardware FMA `mul_add` is a library call) is worth 10–20%.
//! - **Elimination.** Vertex elimination in Markowitz order cut the cart-pole Jacobian from 434
//!   to 379 ops and every Hessian by 4–8%.
//! - **Tried, no gain:** emitting statements in latency-weighted ASAP order (the CPU reorders
//!   anyway), and an inline branch-free polynomial `sincos` (slower than libm's out-of-line
//!   one, inlined or not).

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
