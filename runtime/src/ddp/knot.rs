//! The arithmetic of one knot of the backward pass, written as a kernel rather than a chain of
//! generic matrix products.
//!
//! Public (and hidden from the documentation) only so that the benchmark can time the
//! backward pass alone; it is no stable API.
//!
//! At the sizes DDP meets (`nx` about 12, `nu` about 4) nalgebra's fixed-size products are
//! latency-bound scalar code for baseline x86-64. Here every product is `C += A B` over
//! column-major arrays (`[[f64; R]; C]`); the one that needs rows (`[F_x F_u]' W`) reads them
//! from a transposed copy of `[F_x F_u]` made once per knot. On x86-64 with the `std` feature
//! the kernel is compiled a second time for AVX2 + FMA and chosen at run time (pulp's `V3`, the
//! same dispatch faer uses); there, where the column length is a multiple of four, a product
//! runs as a GEMM micro-kernel by explicit `f64x4` vectors: tiles of up to twelve rows by
//! three columns kept in nine registers, each loaded (or started from zero) and stored once,
//! updated per step of the inner dimension by three column loads, three broadcasts and nine
//! fused multiply-adds; the transposes, and the mirroring of `V_xx`'s lower triangle, run in
//! `4 x 4` register blocks. Where the CPU has AVX-512 (F, VL, DQ, BW, CD: pulp's `V4`), a
//! third build is chosen before that one: its products hold a column as `f64x8` vectors and,
//! for a remainder of four rows, one `f64x4` (so a column of twelve is one vector of each and
//! no masked loads are needed), in tiles of up to sixteen rows by six columns (of the 32
//! registers, at nx = 12 twelve accumulators); the transposes and the mirroring are the AVX2
//! build's. Elsewhere (other sizes, other targets, no `std`) the same products run as plain
//! loops, with separate multiply and add in the baseline build.
//!
//! The build is detected once per solve ([`Isa::detect`]) and passed to every knot.
//! The products `V_xx F_x`, `V_xx F_u` and the transposes of `F_x`, `F_u` go into a
//! [`Scratch`] the caller keeps for the pass, instead of arrays zeroed at every knot.
//! The step's inputs (`Q_uu`, `Q_u`, `Q_xu`) and the factorisation come first, the largest
//! products (`Q_xx`'s) after them: they do not depend on the factorisation's dependent chain
//! of square roots, divisions and substitutions, and run (out of order) while it waits.
//!
//! Each pivot's root and reciprocal are taken side by side (`1 / sqrt(d) = sqrt(d) / d`), not
//! the division after the root. A caller whose `l_xx` is exactly symmetric, as the solver
//! makes shared Hessians once, says so by [`KnotInput::lxx_symmetric`] and has its columns
//! copied instead of symmetrised. What a knot costs, and where its time goes: `docs/ddp.md`.
//!
//! With `W = V_xx' [F_x F_u]` (one pass over the columns of `V_xx`):
//!
//! ```text
//! Q_xx = l_xx + F_x' W_x     Q_xu = l_ux' + F_x' W_u     Q_uu = l_uu + F_u' W_u
//! ```
//!
//! (`Q_ux` is kept transposed, as `Q_xu`, so that the gain solve also runs over contiguous
//! columns: `K' = -Q_xu (Q_uu + mu I)^{-1}` by the `nu x nu` Cholesky factor, computed in the
//! kernel and used at once, forward then backward substitution over the `nu` columns of `K'`).
//! Under control bounds the box QP (`ddp::boxqp`) gives `k` and the factor of the free
//! block, and the same substitution gives `K'` with zero columns where a control is clamped.
//! The value update is `V_x = Q_x + K' (Q_uu k + Q_u) + Q_xu k` and, with
//! `M = K' Q_uu + Q_xu`, `V_xx = Q_xx + M K + K' Q_xu'`. `Q_xx` and `V_xx` are symmetric, so
//! only their lower triangles are computed (in blocks of columns, the rows from the block's
//! first, or from the vector that holds it, down), and `V_xx`'s upper one is mirrored.

use nalgebra::{SMatrix, SVector};

pub use crate::simd::Isa;

use super::boxqp;
use super::solver::ControlBounds;
use crate::model::StageDerivatives;

/// What one knot of the backward pass reads.
pub struct KnotInput<'a, const NX: usize, const NU: usize> {
    /// `V_x` at the next knot.
    pub vx_next: &'a SVector<f64, NX>,
    /// `V_xx` at the next knot (symmetric).
    pub vxx_next: &'a SMatrix<f64, NX, NX>,
    /// The gap `f_{t+1}` the dynamics leave to the next knot (`None`: closed).
    pub gap: Option<&'a SVector<f64, NX>>,
    /// `F_x` at this knot.
    pub fx: &'a SMatrix<f64, NX, NX>,
    /// `F_u` at this knot.
    pub fu: &'a SMatrix<f64, NX, NU>,
    /// The stage cost's derivatives at this knot, of which the gradient (`lx`, `lu`) is read.
    pub gradient: &'a StageDerivatives<NX, NU>,
    /// The stage cost's derivatives of which the Hessians (`lxx`, `lux`, `luu`) are read: this
    /// knot's (the same as `gradient`), or one knot's for all when the cost's Hessians are
    /// constant ([`crate::model::StageCost::constant_hessians`]).
    pub hessians: &'a StageDerivatives<NX, NU>,
    /// `hessians.lxx` is exactly symmetric (the solver made it so, once, for Hessians shared
    /// by every knot): its columns are copied as they are, instead of averaged with its rows
    /// entry by entry (the same numbers for a symmetric `lxx`).
    pub lxx_symmetric: bool,
    /// The regularisation added to the diagonal of `Q_uu` for the step.
    pub mu: f64,
    /// The control bounds and this knot's control `u_t` (the step is bounded by
    /// `lower - u_t <= k <= upper - u_t`).
    pub bounds: Option<(&'a ControlBounds<NU>, &'a SVector<f64, NU>)>,
}

/// Where one knot writes.
pub struct KnotOutput<'a, const NX: usize, const NU: usize> {
    /// `V_x` at this knot.
    pub vx: &'a mut SVector<f64, NX>,
    /// `V_xx` at this knot.
    pub vxx: &'a mut SMatrix<f64, NX, NX>,
    /// The feedforward step `k`; on entry the box QP's warm start (read only under bounds).
    pub k: &'a mut SVector<f64, NU>,
    /// The feedback gain `K`.
    pub gain: &'a mut SMatrix<f64, NU, NX>,
    /// Which controls the box QP clamped.
    pub clamped: &'a mut [bool; NU],
}

/// The kernel's intermediate products, kept by the caller across the knots of a pass so that
/// they are not zeroed at every knot (each is written whole before it is read).
pub struct Scratch<const NX: usize, const NU: usize> {
    /// `V_xx F_x`.
    wx: [[f64; NX]; NX],
    /// `V_xx F_u`.
    wu: [[f64; NX]; NU],
    /// `F_x'`.
    fx_t: [[f64; NX]; NX],
    /// `F_u'`.
    fu_t: [[f64; NU]; NX],
}

