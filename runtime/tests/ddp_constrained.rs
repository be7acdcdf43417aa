//! The augmented-Lagrangian outer loop of `costate::ddp`: a terminal equality on a
//! linear-quadratic problem against the KKT solution of the stacked problem (nalgebra
//! `DMatrix`, a direct solve nobody here wrote), an active inequality state bound with its
//! complementarity, an infeasible (FDDP) warm start, the constraint checker and the penalty
//! derivatives against central differences, contradictory constraints, bad input, the log,
//! and an allocation-free solve.

use costate::ddp::{
    AlOptions, AlSolution, AlSolver, AlStatus, AugmentedStageCost, AugmentedTerminalCost, DdpError,
    Fixed, MultiplierStart, OuterIterationLog, Problem, WarmStart,
};
use costate::model::check::{self, FdOptions};
use costate::model::{
    ConstraintKind, LinearDynamics, QuadraticCost, QuadraticTerminalCost, StageConstraint,
    TerminalConstraint, Unconstrained,
};
use nalgebra::{DMatrix, DVector, SMatrix, SVector, matrix, vector};

/// `E x_T = target` (rows of the state picked by `E`).
struct TerminalTarget {
    e: SMatrix<f64, 2, 3>,
    target: SVector<f64, 2>,
}

impl TerminalConstraint<3, 2> for TerminalTarget {
    fn kinds(&self) -> [ConstraintKind; 2] {
        [ConstraintKind::Equality; 2]
    }
    fn value(&self, x: &SVector<f64, 3>) -> SVector<f64, 2> {
        self.e * x - self.target
    }
    fn jacobian(&self, x: &SVector<f64, 3>, cx: &mut SMatrix<f64, 2, 3>) -> SVector<f64, 2> {
        *cx = self.e;
        self.value(x)
    }
}

/// A 3-state, 2-input LQ problem with an affine term and references, and a terminal
/// equality on two combinations of the final state.
fn lq_problem() -> (
    LinearDynamics<3, 2>,
    QuadraticCost<3, 2>,
    QuadraticTerminalCost<3>,
    TerminalTarget,
) {
    let a = matrix![
        1.0, 0.1, 0.0;
        -0.1, 0.98, 0.05;
        0.02, 0.0, 1.01
    ];
    let b = matrix![0.0, 0.01; 0.1, 0.0; 0.02, 0.1];
    let mut m = LinearDynamics::new(a, b);
    m.c = vector![0.01, 0.0, -0.02];
    let q = matrix![1.0, 0.2, 0.0; 0.2, 0.5, 0.0; 0.0, 0.0, 0.3];
    let cost = QuadraticCost::new(q, matrix![0.2, 0.05; 0.05, 0.1])
        .tracking(vector![0.2, 0.0, -0.1], vector![0.0, 0.1]);
    let term = QuadraticTerminalCost::new(q * 2.0, vector![0.0, 0.0, 0.5]);
    let target = TerminalTarget {
        e: matrix![1.0, 0.0, 0.0; 0.0, 1.0, 1.0],
        target: vector![1.5, -0.4],
    };
    (m, cost, term, target)
}

