//! Continuous dynamics `xdot = f(x, u, p)` and the explicit integrators that turn them into a
//! discrete map with exact derivatives, by propagating sensitivities through the stages at run
//! time (as acados's explicit Runge-Kutta integrator does) instead of differentiating the
//! unrolled step symbolically.
//!
//! A model implements [`Ode`] (the rate `f` and its Jacobians `f_x`, `f_u`), optionally
//! [`SecondOrderOde`] (the Hessian blocks of `mu' f`) and [`ParametricOde`] (`f_p`);
//! [`Integrator::step`], [`Integrator::linearize`], [`Integrator::lambda_hessian`] and
//! [`Integrator::parameter_jacobian`] then give the discrete map of one step `dt` and its
//! exact derivatives, and [`Discretised`] wraps an ODE and an integrator into a model that
//! implements [`Dynamics`], [`SecondOrderDynamics`] and [`ParametricDynamics`]. This is what
//! `#[costate::model]` emits with `derivatives = stages` (the macro then generates the ODE's
//! kernels only); a hand-written ODE works the same way, and [`crate::model::check`]'s
//! [`ode`](crate::model::check::ode), [`ode_second_order`](crate::model::check::ode_second_order)
//! and [`ode_parameters`](crate::model::check::ode_parameters) check its derivatives.
//!
//! # The method
//!
//! An explicit scheme with stages `i = 1..s` computes `k_i = f(x_i, u)` at the stage states
//! `x_i = x + dt sum_{j<i} a_ij k_j` and steps `F = x + dt sum_i b_i k_i`. Semi-implicit
//! Euler is such a scheme too once its coefficients may differ between the positions (the
//! first `NX / 2` entries) and the velocities (the rest): `k_1 = f(x)`, `x_2 = x + dt (0, 1)
//! k_1` (the velocities stepped), `F = x + dt (0, 1) k_1 + dt (1, 0) k_2`. Where the ODE's
//! position rates are its velocities ([`Ode::position_rates_are_velocities`]: robots and
//! Lagrangian models) `k_2`'s position rows are the stepped velocities themselves, and the
//! step, its Jacobians and its lambda-Hessian come from the first stage alone, to the same bits.
//!
//! - **First order** (forward sensitivities): `S_i = d x_i / d(x, u)` is carried along, its
//!   `u` rows (`[0 I]`) never stored: `dk_i = f_x(x_i) S_i + [0 f_u(x_i)]`, `S_i = [I 0] + dt
//!   sum_{j<i} a_ij dk_j`, `dF = [I 0] + dt sum_i b_i dk_i`. The first stage's `S_1 = [I 0]`
//!   costs no product, and zero coefficients (RK4's `a_31`, `a_41`, `a_42`) are skipped.
//! - **Second order** (adjoints on top): for `L = lambda' F`, the adjoint of stage `i` is
//!   `mu_i = dt b_i lambda + sum_{j>i} dt a_ji f_x(x_j)' mu_j` (a backward sweep), and
//!   `d2 L / d(x, u)^2 = sum_i T_i' [d2 (mu_i' f) / d(x_i, u)^2] T_i` with `T_i = [S_i; 0 I]`.
//!   It is exact, not an approximation: `L` depends on `(x, u)` only through the `k_i`, the
//!   stage states are linear in `(x, u, k)`, so the only curvature is that of `f` at each stage,
//!   weighted by the total derivative of `L` with respect to that stage's output, `mu_i`.
//!   Checked against central differences of `linearize` in this module's tests.
//! - **Parameters**: `P_i = d x_i / dp = dt sum_{j<i} a_ij dk_j/dp`, `dk_i/dp = f_x(x_i) P_i +
//!   f_p(x_i)`, `dF/dp = dt sum_i b_i dk_i/dp`.
//! - **Kept sweeps**: DDP asks for the Jacobians of every knot in its derivative pass and for
//!   the lambda-Hessians in its backward passes, at the same points. [`Integrator::linearize_keeping`]
//!   leaves the forward sweep in a [`StageSensitivities`] and [`Integrator::lambda_hessian_kept`]
//!   starts from it, so the backward pass runs only the adjoints and the Hessian kernels (on
//!   the 7-link chain's RK4 a backward pass takes 2.4 ms instead of 3.2; `cargo bench -p
//!   costate-examples --bench solvers -- chain7`, `ddp` against `ddp_recomputed`).
//!
//! # Cost, and when to prefer it
//!
//! Per step, RK4 calls the ODE's Jacobian kernel four times and forms three products
//! `NX x NX` by `NX x (NX + NU)`; the second order adds four Hessian kernels and, per stage,
//! `S_i' H_i S_i` (about `2 (NX + NU)^3` multiply-adds). Differentiating the unrolled step
//! symbolically (the macro's `derivatives = unrolled`) shares subexpressions across stages
//! and is faster per call for small models, but its generated code grows with the stages'
//! composition: the DSL chooses by measurement, see `costate_model_dsl::model`.
//!
//! The measured costs per call of both, on the macro's models: `docs/derivatives.md`.
//!
//! # Hand-written ODEs
//!
//! ```
//! use costate::model::ode::{Discretised, Integrator, Ode, SecondOrderOde};
//! use costate::model::{check, Dynamics, SecondOrderDynamics};
//! use nalgebra::{SMatrix, SVector, vector};
//!
//! /// theta'' = -(g / l) sin(theta) + u
//! struct Pendulum { g_over_l: f64 }
//!
//! impl Ode<2, 1> for Pendulum {
//!     fn rate(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
//!         vector![x[1], -self.g_over_l * x[0].sin() + u[0]]
//!     }
//!     fn rate_jacobians(
//!         &self,
//!         x: &SVector<f64, 2>,
//!         u: &SVector<f64, 1>,
//!         fx: &mut SMatrix<f64, 2, 2>,
//!         fu: &mut SMatrix<f64, 2, 1>,
//!     ) -> SVector<f64, 2> {
//!         *fx = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -self.g_over_l * x[0].cos(), 0.0);
//!         *fu = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
//!         self.rate(x, u)
//!     }
//! }
//!
//! impl SecondOrderOde<2, 1> for Pendulum {
//!     fn rate_lambda_hessian(
//!         &self,
//!         x: &SVector<f64, 2>,
//!         _u: &SVector<f64, 1>,
//!         mu: &SVector<f64, 2>,
//!         hxx: &mut SMatrix<f64, 2, 2>,
//!         hux: &mut SMatrix<f64, 1, 2>,
//!         huu: &mut SMatrix<f64, 1, 1>,
//!     ) {
//!         *hxx = SMatrix::<f64, 2, 2>::new(mu[1] * self.g_over_l * x[0].sin(), 0.0, 0.0, 0.0);
//!         hux.fill(0.0);
//!         huu.fill(0.0);
//!     }
//! }
//!
//! let (x, u, lambda) = (vector![0.4, -1.2], vector![0.7], vector![1.5, -2.0]);
//! let pendulum = Pendulum { g_over_l: 9.81 };
//! let opts = check::FdOptions::default();
//! // the ODE's own derivatives, then those of the discrete map built on them
//! check::ode(&pendulum, &x, &u, &opts).unwrap().ensure(1e-6).unwrap();
//! check::ode_second_order(&pendulum, &x, &u, &lambda, &opts).unwrap().ensure(1e-6).unwrap();
//! let model = Discretised { ode: pendulum, integrator: Integrator::Rk4, dt: 0.05 };
//! check::dynamics(&model, &x, &u, &opts).unwrap().ensure(1e-6).unwrap();
//! check::second_order(&model, &x, &u, &lambda, &opts).unwrap().ensure(1e-6).unwrap();
//! ```

