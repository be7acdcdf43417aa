//! Writes one large emitted function to a file, for measuring compile time against the size of
//! a function body (`scripts/compile_time.sh`).
//!
//! `cargo run --release -p costate-codegen --example emit_large -- STEPS MAX_STATEMENTS OUT.rs`
//!
//! The function is the Jacobian of STEPS composed RK4 steps of the 2-link arm with respect to
//! the initial state and the (held) torques: its size grows linearly with STEPS.

use costate_codegen::{FunctionBuilder, Graph, integrate, models};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, steps, max_statements, out] = args.as_slice() else {
        return Err("usage: emit_large STEPS MAX_STATEMENTS OUT.rs".into());
    };
    let (steps, max_statements): (usize, usize) = (steps.parse()?, max_statements.parse()?);
    let g = Graph::new();
    let (x, u) = (g.symbols("x", 4), g.symbols("u", 2));
    let mut state = x.clone();
    for _ in 0..steps {
        state = integrate::rk4(models::arm2_ode, &state, &u, 0.01)?;
    }
    let xu: Vec<_> = x.iter().chain(&u).copied().collect();
    let jac = g.jacobian(&state, &xu)?;
    let emitted = FunctionBuilder::new(&g, "large")
        .input("x", &x)
        .input("u", &u)
        .output_matrix("jac", &jac)
        .max_statements(max_statements)
        .emit()?;
    std::fs::write(out, emitted.tokens.to_string())?;
    println!("{} {}", emitted.ops.total(), out);
    Ok(())
}
