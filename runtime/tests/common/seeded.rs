//! The seeded Lyapunov / Stein / Sylvester systems of `scripts/compare_lyapunov.py`, generated
//! here and in the script from the same SplitMix64 stream
//! ([`costate::adp::plant::ProbingNoise`], amplitude 1), so only SciPy's solutions need to be
//! stored (`tests/fixtures/lyapunov_*.npy`) and n = 256 needs no fixture at all.
//!
//! With `G(seed)` filling matrices column by column with uniform `[-1, 1)` entries, seed
//! `1000 + n`, in this order `A0, H, B0` (each n x n), `s = 1/sqrt(n)`:
//! - continuous: `A = s A0 - I` (eigenvalues near `-1 ± 0.58`), `Q = H H' / n`;
//! - discrete: `A = 1.2 s A0` (spectral radius near 0.7), the same `Q`;
//! - Sylvester: `A = s A0 + I`, `B = s B0 + I`, `C = H`.
#![allow(dead_code)]

use costate::adp::plant::ProbingNoise;
use nalgebra::DMatrix;

/// The matrices of one size.
pub struct Seeded {
    /// `A0 / sqrt(n)`.
    pub a0: DMatrix<f64>,
    /// `B0 / sqrt(n)`.
    pub b0: DMatrix<f64>,
    /// `H`.
    pub h: DMatrix<f64>,
    /// `H H' / n`.
    pub q: DMatrix<f64>,
}

impl Seeded {
    /// The system of size `n`.
    pub fn new(n: usize) -> Self {
        let mut g = ProbingNoise::new(1.0, 1000 + n as u64);
        let mut next = || {
            let mut m = DMatrix::zeros(n, n);
            for j in 0..n {
                for i in 0..n {
                    m[(i, j)] = g.sample();
                }
            }
            m
        };
        let s = 1.0 / (n as f64).sqrt();
        let a0 = next() * s;
        let h = next();
        let b0 = next() * s;
        let q = &h * h.transpose() / n as f64;
        Self { a0, b0, h, q }
    }

    /// `A` of the continuous Lyapunov equation.
    pub fn a_continuous(&self) -> DMatrix<f64> {
        let n = self.a0.nrows();
        &self.a0 - DMatrix::identity(n, n)
    }

    /// `A` of the Stein equation.
    pub fn a_discrete(&self) -> DMatrix<f64> {
        &self.a0 * 1.2
    }

    /// `A, B, C` of the Sylvester equation.
    pub fn sylvester(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.a0.nrows();
        let i = DMatrix::identity(n, n);
        (&self.a0 + &i, &self.b0 + &i, self.h.clone())
    }
}
