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
    /// An option is out of its range.
    #[error("invalid option `{option}`: {requirement}")]
    InvalidOption {
        /// Which option.
        option: Setting,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

/// An input of a solve ([`DdpError::LengthMismatch`], [`DdpError::NonFinite`]).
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
    Bounds,
}

impl core::fmt::Display for Argument {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Argument::InitialState => "x0",
            Argument::Controls => "controls",
            Argument::States => "states",
            Argument::Bounds => "bounds",
        })
    }
}

/// An option of [`super::Options`] or [`super::AlOptions`], by its field's name
/// ([`DdpError::InvalidOption`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Setting {
    /// `Options::max_iterations`.
    MaxIterations,
    /// `Options::reduction_tolerance`.
    ReductionTolerance,
    /// `Options::gradient_tolerance`.
    GradientTolerance,
    /// `Options::gap_tolerance`.
    GapTolerance,
    /// `Options::regularization`.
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
        })
    }
}

/// The first of `(holds, option, requirement)` checks that fails, as
/// [`DdpError::InvalidOption`]: the options' validation of [`super::Options`] and
/// [`super::AlOptions`].
pub(super) fn first_invalid<const N: usize>(
    checks: [(bool, Setting, &'static str); N],
) -> Result<(), DdpError> {
    match checks.into_iter().find(|(holds, ..)| !holds) {
        Some((_, option, requirement)) => Err(DdpError::InvalidOption {
            option,
            requirement,
        }),
        None => Ok(()),
    }
}
