//! The problems of the side-by-side comparison with Crocoddyl, defined as the peer program
//! `peers/crocoddyl_bench.py` defines them (its module doc), once for the
//! examples, their tests and the timing binary `peer_crocoddyl`, with Crocoddyl 3.2.1's
//! reference figures.
//!
//! # Counting iterations, and when to stop
//!
//! Crocoddyl counts the iterations it executes: each is `calcDiff`, a backward pass and a line
//! search. Its `SolverDDP` stops *after* the iteration whose backward pass found the expected
//! reduction of a full step, `|d1 + d2 / 2|`, below `th_stop = 1e-9` (its `stoppingCriteria`;
//! it takes that last, tiny step too). [`Solution::iterations`] counts the steps taken before
//! the backward pass that finds convergence, which then ends the solve without a step. So the
//! same run is `iterations + 1` in Crocoddyl's count ([`crocoddyl_count`]): a
//! linear-quadratic problem is 1 here and 2 there. Both count backward passes, which is what a
//! time per iteration divides by.
//!
//! Our default [`Options`] stop later (expected reduction below `1e-10` *and* every `|Q_u|`
//! below `1e-6`); [`crocoddyl_stopping`] is Crocoddyl's rule in our options, under which the
//! two solvers stop at the same backward pass. The step Crocoddyl still takes there changes
//! the cost by less than `1e-9`.
//!
//! # Which of our methods is Crocoddyl's `SolverDDP`
//!
//! Crocoddyl's `SolverDDP` builds `Q` from the first derivatives of the dynamics only (no
//! `d2 F` term; its costs supply exact Hessians), which is [`Method::Ilqr`] here. Our
//! [`Method::Ddp`] adds the second-order dynamics term; on these problems it reaches the same
//! optimum, but far from it the term (contracted with a large co-state) makes `Q_uu`
//! indefinite, and the regularisation that follows costs iterations: 10, 16 and 17 in
//! Crocoddyl's count on the unicycle (T = 20, 100) and the arm, against iLQR's 8, 9 and 8.

use costate::ddp::{
    DdpError, LineSearch, Options, Problem, Regularization, RegularizationRule, Solution, Solver,
    WarmStart,
};
use costate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
use costate::nalgebra::{SMatrix, SVector};

use crate::ExampleError;
use crate::models::{arm2, unicycle};
use crate::ocp::Method;
use crate::problems::Ocp;

/// Crocoddyl 3.2.1's stopping rule as our [`Options`]: the expected reduction of a full step
/// below `th_stop = 1e-9`, and no test on the gradient (see the module docs).
pub fn crocoddyl_stopping() -> Options {
    Options {
        reduction_tolerance: 1e-9,
        gradient_tolerance: f64::MAX,
        ..Options::default()
    }
}

/// [`crocoddyl_stopping`] with the rest of Crocoddyl 3.2.1's solver settings, as our
/// [`Options`]: the regularisation from `init_reg` (given: `SolverFDDP::solve(xs, us, maxiter,
/// false, init_reg)`; `None`, its default, starts at `reg_min`) within `[reg_min, reg_max] =
/// [1e-9, 1e9]` by factors of 10 (`reg_incfactor`, `reg_decfactor`), moved by step length
/// (lowered after a step longer than `th_stepdec = 0.5`, raised after one of `th_stepinc =
/// 0.01` or shorter: [`RegularizationRule::CROCODDYL`]) and added to `V_xx` as well (its
/// `preg`), and ten step lengths `1 .. 2^-9` (its `alphas`) accepted at `th_acceptstep = 0.1`
/// of the expected reduction. Our iLQR is then Crocoddyl's `SolverDDP` iteration for
/// iteration (`examples/tests/arm2.rs`, `examples/tests/unicycle.rs`). On the TALOS arm
/// benchmark (`examples/talos_arm.rs`, `init_reg = 0.1`) our FDDP reaches Crocoddyl's
/// optimum, where our default settings reach another local one (8.7467 against 7.1168), in
/// 35 iterations in Crocoddyl's count against its 53: from that gapped start the paths differ.
pub fn crocoddyl_solver(max_iterations: usize, init_reg: Option<f64>) -> Options {
    const REG_MIN: f64 = 1e-9;
    Options {
        max_iterations,
        regularization: Regularization {
            initial: init_reg.unwrap_or(REG_MIN),
            min: REG_MIN,
            max: 1e9,
            factor: 10.0,
            rule: RegularizationRule::CROCODDYL,
        },
        regularize_value_hessian: true,
        line_search: LineSearch {
            min_step: 0.5f64.powi(9),
            acceptance: 0.1,
            ..LineSearch::default()
        },
        ..crocoddyl_stopping()
    }
}

