//! Policy iteration for the HJB equation of a control-affine system by least squares over
//! sample points (the Galerkin idea of Beard, Saridis & Wen 1997 in the least-squares / neural
//! network form of Abu-Khalaf & Lewis 2005).
//!
//! Given an admissible (stabilizing) policy `u_j`, the value `V_j = W_j' phi` solves the
//! generalised HJB (Lyapunov) equation; with `V = W' phi` it becomes linear in `W`:
//!
//! ```text
//! evaluate:  W_j' grad phi(x) (f(x) + g(x) u_j(x)) = -(Q(x) + W(u_j(x)))   at every sample x
//! improve:   u_{j+1}(x) = -1/2 R^{-1} g(x)' grad phi(x)' W_j                        (quadratic)
//!            u_{j+1}(x) = -lambda tanh(1/(2 lambda) R^{-1} g(x)' grad phi(x)' W_j)  (bounded)
//! ```
//!
//! with `W(u) = u'Ru` (quadratic) or `W(u) = sum_i 2 lambda r_i (u_i atanh(u_i/lambda) +
//! lambda/2 ln(1 - u_i^2/lambda^2))`, the closed form of `2 int_0^u lambda atanh(v/lambda) R dv`
//! for diagonal `R`, which makes `|u_i| < lambda` for every state. The least-squares problem
//! (one row per sample, pivoted QR) must have full rank ([`AdpError::RankDeficient`]
//! otherwise), and the evaluated `V_j` must be positive at every non-zero sample, else the
//! policy was not admissible ([`AdpError::NotPositiveDefinite`]).

use nalgebra::{SMatrix, SVector};

use super::ControlAffine;
use super::basis::Basis;
use crate::adp::linalg::LeastSquares;
use crate::adp::{AdpError, Setting, Status};
use crate::check::not_gt;
use crate::ddp::error::first_invalid;
use crate::lqr::LqrError;
use crate::lqr::Operand;

/// The input cost `W(u)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputCost<const NU: usize> {
    /// `W(u) = u'Ru`, `R` symmetric positive definite.
    Quadratic(SMatrix<f64, NU, NU>),
    /// The non-quadratic cost of the bound `|u_i| < lambda` with diagonal weights `r`.
    Bounded {
        /// Diagonal of `R` (all > 0).
        r: SVector<f64, NU>,
        /// The bound `lambda > 0`.
        lambda: f64,
    },
}

impl<const NU: usize> InputCost<NU> {
    /// `W(u)`; `None` if `u` violates the bound.
    pub fn cost(&self, u: &SVector<f64, NU>) -> Option<f64> {
        match self {
            Self::Quadratic(r) => Some((u.transpose() * r * u)[(0, 0)]),
            Self::Bounded { r, lambda } => {
                let mut c = 0.0;
                for i in 0..NU {
                    let s = u[i] / lambda;
                    if s.abs() >= 1.0 {
                        return None;
                    }
                    c += 2.0
                        * lambda
                        * r[i]
                        * (u[i] * s.atanh() + 0.5 * lambda * (1.0 - s * s).ln());
                }
                Some(c)
            }
        }
    }

    /// The minimiser of `W(u) + u' v` with `v = g' grad V`: `-1/2 R^{-1} v` or
    /// `-lambda tanh(R^{-1} v / (2 lambda))`.
    pub fn greedy(&self, v: &SVector<f64, NU>) -> Result<SVector<f64, NU>, AdpError> {
        match self {
            Self::Quadratic(r) => {
                let chol = r
                    .cholesky()
                    .ok_or(AdpError::NotPositiveDefinite { what: Operand::R })?;
                Ok(-0.5 * chol.solve(v))
            }
            Self::Bounded { r, lambda } => Ok(SVector::from_fn(|i, _| {
                // clamped so that W(u) stays finite where tanh rounds to 1
                -lambda
                    * (v[i] / (2.0 * lambda * r[i]))
                        .tanh()
                        .clamp(-1.0 + 1e-15, 1.0 - 1e-15)
            })),
        }
    }

