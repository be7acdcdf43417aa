//! The dynamics traits: a discrete map `x+ = F(x, u, p)` with its first- and second-order
//! derivatives and its parameter Jacobian.

use nalgebra::{SMatrix, SVector};

use super::Parameters;
use super::ode::StageSensitivities;
use super::products::mul;

/// A discrete-time map `x+ = F(x, u)` with its Jacobians: what every trajectory solver needs.
///
/// Continuous models are discretised before they get here (the `#[costate::model]` macro does
/// it with the integrator and step it is given), and the derivatives are those of the discrete
/// map the solver actually uses, not of the continuous vector field.
///
/// The sizes are const generic parameters of the trait rather than associated constants:
/// stable Rust cannot size an array by an associated constant of a generic type, and a solver
/// generic over `M: Dynamics<NX, NU>` has to size its per-knot storage by `NX` and `NU`.
///
/// Implementations must not allocate or panic; a model that cannot evaluate at a point (a
/// division by zero, a square root of a negative number) returns non-finite entries, which the
/// solvers detect and report.
pub trait Dynamics<const NX: usize, const NU: usize> {
    /// Names of the state components, for logs and CSV headers. The default repeats `"x"`;
    /// the macro writes the declared names.
    const STATE_NAMES: [&'static str; NX] = ["x"; NX];
    /// Names of the control components. The default repeats `"u"`.
    const CONTROL_NAMES: [&'static str; NU] = ["u"; NU];

    /// The next state `F(x, u)`.
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX>;

    /// The next state and, written into `fx` and `fu`, the Jacobians `dF/dx` and `dF/du` at
    /// `(x, u)`. Every entry of both outputs is written.
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX>;

    /// Whether `dF/dx` and `dF/du` are the same at every `(x, u)` (affine dynamics). A solver
    /// may then [`Dynamics::linearize`] at one knot of a trajectory and use that pair of
    /// Jacobians at every knot, rather than have the same matrices written at each; and, as
    /// affine dynamics have no second derivatives, DDP need not ask
    /// [`SecondOrderDynamics::lambda_hessian`] for zeros. The default, `false`, is always
    /// correct; `true` is a promise, and a model whose Jacobians vary gets wrong steps from it.
    fn constant_jacobians(&self) -> bool {
        false
    }
}

/// The second-order term of the dynamics that DDP adds to iLQR: the Hessian of the scalar
/// `lambda' F(x, u)` for a given co-state `lambda`, in blocks.
///
/// ```text
/// hxx = d2(lambda' F)/dx2  (NX x NX, symmetric)
/// hux = d2(lambda' F)/du dx (NU x NX; the xu block is its transpose)
/// huu = d2(lambda' F)/du2  (NU x NU, symmetric)
/// ```
///
/// Contracting with `lambda` first gives one symmetric matrix instead of `NX` Hessians, which
/// is all the DDP backward pass uses (`Q_xx += hxx` with `lambda = V_x'` of the next knot).
pub trait SecondOrderDynamics<const NX: usize, const NU: usize>: Dynamics<NX, NU> {
    /// Writes every entry of `hxx`, `hux` and `huu` at `(x, u)` for the co-state `lambda`
    /// (both triangles of the symmetric blocks).
    fn lambda_hessian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    );

    /// Whether [`SecondOrderDynamics::linearize_keeping`] keeps what
    /// [`SecondOrderDynamics::lambda_hessian_kept`] can reuse (`false` by default): the
    /// solvers then keep a [`StageSensitivities`] per knot. Models integrated through more
    /// than one stage at run time say `true` ([`super::ode::Discretised`], and
    /// `#[costate::model]`'s `derivatives = stages` with RK4).
    fn keeps_stage_sensitivities(&self) -> bool {
        false
    }

    /// [`Dynamics::linearize`], leaving in `kept` what the lambda-Hessian at the same `(x,
    /// u)` would compute again. By default `linearize`, keeping nothing.
    fn linearize_keeping(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
        kept: &mut StageSensitivities<NX, NU>,
    ) -> SVector<f64, NX> {
        let _ = kept;
        self.linearize(x, u, fx, fu)
    }

    /// [`SecondOrderDynamics::lambda_hessian`] from what [`SecondOrderDynamics::linearize_keeping`]
    /// left in `kept`: the same results, whether or not `kept` holds this `(x, u)` (it is
    /// computed again where it does not). By default `lambda_hessian`.
    #[allow(clippy::too_many_arguments)]
    fn lambda_hessian_kept(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        kept: &StageSensitivities<NX, NU>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        let _ = kept;
        self.lambda_hessian(x, u, lambda, hxx, hux, huu);
    }
}

/// Dynamics that depend on run-time parameters `p` (masses, lengths, gains), with the
/// parameter Jacobian `dF/dp`: for system identification (fitting `p` to data by
/// Gauss-Newton) and for sensitivities of an optimal trajectory to the model. The parameters
/// themselves are read and replaced through [`Parameters`].
pub trait ParametricDynamics<const NX: usize, const NU: usize, const NP: usize>:
    Dynamics<NX, NU> + Parameters<NP>
{
    /// Writes every entry of `fp = dF/dp` at `(x, u)` and the current parameters.
    fn parameter_jacobian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fp: &mut SMatrix<f64, NX, NP>,
    );
}

/// Linear time-invariant dynamics `x+ = A x + B u + c`: the model of linear-quadratic
/// problems (on which iLQR and DDP must agree with [`crate::lqr::finite`]) and of
/// linearisations. Its second-order term is zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearDynamics<const NX: usize, const NU: usize> {
    /// `A`.
    pub a: SMatrix<f64, NX, NX>,
    /// `B`.
    pub b: SMatrix<f64, NX, NU>,
    /// The affine term `c`.
    pub c: SVector<f64, NX>,
}

impl<const NX: usize, const NU: usize> LinearDynamics<NX, NU> {
    /// `x+ = A x + B u`.
    pub fn new(a: SMatrix<f64, NX, NX>, b: SMatrix<f64, NX, NU>) -> Self {
        Self {
            a,
            b,
            c: SVector::zeros(),
        }
    }
}

impl<const NX: usize, const NU: usize> Dynamics<NX, NU> for LinearDynamics<NX, NU> {
    #[inline(always)]
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        mul(&self.a, x) + mul(&self.b, u) + self.c
    }

    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        fx.copy_from(&self.a);
        fu.copy_from(&self.b);
        self.step(x, u)
    }

    fn constant_jacobians(&self) -> bool {
        true
    }
}

impl<const NX: usize, const NU: usize> SecondOrderDynamics<NX, NU> for LinearDynamics<NX, NU> {
    fn lambda_hessian(
        &self,
        _x: &SVector<f64, NX>,
        _u: &SVector<f64, NU>,
        _lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        hxx.fill(0.0);
        hux.fill(0.0);
        huu.fill(0.0);
    }
}
