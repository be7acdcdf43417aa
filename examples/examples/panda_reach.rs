//! The Franka Emika Panda (7 DoF, `costate_examples::models::panda`, declared from its URDF:
//! the macro builds its rigid-body dynamics, CRBA + `L D L'`, and their exact derivatives)
//! brought by DDP from rest in its ready pose to an end-effector pose (`panda_hand_tcp` at
//! `(0.45, -0.3, 0.35)` m, pointing down, turned 90 degrees about the vertical) at rest in 1 s
//! (100 semi-implicit Euler steps of 10 ms), every torque within the URDF's effort limits
//! (87 N m, 12 N m on the wrist), enforced in the backward pass as a box-constrained QP.
//!
//! Prints the iteration log and where the solve's time went, writes `out/panda_reach/ddp.csv`
//! (14 states, 7 torques), `out/panda_reach/tool.png` (the tool's position error and
//! orientation angle from the target over time) and `out/panda_reach/torques.png`, and ends
//! with `RESULT {json}`: `cost`, `iterations`, `converged`, `final_state`, `solve_ms` (of that one
//! solve, log on), `position_error` (m) and `orientation_error` (rad, the angle from the
//! target) at the end, `max_speed` at the end (rad/s), `clamped` (knot-joint pairs at a torque
//! limit) and `max_torque_ratio` (the largest `|tau| / limit`).

use costate::ddp::{Method, Options, Problem, Solver, WarmStart};
use costate::nalgebra::SVector;
use costate_examples::models::panda::{self, EFFORT_LIMIT, Frame, Reach, State};
use costate_examples::ocp::{print_log, profile_line, solve_result, write_trajectory};
use costate_examples::problems::{PANDA_HORIZON, panda_reach};
use costate_examples::{ExampleError, Series, line_plot, out_dir, pose_error_plot, result_line};

/// The tool's distance from the target position (m) and angle from the target orientation
/// (rad: `atan2(|e|, cos theta)` of the error `sin(theta) a` and the distance `1 - cos theta`).
fn pose_error(x: &State, reach: &Reach) -> (f64, f64) {
    let tool = Frame::named("panda_hand_tcp").expect("the Panda's tool frame");
    let p = panda::frame_position(tool, x);
    let position = (0..3)
        .map(|i| (p[i] - reach.position[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let e = panda::orientation_error(tool, x, reach.rotation);
    let sine = e.iter().map(|c| c * c).sum::<f64>().sqrt();
    let cosine = 1.0 - panda::orientation_distance(tool, x, reach.rotation);
    (position, sine.atan2(cosine))
}

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("panda_reach")?;
    let reach = Reach::default();
    // the model, its costs, the start (at rest in the ready pose) and the gravity torques
    // that hold it there as the first guess
    let arm = panda_reach();
    let limit = SVector::<f64, 7>::from(EFFORT_LIMIT);
    let problem = Problem::new(&arm.model, &arm.running, &arm.terminal).with_bounds(-limit, limit);
    let mut solver = Solver::<14, 7>::new(PANDA_HORIZON);
    let options = Options {
        log: true,
        max_iterations: 200,
        ..Options::default()
    };
    // one solve, timed with its log on (the log is a line per iteration): a 7-DoF solve takes
    // seconds in CI's test profile, so it is not repeated for a median
    let start = std::time::Instant::now();
    let warm = WarmStart::Controls(&arm.guess);
    let solution = solver.solve(Method::Ddp, &problem, &arm.x0, warm, &options)?;
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    print_log(
        "Panda, ready pose to a tool pose, DDP under torque limits:",
        solver.log(),
    );
    println!(
        "{:?} after {} iterations, cost {:.10}",
        solution.status, solution.iterations, solution.cost
    );
    let (states, controls) = (solver.states().to_vec(), solver.controls().to_vec());
    write_trajectory::<panda::Panda, 14, 7>(&dir.join("ddp.csv"), panda::DT, &states, &controls)?;
    println!("{}", profile_line(solver.profile()));

    let last = State::from_vector(&states[PANDA_HORIZON]);
    let (position_error, orientation_error) = pose_error(&last, &reach);
    let max_speed = last.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let max_torque_ratio = controls
        .iter()
        .flat_map(|u: &SVector<f64, 7>| (0..7).map(move |i| u[i].abs() / EFFORT_LIMIT[i]))
        .fold(0.0, f64::max);
    println!(
        "tool {position_error:.2e} m and {orientation_error:.2e} rad from the target, joints at most {max_speed:.2e} rad/s, torques at most {:.0}% of their limits",
        100.0 * max_torque_ratio
    );

    let mut result = solve_result(&solution, &states[PANDA_HORIZON], solve_ms);
    result.insert("position_error".into(), position_error.into());
    result.insert("orientation_error".into(), orientation_error.into());
    result.insert("max_speed".into(), max_speed.into());
    result.insert("clamped".into(), solution.clamped.into());
    result.insert("max_torque_ratio".into(), max_torque_ratio.into());

    pose_error_plot(
        &dir.join("tool.png"),
        "Panda reach (DDP): the tool's distance and angle from the target pose",
        panda::DT,
        states
            .iter()
            .map(|x| pose_error(&State::from_vector(x), &reach)),
    )?;
    let torques: Vec<Series> = (0..7)
        .map(|j| {
            let points = controls
                .iter()
                .enumerate()
                .map(|(k, u)| (k as f64 * panda::DT, u[j] / EFFORT_LIMIT[j]));
            Series::new(panda::JOINTS[j], points.collect())
        })
        .collect();
    line_plot(
        &dir.join("torques.png"),
        "Panda reach (DDP): torques relative to their effort limits",
        "t (s)",
        "tau / limit",
        &torques,
    )?;
    result_line(&serde_json::Value::Object(result));
    Ok(())
}