    fn validate(&self) -> Result<(), AdpError> {
        match self {
            Self::Quadratic(r) => {
                if r.cholesky().is_none() {
                    return Err(AdpError::NotPositiveDefinite { what: Operand::R });
                }
            }
            Self::Bounded { r, lambda } => {
                if !(r.iter().all(|v| *v > 0.0) && *lambda > 0.0 && lambda.is_finite()) {
                    return Err(AdpError::invalid(
                        Setting::BoundedInputCost,
                        "needs r_i > 0 and 0 < lambda < inf",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Options of [`policy_iteration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HjbPiOptions {
    /// Maximum policy updates. Default 50.
    pub max_iterations: usize,
    /// Stop when `max_k |W_{j+1,k} - W_{j,k}| <= tolerance`. Default `1e-12`.
    pub tolerance: f64,
    /// Relative pivot threshold of the least-squares rank test. Default `1e-10`.
    pub rank_tol: f64,
}

impl Default for HjbPiOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tolerance: 1e-12,
            rank_tol: 1e-10,
        }
    }
}

/// One policy-iteration step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HjbPiRecord {
    /// Iteration `j` (1-based).
    pub iteration: usize,
    /// `max_k |W_j,k - W_{j-1},k|`.
    pub w_change: f64,
    /// Root-mean-square HJB residual over the samples with the greedy policy of `W_j`:
    /// `grad V'(f + g u*) + Q + W(u*)`.
    pub hjb_residual: f64,
}

/// The result of [`policy_iteration`].
#[derive(Debug, Clone)]
pub struct HjbPiSolution {
    /// The last weights `W`.
    pub weights: Vec<f64>,
    /// Converged or stopped at the iteration limit.
    pub status: Status,
    /// Iterations executed.
    pub iterations: usize,
    /// One record per iteration.
    pub history: Vec<HjbPiRecord>,
}

/// The greedy control of the weights `w` at `x` (see the module docs). `phi`, `grad` are
/// scratch of length `basis.len()`.
pub fn control<S, B, const NX: usize, const NU: usize>(
    system: &S,
    basis: &B,
    cost: &InputCost<NU>,
    w: &[f64],
    x: &SVector<f64, NX>,
    phi: &mut [f64],
    grad: &mut [SVector<f64, NX>],
) -> Result<SVector<f64, NU>, AdpError>
where
    S: ControlAffine<NX, NU>,
    B: Basis<NX>,
{
    basis.eval(x, phi, grad);
    let mut dv = SVector::<f64, NX>::zeros();
    for (k, g) in grad.iter().enumerate().take(basis.len()) {
        dv += w[k] * g;
    }
    let v = system.g(x).transpose() * dv;
    cost.greedy(&v)
}

/// Policy iteration from the admissible policy `u0` over the sample points (see the module
/// docs).
///
/// ```
/// use costate::hjb::{ControlAffine, basis::Monomials};
/// use costate::hjb::policy_iteration::{policy_iteration, HjbPiOptions, InputCost};
/// use nalgebra::{SMatrix, SVector, vector};
/// // xdot = -x + u, Q = x^2, R = 1: V = (sqrt 2 - 1) x^2
/// struct Lin;
/// impl ControlAffine<1, 1> for Lin {
///     fn f(&self, x: &SVector<f64, 1>) -> SVector<f64, 1> { -x }
///     fn g(&self, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> { SMatrix::identity() }
///     fn state_cost(&self, x: &SVector<f64, 1>) -> f64 { x[0] * x[0] }
/// }
/// let samples: Vec<_> = (1..=5).map(|i| vector![i as f64 / 5.0]).collect();
/// let s = policy_iteration(&Lin, &Monomials::<1>::new(2, 2)?, &InputCost::Quadratic(SMatrix::identity()),
///                          &samples, |_| SVector::zeros(), &HjbPiOptions::default())?;
/// assert!((s.weights[0] - (2f64.sqrt() - 1.0)).abs() < 1e-12);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
pub fn policy_iteration<S, B, F, const NX: usize, const NU: usize>(
    system: &S,
    basis: &B,
    cost: &InputCost<NU>,
    samples: &[SVector<f64, NX>],
    u0: F,
    opts: &HjbPiOptions,
) -> Result<HjbPiSolution, AdpError>
where
    S: ControlAffine<NX, NU>,
    B: Basis<NX>,
    F: Fn(&SVector<f64, NX>) -> SVector<f64, NU>,
{
    cost.validate()?;
    first_invalid(
        [
            (
                opts.max_iterations >= 1,
                Setting::MaxIterations,
                "must be >= 1",
            ),
            (opts.tolerance >= 0.0, Setting::Tolerance, "must be >= 0"),
            (opts.rank_tol > 0.0, Setting::RankTol, "must be > 0"),
        ],
        AdpError::invalid,
    )?;
    let l = basis.len();
    let ns = samples.len();
    let mut ls = LeastSquares::new(ns, l, opts.rank_tol);
    let mut phi = vec![0.0; l];
    let mut grad = vec![SVector::<f64, NX>::zeros(); l];
    let mut row = vec![0.0; l];
    let mut rhs = vec![0.0; ns];
    let mut w = vec![0.0; l];
    let mut w_old = vec![0.0; l];
    let mut history = Vec::new();
    for j in 1..=opts.max_iterations {
        for (s, x) in samples.iter().enumerate() {
            let u = if j == 1 {
                u0(x)
            } else {
                control(system, basis, cost, &w_old, x, &mut phi, &mut grad)?
            };
            let wu = cost.cost(&u).ok_or(AdpError::invalid(
                Setting::InitialPolicy,
                "must respect the input bound",
            ))?;
            let xdot = system.f(x) + system.g(x) * u;
            basis.eval(x, &mut phi, &mut grad);
            for k in 0..l {
                row[k] = grad[k].dot(&xdot);
            }
            ls.set_row(s, &row);
            rhs[s] = -(system.state_cost(x) + wu);
        }
        ls.factor(ns)?;
        ls.solve(&rhs, &mut w)?;
        // admissibility: the evaluated V must be positive on the (non-zero) samples
        for x in samples {
            if x.norm() > 0.0 {
                basis.eval(x, &mut phi, &mut grad);
                let v: f64 = phi.iter().zip(&w).map(|(p, c)| p * c).sum();
                if not_gt(v, 0.0) {
                    return Err(AdpError::NotPositiveDefinite {
                        what: Operand::SampledValue,
                    });
                }
            }
        }
        let w_change = w
            .iter()
            .zip(&w_old)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let hjb_residual = hjb_residual(system, basis, cost, &w, samples, &mut phi, &mut grad)?;
        history.push(HjbPiRecord {
            iteration: j,
            w_change,
            hjb_residual,
        });
        w_old.copy_from_slice(&w);
        if j > 1 && w_change <= opts.tolerance {
            return Ok(HjbPiSolution {
                weights: w,
                status: Status::Converged,
                iterations: j,
                history,
            });
        }
    }
    Ok(HjbPiSolution {
        weights: w,
        status: Status::IterationLimit,
        iterations: opts.max_iterations,
        history,
    })
}

/// RMS of `grad V'(f + g u*) + Q + W(u*)` over the samples, `u*` greedy for `w`.
pub fn hjb_residual<S, B, const NX: usize, const NU: usize>(
    system: &S,
    basis: &B,
    cost: &InputCost<NU>,
    w: &[f64],
    samples: &[SVector<f64, NX>],
    phi: &mut [f64],
    grad: &mut [SVector<f64, NX>],
) -> Result<f64, AdpError>
where
    S: ControlAffine<NX, NU>,
    B: Basis<NX>,
{
    let mut s2 = 0.0;
    for x in samples {
        let u = control(system, basis, cost, w, x, phi, grad)?;
        let mut dv = SVector::<f64, NX>::zeros();
        for k in 0..basis.len() {
            dv += w[k] * grad[k];
        }
        let wu = cost.cost(&u).unwrap_or(f64::INFINITY);
        let h = dv.dot(&(system.f(x) + system.g(x) * u)) + system.state_cost(x) + wu;
        s2 += h * h;
    }
    let r = (s2 / samples.len().max(1) as f64).sqrt();
    if r.is_finite() {
        Ok(r)
    } else {
        Err(LqrError::Overflow {
            what: Operand::HjbResidual,
        }
        .into())
    }
}
