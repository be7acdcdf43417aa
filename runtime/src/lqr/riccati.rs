//! Infinite-horizon LQR: the discrete (DARE) and continuous (CARE) algebraic Riccati equations
//! and their gains, on faer.
//!
//! ```text
//! DARE:  P = A'PA - A'PB (R + B'PB)^{-1} B'PA + Q,     K = -(R + B'PB)^{-1} B'PA   (u = K x)
//! CARE:  0 = A'P + PA - P B R^{-1} B' P + Q,           K = -R^{-1} B'P             (u = K x)
//! ```
//!
//! Both return the stabilizing solution `P` (the closed loop `A + BK` has all eigenvalues inside
//! the unit circle / in the open left half plane), the gain, the number of iterations and the
//! **relative residual**, defined as SciPy's peer script does it:
//! `|A'PA - P - A'PB(R+B'PB)^{-1}B'PA + Q|_F / (|A'PA|_F + |P|_F + |A'PB(R+B'PB)^{-1}B'PA|_F + |Q|_F)`
//! for the DARE and `|A'P + PA - PBR^{-1}B'P + Q|_F / (2|A'P|_F + |PBR^{-1}B'P|_F + |Q|_F)` for
//! the CARE.
//!
//! # Method, and why
//!
//! SciPy and SLICOT solve these equations by an ordered (generalised) real Schur decomposition
//! of the Hamiltonian / symplectic pencil. faer has no real Schur form and no eigenvalue
//! reordering, and a hand-written ordered QZ would be a large, delicate piece of code. Instead:
//!
//! 1. **Structure-preserving doubling (SDA)** (Chu, Fan, Lin & Wang 2004 for the DARE; Chu, Fan &
//!    Lin 2005 for the CARE). With `G = B R^{-1} B'`, start from `E_0 = A, G_0 = G, H_0 = Q` for
//!    the DARE, and iterate
//!
//!    ```text
//!    W_k     = I + G_k H_k
//!    E_{k+1} = E_k W_k^{-1} E_k
//!    G_{k+1} = G_k + E_k W_k^{-1} G_k E_k'
//!    H_{k+1} = H_k + E_k' H_k W_k^{-1} E_k
//!    ```
//!
//!    `H_k` converges **quadratically** to the stabilizing `P` (the error is `O(ρ^{2^k})` with
//!    `ρ` the spectral radius of the optimal closed loop), `E_k -> 0` certifies that the limit is
//!    stabilizing, and every step is one LU factorisation and a few GEMMs — exactly what faer is
//!    fast at. It needs no initial stabilizing gain (unlike Newton/Kleinman) and preserves the
//!    symplectic structure, so it does not drift off the solution manifold as the matrix sign
//!    function can. For the CARE, the Hamiltonian is first mapped by the Cayley transform
//!    `(H + γI)(H - γI)^{-1}` (γ > 0), which maps the open left half plane into the unit disc:
//!    with `A_γ = A - γI` and `W_γ = A_γ' + Q A_γ^{-1} G`,
//!    `E_0 = I + 2γ W_γ^{-T}`, `G_0 = 2γ A_γ^{-1} G W_γ^{-1}`, `H_0 = 2γ W_γ^{-1} Q A_γ^{-1}`,
//!    then the same iteration. The Cayley transform maps an eigenvalue λ of the optimal closed
//!    loop to `(λ - γ)/(λ + γ)`, so γ should balance the fastest and the slowest pole: it is
//!    the geometric mean of the moduli of the Hamiltonian's eigenvalues (±λ),
//!    `γ = |det Ham|^{1/(2n)}` with `det Ham = (-1)^n det A det(A' + Q A^{-1} G)
//!    = (-1)^n (det A)² det(I_m + Z'QZ)`, `Z = A^{-1} B L_R^{-T}` (one LU and an m x m
//!    Cholesky), or, when `A` is singular, the RMS scale `|Ham|_F / sqrt(2n)` (an upper
//!    bound of the geometric mean, the previous choice: on the peer's random systems 7 / 10 / 12
//!    doubling steps at n = 16 / 64 / 256 against 6 / 7 / 8 with the geometric mean). γ is
//!    moved if `A_γ` or `W_γ` is ill-conditioned.
//!
//!    **Stopping.** `G_k` and `H_k` stay symmetric positive semidefinite, so
//!    `H_k W_k^{-1} = H_k (I + G_k H_k)^{-1} <= H_k` and the next increment
//!    `E_k' H_k W_k^{-1} E_k` of `H` is at most `|E_k|_F² |H_k|_F` in norm: the iteration
//!    stops as soon as `|E_k|_F² <=` [`RiccatiOptions::tolerance`] (or the change of `H` is
//!    below it, or stalls at the rounding floor), without a confirming step.
//! 2. **One Newton step** (Hewer 1971 for the DARE, Kleinman 1968 for the CARE) when the
//!    residual after doubling is above [`RiccatiOptions::refine_above`]: with `K` the gain of
//!    the current `P` and `A_c = A + BK`, solve the Stein equation `Δ - A_c'ΔA_c = Res(P)`
//!    (resp. the Lyapunov equation `A_c'Δ + ΔA_c = -Res(P)`) and take `P + Δ` if it lowers the
//!    residual. The Stein / Lyapunov equation is solved by Smith's doubling
//!    (`X += M'XM, M = M²`), after a Cayley transform in the continuous case (with the shift
//!    `|det A_c|^{1/n}`, the same geometric mean, so the CARE reuses its own shift). Smith
//!    stops when the bound `|M|_F² |X|_F` of the next increment is below `1e-17 |P|_F`: `Δ` is
//!    a correction, it needs only that absolute accuracy. Newton's method is self-correcting,
//!    so this removes the rounding error that doubling accumulates.
//!
//! When doubling fails (no convergence, overflow, `E_k` not going to zero) the solver finds out
//! why with nalgebra's Schur decomposition of `A` and PBH rank tests, and returns
//! [`LqrError::NotStabilizable`] (an eigenvalue outside the stability region that `B` cannot
//! move) or [`LqrError::NotDetectable`] (an eigenvalue in the closed unstable region that `Q`
//! does not see). The solvers therefore require what SDA's convergence theory requires:
//! `(A, B)` stabilizable and `(A, Q)` detectable. Note a difference from SciPy: with an
//! unobservable mode strictly *outside* the stability region (e.g. `x+ = 2x + u`, `Q = 0`) a
//! positive *semi*definite stabilizing solution still exists and SciPy's Schur method returns
//! it (P = 3 there); doubling started at `H_0 = Q` stays at the non-stabilizing `P = 0`, so
//! this solver reports `NotDetectable` instead (pinned by a test). On the stability boundary no
//! stabilizing solution exists at all.
//!
//! # Cost at small n
//!
//! At n <= 16 a doubling step is a handful of 16 x 16 kernels, and per-call overheads, not
//! flops, decided the time (profiled on the peer's n = 16 system). Three things were changed
//! for that, with no change of the public API: Frobenius norms are plain sums of squares
//! (faer's `norm_l2` rescales against overflow and took a third of the time; the robust
//! version remains the fallback on overflow or underflow), the LU factorisations up to
//! n = 16 are an unblocked column-slice LU in faer's layout (faer's recursive LU: 1.0 µs at
//! n = 16; faer's GEMM, 0.23 µs at n = 16, beat plain loops 4x and stays), and the stopping
//! rules and shifts above save one doubling step for the DARE and two to five for the CARE
//! (8 / 11 / 13 -> 6 / 7 / 8 steps at n = 16 / 64 / 256), and three to five Smith steps. A fixed-size `nalgebra::SMatrix` path was not needed: `SMatrix` GEMM is 2x
//! slower than faer's at n = 16, and at n = 4 the solvers already take 3-6 µs.
//!
//! The CARE's Newton step works in the solver's workspace: one transposed solve gives
//! `V = U^{-T}` (`U = A_c - γI`), from which the Smith matrix is `M' = I + 2γV` and the start
//! `X_0 = 2γ V Res V'` (two GEMMs instead of three n x n solves and transposed copies);
//! `chol(R)` from forming `G` serves both residual evaluations, and `P + Δ`, its gain and the
//! residual matrix live in preallocated buffers (no clones). That took the refinement from
//! about 14.5 to 11.5 µs at n = 16 (CARE 60 -> 57 µs in one interleaved run), Smith itself
//! being about 5 µs of it. A packed-slice variant of the small LU was tried and was not
//! faster (its inner loops are baseline-x86-64 SSE2 code either way).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::linalg::lu::partial_pivoting as plu;
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve;
use faer::perm::PermRef;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par};

