//! The discrete-time H-infinity zero-sum game: the game algebraic Riccati equation (GARE)
//! solved with the model, and its model-free Q-learning (Al-Tamimi, Lewis & Abu-Khalaf 2007,
//! seed 002).
//!
//! For `x+ = A x + B u + E w`, the game value `V(x) = x'Px` of
//! `sum (x'Qx + u'Ru - gamma^2 w'w)` (u minimises, the disturbance w maximises) solves, with
//! `Bt = [B E]` and `Rt = diag(R, -gamma^2 I)`,
//!
//! ```text
//! GARE:   P = A'PA + Q - A'P Bt (Rt + Bt'P Bt)^{-1} Bt'P A
//! gains:  [L; K] = -(Rt + Bt'P Bt)^{-1} Bt'P A,    u = L x (control),  w = K x (worst disturbance)
//! saddle: R + B'PB > 0 and gamma^2 I - E'PE > 0,   A + BL + EK stable
//! ```
//!
//! When these hold, the state feedback `u = L x` keeps the L2 gain from `w` to
//! `z = (Q^{1/2} x, R^{1/2} u)` below `gamma`.
//!
//! The Q function of the game is `Q(x, u, w) = z'Hz`, `z = (x, u, w)`, with
//! `H = [[A'PA + Q, A'PB, A'PE], [B'PA, B'PB + R, B'PE], [E'PA, E'PB, E'PE - gamma^2 I]]`, and
//! [`HinfQLearning`] learns it from `(x_k, u_k, w_k, x_{k+1})` with the greedy update
//! `h_{i+1}' zbar(x_k, u_k, w_k) = x_k'Qx_k + u_k'Ru_k - gamma^2 w_k'w_k + h_i' zbar(x_{k+1}, L_i x_{k+1}, K_i x_{k+1})`
//! from `H_0 = 0, L_0 = 0, K_0 = 0` (Al-Tamimi et al., Theorem 1), with probing noise on `u`
//! and `w`. The gains come from `H` alone:
//! `[[H_uu, H_uw], [H_wu, H_ww]] [L; K] = -[H_ux; H_wx]` (the seed's formulas (37)-(38)).

use crate::lqr::MatrixInput;
use faer::{Mat, MatRef};

use super::linalg::{
    LeastSquares, add_quadratic_form, fro, fro_diff, quad_features, quad_len, relative_change,
    solve_small, spectral_radius, unpack_sym,
};
use super::qlearning::value_of;
use super::{AdpError, GameFailure, Setting, Status};
use crate::check::{check_matrix, check_vector, is_positive_definite, not_gt};
use crate::ddp::error::first_invalid;
use crate::lqr::Operand;
use crate::lqr::lyapunov::{self, Method};

/// Options of [`gare`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GareOptions {
    /// Maximum value-iteration steps before Newton refinement. Default 10 000.
    pub max_value_iterations: usize,
    /// Value iteration hands over to Newton when `|P_{i+1} - P_i|_F <= switch |P_{i+1}|_F`.
    /// Default `1e-6`.
    pub switch: f64,
    /// Maximum Newton steps. Default 20.
    pub max_newton: usize,
    /// Target relative residual `|F(P) - P|_F / |P|_F`. Default `1e-13`.
    pub tolerance: f64,
    /// `|P|_F` above this is reported as [`AdpError::GameNotSolvable`]. Default `1e12`.
    pub divergence_bound: f64,
}

impl Default for GareOptions {
    fn default() -> Self {
        Self {
            max_value_iterations: 10_000,
            switch: 1e-6,
            max_newton: 20,
            tolerance: 1e-13,
            divergence_bound: 1e12,
        }
    }
}

/// The saddle-point solution of the game.
#[derive(Debug, Clone)]
pub struct GameSolution {
    /// The game value matrix `P`.
    pub p: Mat<f64>,
    /// Control gain `L` (`u = L x`, m x n).
    pub l: Mat<f64>,
    /// Worst-case disturbance gain `K` (`w = K x`, q x n).
    pub k: Mat<f64>,
    /// Relative residual `|F(P) - P|_F / |P|_F` of the GARE.
    pub residual: f64,
    /// Value-iteration steps executed.
    pub value_iterations: usize,
    /// Newton steps executed.
    pub newton_steps: usize,
    /// Converged or stopped at an iteration limit.
    pub status: Status,
}

