//! Snapshots of emitted code, formatted with prettyplease, so every change to what the compiler
//! sees is reviewed (see DEVELOPMENT.md for updating them).

use costate_codegen::{Emitted, Expr, FunctionBuilder, Graph, integrate, models};

fn pretty(e: &Emitted) -> String {
    let file: syn::File = syn::parse2(e.tokens.clone()).expect("emitted code parses");
    format!("// {}\n{}", e.ops, prettyplease::unparse(&file))
}

#[test]
fn polynomial() {
    let g = Graph::new();
    let x = g.symbols("x", 1);
    let p = 3.0 * x[0].powi(3) - 2.0 * x[0].powi(2) + x[0] - 7.0;
    let dp = g.gradient(p, &x).unwrap();
    let e = FunctionBuilder::new(&g, "polynomial")
        .input("x", &x)
        .output_vector("value", &[p])
        .output_vector("derivative", &dp)
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn trigonometric_chain() {
    let g = Graph::new();
    let x = g.symbols("x", 1);
    let f = x[0].sin().cos().tan().tanh();
    let df = g.gradient(f, &x).unwrap();
    let e = FunctionBuilder::new(&g, "trig_chain")
        .input("x", &x)
        .output_vector("value", &[f])
        .output_vector("derivative", &df)
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn shared_subexpressions_are_computed_once() {
    // r = sqrt(x^2 + y^2) appears in all three outputs and in their gradients.
    let g = Graph::new();
    let p = g.symbols("p", 2);
    let r = (p[0].powi(2) + p[1].powi(2)).sqrt();
    let outputs = [r, p[0] / r, p[1] / r];
    let jac = g.jacobian(&outputs, &p).unwrap();
    let e = FunctionBuilder::new(&g, "polar")
        .input("p", &p)
        .output_vector("value", &outputs)
        .output_matrix("jac", &jac)
        .emit()
        .unwrap();
    assert_eq!(e.tokens.to_string().matches(". sqrt ()").count(), 1);
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn select_takes_the_derivative_of_the_branch() {
    // a soft-saturated force: linear inside |f| < 1, quadratic-to-constant outside
    let g = Graph::new();
    let f = g.symbols("f", 1);
    let s = f[0]
        .abs()
        .lt(1.0)
        .select(f[0], f[0].tanh() + 0.5 * f[0].min(2.0));
    let ds = g.gradient(s, &f).unwrap();
    let e = FunctionBuilder::new(&g, "saturation")
        .input("f", &f)
        .output_vector("value", &[s])
        .output_vector("derivative", &ds)
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn cartpole_jacobian() {
    let g = Graph::new();
    let m = models::cartpole(&g);
    let jac = g.jacobian(&m.step, &m.xu()).unwrap();
    let e = FunctionBuilder::new(&g, "cartpole_jac")
        .input("x", &m.x)
        .input("u", &m.u)
        .output_matrix("jac", &jac)
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn pendulum_lambda_hessian() {
    // theta'' = -g/l sin(theta) - b theta' + u / (m l^2), one semi-implicit Euler step
    let g = Graph::new();
    let (x, u, lam) = (g.symbols("x", 2), g.symbols("u", 1), g.symbols("lam", 2));
    let acc = |q: &[_], qd: &[_], u: &[_]| {
        let q: &[costate_codegen::Expr<'_>] = q;
        vec![-9.81 * q[0].sin() - 0.1 * qd[0] + u[0]]
    };
    let step = integrate::semi_implicit_euler(acc, &x, &u, 0.01).unwrap();
    let xu: Vec<_> = x.iter().chain(&u).copied().collect();
    let h = g.lambda_hessian(&step, &lam, &xu).unwrap();
    let e = FunctionBuilder::new(&g, "pendulum_lamhess")
        .input("x", &x)
        .input("u", &u)
        .input("lam", &lam)
        .output_lower("hess", &h)
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn large_bodies_split_into_parts() {
    // a bound of 3 statements forces parts that hand intermediates on through `work`
    let g = Graph::new();
    let x = g.symbols("x", 2);
    let r = (x[0].powi(2) + x[1].powi(2)).sqrt();
    let f = [r.sin() * x[0], r.cos() * x[1]];
    let e = FunctionBuilder::new(&g, "split")
        .input("x", &x)
        .output_vector("f", &f)
        .max_statements(3)
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn libm_math_for_no_std() {
    // sin and cos of one argument become one sincos call; powi becomes multiplications
    let g = Graph::new();
    let q = g.symbols("q", 2);
    let tip = [q[0].cos() + q[1].powi(3), q[0].sin() * q[1].sqrt()];
    let jac = g.jacobian(&tip, &q).unwrap();
    let e = FunctionBuilder::new(&g, "tip_jac")
        .input("q", &q)
        .output_matrix("jac", &jac)
        .libm(quote::quote!(::libm))
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn fused_multiply_adds() {
    // a product feeding only a sum or difference becomes one mul_add (c - ab and ab - c too);
    // x0 x1 also feeds the second output, so it stays a product
    let g = Graph::new();
    let x = g.symbols("x", 3);
    let p = x[0] * x[1];
    let outputs = [p + x[2], x[2] - x[1] * x[2], x[0] * x[2] - p];
    let e = FunctionBuilder::new(&g, "fused")
        .input("x", &x)
        .output_vector("y", &outputs)
        .fused_multiply_add(true)
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}

#[test]
fn nalgebra_formats() {
    // a pendulum step read from an SVector, its Jacobian into an SMatrix (column-major) and
    // its lambda-Hessian whole into a symmetric SMatrix, through a re-exported nalgebra
    let g = Graph::new();
    let (x, u, lam) = (g.symbols("x", 2), g.symbols("u", 1), g.symbols("lam", 2));
    fn acc<'g>(q: &[Expr<'g>], _: &[Expr<'g>], u: &[Expr<'g>]) -> Vec<Expr<'g>> {
        vec![-9.81 * q[0].sin() + u[0]]
    }
    let step = integrate::semi_implicit_euler(acc, &x, &u, 0.01).unwrap();
    let jac = g.jacobian(&step, &x).unwrap();
    let h = g.lambda_hessian(&step, &lam, &x).unwrap();
    let e = FunctionBuilder::new(&g, "pendulum_derivatives")
        .input_svector("x", &x)
        .input("u", &u)
        .input_svector("lam", &lam)
        .output_svector("next", &step)
        .output_smatrix("fx", &jac)
        .output_symmetric_smatrix("hxx", &h)
        .nalgebra(quote::quote!(::costate::nalgebra))
        .emit()
        .unwrap();
    insta::assert_snapshot!(pretty(&e));
}
