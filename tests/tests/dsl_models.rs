//! Models declared with `#[costate::model]` (in `src/models/`): their generated derivatives
//! against central differences of the plain functions the macro keeps (the user's own code,
//! compiled by rustc), and the cart-pole, arm and rocket against the engine's reference
//! models (`costate_codegen::models`).

use costate::model::{
    Dynamics, Parameters, ParametricDynamics, SecondOrderDynamics, StageCost, StageDerivatives,
    TerminalCost, TerminalDerivatives,
};
use costate::nalgebra::{SMatrix, SVector};
use costate_codegen::{Graph, models};
use costate_tests::{
    arm2, cartpole, lagrangian_cartpole, lagrangian_chain, lagrangian_chain3, lagrangian_pendulum,
    pendulum, rocket, unicycle,
};

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        lo + (hi - lo) * (r as f64 / (1u64 << 53) as f64)
    }

    fn vector<const N: usize>(&mut self, lo: f64, hi: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| self.uniform(lo, hi))
    }
}

const POINTS: usize = 100;
const H: f64 = 1e-6;

/// `|a - b| <= tol (1 + |b|)` entrywise, relative where the entry is large.
fn close<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
    tol: f64,
    what: &str,
) {
    for i in 0..R {
        for j in 0..C {
            let (x, y) = (a[(i, j)], b[(i, j)]);
            assert!(
                (x - y).abs() <= tol * (1.0 + y.abs()),
                "{what} ({i}, {j}): {x} vs {y}"
            );
        }
    }
}

/// Central differences of `f` along each coordinate of `z`.
fn differences<const N: usize, const M: usize>(
    z: &SVector<f64, N>,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
) -> SMatrix<f64, M, N> {
    let mut j = SMatrix::<f64, M, N>::zeros();
    for k in 0..N {
        let h = H * (1.0 + z[k].abs());
        let (mut a, mut b) = (*z, *z);
        a[k] += h;
        b[k] -= h;
        j.set_column(k, &((f(&a) - f(&b)) / (2.0 * h)));
    }
    j
}

/// Jacobians against differences of `plain`, the lambda-Hessian against differences of
/// `lambda' [fx fu]`, and the trait's step against the plain step.
fn check_dynamics<M, const NX: usize, const NU: usize>(
    model: &M,
    plain: impl Fn(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
) where
    M: SecondOrderDynamics<NX, NU>,
{
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..POINTS {
        let (x, u) = sample(&mut rng);
        let lambda: SVector<f64, NX> = rng.vector(-1.0, 1.0);
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        let next = model.linearize(&x, &u, &mut fx, &mut fu);
        close(&next, &plain(&x, &u), 1e-13, "step vs plain step");
        // The two kernels are emitted apart, so the emission rewrites may round differently.
        close(&model.step(&x, &u), &next, 1e-14, "step vs linearize");
        close(&fx, &differences(&x, |x| plain(x, &u)), 1e-6, "fx");
        close(&fu, &differences(&u, |u| plain(&x, u)), 1e-6, "fu");

        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        model.lambda_hessian(&x, &u, &lambda, &mut hxx, &mut hux, &mut huu);
        // d/dx of lambda' fx (a row per x) is hxx; d/dx of lambda' fu is hux'.
        let grad_x = |x: &SVector<f64, NX>, u: &SVector<f64, NU>| {
            let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::<f64, NX, NU>::zeros());
            model.linearize(x, u, &mut fx, &mut fu);
            fx.transpose() * lambda
        };
        let grad_u = |x: &SVector<f64, NX>, u: &SVector<f64, NU>| {
            let (mut fx, mut fu) = (SMatrix::<f64, NX, NX>::zeros(), SMatrix::zeros());
            model.linearize(x, u, &mut fx, &mut fu);
            fu.transpose() * lambda
        };
        close(&hxx, &differences(&x, |x| grad_x(x, &u)), 1e-6, "hxx");
        close(&hux, &differences(&x, |x| grad_u(x, &u)), 1e-6, "hux");
        close(&huu, &differences(&u, |u| grad_u(&x, u)), 1e-6, "huu");
        close(&hxx, &hxx.transpose(), 0.0, "hxx symmetric");
    }
}

