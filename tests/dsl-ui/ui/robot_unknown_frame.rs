#![allow(dead_code)]

// a frame the URDF does not have: the error is on the name and lists the frames. (trybuild
// builds this file in `target/tests/trybuild/costate-tests`, the CARGO_MANIFEST_DIR the path
// is relative to, four levels below the workspace.)
#[costate::model]
mod m {
    #[robot(
        urdf = "../../../../codegen/tests/fixtures/robots/ur5.urdf",
        integrator = rk4,
        dt = 0.01
    )]
    pub struct Ur5;

    #[terminal_cost]
    fn reach(x: &State) -> f64 {
        let p = frame_position("gripper", x);
        p[0] * p[0]
    }
}

fn main() {}
