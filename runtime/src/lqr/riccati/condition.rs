//! How good a Riccati answer can be: an estimate of the relative condition number of the
//! stabilizing solution, as SLICOT's SB02QD (CARE) and SB02SD (DARE) compute it, and the
//! forward error bound it gives (see the module docs of [`super`], "Conditioning").

use faer::{Accum, Mat, MatRef};

use super::options::RiccatiSolution;
use super::solver::{Kind, Problem, RiccatiSolver};
use crate::lqr::LqrError;
use crate::lqr::dense::mul;
use crate::lqr::lyapunov::{self, Method, SmithPowers};

/// The factor between the estimated condition number times the unit roundoff and the
/// reported forward error bound: on the near-marginal test family (n = 4 .. 128, gaps 1e-4 ..
/// 1e-8, exact references) the measured error stays below `cond u` times this
/// (`runtime/tests/riccati_condition.rs` prints the ratios).
pub const FORWARD_ERROR_FACTOR: f64 = 16.0;

/// Largest number of steps of the 1-norm estimator per operator (LAPACK's `dlacn2` takes 5).
const ESTIMATOR_STEPS: usize = 5;

/// The conditioning of a DARE or CARE solution (SLICOT SB02QD / SB02SD), in the 1-norm.
///
/// With `G = B R^{-1} B'`, `A_c = A + BK` the closed loop and `Ω` its Lyapunov operator
/// (`Ω(Z) = A_c'Z + Z A_c`, CARE) or Stein operator (`Ω(Z) = A_c'Z A_c - Z`, DARE), a
/// perturbation `(dA, dQ, dG)` of the data moves the solution by, to first order,
/// `dX = -Ω^{-1}(dQ) - Θ(dA) + Π(dG)` with `Θ(W) = Ω^{-1}(W'X + XW)`, `Π(W) = Ω^{-1}(XWX)`
/// (CARE) or `Θ(W) = Ω^{-1}(W'X A_c + A_c'X W)`, `Π(W) = Ω^{-1}(A_c'X W X A_c)` (DARE), so
///
/// ```text
/// |dX|/|X| <= condition · max(|dA|/|A|, |dQ|/|Q|, |dG|/|G|),
/// condition = (|Θ| |A| + |Ω^{-1}| |Q| + |Π| |G|) / |X|
/// ```
///
/// with the three operator norms estimated (lower bounds, usually within a factor 3 of the
/// truth) by Higham's 1-norm estimator (LAPACK `dlacn2`), a few Lyapunov / Stein solves each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiccatiCondition {
    /// The estimated relative condition number; `f64::INFINITY` when `Ω` is singular to
    /// working precision (a closed-loop mode on the stability boundary) or `X = 0`.
    pub condition: f64,
    /// `|Ω^{-1}|_1`, the inverse of the closed loop's separation (`1 / sep`): about
    /// `1 / (2δ)` for a mode at distance `δ` from the imaginary axis (CARE).
    pub omega_inverse: f64,
    /// `|Θ|_1`, the sensitivity to `A`.
    pub theta: f64,
    /// `|Π|_1`, the sensitivity to `G = B R^{-1} B'`.
    pub pi: f64,
    /// A forward error bound for the returned `P`, `|P - P_exact|_1 / |P_exact|_1`:
    /// `FORWARD_ERROR_FACTOR · condition · u` (`u = 2^-53`), capped at 1. It says what the
    /// problem allows a backward-stable solver; an error near it is the problem's, not the
    /// method's.
    pub forward_error: f64,
    /// Lyapunov / Stein solves the estimate took.
    pub solves: usize,
}

