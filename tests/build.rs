//! Generates, with costate-codegen, the basis functions of the HJB value-function approximation
//! `V(x) = W' phi(x)` used by `tests/generated_basis.rs`: all monomials of `x in R^2` of degree
//! 2 to 4 and their exact gradients, as one straight-line function in `OUT_DIR`. This is the
//! path the DSL will take for bases; today it shows that `runtime::hjb` runs on generated code.
//!
//! It also writes `derivative_modes.rs`: the cart-pole, the 2-link arm and the N-link chain
//! with `derivatives = ..` set to each mode (text replacements of the model files, so the
//! variants cannot drift from them), for the tests that both modes give the same derivatives.
//!
//! And `random_models.rs`: a batch of random declarations from `costate-fuzz` (continuous,
//! discrete and Lagrangian), compiled here so that their emitted derivatives can be checked
//! against differences of their plain functions (`tests/random_models.rs`), with `CHECKS`, a
//! table of one check per model, and `SOLVES`, one solver-fuzzing run per model.
//!
//! And `examples_models.rs`: the examples' 2-link arm stepped by RK4 (the engine's reference
//! model `costate_codegen::models::arm2` is that step; the examples step it by semi-implicit
//! Euler, as Crocoddyl does) and the examples' pendulum with the tests' own items added
//! (`src/models/pendulum_extras.rs`: a cost with a select, a basis beside the dynamics). One
//! declaration of each model, so the tests cannot drift from what the examples solve.
//!
//! And `lagrangian_chain3.rs`: the chain of `src/models/lagrangian_chain.rs` with three links
//! (a model's sizes are consts of its module, so a second size is a second module).

use std::{env, fs, path::PathBuf};

use costate_codegen::{Expr, FunctionBuilder, Graph};

/// Exponents of the monomials of `NX = 2` variables with total degree `lo..=hi`, by degree,
/// then by decreasing exponent of `x1` (the order of `costate::hjb::basis::Monomials`).
fn exponents(lo: u32, hi: u32) -> Vec<[u32; 2]> {
    (lo..=hi)
        .flat_map(|d| (0..=d).rev().map(move |a| [a, d - a]))
        .collect()
}

/// `source` (one `#[costate::model] pub mod name`) as module `renamed`, with `derivatives =
/// mode` in its dynamics attribute and, for the chain, `links` links.
fn variant(source: &str, name: &str, renamed: &str, mode: &str, links: Option<usize>) -> String {
    variant_with(source, name, renamed, mode, links, None)
}

/// The examples' models the tests share.
const EXAMPLES_ARM2: &str = "../examples/src/models/arm2.rs";
const EXAMPLES_PENDULUM: &str = "../examples/src/models/pendulum.rs";
/// The tests' own items in the examples' pendulum.
const PENDULUM_EXTRAS: &str = "src/models/pendulum_extras.rs";

/// The examples' arm, stepped by RK4 as the engine's reference model is.
fn arm2_rk4() -> Result<String, Box<dyn std::error::Error>> {
    let source = fs::read_to_string(EXAMPLES_ARM2)?;
    let theirs = "integrator = semi_implicit_euler";
    assert!(
        source.contains(theirs),
        "the examples' arm2 is semi-implicit Euler"
    );
    Ok(source.replace(theirs, "integrator = rk4"))
}

/// The examples' pendulum with the tests' items added before the module's closing brace.
fn pendulum_with_extras() -> Result<String, Box<dyn std::error::Error>> {
    let mut source = fs::read_to_string(EXAMPLES_PENDULUM)?;
    let extras = fs::read_to_string(PENDULUM_EXTRAS)?;
    let end = source.trim_end().rfind('}').expect("the module closes");
    source.insert_str(end, &extras);
    Ok(source)
}

