//! The Newton (Hewer / Kleinman) refinement after doubling: the correction from the Stein /
//! Lyapunov equation of the closed loop, solved by Smith's doubling, and the assembly of the
//! returned solution.

use faer::dyn_stack::MemStack;
use faer::{Accum, Mat, MatRef};

use super::options::{RiccatiOptions, RiccatiSolution};
use super::solver::{Kind, Problem, RiccatiSolver};
use crate::check::symmetrize;
use crate::lqr::LqrError;
use crate::lqr::Operand;
use crate::lqr::dense::{add_to, fro, mul, set_scaled_identity, shift_diag, square, sym_with};
use crate::lqr::lyapunov::{cayley_shift, smith_doubling};

impl RiccatiSolver {
    /// From `h` = P: gain, residual, optional Newton step, solution. The residual matrix, the
    /// refined `P + Δ` and its gain live in the workspace (`res`, `h`, `k1`); only the returned
    /// `P` and `K` are allocated.
    pub(super) fn finish(
        &mut self,
        pr: &Problem<'_>,
        opts: &RiccatiOptions,
        iterations: usize,
    ) -> Result<RiccatiSolution, LqrError> {
        let mut p = self.h.clone();
        symmetrize(p.as_mut());
        let mut k = Mat::zeros(self.m, self.n);
        // Taken out of `self` for the calls below and put back before returning.
        let mut res = std::mem::replace(&mut self.res, Mat::new());
        let mut k1 = std::mem::replace(&mut self.k1, Mat::new());
        let out = self.finish_in(pr, opts, &mut p, &mut k, &mut res, &mut k1);
        self.res = res;
        self.k1 = k1;
        let (residual, newton_steps) = out?;
        if !residual.is_finite() {
            return Err(LqrError::Overflow {
                what: Operand::Residual,
            });
        }
        Ok(RiccatiSolution {
            p,
            k,
            residual,
            iterations,
            newton_steps,
            condition: None,
        })
    }

    /// The body of [`Self::finish`]: `p` in, refined `p` and `k` out; returns the relative
    /// residual and the number of Newton steps kept.
    fn finish_in(
        &mut self,
        pr: &Problem<'_>,
        opts: &RiccatiOptions,
        p: &mut Mat<f64>,
        k: &mut Mat<f64>,
        res: &mut Mat<f64>,
        k1: &mut Mat<f64>,
    ) -> Result<(f64, usize), LqrError> {
        // For the CARE `lr` holds chol(R) from `form_g` (nothing since overwrites it).
        let r_factored = pr.kind == Kind::Continuous;
        let residual =
            self.residual_and_gain(pr, p.as_ref(), k.as_mut(), res.as_mut(), r_factored)?;
        if residual > opts.refine_above
            && self
                .newton_correction(pr, k.as_ref(), res.as_ref(), fro(p.as_ref()))
                .is_ok()
        {
            // t3 holds Δ; P + Δ -> p1 (the `h` buffer, free after doubling)
            let mut p1 = std::mem::replace(&mut self.h, Mat::new());
            p1.copy_from(&*p);
            add_to(p1.as_mut(), self.t3.as_ref());
            symmetrize(p1.as_mut());
            let r1 = self
                .residual_and_gain(pr, p1.as_ref(), k1.as_mut(), res.as_mut(), r_factored)
                .ok()
                .filter(|&r1| r1 < residual);
            if r1.is_some() {
                p.copy_from(&p1);
                k.copy_from(&*k1);
            }
            self.h = p1;
            if let Some(r1) = r1 {
                return Ok((r1, 1));
            }
        }
        Ok((residual, 0))
    }

