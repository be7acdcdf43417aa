//! The solver's API as a user meets it (issue 23): statuses that say what happened and print
//! as such, `ensure_converged` for `?`, an observer that sees every iteration and can stop the
//! solve, a wall-clock limit, warm starts from zeros or from the last solution, and typed
//! fields where strings were.

use core::time::Duration;

use costate::ddp::{
    AlOptions, AlStatus, Argument, DdpError, Flow, IterationLog, Method, NotConverged, Options,
    Problem, Quantity, Setting, Solver, Status, WarmStart,
};
use costate::model::{QuadraticCost, QuadraticTerminalCost, Unconstrained};
use nalgebra::{SMatrix, SVector, matrix, vector};

mod common;
use common::pendulum::Pendulum;

const T: usize = 60;

/// The pendulum swung up from hanging: a nonlinear problem of a few dozen iterations.
fn swing_up() -> (
    Pendulum,
    QuadraticCost<2, 1>,
    QuadraticTerminalCost<2>,
    SVector<f64, 2>,
) {
    let cost = QuadraticCost::new(SMatrix::identity() * 0.01, matrix![0.05])
        .tracking(vector![core::f64::consts::PI, 0.0], SVector::zeros());
    let terminal = QuadraticTerminalCost::new(
        SMatrix::identity() * 100.0,
        vector![core::f64::consts::PI, 0.0],
    );
    (Pendulum::new(), cost, terminal, vector![0.0, 0.0])
}

#[test]
fn statuses_and_solutions_print_what_happened() {
    assert_eq!(Status::Converged.to_string(), "converged");
    assert_eq!(
        Status::RegularizationLimit.to_string(),
        "regularization limit reached (no descent step found)"
    );
    assert_eq!(
        Status::NonFinite {
            what: Quantity::StageCost,
            knot: 7
        }
        .to_string(),
        "non-finite stage cost at knot 7"
    );
    assert_eq!(
        AlStatus::Inner(Status::TimeLimit).to_string(),
        "inner solve ended: time limit reached"
    );
    let (m, cost, terminal, x0) = swing_up();
    let problem = Problem::new(&m, &cost, &terminal);
    let mut solver = Solver::<2, 1>::new(T);
    let sol = solver
        .ddp(&problem, &x0, WarmStart::Zero, &Options::default())
        .unwrap();
    let line = sol.to_string();
    assert!(line.starts_with("converged after "), "{line}");
    assert!(line.contains(&format!("{:.9e}", sol.cost)), "{line}");
}

#[test]
fn ensure_converged_turns_every_other_status_into_an_error_holding_the_solution() {
    let (m, cost, terminal, x0) = swing_up();
    let problem = Problem::new(&m, &cost, &terminal);
    let mut solver = Solver::<2, 1>::new(T);
    let capped = Options {
        max_iterations: 2,
        ..Options::default()
    };
    let sol = solver.ddp(&problem, &x0, WarmStart::Zero, &capped).unwrap();
    assert_eq!(sol.status, Status::IterationLimit);
    assert_eq!(sol.ensure_converged(), Err(NotConverged(sol)));
    let message = NotConverged(sol).to_string();
    assert!(
        message.starts_with("the solve did not converge: iteration limit reached after 2"),
        "{message}"
    );
    // `?` into a boxed error stops there
    let run = || -> Result<f64, Box<dyn std::error::Error>> {
        let mut solver = Solver::<2, 1>::new(T);
        Ok(solver
            .ddp(&problem, &x0, WarmStart::Zero, &capped)?
            .ensure_converged()?
            .cost)
    };
    assert!(run().is_err());
    let full = solver
        .ddp(&problem, &x0, WarmStart::Zero, &Options::default())
        .unwrap();
    assert_eq!(full.ensure_converged(), Ok(full));
}

