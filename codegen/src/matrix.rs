//! Matrices of expressions, as returned by differentiation, with their structural sparsity.

use crate::expr::Expr;

/// A dense, row-major matrix of expressions (a Jacobian).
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
