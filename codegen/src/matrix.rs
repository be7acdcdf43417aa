//! Matrices of expressions, as returned by differentiation and as built by model code, with
//! their structural sparsity and the products of linear algebra. Every product is written out
//! entry by entry (straight-line code once emitted); structural zeros fold away as the
//! entries are built, so a product with a sparse matrix costs only its non-zeros.

use std::ops::Range;

use crate::error::{Error, Result};
use crate::expr::{Expr, Graph, IntoExpr};

/// A dense, row-major matrix of expressions (a Jacobian, a rotation, a mass matrix).
///
/// ```
/// use costate_codegen::{ExprMatrix, Graph};
/// let g = Graph::new();
/// let th = g.symbol("th");
/// let (c, s) = (th.cos(), th.sin());
/// let rot = ExprMatrix::from_rows(&[&[c, -s], &[s, c]]).unwrap();
/// let p = rot.mul_vec(&[g.constant(1.0), g.constant(0.0)]).unwrap();
/// assert_eq!(p, vec![c, s]);
/// let should_be_identity = rot.transpose().matmul(&rot).unwrap();
/// let v = g.eval(should_be_identity.entries(), &[(th, 0.4)]).unwrap();
/// assert!((v[0] - 1.0).abs() < 1e-15 && v[1].abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ExprMatrix<'g> {
    rows: usize,
    cols: usize,
    data: Vec<Expr<'g>>,
}

impl<'g> ExprMatrix<'g> {
    /// A `rows x cols` matrix from its entries in row-major order.
    ///
    /// # Panics
    /// If `data.len() != rows * cols` (an internal invariant of the constructors here).
    pub(crate) fn new(rows: usize, cols: usize, data: Vec<Expr<'g>>) -> Self {
        assert_eq!(data.len(), rows * cols);
        ExprMatrix { rows, cols, data }
    }

    /// A `rows x cols` matrix from its entries in row-major order.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `data.len() == rows * cols`.
    pub fn from_row_major(rows: usize, cols: usize, data: Vec<Expr<'g>>) -> Result<Self> {
        if data.len() != rows * cols {
            return Err(Error::LengthMismatch {
                context: "ExprMatrix::from_row_major entries",
                expected: rows * cols,
                found: data.len(),
            });
        }
        Ok(ExprMatrix { rows, cols, data })
    }

