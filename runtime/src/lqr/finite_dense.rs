//! Finite-horizon, time-varying LQR on faer matrices (large systems).
//!
//! The same problem and recursion as [`super::finite`] (see there for the formulas), for
//! dimensions known only at run time. [`DenseFiniteHorizonLqr::new`] allocates the outputs and
//! every temporary of the backward pass once; [`DenseFiniteHorizonLqr::backward`] then runs
//! allocation-free on faer's low-level kernels (`matmul` into preallocated blocks, in-place
//! Cholesky on a preallocated [`MemBuffer`]), single-threaded (`Par::Seq`).
//!
//! Which version to use is a measured question (`runtime/benches/lqr.rs`, summarised in the
//! module docs of [`crate::lqr`]): at n = 12, m = 4 the two versions are within run-to-run
//! noise of each other on this project's machines.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::linalg::matmul::matmul;
use faer::{Accum, Col, Mat, MatMut, MatRef, Par};

use super::LqrError;
use crate::check::{all_finite, check_finite, check_shape, symmetrize};
use crate::lqr::Operand;

/// One stage: dynamics `x+ = A x + B u + f`, cost
/// `0.5 x'C_xx x + x'C_xu u + 0.5 u'C_uu u + c_x'x + c_u'u`.
#[derive(Debug, Clone)]
pub struct DenseStage {
    /// `A_t` (n x n).
    pub a: Mat<f64>,
    /// `B_t` (n x m).
    pub b: Mat<f64>,
    /// `f_t` (n).
    pub f: Col<f64>,
    /// `C_xx` (n x n, symmetric).
    pub cxx: Mat<f64>,
    /// `C_xu` (n x m).
    pub cxu: Mat<f64>,
    /// `C_uu` (m x m, symmetric).
    pub cuu: Mat<f64>,
    /// `c_x` (n).
    pub cx: Col<f64>,
    /// `c_u` (m).
    pub cu: Col<f64>,
}

impl DenseStage {
    /// The regulator stage `x+ = A x + B u`, cost `0.5 x'Qx + 0.5 u'Ru`.
    pub fn lti(a: Mat<f64>, b: Mat<f64>, q: Mat<f64>, r: Mat<f64>) -> Self {
        let (n, m) = (b.nrows(), b.ncols());
        Self {
            a,
            b,
            f: Col::zeros(n),
            cxx: q,
            cxu: Mat::zeros(n, m),
            cuu: r,
            cx: Col::zeros(n),
            cu: Col::zeros(m),
        }
    }

    /// The stage cost at `(x, u)`.
    pub fn cost(&self, x: &Col<f64>, u: &Col<f64>) -> f64 {
        let xr = x.as_mat();
        let ur = u.as_mat();
        0.5 * quad(self.cxx.as_ref(), xr, xr)
            + quad(self.cxu.as_ref(), xr, ur)
            + 0.5 * quad(self.cuu.as_ref(), ur, ur)
            + dot(self.cx.as_mat(), xr)
            + dot(self.cu.as_mat(), ur)
    }

    /// The shapes, then the finiteness, of stage `stage`'s matrices.
    fn check(&self, stage: usize, n: usize, m: usize) -> Result<(), LqrError> {
        let parts = [
            (Operand::StageA { stage }, self.a.as_ref(), n, n),
            (Operand::StageB { stage }, self.b.as_ref(), n, m),
            (Operand::StageF { stage }, self.f.as_mat(), n, 1),
            (Operand::StageCxx { stage }, self.cxx.as_ref(), n, n),
            (Operand::StageCxu { stage }, self.cxu.as_ref(), n, m),
            (Operand::StageCuu { stage }, self.cuu.as_ref(), m, m),
            (Operand::StageCx { stage }, self.cx.as_mat(), n, 1),
            (Operand::StageCu { stage }, self.cu.as_mat(), m, 1),
        ];
        for (what, x, rows, cols) in parts {
            check_shape(what, x, rows, cols)?;
        }
        for (what, x, ..) in parts {
            check_finite(what, x)?;
        }
        Ok(())
    }
}

