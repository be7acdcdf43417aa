//! The Rust that build.rs emitted computes exactly what the interpreter computes on the same
//! graph (in its emission form: the rewrites the emitter applies by default; fused where
//! the function fuses multiply-adds), the split form equals the whole one bit for bit, the
//! libm forms agree to rounding, and the op counts the emitter reports are the graph's:
//! emission loses and adds nothing.

use costate_benches as emitted;
use costate_codegen::{Expr, Graph, models};

type Step<const NU: usize> = fn(&[f64; 4], &[f64; NU], &mut [f64; 4]);
type Jac<const NU: usize, const NZ: usize> = fn(&[f64; 4], &[f64; NU], &mut [[f64; NZ]; 4]);
type LamHess<const NU: usize, const NH: usize> =
    fn(&[f64; 4], &[f64; NU], &[f64; 4], &mut [f64; NH]);

/// The functions build.rs emitted for one model.
struct Functions<const NU: usize, const NZ: usize, const NH: usize> {
    step: Step<NU>,
    jac: Jac<NU, NZ>,
    jac_fma: Jac<NU, NZ>,
    jac_libm: Jac<NU, NZ>,
    jac_libm_fma: Jac<NU, NZ>,
    lamhess: LamHess<NU, NH>,
    lamhess_parts: LamHess<NU, NH>,
    lamhess_fma: LamHess<NU, NH>,
    lamhess_libm: LamHess<NU, NH>,
    lamhess_libm_fma: LamHess<NU, NH>,
}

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

/// Equal to rounding: libm's sin and cos may differ from std's in the last bit.
fn close(a: &[f64], b: &[f64], what: &str) {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-13 * scale, "{what}[{k}]: {x} vs {y}");
    }
}