#[test]
fn the_observer_sees_every_iteration_and_can_stop_the_solve() {
    let (m, cost, terminal, x0) = swing_up();
    let problem = Problem::new(&m, &cost, &terminal);
    let logged = Options {
        log: true,
        ..Options::default()
    };
    for method in Method::BOTH {
        // without stopping: the observer's entries are the log's, and the result is the
        // unobserved solve's
        let mut plain = Solver::<2, 1>::new(T);
        let reference = plain
            .solve(method, &problem, &x0, WarmStart::Zero, &logged)
            .unwrap();
        assert!(
            reference.converged() && reference.iterations > 3,
            "{reference}"
        );
        let mut seen: Vec<IterationLog> = Vec::new();
        let mut solver = Solver::<2, 1>::new(T);
        let sol = solver
            .observe(|entry: &IterationLog| {
                seen.push(*entry);
                Flow::Continue
            })
            .solve(method, &problem, &x0, WarmStart::Zero, &logged)
            .unwrap();
        assert_eq!(sol, reference, "{method:?}");
        assert_eq!(seen, plain.log(), "{method:?}");
        // stopping after the third iteration leaves that iteration's trajectory
        let mut calls = 0;
        let stopped = solver
            .observe(|_: &IterationLog| {
                calls += 1;
                if calls == 3 {
                    Flow::Stop
                } else {
                    Flow::Continue
                }
            })
            .solve(method, &problem, &x0, WarmStart::Zero, &Options::default())
            .unwrap();
        assert_eq!(stopped.status, Status::Stopped, "{method:?}");
        assert_eq!(calls, 3);
        assert_eq!(stopped.cost, seen[2].cost, "{method:?}");
    }
}

#[test]
fn a_time_limit_ends_the_solve_after_the_iteration_that_exceeds_it() {
    let (m, cost, terminal, x0) = swing_up();
    let problem = Problem::new(&m, &cost, &terminal);
    let mut solver = Solver::<2, 1>::new(T);
    let zero = Options {
        time_limit: Some(Duration::ZERO),
        ..Options::default()
    };
    let sol = solver.ddp(&problem, &x0, WarmStart::Zero, &zero).unwrap();
    assert_eq!(sol.status, Status::TimeLimit);
    assert_eq!(sol.iterations, 1);
    // a generous limit changes nothing
    let generous = Options {
        time_limit: Some(Duration::from_secs(3600)),
        ..Options::default()
    };
    let sol = solver
        .ddp(&problem, &x0, WarmStart::Zero, &generous)
        .unwrap();
    let free = solver
        .ddp(&problem, &x0, WarmStart::Zero, &Options::default())
        .unwrap();
    assert_eq!(sol, free);
    // the augmented Lagrangian ends with the inner solve's time limit
    let constrained = problem.with_constraints(&Unconstrained, &Unconstrained);
    let mut al = costate::ddp::AlSolver::<2, 1, 0, 0>::new(T);
    let out = al
        .ddp(
            &constrained,
            &x0,
            WarmStart::Zero,
            &AlOptions {
                inner: zero,
                ..AlOptions::default()
            },
        )
        .unwrap();
    assert_eq!(out.status, AlStatus::Inner(Status::TimeLimit), "{out}");
}

#[test]
fn warm_starts_from_zeros_and_from_the_last_solution() {
    let (m, cost, terminal, x0) = swing_up();
    let problem = Problem::new(&m, &cost, &terminal);
    let o = Options::default();
    let mut a = Solver::<2, 1>::new(T);
    let mut b = Solver::<2, 1>::new(T);
    let zeros = vec![SVector::zeros(); T];
    let from_zero = a.ddp(&problem, &x0, WarmStart::Zero, &o).unwrap();
    let from_slice = b
        .ddp(&problem, &x0, WarmStart::Controls(&zeros), &o)
        .unwrap();
    assert_eq!(from_zero, from_slice);
    assert_eq!(a.states(), b.states());
    // a re-solve from its own solution takes no step
    let again = a.ddp(&problem, &x0, WarmStart::Last, &o).unwrap();
    assert!(again.converged() && again.iterations == 0, "{again}");
    assert_eq!(a.controls(), b.controls());
    // from a moved initial state the first gap is open and closes
    let moved = vector![0.1, 0.0];
    let shifted = a.ddp(&problem, &moved, WarmStart::Last, &o).unwrap();
    assert!(shifted.converged(), "{shifted}");
    assert!(
        shifted.iterations < from_zero.iterations,
        "{shifted} vs {from_zero}"
    );
    assert_eq!(a.states()[0], moved);
}

