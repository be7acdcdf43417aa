//! Seed 002's power plant (Wang, Zhou & Wen 1993, as used by Vrabie et al.), solved as a CARE
//! and, after zero-order-hold discretisation at T = 0.01 with Q T and R T, as a DARE.
//!
//! The text of the slides lost digits in A: the source system has A(1,1) = -0.0665 and
//! A(4,1) = 0.6 (the slides print -0.665 and 6). With that A the exact CARE solution
//!
//! * agrees with SciPy's `solve_continuous_are` (the peer fixture) to about 1e-15,
//! * agrees with the seed's **P_CT-HDP** table (the value the integral-RL / CT-HDP iteration
//!   converged to) to 4 decimals (every entry rounds to the printed one, max |diff| ~5e-5),
//! * and differs from the seed's **P_CARE** table by up to ~0.009 (entry (4,4): 2.3462 vs
//!   2.3370; (2,4): 0.3852 vs 0.3829): the printed P_CARE is not the solution of this CARE; the
//!   CT-HDP table is. Both claims are pinned by `runtime/tests/riccati.rs`.
//!
//! The DARE solution at T = 0.01 is close to the seed's P_DT-ADHDP table (Q-learning without a
//! model), printed beside it. A closed-loop run from x0 = (1, 0, 0, 0) with both gains is written
//! to `out/power_plant_lqr/closed_loop.csv` and `.png`.

use std::path::Path;

use costate::adp::linalg::max_abs_diff;
use costate::adp::plant::power_plant;
use costate::lqr::expm::zoh;
use costate::lqr::riccati::{care, dare};
use costate_examples::seed002::{self, table};
use costate_examples::{
    ExampleError, Series, line_plot, mat_json, out_dir, result_line, write_csv,
};
use faer::{Mat, MatRef};

fn print_side_by_side(names: &[&str], mats: &[MatRef<'_, f64>]) {
    for name in names {
        print!("{name:<38}");
    }
    println!();
    for i in 0..4 {
        for m in mats {
            let row: Vec<String> = (0..4).map(|j| format!("{:>9.6}", m[(i, j)])).collect();
            print!("{:<38}", row.join(""));
        }
        println!();
    }
}

fn scipy_reference() -> Option<(Mat<f64>, Mat<f64>)> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/tests/fixtures/power_plant.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let m = |v: &serde_json::Value| -> Option<Mat<f64>> {
        let rows = v.as_array()?;
        let mut out = Mat::zeros(rows.len(), 4);
        for (i, r) in rows.iter().enumerate() {
            for j in 0..4 {
                out[(i, j)] = r.get(j)?.as_f64()?;
            }
        }
        Some(out)
    };
    Some((m(&v["P_care"])?, m(&v["P_dare"])?))
}

