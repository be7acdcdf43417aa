//! Criterion benchmark of one iLQR solve of a linear-quadratic problem at nx = 12, nu = 4,
//! T = 100 (it converges after one step: two derivative sweeps, two backward passes, one
//! forward pass and the initial rollout), and the same with DDP's second-order term (zero
//! for linear dynamics, so the difference is the cost of asking for it), and that DDP solve
//! with the method chosen at run time (`ddp_by_method`, [`costate::ddp::Solver::solve`]).
//!
//! The backward pass alone at the same sizes: the kernel the solver runs
//! (`backward_T100/kernel`, [`costate::ddp::knot`]) against the nalgebra arithmetic it
//! replaced (`backward_T100/nalgebra`, unconstrained iLQR), on the same 100 knots.
//!
//! `cargo bench -p costate --bench ddp`
//!
//! With `KNOT_SWEEPS=N` in the environment the binary runs `N` kernel sweeps of
//! `backward_T100` and exits: a fixed amount of work to time as CPU time on a loaded machine
//! (`KNOT_SWEEPS=100000 perf stat -e task-clock target/release/deps/ddp-<hash>`);
//! with `ILQR_SOLVES=N`, `N` iLQR solves of `lq_nx12_nu4_T100` likewise.

use std::hint::black_box;
use std::time::Duration;

use costate::ddp::knot::{self, KnotInput, KnotOutput};
use costate::ddp::{Method, Options, Problem, Solver, WarmStart};
use costate::model::{
    Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost, StageCost, StageDerivatives,
    TerminalCost, TerminalDerivatives,
};
use criterion::{Criterion, criterion_group};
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

/// The solves' initial state.
fn x0() -> SVector<f64, NX> {
    SVector::from_fn(|i, _| (i as f64).sin())
}

fn solve(c: &mut Criterion) {
    let (m, cost, terminal) = lq();
    let problem = Problem::new(&m, &cost, &terminal);
    let x0 = x0();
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
    // DDP chosen at run time: the same solve behind `Solver::solve`'s dispatch
    g.bench_function("ddp_by_method", |bch| {
        bch.iter(|| {
            black_box(
                solver
                    .solve(
                        black_box(Method::Ddp),
                        &problem,
                        black_box(&x0),
                        WarmStart::Controls(&us),
                        &options,
                    )
                    .unwrap(),
            )
        })
    });
    g.finish();
}

/// The inputs of one backward pass along a rollout of the LQ problem.
struct Knots {
    fx: Vec<SMatrix<f64, NX, NX>>,
    fu: Vec<SMatrix<f64, NX, NU>>,
    stage: Vec<StageDerivatives<NX, NU>>,
    terminal: TerminalDerivatives<NX>,
}

fn knots() -> Knots {
    let (m, cost, terminal) = lq();
    let mut x = SVector::<f64, NX>::from_fn(|i, _| (i as f64).sin());
    let mut k = Knots {
        fx: vec![SMatrix::zeros(); T],
        fu: vec![SMatrix::zeros(); T],
        stage: vec![StageDerivatives::default(); T],
        terminal: TerminalDerivatives::default(),
    };
    for t in 0..T {
        let u = SVector::<f64, NU>::from_fn(|i, _| 0.1 * ((t + i) as f64).cos());
        let next = m.linearize(&x, &u, &mut k.fx[t], &mut k.fu[t]);
        cost.derivatives(t, &x, &u, &mut k.stage[t]);
        x = next;
    }
    terminal.derivatives(&x, &mut k.terminal);
    k
}

/// Value functions and gains of one sweep.
struct Sweep {
    vx: Vec<SVector<f64, NX>>,
    vxx: Vec<SMatrix<f64, NX, NX>>,
    k: Vec<SVector<f64, NU>>,
    gain: Vec<SMatrix<f64, NU, NX>>,
}

impl Sweep {
    fn new() -> Self {
        Self {
            vx: vec![SVector::zeros(); T + 1],
            vxx: vec![SMatrix::zeros(); T + 1],
            k: vec![SVector::zeros(); T],
            gain: vec![SMatrix::zeros(); T],
        }
    }
}

