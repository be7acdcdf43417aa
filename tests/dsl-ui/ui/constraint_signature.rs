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
        State { p: x.v, v: u.f }
    }

    #[terminal_constraint(eq)]
    fn at_rest(x: &State) -> f64 {
        x.v
    }

    #[stage_constraint(le)]
    fn push(x: &State, u: &Control) -> [f64; 0] {
        []
    }

    #[stage_constraint(le)]
    fn pull(x: &State) -> [f64; 1] {
        [x.p]
    }
}

fn main() {}
