//! The UR5 declared from its URDF (`src/models/robot_ur5.rs`): the generated derivatives
//! against central differences of its plain step (`costate::model::check`), its state
//! derivative and end-effector position against Pinocchio 4.0.0 at the fixture states of
//! `codegen/tests/fixtures/robots/ur5.json` (`peers/pinocchio_fixtures.py`), as are the other
//! calls of robot costs (`frame_rotation`, `frame_velocity` against `LOCAL_WORLD_ALIGNED`,
//! `orientation_error` and `orientation_distance` against `log3`, `gravity_torque` against
//! `computeGeneralizedGravity`), the emitted limits against the URDF's, and a DDP solve that
//! brings the end effector to a target.

use costate::ddp::{Options, Problem, Solver, WarmStart};
use costate::model::ode::{Integrator, Ode, SecondOrderOde};
use costate::model::{Dynamics, StageCost, TerminalCost, check};
use costate::nalgebra::SMatrix;
use costate::nalgebra::SVector;
use costate_tests::robot_ur5::{
    self, Arrive, Control, EFFORT_LIMIT, FRAMES, Frame, JOINTS, POSITION_LOWER, POSITION_UPPER,
    Pose, PoseEnd, PoseTask, Reach, Running, State, Ur5, VELOCITY_LIMIT,
};
use serde_json::Value;

fn fixture() -> Value {
    serde_json::from_str(include_str!("../../codegen/tests/fixtures/robots/ur5.json"))
        .expect("fixture is JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("a float")],
        other => panic!("not numbers: {other}"),
    }
}

fn six(v: &[f64]) -> [f64; 6] {
    v.try_into().expect("six entries")
}

/// The states of the fixture as (x, u): positions and velocities, Pinocchio's `tau`.
fn fixture_points(f: &Value) -> Vec<(State, Control)> {
    f["states"]
        .as_array()
        .expect("states")
        .iter()
        .map(|s| {
            (
                State {
                    q: six(&floats(&s["q"])),
                    v: six(&floats(&s["v"])),
                },
                Control {
                    tau: six(&floats(&s["tau"])),
                },
            )
        })
        .collect()
}

/// `|a - b| <= 1e-12 max(1, max |b|)`.
fn close(ours: &[f64], theirs: &[f64], what: &str) {
    let scale = theirs.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * scale,
            "{what} [{i}]: {a} vs Pinocchio's {b}"
        );
    }
}

/// `rate(x, u, p)` is `(v, aba(q, v, tau))` of Pinocchio (ur5 has no damping or friction, and
/// Pinocchio's default gravity is the model's), and `frame_position` its `oMf` translation of
/// `ee_link` and `tool0`, at the 20 fixture states.
#[test]
fn rate_and_frames_are_pinocchios() {
    let f = fixture();
    let names: Vec<&str> = f["tree"]["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|fr| fr["name"].as_str().expect("a name"))
        .collect();
    let p = Ur5::default();
    for (k, ((x, u), s)) in fixture_points(&f)
        .iter()
        .zip(f["states"].as_array().expect("states"))
        .enumerate()
    {
        let rate = robot_ur5::rate(x, u, &p);
        close(&rate.q, &x.v, &format!("state {k}: rate of q"));
        close(&rate.v, &floats(&s["aba"]), &format!("state {k}: qdd"));
        for frame in ["ee_link", "tool0", "wrist_2_link"] {
            let at = names
                .iter()
                .position(|n| *n == frame)
                .expect("in Pinocchio");
            let theirs = floats(&s["frames"][at]["translation"]);
            let ours = robot_ur5::frame_position(Frame::named(frame).expect("a frame"), x);
            close(&ours, &theirs, &format!("state {k}: {frame}"));
        }
    }
}

/// Gravity is a run-time parameter: turned off, the arm at rest without torque stays at rest.
#[test]
fn gravity_is_a_parameter() {
    let x = State {
        q: [0.1, -1.0, 0.8, 0.3, -0.2, 0.5],
        v: [0.0; 6],
    };
    let still = Ur5 { gravity: [0.0; 3] };
    let rate = robot_ur5::rate(&x, &Control::default(), &still);
    assert!(rate.v.iter().all(|a| *a == 0.0), "{:?}", rate.v);
    let falls = robot_ur5::rate(&x, &Control::default(), &Ur5::default());
    assert!(falls.v.iter().any(|a| a.abs() > 1.0), "{:?}", falls.v);
}

/// The joints, frames and limits the URDF gives (`ur5.urdf`'s `<limit>`s: +-2 pi except the
/// elbow's +-pi, 150 N m and 3.15 rad/s on the first three joints, 28 N m and 3.2 rad/s on the wrists).
#[test]
// the URDF's literals, not pi and tau
#[allow(clippy::approx_constant)]
fn names_and_limits_come_from_the_urdf() {
    assert_eq!(JOINTS[0], "shoulder_pan_joint");
    assert_eq!(JOINTS[5], "wrist_3_joint");
    assert!(FRAMES.contains(&"ee_link"));
    assert_eq!(Frame::named("ee_link").map(Frame::name), Some("ee_link"));
    assert_eq!(Frame::named("no such frame"), None);
    assert_eq!(POSITION_LOWER[2], -3.14159265359);
    assert_eq!(POSITION_UPPER[0], 6.28318530718);
    assert_eq!(EFFORT_LIMIT, [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]);
    assert_eq!(VELOCITY_LIMIT, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2]);
    assert_eq!(robot_ur5::NX, 12);
    assert_eq!(robot_ur5::NU, 6);
}

