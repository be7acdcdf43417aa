//! Explicit integrators over expression vectors: one step of a continuous-time model
//! `xdot = f(x, u)` with `u` held over the step, as a discrete map whose derivatives are exact
//! derivatives of that map.
//!
//! The model is an [`Ode`]: a closure that builds `f` at whatever state it is given, or a
//! [`Function`] built once at its own symbols and applied at each stage state by
//! substitution (the same nodes either way, by hash-consing).

use crate::compose::Function;
use crate::error::{Error, Result};
use crate::expr::Expr;

/// Continuous dynamics `xdot = f(x, u)` that an integrator evaluates at its stage states.
///
/// Implemented for closures `Fn(&[Expr], &[Expr]) -> Vec<Expr>` and for a [`Function`] whose
/// two input lists are `x` and `u`.
pub trait Ode<'g> {
    /// `f(x, u)`.
    ///
    /// # Errors
    /// Whatever building `f` at `x, u` reports ([`Function::call`]'s length checks).
    fn rate(&self, x: &[Expr<'g>], u: &[Expr<'g>]) -> Result<Vec<Expr<'g>>>;
}

impl<'g, F> Ode<'g> for F
where
    F: Fn(&[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>,
{
    fn rate(&self, x: &[Expr<'g>], u: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        Ok(self(x, u))
    }
}

impl<'g> Ode<'g> for &Function<'g> {
    fn rate(&self, x: &[Expr<'g>], u: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        self.call(&[x, u])
    }
}

/// The accelerations `qdd = a(q, qd, u)` of a mechanical system, for
/// [`semi_implicit_euler`]: a closure `Fn(&[Expr], &[Expr], &[Expr]) -> Vec<Expr>` or a
/// [`Function`] with the three input lists `q`, `qd`, `u`.
pub trait Acceleration<'g> {
    /// `a(q, qd, u)`.
    ///
    /// # Errors
    /// Whatever building `a` at `q, qd, u` reports ([`Function::call`]'s length checks).
    fn acceleration(
        &self,
        q: &[Expr<'g>],
        qd: &[Expr<'g>],
        u: &[Expr<'g>],
    ) -> Result<Vec<Expr<'g>>>;
}

impl<'g, F> Acceleration<'g> for F
where
    F: Fn(&[Expr<'g>], &[Expr<'g>], &[Expr<'g>]) -> Vec<Expr<'g>>,
{
    fn acceleration(
        &self,
        q: &[Expr<'g>],
        qd: &[Expr<'g>],
        u: &[Expr<'g>],
    ) -> Result<Vec<Expr<'g>>> {
        Ok(self(q, qd, u))
    }
}

impl<'g> Acceleration<'g> for &Function<'g> {
    fn acceleration(
        &self,
        q: &[Expr<'g>],
        qd: &[Expr<'g>],
        u: &[Expr<'g>],
    ) -> Result<Vec<Expr<'g>>> {
        self.call(&[q, qd, u])
    }
}

/// `rates`, checked to have one entry per state.
fn per_state<'g>(n: usize, rates: Vec<Expr<'g>>) -> Result<Vec<Expr<'g>>> {
    if rates.len() == n {
        Ok(rates)
    } else {
        Err(Error::LengthMismatch {
            context: "integrate: the model's rates of change",
            expected: n,
            found: rates.len(),
        })
    }
}

/// One explicit Euler step: `x + dt f(x, u)`.
///
/// # Errors
/// [`Error::LengthMismatch`] if `f` does not return one rate per state, and whatever the
/// model reports.
pub fn euler<'g>(
    ode: impl Ode<'g>,
    x: &[Expr<'g>],
    u: &[Expr<'g>],
    dt: f64,
) -> Result<Vec<Expr<'g>>> {
    let k = per_state(x.len(), ode.rate(x, u)?)?;
    Ok(x.iter().zip(&k).map(|(&xi, &ki)| xi + dt * ki).collect())
}

/// One semi-implicit (symplectic) Euler step of a mechanical system with state `(q, qd)`:
/// `qd' = qd + dt qdd(q, qd, u)`, then `q' = q + dt qd'` (the integrator of Crocoddyl's
/// `IntegratedActionModelEuler`). `acceleration` returns `qdd`; `x` is `q` then `qd`.
///
/// # Errors
/// [`Error::LengthMismatch`] if `x` has odd length or `acceleration` does not return one
/// value per coordinate, and whatever the model reports.
pub fn semi_implicit_euler<'g>(
    acceleration: impl Acceleration<'g>,
    x: &[Expr<'g>],
    u: &[Expr<'g>],
    dt: f64,
) -> Result<Vec<Expr<'g>>> {
    if !x.len().is_multiple_of(2) {
        return Err(Error::LengthMismatch {
            context: "integrate::semi_implicit_euler state (q, qd)",
            expected: x.len() + 1,
            found: x.len(),
        });
    }
    let (q, qd) = x.split_at(x.len() / 2);
    let qdd = per_state(q.len(), acceleration.acceleration(q, qd, u)?)?;
    let qd_next: Vec<Expr<'g>> = qd.iter().zip(&qdd).map(|(&v, &a)| v + dt * a).collect();
    let q_next = q.iter().zip(&qd_next).map(|(&p, &v)| p + dt * v);
    Ok(q_next.chain(qd_next.iter().copied()).collect())
}

/// One classical fourth-order Runge-Kutta step:
/// `x + dt/6 (k1 + 2 k2 + 2 k3 + k4)`, written as `x + dt/6 (k1 + k4) + dt/3 (k2 + k3)`,
/// which is the same map with one multiplication fewer per state.
///
/// # Errors
/// [`Error::LengthMismatch`] if `f` does not return one rate per state, and whatever the
/// model reports.
pub fn rk4<'g>(
    ode: impl Ode<'g>,
    x: &[Expr<'g>],
    u: &[Expr<'g>],
    dt: f64,
) -> Result<Vec<Expr<'g>>> {
    let along = |k: &[Expr<'g>], h: f64| -> Vec<Expr<'g>> {
        x.iter().zip(k).map(|(&xi, &ki)| xi + h * ki).collect()
    };
    let n = x.len();
    let k1 = per_state(n, ode.rate(x, u)?)?;
    let k2 = per_state(n, ode.rate(&along(&k1, dt / 2.0), u)?)?;
    let k3 = per_state(n, ode.rate(&along(&k2, dt / 2.0), u)?)?;
    let k4 = per_state(n, ode.rate(&along(&k3, dt), u)?)?;
    Ok((0..n)
        .map(|i| x[i] + dt / 6.0 * (k1[i] + k4[i]) + dt / 3.0 * (k2[i] + k3[i]))
        .collect())
}