/// The matrix 1-norm, `max_j Σ_i |m_ij|`.
fn norm1(m: MatRef<'_, f64>) -> f64 {
    (0..m.ncols())
        .map(|j| m.col(j).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The 1-norm of an `n x n` matrix seen as a vector of `n²` entries.
fn sum_abs(m: &Mat<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| m.col(j).iter().map(|x| x.abs()).sum::<f64>())
        .sum()
}

/// `sign(y)` entrywise (`+1` at zero, as `dlacn2`).
fn signs(y: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(y.nrows(), y.ncols(), |i, j| {
        if y[(i, j)] >= 0.0 { 1.0 } else { -1.0 }
    })
}

/// The position of the largest `|z_ij|` (column-major order of the first one).
fn argmax_abs(z: &Mat<f64>) -> (usize, usize) {
    let mut best = (0, 0);
    for j in 0..z.ncols() {
        for i in 0..z.nrows() {
            if z[(i, j)].abs() > z[best].abs() {
                best = (i, j);
            }
        }
    }
    best
}

/// Higham's estimate of the 1-norm of a linear operator `F` on `n x n` matrices (as an
/// `n² x n²` matrix; Higham 1988, Algorithm 4.1, as LAPACK's `dlacn2`): `apply(x, false)` is
/// `F(x)`, `apply(x, true)` its transpose `F'(x)` (the adjoint under `<X, Y> = tr X'Y`). The
/// result is `|F(x)|_1` for some `|x|_1 = 1`, so a lower bound of the norm.
fn one_norm(
    n: usize,
    apply: &mut impl FnMut(&Mat<f64>, bool) -> Result<Mat<f64>, LqrError>,
) -> Result<f64, LqrError> {
    let big_n = (n * n) as f64;
    let mut y = apply(&Mat::from_fn(n, n, |_, _| 1.0 / big_n), false)?;
    let mut est = sum_abs(&y);
    if n * n == 1 {
        return Ok(est);
    }
    let mut xi = signs(&y);
    let mut z = apply(&xi, true)?;
    let mut j = argmax_abs(&z);
    for _ in 1..ESTIMATOR_STEPS {
        let mut e = Mat::zeros(n, n);
        e[j] = 1.0;
        y = apply(&e, false)?;
        let old = est;
        est = sum_abs(&y);
        let s = signs(&y);
        if s == xi || est <= old {
            // the sign pattern repeats (or no progress): a local maximum
            est = est.max(old);
            break;
        }
        xi = s;
        z = apply(&xi, true)?;
        let last = j;
        j = argmax_abs(&z);
        if z[j].abs() == z[last].abs() {
            break;
        }
    }
    // the alternating vector guards against operators whose structure defeats the search
    let alt = Mat::from_fn(n, n, |i, c| {
        let sign = if (i + n * c).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        sign * (1.0 + (i + n * c) as f64 / (big_n - 1.0))
    });
    let y = apply(&alt, false)?;
    Ok(est.max(2.0 * sum_abs(&y) / (3.0 * big_n)))
}

/// `A B`, a new matrix.
fn prod(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    mul(c.as_mut(), Accum::Replace, a, b, 1.0);
    c
}

/// The closed loop's operator and its data: `Ω^{-1}` and its transpose by Smith's iteration
/// on squares computed once ([`SmithPowers`]), or by the crate's general Lyapunov / Stein
/// solvers when that does not converge.
struct Operators<'a> {
    kind: Kind,
    ac: MatRef<'a, f64>,
    /// `A_c'`, owned (the solvers read their argument column by column).
    act: Mat<f64>,
    /// Smith's squares of the closed loop, when it converges (else every solve takes the
    /// general solver, Bartels–Stewart among its routes).
    powers: Option<SmithPowers>,
    /// `X A_c` (DARE; `X` for the CARE), for `Θ`, `Π` and their transposes.
    xac: Mat<f64>,
    solves: usize,
}

