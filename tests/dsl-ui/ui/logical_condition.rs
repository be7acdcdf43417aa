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

    #[dynamics(continuous, integrator = rk4, dt = 0.1)]
    fn f(x: &State, u: &Control) -> State {
        let a = if x.p > 0.0 && x.v > 0.0 { 1.0 } else { 0.0 };
        State { p: x.v, v: a }
    }
}

fn main() {}
