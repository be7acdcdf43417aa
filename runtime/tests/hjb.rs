//! `costate::hjb`: exact basis gradients, policy iteration on a system with a known optimal
//! value, bounded controls, the fixed-final-time HJB against the Riccati differential equation.

use costate::adp::{AdpError, Setting, Status};
use costate::hjb::ControlAffine;
use costate::hjb::basis::{Basis, Monomials};
use costate::hjb::fixed_time::fixed_final_time;
use costate::hjb::policy_iteration::{HjbPiOptions, InputCost, control, policy_iteration};
use costate::hjb::systems::VamvoudakisLewis;
use costate::lqr::expm::expm;
use nalgebra::{SMatrix, SVector, vector};

fn grid(n: usize, r: f64) -> Vec<SVector<f64, 2>> {
    let h = 2.0 * r / (n - 1) as f64;
    (0..n)
        .flat_map(|i| (0..n).map(move |j| vector![-r + h * i as f64, -r + h * j as f64]))
        .collect()
}

#[test]
fn monomial_gradients_match_central_differences() {
    let b = Monomials::<3>::new(1, 4).unwrap();
    assert_eq!(b.len(), 3 + 6 + 10 + 15);
    let x = vector![0.7, -1.3, 0.4];
    let (mut p, mut g) = (
        vec![0.0; b.len()],
        vec![SVector::<f64, 3>::zeros(); b.len()],
    );
    b.eval(&x, &mut p, &mut g);
    let (mut pp, mut pm, mut gs) = (vec![0.0; b.len()], vec![0.0; b.len()], g.clone());
    for i in 0..3 {
        let mut e = SVector::<f64, 3>::zeros();
        e[i] = 1e-6;
        b.eval(&(x + e), &mut pp, &mut gs);
        b.eval(&(x - e), &mut pm, &mut gs);
        for k in 0..b.len() {
            let fd = (pp[k] - pm[k]) / 2e-6;
            assert!(
                (fd - g[k][i]).abs() < 1e-8 * (1.0 + fd.abs()),
                "k {k} i {i}"
            );
        }
    }
}

#[test]
fn policy_iteration_recovers_the_known_value_function() {
    let basis = Monomials::<2>::new(2, 4).unwrap();
    let s = policy_iteration(
        &VamvoudakisLewis,
        &basis,
        &InputCost::Quadratic(SMatrix::identity()),
        &grid(11, 1.0),
        |x| vector![-2.0 * x[1]],
        &HjbPiOptions::default(),
    )
    .unwrap();
    assert_eq!(s.status, Status::Converged);
    let mut exact = vec![0.0; basis.len()];
    exact[0] = 0.5;
    exact[2] = 1.0;
    let err = s
        .weights
        .iter()
        .zip(&exact)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(err < 1e-10, "max weight error {err:e}: {:?}", s.weights);
    assert!(s.history.last().unwrap().hjb_residual < 1e-10);
}

#[test]
fn policy_iteration_rejects_a_non_admissible_initial_policy() {
    // u = +2 x2 destabilises the origin (x2' ~ 10 x2 near 0): the "value" is not positive
    let basis = Monomials::<2>::new(2, 4).unwrap();
    let e = policy_iteration(
        &VamvoudakisLewis,
        &basis,
        &InputCost::Quadratic(SMatrix::identity()),
        &grid(11, 1.0),
        |x| vector![2.0 * x[1]],
        &HjbPiOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, AdpError::NotPositiveDefinite { .. }), "{e}");
    // too few samples for the basis
    let e = policy_iteration(
        &VamvoudakisLewis,
        &basis,
        &InputCost::Quadratic(SMatrix::identity()),
        &grid(3, 1.0),
        |x| vector![-2.0 * x[1]],
        &HjbPiOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, AdpError::RankDeficient { unknowns: 12, .. }),
        "{e}"
    );
}