/// `fx`, `fu`, the lambda-Hessian and the costs' derivatives against central differences of
/// the plain functions, at the fixture states; the trait's step against the plain step.
#[test]
fn derivatives_match_differences_of_the_plain_step() {
    let opts = check::FdOptions::default();
    let (model, reach) = (Ur5::default(), Reach::default());
    for (k, (x, u)) in fixture_points(&fixture()).iter().take(5).enumerate() {
        let (xv, uv) = (x.to_vector(), u.to_vector());
        let lambda = SVector::<f64, 12>::from_fn(|i, _| ((i * 7 + k) % 5) as f64 - 2.0);
        check::dynamics(&model, &xv, &uv, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::second_order(&model, &xv, &uv, &lambda, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::stage_cost(&Running::new(reach), 0, &xv, &uv, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::terminal_cost(&Arrive::new(reach), &xv, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        // every robot call in a cost, at the fixture's (not small) torques
        let (pose, pose_end) = (Pose::default(), PoseEnd::default());
        check::stage_cost(&pose, 0, &xv, &uv, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        check::terminal_cost(&pose_end, &xv, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        // the generated costs are the plain bodies over the plain twins of the calls
        let (value, plain) = (
            StageCost::value(&pose, 0, &xv, &uv),
            robot_ur5::pose(x, u, &pose.inputs),
        );
        assert!(
            (value - plain).abs() <= 1e-12 * (1.0 + plain.abs()),
            "{value} vs {plain}"
        );
        let (value, plain) = (
            TerminalCost::value(&pose_end, &xv),
            robot_ur5::pose_end(x, &PoseTask::default()),
        );
        assert!(
            (value - plain).abs() <= 1e-12 * (1.0 + plain.abs()),
            "{value} vs {plain}"
        );
        let plain = robot_ur5::step(x, u, &model).to_vector();
        let generated = model.step(&xv, &uv);
        let err = (plain - generated).amax();
        assert!(err <= 1e-12 * (1.0 + plain.amax()), "step {k}: {err}");
    }
}

/// DDP from rest under gravity brings `ee_link` to a reachable target (the position at
/// another configuration) in half a second: within 5 mm, slowed below 0.5 rad/s (the
/// terminal cost weighs the speed far less than the miss).
/// Horizon, start and end-effector target of the DDP reach.
const REACH_HORIZON: usize = 50;

fn reach_start_and_task() -> (SVector<f64, 12>, Reach) {
    let x0 = State {
        q: [0.0, -1.2, 1.2, -1.5, -1.5, 0.0],
        v: [0.0; 6],
    };
    let goal = State {
        q: [0.6, -1.0, 1.5, -1.8, -1.2, 0.3],
        v: [0.0; 6],
    };
    let ee = Frame::named("ee_link").expect("a frame");
    let reach = Reach {
        target: robot_ur5::frame_position(ee, &goal),
        ..Reach::default()
    };
    (x0.to_vector(), reach)
}

/// The reach by DDP from zero torques on `model`, in `solver`.
fn solve_reach<M, S>(model: &M, solver: &mut Solver<12, 6, S>) -> costate::ddp::Solution
where
    M: costate::model::SecondOrderDynamics<12, 6>,
    S: costate::ddp::Storage,
{
    let (x0, reach) = reach_start_and_task();
    let us = vec![SVector::<f64, 6>::zeros(); REACH_HORIZON];
    solver
        .ddp(
            &Problem::new(model, &Running::new(reach), &Arrive::new(reach)),
            &x0,
            WarmStart::Controls(&us),
            &Options::default(),
        )
        .expect("a solve")
}

#[test]
fn ddp_reaches_an_end_effector_target() {
    let (_, reach) = reach_start_and_task();
    let ee = Frame::named("ee_link").expect("a frame");
    let mut solver = Solver::<12, 6>::new(REACH_HORIZON);
    let solution = solve_reach(&Ur5::default(), &mut solver);
    assert!(solution.converged(), "{solution:?}");
    let last = State::from_vector(solver.states().last().expect("T + 1 states"));
    let at = robot_ur5::frame_position(ee, &last);
    let miss = (0..3)
        .map(|i| (at[i] - reach.target[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        miss < 5e-3,
        "ee_link {miss} m from the target ({solution:?})"
    );
    let speed = last.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(speed < 0.5, "still moving at {speed} rad/s");
    println!(
        "DDP: {} iterations, cost {}, ee_link {miss} m from the target, {speed} rad/s",
        solution.iterations, solution.cost
    );
}

/// The UR5 with only the required methods of the dynamics traits: DDP computes each
/// lambda-Hessian's forward sweep again instead of keeping the derivative pass's.
struct Recomputing<'a>(&'a Ur5);

impl Dynamics<12, 6> for Recomputing<'_> {
    fn step(&self, x: &SVector<f64, 12>, u: &SVector<f64, 6>) -> SVector<f64, 12> {
        self.0.step(x, u)
    }

    fn linearize(
        &self,
        x: &SVector<f64, 12>,
        u: &SVector<f64, 6>,
        fx: &mut SMatrix<f64, 12, 12>,
        fu: &mut SMatrix<f64, 12, 6>,
    ) -> SVector<f64, 12> {
        self.0.linearize(x, u, fx, fu)
    }
}

impl costate::model::SecondOrderDynamics<12, 6> for Recomputing<'_> {
    fn lambda_hessian(
        &self,
        x: &SVector<f64, 12>,
        u: &SVector<f64, 6>,
        lambda: &SVector<f64, 12>,
        hxx: &mut SMatrix<f64, 12, 12>,
        hux: &mut SMatrix<f64, 6, 12>,
        huu: &mut SMatrix<f64, 6, 6>,
    ) {
        costate::model::SecondOrderDynamics::lambda_hessian(self.0, x, u, lambda, hxx, hux, huu);
    }
}

/// DDP on the RK4 robot keeps each knot's stage sensitivities from the derivative pass for
/// the backward pass's lambda-Hessians (on the heap, and inline where `Fixed`'s second
/// capacity covers the horizon): the same solve, to the bit, as the one that computes them
/// again at every lambda-Hessian, and again through the regularisation retries.
#[test]
fn ddp_keeps_the_stage_sensitivities_to_the_same_bits() {
    use costate::ddp::Fixed;
    use costate::model::SecondOrderDynamics;
    let model = Ur5::default();
    assert!(model.keeps_stage_sensitivities());
    assert!(!Recomputing(&model).keeps_stage_sensitivities());
    let mut kept = Solver::<12, 6>::new(REACH_HORIZON);
    let mut recomputed = Solver::<12, 6>::new(REACH_HORIZON);
    let a = solve_reach(&model, &mut kept);
    let b = solve_reach(&Recomputing(&model), &mut recomputed);
    assert!(a.converged() && a.iterations > 3, "{a:?}");
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(kept.states(), recomputed.states());
    assert_eq!(kept.controls(), recomputed.controls());
    // inline: 51 knots kept (a megabyte: on a thread with room for it), and none (the
    // default) computes them again
    let (xs, us) = (kept.states().to_vec(), kept.controls().to_vec());
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let mut inline = Solver::<12, 6, Fixed<51, 51>>::fixed();
            let c = solve_reach(&model, &mut inline);
            assert_eq!(format!("{a:?}"), format!("{c:?}"));
            assert_eq!((inline.states(), inline.controls()), (&xs[..], &us[..]));
            let mut bare = Solver::<12, 6, Fixed<51>>::fixed();
            let d = solve_reach(&model, &mut bare);
            assert_eq!(format!("{a:?}"), format!("{d:?}"));
            assert_eq!((bare.states(), bare.controls()), (&xs[..], &us[..]));
        })
        .expect("a thread")
        .join()
        .expect("the same solves inline");
}

/// `frame_rotation` is Pinocchio's `oMf` rotation, `frame_velocity` its `getFrameVelocity(..,
/// LOCAL_WORLD_ALIGNED)`, the orientation error and distance from the identity `sin(theta) a`
/// and `1 - cos(theta)` of its `log3(oMf.rotation) = theta a`, and `gravity_torque` its
/// `computeGeneralizedGravity`, at the 20 fixture states (Pinocchio's default gravity is the
/// one `gravity_torque` uses).
#[test]
fn robot_calls_are_pinocchios() {
    let f = fixture();
    let names: Vec<&str> = f["tree"]["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|fr| fr["name"].as_str().expect("a name"))
        .collect();
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for (k, ((x, _), s)) in fixture_points(&f)
        .iter()
        .zip(f["states"].as_array().expect("states"))
        .enumerate()
    {
        let tau = robot_ur5::gravity_torque(x);
        close(
            &tau,
            &floats(&s["gravity"]),
            &format!("state {k}: gravity torque"),
        );
        for frame in ["ee_link", "tool0", "wrist_2_link", "shoulder_link"] {
            let at = names
                .iter()
                .position(|n| *n == frame)
                .expect("in Pinocchio");
            let theirs = &s["frames"][at];
            let ours = Frame::named(frame).expect("a frame");
            let context = format!("state {k}: {frame}");
            let r = robot_ur5::frame_rotation(ours, x);
            close(
                r.as_flattened(),
                &floats(&theirs["rotation"]),
                &format!("{context} rotation"),
            );
            close(
                &robot_ur5::frame_velocity(ours, x),
                &floats(&theirs["velocity_world_aligned"]),
                &format!("{context} velocity"),
            );
            let w = floats(&theirs["log3"]);
            let theta = w.iter().map(|c| c * c).sum::<f64>().sqrt();
            // within 0.1 of pi log3's theta has lost digits (sin theta / theta amplifies
            // them): there the error is checked by the known turns of the next test
            if theta > std::f64::consts::PI - 0.1 {
                continue;
            }
            let sine: Vec<f64> = w.iter().map(|c| theta.sin() / theta * c).collect();
            close(
                &robot_ur5::orientation_error(ours, x, identity),
                &sine,
                &format!("{context} orientation error"),
            );
            close(
                &[robot_ur5::orientation_distance(ours, x, identity)],
                &[1.0 - theta.cos()],
                &format!("{context} orientation distance"),
            );
        }
    }
}

/// `R` rotated by `theta` about the unit `axis` in its own axes: `R exp(theta [axis]x)`.
fn turned(r: [[f64; 3]; 3], axis: [f64; 3], theta: f64) -> [[f64; 3]; 3] {
    let [x, y, z] = axis;
    let (s, c) = theta.sin_cos();
    let k = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
    // Rodrigues: I + sin K + (1 - cos) K^2
    let turn: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let kk: f64 = (0..3).map(|m| k[i][m] * k[m][j]).sum();
            f64::from(u8::from(i == j)) + s * k[i][j] + (1.0 - c) * kk
        })
    });
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|m| r[i][m] * turn[m][j]).sum()))
}

