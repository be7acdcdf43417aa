/// The planar quadrotor of Tedrake's *Underactuated Robotics* (`Quadrotor2D`, ch. 3): a rigid
/// body in the vertical plane lifted by two rotors at `+-l` along its body axis, each pushing
/// along the body's up direction `(-sin theta, cos theta)`. `theta = 0` is level, positive
/// counter-clockwise, so the right rotor (`t1`, at `+l`) turns it counter-clockwise:
///
/// ```text
/// m xdd = -(t1 + t2) sin theta,   m ydd = (t1 + t2) cos theta - m g,   I thetadd = l (t1 - t2)
/// ```
///
/// Mass, inertia and arm length are run-time parameters with Tedrake's values (0.486 kg,
/// 0.00383 kg m^2, 0.25 m); one RK4 step of 0.02 s. Hovering takes `m g / 2` = 2.38383 N per
/// rotor.
#[costate::model]
pub mod quadrotor {
    /// Position and attitude in the vertical plane, and their rates.
    #[state]
    pub struct State {
        /// Horizontal position (m).
        pub x: f64,
        /// Height (m).
        pub y: f64,
        /// Attitude from level, counter-clockwise (rad).
        pub theta: f64,
        /// Horizontal velocity (m/s).
        pub xd: f64,
        /// Vertical velocity (m/s).
        pub yd: f64,
        /// Attitude rate (rad/s).
        pub thetad: f64,
    }

    /// The two rotor thrusts.
    #[control]
    pub struct Control {
        /// Thrust of the right rotor, at `+l` along the body axis (N).
        pub t1: f64,
        /// Thrust of the left rotor, at `-l` (N).
        pub t2: f64,
    }

    /// Mass, inertia and arm length.
    #[params]
    pub struct Quadrotor {
        /// Mass (kg).
        #[default = 0.486]
        pub m: f64,
        /// Moment of inertia about the axis normal to the plane (kg m^2).
        #[default = 0.00383]
        pub inertia: f64,
        /// Distance of each rotor from the centre (m).
        #[default = 0.25]
        pub l: f64,
    }

    /// Gravity (m/s^2), along `-y`.
    pub const G: f64 = 9.81;

    /// The task: a target state, diagonal weights, and the thrust the effort is measured from.
    #[cost_inputs]
    pub struct Task {
        /// Target state `(x, y, theta, xd, yd, thetad)`: hovering at `(2, 1)`.
        #[default = [2.0, 1.0, 0.0, 0.0, 0.0, 0.0]]
        pub target: [f64; 6],
        /// Running state weights.
        #[default = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
        pub q: [f64; 6],
        /// Terminal state weights.
        #[default = [1000.0, 1000.0, 1000.0, 100.0, 100.0, 100.0]]
        pub qf: [f64; 6],
        /// Effort weight, on the thrusts' departure from `u_ref`.
        #[default = 1.0]
        pub r: f64,
        /// The reference thrust per rotor: hover for the default mass, `0.486 * 9.81 / 2`.
        #[default = 2.38383]
        pub u_ref: f64,
    }

    /// Newton's and Euler's laws of the rigid body in the plane.
    #[dynamics(continuous, integrator = rk4, dt = 0.02)]
    pub fn f(x: &State, u: &Control, p: &Quadrotor) -> State {
        let thrust = u.t1 + u.t2;
        State {
            x: x.xd,
            y: x.yd,
            theta: x.thetad,
            xd: -thrust * x.theta.sin() / p.m,
            yd: thrust * x.theta.cos() / p.m - G,
            thetad: p.l * (u.t1 - u.t2) / p.inertia,
        }
    }

    /// `0.5 sum_i w_i (x_i - target_i)^2`.
    fn weighted_error(x: &State, target: &[f64; 6], w: &[f64; 6]) -> f64 {
        let e = [
            x.x - target[0],
            x.y - target[1],
            x.theta - target[2],
            x.xd - target[3],
            x.yd - target[4],
            x.thetad - target[5],
        ];
        let mut sum = 0.0;
        for i in 0..6 {
            sum += w[i] * e[i].powi(2);
        }
        0.5 * sum
    }

    /// Distance to the target and effort, per knot (the effort per unit time, times `dt`).
    #[stage_cost]
    pub fn running(x: &State, u: &Control, task: &Task) -> f64 {
        let effort = (u.t1 - task.u_ref).powi(2) + (u.t2 - task.u_ref).powi(2);
        weighted_error(x, &task.target, &task.q) + DT * 0.5 * task.r * effort
    }

    /// Distance to the target at the end.
    #[terminal_cost]
    pub fn terminal(x: &State, task: &Task) -> f64 {
        weighted_error(x, &task.target, &task.qf)
    }
}
