//! The cart-pole MPC run of `examples/mpc_cartpole.rs` keeps the pole up against a plant with
//! a 20 % heavier pole and two pushes, by DDP and by iLQR, with every capped solve converged.

use costate::ddp::Method;
use costate_examples::problems::{CartpoleMpc, MPC_STEPS};

#[test]
fn the_pole_stays_up_under_mismatch_and_pushes() {
    for solve in [Method::Ddp, Method::Ilqr] {
        let run = CartpoleMpc::default().run(solve, MPC_STEPS).unwrap();
        let pi = std::f64::consts::PI;
        let max_tilt = run.states[1..]
            .iter()
            .map(|x| (x[1] - pi).abs())
            .fold(0.0, f64::max);
        let last = run.states[MPC_STEPS];
        assert!(max_tilt < 0.3, "{solve:?}: tilted {max_tilt} rad");
        assert!(
            (last[1] - pi).abs() < 0.05 && last[0].abs() < 0.1,
            "{solve:?}: {last}"
        );
        assert!(run.iterations.iter().all(|&i| i <= 5));
        assert_eq!(run.unconverged, 0, "{solve:?}: {:?}", run.iterations);
        assert!(
            run.cost.is_finite() && run.cost < 20.0,
            "{solve:?}: {}",
            run.cost
        );
    }
}
