//! Criterion benchmarks of [`costate::lqr::lyapunov`] on the seeded systems of
//! `tests/common/seeded.rs` (single-threaded):
//!
//! - `lyapunov_{continuous,discrete,sylvester}/{n}`, n = 4, 16, 64, 256: the default method;
//!   `scripts/compare_lyapunov.py` runs these beside SciPy. With `COSTATE_LYAPUNOV_DUMP=dir`
//!   set, each solution is also written to `dir/{equation}_n{n}.f64` (column-major
//!   little-endian), which the script compares with SciPy's, and its Smith steps to
//!   `dir/{equation}_n{n}.steps`.
//! - `lyapunov_method/{continuous,discrete}_{schur,smith}_{n}`: the two methods, the
//!   measurement that chose [`Method::Auto`].
//! - `sylvester_split/{schur_forms,bartels_stewart,smith}_{n}`: where Bartels–Stewart's time
//!   goes: nalgebra's two real Schur forms alone, the whole Bartels–Stewart solve, and Smith.
//! - `hewer/16`: Hewer's policy iteration (`adp::lq::hewer`) on a seeded n = 16, m = 4 plant from
//!   the zero gain, whose Stein solves are this module's.
//!
//! With `LYAPUNOV_SOLVES=N` in the environment the binary runs `N` default-method solves of each
//! equation at the order `LYAPUNOV_N` (default 64), or of the one equation `LYAPUNOV_EQ`
//! (`continuous`, `discrete`, `sylvester`), and no criterion groups: a loop for
//! `perf stat -e task-clock` (`LYAPUNOV_SOLVES=2000 perf stat -e task-clock
//! target/release/deps/lyapunov-<hash>`), steadier than wall-clock samples on a shared machine.

use std::hint::black_box;
use std::io::Write;
use std::time::Duration;

use costate::adp::lq::{LqIterationOptions, hewer};
use costate::lqr::lyapunov::{
    LyapunovSolution, Method, lyapunov_with, stein_with, sylvester, sylvester_with,
};
use criterion::{BenchmarkId, Criterion, criterion_group};
use faer::Mat;

#[path = "../tests/common/seeded.rs"]
mod seeded;
use seeded::Seeded;

const SIZES: [usize; 4] = [4, 16, 64, 256];

fn dump(eq: &str, n: usize, s: &LyapunovSolution) {
    if let Some(dir) = std::env::var_os("COSTATE_LYAPUNOV_DUMP") {
        let dir = std::path::Path::new(&dir);
        let mut f = std::fs::File::create(dir.join(format!("{eq}_n{n}.f64"))).expect("dump file");
        for v in s.x.as_slice() {
            f.write_all(&v.to_le_bytes()).expect("write");
        }
        std::fs::write(
            dir.join(format!("{eq}_n{n}.steps")),
            s.iterations.to_string(),
        )
        .expect("write");
    }
}

fn timing(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, n: usize) {
    if n >= 64 {
        g.sample_size(10)
            .measurement_time(Duration::from_secs(if n == 256 { 6 } else { 2 }));
    } else {
        g.sample_size(40).measurement_time(Duration::from_secs(1));
    }
}

const EQUATIONS: [&str; 3] = ["continuous", "discrete", "sylvester"];

/// The seeded system of one equation at one order, solved by the default method.
struct System {
    eq: &'static str,
    s: Seeded,
    ac: nalgebra::DMatrix<f64>,
    ad: nalgebra::DMatrix<f64>,
    syl: (
        nalgebra::DMatrix<f64>,
        nalgebra::DMatrix<f64>,
        nalgebra::DMatrix<f64>,
    ),
}

impl System {
    fn new(eq: &'static str, n: usize) -> Self {
        let s = Seeded::new(n);
        let (ac, ad, syl) = (s.a_continuous(), s.a_discrete(), s.sylvester());
        Self { eq, s, ac, ad, syl }
    }

