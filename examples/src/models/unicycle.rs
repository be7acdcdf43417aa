// Crocoddyl's `ActionModelUnicycle` (crocoddyl 3.2.1, `core/actions/unicycle.hpp`), term for
// term, so that the `unicycle` example solves exactly the problem Crocoddyl's own unicycle
// example solves.

/// State `(x, y, th)`, control `(v, w)`, one step of `dt = 0.1`:
/// `x+ = x + dt v cos th`, `y+ = y + dt v sin th`, `th+ = th + dt w` (the current heading).
///
/// Crocoddyl weights the residuals `(x, y, th)` and `(v, w)` by its `costWeights = (10, 1)`:
/// the running cost is `0.5 |(10 x, 10 y, 10 th, v, w)|^2 = 50 (x^2 + y^2 + th^2) + 0.5 (v^2 +
/// w^2)` and the terminal cost `50 (x^2 + y^2 + th^2)`, neither multiplied by `dt`.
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

    /// Crocoddyl's `costWeights`: the factors on the state and the control residuals.
    #[cost_inputs]
    pub struct Weights {
        /// Factor on the state residual `(x, y, th)`.
        #[default = 10.0]
        pub state: f64,
        /// Factor on the control residual `(v, w)`.
        #[default = 1.0]
        pub control: f64,
    }

    /// One step of Crocoddyl's unicycle, of its default `dt` (the emitted `DT`).
    #[dynamics(discrete, dt = 0.1)]
    pub fn step_map(s: &State, u: &Control) -> State {
        let (sin, cos) = s.th.sin_cos();
        State {
            x: s.x + DT * u.v * cos,
            y: s.y + DT * u.v * sin,
            th: s.th + DT * u.w,
        }
    }

    /// `0.5 |state * (x, y, th)|^2`.
    fn state_cost(s: &State, w: &Weights) -> f64 {
        0.5 * w.state.powi(2) * (s.x.powi(2) + s.y.powi(2) + s.th.powi(2))
    }

    /// The running cost (no `dt` factor, as in Crocoddyl).
    #[stage_cost]
    pub fn running(s: &State, u: &Control, w: &Weights) -> f64 {
        state_cost(s, w) + 0.5 * w.control.powi(2) * (u.v.powi(2) + u.w.powi(2))
    }

    /// The terminal cost: the state part of the running cost.
    #[terminal_cost]
    pub fn terminal(s: &State, w: &Weights) -> f64 {
        state_cost(s, w)
    }
}