impl<const NX: usize, const NU: usize> Default for Scratch<NX, NU> {
    fn default() -> Self {
        Self {
            wx: [[0.0; NX]; NX],
            wu: [[0.0; NX]; NU],
            fx_t: [[0.0; NX]; NX],
            fu_t: [[0.0; NU]; NX],
        }
    }
}

/// Why a knot of the backward pass failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    /// `Q_uu + mu I` (or its free block, under bounds) is not positive definite: a larger
    /// `mu` may cure it.
    Indefinite,
    /// A `Q` block or the value function is NaN or infinite (an overflow, or NaN
    /// derivatives): a larger `mu` cures it only if the `Q` blocks are finite and the step's
    /// gains overflowed, which the caller tells by trying the largest `mu`.
    NonFinite,
}

/// One knot's share of the backward pass's totals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnotSummary {
    /// `-Q_u' k`.
    pub dg: f64,
    /// `-k' Q_uu k`.
    pub dq: f64,
    /// The largest `|Q_u|` over the free controls (0 if all are clamped).
    pub gradient: f64,
    /// How many controls are clamped.
    pub clamped: usize,
}

impl KnotSummary {
    /// From the knot's `Q_u`, step `k`, `Q_uu k` and clamped set.
    pub fn new<const NU: usize>(
        qu: &SVector<f64, NU>,
        k: &SVector<f64, NU>,
        quu_k: &SVector<f64, NU>,
        clamped: &[bool; NU],
    ) -> Self {
        let mut summary = KnotSummary {
            dg: -qu.dot(k),
            dq: -k.dot(quu_k),
            gradient: 0.0,
            clamped: 0,
        };
        for i in 0..NU {
            if clamped[i] {
                summary.clamped += 1;
            } else {
                summary.gradient = summary.gradient.max(qu[i].abs());
            }
        }
        summary
    }
}

/// The blocks of the `Q` function that the DDP term adds to: `Q_xx` (of which only the lower
/// triangle is read afterwards, so the term's `xx` block must be symmetric, as a Hessian is), `Q_xu` (the transpose of `Q_ux`) and `Q_uu`; the closure also
/// gets `lambda`, the gap-corrected `V_x` of the next knot.
pub trait AddCurvature<const NX: usize, const NU: usize> {
    /// Adds the second-order dynamics term to the blocks.
    fn add(
        self,
        lambda: &SVector<f64, NX>,
        qxx: &mut SMatrix<f64, NX, NX>,
        qxu: &mut SMatrix<f64, NX, NU>,
        quu: &mut SMatrix<f64, NU, NU>,
    );
}

impl<const NX: usize, const NU: usize, F> AddCurvature<NX, NU> for F
where
    F: FnOnce(
        &SVector<f64, NX>,
        &mut SMatrix<f64, NX, NX>,
        &mut SMatrix<f64, NX, NU>,
        &mut SMatrix<f64, NU, NU>,
    ),
{
    #[inline(always)]
    fn add(
        self,
        lambda: &SVector<f64, NX>,
        qxx: &mut SMatrix<f64, NX, NX>,
        qxu: &mut SMatrix<f64, NX, NU>,
        quu: &mut SMatrix<f64, NU, NU>,
    ) {
        self(lambda, qxx, qxu, quu)
    }
}

/// One knot of the backward pass in the build `isa` names: the `Q` expansion, `curvature`
/// (DDP's term, or nothing), the regularised step (`k`, `K`, by Cholesky or under bounds by
/// the box QP) and the value function. A [`Failure`] if `Q_uu + mu I` (or its free block) is
/// not positive definite or something is not finite; `V_x` and `V_xx` are then partly written
/// and must not be used, while `k`, `K` and the clamped set are written only on success (so
/// they stay finite whatever fails).
#[inline]
pub fn backward<const NX: usize, const NU: usize>(
    isa: Isa,
    input: &KnotInput<'_, NX, NU>,
    curvature: impl AddCurvature<NX, NU>,
    out: KnotOutput<'_, NX, NU>,
    scratch: &mut Scratch<NX, NU>,
) -> Result<KnotSummary, Failure> {
    match isa {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        Isa::Avx512(simd) => simd.vectorize(Dispatched {
            f: Fused(simd),
            input,
            curvature,
            out,
            scratch,
        }),
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        Isa::Avx2(simd) => simd.vectorize(Dispatched {
            f: Fused(simd),
            input,
            curvature,
            out,
            scratch,
        }),
        Isa::Baseline => kernel(Separate, input, curvature, out, scratch),
    }
}

/// `a * b + c`, fused or not, and the products and transposes built on it: the kernel is
/// generic over it so that the AVX2 + FMA build fuses and runs the products by vectors, and
/// the baseline one (where a fused multiply-add is a library call) does neither.
trait MulAdd: Copy {
    fn mul_add(self, a: f64, b: f64, c: f64) -> f64;

    /// `C += A B` (see [`gemm_loops`], the default).
    #[inline(always)]
    fn gemm<const LOWER: bool, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
    ) {
        gemm_loops::<LOWER, R, K, N>(self, c, a, b)
    }

    /// `C = A B` (`C`'s entries on entry are not read).
    #[inline(always)]
    fn product<const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
    ) {
        *c = [[0.0; R]; N];
        gemm_loops::<false, R, K, N>(self, c, a, b)
    }

    /// Copies the lower triangle of `A` to the upper one.
    #[inline(always)]
    fn mirror<const N: usize>(self, a: &mut [[f64; N]; N]) {
        for c in 1..N {
            for r in 0..c {
                a[c][r] = a[r][c];
            }
        }
    }

    /// `T = A'` for column-major `A` (`C` columns of length `R`).
    #[inline(always)]
    fn transpose<const R: usize, const C: usize>(self, a: &[[f64; R]; C], t: &mut [[f64; C]; R]) {
        for j in 0..C {
            for k in 0..R {
                t[k][j] = a[j][k];
            }
        }
    }
}

/// A multiply, then an add.
#[derive(Clone, Copy)]
struct Separate;

impl MulAdd for Separate {
    #[inline(always)]
    fn mul_add(self, a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// The register-tiled products of one instruction set: AVX2 + FMA (pulp's `V3`, `f64x4`
/// columns) or AVX-512 (`V4`, `f64x8` columns and an `f64x4` remainder, 32 registers), each
/// token proving its instructions. Transposes and the mirroring use AVX2 on both.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
trait Tiles: Copy {
    /// `C (+)= A B` for a column length that is a multiple of four (`ADD`: accumulate):
    /// [`gemm_tiled`] with this instruction set's widest column block.
    fn tiles<const LOWER: bool, const ADD: bool, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
    );

    /// The tiles of the `NC` columns from `j`, rows `start ..` (`start` and `R` multiples of
    /// four).
    fn rows<const ADD: bool, const NC: usize, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
        j: usize,
        start: usize,
    );

