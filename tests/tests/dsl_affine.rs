//! A control-affine model with two controls and run-time parameters
//! (`src/models/quadrotor_affine.rs`): `f + g u` is Tedrake's planar quadrotor, and the
//! macro's `df/dx`, `dg_j/dx` (both columns) and basis gradients equal central differences of
//! the plain functions at 100 random points, at non-default parameters; a basis declared
//! beside `#[dynamics]` (the tests' pendulum) against its gradient in closed form.

use costate::hjb::basis::Basis;
use costate::hjb::{ControlAffine, ControlAffineJacobians};
use costate::model::check::{self, FdOptions};
use costate::nalgebra::{SMatrix, SVector};
use costate_tests::quadrotor_affine::{self as qa, QuadrotorAffine, State};

/// A deterministic xorshift64 generator of uniform numbers in `[-scale, scale]`.
struct Rng(u64);

impl Rng {
    fn vector<const N: usize>(&mut self, scale: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            scale * (2.0 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 1.0)
        })
    }
}

/// Central differences of `f` at `x` (`check`'s step), a column per state.
fn differences<const M: usize>(
    x: &SVector<f64, 6>,
    f: impl Fn(&SVector<f64, 6>) -> SVector<f64, M>,
) -> SMatrix<f64, M, 6> {
    check::central_jacobian(x, &FdOptions::default(), f)
}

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

const MODEL: QuadrotorAffine = QuadrotorAffine {
    m: 0.7,
    inertia: 0.006,
    l: 0.3,
};

#[test]
fn f_plus_g_u_is_tedrakes_quadrotor() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for _ in 0..100 {
        let (x, u) = (rng.vector::<6>(3.0), rng.vector::<2>(4.0));
        let xdot = MODEL.f(&x) + MODEL.g(&x) * u;
        let (s, c) = x[2].sin_cos();
        let want = SVector::<f64, 6>::from([
            x[3],
            x[4],
            x[5],
            -(u[0] + u[1]) * s / MODEL.m,
            (u[0] + u[1]) * c / MODEL.m - qa::G,
            MODEL.l * (u[0] - u[1]) / MODEL.inertia,
        ]);
        close(&xdot, &want, 1e-14, "xdot");
        let q = MODEL.state_cost(&x);
        let q_plain = qa::q(&State::from_vector(&x), &MODEL);
        assert!((q - q_plain).abs() <= 1e-14 * q_plain.abs());
    }
}

#[test]
fn jacobians_match_central_differences_of_the_plain_functions() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let plain_g = |x: &SVector<f64, 6>, j: usize| {
        let g = qa::g(&State::from_vector(x), &MODEL);
        SVector::<f64, 6>::from_fn(|i, _| g[i][j])
    };
    let plain_f = |x: &SVector<f64, 6>| qa::f(&State::from_vector(x)).to_vector();
    let plain_phi = |x: &SVector<f64, 6>| SVector::from(qa::attitude(&State::from_vector(x)));
    let (mut phi, mut grad) = ([0.0; 3], [SVector::zeros(); 3]);
    for _ in 0..100 {
        let x = rng.vector::<6>(3.0);
        close(
            &MODEL.drift_jacobian(&x),
            &differences(&x, plain_f),
            1e-6,
            "df/dx",
        );
        let gx = MODEL.gain_jacobians(&x);
        for (j, gj) in gx.iter().enumerate() {
            close(gj, &differences(&x, |x| plain_g(x, j)), 1e-6, "dg_j/dx");
        }
        qa::Attitude.eval(&x, &mut phi, &mut grad);
        close(&SVector::from(phi), &plain_phi(&x), 1e-15, "phi");
        let d = differences(&x, plain_phi);
        for (k, g) in grad.iter().enumerate() {
            close(&g.transpose(), &d.row(k).into_owned(), 1e-6, "grad phi");
        }
    }
    assert_eq!((qa::Attitude.len(), qa::Attitude::LEN), (3, 3));
}

#[test]
fn short_output_slices_are_filled_as_far_as_they_go() {
    // `Basis::eval` writes into the caller's slices: shorter ones take a prefix, no panic
    let x = SVector::<f64, 6>::from([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let (mut phi, mut grad) = ([0.0; 1], [SVector::zeros(); 2]);
    qa::Attitude.eval(&x, &mut phi, &mut grad);
    assert_eq!(phi[0], 0.3f64.powi(2));
    assert_eq!(grad[1][3], 0.3);
}

#[test]
fn a_basis_beside_dynamics_has_its_exact_gradient() {
    use costate_tests::pendulum::Energy;
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let (mut phi, mut grad) = ([0.0; 2], [SVector::zeros(); 2]);
    for _ in 0..100 {
        let x = rng.vector::<2>(4.0);
        Energy.eval(&x, &mut phi, &mut grad);
        let (s, c) = x[0].sin_cos();
        // within rounding: the fused build's cosine is libm's, not the platform's
        close(
            &SVector::from(phi),
            &SVector::from([1.0 - c, x[1] * x[1]]),
            1e-15,
            "phi",
        );
        close(&grad[0], &SVector::from([s, 0.0]), 1e-15, "grad (1 - cos)");
        close(
            &grad[1],
            &SVector::from([0.0, 2.0 * x[1]]),
            1e-15,
            "grad omega^2",
        );
    }
}
