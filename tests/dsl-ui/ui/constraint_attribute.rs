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

    #[terminal_constraint]
    fn a(x: &State) -> [f64; 1] {
        [x.v]
    }

    #[terminal_constraint(ge)]
    fn b(x: &State) -> [f64; 1] {
        [x.v]
    }

    #[terminal_constraint(kinds = [eq, lt])]
    fn c(x: &State) -> [f64; 2] {
        [x.p, x.v]
    }

    #[stage_constraint(kinds = [eq, le, le])]
    fn d(x: &State, u: &Control) -> [f64; 2] {
        [x.p, u.f]
    }

    #[stage_constraint(eq, le)]
    fn e(x: &State, u: &Control) -> [f64; 2] {
        [x.p, u.f]
    }
}

fn main() {}