    /// The AVX2 token this one implies.
    fn avx2(self) -> pulp::x86::V3;
}

/// AVX2: tiles of up to twelve rows (three `f64x4`) by three columns, nine accumulators.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
impl Tiles for pulp::x86::V3 {
    #[inline(always)]
    fn tiles<const LOWER: bool, const ADD: bool, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
    ) {
        gemm_tiled::<Self, LOWER, ADD, 3, R, K, N>(self, c, a, b)
    }

    #[inline(always)]
    fn rows<const ADD: bool, const NC: usize, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
        j: usize,
        start: usize,
    ) {
        let mut i = start;
        while i + 12 <= R {
            tile::<ADD, 3, NC, R, K, N>(self, c, a, b, i, j);
            i += 12;
        }
        // what is left of R (a multiple of four) after blocks of twelve rows
        match (R - i) / 4 {
            0 => {}
            1 => tile::<ADD, 1, NC, R, K, N>(self, c, a, b, i, j),
            _ => tile::<ADD, 2, NC, R, K, N>(self, c, a, b, i, j),
        }
    }

    #[inline(always)]
    fn avx2(self) -> pulp::x86::V3 {
        self
    }
}

/// AVX-512 (32 registers): tiles of up to sixteen rows (two `f64x8`) or, for what is left,
/// eight, four or twelve rows (`f64x8`, `f64x4`, both), so that a column of twelve (nx = 12)
/// is one tile high; six columns: twelve accumulators, and a lower triangle of twelve in two
/// tiles (the second from row four), measured faster than three, four or twelve.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
impl Tiles for pulp::x86::V4 {
    #[inline(always)]
    fn tiles<const LOWER: bool, const ADD: bool, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
    ) {
        gemm_tiled::<Self, LOWER, ADD, 6, R, K, N>(self, c, a, b)
    }

    #[inline(always)]
    fn rows<const ADD: bool, const NC: usize, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
        j: usize,
        start: usize,
    ) {
        let mut i = start;
        while i + 16 <= R {
            tile512::<ADD, 2, 0, NC, R, K, N>(self, c, a, b, i, j);
            i += 16;
        }
        // what is left of R (a multiple of four) after blocks of sixteen rows
        match R - i {
            0 => {}
            4 => tile512::<ADD, 0, 1, NC, R, K, N>(self, c, a, b, i, j),
            8 => tile512::<ADD, 1, 0, NC, R, K, N>(self, c, a, b, i, j),
            _ => tile512::<ADD, 1, 1, NC, R, K, N>(self, c, a, b, i, j),
        }
    }

    #[inline(always)]
    fn avx2(self) -> pulp::x86::V3 {
        *self
    }
}

/// One fused multiply-add, and products by explicit vectors of `T`'s instruction set (only
/// where the target has the instructions: the token proves it); the plain loops for sizes
/// that are no multiple of four.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[derive(Clone, Copy)]
struct Fused<T>(T);

#[cfg(all(feature = "std", target_arch = "x86_64"))]
impl<T: Tiles> MulAdd for Fused<T> {
    #[inline(always)]
    fn mul_add(self, a: f64, b: f64, c: f64) -> f64 {
        f64::mul_add(a, b, c)
    }

    #[inline(always)]
    fn gemm<const LOWER: bool, const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
    ) {
        if R.is_multiple_of(4) {
            self.0.tiles::<LOWER, true, R, K, N>(c, a, b)
        } else {
            gemm_loops::<LOWER, R, K, N>(self, c, a, b)
        }
    }

    #[inline(always)]
    fn product<const R: usize, const K: usize, const N: usize>(
        self,
        c: &mut [[f64; R]; N],
        a: &[[f64; R]; K],
        b: &[[f64; K]; N],
    ) {
        if R.is_multiple_of(4) {
            self.0.tiles::<false, false, R, K, N>(c, a, b)
        } else {
            *c = [[0.0; R]; N];
            gemm_loops::<false, R, K, N>(self, c, a, b)
        }
    }

    #[inline(always)]
    fn mirror<const N: usize>(self, a: &mut [[f64; N]; N]) {
        if N.is_multiple_of(4) {
            mirror_avx2(self.0.avx2(), a)
        } else {
            Separate.mirror(a)
        }
    }

    #[inline(always)]
    fn transpose<const R: usize, const C: usize>(self, a: &[[f64; R]; C], t: &mut [[f64; C]; R]) {
        if R.is_multiple_of(4) && C.is_multiple_of(4) {
            transpose_avx2(self.0.avx2(), a, t)
        } else {
            Separate.transpose(a, t)
        }
    }
}

/// The kernel as pulp runs it with the instructions of `F`'s token enabled (everything it
/// calls is inlined into that context, which is what compiles it for those features).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
struct Dispatched<'i, 'a, 'o, const NX: usize, const NU: usize, F, H> {
    f: F,
    input: &'i KnotInput<'a, NX, NU>,
    curvature: H,
    out: KnotOutput<'o, NX, NU>,
    scratch: &'o mut Scratch<NX, NU>,
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
impl<const NX: usize, const NU: usize, F: MulAdd, H: AddCurvature<NX, NU>> pulp::NullaryFnOnce
    for Dispatched<'_, '_, '_, NX, NU, F, H>
{
    type Output = Result<KnotSummary, Failure>;

    #[inline(always)]
    fn call(self) -> Self::Output {
        kernel(self.f, self.input, self.curvature, self.out, self.scratch)
    }
}

/// `C[i .. i + 8 M8 + 4 M4, j .. j + NC] += A[.., :] B[:, j .. j + NC]` in registers: `M8`
/// vectors of eight rows and `M4` (0 or 1) of four per column.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn tile512<
    const ADD: bool,
    const M8: usize,
    const M4: usize,
    const NC: usize,
    const R: usize,
    const K: usize,
    const N: usize,
