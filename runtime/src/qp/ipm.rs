//! The primal-dual interior-point method (Mehrotra's predictor-corrector) on an [`OcpQp`],
//! with the workspace [`Qp`] that holds the iterate, the residuals and the Riccati factor.
//!
//! Every bounded side of a row `v = C z` (a state, a control or a general row `D x + E u`)
//! gets a slack and a multiplier, `v - lower = s_lower >= 0`, `upper - v = s_upper >= 0`,
//! `lambda >= 0`; unbounded sides are skipped. A soft side (a finite
//! [`crate::qp::Penalty`]) also gets its violation `sigma >= 0` and that bound's multiplier,
//! eliminated side by side before the Riccati recursion (`Block`'s documentation). One iteration: the residuals
//!
//! ```text
//! r_x = Q x + S' u + q + A' pi_{t+1} - pi_t + C_x' (lambda_upper - lambda_lower)   (r_u alike)
//! r_dyn = A x + B u + f - x_{t+1}
//! r_lower = v - lower - s_lower,   r_upper = upper - v - s_upper,   mu = s'lambda / m
//! ```
//!
//! then one factorisation of the Newton matrix ([`super::riccati`]) and two solves with it:
//! the predictor (complementarity target 0) gives the affine step and `sigma = (mu_aff /
//! mu)^3`; the corrector aims at `s lambda = sigma mu - ds_aff dlambda_aff`. One step length
//! for primal and dual variables (a QP's dual residual depends on both), a fraction `tau` of
//! the way to the boundary. The start need not be feasible (slacks are positive, the
//! residuals are driven to zero with the complementarity).
//!
//! Each iteration also tests the two infeasibility certificates of [`Status`]: on an
//! infeasible problem the multipliers grow without bound, and `y / |y|` tends to a Farkas
//! certificate; on an unbounded one the Newton step grows, and `dz / |dz|` tends to a ray.

use nalgebra::{SMatrix, SVector};

#[cfg(feature = "std")]
use crate::ddp::Heap;
use crate::ddp::{Fixed, IterationRecord, Storage};

use super::QpError;
use super::problem::{InitialState, Knot, OcpQp, Penalty};
use super::report::{IterationLog, Options, Report, Start, Status};
use super::riccati::{Riccati, Weights};

/// One number per side of `N` rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sides<const N: usize> {
    /// The lower side's.
    pub lower: SVector<f64, N>,
    /// The upper side's.
    pub upper: SVector<f64, N>,
}

impl<const N: usize> Sides<N> {
    fn filled(v: f64) -> Self {
        Self {
            lower: SVector::repeat(v),
            upper: SVector::repeat(v),
        }
    }
}

/// One number per side of every row of a knot: its states, its controls, its general rows.
/// Unbounded sides hold slack 1 and multiplier 0 and are never read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rows<const NX: usize, const NU: usize, const NC: usize> {
    /// The state rows.
    pub x: Sides<NX>,
    /// The control rows.
    pub u: Sides<NU>,
    /// The general rows.
    pub g: Sides<NC>,
}

impl<const NX: usize, const NU: usize, const NC: usize> Rows<NX, NU, NC> {
    fn filled(v: f64) -> Self {
        Self {
            x: Sides::filled(v),
            u: Sides::filled(v),
            g: Sides::filled(v),
        }
    }
}

/// The workspace of the interior-point solver for horizon `T`: the iterate (states,
/// controls, costates, slacks, multipliers; what a warm start reuses and a solve leaves as
/// its solution), the residuals, the Riccati factor and the log, allocated once ([`Qp::new`]
/// on the heap, [`Qp::fixed`] inline for `no_std`).
#[derive(Debug, Clone)]
pub struct Qp<
    const NX: usize,
    const NU: usize,
    const NC: usize,
    #[cfg(feature = "std")] S: Storage = Heap,
    #[cfg(not(feature = "std"))] S: Storage,
