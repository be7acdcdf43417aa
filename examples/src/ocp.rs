//! What every trajectory-optimisation example prints and writes: the solver's iteration log, a
//! CSV of the trajectory with the model's state and control names as its header, and the
//! `RESULT` keys every solver example shares.

use std::path::Path;

use costate::ddp::{DdpError, IterationLog, Options, Profile, Solution, Solver};
use costate::model::Dynamics;
use costate::mpc::ClosedLoop;
use costate::nalgebra::SVector;
use serde_json::{Map, Value, json};

use crate::{ExampleError, write_csv};

/// Prints a solver's per-iteration log under its header, with a title line.
pub fn print_log(title: &str, log: &[IterationLog]) {
    println!("{title}");
    println!("{}", IterationLog::HEADER);
    for line in log {
        println!("{line}");
    }
}

/// Writes `t, <state names>, <control names>` per knot (`T + 1` rows; the controls of the last
/// row, which has none, are written as NaN so every column has the same length).
pub fn write_trajectory<M, const NX: usize, const NU: usize>(
    path: &Path,
    dt: f64,
    states: &[SVector<f64, NX>],
    controls: &[SVector<f64, NU>],
) -> Result<(), ExampleError>
where
    M: Dynamics<NX, NU>,
{
    let mut header = vec!["t"];
    header.extend(M::STATE_NAMES);
    header.extend(M::CONTROL_NAMES);
    let rows: Vec<Vec<f64>> = states
        .iter()
        .enumerate()
        .map(|(t, x)| {
            let mut row = vec![t as f64 * dt];
            row.extend(x.iter());
            match controls.get(t) {
                Some(u) => row.extend(u.iter()),
                None => row.extend([f64::NAN; NU]),
            }
            row
        })
        .collect();
    write_csv(path, &header, &rows)
}

/// The `RESULT` keys every solver example has: `cost`, `iterations`, `converged`,
/// `final_state` and `solve_ms`. An example adds its own keys to the returned map.
pub fn solve_result<const NX: usize>(
    solution: &Solution,
    final_state: &SVector<f64, NX>,
    solve_ms: f64,
) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("cost".into(), json!(solution.cost));
    m.insert("iterations".into(), json!(solution.iterations));
    m.insert("converged".into(), json!(solution.converged()));
    m.insert(
        "final_state".into(),
        json!(final_state.iter().copied().collect::<Vec<f64>>()),
    );
    m.insert("solve_ms".into(), json!(solve_ms));
    m
}

/// Prints a closed loop every `every` steps (time, the plant's state and the applied control
/// under `M`'s names, the step's iterations and solve time) and writes all of it to `path`.
pub fn report_closed_loop<M, const NX: usize, const NU: usize>(
    path: &Path,
    dt: f64,
    run: &ClosedLoop<NX, NU>,
    every: usize,
) -> Result<(), ExampleError>
where
    M: Dynamics<NX, NU>,
{
    let mut header = vec!["t"];
    header.extend(M::STATE_NAMES);
    header.extend(M::CONTROL_NAMES);
    header.extend(["iterations", "solve_ms"]);
    let rows: Vec<Vec<f64>> = (0..run.controls.len())
        .map(|k| {
            let mut row = vec![k as f64 * dt];
            row.extend(run.states[k].iter());
            row.extend(run.controls[k].iter());
            row.extend([run.iterations[k] as f64, run.solve_ms[k]]);
            row
        })
        .collect();
    let line = |cells: Vec<String>| cells.join(" ");
    println!(
        "{}",
        line(header.iter().map(|h| format!("{h:>9}")).collect())
    );
    for row in rows.iter().step_by(every.max(1)) {
        let (last, values) = row.split_last().expect("a row");
        let (iterations, values) = values.split_last().expect("a row");
        let mut cells: Vec<String> = values.iter().map(|v| format!("{v:9.4}")).collect();
        cells.push(format!("{iterations:9}"));
        cells.push(format!("{last:9.3}"));
        println!("{}", line(cells));
    }
    write_csv(path, &header, &rows)
}

