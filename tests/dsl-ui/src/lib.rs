//! The compile-fail tests of `#[costate::model]` (`tests/ui.rs` over `ui/*.rs`); this crate
//! has no code of its own.
