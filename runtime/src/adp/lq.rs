//! Model-based linear-quadratic ADP: DT policy iteration (Hewer 1971), DT value iteration / HDP
//! (Lancaster & Rodman 1995) and CT policy iteration (Kleinman 1968).
//!
//! These are the iterations the model-free learners ([`super::qlearning`], [`super::irl`])
//! carry out from data; here `A` and `B` are known, so each step is one Lyapunov / Stein solve
//! by [`mod@crate::lqr::lyapunov`] (policy iteration) or one Riccati-map evaluation (value
//! iteration). Convention: `u = K x`. Each Lyapunov / Stein solve is O(n³), not the
//! `n² x n²` Kronecker form (`docs/lqr.md` has the timing).
//!
//! ```text
//! Hewer:      (A + BK_j)' P_j (A + BK_j) - P_j = -(Q + K_j' R K_j),  K_{j+1} = -(R + B'P_jB)^{-1} B'P_j A
//! Lancaster-Rodman (HDP):  P_{j+1} = A'P_jA + Q - A'P_jB (R + B'P_jB)^{-1} B'P_jA,   P_0 = 0
//! Kleinman:   (A + BK_j)' P_j + P_j (A + BK_j) = -(Q + K_j' R K_j),   K_{j+1} = -R^{-1} B' P_j
//! ```
//!
//! Policy iteration needs a stabilizing initial gain (checked: [`AdpError::NotStabilizing`])
//! and converges quadratically (it is Newton's method on the Riccati equation); value iteration
//! needs none and converges linearly, at the rate of the squared spectral radius of the optimal
//! closed loop.

use crate::lqr::MatrixInput;
use faer::{Mat, MatRef};

use super::linalg::{fro, relative_change, solve_small, spectral_abscissa, spectral_radius};
use super::{AdpError, Measure, Setting, Status};
use crate::check::{check_lq, check_matrix};
use crate::ddp::error::first_invalid;
use crate::lqr::Operand;
use crate::lqr::lyapunov::{self, Method};
use crate::lqr::riccati::{care_residual, dare_residual};

/// Options of the model-based LQ iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqIterationOptions {
    /// Maximum iterations. Default 200 (policy iteration needs about 10, value iteration many
    /// more: pass a larger value).
    pub max_iterations: usize,
    /// Stop when `|P_{j+1} - P_j|_F <= tolerance |P_{j+1}|_F`. Default `1e-13`.
    pub tolerance: f64,
    /// An iterate with `|P|_F` above this is reported as [`AdpError::Diverged`]. Default `1e12`.
    pub divergence_bound: f64,
}

impl Default for LqIterationOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-13,
            divergence_bound: 1e12,
        }
    }
}

/// One iteration of an LQ ADP method, as logged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// Iteration index `j` (1-based: the `j`-th update).
    pub iteration: usize,
    /// `|P_j - P_{j-1}|_F / |P_j|_F`.
    pub p_change: f64,
    /// Relative Riccati residual of `P_j` (the definitions of [`crate::lqr::riccati`]).
    pub residual: f64,
}

/// The result of a model-based LQ iteration.
#[derive(Debug, Clone)]
pub struct LqAdpSolution {
    /// The last value matrix `P`.
    pub p: Mat<f64>,
    /// The gain of `P` (`u = K x`).
    pub k: Mat<f64>,
    /// Converged or stopped at the iteration limit.
    pub status: Status,
    /// Iterations executed.
    pub iterations: usize,
    /// Relative Riccati residual of `p`.
    pub residual: f64,
    /// One record per iteration.
    pub history: Vec<IterationRecord>,
}

fn validate(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &LqIterationOptions,
) -> Result<(usize, usize), AdpError> {
    let (n, m) = check_lq(a, b, q, r)?;
    first_invalid(
        [
            (
                opts.max_iterations >= 1,
                Setting::MaxIterations,
                "must be >= 1",
            ),
            (opts.tolerance >= 0.0, Setting::Tolerance, "must be >= 0"),
            (
                opts.divergence_bound > 0.0,
                Setting::DivergenceBound,
                "must be > 0",
            ),
        ],
        AdpError::invalid,
    )?;
    Ok((n, m))
}

/// Discrete gain of `P`: `K = -(R + B'PB)^{-1} B'PA`.
pub(crate) fn dt_gain(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    p: MatRef<'_, f64>,
) -> Result<Mat<f64>, AdpError> {
    let bp = b.transpose() * p;
    let s = r + &bp * b;
    let rhs = -(&bp * a);
    solve_small(s.as_ref(), rhs.as_ref(), Operand::ControlHessian)
}

