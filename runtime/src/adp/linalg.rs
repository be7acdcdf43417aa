//! Small dense kernels the ADP and HJB solvers share: the quadratic (Kronecker) basis, a
//! rank-revealing least-squares solver, stability and definiteness tests. The Lyapunov / Stein
//! solves of the policy iterations are [`mod@crate::lqr::lyapunov`]'s; the argument checks are the
//! crate's shared ones.

use faer::{Mat, MatRef};
use nalgebra::DMatrix;

use super::AdpError;
use crate::check::{check_finite, not_gt};
use crate::lqr::LqrError;
use crate::lqr::Operand;

pub use crate::check::is_positive_definite;

/// Number of weights of the quadratic basis in `q` variables: `q (q + 1) / 2`.
pub const fn quad_len(q: usize) -> usize {
    q * (q + 1) / 2
}

/// The quadratic Kronecker basis `zbar = (z_1^2, z_1 z_2, ..., z_1 z_q, z_2^2, ..., z_q^2)`
/// (upper triangle, row by row) written into `out` (length `q (q + 1) / 2`).
///
/// With the packing of [`pack_sym`], `z' M z = w' zbar` for a symmetric `M`.
pub fn quad_features(z: &[f64], out: &mut [f64]) {
    let q = z.len();
    let mut k = 0;
    for i in 0..q {
        for j in i..q {
            out[k] = z[i] * z[j];
            k += 1;
        }
    }
}

/// Packs a symmetric matrix into the weights of [`quad_features`]: `w = (M_11, 2 M_12, ...,
/// 2 M_1q, M_22, ...)`.
pub fn pack_sym(m: MatRef<'_, f64>, out: &mut [f64]) {
    let q = m.nrows();
    let mut k = 0;
    for i in 0..q {
        for j in i..q {
            out[k] = if i == j {
                m[(i, i)]
            } else {
                m[(i, j)] + m[(j, i)]
            };
            k += 1;
        }
    }
}

/// Unpacks weights of [`quad_features`] into the symmetric matrix they represent.
pub fn unpack_sym(w: &[f64], out: &mut Mat<f64>) {
    let q = out.nrows();
    let mut k = 0;
    for i in 0..q {
        for j in i..q {
            if i == j {
                out[(i, i)] = w[k];
            } else {
                out[(i, j)] = 0.5 * w[k];
                out[(j, i)] = 0.5 * w[k];
            }
            k += 1;
        }
    }
}

/// What a least-squares factorisation found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LsInfo {
    /// Equations used.
    pub rows: usize,
    /// Numerical rank (= number of unknowns when the solve succeeded).
    pub rank: usize,
    /// Reciprocal condition estimate `|R_nn| / |R_11|` of the pivoted QR factor.
    pub rcond: f64,
}

/// Least squares `min |A x - b|` by Householder QR with column pivoting (Businger & Golub
/// 1965, LAPACK's `dgeqp3` idea), with the numerical rank decided by
/// `|R_kk| > rank_tol |R_11|`. A rank-deficient problem is an error
/// ([`AdpError::RankDeficient`]), never a silent minimum-norm solution.
///
/// The workspace is sized once for at most `rows_cap` equations and `cols` unknowns; factoring
/// and solving allocate nothing. One factorisation serves many right-hand sides.
#[derive(Debug, Clone)]
pub struct LeastSquares {
    rows_cap: usize,
    cols: usize,
    rows: usize,
    rank_tol: f64,
    /// Column-major `rows_cap x cols`; after `factor`, R above the diagonal and the Householder
    /// vectors on and below it.
    a: Vec<f64>,
    r_diag: Vec<f64>,
    beta: Vec<f64>,
    perm: Vec<usize>,
    work: Vec<f64>,
    xt: Vec<f64>,
    factored: bool,
}

impl LeastSquares {
    /// A workspace for up to `rows_cap` equations in `cols` unknowns; columns whose pivot is
    /// below `rank_tol` times the first pivot make the problem rank deficient.
    pub fn new(rows_cap: usize, cols: usize, rank_tol: f64) -> Self {
        Self {
            rows_cap,
            cols,
            rows: 0,
            rank_tol,
            a: vec![0.0; rows_cap * cols],
            r_diag: vec![0.0; cols],
            beta: vec![0.0; cols],
            perm: (0..cols).collect(),
            work: vec![0.0; rows_cap],
            xt: vec![0.0; cols],
            factored: false,
        }
    }

