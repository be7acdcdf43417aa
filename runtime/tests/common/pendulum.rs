//! A damped pendulum with hand-written derivatives, shared by the model-trait and solver
//! tests.

use costate::model::check::Block;
use costate::model::{Dynamics, Parameters, ParametricDynamics, SecondOrderDynamics};
use nalgebra::{SMatrix, SVector, matrix, vector};

/// A damped pendulum `theta'' = -a sin(theta) - b omega + u` by explicit Euler, with its
/// parameters `p = [a, b]` and every derivative written by hand. `bug` plants one mistake.
#[derive(Debug, Clone, Copy)]
pub struct Pendulum {
    /// `g / l`.
    pub a: f64,
    /// Viscous damping.
    pub b: f64,
    /// The Euler step.
    pub dt: f64,
    /// A planted mistake in one block, or none.
    pub bug: Option<Block>,
}

impl Pendulum {
    /// `a = 9.81`, `b = 0.3`, `dt = 0.05`, no mistake.
    pub const fn new() -> Self {
        Self {
            a: 9.81,
            b: 0.3,
            dt: 0.05,
            bug: None,
        }
    }
    /// The same with `bug` planted.
    pub fn with_bug(bug: Block) -> Self {
        Self {
            bug: Some(bug),
            ..Self::new()
        }
    }
}

impl Dynamics<2, 1> for Pendulum {
    const STATE_NAMES: [&'static str; 2] = ["theta", "omega"];
    const CONTROL_NAMES: [&'static str; 1] = ["torque"];

    fn step(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
        let acc = -self.a * x[0].sin() - self.b * x[1] + u[0];
        vector![x[0] + self.dt * x[1], x[1] + self.dt * acc]
    }

    fn linearize(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        fx: &mut SMatrix<f64, 2, 2>,
        fu: &mut SMatrix<f64, 2, 1>,
    ) -> SVector<f64, 2> {
        let dt = self.dt;
        *fx = matrix![1.0, dt; -dt * self.a * x[0].cos(), 1.0 - dt * self.b];
        *fu = matrix![0.0; dt];
        if self.bug == Some(Block::Fu) {
            fu[(1, 0)] = -dt; // a sign error
        }
        self.step(x, u)
    }
}

impl SecondOrderDynamics<2, 1> for Pendulum {
    fn lambda_hessian(
        &self,
        x: &SVector<f64, 2>,
        _u: &SVector<f64, 1>,
        lambda: &SVector<f64, 2>,
        hxx: &mut SMatrix<f64, 2, 2>,
        hux: &mut SMatrix<f64, 1, 2>,
        huu: &mut SMatrix<f64, 1, 1>,
    ) {
        let mut h00 = lambda[1] * self.dt * self.a * x[0].sin();
        if self.bug == Some(Block::Hxx) {
            h00 *= 0.5; // a forgotten factor
        }
        *hxx = matrix![h00, 0.0; 0.0, 0.0];
        hux.fill(0.0);
        huu.fill(0.0);
    }
}

impl Parameters<2> for Pendulum {
    const PARAMETER_NAMES: [&'static str; 2] = ["g_over_l", "damping"];

    fn parameters(&self) -> SVector<f64, 2> {
        vector![self.a, self.b]
    }

    fn set_parameters(&mut self, p: &SVector<f64, 2>) {
        (self.a, self.b) = (p[0], p[1]);
    }
}

impl ParametricDynamics<2, 1, 2> for Pendulum {
    fn parameter_jacobian(
        &self,
        x: &SVector<f64, 2>,
        _u: &SVector<f64, 1>,
        fp: &mut SMatrix<f64, 2, 2>,
    ) {
        let sign = if self.bug == Some(Block::Fp) {
            1.0
        } else {
            -1.0
        };
        *fp = matrix![0.0, 0.0; sign * self.dt * x[0].sin(), -self.dt * x[1]];
    }
}
