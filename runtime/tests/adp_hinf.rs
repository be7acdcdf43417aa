//! The H-infinity zero-sum game: the GARE solver against SciPy, Q-learning without the system
//! matrices against the GARE, the L2-gain bound of the closed loop, and a gamma that is too
//! small.

use costate::adp::AdpError;
use costate::adp::hinf::{GareOptions, HinfQLearning, HinfQOptions, gare};
use costate::adp::linalg::max_abs_diff;
use costate::adp::plant::{DiscreteLinearPlant, ProbingNoise};
use faer::{Mat, mat};

/// Open-loop unstable test game (eigenvalues 1.0 +- 0.2i, |.| = 1.02).
fn game() -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    (
        mat![[1.1, 0.3], [-0.2, 0.9]],
        mat![[0.0], [1.0]],
        mat![[0.3], [0.2]],
    )
}

fn eye(n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 })
}

/// SciPy 1.x `solve_discrete_are(A, [B E], I, diag(1, -gamma^2))` at gamma = 2 (indefinite R
/// is allowed by its Schur method), and the stacked gains `-(Rt + Bt'PBt)^{-1} Bt'PA`.
const SCIPY_P: [[f64; 2]; 2] = [
    [12.795050886048555, 4.562173938565341],
    [4.562173938565341, 3.377835525139878],
];
const SCIPY_L: [f64; 2] = [-1.4094057777212419, -1.1875875200802493];
const SCIPY_K: [f64; 2] = [0.8938974735401148, 0.3866310652709246];

#[test]
fn gare_matches_scipy() {
    let (a, b, e) = game();
    let s = gare(
        a.as_ref(),
        b.as_ref(),
        e.as_ref(),
        eye(2).as_ref(),
        eye(1).as_ref(),
        2.0,
        &GareOptions::default(),
    )
    .unwrap();
    let p = Mat::from_fn(2, 2, |i, j| SCIPY_P[i][j]);
    assert!(max_abs_diff(s.p.as_ref(), p.as_ref()) < 1e-10, "{:?}", s.p);
    for j in 0..2 {
        assert!((s.l[(0, j)] - SCIPY_L[j]).abs() < 1e-10);
        assert!((s.k[(0, j)] - SCIPY_K[j]).abs() < 1e-10);
    }
    assert!(s.residual < 1e-13);
    assert!(s.newton_steps >= 1);
}

/// `max_theta |T_zw(e^{i theta})|` of `x+ = (A + BL) x + E w`, `z = (x, L x)` (Q = I, R = 1),
/// on a fine grid refined around the peak.
fn l2_gain(a: &Mat<f64>, b: &Mat<f64>, e: &Mat<f64>, l: &Mat<f64>) -> f64 {
    let ac = a + b * l;
    let eval = |th: f64| {
        // (zI - Ac)^{-1} E for 2x2 by the adjugate, complex z = e^{i th}
        let (zr, zi) = (th.cos(), th.sin());
        let (m00, m01, m10, m11) = (
            (zr - ac[(0, 0)], zi),
            (-ac[(0, 1)], 0.0),
            (-ac[(1, 0)], 0.0),
            (zr - ac[(1, 1)], zi),
        );
        let mul = |x: (f64, f64), y: (f64, f64)| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
        let det = {
            let p = mul(m00, m11);
            let q = mul(m01, m10);
            (p.0 - q.0, p.1 - q.1)
        };
        let dn = det.0 * det.0 + det.1 * det.1;
        let inv = |x: (f64, f64)| {
            (
                (x.0 * det.0 + x.1 * det.1) / dn,
                (x.1 * det.0 - x.0 * det.1) / dn,
            )
        };
        let (e0, e1) = (e[(0, 0)], e[(1, 0)]);
        let x0 = inv((m11.0 * e0 - m01.0 * e1, m11.1 * e0 - m01.1 * e1));
        let x1 = inv((-m10.0 * e0 + m00.0 * e1, -m10.1 * e0 + m00.1 * e1));
        let u = (
            l[(0, 0)] * x0.0 + l[(0, 1)] * x1.0,
            l[(0, 0)] * x0.1 + l[(0, 1)] * x1.1,
        );
        (x0.0 * x0.0 + x0.1 * x0.1 + x1.0 * x1.0 + x1.1 * x1.1 + u.0 * u.0 + u.1 * u.1).sqrt()
    };
    let n = 4000;
    let (mut best, mut arg) = (0.0, 0.0);
    for i in 0..=n {
        let th = std::f64::consts::PI * i as f64 / n as f64;
        let v = eval(th);
        if v > best {
            best = v;
            arg = th;
        }
    }
    let h = std::f64::consts::PI / n as f64;
    for i in 0..=200 {
        best = best.max(eval(arg - h + 2.0 * h * i as f64 / 200.0));
    }
    best
}

