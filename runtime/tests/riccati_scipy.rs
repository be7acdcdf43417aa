//! The DARE / CARE against SciPy's own ARE test suite (`scipy/linalg/tests/test_solvers.py`,
//! SciPy 1.17, BSD-3-Clause: the CAREX / DAREX benchmark examples and the rest), each checked
//! with SciPy's residual formula and bar, and against a family of near-marginal closed loops
//! with an independently computed reference. Fixtures from `scripts/gen_riccati_fixtures.py`.

mod common;

use common::{fixture, mat, rel_err};
use costate::lqr::riccati::{care, care_generalized, dare, dare_generalized};
use faer::Mat;
use nalgebra::DMatrix;
use serde_json::Value;

fn dm(m: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// SciPy's residual matrix of its tests, `max |res|`:
/// CARE `A'XE + E'XA + Q - (E'XB + S) R^{-1} (B'XE + S')`,
/// DARE `A'XA - E'XE + Q - (A'XB + S)(R + B'XB)^{-1}(B'XA + S')`.
fn scipy_residual(kind: &str, c: &Value, x: &Mat<f64>) -> f64 {
    let (a, b, q, r) = (
        dm(&mat(&c["A"])),
        dm(&mat(&c["B"])),
        dm(&mat(&c["Q"])),
        dm(&mat(&c["R"])),
    );
    let (n, m) = (a.nrows(), b.ncols());
    let e = c
        .get("E")
        .map(|v| dm(&mat(v)))
        .unwrap_or(DMatrix::identity(n, n));
    let s = c
        .get("S")
        .map(|v| dm(&mat(v)))
        .unwrap_or(DMatrix::zeros(n, m));
    let x = dm(x);
    let res = if kind == "care" {
        let f = e.transpose() * &x * &b + &s;
        let sol = r.clone().lu().solve(&f.transpose()).expect("R invertible");
        a.transpose() * &x * &e + e.transpose() * &x * &a + &q - &f * sol
    } else {
        let f = a.transpose() * &x * &b + &s;
        let w = &r + b.transpose() * &x * &b;
        let sol = w.lu().solve(&f.transpose()).expect("R + B'XB invertible");
        a.transpose() * &x * &a - e.transpose() * &x * &e + &q - &f * sol
    };
    res.amax()
}

#[test]
fn scipy_are_test_suite() {
    let d = fixture("scipy_are.json");
    let mut failed = Vec::new();
    println!("source: {}", d["source"]);
    println!("| case | n | m | SciPy's bar | ours max abs residual | SciPy's | SciPy's mark |");
    println!("|---|---|---|---|---|---|---|");
    for c in d["cases"].as_array().expect("cases") {
        let kind = c["kind"].as_str().expect("kind");
        let name = format!(
            "{} {} #{}",
            kind,
            c["suite"].as_str().expect("suite"),
            c["index"]
        );
        if c.get("complex").is_some() {
            println!(
                "| {name} | {} | {} | | complex data: not supported | | |",
                c["n"], c["m"]
            );
            continue;
        }
        let (a, b, q, r) = (mat(&c["A"]), mat(&c["B"]), mat(&c["Q"]), mat(&c["R"]));
        let (s, e) = (c.get("S").map(mat), c.get("E").map(mat));
        let general = s.is_some() || e.is_some();
        let (s_ref, e_ref) = (
            s.as_ref().map(|m| m.as_ref()),
            e.as_ref().map(|m| m.as_ref()),
        );
        let sol = match (kind, general) {
            ("care", false) => care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()),
            ("dare", false) => dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()),
            ("care", true) => {
                care_generalized(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s_ref, e_ref)
            }
            _ => dare_generalized(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s_ref, e_ref),
        };
        let ours = sol.as_ref().map(|s| scipy_residual(kind, c, &s.p));
        let bar = c["bar"].as_f64();
        let theirs = c["scipy_max_abs_residual"]
            .as_f64()
            .map(|x| format!("{x:.1e}"))
            .unwrap_or_else(|| format!("error: {}", c["scipy_error"]));
        let ours_s = match &ours {
            Ok(x) => format!("{x:.1e}"),
            Err(e) => format!("error: {e}"),
        };
        let mark = c["known_failure"].as_str().unwrap_or("");
        let bar_s = bar
            .map(|b| format!("{b:.1e}"))
            .unwrap_or_else(|| "none".into());
        println!(
            "| {name} | {} | {} | {bar_s} | {ours_s} | {theirs} | {mark} |",
            c["n"], c["m"]
        );
        if c["scipy_passes"].as_bool() == Some(true) {
            match (&ours, bar) {
                (Ok(x), Some(bar)) if *x < bar => {}
                _ => failed.push(format!("{name}: ours {ours_s}, bar {bar_s}")),
            }
        }
    }
    assert!(
        failed.is_empty(),
        "cases SciPy passes and we do not: {failed:#?}"
    );
}

#[test]
fn near_marginal_family_matches_the_reduced_reference() {
    let d = fixture("near_marginal.json");
    let mut failed = Vec::new();
    for c in d["cases"].as_array().expect("cases") {
        let kind = c["kind"].as_str().expect("kind");
        let (n, delta) = (
            c["n"].as_u64().expect("n"),
            c["delta"].as_f64().expect("delta"),
        );
        let (a, b, q, r, p) = (
            mat(&c["A"]),
            mat(&c["B"]),
            mat(&c["Q"]),
            mat(&c["R"]),
            mat(&c["P_ref"]),
        );
        let sol = if kind == "care" {
            care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref())
        } else {
            dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref())
        };
        let scipy = c["scipy_rel_err"].as_f64().unwrap_or(f64::NAN);
        let must = c["scipy_solves"].as_bool() == Some(true);
        // the Stein / Lyapunov operator of the closed loop is near-singular (its inverse grows
        // like 1/delta): an error of eps/delta is the conditioning's, not the method's
        let bar = (1e-14 / delta).max(1e-10).max(10.0 * scipy);
        match &sol {
            Ok(s) => {
                let err = rel_err(&s.p, &p);
                println!(
                    "{kind} n = {n} delta = {delta:.0e}: rel err {err:.1e} (SciPy {scipy:.1e}), residual {:.1e}, {} steps, {} newton",
                    s.residual, s.iterations, s.newton_steps
                );
                if must && err > bar {
                    failed.push(format!(
                        "{kind} n = {n} delta = {delta:e}: rel err {err:e} > {bar:e}"
                    ));
                }
            }
            Err(e) => {
                println!("{kind} n = {n} delta = {delta:.0e}: {e} (SciPy {scipy:.1e})");
                if must {
                    failed.push(format!("{kind} n = {n} delta = {delta:e}: {e}"));
                }
            }
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}
