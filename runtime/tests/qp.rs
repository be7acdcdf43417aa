//! `costate::qp` against `lqr::finite` (unconstrained), the KKT conditions checked here
//! from the problem data alone, the peers' optima (OSQP, PIQP, Clarabel: the fixture
//! `fixtures/qp_peers.json`, written by `scripts/compare_qp.py --fixture`), the
//! infeasibility certificates, typed errors, warm starts and `Fixed` storage.

use costate::ddp::Fixed;
use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate::nalgebra::{SMatrix, SVector};
use costate::qp::{InitialState, OcpQp, Options, Qp, QpError, Start, Status, seeded};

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
    let (stat, feas, comp) = kkt(&p, &qp);
    assert!(
        stat <= 1e-9 && feas <= 1e-9 && comp <= 1e-9,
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
