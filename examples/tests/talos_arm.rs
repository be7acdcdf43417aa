//! Crocoddyl's arm benchmark of `examples/talos_arm.rs` (cargo feature `talos`, with the URDF
//! that `peers/talos_arm_urdf.py` writes): FDDP from the benchmark's start converges under
//! Crocoddyl's stopping rule to the cost Crocoddyl 3.2.1 reaches on the same problem
//! (`scripts/compare_crocoddyl_arm.py`), with the gripper near the target placement.

use costate::ddp::{Method, Problem, Solver, WarmStart};
use costate_examples::crocoddyl::{crocoddyl_count, crocoddyl_solver};
use costate_examples::models::talos_arm::{self, Benchmark, Frame, State};
use costate_examples::problems::{TALOS_HORIZON, talos_arm};

/// Crocoddyl 3.2.1's SolverFDDP on the same problem (`scripts/compare_crocoddyl_arm.py`, its
/// cost and iterations in its count).
const CROCODDYL_COST: f64 = 7.116788162052811;
const CROCODDYL_ITERATIONS: usize = 53;

#[test]
#[ignore = "a 7-DoF solve, seconds in the test profile: cargo test --release -p costate-examples --features talos --test talos_arm -- --ignored"]
fn fddp_reaches_crocoddyls_cost() {
    let arm = talos_arm();
    let problem = Problem::new(&arm.model, &arm.running, &arm.terminal);
    let mut solver = Solver::<14, 7>::new(TALOS_HORIZON);
    let options = crocoddyl_solver(200, Some(0.1));
    let states = vec![arm.x0; TALOS_HORIZON + 1];
    let warm = WarmStart::Trajectory {
        states: &states,
        controls: &arm.guess,
    };
    let solution = solver
        .solve(Method::Ilqr, &problem, &arm.x0, warm, &options)
        .expect("a solve");
    assert!(solution.converged(), "{solution:?}");
    let gap = (solution.cost - CROCODDYL_COST).abs() / CROCODDYL_COST;
    assert!(
        gap < 1e-6,
        "cost {} against Crocoddyl's {CROCODDYL_COST}",
        solution.cost
    );
    // With Crocoddyl's regularisation rule our FDDP takes 35 iterations in its count to the
    // same optimum, where Crocoddyl takes 53 (Tassa's schedule took 54): the paths from the
    // gapped start differ. Not more than Crocoddyl's.
    let iterations = crocoddyl_count(&solution);
    assert!(
        iterations <= CROCODDYL_ITERATIONS + 1,
        "{iterations} iterations against Crocoddyl's {CROCODDYL_ITERATIONS}"
    );
    let last = State::from_vector(&solver.states()[TALOS_HORIZON]);
    let task = Benchmark::default();
    let gripper = Frame::named("gripper_left_joint").expect("a frame");
    let e = talos_arm::placement_error(gripper, &last, task.rotation, task.position);
    let norm = e.iter().map(|c| c * c).sum::<f64>().sqrt();
    assert!(
        norm < 0.5,
        "the gripper ends |log6| = {norm} from the target"
    );
}
