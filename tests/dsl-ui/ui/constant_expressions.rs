#![allow(dead_code)]
//! `dt`, defaults and f64 consts are constant expressions: each misuse at its token.

const OUTSIDE: f64 = 0.1;

fn gain() -> f64 {
    2.0
}

#[costate::model]
mod call {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    fn step_size() -> f64 {
        0.1
    }

    #[dynamics(continuous, integrator = rk4, dt = step_size())]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod integer {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[dynamics(continuous, integrator = rk4, dt = 1 / 10.0)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod not_positive {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    const H: f64 = 0.05;

    #[dynamics(continuous, integrator = rk4, dt = H - 2.0 * H)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod method {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[dynamics(continuous, integrator = rk4, dt = 2.0_f64.sqrt())]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod comparison {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[dynamics(continuous, integrator = rk4, dt = 0.1 % 0.05)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod default_call {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[params]
    pub struct Params {
        #[default = [1.0, super::gain()]]
        pub k: [f64; 2],
    }

    #[dynamics(continuous, integrator = rk4, dt = 0.1)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod model_const_unseen {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    const C: f64 = super::OUTSIDE * 2.0;

    #[dynamics(continuous, integrator = rk4, dt = 0.1)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod usize_as_f64 {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    const N: usize = 10;

    #[dynamics(continuous, integrator = rk4, dt = 1.0 / N)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod unrolled_unseen {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[dynamics(continuous, integrator = rk4, dt = super::OUTSIDE, derivatives = unrolled)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

#[costate::model]
mod body_reads_unseen {
    #[state]
    pub struct State {
        pub p: f64,
        pub v: f64,
    }

    #[control]
    pub struct Control {
        pub f: f64,
    }

    #[dynamics(continuous, integrator = rk4, dt = super::OUTSIDE)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f * DT }
    }
}

fn main() {}
