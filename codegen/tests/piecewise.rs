//! Derivatives of piecewise models where a branch not taken is undefined.
//!
//! A saturation written as the grammar allows, `if p > 0 { p.sqrt() } else { 0 }`, has a
//! branch whose derivative is infinite or NaN where it is not taken. The derivative of a select
//! is the select of its branches' derivatives, so at every point where the step is finite the
//! derivatives must be finite and equal those of the branch taken (`guard.rs`). Before that
//! rule, every entry of the Jacobian and of the lambda-Hessian of the model below was NaN at
//! three of the four points.
//!
//! Also a property test: random expressions with a select whose branch not taken leaves its
//! domain (a square root or logarithm of a negative number, a division by zero) have finite
//! derivatives, equal to those of the taken branch alone.

use costate_codegen::integrate::rk4;
use costate_codegen::{Expr, Graph, JacobianMethod};
use proptest::prelude::*;

const DT: f64 = 0.1;
/// Central-difference step and tolerance (relative, floor 1).
const H: f64 = 1e-6;
const FD_TOL: f64 = 1e-6;
/// Tolerance against the taken branch's exact derivatives.
const EXACT_TOL: f64 = 1e-12;

/// Which branches the model takes: the spring's and the friction's `then` branch or not.
#[derive(Clone, Copy, Debug)]
enum Branches {
    /// The selects themselves, as a user writes them.
    Selected,
    /// One branch each, fixed: the model as it is near a point that takes these branches.
    Fixed { spring: bool, friction: bool },
}

/// `State { p: x.v, v: u.f - spring - fric }` with `spring = if p > 0 { sqrt p } else { 0 }`,
/// `fric = if v > 0 { ln v } else { -v }`.
fn rate<'g>(g: &'g Graph, x: &[Expr<'g>], u: &[Expr<'g>], b: Branches) -> Vec<Expr<'g>> {
    let (p, v) = (x[0], x[1]);
    let zero = g.constant(0.0);
    let (spring, fric) = match b {
        Branches::Selected => (
            p.gt(0.0).select(p.sqrt(), zero),
            v.gt(0.0).select(v.ln(), -v),
        ),
        Branches::Fixed { spring, friction } => (
            if spring { p.sqrt() } else { zero },
            if friction { v.ln() } else { -v },
        ),
    };
    vec![v, u[0] - spring - fric]
}

fn rate_f64(x: &[f64; 2], u: f64, b: (bool, bool)) -> [f64; 2] {
    let spring = if b.0 { x[0].sqrt() } else { 0.0 };
    let fric = if b.1 { x[1].ln() } else { -x[1] };
    [x[1], u - spring - fric]
}

/// The RK4 step in `f64`, with the branches fixed.
fn step_f64(z: &[f64; 3], b: (bool, bool)) -> [f64; 2] {
    let (x, u) = ([z[0], z[1]], z[2]);
    let along = |k: &[f64; 2], h: f64| [x[0] + h * k[0], x[1] + h * k[1]];
    let k1 = rate_f64(&x, u, b);
    let k2 = rate_f64(&along(&k1, DT / 2.0), u, b);
    let k3 = rate_f64(&along(&k2, DT / 2.0), u, b);
    let k4 = rate_f64(&along(&k3, DT), u, b);
    [0, 1].map(|i| x[i] + DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The RK4 step over expressions.
fn step<'g>(g: &'g Graph, x: &[Expr<'g>], u: &[Expr<'g>], b: Branches) -> Vec<Expr<'g>> {
    rk4(|x: &[Expr<'g>], u: &[Expr<'g>]| rate(g, x, u, b), x, u, DT).unwrap()
}

