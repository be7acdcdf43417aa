//! `costate::sqp` on problems whose answer is known without it: a linear-quadratic problem
//! (one SQP iteration from any guess equals `lqr::finite`'s solution), a bounded one (equals
//! the QP's), the pendulum's torque-limited swing-up (the KKT conditions at the result,
//! checked here from the model alone), and the statuses and errors of bad input: an
//! infeasible linearisation, a model returning NaN, wrong lengths, NaN guesses, too many
//! rows. The nonlinear constrained comparison with CasADi + Ipopt is the cart-pole on a
//! track, `examples/tests/cartpole_track.rs`.

mod common;

use common::pendulum::Pendulum;
use costate::ddp::{Argument, Fixed, Quantity, Setting, WarmStart};
use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate::model::{
    ConstraintKind, Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost,
    SecondOrderDynamics, StageConstraint, TerminalConstraint, TerminalCost, TerminalDerivatives,
    Unconstrained,
};
use costate::nalgebra::{SMatrix, SVector, matrix, vector};
use costate::qp::{self, InitialState, OcpQp, Qp, Start};
use costate::sqp::{Hessian, Options, Problem, RealTimeSqp, Solution, Sqp, SqpError, Status};

/// A seeded stream of uniform `[-1, 1)` numbers.
fn stream(seed: u64) -> impl FnMut() -> f64 {
    let mut g = costate::adp::plant::ProbingNoise::new(1.0, seed);
    move || g.sample()
}

/// A random LQ problem: affine dynamics, a cost with a cross term.
fn lq(
    seed: u64,
) -> (
    LinearDynamics<4, 2>,
    QuadraticCost<4, 2>,
    QuadraticTerminalCost<4>,
) {
    let mut g = stream(seed);
    let mut m = LinearDynamics::new(
        SMatrix::identity() + SMatrix::from_fn(|_, _| 0.2 * g()),
        SMatrix::from_fn(|_, _| g()),
    );
    m.c = SVector::from_fn(|_, _| 0.1 * g());
    let h = SMatrix::<f64, 6, 6>::from_fn(|_, _| g());
    let c = h * h.transpose() * 0.2 + SMatrix::<f64, 6, 6>::identity() * 0.1;
    let mut cost = QuadraticCost::new(
        c.fixed_view::<4, 4>(0, 0).into_owned(),
        c.fixed_view::<2, 2>(4, 4).into_owned(),
    );
    cost.n = c.fixed_view::<4, 2>(0, 4).into_owned();
    let h = SMatrix::<f64, 4, 4>::from_fn(|_, _| g());
    let terminal =
        QuadraticTerminalCost::new(h * h.transpose() + SMatrix::identity(), SVector::zeros());
    (m, cost, terminal)
}

/// Random states and controls: a guess far from any trajectory of the dynamics.
fn random_guess(seed: u64, horizon: usize) -> (Vec<SVector<f64, 4>>, Vec<SVector<f64, 2>>) {
    let mut g = stream(seed);
    let xs = (0..=horizon)
        .map(|_| SVector::from_fn(|_, _| 3.0 * g()))
        .collect();
    let us = (0..horizon)
        .map(|_| SVector::from_fn(|_, _| 3.0 * g()))
        .collect();
    (xs, us)
}

#[test]
fn lq_problem_is_solved_in_one_iteration_equal_to_lqr() {
    let horizon = 30;
    let (m, cost, terminal) = lq(11);
    let x0 = vector![0.5, -1.0, 0.3, 0.8];
    let stage = Stage {
        a: m.a,
        b: m.b,
        f: m.c,
        cxx: cost.q,
        cxu: cost.n,
        cuu: cost.r,
        cx: SVector::zeros(),
        cu: SVector::zeros(),
    };
    let stages = vec![stage; horizon];
    let lqr_terminal = Terminal {
        vxx: terminal.q,
        vx: SVector::zeros(),
    };
    let mut lqr = FiniteHorizonLqr::<4, 2>::new(horizon);
    lqr.backward(&stages, &lqr_terminal).unwrap();
    let mut xs = vec![SVector::zeros(); horizon + 1];
    let mut us = vec![SVector::zeros(); horizon];
    let lqr_cost = lqr
        .rollout(&stages, &lqr_terminal, &x0, &mut xs, &mut us)
        .unwrap();

    let (states, controls) = random_guess(5, horizon);
    let problem = Problem::new(&m, &cost, &terminal);
    let mut sqp = Sqp::<4, 2, 0>::new(horizon);
    let warm = WarmStart::Trajectory {
        states: &states,
        controls: &controls,
    };
    let sol = sqp
        .solve(Hessian::Exact, &problem, &x0, warm, &Options::default())
        .unwrap();
    assert_eq!(sol.status, Status::Converged, "{:#?}", sqp.log());
    assert_eq!(sol.iterations, 1);
    assert_eq!(sqp.log()[0].alpha, 1.0);
    let scale = 1.0 + xs.iter().map(|x| x.amax()).fold(0.0, f64::max);
    for t in 0..=horizon {
        assert!((sqp.states()[t] - xs[t]).amax() <= 1e-9 * scale, "x_{t}");
    }
    for t in 0..horizon {
        assert!((sqp.controls()[t] - us[t]).amax() <= 1e-9 * scale, "u_{t}");
    }
    assert!(
        (sol.cost - lqr_cost).abs() <= 1e-9 * lqr_cost.abs(),
        "{} {lqr_cost}",
        sol.cost
    );
    assert!(sol.violation <= 1e-10);
    // Gauss-Newton is the same Hessian on affine dynamics
    let gn = sqp
        .gauss_newton(&problem, &x0, warm, &Options::default())
        .unwrap();
    assert!(gn.converged() && gn.iterations == 1);
}

