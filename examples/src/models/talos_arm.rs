// The left arm of PAL's TALOS from its URDF: the plant of Crocoddyl's own arm benchmark, solved
// by the `talos_arm` example and by Crocoddyl in `scripts/compare_crocoddyl_arm.py`. Behind the
// cargo feature `talos`: its URDF may not be committed (CC BY-NC-ND 3.0), so it is written on the
// machine by `peers/talos_arm_urdf.py` into `examples/robots/` (gitignored) first.

/// talos_left_arm of example-robot-data 6.0.0 (the file `peers/talos_arm_urdf.py` writes: the
/// stripped URDF without the joints' `<dynamics>`, which Crocoddyl's ABA ignores): 7 revolute
/// joints (`arm_left_2_joint` .. `arm_left_7_joint`, `gripper_left_joint`), state `q, v` (14),
/// torques `tau` (7); one semi-implicit Euler step of 10 ms (Crocoddyl's
/// `IntegratedActionModelEuler`: the velocity first, then the position with the new velocity),
/// stage mode.
///
/// The task (`Benchmark`) is Crocoddyl's `benchmark/factory/arm.hpp`: the frame
/// `gripper_left_joint` to the placement `SE3(identity, (0, 0, 0.4))`, each cost Crocoddyl's
/// `0.5 |r|^2` of its residual (`ActivationModelQuad`), the running ones times `dt` (as
/// `IntegratedActionModelEuler` integrates them): per knot `dt (wp 0.5 |log6(M*^-1 M)|^2 + wx
/// 0.5 |x|^2 + wu 0.5 |tau|^2)` (the state residual from Crocoddyl's default reference, the
/// neutral configuration at rest, `state.zero()`; the control's from zero), at the end `Wp 0.5
/// |log6(M*^-1 M)|^2`, with `wp = 1`, `wx = wu = 0.1`, `Wp = 1000`. Written as residuals
/// (`#[stage_residual]`, `#[terminal_residual]`), since Crocoddyl's residual costs give the
/// solver the Gauss-Newton Hessian `R' W R` (`costate::ddp::GaussNewton` here): the exact one
/// of the placement cost far from the target is indefinite.
#[cfg(feature = "talos")]
#[costate::model]
pub mod talos_arm {
    /// The arm (its run-time parameters: gravity).
    #[robot(
        urdf = "robots/talos_left_arm.urdf",
        integrator = semi_implicit_euler,
        dt = 0.01
    )]
    pub struct TalosArm;

    /// The target placement of the gripper (Crocoddyl's benchmark's).
    #[cost_inputs]
    pub struct Benchmark {
        /// Target rotation of `gripper_left_joint` in the world, row by row.
        #[default = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]]
        pub rotation: [f64; 9],
        /// Target position of `gripper_left_joint` in the world (m).
        #[default = [0.0, 0.0, 0.4]]
        pub position: [f64; 3],
    }

    /// The running placement weight, `dt` times the benchmark's 1.
    pub const PLACEMENT: f64 = 0.01;
    /// The running state and control regularisation weight, `dt` times the benchmark's 0.1.
    pub const REGULARISATION: f64 = 0.001;
    /// The terminal placement weight (no `dt`).
    pub const ARRIVAL: f64 = 1000.0;

    /// The running residual, Crocoddyl's three stacked: the gripper's `log6(M*^-1 M)` (6), the
    /// state from Crocoddyl's default reference `q = 0, v = 0` (14) and the torques (7); the
    /// cost is `0.5 r' W r`, `W` the benchmark's weights times `dt` (as
    /// `IntegratedActionModelEuler` integrates the running cost).
    #[stage_residual(weights = [PLACEMENT, PLACEMENT, PLACEMENT, PLACEMENT, PLACEMENT, PLACEMENT, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION, REGULARISATION])]
    pub fn running(x: &State, u: &Control, c: &Benchmark) -> [f64; 27] {
        let m = placement_error("gripper_left_joint", x, c.rotation, c.position);
        [
            m[0], m[1], m[2], m[3], m[4], m[5], x.q[0], x.q[1], x.q[2], x.q[3], x.q[4], x.q[5],
            x.q[6], x.v[0], x.v[1], x.v[2], x.v[3], x.v[4], x.v[5], x.v[6], u.tau[0], u.tau[1],
            u.tau[2], u.tau[3], u.tau[4], u.tau[5], u.tau[6],
        ]
    }

    /// The terminal residual: the gripper's `log6(M*^-1 M)`, weighed by `ARRIVAL` (no `dt`).
    #[terminal_residual(weights = [ARRIVAL, ARRIVAL, ARRIVAL, ARRIVAL, ARRIVAL, ARRIVAL])]
    pub fn arrive(x: &State, c: &Benchmark) -> [f64; 6] {
        placement_error("gripper_left_joint", x, c.rotation, c.position)
    }
}
