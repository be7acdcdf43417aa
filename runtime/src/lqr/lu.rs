//! The LU factorisation the Riccati and Lyapunov solvers reuse: faer's blocked LU above
//! [`SMALL_LU`], an unblocked column-slice LU in faer's layout below it, with the singularity
//! test, the solves and the transposed inverse.

use faer::dyn_stack::{MemStack, StackReq};
use faer::linalg::lu::partial_pivoting as plu;
use faer::linalg::triangular_solve;
use faer::mat::AsMatMut;
use faer::perm::PermRef;
use faer::reborrow::ReborrowMut;
use faer::{Mat, MatMut};

use crate::lqr::dense::{PAR, shift_diag};
use crate::lqr::{LqrError, Operand};

/// Up to this order [`Lu`] uses its own unblocked factorisation instead of faer's (measured
/// faster at n = 4 and 16; larger orders keep faer's blocked LU).
pub(crate) const SMALL_LU: usize = 16;

/// Up to this order [`Lu::inverse`] solves against `I` (`2 n³` flops) rather than calling
/// faer's inverse (`4/3 n³`: both triangular inverses and their product), whose triangular
/// kernels are the slower ones at these orders: single-threaded medians of 31 x 200 calls,
/// solve / inverse 5.3 / 9.2 µs at n = 32, 25 / 36 µs at 64, 170 / 220 µs at 128, but
/// 1.55 / 1.19 ms at 256.
const SOLVE_INVERSE_UP_TO: usize = 128;

/// An LU factorisation with its permutation, reusable.
#[derive(Debug)]
pub(crate) struct Lu {
    /// The matrix to factor, overwritten by its factors.
    pub(crate) lu: Mat<f64>,
    fwd: Vec<usize>,
    inv: Vec<usize>,
}

impl Lu {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            lu: Mat::zeros(n, n),
            fwd: vec![0; n],
            inv: vec![0; n],
        }
    }

    /// Factors the matrix already stored in `self.lu`.
    pub(crate) fn factor(&mut self, what: Operand, stack: &mut MemStack) -> Result<(), LqrError> {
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
    pub(crate) fn gather_rows(&self, dst: &mut Mat<f64>, off: usize, src: &Mat<f64>) {
        for j in 0..src.ncols() {
            let s = src.col_as_slice(j);
            for (d, &f) in dst.col_as_slice_mut(off + j).iter_mut().zip(&self.fwd) {
                *d = s[f];
            }
        }
    }

    /// `rhs <- U^{-1} L^{-1} rhs` for a right-hand side already permuted by [`Self::gather_rows`].
    pub(crate) fn solve_permuted(&self, mut rhs: MatMut<'_, f64>) {
        triangular_solve::solve_unit_lower_triangular_in_place(self.lu.as_ref(), rhs.rb_mut(), PAR);
        triangular_solve::solve_upper_triangular_in_place(self.lu.as_ref(), rhs, PAR);
    }

    /// `ln |det M|` of the factored matrix (the pivots' logarithms).
    pub(crate) fn ln_abs_det(&self) -> f64 {
        (0..self.lu.nrows())
            .map(|i| self.lu[(i, i)].abs().ln())
            .sum()
    }

    fn perm(&self) -> PermRef<'_, usize> {
        PermRef::new_checked(&self.fwd, &self.inv, self.lu.nrows())
    }

    /// `rhs <- M^{-1} rhs`.
    pub(crate) fn solve(&self, rhs: MatMut<'_, f64>, stack: &mut MemStack) {
        plu::solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            self.perm(),
            rhs,
            PAR,
            stack,
        );
    }

    /// `dst <- M^{-1}`, or `M^{-T}` with `transposed`: solves against `I` up to
    /// [`SOLVE_INVERSE_UP_TO`], faer's inverse above (into `dst` itself unless transposed).
    pub(crate) fn inverse(&self, mut dst: MatMut<'_, f64>, transposed: bool, stack: &mut MemStack) {
        let n = self.lu.nrows();
        if n <= SOLVE_INVERSE_UP_TO {
            dst.fill(0.0);
            shift_diag(dst.rb_mut(), 1.0);
            if transposed {
                self.solve_t(dst, stack);
            } else {
                self.solve(dst, stack);
            }
        } else if !transposed {
            plu::inverse::inverse(
                dst,
                self.lu.as_ref(),
                self.lu.as_ref(),
                self.perm(),
                PAR,
                stack,
            );
        } else {
            let (mut inv, stack) = faer::linalg::temp_mat_zeroed::<f64, _, _>(n, n, stack);
            let mut inv = inv.as_mat_mut();
            plu::inverse::inverse(
                inv.rb_mut(),
                self.lu.as_ref(),
                self.lu.as_ref(),
                self.perm(),
                PAR,
                stack,
            );
            dst.copy_from(inv.transpose());
        }
    }

    /// The scratch [`Self::factor`] and [`Self::inverse`] need at order `n`.
    pub(crate) fn scratch(n: usize) -> StackReq {
        StackReq::any_of(&[
            plu::factor::lu_in_place_scratch::<usize, f64>(n, n, PAR, Default::default()),
            plu::solve::solve_transpose_in_place_scratch::<usize, f64>(n, n, PAR),
            plu::solve::solve_in_place_scratch::<usize, f64>(n, n, PAR),
            StackReq::all_of(&[
                faer::linalg::temp_mat_scratch::<f64>(n, n),
                plu::inverse::inverse_scratch::<usize, f64>(n, PAR),
            ]),
        ])
    }

    /// `rhs <- M^{-T} rhs`.
    pub(crate) fn solve_t(&self, rhs: MatMut<'_, f64>, stack: &mut MemStack) {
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