use super::LqrError;
use super::finite_dense::{all_finite, check_finite, check_shape, symmetrize};

const PAR: Par = Par::Seq;

/// Up to this order [`Lu`] uses its own unblocked factorisation instead of faer's (measured
/// faster at n = 4 and 16; larger orders keep faer's blocked LU).
const SMALL_LU: usize = 16;

/// Options of the Riccati solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiccatiOptions {
    /// Maximum number of doubling steps (each squares the convergence factor). Default 64.
    pub max_iterations: usize,
    /// Doubling stops when `|H_{k+1} - H_k|_F <= tolerance |H_{k+1}|_F`. Default `1e-14`.
    pub tolerance: f64,
    /// A Newton (Hewer / Kleinman) refinement step is taken when the relative residual after
    /// doubling is above this value. `0.0` always refines, `f64::INFINITY` never. Default `1e-14`.
    pub refine_above: f64,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        Self {
            max_iterations: 64,
            tolerance: 1e-14,
            refine_above: 1e-14,
        }
    }
}

/// The solution of a DARE or CARE.
#[derive(Debug, Clone)]
pub struct RiccatiSolution {
    /// The stabilizing solution `P` (n x n, symmetric).
    pub p: Mat<f64>,
    /// The optimal gain `K` (m x n), `u = K x`.
    pub k: Mat<f64>,
    /// The relative residual of `P` (see the module docs for the definition).
    pub residual: f64,
    /// Doubling steps executed.
    pub iterations: usize,
    /// Newton refinement steps kept (0 or 1).
    pub newton_steps: usize,
}

/// Solves the DARE `P = A'PA - A'PB(R + B'PB)^{-1}B'PA + Q` with default options.
///
/// ```
/// use costate::lqr::riccati::dare;
/// use faer::mat;
/// // x+ = x + u, Q = R = 1: P is the golden ratio, K = -P / (1 + P).
/// let s = dare(mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref())?;
/// let phi = (1.0 + 5f64.sqrt()) / 2.0;
/// assert!((s.p[(0, 0)] - phi).abs() < 1e-14);
/// assert!((s.k[(0, 0)] + phi / (1.0 + phi)).abs() < 1e-14);
/// assert!(s.residual < 1e-15);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn dare(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<RiccatiSolution, LqrError> {
    RiccatiSolver::new(a.nrows(), b.ncols()).dare(a, b, q, r, &RiccatiOptions::default())
}

/// The discrete LQR gain: the same as [`dare`] (named after MATLAB's and python-control's
/// `dlqr`); the gain is `solution.k = -(R + B'PB)^{-1}B'PA`.
///
/// ```
/// use costate::lqr::riccati::dlqr;
/// use faer::mat;
/// let s = dlqr(mat![[1.0, 1.0], [0.0, 1.0]].as_ref(), mat![[0.5], [1.0]].as_ref(),
///              mat![[1.0, 0.0], [0.0, 0.0]].as_ref(), mat![[1.0]].as_ref())?;
/// // closed loop A + BK is stable (Jury: |det| < 1, |trace| < 1 + det)
/// let (k0, k1) = (s.k[(0, 0)], s.k[(0, 1)]);
/// let (tr, det) = (2.0 + 0.5 * k0 + k1, 1.0 + k1 - 0.5 * k0);
/// assert!(det.abs() < 1.0 && tr.abs() < 1.0 + det);
/// assert!(s.residual < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn dlqr(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<RiccatiSolution, LqrError> {
    dare(a, b, q, r)
}

/// Solves the CARE `0 = A'P + PA - PBR^{-1}B'P + Q` with default options.
///
/// ```
/// use costate::lqr::riccati::care;
/// use faer::mat;
/// // xdot = u, Q = R = 1: P = 1, K = -1.
/// let s = care(mat![[0.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref())?;
/// assert!((s.p[(0, 0)] - 1.0).abs() < 1e-14 && (s.k[(0, 0)] + 1.0).abs() < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn care(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<RiccatiSolution, LqrError> {
    RiccatiSolver::new(a.nrows(), b.ncols()).care(a, b, q, r, &RiccatiOptions::default())
}

/// The continuous LQR gain: the same as [`care`] (named after MATLAB's and python-control's
/// `lqr`); the gain is `solution.k = -R^{-1}B'P`.
///
/// ```
/// use costate::lqr::riccati::lqr;
/// use faer::mat;
/// // double integrator, Q = I, R = 1: K = -[1, sqrt(3)].
/// let s = lqr(mat![[0.0, 1.0], [0.0, 0.0]].as_ref(), mat![[0.0], [1.0]].as_ref(),
///             mat![[1.0, 0.0], [0.0, 1.0]].as_ref(), mat![[1.0]].as_ref())?;
/// assert!((s.k[(0, 0)] + 1.0).abs() < 1e-13 && (s.k[(0, 1)] + 3f64.sqrt()).abs() < 1e-13);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn lqr(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<RiccatiSolution, LqrError> {
    care(a, b, q, r)
}

