//! Reference systems built with the engine: the cart-pole, a 2-link planar arm, the rocket
//! orbit-injection problem of seed 002 and a planar N-link chain derived from its Lagrangian,
//! as continuous dynamics and as one RK4 step. They are
//! the shared test, benchmark and op-count problems (the same systems, constants and step
//! sizes as the CasADi peer in `peers/casadi_codegen.py`), and examples of writing
//! dynamics with [`Expr`].

use crate::compose::Function;
use crate::emit::{Emitted, FunctionBuilder};
use crate::error::Result;
use crate::expr::{Expr, Graph};
use crate::integrate::rk4;

/// A discrete-time model `x+ = step(x, u)` built in a graph, with costate symbols `lambda`
/// for its lambda-contracted Hessian.
#[derive(Debug, Clone)]
pub struct DiscreteModel<'g> {
    /// A short name (`cartpole`, `arm2`, `rocket`).
    pub name: &'static str,
    /// State symbols `x[0]`, ...
    pub x: Vec<Expr<'g>>,
    /// Control symbols `u[0]`, ...
    pub u: Vec<Expr<'g>>,
    /// Costate symbols `lam[0]`, ... (one per state).
    pub lambda: Vec<Expr<'g>>,
    /// The next state.
    pub step: Vec<Expr<'g>>,
}