>(
    simd: pulp::x86::V4,
    c: &mut [[f64; R]; N],
    a: &[[f64; R]; K],
    b: &[[f64; K]; N],
    i: usize,
    j: usize,
) {
    let v3 = *simd;
    let load8 = |col: &[f64; R], i: usize| -> pulp::f64x8 {
        pulp::cast(*col[i..].first_chunk::<8>().unwrap())
    };
    let tail = i + 8 * M8;
    let (zero8, zero4) = (simd.splat_f64x8(0.0), v3.splat_f64x4(0.0));
    let mut acc8 = [[zero8; M8]; NC];
    let mut acc4 = [[zero4; M4]; NC];
    if ADD {
        for jj in 0..NC {
            for m in 0..M8 {
                acc8[jj][m] = load8(&c[j + jj], i + 8 * m);
            }
            for m in 0..M4 {
                acc4[jj][m] = load4(&c[j + jj], tail);
            }
        }
    }
    for k in 0..K {
        let mut col8 = [zero8; M8];
        let mut col4 = [zero4; M4];
        for m in 0..M8 {
            col8[m] = load8(&a[k], i + 8 * m);
        }
        for m in 0..M4 {
            col4[m] = load4(&a[k], tail);
        }
        for jj in 0..NC {
            let s = b[j + jj][k];
            let s8 = simd.splat_f64x8(s);
            for m in 0..M8 {
                acc8[jj][m] = simd.mul_add_f64x8(s8, col8[m], acc8[jj][m]);
            }
            let s4 = v3.splat_f64x4(s);
            for m in 0..M4 {
                acc4[jj][m] = v3.mul_add_f64x4(s4, col4[m], acc4[jj][m]);
            }
        }
    }
    for jj in 0..NC {
        for m in 0..M8 {
            let v: [f64; 8] = pulp::cast(acc8[jj][m]);
            c[j + jj][i + 8 * m..i + 8 * m + 8].copy_from_slice(&v);
        }
        for m in 0..M4 {
            store4(&mut c[j + jj], tail, acc4[jj][m]);
        }
    }
}

/// `y += a * x` over a column.
#[inline(always)]
fn axpy<const N: usize>(f: impl MulAdd, y: &mut [f64; N], a: f64, x: &[f64; N]) {
    for i in 0..N {
        y[i] = f.mul_add(a, x[i], y[i]);
    }
}

/// `y = A x + y` for column-major `A` (`C` columns of length `R`).
#[inline(always)]
fn gemv<const R: usize, const C: usize>(
    f: impl MulAdd,
    y: &mut [f64; R],
    a: &[[f64; R]; C],
    x: &[f64; C],
) {
    for k in 0..C {
        axpy(f, y, x[k], &a[k]);
    }
}

/// `C += A B` for column-major `A` (`R x K`), `B` (`K x N`), `C` (`R x N`), four columns of
/// `C` at a time: for `R = 12` that is twelve independent accumulators (the `3 x 4` register
/// block of a GEMM micro-kernel), so the multiply-adds are not one dependent chain per column.
/// With `LOWER` (for a symmetric result, `R = N`) a block of columns starting at `j` skips
/// rows above `j`: the lower triangle (and a little more) is computed, the rest left as it was.
#[inline(always)]
fn gemm_loops<const LOWER: bool, const R: usize, const K: usize, const N: usize>(
    f: impl MulAdd,
    c: &mut [[f64; R]; N],
    a: &[[f64; R]; K],
    b: &[[f64; K]; N],
) {
    let mut j = 0;
    while j + 4 <= N {
        let start = if LOWER { j } else { 0 };
        let mut acc = [c[j], c[j + 1], c[j + 2], c[j + 3]];
        for k in 0..K {
            for jj in 0..4 {
                let s = b[j + jj][k];
                for i in start..R {
                    acc[jj][i] = f.mul_add(s, a[k][i], acc[jj][i]);
                }
            }
        }
        c[j..j + 4].copy_from_slice(&acc);
        j += 4;
    }
    while j < N {
        let start = if LOWER { j } else { 0 };
        for k in 0..K {
            let s = b[j][k];
            for i in start..R {
                c[j][i] = f.mul_add(s, a[k][i], c[j][i]);
            }
        }
        j += 1;
    }
}

/// [`gemm_loops`] for `R` a multiple of four, by explicit vectors of `T`'s instruction set:
/// each tile of `C` ([`Tiles::rows`]: up to `NC` columns) is loaded once, updated by `K`
/// steps of column loads, broadcasts and fused multiply-adds, and stored once. The order of
/// the operations per entry is the loops' own. Without `ADD` the tiles start from zero, and
/// `C = A B` (`C` is not read).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn gemm_tiled<
    T: Tiles,
    const LOWER: bool,
    const ADD: bool,
    const NC: usize,
    const R: usize,
    const K: usize,
    const N: usize,
>(
    simd: T,
    c: &mut [[f64; R]; N],
    a: &[[f64; R]; K],
    b: &[[f64; K]; N],
) {
    // the rows from the vector of four holding row j down (the lower triangle, and a little
    // more)
    let start = |j: usize| if LOWER { j - j % 4 } else { 0 };
    let mut j = 0;
    while j + NC <= N {
        simd.rows::<ADD, NC, R, K, N>(c, a, b, j, start(j));
        j += NC;
    }
    // the last columns (N - j < NC), four at a time, then what is left
    if NC > 4 {
        while j + 4 <= N {
            simd.rows::<ADD, 4, R, K, N>(c, a, b, j, start(j));
            j += 4;
        }
    }
    match N - j {
        0 => {}
        1 => simd.rows::<ADD, 1, R, K, N>(c, a, b, j, start(j)),
        2 => simd.rows::<ADD, 2, R, K, N>(c, a, b, j, start(j)),
        _ => simd.rows::<ADD, 3, R, K, N>(c, a, b, j, start(j)),
    }
}

/// The `4 x 4` block of column-major `A` at rows `k`, columns `j`, transposed in registers
/// (four loads and eight shuffles), as the four columns of the block of `A'` at rows `j`,
/// columns `k`.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn block_transposed<const R: usize, const C: usize>(
    simd: pulp::x86::V3,
    a: &[[f64; R]; C],
    k: usize,
    j: usize,
) -> [pulp::f64x4; 4] {
    use core::arch::x86_64::__m256d;
    let avx = simd.avx;
    let load = |col: &[f64; R]| -> __m256d { pulp::cast(load4(col, k)) };
    let (v0, v1, v2, v3) = (
        load(&a[j]),
        load(&a[j + 1]),
        load(&a[j + 2]),
        load(&a[j + 3]),
    );
    let (t0, t1) = (
        avx._mm256_unpacklo_pd(v0, v1),
        avx._mm256_unpackhi_pd(v0, v1),
    );
    let (t2, t3) = (
        avx._mm256_unpacklo_pd(v2, v3),
        avx._mm256_unpackhi_pd(v2, v3),
    );
    [
        pulp::cast(avx._mm256_permute2f128_pd::<0x20>(t0, t2)),
        pulp::cast(avx._mm256_permute2f128_pd::<0x20>(t1, t3)),
        pulp::cast(avx._mm256_permute2f128_pd::<0x31>(t0, t2)),
        pulp::cast(avx._mm256_permute2f128_pd::<0x31>(t1, t3)),
    ]
}

/// Four entries of a column from row `i` set.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn store4<const R: usize>(col: &mut [f64; R], i: usize, v: pulp::f64x4) {
    let v: [f64; 4] = pulp::cast(v);
    col[i..i + 4].copy_from_slice(&v);
}

