//! Soft bounds in `costate::qp` ([`Penalty`]): against the same QP with the violations as
//! explicit variables (extra controls, bounded below by zero, priced in the cost, and the
//! softened bounds written as hard general rows), which the solver meets by its hard-row
//! path alone; the exact penalty's promise (a large enough `l1` gives the hard solution);
//! warm starts, `Fixed` storage and bad penalties.

use costate::ddp::Fixed;
use costate::nalgebra::{SMatrix, matrix, vector};
use costate::qp::{Field, InitialState, Knot, OcpQp, Options, Penalty, Qp, QpError, Start, Status};

const T: usize = 30;

/// A double integrator from `x0 = (1, 0.5)` with `|v| <= 0.2`, `|u| <= 0.5` and the row
/// `-1.2 <= p + 0.5 v + 0.3 u <= 1.2`: the velocity bound is broken at knot 1 whatever the
/// control (`0.5 + 0.1 u >= 0.45`), so the hard problem is infeasible.
fn pushed<S: costate::ddp::Storage>(mut p: OcpQp<2, 1, 1, S>) -> OcpQp<2, 1, 1, S> {
    p.x0 = InitialState::Fixed(vector![1.0, 0.5]);
    let t_end = p.horizon();
    for (t, k) in p.knots_mut().iter_mut().enumerate() {
        k.lxx = matrix![1.0, 0.0; 0.0, 0.1];
        k.lx = vector![0.05, 0.0];
        if t == t_end {
            k.lxx *= 10.0;
            continue;
        }
        k.a = matrix![1.0, 0.1; 0.0, 1.0];
        k.b = matrix![0.005; 0.1];
        k.luu = matrix![0.02];
        k.lux = matrix![0.01, 0.0];
        if t > 0 {
            // knot 0's state is x0
            k.x_lower = vector![f64::NEG_INFINITY, -0.2];
            k.x_upper = vector![f64::INFINITY, 0.2];
        }
        k.u_lower = vector![-0.5];
        k.u_upper = vector![0.5];
        k.d = matrix![1.0, 0.5];
        k.e = matrix![0.3];
        k.g_lower = vector![-1.2];
        k.g_upper = vector![1.2];
    }
    p
}

/// [`pushed`] with every bound of the knots `0 .. T` soft (the velocity's and the row's with a
/// quadratic term as well).
fn soft(l1: f64) -> OcpQp<2, 1, 1> {
    let mut p = pushed(OcpQp::new(T));
    for k in &mut p.knots_mut()[..T] {
        k.x_penalty = Penalty {
            l1: vector![f64::INFINITY, l1],
            l2: vector![0.0, 0.5],
        };
        k.u_penalty = Penalty::exact(vector![l1]);
        k.g_penalty = Penalty {
            l1: vector![l1],
            l2: vector![1.5],
        };
    }
    p
}

