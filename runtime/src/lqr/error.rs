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
        /// Which argument (for example [`Operand::B`] or [`Operand::StageCxu`]).
        what: Operand,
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
        what: Operand,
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
        what: Operand,
    },
    /// The state weight `Q` is not symmetric.
    #[error("{what} is not symmetric (relative asymmetry {asymmetry:e})")]
    NotSymmetric {
        /// Which argument.
        what: Operand,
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
        what: Operand,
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
        /// The equation.
        equation: Equation,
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
        what: Operand,
    },
}

/// A matrix, vector or scalar an [`LqrError`] names: an argument of a solver of
/// [`crate::lqr`], [`crate::adp`] or [`crate::hjb`] (the shape and finiteness checks they
/// share), a matrix such a solver forms and factors, or a result it computes. Its `Display` is
/// the name the module docs use (`"A"`, `"stage 3: C_xu"`, `"R + B'PB"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Operand {
    // arguments
    /// The state matrix `A` (also the left factor of the Sylvester equation).
    A,
    /// The input matrix `B` (also the right factor of the Sylvester equation).
    B,
    /// The output matrix `C` of a Kalman filter, or the right-hand side of the Sylvester
    /// equation `AX + XB = C`.
    C,
    /// The descriptor matrix `E` of a generalized Riccati equation, or the disturbance input
    /// matrix of the zero-sum game ([`crate::adp::hinf`]).
    E,
    /// The state weight `Q` (also the constant term of a Lyapunov / Stein equation).
    Q,
    /// The control weight `R`.
    R,
    /// The cross weight `S` of a generalized Riccati equation (cost `2 x'S u`).
    S,
    /// The process noise covariance `W` of a Kalman filter.
    W,
    /// The measurement noise covariance `V` of a Kalman filter.
    V,
    /// A Riccati solution `P` handed to a residual.
    P,
    /// The initial state `x0`.
    InitialState,
    /// The initial covariance `P0` of a Kalman filter.
    InitialCovariance,
    /// A state `x` (the argument of a feedback law, or a sample).
    State,
    /// A control `u` (of a sample, or a plant step).
    Control,
    /// A disturbance `w` of a zero-sum game's sample.
    Disturbance,
    /// The successor `x_next` of a sample.
    NextState,
    /// The state `x_start` at the start of an integral-reinforcement interval.
    StartState,
    /// The state `x_end` at its end.
    EndState,
    /// A Kalman filter's measurement `y`.
    Measurement,
    /// A feedback gain `K` applied to a plant.
    Gain,
    /// The initial stabilizing gain `K0` of a policy iteration.
    InitialGain,
    /// The initial gain `L0` of the model-free Q-learning.
    InitialQGain,
    /// The integral cost of an integral-reinforcement interval.
    Cost,
    /// The sample time `T` of a zero-order hold.
    SampleTime,
    /// `A` of finite-horizon stage `stage`.
    StageA {
        /// The stage index (0-based).
        stage: usize,
    },
    /// `B` of finite-horizon stage `stage`.
    StageB {
        /// The stage index (0-based).
        stage: usize,
    },
    /// The dynamics offset `f` of stage `stage`.
    StageF {
        /// The stage index (0-based).
        stage: usize,
    },
    /// The cost's state Hessian `C_xx` of stage `stage`.
    StageCxx {
        /// The stage index (0-based).
        stage: usize,
    },
    /// The cost's cross term `C_xu` of stage `stage`.
    StageCxu {
        /// The stage index (0-based).
        stage: usize,
    },
    /// The cost's control Hessian `C_uu` of stage `stage`.
    StageCuu {
        /// The stage index (0-based).
        stage: usize,
    },
    /// The cost's state gradient `c_x` of stage `stage`.
    StageCx {
        /// The stage index (0-based).
        stage: usize,
    },
    /// The cost's control gradient `c_u` of stage `stage`.
    StageCu {
        /// The stage index (0-based).
        stage: usize,
    },
    /// The terminal cost's Hessian `V_N`.
    TerminalVxx,
    /// The terminal cost's gradient `v_N`.
    TerminalVx,
    // matrices the solvers form and factor
    /// The shifted state matrix `A - γI` (of a Cayley transform).
    ShiftedA,
    /// The closed-loop matrix `A_c = A + BK` of a Newton step.
    ClosedLoop,
    /// Its shift `A_c - γI`.
    ShiftedClosedLoop,
    /// The Cayley-transformed `W_γ` of the doubling algorithm.
    CayleyW,
    /// The doubling step's `I + G_k H_k`.
    DoublingStep,
    /// The shifted iterate `sX + γI` of the sign-function iteration.
    ShiftedIterate,
    /// `R + B'PB`, the control Hessian of a discrete Riccati step.
    ControlHessian,
    /// The block `U11` of the Hamiltonian's stable invariant subspace.
    U11,
    /// The Hamiltonian's stable invariant subspace (it needs `n` eigenvalues with Re < 0).
    StableSubspace,
    /// The exchange of two Schur blocks (their eigenvalues too close to reorder).
    SchurExchange,
    /// The denominator `V - U` of a Padé approximant of `e^A`.
    PadeDenominator,
    /// The innovation covariance `C P C' + V` of a Kalman update.
    InnovationCovariance,
    /// The linear system of [`crate::lqr::set_point`].
    SetPointSystem,
    /// The same system without an exact solution (the target is not reachable at an
    /// equilibrium).
    SetPointUnreachable,
    /// The regression matrix of an ADP least-squares fit.
    RegressionMatrix,
    /// Its right-hand side.
    RegressionRhs,
    /// The least-squares system of an ADP fit.
    LeastSquares,
    /// The same, solved before it was factored.
    LeastSquaresUnfactored,
    /// The matrix whose eigenvalues decide stability in [`crate::adp`].
    StabilityMatrix,
    /// The Schur decomposition of that matrix (it did not converge).
    StabilitySchur,
    /// The learned Q function's control block `H_uu` (positive definite when the Q function
    /// has a minimum in `u`).
    Huu,
    /// The learned Q function's joint control and disturbance block
    /// `[[H_uu, H_uw], [H_wu, H_ww]]` of the zero-sum game.
    GameHessian,
    /// The zero-sum game's `Rt + Bt'P Bt` (controls and disturbances stacked).
    GameControlHessian,
    /// The value function of an HJB policy iteration evaluated on its samples (positive
    /// definite for an admissible policy).
    SampledValue,
    /// The value matrix of a model-free policy evaluation (positive definite for a
    /// stabilizing policy).
    PolicyValue,
    /// A simulated plant's state.
    PlantState,
    /// The weights `w(t)` of the fixed-time HJB integration.
    HjbWeights,
    // results
    /// The solution `X` of a Lyapunov, Stein or Sylvester equation.
    Solution,
    /// A value function of the finite-horizon backward pass.
    ValueFunction,
    /// The cost of a finite-horizon rollout.
    RolloutCost,
    /// The Riccati residual of a Newton step.
    Residual,
    /// The Cayley transform of the doubling algorithm.
    CayleyTransform,
    /// An iterate of the doubling algorithm.
    DoublingIterate,
    /// The matrix exponential `e^A`.
    Exponential,
    /// The HJB residual on the samples.
    HjbResidual,
}