fn check_stage_cost<C, const NX: usize, const NU: usize>(
    cost: &C,
    plain: impl Fn(&SVector<f64, NX>, &SVector<f64, NU>) -> f64,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
) where
    C: StageCost<NX, NU>,
{
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for _ in 0..POINTS {
        let (x, u) = sample(&mut rng);
        let mut d = StageDerivatives::<NX, NU>::default();
        let v = cost.derivatives(0, &x, &u, &mut d);
        let reference = plain(&x, &u);
        assert!((v - reference).abs() <= 1e-13 * (1.0 + reference.abs()));
        assert_eq!(cost.value(3, &x, &u), v);
        let scalar = |v: f64| SVector::<f64, 1>::new(v);
        close(
            &d.lx.transpose(),
            &differences(&x, |x| scalar(plain(x, &u))),
            1e-6,
            "lx",
        );
        close(
            &d.lu.transpose(),
            &differences(&u, |u| scalar(plain(&x, u))),
            1e-6,
            "lu",
        );
        let gx = |x: &SVector<f64, NX>, u: &SVector<f64, NU>| {
            let mut d = StageDerivatives::<NX, NU>::default();
            cost.derivatives(0, x, u, &mut d);
            d
        };
        close(&d.lxx, &differences(&x, |x| gx(x, &u).lx), 1e-6, "lxx");
        close(&d.lux, &differences(&x, |x| gx(x, &u).lu), 1e-6, "lux");
        close(&d.luu, &differences(&u, |u| gx(&x, u).lu), 1e-6, "luu");
    }
}

fn check_terminal_cost<C, const NX: usize>(
    cost: &C,
    plain: impl Fn(&SVector<f64, NX>) -> f64,
    sample: impl Fn(&mut Rng) -> SVector<f64, NX>,
) where
    C: TerminalCost<NX>,
{
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for _ in 0..POINTS {
        let x = sample(&mut rng);
        let mut d = TerminalDerivatives::<NX>::default();
        let v = cost.derivatives(&x, &mut d);
        assert!((v - plain(&x)).abs() <= 1e-13 * (1.0 + v.abs()));
        assert_eq!(cost.value(&x), v);
        let scalar = |v: f64| SVector::<f64, 1>::new(v);
        close(
            &d.lx.transpose(),
            &differences(&x, |x| scalar(plain(x))),
            1e-6,
            "lx",
        );
        let g = |x: &SVector<f64, NX>| {
            let mut d = TerminalDerivatives::<NX>::default();
            cost.derivatives(x, &mut d);
            d.lx
        };
        close(&d.lxx, &differences(&x, g), 1e-6, "lxx");
    }
}

/// The step, `fx`, `fu` of a macro model against the engine's reference model of that name,
/// evaluated by the engine's interpreter, to 1e-13.
fn agrees_with_reference<M, const NX: usize, const NU: usize>(
    model: &M,
    name: &str,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
) where
    M: Dynamics<NX, NU>,
{
    let g = Graph::new();
    let Some(reference) = models::by_name(&g, name) else {
        panic!("no reference model {name}");
    };
    agrees_with(model, &g, &reference, sample);
}

/// The step, `fx`, `fu` of a macro model against a model built with the engine, evaluated by
/// the engine's interpreter, to 1e-13.
fn agrees_with<'g, M, const NX: usize, const NU: usize>(
    model: &M,
    g: &'g Graph,
    reference: &models::DiscreteModel<'g>,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
) where
    M: Dynamics<NX, NU>,
{
    let jac = g.jacobian(&reference.step, &reference.xu()).unwrap();
    let mut outputs = reference.step.clone();
    outputs.extend_from_slice(jac.entries());
    let tape = g.tape(&outputs, &reference.xu()).unwrap();
    let mut rng = Rng(0x0dd_b1a5_e5ba_d5e7);
    for _ in 0..POINTS {
        let (x, u) = sample(&mut rng);
        let input: Vec<f64> = x.iter().chain(u.iter()).copied().collect();
        let r = tape.eval(&input).unwrap();
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        let next = model.linearize(&x, &u, &mut fx, &mut fu);
        let n = NX + NU;
        let want_next = SVector::<f64, NX>::from_fn(|i, _| r[i]);
        let want_fx = SMatrix::<f64, NX, NX>::from_fn(|i, j| r[NX + i * n + j]);
        let want_fu = SMatrix::<f64, NX, NU>::from_fn(|i, j| r[NX + i * n + NX + j]);
        close(&next, &want_next, 1e-13, "step vs reference");
        close(&fx, &want_fx, 1e-13, "fx vs reference");
        close(&fu, &want_fu, 1e-13, "fu vs reference");
    }
}

