//! MPC on iLQR / DDP: on a linear-quadratic problem whose terminal weight is the DARE
//! solution, the receding-horizon control is the infinite-horizon LQR law (computed by
//! `lqr::fixed::dare`, independently); the shifted warm start makes later steps cheap; a mismatched,
//! pushed plant is held upright; bad input is a typed error that keeps the warm start; a step
//! allocates nothing.

use costate::ddp::Method;
use costate::ddp::{DdpError, Fixed, Options, Problem};
use costate::lqr::fixed;
use costate::model::{Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost};
use costate::mpc::Mpc;
use nalgebra::{SMatrix, SVector, matrix, vector};

mod common;
use common::pendulum::Pendulum;

#[test]
fn with_the_dare_terminal_weight_mpc_applies_the_lqr_law() {
    // an unstable, coupled system (eigenvalues 1.05 and 0.9 plus a slow mode)
    let a = matrix![1.05, 0.1, 0.0; 0.0, 0.9, 0.2; 0.05, 0.0, 1.0];
    let b = matrix![0.0, 0.1; 0.1, 0.0; 0.05, 0.05];
    let q = SMatrix::<f64, 3, 3>::from_diagonal(&vector![1.0, 0.5, 2.0]);
    let r = matrix![0.1, 0.02; 0.02, 0.2];
    let lq = fixed::dare(&a, &b, &q, &r).unwrap();
    let (p, k) = (lq.p, lq.k); // u = K x, as the MPC's gain
    let m = LinearDynamics::new(a, b);
    let (cost, term) = (
        QuadraticCost::new(q, r),
        QuadraticTerminalCost::new(p, SVector::zeros()),
    );
    let problem = Problem::new(&m, &cost, &term);
    for solve in [Method::Ilqr, Method::Ddp] {
        let mut mpc = Mpc::<3, 2>::new(15, solve, Options::default());
        let mut x = vector![1.0, -2.0, 0.5];
        for _ in 0..10 {
            let step = mpc.step(&problem, &x).unwrap();
            assert!(step.solution.converged());
            let law = lq.control(&x);
            assert!(
                (step.control - law).amax() < 1e-9 * (1.0 + law.amax()),
                "{solve:?}"
            );
            assert!(
                (step.gain - k).amax() < 1e-9,
                "{solve:?}: {} vs {k}",
                step.gain
            );
            x = m.step(&x, &step.control);
        }
    }
    // the first-order entry point (for dynamics without second derivatives) agrees
    let mut mpc = Mpc::<3, 2>::new(15, Method::Ddp, Options::default());
    let x = vector![0.3, 0.1, -1.0];
    let step = mpc.step_first_order(&problem, &x).unwrap();
    assert!((step.control - k * x).amax() < 1e-9);
}

/// The pendulum (theta = 0 hanging down) held upright by MPC.
fn upright_problem() -> (QuadraticCost<2, 1>, QuadraticTerminalCost<2>) {
    let up = vector![std::f64::consts::PI, 0.0];
    let cost = QuadraticCost::new(matrix![10.0, 0.0; 0.0, 1.0], matrix![0.1])
        .tracking(up, SVector::zeros());
    (
        cost,
        QuadraticTerminalCost::new(matrix![100.0, 0.0; 0.0, 10.0], up),
    )
}

#[test]
fn the_shifted_warm_start_makes_later_steps_cheap() {
    let model = Pendulum::new();
    let (cost, term) = upright_problem();
    let problem = Problem::new(&model, &cost, &term);
    let mut mpc = Mpc::<2, 1>::new(40, Method::Ddp, Options::default());
    let run = mpc
        .closed_loop(&problem, &vector![2.8, 0.0], 60, |x, u, _| model.step(x, u))
        .unwrap();
    assert_eq!(run.unconverged, 0);
    let first = run.iterations[0];
    let later = run.iterations[1..].iter().max().copied().unwrap_or(0);
    println!("iterations per step: {:?}", run.iterations);
    assert!(
        first >= 3 && later <= 2,
        "first {first}, later at most {later}"
    );
    let last = run.states.last().unwrap();
    assert!(
        (last[0] - std::f64::consts::PI).abs() < 1e-3 && last[1].abs() < 1e-2,
        "{last}"
    );
    assert_eq!(run.states.len(), 61);
    assert!(run.median_solve_ms() <= run.worst_solve_ms());
}

