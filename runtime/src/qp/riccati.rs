//! The Newton system of one interior-point iteration, solved as a Riccati recursion over the
//! knots: factorised once per iteration (`Riccati::factor`, `O(T (nx + nu)^3)`), then
//! solved for as many right-hand sides as the iteration needs (`Riccati::solve`, Mehrotra's
//! predictor and corrector, `O(T (nx + nu)^2)` each).
//!
//! With the slacks and multipliers eliminated, the Newton step `(dx, du, dpi)` is the
//! solution of an equality-constrained LQ problem (HPIPM's "condensed" KKT step, Frison &
//! Diehl 2017): minimise `sum 0.5 [dx; du]' Hbar_t [dx; du] + g_t' [dx; du]` subject to
//! `dx_{t+1} = A_t dx_t + B_t du_t + c_t` (and `dx_0 = 0` when `x_0` is fixed), where
//!
//! ```text
//! Hbar_t = [Q_t S_t'; S_t R_t] + C_t' W_t C_t,   C_t = [I 0; 0 I; D_t E_t],
//! W_t = diag(lambda_lower / s_lower + lambda_upper / s_upper)   (per bounded row),
//! ```
//!
//! (a soft side's term reduced by the elimination of its violation: `W Ws / (W + Ws)`,
//! [`super::ipm`]),
//!
//! the barrier-augmented Hessian, `g_t` the Newton right-hand side and `c_t` the dynamics'
//! residual. The recursion from `P_T = Hbar_T` (its `xx` block), `p_T = g_T`:
//!
//! ```text
//! Q_xx = Hbar_xx + A' P A    Q_ux = Hbar_ux + B' P A    Q_uu = Hbar_uu + B' P B (+ reg I)
//! K = -Q_uu^{-1} Q_ux        P_t = Q_xx + Q_ux' K       (factor: matrices only)
//! v = P c + p                k = -Q_uu^{-1} (g_u + B' v)
//! p_t = g_x + A' v + K' (g_u + B' v)                    (solve: vectors only)
//! ```
//!
//! then forward `du = K dx + k`, `dx+ = A dx + B du + c`, and the costate step
//! `dpi_{t+1} = P_{t+1} dx_{t+1} + p_{t+1}`. It is [`crate::lqr::finite`]'s recursion, split
//! into its matrix and vector halves so that the factorisation serves two right-hand sides.
//!
//! Why not [`crate::ddp::knot`]'s kernel: it computes the gains and the value update from one
//! right-hand side in one fused pass and keeps no factor of `Q_uu`, so Mehrotra's second
//! solve would repeat the whole factorisation (twice the matrix work of an iteration); its
//! input also has no place for the `C' W C` terms of the general rows.

use nalgebra::{SMatrix, SVector};

use super::problem::{InitialState, Knot};
use crate::ddp::Storage;

/// The barrier weights `lambda / s` of one knot's rows (0 where a side is unbounded),
/// summed over the lower and upper side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Weights<const NX: usize, const NU: usize, const NC: usize> {
    pub x: SVector<f64, NX>,
    pub u: SVector<f64, NU>,
    pub g: SVector<f64, NC>,
}

impl<const NX: usize, const NU: usize, const NC: usize> Default for Weights<NX, NU, NC> {
    fn default() -> Self {
        Self {
            x: SVector::zeros(),
            u: SVector::zeros(),
            g: SVector::zeros(),
        }
    }
}

/// The factor of the Newton matrix, one entry per knot, allocated once.
#[derive(Debug, Clone)]
pub(crate) struct Riccati<const NX: usize, const NU: usize, S: Storage> {
    /// `P_t` (knots `0 ..= T`; `P_0` only for a free `x_0`).
    p: S::Buf<SMatrix<f64, NX, NX>>,
    /// `K_t` (knots `0 .. T`).
    gain: S::Buf<SMatrix<f64, NU, NX>>,
    /// The lower Cholesky factor of `Q_uu` (knots `0 .. T`).
    chol: S::Buf<SMatrix<f64, NU, NU>>,
    /// `p_t` of the last solve.
    pv: S::Buf<SVector<f64, NX>>,
    /// `k_t` of the last solve.
    k: S::Buf<SVector<f64, NU>>,
    /// The lower Cholesky factor of `P_0 + reg I` (free `x_0` only).
    p0_chol: SMatrix<f64, NX, NX>,
}

/// `L` with `L L' = m` (lower triangle of `m` read), or `None` if a pivot is not positive.
fn cholesky<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    let mut l = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        // NaN fails this test too
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return None;
        }
        let root = libm::sqrt(d);
        l[(j, j)] = root;
        let inv = 1.0 / root;
        for i in j + 1..N {
            let mut v = m[(i, j)];
            for k in 0..j {
                v -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = v * inv;
        }
    }
    Some(l)
}