use nalgebra::{SMatrix, SVector};

use super::products::{add_product, add_product_lower, tr_mul};
use super::{Dynamics, Parameters, ParametricDynamics, SecondOrderDynamics};

/// A continuous model `xdot = f(x, u)` with its Jacobians: what the integrators of this
/// module need for a step and its first derivatives.
///
/// Implementations must not allocate or panic (non-finite values where `f` is undefined), as
/// for [`Dynamics`].
pub trait Ode<const NX: usize, const NU: usize> {
    /// The rate `f(x, u)`.
    fn rate(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX>;

    /// The rate and, written into `fx` and `fu`, its Jacobians `df/dx`, `df/du` (every entry).
    fn rate_jacobians(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX>;

    /// Whether the first `NX / 2` rates are the last `NX / 2` states, `qdot = v`: a
    /// mechanical model in positions then velocities. [`Integrator::SemiImplicitEuler`] then
    /// evaluates `f` and its derivatives at one stage instead of two (its second stage's rate is
    /// the stepped velocity itself, whose derivatives are known), with the same results.
    /// `#[costate::model]` says `true` where the rate's first half is the velocities symbol for
    /// symbol (its robots and Lagrangian models); a hand-written ODE may too, and a wrong
    /// `true` gives a wrong step.
    fn position_rates_are_velocities(&self) -> bool {
        false
    }
}

/// The second-order term of a continuous model: the Hessian of `mu' f(x, u)` in blocks, for a
/// weight `mu` (the integrators call it with each stage's adjoint).
pub trait SecondOrderOde<const NX: usize, const NU: usize>: Ode<NX, NU> {
    /// Writes every entry of `hxx = d2(mu' f)/dx2`, `hux = d2(mu' f)/du dx` (`NU x NX`) and
    /// `huu = d2(mu' f)/du2` at `(x, u)` (both triangles of the symmetric blocks).
    fn rate_lambda_hessian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        mu: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    );
}

/// A continuous model with run-time parameters `p` (read and replaced through
/// [`Parameters`]) and the parameter Jacobian `df/dp`. [`Discretised`] forwards the
/// parameters and integrates `df/dp` into [`ParametricDynamics`]'s `dF/dp`.
pub trait ParametricOde<const NX: usize, const NU: usize, const NP: usize>:
    Ode<NX, NU> + Parameters<NP>
{
    /// Writes every entry of `fp = df/dp` at `(x, u)` and the current parameters.
    fn rate_parameter_jacobian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fp: &mut SMatrix<f64, NX, NP>,
    );
}

// A reference to an ODE is one (so checks and wrappers can borrow a model).
impl<O: Ode<NX, NU> + ?Sized, const NX: usize, const NU: usize> Ode<NX, NU> for &O {
    fn rate(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        (**self).rate(x, u)
    }

    fn rate_jacobians(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        (**self).rate_jacobians(x, u, fx, fu)
    }

    fn position_rates_are_velocities(&self) -> bool {
        (**self).position_rates_are_velocities()
    }
}

impl<O: SecondOrderOde<NX, NU> + ?Sized, const NX: usize, const NU: usize> SecondOrderOde<NX, NU>
    for &O
{
    fn rate_lambda_hessian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        mu: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        (**self).rate_lambda_hessian(x, u, mu, hxx, hux, huu);
    }
}

/// An explicit integrator of one step `dt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Integrator {
    /// `F = x + dt f(x, u)`.
    Euler,
    /// For a state of positions (the first `NX / 2` entries) then velocities: the velocities
    /// step first, `v+ = v + dt f_v(x, u)`, then the positions at the new velocities, `q+ = q +
    /// dt f_q(q, v+, u)` (symplectic Euler for mechanical systems).
    SemiImplicitEuler,
    /// The classical fourth-order Runge-Kutta step.
    Rk4,
}