fn cartpole_point(rng: &mut Rng) -> (SVector<f64, 4>, SVector<f64, 1>) {
    (rng.vector(-2.0, 2.0), rng.vector(-10.0, 10.0))
}

#[test]
fn cartpole_derivatives_match_differences() {
    let m = cartpole::Cartpole::default();
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 1>| {
        let (x, u) = (
            cartpole::State::from_vector(x),
            cartpole::Control::from_vector(u),
        );
        cartpole::step(&x, &u, &m).to_vector()
    };
    check_dynamics(&m, plain, cartpole_point);
    let task = cartpole::Task::default();
    check_stage_cost(
        &cartpole::Running::new(task),
        |x, u| {
            let (x, u) = (
                cartpole::State::from_vector(x),
                cartpole::Control::from_vector(u),
            );
            cartpole::running(&x, &u, &task)
        },
        cartpole_point,
    );
    check_terminal_cost(
        &cartpole::Terminal::new(task),
        |x| cartpole::terminal(&cartpole::State::from_vector(x), &task),
        |rng| rng.vector(-2.0, 2.0),
    );
}

#[test]
fn cartpole_agrees_with_the_engine_reference() {
    agrees_with_reference(&cartpole::Cartpole::default(), "cartpole", cartpole_point);
}

#[test]
fn cartpole_parameter_jacobian_matches_differences() {
    let m = cartpole::Cartpole {
        mc: 1.3,
        mp: 0.4,
        l: 0.7,
    };
    assert_eq!(
        <cartpole::Cartpole as Parameters<3>>::PARAMETER_NAMES,
        ["mc", "mp", "l"]
    );
    let mut rng = Rng(7);
    for _ in 0..POINTS {
        let (x, u) = cartpole_point(&mut rng);
        let mut fp = SMatrix::<f64, 4, 3>::zeros();
        m.parameter_jacobian(&x, &u, &mut fp);
        let by_params = |p: &SVector<f64, 3>| {
            let mut q = m;
            q.set_parameters(p);
            q.step(&x, &u)
        };
        close(&fp, &differences(&m.parameters(), by_params), 1e-6, "fp");
    }
}

fn arm_point(rng: &mut Rng) -> (SVector<f64, 4>, SVector<f64, 2>) {
    (rng.vector(-2.0, 2.0), rng.vector(-5.0, 5.0))
}

#[test]
fn arm2_derivatives_match_differences_and_the_reference() {
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 2>| {
        arm2::step(&arm2::State::from_vector(x), &arm2::Control::from_vector(u)).to_vector()
    };
    check_dynamics(&arm2::Model, plain, arm_point);
    agrees_with_reference(&arm2::Model, "arm2", arm_point);
}

fn rocket_point(rng: &mut Rng) -> (SVector<f64, 4>, SVector<f64, 1>) {
    let x = SVector::<f64, 4>::new(
        rng.uniform(1.0, 1.6),
        rng.uniform(-0.3, 0.3),
        rng.uniform(0.5, 1.2),
        rng.uniform(0.6, 1.0),
    );
    (x, rng.vector(-3.0, 3.0))
}

#[test]
fn rocket_derivatives_match_differences_and_the_reference() {
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 1>| {
        rocket::step(
            &rocket::State::from_vector(x),
            &rocket::Control::from_vector(u),
        )
        .to_vector()
    };
    check_dynamics(&rocket::Model, plain, rocket_point);
    agrees_with_reference(&rocket::Model, "rocket", rocket_point);
    check_terminal_cost(
        &rocket::FinalRadius,
        |x| rocket::final_radius(&rocket::State::from_vector(x)),
        |rng| rocket_point(rng).0,
    );
}

fn pendulum_point(rng: &mut Rng) -> (SVector<f64, 2>, SVector<f64, 1>) {
    (rng.vector(-4.0, 4.0), rng.vector(-3.0, 3.0))
}

