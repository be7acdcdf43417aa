/// The planar chain of `N` links of `chain.rs` (`costate_codegen::models::chain`), declared by
/// its Lagrangian: a point mass `M` at the end of each link of length `L`, relative joint
/// angles `q` (`q = 0` along `+x`), gravity along `-y`, joint torques, one RK4 step of 0.01 s.
/// The macro derives the mass matrix, the Coriolis, centrifugal and gravity terms and the
/// `L D L'` solve; with `N = 2` it is the 2-link arm.
#[costate::model]
pub mod lagrangian_chain {
    /// Number of links.
    pub const N: usize = 2;
    const M: f64 = 1.0;
    const L: f64 = 1.0;
    const G: f64 = 9.81;

    /// Joint angles, then their rates.
    #[state]
    pub struct State {
        /// Relative joint angles (rad).
        pub q: [f64; N],
        /// Joint rates (rad/s).
        pub qd: [f64; N],
    }

    /// Joint torques.
    #[control]
    pub struct Control {
        /// Torques (N m).
        pub tau: [f64; N],
    }

    /// `T = 1/2 M sum_k |v_k|^2`: mass `k` moves with the sum over the links `j <= k` of
    /// `L omega_j (-sin theta_j, cos theta_j)`, `theta_j` and `omega_j` the absolute angle and
    /// rate of link `j`.
    #[kinetic_energy]
    pub fn kinetic(x: &State) -> f64 {
        let mut angle = 0.0;
        let mut rate = 0.0;
        let mut vx = 0.0;
        let mut vy = 0.0;
        let mut speeds = 0.0;
        for j in 0..N {
            angle += x.q[j];
            rate += x.qd[j];
            let (s, c) = angle.sin_cos();
            vx -= L * rate * s;
            vy += L * rate * c;
            speeds += vx * vx + vy * vy;
        }
        0.5 * M * speeds
    }

    /// `V = M G sum_k y_k`, `y_k` the height of mass `k`.
    #[potential_energy]
    pub fn potential(x: &State) -> f64 {
        let mut angle = 0.0;
        let mut y = 0.0;
        let mut heights = 0.0;
        for j in 0..N {
            angle += x.q[j];
            y += L * angle.sin();
            heights += y;
        }
        M * G * heights
    }

    /// The joint torques are the generalised forces of the relative angles.
    #[dynamics(lagrangian, integrator = rk4, dt = 0.01)]
    pub fn forces(_x: &State, u: &Control) -> [f64; N] {
        u.tau
    }
}
