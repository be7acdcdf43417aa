//! Kalman filter against the dual DARE, and LQG against LQR on raw measurements on a noisy
//! double integrator (fixed seed).

use costate::lqr::fixed::dlqr;
use costate::lqr::kalman::{KalmanFilter, Lqg, set_point, steady_state_kalman};
use costate::lqr::{LqrError, Operand};
use nalgebra::{Matrix1, Matrix2, Matrix2x1, SMatrix, Vector1, Vector2};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

const DT: f64 = 0.1;

fn plant() -> (Matrix2<f64>, Matrix2x1<f64>) {
    (
        Matrix2::new(1.0, DT, 0.0, 1.0),
        Matrix2x1::new(0.5 * DT * DT, DT),
    )
}

fn gauss(rng: &mut StdRng) -> f64 {
    Distribution::<f64>::sample(&StandardNormal, rng)
}

#[test]
fn filter_covariance_converges_to_the_dual_dare() {
    let (a, b) = plant();
    let c = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let w = Matrix2::new(1e-3, 0.0, 0.0, 1e-2);
    let v = SMatrix::<f64, 1, 1>::new(0.25);
    let ss = steady_state_kalman(&a, &c, &w, &v).unwrap();
    assert!(ss.residual < 1e-13);
    let mut kf =
        KalmanFilter::<2, 1, 1>::new(a, b, c, w, v, Vector2::zeros(), Matrix2::identity() * 10.0)
            .unwrap();
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..2000 {
        kf.predict(&Vector1::new(0.0));
        kf.update(&Vector1::new(gauss(&mut rng))).unwrap();
    }
    kf.predict(&Vector1::new(0.0)); // the DARE gives the prior covariance
    let err = (kf.covariance() - ss.p).norm() / ss.p.norm();
    assert!(err < 1e-10, "{err}");
}

#[test]
fn bad_noise_covariances_are_named() {
    let (a, b) = plant();
    let c = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let (w, p0) = (Matrix2::identity(), Matrix2::identity());
    let filter = |w: Matrix2<f64>, v: f64| {
        KalmanFilter::<2, 1, 1>::new(a, b, c, w, Matrix1::new(v), Vector2::zeros(), p0).unwrap_err()
    };
    let e = filter(w, 0.0);
    assert_eq!(e, LqrError::Singular { what: Operand::V });
    assert_eq!(
        e.to_string(),
        "V (measurement noise covariance) is numerically singular"
    );
    let mut wn = w;
    wn[(1, 0)] = f64::INFINITY;
    let e = filter(wn, 1.0);
    assert_eq!(
        e,
        LqrError::NonFinite {
            what: Operand::W,
            row: 1,
            col: 0
        }
    );
    assert_eq!(
        e.to_string(),
        "non-finite input: W (process noise covariance) has a NaN or infinite entry at (1, 0)"
    );
}

/// Mean closed-loop cost of the noisy double integrator under a policy that sees only y.
fn closed_loop_cost(mut policy: impl FnMut(usize, &Vector2<f64>) -> f64, seed: u64) -> f64 {
    let (a, b) = plant();
    let (sw, sv) = (0.02, 0.3);
    let mut rng = StdRng::seed_from_u64(seed);
    let mut total = 0.0;
    let runs = 200;
    for _ in 0..runs {
        let mut x = Vector2::new(1.0, 0.0);
        for t in 0..200 {
            let y = x + Vector2::new(sv * gauss(&mut rng), sv * gauss(&mut rng));
            let u = policy(t, &y);
            total += x.dot(&x) + 0.1 * u * u;
            x = a * x + b * u + Vector2::new(sw * DT * gauss(&mut rng), sw * gauss(&mut rng));
        }
    }
    total / runs as f64
}

#[test]
fn lqg_beats_lqr_on_raw_measurements() {
    let (a, b) = plant();
    let (q, r) = (Matrix2::identity(), SMatrix::<f64, 1, 1>::new(0.1));
    let (sw, sv) = (0.02, 0.3);
    let w = Matrix2::new((sw * DT) * (sw * DT), 0.0, 0.0, sw * sw);
    let v = Matrix2::identity() * (sv * sv);
    let lqr = dlqr(&a, &b, &q, &r).unwrap();
    let raw = closed_loop_cost(|_, y| lqr.control(y)[0], 42);
    let fresh_lqg = Lqg::<2, 1, 2>::new(
        a,
        b,
        Matrix2::identity(),
        q,
        r,
        w,
        v,
        Vector2::new(1.0, 0.0),
        Matrix2::identity() * 0.1,
    )
    .unwrap();
    let mut fresh = fresh_lqg.clone();
    let mut lqg = fresh_lqg.clone();
    let lqg_cost = closed_loop_cost(
        |t, y| {
            if t == 0 {
                lqg = fresh_lqg.clone(); // each run starts from the prior
            }
            lqg.step(y).unwrap()[0]
        },
        42,
    );
    println!("closed-loop cost: LQG {lqg_cost:.4}, LQR on raw measurements {raw:.4}");
    // same LQR gain in both (separation principle)
    assert_eq!(lqg.k, -lqr.k_matlab);
    assert!(
        lqg_cost < 0.9 * raw,
        "LQG {lqg_cost} vs LQR on raw measurements {raw}"
    );
    // tracking: hold position 0.5 at rest
    let (xr, ur) = set_point(
        &a,
        &b,
        &SMatrix::<f64, 1, 2>::new(1.0, 0.0),
        &Vector1::new(0.5),
    )
    .unwrap();
    fresh.track(xr, ur);
    let mut x = Vector2::new(0.0, 0.0);
    for _ in 0..300 {
        let u = fresh.step(&x).unwrap();
        x = a * x + b * u;
    }
    assert!((x[0] - 0.5).abs() < 1e-6 && x[1].abs() < 1e-6, "{x:?}");
}
