//! Times our side of the Crocoddyl comparison the way `peers/crocoddyl_bench.py` times
//! Crocoddyl's: on one thread, every timed solve from the same start, repeated for about 1 s
//! (3 warm-up solves, 30 to 3000 repetitions), the median in microseconds; with Crocoddyl's
//! stopping rule (`crocoddyl_stopping`), so both sides run the same number of backward passes;
//! the time per iteration is the median solve over the iterations in Crocoddyl's count, and
//! the phases are timed at the optimum.
//!
//! ```text
//! cargo run --release -p costate-examples --bin peer_crocoddyl [-- --quick]
//! ```
//!
//! `--quick` repeats each case at most 10 times (a smoke test: the timings mean nothing);
//! `--only NAME` runs the cases whose name contains `NAME` (for a profiler).
//! Prints one line per case and, last, `OURS {json}` with every figure. A binary rather than
//! an example, so CI (which runs every example) does not spend its time here;
//! `scripts/compare_crocoddyl.py` runs it beside Crocoddyl and prints the table.
//!
//! Phases, at the optimum `(xs, us)` with its gains:
//! - `derivatives`: `linearize` and the cost derivatives at every knot (Crocoddyl's `calcDiff`),
//!   as the solver's sweep does it: constant Jacobians and cost Hessians (`constant_jacobians`,
//!   `constant_hessians`) written at the first knot only, the gradients at every knot;
//! - `forward`: one closed-loop rollout `u = u_t + k_t + K_t (x - x_t)` with the stage costs
//!   (Crocoddyl's `forwardPass(1)`), written here as the solver's forward pass does it;
//! - `one_pass`: a solve with `max_iterations = 0` started at the optimum: the argument
//!   checks, the cost, the derivatives and one backward pass;
//! - `backward` = `one_pass - derivatives - cost` (by difference: the solver does not expose
//!   its backward pass alone), so it is an estimate, noisier than the others.

use std::hint::black_box;
use std::time::Instant;

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::model::{
    SecondOrderDynamics, StageCost, StageDerivatives, TerminalCost, TerminalDerivatives,
};
use costate::nalgebra::{SMatrix, SVector};
use costate_examples::ExampleError;
use costate_examples::crocoddyl::{
    arm2_problem, crocoddyl_count, crocoddyl_stopping, lqr_problem, unicycle_problem,
};
use costate_examples::models::{arm2, unicycle};
use costate_examples::ocp::Method;
use serde_json::{Map, Value, json};

/// The repetition schedule of `peer_io.bench`.
#[derive(Clone, Copy)]
struct Schedule {
    target_s: f64,
    min_reps: usize,
    max_reps: usize,
    warmup: usize,
}

const FULL: Schedule = Schedule {
    target_s: 1.0,
    min_reps: 30,
    max_reps: 3000,
    warmup: 3,
};

const QUICK: Schedule = Schedule {
    target_s: 0.02,
    min_reps: 1,
    max_reps: 10,
    warmup: 1,
};

