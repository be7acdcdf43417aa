//! The gain of a candidate `P` and its relative residual (SciPy's peer definition; see the
//! module docs of [`super`]).

use crate::lqr::matrix::MatrixInput;
use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt;
use faer::reborrow::ReborrowMut;
use faer::{Accum, Mat, MatMut, MatRef};

use super::solver::{Kind, Problem, RiccatiSolver};
use crate::check::{check_shape, symmetrize};
use crate::lqr::LqrError;
use crate::lqr::Operand;
use crate::lqr::dense::{PAR, cholesky, fro, mul};

impl RiccatiSolver {
    /// Gain `k` and residual matrix `res` of `p`; returns the relative residual. With
    /// `r_factored` the CARE takes `lr` as chol(R) already.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn residual_and_gain(
        &mut self,
        pr: &Problem<'_>,
        p: MatRef<'_, f64>,
        mut k: MatMut<'_, f64>,
        mut res: MatMut<'_, f64>,
        r_factored: bool,
    ) -> Result<f64, LqrError> {
        let n = self.n;
        let (a, b, q, r) = (pr.a, pr.b, pr.q, pr.r);
        let stack = MemStack::new(&mut self.mem);
        // bt = B'P (m x n)
        mul(self.bt.as_mut(), Accum::Replace, b.transpose(), p, 1.0);
        // The inverted weight (R + B'PB for the DARE, R for the CARE) into `lr`.
        let factor = match pr.kind {
            Kind::Discrete => {
                self.lr.copy_from(r);
                mul(self.lr.as_mut(), Accum::Add, self.bt.as_ref(), b, 1.0);
                Some(LqrError::Singular {
                    what: Operand::ControlHessian,
                })
            }
            Kind::Continuous if !r_factored => {
                self.lr.copy_from(r);
                Some(LqrError::RNotPositiveDefinite)
            }
            Kind::Continuous => None,
        };
        if let Some(err) = factor
            && !cholesky(self.lr.as_mut(), stack)
        {
            return Err(err);
        }
        // The gain's right-hand side: B'PA for the DARE (in bt2), B'P for the CARE.
        let rhs = match pr.kind {
            Kind::Discrete => {
                mul(self.bt2.as_mut(), Accum::Replace, self.bt.as_ref(), a, 1.0);
                self.bt2.as_ref()
            }
            Kind::Continuous => self.bt.as_ref(),
        };
        // K = -lr^{-1} rhs; t3 = the quadratic term rhs' lr^{-1} rhs = -rhs' K
        k.copy_from(rhs);
        llt::solve::solve_in_place(self.lr.as_ref(), k.rb_mut(), PAR, stack);
        for j in 0..n {
            for x in k.rb_mut().col_mut(j).iter_mut() {
                *x = -*x;
            }
        }
        mul(
            self.t3.as_mut(),
            Accum::Replace,
            rhs.transpose(),
            k.as_ref(),
            -1.0,
        );
        let (n_quad, n_q) = (fro(self.t3.as_ref()), fro(q));
        // The linear part (A'PA - P, resp. A'P + PA) and its norms in the denominator.
        let scale = match pr.kind {
            Kind::Discrete => {
                // t1 = P A ; t2 = A'PA
                mul(self.t1.as_mut(), Accum::Replace, p, a, 1.0);
                mul(
                    self.t2.as_mut(),
                    Accum::Replace,
                    a.transpose(),
                    self.t1.as_ref(),
                    1.0,
                );
                for j in 0..n {
                    for i in 0..n {
                        res[(i, j)] = self.t2[(i, j)] - p[(i, j)];
                    }
                }
                fro(self.t2.as_ref()) + fro(p)
            }
            Kind::Continuous => {
                // t1 = A'P
                mul(self.t1.as_mut(), Accum::Replace, a.transpose(), p, 1.0);
                for j in 0..n {
                    for i in 0..n {
                        res[(i, j)] = self.t1[(i, j)] + self.t1[(j, i)];
                    }
                }
                2.0 * fro(self.t1.as_ref())
            }
        };
        for j in 0..n {
            for i in 0..n {
                res[(i, j)] += q[(i, j)] - self.t3[(i, j)];
            }
        }
        symmetrize(res.rb_mut());
        Ok(fro(res.as_ref()) / (scale + n_quad + n_q).max(f64::MIN_POSITIVE))
    }
}

/// The relative residual of `p` for the problem `pr` (a fresh workspace).
fn residual(pr: &Problem<'_>, p: MatRef<'_, f64>) -> Result<f64, LqrError> {
    let (n, m) = (pr.a.nrows(), pr.b.ncols());
    let mut s = RiccatiSolver::new(n, m);
    s.validate(pr)?;
    check_shape(Operand::P, p, n, n)?;
    let (mut k, mut res) = (Mat::zeros(m, n), Mat::zeros(n, n));
    s.residual_and_gain(pr, p, k.as_mut(), res.as_mut(), false)
}

/// The relative DARE residual of `p` (SciPy's peer definition; see the module docs).
pub fn dare_residual(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    p: impl MatrixInput,
) -> Result<f64, LqrError> {
    let (a, b, q, r, p) = (
        a.as_faer(),
        b.as_faer(),
        q.as_faer(),
        r.as_faer(),
        p.as_faer(),
    );
    residual(&Problem::new(Kind::Discrete, a, b, q, r), p)
}

/// The relative CARE residual of `p` (SciPy's peer definition; see the module docs).
pub fn care_residual(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    p: impl MatrixInput,
) -> Result<f64, LqrError> {
    let (a, b, q, r, p) = (
        a.as_faer(),
        b.as_faer(),
        q.as_faer(),
        r.as_faer(),
        p.as_faer(),
    );
    residual(&Problem::new(Kind::Continuous, a, b, q, r), p)
}
