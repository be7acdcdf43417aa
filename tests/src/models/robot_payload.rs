/// The slider of `robot_slider.rs` carrying a payload at its `tool` frame
/// (`#[robot(.., payload = "tool")]`): its params are gravity, `payload_mass` and
/// `payload_com` (in the tool's coordinates), all three run-time parameters of the dynamics
/// and of their parameter Jacobian. Checked against Pinocchio's model with that point mass
/// appended (`codegen/tests/fixtures/robots/slider_payload.json`) in `tests/robot_payload.rs`.
#[costate::model]
pub mod robot_payload {
    /// The arm and what it holds (its parameters: gravity, the payload's mass and centre).
    #[robot(
        urdf = "../codegen/tests/fixtures/robots/slider.urdf",
        payload = "tool",
        integrator = semi_implicit_euler,
        dt = 0.01
    )]
    pub struct Carrier;

    /// Cheap torques.
    #[stage_cost]
    pub fn effort(_x: &State, u: &Control) -> f64 {
        0.5e-2 * (u.tau[0].powi(2) + u.tau[1].powi(2))
    }

    /// The tool at rest at the origin's height.
    #[terminal_cost]
    pub fn arrive(x: &State) -> f64 {
        let p = frame_position("tool", x);
        50.0 * p[2].powi(2) + 0.5 * (x.v[0].powi(2) + x.v[1].powi(2))
    }
}