/// What Crocoddyl reports for one problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// The optimal cost.
    pub cost: f64,
    /// Iterations, in Crocoddyl's count (see the module docs).
    pub iterations: usize,
}

/// A solution's iterations in Crocoddyl's count: the steps taken plus the final backward
/// pass that found convergence (see the module docs).
pub fn crocoddyl_count(solution: &Solution) -> usize {
    solution.iterations + 1
}

/// Crocoddyl's optimal trajectory of one problem, from the committed fixture
/// `examples/tests/fixtures/crocoddyl_trajectories.json` (what `unicycle.py` and `two_link.py`
/// export).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTrajectory<const NX: usize, const NU: usize> {
    /// Its cost.
    pub cost: f64,
    /// `x_0 .. x_T`.
    pub states: Vec<SVector<f64, NX>>,
    /// `u_0 .. u_{T-1}`.
    pub controls: Vec<SVector<f64, NU>>,
}

/// Crocoddyl's optimal trajectory named `name` (`unicycle_T20`, `unicycle_T100`, `arm2_T100`).
pub fn reference_trajectory<const NX: usize, const NU: usize>(
    name: &str,
) -> Result<ReferenceTrajectory<NX, NU>, ExampleError> {
    let f = Fixture::parse(
        "crocoddyl_trajectories.json",
        include_str!("../tests/fixtures/crocoddyl_trajectories.json"),
    )?;
    let list = |key: &str| {
        f.value
            .pointer(&format!("/{name}/{key}"))
            .and_then(|v| v.as_array())
            .map_or(0, Vec::len)
    };
    Ok(ReferenceTrajectory {
        cost: f.number(&format!("/{name}/cost"))?,
        states: (0..list("xs"))
            .map(|t| f.vector(&format!("/{name}/xs/{t}")))
            .collect::<Result<_, _>>()?,
        controls: (0..list("us"))
            .map(|t| f.vector(&format!("/{name}/us/{t}")))
            .collect::<Result<_, _>>()?,
    })
}

/// A parsed JSON fixture, read by JSON pointer into fixed-size vectors and matrices.
struct Fixture {
    file: &'static str,
    value: serde_json::Value,
}

impl Fixture {
    fn parse(file: &'static str, text: &str) -> Result<Self, ExampleError> {
        let value = serde_json::from_str(text)
            .map_err(|e| ExampleError::Fixture(format!("{file}: {e}")))?;
        Ok(Self { file, value })
    }

    fn error(&self, what: String) -> ExampleError {
        ExampleError::Fixture(format!("{}: {what}", self.file))
    }

    fn number(&self, pointer: &str) -> Result<f64, ExampleError> {
        self.value
            .pointer(pointer)
            .and_then(|v| v.as_f64())
            .ok_or_else(|| self.error(format!("`{pointer}` is not a number")))
    }

    /// The numbers of the list at `pointer`.
    fn numbers(&self, pointer: &str) -> Option<Vec<f64>> {
        self.value
            .pointer(pointer)?
            .as_array()?
            .iter()
            .map(|e| e.as_f64())
            .collect()
    }

    fn vector<const N: usize>(&self, pointer: &str) -> Result<SVector<f64, N>, ExampleError> {
        self.numbers(pointer)
            .filter(|x| x.len() == N)
            .map(|x| SVector::from_column_slice(&x))
            .ok_or_else(|| self.error(format!("`{pointer}` is not {N} numbers")))
    }

    /// The matrix at `pointer`, a list of rows.
    fn matrix<const R: usize, const C: usize>(
        &self,
        pointer: &str,
    ) -> Result<SMatrix<f64, R, C>, ExampleError> {
        let rows: Option<Vec<Vec<f64>>> = (0..R)
            .map(|i| {
                self.numbers(&format!("{pointer}/{i}"))
                    .filter(|r| r.len() == C)
            })
            .collect();
        let extra = self.value.pointer(&format!("{pointer}/{R}")).is_some();
        match rows {
            Some(r) if !extra => Ok(SMatrix::from_fn(|i, j| r[i][j])),
            _ => Err(self.error(format!("`{pointer}` is not {R} x {C}"))),
        }
    }
}

