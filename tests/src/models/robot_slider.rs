/// A small robot declared from its URDF (`codegen/tests/fixtures/robots/slider.urdf`, written
/// by `peers/pinocchio_fixtures.py` and checked against Pinocchio in
/// `codegen/tests/rigid_body.rs`): a revolute shoulder with damping and friction, a prismatic
/// slide with damping, a fixed tool. Semi-implicit Euler at 10 ms, the derivatives mode the
/// default rule gives it. Its whole expansion is `model-dsl`'s robot snapshot (the kernels'
/// bodies elided), and `embedded/` builds it without std; the path is relative to a crate one
/// level below the workspace (`tests/`, `model-dsl/`, `embedded/`).
#[costate::model]
pub mod robot_slider {
    /// The arm (its parameters: gravity).
    #[robot(
        urdf = "../codegen/tests/fixtures/robots/slider.urdf",
        integrator = semi_implicit_euler,
        dt = 0.01
    )]
    pub struct Slider;

    /// Where the tool should be and the weights of getting it there.
    #[cost_inputs]
    pub struct Place {
        /// Target position of `tool` in the world (m).
        #[default = [0.3, 0.0, 0.2]]
        pub target: [f64; 3],
        /// Weight of the miss at the end.
        #[default = 100.0]
        pub arrival: f64,
        /// Weight of the torques along the way.
        #[default = 1e-2]
        pub torque: f64,
    }

    /// Cheap torques.
    #[stage_cost]
    pub fn effort(_x: &State, u: &Control, c: &Place) -> f64 {
        0.5 * c.torque * (u.tau[0].powi(2) + u.tau[1].powi(2))
    }

    /// The tool at the target.
    #[terminal_cost]
    pub fn arrive(x: &State, c: &Place) -> f64 {
        let p = frame_position("tool", x);
        0.5 * c.arrival
            * ((p[0] - c.target[0]).powi(2)
                + (p[1] - c.target[1]).powi(2)
                + (p[2] - c.target[2]).powi(2))
    }
}
