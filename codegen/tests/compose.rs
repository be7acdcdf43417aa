//! Composition: a function built once at its own symbols and applied by substitution gives
//! the same values, the same derivatives and (by hash-consing) the same nodes as building the
//! expressions directly at the arguments.

mod common;

use costate_codegen::{Error, Expr, Graph, integrate, models};

type Ode = for<'g> fn(&[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>;

const MODELS: [(&str, Ode, usize, usize, f64); 3] = [
    ("cartpole", models::cartpole_ode, 4, 1, 0.05),
    ("arm2", models::arm2_ode, 4, 2, 0.01),
    ("rocket", models::rocket_ode, 4, 1, 0.0332),
];

fn point(n: usize) -> Vec<f64> {
    (0..n).map(|k| 0.9 + 0.13 * k as f64).collect()
}

/// RK4 through a `Function` built at fresh symbols is the RK4 step built directly: the same
/// nodes, so the same values and op counts.
#[test]
fn rk4_through_a_function_is_the_direct_step() {
    for (name, ode, nx, nu, dt) in MODELS {
        let g = Graph::new();
        let (xs, us) = (g.symbols("xs", nx), g.symbols("us", nu));
        let f = g.function(&[&xs, &us], &ode(&xs, &us)).unwrap();
        let (x, u) = (g.symbols("x", nx), g.symbols("u", nu));
        let composed = integrate::rk4(&f, &x, &u, dt).unwrap();
        let direct = integrate::rk4(ode, &x, &u, dt).unwrap();
        assert_eq!(composed, direct, "{name}: not the same nodes");
    }
}

/// Derivatives through substituted expressions equal central differences of the composed map.
#[test]
fn jacobians_through_a_function_equal_differences() {
    for (_, ode, nx, nu, dt) in MODELS {
        let g = Graph::new();
        let (xs, us) = (g.symbols("xs", nx), g.symbols("us", nu));
        let f = g.function(&[&xs, &us], &ode(&xs, &us)).unwrap();
        let (x, u) = (g.symbols("x", nx), g.symbols("u", nu));
        // two steps, so the second call substitutes non-trivial expressions
        let once = integrate::rk4(&f, &x, &u, dt).unwrap();
        let twice = integrate::rk4(&f, &once, &u, dt).unwrap();
        let xu: Vec<Expr<'_>> = x.iter().chain(&u).copied().collect();
        common::assert_jacobian_equals_differences(&g, &twice, &xu, &point(nx + nu), 1e-6);
    }
}

/// Free symbols (parameters) are shared by every call; bound ones are replaced all at once.
#[test]
fn substitution_is_simultaneous_and_leaves_free_symbols() {
    let g = Graph::new();
    let (a, b, p) = (g.symbol("a"), g.symbol("b"), g.symbol("p"));
    let f = a * p + b.sin();
    // swap a and b: each image is taken as given, not substituted again
    let swapped = g.substitute(&[f], &[(a, b), (b, a)]).unwrap();
    assert_eq!(swapped[0], b * p + a.sin());
    let lin = g.function(&[&[a], &[b]], &[f]).unwrap();
    let y = g.symbol("y");
    let at = lin.call(&[&[y * 2.0], &[g.constant(0.0)]]).unwrap();
    assert_eq!(at[0], y * 2.0 * p);
    let v = g.eval(&at, &[(y, 1.5), (p, 3.0)]).unwrap();
    assert_eq!(v[0], 9.0);
}

#[test]
fn misuse_is_an_error() {
    let g = Graph::new();
    let x = g.symbols("x", 2);
    let f = g.function(&[&x], &[x[0] * x[1]]).unwrap();
    assert!(matches!(
        f.call(&[&x[..1]]),
        Err(Error::LengthMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
    assert!(matches!(
        f.call(&[&x, &x]),
        Err(Error::LengthMismatch {
            expected: 1,
            found: 2,
            ..
        })
    ));
    assert!(matches!(
        g.function(&[&x, &x[..1]], &[x[0]]),
        Err(Error::DuplicateSymbol { .. })
    ));
    assert!(matches!(
        g.substitute(&[x[0]], &[(x[0] + 1.0, x[1])]),
        Err(Error::NotASymbol { .. })
    ));
    let other = Graph::new();
    let y = other.symbol("y");
    assert!(matches!(f.call(&[&[y, y]]), Err(Error::ForeignExpr { .. })));
    // an ODE that returns the wrong number of rates
    let u = g.symbols("u", 1);
    fn short<'g>(x: &[Expr<'g>], _: &[Expr<'g>]) -> Vec<Expr<'g>> {
        vec![x[0]]
    }
    assert!(matches!(
        integrate::rk4(short, &x, &u, 0.1),
        Err(Error::LengthMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
}