struct Game<'a> {
    a: MatRef<'a, f64>,
    bt: Mat<f64>,
    q: MatRef<'a, f64>,
    rt: Mat<f64>,
    gamma: f64,
}

impl Game<'_> {
    /// Stationary gains `G = [L; K] = -(Rt + Bt'P Bt)^{-1} Bt'P A`.
    fn gains(&self, p: MatRef<'_, f64>) -> Result<Mat<f64>, AdpError> {
        let btp = self.bt.transpose() * p;
        let s = &self.rt + &btp * &self.bt;
        let rhs = -(&btp * self.a);
        solve_small(s.as_ref(), rhs.as_ref(), Operand::GameControlHessian).map_err(|_| {
            AdpError::GameNotSolvable {
                what: GameFailure::SingularHessian,
                gamma: self.gamma,
            }
        })
    }

    /// `F(P) = (A + Bt G)'P(A + Bt G) + Q + G'Rt G` with the stationary `G` of `P`.
    fn map(&self, p: MatRef<'_, f64>) -> Result<Mat<f64>, AdpError> {
        let g = self.gains(p)?;
        let ac = self.a + &self.bt * &g;
        let f = ac.transpose() * p * &ac + self.q + g.transpose() * &self.rt * &g;
        let n = f.nrows();
        Ok(Mat::from_fn(n, n, |i, j| 0.5 * (f[(i, j)] + f[(j, i)])))
    }

    fn residual(&self, p: MatRef<'_, f64>) -> Result<f64, AdpError> {
        let f = self.map(p)?;
        Ok(fro_diff(f.as_ref(), p) / fro(p).max(f64::MIN_POSITIVE))
    }
}

/// Solves the DT game algebraic Riccati equation (see the module docs): value iteration from
/// `P_0 = 0` (Basar & Bernhard; the seed's "ADP greedy iteration", no stabilizing start needed)
/// until the relative change is below `opts.switch`, then Newton steps (one Stein solve each,
/// with the closed loop `A + BL + EK`) to the residual tolerance. Checks the saddle-point
/// conditions and closed-loop stability; a `gamma` below the achievable attenuation gives
/// [`AdpError::GameNotSolvable`].
///
/// ```
/// use costate::adp::hinf::{gare, GareOptions};
/// use faer::mat;
/// // x+ = 0.5x + u + w, Q = R = 1, gamma = 2: scalar GARE
/// let s = gare(mat![[0.5]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(),
///              mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), 2.0, &GareOptions::default())?;
/// let p = s.p[(0, 0)];
/// // P = 1 + 0.25 P - 0.25 P^2 (1/(1+P) ... ) : check the fixed point of the game map
/// let inv = 1.0 / (1.0 / p + 1.0 - 0.25); // (P^{-1} + B R^{-1} B' - E E'/gamma^2)^{-1}
/// assert!((p - (1.0 + 0.25 * inv)).abs() < 1e-12);
/// assert!(4.0 - p > 0.0 && s.residual < 1e-13);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
pub fn gare(
    a: impl MatrixInput,
    b: impl MatrixInput,
    e: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    gamma: f64,
    opts: &GareOptions,
) -> Result<GameSolution, AdpError> {
    let (a, b, e, q, r) = (
        a.as_faer(),
        b.as_faer(),
        e.as_faer(),
        q.as_faer(),
        r.as_faer(),
    );
    let n = a.nrows();
    let m = b.ncols();
    let mw = e.ncols();
    check_matrix(Operand::A, a, n, n)?;
    check_matrix(Operand::B, b, n, m)?;
    check_matrix(Operand::E, e, n, mw)?;
    check_matrix(Operand::Q, q, n, n)?;
    check_matrix(Operand::R, r, m, m)?;
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(AdpError::invalid(Setting::Gamma, "must be finite and > 0"));
    }
    let bt = Mat::from_fn(
        n,
        m + mw,
        |i, j| if j < m { b[(i, j)] } else { e[(i, j - m)] },
    );
    let rt = Mat::from_fn(m + mw, m + mw, |i, j| {
        if i < m && j < m {
            r[(i, j)]
        } else if i == j {
            -gamma * gamma
        } else {
            0.0
        }
    });
    let game = Game {
        a,
        bt,
        q,
        rt,
        gamma,
    };
    let mut p = Mat::<f64>::zeros(n, n);
    let mut value_iterations = 0;
    for i in 1..=opts.max_value_iterations {
        let p_new = game.map(p.as_ref())?;
        let norm = fro(p_new.as_ref());
        if !norm.is_finite() || norm > opts.divergence_bound {
            return Err(AdpError::GameNotSolvable {
                what: GameFailure::Diverged,
                gamma,
            });
        }
        let change = fro_diff(p_new.as_ref(), p.as_ref()) / norm.max(f64::MIN_POSITIVE);
        p = p_new;
        value_iterations = i;
        if change <= opts.switch {
            break;
        }
    }
    let mut residual = game.residual(p.as_ref())?;
    let mut newton_steps = 0;
    while residual > opts.tolerance && newton_steps < opts.max_newton {
        let g = game.gains(p.as_ref())?;
        let ac = a + &game.bt * &g;
        let w = q + g.transpose() * &game.rt * &g;
        let p_next = lyapunov::discrete(ac.as_ref(), w.as_ref(), Method::Auto)?.x;
        newton_steps += 1;
        let res_next = game.residual(p_next.as_ref())?;
        if not_gt(residual, res_next) {
            break;
        }
        p.copy_from(&p_next);
        residual = res_next;
    }
    let g = game.gains(p.as_ref())?;
    let l = Mat::from_fn(m, n, |i, j| g[(i, j)]);
    let k = Mat::from_fn(mw, n, |i, j| g[(m + i, j)]);
    // saddle-point conditions and stability
    let ruu = r + b.transpose() * &p * b;
    if !is_positive_definite(ruu.as_ref()) {
        return Err(AdpError::GameNotSolvable {
            what: GameFailure::ControlIndefinite,
            gamma,
        });
    }
    let epe = e.transpose() * &p * e;
    let gap = Mat::from_fn(mw, mw, |i, j| {
        (if i == j { gamma * gamma } else { 0.0 }) - epe[(i, j)]
    });
    if !is_positive_definite(gap.as_ref()) {
        return Err(AdpError::GameNotSolvable {
            what: GameFailure::DisturbanceIndefinite,
            gamma,
        });
    }
    let rho = spectral_radius((a + &game.bt * &g).as_ref())?;
    if rho >= 1.0 || !is_positive_definite(p.as_ref()) {
        return Err(AdpError::GameNotSolvable {
            what: GameFailure::Unstable,
            gamma,
        });
    }
    let status = if residual <= opts.tolerance {
        Status::Converged
    } else {
        Status::IterationLimit
    };
    Ok(GameSolution {
        p,
        l,
        k,
        residual,
        value_iterations,
        newton_steps,
        status,
    })
}

