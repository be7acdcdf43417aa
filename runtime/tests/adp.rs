//! Convergence and failure tests of `costate::adp`: each method converges to the Riccati
//! solution computed independently (helper `lqr::riccati`, SciPy values), and fails with a
//! typed error when its assumption breaks.

use costate::adp::irl::{IrlLearner, IrlOptions, IrlUpdate};
use costate::adp::linalg::max_abs_diff;
use costate::adp::lq::{LqIterationOptions, dt_value_iteration, hewer, kleinman};
use costate::adp::plant::{ContinuousLinearPlant, DiscreteLinearPlant, ProbingNoise, power_plant};
use costate::adp::qlearning::{QLearningLqr, QLearningOptions, QUpdate};
use costate::adp::{AdpError, Measure, Setting, Status};
use costate::lqr::expm::zoh;
use costate::lqr::riccati::{care, dare};
use faer::{Mat, mat};

/// SciPy `solve_continuous_are` on the power plant (peers/README.md, riccati.py), 17 digits.
fn scipy_care() -> Mat<f64> {
    mat![
        [
            0.4753495521785064,
            0.4770500096772596,
            0.06018414080225354,
            0.4769693308132541
        ],
        [
            0.4770500096772596,
            0.7837513180264144,
            0.12378460005882075,
            0.38524703209868816
        ],
        [
            0.06018414080225354,
            0.12378460005882075,
            0.05132116341490098,
            0.03015532632302663
        ],
        [
            0.4769693308132541,
            0.38524703209868816,
            0.03015532632302663,
            2.3461655018544287
        ]
    ]
}

fn eye(n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 })
}

#[test]
fn kleinman_converges_to_the_care_of_the_power_plant() {
    let (a, b) = power_plant();
    let (q, r) = (eye(4), eye(1));
    let k0 = Mat::zeros(1, 4); // the plant is open-loop stable
    let s = kleinman(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        k0.as_ref(),
        &LqIterationOptions::default(),
    )
    .unwrap();
    assert_eq!(s.status, Status::Converged);
    assert!(s.iterations < 15, "{} iterations", s.iterations);
    assert!(max_abs_diff(s.p.as_ref(), scipy_care().as_ref()) < 1e-12);
    assert!(s.residual < 1e-13);
    // the residual falls quadratically: each late step squares the error
    assert!(
        s.history
            .windows(2)
            .take(4)
            .all(|w| w[1].residual < w[0].residual)
    );
}

#[test]
fn kleinman_refuses_a_non_stabilizing_gain() {
    let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
    let e = kleinman(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        mat![[-0.5]].as_ref(),
        &LqIterationOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, AdpError::NotStabilizing { measure: Measure::SpectralAbscissa, value } if (value - 0.5).abs() < 1e-12)
    );
    assert!(
        e.to_string()
            .starts_with("the gain is not stabilizing: closed-loop spectral abscissa is "),
        "{e}"
    );
}

#[test]
fn an_option_out_of_range_is_named_by_its_setting() {
    let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
    let opts = LqIterationOptions {
        divergence_bound: f64::NAN,
        ..Default::default()
    };
    let e = hewer(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        mat![[-1.0]].as_ref(),
        &opts,
    )
    .unwrap_err();
    assert_eq!(
        e,
        AdpError::InvalidOption {
            option: Setting::DivergenceBound,
            requirement: "must be > 0",
        }
    );
    assert_eq!(
        e.to_string(),
        "invalid option `divergence_bound`: must be > 0"
    );
}

