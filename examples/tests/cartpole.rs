//! The cart-pole swing-up of `examples/cartpole.rs` reaches the optimum that CasADi + Ipopt
//! find on the same problem (`scripts/compare_cartpole_ipopt.py`: CasADi 3.8.2, multiple
//! shooting, the same RK4 step, exact Hessians, tol 1e-8), by DDP and by iLQR.

use costate::ddp::{Options, Solver};
use costate::model::Dynamics;
use costate::nalgebra::SVector;
use costate_examples::models::cartpole::{Cartpole, Task};
use costate_examples::ocp::Method;
use costate_examples::problems::{CARTPOLE_HORIZON, cartpole_swing_up};

/// Ipopt's optimal cost (`scripts/compare_cartpole_ipopt.py`, 18 iterations).
const IPOPT_COST: f64 = 2.395367235598255;

#[test]
fn ddp_and_ilqr_reach_ipopts_optimum_upright() {
    let (model, task) = (Cartpole::default(), Task::default());
    let target = SVector::<f64, 4>::from(task.target);
    let options = Options {
        max_iterations: 500,
        ..Options::default()
    };
    let mut solver = Solver::<4, 1>::new(CARTPOLE_HORIZON);
    let mut iterations = Vec::new();
    for method in Method::BOTH {
        let sol = cartpole_swing_up(model, &task)
            .solve(&mut solver, method, &options)
            .unwrap();
        assert!(sol.converged(), "{method:?}: {sol:?}");
        let rel = (sol.cost - IPOPT_COST).abs() / IPOPT_COST;
        assert!(
            rel < 1e-8,
            "{method:?}: cost {} vs Ipopt {IPOPT_COST}",
            sol.cost
        );
        let x_final = solver.states()[CARTPOLE_HORIZON];
        assert!((x_final - target).amax() < 1e-2, "{method:?}: {x_final}");
        // the returned trajectory is a rollout of the returned controls
        let mut x = SVector::zeros();
        for (u, xt) in solver.controls().iter().zip(solver.states()) {
            assert!((x - xt).amax() < 1e-12);
            x = model.step(&x, u);
        }
        iterations.push(sol.iterations);
    }
    // the second-order term pays: DDP needs far fewer iterations than Gauss-Newton iLQR
    assert!(iterations[0] * 3 < iterations[1], "{iterations:?}");
}

/// With [`Options::gauss_newton_fallback`], DDP takes the Gauss-Newton step on the iterations
/// where its second-order `Q_uu` is indefinite (the early ones, far from the optimum) instead
/// of regularising every knot, and reaches the same optimum in fewer iterations; the log and
/// the profile say which iterations fell back.
#[test]
fn the_gauss_newton_fallback_reaches_the_same_optimum_sooner() {
    let (model, task) = (Cartpole::default(), Task::default());
    let mut solver = Solver::<4, 1>::new(CARTPOLE_HORIZON);
    let mut runs = Vec::new();
    for fallback in [false, true] {
        let options = Options {
            max_iterations: 500,
            gauss_newton_fallback: fallback,
            log: true,
            ..Options::default()
        };
        let sol = cartpole_swing_up(model, &task)
            .solve(&mut solver, Method::Ddp, &options)
            .unwrap();
        assert!(sol.converged(), "fallback {fallback}: {sol:?}");
        let rel = (sol.cost - IPOPT_COST).abs() / IPOPT_COST;
        assert!(rel < 1e-8, "fallback {fallback}: cost {}", sol.cost);
        let first_order = solver.log().iter().filter(|l| !l.second_order).count();
        let profile = *solver.profile();
        if fallback {
            // every fallback that gave a step is one first-order line in the log; the last
            // iterations, near the optimum, are DDP's own
            assert!(profile.gauss_newton_steps >= first_order, "{profile:?}");
            assert!(first_order > 0);
            let log = solver.log();
            assert!(log[log.len() - 3..].iter().all(|l| l.second_order));
        } else {
            assert_eq!(profile.gauss_newton_steps, 0);
            assert_eq!(first_order, 0);
        }
        runs.push(sol.iterations);
    }
    // 65 and 35 when measured
    assert!(runs[1] * 3 < runs[0] * 2, "{runs:?}");
}
