//! Costs declared by their residuals (`#[stage_residual(weights = ..)]`,
//! `#[terminal_residual(weights = ..)]`, `src/models/residual.rs`): the residual equals the
//! plain fn the macro keeps, the cost is `0.5 r' W r` with the declared weights, the residual
//! Jacobians and the cost's exact derivatives agree with differences, and Gauss-Newton iLQR
//! reaches the same optimum as DDP on them.

use costate::ddp::{GaussNewton, Method, Options, Problem, Solver, WarmStart};
use costate::model::check::{self, FdOptions};
use costate::model::{StageCost, StageResidual, TerminalCost, TerminalResidual};
use costate::nalgebra::{SMatrix, SVector, vector};
use costate_tests::residual_pendulum::{
    self as pendulum, Arrive, Control, Model, State, Track, Tracking,
};

const POINTS: [([f64; 2], f64); 3] = [([0.3, -0.4], 0.7), ([2.2, 0.9], -1.5), ([-1.0, 0.1], 0.1)];

#[test]
fn the_residuals_are_the_plain_fns_and_the_costs_their_weighted_squares() {
    let tracking = Track::new(Tracking {
        target: 2.5,
        w: [2.0, 0.5, 0.25],
    });
    assert_eq!(
        StageResidual::weight(&tracking, 7),
        SMatrix::<f64, 3, 3>::from_diagonal(&vector![2.0, 0.5, 0.25])
    );
    assert_eq!(
        TerminalResidual::weight(&Arrive),
        SMatrix::<f64, 2, 2>::from_diagonal(&vector![100.0, 10.0])
    );
    for (x, tau) in POINTS {
        let (xv, uv) = (SVector::from(x), vector![tau]);
        let (xs, us) = (State::from_array(&x), Control { tau });
        let r = StageResidual::residual(&tracking, 0, &xv, &uv);
        assert_eq!(
            r,
            SVector::from(pendulum::track(&xs, &us, &tracking.inputs))
        );
        let by_hand = 0.5 * (2.0 * r[0] * r[0] + 0.5 * r[1] * r[1] + 0.25 * r[2] * r[2]);
        let value = StageCost::value(&tracking, 0, &xv, &uv);
        assert!((value - by_hand).abs() <= 1e-14 * by_hand.abs().max(1.0));
        let rf = TerminalResidual::residual(&Arrive, &xv);
        assert_eq!(rf, SVector::from(pendulum::arrive(&xs)));
        let by_hand = 0.5 * (100.0 * rf[0] * rf[0] + 10.0 * rf[1] * rf[1]);
        assert!((TerminalCost::value(&Arrive, &xv) - by_hand).abs() <= 1e-13 * by_hand.max(1.0));
        let o = FdOptions::default();
        check::stage_residual(&tracking, 0, &xv, &uv, &o)
            .unwrap()
            .ensure(1e-7)
            .unwrap();
        check::terminal_residual(&Arrive, &xv, &o)
            .unwrap()
            .ensure(1e-7)
            .unwrap();
        check::stage_cost(&tracking, 0, &xv, &uv, &o)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::terminal_cost(&Arrive, &xv, &o)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
    }
}

/// The swing-up to `theta = pi` by DDP on the exact Hessians and by iLQR on the Gauss-Newton
/// ones (`GaussNewton` over the declared residuals): the same optimum.
#[test]
fn gauss_newton_on_the_declared_residuals_reaches_the_ddp_optimum() {
    const HORIZON: usize = 60;
    let tracking = Track::new(Tracking {
        target: std::f64::consts::PI,
        ..Tracking::default()
    });
    let options = Options {
        max_iterations: 200,
        ..Options::default()
    };
    let x0 = vector![0.0, 0.0];
    let us = vec![SVector::<f64, 1>::new(0.1); HORIZON];
    let exact = Problem::new(&Model, &tracking, &Arrive);
    let mut ddp = Solver::<2, 1>::new(HORIZON);
    let a = ddp
        .solve(Method::Ddp, &exact, &x0, WarmStart::Controls(&us), &options)
        .unwrap();
    let (gn, gnf) = (GaussNewton::new(tracking), GaussNewton::new(Arrive));
    let approx = Problem::new(&Model, &gn, &gnf);
    let mut ilqr = Solver::<2, 1>::new(HORIZON);
    let b = ilqr
        .ilqr(&approx, &x0, WarmStart::Controls(&us), &options)
        .unwrap();
    assert!(a.converged() && b.converged(), "{a:?} {b:?}");
    assert!(
        (a.cost - b.cost).abs() < 1e-6 * a.cost.abs(),
        "{} {}",
        a.cost,
        b.cost
    );
    let end = ddp.states()[HORIZON];
    assert!((end[0].cos() + 1.0).abs() < 0.05, "theta_T = {}", end[0]);
}

/// `gauss_newton` on the emitted diagonal weight (`weight_diagonal`: rows scaled) is `J' W J`
/// with the dense `W`: the same gradient and Hessians, computed here from the residual
/// Jacobians and `weight`.
#[test]
fn gauss_newton_is_the_dense_weights_product() {
    let tracking = Track::new(Tracking {
        target: 2.5,
        w: [2.0, 0.5, 0.25],
    });
    for (x, tau) in POINTS {
        let (xv, uv) = (SVector::from(x), vector![tau]);
        let (mut rx, mut ru) = (SMatrix::<f64, 3, 2>::zeros(), SMatrix::<f64, 3, 1>::zeros());
        let r = StageResidual::residual_jacobians(&tracking, 0, &xv, &uv, &mut rx, &mut ru);
        let w = StageResidual::weight(&tracking, 0);
        let mut d = costate::model::StageDerivatives::<2, 1>::default();
        let value = StageResidual::gauss_newton(&tracking, 0, &xv, &uv, &mut d);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1.0);
        assert!(close(value, 0.5 * r.dot(&(w * r))));
        let pairs = [
            (
                d.lx.as_slice(),
                (rx.transpose() * w * r).as_slice().to_vec(),
            ),
            (
                d.lu.as_slice(),
                (ru.transpose() * w * r).as_slice().to_vec(),
            ),
            (
                d.lxx.as_slice(),
                (rx.transpose() * w * rx).as_slice().to_vec(),
            ),
            (
                d.lux.as_slice(),
                (ru.transpose() * w * rx).as_slice().to_vec(),
            ),
            (
                d.luu.as_slice(),
                (ru.transpose() * w * ru).as_slice().to_vec(),
            ),
        ];
        for (ours, dense) in pairs {
            assert!(
                ours.iter().zip(&dense).all(|(a, b)| close(*a, *b)),
                "{ours:?} vs {dense:?}"
            );
        }
        let mut rfx = SMatrix::<f64, 2, 2>::zeros();
        let rf = TerminalResidual::residual_jacobian(&Arrive, &xv, &mut rfx);
        let wf = TerminalResidual::weight(&Arrive);
        let mut df = costate::model::TerminalDerivatives::<2>::default();
        let value = TerminalResidual::gauss_newton(&Arrive, &xv, &mut df);
        assert!(close(value, 0.5 * rf.dot(&(wf * rf))));
        let dense = rfx.transpose() * wf * rfx;
        assert!(df.lxx.iter().zip(dense.iter()).all(|(a, b)| close(*a, *b)));
        let dense = rfx.transpose() * wf * rf;
        assert!(df.lx.iter().zip(dense.iter()).all(|(a, b)| close(*a, *b)));
    }
}
