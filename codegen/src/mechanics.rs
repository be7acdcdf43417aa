//! Mechanical systems by their Lagrangian: from a kinetic energy `T(q, qd)`, a potential
//! `V(q)` and generalised forces `Q`, the equations of motion and the accelerations they
//! give, as expressions. Both the DSL's `#[dynamics(lagrangian, ..)]` and the reference chain
//! of [`crate::models::chain_ode`] derive their dynamics here.

use crate::error::{Error, Result};
use crate::expr::{Expr, Graph};
use crate::matrix::SymmetricMatrix;

/// The equations of motion `M(q) qdd + bias(q, qd) = Q` of a mechanical system, and the
/// accelerations `qdd` that solve them; made by [`Graph::lagrange`].
#[derive(Debug, Clone)]
pub struct EquationsOfMotion<'g> {
    /// The mass matrix `M = d^2 T / dqd^2` (symmetric; positive definite for a physical `T`).
    pub mass: SymmetricMatrix<'g>,
    /// `(d^2 T / dqd dq) qd - dT/dq + dV/dq`: the Coriolis, centrifugal and gravity terms.
    pub bias: Vec<Expr<'g>>,
    /// `qdd = M^-1 (Q - bias)`, by the straight-line `L D L'` of [`SymmetricMatrix::solve`].
    pub accelerations: Vec<Expr<'g>>,
}

impl Graph {
    /// Lagrange's equations `d/dt dT/dqd - dT/dq + dV/dq = Q` of the system with kinetic
    /// energy `kinetic` (an expression of the symbols `q`, `qd` and others), potential
    /// `potential` and generalised forces `forces` (one per coordinate).
    ///
    /// Without explicit time, `d/dt dT/dqd = M qdd + (d^2 T / dqd dq) qd`, so
    /// `M(q) qdd = Q + dT/dq - dV/dq - (d(dT/dqd)/dq) qd`; the last term is one forward sweep
    /// of the momentum `dT/dqd` along `qd`. `M` is the Hessian of `T` in `qd`; the solve has
    /// no pivoting, so where `M` is singular the accelerations divide by zero.
    ///
    /// ```
    /// use costate_codegen::Graph;
    /// let g = Graph::new();
    /// // a pendulum: T = 1/2 m l^2 w^2, V = -m g l cos(theta), a torque at the pivot
    /// let (theta, w, tau) = (g.symbol("theta"), g.symbol("w"), g.symbol("tau"));
    /// let (m, l, g0) = (2.0, 0.5, 9.81);
    /// let t = 0.5 * m * l * l * w * w;
    /// let v = -m * g0 * l * theta.cos();
    /// let eom = g.lagrange(&[theta], &[w], t, v, &[tau]).unwrap();
    /// let a = g.eval(&eom.accelerations, &[(theta, 0.3), (w, 1.0), (tau, 0.2)]).unwrap();
    /// let want = (0.2 - m * g0 * l * 0.3f64.sin()) / (m * l * l);
    /// assert!((a[0] - want).abs() < 1e-14);
    /// ```
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `q`, `qd` and `forces` have one entry per coordinate;
    /// [`Error::NotASymbol`] or [`Error::DuplicateSymbol`] unless `q` and `qd` are distinct
    /// symbols; [`Error::ForeignExpr`] for an expression of another graph.
    pub fn lagrange<'g>(
        &'g self,
        q: &[Expr<'g>],
        qd: &[Expr<'g>],
        kinetic: Expr<'g>,
        potential: Expr<'g>,
        forces: &[Expr<'g>],
    ) -> Result<EquationsOfMotion<'g>> {
        let n = q.len();
        for (context, found) in [
            ("Graph::lagrange velocities", qd.len()),
            ("Graph::lagrange forces", forces.len()),
        ] {
            if found != n {
                return Err(Error::LengthMismatch {
                    context,
                    expected: n,
                    found,
                });
            }
        }
        let along_qd: Vec<_> = q.iter().copied().zip(qd.iter().copied()).collect();
        let momentum = self.gradient(kinetic, qd)?;
        let mass = self.hessian(kinetic, qd)?;
        let momentum_rate_q = self.forward(&momentum, &along_qd)?;
        let dt_dq = self.gradient(kinetic, q)?;
        let dv_dq = self.gradient(potential, q)?;
        let bias: Vec<_> = (0..n)
            .map(|i| momentum_rate_q[i] - dt_dq[i] + dv_dq[i])
            .collect();
        // Q + dT/dq - dV/dq - (d(dT/dqd)/dq) qd, summed in this order
        let rhs: Vec<_> = (0..n)
            .map(|i| forces[i] + dt_dq[i] - dv_dq[i] - momentum_rate_q[i])
            .collect();
        let accelerations = mass.solve(&rhs)?;
        Ok(EquationsOfMotion {
            mass,
            bias,
            accelerations,
        })
    }

    /// Whether any of `exprs` depends on any of the symbols `symbols` (structurally: on a path
    /// of the graph, after simplification; a dependence that cancels exactly is gone).
    ///
    /// ```
    /// use costate_codegen::Graph;
    /// let g = Graph::new();
    /// let (x, y) = (g.symbol("x"), g.symbol("y"));
    /// assert!(g.depends_on(&[x.sin() * 2.0], &[x, y]).unwrap());
    /// assert!(!g.depends_on(&[x - x + y], &[x]).unwrap());
    /// ```
    ///
    /// # Errors
    /// [`Error::NotASymbol`] or [`Error::DuplicateSymbol`] unless `symbols` are distinct
    /// symbols; [`Error::ForeignExpr`] for an expression of another graph.
    pub fn depends_on<'g>(&'g self, exprs: &[Expr<'g>], symbols: &[Expr<'g>]) -> Result<bool> {
        let roots = self.ids("Graph::depends_on expressions", exprs)?;
        let symbols = self.symbol_ids("Graph::depends_on symbols", symbols)?;
        let cone = self.data().cone(&roots);
        Ok(cone.iter().any(|id| symbols.contains(id)))
    }
}