impl<'g> DiscreteModel<'g> {
    fn new(
        g: &'g Graph,
        name: &'static str,
        nx: usize,
        nu: usize,
        step: impl Fn(&[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>,
    ) -> Self {
        let x = g.symbols("x", nx);
        let u = g.symbols("u", nu);
        let lambda = g.symbols("lam", nx);
        let step = step(&x, &u);
        DiscreteModel {
            name,
            x,
            u,
            lambda,
            step,
        }
    }

    /// The symbols `(x, u)` the derivatives are taken with respect to.
    pub fn xu(&self) -> Vec<Expr<'g>> {
        self.x.iter().chain(&self.u).copied().collect()
    }

    /// The functions a DDP solver needs, emitted with [`FunctionBuilder`]'s defaults: the step
    /// `step(x, u, next)`, its Jacobian `jac(x, u, jac)` (`[fx fu]`, row-major) and the lower
    /// triangle of its lambda-Hessian `hess(x, u, lam, hess)`; their
    /// [`Emitted::ops`](crate::Emitted) are the counts `op_counts` reports.
    ///
    /// # Errors
    /// As [`Graph::jacobian`], [`Graph::lambda_hessian`] and [`FunctionBuilder::emit`] (not for
    /// the models of this module).
    pub fn emit_step_and_derivatives(&self, g: &'g Graph) -> Result<[Emitted; 3]> {
        let xu = self.xu();
        let step = FunctionBuilder::new(g, "step")
            .input("x", &self.x)
            .input("u", &self.u)
            .output_vector("next", &self.step)
            .emit()?;
        let jac = g.jacobian(&self.step, &xu)?;
        let jac = FunctionBuilder::new(g, "jac")
            .input("x", &self.x)
            .input("u", &self.u)
            .output_matrix("jac", &jac)
            .emit()?;
        let hess = g.lambda_hessian(&self.step, &self.lambda, &xu)?;
        let hess = FunctionBuilder::new(g, "hess")
            .input("x", &self.x)
            .input("u", &self.u)
            .input("lam", &self.lambda)
            .output_lower("hess", &hess)
            .emit()?;
        Ok([step, jac, hess])
    }
}

/// Cart-pole constants: cart mass, pole mass, pole length, gravity, step.
pub const CARTPOLE: (f64, f64, f64, f64, f64) = (1.0, 0.3, 0.5, 9.81, 0.05);

/// Cart-pole with a point-mass pole on a massless rod; `x = (p, theta, v, omega)`, `u = (f)`,
/// `theta = 0` hanging down:
/// `pdd = (f + mp s (l omega^2 + g c)) / (mc + mp s^2)`,
/// `thdd = (-f c - mp l omega^2 c s - (mc + mp) g s) / (l (mc + mp s^2))`.
pub fn cartpole_ode<'g>(x: &[Expr<'g>], u: &[Expr<'g>]) -> Vec<Expr<'g>> {
    let (mc, mp, l, g, _) = CARTPOLE;
    let (th, v, om, f) = (x[1], x[2], x[3], u[0]);
    let (s, c) = (th.sin(), th.cos());
    let den = mc + mp * s.powi(2);
    let pdd = (f + mp * s * (l * om.powi(2) + g * c)) / den;
    let thdd = (-f * c - mp * l * om.powi(2) * c * s - (mc + mp) * g * s) / (l * den);
    vec![v, om, pdd, thdd]
}

/// Arm constants: masses m1, m2, link lengths l1, l2, gravity, step.
pub const ARM2: (f64, f64, f64, f64, f64, f64) = (1.0, 1.0, 1.0, 1.0, 9.81, 0.01);

/// 2-link planar arm with point masses at the link ends, `x = (q1, q2, qd1, qd2)`,
/// `u = (tau1, tau2)`, gravity along `-y`, `q = 0` horizontal:
/// `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))` with the 2x2 inverse written out.
pub fn arm2_ode<'g>(x: &[Expr<'g>], u: &[Expr<'g>]) -> Vec<Expr<'g>> {
    let (m1, m2, l1, l2, g0, _) = ARM2;
    let (q1, q2, qd1, qd2) = (x[0], x[1], x[2], x[3]);
    let (c2, s2) = (q2.cos(), q2.sin());
    let m11 = m1 * l1 * l1 + m2 * (l1 * l1 + 2.0 * l1 * l2 * c2 + l2 * l2);
    let m12 = m2 * (l1 * l2 * c2 + l2 * l2);
    let m22 = x[0].graph().constant(m2 * l2 * l2);
    let h = m2 * l1 * l2 * s2;
    let cqd1 = -h * (2.0 * qd1 * qd2 + qd2.powi(2));
    let cqd2 = h * qd1.powi(2);
    let c12 = (q1 + q2).cos();
    let g1 = (m1 + m2) * g0 * l1 * q1.cos() + m2 * g0 * l2 * c12;
    let g2 = m2 * g0 * l2 * c12;
    let b1 = u[0] - cqd1 - g1;
    let b2 = u[1] - cqd2 - g2;
    let det = m11 * m22 - m12 * m12;
    vec![
        qd1,
        qd2,
        (m22 * b1 - m12 * b2) / det,
        (m11 * b2 - m12 * b1) / det,
    ]
}

/// Rocket constants: gravitational parameter, thrust, mass flow, step (3.32 / 100).
pub const ROCKET: (f64, f64, f64, f64) = (1.0, 0.1405, 0.0749, 0.0332);

/// Rocket orbit injection (Bryson and Ho; seed 002), `x = (r, w, v, m)`, `u = (phi)`:
/// `r' = w`, `w' = v^2/r - mu/r^2 + (F/m) sin phi`, `v' = -w v / r + (F/m) cos phi`,
/// `m' = -mdot`.
pub fn rocket_ode<'g>(x: &[Expr<'g>], u: &[Expr<'g>]) -> Vec<Expr<'g>> {
    let (mu, thrust, mdot, _) = ROCKET;
    let (r, w, v, m, phi) = (x[0], x[1], x[2], x[3], u[0]);
    let accel = thrust / m;
    vec![
        w,
        v.powi(2) / r - mu / r.powi(2) + accel * phi.sin(),
        -w * v / r + accel * phi.cos(),
        x[0].graph().constant(-mdot),
    ]
}

/// [`rk4`] of a reference model, whose rates have one entry per state by construction.
fn reference_rk4<'g>(
    ode: fn(&[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>,
    x: &[Expr<'g>],
    u: &[Expr<'g>],
    dt: f64,
) -> Vec<Expr<'g>> {
    rk4(ode, x, u, dt).expect("a reference model returns one rate per state")
}

/// One RK4 step of the cart-pole (dt = 0.05).
pub fn cartpole(g: &Graph) -> DiscreteModel<'_> {
    DiscreteModel::new(g, "cartpole", 4, 1, |x, u| {
        reference_rk4(cartpole_ode, x, u, CARTPOLE.4)
    })
}

/// One RK4 step of the 2-link arm (dt = 0.01).
pub fn arm2(g: &Graph) -> DiscreteModel<'_> {
    DiscreteModel::new(g, "arm2", 4, 2, |x, u| {
        reference_rk4(arm2_ode, x, u, ARM2.5)
    })
}

/// One RK4 step of the rocket (dt = 0.0332).
pub fn rocket(g: &Graph) -> DiscreteModel<'_> {
    DiscreteModel::new(g, "rocket", 4, 1, |x, u| {
        reference_rk4(rocket_ode, x, u, ROCKET.3)
    })
}

