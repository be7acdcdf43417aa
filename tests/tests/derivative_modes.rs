//! The two derivative modes of continuous dynamics (`derivatives = unrolled`: the unrolled
//! integrator step differentiated symbolically; `= stages`: the ODE's derivatives with
//! sensitivities through the stages at run time, `costate::model::ode`) give the same step,
//! Jacobians, lambda-Hessian and parameter Jacobian, to 1e-12 relative, on the cart-pole, the
//! 2-link arm and the 2-link chain (RK4), the pendulum (semi-implicit Euler) and the cart-pole
//! by explicit Euler; and the stage-mode models' derivatives equal central
//! differences of the plain f64 `step` the macro keeps (the user's code compiled by rustc),
//! also for the 3-link chain, whose unrolled mode is too slow to expand in a default test run.

use costate::model::check::{self, FdOptions};
use costate::model::ode::ParametricOde;
use costate::model::{Dynamics, Parameters, ParametricDynamics, SecondOrderDynamics};
use costate::nalgebra::{SMatrix, SVector};
use costate_tests::modes::{
    arm2_stages, arm2_unrolled, cartpole_euler_stages, cartpole_euler_unrolled, cartpole_stages,
    cartpole_unrolled, chain_stages, chain_unrolled, chain3, pendulum_stages, pendulum_unrolled,
};

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn vector<const N: usize>(&mut self, lo: f64, hi: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let r = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            lo + (hi - lo) * (r as f64 / (1u64 << 53) as f64)
        })
    }
}

const POINTS: usize = 100;

/// `|a - b| <= tol max(1, max |b|)` entrywise: relative to the block's scale.
fn close<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
    tol: f64,
    what: &str,
) {
    let scale = b.amax().max(1.0);
    for i in 0..R {
        for j in 0..C {
            let (x, y) = (a[(i, j)], b[(i, j)]);
            assert!(
                (x - y).abs() <= tol * scale,
                "{what} ({i}, {j}): {x} vs {y}"
            );
        }
    }
}

