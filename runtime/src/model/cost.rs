//! The cost traits: stage costs `l(x, u, t)` and terminal costs `lf(x)` with gradients and
//! Hessians, and their weighted-residual form `0.5 r' W r` for Gauss-Newton Hessians.
//!
//! A cost owns its run-time inputs (a target state, weights, a reference trajectory) as fields,
//! and receives the knot index `t`: the solver never has to know what a cost reads, and a
//! model (the plant) is declared once for any number of costs (the tasks).

use nalgebra::{SMatrix, SVector};

use super::products::{dot, mul, tr_mul};

/// The first and second derivatives of a stage cost at one point.
///
/// `lux` is `d2 l / du dx` (`NU x NX`); `lxx` and `luu` are stored in full (both triangles),
/// as the backward pass adds them to full matrices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageDerivatives<const NX: usize, const NU: usize> {
    /// `dl/dx`.
    pub lx: SVector<f64, NX>,
    /// `dl/du`.
    pub lu: SVector<f64, NU>,
    /// `d2l/dx2`.
    pub lxx: SMatrix<f64, NX, NX>,
    /// `d2l/du dx`.
    pub lux: SMatrix<f64, NU, NX>,
    /// `d2l/du2`.
    pub luu: SMatrix<f64, NU, NU>,
}

impl<const NX: usize, const NU: usize> Default for StageDerivatives<NX, NU> {
    fn default() -> Self {
        Self {
            lx: SVector::zeros(),
            lu: SVector::zeros(),
            lxx: SMatrix::zeros(),
            lux: SMatrix::zeros(),
            luu: SMatrix::zeros(),
        }
    }
}

/// The first and second derivatives of a terminal cost at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerminalDerivatives<const NX: usize> {
    /// `dlf/dx`.
    pub lx: SVector<f64, NX>,
    /// `d2lf/dx2` (both triangles).
    pub lxx: SMatrix<f64, NX, NX>,
}

impl<const NX: usize> Default for TerminalDerivatives<NX> {
    fn default() -> Self {
        Self {
            lx: SVector::zeros(),
            lxx: SMatrix::zeros(),
        }
    }
}

/// A running cost `l(x, u, t)` at knot `t`, with its gradient and exact Hessian.
pub trait StageCost<const NX: usize, const NU: usize> {
    /// The cost at `(x, u)` at knot `t`.
    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64;

    /// The cost, with every entry of `d` written: the gradient and the exact Hessian.
    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64;

    /// Whether the Hessians `lxx`, `lux`, `luu` are the same at every knot and point (a
    /// quadratic cost with fixed weights). A solver may then take them from
    /// [`StageCost::derivatives`] at one knot of a trajectory and ask only for
    /// [`StageCost::gradient`] at the others. The default, `false`, is always correct; `true`
    /// is a promise, and a cost whose Hessians vary gets wrong steps from it.
    fn constant_hessians(&self) -> bool {
        false
    }

    /// The cost, with `d.lx` and `d.lu` written (the Hessians in `d` may be written too, or
    /// left as they were). The default is [`StageCost::derivatives`]; a cost with
    /// [`StageCost::constant_hessians`] overrides it to skip them.
    fn gradient(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        self.derivatives(t, x, u, d)
    }
}

/// A final cost `lf(x)`, with its gradient and exact Hessian.
pub trait TerminalCost<const NX: usize> {
    /// The cost at `x`.
    fn value(&self, x: &SVector<f64, NX>) -> f64;

    /// The cost, with every entry of `d` written.
    fn derivatives(&self, x: &SVector<f64, NX>, d: &mut TerminalDerivatives<NX>) -> f64;
}

