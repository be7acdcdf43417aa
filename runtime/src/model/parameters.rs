//! The run-time parameters of a model (masses, lengths, gains), read and replaced as one
//! vector: what system identification moves and what sensitivities are taken in.

use nalgebra::SVector;

/// A model's `NP` run-time parameters as a vector, in one fixed order.
///
/// Both parametric families build on it: [`super::ParametricDynamics`] (the discrete map's
/// `dF/dp`) and [`super::ode::ParametricOde`] (the rate's `df/dp`). A model implements its
/// parameters once, so a macro model in stage mode, which is both an ODE and a discrete map,
/// answers `model.parameters()` without a qualified path, and [`super::ode::Discretised`]
/// forwards its ODE's.
pub trait Parameters<const NP: usize> {
    /// Names of the parameters, in the order of [`Parameters::parameters`]. The default
    /// repeats `"p"`; the macro writes the declared field names.
    const PARAMETER_NAMES: [&'static str; NP] = ["p"; NP];

    /// The current parameter values.
    fn parameters(&self) -> SVector<f64, NP>;

    /// Replaces the parameter values.
    fn set_parameters(&mut self, p: &SVector<f64, NP>);
}
