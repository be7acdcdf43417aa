//! The Riccati solvers on fixed-size nalgebra matrices: `SMatrix` in, `SMatrix` out.
//!
//! The model traits and `#[costate::model]` give `fx`, `fu` as `SMatrix<f64, N, N>` and
//! `SMatrix<f64, N, M>`; these four functions take them as they are and return `P` and `K`
//! with their sizes in the type, so no shape is checked at run time and no `Option` comes back.
//! They are [`riccati::dare`], [`riccati::dlqr`], [`riccati::care`] and [`riccati::lqr`], the same
//! arithmetic, with the results copied into fixed-size matrices: bit for bit the same
//! numbers. Those stay the entry points for large dense problems and run-time sizes (faer
//! `Mat`s, which the solvers compute in, and the generalized, option-taking and workspace-reusing
//! [`RiccatiSolver`](super::riccati::RiccatiSolver) forms).
//!
//! Signs as everywhere in costate: [`dare`] and [`care`] give `K` of `u = K x`; [`dlqr`] and
//! [`lqr`] give MATLAB's `K` of `u = -K x` as `k_matlab`; `control(&x)` applies either.
//!
//! ```
//! use costate::lqr::fixed;
//! use nalgebra::{Matrix1, Matrix2, Vector2, matrix};
//! // the double integrator sampled at 0.1 s
//! let a = matrix![1.0, 0.1; 0.0, 1.0];
//! let b = matrix![0.005; 0.1];
//! let (q, r) = (Matrix2::identity(), Matrix1::new(0.1));
//! let s = fixed::dare(&a, &b, &q, &r)?;
//! let x = Vector2::new(1.0, 0.0);
//! let u = s.control(&x); // u = K x, K a 1 x 2 SMatrix
//! assert_eq!(u, s.k * x);
//! // the closed loop A + B K is stable
//! let closed = a + b * s.k;
//! assert!(closed.complex_eigenvalues().iter().all(|l| l.norm() < 1.0));
//! // MATLAB's dlqr: the same law with the opposite sign in the matrix
//! let g = fixed::dlqr(&a, &b, &q, &r)?;
//! assert_eq!(g.k_matlab, -s.k);
//! assert_eq!(g.control(&x), u);
//! # Ok::<(), costate::lqr::LqrError>(())
//! ```

use nalgebra::SMatrix;

use super::LqrError;
use super::riccati::{self, LqrGain, RiccatiSolution};

/// A DARE or CARE solution on fixed-size matrices: `P` is `N x N`, `K` is `M x N`.
pub type FixedRiccatiSolution<const N: usize, const M: usize> =
    RiccatiSolution<SMatrix<f64, N, N>, SMatrix<f64, M, N>>;

/// An LQR design ([`dlqr`], [`lqr`]) on fixed-size matrices: `P` is `N x N`, `k_matlab` is
/// `M x N` (`u = -k_matlab x`).
pub type FixedLqrGain<const N: usize, const M: usize> =
    LqrGain<SMatrix<f64, N, N>, SMatrix<f64, M, N>>;

/// The faer solution copied into fixed-size matrices. The solvers check `A` (n x n) and `B`
/// (n x m) and return `P` n x n and `K` m x n, so with `N`, `M` from the arguments' types the
/// shapes agree by construction.
fn to_fixed<const N: usize, const M: usize>(s: RiccatiSolution) -> FixedRiccatiSolution<N, M> {
    RiccatiSolution {
        p: SMatrix::from_fn(|i, j| s.p[(i, j)]),
        k: SMatrix::from_fn(|i, j| s.k[(i, j)]),
        residual: s.residual,
        iterations: s.iterations,
        newton_steps: s.newton_steps,
        condition: s.condition,
    }
}

/// The DARE `P = A'PA - A'PB(R + B'PB)^{-1}B'PA + Q` and its gain `K` of `u = K x`
/// ([`riccati::dare`] on fixed-size matrices).
pub fn dare<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<FixedRiccatiSolution<N, M>, LqrError> {
    riccati::dare(a, b, q, r).map(to_fixed)
}

/// The discrete LQR design in MATLAB's convention, `u = -K x` ([`riccati::dlqr`] on fixed-size
/// matrices).
pub fn dlqr<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<FixedLqrGain<N, M>, LqrError> {
    dare(a, b, q, r).map(LqrGain::from)
}

/// The CARE `0 = A'P + PA - PBR^{-1}B'P + Q` and its gain `K` of `u = K x`
/// ([`riccati::care`] on fixed-size matrices).
pub fn care<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<FixedRiccatiSolution<N, M>, LqrError> {
    riccati::care(a, b, q, r).map(to_fixed)
}

/// The continuous LQR design in MATLAB's convention, `u = -K x` ([`riccati::lqr`] on
/// fixed-size matrices).
pub fn lqr<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<FixedLqrGain<N, M>, LqrError> {
    care(a, b, q, r).map(LqrGain::from)
}