/// The equality-constrained LQ problem stacked over `z = (x_1 .. x_T, u_0 .. u_{T-1})` and
/// solved by its KKT system: the optimal controls.
fn kkt_controls(
    m: &LinearDynamics<3, 2>,
    cost: &QuadraticCost<3, 2>,
    term: &QuadraticTerminalCost<3>,
    target: &TerminalTarget,
    x0: &SVector<f64, 3>,
    n: usize,
) -> Vec<SVector<f64, 2>> {
    let (nx, nu) = (3, 2);
    let nz = n * (nx + nu);
    let ne = n * nx + 2;
    let xi = |t: usize| (t - 1) * nx; // x_t, t >= 1
    let ui = |t: usize| n * nx + t * nu;
    let mut h = DMatrix::<f64>::zeros(nz, nz);
    let mut g = DVector::<f64>::zeros(nz);
    for t in 1..n {
        h.view_mut((xi(t), xi(t)), (nx, nx)).copy_from(&cost.q);
        g.rows_mut(xi(t), nx).copy_from(&(-(cost.q * cost.x_ref)));
    }
    h.view_mut((xi(n), xi(n)), (nx, nx)).copy_from(&term.q);
    g.rows_mut(xi(n), nx).copy_from(&(-(term.q * term.x_ref)));
    for t in 0..n {
        h.view_mut((ui(t), ui(t)), (nu, nu)).copy_from(&cost.r);
        g.rows_mut(ui(t), nu).copy_from(&(-(cost.r * cost.u_ref)));
    }
    // x_{t+1} - A x_t - B u_t = c, with A x_0 moved to the right at t = 0
    let mut e = DMatrix::<f64>::zeros(ne, nz);
    let mut b = DVector::<f64>::zeros(ne);
    for t in 0..n {
        let r = t * nx;
        e.view_mut((r, xi(t + 1)), (nx, nx))
            .copy_from(&SMatrix::<f64, 3, 3>::identity());
        if t > 0 {
            e.view_mut((r, xi(t)), (nx, nx)).copy_from(&(-m.a));
        }
        e.view_mut((r, ui(t)), (nx, nu)).copy_from(&(-m.b));
        let rhs = if t == 0 { m.a * x0 + m.c } else { m.c };
        b.rows_mut(r, nx).copy_from(&rhs);
    }
    e.view_mut((n * nx, xi(n)), (2, nx)).copy_from(&target.e);
    b.rows_mut(n * nx, 2).copy_from(&target.target);
    let mut kkt = DMatrix::<f64>::zeros(nz + ne, nz + ne);
    kkt.view_mut((0, 0), (nz, nz)).copy_from(&h);
    kkt.view_mut((nz, 0), (ne, nz)).copy_from(&e);
    kkt.view_mut((0, nz), (nz, ne)).copy_from(&e.transpose());
    let mut rhs = DVector::<f64>::zeros(nz + ne);
    rhs.rows_mut(0, nz).copy_from(&(-g));
    rhs.rows_mut(nz, ne).copy_from(&b);
    let sol = kkt.lu().solve(&rhs).expect("the KKT matrix is regular");
    (0..n)
        .map(|t| SVector::<f64, 2>::from_column_slice(sol.rows(ui(t), nu).as_slice()))
        .collect()
}

#[test]
fn a_terminal_equality_reaches_the_kkt_solution_of_the_stacked_lq_problem() {
    let (m, cost, term, target) = lq_problem();
    let x0 = vector![0.5, -0.3, 0.2];
    let n = 40;
    let expected = kkt_controls(&m, &cost, &term, &target, &x0, n);
    let problem = Problem::new(&m, &cost, &term).with_constraints(&Unconstrained, &target);
    let us = vec![SVector::zeros(); n];
    let options = AlOptions {
        constraint_tolerance: 1e-10,
        ..AlOptions::default()
    };
    for second_order in [false, true] {
        let mut al = AlSolver::<3, 2, 0, 2>::new(n);
        let sol = if second_order {
            al.ddp(&problem, &x0, WarmStart::Controls(&us), &options)
        } else {
            al.ilqr(&problem, &x0, WarmStart::Controls(&us), &options)
        }
        .unwrap();
        assert!(sol.converged(), "{sol:?}");
        assert!(sol.violation <= 1e-10, "{sol:?}");
        let worst = al
            .solver()
            .controls()
            .iter()
            .zip(&expected)
            .map(|(u, e)| (u - e).amax())
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-6,
            "controls differ from the KKT solution by {worst:e}"
        );
        let xt = al.solver().states()[n];
        assert!((target.e * xt - target.target).amax() <= 1e-10);
        // the multiplier method needs a few outer iterations, each inner solve one step
        assert!(
            sol.outer_iterations >= 2 && sol.outer_iterations <= 15,
            "{sol:?}"
        );
    }
}

/// A double integrator (position, velocity), dt = 0.1.
fn double_integrator() -> LinearDynamics<2, 1> {
    LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1])
}

/// `x_1 <= limit` (the velocity), at every knot; `dc/dv` is `dcdv` (1, or wrong on purpose).
struct SpeedLimit {
    limit: f64,
    dcdv: f64,
}