/// The stage-mode model `a` and the unrolled `b` agree at `POINTS` random points.
fn same_derivatives<A, B, const NX: usize, const NU: usize>(
    a: &A,
    b: &B,
    name: &str,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
) where
    A: SecondOrderDynamics<NX, NU>,
    B: SecondOrderDynamics<NX, NU>,
{
    let mut rng = Rng(0x005e_ed0f_5a9e_0001);
    for _ in 0..POINTS {
        let (x, u) = sample(&mut rng);
        let lambda: SVector<f64, NX> = rng.vector(-1.0, 1.0);
        close(
            &a.step(&x, &u),
            &b.step(&x, &u),
            1e-12,
            &format!("{name} step"),
        );
        let (mut fx, mut fu, mut gx, mut gu) = (
            SMatrix::zeros(),
            SMatrix::zeros(),
            SMatrix::zeros(),
            SMatrix::zeros(),
        );
        let next = a.linearize(&x, &u, &mut fx, &mut fu);
        close(&next, &b.linearize(&x, &u, &mut gx, &mut gu), 1e-12, name);
        close(&fx, &gx, 1e-12, &format!("{name} fx"));
        close(&fu, &gu, 1e-12, &format!("{name} fu"));
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        let (mut kxx, mut kux, mut kuu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        a.lambda_hessian(&x, &u, &lambda, &mut hxx, &mut hux, &mut huu);
        b.lambda_hessian(&x, &u, &lambda, &mut kxx, &mut kux, &mut kuu);
        close(&hxx, &kxx, 1e-12, &format!("{name} hxx"));
        close(&hux, &kux, 1e-12, &format!("{name} hux"));
        close(&huu, &kuu, 1e-12, &format!("{name} huu"));
    }
}

/// `model`'s step is the plain f64 step, and its Jacobians and lambda-Hessian equal central
/// differences of it (through `costate::model::check`, with differences of the plain step
/// for the first order).
fn matches_the_plain_step<M, const NX: usize, const NU: usize>(
    model: &M,
    plain: impl Fn(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
    name: &str,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
) where
    M: SecondOrderDynamics<NX, NU>,
{
    matches_the_plain_step_with(model, plain, name, sample, FdOptions::default());
}

/// [`matches_the_plain_step`] with the difference step of `opts`.
fn matches_the_plain_step_with<M, const NX: usize, const NU: usize>(
    model: &M,
    plain: impl Fn(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
    name: &str,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
    opts: FdOptions,
) where
    M: SecondOrderDynamics<NX, NU>,
{
    /// The plain step as a model, so the checker differences the user's own code.
    struct Plain<F>(F);
    impl<F, const NX: usize, const NU: usize> Dynamics<NX, NU> for Plain<F>
    where
        F: Fn(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
    {
        fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
            (self.0)(x, u)
        }
        fn linearize(
            &self,
            x: &SVector<f64, NX>,
            u: &SVector<f64, NU>,
            _fx: &mut SMatrix<f64, NX, NX>,
            _fu: &mut SMatrix<f64, NX, NU>,
        ) -> SVector<f64, NX> {
            (self.0)(x, u)
        }
    }
    let mut rng = Rng(0x0dd5_eed0_0002);
    for _ in 0..POINTS {
        let (x, u) = sample(&mut rng);
        let lambda: SVector<f64, NX> = rng.vector(-1.0, 1.0);
        close(
            &model.step(&x, &u),
            &plain(&x, &u),
            1e-13,
            &format!("{name} step vs plain"),
        );
        // the model's Jacobians against differences of the plain step: `check::dynamics` on
        // a model whose step is the plain one and whose Jacobians are the model's
        struct Mixed<'a, M, P>(&'a M, &'a Plain<P>);
        impl<M: Dynamics<NX, NU>, P, const NX: usize, const NU: usize> Dynamics<NX, NU> for Mixed<'_, M, P>
        where
            Plain<P>: Dynamics<NX, NU>,
        {
            fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
                self.1.step(x, u)
            }
            fn linearize(
                &self,
                x: &SVector<f64, NX>,
                u: &SVector<f64, NU>,
                fx: &mut SMatrix<f64, NX, NX>,
                fu: &mut SMatrix<f64, NX, NU>,
            ) -> SVector<f64, NX> {
                self.0.linearize(x, u, fx, fu)
            }
        }
        let plain_model = Plain(&plain);
        let r = check::dynamics(&Mixed(model, &plain_model), &x, &u, &opts).unwrap();
        assert!(r.ensure(1e-6).is_ok(), "{name}: {r}");
        // an RK step's `huu` is O(dt^2) below the `fu' lambda` it is differenced from: the
        // checker's floor keeps its rounding below 4e-8, so the usual tolerance holds
        let r = check::second_order(model, &x, &u, &lambda, &opts).unwrap();
        assert!(r.ensure(1e-6).is_ok(), "{name}: {r}");
    }
}

fn cartpole_point(rng: &mut Rng) -> (SVector<f64, 4>, SVector<f64, 1>) {
    (rng.vector(-2.0, 2.0), rng.vector(-10.0, 10.0))
}

fn arm_point(rng: &mut Rng) -> (SVector<f64, 4>, SVector<f64, 2>) {
    (rng.vector(-2.0, 2.0), rng.vector(-5.0, 5.0))
}

#[test]
fn cartpole_modes_agree_and_match_the_plain_step() {
    let (a, b) = (
        cartpole_stages::Cartpole {
            mc: 1.3,
            mp: 0.4,
            l: 0.7,
        },
        cartpole_unrolled::Cartpole {
            mc: 1.3,
            mp: 0.4,
            l: 0.7,
        },
    );
    same_derivatives(&a, &b, "cart-pole", cartpole_point);
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 1>| {
        let (x, u) = (
            cartpole_stages::State::from_vector(x),
            cartpole_stages::Control::from_vector(u),
        );
        cartpole_stages::step(&x, &u, &a).to_vector()
    };
    matches_the_plain_step(&a, plain, "cart-pole stages", cartpole_point);
    // the parameter Jacobian: both modes, and differences over the parameters
    let mut rng = Rng(11);
    for _ in 0..POINTS {
        let (x, u) = cartpole_point(&mut rng);
        let (mut fp, mut gp) = (SMatrix::<f64, 4, 3>::zeros(), SMatrix::zeros());
        a.parameter_jacobian(&x, &u, &mut fp);
        b.parameter_jacobian(&x, &u, &mut gp);
        close(&fp, &gp, 1e-12, "cart-pole fp");
        let r = check::parameters(&a, &x, &u, &FdOptions::default()).unwrap();
        assert!(r.ensure(1e-6).is_ok(), "{r}");
    }
    assert_eq!(
        <cartpole_stages::Cartpole as Parameters<3>>::PARAMETER_NAMES,
        ["mc", "mp", "l"]
    );
    // a stage-mode model is both an ODE and a discrete map with parameters: with both
    // parametric traits in scope, `parameters()` is still one method (it was two, and the call
    // ambiguous), and setting them moves both families' Jacobians
    let mut moved = a;
    moved.set_parameters(&SVector::from([2.0, 0.5, 0.9]));
    assert_eq!(moved.parameters(), SVector::from([2.0, 0.5, 0.9]));
    let (x, u) = cartpole_point(&mut rng);
    let (mut fp, mut gp, mut rp) = (
        SMatrix::<f64, 4, 3>::zeros(),
        SMatrix::zeros(),
        SMatrix::zeros(),
    );
    ParametricDynamics::parameter_jacobian(&moved, &x, &u, &mut fp);
    ParametricDynamics::parameter_jacobian(&a, &x, &u, &mut gp);
    moved.rate_parameter_jacobian(&x, &u, &mut rp);
    assert!(fp != gp && rp.iter().all(|v| v.is_finite()));
}

#[test]
fn arm2_modes_agree_and_match_the_plain_step() {
    same_derivatives(
        &arm2_stages::Model,
        &arm2_unrolled::Model,
        "arm2",
        arm_point,
    );
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 2>| {
        arm2_stages::step(
            &arm2_stages::State::from_vector(x),
            &arm2_stages::Control::from_vector(u),
        )
        .to_vector()
    };
    matches_the_plain_step(&arm2_stages::Model, plain, "arm2 stages", arm_point);
}

#[test]
fn chain_modes_agree_and_match_the_plain_step() {
    same_derivatives(
        &chain_stages::Model,
        &chain_unrolled::Model,
        "chain2",
        arm_point,
    );
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 2>| {
        chain_stages::step(
            &chain_stages::State::from_vector(x),
            &chain_stages::Control::from_vector(u),
        )
        .to_vector()
    };
    matches_the_plain_step(&chain_stages::Model, plain, "chain2 stages", arm_point);
}

/// The other integrators: semi-implicit Euler (the pendulum, velocities first) and explicit
/// Euler (the cart-pole), both modes against each other and the plain step.
#[test]
fn semi_implicit_and_explicit_euler_modes_agree() {
    let (a, b) = (
        pendulum_stages::Pendulum::default(),
        pendulum_unrolled::Pendulum::default(),
    );
    let sample = |rng: &mut Rng| (rng.vector(-2.0, 2.0), rng.vector(-3.0, 3.0));
    same_derivatives(&a, &b, "pendulum", sample);
    let plain = |x: &SVector<f64, 2>, u: &SVector<f64, 1>| {
        let (x, u) = (
            pendulum_stages::State::from_vector(x),
            pendulum_stages::Control::from_vector(u),
        );
        pendulum_stages::step(&x, &u, &a).to_vector()
    };
    matches_the_plain_step(&a, plain, "pendulum stages", sample);
    let (a, b) = (
        cartpole_euler_stages::Cartpole::default(),
        cartpole_euler_unrolled::Cartpole::default(),
    );
    same_derivatives(&a, &b, "cart-pole by Euler", cartpole_point);
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 1>| {
        let (x, u) = (
            cartpole_euler_stages::State::from_vector(x),
            cartpole_euler_stages::Control::from_vector(u),
        );
        cartpole_euler_stages::step(&x, &u, &a).to_vector()
    };
    matches_the_plain_step(&a, plain, "cart-pole by Euler, stages", cartpole_point);
}

#[test]
fn three_link_chain_in_stage_mode_matches_the_plain_step() {
    let plain = |x: &SVector<f64, 6>, u: &SVector<f64, 3>| {
        chain3::step(
            &chain3::State::from_vector(x),
            &chain3::Control::from_vector(u),
        )
        .to_vector()
    };
    matches_the_plain_step(&chain3::Model, plain, "chain3", |rng| {
        (rng.vector(-2.0, 2.0), rng.vector(-5.0, 5.0))
    });
}

/// The 7-link chain (stage mode by the default rule): `cargo test -p costate-tests
/// --features large-models --test derivative_modes chain7`.
#[cfg(feature = "large-models")]
#[test]
fn chain7_in_stage_mode_matches_the_plain_step() {
    use costate_tests::modes::chain7;
    let plain = |x: &SVector<f64, 14>, u: &SVector<f64, 7>| {
        chain7::step(
            &chain7::State::from_vector(x),
            &chain7::Control::from_vector(u),
        )
        .to_vector()
    };
    // Its Jacobians carry more rounding (the 7x7 mass matrix's solve) than the small models',
    // so the differences of `fu' lambda` for the O(dt^2) block `huu` take a larger step, where
    // truncation (~h^2) is still far below the tolerance and rounding (~eps / h) is 16x less.
    let opts = FdOptions {
        step: 1e-4,
        ..FdOptions::default()
    };
    let sample = |rng: &mut Rng| (rng.vector(-1.0, 1.0), rng.vector(-5.0, 5.0));
    matches_the_plain_step_with(&chain7::Model, plain, "chain7", sample, opts);
}

/// Both modes of the 3-link chain agree (the unrolled one is behind `large-models`).
#[cfg(feature = "large-models")]
#[test]
fn chain3_modes_agree() {
    use costate_tests::modes::chain3_unrolled;
    same_derivatives(&chain3::Model, &chain3_unrolled::Model, "chain3", |rng| {
        (rng.vector(-2.0, 2.0), rng.vector(-5.0, 5.0))
    });
}
