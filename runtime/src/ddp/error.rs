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
        /// Which warm start (`"controls"` or `"states"`).
        what: &'static str,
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
        /// Which input (`"x0"`, `"controls"`, `"states"`, `"bounds"`).
        what: &'static str,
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
    /// An option is out of its range (the message names it and the range).
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
}
