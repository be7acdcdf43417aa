//! Seed 002's rocket orbit injection as Bryson & Ho's maximum-radius orbit transfer: from a
//! circular orbit of radius 1, thrust `F = 0.1405` for `tf = 3.32` (mass flow 0.0749, mu = 1)
//! in the direction `phi` that leaves the rocket on the largest circular orbit at `tf`. The
//! model (RK4, N = 100) is `costate_examples::models::rocket`; the objective is the terminal
//! cost `-r`, with no running cost, and the circular-orbit conditions `w_T = 0`,
//! `v_T = sqrt(mu / r_T)` are a terminal constraint handled by the augmented Lagrangian of
//! `costate::ddp::constrained`.
//!
//! Solved twice from tangential thrust (`phi = 0`):
//!
//! - **DDP** inside the augmented Lagrangian converges in 13 outer iterations (42 DDP
//!   iterations in all, about 20 ms in release) to `r_T = 1.525253`: Bryson & Ho's 1.525,
//!   and within 2e-11 of CasADi + Ipopt's optimum of the same discretisation
//!   (`scripts/rocket_casadi.py`, pinned by `examples/tests/rocket.rs`), with the terminal
//!   conditions met to 1e-10.
//! - **Gauss-Newton iLQR** in the same loop stalls. With no running cost its `Q_uu` is
//!   `F_u' V_xx F_u` alone, where `V_xx` carries only the penalty's `rho c_x' c_x` from the
//!   final knot (rank 2; `lf = -r` has no curvature) propagated back through `F_x`: the
//!   co-state-weighted curvature of the dynamics, on which this optimum rests, is missing,
//!   so the local model is poor and the steps are small. Each inner solve ends at its
//!   iteration limit, the violation stalls and the penalty grows: allowed 500 iterations per
//!   inner solve, it ends `Infeasible` (the penalty at its maximum, 1e10) after 15 outer and
//!   3,733 inner iterations at `r_T = 1.36`, violation 1e-4. DDP's second-order term (the
//!   Hessian of `V_x' F`: gravity, the centripetal terms and the thrust direction weighted by
//!   the co-state) supplies that curvature. The example caps iLQR at 8 outer iterations of
//!   100 inner ones and prints where it got.
//!
//! Writes out/rocket/trajectory.csv (DDP), trajectory_ilqr.csv and rocket.png (the thrust
//! angle unwrapped to a continuous branch: only `phi` modulo `2 pi` matters).

use costate::ddp::{AlSolution, AlSolver, OuterIterationLog, Problem, WarmStart};
use costate::model::Unconstrained;
use costate::nalgebra::SVector;
use costate_examples::models::rocket;
use costate_examples::models::rocket_orbit::{
    CircularOrbit, DT, HORIZON, OrbitTransfer, R_FINAL_IPOPT, R_FINAL_LITERATURE, Transfer,
    continuous_angles, options,
};
use costate_examples::ocp::{solve_result, write_trajectory};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line};
use serde_json::json;

fn print_outer(title: &str, t: &Transfer) {
    println!("{title}");
    println!("{}", OuterIterationLog::HEADER);
    for line in t.solver.log() {
        println!("{line}");
    }
    let s: &AlSolution = &t.solution;
    println!(
        "{:?} after {} outer / {} inner iterations: r_T = {:.9}, violation {:.2e}, rho {:.0e}, {:.1} ms\n",
        s.status,
        s.outer_iterations,
        s.iterations,
        t.r_final(),
        s.violation,
        s.penalty,
        t.solve_ms
    );
}

fn series(t: &Transfer, k: usize) -> Vec<(f64, f64)> {
    let xs = t.solver.solver().states();
    xs.iter()
        .enumerate()
        .map(|(i, x)| (i as f64 * DT, x[k]))
        .collect()
}

fn unwrapped(t: &Transfer) -> Vec<SVector<f64, 1>> {
    continuous_angles(t.solver.solver().controls())
}

fn thrust_angle(t: &Transfer) -> Vec<(f64, f64)> {
    unwrapped(t)
        .iter()
        .enumerate()
        .map(|(i, u)| (i as f64 * DT, u[0]))
        .collect()
}

