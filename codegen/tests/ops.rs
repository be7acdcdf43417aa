//! Unit tests of every operation of the engine, and of the simplifier's structural rules.
//!
//! Per op (`Add` .. `Select` with each `Cmp`), at several points inside its domain and away
//! from kinks:
//! - the value from [`Graph::eval`] equals the `f64` standard-library function bit for bit,
//!   both in a simplifying graph and in one built by [`Graph::without_simplification`];
//! - the derivative with respect to every operand, by reverse mode ([`Graph::gradient`]) and
//!   by forward mode ([`Graph::forward`], one seed per variable), equals a central difference
//!   of the `f64` function (h = 1e-6, tolerance 1e-7 relative) and the closed-form derivative
//!   (tolerance 1e-12 relative). Piecewise ops (`Abs`, `Min`, `Max`, `Select`) are checked
//!   on both sides of their kink.
//!
//! The simplifier tests check structure (which node a construction returns), and that folding
//! which would produce NaN or an infinity is refused while the node still evaluates to it.

use costate_codegen::{Expr, Graph};

/// Central-difference step.
const H: f64 = 1e-6;
/// Tolerance of a derivative against its central difference, relative (floor 1).
const FD_TOL: f64 = 1e-7;
/// Tolerance of a derivative against its closed form, relative (floor 1).
const EXACT_TOL: f64 = 1e-12;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

/// Central difference of `f` in coordinate `k` at `p`.
fn central(f: &dyn Fn(&[f64]) -> f64, p: &[f64], k: usize) -> f64 {
    let mut plus = p.to_vec();
    let mut minus = p.to_vec();
    plus[k] += H;
    minus[k] -= H;
    (f(&plus) - f(&minus)) / (2.0 * H)
}