> {
    xs: S::Buf<SVector<f64, NX>>,
    us: S::Buf<SVector<f64, NU>>,
    /// `pi[t]`: the multiplier of the dynamics into knot `t` (`pi[0] = 0`).
    pis: S::Buf<SVector<f64, NX>>,
    slack: S::Buf<Rows<NX, NU, NC>>,
    lambda: S::Buf<Rows<NX, NU, NC>>,
    /// The primal residuals of the rows.
    r_rows: S::Buf<Rows<NX, NU, NC>>,
    /// The soft rows' violations `sigma` and the multipliers `nu` of `sigma >= 0` (zero on
    /// hard sides), and the residuals of their stationarity.
    sigma: S::Buf<Rows<NX, NU, NC>>,
    nu: S::Buf<Rows<NX, NU, NC>>,
    r_sigma: S::Buf<Rows<NX, NU, NC>>,
    /// The step of the slacks, multipliers and soft violations (the predictor's until the
    /// corrector's).
    ds: S::Buf<Rows<NX, NU, NC>>,
    dlambda: S::Buf<Rows<NX, NU, NC>>,
    dsigma: S::Buf<Rows<NX, NU, NC>>,
    dnu: S::Buf<Rows<NX, NU, NC>>,
    /// The Lagrangian's gradient, then the Newton right-hand side.
    rx: S::Buf<SVector<f64, NX>>,
    ru: S::Buf<SVector<f64, NU>>,
    gx: S::Buf<SVector<f64, NX>>,
    gu: S::Buf<SVector<f64, NU>>,
    r_dyn: S::Buf<SVector<f64, NX>>,
    weights: S::Buf<Weights<NX, NU, NC>>,
    dx: S::Buf<SVector<f64, NX>>,
    du: S::Buf<SVector<f64, NU>>,
    dpi: S::Buf<SVector<f64, NX>>,
    riccati: Riccati<NX, NU, S>,
    log: S::Log<IterationLog>,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize, const NC: usize> Qp<NX, NU, NC, Heap> {
    /// A workspace on the heap for `horizon` controls.
    pub fn new(horizon: usize) -> Self {
        Self::with_horizon(horizon)
    }
}

impl<const NX: usize, const NU: usize, const NC: usize, const KNOTS: usize>
    Qp<NX, NU, NC, Fixed<KNOTS>>
{
    /// A workspace inline for `KNOTS` knots (horizon `KNOTS - 1`), no allocation.
    pub fn fixed() -> Self {
        Self::with_horizon(KNOTS.saturating_sub(1))
    }
}

/// Which right-hand side of the complementarity a pass uses.
#[derive(Clone, Copy)]
enum Target {
    /// `s lambda` (the predictor, aiming at 0).
    Affine,
    /// `s lambda + ds_aff dlambda_aff - sigma mu` (the corrector).
    Corrector(f64),
}

/// The per-row arithmetic of the slacks and multipliers, for one block of `N` rows with
/// bounds `lo`, `hi` (a side is bounded when finite) and their penalties (a row is soft
/// when its `l1` is finite).
///
/// Each bounded side has the distance `d = v - lo` (lower) or `hi - v` (upper) that must stay
/// nonnegative, its slack `s` and multiplier `lambda`: `d + sigma - s = 0`, `s lambda = mu`.
/// A soft side also has its violation `sigma >= 0` (zero and unused on a hard side), priced
/// at `l1 sigma + 0.5 l2 sigma^2`, and the multiplier `nu` of `sigma >= 0`:
/// `l1 + l2 sigma - lambda - nu = 0`, `sigma nu = mu`. The Newton step eliminates
/// `(ds, dsigma, dlambda, dnu)` side by side: with `W = lambda / s` and, on a soft side,
/// `Ws = l2 + nu / sigma`, `dlambda = -G - W_eff dd` where
///
/// ```text
/// hard: W_eff = W,                G = a,                         a = (rc_s + lambda r) / s
/// soft: W_eff = W Ws / (W + Ws),  G = (a Ws - b W) / (W + Ws),  b = r_sigma + rc_sigma / sigma
/// ```
///
/// (`r`, `r_sigma` the residuals, `rc` the complementarity targets), so the Riccati
/// recursion sees a soft row as a hard one with a smaller weight (never more than `Ws`: a
/// violated soft row cannot stiffen the Newton matrix the way an active hard one does).
struct Block<const N: usize> {
    lo: SVector<f64, N>,
    hi: SVector<f64, N>,
    l1: SVector<f64, N>,
    l2: SVector<f64, N>,
}

/// One block's iterate at a knot: slacks, multipliers, soft violations and their
/// multipliers.
struct Iterate<'a, const N: usize> {
    s: &'a Sides<N>,
    l: &'a Sides<N>,
    sigma: &'a Sides<N>,
    nu: &'a Sides<N>,
}

/// One block's residuals at a knot: of the rows, and of the soft violations' stationarity.
struct Residuals<'a, const N: usize> {
    r: &'a Sides<N>,
    r_sigma: &'a Sides<N>,
}

/// One block's iterate or step at a knot, to write (a step: the predictor's until the
/// corrector overwrites it).
struct IterateMut<'a, const N: usize> {
    s: &'a mut Sides<N>,
    l: &'a mut Sides<N>,
    sigma: &'a mut Sides<N>,
    nu: &'a mut Sides<N>,
}

impl<const N: usize> IterateMut<'_, N> {
    /// The same, to read.
    fn view(&self) -> Iterate<'_, N> {
        Iterate {
            s: self.s,
            l: self.l,
            sigma: self.sigma,
            nu: self.nu,
        }
    }
}

/// A knot's four per-side quantities (slacks, multipliers, soft violations, their
/// multipliers; or their steps), by block.
fn split<'a, const NX: usize, const NU: usize, const NC: usize>(
    s: &'a Rows<NX, NU, NC>,
    l: &'a Rows<NX, NU, NC>,
    sigma: &'a Rows<NX, NU, NC>,
    nu: &'a Rows<NX, NU, NC>,
) -> (Iterate<'a, NX>, Iterate<'a, NU>, Iterate<'a, NC>) {
    (
        Iterate {
            s: &s.x,
            l: &l.x,
            sigma: &sigma.x,
            nu: &nu.x,
        },
        Iterate {
            s: &s.u,
            l: &l.u,
            sigma: &sigma.u,
            nu: &nu.u,
        },
        Iterate {
            s: &s.g,
            l: &l.g,
            sigma: &sigma.g,
            nu: &nu.g,
        },
    )
}

/// A knot's residuals, by block.
fn split_residuals<'a, const NX: usize, const NU: usize, const NC: usize>(
    r: &'a Rows<NX, NU, NC>,
    r_sigma: &'a Rows<NX, NU, NC>,
) -> (Residuals<'a, NX>, Residuals<'a, NU>, Residuals<'a, NC>) {
    (
        Residuals {
            r: &r.x,
            r_sigma: &r_sigma.x,
        },
        Residuals {
            r: &r.u,
            r_sigma: &r_sigma.u,
        },
        Residuals {
            r: &r.g,
            r_sigma: &r_sigma.g,
        },
    )
}

/// [`split`], to write.
fn split_mut<'a, const NX: usize, const NU: usize, const NC: usize>(
    s: &'a mut Rows<NX, NU, NC>,
    l: &'a mut Rows<NX, NU, NC>,
    sigma: &'a mut Rows<NX, NU, NC>,
    nu: &'a mut Rows<NX, NU, NC>,
) -> (IterateMut<'a, NX>, IterateMut<'a, NU>, IterateMut<'a, NC>) {
    (
        IterateMut {
            s: &mut s.x,
            l: &mut l.x,
            sigma: &mut sigma.x,
            nu: &mut nu.x,
        },
        IterateMut {
            s: &mut s.u,
            l: &mut l.u,
            sigma: &mut sigma.u,
            nu: &mut nu.u,
        },
        IterateMut {
            s: &mut s.g,
            l: &mut l.g,
            sigma: &mut sigma.g,
            nu: &mut nu.g,
        },
    )
}

