//! The primal-dual interior-point method (Mehrotra's predictor-corrector) on an [`OcpQp`],
//! with the workspace [`Qp`] that holds the iterate, the residuals and the Riccati factor.
//!
//! Every bounded side of a row `v = C z` (a state, a control or a general row `D x + E u`)
//! gets a slack and a multiplier, `v - lower = s_lower >= 0`, `upper - v = s_upper >= 0`,
//! `lambda >= 0`; unbounded sides are skipped. One iteration: the residuals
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
use super::problem::{InitialState, Knot, OcpQp};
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
    /// The step of the slacks and multipliers (the predictor's until the corrector's).
    ds: S::Buf<Rows<NX, NU, NC>>,
    dlambda: S::Buf<Rows<NX, NU, NC>>,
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
/// bounds `lo`, `hi` (a side is bounded when finite).
struct Block<const N: usize> {
    lo: SVector<f64, N>,
    hi: SVector<f64, N>,
}

impl<const N: usize> Block<N> {
    /// No bounds.
    fn free() -> Self {
        Self {
            lo: SVector::repeat(f64::NEG_INFINITY),
            hi: SVector::repeat(f64::INFINITY),
        }
    }

    /// The complementarity right-hand side of one side.
    #[inline]
    fn rc(s: f64, l: f64, ds: f64, dl: f64, target: Target) -> f64 {
        match target {
            Target::Affine => s * l,
            Target::Corrector(sigma_mu) => s * l + ds * dl - sigma_mu,
        }
    }

    /// Slacks from the row values `v` (at least `floor`), multipliers `lambda0`.
    fn start(
        &self,
        v: &SVector<f64, N>,
        s: &mut Sides<N>,
        l: &mut Sides<N>,
        floor: f64,
        keep: bool,
    ) {
        for i in 0..N {
            if self.lo[i].is_finite() {
                if keep {
                    s.lower[i] = s.lower[i].max(floor);
                    l.lower[i] = l.lower[i].max(floor);
                } else {
                    s.lower[i] = (v[i] - self.lo[i]).max(1.0);
                    l.lower[i] = 1.0;
                }
            } else {
                s.lower[i] = 1.0;
                l.lower[i] = 0.0;
            }
            if self.hi[i].is_finite() {
                if keep {
                    s.upper[i] = s.upper[i].max(floor);
                    l.upper[i] = l.upper[i].max(floor);
                } else {
                    s.upper[i] = (self.hi[i] - v[i]).max(1.0);
                    l.upper[i] = 1.0;
                }
            } else {
                s.upper[i] = 1.0;
                l.upper[i] = 0.0;
            }
        }
    }

    /// The primal residuals at row values `v`; adds to the totals.
    fn residual(
        &self,
        v: &SVector<f64, N>,
        s: &Sides<N>,
        l: &Sides<N>,
        r: &mut Sides<N>,
        acc: &mut Totals,
    ) {
        for i in 0..N {
            if self.lo[i].is_finite() {
                r.lower[i] = v[i] - self.lo[i] - s.lower[i];
                acc.primal = acc.primal.max(r.lower[i].abs());
                acc.comp += s.lower[i] * l.lower[i];
                acc.rows += 1;
                acc.farkas -= l.lower[i] * self.lo[i];
                acc.y = acc.y.max(l.lower[i]);
            } else {
                r.lower[i] = 0.0;
            }
            if self.hi[i].is_finite() {
                r.upper[i] = self.hi[i] - v[i] - s.upper[i];
                acc.primal = acc.primal.max(r.upper[i].abs());
                acc.comp += s.upper[i] * l.upper[i];
                acc.rows += 1;
                acc.farkas += l.upper[i] * self.hi[i];
                acc.y = acc.y.max(l.upper[i]);
            } else {
                r.upper[i] = 0.0;
            }
        }
    }

    /// The barrier weights `lambda / s`.
    fn weights(&self, s: &Sides<N>, l: &Sides<N>) -> SVector<f64, N> {
        SVector::from_fn(|i, _| {
            let mut w = 0.0;
            if self.lo[i].is_finite() {
                w += l.lower[i] / s.lower[i];
            }
            if self.hi[i].is_finite() {
                w += l.upper[i] / s.upper[i];
            }
            w
        })
    }

