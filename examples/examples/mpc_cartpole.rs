//! Closed-loop MPC of the cart-pole (the DSL model of `costate_examples::models::cartpole`):
//! keep the pole upright and the cart at the origin for 8 s while the plant's pole is 20 %
//! heavier than the model's and two pushes hit it (the pole's rate jumps by 1 rad/s at 2 s
//! and the cart's velocity by -1 m/s at 5 s). Every 0.05 s the controller solves a 2 s horizon
//! (40 knots) by DDP, warm-started from the previous solution shifted by one knot, with at
//! most 5 iterations.
//!
//! Prints a log line per 0.5 s, writes `out/mpc_cartpole/closed_loop.csv` (the plant's states,
//! the applied force, iterations and solve time per step) and `out/mpc_cartpole/closed_loop.png`,
//! and ends with `RESULT {json}`: `cost` (closed-loop), `iterations` (total over the steps),
//! `converged` (every step's solve converged), `final_state`, `solve_ms` (median per step),
//! `worst_solve_ms`, `max_tilt` (largest |theta - pi| after the start, rad), `upright` (the
//! final tilt below 0.05 rad and the cart within 0.1 m of the origin), `steps`.

use costate::ddp::{Method, Options, Problem};
use costate::mpc::Mpc;
use costate_examples::models::cartpole::{Cartpole, DT};
use costate_examples::ocp::report_closed_loop;
use costate_examples::problems::{CartpoleMpc, MPC_HORIZON, MPC_STEPS};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::json;

/// Closed-loop steps (8 s).
const STEPS: usize = MPC_STEPS;

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("mpc_cartpole")?;
    // the model, the heavier plant with its pushes, the costs, the start and the first guess
    let scenario = CartpoleMpc::default();
    let (model, plant) = (scenario.model, scenario.plant);
    let problem = Problem::new(&model, &scenario.running, &scenario.terminal);
    // real-time iteration: at most 5 iterations a step, each warm-started from the last
    let options = Options {
        max_iterations: 5,
        ..Options::default()
    };
    let (upright, zero_force) = (&scenario.upright, &scenario.zero_force);
    let mut mpc = Mpc::<4, 1>::new(MPC_HORIZON, Method::Ddp, options)
        .with_initial_trajectory(upright, zero_force)?;
    let run = mpc.closed_loop(&problem, &scenario.x0, STEPS, |x, u, k| {
        scenario.plant_step(x, u, k)
    })?;
    let pi = std::f64::consts::PI;
    println!(
        "cart-pole MPC: model mp = {}, plant mp = {}, horizon {MPC_HORIZON}, DDP, at most 5 iterations per step",
        model.mp, plant.mp
    );
    report_closed_loop::<Cartpole, 4, 1>(&dir.join("closed_loop.csv"), DT, &run, 10)?;
    let curve = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..STEPS).map(|k| (k as f64 * DT, f(k))).collect()
    };
    let end = STEPS as f64 * DT;
    line_plot(
        &dir.join("closed_loop.png"),
        "cart-pole MPC, plant pole 20 % heavier, pushes at 2 s and 5 s",
        "t (s)",
        "state, force",
        &[
            Series::new("tilt theta - pi (rad)", curve(&|k| run.states[k][1] - pi)),
            Series::new("cart position (m)", curve(&|k| run.states[k][0])),
            Series::new("force / 10 (N)", curve(&|k| run.controls[k][0] / 10.0)),
            Series::reference("upright", vec![(0.0, 0.0), (end, 0.0)]),
        ],
    )?;

    let last = run.states[STEPS];
    let max_tilt = run.states[1..]
        .iter()
        .map(|x| (x[1] - pi).abs())
        .fold(0.0, f64::max);
    let upright = (last[1] - pi).abs() < 0.05 && last[0].abs() < 0.1;
    println!(
        "closed-loop cost {:.6}, max tilt {max_tilt:.4} rad, solve median {:.3} ms, worst {:.3} ms, {} steps unconverged",
        run.cost,
        run.median_solve_ms(),
        run.worst_solve_ms(),
        run.unconverged
    );
    result_line(&json!({
        "cost": run.cost,
        "iterations": run.iterations.iter().sum::<usize>(),
        "converged": run.unconverged == 0,
        "final_state": last.iter().copied().collect::<Vec<f64>>(),
        "solve_ms": run.median_solve_ms(),
        "worst_solve_ms": run.worst_solve_ms(),
        "max_tilt": max_tilt,
        "upright": upright,
        "steps": STEPS,
    }));
    Ok(())
}
