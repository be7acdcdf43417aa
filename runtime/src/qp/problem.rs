//! The OCP-structured QP as data: one [`Knot`] per time step `t = 0 .. T` (the last, `T`,
//! holds the terminal cost and constraints) and the initial state, stored in a
//! [`Storage`]'s buffer so that a caller (an SQP, an MPC loop) writes each knot in place and
//! the solver reads it there.

use nalgebra::{SMatrix, SVector};

use super::QpError;
use super::error::Field;
#[cfg(feature = "std")]
use crate::ddp::Heap;
use crate::ddp::{Fixed, Storage};

/// One knot `t` of the QP: the stage cost, the dynamics from `t` to `t + 1`, and the
/// constraints on `(x_t, u_t)`:
///
/// ```text
/// l_t(x, u) = 0.5 x' lxx x + u' lux x + 0.5 u' luu u + lx' x + lu' u
/// x_{t+1}   = a x_t + b u_t + f
/// x_lower <= x_t <= x_upper,   u_lower <= u_t <= u_upper,
/// g_lower <= d x_t + e u_t <= g_upper
/// ```
///
/// A bound of `-inf` / `+inf` leaves its side free (so one-sided rows and unused rows cost
/// nothing); equal bounds make an equality. Every bound is hard unless its row's
/// [`Penalty`] softens it (`x_penalty`, `u_penalty`, `g_penalty`). At the last knot `T` only `lxx`, `lx`, the state
/// bounds and the rows `g_lower <= d x_T <= g_upper` (the terminal constraints) are read.
/// `NC` is the number of general rows per knot: set unused ones to infinite bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot<const NX: usize, const NU: usize, const NC: usize> {
    /// `Q_t`: the state Hessian (symmetric positive semidefinite).
    pub lxx: SMatrix<f64, NX, NX>,
    /// `S_t`: the cross term, control rows by state columns.
    pub lux: SMatrix<f64, NU, NX>,
    /// `R_t`: the control Hessian (symmetric; `[Q S'; S R]` positive semidefinite).
    pub luu: SMatrix<f64, NU, NU>,
    /// `q_t`: the linear state term.
    pub lx: SVector<f64, NX>,
    /// `r_t`: the linear control term.
    pub lu: SVector<f64, NU>,
    /// `A_t`.
    pub a: SMatrix<f64, NX, NX>,
    /// `B_t`.
    pub b: SMatrix<f64, NX, NU>,
    /// `b_t`, the affine term of the dynamics (named `f` as in [`crate::lqr::finite`]).
    pub f: SVector<f64, NX>,
    /// Lower bounds on `x_t` (`-inf`: none).
    pub x_lower: SVector<f64, NX>,
    /// Upper bounds on `x_t` (`+inf`: none).
    pub x_upper: SVector<f64, NX>,
    /// Lower bounds on `u_t`.
    pub u_lower: SVector<f64, NU>,
    /// Upper bounds on `u_t`.
    pub u_upper: SVector<f64, NU>,
    /// `D_t`: the state columns of the general rows.
    pub d: SMatrix<f64, NC, NX>,
    /// `E_t`: the control columns of the general rows (not read at the last knot).
    pub e: SMatrix<f64, NC, NU>,
    /// Lower bounds of the general rows.
    pub g_lower: SVector<f64, NC>,
    /// Upper bounds of the general rows.
    pub g_upper: SVector<f64, NC>,
    /// The penalties softening the state bounds ([`Penalty::hard`]: none).
    pub x_penalty: Penalty<NX>,
    /// The penalties softening the control bounds.
    pub u_penalty: Penalty<NU>,
    /// The penalties softening the general rows' bounds.
    pub g_penalty: Penalty<NC>,
}

/// Soft bounds: row `i`'s bounds may be violated by `sigma >= 0` per side at the cost
/// `l1[i] sigma + 0.5 l2[i] sigma^2` (HPIPM's and acados's soft constraints). The linear
/// term makes the penalty exact: where the hard problem is feasible and `l1` exceeds the
/// size of its multipliers, the soft problem has the hard one's solution; where the hard
/// problem is infeasible, the soft one still has a solution, violating its bounds as little
/// as the weights trade against the cost (an MPC whose state limit a push has broken). An
/// infinite `l1` keeps the row hard. The interior-point method eliminates each `sigma` in
/// closed form, so a soft row costs what a hard one does in the Riccati recursion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penalty<const N: usize> {
    /// The weight of the violation (`+inf`: hard). Positive, or zero with a positive `l2`.
    pub l1: SVector<f64, N>,
    /// The weight of its square (nonnegative, finite).
    pub l2: SVector<f64, N>,
}

impl<const N: usize> Penalty<N> {
    /// Every row hard.
    pub fn hard() -> Self {
        Self {
            l1: SVector::repeat(f64::INFINITY),
            l2: SVector::zeros(),
        }
    }

