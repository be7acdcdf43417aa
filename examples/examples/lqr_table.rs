//! Seed 000's scalar LQR table: x+ = x + u, Q = R = 1, N = 10, P_10 = Q, K_10 = 0.
//!
//! Solved by the fixed-size finite-horizon LQR (`costate::lqr::finite`) with the lecture's
//! indexing: stages t = 1..9 (our stage index t - 1), terminal at t = 10. Prints the table beside
//! the lecture's values, writes `out/lqr_table/table.csv` and `table.png`, and ends with
//! `RESULT {"P":[...t = 1..10...],"K":[...]}`.

use costate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};
use nalgebra::SMatrix;

/// The lecture's table (seed 000), t = 1..10.
const LECTURE_P: [f64; 10] = [
    1.6180, 1.6180, 1.6180, 1.6180, 1.6180, 1.6176, 1.6154, 1.6000, 1.5000, 1.0000,
];
const LECTURE_K: [f64; 10] = [
    -0.6180, -0.6180, -0.6180, -0.6180, -0.6180, -0.6176, -0.6154, -0.6000, -0.5000, 0.0,
];

fn main() -> Result<(), ExampleError> {
    let one = SMatrix::<f64, 1, 1>::new(1.0);
    let stages = vec![Stage::lti(one, one, one, one); 9];
    let mut lqr = FiniteHorizonLqr::<1, 1>::new(9);
    lqr.backward(&stages, &Terminal::quadratic(one))?;
    let p: Vec<f64> = (0..10).map(|t| lqr.value_hessians()[t][(0, 0)]).collect();
    let k: Vec<f64> = (0..10)
        .map(|t| if t < 9 { lqr.gains()[t][(0, 0)] } else { 0.0 })
        .collect();

    println!("x+ = x + u, Q = R = 1, N = 10 (backward recursion from P_10 = Q = 1)");
    println!(
        "{:>3} {:>10} {:>10} {:>9} {:>9} {:>6}",
        "t", "P_t", "K_t", "lecture P", "lecture K", "match"
    );
    let mut all = true;
    let mut rows = Vec::new();
    for t in 0..10 {
        let ok = ((p[t] * 1e4).round() / 1e4 == LECTURE_P[t])
            && ((k[t] * 1e4).round() / 1e4 == LECTURE_K[t]);
        all &= ok;
        println!(
            "{:>3} {:>10.4} {:>10.4} {:>9.4} {:>9.4} {:>6}",
            t + 1,
            p[t],
            k[t],
            LECTURE_P[t],
            LECTURE_K[t],
            ok
        );
        rows.push(vec![(t + 1) as f64, p[t], k[t], LECTURE_P[t], LECTURE_K[t]]);
    }
    println!(
        "all ten rows match the lecture at 4 decimals: {all}; stationary P -> golden ratio {:.7}",
        (1.0 + 5f64.sqrt()) / 2.0
    );

    let dir = out_dir("lqr_table")?;
    write_csv(
        &dir.join("table.csv"),
        &["t", "P", "K", "lecture_P", "lecture_K"],
        &rows,
    )?;
    let pts = |v: &[f64]| {
        v.iter()
            .enumerate()
            .map(|(t, &y)| ((t + 1) as f64, y))
            .collect::<Vec<_>>()
    };
    line_plot(
        &dir.join("table.png"),
        "Scalar LQR: x+ = x + u, Q = R = 1, N = 10",
        "t",
        "value",
        &[
            Series::new("P_t", pts(&p)),
            Series::new("K_t", pts(&k)),
            Series::reference("lecture P_t", pts(&LECTURE_P)),
            Series::reference("lecture K_t", pts(&LECTURE_K)),
        ],
    )?;
    result_line(&serde_json::json!({ "P": p, "K": k }));
    Ok(())
}
