//! Orientation errors over expressions: how far a rotation `R` (a frame's, in the world) is
//! from a target `R*`, through `E = R*' R` (the frame's axes in the target's), without the
//! SO(3) log's branches.
//!
//! The log `log3(E) = theta a` needs `theta = atan2(|s|, c)` and `theta / sin theta`, whose
//! derivatives have no closed form at `theta = 0` (the target itself, where a cost is
//! minimised) and no unique value at `theta = pi`. These two are smooth everywhere, exact to
//! differentiate, and agree with it where it matters:
//! - [`orientation_error`], the vee of `E`'s skew part, `sin(theta) a`: the log to first order
//!   (`|e| = sin theta`, same axis), a residual of three rows with the log's Jacobian at the
//!   target. It vanishes again at `theta = pi`, so `|e|^2` has a second, false minimum at
//!   the opposite orientation: use it near the target (tracking, Gauss-Newton) only.
//! - [`orientation_distance`], `1 - cos(theta) = (3 - tr E) / 2`, in `[0, 2]`: zero only at the
//!   target and largest at `theta = pi` (its one maximum), so descent never stalls at the
//!   opposite orientation; its gradient along a rotation of the frame is `e`, and it is
//!   `theta^2 / 2` to second order: `w (1 - cos theta)` weighs as `w/2 |log3(E)|^2` near the
//!   target.

use crate::expr::Expr;
use crate::rigid::spatial::{Mat3, Vec3};

/// `E_ij = sum_k target_ki r_kj`: `r`'s axes in the target's.
fn relative<'g>(target: &Mat3<'g>, r: &Mat3<'g>, i: usize, j: usize) -> Expr<'g> {
    target[0][i] * r[0][j] + target[1][i] * r[1][j] + target[2][i] * r[2][j]
}

/// The vee of the skew part of `E = target' r`: `(E_21 - E_12, E_02 - E_20, E_10 - E_01) / 2`,
/// which is `sin(theta) a` for `E` the rotation by `theta` about the unit axis `a` (see the
/// module docs for its behaviour at `pi`).
pub fn orientation_error<'g>(target: &Mat3<'g>, r: &Mat3<'g>) -> Vec3<'g> {
    let e = |i, j| relative(target, r, i, j);
    [
        0.5 * (e(2, 1) - e(1, 2)),
        0.5 * (e(0, 2) - e(2, 0)),
        0.5 * (e(1, 0) - e(0, 1)),
    ]
}

/// `1 - cos(theta) = (3 - tr(target' r)) / 2` for the rotation `E = target' r` by `theta`.
pub fn orientation_distance<'g>(target: &Mat3<'g>, r: &Mat3<'g>) -> Expr<'g> {
    // tr(T' R) is the entrywise product's sum
    let trace = target
        .iter()
        .flatten()
        .zip(r.iter().flatten())
        .map(|(&a, &b)| a * b)
        .reduce(|sum, p| sum + p)
        .expect("nine entries");
    1.5 - 0.5 * trace
}
