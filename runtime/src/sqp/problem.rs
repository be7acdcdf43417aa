//! The nonlinear optimal-control problem an SQP solves: dynamics, costs, stage and terminal
//! constraints, box bounds on states and controls.

use nalgebra::SVector;

use crate::model::Unconstrained;
use crate::qp::Penalty;

/// Box bounds `lower <= v <= upper`, componentwise (an infinite entry leaves its side free).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds<const N: usize> {
    /// Lower bounds.
    pub lower: SVector<f64, N>,
    /// Upper bounds.
    pub upper: SVector<f64, N>,
}

impl<const N: usize> Bounds<N> {
    /// No bound on any component.
    pub fn free() -> Self {
        Self {
            lower: SVector::repeat(f64::NEG_INFINITY),
            upper: SVector::repeat(f64::INFINITY),
        }
    }

    /// How far `v` is outside the box, summed over the components (the l1 violation).
    pub(crate) fn violation(&self, v: &SVector<f64, N>) -> f64 {
        self.priced(v, &Penalty::hard()).0
    }

    /// `v`'s violations of the hard components summed (the l1 violation), and the price of
    /// the soft ones' (`penalty`).
    pub(crate) fn priced(&self, v: &SVector<f64, N>, penalty: &Penalty<N>) -> (f64, f64) {
        let (mut hard, mut price) = (0.0, 0.0);
        for i in 0..N {
            for sigma in [self.lower[i] - v[i], v[i] - self.upper[i]] {
                if sigma > 0.0 {
                    if penalty.is_soft(i) {
                        price += penalty.cost(i, sigma);
                    } else {
                        hard += sigma;
                    }
                }
            }
        }
        (hard, price)
    }
}

/// `min sum_t l(x_t, u_t, t) + lf(x_T)` subject to `x_{t+1} = F(x_t, u_t)`, `x_0 = x0`, the
/// stage constraint `c(x_t, u_t, t)` at `t = 0 .. T-1`, the terminal constraint `c_T(x_T)`
/// (rows `= 0` or `<= 0`, [`crate::model::ConstraintKind`]), state bounds at the knots
/// `1 ..= T` (`x_0` is given: no choice of controls moves it) and control bounds at
/// `0 .. T-1`. State bounds may be soft ([`Problem::with_soft_state_bounds`]): the
/// objective then includes the price of their violations, and a push that breaks them leaves
/// a problem with a solution.
#[derive(Debug, Clone, Copy)]
pub struct Problem<
    'a,
    M,
    C,
    T,
    const NX: usize,
    const NU: usize,
    K = Unconstrained,
    KT = Unconstrained,
> {
    /// The dynamics `F`.
    pub dynamics: &'a M,
    /// The stage cost `l`.
    pub cost: &'a C,
    /// The terminal cost `lf`.
    pub terminal: &'a T,
    /// The stage constraint `c` ([`Unconstrained`]: none).
    pub stage_constraint: &'a K,
    /// The terminal constraint `c_T` ([`Unconstrained`]: none).
    pub terminal_constraint: &'a KT,
    /// Bounds on the states `x_1 .. x_T` ([`Bounds::free`]: none).
    pub state_bounds: Bounds<NX>,
    /// The price of violating [`Problem::state_bounds`], per component and side
    /// ([`Penalty::hard`]: not to be violated).
    pub state_penalty: Penalty<NX>,
    /// Bounds on the controls `u_0 .. u_{T-1}`.
    pub control_bounds: Bounds<NU>,
}

impl<'a, M, C, T, const NX: usize, const NU: usize> Problem<'a, M, C, T, NX, NU> {
    /// An unconstrained problem: no constraint, no bound.
    pub fn new(dynamics: &'a M, cost: &'a C, terminal: &'a T) -> Self {
        Self {
            dynamics,
            cost,
            terminal,
            stage_constraint: &Unconstrained,
            terminal_constraint: &Unconstrained,
            state_bounds: Bounds::free(),
            state_penalty: Penalty::hard(),
            control_bounds: Bounds::free(),
        }
    }
}

impl<'a, M, C, T, const NX: usize, const NU: usize, K, KT> Problem<'a, M, C, T, NX, NU, K, KT> {
    /// The same problem with bounds on the states `x_1 .. x_T`.
    pub fn with_state_bounds(mut self, lower: SVector<f64, NX>, upper: SVector<f64, NX>) -> Self {
        self.state_bounds = Bounds { lower, upper };
        self
    }

    /// The same problem with soft bounds on the states `x_1 .. x_T`: each component's
    /// violation `sigma` (per side) costs `penalty.l1 sigma + 0.5 penalty.l2 sigma^2` in the
    /// objective instead of being forbidden (infinite `l1`: that component hard). The
    /// linear weight makes the penalty exact: where the hard problem is feasible and `l1`
    /// exceeds its bounds' multipliers, the solutions agree. In MPC a state limit that a
    /// disturbance has already broken otherwise makes the first QP infeasible.
    pub fn with_soft_state_bounds(
        mut self,
        lower: SVector<f64, NX>,
        upper: SVector<f64, NX>,
        penalty: Penalty<NX>,
    ) -> Self {
        self.state_bounds = Bounds { lower, upper };
        self.state_penalty = penalty;
        self
    }

    /// The same problem with bounds on the controls.
    pub fn with_control_bounds(mut self, lower: SVector<f64, NU>, upper: SVector<f64, NU>) -> Self {
        self.control_bounds = Bounds { lower, upper };
        self
    }

    /// The same problem with a stage and a terminal constraint (use
    /// [`Unconstrained`] for the one there is not).
    pub fn with_constraints<K2, KT2>(
        self,
        stage: &'a K2,
        terminal: &'a KT2,
    ) -> Problem<'a, M, C, T, NX, NU, K2, KT2> {
        Problem {
            dynamics: self.dynamics,
            cost: self.cost,
            terminal: self.terminal,
            stage_constraint: stage,
            terminal_constraint: terminal,
            state_bounds: self.state_bounds,
            state_penalty: self.state_penalty,
            control_bounds: self.control_bounds,
        }
    }
}
