//! The model traits and the finite-difference checker, on hand-written implementations: the
//! checker passes correct derivatives, and names the block and entry of a wrong one.

use costate::model::check::{self, Block, CheckError, FdOptions, Input};
use costate::model::{
    Dynamics, LinearDynamics, Parameters, QuadraticCost, QuadraticTerminalCost, StageCost,
    StageDerivatives, StageResidual, TerminalCost, TerminalDerivatives, TerminalResidual,
};
use nalgebra::{SMatrix, SVector, matrix, vector};

mod common;
use common::pendulum::Pendulum;

/// `l = 0.5 r'Wr` with the nonlinear residual `r = [x0 - 1, sin(x1), u0 x0]`.
struct SwingCost {
    w: SVector<f64, 3>,
}

impl SwingCost {
    fn residual_hessian_term(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> StageDerivatives<2, 1> {
        // sum_i (W r)_i d2 r_i: only r_1 = sin(x1) and r_2 = u0 x0 are curved
        let r = self.residual(0, x, u);
        let mut d = StageDerivatives::default();
        d.lxx[(1, 1)] = -self.w[1] * r[1] * x[1].sin();
        d.lux[(0, 0)] = self.w[2] * r[2];
        d
    }
}

impl StageCost<2, 1> for SwingCost {
    fn value(&self, t: usize, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> f64 {
        let r = self.residual(t, x, u);
        0.5 * r.dot(&self.w.component_mul(&r))
    }

    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        d: &mut StageDerivatives<2, 1>,
    ) -> f64 {
        let v = self.gauss_newton(t, x, u, d);
        let curved = self.residual_hessian_term(x, u);
        d.lxx += curved.lxx;
        d.lux += curved.lux;
        v
    }
}

impl StageResidual<2, 1, 3> for SwingCost {
    fn residual(&self, _t: usize, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 3> {
        vector![x[0] - 1.0, x[1].sin(), u[0] * x[0]]
    }

    fn residual_jacobians(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        rx: &mut SMatrix<f64, 3, 2>,
        ru: &mut SMatrix<f64, 3, 1>,
    ) -> SVector<f64, 3> {
        *rx = matrix![1.0, 0.0; 0.0, x[1].cos(); u[0], 0.0];
        *ru = matrix![0.0; 0.0; x[0]];
        self.residual(t, x, u)
    }

    fn weight(&self, _t: usize) -> SMatrix<f64, 3, 3> {
        SMatrix::from_diagonal(&self.w)
    }
}

/// `lf = 0.5 |[x0^2, x0 x1]|^2_W`.
struct Terminal;

impl TerminalCost<2> for Terminal {
    fn value(&self, x: &SVector<f64, 2>) -> f64 {
        let r = self.residual(x);
        0.5 * (2.0 * r[0] * r[0] + 3.0 * r[1] * r[1])
    }

    fn derivatives(&self, x: &SVector<f64, 2>, d: &mut TerminalDerivatives<2>) -> f64 {
        let v = self.gauss_newton(x, d);
        let r = self.residual(x);
        // + sum_i (W r)_i d2 r_i with d2 r_0 = [[2, 0], [0, 0]], d2 r_1 = [[0, 1], [1, 0]]
        d.lxx += matrix![4.0 * r[0], 3.0 * r[1]; 3.0 * r[1], 0.0];
        v
    }
}

impl TerminalResidual<2, 2> for Terminal {
    fn residual(&self, x: &SVector<f64, 2>) -> SVector<f64, 2> {
        vector![x[0] * x[0], x[0] * x[1]]
    }

    fn residual_jacobian(
        &self,
        x: &SVector<f64, 2>,
        rx: &mut SMatrix<f64, 2, 2>,
    ) -> SVector<f64, 2> {
        *rx = matrix![2.0 * x[0], 0.0; x[1], x[0]];
        self.residual(x)
    }

