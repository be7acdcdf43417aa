//! The cart-pole MPC of `examples/mpc_cartpole_track.rs` on a cart track `|p| <= 0.3 m`: the
//! unconstrained controller of `mpc_cartpole` overruns it; the constrained one keeps the plant
//! on it (within 1 mm, the plant's mismatch and pushes being unknown to the prediction; 0.35 mm
//! seen), converges at all but a few steps near the pushes, still
//! balances, and the multipliers warm-started from the previous step take fewer inner
//! iterations than cold ones.

use costate::ddp::{Method, MultiplierStart};
use costate::mpc::ClosedLoop;
use costate_examples::problems::{CartpoleMpc, MPC_STEPS, TRACK_LIMIT, cartpole_mpc_track_options};

/// How far the plant may go past the track limit (m).
const TOLERANCE: f64 = 1e-3;

fn farthest(run: &ClosedLoop<4, 1>) -> f64 {
    run.states.iter().map(|x| x[0].abs()).fold(0.0, f64::max)
}

fn track(start: MultiplierStart) -> ClosedLoop<4, 1> {
    let options = cartpole_mpc_track_options(start);
    let scenario = CartpoleMpc::default();
    scenario
        .run_on_track(Method::Ddp, MPC_STEPS, TRACK_LIMIT, options)
        .unwrap()
}

#[test]
fn the_track_holds_the_pole_stays_up_and_warm_multipliers_save_inner_iterations() {
    let free = CartpoleMpc::default().run(Method::Ddp, MPC_STEPS).unwrap();
    assert!(farthest(&free) > TRACK_LIMIT + 0.1, "{}", farthest(&free));
    let pi = std::f64::consts::PI;
    let total = |run: &ClosedLoop<4, 1>| run.iterations.iter().sum::<usize>();
    let cold = track(MultiplierStart::Zero);
    for start in [MultiplierStart::Kept, MultiplierStart::KeptWithPenalty] {
        let run = track(start);
        assert!(
            farthest(&run) <= TRACK_LIMIT + TOLERANCE,
            "{start:?}: {}",
            farthest(&run)
        );
        let max_tilt = run.states[1..]
            .iter()
            .map(|x| (x[1] - pi).abs())
            .fold(0.0, f64::max);
        let last = run.states[MPC_STEPS];
        assert!(max_tilt < 0.35, "{start:?}: tilted {max_tilt} rad");
        assert!(
            (last[1] - pi).abs() < 0.05 && last[0].abs() < 0.1,
            "{start:?}: {last}"
        );
        assert!(
            run.cost.is_finite() && run.cost < 30.0,
            "{start:?}: {}",
            run.cost
        );
        // the track's first-knot rows are held inactive, so no step is left with a penalty
        // under which nothing moves: only steps near the pushes end unconverged (3 seen with
        // `Kept`, 1 with `KeptWithPenalty`; 13 with the first knot's rows kept)
        assert!(
            run.unconverged <= 3,
            "{start:?}: {} unconverged",
            run.unconverged
        );
        // the same number of steps, so fewer in total is fewer per step
        assert!(
            total(&run) < total(&cold),
            "{start:?}: {} inner iterations, cold {}",
            total(&run),
            total(&cold)
        );
    }
}