/// Crocoddyl's unicycle example: `ActionModelUnicycle` driven from `x0 = (-1, -1, 1)` to the
/// origin, `T = 20` and `T = 100`, from `u = 0` (its `rollout_zero_u` start, which reaches the
/// same optimum in the same iterations as its `example_default`).
pub mod unicycle_problem {
    use super::*;

    /// The initial state.
    pub const X0: [f64; 3] = [-1.0, -1.0, 1.0];

    /// The horizons solved.
    pub const HORIZONS: [usize; 2] = [20, 100];

    /// Crocoddyl's figures for horizon `horizon` (DDP = FDDP), `None` for other horizons.
    pub fn reference(horizon: usize) -> Option<Reference> {
        match horizon {
            20 => Some(Reference {
                cost: 249.560897930826,
                iterations: 8,
            }),
            100 => Some(Reference {
                cost: 250.03931997320245,
                iterations: 9,
            }),
            _ => None,
        }
    }

    /// Crocoddyl's `u_0` and `x_T` at the optimum for `horizon` (the entries it prints as
    /// about 0 are given as 0).
    pub fn reference_endpoints(horizon: usize) -> Option<([f64; 2], [f64; 3])> {
        match horizon {
            20 => Some((
                [9.41947771622727, -5.60450185416942],
                [1.5e-8, -0.0235241437, 2.8e-9],
            )),
            100 => Some((
                [9.58037333014469, -5.50282786459124],
                [0.0, -0.00508447411, 0.0],
            )),
            _ => None,
        }
    }

    /// The warm start: `u = 0` at every knot.
    pub fn warm_start(horizon: usize) -> Vec<SVector<f64, 2>> {
        vec![SVector::zeros(); horizon]
    }

    /// The problem over `horizon` steps, from [`X0`] and [`warm_start`].
    pub fn definition(
        horizon: usize,
    ) -> Ocp<unicycle::Model, unicycle::Running, unicycle::Terminal, 3, 2> {
        Ocp {
            model: unicycle::Model,
            running: unicycle::Running::default(),
            terminal: unicycle::Terminal::default(),
            bounds: None,
            x0: SVector::from(X0),
            guess: warm_start(horizon),
        }
    }
}

/// `two_link.py`'s swing of the 2-link arm from horizontal (`x0 = 0`) to upright, `T = 100`,
/// `dt = 0.01`, from the gravity-compensating torque `g(q0)` at every knot (its
/// `gravity_comp` start: the rollout stays at `x0`).
pub mod arm2_problem {
    use super::*;

    /// The horizon.
    pub const HORIZON: usize = 100;

    /// The initial state: horizontal, at rest.
    pub const X0: [f64; 4] = [0.0; 4];

    /// Crocoddyl's figures (DDP = FDDP, `gravity_comp` start).
    pub const REFERENCE: Reference = Reference {
        cost: 1.5190678093703933,
        iterations: 8,
    };

    /// Crocoddyl's `x_T` and `u_0` at the optimum.
    pub const REFERENCE_ENDPOINTS: ([f64; 4], [f64; 2]) = (
        [
            1.569846848722599,
            -0.0003895716760989028,
            0.002690709592728019,
            0.0011136847794223081,
        ],
        [102.06380670843404, 19.915514729121533],
    );

    /// The torque that holds the arm still at `q`: `g(q) = (2 g0 c1 + g0 c12, g0 c12)`.
    pub fn gravity_torque(q: [f64; 2]) -> SVector<f64, 2> {
        let c12 = (q[0] + q[1]).cos();
        SVector::from([2.0 * arm2::G * q[0].cos() + arm2::G * c12, arm2::G * c12])
    }

    /// The warm start: `g(q0)` at every knot.
    pub fn warm_start(horizon: usize) -> Vec<SVector<f64, 2>> {
        vec![gravity_torque([X0[0], X0[1]]); horizon]
    }

