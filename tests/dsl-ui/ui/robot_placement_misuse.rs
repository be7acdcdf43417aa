#![allow(dead_code)]

// `placement_error` misused: the target position missing (three arguments for four), a
// position of two numbers, and a position where the rotation goes; each error is on the
// offending token.
#[costate::model]
mod m {
    #[robot(
        urdf = "../../../../codegen/tests/fixtures/robots/ur5.urdf",
        integrator = rk4,
        dt = 0.01
    )]
    pub struct Ur5;

    #[cost_inputs]
    pub struct Goal {
        pub rotation: [f64; 9],
        pub position: [f64; 3],
        pub flat: [f64; 2],
    }

    #[terminal_cost]
    fn no_position(x: &State, c: &Goal) -> f64 {
        let e = placement_error("ee_link", x, c.rotation);
        e[0]
    }

    #[terminal_cost]
    fn short_position(x: &State, c: &Goal) -> f64 {
        let e = placement_error("ee_link", x, c.rotation, c.flat);
        e[0]
    }

    #[stage_cost]
    fn swapped(x: &State, u: &Control, c: &Goal) -> f64 {
        let e = placement_error("ee_link", x, c.position, c.rotation);
        e[0] + u.tau[0]
    }
}

fn main() {}
