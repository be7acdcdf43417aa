//! Cart-pole swing-up by iLQR on learned time-varying linear models (`costate::learn`): the
//! solver sees only a black-box simulator (a closure around the DSL model's `step`), rolls out
//! the maximum-entropy stochastic controller around its trajectory, fits
//! `x+ = A_t x + B_t u + D_t` per step by ridge least squares, and runs the LQR backward pass
//! on the fits, with a line search on real rollouts. Compared with iLQR with the model's
//! exact derivatives (`costate::ddp`) on the same problem (`problems::cartpole_swing_up`).
//!
//! Prints the iteration log (cost, rollouts so far, fit residual, and the largest relative
//! error of the fitted `[A_t B_t]` against the exact Jacobians along the trajectory the fit
//! was sampled around), writes `out/learned_dynamics/{iterations,trajectories}.csv`,
//! `cost.png` (per iteration: both costs above the exact optimum, the fits' Jacobian error) and `trajectories.png`, and ends with
//! `RESULT {"cost", "cost_exact", "jac_err", "rollouts"}` (plus `iterations`,
//! `iterations_exact`, `status`).

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::learn::{IterationLog, LearnedIlqr};
use costate::model::Dynamics;
use costate::nalgebra::SVector;
use costate_examples::models::cartpole::{Cartpole, DT, Task};
use costate_examples::ocp::Method;
use costate_examples::problems::{
    CARTPOLE_HORIZON, cartpole_learned_options, cartpole_swing_up, learned_jacobian_error,
};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("learned_dynamics")?;
    // the swing-up of `cartpole.rs`: its model, costs, start and zero-force first guess
    let swing = cartpole_swing_up(Cartpole::default(), &Task::default());
    let model = swing.model;

    let options = Options {
        max_iterations: 500,
        log: true,
        ..Options::default()
    };
    let problem = Problem::new(&swing.model, &swing.running, &swing.terminal);
    let mut exact = Solver::<4, 1>::new(CARTPOLE_HORIZON);
    let warm = WarmStart::Controls(&swing.guess);
    let sol_exact = exact.solve(Method::Ilqr, &problem, &swing.x0, warm, &options)?;
    println!(
        "iLQR with exact derivatives: cost {:.8}, {} iterations, {:?}",
        sol_exact.cost, sol_exact.iterations, sol_exact.status
    );

    let mut learned = LearnedIlqr::<4, 1>::new(CARTPOLE_HORIZON, cartpole_learned_options())?;
    let mut rows = Vec::new();
    println!("iLQR on learned models (the solver sees only x+ = sim(x, u)):");
    println!("{}    jac_err", IterationLog::HEADER);
    // the solver sees only a closure around the model's step, never its Jacobians
    let sim = |x: &SVector<f64, 4>, u: &SVector<f64, 1>| model.step(x, u);
    let (running, terminal, x0) = (&swing.running, &swing.terminal, &swing.x0);
    let sol = learned.solve_with(sim, running, terminal, x0, &swing.guess, |log, s| {
        let jac = learned_jacobian_error(&model, s);
        println!("{log} {jac:10.3e}");
        rows.push(vec![
            log.iteration as f64,
            log.cost,
            log.rollouts as f64,
            log.fit_residual,
            jac,
        ]);
    })?;
    let jac_err = learned_jacobian_error(&model, &learned);
    println!(
        "learned: cost {:.8} ({:?} after {} iterations, {} rollouts); exact: {:.8}; relative difference {:.2e}; jacobian error {:.2e}",
        sol.cost,
        sol.status,
        sol.iterations,
        sol.rollouts,
        sol_exact.cost,
        (sol.cost - sol_exact.cost) / sol_exact.cost,
        jac_err
    );
    write_csv(
        &dir.join("iterations.csv"),
        &["iteration", "cost", "rollouts", "fit_residual", "jac_err"],
        &rows,
    )?;

    let traj: Vec<Vec<f64>> = (0..=CARTPOLE_HORIZON)
        .map(|t| {
            let (xl, xe) = (learned.states()[t], exact.states()[t]);
            let u =
                |us: &[costate::nalgebra::SVector<f64, 1>]| us.get(t).map_or(f64::NAN, |u| u[0]);
            let mut row = vec![t as f64 * DT];
            row.extend(xl.iter());
            row.push(u(learned.controls()));
            row.extend(xe.iter());
            row.push(u(exact.controls()));
            row
        })
        .collect();
    write_csv(
        &dir.join("trajectories.csv"),
        &[
            "t",
            "p",
            "theta",
            "v",
            "omega",
            "force",
            "p_exact",
            "theta_exact",
            "v_exact",
            "omega_exact",
            "force_exact",
        ],
        &traj,
    )?;

    // the gap to the exact-derivative optimum on a log scale (points at or below it dropped)
    let gap = |points: &mut dyn Iterator<Item = (usize, f64)>| -> Vec<(f64, f64)> {
        points
            .filter(|&(_, c)| c > sol_exact.cost)
            .map(|(i, c)| (i as f64, (c - sol_exact.cost).log10()))
            .collect()
    };
    let learned_gap = gap(&mut sol.log.iter().map(|l| (l.iteration, l.cost)));
    let exact_gap = gap(&mut exact.log().iter().map(|l| (l.iteration, l.cost)));
    let jac: Vec<_> = rows.iter().map(|r| (r[0], r[4].log10())).collect();
    line_plot(
        &dir.join("cost.png"),
        "cart-pole swing-up: cost above the exact-derivative optimum per iteration",
        "iteration",
        "log10",
        &[
            Series::new("cost - optimum, learned models", learned_gap),
            Series::dashed("cost - optimum, exact derivatives", exact_gap),
            Series::new("max relative Jacobian error of the fits", jac),
        ],
    )?;
    let curve = |xs: &[costate::nalgebra::SVector<f64, 4>], i: usize| -> Vec<(f64, f64)> {
        xs.iter()
            .enumerate()
            .map(|(t, x)| (t as f64 * DT, x[i]))
            .collect()
    };
    line_plot(
        &dir.join("trajectories.png"),
        "cart-pole swing-up: learned models (solid) vs exact derivatives (dashed)",
        "t (s)",
        "state",
        &[
            Series::new("pole angle (rad), learned", curve(learned.states(), 1)),
            Series::new("cart position (m), learned", curve(learned.states(), 0)),
            Series::dashed("pole angle (rad), exact", curve(exact.states(), 1)),
            Series::dashed("cart position (m), exact", curve(exact.states(), 0)),
        ],
    )?;
    result_line(&json!({
        "cost": sol.cost,
        "cost_exact": sol_exact.cost,
        "jac_err": jac_err,
        "rollouts": sol.rollouts,
        "iterations": sol.iterations,
        "iterations_exact": sol_exact.iterations,
        "status": format!("{:?}", sol.status),
    }));
    Ok(())
}