    /// The rows' share of the Newton right-hand side (to be multiplied by `C'`).
    fn rhs(
        &self,
        s: &Sides<N>,
        l: &Sides<N>,
        r: &Sides<N>,
        ds: &Sides<N>,
        dl: &Sides<N>,
        target: Target,
    ) -> SVector<f64, N> {
        SVector::from_fn(|i, _| {
            let mut g = 0.0;
            if self.lo[i].is_finite() {
                let rc = Self::rc(s.lower[i], l.lower[i], ds.lower[i], dl.lower[i], target);
                g += (rc + l.lower[i] * r.lower[i]) / s.lower[i];
            }
            if self.hi[i].is_finite() {
                let rc = Self::rc(s.upper[i], l.upper[i], ds.upper[i], dl.upper[i], target);
                g -= (rc + l.upper[i] * r.upper[i]) / s.upper[i];
            }
            g
        })
    }

    /// The slack and multiplier steps from the rows' step `dv = C dz`; the largest step in
    /// `(0, 1]` keeping them nonnegative goes into `alpha`; the dual-ray test's cone
    /// violation into `cone`.
    fn step(
        &self,
        dv: &SVector<f64, N>,
        s: &Sides<N>,
        l: &Sides<N>,
        r: &Sides<N>,
        ds: &mut Sides<N>,
        dl: &mut Sides<N>,
        target: Target,
        alpha: &mut f64,
        cone: &mut f64,
    ) {
        for i in 0..N {
            if self.lo[i].is_finite() {
                let rc = Self::rc(s.lower[i], l.lower[i], ds.lower[i], dl.lower[i], target);
                ds.lower[i] = dv[i] + r.lower[i];
                dl.lower[i] = -(rc + l.lower[i] * ds.lower[i]) / s.lower[i];
                bound_step(s.lower[i], ds.lower[i], alpha);
                bound_step(l.lower[i], dl.lower[i], alpha);
                *cone = cone.max(-dv[i]);
            }
            if self.hi[i].is_finite() {
                let rc = Self::rc(s.upper[i], l.upper[i], ds.upper[i], dl.upper[i], target);
                ds.upper[i] = r.upper[i] - dv[i];
                dl.upper[i] = -(rc + l.upper[i] * ds.upper[i]) / s.upper[i];
                bound_step(s.upper[i], ds.upper[i], alpha);
                bound_step(l.upper[i], dl.upper[i], alpha);
                *cone = cone.max(dv[i]);
            }
        }
    }

