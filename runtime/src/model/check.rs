//! A finite-difference checker for hand-written derivatives: it tells a user whether the
//! Jacobians and Hessians of their [`Dynamics`], [`StageCost`] or [`TerminalCost`]
//! implementation (and the Jacobians of a [`StageConstraint`] or [`TerminalConstraint`]) agree
//! with central differences of the values, and if not, which block and which entry is wrong.
//!
//! First derivatives are compared with central differences of the function values; second
//! derivatives with central differences of the implementation's own first derivatives (so a
//! Hessian is checked against the gradient the same implementation returns, and a wrong
//! gradient shows up in its own block first).
//!
//! The error of an entry is `|given - differenced| / max(block, floor * values)`, where `block`
//! is the largest magnitude in the block (given or differenced) and `values` the largest
//! magnitude of the differenced function's values: relative to the block, except for a block
//! much smaller than the function it comes from, where the rounding error of the differences
//! (about `eps |f| / h`) would dominate and the error is taken relative to `floor * |f|`.
//! Central differences with the default step are accurate to about `1e-10` relative on smooth
//! functions of moderate curvature, and a block below the floor carries at most about
//! `eps / (step floor)` = 4e-8 of rounding, so a tolerance of `1e-6` separates rounding from
//! mistakes. That bound is what the small blocks need: the `d2/du2` block of an RK step is
//! `O(dt^2)` against `O(dt)` for the `fu' lambda` it is differenced from (1e-8 against 1e-2 on
//! the 2-link arm), and with the earlier floor of `1e-4` its rounding reached 2.4e-7.
//!
//! ```
//! use costate::model::{LinearDynamics, check};
//! use nalgebra::{matrix, vector};
//!
//! let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.0; 0.1]);
//! let report = check::dynamics(&m, &vector![0.3, -1.0], &vector![2.0], &Default::default())
//!     .unwrap();
//! assert!(report.ensure(1e-8).is_ok());
//! ```

use core::fmt;

use nalgebra::{SMatrix, SVector};

use super::ode::{Ode, ParametricOde, SecondOrderOde};
use super::{
    Dynamics, Parameters, ParametricDynamics, SecondOrderDynamics, StageConstraint, StageCost,
    StageDerivatives, StageResidual, TerminalConstraint, TerminalCost, TerminalDerivatives,
    TerminalResidual,
};

/// The difference step and the error floor of a check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdOptions {
    /// Relative step: component `i` is moved by `step * max(1, |z_i|)`. The default,
    /// `eps^(1/3)`, balances the truncation and rounding errors of central differences.
    pub step: f64,
    /// The smallest scale an entry's error is relative to, as a fraction of the magnitude of
    /// the differenced function's values (see the module docs). Default `1e-3`.
    pub floor: f64,
}

impl Default for FdOptions {
    fn default() -> Self {
        Self {
            step: 6.055_454_452_393_339_5e-6,
            floor: 1e-3,
        }
    }
}

/// Which derivative a [`BlockCheck`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Block {
    /// `dF/dx` of the dynamics.
    Fx,
    /// `dF/du` of the dynamics.
    Fu,
    /// `d2(lambda' F)/dx2`.
    Hxx,
    /// `d2(lambda' F)/du dx`.
    Hux,
    /// `d2(lambda' F)/du2`.
    Huu,
    /// `dF/dp`.
    Fp,
    /// Gradient of a cost in `x`.
    Lx,
    /// Gradient of a stage cost in `u`.
    Lu,
    /// Hessian of a cost in `x`.
    Lxx,
    /// Mixed Hessian `d2l/du dx` of a stage cost.
    Lux,
    /// Hessian of a stage cost in `u`.
    Luu,
    /// `dr/dx` of a residual.
    Rx,
    /// `dr/du` of a residual.
    Ru,
    /// A residual cost's value against `0.5 r' W r` (not a derivative: a consistency check).
    ResidualValue,
    /// `dc/dx` of a constraint.
    Cx,
    /// `dc/du` of a stage constraint.
    Cu,
}