/// An LU factorisation with its permutation, reusable.
#[derive(Debug)]
struct Lu {
    lu: Mat<f64>,
    fwd: Vec<usize>,
    inv: Vec<usize>,
}

impl Lu {
    fn new(n: usize) -> Self {
        Self {
            lu: Mat::zeros(n, n),
            fwd: vec![0; n],
            inv: vec![0; n],
        }
    }

    /// Factors the matrix already stored in `self.lu`.
    fn factor(&mut self, what: &'static str, stack: &mut MemStack) -> Result<(), LqrError> {
        if self.lu.nrows() <= SMALL_LU {
            self.factor_small();
        } else {
            let _ = plu::factor::lu_in_place(
                self.lu.as_mut(),
                &mut self.fwd,
                &mut self.inv,
                PAR,
                stack,
                Default::default(),
            );
        }
        let n = self.lu.nrows();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..n {
            let d = self.lu[(i, i)].abs();
            if !d.is_finite() {
                return Err(LqrError::Overflow { what });
            }
            lo = lo.min(d);
            hi = hi.max(d);
        }
        if n > 0 && lo <= hi * 1e-14 {
            return Err(LqrError::Singular { what });
        }
        Ok(())
    }

    /// Unblocked right-looking LU with partial pivoting, in faer's layout (unit lower `L` and
    /// `U` in place, `fwd[i]` = the original row now at row `i`, `inv` its inverse), so that
    /// faer's solves use it. At n <= [`SMALL_LU`] faer's recursive LU spends most of its time
    /// in dispatch (1.0 µs at n = 16 for 2.7 kflop); these column-slice loops vectorise.
    fn factor_small(&mut self) {
        let n = self.lu.nrows();
        for (i, f) in self.fwd.iter_mut().enumerate() {
            *f = i;
        }
        let mut lcol = [0.0f64; SMALL_LU];
        for k in 0..n {
            let (mut p, mut best) = (k, -1.0);
            for (i, &x) in self.lu.col_as_slice(k).iter().enumerate().skip(k) {
                if x.abs() > best {
                    best = x.abs();
                    p = i;
                }
            }
            if p != k {
                for j in 0..n {
                    self.lu.col_as_slice_mut(j).swap(k, p);
                }
                self.fwd.swap(k, p);
            }
            let ck = self.lu.col_as_slice_mut(k);
            let piv = ck[k];
            if piv == 0.0 || !piv.is_finite() {
                // singular (or overflowed): `factor` reports it from the diagonal
                continue;
            }
            let r = 1.0 / piv;
            let below = &mut ck[k + 1..];
            for x in below.iter_mut() {
                *x *= r;
            }
            let l = &mut lcol[..n - k - 1];
            l.copy_from_slice(below);
            for j in k + 1..n {
                let cj = self.lu.col_as_slice_mut(j);
                let akj = cj[k];
                if akj != 0.0 {
                    for (x, &li) in cj[k + 1..].iter_mut().zip(l.iter()) {
                        *x -= li * akj;
                    }
                }
            }
        }
        for (i, &f) in self.fwd.iter().enumerate() {
            self.inv[f] = i;
        }
    }

    /// Columns `off..off + n` of `dst` <- `P src` (the factorisation's row permutation).
    fn gather_rows(&self, dst: &mut Mat<f64>, off: usize, src: &Mat<f64>) {
        for j in 0..src.ncols() {
            let s = src.col_as_slice(j);
            for (d, &f) in dst.col_as_slice_mut(off + j).iter_mut().zip(&self.fwd) {
                *d = s[f];
            }
        }
    }

    /// `rhs <- U^{-1} L^{-1} rhs` for a right-hand side already permuted by [`Self::gather_rows`].
    fn solve_permuted(&self, mut rhs: MatMut<'_, f64>) {
        triangular_solve::solve_unit_lower_triangular_in_place(self.lu.as_ref(), rhs.rb_mut(), PAR);
        triangular_solve::solve_upper_triangular_in_place(self.lu.as_ref(), rhs, PAR);
    }

    /// `ln |det M|` of the factored matrix (the pivots' logarithms).
    fn ln_abs_det(&self) -> f64 {
        (0..self.lu.nrows())
            .map(|i| self.lu[(i, i)].abs().ln())
            .sum()
    }

    fn perm(&self) -> PermRef<'_, usize> {
        PermRef::new_checked(&self.fwd, &self.inv, self.lu.nrows())
    }

    /// `rhs <- M^{-1} rhs`.
    fn solve(&self, rhs: MatMut<'_, f64>, stack: &mut MemStack) {
        plu::solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            self.perm(),
            rhs,
            PAR,
            stack,
        );
    }

    /// `rhs <- M^{-T} rhs`.
    fn solve_t(&self, rhs: MatMut<'_, f64>, stack: &mut MemStack) {
        plu::solve::solve_transpose_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            self.perm(),
            rhs,
            PAR,
            stack,
        );
    }
}

/// A Riccati solver for fixed `n` (states) and `m` (inputs) with its workspace, allocated once
/// and reused across calls (the hot loop allocates nothing; only the returned `P` and `K` are
/// new).
///
/// ```
/// use costate::lqr::riccati::{RiccatiOptions, RiccatiSolver};
/// use faer::mat;
/// let mut solver = RiccatiSolver::new(1, 1);
/// let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let d = solver.dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &RiccatiOptions::default())?;
/// let c = solver.care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &RiccatiOptions::default())?;
/// assert!((d.p[(0, 0)] - 1.618033988749895).abs() < 1e-14);
/// assert!((c.p[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-13);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub struct RiccatiSolver {
    n: usize,
    m: usize,
    e: Mat<f64>,
    g: Mat<f64>,
    h: Mat<f64>,
    rhs: Mat<f64>,
    t1: Mat<f64>,
    t2: Mat<f64>,
    t3: Mat<f64>,
    lu_w: Lu,
    lu_a: Lu,
    /// Cholesky factor of R (or R + B'PB), m x m.
    lr: Mat<f64>,
    /// m x m scratch of the CARE's shift (so that `lr` keeps chol(R) for the residuals).
    ls: Mat<f64>,
    /// The residual matrix, n x n.
    res: Mat<f64>,
    /// The refined gain, m x n.
    k1: Mat<f64>,
    /// m x n scratch.
    bt: Mat<f64>,
    /// m x n scratch.
    bt2: Mat<f64>,
    mem: MemBuffer,
    /// The Cayley shift of the last CARE (reused by its Newton step), 0 for none.
    cayley_gamma: f64,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Discrete,
    Continuous,
}