impl core::fmt::Display for Operand {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let name = match *self {
            Operand::StageA { stage } => return write!(f, "stage {stage}: A"),
            Operand::StageB { stage } => return write!(f, "stage {stage}: B"),
            Operand::StageF { stage } => return write!(f, "stage {stage}: f"),
            Operand::StageCxx { stage } => return write!(f, "stage {stage}: C_xx"),
            Operand::StageCxu { stage } => return write!(f, "stage {stage}: C_xu"),
            Operand::StageCuu { stage } => return write!(f, "stage {stage}: C_uu"),
            Operand::StageCx { stage } => return write!(f, "stage {stage}: c_x"),
            Operand::StageCu { stage } => return write!(f, "stage {stage}: c_u"),
            Operand::A => "A",
            Operand::B => "B",
            Operand::C => "C",
            Operand::E => "E",
            Operand::Q => "Q",
            Operand::R => "R",
            Operand::S => "S",
            Operand::W => "W (process noise covariance)",
            Operand::V => "V (measurement noise covariance)",
            Operand::P => "P",
            Operand::InitialState => "x0",
            Operand::InitialCovariance => "P0",
            Operand::State => "x",
            Operand::Control => "u",
            Operand::Disturbance => "w",
            Operand::NextState => "x_next",
            Operand::StartState => "x_start",
            Operand::EndState => "x_end",
            Operand::Measurement => "y",
            Operand::Gain => "K",
            Operand::InitialGain => "K0",
            Operand::InitialQGain => "L0",
            Operand::Cost => "cost",
            Operand::SampleTime => "sample time T (must be finite and >= 0)",
            Operand::TerminalVxx => "terminal V_N",
            Operand::TerminalVx => "terminal v_N",
            Operand::ShiftedA => "A - γI",
            Operand::ClosedLoop => "A_c",
            Operand::ShiftedClosedLoop => "A_c - γI",
            Operand::CayleyW => "W_γ",
            Operand::DoublingStep => "I + G_k H_k",
            Operand::ShiftedIterate => "sX + γI",
            Operand::ControlHessian => "R + B'PB",
            Operand::U11 => "U11",
            Operand::StableSubspace => {
                "the Hamiltonian's stable subspace (not n eigenvalues with Re < 0)"
            }
            Operand::SchurExchange => "a Schur block exchange (eigenvalues too close)",
            Operand::PadeDenominator => "Padé denominator V - U",
            Operand::InnovationCovariance => "innovation covariance C P C' + V",
            Operand::SetPointSystem => "set-point system",
            Operand::SetPointUnreachable => {
                "set-point system (target not reachable at equilibrium)"
            }
            Operand::RegressionMatrix => "least-squares regression matrix",
            Operand::RegressionRhs => "least-squares right-hand side",
            Operand::LeastSquares => "least-squares system",
            Operand::LeastSquaresUnfactored => "least-squares system (not factored)",
            Operand::StabilityMatrix => "matrix of the eigenvalue test",
            Operand::StabilitySchur => "Schur decomposition (no convergence)",
            Operand::Huu => "H_uu (the learned Q function has no minimum in u)",
            Operand::GameHessian => "[[H_uu, H_uw], [H_wu, H_ww]]",
            Operand::GameControlHessian => "Rt + Bt'P Bt",
            Operand::SampledValue => {
                "the evaluated V on the samples (the policy is not admissible)"
            }
            Operand::PolicyValue => {
                "value matrix of the evaluated policy (the policy is not stabilizing)"
            }
            Operand::PlantState => "plant state",
            Operand::HjbWeights => "w(t)",
            Operand::Solution => "X",
            Operand::ValueFunction => "value function",
            Operand::RolloutCost => "rollout cost",
            Operand::Residual => "residual",
            Operand::CayleyTransform => "Cayley transform",
            Operand::DoublingIterate => "doubling iterate",
            Operand::Exponential => "e^A",
            Operand::HjbResidual => "HJB residual",
        };
        f.write_str(name)
    }
}

/// The matrix equation of an [`LqrError::SingularEquation`]; its `Display` is the equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Equation {
    /// The continuous Lyapunov equation `A'X + XA + Q = 0` ([`crate::lqr::lyapunov()`]).
    Lyapunov,
    /// The discrete Lyapunov (Stein) equation `A'XA - X + Q = 0` ([`crate::lqr::stein()`]).
    Stein,
    /// The Sylvester equation `AX + XB = C` ([`crate::lqr::sylvester()`]).
    Sylvester,
}

impl core::fmt::Display for Equation {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Equation::Lyapunov => "A'X + XA + Q = 0",
            Equation::Stein => "A'XA - X + Q = 0",
            Equation::Sylvester => "AX + XB = C",
        })
    }
}
