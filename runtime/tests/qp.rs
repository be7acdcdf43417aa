//! `costate::qp` against `lqr::finite` (unconstrained), the KKT conditions checked here
//! from the problem data alone, the peers' optima (OSQP, PIQP, Clarabel: the fixture
//! `fixtures/qp_peers.json`, written by `scripts/compare_qp.py --fixture`), the
//! infeasibility certificates, typed errors, warm starts and `Fixed` storage.

use costate::ddp::{Fixed, Setting};
use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate::nalgebra::{SMatrix, SVector};
use costate::qp::{Field, InitialState, OcpQp, Options, Qp, QpError, Start, Status, seeded};

/// A seeded stream of uniform `[-1, 1)` numbers.
fn stream(seed: u64) -> impl FnMut() -> f64 {
    let mut g = costate::adp::plant::ProbingNoise::new(1.0, seed);
    move || g.sample()
}

/// The largest violation of the KKT conditions at the workspace's solution, computed from the
/// problem data: stationarity of the Lagrangian, primal feasibility, dual feasibility
/// (multipliers >= 0) and complementarity `lambda * (distance to the bound)`.
fn kkt<const NX: usize, const NU: usize, const NC: usize>(
    p: &OcpQp<NX, NU, NC>,
    qp: &Qp<NX, NU, NC>,
) -> (f64, f64, f64) {
    let (xs, us, pis, lam) = (qp.states(), qp.controls(), qp.costates(), qp.multipliers());
    let t_end = p.horizon();
    let fixed = matches!(p.x0, InitialState::Fixed(_));
    let (mut stat, mut feas, mut comp) = (0.0f64, 0.0f64, 0.0f64);
    let mut dyn_feas = 0.0f64;
    let mut side = |v: f64, lo: f64, hi: f64, ll: f64, lh: f64| {
        feas = feas.max(lo - v).max(v - hi).max(-ll).max(-lh);
        if lo.is_finite() {
            comp = comp.max((ll * (v - lo)).abs());
        }
        if hi.is_finite() {
            comp = comp.max((lh * (hi - v)).abs());
        }
    };
    for t in 0..=t_end {
        let k = p.knot(t);
        let x = xs[t];
        let u = if t < t_end { us[t] } else { SVector::zeros() };
        let l = &lam[t];
        let g = k.d * x + if t < t_end { k.e * u } else { SVector::zeros() };
        for i in 0..NC {
            side(g[i], k.g_lower[i], k.g_upper[i], l.g.lower[i], l.g.upper[i]);
        }
        let dg = l.g.upper - l.g.lower;
        let mut gx = k.lxx * x + k.lx - pis[t] + k.d.transpose() * dg;
        if t > 0 || !fixed {
            for i in 0..NX {
                side(x[i], k.x_lower[i], k.x_upper[i], l.x.lower[i], l.x.upper[i]);
            }
            gx += l.x.upper - l.x.lower;
        }
        if t < t_end {
            gx += k.lux.transpose() * u + k.a.transpose() * pis[t + 1];
            let gu = k.lux * x
                + k.luu * u
                + k.lu
                + k.b.transpose() * pis[t + 1]
                + k.e.transpose() * dg
                + l.u.upper
                - l.u.lower;
            stat = stat.max(gu.amax());
            for i in 0..NU {
                side(u[i], k.u_lower[i], k.u_upper[i], l.u.lower[i], l.u.upper[i]);
            }
            dyn_feas = dyn_feas.max((k.step(&x, &u) - xs[t + 1]).amax());
        }
        if t > 0 || !fixed {
            stat = stat.max(gx.amax());
        }
    }
    if let InitialState::Fixed(x0) = p.x0 {
        dyn_feas = dyn_feas.max((xs[0] - x0).amax());
    }
    (stat, feas.max(dyn_feas), comp)
}

