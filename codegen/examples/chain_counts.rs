//! Size, build time and memory of a planar N-link chain derived from its Lagrangian
//! (`models::chain`): operation counts of the continuous dynamics, the RK4 step, its Jacobian
//! `[fx fu]` and its lambda-Hessian, next to CasADi SX's counts for the same model (from
//! `shared/DESIGN.md`), with the arena's node count, the wall time to build each and the
//! process's peak resident memory.
//!
//! Also the per-stage kernels of the DSL's stage mode on this chain (the ODE with its Jacobian,
//! the Hessian of `mu' f`); CasADi's are printed by `peers/chain_stage_counts.py` (N = 2 / 3 /
//! 7: 388 / 1,168 / 18,732 and 1,170 / 3,942 / 68,857; ours 263 / 705 / 6,863 and 680 / 1,761
//! / 17,878).
//!
//! `cargo run --release -p costate-codegen --example chain_counts -- [N ...]` (default 2 3 5 7;
//! run one N per process to read its own peak memory).

use std::time::Instant;

use costate_codegen::{FunctionBuilder, Graph, models};

/// CasADi SX counts: N, continuous dynamics, step, step Jacobian, lambda-Hessian.
const CASADI: [(usize, [usize; 4]); 4] = [
    (2, [104, 468, 4_080, 13_205]),
    (3, [227, 986, 12_613, 41_280]),
    (5, [691, 2_894, 60_770, 204_541]),
    (7, [1_451, 5_986, 177_142, 597_025]),
];

/// Peak resident memory of this process in MB (Linux), or 0 elsewhere.
fn peak_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ns: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let ns = if ns.is_empty() { vec![2, 3, 5, 7] } else { ns };
    println!(
        "{:>2} {:>7} {:>7} {:>9} {:>9}   {:>7} {:>7} {:>9} {:>9}   {:>5} {:>5} {:>5} {:>5}   {:>9} {:>7} {:>8}",
        "N",
        "f",
        "step",
        "jac",
        "hess",
        "CasADi",
        "step",
        "jac",
        "hess",
        "f",
        "step",
        "jac",
        "hess",
        "nodes",
        "build s",
        "peak MB"
    );
    let mut result = Vec::new();
    for n in ns {
        let start = Instant::now();
        let g = Graph::new();
        let ode = models::chain_ode(&g, n)?;
        let xs = &ode.inputs()[0];
        let us = &ode.inputs()[1];
        let f = FunctionBuilder::new(&g, "f")
            .input("x", xs)
            .input("u", us)
            .output_vector("xdot", ode.outputs())
            .emit()?;
        // the per-stage kernels of stage mode (`derivatives = stages`): the ODE with its
        // Jacobian, and the Hessian of mu' f, against `peers/chain_stage_counts.py`
        let xu: Vec<_> = xs.iter().chain(us.iter()).copied().collect();
        let ode_jac = g.jacobian(ode.outputs(), &xu)?;
        let mu = g.symbols("mu", 2 * n);
        let ode_hess = g.lambda_hessian(ode.outputs(), &mu, &xu)?;
        let rate_jacobians = FunctionBuilder::new(&g, "rate_jacobians")
            .input("x", xs)
            .input("u", us)
            .output_vector("xdot", ode.outputs())
            .output_matrix("jac", &ode_jac)
            .emit()?;
        let rate_hessian = FunctionBuilder::new(&g, "rate_lambda_hessian")
            .input("x", xs)
            .input("u", us)
            .input("mu", &mu)
            .output_lower("h", &ode_hess)
            .emit()?;
        println!(
            "   stage kernels of N = {n}: f + df/d(x, u) {}, Hessian of mu'f {} ops",
            rate_jacobians.ops.total(),
            rate_hessian.ops.total()
        );
        let m = models::chain(&g, n)?;
        let [step, jac, hess] = m.emit_step_and_derivatives(&g)?;
        let seconds = start.elapsed().as_secs_f64();
        let ours = [
            f.ops.total(),
            step.ops.total(),
            jac.ops.total(),
            hess.ops.total(),
        ];
        let casadi = CASADI.iter().find(|c| c.0 == n).map(|c| c.1);
        let ratio = |k: usize| casadi.map_or(f64::NAN, |c| ours[k] as f64 / c[k] as f64);
        let c = casadi.unwrap_or([0; 4]);
        println!(
            "{:>2} {:>7} {:>7} {:>9} {:>9}   {:>7} {:>7} {:>9} {:>9}   {:>5.2} {:>5.2} {:>5.2} {:>5.2}   {:>9} {:>7.2} {:>8.0}",
            n,
            ours[0],
            ours[1],
            ours[2],
            ours[3],
            c[0],
            c[1],
            c[2],
            c[3],
            ratio(0),
            ratio(1),
            ratio(2),
            ratio(3),
            g.len(),
            seconds,
            peak_mb()
        );
        result.push(format!(
            "\"{n}\":{{\"f\":{},\"step\":{},\"jac\":{},\"hess\":{},\"nodes\":{},\"seconds\":{seconds:.2}}}",
            ours[0], ours[1], ours[2], ours[3], g.len()
        ));
    }
    println!("(ratios: ours / CasADi SX; peak MB is the process's, cumulative over the rows)");
    println!("RESULT {{{}}}", result.join(","));
    Ok(())
}