/// The step's value, its Jacobian in `(p, v, f)` by `method` (row-major), and the packed
/// lower triangle of the Hessian of `lambda' step`, at `z`.
fn derivatives(
    simplify: bool,
    b: Branches,
    method: JacobianMethod,
    z: &[f64; 3],
    lambda: &[f64; 2],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let g = if simplify {
        Graph::new()
    } else {
        Graph::without_simplification()
    };
    let x = g.symbols("x", 2);
    let u = g.symbols("u", 1);
    let lam = g.symbols("lambda", 2);
    let step = step(&g, &x, &u, b);
    let wrt: Vec<_> = x.iter().chain(&u).copied().collect();
    let jac = g.jacobian_by(&step, &wrt, method).unwrap();
    let hess = g.lambda_hessian(&step, &lam, &wrt).unwrap();
    let bind: Vec<_> = wrt
        .iter()
        .zip(z)
        .chain(lam.iter().zip(lambda))
        .map(|(&s, &v)| (s, v))
        .collect();
    let eval = |e: &[Expr<'_>]| g.eval(e, &bind).unwrap();
    (eval(&step), eval(jac.entries()), eval(hess.lower()))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

/// The four points, each with the branches its RK4 stages all take (checked by
/// `stages_take`), and `f = 0.3`... except at the origin, where `f = 0` keeps every stage
/// exactly at the kink's closed side.
const POINTS: [([f64; 3], (bool, bool)); 4] = [
    ([-1.0, -0.5, 0.3], (false, false)),
    ([-1.0, 0.5, 0.3], (false, true)),
    ([0.0, 0.0, 0.0], (false, false)),
    ([1.0, 0.5, 0.3], (true, true)),
];

/// Whether every RK4 stage at `z` takes the branches `b` (so that the taken branch is the
/// model near `z`, or on the kink's closed side of it).
fn stages_take(z: &[f64; 3], b: (bool, bool)) -> bool {
    let (x, u) = ([z[0], z[1]], z[2]);
    let takes = |x: &[f64; 2]| (x[0] > 0.0, x[1] > 0.0) == b;
    let along = |k: &[f64; 2], h: f64| [x[0] + h * k[0], x[1] + h * k[1]];
    let s2 = along(&rate_f64(&x, u, b), DT / 2.0);
    let s3 = along(&rate_f64(&s2, u, b), DT / 2.0);
    let s4 = along(&rate_f64(&s3, u, b), DT);
    [x, s2, s3, s4].iter().all(takes)
}

#[test]
fn piecewise_rk4_model_has_the_taken_branchs_derivatives() {
    let lambda = [0.7, -1.3];
    let methods = [
        JacobianMethod::Cheapest,
        JacobianMethod::Forward,
        JacobianMethod::Reverse,
        JacobianMethod::Elimination,
    ];
    for (z, taken) in POINTS {
        assert!(stages_take(&z, taken), "{z:?}: the stages change branch");
        let fixed = Branches::Fixed {
            spring: taken.0,
            friction: taken.1,
        };
        let (value, jac_ref, hess_ref) =
            derivatives(true, fixed, JacobianMethod::Forward, &z, &lambda);
        let plain = step_f64(&z, taken);
        assert!(
            value
                .iter()
                .zip(&plain)
                .all(|(a, b)| close(*a, *b, EXACT_TOL)),
            "{z:?}"
        );
        // the taken branch's exact Jacobian against central differences of its f64 step
        // (at the origin a one-sided kink: differences of the fixed branch still apply)
        for k in 0..3 {
            let mut plus = z;
            let mut minus = z;
            plus[k] += H;
            minus[k] -= H;
            let (fp, fm) = (step_f64(&plus, taken), step_f64(&minus, taken));
            for i in 0..2 {
                let fd = (fp[i] - fm[i]) / (2.0 * H);
                let exact = jac_ref[i * 3 + k];
                assert!(close(exact, fd, FD_TOL), "{z:?} d{i}/d{k}: {exact} vs {fd}");
            }
        }
        for simplify in [true, false] {
            for method in methods {
                let (v, jac, hess) = derivatives(simplify, Branches::Selected, method, &z, &lambda);
                let what = format!("{z:?}, {method:?}, simplify {simplify}");
                assert!(
                    v.iter().zip(&value).all(|(a, b)| close(*a, *b, EXACT_TOL)),
                    "{what}"
                );
                assert!(
                    jac.iter().chain(&hess).all(|e| e.is_finite()),
                    "{what}: {jac:?} {hess:?}"
                );
                for (a, b) in jac.iter().zip(&jac_ref) {
                    assert!(
                        close(*a, *b, EXACT_TOL),
                        "{what}: Jacobian {jac:?} vs {jac_ref:?}"
                    );
                }
                for (a, b) in hess.iter().zip(&hess_ref) {
                    assert!(
                        close(*a, *b, EXACT_TOL),
                        "{what}: Hessian {hess:?} vs {hess_ref:?}"
                    );
                }
            }
        }
    }
}

/// What a branch that may leave its domain does to `x`.
#[derive(Clone, Copy, Debug)]
enum Wild {
    Sqrt,
    Ln,
    Recip,
    Powf,
}

fn wild<'g>(w: Wild, x: Expr<'g>) -> Expr<'g> {
    match w {
        Wild::Sqrt => x.sqrt(),
        Wild::Ln => x.ln(),
        Wild::Recip => 1.0 / x,
        Wild::Powf => x.powf(1.5),
    }
}