/// A random LQ problem (no bounds) and its `lqr::finite` twin.
fn lq_pair(
    seed: u64,
    horizon: usize,
) -> (
    OcpQp<4, 2, 0>,
    Vec<Stage<4, 2>>,
    Terminal<4>,
    SVector<f64, 4>,
) {
    let mut g = stream(seed);
    let mut p = OcpQp::<4, 2, 0>::new(horizon);
    let x0 = SVector::<f64, 4>::from_fn(|_, _| g());
    p.x0 = InitialState::Fixed(x0);
    let mut stages = Vec::new();
    for t in 0..horizon {
        let h = SMatrix::<f64, 6, 6>::from_fn(|_, _| g());
        let c = h * h.transpose() * 0.2 + SMatrix::<f64, 6, 6>::identity() * 0.1;
        let k = p.knot_mut(t);
        k.a = SMatrix::identity() + SMatrix::from_fn(|_, _| 0.2 * g());
        k.b = SMatrix::from_fn(|_, _| g());
        k.f = SVector::from_fn(|_, _| 0.1 * g());
        k.lxx = c.fixed_view::<4, 4>(0, 0).into_owned();
        k.lux = c.fixed_view::<2, 4>(4, 0).into_owned();
        k.luu = c.fixed_view::<2, 2>(4, 4).into_owned();
        k.lx = SVector::from_fn(|_, _| g());
        k.lu = SVector::from_fn(|_, _| g());
        stages.push(Stage {
            a: k.a,
            b: k.b,
            f: k.f,
            cxx: k.lxx,
            cxu: k.lux.transpose(),
            cuu: k.luu,
            cx: k.lx,
            cu: k.lu,
        });
    }
    let h = SMatrix::<f64, 4, 4>::from_fn(|_, _| g());
    let k = p.knot_mut(horizon);
    k.lxx = h * h.transpose() + SMatrix::identity();
    k.lx = SVector::from_fn(|_, _| g());
    let terminal = Terminal {
        vxx: k.lxx,
        vx: k.lx,
    };
    (p, stages, terminal, x0)
}

#[test]
fn unconstrained_equals_finite_horizon_lqr() {
    for (seed, horizon) in [(1, 1), (2, 15), (3, 60)] {
        let (p, stages, terminal, x0) = lq_pair(seed, horizon);
        let mut lqr = FiniteHorizonLqr::<4, 2>::new(horizon);
        lqr.backward(&stages, &terminal).unwrap();
        let mut xs = vec![SVector::zeros(); horizon + 1];
        let mut us = vec![SVector::zeros(); horizon];
        let cost = lqr
            .rollout(&stages, &terminal, &x0, &mut xs, &mut us)
            .unwrap();
        let mut qp = Qp::<4, 2, 0>::new(horizon);
        let report = qp.solve(&p, &Options::default(), Start::Cold).unwrap();
        assert_eq!(report.status, Status::Solved);
        // no inequality: one Newton step is the solution
        assert_eq!(report.iterations, 1);
        let scale = 1.0 + xs.iter().map(|x| x.amax()).fold(0.0, f64::max);
        for t in 0..=horizon {
            assert!((qp.states()[t] - xs[t]).amax() <= 1e-10 * scale, "x_{t}");
            // the costate is the value gradient V_xx x + v_x
            if t > 0 {
                let grad = lqr.value_hessians()[t] * xs[t] + lqr.value_gradients()[t];
                assert!((qp.costates()[t] - grad).amax() <= 1e-9 * scale, "pi_{t}");
            }
        }
        for t in 0..horizon {
            assert!((qp.controls()[t] - us[t]).amax() <= 1e-10 * scale, "u_{t}");
        }
        assert!((report.cost - cost).abs() <= 1e-10 * cost.abs().max(1.0));
    }
}

#[test]
fn seeded_problem_meets_kkt() {
    let p = seeded::problem::<6, 2, 2>(7, 40);
    let mut qp = Qp::<6, 2, 2>::new(40);
    let report = qp.solve(&p, &Options::default(), Start::Cold).unwrap();
    assert_eq!(report.status, Status::Solved, "{:?}", qp.log());
    // the tolerances scale with the data (here the terminal gradient, about 30)
    let (stat, feas, comp) = kkt(&p, &qp);
    assert!(
        stat <= 1e-8 && feas <= 1e-9 && comp <= 1e-8,
        "{stat:e} {feas:e} {comp:e}"
    );
    // constraints bind: some multiplier is clearly positive
    let active = qp
        .multipliers()
        .iter()
        .any(|l| l.x.upper.amax() > 1e-3 || l.x.lower.amax() > 1e-3);
    assert!(active);
    assert!((report.cost - p.cost(qp.states(), qp.controls())).abs() <= 1e-12 * report.cost.abs());
}