/// Checks one op, built by `build` from `p.len()` symbols, at each point of `points`:
/// value against `value` (exactly), and the partials with respect to the first `n_diff`
/// symbols against central differences of `value` and against `deriv` (the closed form,
/// one entry per differentiated symbol). Symbols past `n_diff` are only bound (conditions
/// of a select), and their reverse-mode derivative must be zero.
fn check_op<B>(
    name: &str,
    build: B,
    value: &dyn Fn(&[f64]) -> f64,
    deriv: &dyn Fn(&[f64]) -> Vec<f64>,
    n_diff: usize,
    points: &[&[f64]],
) where
    B: for<'g> Fn(&'g Graph, &[Expr<'g>]) -> Expr<'g>,
{
    for simplify in [true, false] {
        let g = if simplify {
            Graph::new()
        } else {
            Graph::without_simplification()
        };
        let n = points[0].len();
        let x = g.symbols("x", n);
        let e = build(&g, &x);
        let grad = g.gradient(e, &x).unwrap();
        let one = g.constant(1.0);
        let fwd: Vec<Expr<'_>> = (0..n)
            .map(|k| g.forward(&[e], &[(x[k], one)]).unwrap()[0])
            .collect();
        let mut outputs = vec![e];
        outputs.extend(&grad);
        outputs.extend(&fwd);
        let tape = g.tape(&outputs, &x).unwrap();
        for &p in points {
            let at = format!("{name} at {p:?} (simplify: {simplify})");
            let v = tape.eval(p).unwrap();
            let bindings: Vec<(Expr<'_>, f64)> = x.iter().copied().zip(p.iter().copied()).collect();
            assert_eq!(
                g.eval(&[e], &bindings).unwrap()[0].to_bits(),
                v[0].to_bits()
            );
            let expected = value(p);
            assert_eq!(
                v[0].to_bits(),
                expected.to_bits(),
                "value of {at}: {} vs {expected}",
                v[0]
            );
            let exact = deriv(p);
            assert_eq!(exact.len(), n_diff);
            for k in 0..n {
                let (rev, fwd) = (v[1 + k], v[1 + n + k]);
                if k >= n_diff {
                    assert_eq!(rev, 0.0, "d/dx{k} of {at}: a condition has no derivative");
                    assert_eq!(fwd, 0.0, "d/dx{k} of {at}: a condition has no derivative");
                    continue;
                }
                let fd = central(value, p, k);
                for (mode, d) in [("reverse", rev), ("forward", fwd)] {
                    assert!(
                        close(d, fd, FD_TOL),
                        "{mode} d/dx{k} of {at}: {d} vs central difference {fd}"
                    );
                    assert!(
                        close(d, exact[k], EXACT_TOL),
                        "{mode} d/dx{k} of {at}: {d} vs closed form {}",
                        exact[k]
                    );
                }
            }
        }
    }
}

#[test]
fn add() {
    check_op(
        "a + b",
        |_, x| x[0] + x[1],
        &|p| p[0] + p[1],
        &|_| vec![1.0, 1.0],
        2,
        &[&[0.3, -1.7], &[2.5, 4.0], &[-3.0, 0.25]],
    );
    check_op(
        "a + 2.5",
        |_, x| x[0] + 2.5,
        &|p| p[0] + 2.5,
        &|_| vec![1.0],
        1,
        &[&[0.3], &[-7.0]],
    );
}

#[test]
fn sub() {
    check_op(
        "a - b",
        |_, x| x[0] - x[1],
        &|p| p[0] - p[1],
        &|_| vec![1.0, -1.0],
        2,
        &[&[0.3, -1.7], &[2.5, 4.0], &[-3.0, 0.25]],
    );
    check_op(
        "1.5 - a",
        |_, x| 1.5 - x[0],
        &|p| 1.5 - p[0],
        &|_| vec![-1.0],
        1,
        &[&[0.3], &[-7.0]],
    );
}

#[test]
fn mul() {
    check_op(
        "a * b",
        |_, x| x[0] * x[1],
        &|p| p[0] * p[1],
        &|p| vec![p[1], p[0]],
        2,
        &[&[0.3, -1.7], &[2.5, 4.0], &[-3.0, 0.25]],
    );
    check_op(
        "a * a",
        |_, x| x[0] * x[0],
        &|p| p[0] * p[0],
        &|p| vec![2.0 * p[0]],
        1,
        &[&[0.3], &[-2.1]],
    );
}

#[test]
fn div() {
    check_op(
        "a / b",
        |_, x| x[0] / x[1],
        &|p| p[0] / p[1],
        &|p| vec![1.0 / p[1], -p[0] / (p[1] * p[1])],
        2,
        &[&[0.3, -1.7], &[2.5, 4.0], &[-3.0, 0.75]],
    );
    check_op(
        "2 / a",
        |_, x| 2.0 / x[0],
        &|p| 2.0 / p[0],
        &|p| vec![-2.0 / (p[0] * p[0])],
        1,
        &[&[0.3], &[-2.1]],
    );
}

#[test]
fn neg() {
    check_op(
        "-a",
        |_, x| -x[0],
        &|p| -p[0],
        &|_| vec![-1.0],
        1,
        &[&[0.3], &[-2.1], &[0.0]],
    );
}

#[test]
fn powi() {
    for n in [-3, -2, -1, 0, 1, 2, 3, 4, 7] {
        check_op(
            &format!("a.powi({n})"),
            |_, x| x[0].powi(n),
            &|p| p[0].powi(n),
            &|p| vec![f64::from(n) * p[0].powi(n - 1)],
            1,
            &[&[0.7], &[1.3], &[-0.6], &[-1.9], &[2.2]],
        );
    }
    // at zero, for the exponents defined there (d/da a^0 = 0 even at a = 0, not 0 * 0^-1)
    for n in [0, 1, 2, 3] {
        check_op(
            &format!("a.powi({n}) at 0"),
            |_, x| x[0].powi(n),
            &|p| p[0].powi(n),
            &|p| {
                vec![if n == 0 {
                    0.0
                } else {
                    f64::from(n) * p[0].powi(n - 1)
                }]
            },
            1,
            &[&[0.0]],
        );
    }
}

#[test]
fn powf() {
    check_op(
        "a.powf(b)",
        |_, x| x[0].powf(x[1]),
        &|p| p[0].powf(p[1]),
        &|p| vec![p[1] * p[0].powf(p[1] - 1.0), p[0].ln() * p[0].powf(p[1])],
        2,
        &[&[0.7, 1.3], &[2.5, -0.8], &[1.2, 3.0], &[0.3, 0.5]],
    );
    check_op(
        "a.powf(2.5)",
        |_, x| x[0].powf(2.5),
        &|p| p[0].powf(2.5),
        &|p| vec![2.5 * p[0].powf(1.5)],
        1,
        &[&[0.7], &[3.1]],
    );
}

#[test]
fn sqrt() {
    check_op(
        "a.sqrt()",
        |_, x| x[0].sqrt(),
        &|p| p[0].sqrt(),
        &|p| vec![0.5 / p[0].sqrt()],
        1,
        &[&[0.3], &[2.0], &[9.5]],
    );
}

#[test]
fn exp() {
    check_op(
        "a.exp()",
        |_, x| x[0].exp(),
        &|p| p[0].exp(),
        &|p| vec![p[0].exp()],
        1,
        &[&[-2.0], &[0.3], &[3.0]],
    );
}

#[test]
fn ln() {
    check_op(
        "a.ln()",
        |_, x| x[0].ln(),
        &|p| p[0].ln(),
        &|p| vec![1.0 / p[0]],
        1,
        &[&[0.2], &[1.5], &[40.0]],
    );
}

#[test]
fn sin() {
    check_op(
        "a.sin()",
        |_, x| x[0].sin(),
        &|p| p[0].sin(),
        &|p| vec![p[0].cos()],
        1,
        &[&[-2.0], &[0.4], &[3.0], &[0.0]],
    );
}

#[test]
fn cos() {
    check_op(
        "a.cos()",
        |_, x| x[0].cos(),
        &|p| p[0].cos(),
        &|p| vec![-p[0].sin()],
        1,
        &[&[-2.0], &[0.4], &[3.0], &[0.0]],
    );
}

#[test]
fn tan() {
    check_op(
        "a.tan()",
        |_, x| x[0].tan(),
        &|p| p[0].tan(),
        &|p| vec![1.0 / p[0].cos().powi(2)],
        1,
        &[&[-1.2], &[0.3], &[1.0], &[2.5]],
    );
}

#[test]
fn tanh() {
    check_op(
        "a.tanh()",
        |_, x| x[0].tanh(),
        &|p| p[0].tanh(),
        &|p| vec![1.0 / p[0].cosh().powi(2)],
        1,
        &[&[-2.0], &[0.1], &[1.5]],
    );
}

#[test]
fn atan2_in_all_four_quadrants() {
    // (y, x) in quadrants I, II, III, IV, and on the positive x axis; the branch cut (the
    // negative x axis) is a discontinuity and is not differentiated across.
    let points: &[&[f64]] = &[
        &[1.0, 2.0],
        &[1.5, -0.5],
        &[-0.7, -1.2],
        &[-2.0, 0.8],
        &[0.0, 1.3],
    ];
    check_op(
        "y.atan2(x)",
        |_, x| x[0].atan2(x[1]),
        &|p| p[0].atan2(p[1]),
        &|p| {
            let r2 = p[0] * p[0] + p[1] * p[1];
            vec![p[1] / r2, -p[0] / r2]
        },
        2,
        points,
    );
    // the quadrants really are distinguished: atan2 is not atan(y / x)
    let g = Graph::new();
    let (y, x) = (g.symbol("y"), g.symbol("x"));
    let e = y.atan2(x);
    let v = g.eval(&[e], &[(y, -0.7), (x, -1.2)]).unwrap()[0];
    assert!(v < -std::f64::consts::FRAC_PI_2, "quadrant III: {v}");
}

/// The three fused multiply-adds: `mul_add` directly, and `a b - c`, `c - a b` as
/// [`Graph::fused_multiply_adds`] contracts them (one rounding each, as `f64::mul_add`).
#[test]
fn fused_multiply_adds() {
    fn fused<'g>(g: &'g Graph, e: Expr<'g>) -> Expr<'g> {
        g.fused_multiply_adds(&[e]).unwrap()[0]
    }
    let points: &[&[f64]] = &[
        &[1.5, -0.3, 2.0],
        &[-0.7, 2.5, 0.1],
        &[0.1 + 0.2, 3.0, -0.9],
    ];
    check_op(
        "a.mul_add(b, c)",
        |_, x| x[0].mul_add(x[1], x[2]),
        &|p| p[0].mul_add(p[1], p[2]),
        &|p| vec![p[1], p[0], 1.0],
        3,
        points,
    );
    check_op(
        "a b - c, fused",
        |g, x| fused(g, x[0] * x[1] - x[2]),
        &|p| p[0].mul_add(p[1], -p[2]),
        &|p| vec![p[1], p[0], -1.0],
        3,
        points,
    );
    check_op(
        "c - a b, fused",
        |g, x| fused(g, x[2] - x[0] * x[1]),
        &|p| (-p[0]).mul_add(p[1], p[2]),
        &|p| vec![-p[1], -p[0], 1.0],
        3,
        points,
    );
    // One rounding, not two: (1 + e)(1 - e) - 1 is -e^2 fused, 0 when the product is rounded.
    let e = 2f64.powi(-30);
    let g = Graph::new();
    let x = g.symbols("x", 3);
    let f = fused(&g, x[0] * x[1] - x[2]);
    let v = g.eval(&[f], &[(x[0], 1.0 + e), (x[1], 1.0 - e), (x[2], 1.0)]);
    assert_eq!(v.unwrap()[0], -e * e);
}

#[test]
fn abs_on_both_sides() {
    check_op(
        "a.abs()",
        |_, x| x[0].abs(),
        &|p| p[0].abs(),
        &|p| vec![if p[0] < 0.0 { -1.0 } else { 1.0 }],
        1,
        &[&[-1.3], &[-0.01], &[0.8], &[2.0]],
    );
}

#[test]
fn min_and_max_on_both_sides() {
    let points: &[&[f64]] = &[&[1.0, 2.0], &[2.0, 1.0], &[-0.5, -3.0], &[-3.0, 0.2]];
    check_op(
        "a.min(b)",
        |_, x| x[0].min(x[1]),
        &|p| p[0].min(p[1]),
        &|p| {
            if p[0] < p[1] {
                vec![1.0, 0.0]
            } else {
                vec![0.0, 1.0]
            }
        },
        2,
        points,
    );
    check_op(
        "a.max(b)",
        |_, x| x[0].max(x[1]),
        &|p| p[0].max(p[1]),
        &|p| {
            if p[0] > p[1] {
                vec![1.0, 0.0]
            } else {
                vec![0.0, 1.0]
            }
        },
        2,
        points,
    );
    // a constant operand
    check_op(
        "a.max(0.5)",
        |_, x| x[0].max(0.5),
        &|p| p[0].max(0.5),
        &|p| vec![if p[0] > 0.5 { 1.0 } else { 0.0 }],
        1,
        &[&[0.2], &[1.7]],
    );
}

type CmpFn = fn(f64, f64) -> bool;
type CondFn = for<'g> fn(Expr<'g>, Expr<'g>) -> costate_codegen::Cond<'g>;

/// Every comparison, as the engine's condition builder and as the `f64` comparison.
const CMPS: [(&str, CondFn, CmpFn); 6] = [
    ("lt", |a, b| a.lt(b), |a, b| a < b),
    ("le", |a, b| a.le(b), |a, b| a <= b),
    ("gt", |a, b| a.gt(b), |a, b| a > b),
    ("ge", |a, b| a.ge(b), |a, b| a >= b),
    ("eq", |a, b| a.eq_to(b), |a, b| a == b),
    ("ne", |a, b| a.ne_to(b), |a, b| a != b),
];

/// The two branches of the selects below, and their partials in (x0, x1).
fn then_branch(p: &[f64]) -> f64 {
    p[0].sin() * p[1]
}
fn else_branch(p: &[f64]) -> f64 {
    p[0] - p[1] * p[1]
}
fn then_partials(p: &[f64]) -> Vec<f64> {
    vec![p[0].cos() * p[1], p[0].sin()]
}
fn else_partials(p: &[f64]) -> Vec<f64> {
    vec![1.0, -2.0 * p[1]]
}

#[test]
fn select_with_each_comparison_on_a_separate_condition() {
    // select(x2 CMP 1, sin(x0) x1, x0 - x1^2): the condition's operand x2 is bound at,
    // below and above 1 (so `eq` and `ne` take both branches too); the derivative is that of
    // the branch taken, and zero with respect to x2.
    for (cmp_name, cond, holds) in CMPS {
        for c in [0.5, 1.0, 1.5] {
            let points: &[&[f64]] = &[&[0.4, -1.3, c], &[-2.0, 0.7, c]];
            check_op(
                &format!("select(x2 {cmp_name} 1, ..)"),
                |g, x| cond(x[2], g.constant(1.0)).select(x[0].sin() * x[1], x[0] - x[1] * x[1]),
                &|p| {
                    if holds(p[2], 1.0) {
                        then_branch(p)
                    } else {
                        else_branch(p)
                    }
                },
                &|p| {
                    if holds(p[2], 1.0) {
                        then_partials(p)
                    } else {
                        else_partials(p)
                    }
                },
                2,
                points,
            );
        }
    }
}

#[test]
fn select_on_its_differentiated_operands_on_both_sides() {
    // select(x0 CMP x1, ..): the condition depends on the differentiated variables; away from
    // x0 = x1 the derivative is that of the branch taken, on either side.
    for (cmp_name, cond, holds) in CMPS {
        let points: &[&[f64]] = &[&[0.4, 1.3], &[1.3, 0.4], &[-2.0, -0.5], &[0.5, -2.0]];
        check_op(
            &format!("select(x0 {cmp_name} x1, ..)"),
            |_, x| cond(x[0], x[1]).select(x[0].sin() * x[1], x[0] - x[1] * x[1]),
            &|p| {
                if holds(p[0], p[1]) {
                    then_branch(p)
                } else {
                    else_branch(p)
                }
            },
            &|p| {
                if holds(p[0], p[1]) {
                    then_partials(p)
                } else {
                    else_partials(p)
                }
            },
            2,
            points,
        );
    }
}

#[test]
fn select_takes_else_on_nan() {
    let g = Graph::new();
    let x = g.symbol("x");
    for (name, cond, _) in CMPS {
        let e = cond(x, g.constant(0.0)).select(1.0, 2.0);
        let v = g.eval(&[e], &[(x, f64::NAN)]).unwrap()[0];
        // every comparison with NaN is false, so `!=` is the only one that holds
        let expected = if name == "ne" { 1.0 } else { 2.0 };
        assert_eq!(v, expected, "select(NaN {name} 0, 1, 2)");
    }
}

// ---- the simplifier ---------------------------------------------------------------------

#[test]
fn times_zero_is_the_constant_zero() {
    let g = Graph::new();
    let x = g.symbol("x");
    assert_eq!((x * 0.0).as_const(), Some(0.0));
    assert_eq!((0.0 * x).as_const(), Some(0.0));
    assert!((x.sin() * g.constant(0.0)).is_zero());
}

#[test]
fn identities_return_the_operand_node() {
    let g = Graph::new();
    let x = g.symbol("x");
    assert_eq!(x * 1.0, x);
    assert_eq!(1.0 * x, x);
    assert_eq!(x + 0.0, x);
    assert_eq!(0.0 + x, x);
    assert_eq!(x - 0.0, x);
    assert_eq!(x / 1.0, x);
    assert_eq!(-(-x), x);
    let s = x.sin();
    assert_eq!(-(-s), s);
    assert_eq!(x.powi(1), x);
    assert_eq!(x.powi(0).as_const(), Some(1.0));
    // none of these is the same as x
    assert_ne!(x * 2.0, x);
    assert_ne!(x + 1.0, x);
    assert_ne!(-x, x);
}

#[test]
fn x_minus_x_is_zero() {
    let g = Graph::new();
    let x = g.symbol("x");
    assert_eq!((x - x).as_const(), Some(0.0));
    let e = x.sin() * x + 3.0;
    assert_eq!((e - e).as_const(), Some(0.0));
    assert_eq!((x - g.symbol("y")).as_const(), None);
}

#[test]
fn power_chains_multiply_exponents() {
    let g = Graph::new();
    let x = g.symbol("x");
    assert_eq!(x.powi(2).powi(3), x.powi(6));
    assert_eq!(x.powi(-1).powi(3), x.powi(-3));
    assert_eq!(x.powi(3).powi(-2), x.powi(-6));
    assert_ne!(x.powi(2).powi(3), x.powi(5));
    // and the value is still right
    let e = x.powi(2).powi(3);
    assert_eq!(g.eval(&[e], &[(x, 1.5)]).unwrap()[0], 1.5f64.powi(6));
}

#[test]
fn trigonometry_of_constants_folds() {
    let g = Graph::new();
    let zero = g.constant(0.0);
    assert_eq!(zero.sin().as_const(), Some(0.0));
    assert_eq!(zero.cos().as_const(), Some(1.0));
    assert_eq!(zero.tan().as_const(), Some(0.0));
    assert_eq!(g.constant(0.3).sin().as_const(), Some(0.3f64.sin()));
    assert_eq!(
        g.constant(2.0).atan2(-1.0).as_const(),
        Some(2.0f64.atan2(-1.0))
    );
    assert_eq!(
        (g.constant(2.0) * 3.0 + 1.5).as_const(),
        Some(2.0f64 * 3.0 + 1.5)
    );
}

#[test]
fn commutative_operands_have_one_canonical_order() {
    let g = Graph::new();
    let (a, b) = (g.symbol("a"), g.symbol("b"));
    let (c, d) = (a.sin(), b.exp());
    assert_eq!(a + b, b + a);
    assert_eq!(a * b, b * a);
    assert_eq!(a.min(b), b.min(a));
    assert_eq!(a.max(b), b.max(a));
    assert_eq!(c + d, d + c);
    assert_eq!(c * d, d * c);
    // non-commutative operations keep their order
    assert_ne!(a - b, b - a);
    assert_ne!(a / b, b / a);
    assert_ne!(a.atan2(b), b.atan2(a));
    assert_ne!(a.powf(b), b.powf(a));
}

/// A named expression and the test its value must pass.
type Case<'g> = (&'static str, Expr<'g>, fn(f64) -> bool);

#[test]
fn folding_to_nan_or_infinity_is_refused() {
    let g = Graph::new();
    let minus_one = g.constant(-1.0);
    let zero = g.constant(0.0);
    let inf = g.constant(f64::INFINITY);
    let cases: Vec<Case<'_>> = vec![
        ("ln(-1)", minus_one.ln(), f64::is_nan),
        ("ln(0)", zero.ln(), |v| v == f64::NEG_INFINITY),
        ("sqrt(-1)", minus_one.sqrt(), f64::is_nan),
        ("1 / 0", g.constant(1.0) / zero, |v| v == f64::INFINITY),
        ("-1 / 0", minus_one / zero, |v| v == f64::NEG_INFINITY),
        ("0 / 0", zero / zero, f64::is_nan),
        ("0^-1", zero.powi(-1), |v| v == f64::INFINITY),
        ("exp(1000)", g.constant(1000.0).exp(), |v| {
            v == f64::INFINITY
        }),
        ("(-1)^0.5", minus_one.powf(0.5), f64::is_nan),
        ("inf - inf", inf - inf, f64::is_nan),
        ("inf * 0", inf * zero, f64::is_nan),
        ("inf / inf", inf / inf, f64::is_nan),
    ];
    for (name, e, expected) in cases {
        assert_eq!(e.as_const(), None, "{name} was folded to a constant");
        let v = g.eval(&[e], &[]).unwrap()[0];
        assert!(expected(v), "{name} evaluates to {v}");
    }
}

#[test]
fn without_simplification_nothing_is_folded() {
    let g = Graph::without_simplification();
    let x = g.symbol("x");
    let two = g.constant(2.0);
    let zero = g.constant(0.0);
    let sum = two + 3.0;
    assert_eq!(sum.as_const(), None);
    assert_eq!(g.eval(&[sum], &[]).unwrap()[0], 5.0);
    assert_eq!(zero.sin().as_const(), None);
    assert_eq!((x * 0.0).as_const(), None);
    assert_ne!(x * 1.0, x);
    assert_ne!(x + 0.0, x);
    assert_ne!(-(-x), x);
    assert_eq!((x - x).as_const(), None);
    assert_ne!(x.powi(2).powi(3), x.powi(6));
    assert_ne!(x.powi(1), x);
    // but hash-consing still shares equal nodes
    assert_eq!(x.sin() + 1.0, x.sin() + 1.0);
    let e = (x * 0.0) + (x - x);
    let v = g.eval(&[e], &[(x, 1.25)]).unwrap()[0];
    assert_eq!(v, 0.0);
    // the graph really holds every node written: x, 0, x*0, x-x, the sum, plus the rest
    let before = g.len();
    let _ = x * 1.0 + 0.0;
    assert!(g.len() > before);
}
