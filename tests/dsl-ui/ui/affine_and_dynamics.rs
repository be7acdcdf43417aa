#![allow(dead_code)]

#[costate::model]
mod m {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[drift]
    fn f(x: &State) -> State {
        State { p: x.v, v: -x.p }
    }

    #[input_gain]
    fn g(x: &State) -> [[f64; 1]; 2] {
        [[0.0], [1.0]]
    }

    #[state_cost]
    fn q(x: &State) -> f64 {
        x.p * x.p + x.v * x.v
    }

    #[dynamics(continuous, integrator = rk4, dt = 0.1)]
    fn step_rate(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

fn main() {}
