//! The rigid-body engine (`costate_codegen::rigid`) against Pinocchio 4.0.0 on arms of
//! example-robot-data 6.0.0 (panda with its hand rigid, ur5; talos_left_arm in the ignored
//! tests, see below), a synthetic branched tree (`branched`) and the small tree of the DSL's
//! robot tests (`slider`): the fixtures
//! `fixtures/robots/<name>.json` of `peers/pinocchio_fixtures.py` hold Pinocchio's model of the
//! committed URDF (`fixtures/robots/<name>.urdf`) and, at 20 seeded random states, every
//! frame's placement (`data.oMf`) and LOCAL velocity, `M(q)` (`crba`), `rnea` and
//! `computeRNEADerivatives`, `aba` and `computeABADerivatives` (`ddq_dq`, `ddq_dv`, `Minv`);
//! panda's and ur5's also each frame's LOCAL_WORLD_ALIGNED velocity, the `log3` of its
//! rotation (against `rigid::orientation`'s error and distance from the identity) and
//! `computeGeneralizedGravity`.
//! The tree is built from Pinocchio's model dump (the URDF reader of `model-dsl` is checked
//! against the same dump there); our side is evaluated by the interpreter (`Tape`) and
//! differentiated by the engine's `jacobian`. Agreement: 1e-12 relative to each quantity's
//! largest entry (at least 1).
//!
//! A payload at a frame (`RigidBody::add_payload`) against Pinocchio's model with the point
//! mass appended to the frame's joint (`<name>_payload.json`): RNEA, `M(q)`, ABA.
//!
//! Also: ABA equals CRBA + `L D L'`; energy is conserved under zero torque (RK4); the
//! axis-aligned joints cost less than a general axis; the tree's validation errors.
//!
//! Ignored (run by hand). talos_left_arm is not committed: its URDF's own header says
//! CC BY-NC-ND 3.0 (no derivatives), so its stripped copy and fixture are written only by
//! `~/.cache/costate-peers/venv-crocoddyl/bin/python peers/pinocchio_fixtures.py [--states 100]
//! --out DIR` and read from `COSTATE_PINOCCHIO_FIXTURES=DIR`:
//! - `talos_left_arm_matches_pinocchio`: `COSTATE_PINOCCHIO_FIXTURES=DIR cargo test -p
//!   costate-codegen --release --test rigid_body -- --ignored talos`;
//! - `pinocchio_100_states`: the same checks at 100 states for every robot (`--states 100`):
//!   `COSTATE_PINOCCHIO_FIXTURES=DIR cargo test -p costate-codegen --release --test rigid_body
//!   -- --ignored pinocchio_100_states`;
//! - `op_count_table`: op counts (built and emitted) and expansion times of ABA and
//!   CRBA + `L D L'`, of their Jacobians and of their lambda-Hessians, panda truncated to 2..7 DoF, ur5
//!   and (with `COSTATE_PINOCCHIO_FIXTURES`) talos_left_arm:
//!   `cargo test -p costate-codegen --release --test rigid_body -- --ignored --nocapture
//!   op_count_table`.

use std::time::Instant;

use costate_codegen::rigid::{
    Axis, Body, Frame, FrameKind, Inertia, JointKind, Limits, Placement, RigidBody, Transform,
    Tree, TreeError, orientation_distance, orientation_error,
};
use costate_codegen::{Expr, FunctionBuilder, Graph, Tape};
use serde_json::Value;

const ROBOTS: [&str; 4] = ["panda", "ur5", "talos_left_arm", "branched"];

fn committed(name: &str) -> Value {
    let text = match name {
        "panda" => include_str!("fixtures/robots/panda.json"),
        "ur5" => include_str!("fixtures/robots/ur5.json"),
        "branched" => include_str!("fixtures/robots/branched.json"),
        "slider" => include_str!("fixtures/robots/slider.json"),
        "panda_payload" => include_str!("fixtures/robots/panda_payload.json"),
        "slider_payload" => include_str!("fixtures/robots/slider_payload.json"),
        _ => unreachable!("no fixture {name}"),
    };
    serde_json::from_str(text).expect("fixture is JSON")
}

/// A fixture `peers/pinocchio_fixtures.py --out DIR` wrote, read from
/// `COSTATE_PINOCCHIO_FIXTURES=DIR` (talos_left_arm's, whose licence forbids committing it).
fn external(name: &str) -> Value {
    let dir = std::env::var("COSTATE_PINOCCHIO_FIXTURES")
        .expect("COSTATE_PINOCCHIO_FIXTURES=DIR (peers/pinocchio_fixtures.py --out DIR)");
    let text = std::fs::read_to_string(format!("{dir}/{name}.json")).expect("a fixture");
    serde_json::from_str(&text).expect("fixture is JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("a float")],
        other => panic!("not a number or array: {other}"),
    }
}

fn vec3(v: &Value) -> [f64; 3] {
    floats(v).try_into().expect("3 entries")
}

