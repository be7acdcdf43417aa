//! Integral reinforcement learning for the continuous-time LQR without `A`: IRL policy
//! iteration (Vrabie, Pastravanu, Abu-Khalaf & Lewis 2009) and CT HDP, its greedy form
//! (Vrabie & Lewis; seed 002).
//!
//! Along a trajectory of `xdot = A x + B u` under `u = K_i x`, the value `V_i(x) = x' P_i x`
//! satisfies the integral Bellman equation over any interval `[t, t + T]`:
//!
//! ```text
//! IRL policy iteration:  x(t)' P_i x(t) - x(t+T)' P_i x(t+T) = int_t^{t+T} (x'Qx + u'Ru) dτ
//! CT HDP (greedy):       x(t)' P_{i+1} x(t) = int_t^{t+T} (x'Qx + u'Ru) dτ + x(t+T)' P_i x(t+T)
//! policy update:         K_{i+1} = -R^{-1} B' P_i
//! ```
//!
//! `A` never appears: the learner receives the measured `x(t)`, `x(t+T)` and the measured cost
//! integral (the plant's cost as an extra state, see [`super::plant::ContinuousLinearPlant`]).
//! Only `B` (and `R`) are needed, for the policy update. Each update solves for the
//! `n(n+1)/2` weights of `P` from a batch of intervals collected under one policy, by
//! pivoted-QR least squares with rows scaled by `1 / |x(t)|^2`. A batch that does not excite
//! all directions of the quadratic basis (a trajectory that has settled onto one mode) is
//! [`AdpError::RankDeficient`].
//!
//! Policy iteration is Newton's method in disguise (Kleinman's iteration without `A`): it needs
//! a stabilizing `K_0` and converges quadratically; an unstable policy is detected by the
//! learned `P` not being positive definite. CT HDP needs no stabilizing `K_0` and is a
//! quasi-Newton iteration (seed 002, Lemma 1) that converges linearly, at a rate set by `T`.

use crate::lqr::MatrixInput;
use faer::{Mat, MatRef};

use super::linalg::{
    LeastSquares, add_quadratic_form, quad_features, quad_len, relative_change, solve_small,
    unpack_sym,
};
use super::{AdpError, Setting};
use crate::check::{check_matrix, check_vector, is_positive_definite};
use crate::ddp::error::first_invalid;
use crate::lqr::LqrError;
use crate::lqr::Operand;

/// Which integral Bellman equation is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IrlUpdate {
    /// IRL policy iteration (Vrabie et al. 2009): full evaluation of the current policy.
    PolicyIteration,
    /// CT HDP: the greedy value update (no stabilizing initial gain needed).
    Greedy,
}

/// Options of [`IrlLearner`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrlOptions {
    /// The update rule. Default `PolicyIteration`.
    pub update: IrlUpdate,
    /// Intervals per update; `None` = the number of unknowns `n(n+1)/2`. Default `None`.
    pub batch: Option<usize>,
    /// Relative pivot threshold of the least-squares rank test. Default `1e-10`.
    pub rank_tol: f64,
}

impl Default for IrlOptions {
    fn default() -> Self {
        Self {
            update: IrlUpdate::PolicyIteration,
            batch: None,
            rank_tol: 1e-10,
        }
    }
}

/// What one policy update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrlRecord {
    /// Number of the update (1-based).
    pub iteration: usize,
    /// `|P_new - P_old|_F / |P_new|_F`.
    pub p_change: f64,
    /// Intervals in the batch.
    pub rows: usize,
    /// Reciprocal condition estimate of the (scaled) regression matrix.
    pub rcond: f64,
    /// Residual norm of the least-squares fit (scaled rows).
    pub fit_residual: f64,
}

/// Online IRL / CT HDP learner of the CARE solution from measured trajectory intervals.
///
/// ```
/// use costate::adp::irl::{IrlLearner, IrlOptions};
/// use costate::adp::plant::ContinuousLinearPlant;
/// use faer::mat;
/// // xdot = -x + u, Q = R = 1: P = sqrt(2) - 1. The learner never sees A.
/// let (a, b, q, r) = (mat![[-1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let mut irl = IrlLearner::new(b.as_ref(), r.as_ref(), mat![[0.0]].as_ref(), IrlOptions::default())?;
/// let mut plant = ContinuousLinearPlant::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &[1.0])?;
/// for _ in 0..8 {
///     let x0 = plant.state().to_vec();
///     let cost = plant.advance(irl.gain(), 0.1, 200)?;
///     irl.observe(&x0, plant.state(), cost)?;
/// }
/// assert!((irl.value_matrix()[(0, 0)] - (2f64.sqrt() - 1.0)).abs() < 1e-9);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
#[derive(Debug, Clone)]
pub struct IrlLearner {
    n: usize,
    m: usize,
    b: Mat<f64>,
    r: Mat<f64>,
    opts: IrlOptions,
    batch: usize,
    p: Mat<f64>,
    p_new: Mat<f64>,
    gain: Mat<f64>,
    w: Vec<f64>,
    x0: Vec<f64>,
    x1: Vec<f64>,
    cost: Vec<f64>,
    count: usize,
    ls: LeastSquares,
    rhs: Vec<f64>,
    feat: Vec<f64>,
    feat2: Vec<f64>,
    updates: usize,
}

