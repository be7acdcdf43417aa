//! The dense solvers read nalgebra and faer matrices alike (`lqr::MatrixInput`): the same
//! numbers in either vocabulary give bit-identical results, and `ToNalgebra` brings them back;
//! `lqr::fixed` returns the same numbers as fixed-size matrices, and both gain types apply
//! their own sign with `control`.

use costate::adp::lq::hewer;
use costate::faer::Mat;
use costate::faer::{Col, ColRef};
use costate::lqr::{LqrError, Operand, ToNalgebra, care, dare, dlqr, expm, fixed, lqr, stein, zoh};
use nalgebra::{DMatrix, SMatrix, SVector, matrix, vector};

type M3 = SMatrix<f64, 3, 3>;

fn system() -> (M3, SMatrix<f64, 3, 1>, M3, SMatrix<f64, 1, 1>) {
    let a = matrix![1.0, 0.1, 0.0; 0.0, 1.0, 0.1; 0.05, 0.0, 0.98];
    let b = matrix![0.0; 0.0; 0.1];
    (a, b, M3::identity(), matrix![0.5])
}

fn faer<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat<f64> {
    Mat::from_fn(R, C, |i, j| m[(i, j)])
}

#[test]
fn riccati_reads_nalgebra_as_faer() {
    let (a, b, q, r) = system();
    let (fa, fb, fq, fr) = (faer(&a), faer(&b), faer(&q), faer(&r));
    let by_faer = dare(fa.as_ref(), fb.as_ref(), fq.as_ref(), fr.as_ref()).unwrap();
    let by_nalgebra = dare(a, b, q, r).unwrap();
    // the same memory layout, so the same arithmetic: equal to the bit
    assert_eq!(by_faer.p, by_nalgebra.p);
    assert_eq!(by_faer.k, by_nalgebra.k);
    // owned faer matrices and dynamic nalgebra ones too
    let dynamic = DMatrix::from_fn(3, 3, |i, j| a[(i, j)]);
    assert_eq!(dare(&dynamic, &fb, q, fr.as_ref()).unwrap().p, by_faer.p);
    // the gain back as a fixed-size nalgebra matrix, checked shape
    let k: SMatrix<f64, 1, 3> = by_nalgebra.k.to_smatrix().unwrap();
    assert!(by_nalgebra.k.to_smatrix::<3, 1>().is_none());
    let closed = a + b * k;
    let rho = closed
        .complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max);
    assert!(rho < 1.0, "closed loop spectral radius {rho}");
    // dlqr is the same design with the field's sign
    let field: SMatrix<f64, 1, 3> = dlqr(a, b, q, r).unwrap().k_matlab.to_smatrix().unwrap();
    assert_eq!(field, -k);
    assert_eq!(by_nalgebra.p.to_nalgebra().nrows(), 3);
}

#[test]
fn continuous_and_exponential_read_nalgebra() {
    let (a, b, q, r) = system();
    let ac = a - M3::identity();
    let (fa, fb) = (faer(&ac), faer(&b));
    assert_eq!(
        care(ac, b, q, r).unwrap().p,
        care(
            fa.as_ref(),
            fb.as_ref(),
            faer(&q).as_ref(),
            faer(&r).as_ref()
        )
        .unwrap()
        .p
    );
    assert_eq!(expm(ac).unwrap(), expm(fa.as_ref()).unwrap());
    let (ad, bd) = zoh(ac, b, 0.1).unwrap();
    assert_eq!(
        (ad.clone(), bd.clone()),
        zoh(fa.as_ref(), fb.as_ref(), 0.1).unwrap()
    );
    // a faer result goes straight into the nalgebra-output Lyapunov solver
    let s = stein(&ad.to_nalgebra().scale(0.5), &q).unwrap();
    assert!(s.residual < 1e-13);
}

