//! Functions emitted by costate-codegen from a build script, for benchmarks and for the test
//! that emitted Rust computes what the interpreter computes.
//!
//! `build.rs` builds the reference models of [`costate_codegen::models`] and writes, per model,
//! `<model>_step`, `<model>_jac` and `<model>_lamhess` into `OUT_DIR`; they are included here.
//! Criterion benchmarks live in `benches/`, the comparison with CasADi's generated C in
//! `scripts/compare_codegen.py`.

#![allow(missing_docs)] // the generated items carry their own doc comments

include!(concat!(env!("OUT_DIR"), "/emitted.rs"));