/// The two sides of a row: `(upper, sign)`, the distance being `sign (v - bound)`.
const SIDES: [(bool, f64); 2] = [(false, 1.0), (true, -1.0)];

#[inline]
fn at<const N: usize>(v: &Sides<N>, upper: bool, i: usize) -> f64 {
    if upper { v.upper[i] } else { v.lower[i] }
}

#[inline]
fn at_mut<const N: usize>(v: &mut Sides<N>, upper: bool, i: usize) -> &mut f64 {
    if upper {
        &mut v.upper[i]
    } else {
        &mut v.lower[i]
    }
}

/// One side's elimination: `(W_eff, G, W, W + Ws)` (the last two for the soft violation's
/// step; `W + Ws = 0` on a hard side).
#[inline]
fn eliminate(
    s: f64,
    l: f64,
    r: f64,
    rc_s: f64,
    soft: Option<(f64, f64, f64, f64)>,
) -> (f64, f64, f64, f64) {
    let w = l / s;
    let a = (rc_s + l * r) / s;
    match soft {
        None => (w, a, w, 0.0),
        Some((sigma, nu, l2, b)) => {
            let ws = l2 + nu / sigma;
            let d = w + ws;
            (w * ws / d, (a * ws - b * w) / d, w, d)
        }
    }
}

impl<const N: usize> Block<N> {
    /// No bounds.
    fn free() -> Self {
        Self {
            lo: SVector::repeat(f64::NEG_INFINITY),
            hi: SVector::repeat(f64::INFINITY),
            l1: SVector::repeat(f64::INFINITY),
            l2: SVector::zeros(),
        }
    }

    /// The bounds `lo`, `hi` softened by `penalty`.
    fn new(lo: SVector<f64, N>, hi: SVector<f64, N>, penalty: &Penalty<N>) -> Self {
        Self {
            lo,
            hi,
            l1: penalty.l1,
            l2: penalty.l2,
        }
    }

    /// The bound of one side (`None`: unbounded).
    #[inline]
    fn bound(&self, upper: bool, i: usize) -> Option<f64> {
        let b = if upper { self.hi[i] } else { self.lo[i] };
        b.is_finite().then_some(b)
    }

    #[inline]
    fn soft(&self, i: usize) -> bool {
        self.l1[i].is_finite()
    }

    /// The complementarity right-hand side of one product.
    #[inline]
    fn rc(s: f64, l: f64, ds: f64, dl: f64, target: Target) -> f64 {
        match target {
            Target::Affine => s * l,
            Target::Corrector(sigma_mu) => s * l + ds * dl - sigma_mu,
        }
    }

    /// Slacks from the row values `v` (at least 1), multipliers 1, soft violations and their
    /// multipliers 1; or, with `keep`, the given iterate floored at `floor`. Unbounded sides:
    /// slack 1, the rest 0.
    fn start(&self, v: &SVector<f64, N>, it: IterateMut<'_, N>, floor: f64, keep: bool) {
        for i in 0..N {
            let soft = self.soft(i);
            for (upper, sign) in SIDES {
                let (s, l) = (at_mut(it.s, upper, i), at_mut(it.l, upper, i));
                let (sigma, nu) = (at_mut(it.sigma, upper, i), at_mut(it.nu, upper, i));
                match self.bound(upper, i) {
                    Some(_) if keep => {
                        *s = s.max(floor);
                        *l = l.max(floor);
                        if soft {
                            *sigma = sigma.max(floor);
                            *nu = nu.max(floor);
                        }
                    }
                    Some(b) => {
                        let d = sign * (v[i] - b);
                        (*sigma, *nu) = if soft { (1.0, 1.0) } else { (0.0, 0.0) };
                        *s = (d + *sigma).max(1.0);
                        *l = 1.0;
                    }
                    None => (*s, *l, *sigma, *nu) = (1.0, 0.0, 0.0, 0.0),
                }
            }
        }
    }

    /// The residuals at row values `v`; adds to the totals.
    fn residual(
        &self,
        v: &SVector<f64, N>,
        it: &Iterate<'_, N>,
        r: &mut Sides<N>,
        r_sigma: &mut Sides<N>,
        acc: &mut Totals,
    ) {
        for i in 0..N {
            let soft = self.soft(i);
            for (upper, sign) in SIDES {
                let (rv, rs) = (at_mut(r, upper, i), at_mut(r_sigma, upper, i));
                let Some(b) = self.bound(upper, i) else {
                    (*rv, *rs) = (0.0, 0.0);
                    continue;
                };
                let (s, l) = (at(it.s, upper, i), at(it.l, upper, i));
                let sigma = at(it.sigma, upper, i);
                *rv = sign * (v[i] - b) + sigma - s;
                acc.primal = acc.primal.max(rv.abs());
                acc.comp += s * l;
                acc.rows += 1;
                acc.farkas -= sign * l * b;
                acc.y = acc.y.max(l);
                if soft {
                    let nu = at(it.nu, upper, i);
                    let price = self.l1[i] + self.l2[i] * sigma;
                    *rs = price - l - nu;
                    acc.dual = acc.dual.max(rs.abs());
                    acc.gradient = acc.gradient.max(price);
                    acc.certificate = acc.certificate.max(l + nu);
                    acc.comp += sigma * nu;
                    acc.rows += 1;
                    acc.cost += self.l1[i] * sigma + 0.5 * self.l2[i] * sigma * sigma;
                    acc.y = acc.y.max(nu);
                } else {
                    *rs = 0.0;
                }
            }
        }
    }

    /// The soft violation's share of one side's elimination, `(sigma, nu, l2, b)` with
    /// `b = r_sigma + rc_sigma / sigma` (`None` on a hard side).
    #[inline]
    fn soft_side(
        &self,
        i: usize,
        upper: bool,
        it: &Iterate<'_, N>,
        r_sigma: f64,
        rc_sigma: f64,
    ) -> Option<(f64, f64, f64, f64)> {
        self.soft(i).then(|| {
            let sigma = at(it.sigma, upper, i);
            (
                sigma,
                at(it.nu, upper, i),
                self.l2[i],
                r_sigma + rc_sigma / sigma,
            )
        })
    }

