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
//! | cart-pole Jacobian | 107.8 | 131.6 | 108.8 | 94.0 | 85.0 | 74.0 | 0.87 | 0.69 | 360 / 500 |
//! | cart-pole lambda-Hessian | 276.0 | 298.6 | 148.5 | 131.3 | 134.4 | 123.4 | 0.48 | 0.45 | 849 / 1289 |
//! | arm Jacobian | 265.4 | 282.0 | 192.2 | 174.0 | 169.8 | 143.0 | 0.66 | 0.54 | 845 / 1107 |
//! | arm lambda-Hessian | 654.6 | 649.6 | 348.9 | 306.7 | 298.2 | 258.5 | 0.47 | 0.39 | 2208 / 3174 |
//! | rocket Jacobian | 88.5 | 93.7 | 58.3 | 57.2 | 54.8 | 43.2 | 0.65 | 0.49 | 334 / 423 |
//! | rocket lambda-Hessian | 235.4 | 264.8 | 125.6 | 100.1 | 121.7 | 95.6 | 0.43 | 0.41 | 969 / 1203 |
//!
//! Like for like, plain against CasADi without FMA: 0.83, 0.50, 0.68, 0.54, 0.62, 0.47.
//!
//! - **What the time is made of.** The cart-pole step spends most of its time in glibc's
//!   `sincos`, which both sides call (LLVM and gcc both merge `sin` and `cos` of one argument):
//!   with the four calls replaced by a multiplication, the step falls from 58 to 16.5 ns and
//!   the Jacobian from about 88 to 47–50 ns. So with std math the cart-pole Jacobian stays
//!   above 0.7x; the libm crate's `sincos` is faster here, which gives 0.69x.
//! - **Ops are not the whole story.** The Jacobian is chosen by emitted op count; on the
//!   cart-pole the 360-op elimination result runs at 94 ns with std math where forward mode's
//!   434 ops run at 87 ns (same critical-path estimate; with libm math the order reverses,
//!   74 against 78 ns). A latency- or register-aware choice is open work.
//! - **FMA.** gcc contracts `a * b + c` by default, rustc never does; fusing (opt-in, since
//!   without hardware FMA `mul_add` is a library call) is worth 5–20%.
//! - **Elimination.** Vertex elimination in Markowitz order cut the cart-pole Jacobian from 434
//!   to 360 ops and the Hessians by 11–25% (1137 -> 849, 2956 -> 2208, 1087 -> 969).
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