/// The barrier stops where the tolerance does: on the comparison's nx = 12 problems the
/// complementarity ends near the floor the corrector aims at (a hundredth of what the stopping
/// test allows per row), not 1e-20..1e-27 below it where the slacks of active rows are under
/// their rounding, and the solves take 11-17 iterations (aiming at `sigma mu` alone, seed 0
/// took 53 and seed 3 ended at `mu` = 1.8e-24).
#[test]
fn the_barrier_stops_where_the_tolerance_does() {
    let horizon = 100;
    // both sides of every state, control and polytope row but the fixed x0's
    let rows = (horizon * (2 * 12 + 2 * 4 + 2 * 4)) as f64;
    for seed in 0..6 {
        let p = seeded::problem::<12, 4, 4>(seed, horizon);
        let mut qp = Qp::<12, 4, 4>::new(horizon);
        let options = Options::default();
        let report = qp.solve(&p, &options, Start::Cold).unwrap();
        assert_eq!(report.status, Status::Solved, "seed {seed}: {report:?}");
        assert!(report.iterations <= 20, "seed {seed}: {report:?}");
        let allowed = options.tol_gap * report.cost.abs().max(1.0) / rows;
        assert!(
            report.mu >= 1e-4 * allowed,
            "seed {seed}: mu {:e}",
            report.mu
        );
    }
}

/// At tolerances of 1e-12 every seeded nx = 12, T = 100 problem of the comparison converges.
/// Without the iterative refinement of the corrector step, 8 of these 30 seeds (3, 4, 6, 8,
/// 13, 15, 19, 23) ended at the iteration limit: once `mu` sat at its floor the steps were full
/// and the dual residual wandered between 1e-11 and 1e-4, the Newton solve's own rounding
/// through barrier weights near 1e15 (seed 3: 2e-6 after 100 iterations); seeds 0 and 7 took
/// 84 and 73 iterations.
#[test]
fn tight_tolerances_converge_on_every_seed() {
    let horizon = 100;
    let options = Options {
        tol_primal: 1e-12,
        tol_dual: 1e-12,
        tol_gap: 1e-12,
        ..Options::default()
    };
    let mut qp = Qp::<12, 4, 4>::new(horizon);
    let mut failed = Vec::new();
    let mut most = 0;
    for seed in 0..30 {
        let p = seeded::problem::<12, 4, 4>(seed, horizon);
        let report = qp.solve(&p, &options, Start::Cold).unwrap();
        if report.status != Status::Solved {
            failed.push((seed, report));
        }
        most = most.max(report.iterations);
    }
    assert!(failed.is_empty(), "{} seeds fail: {failed:?}", failed.len());
    assert!(most <= 20, "up to {most} iterations");
}

/// The tight solves of [`tight_tolerances_converge_on_every_seed`] with and without the
/// iterative refinement: the slack floor alone converges them too, refinement takes the
/// steps' residuals under the tolerances sooner (417 iterations over the 30 seeds against
/// 465 when measured), and it runs only near the end, never while `mu` is above 1e-6 (where
/// the bound on the solve's rounding keeps it from even computing the residual).
#[test]
fn refinement_pays_near_the_solution_only() {
    let horizon = 100;
    let tight = Options {
        tol_primal: 1e-12,
        tol_dual: 1e-12,
        tol_gap: 1e-12,
        ..Options::default()
    };
    let plain = Options {
        refinement: 0,
        ..tight
    };
    let mut qp = Qp::<12, 4, 4>::new(horizon);
    let (mut with, mut without, mut rounds) = (0, 0, 0);
    for seed in 0..30 {
        let p = seeded::problem::<12, 4, 4>(seed, horizon);
        let r = qp.solve(&p, &plain, Start::Cold).unwrap();
        assert!(r.solved(), "seed {seed} without refinement: {r}");
        assert!(qp.log().iter().all(|l| l.refinements == 0));
        without += r.iterations;
        let r = qp.solve(&p, &tight, Start::Cold).unwrap();
        assert!(r.solved(), "seed {seed}: {r}");
        with += r.iterations;
        for pair in qp.log().windows(2) {
            // a row's rounds are those of the step from the row before
            rounds += pair[1].refinements;
            assert!(
                pair[0].mu < 1e-6 || pair[1].refinements == 0,
                "seed {seed}: refined at mu {:e}",
                pair[0].mu
            );
        }
    }
    assert!(rounds > 0);
    assert!(
        with * 20 <= without * 19,
        "{with} iterations with refinement, {without} without"
    );
}

