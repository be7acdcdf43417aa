//! Benchmark systems with a known optimal value, to check the HJB solvers against.

use nalgebra::{SMatrix, SVector, vector};

use super::ControlAffine;

/// Vamvoudakis & Lewis 2010 (Automatica 46, "Online actor-critic algorithm ...", example 2,
/// after Nevistic & Primbs 1996), with `Q(x) = x'x` and `R = 1`:
///
/// `x1' = -x1 + x2`, `x2' = -x1/2 - x2 (1 - (cos 2x1 + 2)^2) / 2 + (cos 2x1 + 2) u`.
///
/// The optimal value is `V* = x1^2 / 2 + x2^2` ([`Self::optimal_value`]) with the policy
/// `u* = -(cos 2x1 + 2) x2` ([`Self::optimal_control`]): substituted into the HJB they give zero
/// identically.
///
/// ```
/// use costate::hjb::ControlAffine;
/// use costate::hjb::systems::VamvoudakisLewis;
/// use nalgebra::vector;
/// let sys = VamvoudakisLewis;
/// let x = vector![0.3, -0.7];
/// let u = sys.optimal_control(&x);
/// // HJB: grad V*' (f + g u*) + Q + u*^2 = 0 with grad V* = (x1, 2 x2)
/// let xdot = sys.f(&x) + sys.g(&x) * vector![u];
/// let hjb = x[0] * xdot[0] + 2.0 * x[1] * xdot[1] + sys.state_cost(&x) + u * u;
/// assert!(hjb.abs() < 1e-15);
/// assert_eq!(sys.optimal_value(&x), 0.5 * 0.3 * 0.3 + 0.7 * 0.7);
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct VamvoudakisLewis;

impl VamvoudakisLewis {
    /// `V*(x) = x1^2 / 2 + x2^2`.
    pub fn optimal_value(&self, x: &SVector<f64, 2>) -> f64 {
        0.5 * x[0] * x[0] + x[1] * x[1]
    }

    /// `u*(x) = -(cos 2x1 + 2) x2`.
    pub fn optimal_control(&self, x: &SVector<f64, 2>) -> f64 {
        -((2.0 * x[0]).cos() + 2.0) * x[1]
    }
}

impl ControlAffine<2, 1> for VamvoudakisLewis {
    fn f(&self, x: &SVector<f64, 2>) -> SVector<f64, 2> {
        let c = (2.0 * x[0]).cos() + 2.0;
        vector![-x[0] + x[1], -0.5 * x[0] - 0.5 * x[1] * (1.0 - c * c)]
    }
    fn g(&self, x: &SVector<f64, 2>) -> SMatrix<f64, 2, 1> {
        SMatrix::<f64, 2, 1>::new(0.0, (2.0 * x[0]).cos() + 2.0)
    }
    fn state_cost(&self, x: &SVector<f64, 2>) -> f64 {
        x.norm_squared()
    }
}
