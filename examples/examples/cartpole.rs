//! Cart-pole swing-up by DDP and by iLQR: from hanging down at rest to upright at rest at the
//! origin in 4 s (80 RK4 steps of 0.05 s), a minimum-effort swing with a terminal penalty. The
//! model is declared with `#[costate::model]` in `costate_examples::models::cartpole`; its
//! exact Jacobians and lambda-Hessians are generated at compile time.
//!
//! Prints both iteration logs, writes `out/cartpole/{ddp,ilqr}.csv` and
//! `out/cartpole/swing_up.png`, and ends with `RESULT {json}`: `cost`, `iterations`,
//! `converged`, `final_state`, `solve_ms` (the median of repeated solves from the same start)
//! of DDP, the same keys for iLQR under `ilqr`, `reached` (the final state within 0.01 of the
//! target in every component) and `max_force`.
//!
//! CasADi + Ipopt on the same problem (`scripts/compare_cartpole_ipopt.py`) finds the same
//! optimum, 2.3953672356 (relative difference 1e-12).

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::nalgebra::SVector;
use costate_examples::models::cartpole::{Cartpole, DT, Task};
use costate_examples::ocp::{Method, solve_both};
use costate_examples::problems::{CARTPOLE_HORIZON, cartpole_swing_up};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::Value;

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("cartpole")?;
    let task = Task::default();
    let target = SVector::<f64, 4>::from(task.target);
    // the model, its costs, the start x0 = 0 and zero force as the first guess
    let swing = cartpole_swing_up(Cartpole::default(), &task);
    let problem = Problem::new(&swing.model, &swing.running, &swing.terminal);
    let options = Options {
        log: true,
        max_iterations: 500,
        // far from the optimum the second-order term leaves Q_uu indefinite: take the
        // Gauss-Newton step there (65 -> 35 DDP iterations; `Options` docs)
        gauss_newton_fallback: true,
        ..Options::default()
    };
    let mut solver = Solver::<4, 1>::new(CARTPOLE_HORIZON);
    let title = "cart-pole swing-up";
    // the solve, by DDP and by iLQR; `solve_both` prints the logs, writes the CSVs and times it
    let runs = solve_both::<Cartpole, 4, 1>(&dir, title, DT, &mut solver, &options, |s, m, o| {
        s.solve(m, &problem, &swing.x0, WarmStart::Controls(&swing.guess), o)
    })?;

    let mut result = serde_json::Map::new();
    let mut series = Vec::new();
    for run in runs {
        let (states, controls) = (&run.states, &run.controls);
        let mut r = run.result;
        let x_final = states[CARTPOLE_HORIZON];
        r.insert("reached".into(), ((x_final - target).amax() < 1e-2).into());
        let max_force = controls.iter().map(|u| u[0].abs()).fold(0.0, f64::max);
        r.insert("max_force".into(), max_force.into());
        let name = run.method.key();
        if run.method == Method::Ddp {
            result = r;
        } else {
            result.insert(name.into(), Value::Object(r));
        }

        let curve = |i: usize| -> Vec<(f64, f64)> {
            let pts = states.iter().enumerate();
            pts.map(|(t, x)| (t as f64 * DT, x[i])).collect()
        };
        let force = controls.iter().enumerate();
        let force: Vec<_> = force.map(|(t, u)| (t as f64 * DT, u[0])).collect();
        let curves = [
            (format!("pole angle (rad), {name}"), curve(1)),
            (format!("cart position (m), {name}"), curve(0)),
            (format!("force / 10 (N), {name}"), scale(&force, 0.1)),
        ];
        for (label, points) in curves {
            series.push(match run.method {
                Method::Ddp => Series::new(label, points),
                Method::Ilqr => Series::dashed(label, points),
            });
        }
    }
    let end = CARTPOLE_HORIZON as f64 * DT;
    let pi = std::f64::consts::PI;
    series.push(Series::reference("upright", vec![(0.0, pi), (end, pi)]));
    line_plot(
        &dir.join("swing_up.png"),
        "cart-pole swing-up (DDP solid, iLQR dashed)",
        "t (s)",
        "state, force",
        &series,
    )?;
    result_line(&Value::Object(result));
    Ok(())
}

/// The points with their ordinates scaled (to share the plot's axis).
fn scale(points: &[(f64, f64)], factor: f64) -> Vec<(f64, f64)> {
    points.iter().map(|&(t, y)| (t, y * factor)).collect()
}
