//! The 2-link arm of the Crocoddyl peer swung from horizontal (at rest) to upright (at rest)
//! in 1 s: closed-form `M`, `C`, `g`, semi-implicit Euler with dt = 0.01 as Crocoddyl's
//! `IntegratedActionModelEuler`, T = 100, `two_link.py`'s weights, by DDP and by iLQR from
//! the gravity-compensating torque.
//!
//! Crocoddyl 3.2.1 (Pinocchio's ABA) reaches cost 1.5190678093703933 in 8 iterations; ours
//! is printed beside it (iterations in its count, see `costate_examples::crocoddyl`).
//! Writes the DDP trajectory to `out/arm2/traj.csv` and the joint angles and torques over time
//! to `out/arm2/angles.png` and `out/arm2/torques.png`, with Crocoddyl's optimum (committed
//! fixture) dashed over them.
//!
//! `RESULT` has the common keys for DDP, `ilqr` for iLQR, and the tip position at the end.

use std::time::Instant;

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate_examples::crocoddyl::{
    arm2_problem, crocoddyl_count, crocoddyl_stopping, reference_trajectory,
};
use costate_examples::models::arm2;
use costate_examples::ocp::{Method, print_log, solve_result, write_trajectory};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::{Value, json};

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("arm2")?;
    // Crocoddyl's stopping rule, so that both stop at the same backward pass
    let options = Options {
        log: true,
        ..crocoddyl_stopping()
    };
    let reference = arm2_problem::REFERENCE;
    // the model, its costs, the start (horizontal at rest) and the torques that hold it
    // there as the first guess
    let arm = arm2_problem::definition();
    let problem = Problem::new(&arm.model, &arm.running, &arm.terminal);
    let mut solver = Solver::<4, 2>::new(arm2_problem::HORIZON);
    let mut out = serde_json::Map::new();
    for method in Method::BOTH {
        let start = Instant::now();
        let warm = WarmStart::Controls(&arm.guess);
        let solution = solver.solve(method, &problem, &arm.x0, warm, &options)?;
        let solve_ms = start.elapsed().as_secs_f64() * 1e3;
        print_log(
            &format!("{} on the 2-link arm swing, T = 100", method.name()),
            solver.log(),
        );
        let x_t = solver.states()[arm2_problem::HORIZON];
        let (q1, q2) = (x_t[0], x_t[1]);
        let tip = [q1.cos() + (q1 + q2).cos(), q1.sin() + (q1 + q2).sin()];
        println!(
            "  {:?}: cost {:.15} in {} steps ({} in Crocoddyl's count); tip at ({:.7}, {:.7})\n  \
             Crocoddyl 3.2.1: cost {:.15} in {} iterations (relative difference {:.1e})",
            solution.status,
            solution.cost,
            solution.iterations,
            crocoddyl_count(&solution),
            tip[0],
            tip[1],
            reference.cost,
            reference.iterations,
            (solution.cost - reference.cost).abs() / reference.cost,
        );
        let mut entry = solve_result(&solution, &x_t, solve_ms);
        entry.insert(
            "crocoddyl_iterations".into(),
            json!(crocoddyl_count(&solution)),
        );
        entry.insert("tip_final".into(), json!(tip));
        let u0 = solver.controls()[0];
        entry.insert("u0".into(), json!([u0[0], u0[1]]));
        match method {
            Method::Ddp => {
                out.extend(entry);
                write_plots(&dir, &solver)?;
            }
            Method::Ilqr => {
                out.insert("ilqr".into(), Value::Object(entry));
            }
        }
    }
    result_line(&Value::Object(out));
    Ok(())
}

fn write_plots(dir: &std::path::Path, solver: &Solver<4, 2>) -> Result<(), ExampleError> {
    write_trajectory::<arm2::Model, 4, 2>(
        &dir.join("traj.csv"),
        arm2::DT,
        solver.states(),
        solver.controls(),
    )?;
    let over_time = |values: Vec<f64>| -> Vec<(f64, f64)> {
        values
            .into_iter()
            .enumerate()
            .map(|(t, v)| (t as f64 * arm2::DT, v))
            .collect()
    };
    let xs = solver.states();
    let croc = reference_trajectory::<4, 2>("arm2_T100")?;
    line_plot(
        &dir.join("angles.png"),
        "2-link arm, horizontal to upright (DDP, dt = 0.01, T = 100)",
        "t (s)",
        "angle (rad)",
        &[
            Series::new("q1", over_time(xs.iter().map(|x| x[0]).collect())),
            Series::new("q2", over_time(xs.iter().map(|x| x[1]).collect())),
            Series::reference(
                "q1, Crocoddyl",
                over_time(croc.states.iter().map(|x| x[0]).collect()),
            ),
            Series::reference(
                "q2, Crocoddyl",
                over_time(croc.states.iter().map(|x| x[1]).collect()),
            ),
        ],
    )?;
    let us = solver.controls();
    line_plot(
        &dir.join("torques.png"),
        "2-link arm, horizontal to upright: joint torques (DDP)",
        "t (s)",
        "torque (N m)",
        &[
            Series::new("tau1", over_time(us.iter().map(|u| u[0]).collect())),
            Series::new("tau2", over_time(us.iter().map(|u| u[1]).collect())),
            Series::reference(
                "tau1, Crocoddyl",
                over_time(croc.controls.iter().map(|u| u[0]).collect()),
            ),
            Series::reference(
                "tau2, Crocoddyl",
                over_time(croc.controls.iter().map(|u| u[1]).collect()),
            ),
        ],
    )
}