#[test]
fn malformed_input_names_its_argument_and_option_by_type() {
    let (m, cost, terminal, _) = swing_up();
    let problem = Problem::new(&m, &cost, &terminal);
    let mut solver = Solver::<2, 1>::new(T);
    let o = Options::default();
    assert_eq!(
        solver.ddp(&problem, &vector![f64::NAN, 0.0], WarmStart::Zero, &o),
        Err(DdpError::NonFinite {
            what: Argument::InitialState,
            knot: 0,
            index: 0
        })
    );
    let e = solver
        .ddp(
            &problem,
            &vector![0.0, 0.0],
            WarmStart::Zero,
            &Options {
                reduction_tolerance: -1.0,
                ..o
            },
        )
        .unwrap_err();
    assert_eq!(
        e,
        DdpError::InvalidOption {
            option: Setting::ReductionTolerance,
            requirement: "finite and >= 0"
        }
    );
    assert_eq!(
        e.to_string(),
        "invalid option `reduction_tolerance`: finite and >= 0"
    );
    let mut regularization = o.regularization;
    regularization.factor = 1.0;
    assert!(matches!(
        solver.ddp(
            &problem,
            &vector![0.0, 0.0],
            WarmStart::Zero,
            &Options {
                regularization,
                ..o
            }
        ),
        Err(DdpError::InvalidOption {
            option: Setting::Regularization,
            ..
        })
    ));
    // a step-length rule whose thresholds cross
    let mut regularization = o.regularization;
    regularization.rule = costate::ddp::RegularizationRule::StepLength {
        decrease_above: 0.01,
        increase_at_or_below: 0.5,
    };
    assert_eq!(
        solver.ddp(
            &problem,
            &vector![0.0, 0.0],
            WarmStart::Zero,
            &Options {
                regularization,
                ..o
            }
        ),
        Err(DdpError::InvalidOption {
            option: Setting::Regularization,
            requirement: "a step-length rule needs 0 <= increase_at_or_below <= decrease_above < 1",
        })
    );
}

/// The pendulum seen through its first derivatives only (as a learned model or a simulator
/// would be): it implements `Dynamics` and nothing else.
struct FirstOrderOnly(Pendulum);

impl costate::model::Dynamics<2, 1> for FirstOrderOnly {
    fn step(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
        self.0.step(x, u)
    }

    fn linearize(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        fx: &mut SMatrix<f64, 2, 2>,
        fu: &mut SMatrix<f64, 2, 1>,
    ) -> SVector<f64, 2> {
        self.0.linearize(x, u, fx, fu)
    }
}

/// It declares that it has no second-order part, as a user's first-order model does.
impl costate::model::MaybeSecondOrder<2, 1> for FirstOrderOnly {
    type SecondOrder = costate::model::NoSecondOrder;
}

