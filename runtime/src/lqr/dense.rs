//! Dense kernels of the Riccati and Lyapunov solvers: one-line GEMM, plain Frobenius norms, in-place
//! symmetrisation and sums through column slices (faer's general versions cost more than the
//! arithmetic at n <= 16; see the module docs of [`super::riccati`]).

use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt;
use faer::mat::AsMatMut;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::traits::ComplexField;
use faer::{Accum, Mat, MatMut, MatRef, Par};

use crate::simd::Isa;

/// Every kernel runs single-threaded: the solvers' sizes do not pay for faer's threading.
pub(crate) const PAR: Par = Par::Seq;

/// `dst <- alpha a b` (`Accum::Replace`) or `dst <- dst + alpha a b` (`Accum::Add`).
pub(crate) fn mul<T: ComplexField>(
    dst: MatMut<'_, T>,
    accum: Accum,
    a: MatRef<'_, T>,
    b: MatRef<'_, T>,
    alpha: T,
) {
    faer::linalg::matmul::matmul(dst, accum, a, b, alpha, PAR);
}

/// `m <- m m` (`tmp` as scratch, swapped in; owned matrices or views).
pub(crate) fn square<M: AsMatMut<T = f64, Rows = usize, Cols = usize>>(m: &mut M, tmp: &mut M) {
    mul(
        tmp.as_mat_mut(),
        Accum::Replace,
        m.as_mat_ref(),
        m.as_mat_ref(),
        1.0,
    );
    std::mem::swap(m, tmp);
}

/// Column `j` of a column-major view as a slice.
#[inline(always)]
pub(crate) fn col<T>(m: MatRef<'_, T>, j: usize) -> &[T] {
    m.col(j)
        .try_as_col_major()
        .expect("contiguous columns")
        .as_slice()
}

/// Column `j` of a column-major view as a mutable slice.
#[inline(always)]
pub(crate) fn col_mut<'a, T>(m: &'a mut MatMut<'_, T>, j: usize) -> &'a mut [T] {
    m.rb_mut()
        .col_mut(j)
        .try_as_col_major_mut()
        .expect("contiguous columns")
        .as_slice_mut()
}

/// `dst <- src` rounded to single precision (through column slices).
pub(crate) fn narrow(mut dst: MatMut<'_, f32>, src: MatRef<'_, f64>) {
    Isa::detect().vectorize(
        #[inline(always)]
        || {
            for j in 0..dst.ncols() {
                for (d, &v) in col_mut(&mut dst, j).iter_mut().zip(col(src, j)) {
                    *d = v as f32;
                }
            }
        },
    );
}

/// `dst <- src` widened to double precision (through column slices).
pub(crate) fn widen(mut dst: MatMut<'_, f64>, src: MatRef<'_, f32>) {
    Isa::detect().vectorize(
        #[inline(always)]
        || {
            for j in 0..dst.ncols() {
                for (d, &v) in col_mut(&mut dst, j).iter_mut().zip(col(src, j)) {
                    *d = f64::from(v);
                }
            }
        },
    );
}

