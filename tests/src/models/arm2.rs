/// The 2-link planar arm of `costate_codegen::models::arm2_ode` in closed form: point masses
/// at the link ends, gravity along `-y`, `q = 0` horizontal; one RK4 step of 0.01 s. The
/// constants are compile-time, so the engine folds them as it does for the reference model.
#[costate::model]
pub mod arm2 {
    /// Joint angles and rates.
    #[state]
    pub struct State {
        /// Joint angles (rad).
        pub q: [f64; 2],
        /// Joint rates (rad/s).
        pub qd: [f64; 2],
    }

    /// Joint torques.
    #[control]
    pub struct Control {
        /// Torques (N m).
        pub tau: [f64; 2],
    }

    const M1: f64 = 1.0;
    const M2: f64 = 1.0;
    const L1: f64 = 1.0;
    const L2: f64 = 1.0;
    const G: f64 = 9.81;

    /// `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))`, the 2x2 inverse written out.
    #[dynamics(continuous, integrator = rk4, dt = 0.01)]
    pub fn f(x: &State, u: &Control) -> State {
        let (c2, s2) = (x.q[1].cos(), x.q[1].sin());
        let m11 = M1 * L1 * L1 + M2 * (L1 * L1 + 2.0 * L1 * L2 * c2 + L2 * L2);
        let m12 = M2 * (L1 * L2 * c2 + L2 * L2);
        let m22 = M2 * L2 * L2;
        let h = M2 * L1 * L2 * s2;
        let cqd1 = -h * (2.0 * x.qd[0] * x.qd[1] + x.qd[1].powi(2));
        let cqd2 = h * x.qd[0].powi(2);
        let c12 = (x.q[0] + x.q[1]).cos();
        let g1 = (M1 + M2) * G * L1 * x.q[0].cos() + M2 * G * L2 * c12;
        let g2 = M2 * G * L2 * c12;
        let b1 = u.tau[0] - cqd1 - g1;
        let b2 = u.tau[1] - cqd2 - g2;
        let det = m11 * m22 - m12 * m12;
        State {
            q: x.qd,
            qd: [(m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det],
        }
    }
}
