//! `rigid::placement_error`, the SE(3) log of a frame's placement relative to a target, against
//! Pinocchio 4.0.0's `log6` at the placements of `fixtures/log6.json`
//! (`peers/log6_fixtures.py`: random angles, tiny ones from 1e-9, both sides of the Taylor
//! branch's threshold, near pi to `pi - 1e-9`, the identity), 1e-12 relative; the angular part
//! against the exact `w` the rotation was made from; a target other than the identity; and
//! its Jacobian (the engine's, through the branches) against central differences, finite at
//! the target itself.

use costate_codegen::rigid::{Mat3, Vec3, placement_error};
use costate_codegen::{Expr, Graph};
use serde_json::Value;

fn fixture() -> Vec<Value> {
    let f: Value =
        serde_json::from_str(include_str!("fixtures/log6.json")).expect("fixture is JSON");
    f["cases"].as_array().expect("cases").clone()
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("a float")],
        other => panic!("not numbers: {other}"),
    }
}

/// The symbols of a placement (9 rotation entries by rows, 3 translation) and the
/// expressions of its log relative to `target` (given as numbers: constants of the graph).
struct Log<'g> {
    inputs: Vec<Expr<'g>>,
    out: [Expr<'g>; 6],
}

fn log<'g>(g: &'g Graph, target: Option<([[f64; 3]; 3], [f64; 3])>) -> Log<'g> {
    let inputs = g.symbols("m", 12);
    let r: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| inputs[3 * i + j]));
    let p: Vec3 = std::array::from_fn(|i| inputs[9 + i]);
    let (tr, tp) = target.unwrap_or((
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.0; 3],
    ));
    let tr: Mat3 = tr.map(|row| row.map(|x| g.constant(x)));
    let tp: Vec3 = tp.map(|x| g.constant(x));
    Log {
        out: placement_error(&tr, &tp, &r, &p),
        inputs,
    }
}

fn at<'g>(l: &Log<'g>, x: &[f64]) -> Vec<(Expr<'g>, f64)> {
    l.inputs.iter().copied().zip(x.iter().copied()).collect()
}

fn placement(case: &Value) -> Vec<f64> {
    [floats(&case["rotation"]), floats(&case["translation"])].concat()
}

/// `max |a - b| <= tol max(1e-300, max |b|)`.
fn close(ours: &[f64], theirs: &[f64], tol: f64, what: &str) {
    let scale = theirs.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
    let err = ours
        .iter()
        .zip(theirs)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        err <= tol * scale,
        "{what}: ours {ours:?}, theirs {theirs:?}: {:.1e} relative",
        err / scale
    );
}

#[test]
fn log6_is_pinocchios() {
    let g = Graph::new();
    let l = log(&g, None);
    let cases = fixture();
    assert!(cases.len() > 60);
    let (mut tiny, mut near_pi) = (0, 0);
    for (k, case) in cases.iter().enumerate() {
        let theta = case["theta"].as_f64().expect("theta");
        tiny += usize::from(theta > 0.0 && theta < 1e-4);
        near_pi += usize::from(std::f64::consts::PI - theta < 1e-3);
        let ours = g.eval(&l.out, &at(&l, &placement(case))).expect("finite");
        let what = format!("case {k}, theta {theta:e}");
        close(&ours, &floats(&case["log6"]), 1e-12, &what);
        // the angular part is the exact w (R = exp3(w) rounded): ulps, but for the rounding of
        // R's skew part amplified by 1 / sin theta short of the branch near pi
        close(
            &ours[3..],
            &floats(&case["w"]),
            1e-14,
            &format!("{what}: w"),
        );
    }
    assert!(
        tiny >= 10 && near_pi >= 7,
        "{tiny} tiny angles, {near_pi} near pi"
    );
}

/// Relative to a target `M*`, the error of `M* M` is `log6(M)`.
#[test]
fn a_target_is_composed_first() {
    let rz = |a: f64| {
        let (s, c) = a.sin_cos();
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    };
    let rx = |a: f64| {
        let (s, c) = a.sin_cos();
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    };
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|m| a[i][m] * b[m][j]).sum()))
    };
    let target_r = mul(rz(0.7), rx(-1.2));
    let target_p = [0.3, -0.1, 0.8];
    let g = Graph::new();
    let l = log(&g, Some((target_r, target_p)));
    for case in fixture() {
        let theta = case["theta"].as_f64().expect("theta");
        // composing rounds R's entries, which the log amplifies by 1 / theta and 1 / (pi - theta)
        if !(1e-2..std::f64::consts::PI - 1e-2).contains(&theta) {
            continue;
        }
        let m = placement(&case);
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[3 * i + j]));
        let world_r = mul(target_r, r);
        let world_p: [f64; 3] = std::array::from_fn(|i| {
            target_p[i] + (0..3).map(|j| target_r[i][j] * m[9 + j]).sum::<f64>()
        });
        let x = [world_r.as_flattened(), &world_p[..]].concat();
        let ours = g.eval(&l.out, &at(&l, &x)).expect("finite");
        close(
            &ours,
            &floats(&case["log6"]),
            1e-12,
            &format!("theta {theta:e}"),
        );
    }
}

