//! The fixed-final-time HJB equation with time-varying weights (Cheng, Lewis & Abu-Khalaf
//! 2007; seed 002): no policy iteration, one backward ODE in the weights.
//!
//! With `V(x, t) = w(t)' phi(x)`, the time-varying HJB
//! `-dV/dt = grad V' f + Q - 1/4 grad V' g R^{-1} g' grad V` becomes, after least squares over
//! the sample points `x_s` (rows `phi(x_s)'`, one factorisation for all times),
//!
//! ```text
//! phi(x_s)' wdot = -( w' grad phi(x_s) f(x_s) + Q(x_s) - 1/4 w' grad phi g R^{-1} g' grad phi' w ),
//! phi(x_s)' w(t_f) = psi(x_s)                                     (terminal cost)
//! ```
//!
//! integrated backward from `t_f` by classical RK4. The control is
//! `u(x, t) = -1/2 R^{-1} g(x)' grad phi(x)' w(t)`. For a linear system and quadratic basis this
//! is exactly the Riccati differential equation.

use nalgebra::{SMatrix, SVector};

use super::ControlAffine;
use super::basis::Basis;
use crate::adp::linalg::LeastSquares;
use crate::adp::{AdpError, Setting};
use crate::ddp::error::first_invalid;
use crate::lqr::Operand;

/// The weights `w(t)` on the time grid.
#[derive(Debug, Clone)]
pub struct FixedTimeSolution {
    /// The grid `t_0 < t_1 < ... < t_N = t_f`.
    pub times: Vec<f64>,
    /// `weights[i]` = `w(times[i])`.
    pub weights: Vec<Vec<f64>>,
}

/// Solves the fixed-final-time HJB on `[t0, tf]` with `steps` RK4 steps backward from the
/// terminal cost `psi` (see the module docs). `r` is the (positive definite) input weight.
///
/// ```
/// use costate::hjb::{ControlAffine, basis::Monomials, fixed_time::fixed_final_time};
/// use nalgebra::{SMatrix, SVector, vector};
/// // xdot = u, Q = 0, R = 1, psi = x^2: P(t) = 1 / (1 + (tf - t))
/// struct Int;
/// impl ControlAffine<1, 1> for Int {
///     fn f(&self, _: &SVector<f64, 1>) -> SVector<f64, 1> { SVector::zeros() }
///     fn g(&self, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> { SMatrix::identity() }
///     fn state_cost(&self, _: &SVector<f64, 1>) -> f64 { 0.0 }
/// }
/// let samples = [vector![0.5], vector![1.0]];
/// let s = fixed_final_time(&Int, &Monomials::<1>::new(2, 2)?, &SMatrix::identity(), &samples,
///                          |x| x[0] * x[0], 0.0, 1.0, 100)?;
/// assert!((s.weights[0][0] - 0.5).abs() < 1e-9);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
pub fn fixed_final_time<S, B, F, const NX: usize, const NU: usize>(
    system: &S,
    basis: &B,
    r: &SMatrix<f64, NU, NU>,
    samples: &[SVector<f64, NX>],
    psi: F,
    t0: f64,
    tf: f64,
    steps: usize,
) -> Result<FixedTimeSolution, AdpError>
where
    S: ControlAffine<NX, NU>,
    B: Basis<NX>,
    F: Fn(&SVector<f64, NX>) -> f64,
{
    first_invalid(
        [
            (steps >= 1, Setting::Steps, "must be >= 1"),
            (
                t0.is_finite() && tf.is_finite() && tf > t0,
                Setting::Interval,
                "must be finite with t0 < tf",
            ),
        ],
        AdpError::invalid,
    )?;
    let r_inv = r
        .cholesky()
        .ok_or(AdpError::NotPositiveDefinite { what: Operand::R })?
        .inverse();
    let l = basis.len();
    let ns = samples.len();
    let mut ls = LeastSquares::new(ns, l, 1e-10);
    let mut phi = vec![0.0; l];
    let mut grad = vec![SVector::<f64, NX>::zeros(); l];
    // per-sample data, computed once: phi, grad phi' f, grad phi' g (L x NU), Q
    let mut gf = vec![0.0; ns * l];
    let mut gg = vec![SVector::<f64, NU>::zeros(); ns * l];
    let mut qs = vec![0.0; ns];
    let mut rhs = vec![0.0; ns];
    for (s, x) in samples.iter().enumerate() {
        basis.eval(x, &mut phi, &mut grad);
        ls.set_row(s, &phi);
        let (f, g) = (system.f(x), system.g(x));
        for k in 0..l {
            gf[s * l + k] = grad[k].dot(&f);
            gg[s * l + k] = g.transpose() * grad[k];
        }
        qs[s] = system.state_cost(x);
        rhs[s] = psi(x);
    }
    ls.factor(ns)?;
    let mut w = vec![0.0; l];
    ls.solve(&rhs, &mut w)?;
    // wdot(w) by least squares
    let mut wdot = |w: &[f64], out: &mut [f64]| -> Result<(), AdpError> {
        for s in 0..ns {
            let mut a = 0.0;
            let mut v = SVector::<f64, NU>::zeros(); // g' grad V
            for k in 0..l {
                a += w[k] * gf[s * l + k];
                v += w[k] * gg[s * l + k];
            }
            let quad = (v.transpose() * r_inv * v)[(0, 0)];
            rhs[s] = -(a + qs[s] - 0.25 * quad);
        }
        ls.solve(&rhs, out)?;
        Ok(())
    };
    let h = (tf - t0) / steps as f64;
    let mut weights = vec![w.clone()];
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; l],
        vec![0.0; l],
        vec![0.0; l],
        vec![0.0; l],
        vec![0.0; l],
    );
    for _ in 0..steps {
        // backward: w(t - h) = w(t) - h * (k1 + 2k2 + 2k3 + k4) / 6 with wdot evaluated backward
        wdot(&w, &mut k1)?;
        for k in 0..l {
            tmp[k] = w[k] - 0.5 * h * k1[k];
        }
        wdot(&tmp, &mut k2)?;
        for k in 0..l {
            tmp[k] = w[k] - 0.5 * h * k2[k];
        }
        wdot(&tmp, &mut k3)?;
        for k in 0..l {
            tmp[k] = w[k] - h * k3[k];
        }
        wdot(&tmp, &mut k4)?;
        for k in 0..l {
            w[k] -= h / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
        }
        if w.iter().any(|v| !v.is_finite()) {
            return Err(AdpError::Diverged {
                iteration: weights.len(),
                what: Operand::HjbWeights,
                norm: f64::INFINITY,
            });
        }
        weights.push(w.clone());
    }
    weights.reverse();
    let times = (0..=steps).map(|i| t0 + h * i as f64).collect();
    Ok(FixedTimeSolution { times, weights })
}
