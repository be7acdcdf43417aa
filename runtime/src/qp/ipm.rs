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
//! Near the solution the corrector's own arithmetic matters. An active side's barrier weight
//! `lambda / s` grows like `1 / mu`, and the Riccati recursion's rounding through it leaves a
//! residual in the Newton equations that a full step carries into the next iterate's dual
//! residual: at tolerances of 1e-12 on the seeded nx = 12 problems it wandered between 1e-11
//! and 1e-4 once `mu` sat at its floor, and 8 of 30 seeds ran to the iteration limit. Three
//! things keep it in hand (`runtime/tests/qp.rs`, `tight_tolerances_converge_on_every_seed`):
//!
//! - iterative refinement of the corrector (HPIPM's `itref`, [`Options::refinement`]): the
//!   residual of every Newton equation at the step, from the unfactorised data (stationarity
//!   with the multipliers' steps as taken, dynamics, rows, soft stationarity,
//!   complementarity), is solved for with the same factor and the correction added, while the
//!   residual is above a tenth of the tolerances and falls; a bound on the solve's rounding
//!   (`eps` times the largest weight times the step) skips it, residual and all, where it
//!   cannot matter, so the default-tolerance solve pays for it only in its last iterations;
//! - a floor under each side's slack in the corrector's targets (`50 eps` of the rows' scale,
//!   the sum over the sides capped at a tenth of the allowed gap, none on equality rows):
//!   without it the sides with large multipliers got slacks of 1e-17 and weights of 1e18,
//!   where the factor has lost what refinement would need;
//! - [`Status::Stalled`]: once `mu` is at its floor and the distance to the tolerances stops
//!   improving for [`Options::stall_iterations`] iterations, the solve ends with the best
//!   iterate of that phase rather than running to the iteration limit from a worse one.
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
    /// The iterative refinement's residuals and correction of the corrector step.
    refine: Refinement<NX, NU, NC, S>,
    /// The best iterate since `mu` reached its floor (returned when the solve stalls).
    best: Point<NX, NU, NC, S>,
    log: S::Log<IterationLog>,
}

/// A whole iterate: states, controls, costates, slacks, multipliers, soft violations and
/// their multipliers; or a step of each (the refinement's correction of the Newton step,
/// whose own buffers are [`Qp`]'s fields `dx`, `du`, ..).
#[derive(Debug, Clone)]
struct Point<const NX: usize, const NU: usize, const NC: usize, S: Storage> {
    xs: S::Buf<SVector<f64, NX>>,
    us: S::Buf<SVector<f64, NU>>,
    pis: S::Buf<SVector<f64, NX>>,
    slack: S::Buf<Rows<NX, NU, NC>>,
    lambda: S::Buf<Rows<NX, NU, NC>>,
    sigma: S::Buf<Rows<NX, NU, NC>>,
    nu: S::Buf<Rows<NX, NU, NC>>,
}

impl<const NX: usize, const NU: usize, const NC: usize, S: Storage> Point<NX, NU, NC, S> {
    fn new(n: usize) -> Self {
        let rows = Rows::filled(0.0);
        Self {
            xs: S::buffer(n + 1, SVector::zeros()),
            us: S::buffer(n, SVector::zeros()),
            pis: S::buffer(n + 1, SVector::zeros()),
            slack: S::buffer(n + 1, rows),
            lambda: S::buffer(n + 1, rows),
            sigma: S::buffer(n + 1, rows),
            nu: S::buffer(n + 1, rows),
        }
    }
}

/// What the iterative refinement of a step keeps: the complementarity targets the corrector
/// was solved for, the residuals of the step's Newton equations (the right-hand side of the
/// correction) and the correction.
#[derive(Debug, Clone)]
struct Refinement<const NX: usize, const NU: usize, const NC: usize, S: Storage> {
    /// The corrector's targets of `s lambda` and `sigma nu`, side by side.
    rc_s: S::Buf<Rows<NX, NU, NC>>,
    rc_sigma: S::Buf<Rows<NX, NU, NC>>,
    /// The residuals of the states' and controls' stationarity and of the dynamics.
    e_x: S::Buf<SVector<f64, NX>>,
    e_u: S::Buf<SVector<f64, NU>>,
    e_dyn: S::Buf<SVector<f64, NX>>,
    /// Of the rows and of the soft violations' stationarity.
    e_rows: S::Buf<Rows<NX, NU, NC>>,
    e_sigma: S::Buf<Rows<NX, NU, NC>>,
    /// Of the complementarities `s lambda` and `sigma nu`.
    e_comp: S::Buf<Rows<NX, NU, NC>>,
    e_comp_sigma: S::Buf<Rows<NX, NU, NC>>,
    correction: Point<NX, NU, NC, S>,
}

impl<const NX: usize, const NU: usize, const NC: usize, S: Storage> Refinement<NX, NU, NC, S> {
    fn new(n: usize) -> Self {
        let rows = Rows::filled(0.0);
        Self {
            rc_s: S::buffer(n + 1, rows),
            rc_sigma: S::buffer(n + 1, rows),
            e_x: S::buffer(n + 1, SVector::zeros()),
            e_u: S::buffer(n, SVector::zeros()),
            e_dyn: S::buffer(n, SVector::zeros()),
            e_rows: S::buffer(n + 1, rows),
            e_sigma: S::buffer(n + 1, rows),
            e_comp: S::buffer(n + 1, rows),
            e_comp_sigma: S::buffer(n + 1, rows),
            correction: Point::new(n),
        }
    }
}

/// The right-hand side of one solve with the factor: the iterate's residuals and a
/// complementarity [`Target`] (a Newton step), or a step's residuals with its complementarity
/// residuals `comp` (a refinement's correction).
struct Rhs<'a, const NX: usize, const NU: usize, const NC: usize> {
    rx: &'a [SVector<f64, NX>],
    ru: &'a [SVector<f64, NU>],
    r_dyn: &'a [SVector<f64, NX>],
    r_rows: &'a [Rows<NX, NU, NC>],
    r_sigma: &'a [Rows<NX, NU, NC>],
    comp: Option<(&'a [Rows<NX, NU, NC>], &'a [Rows<NX, NU, NC>])>,
    target: Target,
}

