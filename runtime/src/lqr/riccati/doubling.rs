//! Structure-preserving doubling: the CARE's Cayley start with its shift, and the iteration
//! both equations share (see the module docs of [`super`] for the formulas).

use faer::dyn_stack::MemStack;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatRef};

use super::options::RiccatiOptions;
use super::solver::RiccatiSolver;
use crate::check::{all_finite, symmetrize};
use crate::lqr::LqrError;
use crate::lqr::Operand;
use crate::lqr::dense::{
    cholesky, diff2, fro, mul, scaled_transpose, set_scaled_identity, shift_diag, sym_with,
};

impl RiccatiSolver {
    /// The geometric mean of the moduli of the Hamiltonian's eigenvalues (±λ of the optimal
    /// closed loop), `|det Ham|^{1/(2n)}` with `det Ham = (-1)^n det A det(A' + Q A^{-1} G)`;
    /// `None` when `A` is (numerically) singular. Needs `bt` from `form_g`; uses
    /// `lu_a`, `ls`, `t1` and `t2` (`lr` keeps chol(R) for the residuals).
    pub(super) fn hamiltonian_geo_mean(
        &mut self,
        a: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
    ) -> Option<f64> {
        let (n, m) = (self.n, self.m);
        let stack = MemStack::new(&mut self.mem);
        self.lu_a.lu.copy_from(a);
        self.lu_a.factor(Operand::A, stack).ok()?;
        // det(A' + Q A^{-1} Y'Y) = det A · det(I_m + Z'QZ), Z = A^{-1} Y' (Sylvester), with
        // Y = L_R^{-1} B' still in `bt` from `form_g`: one n x n LU and an m x m Cholesky.
        let mut z = self.t1.as_mut().subcols_mut(0, m);
        z.copy_from(self.bt.transpose());
        self.lu_a.solve(z.rb_mut(), stack);
        let mut qz = self.t2.as_mut().subcols_mut(0, m);
        mul(qz.rb_mut(), Accum::Replace, q, z.rb(), 1.0);
        mul(
            self.ls.as_mut(),
            Accum::Replace,
            z.rb().transpose(),
            qz.rb(),
            1.0,
        );
        shift_diag(self.ls.as_mut(), 1.0);
        symmetrize(self.ls.as_mut());
        if !cholesky(self.ls.as_mut(), stack) {
            return None;
        }
        let ln_det_s: f64 = (0..m).map(|i| 2.0 * self.ls[(i, i)].ln()).sum();
        Some(((2.0 * self.lu_a.ln_abs_det() + ln_det_s) / (2 * n) as f64).exp())
    }

    /// The Cayley transform of the CARE into the SDA start `(E_0, G_0, H_0)`.
    pub(super) fn cayley(
        &mut self,
        a: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        gamma: f64,
    ) -> Result<(), LqrError> {
        let stack = MemStack::new(&mut self.mem);
        // A_γ = A - γI, factored in lu_a.
        self.lu_a.lu.copy_from(a);
        shift_diag(self.lu_a.lu.as_mut(), -gamma);
        self.lu_a.factor(Operand::ShiftedA, stack)?;
        // X1 = A_γ^{-1} G  (t1)
        self.t1.copy_from(&self.g);
        self.lu_a.solve(self.t1.as_mut(), stack);
        // W_γ = A_γ' + Q X1, factored in lu_w.
        self.lu_w.lu.copy_from(a.transpose());
        shift_diag(self.lu_w.lu.as_mut(), -gamma);
        mul(self.lu_w.lu.as_mut(), Accum::Add, q, self.t1.as_ref(), 1.0);
        self.lu_w.factor(Operand::CayleyW, stack)?;
        // E_0 = I + 2γ W_γ^{-T}
        set_scaled_identity(&mut self.e, 2.0 * gamma);
        self.lu_w.solve_t(self.e.as_mut(), stack);
        shift_diag(self.e.as_mut(), 1.0);
        // G_0 = 2γ X1 W_γ^{-1} = 2γ (W_γ^{-T} X1')'
        self.t2.copy_from(self.t1.transpose());
        self.lu_w.solve_t(self.t2.as_mut(), stack);
        scaled_transpose(&mut self.g, &self.t2, 2.0 * gamma);
        symmetrize(self.g.as_mut());
        // H_0 = 2γ W_γ^{-1} Q A_γ^{-1} = 2γ (A_γ^{-T} (W_γ^{-1} Q)')'
        self.t1.copy_from(q);
        self.lu_w.solve(self.t1.as_mut(), stack);
        self.t2.copy_from(self.t1.transpose());
        self.lu_a.solve_t(self.t2.as_mut(), stack);
        scaled_transpose(&mut self.h, &self.t2, 2.0 * gamma);
        symmetrize(self.h.as_mut());
        if all_finite(self.e.as_ref()) && all_finite(self.g.as_ref()) && all_finite(self.h.as_ref())
        {
            Ok(())
        } else {
            Err(LqrError::Overflow {
                what: Operand::CayleyTransform,
            })
        }
    }