impl std::fmt::Debug for RiccatiSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RiccatiSolver")
            .field("n", &self.n)
            .field("m", &self.m)
            .finish_non_exhaustive()
    }
}

impl RiccatiSolver {
    /// A solver for `n` states and `m` inputs.
    pub fn new(n: usize, m: usize) -> Self {
        let req = StackReq::any_of(&[
            plu::factor::lu_in_place_scratch::<usize, f64>(n, n, PAR, Default::default()),
            plu::solve::solve_in_place_scratch::<usize, f64>(n, 2 * n, PAR),
            plu::solve::solve_transpose_in_place_scratch::<usize, f64>(n, 2 * n, PAR),
            llt::factor::cholesky_in_place_scratch::<f64>(m, PAR, Default::default()),
            llt::solve::solve_in_place_scratch::<f64>(m, n, PAR),
        ]);
        Self {
            n,
            m,
            e: Mat::zeros(n, n),
            g: Mat::zeros(n, n),
            h: Mat::zeros(n, n),
            rhs: Mat::zeros(n, 2 * n),
            t1: Mat::zeros(n, n),
            t2: Mat::zeros(n, n),
            t3: Mat::zeros(n, n),
            lu_w: Lu::new(n),
            lu_a: Lu::new(n),
            lr: Mat::zeros(m, m),
            ls: Mat::zeros(m, m),
            res: Mat::zeros(n, n),
            k1: Mat::zeros(m, n),
            bt: Mat::zeros(m, n),
            bt2: Mat::zeros(m, n),
            mem: MemBuffer::new(req),
            cayley_gamma: 0.0,
        }
    }

    fn validate(
        &self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
    ) -> Result<(), LqrError> {
        let (n, m) = (self.n, self.m);
        check_shape("A", a, n, n)?;
        check_shape("B", b, n, m)?;
        check_shape("Q", q, n, n)?;
        check_shape("R", r, m, m)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        check_finite("Q", q)?;
        check_finite("R", r)?;
        check_symmetric("Q", q)?;
        check_symmetric("R", r)
    }

    /// Cholesky of R into `lr`, then `G = B R^{-1} B'` into `g` (via `Y = L^{-1} B'`, `G = Y'Y`).
    fn form_g(&mut self, b: MatRef<'_, f64>, r: MatRef<'_, f64>) -> Result<(), LqrError> {
        self.lr.copy_from(r);
        let stack = MemStack::new(&mut self.mem);
        llt::factor::cholesky_in_place(
            self.lr.as_mut(),
            Default::default(),
            PAR,
            stack,
            Default::default(),
        )
        .map_err(|_| LqrError::RNotPositiveDefinite)?;
        self.bt.copy_from(b.transpose());
        triangular_solve::solve_lower_triangular_in_place(self.lr.as_ref(), self.bt.as_mut(), PAR);
        matmul(
            self.g.as_mut(),
            Accum::Replace,
            self.bt.transpose(),
            self.bt.as_ref(),
            1.0,
            PAR,
        );
        symmetrize(self.g.as_mut());
        Ok(())
    }

    /// Solves the DARE (see the module docs).
    pub fn dare(
        &mut self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        opts: &RiccatiOptions,
    ) -> Result<RiccatiSolution, LqrError> {
        self.validate(a, b, q, r)?;
        self.form_g(b, r)?;
        self.e.copy_from(a);
        self.h.copy_from(q);
        symmetrize(self.h.as_mut());
        let e0 = fro(self.e.as_ref()).max(1.0);
        match self.doubling(opts, e0) {
            Ok(iterations) => self.finish(Kind::Discrete, a, b, q, r, opts, iterations),
            Err(e) => Err(diagnose(Kind::Discrete, a, b, q).unwrap_or(e)),
        }
    }

    /// Solves the CARE (see the module docs).
    pub fn care(
        &mut self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        opts: &RiccatiOptions,
    ) -> Result<RiccatiSolution, LqrError> {
        self.validate(a, b, q, r)?;
        self.form_g(b, r)?;
        self.cayley_gamma = 0.0;
        let n = self.n;
        let ham = (2.0 * fro2(a.as_ref()) + fro2(self.g.as_ref()) + fro2(q.as_ref())).sqrt();
        let ham_rms = (ham / ((2 * n).max(1) as f64).sqrt()).max(f64::MIN_POSITIVE.sqrt());
        let mut gamma = match self.hamiltonian_geo_mean(a, q) {
            Some(g) if g.is_finite() && g >= 1e-3 * ham_rms && g <= ham_rms => g,
            _ => ham_rms,
        };
        let mut last = LqrError::Singular { what: "A - γI" };
        for _attempt in 0..6 {
            match self.cayley(a, q, gamma) {
                Ok(()) => {
                    self.cayley_gamma = gamma;
                    let e0 = fro(self.e.as_ref()).max(1.0);
                    return match self.doubling(opts, e0) {
                        Ok(iterations) => {
                            self.finish(Kind::Continuous, a, b, q, r, opts, iterations)
                        }
                        Err(e) => Err(diagnose(Kind::Continuous, a, b, q).unwrap_or(e)),
                    };
                }
                Err(e) => {
                    last = e;
                    gamma *= 1.7;
                }
            }
        }
        Err(diagnose(Kind::Continuous, a, b, q).unwrap_or(last))
    }

