//! DARE / CARE against SciPy's solutions (fixtures from scripts/gen_riccati_fixtures.py) and the
//! typed errors.

mod common;

use common::{fixture, mat, rel_err};
use costate::lqr::riccati::{RiccatiOptions, RiccatiSolver, care, dare, dlqr, lqr};
use costate::lqr::{LqrError, Operand};
use faer::{Mat, mat};

fn check_against_scipy(n: usize) {
    let d = fixture(&format!("riccati_n{n}.json"));
    let (a, b, q, r) = (mat(&d["A"]), mat(&d["B"]), mat(&d["Q"]), mat(&d["R"]));
    let (pd, pc) = (mat(&d["P_dare"]), mat(&d["P_care"]));
    let mut solver = RiccatiSolver::new(n, b.ncols());
    let opts = RiccatiOptions::default();
    let sd = solver
        .dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts)
        .expect("dare");
    let sc = solver
        .care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts)
        .expect("care");
    let (ed, ec) = (rel_err(&sd.p, &pd), rel_err(&sc.p, &pc));
    println!(
        "n = {n}: DARE rel err {ed:.2e} residual {:.2e} ({} steps, {} newton); CARE rel err {ec:.2e} residual {:.2e} ({} steps, {} newton)",
        sd.residual, sd.iterations, sd.newton_steps, sc.residual, sc.iterations, sc.newton_steps
    );
    assert!(ed < 1e-9, "DARE n = {n}: relative error {ed:e} vs SciPy");
    assert!(ec < 1e-9, "CARE n = {n}: relative error {ec:e} vs SciPy");
    assert!(sd.residual < 1e-12 && sc.residual < 1e-12);
}

#[test]
fn scipy_n4() {
    check_against_scipy(4);
}

#[test]
fn scipy_n16() {
    check_against_scipy(16);
}

#[test]
fn scipy_n64() {
    check_against_scipy(64);
}

#[test]
fn scipy_n256() {
    check_against_scipy(256);
}

#[test]
fn power_plant_matches_scipy() {
    let d = fixture("power_plant.json");
    let (a, b, q, r) = (mat(&d["A"]), mat(&d["B"]), mat(&d["Q"]), mat(&d["R"]));
    let c = lqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    assert!(
        rel_err(&c.p, &mat(&d["P_care"])) < 1e-12,
        "{:e}",
        rel_err(&c.p, &mat(&d["P_care"]))
    );
    // SciPy's reference writes u = K x; lqr follows MATLAB: u = -K x
    assert!(rel_err(&(-&c.k_matlab), &mat(&d["K_care"])) < 1e-12);
    let (ad, bd, qd, rd) = (mat(&d["Ad"]), mat(&d["Bd"]), mat(&d["Qd"]), mat(&d["Rd"]));
    let s = dlqr(ad.as_ref(), bd.as_ref(), qd.as_ref(), rd.as_ref()).unwrap();
    assert!(
        rel_err(&s.p, &mat(&d["P_dare"])) < 1e-10,
        "{:e}",
        rel_err(&s.p, &mat(&d["P_dare"]))
    );
    assert!(rel_err(&(-&s.k_matlab), &mat(&d["K_dare"])) < 1e-10);
}

#[test]
fn scalar_closed_forms() {
    // DARE x+ = a x + b u: P = q + a²P - a²b²P²/(r + b²P); CARE 2aP - b²P²/r + q = 0.
    for &(a, b, q, r) in &[
        (1.0, 1.0, 1.0, 1.0),
        (2.0, 0.5, 3.0, 0.1),
        (-0.3, 2.0, 0.01, 5.0),
        (0.9, 1e-3, 1.0, 1.0),
    ] {
        let s = dare(
            mat![[a]].as_ref(),
            mat![[b]].as_ref(),
            mat![[q]].as_ref(),
            mat![[r]].as_ref(),
        )
        .unwrap();
        // b²P² + (r - a²r - b²q)P - qr = 0, positive root
        let (qa, qb, qc) = (b * b, r - a * a * r - b * b * q, -q * r);
        let p = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        assert!(
            (s.p[(0, 0)] - p).abs() <= 1e-10 * p,
            "dare {a} {b} {q} {r}: {} vs {p}",
            s.p[(0, 0)]
        );
        let s = care(
            mat![[a]].as_ref(),
            mat![[b]].as_ref(),
            mat![[q]].as_ref(),
            mat![[r]].as_ref(),
        )
        .unwrap();
        let p = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!(
            (s.p[(0, 0)] - p).abs() <= 1e-10 * p,
            "care {a} {b} {q} {r}: {} vs {p}",
            s.p[(0, 0)]
        );
    }
}