    fn weight(&self) -> SMatrix<f64, 2, 2> {
        matrix![2.0, 0.0; 0.0, 3.0]
    }
}

/// Deterministic points spread over a box (a small LCG, so the test needs no RNG crate).
fn points<const N: usize>(count: usize, seed: u64, half_width: f64) -> Vec<SVector<f64, N>> {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * half_width
    };
    (0..count)
        .map(|_| SVector::from_fn(|_, _| next()))
        .collect()
}

const TOL: f64 = 1e-6;

#[test]
fn correct_hand_written_pendulum_passes_at_100_points() {
    let (m, o) = (Pendulum::new(), FdOptions::default());
    let xs = points::<2>(100, 1, 3.0);
    let us = points::<1>(100, 2, 5.0);
    let ls = points::<2>(100, 3, 2.0);
    let mut worst = 0.0f64;
    for ((x, u), l) in xs.iter().zip(&us).zip(&ls) {
        worst = worst.max(
            check::dynamics(&m, x, u, &o)
                .unwrap()
                .ensure(TOL)
                .unwrap()
                .worst()
                .error,
        );
        worst = worst.max(
            check::second_order(&m, x, u, l, &o)
                .unwrap()
                .ensure(TOL)
                .unwrap()
                .worst()
                .error,
        );
        worst = worst.max(
            check::parameters(&m, x, u, &o)
                .unwrap()
                .ensure(TOL)
                .unwrap()
                .worst()
                .error,
        );
    }
    // central differences of smooth functions are far better than the tolerance
    assert!(worst < 1e-8, "worst error {worst:e}");
}

#[test]
fn a_sign_error_in_fu_is_named_with_its_entry() {
    let m = Pendulum::with_bug(Block::Fu);
    let r = check::dynamics(
        &m,
        &vector![0.4, -1.0],
        &vector![0.2],
        &FdOptions::default(),
    )
    .unwrap();
    assert!(r.blocks[0].error < 1e-8, "fx is right: {r}");
    match r.ensure(TOL) {
        Err(CheckError::Mismatch {
            block,
            row,
            col,
            given,
            differenced,
            ..
        }) => {
            assert_eq!((block, row, col), (Block::Fu, 1, 0));
            assert_eq!(given, -0.05);
            assert!((differenced - 0.05).abs() < 1e-9);
        }
        other => panic!("expected a mismatch in fu, got {other:?}"),
    }
}

#[test]
fn a_wrong_hessian_and_a_wrong_parameter_jacobian_are_caught() {
    let (x, u, l, o) = (
        vector![0.7, 0.1],
        vector![0.0],
        vector![1.0, 2.0],
        FdOptions::default(),
    );
    let e = check::second_order(&Pendulum::with_bug(Block::Hxx), &x, &u, &l, &o)
        .unwrap()
        .ensure(TOL);
    assert!(
        matches!(
            e,
            Err(CheckError::Mismatch {
                block: Block::Hxx,
                row: 0,
                col: 0,
                ..
            })
        ),
        "{e:?}"
    );
    let e = check::parameters(&Pendulum::with_bug(Block::Fp), &x, &u, &o)
        .unwrap()
        .ensure(TOL);
    assert!(
        matches!(
            e,
            Err(CheckError::Mismatch {
                block: Block::Fp,
                row: 1,
                col: 0,
                ..
            })
        ),
        "{e:?}"
    );
    // the message says what is wrong and where
    let msg = e.unwrap_err().to_string();
    assert!(msg.starts_with("dF/dp is wrong at entry (1, 0)"), "{msg}");
}

#[test]
fn residual_costs_exact_and_gauss_newton() {
    let c = SwingCost {
        w: vector![2.0, 0.5, 3.0],
    };
    let o = FdOptions::default();
    for (x, u) in points::<2>(50, 4, 2.0)
        .iter()
        .zip(points::<1>(50, 5, 2.0).iter())
    {
        check::stage_cost(&c, 3, x, u, &o)
            .unwrap()
            .ensure(TOL)
            .unwrap();
        check::stage_residual(&c, 3, x, u, &o)
            .unwrap()
            .ensure(TOL)
            .unwrap();
        // Gauss-Newton drops exactly the curvature of the residual
        let (mut exact, mut gn) = (StageDerivatives::default(), StageDerivatives::default());
        let v1 = c.derivatives(0, x, u, &mut exact);
        let v2 = c.gauss_newton(0, x, u, &mut gn);
        assert_eq!(v1, v2);
        assert_eq!(exact.lx, gn.lx);
        let curved = c.residual_hessian_term(x, u);
        assert!((exact.lxx - gn.lxx - curved.lxx).amax() < 1e-14);
        assert!((exact.lux - gn.lux - curved.lux).amax() < 1e-14);
        // and its Hessian is positive semidefinite
        assert!(gn.luu[(0, 0)] >= 0.0 && gn.lxx.symmetric_eigenvalues().min() >= -1e-12);
    }
    for x in points::<2>(50, 6, 2.0) {
        check::terminal_cost(&Terminal, &x, &o)
            .unwrap()
            .ensure(TOL)
            .unwrap();
        check::terminal_residual(&Terminal, &x, &o)
            .unwrap()
            .ensure(TOL)
            .unwrap();
    }
}

#[test]
fn a_residual_cost_whose_value_is_not_half_rwr_is_caught() {
    struct Inconsistent(SwingCost);
    impl StageCost<2, 1> for Inconsistent {
        fn value(&self, t: usize, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> f64 {
            2.0 * self.0.value(t, x, u) // forgot the 1/2
        }
        fn derivatives(
            &self,
            t: usize,
            x: &SVector<f64, 2>,
            u: &SVector<f64, 1>,
            d: &mut StageDerivatives<2, 1>,
        ) -> f64 {
            self.0.derivatives(t, x, u, d)
        }
    }
    impl StageResidual<2, 1, 3> for Inconsistent {
        fn residual(&self, t: usize, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 3> {
            self.0.residual(t, x, u)
        }
        fn residual_jacobians(
            &self,
            t: usize,
            x: &SVector<f64, 2>,
            u: &SVector<f64, 1>,
            rx: &mut SMatrix<f64, 3, 2>,
            ru: &mut SMatrix<f64, 3, 1>,
        ) -> SVector<f64, 3> {
            self.0.residual_jacobians(t, x, u, rx, ru)
        }
        fn weight(&self, t: usize) -> SMatrix<f64, 3, 3> {
            self.0.weight(t)
        }
    }
    let c = Inconsistent(SwingCost {
        w: vector![1.0, 1.0, 1.0],
    });
    let r = check::stage_residual(
        &c,
        0,
        &vector![0.3, 0.4],
        &vector![1.0],
        &FdOptions::default(),
    )
    .unwrap();
    assert_eq!(r.worst().block, Block::ResidualValue);
    assert!(r.ensure(TOL).is_err());
}

#[test]
fn built_in_linear_and_quadratic_models_pass() {
    let a = matrix![1.0, 0.1, 0.0; 0.0, 1.0, 0.1; 0.2, 0.0, 0.9];
    let b = matrix![0.0, 1.0; 0.5, 0.0; 0.0, 0.3];
    let mut m = LinearDynamics::new(a, b);
    m.c = vector![0.1, -0.2, 0.3];
    let q = matrix![2.0, 0.1, 0.0; 0.1, 1.0, 0.0; 0.0, 0.0, 0.5];
    let r = matrix![1.0, 0.2; 0.2, 3.0];
    let mut cost = QuadraticCost::new(q, r).tracking(vector![1.0, 2.0, 3.0], vector![0.5, -0.5]);
    cost.n = matrix![0.1, 0.0; 0.0, 0.2; 0.3, 0.0];
    let term = QuadraticTerminalCost::new(q * 10.0, vector![1.0, 0.0, 0.0]);
    let o = FdOptions::default();
    for (x, u) in points::<3>(20, 7, 4.0).iter().zip(&points::<2>(20, 8, 4.0)) {
        check::dynamics(&m, x, u, &o).unwrap().ensure(1e-9).unwrap();
        check::second_order(&m, x, u, &vector![1.0, 2.0, 3.0], &o)
            .unwrap()
            .ensure(1e-9)
            .unwrap();
        check::stage_cost(&cost, 0, x, u, &o)
            .unwrap()
            .ensure(1e-8)
            .unwrap();
        check::terminal_cost(&term, x, &o)
            .unwrap()
            .ensure(1e-8)
            .unwrap();
        // the cost equals its definition
        let (dx, du) = (x - cost.x_ref, u - cost.u_ref);
        let by_hand = 0.5 * (dx.transpose() * q * dx)[0]
            + (dx.transpose() * cost.n * du)[0]
            + 0.5 * (du.transpose() * r * du)[0];
        assert!((cost.value(0, x, u) - by_hand).abs() < 1e-12 * by_hand.abs().max(1.0));
        // `derivatives` returns the value too (from the gradient, to rounding)
        let mut sd = StageDerivatives::default();
        let v = cost.derivatives(0, x, u, &mut sd);
        assert!(
            (v - by_hand).abs() < 1e-12 * by_hand.abs().max(1.0),
            "{v} vs {by_hand}"
        );
        let mut d = TerminalDerivatives::default();
        assert_eq!(term.derivatives(x, &mut d), term.value(x));
    }
}

#[test]
fn non_finite_input_and_output_are_reported_not_passed() {
    let o = FdOptions::default();
    let e = check::dynamics(&Pendulum::new(), &vector![f64::NAN, 0.0], &vector![0.0], &o);
    assert_eq!(e, Err(CheckError::NonFiniteInput { what: Input::State }));
    assert_eq!(
        e.unwrap_err().to_string(),
        "non-finite input: x has a NaN or infinite entry"
    );
    let e = check::stage_cost(
        &SwingCost {
            w: vector![1.0, 1.0, 1.0],
        },
        0,
        &vector![0.0, 0.0],
        &vector![f64::INFINITY],
        &o,
    );
    assert_eq!(
        e.unwrap_err(),
        CheckError::NonFiniteInput {
            what: Input::Control
        }
    );

    /// `x+ = sqrt(x)`: not defined below zero.
    struct Root;
    impl Dynamics<1, 1> for Root {
        fn step(&self, x: &SVector<f64, 1>, u: &SVector<f64, 1>) -> SVector<f64, 1> {
            vector![x[0].sqrt() + u[0]]
        }
        fn linearize(
            &self,
            x: &SVector<f64, 1>,
            u: &SVector<f64, 1>,
            fx: &mut SMatrix<f64, 1, 1>,
            fu: &mut SMatrix<f64, 1, 1>,
        ) -> SVector<f64, 1> {
            fx[(0, 0)] = 0.5 / x[0].sqrt();
            fu[(0, 0)] = 1.0;
            self.step(x, u)
        }
    }
    let r = check::dynamics(&Root, &vector![-1.0], &vector![0.0], &o).unwrap();
    assert_eq!(r.blocks[0].error, f64::INFINITY);
    assert!(r.ensure(1.0).is_err());
    // names default to repeated placeholders, and are the declared ones where given
    assert_eq!(<Root as Dynamics<1, 1>>::STATE_NAMES, ["x"]);
    assert_eq!(
        <Pendulum as Dynamics<2, 1>>::STATE_NAMES,
        ["theta", "omega"]
    );
    assert_eq!(
        <Pendulum as Parameters<2>>::PARAMETER_NAMES,
        ["g_over_l", "damping"]
    );
}

/// A step whose `d2/du2` is `O(dt^2)` and weak against its `O(dt)` control gradient, as in an
/// RK step of a mechanical model: `x+ = [x0 + dt x1, x1 + dt u + c dt^2 u^3]`, `c = 1e-4`.
struct WeakCurvature {
    dt: f64,
}

impl WeakCurvature {
    const C: f64 = 1e-4;
}

impl Dynamics<2, 1> for WeakCurvature {
    fn step(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
        let h = self.dt;
        vector![
            x[0] + h * x[1],
            x[1] + h * u[0] + Self::C * h * h * u[0].powi(3)
        ]
    }

    fn linearize(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        fx: &mut SMatrix<f64, 2, 2>,
        fu: &mut SMatrix<f64, 2, 1>,
    ) -> SVector<f64, 2> {
        let h = self.dt;
        *fx = matrix![1.0, h; 0.0, 1.0];
        *fu = matrix![0.0; h + 3.0 * Self::C * h * h * u[0] * u[0]];
        self.step(x, u)
    }
}

impl costate::model::SecondOrderDynamics<2, 1> for WeakCurvature {
    fn lambda_hessian(
        &self,
        _x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        lambda: &SVector<f64, 2>,
        hxx: &mut SMatrix<f64, 2, 2>,
        hux: &mut SMatrix<f64, 1, 2>,
        huu: &mut SMatrix<f64, 1, 1>,
    ) {
        *hxx = SMatrix::zeros();
        *hux = SMatrix::zeros();
        *huu = matrix![6.0 * Self::C * self.dt * self.dt * u[0] * lambda[1]];
    }
}

/// The checker's floor keeps the rounding of a small second-derivative block (1e-8 against
/// the 1e-2 it is differenced from) near `eps / (step floor)`: with the default floor the
/// correct `huu` passes 1e-7 at every point, where the earlier floor of 1e-4 let its rounding
/// reach past it.
#[test]
fn a_weak_second_derivative_block_is_checked_to_the_usual_tolerance() {
    let m = WeakCurvature { dt: 0.01 };
    let worst = |opts: &FdOptions| {
        let mut worst: f64 = 0.0;
        for i in 0..400 {
            let s = i as f64;
            let x = vector![(0.37 * s).sin(), (0.91 * s).cos()];
            let u = vector![3.0 * (1.3 * s).sin()];
            let lambda = vector![(2.1 * s).cos(), 1.0 + (0.7 * s).sin()];
            let r = check::second_order(&m, &x, &u, &lambda, opts).unwrap();
            worst = worst.max(r.worst().error);
        }
        worst
    };
    let default = worst(&FdOptions::default());
    let earlier = worst(&FdOptions {
        floor: 1e-4,
        ..FdOptions::default()
    });
    assert!(default < 1e-7, "{default:e}");
    assert!(earlier > 1e-7, "{earlier:e}");
}