#[test]
fn bounded_lq_problem_equals_the_qp() {
    let horizon = 25;
    let (m, cost, terminal) = lq(3);
    let x0 = vector![1.0, -1.0, 0.5, 0.8];
    let (u_lo, u_hi) = (vector![-0.3, -0.2], vector![0.3, 0.25]);
    let (x_lo, x_hi) = (SVector::repeat(-0.9), SVector::repeat(0.95));
    let problem = Problem::new(&m, &cost, &terminal)
        .with_control_bounds(u_lo, u_hi)
        .with_state_bounds(x_lo, x_hi);
    // the same QP written directly
    let mut direct = OcpQp::<4, 2, 0>::new(horizon);
    direct.x0 = InitialState::Fixed(x0);
    for (t, k) in direct.knots_mut().iter_mut().enumerate() {
        k.lxx = if t < horizon { cost.q } else { terminal.q };
        if t < horizon {
            (k.lux, k.luu, k.a, k.b, k.f) = (cost.n.transpose(), cost.r, m.a, m.b, m.c);
            (k.u_lower, k.u_upper) = (u_lo, u_hi);
        }
        if t > 0 {
            (k.x_lower, k.x_upper) = (x_lo, x_hi);
        }
    }
    let mut qp = Qp::<4, 2, 0>::new(horizon);
    let report = qp
        .solve(&direct, &qp::Options::default(), Start::Cold)
        .unwrap();
    assert_eq!(report.status, qp::Status::Solved);
    assert!(
        qp.multipliers()
            .iter()
            .any(|l| l.u.upper.amax() > 1e-3 || l.u.lower.amax() > 1e-3)
    );

    let (states, controls) = random_guess(8, horizon);
    let mut sqp = Sqp::<4, 2, 0>::new(horizon);
    let warm = WarmStart::Trajectory {
        states: &states,
        controls: &controls,
    };
    let sol = sqp
        .solve(Hessian::Exact, &problem, &x0, warm, &Options::default())
        .unwrap();
    assert_eq!(sol.status, Status::Converged, "{:#?}", sqp.log());
    assert!(sol.iterations <= 3, "{}", sol.iterations);
    for t in 0..=horizon {
        assert!((sqp.states()[t] - qp.states()[t]).amax() <= 1e-7, "x_{t}");
    }
    assert!((sol.cost - report.cost).abs() <= 1e-8 * report.cost.abs());
    // the same with Fixed storage
    let mut fixed = Sqp::<4, 2, 0, Fixed<26>>::fixed();
    let again = fixed
        .solve(Hessian::Exact, &problem, &x0, warm, &Options::default())
        .unwrap();
    assert_eq!(again, sol);
}

/// A cost on the pendulum: effort and the distance to upright at the end.
struct SwingUp;

impl costate::model::StageCost<2, 1> for SwingUp {
    fn value(&self, _: usize, _: &SVector<f64, 2>, u: &SVector<f64, 1>) -> f64 {
        0.05 * u[0] * u[0]
    }

    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        d: &mut costate::model::StageDerivatives<2, 1>,
    ) -> f64 {
        *d = Default::default();
        d.lu[0] = 0.1 * u[0];
        d.luu[(0, 0)] = 0.1;
        self.value(t, x, u)
    }
}

/// Upright at rest at the end, as an equality (2 rows).
struct Upright;

impl TerminalConstraint<2, 2> for Upright {
    fn kinds(&self) -> [ConstraintKind; 2] {
        [ConstraintKind::Equality; 2]
    }

    fn value(&self, x: &SVector<f64, 2>) -> SVector<f64, 2> {
        vector![x[0] - core::f64::consts::PI, x[1]]
    }

    fn jacobian(&self, x: &SVector<f64, 2>, cx: &mut SMatrix<f64, 2, 2>) -> SVector<f64, 2> {
        *cx = SMatrix::identity();
        self.value(x)
    }
}

/// `omega <= 10` along the way: a stage row.
struct RateLimit;

impl StageConstraint<2, 1, 1> for RateLimit {
    fn kinds(&self) -> [ConstraintKind; 1] {
        [ConstraintKind::Inequality]
    }

    fn value(&self, _: usize, x: &SVector<f64, 2>, _: &SVector<f64, 1>) -> SVector<f64, 1> {
        vector![x[1] - 10.0]
    }

    fn jacobians(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        cx: &mut SMatrix<f64, 1, 2>,
        cu: &mut SMatrix<f64, 1, 1>,
    ) -> SVector<f64, 1> {
        *cx = matrix![0.0, 1.0];
        *cu = SMatrix::zeros();
        self.value(t, x, u)
    }
}

/// The pendulum swung up with `|u| <= 8` (holding it horizontal takes 9.81) in 100 steps of
/// 0.05 s, upright at rest at the end as an equality, from hanging down at rest (zero torque: a
/// straight line of states to upright linearises into an infeasible QP here).
fn pendulum_swing_up(sqp: &mut Sqp<2, 1, 2>, hessian: Hessian) -> Solution {
    let horizon = sqp.horizon();
    let m = Pendulum::new();
    let terminal = QuadraticTerminalCost::new(SMatrix::zeros(), SVector::zeros());
    let problem = Problem::new(&m, &SwingUp, &terminal)
        .with_constraints(&RateLimit, &Upright)
        .with_control_bounds(vector![-8.0], vector![8.0]);
    let controls = vec![SVector::zeros(); horizon];
    let warm = WarmStart::Controls(&controls);
    sqp.solve(
        hessian,
        &problem,
        &SVector::zeros(),
        warm,
        &Options::default(),
    )
    .unwrap()
}