impl fmt::Display for Block {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // `pad` honours a width such as the report's `{:<20}`
        f.pad(match self {
            Block::Fx => "dF/dx",
            Block::Fu => "dF/du",
            Block::Hxx => "d2(lambda'F)/dx2",
            Block::Hux => "d2(lambda'F)/du dx",
            Block::Huu => "d2(lambda'F)/du2",
            Block::Fp => "dF/dp",
            Block::Lx => "dl/dx",
            Block::Lu => "dl/du",
            Block::Lxx => "d2l/dx2",
            Block::Lux => "d2l/du dx",
            Block::Luu => "d2l/du2",
            Block::Rx => "dr/dx",
            Block::Ru => "dr/du",
            Block::ResidualValue => "value vs 0.5 r'Wr",
            Block::Cx => "dc/dx",
            Block::Cu => "dc/du",
        })
    }
}

/// The worst entry of one block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockCheck {
    /// The block.
    pub block: Block,
    /// The largest entry error in the block (infinite if an entry is not finite).
    pub error: f64,
    /// Row of the worst entry.
    pub row: usize,
    /// Column of the worst entry.
    pub col: usize,
    /// The implementation's value there.
    pub given: f64,
    /// The finite-difference value there.
    pub differenced: f64,
}

/// The checks of `K` blocks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivativeReport<const K: usize> {
    /// One entry per block, in the order the checking function documents.
    pub blocks: [BlockCheck; K],
}

impl<const K: usize> DerivativeReport<K> {
    /// The block with the largest error.
    pub fn worst(&self) -> &BlockCheck {
        let mut worst = &self.blocks[0];
        for b in &self.blocks[1..] {
            // a NaN error (never produced by `compare`, but a caller may build a report)
            // counts as the worst
            if b.error > worst.error || b.error.is_nan() {
                worst = b;
            }
        }
        worst
    }

    /// The report if every block is within `tolerance`, else the worst mismatch.
    pub fn ensure(self, tolerance: f64) -> Result<Self, CheckError> {
        let w = *self.worst();
        if w.error <= tolerance {
            Ok(self)
        } else {
            Err(CheckError::Mismatch {
                block: w.block,
                row: w.row,
                col: w.col,
                given: w.given,
                differenced: w.differenced,
                error: w.error,
                tolerance,
            })
        }
    }
}

impl<const K: usize> fmt::Display for DerivativeReport<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for b in &self.blocks {
            writeln!(
                f,
                "{:<20} error {:9.2e}   worst ({}, {}): given {:+.6e}, differenced {:+.6e}",
                b.block, b.error, b.row, b.col, b.given, b.differenced
            )?;
        }
        Ok(())
    }
}

/// A point a check differentiates at ([`CheckError::NonFiniteInput`]); its `Display` is the
/// argument's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Input {
    /// The state `x`.
    State,
    /// The control `u`.
    Control,
    /// The multiplier `lambda` of a second-order check.
    Multiplier,
    /// The model's run-time parameters.
    Parameters,
}

impl fmt::Display for Input {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Input::State => "x",
            Input::Control => "u",
            Input::Multiplier => "lambda",
            Input::Parameters => "the model's parameters",
        })
    }
}

/// Why a check could not pass.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CheckError {
    /// A point to check at has a NaN or infinite entry.
    #[error("non-finite input: {what} has a NaN or infinite entry")]
    NonFiniteInput {
        /// Which argument.
        what: Input,
    },
    /// A derivative disagrees with finite differences.
    #[error(
        "{block} is wrong at entry ({row}, {col}): the implementation gives {given:e}, central \
         differences give {differenced:e} (error {error:e} > tolerance {tolerance:e})"
    )]
    Mismatch {
        /// The block.
        block: Block,
        /// Row of the worst entry.
        row: usize,
        /// Column of the worst entry.
        col: usize,
        /// The implementation's value.
        given: f64,
        /// The finite-difference value.
        differenced: f64,
        /// Its error (see the module docs).
        error: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
}

