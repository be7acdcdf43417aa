//! Dense kernels of the Riccati and Lyapunov solvers: one-line GEMM, plain Frobenius norms, in-place
//! symmetrisation and sums through column slices (faer's general versions cost more than the
//! arithmetic at n <= 16; see the module docs of [`super::riccati`]).

use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt;
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// Every kernel runs single-threaded: the solvers' sizes do not pay for faer's threading.
pub(crate) const PAR: Par = Par::Seq;

/// `dst <- alpha a b` (`Accum::Replace`) or `dst <- dst + alpha a b` (`Accum::Add`).
pub(crate) fn mul(
    dst: MatMut<'_, f64>,
    accum: Accum,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    alpha: f64,
) {
    faer::linalg::matmul::matmul(dst, accum, a, b, alpha, PAR);
}

/// `m <- m m` (`tmp` as scratch, swapped in).
pub(crate) fn square(m: &mut Mat<f64>, tmp: &mut Mat<f64>) {
    mul(tmp.as_mut(), Accum::Replace, m.as_ref(), m.as_ref(), 1.0);
    std::mem::swap(m, tmp);
}

/// The lower Cholesky factor of `m` in place; `false` when `m` is not positive definite.
pub(crate) fn cholesky(m: MatMut<'_, f64>, stack: &mut MemStack) -> bool {
    llt::factor::cholesky_in_place(m, Default::default(), PAR, stack, Default::default()).is_ok()
}

/// `m <- (m + m') / 2` (exactly symmetric) through column slices, `tmp` (n x n) as scratch.
pub(crate) fn sym_with(m: &mut Mat<f64>, tmp: &mut Mat<f64>) {
    tmp.copy_from(m.transpose());
    for j in 0..m.ncols() {
        for (x, &y) in m.col_as_slice_mut(j).iter_mut().zip(tmp.col_as_slice(j)) {
            *x = 0.5 * (*x + y);
        }
    }
}

/// `|a - b|_F²` through column slices.
pub(crate) fn diff2(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for (&x, &y) in a.col_as_slice(j).iter().zip(b.col_as_slice(j)) {
            s += (x - y) * (x - y);
        }
    }
    s
}

/// `a += b` through column slices.
pub(crate) fn add_to(a: &mut Mat<f64>, b: &Mat<f64>) {
    for j in 0..a.ncols() {
        for (x, &y) in a.col_as_slice_mut(j).iter_mut().zip(b.col_as_slice(j)) {
            *x += y;
        }
    }
}

/// `m <- m + s I`.
pub(crate) fn shift_diag(mut m: MatMut<'_, f64>, s: f64) {
    for i in 0..m.nrows().min(m.ncols()) {
        m[(i, i)] += s;
    }
}

/// `m <- s I`.
pub(crate) fn set_scaled_identity(m: &mut Mat<f64>, s: f64) {
    m.fill(0.0);
    shift_diag(m.as_mut(), s);
}

/// `dst <- s src'` (square).
pub(crate) fn scaled_transpose(dst: &mut Mat<f64>, src: &Mat<f64>, s: f64) {
    for j in 0..dst.ncols() {
        for (i, x) in dst.col_as_slice_mut(j).iter_mut().enumerate() {
            *x = s * src[(j, i)];
        }
    }
}