#[test]
fn hewer_and_value_iteration_converge_to_the_dare() {
    let (a, b) = power_plant();
    let (ad, bd) = zoh(a.as_ref(), b.as_ref(), 0.05).unwrap();
    let (q, r) = (eye(4), eye(1));
    let exact = dare(ad.as_ref(), bd.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    let h = hewer(
        ad.as_ref(),
        bd.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Mat::zeros(1, 4).as_ref(),
        &LqIterationOptions::default(),
    )
    .unwrap();
    assert_eq!(h.status, Status::Converged);
    assert!(h.iterations < 15);
    assert!(max_abs_diff(h.p.as_ref(), exact.p.as_ref()) < 1e-10);
    let opts = LqIterationOptions {
        max_iterations: 5000,
        tolerance: 1e-14,
        ..Default::default()
    };
    let v = dt_value_iteration(ad.as_ref(), bd.as_ref(), q.as_ref(), r.as_ref(), &opts).unwrap();
    assert_eq!(v.status, Status::Converged);
    assert!(
        v.iterations > 10 * h.iterations,
        "value iteration converges linearly"
    );
    assert!(max_abs_diff(v.p.as_ref(), exact.p.as_ref()) < 1e-9);
    assert!(max_abs_diff(v.k.as_ref(), exact.k.as_ref()) < 1e-9);
}

#[test]
fn hewer_refuses_a_non_stabilizing_gain_and_value_iteration_reports_divergence() {
    let (a, b, q, r) = (mat![[2.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
    let e = hewer(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        mat![[0.0]].as_ref(),
        &LqIterationOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, AdpError::NotStabilizing { measure: Measure::SpectralRadius, value } if (value - 2.0).abs() < 1e-12)
    );
    // x+ = 2x with no input: not stabilizable; P_j = 1 + 4 P_{j-1} grows like 4^j
    let e = dt_value_iteration(
        a.as_ref(),
        mat![[0.0]].as_ref(),
        q.as_ref(),
        r.as_ref(),
        &LqIterationOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, AdpError::Diverged { iteration, .. } if iteration > 15 && iteration < 30));
}

/// A two-state test plant, open-loop unstable (eigenvalues 1.05 +- 0.24i).
fn test_plant() -> (Mat<f64>, Mat<f64>) {
    (mat![[1.1, 0.3], [-0.2, 0.9]], mat![[0.0], [1.0]])
}

fn run_q(
    opts: QLearningOptions,
    l0: Mat<f64>,
    amplitude: f64,
    steps: usize,
) -> Result<QLearningLqr, AdpError> {
    let (a, b) = test_plant();
    let (q, r) = (eye(2), eye(1));
    let mut ql = QLearningLqr::new(q.as_ref(), r.as_ref(), l0.as_ref(), opts)?;
    let mut plant = DiscreteLinearPlant::new(a.as_ref(), b.as_ref(), &[1.0, -1.0])?;
    let mut noise = ProbingNoise::new(amplitude, 11);
    for _ in 0..steps {
        let x = plant.state().to_vec();
        let l = ql.gain();
        let u = [l[(0, 0)] * x[0] + l[(0, 1)] * x[1] + noise.sample()];
        let xn = plant.step(&u)?.to_vec();
        ql.observe(&x, &u, &xn)?;
    }
    Ok(ql)
}

#[test]
fn adhdp_learns_the_dare_without_a_and_b() {
    let (a, b) = test_plant();
    let exact = dare(a.as_ref(), b.as_ref(), eye(2).as_ref(), eye(1).as_ref()).unwrap();
    // greedy ADHDP from H = 0, L = 0 (not stabilizing: no stabilizing start is needed)
    let opts = QLearningOptions {
        update: QUpdate::Greedy { sweeps: 40 },
        batch: Some(12),
        ..Default::default()
    };
    let ql = run_q(opts, Mat::zeros(1, 2), 0.5, 12 * 20).unwrap();
    let p = ql.value_matrix().unwrap();
    assert!(max_abs_diff(p.as_ref(), exact.p.as_ref()) < 1e-9, "{:?}", p);
    assert!(max_abs_diff(ql.gain(), exact.k.as_ref()) < 1e-9);
    // the kernel is the model's: H_uu = R + B'PB
    let huu = 1.0 + exact.p[(1, 1)];
    assert!((ql.kernel()[(2, 2)] - huu).abs() < 1e-8);
}

#[test]
fn q_policy_iteration_converges_in_a_few_batches() {
    let (a, b) = test_plant();
    let exact = dare(a.as_ref(), b.as_ref(), eye(2).as_ref(), eye(1).as_ref()).unwrap();
    let opts = QLearningOptions {
        update: QUpdate::PolicyIteration,
        batch: Some(12),
        ..Default::default()
    };
    let ql = run_q(opts, mat![[-0.5, -1.0]], 0.5, 12 * 8).unwrap();
    assert!(max_abs_diff(ql.value_matrix().unwrap().as_ref(), exact.p.as_ref()) < 1e-9);
}

#[test]
fn q_learning_without_excitation_is_rank_deficient() {
    // no probing noise: u = L x exactly, so zbar(x, Lx) spans only the x-directions
    let opts = QLearningOptions {
        update: QUpdate::PolicyIteration,
        batch: Some(12),
        ..Default::default()
    };
    let e = run_q(opts, mat![[-0.5, -1.0]], 0.0, 12).unwrap_err();
    assert!(
        matches!(e, AdpError::RankDeficient { unknowns: 6, rank, .. } if rank < 6),
        "{e}"
    );
    // fewer samples than unknowns
    let opts = QLearningOptions {
        batch: Some(4),
        ..Default::default()
    };
    let e = run_q(opts, Mat::zeros(1, 2), 0.5, 4).unwrap_err();
    assert!(
        matches!(
            e,
            AdpError::RankDeficient {
                unknowns: 6,
                rows: 4,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn q_policy_iteration_detects_a_non_stabilizing_policy() {
    let opts = QLearningOptions {
        update: QUpdate::PolicyIteration,
        batch: Some(12),
        ..Default::default()
    };
    let e = run_q(opts, Mat::zeros(1, 2), 0.5, 12).unwrap_err();
    assert!(matches!(e, AdpError::NotPositiveDefinite { .. }), "{e}");
}

/// Runs IRL on the power plant; `reset_every` intervals the state jumps to a new point.
fn run_irl(
    update: IrlUpdate,
    k0: Mat<f64>,
    a: Mat<f64>,
    reset_every: Option<usize>,
    intervals: usize,
) -> Result<IrlLearner, AdpError> {
    let (_, b) = power_plant();
    let n = a.nrows();
    let (q, r) = (eye(n), eye(1));
    let mut irl = IrlLearner::new(
        b.as_ref(),
        r.as_ref(),
        k0.as_ref(),
        IrlOptions {
            update,
            ..Default::default()
        },
    )?;
    let mut plant = ContinuousLinearPlant::new(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &[0.0, 0.1, 0.0, 0.0],
    )?;
    let mut noise = ProbingNoise::new(1.0, 5);
    let mut x = vec![0.0; n];
    for i in 0..intervals {
        if reset_every.is_some_and(|e| i % e == 0) {
            noise.fill(&mut x);
            plant.reset(&x)?;
        }
        let x0 = plant.state().to_vec();
        let cost = plant.advance(irl.gain(), 0.1, 100)?;
        irl.observe(&x0, plant.state(), cost)?;
    }
    Ok(irl)
}

#[test]
fn irl_policy_iteration_learns_the_care_without_a() {
    let (a, _) = power_plant();
    let irl = run_irl(
        IrlUpdate::PolicyIteration,
        Mat::zeros(1, 4),
        a,
        Some(5),
        10 * 8,
    )
    .unwrap();
    assert_eq!(irl.updates(), 8);
    let err = max_abs_diff(irl.value_matrix(), scipy_care().as_ref());
    assert!(err < 1e-8, "err {err:e}");
}

#[test]
fn irl_on_one_settling_trajectory_is_rank_deficient() {
    // without re-excitation the state settles onto the slow closed-loop modes
    let (a, _) = power_plant();
    let e = run_irl(
        IrlUpdate::PolicyIteration,
        Mat::zeros(1, 4),
        a,
        None,
        10 * 40,
    )
    .unwrap_err();
    assert!(
        matches!(e, AdpError::RankDeficient { unknowns: 10, .. }),
        "{e}"
    );
}

#[test]
fn irl_policy_iteration_detects_a_non_stabilizing_policy() {
    // xdot = x + u under K = 0 is unstable: the "value" solving the integral Bellman equation
    // is P = -1/2 (from 2P + 1 = 0), which the learner reports instead of using
    let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
    let opts = IrlOptions {
        batch: Some(3),
        ..Default::default()
    };
    let mut irl = IrlLearner::new(b.as_ref(), r.as_ref(), mat![[0.0]].as_ref(), opts).unwrap();
    let mut plant =
        ContinuousLinearPlant::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &[1.0]).unwrap();
    let mut last = Ok(None);
    for _ in 0..3 {
        let x0 = plant.state().to_vec();
        let cost = plant.advance(irl.gain(), 0.1, 100).unwrap();
        last = irl.observe(&x0, plant.state(), cost);
    }
    assert!(
        matches!(last, Err(AdpError::NotPositiveDefinite { .. })),
        "{last:?}"
    );
}

#[test]
fn ct_hdp_converges_without_a_stabilizing_gain() {
    // xdot = x + u (unstable), Q = R = 1, P = 1 + sqrt 2; start from K = 0 (not stabilizing)
    let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
    let opts = IrlOptions {
        update: IrlUpdate::Greedy,
        batch: Some(2),
        ..Default::default()
    };
    let mut irl = IrlLearner::new(b.as_ref(), r.as_ref(), mat![[0.0]].as_ref(), opts).unwrap();
    let mut plant =
        ContinuousLinearPlant::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &[1.0]).unwrap();
    for _ in 0..400 {
        plant.reset(&[1.0]).unwrap();
        let cost = plant.advance(irl.gain(), 0.5, 100).unwrap();
        irl.observe(&[1.0], plant.state(), cost).unwrap();
    }
    let exact = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    assert!((irl.value_matrix()[(0, 0)] - exact.p[(0, 0)]).abs() < 1e-8);
}
