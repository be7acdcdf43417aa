//! iLQR / DDP / FDDP on hand-written models: the linear-quadratic optimum of `lqr::finite`
//! in one step, a pendulum swing-up (derivatives checked by finite differences first), gaps
//! closing from an infeasible warm start, control bounds, bad input, and an allocation-free
//! solve.

use costate::ddp::{DdpError, Fixed, IterationLog, Options, Problem, Solver, Status, WarmStart};
use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate::model::check::{self, FdOptions};
use costate::model::{
    Dynamics, LinearDynamics, QuadraticCost, QuadraticTerminalCost, SecondOrderDynamics, StageCost,
    StageDerivatives, TerminalCost,
};
use nalgebra::{SMatrix, SVector, matrix, vector};

mod common;
use common::pendulum::Pendulum;

/// The shared hand-written pendulum with light damping (theta = 0 hangs down).
const PENDULUM: Pendulum = Pendulum {
    b: 0.1,
    ..Pendulum::new()
};

/// A model whose step turns NaN beyond |theta| > 1 (a square root of a negative number).
struct Fragile;

impl Dynamics<2, 1> for Fragile {
    fn step(&self, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
        vector![
            x[0] + 0.1 * x[1],
            x[1] + 0.1 * u[0] + (1.0 - x[0].abs()).sqrt()
        ]
    }
    fn linearize(
        &self,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        fx: &mut SMatrix<f64, 2, 2>,
        fu: &mut SMatrix<f64, 2, 1>,
    ) -> SVector<f64, 2> {
        let s = -0.5 * x[0].signum() / (1.0 - x[0].abs()).sqrt();
        *fx = matrix![1.0, 0.1; s, 1.0];
        *fu = matrix![0.0; 0.1];
        self.step(x, u)
    }
}

const T: usize = 100;
const TARGET: SVector<f64, 2> = SVector::<f64, 2>::new(std::f64::consts::PI, 0.0);

fn swing_up() -> (QuadraticCost<2, 1>, QuadraticTerminalCost<2>) {
    let cost = QuadraticCost::new(matrix![0.01, 0.0; 0.0, 0.01], matrix![0.1])
        .tracking(TARGET, SVector::zeros());
    let term = QuadraticTerminalCost::new(matrix![100.0, 0.0; 0.0, 10.0], TARGET);
    (cost, term)
}

fn total_cost<const NX: usize, const NU: usize>(
    m: &impl Dynamics<NX, NU>,
    cost: &impl StageCost<NX, NU>,
    term: &impl TerminalCost<NX>,
    x0: SVector<f64, NX>,
    us: &[SVector<f64, NU>],
) -> f64 {
    let mut x = x0;
    let mut c = 0.0;
    for (t, u) in us.iter().enumerate() {
        c += cost.value(t, &x, u);
        x = m.step(&x, u);
    }
    c + term.value(&x)
}

#[test]
fn hand_written_pendulum_derivatives_agree_with_differences() {
    let o = FdOptions::default();
    for (x, u, l) in [
        (vector![0.4, -1.2], vector![0.7], vector![1.5, -2.0]),
        (vector![2.9, 3.0], vector![-1.0], vector![-0.3, 4.0]),
    ] {
        check::dynamics(&PENDULUM, &x, &u, &o)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::second_order(&PENDULUM, &x, &u, &l, &o)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
    }
    let (cost, term) = swing_up();
    let (x, u) = (vector![0.4, -1.2], vector![0.7]);
    check::stage_cost(&cost, 3, &x, &u, &o)
        .unwrap()
        .ensure(1e-6)
        .unwrap();
    check::terminal_cost(&term, &x, &o)
        .unwrap()
        .ensure(1e-6)
        .unwrap();
}

