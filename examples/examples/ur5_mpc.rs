//! Closed-loop MPC on a robot arm from its URDF: the UR5 (`costate_examples::models::ur5`,
//! 6 joints, 12 states, its torques within the URDF's effort limits) draws a circle of radius
//! 0.1 m with its tool flange `tool0`, one turn every 2 s, for 4 s, and is pushed half-way
//! (a 1 rad/s kick of its shoulder-lift joint at t = 1.5 s, which the controller does not
//! foresee). Every 10 ms (the model's step): iLQR over a 0.25 s horizon, the target per knot
//! (`PerKnot::window`: knot `t` of step `k` reads the circle at `(k + t) dt`), at most 3
//! iterations, warm-started from the previous solution shifted by one knot.
//!
//! iLQR rather than DDP: on robots the second-order term is most of a DDP iteration (78 % of
//! `panda_reach`'s time is its backward passes), and under a 3-iteration cap per step the
//! Gauss-Newton steps already track.
//!
//! Measured (`cargo run --release -p costate-examples --example ur5_mpc`, a shared 2-core
//! machine): tracking error 3.6 mm rms, a steady lag of 2.5-2.9 mm, 13.5 mm at worst just after
//! the push and back to the lag within 0.3 s; all 400 steps converged; solve median 0.54 ms,
//! worst 13 ms (the first, cold step); torques at most 63 % of their limits.
//! `examples/tests/ur5_mpc.rs` pins it (ignored in the default run; CI runs the example in
//! release).
//!
//! Prints a log line per 0.25 s, writes `out/ur5_mpc/closed_loop.csv` (time, the tool's
//! position and its target, the tracking error, the torques and the solve time per step) and
//! `closed_loop.png`, and ends with `RESULT {json}`: `tracking_rms` and `tracking_max`
//! (closed-loop `|p - p*|` over the steps, m), `push_max` (the largest error after the push),
//! `solve_ms` (median per step), `worst_solve_ms`, `converged_steps`, `steps`,
//! `max_torque_ratio` (the largest `|tau_i| / EFFORT_LIMIT_i`).

use std::time::Instant;

use costate::ddp::{Method, Options, Problem};
use costate::model::{Dynamics, PerKnot};
use costate::mpc::Mpc;
use costate::nalgebra::SVector;
use costate_examples::models::ur5::{self, Arrive, EFFORT_LIMIT, Follow, Frame, State, Track, Ur5};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

/// Sampling period = the model's step (s).
const DT: f64 = 0.01;
/// Knots per horizon (0.25 s).
const HORIZON: usize = 25;
/// Closed-loop steps (4 s).
const STEPS: usize = 400;
/// The circle's radius (m) and period (s).
const RADIUS: f64 = 0.1;
const PERIOD: f64 = 2.0;
/// The push: at this step the shoulder-lift joint's speed jumps by `KICK` rad/s.
const PUSH_STEP: usize = 150;
const KICK: f64 = 1.0;

/// The start: a ready posture, at rest.
pub fn start() -> State {
    State {
        q: [0.0, -1.2, 1.4, -1.77, -1.57, 0.0],
        v: [0.0; 6],
    }
}

/// The circle's point at time `t`, in the world's y-z plane through the tool's start, which
/// is its point at `t = 0`.
pub fn circle(t: f64) -> [f64; 3] {
    let tool = Frame::named("tool0").expect("the UR5 has a tool0 frame");
    let p0 = ur5::frame_position(tool, &start());
    let w = std::f64::consts::TAU / PERIOD;
    [
        p0[0],
        p0[1] - RADIUS + RADIUS * (w * t).cos(),
        p0[2] + RADIUS * (w * t).sin(),
    ]
}

/// One closed-loop run.
pub struct Run {
    /// The tool's positions, one per step before its control.
    pub tool: Vec<[f64; 3]>,
    /// `|p_k - p*(k dt)|` per step.
    pub errors: Vec<f64>,
    /// The applied torques.
    pub torques: Vec<SVector<f64, 6>>,
    /// Wall time of each step's solve (ms).
    pub solve_ms: Vec<f64>,
    /// Steps whose solve converged within its cap.
    pub converged: usize,
}

impl Run {
    /// The root mean square of the tracking errors.
    pub fn rms(&self) -> f64 {
        (self.errors.iter().map(|e| e * e).sum::<f64>() / self.errors.len() as f64).sqrt()
    }

    /// The largest tracking error from step `from` on.
    pub fn max_from(&self, from: usize) -> f64 {
        self.errors[from..].iter().copied().fold(0.0, f64::max)
    }
}