/// `outer(select(x0 > k, tame, wild(x0 - k) * x1))` with the `then` branch `tame`, evaluated
/// where `x0 <= k`: the wild branch is undefined there or at its edge, and not taken. The
/// select's value is also used twice more, through products and quotients, so its adjoint
/// reaches the wild branch along several paths.
fn piecewise<'g>(x: &[Expr<'g>], k: f64, w: Wild, swap: bool) -> Expr<'g> {
    let tame = (x[0] * x[1]).sin() + x[1] * x[1];
    let untamed = wild(w, k - x[0]) * x[1] + wild(w, x[0] - k);
    let s = if swap {
        x[0].le(k).select(tame, untamed)
    } else {
        x[0].gt(k).select(untamed, tame)
    };
    let t = x[1].gt(10.0).select(wild(w, x[0] - k), x[1].cos());
    s * s / (1.0 + x[1] * x[1]) + (s * x[0]).exp() * t
}

/// The same with the branches fixed to the taken ones.
fn taken<'g>(x: &[Expr<'g>]) -> Expr<'g> {
    let s = (x[0] * x[1]).sin() + x[1] * x[1];
    s * s / (1.0 + x[1] * x[1]) + (s * x[0]).exp() * x[1].cos()
}

fn wild_op() -> impl Strategy<Value = Wild> {
    prop_oneof![
        Just(Wild::Sqrt),
        Just(Wild::Ln),
        Just(Wild::Recip),
        Just(Wild::Powf)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(256)
    ))]

    #[test]
    fn a_branch_not_taken_never_makes_a_derivative_non_finite(
        w in wild_op(),
        swap in any::<bool>(),
        k in -2.0..2.0f64,
        below in prop_oneof![Just(0.0), 0.0..3.0f64],
        x1 in -2.0..2.0f64,
        simplify in any::<bool>(),
    ) {
        let g = if simplify { Graph::new() } else { Graph::without_simplification() };
        let x = g.symbols("x", 2);
        let point = [k - below, x1];
        let f = piecewise(&x, k, w, swap);
        let reference = taken(&x);
        let bind: Vec<_> = x.iter().zip(&point).map(|(&s, &v)| (s, v)).collect();
        let grad = g.gradient(f, &x).unwrap();
        let hess = g.hessian(f, &x).unwrap().lower().to_vec();
        let jac = g.jacobian_by(&[f], &x, JacobianMethod::Forward).unwrap();
        let want_g = g.eval(&g.gradient(reference, &x).unwrap(), &bind).unwrap();
        let want_h = g.eval(g.hessian(reference, &x).unwrap().lower(), &bind).unwrap();
        let got_g = g.eval(&grad, &bind).unwrap();
        let got_h = g.eval(&hess, &bind).unwrap();
        let got_j = g.eval(jac.entries(), &bind).unwrap();
        for (a, b) in got_g.iter().chain(&got_j).zip(want_g.iter().chain(&want_g)) {
            prop_assert!(a.is_finite() && close(*a, *b, EXACT_TOL), "gradient {got_g:?} / {got_j:?} vs {want_g:?}");
        }
        for (a, b) in got_h.iter().zip(&want_h) {
            prop_assert!(a.is_finite() && close(*a, *b, EXACT_TOL), "Hessian {got_h:?} vs {want_h:?}");
        }
    }
}