#[test]
fn hinf_q_learning_agrees_with_the_gare_and_meets_the_gain_bound() {
    let (a, b, e) = game();
    let gamma = 2.0;
    let exact = gare(
        a.as_ref(),
        b.as_ref(),
        e.as_ref(),
        eye(2).as_ref(),
        eye(1).as_ref(),
        gamma,
        &GareOptions::default(),
    )
    .unwrap();
    let opts = HinfQOptions {
        batch: Some(20),
        sweeps: 30,
        ..Default::default()
    };
    let mut ql = HinfQLearning::new(eye(2).as_ref(), eye(1).as_ref(), 1, gamma, opts).unwrap();
    let bw = Mat::from_fn(2, 2, |i, j| if j == 0 { b[(i, 0)] } else { e[(i, 0)] });
    let mut plant = DiscreteLinearPlant::new(a.as_ref(), bw.as_ref(), &[1.0, -0.5]).unwrap();
    let (mut nu, mut nw) = (ProbingNoise::new(0.5, 21), ProbingNoise::new(0.5, 22));
    for _ in 0..20 * 30 {
        let x = plant.state().to_vec();
        let (l, k) = (ql.control_gain(), ql.disturbance_gain());
        let u = l[(0, 0)] * x[0] + l[(0, 1)] * x[1] + nu.sample();
        let w = k[(0, 0)] * x[0] + k[(0, 1)] * x[1] + nw.sample();
        let xn = plant.step(&[u, w]).unwrap().to_vec();
        ql.observe(&x, &[u], &[w], &xn).unwrap();
    }
    let p = ql.value_matrix();
    assert!(
        max_abs_diff(p.as_ref(), exact.p.as_ref()) < 1e-6,
        "{:?} vs {:?}",
        p,
        exact.p
    );
    assert!(max_abs_diff(ql.control_gain(), exact.l.as_ref()) < 1e-6);
    assert!(max_abs_diff(ql.disturbance_gain(), exact.k.as_ref()) < 1e-6);
    let learned_l = ql.control_gain().to_owned();
    let g = l2_gain(&a, &b, &e, &learned_l);
    assert!(g < gamma, "closed-loop L2 gain {g} exceeds gamma");
    // and the plain LQR gain (gamma -> infinity) would not be the point: check the bound is
    // not met trivially by an unrelated gain (open loop is unstable, L = 0 has no finite gain)
    assert!(max_abs_diff(learned_l.as_ref(), Mat::<f64>::zeros(1, 2).as_ref()) > 0.5);
}

#[test]
fn gare_reports_a_gamma_below_the_attenuation_level() {
    let (a, b, e) = game();
    let err = gare(
        a.as_ref(),
        b.as_ref(),
        e.as_ref(),
        eye(2).as_ref(),
        eye(1).as_ref(),
        0.2,
        &GareOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, AdpError::GameNotSolvable { .. }), "{err}");
}

#[test]
fn hinf_q_learning_without_excitation_is_rank_deficient() {
    let mut ql = HinfQLearning::new(
        eye(2).as_ref(),
        eye(1).as_ref(),
        1,
        2.0,
        HinfQOptions::default(),
    )
    .unwrap();
    let (a, b, _) = game();
    let mut plant = DiscreteLinearPlant::new(a.as_ref(), b.as_ref(), &[1.0, -0.5]).unwrap();
    let mut last = Ok(None);
    for _ in 0..10 {
        let x = plant.state().to_vec();
        let xn = plant.step(&[0.0]).unwrap().to_vec();
        last = ql.observe(&x, &[0.0], &[0.0], &xn);
    }
    assert!(
        matches!(last, Err(AdpError::RankDeficient { unknowns: 10, .. })),
        "{last:?}"
    );
}
