//! The Rust that build.rs emitted computes exactly what the interpreter computes on the same
//! graph (after the emitter's shared-reciprocal pass, which it applies by default), and the op
//! counts it reports are the graph's: emission loses and adds nothing.

use costate_benches as emitted;
use costate_codegen::{Expr, Graph, models};

/// An emitted lambda-Hessian: `(x, u, lambda, packed lower triangle)`.
type LamHess<const NU: usize, const NH: usize> =
    fn(&[f64; 4], &[f64; NU], &[f64; 4], &mut [f64; NH]);

/// Points spread over the benchmark ranges.
fn points() -> Vec<([f64; 4], [f64; 2], [f64; 4])> {
    (0..16)
        .map(|k| {
            let t = k as f64;
            (
                [
                    1.1 + 0.01 * t,
                    0.3 * t.sin(),
                    0.9 + 0.02 * t.cos(),
                    0.8 + 0.01 * t,
                ],
                [0.5 * (1.3 * t).sin(), -0.2 * t],
                [(0.7 * t).cos(), 0.4, -(0.3 * t).sin(), 1.0 - 0.05 * t],
            )
        })
        .collect()
}

fn check<const NU: usize, const NZ: usize, const NH: usize>(
    model: for<'g> fn(&'g Graph) -> models::DiscreteModel<'g>,
    step: fn(&[f64; 4], &[f64; NU], &mut [f64; 4]),
    jac: fn(&[f64; 4], &[f64; NU], &mut [[f64; NZ]; 4]),
    lamhess: LamHess<NU, NH>,
    lamhess_parts: LamHess<NU, NH>,
) {
    let g = Graph::new();
    run(&g, model(&g), step, jac, lamhess, lamhess_parts);
}

fn run<'g, const NU: usize, const NZ: usize, const NH: usize>(
    g: &'g Graph,
    m: models::DiscreteModel<'g>,
    step: fn(&[f64; 4], &[f64; NU], &mut [f64; 4]),
    jac: fn(&[f64; 4], &[f64; NU], &mut [[f64; NZ]; 4]),
    lamhess: LamHess<NU, NH>,
    lamhess_parts: LamHess<NU, NH>,
) {
    let xu = m.xu();
    let inputs: Vec<_> = m.x.iter().chain(&m.u).chain(&m.lambda).copied().collect();
    let emitted_form = |e: &[Expr<'g>]| g.with_shared_reciprocals(e).unwrap();
    let step_exprs = emitted_form(&m.step);
    let jac_exprs = emitted_form(g.jacobian(&m.step, &xu).unwrap().entries());
    let hess_exprs = emitted_form(g.lambda_hessian(&m.step, &m.lambda, &xu).unwrap().lower());
    let step_tape = g.tape(&step_exprs, &inputs).unwrap();
    let jac_tape = g.tape(&jac_exprs, &inputs).unwrap();
    let hess_tape = g.tape(&hess_exprs, &inputs).unwrap();
    for (x, u2, lam) in points() {
        let u: [f64; NU] = std::array::from_fn(|i| u2[i]);
        let at: Vec<f64> = x.iter().chain(&u).chain(&lam).copied().collect();
        let mut next = [0.0; 4];
        step(&x, &u, &mut next);
        assert_eq!(
            next.to_vec(),
            step_tape.eval(&at).unwrap(),
            "{} step",
            m.name
        );
        let mut jo = [[0.0; NZ]; 4];
        jac(&x, &u, &mut jo);
        let flat: Vec<f64> = jo.iter().flatten().copied().collect();
        assert_eq!(flat, jac_tape.eval(&at).unwrap(), "{} jacobian", m.name);
        let mut ho = [0.0; NH];
        lamhess(&x, &u, &lam, &mut ho);
        assert_eq!(
            ho.to_vec(),
            hess_tape.eval(&at).unwrap(),
            "{} hessian",
            m.name
        );
        let mut parts = [0.0; NH];
        lamhess_parts(&x, &u, &lam, &mut parts);
        assert_eq!(parts, ho, "{} hessian emitted in parts", m.name);
    }
    let count = |name: String| {
        emitted::OP_COUNTS
            .iter()
            .find(|c| c.0 == name)
            .map(|c| c.1)
            .unwrap()
    };
    let ops = |e: &[Expr<'g>]| g.op_count(e).unwrap().total();
    assert_eq!(count(format!("{}_step", m.name)), ops(&step_exprs));
    assert_eq!(count(format!("{}_jac", m.name)), ops(&jac_exprs));
    assert_eq!(count(format!("{}_lamhess", m.name)), ops(&hess_exprs));
}

#[test]
fn cartpole() {
    check(
        models::cartpole,
        emitted::cartpole_step,
        emitted::cartpole_jac,
        emitted::cartpole_lamhess,
        emitted::cartpole_lamhess_parts,
    );
}

#[test]
fn arm2() {
    check(
        models::arm2,
        emitted::arm2_step,
        emitted::arm2_jac,
        emitted::arm2_lamhess,
        emitted::arm2_lamhess_parts,
    );
}

#[test]
fn rocket() {
    check(
        models::rocket,
        emitted::rocket_step,
        emitted::rocket_jac,
        emitted::rocket_lamhess,
        emitted::rocket_lamhess_parts,
    );
}
