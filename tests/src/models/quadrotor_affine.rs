/// The planar quadrotor (Tedrake's `Quadrotor2D`) written control-affine for `hjb`:
/// `xdot = f(x) + g(x) u` with two thrusts, run-time mass, inertia and arm, so the macro's
/// gain Jacobians have two columns and read parameters.
#[costate::model]
pub mod quadrotor_affine {
    /// Position, attitude and their rates.
    #[state]
    pub struct State {
        /// Horizontal position (m).
        pub x: f64,
        /// Height (m).
        pub y: f64,
        /// Attitude (rad).
        pub theta: f64,
        /// Horizontal velocity (m/s).
        pub xd: f64,
        /// Vertical velocity (m/s).
        pub yd: f64,
        /// Attitude rate (rad/s).
        pub thetad: f64,
    }

    /// The rotor thrusts (N).
    #[control]
    pub struct Control {
        /// Right rotor, at `+l`.
        pub t1: f64,
        /// Left rotor, at `-l`.
        pub t2: f64,
    }

    /// Mass, inertia and arm length.
    #[params]
    pub struct QuadrotorAffine {
        /// Mass (kg).
        #[default = 0.486]
        pub m: f64,
        /// Inertia (kg m^2).
        #[default = 0.00383]
        pub inertia: f64,
        /// Arm (m).
        #[default = 0.25]
        pub l: f64,
    }

    /// Gravity (m/s^2).
    pub const G: f64 = 9.81;

    /// Free flight: the rates, and gravity.
    #[drift]
    pub fn f(x: &State) -> State {
        State {
            x: x.xd,
            y: x.yd,
            theta: x.thetad,
            xd: 0.0,
            yd: -G,
            thetad: 0.0,
        }
    }

    /// Each thrust along the body's up direction, and its moment about the centre.
    #[input_gain]
    pub fn g(x: &State, p: &QuadrotorAffine) -> [[f64; 2]; 6] {
        let (s, c) = x.theta.sin_cos();
        let arm = p.l / p.inertia;
        [
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [-s / p.m, -s / p.m],
            [c / p.m, c / p.m],
            [arm, -arm],
        ]
    }

    /// Distance from hovering at the origin, level.
    #[state_cost]
    pub fn q(x: &State, p: &QuadrotorAffine) -> f64 {
        x.x.powi(2) + x.y.powi(2) + p.l * x.theta.powi(2) + 0.1 * (x.xd.powi(2) + x.yd.powi(2))
    }

    /// `1`, the squared attitude and the products of attitude and the horizontal rates.
    #[basis]
    pub fn attitude(x: &State) -> [f64; 3] {
        [x.theta.powi(2), x.theta * x.xd, x.theta.cos() * x.thetad]
    }
}
