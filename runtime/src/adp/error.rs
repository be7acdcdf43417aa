//! The typed errors of the ADP and HJB solvers.

use crate::lqr::LqrError;

/// Why an approximate-dynamic-programming or HJB computation could not return a result.
///
/// Every learner checks the data it is given and what it computed: a failure is one of these
/// values, never a panic and never a silently non-finite matrix. [`crate::hjb`] uses the same
/// type. Argument errors (shapes, finiteness) and singular systems are not repeated here: they
/// are [`LqrError`] values in [`AdpError::Lqr`], the one vocabulary the crate's solvers share.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AdpError {
    /// An option is out of its domain (for example a zero batch size or a negative tolerance).
    #[error("invalid option: {what}")]
    InvalidOption {
        /// Which option, and what is allowed.
        what: &'static str,
    },
    /// The least-squares problem for the weights is rank deficient: the data are not
    /// persistently exciting (too few samples, no probing noise, a trajectory that has lost
    /// directions). The problem is reported, not solved by a pseudo-inverse.
    #[error(
        "rank-deficient least squares: numerical rank {rank} of {unknowns} unknowns from {rows} \
         samples (reciprocal condition estimate {rcond:e}); the data are not persistently exciting"
    )]
    RankDeficient {
        /// Number of unknown weights.
        unknowns: usize,
        /// Numerical rank found by the pivoted QR factorisation.
        rank: usize,
        /// Number of equations (samples).
        rows: usize,
        /// `|R_kk| / |R_11|` at the first rejected pivot (0 when rows < unknowns).
        rcond: f64,
    },
    /// A model-based policy iteration was started from a gain that does not stabilise the
    /// plant: the closed loop has an eigenvalue with real part >= 0 (continuous time) or modulus
    /// >= 1 (discrete time).
    #[error("the gain is not stabilizing: closed-loop {measure} is {value}")]
    NotStabilizing {
        /// `"spectral abscissa"` (continuous) or `"spectral radius"` (discrete).
        measure: &'static str,
        /// Its value.
        value: f64,
    },
    /// A matrix that must be positive (or negative) definite is not. For the model-free policy
    /// iterations this is how a non-stabilizing policy shows up: the value matrix of an
    /// unstable closed loop that solves the Bellman/Lyapunov equation is indefinite.
    #[error("{what} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix (and what it usually means).
        what: &'static str,
    },
    /// The zero-sum game has no saddle point for this `gamma`: `gamma^2 I - E'PE` is not
    /// positive definite, or the game Riccati iteration has no stabilizing solution. `gamma` is
    /// below (or too close to) the smallest achievable L2 gain.
    #[error("the zero-sum game has no saddle point: {what} (gamma = {gamma})")]
    GameNotSolvable {
        /// What failed.
        what: &'static str,
        /// The attenuation level tried.
        gamma: f64,
    },
    /// An iteration blew up: the iterate became non-finite or larger than the divergence bound.
    #[error("diverged at iteration {iteration}: |{what}| reached {norm:e}")]
    Diverged {
        /// Iteration at which the bound was crossed.
        iteration: usize,
        /// Which quantity.
        what: &'static str,
        /// Its Frobenius norm (or `inf`).
        norm: f64,
    },
    /// An argument error in the crate's shared vocabulary (a wrong shape, a non-finite entry:
    /// the checks `lqr`, `adp` and `hjb` share), a singular linear system, or a failure of a
    /// solver of [`crate::lqr`] used inside (the Lyapunov / Stein solves of the policy
    /// iterations, the Riccati residuals). Its message is the [`LqrError`]'s, unchanged.
    #[error(transparent)]
    Lqr(#[from] LqrError),
}