fn finite<const N: usize>(v: &SVector<f64, N>, what: Input) -> Result<(), CheckError> {
    if v.iter().all(|e| e.is_finite()) {
        Ok(())
    } else {
        Err(CheckError::NonFiniteInput { what })
    }
}

/// A central-difference Jacobian, and the largest magnitude among the values differenced.
struct Differenced<const R: usize, const C: usize> {
    jac: SMatrix<f64, R, C>,
    values: f64,
}

/// The central-difference Jacobian of `f` at `z`, with the step of `opts` (relative,
/// `opts.step * max(1, |z_j|)` per column): the differences the checks here compare against,
/// for checking a derivative these functions do not cover (a control-affine gain, a basis
/// gradient).
pub fn central_jacobian<const R: usize, const C: usize>(
    z: &SVector<f64, C>,
    opts: &FdOptions,
    f: impl FnMut(&SVector<f64, C>) -> SVector<f64, R>,
) -> SMatrix<f64, R, C> {
    central(z, opts, f).jac
}

/// The central-difference Jacobian of `f` at `z`, with the largest finite value seen.
fn central<const R: usize, const C: usize>(
    z: &SVector<f64, C>,
    opts: &FdOptions,
    mut f: impl FnMut(&SVector<f64, C>) -> SVector<f64, R>,
) -> Differenced<R, C> {
    let mut jac = SMatrix::<f64, R, C>::zeros();
    let mut values = 0.0f64;
    let mut zp = *z;
    for j in 0..C {
        let h = opts.step * z[j].abs().max(1.0);
        zp[j] = z[j] + h;
        let up = f(&zp);
        zp[j] = z[j] - h;
        let down = f(&zp);
        zp[j] = z[j];
        // the step actually taken, after rounding of z +- h
        let width = (z[j] + h) - (z[j] - h);
        jac.set_column(j, &((up - down) / width));
        values = up
            .iter()
            .chain(down.iter())
            .filter(|v| v.is_finite())
            .fold(values, |m, v| m.max(v.abs()));
    }
    Differenced { jac, values }
}

/// Compares a given block with its differenced counterpart.
fn compare<const R: usize, const C: usize>(
    block: Block,
    given: &SMatrix<f64, R, C>,
    differenced: &Differenced<R, C>,
    opts: &FdOptions,
) -> BlockCheck {
    let (differenced, values) = (&differenced.jac, differenced.values);
    let scale = given
        .iter()
        .chain(differenced.iter())
        .filter(|v| v.is_finite())
        .fold((opts.floor * values).max(f64::MIN_POSITIVE), |m, v| {
            m.max(v.abs())
        });
    let mut check = BlockCheck {
        block,
        error: 0.0,
        row: 0,
        col: 0,
        given: 0.0,
        differenced: 0.0,
    };
    for i in 0..R {
        for j in 0..C {
            let (a, n) = (given[(i, j)], differenced[(i, j)]);
            let err = if a.is_finite() && n.is_finite() {
                (a - n).abs() / scale
            } else {
                f64::INFINITY
            };
            if err > check.error || (i, j) == (0, 0) {
                check = BlockCheck {
                    block,
                    error: err,
                    row: i,
                    col: j,
                    given: a,
                    differenced: n,
                };
            }
        }
    }
    check
}

/// Checks `fx` and `fu` of [`Dynamics::linearize`] at `(x, u)`: blocks `[Fx, Fu]`.
pub fn dynamics<const NX: usize, const NU: usize, M: Dynamics<NX, NU>>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    opts: &FdOptions,
) -> Result<DerivativeReport<2>, CheckError> {
    finite(x, Input::State)?;
    finite(u, Input::Control)?;
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    model.linearize(x, u, &mut fx, &mut fu);
    let dx = central(x, opts, |x| model.step(x, u));
    let du = central(u, opts, |u| model.step(x, u));
    Ok(DerivativeReport {
        blocks: [
            compare(Block::Fx, &fx, &dx, opts),
            compare(Block::Fu, &fu, &du, opts),
        ],
    })
}

