//! Tests of the expansion on token streams: insta snapshots of the whole expansion of models
//! declared in `tests/src/models/` (formatted with prettyplease), and its timing.

use proc_macro2::TokenStream;
use quote::ToTokens;

use crate::expand::expand;

/// The expansion of the model in `source` (one `#[costate::model]` module), formatted.
fn expanded(source: &str) -> String {
    let file: syn::File = syn::parse_str(source).expect("the model file parses");
    let Some(syn::Item::Mod(mut module)) = file.items.into_iter().next() else {
        panic!("the model file starts with its module");
    };
    module
        .attrs
        .retain(|a| !a.path().is_ident("costate") && a.path().segments.len() < 2);
    let tokens = expand(TokenStream::new(), module.into_token_stream());
    let file: syn::File = syn::parse2(tokens).expect("the expansion parses as a file");
    prettyplease::unparse(&file)
}

const CARTPOLE: &str = include_str!("../../tests/src/models/cartpole.rs");
const UNICYCLE: &str = include_str!("../../tests/src/models/unicycle.rs");

#[test]
fn cartpole_expansion() {
    insta::assert_snapshot!(expanded(CARTPOLE));
}

#[test]
fn unicycle_expansion() {
    insta::assert_snapshot!(expanded(UNICYCLE));
}

#[test]
fn expansion_has_no_errors_and_no_panicking_constructs() {
    for source in [CARTPOLE, UNICYCLE] {
        let text = expanded(source);
        for bad in [
            "compile_error",
            "unwrap",
            "expect(",
            "panic",
            "unsafe",
            "Vec<",
            "Vec::",
            "vec!",
        ] {
            assert!(!text.contains(bad), "the expansion contains `{bad}`");
        }
    }
}

/// The time the cart-pole expansion takes (run with `cargo test -p costate-model-dsl --release
/// -- --ignored --nocapture expansion_time`): a measurement to read, not a check.
#[test]
#[ignore]
fn expansion_time() {
    let file: syn::File = syn::parse_str(CARTPOLE).expect("parses");
    let Some(syn::Item::Mod(module)) = file.items.into_iter().next() else {
        panic!("module");
    };
    let tokens = module.into_token_stream();
    let mut times = Vec::new();
    for _ in 0..11 {
        let start = std::time::Instant::now();
        let out = expand(TokenStream::new(), tokens.clone());
        times.push(start.elapsed().as_secs_f64());
        assert!(!out.is_empty());
    }
    times.sort_by(f64::total_cmp);
    println!(
        "cart-pole expansion: median {:.1} ms over 11 runs",
        times[5] * 1e3
    );
}

const ARM2: &str = include_str!("../../tests/src/models/arm2.rs");
const ROCKET: &str = include_str!("../../tests/src/models/rocket.rs");

/// The operation counts the expansion writes in the docs of its kernels, by kernel name.
fn kernel_ops(text: &str, kernel: &str) -> usize {
    let text = &text[text.find("pub mod kernels").expect("kernels emitted")..];
    let fn_at = text
        .find(&format!("pub fn {kernel}("))
        .expect("kernel emitted");
    let doc_at = text[..fn_at].rfind("///").expect("kernel documented");
    let doc = &text[doc_at..fn_at];
    let end = doc.find(" ops (").expect("op count in the doc");
    let start = doc[..end].rfind(' ').expect("a number") + 1;
    doc[start..end].parse().expect("a count")
}

/// Through the macro, the arm and the rocket (constants folded, as in the engine's reference
/// models) cost no more operations than the engine gives when called directly: the step, the
/// step with its Jacobian, and the lambda-Hessian.
#[test]
fn op_counts_are_no_higher_than_the_engine_called_directly() {
    use costate_codegen::{FunctionBuilder, Graph, models};
    for (source, name) in [(ARM2, "arm2"), (ROCKET, "rocket")] {
        let text = expanded(source);
        let g = Graph::new();
        let m = models::by_name(&g, name).expect("reference model");
        let xu = m.xu();
        let step = FunctionBuilder::new(&g, "s")
            .input("x", &m.x)
            .input("u", &m.u)
            .output_vector("next", &m.step)
            .emit()
            .expect("emits");
        let jac = g.jacobian(&m.step, &xu).expect("jacobian");
        let lin = FunctionBuilder::new(&g, "l")
            .input("x", &m.x)
            .input("u", &m.u)
            .output_vector("next", &m.step)
            .output_matrix("jac", &jac)
            .emit()
            .expect("emits");
        let h = g.lambda_hessian(&m.step, &m.lambda, &xu).expect("hessian");
        let hess = FunctionBuilder::new(&g, "h")
            .input("x", &m.x)
            .input("u", &m.u)
            .input("lam", &m.lambda)
            .output_lower("h", &h)
            .emit()
            .expect("emits");
        let ours = [
            kernel_ops(&text, "step"),
            kernel_ops(&text, "linearize"),
            kernel_ops(&text, "lambda_hessian"),
        ];
        let engine = [step.ops.total(), lin.ops.total(), hess.ops.total()];
        println!("{name}: macro {ours:?}, engine {engine:?}");
        for k in 0..3 {
            assert!(
                ours[k] <= engine[k],
                "{name}: {ours:?} vs the engine's {engine:?}"
            );
        }
    }
}