/// One line saying where a solve's time went: each phase in milliseconds and as a share of
/// the total, with the counts of backward passes (and of DDP's Gauss-Newton fallbacks) and
/// rollouts.
pub fn profile_line(p: &Profile) -> String {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let share = |d: std::time::Duration| 100.0 * ms(d) / ms(p.total).max(f64::MIN_POSITIVE);
    format!(
        "time {:.3} ms: derivatives {:.3} ms ({:.0} %, {} passes), backward {:.3} ms ({:.0} %, \
         {} passes, {} Gauss-Newton), rollouts {:.3} ms ({:.0} %, {}), other {:.3} ms",
        ms(p.total),
        ms(p.derivatives),
        share(p.derivatives),
        p.derivative_passes,
        ms(p.backward),
        share(p.backward),
        p.backward_passes,
        p.gauss_newton_steps,
        ms(p.forward),
        share(p.forward),
        p.rollouts,
        ms(p.other()),
    )
}

/// A solve's [`Profile`] as `RESULT` keys: the phases in milliseconds and the counts.
pub fn profile_json(p: &Profile) -> Value {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    json!({
        "total_ms": ms(p.total),
        "derivatives_ms": ms(p.derivatives),
        "backward_ms": ms(p.backward),
        "rollouts_ms": ms(p.forward),
        "derivative_passes": p.derivative_passes,
        "backward_passes": p.backward_passes,
        "gauss_newton_steps": p.gauss_newton_steps,
        "rollouts": p.rollouts,
    })
}

/// The median wall time in milliseconds of `repeats` calls of `f` (at least one), after one
/// untimed call that warms caches: what an example reports as `solve_ms`.
pub fn median_ms(repeats: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let start = std::time::Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// The solver the helpers below run: `costate::ddp::Method` (DDP or iLQR), re-exported so
/// an example names both through one code path.
pub use costate::ddp::Method;

/// One method's solve, as [`solve_both`] ran it.
#[derive(Debug, Clone)]
pub struct MethodRun<const NX: usize, const NU: usize> {
    /// Which method.
    pub method: Method,
    /// The solver's account of the logged solve.
    pub solution: Solution,
    /// Its state trajectory.
    pub states: Vec<SVector<f64, NX>>,
    /// Its controls.
    pub controls: Vec<SVector<f64, NU>>,
    /// The median time of five more solves from the same start, log off.
    pub solve_ms: f64,
    /// The common `RESULT` keys of this solve ([`solve_result`]).
    pub result: Map<String, Value>,
}

/// Runs an example's solve by DDP and by iLQR (`solve(solver, method, options)` is the
/// example's own solve call, from the problem's start), printing each log under `title`,
/// writing `<dir>/<ddp|ilqr>.csv` with `M`'s names, and timing five more solves per method
/// with `options`' log off.
pub fn solve_both<M, const NX: usize, const NU: usize>(
    dir: &Path,
    title: &str,
    dt: f64,
    solver: &mut Solver<NX, NU>,
    options: &Options,
    mut solve: impl FnMut(&mut Solver<NX, NU>, Method, &Options) -> Result<Solution, DdpError>,
) -> Result<Vec<MethodRun<NX, NU>>, ExampleError>
where
    M: Dynamics<NX, NU>,
{
    let logged = Options {
        log: true,
        ..*options
    };
    let quiet = Options {
        log: false,
        ..*options
    };
    let mut runs = Vec::new();
    for method in Method::BOTH {
        let solution = solve(solver, method, &logged)?;
        print_log(&format!("{title}, {}:", method.name()), solver.log());
        println!(
            "{:?} after {} iterations, cost {:.10}\n",
            solution.status, solution.iterations, solution.cost
        );
        let (states, controls) = (solver.states().to_vec(), solver.controls().to_vec());
        let path = dir.join(format!("{}.csv", method.key()));
        write_trajectory::<M, NX, NU>(&path, dt, &states, &controls)?;
        let mut profiles = Vec::new();
        let solve_ms = median_ms(5, || {
            let _ = solve(solver, method, &quiet);
            profiles.push(*solver.profile());
        });
        // where the time of the median solve went
        profiles.sort_by_key(|p| p.total);
        let profile = profiles[profiles.len() / 2];
        println!("{}\n", profile_line(&profile));
        let mut result = solve_result(&solution, &states[states.len() - 1], solve_ms);
        result.insert("profile".into(), profile_json(&profile));
        runs.push(MethodRun {
            method,
            solution,
            states,
            controls,
            solve_ms,
            result,
        });
    }
    Ok(runs)
}