/// A coefficient of a tableau, before the factor `dt`: one value for the positions (the first
/// `NX / 2` entries) and one for the velocities, equal except in semi-implicit Euler.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coefficient {
    positions: f64,
    velocities: f64,
}

const fn c(v: f64) -> Coefficient {
    Coefficient {
        positions: v,
        velocities: v,
    }
}

const ZERO: Coefficient = c(0.0);

/// The most stages a scheme here has (RK4's).
const MAX_STAGES: usize = 4;

/// An explicit (partitioned) Butcher tableau: `a[i][j]` for `j < i`, weights `b[i]`.
struct Tableau {
    stages: usize,
    a: [[Coefficient; MAX_STAGES]; MAX_STAGES],
    b: [Coefficient; MAX_STAGES],
}

const EULER: Tableau = Tableau {
    stages: 1,
    a: [[ZERO; MAX_STAGES]; MAX_STAGES],
    b: [c(1.0), ZERO, ZERO, ZERO],
};

const VELOCITIES: Coefficient = Coefficient {
    positions: 0.0,
    velocities: 1.0,
};

const POSITIONS: Coefficient = Coefficient {
    positions: 1.0,
    velocities: 0.0,
};

const SEMI_IMPLICIT_EULER: Tableau = Tableau {
    stages: 2,
    a: [
        [ZERO; MAX_STAGES],
        [VELOCITIES, ZERO, ZERO, ZERO],
        [ZERO; MAX_STAGES],
        [ZERO; MAX_STAGES],
    ],
    b: [VELOCITIES, POSITIONS, ZERO, ZERO],
};

const RK4: Tableau = Tableau {
    stages: 4,
    a: [
        [ZERO; MAX_STAGES],
        [c(0.5), ZERO, ZERO, ZERO],
        [ZERO, c(0.5), ZERO, ZERO],
        [ZERO, ZERO, c(1.0), ZERO],
    ],
    b: [c(1.0 / 6.0), c(1.0 / 3.0), c(1.0 / 3.0), c(1.0 / 6.0)],
};

impl Coefficient {
    fn is_zero(self) -> bool {
        self.positions == 0.0 && self.velocities == 0.0
    }

    /// `acc += dt c * m`, row `r` scaled by the positions' or the velocities' value.
    #[inline(always)]
    fn add_scaled<const R: usize, const C: usize>(
        self,
        dt: f64,
        m: &SMatrix<f64, R, C>,
        acc: &mut SMatrix<f64, R, C>,
    ) {
        if self.positions == self.velocities {
            let w = dt * self.positions;
            acc.iter_mut().zip(m.iter()).for_each(|(a, b)| *a += w * b);
            return;
        }
        let half = R / 2;
        for col in 0..C {
            for r in 0..R {
                let w = if r < half {
                    self.positions
                } else {
                    self.velocities
                };
                acc[(r, col)] += dt * w * m[(r, col)];
            }
        }
    }
}

