//! The `#![no_std]`, `#![no_main]` binary of costate-embedded: neither std nor alloc is
//! linked (no global allocator exists, and std's panic handler would clash with the one
//! here), so building it proves that [`costate_embedded::run`] needs neither. It runs on the
//! host through libc's startup, which calls the C `main` below, and exits with 0 if the two
//! unconstrained controls, the constrained one and the robot's step, derivatives and control
//! (`run_robot`) are as expected, 1 if they are not, 2 on a solver error.
#![no_std]
#![no_main]

use core::ffi::c_int;
use core::panic::PanicInfo;

// libc is the one library linked: its startup calls `main`; `abort` ends a panic
#[allow(unsafe_code)] // an extern block is `unsafe extern` in edition 2024; `abort` is safe to call
#[link(name = "c")]
unsafe extern "C" {
    safe fn abort() -> !;
}

#[panic_handler]
fn panic(_: &PanicInfo<'_>) -> ! {
    abort()
}

// the C entry point the libc startup calls: it must have this exact, unmangled name
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
extern "C" fn main() -> c_int {
    match unconstrained() {
        0 => match constrained() {
            0 => robot(),
            status => status,
        },
        status => status,
    }
}

// each controller lives in its own frame, one after the other, so the peak stack is the
// larger of the two rather than their sum
#[inline(never)]
fn unconstrained() -> c_int {
    let mut controller = costate_embedded::controller();
    if costate_embedded::prepare(&mut controller).is_err() {
        return 2;
    }
    match costate_embedded::run(&mut controller) {
        Ok(steps) if costate_embedded::as_expected(&steps) => 0,
        Ok(_) => 1,
        Err(_) => 2,
    }
}

#[inline(never)]
fn robot() -> c_int {
    let mut controller = costate_embedded::robot_controller();
    match costate_embedded::run_robot(&mut controller) {
        Ok(run) if costate_embedded::robot_as_expected(&run) => 0,
        Ok(_) => 1,
        Err(_) => 2,
    }
}

#[inline(never)]
fn constrained() -> c_int {
    let mut controller = costate_embedded::constrained_controller();
    match costate_embedded::run_constrained(&mut controller) {
        Ok(step) if costate_embedded::constrained_as_expected(&step) => 0,
        Ok(_) => 1,
        Err(_) => 2,
    }
}
