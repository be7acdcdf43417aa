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
use crate::lqr::Operand;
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
                what: Operand::StableSubspace,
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
            return Err(LqrError::Singular { what: Operand::U11 });
        }
        let mut p = faer::linalg::solvers::Solve::solve(&lu, u21t);
        symmetrize(p.as_mut());
        if !all_finite(p.as_ref()) {
            return Err(LqrError::Singular { what: Operand::U11 });
        }
        self.h.copy_from(&p);
        let no_newton = RiccatiOptions {
            refine_above: f64::INFINITY,
            ..RiccatiOptions::default()
        };
        self.finish(pr, &no_newton, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lqr::riccati::solver::Kind;
    use faer::mat;

    /// The double integrator with `Q = I, R = 1` (MATLAB's `lqr`: `P = [√3, 1; 1, √3]`), and a
    /// seeded 8-state system with complex open-loop pairs against the doubling route. The bar
    /// 1e-13 is nalgebra's: its Schur form of this 4x4 Hamiltonian has `|H - UTU'| = 7.9e-14`
    /// and `|U'U - I| = 4.6e-14` (max norms), and `P` is at 3.8e-14 of the closed form.
    #[test]
    fn schur_route_matches_the_closed_form_and_doubling() {
        let (a, b) = (mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]);
        let (q, r) = (mat![[1.0, 0.0], [0.0, 1.0]], mat![[1.0]]);
        let pr = Problem::new(
            Kind::Continuous,
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
        );
        let s = RiccatiSolver::new(2, 1).care_schur(&pr).expect("solves");
        let r3 = 3f64.sqrt();
        let want = mat![[r3, 1.0], [1.0, r3]];
        assert!((&s.p - &want).norm_max() < 1e-13, "{:?}", s.p);
        assert!((s.k[(0, 0)] + 1.0).abs() < 1e-13 && (s.k[(0, 1)] + r3).abs() < 1e-13);

        let n = 8;
        let mut seed = 99u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let a = Mat::from_fn(n, n, |_, _| rnd());
        let b = Mat::from_fn(n, 2, |_, _| rnd());
        let q = Mat::<f64>::identity(n, n);
        let r = Mat::<f64>::identity(2, 2);
        let mut solver = RiccatiSolver::new(n, 2);
        let doubling = solver
            .care(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                &RiccatiOptions::default(),
            )
            .expect("solves");
        let pr = Problem::new(
            Kind::Continuous,
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
        );
        let s = solver.care_schur(&pr).expect("solves");
        let diff = (&s.p - &doubling.p).norm_l2() / doubling.p.norm_l2();
        assert!(diff < 1e-12, "{diff:e}");
        assert!(s.residual < 1e-13, "{:e}", s.residual);
    }
}