/// `|M|_F²` by a plain sum of squares (faer's `squared_norm_l2` scales against overflow, which
/// at n <= 16 costs more than the doubling step's GEMMs); falls back to faer's robust version
/// when the plain sum overflows or underflows.
pub(crate) fn fro2(m: MatRef<'_, f64>) -> f64 {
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
pub(crate) fn fro(m: MatRef<'_, f64>) -> f64 {
    let s = fro2(m);
    if s.is_finite() { s.sqrt() } else { m.norm_l2() }
}

/// From this order on, [`mul_lower`] computes only the lower triangle (faer's triangular-output
/// matmul, time relative to a full GEMM: 1.4 at n = 16, 0.90 at 32, 0.86 at 64, 0.71 at 128,
/// 0.56 at 256; single-threaded, medians of 7 alternating runs); below it the full product is
/// cheaper.
const LOWER_ONLY_FROM: usize = 32;

/// The lower triangle (with the diagonal) of `dst <- alpha a b`, for a product known to be
/// symmetric: half the flops of [`mul`] at n >= [`LOWER_ONLY_FROM`]. The strict upper
/// triangle of `dst` is unspecified afterwards.
pub(crate) fn mul_lower(dst: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>, alpha: f64) {
    use faer::linalg::matmul::triangular::{BlockStructure, matmul};
    if dst.nrows() < LOWER_ONLY_FROM {
        mul(dst, Accum::Replace, a, b, alpha);
        return;
    }
    matmul(
        dst,
        BlockStructure::TriangularLower,
        Accum::Replace,
        a,
        BlockStructure::Rectangular,
        b,
        BlockStructure::Rectangular,
        alpha,
        PAR,
    );
}

/// The strict upper triangle of the square `m` from its lower one (`m` exactly symmetric).
pub(crate) fn mirror_lower(mut m: MatMut<'_, f64>) {
    for j in 0..m.ncols() {
        for i in j + 1..m.nrows() {
            m[(j, i)] = m[(i, j)];
        }
    }
}

/// `|M|_F²` of a symmetric `m` from its lower triangle (the strict upper one is not read).
pub(crate) fn fro2_lower(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        let c = m.col(j);
        let d = c[j];
        let below = match c.subrows(j + 1, m.nrows() - j - 1).try_as_col_major() {
            Some(c) => sum_sq(c.as_slice()),
            None => (j + 1..m.nrows()).map(|i| c[i] * c[i]).sum(),
        };
        s += d * d + 2.0 * below;
    }
    if s.is_finite() && (s == 0.0 || s > 1e-280) {
        s
    } else {
        // faer's overflow-safe norms, column by column
        (0..m.ncols())
            .map(|j| {
                let c = m.col(j);
                c[j] * c[j] + 2.0 * c.subrows(j + 1, m.nrows() - j - 1).squared_norm_l2()
            })
            .sum()
    }
}

/// `x += t` on the lower triangles (with the diagonal) of the square symmetric `x`, `t`, in
/// one pass that also returns `(|t|_F², |x + t|_F²)` (both symmetric, so the strict lower
/// triangle counts twice); the strict upper triangles are not touched. Falls back to
/// [`fro2_lower`] when the plain sums overflow or underflow.
pub(crate) fn add_lower_with_norms(x: &mut Mat<f64>, t: &Mat<f64>) -> (f64, f64) {
    let (mut st, mut sx) = (0.0, 0.0);
    for j in 0..x.ncols() {
        let (xc, tc) = (&mut x.col_as_slice_mut(j)[j..], &t.col_as_slice(j)[j..]);
        xc[0] += tc[0];
        let (d_t, d_x) = (tc[0] * tc[0], xc[0] * xc[0]);
        let (mut at, mut ax) = ([0.0; 4], [0.0; 4]);
        let mut xs = xc[1..].chunks_exact_mut(4);
        let mut ts = tc[1..].chunks_exact(4);
        for (xv, tv) in (&mut xs).zip(&mut ts) {
            for l in 0..4 {
                xv[l] += tv[l];
                at[l] += tv[l] * tv[l];
                ax[l] += xv[l] * xv[l];
            }
        }
        let (mut bt, mut bx) = (
            (at[0] + at[1]) + (at[2] + at[3]),
            (ax[0] + ax[1]) + (ax[2] + ax[3]),
        );
        for (xv, &tv) in xs.into_remainder().iter_mut().zip(ts.remainder()) {
            *xv += tv;
            bt += tv * tv;
            bx += *xv * *xv;
        }
        st += d_t + 2.0 * bt;
        sx += d_x + 2.0 * bx;
    }
    let plain = |s: f64| s.is_finite() && (s == 0.0 || s > 1e-280);
    (
        if plain(st) {
            st
        } else {
            fro2_lower(t.as_ref())
        },
        if plain(sx) {
            sx
        } else {
            fro2_lower(x.as_ref())
        },
    )
}
