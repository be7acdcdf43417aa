//! The problems the SQP examples solve (`cartpole_track`, `rocket_sqp`), defined here so that
//! an example and the test that pins its numbers against CasADi + Ipopt solve the same one.
//! A definition says what the problem is; the example builds the solver's problem and calls
//! the solver itself.

use costate::ddp::WarmStart;
use costate::model::Unconstrained;
use costate::nalgebra::{SVector, vector};
use costate::sqp::{Hessian, Options, Problem, Solution, Sqp, SqpError};

use crate::models::cartpole::{self, Cartpole, Task};
use crate::models::rocket;
use crate::models::rocket_orbit::{CircularOrbit, OrbitTransfer};
use crate::problems::CARTPOLE_HORIZON;

/// The cart's track on the swing-up: `|p| <= 0.5 m` at the knots `1 ..= T`. The
/// unconstrained optimum of `examples/cartpole.rs` runs the cart to -0.70 m.
pub const SWING_UP_TRACK: f64 = 0.5;

/// The force limit of the swing-up on the track (N); the unconstrained optimum pushes 8.5 N.
pub const SWING_UP_FORCE: f64 = 6.0;

/// The cart-pole swing-up of `examples/cartpole.rs` (the default model and task, 80 RK4
/// steps of 0.05 s, `x0 = 0`) with the track `|p| <= SWING_UP_TRACK` and the force limit
/// `|u| <= SWING_UP_FORCE` as bounds, from a straight-line first guess.
#[derive(Debug, Clone)]
pub struct TrackSwingUp {
    /// The dynamics.
    pub model: Cartpole,
    /// The stage cost.
    pub running: cartpole::Running,
    /// The terminal cost.
    pub terminal: cartpole::Terminal,
    /// Lower and upper state bounds: the track on `p`, nothing on the rest.
    pub state_bounds: (SVector<f64, 4>, SVector<f64, 4>),
    /// Lower and upper force bounds.
    pub control_bounds: (SVector<f64, 1>, SVector<f64, 1>),
    /// The first guess's states: on the straight line from `x0 = 0` to the target (upright at
    /// rest at the origin). No rollout: multiple shooting starts from a path.
    pub states: Vec<SVector<f64, 4>>,
    /// The first guess's forces: zero.
    pub controls: Vec<SVector<f64, 1>>,
}

/// The swing-up on the track for `model` and `task`.
pub fn cartpole_track(model: Cartpole, task: &Task) -> TrackSwingUp {
    let inf = f64::INFINITY;
    let (p, u) = (SWING_UP_TRACK, SWING_UP_FORCE);
    let target = SVector::<f64, 4>::from(task.target);
    let n = CARTPOLE_HORIZON;
    TrackSwingUp {
        model,
        running: cartpole::Running::new(*task),
        terminal: cartpole::Terminal::new(*task),
        state_bounds: (vector![-p, -inf, -inf, -inf], vector![p, inf, inf, inf]),
        control_bounds: (vector![-u], vector![u]),
        states: (0..=n).map(|t| target * (t as f64 / n as f64)).collect(),
        controls: vec![SVector::zeros(); n],
    }
}

impl TrackSwingUp {
    /// One solve by SQP with the exact Lagrangian Hessian from the straight-line guess.
    pub fn solve(&self, sqp: &mut Sqp<4, 1, 0>, options: &Options) -> Result<Solution, SqpError> {
        let ((x_lo, x_hi), (u_lo, u_hi)) = (self.state_bounds, self.control_bounds);
        let problem = Problem::new(&self.model, &self.running, &self.terminal)
            .with_state_bounds(x_lo, x_hi)
            .with_control_bounds(u_lo, u_hi);
        let warm = WarmStart::Trajectory {
            states: &self.states,
            controls: &self.controls,
        };
        sqp.solve(Hessian::Exact, &problem, &SVector::zeros(), warm, options)
    }
}

/// The rocket's maximum-radius orbit transfer of `examples/rocket.rs` by SQP, its
/// circular-orbit conditions as equality constraints of the NLP, with the exact Lagrangian
/// Hessian from tangential thrust (the augmented Lagrangian's start): what
/// `examples/rocket_sqp.rs` shows, for its test.
pub fn rocket_transfer(sqp: &mut Sqp<4, 1, 2>, options: &Options) -> Result<Solution, SqpError> {
    let transfer = OrbitTransfer::default();
    let problem = Problem::new(&transfer.model, &transfer.none, &rocket::FinalRadius)
        .with_constraints(&Unconstrained, &CircularOrbit);
    let warm = WarmStart::Controls(&transfer.guess);
    sqp.solve(Hessian::Exact, &problem, &transfer.x0, warm, options)
}
