//! A fleet of cart-poles under one controller type, solved across cores
//! (`costate::batch::Batch`, the `parallel` feature): every vehicle has its own cart and pole
//! masses and its own start tilt, and is held upright by its own MPC controller (DDP, 40
//! knots, at most 5 iterations a step, the vehicle's masses in its model) for 5 s. A vehicle's
//! closed loop is one independent problem; a worker thread keeps one controller and resets it
//! between vehicles (`controller`, `drive`; the fleet itself is `costate_examples::fleet`).
//!
//! By default: the fleet (`--problems N`, 32) is driven on one worker and on all of them
//! (`--threads T`, default one per core), `--runs R` times (3) interleaved; prints a line per
//! vehicle and the medians, writes `out/mpc_fleet/fleet.csv` (per vehicle: masses, start tilt,
//! cost, iterations, whether it ends upright) and `out/mpc_fleet/tilts.png`, and ends with
//! `RESULT {json}`: `problems`, `threads`, `throughput_per_s` (vehicles per second on all the
//! workers, median run), `throughput_1_per_s` (on one), `efficiency` (the speed-up over one
//! worker divided by the workers), `identical` (every run's closed loops, on one worker and on
//! all, bit for bit those of a plain serial loop), `upright` (vehicles upright at the end).
//!
//! `--jsonl`: problems in on stdin, one JSON object a line,
//! `{"id": 7, "mc": 1.0, "mp": 0.3, "x0": [0.0, 3.0, 0.0, 0.0]}`, results out on stdout in the
//! same order, `{"id": 7, "cost": .., "iterations": .., "unconverged": .., "final_state": [..],
//! "upright": true}`, nothing else on stdout. `--emit N` writes the default fleet of N vehicles
//! in that input form. Past one machine an existing scheduler shards the lines; with GNU
//! parallel, 500 vehicles a job across two hosts (and this one), results in input order:
//!
//! ```text
//! mpc_fleet --emit 100000 | parallel --pipe -N 500 --keep-order -S :,host1,host2 mpc_fleet --jsonl > results.jsonl
//! ```
//!
//! (`mpc_fleet` is `target/release/examples/mpc_fleet`, on every host's PATH; Slurm array jobs
//! or Ray tasks take the same shards, `split -l 500` files each read on stdin.)

use std::io::{BufRead, Write};
use std::time::Instant;

use costate::batch::Batch;
use costate::ddp::{DdpError, Method, Options, Problem};
use costate::model::Dynamics;
use costate::mpc::{ClosedLoop, Mpc};
use costate::nalgebra::SVector;
use costate_examples::fleet::{self, FLEET_STEPS, Vehicle, result, same_bits};
use costate_examples::models::cartpole::{DT, Running, Terminal};
use costate_examples::problems::{MPC_HORIZON, cartpole_mpc_task};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

/// The controller type every vehicle runs: DDP over [`MPC_HORIZON`] knots, at most 5
/// iterations a step, the first solve from sitting upright (as `mpc_cartpole`).
fn controller() -> Result<Mpc<4, 1>, DdpError> {
    let options = Options {
        max_iterations: 5,
        ..Options::default()
    };
    let upright = [SVector::<f64, 4>::from(cartpole_mpc_task().target); MPC_HORIZON + 1];
    Mpc::<4, 1>::new(MPC_HORIZON, Method::Ddp, options)
        .with_initial_trajectory(&upright, &[SVector::zeros(); MPC_HORIZON])
}

/// The vehicle's closed loop for [`FLEET_STEPS`] steps on `mpc` (reset first, so the result
/// does not depend on what `mpc` controlled before); its model and its plant both have the
/// vehicle's masses.
fn drive(mpc: &mut Mpc<4, 1>, vehicle: &Vehicle) -> Result<ClosedLoop<4, 1>, DdpError> {
    let model = vehicle.model();
    let task = cartpole_mpc_task();
    let (running, terminal) = (Running::new(task), Terminal::new(task));
    let problem = Problem::new(&model, &running, &terminal);
    mpc.reset();
    mpc.closed_loop(
        &problem,
        &SVector::from(vehicle.x0),
        FLEET_STEPS,
        |x, u, _| model.step(x, u),
    )
}

/// The command line.
struct Args {
    problems: usize,
    runs: usize,
    threads: usize,
    jsonl: bool,
    emit: Option<usize>,
}

fn parse_args() -> Result<Args, ExampleError> {
    let mut args = Args {
        problems: 32,
        runs: 3,
        threads: 0,
        jsonl: false,
        emit: None,
    };
    let mut it = std::env::args().skip(1);
    let bad = |what: &str| ExampleError::Input {
        line: 0,
        reason: format!(
            "command line: {what} (usage: mpc_fleet [--problems N] [--runs R] [--threads T] [--jsonl] [--emit N])"
        ),
    };
    while let Some(a) = it.next() {
        let mut number = |name: &str| -> Result<usize, ExampleError> {
            it.next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| bad(&format!("{name} needs a whole number")))
        };
        match a.as_str() {
            "--problems" => args.problems = number("--problems")?,
            "--runs" => args.runs = number("--runs")?.max(1),
            "--threads" => args.threads = number("--threads")?,
            "--emit" => args.emit = Some(number("--emit")?),
            "--jsonl" => args.jsonl = true,
            other => return Err(bad(&format!("unknown argument {other}"))),
        }
    }
    Ok(args)
}

fn main() -> Result<(), ExampleError> {
    let args = parse_args()?;
    if let Some(n) = args.emit {
        let mut out = std::io::stdout().lock();
        for v in fleet::fleet(n) {
            writeln!(out, "{}", json!(v))?;
        }
        return Ok(());
    }
    if args.jsonl {
        return jsonl(args.threads);
    }
    benchmark(&args)
}

