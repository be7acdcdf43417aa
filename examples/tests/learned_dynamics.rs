//! The learned-dynamics cart-pole swing-up of `examples/learned_dynamics.rs`: iLQR on models
//! fitted from a black-box simulator reaches the optimum of iLQR with the DSL model's exact
//! derivatives (which CasADi + Ipopt confirm, `tests/cartpole.rs`), and its fitted `[A_t B_t]`
//! match the model's exact Jacobians along the final trajectory.

use costate::ddp::{Options, Solver};
use costate::learn::{LearnedIlqr, Status};
use costate::model::Dynamics;
use costate::nalgebra::SVector;
use costate_examples::models::cartpole::{Cartpole, Task};
use costate_examples::ocp::Method;
use costate_examples::problems::{
    CARTPOLE_HORIZON, cartpole_learned_options, cartpole_swing_up, learned_jacobian_error,
};

/// Ipopt's optimal cost of the swing-up (`scripts/compare_cartpole_ipopt.py`).
const IPOPT_COST: f64 = 2.395367235598255;

#[test]
fn learned_models_reach_the_exact_derivative_optimum_and_the_jacobians() {
    let (model, task) = (Cartpole::default(), Task::default());
    let options = Options {
        max_iterations: 500,
        ..Options::default()
    };
    let mut exact = Solver::<4, 1>::new(CARTPOLE_HORIZON);
    let swing = cartpole_swing_up(model, &task);
    let sol_exact = swing.solve(&mut exact, Method::Ilqr, &options).unwrap();
    assert!(sol_exact.converged());
    assert!((sol_exact.cost - IPOPT_COST).abs() < 1e-8 * IPOPT_COST);

    let learned_options = cartpole_learned_options();
    let mut learned = LearnedIlqr::<4, 1>::new(CARTPOLE_HORIZON, learned_options).unwrap();
    let mut trials = 0;
    let sim = |x: &SVector<f64, 4>, u: &SVector<f64, 1>| model.step(x, u);
    let (running, terminal) = (&swing.running, &swing.terminal);
    let sol = learned
        .solve_with(sim, running, terminal, &swing.x0, &swing.guess, |log, _| {
            trials = log.rollouts;
        })
        .unwrap();
    assert_eq!(sol.status, Status::Converged, "{:?}", sol.log.last());
    // the bar is 5 %; the fits are accurate enough for far better
    let rel = (sol.cost - sol_exact.cost) / sol_exact.cost;
    assert!(rel.abs() < 0.05, "{} vs {}", sol.cost, sol_exact.cost);
    assert!(rel.abs() < 1e-5, "{} vs {}", sol.cost, sol_exact.cost);
    // the fitted slopes against the model's exact Jacobians along the final trajectory
    let jac_err = learned_jacobian_error(&model, &learned);
    assert!(jac_err < 5e-3, "{jac_err}");
    // the final fit was sampled around the returned trajectory
    assert_eq!(learned.fitted_states(), learned.states());
    // which is a rollout of the returned controls through the simulator
    let mut x = SVector::<f64, 4>::zeros();
    for (u, xt) in learned.controls().iter().zip(learned.states()) {
        assert_eq!(&x, xt);
        x = model.step(&x, u);
    }
    // and it swings up like the exact solution
    let (xl, xe) = (
        learned.states()[CARTPOLE_HORIZON],
        exact.states()[CARTPOLE_HORIZON],
    );
    assert!((xl - xe).amax() < 1e-3, "{xl} vs {xe}");
    // rollouts: the initial one, the samples of every iteration, the line-search trials
    assert_eq!(sol.rollouts, trials);
    assert!(sol.rollouts > 1 + sol.iterations * learned_options.samples);
}
