//! The typed errors of the LQR and Riccati family.

/// Why an LQR, Riccati, Kalman or matrix-exponential computation could not return a result.
///
/// Every solver in [`crate::lqr`] checks its input before it computes, and checks what it
/// computed before it returns: a failure is one of these values, never a panic and never a
/// silently non-finite matrix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LqrError {
    /// A matrix has the wrong shape for the problem.
    #[error(
        "dimension mismatch: {what} is {got_rows}x{got_cols}, expected {expected_rows}x{expected_cols}"
    )]
    DimensionMismatch {
        /// Which argument (for example `"B"` or `"stage 3: C_xu"`).
        what: &'static str,
        /// Rows the problem needs.
        expected_rows: usize,
        /// Columns the problem needs.
        expected_cols: usize,
        /// Rows given.
        got_rows: usize,
        /// Columns given.
        got_cols: usize,
    },
    /// The horizon of the data does not match the solver's workspace.
    #[error("horizon mismatch: the workspace was sized for {expected} stages, {got} were given")]
    HorizonMismatch {
        /// Stages the workspace holds.
        expected: usize,
        /// Stages given.
        got: usize,
    },
    /// An input entry is NaN or infinite.
    #[error("non-finite input: {what} has a NaN or infinite entry at ({row}, {col})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
    },
    /// The control weight `R` is not symmetric positive definite.
    #[error("R is not symmetric positive definite")]
    RNotPositiveDefinite,
    /// A weight that must be positive semidefinite (the state weight `Q` of a Riccati
    /// equation) has a negative eigenvalue.
    #[error("{what} is not positive semidefinite")]
    NotPositiveSemidefinite {
        /// Which argument.
        what: &'static str,
    },
    /// The state weight `Q` is not symmetric.
    #[error("{what} is not symmetric (relative asymmetry {asymmetry:e})")]
    NotSymmetric {
        /// Which argument.
        what: &'static str,
        /// `|M - M'|_F / |M|_F`.
        asymmetry: f64,
    },
    /// `(A, B)` is not stabilizable: an eigenvalue of `A` outside the stability region
    /// (|λ| >= 1 for discrete time, Re λ >= 0 for continuous time) is uncontrollable, or
    /// controllable only below working precision (then the eigenvalue is the closed loop's
    /// that the best answer found left outside).
    #[error("(A, B) is not stabilizable: the eigenvalue {re} + {im}i of A is uncontrollable")]
    NotStabilizable {
        /// Real part of the uncontrollable eigenvalue.
        re: f64,
        /// Imaginary part of the uncontrollable eigenvalue.
        im: f64,
    },
    /// `(A, Q)` is not detectable: an eigenvalue of `A` with |λ| >= 1 (discrete) or
    /// Re λ >= 0 (continuous) is unobservable through `Q` and no stabilizing solution was
    /// found: on the boundary none exists (strictly outside it the Riccati solvers return the
    /// only semidefinite stabilizing solution; see [`crate::lqr::riccati`]).
    #[error("(A, Q) is not detectable: the eigenvalue {re} + {im}i of A is unobservable")]
    NotDetectable {
        /// Real part of the unobservable eigenvalue.
        re: f64,
        /// Imaginary part of the unobservable eigenvalue.
        im: f64,
    },
    /// In the finite-horizon backward pass, the control Hessian `Q_uu` of a stage is not
    /// positive definite, so the stage has no unique minimiser.
    #[error("Q_uu is not positive definite at stage {stage}")]
    QuuNotPositiveDefinite {
        /// The stage index `t` (0-based).
        stage: usize,
    },
    /// A matrix that must be inverted is numerically singular.
    #[error("{what} is numerically singular")]
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// A Lyapunov, Stein or Sylvester equation is singular to working precision: two
    /// eigenvalues `λ` (of the left factor) and `μ` (of the right one) have `λ + μ ≈ 0`
    /// (Lyapunov, Sylvester) or `λ μ ≈ 1` (Stein), so the solution is not unique or does not
    /// exist (see [`mod@crate::lqr::lyapunov`]).
    #[error(
        "{equation} is singular: the eigenvalues {} + {}i and {} + {}i are a critical pair",
        lambda.0, lambda.1, mu.0, mu.1
    )]
    SingularEquation {
        /// The equation, for example `"A'X + XA + Q = 0"`.
        equation: &'static str,
        /// One eigenvalue `(re, im)` of the pair.
        lambda: (f64, f64),
        /// The other eigenvalue `(re, im)`.
        mu: (f64, f64),
    },
    /// An iteration did not reach its tolerance although no structural defect was found.
    #[error("no convergence after {iterations} iterations (relative residual {residual:e})")]
    NoConvergence {
        /// Iterations executed.
        iterations: usize,
        /// Relative residual of the last iterate.
        residual: f64,
    },
    /// A computation produced a non-finite value from finite input (overflow).
    #[error("overflow: {what} became non-finite")]
    Overflow {
        /// Which quantity.
        what: &'static str,
    },
}
