/// The examples' cart-pole (`examples/src/models/cartpole.rs`, `costate_codegen::models::
/// cartpole`) declared by its Lagrangian: the cart at `p`, the pole's point mass at `(p + l sin
/// theta, -l cos theta)` (`theta = 0` hanging down), the force on the cart as the generalised
/// force of `p`; one RK4 step of 0.05 s.
#[costate::model]
pub mod lagrangian_cartpole {
    /// Cart position and pole angle, then their rates.
    #[state]
    pub struct State {
        /// Cart position (m).
        pub p: f64,
        /// Pole angle from hanging down (rad).
        pub theta: f64,
        /// Cart velocity (m/s).
        pub v: f64,
        /// Pole rate (rad/s).
        pub omega: f64,
    }

    /// Horizontal force on the cart.
    #[control]
    pub struct Control {
        /// Force (N).
        pub force: f64,
    }

    /// Masses and pole length.
    #[params]
    pub struct Cartpole {
        /// Cart mass (kg).
        #[default = 1.0]
        pub mc: f64,
        /// Pole mass (kg).
        #[default = 0.3]
        pub mp: f64,
        /// Pole length (m).
        #[default = 0.5]
        pub l: f64,
    }

    const G: f64 = 9.81;

    /// The cart's and the pole mass's kinetic energies.
    #[kinetic_energy]
    pub fn kinetic(x: &State, c: &Cartpole) -> f64 {
        let (s, co) = x.theta.sin_cos();
        let (vx, vy) = (x.v + c.l * co * x.omega, c.l * s * x.omega);
        0.5 * c.mc * x.v.powi(2) + 0.5 * c.mp * (vx * vx + vy * vy)
    }

    /// The pole mass's height is `-l cos theta`.
    #[potential_energy]
    pub fn potential(x: &State, c: &Cartpole) -> f64 {
        -c.mp * G * c.l * x.theta.cos()
    }

    /// The force acts on the cart only.
    #[dynamics(lagrangian, integrator = rk4, dt = 0.05)]
    pub fn forces(_x: &State, u: &Control, _c: &Cartpole) -> [f64; 2] {
        [u.force, 0.0]
    }
}
