//! Simulated plants (the "environment" of the learners) and probing noise.
//!
//! The model-free learners never see `A` or `B`: they receive measured samples. To run them one
//! needs a plant to measure. [`ContinuousLinearPlant`] integrates `xdot = A x + B u` under a
//! state feedback together with the running cost (the cost is an extra state, as the seed's
//! "adding V as a state" prescribes) by classical RK4; [`DiscreteLinearPlant`] steps
//! `x+ = A x + B u`. [`ProbingNoise`] is a small deterministic generator of the exploration
//! signal that keeps the data persistently exciting. [`power_plant`] is seed 002's benchmark
//! system.

use crate::lqr::MatrixInput;
use faer::{Mat, MatRef};

use super::{AdpError, Setting};
use crate::check::{check_lq, check_matrix, check_vector};
use crate::ddp::error::first_invalid;
use crate::lqr::Operand;
use crate::splitmix::{GOLDEN, mix};

/// Deterministic probing noise: uniform on `[-amplitude, amplitude]` from the SplitMix64
/// generator (Steele, Lea & Flood 2014), so a learning run is reproducible without a `rand`
/// dependency.
///
/// ```
/// use costate::adp::plant::ProbingNoise;
/// let mut n = ProbingNoise::new(0.5, 7);
/// let v: Vec<f64> = (0..1000).map(|_| n.sample()).collect();
/// assert!(v.iter().all(|x| x.abs() <= 0.5));
/// assert!(v.iter().sum::<f64>().abs() / 1000.0 < 0.05);
/// ```
#[derive(Debug, Clone)]
pub struct ProbingNoise {
    state: u64,
    amplitude: f64,
}

impl ProbingNoise {
    /// Noise of the given amplitude from a seed.
    pub fn new(amplitude: f64, seed: u64) -> Self {
        Self {
            state: seed ^ GOLDEN,
            amplitude,
        }
    }

    /// The next value, uniform on `[-amplitude, amplitude]`.
    pub fn sample(&mut self) -> f64 {
        self.state = self.state.wrapping_add(GOLDEN);
        let z = mix(self.state);
        let unit = (z >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
        self.amplitude * (2.0 * unit - 1.0)
    }

    /// Fills `out` with independent samples.
    pub fn fill(&mut self, out: &mut [f64]) {
        for v in out {
            *v = self.sample();
        }
    }
}

/// `xdot = A x + B u` with `u = K x`, integrated with the running cost
/// `c(t) = int (x'Qx + u'Ru) dt` by RK4 on the augmented state `(x, c)`.
#[derive(Debug, Clone)]
pub struct ContinuousLinearPlant {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    x: Vec<f64>,
    k: [Vec<f64>; 4],
    kc: [f64; 4],
    tmp: Vec<f64>,
    u: Vec<f64>,
}

impl ContinuousLinearPlant {
    /// A plant with state `x0` and the cost weights `Q`, `R` it reports.
    pub fn new(
        a: impl MatrixInput,
        b: impl MatrixInput,
        q: impl MatrixInput,
        r: impl MatrixInput,
        x0: &[f64],
    ) -> Result<Self, AdpError> {
        let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
        let (n, m) = check_lq(a, b, q, r)?;
        check_vector(Operand::InitialState, x0, n)?;
        Ok(Self {
            a: a.to_owned(),
            b: b.to_owned(),
            q: q.to_owned(),
            r: r.to_owned(),
            x: x0.to_vec(),
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            kc: [0.0; 4],
            tmp: vec![0.0; n],
            u: vec![0.0; m],
        })
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Sets the state (a new initial condition, e.g. to re-excite the learner).
    pub fn reset(&mut self, x: &[f64]) -> Result<(), AdpError> {
        check_vector(Operand::State, x, self.x.len())?;
        self.x.copy_from_slice(x);
        Ok(())
    }

    /// Derivative of `(x, c)` at `x` under `u = K x` into `(dx, dc)`.
    fn rhs(&mut self, gain: MatRef<'_, f64>, x: &[f64], stage: usize) {
        let (n, m) = (self.a.nrows(), self.b.ncols());
        for i in 0..m {
            self.u[i] = (0..n).map(|j| gain[(i, j)] * x[j]).sum();
        }
        let mut c = 0.0;
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += self.a[(i, j)] * x[j];
                c += x[i] * self.q[(i, j)] * x[j];
            }
            for j in 0..m {
                s += self.b[(i, j)] * self.u[j];
            }
            self.k[stage][i] = s;
        }
        for i in 0..m {
            for j in 0..m {
                c += self.u[i] * self.r[(i, j)] * self.u[j];
            }
        }
        self.kc[stage] = c;
    }