/// Overwrites `b` (columns) with `(L L')^{-1} b`.
fn chol_solve<const N: usize, const C: usize>(l: &SMatrix<f64, N, N>, b: &mut SMatrix<f64, N, C>) {
    for c in 0..C {
        for i in 0..N {
            let mut v = b[(i, c)];
            for k in 0..i {
                v -= l[(i, k)] * b[(k, c)];
            }
            b[(i, c)] = v / l[(i, i)];
        }
        for i in (0..N).rev() {
            let mut v = b[(i, c)];
            for k in i + 1..N {
                v -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = v / l[(i, i)];
        }
    }
}

/// `m + diag(w)`.
fn plus_diag<const N: usize>(mut m: SMatrix<f64, N, N>, w: &SVector<f64, N>) -> SMatrix<f64, N, N> {
    for i in 0..N {
        m[(i, i)] += w[i];
    }
    m
}

impl<const NX: usize, const NU: usize, S: Storage> Riccati<NX, NU, S> {
    /// Buffers for `horizon` controls.
    pub fn new(horizon: usize) -> Self {
        Self {
            p: S::buffer(horizon + 1, SMatrix::zeros()),
            gain: S::buffer(horizon, SMatrix::zeros()),
            chol: S::buffer(horizon, SMatrix::zeros()),
            pv: S::buffer(horizon + 1, SVector::zeros()),
            k: S::buffer(horizon, SVector::zeros()),
            p0_chol: SMatrix::zeros(),
        }
    }

    /// `K_t` of the last factorisation (knots `0 .. T`).
    pub fn gains(&self) -> &[SMatrix<f64, NU, NX>] {
        &self.gain
    }

    /// Factorises the Newton matrix of `knots` with the barrier weights `w` (one per knot);
    /// `Err(t)` names the knot whose `Q_uu` (or free `P_0`) is not positive definite.
    pub fn factor<const NC: usize>(
        &mut self,
        knots: &[Knot<NX, NU, NC>],
        w: &[Weights<NX, NU, NC>],
        x0: &InitialState<NX>,
        reg: f64,
    ) -> Result<(), usize> {
        let t_end = self.gain.len();
        let last = &knots[t_end];
        let mut p = plus_diag(last.lxx, &w[t_end].x);
        if NC > 0 {
            let wd = SMatrix::<f64, NC, NX>::from_fn(|i, j| w[t_end].g[i] * last.d[(i, j)]);
            p += last.d.tr_mul(&wd);
        }
        self.p[t_end] = p;
        let free = matches!(x0, InitialState::Free);
        for t in (0..t_end).rev() {
            let kn = &knots[t];
            let wt = &w[t];
            let p_next = &self.p[t + 1];
            let pa = p_next * kn.a;
            let pb = p_next * kn.b;
            let mut quu = plus_diag(kn.luu, &wt.u) + kn.b.tr_mul(&pb);
            let mut qux = kn.lux + kn.b.tr_mul(&pa);
            if NC > 0 {
                let we = SMatrix::<f64, NC, NU>::from_fn(|i, j| wt.g[i] * kn.e[(i, j)]);
                quu += kn.e.tr_mul(&we);
                qux += we.tr_mul(&kn.d);
            }
            for i in 0..NU {
                quu[(i, i)] += reg;
            }
            let l = cholesky(&quu).ok_or(t)?;
            let mut gain = qux;
            chol_solve(&l, &mut gain);
            gain = -gain;
            self.chol[t] = l;
            self.gain[t] = gain;
            if t > 0 || free {
                let mut qxx = plus_diag(kn.lxx, &wt.x) + kn.a.tr_mul(&pa);
                if NC > 0 {
                    let wd = SMatrix::<f64, NC, NX>::from_fn(|i, j| wt.g[i] * kn.d[(i, j)]);
                    qxx += kn.d.tr_mul(&wd);
                }
                let mut p = qxx + qux.tr_mul(&gain);
                // symmetric in exact arithmetic; kept so against rounding drift over the horizon
                for i in 0..NX {
                    for j in 0..i {
                        let v = 0.5 * (p[(i, j)] + p[(j, i)]);
                        p[(i, j)] = v;
                        p[(j, i)] = v;
                    }
                }
                self.p[t] = p;
            }
        }
        if free {
            let mut p0 = self.p[0];
            for i in 0..NX {
                p0[(i, i)] += reg;
            }
            self.p0_chol = cholesky(&p0).ok_or(0usize)?;
        }
        Ok(())
    }

    /// Solves the factorised system for the right-hand side `(gx, gu)` (per knot; `gu` at the
    /// last knot is not read) and the dynamics' residuals `c` (`c_t` for `t < T`), writing
    /// the steps `dx` (`T + 1`), `du` (`T`) and `dpi` (`dpi[t]`: the costate of the dynamics
    /// into knot `t`, `dpi[0]` zero).
    pub fn solve<const NC: usize>(
        &mut self,
        knots: &[Knot<NX, NU, NC>],
        x0: &InitialState<NX>,
        gx: &[SVector<f64, NX>],
        gu: &[SVector<f64, NU>],
        c: &[SVector<f64, NX>],
        dx: &mut [SVector<f64, NX>],
        du: &mut [SVector<f64, NU>],
        dpi: &mut [SVector<f64, NX>],
    ) {
        let t_end = self.gain.len();
        self.pv[t_end] = gx[t_end];
        for t in (0..t_end).rev() {
            let kn = &knots[t];
            let v = self.p[t + 1] * c[t] + self.pv[t + 1];
            let qu = gu[t] + kn.b.tr_mul(&v);
            let mut k = qu;
            chol_solve(&self.chol[t], &mut k);
            self.k[t] = -k;
            self.pv[t] = gx[t] + kn.a.tr_mul(&v) + self.gain[t].tr_mul(&qu);
        }
        dx[0] = match x0 {
            InitialState::Fixed(_) => SVector::zeros(),
            InitialState::Free => {
                let mut d = -self.pv[0];
                chol_solve(&self.p0_chol, &mut d);
                d
            }
        };
        dpi[0] = SVector::zeros();
        for t in 0..t_end {
            let kn = &knots[t];
            du[t] = self.gain[t] * dx[t] + self.k[t];
            dx[t + 1] = kn.a * dx[t] + kn.b * du[t] + c[t];
            dpi[t + 1] = self.p[t + 1] * dx[t + 1] + self.pv[t + 1];
        }
    }
}