fn mat3(v: &Value) -> [[f64; 3]; 3] {
    let f = floats(v);
    std::array::from_fn(|i| std::array::from_fn(|j| f[3 * i + j]))
}

fn transform(v: &Value) -> Transform {
    Transform {
        rotation: mat3(&v["rotation"]),
        translation: vec3(&v["translation"]),
    }
}

fn parent(v: &Value) -> Option<usize> {
    let p = v.as_i64().expect("an integer");
    (p >= 0).then_some(p as usize)
}

/// The tree of Pinocchio's model dump.
fn tree_of(fixture: &Value) -> Tree {
    let frames: Vec<Frame> = fixture["tree"]["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| Frame {
            name: f["name"].as_str().expect("name").to_owned(),
            kind: match f["type"].as_str().expect("type") {
                "JOINT" => FrameKind::Joint,
                "FIXED_JOINT" => FrameKind::FixedJoint,
                "BODY" => FrameKind::Link,
                other => panic!("frame type {other}"),
            },
            parent: parent(&f["parent"]),
            placement: transform(&f["placement"]),
        })
        .collect();
    let bodies = fixture["tree"]["joints"]
        .as_array()
        .expect("joints")
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let link = frames
                .iter()
                .find(|f| f.kind == FrameKind::Link && f.parent == Some(i))
                .expect("a link per joint");
            Body {
                joint: j["name"].as_str().expect("name").to_owned(),
                link: link.name.clone(),
                parent: parent(&j["parent"]),
                kind: match j["kind"].as_str().expect("kind") {
                    "revolute" => JointKind::Revolute,
                    "prismatic" => JointKind::Prismatic,
                    other => panic!("joint kind {other}"),
                },
                axis: Axis::new(vec3(&j["axis"])).expect("an axis"),
                placement: transform(&j["placement"]),
                inertia: Inertia {
                    mass: j["mass"].as_f64().expect("mass"),
                    com: vec3(&j["com"]),
                    inertia_com: mat3(&j["inertia_com"]),
                },
                damping: j["damping"].as_f64().expect("damping"),
                friction: j["friction"].as_f64().expect("friction"),
                limits: Limits {
                    lower: j["lower"].as_f64().expect("lower"),
                    upper: j["upper"].as_f64().expect("upper"),
                    velocity: j["velocity"].as_f64().expect("velocity"),
                    effort: j["effort"].as_f64().expect("effort"),
                },
            }
        })
        .collect();
    Tree::new(bodies, frames).expect("Pinocchio's tree is valid")
}

/// Symbols `q`, `v`, `u` (accelerations or torques) and the robot under Pinocchio's gravity.
struct Setup<'g, 't> {
    q: Vec<Expr<'g>>,
    v: Vec<Expr<'g>>,
    u: Vec<Expr<'g>>,
    robot: RigidBody<'g, 't>,
}

fn setup<'g, 't>(g: &'g Graph, tree: &'t Tree, fixture: &Value) -> Setup<'g, 't> {
    let n = tree.dof();
    let (q, v, u) = (g.symbols("q", n), g.symbols("v", n), g.symbols("u", n));
    let gravity = vec3(&fixture["gravity"]).map(|x| g.constant(x));
    let robot = g.rigid_body(tree, &q, &v, gravity).expect("lengths fit");
    Setup { q, v, u, robot }
}

fn inputs<'g>(s: &Setup<'g, '_>) -> Vec<Expr<'g>> {
    [&s.q[..], &s.v, &s.u].concat()
}

/// `|ours - theirs| <= 1e-12 max(1, max |theirs|)`, entry by entry.
fn close(ours: &[f64], theirs: &[f64], what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    let scale = theirs.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * scale,
            "{what}[{k}]: ours {a}, Pinocchio {b} (scale {scale})"
        );
    }
}

/// A tape of named groups of outputs; `check` evaluates it at a state and compares each group.
struct Checks {
    tape: Tape,
    groups: Vec<(String, usize)>,
}

impl Checks {
    fn new<'g>(g: &'g Graph, groups: Vec<(String, Vec<Expr<'g>>)>, inputs: &[Expr<'g>]) -> Self {
        let outputs: Vec<Expr<'g>> = groups.iter().flat_map(|(_, e)| e.iter().copied()).collect();
        Checks {
            tape: g.tape(&outputs, inputs).expect("a tape"),
            groups: groups.into_iter().map(|(n, e)| (n, e.len())).collect(),
        }
    }

    fn check(&self, at: &[f64], theirs: impl Fn(&str) -> Vec<f64>, context: &str) {
        let values = self.tape.eval(at).expect("inputs fit");
        let mut offset = 0;
        for (name, len) in &self.groups {
            let ours = &values[offset..offset + len];
            close(ours, &theirs(name), &format!("{context} {name}"));
            offset += len;
        }
    }
}

