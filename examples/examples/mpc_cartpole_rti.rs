//! The cart-pole on its cart track by real-time iterations (SQP-RTI,
//! `costate::sqp::RealTimeSqp`), against the augmented-Lagrangian controller of
//! `examples/mpc_cartpole_track.rs` on the same plant: the pole 20 % heavier than the model's,
//! pushes at 2 s and 5 s, a 2 s horizon every 0.05 s, the cart within `|p| <= 0.3 m`.
//!
//! The real-time controller takes one multiple-shooting SQP iteration per step (after a first
//! step solved to convergence): before the state is measured it linearises the last
//! iterate shifted by one knot (`prepare`), and once it is measured it solves one QP from it
//! and applies the new first control (`feedback`); the track is a state bound of the QP, met
//! at every predicted knot from the second on. The augmented-Lagrangian controller runs DDP
//! inside at most 8 outer iterations of at most 5 inner ones a step.
//!
//! Measured here (test profile, one run; `cargo run --profile test -p costate-examples
//! --example mpc_cartpole_rti`): both end upright and overrun the track by a fraction of a
//! millimetre (0.26 mm by real-time iterations, 0.37 mm by the augmented Lagrangian), but the
//! real-time controller's closed-loop cost is 27.9 against 20.8, and its step 0.27 ms
//! (median; 0.24 ms of it the feedback) against 0.09 ms (worst 4.5 ms against 1.1 ms). Without
//! the track the two are alike (11.0854 by real-time iterations against 11.0853 by a full
//! SQP solve every step). Where a push makes the next knot's bound unreachable, the QP's
//! infeasible linearisation is relaxed (`sqp::Options::relaxation`), and the relaxation
//! scales the initial gap `x - x_0` with the violated rows: the one step a real-time
//! controller takes then answers for a state between the predicted and the measured one.
//! Soft state bounds in the QP (an exact l1 penalty, as acados's slacks) are the fix, not
//! yet written.
//!
//! Prints a log line per 0.5 s, writes `out/mpc_cartpole_rti/closed_loop.csv` (both plants'
//! states and forces, the real-time step's feedback and preparation times) and
//! `closed_loop.png`, and ends with `RESULT {json}`: for the real-time controller `cost` (the
//! closed-loop cost: the stage cost of every applied step and the terminal cost of the last
//! state), `max_violation` (the largest `|p| - 0.3` at the plant's states, m),
//! `feedback_ms` (median: the latency from measurement to control), `solve_ms` (median
//! feedback plus preparation), `worst_solve_ms` (the worst over the one-iteration steps),
//! `first_solve_ms`, `qp_iterations` (median per step), `failed_steps` (steps whose QP or
//! model failed); the same for the augmented Lagrangian as `al_cost`, `al_max_violation`,
//! `al_solve_ms`, `al_worst_solve_ms`, `al_unconverged`; `upright`, `steps`.

use std::time::Instant;

use costate::ddp::{Method, MultiplierStart};
use costate::model::{StageCost, TerminalCost};
use costate::mpc::ConstrainedMpc;
use costate::nalgebra::{SVector, vector};
use costate::sqp::{Hessian, Options, Problem, RealTimeSqp, Status};
use costate_examples::models::cartpole::DT;
use costate_examples::problems::{
    CartTrack, CartpoleMpc, MPC_HORIZON, MPC_STEPS, TRACK_LIMIT, cartpole_mpc_track_options,
};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

