// A planar chain of seven links declared by its Lagrangian, the `chain7` example's plant, with
// its reaching task as the costs.

/// Seven links of length `L = 0.25` m, each with a point mass `M = 0.5` kg at its end, joint
/// angles relative to the previous link (`q_0` from `+x`), gravity 9.81 along `-y`, a torque
/// at every joint; one RK4 step of `DT = 0.01` s. The macro derives `M(q)` (7 x 7), the
/// Coriolis, centrifugal and gravity terms and the straight-line `L D L'` solve from the
/// energies, and propagates the derivatives through the RK4 stages at run time
/// (`derivatives = stages`): the unrolled step's lambda-Hessian is about 220,000 operations,
/// the ODE's own kernels a few thousand.
///
/// The task (`Reach`): from hanging straight down at rest to the chain held out horizontally
/// (`q = 0`) at rest in 1 s, with per node `dt (0.5 wq |q - q*|^2 + 0.5 wqd |qd|^2 + 0.5 wu
/// |tau|^2)` and at the end `0.5 wt |x - x*|^2`.
#[costate::model]
pub mod chain7 {
    /// Number of links.
    pub const N: usize = 7;
    /// Mass at the end of each link (kg).
    pub const M: f64 = 0.5;
    /// Length of each link (m).
    pub const L: f64 = 0.25;
    /// Gravity (m/s^2), along `-y`.
    pub const G: f64 = 9.81;

    /// Joint angles, then their rates.
    #[state]
    pub struct State {
        /// Relative joint angles (rad): link 0 from `+x`, link `j` from link `j - 1`.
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

    /// Target and weights of the reach.
    #[cost_inputs]
    pub struct Reach {
        /// The target angles `q*` (all zero: held out along `+x`).
        #[default = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
        pub target: [f64; N],
        /// Running weight on the angle error.
        #[default = 1.0]
        pub wq: f64,
        /// Running weight on the rates.
        #[default = 0.1]
        pub wqd: f64,
        /// Running weight on the torques.
        #[default = 1e-3]
        pub wu: f64,
        /// Terminal weight on the whole state error.
        #[default = 1000.0]
        pub wt: f64,
    }

    /// `T = 1/2 M sum_k |v_k|^2`: mass `k` moves with the sum over the links `j <= k` of
    /// `L omega_j (-sin theta_j, cos theta_j)`, `theta_j` and `omega_j` the absolute angle
    /// and rate of link `j`.
    #[kinetic_energy]
    pub fn kinetic(x: &State) -> f64 {
        let mut angle = 0.0;
        let mut rate = 0.0;
        let mut vx = 0.0;
        let mut vy = 0.0;
        let mut t = 0.0;
        for j in 0..N {
            angle += x.q[j];
            rate += x.qd[j];
            let (s, c) = angle.sin_cos();
            vx -= L * rate * s;
            vy += L * rate * c;
            t += 0.5 * M * (vx * vx + vy * vy);
        }
        t
    }

    /// `V = M G sum_k y_k`, `y_k` the height of mass `k`.
    #[potential_energy]
    pub fn potential(x: &State) -> f64 {
        let mut angle = 0.0;
        let mut y = 0.0;
        let mut v = 0.0;
        for j in 0..N {
            angle += x.q[j];
            y += L * angle.sin();
            v += M * G * y;
        }
        v
    }

    /// The joint torques are the generalised forces of the relative angles.
    #[dynamics(lagrangian, integrator = rk4, dt = 0.01, derivatives = stages)]
    pub fn forces(_x: &State, u: &Control) -> [f64; N] {
        u.tau
    }

    /// The running cost, integrated over the step (`dt` times the rate).
    #[stage_cost]
    pub fn running(x: &State, u: &Control, r: &Reach) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            sum += r.wq * (x.q[i] - r.target[i]).powi(2)
                + r.wqd * x.qd[i].powi(2)
                + r.wu * u.tau[i].powi(2);
        }
        DT * 0.5 * sum
    }

    /// The terminal cost (no `dt`): angles to the target, rates to zero.
    #[terminal_cost]
    pub fn terminal(x: &State, r: &Reach) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            sum += (x.q[i] - r.target[i]).powi(2) + x.qd[i].powi(2);
        }
        0.5 * r.wt * sum
    }
}