impl IrlLearner {
    /// A learner with input matrix `B` (n x m), control weight `R` and initial gain `K0`
    /// (`u = K x`). `P` starts at 0.
    pub fn new(
        b: impl MatrixInput,
        r: impl MatrixInput,
        k0: impl MatrixInput,
        opts: IrlOptions,
    ) -> Result<Self, AdpError> {
        let (b, r, k0) = (b.as_faer(), r.as_faer(), k0.as_faer());
        let n = b.nrows();
        let m = b.ncols();
        check_matrix(Operand::B, b, n, m)?;
        check_matrix(Operand::R, r, m, m)?;
        check_matrix(Operand::InitialGain, k0, m, n)?;
        let p = quad_len(n);
        let batch = opts.batch.unwrap_or(p);
        first_invalid(
            [
                (batch >= 1, Setting::Batch, "must be >= 1"),
                (opts.rank_tol > 0.0, Setting::RankTol, "must be > 0"),
            ],
            AdpError::invalid,
        )?;
        if !is_positive_definite(r) {
            return Err(AdpError::NotPositiveDefinite { what: Operand::R });
        }
        Ok(Self {
            n,
            m,
            b: b.to_owned(),
            r: r.to_owned(),
            opts,
            batch,
            p: Mat::zeros(n, n),
            p_new: Mat::zeros(n, n),
            gain: k0.to_owned(),
            w: vec![0.0; p],
            x0: vec![0.0; batch * n],
            x1: vec![0.0; batch * n],
            cost: vec![0.0; batch],
            count: 0,
            ls: LeastSquares::new(batch, p, opts.rank_tol),
            rhs: vec![0.0; batch],
            feat: vec![0.0; p],
            feat2: vec![0.0; p],
            updates: 0,
        })
    }

    /// The gain of the current policy (`u = K x`, m x n).
    pub fn gain(&self) -> MatRef<'_, f64> {
        self.gain.as_ref()
    }

    /// The current value matrix `P`.
    pub fn value_matrix(&self) -> MatRef<'_, f64> {
        self.p.as_ref()
    }

    /// Number of policy updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Intervals per update.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// Records one interval: the state at its start and end and the measured cost integral
    /// over it, all under the current policy. When the batch is full, updates `P` and the
    /// policy and returns what the update did.
    pub fn observe(
        &mut self,
        x_start: &[f64],
        x_end: &[f64],
        cost: f64,
    ) -> Result<Option<IrlRecord>, AdpError> {
        let n = self.n;
        check_vector(Operand::StartState, x_start, n)?;
        check_vector(Operand::EndState, x_end, n)?;
        if !cost.is_finite() {
            return Err(LqrError::NonFinite {
                what: Operand::Cost,
                row: 0,
                col: 0,
            }
            .into());
        }
        let c = self.count;
        self.x0[c * n..(c + 1) * n].copy_from_slice(x_start);
        self.x1[c * n..(c + 1) * n].copy_from_slice(x_end);
        self.cost[c] = cost;
        self.count += 1;
        if self.count < self.batch {
            return Ok(None);
        }
        self.count = 0;
        self.update().map(Some)
    }

    fn update(&mut self) -> Result<IrlRecord, AdpError> {
        let n = self.n;
        let rows = self.batch;
        let greedy = self.opts.update == IrlUpdate::Greedy;
        for s in 0..rows {
            let x0 = &self.x0[s * n..(s + 1) * n];
            let x1 = &self.x1[s * n..(s + 1) * n];
            let nx: f64 = x0.iter().map(|v| v * v).sum();
            let scale = if nx > 0.0 { 1.0 / nx } else { 1.0 };
            quad_features(x0, &mut self.feat);
            let mut t = self.cost[s];
            if greedy {
                t = add_quadratic_form(t, self.p.as_ref(), x1);
            } else {
                quad_features(x1, &mut self.feat2);
                for (f, g) in self.feat.iter_mut().zip(&self.feat2) {
                    *f -= g;
                }
            }
            for f in self.feat.iter_mut() {
                *f *= scale;
            }
            self.ls.set_row(s, &self.feat);
            self.rhs[s] = t * scale;
        }
        let info = self.ls.factor(rows)?;
        let fit_residual = self.ls.solve(&self.rhs, &mut self.w)?;
        unpack_sym(&self.w, &mut self.p_new);
        if !greedy && !is_positive_definite(self.p_new.as_ref()) {
            return Err(AdpError::NotPositiveDefinite {
                what: Operand::PolicyValue,
            });
        }
        let p_change = relative_change(self.p_new.as_ref(), self.p.as_ref());
        std::mem::swap(&mut self.p, &mut self.p_new);
        let rhs = -(self.b.transpose() * &self.p);
        self.gain = solve_small(self.r.as_ref(), rhs.as_ref(), Operand::R)?;
        debug_assert_eq!(self.gain.nrows(), self.m);
        self.updates += 1;
        Ok(IrlRecord {
            iteration: self.updates,
            p_change,
            rows,
            rcond: info.rcond,
            fit_residual,
        })
    }
}
