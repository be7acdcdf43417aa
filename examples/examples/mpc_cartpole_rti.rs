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
//! The track is written twice: soft (`Problem::with_soft_state_bounds`, an exact l1 price
//! of 1e3 per metre beyond it and a quadratic one of 1e4, above the hard track's
//! multipliers), the form to use in MPC, where a disturbance can put the measured state where
//! the next knots' bounds cannot be met; and hard, for comparison.
//!
//! Measured here (test profile, one run; `cargo run --profile test -p costate-examples
//! --example mpc_cartpole_rti`): all three end upright and overrun the track by a fraction of
//! a millimetre (0.26 mm by real-time iterations, soft or hard, 0.37 mm by the augmented
//! Lagrangian), but the real-time controller's closed-loop cost is 27.92 against 20.83, and
//! its step 0.36 ms (median, hard track; 0.33 ms of it the feedback; 0.61 ms soft) against
//! 0.12 ms (worst 5.9 ms against 1.3 ms). The soft and the hard track give the same closed
//! loop (cost 27.915857 both, to 3e-10): no QP on this run was infeasible (the measured state
//! is knot 0, whose bound the QP does not impose, and each overrun was recoverable by knot 1),
//! so session 12's reading of the gap (the infeasible QP's relaxation) was wrong, and the Gauss-Newton Hessian gives
//! 27.916 too. What differs is visible in `closed_loop.png` after the push at 5 s: the augmented
//! Lagrangian's converged solves ride the track limit for 0.8 s, the one QP a step of the
//! real-time controller leaves it at once. Without the track the two are alike (11.0854 by
//! real-time iterations against 11.0853 by a full SQP solve every step).
//!
//! Prints a log line per 0.5 s, writes `out/mpc_cartpole_rti/closed_loop.csv` (the three
//! plants' states and forces, the real-time step's feedback and preparation times) and
//! `closed_loop.png`, and ends with `RESULT {json}`: for the real-time controller `cost` (the
//! closed-loop cost: the stage cost of every applied step and the terminal cost of the last
//! state) on the soft track, `max_violation` (the largest `|p| - 0.3` at the plant's states, m),
//! `feedback_ms` (median: the latency from measurement to control), `solve_ms` (median
//! feedback plus preparation), `worst_solve_ms` (the worst over the one-iteration steps),
//! `first_solve_ms`, `qp_iterations` (median per step), `failed_steps` (steps whose QP or
//! model failed); the same for the augmented Lagrangian as `al_cost`, `al_max_violation`,
//! `al_solve_ms`, `al_worst_solve_ms`, `al_unconverged`; for the hard track `hard_cost`,
//! `hard_max_violation`, `hard_failed_steps`, `hard_upright`; `upright`, `steps`.

use std::time::Instant;

use costate::ddp::{Method, MultiplierStart};
use costate::model::{StageCost, TerminalCost};
use costate::mpc::ConstrainedMpc;
use costate::nalgebra::{SVector, vector};
use costate::qp::Penalty;
use costate::sqp::{Hessian, Options, Problem, RealTimeSqp, Status};
use costate_examples::models::cartpole::{self, Cartpole, DT};
use costate_examples::problems::{
    CartTrack, CartpoleMpc, MPC_HORIZON, MPC_STEPS, TRACK_LIMIT, cartpole_mpc_track_options,
};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

/// The soft track's price per metre beyond it, and its quadratic weight: above the hard
/// track's multipliers (so the soft controller keeps the track wherever the hard one can),
/// and a quadratic term that makes a forced overrun smooth.
const TRACK_L1: f64 = 1e3;
const TRACK_L2: f64 = 1e4;

/// Closed-loop steps (8 s).
const STEPS: usize = MPC_STEPS;

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One real-time closed loop on the scenario's plant: the states, forces, step times and QP
/// iterations, the steps that failed, and the closed-loop cost.
struct Run {
    states: Vec<SVector<f64, 4>>,
    forces: Vec<f64>,
    feedback_ms: Vec<f64>,
    prepare_ms: Vec<f64>,
    qp_iterations: Vec<f64>,
    failed: usize,
    cost: f64,
}

impl Run {
    /// Feedback plus preparation time per step.
    fn step_ms(&self) -> Vec<f64> {
        self.feedback_ms
            .iter()
            .zip(&self.prepare_ms)
            .map(|(f, p)| f + p)
            .collect()
    }
}

