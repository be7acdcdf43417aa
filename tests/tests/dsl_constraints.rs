//! Constraints declared with `#[stage_constraint(..)]` / `#[terminal_constraint(..)]`
//! (`src/models/constrained.rs`): the declared row kinds, the generated rows equal to the
//! plain fns the macro keeps, the generated Jacobians against central differences, and the
//! augmented Lagrangian meeting them on a solve.

use costate::ddp::{AlOptions, AlSolver, Problem, WarmStart};
use costate::model::check::{self, FdOptions};
use costate::model::{ConstraintKind, StageConstraint, TerminalConstraint};
use costate::nalgebra::{SVector, vector};
use costate_tests::constrained_cart::{
    self as cart, Bounds, Control, Limits, Model, State, StopPastMark,
};

const POINTS: [([f64; 2], f64); 3] = [([0.3, -0.4], 0.7), ([-1.2, 0.9], -1.5), ([2.5, 0.0], 0.1)];

#[test]
fn kinds_are_the_declared_ones() {
    use ConstraintKind::{Equality, Inequality};
    assert_eq!(
        StageConstraint::<2, 1, 3>::kinds(&Bounds::default()),
        [Inequality; 3]
    );
    assert_eq!(
        TerminalConstraint::<2, 2>::kinds(&StopPastMark),
        [Equality, Inequality]
    );
}

#[test]
fn rows_are_the_plain_fns_and_jacobians_agree_with_differences() {
    let limits = Bounds::new(Limits {
        f_max: 0.8,
        p_max: 1.5,
    });
    for (x, f) in POINTS {
        let (xs, us) = (State::from_array(&x), Control { f });
        let (xv, uv) = (SVector::from(x), vector![f]);
        let rows = StageConstraint::value(&limits, 3, &xv, &uv);
        assert_eq!(rows, SVector::from(cart::bounds(&xs, &us, &limits.inputs)));
        let report = check::stage_constraint(&limits, 3, &xv, &uv, &FdOptions::default());
        report.unwrap().ensure(1e-7).unwrap();
        let end = TerminalConstraint::value(&StopPastMark, &xv);
        assert_eq!(end, SVector::from(cart::stop_past_mark(&xs)));
        let report = check::terminal_constraint(&StopPastMark, &xv, &FdOptions::default());
        report.unwrap().ensure(1e-7).unwrap();
    }
}

/// From rest at 0, reach the mark (`p >= pi / 3`, where `sin(p / 2) = 1/2`) stopped in 3 s
/// with `|f| <= 0.5`: the unconstrained minimum-effort push would need no limit, the
/// constrained one meets every row.
#[test]
fn the_augmented_lagrangian_meets_the_declared_constraints() {
    const HORIZON: usize = 30;
    let limits = Bounds::new(Limits {
        f_max: 0.5,
        p_max: 2.0,
    });
    let problem = Problem::new(&Model, &cart::Effort, &NoTerminalCost)
        .with_constraints(&limits, &StopPastMark);
    let mut solver = AlSolver::<2, 1, 3, 2>::new(HORIZON);
    let us = vec![SVector::<f64, 1>::zeros(); HORIZON];
    let options = AlOptions {
        constraint_tolerance: 1e-8,
        ..AlOptions::default()
    };
    let s = solver
        .ddp(
            &problem,
            &vector![0.0, 0.0],
            WarmStart::Controls(&us),
            &options,
        )
        .unwrap();
    assert!(s.converged(), "{s:?}");
    let xs = solver.solver().states();
    let us = solver.solver().controls();
    let end = xs[HORIZON];
    assert!(end[1].abs() < 1e-7, "v_T = {}", end[1]);
    assert!(
        end[0] >= std::f64::consts::FRAC_PI_3 - 1e-7,
        "p_T = {}",
        end[0]
    );
    for (x, u) in xs.iter().zip(us) {
        let rows = StageConstraint::value(&limits, 0, x, u);
        assert!(rows.iter().all(|&c| c <= 1e-7), "{rows}");
    }
    // the limit is active: a minimum-effort push without it peaks above 0.5
    assert!(us.iter().any(|u| u[0].abs() > 0.5 - 1e-4));
}

/// No terminal cost: the end is the terminal constraint's.
struct NoTerminalCost;

impl costate::model::TerminalCost<2> for NoTerminalCost {
    fn value(&self, _: &SVector<f64, 2>) -> f64 {
        0.0
    }
    fn derivatives(
        &self,
        _: &SVector<f64, 2>,
        d: &mut costate::model::TerminalDerivatives<2>,
    ) -> f64 {
        *d = Default::default();
        0.0
    }
}