    /// The barrier weights `W_eff`, summed over the sides.
    fn weights(&self, it: &Iterate<'_, N>) -> SVector<f64, N> {
        SVector::from_fn(|i, _| {
            let mut w = 0.0;
            for (upper, _) in SIDES {
                if self.bound(upper, i).is_some() {
                    let (s, l) = (at(it.s, upper, i), at(it.l, upper, i));
                    w += eliminate(s, l, 0.0, 0.0, self.soft_side(i, upper, it, 0.0, 0.0)).0;
                }
            }
            w
        })
    }

    /// The complementarity targets of one side: of `s lambda` and of `sigma nu`.
    #[inline]
    fn targets(
        &self,
        i: usize,
        upper: bool,
        it: &Iterate<'_, N>,
        st: &Iterate<'_, N>,
        target: Target,
    ) -> (f64, f64) {
        let (s, l) = (at(it.s, upper, i), at(it.l, upper, i));
        let rc_s = Self::rc(s, l, at(st.s, upper, i), at(st.l, upper, i), target);
        let rc_sigma = if self.soft(i) {
            let (sigma, nu) = (at(it.sigma, upper, i), at(it.nu, upper, i));
            Self::rc(
                sigma,
                nu,
                at(st.sigma, upper, i),
                at(st.nu, upper, i),
                target,
            )
        } else {
            0.0
        };
        (rc_s, rc_sigma)
    }

    /// The rows' share of the Newton right-hand side (to be multiplied by `C'`).
    fn rhs(
        &self,
        it: &Iterate<'_, N>,
        res: &Residuals<'_, N>,
        st: &Iterate<'_, N>,
        target: Target,
    ) -> SVector<f64, N> {
        SVector::from_fn(|i, _| {
            let mut g = 0.0;
            for (upper, sign) in SIDES {
                if self.bound(upper, i).is_none() {
                    continue;
                }
                let (rc_s, rc_sigma) = self.targets(i, upper, it, st, target);
                let soft = self.soft_side(i, upper, it, at(res.r_sigma, upper, i), rc_sigma);
                let (s, l, r) = (at(it.s, upper, i), at(it.l, upper, i), at(res.r, upper, i));
                g += sign * eliminate(s, l, r, rc_s, soft).1;
            }
            g
        })
    }

    /// The slack, multiplier and soft-violation steps from the rows' step `dv = C dz`; the
    /// largest step in `(0, 1]` keeping them nonnegative goes into `alpha`; the dual-ray
    /// test's cone violation into `cone`, the soft violations' cost slope into `slope` and
    /// their size into `norm`.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        dv: &SVector<f64, N>,
        it: &Iterate<'_, N>,
        res: &Residuals<'_, N>,
        st: IterateMut<'_, N>,
        target: Target,
        alpha: &mut f64,
        ray: &mut Ray,
    ) {
        for i in 0..N {
            for (upper, sign) in SIDES {
                if self.bound(upper, i).is_none() {
                    continue;
                }
                let (rc_s, rc_sigma) = self.targets(i, upper, it, &st.view(), target);
                let (s, l, r) = (at(it.s, upper, i), at(it.l, upper, i), at(res.r, upper, i));
                let dd = sign * dv[i];
                let mut dsigma = 0.0;
                if let Some(soft) =
                    self.soft_side(i, upper, it, at(res.r_sigma, upper, i), rc_sigma)
                {
                    let (sigma, nu, _, b) = soft;
                    let (_, _, w, d) = eliminate(s, l, r, rc_s, Some(soft));
                    let a = (rc_s + l * r) / s;
                    dsigma = -(b + a + w * dd) / d;
                    let dnu = -(rc_sigma + nu * dsigma) / sigma;
                    *at_mut(st.sigma, upper, i) = dsigma;
                    *at_mut(st.nu, upper, i) = dnu;
                    bound_step(sigma, dsigma, alpha);
                    bound_step(nu, dnu, alpha);
                    ray.cone = ray.cone.max(-dsigma);
                    ray.slope += self.l1[i] * dsigma;
                    ray.curvature = ray.curvature.max((self.l2[i] * dsigma).abs());
                    ray.norm = ray.norm.max(dsigma.abs());
                }
                let ds = dd + dsigma + r;
                let dl = -(rc_s + l * ds) / s;
                *at_mut(st.s, upper, i) = ds;
                *at_mut(st.l, upper, i) = dl;
                bound_step(s, ds, alpha);
                bound_step(l, dl, alpha);
                ray.cone = ray.cone.max(-(dd + dsigma));
            }
        }
    }

    /// `sum (s + alpha ds)(lambda + alpha dlambda)` (and `(sigma + alpha dsigma)(nu + alpha
    /// dnu)`) over the bounded sides.
    fn complementarity(&self, it: &Iterate<'_, N>, st: &Iterate<'_, N>, alpha: f64) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            for (upper, _) in SIDES {
                if self.bound(upper, i).is_none() {
                    continue;
                }
                let pair = |v: &Sides<N>, m: &Sides<N>, dv: &Sides<N>, dm: &Sides<N>| {
                    (at(v, upper, i) + alpha * at(dv, upper, i))
                        * (at(m, upper, i) + alpha * at(dm, upper, i))
                };
                sum += pair(it.s, it.l, st.s, st.l);
                if self.soft(i) {
                    sum += pair(it.sigma, it.nu, st.sigma, st.nu);
                }
            }
        }
        sum
    }

    /// Takes the step `alpha` on the bounded sides.
    fn update(&self, it: IterateMut<'_, N>, st: &Iterate<'_, N>, alpha: f64) {
        for i in 0..N {
            for (upper, _) in SIDES {
                if self.bound(upper, i).is_none() {
                    continue;
                }
                *at_mut(it.s, upper, i) += alpha * at(st.s, upper, i);
                *at_mut(it.l, upper, i) += alpha * at(st.l, upper, i);
                if self.soft(i) {
                    *at_mut(it.sigma, upper, i) += alpha * at(st.sigma, upper, i);
                    *at_mut(it.nu, upper, i) += alpha * at(st.nu, upper, i);
                }
            }
        }
    }
}