/// [`MulAdd::transpose`] for `R` and `C` multiples of four, in `4 x 4` blocks transposed in
/// registers (rather than sixteen scalar loads and stores a block that the products then
/// read back as vectors).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn transpose_avx2<const R: usize, const C: usize>(
    simd: pulp::x86::V3,
    a: &[[f64; R]; C],
    t: &mut [[f64; C]; R],
) {
    let mut j = 0;
    while j < C {
        let mut k = 0;
        while k < R {
            let rows = block_transposed(simd, a, k, j);
            for kk in 0..4 {
                store4(&mut t[k + kk], j, rows[kk]);
            }
            k += 4;
        }
        j += 4;
    }
}

/// [`MulAdd::mirror`] for `N` a multiple of four: each block above the diagonal is the
/// transposed block below it; a diagonal block keeps its lower triangle and takes the upper
/// one from its transpose.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn mirror_avx2<const N: usize>(simd: pulp::x86::V3, a: &mut [[f64; N]; N]) {
    use core::arch::x86_64::__m256d;
    let avx = simd.avx;
    let mut b = 0;
    while b < N {
        // the diagonal block: column `jj` takes its rows above `jj` from the transpose
        let t = block_transposed(simd, a, b, b);
        let blend = |col: &[f64; N], t: pulp::f64x4, mask: usize| -> pulp::f64x4 {
            let (o, t): (__m256d, __m256d) = (pulp::cast(load4(col, b)), pulp::cast(t));
            pulp::cast(match mask {
                1 => avx._mm256_blend_pd::<0b0001>(o, t),
                2 => avx._mm256_blend_pd::<0b0011>(o, t),
                _ => avx._mm256_blend_pd::<0b0111>(o, t),
            })
        };
        for jj in 1..4 {
            let v = blend(&a[b + jj], t[jj], jj);
            store4(&mut a[b + jj], b, v);
        }
        // the blocks to the right of it, from those below it
        let mut k = b + 4;
        while k < N {
            let rows = block_transposed(simd, a, k, b);
            for kk in 0..4 {
                store4(&mut a[k + kk], b, rows[kk]);
            }
            k += 4;
        }
        b += 4;
    }
}

/// Four entries of a column from row `i`.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn load4<const R: usize>(col: &[f64; R], i: usize) -> pulp::f64x4 {
    pulp::cast(*col[i..].first_chunk::<4>().unwrap())
}

/// `C[i .. i + 4 MR, j .. j + NC] += A[i .. i + 4 MR, :] B[:, j .. j + NC]`, in registers.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
fn tile<
    const ADD: bool,
    const MR: usize,
    const NC: usize,
    const R: usize,
    const K: usize,
    const N: usize,
>(
    simd: pulp::x86::V3,
    c: &mut [[f64; R]; N],
    a: &[[f64; R]; K],
    b: &[[f64; K]; N],
    i: usize,
    j: usize,
) {
    // (plain loops: `core::array::from_fn` is not always inlined)
    let zero = simd.splat_f64x4(0.0);
    let mut acc = [[zero; MR]; NC];
    if ADD {
        for jj in 0..NC {
            for m in 0..MR {
                acc[jj][m] = load4(&c[j + jj], i + 4 * m);
            }
        }
    }
    for k in 0..K {
        let mut col = [zero; MR];
        for m in 0..MR {
            col[m] = load4(&a[k], i + 4 * m);
        }
        for jj in 0..NC {
            let s = simd.splat_f64x4(b[j + jj][k]);
            for m in 0..MR {
                acc[jj][m] = simd.mul_add_f64x4(s, col[m], acc[jj][m]);
            }
        }
    }
    for jj in 0..NC {
        for m in 0..MR {
            let v: [f64; 4] = pulp::cast(acc[jj][m]);
            c[j + jj][i + 4 * m..i + 4 * m + 4].copy_from_slice(&v);
        }
    }
}