    /// The geometric mean of the moduli of the Hamiltonian's eigenvalues (±λ of the optimal
    /// closed loop), `|det Ham|^{1/(2n)}` with `det Ham = (-1)^n det A det(A' + Q A^{-1} G)`;
    /// `None` when `A` is (numerically) singular. Needs `bt` from [`Self::form_g`]; uses
    /// `lu_a`, `ls`, `t1` and `t2` (`lr` keeps chol(R) for [`Self::residual_and_gain`]).
    fn hamiltonian_geo_mean(&mut self, a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Option<f64> {
        let (n, m) = (self.n, self.m);
        let stack = MemStack::new(&mut self.mem);
        self.lu_a.lu.copy_from(a);
        self.lu_a.factor("A", stack).ok()?;
        // det(A' + Q A^{-1} Y'Y) = det A · det(I_m + Z'QZ), Z = A^{-1} Y' (Sylvester), with
        // Y = L_R^{-1} B' still in `bt` from `form_g`: one n x n LU and an m x m Cholesky.
        let mut z = self.t1.as_mut().subcols_mut(0, m);
        z.copy_from(self.bt.transpose());
        self.lu_a.solve(z.rb_mut(), stack);
        let mut qz = self.t2.as_mut().subcols_mut(0, m);
        matmul(qz.rb_mut(), Accum::Replace, q, z.rb(), 1.0, PAR);
        matmul(
            self.ls.as_mut(),
            Accum::Replace,
            z.rb().transpose(),
            qz.rb(),
            1.0,
            PAR,
        );
        for i in 0..m {
            self.ls[(i, i)] += 1.0;
        }
        symmetrize(self.ls.as_mut());
        llt::factor::cholesky_in_place(
            self.ls.as_mut(),
            Default::default(),
            PAR,
            stack,
            Default::default(),
        )
        .ok()?;
        let ln_det_s: f64 = (0..m).map(|i| 2.0 * self.ls[(i, i)].ln()).sum();
        Some(((2.0 * self.lu_a.ln_abs_det() + ln_det_s) / (2 * n) as f64).exp())
    }

    /// The Cayley transform of the CARE into the SDA start `(E_0, G_0, H_0)`.
    fn cayley(
        &mut self,
        a: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        gamma: f64,
    ) -> Result<(), LqrError> {
        let n = self.n;
        let stack = MemStack::new(&mut self.mem);
        // A_γ = A - γI, factored in lu_a.
        self.lu_a.lu.copy_from(a);
        for i in 0..n {
            self.lu_a.lu[(i, i)] -= gamma;
        }
        self.lu_a.factor("A - γI", stack)?;
        // X1 = A_γ^{-1} G  (t1)
        self.t1.copy_from(&self.g);
        self.lu_a.solve(self.t1.as_mut(), stack);
        // W_γ = A_γ' + Q X1, factored in lu_w.
        self.lu_w.lu.copy_from(a.transpose());
        for i in 0..n {
            self.lu_w.lu[(i, i)] -= gamma;
        }
        matmul(
            self.lu_w.lu.as_mut(),
            Accum::Add,
            q,
            self.t1.as_ref(),
            1.0,
            PAR,
        );
        self.lu_w.factor("W_γ", stack)?;
        // E_0 = I + 2γ W_γ^{-T}
        self.e.fill(0.0);
        for i in 0..n {
            self.e[(i, i)] = 2.0 * gamma;
        }
        self.lu_w.solve_t(self.e.as_mut(), stack);
        for i in 0..n {
            self.e[(i, i)] += 1.0;
        }
        // G_0 = 2γ X1 W_γ^{-1} = 2γ (W_γ^{-T} X1')'
        self.t2.copy_from(self.t1.transpose());
        self.lu_w.solve_t(self.t2.as_mut(), stack);
        for j in 0..n {
            for i in 0..n {
                self.g[(i, j)] = 2.0 * gamma * self.t2[(j, i)];
            }
        }
        symmetrize(self.g.as_mut());
        // H_0 = 2γ W_γ^{-1} Q A_γ^{-1} = 2γ (A_γ^{-T} (W_γ^{-1} Q)')'
        self.t1.copy_from(q);
        self.lu_w.solve(self.t1.as_mut(), stack);
        self.t2.copy_from(self.t1.transpose());
        self.lu_a.solve_t(self.t2.as_mut(), stack);
        for j in 0..n {
            for i in 0..n {
                self.h[(i, j)] = 2.0 * gamma * self.t2[(j, i)];
            }
        }
        symmetrize(self.h.as_mut());
        if all_finite(self.e.as_ref()) && all_finite(self.g.as_ref()) && all_finite(self.h.as_ref())
        {
            Ok(())
        } else {
            Err(LqrError::Overflow {
                what: "Cayley transform",
            })
        }
    }

    /// The SDA iteration on `(e, g, h)`; on success `h` holds P. Returns the step count.
    fn doubling(&mut self, opts: &RiccatiOptions, e0: f64) -> Result<usize, LqrError> {
        let n = self.n;
        let mut prev = f64::INFINITY;
        for it in 1..=opts.max_iterations {
            let stack = MemStack::new(&mut self.mem);
            // W = I + G H
            matmul(
                self.lu_w.lu.as_mut(),
                Accum::Replace,
                self.g.as_ref(),
                self.h.as_ref(),
                1.0,
                PAR,
            );
            for i in 0..n {
                self.lu_w.lu[(i, i)] += 1.0;
            }
            self.lu_w.factor("I + G_k H_k", stack)?;
            // [Y1, Y2] = W^{-1} [E, G]
            // (the row permutation applied while copying, then the two triangular solves)
            self.lu_w.gather_rows(&mut self.rhs, 0, &self.e);
            self.lu_w.gather_rows(&mut self.rhs, n, &self.g);
            self.lu_w.solve_permuted(self.rhs.as_mut());
            let y1 = self.rhs.as_ref().subcols(0, n);
            let y2 = self.rhs.as_ref().subcols(n, n);
            // H_{k+1} = H + E' (H Y1)  -> t2
            matmul(
                self.t1.as_mut(),
                Accum::Replace,
                self.h.as_ref(),
                y1,
                1.0,
                PAR,
            );
            self.t2.copy_from(&self.h);
            matmul(
                self.t2.as_mut(),
                Accum::Add,
                self.e.transpose(),
                self.t1.as_ref(),
                1.0,
                PAR,
            );
            sym_with(&mut self.t2, &mut self.lu_w.lu);
            // G_{k+1} = G + (E Y2) E'
            matmul(
                self.t1.as_mut(),
                Accum::Replace,
                self.e.as_ref(),
                y2,
                1.0,
                PAR,
            );
            matmul(
                self.g.as_mut(),
                Accum::Add,
                self.t1.as_ref(),
                self.e.transpose(),
                1.0,
                PAR,
            );
            sym_with(&mut self.g, &mut self.lu_w.lu);
            // E_{k+1} = E Y1
            matmul(
                self.t3.as_mut(),
                Accum::Replace,
                self.e.as_ref(),
                y1,
                1.0,
                PAR,
            );
            std::mem::swap(&mut self.e, &mut self.t3);
            // change of H
            let diff = diff2(&self.t2, &self.h);
            std::mem::swap(&mut self.h, &mut self.t2);
            let hn = fro(self.h.as_ref());
            // finite norms <=> finite entries
            let en = fro(self.e.as_ref());
            if !hn.is_finite() || !en.is_finite() || !fro(self.g.as_ref()).is_finite() {
                return Err(LqrError::Overflow {
                    what: "doubling iterate",
                });
            }
            let change = diff.sqrt() / hn.max(f64::MIN_POSITIVE);
            // G_k, H_k are symmetric positive semidefinite, so H W^{-1} = H (I + GH)^{-1}
            // <= H (Loewner order) and the next increment E' (H W^{-1}) E of H is bounded by
            // |E|_2² |H|_2 <= |E|_F² |H|_F: with |E|_F² <= tolerance, H has converged without
            // the confirming step (which would only show a change at the rounding floor).
            let converged = change <= opts.tolerance || en * en <= opts.tolerance;
            // At the rounding floor the change stops shrinking quadratically: stop there too.
            let stalled = change < 1e-8 && change > 0.25 * prev;
            if converged || stalled {
                if en > 1e-6 * e0 {
                    // H settled but E did not vanish: the limit is not the stabilizing solution.
                    return Err(LqrError::NoConvergence {
                        iterations: it,
                        residual: change,
                    });
                }
                return Ok(it);
            }
            prev = change;
        }
        Err(LqrError::NoConvergence {
            iterations: opts.max_iterations,
            residual: prev,
        })
    }

    /// From `h` = P: gain, residual, optional Newton step, solution. The residual matrix, the
    /// refined `P + Δ` and its gain live in the workspace (`res`, `h`, `k1`); only the returned
    /// `P` and `K` are allocated.
    fn finish(
        &mut self,
        kind: Kind,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        opts: &RiccatiOptions,
        iterations: usize,
    ) -> Result<RiccatiSolution, LqrError> {
        let mut p = self.h.clone();
        symmetrize(p.as_mut());
        let mut k = Mat::zeros(self.m, self.n);
        // Taken out of `self` for the calls below and put back before returning.
        let mut res = std::mem::replace(&mut self.res, Mat::new());
        let mut k1 = std::mem::replace(&mut self.k1, Mat::new());
        let out = self.finish_in(kind, a, b, q, r, opts, &mut p, &mut k, &mut res, &mut k1);
        self.res = res;
        self.k1 = k1;
        let (residual, newton_steps) = out?;
        if !residual.is_finite() {
            return Err(LqrError::Overflow { what: "residual" });
        }
        Ok(RiccatiSolution {
            p,
            k,
            residual,
            iterations,
            newton_steps,
        })
    }

    /// The body of [`Self::finish`]: `p` in, refined `p` and `k` out; returns the relative
    /// residual and the number of Newton steps kept.
    #[allow(clippy::too_many_arguments)]
    fn finish_in(
        &mut self,
        kind: Kind,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        opts: &RiccatiOptions,
        p: &mut Mat<f64>,
        k: &mut Mat<f64>,
        res: &mut Mat<f64>,
        k1: &mut Mat<f64>,
    ) -> Result<(f64, usize), LqrError> {
        // For the CARE `lr` holds chol(R) from `form_g` (nothing since overwrites it).
        let r_factored = kind == Kind::Continuous;
        let residual = self.residual_and_gain(
            kind,
            a,
            b,
            q,
            r,
            p.as_ref(),
            k.as_mut(),
            res.as_mut(),
            r_factored,
        )?;
        if residual > opts.refine_above
            && self
                .newton_correction(kind, a, b, k.as_ref(), res.as_ref(), fro(p.as_ref()))
                .is_ok()
        {
            // t3 holds Δ; P + Δ -> p1 (the `h` buffer, free after doubling)
            let mut p1 = std::mem::replace(&mut self.h, Mat::new());
            for j in 0..self.n {
                for ((x, &y), &d) in p1
                    .col_as_slice_mut(j)
                    .iter_mut()
                    .zip(p.col_as_slice(j))
                    .zip(self.t3.col_as_slice(j))
                {
                    *x = y + d;
                }
            }
            symmetrize(p1.as_mut());
            let r1 = self
                .residual_and_gain(
                    kind,
                    a,
                    b,
                    q,
                    r,
                    p1.as_ref(),
                    k1.as_mut(),
                    res.as_mut(),
                    r_factored,
                )
                .ok()
                .filter(|&r1| r1 < residual);
            if r1.is_some() {
                p.copy_from(&p1);
                k.copy_from(&*k1);
            }
            self.h = p1;
            if let Some(r1) = r1 {
                return Ok((r1, 1));
            }
        }
        Ok((residual, 0))
    }

    /// Gain `k` and residual matrix `res` of `p`; returns the relative residual.
    fn residual_and_gain(
        &mut self,
        kind: Kind,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        p: MatRef<'_, f64>,
        mut k: MatMut<'_, f64>,
        mut res: MatMut<'_, f64>,
        r_factored: bool,
    ) -> Result<f64, LqrError> {
        let n = self.n;
        let stack = MemStack::new(&mut self.mem);
        // bt = B'P (m x n)
        matmul(self.bt.as_mut(), Accum::Replace, b.transpose(), p, 1.0, PAR);
        match kind {
            Kind::Discrete => {
                // S = R + B'PB, factored into lr
                self.lr.copy_from(r);
                matmul(self.lr.as_mut(), Accum::Add, self.bt.as_ref(), b, 1.0, PAR);
                llt::factor::cholesky_in_place(
                    self.lr.as_mut(),
                    Default::default(),
                    PAR,
                    stack,
                    Default::default(),
                )
                .map_err(|_| LqrError::Singular { what: "R + B'PB" })?;
                // bt2 = B'PA ; K = -S^{-1} B'PA
                matmul(
                    self.bt2.as_mut(),
                    Accum::Replace,
                    self.bt.as_ref(),
                    a,
                    1.0,
                    PAR,
                );
                k.copy_from(&self.bt2);
                llt::solve::solve_in_place(self.lr.as_ref(), k.rb_mut(), PAR, stack);
                for j in 0..n {
                    for i in 0..self.m {
                        k[(i, j)] = -k[(i, j)];
                    }
                }
                // t1 = P A ; t2 = A'PA ; t3 = corr = -(B'PA)' K
                matmul(self.t1.as_mut(), Accum::Replace, p, a, 1.0, PAR);
                matmul(
                    self.t2.as_mut(),
                    Accum::Replace,
                    a.transpose(),
                    self.t1.as_ref(),
                    1.0,
                    PAR,
                );
                matmul(
                    self.t3.as_mut(),
                    Accum::Replace,
                    self.bt2.transpose(),
                    k.rb(),
                    -1.0,
                    PAR,
                );
                let (n_apa, n_p, n_corr, n_q) = (
                    fro(self.t2.as_ref()),
                    fro(p.as_ref()),
                    fro(self.t3.as_ref()),
                    fro(q.as_ref()),
                );
                for j in 0..n {
                    for i in 0..n {
                        res[(i, j)] = self.t2[(i, j)] - p[(i, j)] - self.t3[(i, j)] + q[(i, j)];
                    }
                }
                symmetrize(res.rb_mut());
                Ok(fro(res.as_ref()) / (n_apa + n_p + n_corr + n_q).max(f64::MIN_POSITIVE))
            }
            Kind::Continuous => {
                // K = -R^{-1} B'P (lr must hold chol(R): factored here unless the caller
                // says it already is)
                if !r_factored {
                    self.lr.copy_from(r);
                    llt::factor::cholesky_in_place(
                        self.lr.as_mut(),
                        Default::default(),
                        PAR,
                        stack,
                        Default::default(),
                    )
                    .map_err(|_| LqrError::RNotPositiveDefinite)?;
                }
                k.copy_from(&self.bt);
                llt::solve::solve_in_place(self.lr.as_ref(), k.rb_mut(), PAR, stack);
                for j in 0..n {
                    for i in 0..self.m {
                        k[(i, j)] = -k[(i, j)];
                    }
                }
                // t1 = A'P ; t2 = PGP = -(B'P)' K
                matmul(self.t1.as_mut(), Accum::Replace, a.transpose(), p, 1.0, PAR);
                matmul(
                    self.t2.as_mut(),
                    Accum::Replace,
                    self.bt.transpose(),
                    k.rb(),
                    -1.0,
                    PAR,
                );
                let (n_ap, n_pgp, n_q) = (
                    fro(self.t1.as_ref()),
                    fro(self.t2.as_ref()),
                    fro(q.as_ref()),
                );
                for j in 0..n {
                    for i in 0..n {
                        res[(i, j)] =
                            self.t1[(i, j)] + self.t1[(j, i)] - self.t2[(i, j)] + q[(i, j)];
                    }
                }
                symmetrize(res.rb_mut());
                Ok(fro(res.as_ref()) / (2.0 * n_ap + n_pgp + n_q).max(f64::MIN_POSITIVE))
            }
        }
    }

    /// The Newton correction Δ into `t3`: `Δ - A_c'ΔA_c = Res` (discrete) or
    /// `A_c'Δ + ΔA_c = -Res` (continuous), with `A_c = A + BK`, by Smith's doubling.
    fn newton_correction(
        &mut self,
        kind: Kind,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        k: MatRef<'_, f64>,
        res: MatRef<'_, f64>,
        p_norm: f64,
    ) -> Result<(), LqrError> {
        let n = self.n;
        let stack = MemStack::new(&mut self.mem);
        // e <- A_c = A + B K
        self.e.copy_from(a);
        matmul(self.e.as_mut(), Accum::Add, b, k, 1.0, PAR);
        // g <- M' (the Smith iteration matrix, transposed), h <- X_0
        match kind {
            Kind::Discrete => {
                self.g.copy_from(self.e.transpose());
                self.h.copy_from(res);
            }
            Kind::Continuous => {
                // Smith converges like ρ(M)^{2^k}, ρ(M) = max |(λ + γ) / (λ - γ)| over the
                // eigenvalues λ of A_c: γ = |det A_c|^{1/n}, the geometric mean of their moduli,
                // balances the fastest and the slowest pole (on the peer's systems 6-8 Smith
                // steps instead of 10-12 with the RMS |A_c|_F / sqrt(n), which stays the
                // fallback when A_c is singular).
                let rn = (n.max(1) as f64).sqrt();
                let g_max = (fro(self.e.as_ref()) / rn).max(f64::MIN_POSITIVE.sqrt());
                // The CARE's own Cayley shift is the same geometric mean (the Hamiltonian's
                // eigenvalues are ±λ(A_c)), so it is reused when it is set.
                let reuse = self.cayley_gamma;
                let gamma = if reuse > 0.0 && reuse <= g_max {
                    reuse
                } else {
                    self.lu_a.lu.copy_from(&self.e);
                    match self.lu_a.factor("A_c", stack) {
                        Ok(()) => {
                            let g = (self.lu_a.ln_abs_det() / n as f64).exp();
                            if g.is_finite() && g >= 1e-3 * g_max && g <= g_max {
                                g
                            } else {
                                g_max
                            }
                        }
                        Err(_) => g_max,
                    }
                };
                // U = A_c - γI ; M = (A_c + γI) U^{-1} = I + 2γ U^{-1} (A_c + γI = U + 2γI).
                // One transposed solve gives V = U^{-T}; then X_0 = 2γ U^{-T} Res U^{-1}
                // = 2γ V Res V' by two GEMMs and M' = I + 2γ V (no further solves or copies).
                self.lu_a.lu.copy_from(&self.e);
                for i in 0..n {
                    self.lu_a.lu[(i, i)] -= gamma;
                }
                self.lu_a.factor("A_c - γI", stack)?;
                self.g.fill(0.0);
                for i in 0..n {
                    self.g[(i, i)] = 1.0;
                }
                self.lu_a.solve_t(self.g.as_mut(), stack);
                matmul(
                    self.t1.as_mut(),
                    Accum::Replace,
                    res,
                    self.g.transpose(),
                    1.0,
                    PAR,
                );
                matmul(
                    self.h.as_mut(),
                    Accum::Replace,
                    self.g.as_ref(),
                    self.t1.as_ref(),
                    2.0 * gamma,
                    PAR,
                );
                sym_with(&mut self.h, &mut self.t1);
                let s2 = 2.0 * gamma;
                for j in 0..n {
                    for x in self.g.col_as_slice_mut(j) {
                        *x *= s2;
                    }
                    self.g[(j, j)] += 1.0;
                }
            }
        }
        // Smith: X += M' X M ; M' <- M' M'. The increment is bounded by |M|_F² |X|_F and the
        // later ones by far less, and Δ only corrects P: stop when that bound is below
        // 1e-17 max(|P|_F, |X|_F), before computing the increment.
        let mut xn = fro(self.h.as_ref());
        for _ in 0..64 {
            let mn = fro2(self.g.as_ref());
            if mn * xn <= 1e-17 * p_norm.max(xn) {
                std::mem::swap(&mut self.t3, &mut self.h);
                return Ok(());
            }
            matmul(
                self.t1.as_mut(),
                Accum::Replace,
                self.h.as_ref(),
                self.g.transpose(),
                1.0,
                PAR,
            );
            matmul(
                self.t2.as_mut(),
                Accum::Replace,
                self.g.as_ref(),
                self.t1.as_ref(),
                1.0,
                PAR,
            );
            let inc = fro(self.t2.as_ref());
            add_to(&mut self.h, &self.t2);
            sym_with(&mut self.h, &mut self.t1);
            xn = fro(self.h.as_ref());
            if !xn.is_finite() {
                return Err(LqrError::Overflow {
                    what: "Smith iteration",
                });
            }
            if inc <= 1e-17 * xn {
                std::mem::swap(&mut self.t3, &mut self.h);
                return Ok(());
            }
            matmul(
                self.t1.as_mut(),
                Accum::Replace,
                self.g.as_ref(),
                self.g.as_ref(),
                1.0,
                PAR,
            );
            std::mem::swap(&mut self.g, &mut self.t1);
        }
        Err(LqrError::NoConvergence {
            iterations: 64,
            residual: f64::NAN,
        })
    }
}

/// `m <- (m + m') / 2` (exactly symmetric) through column slices, `tmp` (n x n) as scratch.
fn sym_with(m: &mut Mat<f64>, tmp: &mut Mat<f64>) {
    tmp.copy_from(m.transpose());
    for j in 0..m.ncols() {
        for (x, &y) in m.col_as_slice_mut(j).iter_mut().zip(tmp.col_as_slice(j)) {
            *x = 0.5 * (*x + y);
        }
    }
}

/// `|a - b|_F²` through column slices.
fn diff2(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for (&x, &y) in a.col_as_slice(j).iter().zip(b.col_as_slice(j)) {
            s += (x - y) * (x - y);
        }
    }
    s
}

