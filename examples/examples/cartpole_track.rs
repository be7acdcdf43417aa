//! The cart-pole swing-up of `examples/cartpole.rs` on a track, by multiple-shooting SQP: the
//! cart held within `|p| <= 0.5 m` (the unconstrained optimum runs it to -0.70 m) and the
//! force within `|u| <= 6 N` (it pushes 8.5 N), both bounds of the NLP, started from the
//! straight line of states from hanging down to upright (no rollout). `costate::sqp` with
//! the exact Lagrangian Hessian (the costs' Hessians and the model's generated
//! lambda-Hessian), each QP solved by `costate::qp`'s Riccati interior-point method.
//!
//! CasADi + Ipopt on the same multiple-shooting NLP from the same start
//! (`scripts/compare_sqp.py`, its peer side `peers/cartpole_track_ipopt.py`) ends at another
//! local optimum: 5.160811 against the SQP's 5.167561 (0.13 % apart; both KKT points, the
//! track and the force limit binding in both). Started from Ipopt's optimum the SQP stays
//! there (`examples/tests/cartpole_track.rs`). From hanging down at rest (the DDP example's
//! start) Ipopt reaches 2.405446, and this SQP stalls near it (2.40569 after 100 iterations,
//! violation 6e-6: short steps on the l1 merit, which wants a second-order correction).
//!
//! Prints the SQP iteration log, writes `out/cartpole_track/trajectory.csv` and
//! `swing_up.png`, and ends with `RESULT {json}`: `cost`, `iterations`, `converged`,
//! `violation` (the largest defect, bound or initial-state violation), `solve_ms` (the median
//! of repeated solves from the same guess), `qp_iterations`, `max_abs_p`, `max_abs_force`.

use std::time::Instant;

use costate::ddp::WarmStart;
use costate::nalgebra::SVector;
use costate::sqp::{Hessian, IterationLog, Options, Problem, Sqp};
use costate_examples::models::cartpole::{Cartpole, DT, Task};
use costate_examples::problems::CARTPOLE_HORIZON;
use costate_examples::sqp_problems::{SWING_UP_FORCE, SWING_UP_TRACK, cartpole_track};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("cartpole_track")?;
    // the swing-up's model and costs, the bounds and a straight-line first guess
    let swing = cartpole_track(Cartpole::default(), &Task::default());
    let ((x_lo, x_hi), (u_lo, u_hi)) = (swing.state_bounds, swing.control_bounds);
    let problem = Problem::new(&swing.model, &swing.running, &swing.terminal)
        .with_state_bounds(x_lo, x_hi)
        .with_control_bounds(u_lo, u_hi);
    // multiple shooting: the guess is a path, not a rollout
    let (states, controls) = (&swing.states, &swing.controls);
    let warm = WarmStart::Trajectory { states, controls };
    let x0 = SVector::<f64, 4>::zeros();
    let mut sqp = Sqp::<4, 1, 0>::new(CARTPOLE_HORIZON);
    let options = Options::default();
    let sol = sqp.solve(Hessian::Exact, &problem, &x0, warm, &options)?;
    println!(
        "cart-pole swing-up on a track |p| <= {SWING_UP_TRACK} m, |u| <= {SWING_UP_FORCE} N, by SQP"
    );
    println!("{}", IterationLog::HEADER);
    for line in sqp.log() {
        println!("{line}");
    }
    println!("{sol}");

    // the median of repeated solves (at least 5, for at most about a second)
    let quiet = Options {
        log: false,
        ..options
    };
    let mut times = Vec::new();
    let clock = Instant::now();
    while times.len() < 5 || (times.len() < 50 && clock.elapsed().as_secs_f64() < 1.0) {
        let start = Instant::now();
        let again = sqp.solve(Hessian::Exact, &problem, &x0, warm, &quiet)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        assert_eq!(
            again, sol,
            "a repeated solve from the same start took another path"
        );
    }
    times.sort_by(f64::total_cmp);
    let solve_ms = times[times.len() / 2];
    println!("median solve {solve_ms:.3} ms over {} solves", times.len());

    let (states, controls) = (sqp.states(), sqp.controls());
    let rows: Vec<Vec<f64>> = (0..=CARTPOLE_HORIZON)
        .map(|t| {
            let x = states[t];
            let u = controls.get(t).map_or(f64::NAN, |u| u[0]);
            vec![t as f64 * DT, x[0], x[1], x[2], x[3], u]
        })
        .collect();
    write_csv(
        &dir.join("trajectory.csv"),
        &["t", "p", "theta", "v", "omega", "force"],
        &rows,
    )?;
    let curve = |i: usize, scale: f64| -> Vec<(f64, f64)> {
        rows.iter()
            .filter(|r| r[i].is_finite())
            .map(|r| (r[0], r[i] * scale))
            .collect()
    };
    let end = CARTPOLE_HORIZON as f64 * DT;
    line_plot(
        &dir.join("swing_up.png"),
        "cart-pole swing-up on a track |p| <= 0.5 m, |u| <= 6 N (SQP)",
        "t (s)",
        "state, force",
        &[
            Series::new("pole angle (rad)", curve(2, 1.0)),
            Series::new("cart position (m)", curve(1, 1.0)),
            Series::new("force / 10 (N)", curve(5, 0.1)),
            Series::reference(
                "track -0.5 m",
                vec![(0.0, -SWING_UP_TRACK), (end, -SWING_UP_TRACK)],
            ),
        ],
    )?;
    let max_abs = |v: &mut dyn Iterator<Item = f64>| v.map(f64::abs).fold(0.0, f64::max);
    result_line(&json!({
        "cost": sol.cost,
        "iterations": sol.iterations,
        "converged": sol.converged(),
        "violation": sol.violation,
        "solve_ms": solve_ms,
        "qp_iterations": sol.qp_iterations,
        "max_abs_p": max_abs(&mut states.iter().map(|x| x[0])),
        "max_abs_force": max_abs(&mut controls.iter().map(|u| u[0])),
    }));
    Ok(())
}
