//! Basis functions `phi(x)` for `V(x) = W' phi(x)`, with exact gradients.
//!
//! The DSL / codegen will generate basis gradients at compile time; until it exists the
//! gradients here are written in closed form (`d/dx_i prod_j x_j^{e_j} = e_i x_i^{e_i - 1}
//! prod_{j != i} x_j^{e_j}`), exact to rounding, never finite differences.

use nalgebra::SVector;

use crate::adp::{AdpError, Setting};
use crate::ddp::error::first_invalid;

/// A set of `L` scalar functions of `x in R^NX` with their exact gradients.
pub trait Basis<const NX: usize> {
    /// Number of functions `L`.
    fn len(&self) -> usize;
    /// `true` if the basis is empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Writes `phi_k(x)` into `phi[k]` and `grad phi_k(x)` into `grad[k]` (`k < L`).
    fn eval(&self, x: &SVector<f64, NX>, phi: &mut [f64], grad: &mut [SVector<f64, NX>]);
}

/// All monomials `x_1^{e_1} ... x_NX^{e_NX}` with `min_degree <= sum e <= max_degree`, ordered by
/// degree, and within a degree by decreasing exponent of `x_1`, then `x_2`, ...
/// (for `NX = 2`, degree 2..4: `x1^2, x1 x2, x2^2, x1^3, x1^2 x2, ..., x2^4`).
///
/// ```
/// use costate::hjb::basis::{Basis, Monomials};
/// use nalgebra::{SVector, vector};
/// let b = Monomials::<2>::new(2, 2)?;
/// assert_eq!(b.exponents(), &[[2, 0], [1, 1], [0, 2]]);
/// let (mut phi, mut grad) = (vec![0.0; 3], vec![SVector::<f64, 2>::zeros(); 3]);
/// b.eval(&vector![3.0, 2.0], &mut phi, &mut grad);
/// assert_eq!(phi, vec![9.0, 6.0, 4.0]);
/// assert_eq!(grad[1], vector![2.0, 3.0]); // d(x1 x2) = (x2, x1)
/// # Ok::<(), costate::adp::AdpError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Monomials<const NX: usize> {
    exps: Vec<[u32; NX]>,
}

impl<const NX: usize> Monomials<NX> {
    /// The monomials of total degree `min_degree ..= max_degree`.
    pub fn new(min_degree: u32, max_degree: u32) -> Result<Self, AdpError> {
        first_invalid(
            [
                (
                    min_degree <= max_degree,
                    Setting::Degrees,
                    "min_degree must be <= max_degree",
                ),
                (NX >= 1, Setting::StateDimension, "must be >= 1"),
            ],
            AdpError::invalid,
        )?;
        let mut exps = Vec::new();
        for d in min_degree..=max_degree {
            let mut e = [0u32; NX];
            compositions(d, 0, &mut e, &mut exps);
        }
        Ok(Self { exps })
    }

    /// The exponent vectors, in basis order.
    pub fn exponents(&self) -> &[[u32; NX]] {
        &self.exps
    }
}

/// All `e` with `sum e[i..] = rest`, `e[i]` decreasing first.
fn compositions<const NX: usize>(rest: u32, i: usize, e: &mut [u32; NX], out: &mut Vec<[u32; NX]>) {
    if i == NX - 1 {
        e[i] = rest;
        out.push(*e);
        return;
    }
    for k in (0..=rest).rev() {
        e[i] = k;
        compositions(rest - k, i + 1, e, out);
    }
}

impl<const NX: usize> Basis<NX> for Monomials<NX> {
    fn len(&self) -> usize {
        self.exps.len()
    }

    fn eval(&self, x: &SVector<f64, NX>, phi: &mut [f64], grad: &mut [SVector<f64, NX>]) {
        for (k, e) in self.exps.iter().enumerate() {
            let mut v = 1.0;
            for j in 0..NX {
                v *= x[j].powi(e[j] as i32);
            }
            phi[k] = v;
            for i in 0..NX {
                grad[k][i] = if e[i] == 0 {
                    0.0
                } else {
                    let mut g = e[i] as f64 * x[i].powi(e[i] as i32 - 1);
                    for j in 0..NX {
                        if j != i {
                            g *= x[j].powi(e[j] as i32);
                        }
                    }
                    g
                };
            }
        }
    }
}
