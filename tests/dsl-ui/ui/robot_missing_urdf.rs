#![allow(dead_code)]

// a URDF path that names no file: the error is on the literal
#[costate::model]
mod m {
    #[robot(urdf = "robots/no_such_arm.urdf", integrator = rk4, dt = 0.01)]
    pub struct Arm;
}

fn main() {}
