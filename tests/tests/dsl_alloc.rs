//! Calling every trait method the macro generated allocates nothing, under allocation-counter's
//! counting global allocator (it counts per thread).

use costate::model::{
    Dynamics, Parameters, ParametricDynamics, SecondOrderDynamics, StageCost, StageDerivatives,
    TerminalCost, TerminalDerivatives,
};
use costate::nalgebra::{SMatrix, SVector};
use costate_tests::{cartpole, lagrangian_pendulum, pendulum, unicycle};

#[test]
fn generated_hjb_trait_methods_allocate_nothing() {
    use costate::hjb::basis::Basis;
    use costate::hjb::{ControlAffine, ControlAffineJacobians};
    use costate_tests::quadrotor_affine::{Attitude, QuadrotorAffine};
    let m = QuadrotorAffine::default();
    let x = SVector::<f64, 6>::new(0.1, 0.2, 0.3, -0.4, 0.5, 0.6);
    let u = SVector::<f64, 2>::new(2.0, 2.5);
    let (mut phi, mut grad) = ([0.0; 3], [SVector::<f64, 6>::zeros(); 3]);
    let mut sink = 0.0;
    let info = allocation_counter::measure(|| {
        sink += m.f(&x)[4] + m.g(&x)[(5, 0)] + m.state_cost(&x);
        sink += m.drift_jacobian(&x)[(0, 3)] + m.gain_jacobians(&x)[1][(3, 2)];
        sink += m.linearize(&x, &u).0[(3, 2)];
        Attitude.eval(&x, &mut phi, &mut grad);
    });
    assert!(sink.is_finite() && phi[0] > 0.0 && grad[1][3] == 0.3);
    assert_eq!(info.count_total, 0, "generated hjb trait methods allocated");
}

#[test]
fn generated_trait_methods_allocate_nothing() {
    let m = cartpole::Cartpole::default();
    let (running, terminal) = (cartpole::Running::default(), cartpole::Terminal::default());
    let (x, u, lam) = (
        SVector::<f64, 4>::new(0.1, 2.9, -0.3, 0.4),
        SVector::<f64, 1>::new(1.5),
        SVector::<f64, 4>::new(0.2, -0.1, 0.7, 1.0),
    );
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
    let mut fp = SMatrix::<f64, 4, 3>::zeros();
    let mut ds = StageDerivatives::<4, 1>::default();
    let mut dt = TerminalDerivatives::<4>::default();
    let mut p = pendulum::Pendulum::default();
    let mut dsp = StageDerivatives::<2, 1>::default();
    let mut du = StageDerivatives::<3, 2>::default();
    let w = unicycle::Running::default();
    let (mut lfx, mut lfu) = (SMatrix::<f64, 2, 2>::zeros(), SMatrix::<f64, 2, 1>::zeros());
    let (mut lhxx, mut lhux, mut lhuu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
    let mut lfp = SMatrix::<f64, 2, 3>::zeros();
    let llam = SVector::<f64, 2>::new(0.4, -0.9);

    let mut sink = 0.0;
    let info = allocation_counter::measure(|| {
        sink += m.step(&x, &u)[0];
        sink += m.linearize(&x, &u, &mut fx, &mut fu)[0];
        m.lambda_hessian(&x, &u, &lam, &mut hxx, &mut hux, &mut huu);
        m.parameter_jacobian(&x, &u, &mut fp);
        sink += m.parameters()[0];
        sink += StageCost::value(&running, 0, &x, &u)
            + StageCost::derivatives(&running, 0, &x, &u, &mut ds);
        sink +=
            TerminalCost::value(&terminal, &x) + TerminalCost::derivatives(&terminal, &x, &mut dt);
        let q = p.parameters();
        p.set_parameters(&q);
        let (xp, up) = (
            SVector::<f64, 2>::new(0.3, -1.0),
            SVector::<f64, 1>::new(0.2),
        );
        sink += p.step(&xp, &up)[0];
        sink += pendulum::Effort.derivatives(0, &xp, &up, &mut dsp);
        let (xu, uu) = (
            SVector::<f64, 3>::new(1.0, -1.0, 0.5),
            SVector::<f64, 2>::new(0.3, 0.1),
        );
        sink += unicycle::Model.step(&xu, &uu)[0];
        sink += StageCost::derivatives(&w, 0, &xu, &uu, &mut du);
        // a model by its Lagrangian: the same kernels, and the derived plain `rate`
        let lp = lagrangian_pendulum::Pendulum::default();
        sink += lp.linearize(&xp, &up, &mut lfx, &mut lfu)[0];
        lp.lambda_hessian(&xp, &up, &llam, &mut lhxx, &mut lhux, &mut lhuu);
        lp.parameter_jacobian(&xp, &up, &mut lfp);
        let (ls, lc) = (
            lagrangian_pendulum::State::from_vector(&xp),
            lagrangian_pendulum::Control::from_vector(&up),
        );
        sink += lagrangian_pendulum::rate(&ls, &lc, &lp).omega;
    });

    assert!(sink.is_finite() && fx[(0, 0)] == 1.0 && hxx == hxx.transpose());
    assert_eq!(info.count_total, 0, "generated trait methods allocated");
}

/// The same in stage mode (`derivatives = stages`): the ODE's kernels and the runtime
/// integrator's sensitivities allocate nothing either.
#[test]
fn stage_mode_trait_methods_allocate_nothing() {
    use costate_tests::modes::cartpole_stages;
    let m = cartpole_stages::Cartpole::default();
    let (x, u, lam) = (
        SVector::<f64, 4>::new(0.1, 2.9, -0.3, 0.4),
        SVector::<f64, 1>::new(1.5),
        SVector::<f64, 4>::new(0.2, -0.1, 0.7, 1.0),
    );
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
    let mut fp = SMatrix::<f64, 4, 3>::zeros();
    let mut sink = 0.0;
    let info = allocation_counter::measure(|| {
        sink += m.step(&x, &u)[0];
        sink += m.linearize(&x, &u, &mut fx, &mut fu)[0];
        m.lambda_hessian(&x, &u, &lam, &mut hxx, &mut hux, &mut huu);
        m.parameter_jacobian(&x, &u, &mut fp);
        sink += m.parameters()[0];
    });
    assert!(sink.is_finite() && hxx == hxx.transpose() && fp.iter().all(|v| v.is_finite()));
    assert_eq!(info.count_total, 0, "stage-mode trait methods allocated");
}
