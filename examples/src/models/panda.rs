// The Franka Emika Panda arm from its URDF, the `panda_reach` example's plant, with its reach
// to an end-effector pose as the costs.

/// The Panda of example-robot-data 6.0.0 (the stripped URDF committed with the engine's
/// Pinocchio fixtures, its hand rigid): 7 revolute joints, state `q, v` (14), torques `tau`
/// (7, bounded by the URDF's `EFFORT_LIMIT`: 87 N m on the first four, 12 N m on the wrist);
/// one semi-implicit Euler step of 10 ms (Crocoddyl's `IntegratedActionModelEuler`: the
/// velocity first, then the position with the new velocity), derivatives through the ODE's
/// own kernels (stage mode, the default rule for an ODE of this size).
///
/// The task (`Reach`): bring `panda_hand_tcp` (the tool centre point between the fingers) to
/// a position and orientation, at rest. Per knot `0.5 wp |p - p*|^2 + wr (1 - cos theta) +
/// 0.5 wq |q - q0|^2 + 0.5 wv |v|^2 + 0.5 wu |tau - g(q)|^2` (`theta` the angle from the target
/// orientation; the torque paid relative to gravity compensation, so holding still is free),
/// at the end `0.5 Wp |p - p*|^2 + Wr (1 - cos theta) + 0.5 Wv |v|^2`.
#[costate::model]
pub mod panda {
    /// The arm (its run-time parameters: gravity).
    #[robot(
        urdf = "../codegen/tests/fixtures/robots/panda.urdf",
        integrator = semi_implicit_euler,
        dt = 0.01
    )]
    pub struct Panda;

    /// The target pose and the weights.
    #[cost_inputs]
    pub struct Reach {
        /// Target position of the tool in the world (m).
        #[default = [0.45, -0.3, 0.35]]
        pub position: [f64; 3],
        /// Target rotation of the tool in the world, row by row: pointing down (its `z` along
        /// the world's `-z`), its `x` along the world's `-y`.
        #[default = [0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]]
        pub rotation: [f64; 9],
        /// The posture the redundancy is pulled towards (the start).
        #[default = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]]
        pub posture: [f64; 7],
        /// Weight of the position error along the way.
        #[default = 1.0]
        pub position_weight: f64,
        /// Weight of the orientation distance along the way.
        #[default = 0.1]
        pub rotation_weight: f64,
        /// Weight of the posture.
        #[default = 1e-3]
        pub posture_weight: f64,
        /// Weight of the joint velocities.
        #[default = 1e-2]
        pub velocity_weight: f64,
        /// Weight of the torques beyond gravity compensation.
        #[default = 1e-3]
        pub torque_weight: f64,
        /// Weight of the position error at the end.
        #[default = 1e4]
        pub arrival_position: f64,
        /// Weight of the orientation distance at the end.
        #[default = 1e3]
        pub arrival_rotation: f64,
        /// Weight of the joint velocities at the end.
        #[default = 10.0]
        pub rest: f64,
    }

    /// Half the squared distance of the tool from the target position.
    pub fn miss(x: &State, c: &Reach) -> f64 {
        let p = frame_position("panda_hand_tcp", x);
        0.5 * ((p[0] - c.position[0]).powi(2)
            + (p[1] - c.position[1]).powi(2)
            + (p[2] - c.position[2]).powi(2))
    }

    /// Half the squared joint velocities.
    pub fn speed(x: &State) -> f64 {
        let mut s = 0.0;
        for i in 0..7 {
            s += 0.5 * x.v[i].powi(2);
        }
        s
    }

    /// Move towards the pose, cheaply, near the posture.
    #[stage_cost]
    pub fn running(x: &State, u: &Control, c: &Reach) -> f64 {
        let g = gravity_torque(x);
        let (mut effort, mut posture) = (0.0, 0.0);
        for i in 0..7 {
            effort += 0.5 * (u.tau[i] - g[i]).powi(2);
            posture += 0.5 * (x.q[i] - c.posture[i]).powi(2);
        }
        c.position_weight * miss(x, c)
            + c.rotation_weight * orientation_distance("panda_hand_tcp", x, c.rotation)
            + c.posture_weight * posture
            + c.velocity_weight * speed(x)
            + c.torque_weight * effort
    }

    /// Be there, turned, at rest.
    #[terminal_cost]
    pub fn arrive(x: &State, c: &Reach) -> f64 {
        c.arrival_position * miss(x, c)
            + c.arrival_rotation * orientation_distance("panda_hand_tcp", x, c.rotation)
            + c.rest * speed(x)
    }
}
