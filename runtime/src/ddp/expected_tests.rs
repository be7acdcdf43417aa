//! The line search's model of the reduction on an infeasible iterate (open gaps), checked
//! against the reduction a rollout actually gives: exact at `alpha = 1`, with the actual
//! reduction's slope there (the sign of FDDP's gap term).

use nalgebra::{SMatrix, SVector};

use super::{FirstOrder, Problem, Solver, WarmStart};
use crate::ddp::Options;
use crate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
use crate::simd::Isa;
use crate::splitmix::{GOLDEN, mix};

type Lq<const NX: usize, const NU: usize> = (
    LinearDynamics<NX, NU>,
    QuadraticCost<NX, NU>,
    QuadraticTerminalCost<NX>,
);

/// The model's and the rollout's reductions at each `alpha`, after one backward pass from
/// the warm start.
fn model_and_actual<const NX: usize, const NU: usize>(
    lq: &Lq<NX, NU>,
    x0: &SVector<f64, NX>,
    states: &[SVector<f64, NX>],
    controls: &[SVector<f64, NU>],
    alphas: &[f64],
) -> Vec<(f64, f64)> {
    let p = Problem::new(&lq.0, &lq.1, &lq.2);
    let mut solver = Solver::<NX, NU>::new(controls.len());
    let options = Options {
        max_iterations: 0,
        ..Options::default()
    };
    let warm = WarmStart::Trajectory { states, controls };
    let start = solver.ilqr(&p, x0, warm, &options).unwrap();
    assert!(start.max_gap > 0.0, "the warm start must leave gaps open");
    let bw = solver
        .backward(Isa::detect(), &p, &FirstOrder, 0.0, false)
        .expect("a convex problem's backward pass");
    let (dg, dq) = solver.reduction_terms(&bw, false);
    alphas
        .iter()
        .map(|&alpha| {
            let trial = solver.forward(&p, alpha, false, x0).unwrap();
            (solver.expected(dg, dq, alpha, true), start.cost - trial)
        })
        .collect()
}

/// Worked by hand: `T = 1`, `F(x, u) = x`, `l = u^2 / 2`, `lf = x^2 / 2`, warm start
/// `xs = [0, 0]`, `us = [0]`, `x0 = 1`. The rollout of length `alpha` ends at `x = alpha`, so
/// the actual reduction is `-alpha^2 / 2`; the model is `-alpha + 1.5 alpha^2 - alpha^3`
/// (with the opposite sign of the gap term it was `-alpha - alpha^2 / 2 + alpha^3`: -0.5 at
/// one half and slope +1 at one).
#[test]
fn hand_worked_gap_closing_step() {
    let lq: Lq<1, 1> = (
        LinearDynamics::new(SMatrix::identity(), SMatrix::zeros()),
        QuadraticCost::new(SMatrix::zeros(), SMatrix::identity()),
        QuadraticTerminalCost::new(SMatrix::identity(), SVector::zeros()),
    );
    let (xs, us) = ([SVector::zeros(); 2], [SVector::zeros()]);
    let h = 1e-6;
    let r = model_and_actual(
        &lq,
        &SVector::repeat(1.0),
        &xs,
        &us,
        &[0.5, 1.0, 1.0 - h, 1.0 + h],
    );
    assert!((r[0].1 + 0.125).abs() < 1e-15, "actual at 1/2: {}", r[0].1);
    assert!((r[0].0 + 0.25).abs() < 1e-15, "model at 1/2: {}", r[0].0);
    assert!((r[1].0 + 0.5).abs() < 1e-15 && (r[1].1 + 0.5).abs() < 1e-15);
    let slope = (r[3].0 - r[2].0) / (2.0 * h);
    assert!((slope + 1.0).abs() < 1e-8, "model slope at 1: {slope}");
}

/// A seeded uniform stream in `[-1, 1)`.
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        (mix(self.0) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn matrix<const R: usize, const C: usize>(&mut self, scale: f64) -> SMatrix<f64, R, C> {
        SMatrix::from_fn(|_, _| scale * self.next())
    }
}

/// Random linear-quadratic problems from random, dynamically inconsistent trajectories: the
/// model is exact at a full step, and its slope there is the actual reduction's (central
/// differences; the actual reduction is quadratic in `alpha`, so they are exact up to
/// rounding).
#[test]
fn model_is_exact_and_tangent_at_the_full_step() {
    const NX: usize = 4;
    const NU: usize = 2;
    const T: usize = 12;
    for seed in 0..20u64 {
        let mut s = Stream(seed.wrapping_mul(0x5851_f42d_4c95_7f2d));
        let a = SMatrix::<f64, NX, NX>::identity() + s.matrix(0.3);
        let q = {
            let m: SMatrix<f64, NX, NX> = s.matrix(1.0);
            m * m.transpose() + SMatrix::identity() * 0.1
        };
        let r = {
            let m: SMatrix<f64, NU, NU> = s.matrix(1.0);
            m * m.transpose() + SMatrix::identity() * 0.1
        };
        let lq: Lq<NX, NU> = (
            LinearDynamics::new(a, s.matrix(1.0)),
            QuadraticCost::new(q, r),
            QuadraticTerminalCost::new(q * 10.0, s.matrix(1.0)),
        );
        let x0: SVector<f64, NX> = s.matrix(1.0);
        let xs: Vec<SVector<f64, NX>> = (0..=T).map(|_| s.matrix(1.0)).collect();
        let us: Vec<SVector<f64, NU>> = (0..T).map(|_| s.matrix(1.0)).collect();
        let h = 1e-4;
        let r = model_and_actual(&lq, &x0, &xs, &us, &[1.0, 1.0 - h, 1.0 + h]);
        let scale = r[0].1.abs().max(1.0);
        assert!(
            (r[0].0 - r[0].1).abs() <= 1e-10 * scale,
            "seed {seed}: model {} actual {} at alpha = 1",
            r[0].0,
            r[0].1
        );
        let model_slope = (r[2].0 - r[1].0) / (2.0 * h);
        let actual_slope = (r[2].1 - r[1].1) / (2.0 * h);
        assert!(
            (model_slope - actual_slope).abs() <= 1e-6 * actual_slope.abs().max(scale),
            "seed {seed}: slope of the model {model_slope}, of the actual reduction {actual_slope}"
        );
    }
}