/// The violations of [`soft`]'s three soft rows (velocity, control, row; lower then upper
/// side) as the controls `u[1..7]` of a hard QP, with each softened side a hard general row.
fn explicit(l1: f64) -> OcpQp<2, 7, 6> {
    let s = soft(l1);
    let mut p = OcpQp::<2, 7, 6>::new(T);
    p.x0 = s.x0;
    let l2 = [0.5, 0.0, 1.5];
    for t in 0..=T {
        let (k, h) = (s.knot(t), p.knot_mut(t));
        h.lxx = k.lxx;
        h.lx = k.lx;
        if t == T {
            continue;
        }
        h.a = k.a;
        h.b.fixed_columns_mut::<1>(0).copy_from(&k.b);
        h.luu[(0, 0)] = k.luu[(0, 0)];
        h.lux.fixed_rows_mut::<1>(0).copy_from(&k.lux);
        // the rows v = d x + e u softened, with their bounds
        let rows: [(SMatrix<f64, 1, 2>, f64, f64, f64); 3] = [
            (matrix![0.0, 1.0], 0.0, k.x_lower[1], k.x_upper[1]),
            (matrix![0.0, 0.0], 1.0, k.u_lower[0], k.u_upper[0]),
            (k.d, k.e[(0, 0)], k.g_lower[0], k.g_upper[0]),
        ];
        for (j, (d, e, lo, hi)) in rows.into_iter().enumerate() {
            for (side, sign, lower, upper) in [
                (0, 1.0, lo, f64::INFINITY),
                (1, -1.0, f64::NEG_INFINITY, hi),
            ] {
                let (row, var) = (2 * j + side, 1 + 2 * j + side);
                h.lu[var] = l1;
                h.luu[(var, var)] = l2[j];
                h.u_lower[var] = 0.0;
                // v + sigma >= lo, v - sigma <= hi; knot 0's state row is fixed by x0
                if t > 0 || j > 0 {
                    h.d.fixed_rows_mut::<1>(row).copy_from(&d);
                    h.e[(row, 0)] = e;
                    h.e[(row, var)] = sign;
                    h.g_lower[row] = lower;
                    h.g_upper[row] = upper;
                }
            }
        }
    }
    p
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

#[test]
fn soft_bounds_equal_their_violations_as_explicit_variables() {
    let hard = pushed(OcpQp::<2, 1, 1>::new(T));
    let mut qp = Qp::<2, 1, 1>::new(T);
    let report = qp
        .solve(&hard, &Options::default(), Start::Cold)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        matches!(report.status, Status::PrimalInfeasible { .. }),
        "{report}"
    );
    // tight tolerances: the two formulations are compared to 1e-7 (at 1e-13 neither
    // formulation gets there: with the barrier near 1e-25 the Newton steps lose the dual
    // residual)
    let tight = Options {
        tol_primal: 1e-12,
        tol_dual: 1e-12,
        tol_gap: 1e-12,
        ..Options::default()
    };
    for l1 in [0.1, 2.0, 50.0] {
        let s = soft(l1);
        let report = qp.solve(&s, &tight, Start::Cold).unwrap();
        assert_eq!(report.status, Status::Solved, "l1 {l1}: {report}");
        let e = explicit(l1);
        let mut big = Qp::<2, 7, 6>::new(T);
        let reference = big.solve(&e, &tight, Start::Cold).unwrap();
        assert_eq!(reference.status, Status::Solved, "l1 {l1}: {reference}");
        assert!(
            rel(report.cost, reference.cost) <= 1e-8,
            "l1 {l1}: cost {} against {}",
            report.cost,
            reference.cost
        );
        for t in 0..=T {
            let dx = (qp.states()[t] - big.states()[t]).amax();
            assert!(dx <= 1e-7, "l1 {l1}, knot {t}: states differ by {dx:e}");
            if t < T {
                let du = (qp.controls()[t][0] - big.controls()[t][0]).abs();
                assert!(du <= 1e-7, "l1 {l1}, knot {t}: controls differ by {du:e}");
                // the violations the solver reports are the explicit variables
                let (v, w) = (&qp.violations()[t], &big.controls()[t]);
                let pairs = [
                    (v.x.lower[1], w[1]),
                    (v.x.upper[1], w[2]),
                    (v.u.lower[0], w[3]),
                    (v.u.upper[0], w[4]),
                    (v.g.lower[0], w[5]),
                    (v.g.upper[0], w[6]),
                ];
                for (k, (a, b)) in pairs.into_iter().enumerate() {
                    if t > 0 || k > 1 {
                        assert!(
                            (a - b).abs() <= 1e-7,
                            "l1 {l1}, knot {t}, side {k}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }
    // the push breaks the velocity bound at knot 1 by at least 0.25
    assert!(qp.violations()[1].x.upper[1] >= 0.25 - 1e-9);
}

#[test]
fn an_exact_penalty_above_the_multipliers_gives_the_hard_solution() {
    // feasible: the push removed
    let feasible = |mut p: OcpQp<2, 1, 1>| {
        p.x0 = InitialState::Fixed(vector![1.0, 0.0]);
        p
    };
    let hard = feasible(pushed(OcpQp::new(T)));
    let mut qp = Qp::<2, 1, 1>::new(T);
    let report = qp.solve(&hard, &Options::default(), Start::Cold).unwrap();
    assert_eq!(report.status, Status::Solved);
    let largest = qp
        .multipliers()
        .iter()
        .map(|l| {
            l.x.upper
                .amax()
                .max(l.x.lower.amax())
                .max(l.u.lower.amax())
                .max(l.u.upper.amax())
                .max(l.g.lower.amax())
                .max(l.g.upper.amax())
        })
        .fold(0.0, f64::max);
    assert!(largest > 1e-3, "some bound is active: {largest}");
    let (xs, us, cost) = (qp.states().to_vec(), qp.controls().to_vec(), report.cost);

    let mut exact = feasible(soft(10.0 * largest));
    for k in exact.knots_mut() {
        k.x_penalty.l2.fill(0.0);
        k.g_penalty.l2.fill(0.0);
    }
    let report = qp.solve(&exact, &Options::default(), Start::Cold).unwrap();
    assert_eq!(report.status, Status::Solved, "{report}");
    assert!(
        rel(report.cost, cost) <= 1e-8,
        "{} against {cost}",
        report.cost
    );
    for t in 0..=T {
        assert!((qp.states()[t] - xs[t]).amax() <= 1e-7, "knot {t}");
        if t < T {
            assert!((qp.controls()[t] - us[t]).amax() <= 1e-7, "knot {t}");
            let v = &qp.violations()[t];
            assert!(v.x.upper.amax().max(v.g.upper.amax()).max(v.u.upper.amax()) <= 1e-8);
        }
    }

    // below the multipliers the penalty is cheaper than the bound: it is violated
    let cheap = feasible(soft(0.01 * largest));
    let report = qp.solve(&cheap, &Options::default(), Start::Cold).unwrap();
    assert_eq!(report.status, Status::Solved);
    assert!(report.cost < cost - 1e-9, "{} against {cost}", report.cost);
}

#[test]
fn soft_bounds_warm_start_and_fixed_storage() {
    let s = soft(2.0);
    let mut qp = Qp::<2, 1, 1>::new(T);
    let cold = qp.solve(&s, &Options::default(), Start::Cold).unwrap();
    let xs = qp.states().to_vec();
    let warm = qp
        .solve(&s, &Options::default(), Start::PrimalDual)
        .unwrap();
    assert_eq!(warm.status, Status::Solved);
    assert!(
        warm.iterations < cold.iterations,
        "{} against {}",
        warm.iterations,
        cold.iterations
    );
    assert!(rel(warm.cost, cold.cost) <= 1e-9);

    let mut fixed = pushed(OcpQp::<2, 1, 1, Fixed<{ T + 1 }>>::fixed());
    for (t, k) in fixed.knots_mut().iter_mut().enumerate() {
        *k = *s.knot(t);
    }
    let mut fqp = Qp::<2, 1, 1, Fixed<{ T + 1 }>>::fixed();
    let f = fqp.solve(&fixed, &Options::default(), Start::Cold).unwrap();
    assert_eq!(f.status, Status::Solved);
    assert_eq!(f.cost.to_bits(), cold.cost.to_bits(), "the same arithmetic");
    for t in 0..=T {
        assert_eq!(fqp.states()[t], xs[t]);
    }
}

#[test]
fn a_soft_state_bound_does_not_confine_a_fixed_x0() {
    // x0 outside knot 0's hard bounds is an error; outside soft ones it is a violation the
    // problem prices (and knot 0's state rows are not variables: nothing to price)
    let mut p = soft(2.0);
    p.knot_mut(0).x_upper = vector![f64::INFINITY, 0.2];
    let mut qp = Qp::<2, 1, 1>::new(T);
    assert_eq!(
        qp.solve(&p, &Options::default(), Start::Cold)
            .unwrap()
            .status,
        Status::Solved
    );
    p.knot_mut(0).x_penalty = Penalty::hard();
    assert!(matches!(
        qp.solve(&p, &Options::default(), Start::Cold),
        Err(QpError::InitialStateOutsideBounds { index: 1, .. })
    ));
}

#[test]
fn bad_penalties_are_typed_errors() {
    let mut qp = Qp::<2, 1, 1>::new(T);
    type Spoil = fn(&mut Knot<2, 1, 1>);
    let cases: [(Spoil, Field); 4] = [
        (|k| k.x_penalty.l1[1] = -1.0, Field::StateBounds),
        (|k| k.u_penalty.l1[0] = f64::NAN, Field::ControlBounds),
        (|k| k.g_penalty.l2[0] = f64::INFINITY, Field::RowBounds),
        (
            |k| {
                k.g_penalty.l1[0] = 0.0;
                k.g_penalty.l2[0] = 0.0;
            },
            Field::RowBounds,
        ),
    ];
    for (spoil, field) in cases {
        let mut p = soft(2.0);
        spoil(p.knot_mut(3));
        let err = qp.solve(&p, &Options::default(), Start::Cold).unwrap_err();
        assert!(
            matches!(err, QpError::InvalidPenalty { what, knot: 3, .. } if what == field),
            "{err}"
        );
        assert!(err.to_string().contains("invalid penalty"), "{err}");
    }
    // zero l1 with a quadratic term is a valid (smooth, inexact) softening
    let mut p = soft(2.0);
    p.knot_mut(3).g_penalty.l1[0] = 0.0;
    assert_eq!(
        qp.solve(&p, &Options::default(), Start::Cold)
            .unwrap()
            .status,
        Status::Solved
    );
}
