/// Crocoddyl's `ActionModelUnicycle`: `x+ = x + dt (v cos th, v sin th, w)` with dt = 0.1;
/// running cost `0.5 (10^2 |x|^2 + 1^2 |u|^2)`, terminal `0.5 10^2 |x|^2` (cost weights
/// `(10, 1)` weighting the residuals, no dt factor).
#[costate::model]
pub mod unicycle {
    /// Position and heading.
    #[state]
    pub struct State {
        /// Position x.
        pub x: f64,
        /// Position y.
        pub y: f64,
        /// Heading (rad).
        pub th: f64,
    }

    /// Forward and angular velocity.
    #[control]
    pub struct Control {
        /// Forward velocity.
        pub v: f64,
        /// Angular velocity.
        pub w: f64,
    }

    /// The step of Crocoddyl's model.
    pub const DT: f64 = 0.1;

    /// Crocoddyl's `costWeights`: state, control.
    #[cost_inputs]
    pub struct Weights {
        /// Weight of the state residual.
        #[default = 10.0]
        pub state: f64,
        /// Weight of the control residual.
        #[default = 1.0]
        pub control: f64,
    }

    /// The dynamics.
    #[dynamics(discrete)]
    pub fn step_map(s: &State, u: &Control) -> State {
        let (sin, cos) = s.th.sin_cos();
        State {
            x: s.x + DT * u.v * cos,
            y: s.y + DT * u.v * sin,
            th: s.th + DT * u.w,
        }
    }

    fn state_cost(s: &State, w: &Weights) -> f64 {
        0.5 * w.state.powi(2) * (s.x.powi(2) + s.y.powi(2) + s.th.powi(2))
    }

    /// The running cost.
    #[stage_cost]
    pub fn running(s: &State, u: &Control, w: &Weights) -> f64 {
        state_cost(s, w) + 0.5 * w.control.powi(2) * (u.v.powi(2) + u.w.powi(2))
    }

    /// The terminal cost.
    #[terminal_cost]
    pub fn terminal(s: &State, w: &Weights) -> f64 {
        state_cost(s, w)
    }
}