/// What the dual-ray test accumulates over a step.
#[derive(Default)]
struct Ray {
    /// The largest violation of the cone `C dz >= 0` (and `dsigma >= 0`).
    cone: f64,
    /// `|H dz|_inf`, with the dynamics' residual.
    curvature: f64,
    /// The cost's slope `h' dz`.
    slope: f64,
    /// `|dz|_inf`.
    norm: f64,
}

/// Lowers `alpha` so that `v + alpha dv >= 0`.
#[inline]
fn bound_step(v: f64, dv: f64, alpha: &mut f64) {
    if dv < 0.0 {
        let a = -v / dv;
        if a < *alpha {
            *alpha = a;
        }
    }
}

/// The corrector aims no lower than this fraction of the complementarity the stopping test
/// allows per row (`tol_gap max(|cost|, 1) / rows`). Below it an active row's slack falls under
/// the rounding of its constraint's value, its multiplier's step `(mu - s dlambda ...) / s` is
/// noise and the fraction to the boundary cuts the steps to nothing: aiming at `sigma mu`
/// alone, the seeded nx = 12 problems drove `mu` to 1e-20..1e-27 and took up to 53
/// iterations at the default tolerances (15 with the floor). A hundredth, not a tenth, so that
/// an equality row (two sides whose slacks are its violation) ends near `1e-12`, not `1e-11`.
const TARGET_FLOOR: f64 = 0.01;

/// The largest regularisation a failed factorisation is retried with, times the dual scale
/// (data) and times the largest barrier weight (rounding): beyond both, `Q_uu` is taken to be
/// indefinite in fact ([`Status::NotConvex`]). An active row's weight `lambda / s` grows like
/// `1 / mu`, and `P_t = Q_xx - K' Q_uu K` is then a difference of entries of that size, whose
/// rounding (a few `1e-16` of them) can cost the next `Q_uu` its definiteness: the seeded
/// `T = 100` problem failed so at a gap of `1e-9`, with weights near `1e16`.
const MAX_REGULARIZATION: f64 = 1e-6;
const MAX_REGULARIZATION_PER_WEIGHT: f64 = 1e-12;

/// What the residual pass sums over the knots.
#[derive(Debug, Clone, Copy, Default)]
struct Totals {
    primal: f64,
    dual: f64,
    comp: f64,
    rows: usize,
    cost: f64,
    /// `|M' y|_inf` (the dual residual without the cost's gradient).
    certificate: f64,
    /// `|H z + h|_inf` (the cost's gradient).
    gradient: f64,
    /// The Farkas bound value of the current multipliers.
    farkas: f64,
    /// `|y|_inf`.
    y: f64,
}

impl<const NX: usize, const NU: usize, const NC: usize, S: Storage> Qp<NX, NU, NC, S> {
    pub(crate) fn with_horizon(n: usize) -> Self {
        let rows = Rows::filled(0.0);
        Self {
            xs: S::buffer(n + 1, SVector::zeros()),
            us: S::buffer(n, SVector::zeros()),
            pis: S::buffer(n + 1, SVector::zeros()),
            slack: S::buffer(n + 1, Rows::filled(1.0)),
            lambda: S::buffer(n + 1, rows),
            r_rows: S::buffer(n + 1, rows),
            sigma: S::buffer(n + 1, rows),
            nu: S::buffer(n + 1, rows),
            r_sigma: S::buffer(n + 1, rows),
            ds: S::buffer(n + 1, rows),
            dlambda: S::buffer(n + 1, rows),
            dsigma: S::buffer(n + 1, rows),
            dnu: S::buffer(n + 1, rows),
            rx: S::buffer(n + 1, SVector::zeros()),
            ru: S::buffer(n, SVector::zeros()),
            gx: S::buffer(n + 1, SVector::zeros()),
            gu: S::buffer(n + 1, SVector::zeros()),
            r_dyn: S::buffer(n, SVector::zeros()),
            weights: S::buffer(n + 1, Weights::default()),
            dx: S::buffer(n + 1, SVector::zeros()),
            du: S::buffer(n, SVector::zeros()),
            dpi: S::buffer(n + 1, SVector::zeros()),
            riccati: Riccati::new(n),
            log: Default::default(),
        }
    }

    /// The horizon `T` the workspace was built for.
    pub fn horizon(&self) -> usize {
        self.us.len()
    }

    /// Knot `t`'s iterate, by block.
    fn iterate(&self, t: usize) -> (Iterate<'_, NX>, Iterate<'_, NU>, Iterate<'_, NC>) {
        split(&self.slack[t], &self.lambda[t], &self.sigma[t], &self.nu[t])
    }

    /// Knot `t`'s step, by block.
    fn steps(&self, t: usize) -> (Iterate<'_, NX>, Iterate<'_, NU>, Iterate<'_, NC>) {
        split(&self.ds[t], &self.dlambda[t], &self.dsigma[t], &self.dnu[t])
    }

    /// The states `x_0 .. x_T` of the last solve (or of a warm start being written).
    pub fn states(&self) -> &[SVector<f64, NX>] {
        &self.xs
    }

    /// The states, to write a primal warm start.
    pub fn states_mut(&mut self) -> &mut [SVector<f64, NX>] {
        &mut self.xs
    }

    /// The controls `u_0 .. u_{T-1}`.
    pub fn controls(&self) -> &[SVector<f64, NU>] {
        &self.us
    }

    /// The controls, to write a primal warm start.
    pub fn controls_mut(&mut self) -> &mut [SVector<f64, NU>] {
        &mut self.us
    }