/// `examples_models.rs`: the shared models as the tests use them.
fn examples_models() -> Result<(), Box<dyn std::error::Error>> {
    for f in [EXAMPLES_ARM2, EXAMPLES_PENDULUM, PENDULUM_EXTRAS] {
        println!("cargo::rerun-if-changed={f}");
    }
    let out = arm2_rk4()? + &pendulum_with_extras()?;
    fs::write(
        PathBuf::from(env::var("OUT_DIR")?).join("examples_models.rs"),
        out,
    )?;
    Ok(())
}

/// [`variant`], with `integrator = rk4` replaced by `integrator = {integrator}` if given.
fn variant_with(
    source: &str,
    name: &str,
    renamed: &str,
    mode: &str,
    links: Option<usize>,
    integrator: Option<&str>,
) -> String {
    let module = format!("pub mod {name} {{");
    assert!(source.contains(&module), "{name}: module not found");
    let mut text = source.replace(&module, &format!("pub mod {renamed} {{"));
    if let Some(n) = links {
        let two = "pub const N: usize = 2;";
        assert!(text.contains(two), "the chain has `{two}`");
        text = text.replace(two, &format!("pub const N: usize = {n};"));
    }
    if let Some(integrator) = integrator {
        assert!(text.contains("integrator = rk4"), "{name}: not rk4");
        text = text.replace("integrator = rk4", &format!("integrator = {integrator}"));
    }
    if mode != "default" {
        let at = text
            .find("#[dynamics(continuous")
            .expect("continuous dynamics");
        let end = at + text[at..].find(")]").expect("the attribute closes");
        text.insert_str(end, &format!(", derivatives = {mode}"));
    }
    text
}

fn derivative_modes() -> Result<(), Box<dyn std::error::Error>> {
    let cartpole = "../examples/src/models/cartpole.rs";
    let (chain, piecewise) = ("src/models/chain.rs", "src/models/piecewise.rs");
    for f in [cartpole, chain, piecewise] {
        println!("cargo::rerun-if-changed={f}");
    }
    let (cartpole, arm2, chain) = (
        fs::read_to_string(cartpole)?,
        arm2_rk4()?,
        fs::read_to_string(chain)?,
    );
    let pendulum = fs::read_to_string(EXAMPLES_PENDULUM)?;
    let piecewise = fs::read_to_string(piecewise)?;
    let mut out = String::new();
    // the other integrators: the pendulum is semi-implicit Euler, the cart-pole by Euler
    for (renamed, mode) in [
        ("pendulum_stages", "stages"),
        ("pendulum_unrolled", "unrolled"),
    ] {
        out.push_str(&variant(&pendulum, "pendulum", renamed, mode, None));
    }
    for (renamed, mode) in [
        ("cartpole_euler_stages", "stages"),
        ("cartpole_euler_unrolled", "unrolled"),
    ] {
        out.push_str(&variant_with(
            &cartpole,
            "cartpole",
            renamed,
            mode,
            None,
            Some("euler"),
        ));
    }
    for (source, name, renamed, mode, links) in [
        (&cartpole, "cartpole", "cartpole_stages", "stages", None),
        (&cartpole, "cartpole", "cartpole_unrolled", "unrolled", None),
        (&arm2, "arm2", "arm2_stages", "stages", None),
        (&arm2, "arm2", "arm2_unrolled", "unrolled", None),
        (&chain, "chain", "chain_stages", "stages", None),
        (&chain, "chain", "chain_unrolled", "unrolled", None),
        (&chain, "chain", "chain3", "default", Some(3)),
        (&piecewise, "piecewise", "piecewise_stages", "stages", None),
        (
            &piecewise,
            "piecewise",
            "piecewise_unrolled",
            "unrolled",
            None,
        ),
    ] {
        out.push_str(&variant(source, name, renamed, mode, links));
    }
    // behind the feature `large-models`: the 3-link chain unrolled (seconds to expand) and
    // the 7-link chain (stage mode by the default rule)
    out.push_str("#[cfg(feature = \"large-models\")]\n");
    out.push_str(&variant(
        &chain,
        "chain",
        "chain3_unrolled",
        "unrolled",
        Some(3),
    ));
    out.push_str("#[cfg(feature = \"large-models\")]\n");
    out.push_str(&variant(&chain, "chain", "chain7", "default", Some(7)));
    fs::write(
        PathBuf::from(env::var("OUT_DIR")?).join("derivative_modes.rs"),
        out,
    )?;
    Ok(())
}