#[test]
fn pendulum_swing_up_meets_the_kkt_conditions() {
    let horizon = 100;
    let mut sqp = Sqp::<2, 1, 2>::new(horizon);
    let sol = pendulum_swing_up(&mut sqp, Hessian::Exact);
    for line in sqp.log() {
        println!("{line}");
    }
    assert_eq!(sol.status, Status::Converged, "{sol:?}");
    assert!(sol.violation <= 1e-10);
    // the KKT conditions from the model alone: feasibility ...
    let m = Pendulum::new();
    let (xs, us) = (sqp.states(), sqp.controls());
    assert!(xs[0].amax() == 0.0);
    for t in 0..horizon {
        assert!((m.step(&xs[t], &us[t]) - xs[t + 1]).amax() <= 1e-10);
        assert!(us[t][0].abs() <= 8.0 + 1e-10 && xs[t][1] <= 10.0 + 1e-10);
    }
    assert!((xs[horizon][0] - core::f64::consts::PI).abs() <= 1e-10);
    // ... and stationarity in u with the multipliers' signs: 0.1 u + fu' pi_{t+1} +
    // (lambda_upper - lambda_lower) = 0, lambda >= 0, zero off the bound
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    for t in 0..horizon {
        m.linearize(&xs[t], &us[t], &mut fx, &mut fu);
        let l = &sqp.multipliers()[t].u;
        let g = 0.1 * us[t][0] + (fu.transpose() * sqp.costates()[t + 1])[0];
        assert!((g + l.upper[0] - l.lower[0]).abs() <= 1e-7, "t {t}: {g}");
        assert!(l.upper[0] >= -1e-12 && l.lower[0] >= -1e-12);
        if us[t][0].abs() < 8.0 - 1e-6 {
            assert!(l.upper[0].max(l.lower[0]) <= 1e-6, "t {t}");
        }
    }
    // the costates are not zero: the dynamics' multipliers carry the terminal condition
    assert!(sqp.costates()[horizon].amax() > 1e-3);
    // the exact Hessian converges in fewer iterations than Gauss-Newton's
    let mut gn = Sqp::<2, 1, 2>::new(horizon);
    let gn_sol = pendulum_swing_up(&mut gn, Hessian::GaussNewton);
    assert!(gn_sol.converged(), "{gn_sol:?}");
    assert!((gn_sol.cost - sol.cost).abs() <= 1e-8 * sol.cost);
    assert!(
        sol.iterations < gn_sol.iterations,
        "{} {}",
        sol.iterations,
        gn_sol.iterations
    );
}

/// `x_T[0] = 5`, which the state bound `x[0] <= 1` forbids.
struct Unreachable;

impl TerminalConstraint<4, 1> for Unreachable {
    fn kinds(&self) -> [ConstraintKind; 1] {
        [ConstraintKind::Equality]
    }

    fn value(&self, x: &SVector<f64, 4>) -> SVector<f64, 1> {
        vector![x[0] - 5.0]
    }

    fn jacobian(&self, x: &SVector<f64, 4>, cx: &mut SMatrix<f64, 1, 4>) -> SVector<f64, 1> {
        *cx = matrix![1.0, 0.0, 0.0, 0.0];
        self.value(x)
    }
}

#[test]
fn infeasible_linearisation_is_reported_with_its_certificate() {
    let horizon = 10;
    let (m, cost, terminal) = lq(2);
    let problem = Problem::new(&m, &cost, &terminal)
        .with_constraints(&Unconstrained, &Unreachable)
        .with_state_bounds(SVector::repeat(-1.0), SVector::repeat(1.0));
    let mut sqp = Sqp::<4, 2, 1>::new(horizon);
    let us = vec![SVector::zeros(); horizon];
    let sol = sqp
        .solve(
            Hessian::Exact,
            &problem,
            &SVector::zeros(),
            WarmStart::Controls(&us),
            &Options::default(),
        )
        .unwrap();
    match sol.status {
        Status::Qp {
            status: qp::Status::PrimalInfeasible { residual, farkas },
            ..
        } => assert!(residual <= 1e-8 && farkas < 0.0),
        other => panic!("{other:?}"),
    }
    assert!(!sol.converged());
}

/// The pendulum, whose dynamics return NaN beyond `|theta| > 2`.
struct Fragile(Pendulum);

impl Dynamics<2, 1> for Fragile {
    fn step(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
        let next = self.0.step(x, u);
        if x[0].abs() > 2.0 {
            next * f64::NAN
        } else {
            next
        }
    }

    fn linearize(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        fx: &mut SMatrix<f64, 2, 2>,
        fu: &mut SMatrix<f64, 2, 1>,
    ) -> SVector<f64, 2> {
        self.0.linearize(x, u, fx, fu);
        self.step(x, u)
    }
}

impl SecondOrderDynamics<2, 1> for Fragile {
    fn lambda_hessian(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        lambda: &SVector<f64, 2>,
        hxx: &mut SMatrix<f64, 2, 2>,
        hux: &mut SMatrix<f64, 1, 2>,
        huu: &mut SMatrix<f64, 1, 1>,
    ) {
        self.0.lambda_hessian(x, u, lambda, hxx, hux, huu);
    }
}

