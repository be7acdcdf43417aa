//! Finite-horizon, time-varying LQR on nalgebra fixed-size matrices (small systems).
//!
//! The problem (seed 001's general form, with the stacked matrices written as blocks so that
//! const generics work on stable Rust):
//!
//! ```text
//! minimise   sum_{t=0}^{N-1} l_t(x_t, u_t)  +  0.5 x_N' V_N x_N + v_N' x_N
//! subject to x_{t+1} = F_t [x_t; u_t] + f_t = A_t x_t + B_t u_t + f_t,   x_0 given,
//!
//! l_t(x, u) = 0.5 [x; u]' C_t [x; u] + [x; u]' c_t,
//! C_t = [[C_xx, C_xu], [C_xu', C_uu]],   c_t = [c_x; c_u].
//! ```
//!
//! The backward recursion, for t = N-1 down to 0, with `(V, v)` the value terms of step t+1:
//!
//! ```text
//! Q_t  = C_t + F_t' V F_t           q_t = c_t + F_t' (V f_t + v)
//! K_t  = -Q_uu^{-1} Q_ux            k_t = -Q_uu^{-1} q_u
//! V_t  = Q_xx + Q_xu K_t + K_t' Q_ux + K_t' Q_uu K_t  =  Q_xx + Q_xu K_t
//! v_t  = q_x + Q_xu k_t + K_t' q_u + K_t' Q_uu k_t   =  q_x + Q_xu k_t
//! s_t  = s_{t+1} + 0.5 f_t' V f_t + f_t' v + 0.5 k_t' q_u
//! ```
//!
//! so that the optimal cost-to-go is `V_t(x) = 0.5 x' V_t x + v_t' x + s_t` and the optimal
//! policy is `u_t = K_t x_t + k_t` (the right-hand simplifications hold because
//! `Q_uu K_t = -Q_ux` and `Q_uu k_t = -q_u`). `Q_uu` is factored by Cholesky; a stage where it
//! is not positive definite is reported as [`LqrError::QuuNotPositiveDefinite`].
//!
//! Everything lives on the stack; [`FiniteHorizonLqr::new`] allocates the per-stage outputs once
//! and [`FiniteHorizonLqr::backward`] / [`FiniteHorizonLqr::rollout`] allocate nothing.

use nalgebra::{Cholesky, SMatrix, SVector};

use super::{LqrError, Operand};
use crate::check::check_finite_fixed;

/// One stage of the finite-horizon problem: dynamics `x+ = A x + B u + f` and the stage cost
/// `0.5 x'C_xx x + x'C_xu u + 0.5 u'C_uu u + c_x'x + c_u'u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stage<const NX: usize, const NU: usize> {
    /// `A_t`: the state block of `F_t`.
    pub a: SMatrix<f64, NX, NX>,
    /// `B_t`: the control block of `F_t`.
    pub b: SMatrix<f64, NX, NU>,
    /// `f_t`: the affine term of the dynamics.
    pub f: SVector<f64, NX>,
    /// `C_xx`: state-state block of `C_t` (symmetric).
    pub cxx: SMatrix<f64, NX, NX>,
    /// `C_xu`: state-control cross block of `C_t` (`C_ux = C_xu'`).
    pub cxu: SMatrix<f64, NX, NU>,
    /// `C_uu`: control-control block of `C_t` (symmetric).
    pub cuu: SMatrix<f64, NU, NU>,
    /// `c_x`: linear state term of the cost.
    pub cx: SVector<f64, NX>,
    /// `c_u`: linear control term of the cost.
    pub cu: SVector<f64, NU>,
}

impl<const NX: usize, const NU: usize> Stage<NX, NU> {
    /// The regulator stage `x+ = A x + B u`, cost `0.5 x'Qx + 0.5 u'Ru`.
    pub fn lti(
        a: SMatrix<f64, NX, NX>,
        b: SMatrix<f64, NX, NU>,
        q: SMatrix<f64, NX, NX>,
        r: SMatrix<f64, NU, NU>,
    ) -> Self {
        Self {
            a,
            b,
            f: SVector::zeros(),
            cxx: q,
            cxu: SMatrix::zeros(),
            cuu: r,
            cx: SVector::zeros(),
            cu: SVector::zeros(),
        }
    }

    /// A tracking stage: `x+ = A x + B u + f`, cost
    /// `0.5 (x - x_ref)'Q (x - x_ref) + 0.5 (u - u_ref)'R (u - u_ref)` (its constant dropped),
    /// i.e. `C_xx = Q`, `C_uu = R`, `c_x = -Q x_ref`, `c_u = -R u_ref`.
    pub fn tracking(
        a: SMatrix<f64, NX, NX>,
        b: SMatrix<f64, NX, NU>,
        f: SVector<f64, NX>,
        q: SMatrix<f64, NX, NX>,
        r: SMatrix<f64, NU, NU>,
        x_ref: &SVector<f64, NX>,
        u_ref: &SVector<f64, NU>,
    ) -> Self {
        Self {
            a,
            b,
            f,
            cxx: q,
            cxu: SMatrix::zeros(),
            cuu: r,
            cx: -(q * x_ref),
            cu: -(r * u_ref),
        }
    }

