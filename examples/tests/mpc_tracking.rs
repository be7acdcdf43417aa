//! The `mpc_tracking` example's claims: with the reference per knot (`PerKnot::window`) the
//! cart-pole tracks the moving cart reference closely and converges at every step, and it
//! tracks better than with the current reference at every knot of the horizon.

#[allow(dead_code)]
#[path = "../examples/mpc_tracking.rs"]
mod example;

#[test]
fn the_reference_per_knot_tracks_and_beats_the_current_reference_only() {
    let with = example::run(true).unwrap();
    let without = example::run(false).unwrap();
    assert!(with.converged);
    assert!(with.rms() < 0.05, "rms {}", with.rms());
    assert!(
        with.rms() < 0.5 * without.rms(),
        "with the preview {}, without {}",
        with.rms(),
        without.rms()
    );
}