/// The closed loop.
pub fn run() -> Result<Run, ExampleError> {
    let model = Ur5::default();
    let tool = Frame::named("tool0").expect("the UR5 has a tool0 frame");
    // one target per knot of every window: the last step's window ends at STEPS + HORIZON
    let tasks: Vec<Track> = (0..=STEPS + HORIZON)
        .map(|k| Track {
            target: circle(k as f64 * DT),
            ..Track::default()
        })
        .collect();
    // the stage and terminal costs of every knot, each holding its knot's target
    let running: Vec<Follow> = tasks.iter().copied().map(Follow::new).collect();
    let terminal: Vec<Arrive> = tasks.iter().copied().map(Arrive::new).collect();
    let limit = SVector::<f64, 6>::from(EFFORT_LIMIT);
    let options = Options {
        max_iterations: 3,
        ..Options::default()
    };
    let first = start();
    let hold = SVector::<f64, 6>::from(ur5::gravity_torque(&first));
    let mut mpc = Mpc::<12, 6>::new(HORIZON, Method::Ilqr, options)
        .with_initial_trajectory(&[first.to_vector(); HORIZON + 1], &[hold; HORIZON])?;
    let mut x = first.to_vector();
    let mut run = Run {
        tool: Vec::with_capacity(STEPS),
        errors: Vec::with_capacity(STEPS),
        torques: Vec::with_capacity(STEPS),
        solve_ms: Vec::with_capacity(STEPS),
        converged: 0,
    };
    for (k, task) in tasks.iter().enumerate().take(STEPS) {
        if k == PUSH_STEP {
            x[7] += KICK;
        }
        let (stages, ends) = (
            PerKnot::window(&running, k, HORIZON)?,
            PerKnot::window(&terminal, k, HORIZON)?,
        );
        let problem = Problem::new(&model, &stages, &ends).with_bounds(-limit, limit);
        let clock = Instant::now();
        let step = mpc.step(&problem, &x)?;
        run.solve_ms.push(clock.elapsed().as_secs_f64() * 1e3);
        run.converged += usize::from(step.solution.converged());
        let p = ur5::frame_position(tool, &State::from_vector(&x));
        let error = (0..3)
            .map(|i| (p[i] - task.target[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        if k % 25 == 0 {
            println!(
                "t = {:4.2} s: tool ({:+.4}, {:+.4}, {:+.4}) m, {:.2} mm from its target, {}, {:.3} ms",
                k as f64 * DT,
                p[0],
                p[1],
                p[2],
                1e3 * error,
                step.solution.status,
                run.solve_ms[k]
            );
        }
        run.tool.push(p);
        run.errors.push(error);
        run.torques.push(step.control);
        x = model.step(&x, &step.control);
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
        "UR5 MPC: tool0 on a {RADIUS} m circle every {PERIOD} s, horizon {HORIZON} knots with the target per knot, iLQR, at most 3 iterations per step, a {KICK} rad/s kick at t = {:.2} s",
        PUSH_STEP as f64 * DT
    );
    let r = run()?;
    let (median, worst) = median_and_worst(&r.solve_ms);
    let max_torque_ratio = r
        .torques
        .iter()
        .flat_map(|u| (0..6).map(move |i| u[i].abs() / EFFORT_LIMIT[i]))
        .fold(0.0, f64::max);
    println!(
        "tracking error: rms {:.2} mm, max {:.2} mm ({:.2} mm after the push); {} of {STEPS} steps converged; solve median {median:.3} ms, worst {worst:.3} ms; torques at most {:.0} % of their limits",
        1e3 * r.rms(),
        1e3 * r.max_from(0),
        1e3 * r.max_from(PUSH_STEP),
        r.converged,
        100.0 * max_torque_ratio
    );

    let dir = out_dir("ur5_mpc")?;
    let rows: Vec<Vec<f64>> = (0..STEPS)
        .map(|k| {
            let t = k as f64 * DT;
            let mut row = vec![t];
            row.extend(r.tool[k]);
            row.extend(circle(t));
            row.push(r.errors[k]);
            row.extend(r.torques[k].iter());
            row.push(r.solve_ms[k]);
            row
        })
        .collect();
    let header = [
        "t", "x", "y", "z", "x_ref", "y_ref", "z_ref", "error", "tau1", "tau2", "tau3", "tau4",
        "tau5", "tau6", "solve_ms",
    ];
    write_csv(&dir.join("closed_loop.csv"), &header, &rows)?;
    let curve = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..STEPS).map(|k| (k as f64 * DT, f(k))).collect()
    };
    line_plot(
        &dir.join("closed_loop.png"),
        "UR5 MPC: the tool on a circle, pushed at t = 1.5 s",
        "t (s)",
        "m",
        &[
            Series::new("tool y (m)", curve(&|k| r.tool[k][1])),
            Series::new("tool z (m)", curve(&|k| r.tool[k][2])),
            Series::reference("target y (m)", curve(&|k| circle(k as f64 * DT)[1])),
            Series::reference("target z (m)", curve(&|k| circle(k as f64 * DT)[2])),
            Series::dashed("error x 10 (m)", curve(&|k| 10.0 * r.errors[k])),
        ],
    )?;
    result_line(&json!({
        "tracking_rms": r.rms(),
        "tracking_max": r.max_from(0),
        "push_max": r.max_from(PUSH_STEP),
        "solve_ms": median,
        "worst_solve_ms": worst,
        "converged_steps": r.converged,
        "steps": STEPS,
        "max_torque_ratio": max_torque_ratio,
    }));
    Ok(())
}
