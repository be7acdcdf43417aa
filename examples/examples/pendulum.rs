//! Torque-limited pendulum swing-up by DDP and by iLQR with control bounds: from hanging down
//! at rest to upright at rest in 5 s (250 semi-implicit Euler steps of 0.02 s) with
//! `|tau| <= 3 N m`, under a third of the torque that holds the pendulum horizontal, so the
//! solvers must find a pumping swing. The bounds enter the backward pass as a box-constrained
//! QP (Tassa, Mansard & Todorov 2014); the log's last column counts the clamped knots.
//!
//! Prints both iteration logs, writes `out/pendulum/{ddp,ilqr}.csv` and
//! `out/pendulum/swing_up.png`, and ends with `RESULT {json}`: `cost`, `iterations`,
//! `converged`, `final_state`, `solve_ms` of DDP, the same for iLQR under `ilqr`, `reached`
//! (angle within 0.05 rad of upright, rate within 0.1 rad/s), `max_torque`, `clamped` (knots
//! at the limit) and `torque_limit`.

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::nalgebra::SVector;
use costate_examples::models::pendulum::{DT, Pendulum, Task};
use costate_examples::ocp::{Method, solve_both};
use costate_examples::problems::{PENDULUM_HORIZON, PENDULUM_TORQUE_LIMIT, pendulum_swing_up};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::Value;

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("pendulum")?;
    let task = Task::default();
    let target = SVector::<f64, 2>::from(task.target);
    // the model, its costs, the start (hanging at rest) and zero torque as the first guess
    let swing = pendulum_swing_up(Pendulum::default(), &task);
    let limit = SVector::<f64, 1>::new(PENDULUM_TORQUE_LIMIT);
    let problem =
        Problem::new(&swing.model, &swing.running, &swing.terminal).with_bounds(-limit, limit);
    let options = Options {
        log: true,
        max_iterations: 500,
        ..Options::default()
    };
    let mut solver = Solver::<2, 1>::new(PENDULUM_HORIZON);
    let title = "torque-limited pendulum swing-up";
    // the solve, by DDP and by iLQR; `solve_both` prints the logs, writes the CSVs and times it
    let runs = solve_both::<Pendulum, 2, 1>(&dir, title, DT, &mut solver, &options, |s, m, o| {
        s.solve(m, &problem, &swing.x0, WarmStart::Controls(&swing.guess), o)
    })?;

    let mut result = serde_json::Map::new();
    let mut series = Vec::new();
    for run in runs {
        let (states, controls) = (&run.states, &run.controls);
        let mut r = run.result;
        let e = states[PENDULUM_HORIZON] - target;
        r.insert(
            "reached".into(),
            (e[0].abs() < 0.05 && e[1].abs() < 0.1).into(),
        );
        let max_torque = controls.iter().map(|u| u[0].abs()).fold(0.0, f64::max);
        r.insert("max_torque".into(), max_torque.into());
        r.insert("clamped".into(), run.solution.clamped.into());
        r.insert("torque_limit".into(), PENDULUM_TORQUE_LIMIT.into());
        let name = run.method.key();
        if run.method == Method::Ddp {
            result = r;
        } else {
            result.insert(name.into(), Value::Object(r));
        }

        let angle = states.iter().enumerate();
        let angle: Vec<_> = angle.map(|(t, x)| (t as f64 * DT, x[0])).collect();
        let torque = controls.iter().enumerate();
        let torque: Vec<_> = torque.map(|(t, u)| (t as f64 * DT, u[0])).collect();
        let curves = [
            (format!("angle (rad), {name}"), angle),
            (format!("torque (N m), {name}"), torque),
        ];
        for (label, points) in curves {
            series.push(match run.method {
                Method::Ddp => Series::new(label, points),
                Method::Ilqr => Series::dashed(label, points),
            });
        }
    }
    let end = PENDULUM_HORIZON as f64 * DT;
    let pi = std::f64::consts::PI;
    series.push(Series::reference("upright", vec![(0.0, pi), (end, pi)]));
    let limit = PENDULUM_TORQUE_LIMIT;
    series.push(Series::reference(
        "torque limit",
        vec![(0.0, limit), (end, limit)],
    ));
    series.push(Series::reference(
        "-torque limit",
        vec![(0.0, -limit), (end, -limit)],
    ));
    line_plot(
        &dir.join("swing_up.png"),
        "torque-limited pendulum swing-up (DDP solid, iLQR dashed)",
        "t (s)",
        "angle, torque",
        &series,
    )?;
    result_line(&Value::Object(result));
    Ok(())
}