#[test]
fn nan_model_output_is_a_typed_status() {
    let horizon = 20;
    let m = Fragile(Pendulum::new());
    let terminal = QuadraticTerminalCost::new(SMatrix::zeros(), SVector::zeros());
    let problem = Problem::new(&m, &SwingUp, &terminal).with_constraints(&Unconstrained, &Upright);
    let mut sqp = Sqp::<2, 1, 2>::new(horizon);
    // a guess through theta = 3 at knot 7: the dynamics there are NaN
    let mut states = vec![SVector::zeros(); horizon + 1];
    states[7] = vector![3.0, 0.0];
    let controls = vec![SVector::zeros(); horizon];
    let warm = WarmStart::Trajectory {
        states: &states,
        controls: &controls,
    };
    let sol = sqp
        .solve(
            Hessian::Exact,
            &problem,
            &SVector::zeros(),
            warm,
            &Options::default(),
        )
        .unwrap();
    assert_eq!(
        sol.status,
        Status::NonFinite {
            what: Quantity::Dynamics,
            knot: 7
        }
    );
    // from a feasible guess, the line search refuses the steps into NaN and the solve goes
    // on: the swing-up needs theta = pi > 2, so it cannot converge, but it says so typed
    let warm = WarmStart::Controls(&controls);
    let sol = sqp
        .solve(
            Hessian::Exact,
            &problem,
            &SVector::zeros(),
            warm,
            &Options::default(),
        )
        .unwrap();
    assert!(
        matches!(
            sol.status,
            Status::LineSearchFailed | Status::IterationLimit | Status::Qp { .. }
        ),
        "{sol:?}"
    );
    assert!(sqp.states().iter().all(|x| x[0].is_finite()));
}

#[test]
fn bad_input_is_a_typed_error() {
    let horizon = 5;
    let (m, cost, terminal) = lq(1);
    let problem = Problem::new(&m, &cost, &terminal);
    let mut sqp = Sqp::<4, 2, 0>::new(horizon);
    let x0 = SVector::zeros();
    let opts = Options::default();
    let short = vec![SVector::zeros(); horizon - 1];
    let err = sqp
        .solve(
            Hessian::Exact,
            &problem,
            &x0,
            WarmStart::Controls(&short),
            &opts,
        )
        .unwrap_err();
    assert_eq!(
        err,
        SqpError::LengthMismatch {
            what: Argument::Controls,
            expected: 5,
            got: 4
        }
    );
    let us = vec![SVector::zeros(); horizon];
    let mut xs = vec![SVector::zeros(); horizon + 1];
    xs[3][2] = f64::NAN;
    let warm = WarmStart::Trajectory {
        states: &xs,
        controls: &us,
    };
    let err = sqp
        .solve(Hessian::Exact, &problem, &x0, warm, &opts)
        .unwrap_err();
    assert_eq!(
        err,
        SqpError::NonFinite {
            what: Argument::States,
            knot: 3,
            index: 2
        }
    );
    let nan_x0 = vector![0.0, f64::NAN, 0.0, 0.0];
    let warm = WarmStart::Controls(&us);
    assert!(matches!(
        sqp.solve(Hessian::Exact, &problem, &nan_x0, warm, &opts),
        Err(SqpError::NonFinite {
            what: Argument::InitialState,
            ..
        })
    ));
    let inverted = problem.with_control_bounds(vector![1.0, 0.0], vector![0.0, 0.0]);
    assert!(matches!(
        sqp.solve(Hessian::Exact, &inverted, &x0, warm, &opts),
        Err(SqpError::InvertedBounds {
            what: Argument::ControlBounds,
            index: 0,
            ..
        })
    ));
    // a terminal constraint of 1 row in a workspace with no rows
    let rows = problem.with_constraints(&Unconstrained, &Unreachable);
    assert_eq!(
        sqp.solve(Hessian::Exact, &rows, &x0, warm, &opts)
            .unwrap_err(),
        SqpError::TooManyRows {
            what: Quantity::TerminalConstraint,
            rows: 1,
            capacity: 0
        }
    );
    let bad = Options {
        armijo: 0.7,
        ..Options::default()
    };
    let e = sqp
        .solve(Hessian::Exact, &problem, &x0, warm, &bad)
        .unwrap_err();
    assert_eq!(
        e,
        SqpError::InvalidOption {
            option: Setting::Armijo,
            requirement: "in (0, 0.5)"
        }
    );
    assert_eq!(e.to_string(), "invalid option `armijo`: in (0, 0.5)");
    // the QP's options are the QP's error, inside the SQP's
    let bad_qp = Options {
        qp: costate::qp::Options {
            tol_gap: 0.0,
            ..costate::qp::Options::default()
        },
        ..Options::default()
    };
    assert_eq!(
        sqp.solve(Hessian::Exact, &problem, &x0, warm, &bad_qp)
            .unwrap_err(),
        SqpError::Qp(costate::qp::QpError::InvalidOption {
            option: Setting::TolGap,
            requirement: "finite and > 0"
        })
    );
    let nan_bound = problem.with_state_bounds(
        vector![
            f64::NAN,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY
        ],
        SVector::repeat(f64::INFINITY),
    );
    let e = sqp
        .solve(Hessian::Exact, &nan_bound, &x0, warm, &opts)
        .unwrap_err();
    assert_eq!(
        e,
        SqpError::NonFinite {
            what: Argument::StateBounds,
            knot: 0,
            index: 0
        }
    );
    assert_eq!(
        e.to_string(),
        "non-finite input: state bounds at knot 0, entry 0"
    );
    let mut empty = Sqp::<4, 2, 0>::new(0);
    assert_eq!(
        empty
            .solve(
                Hessian::Exact,
                &problem,
                &x0,
                WarmStart::Controls(&[]),
                &opts
            )
            .unwrap_err(),
        SqpError::EmptyHorizon
    );
}

/// A walker at unit speed heading `theta`, one Euler step of `WALK_DT`:
/// `(p, q) + dt (cos theta, sin theta)`.
struct Walker;

const WALK_DT: f64 = 0.1;

impl Dynamics<2, 1> for Walker {
    fn step(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
        x + vector![u[0].cos(), u[0].sin()] * WALK_DT
    }