/// Options of [`HinfQLearning`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfQOptions {
    /// Samples per update; `None` = the number of unknowns. Default `None`.
    pub batch: Option<usize>,
    /// Greedy updates per batch (the samples are valid for any policy, so a batch can be
    /// reused). Default 1.
    pub sweeps: usize,
    /// Relative pivot threshold of the least-squares rank test. Default `1e-10`.
    pub rank_tol: f64,
}

impl Default for HinfQOptions {
    fn default() -> Self {
        Self {
            batch: None,
            sweeps: 1,
            rank_tol: 1e-10,
        }
    }
}

/// What one update of [`HinfQLearning`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfQRecord {
    /// Number of the update (1-based).
    pub iteration: usize,
    /// `|H_new - H_old|_F / |H_new|_F` over the batch.
    pub h_change: f64,
    /// Reciprocal condition estimate of the (scaled) regression matrix.
    pub rcond: f64,
}

/// Model-free Q-learning of the zero-sum game (see the module docs).
///
/// ```
/// use costate::adp::hinf::{gare, GareOptions, HinfQLearning, HinfQOptions};
/// use costate::adp::plant::{DiscreteLinearPlant, ProbingNoise};
/// use faer::mat;
/// let (a, b, e) = (mat![[0.5]], mat![[1.0]], mat![[1.0]]);
/// let (q, r) = (mat![[1.0]], mat![[1.0]]);
/// let opts = HinfQOptions { batch: Some(12), sweeps: 50, ..Default::default() };
/// let mut ql = HinfQLearning::new(q.as_ref(), r.as_ref(), 1, 2.0, opts)?;
/// let bw = faer::Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 } else { 1.0 });
/// let mut plant = DiscreteLinearPlant::new(a.as_ref(), bw.as_ref(), &[1.0])?;
/// let (mut nu, mut nw) = (ProbingNoise::new(1.0, 3), ProbingNoise::new(1.0, 4));
/// for _ in 0..120 {
///     let x = plant.state().to_vec();
///     let u = ql.control_gain()[(0, 0)] * x[0] + nu.sample();
///     let w = ql.disturbance_gain()[(0, 0)] * x[0] + nw.sample();
///     let xn = plant.step(&[u, w])?.to_vec();
///     ql.observe(&x, &[u], &[w], &xn)?;
/// }
/// let exact = gare(a.as_ref(), b.as_ref(), e.as_ref(), q.as_ref(), r.as_ref(), 2.0, &GareOptions::default())?;
/// assert!((ql.value_matrix()[(0, 0)] - exact.p[(0, 0)]).abs() < 1e-9);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
#[derive(Debug, Clone)]
pub struct HinfQLearning {
    n: usize,
    m: usize,
    mw: usize,
    q: Mat<f64>,
    r: Mat<f64>,
    gamma: f64,
    opts: HinfQOptions,
    batch: usize,
    h: Mat<f64>,
    h_new: Mat<f64>,
    l: Mat<f64>,
    k: Mat<f64>,
    w: Vec<f64>,
    zs: Vec<f64>,
    xn: Vec<f64>,
    count: usize,
    ls: LeastSquares,
    rhs: Vec<f64>,
    scale: Vec<f64>,
    feat: Vec<f64>,
    z: Vec<f64>,
    updates: usize,
}

