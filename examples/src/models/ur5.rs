// The UR5 arm from its URDF, for the Pinocchio comparison's timing binary.

/// The UR5 of example-robot-data 6.0.0 (the stripped URDF committed with the engine's
/// Pinocchio fixtures): 6 revolute joints, state `q, v` (12), torques `tau` (6); one
/// semi-implicit Euler step of 10 ms, stage mode. No costs: `peer_pinocchio` times its state
/// derivative (`Ode::rate`, the forward dynamics) and their Jacobians.
#[costate::model]
pub mod ur5 {
    /// The arm (its run-time parameters: gravity).
    #[robot(
        urdf = "../codegen/tests/fixtures/robots/ur5.urdf",
        integrator = semi_implicit_euler,
        dt = 0.01
    )]
    pub struct Ur5;
}
