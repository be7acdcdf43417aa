//! What derivatives a model declares, for the solvers that choose their method at run time
//! ([`crate::ddp::Solver::solve`] with a [`crate::ddp::Method`], [`crate::mpc::Mpc::step`]).
//!
//! iLQR needs [`Dynamics`]; DDP also needs [`SecondOrderDynamics`]. A method picked at run
//! time cannot be checked against the model's traits by the compiler, so the model says what
//! it has through [`MaybeSecondOrder`], and DDP on a model without second derivatives is a
//! typed error ([`crate::ddp::DdpError::SecondOrderUnavailable`]) rather than a missing bound.
//! Every [`SecondOrderDynamics`] model (every `#[costate::model]`, [`super::LinearDynamics`],
//! an integrated [`super::ode::SecondOrderOde`]) has it by a blanket implementation; a
//! first-order model is wrapped in [`FirstOrder`], or implements the trait itself with
//! `type SecondOrder = NoSecondOrder;`.

use nalgebra::{SMatrix, SVector};

use super::{Dynamics, SecondOrderDynamics};

/// Dynamics that may or may not have the second-order term DDP adds: `second_order` returns
/// the model as a [`SecondOrderDynamics`] where it is one, `None` otherwise.
///
/// A model with second derivatives gets this from the blanket implementation below (so it
/// cannot implement it otherwise); one without implements it in one line, keeping the default
/// `second_order`:
///
/// ```
/// use costate::model::{Dynamics, MaybeSecondOrder, NoSecondOrder};
/// use costate::nalgebra::{SMatrix, SVector};
///
/// /// A model known only by its Jacobians (a simulator's, a learned one).
/// struct Learned;
///
/// impl Dynamics<1, 1> for Learned {
///     fn step(&self, x: &SVector<f64, 1>, u: &SVector<f64, 1>) -> SVector<f64, 1> {
///         x * 0.9 + u
///     }
///     fn linearize(
///         &self,
///         x: &SVector<f64, 1>,
///         u: &SVector<f64, 1>,
///         fx: &mut SMatrix<f64, 1, 1>,
///         fu: &mut SMatrix<f64, 1, 1>,
///     ) -> SVector<f64, 1> {
///         fx.fill(0.9);
///         fu.fill(1.0);
///         self.step(x, u)
///     }
/// }
///
/// impl MaybeSecondOrder<1, 1> for Learned {
///     type SecondOrder = NoSecondOrder;
/// }
///
/// assert!(Learned.second_order().is_none());
/// ```
pub trait MaybeSecondOrder<const NX: usize, const NU: usize>: Dynamics<NX, NU> {
    /// The model's second-order part: the model itself where it has one, [`NoSecondOrder`]
    /// where it has none.
    type SecondOrder: SecondOrderDynamics<NX, NU>;

    /// The model as [`SecondOrderDynamics`], or `None` (the default) if it has no second
    /// derivatives.
    fn second_order(&self) -> Option<&Self::SecondOrder> {
        None
    }
}

impl<const NX: usize, const NU: usize, M: SecondOrderDynamics<NX, NU>> MaybeSecondOrder<NX, NU>
    for M
{
    type SecondOrder = M;

    #[inline(always)]
    fn second_order(&self) -> Option<&M> {
        Some(self)
    }
}

/// The second-order part of a model that has none: a type without values, so a
/// [`MaybeSecondOrder::second_order`] naming it can only return `None`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoSecondOrder {}

impl<const NX: usize, const NU: usize> Dynamics<NX, NU> for NoSecondOrder {
    fn step(&self, _: &SVector<f64, NX>, _: &SVector<f64, NU>) -> SVector<f64, NX> {
        match *self {}
    }

    fn linearize(
        &self,
        _: &SVector<f64, NX>,
        _: &SVector<f64, NU>,
        _: &mut SMatrix<f64, NX, NX>,
        _: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        match *self {}
    }
}

impl<const NX: usize, const NU: usize> SecondOrderDynamics<NX, NU> for NoSecondOrder {
    fn lambda_hessian(
        &self,
        _: &SVector<f64, NX>,
        _: &SVector<f64, NU>,
        _: &SVector<f64, NX>,
        _: &mut SMatrix<f64, NX, NX>,
        _: &mut SMatrix<f64, NU, NX>,
        _: &mut SMatrix<f64, NU, NU>,
    ) {
        match *self {}
    }
}

/// Any [`Dynamics`] as a model without second derivatives: the same map and Jacobians, and
/// [`MaybeSecondOrder`] with `None`, for a model that cannot implement it itself (a
/// [`super::ode::Discretised`] first-order ODE, a type of another crate) or to keep a
/// second-order model's DDP term out of a run-time [`crate::ddp::Method`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrder<M>(pub M);

impl<const NX: usize, const NU: usize, M: Dynamics<NX, NU>> Dynamics<NX, NU> for FirstOrder<M> {
    const STATE_NAMES: [&'static str; NX] = M::STATE_NAMES;
    const CONTROL_NAMES: [&'static str; NU] = M::CONTROL_NAMES;

    #[inline(always)]
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        self.0.step(x, u)
    }

    #[inline(always)]
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        self.0.linearize(x, u, fx, fu)
    }

    fn constant_jacobians(&self) -> bool {
        self.0.constant_jacobians()
    }
}

impl<const NX: usize, const NU: usize, M: Dynamics<NX, NU>> MaybeSecondOrder<NX, NU>
    for FirstOrder<M>
{
    type SecondOrder = NoSecondOrder;
}
