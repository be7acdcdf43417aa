//! The HJB problem of `examples/hjb_nonlinear.rs` on the system and basis declared through
//! `#[costate::model]` (`models::vamvoudakis_lewis`): the macro's system is the hand-written
//! `hjb::systems::VamvoudakisLewis`, its basis the runtime's `Monomials`, its Jacobians and
//! basis gradients equal central differences of the plain functions at 100 random points,
//! policy iteration reaches the exact weights to 1e-10, and the CARE of the macro's
//! linearisation at the origin gives the exact value's quadratic form.

use costate::hjb::basis::{Basis, Monomials as HandWritten};
use costate::hjb::policy_iteration::{HjbPiOptions, policy_iteration};
use costate::hjb::systems::VamvoudakisLewis;
use costate::hjb::{ControlAffine, ControlAffineJacobians};
use costate::lqr::{ToNalgebra, care};
use costate::model::check::{self, FdOptions};
use costate::nalgebra::{SMatrix, SVector};
use costate_examples::models::vamvoudakis_lewis::{self as vl, Model, Monomials, State};
use costate_examples::problems::{HJB_INPUT_COST, hjb_initial_policy, hjb_samples};

/// A deterministic xorshift64 generator of points in `[-2, 2]^2`.
struct Rng(u64);

impl Rng {
    fn point(&mut self) -> SVector<f64, 2> {
        SVector::from_fn(|_, _| {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            4.0 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 2.0
        })
    }
}

const POINTS: usize = 100;

/// Central differences of `f` at `x` (`check`'s step), a column per state.
fn differences<const M: usize>(
    x: &SVector<f64, 2>,
    f: impl Fn(&SVector<f64, 2>) -> SVector<f64, M>,
) -> SMatrix<f64, M, 2> {
    check::central_jacobian(x, &FdOptions::default(), f)
}

/// `|a - b| <= tol (1 + |b|)` entrywise.
fn close<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
    tol: f64,
    what: &str,
) {
    for ((i, x), y) in a.iter().enumerate().zip(b.iter()) {
        assert!(
            (x - y).abs() <= tol * (1.0 + y.abs()),
            "{what} [{i}]: {x} vs {y}"
        );
    }
}

fn state(x: &SVector<f64, 2>) -> State {
    State::from_vector(x)
}

/// The plain functions the macro keeps (the user's own code, compiled by rustc).
fn plain_f(x: &SVector<f64, 2>) -> SVector<f64, 2> {
    vl::f(&state(x)).to_vector()
}

fn plain_g(x: &SVector<f64, 2>, j: usize) -> SVector<f64, 2> {
    let g = vl::g(&state(x));
    SVector::from([g[0][j], g[1][j]])
}

fn plain_phi(x: &SVector<f64, 2>) -> SVector<f64, 12> {
    SVector::from(vl::monomials(&state(x)))
}

#[test]
fn the_macros_system_and_basis_are_the_hand_written_ones() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let hand = HandWritten::<2>::new(2, 4).unwrap();
    assert_eq!((Monomials.len(), Monomials::LEN), (hand.len(), 12));
    let (mut p1, mut p2) = (vec![0.0; 12], vec![0.0; 12]);
    let (mut g1, mut g2) = (vec![SVector::zeros(); 12], vec![SVector::zeros(); 12]);
    for _ in 0..POINTS {
        let x = rng.point();
        close(&Model.f(&x), &VamvoudakisLewis.f(&x), 1e-15, "f");
        close(&Model.g(&x), &VamvoudakisLewis.g(&x), 1e-15, "g");
        let (q, q_ref) = (Model.state_cost(&x), VamvoudakisLewis.state_cost(&x));
        assert!((q - q_ref).abs() <= 1e-15 * q_ref, "{q} vs {q_ref}");
        Monomials.eval(&x, &mut p1, &mut g1);
        hand.eval(&x, &mut p2, &mut g2);
        for k in 0..12 {
            assert!(
                (p1[k] - p2[k]).abs() <= 1e-14 * (1.0 + p2[k].abs()),
                "phi {k}"
            );
            close(&g1[k], &g2[k], 1e-14, "grad phi");
        }
    }
}

#[test]
fn jacobians_and_basis_gradients_match_central_differences() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut phi, mut grad) = (vec![0.0; 12], vec![SVector::zeros(); 12]);
    for _ in 0..POINTS {
        let x = rng.point();
        close(&Model.f(&x), &plain_f(&x), 1e-14, "f vs plain f");
        close(
            &Model.drift_jacobian(&x),
            &differences(&x, plain_f),
            1e-6,
            "df/dx",
        );
        let gx = Model.gain_jacobians(&x);
        close(&gx[0], &differences(&x, |x| plain_g(x, 0)), 1e-6, "dg/dx");
        Monomials.eval(&x, &mut phi, &mut grad);
        close(
            &SVector::from_column_slice(&phi),
            &plain_phi(&x),
            1e-14,
            "phi vs plain",
        );
        let d = differences(&x, plain_phi);
        for (k, g) in grad.iter().enumerate() {
            close(&g.transpose(), &d.row(k).into_owned(), 1e-6, "grad phi");
        }
    }
}

#[test]
fn linearize_adds_the_gain_jacobians_times_the_input() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for _ in 0..POINTS {
        let (x, u) = (rng.point(), SVector::<f64, 1>::new(rng.point()[0]));
        let (a, b) = Model.linearize(&x, &u);
        let xdot = |x: &SVector<f64, 2>| plain_f(x) + plain_g(x, 0) * u[0];
        close(&a, &differences(&x, xdot), 1e-6, "A");
        close(&b, &Model.g(&x), 0.0, "B");
    }
}

#[test]
fn policy_iteration_reaches_the_exact_weights() {
    let (samples, options) = (hjb_samples(), HjbPiOptions::default());
    let policy = hjb_initial_policy;
    let s = policy_iteration(
        &Model,
        &Monomials,
        &HJB_INPUT_COST,
        &samples,
        policy,
        &options,
    );
    let s = s.unwrap();
    let mut exact = [0.0; 12];
    exact[0] = 0.5;
    exact[2] = 1.0;
    let err = s
        .weights
        .iter()
        .zip(exact)
        .fold(0.0f64, |m, (w, e)| m.max((w - e).abs()));
    assert!(err < 1e-10, "weights {:?}, max error {err}", s.weights);
}

#[test]
fn the_care_of_the_linearisation_is_the_exact_values_quadratic_form() {
    // Near the origin the HJB is the CARE of the linearisation; V* = x1^2 / 2 + x2^2 is
    // quadratic, so P = diag(1/2, 1) exactly.
    let (a, b) = Model.linearize(&SVector::zeros(), &SVector::zeros());
    let s = care(
        a,
        b,
        SMatrix::<f64, 2, 2>::identity(),
        SMatrix::<f64, 1, 1>::new(1.0),
    )
    .unwrap();
    let p: SMatrix<f64, 2, 2> = s.p.to_smatrix().unwrap();
    close(
        &p,
        &SMatrix::<f64, 2, 2>::new(0.5, 0.0, 0.0, 1.0),
        1e-12,
        "P",
    );
}