#[test]
fn adp_reads_nalgebra() {
    let (a, b, q, r) = system();
    let k0 = dare(a, b, q, r).unwrap().k;
    let by_nalgebra = hewer(a, b, q, r, &k0, &Default::default()).unwrap();
    let by_faer = hewer(
        faer(&a).as_ref(),
        faer(&b).as_ref(),
        faer(&q).as_ref(),
        faer(&r).as_ref(),
        k0.as_ref(),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(by_nalgebra.p, by_faer.p);
}

fn same<const R: usize, const C: usize>(fixed: &SMatrix<f64, R, C>, dense: &Mat<f64>) -> bool {
    dense.nrows() == R
        && dense.ncols() == C
        && (0..R).all(|i| (0..C).all(|j| fixed[(i, j)].to_bits() == dense[(i, j)].to_bits()))
}

/// A coupled system with two inputs, stable for the CARE (A - I's eigenvalues near 0) and
/// unstable for the DARE (1.05).
fn two_inputs() -> (M3, SMatrix<f64, 3, 2>, M3, SMatrix<f64, 2, 2>) {
    let a = matrix![1.05, 0.1, 0.0; 0.0, 0.9, 0.2; 0.05, 0.0, 1.0];
    let b = matrix![0.0, 0.1; 0.1, 0.0; 0.05, 0.05];
    let q = M3::from_diagonal(&vector![1.0, 0.5, 2.0]);
    (a, b, q, matrix![0.1, 0.02; 0.02, 0.2])
}

#[test]
fn fixed_size_solvers_return_the_dense_solvers_numbers() {
    let (a, b, q, r) = system();
    let (dense, fixed) = (
        dare(a, b, q, r).unwrap(),
        fixed::dare(&a, &b, &q, &r).unwrap(),
    );
    assert!(same(&fixed.p, &dense.p) && same(&fixed.k, &dense.k));
    assert_eq!(fixed.residual.to_bits(), dense.residual.to_bits());
    assert_eq!(
        (fixed.iterations, fixed.newton_steps),
        (dense.iterations, dense.newton_steps)
    );
    let ac = a - M3::identity();
    let (dense, fixed) = (
        care(ac, b, q, r).unwrap(),
        fixed::care(&ac, &b, &q, &r).unwrap(),
    );
    assert!(same(&fixed.p, &dense.p) && same(&fixed.k, &dense.k));
    let (a, b, q, r) = two_inputs();
    let (dense, fixed) = (
        dlqr(a, b, q, r).unwrap(),
        fixed::dlqr(&a, &b, &q, &r).unwrap(),
    );
    assert!(same(&fixed.p, &dense.p) && same(&fixed.k_matlab, &dense.k_matlab));
    assert_eq!(fixed.residual.to_bits(), dense.residual.to_bits());
    let ac = a - M3::identity();
    let (dense, fixed) = (
        lqr(ac, b, q, r).unwrap(),
        fixed::lqr(&ac, &b, &q, &r).unwrap(),
    );
    assert!(same(&fixed.p, &dense.p) && same(&fixed.k_matlab, &dense.k_matlab));
    // MATLAB's matrix is costate's K negated, and the closed loop A - B k_matlab is stable
    assert_eq!(fixed.k_matlab, -fixed::care(&ac, &b, &q, &r).unwrap().k);
    let closed = ac - b * fixed.k_matlab;
    assert!(closed.complex_eigenvalues().iter().all(|l| l.re < 0.0));
    // an error stays the dense solver's: R not positive definite
    assert!(matches!(
        fixed::dare(&a, &b, &q, &-r),
        Err(LqrError::RNotPositiveDefinite)
    ));
}

#[test]
fn both_gain_types_apply_their_own_sign_with_control() {
    let (a, b, q, r) = two_inputs();
    let x: SVector<f64, 3> = vector![1.0, -2.0, 0.5];
    let xf = Col::from_fn(3, |i| x[i]);
    let solution = fixed::dare(&a, &b, &q, &r).unwrap();
    let design = fixed::dlqr(&a, &b, &q, &r).unwrap();
    // u = K x for the Riccati solution, u = -K x for the design: the same control
    let u = solution.control(&x);
    assert_eq!(u, solution.k * x);
    assert_eq!(design.control(&x), u);
    assert_eq!(design.control(&x), -(design.k_matlab * x));
    // the faer types give it too, to the bit
    let dense_u = dare(a, b, q, r).unwrap().control(xf.as_ref()).unwrap();
    let design_u = dlqr(a, b, q, r).unwrap().control(xf.as_ref()).unwrap();
    for i in 0..2 {
        assert_eq!(dense_u[i].to_bits(), u[i].to_bits());
        assert_eq!(design_u[i].to_bits(), u[i].to_bits());
    }
    // a state of the wrong length is a typed error, not a panic
    let short = [1.0, 2.0];
    assert!(matches!(
        dlqr(a, b, q, r)
            .unwrap()
            .control(ColRef::from_slice(&short)),
        Err(LqrError::DimensionMismatch {
            what: Operand::State,
            expected_rows: 3,
            got_rows: 2,
            ..
        })
    ));
}
