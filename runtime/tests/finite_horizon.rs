//! The finite-horizon LQR, fixed-size (nalgebra) and faer versions, on the same tests: seed 000's
//! scalar table, a numpy KKT oracle with affine dynamics, cross terms and terminal cost, the
//! predicted cost, and Gaussian process noise not changing the gains.

mod common;

use common::{fixture, mat, vec};
use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate::lqr::finite_dense::{DenseFiniteHorizonLqr, DenseStage, DenseTerminal};
use costate::lqr::{LqrError, Operand};
use faer::{Col, Mat};
use nalgebra::{SMatrix, SVector};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

const N: usize = 4;
const M: usize = 2;

fn col(v: &[f64]) -> Col<f64> {
    Col::from_fn(v.len(), |i| v[i])
}

fn smat<const R: usize, const C: usize>(m: &Mat<f64>) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| m[(i, j)])
}

/// The fixture problem in both representations.
fn problem() -> (
    Vec<Stage<N, M>>,
    Terminal<N>,
    Vec<DenseStage>,
    DenseTerminal,
    serde_json::Value,
) {
    let d = fixture("finite_horizon.json");
    let mut fixed = Vec::new();
    let mut dense = Vec::new();
    for s in d["stages"].as_array().unwrap() {
        let (a, b, c) = (mat(&s["A"]), mat(&s["B"]), mat(&s["C"]));
        let (f, cc) = (vec(&s["f"]), vec(&s["c"]));
        let cxx = Mat::from_fn(N, N, |i, j| c[(i, j)]);
        let cxu = Mat::from_fn(N, M, |i, j| c[(i, N + j)]);
        let cuu = Mat::from_fn(M, M, |i, j| c[(N + i, N + j)]);
        fixed.push(Stage {
            a: smat(&a),
            b: smat(&b),
            f: SVector::from_fn(|i, _| f[i]),
            cxx: smat(&cxx),
            cxu: smat(&cxu),
            cuu: smat(&cuu),
            cx: SVector::from_fn(|i, _| cc[i]),
            cu: SVector::from_fn(|i, _| cc[N + i]),
        });
        dense.push(DenseStage {
            a,
            b,
            f: col(&f),
            cxx,
            cxu,
            cuu,
            cx: col(&cc[..N]),
            cu: col(&cc[N..]),
        });
    }
    let (vn, vx) = (mat(&d["VN"]), vec(&d["vN"]));
    let tf = Terminal {
        vxx: smat(&vn),
        vx: SVector::from_fn(|i, _| vx[i]),
    };
    let td = DenseTerminal {
        vxx: vn,
        vx: col(&vx),
    };
    (fixed, tf, dense, td, d)
}

#[test]
fn scalar_table_of_seed_000_both_versions() {
    let table = fixture("scalar_lqr.json");
    let (p_ref, k_ref) = (vec(&table["table_P"]), vec(&table["table_K"]));
    let one = SMatrix::<f64, 1, 1>::new(1.0);
    // t = 1..9 are the stages, t = 10 the terminal (P_10 = Q, K_10 = 0).
    let stages = vec![Stage::lti(one, one, one, one); 9];
    let mut f = FiniteHorizonLqr::<1, 1>::new(9);
    f.backward(&stages, &Terminal::quadratic(one)).unwrap();
    let dstages = vec![
        DenseStage::lti(
            Mat::identity(1, 1),
            Mat::identity(1, 1),
            Mat::identity(1, 1),
            Mat::identity(1, 1)
        );
        9
    ];
    let mut d = DenseFiniteHorizonLqr::new(1, 1, 9);
    d.backward(
        &dstages,
        &DenseTerminal {
            vxx: Mat::identity(1, 1),
            vx: Col::zeros(1),
        },
    )
    .unwrap();
    for t in 0..10 {
        let (pf, pd) = (f.value_hessians()[t][(0, 0)], d.value_hessians()[t][(0, 0)]);
        let (kf, kd) = if t < 9 {
            (f.gains()[t][(0, 0)], d.gains()[t][(0, 0)])
        } else {
            (0.0, 0.0)
        };
        let round = |x: f64| (x * 1e4).round() / 1e4;
        assert_eq!(round(pf), p_ref[t], "P at t = {}", t + 1);
        assert_eq!(round(kf), k_ref[t], "K at t = {}", t + 1);
        assert!((pf - pd).abs() < 1e-15 && (kf - kd).abs() < 1e-15);
    }
}

