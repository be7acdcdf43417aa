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
    // measured: 0.0075 m rms with the preview, 0.21 m without
    assert!(with.rms() < 0.015, "rms {}", with.rms());
    assert!(
        with.rms() < 0.1 * without.rms(),
        "with the preview {}, without {}",
        with.rms(),
        without.rms()
    );
}