impl HinfQLearning {
    /// A learner for the weights `Q` (n x n), `R` (m x m), `mw` disturbance inputs and the
    /// attenuation level `gamma`, from `H_0 = 0`, `L_0 = 0`, `K_0 = 0`.
    pub fn new(
        q: impl MatrixInput,
        r: impl MatrixInput,
        mw: usize,
        gamma: f64,
        opts: HinfQOptions,
    ) -> Result<Self, AdpError> {
        let (q, r) = (q.as_faer(), r.as_faer());
        let n = q.nrows();
        let m = r.nrows();
        check_matrix(Operand::Q, q, n, n)?;
        check_matrix(Operand::R, r, m, m)?;
        let qd = n + m + mw;
        let p = quad_len(qd);
        let batch = opts.batch.unwrap_or(p);
        first_invalid(
            [
                (batch >= 1, Setting::Batch, "must be >= 1"),
                (opts.sweeps >= 1, Setting::Sweeps, "must be >= 1"),
                (opts.rank_tol > 0.0, Setting::RankTol, "must be > 0"),
                (gamma > 0.0, Setting::Gamma, "must be > 0"),
            ],
            AdpError::invalid,
        )?;
        Ok(Self {
            n,
            m,
            mw,
            q: q.to_owned(),
            r: r.to_owned(),
            gamma,
            opts,
            batch,
            h: Mat::zeros(qd, qd),
            h_new: Mat::zeros(qd, qd),
            l: Mat::zeros(m, n),
            k: Mat::zeros(mw, n),
            w: vec![0.0; p],
            zs: vec![0.0; batch * qd],
            xn: vec![0.0; batch * n],
            count: 0,
            ls: LeastSquares::new(batch, p, opts.rank_tol),
            rhs: vec![0.0; batch],
            scale: vec![0.0; batch],
            feat: vec![0.0; p],
            z: vec![0.0; qd],
            updates: 0,
        })
    }

