/// The rocket orbit injection of seed 002 (Bryson and Ho), as
/// `costate_codegen::models::rocket_ode`: `x = (r, w, v, m)`, thrust angle `phi`; one RK4
/// step of 3.32 / 100.
#[costate::model]
pub mod rocket {
    /// Radius, radial and tangential velocity, mass.
    #[state]
    pub struct State {
        /// Radius.
        pub r: f64,
        /// Radial velocity.
        pub w: f64,
        /// Tangential velocity.
        pub v: f64,
        /// Mass.
        pub m: f64,
    }

    /// Thrust direction.
    #[control]
    pub struct Control {
        /// Thrust angle (rad).
        pub phi: f64,
    }

    const MU: f64 = 1.0;
    const THRUST: f64 = 0.1405;
    const MDOT: f64 = 0.0749;

    /// The equations of motion in the orbital plane.
    #[dynamics(continuous, integrator = rk4, dt = 0.0332)]
    pub fn f(x: &State, u: &Control) -> State {
        let accel = THRUST / x.m;
        State {
            r: x.w,
            w: x.v.powi(2) / x.r - MU / x.r.powi(2) + accel * u.phi.sin(),
            v: -x.w * x.v / x.r + accel * u.phi.cos(),
            m: -MDOT,
        }
    }

    /// Seed 002 maximises the final radius: its terminal cost is `-r`.
    #[terminal_cost]
    pub fn final_radius(x: &State) -> f64 {
        -x.r
    }
}