/// A tolerance below what double precision resolves ends typed and early: `Stalled` once
/// `mu` sits at its floor and the distance to the tolerances has not improved for
/// `stall_iterations` iterations, with the best iterate of that phase (not the last) in the
/// workspace and its residuals in the report; without the stall test the solve ran to its
/// 100 iterations.
#[test]
fn an_unreachable_tolerance_stalls_with_the_best_iterate() {
    let horizon = 100;
    let p = seeded::problem::<12, 4, 4>(0, horizon);
    let options = Options {
        tol_primal: 1e-16,
        tol_dual: 1e-16,
        tol_gap: 1e-16,
        ..Options::default()
    };
    let mut qp = Qp::<12, 4, 4>::new(horizon);
    let report = qp.solve(&p, &options, Start::Cold).unwrap();
    let Status::Stalled { iteration } = report.status else {
        panic!("{report}");
    };
    assert!(report.iterations < 40, "{report}");
    assert_eq!(report.iterations, iteration + options.stall_iterations);
    // the report is the best iterate's row of the log, bit for bit ...
    let best = qp.log()[iteration];
    assert_eq!(
        (report.cost, report.primal, report.dual, report.mu),
        (best.cost, best.primal, best.dual, best.mu)
    );
    // ... it is not the last iterate, and the workspace holds it
    let last = qp.log().last().unwrap();
    assert_ne!(
        (last.primal, last.dual, last.mu),
        (best.primal, best.dual, best.mu)
    );
    assert!((p.cost(qp.states(), qp.controls()) - report.cost).abs() <= 1e-12 * report.cost.abs());
    assert!(report.to_string().starts_with(&format!(
        "stalled at the rounding floor (best iterate, from iteration {iteration}, returned) after {} iterations",
        report.iterations
    )));
    // at least one iteration of patience is required
    let e = qp
        .solve(
            &p,
            &Options {
                stall_iterations: 0,
                ..options
            },
            Start::Cold,
        )
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid option `stall_iterations`: at least 1"
    );
}

