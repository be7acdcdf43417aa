//! The typed errors of the iLQR / DDP solver: malformed input, found before any work is done.

/// Why [`super::Solver`] refused a problem. What happens to a well-formed problem (converged,
/// iteration limit, a model that returned NaN) is a [`super::Status`] instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DdpError {
    /// The workspace was built for horizon 0: there is no control to optimise.
    #[error("the horizon is 0: there is no control to optimise")]
    EmptyHorizon,
    /// A warm start does not have the length of the workspace's horizon.
    #[error("{what} has {got} entries, the horizon needs {expected}")]
    LengthMismatch {
        /// Which warm start ([`Argument::Controls`] or [`Argument::States`]).
        what: Argument,
        /// The length the horizon needs (`T` controls, `T + 1` states).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An input entry is NaN or infinite.
    #[error(
        "non-finite input: {what} has a NaN or infinite entry at knot {knot}, component {index}"
    )]
    NonFinite {
        /// Which input.
        what: Argument,
        /// The knot (0 for `x0` and bounds).
        knot: usize,
        /// The component.
        index: usize,
    },
    /// A control bound has `lower > upper`.
    #[error("control bound {index}: lower {lower} > upper {upper}")]
    InvertedBounds {
        /// The control component.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// [`super::Method::Ddp`] chosen at run time ([`super::Solver::solve`], an MPC step) on
    /// dynamics without second derivatives ([`crate::model::MaybeSecondOrder::second_order`]
    /// is `None`): DDP's term cannot be formed. [`super::Method::Ilqr`] solves such a model.
    #[error(
        "Method::Ddp needs the dynamics' second derivatives, which this model does not have (Method::Ilqr needs only the Jacobians)"
    )]
    SecondOrderUnavailable,
    /// An option is out of its range.
    #[error("invalid option `{option}`: {requirement}")]
    InvalidOption {
        /// Which option.
        option: Setting,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

/// An input of a solve ([`DdpError::LengthMismatch`], [`DdpError::NonFinite`]; the SQP's
/// [`crate::sqp::SqpError`] names its inputs by the same enum).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Argument {
    /// The initial state `x0` (the measured state, for MPC).
    InitialState,
    /// The warm start's controls.
    Controls,
    /// The warm start's states.
    States,
    /// The control bounds.
    ControlBounds,
    /// The state bounds (the SQP's).
    StateBounds,
}

impl core::fmt::Display for Argument {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Argument::InitialState => "x0",
            Argument::Controls => "controls",
            Argument::States => "states",
            Argument::ControlBounds => "control bounds",
            Argument::StateBounds => "state bounds",
        })
    }
}

