//! Explicit integrators over expression vectors: one step of a continuous-time model
//! `xdot = f(x, u)` with `u` held over the step, as a discrete map whose derivatives are exact
//! derivatives of that map.

use crate::expr::Expr;

/// One explicit Euler step: `x + dt f(x, u)`.
pub fn euler<'g>(
    ode: impl Fn(&[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>,
    x: &[Expr<'g>],
    u: &[Expr<'g>],
    dt: f64,
) -> Vec<Expr<'g>> {
    let k = ode(x, u);
    x.iter().zip(&k).map(|(&xi, &ki)| xi + dt * ki).collect()
}

/// One semi-implicit (symplectic) Euler step of a mechanical system with state `(q, qd)`:
/// `qd' = qd + dt qdd(q, qd, u)`, then `q' = q + dt qd'` (the integrator of Crocoddyl's
/// `IntegratedActionModelEuler`). `acceleration` returns `qdd`; `x` is `q` then `qd`.
pub fn semi_implicit_euler<'g>(
    acceleration: impl Fn(&[Expr<'g>], &[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>,
    x: &[Expr<'g>],
    u: &[Expr<'g>],
    dt: f64,
) -> Vec<Expr<'g>> {
    let (q, qd) = x.split_at(x.len() / 2);
    let qdd = acceleration(q, qd, u);
    let qd_next: Vec<Expr<'g>> = qd.iter().zip(&qdd).map(|(&v, &a)| v + dt * a).collect();
    let q_next = q.iter().zip(&qd_next).map(|(&p, &v)| p + dt * v);
    q_next.chain(qd_next.iter().copied()).collect()
}

/// One classical fourth-order Runge-Kutta step:
/// `x + dt/6 (k1 + 2 k2 + 2 k3 + k4)`, written as `x + dt/6 (k1 + k4) + dt/3 (k2 + k3)`,
/// which is the same map with one multiplication fewer per state.
pub fn rk4<'g>(
    ode: impl Fn(&[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>,
    x: &[Expr<'g>],
    u: &[Expr<'g>],
    dt: f64,
) -> Vec<Expr<'g>> {
    let along = |k: &[Expr<'g>], h: f64| -> Vec<Expr<'g>> {
        x.iter().zip(k).map(|(&xi, &ki)| xi + h * ki).collect()
    };
    let k1 = ode(x, u);
    let k2 = ode(&along(&k1, dt / 2.0), u);
    let k3 = ode(&along(&k2, dt / 2.0), u);
    let k4 = ode(&along(&k3, dt), u);
    (0..x.len())
        .map(|i| x[i] + dt / 6.0 * (k1[i] + k4[i]) + dt / 3.0 * (k2[i] + k3[i]))
        .collect()
}
