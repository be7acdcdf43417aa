//! Calling the model traits allocates nothing: the built-in implementations, the provided
//! Gauss-Newton methods and the finite-difference checker, under allocation-counter's counting
//! global allocator (it counts per thread, so parallel tests do not disturb the count).

use costate::model::check::{self, FdOptions};
use costate::model::{
    Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost, SecondOrderDynamics, StageCost,
    StageDerivatives, StageResidual, TerminalCost, TerminalDerivatives,
};
use nalgebra::{SMatrix, SVector, matrix, vector};

/// A residual cost `0.5 |x - 1|^2 + 0.5 u^2` as `0.5 r'r`.
struct Residual;

impl StageCost<2, 1> for Residual {
    fn value(&self, t: usize, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> f64 {
        0.5 * self.residual(t, x, u).norm_squared()
    }
    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        d: &mut StageDerivatives<2, 1>,
    ) -> f64 {
        self.gauss_newton(t, x, u, d)
    }
}

impl StageResidual<2, 1, 3> for Residual {
    fn residual(&self, _t: usize, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 3> {
        vector![x[0] - 1.0, x[1] - 1.0, u[0]]
    }
    fn residual_jacobians(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        rx: &mut SMatrix<f64, 3, 2>,
        ru: &mut SMatrix<f64, 3, 1>,
    ) -> SVector<f64, 3> {
        *rx = matrix![1.0, 0.0; 0.0, 1.0; 0.0, 0.0];
        *ru = matrix![0.0; 0.0; 1.0];
        self.residual(t, x, u)
    }
    fn weight(&self, _t: usize) -> SMatrix<f64, 3, 3> {
        SMatrix::identity()
    }
}

#[test]
fn model_trait_calls_and_checks_allocate_nothing() {
    let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.0; 0.1]);
    let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity());
    let term = QuadraticTerminalCost::new(SMatrix::identity(), vector![1.0, 0.0]);
    let (x, u, l) = (vector![0.3, -0.2], vector![0.5], vector![1.0, -1.0]);
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
    let (mut sd, mut td) = (StageDerivatives::default(), TerminalDerivatives::default());
    let o = FdOptions::default();

    let mut sink = 0.0;
    let info = allocation_counter::measure(|| {
        sink += m.step(&x, &u)[0];
        sink += m.linearize(&x, &u, &mut fx, &mut fu)[1];
        m.lambda_hessian(&x, &u, &l, &mut hxx, &mut hux, &mut huu);
        sink += cost.value(0, &x, &u) + cost.derivatives(0, &x, &u, &mut sd);
        sink += term.value(&x) + term.derivatives(&x, &mut td);
        sink +=
            Residual.derivatives(1, &x, &u, &mut sd) + Residual.gauss_newton(1, &x, &u, &mut sd);
        sink += check::dynamics(&m, &x, &u, &o).unwrap().worst().error;
        sink += check::second_order(&m, &x, &u, &l, &o)
            .unwrap()
            .worst()
            .error;
        sink += check::stage_cost(&cost, 0, &x, &u, &o)
            .unwrap()
            .worst()
            .error;
        sink += check::stage_residual(&Residual, 0, &x, &u, &o)
            .unwrap()
            .worst()
            .error;
        sink += check::terminal_cost(&term, &x, &o).unwrap().worst().error;
    });
    assert!(sink.is_finite());
    assert_eq!(info.count_total, 0, "the model calls allocated");
}