#[inline(always)]
fn kernel<const NX: usize, const NU: usize>(
    f: impl MulAdd,
    input: &KnotInput<'_, NX, NU>,
    curvature: impl AddCurvature<NX, NU>,
    out: KnotOutput<'_, NX, NU>,
    scratch: &mut Scratch<NX, NU>,
) -> Result<KnotSummary, Failure> {
    let v = &input.vxx_next.data.0;
    let (fx, fu) = (&input.fx.data.0, &input.fu.data.0);
    let (g, h) = (input.gradient, input.hessians);
    // the value gradient at the state the dynamics reach, x_{t+1} + gap
    let mut lambda = *input.vx_next;
    if let Some(gap) = input.gap {
        gemv(f, &mut lambda.data.0[0], v, &gap.data.0[0]);
    }
    let lambda_col = &lambda.data.0[0];
    // W_u = V_xx F_u, column by column (W_x = V_xx F_x comes after the factorisation)
    let Scratch { wx, wu, fx_t, fu_t } = scratch;
    f.product::<NX, NX, NU>(wu, v, fu);
    // the rows of F_x and F_u as columns
    f.transpose(fx, fx_t);
    f.transpose(fu, fu_t);
    // only lower triangles are read from here on: l_xx enters V_xx additively, so its
    // symmetric part is what the symmetrised V_xx of the plain formulas sees (and a NaN
    // anywhere in it still reaches the finite check)
    // (Q_xx and Q_x are built where V_xx and V_x go, and updated there in place: no copies
    // of the NX x NX blocks)
    // (the entries above the diagonal are left as they were: the products below may add to
    // some of them, the mirroring at the end overwrites them)
    let qxx = out.vxx;
    let lxx = &h.lxx.data.0;
    if input.lxx_symmetric {
        qxx.data.0 = *lxx;
    } else {
        for c in 0..NX {
            qxx.data.0[c][c] = lxx[c][c];
            for r in c + 1..NX {
                qxx.data.0[c][r] = 0.5 * (lxx[c][r] + lxx[r][c]);
            }
        }
    }
    let mut qxu = h.lux.transpose();
    let mut quu = h.luu;
    let qx = out.vx;
    *qx = g.lx;
    let mut qu = g.lu;
    // what the step needs first, so that the factorisation's chain of square roots,
    // divisions and substitutions starts early and the largest products (Q_xx's), which do
    // not depend on it, run while it waits (out of order); DDP's term goes into Q_xx before
    // F_x' W_x does
    f.gemm::<false, NX, NX, NU>(&mut qxu.data.0, fx_t, wu);
    f.gemm::<false, NU, NX, NU>(&mut quu.data.0, fu_t, wu);
    gemv(f, &mut qu.data.0[0], fu_t, lambda_col);
    curvature.add(&lambda, qxx, &mut qxu, &mut quu);

    let mut quu_reg = quu;
    for i in 0..NU {
        quu_reg[(i, i)] += input.mu;
    }
    // the factor L (lower triangle, column-major) of Q_uu + mu I, or of its free block with
    // the clamped rows and columns those of the identity
    // (and the inverses of its diagonal, the Cholesky's own where it ran here)
    let (l, inv, k, clamped) = match input.bounds {
        None => {
            let (l, inv) =
                cholesky(f, &quu_reg.data.0).ok_or_else(|| refusal(&quu_reg, &qu, &qxu))?;
            let mut k = -qu;
            solve_factored(f, &l, &inv, &mut k.data.0[0]);
            (l, inv, k, [false; NU])
        }
        Some((b, u)) => {
            let qp = boxqp::solve(&quu_reg, &qu, &(b.lower - u), &(b.upper - u), out.k)
                .ok_or_else(|| refusal(&quu_reg, &qu, &qxu))?;
            let l = qp.free_factor.l_dirty().data.0;
            let mut inv = [0.0; NU];
            for i in 0..NU {
                inv[i] = 1.0 / l[i][i];
            }
            (l, inv, qp.x, qp.clamped)
        }
    };
    // K' = -Q_xu (Q_uu + mu I)^{-1}, zero in the clamped columns: K' L L' = -Q_xu, solved
    // first for Z = K' L (forward over the columns), then for K' (backward)
    let mut kt = [[0.0; NX]; NU];
    for i in 0..NU {
        if clamped[i] {
            continue;
        }
        let mut z = qxu.data.0[i].map(|e| -e);
        for j in 0..i {
            axpy(f, &mut z, -l[j][i], &kt[j]);
        }
        kt[i] = z.map(|e| e * inv[i]);
    }
    for i in (0..NU).rev() {
        if clamped[i] {
            continue;
        }
        let mut z = kt[i];
        for j in i + 1..NU {
            axpy(f, &mut z, -l[i][j], &kt[j]);
        }
        kt[i] = z.map(|e| e * inv[i]);
    }

    // Q_xx = l_xx + F_x' V_xx F_x (+ DDP's term) and Q_x: Q_xx and, below, V_xx are
    // symmetric, so their lower triangles are computed, and the upper one of V_xx mirrored
    // at the end
    f.product::<NX, NX, NX>(wx, v, fx);
    f.gemm::<true, NX, NX, NX>(&mut qxx.data.0, fx_t, wx);
    gemv(f, &mut qx.data.0[0], fx_t, lambda_col);
    // V_x = Q_x + K' (Q_uu k + Q_u) + Q_xu k
    let quu_k = quu * k;
    let vx = qx;
    for i in 0..NU {
        axpy(f, &mut vx.data.0[0], quu_k[i] + qu[i], &kt[i]);
        axpy(f, &mut vx.data.0[0], k[i], &qxu.data.0[i]);
    }
    // V_xx = Q_xx + M K + K' Q_xu' with M = K' Q_uu + Q_xu
    let mut m = qxu.data.0;
    for i in 0..NU {
        for j in 0..NU {
            axpy(f, &mut m[i], quu[(j, i)], &kt[j]);
        }
    }
    // K here, written out only once the value function is known finite: a failed pass
    // leaves the gains of the last successful one
    let mut gain = [[0.0; NU]; NX];
    f.transpose(&kt, &mut gain);
    let mut qux = SMatrix::<f64, NU, NX>::zeros();
    f.transpose(&qxu.data.0, &mut qux.data.0);
    let vxx = qxx;
    f.gemm::<true, NX, NU, NX>(&mut vxx.data.0, &m, &gain);
    f.gemm::<true, NX, NU, NX>(&mut vxx.data.0, &kt, &qux.data.0);
    f.mirror(&mut vxx.data.0);
    // `e * 0` is zero for finite `e` and NaN for an infinity or NaN, so a sum of them per row
    // is zero exactly when the row is finite: plain multiply-adds over the columns, which
    // vectorise (a check per entry with `is_finite` did not, well)
    let mut probe = [0.0; NX];
    axpy(f, &mut probe, 0.0, &vx.data.0[0]);
    for col in &vxx.data.0 {
        axpy(f, &mut probe, 0.0, col);
    }
    let mut finite = true;
    for p in probe {
        finite &= p == 0.0;
    }
    if !finite {
        return Err(Failure::NonFinite);
    }
    out.gain.data.0 = gain;
    *out.k = k;
    *out.clamped = clamped;
    Ok(KnotSummary::new(&qu, &k, &quu_k, &clamped))
}

/// Why the step's factorisation refused: a non-finite `Q_uu`, `Q_u` or `Q_xu` (which no `mu`
/// makes finite), or else an indefinite `Q_uu + mu I`. Off the hot path: only on a refusal.
#[cold]
fn refusal<const NX: usize, const NU: usize>(
    quu: &SMatrix<f64, NU, NU>,
    qu: &SVector<f64, NU>,
    qxu: &SMatrix<f64, NX, NU>,
) -> Failure {
    let finite = |s: &[f64]| s.iter().all(|v| v.is_finite());
    if finite(quu.as_slice()) && finite(qu.as_slice()) && finite(qxu.as_slice()) {
        Failure::Indefinite
    } else {
        Failure::NonFinite
    }
}

/// The Cholesky factor `L` (lower triangle of column-major storage, the upper left zero) of a
/// symmetric `N x N` matrix and the inverses of its diagonal, or `None` unless it is positive
/// definite (a pivot that is not positive, NaN included).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn cholesky<const N: usize>(
    f: impl MulAdd,
    a: &[[f64; N]; N],
) -> Option<([[f64; N]; N], [f64; N])> {
    let mut l = [[0.0; N]; N];
    let mut inverses = [0.0; N];
    for j in 0..N {
        let mut diag = a[j][j];
        for p in 0..j {
            diag = f.mul_add(-l[p][j], l[p][j], diag);
        }
        // refuses a pivot that is not positive, NaN included
        if diag.is_nan() || diag <= 0.0 {
            return None;
        }
        // the root and the reciprocal of the pivot side by side, then 1 / sqrt(d) =
        // sqrt(d) / d: one multiply after both instead of a division after the root, on the
        // chain every later column waits for
        let ljj = sqrt(diag);
        l[j][j] = ljj;
        let inv = ljj * (1.0 / diag);
        inverses[j] = inv;
        for i in j + 1..N {
            let mut s = a[j][i];
            for p in 0..j {
                s = f.mul_add(-l[p][i], l[p][j], s);
            }
            l[j][i] = s * inv;
        }
    }
    Some((l, inverses))
}

/// `x <- (L L')^{-1} x` in place, given `L` and the inverses of its diagonal (multiplies
/// instead of divides on the substitution's dependent chain).
#[inline(always)]
fn solve_factored<const N: usize>(
    f: impl MulAdd,
    l: &[[f64; N]; N],
    inv: &[f64; N],
    x: &mut [f64; N],
) {
    for i in 0..N {
        let mut s = x[i];
        for j in 0..i {
            s = f.mul_add(-l[j][i], x[j], s);
        }
        x[i] = s * inv[i];
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for j in i + 1..N {
            s = f.mul_add(-l[i][j], x[j], s);
        }
        x[i] = s * inv[i];
    }
}