/// A 4-state, 2-input LQ problem with an affine term, cross weights and references.
fn lq_problem() -> (
    LinearDynamics<4, 2>,
    QuadraticCost<4, 2>,
    QuadraticTerminalCost<4>,
) {
    let a = matrix![
        1.0, 0.1, 0.0, 0.02;
        -0.2, 0.95, 0.1, 0.0;
        0.0, 0.05, 1.02, 0.1;
        0.1, 0.0, -0.1, 0.9
    ];
    let b = matrix![0.0, 0.1; 0.1, 0.0; 0.05, 0.02; 0.0, 0.1];
    let mut m = LinearDynamics::new(a, b);
    m.c = vector![0.01, -0.02, 0.0, 0.03];
    let q = matrix![
        2.0, 0.3, 0.0, 0.0;
        0.3, 1.0, 0.1, 0.0;
        0.0, 0.1, 1.5, 0.2;
        0.0, 0.0, 0.2, 0.5
    ];
    let mut cost = QuadraticCost::new(q, matrix![0.5, 0.1; 0.1, 0.3])
        .tracking(vector![1.0, 0.0, -0.5, 0.2], vector![0.1, -0.2]);
    cost.n = matrix![0.05, 0.0; 0.0, 0.02; 0.01, 0.0; 0.0, -0.03];
    let term = QuadraticTerminalCost::new(q * 5.0, vector![0.5, 0.5, 0.0, 0.0]);
    (m, cost, term)
}

#[test]
fn ilqr_and_ddp_reach_the_lqr_optimum_in_one_iteration() {
    let (m, cost, term) = lq_problem();
    let x0 = vector![0.5, -1.0, 2.0, 0.0];
    let n = 60;
    // the same problem in lqr::finite's form (constants dropped)
    let stage = Stage {
        a: m.a,
        b: m.b,
        f: m.c,
        cxx: cost.q,
        cxu: cost.n,
        cuu: cost.r,
        cx: -(cost.q * cost.x_ref + cost.n * cost.u_ref),
        cu: -(cost.r * cost.u_ref + cost.n.transpose() * cost.x_ref),
    };
    let mut lqr = FiniteHorizonLqr::<4, 2>::new(n);
    let stages = vec![stage; n];
    lqr.backward(&stages, &Terminal::tracking(term.q, &term.x_ref))
        .unwrap();
    let mut xs = vec![SVector::zeros(); n + 1];
    let mut us = vec![SVector::zeros(); n];
    lqr.rollout(
        &stages,
        &Terminal::tracking(term.q, &term.x_ref),
        &x0,
        &mut xs,
        &mut us,
    )
    .unwrap();
    let reference = total_cost(&m, &cost, &term, x0, &us);

    let warm = vec![vector![1.0, -1.0]; n];
    let problem = Problem::new(&m, &cost, &term);
    for second_order in [false, true] {
        let mut solver = Solver::<4, 2>::new(n);
        let sol = if second_order {
            solver.ddp(
                &problem,
                &x0,
                WarmStart::Controls(&warm),
                &Options::default(),
            )
        } else {
            solver.ilqr(
                &problem,
                &x0,
                WarmStart::Controls(&warm),
                &Options::default(),
            )
        }
        .unwrap();
        assert_eq!(sol.status, Status::Converged, "{sol:?}");
        assert_eq!(sol.iterations, 1);
        assert!(
            (sol.cost - reference).abs() <= 1e-10 * reference.abs(),
            "{sol:?} {reference}"
        );
        for (u, r) in solver.controls().iter().zip(&us) {
            assert!((u - r).amax() < 1e-10, "{u} vs {r}");
        }
        for (k, r) in solver.gains().iter().zip(lqr.gains()) {
            assert!((k - r).amax() < 1e-10);
        }
    }
}

fn solve_swing_up(second_order: bool, options: &Options) -> (Solver<2, 1>, costate::ddp::Solution) {
    let (cost, term) = swing_up();
    let problem = Problem::new(&PENDULUM, &cost, &term);
    let mut solver = Solver::<2, 1>::new(T);
    let warm = vec![SVector::zeros(); T];
    let x0 = SVector::zeros();
    let sol = if second_order {
        solver.ddp(&problem, &x0, WarmStart::Controls(&warm), options)
    } else {
        solver.ilqr(&problem, &x0, WarmStart::Controls(&warm), options)
    }
    .unwrap();
    (solver, sol)
}

