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

/// A control-affine model whose drift is given an integrator (`#[drift(integrator = rk4, dt =
/// 0.05)]`, `src/models/affine_discretised.rs`) is the discrete map of DDP too: its step and
/// every derivative equal those of the same pendulum declared in the plain continuous form,
/// its plain `step` integrates `f(x) + g(x) u`, and DDP's swing-up on it is the plain form's.
#[test]
fn a_discretised_control_affine_model_solves_as_its_plain_form() {
    use costate::ddp::{Options, Problem, Solver, WarmStart};
    use costate::model::{Dynamics, ParametricDynamics, SecondOrderDynamics};
    use costate_tests::{affine_swing, plain_swing};
    let (affine, plain) = (
        affine_swing::Swing { b: 0.3 },
        plain_swing::Swing { b: 0.3 },
    );
    assert_eq!(affine_swing::DT, plain_swing::DT);
    let mut rng = Rng(0x0bad_5eed_1234_5678);
    let opts = FdOptions::default();
    for _ in 0..100 {
        let (x, u, lam) = (
            rng.vector::<2>(2.0),
            rng.vector::<1>(3.0),
            rng.vector::<2>(1.0),
        );
        // still the hjb model: `f + g u` is the plain form's rate
        let xdot = ControlAffine::f(&affine, &x) + ControlAffine::g(&affine, &x) * u;
        let want = plain_swing::f(
            &plain_swing::State::from_vector(&x),
            &plain_swing::Control::from_vector(&u),
            &plain,
        );
        close(&xdot, &want.to_vector(), 1e-14, "f + g u");
        let (mut fx, mut fu, mut gx, mut gu) = (
            SMatrix::zeros(),
            SMatrix::zeros(),
            SMatrix::zeros(),
            SMatrix::zeros(),
        );
        // `hjb::ControlAffine` has a `linearize` of its own (at a point, for LQR)
        let next = Dynamics::linearize(&affine, &x, &u, &mut fx, &mut fu);
        close(
            &next,
            &plain.linearize(&x, &u, &mut gx, &mut gu),
            1e-13,
            "step",
        );
        close(&fx, &gx, 1e-13, "fx");
        close(&fu, &gu, 1e-13, "fu");
        let plain_step = affine_swing::step(
            &affine_swing::State::from_vector(&x),
            &affine_swing::Control::from_vector(&u),
            &affine,
        );
        close(&next, &plain_step.to_vector(), 1e-13, "the plain step");
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        let (mut kxx, mut kux, mut kuu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        affine.lambda_hessian(&x, &u, &lam, &mut hxx, &mut hux, &mut huu);
        plain.lambda_hessian(&x, &u, &lam, &mut kxx, &mut kux, &mut kuu);
        close(&hxx, &kxx, 1e-12, "hxx");
        close(&hux, &kux, 1e-12, "hux");
        close(&huu, &kuu, 1e-12, "huu");
        let (mut fp, mut gp) = (SMatrix::<f64, 2, 1>::zeros(), SMatrix::zeros());
        affine.parameter_jacobian(&x, &u, &mut fp);
        plain.parameter_jacobian(&x, &u, &mut gp);
        close(&fp, &gp, 1e-13, "fp");
        let r = check::dynamics(&affine, &x, &u, &opts).unwrap();
        assert!(r.ensure(1e-6).is_ok(), "{r}");
    }
    let horizon = 60;
    let solve = |model: &dyn Fn(&mut Solver<2, 1>) -> f64| {
        let mut solver = Solver::<2, 1>::new(horizon);
        let cost = model(&mut solver);
        (cost, solver.states().to_vec(), solver.controls().to_vec())
    };
    let x0 = SVector::zeros();
    let (ca, xa, ua) = solve(&|s| {
        let problem = Problem::new(&affine, &affine_swing::Effort, &affine_swing::Upright);
        let sol = s.ddp(&problem, &x0, WarmStart::Zero, &Options::default());
        sol.unwrap().ensure_converged().unwrap().cost
    });
    let (cp, xp, up) = solve(&|s| {
        let problem = Problem::new(&plain, &plain_swing::Effort, &plain_swing::Upright);
        let sol = s.ddp(&problem, &x0, WarmStart::Zero, &Options::default());
        sol.unwrap().ensure_converged().unwrap().cost
    });
    assert!((ca - cp).abs() <= 1e-10 * cp.abs(), "cost {ca} vs {cp}");
    for t in 0..horizon {
        close(&ua[t], &up[t], 1e-8, "controls");
        close(&xa[t + 1], &xp[t + 1], 1e-8, "states");
    }
    // the swing-up happened
    assert!(
        (xa[horizon][0] - std::f64::consts::PI).abs() < 0.1,
        "{}",
        xa[horizon]
    );
}