/// `R exp(h [e_j]x)`: `R` turned by `h` about its own axis `j` (Rodrigues).
fn turned(r: [[f64; 3]; 3], j: usize, h: f64) -> [[f64; 3]; 3] {
    let (s, c) = h.sin_cos();
    let mut turn = [[0.0; 3]; 3];
    let (a, b) = ((j + 1) % 3, (j + 2) % 3);
    turn[j][j] = 1.0;
    turn[a][a] = c;
    turn[b][b] = c;
    turn[b][a] = s;
    turn[a][b] = -s;
    std::array::from_fn(|i| std::array::from_fn(|k| (0..3).map(|m| r[i][m] * turn[m][k]).sum()))
}

/// The engine's Jacobian of the log in the 12 entries of `(R, p)`, along the six motions of
/// the placement (turns about its own axes, moves of its origin: the directions a robot's
/// frame moves in), against central differences of its value, on both sides of each
/// branch's threshold and at the target itself (where the closed forms are 0/0: the Taylor
/// branch's derivatives are exact and the closed forms' NaN stay out of them). Off the
/// rotations the branches are different functions of the entries (the series reads only the
/// skew part): only these directions are the log's.
#[test]
fn jacobian_through_the_branches() {
    let g = Graph::new();
    let l = log(&g, None);
    let jac = g.jacobian(&l.out, &l.inputs).expect("a Jacobian");
    let mut checked = 0;
    for case in &fixture() {
        let theta = case["theta"].as_f64().expect("theta");
        // at theta = pi the log is not differentiable
        if std::f64::consts::PI - theta < 1e-4 {
            continue;
        }
        let x = placement(case);
        let j = g.eval(jac.entries(), &at(&l, &x)).expect("finite");
        assert!(j.iter().all(|v| v.is_finite()), "theta {theta:e}: {j:?}");
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|k| x[3 * i + k]));
        let moved = |d: usize, h: f64| -> Vec<f64> {
            let mut m = x.clone();
            if d < 3 {
                m[..9].copy_from_slice(turned(r, d, h).as_flattened());
            } else {
                m[9 + d - 3] += h;
            }
            m
        };
        let h = 1e-6;
        for d in 0..6 {
            // the motion's tangent in the 12 entries, and the Jacobian along it
            let tangent: Vec<f64> = moved(d, h)
                .iter()
                .zip(&moved(d, -h))
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect();
            let ours: Vec<f64> = (0..6)
                .map(|i| (0..12).map(|k| j[12 * i + k] * tangent[k]).sum())
                .collect();
            let (fu, fd) = (
                g.eval(&l.out, &at(&l, &moved(d, h))).expect("finite"),
                g.eval(&l.out, &at(&l, &moved(d, -h))).expect("finite"),
            );
            let diff: Vec<f64> = (0..6).map(|i| (fu[i] - fd[i]) / (2.0 * h)).collect();
            let err = ours
                .iter()
                .zip(&diff)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            let scale = diff.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            assert!(
                err < 1e-6 * scale,
                "theta {theta:e}, motion {d}: {ours:?} vs {diff:?}"
            );
        }
        checked += 1;
    }
    assert!(checked > 55, "{checked}");
}

/// The Hessian of the cost `0.5 |log6|^2` (Crocoddyl's frame placement cost) is finite at the
/// target itself, at tiny angles and everywhere short of pi: the closed forms' 0/0 stays out of
/// second derivatives too.
#[test]
fn cost_hessian_is_finite_at_the_target() {
    let g = Graph::new();
    let l = log(&g, None);
    let cost = l
        .out
        .iter()
        .fold(g.constant(0.0), |sum, &r| sum + 0.5 * r * r);
    let hessian = g.hessian(cost, &l.inputs).expect("a Hessian");
    let entries: Vec<Expr> = (0..12)
        .flat_map(|i| (0..=i).map(move |j| (i, j)))
        .map(|(i, j)| hessian.get(i, j).expect("in the matrix"))
        .collect();
    for case in fixture() {
        let theta = case["theta"].as_f64().expect("theta");
        if std::f64::consts::PI - theta < 1e-4 {
            continue;
        }
        let h = g
            .eval(&entries, &at(&l, &placement(&case)))
            .expect("finite");
        assert!(h.iter().all(|v| v.is_finite()), "theta {theta:e}: {h:?}");
    }
}