/// `m <- s m + t I` (square or not) through column slices.
pub(crate) fn scale_shift(mut m: MatMut<'_, f64>, s: f64, t: f64) {
    for j in 0..m.ncols() {
        for v in col_mut(&mut m, j) {
            *v *= s;
        }
    }
    shift_diag(m, t);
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
pub(crate) fn add_to(mut a: MatMut<'_, f64>, b: MatRef<'_, f64>) {
    for j in 0..a.ncols() {
        for (x, &y) in col_mut(&mut a, j).iter_mut().zip(col(b, j)) {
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
    Isa::detect().vectorize(
        #[inline(always)]
        || fro2_plain(m),
    )
}

#[inline(always)]
fn fro2_plain(m: MatRef<'_, f64>) -> f64 {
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

/// Sum of squares with sixteen accumulators (four vectors of four, so that the additions'
/// latency overlaps).
#[inline(always)]
fn sum_sq(x: &[f64]) -> f64 {
    let mut acc = [0.0; 16];
    let mut chunks = x.chunks_exact(16);
    for c in &mut chunks {
        for l in 0..16 {
            acc[l] += c[l] * c[l];
        }
    }
    let mut s = 0.0;
    for q in acc.chunks_exact(4) {
        s += (q[0] + q[1]) + (q[2] + q[3]);
    }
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
pub(crate) fn mul_lower<T: ComplexField>(
    dst: MatMut<'_, T>,
    a: MatRef<'_, T>,
    b: MatRef<'_, T>,
    alpha: T,
) {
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

/// The strict upper triangle of the square `m` from its lower one (`m` exactly symmetric),
/// by 4 x 4 tiles through column slices (0.64 µs at n = 64, where entry by entry with strided
/// writes took 0.94 µs and a transposing faer copy per 16 rows 1.17 µs), the last `n mod 4`
/// rows entry by entry.
pub(crate) fn mirror_lower(mut m: MatMut<'_, f64>) {
    let n = m.nrows();
    let full = n / 4 * 4;
    for j0 in (0..full).step_by(4) {
        for j in j0..j0 + 4 {
            for i in j + 1..j0 + 4 {
                m[(j, i)] = m[(i, j)];
            }
        }
        for i0 in (j0 + 4..full).step_by(4) {
            let mut tile = [[0.0; 4]; 4];
            for (c, tc) in tile.iter_mut().enumerate() {
                tc.copy_from_slice(&col(m.rb(), j0 + c)[i0..i0 + 4]);
            }
            for r in 0..4 {
                let dst = &mut col_mut(&mut m, i0 + r)[j0..j0 + 4];
                for (c, d) in dst.iter_mut().enumerate() {
                    *d = tile[c][r];
                }
            }
        }
    }
    for j in 0..n {
        for i in full.max(j + 1)..n {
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

/// Whether a plain sum of squares can be trusted (no overflow, no underflow to denormals).
fn plain(s: f64) -> bool {
    s.is_finite() && (s == 0.0 || s > 1e-280)
}

/// `x += t` on two slices, returning `(Σ t², Σ (x + t)²)`, eight accumulators each (two
/// vectors of four).
#[inline(always)]
fn add_slice_with_sums(x: &mut [f64], t: &[f64]) -> (f64, f64) {
    let (mut at, mut ax) = ([0.0; 8], [0.0; 8]);
    let mut xs = x.chunks_exact_mut(8);
    let mut ts = t.chunks_exact(8);
    for (xv, tv) in (&mut xs).zip(&mut ts) {
        for l in 0..8 {
            xv[l] += tv[l];
            at[l] += tv[l] * tv[l];
            ax[l] += xv[l] * xv[l];
        }
    }
    let sum8 = |a: [f64; 8]| ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
    let (mut bt, mut bx) = (sum8(at), sum8(ax));
    for (xv, &tv) in xs.into_remainder().iter_mut().zip(ts.remainder()) {
        *xv += tv;
        bt += tv * tv;
        bx += *xv * *xv;
    }
    (bt, bx)
}

/// `x += t` on the lower triangles (with the diagonal) of the square symmetric `x`, `t`, in
/// one pass that also returns `(|t|_F², |x + t|_F²)` (both symmetric, so the strict lower
/// triangle counts twice); the strict upper triangles are not touched. Falls back to
/// [`fro2_lower`] when the plain sums overflow or underflow.
pub(crate) fn add_lower_with_norms(mut x: MatMut<'_, f64>, t: MatRef<'_, f64>) -> (f64, f64) {
    let (st, sx) = Isa::detect().vectorize(
        #[inline(always)]
        || {
            let (mut st, mut sx) = (0.0, 0.0);
            for j in 0..x.ncols() {
                let (xc, tc) = (&mut col_mut(&mut x, j)[j..], &col(t, j)[j..]);
                xc[0] += tc[0];
                let (d_t, d_x) = (tc[0] * tc[0], xc[0] * xc[0]);
                let (bt, bx) = add_slice_with_sums(&mut xc[1..], &tc[1..]);
                st += d_t + 2.0 * bt;
                sx += d_x + 2.0 * bx;
            }
            (st, sx)
        },
    );
    (
        if plain(st) { st } else { fro2_lower(t) },
        if plain(sx) { sx } else { fro2_lower(x.rb()) },
    )
}

/// `x += t` in one pass that also returns `(|t|_F², |x + t|_F²)` (falling back to [`fro2`]
/// when the plain sums overflow or underflow).
pub(crate) fn add_with_norms(mut x: MatMut<'_, f64>, t: MatRef<'_, f64>) -> (f64, f64) {
    let (st, sx) = Isa::detect().vectorize(
        #[inline(always)]
        || {
            let (mut st, mut sx) = (0.0, 0.0);
            for j in 0..x.ncols() {
                let (bt, bx) = add_slice_with_sums(col_mut(&mut x, j), col(t, j));
                st += bt;
                sx += bx;
            }
            (st, sx)
        },
    );
    (
        if plain(st) { st } else { fro2(t) },
        if plain(sx) { sx } else { fro2(x.rb()) },
    )
}

/// For three matrices `p, r, s` of one shape and two signs, the sums of squares of
/// `p + sr r + ss s`, `p`, `r` and `s` over the entries of the slices `range(j)` of each
/// column `j` (the whole column, or the part below the diagonal), in one pass with four
/// accumulators each. The entries are multiplied by `scale` first (1, or the reciprocal of
/// the largest entry when the plain sums overflow or underflow).
#[inline(always)]
fn combined_sums(
    (p, r, s): (MatRef<'_, f64>, MatRef<'_, f64>, MatRef<'_, f64>),
    (sr, ss): (f64, f64),
    range: impl Fn(usize) -> std::ops::Range<usize>,
    scale: f64,
) -> [f64; 4] {
    let mut acc = [[0.0; 4]; 4];
    let mut tail = [0.0; 4];
    for j in 0..p.ncols() {
        let rg = range(j);
        let (pc, rc, sc) = (
            &col(p, j)[rg.clone()],
            &col(r, j)[rg.clone()],
            &col(s, j)[rg],
        );
        let mut ps = pc.chunks_exact(4);
        let mut rs = rc.chunks_exact(4);
        let mut ss_ = sc.chunks_exact(4);
        for ((pv, rv), sv) in (&mut ps).zip(&mut rs).zip(&mut ss_) {
            for l in 0..4 {
                let (a, b, c) = (scale * pv[l], scale * rv[l], scale * sv[l]);
                let e = a + sr * b + ss * c;
                acc[0][l] += e * e;
                acc[1][l] += a * a;
                acc[2][l] += b * b;
                acc[3][l] += c * c;
            }
        }
        for ((&a, &b), &c) in ps
            .remainder()
            .iter()
            .zip(rs.remainder())
            .zip(ss_.remainder())
        {
            let (a, b, c) = (scale * a, scale * b, scale * c);
            let e = a + sr * b + ss * c;
            tail[0] += e * e;
            tail[1] += a * a;
            tail[2] += b * b;
            tail[3] += c * c;
        }
    }
    let mut out = [0.0; 4];
    for k in 0..4 {
        out[k] = tail[k] + (acc[k][0] + acc[k][1]) + (acc[k][2] + acc[k][3]);
    }
    out
}

/// [`combined_sums`] at scale 1, recomputed scaled by the largest entry when a plain sum
/// overflows or underflows (and multiplied back).
fn combined_sums_safe(
    m: (MatRef<'_, f64>, MatRef<'_, f64>, MatRef<'_, f64>),
    signs: (f64, f64),
    range: impl Fn(usize) -> std::ops::Range<usize> + Copy,
) -> [f64; 4] {
    let out = Isa::detect().vectorize(
        #[inline(always)]
        || combined_sums(m, signs, range, 1.0),
    );
    if out.iter().all(|&v| plain(v)) {
        return out;
    }
    let big = [m.0, m.1, m.2]
        .iter()
        .map(|x| x.norm_max())
        .fold(0.0f64, f64::max);
    if !(big > 0.0 && big.is_finite()) {
        return out;
    }
    combined_sums(m, signs, range, 1.0 / big).map(|v| v * big * big)
}

/// `(|p + sr r + ss s|_F², |p|_F², |r|_F², |s|_F²)` in one pass (the residuals' norms).
pub(crate) fn residual_sums(
    p: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    signs: (f64, f64),
) -> [f64; 4] {
    let rows = p.nrows();
    combined_sums_safe((p, r, s), signs, |_| 0..rows)
}

/// [`residual_sums`] of square matrices split into `[diagonal, strict lower triangle]` per
/// quantity (for symmetric combinations, whose norm is `diagonal + 2 strict`); the strict
/// upper triangles are not read.
pub(crate) fn residual_sums_lower(
    p: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    signs: (f64, f64),
) -> [[f64; 2]; 4] {
    let n = p.nrows();
    let strict = combined_sums_safe((p, r, s), signs, |j| (j + 1).min(n)..n);
    let diag = combined_sums_safe((p, r, s), signs, |j| j..j + 1);
    std::array::from_fn(|k| [diag[k], strict[k]])
}
