//! Generates the benchmarked functions into `OUT_DIR/emitted.rs` with costate-codegen, the way a
//! crate with a large model would use the engine instead of the macro: for each reference model
//! (cart-pole, 2-link arm, rocket) the RK4 step `<model>_step`, its Jacobian `<model>_jac` and
//! its lambda-Hessian `<model>_lamhess` (packed lower triangle).

use std::{env, fs, path::PathBuf};

use costate_codegen::{FunctionBuilder, Graph, models};
use quote::quote;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo::rerun-if-changed=build.rs");
    let mut items = Vec::new();
    let mut counts = Vec::new();
    for name in ["cartpole", "arm2", "rocket"] {
        let g = Graph::new();
        let m = models::by_name(&g, name).ok_or("unknown model")?;
        let xu = m.xu();
        let jac = g.jacobian(&m.step, &xu)?;
        let hess = g.lambda_hessian(&m.step, &m.lambda, &xu)?;
        // Never inlined, as the C side calls through a pointer in another translation unit.
        let attr = quote!(#[inline(never)]);
        let functions = [
            FunctionBuilder::new(&g, &format!("{name}_step"))
                .doc("One RK4 step.")
                .input("x", &m.x)
                .input("u", &m.u)
                .output_vector("next", &m.step),
            FunctionBuilder::new(&g, &format!("{name}_jac"))
                .doc("`[d step / dx, d step / du]`.")
                .input("x", &m.x)
                .input("u", &m.u)
                .output_matrix("jac", &jac),
            FunctionBuilder::new(&g, &format!("{name}_lamhess"))
                .doc("Lower triangle of `d^2 (lam' step) / d(x, u)^2`, packed row by row.")
                .input("x", &m.x)
                .input("u", &m.u)
                .input("lam", &m.lambda)
                .output_lower("hess", &hess),
        ];
        // The same lambda-Hessian split into parts of at most 500 statements, so the split
        // form is compiled, tested against the interpreter and timed against the whole one.
        let parts = FunctionBuilder::new(&g, &format!("{name}_lamhess_parts"))
            .doc("`<model>_lamhess`, emitted in parts of at most 500 statements.")
            .input("x", &m.x)
            .input("u", &m.u)
            .input("lam", &m.lambda)
            .output_lower("hess", &hess)
            .max_statements(500);
        // The Jacobian and lambda-Hessian with fused multiply-adds (`_fma`), with math from
        // the libm crate (`_libm`: no_std; sin and cos of one argument in one sincos call),
        // and with both (`_libm_fma`, through `crate::math`, which is libm with an inline fma).
        let variants = [
            ("_fma", true, None),
            ("_libm", false, Some(quote!(::libm))),
            ("_libm_fma", true, Some(quote!(crate::math))),
        ];
        let mut extra = vec![parts];
        for (suffix, fused, libm) in variants {
            let what = match (fused, libm.is_some()) {
                (true, false) => "fused multiply-adds",
                (false, true) => "math from the libm crate",
                _ => "fused multiply-adds and libm math",
            };
            let mut jac_fn = FunctionBuilder::new(&g, &format!("{name}_jac{suffix}"))
                .doc(&format!("`<model>_jac` with {what}."))
                .input("x", &m.x)
                .input("u", &m.u)
                .output_matrix("jac", &jac)
                .fused_multiply_add(fused);
            let mut hess_fn = FunctionBuilder::new(&g, &format!("{name}_lamhess{suffix}"))
                .doc(&format!("`<model>_lamhess` with {what}."))
                .input("x", &m.x)
                .input("u", &m.u)
                .input("lam", &m.lambda)
                .output_lower("hess", &hess)
                .fused_multiply_add(fused);
            if let Some(path) = libm {
                jac_fn = jac_fn.libm(path.clone());
                hess_fn = hess_fn.libm(path);
            }
            extra.extend([jac_fn, hess_fn]);
        }
        for f in functions.into_iter().chain(extra) {
            let emitted = f.attribute(attr.clone()).emit()?;
            counts.push((emitted.name.clone(), emitted.ops.total()));
            items.push(emitted.tokens);
        }
    }
    let names = counts.iter().map(|c| c.0.as_str());
    let ops = counts.iter().map(|c| c.1);
    let file = quote! {
        #(#items)*
        /// Operations per call of each generated function.
        pub const OP_COUNTS: &[(&str, usize)] = &[#((#names, #ops)),*];
    };
    let file = syn::parse2::<syn::File>(file)?;
    let out = PathBuf::from(env::var("OUT_DIR")?).join("emitted.rs");
    fs::write(out, prettyplease::unparse(&file))?;
    Ok(())
}
