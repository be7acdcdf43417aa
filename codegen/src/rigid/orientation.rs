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
//!
//! [`placement_error`] is the SE(3) log itself, for a residual with Crocoddyl's meaning
//! (`ResidualModelFramePlacement`): Pinocchio's `log6` of `M*^-1 M`, linear part first, exact
//! in value across `[0, pi]` and differentiable wherever the log is (all but `theta = pi`,
//! where the axis of the log flips), through branches (see its docs).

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

/// Below this `1 - cos(theta)` (`theta` below about `1e-2`), [`placement_error`] takes the
/// log's coefficients from their Taylor series: their closed forms divide by `sin theta` and
/// `theta^2`, which vanish at the target (0/0 in value and NaN in every derivative there).
pub const SMALL_ANGLE: f64 = 5e-5;

/// Above `1 + cos(theta)` of this (`pi - theta` below about `1e-2`), [`placement_error`] takes
/// the rotation's axis from its symmetric part: the skew part `sin(theta) a` it uses elsewhere
/// has lost the axis's digits there (all of them at `pi`).
pub const NEAR_PI: f64 = 5e-5;

/// The SE(3) log of the frame's placement `M = (r, p)` relative to the target `M* =
/// (target_rotation, target_position)`: `log6(M*^-1 M)` with `M*^-1 M = (E, d)`, `E = T' r`,
/// `d = T' (p - p*)`, Pinocchio's `log6` with its order: the linear part `V(w)^-1 d` first,
/// then the angular part `w = log3(E) = theta a`. Zero only at the target; `0.5 |.|^2` of it
/// is Crocoddyl's frame placement cost.
///
/// With `s = vee(skew E) = sin(theta) a`, `c = (tr E - 1) / 2 = cos theta`, `n = |s|`:
/// `theta = atan2(n, c)`, `w = (theta / n) s`, and `V^-1 d = alpha d - w x d / 2 + beta (w . d)
/// w` with `alpha = (theta / 2) sin(theta) / (1 - cos theta)` and `beta = (1 - alpha) /
/// theta^2`. Three branches keep every digit (checked against Pinocchio 4.0.0's `log6` in
/// `codegen/tests/placement_log.rs`, 1e-12 relative, at angles from 1e-9 to `pi - 1e-9`):
/// - near the target (`1 - c < SMALL_ANGLE`): `theta / sin theta = 1 + n^2/6 + 3 n^4/40 + 5
///   n^6/112` (`asin(n) / n`), `alpha = 1 - t/12 - t^2/720 - t^3/30240`, `beta = 1/12 + t/720 +
///   t^2/30240` with `t = theta^2 = |w|^2`: polynomials, so the value and every derivative
///   at `theta = 0` are exact and finite (the branch not taken contributes exact zeros:
///   `guard.rs`);
/// - near `pi` (`1 + c < NEAR_PI`): `a` from the column `k` of the symmetric part `(E + E')/2
///   - c I = (1 - c) a a'` with the largest diagonal entry, signed as `s_k`;
/// - `alpha = theta (1 + c) / (2 n)` where `c >= 0` and `theta n / (2 (1 - c))` where `c < 0`
///   (equal, as `1 - c^2 = n^2`), each free of cancellation where it is used.
///
/// At `theta = pi` itself the log has two values (`+-pi a`) and is not differentiable: a
/// cost `|log6|^2` is continuous there, its derivatives are those of one side.
pub fn placement_error<'g>(
    target_rotation: &Mat3<'g>,
    target_position: &Vec3<'g>,
    r: &Mat3<'g>,
    p: &Vec3<'g>,
) -> [Expr<'g>; 6] {
    let e: Mat3<'g> =
        std::array::from_fn(|i| std::array::from_fn(|j| relative(target_rotation, r, i, j)));
    let t = target_rotation;
    let dp: Vec3<'g> = std::array::from_fn(|i| p[i] - target_position[i]);
    let d: Vec3<'g> = std::array::from_fn(|i| t[0][i] * dp[0] + t[1][i] * dp[1] + t[2][i] * dp[2]);
    log6(&e, &d)
}

