//! The defects of issue 22's review of the solvers, one test each (each failed before its
//! fix): a value function that overflows ends `NonFinite` at once with finite gains; a
//! logged solve with an unbounded iteration count is refused; gaps counted as closed by the
//! tolerance are reported at their true size; an MPC step's control is the solution's at the
//! measured state; the shifted warm start is a rollout from the measured state, so DDP's first
//! iteration of a step takes its second-order term.

use costate::ddp::{
    AlOptions, AlSolver, DdpError, Method, Options, Problem, Solver, Status, WarmStart,
};
use costate::lqr::fixed;
use costate::model::{
    Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost, Unconstrained,
};
use costate::mpc::Mpc;
use nalgebra::{SMatrix, SVector, matrix, vector};

mod common;
use common::pendulum::Pendulum;

/// `x+ = 1e300 x + u` from `x0 = 0` with `V_xx = 1e10` at the end: every cost and derivative
/// along the trajectory is finite, but `Q_xx = F_x' V_xx F_x` and `Q_xu` overflow, whatever
/// the regularisation. The solve says `NonFinite` after one pass and its check at the largest
/// `mu` (not `Diverged` after a pass per increase of `mu`), and leaves finite gains.
#[test]
fn an_overflowing_value_function_is_non_finite_at_once_with_finite_gains() {
    let m = LinearDynamics::new(matrix![1e300], matrix![1.0]);
    let cost = QuadraticCost::new(matrix![1.0], matrix![1.0]);
    let terminal = QuadraticTerminalCost::new(matrix![1e10], SVector::zeros());
    let problem = Problem::new(&m, &cost, &terminal);
    for method in Method::BOTH {
        let mut solver = Solver::<1, 1>::new(1);
        let sol = solver
            .solve(
                method,
                &problem,
                &vector![0.0],
                WarmStart::Controls(&[SVector::zeros()]),
                &Options::default(),
            )
            .unwrap();
        assert_eq!(
            sol.status,
            Status::NonFinite {
                what: costate::ddp::Quantity::ValueFunction,
                knot: 0
            },
            "{method:?}: {sol:?}"
        );
        assert_eq!(solver.profile().backward_passes, 2, "{method:?}");
        assert!(
            solver.gains()[0].iter().all(|g| g.is_finite()),
            "{:?}",
            solver.gains()
        );
        // the MPC step built on it hands out a finite gain and control too
        let mut mpc = Mpc::<1, 1>::new(1, method, Options::default());
        let step = mpc.step(&problem, &vector![0.0]).unwrap();
        assert!(matches!(step.solution.status, Status::NonFinite { .. }));
        assert!(
            step.gain[0].is_finite() && step.control[0].is_finite(),
            "{step:?}"
        );
    }
}

/// The log reserves an entry per iteration: a logged solve (or outer loop) whose iteration
/// cap has no sensible bound is a typed error, not a panic in the reservation.
#[test]
fn a_logged_solve_without_a_sensible_iteration_cap_is_refused() {
    let m = LinearDynamics::new(matrix![1.0], matrix![1.0]);
    let cost = QuadraticCost::new(matrix![1.0], matrix![1.0]);
    let terminal = QuadraticTerminalCost::new(matrix![1.0], SVector::zeros());
    let problem = Problem::new(&m, &cost, &terminal);
    let us = [SVector::zeros(); 3];
    let mut solver = Solver::<1, 1>::new(3);
    let options = Options {
        log: true,
        max_iterations: usize::MAX,
        ..Options::default()
    };
    let got = solver.ilqr(&problem, &vector![1.0], WarmStart::Controls(&us), &options);
    assert!(
        matches!(
            got,
            Err(DdpError::InvalidOption {
                option: costate::ddp::Setting::MaxIterations,
                ..
            })
        ),
        "{got:?}"
    );
    // at the bound it solves, and without the log no bound applies
    for options in [
        Options {
            max_iterations: Options::MAX_LOGGED_ITERATIONS,
            ..options
        },
        Options {
            log: false,
            ..options
        },
    ] {
        let sol = solver
            .ilqr(&problem, &vector![1.0], WarmStart::Controls(&us), &options)
            .unwrap();
        assert!(sol.converged());
    }
    let al = AlOptions {
        log: true,
        max_outer_iterations: usize::MAX,
        ..AlOptions::default()
    };
    let constrained = problem.with_constraints(&Unconstrained, &Unconstrained);
    let mut al_solver = AlSolver::<1, 1, 0, 0>::new(3);
    let got = al_solver.ilqr(&constrained, &vector![1.0], WarmStart::Controls(&us), &al);
    assert!(
        matches!(
            got,
            Err(DdpError::InvalidOption {
                option: costate::ddp::Setting::MaxOuterIterations,
                ..
            })
        ),
        "{got:?}"
    );
}

