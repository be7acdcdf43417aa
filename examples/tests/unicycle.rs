//! The `unicycle` example's problem against Crocoddyl 3.2.1 (`shared/peers/crocoddyl/unicycle.py`):
//! the same dynamics (its controls rolled through our model give its states), the same optimal
//! cost to 1e-9 relative, the same iterations within one (in its count), its `u_0` and `x_T`.

use costate::ddp::{Options, Solver};
use costate::model::{Dynamics, StageCost, TerminalCost, check};
use costate::nalgebra::SVector;
use costate_examples::crocoddyl::{
    crocoddyl_count, crocoddyl_solver, crocoddyl_stopping, reference_trajectory, unicycle_problem,
};
use costate_examples::models::unicycle;
use costate_examples::ocp::Method;

fn max_abs<const N: usize>(a: &[SVector<f64, N>], b: &[SVector<f64, N>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

#[test]
fn crocoddyl_controls_rolled_through_the_model_give_its_states_and_cost() {
    for horizon in unicycle_problem::HORIZONS {
        let croc = reference_trajectory::<3, 2>(&format!("unicycle_T{horizon}")).unwrap();
        let mut xs = vec![SVector::from(unicycle_problem::X0)];
        for u in &croc.controls {
            xs.push(unicycle::Model.step(xs.last().unwrap(), u));
        }
        // Crocoddyl's example_default start leaves x_0 = 0 until its first full step; the
        // optimum it returns is a rollout from x0
        assert!(max_abs(&xs, &croc.states) < 1e-12, "T = {horizon}");
        let w = unicycle::Weights::default();
        let cost: f64 = (0..horizon)
            .map(|t| StageCost::value(&unicycle::Running::new(w), t, &xs[t], &croc.controls[t]))
            .sum::<f64>()
            + TerminalCost::value(&unicycle::Terminal::new(w), &xs[horizon]);
        assert!(
            (cost - croc.cost).abs() <= 1e-12 * croc.cost,
            "T = {horizon}: {cost}"
        );
    }
}

#[test]
fn derivatives_match_central_differences() {
    let (x, u) = (SVector::from([0.3, -0.7, 1.1]), SVector::from([2.0, -0.5]));
    let opts = Default::default();
    check::dynamics(&unicycle::Model, &x, &u, &opts)
        .unwrap()
        .ensure(1e-7)
        .unwrap();
    let lambda = SVector::from([0.4, -1.3, 0.8]);
    check::second_order(&unicycle::Model, &x, &u, &lambda, &opts)
        .unwrap()
        .ensure(1e-7)
        .unwrap();
    let w = unicycle::Weights::default();
    check::stage_cost(&unicycle::Running::new(w), 0, &x, &u, &opts)
        .unwrap()
        .ensure(1e-7)
        .unwrap();
    check::terminal_cost(&unicycle::Terminal::new(w), &x, &opts)
        .unwrap()
        .ensure(1e-7)
        .unwrap();
}

#[test]
fn ddp_and_ilqr_reach_crocoddyls_optimum() {
    for horizon in unicycle_problem::HORIZONS {
        let reference = unicycle_problem::reference(horizon).unwrap();
        let (u0_ref, xt_ref) = unicycle_problem::reference_endpoints(horizon).unwrap();
        let croc = reference_trajectory::<3, 2>(&format!("unicycle_T{horizon}")).unwrap();
        for method in Method::BOTH {
            let mut solver = Solver::<3, 2>::new(horizon);
            let sol = unicycle_problem::definition(horizon)
                .solve(&mut solver, method, &Options::default())
                .unwrap();
            let what = format!("{} T = {horizon}: {sol:?}", method.name());
            assert!(sol.converged(), "{what}");
            let rel = (sol.cost - reference.cost).abs() / reference.cost;
            assert!(rel <= 1e-9, "{what}: relative cost difference {rel:e}");
            // Crocoddyl stops at an expected reduction of 1e-9, where its controls are
            // converged to a few 1e-6 (measured: u_0 within 1e-7, every u_t within 1.3e-6)
            let (u0, xt) = (solver.controls()[0], solver.states()[horizon]);
            assert!(
                (u0 - SVector::from(u0_ref)).amax() < 1e-6,
                "{what}: u_0 = {u0}"
            );
            assert!((xt[1] - xt_ref[1]).abs() < 1e-8, "{what}: x_T = {xt}");
            assert!(
                xt[0].abs() < 1e-7 && xt[2].abs() < 1e-7,
                "{what}: x_T = {xt}"
            );
            let dev = max_abs(solver.controls(), &croc.controls);
            assert!(
                dev < 1e-5,
                "{what}: controls differ from Crocoddyl's by {dev:e}"
            );
        }
    }
}

#[test]
fn with_crocoddyls_stopping_rule_ilqr_takes_its_iterations() {
    for horizon in unicycle_problem::HORIZONS {
        let reference = unicycle_problem::reference(horizon).unwrap();
        for method in Method::BOTH {
            let mut solver = Solver::<3, 2>::new(horizon);
            let sol = unicycle_problem::definition(horizon)
                .solve(&mut solver, method, &crocoddyl_stopping())
                .unwrap();
            let what = format!("{} T = {horizon}: {sol:?}", method.name());
            assert!(sol.converged(), "{what}");
            let rel = (sol.cost - reference.cost).abs() / reference.cost;
            assert!(rel <= 1e-9, "{what}: relative cost difference {rel:e}");
            // Crocoddyl's SolverDDP is first order: our iLQR is the same iteration. Our DDP
            // (the second-order term) takes its own path to the same optimum.
            if method == Method::Ilqr {
                assert!(
                    crocoddyl_count(&sol).abs_diff(reference.iterations) <= 1,
                    "{what}: {} iterations in Crocoddyl's count, Crocoddyl {}",
                    crocoddyl_count(&sol),
                    reference.iterations
                );
            }
        }
    }
}

/// With the rest of Crocoddyl's settings as well (its regularisation, moved by step length,
/// and its step lengths), our iLQR is Crocoddyl 3.2.1's `SolverDDP` iteration for iteration:
/// the same count, not one either side.
#[test]
fn with_crocoddyls_solver_settings_ilqr_is_its_solver_ddp() {
    for horizon in unicycle_problem::HORIZONS {
        let reference = unicycle_problem::reference(horizon).unwrap();
        let mut solver = Solver::<3, 2>::new(horizon);
        let sol = unicycle_problem::definition(horizon)
            .solve(&mut solver, Method::Ilqr, &crocoddyl_solver(200, None))
            .unwrap();
        let what = format!("T = {horizon}: {sol:?}");
        assert!(sol.converged(), "{what}");
        let rel = (sol.cost - reference.cost).abs() / reference.cost;
        assert!(rel <= 1e-9, "{what}: relative cost difference {rel:e}");
        assert_eq!(crocoddyl_count(&sol), reference.iterations, "{what}");
    }
}