/// An option of a solver, by its field's name: of [`super::Options`] or [`super::AlOptions`]
/// ([`DdpError::InvalidOption`]), [`crate::sqp::Options`] ([`crate::sqp::SqpError`]) or
/// [`crate::qp::Options`] ([`crate::qp::QpError`]). One name shared by several solvers
/// (`max_iterations`) is one variant; the error it comes in says whose option it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Setting {
    /// `max_iterations` (of every solver's options).
    MaxIterations,
    /// `Options::reduction_tolerance`.
    ReductionTolerance,
    /// `Options::gradient_tolerance`.
    GradientTolerance,
    /// `Options::gap_tolerance`.
    GapTolerance,
    /// `Options::regularization` (the DDP's schedule, or the QP's constant).
    Regularization,
    /// `Options::line_search`.
    LineSearch,
    /// `Options::time_limit`.
    TimeLimit,
    /// `AlOptions::loose_reduction_tolerance` / `loose_gradient_tolerance`.
    LooseTolerances,
    /// `AlOptions::constraint_tolerance`.
    ConstraintTolerance,
    /// `AlOptions::initial_penalty`.
    InitialPenalty,
    /// `AlOptions::penalty_factor`.
    PenaltyFactor,
    /// `AlOptions::max_penalty`.
    MaxPenalty,
    /// `AlOptions::violation_decrease`.
    ViolationDecrease,
    /// `AlOptions::max_outer_iterations`.
    MaxOuterIterations,
    /// `sqp::Options::tol_stationarity`.
    TolStationarity,
    /// `sqp::Options::tol_primal`, `qp::Options::tol_primal`.
    TolPrimal,
    /// `sqp::Options::tol_complementarity`.
    TolComplementarity,
    /// `qp::Options::tol_dual`.
    TolDual,
    /// `qp::Options::tol_gap`.
    TolGap,
    /// `sqp::Options::armijo`.
    Armijo,
    /// `sqp::Options::shrink`.
    Shrink,
    /// `sqp::Options::min_step`.
    MinStep,
    /// `sqp::Options::penalty_margin`.
    PenaltyMargin,
    /// `sqp::Options::shift_initial` / `shift_factor` / `shift_max` (checked together).
    Shift,
    /// `sqp::Options::relaxation` / `min_relaxation`.
    Relaxation,
    /// `sqp::Options::proximal_cut` / `proximal_min` / `proximal_max` / `proximal_factor`.
    Proximal,
    /// `qp::Options::fraction_to_boundary`.
    FractionToBoundary,
    /// `qp::Options::tol_infeasible`.
    TolInfeasible,
    /// `qp::Options::warm_floor`.
    WarmFloor,
    /// `qp::Options::stall_iterations`.
    StallIterations,
}

impl core::fmt::Display for Setting {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Setting::MaxIterations => "max_iterations",
            Setting::ReductionTolerance => "reduction_tolerance",
            Setting::GradientTolerance => "gradient_tolerance",
            Setting::GapTolerance => "gap_tolerance",
            Setting::Regularization => "regularization",
            Setting::LineSearch => "line_search",
            Setting::TimeLimit => "time_limit",
            Setting::LooseTolerances => "loose_reduction_tolerance / loose_gradient_tolerance",
            Setting::ConstraintTolerance => "constraint_tolerance",
            Setting::InitialPenalty => "initial_penalty",
            Setting::PenaltyFactor => "penalty_factor",
            Setting::MaxPenalty => "max_penalty",
            Setting::ViolationDecrease => "violation_decrease",
            Setting::MaxOuterIterations => "max_outer_iterations",
            Setting::TolStationarity => "tol_stationarity",
            Setting::TolPrimal => "tol_primal",
            Setting::TolComplementarity => "tol_complementarity",
            Setting::TolDual => "tol_dual",
            Setting::TolGap => "tol_gap",
            Setting::Armijo => "armijo",
            Setting::Shrink => "shrink",
            Setting::MinStep => "min_step",
            Setting::PenaltyMargin => "penalty_margin",
            Setting::Shift => "shift_initial / shift_factor / shift_max",
            Setting::Relaxation => "relaxation / min_relaxation",
            Setting::Proximal => "proximal_cut / proximal_min / proximal_max / proximal_factor",
            Setting::FractionToBoundary => "fraction_to_boundary",
            Setting::TolInfeasible => "tol_infeasible",
            Setting::WarmFloor => "warm_floor",
            Setting::StallIterations => "stall_iterations",
        })
    }
}

/// The first of `(holds, option, requirement)` checks that fails, as the error `invalid`
/// makes of its option and requirement (each solver's `InvalidOption`): the options'
/// validation of every solver, each family naming its options by its own enum `S`.
pub(crate) fn first_invalid<S, E, const N: usize>(
    checks: [(bool, S, &'static str); N],
    invalid: impl FnOnce(S, &'static str) -> E,
) -> Result<(), E> {
    match checks.into_iter().find(|(holds, ..)| !holds) {
        Some((_, option, requirement)) => Err(invalid(option, requirement)),
        None => Ok(()),
    }
}

/// [`DdpError::InvalidOption`], for [`first_invalid`].
pub(super) fn invalid_option(option: Setting, requirement: &'static str) -> DdpError {
    DdpError::InvalidOption {
        option,
        requirement,
    }
}
