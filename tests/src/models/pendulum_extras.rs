
    // The tests' own items in the examples' pendulum (`examples/src/models/pendulum.rs`),
    // added by `tests/build.rs` before its closing brace: a cost with a select and a basis
    // beside the dynamics.

    /// Swing-up: distance to upright (through the cosine, so both ways round count) and effort.
    #[stage_cost]
    pub fn effort(x: &State, u: &Control) -> f64 {
        let upright = if x.theta.cos() < 0.0 { 0.0 } else { x.theta.cos() };
        (1.0 + x.theta.cos()) + 0.1 * x.omega.powi(2) + 0.01 * u.tau.powi(2) + upright
    }

    /// A value-function basis beside the dynamics (the energy's terms), so a model with
    /// `#[dynamics]` carries a `#[basis]` too.
    #[basis]
    pub fn energy(x: &State) -> [f64; 2] {
        [1.0 - x.theta.cos(), x.omega.powi(2)]
    }

    /// Upright at the end.
    #[terminal_cost]
    pub fn upright(x: &State) -> f64 {
        10.0 * (1.0 + x.theta.cos()) + x.omega.powi(2)
    }
