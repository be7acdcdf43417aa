/// A damped pendulum declared twice: control-affine (`xdot = f(x) + g(x) u`, for hjb) with its
/// drift given an integrator, so that it is also the discrete map of the trajectory solvers,
/// and in the plain continuous form. Both are one RK4 step of 0.05 s with the same costs, so
/// DDP must find the same swing-up on either (`tests/dsl_affine.rs`).
#[costate::model]
pub mod affine_swing {
    /// Angle from hanging down and rate.
    #[state]
    pub struct State {
        /// Angle (rad).
        pub theta: f64,
        /// Rate (rad/s).
        pub omega: f64,
    }

    /// The torque.
    #[control]
    pub struct Control {
        /// Torque (N m).
        pub tau: f64,
    }

    /// The damping, settable at run time.
    #[params]
    pub struct Swing {
        /// Damping (1/s).
        #[default = 0.1]
        pub b: f64,
    }

    /// The drift `f(x)`, stepped by RK4 with the gain's control: `f(x) + g(x) u`.
    #[drift(integrator = rk4, dt = 0.05)]
    pub fn f(x: &State, p: &Swing) -> State {
        State {
            theta: x.omega,
            omega: -p.b * x.omega - 9.81 * x.theta.sin(),
        }
    }

    /// The torque drives the rate.
    #[input_gain]
    pub fn g(_x: &State) -> [[f64; 1]; 2] {
        [[0.0], [1.0]]
    }

    /// hjb's state cost.
    #[state_cost]
    pub fn q(x: &State) -> f64 {
        (1.0 + x.theta.cos()) + 0.1 * x.omega.powi(2)
    }

    /// Effort.
    #[stage_cost]
    pub fn effort(_x: &State, u: &Control) -> f64 {
        0.01 * u.tau.powi(2)
    }

    /// Upright at rest at the end.
    #[terminal_cost]
    pub fn upright(x: &State) -> f64 {
        500.0 * (x.theta - std::f64::consts::PI).powi(2) + 50.0 * x.omega.powi(2)
    }
}

/// [`affine_swing`] in the plain continuous form.
#[costate::model]
pub mod plain_swing {
    /// Angle from hanging down and rate.
    #[state]
    pub struct State {
        /// Angle (rad).
        pub theta: f64,
        /// Rate (rad/s).
        pub omega: f64,
    }

    /// The torque.
    #[control]
    pub struct Control {
        /// Torque (N m).
        pub tau: f64,
    }

    /// The damping, settable at run time.
    #[params]
    pub struct Swing {
        /// Damping (1/s).
        #[default = 0.1]
        pub b: f64,
    }

    /// The same rate, written whole.
    #[dynamics(continuous, integrator = rk4, dt = 0.05)]
    pub fn f(x: &State, u: &Control, p: &Swing) -> State {
        State {
            theta: x.omega,
            omega: -p.b * x.omega - 9.81 * x.theta.sin() + u.tau,
        }
    }

    /// Effort.
    #[stage_cost]
    pub fn effort(_x: &State, u: &Control) -> f64 {
        0.01 * u.tau.powi(2)
    }

    /// Upright at rest at the end.
    #[terminal_cost]
    pub fn upright(x: &State) -> f64 {
        500.0 * (x.theta - std::f64::consts::PI).powi(2) + 50.0 * x.omega.powi(2)
    }
}
