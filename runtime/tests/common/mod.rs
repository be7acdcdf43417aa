//! Shared helpers of the integration tests: fixture loading.
#![allow(dead_code)]

pub mod seeded;

use faer::Mat;
use serde_json::Value;

/// Reads `tests/fixtures/<name>`.
pub fn fixture(name: &str) -> Value {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A row-major list of rows as a faer matrix.
pub fn mat(v: &Value) -> Mat<f64> {
    let rows = v.as_array().expect("matrix: list of rows");
    let nr = rows.len();
    let nc = rows
        .first()
        .map(|r| r.as_array().expect("row").len())
        .unwrap_or(0);
    Mat::from_fn(nr, nc, |i, j| rows[i][j].as_f64().expect("number"))
}

/// A flat list as a vector.
pub fn vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("list")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// `|a - b|_F / |b|_F`.
pub fn rel_err(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let mut d = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            d += (a[(i, j)] - b[(i, j)]).powi(2);
        }
    }
    d.sqrt() / b.norm_l2()
}
