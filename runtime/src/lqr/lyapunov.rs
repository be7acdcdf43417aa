//! Linear matrix equations: the continuous Lyapunov equation, the discrete Lyapunov (Stein)
//! equation and the Sylvester equation, in O(n³).
//!
//! ```text
//! lyapunov:   A'X + XA + Q = 0          (solution exists and is unique iff λi + λj != 0)
//! stein:      A'XA - X + Q = 0          (unique iff λi λj != 1)
//! sylvester:  AX + XB = C               (unique iff λi(A) + μj(B) != 0)
//! ```
//!
//! (SciPy's `solve_continuous_lyapunov(A', -Q)`, `solve_discrete_lyapunov(A', Q)` and
//! `solve_sylvester(A, B, C)`.) Every solver returns `X` with its **relative residual**
//! `|A'X + XA + Q|_F / (|A'X|_F + |XA|_F + |Q|_F)`,
//! `|A'XA - X + Q|_F / (|A'XA|_F + |X|_F + |Q|_F)` and
//! `|AX + XB - C|_F / (|AX|_F + |XB|_F + |C|_F)`, and reports failure as an [`LqrError`]:
//! a wrong shape, a non-finite entry, a singular equation
//! ([`LqrError::SingularEquation`], naming the two eigenvalues) or a Schur decomposition that
//! did not converge. If `Q` is symmetric, so is the returned `X` (symmetrised exactly).
//!
//! ```
//! use costate::lqr::lyapunov::lyapunov;
//! use nalgebra::{DMatrix, dmatrix};
//! let a = dmatrix![-1.0, 0.5; 0.0, -2.0];
//! let q = DMatrix::<f64>::identity(2, 2);
//! let s = lyapunov(&a, &q)?;
//! // A'X + XA + Q = 0
//! let r = a.transpose() * &s.x + &s.x * &a + &q;
//! assert!(r.amax() < 1e-12 && s.residual < 1e-14);
//! # Ok::<(), costate::lqr::LqrError>(())
//! ```
//!
//! # Methods, and why
//!
//! - **Bartels–Stewart** ([`Method::Schur`]; Bartels & Stewart 1972, as LAPACK's `trsyl` and
//!   SLICOT's `sb03md`): a real Schur form `A = U T U'` (nalgebra's Francis QR: faer 0.24 has a
//!   real Schur internally but does not export it), `F = U'QU`, one sweep over the quasi-
//!   triangular equation in 1x1 / 2x2 blocks, `X = U Y U'`. It works for any `A` for which the
//!   equation is nonsingular (for the Sylvester equation: Schur forms of `A` and `B`).
//! - **Smith doubling** ([`Method::Smith`]; Smith 1968): `X_{k+1} = X_k + M_k' X_k M_k`,
//!   `M_{k+1} = M_k²` from `X_0 = Q, M_0 = A` sums `Σ A'^i Q A^i` in `k` steps over `2^k`
//!   terms; the continuous equation is first mapped by the Cayley transform
//!   `M = (A + γI)(A - γI)^{-1}`, `X_0 = 2γ (A - γI)^{-T} Q (A - γI)^{-1}` with the shift
//!   `γ = |det A|^{1/n}` (the geometric mean of the eigenvalue moduli balances the fastest and
//!   the slowest mode, and is optimal, `sqrt(ab)`, for a real spectrum in `[-b, -a]`). It
//!   converges only for stable `A` (`ρ(A) < 1`, resp. `Re λ < 0`), like `ρ^{2^k}`, and stops
//!   as soon as the omitted tail is provably below half an ulp of `|X|`: after step `k` the
//!   tail is `T = M_k'(inc_k + T) M_k` (`inc_k` the increment just added), so
//!   `|T| <= μ |inc_k| / (1 - μ)` with `μ = |M_k|_F²`, known before `M_k` is squared, so the
//!   last step skips its squaring. For a symmetric `Q` (then `X` is exactly symmetric) a step
//!   is `XM` in full and only the lower triangle of `M'(XM)` (faer's triangular-output matmul
//!   from n = 32, 0.56x a GEMM's time at n = 256), plus the squaring: 5n³ flops where a plain
//!   step takes 6n³, and the residual takes one GEMM (`XA = (A'X)'`). The Sylvester
//!   equation `AX + XB = C` has the same doubling when the spectra of `A` and `B` lie in one
//!   open half plane (the single-shift ADI iteration, doubled): with
//!   `M_A = (A + γI)^{-1}(A - γI)`, `M_B = (B - γI)(B + γI)^{-1}` and
//!   `X_0 = 2γ (A + γI)^{-1} C (B + γI)^{-1}`, `X = Σ M_A^k X_0 M_B^k` (for the left half
//!   plane, the same for `-A, -B, -C`; `γ` the geometric mean of the eigenvalue moduli of
//!   both), with the same stop for `μ = |M_A|_F |M_B|_F` and 8n³ flops a step. A step whose
//!   increment is bounded by `μ |X|` with `(2n + 3) 2^-24 μ <= ε / 4` (from n = 64) runs in
//!   f32, and so does the squaring before it: its rounding there stays below a quarter ulp of
//!   `X`, the tail after it below `μ² |X|`, so it is the last, and faer's f32 GEMM takes half
//!   the time (on the seeded systems at n = 64 the result is bit-identical to the all-f64
//!   one). A solve allocates its temporaries as one workspace (`n x 3n`; Sylvester
//!   `max(m, n) x 4(m + n)`), which the residual reuses, computes every norm in the passes
//!   that add the increments or read the residual's products (`dense::add_lower_with_norms`,
//!   `dense::residual_sums`; under pulp's AVX2 dispatch where the CPU has it), and inverts
//!   `A - γI` (`A + γI`, `B + γI`) by LU solves against `I` up to n = 128, where faer's
//!   inverse, whose triangular kernels are slow at these orders, takes 1.3-1.4x as long.
//! - [`Method::Auto`] (the default) runs Smith and falls back to Schur when Smith does not
//!   converge (for the Sylvester equation: neither half plane holds both spectra; and when
//!   Smith's relative residual is above 1e-12, Bartels–Stewart is tried too and the better
//!   kept, as Smith's inverses of `A + γI`, `B + γI` can lose accuracy on a very non-normal
//!   pair): for an
//!   unstable `A`, `|M_k|` passes `1e30` within a few steps, so the
//!   fallback costs a few GEMMs; a nearly marginal `A` (`ρ` within about `1e-13` of 1) may
//!   use all 48 steps first.
//!
//! Smith is 3.5-8x faster than Bartels–Stewart from n = 16 on (its work is GEMM, where faer is
//! fast; nalgebra's Schur decomposition is unblocked Francis QR), and takes 0.02-0.2x SciPy's
//! time at n = 4 .. 256. Agreement with SciPy is at rounding level everywhere
//! (`runtime/tests/lyapunov.rs` checks `< 1e-10` at n = 4, 16, 64 against stored SciPy
//! solutions). The measurements, and what is left at n = 64 and 256: `docs/lqr.md`.
//!
//! The public functions take any nalgebra matrix (`DMatrix`, `SMatrix`, views) and return a
//! `DMatrix`; the solvers compute in faer.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef};
use nalgebra::DMatrix;