fn placement_entries<'g>(m: &costate_codegen::rigid::Placement<'g>) -> Vec<Expr<'g>> {
    m.rotation
        .iter()
        .flatten()
        .chain(&m.translation)
        .copied()
        .collect()
}

fn state_floats(state: &Value, keys: [&str; 3]) -> Vec<f64> {
    keys.iter().flat_map(|k| floats(&state[*k])).collect()
}

/// Whether a fixture holds the quantities `peers/pinocchio_fixtures.py` records since the
/// robot costs (world-aligned velocities, `log3`, gravity torques): `branched.json` and
/// fixtures written before do not.
fn has_cost_terms(fixture: &Value) -> bool {
    !fixture["states"][0]["frames"][0]["log3"].is_null()
}

/// Frames (placement and velocity; with `costs`, the world-aligned velocity and the
/// orientation errors from the identity) and `M(q)`, with `u` unused.
fn kinematics_checks<'g>(g: &'g Graph, s: &Setup<'g, '_>, costs: bool) -> Checks {
    let mut groups = Vec::new();
    let identity = Placement::identity(g).rotation;
    for k in 0..s.robot.tree().frames().len() {
        let f = s.robot.frame_state(k).expect("a frame");
        groups.push((
            format!("frame {k} placement"),
            placement_entries(&f.placement),
        ));
        let vel = [f.velocity.linear, f.velocity.angular].concat();
        groups.push((format!("frame {k} velocity"), vel));
        if costs {
            let aligned = f.world_aligned_velocity();
            let vel = [aligned.linear, aligned.angular].concat();
            groups.push((format!("frame {k} velocity_world_aligned"), vel));
            let r = &f.placement.rotation;
            let mut error = orientation_error(&identity, r).to_vec();
            error.push(orientation_distance(&identity, r));
            groups.push((format!("frame {k} orientation"), error));
        }
    }
    groups.push(("mass".into(), s.robot.crba().to_matrix().entries().to_vec()));
    Checks::new(g, groups, &inputs(s))
}

fn kinematics_reference(state: &Value) -> impl Fn(&str) -> Vec<f64> + '_ {
    move |name: &str| {
        if name == "mass" {
            return floats(&state["mass"]);
        }
        let mut words = name.split(' ');
        let k: usize = words
            .nth(1)
            .and_then(|w| w.parse().ok())
            .expect("frame index");
        let frame = &state["frames"][k];
        match words.next() {
            Some("placement") => {
                [floats(&frame["rotation"]), floats(&frame["translation"])].concat()
            }
            Some("orientation") => {
                // Pinocchio's log3 w = theta a: the error is sin(theta) a, the distance 1 - cos.
                // Within 0.1 of pi, log3's theta has lost digits (sin theta / theta amplifies
                // them), so the error there is the skew part of Pinocchio's oMf rotation.
                let w = floats(&frame["log3"]);
                let theta = w.iter().map(|x| x * x).sum::<f64>().sqrt();
                let mut out: Vec<f64> = if theta > std::f64::consts::PI - 0.1 {
                    let r = mat3(&frame["rotation"]);
                    let skew = |i: usize, j: usize| 0.5 * (r[i][j] - r[j][i]);
                    vec![skew(2, 1), skew(0, 2), skew(1, 0)]
                } else {
                    let scale = if theta > 0.0 {
                        theta.sin() / theta
                    } else {
                        1.0
                    };
                    w.iter().map(|x| scale * x).collect()
                };
                out.push(1.0 - theta.cos());
                out
            }
            Some(key) => floats(&frame[key]),
            None => panic!("a frame check names its quantity"),
        }
    }
}

/// RNEA and its Jacobians at `(q, v, u = a)`.
fn rnea_checks<'g>(g: &'g Graph, s: &Setup<'g, '_>, costs: bool) -> Checks {
    let tau = s.robot.rnea(&s.u).expect("lengths fit");
    let dq = g.jacobian(&tau, &s.q).expect("symbols");
    let dv = g.jacobian(&tau, &s.v).expect("symbols");
    let mut groups = vec![
        ("rnea".into(), tau),
        ("rnea_dq".into(), dq.entries().to_vec()),
        ("rnea_dv".into(), dv.entries().to_vec()),
    ];
    if costs {
        groups.push(("gravity".into(), s.robot.gravity_torques()));
    }
    Checks::new(g, groups, &inputs(s))
}

/// ABA, CRBA + LDL, and ABA's Jacobians at `(q, v, u = tau)`.
fn aba_checks<'g>(g: &'g Graph, s: &Setup<'g, '_>) -> Checks {
    let qdd = s.robot.aba(&s.u).expect("lengths fit");
    let ldl = s.robot.forward_dynamics_ldl(&s.u).expect("lengths fit");
    let groups = vec![
        (
            "aba_dq".into(),
            g.jacobian(&qdd, &s.q).expect("symbols").entries().to_vec(),
        ),
        (
            "aba_dv".into(),
            g.jacobian(&qdd, &s.v).expect("symbols").entries().to_vec(),
        ),
        (
            "minv".into(),
            g.jacobian(&qdd, &s.u).expect("symbols").entries().to_vec(),
        ),
        ("aba".into(), qdd),
        ("ldl".into(), ldl),
    ];
    Checks::new(g, groups, &inputs(s))
}

