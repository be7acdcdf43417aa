//! The seeded OCP QPs of the peer comparison (`scripts/compare_qp.py`), defined once for the
//! tests, the bench and the timing binary `examples/src/bin/qp_bench.rs` (which writes them to
//! JSON for the peers, so Python needs no generator of its own). Public but hidden: test data,
//! not API.
//!
//! From SplitMix64's uniform `[-1, 1)` stream ([`crate::adp::plant::ProbingNoise`], amplitude
//! 1, the given seed), drawn in this order, `n = NX`: `A = 0.9 I + 0.1 G / sqrt(n)` (stable,
//! spectral radius near 0.96, so the problems are feasible at every horizon), `B = 0.2 G`, `Q = diag(1 + 0.5 G)`, `R = diag(0.1 (1 + 0.5 G))`,
//! `S = 0.01 G` (so `[Q S'; S R]` stays positive definite), `f = 0.01 G`, the polytope's `D = G / sqrt(n)`,
//! `E = 0.5 G` (time-invariant), `x0 = 0.5 G`; then per knot the reference
//! `x_ref,t = 2 sin(0.1 t + i)` for state `i` (outside the state box, so it binds),
//! `q_t = -Q x_ref,t`, `r_t = 0.05 G`. Bounds: `|x| <= 1`, `|u| <= 0.5`,
//! `|D x + E u| <= 1` at every knot but the last; the terminal cost `10 Q` and terminal state
//! bounds `|x_T| <= 0.5`.

use nalgebra::{SMatrix, SVector};

use super::{InitialState, OcpQp};
use crate::adp::plant::ProbingNoise;

/// The seeded problem of horizon `horizon`.
pub fn problem<const NX: usize, const NU: usize, const NC: usize>(
    seed: u64,
    horizon: usize,
) -> OcpQp<NX, NU, NC> {
    let mut g = ProbingNoise::new(1.0, seed);
    let mut draw = || g.sample();
    let s = 1.0 / (NX as f64).sqrt();
    let a = SMatrix::<f64, NX, NX>::from_fn(|i, j| if i == j { 0.9 } else { 0.0 })
        + SMatrix::<f64, NX, NX>::from_fn(|_, _| 0.1 * s * draw());
    let b = SMatrix::<f64, NX, NU>::from_fn(|_, _| 0.2 * draw());
    let qd = SVector::<f64, NX>::from_fn(|_, _| 1.0 + 0.5 * draw());
    let rd = SVector::<f64, NU>::from_fn(|_, _| 0.1 * (1.0 + 0.5 * draw()));
    let cross = SMatrix::<f64, NU, NX>::from_fn(|_, _| 0.01 * draw());
    let f = SVector::<f64, NX>::from_fn(|_, _| 0.01 * draw());
    let d = SMatrix::<f64, NC, NX>::from_fn(|_, _| s * draw());
    let e = SMatrix::<f64, NC, NU>::from_fn(|_, _| 0.5 * draw());
    let x0 = SVector::<f64, NX>::from_fn(|_, _| 0.5 * draw());
    let q = SMatrix::<f64, NX, NX>::from_diagonal(&qd);
    let r = SMatrix::<f64, NU, NU>::from_diagonal(&rd);
    let mut p = OcpQp::<NX, NU, NC>::new(horizon);
    p.x0 = InitialState::Fixed(x0);
    for t in 0..=horizon {
        let x_ref = SVector::<f64, NX>::from_fn(|i, _| 2.0 * (0.1 * t as f64 + i as f64).sin());
        let k = p.knot_mut(t);
        k.x_lower = SVector::repeat(-1.0);
        k.x_upper = SVector::repeat(1.0);
        if t < horizon {
            k.lxx = q;
            k.lx = -(q * x_ref);
            k.luu = r;
            k.lux = cross;
            k.lu = SVector::from_fn(|_, _| 0.05 * draw());
            k.a = a;
            k.b = b;
            k.f = f;
            k.u_lower = SVector::repeat(-0.5);
            k.u_upper = SVector::repeat(0.5);
            k.d = d;
            k.e = e;
            k.g_lower = SVector::repeat(-1.0);
            k.g_upper = SVector::repeat(1.0);
        } else {
            k.lxx = q * 10.0;
            k.lx = -(q * x_ref) * 10.0;
            k.x_lower = SVector::repeat(-0.5);
            k.x_upper = SVector::repeat(0.5);
        }
    }
    p
}
