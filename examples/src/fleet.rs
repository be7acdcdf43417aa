//! A fleet of cart-poles under one controller type (`examples/examples/mpc_fleet.rs`): each
//! vehicle has its own masses and start, and its own MPC controller of the same type, built
//! with the vehicle's masses; a vehicle's closed loop is one independent problem of
//! [`costate::batch::Batch`]. Problems and results are JSON lines, so an outside scheduler can
//! shard a fleet across machines.

use costate::ddp::{DdpError, Method, Options, Problem};
use costate::model::Dynamics;
use costate::mpc::{ClosedLoop, Mpc};
use costate::nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::models::cartpole::Cartpole;
use crate::problems::{MPC_HORIZON, cartpole_mpc_task};

/// Closed-loop steps of every vehicle (5 s at 0.05 s).
pub const FLEET_STEPS: usize = 100;

/// One vehicle: a problem of the batch (one JSON line of the input).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// The vehicle's number, copied to its result (the results of a shard keep the order of
    /// its lines, but a scheduler may reorder shards).
    pub id: u64,
    /// Cart mass (kg).
    pub mc: f64,
    /// Pole mass (kg).
    pub mp: f64,
    /// Start `(p, theta, v, omega)`; `theta = pi` is upright.
    pub x0: [f64; 4],
}

/// What one vehicle's closed loop did (one JSON line of the output).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleResult {
    /// The vehicle's number.
    pub id: u64,
    /// The closed-loop cost (stage costs of the applied steps and the terminal cost).
    pub cost: f64,
    /// DDP iterations over all steps.
    pub iterations: usize,
    /// Steps whose solve stopped at the iteration cap.
    pub unconverged: usize,
    /// The plant's state at the end.
    pub final_state: [f64; 4],
    /// The pole within 0.05 rad of upright and the cart within 0.1 m of the origin at the end.
    pub upright: bool,
}

/// `n` vehicles, deterministic: pole masses 0.1 .. 0.5 kg, cart masses 0.8 .. 1.2 kg, starting
/// at rest at tilts of -0.25 .. 0.25 rad (the factors of a golden-ratio sequence, so
/// neighbours differ).
pub fn fleet(n: usize) -> Vec<Vehicle> {
    const GOLDEN: f64 = 0.618_033_988_749_894_9;
    (0..n)
        .map(|i| {
            let a = (i as f64 * GOLDEN).fract();
            let b = (i as f64 * GOLDEN * GOLDEN).fract();
            let c = (i as f64 * GOLDEN * GOLDEN * GOLDEN).fract();
            Vehicle {
                id: i as u64,
                mc: 0.8 + 0.4 * b,
                mp: 0.1 + 0.4 * a,
                x0: [0.0, std::f64::consts::PI + 0.5 * (c - 0.5), 0.0, 0.0],
            }
        })
        .collect()
}

/// The controller type every vehicle runs: DDP over [`MPC_HORIZON`] knots, at most 5
/// iterations a step, the first solve from sitting upright (as `mpc_cartpole`).
pub fn controller() -> Result<Mpc<4, 1>, DdpError> {
    let options = Options {
        max_iterations: 5,
        ..Options::default()
    };
    let upright = [SVector::<f64, 4>::from(cartpole_mpc_task().target); MPC_HORIZON + 1];
    Mpc::<4, 1>::new(MPC_HORIZON, Method::Ddp, options)
        .with_initial_trajectory(&upright, &[SVector::zeros(); MPC_HORIZON])
}

/// The vehicle's closed loop for [`FLEET_STEPS`] steps on `mpc` (reset first, so the result
/// does not depend on what `mpc` controlled before); its model and its plant both have the
/// vehicle's masses.
pub fn drive(mpc: &mut Mpc<4, 1>, vehicle: &Vehicle) -> Result<ClosedLoop<4, 1>, DdpError> {
    let model = Cartpole {
        mc: vehicle.mc,
        mp: vehicle.mp,
        ..Cartpole::default()
    };
    let task = cartpole_mpc_task();
    let (running, terminal) = (
        crate::models::cartpole::Running::new(task),
        crate::models::cartpole::Terminal::new(task),
    );
    let problem = Problem::new(&model, &running, &terminal);
    mpc.reset();
    mpc.closed_loop(
        &problem,
        &SVector::from(vehicle.x0),
        FLEET_STEPS,
        |x, u, _| model.step(x, u),
    )
}

/// The summary line of a vehicle's closed loop.
pub fn result(vehicle: &Vehicle, run: &ClosedLoop<4, 1>) -> VehicleResult {
    let last = run.states[run.states.len() - 1];
    VehicleResult {
        id: vehicle.id,
        cost: run.cost,
        iterations: run.iterations.iter().sum(),
        unconverged: run.unconverged,
        final_state: last.into(),
        upright: (last[1] - std::f64::consts::PI).abs() < 0.05 && last[0].abs() < 0.1,
    }
}

/// Whether two closed loops applied the same controls and went through the same states, bit
/// for bit, at the same cost (the solve times aside).
pub fn same_bits(a: &ClosedLoop<4, 1>, b: &ClosedLoop<4, 1>) -> bool {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    let states =
        |r: &ClosedLoop<4, 1>| bits(&r.states.iter().flatten().copied().collect::<Vec<_>>());
    let controls =
        |r: &ClosedLoop<4, 1>| bits(&r.controls.iter().flatten().copied().collect::<Vec<_>>());
    a.cost.to_bits() == b.cost.to_bits()
        && a.iterations == b.iterations
        && states(a) == states(b)
        && controls(a) == controls(b)
}
