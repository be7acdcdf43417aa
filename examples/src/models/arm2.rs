// The 2-link planar arm of the Crocoddyl peer (`peers/arm2.py`) in
// closed form, stepped as Crocoddyl's `IntegratedActionModelEuler` steps it, with the swing
// task of `peers/crocoddyl_bench.py` as its costs.

/// Point masses `m1 = m2 = 1` at the ends of massless links `l1 = l2 = 1`, gravity 9.81 along
/// `-y`; `q1` from `+x`, `q2` relative to link 1, so `q = (0, 0)` is horizontal and
/// `(pi/2, 0)` upright. `M(q) qdd + C(q, qd) qd + g(q) = tau` with
///
/// ```text
/// M = [[3 + 2 c2, 1 + c2], [1 + c2, 1]],  C qd = [-h (2 qd1 qd2 + qd2^2), h qd1^2],  h = sin q2
/// g = [2 g0 c1 + g0 c12, g0 c12]
/// ```
///
/// Semi-implicit Euler with `dt = 0.01`, which is Crocoddyl's `IntegratedActionModelEuler`:
/// `qd+ = qd + dt qdd(q, qd, tau)`, then `q+ = q + dt qd+` (the DSL's `semi_implicit_euler`
/// evaluates the position rates, here `qd`, at `(q, qd+)`, which is the same map).
///
/// The costs are `two_link.py`'s: per node `dt (0.5 sum_i wx_i (x_i - x*_i)^2 + wu 0.5 |tau|^2)`,
/// and at the end, without `dt`, `0.5 sum_i wT_i (x_i - x*_i)^2`.
#[costate::model]
pub mod arm2 {
    /// Joint angles and rates.
    #[state]
    pub struct State {
        /// Joint angles (rad): link 1 from `+x`, link 2 relative to link 1.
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
    /// Gravity (m/s^2), along `-y`.
    pub const G: f64 = 9.81;

    /// Target and weights of `two_link.py`'s swing to upright.
    #[cost_inputs]
    pub struct Swing {
        /// The target `x* = (pi/2, 0, 0, 0)`: upright, at rest.
        #[default = [1.5707963267948966, 0.0, 0.0, 0.0]]
        pub target: [f64; 4],
        /// Running state weights `wx`.
        #[default = [1.0, 1.0, 0.1, 0.1]]
        pub wx: [f64; 4],
        /// Running control weight `wu`.
        #[default = 1e-3]
        pub wu: f64,
        /// Terminal state weights `wT`.
        #[default = [1000.0, 1000.0, 100.0, 100.0]]
        pub wt: [f64; 4],
    }

    /// `(qd, qdd)` with `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))`, the 2x2 inverse written out.
    #[dynamics(continuous, integrator = semi_implicit_euler, dt = 0.01)]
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

    /// `0.5 sum_i w_i (x_i - x*_i)^2`.
    fn weighted(x: &State, target: &[f64; 4], w: &[f64; 4]) -> f64 {
        let e = [
            x.q[0] - target[0],
            x.q[1] - target[1],
            x.qd[0] - target[2],
            x.qd[1] - target[3],
        ];
        let mut sum = 0.0;
        for i in 0..4 {
            sum += w[i] * e[i].powi(2);
        }
        0.5 * sum
    }

    /// The running cost, integrated over the step as Crocoddyl does (`dt` times the rate).
    #[stage_cost]
    pub fn running(x: &State, u: &Control, s: &Swing) -> f64 {
        DT * (weighted(x, &s.target, &s.wx) + s.wu * 0.5 * (u.tau[0].powi(2) + u.tau[1].powi(2)))
    }

    /// The terminal cost (no `dt`).
    #[terminal_cost]
    pub fn terminal(x: &State, s: &Swing) -> f64 {
        weighted(x, &s.target, &s.wt)
    }
}
