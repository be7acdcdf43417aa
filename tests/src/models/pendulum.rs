/// A damped pendulum driven by a torque, `theta = 0` hanging down, stepped by semi-implicit
/// Euler (the rate first, then the angle with the new rate), dt = 0.02.
#[costate::model]
pub mod pendulum {
    /// Angle and rate.
    #[state]
    pub struct State {
        /// Angle (rad).
        pub theta: f64,
        /// Rate (rad/s).
        pub omega: f64,
    }

    /// Torque at the pivot.
    #[control]
    pub struct Control {
        /// Torque (N m).
        pub tau: f64,
    }

    /// Mass, length and damping, settable at run time.
    #[params]
    pub struct Pendulum {
        /// Mass (kg).
        #[default = 1.0]
        pub m: f64,
        /// Length (m).
        #[default = 1.0]
        pub l: f64,
        /// Viscous damping (N m s).
        #[default = 0.1]
        pub b: f64,
    }

    const G: f64 = 9.81;

    /// `theta'' = (tau - b omega - m g l sin theta) / (m l^2)`.
    #[dynamics(continuous, integrator = semi_implicit_euler, dt = 0.02)]
    pub fn f(x: &State, u: &Control, p: &Pendulum) -> State {
        let inertia = p.m * p.l.powi(2);
        State {
            theta: x.omega,
            omega: (u.tau - p.b * x.omega - p.m * G * p.l * x.theta.sin()) / inertia,
        }
    }

    /// Swing-up: distance to upright (through the cosine, so both ways round count) and effort.
    #[stage_cost]
    pub fn effort(x: &State, u: &Control) -> f64 {
        let upright = if x.theta.cos() < 0.0 { 0.0 } else { x.theta.cos() };
        (1.0 + x.theta.cos()) + 0.1 * x.omega.powi(2) + 0.01 * u.tau.powi(2) + upright
    }

    /// A value-function basis beside the dynamics (the energy's terms), so a model with
    /// `#[dynamics]` carries a `#[basis]` too.
    #[basis]
    pub fn energy(x: &State) -> [f64; 2] {
        [1.0 - x.theta.cos(), x.omega.powi(2)]
    }

    /// Upright at the end.
    #[terminal_cost]
    pub fn upright(x: &State) -> f64 {
        10.0 * (1.0 + x.theta.cos()) + x.omega.powi(2)
    }
}