impl Integrator {
    fn tableau(self) -> &'static Tableau {
        match self {
            Integrator::Euler => &EULER,
            Integrator::SemiImplicitEuler => &SEMI_IMPLICIT_EULER,
            Integrator::Rk4 => &RK4,
        }
    }

    /// Number of evaluations of `f` per step (on an ODE whose position rates are its
    /// velocities semi-implicit Euler needs one of its two: [`Ode::position_rates_are_velocities`]).
    pub fn stages(self) -> usize {
        self.tableau().stages
    }

    /// Semi-implicit Euler on `qdot = v`: one evaluation of `f` per step ([`mechanical`]).
    fn is_one_stage<O: Ode<NX, NU>, const NX: usize, const NU: usize>(self, ode: &O) -> bool {
        self == Integrator::SemiImplicitEuler
            && NX.is_multiple_of(2)
            && ode.position_rates_are_velocities()
    }

    /// The next state of one step `dt` from `(x, u)`.
    #[inline(always)]
    pub fn step<O: Ode<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) -> SVector<f64, NX> {
        if self.is_one_stage(ode) {
            return mechanical::step(dt, x, &ode.rate(x, u));
        }
        let t = self.tableau();
        let mut k = [SVector::<f64, NX>::zeros(); MAX_STAGES];
        let mut next = *x;
        for i in 0..t.stages {
            let xi = stage_state(t, i, dt, x, &k);
            k[i] = ode.rate(&xi, u);
            t.b[i].add_scaled(dt, &k[i], &mut next);
        }
        next
    }

    /// The next state and, written into `fx`, `fu`, the exact Jacobians of the step, by
    /// forward sensitivities through the stages.
    #[inline(always)]
    pub fn linearize<O: Ode<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        if self.is_one_stage(ode) {
            return mechanical::linearize(ode, dt, x, u, fx, fu);
        }
        self.sweep_linearize(ode, dt, x, u, fx, fu, &mut Forward::new())
    }

    /// Whether [`Integrator::linearize_keeping`] keeps anything for
    /// [`Integrator::lambda_hessian_kept`]: a scheme of more than one stage (RK4, and
    /// semi-implicit Euler on an ODE whose position rates are not its velocities). A
    /// single stage's Hessian needs nothing beyond `(x, u)`.
    pub fn keeps_sensitivities<O: Ode<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
    ) -> bool {
        self.stages() > 1 && !self.is_one_stage(ode)
    }

    /// [`Integrator::linearize`], the forward sweep written into `kept` for
    /// [`Integrator::lambda_hessian_kept`] at the same `(x, u)` (where the scheme
    /// [keeps](Integrator::keeps_sensitivities) one; `kept` is emptied otherwise). The same
    /// operations, so the same results.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn linearize_keeping<O: Ode<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
        kept: &mut StageSensitivities<NX, NU>,
    ) -> SVector<f64, NX> {
        if !self.keeps_sensitivities(ode) {
            kept.stages = 0;
            return self.linearize(ode, dt, x, u, fx, fu);
        }
        let next = self.sweep_linearize(ode, dt, x, u, fx, fu, &mut kept.sweep);
        kept.u = *u;
        kept.stages = self.stages();
        next
    }

    /// The step and its Jacobians from the forward sweep, written into `sweep`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn sweep_linearize<O: Ode<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
        sweep: &mut Forward<NX, NU>,
    ) -> SVector<f64, NX> {
        let t = self.tableau();
        let mut next = *x;
        fx.fill_with_identity();
        fu.fill(0.0);
        for i in 0..t.stages {
            sweep.stage(ode, t, i, dt, x, u);
            t.b[i].add_scaled(dt, &sweep.k[i], &mut next);
            t.b[i].add_scaled(dt, &sweep.kx[i], fx);
            t.b[i].add_scaled(dt, &sweep.ku[i], fu);
        }
        next
    }

    /// Every entry of the blocks `hxx`, `hux`, `huu` of the Hessian of `lambda' F(x, u)`:
    /// forward sensitivities, the stages' adjoints `mu_i` backwards, and `sum_i T_i' H_i T_i`
    /// (see the module docs).
    #[inline(always)]
    pub fn lambda_hessian<O: SecondOrderOde<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        if self.is_one_stage(ode) {
            mechanical::lambda_hessian(ode, dt, x, u, lambda, hxx, hux, huu);
            return;
        }
        let t = self.tableau();
        let mut sweep = Forward::<NX, NU>::new();
        for i in 0..t.stages {
            sweep.stage(ode, t, i, dt, x, u);
        }
        self.sweep_lambda_hessian(ode, dt, &sweep, u, lambda, hxx, hux, huu);
    }

    /// [`Integrator::lambda_hessian`] from the forward sweep that
    /// [`Integrator::linearize_keeping`] left in `kept`, where it was left at this `(x, u)`
    /// (bit for bit) by this scheme; otherwise the sweep is computed again. Either way the
    /// same operations on the same numbers: the same results as `lambda_hessian`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn lambda_hessian_kept<O: SecondOrderOde<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        kept: &StageSensitivities<NX, NU>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        if self.keeps_sensitivities(ode) && kept.holds(self.stages(), x, u) {
            self.sweep_lambda_hessian(ode, dt, &kept.sweep, u, lambda, hxx, hux, huu);
        } else {
            self.lambda_hessian(ode, dt, x, u, lambda, hxx, hux, huu);
        }
    }

    /// The stages' adjoints backwards and `sum_i T_i' H_i T_i`, from the forward sweep.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn sweep_lambda_hessian<O: SecondOrderOde<NX, NU>, const NX: usize, const NU: usize>(
        self,
        ode: &O,
        dt: f64,
        sweep: &Forward<NX, NU>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        let t = self.tableau();
        hxx.fill(0.0);
        hux.fill(0.0);
        huu.fill(0.0);
        // g[j] = f_x(x_j)' mu_j, what stage j passes back to the stages before it
        let mut g = [SVector::<f64, NX>::zeros(); MAX_STAGES];
        let (mut sxx, mut sux, mut suu) = (
            SMatrix::<f64, NX, NX>::zeros(),
            SMatrix::<f64, NU, NX>::zeros(),
            SMatrix::<f64, NU, NU>::zeros(),
        );
        for i in (0..t.stages).rev() {
            let mut mu = SVector::<f64, NX>::zeros();
            t.b[i].add_scaled(dt, lambda, &mut mu);
            for j in i + 1..t.stages {
                if !t.a[j][i].is_zero() {
                    t.a[j][i].add_scaled(dt, &g[j], &mut mu);
                }
            }
            g[i] = tr_mul(&sweep.fx[i], &mu);
            ode.rate_lambda_hessian(&sweep.x[i], u, &mu, &mut sxx, &mut sux, &mut suu);
            if i == 0 {
                // T_1 = [I 0; 0 I]
                *hxx += sxx;
                *hux += sux;
                *huu += suu;
                continue;
            }
            let (s, su) = (&sweep.sx[i], &sweep.su[i]);
            // with T = [S Su; 0 I]: xx = S'H S, ux = Su'H S + Hux S,
            // uu = Su'H Su + Su'Hux' + Hux Su + Huu; the symmetric blocks' lower triangles
            // only, and the transposed factors copied so every product is axpys
            let (st, sut) = (s.transpose(), su.transpose());
            let mut hs = SMatrix::<f64, NX, NX>::zeros();
            add_product(&mut hs, &sxx, s);
            add_product_lower(hxx, &st, &hs);
            add_product(hux, &sut, &hs);
            add_product(hux, &sux, s);
            let mut b = sux.transpose();
            add_product(&mut b, &sxx, su);
            add_product_lower(huu, &sut, &b);
            add_product_lower(huu, &sux, su);
            *huu += suu;
        }
        // the products round the two triangles differently: keep the lower one in both, as
        // the macro's kernels store symmetric blocks
        mirror_lower(hxx);
        mirror_lower(huu);
    }

    /// Every entry of `fp = dF/dp` at `(x, u)` and the ODE's current parameters, by
    /// forward sensitivities in `p`.
    pub fn parameter_jacobian<
        O: ParametricOde<NX, NU, NP>,
        const NX: usize,
        const NU: usize,
        const NP: usize,
    >(
        self,
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fp: &mut SMatrix<f64, NX, NP>,
    ) {
        let t = self.tableau();
        let mut k = [SVector::<f64, NX>::zeros(); MAX_STAGES];
        let mut kp = [SMatrix::<f64, NX, NP>::zeros(); MAX_STAGES];
        let (mut jx, mut ju) = (SMatrix::<f64, NX, NX>::zeros(), SMatrix::zeros());
        fp.fill(0.0);
        for i in 0..t.stages {
            let xi = stage_state(t, i, dt, x, &k);
            let mut pi = SMatrix::<f64, NX, NP>::zeros();
            for j in 0..i {
                if !t.a[i][j].is_zero() {
                    t.a[i][j].add_scaled(dt, &kp[j], &mut pi);
                }
            }
            k[i] = ode.rate_jacobians(&xi, u, &mut jx, &mut ju);
            ode.rate_parameter_jacobian(&xi, u, &mut kp[i]);
            if i > 0 {
                kp[i].gemm(1.0, &jx, &pi, 1.0);
            }
            t.b[i].add_scaled(dt, &kp[i], fp);
        }
    }
}

