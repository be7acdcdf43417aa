//! The generalized equations (cross weight `S`, descriptor `E`, as SciPy's and MATLAB's `s` and
//! `e` arguments) and the DARE with a singular `R`, each reduced exactly to the standard form
//! the doubling solves:
//!
//! - `E` (invertible): with `Â = E^{-1}A`, `B̂ = E^{-1}B`, `X = E'PE` solves the standard
//!   equation of `(Â, B̂)`, and `P = E^{-T} X E^{-1}` (the state equation multiplied by `E^{-1}`).
//! - singular `R` (DARE): `P = X + Y` with `Y` the solution of the DARE with
//!   `Q̃ = Q + A'XA - X`, `R̃ = R + B'XB`, `S̃ = S + A'XB`, exact for any symmetric `X`.
//!   `X = Q` (then `Y = P - Q >= 0` and `Q̃ - S̃R̃^{-1}S̃' >= 0`: one step of the value
//!   recursion in closed form) needs `R + B'QB` positive definite; when it is not, the
//!   uncontrolled k-step cost `X = Q + A'XA` (k < n) is taken, the first with `R + B'XB`
//!   positive definite (DAREX 7 of SciPy's suite: `R = 0`, `B'QB = 0`).
//! - `S`: the feedback `u = v - R^{-1}S'x` removes it, `A_s = A - B R^{-1}S'`,
//!   `Q_s = Q - S R^{-1} S'` (positive semidefinite when the joint weight `[Q S; S' R]` is).
//!
//! The closed loop, and so the stabilizing solution, is the same in every form; the gain is
//! computed from `P` in the original variables. The reported residual is that of the standard
//! problem the doubling solved.

use crate::lqr::matrix::MatrixInput;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting as plu;
use faer::linalg::solvers::Solve;
use faer::{MatRef, Side};

use super::options::{RiccatiOptions, RiccatiSolution};
use super::solver::{Kind, RiccatiSolver};
use crate::check::{SYMMETRY_TOL, check_finite, check_shape, check_symmetric, symmetrize};
use crate::lqr::LqrError;
use crate::lqr::Operand;
use crate::lqr::dense::PAR;
use crate::lqr::lu::Lu;

/// Solves the generalized DARE
/// `A'PA - E'PE - (A'PB + S)(R + B'PB)^{-1}(B'PA + S') + Q = 0` (`None` for `S = 0`, `E = I`),
/// the cost `x'Qx + 2x'Su + u'Ru` of `E x+ = A x + B u`; `R` may be singular where
/// `R + B'XB` is positive definite for `X = Q` or a k-step cost `Q + A'QA + ...` (k < n). The gain is `K = -(R + B'PB)^{-1}(B'PA + S')`
/// (`u = K x`).
///
/// ```
/// use costate::lqr::riccati::dare_generalized;
/// use faer::mat;
/// // x+ = x + u with R = 0: the optimum is u = -x (a deadbeat step), P = Q.
/// let s = dare_generalized(mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[2.0]].as_ref(),
///                          mat![[0.0]].as_ref(), None, None)?;
/// assert!((s.p[(0, 0)] - 2.0).abs() < 1e-14 && (s.k[(0, 0)] + 1.0).abs() < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn dare_generalized(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    s: Option<MatRef<'_, f64>>,
    e: Option<MatRef<'_, f64>>,
) -> Result<RiccatiSolution, LqrError> {
    let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
    generalized(Kind::Discrete, a, b, q, r, s, e)
}

/// Solves the generalized CARE
/// `A'PE + E'PA - (E'PB + S) R^{-1} (B'PE + S') + Q = 0` (`None` for `S = 0`, `E = I`), the
/// cost `x'Qx + 2x'Su + u'Ru` of `E xdot = A x + B u`. The gain is `K = -R^{-1}(B'PE + S')`
/// (`u = K x`).
///
/// ```
/// use costate::lqr::riccati::care_generalized;
/// use faer::mat;
/// let s = care_generalized(mat![[0.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(),
///                          mat![[1.0]].as_ref(), None, Some(mat![[2.0]].as_ref()))?;
/// // -(2P)² + 1 = 0 -> P = 1/2, K = -2P = -1
/// assert!((s.p[(0, 0)] - 0.5).abs() < 1e-14 && (s.k[(0, 0)] + 1.0).abs() < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn care_generalized(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    s: Option<MatRef<'_, f64>>,
    e: Option<MatRef<'_, f64>>,
) -> Result<RiccatiSolution, LqrError> {
    let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
    generalized(Kind::Continuous, a, b, q, r, s, e)
}