#[test]
fn matches_the_numpy_kkt_oracle_both_versions() {
    let (fixed, tf, dense, td, d) = problem();
    let h = fixed.len();
    let x0 = vec(&d["x0"]);
    let cost_ref = d["cost"].as_f64().unwrap();
    // fixed size
    let mut f = FiniteHorizonLqr::<N, M>::new(h);
    f.backward(&fixed, &tf).unwrap();
    let x0s = SVector::<f64, N>::from_column_slice(&x0);
    let mut xs = vec![SVector::zeros(); h + 1];
    let mut us = vec![SVector::zeros(); h];
    let cf = f.rollout(&fixed, &tf, &x0s, &mut xs, &mut us).unwrap();
    assert!(
        (cf - cost_ref).abs() < 1e-10 * cost_ref.abs().max(1.0),
        "{cf} vs {cost_ref}"
    );
    assert!((f.cost_to_go(0, &x0s) - cost_ref).abs() < 1e-10 * cost_ref.abs().max(1.0));
    for t in 0..h {
        let ur = vec(&d["us"][t]);
        for i in 0..M {
            assert!(
                (us[t][i] - ur[i]).abs() < 1e-9,
                "u_{t}[{i}]: {} vs {}",
                us[t][i],
                ur[i]
            );
        }
    }
    // faer
    let mut g = DenseFiniteHorizonLqr::new(N, M, h);
    g.backward(&dense, &td).unwrap();
    let mut xd = vec![Col::zeros(N); h + 1];
    let mut ud = vec![Col::zeros(M); h];
    let cd = g.rollout(&dense, &td, &col(&x0), &mut xd, &mut ud).unwrap();
    assert!((cd - cost_ref).abs() < 1e-10 * cost_ref.abs().max(1.0));
    assert!((g.cost_to_go(0, &col(&x0)) - cost_ref).abs() < 1e-10 * cost_ref.abs().max(1.0));
    for t in 0..=h {
        let xr = vec(&d["xs"][t]);
        for i in 0..N {
            assert!((xd[t][i] - xr[i]).abs() < 1e-9 && (xs[t][i] - xr[i]).abs() < 1e-9);
        }
    }
    for t in 0..h {
        for i in 0..M {
            assert!((g.feedforwards()[t][i] - f.feedforwards()[t][i]).abs() < 1e-11);
            for j in 0..N {
                assert!((g.gains()[t][(i, j)] - f.gains()[t][(i, j)]).abs() < 1e-11);
            }
        }
    }
}

