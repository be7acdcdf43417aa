//! The cart-pole balanced by LQR: the DSL model's exact Jacobians of its discrete RK4 step at
//! the upright equilibrium (`linearize`, generated at compile time) give the infinite-horizon
//! gain by `lqr::dare`, and the gain balances the *nonlinear* model from a 0.3 rad tilt.
//!
//! Prints the gain and the closed-loop spectral radius of the linearisation, writes
//! `out/cartpole_lqr/closed_loop.csv` and `closed_loop.png`, and ends with `RESULT {json}`:
//! `settled` (every state within 1e-3 of upright after 8 s), `gain`, `spectral_radius`,
//! `final_state`, `max_force`.

use costate::lqr::fixed;
use costate::model::Dynamics;
use costate::nalgebra::{SMatrix, SVector};
use costate_examples::models::cartpole::{Cartpole, DT};
use costate_examples::problems::{UPRIGHT, cartpole_upright_weights};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use serde_json::json;

/// Steps simulated (8 s).
const STEPS: usize = 160;

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("cartpole_lqr")?;
    let model = Cartpole::default();
    // the DSL's exact Jacobians of the discrete RK4 step at the upright equilibrium
    let (mut fx, mut fu) = (SMatrix::<f64, 4, 4>::zeros(), SMatrix::<f64, 4, 1>::zeros());
    model.linearize(&SVector::from(UPRIGHT), &SVector::zeros(), &mut fx, &mut fu);
    let (q, r) = cartpole_upright_weights();
    let k = fixed::dare(&fx, &fu, &q, &r)?.k;
    let closed = fx + fu * k;
    let rho = closed
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    println!("LQR at the upright equilibrium: u = K (x - x*), K = {k}");
    println!("closed-loop spectral radius of the linearisation: {rho:.6}");

    let target = SVector::<f64, 4>::from(UPRIGHT);
    let mut x = target + SVector::from([0.0, -0.3, 0.0, 0.0]);
    let mut rows = Vec::new();
    println!("     t        p    theta        v    omega    force");
    for step in 0..=STEPS {
        let u = k * (x - target);
        if step % 10 == 0 {
            println!(
                "{:6.2} {:8.4} {:8.4} {:8.4} {:8.4} {:8.3}",
                step as f64 * DT,
                x[0],
                x[1],
                x[2],
                x[3],
                u[0]
            );
        }
        rows.push(vec![step as f64 * DT, x[0], x[1], x[2], x[3], u[0]]);
        if step < STEPS {
            x = model.step(&x, &u);
        }
    }
    write_csv(
        &dir.join("closed_loop.csv"),
        &["t", "p", "theta", "v", "omega", "force"],
        &rows,
    )?;
    let curve = |i: usize, scale: f64| -> Vec<(f64, f64)> {
        rows.iter()
            .map(|r| {
                (
                    r[0],
                    (r[i] - [0.0, 0.0, UPRIGHT[1], 0.0, 0.0, 0.0][i]) * scale,
                )
            })
            .collect()
    };
    line_plot(
        &dir.join("closed_loop.png"),
        "cart-pole, LQR from the DSL's Jacobians at upright, nonlinear model from a 0.3 rad tilt",
        "t (s)",
        "state, force",
        &[
            Series::new("tilt theta - pi (rad)", curve(2, 1.0)),
            Series::new("cart position (m)", curve(1, 1.0)),
            Series::new("force / 10 (N)", curve(5, 0.1)),
        ],
    )?;
    let max_force = rows.iter().map(|r| r[5].abs()).fold(0.0, f64::max);
    let settled = (x - target).amax() < 1e-3;
    result_line(&json!({
        "settled": settled,
        "gain": k.iter().copied().collect::<Vec<f64>>(),
        "spectral_radius": rho,
        "final_state": x.iter().copied().collect::<Vec<f64>>(),
        "max_force": max_force,
    }));
    Ok(())
}