    /// A matrix from its rows (no rows: the `0 x 0` matrix).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if the rows differ in length.
    pub fn from_rows(rows: &[&[Expr<'g>]]) -> Result<Self> {
        let cols = rows.first().map_or(0, |r| r.len());
        if let Some(r) = rows.iter().find(|r| r.len() != cols) {
            return Err(Error::LengthMismatch {
                context: "ExprMatrix::from_rows row",
                expected: cols,
                found: r.len(),
            });
        }
        Ok(ExprMatrix::new(rows.len(), cols, rows.concat()))
    }

    /// The `rows x cols` matrix with entry `(i, j)` equal to `f(i, j)`.
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> Expr<'g>) -> Self {
        let data = (0..rows * cols).map(|k| f(k / cols, k % cols)).collect();
        ExprMatrix { rows, cols, data }
    }

    /// The `rows x cols` matrix of structural zeros.
    pub fn zeros(graph: &'g Graph, rows: usize, cols: usize) -> Self {
        let zero = graph.constant(0.0);
        ExprMatrix::new(rows, cols, vec![zero; rows * cols])
    }

    /// The `n x n` identity.
    pub fn identity(graph: &'g Graph, n: usize) -> Self {
        let (zero, one) = (graph.constant(0.0), graph.constant(1.0));
        Self::from_fn(n, n, |i, j| if i == j { one } else { zero })
    }

    /// The `n x 1` matrix holding `v`.
    pub fn column_vector(v: &[Expr<'g>]) -> Self {
        ExprMatrix::new(v.len(), 1, v.to_vec())
    }

    /// `(rows, columns)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.rows, self.cols)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(i, j)`, or `None` outside the matrix.
    pub fn get(&self, i: usize, j: usize) -> Option<Expr<'g>> {
        (i < self.rows && j < self.cols).then(|| self.data[i * self.cols + j])
    }

    /// All entries, row-major.
    pub fn entries(&self) -> &[Expr<'g>] {
        &self.data
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[Expr<'g>] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Column `j`.
    pub fn col(&self, j: usize) -> Vec<Expr<'g>> {
        (0..self.rows)
            .map(|i| self.data[i * self.cols + j])
            .collect()
    }

    /// The rows `rows` and columns `cols` of the matrix, or `None` if a range reaches past it.
    pub fn block(&self, rows: Range<usize>, cols: Range<usize>) -> Option<Self> {
        if rows.end > self.rows || cols.end > self.cols {
            return None;
        }
        let data = rows
            .clone()
            .flat_map(|i| cols.clone().map(move |j| (i, j)))
            .map(|(i, j)| self.data[i * self.cols + j])
            .collect();
        Some(ExprMatrix::new(rows.len(), cols.len(), data))
    }

    /// The transpose.
    pub fn transpose(&self) -> Self {
        Self::from_fn(self.cols, self.rows, |i, j| self.data[j * self.cols + i])
    }

    /// The product `self * other`, each entry a sum over the inner index in increasing order.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] unless `self.cols() == other.rows()`, or if that inner
    /// dimension is 0 while the product is not empty (there is no graph to build its zeros
    /// in; use [`ExprMatrix::zeros`]).
    pub fn matmul(&self, other: &ExprMatrix<'g>) -> Result<Self> {
        if self.cols != other.rows {
            return Err(Error::DimensionMismatch {
                context: "ExprMatrix::matmul",
                left: self.shape(),
                right: other.shape(),
            });
        }
        let g = match self.data.first().or(other.data.first()) {
            Some(e) => e.graph(),
            None if self.rows * other.cols == 0 => {
                return Ok(ExprMatrix::new(self.rows, other.cols, Vec::new()));
            }
            // zeros of a non-empty shape, but no graph to build them in
            None => {
                return Err(Error::DimensionMismatch {
                    context: "ExprMatrix::matmul with an empty inner dimension",
                    left: self.shape(),
                    right: other.shape(),
                });
            }
        };
        Ok(Self::from_fn(self.rows, other.cols, |i, j| {
            dot(
                g,
                (0..self.cols)
                    .map(|k| (self.data[i * self.cols + k], other.data[k * other.cols + j])),
            )
        }))
    }

    /// The product `self * v` with a column vector.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] unless `v.len() == self.cols()`.
    pub fn mul_vec(&self, v: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        if self.cols != v.len() {
            return Err(Error::DimensionMismatch {
                context: "ExprMatrix::mul_vec",
                left: self.shape(),
                right: (v.len(), 1),
            });
        }
        Ok(self.matmul(&Self::column_vector(v))?.data)
    }

    /// The entrywise sum `self + other`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] unless both have the same shape.
    pub fn add_matrix(&self, other: &ExprMatrix<'g>) -> Result<Self> {
        self.entrywise("ExprMatrix::add_matrix", other, |a, b| a + b)
    }

    /// The entrywise difference `self - other`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] unless both have the same shape.
    pub fn sub_matrix(&self, other: &ExprMatrix<'g>) -> Result<Self> {
        self.entrywise("ExprMatrix::sub_matrix", other, |a, b| a - b)
    }

    fn entrywise(
        &self,
        context: &'static str,
        other: &ExprMatrix<'g>,
        f: impl Fn(Expr<'g>, Expr<'g>) -> Expr<'g>,
    ) -> Result<Self> {
        if self.shape() != other.shape() {
            return Err(Error::DimensionMismatch {
                context,
                left: self.shape(),
                right: other.shape(),
            });
        }
        let data = self
            .data
            .iter()
            .zip(&other.data)
            .map(|(&a, &b)| f(a, b))
            .collect();
        Ok(ExprMatrix::new(self.rows, self.cols, data))
    }

    /// Every entry multiplied by `k` (a constant or an expression).
    pub fn scale(&self, k: impl IntoExpr<'g> + Copy) -> Self {
        let data = self
            .data
            .iter()
            .map(|&e| e * k.into_expr(e.graph()))
            .collect();
        ExprMatrix::new(self.rows, self.cols, data)
    }

    /// The entries that are not structurally zero.
    pub fn sparsity(&self) -> Sparsity {
        let mut nonzeros = Vec::new();
        for i in 0..self.rows {
            for j in 0..self.cols {
                if !self.data[i * self.cols + j].is_zero() {
                    nonzeros.push((i, j));
                }
            }
        }
        Sparsity {
            rows: self.rows,
            cols: self.cols,
            nonzeros,
        }
    }
}

/// A symmetric `n x n` matrix of expressions stored as its lower triangle, packed row by row:
/// `(0,0), (1,0), (1,1), (2,0), ...`.
#[derive(Debug, Clone, PartialEq)]
pub struct SymmetricMatrix<'g> {
    n: usize,
    lower: Vec<Expr<'g>>,
}

impl<'g> SymmetricMatrix<'g> {
    /// From the packed lower triangle.
    ///
    /// # Panics
    /// If `lower.len() != n (n + 1) / 2` (an internal invariant of the constructors here).
    pub(crate) fn from_lower(n: usize, lower: Vec<Expr<'g>>) -> Self {
        assert_eq!(lower.len(), n * (n + 1) / 2);
        SymmetricMatrix { n, lower }
    }

    /// From the lower triangle packed row by row, `(0,0), (1,0), (1,1), (2,0), ...`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `lower.len() == n (n + 1) / 2`.
    pub fn from_packed_lower(n: usize, lower: Vec<Expr<'g>>) -> Result<Self> {
        if lower.len() != n * (n + 1) / 2 {
            return Err(Error::LengthMismatch {
                context: "SymmetricMatrix::from_packed_lower entries",
                expected: n * (n + 1) / 2,
                found: lower.len(),
            });
        }
        Ok(SymmetricMatrix { n, lower })
    }

