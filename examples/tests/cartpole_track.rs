//! The SQP on the cart-pole swing-up with a track against CasADi + Ipopt on the same
//! multiple-shooting NLP: the fixture `fixtures/cartpole_track_ipopt.json` is written from
//! `peers/cartpole_track_ipopt.py --p-max 0.5 --u-max 6` (Ipopt at tol 1e-10, from the
//! example's straight-line start).

use costate::ddp::WarmStart;
use costate::nalgebra::{SVector, vector};
use costate::sqp::{Hessian, Options, Problem, Sqp};
use costate_examples::models::cartpole::{self, Cartpole, Task};
use costate_examples::problems::CARTPOLE_HORIZON;
use costate_examples::sqp_problems::{SWING_UP_FORCE, SWING_UP_TRACK, cartpole_track};

fn peer() -> serde_json::Value {
    serde_json::from_str(include_str!("fixtures/cartpole_track_ipopt.json")).unwrap()
}

#[test]
fn sqp_converges_on_the_track_with_both_limits_binding() {
    let (model, task) = (Cartpole::default(), Task::default());
    let mut sqp = Sqp::<4, 1, 0>::new(CARTPOLE_HORIZON);
    let sol = cartpole_track(model, &task)
        .solve(&mut sqp, &Options::default())
        .unwrap();
    assert!(sol.converged(), "{sol:?}");
    assert!(sol.violation <= 1e-9 && sol.iterations <= 15, "{sol:?}");
    let max_p = sqp.states().iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    let max_u = sqp
        .controls()
        .iter()
        .map(|u| u[0].abs())
        .fold(0.0, f64::max);
    assert!((max_p - SWING_UP_TRACK).abs() <= 1e-9, "{max_p}");
    assert!((max_u - SWING_UP_FORCE).abs() <= 1e-9, "{max_u}");
    // another local optimum than Ipopt's from the same start (the example's docs), within
    // a percent of it
    let peer_cost = peer()["cost"].as_f64().unwrap();
    assert!(
        sol.cost >= peer_cost && sol.cost <= 1.01 * peer_cost,
        "{}",
        sol.cost
    );
}

#[test]
fn ipopts_optimum_is_the_sqps_fixed_point() {
    let peer = peer();
    let peer_cost = peer["cost"].as_f64().unwrap();
    let controls: Vec<SVector<f64, 1>> = peer["controls"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| vector![u.as_f64().unwrap()])
        .collect();
    let (model, task) = (Cartpole::default(), Task::default());
    let inf = f64::INFINITY;
    let (p, u) = (SWING_UP_TRACK, SWING_UP_FORCE);
    let (running, terminal) = (cartpole::Running::new(task), cartpole::Terminal::new(task));
    let problem = Problem::new(&model, &running, &terminal)
        .with_state_bounds(vector![-p, -inf, -inf, -inf], vector![p, inf, inf, inf])
        .with_control_bounds(vector![-u], vector![u]);
    let mut sqp = Sqp::<4, 1, 0>::new(CARTPOLE_HORIZON);
    let sol = sqp
        .solve(
            Hessian::Exact,
            &problem,
            &SVector::zeros(),
            WarmStart::Controls(&controls),
            &Options::default(),
        )
        .unwrap();
    assert!(sol.converged(), "{sol:?}");
    assert!(sol.violation <= 1e-9, "{sol:?}");
    let rel = (sol.cost - peer_cost).abs() / peer_cost;
    assert!(
        rel <= 1e-6,
        "cost {} against Ipopt's {peer_cost}: {rel:e}",
        sol.cost
    );
    let worst = controls
        .iter()
        .zip(sqp.controls())
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-4, "{worst}");
}