/// Closed-loop steps (8 s).
const STEPS: usize = MPC_STEPS;

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("mpc_cartpole_rti")?;
    let pi = std::f64::consts::PI;
    // `mpc_cartpole`'s scenario: model, plant and pushes, costs, start, first guess
    let scenario = CartpoleMpc::default();

    // the track as a bound on the cart position; no force limit, as for the AL controller
    let inf = f64::INFINITY;
    let problem = Problem::new(&scenario.model, &scenario.running, &scenario.terminal)
        .with_state_bounds(
            vector![-TRACK_LIMIT, -inf, -inf, -inf],
            vector![TRACK_LIMIT, inf, inf, inf],
        );
    let mut rti = RealTimeSqp::<4, 1, 0>::new(MPC_HORIZON, Hessian::Exact, Options::default());
    rti.set_initial_trajectory(&scenario.upright, &scenario.zero_force)?;
    let mut x = scenario.x0;
    let (mut states, mut forces) = (vec![x], Vec::with_capacity(STEPS));
    let (mut feedback_ms, mut prepare_ms) = (Vec::new(), Vec::new());
    let (mut qp_iterations, mut failed, mut cost) = (Vec::new(), 0, 0.0);
    println!("   t (s)      p (m)  theta-pi    force (N)  feedback ms  qp its  status");
    for k in 0..STEPS {
        let start = Instant::now();
        let step = rti.feedback(&problem, &x)?;
        feedback_ms.push(start.elapsed().as_secs_f64() * 1e3);
        // a real-time loop applies `step.control` now, and prepares while the plant moves
        let start = Instant::now();
        rti.prepare(&problem);
        prepare_ms.push(start.elapsed().as_secs_f64() * 1e3);
        let s = step.solution;
        qp_iterations.push(s.qp_iterations as f64);
        if !matches!(s.status, Status::Converged | Status::IterationLimit) {
            failed += 1;
        }
        if k % 10 == 0 {
            println!(
                "{:8.2} {:10.4} {:9.4} {:12.4} {:12.3} {:7} {:?}",
                k as f64 * DT,
                x[0],
                x[1] - pi,
                step.control[0],
                feedback_ms[k],
                s.qp_iterations,
                s.status
            );
        }
        cost += scenario.running.value(0, &x, &step.control);
        x = scenario.plant_step(&x, &step.control, k);
        forces.push(step.control[0]);
        states.push(x);
    }
    cost += scenario.terminal.value(&x);
    let step_ms: Vec<f64> = feedback_ms
        .iter()
        .zip(&prepare_ms)
        .map(|(f, p)| f + p)
        .collect();

    // the augmented-Lagrangian controller of `mpc_cartpole_track`, its best multiplier start
    let track = CartTrack { p_max: TRACK_LIMIT };
    let al_problem =
        costate::ddp::Problem::new(&scenario.model, &scenario.running, &scenario.terminal)
            .with_constraints(&track, &track);
    let options = cartpole_mpc_track_options(MultiplierStart::KeptWithPenalty);
    let mut al = ConstrainedMpc::<4, 1, 2, 2>::new(MPC_HORIZON, Method::Ddp, options);
    al.set_initial_trajectory(&scenario.upright, &scenario.zero_force)?;
    let al_run = al.closed_loop(&al_problem, &scenario.x0, STEPS, |x, u, k| {
        scenario.plant_step(x, u, k)
    })?;

    let farthest =
        |states: &[SVector<f64, 4>]| states.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    let max_violation = (farthest(&states) - TRACK_LIMIT).max(0.0);
    let al_max_violation = (farthest(&al_run.states) - TRACK_LIMIT).max(0.0);
    let worst = step_ms[1..].iter().copied().fold(0.0, f64::max);
    let last = states[STEPS];
    let upright = (last[1] - pi).abs() < 0.05 && last[0].abs() < 0.1;
    println!(
        "real-time iterations: closed-loop cost {cost:.6}, max violation {max_violation:.2e} m, feedback median {:.3} ms, step median {:.3} ms, worst {worst:.3} ms (first step {:.3} ms), {failed} failed steps",
        median(&feedback_ms[1..]),
        median(&step_ms[1..]),
        step_ms[0]
    );
    println!(
        "augmented Lagrangian: closed-loop cost {:.6}, max violation {al_max_violation:.2e} m, step median {:.3} ms, worst {:.3} ms, {} steps unconverged",
        al_run.cost,
        al_run.median_solve_ms(),
        al_run.worst_solve_ms(),
        al_run.unconverged
    );

    let rows: Vec<Vec<f64>> = (0..STEPS)
        .map(|k| {
            let (r, a) = (states[k], al_run.states[k]);
            vec![
                k as f64 * DT,
                r[0],
                r[1],
                r[2],
                r[3],
                forces[k],
                a[0],
                a[1],
                a[2],
                a[3],
                al_run.controls[k][0],
                feedback_ms[k],
                prepare_ms[k],
            ]
        })
        .collect();
    write_csv(
        &dir.join("closed_loop.csv"),
        &[
            "t",
            "p",
            "theta",
            "v",
            "omega",
            "force",
            "al_p",
            "al_theta",
            "al_v",
            "al_omega",
            "al_force",
            "feedback_ms",
            "prepare_ms",
        ],
        &rows,
    )?;
    let curve = |states: &[SVector<f64, 4>], f: &dyn Fn(&SVector<f64, 4>) -> f64| {
        (0..=STEPS)
            .map(|k| (k as f64 * DT, f(&states[k])))
            .collect::<Vec<_>>()
    };
    let end = STEPS as f64 * DT;
    line_plot(
        &dir.join("closed_loop.png"),
        "cart-pole on a track |p| <= 0.3 m: real-time SQP against the augmented Lagrangian",
        "t (s)",
        "state (m, rad)",
        &[
            Series::new("cart position, SQP-RTI (m)", curve(&states, &|x| x[0])),
            Series::new(
                "tilt theta - pi, SQP-RTI (rad)",
                curve(&states, &|x| x[1] - pi),
            ),
            Series::dashed("cart position, AL (m)", curve(&al_run.states, &|x| x[0])),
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
    result_line(&json!({
        "cost": cost,
        "max_violation": max_violation,
        "feedback_ms": median(&feedback_ms[1..]),
        "solve_ms": median(&step_ms[1..]),
        "worst_solve_ms": worst,
        "first_solve_ms": step_ms[0],
        "qp_iterations": median(&qp_iterations[1..]),
        "failed_steps": failed,
        "al_cost": al_run.cost,
        "al_max_violation": al_max_violation,
        "al_solve_ms": al_run.median_solve_ms(),
        "al_worst_solve_ms": al_run.worst_solve_ms(),
        "al_unconverged": al_run.unconverged,
        "upright": upright,
        "steps": STEPS,
    }));
    Ok(())
}
