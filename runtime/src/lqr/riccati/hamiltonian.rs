//! The CARE by Laub's Schur method (Laub 1979, SciPy's and SLICOT's route): the stable
//! invariant subspace of the Hamiltonian `[A, -G; -Q, -A']` (`G = B R^{-1} B'`) from an
//! ordered real Schur form (`lqr::schur`), `P = U21 U11^{-1}`. The fallback of the doubling
//! route when a closed-loop mode sits near the imaginary axis (see the module docs).

use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;

use super::options::{RiccatiOptions, RiccatiSolution};
use super::solver::{Problem, RiccatiSolver};
use crate::check::{all_finite, symmetrize};
use crate::lqr::LqrError;
use crate::lqr::schur::RealSchur;

impl RiccatiSolver {
    /// The stabilizing CARE solution by the Schur method, with its gain and residual (by
    /// [`Self::finish`], **without** a Newton step: near the imaginary axis the residual no
    /// longer measures the error, and a Newton step that lowers it can raise the error by
    /// orders of magnitude — from 6.9e-12 to 2.9e-7 on the near-marginal member n = 4,
    /// δ = 1e-6). Fails with [`LqrError::Singular`] when a block exchange fails its
    /// stability test, the Hamiltonian does not have exactly `n` eigenvalues with negative
    /// real part, or `U11` is singular; the caller then keeps the doubling route's answer.
    pub(super) fn care_schur(&mut self, pr: &Problem<'_>) -> Result<RiccatiSolution, LqrError> {
        let n = self.n;
        // G afresh: the Newton step of an earlier `finish` uses `g` as scratch
        self.form_g(pr.b, pr.r)?;
        let (a, q, g) = (pr.a, pr.q, self.g.as_ref());
        let ham = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
            (true, true) => a[(i, j)],
            (true, false) => -g[(i, j - n)],
            (false, true) => -q[(i - n, j)],
            (false, false) => -a[(j - n, i - n)],
        });
        let mut schur = RealSchur::new(ham.as_ref())?;
        let stable = schur.reorder(|re, _| re < 0.0)?;
        if stable != n {
            return Err(LqrError::Singular {
                what: "the Hamiltonian's stable subspace (not n eigenvalues with Re < 0)",
            });
        }
        // P U11 = U21 with P symmetric: U11' P = U21'
        let u11t = schur
            .u
            .as_ref()
            .submatrix(0, 0, n, n)
            .transpose()
            .to_owned();
        let u21t = schur.u.as_ref().submatrix(n, 0, n, n).transpose();
        let lu = u11t.partial_piv_lu();
        // a cheap conditioning guard: U11 is a block of an orthogonal matrix, |U11|_2 <= 1
        let inv = lu.inverse();
        if !all_finite(inv.as_ref()) || inv.norm_max() > 1e12 {
            return Err(LqrError::Singular { what: "U11" });
        }
        let mut p = &inv * u21t;
        symmetrize(p.as_mut());
        if !all_finite(p.as_ref()) {
            return Err(LqrError::Singular { what: "U11" });
        }
        self.h.copy_from(&p);
        let no_newton = RiccatiOptions {
            refine_above: f64::INFINITY,
            ..RiccatiOptions::default()
        };
        self.finish(pr, &no_newton, 0)
    }
}
