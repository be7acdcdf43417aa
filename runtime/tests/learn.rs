//! `costate::learn`: the per-step fit against known linear systems (exactly without noise,
//! within the ordinary-least-squares standard errors with it), its rank and ridge errors, and
//! the learned iLQR loop against `lqr::finite`'s optimum of a linear-quadratic problem.

use costate::ddp::Argument;
use costate::learn::{
    FitError, LearnError, LearnedIlqr, LocalModel, Options, Prior, Setting, Status, Transition,
    fit_local_model,
};
use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate::model::{QuadraticCost, QuadraticTerminalCost, StageCost, TerminalCost};
use nalgebra::{DMatrix, SMatrix, SVector};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

fn normal<const R: usize, const C: usize>(rng: &mut StdRng) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|_, _| StandardNormal.sample(rng))
}

/// A random model with `A` scaled to spectral radius about 0.9.
fn random_model(rng: &mut StdRng) -> LocalModel<3, 2> {
    LocalModel {
        a: normal::<3, 3>(rng) * 0.4,
        b: normal::<3, 2>(rng),
        d: normal::<3, 1>(rng),
    }
}

/// `m` transitions of `truth` at random `(x, u)` around an offset, with `sigma` Gaussian noise
/// on the successor.
fn samples(
    truth: &LocalModel<3, 2>,
    m: usize,
    sigma: f64,
    rng: &mut StdRng,
) -> Vec<Transition<3, 2>> {
    let (x_off, u_off) = (normal::<3, 1>(rng) * 5.0, normal::<2, 1>(rng) * 5.0);
    (0..m)
        .map(|_| {
            let x = x_off + normal::<3, 1>(rng);
            let u = u_off + normal::<2, 1>(rng);
            let next = truth.predict(&x, &u) + normal::<3, 1>(rng) * sigma;
            Transition { x, u, next }
        })
        .collect()
}

#[test]
fn noise_free_fit_recovers_a_linear_system_exactly() {
    let mut rng = StdRng::seed_from_u64(1);
    let truth = random_model(&mut rng);
    // the fewest samples that determine [A B D] (NX + NU + 1 = 6), and many
    for m in [6, 50] {
        let data = samples(&truth, m, 0.0, &mut rng);
        let fit = fit_local_model(&data, 0.0, None).unwrap();
        assert!((fit.model.a - truth.a).amax() < 1e-11, "m = {m}");
        assert!((fit.model.b - truth.b).amax() < 1e-11, "m = {m}");
        assert!((fit.model.d - truth.d).amax() < 1e-10, "m = {m}");
        assert!(fit.residual_ss < 1e-20 * fit.total_ss, "m = {m}");
        assert!(fit.model.jacobian_error(&truth.a, &truth.b) < 1e-12);
    }
}

#[test]
fn noisy_fit_is_within_the_least_squares_standard_errors() {
    let mut rng = StdRng::seed_from_u64(2);
    let truth = random_model(&mut rng);
    let (m, sigma) = (4000, 0.01);
    let data = samples(&truth, m, sigma, &mut rng);
    let fit = fit_local_model(&data, 0.0, None).unwrap();
    // OLS theory: cov(slope row) = sigma^2 (Z̃ Z̃')^-1 with Z̃ the centred [x; u]
    let z = DMatrix::from_fn(5, m, |j, i| {
        if j < 3 {
            data[i].x[j]
        } else {
            data[i].u[j - 3]
        }
    });
    let mean = z.column_mean();
    let zc = DMatrix::from_fn(5, m, |j, i| z[(j, i)] - mean[j]);
    let cov = (&zc * zc.transpose()).try_inverse().unwrap() * sigma * sigma;
    let mut worst: f64 = 0.0;
    for k in 0..3 {
        for j in 0..5 {
            let (est, exact) = if j < 3 {
                (fit.model.a[(k, j)], truth.a[(k, j)])
            } else {
                (fit.model.b[(k, j - 3)], truth.b[(k, j - 3)])
            };
            worst = worst.max((est - exact).abs() / cov[(j, j)].sqrt());
        }
    }
    // 15 coefficients: beyond 4 standard errors has probability ~1e-3 for a correct fit
    assert!(worst < 4.0, "largest error {worst} standard errors");
    // and the residual estimates the noise: E[rss] = (m - 6) NX sigma^2
    let expected = (m - 6) as f64 * 3.0 * sigma * sigma;
    assert!((fit.residual_ss / expected - 1.0).abs() < 0.05);
}

