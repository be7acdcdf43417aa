//! The typed errors of the QP solver: malformed input, found before any iteration.

/// Why [`super::Qp::solve`] refused a problem. What happens to a well-formed problem
/// (solved, infeasible, iteration limit) is a [`super::Status`] instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum QpError {
    /// The problem has horizon 0: there is no control to optimise.
    #[error("the horizon is 0: there is no control to optimise")]
    EmptyHorizon,
    /// The problem's horizon is not the workspace's.
    #[error("the problem has horizon {got}, the workspace was built for {expected}")]
    HorizonMismatch {
        /// The workspace's horizon.
        expected: usize,
        /// The problem's.
        got: usize,
    },
    /// A warm start does not have the length the horizon needs.
    #[error("{what} has {got} entries, the horizon needs {expected}")]
    LengthMismatch {
        /// Which warm start (`"states"`, `"controls"`).
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A cost, dynamics or constraint entry is NaN or infinite, or a bound is NaN (bounds
    /// may be infinite).
    #[error("non-finite data: {what} at knot {knot}, entry {index}")]
    NonFinite {
        /// Which field (`"lxx"`, `"a"`, `"x_lower"`, `"x0"`, ...).
        what: &'static str,
        /// The knot.
        knot: usize,
        /// The entry, column-major.
        index: usize,
    },
    /// A bound pair with `lower > upper`, or a lower bound of `+inf` / an upper of `-inf`.
    #[error(
        "inconsistent bounds: {what} at knot {knot}, row {index}: lower {lower} > upper {upper}"
    )]
    InconsistentBounds {
        /// Which bounds (`"x"`, `"u"`, `"g"`).
        what: &'static str,
        /// The knot.
        knot: usize,
        /// The row.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A fixed initial state outside knot 0's state bounds (no choice of controls helps).
    #[error("the fixed x0 has entry {index} = {value}, outside its bounds [{lower}, {upper}]")]
    InitialStateOutsideBounds {
        /// The state component.
        index: usize,
        /// Its value in `x0`.
        value: f64,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// An option out of its range (the message names it and the range).
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
}
