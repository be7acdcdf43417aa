//! Nonlinear HJB by value-function approximation and policy iteration (Abu-Khalaf & Lewis
//! 2005's least-squares form of Beard's Galerkin method) on the system of Vamvoudakis & Lewis
//! 2010 (Automatica 46, example 2, after Nevistic & Primbs 1996):
//!
//! `x1' = -x1 + x2`, `x2' = -x1/2 - x2 (1 - (cos 2x1 + 2)^2) / 2 + (cos 2x1 + 2) u`, Q = I, R = 1,
//! whose optimal value is `V* = x1^2 / 2 + x2^2` (u* = -(cos 2x1 + 2) x2; substituting into the
//! HJB gives zero identically, checked by `runtime/tests/hjb.rs` through the residual). The system
//! is [`costate::hjb::systems::VamvoudakisLewis`].
//!
//! Basis: all 12 monomials of degree 2 to 4 (exact gradients), samples: an 11 x 11 grid on
//! [-1, 1]^2, initial admissible policy u0 = -2 x2. Exact weights: (1/2, 0, 1, 0, ..., 0).
//! Writes the weight history and a closed-loop run from (1, -1) under the learned and the exact
//! policy to `out/hjb_nonlinear/`, then one `RESULT` line.

use costate::hjb::ControlAffine;
use costate::hjb::basis::Basis;
use costate::hjb::policy_iteration::{HjbPiOptions, control, policy_iteration};
use costate::hjb::systems::VamvoudakisLewis;
use costate_examples::models::vamvoudakis_lewis::{Model, Monomials};
use costate_examples::problems::{HJB_INPUT_COST, hjb_initial_policy, hjb_samples};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use nalgebra::{SVector, vector};

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("hjb_nonlinear")?;
    let (sys, basis, cost) = (Model, Monomials, HJB_INPUT_COST);
    let samples = hjb_samples();
    let options = HjbPiOptions::default();
    // from the admissible policy u0 = -2 x2, over the samples
    let s = policy_iteration(&sys, &basis, &cost, &samples, hjb_initial_policy, &options)?;
    // the basis's order: by degree, then by decreasing exponent of x1
    let names: Vec<String> = (2..=4)
        .flat_map(|d| (0..=d).rev().map(move |a| format!("x1^{a} x2^{}", d - a)))
        .collect();
    println!(
        "policy iteration, {} basis functions, {} samples:",
        basis.len(),
        samples.len()
    );
    for h in &s.history {
        println!(
            "  iteration {:>2}  max|dW| {:.3e}  HJB residual (rms) {:.3e}",
            h.iteration, h.w_change, h.hjb_residual
        );
    }
    let mut exact = vec![0.0; basis.len()];
    exact[0] = 0.5;
    exact[2] = 1.0;
    let max_err = s
        .weights
        .iter()
        .zip(&exact)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!("{:?} after {} iterations", s.status, s.iterations);
    for (k, n) in names.iter().enumerate() {
        println!(
            "  W[{k:>2}] {n:<10} {:>+.15e}   exact {:+.1}",
            s.weights[k], exact[k]
        );
    }
    println!("max |W - W*| = {max_err:.3e}");

    // closed loop from (1, -1), learned vs exact policy, RK4 h = 0.01 over 8 s
    let (mut phi, mut grad) = (
        vec![0.0; basis.len()],
        vec![SVector::<f64, 2>::zeros(); basis.len()],
    );
    let mut rows = vec![];
    let (mut xl, mut xe): (SVector<f64, 2>, SVector<f64, 2>) =
        (vector![1.0, -1.0], vector![1.0, -1.0]);
    let h = 0.01;
    for k in 0..=800 {
        let ul = control(&sys, &basis, &cost, &s.weights, &xl, &mut phi, &mut grad)?;
        let ue = VamvoudakisLewis.optimal_control(&xe);
        rows.push(vec![k as f64 * h, xl[0], xl[1], ul[0], xe[0], xe[1], ue]);
        let step = |x: SVector<f64, 2>, law: &mut dyn FnMut(&SVector<f64, 2>) -> f64| {
            let fx = |x: &SVector<f64, 2>, u: f64| sys.f(x) + sys.g(x) * vector![u];
            let k1 = fx(&x, law(&x));
            let x2 = x + 0.5 * h * k1;
            let k2 = fx(&x2, law(&x2));
            let x3 = x + 0.5 * h * k2;
            let k3 = fx(&x3, law(&x3));
            let x4 = x + h * k3;
            let k4 = fx(&x4, law(&x4));
            x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        };
        let w = s.weights.clone();
        xl = step(xl, &mut |x| {
            control(&sys, &basis, &cost, &w, x, &mut phi, &mut grad).map_or(f64::NAN, |u| u[0])
        });
        xe = step(xe, &mut |x| VamvoudakisLewis.optimal_control(x));
    }
    let traj_err = rows.iter().fold(0.0f64, |m, r| {
        m.max((r[1] - r[4]).abs()).max((r[2] - r[5]).abs())
    });
    println!("closed loop from (1, -1): max |x_learned - x_exact| over 8 s = {traj_err:.3e}");
    let hist: Vec<Vec<f64>> = s
        .history
        .iter()
        .map(|r| vec![r.iteration as f64, r.w_change, r.hjb_residual])
        .collect();
    write_csv(
        &dir.join("iterations.csv"),
        &["iteration", "max_dW", "hjb_residual"],
        &hist,
    )?;
    write_csv(
        &dir.join("closed_loop.csv"),
        &["t", "x1", "x2", "u", "x1_exact", "x2_exact", "u_exact"],
        &rows,
    )?;
    let col = |c: usize| rows.iter().map(|r| (r[0], r[c])).collect::<Vec<_>>();
    line_plot(
        &dir.join("closed_loop.png"),
        "Vamvoudakis-Lewis system, Q = I, R = 1: HJB policy iteration, closed loop from (1, -1)",
        "t [s]",
        "state / control",
        &[
            Series::new("x1 (learned V)", col(1)),
            Series::new("x2 (learned V)", col(2)),
            Series::new("u (learned V)", col(3)),
            Series::reference("x1 (exact V*)", col(4)),
            Series::reference("x2 (exact V*)", col(5)),
            Series::reference("u (exact V*)", col(6)),
        ],
    )?;
    result_line(&serde_json::json!({
        "weights": s.weights,
        "exact": exact,
        "max_err": max_err,
        "basis": names,
        "iterations": s.iterations,
        "closed_loop_max_state_err": traj_err,
    }));
    Ok(())
}