use super::dense::{
    PAR, add_lower_with_norms, add_with_norms, fro, fro2, mirror_lower, mul, mul_lower, narrow,
    residual_sums, residual_sums_lower, scale_shift, shift_diag, square, widen,
};
use super::lu::Lu;
pub use super::matrix::MatrixInput;
use super::schur::{RealSchur, block_eigenvalue, blocks};
use super::{Equation, LqrError, Operand};
use crate::check::{check_matrix, is_symmetric, symmetrize};

/// Largest number of Smith doubling steps (`2^48` terms of the series: a spectral radius up
/// to about `1 - 1e-13`).
const SMITH_STEPS: usize = 48;

/// How a Lyapunov or Stein equation is solved (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Smith doubling, and Bartels–Stewart if it does not converge.
    #[default]
    Auto,
    /// Bartels–Stewart on a real Schur form (any `A` with a nonsingular equation).
    Schur,
    /// Smith doubling (stable `A` only; otherwise [`LqrError::NoConvergence`]).
    Smith,
}

/// A solution `X` of a Lyapunov, Stein or Sylvester equation.
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSolution {
    /// The solution.
    pub x: DMatrix<f64>,
    /// Its relative residual (definitions in the module docs).
    pub residual: f64,
    /// The method that produced it ([`Method::Schur`] or [`Method::Smith`]).
    pub method: Method,
    /// Smith doubling steps taken (0 for Bartels–Stewart).
    pub iterations: usize,
}

/// A solution in faer, as the crate's solvers use it.
#[derive(Debug, Clone)]
pub(crate) struct Solved {
    pub x: Mat<f64>,
    pub residual: f64,
    pub method: Method,
    pub iterations: usize,
}

impl Solved {
    fn into_public(self) -> LyapunovSolution {
        let (m, n) = (self.x.nrows(), self.x.ncols());
        let mut x = DMatrix::zeros(m, n);
        for (j, dst) in x
            .as_mut_slice()
            .chunks_exact_mut(m.max(1))
            .enumerate()
            .take(n)
        {
            dst.copy_from_slice(self.x.col_as_slice(j));
        }
        LyapunovSolution {
            x,
            residual: self.residual,
            method: self.method,
            iterations: self.iterations,
        }
    }
}

/// Solves the continuous Lyapunov equation `A'X + XA + Q = 0` ([`Method::Auto`]).
///
/// ```
/// use costate::lqr::lyapunov::lyapunov;
/// use nalgebra::dmatrix;
/// // xdot = -x: 2 (-1) X + 1 = 0, X = 1/2
/// let s = lyapunov(&dmatrix![-1.0], &dmatrix![1.0])?;
/// assert!((s.x[(0, 0)] - 0.5).abs() < 1e-15 && s.residual < 1e-15);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn lyapunov(a: &impl MatrixInput, q: &impl MatrixInput) -> Result<LyapunovSolution, LqrError> {
    lyapunov_with(a, q, Method::Auto)
}

/// [`lyapunov`] with a chosen [`Method`].
pub fn lyapunov_with(
    a: &impl MatrixInput,
    q: &impl MatrixInput,
    method: Method,
) -> Result<LyapunovSolution, LqrError> {
    continuous(a.as_faer(), q.as_faer(), method).map(Solved::into_public)
}

/// Solves the discrete Lyapunov (Stein) equation `A'XA - X + Q = 0` ([`Method::Auto`]).
///
/// ```
/// use costate::lqr::lyapunov::stein;
/// use nalgebra::dmatrix;
/// // x+ = x / 2: X / 4 - X + 1 = 0, X = 4/3
/// let s = stein(&dmatrix![0.5], &dmatrix![1.0])?;
/// assert!((s.x[(0, 0)] - 4.0 / 3.0).abs() < 1e-15);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn stein(a: &impl MatrixInput, q: &impl MatrixInput) -> Result<LyapunovSolution, LqrError> {
    stein_with(a, q, Method::Auto)
}

/// [`stein`] with a chosen [`Method`].
pub fn stein_with(
    a: &impl MatrixInput,
    q: &impl MatrixInput,
    method: Method,
) -> Result<LyapunovSolution, LqrError> {
    discrete(a.as_faer(), q.as_faer(), method).map(Solved::into_public)
}

/// Solves the Sylvester equation `AX + XB = C` (`A` m x m, `B` n x n, `C` m x n)
/// ([`Method::Auto`]: Smith doubling when the spectra of `A` and `B` lie in the same open half
/// plane, Bartels–Stewart otherwise).
///
/// ```
/// use costate::lqr::lyapunov::sylvester;
/// use nalgebra::dmatrix;
/// let a = dmatrix![1.0, 2.0; 0.0, 3.0];
/// let b = dmatrix![4.0];
/// let c = dmatrix![1.0; 2.0];
/// let s = sylvester(&a, &b, &c)?;
/// assert!((&a * &s.x + &s.x * &b - &c).norm() < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn sylvester(
    a: &impl MatrixInput,
    b: &impl MatrixInput,
    c: &impl MatrixInput,
) -> Result<LyapunovSolution, LqrError> {
    sylvester_with(a, b, c, Method::Auto)
}

/// [`sylvester`] with a chosen [`Method`] ([`Method::Smith`] needs the spectra of `A` and `B`
/// in the same open half plane; otherwise [`LqrError::NoConvergence`]).
pub fn sylvester_with(
    a: &impl MatrixInput,
    b: &impl MatrixInput,
    c: &impl MatrixInput,
    method: Method,
) -> Result<LyapunovSolution, LqrError> {
    let (a, b, c) = (a.as_faer(), b.as_faer(), c.as_faer());
    sylvester_faer(a.as_ref(), b.as_ref(), c.as_ref(), method).map(Solved::into_public)
}

/// Which of the two Lyapunov equations a solver works on (for the checks, the residual and
/// the error messages).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Time {
    Continuous,
    Discrete,
}

impl Time {
    fn equation(self) -> Equation {
        match self {
            Self::Continuous => Equation::Lyapunov,
            Self::Discrete => Equation::Stein,
        }
    }
}

/// `A'X + XA + Q = 0` on faer matrices.
pub(crate) fn continuous(
    a: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    method: Method,
) -> Result<Solved, LqrError> {
    solve_lyapunov(Time::Continuous, a, q, method)
}

/// `A'XA - X + Q = 0` on faer matrices.
pub(crate) fn discrete(
    a: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    method: Method,
) -> Result<Solved, LqrError> {
    solve_lyapunov(Time::Discrete, a, q, method)
}

fn solve_lyapunov(
    eq: Time,
    a: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    method: Method,
) -> Result<Solved, LqrError> {
    let n = a.nrows();
    check_matrix(Operand::A, a, n, n)?;
    check_matrix(Operand::Q, q, n, n)?;
    let symmetric = is_symmetric(q);
    // one allocation for the three n x n temporaries of Smith's iteration, which the residual
    // reuses (not one per temporary: fewer allocator calls, and no heap trimmed and faulted in
    // again on every solve)
    let mut work = Mat::zeros(n, 3 * n);
    let mut x = Mat::zeros(n, n);
    let (method, iterations) = match method {
        Method::Schur => {
            x = schur_lyapunov(eq, a, q)?;
            (Method::Schur, 0)
        }
        Method::Smith => (
            Method::Smith,
            smith(eq, a, q, symmetric, x.as_mut(), work.as_mut())?,
        ),
        Method::Auto => match smith(eq, a, q, symmetric, x.as_mut(), work.as_mut()) {
            Ok(k) => (Method::Smith, k),
            Err(_) => {
                x = schur_lyapunov(eq, a, q)?;
                (Method::Schur, 0)
            }
        },
    };
    if symmetric && method == Method::Schur {
        // Smith's X is symmetric by construction
        symmetrize(x.as_mut());
    }
    let residual = lyapunov_residual(eq, a, q, x.as_ref(), symmetric, work.as_mut());
    if !residual.is_finite() {
        return Err(LqrError::Overflow {
            what: Operand::Solution,
        });
    }
    Ok(Solved {
        x,
        residual,
        method,
        iterations,
    })
}

