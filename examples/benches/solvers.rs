//! Criterion benchmarks of the showcase solves on the DSL models: one full cart-pole swing-up
//! by DDP and by iLQR (from zero force, to convergence; with the examples' Gauss-Newton
//! fallback, `Options::gauss_newton_fallback`, as for the 7-link chain), the 2-link arm's swing of the
//! Crocoddyl comparison (T = 100, from gravity compensation, Crocoddyl's stopping rule), the
//! 7-link chain's reach (T = 100, from zero torques; its derivatives through the RK4 stages at
//! run time), and one warm-started MPC step of the
//! cart-pole held upright (the steady state of `examples/mpc_cartpole.rs`'s controller: the
//! plant equals the model, so the shifted warm start is nearly optimal), and the same step
//! under the cart track of `examples/mpc_cartpole_track.rs` (`ConstrainedMpc`, shifted
//! multipliers).
//!
//! `cargo bench -p costate-examples --bench solvers`

use std::hint::black_box;
use std::time::Duration;

use costate::ddp::{Fixed, Method, MultiplierStart, Options, Problem, Solver};
use costate::model::Dynamics;
use costate::mpc::{ConstrainedMpc, Mpc};
use costate::nalgebra::{SVector, vector};
use costate_examples::crocoddyl::{arm2_problem, crocoddyl_stopping};
use costate_examples::models::cartpole::{self, Cartpole, Task};
use costate_examples::problems::{
    CARTPOLE_HORIZON, CHAIN7_HORIZON, CartTrack, MPC_HORIZON, TRACK_LIMIT,
    cartpole_mpc_track_options, cartpole_swing_up, chain7_reach,
};
use criterion::{Criterion, criterion_group, criterion_main};

fn swing_up(c: &mut Criterion) {
    let swing = cartpole_swing_up(Cartpole::default(), &Task::default());
    let options = Options {
        max_iterations: 500,
        gauss_newton_fallback: true,
        ..Options::default()
    };
    let mut solver = Solver::<4, 1>::new(CARTPOLE_HORIZON);
    let mut g = c.benchmark_group("cartpole_swing_up_T80");
    g.measurement_time(Duration::from_secs(10));
    for method in Method::BOTH {
        g.bench_function(method.key(), |b| {
            b.iter(|| {
                let sol = swing.solve(&mut solver, method, &options);
                black_box(sol.map(|s| s.cost).unwrap_or(f64::NAN))
            })
        });
    }
    g.finish();
}

fn arm_swing(c: &mut Criterion) {
    let options = crocoddyl_stopping();
    let arm = arm2_problem::definition();
    let mut solver = Solver::<4, 2>::new(arm2_problem::HORIZON);
    let mut g = c.benchmark_group("arm2_swing_T100");
    for method in Method::BOTH {
        g.bench_function(method.key(), |b| {
            b.iter(|| {
                let sol = arm.solve(&mut solver, method, &options);
                black_box(sol.map(|s| s.cost).unwrap_or(f64::NAN))
            })
        });
    }
    g.finish();
}

fn chain7(c: &mut Criterion) {
    let options = Options {
        gauss_newton_fallback: true,
        ..Options::default()
    };
    let reach = chain7_reach();
    let mut solver = Solver::<14, 7>::new(CHAIN7_HORIZON);
    let mut g = c.benchmark_group("chain7_reach_T100");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    for method in Method::BOTH {
        g.bench_function(method.key(), |b| {
            b.iter(|| {
                let sol = reach.solve(&mut solver, method, &options);
                black_box(sol.map(|s| s.cost).unwrap_or(f64::NAN))
            })
        });
    }
    // the same DDP in a workspace that keeps no stage sensitivities (`Fixed`'s default), so
    // each lambda-Hessian runs the RK4 forward sweep again: what keeping them saves
    let mut recomputing = Box::new(Solver::<14, 7, Fixed<{ CHAIN7_HORIZON + 1 }>>::fixed());
    g.bench_function("ddp_recomputed", |b| {
        b.iter(|| {
            let sol = reach.solve(&mut *recomputing, Method::Ddp, &options);
            black_box(sol.map(|s| s.cost).unwrap_or(f64::NAN))
        })
    });
    g.finish();
}

fn mpc_step(c: &mut Criterion) {
    let model = Cartpole::default();
    let task = Task {
        q: [1.0, 10.0, 0.1, 0.1],
        qf: [10.0, 100.0, 1.0, 1.0],
        ..Task::default()
    };
    let (running, terminal) = (cartpole::Running::new(task), cartpole::Terminal::new(task));
    let problem = Problem::new(&model, &running, &terminal);
    let options = Options {
        max_iterations: 5,
        ..Options::default()
    };
    let upright = [SVector::<f64, 4>::from(task.target); MPC_HORIZON + 1];
    let mut mpc = Mpc::<4, 1>::new(MPC_HORIZON, Method::Ddp, options)
        .with_initial_trajectory(&upright, &[SVector::zeros(); MPC_HORIZON])
        .unwrap_or_else(|e| panic!("{e}"));
    // settle the controller from a small tilt, then time one step from where it keeps it
    let mut x = vector![0.0, std::f64::consts::PI - 0.05, 0.0, 0.0];
    for _ in 0..20 {
        let u = mpc
            .step(&problem, &x)
            .map(|s| s.control)
            .unwrap_or_default();
        x = model.step(&x, &u);
    }
    c.bench_function("cartpole_mpc_step_T40_ddp", |b| {
        b.iter(|| {
            let step = mpc.step(&problem, black_box(&x));
            black_box(step.map(|s| s.control[0]).unwrap_or(f64::NAN))
        })
    });

    // the same step under the cart track of `mpc_cartpole_track` (inactive at this state:
    // the price of the outer loop, its multiplier update and the track's derivatives)
    let track = CartTrack { p_max: TRACK_LIMIT };
    let constrained = problem.with_constraints(&track, &track);
    let mut al = ConstrainedMpc::<4, 1, 2, 2>::new(
        MPC_HORIZON,
        Method::Ddp,
        cartpole_mpc_track_options(MultiplierStart::KeptWithPenalty),
    );
    al.set_initial_trajectory(&upright, &[SVector::zeros(); MPC_HORIZON])
        .unwrap_or_else(|e| panic!("{e}"));
    let mut y = vector![0.0, std::f64::consts::PI - 0.05, 0.0, 0.0];
    for _ in 0..20 {
        let u = al
            .step(&constrained, &y)
            .map(|s| s.control)
            .unwrap_or_default();
        y = model.step(&y, &u);
    }
    c.bench_function("cartpole_track_mpc_step_T40_ddp", |b| {
        b.iter(|| {
            let step = al.step(&constrained, black_box(&y));
            black_box(step.map(|s| s.control[0]).unwrap_or(f64::NAN))
        })
    });
}

criterion_group!(benches, swing_up, arm_swing, chain7, mpc_step);
criterion_main!(benches);