/// Pinocchio's `log6` of the placement `(e, d)` (a rotation and a translation): linear part
/// first, then `log3(e)`. The formulas and branches are [`placement_error`]'s.
pub fn log6<'g>(e: &Mat3<'g>, d: &Vec3<'g>) -> [Expr<'g>; 6] {
    let s = [
        0.5 * (e[2][1] - e[1][2]),
        0.5 * (e[0][2] - e[2][0]),
        0.5 * (e[1][0] - e[0][1]),
    ];
    let ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    let c = 0.5 * (e[0][0] + e[1][1] + e[2][2]) - 0.5;
    let (small, near_pi) = (c.gt(1.0 - SMALL_ANGLE), c.lt(NEAR_PI - 1.0));
    // The closed forms, where theta is not small. Every branch is finite wherever it is not
    // taken (its divisors replaced by 1 there, or bounded away from 0), so that no NaN or inf
    // reaches the derivatives through the zeros a select gives the branch not taken.
    let n = small.select(1.0, ss).sqrt();
    let theta = n.atan2(c);
    let general: Vec3<'g> = {
        // near pi: the axis from the symmetric part's column of largest diagonal; the column
        // taken has (1 - c) b_kk >= 4/3 (1 - c > 2 - NEAR_PI, b_kk >= (1 - c) / 3), the
        // others are bounded below so as to stay finite
        let b = |i: usize, j: usize| {
            if i == j {
                e[i][i] - c
            } else {
                0.5 * (e[i][j] + e[j][i])
            }
        };
        let axis = |k: usize| -> Vec3<'g> {
            let scale = theta / ((1.0 - c) * b(k, k)).max(1.0).sqrt();
            let signed = s[k].lt(0.0).select(-scale, scale);
            [0, 1, 2].map(|i| signed * b(i, k))
        };
        let (a0, a1, a2) = (axis(0), axis(1), axis(2));
        let pick = |i: usize| {
            b(0, 0).ge(b(1, 1)).select(
                b(0, 0).ge(b(2, 2)).select(a0[i], a2[i]),
                b(1, 1).ge(b(2, 2)).select(a1[i], a2[i]),
            )
        };
        let k = theta / near_pi.select(1.0, n);
        [0, 1, 2].map(|i| near_pi.select(pick(i), k * s[i]))
    };
    // (1 + c) / n where c >= 0 (n >= sin(1e-2) there unless small), n / (1 - c) where c < 0
    // (1 - c > 1)
    let half_cot = theta * c.ge(0.0).select((1.0 + c) / n, n / (1.0 - c).max(1.0)) * 0.5;
    let theta = small.select(1.0, theta);
    // the series, near the target
    let k = 1.0 + ss * (1.0 / 6.0 + ss * (3.0 / 40.0 + ss * (5.0 / 112.0)));
    let series: Vec3<'g> = s.map(|si| k * si);
    let t2 = k * k * ss;
    let alpha_series = 1.0 - t2 * (1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0)));
    let beta_series = 1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0));
    let w: Vec3<'g> = [0, 1, 2].map(|i| small.select(series[i], general[i]));
    let alpha = small.select(alpha_series, half_cot);
    let beta = small.select(beta_series, (1.0 - half_cot) / (theta * theta));
    let wd = w[0] * d[0] + w[1] * d[1] + w[2] * d[2];
    let cross = [
        w[1] * d[2] - w[2] * d[1],
        w[2] * d[0] - w[0] * d[2],
        w[0] * d[1] - w[1] * d[0],
    ];
    let v: Vec3<'g> = [0, 1, 2].map(|i| alpha * d[i] - 0.5 * cross[i] + beta * wd * w[i]);
    [v[0], v[1], v[2], w[0], w[1], w[2]]
}