#[inline(always)]
fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Cholesky;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    const NX: usize = 12;
    const NU: usize = 4;

    /// The backward-pass knot as the solver computed it before this kernel: nalgebra's
    /// fixed-size products, `Q_ux` untransposed, nalgebra's Cholesky (the test oracle).
    #[allow(clippy::type_complexity)]
    fn oracle<const NX: usize, const NU: usize>(
        input: &KnotInput<'_, NX, NU>,
        warm: &SVector<f64, NU>,
        hessian: Option<&(
            SMatrix<f64, NX, NX>,
            SMatrix<f64, NU, NX>,
            SMatrix<f64, NU, NU>,
        )>,
    ) -> Option<(
        SVector<f64, NX>,
        SMatrix<f64, NX, NX>,
        SVector<f64, NU>,
        SMatrix<f64, NU, NX>,
        [bool; NU],
        KnotSummary,
    )> {
        let vxx_next = *input.vxx_next;
        let vx_next = match input.gap {
            None => *input.vx_next,
            Some(g) => input.vx_next + vxx_next * g,
        };
        let (fx, fu, d) = (input.fx, input.fu, input.gradient);
        let vxx_fx = vxx_next * fx;
        let vxx_fu = vxx_next * fu;
        let mut qxx = d.lxx + fx.tr_mul(&vxx_fx);
        let mut qux = d.lux + fu.tr_mul(&vxx_fx);
        let mut quu = d.luu + fu.tr_mul(&vxx_fu);
        let qx = d.lx + fx.tr_mul(&vx_next);
        let qu = d.lu + fu.tr_mul(&vx_next);
        if let Some((hxx, hux, huu)) = hessian {
            qxx += hxx;
            qux += hux;
            quu += huu;
        }
        let mut quu_reg = quu;
        for i in 0..NU {
            quu_reg[(i, i)] += input.mu;
        }
        let (k, gain, clamped) = match input.bounds {
            None => {
                let chol = Cholesky::new(quu_reg)?;
                (-chol.solve(&qu), -chol.solve(&qux), [false; NU])
            }
            Some((b, u)) => {
                let qp = boxqp::solve(&quu_reg, &qu, &(b.lower - u), &(b.upper - u), warm)?;
                let mut rhs = qux;
                for i in 0..NU {
                    if qp.clamped[i] {
                        rhs.row_mut(i).fill(0.0);
                    }
                }
                (qp.x, -qp.free_factor.solve(&rhs), qp.clamped)
            }
        };
        let quu_k = quu * k;
        let vx = qx + gain.tr_mul(&(quu_k + qu)) + qux.tr_mul(&k);
        let qux_k = qux.tr_mul(&gain);
        let vxx = qxx + gain.tr_mul(&(quu * gain)) + qux_k + qux_k.transpose();
        let vxx = (vxx + vxx.transpose()) * 0.5;
        if !(vx.iter().all(|v| v.is_finite()) && vxx.iter().all(|v| v.is_finite())) {
            return None;
        }
        let summary = KnotSummary::new(&qu, &k, &quu_k, &clamped);
        Some((vx, vxx, k, gain, clamped, summary))
    }

    fn gauss<const R: usize, const C: usize>(rng: &mut StdRng, scale: f64) -> SMatrix<f64, R, C> {
        SMatrix::from_fn(|_, _| scale * rng.sample::<f64, _>(StandardNormal))
    }

    fn spd<const N: usize>(rng: &mut StdRng, floor: f64) -> SMatrix<f64, N, N> {
        let a = gauss::<N, N>(rng, 1.0);
        a * a.transpose() + SMatrix::identity() * floor
    }

    /// The largest difference relative to the largest entry of the oracle's value.
    fn relative<const R: usize, const C: usize>(
        got: &SMatrix<f64, R, C>,
        want: &SMatrix<f64, R, C>,
    ) -> f64 {
        (got - want).amax() / want.amax().max(f64::MIN_POSITIVE)
    }

    /// Both builds of the kernel (the dispatched one and the baseline one) against the
    /// oracle on seeded random knots: SPD `V_xx`, `l_xx`, `l_uu`, random dynamics, open and
    /// closed gaps, with and without regularisation, a DDP term, and bounds that clamp some,
    /// all or none of the controls. At the sizes the solver meets most (12, 4), at sizes that
    /// are no multiple of the vector width (6, 3: the plain loops in the dispatched build too)
    /// and mixed (8, 2: vectors for the `nx`-long columns, loops for the `nu`-long ones).
    #[test]
    fn kernel_matches_the_nalgebra_arithmetic() {
        matches_the_nalgebra_arithmetic::<12, 4>(9, 20);
        matches_the_nalgebra_arithmetic::<6, 3>(11, 20);
        matches_the_nalgebra_arithmetic::<8, 2>(12, 20);
        // the AVX-512 build's other row blocks: sixteen (two `f64x8`), twenty (and a
        // remainder of four) and four rows (one `f64x4`)
        // (at nx = 20 the random boxes clamp fewer controls partly)
        matches_the_nalgebra_arithmetic::<16, 5>(13, 20);
        matches_the_nalgebra_arithmetic::<20, 3>(14, 5);
        matches_the_nalgebra_arithmetic::<4, 2>(15, 20);
    }

    /// `partly` is how many of the 400 cases must have some but not all controls clamped.
    fn matches_the_nalgebra_arithmetic<const NX: usize, const NU: usize>(seed: u64, partly: usize) {
        let mut rng = StdRng::seed_from_u64(seed);
        let (mut worst, mut partly_clamped, mut fully_clamped, mut cases) = (0.0f64, 0, 0, 0);
        for case in 0..400 {
            let vxx_next = spd::<NX>(&mut rng, 0.1);
            let vx_next = gauss::<NX, 1>(&mut rng, 1.0);
            let gap = gauss::<NX, 1>(&mut rng, 0.1);
            let fx = SMatrix::<f64, NX, NX>::identity() + gauss::<NX, NX>(&mut rng, 0.2);
            let fu = gauss::<NX, NU>(&mut rng, 0.5);
            let a = gauss::<NX, NX>(&mut rng, 1.0);
            let b = gauss::<NX, NX>(&mut rng, 1.0);
            let symmetric = case % 6 == 5;
            let stage = StageDerivatives {
                lx: gauss(&mut rng, 1.0),
                lu: gauss(&mut rng, 1.0),
                // not quite symmetric: the kernel reads its symmetric part, as the old
                // arithmetic's symmetrised V_xx did; exactly symmetric, and said to be,
                // in every sixth case
                lxx: if symmetric {
                    a * a.transpose()
                } else {
                    a * a.transpose() + (b - b.transpose()) * 0.1
                },
                lux: gauss(&mut rng, 0.3),
                luu: spd::<NU>(&mut rng, 0.1),
            };
            let u = gauss::<NU, 1>(&mut rng, 1.0);
            // a narrow box now and then, so that every control is clamped
            let narrow = case % 7 == 1;
            let half_width = SVector::<f64, NU>::from_fn(|_, _| {
                if narrow {
                    1e-3
                } else {
                    rng.random_range(0.02..1.5)
                }
            });
            let bounds = ControlBounds {
                lower: u - half_width,
                upper: u + half_width,
            };
            let warm = gauss::<NU, 1>(&mut rng, 0.5);
            let hxx = spd::<NX>(&mut rng, 0.0) * 0.1;
            let hessian = (
                hxx,
                gauss::<NU, NX>(&mut rng, 0.1),
                spd::<NU>(&mut rng, 0.0) * 0.1,
            );
            let bounded = case % 2 == 1;
            let input = KnotInput {
                vx_next: &vx_next,
                vxx_next: &vxx_next,
                gap: (case % 3 == 0).then_some(&gap),
                fx: &fx,
                fu: &fu,
                gradient: &stage,
                hessians: &stage,
                lxx_symmetric: symmetric,
                mu: if case % 5 == 0 { 1e-3 } else { 0.0 },
                bounds: bounded.then_some((&bounds, &u)),
            };
            let with_term = case % 4 < 2;
            let want = oracle(&input, &warm, with_term.then_some(&hessian)).unwrap();
            let add = |_: &SVector<f64, NX>,
                       qxx: &mut SMatrix<f64, NX, NX>,
                       qxu: &mut SMatrix<f64, NX, NU>,
                       quu: &mut SMatrix<f64, NU, NU>| {
                if with_term {
                    *qxx += hessian.0;
                    *qxu += hessian.1.transpose();
                    *quu += hessian.2;
                }
            };
            for build in 0..3 {
                let (mut vx, mut vxx, mut k, mut gain) = (
                    SVector::zeros(),
                    SMatrix::zeros(),
                    warm,
                    SMatrix::from_element(f64::NAN),
                );
                let mut clamped = [false; NU];
                let out = KnotOutput {
                    vx: &mut vx,
                    vxx: &mut vxx,
                    k: &mut k,
                    gain: &mut gain,
                    clamped: &mut clamped,
                };
                let summary = match build {
                    0 => backward(Isa::detect(), &input, add, out, &mut Scratch::default()),
                    #[cfg(all(feature = "std", target_arch = "x86_64"))]
                    1 => match pulp::x86::V3::try_new() {
                        // the AVX2 build, which the dispatch passes over where AVX-512 is
                        Some(simd) => {
                            backward(Isa::Avx2(simd), &input, add, out, &mut Scratch::default())
                        }
                        None => continue,
                    },
                    _ => backward(Isa::Baseline, &input, add, out, &mut Scratch::default()),
                }
                .unwrap();
                assert_eq!(clamped, want.4, "case {case}");
                assert_eq!(summary.clamped, want.5.clamped);
                assert_eq!(vxx, vxx.transpose(), "V_xx exactly symmetric");
                let scalars = |s: &KnotSummary| SVector::<f64, 3>::new(s.dg, s.dq, s.gradient);
                let errors = [
                    relative(&vx, &want.0),
                    relative(&vxx, &want.1),
                    relative(&k, &want.2),
                    relative(&gain, &want.3),
                    relative(&scalars(&summary), &scalars(&want.5)),
                ];
                worst = errors.iter().fold(worst, |w, &e| w.max(e));
                assert!(errors.iter().all(|&e| e < 1e-12), "case {case}: {errors:?}");
            }
            let n_clamped = want.5.clamped;
            partly_clamped += usize::from(n_clamped > 0 && n_clamped < NU);
            fully_clamped += usize::from(n_clamped == NU);
            cases += 1;
        }
        // the bounds must have exercised the clamped paths
        assert!(
            partly_clamped > partly && fully_clamped > 0,
            "{partly_clamped} {fully_clamped}"
        );
        assert_eq!(cases, 400);
        eprintln!("{NX} x {NU}: worst relative difference {worst:e}");
    }

    /// An indefinite `Q_uu` (bounded or not), a non-finite input and a value function that
    /// overflows are refused, as the oracle refuses them, each for its reason; the step's
    /// outputs (`k`, `K`, the clamped set) are left as they were, finite.
    #[test]
    fn refuses_what_the_oracle_refuses() {
        let mut rng = StdRng::seed_from_u64(10);
        let vxx_next = spd::<NX>(&mut rng, 0.1);
        let vx_next = gauss::<NX, 1>(&mut rng, 1.0);
        let fu = gauss::<NX, NU>(&mut rng, 0.1);
        let u = SVector::<f64, NU>::zeros();
        let wide = ControlBounds {
            lower: SVector::from_element(-1e3),
            upper: SVector::from_element(1e3),
        };
        let warm = SVector::from_element(0.25);
        let none = |_: &SVector<f64, NX>,
                    _: &mut SMatrix<f64, NX, NX>,
                    _: &mut SMatrix<f64, NX, NU>,
                    _: &mut SMatrix<f64, NU, NU>| {};
        for case in ["indefinite", "nan", "overflow"] {
            let mut stage = StageDerivatives {
                lx: gauss(&mut rng, 1.0),
                lu: gauss(&mut rng, 1.0),
                lxx: SMatrix::identity(),
                lux: SMatrix::zeros(),
                luu: -SMatrix::identity() * 10.0,
            };
            let mut fx = SMatrix::<f64, NX, NX>::identity();
            let mut vxx_next = vxx_next;
            let want = match case {
                "indefinite" => Failure::Indefinite,
                "nan" => {
                    stage.luu = SMatrix::identity();
                    stage.lxx[(3, 5)] = f64::NAN;
                    Failure::NonFinite
                }
                _ => {
                    // Q_uu finite and positive definite, Q_xu = F_x' V_xx F_u infinite: so
                    // are K and V_xx
                    stage.luu = SMatrix::identity();
                    fx *= 1e300;
                    vxx_next *= 1e10;
                    Failure::NonFinite
                }
            };
            for bounds in [None, Some((&wide, &u))] {
                let input = KnotInput {
                    vx_next: &vx_next,
                    vxx_next: &vxx_next,
                    gap: None,
                    fx: &fx,
                    fu: &fu,
                    gradient: &stage,
                    hessians: &stage,
                    lxx_symmetric: false,
                    mu: 0.0,
                    bounds,
                };
                assert!(oracle(&input, &warm, None).is_none(), "{case}");
                let before = SMatrix::<f64, NU, NX>::from_element(7.0);
                let (mut vx, mut vxx, mut k, mut gain) =
                    (SVector::zeros(), SMatrix::zeros(), warm, before);
                let mut clamped = [false; NU];
                let out = KnotOutput {
                    vx: &mut vx,
                    vxx: &mut vxx,
                    k: &mut k,
                    gain: &mut gain,
                    clamped: &mut clamped,
                };
                let got = backward(Isa::detect(), &input, none, out, &mut Scratch::default());
                assert_eq!(got, Err(want), "{case}, bounded {}", bounds.is_some());
                assert_eq!(gain, before, "{case}: the gain was overwritten");
                assert_eq!(k, warm, "{case}: k was overwritten");
                assert_eq!(clamped, [false; NU]);
            }
        }
    }
}
