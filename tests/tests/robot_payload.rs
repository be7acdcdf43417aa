//! A payload at a named frame as run-time parameters (`#[robot(.., payload = "tool")]`,
//! `src/models/robot_payload.rs`) and the small robot without one (`src/models/robot_slider.rs`),
//! both declared from `codegen/tests/fixtures/robots/slider.urdf`: their state derivatives
//! against Pinocchio 4.0.0's `aba` at the fixture states of `slider.json` (no payload) and
//! `slider_payload.json` (a 0.5 kg point mass appended to the tool's parent joint by
//! `appendBodyToJoint`, `peers/pinocchio_fixtures.py`), 1e-12 relative; the payload's
//! parameters in the parameter Jacobian against central differences; a zero mass is the robot
//! without payload.

use costate::model::ode::{Ode, ParametricOde};
use costate::model::{Parameters, ParametricDynamics, check};
use costate::nalgebra::{SMatrix, SVector};
use costate_tests::robot_payload::{self, Carrier};
use costate_tests::robot_slider::{self, Slider};
use serde_json::Value;

fn fixture(name: &str) -> Value {
    let text = match name {
        "slider" => include_str!("../../codegen/tests/fixtures/robots/slider.json"),
        "slider_payload" => include_str!("../../codegen/tests/fixtures/robots/slider_payload.json"),
        _ => unreachable!("no fixture {name}"),
    };
    serde_json::from_str(text).expect("fixture is JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("a float")],
        other => panic!("not numbers: {other}"),
    }
}

