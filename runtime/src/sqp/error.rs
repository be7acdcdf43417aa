//! The typed errors of the SQP solver: malformed input, found before any iteration.

use crate::ddp::{Argument, Quantity, Setting};
use crate::qp::QpError;

/// Why [`super::Sqp::solve`] refused a problem. How a well-formed problem ended (converged,
/// iteration limit, a QP that failed, a model that returned NaN) is a [`super::Status`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SqpError {
    /// The workspace has horizon 0: there is no control to optimise.
    #[error("the horizon is 0: there is no control to optimise")]
    EmptyHorizon,
    /// A warm start does not have the length the horizon needs.
    #[error("{what} has {got} entries, the horizon needs {expected}")]
    LengthMismatch {
        /// [`Argument::States`] or [`Argument::Controls`].
        what: Argument,
        /// The length needed.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A constraint has more rows than the workspace's QP holds per knot.
    #[error("the {what} has {rows} rows, the workspace's QP holds {capacity} per knot")]
    TooManyRows {
        /// [`Quantity::StageConstraint`] or [`Quantity::TerminalConstraint`].
        what: Quantity,
        /// Its rows.
        rows: usize,
        /// The workspace's `NC`.
        capacity: usize,
    },
    /// `x0`, a warm start or a bound is NaN (or `x0` / the guess infinite).
    #[error("non-finite input: {what} at knot {knot}, entry {index}")]
    NonFinite {
        /// [`Argument::InitialState`], [`Argument::States`], [`Argument::Controls`],
        /// [`Argument::StateBounds`] or [`Argument::ControlBounds`].
        what: Argument,
        /// The knot (0 for `x0` and the bounds).
        knot: usize,
        /// The component.
        index: usize,
    },
    /// A bound pair with `lower > upper` (or a lower bound of `+inf`, an upper of `-inf`).
    #[error("{what}, component {index}: lower {lower} > upper {upper}")]
    InvertedBounds {
        /// [`Argument::StateBounds`] or [`Argument::ControlBounds`].
        what: Argument,
        /// The component.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// An option out of its range.
    #[error("invalid option `{option}`: {requirement}")]
    InvalidOption {
        /// Which option of [`super::Options`].
        option: Setting,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The QP's options were refused.
    #[error("QP: {0}")]
    Qp(#[from] QpError),
}
