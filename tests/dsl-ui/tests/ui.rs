//! Compile-fail tests of `#[costate::model]`: every mistake in `ui/` is an error at its
//! token with a sentence saying what is allowed. One trybuild test for all cases, since each
//! trybuild run compiles a project of its own. Regenerate the `.stderr` files with
//! `TRYBUILD=overwrite cargo test -p costate-dsl-ui --test ui` and review the diff.

#[test]
fn model_dsl_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("ui/*.rs");
}
