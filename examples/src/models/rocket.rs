/// Seed 002's rocket orbit injection, as Bryson & Ho's maximum-radius orbit transfer
/// (Applied Optimal Control, section 2.5): `x = (r, w, v, m)` (radius, radial and tangential
/// velocity, mass), the thrust angle `phi` from the local horizontal; `mu = 1`, thrust
/// `F = 0.1405`, mass flow `mdot = 0.0749`, one RK4 step of `tf / N = 3.32 / 100`. The
/// terminal cost `-r` maximises the final radius; the circular-orbit conditions at the end
/// are the terminal constraint [`rocket::CircularOrbit`] (`w_T = 0`, `v_T = sqrt(mu / r_T)`).
#[costate::model]
pub mod rocket {
    /// Radius, radial and tangential velocity, mass.
    #[state]
    pub struct State {
        /// Radius.
        pub r: f64,
        /// Radial velocity.
        pub w: f64,
        /// Tangential velocity.
        pub v: f64,
        /// Mass.
        pub m: f64,
    }

    /// Thrust direction.
    #[control]
    pub struct Control {
        /// Thrust angle from the local horizontal (rad).
        pub phi: f64,
    }

    /// The gravitational parameter.
    pub const MU: f64 = 1.0;
    /// The thrust.
    pub const THRUST: f64 = 0.1405;
    /// The mass flow.
    pub const MDOT: f64 = 0.0749;

    /// The number of RK4 steps `N`.
    pub const HORIZON: usize = 100;
    /// The final time `tf`.
    pub const FINAL_TIME: f64 = 3.32;

    /// The equations of motion in the orbital plane, one RK4 step of `tf / N` (the emitted
    /// `DT`).
    #[dynamics(continuous, integrator = rk4, dt = FINAL_TIME / HORIZON as f64)]
    pub fn f(x: &State, u: &Control) -> State {
        let accel = THRUST / x.m;
        State {
            r: x.w,
            w: x.v.powi(2) / x.r - MU / x.r.powi(2) + accel * u.phi.sin(),
            v: -x.w * x.v / x.r + accel * u.phi.cos(),
            m: -MDOT,
        }
    }

    /// Maximise the final radius: the terminal cost is `-r`.
    #[terminal_cost]
    pub fn final_radius(x: &State) -> f64 {
        -x.r
    }

    /// End on a circular orbit at the final radius: `w_T = 0`, `v_T = sqrt(mu / r_T)`.
    #[terminal_constraint(eq)]
    pub fn circular_orbit(x: &State) -> [f64; 2] {
        [x.w, x.v - (MU / x.r).sqrt()]
    }
}

/// The rest of the orbit-transfer problem: its horizon, start and solves.
pub mod rocket_orbit {
    use std::time::Instant;

    use costate::ddp::{AlOptions, AlSolution, AlSolver, DdpError, Problem, WarmStart};
    use costate::model::{QuadraticCost, Unconstrained};
    use costate::nalgebra::{SMatrix, SVector};

    use super::rocket;
    pub use super::rocket::{DT, FINAL_TIME, HORIZON};

    /// The start: `r0 = 1`, `w0 = 0`, `v0 = 1` (circular), `m0 = 1`.
    pub const X0: [f64; 4] = [1.0, 0.0, 1.0, 1.0];
    /// Bryson & Ho's optimal final radius (figure 2.5.1: `r(tf) = 1.525 r0`).
    pub const R_FINAL_LITERATURE: f64 = 1.525;
    /// The optimal final radius of this discretisation (N RK4 steps, piecewise-constant
    /// thrust angle) by CasADi 3.8.2 + Ipopt, direct multiple shooting, tol 1e-12:
    /// `scripts/rocket_casadi.py`.
    pub const R_FINAL_IPOPT: f64 = 1.525253385565;

    /// The terminal constraint `c_T(x) = (w, v - sqrt(mu / r)) = 0`, declared in the model
    /// with its exact Jacobian.
    pub use super::rocket::CircularOrbit;

    /// The first guess: a constant thrust angle (tangential thrust).
    pub const PHI_GUESS: f64 = 0.0;

