#![allow(dead_code)]

// the robot's cost calls misused: an unknown frame in `frame_rotation` (the error lists the
// frames), a missing target, a target that is not a rotation, and `gravity_torque` given a
// frame; each error is on the offending token.
#[costate::model]
mod m {
    #[robot(
        urdf = "../../../../codegen/tests/fixtures/robots/ur5.urdf",
        integrator = rk4,
        dt = 0.01
    )]
    pub struct Ur5;

    #[cost_inputs]
    pub struct A {
        pub w: f64,
    }

    #[cost_inputs]
    pub struct B {
        pub target: [f64; 3],
    }

    #[terminal_cost]
    fn unknown(x: &State, a: &A) -> f64 {
        let r = frame_rotation("gripper", x);
        a.w * r[0][0]
    }

    #[stage_cost]
    fn no_target(x: &State, u: &Control, a: &A) -> f64 {
        a.w * orientation_distance("ee_link", x) + u.tau[0]
    }

    #[terminal_cost]
    fn not_a_rotation(x: &State, b: &B) -> f64 {
        let e = orientation_error("ee_link", x, b.target);
        e[0]
    }

    #[stage_cost]
    fn frame_of_gravity(x: &State, u: &Control, b: &B) -> f64 {
        let g = gravity_torque("ee_link", x);
        g[0] * u.tau[0] * b.target[0]
    }
}

fn main() {}