/// Checks [`SecondOrderDynamics::lambda_hessian`] against differences of `fx' lambda` and
/// `fu' lambda` from [`Dynamics::linearize`]: blocks `[Hxx, Hux, Huu]`.
pub fn second_order<const NX: usize, const NU: usize, M: SecondOrderDynamics<NX, NU>>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    lambda: &SVector<f64, NX>,
    opts: &FdOptions,
) -> Result<DerivativeReport<3>, CheckError> {
    finite(x, Input::State)?;
    finite(u, Input::Control)?;
    finite(lambda, Input::Multiplier)?;
    let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
    model.lambda_hessian(x, u, lambda, &mut hxx, &mut hux, &mut huu);
    // The gradients of lambda' F in x and in u, from the first derivatives.
    let grads = |x: &SVector<f64, NX>, u: &SVector<f64, NU>| {
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        model.linearize(x, u, &mut fx, &mut fu);
        (fx.tr_mul(lambda), fu.tr_mul(lambda))
    };
    let dxx = central(x, opts, |x| grads(x, u).0);
    let dux = central(x, opts, |x| grads(x, u).1);
    let duu = central(u, opts, |u| grads(x, u).1);
    Ok(DerivativeReport {
        blocks: [
            compare(Block::Hxx, &hxx, &dxx, opts),
            compare(Block::Hux, &hux, &dux, opts),
            compare(Block::Huu, &huu, &duu, opts),
        ],
    })
}

/// Checks [`ParametricDynamics::parameter_jacobian`] at `(x, u)` and the model's current
/// parameters, by differences over clones of the model whose parameters are moved by
/// [`Parameters::set_parameters`]: block `[Fp]`.
pub fn parameters<const NX: usize, const NU: usize, const NP: usize, M>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    opts: &FdOptions,
) -> Result<DerivativeReport<1>, CheckError>
where
    M: ParametricDynamics<NX, NU, NP> + Clone,
{
    finite(x, Input::State)?;
    finite(u, Input::Control)?;
    let p = model.parameters();
    finite(&p, Input::Parameters)?;
    let mut fp = SMatrix::zeros();
    model.parameter_jacobian(x, u, &mut fp);
    let mut moved = model.clone();
    let dp = central(&p, opts, |p| {
        moved.set_parameters(p);
        moved.step(x, u)
    });
    Ok(DerivativeReport {
        blocks: [compare(Block::Fp, &fp, &dp, opts)],
    })
}

/// A continuous model seen as the map `(x, u) -> f(x, u)`, so the checks of [`Dynamics`]
/// apply to an ODE's own derivatives (its blocks are then those of `f`: `Fx` is `df/dx`).
#[derive(Clone)]
struct Rate<O>(O);

impl<O: Ode<NX, NU>, const NX: usize, const NU: usize> Dynamics<NX, NU> for Rate<O> {
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        self.0.rate(x, u)
    }

    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        self.0.rate_jacobians(x, u, fx, fu)
    }
}

impl<O: SecondOrderOde<NX, NU>, const NX: usize, const NU: usize> SecondOrderDynamics<NX, NU>
    for Rate<O>
{
    fn lambda_hessian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        self.0.rate_lambda_hessian(x, u, lambda, hxx, hux, huu);
    }
}

impl<O: Parameters<NP>, const NP: usize> Parameters<NP> for Rate<O> {
    fn parameters(&self) -> SVector<f64, NP> {
        self.0.parameters()
    }

    fn set_parameters(&mut self, p: &SVector<f64, NP>) {
        self.0.set_parameters(p);
    }
}

impl<O, const NX: usize, const NU: usize, const NP: usize> ParametricDynamics<NX, NU, NP>
    for Rate<O>
where
    O: ParametricOde<NX, NU, NP>,
{
    fn parameter_jacobian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fp: &mut SMatrix<f64, NX, NP>,
    ) {
        self.0.rate_parameter_jacobian(x, u, fp);
    }
}

