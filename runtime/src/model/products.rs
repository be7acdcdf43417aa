//! The fixed-size matrix-vector products of the linear models and quadratic costs, as loops
//! that inline: nalgebra's `Matrix * Vector` at these sizes is an out-of-line call, which the
//! solver's sweeps (compiled for the CPU's vector width, `simd::Isa::vectorize`) cannot
//! vectorise; inlined there, the same products run on the build's vectors. The integrators'
//! sensitivity sweeps (`ode`) form their matrix products here for the same reason.

use nalgebra::{SMatrix, SVector};

/// `A x`, accumulated column by column (`y += A[:, j] x_j`, the order nalgebra's product
/// uses).
#[inline(always)]
pub(crate) fn mul<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    x: &SVector<f64, C>,
) -> SVector<f64, R> {
    let mut y = [0.0; R];
    for (col, &xj) in a.data.0.iter().zip(&x.data.0[0]) {
        for (yi, &aij) in y.iter_mut().zip(col) {
            *yi += aij * xj;
        }
    }
    SVector::from(y)
}

/// `A' x`: one dot product per column of `A`.
#[inline(always)]
pub(crate) fn tr_mul<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    x: &SVector<f64, R>,
) -> SVector<f64, C> {
    let mut y = [0.0; C];
    for (yj, col) in y.iter_mut().zip(&a.data.0) {
        *yj = dot_slices(col, &x.data.0[0]);
    }
    SVector::from(y)
}

/// `x' y`, summed in order.
#[inline(always)]
pub(crate) fn dot<const N: usize>(x: &SVector<f64, N>, y: &SVector<f64, N>) -> f64 {
    dot_slices(&x.data.0[0], &y.data.0[0])
}

/// `C += A B`, as axpys down the columns (`C[:, j] += A[:, k] B_kj`), which vectorise.
#[inline(always)]
pub(crate) fn add_product<const R: usize, const K: usize, const C: usize>(
    c: &mut SMatrix<f64, R, C>,
    a: &SMatrix<f64, R, K>,
    b: &SMatrix<f64, K, C>,
) {
    for (cj, bj) in c.data.0.iter_mut().zip(&b.data.0) {
        for (ak, &bkj) in a.data.0.iter().zip(bj) {
            for (cij, &aik) in cj.iter_mut().zip(ak) {
                *cij += aik * bkj;
            }
        }
    }
}

/// The lower triangle (`i >= j`) of `C += A B`, for a symmetric result whose upper triangle
/// is copied from it afterwards: half the work of [`add_product`].
#[inline(always)]
pub(crate) fn add_product_lower<const N: usize, const K: usize>(
    c: &mut SMatrix<f64, N, N>,
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, K, N>,
) {
    for (j, (cj, bj)) in c.data.0.iter_mut().zip(&b.data.0).enumerate() {
        for (ak, &bkj) in a.data.0.iter().zip(bj) {
            for (cij, &aik) in cj[j..].iter_mut().zip(&ak[j..]) {
                *cij += aik * bkj;
            }
        }
    }
}

#[inline(always)]
fn dot_slices(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).fold(0.0, |s, (a, b)| s + a * b)
}
