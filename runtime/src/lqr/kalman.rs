//! The Kalman filter and LQG (seed 000: "use the mean state estimate for the feedback").
//!
//! Model: `x_{t+1} = A x_t + B u_t + w_t`, `y_t = C x_t + v_t`, `w ~ N(0, W)`, `v ~ N(0, V)`.
//!
//! ```text
//! predict:  x^- = A x + B u                   P^- = A P A' + W
//! update:   S = C P^- C' + V                  L = P^- C' S^{-1}
//!           x = x^- + L (y - C x^-)           P = (I - L C) P^- (I - L C)' + L V L'   (Joseph form)
//! ```
//!
//! The steady-state prior covariance solves the **dual DARE**
//! `P = A P A' - A P C' (C P C' + V)^{-1} C P A' + W`, i.e. [`super::riccati::dare`] with
//! `(A', C', W, V)`; [`steady_state_kalman`] returns it with the gain `L = P C'(C P C' + V)^{-1}`.
//!
//! [`Lqg`] closes the loop with the LQR gain on the filtered estimate (the separation principle:
//! the LQR gain does not depend on the noise, the filter does not depend on the cost) and tracks
//! a set point `(x_ref, u_ref)`: `u = u_ref + K (x^ - x_ref)`. [`set_point`] computes the
//! equilibrium `(x_ref, u_ref)` that puts a chosen output at a target.

use nalgebra::{Cholesky, DMatrix, DVector, SMatrix, SVector};

use super::fixed;
use super::{LqrError, Operand};
use crate::check::check_finite_fixed;

/// A discrete-time Kalman filter on fixed-size matrices (allocation-free).
///
/// ```
/// use costate::lqr::kalman::KalmanFilter;
/// use nalgebra::{Matrix1, Vector1};
/// // a constant observed in unit noise: after n updates the variance is 1/(n + 1/p0)
/// let one = Matrix1::new(1.0);
/// let mut kf = KalmanFilter::<1, 1, 1>::new(one, Matrix1::zeros(), one, Matrix1::zeros(), one, Vector1::zeros(), one)?;
/// for y in [1.0, 3.0] {
///     kf.predict(&Vector1::zeros());
///     kf.update(&Vector1::new(y))?;
/// }
/// assert!((kf.covariance()[(0, 0)] - 1.0 / 3.0).abs() < 1e-15);
/// assert!((kf.state()[0] - 4.0 / 3.0).abs() < 1e-15);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanFilter<const NX: usize, const NU: usize, const NY: usize> {
    /// State matrix `A`.
    pub a: SMatrix<f64, NX, NX>,
    /// Input matrix `B`.
    pub b: SMatrix<f64, NX, NU>,
    /// Output matrix `C`.
    pub c: SMatrix<f64, NY, NX>,
    /// Process noise covariance `W`.
    pub w: SMatrix<f64, NX, NX>,
    /// Measurement noise covariance `V` (positive definite).
    pub v: SMatrix<f64, NY, NY>,
    x: SVector<f64, NX>,
    p: SMatrix<f64, NX, NX>,
}

impl<const NX: usize, const NU: usize, const NY: usize> KalmanFilter<NX, NU, NY> {
    /// A filter with prior mean `x0` and covariance `p0`.
    pub fn new(
        a: SMatrix<f64, NX, NX>,
        b: SMatrix<f64, NX, NU>,
        c: SMatrix<f64, NY, NX>,
        w: SMatrix<f64, NX, NX>,
        v: SMatrix<f64, NY, NY>,
        x0: SVector<f64, NX>,
        p0: SMatrix<f64, NX, NX>,
    ) -> Result<Self, LqrError> {
        check_finite_fixed(Operand::A, &a)?;
        check_finite_fixed(Operand::B, &b)?;
        check_finite_fixed(Operand::C, &c)?;
        check_finite_fixed(Operand::W, &w)?;
        check_finite_fixed(Operand::V, &v)?;
        check_finite_fixed(Operand::InitialState, &x0)?;
        check_finite_fixed(Operand::InitialCovariance, &p0)?;
        if Cholesky::new(v).is_none() {
            return Err(LqrError::Singular { what: Operand::V });
        }
        Ok(Self {
            a,
            b,
            c,
            w,
            v,
            x: x0,
            p: p0,
        })
    }

    /// The current estimate (mean).
    pub fn state(&self) -> &SVector<f64, NX> {
        &self.x
    }