    fn linearize(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        fx: &mut SMatrix<f64, 2, 2>,
        fu: &mut SMatrix<f64, 2, 1>,
    ) -> SVector<f64, 2> {
        *fx = SMatrix::identity();
        *fu = vector![-u[0].sin(), u[0].cos()] * WALK_DT;
        self.step(x, u)
    }
}

impl SecondOrderDynamics<2, 1> for Walker {
    fn lambda_hessian(
        &self,
        _: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        lambda: &SVector<f64, 2>,
        hxx: &mut SMatrix<f64, 2, 2>,
        hux: &mut SMatrix<f64, 1, 2>,
        huu: &mut SMatrix<f64, 1, 1>,
    ) {
        hxx.fill(0.0);
        hux.fill(0.0);
        huu[(0, 0)] = -WALK_DT * (lambda[0] * u[0].cos() + lambda[1] * u[0].sin());
    }
}

/// The terminal cost `-p_T`: go as far as possible in `p`.
struct Range;

impl TerminalCost<2> for Range {
    fn value(&self, x: &SVector<f64, 2>) -> f64 {
        -x[0]
    }

    fn derivatives(&self, x: &SVector<f64, 2>, d: &mut TerminalDerivatives<2>) -> f64 {
        d.lx = vector![-1.0, 0.0];
        d.lxx = SMatrix::zeros();
        self.value(x)
    }
}

/// End at `q_T = 1` (an equality).
struct Lane;

impl TerminalConstraint<2, 1> for Lane {
    fn kinds(&self) -> [ConstraintKind; 1] {
        [ConstraintKind::Equality]
    }

    fn value(&self, x: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![x[1] - 1.0]
    }

    fn jacobian(&self, x: &SVector<f64, 2>, cx: &mut SMatrix<f64, 1, 2>) -> SVector<f64, 1> {
        *cx = matrix![0.0, 1.0];
        self.value(x)
    }
}

/// The rocket's structure in two states: no running cost, a linear terminal cost and an
/// equality terminal constraint, so that the first QP (zero multipliers) has a linear
/// objective. The optimum of `max sum cos theta_t` over 20 steps with `sum sin theta_t =
/// 10` is the constant heading `asin(1 / 2)`: `p_T = 20 * 0.1 * cos(pi / 6) = sqrt(3)`.
fn furthest_walk(options: &Options) -> (Solution, f64) {
    let horizon = 20;
    let none = QuadraticCost::new(SMatrix::zeros(), SMatrix::zeros());
    let problem = Problem::new(&Walker, &none, &Range).with_constraints(&Unconstrained, &Lane);
    let mut sqp = Sqp::<2, 1, 1>::new(horizon);
    let us = vec![SVector::zeros(); horizon];
    let sol = sqp
        .solve(
            Hessian::Exact,
            &problem,
            &SVector::zeros(),
            WarmStart::Controls(&us),
            options,
        )
        .unwrap();
    (sol, sqp.states()[horizon][0])
}

#[test]
fn a_linear_objective_with_an_equality_end_reaches_the_known_optimum() {
    let (sol, p_final) = furthest_walk(&Options::default());
    assert!(sol.converged(), "{sol:?}");
    assert!(sol.violation <= 1e-12, "{sol:?}");
    assert!((p_final - 3f64.sqrt()).abs() <= 1e-10, "{p_final}");
}

/// A solution prints as one line (status, iterations, cost, residuals), as the DDP solver's
/// does, and one that did not converge is an error holding it.
#[test]
fn a_solution_prints_as_one_line_and_an_unconverged_one_is_an_error() {
    let (sol, _) = furthest_walk(&Options::default());
    let line = sol.to_string();
    let head = format!(
        "converged after {} iterations ({} QP iterations): cost -1.732050808e0, violation ",
        sol.iterations, sol.qp_iterations
    );
    assert!(line.starts_with(&head) && !line.contains('\n'), "{line}");
    assert_eq!(sol.ensure_converged(), Ok(sol));

    let cut = Options {
        max_iterations: 1,
        ..Options::default()
    };
    let (unconverged, _) = furthest_walk(&cut);
    assert_eq!(unconverged.status, Status::IterationLimit);
    let e = unconverged.ensure_converged().unwrap_err();
    assert_eq!(e.0, unconverged);
    assert!(
        e.to_string()
            .starts_with("the solve did not converge: iteration limit reached after 1 iterations"),
        "{e}"
    );
    let failed = Status::Qp {
        status: qp::Status::NotConvex { knot: 3 },
        iteration: 2,
    };
    assert_eq!(
        failed.to_string(),
        "the QP of iteration 2 failed: not convex at knot 3"
    );
}

