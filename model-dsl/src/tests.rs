//! Tests of the expansion on token streams: insta snapshots of the whole expansion of models
//! declared in `examples/src/models/` and `tests/src/models/` (formatted with prettyplease), and its timing.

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

const CARTPOLE: &str = include_str!("../../examples/src/models/cartpole.rs");
const UNICYCLE: &str = include_str!("../../examples/src/models/unicycle.rs");
const VAMVOUDAKIS_LEWIS: &str = include_str!("../../examples/src/models/vamvoudakis_lewis.rs");
const LAGRANGIAN_CHAIN: &str = include_str!("../../tests/src/models/lagrangian_chain.rs");

// The snapshots are of the default build: plain kernels over f64's methods.
#[cfg(feature = "std")]
#[test]
fn cartpole_expansion() {
    insta::assert_snapshot!(expanded(CARTPOLE));
}

#[cfg(feature = "std")]
#[test]
fn unicycle_expansion() {
    insta::assert_snapshot!(expanded(UNICYCLE));
}

/// A control-affine system and a basis (`affine.rs`).
#[cfg(feature = "std")]
#[test]
fn vamvoudakis_lewis_expansion() {
    insta::assert_snapshot!(expanded(VAMVOUDAKIS_LEWIS));
}

/// The 2-link chain declared by its Lagrangian: the derived `rate` and its plain fn, then the
/// same kernels and impls as any continuous model.
#[cfg(feature = "std")]
#[test]
fn lagrangian_chain_expansion() {
    insta::assert_snapshot!(expanded(LAGRANGIAN_CHAIN));
}