fn check_all(fixture: &Value) {
    let name = fixture["robot"].as_str().expect("robot");
    let tree = tree_of(fixture);
    let g = Graph::new();
    let s = setup(&g, &tree, fixture);
    let costs = has_cost_terms(fixture);
    let kin = kinematics_checks(&g, &s, costs);
    let rnea = rnea_checks(&g, &s, costs);
    let aba = aba_checks(&g, &s);
    let states = fixture["states"].as_array().expect("states");
    assert!(!states.is_empty());
    for (k, state) in states.iter().enumerate() {
        let context = format!("{name} state {k}");
        kin.check(
            &state_floats(state, ["q", "v", "a"]),
            kinematics_reference(state),
            &context,
        );
        rnea.check(
            &state_floats(state, ["q", "v", "a"]),
            |n| floats(&state[n]),
            &context,
        );
        let at = state_floats(state, ["q", "v", "tau"]);
        aba.check(
            &at,
            |n| floats(&state[if n == "ldl" { "aba" } else { n }]),
            &context,
        );
    }
}

#[test]
fn panda_matches_pinocchio() {
    check_all(&committed("panda"));
}

#[test]
fn ur5_matches_pinocchio() {
    check_all(&committed("ur5"));
}

/// talos_left_arm (not committed; see the module docs for the command).
#[test]
#[ignore = "needs COSTATE_PINOCCHIO_FIXTURES (peers/pinocchio_fixtures.py --out DIR)"]
fn talos_left_arm_matches_pinocchio() {
    check_all(&external("talos_left_arm"));
}

/// A tree, not a chain: two branches off one body and one off another, unaligned and
/// negative axes (Pinocchio's `RevoluteUnaligned`, `PrismaticUnaligned`), `PZ`, fixed joints
/// carrying mass into a body and into the base.
#[test]
fn branched_tree_matches_pinocchio() {
    check_all(&committed("branched"));
}

/// The small tree of the DSL's robot tests (`slider.urdf`): a revolute joint, a prismatic one
/// and a fixed tool.
#[test]
fn slider_matches_pinocchio() {
    check_all(&committed("slider"));
}

/// A payload at a named frame (`RigidBody::add_payload`, mass and centre of mass symbols, as
/// the DSL's run-time parameters are) against Pinocchio's model with that point mass appended
/// to the frame's parent joint (`appendBodyToJoint` at the frame's placement,
/// `<robot>_payload.json` of `peers/pinocchio_fixtures.py`): RNEA, `M(q)` and ABA at its 20
/// states, on panda (`panda_hand_tcp`) and the slider (`tool`); the same model with the
/// mass set to zero is the robot without payload, Pinocchio's plain fixture.
#[test]
fn payload_matches_pinocchio() {
    for name in ["panda", "slider"] {
        let (fixture, payload) = (committed(name), committed(&format!("{name}_payload")));
        let tree = tree_of(&fixture);
        let g = Graph::new();
        let mut s = setup(&g, &tree, &fixture);
        let (mass, com) = (g.symbol("mass"), g.symbols("com", 3));
        let frame = payload["frame"].as_str().expect("a frame");
        s.robot
            .add_payload(frame, mass, [com[0], com[1], com[2]])
            .expect("a frame of the tree");
        let mut outputs = s.robot.rnea(&s.u).expect("fits");
        outputs.extend(s.robot.crba().to_matrix().entries());
        outputs.extend(s.robot.aba(&s.u).expect("fits"));
        let tape = g
            .tape(&outputs, &[&inputs(&s)[..], &[mass], &com].concat())
            .expect("a tape");
        let n = tree.dof();
        let parameters = [
            &[payload["mass"].as_f64().expect("mass")][..],
            &floats(&payload["com"]),
        ]
        .concat();
        let check = |state: &Value, parameters: &[f64], context: &str| {
            let mut at = state_floats(state, ["q", "v", "a"]);
            at.extend(parameters);
            let values = tape.eval(&at).expect("fits");
            close(
                &values[..n],
                &floats(&state["rnea"]),
                &format!("{context} rnea"),
            );
            close(
                &values[n..n + n * n],
                &floats(&state["mass"]),
                &format!("{context} mass"),
            );
            let mut at = state_floats(state, ["q", "v", "tau"]);
            at.extend(parameters);
            let values = tape.eval(&at).expect("fits");
            close(
                &values[n + n * n..],
                &floats(&state["aba"]),
                &format!("{context} aba"),
            );
        };
        let states = payload["states"].as_array().expect("states");
        assert_eq!(states.len(), 20);
        for (k, state) in states.iter().enumerate() {
            check(state, &parameters, &format!("{name} payload state {k}"));
        }
        // without its mass the payload is gone, wherever its centre
        for (k, state) in fixture["states"]
            .as_array()
            .expect("states")
            .iter()
            .enumerate()
        {
            check(state, &[0.0, 0.3, -0.2, 0.1], &format!("{name} state {k}"));
        }
    }
}

