//! Crocoddyl's own arm benchmark (`benchmark/factory/arm.hpp` of Crocoddyl's repository) solved
//! by our FDDP: the left arm of TALOS (talos_left_arm of example-robot-data 6.0.0, 7 DoF,
//! `costate_examples::models::talos_arm`, declared from its URDF) brings the frame
//! `gripper_left_joint` to the placement `SE3(identity, (0, 0, 0.4))` in 1 s (100 semi-implicit
//! Euler steps of 10 ms, Crocoddyl's `IntegratedActionModelEuler`) from rest in the SRDF's
//! `half_sitting`, under the benchmark's costs: per knot `dt (0.5 |log6(M*^-1 M)|^2 + 0.1 0.5
//! |x|^2 + 0.1 0.5 |tau|^2)`, at the end `1000 0.5 |log6(M*^-1 M)|^2`.
//!
//! FDDP is our first-order method ([`Method::Ilqr`], Crocoddyl's FDDP builds `Q` without the
//! dynamics' second derivatives) from the benchmark's multiple-shooting start: every state
//! `x0` and the quasi-static controls (the gravity torques at `x0`), under Crocoddyl's
//! stopping rule and starting regularisation (`costate_examples::crocoddyl::crocoddyl_solver`:
//! the problem has several local optima, and with our default settings FDDP reaches another).
//!
//! Needs the cargo feature `talos` and the URDF, which may not be committed (CC BY-NC-ND 3.0):
//!
//! ```text
//! ~/.cache/costate-peers/venv-crocoddyl/bin/python peers/talos_arm_urdf.py
//! cargo run --release -p costate-examples --features talos --example talos_arm [-- --repeat N]
//! ```
//!
//! Prints the iteration log and where the solve's time went, writes `out/talos_arm/fddp.csv`
//! (14 states, 7 torques) and `out/talos_arm/gripper.png` (the gripper's distance and angle
//! from the target over time), and ends with `RESULT {json}`: `cost`, `iterations` (ours: the
//! steps taken), `crocoddyl_iterations` (the same solve in Crocoddyl's count, one more: see
//! `costate_examples::crocoddyl`), `converged`, `final_state`, `solve_ms` (of the logged solve),
//! `position_error` (m) and `orientation_error` (rad) of the gripper at the end, and with
//! `--repeat N` the median `median_solve_ms` and `per_iter_us` (median solve over Crocoddyl's
//! count) of N more solves without the log, and `repeats_agree` (each repeated the first's
//! cost and iterations exactly).

use costate::ddp::{Method, Options, Problem, Solver, WarmStart};
use costate_examples::crocoddyl::{crocoddyl_count, crocoddyl_solver};
use costate_examples::models::talos_arm::{self, Benchmark, Frame, State};
use costate_examples::ocp::{print_log, profile_line, solve_result, write_trajectory};
use costate_examples::problems::{TALOS_HORIZON, talos_arm as benchmark};
use costate_examples::{ExampleError, out_dir, pose_error_plot, result_line};

/// The gripper's distance from the target position (m) and angle from the target orientation
/// (rad: the norm of the log's angular part).
fn pose_error(x: &State, task: &Benchmark) -> (f64, f64) {
    let gripper = Frame::named("gripper_left_joint").expect("the benchmark's frame");
    let p = talos_arm::frame_position(gripper, x);
    let position = (0..3)
        .map(|i| (p[i] - task.position[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let e = talos_arm::placement_error(gripper, x, task.rotation, task.position);
    let angle = e[3..].iter().map(|c| c * c).sum::<f64>().sqrt();
    (position, angle)
}

/// `--repeat N` (0 without it).
fn repeats() -> Result<usize, ExampleError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let bad = |what: String| ExampleError::Input {
        line: 0,
        reason: format!("command line: {what} (usage: talos_arm [--repeat N])"),
    };
    match args.as_slice() {
        [] => Ok(0),
        [flag, n] if flag == "--repeat" => n
            .parse()
            .map_err(|_| bad(format!("--repeat takes a count, not `{n}`"))),
        _ => Err(bad(format!("unknown arguments {args:?}"))),
    }
}

fn main() -> Result<(), ExampleError> {
    let repeat = repeats()?;
    let dir = out_dir("talos_arm")?;
    let task = Benchmark::default();
    let arm = benchmark();
    let problem = Problem::new(&arm.model, &arm.running, &arm.terminal);
    let mut solver = Solver::<14, 7>::new(TALOS_HORIZON);
    let options = Options {
        log: true,
        ..crocoddyl_solver(200, Some(0.1))
    };
    // Crocoddyl's start: xs = [x0] * (T + 1), us = the quasi-static controls
    let states = vec![arm.x0; TALOS_HORIZON + 1];
    let warm = || WarmStart::Trajectory {
        states: &states,
        controls: &arm.guess,
    };
    let start = std::time::Instant::now();
    let solution = solver.solve(Method::Ilqr, &problem, &arm.x0, warm(), &options)?;
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    print_log(
        "TALOS left arm, Crocoddyl's arm benchmark, FDDP (first order):",
        solver.log(),
    );
    println!(
        "{:?} after {} iterations ({} in Crocoddyl's count), cost {:.12}",
        solution.status,
        solution.iterations,
        crocoddyl_count(&solution),
        solution.cost
    );
    let (xs, us) = (solver.states().to_vec(), solver.controls().to_vec());
    write_trajectory::<talos_arm::TalosArm, 14, 7>(&dir.join("fddp.csv"), talos_arm::DT, &xs, &us)?;
    println!("{}", profile_line(solver.profile()));

    let last = State::from_vector(&xs[TALOS_HORIZON]);
    let (position_error, orientation_error) = pose_error(&last, &task);
    println!(
        "gripper {position_error:.3e} m and {orientation_error:.3e} rad from the target placement"
    );
    let mut result = solve_result(&solution, &xs[TALOS_HORIZON], solve_ms);
    result.insert(
        "crocoddyl_iterations".into(),
        crocoddyl_count(&solution).into(),
    );
    result.insert("position_error".into(), position_error.into());
    result.insert("orientation_error".into(), orientation_error.into());

    if repeat > 0 {
        let quiet = Options {
            log: false,
            ..options
        };
        let (mut times, mut agree) = (Vec::with_capacity(repeat), true);
        for _ in 0..repeat {
            let start = std::time::Instant::now();
            let again = solver.solve(Method::Ilqr, &problem, &arm.x0, warm(), &quiet)?;
            times.push(start.elapsed().as_secs_f64() * 1e3);
            agree &= again.cost == solution.cost && again.iterations == solution.iterations;
        }
        times.sort_by(f64::total_cmp);
        let median = times[repeat / 2];
        println!(
            "{repeat} solves without the log: median {median:.3} ms, {:.1} us per iteration (Crocoddyl's count)",
            1e3 * median / crocoddyl_count(&solution) as f64
        );
        result.insert("median_solve_ms".into(), median.into());
        result.insert("repeats_agree".into(), agree.into());
        result.insert(
            "per_iter_us".into(),
            (1e3 * median / crocoddyl_count(&solution) as f64).into(),
        );
    }

    pose_error_plot(
        &dir.join("gripper.png"),
        "TALOS arm (FDDP): the gripper's distance and angle from the target placement",
        talos_arm::DT,
        xs.iter().map(|x| pose_error(&State::from_vector(x), &task)),
    )?;
    result_line(&serde_json::Value::Object(result));
    Ok(())
}