/// With the target `T = R exp(-theta [a]x)` (so `E = T' R` turns by `theta` about `a`), the
/// error is `sin(theta) a` and the distance `1 - cos(theta)`, a target given by rows or as its
/// 9 entries alike; at `theta = pi` the error vanishes and the distance is 2, its maximum.
#[test]
fn orientation_error_and_distance_of_a_known_turn() {
    let x = fixture_points(&fixture())[3].0;
    let ee = Frame::named("ee_link").expect("a frame");
    let r = robot_ur5::frame_rotation(ee, &x);
    let norm = 6.0f64.sqrt();
    let axis = [1.0 / norm, 2.0 / norm, -1.0 / norm];
    for theta in [1e-3, 0.3, 1.0, 2.5, std::f64::consts::PI] {
        let target = turned(r, axis, -theta);
        let e = robot_ur5::orientation_error(ee, &x, target);
        let flat: [f64; 9] = target.as_flattened().try_into().expect("nine");
        assert_eq!(e, robot_ur5::orientation_error(ee, &x, flat));
        for i in 0..3 {
            let want = theta.sin() * axis[i];
            assert!(
                (e[i] - want).abs() < 1e-14,
                "theta {theta}: e[{i}] {} vs {want}",
                e[i]
            );
        }
        let d = robot_ur5::orientation_distance(ee, &x, target);
        assert!(
            (d - (1.0 - theta.cos())).abs() < 1e-14,
            "theta {theta}: distance {d}"
        );
    }
}