    /// Maximum number of equations.
    pub fn rows_capacity(&self) -> usize {
        self.rows_cap
    }

    /// Number of unknowns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Writes equation `i` (its coefficients, length `cols`). Invalidates a factorisation.
    pub fn set_row(&mut self, i: usize, row: &[f64]) {
        for (j, v) in row.iter().enumerate().take(self.cols) {
            self.a[i + j * self.rows_cap] = *v;
        }
        self.factored = false;
    }

    /// Factors the first `rows` equations written by [`Self::set_row`].
    pub fn factor(&mut self, rows: usize) -> Result<LsInfo, AdpError> {
        let (ld, n) = (self.rows_cap, self.cols);
        let rows = rows.min(ld);
        self.rows = rows;
        self.factored = false;
        for j in 0..n {
            self.perm[j] = j;
        }
        check_finite(
            Operand::RegressionMatrix,
            MatRef::from_column_major_slice(&self.a[..], ld, n).subrows(0, rows),
        )?;
        let steps = rows.min(n);
        let mut rank = 0;
        let mut first = 0.0;
        let mut rcond = if n == 0 { 1.0 } else { 0.0 };
        for k in 0..steps {
            // pivot: the remaining column of largest norm (recomputed, no downdating)
            let (mut best, mut best_norm) = (k, -1.0);
            for j in k..n {
                let s: f64 = (k..rows).map(|i| self.a[i + j * ld].powi(2)).sum();
                if s > best_norm {
                    best = j;
                    best_norm = s;
                }
            }
            if best != k {
                for i in 0..rows {
                    self.a.swap(i + k * ld, i + best * ld);
                }
                self.perm.swap(k, best);
            }
            let norm = best_norm.sqrt();
            if k == 0 {
                first = norm;
            }
            if not_gt(norm, self.rank_tol * first) || norm == 0.0 {
                rcond = if first > 0.0 { norm / first } else { 0.0 };
                break;
            }
            let x0 = self.a[k + k * ld];
            let alpha = if x0 >= 0.0 { -norm } else { norm };
            self.a[k + k * ld] = x0 - alpha;
            let vtv: f64 = (k..rows).map(|i| self.a[i + k * ld].powi(2)).sum();
            let beta = if vtv > 0.0 { 2.0 / vtv } else { 0.0 };
            for j in k + 1..n {
                let s: f64 = (k..rows)
                    .map(|i| self.a[i + k * ld] * self.a[i + j * ld])
                    .sum();
                let f = beta * s;
                for i in k..rows {
                    self.a[i + j * ld] -= f * self.a[i + k * ld];
                }
            }
            self.r_diag[k] = alpha;
            self.beta[k] = beta;
            rank = k + 1;
            rcond = norm / first;
        }
        if rank < n {
            return Err(AdpError::RankDeficient {
                unknowns: n,
                rank,
                rows,
                rcond,
            });
        }
        self.factored = true;
        Ok(LsInfo { rows, rank, rcond })
    }

    /// Solves for `x` (length `cols`) with right-hand side `b` (length `rows`) and returns the
    /// residual norm `|A x - b|`. Requires a successful [`Self::factor`].
    pub fn solve(&mut self, b: &[f64], x: &mut [f64]) -> Result<f64, AdpError> {
        if !self.factored {
            return Err(LqrError::Singular {
                what: Operand::LeastSquaresUnfactored,
            }
            .into());
        }
        let (ld, n, rows) = (self.rows_cap, self.cols, self.rows);
        if b.len() < rows || x.len() < n {
            return Err(LqrError::DimensionMismatch {
                what: Operand::RegressionRhs,
                expected_rows: rows,
                expected_cols: 1,
                got_rows: b.len(),
                got_cols: 1,
            }
            .into());
        }
        self.work[..rows].copy_from_slice(&b[..rows]);
        for k in 0..n {
            let s: f64 = (k..rows).map(|i| self.a[i + k * ld] * self.work[i]).sum();
            let f = self.beta[k] * s;
            for i in k..rows {
                self.work[i] -= f * self.a[i + k * ld];
            }
        }
        for k in (0..n).rev() {
            let mut s = self.work[k];
            for j in k + 1..n {
                s -= self.a[k + j * ld] * self.xt[j];
            }
            self.xt[k] = s / self.r_diag[k];
        }
        for k in 0..n {
            x[self.perm[k]] = self.xt[k];
        }
        let res = self.work[n..rows].iter().map(|v| v * v).sum::<f64>().sqrt();
        if x[..n].iter().any(|v| !v.is_finite()) {
            return Err(LqrError::Singular {
                what: Operand::LeastSquares,
            }
            .into());
        }
        Ok(res)
    }
}

