//! Argument checks shared by [`crate::lqr`], [`crate::adp`] and [`crate::hjb`]: shapes,
//! finiteness, symmetry and definiteness, each tested in one place and reported in one error
//! vocabulary, [`LqrError`]'s argument variants (`DimensionMismatch`, `NonFinite`,
//! `NotSymmetric`). The ADP and HJB errors carry these values unchanged
//! ([`crate::adp::AdpError::Lqr`]), so a wrong shape reads the same from every solver.
//!
//! The checks take faer views (the layout the solvers compute in); nalgebra arguments reach
//! them as views of the same memory ([`crate::lqr::MatrixInput`]).

use faer::{MatMut, MatRef};

use crate::lqr::{LqrError, Operand};

/// `m` is `rows x cols`.
pub(crate) fn check_shape(
    what: Operand,
    m: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), LqrError> {
    if m.nrows() == rows && m.ncols() == cols {
        Ok(())
    } else {
        Err(LqrError::DimensionMismatch {
            what,
            expected_rows: rows,
            expected_cols: cols,
            got_rows: m.nrows(),
            got_cols: m.ncols(),
        })
    }
}

/// Whether every entry is finite: `v * 0` is 0 for a finite `v` and NaN otherwise, summed in
/// eight accumulators (so that it vectorises, without a branch per entry).
fn finite_slice(x: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let mut chunks = x.chunks_exact(8);
    for c in &mut chunks {
        for l in 0..8 {
            acc[l] += c[l] * 0.0;
        }
    }
    let tail = chunks.remainder().iter().fold(0.0, |a, &v| a + v * 0.0);
    acc.iter().sum::<f64>() + tail == 0.0
}

/// Every entry of `m` is finite; the error names the first one that is not.
pub(crate) fn check_finite(what: Operand, m: MatRef<'_, f64>) -> Result<(), LqrError> {
    // the entry by entry scan below only to name a failing entry
    if all_finite(m) {
        return Ok(());
    }
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(LqrError::NonFinite {
                    what,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// Every entry of the fixed-size `m` is finite; the error names the first one that is not.
pub(crate) fn check_finite_fixed<const R: usize, const C: usize>(
    what: Operand,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> Result<(), LqrError> {
    match m.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(LqrError::NonFinite {
            what,
            row: k % R,
            col: k / R,
        }),
    }
}

/// `m` is `rows x cols` with finite entries.
pub(crate) fn check_matrix(
    what: Operand,
    m: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), LqrError> {
    check_shape(what, m, rows, cols)?;
    check_finite(what, m)
}

/// A vector of length `len` with finite entries.
pub(crate) fn check_vector(what: Operand, v: &[f64], len: usize) -> Result<(), LqrError> {
    check_matrix(what, MatRef::from_column_major_slice(v, v.len(), 1), len, 1)
}

/// The shapes and finiteness of a linear-quadratic problem, `A` n x n, `B` n x m, `Q` n x n,
/// `R` m x m (`n` the rows of `A`, `m` the columns of `B`), and the symmetry of the weights
/// (to [`SYMMETRY_TOL`], as the Riccati solvers require). Returns `(n, m)`.
pub(crate) fn check_lq(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<(usize, usize), LqrError> {
    let (n, m) = (a.nrows(), b.ncols());
    check_matrix(Operand::A, a, n, n)?;
    check_matrix(Operand::B, b, n, m)?;
    check_matrix(Operand::Q, q, n, n)?;
    check_matrix(Operand::R, r, m, m)?;
    check_symmetric(Operand::Q, q, SYMMETRY_TOL)?;
    check_symmetric(Operand::R, r, SYMMETRY_TOL)?;
    Ok((n, m))
}

/// Relative asymmetry `|M - M'|_F / |M|_F` accepted for a weight matrix.
pub(crate) const SYMMETRY_TOL: f64 = 1e-10;

/// `m` is symmetric to `|M - M'|_F <= tol |M|_F` (one pass over the strict lower triangle
/// and the diagonal).
pub(crate) fn check_symmetric(what: Operand, m: MatRef<'_, f64>, tol: f64) -> Result<(), LqrError> {
    let n = m.nrows();
    let (mut d, mut s) = (0.0, 0.0);
    for j in 0..n {
        s += m[(j, j)] * m[(j, j)];
        for i in (j + 1)..n {
            let (l, u) = (m[(i, j)], m[(j, i)]);
            let x = l - u;
            d += 2.0 * x * x;
            s += l * l + u * u;
        }
    }
    let asymmetry = d.sqrt() / s.sqrt().max(f64::MIN_POSITIVE);
    if not_gt(asymmetry, tol) {
        Ok(())
    } else {
        Err(LqrError::NotSymmetric { what, asymmetry })
    }
}

/// `true` when every entry is finite (one branch-free pass per contiguous column).
pub(crate) fn all_finite(m: MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| match m.col(j).try_as_col_major() {
        Some(c) => finite_slice(c.as_slice()),
        None => (0..m.nrows()).all(|i| m[(i, j)].is_finite()),
    })
}

/// `true` when `m` is exactly symmetric.
pub(crate) fn is_symmetric(m: MatRef<'_, f64>) -> bool {
    m.nrows() == m.ncols() && (0..m.ncols()).all(|j| (0..j).all(|i| m[(i, j)] == m[(j, i)]))
}

/// `m <- (m + m') / 2`.
pub(crate) fn symmetrize(mut m: MatMut<'_, f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            let s = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = s;
            m[(j, i)] = s;
        }
    }
}

/// `true` when the symmetric part of `m` is positive definite (a Cholesky factorisation with a
/// pivot threshold of `1e-14` times the largest diagonal entry succeeds).
pub fn is_positive_definite(m: MatRef<'_, f64>) -> bool {
    let n = m.nrows();
    if n == 0 {
        return true;
    }
    let mut l = vec![0.0; n * n];
    let scale = (0..n).fold(0.0f64, |s, i| s.max(m[(i, i)].abs()));
    if not_gt(scale, 0.0) || !scale.is_finite() {
        return false;
    }
    for j in 0..n {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= l[j + k * n] * l[j + k * n];
        }
        if not_gt(d, 1e-14 * scale) {
            return false;
        }
        let d = d.sqrt();
        l[j + j * n] = d;
        for i in j + 1..n {
            let mut s = 0.5 * (m[(i, j)] + m[(j, i)]);
            for k in 0..j {
                s -= l[i + k * n] * l[j + k * n];
            }
            l[i + j * n] = s / d;
        }
    }
    true
}

/// `true` unless `a > b` (so also when either is NaN): the NaN-safe form of `!(a > b)`.
pub(crate) fn not_gt(a: f64, b: f64) -> bool {
    !matches!(a.partial_cmp(&b), Some(std::cmp::Ordering::Greater))
}
