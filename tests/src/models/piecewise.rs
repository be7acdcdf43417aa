/// A mass on a one-sided square-root spring with a piecewise friction, written as a new user
/// writes saturations: `if` selects whose branch not taken is undefined there (`sqrt` and `ln`
/// of a negative number or of 0). Stepped by RK4, dt = 0.1. Its derivatives are those of the
/// branch taken, finite wherever the step is (`costate_codegen`'s guarded terms).
#[costate::model]
pub mod piecewise {
    /// Position and velocity.
    #[state]
    pub struct State {
        /// Position (m).
        pub p: f64,
        /// Velocity (m/s).
        pub v: f64,
    }

    /// The applied force.
    #[control]
    pub struct Control {
        /// Force (N).
        pub f: f64,
    }

    /// `p' = v`, `v' = f - spring(p) - fric(v)`, `spring = sqrt(p)` in compression only,
    /// `fric = ln v` forwards and `-v` backwards.
    #[dynamics(continuous, integrator = rk4, dt = 0.1)]
    pub fn f(x: &State, u: &Control) -> State {
        let spring = if x.p > 0.0 { x.p.sqrt() } else { 0.0 };
        let fric = if x.v > 0.0 { x.v.ln() } else { -x.v };
        State {
            p: x.v,
            v: u.f - spring - fric,
        }
    }

    /// Effort, and the distance to `p = 1` at rest.
    #[stage_cost]
    pub fn effort(x: &State, u: &Control) -> f64 {
        0.1 * u.f.powi(2) + 0.01 * ((x.p - 1.0).powi(2) + x.v.powi(2))
    }

    /// At `p = 1`, at rest, at the end.
    #[terminal_cost]
    pub fn arrive(x: &State) -> f64 {
        10.0 * ((x.p - 1.0).powi(2) + x.v.powi(2))
    }
}