    /// Newton's iteration from `p` (whose gain is stabilizing), up to `max_steps` steps: every
    /// step is taken (the residual need not decrease monotonically far from the solution)
    /// until the relative residual is at the rounding floor (1e-15) or stops falling near it.
    pub(super) fn newton_from(
        &mut self,
        pr: &Problem<'_>,
        mut p: Mat<f64>,
        max_steps: usize,
    ) -> Result<RiccatiSolution, LqrError> {
        let mut k = Mat::zeros(self.m, self.n);
        let mut res = std::mem::replace(&mut self.res, Mat::new());
        let mut steps = 0;
        let mut residual = f64::INFINITY;
        let out = loop {
            let r = match self.residual_and_gain(pr, p.as_ref(), k.as_mut(), res.as_mut(), false) {
                Ok(r) => r,
                Err(e) => break Err(e),
            };
            if r <= 1e-15 || steps == max_steps || (r < 1e-12 && r >= 0.5 * residual) {
                residual = r;
                break Ok(());
            }
            residual = r;
            if let Err(e) = self.newton_correction(pr, k.as_ref(), res.as_ref(), fro(p.as_ref())) {
                break Err(e);
            }
            add_to(p.as_mut(), self.t3.as_ref());
            symmetrize(p.as_mut());
            steps += 1;
        };
        self.res = res;
        out?;
        Ok(RiccatiSolution {
            p,
            k,
            residual,
            iterations: 0,
            newton_steps: steps,
            condition: None,
        })
    }

    /// The Newton correction Δ into `t3`: `Δ - A_c'ΔA_c = Res` (discrete) or
    /// `A_c'Δ + ΔA_c = -Res` (continuous), with `A_c = A + BK`, by Smith's doubling.
    fn newton_correction(
        &mut self,
        pr: &Problem<'_>,
        k: MatRef<'_, f64>,
        res: MatRef<'_, f64>,
        p_norm: f64,
    ) -> Result<(), LqrError> {
        self.closed_loop(pr, k);
        // g <- M' (the Smith iteration matrix, transposed), h <- X_0
        match pr.kind {
            Kind::Discrete => {
                self.g.copy_from(self.e.transpose());
                self.h.copy_from(res);
            }
            Kind::Continuous => {
                // M = (A_c + γI) U^{-1} = I + 2γ V' with V = U^{-T}, U = A_c - γI; then
                // X_0 = 2γ U^{-T} Res U^{-1} = 2γ V Res V' by two GEMMs (no further solves).
                let gamma = self.closed_loop_cayley()?;
                mul(
                    self.t1.as_mut(),
                    Accum::Replace,
                    res,
                    self.g.transpose(),
                    1.0,
                );
                let (g, t1) = (self.g.as_ref(), self.t1.as_ref());
                mul(self.h.as_mut(), Accum::Replace, g, t1, 2.0 * gamma);
                sym_with(&mut self.h, &mut self.t1);
                self.cayley_v_to_m(gamma);
            }
        }
        // Δ only corrects P: converged once the tail is below rounding relative to |P|
        smith_doubling(
            self.h.as_mut(),
            self.g.as_mut(),
            self.t1.as_mut(),
            self.t2.as_mut(),
            p_norm,
            true,
            64,
        )?;
        std::mem::swap(&mut self.t3, &mut self.h);
        Ok(())
    }

    /// `e <- A_c = A + B K`.
    pub(super) fn closed_loop(&mut self, pr: &Problem<'_>, k: MatRef<'_, f64>) {
        self.e.copy_from(pr.a);
        mul(self.e.as_mut(), Accum::Add, pr.b, k, 1.0);
    }

    /// The Cayley transform of the continuous closed loop `A_c` (in `e`), which maps the open
    /// left half plane into the unit disc: factors `U = A_c - γI` into `lu_a`, puts
    /// `V = U^{-T}` into `g` and returns γ, chosen by [`cayley_shift`].
    pub(super) fn closed_loop_cayley(&mut self) -> Result<f64, LqrError> {
        let n = self.n;
        let stack = MemStack::new(&mut self.mem);
        let e_fro = fro(self.e.as_ref());
        // The CARE's own Cayley shift is the same geometric mean (the Hamiltonian's
        // eigenvalues are ±λ(A_c)), so it is reused when it is set.
        let reuse = self.cayley_gamma;
        let gamma = if reuse > 0.0 && reuse <= cayley_shift(n, e_fro, None) {
            reuse
        } else {
            self.lu_a.lu.copy_from(&self.e);
            let ln_abs_det = self
                .lu_a
                .factor(Operand::ClosedLoop, stack)
                .ok()
                .map(|()| self.lu_a.ln_abs_det());
            cayley_shift(n, e_fro, ln_abs_det)
        };
        self.lu_a.lu.copy_from(&self.e);
        shift_diag(self.lu_a.lu.as_mut(), -gamma);
        self.lu_a.factor(Operand::ShiftedClosedLoop, stack)?;
        set_scaled_identity(&mut self.g, 1.0);
        self.lu_a.solve_t(self.g.as_mut(), stack);
        Ok(gamma)
    }

