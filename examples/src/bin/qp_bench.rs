//! Our side of the QP comparison (`scripts/compare_qp.py`): writes the seeded OCP QPs of
//! `costate::qp::seeded` to JSON for the peers (so Python needs no generator of its own),
//! solves them with `costate::qp`, and times the solve.
//!
//! ```text
//! cargo run --release -p costate-examples --bin qp_bench -- --out DIR [--reps 21] [--quick]
//! ```
//!
//! Cases: `nx = 12, nu = 4`, four polytopic rows per stage, `T = 100` and `1000` (seed 1), and
//! the small fixture cases `nx = 4, nu = 2`, two rows, `T = 20` (seeds 1, 2, 3), whose peer
//! optima `scripts/compare_qp.py --fixture` commits to `runtime/tests/fixtures/qp_peers.json`.
//! For each, `DIR/<case>.json` holds the problem (matrices as lists of rows) and
//! `DIR/<case>.ours.json` our solution (cost, states, controls, iterations). The time is the
//! median wall time of `--reps` cold solves in one workspace, after three warm-up solves
//! (validation, every iteration; not the workspace's allocation). Prints one line per case and
//! last `OURS {json}`; with `QP_LOG` set in the environment, also each case's iteration log.
//! A binary rather than an example, so CI (which runs every example) does
//! not time it.

use std::path::{Path, PathBuf};
use std::time::Instant;

use costate::qp::{InitialState, OcpQp, Options, Qp, Start, Status, seeded};
use serde_json::{Value, json};

fn rows<const R: usize, const C: usize>(m: &costate::nalgebra::SMatrix<f64, R, C>) -> Value {
    Value::from(
        (0..R)
            .map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
    )
}

fn vector<const N: usize>(v: &costate::nalgebra::SVector<f64, N>) -> Value {
    // infinite bounds as null (JSON has no infinity)
    Value::from(
        v.iter()
            .map(|&e| if e.is_finite() { json!(e) } else { Value::Null })
            .collect::<Vec<_>>(),
    )
}

fn problem_json<const NX: usize, const NU: usize, const NC: usize>(p: &OcpQp<NX, NU, NC>) -> Value {
    let x0 = match &p.x0 {
        InitialState::Fixed(x) => vector(x),
        InitialState::Free => Value::Null,
    };
    let knots: Vec<Value> = p
        .knots()
        .iter()
        .map(|k| {
            json!({
                "lxx": rows(&k.lxx), "lux": rows(&k.lux), "luu": rows(&k.luu),
                "lx": vector(&k.lx), "lu": vector(&k.lu),
                "a": rows(&k.a), "b": rows(&k.b), "f": vector(&k.f),
                "x_lower": vector(&k.x_lower), "x_upper": vector(&k.x_upper),
                "u_lower": vector(&k.u_lower), "u_upper": vector(&k.u_upper),
                "d": rows(&k.d), "e": rows(&k.e),
                "g_lower": vector(&k.g_lower), "g_upper": vector(&k.g_upper),
            })
        })
        .collect();
    json!({"nx": NX, "nu": NU, "nc": NC, "horizon": p.horizon(), "x0": x0, "knots": knots})
}

fn write(path: &Path, v: &Value) {
    std::fs::write(path, serde_json::to_string(v).expect("json"))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

/// Writes, solves and times one case; returns its summary.
fn case<const NX: usize, const NU: usize, const NC: usize>(
    out: &Path,
    name: &str,
    seed: u64,
    horizon: usize,
    reps: usize,
) -> Value {
    let p = seeded::problem::<NX, NU, NC>(seed, horizon);
    write(&out.join(format!("{name}.json")), &problem_json(&p));
    let mut qp = Qp::<NX, NU, NC>::new(horizon);
    let options = Options {
        log: false,
        ..Options::default()
    };
    let mut times = Vec::with_capacity(reps);
    let mut report = None;
    for rep in 0..reps + 3 {
        let t0 = Instant::now();
        let r = qp
            .solve(&p, &options, Start::Cold)
            .expect("a well-formed problem");
        let dt = t0.elapsed().as_secs_f64() * 1e6;
        if rep >= 3 {
            times.push(dt);
        }
        report = Some(r);
    }
    let report = report.expect("at least one solve");
    if std::env::var_os("QP_LOG").is_some() {
        let logged = Options::default();
        let logged_report = qp
            .solve(&p, &logged, Start::Cold)
            .expect("a well-formed problem");
        println!("{name}: {logged_report}");
        println!("{name}: iteration, cost, mu, primal, dual, alpha_affine, sigma, alpha");
        for e in qp.log() {
            println!(
                "  {:3} {:+.12e} {:.2e} {:.2e} {:.2e} {:.3} {:.2e} {:.3}",
                e.iteration, e.cost, e.mu, e.primal, e.dual, e.alpha_affine, e.sigma, e.alpha
            );
        }
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let solved = report.status == Status::Solved;
    write(
        &out.join(format!("{name}.ours.json")),
        &json!({
            "cost": report.cost,
            "iterations": report.iterations,
            "solved": solved,
            "states": qp.states().iter().map(|x| x.iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>(),
            "controls": qp.controls().iter().map(|u| u.iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>(),
        }),
    );
    println!(
        "{name}: {:?} in {} iterations, cost {:.12e}, median {:.1} us over {} solves",
        report.status,
        report.iterations,
        report.cost,
        median,
        times.len()
    );
    json!({"case": name, "nx": NX, "nu": NU, "nc": NC, "horizon": horizon, "seed": seed,
           "cost": report.cost, "iterations": report.iterations, "solved": solved, "time_us": median})
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let out = PathBuf::from(value("--out").unwrap_or_else(|| "out/qp_bench".into()));
    std::fs::create_dir_all(&out).expect("the output folder");
    let quick = args.iter().any(|a| a == "--quick");
    let reps: usize = value("--reps")
        .map(|v| v.parse().expect("--reps takes an integer"))
        .unwrap_or(if quick { 3 } else { 21 });
    let mut cases = vec![
        case::<12, 4, 4>(&out, "ocp_T100", 1, 100, reps),
        case::<12, 4, 4>(
            &out,
            "ocp_T1000",
            1,
            1000,
            reps.min(if quick { 3 } else { 11 }),
        ),
    ];
    for seed in 1..=3 {
        cases.push(case::<4, 2, 2>(
            &out,
            &format!("fixture_seed{seed}"),
            seed,
            20,
            3,
        ));
    }
    println!("OURS {}", json!({"cases": cases}));
}
