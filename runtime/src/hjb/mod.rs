//! The Hamilton-Jacobi-Bellman equation by value-function approximation (seed 002).
//!
//! For the control-affine system `xdot = f(x) + g(x) u` and the cost `int (Q(x) + W(u)) dt`,
//! the value is approximated as `V(x) = W' phi(x)` with a basis whose gradients are exact
//! ([`basis`]), which turns the HJB partial differential equation into algebraic (policy
//! iteration, [`policy_iteration`]) or ordinary differential (fixed final time,
//! [`fixed_time`]) equations in the weights, solved by least squares over sample points.
//!
//! | item | what | reference |
//! |---|---|---|
//! | [`basis::Monomials`] | all monomials up to a degree, exact gradients | |
//! | [`policy_iteration::policy_iteration`] | `W_j' grad phi (f + g u_j) + Q + W(u_j) = 0` by LS, `u_{j+1} = -1/2 R^{-1} g' grad phi' W_j` | Beard, Saridis & Wen 1997 (Galerkin); Abu-Khalaf & Lewis 2005 |
//! | [`policy_iteration::InputCost::Bounded`] | `|u_i| <= lambda` via `W(u) = 2 int_0^u lambda atanh(v / lambda) R dv` | Abu-Khalaf & Lewis 2005 |
//! | [`fixed_time::fixed_final_time`] | `V(x, t) = w(t)' phi(x)`, weights integrated backward from `t_f` | Cheng, Lewis & Abu-Khalaf 2007 |
//! | [`systems::VamvoudakisLewis`] | a nonlinear benchmark with known `V*` and `u*` | Vamvoudakis & Lewis 2010 |
//!
//! Systems and bases may also be declared through `#[costate::model]` (`#[drift]`,
//! `#[input_gain]`, `#[state_cost]`, `#[basis]`): the macro implements [`ControlAffine`],
//! [`ControlAffineJacobians`] and [`basis::Basis`] with exact derivatives generated at compile
//! time.
//!
//! Failures are [`crate::adp::AdpError`] values: a rank-deficient sample set, a policy that is
//! not admissible (the evaluated `V` is not positive on the samples), non-finite numbers.

pub mod basis;
pub mod fixed_time;
pub mod policy_iteration;
pub mod systems;

use nalgebra::{SMatrix, SVector};

/// A control-affine system `xdot = f(x) + g(x) u` with the state cost `Q(x) >= 0`.
pub trait ControlAffine<const NX: usize, const NU: usize> {
    /// The drift `f(x)`.
    fn f(&self, x: &SVector<f64, NX>) -> SVector<f64, NX>;
    /// The input matrix `g(x)`.
    fn g(&self, x: &SVector<f64, NX>) -> SMatrix<f64, NX, NU>;
    /// The state cost `Q(x)`.
    fn state_cost(&self, x: &SVector<f64, NX>) -> f64;
}

/// The exact first derivatives of a [`ControlAffine`] system, which `#[costate::model]`
/// generates for a `#[drift]` and `#[input_gain]` declaration: what a linearisation about an
/// operating point needs (an LQR design there, or an initial admissible policy).
pub trait ControlAffineJacobians<const NX: usize, const NU: usize>: ControlAffine<NX, NU> {
    /// `df/dx` at `x`.
    fn drift_jacobian(&self, x: &SVector<f64, NX>) -> SMatrix<f64, NX, NX>;
    /// `d g_j / dx` at `x` for every input `j`, `g_j` the `j`-th column of `g`.
    fn gain_jacobians(&self, x: &SVector<f64, NX>) -> [SMatrix<f64, NX, NX>; NU];
    /// The linearisation `d(xdot) = A dx + B du` at `(x, u)`: `A = df/dx + sum_j u_j dg_j/dx`,
    /// `B = g(x)`.
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) -> (SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>) {
        let mut a = self.drift_jacobian(x);
        for (gj, uj) in self.gain_jacobians(x).iter().zip(u.iter()) {
            a += gj * *uj;
        }
        (a, self.g(x))
    }
}
