//! Criterion benchmarks of emitted code live in `benches/benches/`; `build.rs` generates the
//! functions they call into `OUT_DIR`.