/// `AX + XB = C` on faer matrices.
pub(crate) fn sylvester_faer(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    method: Method,
) -> Result<Solved, LqrError> {
    let (m, n) = (a.nrows(), b.nrows());
    check_matrix(Operand::A, a, m, m)?;
    check_matrix(Operand::B, b, n, n)?;
    check_matrix(Operand::C, c, m, n)?;
    // one allocation for every temporary (see `smith_sylvester`; the residual reuses two)
    let mut work = Mat::zeros(m.max(n), SYLVESTER_WORK_COLS * (m + n));
    let solved = |x: Mat<f64>, method, iterations, work: &mut Mat<f64>| {
        let residual = sylvester_residual(a, b, c, x.as_ref(), work.as_mut());
        Solved {
            x,
            residual,
            method,
            iterations,
        }
    };
    let schur =
        |work: &mut Mat<f64>| schur_sylvester(a, b, c).map(|x| solved(x, Method::Schur, 0, work));
    let smith = |work: &mut Mat<f64>| {
        let mut x = Mat::zeros(m, n);
        smith_sylvester(a, b, c, x.as_mut(), work.as_mut())
            .map(|k| solved(x, Method::Smith, k, work))
    };
    let s = match method {
        Method::Schur => schur(&mut work)?,
        Method::Smith => smith(&mut work)?,
        // Smith's inverses of `A + γI`, `B + γI` may lose accuracy on a very non-normal
        // pair: above a relative residual of 1e-12, Bartels–Stewart is tried too and the
        // better one kept
        Method::Auto => match smith(&mut work) {
            Ok(s) if s.residual <= 1e-12 => s,
            Ok(s) => match schur(&mut work) {
                Ok(t) if t.residual < s.residual => t,
                _ => s,
            },
            Err(_) => schur(&mut work)?,
        },
    };
    if !s.residual.is_finite() {
        return Err(LqrError::Overflow {
            what: Operand::Solution,
        });
    }
    Ok(s)
}

/// `|AX + XB - C|_F / (|AX|_F + |XB|_F + |C|_F)`, the products in `work` (at least m x 2n),
/// the norms in one pass.
fn sylvester_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
    work: MatMut<'_, f64>,
) -> f64 {
    let (m, n) = x.shape();
    let (mut ax, rest) = work.subrows_mut(0, m).split_at_col_mut(n);
    let mut xb = rest.subcols_mut(0, n);
    mul(ax.rb_mut(), Accum::Replace, a, x, 1.0);
    mul(xb.rb_mut(), Accum::Replace, x, b, 1.0);
    let [r, p, q, s] = residual_sums(ax.rb(), xb.rb(), c, (1.0, -1.0));
    relative(r, p.sqrt() + q.sqrt() + s.sqrt())
}

/// `sqrt(r2) / den`, guarded against a zero denominator.
fn relative(r2: f64, den: f64) -> f64 {
    r2.sqrt() / den.max(f64::MIN_POSITIVE)
}

/// The columns of the Sylvester solvers' workspace, in units of `m + n` (rows `max(m, n)`):
/// `M_A` and its squaring scratch (2m), `M_B` and its scratch (2n), and two m x n products (2n).
const SYLVESTER_WORK_COLS: usize = 4;

