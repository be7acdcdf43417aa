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
        let n = x.p;
        let mut a = 0.0;
        for i in 0..n {
            a += x.v;
        }
        State { p: x.v, v: a }
    }
}

fn main() {}