    /// The options of the example's solves, logs on. DDP: violation to `1e-10`, up to 200
    /// iterations per inner solve. Gauss-Newton iLQR: capped at 8 outer iterations of at most
    /// 100 inner ones, which is far from enough (see the example's docs), so that the example
    /// stays fast.
    pub fn options(second_order: bool) -> AlOptions {
        let mut o = AlOptions {
            constraint_tolerance: 1e-10,
            log: true,
            ..AlOptions::default()
        };
        o.inner.log = true;
        if second_order {
            o.inner.max_iterations = 200;
        } else {
            o.inner.max_iterations = 100;
            o.max_outer_iterations = 8;
        }
        o
    }

    /// The thrust angles on one continuous branch, the first in `(-pi, pi]`: with no running
    /// cost the problem only sees `phi` modulo `2 pi`, and a solver's steps may land on any
    /// branch at any knot.
    pub fn continuous_angles(controls: &[SVector<f64, 1>]) -> Vec<SVector<f64, 1>> {
        let tau = std::f64::consts::TAU;
        let mut previous = 0.0;
        controls
            .iter()
            .map(|u| {
                let phi = u[0] - tau * ((u[0] - previous) / tau).round();
                previous = phi;
                SVector::<f64, 1>::new(phi)
            })
            .collect()
    }

    /// One solve of the transfer: the solver (trajectory, multipliers, logs), the solution,
    /// and the wall time in milliseconds.
    pub struct Transfer {
        /// The solver after the solve.
        pub solver: AlSolver<4, 1, 0, 2>,
        /// What the solve returned.
        pub solution: AlSolution,
        /// Wall time of the solve (ms).
        pub solve_ms: f64,
    }

    impl Transfer {
        /// Runs `solve` on `solver` and times it.
        pub fn timed(
            mut solver: AlSolver<4, 1, 0, 2>,
            solve: impl FnOnce(&mut AlSolver<4, 1, 0, 2>) -> Result<AlSolution, DdpError>,
        ) -> Result<Self, DdpError> {
            let start = Instant::now();
            let solution = solve(&mut solver)?;
            let solve_ms = start.elapsed().as_secs_f64() * 1e3;
            Ok(Self {
                solver,
                solution,
                solve_ms,
            })
        }

        /// The final radius `r_T`.
        pub fn r_final(&self) -> f64 {
            self.solver.solver().states()[HORIZON][0]
        }
    }

    /// The transfer as the solvers see it: the model, no running cost (the objective is the
    /// final radius alone), the start [`X0`] and [`PHI_GUESS`] at every step. Shared by
    /// `examples/rocket.rs` (the augmented Lagrangian), `examples/rocket_sqp.rs` (SQP) and
    /// their tests.
    #[derive(Debug, Clone)]
    pub struct OrbitTransfer {
        /// The dynamics.
        pub model: rocket::Model,
        /// The stage cost: zero.
        pub none: QuadraticCost<4, 1>,
        /// The start.
        pub x0: SVector<f64, 4>,
        /// The first guess: tangential thrust, [`PHI_GUESS`] at every step.
        pub guess: Vec<SVector<f64, 1>>,
    }

    impl Default for OrbitTransfer {
        fn default() -> Self {
            Self {
                model: rocket::Model,
                none: QuadraticCost::new(SMatrix::zeros(), SMatrix::zeros()),
                x0: SVector::from(X0),
                guess: vec![SVector::<f64, 1>::new(PHI_GUESS); HORIZON],
            }
        }
    }

    /// Solves the transfer by the augmented Lagrangian around DDP (`second_order`) or around
    /// Gauss-Newton iLQR, from [`PHI_GUESS`] at every step: what `examples/rocket.rs` shows,
    /// for its tests and `examples/rocket_sqp.rs`'s comparison.
    pub fn solve(second_order: bool, options: &AlOptions) -> Result<Transfer, DdpError> {
        let transfer = OrbitTransfer::default();
        let problem = Problem::new(&transfer.model, &transfer.none, &rocket::FinalRadius)
            .with_constraints(&Unconstrained, &CircularOrbit);
        let (x0, warm) = (&transfer.x0, WarmStart::Controls(&transfer.guess));
        Transfer::timed(AlSolver::new(HORIZON), |solver| {
            if second_order {
                solver.ddp(&problem, x0, warm, options)
            } else {
                solver.ilqr(&problem, x0, warm, options)
            }
        })
    }
}
