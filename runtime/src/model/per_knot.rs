//! Per-knot costs and constraints: a reference trajectory as one cost (or constraint) per
//! knot, borrowed, with the window a receding horizon slides along it.
//!
//! The macro's costs read their run-time inputs (a `#[cost_inputs]` struct: a target,
//! weights, held by the cost type as its `inputs`), the same at every knot. A reference
//! trajectory is then a slice of such costs (`Running::new(inputs)`), one per knot, and one of
//! the terminal cost; [`PerKnot`] makes a slice one cost whose knot `t` reads entry
//! `start + t`, and whose terminal cost reads the entry after the last stage. Under MPC, step
//! `k` of the closed loop solves over [`PerKnot::window`] at `start = k`: the reference moves
//! with the horizon without copying it. Nothing is allocated, so it works without `std`.
//!
//! ```
//! use costate::model::{PerKnot, PerKnotError, QuadraticCost, StageCost, TerminalCost};
//! use nalgebra::{SMatrix, SVector, vector};
//!
//! // a cost per knot: tracking a ramp x_ref(t) = 0.1 t
//! let costs: Vec<QuadraticCost<1, 1>> = (0..12)
//!     .map(|t| {
//!         let q = SMatrix::<f64, 1, 1>::new(1.0);
//!         QuadraticCost::new(q, SMatrix::zeros()).tracking(vector![0.1 * t as f64], vector![0.0])
//!     })
//!     .collect();
//! // step 2 of a closed loop with horizon 8: knots 2..=9 and the terminal entry 10
//! let window = PerKnot::window(&costs, 2, 8)?;
//! let at_ref = vector![0.1 * 5.0];
//! assert_eq!(StageCost::value(&window, 3, &at_ref, &vector![0.0]), 0.0);
//! assert_eq!(window.terminal_entry(), &costs[10]);
//! // a window past the end of the reference is an error, not a clamped reference
//! assert_eq!(
//!     PerKnot::window(&costs, 4, 8).unwrap_err(),
//!     PerKnotError::TooShort { entries: 12, needed: 13 }
//! );
//! # Ok::<(), PerKnotError>(())
//! ```

use nalgebra::{SMatrix, SVector};

use super::constraint::{ConstraintKind, StageConstraint, TerminalConstraint};
use super::cost::{StageCost, StageDerivatives, TerminalCost, TerminalDerivatives};

/// Why a [`PerKnot`] window could not be made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PerKnotError {
    /// The horizon is zero: there is no knot to read.
    #[error("a per-knot window needs a horizon of at least one knot")]
    EmptyHorizon,
    /// The slice has `entries` entries; the window needs `needed` (`start + horizon + 1`: a
    /// stage entry per knot and the terminal one).
    #[error(
        "the per-knot data has {entries} entries; the window needs {needed} (one per stage knot and the terminal one)"
    )]
    TooShort {
        /// The slice's length.
        entries: usize,
        /// `start + horizon + 1`.
        needed: usize,
    },
}

/// One cost (or constraint) per knot: stage knot `t` of a horizon `T` reads `entries[start +
/// t]`, the terminal cost `entries[start + T]`. Made by [`PerKnot::window`], which checks that
/// those entries exist. A solver asking for a knot `t >= T` (a horizon longer than the one
/// the window was made for) is given the terminal entry, the last there is; make the window
/// for the solver's horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerKnot<'a, C> {
    /// `entries[start ..= start + horizon]`, never empty.
    knots: &'a [C],
}

impl<'a, C> PerKnot<'a, C> {
    /// The window of `horizon` stage knots and the terminal one starting at `entries[start]`:
    /// step `start` of a closed loop over a reference of one entry per knot. A typed error
    /// when `entries` is shorter than `start + horizon + 1` or the horizon is zero.
    pub fn window(entries: &'a [C], start: usize, horizon: usize) -> Result<Self, PerKnotError> {
        if horizon == 0 {
            return Err(PerKnotError::EmptyHorizon);
        }
        let needed = start.saturating_add(horizon).saturating_add(1);
        match entries.get(start..needed) {
            Some(knots) => Ok(Self { knots }),
            None => Err(PerKnotError::TooShort {
                entries: entries.len(),
                needed,
            }),
        }
    }

    /// The whole of `entries` over a horizon of `entries.len() - 1` knots (the last entry
    /// the terminal one).
    pub fn new(entries: &'a [C]) -> Result<Self, PerKnotError> {
        Self::window(entries, 0, entries.len().saturating_sub(1))
    }

    /// The number of stage knots `T`.
    pub fn horizon(&self) -> usize {
        self.knots.len() - 1
    }

    /// The entry stage knot `t` reads (the terminal one for `t >= T`).
    pub fn entry(&self, t: usize) -> &'a C {
        let last = self.knots.len() - 1;
        &self.knots[t.min(last)]
    }

    /// The entry the terminal cost reads.
    pub fn terminal_entry(&self) -> &'a C {
        self.entry(self.horizon())
    }
}

impl<const NX: usize, const NU: usize, C: StageCost<NX, NU>> StageCost<NX, NU> for PerKnot<'_, C> {
    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64 {
        self.entry(t).value(t, x, u)
    }

    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        self.entry(t).derivatives(t, x, u, d)
    }

    // `constant_hessians` stays `false`: the entries may weigh the knots differently.

    fn gradient(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        self.entry(t).gradient(t, x, u, d)
    }
}

impl<const NX: usize, C: TerminalCost<NX>> TerminalCost<NX> for PerKnot<'_, C> {
    fn value(&self, x: &SVector<f64, NX>) -> f64 {
        self.terminal_entry().value(x)
    }

    fn derivatives(&self, x: &SVector<f64, NX>, d: &mut TerminalDerivatives<NX>) -> f64 {
        self.terminal_entry().derivatives(x, d)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, C: StageConstraint<NX, NU, NC>>
    StageConstraint<NX, NU, NC> for PerKnot<'_, C>
{
    /// The kinds of the first entry (a constraint's kinds are those of its declaration, the
    /// same for every entry of one type).
    fn kinds(&self) -> [ConstraintKind; NC] {
        self.entry(0).kinds()
    }

    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NC> {
        self.entry(t).value(t, x, u)
    }

    fn jacobians(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        cx: &mut SMatrix<f64, NC, NX>,
        cu: &mut SMatrix<f64, NC, NU>,
    ) -> SVector<f64, NC> {
        self.entry(t).jacobians(t, x, u, cx, cu)
    }
}

impl<const NX: usize, const NC: usize, C: TerminalConstraint<NX, NC>> TerminalConstraint<NX, NC>
    for PerKnot<'_, C>
{
    fn kinds(&self) -> [ConstraintKind; NC] {
        self.terminal_entry().kinds()
    }

    fn value(&self, x: &SVector<f64, NX>) -> SVector<f64, NC> {
        self.terminal_entry().value(x)
    }

    fn jacobian(&self, x: &SVector<f64, NX>, cx: &mut SMatrix<f64, NC, NX>) -> SVector<f64, NC> {
        self.terminal_entry().jacobian(x, cx)
    }
}
