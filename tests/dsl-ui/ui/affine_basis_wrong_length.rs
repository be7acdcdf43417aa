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

    #[basis]
    fn phi(x: &State) -> [f64; 3] {
        [x.p * x.p, x.p * x.v]
    }
}

fn main() {}