/// The reference model called `name` (`cartpole`, `arm2`, `rocket`; `arm` as the CasADi peer
/// calls the 2-link arm), or `None`.
pub fn by_name<'g>(g: &'g Graph, name: &str) -> Option<DiscreteModel<'g>> {
    match name {
        "cartpole" => Some(cartpole(g)),
        "arm2" | "arm" => Some(arm2(g)),
        "rocket" => Some(rocket(g)),
        _ => None,
    }
}

/// All three reference models, in the order cart-pole, arm, rocket.
pub fn all(g: &Graph) -> [DiscreteModel<'_>; 3] {
    [cartpole(g), arm2(g), rocket(g)]
}

/// Chain constants: every link's mass (a point mass at its end) and length, gravity, step.
/// With two links this is the 2-link arm ([`ARM2`]).
pub const CHAIN: (f64, f64, f64, f64) = (1.0, 1.0, 9.81, 0.01);

/// The continuous dynamics of a planar chain of `n` links, derived from its Lagrangian through
/// the public API, as a [`Function`] of `x = (q, qd)` (relative joint angles, `q = 0` along
/// `+x`, gravity along `-y`) and `u` (joint torques): the way a model declared by its kinetic
/// and potential energy is built.
///
/// The positions of the point masses are cumulative sums of `l (cos, sin)` of the absolute
/// angles (cumulative sums of `q`); their velocities are one forward sweep along `qd`. With
/// `T = 1/2 sum m |v|^2` and `V = sum m g y`, the equations of motion
/// `d/dt dT/dqd - dT/dq + dV/dq = u` are derived by [`Graph::lagrange`]:
/// `M(q) qdd = u + dT/dq - dV/dq - (d(dT/dqd)/dq) qd` with `M = d^2 T / dqd^2`, solved by the
/// straight-line `L D L'` of [`crate::SymmetricMatrix::solve`].
///
/// # Errors
/// Only if the engine's own calls are misused (they are not: the symbols are fresh).
pub fn chain_ode(g: &Graph, n: usize) -> Result<Function<'_>> {
    let (m, l, g0, _) = CHAIN;
    let xs = g.symbols("chain_x", 2 * n);
    let us = g.symbols("chain_u", n);
    let (q, qd) = xs.split_at(n);
    let theta = g.cumsum(q);
    let px = g.cumsum(&theta.iter().map(|t| l * t.cos()).collect::<Vec<_>>());
    let py = g.cumsum(&theta.iter().map(|t| l * t.sin()).collect::<Vec<_>>());
    let along_qd: Vec<_> = q.iter().copied().zip(qd.iter().copied()).collect();
    let vx = g.forward(&px, &along_qd)?;
    let vy = g.forward(&py, &along_qd)?;
    let kinetic = 0.5 * m * g.sum(vx.iter().zip(&vy).map(|(&a, &b)| a * a + b * b));
    let potential = m * g0 * g.sum(py.iter().copied());
    let qdd = g.lagrange(q, qd, kinetic, potential, &us)?.accelerations;
    let rates: Vec<_> = qd.iter().copied().chain(qdd).collect();
    g.function(&[&xs, &us], &rates)
}

/// One RK4 step (dt = 0.01) of the `n`-link chain of [`chain_ode`], its derived dynamics built
/// once and applied at each stage.
///
/// # Errors
/// As [`chain_ode`].
pub fn chain(g: &Graph, n: usize) -> Result<DiscreteModel<'_>> {
    let f = chain_ode(g, n)?;
    let x = g.symbols("x", 2 * n);
    let u = g.symbols("u", n);
    let lambda = g.symbols("lam", 2 * n);
    let step = rk4(&f, &x, &u, CHAIN.3)?;
    Ok(DiscreteModel {
        name: "chain",
        x,
        u,
        lambda,
        step,
    })
}