    /// The current error covariance.
    pub fn covariance(&self) -> &SMatrix<f64, NX, NX> {
        &self.p
    }

    /// Time update with the applied input `u`.
    pub fn predict(&mut self, u: &SVector<f64, NU>) {
        self.x = self.a * self.x + self.b * u;
        let p = self.a * self.p * self.a.transpose() + self.w;
        self.p = (p + p.transpose()) * 0.5;
    }

    /// Measurement update with `y`; returns the innovation `y - C x^-`.
    pub fn update(&mut self, y: &SVector<f64, NY>) -> Result<SVector<f64, NY>, LqrError> {
        check_finite_fixed(Operand::Measurement, y)?;
        let s = self.c * self.p * self.c.transpose() + self.v;
        let chol = Cholesky::new(s).ok_or(LqrError::Singular {
            what: Operand::InnovationCovariance,
        })?;
        // L = P C' S^{-1}  <=>  S L' = C P
        let gain = chol.solve(&(self.c * self.p)).transpose();
        let innov = y - self.c * self.x;
        self.x += gain * innov;
        let ikc = SMatrix::<f64, NX, NX>::identity() - gain * self.c;
        let p = ikc * self.p * ikc.transpose() + gain * self.v * gain.transpose();
        self.p = (p + p.transpose()) * 0.5;
        Ok(innov)
    }
}

/// The steady-state Kalman filter: prior covariance `P` (the dual DARE's solution) and gain `L`.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyStateKalman<const NX: usize, const NY: usize> {
    /// The steady-state *prior* (predicted) error covariance.
    pub p: SMatrix<f64, NX, NX>,
    /// The steady-state gain `L = P C'(C P C' + V)^{-1}` (update: `x = x^- + L (y - C x^-)`).
    pub gain: SMatrix<f64, NX, NY>,
    /// Relative residual of the dual DARE.
    pub residual: f64,
}

/// The steady-state Kalman gain by the dual DARE `dare(A', C', W, V)`.
///
/// ```
/// use costate::lqr::kalman::steady_state_kalman;
/// use nalgebra::Matrix1;
/// // random walk x+ = x + w (W = 1) observed in unit noise: P = golden ratio, L = P / (P + 1)
/// let k = steady_state_kalman(&Matrix1::new(1.0), &Matrix1::new(1.0), &Matrix1::new(1.0), &Matrix1::new(1.0))?;
/// let phi = (1.0 + 5f64.sqrt()) / 2.0;
/// assert!((k.p[(0, 0)] - phi).abs() < 1e-14 && (k.gain[(0, 0)] - phi / (phi + 1.0)).abs() < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn steady_state_kalman<const NX: usize, const NY: usize>(
    a: &SMatrix<f64, NX, NX>,
    c: &SMatrix<f64, NY, NX>,
    w: &SMatrix<f64, NX, NX>,
    v: &SMatrix<f64, NY, NY>,
) -> Result<SteadyStateKalman<NX, NY>, LqrError> {
    let s = fixed::dare(&a.transpose(), &c.transpose(), w, v)?;
    let p = s.p;
    let sm = c * p * c.transpose() + v;
    let chol = Cholesky::new(sm).ok_or(LqrError::Singular {
        what: Operand::InnovationCovariance,
    })?;
    let gain = chol.solve(&(c * p)).transpose();
    Ok(SteadyStateKalman {
        p,
        gain,
        residual: s.residual,
    })
}