    /// Every row soft, with the exact (l1) weights `l1` and no quadratic term.
    pub fn exact(l1: SVector<f64, N>) -> Self {
        Self {
            l1,
            l2: SVector::zeros(),
        }
    }

    /// Whether row `i` is soft.
    pub fn is_soft(&self, i: usize) -> bool {
        self.l1[i].is_finite()
    }

    /// The penalty of violating row `i`'s bounds by `sigma >= 0`.
    pub fn cost(&self, i: usize, sigma: f64) -> f64 {
        self.l1[i] * sigma + 0.5 * self.l2[i] * sigma * sigma
    }
}

impl<const N: usize> Default for Penalty<N> {
    /// Hard.
    fn default() -> Self {
        Self::hard()
    }
}

impl<const NX: usize, const NU: usize, const NC: usize> Default for Knot<NX, NU, NC> {
    /// Zero cost, zero dynamics, no constraints (every bound infinite).
    fn default() -> Self {
        Self {
            lxx: SMatrix::zeros(),
            lux: SMatrix::zeros(),
            luu: SMatrix::zeros(),
            lx: SVector::zeros(),
            lu: SVector::zeros(),
            a: SMatrix::zeros(),
            b: SMatrix::zeros(),
            f: SVector::zeros(),
            x_lower: SVector::repeat(f64::NEG_INFINITY),
            x_upper: SVector::repeat(f64::INFINITY),
            u_lower: SVector::repeat(f64::NEG_INFINITY),
            u_upper: SVector::repeat(f64::INFINITY),
            d: SMatrix::zeros(),
            e: SMatrix::zeros(),
            g_lower: SVector::repeat(f64::NEG_INFINITY),
            g_upper: SVector::repeat(f64::INFINITY),
            x_penalty: Penalty::hard(),
            u_penalty: Penalty::hard(),
            g_penalty: Penalty::hard(),
        }
    }
}

impl<const NX: usize, const NU: usize, const NC: usize> Knot<NX, NU, NC> {
    /// The stage cost `l_t(x, u)` (the terminal cost `0.5 x'lxx x + lx'x` when `u = 0`).
    pub fn cost(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64 {
        0.5 * x.dot(&(self.lxx * x))
            + u.dot(&(self.lux * x))
            + 0.5 * u.dot(&(self.luu * u))
            + self.lx.dot(x)
            + self.lu.dot(u)
    }

    /// The dynamics `a x + b u + f`.
    pub fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        self.a * x + self.b * u + self.f
    }
}

/// The initial state: fixed (`x_0 = x0`, the usual OCP; the state bounds at knot 0 must then
/// hold at `x0`) or free (a variable like the others, under knot 0's bounds and cost).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitialState<const NX: usize> {
    /// `x_0 = x0`.
    Fixed(SVector<f64, NX>),
    /// `x_0` is optimised.
    Free,
}