/// The largest gap `|F(x_t, u_t) - x_{t+1}|` (and `|x0 - x_0|`) of a trajectory.
fn max_gap<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    m: &M,
    x0: &SVector<f64, NX>,
    xs: &[SVector<f64, NX>],
    us: &[SVector<f64, NU>],
) -> f64 {
    let mut gap = (x0 - xs[0]).amax();
    for t in 0..us.len() {
        gap = gap.max((m.step(&xs[t], &us[t]) - xs[t + 1]).amax());
    }
    gap
}

/// The optimum of a linear-quadratic problem with one state moved by 3e-11, below the gap
/// tolerance 1e-10: the solve counts the gaps as closed and converges without a step, and
/// reports the gap the trajectory it returns has (it reported 0).
#[test]
fn gaps_counted_as_closed_are_reported_at_their_true_size() {
    let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
    let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
    let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
    let problem = Problem::new(&m, &cost, &terminal);
    let x0 = vector![1.0, 0.0];
    let mut solver = Solver::<2, 1>::new(30);
    let us = [SVector::zeros(); 30];
    let sol = solver
        .ilqr(&problem, &x0, WarmStart::Controls(&us), &Options::default())
        .unwrap();
    assert!(sol.converged() && sol.max_gap == 0.0);
    let (mut xs, us) = (solver.states().to_vec(), solver.controls().to_vec());
    xs[12][0] += 3e-11;
    let true_gap = max_gap(&m, &x0, &xs, &us);
    assert!(true_gap > 1e-11 && true_gap < 1e-10, "{true_gap:e}");
    let warm = WarmStart::Trajectory {
        states: &xs,
        controls: &us,
    };
    let sol = solver
        .ilqr(&problem, &x0, warm, &Options::default())
        .unwrap();
    assert!(sol.converged() && sol.iterations == 0, "{sol:?}");
    let returned = max_gap(&m, &x0, solver.states(), solver.controls());
    assert_eq!(returned, true_gap);
    assert_eq!(sol.max_gap, true_gap, "{sol:?}");
    // a step replaces the trajectory by a rollout: then the gap is 0
    let options = Options {
        gap_tolerance: 1e-10,
        reduction_tolerance: 0.0,
        gradient_tolerance: 0.0,
        max_iterations: 1,
        ..Options::default()
    };
    let sol = solver.ilqr(&problem, &x0, warm, &options).unwrap();
    assert_eq!(sol.iterations, 1, "{sol:?}");
    assert_eq!(sol.max_gap, 0.0);
    assert_eq!(max_gap(&m, &x0, solver.states(), solver.controls()), 0.0);
}