#[test]
#[ignore = "needs COSTATE_PINOCCHIO_FIXTURES (peers/pinocchio_fixtures.py --states 100)"]
fn pinocchio_100_states() {
    for name in ROBOTS {
        let fixture = external(name);
        assert_eq!(fixture["states"].as_array().map(Vec::len), Some(100));
        check_all(&fixture);
    }
}

/// `1/2 v' M v` by the CRBA equals the bodies' kinetic energies summed; then half a second
/// of RK4 under zero torque (no damping) conserves kinetic plus potential energy up to RK4's
/// error: the drift is small and shrinks as `dt^4` (at least 10x when `dt` halves).
#[test]
fn energy_is_conserved_under_zero_torque() {
    let fixture = committed("panda");
    let tree = tree_of(&fixture);
    let g = Graph::new();
    let s = setup(&g, &tree, &fixture);
    let n = tree.dof();
    let zero = vec![g.constant(0.0); n];
    let qdd = s.robot.aba(&zero).expect("lengths fit");
    let qv = [&s.q[..], &s.v].concat();
    let rate = g.tape(&qdd, &qv).expect("a tape");
    let m = s.robot.crba();
    let mv = m.mul_vec(&s.v).expect("lengths fit");
    let quadratic = 0.5 * g.dot(&s.v, &mv).expect("lengths fit");
    let kinetic = s.robot.kinetic_energy();
    let energy = kinetic + s.robot.potential_energy();
    let energies = g.tape(&[energy, kinetic, quadratic], &qv).expect("a tape");

    let state = &fixture["states"][0];
    let x0 = state_floats(state, ["q", "v", "v"])[..2 * n].to_vec();
    let e = energies.eval(&x0).expect("inputs fit");
    let e0 = e[0];
    assert!(
        (e[1] - e[2]).abs() <= 1e-13 * e[1].abs().max(1.0),
        "kinetic {} vs 1/2 v'Mv {}",
        e[1],
        e[2]
    );
    let f = |x: &[f64]| -> Vec<f64> {
        let a = rate.eval(x).expect("inputs fit");
        [&x[n..], &a[..]].concat()
    };
    // the largest |E - E0| over 0.5 s and the largest kinetic energy
    let simulate = |dt: f64| -> (f64, f64) {
        let mut x = x0.clone();
        let (mut drift, mut swing) = (0.0f64, 0.0f64);
        for _ in 0..(0.5 / dt).round() as usize {
            let at = |k: &[f64], h: f64| -> Vec<f64> {
                x.iter().zip(k).map(|(a, b)| a + h * b).collect()
            };
            let k1 = f(&x);
            let k2 = f(&at(&k1, dt / 2.0));
            let k3 = f(&at(&k2, dt / 2.0));
            let k4 = f(&at(&k3, dt));
            for i in 0..2 * n {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let e = energies.eval(&x).expect("inputs fit");
            drift = drift.max((e[0] - e0).abs());
            swing = swing.max(e[1]);
        }
        (drift, swing)
    };
    let (coarse, swing) = simulate(2e-3);
    let (fine, _) = simulate(1e-3);
    // the arm moved: the test is not conserving a state at rest
    assert!(swing > 1.0, "kinetic energy stayed at {swing}");
    assert!(
        fine <= 1e-6 * swing,
        "energy drifted by {fine} (kinetic energy up to {swing})"
    );
    assert!(
        coarse / fine > 10.0,
        "drift {coarse} at dt = 2e-3, {fine} at 1e-3: not RK4's error"
    );
}

/// The lambda-Hessian `d^2 (lambda' qdd) / dz^2`, `z = (q, v, tau)`, of the ABA (the
/// second-order term of DDP) against central differences of the engine's Jacobian, on the
/// branched tree at a fixture state.
#[test]
fn aba_lambda_hessian_matches_differences_of_the_jacobian() {
    let fixture = committed("branched");
    let tree = tree_of(&fixture);
    let g = Graph::new();
    let s = setup(&g, &tree, &fixture);
    let n = tree.dof();
    let lambda = g.symbols("lambda", n);
    let qdd = s.robot.aba(&s.u).expect("lengths fit");
    let z = inputs(&s);
    let jac = g.jacobian(&qdd, &z).expect("symbols");
    let hess = g.lambda_hessian(&qdd, &lambda, &z).expect("symbols");
    let zl = [&z[..], &lambda].concat();
    let jac_tape = g.tape(jac.entries(), &z).expect("a tape");
    let hess_tape = g.tape(hess.lower(), &zl).expect("a tape");
    let state = &fixture["states"][3];
    let at = state_floats(state, ["q", "v", "tau"]);
    let lam: Vec<f64> = (0..n).map(|i| 0.5 - 0.3 * i as f64).collect();
    let ours = hess_tape
        .eval(&[&at[..], &lam].concat())
        .expect("inputs fit");
    let m = z.len();
    let lambda_jac = |x: &[f64]| -> Vec<f64> {
        let j = jac_tape.eval(x).expect("inputs fit");
        (0..m)
            .map(|c| (0..n).map(|r| lam[r] * j[r * m + c]).sum())
            .collect()
    };
    let h = 1e-6;
    let mut scale = 1.0f64;
    let mut worst = 0.0f64;
    for c in 0..m {
        let (mut plus, mut minus) = (at.clone(), at.clone());
        plus[c] += h;
        minus[c] -= h;
        let (jp, jm) = (lambda_jac(&plus), lambda_jac(&minus));
        for r in c..m {
            let diff = (jp[r] - jm[r]) / (2.0 * h);
            let exact = ours[r * (r + 1) / 2 + c];
            scale = scale.max(exact.abs());
            worst = worst.max((diff - exact).abs());
        }
    }
    assert!(scale > 1.0, "a non-trivial Hessian");
    assert!(
        worst <= 1e-6 * scale,
        "lambda-Hessian off differences by {worst} (scale {scale})"
    );
}

/// A payload of symbolic mass at a frame (panda's `panda_hand_tcp`, fixed to the last arm
/// body) gives what the tree with that point mass merged into the body's
/// inertia gives (by `Inertia::merged`, which the URDF reader's merging of fixed links uses
/// and which `model-dsl` checks against Pinocchio): M, RNEA, ABA and energy; d qdd / d mass
/// is not zero. An unknown frame is an error listing the frames.
#[test]
fn payload_at_a_frame_is_the_merged_inertia() {
    let fixture = committed("panda");
    let tree = tree_of(&fixture);
    let frame = "panda_hand_tcp";
    let k = tree.frame(frame).expect("a frame");
    let (mass, com) = (0.75, [0.01, -0.02, 0.05]);
    let f = &tree.frames()[k];
    let body = f.parent.expect("on a moving body");
    let mut bodies = tree.bodies().to_vec();
    let point = Inertia {
        mass,
        com: f.placement.rotate(com),
        inertia_com: [[0.0; 3]; 3],
    };
    let point = Inertia {
        com: std::array::from_fn(|i| point.com[i] + f.placement.translation[i]),
        ..point
    };
    bodies[body].inertia = bodies[body].inertia.merged(&point);
    let merged = Tree::new(bodies, tree.frames().to_vec()).expect("valid");

    let g = Graph::new();
    let mut s = setup(&g, &tree, &fixture);
    let m = g.symbol("payload");
    let com_e = com.map(|x| g.constant(x));
    s.robot.add_payload(frame, m, com_e).expect("a frame");
    let t = setup(&g, &merged, &fixture);
    let (n, z) = (tree.dof(), inputs(&s));
    fn outputs<'g>(r: &RigidBody<'g, '_>, u: &[Expr<'g>]) -> Vec<Expr<'g>> {
        let mut out = r.aba(u).expect("fits");
        out.extend(r.rnea(u).expect("fits"));
        out.extend(r.crba().lower());
        out.push(r.kinetic_energy() + r.potential_energy());
        out
    }
    let (ours, theirs) = (outputs(&s.robot, &s.u), outputs(&t.robot, &t.u));
    let ours_tape = g.tape(&ours, &[&z[..], &[m]].concat()).expect("a tape");
    let theirs_tape = g.tape(&theirs, &inputs(&t)).expect("a tape");
    let dqdd_dm = g.jacobian(&ours[..n], &[m]).expect("a symbol");
    let dm_tape = g
        .tape(dqdd_dm.entries(), &[&z[..], &[m]].concat())
        .expect("a tape");
    for state in fixture["states"].as_array().expect("states").iter().take(5) {
        let at = state_floats(state, ["q", "v", "tau"]);
        let with_mass = [&at[..], &[mass]].concat();
        let a = ours_tape.eval(&with_mass).expect("fits");
        close(&a, &theirs_tape.eval(&at).expect("fits"), "payload");
        let sensitivity = dm_tape.eval(&with_mass).expect("fits");
        assert!(
            sensitivity.iter().any(|x| x.abs() > 1e-3),
            "{sensitivity:?}"
        );
    }
    let err = s.robot.add_payload("nowhere", m, com_e).unwrap_err();
    let message = err.to_string();
    assert!(
        message.starts_with("no frame `nowhere`; the frames are: universe, panda_link0"),
        "{message}"
    );
}

