//! The batch of random declarations compiled into `costate_tests::random` (from
//! `costate-fuzz`'s generator, the one the macro's fuzzing runs as a library): each model's
//! emitted step equals its plain function compiled by rustc, and its Jacobians,
//! lambda-Hessian and cost derivatives equal central differences.

#[test]
fn random_models_have_the_derivatives_of_their_plain_functions() {
    let failures: Vec<String> = costate_tests::random::CHECKS
        .iter()
        .filter_map(|(_, check)| check().err())
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} models:\n{}",
        failures.len(),
        costate_tests::random::CHECKS.len(),
        failures.join("\n")
    );
}
