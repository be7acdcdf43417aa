#![allow(dead_code)]
//! A step the macro cannot evaluate is checked where the compiler does: `const _: () = assert!(DT > 0.0 ..)`, at the `dt` expression.

const STEP: f64 = -0.05;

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

    #[dynamics(continuous, integrator = euler, dt = super::STEP)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

fn main() {}