impl Operators<'_> {
    /// `-Ω^{-1}(c)`, or with `transpose` `-Ω^{-T}(c)` (the sign is the solvers' and cancels in
    /// the estimator: it sees `-F` and `-F'` consistently).
    fn omega_inv(&mut self, c: MatRef<'_, f64>, transpose: bool) -> Result<Mat<f64>, LqrError> {
        self.solves += 1;
        if let Some(p) = &self.powers {
            return Ok(p.solve(c, transpose));
        }
        let m = if transpose {
            self.act.as_ref()
        } else {
            self.ac
        };
        let s = match self.kind {
            Kind::Continuous => lyapunov::continuous(m, c, Method::Auto),
            Kind::Discrete => lyapunov::discrete(m, c, Method::Auto),
        }?;
        Ok(s.x)
    }

    /// `Ω^{-1} ∘ map` (`Θ` or `Π`), or with `transpose` its transpose `map' ∘ Ω^{-T}`.
    fn composed(
        &mut self,
        w: &Mat<f64>,
        transpose: bool,
        map: fn(&Self, &Mat<f64>, bool) -> Mat<f64>,
    ) -> Result<Mat<f64>, LqrError> {
        if transpose {
            let v = self.omega_inv(w.as_ref(), true)?;
            Ok(map(self, &v, true))
        } else {
            let l = map(self, w, false);
            self.omega_inv(l.as_ref(), false)
        }
    }

    /// `L(W) = W'(X A_c) + (X A_c)'W`, resp. its transpose `L'(V) = (X A_c)(V + V')`.
    fn theta_map(&self, w: &Mat<f64>, transpose: bool) -> Mat<f64> {
        let y = self.xac.as_ref();
        if transpose {
            let s = w + w.transpose();
            prod(y, s.as_ref())
        } else {
            let t = prod(w.transpose(), y);
            &t + t.transpose()
        }
    }

    /// `M(W) = (X A_c)' W (X A_c)`, resp. its transpose `(X A_c) V (X A_c)'`.
    fn pi_map(&self, w: &Mat<f64>, transpose: bool) -> Mat<f64> {
        let y = self.xac.as_ref();
        if transpose {
            prod(prod(y, w.as_ref()).as_ref(), y.transpose())
        } else {
            prod(prod(y.transpose(), w.as_ref()).as_ref(), y)
        }
    }
}

/// The estimate for the solution `x` with closed loop `ac` of the problem `(A, G, Q)` of
/// `kind`; errors of the inner solves (a singular `Ω`) mean an infinite condition number.
pub(super) fn estimate(
    kind: Kind,
    a: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
    ac: MatRef<'_, f64>,
) -> RiccatiCondition {
    let n = a.nrows();
    let xac = match kind {
        Kind::Continuous => x.to_owned(),
        Kind::Discrete => prod(x, ac),
    };
    let mut ops = Operators {
        kind,
        ac,
        act: ac.transpose().to_owned(),
        powers: match kind {
            Kind::Continuous => SmithPowers::continuous(ac),
            Kind::Discrete => SmithPowers::discrete(ac),
        },
        xac,
        solves: 0,
    };
    let infinite = |solves| RiccatiCondition {
        condition: f64::INFINITY,
        omega_inverse: f64::INFINITY,
        theta: f64::INFINITY,
        pi: f64::INFINITY,
        forward_error: 1.0,
        solves,
    };
    if n == 0 {
        return RiccatiCondition {
            condition: 0.0,
            omega_inverse: 0.0,
            theta: 0.0,
            pi: 0.0,
            forward_error: 0.0,
            solves: 0,
        };
    }
    let norms = (|| {
        let omega = one_norm(n, &mut |c, t| ops.omega_inv(c.as_ref(), t))?;
        let theta = one_norm(n, &mut |w, t| ops.composed(w, t, Operators::theta_map))?;
        let pi = one_norm(n, &mut |w, t| ops.composed(w, t, Operators::pi_map))?;
        Ok::<_, LqrError>((omega, theta, pi))
    })();
    let Ok((omega_inverse, theta, pi)) = norms else {
        return infinite(ops.solves);
    };
    let xn = norm1(x);
    let condition = (theta * norm1(a) + omega_inverse * norm1(q) + pi * norm1(g)) / xn;
    if !condition.is_finite() {
        return infinite(ops.solves);
    }
    RiccatiCondition {
        condition,
        omega_inverse,
        theta,
        pi,
        forward_error: (FORWARD_ERROR_FACTOR * condition * f64::EPSILON / 2.0).min(1.0),
        solves: ops.solves,
    }
}

impl RiccatiSolver {
    /// `s` with its condition estimate (for the problem `p`, `G` formed again in `g`).
    pub(super) fn with_condition(
        &mut self,
        p: &Problem<'_>,
        mut s: RiccatiSolution,
    ) -> Result<RiccatiSolution, LqrError> {
        self.form_g(p.b, p.r)?;
        let mut ac = p.a.to_owned();
        mul(ac.as_mut(), Accum::Add, p.b, s.k.as_ref(), 1.0);
        s.condition = Some(estimate(
            p.kind,
            p.a,
            self.g.as_ref(),
            p.q,
            s.p.as_ref(),
            ac.as_ref(),
        ));
        Ok(s)
    }
}
