//! The rocket's maximum-radius orbit transfer of `examples/rocket.rs` (Bryson & Ho; RK4,
//! N = 100) with its circular-orbit conditions `w_T = 0`, `v_T = sqrt(mu / r_T)` as true
//! equality constraints of the NLP, by multiple-shooting SQP (`costate::sqp`, exact
//! Lagrangian Hessian) from the augmented Lagrangian's start (tangential thrust rolled out).
//!
//! With no running cost and the linear terminal cost `-r` the first QP's objective is linear
//! (zero multipliers): the SQP gets there through its Levenberg term (`Options::proximal_cut`:
//! a step the line search would cut below 1 % is a QP model trusted too far, so `mu |dz|^2
//! / 2` grows and the QP is solved again; after full steps `mu` shrinks to zero). The same
//! optimum as CasADi + Ipopt on the same multiple-shooting NLP (`scripts/rocket_casadi.py`,
//! `r_T = 1.525253385565`) and as the augmented Lagrangian around DDP, which it is timed
//! against here (the medians of repeated solves of each, same start, logs off).
//!
//! Prints the SQP iteration log, writes `out/rocket_sqp/trajectory.csv` and `rocket_sqp.png`
//! (the thrust angle on one continuous branch, the augmented Lagrangian's dashed), and ends
//! with `RESULT {json}`: `r_final`, `violation`, `iterations`, `converged`, `solve_ms` (the
//! SQP's median), `al_solve_ms`, `al_iterations` (inner DDP iterations), `qp_iterations`,
//! `r_final_ipopt`.

use std::time::Instant;

use costate::ddp::WarmStart;
use costate::model::Unconstrained;
use costate::nalgebra::SVector;
use costate::sqp::{Hessian, IterationLog, Options, Problem, Solution, Sqp};
use costate_examples::models::rocket;
use costate_examples::models::rocket_orbit::{
    CircularOrbit, DT, HORIZON, OrbitTransfer, R_FINAL_IPOPT, continuous_angles, options, solve,
};
use costate_examples::ocp::write_trajectory;
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::json;

/// The median wall time (ms) of repeated runs of `f`: at least 5, for at most about a second.
fn median_ms(mut f: impl FnMut() -> Result<(), ExampleError>) -> Result<f64, ExampleError> {
    let mut times = Vec::new();
    let clock = Instant::now();
    while times.len() < 5 || (times.len() < 50 && clock.elapsed().as_secs_f64() < 1.0) {
        let start = Instant::now();
        f()?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

fn main() -> Result<(), ExampleError> {
    // the model, a zero running cost, the start and tangential thrust as the first guess
    let transfer = OrbitTransfer::default();
    // the objective is the final radius; the circular orbit is a terminal equality
    let problem = Problem::new(&transfer.model, &transfer.none, &rocket::FinalRadius)
        .with_constraints(&Unconstrained, &CircularOrbit);
    let warm = WarmStart::Controls(&transfer.guess);
    let mut sqp = Sqp::<4, 1, 2>::new(HORIZON);
    let options = Options::default();
    let sol: Solution = sqp.solve(Hessian::Exact, &problem, &transfer.x0, warm, &options)?;
    println!("rocket orbit transfer, circular-orbit conditions as equalities, by SQP");
    println!("{}", IterationLog::HEADER);
    for line in sqp.log() {
        println!("{line}");
    }
    let r_final = sqp.states()[HORIZON][0];
    println!(
        "{:?} after {} iterations ({} QP iterations): r_T = {r_final:.12} (Ipopt {R_FINAL_IPOPT:.12}), violation {:.1e}, stationarity {:.1e}",
        sol.status, sol.iterations, sol.qp_iterations, sol.violation, sol.stationarity
    );

    let quiet = Options {
        log: false,
        ..options
    };
    let solve_ms = median_ms(|| {
        sqp.solve(Hessian::Exact, &problem, &transfer.x0, warm, &quiet)
            .map(|_| ())
            .map_err(Into::into)
    })?;
    let mut al_options = options_quiet();
    let al = solve(true, &al_options)?;
    al_options.log = false;
    let al_solve_ms = median_ms(|| solve(true, &al_options).map(|_| ()).map_err(Into::into))?;
    println!(
        "median solve: SQP {solve_ms:.3} ms, augmented Lagrangian around DDP {al_solve_ms:.3} ms ({} outer / {} inner iterations, r_T = {:.12}): ratio {:.2}",
        al.solution.outer_iterations,
        al.solution.iterations,
        al.r_final(),
        solve_ms / al_solve_ms
    );

    let dir = out_dir("rocket_sqp")?;
    let phi = continuous_angles(sqp.controls());
    write_trajectory::<rocket::Model, 4, 1>(&dir.join("trajectory.csv"), DT, sqp.states(), &phi)?;
    let states = sqp.states();
    let mut curves: Vec<Series> = ["r", "w", "v", "m"]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let points = states
                .iter()
                .enumerate()
                .map(|(t, x)| (t as f64 * DT, x[k]))
                .collect();
            Series::new(format!("{name} (SQP)"), points)
        })
        .collect();
    let angle = |us: &[SVector<f64, 1>]| -> Vec<(f64, f64)> {
        continuous_angles(us)
            .iter()
            .enumerate()
            .map(|(t, u)| (t as f64 * DT, u[0]))
            .collect()
    };
    curves.push(Series::new("phi, rad (SQP)", angle(sqp.controls())));
    curves.push(Series::dashed(
        "phi, rad (augmented Lagrangian)",
        angle(al.solver.solver().controls()),
    ));
    line_plot(
        &dir.join("rocket_sqp.png"),
        "Max-radius orbit transfer by SQP, orbit conditions as equalities (N = 100 RK4)",
        "t",
        "state, thrust angle",
        &curves,
    )?;
    result_line(&json!({
        "r_final": r_final,
        "violation": sol.violation,
        "iterations": sol.iterations,
        "converged": sol.converged(),
        "solve_ms": solve_ms,
        "qp_iterations": sol.qp_iterations,
        "al_solve_ms": al_solve_ms,
        "al_iterations": al.solution.iterations,
        "al_outer_iterations": al.solution.outer_iterations,
        "r_final_ipopt": R_FINAL_IPOPT,
    }));
    Ok(())
}

/// The augmented Lagrangian's options of `examples/rocket.rs` with its inner logs off.
fn options_quiet() -> costate::ddp::AlOptions {
    let mut o = options(true);
    o.inner.log = false;
    o
}
