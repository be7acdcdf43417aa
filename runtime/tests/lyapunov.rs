//! `costate::lqr::lyapunov` against SciPy 1.17 (`solve_continuous_lyapunov`,
//! `solve_discrete_lyapunov`, `solve_sylvester`) on the seeded systems of
//! `common/seeded.rs` (solutions in `fixtures/lyapunov_*.npy`, written by
//! `scripts/compare_lyapunov.py --write-fixtures`), against Kronecker-form solves by nalgebra's
//! LU on small cases, and the typed errors.

mod common;

use common::seeded::Seeded;
use costate::lqr::lyapunov::{
    LyapunovSolution, Method, lyapunov, lyapunov_with, stein, stein_with, sylvester, sylvester_with,
};
use costate::lqr::{Equation, LqrError, Operand};
use nalgebra::{DMatrix, SMatrix, dmatrix};

/// A 2-D float64 C-order `.npy` file (format version 1.0 / 2.0).
fn npy(name: &str) -> DMatrix<f64> {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(&bytes[..6], b"\x93NUMPY", "{path}: not an .npy file");
    let (hlen, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        _ => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
    };
    let header = std::str::from_utf8(&bytes[start..start + hlen]).expect("header");
    assert!(header.contains("'descr': '<f8'"), "{path}: {header}");
    assert!(
        header.contains("'fortran_order': False"),
        "{path}: {header}"
    );
    let shape = &header[header.find("'shape': (").expect("shape") + 10..];
    let dims: Vec<usize> = shape[..shape.find(')').expect("shape")]
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let (r, c) = (dims[0], dims[1]);
    let data: Vec<f64> = bytes[start + hlen..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    assert_eq!(data.len(), r * c, "{path}");
    DMatrix::from_row_slice(r, c, &data)
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// A solver of `A, Q` with a method: [`lyapunov_with`] or [`stein_with`].
type Solver = fn(&DMatrix<f64>, &DMatrix<f64>, Method) -> Result<LyapunovSolution, LqrError>;

/// Every method against SciPy's solution for `eq` at n = 4, 16, 64.
fn matches_scipy(eq: &str, a_of: fn(&Seeded) -> DMatrix<f64>, solve: Solver) {
    for n in [4, 16, 64] {
        let s = Seeded::new(n);
        let reference = npy(&format!("lyapunov_{eq}_n{n}.npy"));
        for method in [Method::Auto, Method::Schur, Method::Smith] {
            let sol = solve(&a_of(&s), &s.q, method).expect("solves");
            let e = rel(&sol.x, &reference);
            assert!(e < 1e-10, "{eq}, n = {n}, {method:?}: relative error {e:e}");
            assert!(
                sol.residual < 1e-13,
                "{eq}, n = {n}: residual {:e}",
                sol.residual
            );
            assert_eq!(sol.x, sol.x.transpose(), "symmetric Q gives a symmetric X");
            let expected = if method == Method::Schur {
                Method::Schur
            } else {
                Method::Smith
            };
            assert_eq!(sol.method, expected, "stable A: Auto takes Smith");
        }
    }
}

#[test]
fn continuous_matches_scipy() {
    matches_scipy("continuous", Seeded::a_continuous, |a, q, m| {
        lyapunov_with(a, q, m)
    });
}

#[test]
fn discrete_matches_scipy() {
    matches_scipy("discrete", Seeded::a_discrete, |a, q, m| {
        stein_with(a, q, m)
    });
}

#[test]
fn sylvester_matches_scipy() {
    for n in [4, 16, 64] {
        let (a, b, c) = Seeded::new(n).sylvester();
        let reference = npy(&format!("lyapunov_sylvester_n{n}.npy"));
        let sol = sylvester(&a, &b, &c).expect("solves");
        let e = rel(&sol.x, &reference);
        assert!(e < 1e-10, "n = {n}: relative error {e:e}");
        assert!(sol.residual < 1e-13, "n = {n}: residual {:e}", sol.residual);
    }
}

/// Both methods against SciPy; `Auto` takes Smith for the seeded systems (spectra of `A` and
/// `B` in the right half plane), and for `-A, -B` (left half plane), and falls back to
/// Bartels–Stewart for mixed spectra, where Smith alone reports `NoConvergence`.
#[test]
fn sylvester_methods_agree_and_auto_picks_by_spectra() {
    for n in [4, 16, 64] {
        let (a, b, c) = Seeded::new(n).sylvester();
        let reference = npy(&format!("lyapunov_sylvester_n{n}.npy"));
        for method in [Method::Auto, Method::Schur, Method::Smith] {
            let sol = sylvester_with(&a, &b, &c, method).expect("solves");
            let e = rel(&sol.x, &reference);
            assert!(e < 1e-10, "n = {n}, {method:?}: relative error {e:e}");
            let expected = if method == Method::Schur {
                Method::Schur
            } else {
                Method::Smith
            };
            assert_eq!(sol.method, expected);
        }
        let sol = sylvester(&(-&a), &(-&b), &c).expect("solves");
        assert_eq!(sol.method, Method::Smith);
        assert!(rel(&sol.x, &(-&reference)) < 1e-10);
    }
    // A: a complex pair with real part about 1 and an eigenvalue near -2 (mixed spectra)
    let a = dmatrix![1.0, 2.0, 0.5; -3.0, 1.0, 0.2; 0.1, 0.4, -2.0];
    let b = dmatrix![0.5, -1.5; 2.0, 0.3];
    let c = dmatrix![1.0, 2.0; -1.0, 0.5; 3.0, -2.0];
    let e = sylvester_with(&a, &b, &c, Method::Smith).unwrap_err();
    assert!(matches!(e, LqrError::NoConvergence { .. }), "{e}");
    let sol = sylvester(&a, &b, &c).expect("solves");
    assert_eq!(sol.method, Method::Schur);
    assert!(rel(&sol.x, &kron_sylvester(&a, &b, &c)) < 1e-13);
}

/// `vec(AX + XB) = (I ⊗ A + B' ⊗ I) vec(X)`, solved by nalgebra's LU.
fn kron_sylvester(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, n) = (a.nrows(), b.nrows());
    let k = DMatrix::from_fn(m * n, m * n, |row, col| {
        let (i, j, p, q) = (row % m, row / m, col % m, col / m);
        (if j == q { a[(i, p)] } else { 0.0 }) + if i == p { b[(q, j)] } else { 0.0 }
    });
    let x = k
        .lu()
        .solve(&DMatrix::from_column_slice(m * n, 1, c.as_slice()))
        .expect("nonsingular");
    DMatrix::from_column_slice(m, n, x.as_slice())
}

#[test]
fn rectangular_sylvester_and_complex_blocks_match_kronecker() {
    // A 3x3 with a complex pair (2x2 Schur block), B 2x2 with a complex pair, C 3x2.
    let a = dmatrix![1.0, 2.0, 0.5; -3.0, 1.0, 0.2; 0.1, 0.4, -2.0];
    let b = dmatrix![0.5, -1.5; 2.0, 0.3];
    let c = dmatrix![1.0, 2.0; -1.0, 0.5; 3.0, -2.0];
    let sol = sylvester(&a, &b, &c).expect("solves");
    assert_eq!(sol.x.shape(), (3, 2));
    assert!(rel(&sol.x, &kron_sylvester(&a, &b, &c)) < 1e-13);
}

#[test]
fn nonsymmetric_q_and_unstable_a_use_schur() {
    // eigenvalues 1.5 and 2 (unstable, but λi + λj != 0 and λi λj != 1): Smith cannot,
    // Schur can
    let a = dmatrix![1.5, 3.0; 0.0, 2.0];
    let q = dmatrix![1.0, 2.0; -1.0, 4.0];
    let sol = lyapunov(&a, &q).expect("solves");
    assert_eq!(sol.method, Method::Schur);
    // A'X + XA = -Q
    let reference = kron_sylvester(&a.transpose(), &a, &(-&q));
    assert!(rel(&sol.x, &reference) < 1e-14, "{}", sol.x);
    assert!(matches!(
        lyapunov_with(&a, &q, Method::Smith),
        Err(LqrError::NoConvergence { .. })
    ));
    // Stein with the same unstable A
    let sol = stein(&a, &q).expect("solves");
    assert_eq!(sol.method, Method::Schur);
    assert!(sol.residual < 1e-15);
}

#[test]
fn fixed_size_and_views_are_accepted() {
    let a = SMatrix::<f64, 2, 2>::new(-1.0, 0.5, 0.0, -2.0);
    let q = SMatrix::<f64, 2, 2>::identity();
    let x = lyapunov(&a, &q).expect("solves").x;
    let r = a.transpose() * &x + &x * a + q;
    assert!(r.norm() < 1e-15);
    let big = DMatrix::<f64>::from_fn(
        4,
        4,
        |i, j| if i == j { -1.0 } else { 0.1 * (i + j) as f64 },
    );
    let view = big.view((1, 1), (2, 2));
    assert!(stein(&(view * 0.3), &q).expect("solves").residual < 1e-15);
}

#[test]
fn singular_equations_name_the_eigenvalues() {
    // λ = 1, μ = -1: λ + μ = 0
    let a = dmatrix![1.0, 0.3; 0.0, -1.0];
    let q = DMatrix::<f64>::identity(2, 2);
    match lyapunov(&a, &q) {
        Err(LqrError::SingularEquation { lambda, mu, .. }) => {
            assert!((lambda.0 + mu.0).abs() < 1e-12, "{lambda:?} {mu:?}");
        }
        other => panic!("{other:?}"),
    }
    // ±i: λ + conj(λ) = 0
    let rot = dmatrix![0.0, 1.0; -1.0, 0.0];
    let e = lyapunov(&rot, &q).unwrap_err();
    assert!(matches!(e, LqrError::SingularEquation { .. }), "{e}");
    // Stein: the rotation has |λ| = 1, λ conj(λ) = 1; an eigenvalue 1 has λ² = 1
    let e = stein(&rot, &q).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::SingularEquation {
                equation: Equation::Stein,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("A'XA - X + Q = 0 is singular"),
        "{e}"
    );
    let e = stein(&dmatrix![1.0, 5.0; 0.0, 0.5], &q).unwrap_err();
    assert!(matches!(e, LqrError::SingularEquation { .. }), "{e}");
    // Sylvester: λ(A) = 2, μ(B) = -2
    let e = sylvester(&dmatrix![2.0], &dmatrix![-2.0], &dmatrix![1.0]).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::SingularEquation {
                equation: Equation::Sylvester,
                lambda: (2.0, _),
                mu: (-2.0, _),
            }
        ),
        "{e}"
    );
    assert!(e.to_string().starts_with("AX + XB = C is singular"), "{e}");
}