#[test]
fn expansion_has_no_errors_and_no_panicking_constructs() {
    for source in [CARTPOLE, UNICYCLE, VAMVOUDAKIS_LEWIS, LAGRANGIAN_CHAIN] {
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

/// The median time of 11 expansions of `source`.
fn median_expansion_ms(source: &str) -> f64 {
    let file: syn::File = syn::parse_str(source).expect("parses");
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
    times[5] * 1e3
}

/// The time the cart-pole expansion takes (run with `cargo test -p costate-model-dsl --release
/// -- --ignored --nocapture --exact tests::expansion_time`): a measurement to read, not a check.
#[test]
#[ignore]
fn expansion_time() {
    println!(
        "cart-pole expansion: median {:.1} ms over 11 runs",
        median_expansion_ms(CARTPOLE)
    );
}

const CHAIN: &str = include_str!("../../tests/src/models/chain.rs");

/// The chain `source` (`tests/src/models/chain.rs` or `lagrangian_chain.rs`) with `n` links.
fn with_links(source: &str, n: usize) -> String {
    let two = "pub const N: usize = 2;";
    assert!(source.contains(two));
    source.replace(two, &format!("pub const N: usize = {n};"))
}

/// The chain of `tests/src/models/chain.rs` with `n` links.
fn chain_of(n: usize) -> String {
    with_links(CHAIN, n)
}

/// The step, linearize and lambda-Hessian operation counts of an expansion.
fn dynamics_ops(text: &str) -> [usize; 3] {
    ["step", "linearize", "lambda_hessian"].map(|k| kernel_ops(text, k))
}

/// The expansion time of the N-link chain (`cargo test -p costate-model-dsl --release --
/// --ignored --nocapture chain_expansion_time`, `COSTATE_CHAIN_LINKS` links, default 7; one
/// expansion, as a large one takes long) and its kernels' operation counts, written in the
/// body subset (`chain.rs`) and by its Lagrangian (`lagrangian_chain.rs`).
#[test]
#[ignore]
fn chain_expansion_time() {
    let n = std::env::var("COSTATE_CHAIN_LINKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(7);
    for (form, source) in [("body subset", CHAIN), ("Lagrangian", LAGRANGIAN_CHAIN)] {
        let start = std::time::Instant::now();
        let text = expanded(&with_links(source, n));
        let seconds = start.elapsed().as_secs_f64();
        let ops = dynamics_ops(&text);
        println!(
            "{n}-link chain ({form}): step / linearize / lambda-Hessian {ops:?} ops; one expansion (and formatting) {seconds:.2} s"
        );
    }
}

/// The median expansion times of the 2- and 3-link chains in both forms (`cargo test -p
/// costate-model-dsl --release --lib -- --ignored --nocapture --exact
/// tests::lagrangian_expansion_time`): a measurement to read, not a check.
#[test]
#[ignore]
fn lagrangian_expansion_time() {
    for n in [2, 3] {
        let subset = median_expansion_ms(&chain_of(n));
        let lagrangian = median_expansion_ms(&with_links(LAGRANGIAN_CHAIN, n));
        println!(
            "{n}-link chain expansion, median of 11: body subset {subset:.1} ms, Lagrangian {lagrangian:.1} ms ({:.2}x)",
            lagrangian / subset
        );
    }
}

/// The op counts of the chain by its Lagrangian against the engine's chain (`models::chain`,
/// derived through the API from its own `T` and `V`) called directly, and the same chain
/// written out in the body subset (`chain.rs`: mass matrix and velocity terms by hand,
/// exploiting the chain's structure, which differentiating `T` twice does not). The step and
/// its Jacobian are no higher than the engine's, the lambda-Hessian within 5% of it (4% higher
/// with 2 links, 3% lower with 3: the user's `T` is built in another order than the
/// engine's). The body subset's chain is 0.75-0.87x the Lagrangian's with 2 and 3 links, but
/// 1.0-1.1x with 5 and 1.1-1.3x with 7 (`chain_expansion_time`: 1696 / 20637 / 94050 against
/// 1540 / 20568 / 86812 with 5; 3616 / 65073 / 291030 against 2768 / 60201 / 218933 with 7).
/// The counts are pinned, so a change either way is seen.
#[test]
fn lagrangian_chain_op_counts() {
    use costate_codegen::{FunctionBuilder, Graph, models};
    for (n, pinned) in [(2, [368, 1637, 6950]), (3, [680, 4730, 19491])] {
        let ours = dynamics_ops(&expanded(&with_links(LAGRANGIAN_CHAIN, n)));
        let subset = dynamics_ops(&expanded(&chain_of(n)));
        let g = Graph::new();
        let m = models::chain(&g, n).expect("the engine's chain");
        let [step, _, hess] = m.emit_step_and_derivatives(&g).expect("emits");
        let jacobian = g.jacobian(&m.step, &m.xu()).expect("jacobian");
        let lin = FunctionBuilder::new(&g, "l")
            .input("x", &m.x)
            .input("u", &m.u)
            .output_vector("next", &m.step)
            .output_matrix("jac", &jacobian)
            .emit()
            .expect("emits");
        let engine = [step.ops.total(), lin.ops.total(), hess.ops.total()];
        println!("{n}-link chain: Lagrangian {ours:?}, body subset {subset:?}, engine {engine:?}");
        assert!(
            ours[0] <= engine[0] && ours[1] <= engine[1] && ours[2] * 100 <= engine[2] * 105,
            "{n} links: {ours:?} vs the engine's {engine:?}"
        );
        assert_eq!(ours, pinned, "{n} links: the pinned op counts changed");
    }
}

const ARM2: &str = include_str!("../../tests/src/models/arm2.rs");
const ROCKET: &str = include_str!("../../tests/src/models/rocket.rs");

/// The cart-pole of `examples/src/models/cartpole.rs` with its parameters as compile-time
/// constants, as the engine's reference model has them (run-time parameters cannot fold).
const CARTPOLE_FOLDED: &str = r#"
#[costate::model]
pub mod cartpole_folded {
    #[state]
    pub struct State { pub p: f64, pub theta: f64, pub v: f64, pub omega: f64 }
    #[control]
    pub struct Control { pub force: f64 }
    const MC: f64 = 1.0;
    const MP: f64 = 0.3;
    const L: f64 = 0.5;
    const G: f64 = 9.81;
    #[dynamics(continuous, integrator = rk4, dt = 0.05)]
    pub fn f(x: &State, u: &Control) -> State {
        let (s, c) = (x.theta.sin(), x.theta.cos());
        let den = MC + MP * s.powi(2);
        let pdd = (u.force + MP * s * (L * x.omega.powi(2) + G * c)) / den;
        let thdd = (-u.force * c - MP * L * x.omega.powi(2) * c * s - (MC + MP) * G * s)
            / (L * den);
        State { p: x.v, theta: x.omega, v: pdd, omega: thdd }
    }
}
"#;

/// The operation count the expansion gives kernel `kernel` (its `{KERNEL}_OPS` const).
fn kernel_ops(text: &str, kernel: &str) -> usize {
    let name = format!("pub const {}_OPS: usize = ", kernel.to_uppercase());
    let at = text.find(&name).expect("op count emitted") + name.len();
    let end = at + text[at..].find(';').expect("a const");
    text[at..end].parse().expect("a count")
}

/// Through the macro, the cart-pole, arm and rocket (constants folded, as in the engine's
/// reference models) cost no more operations than the engine gives when called directly
/// (`cargo run --release -p costate-codegen --example op_counts`): the step, the step with
/// its Jacobian (the trait's `linearize` returns both), and the lambda-Hessian. The counts
/// are pinned, so a change either way is seen.
#[test]
fn op_counts_are_no_higher_than_the_engine_called_directly() {
    use costate_codegen::{FunctionBuilder, Graph, models};
    for (source, name, pinned) in [
        (CARTPOLE_FOLDED, "cartpole", [118, 390, 849]),
        (ARM2, "arm2", [180, 869, 2208]),
        (ROCKET, "rocket", [87, 359, 969]),
    ] {
        let text = expanded(source);
        let g = Graph::new();
        let m = models::by_name(&g, name).expect("reference model");
        let xu = m.xu();
        let [step, jac, hess] = m.emit_step_and_derivatives(&g).expect("emits");
        let jacobian = g.jacobian(&m.step, &xu).expect("jacobian");
        let lin = FunctionBuilder::new(&g, "l")
            .input("x", &m.x)
            .input("u", &m.u)
            .output_vector("next", &m.step)
            .output_matrix("jac", &jacobian)
            .emit()
            .expect("emits");
        let ours = [
            kernel_ops(&text, "step"),
            kernel_ops(&text, "linearize"),
            kernel_ops(&text, "lambda_hessian"),
        ];
        let engine = [step.ops.total(), lin.ops.total(), hess.ops.total()];
        println!(
            "{name}: macro {ours:?}, engine {engine:?} (Jacobian alone {})",
            jac.ops.total()
        );
        for k in 0..3 {
            assert!(
                ours[k] <= engine[k],
                "{name}: {ours:?} vs the engine's {engine:?}"
            );
        }
        assert_eq!(ours, pinned, "{name}: the pinned op counts changed");
    }
}

/// Without the `std` feature (the runtime's `std` off: `cargo test -p costate-model-dsl
/// --no-default-features --lib`), no kernel calls an f64 math method, which `no_std` lacks:
/// both variants go through libm.
#[cfg(not(feature = "std"))]
#[test]
fn without_std_every_kernel_calls_libm() {
    for source in [CARTPOLE, UNICYCLE, ARM2, ROCKET, LAGRANGIAN_CHAIN] {
        let text = expanded(source);
        let kernels = &text[text.find("pub mod kernels").expect("kernels emitted")..];
        for method in [
            ".sin()",
            ".cos()",
            ".powi(",
            ".sqrt()",
            ".exp()",
            ".mul_add(",
        ] {
            assert!(!kernels.contains(method), "a kernel calls `{method}`");
        }
        assert!(kernels.contains("::costate::libm::sincos("));
    }
}

/// The size and build time of the continuous dynamics alone that the chain by its Lagrangian
/// gives (what a stage-wise integrator differentiates, instead of the unrolled step), against
/// the engine's `models::chain_ode` (`cargo test -p costate-model-dsl --release --lib --
/// --ignored --nocapture --exact tests::lagrangian_ode_size`): a measurement to read.
#[test]
#[ignore]
fn lagrangian_ode_size() {
    use costate_codegen::{Graph, models};
    for n in [2, 3, 5, 7] {
        let source = with_links(LAGRANGIAN_CHAIN, n);
        let file: syn::File = syn::parse_str(&source).expect("parses");
        let Some(syn::Item::Mod(module)) = file.items.into_iter().next() else {
            panic!("module");
        };
        let mut errors = crate::errors::Errors::default();
        let model =
            crate::parse::parse(TokenStream::new(), module.into_token_stream(), &mut errors)
                .expect("the chain parses");
        assert!(errors.is_empty());
        let start = std::time::Instant::now();
        let g = Graph::new();
        let (x, u) = (g.symbols("x", 2 * n), g.symbols("u", n));
        let rate = crate::lagrangian::derived_rate(&g, &model, (&x, &u), None)
            .expect("a Lagrangian model")
            .expect("derives");
        let seconds = start.elapsed().as_secs_f64();
        let mut ours = Vec::new();
        crate::build::flatten(&rate, &mut ours);
        let ours = g.op_count(&ours).expect("counts").total();
        let e = Graph::new();
        let f = models::chain_ode(&e, n).expect("the engine's chain");
        let engine = e.op_count(f.outputs()).expect("counts").total();
        println!(
            "{n}-link chain ODE by its Lagrangian: {ours} ops (engine's chain_ode {engine}), derived in {:.1} ms, {} graph nodes",
            seconds * 1e3,
            g.len()
        );
    }
}