/// Semi-implicit Euler on an ODE whose position rates are its velocities, at one stage: with
/// `a = f_v(x, u)`, `v+ = v + dt a` and `q+ = q + dt v+`. The two-stage scheme's second
/// rate is `f_q(q, v+) = v+`, whose Jacobian `[0 I]` and zero Hessian are known, so this
/// computes what the general sweep does without evaluating them: the same operations on the
/// same numbers, the same results to the bit (`tests/tests/robot_ur5.rs`,
/// `semi_implicit_euler_runs_one_stage_on_a_robot_to_the_same_bits`).
mod mechanical {
    use nalgebra::{SMatrix, SVector};

    use super::{Ode, SecondOrderOde, mirror_lower};

    /// `(q + dt v+, v+)` from the rate `k = f(x, u)`.
    #[inline(always)]
    pub(super) fn step<const NX: usize>(
        dt: f64,
        x: &SVector<f64, NX>,
        k: &SVector<f64, NX>,
    ) -> SVector<f64, NX> {
        let half = NX / 2;
        let mut next = *x;
        for r in half..NX {
            next[r] += dt * k[r];
        }
        for r in 0..half {
            next[r] += dt * next[half + r];
        }
        next
    }

    /// The step and its Jacobians: the velocity rows `[0 I] + dt f_v'`, then the position
    /// rows `[I 0] + dt` (the velocity rows).
    #[inline(always)]
    pub(super) fn linearize<O: Ode<NX, NU>, const NX: usize, const NU: usize>(
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        let half = NX / 2;
        let (mut jx, mut ju) = (SMatrix::<f64, NX, NX>::zeros(), SMatrix::zeros());
        let k = ode.rate_jacobians(x, u, &mut jx, &mut ju);
        fx.fill_with_identity();
        fu.fill(0.0);
        for r in half..NX {
            for c in 0..NX {
                fx[(r, c)] += dt * jx[(r, c)];
            }
            for c in 0..NU {
                fu[(r, c)] += dt * ju[(r, c)];
            }
        }
        for r in 0..half {
            for c in 0..NX {
                fx[(r, c)] += dt * fx[(half + r, c)];
            }
            for c in 0..NU {
                fu[(r, c)] += dt * fu[(half + r, c)];
            }
        }
        step(dt, x, &k)
    }

    /// The Hessian of `lambda' F`: that of `mu' f` at `(x, u)` for the velocities' adjoint
    /// `mu_v = dt lambda_v + dt (dt lambda_q)` (the positions' rows of `mu` are zero).
    #[inline(always)]
    pub(super) fn lambda_hessian<O: SecondOrderOde<NX, NU>, const NX: usize, const NU: usize>(
        ode: &O,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        let half = NX / 2;
        let mut mu = SVector::<f64, NX>::zeros();
        for r in half..NX {
            mu[r] = dt * lambda[r] + dt * (dt * lambda[r - half]);
        }
        ode.rate_lambda_hessian(x, u, &mu, hxx, hux, huu);
        mirror_lower(hxx);
        mirror_lower(huu);
    }
}

/// The lower triangle of `m` copied into the upper one.
fn mirror_lower<const N: usize>(m: &mut SMatrix<f64, N, N>) {
    for j in 0..N {
        for i in 0..j {
            m[(i, j)] = m[(j, i)];
        }
    }
}

/// `x_i = x + dt sum_{j<i} a_ij k_j`.
#[inline(always)]
fn stage_state<const NX: usize>(
    t: &Tableau,
    i: usize,
    dt: f64,
    x: &SVector<f64, NX>,
    k: &[SVector<f64, NX>; MAX_STAGES],
) -> SVector<f64, NX> {
    let mut xi = *x;
    for j in 0..i {
        if !t.a[i][j].is_zero() {
            t.a[i][j].add_scaled(dt, &k[j], &mut xi);
        }
    }
    xi
}

/// The forward sweep's record of each stage: state, rate, `f_x` there, the sensitivities
/// `S_i = d x_i / dx`, `Su_i = d x_i / du` of the stage state and `dk_i/dx`, `dk_i/du`.
#[derive(Debug, Clone, Copy)]
struct Forward<const NX: usize, const NU: usize> {
    x: [SVector<f64, NX>; MAX_STAGES],
    k: [SVector<f64, NX>; MAX_STAGES],
    fx: [SMatrix<f64, NX, NX>; MAX_STAGES],
    sx: [SMatrix<f64, NX, NX>; MAX_STAGES],
    su: [SMatrix<f64, NX, NU>; MAX_STAGES],
    kx: [SMatrix<f64, NX, NX>; MAX_STAGES],
    ku: [SMatrix<f64, NX, NU>; MAX_STAGES],
}

impl<const NX: usize, const NU: usize> Forward<NX, NU> {
    fn new() -> Self {
        Self {
            x: [SVector::zeros(); MAX_STAGES],
            k: [SVector::zeros(); MAX_STAGES],
            fx: [SMatrix::zeros(); MAX_STAGES],
            sx: [SMatrix::identity(); MAX_STAGES],
            su: [SMatrix::zeros(); MAX_STAGES],
            kx: [SMatrix::zeros(); MAX_STAGES],
            ku: [SMatrix::zeros(); MAX_STAGES],
        }
    }