/// `Solver::solve` with the method chosen at run time takes first-order models: iLQR through
/// it is `ilqr` bit for bit, on a model declaring itself first-order and on one wrapped in
/// `FirstOrder`; DDP on either is a typed error before any work, and DDP through `solve` on
/// the full model is `ddp` bit for bit.
#[test]
fn solve_runs_ilqr_on_first_order_models_and_refuses_ddp_by_type() {
    use costate::model::FirstOrder;
    let (m, cost, terminal, x0) = swing_up();
    let o = Options::default();
    let first = FirstOrderOnly(m);
    let wrapped = FirstOrder(m);
    let mut reference = Solver::<2, 1>::new(T);
    let expected = reference
        .ilqr(
            &Problem::new(&m, &cost, &terminal),
            &x0,
            WarmStart::Zero,
            &o,
        )
        .unwrap();
    assert!(expected.converged());
    let mut solver = Solver::<2, 1>::new(T);
    for solution in [
        solver.solve(
            Method::Ilqr,
            &Problem::new(&first, &cost, &terminal),
            &x0,
            WarmStart::Zero,
            &o,
        ),
        solver.solve(
            Method::Ilqr,
            &Problem::new(&wrapped, &cost, &terminal),
            &x0,
            WarmStart::Zero,
            &o,
        ),
        solver.observe(|_: &IterationLog| Flow::Continue).solve(
            Method::Ilqr,
            &Problem::new(&first, &cost, &terminal),
            &x0,
            WarmStart::Zero,
            &o,
        ),
    ] {
        assert_eq!(solution.unwrap(), expected);
        assert_eq!(solver.states(), reference.states());
        assert_eq!(solver.controls(), reference.controls());
    }
    let before = solver.states().to_vec();
    for problem in [
        Problem::new(&first, &cost, &terminal).with_bounds(vector![-1.0], vector![1.0]),
        Problem::new(&first, &cost, &terminal),
    ] {
        let e = solver
            .solve(Method::Ddp, &problem, &x0, WarmStart::Zero, &o)
            .unwrap_err();
        assert_eq!(e, DdpError::SecondOrderUnavailable);
        assert!(
            e.to_string()
                .contains("Method::Ddp needs the dynamics' second derivatives")
        );
    }
    assert_eq!(
        solver.solve(
            Method::Ddp,
            &Problem::new(&wrapped, &cost, &terminal),
            &x0,
            WarmStart::Zero,
            &o
        ),
        Err(DdpError::SecondOrderUnavailable)
    );
    assert_eq!(
        solver.states(),
        &before[..],
        "a refused solve changed nothing"
    );
    // the second-order model through the run-time method is `ddp` itself
    let full = Problem::new(&m, &cost, &terminal);
    let ddp = reference.ddp(&full, &x0, WarmStart::Zero, &o).unwrap();
    assert_eq!(
        solver.solve(Method::Ddp, &full, &x0, WarmStart::Zero, &o),
        Ok(ddp)
    );
    assert_eq!(solver.states(), reference.states());
    assert_ne!(ddp, expected, "DDP and iLQR differ on the pendulum");
}

/// The augmented Lagrangian's run-time method likewise: iLQR on a first-order model is
/// `AlSolver::ilqr`, DDP a typed error.
#[test]
fn the_augmented_lagrangian_runs_ilqr_on_first_order_models_and_refuses_ddp() {
    let (m, cost, terminal, x0) = swing_up();
    let first = FirstOrderOnly(m);
    let problem =
        Problem::new(&first, &cost, &terminal).with_constraints(&Unconstrained, &Unconstrained);
    let o = AlOptions::default();
    let mut al = costate::ddp::AlSolver::<2, 1, 0, 0>::new(T);
    let expected = al.ilqr(&problem, &x0, WarmStart::Zero, &o).unwrap();
    let states = al.solver().states().to_vec();
    let got = al
        .solve(Method::Ilqr, &problem, &x0, WarmStart::Zero, &o)
        .unwrap();
    // all but the profile's wall-clock times
    assert_eq!(
        (got.status, got.cost, got.iterations, got.inner),
        (
            expected.status,
            expected.cost,
            expected.iterations,
            expected.inner
        )
    );
    assert_eq!(al.solver().states(), &states[..]);
    assert_eq!(
        al.solve(Method::Ddp, &problem, &x0, WarmStart::Zero, &o),
        Err(DdpError::SecondOrderUnavailable)
    );
}