/// Checks [`Ode::rate_jacobians`] against differences of [`Ode::rate`]: blocks `[Fx, Fu]`
/// (here `df/dx`, `df/du` of the continuous model).
pub fn ode<const NX: usize, const NU: usize, O: Ode<NX, NU>>(
    ode: &O,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    opts: &FdOptions,
) -> Result<DerivativeReport<2>, CheckError> {
    dynamics(&Rate(ode), x, u, opts)
}

/// Checks [`SecondOrderOde::rate_lambda_hessian`] for the weight `mu` against differences of
/// `f_x' mu` and `f_u' mu` from [`Ode::rate_jacobians`]: blocks `[Hxx, Hux, Huu]` (of `mu' f`).
pub fn ode_second_order<const NX: usize, const NU: usize, O: SecondOrderOde<NX, NU>>(
    ode: &O,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    mu: &SVector<f64, NX>,
    opts: &FdOptions,
) -> Result<DerivativeReport<3>, CheckError> {
    second_order(&Rate(ode), x, u, mu, opts)
}

/// Checks [`ParametricOde::rate_parameter_jacobian`] by differences over clones of the ODE
/// with moved parameters: block `[Fp]` (`df/dp`).
pub fn ode_parameters<const NX: usize, const NU: usize, const NP: usize, O>(
    ode: &O,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    opts: &FdOptions,
) -> Result<DerivativeReport<1>, CheckError>
where
    O: ParametricOde<NX, NU, NP> + Clone,
{
    parameters(&Rate(ode.clone()), x, u, opts)
}

/// Checks [`StageCost::derivatives`] at knot `t`: blocks `[Lx, Lu, Lxx, Lux, Luu]`.
pub fn stage_cost<const NX: usize, const NU: usize, C: StageCost<NX, NU>>(
    cost: &C,
    t: usize,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    opts: &FdOptions,
) -> Result<DerivativeReport<5>, CheckError> {
    finite(x, Input::State)?;
    finite(u, Input::Control)?;
    let mut d = StageDerivatives::default();
    cost.derivatives(t, x, u, &mut d);
    let scalar = |v: f64| SVector::<f64, 1>::new(v);
    let gx = central(x, opts, |x| scalar(cost.value(t, x, u)));
    let gu = central(u, opts, |u| scalar(cost.value(t, x, u)));
    let grads = |x: &SVector<f64, NX>, u: &SVector<f64, NU>| {
        let mut d = StageDerivatives::default();
        cost.derivatives(t, x, u, &mut d);
        (d.lx, d.lu)
    };
    let hxx = central(x, opts, |x| grads(x, u).0);
    let hux = central(x, opts, |x| grads(x, u).1);
    let huu = central(u, opts, |u| grads(x, u).1);
    Ok(DerivativeReport {
        blocks: [
            compare(Block::Lx, &d.lx.transpose(), &gx, opts),
            compare(Block::Lu, &d.lu.transpose(), &gu, opts),
            compare(Block::Lxx, &d.lxx, &hxx, opts),
            compare(Block::Lux, &d.lux, &hux, opts),
            compare(Block::Luu, &d.luu, &huu, opts),
        ],
    })
}

/// Checks [`TerminalCost::derivatives`]: blocks `[Lx, Lxx]`.
pub fn terminal_cost<const NX: usize, C: TerminalCost<NX>>(
    cost: &C,
    x: &SVector<f64, NX>,
    opts: &FdOptions,
) -> Result<DerivativeReport<2>, CheckError> {
    finite(x, Input::State)?;
    let mut d = TerminalDerivatives::default();
    cost.derivatives(x, &mut d);
    let gx = central(x, opts, |x| SVector::<f64, 1>::new(cost.value(x)));
    let hxx = central(x, opts, |x| {
        let mut d = TerminalDerivatives::default();
        cost.derivatives(x, &mut d);
        d.lx
    });
    Ok(DerivativeReport {
        blocks: [
            compare(Block::Lx, &d.lx.transpose(), &gx, opts),
            compare(Block::Lxx, &d.lxx, &hxx, opts),
        ],
    })
}