/// A stage cost written as a weighted residual, `l = 0.5 r(x, u, t)' W_t r(x, u, t)` with `W_t`
/// symmetric positive semidefinite. Besides the exact Hessian of [`StageCost`], a solver can
/// then use the Gauss-Newton Hessian `J' W J`, which is positive semidefinite by construction
/// and needs only first derivatives of `r` ([`StageResidual::gauss_newton`]).
pub trait StageResidual<const NX: usize, const NU: usize, const NR: usize>:
    StageCost<NX, NU>
{
    /// The residual `r(x, u, t)`.
    fn residual(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NR>;

    /// The residual, with its Jacobians `rx = dr/dx` and `ru = dr/du` written in full.
    fn residual_jacobians(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        rx: &mut SMatrix<f64, NR, NX>,
        ru: &mut SMatrix<f64, NR, NU>,
    ) -> SVector<f64, NR>;

    /// The weight `W_t` (symmetric positive semidefinite).
    fn weight(&self, t: usize) -> SMatrix<f64, NR, NR>;

    /// `W_t`'s diagonal where `W_t` is diagonal, else `None` (the default). With it
    /// [`StageResidual::gauss_newton`] scales the residual's rows instead of multiplying by
    /// the dense `W_t` (27 rows made that product most of a 7-DoF arm's Gauss-Newton cost).
    /// `#[costate::model]`'s residual costs, whose weights are per row, give it.
    fn weight_diagonal(&self, _t: usize) -> Option<SVector<f64, NR>> {
        None
    }

    /// The cost, with `d` holding its gradient and the Gauss-Newton Hessian
    /// (`lxx = rx' W rx`, `lux = ru' W rx`, `luu = ru' W ru`). Allocates nothing.
    fn gauss_newton(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        let mut rx = SMatrix::<f64, NR, NX>::zeros();
        let mut ru = SMatrix::<f64, NR, NU>::zeros();
        let r = self.residual_jacobians(t, x, u, &mut rx, &mut ru);
        let (wr, wrx, wru) = match self.weight_diagonal(t) {
            Some(w) => (
                r.component_mul(&w),
                scale_rows(&rx, &w),
                scale_rows(&ru, &w),
            ),
            None => {
                let w = self.weight(t);
                (w * r, w * rx, w * ru)
            }
        };
        d.lx = rx.tr_mul(&wr);
        d.lu = ru.tr_mul(&wr);
        d.lxx = rx.tr_mul(&wrx);
        d.lux = ru.tr_mul(&wrx);
        d.luu = ru.tr_mul(&wru);
        0.5 * r.dot(&wr)
    }
}

/// A terminal cost written as a weighted residual, `lf = 0.5 r(x)' W r(x)`.
pub trait TerminalResidual<const NX: usize, const NR: usize>: TerminalCost<NX> {
    /// The residual `r(x)`.
    fn residual(&self, x: &SVector<f64, NX>) -> SVector<f64, NR>;

    /// The residual, with its Jacobian `rx = dr/dx` written in full.
    fn residual_jacobian(
        &self,
        x: &SVector<f64, NX>,
        rx: &mut SMatrix<f64, NR, NX>,
    ) -> SVector<f64, NR>;

    /// The weight `W` (symmetric positive semidefinite).
    fn weight(&self) -> SMatrix<f64, NR, NR>;

    /// `W`'s diagonal where `W` is diagonal, else `None` (the default), as
    /// [`StageResidual::weight_diagonal`].
    fn weight_diagonal(&self) -> Option<SVector<f64, NR>> {
        None
    }

    /// The cost, with `d` holding its gradient and the Gauss-Newton Hessian `rx' W rx`.
    fn gauss_newton(&self, x: &SVector<f64, NX>, d: &mut TerminalDerivatives<NX>) -> f64 {
        let mut rx = SMatrix::<f64, NR, NX>::zeros();
        let r = self.residual_jacobian(x, &mut rx);
        let (wr, wrx) = match self.weight_diagonal() {
            Some(w) => (r.component_mul(&w), scale_rows(&rx, &w)),
            None => {
                let w = self.weight();
                (w * r, w * rx)
            }
        };
        d.lx = rx.tr_mul(&wr);
        d.lxx = rx.tr_mul(&wrx);
        0.5 * r.dot(&wr)
    }
}

/// `diag(w) m`: row `i` of `m` times `w_i`.
fn scale_rows<const R: usize, const C: usize>(
    m: &SMatrix<f64, R, C>,
    w: &SVector<f64, R>,
) -> SMatrix<f64, R, C> {
    let mut scaled = *m;
    for i in 0..R {
        scaled.row_mut(i).scale_mut(w[i]);
    }
    scaled
}

/// The quadratic tracking cost
/// `0.5 (x - x_ref)' Q (x - x_ref) + (x - x_ref)' N (u - u_ref) + 0.5 (u - u_ref)' R (u - u_ref)`,
/// the same at every knot. Its Gauss-Newton and exact Hessians coincide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticCost<const NX: usize, const NU: usize> {
    /// `Q` (symmetric).
    pub q: SMatrix<f64, NX, NX>,
    /// `R` (symmetric).
    pub r: SMatrix<f64, NU, NU>,
    /// The cross weight `N` (`NX x NU`).
    pub n: SMatrix<f64, NX, NU>,
    /// The state reference.
    pub x_ref: SVector<f64, NX>,
    /// The control reference.
    pub u_ref: SVector<f64, NU>,
}

