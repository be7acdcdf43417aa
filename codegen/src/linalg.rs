//! Linear algebra written out as expressions: sums and cumulative sums of vectors, dot
//! products, and the `L D L'` factorisation and solve of a fixed-size symmetric
//! positive-definite matrix, as straight-line code (the mass-matrix solve `M(q) qdd = rhs` of a
//! mechanical system). Everything here is ordinary nodes, so it is differentiated and emitted
//! like any other expression.

use crate::error::{Error, Result};
use crate::expr::{Expr, Graph};
use crate::matrix::{SymmetricMatrix, dot};

impl Graph {
    /// `terms[0] + terms[1] + ...`, added left to right as a loop over an `f64` would (no
    /// terms: the constant zero).
    pub fn sum<'g>(&'g self, terms: impl IntoIterator<Item = Expr<'g>>) -> Expr<'g> {
        let mut terms = terms.into_iter();
        match terms.next() {
            Some(first) => terms.fold(first, |acc, t| acc + t),
            None => self.constant(0.0),
        }
    }

    /// The running sums `[t0, t0 + t1, t0 + t1 + t2, ...]`, each built on the one before (the
    /// absolute angles of a chain from its joint angles, for instance).
    pub fn cumsum<'g>(&'g self, terms: &[Expr<'g>]) -> Vec<Expr<'g>> {
        let mut out: Vec<Expr<'g>> = Vec::with_capacity(terms.len());
        for &t in terms {
            let next = match out.last() {
                Some(&acc) => acc + t,
                None => t,
            };
            out.push(next);
        }
        out
    }

    /// `sum_k a[k] b[k]`, accumulated in order.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `a` and `b` have the same length.
    pub fn dot<'g>(&'g self, a: &[Expr<'g>], b: &[Expr<'g>]) -> Result<Expr<'g>> {
        if a.len() != b.len() {
            return Err(Error::LengthMismatch {
                context: "Graph::dot",
                expected: a.len(),
                found: b.len(),
            });
        }
        Ok(dot(self, a.iter().copied().zip(b.iter().copied())))
    }
}

/// The factorisation `A = L D L'` of a symmetric matrix, with `L` unit lower triangular and
/// `D` diagonal, as expressions: made by [`SymmetricMatrix::ldl`], used by [`Ldl::solve`].
///
/// Unlike Cholesky it needs no square roots. The factorisation has no pivoting: it exists
/// for every symmetric positive-definite `A` (every pivot `d[j]` is then positive), which a
/// mass matrix is; where `A` is singular the emitted code divides by zero, as the plain
/// `f64` formula would, and yields infinities or NaN.
#[derive(Debug, Clone)]
pub struct Ldl<'g> {
    /// Strictly lower part of `L`, packed row by row: `(1,0), (2,0), (2,1), (3,0), ...`.
    l: Vec<Expr<'g>>,
    /// The pivots.
    d: Vec<Expr<'g>>,
}

impl<'g> Ldl<'g> {
    fn l(&self, i: usize, j: usize) -> Expr<'g> {
        self.l[i * (i - 1) / 2 + j]
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.d.len()
    }

    /// The pivots, the diagonal of `D`.
    pub fn pivots(&self) -> &[Expr<'g>] {
        &self.d
    }

    /// Entry `(i, j)` of `L` (ones on the diagonal, zeros above), or `None` outside it.
    pub fn l_entry(&self, i: usize, j: usize) -> Option<Expr<'g>> {
        let n = self.dim();
        if i >= n || j >= n {
            return None;
        }
        let d = self.d[0];
        Some(match i.cmp(&j) {
            std::cmp::Ordering::Greater => self.l(i, j),
            std::cmp::Ordering::Equal => d.graph().constant(1.0),
            std::cmp::Ordering::Less => d.graph().constant(0.0),
        })
    }

    /// The solution `x` of `A x = rhs`: `L y = rhs` forward, `z = D^-1 y`, `L' x = z` backward.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `rhs.len()` is the dimension.
    pub fn solve(&self, rhs: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        let n = self.dim();
        if rhs.len() != n {
            return Err(Error::LengthMismatch {
                context: "Ldl::solve right-hand side",
                expected: n,
                found: rhs.len(),
            });
        }
        let mut y: Vec<Expr<'g>> = Vec::with_capacity(n);
        for i in 0..n {
            let mut yi = rhs[i];
            for (k, &yk) in y.iter().enumerate() {
                yi -= self.l(i, k) * yk;
            }
            y.push(yi);
        }
        let mut x: Vec<Expr<'g>> = y.iter().zip(&self.d).map(|(&yi, &di)| yi / di).collect();
        for i in (0..n).rev() {
            for k in i + 1..n {
                x[i] = x[i] - self.l(k, i) * x[k];
            }
        }
        Ok(x)
    }
}