    /// The SDA iteration on `(e, g, h)` until `H_k` settles; then `h` holds the candidate P.
    /// Returns the step count and whether `E_k` vanished too (which certifies that the limit
    /// is the stabilizing solution; when it has not, a barely stable closed-loop mode may only
    /// be slow, and the caller checks the solution instead).
    pub(super) fn doubling(
        &mut self,
        opts: &RiccatiOptions,
        e0: f64,
    ) -> Result<(usize, bool), LqrError> {
        let n = self.n;
        let mut prev = f64::INFINITY;
        for it in 1..=opts.max_iterations {
            let stack = MemStack::new(&mut self.mem);
            // W = I + G H
            mul(
                self.lu_w.lu.as_mut(),
                Accum::Replace,
                self.g.as_ref(),
                self.h.as_ref(),
                1.0,
            );
            shift_diag(self.lu_w.lu.as_mut(), 1.0);
            self.lu_w.factor(Operand::DoublingStep, stack)?;
            // [Y1, Y2] = W^{-1} [E, G]
            // (the row permutation applied while copying, then the two triangular solves)
            self.lu_w.gather_rows(&mut self.rhs, 0, &self.e);
            self.lu_w.gather_rows(&mut self.rhs, n, &self.g);
            self.lu_w.solve_permuted(self.rhs.as_mut());
            let y1 = self.rhs.as_ref().subcols(0, n);
            let y2 = self.rhs.as_ref().subcols(n, n);
            // H_{k+1} = H + E' (H Y1)  -> t2
            mul(self.t1.as_mut(), Accum::Replace, self.h.as_ref(), y1, 1.0);
            self.t2.copy_from(&self.h);
            let (e, t1) = (self.e.as_ref(), self.t1.as_ref());
            mul(self.t2.as_mut(), Accum::Add, e.transpose(), t1, 1.0);
            sym_with(&mut self.t2, &mut self.lu_w.lu);
            // G_{k+1} = G + (E Y2) E'
            mul(self.t1.as_mut(), Accum::Replace, self.e.as_ref(), y2, 1.0);
            let (e, t1) = (self.e.as_ref(), self.t1.as_ref());
            mul(self.g.as_mut(), Accum::Add, t1, e.transpose(), 1.0);
            sym_with(&mut self.g, &mut self.lu_w.lu);
            // E_{k+1} = E Y1
            mul(self.t3.as_mut(), Accum::Replace, self.e.as_ref(), y1, 1.0);
            std::mem::swap(&mut self.e, &mut self.t3);
            // change of H
            let diff = diff2(&self.t2, &self.h);
            std::mem::swap(&mut self.h, &mut self.t2);
            let hn = fro(self.h.as_ref());
            // finite norms <=> finite entries
            let en = fro(self.e.as_ref());
            if !hn.is_finite() || !en.is_finite() || !fro(self.g.as_ref()).is_finite() {
                return Err(LqrError::Overflow {
                    what: Operand::DoublingIterate,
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
                // E not vanished: the limit may not be stabilizing, or a barely stable mode
                // only decays slowly (ρ^{2^k} with ρ = 1 - 1e-8); the caller checks P.
                return Ok((it, en <= 1e-6 * e0));
            }
            prev = change;
        }
        Err(LqrError::NoConvergence {
            iterations: opts.max_iterations,
            residual: prev,
        })
    }
}
