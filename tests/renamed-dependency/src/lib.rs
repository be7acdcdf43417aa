//! A user's crate that depends on costate as `ctl` (Cargo's `package = "costate"`): nothing
//! here can name `::costate`, so the model below compiles only if the code
//! `#[ctl::model(crate = ctl)]` emits names the runtime by the path it is given. It also
//! declares what the stable names give a caller: `Model` beside the `#[params]` struct, cost
//! and constraint types named after their fns with the inputs as a field, `DT` from a
//! constant expression, and defaults from `std::f64::consts`.

/// A damped pendulum on a cart-less pivot: `theta'' = -g / l sin(theta) - b theta' + u`,
/// RK4 at 100 steps per period `2 pi / 100` s, tracking an angle.
#[ctl::model(crate = ctl)]
pub mod pendulum {
    /// Angle and rate.
    #[state]
    pub struct State {
        /// Angle from hanging down (rad).
        pub theta: f64,
        /// Rate (rad/s).
        pub omega: f64,
    }

    /// Torque.
    #[control]
    pub struct Control {
        /// Torque per inertia (rad/s^2).
        pub tau: f64,
    }

    /// Gravity over length and damping.
    #[params]
    pub struct Pendulum {
        /// `g / l` (1/s^2).
        #[default = 9.81]
        pub gl: f64,
        /// Damping (1/s).
        #[default = 0.1]
        pub b: f64,
    }

    /// Steps per `2 pi` seconds.
    pub const STEPS: usize = 100;

    /// The target angle and the weights.
    #[cost_inputs]
    pub struct Target {
        /// Target angle (rad): a quarter turn.
        #[default = core::f64::consts::FRAC_PI_2]
        pub theta: f64,
        /// Control weight.
        #[default = 1e-2]
        pub r: f64,
    }

    /// The pendulum's equation of motion.
    #[dynamics(continuous, integrator = rk4, dt = 2.0 * std::f64::consts::PI / STEPS as f64)]
    pub fn f(x: &State, u: &Control, p: &Pendulum) -> State {
        State {
            theta: x.omega,
            omega: -p.gl * x.theta.sin() - p.b * x.omega + u.tau,
        }
    }

    /// Distance to the target and effort, per knot (`DT` weighs it as a quadrature).
    #[stage_cost]
    pub fn running(x: &State, u: &Control, c: &Target) -> f64 {
        DT * (0.5 * (x.theta - c.theta).powi(2) + 0.5 * c.r * u.tau.powi(2))
    }

    /// A torque limit of 2: two rows `tau - 2 <= 0`, `-2 - tau <= 0`.
    #[stage_constraint(le)]
    pub fn torque_limit(_x: &State, u: &Control) -> [f64; 2] {
        [u.tau - 2.0, -2.0 - u.tau]
    }
}

#[cfg(test)]
mod tests {
    use ctl::model::{Dynamics, StageConstraint, StageCost, StageDerivatives};
    use ctl::nalgebra::{SMatrix, SVector};

    use super::pendulum::{self, Model, Running, Target, TorqueLimit};

    #[test]
    fn step_and_constants_through_the_renamed_crate() {
        // `DT` is the folded constant expression, and bodies read it
        assert_eq!(pendulum::DT, 2.0 * std::f64::consts::PI / 100.0);
        // `Model` is the params struct, with its declared defaults
        let model: pendulum::Pendulum = Model::default();
        assert_eq!((model.gl, model.b), (9.81, 0.1));
        let (x, u) = (SVector::from([0.3, -0.2]), SVector::from([0.5]));
        let plain = pendulum::step(
            &pendulum::State::from_vector(&x),
            &pendulum::Control::from_vector(&u),
            &model,
        );
        let next = model.step(&x, &u);
        assert!(
            (next - plain.to_vector()).norm() < 1e-14,
            "{next} vs {plain:?}"
        );
    }

    #[test]
    fn cost_named_after_its_fn_reads_its_inputs() {
        let cost = Running::default();
        assert_eq!(cost.inputs, Target::default());
        assert_eq!(cost.inputs.theta, std::f64::consts::FRAC_PI_2);
        let (x, u) = (SVector::from([0.3, -0.2]), SVector::from([0.5]));
        let value = cost.value(0, &x, &u);
        let want =
            pendulum::DT * (0.5 * (0.3 - std::f64::consts::FRAC_PI_2).powi(2) + 0.5e-2 * 0.25);
        assert!((value - want).abs() < 1e-15, "{value} vs {want}");
        let mut d = StageDerivatives::<2, 1>::default();
        cost.derivatives(0, &x, &u, &mut d);
        assert!((d.lx[0] - pendulum::DT * (0.3 - std::f64::consts::FRAC_PI_2)).abs() < 1e-15);
        // other inputs through `new`
        let near = Running::new(Target { theta: 0.3, r: 0.0 });
        assert_eq!(near.value(0, &x, &u), 0.0);
    }

    #[test]
    fn constraint_named_after_its_fn() {
        let (x, u) = (SVector::<f64, 2>::zeros(), SVector::from([3.0]));
        let c = TorqueLimit.value(0, &x, &u);
        assert_eq!(c, SVector::from([1.0, -5.0]));
        let (mut cx, mut cu) = (SMatrix::<f64, 2, 2>::zeros(), SMatrix::<f64, 2, 1>::zeros());
        TorqueLimit.jacobians(0, &x, &u, &mut cx, &mut cu);
        assert_eq!(cu, SMatrix::<f64, 2, 1>::new(1.0, -1.0));
    }
}