#[test]
fn pendulum_swing_up_converges_with_ilqr_and_ddp() {
    let options = Options {
        log: true,
        ..Options::default()
    };
    let (ilqr, si) = solve_swing_up(false, &options);
    let (ddp, sd) = solve_swing_up(true, &options);
    println!("{}", IterationLog::HEADER);
    for l in ddp.log() {
        println!("{l}");
    }
    println!("iLQR {si:?}\nDDP  {sd:?}");
    for (s, sol) in [(&ilqr, &si), (&ddp, &sd)] {
        assert_eq!(sol.status, Status::Converged, "{sol:?}");
        let xf = s.states()[T];
        assert!((xf - TARGET).amax() < 0.1, "final state {xf}");
        assert_eq!(s.log().len(), sol.iterations.max(s.log().len()));
    }
    // the same local optimum
    assert!(
        (si.cost - sd.cost).abs() < 1e-6 * sd.cost,
        "{} vs {}",
        si.cost,
        sd.cost
    );
    assert!(
        sd.iterations <= si.iterations,
        "DDP {} vs iLQR {}",
        sd.iterations,
        si.iterations
    );
}

/// The profile counts what the solve did: one derivative pass per iteration plus the final
/// check, a backward pass per iteration plus one per regularisation increase, and one rollout
/// per step length the line search tried (`1, 1/2, ..` down to the accepted one, all 14 down
/// to `min_step` when none was); the phase times add up to no more than the total.
#[test]
fn the_profile_counts_the_phases_of_a_solve() {
    let options = Options {
        log: true,
        ..Options::default()
    };
    for second_order in [false, true] {
        let (solver, sol) = solve_swing_up(second_order, &options);
        assert!(sol.converged());
        let p = *solver.profile();
        let log = solver.log();
        assert_eq!(p.derivative_passes, log.len() + 1, "{p:?}");
        assert!(p.backward_passes >= p.derivative_passes, "{p:?}");
        let ls = options.line_search;
        let tries = |alpha: f64| (alpha.ln() / ls.shrink.ln()).round() as usize + 1;
        let rollouts: usize = log
            .iter()
            .map(|l| {
                if l.step > 0.0 {
                    tries(l.step)
                } else {
                    (ls.min_step.ln() / ls.shrink.ln()).floor() as usize + 1
                }
            })
            .sum();
        assert_eq!(p.rollouts, rollouts, "{p:?}");
        assert!(p.derivatives > std::time::Duration::ZERO);
        assert!(p.backward > std::time::Duration::ZERO);
        assert!(p.forward > std::time::Duration::ZERO);
        assert!(p.derivatives + p.backward + p.forward <= p.total, "{p:?}");
        assert_eq!(p.other(), p.total - p.derivatives - p.backward - p.forward);
    }
}

#[test]
fn fddp_from_an_infeasible_warm_start_reaches_the_rollout_optimum() {
    let (cost, term) = swing_up();
    let problem = Problem::new(&PENDULUM, &cost, &term);
    let x0 = SVector::zeros();
    let (_, from_rollout) = solve_swing_up(true, &Options::default());
    // the rollout of the zero controls stays at x0 = 0; these states bulge away from it, so
    // every knot has a gap (a warm start far from it, such as the straight line to the
    // target, can lead to another local optimum of this non-convex problem)
    let xs: Vec<_> = (0..=T)
        .map(|t| {
            vector![
                0.5 * (std::f64::consts::PI * t as f64 / T as f64).sin(),
                0.0
            ]
        })
        .collect();
    let us = vec![SVector::zeros(); T];
    for second_order in [true, false] {
        let mut solver = Solver::<2, 1>::new(T);
        let options = Options {
            log: true,
            ..Options::default()
        };
        let warm = WarmStart::Trajectory {
            states: &xs,
            controls: &us,
        };
        let sol = if second_order {
            solver.ddp(&problem, &x0, warm, &options)
        } else {
            solver.ilqr(&problem, &x0, warm, &options)
        }
        .unwrap();
        assert_eq!(sol.status, Status::Converged, "{sol:?}");
        let first_gap = solver.log()[0].max_gap;
        println!("second order {second_order}: {sol:?}, gap after iteration 1: {first_gap}");
        assert_eq!(sol.max_gap, 0.0);
        // a rollout now: the final states are the dynamics' own
        let mut x = x0;
        for (t, u) in solver.controls().iter().enumerate() {
            assert!((solver.states()[t] - x).amax() < 1e-9);
            x = PENDULUM.step(&x, u);
        }
        assert!(
            (sol.cost - from_rollout.cost).abs() < 1e-6 * from_rollout.cost,
            "{} vs {}",
            sol.cost,
            from_rollout.cost
        );
    }
}