#[test]
fn pendulum_derivatives_match_differences() {
    let m = pendulum::Pendulum {
        m: 0.8,
        l: 1.2,
        b: 0.05,
    };
    let plain = |x: &SVector<f64, 2>, u: &SVector<f64, 1>| {
        let (x, u) = (
            pendulum::State::from_vector(x),
            pendulum::Control::from_vector(u),
        );
        pendulum::step(&x, &u, &m).to_vector()
    };
    check_dynamics(&m, plain, pendulum_point);
    check_stage_cost(
        &pendulum::Effort,
        |x, u| {
            let (x, u) = (
                pendulum::State::from_vector(x),
                pendulum::Control::from_vector(u),
            );
            pendulum::effort(&x, &u)
        },
        pendulum_point,
    );
    check_terminal_cost(
        &pendulum::Upright,
        |x| pendulum::upright(&pendulum::State::from_vector(x)),
        |rng| rng.vector(-4.0, 4.0),
    );
}

#[test]
fn pendulum_steps_rate_first_then_angle() {
    // Semi-implicit Euler by hand: omega+ = omega + dt a(theta, omega), theta+ = theta + dt omega+.
    let p = pendulum::Pendulum::default();
    let (theta, omega, tau) = (0.4, -0.7, 0.3);
    let a = (tau - p.b * omega - p.m * 9.81 * p.l * f64::sin(theta)) / (p.m * p.l * p.l);
    let omega_next = omega + 0.02 * a;
    let next = p.step(&SVector::from([theta, omega]), &SVector::from([tau]));
    assert!((next[1] - omega_next).abs() < 1e-15);
    assert!((next[0] - (theta + 0.02 * omega_next)).abs() < 1e-15);
}

fn unicycle_point(rng: &mut Rng) -> (SVector<f64, 3>, SVector<f64, 2>) {
    (rng.vector(-2.0, 2.0), rng.vector(-2.0, 2.0))
}

#[test]
fn unicycle_derivatives_match_differences() {
    let plain = |x: &SVector<f64, 3>, u: &SVector<f64, 2>| {
        unicycle::step(
            &unicycle::State::from_vector(x),
            &unicycle::Control::from_vector(u),
        )
        .to_vector()
    };
    check_dynamics(&unicycle::Model, plain, unicycle_point);
    let w = unicycle::Weights::default();
    check_stage_cost(
        &unicycle::Running::new(w),
        |x, u| {
            let (x, u) = (
                unicycle::State::from_vector(x),
                unicycle::Control::from_vector(u),
            );
            unicycle::running(&x, &u, &w)
        },
        unicycle_point,
    );
    check_terminal_cost(
        &unicycle::Terminal::new(w),
        |x| unicycle::terminal(&unicycle::State::from_vector(x), &w),
        |rng| rng.vector(-2.0, 2.0),
    );
}

#[test]
fn unicycle_is_crocoddyls() {
    // ActionModelUnicycle (shared/peers/crocoddyl/unicycle.py): dt = 0.1, cost weights (10, 1),
    // running cost 50 |x|^2 + 0.5 |u|^2, terminal 50 |x|^2, x0 = (-1, -1, 1).
    let (x, u) = (SVector::from([-1.0, -1.0, 1.0]), SVector::from([0.5, -0.2]));
    let next = unicycle::Model.step(&x, &u);
    let want = [
        -1.0 + 0.1 * 0.5 * 1f64.cos(),
        -1.0 + 0.1 * 0.5 * 1f64.sin(),
        1.0 - 0.02,
    ];
    for i in 0..3 {
        assert!((next[i] - want[i]).abs() < 1e-15);
    }
    let w = unicycle::Weights::default();
    assert!(
        (StageCost::value(&unicycle::Running::new(w), 0, &x, &u) - (50.0 * 3.0 + 0.5 * 0.29)).abs()
            < 1e-12
    );
    assert!((TerminalCost::value(&unicycle::Terminal::new(w), &x) - 150.0).abs() < 1e-12);
    let mut d = StageDerivatives::<3, 2>::default();
    StageCost::derivatives(&unicycle::Running::new(w), 0, &x, &u, &mut d);
    assert_eq!(d.lxx, SMatrix::<f64, 3, 3>::identity() * 100.0);
    assert_eq!(d.luu, SMatrix::<f64, 2, 2>::identity());
    assert_eq!(d.lux, SMatrix::<f64, 2, 3>::zeros());
}

