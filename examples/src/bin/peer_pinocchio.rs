//! Times our side of the Pinocchio comparison (`scripts/compare_pinocchio.py`): per call, on
//! one thread, the forward dynamics of the Panda and the UR5 declared from their URDFs
//! (`Ode::rate`: `(v, qdd)`, `qdd` by the emitted CRBA + `L D L'`) against Pinocchio's `aba`,
//! and its Jacobians (`Ode::rate_jacobians`: `d(v, qdd) / d(q, v)` and `/ d tau`) against
//! `computeABADerivatives` (`ddq_dq`, `ddq_dv`, `Minv`), at the 20 states of the committed
//! fixtures (`codegen/tests/fixtures/robots/<robot>.json`) that `peers/pinocchio_bench.py`
//! times Pinocchio at.
//!
//! ```text
//! cargo run --release -p costate-examples --bin peer_pinocchio [-- --quick]
//! ```
//!
//! Each figure: 7 rounds (after one untimed) of the 20 states called in turn until about
//! 0.1 s has passed, the median round's time per call in nanoseconds. Before timing, the rate
//! is checked against the fixture's `aba` (the largest difference is printed; the Panda's URDF
//! has joint damping 0.003 N m s / rad, which our rate applies and Pinocchio's `aba` does not,
//! so its difference is that term through `M^-1`, about 0.85). Prints one line
//! per robot and, last, `OURS {json}`. A binary rather than an example, so CI does not spend
//! its time here.

use std::hint::black_box;
use std::time::Instant;

use costate::model::ode::Ode;
use costate::nalgebra::{SMatrix, SVector};
use costate_examples::ExampleError;
use costate_examples::models::{panda, ur5};
use serde_json::{Map, Value, json};

/// One fixture state: `x` (positions then velocities), `u` (`tau`) and Pinocchio's `aba` there.
type Point<const NX: usize, const NU: usize> = (SVector<f64, NX>, SVector<f64, NU>, Vec<f64>);

/// The fixture's states as `(x, u)`: positions then velocities, and `tau`; with its `aba`.
fn states<const NX: usize, const NU: usize>(
    robot: &str,
) -> Result<Vec<Point<NX, NU>>, ExampleError> {
    let path = format!(
        "{}/../codegen/tests/fixtures/robots/{robot}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path)?;
    let fixture: Value =
        serde_json::from_str(&text).map_err(|e| ExampleError::Fixture(format!("{path}: {e}")))?;
    let floats = |v: &Value| -> Vec<f64> {
        v.as_array()
            .map(|a| a.iter().filter_map(Value::as_f64).collect())
            .unwrap_or_default()
    };
    let all = fixture["states"].as_array().cloned().unwrap_or_default();
    if all.is_empty() {
        return Err(ExampleError::Fixture(format!("{path}: no states")));
    }
    Ok(all
        .iter()
        .map(|s| {
            let x: Vec<f64> = floats(&s["q"]).into_iter().chain(floats(&s["v"])).collect();
            (
                SVector::from_column_slice(&x),
                SVector::from_column_slice(&floats(&s["tau"])),
                floats(&s["aba"]),
            )
        })
        .collect())
}

/// The median over rounds of the time per call (ns) of `f` over `points`, each round about
/// `budget_s` long.
fn per_call_ns<P>(points: &[P], budget_s: f64, mut f: impl FnMut(&P)) -> f64 {
    let mut round = |calls: usize| {
        let start = Instant::now();
        for k in 0..calls {
            f(&points[k % points.len()]);
        }
        start.elapsed().as_secs_f64()
    };
    // size the round: calls for about budget_s
    let probe = points.len() * 10;
    let calls = ((budget_s / round(probe).max(1e-9)) * probe as f64).max(probe as f64) as usize;
    let mut times: Vec<f64> = (0..7).map(|_| round(calls) / calls as f64 * 1e9).collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn robot<M: Ode<NX, NU>, const NX: usize, const NU: usize>(
    name: &str,
    model: &M,
    budget_s: f64,
) -> Result<Value, ExampleError> {
    let points = states::<NX, NU>(name)?;
    let n = NX / 2;
    let mut worst = 0.0f64;
    for (x, u, aba) in &points {
        let rate = model.rate(x, u);
        for i in 0..n {
            worst = worst.max((rate[n + i] - aba[i]).abs());
        }
    }
    let rate_ns = per_call_ns(&points, budget_s, |(x, u, _)| {
        black_box(model.rate(black_box(x), black_box(u)));
    });
    let (mut fx, mut fu) = (
        SMatrix::<f64, NX, NX>::zeros(),
        SMatrix::<f64, NX, NU>::zeros(),
    );
    let jacobians_ns = per_call_ns(&points, budget_s, |(x, u, _)| {
        black_box(model.rate_jacobians(black_box(x), black_box(u), &mut fx, &mut fu));
        black_box((&fx, &fu));
    });
    println!(
        "{name}: forward dynamics {rate_ns:.0} ns, with Jacobians {jacobians_ns:.0} ns per call; rate vs Pinocchio's aba: {worst:.1e}"
    );
    Ok(json!({
        "dof": n,
        "states": points.len(),
        "aba_ns": rate_ns,
        "aba_derivatives_ns": jacobians_ns,
        "max_abs_diff_vs_pinocchio_aba": worst,
    }))
}

fn main() -> Result<(), ExampleError> {
    let quick = std::env::args().any(|a| a == "--quick");
    let budget_s = if quick { 0.005 } else { 0.1 };
    let mut out = Map::new();
    out.insert(
        "panda".into(),
        robot::<_, 14, 7>("panda", &panda::Panda::default(), budget_s)?,
    );
    out.insert(
        "ur5".into(),
        robot::<_, 12, 6>("ur5", &ur5::Ur5::default(), budget_s)?,
    );
    println!("OURS {}", Value::Object(out));
    Ok(())
}
