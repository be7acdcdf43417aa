//! Criterion benchmark of one iLQR solve of a linear-quadratic problem at nx = 12, nu = 4,
//! T = 100 (it converges after one step: two derivative sweeps, two backward passes, one
//! forward pass and the initial rollout), and the same with DDP's second-order term (zero
//! for linear dynamics, so the difference is the cost of asking for it).
//!
//! `cargo bench -p costate --bench ddp`

use std::hint::black_box;
use std::time::Duration;

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SMatrix, SVector};

const NX: usize = 12;
const NU: usize = 4;
const T: usize = 100;

fn lq() -> (
    LinearDynamics<NX, NU>,
    QuadraticCost<NX, NU>,
    QuadraticTerminalCost<NX>,
) {
    // a deterministic, mildly unstable chain with coupled inputs
    let a = SMatrix::<f64, NX, NX>::from_fn(|i, j| {
        if i == j {
            1.01
        } else if j == i + 1 {
            0.1
        } else {
            0.01 * ((i * 7 + j * 3) % 5) as f64 - 0.02
        }
    });
    let b = SMatrix::<f64, NX, NU>::from_fn(|i, j| if i % NU == j { 0.1 } else { 0.01 });
    let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
    let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
    (LinearDynamics::new(a, b), cost, terminal)
}

fn solve(c: &mut Criterion) {
    let (m, cost, terminal) = lq();
    let problem = Problem::new(&m, &cost, &terminal);
    let x0 = SVector::<f64, NX>::from_fn(|i, _| (i as f64).sin());
    let us = vec![SVector::<f64, NU>::zeros(); T];
    let options = Options::default();
    let mut solver = Solver::<NX, NU>::new(T);
    let mut g = c.benchmark_group("lq_nx12_nu4_T100");
    g.bench_function("ilqr_solve", |bch| {
        bch.iter(|| {
            black_box(
                solver
                    .ilqr(&problem, black_box(&x0), WarmStart::Controls(&us), &options)
                    .unwrap(),
            )
        })
    });
    g.bench_function("ddp_solve", |bch| {
        bch.iter(|| {
            black_box(
                solver
                    .ddp(&problem, black_box(&x0), WarmStart::Controls(&us), &options)
                    .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = solve
}
criterion_main!(benches);
