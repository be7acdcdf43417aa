//! Shared helpers of the integration tests: fixture loading, seeded systems, a hand-written
//! pendulum.
#![allow(dead_code)]

pub mod pendulum;
pub mod seeded;

use faer::Mat;
use serde_json::Value;

/// Reads `tests/fixtures/<name>`.
pub fn fixture(name: &str) -> Value {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A matrix of a fixture as a faer matrix: a row-major list of rows, or a reference
/// `{"bin", "offset", "rows", "cols"}` into a little-endian f64 file of `tests/fixtures/`
/// (row-major; with `"nnz": k`, k row indices, k column indices, k values), as
/// `scripts/gen_riccati_fixtures.py` writes them.
pub fn mat(v: &Value) -> Mat<f64> {
    if let Some(bin) = v.get("bin") {
        return bin_mat(bin.as_str().expect("bin file name"), v);
    }
    let rows = v.as_array().expect("matrix: list of rows");
    let nr = rows.len();
    let nc = rows
        .first()
        .map(|r| r.as_array().expect("row").len())
        .unwrap_or(0);
    Mat::from_fn(nr, nc, |i, j| rows[i][j].as_f64().expect("number"))
}

fn bin_mat(name: &str, v: &Value) -> Mat<f64> {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let field = |k: &str| v[k].as_u64().unwrap_or_else(|| panic!("{path}: {k}")) as usize;
    let (off, nr, nc) = (field("offset"), field("rows"), field("cols"));
    let at = |i: usize| {
        let b = &bytes[8 * (off + i)..8 * (off + i + 1)];
        f64::from_le_bytes(b.try_into().expect("8 bytes"))
    };
    match v.get("nnz").and_then(Value::as_u64) {
        None => Mat::from_fn(nr, nc, |i, j| at(i * nc + j)),
        Some(k) => {
            let k = k as usize;
            let mut m = Mat::zeros(nr, nc);
            for t in 0..k {
                m[(at(t) as usize, at(k + t) as usize)] = at(2 * k + t);
            }
            m
        }
    }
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
