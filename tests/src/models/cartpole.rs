/// The cart-pole of `costate_codegen::models::cartpole_ode`: a point-mass pole on a massless
/// rod, `theta = 0` hanging down, one RK4 step of 0.05 s.
#[costate::model]
pub mod cartpole {
    /// Cart position and velocity, pole angle and rate.
    #[state]
    pub struct State {
        /// Cart position (m).
        pub p: f64,
        /// Pole angle from hanging down (rad).
        pub theta: f64,
        /// Cart velocity (m/s).
        pub v: f64,
        /// Pole rate (rad/s).
        pub omega: f64,
    }

    /// Horizontal force on the cart.
    #[control]
    pub struct Control {
        /// Force on the cart (N).
        pub force: f64,
    }

    /// Run-time parameters: masses and pole length.
    #[params]
    pub struct Cartpole {
        /// Cart mass (kg).
        #[default = 1.0]
        pub mc: f64,
        /// Pole mass (kg).
        #[default = 0.3]
        pub mp: f64,
        /// Pole length (m).
        #[default = 0.5]
        pub l: f64,
    }

    /// Gravity, folded into the expressions.
    pub const G: f64 = 9.81;

    /// Target and weights of the swing-up task.
    #[cost_inputs]
    pub struct Task {
        /// Target state.
        #[default = [0.0, 3.141592653589793, 0.0, 0.0]]
        pub target: [f64; 4],
        /// Diagonal state weights.
        #[default = [1.0, 10.0, 0.1, 0.1]]
        pub q: [f64; 4],
        /// Control weight.
        #[default = 0.01]
        pub r: f64,
    }

    /// The dynamics.
    #[dynamics(continuous, integrator = rk4, dt = 0.05)]
    pub fn f(x: &State, u: &Control, p: &Cartpole) -> State {
        let (s, c) = (x.theta.sin(), x.theta.cos());
        let den = p.mc + p.mp * s.powi(2);
        let pdd = (u.force + p.mp * s * (p.l * x.omega.powi(2) + G * c)) / den;
        let thdd = (-u.force * c - p.mp * p.l * x.omega.powi(2) * c * s - (p.mc + p.mp) * G * s)
            / (p.l * den);
        State {
            p: x.v,
            theta: x.omega,
            v: pdd,
            omega: thdd,
        }
    }

    /// Weighted squared distance to the target.
    fn tracking(x: &State, task: &Task) -> f64 {
        let e = [
            x.p - task.target[0],
            x.theta - task.target[1],
            x.v - task.target[2],
            x.omega - task.target[3],
        ];
        let mut sum = 0.0;
        for i in 0..4 {
            sum += task.q[i] * e[i].powi(2);
        }
        0.5 * sum
    }

    /// The running cost.
    #[stage_cost]
    pub fn running(x: &State, u: &Control, task: &Task) -> f64 {
        tracking(x, task) + 0.5 * task.r * u.force.powi(2)
    }

    /// The terminal cost.
    #[terminal_cost]
    pub fn terminal(x: &State, task: &Task) -> f64 {
        100.0 * tracking(x, task)
    }
}
