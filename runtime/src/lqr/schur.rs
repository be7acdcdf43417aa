//! The real Schur form `A = U T U'` (nalgebra's Francis QR) and its reordering: the diagonal
//! 1x1 / 2x2 blocks moved so that a chosen set of eigenvalues comes first, which makes the
//! leading columns of `U` an orthonormal basis of their invariant subspace (the CARE's Schur
//! route, `riccati::hamiltonian`). Bartels–Stewart (`lyapunov`) uses the unordered form.
//!
//! Two adjacent blocks `T11` (p x p) and `T22` (q x q) are exchanged by the direct swap of
//! Bai & Demmel (1993), the method of LAPACK's `dlaexc`: solve the small Sylvester equation
//! `T11 X - X T22 = T12`; the columns of `[-X; I_q]` span the invariant subspace of the
//! (p + q) x (p + q) block that belongs to `T22`, so an orthogonal `Q` whose first `q` columns
//! span it (a Householder QR of `[-X; I_q]`) makes `Q' [T11 T12; 0 T22] Q` block upper
//! triangular with `T22`'s eigenvalues first. The swap is accepted only when the computed
//! lower-left block is at rounding level and `Q` reproduces the original block to it (the
//! weak and strong stability tests); it is then set to zero. A 2x2 block stays a 2x2 block
//! (a complex pair) under the exchange, so block sizes are tracked and not re-detected.

use faer::{Mat, MatRef};
use nalgebra::DMatrix;

use super::LqrError;
use super::lyapunov::{Kind as SmallKind, small_solve};
use super::matrix::MatrixInput;
use crate::lqr::Operand;

/// A real Schur form `A = U T U'` (`T` quasi upper triangular with 1x1 and 2x2 blocks; a 2x2
/// block holds a complex conjugate pair: nalgebra triangularises real 2x2 blocks).
pub(crate) struct RealSchur {
    /// The orthogonal Schur vectors.
    pub u: Mat<f64>,
    /// The quasi upper triangular factor.
    pub t: Mat<f64>,
}

impl RealSchur {
    /// The real Schur form of the square `a`; [`LqrError::NoConvergence`] when Francis QR
    /// does not converge in `1000 + 100 n` iterations.
    pub fn new(a: MatRef<'_, f64>) -> Result<Self, LqrError> {
        let n = a.nrows();
        let max_iter = 1000 + 100 * n;
        let m = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
        let (u, t) = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, max_iter)
            .ok_or(LqrError::NoConvergence {
                iterations: max_iter,
                residual: f64::NAN,
            })?
            .unpack();
        Ok(Self {
            u: u.as_faer().to_owned(),
            t: t.as_faer().to_owned(),
        })
    }

    /// Reorders the form so that the blocks whose eigenvalues satisfy `select(re, im)` (`im`
    /// the nonnegative imaginary part) come first, keeping `A = U T U'`; returns the number of
    /// rows they span (the dimension of their invariant subspace, the leading columns of `U`).
    /// [`LqrError::Singular`] when a swap fails its stability test (two eigenvalues too close
    /// to be separated in working precision).
    pub fn reorder(&mut self, select: impl Fn(f64, f64) -> bool) -> Result<usize, LqrError> {
        let mut bl = blocks(self.t.as_ref());
        let mut first = 0;
        for k in 0..bl.len() {
            let (re, im) = block_eigenvalue(self.t.as_ref(), bl[k]);
            if !select(re, im.abs()) {
                continue;
            }
            // bubble block k up to position `first`, one adjacent exchange at a time
            for i in (first..k).rev() {
                let ((j, p), (_, q)) = (bl[i], bl[i + 1]);
                swap(&mut self.t, &mut self.u, j, p, q).ok_or(LqrError::Singular {
                    what: Operand::SchurExchange,
                })?;
                bl[i] = (j, q);
                bl[i + 1] = (j + q, p);
            }
            first += 1;
        }
        Ok(bl[..first].iter().map(|&(_, s)| s).sum())
    }
}

/// The diagonal blocks `(start, size)` of a quasi upper triangular matrix.
pub(crate) fn blocks(t: MatRef<'_, f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut out = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        let size = if i + 1 < n && t[(i + 1, i)] != 0.0 {
            2
        } else {
            1
        };
        out.push((i, size));
        i += size;
    }
    out
}