#[test]
fn unobservable_mode_outside_the_region_gives_the_semidefinite_solution() {
    // x+ = 2x + u, Q = 0, R = 1: (A, Q) is not detectable, but a stabilizing semidefinite
    // solution exists, P = 3 (SciPy: 3.0): P = 4P - 4P²/(1 + P), K = -2P/(1 + P) = -3/2.
    let s = dare(
        mat![[2.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[0.0]].as_ref(),
        mat![[1.0]].as_ref(),
    )
    .unwrap();
    assert!((s.p[(0, 0)] - 3.0).abs() < 1e-13, "{}", s.p[(0, 0)]);
    assert!((s.k[(0, 0)] + 1.5).abs() < 1e-13);
    // xdot = x + u, Q = 0, R = 1: 2P - P² = 0, the stabilizing root P = 2, K = -2
    let s = care(
        mat![[1.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[0.0]].as_ref(),
        mat![[1.0]].as_ref(),
    )
    .unwrap();
    assert!((s.p[(0, 0)] - 2.0).abs() < 1e-13, "{}", s.p[(0, 0)]);
    // two decoupled states: a weighted stable one and the unweighted unstable one (P_22 = 3)
    let s = dare(
        mat![[0.5, 0.0], [0.0, 2.0]].as_ref(),
        mat![[1.0, 0.0], [0.0, 1.0]].as_ref(),
        mat![[1.0, 0.0], [0.0, 0.0]].as_ref(),
        mat![[1.0, 0.0], [0.0, 1.0]].as_ref(),
    )
    .unwrap();
    assert!((s.p[(1, 1)] - 3.0).abs() < 1e-12 && s.p[(0, 1)].abs() < 1e-12);
    // a weak but non-zero Q makes it detectable, and P tends to that solution
    let s = dare(
        mat![[2.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[1e-6]].as_ref(),
        mat![[1.0]].as_ref(),
    )
    .unwrap();
    assert!((s.p[(0, 0)] - 3.0).abs() < 1e-5, "{}", s.p[(0, 0)]);
}

fn id(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

#[test]
fn typed_errors() {
    let (a, b, q, r) = (
        id(2),
        Mat::<f64>::from_fn(2, 1, |i, _| i as f64 + 1.0),
        id(2),
        id(1),
    );
    // dimension mismatch
    let e = dare(a.as_ref(), b.as_ref(), id(3).as_ref(), r.as_ref()).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::DimensionMismatch {
                what: Operand::Q,
                ..
            }
        ),
        "{e}"
    );
    // non-finite
    let mut an = a.clone();
    an[(1, 0)] = f64::NAN;
    let e = care(an.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()).unwrap_err();
    assert_eq!(
        e,
        LqrError::NonFinite {
            what: Operand::A,
            row: 1,
            col: 0
        }
    );
    // the typed operand and its message: a NaN in B
    let mut bn = b.clone();
    bn[(1, 0)] = f64::NAN;
    let e = dare(a.as_ref(), bn.as_ref(), q.as_ref(), r.as_ref()).unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::NonFinite {
                what: Operand::B,
                row: 1,
                col: 0
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "non-finite input: B has a NaN or infinite entry at (1, 0)"
    );
    // R not positive definite
    let e = dare(a.as_ref(), b.as_ref(), q.as_ref(), mat![[-1.0]].as_ref()).unwrap_err();
    assert_eq!(e, LqrError::RNotPositiveDefinite);
    let e = care(a.as_ref(), b.as_ref(), q.as_ref(), mat![[0.0]].as_ref()).unwrap_err();
    assert_eq!(e, LqrError::RNotPositiveDefinite);
    // not symmetric
    let e = dare(
        a.as_ref(),
        b.as_ref(),
        mat![[1.0, 0.5], [0.0, 1.0]].as_ref(),
        r.as_ref(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            LqrError::NotSymmetric {
                what: Operand::Q,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn not_stabilizable() {
    // discrete: the mode 1.5 of x2 is not reached by u
    let a = mat![[0.5, 0.0], [0.0, 1.5]];
    let b = mat![[1.0], [0.0]];
    let e = dare(a.as_ref(), b.as_ref(), id(2).as_ref(), id(1).as_ref()).unwrap_err();
    assert!(
        matches!(e, LqrError::NotStabilizable { re, .. } if (re - 1.5).abs() < 1e-9),
        "{e}"
    );
    // continuous: the mode +0.2 is not reached by u
    let a = mat![[-1.0, 0.0], [0.0, 0.2]];
    let e = care(a.as_ref(), b.as_ref(), id(2).as_ref(), id(1).as_ref()).unwrap_err();
    assert!(
        matches!(e, LqrError::NotStabilizable { re, .. } if (re - 0.2).abs() < 1e-9),
        "{e}"
    );
    // continuous, on the axis: an oscillator (±i) that u does not reach and Q weights (the
    // Hamiltonian's eigenvalues ±i are double; no stabilizing solution, whatever the residual
    // of the Schur route's candidate)
    let a = mat![[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
    let b = mat![[0.0], [0.0], [1.0]];
    let e = care(a.as_ref(), b.as_ref(), id(3).as_ref(), id(1).as_ref()).unwrap_err();
    assert!(
        matches!(e, LqrError::NotStabilizable { re, im } if re.abs() < 1e-9 && (im.abs() - 1.0).abs() < 1e-9),
        "{e}"
    );
}

#[test]
fn not_detectable() {
    // discrete: an integrator (eigenvalue 1) that Q does not see
    let e = dare(
        mat![[1.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[0.0]].as_ref(),
        mat![[1.0]].as_ref(),
    )
    .unwrap_err();
    assert!(
        matches!(e, LqrError::NotDetectable { re, .. } if (re - 1.0).abs() < 1e-9),
        "{e}"
    );
    // continuous: an oscillator (eigenvalues ±i) that Q does not see
    let a = mat![[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
    let b = mat![[0.0], [1.0], [1.0]];
    let q = mat![[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    let e = care(a.as_ref(), b.as_ref(), q.as_ref(), id(1).as_ref()).unwrap_err();
    assert!(
        matches!(e, LqrError::NotDetectable { re, im } if re.abs() < 1e-9 && (im.abs() - 1.0).abs() < 1e-9),
        "{e}"
    );
}

#[test]
fn zoh_matches_scipy_expm_on_the_power_plant() {
    use costate::lqr::expm::{expm, zoh};
    let d = fixture("power_plant.json");
    let (a, b) = (mat(&d["A"]), mat(&d["B"]));
    let (ad, bd) = zoh(a.as_ref(), b.as_ref(), d["T"].as_f64().unwrap()).unwrap();
    assert!(
        rel_err(&ad, &mat(&d["Ad"])) < 1e-14,
        "{:e}",
        rel_err(&ad, &mat(&d["Ad"]))
    );
    assert!(
        rel_err(&bd, &mat(&d["Bd"])) < 1e-13,
        "{:e}",
        rel_err(&bd, &mat(&d["Bd"]))
    );
    // a large norm (many squarings) against nalgebra's independent expm
    let big = Mat::from_fn(5, 5, |i, j| ((i * 5 + j) as f64 * 0.7).sin() * 3.0);
    let e = expm(big.as_ref()).unwrap();
    let en = nalgebra::DMatrix::from_fn(5, 5, |i, j| big[(i, j)]).exp();
    let en = Mat::from_fn(5, 5, |i, j| en[(i, j)]);
    assert!(rel_err(&e, &en) < 1e-12, "{:e}", rel_err(&e, &en));
    // and e^{A} e^{-A} = I
    let neg = Mat::from_fn(5, 5, |i, j| -big[(i, j)]);
    let prod = &e * &expm(neg.as_ref()).unwrap();
    assert!(rel_err(&prod, &Mat::identity(5, 5)) < 1e-10);
    assert!(matches!(
        zoh(a.as_ref(), b.as_ref(), f64::NAN),
        Err(LqrError::NonFinite { .. })
    ));
}

#[test]
fn power_plant_care_agrees_with_seed_ct_hdp_not_seed_care() {
    // seed 002's tables
    let ct_hdp = [
        [0.4753, 0.4771, 0.0602, 0.4770],
        [0.4771, 0.7838, 0.1238, 0.3852],
        [0.0602, 0.1238, 0.0513, 0.0302],
        [0.4770, 0.3852, 0.0302, 2.3462],
    ];
    let p_care = [
        [0.4750, 0.4766, 0.0601, 0.4751],
        [0.4766, 0.7831, 0.1237, 0.3829],
        [0.0601, 0.1237, 0.0513, 0.0298],
        [0.4751, 0.3829, 0.0298, 2.3370],
    ];
    let d = fixture("power_plant.json");
    let s = care(
        mat(&d["A"]).as_ref(),
        mat(&d["B"]).as_ref(),
        mat(&d["Q"]).as_ref(),
        mat(&d["R"]).as_ref(),
    )
    .unwrap();
    let mut max_care: f64 = 0.0;
    for i in 0..4 {
        for j in 0..4 {
            assert_eq!(
                (s.p[(i, j)] * 1e4).round() / 1e4,
                ct_hdp[i][j],
                "P({i},{j}) vs P_CT-HDP"
            );
            max_care = max_care.max((s.p[(i, j)] - p_care[i][j]).abs());
        }
    }
    assert!(max_care > 0.009 && max_care < 0.0095, "{max_care}");
}

#[test]
fn doubling_alone_matches_scipy_small() {
    // The early stop (|E_k|_F² <= tol bounds the next increment) must not lean on the Newton
    // step: without refinement, doubling alone agrees with SciPy at n = 4 and 16, in the step
    // counts measured when the stop was introduced (one fewer than with the confirming step).
    let no_refine = RiccatiOptions {
        refine_above: f64::INFINITY,
        ..RiccatiOptions::default()
    };
    for (n, max_dare, max_care) in [(4, 5, 5), (16, 6, 6)] {
        let d = fixture(&format!("riccati_n{n}.json"));
        let (a, b, q, r) = (mat(&d["A"]), mat(&d["B"]), mat(&d["Q"]), mat(&d["R"]));
        let mut solver = RiccatiSolver::new(n, b.ncols());
        let sd = solver
            .dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &no_refine)
            .expect("dare");
        let sc = solver
            .care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &no_refine)
            .expect("care");
        assert_eq!((sd.newton_steps, sc.newton_steps), (0, 0));
        let (ed, ec) = (
            rel_err(&sd.p, &mat(&d["P_dare"])),
            rel_err(&sc.p, &mat(&d["P_care"])),
        );
        assert!(
            ed < 1e-12 && sd.residual < 1e-13,
            "n = {n}: DARE {ed:e} {:e}",
            sd.residual
        );
        assert!(
            ec < 1e-11 && sc.residual < 1e-12,
            "n = {n}: CARE {ec:e} {:e}",
            sc.residual
        );
        assert!(
            sd.iterations <= max_dare && sc.iterations <= max_care,
            "n = {n}: {} / {} doubling steps",
            sd.iterations,
            sc.iterations
        );
    }
}

#[test]
fn solver_reuse_and_forced_newton_small() {
    // One solver for CARE, DARE, CARE with a forced Newton step each time: the CARE's Cayley
    // shift (reused by its Smith iteration) must not leak into the DARE, and the refined P
    // keeps agreeing with SciPy; the residual reported is the one of the returned P.
    let always = RiccatiOptions {
        refine_above: 0.0,
        ..RiccatiOptions::default()
    };
    for n in [4, 16] {
        let d = fixture(&format!("riccati_n{n}.json"));
        let (a, b, q, r) = (mat(&d["A"]), mat(&d["B"]), mat(&d["Q"]), mat(&d["R"]));
        let mut solver = RiccatiSolver::new(n, b.ncols());
        for _ in 0..2 {
            let sc = solver
                .care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &always)
                .expect("care");
            assert!(rel_err(&sc.p, &mat(&d["P_care"])) < 1e-11);
            let res = costate::lqr::riccati::care_residual(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                sc.p.as_ref(),
            )
            .unwrap();
            assert!(
                (res - sc.residual).abs() <= 1e-15,
                "{res:e} vs {:e}",
                sc.residual
            );
            let sd = solver
                .dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &always)
                .expect("dare");
            assert!(rel_err(&sd.p, &mat(&d["P_dare"])) < 1e-12);
            assert!(sd.residual < 1e-14);
        }
    }
}

#[test]
fn care_with_singular_a_falls_back_to_the_rms_shift() {
    // Double integrator, Q = I, R = 1: A is singular (the geometric-mean shift needs det A),
    // P = [[sqrt 3, 1], [1, sqrt 3]], K = -[1, sqrt 3].
    let a = mat![[0.0, 1.0], [0.0, 0.0]];
    let b = mat![[0.0], [1.0]];
    let s = care(a.as_ref(), b.as_ref(), id(2).as_ref(), id(1).as_ref()).unwrap();
    let r3 = 3f64.sqrt();
    let p = mat![[r3, 1.0], [1.0, r3]];
    assert!(rel_err(&s.p, &p) < 1e-13, "{:?}", s.p);
    assert!((s.k[(0, 0)] + 1.0).abs() < 1e-13 && (s.k[(0, 1)] + r3).abs() < 1e-13);
    assert!(s.residual < 1e-14);
}

#[test]
fn typed_errors_at_fixture_size() {
    // The error paths at n = 16 (the peer's system, perturbed): non-finite input, R not
    // positive definite, not stabilizable (an unstable mode decoupled from B).
    let d = fixture("riccati_n16.json");
    let (a, b, q, r) = (mat(&d["A"]), mat(&d["B"]), mat(&d["Q"]), mat(&d["R"]));
    let mut solver = RiccatiSolver::new(16, b.ncols());
    let opts = RiccatiOptions::default();
    let mut qn = q.clone();
    qn[(3, 5)] = f64::INFINITY;
    for e in [
        solver.dare(a.as_ref(), b.as_ref(), qn.as_ref(), r.as_ref(), &opts),
        solver.care(a.as_ref(), b.as_ref(), qn.as_ref(), r.as_ref(), &opts),
    ] {
        assert_eq!(
            e.unwrap_err(),
            LqrError::NonFinite {
                what: Operand::Q,
                row: 3,
                col: 5
            }
        );
    }
    let mut rn = r.clone();
    for i in 0..rn.nrows() {
        rn[(i, i)] -= 10.0;
    }
    assert_eq!(
        solver
            .dare(a.as_ref(), b.as_ref(), q.as_ref(), rn.as_ref(), &opts)
            .unwrap_err(),
        LqrError::RNotPositiveDefinite
    );
    assert_eq!(
        solver
            .care(a.as_ref(), b.as_ref(), q.as_ref(), rn.as_ref(), &opts)
            .unwrap_err(),
        LqrError::RNotPositiveDefinite
    );
    // state 15 evolves alone with eigenvalue 1.5 (discrete) / 0.5 (continuous), B does not
    // reach it
    let (mut au, mut bu) = (a.clone(), b.clone());
    for j in 0..16 {
        au[(15, j)] = 0.0;
        au[(j, 15)] = 0.0;
    }
    for j in 0..bu.ncols() {
        bu[(15, j)] = 0.0;
    }
    au[(15, 15)] = 1.5;
    let e = solver
        .dare(au.as_ref(), bu.as_ref(), q.as_ref(), r.as_ref(), &opts)
        .unwrap_err();
    assert!(
        matches!(e, LqrError::NotStabilizable { re, .. } if (re - 1.5).abs() < 1e-9),
        "{e}"
    );
    au[(15, 15)] = 0.5;
    let e = solver
        .care(au.as_ref(), bu.as_ref(), q.as_ref(), r.as_ref(), &opts)
        .unwrap_err();
    assert!(
        matches!(e, LqrError::NotStabilizable { re, .. } if (re - 0.5).abs() < 1e-9),
        "{e}"
    );
}

#[test]
fn indefinite_q_without_a_solution_names_q() {
    // diag(-1, 1) on x+ = x + u (resp. xdot = u): no stabilizing solution; the error says why
    let (a, b) = (id(2), id(2));
    let q = mat![[-1.0, 0.0], [0.0, 1.0]];
    let want = LqrError::NotPositiveSemidefinite { what: Operand::Q };
    assert_eq!(want.to_string(), "Q is not positive semidefinite");
    assert_eq!(
        dare(a.as_ref(), b.as_ref(), q.as_ref(), id(2).as_ref()).unwrap_err(),
        want
    );
    let z = Mat::<f64>::zeros(2, 2);
    assert_eq!(
        care(z.as_ref(), b.as_ref(), q.as_ref(), id(2).as_ref()).unwrap_err(),
        want
    );
}

#[test]
fn dare_with_singular_r() {
    // x+ = x + u, R = 0, Q = 2: deadbeat u = -x, P = Q (SciPy: P = 2); and a singular 2 x 2 R
    let s = dare(
        mat![[1.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[2.0]].as_ref(),
        mat![[0.0]].as_ref(),
    )
    .unwrap();
    assert!((s.p[(0, 0)] - 2.0).abs() < 1e-14 && (s.k[(0, 0)] + 1.0).abs() < 1e-14);
    let a = mat![[1.0, 0.1], [0.0, 1.0]];
    let b = id(2);
    let q = id(2);
    let r = mat![[1.0, 0.0], [0.0, 0.0]];
    let s = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    let res = costate::lqr::riccati::dare_residual(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        mat![[1.0, 0.0], [0.0, 1e-300]].as_ref(),
        s.p.as_ref(),
    );
    assert!(s.residual < 1e-14, "{} {res:?}", s.residual);
}