fn main() -> Result<(), ExampleError> {
    // the model, a zero running cost, the start and tangential thrust as the first guess
    let transfer = OrbitTransfer::default();
    // the objective is the final radius; the circular orbit is a terminal equality
    let problem = Problem::new(&transfer.model, &transfer.none, &rocket::FinalRadius)
        .with_constraints(&Unconstrained, &CircularOrbit);
    let (x0, warm) = (&transfer.x0, WarmStart::Controls(&transfer.guess));
    // the augmented Lagrangian around DDP, timed
    let ddp = Transfer::timed(AlSolver::new(HORIZON), |solver| {
        solver.ddp(&problem, x0, warm, &options(true))
    })?;
    // the same loop around Gauss-Newton iLQR, capped
    let ilqr = Transfer::timed(AlSolver::new(HORIZON), |solver| {
        solver.ilqr(&problem, x0, warm, &options(false))
    })?;
    print_outer("augmented Lagrangian around DDP:", &ddp);
    print_outer(
        "augmented Lagrangian around Gauss-Newton iLQR (capped):",
        &ilqr,
    );
    println!(
        "r_T: DDP {:.9}, Ipopt (same discretisation) {R_FINAL_IPOPT:.9}, Bryson & Ho {R_FINAL_LITERATURE}, iLQR (capped) {:.6}",
        ddp.r_final(),
        ilqr.r_final()
    );

    let dir = out_dir("rocket")?;
    for (t, name) in [(&ddp, "trajectory.csv"), (&ilqr, "trajectory_ilqr.csv")] {
        let states = t.solver.solver().states();
        write_trajectory::<rocket::Model, 4, 1>(&dir.join(name), DT, states, &unwrapped(t))?;
    }
    let mut curves: Vec<Series> = ["r", "w", "v", "m"]
        .iter()
        .enumerate()
        .map(|(k, name)| Series::new(format!("{name} (DDP)"), series(&ddp, k)))
        .collect();
    curves.push(Series::new("phi, rad (DDP)", thrust_angle(&ddp)));
    curves.push(Series::dashed("r (iLQR, capped)", series(&ilqr, 0)));
    curves.push(Series::dashed(
        "phi, rad (iLQR, capped)",
        thrust_angle(&ilqr),
    ));
    line_plot(
        &dir.join("rocket.png"),
        "Max-radius orbit transfer (Bryson & Ho): F = 0.1405, mdot = 0.0749, tf = 3.32, N = 100 RK4",
        "t",
        "state, thrust angle",
        &curves,
    )?;

    let xt: SVector<f64, 4> = ddp.solver.solver().states()[HORIZON];
    let s = &ddp.solution;
    let mut result = solve_result(&s.inner, &xt, ddp.solve_ms);
    result.insert("cost".into(), json!(s.cost));
    result.insert("iterations".into(), json!(s.iterations));
    result.insert("converged".into(), json!(s.converged()));
    result.insert("r_final".into(), json!(ddp.r_final()));
    result.insert("violation".into(), json!(s.violation));
    result.insert("outer_iterations".into(), json!(s.outer_iterations));
    result.insert("penalty".into(), json!(s.penalty));
    result.insert("r_final_ipopt".into(), json!(R_FINAL_IPOPT));
    result.insert("r_final_literature".into(), json!(R_FINAL_LITERATURE));
    let i = &ilqr.solution;
    result.insert("ilqr_r_final".into(), json!(ilqr.r_final()));
    result.insert("ilqr_violation".into(), json!(i.violation));
    result.insert("ilqr_iterations".into(), json!(i.iterations));
    result.insert("ilqr_outer_iterations".into(), json!(i.outer_iterations));
    result.insert("ilqr_converged".into(), json!(i.converged()));
    result.insert("ilqr_status".into(), json!(format!("{:?}", i.status)));
    result.insert("ilqr_solve_ms".into(), json!(ilqr.solve_ms));
    result_line(&result.into());
    Ok(())
}