impl<const NX: usize, const NU: usize, const NC: usize> Rhs<'_, NX, NU, NC> {
    /// Knot `t`'s complementarity sources, by block.
    fn comps(&self, t: usize) -> (Comp<'_, NX>, Comp<'_, NU>, Comp<'_, NC>) {
        match self.comp {
            None => (
                Comp::Target(self.target),
                Comp::Target(self.target),
                Comp::Target(self.target),
            ),
            Some((c, cs)) => (
                Comp::Given {
                    s: &c[t].x,
                    sigma: &cs[t].x,
                },
                Comp::Given {
                    s: &c[t].u,
                    sigma: &cs[t].u,
                },
                Comp::Given {
                    s: &c[t].g,
                    sigma: &cs[t].g,
                },
            ),
        }
    }
}

/// The step a solve writes.
struct StepMut<'a, const NX: usize, const NU: usize, const NC: usize> {
    dx: &'a mut [SVector<f64, NX>],
    du: &'a mut [SVector<f64, NU>],
    dpi: &'a mut [SVector<f64, NX>],
    ds: &'a mut [Rows<NX, NU, NC>],
    dlambda: &'a mut [Rows<NX, NU, NC>],
    dsigma: &'a mut [Rows<NX, NU, NC>],
    dnu: &'a mut [Rows<NX, NU, NC>],
}

/// The iterate a solve reads: slacks, multipliers, soft violations and their multipliers.
#[derive(Clone, Copy)]
struct PointRef<'a, const NX: usize, const NU: usize, const NC: usize> {
    slack: &'a [Rows<NX, NU, NC>],
    lambda: &'a [Rows<NX, NU, NC>],
    sigma: &'a [Rows<NX, NU, NC>],
    nu: &'a [Rows<NX, NU, NC>],
}

impl<const NX: usize, const NU: usize, const NC: usize> PointRef<'_, NX, NU, NC> {
    fn at(&self, t: usize) -> (Iterate<'_, NX>, Iterate<'_, NU>, Iterate<'_, NC>) {
        split(&self.slack[t], &self.lambda[t], &self.sigma[t], &self.nu[t])
    }
}

/// The bounds of knot `t`'s three blocks, with the rows that constrain no variable (a fixed
/// `x_0`, the last knot's controls) unbounded.
fn blocks<const NX: usize, const NU: usize, const NC: usize>(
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

/// The general rows' values `D x + E u` at a knot (no `E u` at the last knot).
fn general<const NX: usize, const NU: usize, const NC: usize>(
    knot: &Knot<NX, NU, NC>,
    x: &SVector<f64, NX>,
    u: Option<&SVector<f64, NU>>,
) -> SVector<f64, NC> {
    match u {
        Some(u) => knot.d * x + knot.e * u,
        None => knot.d * x,
    }
}

/// One knot's share of the dual-ray test that the side steps do not give: the cost's
/// curvature and slope along the step, its size, and the dynamics' residual (which the step
/// meets exactly: the forward pass computes `dx+ = A dx + B du + r_dyn`).
#[inline(always)]
fn knot_ray<const NX: usize, const NU: usize, const NC: usize>(
    kn: &Knot<NX, NU, NC>,
    dx: &SVector<f64, NX>,
    du: &SVector<f64, NU>,
    r_dyn: Option<&SVector<f64, NX>>,
    ray: &mut Ray,
) {
    ray.curvature = ray.curvature.max((kn.lxx * dx + kn.lux.tr_mul(du)).amax());
    ray.slope += kn.lx.dot(dx);
    ray.norm = ray.norm.max(dx.amax());
    if let Some(r_dyn) = r_dyn {
        ray.curvature = ray.curvature.max((kn.lux * dx + kn.luu * du).amax());
        ray.slope += kn.lu.dot(du);
        ray.norm = ray.norm.max(du.amax());
        ray.curvature = ray.curvature.max(r_dyn.amax());
    }
}

/// One solve with the factor: the condensed right-hand side of `rhs`, the Riccati solve, and
/// the slack, multiplier and soft-violation steps by back-substitution, into `out`; with
/// `kept`, the complementarity targets side by side ([`Block::step`]). Returns the largest
/// feasible step length and the dual-ray test's sums.
#[allow(clippy::too_many_arguments)]
fn solve_step<const NX: usize, const NU: usize, const NC: usize, S: Storage>(
    riccati: &mut Riccati<NX, NU, S>,
    gx: &mut [SVector<f64, NX>],
    gu: &mut [SVector<f64, NU>],
    knots: &[Knot<NX, NU, NC>],
    x0: &InitialState<NX>,
    point: PointRef<'_, NX, NU, NC>,
    rhs: &Rhs<'_, NX, NU, NC>,
    out: StepMut<'_, NX, NU, NC>,
    mut kept: Option<(&mut [Rows<NX, NU, NC>], &mut [Rows<NX, NU, NC>])>,
) -> (f64, Ray) {
    let t_end = out.du.len();
    let fixed = matches!(x0, InitialState::Fixed(_));
    for t in 0..=t_end {
        let kn = &knots[t];
        let (bx, bu, bg) = blocks(kn, t, t_end, fixed);
        let (ix, iu, ig) = point.at(t);
        let (sx, su, sg) = split(&out.ds[t], &out.dlambda[t], &out.dsigma[t], &out.dnu[t]);
        let (rx, ru, rg) = split_residuals(&rhs.r_rows[t], &rhs.r_sigma[t]);
        let (cx, cu, cg) = rhs.comps(t);
        let hg = bg.rhs(&ig, &rg, &sg, cg);
        gx[t] = rhs.rx[t] + bx.rhs(&ix, &rx, &sx, cx) + kn.d.tr_mul(&hg);
        if t < t_end {
            gu[t] = rhs.ru[t] + bu.rhs(&iu, &ru, &su, cu) + kn.e.tr_mul(&hg);
        }
    }
    riccati.solve(knots, x0, gx, gu, rhs.r_dyn, out.dx, out.du, out.dpi);
    let mut alpha = 1.0;
    let mut ray = Ray::default();
    for t in 0..=t_end {
        let kn = &knots[t];
        let (bx, bu, bg) = blocks(kn, t, t_end, fixed);
        let last = t == t_end;
        let dx = out.dx[t];
        let du = if last { SVector::zeros() } else { out.du[t] };
        let dg = general(kn, &dx, (!last).then_some(&du));
        let (ix, iu, ig) = point.at(t);
        let (rx, ru, rg) = split_residuals(&rhs.r_rows[t], &rhs.r_sigma[t]);
        let (cx, cu, cg) = rhs.comps(t);
        let (sx, su, sg) = split_mut(
            &mut out.ds[t],
            &mut out.dlambda[t],
            &mut out.dsigma[t],
            &mut out.dnu[t],
        );
        let (kx, ku, kg) = match kept.as_mut() {
            Some((k, ks)) => {
                let (k, ks) = (&mut k[t], &mut ks[t]);
                (
                    Some((&mut k.x, &mut ks.x)),
                    Some((&mut k.u, &mut ks.u)),
                    Some((&mut k.g, &mut ks.g)),
                )
            }
            None => (None, None, None),
        };
        bx.step(&dx, &ix, &rx, sx, cx, kx, &mut alpha, &mut ray);
        bu.step(&du, &iu, &ru, su, cu, ku, &mut alpha, &mut ray);
        bg.step(&dg, &ig, &rg, sg, cg, kg, &mut alpha, &mut ray);
        knot_ray(kn, &dx, &du, (!last).then(|| &rhs.r_dyn[t]), &mut ray);
    }
    (alpha, ray)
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
    /// `s lambda + ds_aff dlambda_aff - max(sigma mu, lambda s_min)` (the corrector, with
    /// `(sigma mu, s_min)`): each product aims at `sigma mu`, but no side's slack at less than
    /// `s_min` ([`SLACK_FLOOR`]).
    Corrector(f64, f64),
}

/// Where one block's complementarity right-hand sides come from: a [`Target`] (computed from
/// the iterate and, for the corrector, the predictor's step), or given side by side (the
/// residuals of the complementarity equations at a step, which a refinement pass solves for).
#[derive(Clone, Copy)]
enum Comp<'a, const N: usize> {
    Target(Target),
    Given {
        s: &'a Sides<N>,
        sigma: &'a Sides<N>,
    },
}

