//! The fleet of cart-poles of `examples/examples/mpc_fleet.rs` (which builds the controller
//! and drives each closed loop): each vehicle has its own masses and start; a vehicle's closed
//! loop is one independent problem of [`costate::batch::Batch`]. Problems and results are JSON
//! lines, so an outside scheduler can shard a fleet across machines. `tests/tests/batch.rs`
//! drives the same fleet.

use costate::mpc::ClosedLoop;
use serde::{Deserialize, Serialize};

use crate::models::cartpole::Cartpole;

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

impl Vehicle {
    /// The vehicle's cart-pole: the default one with the vehicle's masses (its controller's
    /// model and its plant alike).
    pub fn model(&self) -> Cartpole {
        Cartpole {
            mc: self.mc,
            mp: self.mp,
            ..Cartpole::default()
        }
    }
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