/// The terminal cost `0.5 x'V_N x + v_N'x`.
#[derive(Debug, Clone)]
pub struct DenseTerminal {
    /// `V_N` (n x n, symmetric).
    pub vxx: Mat<f64>,
    /// `v_N` (n).
    pub vx: Col<f64>,
}

impl DenseTerminal {
    /// The terminal cost at `x`.
    pub fn cost(&self, x: &Col<f64>) -> f64 {
        0.5 * quad(self.vxx.as_ref(), x.as_mat(), x.as_mat()) + dot(self.vx.as_mat(), x.as_mat())
    }
}

/// Solver and result of the faer finite-horizon LQR for state dimension `n`, control dimension
/// `m` and horizon `N`, with its workspace.
///
/// ```
/// use costate::lqr::finite_dense::{DenseFiniteHorizonLqr, DenseStage, DenseTerminal};
/// use faer::{Col, Mat};
/// let one = || Mat::<f64>::identity(1, 1);
/// let stages = vec![DenseStage::lti(one(), one(), one(), one()); 9];
/// let terminal = DenseTerminal { vxx: one(), vx: Col::zeros(1) };
/// let mut lqr = DenseFiniteHorizonLqr::new(1, 1, 9);
/// lqr.backward(&stages, &terminal)?;
/// assert!((lqr.value_hessians()[0][(0, 0)] - 1.6180).abs() < 1e-4);
/// assert!((lqr.gains()[0][(0, 0)] + 0.6180).abs() < 1e-4);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub struct DenseFiniteHorizonLqr {
    n: usize,
    m: usize,
    gains: Vec<Mat<f64>>,
    feedforwards: Vec<Col<f64>>,
    vxx: Vec<Mat<f64>>,
    vx: Vec<Col<f64>>,
    s: Vec<f64>,
    // workspace
    va: Mat<f64>,
    vb: Mat<f64>,
    vf: Mat<f64>,
    qux: Mat<f64>,
    quu: Mat<f64>,
    qu: Mat<f64>,
    mem: MemBuffer,
}

impl std::fmt::Debug for DenseFiniteHorizonLqr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseFiniteHorizonLqr")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("horizon", &self.horizon())
            .finish_non_exhaustive()
    }
}

impl DenseFiniteHorizonLqr {
    /// A solver for state dimension `n`, control dimension `m` and `horizon` stages; allocates
    /// everything the backward pass needs.
    pub fn new(n: usize, m: usize, horizon: usize) -> Self {
        let req = llt::factor::cholesky_in_place_scratch::<f64>(m, Par::Seq, Default::default())
            .or(llt::solve::solve_in_place_scratch::<f64>(m, n, Par::Seq));
        Self {
            n,
            m,
            gains: vec![Mat::zeros(m, n); horizon],
            feedforwards: vec![Col::zeros(m); horizon],
            vxx: vec![Mat::zeros(n, n); horizon + 1],
            vx: vec![Col::zeros(n); horizon + 1],
            s: vec![0.0; horizon + 1],
            va: Mat::zeros(n, n),
            vb: Mat::zeros(n, m),
            vf: Mat::zeros(n, 1),
            qux: Mat::zeros(m, n),
            quu: Mat::zeros(m, m),
            qu: Mat::zeros(m, 1),
            mem: MemBuffer::new(req),
        }
    }

    /// The horizon `N`.
    pub fn horizon(&self) -> usize {
        self.gains.len()
    }

    /// The feedback gains `K_t` (m x n), t = 0..N-1.
    pub fn gains(&self) -> &[Mat<f64>] {
        &self.gains
    }

    /// The feedforward terms `k_t`, t = 0..N-1.
    pub fn feedforwards(&self) -> &[Col<f64>] {
        &self.feedforwards
    }

    /// The value Hessians `V_t`, t = 0..N.
    pub fn value_hessians(&self) -> &[Mat<f64>] {
        &self.vxx
    }