#[test]
fn fddp_on_a_linear_quadratic_problem_closes_every_gap_in_one_step() {
    let (m, cost, term) = lq_problem();
    let x0 = vector![0.5, -1.0, 2.0, 0.0];
    let n = 40;
    let us0 = vec![SVector::zeros(); n];
    let mut rollout = Solver::<4, 2>::new(n);
    let problem = Problem::new(&m, &cost, &term);
    let reference = rollout
        .ilqr(
            &problem,
            &x0,
            WarmStart::Controls(&us0),
            &Options::default(),
        )
        .unwrap();
    let xs: Vec<_> = (0..=n)
        .map(|t| vector![t as f64, -1.0, 0.5 * t as f64, 3.0])
        .collect();
    let us = vec![vector![2.0, -3.0]; n];
    let mut solver = Solver::<4, 2>::new(n);
    let warm = WarmStart::Trajectory {
        states: &xs,
        controls: &us,
    };
    let options = Options {
        log: true,
        ..Options::default()
    };
    let sol = solver.ddp(&problem, &x0, warm, &options).unwrap();
    assert_eq!(sol.status, Status::Converged, "{sol:?}");
    assert_eq!(sol.iterations, 1);
    // the quadratic model is exact here, so the expected reduction of the full step (which
    // closes the gaps) is the cost of the infeasible start less the optimum, gap terms and all
    let start: f64 =
        (0..n).map(|t| cost.value(t, &xs[t], &us[t])).sum::<f64>() + term.value(&xs[n]);
    let expected = solver.log()[0].expected_reduction;
    assert!(
        (expected - (start - reference.cost)).abs() <= 1e-9 * start,
        "expected {expected}, actual {}",
        start - reference.cost
    );
    assert!((sol.cost - reference.cost).abs() <= 1e-10 * reference.cost.abs());
    for (u, r) in solver.controls().iter().zip(rollout.controls()) {
        assert!((u - r).amax() < 1e-9, "{u} vs {r}");
    }
}