/// One eigenvalue (the one with `im >= 0`) of a diagonal block. For a 2x2 block with a
/// complex pair the real part is the mean of the diagonal, which does not depend on whether
/// the block is in LAPACK's standard form (equal diagonal).
pub(crate) fn block_eigenvalue(t: MatRef<'_, f64>, (i, size): (usize, usize)) -> (f64, f64) {
    if size == 1 {
        return (t[(i, i)], 0.0);
    }
    let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
    let half = 0.5 * (a - d);
    let disc = half * half + b * c;
    let re = 0.5 * (a + d);
    if disc >= 0.0 {
        (re + disc.sqrt(), 0.0)
    } else {
        (re, (-disc).sqrt())
    }
}

/// Exchanges the adjacent diagonal blocks `T11` (p x p, rows `j..j+p`) and `T22` (q x q) of
/// the quasi upper triangular `t`, updating `u` (module docs); `None`, with `t` and `u`
/// untouched, when the swap fails its stability tests.
fn swap(t: &mut Mat<f64>, u: &mut Mat<f64>, j: usize, p: usize, q: usize) -> Option<()> {
    let nb = p + q;
    let n = t.nrows();
    let mut d = [[0.0; 4]; 4];
    let mut dnorm = 0.0f64;
    for (r, row) in d.iter_mut().enumerate().take(nb) {
        for (c, v) in row.iter_mut().enumerate().take(nb) {
            *v = t[(j + r, j + c)];
            dnorm = dnorm.max(v.abs());
        }
    }
    let eps = f64::EPSILON;
    let thresh = (10.0 * eps * dnorm).max(f64::MIN_POSITIVE / eps);
    // T11 X + X (-T22) = T12
    let (mut a11, mut a22, mut a12) = ([[0.0; 2]; 2], [[0.0; 2]; 2], [[0.0; 2]; 2]);
    for r in 0..p {
        for c in 0..p {
            a11[r][c] = d[r][c];
        }
        for c in 0..q {
            a12[r][c] = d[r][p + c];
        }
    }
    for r in 0..q {
        for c in 0..q {
            a22[r][c] = -d[p + r][p + c];
        }
    }
    let x = small_solve(
        SmallKind::Sylvester,
        &a11,
        p,
        &a22,
        q,
        &a12,
        (eps * dnorm).max(f64::MIN_POSITIVE),
    )?;
    // Q: the Householder QR of M = [-X; I_q] (nb x q), accumulated explicitly
    let mut m = [[0.0; 2]; 4];
    for r in 0..p {
        for c in 0..q {
            m[r][c] = -x[r][c];
        }
    }
    for c in 0..q {
        m[p + c][c] = 1.0;
    }
    let mut qm = [[0.0; 4]; 4];
    for (i, row) in qm.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for c in 0..q {
        // reflector I - τ v v' with v[c] = 1 annihilating m[c+1.., c]
        let alpha = m[c][c];
        let sigma: f64 = (c + 1..nb).map(|r| m[r][c] * m[r][c]).sum();
        if sigma == 0.0 {
            continue;
        }
        let norm = (alpha * alpha + sigma).sqrt();
        let beta = if alpha > 0.0 { -norm } else { norm };
        let mut v = [0.0; 4];
        v[c] = 1.0;
        for r in c + 1..nb {
            v[r] = m[r][c] / (alpha - beta);
        }
        let tau = (beta - alpha) / beta;
        // M <- H M (columns c..q)
        for cc in c..q {
            let s: f64 = (c..nb).map(|r| v[r] * m[r][cc]).sum();
            for r in c..nb {
                m[r][cc] -= tau * v[r] * s;
            }
        }
        // Q <- Q H
        for row in qm.iter_mut().take(nb) {
            let s: f64 = (c..nb).map(|r| row[r] * v[r]).sum();
            for r in c..nb {
                row[r] -= tau * s * v[r];
            }
        }
    }
    // D' = Q' D Q, and the tests
    let prod = |l: &[[f64; 4]; 4], r: &[[f64; 4]; 4], lt: bool, rt: bool| {
        let mut o = [[0.0; 4]; 4];
        for (i, row) in o.iter_mut().enumerate().take(nb) {
            for (k, v) in row.iter_mut().enumerate().take(nb) {
                *v = (0..nb)
                    .map(|s| {
                        let a = if lt { l[s][i] } else { l[i][s] };
                        let b = if rt { r[k][s] } else { r[s][k] };
                        a * b
                    })
                    .sum();
            }
        }
        o
    };
    let mut dp = prod(&prod(&qm, &d, true, false), &qm, false, false);
    let mut low = 0.0f64;
    for row in dp.iter_mut().take(nb).skip(q) {
        for v in row.iter_mut().take(q) {
            low = low.max(v.abs());
            *v = 0.0;
        }
    }
    if low.is_nan() || low > thresh {
        return None;
    }
    let back = prod(&prod(&qm, &dp, false, false), &qm, false, true);
    let mut err = 0.0f64;
    for r in 0..nb {
        for c in 0..nb {
            err = err.max((back[r][c] - d[r][c]).abs());
        }
    }
    if err.is_nan() || err > thresh {
        return None;
    }
    // T[j..j+nb, j+nb..] <- Q' T[..], T[..j, j..j+nb] <- T[..] Q, U[:, j..j+nb] <- U[..] Q
    let mut buf = [0.0; 4];
    for c in j + nb..n {
        for (i, b) in buf.iter_mut().enumerate().take(nb) {
            *b = (0..nb).map(|s| qm[s][i] * t[(j + s, c)]).sum();
        }
        for (i, &b) in buf.iter().enumerate().take(nb) {
            t[(j + i, c)] = b;
        }
    }
    let right = |mat: &mut Mat<f64>, rows: usize, buf: &mut [f64; 4]| {
        for r in 0..rows {
            for (k, b) in buf.iter_mut().enumerate().take(nb) {
                *b = (0..nb).map(|s| mat[(r, j + s)] * qm[s][k]).sum();
            }
            for (k, &b) in buf.iter().enumerate().take(nb) {
                mat[(r, j + k)] = b;
            }
        }
    };
    right(t, j, &mut buf);
    right(u, n, &mut buf);
    for (r, row) in dp.iter().enumerate().take(nb) {
        for (c, &v) in row.iter().enumerate().take(nb) {
            t[(j + r, j + c)] = v;
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `|A - U T U'|_max`, `|U'U - I|_max` and whether `t` is quasi upper triangular with
    /// the given block sizes.
    fn check(a: &Mat<f64>, s: &RealSchur) -> (f64, f64) {
        let n = a.nrows();
        let rec = &s.u * &s.t * s.u.transpose();
        let utu = s.u.transpose() * &s.u;
        let mut e1 = 0.0f64;
        let mut e2 = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                e1 = e1.max((rec[(i, j)] - a[(i, j)]).abs());
                e2 = e2.max((utu[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs());
            }
        }
        (e1, e2)
    }

    /// A seeded matrix with real eigenvalues and complex pairs on both sides of the imaginary
    /// axis, reordered so that the left half plane comes first: `A = U T U'` and orthogonality
    /// stay at rounding level, the leading `k` rows of `T` hold exactly the eigenvalues with
    /// negative real part (compared with nalgebra's own eigenvalues of `A`), and `A U1 = U1 T11`.
    #[test]
    fn reorder_moves_the_stable_eigenvalues_first() {
        let n = 12;
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let a = Mat::from_fn(n, n, |_, _| rnd());
        let expected = DMatrix::from_fn(n, n, |i, j| a[(i, j)])
            .complex_eigenvalues()
            .iter()
            .filter(|l| l.re < 0.0)
            .count();
        let mut s = RealSchur::new(a.as_ref()).expect("schur");
        let before = blocks(s.t.as_ref());
        assert!(before.iter().any(|b| b.1 == 2), "test needs a complex pair");
        let k = s.reorder(|re, _| re < 0.0).expect("reorder");
        assert_eq!(k, expected);
        let (e1, e2) = check(&a, &s);
        assert!(e1 < 1e-13 && e2 < 1e-14, "{e1:e} {e2:e}");
        for i in 0..n {
            for j in 0..i.saturating_sub(1) {
                assert_eq!(s.t[(i, j)], 0.0);
            }
        }
        let (t11, t21) = (
            s.t.as_ref().submatrix(0, 0, k, k),
            s.t.as_ref().submatrix(k, 0, n - k, k),
        );
        assert!(t21.norm_max() == 0.0);
        let ev = DMatrix::from_fn(k, k, |i, j| t11[(i, j)]).complex_eigenvalues();
        assert!(ev.iter().all(|l| l.re < 0.0));
        let u1 = s.u.as_ref().subcols(0, k);
        let lhs = &a * u1;
        let rhs = u1 * t11;
        assert!((&lhs - &rhs).norm_max() < 1e-13);
    }
}
