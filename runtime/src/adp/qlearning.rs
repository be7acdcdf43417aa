//! Q-learning for the discrete-time LQR without `A` and `B`: action-dependent HDP (ADHDP,
//! Werbos 1989; the greedy Q update of Al-Tamimi, Lewis & Abu-Khalaf 2007) and Q-function
//! policy iteration (Bradtke, Ydstie & Barto 1994).
//!
//! For `x+ = A x + B u` and the cost `r(x, u) = x'Qx + u'Ru`, the Q function of a linear policy
//! is quadratic, `Q(x, u) = z' H z` with `z = (x, u)`:
//!
//! ```text
//! H = [[Q + A'PA, A'PB], [B'PA, R + B'PB]],      the greedy policy  u = L x,  L = -H_uu^{-1} H_ux
//! ```
//!
//! `H` is learned from measured samples `(x_k, u_k, x_{k+1})` through the quadratic Kronecker
//! basis `Q(z) = h' zbar` ([`super::linalg::quad_features`], `(n+m)(n+m+1)/2` weights):
//!
//! ```text
//! ADHDP (greedy):    h_{j+1}' zbar(x_k, u_k) = r(x_k, u_k) + h_j' zbar(x_{k+1}, L_j x_{k+1})
//! policy iteration:  h_{j+1}' [zbar(x_k, u_k) - zbar(x_{k+1}, L_j x_{k+1})] = r(x_k, u_k)
//! ```
//!
//! Both equations hold for **any** applied `u_k`, so probing noise added to the policy
//! (needed for persistence of excitation) does not bias the result, and a batch of samples can
//! be reused for several greedy sweeps (fitted Q iteration: `sweeps > 1`). Each batch is solved
//! by pivoted-QR least squares ([`super::linalg::LeastSquares`]) with the rows scaled by
//! `1 / |z_k|^2`; a rank-deficient batch (no excitation) is [`AdpError::RankDeficient`].
//!
//! ADHDP needs no stabilizing initial policy (`H_0 = 0`, `L_0` arbitrary) and converges
//! linearly like DT value iteration; Q policy iteration needs a stabilizing `L_0` and converges
//! quadratically like Hewer's method. A non-stabilizing policy shows up as an indefinite value
//! matrix `P = [I; L]' H [I; L]` ([`AdpError::NotPositiveDefinite`]).

use crate::lqr::MatrixInput;
use faer::{Mat, MatRef};

use super::linalg::{
    LeastSquares, add_quadratic_form, quad_features, quad_len, relative_change, solve_small,
    unpack_sym,
};
use super::{AdpError, Setting};
use crate::check::{check_matrix, check_vector, is_positive_definite};
use crate::ddp::error::first_invalid;
use crate::lqr::Operand;

/// How the Q function is updated from a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QUpdate {
    /// ADHDP: the greedy (value-iteration) update, repeated `sweeps` times on each batch.
    Greedy {
        /// Greedy updates per batch (1 = one policy update per batch, as in the seed).
        sweeps: usize,
    },
    /// Bradtke-Ydstie-Barto Q-function policy iteration (needs a stabilizing initial gain).
    PolicyIteration,
}

/// Options of [`QLearningLqr`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QLearningOptions {
    /// The update rule. Default `Greedy { sweeps: 1 }`.
    pub update: QUpdate,
    /// Samples per update; `None` = the number of unknowns `(n+m)(n+m+1)/2`. Default `None`.
    pub batch: Option<usize>,
    /// Samples in each least-squares fit: the last `window` samples (a sliding window, valid
    /// because the Q equations hold for samples from any policy); `None` = `batch`. A window
    /// longer than the batch improves the conditioning when the state moves slowly between
    /// samples. Default `None`.
    pub window: Option<usize>,
    /// Relative pivot threshold of the least-squares rank test. Default `1e-10`.
    pub rank_tol: f64,
}

impl Default for QLearningOptions {
    fn default() -> Self {
        Self {
            update: QUpdate::Greedy { sweeps: 1 },
            batch: None,
            window: None,
            rank_tol: 1e-10,
        }
    }
}

/// What one policy update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QRecord {
    /// Number of the update (1-based).
    pub iteration: usize,
    /// `|H_new - H_old|_F / |H_new|_F` over the whole batch.
    pub h_change: f64,
    /// Samples in the least-squares fit.
    pub rows: usize,
    /// Reciprocal condition estimate of the (scaled) regression matrix.
    pub rcond: f64,
    /// Residual norm of the last least-squares fit (scaled rows).
    pub fit_residual: f64,
}

