#![allow(dead_code)]

// a payload at a frame the URDF does not have: the error is on the name and lists the frames,
// as a cost body's `frame_position` does; and a payload on a frame of the fixed base, which
// would change no dynamics. (trybuild builds this file in
// `target/tests/trybuild/costate-tests`, the CARGO_MANIFEST_DIR the path is relative to, four
// levels below the workspace.)
#[costate::model]
mod unknown {
    #[robot(
        urdf = "../../../../codegen/tests/fixtures/robots/slider.urdf",
        payload = "gripper",
        integrator = rk4,
        dt = 0.01
    )]
    pub struct Slider;
}

#[costate::model]
mod on_the_base {
    #[robot(
        urdf = "../../../../codegen/tests/fixtures/robots/slider.urdf",
        payload = "base",
        integrator = rk4,
        dt = 0.01
    )]
    pub struct Slider;
}

#[costate::model]
mod not_a_name {
    #[robot(
        urdf = "../../../../codegen/tests/fixtures/robots/slider.urdf",
        payload = tool,
        integrator = rk4,
        dt = 0.01
    )]
    pub struct Slider;
}

fn main() {}