    /// The stage cost `l_t(x, u)` (without constant).
    pub fn cost(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64 {
        0.5 * x.dot(&(self.cxx * x))
            + x.dot(&(self.cxu * u))
            + 0.5 * u.dot(&(self.cuu * u))
            + self.cx.dot(x)
            + self.cu.dot(u)
    }

    /// The dynamics `A x + B u + f`.
    pub fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        self.a * x + self.b * u + self.f
    }

    /// Every matrix of stage `stage` is finite; the error names the first entry that is not.
    fn check_finite(&self, stage: usize) -> Result<(), LqrError> {
        check_finite_fixed(Operand::StageA { stage }, &self.a)?;
        check_finite_fixed(Operand::StageB { stage }, &self.b)?;
        check_finite_fixed(Operand::StageF { stage }, &self.f)?;
        check_finite_fixed(Operand::StageCxx { stage }, &self.cxx)?;
        check_finite_fixed(Operand::StageCxu { stage }, &self.cxu)?;
        check_finite_fixed(Operand::StageCuu { stage }, &self.cuu)?;
        check_finite_fixed(Operand::StageCx { stage }, &self.cx)?;
        check_finite_fixed(Operand::StageCu { stage }, &self.cu)
    }
}

/// The terminal cost `0.5 x'V_N x + v_N'x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terminal<const NX: usize> {
    /// `V_N` (symmetric).
    pub vxx: SMatrix<f64, NX, NX>,
    /// `v_N`.
    pub vx: SVector<f64, NX>,
}

impl<const NX: usize> Terminal<NX> {
    /// The quadratic terminal cost `0.5 x'Q_N x`.
    pub fn quadratic(q_n: SMatrix<f64, NX, NX>) -> Self {
        Self {
            vxx: q_n,
            vx: SVector::zeros(),
        }
    }

    /// The terminal tracking cost `0.5 (x - x_ref)'Q_N (x - x_ref)` (its constant dropped).
    pub fn tracking(q_n: SMatrix<f64, NX, NX>, x_ref: &SVector<f64, NX>) -> Self {
        Self {
            vxx: q_n,
            vx: -(q_n * x_ref),
        }
    }

    /// The terminal cost at `x`.
    pub fn cost(&self, x: &SVector<f64, NX>) -> f64 {
        0.5 * x.dot(&(self.vxx * x)) + self.vx.dot(x)
    }
}

/// Solver and result of the fixed-size finite-horizon LQR: the gains `K_t`, `k_t` and the value
/// terms `V_t`, `v_t`, `s_t`, all allocated once for a horizon `N`.
///
/// ```
/// use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
/// use nalgebra::{SMatrix, SVector};
/// // x+ = x + u, Q = R = 1 (both weighted 0.5 as in 0.5 [x;u]'C[x;u]), terminal P = Q.
/// let one = SMatrix::<f64, 1, 1>::new(1.0);
/// let stages = vec![Stage::lti(one, one, one, one); 9];
/// let mut lqr = FiniteHorizonLqr::<1, 1>::new(9);
/// lqr.backward(&stages, &Terminal::quadratic(one))?;
/// assert!((lqr.value_hessians()[0][(0, 0)] - 1.6180).abs() < 1e-4);
/// assert!((lqr.gains()[0][(0, 0)] + 0.6180).abs() < 1e-4);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FiniteHorizonLqr<const NX: usize, const NU: usize> {
    gains: Vec<SMatrix<f64, NU, NX>>,
    feedforwards: Vec<SVector<f64, NU>>,
    vxx: Vec<SMatrix<f64, NX, NX>>,
    vx: Vec<SVector<f64, NX>>,
    s: Vec<f64>,
}

impl<const NX: usize, const NU: usize> FiniteHorizonLqr<NX, NU> {
    /// A solver for `horizon` stages (allocates its outputs once).
    pub fn new(horizon: usize) -> Self {
        Self {
            gains: vec![SMatrix::zeros(); horizon],
            feedforwards: vec![SVector::zeros(); horizon],
            vxx: vec![SMatrix::zeros(); horizon + 1],
            vx: vec![SVector::zeros(); horizon + 1],
            s: vec![0.0; horizon + 1],
        }
    }

    /// The horizon `N` (number of stages).
    pub fn horizon(&self) -> usize {
        self.gains.len()
    }