/// The largest residuals of a step's Newton equations, by kind: stationarity (of the states,
/// controls and soft violations), feasibility (dynamics, rows) and complementarity.
#[derive(Debug, Clone, Copy, Default)]
struct StepNorms {
    dual: f64,
    primal: f64,
    comp: f64,
}

impl StepNorms {
    /// The largest of the three relative to `accept`'s (at most 1: acceptable; NaN stays NaN).
    fn merit(&self, accept: &StepNorms) -> f64 {
        let parts = [
            self.dual / accept.dual,
            self.primal / accept.primal,
            self.comp / accept.comp,
        ];
        if parts.iter().any(|p| p.is_nan()) {
            return f64::NAN;
        }
        parts.into_iter().fold(0.0, f64::max)
    }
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
            Target::Corrector(sigma_mu, s_min) => s * l + ds * dl - sigma_mu.max(l * s_min),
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
                acc.lambda += l;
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
                    acc.lambda += nu;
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
    #[inline(always)]
    fn targets(
        &self,
        i: usize,
        upper: bool,
        it: &Iterate<'_, N>,
        st: &Iterate<'_, N>,
        comp: Comp<'_, N>,
    ) -> (f64, f64) {
        let target = match comp {
            // the two slacks of a row sum to its width at a feasible point: an equality's
            // (or a narrow row's) cannot both stay above the floor
            Comp::Target(Target::Corrector(sigma_mu, s_min)) => {
                Target::Corrector(sigma_mu, s_min.min(0.25 * (self.hi[i] - self.lo[i])))
            }
            Comp::Target(target) => target,
            Comp::Given { s, sigma } => {
                let rc_sigma = if self.soft(i) {
                    at(sigma, upper, i)
                } else {
                    0.0
                };
                return (at(s, upper, i), rc_sigma);
            }
        };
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
        comp: Comp<'_, N>,
    ) -> SVector<f64, N> {
        // the sides written out, as in `step`
        SVector::from_fn(|i, _| {
            self.rhs_side(i, false, it, res, st, comp) - self.rhs_side(i, true, it, res, st, comp)
        })
    }

    /// One side's `G` of [`Block::rhs`] (0 when unbounded).
    #[inline(always)]
    fn rhs_side(
        &self,
        i: usize,
        upper: bool,
        it: &Iterate<'_, N>,
        res: &Residuals<'_, N>,
        st: &Iterate<'_, N>,
        comp: Comp<'_, N>,
    ) -> f64 {
        if self.bound(upper, i).is_none() {
            return 0.0;
        }
        let (rc_s, rc_sigma) = self.targets(i, upper, it, st, comp);
        let soft = self.soft_side(i, upper, it, at(res.r_sigma, upper, i), rc_sigma);
        let (s, l, r) = (at(it.s, upper, i), at(it.l, upper, i), at(res.r, upper, i));
        eliminate(s, l, r, rc_s, soft).1
    }