/// `a += b` through column slices.
fn add_to(a: &mut Mat<f64>, b: &Mat<f64>) {
    for j in 0..a.ncols() {
        for (x, &y) in a.col_as_slice_mut(j).iter_mut().zip(b.col_as_slice(j)) {
            *x += y;
        }
    }
}

/// `|M|_F²` by a plain sum of squares (faer's `squared_norm_l2` scales against overflow, which
/// at n <= 16 costs more than the doubling step's GEMMs); falls back to faer's robust version
/// when the plain sum overflows or underflows.
fn fro2(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        let c = m.col(j);
        match c.try_as_col_major() {
            Some(c) => s += sum_sq(c.as_slice()),
            None => {
                for i in 0..m.nrows() {
                    s += c[i] * c[i];
                }
            }
        }
    }
    if s.is_finite() && (s == 0.0 || s > 1e-280) {
        s
    } else {
        m.squared_norm_l2()
    }
}

/// Sum of squares with four accumulators (so that it vectorises).
fn sum_sq(x: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for l in 0..4 {
            acc[l] += c[l] * c[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for &v in chunks.remainder() {
        s += v * v;
    }
    s
}

/// `|M|_F` (see [`fro2`]).
fn fro(m: MatRef<'_, f64>) -> f64 {
    let s = fro2(m);
    if s.is_finite() { s.sqrt() } else { m.norm_l2() }
}

fn check_symmetric(what: &'static str, m: MatRef<'_, f64>) -> Result<(), LqrError> {
    let n = m.nrows();
    let mut d = 0.0;
    for j in 0..n {
        for i in 0..j {
            let x = m[(i, j)] - m[(j, i)];
            d += 2.0 * x * x;
        }
    }
    let asym = d.sqrt() / fro(m.as_ref()).max(f64::MIN_POSITIVE);
    if asym > 1e-10 {
        Err(LqrError::NotSymmetric {
            what,
            asymmetry: asym,
        })
    } else {
        Ok(())
    }
}

/// The relative DARE residual of `p` (SciPy's peer definition; see the module docs).
pub fn dare_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    p: MatRef<'_, f64>,
) -> Result<f64, LqrError> {
    let mut s = RiccatiSolver::new(a.nrows(), b.ncols());
    s.validate(a, b, q, r)?;
    check_shape("P", p, a.nrows(), a.nrows())?;
    let mut k = Mat::zeros(b.ncols(), a.nrows());
    let mut res = Mat::zeros(a.nrows(), a.nrows());
    s.residual_and_gain(
        Kind::Discrete,
        a,
        b,
        q,
        r,
        p,
        k.as_mut(),
        res.as_mut(),
        false,
    )
}

/// The relative CARE residual of `p` (SciPy's peer definition; see the module docs).
pub fn care_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    p: MatRef<'_, f64>,
) -> Result<f64, LqrError> {
    let mut s = RiccatiSolver::new(a.nrows(), b.ncols());
    s.validate(a, b, q, r)?;
    check_shape("P", p, a.nrows(), a.nrows())?;
    let mut k = Mat::zeros(b.ncols(), a.nrows());
    let mut res = Mat::zeros(a.nrows(), a.nrows());
    s.residual_and_gain(
        Kind::Continuous,
        a,
        b,
        q,
        r,
        p,
        k.as_mut(),
        res.as_mut(),
        false,
    )
}