/// On a bounded linear-quadratic problem the QP of any iterate is the problem itself, so
/// every real-time iteration lands on the exact optimum from the measured state: each
/// step's control equals a full solve's from that state, whatever the plant did (here a
/// push the model does not know). The gain of an unconstrained step is the LQR's.
#[test]
fn real_time_iterations_on_a_bounded_lq_problem_equal_full_solves() {
    let horizon = 20;
    let (m, cost, terminal) = lq(3);
    let (u_lo, u_hi) = (vector![-0.3, -0.2], vector![0.3, 0.25]);
    let (x_lo, x_hi) = (SVector::repeat(-0.9), SVector::repeat(0.95));
    let problem = Problem::new(&m, &cost, &terminal)
        .with_control_bounds(u_lo, u_hi)
        .with_state_bounds(x_lo, x_hi);
    let options = Options::default();
    let mut rti = RealTimeSqp::<4, 2, 0>::new(horizon, Hessian::Exact, options);
    let mut full = Sqp::<4, 2, 0>::new(horizon);
    let mut x = vector![0.8, -0.7, 0.5, 0.6];
    let mut bound_active = false;
    for k in 0..12 {
        let step = rti.step(&problem, &x).unwrap();
        let sol = full
            .solve(Hessian::Exact, &problem, &x, WarmStart::Zero, &options)
            .unwrap();
        assert!(sol.converged(), "step {k}: {sol:?}");
        let u = full.controls()[0];
        assert!(
            (step.control - u).amax() <= 1e-7,
            "step {k}: {} against {}",
            step.control,
            u
        );
        assert_eq!(
            step.solution.iterations,
            1 + usize::from(k == 0) * (sol.iterations - 1)
        );
        bound_active |= (u - u_lo).amin() < 1e-6 || (u_hi - u).amin() < 1e-6;
        x = m.step(&x, &step.control);
        if k == 5 {
            x += vector![0.3, 0.0, -0.4, 0.0];
        }
    }
    assert!(bound_active, "the test should exercise an active bound");

    // unconstrained: the QP's first gain is the finite-horizon LQR's
    let free = Problem::new(&m, &cost, &terminal);
    let mut rti = RealTimeSqp::<4, 2, 0>::new(horizon, Hessian::Exact, options);
    let x0 = vector![0.2, 0.1, -0.1, 0.3];
    let first = rti.step(&free, &x0).unwrap();
    let second = rti.step(&free, &m.step(&x0, &first.control)).unwrap();
    let stage = Stage {
        a: m.a,
        b: m.b,
        f: m.c,
        cxx: cost.q,
        cxu: cost.n,
        cuu: cost.r,
        cx: SVector::zeros(),
        cu: SVector::zeros(),
    };
    let mut lqr = FiniteHorizonLqr::<4, 2>::new(horizon);
    lqr.backward(
        &vec![stage; horizon],
        &Terminal {
            vxx: terminal.q,
            vx: SVector::zeros(),
        },
    )
    .unwrap();
    let k0 = lqr.gains()[0];
    assert!(
        (second.gain - k0).amax() <= 1e-8 * (1.0 + k0.amax()),
        "{} against {}",
        second.gain,
        k0
    );
}

/// The pendulum held upright by real-time iterations under a push, against a full solve per
/// step on the same plant (its `g / l` 10 % above the model's, its damping 0.5 against 0.3):
/// the same closed-loop cost, one iteration a step after the first, and the rate limit (which
/// the push makes bind) kept on the plant; a NaN measurement is a typed error that changes
/// nothing.
#[test]
fn real_time_iterations_hold_the_pendulum_under_a_push_and_a_mismatch() {
    const STEPS: usize = 120;
    let horizon = 30;
    let model = Pendulum::new();
    let plant = Pendulum {
        a: 1.1 * model.a,
        b: 0.5,
        ..model
    };
    let cost = Hold;
    let terminal = QuadraticTerminalCost::new(
        SMatrix::identity() * 10.0,
        vector![core::f64::consts::PI, 0.0],
    );
    let problem = Problem::new(&model, &cost, &terminal)
        .with_control_bounds(vector![-8.0], vector![8.0])
        .with_state_bounds(
            vector![f64::NEG_INFINITY, -3.0],
            vector![f64::INFINITY, 3.0],
        );
    let options = Options::default();
    let x0 = vector![core::f64::consts::PI - 0.3, 0.0];
    let push = |k: usize| {
        if k == 20 {
            vector![0.0, 2.5]
        } else {
            SVector::zeros()
        }
    };
    let mut rti = RealTimeSqp::<2, 1, 0>::new(horizon, Hessian::Exact, options);
    let run = rti
        .closed_loop(&problem, &x0, STEPS, |x, u, k| plant.step(x, u) + push(k))
        .unwrap();
    let mut full = Sqp::<2, 1, 0>::new(horizon);
    let (mut x, mut full_cost) = (x0, 0.0);
    for k in 0..STEPS {
        let sol = full
            .solve(Hessian::Exact, &problem, &x, WarmStart::Last, &options)
            .unwrap();
        assert!(sol.converged(), "{sol:?}");
        let u = full.controls()[0];
        full_cost += costate::model::StageCost::value(&cost, 0, &x, &u);
        x = plant.step(&x, &u) + push(k);
    }
    full_cost += terminal.value(&x);
    // measured: the same closed-loop cost to 1e-7 relative
    let last = run.states.last().unwrap();
    assert!((last - x).amax() <= 1e-4, "{last} against {x}");
    assert!((last[0] - core::f64::consts::PI).abs() < 0.02 && last[1].abs() < 0.02);
    assert!(
        (run.cost - full_cost).abs() <= 1e-5 * full_cost,
        "{} against {full_cost}",
        run.cost
    );
    assert_eq!(run.iterations[1..], [1; STEPS - 1]);
    // the push (into state 21) throws the plant to 2.6 rad/s, past the limit, and the
    // torque limit cannot bring it back within one step (the linearisation of the next
    // step is infeasible and is relaxed, not failed: every step stays one iteration); from
    // the step after, the plant is within the limit
    let fastest =
        |states: &[SVector<f64, 2>]| states.iter().map(|x| x[1].abs()).fold(0.0, f64::max);
    assert!(run.states[21][1] > 2.5 && run.states[22][1] > 2.0);
    assert!(
        fastest(&run.states[23..]) <= 2.0,
        "{}",
        fastest(&run.states[23..])
    );
    assert!(run.controls.iter().all(|u| u[0].abs() <= 8.0 + 1e-9));

    let before = rti.sqp().states().to_vec();
    let err = rti.step(&problem, &vector![f64::NAN, 0.0]).unwrap_err();
    assert!(matches!(err, SqpError::NonFinite { .. }), "{err}");
    assert_eq!(rti.sqp().states(), &before[..]);
}