/// Times `f` as `peer_io.bench` does: warm up, estimate from one call, repeat for about
/// `target_s`; statistics in microseconds.
fn bench(s: Schedule, mut f: impl FnMut()) -> Value {
    for _ in 0..s.warmup {
        f();
    }
    let t0 = Instant::now();
    f();
    let est = t0.elapsed().as_secs_f64().max(1e-7);
    let n = ((s.target_s / est).ceil() as usize).clamp(s.min_reps, s.max_reps);
    let mut ts: Vec<f64> = (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    let median = if n % 2 == 1 {
        ts[n / 2]
    } else {
        0.5 * (ts[n / 2 - 1] + ts[n / 2])
    };
    json!({"median_us": median, "min_us": ts[0], "p10_us": ts[n / 10],
           "p90_us": ts[(9 * n) / 10], "n": n})
}

fn median(v: &Value) -> f64 {
    v["median_us"].as_f64().unwrap_or(f64::NAN)
}

/// Both methods on one problem: the solve, its figures and its phases.
fn case<M, C, T, const NX: usize, const NU: usize>(
    name: &str,
    problem: &Problem<'_, M, C, T, NU>,
    x0: &SVector<f64, NX>,
    warm: WarmStart<'_, NX, NU>,
    horizon: usize,
    schedule: Schedule,
) -> Result<Value, ExampleError>
where
    M: SecondOrderDynamics<NX, NU>,
    C: StageCost<NX, NU>,
    T: TerminalCost<NX>,
{
    let options = crocoddyl_stopping();
    let mut solver = Solver::<NX, NU>::new(horizon);
    let mut probe = Solver::<NX, NU>::new(horizon);
    let one_pass_options = Options {
        max_iterations: 0,
        ..options
    };
    let mut out = Map::new();
    for method in Method::BOTH {
        let sol = solver.solve(method, problem, x0, warm, &options)?;
        let solve = bench(schedule, || {
            black_box(solver.solve(method, problem, x0, warm, &options)).ok();
        });
        let repeat = solver.solve(method, problem, x0, warm, &options)?;
        let (xs, us) = (solver.states().to_vec(), solver.controls().to_vec());
        let (gains, ks) = (solver.gains().to_vec(), solver.feedforwards().to_vec());

        let mut fx = vec![SMatrix::<f64, NX, NX>::zeros(); horizon];
        let mut fu = vec![SMatrix::<f64, NX, NU>::zeros(); horizon];
        let mut stage = vec![StageDerivatives::<NX, NU>::default(); horizon];
        let mut terminal = TerminalDerivatives::<NX>::default();
        let (shared_jacobians, shared_hessians) = (
            problem.dynamics.constant_jacobians(),
            problem.cost.constant_hessians(),
        );
        let derivatives = bench(schedule, || {
            for t in 0..horizon {
                // at the optimum the trajectory is a rollout: no gaps, so no step where the
                // Jacobians are shared
                if t == 0 || !shared_jacobians {
                    black_box(
                        problem
                            .dynamics
                            .linearize(&xs[t], &us[t], &mut fx[t], &mut fu[t]),
                    );
                }
                if t == 0 || !shared_hessians {
                    black_box(problem.cost.derivatives(t, &xs[t], &us[t], &mut stage[t]));
                } else {
                    black_box(problem.cost.gradient(t, &xs[t], &us[t], &mut stage[t]));
                }
            }
            black_box(problem.terminal.derivatives(&xs[horizon], &mut terminal));
        });
        let cost = bench(schedule, || {
            let mut c = 0.0;
            for t in 0..horizon {
                c += problem.cost.value(t, &xs[t], &us[t]);
            }
            black_box(c + problem.terminal.value(&xs[horizon]));
        });
        let mut xs_try = xs.clone();
        let forward = bench(schedule, || {
            let mut c = 0.0;
            xs_try[0] = *x0;
            for t in 0..horizon {
                let u = us[t] + ks[t] + gains[t] * (xs_try[t] - xs[t]);
                c += problem.cost.value(t, &xs_try[t], &u);
                xs_try[t + 1] = problem.dynamics.step(&xs_try[t], &u);
            }
            black_box(c + problem.terminal.value(&xs_try[horizon]));
        });
        let at_optimum = WarmStart::Trajectory {
            states: &xs,
            controls: &us,
        };
        let one_pass = bench(schedule, || {
            black_box(probe.solve(method, problem, x0, at_optimum, &one_pass_options)).ok();
        });
        let iters = crocoddyl_count(&sol);
        let per_iter = median(&solve) / iters as f64;
        let backward = median(&one_pass) - median(&derivatives) - median(&cost);
        println!(
            "[ours] {name:22} {:4} conv={} iters={iters} cost={:.15} solve={:.1} us per-iter={:.1} us \
             derivs={:.1} us bwd~{:.1} us fwd={:.1} us",
            method.name(),
            sol.converged(),
            sol.cost,
            median(&solve),
            per_iter,
            median(&derivatives),
            backward,
            median(&forward),
        );
        out.insert(
            method.name().into(),
            json!({
                "converged": sol.converged(),
                "steps": sol.iterations,
                "iters": iters,
                "cost": sol.cost,
                "timed_solves_repeat_reference": repeat == sol,
                "solve": solve,
                "per_iter_us": per_iter,
                "phases_at_solution": {
                    "derivatives": derivatives,
                    "cost": cost,
                    "forward": forward,
                    "one_pass": one_pass,
                    "backward_estimate_us": backward,
                },
                "horizon": horizon,
                "nx": NX,
                "nu": NU,
            }),
        );
    }
    Ok(Value::Object(out))
}

/// The nalgebra operations of one knot of the backward pass (`costate::ddp`'s `backward`,
/// iLQR, no bounds) at `(NX, NU)`, each timed alone over batches of 1000 calls: where the
/// backward pass's time goes, as a sum of its parts, in nanoseconds per knot.
fn backward_kernels<const NX: usize, const NU: usize>(s: Schedule) -> Value {
    const BATCH: usize = 1000;
    // fixed, well-conditioned data; black_box keeps the compiler from folding it
    let entry = |i: usize, j: usize| ((i * 7 + j * 13) % 17) as f64 / 17.0 - 0.5;
    let fx = SMatrix::<f64, NX, NX>::from_fn(entry) * 0.2 + SMatrix::identity();
    let fu = SMatrix::<f64, NX, NU>::from_fn(entry) * 0.1;
    let vxx = fx.tr_mul(&fx) + SMatrix::<f64, NX, NX>::identity();
    let vx = SVector::<f64, NX>::from_fn(|i, _| entry(i, 3));
    let vxx_fx = vxx * fx;
    let vxx_fu = vxx * fu;
    let qux = fu.tr_mul(&vxx_fx);
    let quu = fu.tr_mul(&vxx_fu) + SMatrix::<f64, NU, NU>::identity();
    let qu = fu.tr_mul(&vx);
    let chol = costate::nalgebra::Cholesky::new(quu).expect("positive definite by construction");
    let (k, gain) = (-chol.solve(&qu), -chol.solve(&qux));
    let qxx = fx.tr_mul(&vxx_fx);
    let mut out = Map::new();
    let mut total = 0.0;
    let mut time = |name: &str, f: &mut dyn FnMut()| {
        let ns = median(&bench(s, || {
            for _ in 0..BATCH {
                f();
            }
        })) * 1e3
            / BATCH as f64;
        total += ns;
        out.insert(name.into(), json!(ns));
    };
    use std::hint::black_box as b;
    time("Vxx Fx", &mut || {
        b(b(&vxx) * b(&fx));
    });
    time("Fx' (Vxx Fx)", &mut || {
        b(b(&fx).tr_mul(b(&vxx_fx)));
    });
    time("Vxx Fu", &mut || {
        b(b(&vxx) * b(&fu));
    });
    time("Fu' (Vxx Fx)", &mut || {
        b(b(&fu).tr_mul(b(&vxx_fx)));
    });
    time("Fu' (Vxx Fu)", &mut || {
        b(b(&fu).tr_mul(b(&vxx_fu)));
    });
    time("Fx' v, Fu' v", &mut || {
        b(b(&fx).tr_mul(b(&vx)));
        b(b(&fu).tr_mul(b(&vx)));
    });
    time("Cholesky of Q_uu", &mut || {
        b(costate::nalgebra::Cholesky::new(*b(&quu)));
    });
    time("k, K by the factor", &mut || {
        b(-b(&chol).solve(b(&qu)));
        b(-b(&chol).solve(b(&qux)));
    });
    time("V_x", &mut || {
        b(b(&vx) + b(&gain).tr_mul(&(b(&quu) * b(&k) + b(&qu))) + b(&qux).tr_mul(b(&k)));
    });
    time("V_xx", &mut || {
        let qux_k = b(&qux).tr_mul(b(&gain));
        let v = b(&qxx) + b(&gain).tr_mul(&(b(&quu) * b(&gain))) + qux_k + qux_k.transpose();
        b((v + v.transpose()) * 0.5);
    });
    time("finiteness of V_x, V_xx", &mut || {
        b(b(&vx).iter().all(|v| v.is_finite()) && b(&vxx).iter().all(|v| v.is_finite()));
    });
    out.insert("sum".into(), json!(total));
    Value::Object(out)
}

fn main() -> Result<(), ExampleError> {
    let quick = std::env::args().any(|a| a == "--quick");
    let schedule = if quick { QUICK } else { FULL };
    let args: Vec<String> = std::env::args().collect();
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .map_or("", String::as_str);
    let mut cases = Map::new();

    let lqr = lqr_problem::Lqr::load()?;
    for horizon in lqr_problem::HORIZONS {
        let (xs, us) = lqr.warm_start(horizon);
        let warm = WarmStart::Trajectory {
            states: &xs,
            controls: &us,
        };
        let name = format!("lqr_nx12_nu4_T{horizon}");
        if !name.contains(only) {
            continue;
        }
        let v = case(&name, &lqr.problem(), &lqr.x0, warm, horizon, schedule)?;
        cases.insert(name, v);
    }

    let (model, weights) = (unicycle::Model, unicycle::Weights::default());
    for horizon in unicycle_problem::HORIZONS {
        let us = unicycle_problem::warm_start(horizon);
        let name = format!("unicycle_T{horizon}");
        if !name.contains(only) {
            continue;
        }
        let v = case(
            &name,
            &Problem::new(
                &model,
                &unicycle::Running::new(weights),
                &unicycle::Terminal::new(weights),
            ),
            &SVector::from(unicycle_problem::X0),
            WarmStart::Controls(&us),
            horizon,
            schedule,
        )?;
        cases.insert(name, v);
    }

    let (model, swing) = (arm2::Model, arm2::Swing::default());
    let us = arm2_problem::warm_start(arm2_problem::HORIZON);
    let name = "arm2_T100_gravity_comp".to_string();
    if name.contains(only) {
        let v = case(
            &name,
            &Problem::new(
                &model,
                &arm2::Running::new(swing),
                &arm2::Terminal::new(swing),
            ),
            &SVector::from(arm2_problem::X0),
            WarmStart::Controls(&us),
            arm2_problem::HORIZON,
            schedule,
        )?;
        cases.insert(name, v);
    }

    let kernels = backward_kernels::<{ lqr_problem::NX }, { lqr_problem::NU }>(Schedule {
        target_s: schedule.target_s / 5.0,
        ..schedule
    });
    println!("[ours] backward pass at nx = 12, nu = 4, kernel by kernel (ns per knot): {kernels}");

    let doc = json!({
        "side": "costate",
        "quick": quick,
        "build": {
            "debug_assertions": cfg!(debug_assertions),
            "avx2": cfg!(target_feature = "avx2"),
            "fma": cfg!(target_feature = "fma"),
        },
        "threads": 1,
        "cases": cases,
        "backward_kernels_nx12_nu4_ns": kernels,
    });
    println!("OURS {doc}");
    Ok(())
}