    /// The slack, multiplier and soft-violation steps from the rows' step `dv = C dz`; the
    /// largest step in `(0, 1]` keeping them nonnegative goes into `alpha`; the dual-ray
    /// test's cone violation into `cone`, the soft violations' cost slope into `slope` and
    /// their size into `norm`. With `kept`, each side's complementarity targets are written
    /// there (the corrector's, which read the predictor's step that this pass overwrites; the
    /// refinement's residuals need them).
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        dv: &SVector<f64, N>,
        it: &Iterate<'_, N>,
        res: &Residuals<'_, N>,
        st: IterateMut<'_, N>,
        comp: Comp<'_, N>,
        mut kept: Option<(&mut Sides<N>, &mut Sides<N>)>,
        alpha: &mut f64,
        ray: &mut Ray,
    ) {
        let mut st = st;
        // the two sides written out, so that `upper` is a constant in each (the loop over
        // `SIDES` was not unrolled once the body grew, and every `at` became a branch)
        for i in 0..N {
            let d = dv[i];
            self.step_side(i, false, d, it, res, &mut st, comp, &mut kept, alpha, ray);
            self.step_side(i, true, -d, it, res, &mut st, comp, &mut kept, alpha, ray);
        }
    }

    /// [`Block::step`] of one side, `dd` the step of its distance.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn step_side(
        &self,
        i: usize,
        upper: bool,
        dd: f64,
        it: &Iterate<'_, N>,
        res: &Residuals<'_, N>,
        st: &mut IterateMut<'_, N>,
        comp: Comp<'_, N>,
        kept: &mut Option<(&mut Sides<N>, &mut Sides<N>)>,
        alpha: &mut f64,
        ray: &mut Ray,
    ) {
        if self.bound(upper, i).is_none() {
            // zero, not stale from a problem where this side was bounded: the refinement's
            // residual sums the multipliers' steps of every side
            *at_mut(st.s, upper, i) = 0.0;
            *at_mut(st.l, upper, i) = 0.0;
            *at_mut(st.sigma, upper, i) = 0.0;
            *at_mut(st.nu, upper, i) = 0.0;
            return;
        }
        let (rc_s, rc_sigma) = self.targets(i, upper, it, &st.view(), comp);
        if let Some((ks, ksigma)) = kept.as_mut() {
            *at_mut(ks, upper, i) = rc_s;
            *at_mut(ksigma, upper, i) = rc_sigma;
        }
        let (s, l, r) = (at(it.s, upper, i), at(it.l, upper, i), at(res.r, upper, i));
        let mut dsigma = 0.0;
        if let Some(soft) = self.soft_side(i, upper, it, at(res.r_sigma, upper, i), rc_sigma) {
            let (sigma, nu, _, b) = soft;
            let (_, _, w, d) = eliminate(s, l, r, rc_s, Some(soft));
            let a = (rc_s + l * r) / s;
            dsigma = -(b + a + w * dd) / d;
            let dnu = -(rc_sigma + nu * dsigma) / sigma;
            *at_mut(st.sigma, upper, i) = dsigma;
            *at_mut(st.nu, upper, i) = dnu;
            // as `side_limits` does from the stored steps (here from the values at hand:
            // this is the hot loop)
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

    /// One side's share of the step length and of the dual-ray test (see [`Block::step`]),
    /// from its step `dd` of the distance and the stored side steps.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn side_limits(
        &self,
        i: usize,
        upper: bool,
        dd: f64,
        it: &Iterate<'_, N>,
        st: &Iterate<'_, N>,
        alpha: &mut f64,
        ray: &mut Ray,
    ) {
        let mut dsigma = 0.0;
        if self.soft(i) {
            dsigma = at(st.sigma, upper, i);
            bound_step(at(it.sigma, upper, i), dsigma, alpha);
            bound_step(at(it.nu, upper, i), at(st.nu, upper, i), alpha);
            ray.cone = ray.cone.max(-dsigma);
            ray.slope += self.l1[i] * dsigma;
            ray.curvature = ray.curvature.max((self.l2[i] * dsigma).abs());
            ray.norm = ray.norm.max(dsigma.abs());
        }
        bound_step(at(it.s, upper, i), at(st.s, upper, i), alpha);
        bound_step(at(it.l, upper, i), at(st.l, upper, i), alpha);
        ray.cone = ray.cone.max(-(dd + dsigma));
    }

    /// [`Block::side_limits`] of every bounded side: the step length and the ray test of a
    /// step changed after [`Block::step`] wrote it (by refinement).
    fn limits(
        &self,
        dv: &SVector<f64, N>,
        it: &Iterate<'_, N>,
        st: &Iterate<'_, N>,
        alpha: &mut f64,
        ray: &mut Ray,
    ) {
        for i in 0..N {
            for (upper, sign) in SIDES {
                if self.bound(upper, i).is_some() {
                    self.side_limits(i, upper, sign * dv[i], it, st, alpha, ray);
                }
            }
        }
    }

    /// The residuals of the per-side Newton equations at the step `st` (rows' step `dv`):
    /// of the row `dd + dsigma - ds + r`, of the soft violation's stationarity
    /// `l2 dsigma - dlambda - dnu + r_sigma`, of the complementarities `lambda ds + s dlambda
    /// + rc_s` and `nu dsigma + sigma dnu + rc_sigma` (`rc` the targets the step was solved
    /// for, `kept` by [`Block::step`]). Written to `e` (residuals of the rows, of the soft
    /// stationarity) and `ec` (of the complementarities); their largest into `acc`.
    #[allow(clippy::too_many_arguments)]
    fn step_residual(
        &self,
        dv: &SVector<f64, N>,
        it: &Iterate<'_, N>,
        res: &Residuals<'_, N>,
        st: &Iterate<'_, N>,
        rc: (&Sides<N>, &Sides<N>),
        e: (&mut Sides<N>, &mut Sides<N>),
        ec: (&mut Sides<N>, &mut Sides<N>),
        acc: &mut StepNorms,
    ) {
        for i in 0..N {
            let soft = self.soft(i);
            for (upper, sign) in SIDES {
                let out = (
                    at_mut(e.0, upper, i),
                    at_mut(e.1, upper, i),
                    at_mut(ec.0, upper, i),
                    at_mut(ec.1, upper, i),
                );
                if self.bound(upper, i).is_none() {
                    (*out.0, *out.1, *out.2, *out.3) = (0.0, 0.0, 0.0, 0.0);
                    continue;
                }
                let (s, l) = (at(it.s, upper, i), at(it.l, upper, i));
                let (ds, dl) = (at(st.s, upper, i), at(st.l, upper, i));
                let dsigma = if soft { at(st.sigma, upper, i) } else { 0.0 };
                *out.0 = sign * dv[i] + dsigma - ds + at(res.r, upper, i);
                *out.2 = l * ds + s * dl + at(rc.0, upper, i);
                acc.primal = acc.primal.max(out.0.abs());
                acc.comp = acc.comp.max(out.2.abs());
                if soft {
                    let (sigma, nu) = (at(it.sigma, upper, i), at(it.nu, upper, i));
                    let dnu = at(st.nu, upper, i);
                    *out.1 = self.l2[i] * dsigma - dl - dnu + at(res.r_sigma, upper, i);
                    *out.3 = nu * dsigma + sigma * dnu + at(rc.1, upper, i);
                    acc.dual = acc.dual.max(out.1.abs());
                    acc.comp = acc.comp.max(out.3.abs());
                } else {
                    (*out.1, *out.3) = (0.0, 0.0);
                }
            }
        }
    }

    /// Adds `scale` times the correction `c` to the step `st` on the bounded sides.
    fn add(&self, st: IterateMut<'_, N>, c: &Iterate<'_, N>, scale: f64) {
        for i in 0..N {
            for (upper, _) in SIDES {
                if self.bound(upper, i).is_none() {
                    continue;
                }
                *at_mut(st.s, upper, i) += scale * at(c.s, upper, i);
                *at_mut(st.l, upper, i) += scale * at(c.l, upper, i);
                if self.soft(i) {
                    *at_mut(st.sigma, upper, i) += scale * at(c.sigma, upper, i);
                    *at_mut(st.nu, upper, i) += scale * at(c.nu, upper, i);
                }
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

impl Ray {
    /// `(residual, slope)` of the dual-ray test, divided by the step's size (`None` for a
    /// zero step).
    fn test(&self) -> Option<(f64, f64)> {
        (self.norm > 0.0).then(|| {
            (
                self.curvature.max(self.cone) / self.norm,
                self.slope / self.norm,
            )
        })
    }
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

/// The corrector aims no side's slack below this many roundings of the rows' values (`eps`
/// times the primal scale; the product `s lambda` of an active side at `lambda s_min` rather
/// than the floor). Aiming each product at the same `mu` puts the slack of a side with a large
/// multiplier at `mu / lambda`: on the seeded nx = 12 problems at tolerances of 1e-12 the
/// terminal box's multipliers near 40 put slacks at 1e-17, under the rounding of the row, and
/// barrier weights `lambda / s` at 1e18, where the Riccati factor has lost everything below
/// `eps` of them and no refinement converges; with the slack at `50 eps` the weights stay
/// near 1e15, where two or three rounds of refinement take the step's residual to 1e-14.
const SLACK_FLOOR: f64 = 50.0;

/// The largest regularisation a failed factorisation is retried with, times the dual scale
/// (data) and times the largest barrier weight (rounding): beyond both, `Q_uu` is taken to be
/// indefinite in fact ([`Status::NotConvex`]). An active row's weight `lambda / s` grows like
/// `1 / mu`, and `P_t = Q_xx - K' Q_uu K` is then a difference of entries of that size, whose
/// rounding (a few `1e-16` of them) can cost the next `Q_uu` its definiteness: the seeded
/// `T = 100` problem failed so at a gap of `1e-9`, with weights near `1e16`.
const MAX_REGULARIZATION: f64 = 1e-6;

/// The refinement's aim for a step's residuals, as a fraction of the tolerances: a full step
/// leaves the next iterate's dual residual at the step's, so a tenth of the tolerance keeps
/// the rounding of the solve out of the way of the stopping test.
const REFINE_FRACTION: f64 = 0.1;

/// The bound on the Newton solve's rounding that decides whether its residual is worth
/// computing: this times `eps * (largest barrier weight) * |step|_inf` (the Riccati
/// recursion's `P` carries the weights, and `dpi = P dx + p` rounds at `eps |P| |dx|`). The
/// bound itself is pessimistic, the steps of the heavily weighted rows being small: on the
/// seeded nx = 12 problems the residuals measured 1e-5 to 1e-2 of it (one iteration 8e-3), so
/// a hundredth of it still errs towards computing.
const ROUNDING_GROWTH: f64 = 0.01;

/// `mu` within this factor of its floor ([`TARGET_FLOOR`]) is at the floor: the stall test's
/// phase, where the complementarity has nothing left to gain.
const STALL_BAND: f64 = 20.0;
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
    /// The sum of the rows' multipliers (and of the soft violations').
    lambda: f64,
}

impl Totals {
    /// The mean complementarity `s'lambda / m` (0 without bounded sides).
    fn mu(&self) -> f64 {
        if self.rows > 0 {
            self.comp / self.rows as f64
        } else {
            0.0
        }
    }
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
            refine: Refinement::new(n),
            best: Point::new(n),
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
        let mut refinements = 0;
        // the best iterate since mu reached its floor: (merit, iteration), and the iterations
        // since it last improved
        let mut best: Option<(f64, usize)> = None;
        let mut since_best = 0;
        loop {
            let tot = self.residuals(knots, x0);
            let mu = tot.mu();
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
                    refinements,
                });
            }
            let dual_scale = scales.dual.max(tot.gradient).max(tot.certificate);
            // how far the stopping test is, by its slowest part (at most 1: solved)
            let merit = (tot.primal / (options.tol_primal * scales.primal))
                .max(tot.dual / (options.tol_dual * dual_scale))
                .max(tot.comp / (options.tol_gap * tot.cost.abs().max(1.0)));
            if merit <= 1.0 {
                return Ok(report(Status::Solved));
            }
            if tot.y > 0.0 {
                let residual = tot.certificate / tot.y;
                let farkas = tot.farkas / tot.y;
                if residual <= options.tol_infeasible && farkas <= -options.tol_infeasible {
                    return Ok(report(Status::PrimalInfeasible { residual, farkas }));
                }
            }
            let floor = if tot.rows > 0 {
                TARGET_FLOOR * options.tol_gap * tot.cost.abs().max(1.0) / tot.rows as f64
            } else {
                0.0
            };
            // once mu sits at its floor only rounding is left between the iterate and the
            // tolerances: if the merit stops improving the solve has stalled, and the best
            // iterate of this phase, not the last, is the answer
            if tot.rows > 0 && mu <= STALL_BAND * floor {
                match best {
                    Some((m, _)) if merit >= m => since_best += 1,
                    _ => {
                        self.keep_best();
                        best = Some((merit, iteration));
                        since_best = 0;
                    }
                }
            }
            let stalled = since_best >= options.stall_iterations;
            if stalled || iteration == options.max_iterations {
                let status = match best {
                    Some((_, at)) if stalled => Status::Stalled { iteration: at },
                    _ => Status::IterationLimit,
                };
                return Ok(match best {
                    Some((m, _)) if m < merit => {
                        self.restore_best();
                        let tot = self.residuals(knots, x0);
                        Report {
                            status,
                            iterations: iteration,
                            cost: tot.cost,
                            primal: tot.primal,
                            dual: tot.dual,
                            mu: tot.mu(),
                        }
                    }
                    _ => report(status),
                });
            }

            // the Newton matrix, factorised once
            let mut max_weight = 0.0f64;
            for t in 0..=t_end {
                let (bx, bu, bg) = blocks(&knots[t], t, t_end, fixed);
                let (ix, iu, ig) = self.iterate(t);
                let w = Weights {
                    x: bx.weights(&ix),
                    u: bu.weights(&iu),
                    g: bg.weights(&ig),
                };
                max_weight = max_weight.max(w.x.amax().max(w.u.amax()).max(w.g.amax()));
                self.weights[t] = w;
            }
            // near the boundary the barrier weights span many orders of magnitude and rounding
            // can cost `Q_uu` its definiteness; more regularisation changes the Newton matrix
            // only, not the point it converges to
            let mut reg = options.regularization;
            while let Err(knot) = self.riccati.factor(knots, &self.weights, x0, reg) {
                let cap = (MAX_REGULARIZATION * scales.dual)
                    .max(MAX_REGULARIZATION_PER_WEIGHT * max_weight);
                if reg >= cap {
                    return Ok(report(Status::NotConvex { knot }));
                }
                reg = (reg * 100.0).max(1e-10 * scales.dual).min(cap);
            }

            // predictor, then corrector with the same factor
            let (alpha_aff, ray_aff) = self.newton_step(knots, x0, Target::Affine, false);
            refinements = 0;
            let (alpha, sigma, ray) = if tot.rows > 0 {
                let mut comp_aff = 0.0;
                for t in 0..=t_end {
                    let (bx, bu, bg) = blocks(&knots[t], t, t_end, fixed);
                    let (ix, iu, ig) = self.iterate(t);
                    let (sx, su, sg) = self.steps(t);
                    comp_aff += bx.complementarity(&ix, &sx, alpha_aff)
                        + bu.complementarity(&iu, &su, alpha_aff)
                        + bg.complementarity(&ig, &sg, alpha_aff);
                }
                let mu_aff = comp_aff / tot.rows as f64;
                let ratio = (mu_aff / mu).clamp(0.0, 1.0);
                let sigma = ratio * ratio * ratio;
                let target = (sigma * mu).max(floor);
                // the slacks' own floor: a few roundings of the rows' values, but all of them
                // together no more than a tenth of the gap the stopping test allows
                let s_min = (SLACK_FLOOR * f64::EPSILON * scales.primal)
                    .min(0.1 * options.tol_gap * tot.cost.abs().max(1.0) / tot.lambda.max(1.0));
                let refine = options.refinement > 0;
                let (mut alpha_max, mut ray) =
                    self.newton_step(knots, x0, Target::Corrector(target, s_min), refine);
                // what the step's own residual must be below for the next iterate to be no
                // worse for it than the tolerances (or than a thousandth of this iterate's
                // residuals, which a step cannot lower by more: HPIPM's rule)
                let accept = StepNorms {
                    dual: (REFINE_FRACTION * options.tol_dual * dual_scale).max(1e-3 * tot.dual),
                    primal: (REFINE_FRACTION * options.tol_primal * scales.primal)
                        .max(1e-3 * tot.primal),
                    comp: (REFINE_FRACTION * floor).max(1e-3 * mu),
                };
                // the solve's rounding grows with the barrier weights times the step: while
                // that bound is below what is acceptable the residual is not even computed
                let rounding = ROUNDING_GROWTH * f64::EPSILON * max_weight * ray.norm;
                if refine && rounding > accept.dual.min(accept.primal) {
                    let (rounds, changed) = self.refine(knots, x0, &accept, options.refinement);
                    refinements = rounds;
                    if let Some((a, r)) = changed {
                        (alpha_max, ray) = (a, r);
                    }
                }
                // nearly the whole step to the boundary once mu is small
                let tau = options.fraction_to_boundary.max(1.0 - mu).min(1.0 - 1e-8);
                ((tau * alpha_max).min(1.0), sigma, ray)
            } else {
                (1.0, 0.0, ray_aff)
            };
            if let Some((residual, slope)) = ray.test()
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
                let (bx, bu, bg) = blocks(&knots[t], t, t_end, fixed);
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
            let (bx, bu, bg) = blocks(&knots[t], t, t_end, fixed);
            let x = self.xs[t];
            let u = if t < t_end {
                self.us[t]
            } else {
                SVector::zeros()
            };
            let g = general(&knots[t], &x, (t < t_end).then_some(&u));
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
            let (bx, bu, bg) = blocks(kn, t, t_end, fixed);
            let x = self.xs[t];
            let last = t == t_end;
            let u = if last { SVector::zeros() } else { self.us[t] };
            let g = general(kn, &x, (!last).then_some(&u));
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
    /// variable, the largest feasible step length, and the dual-ray test's sums; with `keep`,
    /// the complementarity targets are kept for [`Qp::refine`].
    fn newton_step(
        &mut self,
        knots: &[Knot<NX, NU, NC>],
        x0: &InitialState<NX>,
        target: Target,
        keep: bool,
    ) -> (f64, Ray) {
        let rhs = Rhs {
            rx: &self.rx,
            ru: &self.ru,
            r_dyn: &self.r_dyn,
            r_rows: &self.r_rows,
            r_sigma: &self.r_sigma,
            comp: None,
            target,
        };
        let point = PointRef {
            slack: &self.slack,
            lambda: &self.lambda,
            sigma: &self.sigma,
            nu: &self.nu,
        };
        let out = StepMut {
            dx: &mut self.dx,
            du: &mut self.du,
            dpi: &mut self.dpi,
            ds: &mut self.ds,
            dlambda: &mut self.dlambda,
            dsigma: &mut self.dsigma,
            dnu: &mut self.dnu,
        };
        let kept = keep.then_some((&mut *self.refine.rc_s, &mut *self.refine.rc_sigma));
        solve_step(
            &mut self.riccati,
            &mut self.gx,
            &mut self.gu,
            knots,
            x0,
            point,
            &rhs,
            out,
            kept,
        )
    }

    /// The residuals of the Newton equations at the step in the workspace (`dx` .. `dnu`),
    /// from the unfactorised data (HPIPM's `res_compute_lin`): the states' and controls'
    /// stationarity with the multipliers' steps as the step has them (not as the condensed
    /// system eliminated them), the dynamics, and per side the row, the soft stationarity and
    /// the complementarities (targets `kept` by the corrector). Into the refinement's
    /// buffers; returns their largest.
    fn step_residual(&mut self, knots: &[Knot<NX, NU, NC>], x0: &InitialState<NX>) -> StepNorms {
        let t_end = self.horizon();
        let fixed = matches!(x0, InitialState::Fixed(_));
        let mut acc = StepNorms::default();
        let r = &mut self.refine;
        for t in 0..=t_end {
            let kn = &knots[t];
            let (bx, bu, bg) = blocks(kn, t, t_end, fixed);
            let last = t == t_end;
            let dx = self.dx[t];
            let du = if last { SVector::zeros() } else { self.du[t] };
            let dl = &self.dlambda[t];
            let dl_g = dl.g.upper - dl.g.lower;
            r.e_x[t] = if t > 0 || !fixed {
                let mut ex = kn.lxx * dx + kn.lux.tr_mul(&du) + (dl.x.upper - dl.x.lower)
                    - self.dpi[t]
                    + kn.d.tr_mul(&dl_g)
                    + self.rx[t];
                if !last {
                    ex += kn.a.tr_mul(&self.dpi[t + 1]);
                }
                acc.dual = acc.dual.max(ex.amax());
                ex
            } else {
                SVector::zeros()
            };
            if !last {
                let eu = kn.lux * dx
                    + kn.luu * du
                    + kn.b.tr_mul(&self.dpi[t + 1])
                    + (dl.u.upper - dl.u.lower)
                    + kn.e.tr_mul(&dl_g)
                    + self.ru[t];
                let ed = kn.a * dx + kn.b * du + self.r_dyn[t] - self.dx[t + 1];
                acc.dual = acc.dual.max(eu.amax());
                acc.primal = acc.primal.max(ed.amax());
                r.e_u[t] = eu;
                r.e_dyn[t] = ed;
            }
            let dg = general(kn, &dx, (!last).then_some(&du));
            let (ix, iu, ig) = split(&self.slack[t], &self.lambda[t], &self.sigma[t], &self.nu[t]);
            let (rx, ru, rg) = split_residuals(&self.r_rows[t], &self.r_sigma[t]);
            let (sx, su, sg) = split(&self.ds[t], &self.dlambda[t], &self.dsigma[t], &self.dnu[t]);
            let (k, ks) = (&r.rc_s[t], &r.rc_sigma[t]);
            let (e, es) = (&mut r.e_rows[t], &mut r.e_sigma[t]);
            let (c, cs) = (&mut r.e_comp[t], &mut r.e_comp_sigma[t]);
            bx.step_residual(
                &dx,
                &ix,
                &rx,
                &sx,
                (&k.x, &ks.x),
                (&mut e.x, &mut es.x),
                (&mut c.x, &mut cs.x),
                &mut acc,
            );
            bu.step_residual(
                &du,
                &iu,
                &ru,
                &su,
                (&k.u, &ks.u),
                (&mut e.u, &mut es.u),
                (&mut c.u, &mut cs.u),
                &mut acc,
            );
            bg.step_residual(
                &dg,
                &ig,
                &rg,
                &sg,
                (&k.g, &ks.g),
                (&mut e.g, &mut es.g),
                (&mut c.g, &mut cs.g),
                &mut acc,
            );
        }
        acc
    }

    /// Solves the factorised system for the step's residuals ([`Qp::step_residual`]) into the
    /// refinement's correction; `false` if the correction is not finite.
    fn correction(&mut self, knots: &[Knot<NX, NU, NC>], x0: &InitialState<NX>) -> bool {
        let point = PointRef {
            slack: &self.slack,
            lambda: &self.lambda,
            sigma: &self.sigma,
            nu: &self.nu,
        };
        let Refinement {
            e_x,
            e_u,
            e_dyn,
            e_rows,
            e_sigma,
            e_comp,
            e_comp_sigma,
            correction: c,
            ..
        } = &mut self.refine;
        let rhs = Rhs {
            rx: e_x,
            ru: e_u,
            r_dyn: e_dyn,
            r_rows: e_rows,
            r_sigma: e_sigma,
            comp: Some((e_comp, e_comp_sigma)),
            target: Target::Affine,
        };
        let out = StepMut {
            dx: &mut c.xs,
            du: &mut c.us,
            dpi: &mut c.pis,
            ds: &mut c.slack,
            dlambda: &mut c.lambda,
            dsigma: &mut c.sigma,
            dnu: &mut c.nu,
        };
        solve_step(
            &mut self.riccati,
            &mut self.gx,
            &mut self.gu,
            knots,
            x0,
            point,
            &rhs,
            out,
            None,
        );
        let rows = |r: &Rows<NX, NU, NC>| {
            [r.x.lower.amax(), r.x.upper.amax(), r.u.lower.amax()]
                .into_iter()
                .chain([r.u.upper.amax(), r.g.lower.amax(), r.g.upper.amax()])
                .fold(0.0, f64::max)
        };
        let mut size = 0.0f64;
        for v in c.xs.iter().chain(c.pis.iter()) {
            size = size.max(v.amax());
        }
        for v in c.us.iter() {
            size = size.max(v.amax());
        }
        for buf in [&c.slack, &c.lambda, &c.sigma, &c.nu] {
            for r in buf.iter() {
                size = size.max(rows(r));
            }
        }
        size.is_finite()
    }

    /// Adds `scale` times the refinement's correction to the step.
    fn apply_correction(&mut self, knots: &[Knot<NX, NU, NC>], x0: &InitialState<NX>, scale: f64) {
        let t_end = self.horizon();
        let fixed = matches!(x0, InitialState::Fixed(_));
        let c = &self.refine.correction;
        for t in 0..=t_end {
            self.dx[t] += scale * c.xs[t];
            self.dpi[t] += scale * c.pis[t];
            if t < t_end {
                self.du[t] += scale * c.us[t];
            }
            let (bx, bu, bg) = blocks(&knots[t], t, t_end, fixed);
            let (sx, su, sg) = split_mut(
                &mut self.ds[t],
                &mut self.dlambda[t],
                &mut self.dsigma[t],
                &mut self.dnu[t],
            );
            let (cx, cu, cg) = split(&c.slack[t], &c.lambda[t], &c.sigma[t], &c.nu[t]);
            bx.add(sx, &cx, scale);
            bu.add(su, &cu, scale);
            bg.add(sg, &cg, scale);
        }
    }

    /// The largest feasible step length and the dual-ray test's sums of the step in the
    /// workspace ([`solve_step`]'s, after the refinement changed the step).
    fn limits(&self, knots: &[Knot<NX, NU, NC>], x0: &InitialState<NX>) -> (f64, Ray) {
        let t_end = self.horizon();
        let fixed = matches!(x0, InitialState::Fixed(_));
        let mut alpha = 1.0;
        let mut ray = Ray::default();
        for t in 0..=t_end {
            let kn = &knots[t];
            let (bx, bu, bg) = blocks(kn, t, t_end, fixed);
            let last = t == t_end;
            let dx = self.dx[t];
            let du = if last { SVector::zeros() } else { self.du[t] };
            let dg = general(kn, &dx, (!last).then_some(&du));
            let (ix, iu, ig) = self.iterate(t);
            let (sx, su, sg) = self.steps(t);
            bx.limits(&dx, &ix, &sx, &mut alpha, &mut ray);
            bu.limits(&du, &iu, &su, &mut alpha, &mut ray);
            bg.limits(&dg, &ig, &sg, &mut alpha, &mut ray);
            knot_ray(kn, &dx, &du, (!last).then(|| &self.r_dyn[t]), &mut ray);
        }
        (alpha, ray)
    }

    /// Iterative refinement of the corrector step (HPIPM's `itref`): the residual of its
    /// Newton equations from the unfactorised data, solved for with the same factor and the
    /// correction added, up to `rounds` times while the residual is above `accept` and falls
    /// (a correction that does not lower it is taken back). Returns the rounds kept and,
    /// when the step changed, its new step length and ray sums.
    fn refine(
        &mut self,
        knots: &[Knot<NX, NU, NC>],
        x0: &InitialState<NX>,
        accept: &StepNorms,
        rounds: usize,
    ) -> (usize, Option<(f64, Ray)>) {
        let mut merit = self.step_residual(knots, x0).merit(accept);
        let mut kept = 0;
        let mut changed = false;
        while kept < rounds && merit > 1.0 {
            if !self.correction(knots, x0) {
                break;
            }
            self.apply_correction(knots, x0, 1.0);
            changed = true;
            let next = self.step_residual(knots, x0).merit(accept);
            // NaN (a residual that overflowed) counts as no better
            if next.is_nan() || next >= merit {
                self.apply_correction(knots, x0, -1.0);
                break;
            }
            merit = next;
            kept += 1;
        }
        (kept, changed.then(|| self.limits(knots, x0)))
    }

    /// Copies the iterate into `best`.
    fn keep_best(&mut self) {
        self.best.xs.copy_from_slice(&self.xs);
        self.best.us.copy_from_slice(&self.us);
        self.best.pis.copy_from_slice(&self.pis);
        self.best.slack.copy_from_slice(&self.slack);
        self.best.lambda.copy_from_slice(&self.lambda);
        self.best.sigma.copy_from_slice(&self.sigma);
        self.best.nu.copy_from_slice(&self.nu);
    }

    /// Makes `best` the iterate again.
    fn restore_best(&mut self) {
        self.xs.copy_from_slice(&self.best.xs);
        self.us.copy_from_slice(&self.best.us);
        self.pis.copy_from_slice(&self.best.pis);
        self.slack.copy_from_slice(&self.best.slack);
        self.lambda.copy_from_slice(&self.best.lambda);
        self.sigma.copy_from_slice(&self.best.sigma);
        self.nu.copy_from_slice(&self.best.nu);
    }
}