fn main() -> Result<(), ExampleError> {
    let (a, b) = power_plant();
    let q = Mat::<f64>::identity(4, 4);
    let r = Mat::<f64>::identity(1, 1);
    let t = 0.01;

    let c = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref())?;
    println!(
        "CARE (SDA after a Cayley transform): {} doubling steps, {} Newton step(s), relative residual {:.1e}",
        c.iterations, c.newton_steps, c.residual
    );
    let scipy = scipy_reference();
    let (hdp, seed_care) = (table(&seed002::P_CT_HDP), table(&seed002::P_CARE));
    match &scipy {
        Some((pc, _)) => print_side_by_side(
            &["P_care (costate)", "SciPy solve_continuous_are"],
            &[c.p.as_ref(), pc.as_ref()],
        ),
        None => print_side_by_side(&["P_care (costate)"], &[c.p.as_ref()]),
    }
    println!();
    print_side_by_side(
        &["seed 002 P_CT-HDP", "seed 002 P_CARE"],
        &[hdp.as_ref(), seed_care.as_ref()],
    );
    let d_scipy = scipy
        .as_ref()
        .map(|(pc, _)| max_abs_diff(c.p.as_ref(), pc.as_ref()));
    let d_hdp = max_abs_diff(c.p.as_ref(), hdp.as_ref());
    let d_care = max_abs_diff(c.p.as_ref(), seed_care.as_ref());
    let rounds_to_hdp = (0..4).all(|i| {
        (0..4).all(|j| ((c.p[(i, j)] * 1e4).round() / 1e4 - seed002::P_CT_HDP[i][j]).abs() < 1e-12)
    });
    println!(
        "max |P_care - SciPy| = {}; max |P_care - P_CT-HDP| = {d_hdp:.1e} (rounds to the table at 4 decimals: {rounds_to_hdp}); max |P_care - seed P_CARE| = {d_care:.4}",
        d_scipy.map_or("n/a".to_string(), |d| format!("{d:.1e}"))
    );
    let k: Vec<String> = (0..4).map(|j| format!("{:.6}", c.k[(0, j)])).collect();
    println!("K_care = [{}]\n", k.join(", "));

    let (ad, bd) = zoh(a.as_ref(), b.as_ref(), t)?;
    let qd = Mat::from_fn(4, 4, |i, j| q[(i, j)] * t);
    let rd = Mat::from_fn(1, 1, |_, _| r[(0, 0)] * t);
    let dsol = dare(ad.as_ref(), bd.as_ref(), qd.as_ref(), rd.as_ref())?;
    println!(
        "ZOH at T = {t}, DARE with Q T, R T: {} doubling steps, {} Newton step(s), relative residual {:.1e}",
        dsol.iterations, dsol.newton_steps, dsol.residual
    );
    let adhdp = table(&seed002::P_DT_ADHDP);
    match &scipy {
        Some((_, pd)) => print_side_by_side(
            &[
                "P_dare (costate)",
                "SciPy solve_discrete_are",
                "seed 002 P_DT-ADHDP",
            ],
            &[dsol.p.as_ref(), pd.as_ref(), adhdp.as_ref()],
        ),
        None => print_side_by_side(
            &["P_dare (costate)", "seed 002 P_DT-ADHDP"],
            &[dsol.p.as_ref(), adhdp.as_ref()],
        ),
    }
    if let Some((_, pd)) = &scipy {
        println!(
            "max |P_dare - SciPy| = {:.1e}",
            max_abs_diff(dsol.p.as_ref(), pd.as_ref())
        );
    }
    println!(
        "max |P_dare - P_care| = {:.4} (the sampled problem tends to the continuous one as T -> 0)",
        max_abs_diff(dsol.p.as_ref(), c.p.as_ref())
    );
    let kd: Vec<String> = (0..4).map(|j| format!("{:.6}", dsol.k[(0, j)])).collect();
    println!("K_dare = [{}]", kd.join(", "));

    // closed loop on the exact sampled plant, u held over each sample: CARE gain vs DARE gain
    let steps = 600;
    let mut xc = [1.0, 0.0, 0.0, 0.0];
    let mut xd = xc;
    let mut rows = Vec::new();
    let (mut s1, mut s4, mut d1, mut d4) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for kstep in 0..=steps {
        let time = kstep as f64 * t;
        rows.push(vec![
            time, xc[0], xc[1], xc[2], xc[3], xd[0], xd[1], xd[2], xd[3],
        ]);
        s1.push((time, xc[0]));
        s4.push((time, xc[3]));
        d1.push((time, xd[0]));
        d4.push((time, xd[3]));
        let uc: f64 = (0..4).map(|j| c.k[(0, j)] * xc[j]).sum();
        let ud: f64 = (0..4).map(|j| dsol.k[(0, j)] * xd[j]).sum();
        let step = |x: &[f64; 4], u: f64| -> [f64; 4] {
            std::array::from_fn(|i| (0..4).map(|j| ad[(i, j)] * x[j]).sum::<f64>() + bd[(i, 0)] * u)
        };
        xc = step(&xc, uc);
        xd = step(&xd, ud);
    }
    let dir = out_dir("power_plant_lqr")?;
    write_csv(
        &dir.join("closed_loop.csv"),
        &[
            "t", "x1_care", "x2_care", "x3_care", "x4_care", "x1_dare", "x2_dare", "x3_dare",
            "x4_dare",
        ],
        &rows,
    )?;
    line_plot(
        &dir.join("closed_loop.png"),
        "Power plant, x0 = (1,0,0,0): CARE gain vs DARE gain (ZOH, T = 0.01)",
        "t [s]",
        "state",
        &[
            Series::new("x1 (CARE K)", s1),
            Series::new("x4 (CARE K)", s4),
            Series::dashed("x1 (DARE K)", d1),
            Series::dashed("x4 (DARE K)", d4),
        ],
    )?;
    result_line(&serde_json::json!({
        "P_care": mat_json(c.p.as_ref()),
        "P_dare": mat_json(dsol.p.as_ref()),
        "residual_care": c.residual,
        "residual_dare": dsol.residual,
    }));
    Ok(())
}
