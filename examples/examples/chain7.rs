//! The 7-link chain (`costate_examples::models::chain7`, declared by its Lagrangian: the macro
//! derives the 7 x 7 mass matrix, the Coriolis and gravity terms and the `L D L'` solve, and
//! its derivatives run through the RK4 stages at run time) raised from hanging straight down
//! to held out horizontally, at rest, in 1 s (100 RK4 steps of 0.01 s), by DDP and by iLQR
//! from zero torques.
//!
//! Prints both iteration logs and where each solve's time went, writes
//! `out/chain7/{ddp,ilqr}.csv` (14 states, 7 torques), `out/chain7/angles.png` (the absolute
//! link angles over time) and `out/chain7/shape.png` (the chain's shape every 0.1 s), and ends
//! with `RESULT {json}`: `cost`, `iterations`, `converged`, `final_state`, `solve_ms` of DDP,
//! the same keys for iLQR under `ilqr`, `reached` (every final angle and rate within 0.01 of
//! the target), `tip_final` and `max_torque`.

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::nalgebra::SVector;
use costate_examples::models::chain7;
use costate_examples::ocp::{Method, solve_both};
use costate_examples::problems::{CHAIN7_HORIZON, chain7_reach};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::{Value, json};

/// The joint positions of the chain in the plane, from the base at the origin to the tip.
fn shape(x: &SVector<f64, 14>) -> Vec<(f64, f64)> {
    let (mut angle, mut px, mut py) = (0.0, 0.0, 0.0);
    let mut points = vec![(0.0, 0.0)];
    for j in 0..chain7::N {
        angle += x[j];
        px += chain7::L * f64::cos(angle);
        py += chain7::L * f64::sin(angle);
        points.push((px, py));
    }
    points
}

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("chain7")?;
    // the model, its costs, the start (hanging straight down) and zero torques as the guess
    let reach = chain7_reach();
    let problem = Problem::new(&reach.model, &reach.running, &reach.terminal);
    let options = Options {
        log: true,
        max_iterations: 500,
        // DDP takes the Gauss-Newton step where its Q_uu is indefinite (13 -> 5 iterations)
        gauss_newton_fallback: true,
        ..Options::default()
    };
    let mut solver = Solver::<14, 7>::new(CHAIN7_HORIZON);
    let title = "7-link chain, hanging to horizontal";
    // the solve, by DDP and by iLQR; `solve_both` prints the logs, writes the CSVs and times it
    let runs = solve_both::<chain7::Model, 14, 7>(
        &dir,
        title,
        chain7::DT,
        &mut solver,
        &options,
        |s, m, o| s.solve(m, &problem, &reach.x0, WarmStart::Controls(&reach.guess), o),
    )?;

    let mut result = serde_json::Map::new();
    for run in &runs {
        let x_final = run.states[CHAIN7_HORIZON];
        let mut r = run.result.clone();
        r.insert("reached".into(), (x_final.amax() < 1e-2).into());
        let tip = *shape(&x_final).last().expect("the tip");
        r.insert("tip_final".into(), json!([tip.0, tip.1]));
        let max_torque = run.controls.iter().map(|u| u.amax()).fold(0.0, f64::max);
        r.insert("max_torque".into(), max_torque.into());
        match run.method {
            Method::Ddp => result.extend(r),
            Method::Ilqr => {
                result.insert(run.method.key().into(), Value::Object(r));
            }
        }
    }

    let ddp = &runs[0];
    assert_eq!(ddp.method, Method::Ddp);
    // absolute angles theta_j = q_0 + .. + q_j over time
    let mut series = Vec::new();
    for j in 0..chain7::N {
        let points = ddp.states.iter().enumerate().map(|(t, x)| {
            let theta: f64 = (0..=j).map(|i| x[i]).sum();
            (t as f64 * chain7::DT, theta)
        });
        series.push(Series::new(format!("theta_{j}"), points.collect()));
    }
    let end = CHAIN7_HORIZON as f64 * chain7::DT;
    series.push(Series::reference("target", vec![(0.0, 0.0), (end, 0.0)]));
    line_plot(
        &dir.join("angles.png"),
        "7-link chain, hanging to horizontal: absolute link angles (DDP)",
        "t (s)",
        "angle (rad)",
        &series,
    )?;
    let shapes: Vec<Series> = (0..=CHAIN7_HORIZON)
        .step_by(10)
        .map(|t| {
            let label = format!("t = {:.1} s", t as f64 * chain7::DT);
            Series::new(label, shape(&ddp.states[t]))
        })
        .collect();
    line_plot(
        &dir.join("shape.png"),
        "7-link chain, hanging to horizontal: its shape every 0.1 s (DDP)",
        "x (m)",
        "y (m)",
        &shapes,
    )?;
    result_line(&Value::Object(result));
    Ok(())
}
