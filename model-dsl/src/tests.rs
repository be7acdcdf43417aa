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

/// The rocket of the orbit-injection example (seed 002's dynamics, its terminal constraints and
/// `lf = -r`).
#[cfg(feature = "std")]
#[test]
fn rocket_expansion() {
    insta::assert_snapshot!(expanded(include_str!(
        "../../examples/src/models/rocket.rs"
    )));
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

/// The median time of `runs` expansions of `source` (the macro's work, without formatting).
fn median_expansion_ms(source: &str, runs: usize) -> f64 {
    let file: syn::File = syn::parse_str(source).expect("parses");
    let Some(syn::Item::Mod(module)) = file.items.into_iter().next() else {
        panic!("module");
    };
    let tokens = module.into_token_stream();
    let mut times = Vec::new();
    for _ in 0..runs {
        let start = std::time::Instant::now();
        let out = expand(TokenStream::new(), tokens.clone());
        times.push(start.elapsed().as_secs_f64());
        assert!(!out.is_empty());
    }
    times.sort_by(f64::total_cmp);
    times[runs / 2] * 1e3
}

/// The time the cart-pole expansion takes (run with `cargo test -p costate-model-dsl --release
/// -- --ignored --nocapture --exact tests::expansion_time`): a measurement to read, not a check.
#[test]
#[ignore]
fn expansion_time() {
    println!(
        "cart-pole expansion: median {:.1} ms over 11 runs",
        median_expansion_ms(CARTPOLE, 11)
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

/// The kernels of the dynamics in the mode of the expansion `text` (the ODE's in stage mode,
/// the step's unrolled) and their operation counts.
fn dynamics_ops(text: &str) -> (&'static [&'static str; 3], [usize; 3]) {
    let kernels = if is_stage_mode(text) {
        &["rate", "rate_jacobians", "rate_lambda_hessian"]
    } else {
        &["step", "linearize", "lambda_hessian"]
    };
    (kernels, kernels.map(|k| kernel_ops(text, k)))
}

/// The expansion time of the N-link chain (`cargo test -p costate-model-dsl --release --
/// --ignored --nocapture chain_expansion_time`, `COSTATE_CHAIN_LINKS` links, default 7; one
/// expansion, as a large one takes long) in its default mode, and its kernels' operation
/// counts, written in the body subset (`chain.rs`) and by its Lagrangian
/// (`lagrangian_chain.rs`).
#[test]
#[ignore]
fn chain_expansion_time() {
    let n = std::env::var("COSTATE_CHAIN_LINKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(7);
    let casadi = CASADI_CHAIN_STAGE_OPS
        .iter()
        .find(|c| c.0 == n)
        .map(|c| c.1);
    for (form, source) in [("body subset", CHAIN), ("Lagrangian", LAGRANGIAN_CHAIN)] {
        let source = with_links(source, n);
        let seconds = median_expansion_ms(&source, 1) / 1e3;
        let (kernels, ops) = dynamics_ops(&expanded(&source));
        println!(
            "{n}-link chain ({form}): {kernels:?} {ops:?} ops (CasADi SX's stage kernels {casadi:?}); one expansion {seconds:.2} s"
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
        let subset = median_expansion_ms(&chain_of(n), 11);
        let lagrangian = median_expansion_ms(&with_links(LAGRANGIAN_CHAIN, n), 11);
        println!(
            "{n}-link chain expansion, median of 11: body subset {subset:.1} ms, Lagrangian {lagrangian:.1} ms ({:.2}x)",
            lagrangian / subset
        );
    }
}

/// The op counts of the chain by its Lagrangian, unrolled, against the engine's chain (`models::chain`,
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
        let unrolled = |source: &str| {
            let (kernels, ops) = dynamics_ops(&expanded(&with_derivatives(source, "unrolled")));
            assert_eq!(kernels[0], "step");
            ops
        };
        let ours = unrolled(&with_links(LAGRANGIAN_CHAIN, n));
        let subset = unrolled(&chain_of(n));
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

/// The examples' 2-link arm, stepped by RK4 as the engine's reference model is (the tests
/// crate's `arm2`; the examples step it by semi-implicit Euler).
fn arm2() -> String {
    include_str!("../../examples/src/models/arm2.rs")
        .replace("integrator = semi_implicit_euler", "integrator = rk4")
}
const ROCKET: &str = include_str!("../../examples/src/models/rocket.rs");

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
        (CARTPOLE_FOLDED.to_string(), "cartpole", [118, 390, 849]),
        (arm2(), "arm2", [180, 869, 2208]),
        (ROCKET.to_string(), "rocket", [87, 359, 969]),
    ] {
        let text = expanded(&source);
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
/// both variants go through libm (a robot's too: its friction's `tanh`, its joints' sines).
#[cfg(not(feature = "std"))]
#[test]
fn without_std_every_kernel_calls_libm() {
    for source in [
        CARTPOLE,
        UNICYCLE,
        &arm2(),
        ROCKET,
        LAGRANGIAN_CHAIN,
        ROBOT_SLIDER,
    ] {
        let text = expanded(source);
        // the kernels module alone: a robot's plain twins follow it, and plain code reaches
        // the math methods through nalgebra's traits instead (the expansion's `use`)
        let file: syn::File = syn::parse_str(&text).expect("parses");
        let Some(syn::Item::Mod(model)) = file.items.first() else {
            panic!("the model's module")
        };
        let module = model
            .content
            .as_ref()
            .expect("inline")
            .1
            .iter()
            .find(|i| matches!(i, syn::Item::Mod(m) if m.ident == "kernels"));
        let mut alone = file.clone();
        alone.items = vec![module.expect("kernels emitted").clone()];
        let kernels = prettyplease::unparse(&alone);
        for method in [
            ".sin()",
            ".cos()",
            ".tanh()",
            ".powi(",
            ".sqrt()",
            ".exp()",
            ".mul_add(",
        ] {
            assert!(!kernels.contains(method), "a kernel calls `{method}`");
        }
        assert!(kernels.contains("__costate::libm::sincos("));
    }
}

/// `source` with `derivatives = mode` added to its `#[dynamics(continuous | lagrangian, ..)]`
/// attribute.
fn with_derivatives(source: &str, mode: &str) -> String {
    let at = source
        .find("#[dynamics(continuous")
        .or_else(|| source.find("#[dynamics(lagrangian"))
        .expect("continuous dynamics");
    let end = at + source[at..].find(")]").expect("the attribute closes");
    format!("{}, derivatives = {mode}{}", &source[..end], &source[end..])
}

/// Which mode the expansion `text` is in: stage mode emits the ODE's kernels (`rate`, ..),
/// the unrolled mode the step's (`step`, `linearize`, ..).
fn is_stage_mode(text: &str) -> bool {
    let stages = text.contains("pub const RATE_OPS");
    assert_ne!(stages, text.contains("pub const STEP_OPS"));
    stages
}

/// The measured rule (`expand::STAGES_ABOVE_ODE_OPS`) keeps the small models' unrolled
/// derivatives (so their pinned op counts and snapshots hold) and switches the chain to stage
/// mode (from 2 links); `derivatives = ..` overrides it either way.
#[test]
fn the_default_mode_follows_the_ode_size_and_the_override_wins() {
    for (source, stages) in [
        (CARTPOLE, false),
        (CARTPOLE_FOLDED, false),
        (&arm2(), false),
        (ROCKET, false),
        (CHAIN, true),
        (&chain_of(3), true),
        (LAGRANGIAN_CHAIN, true),
    ] {
        let text = expanded(source);
        assert_eq!(is_stage_mode(&text), stages, "{}", &text[..80]);
        if stages {
            assert!(kernel_ops(&text, "rate") > crate::expand::STAGES_ABOVE_ODE_OPS);
        }
        assert!(is_stage_mode(&expanded(&with_derivatives(
            source, "stages"
        ))));
        assert!(!is_stage_mode(&expanded(&with_derivatives(
            source, "unrolled"
        ))));
    }
}

/// Both modes' expansion times and kernel op counts for the cart-pole, the arm and the chain
/// with 2 and 3 links (`cargo test -p costate-model-dsl --release --lib -- --ignored
/// --nocapture --exact tests::derivatives_modes`; the 3-link chain unrolled takes tens of
/// seconds). Set `COSTATE_MODES_MAX_LINKS=2` to skip it.
#[test]
#[ignore]
fn derivatives_modes() {
    let max_links: usize = std::env::var("COSTATE_MODES_MAX_LINKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let mut models = vec![
        ("cart-pole".to_string(), CARTPOLE.to_string()),
        ("arm2".to_string(), arm2()),
    ];
    for n in 2..=max_links {
        models.push((format!("chain{n}"), chain_of(n)));
    }
    for (name, source) in models {
        for mode in ["unrolled", "stages"] {
            let source = with_derivatives(&source, mode);
            let seconds = median_expansion_ms(&source, 3) / 1e3;
            let text = expanded(&source);
            let kernels: &[&str] = if mode == "stages" {
                &["rate", "rate_jacobians", "rate_lambda_hessian"]
            } else {
                &["step", "linearize", "lambda_hessian"]
            };
            let ops: Vec<usize> = kernels.iter().map(|k| kernel_ops(&text, k)).collect();
            println!(
                "{name} {mode}: {kernels:?} {ops:?} ops; expansion {seconds:.3} s (median of 3)"
            );
        }
    }
}

/// CasADi SX's operation counts of the chain's per-stage kernels (`rate`, `rate_jacobians`,
/// `rate_lambda_hessian`), the chain built by its Lagrangian with CasADi's symbolic solve:
/// `peers/chain_stage_counts.py 2 3 5 7`.
const CASADI_CHAIN_STAGE_OPS: [(usize, [usize; 3]); 4] = [
    (2, [88, 388, 1_170]),
    (3, [196, 1_168, 3_942]),
    (5, [654, 6_406, 22_543]),
    (7, [1_405, 18_732, 68_857]),
];

/// The chain's stage-mode kernels (its default mode) cost fewer operations than CasADi SX's
/// for the same chain, with 2 and 3 links (5 and 7 in `chain_expansion_time`, too slow for the
/// default run: 394 / 2,828 / 8,211 and 862 / 8,636 / 25,594 ops, 0.37-0.61x CasADi's); the
/// counts are pinned.
#[test]
fn chain_stage_kernels_cost_less_than_casadi() {
    for (n, pinned) in [(2, [57, 185, 483]), (3, [130, 580, 1_578])] {
        let text = expanded(&chain_of(n));
        let ours = ["rate", "rate_jacobians", "rate_lambda_hessian"].map(|k| kernel_ops(&text, k));
        let casadi = CASADI_CHAIN_STAGE_OPS
            .iter()
            .find(|c| c.0 == n)
            .map(|c| c.1)
            .expect("counted");
        for k in 0..3 {
            assert!(
                ours[k] < casadi[k],
                "{n} links: {ours:?} vs CasADi {casadi:?}"
            );
        }
        assert_eq!(ours, pinned, "{n} links: the pinned op counts changed");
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

const ROBOT_UR5: &str = include_str!("../../tests/src/models/robot_ur5.rs");

/// The UR5 model with its URDF swapped for `urdf` (a path relative to this crate, which is
/// also the tests crate's depth) and its six-joint loops bounded by `n`.
fn robot_of(urdf: &str, n: usize) -> String {
    ROBOT_UR5
        .replace("ur5.urdf", urdf)
        .replace("0..6", &format!("0..{n}"))
}

/// A robot model declared from its URDF expands without errors or panicking constructs, and
/// the frame name in its cost bodies became a `Frame`.
#[test]
fn robot_expansion_has_no_errors_and_no_panicking_constructs() {
    let text = expanded(ROBOT_UR5);
    for bad in [
        "compile_error",
        "unwrap",
        "expect(",
        "panic",
        "unsafe",
        "Vec<",
        "vec!",
    ] {
        assert!(!text.contains(bad), "the expansion contains `{bad}`");
    }
    assert!(
        text.contains("frame_position(Frame("),
        "the plain cost calls by Frame"
    );
    assert!(!text.contains("frame_position(\"ee_link\""));
    assert!(
        text.contains("include_bytes!"),
        "cargo rebuilds on a URDF change"
    );
    assert!(
        text.contains("pub fn rate_lambda_hessian"),
        "stage mode by the default rule"
    );
}

const ROBOT_SLIDER: &str = include_str!("../../tests/src/models/robot_slider.rs");

/// The robot's plain twins that are the same tokens for every URDF (`robot.rs`'s `items`):
/// their bodies are elided in the snapshot, their signatures kept.
#[cfg(feature = "std")]
const URDF_INDEPENDENT: [&str; 4] = [
    "orientation_error",
    "orientation_distance",
    "placement_error",
    "placement_log",
];

/// The stable structure of `text` (a robot's expansion), for its snapshot: the `kernels`
/// module keeps each kernel's dispatching fn and drops its `_fused` and `_plain` variants
/// (the straight-line arithmetic, hundreds of lines per kernel for even a small robot, which
/// the op counts in the kept docs and `*_OPS` consts summarise and the derivative tests
/// check), and the plain twins that do not depend on the URDF ([`URDF_INDEPENDENT`]) have
/// their bodies replaced by `elided!(statements)`, their count. Everything else is what
/// review should see change.
#[cfg(feature = "std")]
fn robot_structure(text: &str) -> String {
    fn elide(f: &mut syn::ItemFn) {
        let n = f.block.stmts.len();
        f.block = syn::parse_quote!({ elided!(#n) });
    }
    fn kernels(items: &mut Vec<syn::Item>) {
        items.retain(|item| {
            !matches!(item, syn::Item::Fn(f) if {
                let name = f.sig.ident.to_string();
                name.ends_with("_fused") || name.ends_with("_plain")
            })
        });
        for item in items {
            if let syn::Item::Mod(m) = item {
                kernels(&mut m.content.as_mut().expect("inline").1);
            }
        }
    }
    let mut file: syn::File = syn::parse_str(text).expect("an expansion parses");
    for item in &mut file.items {
        let syn::Item::Mod(model) = item else {
            continue;
        };
        for item in &mut model.content.as_mut().expect("inline").1 {
            match item {
                syn::Item::Mod(m) if m.ident == "kernels" => {
                    kernels(&mut m.content.as_mut().expect("inline").1);
                }
                syn::Item::Fn(f)
                    if URDF_INDEPENDENT.contains(&f.sig.ident.to_string().as_str()) =>
                {
                    elide(f);
                }
                _ => {}
            }
        }
    }
    prettyplease::unparse(&file)
}

/// The expansion of a small robot (`tests/src/models/robot_slider.rs`: a revolute, a prismatic
/// and a fixed joint), its stable structure (`robot_structure`: the kernels' arithmetic left out) and the
/// machine's path of the URDF written as `$CARGO_MANIFEST_DIR`: the state, control and params
/// the URDF gives, the generalised forces, the emitted constants, frames and plain twins, the
/// kernels' signatures and op counts, the trait impls.
#[cfg(feature = "std")]
#[test]
fn robot_slider_expansion() {
    let text = expanded(ROBOT_SLIDER).replace(env!("CARGO_MANIFEST_DIR"), "$CARGO_MANIFEST_DIR");
    insta::assert_snapshot!(robot_structure(&text));
}

/// The expansion times of the UR5 (6 DoF) and the Panda (7 DoF) declared from their URDFs,
/// with the reach costs of `tests/src/models/robot_ur5.rs`, stage mode with second-order terms,
/// and of the UR5 with a cost that reads no frame (what the dynamics alone take)
/// (`cargo test -p costate-model-dsl --release --lib -- --ignored --nocapture --exact
/// tests::robot_expansion_time`): a measurement to read, not a check.
#[test]
#[ignore]
fn robot_expansion_time() {
    let no_frame = robot_of("ur5.urdf", 6)
        .replace("frame_position(\"ee_link\", x)", "[x.q[0], x.q[1], x.q[2]]");
    let rows = [
        ("ur5", robot_of("ur5.urdf", 6)),
        (
            "panda",
            robot_of("panda.urdf", 7).replace("ee_link", "panda_hand_tcp"),
        ),
        ("ur5, no frame in the costs", no_frame),
    ];
    for (name, source) in rows {
        println!(
            "{name} expansion (stages, second order): median {:.0} ms over 3 runs",
            median_expansion_ms(&source, 3)
        );
    }
}

/// A small model whose step, default and const are constant expressions, with `options` as
/// the attribute's arguments (its body reads `DT` where `dt` is known to the macro).
fn constant_expressions(dt: &str, options: &str) -> String {
    let damping = if dt.contains("super::") {
        "W"
    } else {
        "W * DT"
    };
    let source = format!(
        "pub mod m {{
            #[state] pub struct State {{ pub p: f64, pub v: f64 }}
            #[control] pub struct Control {{ pub f: f64 }}
            #[params] pub struct Params {{
                #[default = core::f64::consts::FRAC_PI_2] pub a: f64,
                #[default = [2.0 * W, -W / 4.0]] pub b: [f64; 2],
            }}
            const N: usize = 3;
            const W: f64 = 2.0 * std::f64::consts::PI / N as f64;
            #[dynamics(continuous, integrator = euler, dt = {dt})]
            pub fn f(x: &State, u: &Control, p: &Params) -> State {{
                State {{ p: x.v, v: u.f - p.a * x.p - {damping} * x.v }}
            }}
        }}"
    );
    let module: syn::ItemMod = syn::parse_str(&source).expect("the model parses");
    let attr: TokenStream = options.parse().expect("the options lex");
    let tokens = expand(attr, module.into_token_stream());
    let file: syn::File = syn::parse2(tokens).expect("the expansion parses as a file");
    prettyplease::unparse(&file)
}

/// `dt`, defaults and consts fold as the compiler folds them; `DT` is emitted and readable in
/// the bodies; the model is reachable as `Model`.
#[test]
fn constant_expressions_fold() {
    use std::f64::consts::{FRAC_PI_2, PI};
    let text = constant_expressions("W / 100.0", "");
    assert!(!text.contains("compile_error"), "{text}");
    // emitted as written (the compiler folds them to the same values)
    assert!(text.contains("pub const DT: f64 = W / 100.0;"), "{text}");
    assert!(text.contains("a: core::f64::consts::FRAC_PI_2"), "{text}");
    assert!(text.contains("b: [2.0 * W, -W / 4.0]"), "{text}");
    // the folded step is the one the derivatives use: the Euler step's `v` row has
    // `1 - W * DT * DT` on `v` (the body's damping `W * DT` times the step)
    let w = 2.0 * PI / 3.0;
    let _ = FRAC_PI_2;
    let dt = w / 100.0;
    let entry = format!("{:?}", 1.0 - w * dt * dt);
    assert!(text.contains(&entry), "`{entry}` in {text}");
    assert!(text.contains("pub type Model = Params;"), "{text}");
    // known at expansion: no run-time check, derivatives unrolled at the value
    assert!(!text.contains("DT > 0.0"), "{text}");
}

/// A step naming a const the macro cannot see is left to the compiler: emitted as written,
/// checked positive by a const assertion, differentiated through the run-time integrator.
#[test]
fn deferred_step_is_checked_and_staged() {
    let text = constant_expressions("super::STEP * 0.5", "");
    assert!(!text.contains("compile_error"), "{text}");
    assert!(
        text.contains("pub const DT: f64 = super::STEP * 0.5;"),
        "{text}"
    );
    assert!(
        text.contains("DT > 0.0 && DT.is_finite(), \"the step `dt` must be positive\""),
        "{text}"
    );
    assert!(
        text.contains("__costate::model::ode::Integrator::Euler.step(self, DT"),
        "{text}"
    );
    // `unrolled` would fold the step into the expressions: refused on it
    let refused = constant_expressions("super::STEP, derivatives = unrolled", "");
    assert!(refused.contains("compile_error"), "{refused}");
    assert!(
        refused.contains("`derivatives = unrolled` folds `dt`"),
        "{refused}"
    );
}

/// `crate = path` is the one path the emitted code names the runtime by.
#[test]
fn crate_option_names_the_runtime() {
    let text = constant_expressions("0.1", "crate = ctl");
    assert!(text.contains("use ctl as __costate;"), "{text}");
    assert!(!text.contains("::costate"), "{text}");
    let default = constant_expressions("0.1", "");
    assert!(default.contains("use ::costate as __costate;"), "{default}");
}
