//! A piecewise model declared with the macro (`src/models/piecewise.rs`: saturations written as
//! `if` selects whose branch not taken is undefined) has finite derivatives wherever its step
//! is, equal to those of the branch taken, in the default mode and in both derivative modes;
//! and DDP solves it. Before the derivative of a select was the select of its branches'
//! derivatives, `fx` and the lambda-Hessian were NaN in every entry at three of the four
//! points below, and DDP ended `NonFinite` at its first derivative pass.

use costate::ddp::{Method, Options, Problem, Solver, Status, WarmStart};
use costate::model::{Dynamics, SecondOrderDynamics};
use costate::nalgebra::{SMatrix, SVector};
use costate_tests::modes::{piecewise_stages, piecewise_unrolled};
use costate_tests::piecewise;

const DT: f64 = 0.1;

/// The model's rate with its branches fixed: `(spring = sqrt p, fric = ln v)` where the flags
/// are set, `(0, -v)` where not.
fn rate(x: [f64; 2], f: f64, taken: (bool, bool)) -> [f64; 2] {
    let spring = if taken.0 { x[0].sqrt() } else { 0.0 };
    let fric = if taken.1 { x[1].ln() } else { -x[1] };
    [x[1], f - spring - fric]
}

/// The RK4 step of the branch taken, in `z = (p, v, f)`.
fn taken_step(z: &SVector<f64, 3>, taken: (bool, bool)) -> SVector<f64, 2> {
    let (x, f) = ([z[0], z[1]], z[2]);
    let along = |k: [f64; 2], h: f64| [x[0] + h * k[0], x[1] + h * k[1]];
    let k1 = rate(x, f, taken);
    let k2 = rate(along(k1, DT / 2.0), f, taken);
    let k3 = rate(along(k2, DT / 2.0), f, taken);
    let k4 = rate(along(k3, DT), f, taken);
    SVector::from_fn(|i, _| x[i] + DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The points `(p, v, f)` with the branches every RK4 stage takes there, and whether a
/// point sits on the kinks (the origin: the closed side, `p <= 0`, `v <= 0`, is taken).
const POINTS: [([f64; 3], (bool, bool), bool); 4] = [
    ([-1.0, -0.5, 0.3], (false, false), false),
    ([-1.0, 0.5, 0.3], (false, true), false),
    ([0.0, 0.0, 0.0], (false, false), true),
    ([1.0, 0.5, 0.3], (true, true), false),
];

/// Differences of `f` at `z` on the taken side: central inside a branch, backward (towards
/// `p <= 0`, `v <= 0`, `f` central) on the kinks.
fn differences<const N: usize, const M: usize>(
    z: &SVector<f64, N>,
    on_kink: bool,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
) -> SMatrix<f64, M, N> {
    let mut j = SMatrix::<f64, M, N>::zeros();
    for k in 0..N {
        let (mut a, mut b) = (*z, *z);
        let column = if on_kink && k < 2 {
            let h = 1e-8;
            b[k] -= h;
            (f(&a) - f(&b)) / h
        } else {
            let h = 1e-6;
            a[k] += h;
            b[k] -= h;
            (f(&a) - f(&b)) / (2.0 * h)
        };
        j.set_column(k, &column);
    }
    j
}

fn close<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
    tol: f64,
    what: &str,
) {
    for (x, y) in a.iter().zip(b.iter()) {
        assert!(
            x.is_finite() && (x - y).abs() <= tol * (1.0 + y.abs()),
            "{what}: {a} vs {b}"
        );
    }
}

/// `fx, fu` and the lambda-Hessian of `model` at each point: finite, against differences of
/// the taken branch's step (and of its Jacobian rows contracted with `lambda`).
fn check<M: SecondOrderDynamics<2, 1>>(model: &M, name: &str) {
    let lambda = SVector::<f64, 2>::new(0.7, -1.3);
    for (z, taken, on_kink) in POINTS {
        let (x, u) = (SVector::from([z[0], z[1]]), SVector::from([z[2]]));
        let z = SVector::from(z);
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        let next = model.linearize(&x, &u, &mut fx, &mut fu);
        let what = format!("{name} at {z:?}");
        close(&next, &taken_step(&z, taken), 1e-14, &what);
        let jac = differences(&z, on_kink, |z| taken_step(z, taken));
        let tol = if on_kink { 1e-6 } else { 1e-8 };
        close(&fx, &jac.fixed_columns::<2>(0).into_owned(), tol, &what);
        close(&fu, &jac.fixed_columns::<1>(2).into_owned(), tol, &what);
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        model.lambda_hessian(&x, &u, &lambda, &mut hxx, &mut hux, &mut huu);
        // the gradient of lambda' step, whose Jacobian is the lambda-Hessian [hxx hux'; hux huu]
        let gradient = |z: &SVector<f64, 3>| {
            differences(z, false, |z| taken_step(z, taken)).transpose() * lambda
        };
        // second differences: looser
        let hessian = differences(&z, on_kink, gradient);
        let tol = 1e-4;
        close(
            &hxx,
            &hessian.fixed_view::<2, 2>(0, 0).into_owned(),
            tol,
            &what,
        );
        close(
            &hux,
            &hessian.fixed_view::<1, 2>(2, 0).into_owned(),
            tol,
            &what,
        );
        close(
            &huu,
            &hessian.fixed_view::<1, 1>(2, 2).into_owned(),
            tol,
            &what,
        );
    }
}

#[test]
fn derivatives_are_the_taken_branchs_in_every_mode() {
    check(&piecewise::Model, "default");
    check(&piecewise_stages::Model, "stages");
    check(&piecewise_unrolled::Model, "unrolled");
}

/// From the two starts the issue names whose first linearisation was NaN, DDP and iLQR
/// converge (T = 40: 29 DDP and 48 / 30 iLQR iterations here); from the third, where the
/// model's backward friction (`-v` in `v' = f - spring - fric`) is an anti-damping that grows
/// the state as `e^t`, the iterations stay finite and lower the cost without converging in
/// the budget. None ends `NonFinite`.
#[test]
fn ddp_solves_the_piecewise_model() {
    const T: usize = 40;
    let mut solver = Solver::<2, 1>::new(T);
    let problem = Problem::new(&piecewise::Model, &piecewise::Effort, &piecewise::Arrive);
    let options = Options {
        max_iterations: 100,
        ..Options::default()
    };
    let us = [SVector::zeros(); T];
    for (x0, converges) in [
        ([-1.0, 0.5], true),
        ([0.0, 0.0], true),
        ([-1.0, -0.5], false),
    ] {
        let x0 = SVector::from(x0);
        for method in [Method::Ddp, Method::Ilqr] {
            let what = format!("{method:?} from {x0:?}");
            let initial = solver
                .solve(
                    method,
                    &problem,
                    &x0,
                    WarmStart::Controls(&us),
                    &Options {
                        max_iterations: 0,
                        ..options
                    },
                )
                .unwrap()
                .cost;
            let solution = solver
                .solve(method, &problem, &x0, WarmStart::Controls(&us), &options)
                .unwrap();
            assert!(
                !matches!(solution.status, Status::NonFinite { .. }),
                "{what}: {solution:?}"
            );
            assert_eq!(
                solution.status == Status::Converged,
                converges,
                "{what}: {solution:?}"
            );
            assert!(
                solution.cost < initial,
                "{what}: {solution:?}, from {initial}"
            );
            let finite = |v: &[f64]| v.iter().all(|e| e.is_finite());
            assert!(
                solver.states().iter().all(|x| finite(x.as_slice())),
                "{what}"
            );
            assert!(
                solver.gains().iter().all(|k| finite(k.as_slice())),
                "{what}"
            );
            // the trajectory is the model's own rollout
            for t in 0..T {
                let next = piecewise::Model.step(&solver.states()[t], &solver.controls()[t]);
                assert!((next - solver.states()[t + 1]).norm() <= 1e-12 * next.norm().max(1.0));
            }
        }
    }
}