#[test]
fn a_mismatched_pushed_plant_is_held_upright_with_capped_iterations() {
    let model = Pendulum::new();
    // the plant: 20 % more gravity torque, more damping, and two pushes on the rate
    let plant_model = Pendulum {
        a: 1.2 * model.a,
        b: 2.0 * model.b,
        ..model
    };
    let (cost, term) = upright_problem();
    let problem = Problem::new(&model, &cost, &term);
    let options = Options {
        max_iterations: 3,
        ..Options::default()
    };
    for solve in [Method::Ilqr, Method::Ddp] {
        let mut mpc = Mpc::<2, 1>::new(30, solve, options);
        let run = mpc
            .closed_loop(
                &problem,
                &vector![std::f64::consts::PI, 0.0],
                200,
                |x, u, k| {
                    let push = if k == 50 || k == 120 { 1.5 } else { 0.0 };
                    plant_model.step(x, u) + vector![0.0, push]
                },
            )
            .unwrap();
        let worst = run
            .states
            .iter()
            .map(|x| (x[0] - std::f64::consts::PI).abs())
            .fold(0.0, f64::max);
        let last = run.states.last().unwrap();
        println!(
            "{solve:?}: worst tilt {worst}, last {last}, cost {}",
            run.cost
        );
        assert!(worst < 0.5, "{solve:?}: tilted {worst} rad");
        // the steady state is offset by the mismatch (no integral action), but small
        assert!(
            (last[0] - std::f64::consts::PI).abs() < 0.05,
            "{solve:?}: {last}"
        );
        assert!(run.iterations.iter().all(|&i| i <= 3));
    }
}

#[test]
fn bad_input_is_a_typed_error_and_keeps_the_warm_start() {
    let model = Pendulum::new();
    let (cost, term) = upright_problem();
    let problem = Problem::new(&model, &cost, &term);
    let mut mpc = Mpc::<2, 1>::new(20, Method::Ddp, Options::default());
    let x = vector![3.0, 0.0];
    let first = mpc.step(&problem, &x).unwrap();
    let next = model.step(&x, &first.control);
    assert!(matches!(
        mpc.step(&problem, &vector![f64::NAN, 0.0]),
        Err(DdpError::NonFinite {
            what: costate::ddp::Argument::InitialState,
            ..
        })
    ));
    // the warm start survived: the next real step is a cheap re-solve
    let step = mpc.step(&problem, &next).unwrap();
    assert!(
        step.solution.converged() && step.solution.iterations <= 2,
        "{:?}",
        step.solution
    );
    assert!(matches!(
        Mpc::<2, 1>::new(20, Method::Ilqr, Options::default())
            .with_initial_controls(&[SVector::zeros(); 3]),
        Err(DdpError::LengthMismatch {
            expected: 20,
            got: 3,
            ..
        })
    ));
    let mut empty = Mpc::<2, 1>::new(0, Method::Ilqr, Options::default());
    assert_eq!(empty.step(&problem, &x), Err(DdpError::EmptyHorizon));
}

#[test]
fn a_step_allocates_nothing() {
    let model = Pendulum::new();
    let (cost, term) = upright_problem();
    let problem = Problem::new(&model, &cost, &term);
    let mut mpc = Mpc::<2, 1>::new(30, Method::Ddp, Options::default());
    let mut x = vector![2.9, 0.0];
    let u = mpc.step(&problem, &x).unwrap().control;
    x = model.step(&x, &u);
    let info = allocation_counter::measure(|| {
        for _ in 0..5 {
            let u = mpc.step(&problem, &x).unwrap().control;
            x = model.step(&x, &u);
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}

#[test]
fn a_fixed_controller_allocates_nothing_and_steps_as_the_heap_one() {
    let model = Pendulum::new();
    let (cost, term) = upright_problem();
    let problem = Problem::new(&model, &cost, &term);
    let mut heap = Mpc::<2, 1>::new(30, Method::Ddp, Options::default());
    let mut x = vector![2.9, 0.0];
    let mut expected = Vec::new();
    for _ in 0..4 {
        let step = heap.step(&problem, &x).unwrap();
        expected.push(step);
        x = model.step(&x, &step.control);
    }
    let mut steps = [None; 4];
    // construction included: the inline workspace is the caller's value, built in place
    let info = allocation_counter::measure(|| {
        let mut mpc = Mpc::<2, 1, Fixed<31>>::fixed(Method::Ddp, Options::default());
        assert_eq!(mpc.horizon(), 30);
        let mut x = vector![2.9, 0.0];
        for s in steps.iter_mut() {
            let step = mpc.step(&problem, &x).unwrap();
            x = model.step(&x, &step.control);
            *s = Some(step);
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
    for (s, e) in steps.iter().zip(&expected) {
        assert_eq!(s.as_ref(), Some(e));
    }
}