/// The refined solves are the same on `Fixed` storage as on the heap, bit for bit, and
/// allocate nothing once the workspace exists.
#[test]
fn refined_solves_are_storage_independent_and_allocation_free() {
    let horizon = 20;
    let heap = seeded::problem::<4, 2, 2>(2, horizon);
    let mut fixed = OcpQp::<4, 2, 2, Fixed<21>>::fixed();
    fixed.x0 = heap.x0;
    fixed.knots_mut().copy_from_slice(heap.knots());
    let options = Options {
        tol_primal: 1e-13,
        tol_dual: 1e-13,
        tol_gap: 1e-13,
        ..Options::default()
    };
    let mut a = Qp::<4, 2, 2>::new(horizon);
    let mut b = Qp::<4, 2, 2, Fixed<21>>::fixed();
    let ra = a.solve(&heap, &options, Start::Cold).unwrap();
    let rb = b.solve(&fixed, &options, Start::Cold).unwrap();
    assert!(ra.solved(), "{ra}");
    assert!(a.log().iter().any(|l| l.refinements > 0));
    assert_eq!(ra, rb);
    assert_eq!(a.states(), b.states());
    assert_eq!(a.controls(), b.controls());
    assert_eq!(a.multipliers(), b.multipliers());
    let info = allocation_counter::measure(|| {
        let r = a.solve(&heap, &options, Start::Cold).unwrap();
        assert_eq!(r, ra);
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}

/// A double integrator from `x0` with `|u| <= umax` over `horizon` steps of 0.1 s.
fn double_integrator<S: costate::ddp::Storage>(
    mut p: OcpQp<2, 1, 1, S>,
    x0: [f64; 2],
    umax: f64,
) -> OcpQp<2, 1, 1, S> {
    p.x0 = InitialState::Fixed(SVector::from(x0));
    for k in p.knots_mut() {
        k.a = SMatrix::from([[1.0, 0.0], [0.1, 1.0]]);
        k.b = SMatrix::from([[0.005, 0.1]]);
        k.lxx = SMatrix::from_diagonal(&SVector::from([1.0, 0.1]));
        k.luu = SMatrix::from([[0.01]]);
        k.u_lower = SVector::from([-umax]);
        k.u_upper = SVector::from([umax]);
    }
    p
}

#[test]
fn terminal_equality_is_met() {
    let mut p = double_integrator(OcpQp::new(30), [1.0, 0.0], 2.0);
    let last = p.knot_mut(30);
    last.d = SMatrix::from([[1.0], [0.0]]);
    last.g_lower = SVector::from([0.25]);
    last.g_upper = SVector::from([0.25]);
    let mut qp = Qp::<2, 1, 1>::new(30);
    let report = qp.solve(&p, &Options::default(), Start::Cold).unwrap();
    assert_eq!(report.status, Status::Solved);
    assert!(
        (qp.states()[30][0] - 0.25).abs() <= 1e-9,
        "{}",
        qp.states()[30][0]
    );
    let (stat, feas, comp) = kkt(&p, &qp);
    assert!(
        stat <= 1e-9 && feas <= 1e-9 && comp <= 1e-9,
        "{stat:e} {feas:e} {comp:e}"
    );
}

#[test]
fn unreachable_terminal_state_is_primal_infeasible() {
    // |u| <= 0.1 for 1 s cannot move the position from 0 to 5
    let mut p = double_integrator(OcpQp::new(10), [0.0, 0.0], 0.1);
    let last = p.knot_mut(10);
    last.x_lower = SVector::from([5.0, f64::NEG_INFINITY]);
    let mut qp = Qp::<2, 1, 1>::new(10);
    let report = qp.solve(&p, &Options::default(), Start::Cold).unwrap();
    match report.status {
        Status::PrimalInfeasible { residual, farkas } => {
            assert!(
                residual <= 1e-8 && farkas < -1e-8,
                "{residual:e} {farkas:e}"
            );
        }
        other => panic!(
            "{other:?} after {} iterations: {:?}",
            report.iterations,
            qp.log()
        ),
    }
}

#[test]
fn cost_falling_without_bound_is_dual_infeasible() {
    // a control with a linear cost, no curvature and no bound
    let mut p = double_integrator(OcpQp::new(10), [0.0, 0.0], f64::INFINITY);
    for t in 0..10 {
        let k = p.knot_mut(t);
        k.luu = SMatrix::zeros();
        k.lu = SVector::from([1.0]);
        k.lxx = SMatrix::zeros();
        k.a = SMatrix::identity();
        k.b = SMatrix::zeros();
    }
    p.knot_mut(10).lxx = SMatrix::zeros();
    let mut qp = Qp::<2, 1, 1>::new(10);
    let report = qp.solve(&p, &Options::default(), Start::Cold).unwrap();
    match report.status {
        Status::DualInfeasible { residual, slope } => {
            assert!(residual <= 1e-8 && slope < -1e-8, "{residual:e} {slope:e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn malformed_input_is_a_typed_error() {
    let good = double_integrator(OcpQp::new(5), [0.0, 0.0], 1.0);
    let mut qp = Qp::<2, 1, 1>::new(5);
    let o = Options::default();
    let mut p = good.clone();
    p.knot_mut(2).a[(1, 0)] = f64::NAN;
    assert_eq!(
        qp.solve(&p, &o, Start::Cold),
        Err(QpError::NonFinite {
            what: Field::A,
            knot: 2,
            index: 1
        })
    );
    let mut p = good.clone();
    p.knot_mut(3).u_lower[0] = 2.0;
    assert!(matches!(
        qp.solve(&p, &o, Start::Cold),
        Err(QpError::InconsistentBounds {
            what: Field::ControlBounds,
            knot: 3,
            ..
        })
    ));
    let mut p = good.clone();
    p.knot_mut(0).x_upper[0] = -1.0;
    assert!(matches!(
        qp.solve(&p, &o, Start::Cold),
        Err(QpError::InitialStateOutsideBounds { index: 0, .. })
    ));
    let p = double_integrator(OcpQp::new(6), [0.0, 0.0], 1.0);
    assert_eq!(
        qp.solve(&p, &o, Start::Cold),
        Err(QpError::HorizonMismatch {
            expected: 5,
            got: 6
        })
    );
    let bad = Options {
        fraction_to_boundary: 1.0,
        ..o
    };
    let e = qp.solve(&good, &bad, Start::Cold).unwrap_err();
    assert_eq!(
        e,
        QpError::InvalidOption {
            option: Setting::FractionToBoundary,
            requirement: "in (0, 1)"
        }
    );
    assert_eq!(
        e.to_string(),
        "invalid option `fraction_to_boundary`: in (0, 1)"
    );
    let mut p = good.clone();
    p.knot_mut(1).g_upper[0] = f64::NAN;
    let e = qp.solve(&p, &o, Start::Cold).unwrap_err();
    assert_eq!(
        e,
        QpError::NonFinite {
            what: Field::RowBounds,
            knot: 1,
            index: 0
        }
    );
    assert_eq!(
        e.to_string(),
        "non-finite data: g bounds at knot 1, entry 0"
    );
    let mut empty = Qp::<2, 1, 1>::new(0);
    assert_eq!(
        empty.solve(&OcpQp::new(0), &o, Start::Cold),
        Err(QpError::EmptyHorizon)
    );
}

#[test]
fn indefinite_hessian_is_reported_as_not_convex() {
    let mut p = double_integrator(OcpQp::new(5), [0.5, 0.0], f64::INFINITY);
    p.knot_mut(3).luu = SMatrix::from([[-1.0]]);
    let mut qp = Qp::<2, 1, 1>::new(5);
    let report = qp.solve(&p, &Options::default(), Start::Cold).unwrap();
    assert_eq!(report.status, Status::NotConvex { knot: 3 });
}

#[test]
fn warm_start_from_a_neighbouring_problem_takes_fewer_iterations() {
    let p = seeded::problem::<6, 2, 2>(11, 40);
    let mut qp = Qp::<6, 2, 2>::new(40);
    let o = Options::default();
    let cold = qp.solve(&p, &o, Start::Cold).unwrap();
    assert_eq!(cold.status, Status::Solved);
    // the next QP of an SQP or MPC step: the same structure, slightly moved data
    let mut q = p.clone();
    for k in q.knots_mut() {
        k.lx *= 1.01;
        k.f *= 0.99;
    }
    let mut fresh = Qp::<6, 2, 2>::new(40);
    let cold_q = fresh.solve(&q, &o, Start::Cold).unwrap();
    let warm = qp.solve(&q, &o, Start::PrimalDual).unwrap();
    assert_eq!(warm.status, Status::Solved);
    assert!(
        warm.iterations < cold_q.iterations,
        "warm {} cold {}",
        warm.iterations,
        cold_q.iterations
    );
    assert!((warm.cost - cold_q.cost).abs() <= 1e-9 * cold_q.cost.abs());
}

#[test]
fn fixed_storage_and_free_initial_state() {
    let heap = double_integrator(OcpQp::new(20), [1.0, 0.0], 0.5);
    let fixed = double_integrator(OcpQp::<2, 1, 1, Fixed<21>>::fixed(), [1.0, 0.0], 0.5);
    let mut a = Qp::<2, 1, 1>::new(20);
    let mut b = Qp::<2, 1, 1, Fixed<21>>::fixed();
    let o = Options::default();
    let ra = a.solve(&heap, &o, Start::Cold).unwrap();
    let rb = b.solve(&fixed, &o, Start::Cold).unwrap();
    assert_eq!(ra.status, Status::Solved);
    assert_eq!((ra.cost, ra.iterations), (rb.cost, rb.iterations));
    assert_eq!(a.controls(), b.controls());
    // Fixed keeps the last iteration of the log
    assert_eq!(b.log().len(), 1);
    assert_eq!(a.log().len(), ra.iterations + 1);

    // x_0 free, with a linear cost pulling it to the box's corner: the KKT conditions hold
    // with x_0 a variable, and it lands on its bound
    let mut free = heap.clone();
    free.x0 = InitialState::Free;
    let k0 = free.knot_mut(0);
    k0.lx = SVector::from([-5.0, 0.0]);
    k0.x_upper = SVector::from([0.75, 1.0]);
    k0.x_lower = SVector::from([-1.0, -1.0]);
    let r = a.solve(&free, &o, Start::Cold).unwrap();
    assert_eq!(r.status, Status::Solved);
    let (stat, feas, comp) = kkt(&free, &a);
    assert!(
        stat <= 1e-9 && feas <= 1e-9 && comp <= 1e-9,
        "{stat:e} {feas:e} {comp:e}"
    );
    assert!((a.states()[0][0] - 0.75).abs() <= 1e-9);
}

/// The peers' optima of the small seeded cases (`scripts/compare_qp.py --fixture`: OSQP,
/// PIQP and Clarabel at tolerance 1e-10 on the QP that `qp_bench` wrote from the same
/// `seeded::problem`): the same objective to a relative 1e-8 and the same controls.
#[test]
fn seeded_problems_meet_the_peers_optima() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/qp_peers.json"
    ))
    .unwrap();
    let fixture: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = fixture.as_object().unwrap();
    assert_eq!(cases.len(), 3);
    for (name, case) in cases {
        let seed = case["seed"].as_u64().unwrap();
        let horizon = case["horizon"].as_u64().unwrap() as usize;
        let p = seeded::problem::<4, 2, 2>(seed, horizon);
        let mut qp = Qp::<4, 2, 2>::new(horizon);
        let report = qp.solve(&p, &Options::default(), Start::Cold).unwrap();
        assert_eq!(report.status, Status::Solved, "{name}");
        let peers = case["peers"].as_object().unwrap();
        assert!(peers.len() >= 3, "{name}");
        for (solver, r) in peers {
            let cost = r["cost"].as_f64().unwrap();
            let rel = (report.cost - cost).abs() / cost.abs();
            assert!(
                rel <= 1e-8,
                "{name} {solver}: {} vs {cost}: {rel:e}",
                report.cost
            );
            let mut du = 0.0f64;
            for (t, u) in r["controls"].as_array().unwrap().iter().enumerate() {
                for (i, v) in u.as_array().unwrap().iter().enumerate() {
                    du = du.max((qp.controls()[t][i] - v.as_f64().unwrap()).abs());
                }
            }
            // the objective is flat to first order at the optimum, the controls are not: at
            // the peers' 1e-10 tolerances they agree with ours to a few 1e-6
            assert!(du <= 2e-5, "{name} {solver}: controls differ by {du:e}");
        }
    }
}

/// The QP's outcome reads as a sentence: the status, the iterations and the residuals.
#[test]
fn a_qp_report_prints_its_status_and_residuals() {
    use costate::qp::Status;
    assert_eq!(Status::Solved.to_string(), "solved");
    assert_eq!(
        Status::NotConvex { knot: 3 }.to_string(),
        "not convex at knot 3"
    );
    assert_eq!(
        Status::PrimalInfeasible {
            residual: 1e-12,
            farkas: -0.5
        }
        .to_string(),
        "primal infeasible (Farkas certificate: residual 1.00e-12, bound -5.00e-1)"
    );
}