fn run(
    scenario: &CartpoleMpc,
    problem: &Problem<'_, Cartpole, cartpole::Running, cartpole::Terminal, 4, 1>,
    log: bool,
) -> Result<Run, ExampleError> {
    let pi = std::f64::consts::PI;
    let mut rti = RealTimeSqp::<4, 1, 0>::new(MPC_HORIZON, Hessian::Exact, Options::default());
    rti.set_initial_trajectory(&scenario.upright, &scenario.zero_force)?;
    let mut x = scenario.x0;
    let mut r = Run {
        states: vec![x],
        forces: Vec::with_capacity(STEPS),
        feedback_ms: Vec::new(),
        prepare_ms: Vec::new(),
        qp_iterations: Vec::new(),
        failed: 0,
        cost: 0.0,
    };
    if log {
        println!("   t (s)      p (m)  theta-pi    force (N)  feedback ms  qp its  status");
    }
    for k in 0..STEPS {
        let start = Instant::now();
        let step = rti.feedback(problem, &x)?;
        r.feedback_ms.push(start.elapsed().as_secs_f64() * 1e3);
        // a real-time loop applies `step.control` now, and prepares while the plant moves
        let start = Instant::now();
        rti.prepare(problem);
        r.prepare_ms.push(start.elapsed().as_secs_f64() * 1e3);
        let s = step.solution;
        r.qp_iterations.push(s.qp_iterations as f64);
        if !matches!(s.status, Status::Converged | Status::IterationLimit) {
            r.failed += 1;
        }
        if log && k % 10 == 0 {
            println!(
                "{:8.2} {:10.4} {:9.4} {:12.4} {:12.3} {:7} {:?}",
                k as f64 * DT,
                x[0],
                x[1] - pi,
                step.control[0],
                r.feedback_ms[k],
                s.qp_iterations,
                s.status
            );
        }
        r.cost += scenario.running.value(0, &x, &step.control);
        x = scenario.plant_step(&x, &step.control, k);
        r.forces.push(step.control[0]);
        r.states.push(x);
    }
    r.cost += scenario.terminal.value(&x);
    Ok(r)
}

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("mpc_cartpole_rti")?;
    let pi = std::f64::consts::PI;
    // `mpc_cartpole`'s scenario: model, plant and pushes, costs, start, first guess
    let scenario = CartpoleMpc::default();

    // the track as a bound on the cart position, soft (the recommended form) and hard; no
    // force limit, as for the AL controller
    let inf = f64::INFINITY;
    let (lower, upper) = (
        vector![-TRACK_LIMIT, -inf, -inf, -inf],
        vector![TRACK_LIMIT, inf, inf, inf],
    );
    let penalty = Penalty {
        l1: vector![TRACK_L1, inf, inf, inf],
        l2: vector![TRACK_L2, 0.0, 0.0, 0.0],
    };
    let problem = || Problem::new(&scenario.model, &scenario.running, &scenario.terminal);
    let soft = run(
        &scenario,
        &problem().with_soft_state_bounds(lower, upper, penalty),
        true,
    )?;
    let hard = run(&scenario, &problem().with_state_bounds(lower, upper), false)?;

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
    let violation = |states: &[SVector<f64, 4>]| (farthest(states) - TRACK_LIMIT).max(0.0);
    let (max_violation, hard_max_violation) = (violation(&soft.states), violation(&hard.states));
    let al_max_violation = violation(&al_run.states);
    let step_ms = soft.step_ms();
    let worst = step_ms[1..].iter().copied().fold(0.0, f64::max);
    let upright = |states: &[SVector<f64, 4>]| {
        let last = states[STEPS];
        (last[1] - pi).abs() < 0.05 && last[0].abs() < 0.1
    };
    for (name, r) in [("soft track", &soft), ("hard track", &hard)] {
        let step_ms = r.step_ms();
        println!(
            "real-time iterations, {name}: closed-loop cost {:.6}, max violation {:.2e} m, feedback median {:.3} ms, step median {:.3} ms, worst {:.3} ms (first step {:.3} ms), {} failed steps",
            r.cost,
            violation(&r.states),
            median(&r.feedback_ms[1..]),
            median(&step_ms[1..]),
            step_ms[1..].iter().copied().fold(0.0, f64::max),
            step_ms[0],
            r.failed
        );
    }
    println!(
        "augmented Lagrangian: closed-loop cost {:.6}, max violation {al_max_violation:.2e} m, step median {:.3} ms, worst {:.3} ms, {} steps unconverged",
        al_run.cost,
        al_run.median_solve_ms(),
        al_run.worst_solve_ms(),
        al_run.unconverged
    );

    let rows: Vec<Vec<f64>> = (0..STEPS)
        .map(|k| {
            let (r, h, a) = (soft.states[k], hard.states[k], al_run.states[k]);
            vec![
                k as f64 * DT,
                r[0],
                r[1],
                r[2],
                r[3],
                soft.forces[k],
                h[0],
                hard.forces[k],
                a[0],
                a[1],
                a[2],
                a[3],
                al_run.controls[k][0],
                soft.feedback_ms[k],
                soft.prepare_ms[k],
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
            "hard_p",
            "hard_force",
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
            Series::new(
                "cart position, SQP-RTI soft track (m)",
                curve(&soft.states, &|x| x[0]),
            ),
            Series::new(
                "tilt theta - pi, SQP-RTI soft track (rad)",
                curve(&soft.states, &|x| x[1] - pi),
            ),
            Series::dashed(
                "cart position, SQP-RTI hard track (m)",
                curve(&hard.states, &|x| x[0]),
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
        "cost": soft.cost,
        "max_violation": max_violation,
        "feedback_ms": median(&soft.feedback_ms[1..]),
        "solve_ms": median(&step_ms[1..]),
        "worst_solve_ms": worst,
        "first_solve_ms": step_ms[0],
        "qp_iterations": median(&soft.qp_iterations[1..]),
        "failed_steps": soft.failed,
        "hard_cost": hard.cost,
        "hard_max_violation": hard_max_violation,
        "hard_failed_steps": hard.failed,
        "hard_upright": upright(&hard.states),
        "al_cost": al_run.cost,
        "al_max_violation": al_max_violation,
        "al_solve_ms": al_run.median_solve_ms(),
        "al_worst_solve_ms": al_run.worst_solve_ms(),
        "al_unconverged": al_run.unconverged,
        "upright": upright(&soft.states),
        "steps": STEPS,
    }));
    Ok(())
}
