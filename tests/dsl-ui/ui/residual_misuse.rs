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


    #[cost_inputs]
    pub struct Weights {
        pub w: [f64; 2],
        pub k: f64,
    }

    // a weight per row: three for two rows
    #[stage_residual(weights = [1.0, 2.0, 3.0])]
    fn a(x: &State, u: &Control) -> [f64; 2] {
        [x.p, u.f]
    }

    // the field is a scalar, not one weight per row
    #[stage_residual(weights = k)]
    fn b(x: &State, u: &Control, c: &Weights) -> [f64; 2] {
        [x.p, c.k * u.f]
    }

    #[terminal_residual(weights = [-1.0])]
    fn c(x: &State) -> [f64; 1] {
        [x.v]
    }

    #[terminal_residual]
    fn d(x: &State) -> [f64; 1] {
        [x.v]
    }

    #[terminal_residual(weights = [1.0])]
    fn e(x: &State) -> f64 {
        x.v
    }
}

fn main() {}