    /// The value gradients `v_t`, t = 0..N.
    pub fn value_gradients(&self) -> &[Col<f64>] {
        &self.vx
    }

    /// The optimal cost from `x` at step `t`: `0.5 x'V_t x + v_t'x + s_t`.
    pub fn cost_to_go(&self, t: usize, x: &Col<f64>) -> f64 {
        0.5 * quad(self.vxx[t].as_ref(), x.as_mat(), x.as_mat())
            + dot(self.vx[t].as_mat(), x.as_mat())
            + self.s[t]
    }

    /// The backward pass over `stages` (length `N`) and `terminal`. Allocates nothing.
    pub fn backward(
        &mut self,
        stages: &[DenseStage],
        terminal: &DenseTerminal,
    ) -> Result<(), LqrError> {
        let (n, m, h) = (self.n, self.m, self.horizon());
        if stages.len() != h {
            return Err(LqrError::HorizonMismatch {
                expected: h,
                got: stages.len(),
            });
        }
        check_shape(Operand::TerminalVxx, terminal.vxx.as_ref(), n, n)?;
        check_shape(Operand::TerminalVx, terminal.vx.as_mat(), n, 1)?;
        check_finite(Operand::TerminalVxx, terminal.vxx.as_ref())?;
        check_finite(Operand::TerminalVx, terminal.vx.as_mat())?;
        self.vxx[h].copy_from(&terminal.vxx);
        self.vx[h].copy_from(&terminal.vx);
        self.s[h] = 0.0;
        let par = Par::Seq;
        for t in (0..h).rev() {
            let st = &stages[t];
            st.check(t, n, m)?;
            let (vlo, vhi) = self.vxx.split_at_mut(t + 1);
            let v = vhi[0].as_ref();
            let (vxlo, vxhi) = self.vx.split_at_mut(t + 1);
            let vv = vxhi[0].as_mat();
            // vf = V f + v
            self.vf.copy_from(vv);
            matmul(self.vf.as_mut(), Accum::Add, v, st.f.as_mat(), 1.0, par);
            matmul(self.va.as_mut(), Accum::Replace, v, st.a.as_ref(), 1.0, par);
            matmul(self.vb.as_mut(), Accum::Replace, v, st.b.as_ref(), 1.0, par);
            // Q_xx into V_t directly (it becomes V_t after the update below).
            let vt = &mut vlo[t];
            vt.copy_from(&st.cxx);
            matmul(
                vt.as_mut(),
                Accum::Add,
                st.a.transpose(),
                self.va.as_ref(),
                1.0,
                par,
            );
            self.qux.copy_from(st.cxu.transpose());
            matmul(
                self.qux.as_mut(),
                Accum::Add,
                st.b.transpose(),
                self.va.as_ref(),
                1.0,
                par,
            );
            self.quu.copy_from(&st.cuu);
            matmul(
                self.quu.as_mut(),
                Accum::Add,
                st.b.transpose(),
                self.vb.as_ref(),
                1.0,
                par,
            );
            // q_x into v_t, q_u
            let vxt = &mut vxlo[t];
            vxt.copy_from(&st.cx);
            matmul(
                vxt.as_mat_mut(),
                Accum::Add,
                st.a.transpose(),
                self.vf.as_ref(),
                1.0,
                par,
            );
            self.qu.copy_from(st.cu.as_mat());
            matmul(
                self.qu.as_mut(),
                Accum::Add,
                st.b.transpose(),
                self.vf.as_ref(),
                1.0,
                par,
            );
            // s_{t+1} + 0.5 f'V f + f'v  (V f = vf - v)
            let fvf_plus_fv = 0.5 * (dot(st.f.as_mat(), self.vf.as_ref()) + dot(st.f.as_mat(), vv));
            // Cholesky of Q_uu (in place), then K = -Q_uu^{-1} Q_ux, k = -Q_uu^{-1} q_u.
            let stack = MemStack::new(&mut self.mem);
            if llt::factor::cholesky_in_place(
                self.quu.as_mut(),
                Default::default(),
                par,
                stack,
                Default::default(),
            )
            .is_err()
            {
                return Err(LqrError::QuuNotPositiveDefinite { stage: t });
            }
            let kt = &mut self.gains[t];
            neg_copy(kt.as_mut(), self.qux.as_ref());
            llt::solve::solve_in_place(self.quu.as_ref(), kt.as_mut(), par, stack);
            let kff = &mut self.feedforwards[t];
            neg_copy(kff.as_mat_mut(), self.qu.as_ref());
            llt::solve::solve_in_place(self.quu.as_ref(), kff.as_mat_mut(), par, stack);
            // V_t = Q_xx + Q_xu K ; v_t = q_x + Q_xu k
            matmul(
                vt.as_mut(),
                Accum::Add,
                self.qux.transpose(),
                kt.as_ref(),
                1.0,
                par,
            );
            symmetrize(vt.as_mut());
            matmul(
                vxt.as_mat_mut(),
                Accum::Add,
                self.qux.transpose(),
                kff.as_mat(),
                1.0,
                par,
            );
            let s = self.s[t + 1] + fvf_plus_fv + 0.5 * dot(kff.as_mat(), self.qu.as_ref());
            if !(s.is_finite() && all_finite(vt.as_ref()) && all_finite(vxt.as_mat())) {
                return Err(LqrError::Overflow {
                    what: Operand::ValueFunction,
                });
            }
            self.s[t] = s;
        }
        Ok(())
    }

