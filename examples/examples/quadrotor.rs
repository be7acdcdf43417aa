//! The planar quadrotor (Tedrake's `Quadrotor2D`, declared with `#[costate::model]`) flown by
//! DDP and by iLQR from hovering at the origin to hovering at `(2, 1)` in 1.4 s (70 RK4 steps
//! of 0.02 s), each rotor's thrust within `[0, 3.1] N` (1.3 times the hover thrust), enforced
//! in the backward pass as a box-constrained QP; the log's last column counts the clamped knots.
//!
//! Prints both iteration logs, writes `out/quadrotor/{ddp,ilqr}.csv`, `out/quadrotor/path.png`
//! (the flight in the plane) and `out/quadrotor/thrusts.png`, and ends with `RESULT {json}`:
//! `cost`, `iterations`, `converged`, `final_state`, `solve_ms` of DDP, the same for iLQR under
//! `ilqr`, `goal_error` (largest state error at the end), `min_thrust`, `max_thrust`,
//! `clamped` (knot-rotor pairs at a bound) and `thrust_bounds`.

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::nalgebra::SVector;
use costate_examples::models::quadrotor::{DT, Quadrotor, Task};
use costate_examples::ocp::{Method, solve_both};
use costate_examples::problems::{
    QUADROTOR_HORIZON, QUADROTOR_MAX_THRUST, QUADROTOR_MIN_THRUST, quadrotor_flight,
};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::{Value, json};

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("quadrotor")?;
    let task = Task::default();
    let target = SVector::<f64, 6>::from(task.target);
    // the model, its costs, the start (hovering at the origin) and the hover thrust as the
    // first guess
    let flight = quadrotor_flight(Quadrotor::default(), &task);
    let (lower, upper) = (
        SVector::<f64, 2>::repeat(QUADROTOR_MIN_THRUST),
        SVector::<f64, 2>::repeat(QUADROTOR_MAX_THRUST),
    );
    let problem =
        Problem::new(&flight.model, &flight.running, &flight.terminal).with_bounds(lower, upper);
    let options = Options {
        log: true,
        max_iterations: 500,
        ..Options::default()
    };
    let mut solver = Solver::<6, 2>::new(QUADROTOR_HORIZON);
    let title = "planar quadrotor, hover at (0, 0) to hover at (2, 1)";
    // the solve, by DDP and by iLQR; `solve_both` prints the logs, writes the CSVs and times it
    let runs = solve_both::<Quadrotor, 6, 2>(&dir, title, DT, &mut solver, &options, |s, m, o| {
        s.solve(
            m,
            &problem,
            &flight.x0,
            WarmStart::Controls(&flight.guess),
            o,
        )
    })?;

    let mut result = serde_json::Map::new();
    let (mut path, mut thrusts) = (Vec::new(), Vec::new());
    for run in runs {
        let (states, controls) = (&run.states, &run.controls);
        let mut r = run.result;
        let goal_error = (states[QUADROTOR_HORIZON] - target).amax();
        let all = || controls.iter().flat_map(|u| u.iter().copied());
        let min_thrust = all().fold(f64::INFINITY, f64::min);
        let max_thrust = all().fold(f64::NEG_INFINITY, f64::max);
        println!(
            "{}: goal error {goal_error:.2e}, thrusts in [{min_thrust:.4}, {max_thrust:.4}] N",
            run.method.name()
        );
        r.insert("goal_error".into(), goal_error.into());
        r.insert("min_thrust".into(), min_thrust.into());
        r.insert("max_thrust".into(), max_thrust.into());
        r.insert("clamped".into(), run.solution.clamped.into());
        r.insert(
            "thrust_bounds".into(),
            json!([QUADROTOR_MIN_THRUST, QUADROTOR_MAX_THRUST]),
        );

        let name = run.method.key();
        let line = |label: String, points: Vec<(f64, f64)>| match run.method {
            Method::Ddp => Series::new(label, points),
            Method::Ilqr => Series::dashed(label, points),
        };
        path.push(line(
            format!("centre, {name}"),
            states.iter().map(|x| (x[0], x[1])).collect(),
        ));
        for (rotor, label) in ["t1 (right)", "t2 (left)"].into_iter().enumerate() {
            let points = controls.iter().enumerate();
            let points = points.map(|(t, u)| (t as f64 * DT, u[rotor])).collect();
            thrusts.push(line(format!("{label}, {name}"), points));
        }
        if run.method == Method::Ddp {
            result = r;
        } else {
            result.insert(name.into(), Value::Object(r));
        }
    }
    line_plot(
        &dir.join("path.png"),
        "planar quadrotor, hover to hover (DDP solid, iLQR dashed)",
        "x (m)",
        "y (m)",
        &path,
    )?;
    let end = QUADROTOR_HORIZON as f64 * DT;
    for (label, bound) in [
        ("max thrust", QUADROTOR_MAX_THRUST),
        ("min thrust", QUADROTOR_MIN_THRUST),
    ] {
        thrusts.push(Series::reference(label, vec![(0.0, bound), (end, bound)]));
    }
    line_plot(
        &dir.join("thrusts.png"),
        "planar quadrotor: rotor thrusts (DDP solid, iLQR dashed)",
        "t (s)",
        "thrust (N)",
        &thrusts,
    )?;
    result_line(&Value::Object(result));
    Ok(())
}
