/// A pendulum `theta'' = -sin(theta) + tau` (RK4, `dt = 0.05`) with costs declared by their
/// residuals: the stage cost `0.5 r' W r` over `r = (theta - target, omega, tau)` with the
/// weights a field of its inputs, the terminal one with fixed weights.
#[costate::model]
pub mod residual_pendulum {
    /// Angle and rate.
    #[state]
    pub struct State {
        /// Angle.
        pub theta: f64,
        /// Rate.
        pub omega: f64,
    }

    /// Torque.
    #[control]
    pub struct Control {
        /// Torque.
        pub tau: f64,
    }

    /// The target and the stage weights.
    #[cost_inputs]
    pub struct Tracking {
        /// The target angle.
        #[default = 3.0]
        pub target: f64,
        /// The diagonal of `W`.
        #[default = [1.0, 0.1, 0.01]]
        pub w: [f64; 3],
    }

    /// The weight of the terminal rate.
    pub const RATE_WEIGHT: f64 = 10.0;

    /// The pendulum.
    #[dynamics(continuous, integrator = rk4, dt = 0.05)]
    pub fn swing(x: &State, u: &Control) -> State {
        State {
            theta: x.omega,
            omega: -x.theta.sin() + u.tau,
        }
    }

    /// Near the target, slow, with little torque.
    #[stage_residual(weights = w)]
    pub fn track(x: &State, u: &Control, c: &Tracking) -> [f64; 3] {
        [x.theta - c.target, x.omega, u.tau]
    }

    /// At the end: on the circle's top point, at rest (a residual nonlinear in the state).
    #[terminal_residual(weights = [100.0, RATE_WEIGHT])]
    pub fn arrive(x: &State) -> [f64; 2] {
        [x.theta.cos() + 1.0, x.omega]
    }
}