    /// The costates: entry `t` is the multiplier of the dynamics `x_t = A x_{t-1} + ...`
    /// (the gradient of the optimal cost-to-go at `x_t`; entry 0 is zero).
    pub fn costates(&self) -> &[SVector<f64, NX>] {
        &self.pis
    }

    /// The costates, to write a dual warm start.
    pub fn costates_mut(&mut self) -> &mut [SVector<f64, NX>] {
        &mut self.pis
    }

    /// The multipliers of the rows per knot (nonnegative; zero on unbounded sides).
    pub fn multipliers(&self) -> &[Rows<NX, NU, NC>] {
        &self.lambda
    }

    /// The multipliers, to write a dual warm start.
    pub fn multipliers_mut(&mut self) -> &mut [Rows<NX, NU, NC>] {
        &mut self.lambda
    }

    /// The slacks of the rows per knot (`v - lower`, `upper - v` at a solution).
    pub fn slacks(&self) -> &[Rows<NX, NU, NC>] {
        &self.slack
    }

    /// The violations `sigma` of the soft bounds per knot ([`crate::qp::Penalty`]: how far
    /// the solution lies outside each softened side; zero on hard and unbounded sides).
    pub fn violations(&self) -> &[Rows<NX, NU, NC>] {
        &self.sigma
    }

    /// The slacks, to write a dual warm start.
    pub fn slacks_mut(&mut self) -> &mut [Rows<NX, NU, NC>] {
        &mut self.slack
    }

    /// The feedback gains `K_t` of the last Newton system the solve factorised (knots
    /// `0 .. T`): with the interior-point weights of its last iteration standing for the
    /// active set, `K_0` is the solution's first-order sensitivity of `u_0` to the initial
    /// state (exact for a QP without inequalities; for one with them, exact on its active
    /// set in the limit of the barrier going to zero).
    pub fn gains(&self) -> &[SMatrix<f64, NU, NX>] {
        self.riccati.gains()
    }

    /// The per-iteration log of the last solve (with [`Options::log`]; the storage's kind:
    /// every iteration on the heap, the last one for [`Fixed`]).
    pub fn log(&self) -> &[IterationLog] {
        self.log.entries()
    }

    /// Solves `problem` from `start`. The solution (or the last iterate) stays in the
    /// workspace: [`Qp::states`], [`Qp::controls`], [`Qp::costates`], [`Qp::multipliers`].
    ///
    /// Malformed input (another horizon, NaN data, `lower > upper`, a fixed `x0` outside
    /// its bounds, options out of range) is a [`QpError`] before any work; the status says
    /// how a well-formed problem ended.
    pub fn solve(
        &mut self,
        problem: &OcpQp<NX, NU, NC, S>,
        options: &Options,
        start: Start,
    ) -> Result<Report, QpError> {
        options.check()?;
        let t_end = self.horizon();
        if problem.horizon() != t_end {
            return Err(QpError::HorizonMismatch {
                expected: t_end,
                got: problem.horizon(),
            });
        }
        if t_end == 0 {
            return Err(QpError::EmptyHorizon);
        }
        let scales = problem.validate()?;
        let knots = problem.knots();
        let x0 = &problem.x0;
        let fixed = matches!(x0, InitialState::Fixed(_));
        self.start(knots, x0, start, options.warm_floor);

        self.log.start(if options.log {
            options.max_iterations + 1
        } else {
            0
        });
        let mut iteration = 0;
        let mut last = (0.0, 0.0, 0.0);
        loop {
            let tot = self.residuals(knots, x0);
            let mu = if tot.rows > 0 {
                tot.comp / tot.rows as f64
            } else {
                0.0
            };
            let report = |status| Report {
                status,
                iterations: iteration,
                cost: tot.cost,
                primal: tot.primal,
                dual: tot.dual,
                mu,
            };
            if !(tot.primal.is_finite()
                && tot.dual.is_finite()
                && mu.is_finite()
                && tot.cost.is_finite())
            {
                return Ok(report(Status::NonFinite));
            }
            if options.log {
                self.log.record(IterationLog {
                    iteration,
                    cost: tot.cost,
                    mu,
                    primal: tot.primal,
                    dual: tot.dual,
                    alpha_affine: last.0,
                    sigma: last.1,
                    alpha: last.2,
                });
            }
            if tot.primal <= options.tol_primal * scales.primal
                && tot.dual <= options.tol_dual * scales.dual.max(tot.gradient).max(tot.certificate)
                && tot.comp <= options.tol_gap * tot.cost.abs().max(1.0)
            {
                return Ok(report(Status::Solved));
            }
            if tot.y > 0.0 {
                let residual = tot.certificate / tot.y;
                let farkas = tot.farkas / tot.y;
                if residual <= options.tol_infeasible && farkas <= -options.tol_infeasible {
                    return Ok(report(Status::PrimalInfeasible { residual, farkas }));
                }
            }
            if iteration == options.max_iterations {
                return Ok(report(Status::IterationLimit));
            }

            // the Newton matrix, factorised once
            for t in 0..=t_end {
                let (bx, bu, bg) = Self::blocks(&knots[t], t, t_end, fixed);
                let (ix, iu, ig) = self.iterate(t);
                self.weights[t] = Weights {
                    x: bx.weights(&ix),
                    u: bu.weights(&iu),
                    g: bg.weights(&ig),
                };
            }
            // near the boundary the barrier weights span many orders of magnitude and rounding
            // can cost `Q_uu` its definiteness; more regularisation changes the Newton matrix
            // only, not the point it converges to
            let mut reg = options.regularization;
            while let Err(knot) = self.riccati.factor(knots, &self.weights, x0, reg) {
                let max_weight = self
                    .weights
                    .iter()
                    .map(|w| w.x.amax().max(w.u.amax()).max(w.g.amax()))
                    .fold(0.0, f64::max);
                let cap = (MAX_REGULARIZATION * scales.dual)
                    .max(MAX_REGULARIZATION_PER_WEIGHT * max_weight);
                if reg >= cap {
                    return Ok(report(Status::NotConvex { knot }));
                }
                reg = (reg * 100.0).max(1e-10 * scales.dual).min(cap);
            }

            // predictor, then corrector with the same factor
            let (alpha_aff, ray_aff) = self.newton_step(knots, x0, Target::Affine);
            let (alpha, sigma, ray) = if tot.rows > 0 {
                let mut comp_aff = 0.0;
                for t in 0..=t_end {
                    let (bx, bu, bg) = Self::blocks(&knots[t], t, t_end, fixed);
                    let (ix, iu, ig) = self.iterate(t);
                    let (sx, su, sg) = self.steps(t);
                    comp_aff += bx.complementarity(&ix, &sx, alpha_aff)
                        + bu.complementarity(&iu, &su, alpha_aff)
                        + bg.complementarity(&ig, &sg, alpha_aff);
                }
                let mu_aff = comp_aff / tot.rows as f64;
                let ratio = (mu_aff / mu).clamp(0.0, 1.0);
                let sigma = ratio * ratio * ratio;
                let floor =
                    TARGET_FLOOR * options.tol_gap * tot.cost.abs().max(1.0) / tot.rows as f64;
                let target = (sigma * mu).max(floor);
                let (alpha_max, ray) = self.newton_step(knots, x0, Target::Corrector(target));
                // nearly the whole step to the boundary once mu is small
                let tau = options.fraction_to_boundary.max(1.0 - mu).min(1.0 - 1e-8);
                ((tau * alpha_max).min(1.0), sigma, ray)
            } else {
                (1.0, 0.0, ray_aff)
            };
            if let Some((residual, slope)) = ray
                && residual <= options.tol_infeasible
                && slope <= -options.tol_infeasible
            {
                return Ok(report(Status::DualInfeasible { residual, slope }));
            }

            // the step
            for t in 0..=t_end {
                if t > 0 || !fixed {
                    self.xs[t] += alpha * self.dx[t];
                }
                if t < t_end {
                    self.us[t] += alpha * self.du[t];
                }
                if t > 0 {
                    self.pis[t] += alpha * self.dpi[t];
                }
                let (bx, bu, bg) = Self::blocks(&knots[t], t, t_end, fixed);
                let (ix, iu, ig) = split_mut(
                    &mut self.slack[t],
                    &mut self.lambda[t],
                    &mut self.sigma[t],
                    &mut self.nu[t],
                );
                let (sx, su, sg) =
                    split(&self.ds[t], &self.dlambda[t], &self.dsigma[t], &self.dnu[t]);
                bx.update(ix, &sx, alpha);
                bu.update(iu, &su, alpha);
                bg.update(ig, &sg, alpha);
            }
            iteration += 1;
            last = (alpha_aff, sigma, alpha);
        }
    }

