//! What a caller passes to the Riccati solvers besides the matrices, and what they return.

use faer::Mat;

/// Options of the Riccati solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiccatiOptions {
    /// Maximum number of doubling steps (each squares the convergence factor). Default 64.
    pub max_iterations: usize,
    /// Doubling stops when `|H_{k+1} - H_k|_F <= tolerance |H_{k+1}|_F`. Default `1e-14`.
    pub tolerance: f64,
    /// A Newton (Hewer / Kleinman) refinement step is taken when the relative residual after
    /// doubling is above this value. `0.0` always refines, `f64::INFINITY` never. Default `1e-14`.
    pub refine_above: f64,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        Self {
            max_iterations: 64,
            tolerance: 1e-14,
            refine_above: 1e-14,
        }
    }
}

/// The solution of a DARE or CARE.
#[derive(Debug, Clone)]
pub struct RiccatiSolution {
    /// The stabilizing solution `P` (n x n, symmetric).
    pub p: Mat<f64>,
    /// The optimal gain `K` (m x n), `u = K x`.
    pub k: Mat<f64>,
    /// The relative residual of `P` (see the module docs for the definition).
    pub residual: f64,
    /// Doubling steps executed.
    pub iterations: usize,
    /// Newton refinement steps kept (0 or 1).
    pub newton_steps: usize,
}
