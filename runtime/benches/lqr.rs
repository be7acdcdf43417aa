//! Criterion benchmarks of the LQR family (single-threaded):
//!
//! - `dare/{n}`, `care/{n}`: the SciPy peer's random systems (n = 4, 16, 64, 256, m = n/4, read
//!   from `tests/fixtures/riccati_n{n}.{json,bin}`), one reused [`RiccatiSolver`] per size.
//! - `scipy/carex20_n421`: CAREX 20 of SciPy's ARE suite (n = 421, m = 211).
//! - `care_near_marginal/{n}`: the near-marginal CAREs of `tests/fixtures/near_marginal.json`
//!   with δ = 1e-6 (n = 4, 16, 64): the path where doubling settles with `E_k` not vanished
//!   and the solver takes the Schur route.
//! - `riccati_condition/{dare,care}_{plain,condition}/{n}`: one solve without and with the
//!   condition estimate ([`RiccatiOptions::condition`]) on the seeded systems of
//!   `tests/common/seeded.rs` (n = 4, 16, 64, 128; `A = A0 / sqrt(n)`, `B` its first n/4
//!   columns of `B0 / sqrt(n)`, `Q = HH'/n`, `R = I`): the estimate's cost as a ratio to the
//!   solve (`cargo bench -p costate --bench lqr -- riccati_condition`).
//! - `backward_n12_m4_N1000/{fixed,faer}`: the finite-horizon backward pass with affine terms and
//!   cross terms, n = 12, m = 4, N = 1000. Throughput is reported in elements = floating-point
//!   operations, so criterion's `Gelem/s` reads as GFLOP/s (the count is in [`backward_flops`]).
//!
//! `cargo bench -p costate --bench lqr`; `scripts/compare_riccati.py` runs it beside SciPy and
//! python-control and prints the ratios.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Duration;

use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate::lqr::finite_dense::{DenseFiniteHorizonLqr, DenseStage, DenseTerminal};
use costate::lqr::riccati::{RiccatiOptions, RiccatiSolution, RiccatiSolver};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use faer::{Col, Mat};
use nalgebra::{SMatrix, SVector};

fn fixture(n: usize) -> [Mat<f64>; 4] {
    let v = common::fixture(&format!("riccati_n{n}.json"));
    [&v["A"], &v["B"], &v["Q"], &v["R"]].map(common::mat)
}

/// One DARE (`kind == "dare"`) or CARE solve of `[A, B, Q, R]`.
fn solve(
    solver: &mut RiccatiSolver,
    kind: &str,
    [a, b, q, r]: [&Mat<f64>; 4],
    opts: &RiccatiOptions,
) -> RiccatiSolution {
    let s = if kind == "dare" {
        solver.dare(a, b, q, r, opts)
    } else {
        solver.care(a, b, q, r, opts)
    };
    s.expect("solves")
}

fn riccati(c: &mut Criterion) {
    for kind in ["dare", "care"] {
        let mut g = c.benchmark_group(kind);
        for n in [4usize, 16, 64, 256] {
            let [a, b, q, r] = fixture(n);
            let mut solver = RiccatiSolver::new(n, b.ncols());
            let opts = RiccatiOptions::default();
            if n >= 64 {
                g.sample_size(10)
                    .measurement_time(Duration::from_secs(if n == 256 { 8 } else { 3 }));
            } else {
                g.sample_size(50).measurement_time(Duration::from_secs(2));
            }
            g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
                bench.iter(|| black_box(solve(&mut solver, kind, [&a, &b, &q, &r], &opts)))
            });
        }
        g.finish();
    }
}

/// The near-marginal CAREs (δ = 1e-6) of the test family: the Schur route's cost.
fn near_marginal(c: &mut Criterion) {
    let d = common::fixture("near_marginal.json");
    let mut g = c.benchmark_group("care_near_marginal");
    g.sample_size(20).measurement_time(Duration::from_secs(3));
    for case in d["cases"].as_array().expect("cases") {
        if case["kind"] != "care" || case["delta"].as_f64() != Some(1e-6) {
            continue;
        }
        let n = case["n"].as_u64().expect("n") as usize;
        let [a, b, q, r] = [&case["A"], &case["B"], &case["Q"], &case["R"]].map(common::mat);
        let mut solver = RiccatiSolver::new(n, b.ncols());
        let opts = RiccatiOptions::default();
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
            bench.iter(|| {
                let s = solver.care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts);
                black_box(s.expect("solves"))
            })
        });
    }
    g.finish();
}

/// The solve with and without the condition estimate (see the crate docs of this bench).
fn condition(c: &mut Criterion) {
    let mut g = c.benchmark_group("riccati_condition");
    for n in [4usize, 16, 64, 128] {
        let s = common::seeded::Seeded::new(n);
        let m = (n / 4).max(1);
        let a = Mat::from_fn(n, n, |i, j| s.a0[(i, j)]);
        let b = Mat::from_fn(n, m, |i, j| s.b0[(i, j)]);
        let q = Mat::from_fn(n, n, |i, j| s.q[(i, j)]);
        let r = Mat::<f64>::identity(m, m);
        let mut solver = RiccatiSolver::new(n, m);
        if n >= 64 {
            g.sample_size(10).measurement_time(Duration::from_secs(4));
        } else {
            g.sample_size(30).measurement_time(Duration::from_secs(2));
        }
        for kind in ["dare", "care"] {
            for estimate in [false, true] {
                let opts = RiccatiOptions {
                    condition: estimate,
                    ..RiccatiOptions::default()
                };
                let name = format!("{kind}_{}", if estimate { "condition" } else { "plain" });
                g.bench_with_input(BenchmarkId::new(name, n), &n, |bench, _| {
                    bench.iter(|| black_box(solve(&mut solver, kind, [&a, &b, &q, &r], &opts)))
                });
            }
        }
    }
    g.finish();
}