#[test]
fn torque_limited_swing_up_never_violates_the_bounds() {
    let (cost, term) = swing_up();
    let limit = 2.0;
    let problem =
        Problem::new(&PENDULUM, &cost, &term).with_bounds(vector![-limit], vector![limit]);
    let x0 = SVector::zeros();
    let warm = vec![vector![5.0]; T]; // outside the box: projected
    for second_order in [false, true] {
        let mut solver = Solver::<2, 1>::new(T);
        let options = Options {
            log: true,
            ..Options::default()
        };
        let sol = if second_order {
            solver.ddp(&problem, &x0, WarmStart::Controls(&warm), &options)
        } else {
            solver.ilqr(&problem, &x0, WarmStart::Controls(&warm), &options)
        }
        .unwrap();
        println!("second order {second_order}: {sol:?}");
        assert_eq!(sol.status, Status::Converged, "{sol:?}");
        assert!(solver.controls().iter().all(|u| u[0].abs() <= limit));
        assert!(sol.clamped > 0, "the limit is active somewhere");
        let clamped_knots = solver.clamped().iter().filter(|c| c[0]).count();
        assert_eq!(clamped_knots, sol.clamped);
        for (u, c) in solver.controls().iter().zip(solver.clamped()) {
            if c[0] {
                assert_eq!(u[0].abs(), limit);
            }
        }
        assert!(
            (solver.states()[T] - TARGET).amax() < 0.1,
            "{}",
            solver.states()[T]
        );
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let (cost, term) = swing_up();
    let problem = Problem::new(&PENDULUM, &cost, &term);
    let o = Options::default();
    let us = vec![SVector::<f64, 1>::zeros(); T];
    let x0 = SVector::<f64, 2>::zeros();
    let mut s = Solver::<2, 1>::new(T);
    assert_eq!(
        Solver::<2, 1>::new(0).ilqr(&problem, &x0, WarmStart::Controls(&[]), &o),
        Err(DdpError::EmptyHorizon)
    );
    assert_eq!(
        s.ilqr(&problem, &x0, WarmStart::Controls(&us[1..]), &o),
        Err(DdpError::LengthMismatch {
            what: costate::ddp::Argument::Controls,
            expected: T,
            got: T - 1
        })
    );
    let xs = vec![x0; T];
    assert_eq!(
        s.ilqr(
            &problem,
            &x0,
            WarmStart::Trajectory {
                states: &xs,
                controls: &us
            },
            &o
        ),
        Err(DdpError::LengthMismatch {
            what: costate::ddp::Argument::States,
            expected: T + 1,
            got: T
        })
    );
    assert_eq!(
        s.ilqr(
            &problem,
            &vector![0.0, f64::NAN],
            WarmStart::Controls(&us),
            &o
        ),
        Err(DdpError::NonFinite {
            what: costate::ddp::Argument::InitialState,
            knot: 0,
            index: 1
        })
    );
    let mut bad = us.clone();
    bad[7] = vector![f64::INFINITY];
    assert_eq!(
        s.ddp(&problem, &x0, WarmStart::Controls(&bad), &o),
        Err(DdpError::NonFinite {
            what: costate::ddp::Argument::Controls,
            knot: 7,
            index: 0
        })
    );
    let mut xs = vec![x0; T + 1];
    xs[3][0] = f64::NAN;
    assert_eq!(
        s.ilqr(
            &problem,
            &x0,
            WarmStart::Trajectory {
                states: &xs,
                controls: &us
            },
            &o
        ),
        Err(DdpError::NonFinite {
            what: costate::ddp::Argument::States,
            knot: 3,
            index: 0
        })
    );
    let inverted = problem.with_bounds(vector![1.0], vector![-1.0]);
    assert!(matches!(
        s.ilqr(&inverted, &x0, WarmStart::Controls(&us), &o),
        Err(DdpError::InvertedBounds { index: 0, .. })
    ));
    let nan_bound = problem.with_bounds(vector![f64::NAN], vector![1.0]);
    assert!(matches!(
        s.ilqr(&nan_bound, &x0, WarmStart::Controls(&us), &o),
        Err(DdpError::NonFinite {
            what: costate::ddp::Argument::ControlBounds,
            ..
        })
    ));
    let bad_options = Options {
        gradient_tolerance: f64::NAN,
        ..o
    };
    assert!(matches!(
        s.ilqr(&problem, &x0, WarmStart::Controls(&us), &bad_options),
        Err(DdpError::InvalidOption { .. })
    ));
    // a model that returns NaN: a status, not a panic
    let fragile = Problem::new(&Fragile, &cost, &term);
    let sol = s
        .ilqr(&fragile, &vector![2.0, 0.0], WarmStart::Controls(&us), &o)
        .unwrap();
    assert!(
        matches!(
            sol.status,
            Status::NonFinite {
                what: costate::ddp::Quantity::Dynamics,
                knot: 0
            }
        ),
        "{sol:?}"
    );
}

#[test]
fn a_solve_allocates_nothing() {
    let (cost, term) = swing_up();
    let limited = Problem::new(&PENDULUM, &cost, &term).with_bounds(vector![-2.0], vector![2.0]);
    let free = Problem::new(&PENDULUM, &cost, &term);
    let us = vec![SVector::<f64, 1>::zeros(); T];
    let xs: Vec<_> = (0..=T).map(|t| TARGET * (t as f64 / T as f64)).collect();
    let x0 = SVector::<f64, 2>::zeros();
    let o = Options::default();
    let mut s = Solver::<2, 1>::new(T);
    let mut iterations = 0;
    let info = allocation_counter::measure(|| {
        iterations += s
            .ilqr(&free, &x0, WarmStart::Controls(&us), &o)
            .unwrap()
            .iterations;
        iterations += s
            .ddp(&limited, &x0, WarmStart::Controls(&us), &o)
            .unwrap()
            .iterations;
        let warm = WarmStart::Trajectory {
            states: &xs,
            controls: &us,
        };
        iterations += s.ddp(&free, &x0, warm, &o).unwrap().iterations;
    });
    assert!(iterations > 10);
    assert_eq!(info.count_total, 0, "{info:?}");
}

#[test]
fn the_log_line_has_every_column() {
    let (solver, _) = solve_swing_up(
        true,
        &Options {
            log: true,
            ..Options::default()
        },
    );
    let line = solver.log()[0].to_string();
    assert_eq!(
        line.split_whitespace().count(),
        IterationLog::HEADER.split_whitespace().count() - 1
    );
    assert!(line.trim_start().starts_with('1'));
}

#[test]
fn steps_below_the_cost_rounding_are_not_a_divergence() {
    // at the LQ optimum every further step predicts a change far below the rounding of the
    // cost; with a gradient tolerance no step can meet, the solve must run to its iteration
    // limit at the optimum, not escalate the regularisation to "diverged"
    let (m, cost, term) = lq_problem();
    let x0 = vector![0.5, -1.0, 2.0, 0.0];
    let warm = vec![SVector::zeros(); 60];
    let options = Options {
        gradient_tolerance: 0.0,
        max_iterations: 100,
        ..Options::default()
    };
    let mut solver = Solver::<4, 2>::new(60);
    let problem = Problem::new(&m, &cost, &term);
    let sol = solver
        .ddp(&problem, &x0, WarmStart::Controls(&warm), &options)
        .unwrap();
    assert_eq!(sol.status, Status::IterationLimit, "{sol:?}");
    let exact = solver
        .ddp(
            &problem,
            &x0,
            WarmStart::Controls(&warm),
            &Options::default(),
        )
        .unwrap();
    assert!((sol.cost - exact.cost).abs() <= 1e-12 * exact.cost.abs());
}

#[test]
fn fixed_storage_solves_as_the_heap_does() {
    // the bounded swing-up, many iterations with rejected steps and clamped controls: the
    // inline workspace runs the same code on the same numbers, so every result is equal
    let (cost, term) = swing_up();
    let problem = Problem::new(&PENDULUM, &cost, &term).with_bounds(vector![-2.0], vector![2.0]);
    let options = Options {
        log: true,
        ..Options::default()
    };
    let warm = [SVector::zeros(); T];
    let x0 = SVector::zeros();
    let mut heap = Solver::<2, 1>::new(T);
    let mut fixed = Solver::<2, 1, Fixed<{ T + 1 }>>::fixed();
    assert_eq!(fixed.horizon(), T);
    let a = heap.ddp(&problem, &x0, WarmStart::Controls(&warm), &options);
    let b = fixed.ddp(&problem, &x0, WarmStart::Controls(&warm), &options);
    assert_eq!(a, b);
    let a = a.unwrap();
    assert!(a.converged() && a.iterations > 5 && a.clamped > 0, "{a:?}");
    assert_eq!(heap.states(), fixed.states());
    assert_eq!(heap.controls(), fixed.controls());
    assert_eq!(heap.gains(), fixed.gains());
    assert_eq!(heap.clamped(), fixed.clamped());
    assert_eq!(heap.value_hessians(), fixed.value_hessians());
    // the fixed log keeps the last iteration of the heap's full log
    assert_eq!(fixed.log(), &heap.log()[heap.log().len() - 1..]);
    // the lengths are checked as for the heap: a warm start of T + 1 controls is refused
    let long = [SVector::zeros(); T + 1];
    assert!(matches!(
        fixed.ilqr(&problem, &x0, WarmStart::Controls(&long), &options),
        Err(DdpError::LengthMismatch {
            expected: T,
            got: 101,
            ..
        })
    ));
    // one knot holds no control
    let mut empty = Solver::<2, 1, Fixed<1>>::fixed();
    assert_eq!(
        empty.ilqr(&problem, &x0, WarmStart::Controls(&[]), &options),
        Err(DdpError::EmptyHorizon)
    );
}

/// Dynamics that hide their constant Jacobians: the trait's default (`false`), so the solver
/// linearizes at every knot.
struct PerKnotDynamics<M>(M);

impl<M: Dynamics<NX, NU>, const NX: usize, const NU: usize> Dynamics<NX, NU>
    for PerKnotDynamics<M>
{
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        self.0.step(x, u)
    }
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        fx: &mut SMatrix<f64, NX, NX>,
        fu: &mut SMatrix<f64, NX, NU>,
    ) -> SVector<f64, NX> {
        self.0.linearize(x, u, fx, fu)
    }
}