/// `gravity_torque` is the control that holds the arm: at rest, the accelerations under it
/// vanish (ur5 has no damping or friction), while the arm falls without it.
#[test]
fn gravity_torque_holds_the_arm_at_rest() {
    for (x, _) in fixture_points(&fixture()).iter().take(5) {
        let rest = State {
            q: x.q,
            v: [0.0; 6],
        };
        let hold = Control {
            tau: robot_ur5::gravity_torque(&rest),
        };
        let rate = robot_ur5::rate(&rest, &hold, &Ur5::default());
        assert!(rate.v.iter().all(|a| a.abs() < 1e-9), "{:?}", rate.v);
    }
}

/// The plain `placement_log` is Pinocchio 4.0.0's `log6` at the placements of
/// `codegen/tests/fixtures/log6.json` (`peers/log6_fixtures.py`: random angles, tiny ones from
/// 1e-9, both sides of the Taylor branch's threshold, near pi to `pi - 1e-9`), 1e-12
/// relative, as the symbolic one is in `codegen/tests/placement_log.rs`.
#[test]
fn placement_log_is_pinocchios() {
    let f: Value =
        serde_json::from_str(include_str!("../../codegen/tests/fixtures/log6.json")).expect("JSON");
    let cases = f["cases"].as_array().expect("cases");
    assert!(cases.len() > 60);
    for case in cases {
        let m = floats(&case["rotation"]);
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[3 * i + j]));
        let p: [f64; 3] = floats(&case["translation"]).try_into().expect("three");
        let theirs = floats(&case["log6"]);
        let ours = robot_ur5::placement_log(r, p);
        let scale = theirs.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
        let err = ours
            .iter()
            .zip(&theirs)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            err <= 1e-12 * scale,
            "theta {}: {ours:?} vs {theirs:?}",
            case["theta"]
        );
    }
}