#[test]
fn names_and_sizes_come_from_the_declaration() {
    assert_eq!(
        <arm2::Model as Dynamics<4, 2>>::STATE_NAMES,
        ["q[0]", "q[1]", "qd[0]", "qd[1]"]
    );
    assert_eq!(
        <arm2::Model as Dynamics<4, 2>>::CONTROL_NAMES,
        ["tau[0]", "tau[1]"]
    );
    assert_eq!((cartpole::NX, cartpole::NU, cartpole::NP), (4, 1, 3));
    assert_eq!(cartpole::Task::default().qf, [1000.0, 1000.0, 100.0, 100.0]);
    assert_eq!(unicycle::State::NAMES, ["x", "y", "th"]);
}

/// The runtime's finite-difference checker (`costate::model::check`, written for hand-written
/// models) passes every macro model at random points too.
#[test]
fn the_runtime_checker_accepts_every_macro_model() {
    use costate::model::check;
    let opts = check::FdOptions::default();
    let mut rng = Rng(99);
    for _ in 0..20 {
        let (x, u) = cartpole_point(&mut rng);
        let lam = rng.vector(-1.0, 1.0);
        let m = cartpole::Cartpole::default();
        check::dynamics(&m, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::second_order(&m, &x, &u, &lam, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        let task = cartpole::Task::default();
        check::stage_cost(&cartpole::Running::new(task), 0, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::terminal_cost(&cartpole::Terminal::new(task), &x, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();

        let (x, u) = arm_point(&mut rng);
        check::second_order(&arm2::Model, &x, &u, &lam, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        let (x, u) = unicycle_point(&mut rng);
        let lam3 = rng.vector(-1.0, 1.0);
        check::dynamics(&unicycle::Model, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::second_order(&unicycle::Model, &x, &u, &lam3, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
    }
}

/// Whether the macro's fused kernels are the ones that run (`costate::model::kernels`: on an
/// x86-64 CPU with FMA, unless `COSTATE_PLAIN_KERNELS=1`, which `.ci/run` sets for a second
/// run of this test so that the plain variants are checked bit for bit too).
fn fused() -> bool {
    costate::model::kernels::fused_kernels()
}

/// Every dynamics kernel of a macro model against the engine's interpreter on the engine's
/// reference model of that name, after the same emission rewrites: bit for bit where the
/// plain kernels are compiled in, within rounding where the fused ones are (multiply-adds
/// round once, libm's math may differ from std's in the last bit).
fn kernels_equal_the_interpreter<M, const NX: usize, const NU: usize>(
    model: &M,
    name: &str,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
) where
    M: SecondOrderDynamics<NX, NU>,
{
    let g = Graph::new();
    let Some(reference) = models::by_name(&g, name) else {
        panic!("no reference model {name}");
    };
    let xu = reference.xu();
    let jac = g.jacobian(&reference.step, &xu).unwrap();
    let h = g
        .lambda_hessian(&reference.step, &reference.lambda, &xu)
        .unwrap();
    let n = NX + NU;
    // The kernels' outputs in the order the macro hands them to the emitter: the step; the
    // step, fx and fu row by row; the lower triangles of hxx and huu around hux.
    let fx = (0..NX).flat_map(|i| (0..NX).map(move |j| (i, j)));
    let fu = (0..NX).flat_map(|i| (NX..n).map(move |j| (i, j)));
    let mut linearize = reference.step.clone();
    linearize.extend(fx.chain(fu).map(|(i, j)| jac.get(i, j).unwrap()));
    let lower = |r: std::ops::Range<usize>| {
        let o = r.start;
        r.flat_map(move |i| (o..=i).map(move |j| (i, j)))
    };
    let hux = (NX..n).flat_map(|i| (0..NX).map(move |j| (i, j)));
    let hessian: Vec<_> = lower(0..NX)
        .chain(hux)
        .chain(lower(NX..n))
        .map(|(i, j)| h.get(i, j).unwrap())
        .collect();
    let mut inputs = xu.clone();
    inputs.extend_from_slice(&reference.lambda);
    let tape = |outputs: &[costate_codegen::Expr<'_>]| {
        let formed = g.emission_form(outputs).unwrap();
        let formed = if fused() {
            g.fused_multiply_adds(&formed).unwrap()
        } else {
            formed
        };
        g.tape(&formed, &inputs).unwrap()
    };
    let (step, linearize, hessian) = (tape(&reference.step), tape(&linearize), tape(&hessian));
    let same = |ours: f64, interpreted: f64, what: &str| {
        if fused() {
            assert!(
                (ours - interpreted).abs() <= 1e-12 * (1.0 + interpreted.abs()),
                "{name} {what}: {ours} vs {interpreted}"
            );
        } else {
            assert_eq!(ours.to_bits(), interpreted.to_bits(), "{name} {what}");
        }
    };
    let mut rng = Rng(0x5eed_f0b1_7500);
    for _ in 0..POINTS {
        let (x, u) = sample(&mut rng);
        let lambda: SVector<f64, NX> = rng.vector(-1.0, 1.0);
        let point: Vec<f64> = x
            .iter()
            .chain(u.iter())
            .chain(lambda.iter())
            .copied()
            .collect();
        let next = model.step(&x, &u);
        for (i, v) in step.eval(&point).unwrap().into_iter().enumerate() {
            same(next[i], v, "step");
        }
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        let next = model.linearize(&x, &u, &mut fx, &mut fu);
        let want = linearize.eval(&point).unwrap();
        for i in 0..NX {
            same(next[i], want[i], "linearize next");
            for j in 0..NX {
                same(fx[(i, j)], want[NX + i * NX + j], "fx");
            }
            for j in 0..NU {
                same(fu[(i, j)], want[NX + NX * NX + i * NU + j], "fu");
            }
        }
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        model.lambda_hessian(&x, &u, &lambda, &mut hxx, &mut hux, &mut huu);
        let mut want = hessian.eval(&point).unwrap().into_iter();
        let mut next_entry = || want.next().unwrap();
        for i in 0..NX {
            for j in 0..=i {
                let v = next_entry();
                same(hxx[(i, j)], v, "hxx");
                same(hxx[(j, i)], v, "hxx upper");
            }
        }
        for i in 0..NU {
            for j in 0..NX {
                same(hux[(i, j)], next_entry(), "hux");
            }
        }
        for i in 0..NU {
            for j in 0..=i {
                let v = next_entry();
                same(huu[(i, j)], v, "huu");
                same(huu[(j, i)], v, "huu upper");
            }
        }
    }
}

#[test]
fn arm2_and_rocket_kernels_equal_the_interpreter() {
    kernels_equal_the_interpreter(&arm2::Model, "arm2", arm_point);
    kernels_equal_the_interpreter(&rocket::Model, "rocket", rocket_point);
}

/// Two declarations of one system: step, Jacobians and lambda-Hessian equal to `tol`
/// (relative where an entry is large) at 100 random points.
fn same_dynamics<A, B, const NX: usize, const NU: usize>(
    a: &A,
    b: &B,
    sample: impl Fn(&mut Rng) -> (SVector<f64, NX>, SVector<f64, NU>),
    tol: f64,
) where
    A: SecondOrderDynamics<NX, NU>,
    B: SecondOrderDynamics<NX, NU>,
{
    let mut rng = Rng(0xc4a1_2a12_0000_0001);
    for _ in 0..POINTS {
        let (x, u) = sample(&mut rng);
        let lambda: SVector<f64, NX> = rng.vector(-1.0, 1.0);
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        let (mut ax, mut au) = (SMatrix::zeros(), SMatrix::zeros());
        close(
            &a.linearize(&x, &u, &mut fx, &mut fu),
            &b.linearize(&x, &u, &mut ax, &mut au),
            tol,
            "step",
        );
        close(&fx, &ax, tol, "fx");
        close(&fu, &au, tol, "fu");
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        let (mut bxx, mut bux, mut buu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        a.lambda_hessian(&x, &u, &lambda, &mut hxx, &mut hux, &mut huu);
        b.lambda_hessian(&x, &u, &lambda, &mut bxx, &mut bux, &mut buu);
        close(&hxx, &bxx, tol, "hxx");
        close(&hux, &bux, tol, "hux");
        close(&huu, &buu, tol, "huu");
    }
}

/// The 2-link chain, written by its mass matrix and solved by `L D L'`, is the closed-form arm
/// (the 2x2 inverse written out): step, Jacobians and lambda-Hessian to 1e-12; its
/// derivatives match differences as every model's do.
#[test]
fn chain_of_two_links_is_the_closed_form_arm() {
    use costate_tests::chain;
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 2>| {
        chain::step(
            &chain::State::from_vector(x),
            &chain::Control::from_vector(u),
        )
        .to_vector()
    };
    check_dynamics(&chain::Model, plain, arm_point);
    agrees_with_reference(&chain::Model, "arm2", arm_point);
    same_dynamics(&chain::Model, &arm2::Model, arm_point, 1e-12);
}

fn chain3_point(rng: &mut Rng) -> (SVector<f64, 6>, SVector<f64, 3>) {
    (rng.vector(-2.0, 2.0), rng.vector(-5.0, 5.0))
}

/// The 2-link chain declared by its Lagrangian (the macro derives `M(q)`, the velocity and
/// gravity terms and the solve) is the closed-form arm to 1e-12 in step, Jacobians and
/// lambda-Hessian; its derived state derivative `rate` is the arm's hand-written one; its
/// derivatives match differences of its plain step.
#[test]
fn lagrangian_chain_of_two_links_is_the_closed_form_arm() {
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 2>| {
        lagrangian_chain::step(
            &lagrangian_chain::State::from_vector(x),
            &lagrangian_chain::Control::from_vector(u),
        )
        .to_vector()
    };
    check_dynamics(&lagrangian_chain::Model, plain, arm_point);
    agrees_with_reference(&lagrangian_chain::Model, "arm2", arm_point);
    same_dynamics(&lagrangian_chain::Model, &arm2::Model, arm_point, 1e-12);
    let mut rng = Rng(31);
    for _ in 0..POINTS {
        let (x, u) = arm_point(&mut rng);
        let derived = lagrangian_chain::rate(
            &lagrangian_chain::State::from_vector(&x),
            &lagrangian_chain::Control::from_vector(&u),
        );
        let written = arm2::f(
            &arm2::State::from_vector(&x),
            &arm2::Control::from_vector(&u),
        );
        close(&derived.to_vector(), &written.to_vector(), 1e-12, "rate");
    }
}

/// The 3-link chain by its Lagrangian against the engine's chain (`models::chain`, derived
/// through the engine's API from its own `T` and `V`) to 1e-13, and against differences.
#[test]
fn lagrangian_chain_of_three_links_is_the_engine_chain() {
    let g = Graph::new();
    let reference = models::chain(&g, 3).unwrap();
    agrees_with(&lagrangian_chain3::Model, &g, &reference, chain3_point);
    let plain = |x: &SVector<f64, 6>, u: &SVector<f64, 3>| {
        lagrangian_chain3::step(
            &lagrangian_chain3::State::from_vector(x),
            &lagrangian_chain3::Control::from_vector(u),
        )
        .to_vector()
    };
    check_dynamics(&lagrangian_chain3::Model, plain, chain3_point);
}

/// Without torques the chain conserves `T + V` (the user's own energy fns, kept as plain
/// Rust): one RK4 step of 0.01 s changes it by no more than the method's local error.
#[test]
fn lagrangian_chain_conserves_energy_without_torques() {
    use lagrangian_chain3::{Control, State, kinetic, potential, step};
    let mut rng = Rng(5);
    let energy = |x: &State| kinetic(x) + potential(x);
    for _ in 0..POINTS {
        let x = State::from_vector(&rng.vector(-1.0, 1.0));
        let next = step(&x, &Control::default());
        let (e0, e1) = (energy(&x), energy(&next));
        assert!((e1 - e0).abs() < 1e-8 * (1.0 + e0.abs()), "{e0} -> {e1}");
    }
}

/// The damped pendulum by its Lagrangian is the hand-written one (`pendulum.rs`) at other
/// than default parameters: step, Jacobians, lambda-Hessian and parameter Jacobian.
#[test]
fn lagrangian_pendulum_is_the_hand_written_one() {
    let (m, l, b) = (0.8, 1.2, 0.05);
    let ours = lagrangian_pendulum::Pendulum { m, l, b };
    let written = pendulum::Pendulum { m, l, b };
    same_dynamics(&ours, &written, pendulum_point, 1e-13);
    let plain = |x: &SVector<f64, 2>, u: &SVector<f64, 1>| {
        let (x, u) = (
            lagrangian_pendulum::State::from_vector(x),
            lagrangian_pendulum::Control::from_vector(u),
        );
        lagrangian_pendulum::step(&x, &u, &ours).to_vector()
    };
    check_dynamics(&ours, plain, pendulum_point);
    let mut rng = Rng(11);
    for _ in 0..POINTS {
        let (x, u) = pendulum_point(&mut rng);
        let (mut fp, mut wp) = (SMatrix::<f64, 2, 3>::zeros(), SMatrix::zeros());
        ours.parameter_jacobian(&x, &u, &mut fp);
        written.parameter_jacobian(&x, &u, &mut wp);
        close(&fp, &wp, 1e-13, "fp");
    }
}

/// The cart-pole by its Lagrangian is the examples' closed-form cart-pole at other than
/// default parameters, and the engine's reference at the defaults.
#[test]
fn lagrangian_cartpole_is_the_closed_form_one() {
    let (mc, mp, l) = (1.3, 0.4, 0.7);
    let ours = lagrangian_cartpole::Cartpole { mc, mp, l };
    same_dynamics(
        &ours,
        &cartpole::Cartpole { mc, mp, l },
        cartpole_point,
        1e-12,
    );
    agrees_with_reference(
        &lagrangian_cartpole::Cartpole::default(),
        "cartpole",
        cartpole_point,
    );
    let plain = |x: &SVector<f64, 4>, u: &SVector<f64, 1>| {
        let (x, u) = (
            lagrangian_cartpole::State::from_vector(x),
            lagrangian_cartpole::Control::from_vector(u),
        );
        lagrangian_cartpole::step(&x, &u, &ours).to_vector()
    };
    check_dynamics(&ours, plain, cartpole_point);
}

/// A Lagrangian model's mass matrix kernel is `d2T/dqd2` of its plain kinetic energy (second
/// central differences in the velocities, exact but for rounding as `T` is quadratic in them),
/// positive definite at every sampled position (its Cholesky factor exists), and its inverse
/// dynamics invert the forward dynamics: the generalised forces that give the plain `rate`'s
/// accelerations are the declared forces. The cart-pole's `M` depends on the pole angle.
#[test]
fn lagrangian_mass_matrix_and_inverse_dynamics() {
    use costate_tests::lagrangian_cartpole as lc;
    let m = lc::Cartpole {
        mc: 1.3,
        mp: 0.4,
        l: 0.7,
    };
    let mut rng = Rng(23);
    let h = 1e-3;
    for _ in 0..POINTS {
        let (x, u) = cartpole_point(&mut rng);
        let (s, c) = (lc::State::from_vector(&x), lc::Control::from_vector(&u));
        let mass = m.mass_matrix(&SVector::from([x[0], x[1]]));
        let kinetic = |qd: SVector<f64, 2>| {
            lc::kinetic(
                &lc::State::from_vector(&SVector::from([x[0], x[1], qd[0], qd[1]])),
                &m,
            )
        };
        let qd = SVector::from([x[2], x[3]]);
        let e = |k: usize| SVector::<f64, 2>::from_fn(|r, _| if r == k { h } else { 0.0 });
        let by_differences = SMatrix::<f64, 2, 2>::from_fn(|i, j| {
            (kinetic(qd + e(i) + e(j)) - kinetic(qd + e(i) - e(j)) - kinetic(qd - e(i) + e(j))
                + kinetic(qd - e(i) - e(j)))
                / (4.0 * h * h)
        });
        close(&mass, &by_differences, 1e-6, "M = d2T/dqd2");
        assert!(mass.cholesky().is_some(), "M not positive definite at {x}");
        let rate = lc::rate(&s, &c, &m).to_vector();
        let forces = m.inverse_dynamics(&x, &SVector::from([rate[2], rate[3]]));
        close(
            &forces,
            &SVector::from(lc::forces(&s, &c, &m)),
            1e-9,
            "inverse dynamics",
        );
    }
}