impl<M: SecondOrderDynamics<NX, NU>, const NX: usize, const NU: usize> SecondOrderDynamics<NX, NU>
    for PerKnotDynamics<M>
{
    fn lambda_hessian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        hxx: &mut SMatrix<f64, NX, NX>,
        hux: &mut SMatrix<f64, NU, NX>,
        huu: &mut SMatrix<f64, NU, NU>,
    ) {
        self.0.lambda_hessian(x, u, lambda, hxx, hux, huu)
    }
}

/// A stage cost that hides its constant Hessians (the default `false` and `gradient`).
struct PerKnotCost<C>(C);

impl<C: StageCost<NX, NU>, const NX: usize, const NU: usize> StageCost<NX, NU> for PerKnotCost<C> {
    fn value(&self, t: usize, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> f64 {
        self.0.value(t, x, u)
    }
    fn derivatives(
        &self,
        t: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        d: &mut StageDerivatives<NX, NU>,
    ) -> f64 {
        self.0.derivatives(t, x, u, d)
    }
}

/// Constant Jacobians and cost Hessians written once and shared by every knot give the
/// same solves, to the bit, as the same model and cost linearized at every knot: iLQR and
/// DDP, from a rollout and from an infeasible trajectory (so the gaps go through `step`),
/// with and without control bounds (the box QP, several iterations).
#[test]
fn shared_constant_derivatives_change_no_solve() {
    let (m, cost, term) = lq_problem();
    assert!(m.constant_jacobians() && cost.constant_hessians());
    let (per_knot_m, per_knot_cost) = (PerKnotDynamics(m), PerKnotCost(cost));
    assert!(!per_knot_m.constant_jacobians() && !per_knot_cost.constant_hessians());
    let x0 = vector![0.5, -1.0, 2.0, 0.0];
    let n = 40;
    let xs: Vec<_> = (0..=n)
        .map(|t| vector![0.1 * t as f64, -0.05 * t as f64, 1.0, 0.3])
        .collect();
    let us = vec![vector![0.2, -0.1]; n];
    let options = Options {
        log: true,
        ..Options::default()
    };
    let mut results = Vec::new();
    for shared in [(true, true), (true, false), (false, true), (false, false)] {
        let mut per_case = Vec::new();
        for second_order in [false, true] {
            for bounded in [false, true] {
                for infeasible in [false, true] {
                    let warm = if infeasible {
                        WarmStart::Trajectory {
                            states: &xs,
                            controls: &us,
                        }
                    } else {
                        WarmStart::Controls(&us)
                    };
                    let mut solver = Solver::<4, 2>::new(n);
                    macro_rules! go {
                        ($m:expr, $c:expr) => {{
                            let mut problem = Problem::new($m, $c, &term);
                            if bounded {
                                problem =
                                    problem.with_bounds(vector![-0.3, -0.3], vector![0.3, 0.3]);
                            }
                            if second_order {
                                solver.ddp(&problem, &x0, warm, &options)
                            } else {
                                solver.ilqr(&problem, &x0, warm, &options)
                            }
                        }};
                    }
                    let sol = match shared {
                        (true, true) => go!(&m, &cost),
                        (true, false) => go!(&m, &per_knot_cost),
                        (false, true) => go!(&per_knot_m, &cost),
                        (false, false) => go!(&per_knot_m, &per_knot_cost),
                    }
                    .unwrap();
                    assert_eq!(sol.status, Status::Converged, "{shared:?} {sol:?}");
                    per_case.push((
                        sol,
                        solver.states().to_vec(),
                        solver.controls().to_vec(),
                        solver.gains().to_vec(),
                        // the order column differs by design: DDP on dynamics that say
                        // their Jacobians are constant skips the (zero) second-order term
                        solver
                            .log()
                            .iter()
                            .map(|l| {
                                let mut l = *l;
                                l.second_order = false;
                                l
                            })
                            .collect::<Vec<_>>(),
                    ));
                }
            }
        }
        results.push(per_case);
    }
    // the bounds were active and the infeasible starts took more than one iteration
    let reference = &results[3];
    assert!(reference.iter().any(|r| r.0.iterations > 2));
    assert!(reference.iter().any(|r| r.4.iter().any(|l| l.clamped > 0)));
    for (i, r) in results.iter().enumerate() {
        assert_eq!(r, reference, "sharing {i}");
    }
}