impl<const NX: usize, const NU: usize> QuadraticCost<NX, NU> {
    /// `0.5 x'Qx + 0.5 u'Ru` (no cross term, references at zero).
    pub fn new(q: SMatrix<f64, NX, NX>, r: SMatrix<f64, NU, NU>) -> Self {
        Self {
            q,
            r,
            n: SMatrix::zeros(),
            x_ref: SVector::zeros(),
            u_ref: SVector::zeros(),
        }
    }

    /// The same weights around the references `x_ref`, `u_ref`.
    pub fn tracking(mut self, x_ref: SVector<f64, NX>, u_ref: SVector<f64, NU>) -> Self {
        self.x_ref = x_ref;
        self.u_ref = u_ref;
        self
    }
}

impl<const NX: usize, const NU: usize> StageCost<NX, NU> for QuadraticCost<NX, NU> {
    #[inline(always)]
    fn value(&self, _t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64 {
        let (dx, du) = (x - self.x_ref, u - self.u_ref);
        let (q, n, r) = (&self.q, &self.n, &self.r);
        0.5 * dot(&dx, &mul(q, &dx)) + dot(&dx, &mul(n, &du)) + 0.5 * dot(&du, &mul(r, &du))
    }

    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        d.lxx = self.q;
        d.lux = self.n.transpose();
        d.luu = self.r;
        self.gradient(t, x, u, d)
    }

    fn constant_hessians(&self) -> bool {
        true
    }

    #[inline(always)]
    fn gradient(
        &self,
        _t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        let (dx, du) = (x - self.x_ref, u - self.u_ref);
        d.lx = mul(&self.q, &dx) + mul(&self.n, &du);
        d.lu = mul(&self.r, &du) + tr_mul(&self.n, &dx);
        // dx' l_x + du' l_u = dx'Q dx + 2 dx'N du + du'R du: the value from the gradient,
        // without the three products again
        0.5 * (dx.dot(&d.lx) + du.dot(&d.lu))
    }
}

/// The quadratic terminal cost `0.5 (x - x_ref)' Q (x - x_ref)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticTerminalCost<const NX: usize> {
    /// `Q` (symmetric).
    pub q: SMatrix<f64, NX, NX>,
    /// The state reference.
    pub x_ref: SVector<f64, NX>,
}

impl<const NX: usize> QuadraticTerminalCost<NX> {
    /// `0.5 (x - x_ref)' Q (x - x_ref)`.
    pub fn new(q: SMatrix<f64, NX, NX>, x_ref: SVector<f64, NX>) -> Self {
        Self { q, x_ref }
    }
}

impl<const NX: usize> TerminalCost<NX> for QuadraticTerminalCost<NX> {
    #[inline(always)]
    fn value(&self, x: &SVector<f64, NX>) -> f64 {
        let dx = x - self.x_ref;
        0.5 * dot(&dx, &mul(&self.q, &dx))
    }

    fn derivatives(&self, x: &SVector<f64, NX>, d: &mut TerminalDerivatives<NX>) -> f64 {
        let dx = x - self.x_ref;
        d.lx = mul(&self.q, &dx);
        d.lxx = self.q;
        0.5 * dx.dot(&d.lx)
    }
}
