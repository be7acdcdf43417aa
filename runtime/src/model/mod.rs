//! PROVISIONAL (branch `dsl` only): the model traits in the shape the lead specified, so the
//! macro's output compiles before the real module lands on `main`. On merge, main's
//! `runtime/src/model/` replaces this file.

use nalgebra::{SMatrix, SVector};

/// A discrete map `x+ = F(x, u)`.
pub trait Dynamics<const NX: usize, const NU: usize> {
    /// State names.
    const STATE_NAMES: [&'static str; NX];
    /// Control names.
    const CONTROL_NAMES: [&'static str; NU];
    /// The step.
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX>;
    /// `fx`, `fu`; returns the step too.
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX>;
}

/// The lambda-contracted second-order blocks.
pub trait SecondOrderDynamics<const NX: usize, const NU: usize>: Dynamics<NX, NU> {
    /// Blocks of `d^2(lambda' F)/d(x,u)^2`.
    fn lambda_hessian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    );
}

/// Dynamics with run-time parameters.
pub trait ParametricDynamics<const NX: usize, const NU: usize, const NP: usize>:
    Dynamics<NX, NU>
{
    /// Parameter names.
    const PARAMETER_NAMES: [&'static str; NP];
    /// The parameters.
    fn parameters(&self) -> SVector<f64, NP>;
    /// Sets the parameters.
    fn set_parameters(&mut self, p: &SVector<f64, NP>);
    /// `fp`.
    fn parameter_jacobian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fp: &mut SMatrix<f64, NX, NP>,
    );
}

/// Stage-cost derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct StageDerivatives<const NX: usize, const NU: usize> {
    /// `lx`
    pub lx: SVector<f64, NX>,
    /// `lu`
    pub lu: SVector<f64, NU>,
    /// `lxx`
    pub lxx: SMatrix<f64, NX, NX>,
    /// `lux`
    pub lux: SMatrix<f64, NU, NX>,
    /// `luu`
    pub luu: SMatrix<f64, NU, NU>,
}

impl<const NX: usize, const NU: usize> Default for StageDerivatives<NX, NU> {
    fn default() -> Self {
        StageDerivatives {
            lx: SVector::zeros(),
            lu: SVector::zeros(),
            lxx: SMatrix::zeros(),
            lux: SMatrix::zeros(),
            luu: SMatrix::zeros(),
        }
    }
}

/// A stage cost.
pub trait StageCost<const NX: usize, const NU: usize> {
    /// The value.
    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64;
    /// Value returned; gradient and exact Hessian written.
    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64;
}

/// Terminal-cost derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalDerivatives<const NX: usize> {
    /// `lx`
    pub lx: SVector<f64, NX>,
    /// `lxx`
    pub lxx: SMatrix<f64, NX, NX>,
}

impl<const NX: usize> Default for TerminalDerivatives<NX> {
    fn default() -> Self {
        TerminalDerivatives {
            lx: SVector::zeros(),
            lxx: SMatrix::zeros(),
        }
    }
}

/// A terminal cost.
pub trait TerminalCost<const NX: usize> {
    /// The value.
    fn value(&self, x: &SVector<f64, NX>) -> f64;
    /// Value returned; gradient and exact Hessian written.
    fn derivatives(&self, x: &SVector<f64, NX>, d: &mut TerminalDerivatives<NX>) -> f64;
}