/// Upright at rest, with effort.
struct Hold;

impl costate::model::StageCost<2, 1> for Hold {
    fn value(&self, _: usize, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> f64 {
        let e = vector![x[0] - core::f64::consts::PI, x[1]];
        e.norm_squared() + 0.01 * u[0] * u[0]
    }

    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        d: &mut costate::model::StageDerivatives<2, 1>,
    ) -> f64 {
        *d = Default::default();
        d.lx = 2.0 * vector![x[0] - core::f64::consts::PI, x[1]];
        d.lxx = SMatrix::identity() * 2.0;
        d.lu[0] = 0.02 * u[0];
        d.luu[(0, 0)] = 0.02;
        self.value(t, x, u)
    }
}

/// The rate bound of [`pendulum_rate_bounded`] (rad/s).
const RATE: f64 = 5.5;

/// The pendulum swung up (as in [`pendulum_swing_up`], with a terminal cost instead of the
/// equality) with the rate bounded by the state bound `|omega| <= RATE`, hard or softened by
/// `penalty`.
fn pendulum_rate_bounded(sqp: &mut Sqp<2, 1, 0>, penalty: qp::Penalty<2>) -> Solution {
    pendulum_rate_bounded_with(sqp, penalty, &Options::default())
}

/// [`pendulum_rate_bounded`] with `options`, in any storage.
fn pendulum_rate_bounded_with<S: costate::ddp::Storage>(
    sqp: &mut Sqp<2, 1, 0, S>,
    penalty: qp::Penalty<2>,
    options: &Options,
) -> Solution {
    let horizon = sqp.horizon();
    let m = Pendulum::new();
    let terminal = QuadraticTerminalCost::new(
        SMatrix::identity() * 100.0,
        vector![core::f64::consts::PI, 0.0],
    );
    let problem = Problem::new(&m, &SwingUp, &terminal)
        .with_control_bounds(vector![-8.0], vector![8.0])
        .with_soft_state_bounds(
            vector![f64::NEG_INFINITY, -RATE],
            vector![f64::INFINITY, RATE],
            penalty,
        );
    let controls = vec![SVector::zeros(); horizon];
    let warm = WarmStart::Controls(&controls);
    sqp.solve(Hessian::Exact, &problem, &SVector::zeros(), warm, options)
        .unwrap()
}

#[test]
fn an_exact_soft_state_bound_gives_the_hard_solution_and_a_cheap_one_is_violated() {
    let horizon = 100;
    let mut sqp = Sqp::<2, 1, 0>::new(horizon);
    let hard = pendulum_rate_bounded(&mut sqp, qp::Penalty::hard());
    assert_eq!(hard.status, Status::Converged, "{hard:?}");
    let xs = sqp.states().to_vec();
    let largest = sqp
        .multipliers()
        .iter()
        .map(|l| l.x.upper[1].max(l.x.lower[1]))
        .fold(0.0, f64::max);
    assert!(largest > 1e-3, "the rate bound is active: {largest}");
    assert!(xs.iter().any(|x| x[1].abs() >= RATE - 1e-8));

    let exact = qp::Penalty::exact(SVector::repeat(1.5 * largest));
    let soft = pendulum_rate_bounded(&mut sqp, exact);
    assert_eq!(soft.status, Status::Converged, "{soft:?}");
    assert!(
        (soft.cost - hard.cost).abs() <= 1e-8 * hard.cost.abs(),
        "{} against {}",
        soft.cost,
        hard.cost
    );
    for (t, x) in sqp.states().iter().enumerate() {
        assert!((x - xs[t]).amax() <= 1e-6, "knot {t}");
    }

    // at a tenth of the multipliers the bound is cheaper broken: the rate passes its bound where the
    // multiplier equals the price (the soft side's stationarity), and the cost is lower
    let l1 = 0.1 * largest;
    let cheap = pendulum_rate_bounded(&mut sqp, qp::Penalty::exact(SVector::repeat(l1)));
    for line in sqp.log() {
        println!("{line}");
    }
    assert_eq!(cheap.status, Status::Converged, "{cheap:?}");
    assert!(
        cheap.cost < hard.cost - 1e-6,
        "{} against {}",
        cheap.cost,
        hard.cost
    );
    let mut broken = 0;
    for (x, l) in sqp.states().iter().zip(sqp.multipliers()).skip(1) {
        if x[1].abs() > RATE + 1e-6 {
            broken += 1;
            assert!(
                (l.x.upper[1] - l1).abs() <= 1e-6 * l1.max(1.0),
                "{} against {l1}",
                l.x.upper[1]
            );
        }
        assert!(l.x.upper[1] <= l1 * (1.0 + 1e-9) && l.x.lower[1] <= l1 * (1.0 + 1e-9));
    }
    assert!(broken > 0, "the cheap bound is broken somewhere");
    // a soft bound's violation is priced, not counted
    assert!(cheap.violation <= 1e-9, "{cheap:?}");
}