/// How many random models the batch compiles.
const RANDOM_MODELS: u64 = 32;

fn random_models() -> Result<(), Box<dyn std::error::Error>> {
    use costate_fuzz::{Form, declaration};
    let mut models = String::new();
    let mut checks = String::new();
    let mut solves = String::new();
    let mut seed = 0;
    let mut count = 0;
    while count < RANDOM_MODELS {
        seed += 1;
        let name = format!("random{seed}");
        let d = declaration(seed, &name);
        if d.form == Form::ControlAffine {
            continue;
        }
        count += 1;
        models.push_str(&format!(
            "/// A random model of the batch (seed {seed}).\n#[costate::model]\n{}\n",
            d.source
        ));
        // the same names with or without `#[params]` and `#[cost_inputs]`
        let model = format!("{name}::Model::default()");
        let (stage, terminal) = d.costs.expect("every form here has costs");
        let cost = |c: &str| format!("{name}::{c}::default()");
        let p = if d.params { ", &m" } else { "" };
        solves.push_str(&format!("    |s| crate::random_solve::run(&{model}, s),\n"));
        checks.push_str(&format!(
            "    ({seed}, || {{\n        let m = {model};\n        crate::random_check::check(\n            {seed},\n            &m,\n            &{},\n            &{},\n            |x, u| {name}::step(&{name}::State::from_vector(x), &{name}::Control::from_vector(u){p}).to_vector(),\n        )\n    }}),\n",
            cost(&stage),
            cost(&terminal),
        ));
    }
    let out = format!(
        "{models}\n/// One check per model of the batch: its seed and the check.\npub const CHECKS: &[(u64, fn() -> Result<(), String>)] = &[\n{checks}];\n\n/// One fuzzing run per model of the batch (`crate::random_solve`).\npub const SOLVES: &[fn(&crate::random_solve::Scenario) -> Result<crate::random_solve::Outcome, String>] = &[\n{solves}];\n"
    );
    fs::write(
        PathBuf::from(env::var("OUT_DIR")?).join("random_models.rs"),
        out,
    )?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo::rerun-if-changed=build.rs");
    random_models()?;
    println!("cargo::rerun-if-changed=src/models/lagrangian_chain.rs");
    let chain = fs::read_to_string("src/models/lagrangian_chain.rs")?;
    let chain3 = variant(
        &chain,
        "lagrangian_chain",
        "lagrangian_chain3",
        "default",
        Some(3),
    );
    fs::write(
        PathBuf::from(env::var("OUT_DIR")?).join("lagrangian_chain3.rs"),
        chain3,
    )?;
    examples_models()?;
    derivative_modes()?;
    let g = Graph::new();
    let x = g.symbols("x", 2);
    let phi: Vec<Expr<'_>> = exponents(2, 4)
        .iter()
        .map(|e| x[0].powi(e[0] as i32) * x[1].powi(e[1] as i32))
        .collect();
    let grad = g.jacobian(&phi, &x)?;
    let f = FunctionBuilder::new(&g, "monomials_2_to_4")
        .doc("The 12 monomials of degree 2 to 4 of `x` and their gradients, generated by costate-codegen.")
        .input("x", &x)
        .output_vector("phi", &phi)
        .output_matrix("grad", &grad)
        .emit()?;
    let out = PathBuf::from(env::var("OUT_DIR")?).join("basis.rs");
    fs::write(out, f.tokens.to_string())?;
    Ok(())
}