/// Online Q-learning of the LQR kernel `H` from samples, without the system matrices.
///
/// ```
/// use costate::adp::qlearning::{QLearningLqr, QLearningOptions, QUpdate};
/// use costate::adp::plant::{DiscreteLinearPlant, ProbingNoise};
/// use faer::mat;
/// // x+ = 0.9 x + u, Q = R = 1; the learner only sees (x, u, x+).
/// let (a, b, q, r) = (mat![[0.9]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let opts = QLearningOptions { update: QUpdate::PolicyIteration, batch: Some(6), ..Default::default() };
/// let mut ql = QLearningLqr::new(q.as_ref(), r.as_ref(), mat![[0.0]].as_ref(), opts)?;
/// let mut plant = DiscreteLinearPlant::new(a.as_ref(), b.as_ref(), &[1.0])?;
/// let mut noise = ProbingNoise::new(1.0, 1);
/// for _ in 0..60 {
///     let x = plant.state().to_vec();
///     let u = [ql.gain()[(0, 0)] * x[0] + noise.sample()];
///     let xn = plant.step(&u)?.to_vec();
///     ql.observe(&x, &u, &xn)?;
/// }
/// // DARE of x+ = 0.9x + u: P = (0.81 + sqrt(0.81^2 + 4)) / 2 ... solve P = 1 + 0.81 P / (1 + P)
/// let p = ql.value_matrix()?[(0, 0)];
/// assert!((p - (1.0 + 0.81 * p / (1.0 + p))).abs() < 1e-10);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
#[derive(Debug, Clone)]
pub struct QLearningLqr {
    n: usize,
    m: usize,
    q: Mat<f64>,
    r: Mat<f64>,
    opts: QLearningOptions,
    batch: usize,
    window: usize,
    total: usize,
    h: Mat<f64>,
    h_new: Mat<f64>,
    gain: Mat<f64>,
    w: Vec<f64>,
    xs: Vec<f64>,
    us: Vec<f64>,
    xn: Vec<f64>,
    count: usize,
    ls: LeastSquares,
    rhs: Vec<f64>,
    scale: Vec<f64>,
    feat: Vec<f64>,
    feat2: Vec<f64>,
    z: Vec<f64>,
    updates: usize,
}

impl QLearningLqr {
    /// A learner for the cost weights `Q` (n x n) and `R` (m x m), starting from the policy
    /// `u = L0 x` and `H_0 = 0`.
    pub fn new(
        q: impl MatrixInput,
        r: impl MatrixInput,
        l0: impl MatrixInput,
        opts: QLearningOptions,
    ) -> Result<Self, AdpError> {
        let (q, r, l0) = (q.as_faer(), r.as_faer(), l0.as_faer());
        let n = q.nrows();
        let m = r.nrows();
        check_matrix(Operand::Q, q, n, n)?;
        check_matrix(Operand::R, r, m, m)?;
        check_matrix(Operand::InitialQGain, l0, m, n)?;
        let p = quad_len(n + m);
        let batch = opts.batch.unwrap_or(p);
        let window = opts.window.unwrap_or(batch);
        first_invalid(
            [
                (batch >= 1, Setting::Batch, "must be >= 1"),
                (window >= batch, Setting::Window, "must be >= batch"),
                (opts.rank_tol > 0.0, Setting::RankTol, "must be > 0"),
                (
                    !matches!(opts.update, QUpdate::Greedy { sweeps: 0 }),
                    Setting::Sweeps,
                    "must be >= 1",
                ),
            ],
            AdpError::invalid,
        )?;
        Ok(Self {
            n,
            m,
            q: q.to_owned(),
            r: r.to_owned(),
            opts,
            batch,
            window,
            total: 0,
            h: Mat::zeros(n + m, n + m),
            h_new: Mat::zeros(n + m, n + m),
            gain: l0.to_owned(),
            w: vec![0.0; p],
            xs: vec![0.0; window * n],
            us: vec![0.0; window * m],
            xn: vec![0.0; window * n],
            count: 0,
            ls: LeastSquares::new(window, p, opts.rank_tol),
            rhs: vec![0.0; window],
            scale: vec![0.0; window],
            feat: vec![0.0; p],
            feat2: vec![0.0; p],
            z: vec![0.0; n + m],
            updates: 0,
        })
    }