#[test]
fn gaussian_process_noise_does_not_change_the_gains() {
    // Seed 000: x+ = A x + B u + ε. The gains of the expected-cost problem equal the noise-free
    // ones; check it by estimating, from noisy samples, the optimal stage-0 gain of the
    // one-step-ahead problem: regress the cost of random (x, u) on their quadratic features and
    // minimise over u. With noise the fitted K matches the noise-free K (up to sampling error),
    // while the value offset E[ε'Pε] shows up only in the constant.
    let one = SMatrix::<f64, 1, 1>::new(1.0);
    let mut lqr = FiniteHorizonLqr::<1, 1>::new(1);
    lqr.backward(&[Stage::lti(one, one, one, one)], &Terminal::quadratic(one))
        .unwrap();
    let k_exact = lqr.gains()[0][(0, 0)]; // -0.5
    let mut rng = StdRng::seed_from_u64(7);
    let sigma = 0.5;
    // features: x², xu, u², 1  (least squares by normal equations)
    let mut ata = nalgebra::Matrix4::<f64>::zeros();
    let mut atb = nalgebra::Vector4::<f64>::zeros();
    for _ in 0..20_000 {
        let x = 2.0 * Distribution::<f64>::sample(&StandardNormal, &mut rng);
        let u = 2.0 * Distribution::<f64>::sample(&StandardNormal, &mut rng);
        let e: f64 = StandardNormal.sample(&mut rng);
        let xn = x + u + sigma * e;
        let c = 0.5 * x * x + 0.5 * u * u + 0.5 * xn * xn;
        let phi = nalgebra::Vector4::new(x * x, x * u, u * u, 1.0);
        ata += phi * phi.transpose();
        atb += phi * c;
    }
    let w = ata.lu().solve(&atb).unwrap();
    let k_fit = -w[1] / (2.0 * w[2]);
    assert!(
        (k_fit - k_exact).abs() < 0.01,
        "fitted {k_fit} vs exact {k_exact}"
    );
    assert!(
        (w[3] - 0.5 * sigma * sigma).abs() < 0.02,
        "offset {} vs {}",
        w[3],
        0.5 * sigma * sigma
    );
    // and in closed loop: the same gains are optimal under noise (perturbing them costs more)
    let stages = vec![Stage::lti(SMatrix::<f64, 1, 1>::new(1.0), one, one, one); 20];
    let mut lqr = FiniteHorizonLqr::<1, 1>::new(20);
    lqr.backward(&stages, &Terminal::quadratic(one)).unwrap();
    let mean_cost = |scale: f64| {
        let mut rng = StdRng::seed_from_u64(11);
        let mut total = 0.0;
        for _ in 0..4000 {
            let mut x: f64 = 1.0;
            for t in 0..20 {
                let u = scale * lqr.gains()[t][(0, 0)] * x;
                total += 0.5 * x * x + 0.5 * u * u;
                let e: f64 = StandardNormal.sample(&mut rng);
                x = x + u + sigma * e;
            }
            total += 0.5 * x * x;
        }
        total / 4000.0
    };
    let (c0, cm, cp) = (mean_cost(1.0), mean_cost(0.8), mean_cost(1.2));
    assert!(c0 < cm && c0 < cp, "{c0} {cm} {cp}");
}

#[test]
fn errors_both_versions() {
    let one = SMatrix::<f64, 1, 1>::new(1.0);
    let mut f = FiniteHorizonLqr::<1, 1>::new(2);
    let neg = Stage::lti(one, one, one, -one * 10.0);
    let e = f
        .backward(
            &[Stage::lti(one, one, one, one), neg],
            &Terminal::quadratic(one),
        )
        .unwrap_err();
    assert_eq!(e, LqrError::QuuNotPositiveDefinite { stage: 1 });
    let e = f
        .backward(&[Stage::lti(one, one, one, one)], &Terminal::quadratic(one))
        .unwrap_err();
    assert_eq!(
        e,
        LqrError::HorizonMismatch {
            expected: 2,
            got: 1
        }
    );
    let mut nan = Stage::lti(one, one, one, one);
    nan.f[0] = f64::NAN;
    assert!(matches!(
        f.backward(&[nan, nan], &Terminal::quadratic(one)),
        Err(LqrError::NonFinite { .. })
    ));

    let i1 = || Mat::<f64>::identity(1, 1);
    let mut d = DenseFiniteHorizonLqr::new(1, 1, 2);
    let term = DenseTerminal {
        vxx: i1(),
        vx: Col::zeros(1),
    };
    let mut bad = DenseStage::lti(i1(), i1(), i1(), i1());
    bad.cuu[(0, 0)] = -10.0;
    let e = d
        .backward(&[DenseStage::lti(i1(), i1(), i1(), i1()), bad], &term)
        .unwrap_err();
    assert_eq!(e, LqrError::QuuNotPositiveDefinite { stage: 1 });
    let wrong = DenseStage::lti(i1(), Mat::zeros(1, 2), i1(), i1());
    let e = d
        .backward(&[DenseStage::lti(i1(), i1(), i1(), i1()), wrong], &term)
        .unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::DimensionMismatch {
                what: Operand::StageB { stage: 1 },
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "dimension mismatch: stage 1: B is 1x2, expected 1x1"
    );
    let mut nan = DenseStage::lti(i1(), i1(), i1(), i1());
    nan.a[(0, 0)] = f64::INFINITY;
    assert!(matches!(
        d.backward(&[nan.clone(), nan], &term),
        Err(LqrError::NonFinite {
            what: Operand::StageA { stage: 1 },
            row: 0,
            col: 0,
        })
    ));
}