/// With the target placement `M* = M exp(-xi)` for a known turn `theta a` and offset `d` of the
/// frame in the target's axes, `placement_error` is `log6((exp(theta [a]x), d))`: its angular
/// part `theta a`, at angles from 1e-9 (the Taylor branch) to `pi - 1e-6` (the symmetric part's
/// axis), a target by rows or as its 9 entries alike.
#[test]
fn placement_error_of_a_known_turn() {
    let x = fixture_points(&fixture())[3].0;
    let ee = Frame::named("ee_link").expect("a frame");
    let (r, p) = (
        robot_ur5::frame_rotation(ee, &x),
        robot_ur5::frame_position(ee, &x),
    );
    let norm = 6.0f64.sqrt();
    let axis = [1.0 / norm, 2.0 / norm, -1.0 / norm];
    let d = [0.05, -0.02, 0.1];
    for theta in [1e-9, 1e-5, 1e-3, 0.3, 1.0, 2.5, std::f64::consts::PI - 1e-6] {
        let target = turned(r, axis, -theta);
        // p* = p - T d, so that T' (p - p*) = d
        let position: [f64; 3] =
            std::array::from_fn(|i| p[i] - (0..3).map(|j| target[i][j] * d[j]).sum::<f64>());
        let e = robot_ur5::placement_error(ee, &x, target, position);
        let flat: [f64; 9] = target.as_flattened().try_into().expect("nine");
        assert_eq!(e, robot_ur5::placement_error(ee, &x, flat, position));
        for i in 0..3 {
            let want = theta * axis[i];
            // the rotations' rounding, amplified by 1 / theta in the axis
            assert!(
                (e[3 + i] - want).abs() < 1e-15 * (1.0 + 1.0 / theta.sin()) * theta,
                "theta {theta}: w[{i}] {} vs {want}",
                e[3 + i]
            );
        }
        let relative = turned(
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            axis,
            theta,
        );
        let want = robot_ur5::placement_log(relative, d);
        for i in 0..3 {
            assert!(
                (e[i] - want[i]).abs() < 1e-12,
                "theta {theta}: v[{i}] {} vs {}",
                e[i],
                want[i]
            );
        }
    }
}

