#![allow(dead_code)]

#[costate::model]
mod m {
    #[state]
    pub struct State {
        pub q: [f64; 2],
        pub qd: f64,
    }

    #[control]
    pub struct Control {
        pub tau: f64,
    }

    #[kinetic_energy]
    fn kinetic(x: &State) -> f64 {
        0.5 * x.qd.powi(2)
    }

    #[potential_energy]
    fn potential(x: &State) -> f64 {
        x.q[0]
    }

    #[dynamics(lagrangian, integrator = rk4, dt = 0.01)]
    fn forces(x: &State, u: &Control) -> [f64; 1] {
        [u.tau]
    }
}

fn main() {}
