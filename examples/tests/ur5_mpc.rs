//! The `ur5_mpc` example's claims: the UR5's tool follows the circle within a few
//! millimetres, recovers from the push, every step converges within its 3-iteration cap, and
//! no torque leaves its URDF limit.

#[allow(dead_code)]
#[path = "../examples/ur5_mpc.rs"]
mod example;

use costate_examples::models::ur5::EFFORT_LIMIT;

#[test]
#[ignore = "400 MPC steps of a 6-DoF arm, slow unoptimised (the example runs in release in CI): cargo test --release -p costate-examples --test ur5_mpc -- --ignored"]
fn the_tool_follows_the_circle_and_recovers_from_the_push() {
    let r = example::run().unwrap();
    assert_eq!(r.converged, r.errors.len());
    // measured: 3.6 mm rms, 13.5 mm at worst (just after the push), 2.5-2.9 mm of steady lag
    assert!(r.rms() < 5e-3, "rms {}", r.rms());
    assert!(r.max_from(0) < 2e-2, "max {}", r.max_from(0));
    // 0.3 s after the push (step 150) the lag is back to its steady size
    assert!(r.max_from(180) < 4e-3, "after recovery {}", r.max_from(180));
    for u in &r.torques {
        for i in 0..6 {
            assert!(
                u[i].abs() <= EFFORT_LIMIT[i] * (1.0 + 1e-12),
                "torque {i}: {}",
                u[i]
            );
        }
    }
}