#[test]
fn too_few_samples_without_ridge_is_an_error_and_ridge_cures_it() {
    let mut rng = StdRng::seed_from_u64(3);
    let truth = random_model(&mut rng);
    let data = samples(&truth, 5, 0.0, &mut rng);
    assert_eq!(
        fit_local_model(&data, 0.0, None),
        Err(FitError::TooFewSamples {
            samples: 5,
            unknowns: 6
        })
    );
    assert!(fit_local_model(&data, 1e-3, None).is_ok());
    assert!(fit_local_model::<3, 2>(&[], 1.0, None).is_err());
}

#[test]
fn a_deterministic_feedback_gives_a_rank_deficient_fit_that_the_right_prior_resolves() {
    let mut rng = StdRng::seed_from_u64(4);
    let truth = random_model(&mut rng);
    let gain = normal::<2, 3>(&mut rng);
    // u = K x exactly: the columns of u are combinations of those of x
    let data: Vec<_> = (0..40)
        .map(|_| {
            let x = normal::<3, 1>(&mut rng);
            let u = gain * x;
            Transition {
                x,
                u,
                next: truth.predict(&x, &u),
            }
        })
        .collect();
    match fit_local_model(&data, 0.0, None) {
        Err(FitError::RankDeficient {
            samples: 40,
            dims: 5,
            rcond,
        }) => assert!(rcond < 1e-12),
        other => panic!("{other:?}"),
    }
    // the data fix only A + B K; shrinking towards the true slope selects it exactly
    let fit = fit_local_model(&data, 1e-3, Some(&truth)).unwrap();
    assert!(fit.model.jacobian_error(&truth.a, &truth.b) < 1e-10);
    // towards zero, another model explains the data as well, but is not the system
    let fit = fit_local_model(&data, 1e-3, None).unwrap();
    assert!(fit.residual_ss < 1e-4 * fit.total_ss);
    assert!(fit.model.jacobian_error(&truth.a, &truth.b) > 1e-2);
}

#[test]
fn bad_samples_and_ridge_are_typed_errors() {
    let mut rng = StdRng::seed_from_u64(5);
    let truth = random_model(&mut rng);
    let mut data = samples(&truth, 10, 0.0, &mut rng);
    assert_eq!(
        fit_local_model(&data, -1.0, None),
        Err(FitError::InvalidRidge(-1.0))
    );
    data[7].next[1] = f64::NAN;
    assert_eq!(
        fit_local_model(&data, 0.0, None),
        Err(FitError::NonFinite { sample: 7 })
    );
}

/// The linear-quadratic fixture: a lightly unstable 3-state, 2-input system with an affine
/// term, a tracking cost and a terminal weight, horizon 40.
struct Lq {
    truth: LocalModel<3, 2>,
    cost: QuadraticCost<3, 2>,
    terminal: QuadraticTerminalCost<3>,
    x0: SVector<f64, 3>,
}

const LQ_HORIZON: usize = 40;

fn lq() -> Lq {
    let mut rng = StdRng::seed_from_u64(6);
    let truth = LocalModel {
        a: SMatrix::identity() * 1.02 + normal::<3, 3>(&mut rng) * 0.05,
        b: normal::<3, 2>(&mut rng) * 0.2,
        d: normal::<3, 1>(&mut rng) * 0.05,
    };
    let x_ref = SVector::from([1.0, -0.5, 0.2]);
    let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1)
        .tracking(x_ref, SVector::zeros());
    let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, x_ref);
    Lq {
        truth,
        cost,
        terminal,
        x0: SVector::from([-1.0, 2.0, 0.5]),
    }
}

fn total<C: StageCost<3, 2>, T: TerminalCost<3>>(
    c: &C,
    t: &T,
    xs: &[SVector<f64, 3>],
    us: &[SVector<f64, 2>],
) -> f64 {
    let run: f64 = (0..us.len()).map(|k| c.value(k, &xs[k], &us[k])).sum();
    run + t.value(&xs[us.len()])
}