    /// The symmetric `n x n` matrix with entry `(i, j)`, `j <= i`, equal to `f(i, j)` (`f` is
    /// called for the lower triangle only).
    pub fn from_fn(n: usize, mut f: impl FnMut(usize, usize) -> Expr<'g>) -> Self {
        let lower = (0..n)
            .flat_map(|i| (0..=i).map(move |j| (i, j)))
            .map(|(i, j)| f(i, j))
            .collect();
        SymmetricMatrix { n, lower }
    }

    /// The symmetric part of a square matrix's lower triangle: entry `(i, j)`, `j <= i`, of `m`
    /// (the upper triangle is not read).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] unless `m` is square.
    pub fn from_lower_of(m: &ExprMatrix<'g>) -> Result<Self> {
        if m.rows() != m.cols() {
            return Err(Error::DimensionMismatch {
                context: "SymmetricMatrix::from_lower_of",
                left: m.shape(),
                right: m.shape(),
            });
        }
        Ok(Self::from_fn(m.rows(), |i, j| m.data[i * m.cols + j]))
    }

    /// The full matrix, both triangles.
    pub fn to_matrix(&self) -> ExprMatrix<'g> {
        ExprMatrix::from_fn(self.n, self.n, |i, j| self.lower[Self::packed_index(i, j)])
    }

    /// The principal submatrix of the rows and columns `range`, or `None` past the matrix
    /// (the `(x, x)` or `(u, u)` block of a Hessian over `(x, u)`).
    pub fn principal(&self, range: Range<usize>) -> Option<Self> {
        if range.end > self.n {
            return None;
        }
        let o = range.start;
        Some(Self::from_fn(range.len(), |i, j| {
            self.lower[Self::packed_index(o + i, o + j)]
        }))
    }

    /// The rows `rows` and columns `cols`, from either triangle, as a general matrix (the
    /// `(u, x)` block of a Hessian over `(x, u)`), or `None` past the matrix.
    pub fn block(&self, rows: Range<usize>, cols: Range<usize>) -> Option<ExprMatrix<'g>> {
        if rows.end > self.n || cols.end > self.n {
            return None;
        }
        let (r, c) = (rows.start, cols.start);
        Some(ExprMatrix::from_fn(rows.len(), cols.len(), |i, j| {
            self.lower[Self::packed_index(r + i, c + j)]
        }))
    }

    /// The product `self * v`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] unless `v.len() == self.dim()`.
    pub fn mul_vec(&self, v: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        if v.len() != self.n {
            return Err(Error::DimensionMismatch {
                context: "SymmetricMatrix::mul_vec",
                left: (self.n, self.n),
                right: (v.len(), 1),
            });
        }
        let Some(&any) = v.first() else {
            return Ok(Vec::new());
        };
        let g = any.graph();
        Ok((0..self.n)
            .map(|i| {
                dot(
                    g,
                    (0..self.n).map(|k| (self.lower[Self::packed_index(i, k)], v[k])),
                )
            })
            .collect())
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Position of `(i, j)`, `j <= i`, in the packed lower triangle.
    pub fn packed_index(i: usize, j: usize) -> usize {
        let (i, j) = if j > i { (j, i) } else { (i, j) };
        i * (i + 1) / 2 + j
    }

    /// Entry `(i, j)` (either triangle), or `None` outside the matrix.
    pub fn get(&self, i: usize, j: usize) -> Option<Expr<'g>> {
        (i < self.n && j < self.n).then(|| self.lower[Self::packed_index(i, j)])
    }

    /// The packed lower triangle.
    pub fn lower(&self) -> &[Expr<'g>] {
        &self.lower
    }

    /// The structurally non-zero entries of the lower triangle.
    pub fn sparsity(&self) -> Sparsity {
        let mut nonzeros = Vec::new();
        for i in 0..self.n {
            for j in 0..=i {
                if !self.lower[Self::packed_index(i, j)].is_zero() {
                    nonzeros.push((i, j));
                }
            }
        }
        Sparsity {
            rows: self.n,
            cols: self.n,
            nonzeros,
        }
    }
}

/// A structural sparsity pattern: the `(row, column)` positions that may be non-zero, in
/// row-major order. Every other entry is zero for all inputs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sparsity {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Positions of the structural non-zeros.
    pub nonzeros: Vec<(usize, usize)>,
}

impl Sparsity {
    /// Number of structural non-zeros.
    pub fn nnz(&self) -> usize {
        self.nonzeros.len()
    }

    /// Whether `(i, j)` may be non-zero.
    pub fn contains(&self, i: usize, j: usize) -> bool {
        self.nonzeros.binary_search(&(i, j)).is_ok()
    }
}

/// `sum_k a_k b_k`, accumulated in order (no terms: zero).
pub(crate) fn dot<'g>(
    g: &'g Graph,
    terms: impl IntoIterator<Item = (Expr<'g>, Expr<'g>)>,
) -> Expr<'g> {
    g.sum(terms.into_iter().map(|(a, b)| a * b))
}