    /// The control gain `L` (`u = L x`).
    pub fn control_gain(&self) -> MatRef<'_, f64> {
        self.l.as_ref()
    }

    /// The disturbance gain `K` (`w = K x`).
    pub fn disturbance_gain(&self) -> MatRef<'_, f64> {
        self.k.as_ref()
    }

    /// The kernel `H`.
    pub fn kernel(&self) -> MatRef<'_, f64> {
        self.h.as_ref()
    }

    /// Number of updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// `P = [I; L; K]' H [I; L; K]`.
    pub fn value_matrix(&self) -> Mat<f64> {
        let (n, m, mw) = (self.n, self.m, self.mw);
        let g = Mat::from_fn(m + mw, n, |i, j| {
            if i < m {
                self.l[(i, j)]
            } else {
                self.k[(i - m, j)]
            }
        });
        value_of(self.h.as_ref(), g.as_ref(), n)
    }

    /// Records `(x_k, u_k, w_k, x_{k+1})`; when the batch is full, updates `H` and both gains.
    pub fn observe(
        &mut self,
        x: &[f64],
        u: &[f64],
        w: &[f64],
        x_next: &[f64],
    ) -> Result<Option<HinfQRecord>, AdpError> {
        let (n, m, mw) = (self.n, self.m, self.mw);
        check_vector(Operand::State, x, n)?;
        check_vector(Operand::Control, u, m)?;
        check_vector(Operand::Disturbance, w, mw)?;
        check_vector(Operand::NextState, x_next, n)?;
        let qd = n + m + mw;
        let c = self.count;
        let z = &mut self.zs[c * qd..(c + 1) * qd];
        z[..n].copy_from_slice(x);
        z[n..n + m].copy_from_slice(u);
        z[n + m..].copy_from_slice(w);
        self.xn[c * n..(c + 1) * n].copy_from_slice(x_next);
        self.count += 1;
        if self.count < self.batch {
            return Ok(None);
        }
        self.count = 0;
        self.update().map(Some)
    }

    fn update(&mut self) -> Result<HinfQRecord, AdpError> {
        let (n, m, mw) = (self.n, self.m, self.mw);
        let qd = n + m + mw;
        let rows = self.batch;
        let h_old = self.h.clone();
        for s in 0..rows {
            let z = &self.zs[s * qd..(s + 1) * qd];
            let nz: f64 = z.iter().map(|v| v * v).sum();
            self.scale[s] = if nz > 0.0 { 1.0 / nz } else { 1.0 };
            quad_features(z, &mut self.feat);
            for f in self.feat.iter_mut() {
                *f *= self.scale[s];
            }
            self.ls.set_row(s, &self.feat);
        }
        let info = self.ls.factor(rows)?;
        let g2 = self.gamma * self.gamma;
        for _ in 0..self.opts.sweeps {
            for s in 0..rows {
                let z = &self.zs[s * qd..(s + 1) * qd];
                let (x, u, w) = (&z[..n], &z[n..n + m], &z[n + m..]);
                let mut t = add_quadratic_form(
                    add_quadratic_form(0.0, self.q.as_ref(), x),
                    self.r.as_ref(),
                    u,
                );
                t -= g2 * w.iter().map(|v| v * v).sum::<f64>();
                let xn = &self.xn[s * n..(s + 1) * n];
                self.z[..n].copy_from_slice(xn);
                for i in 0..m {
                    self.z[n + i] = (0..n).map(|j| self.l[(i, j)] * xn[j]).sum();
                }
                for i in 0..mw {
                    self.z[n + m + i] = (0..n).map(|j| self.k[(i, j)] * xn[j]).sum();
                }
                let t = add_quadratic_form(t, self.h.as_ref(), &self.z);
                self.rhs[s] = t * self.scale[s];
            }
            self.ls.solve(&self.rhs, &mut self.w)?;
            unpack_sym(&self.w, &mut self.h_new);
            self.gains_from_kernel()?;
            std::mem::swap(&mut self.h, &mut self.h_new);
        }
        self.updates += 1;
        Ok(HinfQRecord {
            iteration: self.updates,
            h_change: relative_change(self.h.as_ref(), h_old.as_ref()),
            rcond: info.rcond,
        })
    }

    /// `[[H_uu, H_uw], [H_wu, H_ww]] [L; K] = -[H_ux; H_wx]` from `h_new`.
    fn gains_from_kernel(&mut self) -> Result<(), AdpError> {
        let (n, m, mw) = (self.n, self.m, self.mw);
        let h = self.h_new.as_ref();
        if !is_positive_definite(h.submatrix(n, n, m, m)) {
            return Err(AdpError::NotPositiveDefinite { what: Operand::Huu });
        }
        let negww = -h.submatrix(n + m, n + m, mw, mw).to_owned();
        if !is_positive_definite(negww.as_ref()) {
            return Err(AdpError::GameNotSolvable {
                what: GameFailure::LearnedDisturbanceIndefinite,
                gamma: self.gamma,
            });
        }
        let s = h.submatrix(n, n, m + mw, m + mw);
        let rhs = -h.submatrix(n, 0, m + mw, n).to_owned();
        let g = solve_small(s, rhs.as_ref(), Operand::GameHessian)?;
        self.l = Mat::from_fn(m, n, |i, j| g[(i, j)]);
        self.k = Mat::from_fn(mw, n, |i, j| g[(m + i, j)]);
        Ok(())
    }
}
