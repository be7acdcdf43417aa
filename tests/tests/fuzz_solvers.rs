//! The solvers fuzzed: iLQR, DDP, MPC and the augmented Lagrangian around iLQR and DDP on the
//! random models of `costate_tests::random` (the macro fuzzing's generator, compiled) with
//! random weights from 1e-12 to 1e12, horizons from 1 to 10^4, control bounds that are free,
//! boxed, touching or crossing, and NaN or infinite values injected into the model's step,
//! Jacobian or lambda-Hessian at a random call; for the augmented Lagrangian also state bounds
//! that touch or cross, a random linear row, a terminal row, and NaN or infinite values
//! injected into the constraints, and rows built around a rollout of the model (feasible by
//! construction, so that converged solves are common); and the Riccati solvers on random systems with weights over
//! the same range. The promise
//! checked (`costate_tests::random_solve`): no panic, a typed error for crossing bounds and
//! only for them, and no non-finite trajectory, gain or control behind a status that does
//! not say `NonFinite` (nor non-finite multipliers; a converged constrained solve within its
//! constraint tolerance); a Riccati answer is finite and stabilising, or a typed error.
//!
//! `SOLVER_FUZZ_CASES` sets the cases per property (default 48; 24 and 8 for the two
//! augmented-Lagrangian properties), `SOLVER_FUZZ_SEED` the search's seed; `scripts/fuzz_solvers.sh` runs 10^5 per property in chunks of seeds.

use costate::ddp::{AlOptions, Method};
use costate::lqr::dare;
use costate::nalgebra::DMatrix;
use costate_tests::random::SOLVES;
use std::cell::Cell;

use costate_tests::random_solve::{
    Bounds, Constraints, Feasible, Injection, Outcome, Output, Scenario,
};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};

/// `SOLVER_FUZZ_CASES` cases (default 48) from the seed `SOLVER_FUZZ_SEED` (default 0): a CI
/// run is reproducible, a search sets a new seed.
fn config() -> ProptestConfig {
    config_or(48)
}