    /// `g <- I + 2γ g`: from `V` of [`Self::closed_loop_cayley`] to the Cayley matrix `M'`.
    pub(super) fn cayley_v_to_m(&mut self, gamma: f64) {
        let s2 = 2.0 * gamma;
        for j in 0..self.n {
            for x in self.g.col_as_slice_mut(j) {
                *x *= s2;
            }
        }
        shift_diag(self.g.as_mut(), 1.0);
    }

    /// Whether the closed loop `A + BK` is stable (spectral radius below 1, resp. all
    /// eigenvalues in the open left half plane, after the Cayley transform): `M` is squared
    /// until `|M^{2^j}|_F < 1/2`, which proves ρ(M) < 1, within 64 squarings (enough for
    /// ρ(M) = 1 - 1e-15). Costs a GEMM a squaring; run on every candidate doubling returns
    /// (a few squarings when the closed loop is well inside, more for a barely stable mode).
    pub(super) fn closed_loop_stable(&mut self, pr: &Problem<'_>, k: MatRef<'_, f64>) -> bool {
        self.closed_loop_stability(pr, k) == Stability::Stable
    }

    /// [`Self::closed_loop_stable`] with its third answer: the squares of `M` grew past
    /// 1e150 (or overflowed) within [`UNSTABLE_SQUARINGS`] squarings, which only a mode well
    /// outside the stability region does (ρ(M) above about 1 + 3e-4 for a normal `M`; a
    /// stable `M`'s powers are bounded by its eigenvector conditioning). Later growth is left
    /// undecided: a mode within `P`'s accuracy of the boundary may compute slightly outside.
    pub(super) fn closed_loop_stability(
        &mut self,
        pr: &Problem<'_>,
        k: MatRef<'_, f64>,
    ) -> Stability {
        self.closed_loop(pr, k);
        match pr.kind {
            Kind::Discrete => self.g.copy_from(&self.e),
            Kind::Continuous => match self.closed_loop_cayley() {
                Ok(gamma) => self.cayley_v_to_m(gamma),
                Err(_) => return Stability::Undecided,
            },
        }
        for j in 0..64 {
            let mn = fro(self.g.as_ref());
            if mn < 0.5 {
                return Stability::Stable;
            }
            if !mn.is_finite() || mn > 1e150 {
                return if j <= UNSTABLE_SQUARINGS {
                    Stability::Unstable
                } else {
                    Stability::Undecided
                };
            }
            square(&mut self.g, &mut self.t1);
        }
        Stability::Undecided
    }

    /// The eigenvalue of the closed loop `A + BK` farthest outside the stability region
    /// (largest modulus, resp. real part): a mode the control does not move, to working
    /// precision.
    pub(super) fn worst_closed_loop_mode(
        &mut self,
        pr: &Problem<'_>,
        k: MatRef<'_, f64>,
    ) -> (f64, f64) {
        self.closed_loop(pr, k);
        let n = self.n;
        let ac = nalgebra::DMatrix::from_fn(n, n, |i, j| self.e[(i, j)]);
        let key = |z: &nalgebra::Complex<f64>| match pr.kind {
            Kind::Discrete => z.norm(),
            Kind::Continuous => z.re,
        };
        ac.complex_eigenvalues()
            .iter()
            .copied()
            .max_by(|a, b| key(a).total_cmp(&key(b)))
            .map_or((f64::NAN, 0.0), |z| (z.re, z.im))
    }
}

/// The squarings within which a blow-up of the closed loop's powers proves it unstable:
/// `M^(2^20)` past 1e150 needs ρ(M) above `1e150^(2^-20)` = 1 + 3.3e-4 (for a normal `M`).
const UNSTABLE_SQUARINGS: usize = 20;

/// What squaring the closed loop proved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stability {
    /// Spectral radius below 1 (after the Cayley transform for the CARE).
    Stable,
    /// A mode outside the stability region.
    Unstable,
    /// Neither within 64 squarings: a mode within rounding of the boundary.
    Undecided,
}