/// The whole QP: `T + 1` knots and the initial state (seed 001's "optimise over actions and
/// states, with constraints", linearised). Allocated once ([`OcpQp::new`] on the heap,
/// [`OcpQp::fixed`] inline); its knots are written in place through [`OcpQp::knot_mut`].
#[derive(Debug, Clone)]
pub struct OcpQp<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    knots: S::Buf<Knot<NX, NU, NC>>,
    /// The initial state.
    pub x0: InitialState<NX>,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize, const NC: usize> OcpQp<NX, NU, NC, Heap> {
    /// A QP over `horizon` controls (`horizon + 1` knots) on the heap, every knot
    /// [`Knot::default`], `x_0` fixed at zero.
    pub fn new(horizon: usize) -> Self {
        Self::with_horizon(horizon)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, const KNOTS: usize>
    OcpQp<NX, NU, NC, Fixed<KNOTS>>
{
    /// A QP inline for `KNOTS` knots (horizon `KNOTS - 1`), no allocation.
    pub fn fixed() -> Self {
        Self::with_horizon(KNOTS.saturating_sub(1))
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, S: Storage> OcpQp<NX, NU, NC, S> {
    pub(crate) fn with_horizon(horizon: usize) -> Self {
        Self {
            knots: S::buffer(horizon + 1, Knot::default()),
            x0: InitialState::Fixed(SVector::zeros()),
        }
    }

    /// The horizon `T` (the number of controls).
    pub fn horizon(&self) -> usize {
        self.knots.len().saturating_sub(1)
    }

    /// Knot `t` (`0 ..= T`).
    pub fn knot(&self, t: usize) -> &Knot<NX, NU, NC> {
        &self.knots[t]
    }

    /// Knot `t`, to write in place (an SQP copies its Jacobians and Hessians straight here).
    pub fn knot_mut(&mut self, t: usize) -> &mut Knot<NX, NU, NC> {
        &mut self.knots[t]
    }

    /// All knots, `0 ..= T`.
    pub fn knots(&self) -> &[Knot<NX, NU, NC>] {
        &self.knots
    }

    /// All knots, to write in place.
    pub fn knots_mut(&mut self) -> &mut [Knot<NX, NU, NC>] {
        &mut self.knots
    }

    /// The objective at a trajectory (`xs`: `T + 1` states, `us`: `T` controls).
    pub fn cost(&self, xs: &[SVector<f64, NX>], us: &[SVector<f64, NU>]) -> f64 {
        let t_end = self.horizon();
        let mut total = self.knots[t_end].cost(&xs[t_end], &SVector::zeros());
        for t in 0..t_end {
            total += self.knots[t].cost(&xs[t], &us[t]);
        }
        total
    }

    /// Checks the data (finite entries, bounds not NaN and ordered, a fixed `x0` finite and
    /// inside its hard bounds, penalties in range) and returns the scales of the termination tests.
    pub(crate) fn validate(&self) -> Result<Scales, QpError> {
        let t_end = self.horizon();
        let mut scales = Scales {
            primal: 1.0,
            dual: 1.0,
        };
        for (t, k) in self.knots.iter().enumerate() {
            let dynamic = t < t_end;
            finite(Field::Lxx, t, k.lxx.as_slice())?;
            finite(Field::Lx, t, k.lx.as_slice())?;
            finite(Field::D, t, k.d.as_slice())?;
            if dynamic {
                finite(Field::Lux, t, k.lux.as_slice())?;
                finite(Field::Luu, t, k.luu.as_slice())?;
                finite(Field::Lu, t, k.lu.as_slice())?;
                finite(Field::A, t, k.a.as_slice())?;
                finite(Field::B, t, k.b.as_slice())?;
                finite(Field::F, t, k.f.as_slice())?;
                finite(Field::E, t, k.e.as_slice())?;
                scales.dual = scales.dual.max(k.lu.amax());
                scales.primal = scales.primal.max(k.f.amax());
                bounds(
                    Field::ControlBounds,
                    t,
                    k.u_lower.as_slice(),
                    k.u_upper.as_slice(),
                    &mut scales,
                )?;
                check_penalty(Field::ControlBounds, t, &k.u_penalty)?;
            }
            check_penalty(Field::StateBounds, t, &k.x_penalty)?;
            check_penalty(Field::RowBounds, t, &k.g_penalty)?;
            scales.dual = scales.dual.max(k.lx.amax());
            bounds(
                Field::StateBounds,
                t,
                k.x_lower.as_slice(),
                k.x_upper.as_slice(),
                &mut scales,
            )?;
            bounds(
                Field::RowBounds,
                t,
                k.g_lower.as_slice(),
                k.g_upper.as_slice(),
                &mut scales,
            )?;
        }
        if let InitialState::Fixed(x0) = &self.x0 {
            finite(Field::InitialState, 0, x0.as_slice())?;
            scales.primal = scales.primal.max(x0.amax());
            let k = &self.knots[0];
            for i in 0..NX {
                let inside = k.x_lower[i] <= x0[i] && x0[i] <= k.x_upper[i];
                if !(inside || k.x_penalty.is_soft(i)) {
                    return Err(QpError::InitialStateOutsideBounds {
                        index: i,
                        value: x0[i],
                        lower: k.x_lower[i],
                        upper: k.x_upper[i],
                    });
                }
            }
        }
        Ok(scales)
    }
}

/// The scales the termination tests multiply their tolerances by.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scales {
    /// `max(1, largest |f|, |x0|, finite |bound|)`.
    pub primal: f64,
    /// `max(1, largest |lx|, |lu|)`.
    pub dual: f64,
}

fn finite(what: Field, knot: usize, v: &[f64]) -> Result<(), QpError> {
    match v.iter().position(|e| !e.is_finite()) {
        Some(index) => Err(QpError::NonFinite { what, knot, index }),
        None => Ok(()),
    }
}

fn bounds(
    what: Field,
    knot: usize,
    lower: &[f64],
    upper: &[f64],
    scales: &mut Scales,
) -> Result<(), QpError> {
    for (index, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
        if lo.is_nan() || hi.is_nan() {
            return Err(QpError::NonFinite { what, knot, index });
        }
        if lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(QpError::InconsistentBounds {
                what,
                knot,
                index,
                lower: lo,
                upper: hi,
            });
        }
        for b in [lo, hi] {
            if b.is_finite() {
                scales.primal = scales.primal.max(b.abs());
            }
        }
    }
    Ok(())
}

/// The penalties of one block are in range: `l1` positive or infinite (or zero with a
/// positive `l2`), `l2` finite and nonnegative.
pub(crate) fn check_penalty<const N: usize>(
    what: Field,
    knot: usize,
    p: &Penalty<N>,
) -> Result<(), QpError> {
    for index in 0..N {
        let (l1, l2) = (p.l1[index], p.l2[index]);
        if !(l1 >= 0.0 && l2 >= 0.0 && l2.is_finite() && (l1 > 0.0 || l2 > 0.0)) {
            return Err(QpError::InvalidPenalty {
                what,
                knot,
                index,
                l1,
                l2,
            });
        }
    }
    Ok(())
}