/// Eigenvalues `(re, im)` of a square matrix (nalgebra's real Schur form).
pub(crate) fn eigenvalues(a: MatRef<'_, f64>) -> Result<Vec<(f64, f64)>, AdpError> {
    let n = a.nrows();
    check_finite(Operand::StabilityMatrix, a)?;
    let m = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let schur =
        nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 100_000).ok_or(LqrError::Singular {
            what: Operand::StabilitySchur,
        })?;
    Ok(schur
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect())
}

/// Largest real part of the eigenvalues.
pub fn spectral_abscissa(a: MatRef<'_, f64>) -> Result<f64, AdpError> {
    Ok(eigenvalues(a)?
        .iter()
        .fold(f64::NEG_INFINITY, |s, &(re, _)| s.max(re)))
}

/// Largest modulus of the eigenvalues.
pub fn spectral_radius(a: MatRef<'_, f64>) -> Result<f64, AdpError> {
    Ok(eigenvalues(a)?
        .iter()
        .fold(0.0f64, |s, &(re, im)| s.max(re.hypot(im))))
}

/// Solves `M X = B` for a small square `M` by Gaussian elimination with partial pivoting
/// (allocates; used once per policy update, never per sample).
pub(crate) fn solve_small(
    m: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    what: Operand,
) -> Result<Mat<f64>, AdpError> {
    let n = m.nrows();
    let mut a = m.to_owned();
    let mut x = b.to_owned();
    let scale = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .fold(0.0f64, |s, (i, j)| s.max(a[(i, j)].abs()));
    for k in 0..n {
        let mut p = k;
        for i in k + 1..n {
            if a[(i, k)].abs() > a[(p, k)].abs() {
                p = i;
            }
        }
        if not_gt(a[(p, k)].abs(), 1e-14 * scale) {
            return Err(LqrError::Singular { what }.into());
        }
        if p != k {
            for j in 0..n {
                let t = a[(k, j)];
                a[(k, j)] = a[(p, j)];
                a[(p, j)] = t;
            }
            for j in 0..x.ncols() {
                let t = x[(k, j)];
                x[(k, j)] = x[(p, j)];
                x[(p, j)] = t;
            }
        }
        for i in k + 1..n {
            let f = a[(i, k)] / a[(k, k)];
            for j in k..n {
                a[(i, j)] -= f * a[(k, j)];
            }
            for j in 0..x.ncols() {
                x[(i, j)] -= f * x[(k, j)];
            }
        }
    }
    for j in 0..x.ncols() {
        for k in (0..n).rev() {
            let mut s = x[(k, j)];
            for i in k + 1..n {
                s -= a[(k, i)] * x[(i, j)];
            }
            x[(k, j)] = s / a[(k, k)];
        }
    }
    check_finite(what, x.as_ref()).map_err(|_| LqrError::Singular { what })?;
    Ok(x)
}

/// `|M|_F`.
pub(crate) fn fro(m: MatRef<'_, f64>) -> f64 {
    m.squared_norm_l2().sqrt()
}

/// `|A - B|_F`.
pub(crate) fn fro_diff(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += (a[(i, j)] - b[(i, j)]).powi(2);
        }
    }
    s.sqrt()
}

/// The relative change `|new - old|_F / |new|_F` of an iterate (the denominator is kept away
/// from zero).
pub(crate) fn relative_change(new: MatRef<'_, f64>, old: MatRef<'_, f64>) -> f64 {
    fro_diff(new, old) / fro(new).max(f64::MIN_POSITIVE)
}

/// `acc + x'Mx`, summed term by term onto `acc` (row-major: `x_i M_ij x_j` for `i`, then `j`),
/// so that several forms and other terms can be accumulated in one running sum.
pub(crate) fn add_quadratic_form(mut acc: f64, m: MatRef<'_, f64>, x: &[f64]) -> f64 {
    let n = x.len();
    for i in 0..n {
        for j in 0..n {
            acc += x[i] * m[(i, j)] * x[j];
        }
    }
    acc
}

/// Largest entrywise `|A - B|`.
pub fn max_abs_diff(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s = s.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    s
}