    /// Stage `i`, from the stages before it.
    #[inline(always)]
    fn stage<O: Ode<NX, NU>>(
        &mut self,
        ode: &O,
        t: &Tableau,
        i: usize,
        dt: f64,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) {
        self.x[i] = stage_state(t, i, dt, x, &self.k);
        let mut fu = SMatrix::<f64, NX, NU>::zeros();
        self.k[i] = ode.rate_jacobians(&self.x[i], u, &mut self.fx[i], &mut fu);
        if i == 0 {
            // S_1 = [I 0]: dk_1 = [f_x f_u], no product
            self.kx[0] = self.fx[0];
            self.ku[0] = fu;
            return;
        }
        let (mut sx, mut su) = (SMatrix::<f64, NX, NX>::identity(), SMatrix::zeros());
        for j in 0..i {
            let a = t.a[i][j];
            if !a.is_zero() {
                a.add_scaled(dt, &self.kx[j], &mut sx);
                a.add_scaled(dt, &self.ku[j], &mut su);
            }
        }
        self.kx[i] = SMatrix::zeros();
        add_product(&mut self.kx[i], &self.fx[i], &sx);
        self.ku[i] = fu;
        add_product(&mut self.ku[i], &self.fx[i], &su);
        self.sx[i] = sx;
        self.su[i] = su;
    }
}

/// What a multi-stage [`Integrator::linearize_keeping`] computed on its way and the
/// lambda-Hessian at the same `(x, u)` needs again: each stage's state, the rate's Jacobian
/// there and the stage state's sensitivities. DDP computes the Jacobians of every knot in its
/// derivative pass and the lambda-Hessians in the backward pass (the multiplier is known only
/// there, and again at every regularisation retry); with one of these per knot
/// ([`crate::model::SecondOrderDynamics::linearize_keeping`]) the backward pass does not run
/// the forward sweep again, whose rate Jacobians are about half of a lambda-Hessian's time on
/// an RK4 model. It holds `12 NX^2 + 8 NX NU + 8 NX` numbers (four stages' states, rates,
/// Jacobians and sensitivities); empty (`Default`) until a sweep is kept.
#[derive(Debug, Clone, Copy)]
pub struct StageSensitivities<const NX: usize, const NU: usize> {
    sweep: Forward<NX, NU>,
    u: SVector<f64, NU>,
    /// The stages of the scheme that wrote the sweep; 0 while empty.
    stages: usize,
}

impl<const NX: usize, const NU: usize> Default for StageSensitivities<NX, NU> {
    fn default() -> Self {
        Self {
            sweep: Forward::new(),
            u: SVector::zeros(),
            stages: 0,
        }
    }
}

impl<const NX: usize, const NU: usize> StageSensitivities<NX, NU> {
    /// Whether this is a sweep of `stages` stages from exactly `(x, u)` (the first stage's
    /// state is `x` itself): compared bit for bit, so a kept sweep is used only where it is
    /// the one a new sweep would compute.
    fn holds(&self, stages: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> bool {
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits());
        self.stages == stages
            && same(self.sweep.x[0].as_slice(), x.as_slice())
            && same(self.u.as_slice(), u.as_slice())
    }
}

/// An ODE and an integrator of step `dt`: the discrete model whose exact derivatives come
/// from the sensitivities through the stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discretised<O> {
    /// The continuous model.
    pub ode: O,
    /// The scheme.
    pub integrator: Integrator,
    /// The step.
    pub dt: f64,
}

impl<O: Ode<NX, NU>, const NX: usize, const NU: usize> Dynamics<NX, NU> for Discretised<O> {
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        self.integrator.step(&self.ode, self.dt, x, u)
    }

    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        self.integrator.linearize(&self.ode, self.dt, x, u, fx, fu)
    }
}

impl<O: SecondOrderOde<NX, NU>, const NX: usize, const NU: usize> SecondOrderDynamics<NX, NU>
    for Discretised<O>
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
        self.integrator
            .lambda_hessian(&self.ode, self.dt, x, u, lambda, hxx, hux, huu);
    }

    fn keeps_stage_sensitivities(&self) -> bool {
        self.integrator.keeps_sensitivities(&self.ode)
    }

    fn linearize_keeping(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
        kept: &mut StageSensitivities<NX, NU>,
    ) -> SVector<f64, NX> {
        self.integrator
            .linearize_keeping(&self.ode, self.dt, x, u, fx, fu, kept)
    }

    fn lambda_hessian_kept(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        kept: &StageSensitivities<NX, NU>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        self.integrator
            .lambda_hessian_kept(&self.ode, self.dt, x, u, lambda, kept, hxx, hux, huu);
    }
}

impl<O: Parameters<NP>, const NP: usize> Parameters<NP> for Discretised<O> {
    const PARAMETER_NAMES: [&'static str; NP] = O::PARAMETER_NAMES;

    fn parameters(&self) -> SVector<f64, NP> {
        self.ode.parameters()
    }

    fn set_parameters(&mut self, p: &SVector<f64, NP>) {
        self.ode.set_parameters(p);
    }
}

impl<O, const NX: usize, const NU: usize, const NP: usize> ParametricDynamics<NX, NU, NP>
    for Discretised<O>
where
    O: ParametricOde<NX, NU, NP>,
{
    fn parameter_jacobian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fp: &mut SMatrix<f64, NX, NP>,
    ) {
        self.integrator
            .parameter_jacobian(&self.ode, self.dt, x, u, fp);
    }
}

#[cfg(test)]
mod tests {
    //! The integrators' derivatives against central differences of their own `step` (through
    //! `model::check`), the step against the textbook formulas, on an ODE with curvature in
    //! every block (`x`, `u`, cross terms) and a parameter.
    use super::*;
    use crate::model::check::{self, FdOptions};
    use nalgebra::vector;