/// [`config`] with `default` cases when `SOLVER_FUZZ_CASES` is not set.
fn config_or(default: u32) -> ProptestConfig {
    let var = |name: &str| std::env::var(name).ok().and_then(|c| c.parse().ok());
    ProptestConfig {
        cases: var("SOLVER_FUZZ_CASES").map_or(default, |c: u64| c as u32),
        rng_seed: RngSeed::Fixed(var("SOLVER_FUZZ_SEED").unwrap_or(0)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// `10^e`, `e` uniform in `[-12, 12]`.
fn weight() -> impl Strategy<Value = f64> {
    (-12.0..12.0f64).prop_map(|e| 10f64.powf(e))
}

/// Horizons from 1 to 10^4, log-uniform, most of them short.
fn horizon() -> impl Strategy<Value = usize> {
    prop_oneof![
        8 => 1usize..40,
        2 => (0.0..4.0f64).prop_map(|e| 10f64.powf(e).round() as usize),
    ]
}

fn bounds() -> impl Strategy<Value = Bounds> {
    prop_oneof![
        3 => Just(Bounds::Free),
        2 => (1e-3..10.0f64).prop_map(Bounds::Box),
        1 => (-1.0..1.0f64).prop_map(Bounds::Touching),
        1 => (-1.0..1.0f64).prop_map(Bounds::Crossing),
    ]
}

fn injection() -> impl Strategy<Value = Option<Injection>> {
    let output = prop_oneof![
        Just(Output::Step),
        Just(Output::Jacobian),
        Just(Output::Hessian)
    ];
    let value = non_finite();
    prop_oneof![
        1 => Just(None),
        2 => (output, 0usize..400, value).prop_map(|(output, at, value)| Some(Injection {
            output,
            at,
            value
        })),
    ]
}

/// A NaN or an infinity.
fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
}

prop_compose! {
    /// State bounds `lower <= x_0 <= upper` apart, touching or crossing; the other rows and
    /// the outer loop's start.
    fn constraints()(
        lower in -2.0..2.0f64,
        width in prop_oneof![3 => 0.0..2.0f64, 1 => Just(0.0), 1 => -1.0..0.0f64],
        linear_equality in any::<bool>(),
        target in -2.0..2.0f64,
        terminal_equality in any::<bool>(),
        injection in prop_oneof![2 => Just(None), 1 => (0usize..2000, non_finite()).prop_map(Some)],
        penalty in (-6.0..6.0f64).prop_map(|e| 10f64.powf(e)),
        // half at the default budget, so that many solves get as far as converging
        max_outer_iterations in prop_oneof![1usize..8, Just(AlOptions::default().max_outer_iterations)],
    ) -> Constraints {
        Constraints {
            lower,
            upper: lower + width,
            linear_equality,
            target,
            terminal_equality,
            injection,
            penalty,
            max_outer_iterations,
            feasible: None,
        }
    }
}

prop_compose! {
    /// Rows around a rollout (a feasible point exists), without injections.
    fn feasible_constraints()(
        c in constraints(),
        control in 0.0..1.0f64,
        below in prop_oneof![3 => 0.0..1.0f64, 1 => Just(0.0)],
        above in prop_oneof![3 => 0.0..1.0f64, 1 => Just(0.0)],
        slack in 0.0..1.0f64,
    ) -> Constraints {
        Constraints {
            injection: None,
            feasible: Some(Feasible { control, below, above, slack }),
            ..c
        }
    }
}

prop_compose! {
    fn scenario()(
        seed in any::<u64>(),
        horizon in horizon(),
        ddp in any::<bool>(),
        q in weight(),
        r in weight(),
        qf in weight(),
        bounds in bounds(),
        injection in injection(),
        trajectory_start in any::<bool>(),
        max_iterations in 0usize..60,
        mpc in any::<bool>(),
    ) -> Scenario {
        Scenario {
            seed,
            horizon,
            method: if ddp { Method::Ddp } else { Method::Ilqr },
            q,
            r,
            qf,
            bounds,
            injection,
            trajectory_start,
            max_iterations,
            // MPC on short horizons only: each step is a whole solve
            mpc_steps: if mpc && horizon <= 40 { 5 } else { 0 },
            constraints: None,
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn ddp_and_mpc_keep_their_promise(model in 0..SOLVES.len(), s in scenario()) {
        if let Err(e) = SOLVES[model](&s) {
            return Err(TestCaseError::fail(format!("model {model}, {s:?}: {e}")));
        }
    }

}

proptest! {
    // half of the 48 cases it had in CI: the rest of their cost goes to the feasible cases below
    #![proptest_config(config_or(24))]

    #[test]
    fn the_augmented_lagrangian_keeps_its_promise(
        model in 0..SOLVES.len(),
        s in scenario(),
        c in constraints(),
    ) {
        let s = Scenario { constraints: Some(c), mpc_steps: 0, ..s };
        if let Err(e) = SOLVES[model](&s) {
            return Err(TestCaseError::fail(format!("model {model}, {s:?}: {e}")));
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn riccati_answers_are_finite_and_stabilising_or_typed_errors(
        n in 1usize..8,
        m in 1usize..4,
        seed in any::<u64>(),
        q in weight(),
        r in weight(),
        scale in weight(),
    ) {
        riccati_case(n, m, seed, q, r, scale).map_err(TestCaseError::fail)?;
    }
}

/// The augmented Lagrangian on rows built around a rollout of the random model (so that a
/// feasible point exists: [`Feasible`]), no injections, free controls, horizons up to 39 and
/// the default outer budget: the promise as above, and enough cases converged that "a
/// converged solve satisfies its constraints by our own recount" is exercised (random rows
/// converged in 3 of 300 cases). Prints the tally; `SOLVER_FUZZ_CASES` cases (default 8: a
/// case here costs about three of the random rows', so with their 24 CI's augmented-Lagrangian
/// cases cost what its 48 random-row cases did).
#[test]
fn the_augmented_lagrangian_converges_where_a_rollout_is_feasible() {
    let mut runner = TestRunner::new(config_or(8));
    let (converged, stopped, skipped) = (Cell::new(0), Cell::new(0), Cell::new(0));
    let cases = (
        0..SOLVES.len(),
        scenario(),
        1usize..40,
        feasible_constraints(),
    );
    let result = runner.run(&cases, |(model, s, horizon, c)| {
        let s = Scenario {
            horizon,
            bounds: Bounds::Free,
            injection: None,
            max_iterations: s.max_iterations.max(20),
            mpc_steps: 0,
            constraints: Some(Constraints {
                max_outer_iterations: AlOptions::default().max_outer_iterations,
                ..c
            }),
            ..s
        };
        let tally = match SOLVES[model](&s) {
            Ok(Outcome::Converged) => &converged,
            Ok(Outcome::Stopped) => &stopped,
            Ok(Outcome::Skipped) => &skipped,
            Err(e) => return Err(TestCaseError::fail(format!("model {model}, {s:?}: {e}"))),
        };
        tally.set(tally.get() + 1);
        Ok(())
    });
    let (converged, stopped, skipped) = (converged.get(), stopped.get(), skipped.get());
    let run = converged + stopped;
    println!(
        "AL on feasible rows: converged {converged} of {run} solved ({:.0}%), skipped {skipped} \
         (the rollout not finite)",
        100.0 * converged as f64 / run.max(1) as f64
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    assert!(
        converged * 5 >= run,
        "fewer than a fifth of the feasible cases converged: the property is barely exercised"
    );
}

/// The DARE of a seeded random system, `Q = q I`, `R = r I`, `B` scaled by `sqrt(scale)`:
/// `Err` if it returned a non-finite or non-stabilising answer as a solution.
fn riccati_case(n: usize, m: usize, seed: u64, q: f64, r: f64, scale: f64) -> Result<(), String> {
    let mut rng = costate_fuzz::Rng::new(seed);
    let mut random =
        |rows, cols, s: f64| DMatrix::from_fn(rows, cols, |_, _| s * rng.uniform(-1.0, 1.0));
    let a = random(n, n, 1.0);
    let b = random(n, m, scale.sqrt());
    let qm = DMatrix::<f64>::identity(n, n) * q;
    let rm = DMatrix::<f64>::identity(m, m) * r;
    let Ok(sol) = dare(&a, &b, &qm, &rm) else {
        return Ok(());
    };
    let (p, k) = (sol.p.as_ref(), sol.k.as_ref());
    let finite = (0..n).all(|i| (0..n).all(|j| p[(i, j)].is_finite()))
        && (0..m).all(|i| (0..n).all(|j| k[(i, j)].is_finite()));
    if !finite {
        return Err(format!("a non-finite DARE answer: {sol:?}"));
    }
    // u = K x: the closed loop A + B K has its spectral radius below 1
    let closed = &a + &b * DMatrix::from_fn(m, n, |i, j| k[(i, j)]);
    let radius = closed
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    if radius >= 1.0 + 1e-9 {
        return Err(format!(
            "closed loop radius {radius}, residual {:e}",
            sol.residual
        ));
    }
    Ok(())
}

/// Found by the property above (its 2,328th case): `B` of size 2e-6 against `R` = 2e9, so that
/// `B R^-1 B'` is 1e-21 and the unstable mode of `A` (radius 1.0028) is numerically
/// uncontrollable; the DARE was returned as solved with that mode left unstable.
#[test]
fn a_numerically_uncontrollable_mode_is_not_a_solution() {
    let case = riccati_case(
        4,
        2,
        14182912175523566793,
        300375.24943915475,
        2184641936.745553,
        4.417609513337371e-12,
    );
    assert!(case.is_ok(), "{case:?}");
}

/// Found by the property above (seed 1, case 750): `Q` = 1.2e9 against `R` = 1; the DARE was
/// returned with a relative residual of 0.69 and a closed loop of radius 3.4.
#[test]
fn a_large_state_weight_is_solved_or_refused() {
    let case = riccati_case(7, 1, 15077549851385125447, 1248984970.8223538, 1.0, 1.0);
    assert!(case.is_ok(), "{case:?}");
}

/// Found by the property above at scale (seed 39, 1,000 cases per property; session 11): `B`
/// of size 7e-3 against `R` = 2e6 (`B R^-1 B'` about 2e-11) and `Q` = 6e-4; the DARE was
/// returned with a residual of 2.7e-11 and a closed loop of radius 1.00022: doubling's `E_k`
/// had vanished, and that path returned without the closed-loop check of the near-boundary
/// one (now both check it).
#[test]
fn a_weakly_controlled_unstable_mode_is_not_a_solution() {
    let case = riccati_case(
        6,
        1,
        2471976436184911838,
        0.0005749899337149927,
        1983248.256134444,
        4.6945361315429065e-5,
    );
    assert!(case.is_ok(), "{case:?}");
}