impl SpeedLimit {
    const fn new(limit: f64) -> Self {
        Self { limit, dcdv: 1.0 }
    }
}

impl StageConstraint<2, 1, 1> for SpeedLimit {
    fn kinds(&self) -> [ConstraintKind; 1] {
        [ConstraintKind::Inequality]
    }
    fn value(&self, _: usize, x: &SVector<f64, 2>, _: &SVector<f64, 1>) -> SVector<f64, 1> {
        vector![x[1] - self.limit]
    }
    fn jacobians(
        &self,
        t: usize,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
        cx: &mut SMatrix<f64, 1, 2>,
        cu: &mut SMatrix<f64, 1, 1>,
    ) -> SVector<f64, 1> {
        *cx = matrix![0.0, self.dcdv];
        cu.fill(0.0);
        StageConstraint::value(self, t, x, u)
    }
}

impl TerminalConstraint<2, 1> for SpeedLimit {
    fn kinds(&self) -> [ConstraintKind; 1] {
        [ConstraintKind::Inequality]
    }
    fn value(&self, x: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![x[1] - self.limit]
    }
    fn jacobian(&self, x: &SVector<f64, 2>, cx: &mut SMatrix<f64, 1, 2>) -> SVector<f64, 1> {
        *cx = matrix![0.0, self.dcdv];
        TerminalConstraint::value(self, x)
    }
}

const HORIZON: usize = 25;

/// Move from rest at 0 to rest at 1 in 2.5 s: unconstrained, the speed peaks near 0.6.
fn move_costs() -> (QuadraticCost<2, 1>, QuadraticTerminalCost<2>) {
    let cost = QuadraticCost::new(SMatrix::zeros(), matrix![0.01]);
    let term = QuadraticTerminalCost::new(matrix![1000.0, 0.0; 0.0, 100.0], vector![1.0, 0.0]);
    (cost, term)
}

/// The move by DDP from rest at 0, from zero controls, with these constraints and options
/// and, if given, the control bounds `|u| <= bound`.
fn solve_move<K, KT, const NC: usize, const NCT: usize>(
    stage: &K,
    terminal: &KT,
    bound: Option<f64>,
    options: &AlOptions,
) -> (AlSolver<2, 1, NC, NCT>, AlSolution)
where
    K: StageConstraint<2, 1, NC>,
    KT: TerminalConstraint<2, NCT>,
{
    let m = double_integrator();
    let (cost, term) = move_costs();
    let mut problem = Problem::new(&m, &cost, &term);
    if let Some(b) = bound {
        problem = problem.with_bounds(vector![-b], vector![b]);
    }
    let mut al = AlSolver::new(HORIZON);
    let us = vec![SVector::zeros(); HORIZON];
    let sol = al
        .ddp(
            &problem.with_constraints(stage, terminal),
            &SVector::zeros(),
            WarmStart::Controls(&us),
            options,
        )
        .unwrap();
    (al, sol)
}

#[test]
fn an_inequality_state_bound_is_met_active_and_complementary() {
    let limit = SpeedLimit::new(0.5);
    // unconstrained, the bound would be violated
    let (free, free_sol) = solve_move(&Unconstrained, &Unconstrained, None, &AlOptions::default());
    assert!(free_sol.converged());
    let free_peak = free
        .solver()
        .states()
        .iter()
        .map(|x| x[1])
        .fold(f64::MIN, f64::max);
    assert!(free_peak > 0.55, "{free_peak}");

    let tol = 1e-8;
    let options = AlOptions {
        constraint_tolerance: tol,
        ..AlOptions::default()
    };
    let (al, sol) = solve_move(&limit, &limit, None, &options);
    assert!(sol.converged(), "{sol:?}");
    assert!(sol.violation <= tol);
    let xs = al.solver().states();
    let peak = xs.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
    assert!(peak <= 0.5 + tol, "{peak}");
    let at_bound = xs.iter().filter(|x| (x[1] - 0.5).abs() <= 1e-6).count();
    assert!(at_bound >= 2, "the bound is active at {at_bound} knots");
    assert!(sol.cost > free_sol.cost, "the bound costs something");
    // complementarity: multipliers >= 0, and zero where the bound is not reached
    for (t, l) in al.multipliers().iter().enumerate() {
        assert!(l[0] >= 0.0);
        if xs[t][1] < 0.5 - 1e-4 {
            assert!(l[0] == 0.0, "knot {t}: multiplier {} off the bound", l[0]);
        }
    }
    assert!(al.multipliers().iter().any(|l| l[0] > 1e-6));
}

