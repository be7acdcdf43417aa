//! `costate::batch`: independent problems across workers give, bit for bit, what a serial
//! loop gives, and each worker builds one workspace.

use costate::batch::Batch;
use costate::ddp::{Method, Options, Problem, Solution, Solver};
use costate::model::Dynamics;
use costate::mpc::{ClosedLoop, Mpc};
use costate::nalgebra::SVector;
use costate_examples::fleet::{self, Vehicle, same_bits};
use costate_examples::models::cartpole::{Cartpole, Running, Task, Terminal};
use costate_examples::problems::{
    CARTPOLE_HORIZON, MPC_HORIZON, cartpole_mpc_task, cartpole_swing_up,
};

/// A swing-up's solution and trajectory, as bits.
fn swing_up_bits(solver: &mut Solver<4, 1>, mp: &f64) -> (Solution, Vec<u64>) {
    let model = Cartpole {
        mp: *mp,
        ..Cartpole::default()
    };
    let options = Options {
        max_iterations: 60,
        ..Options::default()
    };
    let sol = cartpole_swing_up(model, &Task::default())
        .solve(solver, Method::Ddp, &options)
        .expect("well-formed problem");
    let bits = solver
        .states()
        .iter()
        .flatten()
        .chain(solver.controls().iter().flatten())
        .map(|v| v.to_bits())
        .collect();
    (sol, bits)
}

#[test]
fn ddp_swing_ups_on_two_workers_equal_fresh_serial_solves() {
    let masses: Vec<f64> = (0..12).map(|i| 0.1 + 0.05 * i as f64).collect();
    // serial, a fresh workspace per problem
    let serial: Vec<_> = masses
        .iter()
        .map(|mp| swing_up_bits(&mut Solver::new(CARTPOLE_HORIZON), mp))
        .collect();
    let mut batch = Batch::new(2).expect("two threads");
    assert_eq!(batch.threads(), 2);
    // twice: the second call reuses the workspaces the first built
    for _ in 0..2 {
        let batched = batch.map(&masses, || Solver::new(CARTPOLE_HORIZON), swing_up_bits);
        assert_eq!(batched.len(), serial.len());
        for (i, (b, s)) in batched.iter().zip(&serial).enumerate() {
            assert_eq!(b.0, s.0, "problem {i}: solutions differ");
            assert!(b.1 == s.1, "problem {i}: trajectories differ in their bits");
        }
        assert!(batch.workspaces_built() <= 2);
    }
    // the problems differ, so identity is not trivial
    assert_ne!(serial[0].1, serial[1].1);
}

/// `mpc_fleet`'s controller: DDP over [`MPC_HORIZON`] knots, at most 5 iterations a step, the
/// first solve from sitting upright.
fn controller() -> Mpc<4, 1> {
    let options = Options {
        max_iterations: 5,
        ..Options::default()
    };
    let upright = [SVector::<f64, 4>::from(cartpole_mpc_task().target); MPC_HORIZON + 1];
    Mpc::<4, 1>::new(MPC_HORIZON, Method::Ddp, options)
        .with_initial_trajectory(&upright, &[SVector::zeros(); MPC_HORIZON])
        .expect("controller")
}

/// `mpc_fleet`'s closed loop of one vehicle on `mpc` (reset first), plant and model with the
/// vehicle's masses.
fn drive(mpc: &mut Mpc<4, 1>, vehicle: &Vehicle) -> ClosedLoop<4, 1> {
    let model = vehicle.model();
    let task = cartpole_mpc_task();
    let (running, terminal) = (Running::new(task), Terminal::new(task));
    mpc.reset();
    mpc.closed_loop(
        &Problem::new(&model, &running, &terminal),
        &SVector::from(vehicle.x0),
        fleet::FLEET_STEPS,
        |x, u, _| model.step(x, u),
    )
    .expect("closed loop")
}

#[test]
fn mpc_fleet_on_two_workers_equals_a_serial_loop() {
    let vehicles = fleet::fleet(6);
    let mut mpc = controller();
    let serial: Vec<ClosedLoop<4, 1>> = vehicles.iter().map(|v| drive(&mut mpc, v)).collect();
    let mut batch = Batch::new(2).expect("two threads");
    let batched = batch.map(&vehicles, controller, drive);
    for (i, (b, s)) in batched.iter().zip(&serial).enumerate() {
        assert!(same_bits(b, s), "vehicle {i}: closed loops differ");
        assert!(b.states.len() == fleet::FLEET_STEPS + 1);
    }
    assert!(!same_bits(&serial[0], &serial[1]));
    // the controller holds every vehicle of the default fleet upright
    for (v, run) in vehicles.iter().zip(&serial) {
        assert!(fleet::result(v, run).upright, "vehicle {} fell", v.id);
    }
}

#[test]
fn a_solve_that_runs_rayon_work_itself_neither_deadlocks_nor_changes_results() {
    // the closure's own `join` lets the pool hand this thread another problem while it holds
    // its workspace (a blocking lock there would deadlock): that problem gets a workspace of
    // its own, and every result is still the serial one
    let inputs: Vec<u64> = (0..256).collect();
    let mut batch = Batch::new(2).expect("two threads");
    let out = batch.map(&inputs, Vec::<u64>::new, |scratch, &i| {
        scratch.clear();
        let (a, b) = rayon::join(|| (0..1000u64).map(|k| k * i).sum::<u64>(), || i);
        scratch.push(a);
        scratch.push(b);
        scratch.iter().sum::<u64>()
    });
    let expected: Vec<u64> = inputs.iter().map(|&i| 499_500 * i + i).collect();
    assert_eq!(out, expected);
}