/// `Mpc::step` takes first-order models under `Method::Ilqr` (the same closed loop as
/// `step_first_order`, bit for bit) and refuses them under `Method::Ddp` by type, leaving the
/// warm start as it was.
#[test]
fn mpc_step_runs_ilqr_on_first_order_models_and_refuses_ddp() {
    use costate::model::Dynamics;
    use costate::mpc::{ConstrainedMpc, Mpc};
    let (m, cost, terminal, x0) = swing_up();
    let capped = Options {
        max_iterations: 4,
        ..Options::default()
    };
    let plant = |x: &SVector<f64, 2>, u: &SVector<f64, 1>, _| m.step(x, u);
    let first = FirstOrderOnly(m);
    let problem = Problem::new(&first, &cost, &terminal);
    let run = Mpc::<2, 1>::new(T, Method::Ilqr, capped)
        .closed_loop(&problem, &x0, 30, plant)
        .unwrap();
    let reference = Mpc::<2, 1>::new(T, Method::Ilqr, capped)
        .closed_loop_first_order(&problem, &x0, 30, plant)
        .unwrap();
    assert_eq!(run.states, reference.states);
    assert_eq!(run.controls, reference.controls);
    assert_eq!(run.iterations, reference.iterations);
    let mut ddp = Mpc::<2, 1>::new(T, Method::Ddp, capped);
    let first_step = ddp.step_first_order(&problem, &x0).unwrap();
    let shifted = ddp.solver().states().to_vec();
    assert_eq!(
        ddp.step(&problem, &vector![1.0, -2.0]).unwrap_err(),
        DdpError::SecondOrderUnavailable
    );
    assert_eq!(ddp.solver().states(), &shifted[..]);
    // the warm start was left as it was: the next first-order step is the one it would be
    let mut fresh = Mpc::<2, 1>::new(T, Method::Ddp, capped);
    let _ = fresh.step_first_order(&problem, &x0).unwrap();
    let x1 = m.step(&x0, &first_step.control);
    assert_eq!(
        ddp.step_first_order(&problem, &x1).unwrap(),
        fresh.step_first_order(&problem, &x1).unwrap()
    );
    let constrained = problem.with_constraints(&Unconstrained, &Unconstrained);
    let mut al = ConstrainedMpc::<2, 1, 0, 0>::new(T, Method::Ddp, AlOptions::default());
    assert_eq!(
        al.step(&constrained, &x0).unwrap_err(),
        DdpError::SecondOrderUnavailable
    );
}

/// MPC on dynamics without second-order derivatives: the first-order closed loop runs iLQR
/// at every step, and matches the closed loop of the full model under `Method::Ilqr` bit for
/// bit (times aside).
#[test]
fn mpc_runs_ilqr_on_first_order_dynamics() {
    use costate::model::Dynamics;
    use costate::mpc::Mpc;
    let (m, cost, terminal, x0) = swing_up();
    let capped = Options {
        max_iterations: 4,
        ..Options::default()
    };
    let plant = |x: &SVector<f64, 2>, u: &SVector<f64, 1>, _| m.step(x, u);
    let first = FirstOrderOnly(m);
    let mut ddp_built = Mpc::<2, 1>::new(T, Method::Ddp, capped);
    let run = ddp_built
        .closed_loop_first_order(&Problem::new(&first, &cost, &terminal), &x0, 30, plant)
        .unwrap();
    let mut ilqr = Mpc::<2, 1>::new(T, Method::Ilqr, capped);
    let reference = ilqr
        .closed_loop(&Problem::new(&m, &cost, &terminal), &x0, 30, plant)
        .unwrap();
    assert_eq!(run.states, reference.states);
    assert_eq!(run.iterations, reference.iterations);
    assert_eq!(run.cost, reference.cost);
    // every step iterated (the loop is not a rollout of stale controls)
    assert!(
        run.iterations.iter().all(|&k| k >= 1),
        "{:?}",
        run.iterations
    );
}