    /// The feedback gains `K_t`, t = 0..N-1.
    pub fn gains(&self) -> &[SMatrix<f64, NU, NX>] {
        &self.gains
    }

    /// The feedforward terms `k_t`, t = 0..N-1.
    pub fn feedforwards(&self) -> &[SVector<f64, NU>] {
        &self.feedforwards
    }

    /// The value Hessians `V_t`, t = 0..N (`V_N` is the terminal weight).
    pub fn value_hessians(&self) -> &[SMatrix<f64, NX, NX>] {
        &self.vxx
    }

    /// The value gradients `v_t`, t = 0..N.
    pub fn value_gradients(&self) -> &[SVector<f64, NX>] {
        &self.vx
    }

    /// The optimal cost from `x` at step `t`: `0.5 x'V_t x + v_t'x + s_t`.
    pub fn cost_to_go(&self, t: usize, x: &SVector<f64, NX>) -> f64 {
        0.5 * x.dot(&(self.vxx[t] * x)) + self.vx[t].dot(x) + self.s[t]
    }

    /// The backward pass over `stages` (length `N`) and `terminal`. Allocates nothing.
    pub fn backward(
        &mut self,
        stages: &[Stage<NX, NU>],
        terminal: &Terminal<NX>,
    ) -> Result<(), LqrError> {
        let n = self.horizon();
        if stages.len() != n {
            return Err(LqrError::HorizonMismatch {
                expected: n,
                got: stages.len(),
            });
        }
        check_finite_fixed(Operand::TerminalVxx, &terminal.vxx)?;
        check_finite_fixed(Operand::TerminalVx, &terminal.vx)?;
        self.vxx[n] = terminal.vxx;
        self.vx[n] = terminal.vx;
        self.s[n] = 0.0;
        for t in (0..n).rev() {
            let st = &stages[t];
            st.check_finite(t)?;
            let v = &self.vxx[t + 1];
            let vv = &self.vx[t + 1];
            let vf = v * st.f + vv;
            let va = v * st.a;
            let vb = v * st.b;
            let qxx = st.cxx + st.a.transpose() * va;
            let qux = st.cxu.transpose() + st.b.transpose() * va;
            let quu = st.cuu + st.b.transpose() * vb;
            let qx = st.cx + st.a.transpose() * vf;
            let qu = st.cu + st.b.transpose() * vf;
            let chol = Cholesky::new(quu).ok_or(LqrError::QuuNotPositiveDefinite { stage: t })?;
            let k_fb = -chol.solve(&qux);
            let k_ff = -chol.solve(&qu);
            let vn = qxx + qux.transpose() * k_fb;
            let vn = (vn + vn.transpose()) * 0.5;
            let vxn = qx + qux.transpose() * k_ff;
            let sn =
                self.s[t + 1] + 0.5 * st.f.dot(&(v * st.f)) + st.f.dot(vv) + 0.5 * k_ff.dot(&qu);
            if !(vn.iter().all(|x| x.is_finite())
                && vxn.iter().all(|x| x.is_finite())
                && sn.is_finite())
            {
                return Err(LqrError::Overflow {
                    what: Operand::ValueFunction,
                });
            }
            self.gains[t] = k_fb;
            self.feedforwards[t] = k_ff;
            self.vxx[t] = vn;
            self.vx[t] = vxn;
            self.s[t] = sn;
        }
        Ok(())
    }

    /// Rolls the optimal policy `u_t = K_t x_t + k_t` out from `x0` through the stages' own
    /// dynamics, writing `xs` (length N+1) and `us` (length N); returns the total cost
    /// (stage costs plus terminal cost). Allocates nothing.
    pub fn rollout(
        &self,
        stages: &[Stage<NX, NU>],
        terminal: &Terminal<NX>,
        x0: &SVector<f64, NX>,
        xs: &mut [SVector<f64, NX>],
        us: &mut [SVector<f64, NU>],
    ) -> Result<f64, LqrError> {
        let n = self.horizon();
        if stages.len() != n {
            return Err(LqrError::HorizonMismatch {
                expected: n,
                got: stages.len(),
            });
        }
        if xs.len() != n + 1 || us.len() != n {
            return Err(LqrError::HorizonMismatch {
                expected: n,
                got: us.len().min(xs.len().saturating_sub(1)),
            });
        }
        xs[0] = *x0;
        let mut cost = 0.0;
        for t in 0..n {
            let u = self.gains[t] * xs[t] + self.feedforwards[t];
            cost += stages[t].cost(&xs[t], &u);
            xs[t + 1] = stages[t].step(&xs[t], &u);
            us[t] = u;
        }
        cost += terminal.cost(&xs[n]);
        if cost.is_finite() {
            Ok(cost)
        } else {
            Err(LqrError::Overflow {
                what: Operand::RolloutCost,
            })
        }
    }
}
