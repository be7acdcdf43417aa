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

use std::hint::black_box;
use std::io::Write;
use std::time::Duration;

use costate::adp::lq::{LqIterationOptions, hewer};
use costate::lqr::lyapunov::{
    LyapunovSolution, Method, lyapunov_with, stein_with, sylvester, sylvester_with,
};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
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

fn equations(c: &mut Criterion) {
    for eq in ["continuous", "discrete", "sylvester"] {
        let mut g = c.benchmark_group(format!("lyapunov_{eq}"));
        for n in SIZES {
            let s = Seeded::new(n);
            timing(&mut g, n);
            let solve = || match eq {
                "continuous" => lyapunov_with(&s.a_continuous(), &s.q, Method::Auto),
                "discrete" => stein_with(&s.a_discrete(), &s.q, Method::Auto),
                _ => {
                    let (a, b, cc) = s.sylvester();
                    sylvester(&a, &b, &cc)
                }
            };
            dump(eq, n, &solve().expect("solves"));
            let (ac, ad, (sa, sb, sc)) = (s.a_continuous(), s.a_discrete(), s.sylvester());
            g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
                bench.iter(|| {
                    black_box(
                        match eq {
                            "continuous" => lyapunov_with(&ac, &s.q, Method::Auto),
                            "discrete" => stein_with(&ad, &s.q, Method::Auto),
                            _ => sylvester(&sa, &sb, &sc),
                        }
                        .expect("solves"),
                    )
                })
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
criterion_main!(benches);
