//! The Panda's reach of `examples/panda_reach.rs`: DDP under the URDF's torque limits
//! converges, the tool ends at the target pose at rest, and no torque leaves its limit.

use costate::ddp::{Method, Options, Solver};
use costate_examples::models::panda::{self, EFFORT_LIMIT, Frame, Reach, State};
use costate_examples::problems::{PANDA_HORIZON, panda_reach};

#[test]
#[ignore = "a 7-DoF solve of 67 iterations, seconds in the test profile (the example runs it in CI): cargo test --release -p costate-examples --test panda_reach -- --ignored"]
fn ddp_reaches_the_pose_within_the_torque_limits() {
    let mut solver = Solver::<14, 7>::new(PANDA_HORIZON);
    let options = Options {
        max_iterations: 200,
        ..Options::default()
    };
    let solution = panda_reach()
        .solve(&mut solver, Method::Ddp, &options)
        .expect("a solve");
    assert!(solution.converged(), "{solution:?}");
    let last = State::from_vector(&solver.states()[PANDA_HORIZON]);
    let (tool, reach) = (
        Frame::named("panda_hand_tcp").expect("a frame"),
        Reach::default(),
    );
    let p = panda::frame_position(tool, &last);
    let miss = (0..3)
        .map(|i| (p[i] - reach.position[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(miss < 5e-3, "the tool is {miss} m from the target");
    // 1 - cos theta < 1e-4: within 0.8 degrees
    let turn = panda::orientation_distance(tool, &last, reach.rotation);
    assert!(turn < 1e-4, "1 - cos theta = {turn}");
    let speed = last.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(speed < 0.1, "still moving at {speed} rad/s");
    for u in solver.controls() {
        for i in 0..7 {
            assert!(
                u[i].abs() <= EFFORT_LIMIT[i] * (1.0 + 1e-12),
                "torque {i}: {}",
                u[i]
            );
        }
    }
}