    /// The bounds of knot `t`'s three blocks, with the rows that constrain no variable (a
    /// fixed `x_0`, the last knot's controls) unbounded.
    fn blocks(
        knot: &Knot<NX, NU, NC>,
        t: usize,
        t_end: usize,
        fixed_x0: bool,
    ) -> (Block<NX>, Block<NU>, Block<NC>) {
        let bx = if t == 0 && fixed_x0 {
            Block::free()
        } else {
            Block::new(knot.x_lower, knot.x_upper, &knot.x_penalty)
        };
        let bu = if t == t_end {
            Block::free()
        } else {
            Block::new(knot.u_lower, knot.u_upper, &knot.u_penalty)
        };
        let bg = Block::new(knot.g_lower, knot.g_upper, &knot.g_penalty);
        (bx, bu, bg)
    }

    /// The general rows' values `D x + E u` at knot `t` (no `E u` at the last knot).
    fn general(
        knot: &Knot<NX, NU, NC>,
        x: &SVector<f64, NX>,
        u: Option<&SVector<f64, NU>>,
    ) -> SVector<f64, NC> {
        match u {
            Some(u) => knot.d * x + knot.e * u,
            None => knot.d * x,
        }
    }

    /// Sets the starting iterate (see [`Start`]).
    fn start(
        &mut self,
        knots: &[Knot<NX, NU, NC>],
        x0: &InitialState<NX>,
        start: Start,
        floor: f64,
    ) {
        let t_end = self.horizon();
        let fixed = matches!(x0, InitialState::Fixed(_));
        if start == Start::Cold {
            for x in self.xs.iter_mut() {
                *x = SVector::zeros();
            }
            for u in self.us.iter_mut() {
                *u = SVector::zeros();
            }
        }
        if let InitialState::Fixed(x) = x0 {
            self.xs[0] = *x;
        }
        let keep = start == Start::PrimalDual;
        if !keep {
            for p in self.pis.iter_mut() {
                *p = SVector::zeros();
            }
        }
        self.pis[0] = SVector::zeros();
        for t in 0..=t_end {
            let (bx, bu, bg) = Self::blocks(&knots[t], t, t_end, fixed);
            let x = self.xs[t];
            let u = if t < t_end {
                self.us[t]
            } else {
                SVector::zeros()
            };
            let g = Self::general(&knots[t], &x, (t < t_end).then_some(&u));
            let (ix, iu, ig) = split_mut(
                &mut self.slack[t],
                &mut self.lambda[t],
                &mut self.sigma[t],
                &mut self.nu[t],
            );
            bx.start(&x, ix, floor, keep);
            bu.start(&u, iu, floor, keep);
            bg.start(&g, ig, floor, keep);
        }
    }