    /// A damped pendulum on a cart-like coupling with a parameter `c`, nonlinear in every
    /// block: `f = (x1, -c sin(x0) + u0 x1 + u0^2 x0, x3 cos(u0), x0 x2 - u0 u1)`.
    #[derive(Clone)]
    struct Curved {
        c: f64,
    }

    impl Ode<4, 2> for Curved {
        fn rate(&self, x: &SVector<f64, 4>, u: &SVector<f64, 2>) -> SVector<f64, 4> {
            vector![
                x[1],
                -self.c * x[0].sin() + u[0] * x[1] + u[0] * u[0] * x[0],
                x[3] * u[0].cos(),
                x[0] * x[2] - u[0] * u[1]
            ]
        }
        fn rate_jacobians(
            &self,
            x: &SVector<f64, 4>,
            u: &SVector<f64, 2>,
            fx: &mut SMatrix<f64, 4, 4>,
            fu: &mut SMatrix<f64, 4, 2>,
        ) -> SVector<f64, 4> {
            *fx = SMatrix::<f64, 4, 4>::new(
                0.0,
                1.0,
                0.0,
                0.0,
                -self.c * x[0].cos() + u[0] * u[0],
                u[0],
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                u[0].cos(),
                x[2],
                0.0,
                x[0],
                0.0,
            );
            *fu = SMatrix::<f64, 4, 2>::new(
                0.0,
                0.0,
                x[1] + 2.0 * u[0] * x[0],
                0.0,
                -x[3] * u[0].sin(),
                0.0,
                -u[1],
                -u[0],
            );
            self.rate(x, u)
        }
    }

    impl SecondOrderOde<4, 2> for Curved {
        fn rate_lambda_hessian(
            &self,
            x: &SVector<f64, 4>,
            u: &SVector<f64, 2>,
            mu: &SVector<f64, 4>,
            hxx: &mut SMatrix<f64, 4, 4>,
            hux: &mut SMatrix<f64, 2, 4>,
            huu: &mut SMatrix<f64, 2, 2>,
        ) {
            hxx.fill(0.0);
            hxx[(0, 0)] = mu[1] * self.c * x[0].sin();
            hxx[(0, 2)] = mu[3];
            hxx[(2, 0)] = mu[3];
            hux.fill(0.0);
            hux[(0, 0)] = mu[1] * 2.0 * u[0];
            hux[(0, 1)] = mu[1];
            hux[(0, 3)] = -mu[2] * u[0].sin();
            *huu = SMatrix::<f64, 2, 2>::new(
                mu[1] * 2.0 * x[0] - mu[2] * x[3] * u[0].cos(),
                -mu[3],
                -mu[3],
                0.0,
            );
        }
    }

    impl Parameters<1> for Curved {
        fn parameters(&self) -> SVector<f64, 1> {
            vector![self.c]
        }
        fn set_parameters(&mut self, p: &SVector<f64, 1>) {
            self.c = p[0];
        }
    }

    impl ParametricOde<4, 2, 1> for Curved {
        fn rate_parameter_jacobian(
            &self,
            x: &SVector<f64, 4>,
            _u: &SVector<f64, 2>,
            fp: &mut SMatrix<f64, 4, 1>,
        ) {
            *fp = vector![0.0, -x[0].sin(), 0.0, 0.0];
        }
    }

    const POINTS: [([f64; 4], [f64; 2], [f64; 4]); 3] = [
        ([0.4, -1.2, 0.3, 0.8], [0.7, -0.5], [1.5, -2.0, 0.6, 0.9]),
        ([-2.1, 0.5, 1.7, -0.3], [-1.3, 0.9], [-0.4, 1.1, -1.8, 0.2]),
        ([1.0, 2.0, -1.0, 0.5], [0.2, 1.4], [0.3, 0.7, 1.2, -1.6]),
    ];

    #[test]
    fn the_hand_written_ode_is_right() {
        let ode = Curved { c: 9.81 };
        let opts = FdOptions::default();
        for (x, u, l) in POINTS {
            let (x, u, l) = (x.into(), u.into(), l.into());
            check::ode(&ode, &x, &u, &opts)
                .unwrap()
                .ensure(1e-7)
                .unwrap();
            check::ode_second_order(&ode, &x, &u, &l, &opts)
                .unwrap()
                .ensure(1e-7)
                .unwrap();
            check::ode_parameters(&ode, &x, &u, &opts)
                .unwrap()
                .ensure(1e-7)
                .unwrap();
        }
    }