#[test]
fn on_a_linear_quadratic_problem_the_learned_loop_reaches_the_lqr_optimum() {
    let p = lq();
    // the optimum by lqr::finite on the true system
    let stage = Stage::tracking(
        p.truth.a,
        p.truth.b,
        p.truth.d,
        p.cost.q,
        p.cost.r,
        &p.cost.x_ref,
        &p.cost.u_ref,
    );
    let stages = vec![stage; LQ_HORIZON];
    let term = Terminal::tracking(p.terminal.q, &p.terminal.x_ref);
    let mut lqr = FiniteHorizonLqr::<3, 2>::new(LQ_HORIZON);
    lqr.backward(&stages, &term).unwrap();
    let mut xs = vec![SVector::zeros(); LQ_HORIZON + 1];
    let mut us = vec![SVector::zeros(); LQ_HORIZON];
    lqr.rollout(&stages, &term, &p.x0, &mut xs, &mut us)
        .unwrap();
    let optimum = total(&p.cost, &p.terminal, &xs, &us);

    // ridge 0: every fit is exact, one step reaches the optimum (up to mu_min's 1e-5 of it);
    // the default ridge pulls the last step's first fit towards zero, which the following
    // iterations undo geometrically
    for (ridge, max_iterations) in [(0.0, 3), (1e-3, 5)] {
        let options = Options {
            samples: 8,
            initial_state_std: 0.1,
            noise_scale: 1.0,
            tolerance: 1e-13,
            ridge,
            ..Options::default()
        };
        let mut solver = LearnedIlqr::<3, 2>::new(LQ_HORIZON, options).unwrap();
        let truth = p.truth;
        let sim = move |x: &SVector<f64, 3>, u: &SVector<f64, 2>| truth.predict(x, u);
        let zeros = vec![SVector::zeros(); LQ_HORIZON];
        let sol = solver
            .solve(sim, &p.cost, &p.terminal, &p.x0, &zeros)
            .unwrap();
        assert_eq!(sol.status, Status::Converged, "{:?}", sol.log);
        assert!(
            sol.iterations <= max_iterations,
            "ridge {ridge}: {:?}",
            sol.log
        );
        let rel = (sol.cost - optimum).abs() / optimum;
        assert!(rel < 1e-12, "ridge {ridge}: {} vs {optimum}", sol.cost);
        let du = solver
            .controls()
            .iter()
            .zip(&us)
            .map(|(a, b)| (a - b).amax());
        let du = du.fold(0.0, f64::max);
        assert!(du < 1e-6, "ridge {ridge}: {du}");
        // linear dynamics: every fit is the system itself
        for m in solver.models() {
            assert!(m.jacobian_error(&truth.a, &truth.b) < 1e-9);
            assert!((m.d - truth.d).amax() < 1e-9);
        }
        // the maximum-entropy covariance: Sigma_t = s (R + B' P_{t+1} B)^-1, with P from
        // lqr::finite on the true system with the converged mu in R, as the backward pass ran
        // (for LQ the value Hessians do not depend on the trajectory)
        let r_mu = p.cost.r + SMatrix::identity() * options.mu_min;
        let reg = vec![Stage { cuu: r_mu, ..stage }; LQ_HORIZON];
        let mut lqr_mu = FiniteHorizonLqr::<3, 2>::new(LQ_HORIZON);
        lqr_mu.backward(&reg, &term).unwrap();
        for t in 0..LQ_HORIZON {
            let p_next = lqr_mu.value_hessians()[t + 1];
            let quu = p.cost.r + truth.b.transpose() * p_next * truth.b;
            let sigma = quu.try_inverse().unwrap() * options.noise_scale;
            let rel = (solver.covariances()[t] - sigma).amax() / sigma.amax();
            assert!(rel < 1e-8, "t = {t}: {rel}");
            assert!((solver.gains()[t] - lqr.gains()[t]).amax() < 1e-4);
        }
    }
}