    /// The residuals at the iterate, and what the termination and certificate tests read.
    fn residuals(&mut self, knots: &[Knot<NX, NU, NC>], x0: &InitialState<NX>) -> Totals {
        let t_end = self.horizon();
        let fixed = matches!(x0, InitialState::Fixed(_));
        let mut tot = Totals::default();
        for t in 0..=t_end {
            let kn = &knots[t];
            let (bx, bu, bg) = Self::blocks(kn, t, t_end, fixed);
            let x = self.xs[t];
            let last = t == t_end;
            let u = if last { SVector::zeros() } else { self.us[t] };
            let g = Self::general(kn, &x, (!last).then_some(&u));
            tot.cost += kn.cost(&x, &u);
            let (ix, iu, ig) = split(&self.slack[t], &self.lambda[t], &self.sigma[t], &self.nu[t]);
            let (r, rs) = (&mut self.r_rows[t], &mut self.r_sigma[t]);
            bx.residual(&x, &ix, &mut r.x, &mut rs.x, &mut tot);
            bu.residual(&u, &iu, &mut r.u, &mut rs.u, &mut tot);
            bg.residual(&g, &ig, &mut r.g, &mut rs.g, &mut tot);
            let l = &self.lambda[t];
            let dl_g = l.g.upper - l.g.lower;
            // M' y, the constraints' share of the Lagrangian's gradient
            let mut my_x = l.x.upper - l.x.lower - self.pis[t] + kn.d.tr_mul(&dl_g);
            let grad_x = kn.lxx * x + kn.lux.tr_mul(&u) + kn.lx;
            if !last {
                let pi = &self.pis[t + 1];
                my_x += kn.a.tr_mul(pi);
                let my_u = l.u.upper - l.u.lower + kn.b.tr_mul(pi) + kn.e.tr_mul(&dl_g);
                let ru = kn.lux * x + kn.luu * u + kn.lu + my_u;
                tot.dual = tot.dual.max(ru.amax());
                tot.certificate = tot.certificate.max(my_u.amax());
                tot.gradient = tot.gradient.max((ru - my_u).amax());
                self.ru[t] = ru;
                let rd = kn.step(&x, &u) - self.xs[t + 1];
                tot.primal = tot.primal.max(rd.amax());
                self.r_dyn[t] = rd;
                tot.farkas -= pi.dot(&kn.f);
                tot.y = tot.y.max(pi.amax());
            }
            self.rx[t] = grad_x + my_x;
            if t > 0 || !fixed {
                tot.dual = tot.dual.max(self.rx[t].amax());
                tot.certificate = tot.certificate.max(my_x.amax());
                tot.gradient = tot.gradient.max(grad_x.amax());
            } else {
                // the fixed x0's rows: A_0' pi_1 + D_0' dlambda moves to the bound side
                tot.farkas -= x.dot(&my_x);
            }
        }
        tot
    }

    /// One solve with the factor: the right-hand side for `target`, the steps of every
    /// variable, the largest feasible step length, and the dual-ray test of the step
    /// (`(residual, slope)`, `None` for a zero step).
    fn newton_step(
        &mut self,
        knots: &[Knot<NX, NU, NC>],
        x0: &InitialState<NX>,
        target: Target,
    ) -> (f64, Option<(f64, f64)>) {
        let t_end = self.horizon();
        let fixed = matches!(x0, InitialState::Fixed(_));
        for t in 0..=t_end {
            let kn = &knots[t];
            let (bx, bu, bg) = Self::blocks(kn, t, t_end, fixed);
            // the fields, not `self.iterate(t)`: `gx` and `gu` are written below
            let (ix, iu, ig) = split(&self.slack[t], &self.lambda[t], &self.sigma[t], &self.nu[t]);
            let (sx, su, sg) = split(&self.ds[t], &self.dlambda[t], &self.dsigma[t], &self.dnu[t]);
            let (rx, ru, rg) = split_residuals(&self.r_rows[t], &self.r_sigma[t]);
            let hg = bg.rhs(&ig, &rg, &sg, target);
            self.gx[t] = self.rx[t] + bx.rhs(&ix, &rx, &sx, target) + kn.d.tr_mul(&hg);
            if t < t_end {
                self.gu[t] = self.ru[t] + bu.rhs(&iu, &ru, &su, target) + kn.e.tr_mul(&hg);
            }
        }
        self.riccati.solve(
            knots,
            x0,
            &self.gx,
            &self.gu,
            &self.r_dyn,
            &mut self.dx,
            &mut self.du,
            &mut self.dpi,
        );
        let mut alpha = 1.0;
        let mut ray = Ray::default();
        for t in 0..=t_end {
            let kn = &knots[t];
            let (bx, bu, bg) = Self::blocks(kn, t, t_end, fixed);
            let last = t == t_end;
            let dx = self.dx[t];
            let du = if last { SVector::zeros() } else { self.du[t] };
            let dg = Self::general(kn, &dx, (!last).then_some(&du));
            let (ix, iu, ig) = split(&self.slack[t], &self.lambda[t], &self.sigma[t], &self.nu[t]);
            let (rx, ru, rg) = split_residuals(&self.r_rows[t], &self.r_sigma[t]);
            let (sx, su, sg) = split_mut(
                &mut self.ds[t],
                &mut self.dlambda[t],
                &mut self.dsigma[t],
                &mut self.dnu[t],
            );
            bx.step(&dx, &ix, &rx, sx, target, &mut alpha, &mut ray);
            bu.step(&du, &iu, &ru, su, target, &mut alpha, &mut ray);
            bg.step(&dg, &ig, &rg, sg, target, &mut alpha, &mut ray);
            ray.curvature = ray.curvature.max((kn.lxx * dx + kn.lux.tr_mul(&du)).amax());
            ray.slope += kn.lx.dot(&dx);
            ray.norm = ray.norm.max(dx.amax());
            if !last {
                ray.curvature = ray.curvature.max((kn.lux * dx + kn.luu * du).amax());
                ray.slope += kn.lu.dot(&du);
                ray.norm = ray.norm.max(du.amax());
                // the step meets A dx + B du - dx+ = -r_dyn exactly (the forward pass)
                ray.curvature = ray.curvature.max(self.r_dyn[t].amax());
            }
        }
        let ray = (ray.norm > 0.0)
            .then(|| (ray.curvature.max(ray.cone) / ray.norm, ray.slope / ray.norm));
        (alpha, ray)
    }
}
