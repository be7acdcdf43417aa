// The UR5 arm from its URDF: the Pinocchio comparison's timing binary, and the `ur5_mpc`
// example's plant with its tool-tracking costs.

/// The UR5 of example-robot-data 6.0.0 (the stripped URDF committed with the engine's
/// Pinocchio fixtures): 6 revolute joints, state `q, v` (12), torques `tau` (6, bounded by the
/// URDF's `EFFORT_LIMIT`: 150 N m on the first three, 28 N m on the wrist); one semi-implicit
/// Euler step of 10 ms, stage mode. `peer_pinocchio` times its state derivative (`Ode::rate`,
/// the forward dynamics) and their Jacobians.
///
/// The task (`Track`, the inputs of the costs `Follow` and `Arrive`): the tool flange `tool0`
/// at a target position that may differ per knot (a moving reference, through
/// `costate::model::PerKnot`). Per knot
/// `0.5 wp |p - p*|^2 + 0.5 wv |v|^2 + 0.5 wu |tau - g(q)|^2` (torque paid beyond gravity
/// compensation), at the end `0.5 Wp |p - p*|^2 + 0.5 Wv |v|^2`.
#[costate::model]
pub mod ur5 {
    /// The arm (its run-time parameters: gravity).
    #[robot(
        urdf = "../codegen/tests/fixtures/robots/ur5.urdf",
        integrator = semi_implicit_euler,
        dt = 0.01
    )]
    pub struct Ur5;

    /// The tool's target at a knot and the weights.
    #[cost_inputs]
    pub struct Track {
        /// Target position of `tool0` in the world (m).
        #[default = [0.4, 0.2, 0.4]]
        pub target: [f64; 3],
        /// Weight of the position error along the horizon.
        #[default = 100.0]
        pub position_weight: f64,
        /// Weight of the joint velocities along the horizon.
        #[default = 0.1]
        pub velocity_weight: f64,
        /// Weight of the torques beyond gravity compensation.
        #[default = 1e-4]
        pub torque_weight: f64,
        /// Weight of the position error at the horizon's end.
        #[default = 1000.0]
        pub final_position_weight: f64,
        /// Weight of the joint velocities at the horizon's end.
        #[default = 1.0]
        pub final_velocity_weight: f64,
    }

    /// Half the squared distance of the tool from the target.
    pub fn miss(x: &State, c: &Track) -> f64 {
        let p = frame_position("tool0", x);
        0.5 * ((p[0] - c.target[0]).powi(2)
            + (p[1] - c.target[1]).powi(2)
            + (p[2] - c.target[2]).powi(2))
    }

    /// Half the squared joint velocities.
    pub fn speed(x: &State) -> f64 {
        let mut s = 0.0;
        for i in 0..6 {
            s += 0.5 * x.v[i].powi(2);
        }
        s
    }

    /// Follow the target, calmly, paying for torque beyond holding the arm up.
    #[stage_cost]
    pub fn follow(x: &State, u: &Control, c: &Track) -> f64 {
        let g = gravity_torque(x);
        let mut effort = 0.0;
        for i in 0..6 {
            effort += 0.5 * (u.tau[i] - g[i]).powi(2);
        }
        c.position_weight * miss(x, c) + c.velocity_weight * speed(x) + c.torque_weight * effort
    }

    /// Be on the target at the horizon's end, slowing down.
    #[terminal_cost]
    pub fn arrive(x: &State, c: &Track) -> f64 {
        c.final_position_weight * miss(x, c) + c.final_velocity_weight * speed(x)
    }
}