#[test]
fn rank_deficient_fits_without_ridge_are_errors_of_their_step() {
    let p = lq();
    let truth = p.truth;
    let sim = move |x: &SVector<f64, 3>, u: &SVector<f64, 2>| truth.predict(x, u);
    let us = vec![SVector::zeros(); LQ_HORIZON];
    // 2 samples + the nominal rollout cannot determine 6 coefficients per row
    let few = Options {
        samples: 2,
        ridge: 0.0,
        ..Options::default()
    };
    let mut solver = LearnedIlqr::<3, 2>::new(LQ_HORIZON, few).unwrap();
    let err = solver
        .solve(sim, &p.cost, &p.terminal, &p.x0, &us)
        .unwrap_err();
    assert_eq!(
        err,
        LearnError::Fit {
            step: LQ_HORIZON - 1,
            source: FitError::TooFewSamples {
                samples: 3,
                unknowns: 6
            }
        }
    );
    // enough samples, but every rollout starts at x0: the state at t = 0 never varies, and
    // at t = 1 it varies only along the range of B (2 of 3 directions); the fits run from the
    // last step backwards, so t = 1 is the first to fail
    let fixed_start = Options {
        samples: 10,
        ridge: 0.0,
        initial_state_std: 0.0,
        ..Options::default()
    };
    let mut solver = LearnedIlqr::<3, 2>::new(LQ_HORIZON, fixed_start).unwrap();
    match solver.solve(sim, &p.cost, &p.terminal, &p.x0, &us) {
        Err(LearnError::Fit {
            step: 1,
            source: FitError::RankDeficient { rcond, .. },
        }) => assert!(rcond < 1e-12),
        other => panic!("{other:?}"),
    }
    // with the neighbouring-step prior and a ridge, A_0 is borrowed from A_1 (exact here)
    let borrowed = Options {
        samples: 10,
        prior: Prior::NeighbouringStep,
        ..fixed_start
    };
    let borrowed = Options {
        ridge: 1e-3,
        ..borrowed
    };
    let mut solver = LearnedIlqr::<3, 2>::new(LQ_HORIZON, borrowed).unwrap();
    let sol = solver.solve(sim, &p.cost, &p.terminal, &p.x0, &us).unwrap();
    assert!(sol.converged());
    assert!(solver.models()[0].jacobian_error(&truth.a, &truth.b) < 1e-6);
    // shrunk towards zero instead, the unexplored columns of A_0 are zero (which the LQR step
    // never uses, as dx_0 = 0, so the solve still converges)
    let zero = Options {
        prior: Prior::Zero,
        ..borrowed
    };
    let mut solver = LearnedIlqr::<3, 2>::new(LQ_HORIZON, zero).unwrap();
    let sol = solver.solve(sim, &p.cost, &p.terminal, &p.x0, &us).unwrap();
    assert!(sol.converged());
    assert!(solver.models()[0].a.amax() < 1e-9);
    // and B_0 is shrunk towards zero by about ridge / samples = 1e-4 of itself
    let shrink = (solver.models()[0].b - truth.b).amax() / truth.b.amax();
    assert!(shrink > 1e-6 && shrink < 1e-3, "{shrink}");
}

#[test]
fn simulator_nan_and_bad_sizes_are_typed_errors() {
    let p = lq();
    let truth = p.truth;
    let us = vec![SVector::zeros(); LQ_HORIZON];
    let options = Options::default();
    assert_eq!(
        LearnedIlqr::<3, 2>::new(0, options).unwrap_err(),
        LearnError::EmptyHorizon
    );
    let bad = Options {
        noise_scale: f64::NAN,
        ..options
    };
    let e = LearnedIlqr::<3, 2>::new(LQ_HORIZON, bad).unwrap_err();
    assert_eq!(
        e,
        LearnError::InvalidOption {
            option: Setting::NoiseScale,
            requirement: "must be finite and > 0",
        }
    );
    assert_eq!(
        e.to_string(),
        "invalid option `noise_scale`: must be finite and > 0"
    );
    let mut solver = LearnedIlqr::<3, 2>::new(LQ_HORIZON, options).unwrap();
    let sim = move |x: &SVector<f64, 3>, u: &SVector<f64, 2>| truth.predict(x, u);
    assert_eq!(
        solver.solve(sim, &p.cost, &p.terminal, &p.x0, &us[1..]),
        Err(LearnError::LengthMismatch {
            expected: LQ_HORIZON,
            got: LQ_HORIZON - 1
        })
    );
    let nan_x0 = SVector::from([0.0, f64::NAN, 0.0]);
    assert_eq!(
        solver.solve(sim, &p.cost, &p.terminal, &nan_x0, &us),
        Err(LearnError::NonFiniteInput {
            what: Argument::InitialState,
            knot: 0
        })
    );
    assert_eq!(
        solver
            .solve(sim, &p.cost, &p.terminal, &nan_x0, &us)
            .unwrap_err()
            .to_string(),
        "non-finite input: x0 has a NaN or infinite entry at knot 0"
    );
    // a simulator that fails beyond a state bound: the nominal rollout at step 3
    let blows_up = |x: &SVector<f64, 3>, _u: &SVector<f64, 2>| {
        if x[0] > 2.5 {
            SVector::from([f64::NAN; 3])
        } else {
            x.add_scalar(1.0)
        }
    };
    assert_eq!(
        solver.solve(blows_up, &p.cost, &p.terminal, &SVector::zeros(), &us),
        Err(LearnError::NonFiniteSimulation {
            iteration: 0,
            rollout: 0,
            step: 3
        })
    );
    // one that fails for any control but zero: the first sampling rollout, at its first step
    let only_zero = move |x: &SVector<f64, 3>, u: &SVector<f64, 2>| {
        if u.amax() > 0.0 {
            SVector::from([f64::NAN; 3])
        } else {
            truth.predict(x, u)
        }
    };
    assert_eq!(
        solver.solve(only_zero, &p.cost, &p.terminal, &p.x0, &us),
        Err(LearnError::NonFiniteSimulation {
            iteration: 1,
            rollout: 1,
            step: 0
        })
    );
}