/// The placement cost's derivatives at its own target (`theta` about 1e-16: the Taylor branch,
/// where the closed forms are 0/0) and a millimetre and a milliradian off it, against central
/// differences, and the generated value against the plain body.
#[test]
fn placement_cost_derivatives_at_the_target() {
    let opts = check::FdOptions::default();
    let ee = Frame::named("ee_link").expect("a frame");
    for (k, (x, u)) in fixture_points(&fixture()).iter().take(4).enumerate() {
        let (xv, uv) = (x.to_vector(), u.to_vector());
        let r = robot_ur5::frame_rotation(ee, x);
        let p = robot_ur5::frame_position(ee, x);
        for (offset, turn) in [(0.0, 0.0), (1e-3, 1e-3)] {
            let target = turned(r, [0.0, 0.6, 0.8], turn);
            let inputs = PoseTask {
                rotation: target.as_flattened().try_into().expect("nine"),
                position: [p[0] + offset, p[1], p[2] - offset],
                turn: 0.0,
                align: 0.0,
                still: 0.0,
                hold: 0.0,
                place: 1.0,
            };
            let pose = Pose::new(inputs);
            check::stage_cost(&pose, 0, &xv, &uv, &opts)
                .unwrap()
                .ensure(1e-6)
                .unwrap_or_else(|e| panic!("state {k}, offset {offset}: {e}"));
            let (value, plain) = (
                StageCost::value(&pose, 0, &xv, &uv),
                robot_ur5::pose(x, u, &inputs),
            );
            assert!(
                (value - plain).abs() <= 1e-12 * (1.0 + plain.abs()),
                "{value} vs {plain}"
            );
        }
    }
}

/// An ODE as the two-stage semi-implicit Euler sweep sees one that does not say its position
/// rates are its velocities.
struct TwoStage<'a>(&'a Ur5);

impl Ode<12, 6> for TwoStage<'_> {
    fn rate(&self, x: &SVector<f64, 12>, u: &SVector<f64, 6>) -> SVector<f64, 12> {
        self.0.rate(x, u)
    }

    fn rate_jacobians(
        &self,
        x: &SVector<f64, 12>,
        u: &SVector<f64, 6>,
        fx: &mut SMatrix<f64, 12, 12>,
        fu: &mut SMatrix<f64, 12, 6>,
    ) -> SVector<f64, 12> {
        self.0.rate_jacobians(x, u, fx, fu)
    }
}

impl SecondOrderOde<12, 6> for TwoStage<'_> {
    fn rate_lambda_hessian(
        &self,
        x: &SVector<f64, 12>,
        u: &SVector<f64, 6>,
        mu: &SVector<f64, 12>,
        hxx: &mut SMatrix<f64, 12, 12>,
        hux: &mut SMatrix<f64, 6, 12>,
        huu: &mut SMatrix<f64, 6, 6>,
    ) {
        self.0.rate_lambda_hessian(x, u, mu, hxx, hux, huu);
    }
}

/// The macro sees that a robot's position rates are its velocities, and semi-implicit Euler
/// then runs one stage instead of two: the step, its Jacobians and its lambda-Hessian are
/// the two-stage sweep's to the bit, at every fixture state.
#[test]
fn semi_implicit_euler_runs_one_stage_on_a_robot_to_the_same_bits() {
    let model = Ur5::default();
    assert!(model.position_rates_are_velocities());
    assert!(!TwoStage(&model).position_rates_are_velocities());
    let scheme = Integrator::SemiImplicitEuler;
    let dt = 0.01;
    for (k, (x, u)) in fixture_points(&fixture()).iter().enumerate() {
        let (x, u) = (x.to_vector(), u.to_vector());
        let lambda = SVector::<f64, 12>::from_fn(|i, _| ((i * 7 + k) % 5) as f64 - 2.0);
        let generic = TwoStage(&model);
        assert_eq!(
            scheme.step(&model, dt, &x, &u),
            scheme.step(&generic, dt, &x, &u)
        );
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        let (mut gx, mut gu) = (SMatrix::zeros(), SMatrix::zeros());
        let next = scheme.linearize(&model, dt, &x, &u, &mut fx, &mut fu);
        assert_eq!(
            next,
            scheme.linearize(&generic, dt, &x, &u, &mut gx, &mut gu)
        );
        assert_eq!((fx, fu), (gx, gu), "state {k}");
        let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        let (mut gxx, mut gux, mut guu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        scheme.lambda_hessian(&model, dt, &x, &u, &lambda, &mut hxx, &mut hux, &mut huu);
        scheme.lambda_hessian(&generic, dt, &x, &u, &lambda, &mut gxx, &mut gux, &mut guu);
        assert_eq!((hxx, hux, huu), (gxx, gux, guu), "state {k}");
        assert!(hxx.amax() > 0.0, "a curved step");
    }
}
