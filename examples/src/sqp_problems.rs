//! The problems the SQP examples solve (`cartpole_track`), here so that an
//! example and the test that pins its numbers against CasADi + Ipopt solve the same one.

use costate::ddp::WarmStart;
use costate::nalgebra::{SVector, vector};
use costate::sqp::{Hessian, Options, Problem, Solution, Sqp, SqpError};

use crate::models::cartpole::{Cartpole, Task};
use crate::problems::CARTPOLE_HORIZON;

/// The cart's track on the swing-up: `|p| <= 0.5 m` at the knots `1 ..= T`. The
/// unconstrained optimum of `examples/cartpole.rs` runs the cart to -0.70 m.
pub const SWING_UP_TRACK: f64 = 0.5;

/// The force limit of the swing-up on the track (N); the unconstrained optimum pushes 8.5 N.
pub const SWING_UP_FORCE: f64 = 6.0;

/// The first guess: the states on the straight line from `x0 = 0` to the target (upright at
/// rest at the origin), the forces zero. No rollout: multiple shooting starts from a path.
pub fn swing_up_guess(task: &Task) -> (Vec<SVector<f64, 4>>, Vec<SVector<f64, 1>>) {
    let target = SVector::<f64, 4>::from(task.target);
    let n = CARTPOLE_HORIZON;
    let states = (0..=n).map(|t| target * (t as f64 / n as f64)).collect();
    (states, vec![SVector::zeros(); n])
}

/// The cart-pole swing-up of `examples/cartpole.rs` (the default model and task, 80 RK4
/// steps of 0.05 s, `x0 = 0`) with the track `|p| <= SWING_UP_TRACK` and the force limit
/// `|u| <= SWING_UP_FORCE`, as bounds, by SQP with the exact Lagrangian Hessian from
/// [`swing_up_guess`].
pub fn cartpole_track(
    sqp: &mut Sqp<4, 1, 0>,
    model: &Cartpole,
    task: &Task,
    options: &Options,
) -> Result<Solution, SqpError> {
    let inf = f64::INFINITY;
    let (p, u) = (SWING_UP_TRACK, SWING_UP_FORCE);
    let (running, terminal) = (
        crate::models::cartpole::Running::new(*task),
        crate::models::cartpole::Terminal::new(*task),
    );
    let problem = Problem::new(model, &running, &terminal)
        .with_state_bounds(vector![-p, -inf, -inf, -inf], vector![p, inf, inf, inf])
        .with_control_bounds(vector![-u], vector![u]);
    let (states, controls) = swing_up_guess(task);
    let warm = WarmStart::Trajectory {
        states: &states,
        controls: &controls,
    };
    sqp.solve(Hessian::Exact, &problem, &SVector::zeros(), warm, options)
}

/// The rocket's maximum-radius orbit transfer of `examples/rocket.rs` with its circular-orbit
/// conditions as equality constraints of the NLP, by SQP with the exact Lagrangian Hessian
/// from tangential thrust rolled out (the augmented Lagrangian's start).
pub fn rocket_transfer(sqp: &mut Sqp<4, 1, 2>, options: &Options) -> Result<Solution, SqpError> {
    use crate::models::rocket;
    use crate::models::rocket_orbit::{CircularOrbit, HORIZON, PHI_GUESS, X0};
    use costate::model::{QuadraticCost, Unconstrained};
    use costate::nalgebra::SMatrix;
    let model = rocket::Model;
    // no running cost: the objective is the final radius alone
    let none = QuadraticCost::new(SMatrix::zeros(), SMatrix::zeros());
    let problem = Problem::new(&model, &none, &rocket::FinalRadius)
        .with_constraints(&Unconstrained, &CircularOrbit);
    let us = vec![SVector::<f64, 1>::new(PHI_GUESS); HORIZON];
    let x0 = SVector::from(X0);
    sqp.solve(
        Hessian::Exact,
        &problem,
        &x0,
        WarmStart::Controls(&us),
        options,
    )
}