    fn solve(&self) -> LyapunovSolution {
        match self.eq {
            "continuous" => lyapunov_with(&self.ac, &self.s.q, Method::Auto),
            "discrete" => stein_with(&self.ad, &self.s.q, Method::Auto),
            _ => sylvester(&self.syl.0, &self.syl.1, &self.syl.2),
        }
        .expect("solves")
    }
}

fn equations(c: &mut Criterion) {
    for eq in EQUATIONS {
        let mut g = c.benchmark_group(format!("lyapunov_{eq}"));
        for n in SIZES {
            let sys = System::new(eq, n);
            timing(&mut g, n);
            dump(eq, n, &sys.solve());
            g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
                bench.iter(|| black_box(sys.solve()))
            });
        }
        g.finish();
    }
}

fn methods(c: &mut Criterion) {
    let mut g = c.benchmark_group("lyapunov_method");
    for n in SIZES {
        let s = Seeded::new(n);
        timing(&mut g, n);
        let (ac, ad) = (s.a_continuous(), s.a_discrete());
        for (name, method) in [("schur", Method::Schur), ("smith", Method::Smith)] {
            g.bench_function(format!("continuous_{name}_{n}"), |bench| {
                bench.iter(|| black_box(lyapunov_with(&ac, &s.q, method).expect("solves")))
            });
            g.bench_function(format!("discrete_{name}_{n}"), |bench| {
                bench.iter(|| black_box(stein_with(&ad, &s.q, method).expect("solves")))
            });
        }
    }
    g.finish();
}

fn sylvester_split(c: &mut Criterion) {
    let mut g = c.benchmark_group("sylvester_split");
    for n in [64, 256] {
        let (a, b, cc) = Seeded::new(n).sylvester();
        timing(&mut g, n);
        g.bench_function(format!("schur_forms_{n}"), |bench| {
            bench.iter(|| {
                let sa = nalgebra::linalg::Schur::new(a.clone());
                let sb = nalgebra::linalg::Schur::new(b.clone());
                black_box((sa, sb))
            })
        });
        for (name, method) in [("bartels_stewart", Method::Schur), ("smith", Method::Smith)] {
            g.bench_function(format!("{name}_{n}"), |bench| {
                bench.iter(|| black_box(sylvester_with(&a, &b, &cc, method).expect("solves")))
            });
        }
    }
    g.finish();
}

fn policy_iteration(c: &mut Criterion) {
    let (n, m) = (16, 4);
    let s = Seeded::new(n);
    let a = Mat::from_fn(n, n, |i, j| s.a0[(i, j)] * 1.2);
    let b = Mat::from_fn(n, m, |i, j| s.h[(i, j)] / (n as f64).sqrt());
    let q = Mat::<f64>::identity(n, n);
    let r = Mat::<f64>::identity(m, m);
    let k0 = Mat::<f64>::zeros(m, n);
    let opts = LqIterationOptions::default();
    let mut g = c.benchmark_group("hewer");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    g.bench_function("16", |bench| {
        bench.iter(|| {
            black_box(
                hewer(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    k0.as_ref(),
                    &opts,
                )
                .expect("converges"),
            )
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    equations,
    methods,
    sylvester_split,
    policy_iteration
);

fn main() {
    if let Ok(count) = std::env::var("LYAPUNOV_SOLVES") {
        let count: usize = count.parse().expect("LYAPUNOV_SOLVES is a count of solves");
        let n =
            std::env::var("LYAPUNOV_N").map_or(64, |n| n.parse().expect("LYAPUNOV_N is an order"));
        let only = std::env::var("LYAPUNOV_EQ").ok();
        for eq in EQUATIONS {
            if only.as_deref().is_some_and(|o| o != eq) {
                continue;
            }
            let sys = System::new(eq, n);
            let mut steps = 0;
            for _ in 0..count {
                steps += black_box(sys.solve()).iterations;
            }
            println!("{eq} n = {n}: {count} solves, {steps} Smith steps");
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