    /// `sum (s + alpha ds)(lambda + alpha dlambda)` over the bounded sides.
    fn complementarity(
        &self,
        s: &Sides<N>,
        l: &Sides<N>,
        ds: &Sides<N>,
        dl: &Sides<N>,
        alpha: f64,
    ) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            if self.lo[i].is_finite() {
                sum += (s.lower[i] + alpha * ds.lower[i]) * (l.lower[i] + alpha * dl.lower[i]);
            }
            if self.hi[i].is_finite() {
                sum += (s.upper[i] + alpha * ds.upper[i]) * (l.upper[i] + alpha * dl.upper[i]);
            }
        }
        sum
    }

    /// Takes the step `alpha` on the bounded sides.
    fn update(&self, s: &mut Sides<N>, l: &mut Sides<N>, ds: &Sides<N>, dl: &Sides<N>, alpha: f64) {
        for i in 0..N {
            if self.lo[i].is_finite() {
                s.lower[i] += alpha * ds.lower[i];
                l.lower[i] += alpha * dl.lower[i];
            }
            if self.hi[i].is_finite() {
                s.upper[i] += alpha * ds.upper[i];
                l.upper[i] += alpha * dl.upper[i];
            }
        }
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
            ds: S::buffer(n + 1, rows),
            dlambda: S::buffer(n + 1, rows),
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
                let (s, l) = (&self.slack[t], &self.lambda[t]);
                self.weights[t] = Weights {
                    x: bx.weights(&s.x, &l.x),
                    u: bu.weights(&s.u, &l.u),
                    g: bg.weights(&s.g, &l.g),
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
                    let (s, l) = (&self.slack[t], &self.lambda[t]);
                    let (ds, dl) = (&self.ds[t], &self.dlambda[t]);
                    comp_aff += bx.complementarity(&s.x, &l.x, &ds.x, &dl.x, alpha_aff)
                        + bu.complementarity(&s.u, &l.u, &ds.u, &dl.u, alpha_aff)
                        + bg.complementarity(&s.g, &l.g, &ds.g, &dl.g, alpha_aff);
                }
                let mu_aff = comp_aff / tot.rows as f64;
                let ratio = (mu_aff / mu).clamp(0.0, 1.0);
                let sigma = ratio * ratio * ratio;
                let (alpha_max, ray) = self.newton_step(knots, x0, Target::Corrector(sigma * mu));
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
                let (s, l) = (&mut self.slack[t], &mut self.lambda[t]);
                let (ds, dl) = (&self.ds[t], &self.dlambda[t]);
                bx.update(&mut s.x, &mut l.x, &ds.x, &dl.x, alpha);
                bu.update(&mut s.u, &mut l.u, &ds.u, &dl.u, alpha);
                bg.update(&mut s.g, &mut l.g, &ds.g, &dl.g, alpha);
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
            Block {
                lo: knot.x_lower,
                hi: knot.x_upper,
            }
        };
        let bu = if t == t_end {
            Block::free()
        } else {
            Block {
                lo: knot.u_lower,
                hi: knot.u_upper,
            }
        };
        let bg = Block {
            lo: knot.g_lower,
            hi: knot.g_upper,
        };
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
            let (s, l) = (&mut self.slack[t], &mut self.lambda[t]);
            bx.start(&x, &mut s.x, &mut l.x, floor, keep);
            bu.start(&u, &mut s.u, &mut l.u, floor, keep);
            bg.start(&g, &mut s.g, &mut l.g, floor, keep);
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
            let (s, l) = (&self.slack[t], &self.lambda[t]);
            let r = &mut self.r_rows[t];
            bx.residual(&x, &s.x, &l.x, &mut r.x, &mut tot);
            bu.residual(&u, &s.u, &l.u, &mut r.u, &mut tot);
            bg.residual(&g, &s.g, &l.g, &mut r.g, &mut tot);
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
            let (s, l, r) = (&self.slack[t], &self.lambda[t], &self.r_rows[t]);
            let (ds, dl) = (&self.ds[t], &self.dlambda[t]);
            let hg = bg.rhs(&s.g, &l.g, &r.g, &ds.g, &dl.g, target);
            self.gx[t] =
                self.rx[t] + bx.rhs(&s.x, &l.x, &r.x, &ds.x, &dl.x, target) + kn.d.tr_mul(&hg);
            if t < t_end {
                self.gu[t] =
                    self.ru[t] + bu.rhs(&s.u, &l.u, &r.u, &ds.u, &dl.u, target) + kn.e.tr_mul(&hg);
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
        let (mut cone, mut hd, mut slope, mut norm) = (0.0f64, 0.0f64, 0.0, 0.0f64);
        for t in 0..=t_end {
            let kn = &knots[t];
            let (bx, bu, bg) = Self::blocks(kn, t, t_end, fixed);
            let last = t == t_end;
            let dx = self.dx[t];
            let du = if last { SVector::zeros() } else { self.du[t] };
            let dg = Self::general(kn, &dx, (!last).then_some(&du));
            let (s, l, r) = (&self.slack[t], &self.lambda[t], &self.r_rows[t]);
            let (ds, dl) = (&mut self.ds[t], &mut self.dlambda[t]);
            bx.step(
                &dx, &s.x, &l.x, &r.x, &mut ds.x, &mut dl.x, target, &mut alpha, &mut cone,
            );
            bu.step(
                &du, &s.u, &l.u, &r.u, &mut ds.u, &mut dl.u, target, &mut alpha, &mut cone,
            );
            bg.step(
                &dg, &s.g, &l.g, &r.g, &mut ds.g, &mut dl.g, target, &mut alpha, &mut cone,
            );
            hd = hd.max((kn.lxx * dx + kn.lux.tr_mul(&du)).amax());
            slope += kn.lx.dot(&dx);
            norm = norm.max(dx.amax());
            if !last {
                hd = hd.max((kn.lux * dx + kn.luu * du).amax());
                slope += kn.lu.dot(&du);
                norm = norm.max(du.amax());
                // the step meets A dx + B du - dx+ = -r_dyn exactly (the forward pass)
                hd = hd.max(self.r_dyn[t].amax());
            }
        }
        let ray = (norm > 0.0).then(|| (hd.max(cone) / norm, slope / norm));
        (alpha, ray)
    }
}