fn check<'g, const NU: usize, const NZ: usize, const NH: usize>(
    g: &'g Graph,
    m: models::DiscreteModel<'g>,
    f: Functions<NU, NZ, NH>,
) {
    let xu = m.xu();
    let inputs: Vec<_> = m.x.iter().chain(&m.u).chain(&m.lambda).copied().collect();
    let emitted_form = |e: &[Expr<'g>]| g.emission_form(e).unwrap();
    let step_exprs = emitted_form(&m.step);
    let jac_exprs = emitted_form(g.jacobian(&m.step, &xu).unwrap().entries());
    let hess_exprs = emitted_form(g.lambda_hessian(&m.step, &m.lambda, &xu).unwrap().lower());
    let fused = |e: &[Expr<'g>]| g.fused_multiply_adds(e).unwrap();
    let (jac_fused, hess_fused) = (fused(&jac_exprs), fused(&hess_exprs));
    let step_tape = g.tape(&step_exprs, &inputs).unwrap();
    let jac_tape = g.tape(&jac_exprs, &inputs).unwrap();
    let hess_tape = g.tape(&hess_exprs, &inputs).unwrap();
    let jac_fused_tape = g.tape(&jac_fused, &inputs).unwrap();
    let hess_fused_tape = g.tape(&hess_fused, &inputs).unwrap();
    for (x, u2, lam) in points() {
        let u: [f64; NU] = std::array::from_fn(|i| u2[i]);
        let at: Vec<f64> = x.iter().chain(&u).chain(&lam).copied().collect();
        let name = m.name;

        let mut next = [0.0; 4];
        (f.step)(&x, &u, &mut next);
        assert_eq!(next.to_vec(), step_tape.eval(&at).unwrap(), "{name} step");

        let jac_of = |jac: Jac<NU, NZ>| {
            let mut out = [[0.0; NZ]; 4];
            jac(&x, &u, &mut out);
            out.iter().flatten().copied().collect::<Vec<f64>>()
        };
        let flat = jac_of(f.jac);
        assert_eq!(flat, jac_tape.eval(&at).unwrap(), "{name} jacobian");
        let flat_fma = jac_of(f.jac_fma);
        assert_eq!(
            flat_fma,
            jac_fused_tape.eval(&at).unwrap(),
            "{name} fused jacobian"
        );
        close(&flat_fma, &flat, &format!("{name} jacobian, fused"));
        close(
            &jac_of(f.jac_libm),
            &flat,
            &format!("{name} jacobian with libm"),
        );
        close(
            &jac_of(f.jac_libm_fma),
            &flat_fma,
            &format!("{name} jacobian, fused, libm"),
        );

        let hess_of = |hess: LamHess<NU, NH>| {
            let mut out = [0.0; NH];
            hess(&x, &u, &lam, &mut out);
            out.to_vec()
        };
        let ho = hess_of(f.lamhess);
        assert_eq!(ho, hess_tape.eval(&at).unwrap(), "{name} hessian");
        assert_eq!(
            hess_of(f.lamhess_parts),
            ho,
            "{name} hessian emitted in parts"
        );
        let ho_fma = hess_of(f.lamhess_fma);
        assert_eq!(
            ho_fma,
            hess_fused_tape.eval(&at).unwrap(),
            "{name} fused hessian"
        );
        close(&ho_fma, &ho, &format!("{name} hessian, fused"));
        close(
            &hess_of(f.lamhess_libm),
            &ho,
            &format!("{name} hessian with libm"),
        );
        close(
            &hess_of(f.lamhess_libm_fma),
            &ho_fma,
            &format!("{name} hessian, fused, libm"),
        );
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
    assert_eq!(count(format!("{}_lamhess_parts", m.name)), ops(&hess_exprs));
    // a fused multiply-add counts as the multiplication and the addition it replaces
    assert_eq!(count(format!("{}_jac_fma", m.name)), ops(&jac_fused));
    assert_eq!(count(format!("{}_lamhess_fma", m.name)), ops(&hess_fused));
}

#[test]
fn cartpole() {
    let g = Graph::new();
    let f = Functions {
        step: emitted::cartpole_step,
        jac: emitted::cartpole_jac,
        jac_fma: emitted::cartpole_jac_fma,
        jac_libm: emitted::cartpole_jac_libm,
        jac_libm_fma: emitted::cartpole_jac_libm_fma,
        lamhess: emitted::cartpole_lamhess,
        lamhess_parts: emitted::cartpole_lamhess_parts,
        lamhess_fma: emitted::cartpole_lamhess_fma,
        lamhess_libm: emitted::cartpole_lamhess_libm,
        lamhess_libm_fma: emitted::cartpole_lamhess_libm_fma,
    };
    check(&g, models::cartpole(&g), f);
}

#[test]
fn arm2() {
    let g = Graph::new();
    let f = Functions {
        step: emitted::arm2_step,
        jac: emitted::arm2_jac,
        jac_fma: emitted::arm2_jac_fma,
        jac_libm: emitted::arm2_jac_libm,
        jac_libm_fma: emitted::arm2_jac_libm_fma,
        lamhess: emitted::arm2_lamhess,
        lamhess_parts: emitted::arm2_lamhess_parts,
        lamhess_fma: emitted::arm2_lamhess_fma,
        lamhess_libm: emitted::arm2_lamhess_libm,
        lamhess_libm_fma: emitted::arm2_lamhess_libm_fma,
    };
    check(&g, models::arm2(&g), f);
}

#[test]
fn rocket() {
    let g = Graph::new();
    let f = Functions {
        step: emitted::rocket_step,
        jac: emitted::rocket_jac,
        jac_fma: emitted::rocket_jac_fma,
        jac_libm: emitted::rocket_jac_libm,
        jac_libm_fma: emitted::rocket_jac_libm_fma,
        lamhess: emitted::rocket_lamhess,
        lamhess_parts: emitted::rocket_lamhess_parts,
        lamhess_fma: emitted::rocket_lamhess_fma,
        lamhess_libm: emitted::rocket_lamhess_libm,
        lamhess_libm_fma: emitted::rocket_lamhess_libm_fma,
    };
    check(&g, models::rocket(&g), f);
}