    /// Advances by `duration` under `u = K x` with `substeps` RK4 steps and returns the cost
    /// `int (x'Qx + u'Ru) dt` over the interval.
    pub fn advance(
        &mut self,
        gain: impl MatrixInput,
        duration: f64,
        substeps: usize,
    ) -> Result<f64, AdpError> {
        let gain = gain.as_faer();
        let (n, m) = (self.a.nrows(), self.b.ncols());
        check_matrix(Operand::Gain, gain, m, n)?;
        first_invalid(
            [
                (substeps >= 1, Setting::Substeps, "must be >= 1"),
                (
                    duration.is_finite() && duration >= 0.0,
                    Setting::Duration,
                    "must be finite and >= 0",
                ),
            ],
            AdpError::invalid,
        )?;
        let h = duration / substeps as f64;
        let mut cost = 0.0;
        let mut x = std::mem::take(&mut self.x);
        for _ in 0..substeps {
            self.rhs(gain, &x, 0);
            for i in 0..n {
                self.tmp[i] = x[i] + 0.5 * h * self.k[0][i];
            }
            let t = std::mem::take(&mut self.tmp);
            self.rhs(gain, &t, 1);
            let mut t = t;
            for i in 0..n {
                t[i] = x[i] + 0.5 * h * self.k[1][i];
            }
            self.rhs(gain, &t, 2);
            for i in 0..n {
                t[i] = x[i] + h * self.k[2][i];
            }
            self.rhs(gain, &t, 3);
            self.tmp = t;
            for i in 0..n {
                x[i] += h / 6.0
                    * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
            }
            cost += h / 6.0 * (self.kc[0] + 2.0 * self.kc[1] + 2.0 * self.kc[2] + self.kc[3]);
        }
        self.x = x;
        if !cost.is_finite() || self.x.iter().any(|v| !v.is_finite()) {
            return Err(AdpError::Diverged {
                iteration: 0,
                what: Operand::PlantState,
                norm: f64::INFINITY,
            });
        }
        Ok(cost)
    }
}

/// `x+ = A x + B u`.
#[derive(Debug, Clone)]
pub struct DiscreteLinearPlant {
    a: Mat<f64>,
    b: Mat<f64>,
    x: Vec<f64>,
    next: Vec<f64>,
}

impl DiscreteLinearPlant {
    /// A plant with state `x0`.
    pub fn new(a: impl MatrixInput, b: impl MatrixInput, x0: &[f64]) -> Result<Self, AdpError> {
        let (a, b) = (a.as_faer(), b.as_faer());
        let n = a.nrows();
        check_matrix(Operand::A, a, n, n)?;
        check_matrix(Operand::B, b, n, b.ncols())?;
        check_vector(Operand::InitialState, x0, n)?;
        Ok(Self {
            a: a.to_owned(),
            b: b.to_owned(),
            x: x0.to_vec(),
            next: vec![0.0; n],
        })
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Applies `u` for one step and returns the new state.
    pub fn step(&mut self, u: &[f64]) -> Result<&[f64], AdpError> {
        let (n, m) = (self.a.nrows(), self.b.ncols());
        check_vector(Operand::Control, u, m)?;
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += self.a[(i, j)] * self.x[j];
            }
            for j in 0..m {
                s += self.b[(i, j)] * u[j];
            }
            self.next[i] = s;
        }
        std::mem::swap(&mut self.x, &mut self.next);
        Ok(&self.x)
    }
}

/// Seed 002's power plant (Wang, Zhou & Wen 1993, as used by Vrabie et al. 2009): `(A, B)` of
/// `xdot = A x + B u`, 4 states and 1 input, open-loop stable.
///
/// `A(1,1) = -0.0665` and `A(4,1) = 0.6` are the source system's values (the seed's slides lost
/// digits and print -0.665 and 6); `B` is as printed. The seed's cost is `Q = I`, `R = 1`.
///
/// ```
/// use costate::adp::linalg::spectral_abscissa;
/// use costate::adp::plant::power_plant;
/// let (a, b) = power_plant();
/// assert_eq!((a.nrows(), a.ncols(), b.nrows(), b.ncols()), (4, 4, 4, 1));
/// assert!(spectral_abscissa(a.as_ref())? < 0.0);
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
pub fn power_plant() -> (Mat<f64>, Mat<f64>) {
    let a = faer::mat![
        [-0.0665, 8.0, 0.0, 0.0],
        [0.0, -3.663, 3.663, 0.0],
        [-6.86, 0.0, -13.736, -13.736],
        [0.6, 0.0, 0.0, 0.0]
    ];
    let b = faer::mat![[0.0], [0.0], [13.736], [0.0]];
    (a, b)
}
