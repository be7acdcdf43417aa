//! Criterion benchmark of the OCP interior-point QP (`costate::qp`) at the peer comparison's
//! size: `seeded::problem::<12, 4, 4>` (nx = 12, nu = 4, four polytopic rows per stage, boxes
//! on states and controls), `T = 100`, one cold solve at the default options per sample
//! (`qp_T100/cold`, the whole solve after the workspace's allocation), over seeds 1 and 3 (15
//! and 17 iterations), and the same solve after a primal-dual warm start from a neighbouring
//! problem's solution (`qp_T100/warm`).
//!
//! `cargo bench -p costate --bench qp`
//!
//! With `QP_SOLVES=N` in the environment the binary runs `N` cold solves of each seed and
//! exits: a fixed amount of work to time as CPU time on a loaded machine
//! (`QP_SOLVES=2000 /usr/bin/time -f %U target/release/deps/qp-<hash>`); `QP_REFINEMENT=N`
//! sets `Options::refinement` for them (the default's cost against none).

use std::hint::black_box;
use std::time::Duration;

use costate::qp::{Options, Qp, Start, seeded};
use criterion::{Criterion, criterion_group};

const T: usize = 100;
const SEEDS: [u64; 2] = [1, 3];

fn cold(c: &mut Criterion) {
    let mut g = c.benchmark_group("qp_T100");
    let options = Options::default();
    for seed in SEEDS {
        let p = seeded::problem::<12, 4, 4>(seed, T);
        let mut qp = Qp::<12, 4, 4>::new(T);
        g.bench_function(format!("cold/seed{seed}"), |b| {
            b.iter(|| {
                let r = qp.solve(black_box(&p), &options, Start::Cold).unwrap();
                black_box(r.cost)
            })
        });
    }
    // warm: the solution of seed 1 with its linear cost terms scaled by 1.01 starts seed 1
    let p = seeded::problem::<12, 4, 4>(1, T);
    let mut near = p.clone();
    for k in near.knots_mut() {
        k.lx *= 1.01;
    }
    let mut qp = Qp::<12, 4, 4>::new(T);
    g.bench_function("warm/seed1", |b| {
        b.iter(|| {
            let _ = qp.solve(&near, &options, Start::Cold).unwrap();
            let r = qp
                .solve(black_box(&p), &options, Start::PrimalDual)
                .unwrap();
            black_box(r.cost)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(5)).warm_up_time(Duration::from_secs(1));
    targets = cold
}

fn main() {
    if let Ok(n) = std::env::var("QP_SOLVES") {
        let n: usize = n.parse().expect("QP_SOLVES is a count of solves");
        let mut options = Options::default();
        if let Ok(r) = std::env::var("QP_REFINEMENT") {
            options.refinement = r.parse().expect("QP_REFINEMENT is a count of rounds");
        }
        let mut sum = 0.0;
        let mut iterations = 0;
        for seed in SEEDS {
            let p = seeded::problem::<12, 4, 4>(seed, T);
            let mut qp = Qp::<12, 4, 4>::new(T);
            for _ in 0..n {
                let r = qp.solve(black_box(&p), &options, Start::Cold).unwrap();
                sum += r.cost;
                iterations += r.iterations;
            }
        }
        println!("{n} solves per seed, {iterations} iterations, sum of costs {sum:e}");
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
