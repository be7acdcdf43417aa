//! Closed-loop MPC of the cart-pole on a cart track: `examples/mpc_cartpole.rs` (the plant's
//! pole 20 % heavier than the model's, the pushes at 2 s and 5 s, a 2 s horizon every 0.05 s)
//! with the cart held within `|p| <= 0.3 m` by the augmented-Lagrangian controller
//! (`costate::mpc::ConstrainedMpc`, DDP inside, at most 5 inner iterations per inner solve
//! and 8 outer iterations per step). The unconstrained controller lets the cart run 0.46 m
//! after the second push.
//!
//! Runs three times, once per multiplier start: `Zero` (every step cold), `Kept` (the last
//! step's multipliers shifted by one knot, the penalty restarted) and `KeptWithPenalty`
//! (shifted multipliers and the last penalty). Measured here (`cargo run --release -p
//! costate-examples --example mpc_cartpole_track`): 333, 283 and 232 inner iterations over
//! the 160 steps, so the shifted multipliers with the kept penalty converge in the fewest;
//! the logged and plotted run is that one. The track is an inequality on the predicted
//! states only (from the second knot on: the first is the measured state): the plant, which
//! the prediction does not know exactly, goes past it by at most 0.35 mm.
//!
//! Prints a log line per 0.5 s, writes `out/mpc_cartpole_track/closed_loop.csv` (states,
//! force, inner iterations and solve time per step) and `closed_loop.png` (the track limit
//! dashed), and ends with `RESULT {json}`: `cost`, `iterations` (inner, total), `converged`,
//! `final_state`, `solve_ms` (median per step), `worst_solve_ms`, `max_violation` (largest
//! `|p| - p_max` at the plant's states, m), `unconstrained_max_p`, `iterations_cold`,
//! `iterations_kept`, `iterations_kept_penalty`, `upright`, `steps`.

use costate::ddp::{Method, MultiplierStart, Problem};
use costate::mpc::ConstrainedMpc;
use costate_examples::models::cartpole::{Cartpole, DT};
use costate_examples::ocp::report_closed_loop;
use costate_examples::problems::{
    CartTrack, CartpoleMpc, MPC_HORIZON, MPC_STEPS, TRACK_LIMIT, cartpole_mpc_track_options,
};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::json;

/// Closed-loop steps (8 s).
const STEPS: usize = MPC_STEPS;

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("mpc_cartpole_track")?;
    let pi = std::f64::consts::PI;
    let farthest = |states: &[costate::nalgebra::SVector<f64, 4>]| {
        states.iter().map(|x| x[0].abs()).fold(0.0, f64::max)
    };
    // `mpc_cartpole`'s scenario: model, plant and pushes, costs, start, first guess
    let scenario = CartpoleMpc::default();
    let free = scenario.run(Method::Ddp, STEPS)?;
    // the track, as stage and terminal inequality rows
    let track = CartTrack { p_max: TRACK_LIMIT };
    let problem = Problem::new(&scenario.model, &scenario.running, &scenario.terminal)
        .with_constraints(&track, &track);
    let mut totals = Vec::new();
    let mut runs = Vec::new();
    for start in [
        MultiplierStart::Zero,
        MultiplierStart::Kept,
        MultiplierStart::KeptWithPenalty,
    ] {
        // at most 8 outer iterations of at most 5 inner ones a step, the multipliers started
        // as `start` says
        let options = cartpole_mpc_track_options(start);
        let mut mpc = ConstrainedMpc::<4, 1, 2, 2>::new(MPC_HORIZON, Method::Ddp, options);
        mpc.set_initial_trajectory(&scenario.upright, &scenario.zero_force)?;
        let run = mpc.closed_loop(&problem, &scenario.x0, STEPS, |x, u, k| {
            scenario.plant_step(x, u, k)
        })?;
        let total: usize = run.iterations.iter().sum();
        println!(
            "multipliers {start:?}: {total} inner iterations, farthest |p| {:.4} m, median solve {:.3} ms",
            farthest(&run.states),
            run.median_solve_ms()
        );
        totals.push(total);
        runs.push(run);
    }
    let run = runs.pop().expect("three runs");
    println!(
        "cart-pole MPC on a track |p| <= {TRACK_LIMIT} m (unconstrained: {:.4} m), DDP, KeptWithPenalty multipliers",
        farthest(&free.states)
    );
    report_closed_loop::<Cartpole, 4, 1>(&dir.join("closed_loop.csv"), DT, &run, 10)?;
    let curve = |states: &[costate::nalgebra::SVector<f64, 4>], i: usize| -> Vec<(f64, f64)> {
        (0..STEPS).map(|k| (k as f64 * DT, states[k][i])).collect()
    };
    let end = STEPS as f64 * DT;
    line_plot(
        &dir.join("closed_loop.png"),
        "cart-pole MPC on a cart track |p| <= 0.3 m, plant pole 20 % heavier, pushes at 2 s and 5 s",
        "t (s)",
        "state (m, rad)",
        &[
            Series::new("cart position, constrained (m)", curve(&run.states, 0)),
            Series::new(
                "tilt theta - pi, constrained (rad)",
                (0..STEPS)
                    .map(|k| (k as f64 * DT, run.states[k][1] - pi))
                    .collect(),
            ),
            Series::dashed("cart position, unconstrained (m)", curve(&free.states, 0)),
            Series::dashed(
                "track limit +0.3 m",
                vec![(0.0, TRACK_LIMIT), (end, TRACK_LIMIT)],
            ),
            Series::dashed(
                "track limit -0.3 m",
                vec![(0.0, -TRACK_LIMIT), (end, -TRACK_LIMIT)],
            ),
        ],
    )?;

    let last = run.states[STEPS];
    let max_violation = (farthest(&run.states) - TRACK_LIMIT).max(0.0);
    let upright = (last[1] - pi).abs() < 0.05 && last[0].abs() < 0.1;
    println!(
        "closed-loop cost {:.6}, max violation {max_violation:.2e} m, solve median {:.3} ms, worst {:.3} ms, {} steps unconverged",
        run.cost,
        run.median_solve_ms(),
        run.worst_solve_ms(),
        run.unconverged
    );
    result_line(&json!({
        "cost": run.cost,
        "iterations": totals[2],
        "converged": run.unconverged == 0,
        "unconverged_steps": run.unconverged,
        "final_state": last.iter().copied().collect::<Vec<f64>>(),
        "solve_ms": run.median_solve_ms(),
        "worst_solve_ms": run.worst_solve_ms(),
        "max_violation": max_violation,
        "unconstrained_max_p": farthest(&free.states),
        "iterations_cold": totals[0],
        "iterations_kept": totals[1],
        "iterations_kept_penalty": totals[2],
        "upright": upright,
        "steps": STEPS,
    }));
    Ok(())
}
