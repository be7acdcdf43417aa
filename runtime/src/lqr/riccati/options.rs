//! What a caller passes to the Riccati solvers besides the matrices, and what they return.

use faer::Mat;

use super::condition::RiccatiCondition;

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
    /// Estimate the condition number of the solution ([`RiccatiSolution::condition`]; SLICOT
    /// SB02QD / SB02SD, see the module docs, "Conditioning"). Default `false`: the estimate
    /// takes 15-20 Lyapunov / Stein solves, 2.5-5.2 times the Riccati solve (measured at
    /// n = 4 .. 128).
    pub condition: bool,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        Self {
            max_iterations: 64,
            tolerance: 1e-14,
            refine_above: 1e-14,
            condition: false,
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
    /// The condition estimate and forward error bound of `P`, when
    /// [`RiccatiOptions::condition`] asked for it (`None` otherwise, and from the generalized
    /// solvers).
    pub condition: Option<RiccatiCondition>,
}