#[test]
fn soft_state_bounds_solve_what_a_push_made_infeasible() {
    // a double integrator pushed to a velocity 0.6 against |v| <= 0.3 and |u| <= 0.5: at
    // knot 1 the velocity is at least 0.55 whatever the control
    let horizon = 40;
    let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
    let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
    let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
    let x0 = vector![1.0, 0.6];
    let (lo, hi) = (
        vector![f64::NEG_INFINITY, -0.3],
        vector![f64::INFINITY, 0.3],
    );
    let controls = vec![SVector::zeros(); horizon];
    let mut sqp = Sqp::<2, 1, 0>::new(horizon);
    let hard = Problem::new(&m, &cost, &terminal)
        .with_control_bounds(vector![-0.5], vector![0.5])
        .with_state_bounds(lo, hi);
    let sol = sqp
        .solve(
            Hessian::Exact,
            &hard,
            &x0,
            WarmStart::Controls(&controls),
            &Options::default(),
        )
        .unwrap();
    assert!(!sol.converged(), "{sol:?}");

    let penalty = qp::Penalty {
        l1: vector![f64::INFINITY, 20.0],
        l2: vector![0.0, 4.0],
    };
    let soft = Problem::new(&m, &cost, &terminal)
        .with_control_bounds(vector![-0.5], vector![0.5])
        .with_soft_state_bounds(lo, hi, penalty);
    let sol = sqp
        .solve(
            Hessian::Exact,
            &soft,
            &x0,
            WarmStart::Controls(&controls),
            &Options::default(),
        )
        .unwrap();
    assert_eq!(sol.status, Status::Converged, "{sol:?}");
    assert!(sol.iterations <= 3, "{sol:?}");
    assert!(sqp.states()[1][1] >= 0.55 - 1e-9);
    // the same QP written directly with the same penalty (`tests/qp_soft.rs` checks that
    // against the violations as explicit variables)
    let mut direct = OcpQp::<2, 1, 0>::new(horizon);
    direct.x0 = InitialState::Fixed(x0);
    for t in 0..=horizon {
        let k = direct.knot_mut(t);
        if t < horizon {
            k.a = m.a;
            k.b = m.b;
            k.lxx = SMatrix::identity();
            k.luu = SMatrix::identity() * 0.1;
            k.u_lower = vector![-0.5];
            k.u_upper = vector![0.5];
        } else {
            k.lxx = SMatrix::identity() * 10.0;
        }
        if t > 0 {
            k.x_lower = lo;
            k.x_upper = hi;
            k.x_penalty = penalty;
        }
    }
    let mut q = Qp::<2, 1, 0>::new(horizon);
    let report = q
        .solve(&direct, &qp::Options::default(), Start::Cold)
        .unwrap();
    assert_eq!(report.status, qp::Status::Solved);
    assert!(
        (report.cost - sol.cost).abs() <= 1e-8 * sol.cost,
        "{} against {}",
        report.cost,
        sol.cost
    );
    for t in 0..=horizon {
        assert!((q.states()[t] - sqp.states()[t]).amax() <= 1e-7, "knot {t}");
    }
}

/// The Maratos effect and its cure: with the soft rate bound priced at ten times its largest
/// multiplier the l1 merit's penalty is large, and near the solution it rejects every full
/// step for the second-order growth of the pendulum's defects: without the correction the
/// solve ends at the iteration limit, still cutting steps; with it, it converges with full
/// steps to the hard problem's solution in no more iterations than the hard problem takes.
#[test]
fn the_second_order_correction_takes_the_full_steps_the_l1_merit_cut() {
    let horizon = 100;
    let mut sqp = Sqp::<2, 1, 0>::new(horizon);
    let hard = pendulum_rate_bounded(&mut sqp, qp::Penalty::hard());
    assert_eq!(hard.status, Status::Converged, "{hard:?}");
    assert_eq!(hard.corrections, 0, "off by default");
    let xs = sqp.states().to_vec();
    let largest = sqp
        .multipliers()
        .iter()
        .map(|l| l.x.upper[1].max(l.x.lower[1]))
        .fold(0.0, f64::max);
    let price = qp::Penalty::exact(SVector::repeat(10.0 * largest));

    let stalled = pendulum_rate_bounded(&mut sqp, price);
    for line in sqp.log().iter().rev().take(5) {
        println!("{line}");
    }
    assert_eq!(stalled.status, Status::IterationLimit, "{stalled:?}");
    assert!(
        sqp.log().iter().rev().take(20).all(|l| l.alpha <= 0.25),
        "the last steps are cut"
    );

    let options = Options {
        second_order_correction: true,
        ..Options::default()
    };
    let soft = pendulum_rate_bounded_with(&mut sqp, price, &options);
    println!("{}", costate::sqp::IterationLog::HEADER);
    for line in sqp.log() {
        println!("{line}");
    }
    assert_eq!(soft.status, Status::Converged, "{soft:?}");
    assert!(
        (soft.cost - hard.cost).abs() <= 1e-8 * hard.cost.abs(),
        "{} against {}",
        soft.cost,
        hard.cost
    );
    for (t, x) in sqp.states().iter().enumerate() {
        assert!((x - xs[t]).amax() <= 1e-6, "knot {t}");
    }
    // measured: 35 iterations, as the hard problem, 4 of them corrected (the last 20 on
    // the Gauss-Newton fallback: the exact QP is not convex there, a separate matter)
    assert!(soft.iterations <= hard.iterations, "{soft} against {hard}");
    let log = sqp.log();
    let corrected = log.iter().filter(|l| l.second_order).count();
    assert_eq!(corrected, soft.corrections);
    assert!(corrected > 0);
    assert!(
        log.iter()
            .filter(|l| l.second_order)
            .all(|l| l.alpha == 1.0)
    );
    assert!(
        log.iter().rev().take(10).all(|l| l.alpha == 1.0),
        "full steps at the end"
    );

    // inline storage (its saved step a fixed array, no allocation): the same solve, bit for
    // bit, the last iteration's log included
    let mut fixed = Box::new(Sqp::<2, 1, 0, Fixed<101>>::fixed());
    let inline = pendulum_rate_bounded_with(&mut fixed, price, &options);
    assert_eq!(inline, soft);
    assert_eq!(fixed.states(), sqp.states());
    assert_eq!(fixed.log().last(), sqp.log().last());
}