/// Checks [`StageResidual::residual_jacobians`] at knot `t`, and that the cost's value is
/// `0.5 r' W r`: blocks `[Rx, Ru, ResidualValue]`.
pub fn stage_residual<const NX: usize, const NU: usize, const NR: usize, C>(
    cost: &C,
    t: usize,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    opts: &FdOptions,
) -> Result<DerivativeReport<3>, CheckError>
where
    C: StageResidual<NX, NU, NR>,
{
    finite(x, Input::State)?;
    finite(u, Input::Control)?;
    let (mut rx, mut ru) = (SMatrix::zeros(), SMatrix::zeros());
    let r = cost.residual_jacobians(t, x, u, &mut rx, &mut ru);
    let dx = central(x, opts, |x| cost.residual(t, x, u));
    let du = central(u, opts, |u| cost.residual(t, x, u));
    Ok(DerivativeReport {
        blocks: [
            compare(Block::Rx, &rx, &dx, opts),
            compare(Block::Ru, &ru, &du, opts),
            compare_value(
                cost.value(t, x, u),
                0.5 * r.dot(&(cost.weight(t) * r)),
                opts,
            ),
        ],
    })
}

/// Checks [`TerminalResidual::residual_jacobian`], and that the cost's value is
/// `0.5 r' W r`: blocks `[Rx, ResidualValue]`.
pub fn terminal_residual<const NX: usize, const NR: usize, C: TerminalResidual<NX, NR>>(
    cost: &C,
    x: &SVector<f64, NX>,
    opts: &FdOptions,
) -> Result<DerivativeReport<2>, CheckError> {
    finite(x, Input::State)?;
    let mut rx = SMatrix::zeros();
    let r = cost.residual_jacobian(x, &mut rx);
    let dx = central(x, opts, |x| cost.residual(x));
    Ok(DerivativeReport {
        blocks: [
            compare(Block::Rx, &rx, &dx, opts),
            compare_value(cost.value(x), 0.5 * r.dot(&(cost.weight() * r)), opts),
        ],
    })
}

/// Checks [`StageConstraint::jacobians`] at knot `t`: blocks `[Cx, Cu]`.
pub fn stage_constraint<const NX: usize, const NU: usize, const NC: usize, K>(
    constraint: &K,
    t: usize,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    opts: &FdOptions,
) -> Result<DerivativeReport<2>, CheckError>
where
    K: StageConstraint<NX, NU, NC>,
{
    finite(x, Input::State)?;
    finite(u, Input::Control)?;
    let (mut cx, mut cu) = (SMatrix::zeros(), SMatrix::zeros());
    constraint.jacobians(t, x, u, &mut cx, &mut cu);
    let dx = central(x, opts, |x| constraint.value(t, x, u));
    let du = central(u, opts, |u| constraint.value(t, x, u));
    Ok(DerivativeReport {
        blocks: [
            compare(Block::Cx, &cx, &dx, opts),
            compare(Block::Cu, &cu, &du, opts),
        ],
    })
}

/// Checks [`TerminalConstraint::jacobian`]: blocks `[Cx]`.
pub fn terminal_constraint<const NX: usize, const NC: usize, K: TerminalConstraint<NX, NC>>(
    constraint: &K,
    x: &SVector<f64, NX>,
    opts: &FdOptions,
) -> Result<DerivativeReport<1>, CheckError> {
    finite(x, Input::State)?;
    let mut cx = SMatrix::zeros();
    constraint.jacobian(x, &mut cx);
    let dx = central(x, opts, |x| constraint.value(x));
    Ok(DerivativeReport {
        blocks: [compare(Block::Cx, &cx, &dx, opts)],
    })
}

/// A residual cost's value against `0.5 r' W r`.
fn compare_value(value: f64, from_residual: f64, opts: &FdOptions) -> BlockCheck {
    let expected = Differenced {
        jac: SMatrix::<f64, 1, 1>::new(from_residual),
        values: from_residual.abs(),
    };
    compare(
        Block::ResidualValue,
        &SMatrix::<f64, 1, 1>::new(value),
        &expected,
        opts,
    )
}