fn generalized(
    kind: Kind,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    e: Option<MatRef<'_, f64>>,
) -> Result<RiccatiSolution, LqrError> {
    let (n, m) = (a.nrows(), b.ncols());
    check_shape(Operand::A, a, n, n)?;
    check_shape(Operand::B, b, n, m)?;
    check_shape(Operand::Q, q, n, n)?;
    check_shape(Operand::R, r, m, m)?;
    for (what, x) in [
        (Operand::A, a),
        (Operand::B, b),
        (Operand::Q, q),
        (Operand::R, r),
    ] {
        check_finite(what, x)?;
    }
    check_symmetric(Operand::Q, q, SYMMETRY_TOL)?;
    check_symmetric(Operand::R, r, SYMMETRY_TOL)?;
    if let Some(s) = s {
        check_shape(Operand::S, s, n, m)?;
        check_finite(Operand::S, s)?;
    }
    // Â = E^{-1}A, B̂ = E^{-1}B
    let (ah, bh, e_lu) = match e {
        Some(e) => {
            check_shape(Operand::E, e, n, n)?;
            check_finite(Operand::E, e)?;
            let mut lu = Lu::new(n);
            let mut mem = MemBuffer::new(StackReq::any_of(&[
                plu::factor::lu_in_place_scratch::<usize, f64>(n, n, PAR, Default::default()),
                plu::solve::solve_in_place_scratch::<usize, f64>(n, n.max(m), PAR),
            ]));
            let stack = MemStack::new(&mut mem);
            lu.lu.copy_from(e);
            lu.factor(Operand::E, stack)?;
            let (mut ah, mut bh) = (a.to_owned(), b.to_owned());
            lu.solve(ah.as_mut(), stack);
            lu.solve(bh.as_mut(), stack);
            (ah, bh, Some((lu, mem)))
        }
        None => (a.to_owned(), b.to_owned(), None),
    };
    let mut sh = s.map(|s| s.to_owned());
    // singular R (DARE): shift P by Q
    let r_pd = r.llt(Side::Lower).is_ok();
    let shift_q = kind == Kind::Discrete && !r_pd;
    // X = Q, or the k-step uncontrolled cost Q + A'QA + ... when R + B'XB is still singular
    let mut x0 = q.to_owned();
    if shift_q {
        for _ in 0..n {
            if (r + bh.transpose() * &x0 * &bh).llt(Side::Lower).is_ok() {
                break;
            }
            x0 = q + ah.transpose() * &x0 * &ah;
            symmetrize(x0.as_mut());
        }
    }
    let (qt, rt) = if shift_q {
        let xb = &x0 * &bh;
        let mut rt = r + bh.transpose() * &xb;
        symmetrize(rt.as_mut());
        let cross = ah.transpose() * &xb;
        sh = Some(match sh {
            Some(s) => s + cross,
            None => cross,
        });
        let mut qt = q + ah.transpose() * &x0 * &ah - &x0;
        symmetrize(qt.as_mut());
        (qt, rt)
    } else {
        (q.to_owned(), r.to_owned())
    };
    // remove S by the feedback u = v - R̃^{-1} S̃' x
    let (a_std, q_std) = match &sh {
        Some(s) => {
            let llt = rt.llt(Side::Lower).map_err(|_| {
                if shift_q {
                    LqrError::Singular {
                        what: Operand::ControlHessian,
                    }
                } else {
                    LqrError::RNotPositiveDefinite
                }
            })?;
            let rs = llt.solve(s.transpose());
            let mut qs = &qt - s * &rs;
            symmetrize(qs.as_mut());
            (&ah - &bh * &rs, qs)
        }
        None => (ah.clone(), qt),
    };
    let mut solver = RiccatiSolver::new(n, m);
    let opts = RiccatiOptions::default();
    let std = match kind {
        Kind::Discrete => solver.dare(
            a_std.as_ref(),
            bh.as_ref(),
            q_std.as_ref(),
            rt.as_ref(),
            &opts,
        ),
        Kind::Continuous => solver.care(
            a_std.as_ref(),
            bh.as_ref(),
            q_std.as_ref(),
            rt.as_ref(),
            &opts,
        ),
    }?;
    // X in the variables of (Â, B̂): the standard solution, plus Q when shifted
    let x = if shift_q { &std.p + &x0 } else { std.p.clone() };
    // the gain of the original problem from X (B'PA = B̂'XÂ, B'PE = B̂'X)
    let xb = &x * &bh;
    let mut rhs = match kind {
        Kind::Discrete => xb.transpose() * &ah,
        Kind::Continuous => xb.transpose().to_owned(),
    };
    if let Some(s) = s {
        rhs += s.transpose();
    }
    let w = match kind {
        Kind::Discrete => r + bh.transpose() * &xb,
        Kind::Continuous => r.to_owned(),
    };
    let k = -w.partial_piv_lu().solve(&rhs);
    if !crate::check::all_finite(k.as_ref()) {
        return Err(LqrError::Singular {
            what: Operand::ControlHessian,
        });
    }
    // P = E^{-T} X E^{-1}
    let mut p = match e_lu {
        Some((lu, mut mem)) => {
            let stack = MemStack::new(&mut mem);
            let mut t = x;
            lu.solve_t(t.as_mut(), stack);
            let mut p = t.transpose().to_owned();
            lu.solve_t(p.as_mut(), stack);
            p
        }
        None => x,
    };
    symmetrize(p.as_mut());
    // the standard problem's condition estimate would describe X, not P: none is reported
    Ok(RiccatiSolution {
        p,
        k,
        condition: None,
        ..std
    })
}
