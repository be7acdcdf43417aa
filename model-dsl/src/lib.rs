//! The `#[costate::model]` procedural macro (not written yet).
//!
//! This crate will read a model declared as ordinary Rust (state, control and parameter
//! structs, dynamics and cost functions), build it into a [`costate_codegen`] expression graph,
//! differentiate it at compile time and emit the plain functions next to their exact Jacobians
//! and Hessians. Until the DSL issue lands it exports nothing: models are built with the
//! `costate-codegen` API directly (see its crate docs), or generated from a `build.rs`.
//!
//! Layout to come (see `ARCHITECTURE.md`): a thin entry point here, with parsing, checking and
//! expansion in ordinary modules that tests call on a `proc_macro2::TokenStream`.