fn two(v: &[f64]) -> [f64; 2] {
    v.try_into().expect("two entries")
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

/// A fixture state: positions, velocities, the control, Pinocchio's accelerations.
type Point = ([f64; 2], [f64; 2], [f64; 2], [f64; 2]);

/// Pinocchio's `aba` takes the joint torques as the generalised forces; the model's
/// `joint_forces` take the URDF's damping and friction off the control first (Pinocchio's
/// `aba` leaves them out). The control whose generalised forces are the fixture's `tau`:
/// `tau + damping v + friction tanh(v / 0.01)`, from Pinocchio's reading of the URDF.
fn points(robot: &Value, states: &Value) -> Vec<Point> {
    let joints = robot["tree"]["joints"].as_array().expect("joints");
    let coefficient = |key: &str| -> [f64; 2] {
        two(&joints
            .iter()
            .map(|j| j[key].as_f64().expect("a number"))
            .collect::<Vec<_>>())
    };
    let (damping, friction) = (coefficient("damping"), coefficient("friction"));
    // both joints damped, the shoulder with friction: the compensation is exercised
    assert!(damping.iter().all(|d| *d > 0.0) && friction[0] > 0.0);
    states
        .as_array()
        .expect("states")
        .iter()
        .map(|s| {
            let (q, v, tau) = (
                two(&floats(&s["q"])),
                two(&floats(&s["v"])),
                two(&floats(&s["tau"])),
            );
            let u = std::array::from_fn(|i| {
                tau[i] + damping[i] * v[i] + friction[i] * (v[i] / 0.01).tanh()
            });
            (q, v, u, two(&floats(&s["aba"])))
        })
        .collect()
}

/// Without payload the small robot's `rate` is `(v, aba(q, v, tau))` of Pinocchio at the 20
/// states of `slider.json` (damping and friction taken off by the control, see [`points`]).
#[test]
fn slider_rate_is_pinocchios() {
    let f = fixture("slider");
    let p = Slider::default();
    for (k, (q, v, u, aba)) in points(&f, &f["states"]).into_iter().enumerate() {
        let x = robot_slider::State { q, v };
        let rate = robot_slider::rate(&x, &robot_slider::Control { tau: u }, &p);
        close(&rate.q, &v, &format!("state {k}: rate of q"));
        close(&rate.v, &aba, &format!("state {k}: qdd"));
    }
}

/// With the fixture's payload as the run-time parameters, `rate` is Pinocchio's `aba` of the
/// model with that point mass appended to the tool's parent joint, at the 20 states of
/// `slider_payload.json`; the same states under the default parameters (mass 0) are not.
#[test]
fn payload_rate_is_pinocchios() {
    let (f, payload) = (fixture("slider"), fixture("slider_payload"));
    assert_eq!(payload["frame"], "tool");
    let p = Carrier {
        payload_mass: payload["mass"].as_f64().expect("a mass"),
        payload_com: floats(&payload["com"]).try_into().expect("three"),
        ..Carrier::default()
    };
    assert_eq!(Carrier::default().payload_mass, 0.0);
    let mut differs = 0.0f64;
    for (k, (q, v, u, aba)) in points(&f, &payload["states"]).into_iter().enumerate() {
        let x = robot_payload::State { q, v };
        let u = robot_payload::Control { tau: u };
        let rate = robot_payload::rate(&x, &u, &p);
        close(&rate.v, &aba, &format!("state {k}: qdd with the payload"));
        let without = robot_payload::rate(&x, &u, &Carrier::default());
        differs = differs.max(
            (without.v[0] - aba[0])
                .abs()
                .max((without.v[1] - aba[1]).abs()),
        );
    }
    assert!(
        differs > 1e-2,
        "the payload moves the accelerations ({differs})"
    );
}

/// A zero payload mass is the robot without payload, wherever its centre (to rounding: the
/// payload's terms are products by the mass), in `rate` and in the step's Jacobians.
#[test]
fn zero_payload_is_no_payload() {
    let f = fixture("slider");
    let (plain, empty) = (
        Slider::default(),
        Carrier {
            payload_com: [0.3, -0.2, 0.1],
            ..Carrier::default()
        },
    );
    for (k, (q, v, u, _)) in points(&f, &f["states"]).into_iter().enumerate() {
        let x = SVector::<f64, 4>::new(q[0], q[1], v[0], v[1]);
        let u = SVector::<f64, 2>::from(u);
        close(
            Ode::rate(&empty, &x, &u).as_slice(),
            Ode::rate(&plain, &x, &u).as_slice(),
            &format!("state {k}: rate"),
        );
        let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
        let (mut gx, mut gu) = (SMatrix::zeros(), SMatrix::zeros());
        costate::model::Dynamics::linearize(&empty, &x, &u, &mut fx, &mut fu);
        costate::model::Dynamics::linearize(&plain, &x, &u, &mut gx, &mut gu);
        close(fx.as_slice(), gx.as_slice(), &format!("state {k}: fx"));
        close(fu.as_slice(), gu.as_slice(), &format!("state {k}: fu"));
    }
}

/// The parameters are gravity, the payload's mass and its centre, in that order; the step's
/// and the rate's parameter Jacobians (every column: the payload's too) against central
/// differences over models with moved parameters, and the step's other derivatives against
/// differences, at the payload fixture's states with its payload.
#[test]
fn payload_parameters_have_exact_jacobians() {
    assert_eq!(
        <Carrier as Parameters<7>>::PARAMETER_NAMES,
        [
            "gravity[0]",
            "gravity[1]",
            "gravity[2]",
            "payload_mass",
            "payload_com[0]",
            "payload_com[1]",
            "payload_com[2]"
        ]
    );
    let (f, payload) = (fixture("slider"), fixture("slider_payload"));
    let model = Carrier {
        payload_mass: payload["mass"].as_f64().expect("a mass"),
        payload_com: floats(&payload["com"]).try_into().expect("three"),
        ..Carrier::default()
    };
    let opts = check::FdOptions::default();
    for (k, (q, v, u, _)) in points(&f, &payload["states"])
        .into_iter()
        .take(5)
        .enumerate()
    {
        let x = SVector::<f64, 4>::new(q[0], q[1], v[0], v[1]);
        let u = SVector::<f64, 2>::from(u);
        check::parameters(&model, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        check::ode_parameters(&model, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        check::dynamics(&model, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        let lambda = SVector::<f64, 4>::new(1.0, -2.0, 0.5, 1.5);
        check::second_order(&model, &x, &u, &lambda, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        // the payload's columns are not zero: its mass and centre move the step
        let mut fp = SMatrix::<f64, 4, 7>::zeros();
        ParametricDynamics::parameter_jacobian(&model, &x, &u, &mut fp);
        for c in 3..7 {
            assert!(fp.column(c).amax() > 1e-6, "state {k}: column {c} of {fp}");
        }
        let mut rp = SMatrix::<f64, 4, 7>::zeros();
        ParametricOde::rate_parameter_jacobian(&model, &x, &u, &mut rp);
        assert!(rp.column(3).amax() > 1e-3, "state {k}: {rp}");
    }
}