/// Continuous gain of `P`: `K = -R^{-1} B'P`.
pub(crate) fn ct_gain(
    b: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    p: MatRef<'_, f64>,
) -> Result<Mat<f64>, AdpError> {
    let rhs = -(b.transpose() * p);
    solve_small(r, rhs.as_ref(), Operand::R)
}

fn diverged(iteration: usize, p: MatRef<'_, f64>, bound: f64) -> Result<(), AdpError> {
    let norm = fro(p);
    if !norm.is_finite() || norm > bound {
        Err(AdpError::Diverged {
            iteration,
            what: Operand::P,
            norm,
        })
    } else {
        Ok(())
    }
}

/// The loop the three iterations share. `step(K_j, P_j, out)` writes the next value matrix
/// into `out`; `improve(P)` returns the gain of `P` and its relative Riccati residual. Stops
/// when the relative change of `P` is at most `opts.tolerance` or after `opts.max_iterations`.
fn iterate(
    n: usize,
    k0: Mat<f64>,
    opts: &LqIterationOptions,
    mut step: impl FnMut(MatRef<'_, f64>, MatRef<'_, f64>, &mut Mat<f64>) -> Result<(), AdpError>,
    improve: impl Fn(MatRef<'_, f64>) -> Result<(Mat<f64>, f64), AdpError>,
) -> Result<LqAdpSolution, AdpError> {
    let mut k = k0;
    let mut p = Mat::zeros(n, n);
    let mut p_new = Mat::zeros(n, n);
    let mut history = Vec::new();
    for j in 1..=opts.max_iterations {
        step(k.as_ref(), p.as_ref(), &mut p_new)?;
        diverged(j, p_new.as_ref(), opts.divergence_bound)?;
        let change = relative_change(p_new.as_ref(), p.as_ref());
        p.copy_from(&p_new);
        let (k_next, residual) = improve(p.as_ref())?;
        k = k_next;
        history.push(IterationRecord {
            iteration: j,
            p_change: change,
            residual,
        });
        if change <= opts.tolerance {
            return Ok(LqAdpSolution {
                p,
                k,
                status: Status::Converged,
                iterations: j,
                residual,
                history,
            });
        }
    }
    let residual = history.last().map_or(f64::INFINITY, |h| h.residual);
    Ok(LqAdpSolution {
        p,
        k,
        status: Status::IterationLimit,
        iterations: opts.max_iterations,
        residual,
        history,
    })
}

/// Discrete or continuous time: which Lyapunov equation, gain and Riccati residual a policy
/// iteration uses.
#[derive(Clone, Copy)]
enum Time {
    Discrete,
    Continuous,
}

/// Policy iteration from the stabilizing gain `k0`: [`hewer`] in discrete, [`kleinman`] in
/// continuous time.
fn policy_iteration(
    time: Time,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    k0: MatRef<'_, f64>,
    opts: &LqIterationOptions,
) -> Result<LqAdpSolution, AdpError> {
    let (n, m) = validate(a, b, q, r, opts)?;
    check_matrix(Operand::InitialGain, k0, m, n)?;
    let a0 = a + b * k0;
    let (measure, value, bound) = match time {
        Time::Discrete => (Measure::SpectralRadius, spectral_radius(a0.as_ref())?, 1.0),
        Time::Continuous => (
            Measure::SpectralAbscissa,
            spectral_abscissa(a0.as_ref())?,
            0.0,
        ),
    };
    if value >= bound {
        return Err(AdpError::NotStabilizing { measure, value });
    }
    iterate(
        n,
        k0.to_owned(),
        opts,
        |k, _, p_new| {
            let ac = a + b * k;
            let w = q + k.transpose() * r * k;
            let solve = match time {
                Time::Discrete => lyapunov::discrete,
                Time::Continuous => lyapunov::continuous,
            };
            *p_new = solve(ac.as_ref(), w.as_ref(), Method::Auto)?.x;
            Ok(())
        },
        |p| match time {
            Time::Discrete => Ok((dt_gain(a, b, r, p)?, dare_residual(a, b, q, r, p)?)),
            Time::Continuous => Ok((ct_gain(b, r, p)?, care_residual(a, b, q, r, p)?)),
        },
    )
}

/// DT policy iteration (Hewer 1971) from the stabilizing gain `k0` (`u = K x`).
///
/// Each step solves the Stein equation `P_j = A_j' P_j A_j + Q + K_j'RK_j`, `A_j = A + BK_j`,
/// then improves the policy `K_{j+1} = -(R + B'P_jB)^{-1}B'P_jA`. Errors with
/// [`AdpError::NotStabilizing`] if `rho(A + B K0) >= 1`.
///
/// ```
/// use costate::adp::lq::{hewer, LqIterationOptions};
/// use costate::adp::Status;
/// use faer::mat;
/// // x+ = x + u, Q = R = 1: P is the golden ratio; K0 = -0.5 stabilizes.
/// let one = mat![[1.0]];
/// let s = hewer(one.as_ref(), one.as_ref(), one.as_ref(), one.as_ref(),
///               mat![[-0.5]].as_ref(), &LqIterationOptions::default())?;
/// assert_eq!(s.status, Status::Converged);
/// assert!((s.p[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-12);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
pub fn hewer(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    k0: impl MatrixInput,
    opts: &LqIterationOptions,
) -> Result<LqAdpSolution, AdpError> {
    let (a, b, q, r, k0) = (
        a.as_faer(),
        b.as_faer(),
        q.as_faer(),
        r.as_faer(),
        k0.as_faer(),
    );
    policy_iteration(Time::Discrete, a, b, q, r, k0, opts)
}

/// DT value iteration / HDP (Lancaster & Rodman 1995) from `P_0 = 0`: no stabilizing gain is
/// needed.
///
/// `P_{j+1} = A'P_jA + Q - A'P_jB (R + B'P_jB)^{-1} B'P_jA`, the greedy update
/// `V_{j+1}(x_k) = r(x_k, h_j(x_k)) + V_j(x_{k+1})` for quadratic `V`. If `(A, B)` is not
/// stabilizable the iterates grow without bound and the result is [`AdpError::Diverged`].
///
/// ```
/// use costate::adp::lq::{dt_value_iteration, LqIterationOptions};
/// use faer::mat;
/// let one = mat![[1.0]];
/// let s = dt_value_iteration(one.as_ref(), one.as_ref(), one.as_ref(), one.as_ref(),
///                            &LqIterationOptions::default())?;
/// assert!((s.p[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-12);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
pub fn dt_value_iteration(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    opts: &LqIterationOptions,
) -> Result<LqAdpSolution, AdpError> {
    let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
    let (n, m) = validate(a, b, q, r, opts)?;
    iterate(
        n,
        Mat::zeros(m, n),
        opts,
        |k, p, p_new| {
            // P_{j+1} = (A + BK_j)' P_j (A + BK_j) + Q + K_j' R K_j with the greedy K_j of P_j
            let ac = a + b * k;
            let f = ac.transpose() * p * &ac + q + k.transpose() * r * k;
            *p_new = Mat::from_fn(n, n, |i, l| 0.5 * (f[(i, l)] + f[(l, i)]));
            Ok(())
        },
        |p| Ok((dt_gain(a, b, r, p)?, dare_residual(a, b, q, r, p)?)),
    )
}

/// CT policy iteration (Kleinman 1968) from the stabilizing gain `k0` (`u = K x`).
///
/// Each step solves the Lyapunov equation `A_j'P_j + P_jA_j + Q + K_j'RK_j = 0`,
/// `A_j = A + BK_j`, then `K_{j+1} = -R^{-1}B'P_j`. Errors with [`AdpError::NotStabilizing`]
/// if `A + B K0` has an eigenvalue with real part `>= 0`.
///
/// ```
/// use costate::adp::lq::{kleinman, LqIterationOptions};
/// use faer::mat;
/// // xdot = x + u, Q = R = 1: P = 1 + sqrt(2); K0 = -2 stabilizes.
/// let one = mat![[1.0]];
/// let s = kleinman(one.as_ref(), one.as_ref(), one.as_ref(), one.as_ref(),
///                  mat![[-2.0]].as_ref(), &LqIterationOptions::default())?;
/// assert!((s.p[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-12);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
pub fn kleinman(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
    k0: impl MatrixInput,
    opts: &LqIterationOptions,
) -> Result<LqAdpSolution, AdpError> {
    let (a, b, q, r, k0) = (
        a.as_faer(),
        b.as_faer(),
        q.as_faer(),
        r.as_faer(),
        k0.as_faer(),
    );
    policy_iteration(Time::Continuous, a, b, q, r, k0, opts)
}
