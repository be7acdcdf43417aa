//! The `arm2` example's problem against Crocoddyl 3.2.1 with Pinocchio 4.0.0
//! (`shared/peers/crocoddyl/two_link.py`): the model is Crocoddyl's semi-implicit Euler step of
//! the closed form (its controls rolled through our model give its states), and DDP and iLQR
//! reach its optimal cost to 1e-6 relative in its iterations within one.

use costate::ddp::{Options, Solver};
use costate::model::{Dynamics, StageCost, TerminalCost, check};
use costate::nalgebra::{SMatrix, SVector};
use costate_examples::crocoddyl::{
    arm2_problem, crocoddyl_count, crocoddyl_solver, crocoddyl_stopping, reference_trajectory,
};
use costate_examples::models::arm2;
use costate_examples::ocp::Method;

/// `two_link_model.py`'s closed form, solved by LU rather than the model's written-out
/// inverse, stepped as `IntegratedActionModelEuler` documents: `qd+ = qd + dt qdd`,
/// `q+ = q + dt qd+`.
fn crocoddyl_euler_step(x: &SVector<f64, 4>, u: &SVector<f64, 2>) -> SVector<f64, 4> {
    let (q, qd) = ([x[0], x[1]], [x[2], x[3]]);
    let (c2, s2) = (q[1].cos(), q[1].sin());
    let m = SMatrix::<f64, 2, 2>::new(3.0 + 2.0 * c2, 1.0 + c2, 1.0 + c2, 1.0);
    let h = s2;
    let c = SMatrix::<f64, 2, 2>::new(-h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], 0.0);
    let g = arm2_problem::gravity_torque(q);
    let qdd = m.lu().solve(&(u - c * SVector::from(qd) - g)).unwrap();
    let dt = arm2::DT;
    let qd_next = SVector::from(qd) + dt * qdd;
    SVector::from([
        q[0] + dt * qd_next[0],
        q[1] + dt * qd_next[1],
        qd_next[0],
        qd_next[1],
    ])
}

#[test]
fn the_step_is_crocoddyls_semi_implicit_euler() {
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = |scale: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        scale * ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    };
    for _ in 0..200 {
        let pi = std::f64::consts::PI;
        let x = SVector::from([uniform(pi), uniform(pi), uniform(10.0), uniform(10.0)]);
        let u = SVector::from([uniform(50.0), uniform(50.0)]);
        let (ours, theirs) = (arm2::Model.step(&x, &u), crocoddyl_euler_step(&x, &u));
        assert!(
            (ours - theirs).amax() < 1e-12,
            "{x} {u}: {ours} vs {theirs}"
        );
    }
}

#[test]
fn crocoddyl_controls_rolled_through_the_model_give_its_states_and_cost() {
    let croc = reference_trajectory::<4, 2>("arm2_T100").unwrap();
    let mut x = SVector::from(arm2_problem::X0);
    let swing = arm2::Swing::default();
    let mut cost = 0.0;
    let mut dev: f64 = 0.0;
    for (t, u) in croc.controls.iter().enumerate() {
        dev = dev.max((x - croc.states[t]).amax());
        cost += StageCost::value(&arm2::Running::new(swing), t, &x, u);
        x = arm2::Model.step(&x, u);
    }
    dev = dev.max((x - croc.states[arm2_problem::HORIZON]).amax());
    cost += TerminalCost::value(&arm2::Terminal::new(swing), &x);
    assert!(
        dev < 1e-12,
        "rollout deviates from Crocoddyl's states by {dev:e}"
    );
    assert!((cost - croc.cost).abs() < 1e-12 * croc.cost, "{cost}");
}

#[test]
fn derivatives_match_central_differences() {
    let opts = Default::default();
    let swing = arm2::Swing::default();
    for (x, u) in [
        ([0.3, -0.7, 1.1, -2.0], [20.0, -5.0]),
        ([1.5, 0.2, -0.4, 3.0], [-8.0, 12.0]),
    ] {
        let (x, u) = (SVector::from(x), SVector::from(u));
        check::dynamics(&arm2::Model, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        let lambda = SVector::from([0.4, -1.3, 0.8, 2.0]);
        check::second_order(&arm2::Model, &x, &u, &lambda, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::stage_cost(&arm2::Running::new(swing), 0, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::terminal_cost(&arm2::Terminal::new(swing), &x, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
    }
}

#[test]
fn ddp_and_ilqr_reach_crocoddyls_optimum() {
    let reference = arm2_problem::REFERENCE;
    let (xt_ref, u0_ref) = arm2_problem::REFERENCE_ENDPOINTS;
    let croc = reference_trajectory::<4, 2>("arm2_T100").unwrap();
    for (method, options) in [
        (Method::Ddp, Options::default()),
        (Method::Ilqr, Options::default()),
        (Method::Ddp, crocoddyl_stopping()),
        (Method::Ilqr, crocoddyl_stopping()),
    ] {
        let mut solver = Solver::<4, 2>::new(arm2_problem::HORIZON);
        let sol = arm2_problem::definition()
            .solve(&mut solver, method, &options)
            .unwrap();
        let what = format!("{} {options:?}: {sol:?}", method.name());
        assert!(sol.converged(), "{what}");
        let rel = (sol.cost - reference.cost).abs() / reference.cost;
        assert!(rel <= 1e-6, "{what}: relative cost difference {rel:e}");
        let xt = solver.states()[arm2_problem::HORIZON];
        assert!(
            (xt - SVector::from(xt_ref)).amax() < 1e-5,
            "{what}: x_T = {xt}"
        );
        let u0 = solver.controls()[0];
        assert!(
            (u0 - SVector::from(u0_ref)).amax() < 1e-2,
            "{what}: u_0 = {u0}"
        );
        let dev = solver
            .controls()
            .iter()
            .zip(&croc.controls)
            .map(|(a, b)| (a - b).amax())
            .fold(0.0, f64::max);
        assert!(
            dev < 1e-2,
            "{what}: controls differ from Crocoddyl's by {dev:e}"
        );
        // Crocoddyl's SolverDDP is first order: our iLQR is the same iteration, and with
        // Crocoddyl's stopping rule stops at the same backward pass. Our DDP adds the
        // second-order term, which far from the optimum (a co-state of about 1.6e3 from the
        // terminal weights) makes Q_uu indefinite: regularised, it needs about twice the
        // iterations to the same optimum.
        if method == Method::Ilqr && options == crocoddyl_stopping() {
            assert!(
                crocoddyl_count(&sol).abs_diff(reference.iterations) <= 1,
                "{what}: {} iterations in Crocoddyl's count, Crocoddyl {}",
                crocoddyl_count(&sol),
                reference.iterations
            );
        }
    }
}

/// With the rest of Crocoddyl's settings as well (its regularisation, moved by step length,
/// and its step lengths), our iLQR is Crocoddyl 3.2.1's `SolverDDP` iteration for iteration:
/// the same count, not one either side.
#[test]
fn with_crocoddyls_solver_settings_ilqr_is_its_solver_ddp() {
    let reference = arm2_problem::REFERENCE;
    let mut solver = Solver::<4, 2>::new(arm2_problem::HORIZON);
    let sol = arm2_problem::definition()
        .solve(&mut solver, Method::Ilqr, &crocoddyl_solver(200, None))
        .unwrap();
    assert!(sol.converged(), "{sol:?}");
    let rel = (sol.cost - reference.cost).abs() / reference.cost;
    assert!(rel <= 1e-6, "{sol:?}: relative cost difference {rel:e}");
    assert_eq!(crocoddyl_count(&sol), reference.iterations, "{sol:?}");
}
