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

    // the second row is a constant: no solver can change it
    #[terminal_constraint(eq)]
    fn at_rest(x: &State) -> [f64; 2] {
        [x.v, 1.0]
    }

    // a stage row of the inputs alone
    #[cost_inputs]
    pub struct Limit {
        pub f_max: f64,
    }

    #[stage_constraint(le)]
    fn push(x: &State, u: &Control, c: &Limit) -> [f64; 2] {
        [u.f - c.f_max, c.f_max - 2.0]
    }
}

fn main() {}