/// CAREX 20 of SciPy's suite (n = 421, m = 211; `tests/fixtures/scipy_are.json`), which the
/// solver once diagnosed for 181 s: now solved (or refused) in one solve's time.
fn carex20(c: &mut Criterion) {
    let d = common::fixture("scipy_are.json");
    let case = d["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .find(|c| c["suite"] == "TestSolveContinuousAre" && c["index"] == 19)
        .expect("CAREX 20");
    let [a, b, q, r] = [&case["A"], &case["B"], &case["Q"], &case["R"]].map(common::mat);
    let mut solver = RiccatiSolver::new(a.nrows(), b.ncols());
    let opts = RiccatiOptions::default();
    let mut g = c.benchmark_group("scipy");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("carex20_n421", |bench| {
        bench.iter(|| {
            black_box(solver.care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts)).is_ok()
        })
    });
    g.finish();
}

/// Floating-point operations of one backward step (n states, m inputs), counting a multiply-add
/// as 2: V A, V B, A'(VA), B'(VA), B'(VB), Vf, A'vf, B'vf, Cholesky (m³/3), the two solves
/// (2m²(n+1)), Q_xu K, Q_xu k.
pub fn backward_flops(n: usize, m: usize) -> u64 {
    let (n, m) = (n as u64, m as u64);
    2 * n * n * n
        + 2 * n * n * m
        + 2 * n * n * n
        + 2 * m * n * n
        + 2 * m * m * n
        + 2 * n * n
        + 2 * n * n
        + 2 * n * m
        + m * m * m / 3
        + 2 * m * m * (n + 1)
        + 2 * n * n * m
        + 2 * n * m
}

const NX: usize = 12;
const NU: usize = 4;
const HORIZON: usize = 1000;

fn backward(c: &mut Criterion) {
    // a deterministic, well-conditioned time-varying problem (no RNG needed)
    let w = |t: usize, i: usize, j: usize| (((t * 31 + i * 7 + j * 13) % 17) as f64 - 8.0) / 80.0;
    let mut fixed = Vec::with_capacity(HORIZON);
    let mut dense = Vec::with_capacity(HORIZON);
    for t in 0..HORIZON {
        let a = SMatrix::<f64, NX, NX>::from_fn(|i, j| if i == j { 1.0 } else { 0.0 } + w(t, i, j));
        let b = SMatrix::<f64, NX, NU>::from_fn(|i, j| w(t, i + 3, j) * 4.0);
        let cxx = SMatrix::<f64, NX, NX>::from_fn(|i, j| if i == j { 1.0 } else { 0.0 });
        let cxu = SMatrix::<f64, NX, NU>::from_fn(|i, j| w(t, i, j + 5) * 0.1);
        let cuu = SMatrix::<f64, NU, NU>::from_fn(|i, j| if i == j { 0.5 } else { 0.0 });
        let f = SVector::<f64, NX>::from_fn(|i, _| w(t, i, 2));
        let cx = SVector::<f64, NX>::from_fn(|i, _| w(t, i, 9));
        let cu = SVector::<f64, NU>::from_fn(|i, _| w(t, i, 4));
        fixed.push(Stage {
            a,
            b,
            f,
            cxx,
            cxu,
            cuu,
            cx,
            cu,
        });
        let m = |s: &[f64], r: usize, c: usize| Mat::from_fn(r, c, |i, j| s[i + r * j]);
        dense.push(DenseStage {
            a: m(a.as_slice(), NX, NX),
            b: m(b.as_slice(), NX, NU),
            f: Col::from_fn(NX, |i| f[i]),
            cxx: m(cxx.as_slice(), NX, NX),
            cxu: m(cxu.as_slice(), NX, NU),
            cuu: m(cuu.as_slice(), NU, NU),
            cx: Col::from_fn(NX, |i| cx[i]),
            cu: Col::from_fn(NU, |i| cu[i]),
        });
    }
    let tf = Terminal::<NX>::quadratic(SMatrix::identity());
    let td = DenseTerminal {
        vxx: Mat::identity(NX, NX),
        vx: Col::zeros(NX),
    };
    let mut g = c.benchmark_group("backward_n12_m4_N1000");
    g.throughput(Throughput::Elements(
        backward_flops(NX, NU) * HORIZON as u64,
    ));
    g.sample_size(30).measurement_time(Duration::from_secs(3));
    let mut lf = FiniteHorizonLqr::<NX, NU>::new(HORIZON);
    g.bench_function("fixed", |bench| {
        bench.iter(|| lf.backward(black_box(&fixed), &tf).expect("pd"))
    });
    let mut ld = DenseFiniteHorizonLqr::new(NX, NU, HORIZON);
    g.bench_function("faer", |bench| {
        bench.iter(|| ld.backward(black_box(&dense), &td).expect("pd"))
    });
    g.finish();
}

criterion_group!(
    benches,
    riccati,
    near_marginal,
    carex20,
    condition,
    backward
);
criterion_main!(benches);