    /// Rolls the optimal policy out from `x0` through the stages' dynamics, writing `xs`
    /// (length N+1, each of length n) and `us` (length N, each of length m); returns the total
    /// cost. Allocates nothing.
    pub fn rollout(
        &self,
        stages: &[DenseStage],
        terminal: &DenseTerminal,
        x0: &Col<f64>,
        xs: &mut [Col<f64>],
        us: &mut [Col<f64>],
    ) -> Result<f64, LqrError> {
        let h = self.horizon();
        if stages.len() != h || xs.len() != h + 1 || us.len() != h {
            return Err(LqrError::HorizonMismatch {
                expected: h,
                got: us.len(),
            });
        }
        check_shape(Operand::InitialState, x0.as_mat(), self.n, 1)?;
        xs[0].copy_from(x0);
        let mut cost = 0.0;
        let par = Par::Seq;
        for t in 0..h {
            let (xl, xr) = xs.split_at_mut(t + 1);
            let x = &xl[t];
            let u = &mut us[t];
            u.copy_from(&self.feedforwards[t]);
            matmul(
                u.as_mat_mut(),
                Accum::Add,
                self.gains[t].as_ref(),
                x.as_mat(),
                1.0,
                par,
            );
            cost += stages[t].cost(x, u);
            let xn = &mut xr[0];
            xn.copy_from(&stages[t].f);
            matmul(
                xn.as_mat_mut(),
                Accum::Add,
                stages[t].a.as_ref(),
                x.as_mat(),
                1.0,
                par,
            );
            matmul(
                xn.as_mat_mut(),
                Accum::Add,
                stages[t].b.as_ref(),
                u.as_mat(),
                1.0,
                par,
            );
        }
        cost += terminal.cost(&xs[h]);
        if cost.is_finite() {
            Ok(cost)
        } else {
            Err(LqrError::Overflow {
                what: Operand::RolloutCost,
            })
        }
    }
}

fn neg_copy(mut dst: MatMut<'_, f64>, src: MatRef<'_, f64>) {
    for j in 0..src.ncols() {
        for i in 0..src.nrows() {
            dst[(i, j)] = -src[(i, j)];
        }
    }
}

/// `x' M y` for column matrices `x`, `y`.
fn quad(m: MatRef<'_, f64>, x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        let mut c = 0.0;
        for i in 0..m.nrows() {
            c += x[(i, 0)] * m[(i, j)];
        }
        s += c * y[(j, 0)];
    }
    s
}

fn dot(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> f64 {
    (0..x.nrows()).map(|i| x[(i, 0)] * y[(i, 0)]).sum()
}