/// `--jsonl`: vehicles from stdin, their results to stdout, in order.
fn jsonl(threads: usize) -> Result<(), ExampleError> {
    let mut vehicles = Vec::new();
    for (i, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let v: Vehicle = serde_json::from_str(&line).map_err(|e| ExampleError::Input {
            line: i + 1,
            reason: e.to_string(),
        })?;
        vehicles.push(v);
    }
    let mut batch = Batch::new(threads)?;
    let runs = batch.map(&vehicles, controller, |mpc, v| {
        let mpc = mpc.as_mut().map_err(|e| e.clone())?;
        drive(mpc, v).map(|run| result(v, &run))
    });
    let mut out = std::io::stdout().lock();
    for r in runs {
        writeln!(out, "{}", json!(r?))?;
    }
    Ok(())
}

/// The default mode: one worker against all, the identity check, the outputs.
fn benchmark(args: &Args) -> Result<(), ExampleError> {
    let dir = out_dir("mpc_fleet")?;
    let vehicles = fleet::fleet(args.problems);
    // the reference: a plain loop, one controller reset between vehicles
    let mut mpc = controller()?;
    let serial: Vec<ClosedLoop<4, 1>> = vehicles
        .iter()
        .map(|v| drive(&mut mpc, v))
        .collect::<Result<_, _>>()?;
    let mut one = Batch::new(1)?;
    let mut all = Batch::new(args.threads)?;
    let threads = all.threads();
    println!(
        "cart-pole fleet: {} vehicles, {FLEET_STEPS} MPC steps each (DDP, horizon {}, at most 5 iterations a step), 1 worker against {threads}",
        vehicles.len(),
        controller()?.horizon()
    );
    let (mut t_one, mut t_all) = (Vec::new(), Vec::new());
    let mut identical = true;
    for run in 0..args.runs {
        for (batch, times) in [(&mut one, &mut t_one), (&mut all, &mut t_all)] {
            let start = Instant::now();
            let runs = drive_all(batch, &vehicles);
            times.push(start.elapsed().as_secs_f64());
            let runs = runs.into_iter().collect::<Result<Vec<_>, _>>()?;
            identical &= runs.iter().zip(&serial).all(|(a, b)| same_bits(a, b));
        }
        println!(
            "run {run}: 1 worker {:.3} s, {threads} workers {:.3} s (speed-up {:.2})",
            t_one[run],
            t_all[run],
            t_one[run] / t_all[run]
        );
    }
    let (m_one, m_all) = (median(&t_one), median(&t_all));
    let speedup = m_one / m_all;
    let efficiency = speedup / threads as f64;
    let n = vehicles.len() as f64;

    println!("  id     mc     mp  tilt0      cost  iterations  upright");
    let mut rows = Vec::new();
    let mut upright = 0;
    for (v, run) in vehicles.iter().zip(&serial) {
        let r = result(v, run);
        let tilt0 = v.x0[1] - std::f64::consts::PI;
        println!(
            "{:4} {:6.3} {:6.3} {:6.3} {:9.4} {:11} {:8}",
            v.id, v.mc, v.mp, tilt0, r.cost, r.iterations, r.upright
        );
        upright += usize::from(r.upright);
        rows.push(vec![
            v.id as f64,
            v.mc,
            v.mp,
            tilt0,
            r.cost,
            r.iterations as f64,
            r.unconverged as f64,
            f64::from(u8::from(r.upright)),
        ]);
    }
    write_csv(
        &dir.join("fleet.csv"),
        &[
            "id",
            "mc",
            "mp",
            "tilt0",
            "cost",
            "iterations",
            "unconverged",
            "upright",
        ],
        &rows,
    )?;
    let tilt = |run: &ClosedLoop<4, 1>| -> Vec<(f64, f64)> {
        run.states
            .iter()
            .enumerate()
            .map(|(k, x)| (k as f64 * DT, x[1] - std::f64::consts::PI))
            .collect()
    };
    let shown: Vec<Series> = vehicles
        .iter()
        .zip(&serial)
        .take(4)
        .map(|(v, run)| Series::new(format!("mc = {:.2}, mp = {:.2}", v.mc, v.mp), tilt(run)))
        .collect();
    line_plot(
        &dir.join("tilts.png"),
        "cart-pole fleet under MPC: tilt of the first vehicles",
        "t (s)",
        "theta - pi (rad)",
        &shown,
    )?;
    println!(
        "median of {} runs: 1 worker {m_one:.3} s ({:.1} vehicles/s), {threads} workers {m_all:.3} s ({:.1} vehicles/s); speed-up {speedup:.2}, efficiency {:.1} %, identical {identical}",
        args.runs,
        n / m_one,
        n / m_all,
        100.0 * efficiency
    );
    result_line(&json!({
        "problems": vehicles.len(),
        "threads": threads,
        "throughput_per_s": n / m_all,
        "throughput_1_per_s": n / m_one,
        "efficiency": efficiency,
        "identical": identical,
        "upright": upright,
        "steps": FLEET_STEPS,
    }));
    Ok(())
}

/// Every vehicle's closed loop on `batch`'s workers.
fn drive_all(
    batch: &mut Batch<Result<Mpc<4, 1>, DdpError>>,
    vehicles: &[Vehicle],
) -> Vec<Result<ClosedLoop<4, 1>, DdpError>> {
    batch.map(vehicles, controller, |mpc, v| {
        drive(mpc.as_mut().map_err(|e| e.clone())?, v)
    })
}

/// The median of `t` (not empty).
fn median(t: &[f64]) -> f64 {
    let mut t = t.to_vec();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}