/// Why doubling failed: PBH tests on the eigenvalues of A (nalgebra Schur, complex SVD).
/// Returns `None` when no structural defect is found.
fn diagnose(
    kind: Kind,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
) -> Option<LqrError> {
    use nalgebra::{Complex, DMatrix, Schur};
    let n = a.nrows();
    let m = b.ncols();
    let an = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let schur = Schur::try_new(an.clone(), 1e-14, 10_000)?;
    let eig = schur.complex_eigenvalues();
    let scale = an.norm().max(1.0);
    let bn = fro(b.as_ref()).max(f64::MIN_POSITIVE);
    let qn = fro(q.as_ref()).max(f64::MIN_POSITIVE);
    let c = |x: f64| Complex::new(x, 0.0);
    for lam in eig.iter() {
        let unstable = match kind {
            Kind::Discrete => lam.norm() >= 1.0 - 1e-9,
            Kind::Continuous => lam.re >= -1e-9 * scale,
        };
        if unstable {
            // rank [A - λI, B] (B scaled to the norm of A)
            let mut mtx = DMatrix::<Complex<f64>>::zeros(n, n + m);
            for i in 0..n {
                for j in 0..n {
                    mtx[(i, j)] = c(a[(i, j)]) - if i == j { *lam } else { c(0.0) };
                }
                for j in 0..m {
                    mtx[(i, n + j)] = c(b[(i, j)] * scale / bn);
                }
            }
            let sv = mtx.singular_values();
            if sv.iter().cloned().fold(f64::INFINITY, f64::min) <= 1e-9 * scale {
                return Some(LqrError::NotStabilizable {
                    re: lam.re,
                    im: lam.im,
                });
            }
        }
        if unstable {
            let mut mtx = DMatrix::<Complex<f64>>::zeros(2 * n, n);
            for i in 0..n {
                for j in 0..n {
                    mtx[(i, j)] = c(a[(i, j)]) - if i == j { *lam } else { c(0.0) };
                    mtx[(n + i, j)] = c(q[(i, j)] * scale / qn);
                }
            }
            let sv = mtx.singular_values();
            if fro(q.as_ref()) == 0.0
                || sv.iter().cloned().fold(f64::INFINITY, f64::min) <= 1e-9 * scale
            {
                return Some(LqrError::NotDetectable {
                    re: lam.re,
                    im: lam.im,
                });
            }
        }
    }
    None
}
