//! The rocket with its circular-orbit conditions as equality constraints, by SQP: CasADi +
//! Ipopt's optimum of the same multiple-shooting NLP (`scripts/rocket_casadi.py`, recorded as
//! `R_FINAL_IPOPT` to 12 digits) to 1e-8, the conditions met to 1e-10, and the same thrust
//! program (modulo `2 pi`) as the augmented Lagrangian around DDP.

use costate::sqp::{Options, Sqp};
use costate_examples::models::rocket_orbit::{HORIZON, R_FINAL_IPOPT, options, solve};
use costate_examples::sqp_problems::rocket_transfer;

#[test]
fn sqp_reaches_ipopts_maximum_radius_with_the_orbit_conditions_met() {
    let mut sqp = Sqp::<4, 1, 2>::new(HORIZON);
    let sol = rocket_transfer(&mut sqp, &Options::default()).unwrap();
    assert!(sol.converged(), "{sol:?}");
    assert!(sol.violation <= 1e-10 && sol.iterations <= 30, "{sol:?}");
    let xt = sqp.states()[HORIZON];
    assert!(
        (xt[0] - R_FINAL_IPOPT).abs() <= 1e-8,
        "r_T = {}, Ipopt {R_FINAL_IPOPT}",
        xt[0]
    );
    assert!(xt[1].abs() <= 1e-10 && (xt[2] - xt[0].recip().sqrt()).abs() <= 1e-10);

    let al = solve(true, &options(true)).unwrap();
    let tau = std::f64::consts::TAU;
    let worst = sqp
        .controls()
        .iter()
        .zip(al.solver.solver().controls())
        .map(|(a, b)| {
            let d = (a[0] - b[0]).rem_euclid(tau);
            d.min(tau - d)
        })
        .fold(0.0, f64::max);
    assert!(worst <= 1e-5, "thrust angles differ by {worst} rad");
}

#[test]
fn without_the_levenberg_term_the_first_steps_fail() {
    let mut sqp = Sqp::<4, 1, 2>::new(HORIZON);
    let bare = Options {
        proximal_min: 0.0,
        ..Options::default()
    };
    let sol = rocket_transfer(&mut sqp, &bare).unwrap();
    assert!(!sol.converged(), "{sol:?}");
}
