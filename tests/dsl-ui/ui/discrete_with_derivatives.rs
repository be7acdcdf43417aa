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

    #[dynamics(discrete, derivatives = stages)]
    fn f(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }
}

fn main() {}
