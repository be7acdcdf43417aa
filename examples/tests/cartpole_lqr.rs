//! The LQR design of `examples/cartpole_lqr.rs` from the DSL's Jacobians at the upright
//! cart-pole: the Jacobians are the step's exact ones (central differences), the closed loop of
//! the linearisation is stable, and the gain balances the nonlinear model from a 0.3 rad tilt.

use costate::lqr::fixed;
use costate::model::Dynamics;
use costate::nalgebra::{SMatrix, SVector};
use costate_examples::models::cartpole::Cartpole;
use costate_examples::problems::{UPRIGHT, cartpole_upright_weights};

#[test]
fn the_lqr_gain_from_the_dsl_jacobians_balances_the_nonlinear_cart_pole() {
    let model = Cartpole::default();
    let (mut a, mut b) = (SMatrix::<f64, 4, 4>::zeros(), SMatrix::<f64, 4, 1>::zeros());
    model.linearize(&SVector::from(UPRIGHT), &SVector::zeros(), &mut a, &mut b);
    let (q, r) = cartpole_upright_weights();
    let k = fixed::dare(&a, &b, &q, &r).unwrap().k;
    let closed = a + b * k;
    let rho = closed
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    assert!(rho < 0.99, "spectral radius {rho}");
    // the Jacobians the gain came from are the exact ones of the step (central differences)
    let opts = costate::model::check::FdOptions::default();
    let report =
        costate::model::check::dynamics(&model, &SVector::from(UPRIGHT), &SVector::zeros(), &opts);
    report.unwrap().ensure(1e-7).unwrap();
    let target = SVector::<f64, 4>::from(UPRIGHT);
    let mut x = target + SVector::from([0.0, -0.3, 0.0, 0.0]);
    for _ in 0..160 {
        x = model.step(&x, &(k * (x - target)));
    }
    assert!((x - target).amax() < 1e-3, "{x}");
}
