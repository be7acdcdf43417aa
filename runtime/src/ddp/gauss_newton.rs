//! The Gauss-Newton view of a residual cost: the same cost with the Hessian `J' W J`.

use core::marker::PhantomData;

use nalgebra::SVector;

use crate::model::{
    StageCost, StageDerivatives, StageResidual, TerminalCost, TerminalDerivatives, TerminalResidual,
};

/// A residual cost whose [`StageCost::derivatives`] (or [`TerminalCost::derivatives`]) returns
/// the Gauss-Newton Hessian instead of the exact one, so that the solver runs iLQR with
/// Gauss-Newton cost Hessians on a cost that also has exact ones. `NR` is the residual size.
///
/// ```
/// # use costate::ddp::GaussNewton;
/// # fn f<C: costate::model::StageResidual<2, 1, 3>>(cost: C) {
/// let gn = GaussNewton::<_, 3>::new(cost); // pass &gn as the stage cost
/// # }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussNewton<C, const NR: usize> {
    /// The wrapped residual cost.
    pub cost: C,
    residual: PhantomData<[(); NR]>,
}

impl<C, const NR: usize> GaussNewton<C, NR> {
    /// Wraps `cost`.
    pub fn new(cost: C) -> Self {
        Self {
            cost,
            residual: PhantomData,
        }
    }
}

impl<const NX: usize, const NU: usize, const NR: usize, C: StageResidual<NX, NU, NR>>
    StageCost<NX, NU> for GaussNewton<C, NR>
{
    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64 {
        self.cost.value(t, x, u)
    }

    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        self.cost.gauss_newton(t, x, u, d)
    }
}

impl<const NX: usize, const NR: usize, C: TerminalResidual<NX, NR>> TerminalCost<NX>
    for GaussNewton<C, NR>
{
    fn value(&self, x: &SVector<f64, NX>) -> f64 {
        self.cost.value(x)
    }

    fn derivatives(&self, x: &SVector<f64, NX>, d: &mut TerminalDerivatives<NX>) -> f64 {
        self.cost.gauss_newton(x, d)
    }
}