fn sweep_kernel(kn: &Knots, s: &mut Sweep) -> f64 {
    let isa = knot::Isa::detect();
    let mut scratch = knot::Scratch::default();
    s.vx[T] = kn.terminal.lx;
    s.vxx[T] = kn.terminal.lxx;
    let mut clamped = [false; NU];
    let mut dg = 0.0;
    for t in (0..T).rev() {
        let (vx, vx_after) = s.vx.split_at_mut(t + 1);
        let (vxx, vxx_after) = s.vxx.split_at_mut(t + 1);
        let input = KnotInput {
            vx_next: &vx_after[0],
            vxx_next: &vxx_after[0],
            gap: None,
            fx: &kn.fx[t],
            fu: &kn.fu[t],
            gradient: &kn.stage[t],
            hessians: &kn.stage[t],
            lxx_symmetric: false,
            mu: 0.0,
            bounds: None,
        };
        let out = KnotOutput {
            vx: &mut vx[t],
            vxx: &mut vxx[t],
            k: &mut s.k[t],
            gain: &mut s.gain[t],
            clamped: &mut clamped,
        };
        let none = |_: &SVector<f64, NX>,
                    _: &mut SMatrix<f64, NX, NX>,
                    _: &mut SMatrix<f64, NX, NU>,
                    _: &mut SMatrix<f64, NU, NU>| {};
        dg += knot::backward(isa, &input, none, out, &mut scratch)
            .unwrap()
            .dg;
    }
    dg
}

/// The per-knot arithmetic the solver ran before the kernel (unconstrained, closed gaps).
fn sweep_nalgebra(kn: &Knots, s: &mut Sweep) -> f64 {
    s.vx[T] = kn.terminal.lx;
    s.vxx[T] = kn.terminal.lxx;
    let mut dg = 0.0;
    for t in (0..T).rev() {
        let (vxx_next, vx_next) = (s.vxx[t + 1], s.vx[t + 1]);
        let (fx, fu, d) = (&kn.fx[t], &kn.fu[t], &kn.stage[t]);
        let vxx_fx = vxx_next * fx;
        let vxx_fu = vxx_next * fu;
        let qxx = d.lxx + fx.tr_mul(&vxx_fx);
        let qux = d.lux + fu.tr_mul(&vxx_fx);
        let quu = d.luu + fu.tr_mul(&vxx_fu);
        let qx = d.lx + fx.tr_mul(&vx_next);
        let qu = d.lu + fu.tr_mul(&vx_next);
        let chol = quu.cholesky().unwrap();
        let (k, gain) = (-chol.solve(&qu), -chol.solve(&qux));
        let quu_k = quu * k;
        let vx = qx + gain.tr_mul(&(quu_k + qu)) + qux.tr_mul(&k);
        let qux_k = qux.tr_mul(&gain);
        let vxx = qxx + gain.tr_mul(&(quu * gain)) + qux_k + qux_k.transpose();
        let vxx = (vxx + vxx.transpose()) * 0.5;
        assert!(vx.iter().all(|v| v.is_finite()) && vxx.iter().all(|v| v.is_finite()));
        s.vx[t] = vx;
        s.vxx[t] = vxx;
        s.k[t] = k;
        s.gain[t] = gain;
        dg -= qu.dot(&k);
    }
    dg
}

fn backward(c: &mut Criterion) {
    let kn = knots();
    let (mut a, mut b) = (Sweep::new(), Sweep::new());
    // the two compute the same sweep
    let (da, db) = (sweep_kernel(&kn, &mut a), sweep_nalgebra(&kn, &mut b));
    assert!((da - db).abs() <= 1e-10 * db.abs());
    assert!((a.vxx[0] - b.vxx[0]).amax() <= 1e-10 * b.vxx[0].amax());
    let mut g = c.benchmark_group("backward_T100");
    g.bench_function("kernel", |bch| {
        bch.iter(|| black_box(sweep_kernel(black_box(&kn), &mut a)))
    });
    g.bench_function("nalgebra", |bch| {
        bch.iter(|| black_box(sweep_nalgebra(black_box(&kn), &mut b)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = backward, solve
}
fn main() {
    if let Ok(n) = std::env::var("KNOT_SWEEPS") {
        let n: usize = n.parse().expect("KNOT_SWEEPS is a count of sweeps");
        let kn = knots();
        let mut s = Sweep::new();
        let mut dg = 0.0;
        for _ in 0..n {
            dg += sweep_kernel(black_box(&kn), &mut s);
        }
        println!("{n} sweeps, sum of dg {dg:e}");
        return;
    }
    if let Ok(n) = std::env::var("ILQR_SOLVES") {
        let n: usize = n.parse().expect("ILQR_SOLVES is a count of solves");
        let (m, cost, terminal) = lq();
        let problem = Problem::new(&m, &cost, &terminal);
        let x0 = x0();
        let us = vec![SVector::<f64, NU>::zeros(); T];
        let mut solver = Solver::<NX, NU>::new(T);
        let mut cost_sum = 0.0;
        for _ in 0..n {
            let warm = WarmStart::Controls(&us);
            let s = solver.ilqr(&problem, black_box(&x0), warm, &Options::default());
            cost_sum += s.expect("the LQ problem solves").cost;
        }
        println!("{n} solves, sum of costs {cost_sum:e}");
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