/// With the DARE solution as terminal weight the optimal control is the LQR law `K x` at every
/// knot. An MPC step that takes no iteration (`max_iterations = 0`) from the optimal
/// trajectory of another state `x_a` leaves the first gap `x - x_a` open: its control must be
/// `u_0 + K_0 (x - x_0) = K x`, the law at the measured state, not `u_0 = K x_a`.
#[test]
fn an_mpc_step_with_its_first_gap_open_applies_the_feedback_from_x0() {
    let a = matrix![1.05, 0.1; 0.0, 0.9];
    let b = matrix![0.0; 0.1];
    let q = SMatrix::<f64, 2, 2>::identity();
    let r = matrix![0.1];
    let lq = fixed::dare(&a, &b, &q, &r).unwrap();
    let (p, k) = (lq.p, lq.k);
    let m = LinearDynamics::new(a, b);
    let (cost, terminal) = (
        QuadraticCost::new(q, r),
        QuadraticTerminalCost::new(p, SVector::zeros()),
    );
    let problem = Problem::new(&m, &cost, &terminal);
    let x_a = vector![1.0, -0.5];
    let mut solver = Solver::<2, 1>::new(20);
    let us = [SVector::zeros(); 20];
    let sol = solver
        .ilqr(
            &problem,
            &x_a,
            WarmStart::Controls(&us),
            &Options::default(),
        )
        .unwrap();
    assert!(sol.converged());
    let options = Options {
        max_iterations: 0,
        ..Options::default()
    };
    for method in Method::BOTH {
        let mut mpc = Mpc::<2, 1>::new(20, method, options)
            .with_initial_trajectory(solver.states(), solver.controls())
            .unwrap();
        let x = x_a + vector![0.3, 0.2];
        let step = mpc.step(&problem, &x).unwrap();
        assert_eq!(step.solution.iterations, 0);
        assert!((step.gain - k).amax() < 1e-9, "{}", step.gain);
        let law = k * x;
        assert!(
            (step.control - law).amax() < 1e-9,
            "{method:?}: {} vs the law {law} (u_0 = {})",
            step.control,
            solver.controls()[0]
        );
    }
}

/// After a converged step, the next one starts from a trajectory without gaps even when the
/// plant was pushed: the shifted solution rolled out from the measured state under the last
/// gains (the tail rolled out too, where it repeated `x_T`). So with no iteration its gaps
/// are 0, and DDP's first iteration of every later step takes the second-order term, which a
/// start with the gap `x - x_1` open never did (with `max_iterations = 1` DDP was iLQR).
#[test]
fn the_next_step_starts_from_a_rollout_and_ddp_takes_its_second_order_term() {
    let model = Pendulum::new();
    let up = vector![std::f64::consts::PI, 0.0];
    let cost = QuadraticCost::new(matrix![10.0, 0.0; 0.0, 1.0], matrix![0.1])
        .tracking(up, SVector::zeros());
    let terminal = QuadraticTerminalCost::new(matrix![100.0, 0.0; 0.0, 10.0], up);
    let problem = Problem::new(&model, &cost, &terminal);
    let push = |x: SVector<f64, 2>| x + vector![0.02, -0.3];
    // no iteration: the warm start as it is handed to the solver
    for (max_iterations, log) in [(0, false), (1, true)] {
        let mut mpc = Mpc::<2, 1>::new(
            30,
            Method::Ddp,
            Options {
                max_iterations: 30,
                log,
                ..Options::default()
            },
        );
        let x = vector![2.9, 0.0];
        let first = mpc.step(&problem, &x).unwrap();
        assert!(first.solution.converged());
        let mut capped = Mpc::<2, 1>::new(
            30,
            Method::Ddp,
            Options {
                max_iterations,
                log,
                ..Options::default()
            },
        );
        capped
            .set_initial_trajectory(mpc.solver().states(), mpc.solver().controls())
            .unwrap();
        let _ = capped.step(&problem, &x).unwrap();
        let x = push(model.step(&x, &first.control));
        let step = capped.step(&problem, &x).unwrap();
        if max_iterations == 0 {
            assert_eq!(step.solution.max_gap, 0.0, "{:?}", step.solution);
        } else {
            let log = capped.solver().log();
            assert_eq!(log.len(), 1);
            assert!(log[0].second_order, "{:?}", log[0]);
        }
    }
}