    /// The current policy gain `L` (`u = L x`, m x n).
    pub fn gain(&self) -> MatRef<'_, f64> {
        self.gain.as_ref()
    }

    /// The current Q-function kernel `H` ((n+m) x (n+m)).
    pub fn kernel(&self) -> MatRef<'_, f64> {
        self.h.as_ref()
    }

    /// Number of policy updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Samples per update.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// The value matrix of the current kernel and gain, `P = [I; L]' H [I; L]`
    /// (`= H_xx - H_xu H_uu^{-1} H_ux` when `L` is greedy for `H`).
    pub fn value_matrix(&self) -> Result<Mat<f64>, AdpError> {
        Ok(value_of(self.h.as_ref(), self.gain.as_ref(), self.n))
    }

    /// Records one sample `(x_k, u_k, x_{k+1})`; every `batch` samples (once `window` samples
    /// have been seen), updates `H` and the policy from the last `window` samples and returns
    /// what the update did.
    pub fn observe(
        &mut self,
        x: &[f64],
        u: &[f64],
        x_next: &[f64],
    ) -> Result<Option<QRecord>, AdpError> {
        let (n, m) = (self.n, self.m);
        check_vector(Operand::State, x, n)?;
        check_vector(Operand::Control, u, m)?;
        check_vector(Operand::NextState, x_next, n)?;
        let c = self.total % self.window;
        self.xs[c * n..(c + 1) * n].copy_from_slice(x);
        self.us[c * m..(c + 1) * m].copy_from_slice(u);
        self.xn[c * n..(c + 1) * n].copy_from_slice(x_next);
        self.total += 1;
        self.count += 1;
        if self.count < self.batch || self.total < self.window {
            return Ok(None);
        }
        self.count = 0;
        self.update().map(Some)
    }

    fn stage_cost(&self, s: usize) -> f64 {
        let (n, m) = (self.n, self.m);
        let x = &self.xs[s * n..(s + 1) * n];
        let u = &self.us[s * m..(s + 1) * m];
        add_quadratic_form(
            add_quadratic_form(0.0, self.q.as_ref(), x),
            self.r.as_ref(),
            u,
        )
    }

    /// `z = (x_{s+1}, L x_{s+1})` into `self.z`.
    fn next_z(&mut self, s: usize) {
        let (n, m) = (self.n, self.m);
        for i in 0..n {
            self.z[i] = self.xn[s * n + i];
        }
        for i in 0..m {
            self.z[n + i] = (0..n).map(|j| self.gain[(i, j)] * self.xn[s * n + j]).sum();
        }
    }

    fn update(&mut self) -> Result<QRecord, AdpError> {
        let (n, m) = (self.n, self.m);
        let rows = self.window;
        let h_old = self.h.clone();
        let mut rec = QRecord {
            iteration: self.updates + 1,
            h_change: 0.0,
            rows,
            rcond: 0.0,
            fit_residual: 0.0,
        };
        let sweeps = match self.opts.update {
            QUpdate::Greedy { sweeps } => sweeps,
            QUpdate::PolicyIteration => 1,
        };
        let greedy = matches!(self.opts.update, QUpdate::Greedy { .. });
        // regression rows (the greedy rows do not depend on the policy: factor once)
        for s in 0..rows {
            for i in 0..n {
                self.z[i] = self.xs[s * n + i];
            }
            for i in 0..m {
                self.z[n + i] = self.us[s * m + i];
            }
            let nz: f64 = self.z.iter().map(|v| v * v).sum();
            self.scale[s] = if nz > 0.0 { 1.0 / nz } else { 1.0 };
            quad_features(&self.z, &mut self.feat);
            if !greedy {
                self.next_z(s);
                quad_features(&self.z, &mut self.feat2);
                for (f, g) in self.feat.iter_mut().zip(&self.feat2) {
                    *f -= g;
                }
            }
            for f in self.feat.iter_mut() {
                *f *= self.scale[s];
            }
            self.ls.set_row(s, &self.feat);
        }
        let info = self.ls.factor(rows)?;
        rec.rcond = info.rcond;
        for _ in 0..sweeps {
            for s in 0..rows {
                let mut t = self.stage_cost(s);
                if greedy {
                    self.next_z(s);
                    t += add_quadratic_form(0.0, self.h.as_ref(), &self.z);
                }
                self.rhs[s] = t * self.scale[s];
            }
            rec.fit_residual = self.ls.solve(&self.rhs, &mut self.w)?;
            unpack_sym(&self.w, &mut self.h_new);
            if !greedy {
                let p = value_of(self.h_new.as_ref(), self.gain.as_ref(), n);
                if !is_positive_definite(p.as_ref()) {
                    return Err(AdpError::NotPositiveDefinite {
                        what: Operand::PolicyValue,
                    });
                }
            }
            self.gain = greedy_gain(self.h_new.as_ref(), n, m)?;
            std::mem::swap(&mut self.h, &mut self.h_new);
        }
        rec.h_change = relative_change(self.h.as_ref(), h_old.as_ref());
        self.updates += 1;
        Ok(rec)
    }
}

/// `L = -H_uu^{-1} H_ux` for the kernel `H` of `n` states.
pub(crate) fn greedy_gain(h: MatRef<'_, f64>, n: usize, m: usize) -> Result<Mat<f64>, AdpError> {
    let huu = h.submatrix(n, n, m, m);
    if !is_positive_definite(huu) {
        return Err(AdpError::NotPositiveDefinite { what: Operand::Huu });
    }
    let hux = h.submatrix(n, 0, m, n);
    let neg = -hux.to_owned();
    solve_small(huu, neg.as_ref(), Operand::Huu)
}

/// `[I; L]' H [I; L]`.
pub(crate) fn value_of(h: MatRef<'_, f64>, l: MatRef<'_, f64>, n: usize) -> Mat<f64> {
    let m = l.nrows();
    let t = Mat::from_fn(n + m, n, |i, j| {
        if i < n {
            if i == j { 1.0 } else { 0.0 }
        } else {
            l[(i - n, j)]
        }
    });
    let p = t.transpose() * h * &t;
    Mat::from_fn(n, n, |i, j| 0.5 * (p[(i, j)] + p[(j, i)]))
}
