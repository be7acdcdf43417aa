//! Closed-loop MPC tracking a moving reference inside the horizon: the cart-pole (the DSL
//! model of `costate_examples::models::cartpole`, plant pole 20 % heavier) keeps its pole
//! upright while the cart follows `p_ref(t) = 0.3 sin(2 pi t / 4)` m for 8 s. The reference is
//! one `cartpole::Task` per knot (its `target` the reference state at that knot), as the
//! model's stage cost `Running` and terminal cost `Terminal` of each, and step `k` of the loop
//! solves over `PerKnot::window(&running, k, HORIZON)` (and the same window of the terminal
//! costs, whose last entry the horizon's end reads): knot `t` of its horizon
//! reads the reference at time `(k + t) dt`, so the controller sees the reference's next 2 s
//! and the window moves with the horizon. Every 0.05 s: DDP, at most 5 iterations,
//! warm-started from the previous solution shifted by one knot.
//!
//! For comparison the same loop runs without the preview: every knot of step `k`'s horizon
//! reads the reference at `k` only (what a single cost value for all knots gives). It lags
//! the moving reference. Measured here (`cargo run --profile test -p costate-examples
//! --example mpc_tracking`): tracking error 0.0075 m rms (0.023 m at worst) with the
//! reference per knot, 0.21 m rms with the current reference only; every step converged,
//! solve median 0.10 ms, worst 8.2 ms (the first, cold step). `examples/tests/mpc_tracking.rs`
//! pins the comparison.
//!
//! Prints a log line per 0.5 s, writes `out/mpc_tracking/closed_loop.csv` (time, the plant's
//! states, the reference, the force, the tracking error and the solve time per step) and
//! `closed_loop.png`, and ends with `RESULT {json}`: `tracking_rms` and `tracking_max`
//! (closed-loop `|p - p_ref|` over the steps, m), `no_preview_tracking_rms`, `solve_ms`
//! (median per step), `worst_solve_ms`, `converged` (every step's solve converged),
//! `max_tilt` (rad), `steps`.

use std::time::Instant;

use costate::ddp::{Method, Options, Problem};
use costate::model::{Dynamics, PerKnot};
use costate::mpc::Mpc;
use costate::nalgebra::SVector;
use costate_examples::models::cartpole::{Cartpole, DT, Running, Task, Terminal};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

/// Knots per horizon (2 s).
const HORIZON: usize = 40;
/// Closed-loop steps (8 s).
const STEPS: usize = 160;
/// The reference's amplitude (m) and period (s).
const AMPLITUDE: f64 = 0.3;
const PERIOD: f64 = 4.0;

/// The reference state at time `t`: the cart on the sine, its velocity the sine's rate, the
/// pole upright at rest.
fn reference(t: f64) -> [f64; 4] {
    let w = std::f64::consts::TAU / PERIOD;
    let pi = std::f64::consts::PI;
    [
        AMPLITUDE * (w * t).sin(),
        pi,
        AMPLITUDE * w * (w * t).cos(),
        0.0,
    ]
}

/// The task at one knot: tracking `target`.
fn task(target: [f64; 4]) -> Task {
    Task {
        target,
        q: [20.0, 10.0, 0.5, 0.1],
        qf: [50.0, 100.0, 5.0, 1.0],
        r: 0.01,
    }
}

/// One closed-loop run.
pub struct Run {
    /// The plant's states, `STEPS + 1`.
    pub states: Vec<SVector<f64, 4>>,
    /// The applied forces.
    pub forces: Vec<f64>,
    /// `|p_k - p_ref(k dt)|` per step.
    pub errors: Vec<f64>,
    /// Wall time of each step's solve (ms).
    pub solve_ms: Vec<f64>,
    /// Whether every step's solve converged.
    pub converged: bool,
}

impl Run {
    /// The root mean square of the tracking errors.
    pub fn rms(&self) -> f64 {
        (self.errors.iter().map(|e| e * e).sum::<f64>() / self.errors.len() as f64).sqrt()
    }
}