#[test]
fn the_constraint_checker_passes_right_jacobians_and_names_a_wrong_one() {
    let o = FdOptions::default();
    let (x, u) = (vector![0.2, 0.7], vector![0.4]);
    check::stage_constraint(&SpeedLimit::new(0.5), 3, &x, &u, &o)
        .unwrap()
        .ensure(1e-6)
        .unwrap();
    check::terminal_constraint(&SpeedLimit::new(0.5), &x, &o)
        .unwrap()
        .ensure(1e-6)
        .unwrap();
    let (_, _, _, target) = lq_problem();
    check::terminal_constraint(&target, &vector![0.3, -0.2, 1.1], &o)
        .unwrap()
        .ensure(1e-6)
        .unwrap();
    let wrong = SpeedLimit {
        dcdv: -1.0,
        ..SpeedLimit::new(0.5)
    };
    let err = check::stage_constraint(&wrong, 0, &x, &u, &o)
        .unwrap()
        .ensure(1e-6)
        .unwrap_err();
    assert!(
        matches!(
            err,
            check::CheckError::Mismatch {
                block: check::Block::Cx,
                row: 0,
                col: 1,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn an_infeasible_warm_start_reaches_the_optimum_of_a_rollout() {
    let m = double_integrator();
    let (cost, term) = move_costs();
    let limit = SpeedLimit::new(0.5);
    let problem = Problem::new(&m, &cost, &term).with_constraints(&limit, &limit);
    let us = vec![SVector::zeros(); HORIZON];
    let x0 = SVector::zeros();
    let o = AlOptions::default();
    let (rollout, a) = solve_move(&limit, &limit, None, &o);
    // a straight line to the target at the speed limit's neighbourhood, not dynamically
    // consistent with zero controls
    let xs: Vec<_> = (0..=HORIZON)
        .map(|t| vector![t as f64 / HORIZON as f64, 0.4])
        .collect();
    let mut gaps = AlSolver::<2, 1, 1, 1>::new(HORIZON);
    let warm = WarmStart::Trajectory {
        states: &xs,
        controls: &us,
    };
    let b = gaps.ddp(&problem, &x0, warm, &o).unwrap();
    assert!(a.converged() && b.converged(), "{a:?} {b:?}");
    assert_eq!(b.inner.max_gap, 0.0);
    assert!(
        (a.cost - b.cost).abs() <= 1e-8 * a.cost.abs(),
        "{a:?} {b:?}"
    );
    for (p, q) in rollout
        .solver()
        .controls()
        .iter()
        .zip(gaps.solver().controls())
    {
        assert!((p - q).amax() <= 1e-6, "{p} vs {q}");
    }
}

#[test]
fn the_penalty_derivatives_agree_with_differences() {
    let (cost, _) = move_costs();
    let limit = SpeedLimit::new(0.5);
    let multipliers = [vector![0.3], vector![0.0]];
    let o = FdOptions::default();
    // active (lambda + rho c > 0) and inactive points of the inequality, away from the kink
    for (t, x) in [(0, vector![0.2, 0.7]), (1, vector![0.2, 0.1])] {
        let stage = AugmentedStageCost {
            cost: &cost,
            constraint: &limit,
            multipliers: &multipliers,
            penalty: 10.0,
        };
        check::stage_cost(&stage, t, &x, &vector![0.4], &o)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
    }
    let (_, _, term3, target) = lq_problem();
    let terminal = AugmentedTerminalCost {
        cost: &term3,
        constraint: &target,
        multipliers: vector![0.7, -1.2],
        penalty: 3.0,
    };
    check::terminal_cost(&terminal, &vector![0.3, -0.2, 1.1], &o)
        .unwrap()
        .ensure(1e-6)
        .unwrap();
}

/// `x_0 = 1` and `x_0 <= 0` at the end: no trajectory meets both.
struct Contradiction;

impl TerminalConstraint<2, 2> for Contradiction {
    fn kinds(&self) -> [ConstraintKind; 2] {
        [ConstraintKind::Equality, ConstraintKind::Inequality]
    }
    fn value(&self, x: &SVector<f64, 2>) -> SVector<f64, 2> {
        vector![x[0] - 1.0, x[0]]
    }
    fn jacobian(&self, x: &SVector<f64, 2>, cx: &mut SMatrix<f64, 2, 2>) -> SVector<f64, 2> {
        *cx = matrix![1.0, 0.0; 1.0, 0.0];
        self.value(x)
    }
}

#[test]
fn contradictory_constraints_end_infeasible() {
    let options = AlOptions {
        max_penalty: 1e6,
        ..AlOptions::default()
    };
    let (_, sol) = solve_move(&Unconstrained, &Contradiction, None, &options);
    assert_eq!(sol.status, AlStatus::Infeasible, "{sol:?}");
    assert!(sol.penalty == 1e6);
    // the best compromise: half-way, violation 0.5
    assert!((sol.violation - 0.5).abs() < 1e-3, "{sol:?}");
}

#[test]
fn bad_input_is_a_typed_error_and_a_nan_constraint_a_status() {
    let m = double_integrator();
    let (cost, term) = move_costs();
    let limit = SpeedLimit::new(0.5);
    let problem = Problem::new(&m, &cost, &term).with_constraints(&limit, &limit);
    let mut al = AlSolver::<2, 1, 1, 1>::new(HORIZON);
    let us = vec![SVector::zeros(); HORIZON];
    let x0 = SVector::zeros();
    let d = AlOptions::default();
    let bad = [
        AlOptions {
            initial_penalty: 0.0,
            ..d
        },
        AlOptions {
            initial_penalty: -1.0,
            ..d
        },
        AlOptions {
            initial_penalty: f64::NAN,
            ..d
        },
        AlOptions {
            penalty_factor: 1.0,
            ..d
        },
        AlOptions {
            max_penalty: 0.5,
            ..d
        },
        AlOptions {
            constraint_tolerance: 0.0,
            ..d
        },
        AlOptions {
            constraint_tolerance: f64::NAN,
            ..d
        },
        AlOptions {
            violation_decrease: 1.0,
            ..d
        },
        AlOptions {
            loose_gradient_tolerance: f64::INFINITY,
            ..d
        },
        AlOptions {
            max_outer_iterations: 0,
            ..d
        },
    ];
    for o in bad {
        let err = al
            .ddp(&problem, &x0, WarmStart::Controls(&us), &o)
            .unwrap_err();
        assert!(
            matches!(err, DdpError::InvalidOption { .. }),
            "{o:?}: {err}"
        );
    }
    let err = al
        .ilqr(
            &problem,
            &vector![f64::NAN, 0.0],
            WarmStart::Controls(&us),
            &d,
        )
        .unwrap_err();
    assert!(
        matches!(
            err,
            DdpError::NonFinite {
                what: costate::ddp::Argument::InitialState,
                ..
            }
        ),
        "{err}"
    );
    let err = al
        .ddp(&problem, &x0, WarmStart::Controls(&us[1..]), &d)
        .unwrap_err();
    assert!(matches!(err, DdpError::LengthMismatch { .. }), "{err}");
    let bounded = Problem::new(&m, &cost, &term)
        .with_bounds(vector![f64::NAN], vector![1.0])
        .with_constraints(&limit, &limit);
    let err = al
        .ddp(&bounded, &x0, WarmStart::Controls(&us), &d)
        .unwrap_err();
    assert!(
        matches!(
            err,
            DdpError::NonFinite {
                what: costate::ddp::Argument::ControlBounds,
                ..
            }
        ),
        "{err}"
    );
    // a NaN limit makes the constraint's value NaN: a status naming the constraint
    let nan = SpeedLimit::new(f64::NAN);
    let problem = Problem::new(&m, &cost, &term).with_constraints(&nan, &limit);
    let sol = al.ddp(&problem, &x0, WarmStart::Controls(&us), &d).unwrap();
    assert_eq!(
        sol.status,
        AlStatus::NonFinite {
            what: costate::ddp::Quantity::StageConstraint,
            knot: 0
        }
    );
}

#[test]
fn the_outer_log_has_every_column() {
    let limit = SpeedLimit::new(0.5);
    let options = AlOptions {
        log: true,
        ..AlOptions::default()
    };
    let (al, sol) = solve_move(&limit, &limit, None, &options);
    let log: &[OuterIterationLog] = al.log();
    assert_eq!(log.len(), sol.outer_iterations);
    assert_eq!(
        log.iter().map(|l| l.inner_iterations).sum::<usize>(),
        sol.iterations
    );
    assert_eq!(log.last().unwrap().violation, sol.violation);
    let line = log[0].to_string();
    assert_eq!(
        line.split_whitespace().count(),
        OuterIterationLog::HEADER.split_whitespace().count() - 1
    );
    // the penalty column never decreases
    assert!(log.windows(2).all(|w| w[1].penalty >= w[0].penalty));
}

#[test]
fn a_constrained_solve_allocates_nothing() {
    let m = double_integrator();
    let (cost, term) = move_costs();
    let limit = SpeedLimit::new(0.5);
    let problem = Problem::new(&m, &cost, &term).with_constraints(&limit, &limit);
    let (lq, lq_cost, lq_term, target) = lq_problem();
    let lq_problem =
        Problem::new(&lq, &lq_cost, &lq_term).with_constraints(&Unconstrained, &target);
    let us = vec![SVector::<f64, 1>::zeros(); HORIZON];
    let lq_us = vec![SVector::<f64, 2>::zeros(); 40];
    let o = AlOptions::default();
    let mut al = AlSolver::<2, 1, 1, 1>::new(HORIZON);
    let mut lq_al = AlSolver::<3, 2, 0, 2>::new(40);
    let mut outer = 0;
    let info = allocation_counter::measure(|| {
        for _ in 0..2 {
            outer += al
                .ddp(&problem, &SVector::zeros(), WarmStart::Controls(&us), &o)
                .unwrap()
                .outer_iterations;
            outer += al
                .ilqr(&problem, &SVector::zeros(), WarmStart::Controls(&us), &o)
                .unwrap()
                .outer_iterations;
            outer += lq_al
                .ddp(
                    &lq_problem,
                    &vector![0.5, -0.3, 0.2],
                    WarmStart::Controls(&lq_us),
                    &o,
                )
                .unwrap()
                .outer_iterations;
        }
    });
    assert!(outer > 10, "{outer}");
    assert_eq!(info.count_total, 0, "{info:?}");
}

#[test]
fn a_logged_heap_solve_allocates_only_its_outer_log_and_a_fixed_one_nothing() {
    let m = double_integrator();
    let (cost, term) = move_costs();
    let limit = SpeedLimit::new(0.5);
    let problem = Problem::new(&m, &cost, &term).with_constraints(&limit, &limit);
    let us = vec![SVector::<f64, 1>::zeros(); HORIZON];
    // the inner log stays off: its reservation is the inner solver's (tested in ddp.rs)
    let o = AlOptions {
        log: true,
        ..AlOptions::default()
    };
    let mut heap = AlSolver::<2, 1, 1, 1>::new(HORIZON);
    let mut fixed = AlSolver::<2, 1, 1, 1, Fixed<{ HORIZON + 1 }>>::fixed();
    let x0 = SVector::zeros();
    let mut heap_sol = None;
    let heap_info = allocation_counter::measure(|| {
        heap_sol = Some(
            heap.ddp(&problem, &x0, WarmStart::Controls(&us), &o)
                .unwrap(),
        );
    });
    let mut fixed_sol = None;
    let fixed_info = allocation_counter::measure(|| {
        fixed_sol = Some(
            fixed
                .ddp(&problem, &x0, WarmStart::Controls(&us), &o)
                .unwrap(),
        );
    });
    let (heap_sol, fixed_sol) = (heap_sol.unwrap(), fixed_sol.unwrap());
    assert!(
        heap_sol.converged() && heap_sol.outer_iterations > 2,
        "{heap_sol:?}"
    );
    // one reservation of the outer log, nothing else
    assert_eq!(heap_info.count_total, 1, "{heap_info:?}");
    assert_eq!(heap.log().len(), heap_sol.outer_iterations);
    assert_eq!(fixed_info.count_total, 0, "{fixed_info:?}");
    // the same arithmetic on either storage; the fixed log keeps the last outer iteration
    assert_eq!(fixed_sol.outer_iterations, heap_sol.outer_iterations);
    assert_eq!(fixed_sol.cost, heap_sol.cost);
    assert_eq!(fixed.solver().states(), heap.solver().states());
    assert_eq!(fixed.multipliers(), heap.multipliers());
    assert_eq!(fixed.log(), &heap.log()[heap.log().len() - 1..]);
    // the summed profile counts every inner iteration's derivative pass
    assert!(heap_sol.profile.derivative_passes >= heap_sol.iterations);
}

#[test]
fn kept_multipliers_restart_a_solved_problem_in_fewer_inner_iterations() {
    let limit = SpeedLimit::new(0.5);
    let m = double_integrator();
    let (cost, term) = move_costs();
    let problem = Problem::new(&m, &cost, &term).with_constraints(&limit, &limit);
    let us = vec![SVector::<f64, 1>::zeros(); HORIZON];
    let x0 = SVector::zeros();
    let mut al = AlSolver::<2, 1, 1, 1>::new(HORIZON);
    let cold = al
        .ddp(
            &problem,
            &x0,
            WarmStart::Controls(&us),
            &AlOptions::default(),
        )
        .unwrap();
    for start in [MultiplierStart::Kept, MultiplierStart::KeptWithPenalty] {
        let mut again = al.clone();
        let o = AlOptions {
            multipliers: start,
            ..AlOptions::default()
        };
        let warm = again
            .ddp(&problem, &x0, WarmStart::Controls(&us), &o)
            .unwrap();
        assert!(warm.converged(), "{start:?} {warm:?}");
        assert!(
            warm.iterations < cold.iterations,
            "{start:?}: {warm:?} vs {cold:?}"
        );
        assert!(
            (warm.cost - cold.cost).abs() <= 1e-6 * cold.cost.abs(),
            "{warm:?}"
        );
    }
}

#[test]
fn state_constraints_and_control_bounds_hold_together() {
    let limit = SpeedLimit::new(0.5);
    let (al, sol) = solve_move(&limit, &limit, Some(0.6), &AlOptions::default());
    assert!(sol.converged(), "{sol:?}");
    let s = al.solver();
    assert!(s.controls().iter().all(|u| u[0].abs() <= 0.6));
    assert!(s.states().iter().all(|x| x[1] <= 0.5 + 1e-8));
    // both are active somewhere: the bound clamps, the speed reaches its limit
    assert!(s.controls().iter().any(|u| u[0].abs() >= 0.6 - 1e-12));
    assert!(s.states().iter().any(|x| x[1] >= 0.5 - 1e-6));
}

/// A constraint that never binds (a speed limit of 2 on a move that peaks near 0.6) costs
/// one inner solve: the loose solve of a linear-quadratic problem lands on the optimum in one
/// step, its last backward pass already meets the tight tolerances, and the outer loop ends
/// there with the unconstrained optimum instead of solving the stationary point again.
#[test]
fn an_inactive_constraint_ends_after_one_inner_solve() {
    let (_, free) = solve_move(&Unconstrained, &Unconstrained, None, &AlOptions::default());
    let limit = SpeedLimit::new(2.0);
    let (al, sol) = solve_move(&limit, &limit, None, &AlOptions::default());
    assert!(sol.converged(), "{sol:?}");
    assert_eq!(sol.outer_iterations, 1, "{sol:?}");
    assert_eq!(sol.violation, 0.0);
    assert!(
        (sol.cost - free.cost).abs() <= 1e-12 * free.cost,
        "{} vs {}",
        sol.cost,
        free.cost
    );
    assert!(al.multipliers().iter().all(|l| l[0] == 0.0));
}