fn pendulum(axis: Axis, kind: JointKind) -> Tree {
    let body = Body {
        joint: "j".into(),
        link: "l".into(),
        parent: None,
        kind,
        axis,
        placement: Transform::from_xyz_rpy([0.1, 0.2, 0.3], [0.4, 0.5, 0.6]),
        inertia: Inertia {
            mass: 1.5,
            com: [0.1, -0.2, 0.3],
            inertia_com: [[0.3, 0.01, 0.02], [0.01, 0.4, 0.03], [0.02, 0.03, 0.5]],
        },
        damping: 0.0,
        friction: 0.0,
        limits: Limits::NONE,
    };
    let two = Body {
        joint: "k".into(),
        link: "m".into(),
        parent: Some(0),
        ..body.clone()
    };
    Tree::new(vec![body, two], vec![]).expect("valid")
}

/// A coordinate axis is cheaper than a general one in every algorithm, and a rotation about
/// it costs its sine and cosine only (as Pinocchio's `JointModelRZ::calc`).
#[test]
fn axis_aligned_joints_cost_less() {
    for kind in [JointKind::Revolute, JointKind::Prismatic] {
        let count = |axis| {
            let tree = pendulum(axis, kind);
            let g = Graph::new();
            let (q, v, u) = (g.symbols("q", 2), g.symbols("v", 2), g.symbols("u", 2));
            let gravity = [0.0, 0.0, -9.81].map(|x| g.constant(x));
            let robot = g.rigid_body(&tree, &q, &v, gravity).expect("fits");
            let ops = |e: &[Expr<'_>]| g.op_count(e).expect("ours").total();
            [
                ops(&robot.aba(&u).expect("fits")),
                ops(&robot.rnea(&u).expect("fits")),
                ops(robot.crba().lower()),
            ]
        };
        let aligned = count(Axis::Z);
        let general = count(Axis::new([0.0, 0.6, 0.8]).expect("an axis"));
        for (k, name) in ["aba", "rnea", "crba"].iter().enumerate() {
            if kind == JointKind::Prismatic && *name == "crba" {
                // two parallel slides: M is constant either way
                assert_eq!((aligned[k], general[k]), (0, 0));
                continue;
            }
            assert!(
                aligned[k] < general[k],
                "{kind:?} {name}: {} vs {}",
                aligned[k],
                general[k]
            );
        }
    }
    let g = Graph::new();
    let q = g.symbol("q");
    let joint = costate_codegen::rigid::JointMotion::new(JointKind::Revolute, Axis::Z);
    let m = joint.placement(q);
    assert_eq!(g.op_count(&placement_entries(&m)).expect("ours").total(), 3); // sin, cos, -sin
}

fn body(name: &str, parent: Option<usize>, inertia: Inertia) -> Body {
    Body {
        joint: name.into(),
        link: format!("{name}_link"),
        parent,
        kind: JointKind::Revolute,
        axis: Axis::Y,
        placement: Transform::IDENTITY,
        inertia,
        damping: 0.0,
        friction: 0.0,
        limits: Limits::NONE,
    }
}

const UNIT: Inertia = Inertia {
    mass: 1.0,
    com: [0.0, 0.0, -1.0],
    inertia_com: [[1e-2, 0.0, 0.0], [0.0, 1e-2, 0.0], [0.0, 0.0, 1e-2]],
};

#[test]
fn invalid_trees_are_typed_errors_naming_the_link_or_joint() {
    let not_pd = Inertia {
        inertia_com: [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
        ..UNIT
    };
    let err = Tree::new(vec![body("a", None, not_pd)], vec![]).unwrap_err();
    assert!(matches!(&err, TreeError::InertiaNotPositiveDefinite { link, .. } if link == "a_link"));
    assert!(err.to_string().contains("link `a_link`"), "{err}");

    let massless_with_inertia = Inertia { mass: 0.0, ..UNIT };
    let err = Tree::new(vec![body("a", None, massless_with_inertia)], vec![]).unwrap_err();
    assert!(matches!(err, TreeError::InertiaNotPositiveDefinite { .. }));

    let err = Tree::new(
        vec![body("a", None, UNIT), body("b", Some(0), Inertia::ZERO)],
        vec![],
    )
    .unwrap_err();
    assert_eq!(
        err,
        TreeError::NoInertiaBeyond {
            joint: "b".into(),
            link: "b_link".into()
        }
    );
    // a massless link is fine when something beyond it has mass
    let ok = Tree::new(
        vec![body("a", None, Inertia::ZERO), body("b", Some(0), UNIT)],
        vec![],
    );
    assert!(ok.is_ok());

    let err = Tree::new(vec![body("a", Some(0), UNIT)], vec![]).unwrap_err();
    assert!(matches!(err, TreeError::NotInTreeOrder { parent: 0, .. }));

    let err = Tree::new(
        vec![body("a", None, UNIT), body("a", Some(0), UNIT)],
        vec![],
    )
    .unwrap_err();
    assert_eq!(err, TreeError::DuplicateJoint("a".into()));

    let frame = Frame {
        name: "tip".into(),
        kind: FrameKind::Link,
        parent: Some(3),
        placement: Transform::IDENTITY,
    };
    let err = Tree::new(vec![body("a", None, UNIT)], vec![frame]).unwrap_err();
    assert!(matches!(err, TreeError::UnknownParent { parent: 3, .. }));

    let mut inverted = body("a", None, UNIT);
    inverted.limits.lower = 1.0;
    inverted.limits.upper = -1.0;
    assert!(matches!(
        Tree::new(vec![inverted], vec![]),
        Err(TreeError::InvertedLimits { .. })
    ));

    let g = Graph::new();
    let tree = Tree::new(vec![body("a", None, UNIT)], vec![]).expect("valid");
    let q = g.symbols("q", 2);
    let zero = [g.constant(0.0); 3];
    assert!(g.rigid_body(&tree, &q, &q[..1], zero).is_err());
    let robot = g.rigid_body(&tree, &q[..1], &q[1..], zero).expect("fits");
    assert!(robot.aba(&q).is_err());
    assert!(robot.rnea(&[]).is_err());
}

/// Ops of the outputs as built and as emitted (the emitter's count), and the time to build,
/// differentiate and emit.
fn counts<'g>(g: &'g Graph, outputs: &[Expr<'g>], inputs: &[Expr<'g>]) -> (usize, usize) {
    let built = g.op_count(outputs).expect("ours").total();
    let emitted = FunctionBuilder::new(g, "f")
        .input("x", inputs)
        .output_vector("y", outputs)
        .emit()
        .expect("emits")
        .ops
        .total();
    (built, emitted)
}

fn truncated(tree: &Tree, n: usize) -> Tree {
    Tree::new(tree.bodies()[..n].to_vec(), vec![]).expect("a sub-chain is valid")
}

#[test]
#[ignore = "prints a table; run with --release --nocapture"]
fn op_count_table() {
    let panda = tree_of(&committed("panda"));
    let mut rows: Vec<(String, Tree)> = (2..=7)
        .map(|n| (format!("panda[..{n}]"), truncated(&panda, n)))
        .collect();
    rows.push(("ur5".to_owned(), tree_of(&committed("ur5"))));
    if std::env::var_os("COSTATE_PINOCCHIO_FIXTURES").is_some() {
        rows.push((
            "talos_left_arm".to_owned(),
            tree_of(&external("talos_left_arm")),
        ));
    }
    println!(
        "| tree | dof | ABA ops (emitted) | CRBA+LDL ops (emitted) | d ABA/d(q,v,tau) ops (emitted) | d LDL/d(q,v,tau) ops (emitted) | ABA lambda-Hessian ops (emitted) | LDL lambda-Hessian ops (emitted) | ABA + Jacobian ms | LDL + Jacobian ms | ABA Hessian ms | LDL Hessian ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let gravity = [0.0, 0.0, -9.81];
    for (name, tree) in &rows {
        let n = tree.dof();
        let mut cells = Vec::new();
        let mut times = Vec::new();
        for ldl in [false, true] {
            let start = Instant::now();
            let g = Graph::new();
            let (q, v, u) = (g.symbols("q", n), g.symbols("v", n), g.symbols("u", n));
            let robot = g
                .rigid_body(tree, &q, &v, gravity.map(|x| g.constant(x)))
                .expect("fits");
            let qdd = if ldl {
                robot.forward_dynamics_ldl(&u)
            } else {
                robot.aba(&u)
            }
            .expect("fits");
            let inputs = [&q[..], &v, &u].concat();
            let value = counts(&g, &qdd, &inputs);
            let jac = g.jacobian(&qdd, &inputs).expect("symbols");
            let jac = counts(&g, jac.entries(), &inputs);
            let first = start.elapsed().as_secs_f64() * 1e3;
            let start = Instant::now();
            let lambda = g.symbols("lambda", n);
            let hess = g.lambda_hessian(&qdd, &lambda, &inputs).expect("symbols");
            let hess = counts(&g, hess.lower(), &[&inputs[..], &lambda].concat());
            times.push((first, start.elapsed().as_secs_f64() * 1e3));
            cells.push((value, jac, hess));
        }
        let [(a, da, ha), (l, dl, hl)] = [cells[0], cells[1]];
        println!(
            "| {name} | {n} | {} ({}) | {} ({}) | {} ({}) | {} ({}) | {} ({}) | {} ({}) | {:.0} | {:.0} | {:.0} | {:.0} |",
            a.0,
            a.1,
            l.0,
            l.1,
            da.0,
            da.1,
            dl.0,
            dl.1,
            ha.0,
            ha.1,
            hl.0,
            hl.1,
            times[0].0,
            times[1].0,
            times[0].1,
            times[1].1
        );
    }
}
