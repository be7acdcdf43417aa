#![allow(dead_code)]

#[costate::model]
mod m {
    #[state]
    pub struct State {
        pub q: [f64; 2],
        pub qd: [f64; 2],
    }

    #[control]
    pub struct Control {
        pub tau: [f64; 2],
    }

    #[kinetic_energy]
    fn kinetic(x: &State) -> f64 {
        0.5 * (x.q[0].powi(2) + x.q[1].powi(2))
    }

    #[potential_energy]
    fn potential(x: &State) -> f64 {
        9.81 * x.q[0].sin()
    }

    #[dynamics(lagrangian, integrator = rk4, dt = 0.01)]
    fn forces(x: &State, u: &Control) -> [f64; 2] {
        u.tau
    }
}

fn main() {}
