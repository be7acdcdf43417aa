//! Crocoddyl's unicycle problem exactly: its `ActionModelUnicycle` (dt = 0.1, cost weights
//! (10, 1), no dt factor on the costs) driven from x0 = (-1, -1, 1) to the origin, T = 20 and
//! T = 100, by DDP and by iLQR, from u = 0.
//!
//! Crocoddyl 3.2.1 reaches cost 249.560897930826 (T = 20) and 250.03931997320245 (T = 100) in
//! 8 and 9 of its iterations; ours are printed beside them (in its count: our steps plus the
//! final backward pass, see `costate_examples::crocoddyl`). Writes the trajectories to
//! `out/unicycle/traj_T{20,100}.csv` and the x-y paths to `out/unicycle/path.png`, with Crocoddyl's
//! (committed fixture) dashed over them.
//!
//! `RESULT` has the common keys for T = 20 by DDP, `ilqr` for T = 20 by iLQR, and `T100` with
//! both methods for T = 100.

use std::time::Instant;

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate_examples::crocoddyl::{
    crocoddyl_count, crocoddyl_stopping, reference_trajectory, unicycle_problem,
};
use costate_examples::models::unicycle;
use costate_examples::ocp::{Method, print_log, solve_result, write_trajectory};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::{Map, Value, json};

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("unicycle")?;
    // Crocoddyl's stopping rule, so that both stop at the same backward pass
    let options = Options {
        log: true,
        ..crocoddyl_stopping()
    };
    let mut paths = Vec::new();
    let (mut out, mut longer) = (Map::new(), Map::new());
    for horizon in unicycle_problem::HORIZONS {
        let reference = unicycle_problem::reference(horizon);
        // the model, Crocoddyl's costs, its start and u = 0 as the first guess
        let car = unicycle_problem::definition(horizon);
        let problem = Problem::new(&car.model, &car.running, &car.terminal);
        let mut solver = Solver::<3, 2>::new(horizon);
        for method in Method::BOTH {
            let start = Instant::now();
            let warm = WarmStart::Controls(&car.guess);
            let solution = solver.solve(method, &problem, &car.x0, warm, &options)?;
            let solve_ms = start.elapsed().as_secs_f64() * 1e3;
            print_log(
                &format!("{} on Crocoddyl's unicycle, T = {horizon}", method.name()),
                solver.log(),
            );
            let x_t = solver.states()[horizon];
            let u_0 = solver.controls()[0];
            println!(
                "  {:?}: cost {:.15} in {} steps ({} in Crocoddyl's count), u_0 = ({:.12}, {:.12}), \
                 x_T = ({:.3e}, {:.10}, {:.3e})",
                solution.status,
                solution.cost,
                solution.iterations,
                crocoddyl_count(&solution),
                u_0[0],
                u_0[1],
                x_t[0],
                x_t[1],
                x_t[2],
            );
            if let Some(r) = reference {
                println!(
                    "  Crocoddyl 3.2.1: cost {:.15} in {} iterations (relative difference {:.1e})",
                    r.cost,
                    r.iterations,
                    (solution.cost - r.cost).abs() / r.cost
                );
            }
            let mut entry = solve_result(&solution, &x_t, solve_ms);
            entry.insert(
                "crocoddyl_iterations".into(),
                json!(crocoddyl_count(&solution)),
            );
            entry.insert("u0".into(), json!([u_0[0], u_0[1]]));
            let key = method.name().to_lowercase();
            match (horizon == unicycle_problem::HORIZONS[0], method) {
                (true, Method::Ddp) => out.extend(entry),
                (true, Method::Ilqr) => {
                    out.insert(key, Value::Object(entry));
                }
                (false, _) => {
                    longer.insert(key, Value::Object(entry));
                }
            }
            let path: Vec<(f64, f64)> = solver.states().iter().map(|x| (x[0], x[1])).collect();
            paths.push(match method {
                Method::Ddp => Series::new(format!("DDP, T = {horizon}"), path),
                Method::Ilqr => Series::dashed(format!("iLQR, T = {horizon}"), path),
            });
            if method == Method::Ddp {
                write_trajectory::<unicycle::Model, 3, 2>(
                    &dir.join(format!("traj_T{horizon}.csv")),
                    unicycle::DT,
                    solver.states(),
                    solver.controls(),
                )?;
            }
        }
        let croc = reference_trajectory::<3, 2>(&format!("unicycle_T{horizon}"))?;
        paths.push(Series::reference(
            format!("Crocoddyl, T = {horizon}"),
            croc.states.iter().map(|x| (x[0], x[1])).collect(),
        ));
    }
    line_plot(
        &dir.join("path.png"),
        "Crocoddyl's unicycle from (-1, -1, 1): x-y path (dt = 0.1, weights (10, 1))",
        "x",
        "y",
        &paths,
    )?;
    out.insert("T100".into(), Value::Object(longer));
    result_line(&Value::Object(out));
    Ok(())
}
