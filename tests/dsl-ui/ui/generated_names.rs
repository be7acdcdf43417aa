#![allow(dead_code)]
//! The names the macro emits (`DT`, a type per cost named after its fn) are not the user's to take.

#[costate::model]
mod dt_taken {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    pub const DT: f64 = 0.1;

    #[dynamics(continuous, integrator = rk4, dt = 0.1)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod cost_type_taken {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[cost_inputs]
    pub struct Pose {
        pub target: f64,
    }

    #[dynamics(discrete)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }

    #[stage_cost]
    fn pose(x: &State, u: &Control, c: &Pose) -> f64 {
        (x.p - c.target).powi(2) + u.f.powi(2)
    }

    #[terminal_cost]
    fn model(x: &State) -> f64 {
        x.v.powi(2)
    }
}

fn main() {}
