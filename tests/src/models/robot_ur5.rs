/// The UR5 arm of example-robot-data 6.0.0 (the committed, stripped URDF that
/// `codegen/tests/rigid_body.rs` checks against Pinocchio), declared from its URDF: six joints,
/// RK4 at 10 ms, stage mode by the default rule; the cost reaches an end-effector position,
/// and `pose` uses every other call a robot's cost bodies have (orientation, velocity, gravity
/// torques, placement) for their derivative checks.
#[costate::model]
pub mod robot_ur5 {
    /// The arm (its parameters: gravity).
    #[robot(
        urdf = "../codegen/tests/fixtures/robots/ur5.urdf",
        integrator = rk4,
        dt = 0.01
    )]
    pub struct Ur5;

    /// An end-effector position target and the weights of the reach.
    #[cost_inputs]
    pub struct Reach {
        /// Target position of `ee_link` in the world (m).
        #[default = [0.4, 0.2, 0.5]]
        pub target: [f64; 3],
        /// Weight of the position error along the way.
        #[default = 10.0]
        pub position: f64,
        /// Weight of the position error at the end.
        #[default = 1e5]
        pub arrival: f64,
        /// Weight of the joint velocities at the end.
        #[default = 100.0]
        pub rest: f64,
        /// Weight of the joint velocities.
        #[default = 0.1]
        pub velocity: f64,
        /// Weight of the torques.
        #[default = 1e-3]
        pub torque: f64,
    }

    /// Half the squared distance of `ee_link` from the target.
    pub fn miss(x: &State, c: &Reach) -> f64 {
        let p = frame_position("ee_link", x);
        0.5 * ((p[0] - c.target[0]).powi(2)
            + (p[1] - c.target[1]).powi(2)
            + (p[2] - c.target[2]).powi(2))
    }

    /// Reach, slowly, cheaply.
    #[stage_cost]
    pub fn running(x: &State, u: &Control, c: &Reach) -> f64 {
        let mut effort = 0.0;
        let mut speed = 0.0;
        for i in 0..6 {
            effort += u.tau[i].powi(2);
            speed += x.v[i].powi(2);
        }
        c.position * miss(x, c) + 0.5 * c.velocity * speed + 0.5 * c.torque * effort
    }

    /// Be there, at rest.
    #[terminal_cost]
    pub fn arrive(x: &State, c: &Reach) -> f64 {
        let mut speed = 0.0;
        for i in 0..6 {
            speed += x.v[i].powi(2);
        }
        c.arrival * miss(x, c) + 0.5 * c.rest * speed
    }

    /// A target orientation of `ee_link` and the weights of a cost that uses every robot call.
    #[cost_inputs]
    pub struct PoseTask {
        /// Target rotation of `ee_link` in the world, row by row.
        #[default = [0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0]]
        pub rotation: [f64; 9],
        /// Weight of the orientation distance `1 - cos(theta)`.
        #[default = 1.0]
        pub turn: f64,
        /// Weight of the orientation error's square.
        #[default = 0.5]
        pub align: f64,
        /// Weight of `ee_link`'s velocity.
        #[default = 0.1]
        pub still: f64,
        /// Weight of the torques less the gravity torques.
        #[default = 1e-2]
        pub hold: f64,
        /// Target position of `ee_link` in the world, with `rotation` its target placement.
        #[default = [0.4, 0.2, 0.5]]
        pub position: [f64; 3],
        /// Weight of the placement error's square (`log6`).
        #[default = 0.5]
        pub place: f64,
    }

    /// Turn `ee_link` to the target, slowly, with torques near gravity compensation; and keep
    /// `tool0` upright (a rotation entry as a cost).
    #[stage_cost]
    pub fn pose(x: &State, u: &Control, c: &PoseTask) -> f64 {
        let e = orientation_error("ee_link", x, c.rotation);
        let w = frame_velocity("ee_link", x);
        let g = gravity_torque(x);
        let r = frame_rotation("tool0", x);
        let m = placement_error("ee_link", x, c.rotation, c.position);
        let mut place = 0.0;
        for i in 0..6 {
            place += m[i].powi(2);
        }
        let mut hold = 0.0;
        let mut speed = 0.0;
        for i in 0..6 {
            hold += (u.tau[i] - g[i]).powi(2);
            speed += w[i].powi(2);
        }
        c.turn * orientation_distance("ee_link", x, c.rotation)
            + 0.5 * c.align * (e[0].powi(2) + e[1].powi(2) + e[2].powi(2))
            + 0.5 * c.still * speed
            + 0.5 * c.hold * hold
            + (1.0 - r[2][2])
            + 0.5 * c.place * place
    }

    /// `ee_link` turned as `upper_arm_link` is (a frame's rotation as the target; not
    /// `tool0`, which is fixed to the same body, so the cost would be constant).
    #[terminal_cost]
    pub fn pose_end(x: &State, c: &PoseTask) -> f64 {
        c.turn * orientation_distance("ee_link", x, frame_rotation("upper_arm_link", x))
    }
}