#[test]
fn bad_input_is_a_typed_error() {
    let a = DMatrix::<f64>::identity(3, 3) * -1.0;
    let e = lyapunov(&a, &DMatrix::<f64>::identity(2, 2)).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::DimensionMismatch {
                what: Operand::Q,
                expected_rows: 3,
                got_rows: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = stein(&DMatrix::<f64>::zeros(2, 3), &DMatrix::<f64>::zeros(2, 2)).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::DimensionMismatch {
                what: Operand::A,
                ..
            }
        ),
        "{e}"
    );
    let mut q = DMatrix::<f64>::identity(3, 3);
    q[(2, 1)] = f64::NAN;
    let e = lyapunov(&a, &q).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::NonFinite {
                what: Operand::Q,
                row: 2,
                col: 1
            }
        ),
        "{e}"
    );
    let e = sylvester(&a, &a, &DMatrix::<f64>::zeros(3, 2)).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::DimensionMismatch {
                what: Operand::C,
                ..
            }
        ),
        "{e}"
    );
    let mut b = a.clone();
    b[(0, 0)] = f64::INFINITY;
    let e = sylvester(&a, &b, &a).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::NonFinite {
                what: Operand::B,
                row: 0,
                col: 0
            }
        ),
        "{e}"
    );
    // empty is fine
    let z = DMatrix::<f64>::zeros(0, 0);
    assert_eq!(lyapunov(&z, &z).expect("empty").x.shape(), (0, 0));
}