    /// The swing over [`HORIZON`] steps, from [`X0`] and [`warm_start`].
    pub fn definition() -> Ocp<arm2::Model, arm2::Running, arm2::Terminal, 4, 2> {
        Ocp {
            model: arm2::Model,
            running: arm2::Running::default(),
            terminal: arm2::Terminal::default(),
            bounds: None,
            x0: SVector::from(X0),
            guess: warm_start(HORIZON),
        }
    }
}

/// `lqr.py`'s seeded dense linear-quadratic problem with `nx = 12`, `nu = 4` (seed 11211),
/// read from the committed fixture `examples/tests/fixtures/lqr_nx12_nu4.json` (its problem
/// data and Crocoddyl's optima, trimmed from the peer's export).
pub mod lqr_problem {
    use super::*;

    /// The state dimension.
    pub const NX: usize = 12;
    /// The control dimension.
    pub const NU: usize = 4;
    /// The horizons solved.
    pub const HORIZONS: [usize; 2] = [100, 1000];

    const FILE: &str = "lqr_nx12_nu4.json";
    const FIXTURE: &str = include_str!("../tests/fixtures/lqr_nx12_nu4.json");

    /// Per node, with no `dt`: `x+ = A x + B u`, running cost `0.5 x'Qx + 0.5 u'Ru + x'Nu`,
    /// terminal cost `0.5 x'Qx` (the same `Q`), from `x0`.
    #[derive(Debug, Clone)]
    pub struct Lqr {
        /// `A`, `B`.
        pub dynamics: LinearDynamics<NX, NU>,
        /// `Q`, `R` and the cross weight `N`.
        pub cost: QuadraticCost<NX, NU>,
        /// `Q` again.
        pub terminal: QuadraticTerminalCost<NX>,
        /// The initial state.
        pub x0: SVector<f64, NX>,
        /// Crocoddyl's optimal cost for `T = 100` and `T = 1000`.
        pub reference_costs: [f64; 2],
        /// Crocoddyl's optimal `u_0` for `T = 100` and `T = 1000`.
        pub reference_u0: [SVector<f64, NU>; 2],
    }

    impl Lqr {
        /// The problem of the committed fixture.
        pub fn load() -> Result<Self, ExampleError> {
            let f = Fixture::parse(FILE, FIXTURE)?;
            let q = f.matrix::<NX, NX>("/Q")?;
            let mut cost = QuadraticCost::new(q, f.matrix::<NU, NU>("/R")?);
            cost.n = f.matrix::<NX, NU>("/N")?;
            let [short, long] = HORIZONS.map(|t| format!("/solutions/{t}"));
            Ok(Self {
                dynamics: LinearDynamics::new(f.matrix("/A")?, f.matrix("/B")?),
                cost,
                terminal: QuadraticTerminalCost::new(q, SVector::zeros()),
                x0: f.vector("/x0")?,
                reference_costs: [
                    f.number(&format!("{short}/cost"))?,
                    f.number(&format!("{long}/cost"))?,
                ],
                reference_u0: [
                    f.vector(&format!("{short}/u0"))?,
                    f.vector(&format!("{long}/u0"))?,
                ],
            })
        }

        /// The problem for a solver.
        pub fn problem(
            &self,
        ) -> Problem<'_, LinearDynamics<NX, NU>, QuadraticCost<NX, NU>, QuadraticTerminalCost<NX>, NU>
        {
            Problem::new(&self.dynamics, &self.cost, &self.terminal)
        }

        /// Crocoddyl's start: `x_t = x0` at every knot (not a rollout: the gaps close in the
        /// first step) and `u = 0`.
        pub fn warm_start(&self, horizon: usize) -> (Vec<SVector<f64, NX>>, Vec<SVector<f64, NU>>) {
            (vec![self.x0; horizon + 1], vec![SVector::zeros(); horizon])
        }

        /// Solves over the solver's horizon by `method` from [`Lqr::warm_start`].
        pub fn solve(
            &self,
            method: Method,
            solver: &mut Solver<NX, NU>,
            options: &Options,
        ) -> Result<Solution, DdpError> {
            let (xs, us) = self.warm_start(solver.horizon());
            solver.solve(
                method,
                &self.problem(),
                &self.x0,
                WarmStart::Trajectory {
                    states: &xs,
                    controls: &us,
                },
                options,
            )
        }
    }
}