/// Inverse-optimal bounded problem built here: xdot = -x + u, |u| < 1, W(u) = 2 int atanh,
/// Q(x) = 2x^2 + 2 ln cosh x. Then V* = x^2 and u* = -tanh x solve the HJB
/// (2x(-x) + Q - 2 ln cosh x + [W(u*) + 2x u*] with W(-tanh x) = 2x tanh x - 2 ln cosh x).
struct Bounded;
impl ControlAffine<1, 1> for Bounded {
    fn f(&self, x: &SVector<f64, 1>) -> SVector<f64, 1> {
        -x
    }
    fn g(&self, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn state_cost(&self, x: &SVector<f64, 1>) -> f64 {
        2.0 * x[0] * x[0] + 2.0 * x[0].cosh().ln()
    }
}

#[test]
fn bounded_control_policy_iteration_converges_and_respects_the_bound() {
    let basis = Monomials::<1>::new(2, 6).unwrap(); // x^2 .. x^6
    let samples: Vec<_> = (-20..=20).map(|i| vector![i as f64 * 0.1]).collect();
    let cost = InputCost::Bounded {
        r: vector![1.0],
        lambda: 1.0,
    };
    let s = policy_iteration(
        &Bounded,
        &basis,
        &cost,
        &samples,
        |_| vector![0.0],
        &HjbPiOptions::default(),
    )
    .unwrap();
    assert_eq!(s.status, Status::Converged);
    assert!((s.weights[0] - 1.0).abs() < 1e-10, "{:?}", s.weights);
    assert!(s.weights[1..].iter().all(|w| w.abs() < 1e-10));
    let (mut p, mut g) = (vec![0.0; 5], vec![SVector::<f64, 1>::zeros(); 5]);
    for x in [-50.0, -3.0, 0.5, 3.0, 50.0] {
        let u = control(
            &Bounded,
            &basis,
            &cost,
            &s.weights,
            &vector![x],
            &mut p,
            &mut g,
        )
        .unwrap();
        assert!(u[0].abs() < 1.0);
        // u* = -tanh x, from the weights (for |x| = 50, V' = 100: the bound is active)
        let exact = -f64::tanh(x);
        assert!((u[0] - exact).abs() < 1e-9, "x {x}: {} vs {exact}", u[0]);
    }
}

struct Linear;
impl ControlAffine<2, 1> for Linear {
    fn f(&self, x: &SVector<f64, 2>) -> SVector<f64, 2> {
        vector![x[1], -x[0] - 0.5 * x[1]]
    }
    fn g(&self, _: &SVector<f64, 2>) -> SMatrix<f64, 2, 1> {
        SMatrix::<f64, 2, 1>::new(0.0, 1.0)
    }
    fn state_cost(&self, x: &SVector<f64, 2>) -> f64 {
        x.norm_squared()
    }
}

#[test]
fn fixed_final_time_hjb_matches_the_riccati_differential_equation() {
    // psi = x' S x with S = diag(2, 1), tf = 2; reference P(t) = Y X^{-1} with
    // [X; Y] = expm(H (t - tf)) [I; S], H = [[A, -B R^-1 B'], [-Q, -A']] (helper lqr::expm)
    let basis = Monomials::<2>::new(2, 2).unwrap();
    let tf = 2.0;
    let s = fixed_final_time(
        &Linear,
        &basis,
        &SMatrix::identity(),
        &grid(5, 1.0),
        |x| 2.0 * x[0] * x[0] + x[1] * x[1],
        0.0,
        tf,
        400,
    )
    .unwrap();
    let h = faer::mat![
        [0.0, 1.0, 0.0, 0.0],
        [-1.0, -0.5, 0.0, -1.0],
        [-1.0, 0.0, 0.0, 1.0],
        [0.0, -1.0, -1.0, 0.5]
    ];
    for (i, t) in s.times.iter().enumerate().step_by(100) {
        let e = expm((&h * faer::Scale(t - tf)).as_ref()).unwrap();
        let init = faer::mat![[1.0, 0.0], [0.0, 1.0], [2.0, 0.0], [0.0, 1.0]];
        let xy = &e * &init;
        let x = nalgebra::Matrix2::new(xy[(0, 0)], xy[(0, 1)], xy[(1, 0)], xy[(1, 1)]);
        let y = nalgebra::Matrix2::new(xy[(2, 0)], xy[(2, 1)], xy[(3, 0)], xy[(3, 1)]);
        let p = y * x.try_inverse().unwrap();
        let w = &s.weights[i];
        let learned = [w[0], 0.5 * w[1], w[2]];
        let exact = [p[(0, 0)], p[(0, 1)], p[(1, 1)]];
        for k in 0..3 {
            assert!(
                (learned[k] - exact[k]).abs() < 1e-9,
                "t {t}: {learned:?} vs {exact:?}"
            );
        }
    }
}

#[test]
fn a_bad_argument_is_named_by_its_setting() {
    let e = Monomials::<2>::new(3, 1).unwrap_err();
    assert_eq!(
        e,
        AdpError::InvalidOption {
            option: Setting::Degrees,
            requirement: "min_degree must be <= max_degree",
        }
    );
    assert_eq!(
        e.to_string(),
        "invalid option `min_degree / max_degree`: min_degree must be <= max_degree"
    );
}
