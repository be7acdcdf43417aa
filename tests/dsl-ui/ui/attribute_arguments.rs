#![allow(dead_code)]

#[costate::model(fast)]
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

    #[dynamics(continuous, integrator = rk4, dt = 0.1)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

fn main() {}
