//! Linear algebra on expressions against nalgebra: products, transposes, sums, and the
//! `L D L'` solve of symmetric positive-definite systems, whose derivatives also equal central
//! differences.

mod common;

use costate_codegen::{Error, Expr, ExprMatrix, Graph, SymmetricMatrix};
use nalgebra::{DMatrix, DVector};

/// A deterministic pseudo-random value in (-1, 1).
fn value(k: usize) -> f64 {
    ((k as f64 * 0.618_033_988_75 + 0.1).fract() - 0.5) * 2.0
}

fn symbols_matrix<'g>(g: &'g Graph, name: &str, rows: usize, cols: usize) -> ExprMatrix<'g> {
    ExprMatrix::from_row_major(rows, cols, g.symbols(name, rows * cols)).unwrap()
}

fn bind<'g>(m: &ExprMatrix<'g>, offset: usize) -> Vec<(Expr<'g>, f64)> {
    m.entries()
        .iter()
        .enumerate()
        .map(|(k, &s)| (s, value(offset + k)))
        .collect()
}

fn to_nalgebra(m: &ExprMatrix<'_>, offset: usize) -> DMatrix<f64> {
    DMatrix::from_row_iterator(
        m.rows(),
        m.cols(),
        (0..m.rows() * m.cols()).map(|k| value(offset + k)),
    )
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn products_equal_nalgebra() {
    let g = Graph::new();
    let (a, b) = (symbols_matrix(&g, "a", 3, 4), symbols_matrix(&g, "b", 4, 2));
    let mut at = bind(&a, 0);
    at.extend(bind(&b, 100));
    let (na, nb) = (to_nalgebra(&a, 0), to_nalgebra(&b, 100));
    let ab = a.matmul(&b).unwrap();
    assert_eq!(ab.shape(), (3, 2));
    let v = g.eval(ab.entries(), &at).unwrap();
    let reference = &na * &nb;
    for i in 0..3 {
        for j in 0..2 {
            assert!(close(v[i * 2 + j], reference[(i, j)], 1e-15));
        }
    }
    // transpose, mat-vec, add, sub, scale
    let t = a.transpose();
    assert_eq!(t.get(3, 1), a.get(1, 3));
    let x = b.col(1);
    let ax = a.mul_vec(&x).unwrap();
    let nax = &na * nb.column(1);
    let v = g.eval(&ax, &at).unwrap();
    for i in 0..3 {
        assert!(close(v[i], nax[i], 1e-15));
    }
    let s = ab
        .add_matrix(&ab.scale(2.0))
        .unwrap()
        .sub_matrix(&ab)
        .unwrap();
    let v = g.eval(s.entries(), &at).unwrap();
    for i in 0..3 {
        for j in 0..2 {
            assert!(close(v[i * 2 + j], 2.0 * reference[(i, j)], 1e-15));
        }
    }
    // identity and zeros fold away structurally
    let i3 = ExprMatrix::identity(&g, 3);
    assert_eq!(i3.matmul(&a).unwrap(), a);
    let z = ExprMatrix::zeros(&g, 2, 3).matmul(&a).unwrap();
    assert_eq!(z.sparsity().nnz(), 0);
}

#[test]
fn sums_and_cumulative_sums() {
    let g = Graph::new();
    let t = g.symbols("t", 4);
    let c = g.cumsum(&t);
    assert_eq!(c[0], t[0]);
    assert_eq!(c[3], t[0] + t[1] + t[2] + t[3]);
    assert_eq!(g.sum(t.iter().copied()), c[3]);
    assert!(g.sum([]).is_zero());
    let d = g.dot(&t, &c).unwrap();
    let at: Vec<_> = t.iter().copied().zip([1.0, 2.0, 3.0, 4.0]).collect();
    assert_eq!(
        g.eval(&[d], &at).unwrap()[0],
        1.0 + 2.0 * 3.0 + 3.0 * 6.0 + 4.0 * 10.0
    );
    assert!(matches!(
        g.dot(&t, &c[..2]),
        Err(Error::LengthMismatch { .. })
    ));
}

/// An SPD matrix B B' + n I from pseudo-random B, as values.
fn spd_values(n: usize, offset: usize) -> DMatrix<f64> {
    let b = DMatrix::from_fn(n, n, |i, j| value(offset + i * n + j));
    &b * b.transpose() + DMatrix::identity(n, n) * n as f64
}

#[test]
fn ldl_solve_equals_nalgebra_cholesky() {
    for n in 1..=7 {
        let g = Graph::new();
        let m = SymmetricMatrix::from_packed_lower(n, g.symbols("m", n * (n + 1) / 2)).unwrap();
        let rhs = g.symbols("b", n);
        let x = m.solve(&rhs).unwrap();
        let values = spd_values(n, 7 * n);
        let b = DVector::from_fn(n, |i, _| value(300 + i));
        let mut at: Vec<(Expr<'_>, f64)> = Vec::new();
        for i in 0..n {
            for j in 0..=i {
                at.push((m.get(i, j).unwrap(), values[(i, j)]));
            }
            at.push((rhs[i], b[i]));
        }
        let v = g.eval(&x, &at).unwrap();
        let reference = values.clone().cholesky().unwrap().solve(&b);
        for i in 0..n {
            assert!(
                close(v[i], reference[i], 1e-13),
                "n = {n}: {} vs {}",
                v[i],
                reference[i]
            );
        }
        // the factors reconstruct the matrix
        let ldl = m.ldl();
        for i in 0..n {
            for j in 0..=i {
                let terms: Vec<_> = (0..=j)
                    .map(|k| {
                        ldl.l_entry(i, k).unwrap() * ldl.pivots()[k] * ldl.l_entry(j, k).unwrap()
                    })
                    .collect();
                let e = g.eval(&[g.sum(terms)], &at).unwrap()[0];
                assert!(close(e, values[(i, j)], 1e-13));
            }
        }
    }
}

/// The derivatives of a solve with a matrix depending on a parameter, `x(q) = M(q)^-1 b`, equal
/// central differences.
#[test]
fn derivatives_through_the_solve_equal_differences() {
    let g = Graph::new();
    let q = g.symbols("q", 2);
    let n = 3;
    let m = SymmetricMatrix::from_fn(n, |i, j| {
        let diag = if i == j { 4.0 } else { 0.0 };
        diag + (q[0] * (i + 1) as f64).cos() * (q[1] * (j + 1) as f64).sin() * 0.5
            + 0.1 * (i + j) as f64
    });
    let b: Vec<_> = (0..n).map(|i| q[0] * (i as f64) + 1.0).collect();
    let x = m.solve(&b).unwrap();
    common::assert_jacobian_equals_differences(&g, &x, &q, &[0.3, -0.7], 1e-7);
}

#[test]
fn blocks_and_misuse() {
    let g = Graph::new();
    let s = SymmetricMatrix::from_packed_lower(3, g.symbols("s", 6)).unwrap();
    let full = s.to_matrix();
    assert_eq!(full.get(0, 2), full.get(2, 0));
    let p = s.principal(1..3).unwrap();
    assert_eq!(p.get(0, 1), s.get(1, 2));
    let b = s.block(2..3, 0..2).unwrap();
    assert_eq!(b.row(0), &[s.get(2, 0).unwrap(), s.get(2, 1).unwrap()]);
    assert!(s.principal(2..4).is_none());
    assert!(full.block(0..4, 0..1).is_none());
    assert_eq!(SymmetricMatrix::from_lower_of(&full).unwrap(), s);
    assert!(matches!(
        SymmetricMatrix::from_packed_lower(3, g.symbols("s", 5)),
        Err(Error::LengthMismatch {
            expected: 6,
            found: 5,
            ..
        })
    ));
    assert!(matches!(
        full.matmul(&full.block(0..2, 0..3).unwrap()),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        full.mul_vec(&g.symbols("v", 2)),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        s.solve(&g.symbols("v", 2)),
        Err(Error::LengthMismatch { .. })
    ));
    let x = g.symbols("x", 3);
    assert!(matches!(
        ExprMatrix::from_rows(&[&x, &x[..2]]),
        Err(Error::LengthMismatch {
            expected: 3,
            found: 2,
            ..
        })
    ));
}