    #[test]
    fn every_integrator_has_exact_derivatives() {
        let opts = FdOptions::default();
        for integrator in [
            Integrator::Euler,
            Integrator::SemiImplicitEuler,
            Integrator::Rk4,
        ] {
            // a large step, so the stages' couplings matter
            let model = Discretised {
                ode: Curved { c: 9.81 },
                integrator,
                dt: 0.3,
            };
            for (x, u, l) in POINTS {
                let (x, u, l) = (x.into(), u.into(), l.into());
                let r = check::dynamics(&model, &x, &u, &opts).unwrap();
                assert!(r.ensure(1e-7).is_ok(), "{integrator:?}: {r}");
                let r = check::second_order(&model, &x, &u, &l, &opts).unwrap();
                assert!(r.ensure(1e-7).is_ok(), "{integrator:?}: {r}");
                let (mut hxx, mut hux, mut huu) =
                    (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
                model.lambda_hessian(&x, &u, &l, &mut hxx, &mut hux, &mut huu);
                assert!(hxx == hxx.transpose() && huu == huu.transpose());
                let r = check::parameters(&model, &x, &u, &opts).unwrap();
                assert!(r.ensure(1e-7).is_ok(), "{integrator:?}: {r}");
            }
        }
    }

    /// What `linearize_keeping` keeps gives `lambda_hessian_kept` the bits of `lambda_hessian`,
    /// and a record of another point, of another scheme or none at all is not used (the
    /// sweep is computed again, so the result is the same).
    #[test]
    fn kept_sweeps_give_the_same_bits_and_only_where_they_hold() {
        let ode = Curved { c: 9.81 };
        let dt = 0.3;
        let blocks = || (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        for integrator in [
            Integrator::Euler,
            Integrator::SemiImplicitEuler,
            Integrator::Rk4,
        ] {
            assert_eq!(
                integrator.keeps_sensitivities(&ode),
                integrator != Integrator::Euler
            );
            let mut other = StageSensitivities::default();
            let (x1, u1): (SVector<f64, 4>, SVector<f64, 2>) =
                (POINTS[1].0.into(), POINTS[1].1.into());
            let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
            integrator.linearize_keeping(&ode, dt, &x1, &u1, &mut fx, &mut fu, &mut other);
            for (x, u, l) in POINTS {
                let (x, u, l) = (x.into(), u.into(), l.into());
                let (mut gx, mut gu) = (SMatrix::zeros(), SMatrix::zeros());
                let mut kept = StageSensitivities::default();
                let next =
                    integrator.linearize_keeping(&ode, dt, &x, &u, &mut fx, &mut fu, &mut kept);
                assert_eq!(
                    next,
                    integrator.linearize(&ode, dt, &x, &u, &mut gx, &mut gu)
                );
                assert_eq!((fx, fu), (gx, gu));
                let (mut hxx, mut hux, mut huu) = blocks();
                integrator.lambda_hessian(&ode, dt, &x, &u, &l, &mut hxx, &mut hux, &mut huu);
                let expected = (hxx, hux, huu);
                for record in [&kept, &other, &StageSensitivities::default()] {
                    let (mut hxx, mut hux, mut huu) = blocks();
                    integrator.lambda_hessian_kept(
                        &ode, dt, &x, &u, &l, record, &mut hxx, &mut hux, &mut huu,
                    );
                    assert_eq!((hxx, hux, huu), expected, "{integrator:?}");
                }
                let held = kept.holds(integrator.stages(), &x, &u);
                assert_eq!(held, integrator.keeps_sensitivities(&ode), "{integrator:?}");
                assert!(!other.holds(integrator.stages(), &x, &u) || x == x1);
                // another scheme's record of the same point is not this scheme's sweep
                assert!(!kept.holds(integrator.stages() + 1, &x, &u));
            }
        }
    }

    #[test]
    fn steps_are_the_textbook_schemes() {
        let ode = Curved { c: 2.0 };
        let (x, u) = (vector![0.4, -1.2, 0.3, 0.8], vector![0.7, -0.5]);
        let dt = 0.1;
        let f = |x: &SVector<f64, 4>| ode.rate(x, &u);
        let euler = x + dt * f(&x);
        let k1 = f(&x);
        let k2 = f(&(x + dt / 2.0 * k1));
        let k3 = f(&(x + dt / 2.0 * k2));
        let k4 = f(&(x + dt * k3));
        let rk4 = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        let v_next = vector![x[2] + dt * k1[2], x[3] + dt * k1[3]];
        let k2 = f(&vector![x[0], x[1], v_next[0], v_next[1]]);
        let semi = vector![x[0] + dt * k2[0], x[1] + dt * k2[1], v_next[0], v_next[1]];
        for (integrator, expected) in [
            (Integrator::Euler, euler),
            (Integrator::Rk4, rk4),
            (Integrator::SemiImplicitEuler, semi),
        ] {
            let got = integrator.step(&ode, dt, &x, &u);
            assert!(
                (got - expected).amax() <= 1e-15 * (1.0 + expected.amax()),
                "{integrator:?}: {got} vs {expected}"
            );
            let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
            assert_eq!(
                integrator.linearize(&ode, dt, &x, &u, &mut fx, &mut fu),
                got
            );
        }
    }

    #[test]
    fn a_wrong_ode_hessian_is_caught_through_the_integrator() {
        // the integrators' own consistency would not reveal a wrong ODE Hessian; the check of
        // the discrete map against differences of its Jacobians does
        struct Wrong(Curved);
        impl Ode<4, 2> for Wrong {
            fn rate(&self, x: &SVector<f64, 4>, u: &SVector<f64, 2>) -> SVector<f64, 4> {
                self.0.rate(x, u)
            }
            fn rate_jacobians(
                &self,
                x: &SVector<f64, 4>,
                u: &SVector<f64, 2>,
                fx: &mut SMatrix<f64, 4, 4>,
                fu: &mut SMatrix<f64, 4, 2>,
            ) -> SVector<f64, 4> {
                self.0.rate_jacobians(x, u, fx, fu)
            }
        }
        impl SecondOrderOde<4, 2> for Wrong {
            fn rate_lambda_hessian(
                &self,
                x: &SVector<f64, 4>,
                u: &SVector<f64, 2>,
                mu: &SVector<f64, 4>,
                hxx: &mut SMatrix<f64, 4, 4>,
                hux: &mut SMatrix<f64, 2, 4>,
                huu: &mut SMatrix<f64, 2, 2>,
            ) {
                self.0.rate_lambda_hessian(x, u, mu, hxx, hux, huu);
                hux[(1, 3)] += 0.1;
            }
        }
        let model = Discretised {
            ode: Wrong(Curved { c: 9.81 }),
            integrator: Integrator::Rk4,
            dt: 0.3,
        };
        let (x, u, l) = POINTS[0];
        let r = check::second_order(
            &model,
            &x.into(),
            &u.into(),
            &l.into(),
            &FdOptions::default(),
        )
        .unwrap();
        assert!(r.ensure(1e-6).is_err());
    }
}
