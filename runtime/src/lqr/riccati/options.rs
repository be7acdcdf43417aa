//! What a caller passes to the Riccati solvers besides the matrices, and what they return.

use faer::{Col, ColRef, Mat};
use nalgebra::{SMatrix, SVector};

use crate::lqr::LqrError;

use super::condition::RiccatiCondition;
use crate::lqr::Operand;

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

/// The solution of a DARE or CARE: faer matrices from [`dare`](super::dare) and
/// [`care`](super::care), fixed-size nalgebra ones ([`FixedRiccatiSolution`]) from
/// [`fixed::dare`](crate::lqr::fixed::dare) and [`fixed::care`](crate::lqr::fixed::care).
///
/// The gain follows costate's one convention, **`u = K x`** (the minus sign is in `K`);
/// [`control`](Self::control) applies it.
///
/// `#[non_exhaustive]`: a later diagnostic is a new field, not a breaking change; read the
/// fields, or destructure with `..`.
///
/// [`FixedRiccatiSolution`]: crate::lqr::fixed::FixedRiccatiSolution
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct RiccatiSolution<P = Mat<f64>, K = Mat<f64>> {
    /// The stabilizing solution `P` (n x n, symmetric).
    pub p: P,
    /// The optimal gain `K` (m x n) of `u = K x`.
    pub k: K,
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

impl RiccatiSolution {
    /// The optimal control `u = K x` at the state `x` (n entries), or
    /// [`LqrError::DimensionMismatch`] naming `x` if it has not `n` rows.
    ///
    /// ```
    /// use costate::lqr::dare;
    /// use faer::{col, mat};
    /// // x+ = x + u, Q = R = 1: u = -phi / (1 + phi) x
    /// let s = dare(mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref())?;
    /// let u = s.control(col![2.0].as_ref())?;
    /// let phi = (1.0 + 5f64.sqrt()) / 2.0;
    /// assert!((u[0] + 2.0 * phi / (1.0 + phi)).abs() < 1e-14);
    /// # Ok::<(), costate::lqr::LqrError>(())
    /// ```
    pub fn control(&self, x: ColRef<'_, f64>) -> Result<Col<f64>, LqrError> {
        feedback(&self.k, x)
    }
}

/// `K x`, with `x`'s length checked against `K`'s columns (a faer product would panic).
pub(super) fn feedback(k: &Mat<f64>, x: ColRef<'_, f64>) -> Result<Col<f64>, LqrError> {
    if x.nrows() != k.ncols() {
        return Err(LqrError::DimensionMismatch {
            what: Operand::State,
            expected_rows: k.ncols(),
            expected_cols: 1,
            got_rows: x.nrows(),
            got_cols: 1,
        });
    }
    Ok(k * x)
}

impl<const N: usize, const M: usize> RiccatiSolution<SMatrix<f64, N, N>, SMatrix<f64, M, N>> {
    /// The optimal control `u = K x` at the state `x`.
    pub fn control(&self, x: &SVector<f64, N>) -> SVector<f64, M> {
        self.k * x
    }
}