/// The equilibrium `(x_ref, u_ref)` with `x_ref = A x_ref + B u_ref` and `C_out x_ref = target`
/// (solved in the least-squares sense by SVD when the system is not square).
///
/// ```
/// use costate::lqr::kalman::set_point;
/// use nalgebra::{Matrix2, Matrix1x2, Vector1, Vector2};
/// // double integrator: hold position 2 at rest with zero force
/// let (x, u) = set_point(&Matrix2::new(1.0, 0.1, 0.0, 1.0), &Vector2::new(0.005, 0.1), &Matrix1x2::new(1.0, 0.0), &Vector1::new(2.0))?;
/// assert!((x[0] - 2.0).abs() < 1e-12 && x[1].abs() < 1e-12 && u[0].abs() < 1e-12);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn set_point<const NX: usize, const NU: usize, const NO: usize>(
    a: &SMatrix<f64, NX, NX>,
    b: &SMatrix<f64, NX, NU>,
    c_out: &SMatrix<f64, NO, NX>,
    target: &SVector<f64, NO>,
) -> Result<(SVector<f64, NX>, SVector<f64, NU>), LqrError> {
    let mut m = DMatrix::<f64>::zeros(NX + NO, NX + NU);
    let mut rhs = DVector::<f64>::zeros(NX + NO);
    for i in 0..NX {
        for j in 0..NX {
            m[(i, j)] = a[(i, j)] - if i == j { 1.0 } else { 0.0 };
        }
        for j in 0..NU {
            m[(i, NX + j)] = b[(i, j)];
        }
    }
    for i in 0..NO {
        for j in 0..NX {
            m[(NX + i, j)] = c_out[(i, j)];
        }
        rhs[NX + i] = target[i];
    }
    let z = m
        .clone()
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .map_err(|_| LqrError::Singular {
            what: Operand::SetPointSystem,
        })?;
    let res = (&m * &z - &rhs).norm();
    if !res.is_finite() || res > 1e-8 * (1.0 + rhs.norm()) {
        return Err(LqrError::Singular {
            what: Operand::SetPointUnreachable,
        });
    }
    Ok((
        SVector::from_fn(|i, _| z[i]),
        SVector::from_fn(|i, _| z[NX + i]),
    ))
}

/// LQG: the discrete LQR gain applied to the Kalman estimate, with set-point tracking.
///
/// ```
/// use costate::lqr::kalman::Lqg;
/// use nalgebra::{Matrix1, Vector1};
/// let one = Matrix1::new(1.0);
/// let mut lqg = Lqg::<1, 1, 1>::new(one, one, one, one, one, one * 0.1, one, Vector1::zeros(), one)?;
/// let u = lqg.step(&Vector1::new(1.0))?; // measure, estimate, act
/// assert!(u[0] < 0.0);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Lqg<const NX: usize, const NU: usize, const NY: usize> {
    /// The LQR gain (`u = K x`).
    pub k: SMatrix<f64, NU, NX>,
    /// The filter.
    pub filter: KalmanFilter<NX, NU, NY>,
    /// The state set point.
    pub x_ref: SVector<f64, NX>,
    /// The input at the set point.
    pub u_ref: SVector<f64, NU>,
}

impl<const NX: usize, const NU: usize, const NY: usize> Lqg<NX, NU, NY> {
    /// LQG for `x+ = A x + B u + w`, `y = C x + v`, cost `sum x'Qx + u'Ru`, noise covariances
    /// `W`, `V`, prior `(x0, P0)`; the LQR gain (`u = K x`) comes from [`fixed::dare`].
    pub fn new(
        a: SMatrix<f64, NX, NX>,
        b: SMatrix<f64, NX, NU>,
        c: SMatrix<f64, NY, NX>,
        q: SMatrix<f64, NX, NX>,
        r: SMatrix<f64, NU, NU>,
        w: SMatrix<f64, NX, NX>,
        v: SMatrix<f64, NY, NY>,
        x0: SVector<f64, NX>,
        p0: SMatrix<f64, NX, NX>,
    ) -> Result<Self, LqrError> {
        let filter = KalmanFilter::new(a, b, c, w, v, x0, p0)?;
        let s = fixed::dare(&a, &b, &q, &r)?;
        Ok(Self {
            k: s.k,
            filter,
            x_ref: SVector::zeros(),
            u_ref: SVector::zeros(),
        })
    }

    /// Tracks `(x_ref, u_ref)` from now on (see [`set_point`]).
    pub fn track(&mut self, x_ref: SVector<f64, NX>, u_ref: SVector<f64, NU>) {
        self.x_ref = x_ref;
        self.u_ref = u_ref;
    }

    /// The control for the current estimate: `u = u_ref + K (x^ - x_ref)`.
    pub fn control(&self) -> SVector<f64, NU> {
        self.u_ref + self.k * (self.filter.state() - self.x_ref)
    }

    /// One control period: update the estimate with `y`, compute `u`, predict with `u`; returns
    /// `u` (to apply now).
    pub fn step(&mut self, y: &SVector<f64, NY>) -> Result<SVector<f64, NU>, LqrError> {
        self.filter.update(y)?;
        let u = self.control();
        self.filter.predict(&u);
        Ok(u)
    }
}
