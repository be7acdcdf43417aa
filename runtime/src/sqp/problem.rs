//! The nonlinear optimal-control problem an SQP solves: dynamics, costs, stage and terminal
//! constraints, box bounds on states and controls.

use nalgebra::SVector;

use crate::model::Unconstrained;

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
        let mut sum = 0.0;
        for i in 0..N {
            sum += (self.lower[i] - v[i]).max(0.0) + (v[i] - self.upper[i]).max(0.0);
        }
        sum
    }
}

/// `min sum_t l(x_t, u_t, t) + lf(x_T)` subject to `x_{t+1} = F(x_t, u_t)`, `x_0 = x0`, the
/// stage constraint `c(x_t, u_t, t)` at `t = 0 .. T-1`, the terminal constraint `c_T(x_T)`
/// (rows `= 0` or `<= 0`, [`crate::model::ConstraintKind`]), state bounds at the knots
/// `1 ..= T` (`x_0` is given: no choice of controls moves it) and control bounds at
/// `0 .. T-1`.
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
            control_bounds: self.control_bounds,
        }
    }
}