/// Bartels–Stewart for `AX + XB = C`: `F = U'CV`, `S Y + Y T = F`, `X = U Y V'`.
fn schur_sylvester(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Result<Mat<f64>, LqrError> {
    let sa = RealSchur::new(a)?;
    let sb = RealSchur::new(b)?;
    let mut f = sa.u.transpose() * c * &sb.u;
    quasi_triangular(
        Left::Upper(sa.t.as_ref()),
        sb.t.as_ref(),
        Kind::Sylvester,
        f.as_mut(),
    )
    .map_err(|e| e.into_error(Equation::Sylvester, &sa.t, &sb.t))?;
    Ok(&sa.u * &f * sb.u.transpose())
}

/// Smith doubling for `AX + XB = C` when the spectra of `A` and `B` lie in the same open half
/// plane (Smith 1968; the single-shift ADI iteration, doubled). For the right half plane,
/// `(A + γI) X (B + γI) - (A - γI) X (B - γI) = 2γ C` gives
/// `X = Σ_k M_A^k X_0 M_B^k` with `M_A = (A + γI)^{-1}(A - γI)`,
/// `M_B = (B - γI)(B + γI)^{-1}`, `X_0 = 2γ (A + γI)^{-1} C (B + γI)^{-1}`, whose `2^k`
/// terms `X += M_A X M_B, M_A <- M_A², M_B <- M_B²` sums in `k` steps: it converges like
/// `ρ^{2^k}`, `ρ = max |(λ - γ)/(λ + γ)| < 1`. The left half plane is the same equation for
/// `-A, -B, -C`. `γ` is the geometric mean of the eigenvalue moduli of both (`|det A|`,
/// `|det B|`, as [`cayley_shift`] for one matrix). Tries the right half plane, then the left;
/// [`LqrError::NoConvergence`] when neither converges (mixed spectra), so that
/// [`Method::Auto`] falls back to Bartels–Stewart after a few GEMMs.
fn smith_sylvester(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    mut x: MatMut<'_, f64>,
    work: MatMut<'_, f64>,
) -> Result<usize, LqrError> {
    let (m, n) = (a.nrows(), b.nrows());
    let (wm, rest) = work.split_at_col_mut(2 * m);
    let (wn, wmn) = rest.split_at_col_mut(2 * n);
    let (mut ma, mut sa) = wm.subrows_mut(0, m).split_at_col_mut(m);
    let (mut mb, mut sb) = wn.subrows_mut(0, n).split_at_col_mut(n);
    let (mut xm, rest) = wmn.subrows_mut(0, m).split_at_col_mut(n);
    let mut t = rest.subcols_mut(0, n);
    let (mut lu_a, mut lu_b) = (Lu::new(m), Lu::new(n));
    let mut mem = MemBuffer::new(StackReq::any_of(&[Lu::scratch(m), Lu::scratch(n)]));
    let stack = MemStack::new(&mut mem);
    lu_a.lu.copy_from(a);
    lu_b.lu.copy_from(b);
    let ln_abs_det = match (
        lu_a.factor(Operand::A, stack),
        lu_b.factor(Operand::B, stack),
    ) {
        (Ok(()), Ok(())) => Some(lu_a.ln_abs_det() + lu_b.ln_abs_det()),
        _ => None,
    };
    let scale = (fro2(a) + fro2(b)).sqrt();
    let gamma = cayley_shift(m + n, scale, ln_abs_det);
    let mut last = LqrError::NoConvergence {
        iterations: 0,
        residual: f64::NAN,
    };
    for sign in [1.0, -1.0] {
        // w <- W = (sX + γI)^{-1}; false when singular
        let inverse =
            |lu: &mut Lu, x: MatRef<'_, f64>, w: MatMut<'_, f64>, stack: &mut MemStack| {
                lu.lu.copy_from(x);
                scale_shift(lu.lu.as_mut(), sign, gamma);
                let ok = lu.factor(Operand::ShiftedIterate, stack).is_ok();
                if ok {
                    lu.inverse(w, false, stack);
                }
                ok
            };
        if !(inverse(&mut lu_a, a, ma.rb_mut(), stack) && inverse(&mut lu_b, b, mb.rb_mut(), stack))
        {
            continue;
        }
        // X_0 = 2γ s Wa (C Wb)
        mul(xm.rb_mut(), Accum::Replace, c, mb.rb(), 1.0);
        mul(
            x.rb_mut(),
            Accum::Replace,
            ma.rb(),
            xm.rb(),
            2.0 * gamma * sign,
        );
        // M_A = I - 2γ Wa, M_B = I - 2γ Wb (from (sA - γI) = (sA + γI) - 2γI)
        scale_shift(ma.rb_mut(), -2.0 * gamma, 1.0);
        scale_shift(mb.rb_mut(), -2.0 * gamma, 1.0);
        match smith_sylvester_doubling(
            x.rb_mut(),
            (ma.rb_mut(), sa.rb_mut()),
            (mb.rb_mut(), sb.rb_mut()),
            (xm.rb_mut(), t.rb_mut()),
        ) {
            Ok(k) => return Ok(k),
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// The doubling of [`smith_sylvester`]: `X += M_A X M_B`, `M_A <- M_A²`, `M_B <- M_B²` until
/// the tail is below rounding by the bound of [`tail_below_rounding`] with
/// `mu = |M_A|_F |M_B|_F` (the tail is `T = M_A (inc + T) M_B` here), tested before the
/// squarings so that the last step skips them, or the last increment is below `1e-17 |X|_F`;
/// [`LqrError::NoConvergence`] when the norms grow past `1e30` or after [`SMITH_STEPS`].
/// Each `M` comes with its squaring scratch (swapped with it), and `xm`, `t` are m x n scratch.
fn smith_sylvester_doubling<'a, 'b>(
    mut x: MatMut<'_, f64>,
    (mut ma, mut sa): (MatMut<'a, f64>, MatMut<'a, f64>),
    (mut mb, mut sb): (MatMut<'b, f64>, MatMut<'b, f64>),
    (mut xm, mut t): (MatMut<'_, f64>, MatMut<'_, f64>),
) -> Result<usize, LqrError> {
    let no_convergence = |iterations| LqrError::NoConvergence {
        iterations,
        residual: f64::NAN,
    };
    let (m, n) = x.shape();
    let order = m.max(n);
    // f32 scratch for the last step and squarings: M_A and a product (m x m), M_B and a
    // product (n x n), X and X M_B (m x n)
    let mut single: Option<Mat<f32>> = None;
    let single_work = || Mat::zeros(order, 2 * m + 4 * n);
    let mut mu = fro(ma.rb()) * fro(mb.rb());
    let xn = fro(x.rb());
    if tail_below_rounding(mu, xn, xn) {
        return Ok(0);
    }
    for k in 0..SMITH_STEPS {
        if !mu.is_finite() || mu > 1e30 {
            return Err(no_convergence(k));
        }
        // t <- M_A X M_B, in f32 when that rounding is below a quarter ulp of X
        if single_suffices(mu, order) {
            let w = single.get_or_insert_with(single_work);
            let (wm, rest) = w.as_mut().split_at_col_mut(2 * m);
            let (wn, wmn) = rest.split_at_col_mut(2 * n);
            let mut ma32 = wm.subrows_mut(0, m).subcols_mut(0, m);
            let mut mb32 = wn.subrows_mut(0, n).subcols_mut(0, n);
            let (mut x32, mut p32) = wmn.subrows_mut(0, m).split_at_col_mut(n);
            narrow(ma32.rb_mut(), ma.rb());
            narrow(mb32.rb_mut(), mb.rb());
            narrow(x32.rb_mut(), x.rb());
            mul(p32.rb_mut(), Accum::Replace, x32.rb(), mb32.rb(), 1.0);
            mul(x32.rb_mut(), Accum::Replace, ma32.rb(), p32.rb(), 1.0);
            widen(t.rb_mut(), x32.rb());
        } else {
            mul(xm.rb_mut(), Accum::Replace, x.rb(), mb.rb(), 1.0);
            mul(t.rb_mut(), Accum::Replace, ma.rb(), xm.rb(), 1.0);
        }
        let (inc2, xn2) = add_with_norms(x.rb_mut(), t.rb());
        let (inc, xn) = (inc2.sqrt(), xn2.sqrt());
        if !xn.is_finite() {
            return Err(no_convergence(k + 1));
        }
        if tail_below_rounding(mu, inc, xn) || inc <= 1e-17 * xn {
            return Ok(k + 1);
        }
        if single_suffices(mu * mu, order) {
            // the next step is the f32 one (|M_A²|_F |M_B²|_F <= mu²)
            let w = single.get_or_insert_with(single_work);
            let (wm, rest) = w.as_mut().split_at_col_mut(2 * m);
            let wn = rest.subcols_mut(0, 2 * n);
            let (mut a32, mut pa32) = wm.subrows_mut(0, m).split_at_col_mut(m);
            let (mut b32, mut pb32) = wn.subrows_mut(0, n).split_at_col_mut(n);
            narrow(a32.rb_mut(), ma.rb());
            narrow(b32.rb_mut(), mb.rb());
            mul(pa32.rb_mut(), Accum::Replace, a32.rb(), a32.rb(), 1.0);
            mul(pb32.rb_mut(), Accum::Replace, b32.rb(), b32.rb(), 1.0);
            widen(ma.rb_mut(), pa32.rb());
            widen(mb.rb_mut(), pb32.rb());
        } else {
            square(&mut ma, &mut sa);
            square(&mut mb, &mut sb);
        }
        mu = fro(ma.rb()) * fro(mb.rb());
    }
    Err(no_convergence(SMITH_STEPS))
}

/// The relative residual of `X` (module docs), the products in `work` (at least n x 2n) and
/// all norms in one pass over them. With `symmetric` (`Q` and `X` exactly symmetric) it takes
/// one GEMM instead of two: `XA = (A'X)'` (continuous), and `A'XA` as the lower triangle of
/// `(A'X)A` (discrete), and reads lower triangles only.
fn lyapunov_residual(
    eq: Time,
    a: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
    symmetric: bool,
    work: MatMut<'_, f64>,
) -> f64 {
    let n = a.nrows();
    let (mut atx, rest) = work.split_at_col_mut(n);
    let mut t = rest.subcols_mut(0, n);
    mul(atx.rb_mut(), Accum::Replace, a.transpose(), x, 1.0);
    // a symmetric sum's squared norm from its diagonal and strict lower triangle
    let sym = |[d, l]: [f64; 2]| d + 2.0 * l;
    match (eq, symmetric) {
        (Time::Continuous, true) => {
            // the residual A'X + (A'X)' + Q is symmetric: its lower triangle
            t.copy_from(atx.rb().transpose());
            let [r, p, pt, qq] = residual_sums_lower(atx.rb(), t.rb(), q, (1.0, 1.0));
            // |A'X|_F² = its lower triangle plus its strict upper one (t's strict lower)
            let atx_fro = (p[0] + p[1] + pt[1]).sqrt();
            relative(sym(r), 2.0 * atx_fro + sym(qq).sqrt())
        }
        (Time::Continuous, false) => {
            mul(t.rb_mut(), Accum::Replace, x, a, 1.0);
            let [r, p, xa, qq] = residual_sums(atx.rb(), t.rb(), q, (1.0, 1.0));
            relative(r, p.sqrt() + xa.sqrt() + qq.sqrt())
        }
        (Time::Discrete, true) => {
            mul_lower(t.rb_mut(), atx.rb(), a, 1.0);
            let [r, p, xx, qq] = residual_sums_lower(t.rb(), x, q, (-1.0, 1.0));
            relative(sym(r), sym(p).sqrt() + sym(xx).sqrt() + sym(qq).sqrt())
        }
        (Time::Discrete, false) => {
            mul(t.rb_mut(), Accum::Replace, atx.rb(), a, 1.0);
            let [r, p, xx, qq] = residual_sums(t.rb(), x, q, (-1.0, 1.0));
            relative(r, p.sqrt() + xx.sqrt() + qq.sqrt())
        }
    }
}

/// The Cayley shift `γ` of a continuous Smith iteration on `A` (`M = (A + γI)(A - γI)^{-1}`
/// maps the open left half plane into the unit disc, and Smith converges like ρ(M)^{2^k},
/// ρ(M) = max |(λ + γ) / (λ - γ)| over the eigenvalues λ of `A`): `|det A|^{1/n}`, the
/// geometric mean of their moduli, balances the fastest and the slowest pole (6-8 Smith
/// steps on the Riccati peer's systems instead of 10-12 with the RMS `|A|_F / sqrt(n)`, which
/// stays the fallback when `A` is singular or the mean is far off). `ln_abs_det` is
/// `ln |det A|` when a factorisation gave it.
pub(crate) fn cayley_shift(n: usize, a_fro: f64, ln_abs_det: Option<f64>) -> f64 {
    let rms = (a_fro / (n.max(1) as f64).sqrt()).max(f64::MIN_POSITIVE.sqrt());
    match ln_abs_det.map(|l| (l / n.max(1) as f64).exp()) {
        Some(g) if g.is_finite() && g >= 1e-3 * rms && g <= rms => g,
        _ => rms,
    }
}

/// The omitted tail of a Smith sum is below rounding once it is below half an ulp of `|X|`
/// (the sum itself carries rounding errors of that size).
const SMITH_TAIL: f64 = 0.5 * f64::EPSILON;

/// Whether the tail `T` of a Smith sum is below rounding after a step with iteration matrix
/// `M_k` (`mu = |M_k|_F² >= |M_k|_2²`) and increment norm `inc` (for the step before the
/// first, `|X_0|`). With `t_i` the sum's terms, step `k` adds `inc_k = Σ_{2^k <= i < 2^{k+1}}
/// t_i` and leaves `T = Σ_{i >= 2^{k+1}} t_i = M_k'(inc_k + T)M_k`, so
/// `|T| <= mu (|inc_k| + |T|)`, i.e. `|T| <= mu |inc_k| / (1 - mu)` for `mu < 1`: a bound
/// known before `M_k` is squared, so the last step skips that squaring, and one that uses
/// the increment actually added (the old test `|M_{k+1}|_F² |X|` was loose by the
/// non-normality and needed the squaring first, and on the seeded Stein system at n = 256 cost
/// one more step).
fn tail_below_rounding(mu: f64, inc: f64, scale: f64) -> bool {
    mu < 1.0 && mu * inc <= SMITH_TAIL * (1.0 - mu) * scale
}

/// Whether a Smith step whose increment is bounded by `mu |X|_F` (`mu = |M_k|_F²`, resp.
/// `|M_A|_F |M_B|_F`; or a squaring whose next step is, for `mu²`) may run in single
/// precision: rounding the three factors to f32 and the two products of inner dimension
/// `order` there err by at most about `(2 order + 3) u mu |X|_F` (`u = 2^-24`), which this
/// keeps below a quarter of an f64 ulp of `|X|_F` (`mu <= 3.5e-12` at order 64). Such a step
/// is the last: the tail after it is below `mu² |X|_F`. f32 products take half the time of
/// f64 ones (faer, 64 x 64: 6.0 / 12.5 µs), but below [`SINGLE_FROM`] the conversions and the
/// scratch cost more than they save.
fn single_suffices(mu: f64, order: usize) -> bool {
    let u = f64::from(f32::EPSILON) / 2.0;
    order >= SINGLE_FROM && mu * (2 * order + 3) as f64 * u <= 0.25 * f64::EPSILON
}

/// The smallest order whose last Smith step may run in f32 ([`single_suffices`]; CPU time
/// per solve of the seeded systems, continuous / discrete / Sylvester: n = 4 2.3 / 2.2 / 3.3
/// -> 2.4 / 2.5 / 3.8 µs with it, n = 16 and 32 unchanged, n = 64 290 / 283 / 440 -> 283 /
/// 273 / 439 µs).
const SINGLE_FROM: usize = 64;

/// Smith's doubling on `x` = X_0 and `mt` = M': `X += M'XM`, `M' <- M'M'`, until the sum
/// `X = sum_k (M')^k X_0 M^k` is complete to rounding: the tail bound of
/// [`tail_below_rounding`] below `SMITH_TAIL max(scale, |X|_F)` (`scale` > 0 when X only
/// corrects a larger matrix, as the Newton step of the Riccati solvers does), or an increment
/// below `1e-17 |X|_F` (for an `M` so non-normal that `|M_k|_F >= 1` still). Gives up with
/// [`LqrError::NoConvergence`] when `|M_k|` grows instead (the equation's `A` is not stable) or
/// after `max_steps`. With `symmetric` (`X_0` exactly symmetric), each `M'XM` is computed as its
/// lower triangle only (`XM` in full, then half of `M'(XM)`: three instead of four n³ flops)
/// and `X` stays exactly symmetric. `t1`, `t2` are n x n scratch; returns the steps taken.
pub(crate) fn smith_doubling<'a>(
    mut x: MatMut<'_, f64>,
    mut mt: MatMut<'a, f64>,
    mut t1: MatMut<'a, f64>,
    mut t2: MatMut<'_, f64>,
    scale: f64,
    symmetric: bool,
    max_steps: usize,
) -> Result<usize, LqrError> {
    let no_convergence = |iterations| LqrError::NoConvergence {
        iterations,
        residual: f64::NAN,
    };
    let n = x.nrows();
    // f32 scratch (M, X, a product) for the last step, allocated when it comes
    let mut single: Option<Mat<f32>> = None;
    let mut xn = fro(x.rb());
    let mut mu = fro2(mt.rb());
    if tail_below_rounding(mu, xn, scale.max(xn)) {
        return Ok(0);
    }
    for k in 0..max_steps {
        if !mu.is_finite() || mu > 1e30 {
            return Err(no_convergence(k));
        }
        // t2 <- M'XM (its lower triangle if symmetric), in f32 when that rounding is below a
        // quarter ulp of X
        if single_suffices(mu, n) {
            let w = single.get_or_insert_with(|| Mat::zeros(n, 3 * n));
            let (mut m32, rest) = w.as_mut().split_at_col_mut(n);
            let (mut x32, mut p32) = rest.split_at_col_mut(n);
            narrow(m32.rb_mut(), mt.rb());
            narrow(x32.rb_mut(), x.rb());
            mul(
                p32.rb_mut(),
                Accum::Replace,
                x32.rb(),
                m32.rb().transpose(),
                1.0,
            );
            if symmetric {
                mul_lower(x32.rb_mut(), m32.rb(), p32.rb(), 1.0);
            } else {
                mul(x32.rb_mut(), Accum::Replace, m32.rb(), p32.rb(), 1.0);
            }
            widen(t2.rb_mut(), x32.rb());
        } else {
            mul(
                t1.rb_mut(),
                Accum::Replace,
                x.rb(),
                mt.rb().transpose(),
                1.0,
            );
            if symmetric {
                mul_lower(t2.rb_mut(), mt.rb(), t1.rb(), 1.0);
            } else {
                mul(t2.rb_mut(), Accum::Replace, mt.rb(), t1.rb(), 1.0);
            }
        }
        let (inc2, xn2) = if symmetric {
            let sums = add_lower_with_norms(x.rb_mut(), t2.rb());
            mirror_lower(x.rb_mut());
            sums
        } else {
            add_with_norms(x.rb_mut(), t2.rb())
        };
        let inc = inc2.sqrt();
        xn = xn2.sqrt();
        if !xn.is_finite() {
            return Err(no_convergence(k + 1));
        }
        if tail_below_rounding(mu, inc, scale.max(xn)) || inc <= 1e-17 * xn {
            return Ok(k + 1);
        }
        if single_suffices(mu * mu, n) {
            // the next step is the f32 one (|M_{k+1}|_F² <= mu²), whose M may be rounded too
            let w = single.get_or_insert_with(|| Mat::zeros(n, 3 * n));
            let (mut m32, rest) = w.as_mut().split_at_col_mut(n);
            let mut p32 = rest.subcols_mut(0, n);
            narrow(m32.rb_mut(), mt.rb());
            mul(p32.rb_mut(), Accum::Replace, m32.rb(), m32.rb(), 1.0);
            widen(mt.rb_mut(), p32.rb());
        } else {
            square(&mut mt, &mut t1);
        }
        mu = fro2(mt.rb());
    }
    Err(no_convergence(max_steps))
}

/// Smith doubling for [`solve_lyapunov`] into `x`: `M = A` (discrete) or the Cayley transform
/// of `A` with `X_0 = 2γ W'QW`, `W = (A - γI)^{-1}` (continuous); `symmetric`: `Q` is exactly
/// symmetric, and so is every iterate (one triangle of each congruence). `work` (n x 3n)
/// holds `M'` and the two scratch matrices. Returns the steps, or [`LqrError::NoConvergence`]
/// when `A` is not stable enough for it.
fn smith(
    eq: Time,
    a: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    symmetric: bool,
    mut x: MatMut<'_, f64>,
    work: MatMut<'_, f64>,
) -> Result<usize, LqrError> {
    let n = a.nrows();
    let (mut mt, rest) = work.split_at_col_mut(n);
    let (mut t1, t2) = rest.split_at_col_mut(n);
    match eq {
        Time::Discrete => {
            mt.copy_from(a.transpose());
            x.copy_from(q);
        }
        Time::Continuous => {
            let mut lu = Lu::new(n);
            let mut mem = MemBuffer::new(Lu::scratch(n));
            let stack = MemStack::new(&mut mem);
            // A - γI singular: A has the eigenvalue γ > 0, not stable
            let gamma = cayley_factor(a, &mut lu, stack).ok_or(LqrError::NoConvergence {
                iterations: 0,
                residual: f64::NAN,
            })?;
            // mt <- W' = (A - γI)^{-T}
            lu.inverse(mt.rb_mut(), true, stack);
            // X_0 = 2γ W'(QW)
            mul(t1.rb_mut(), Accum::Replace, q, mt.rb().transpose(), 1.0);
            if symmetric {
                mul_lower(x.rb_mut(), mt.rb(), t1.rb(), 2.0 * gamma);
                mirror_lower(x.rb_mut());
            } else {
                mul(x.rb_mut(), Accum::Replace, mt.rb(), t1.rb(), 2.0 * gamma);
            }
            // M' = I + 2γW'
            scale_shift(mt.rb_mut(), 2.0 * gamma, 1.0);
        }
    }
    smith_doubling(x, mt, t1, t2, 0.0, symmetric, SMITH_STEPS)
}

/// The Cayley shift `γ` of a continuous Smith iteration on `A` ([`cayley_shift`], from the
/// determinant of an LU of `A`) with `A - γI` factored in `lu`; `None` when that is singular.
fn cayley_factor(a: MatRef<'_, f64>, lu: &mut Lu, stack: &mut MemStack) -> Option<f64> {
    lu.lu.copy_from(a);
    let ln_abs_det = lu.factor(Operand::A, stack).ok().map(|()| lu.ln_abs_det());
    let gamma = cayley_shift(a.nrows(), fro(a), ln_abs_det);
    lu.lu.copy_from(a);
    shift_diag(lu.lu.as_mut(), -gamma);
    lu.factor(Operand::ShiftedA, stack).ok().map(|()| gamma)
}

/// Smith's iteration for one `A` and many right-hand sides (the condition estimate of
/// `riccati` solves 15-20 equations with one closed loop): the Cayley factor and the squares
/// `M^{2^k}` are computed once, so a solve is the start and two GEMMs a step, where
/// [`continuous`] / [`discrete`] also factor, invert, square and take the residual every time.
/// A solve of the transposed equation (`A` replaced by `A'`) reads the same squares
/// transposed: the Cayley transform of `A'` is `M'` (`(A - γI)^{-1}` and `A + γI` commute).
pub(crate) struct SmithPowers {
    /// `2γ` and `V = (A - γI)^{-1}` of the continuous start `X_0 = 2γ V'QV`; `None` for the
    /// discrete equation (`X_0 = Q`).
    start: Option<(f64, Mat<f64>)>,
    /// `M^{2^k}`, `k = 0, 1, ..`, while `|M^{2^k}|_F² > 1e-14` (the sum's tail after them is
    /// below `1e-14 |X|`, far below what an estimate needs).
    powers: Vec<Mat<f64>>,
}

impl SmithPowers {
    /// The squares for `A'X + XA + Q = 0`; `None` unless Smith converges (`A` stable, within
    /// [`SMITH_STEPS`] squarings).
    pub(crate) fn continuous(a: MatRef<'_, f64>) -> Option<Self> {
        let n = a.nrows();
        let mut lu = Lu::new(n);
        let mut mem = MemBuffer::new(Lu::scratch(n));
        let stack = MemStack::new(&mut mem);
        let gamma = cayley_factor(a, &mut lu, stack)?;
        let mut v = Mat::zeros(n, n);
        lu.inverse(v.as_mut(), false, stack);
        // M = (A + γI) V = I + 2γ V
        let mut m = v.clone();
        scale_shift(m.as_mut(), 2.0 * gamma, 1.0);
        Self::squares(m).map(|powers| Self {
            start: Some((2.0 * gamma, v)),
            powers,
        })
    }

    /// The squares for `A'XA - X + Q = 0`; `None` unless Smith converges.
    pub(crate) fn discrete(a: MatRef<'_, f64>) -> Option<Self> {
        Self::squares(a.to_owned()).map(|powers| Self {
            start: None,
            powers,
        })
    }

    /// `M, M², M⁴, ..` until the square's `|.|_F²` is below `1e-14`; `None` when the norms
    /// grow past `1e30` or after [`SMITH_STEPS`] squarings.
    fn squares(mut m: Mat<f64>) -> Option<Vec<Mat<f64>>> {
        let mut powers = Vec::new();
        let mut tmp = Mat::zeros(m.nrows(), m.ncols());
        for _ in 0..SMITH_STEPS {
            let mu = fro2(m.as_ref());
            if !mu.is_finite() || mu > 1e30 {
                return None;
            }
            if mu <= 1e-14 {
                return Some(powers);
            }
            powers.push(m.clone());
            square(&mut m, &mut tmp);
        }
        None
    }

    /// The solution of the equation for `A` (or with `transpose` for `A'`) with right-hand
    /// side `q` (any square matrix).
    pub(crate) fn solve(&self, q: MatRef<'_, f64>, transpose: bool) -> Mat<f64> {
        let n = q.nrows();
        fn op(m: &Mat<f64>, transpose: bool) -> MatRef<'_, f64> {
            if transpose { m.transpose() } else { m.as_ref() }
        }
        // a step adds op(M)' X op(M)
        let mut x = match &self.start {
            None => q.to_owned(),
            Some((scale, v)) => {
                let vq = op(v, transpose);
                let mut t = Mat::zeros(n, n);
                let mut x = Mat::zeros(n, n);
                mul(t.as_mut(), Accum::Replace, q, vq, 1.0);
                mul(
                    x.as_mut(),
                    Accum::Replace,
                    vq.transpose(),
                    t.as_ref(),
                    *scale,
                );
                x
            }
        };
        let mut t = Mat::zeros(n, n);
        let mut inc = Mat::zeros(n, n);
        for m in &self.powers {
            let mm = op(m, transpose);
            mul(t.as_mut(), Accum::Replace, x.as_ref(), mm, 1.0);
            mul(
                inc.as_mut(),
                Accum::Replace,
                mm.transpose(),
                t.as_ref(),
                1.0,
            );
            x += &inc;
        }
        x
    }
}

fn schur_lyapunov(eq: Time, a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, LqrError> {
    let s = RealSchur::new(a)?;
    // F = -U'QU ; T'Y + YT = F (continuous) or T'YT - Y = F (discrete) ; X = U Y U'
    let mut f = s.u.transpose() * q * &s.u;
    for j in 0..f.ncols() {
        for v in f.col_as_slice_mut(j) {
            *v = -*v;
        }
    }
    let kind = match eq {
        Time::Continuous => Kind::Sylvester,
        Time::Discrete => Kind::Stein,
    };
    quasi_triangular(
        Left::Transposed(s.t.as_ref()),
        s.t.as_ref(),
        kind,
        f.as_mut(),
    )
    .map_err(|e| e.into_error(eq.equation(), &s.t, &s.t))?;
    Ok(&s.u * &f * s.u.transpose())
}

/// The left factor of a quasi-triangular equation.
#[derive(Clone, Copy)]
enum Left<'a> {
    /// `S` upper quasi-triangular, used as is.
    Upper(MatRef<'a, f64>),
    /// `T'` for `T` upper quasi-triangular (lower quasi-triangular).
    Transposed(MatRef<'a, f64>),
}

impl Left<'_> {
    fn mat(&self) -> MatRef<'_, f64> {
        match self {
            Left::Upper(s) | Left::Transposed(s) => *s,
        }
    }
}

/// Which quasi-triangular equation.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `L Y + Y T = F`.
    Sylvester,
    /// `L Y T - Y = F` (with `L = T'`).
    Stein,
}

/// A singular diagonal subproblem: the blocks `(start, size)` of the left and right factor.
struct SingularBlock {
    left: (usize, usize),
    right: (usize, usize),
}

impl SingularBlock {
    fn into_error(self, equation: Equation, left: &Mat<f64>, right: &Mat<f64>) -> LqrError {
        let (re_i, im_i) = block_eigenvalue(left.as_ref(), self.left);
        let (re_j, im_j) = block_eigenvalue(right.as_ref(), self.right);
        LqrError::SingularEquation {
            equation,
            lambda: (re_i, im_i),
            mu: (re_j, im_j),
        }
    }
}

/// Solves `L Y + Y T = F` or `L Y T - Y = F` in place in `f` (`Y` overwrites `F`), `T` upper
/// quasi-triangular, `L` upper quasi-triangular or the transpose of one: column blocks of `T`
/// left to right, and within each the row blocks of `L` in the order its triangle allows, each a
/// Kronecker system of at most 4 unknowns.
fn quasi_triangular(
    left: Left<'_>,
    t: MatRef<'_, f64>,
    kind: Kind,
    mut f: MatMut<'_, f64>,
) -> Result<(), SingularBlock> {
    let l = left.mat();
    let m = l.nrows();
    let lb = blocks(l);
    let tb = blocks(t);
    let scale = max_abs(l).max(max_abs(t)).max(f64::MIN_POSITIVE);
    // A pivot below this makes the equation singular to working precision.
    let tiny = f64::EPSILON
        * match kind {
            Kind::Sylvester => scale,
            Kind::Stein => scale * scale.max(1.0),
        };
    let mut w = Mat::<f64>::zeros(m, 2);
    for &(c, bk) in &tb {
        // Coupling to the solved columns: Y_{<c} T_{<c, k}
        if c > 0 {
            let (solved, rest) = f.rb_mut().split_at_col_mut(c);
            let fk = rest.subcols_mut(0, bk);
            let tk = t.submatrix(0, c, c, bk);
            match kind {
                Kind::Sylvester => matmul(fk, Accum::Add, solved.rb(), tk, -1.0, PAR),
                Kind::Stein => {
                    let mut wk = w.as_mut().subcols_mut(0, bk);
                    matmul(wk.rb_mut(), Accum::Replace, solved.rb(), tk, 1.0, PAR);
                    matmul(fk, Accum::Add, l.transpose(), wk.rb(), -1.0, PAR);
                }
            }
        }
        let tkk = [
            [t[(c, c)], if bk == 2 { t[(c, c + 1)] } else { 0.0 }],
            [
                if bk == 2 { t[(c + 1, c)] } else { 0.0 },
                if bk == 2 { t[(c + 1, c + 1)] } else { 0.0 },
            ],
        ];
        match left {
            Left::Transposed(_) => {
                // forward: rows r use (L)_{r, <r} y_{<r} = (T_{<r, r})' y_{<r}
                for &(r, bi) in &lb {
                    let mut acc = [[0.0; 2]; 2];
                    for (ii, row) in acc.iter_mut().enumerate().take(bi) {
                        let tc = &l
                            .col(r + ii)
                            .try_as_col_major()
                            .expect("contiguous")
                            .as_slice()[..r];
                        for (jj, v) in row.iter_mut().enumerate().take(bk) {
                            let yc = &f
                                .rb()
                                .col(c + jj)
                                .try_as_col_major()
                                .expect("contiguous")
                                .as_slice()[..r];
                            *v = dot(tc, yc);
                        }
                    }
                    let mut rhs = [[0.0; 2]; 2];
                    for ii in 0..bi {
                        for jj in 0..bk {
                            let coupling = match kind {
                                Kind::Sylvester => acc[ii][jj],
                                Kind::Stein => (0..bk).map(|p| acc[ii][p] * tkk[p][jj]).sum(),
                            };
                            rhs[ii][jj] = f[(r + ii, c + jj)] - coupling;
                        }
                    }
                    let lii = [
                        [l[(r, r)], if bi == 2 { l[(r + 1, r)] } else { 0.0 }],
                        [
                            if bi == 2 { l[(r, r + 1)] } else { 0.0 },
                            if bi == 2 { l[(r + 1, r + 1)] } else { 0.0 },
                        ],
                    ];
                    let y =
                        small_solve(kind, &lii, bi, &tkk, bk, &rhs, tiny).ok_or(SingularBlock {
                            left: (r, bi),
                            right: (c, bk),
                        })?;
                    for ii in 0..bi {
                        for jj in 0..bk {
                            f[(r + ii, c + jj)] = y[ii][jj];
                        }
                    }
                }
            }
            Left::Upper(_) => {
                // backward, right-looking: after y_r, F_{<r} -= S_{<r, r} y_r
                for &(r, bi) in lb.iter().rev() {
                    let mut rhs = [[0.0; 2]; 2];
                    for (ii, row) in rhs.iter_mut().enumerate().take(bi) {
                        for (jj, v) in row.iter_mut().enumerate().take(bk) {
                            *v = f[(r + ii, c + jj)];
                        }
                    }
                    let sii = [
                        [l[(r, r)], if bi == 2 { l[(r, r + 1)] } else { 0.0 }],
                        [
                            if bi == 2 { l[(r + 1, r)] } else { 0.0 },
                            if bi == 2 { l[(r + 1, r + 1)] } else { 0.0 },
                        ],
                    ];
                    let y =
                        small_solve(kind, &sii, bi, &tkk, bk, &rhs, tiny).ok_or(SingularBlock {
                            left: (r, bi),
                            right: (c, bk),
                        })?;
                    for jj in 0..bk {
                        let fc = f
                            .rb_mut()
                            .col_mut(c + jj)
                            .try_as_col_major_mut()
                            .expect("contiguous");
                        let fc = &mut fc.as_slice_mut()[..r + bi];
                        for ii in 0..bi {
                            fc[r + ii] = y[ii][jj];
                            let s = l
                                .col(r + ii)
                                .try_as_col_major()
                                .expect("contiguous")
                                .as_slice();
                            for (x, &sv) in fc[..r].iter_mut().zip(&s[..r]) {
                                *x -= sv * y[ii][jj];
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let mut cx = x.chunks_exact(4);
    let mut cy = y.chunks_exact(4);
    for (a, b) in (&mut cx).zip(&mut cy) {
        for p in 0..4 {
            acc[p] += a[p] * b[p];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (a, b) in cx.remainder().iter().zip(cy.remainder()) {
        s += a * b;
    }
    s
}

fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s = s.max(m[(i, j)].abs());
        }
    }
    s
}

/// The diagonal subproblem `A y + y B = rhs` (Sylvester) or `A y B - y = rhs` (Stein) with
/// `A` `p x p`, `B` `q x q`, `p, q <= 2`, as one Kronecker system of `p q` unknowns by Gaussian
/// elimination with complete pivoting; `None` if a pivot is below `tiny`.
pub(crate) fn small_solve(
    kind: Kind,
    a: &[[f64; 2]; 2],
    p: usize,
    b: &[[f64; 2]; 2],
    q: usize,
    rhs: &[[f64; 2]; 2],
    tiny: f64,
) -> Option<[[f64; 2]; 2]> {
    let nu = p * q;
    // unknown index of y[r][c]: r + p c
    let mut k = [[0.0; 4]; 4];
    let mut v = [0.0; 4];
    for c in 0..q {
        for r in 0..p {
            let row = r + p * c;
            v[row] = rhs[r][c];
            for c2 in 0..q {
                for r2 in 0..p {
                    let col = r2 + p * c2;
                    k[row][col] = match kind {
                        // (A y)[r][c] = Σ A[r][r2] y[r2][c] ; (y B)[r][c] = Σ y[r][c2] B[c2][c]
                        Kind::Sylvester => {
                            (if c == c2 { a[r][r2] } else { 0.0 })
                                + (if r == r2 { b[c2][c] } else { 0.0 })
                        }
                        // (A y B)[r][c] = Σ A[r][r2] y[r2][c2] B[c2][c]
                        Kind::Stein => a[r][r2] * b[c2][c] - if row == col { 1.0 } else { 0.0 },
                    };
                }
            }
        }
    }
    let mut perm = [0, 1, 2, 3];
    for s in 0..nu {
        let (mut pi, mut pj, mut best) = (s, s, -1.0);
        for (i, ki) in k.iter().enumerate().take(nu).skip(s) {
            for (j, &kij) in ki.iter().enumerate().take(nu).skip(s) {
                if kij.abs() > best {
                    (pi, pj, best) = (i, j, kij.abs());
                }
            }
        }
        if best.is_nan() || best < tiny {
            return None;
        }
        k.swap(s, pi);
        v.swap(s, pi);
        if pj != s {
            for row in k.iter_mut() {
                row.swap(s, pj);
            }
            perm.swap(s, pj);
        }
        for i in s + 1..nu {
            let fct = k[i][s] / k[s][s];
            for j in s..nu {
                k[i][j] -= fct * k[s][j];
            }
            v[i] -= fct * v[s];
        }
    }
    let mut z = [0.0; 4];
    for s in (0..nu).rev() {
        let mut acc = v[s];
        for j in s + 1..nu {
            acc -= k[s][j] * z[j];
        }
        z[s] = acc / k[s][s];
    }
    let mut y = [[0.0; 2]; 2];
    for s in 0..nu {
        let idx = perm[s];
        y[idx % p][idx / p] = z[s];
    }
    Some(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`SmithPowers`] solves the equation of `A` and, transposed, that of `A'` as the full
    /// solvers do (Bartels–Stewart, an independent route), with nonsymmetric right-hand sides.
    #[test]
    fn smith_powers_match_bartels_stewart() {
        let n = 7;
        let w = |i: usize, j: usize| (((i * 7 + j * 13 + 3) % 11) as f64 - 5.0) / 20.0;
        let c = Mat::from_fn(n, n, |i, j| w(j, i) + 0.3 * w(i + 1, j));
        for (eq, a) in [
            (
                Time::Continuous,
                Mat::from_fn(n, n, |i, j| w(i, j) - if i == j { 1.0 } else { 0.0 }),
            ),
            (Time::Discrete, Mat::from_fn(n, n, w)),
        ] {
            let powers = match eq {
                Time::Continuous => SmithPowers::continuous(a.as_ref()),
                Time::Discrete => SmithPowers::discrete(a.as_ref()),
            }
            .expect("stable");
            for transpose in [false, true] {
                let at = if transpose {
                    a.transpose().to_owned()
                } else {
                    a.clone()
                };
                let exact = schur_lyapunov(eq, at.as_ref(), c.as_ref()).expect("solves");
                let x = powers.solve(c.as_ref(), transpose);
                let err = fro((&x - &exact).as_ref()) / fro(exact.as_ref());
                assert!(err < 1e-13, "{eq:?} transpose {transpose}: {err:e}");
            }
        }
        // an unstable A has no Smith sum
        let unstable = Mat::from_fn(2, 2, |i, j| if i == j { 1.5 } else { 0.0 });
        assert!(SmithPowers::discrete(unstable.as_ref()).is_none());
        assert!(SmithPowers::continuous(unstable.as_ref()).is_none());
    }
}