/// The closed loop: with `preview`, knot `t` of step `k` tracks the reference at `(k + t) dt`;
/// without, every knot tracks the reference at `k dt`.
pub fn run(preview: bool) -> Result<Run, ExampleError> {
    let model = Cartpole::default();
    let plant = Cartpole {
        mp: 1.2 * model.mp,
        ..model
    };
    // one entry per knot of every window: the last step's window ends at STEPS + HORIZON
    let tasks: Vec<Task> = (0..=STEPS + HORIZON)
        .map(|k| task(reference(k as f64 * DT)))
        .collect();
    let running: Vec<Running> = tasks.iter().copied().map(Running::new).collect();
    let terminal: Vec<Terminal> = tasks.iter().copied().map(Terminal::new).collect();
    let options = Options {
        max_iterations: 5,
        ..Options::default()
    };
    let first = SVector::<f64, 4>::from(reference(0.0));
    let mut mpc = Mpc::<4, 1>::new(HORIZON, Method::Ddp, options)
        .with_initial_trajectory(&[first; HORIZON + 1], &[SVector::zeros(); HORIZON])?;
    let mut x = first;
    let mut run = Run {
        states: vec![x],
        forces: Vec::new(),
        errors: Vec::new(),
        solve_ms: Vec::new(),
        converged: true,
    };
    for k in 0..STEPS {
        let (still_running, still_terminal);
        let (stage, end) = if preview {
            (
                PerKnot::window(&running, k, HORIZON)?,
                PerKnot::window(&terminal, k, HORIZON)?,
            )
        } else {
            still_running = vec![running[k]; HORIZON + 1];
            still_terminal = vec![terminal[k]; HORIZON + 1];
            (
                PerKnot::new(&still_running)?,
                PerKnot::new(&still_terminal)?,
            )
        };
        let problem = Problem::new(&model, &stage, &end);
        let start = Instant::now();
        let step = mpc.step(&problem, &x)?;
        run.solve_ms.push(start.elapsed().as_secs_f64() * 1e3);
        run.converged &= step.solution.converged();
        run.errors.push((x[0] - tasks[k].target[0]).abs());
        if preview && k % 10 == 0 {
            println!(
                "t = {:4.2} s: p = {:+.4} m, p_ref = {:+.4} m, tilt {:+.4} rad, force {:+.3} N, {} iterations, {:.3} ms",
                k as f64 * DT,
                x[0],
                tasks[k].target[0],
                x[1] - std::f64::consts::PI,
                step.control[0],
                step.solution.iterations,
                run.solve_ms[k]
            );
        }
        run.forces.push(step.control[0]);
        x = plant.step(&x, &step.control);
        run.states.push(x);
    }
    Ok(run)
}

/// The median and the largest of `v`.
fn median_and_worst(v: &[f64]) -> (f64, f64) {
    let mut sorted = v.to_vec();
    sorted.sort_by(f64::total_cmp);
    (sorted[sorted.len() / 2], sorted[sorted.len() - 1])
}

fn main() -> Result<(), ExampleError> {
    println!(
        "cart-pole MPC tracking p_ref(t) = {AMPLITUDE} sin(2 pi t / {PERIOD}), horizon {HORIZON} knots with the reference per knot, DDP, at most 5 iterations per step"
    );
    let with = run(true)?;
    let without = run(false)?;
    let (median, worst) = median_and_worst(&with.solve_ms);
    let max = with.errors.iter().copied().fold(0.0, f64::max);
    let pi = std::f64::consts::PI;
    let max_tilt = with.states[1..]
        .iter()
        .map(|x| (x[1] - pi).abs())
        .fold(0.0, f64::max);
    println!(
        "tracking error: rms {:.4} m, max {max:.4} m with the reference per knot; rms {:.4} m with the current reference at every knot; solve median {median:.3} ms, worst {worst:.3} ms",
        with.rms(),
        without.rms()
    );

    let dir = out_dir("mpc_tracking")?;
    let rows: Vec<Vec<f64>> = (0..STEPS)
        .map(|k| {
            let x = with.states[k];
            let mut row = vec![k as f64 * DT];
            row.extend(x.iter());
            row.extend([
                reference(k as f64 * DT)[0],
                with.forces[k],
                with.errors[k],
                with.solve_ms[k],
            ]);
            row
        })
        .collect();
    let header = [
        "t", "p", "theta", "v", "omega", "p_ref", "force", "error", "solve_ms",
    ];
    write_csv(&dir.join("closed_loop.csv"), &header, &rows)?;
    let curve = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..STEPS).map(|k| (k as f64 * DT, f(k))).collect()
    };
    line_plot(
        &dir.join("closed_loop.png"),
        "cart-pole MPC tracking a moving cart reference (plant pole 20 % heavier)",
        "t (s)",
        "m, rad",
        &[
            Series::new(
                "cart p, reference per knot (m)",
                curve(&|k| with.states[k][0]),
            ),
            Series::dashed(
                "cart p, current reference only (m)",
                curve(&|k| without.states[k][0]),
            ),
            Series::new("tilt theta - pi (rad)", curve(&|k| with.states[k][1] - pi)),
            Series::reference("p_ref (m)", curve(&|k| reference(k as f64 * DT)[0])),
        ],
    )?;
    result_line(&json!({
        "tracking_rms": with.rms(),
        "tracking_max": max,
        "no_preview_tracking_rms": without.rms(),
        "solve_ms": median,
        "worst_solve_ms": worst,
        "converged": with.converged,
        "max_tilt": max_tilt,
        "steps": STEPS,
    }));
    Ok(())
}
