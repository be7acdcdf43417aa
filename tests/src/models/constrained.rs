/// A cart on a rail `p'' = f` (semi-implicit Euler, `dt = 0.1`) with DSL constraints of both
/// kinds: the force and the rail as stage inequalities over run-time limits, and a terminal
/// constraint mixing an equality (stop) and an inequality (end past a sine-shaped mark).
#[costate::model]
pub mod constrained_cart {
    /// Position and velocity.
    #[state]
    pub struct State {
        /// Position.
        pub p: f64,
        /// Velocity.
        pub v: f64,
    }

    /// The force.
    #[control]
    pub struct Control {
        /// Force.
        pub f: f64,
    }

    /// The limits of the stage constraint.
    #[cost_inputs]
    pub struct Limits {
        /// The largest force.
        #[default = 1.0]
        pub f_max: f64,
        /// The rail's half-length.
        #[default = 2.0]
        pub p_max: f64,
    }

    /// The double integrator.
    #[dynamics(continuous, integrator = semi_implicit_euler, dt = 0.1)]
    pub fn rail(x: &State, u: &Control) -> State {
        State { p: x.v, v: u.f }
    }

    /// Effort.
    #[stage_cost]
    pub fn effort(_x: &State, u: &Control) -> f64 {
        0.5 * u.f * u.f
    }

    /// `|f| <= f_max` as two rows, and the rail `p^2 <= p_max^2`.
    #[stage_constraint(le)]
    pub fn bounds(x: &State, u: &Control, c: &Limits) -> [f64; 3] {
        [u.f - c.f_max, -c.f_max - u.f, x.p * x.p - c.p_max * c.p_max]
    }

    /// Stopped (`v = 0`) past the mark (`0.5 - sin(p / 2) <= 0`).
    #[terminal_constraint(kinds = [eq, le])]
    pub fn stop_past_mark(x: &State) -> [f64; 2] {
        [x.v, 0.5 - (0.5 * x.p).sin()]
    }
}
