/// The damped pendulum of `pendulum.rs` declared by its Lagrangian: `T = 1/2 m (l omega)^2`,
/// `V = -m g l cos theta` (`theta = 0` hanging down), the torque less the viscous damping as
/// the generalised force; semi-implicit Euler, dt = 0.02. Its parameters are run-time, so the
/// energies read them.
#[costate::model]
pub mod lagrangian_pendulum {
    /// Angle, then rate.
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

    /// The point mass's kinetic energy.
    #[kinetic_energy]
    pub fn kinetic(x: &State, p: &Pendulum) -> f64 {
        0.5 * p.m * (p.l * x.omega).powi(2)
    }

    /// Its potential energy (height `-l cos theta`).
    #[potential_energy]
    pub fn potential(x: &State, p: &Pendulum) -> f64 {
        -p.m * G * p.l * x.theta.cos()
    }

    /// The torque and the damping.
    #[dynamics(lagrangian, integrator = semi_implicit_euler, dt = 0.02)]
    pub fn forces(x: &State, u: &Control, p: &Pendulum) -> [f64; 1] {
        [u.tau - p.b * x.omega]
    }
}
