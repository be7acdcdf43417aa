//! The typed errors of the QP solver: malformed input, found before any iteration.

use crate::ddp::{Argument, Setting};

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
        /// Which warm start ([`Argument::States`], [`Argument::Controls`]).
        what: Argument,
        /// The length needed.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A cost, dynamics or constraint entry is NaN or infinite, or a bound is NaN (bounds
    /// may be infinite).
    #[error("non-finite data: {what} at knot {knot}, entry {index}")]
    NonFinite {
        /// Which datum ([`Field::A`], [`Field::StateBounds`], [`Field::InitialState`], ...).
        what: Field,
        /// The knot.
        knot: usize,
        /// The entry, column-major.
        index: usize,
    },
    /// A bound pair with `lower > upper`, or a lower bound of `+inf` / an upper of `-inf`.
    #[error("inconsistent {what} at knot {knot}, row {index}: lower {lower} > upper {upper}")]
    InconsistentBounds {
        /// Which bounds ([`Field::StateBounds`], [`Field::ControlBounds`],
        /// [`Field::RowBounds`]).
        what: Field,
        /// The knot.
        knot: usize,
        /// The row.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A soft bound's [`super::Penalty`] out of range: `l1` negative or NaN, `l2` negative or
    /// not finite, or both zero (a violation that costs nothing leaves the row meaningless).
    #[error(
        "invalid penalty on the {what} at knot {knot}, row {index}: l1 {l1}, l2 {l2} (l1 > 0 or infinite, or 0 with l2 > 0; l2 >= 0 finite)"
    )]
    InvalidPenalty {
        /// Which bounds it softens ([`Field::StateBounds`], [`Field::ControlBounds`],
        /// [`Field::RowBounds`]).
        what: Field,
        /// The knot.
        knot: usize,
        /// The row.
        index: usize,
        /// Its `l1`.
        l1: f64,
        /// Its `l2`.
        l2: f64,
    },
    /// A fixed initial state outside knot 0's hard state bounds (no choice of controls helps).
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
    /// An option out of its range.
    #[error("invalid option `{option}`: {requirement}")]
    InvalidOption {
        /// Which option of [`super::Options`].
        option: Setting,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

/// A datum of an [`super::OcpQp`], by the name of its [`super::Knot`] field
/// ([`QpError::NonFinite`], [`QpError::InconsistentBounds`]); its `Display` is that name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Field {
    /// `lxx`, the cost's state Hessian.
    Lxx,
    /// `lux`, its cross term.
    Lux,
    /// `luu`, its control Hessian.
    Luu,
    /// `lx`, the cost's state gradient.
    Lx,
    /// `lu`, its control gradient.
    Lu,
    /// `a`, the dynamics' state matrix.
    A,
    /// `b`, its control matrix.
    B,
    /// `f`, its offset.
    F,
    /// `d`, the constraint rows' state matrix.
    D,
    /// `e`, their control matrix.
    E,
    /// `x_lower` / `x_upper`.
    StateBounds,
    /// `u_lower` / `u_upper`.
    ControlBounds,
    /// `g_lower` / `g_upper`, the constraint rows' bounds.
    RowBounds,
    /// The fixed initial state ([`super::InitialState::Fixed`]).
    InitialState,
}

impl core::fmt::Display for Field {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Field::Lxx => "lxx",
            Field::Lux => "lux",
            Field::Luu => "luu",
            Field::Lx => "lx",
            Field::Lu => "lu",
            Field::A => "a",
            Field::B => "b",
            Field::F => "f",
            Field::D => "d",
            Field::E => "e",
            Field::StateBounds => "x bounds",
            Field::ControlBounds => "u bounds",
            Field::RowBounds => "g bounds",
            Field::InitialState => "x0",
        })
    }
}