impl<'g> SymmetricMatrix<'g> {
    /// The `L D L'` factorisation, written out for this fixed size (about `n^3 / 6`
    /// multiplications): column by column, `u[i][j] = a[i][j] - sum_{k<j} l[i][k] u[j][k]`,
    /// `d[j] = u[j][j]`, `l[i][j] = u[i][j] / d[j]`, where `u[i][k] = l[i][k] d[k]` is kept so
    /// no product is formed twice.
    pub fn ldl(&self) -> Ldl<'g> {
        let n = self.dim();
        let a = |i: usize, j: usize| self.lower()[Self::packed_index(i, j)];
        let strict = |i: usize, j: usize| i * (i - 1) / 2 + j;
        let Some(&filler) = self.lower().first() else {
            return Ldl {
                l: Vec::new(),
                d: Vec::new(),
            };
        };
        // u[i][k] and l[i][k] for k < i, packed alike; every slot is written before it is read
        let mut u = vec![filler; n * (n - 1) / 2];
        let mut l = u.clone();
        let mut d: Vec<Expr<'g>> = Vec::with_capacity(n);
        for j in 0..n {
            let mut dj = a(j, j);
            for k in 0..j {
                dj -= l[strict(j, k)] * u[strict(j, k)];
            }
            d.push(dj);
            for i in j + 1..n {
                let mut uij = a(i, j);
                for k in 0..j {
                    uij -= l[strict(i, k)] * u[strict(j, k)];
                }
                u[strict(i, j)] = uij;
                l[strict(i, j)] = uij / dj;
            }
        }
        Ldl { l, d }
    }

    /// The solution `x` of `self x = rhs` for a symmetric positive-definite `self`, by
    /// [`SymmetricMatrix::ldl`] and [`Ldl::solve`] (factor once and call [`Ldl::solve`] for
    /// several right-hand sides).
    ///
    /// ```
    /// use costate_codegen::{Graph, SymmetricMatrix};
    /// let g = Graph::new();
    /// let q = g.symbol("q");
    /// // a 2-link arm's mass matrix
    /// let c = q.cos();
    /// let m = SymmetricMatrix::from_fn(2, |i, j| match (i, j) {
    ///     (0, 0) => 3.0 + 2.0 * c,
    ///     (1, 0) => 1.0 + c,
    ///     _ => g.constant(1.0),
    /// });
    /// let b = [g.constant(1.0), g.constant(2.0)];
    /// let x = m.solve(&b).unwrap();
    /// let mx = m.mul_vec(&x).unwrap();
    /// let v = g.eval(&mx, &[(q, 0.7)]).unwrap();
    /// assert!((v[0] - 1.0).abs() < 1e-14 && (v[1] - 2.0).abs() < 1e-14);
    /// ```
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `rhs.len() == self.dim()`.
    pub fn solve(&self, rhs: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        if rhs.len() != self.dim() {
            return Err(Error::LengthMismatch {
                context: "SymmetricMatrix::solve right-hand side",
                expected: self.dim(),
                found: rhs.len(),
            });
        }
        self.ldl().solve(rhs)
    }
}
