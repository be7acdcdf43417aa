//! The torque-limited pendulum swing-up of `examples/pendulum.rs`: both solvers converge to
//! the same optimum upright, every torque within the limit, and the limit is active.

use costate::ddp::{Options, Solver};
use costate::model::Dynamics;
use costate::nalgebra::SVector;
use costate_examples::models::pendulum::{Pendulum, Task};
use costate_examples::ocp::Method;
use costate_examples::problems::{PENDULUM_HORIZON, PENDULUM_TORQUE_LIMIT, pendulum_swing_up};

#[test]
fn both_solvers_swing_up_within_the_torque_limit() {
    let (model, task) = (Pendulum::default(), Task::default());
    let target = SVector::<f64, 2>::from(task.target);
    let options = Options {
        max_iterations: 500,
        ..Options::default()
    };
    let mut solver = Solver::<2, 1>::new(PENDULUM_HORIZON);
    let mut costs = Vec::new();
    for method in Method::BOTH {
        let sol = pendulum_swing_up(model, &task)
            .solve(&mut solver, method, &options)
            .unwrap();
        assert!(sol.converged(), "{method:?}: {sol:?}");
        let e = solver.states()[PENDULUM_HORIZON] - target;
        assert!(e[0].abs() < 0.05 && e[1].abs() < 0.1, "{method:?}: {e}");
        let at_limit = solver
            .controls()
            .iter()
            .filter(|u| u[0].abs() == PENDULUM_TORQUE_LIMIT);
        assert!(at_limit.count() > 10, "the limit should be active");
        let mut x = SVector::zeros();
        for (u, xt) in solver.controls().iter().zip(solver.states()) {
            assert!(u[0].abs() <= PENDULUM_TORQUE_LIMIT, "{method:?}: {u}");
            assert!((x - xt).amax() < 1e-12);
            x = model.step(&x, u);
        }
        costs.push(sol.cost);
    }
    assert!((costs[0] - costs[1]).abs() < 1e-8 * costs[0], "{costs:?}");
}
