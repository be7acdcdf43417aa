//! Seed 002's power plant learned by ADP: Kleinman's policy iteration (model-based), integral
//! reinforcement learning without `A` (Vrabie et al. 2009) and CT HDP on the seed's schedule,
//! and DT ADHDP Q-learning without `A` and `B` on the ZOH discretisation (T = 0.01, Q T, R T).
//!
//! Plant ([`costate::adp::plant::power_plant`]): A(1,1) = -0.0665, A(4,1) = 0.6 (the source
//! system; the slides lost digits), B as printed, Q = I, R = 1. References: `lqr::riccati::care` and `dare` (agree with SciPy).
//!
//! Schedules (as in the seed):
//! * IRL / CT HDP: the state is measured every 0.1 s, the cost integral over each 0.1 s interval
//!   is the plant's extra state, the policy is updated every 1.5 s (15 intervals for the 10
//!   unknowns of P), 60 s in all = 40 updates. The plant is integrated by RK4 (h = 1e-4).
//!   Excitation: one trajectory under a converging policy settles onto its slowest mode and
//!   the least-squares problem loses rank (`runtime/tests/adp.rs` pins that failure), so the
//!   state is re-initialised to a pseudo-random point of [-1, 1]^4 every 0.5 s (the seed's
//!   "many trajectories with different initial conditions over a compact set").
//! * DT ADHDP: samples every 0.01 s, the Q function (15 unknowns) is updated every 0.15 s, 60 s
//!   = 400 updates, probing noise on u. Each fit uses the last 45 samples (0.45 s): with only
//!   the 15 newest the state hardly moves within a batch and the square 15 x 15 system reaches
//!   rcond ~1e-11 (reported as rank deficient). Three variants are run: the
//!   seed's one greedy update per batch (value iteration: after 400 updates it is still a 4 s
//!   horizon, which is why the seed's P(4,4) is 0.008 short), the same data with 20 greedy
//!   sweeps per batch (fitted Q iteration; valid because the Q equation holds for any applied
//!   u), and Bradtke-Ydstie-Barto Q policy iteration from the stabilizing K = 0.
//!
//! Output: `out/power_plant_adp/{irl,adhdp}.csv` and `.png` (P(1,1), P(1,3), P(2,4), P(4,4)
//! against time, as the seed's figures), then one `RESULT` line.

use costate::adp::irl::{IrlLearner, IrlOptions, IrlRecord, IrlUpdate};
use costate::adp::linalg::max_abs_diff;
use costate::adp::lq::{LqIterationOptions, kleinman};
use costate::adp::plant::{ContinuousLinearPlant, DiscreteLinearPlant, ProbingNoise, power_plant};
use costate::adp::qlearning::{QLearningLqr, QLearningOptions, QUpdate};
use costate::lqr::expm::zoh;
use costate::lqr::riccati::{care, dare};
use costate_examples::seed002::{self, table};
use costate_examples::{
    ExampleError, Series, line_plot, mat_json, out_dir, result_line, write_csv,
};
use faer::{Mat, MatRef};

/// The four entries the seed plots (1-based in the seed).
const TRACKED: [(usize, usize); 4] = [(0, 0), (0, 2), (1, 3), (3, 3)];

fn eye(n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 })
}

fn tracked(p: MatRef<'_, f64>) -> [f64; 4] {
    TRACKED.map(|(i, j)| p[(i, j)])
}

/// IRL or CT HDP on the seed's schedule; returns the final P and the per-update log rows.
fn run_irl(
    update: IrlUpdate,
    a: &Mat<f64>,
    b: &Mat<f64>,
) -> Result<(Mat<f64>, Vec<Vec<f64>>), ExampleError> {
    let (q, r) = (eye(4), eye(1));
    let opts = IrlOptions {
        update,
        batch: Some(15),
        ..Default::default()
    };
    let mut irl = IrlLearner::new(b.as_ref(), r.as_ref(), Mat::zeros(1, 4).as_ref(), opts)?;
    let mut plant = ContinuousLinearPlant::new(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &[0.0, 0.1, 0.0, 0.0],
    )?;
    let mut noise = ProbingNoise::new(1.0, 2007);
    let mut x = [0.0; 4];
    let mut rows = vec![];
    for i in 0..600 {
        if i % 5 == 0 && i > 0 {
            noise.fill(&mut x);
            plant.reset(&x)?;
        }
        let x0 = plant.state().to_vec();
        let cost = plant.advance(irl.gain(), 0.1, 1000)?;
        if let Some(IrlRecord {
            iteration,
            p_change,
            rcond,
            ..
        }) = irl.observe(&x0, plant.state(), cost)?
        {
            let t = (i + 1) as f64 * 0.1;
            let p = tracked(irl.value_matrix());
            if update == IrlUpdate::PolicyIteration && (iteration <= 10 || iteration % 10 == 0) {
                println!(
                    "  IRL  update {iteration:>2}  t = {t:>4.1} s  P11 {:.10} P13 {:.10} P24 {:.10} P44 {:.10}  |dP|/|P| {p_change:.2e}  rcond {rcond:.1e}",
                    p[0], p[1], p[2], p[3]
                );
            }
            rows.push(vec![
                t,
                iteration as f64,
                p[0],
                p[1],
                p[2],
                p[3],
                p_change,
                rcond,
            ]);
        }
    }
    Ok((irl.value_matrix().to_owned(), rows))
}

/// DT Q-learning on the ZOH plant with the seed's schedule.
fn run_q(
    update: QUpdate,
    ad: &Mat<f64>,
    bd: &Mat<f64>,
    dt: f64,
    log: bool,
) -> Result<(Mat<f64>, Vec<Vec<f64>>), ExampleError> {
    let (q, r) = (
        Mat::from_fn(4, 4, |i, j| if i == j { dt } else { 0.0 }),
        Mat::from_fn(1, 1, |_, _| dt),
    );
    let opts = QLearningOptions {
        update,
        batch: Some(15),
        window: Some(45),
        ..Default::default()
    };
    let mut ql = QLearningLqr::new(q.as_ref(), r.as_ref(), Mat::zeros(1, 4).as_ref(), opts)?;
    let mut plant = DiscreteLinearPlant::new(ad.as_ref(), bd.as_ref(), &[0.0, 0.1, 0.0, 0.0])?;
    let mut noise = ProbingNoise::new(1.0, 1994);
    let mut rows = vec![];
    for k in 0..6000 {
        let x = plant.state().to_vec();
        let l = ql.gain();
        let u = [(0..4).map(|j| l[(0, j)] * x[j]).sum::<f64>() + noise.sample()];
        let xn = plant.step(&u)?.to_vec();
        if let Some(rec) = ql.observe(&x, &u, &xn)? {
            let t = (k + 1) as f64 * dt;
            let pm = ql.value_matrix()?;
            let p = tracked(pm.as_ref());
            if log && (rec.iteration <= 5 || rec.iteration % 50 == 0) {
                println!(
                    "  ADHDP update {:>3}  t = {t:>5.2} s  P11 {:.10} P13 {:.10} P24 {:.10} P44 {:.10}  |dH|/|H| {:.2e}  rcond {:.1e}",
                    rec.iteration, p[0], p[1], p[2], p[3], rec.h_change, rec.rcond
                );
            }
            rows.push(vec![
                t,
                rec.iteration as f64,
                p[0],
                p[1],
                p[2],
                p[3],
                rec.h_change,
                rec.rcond,
            ]);
        }
    }
    Ok((ql.value_matrix()?, rows))
}

fn plot(
    path: &std::path::Path,
    title: &str,
    rows: &[Vec<f64>],
    exact: MatRef<'_, f64>,
) -> Result<(), ExampleError> {
    let names = ["P(1,1)", "P(1,3)", "P(2,4)", "P(4,4)"];
    let mut series: Vec<Series> = (0..4)
        .map(|c| Series::new(names[c], rows.iter().map(|r| (r[0], r[2 + c])).collect()))
        .collect();
    let t_end = rows.last().map_or(1.0, |r| r[0]);
    for (c, &(i, j)) in TRACKED.iter().enumerate() {
        series.push(Series::reference(
            format!("{} exact", names[c]),
            vec![(0.0, exact[(i, j)]), (t_end, exact[(i, j)])],
        ));
    }
    line_plot(path, title, "t [s]", "P entries", &series)
}

fn main() -> Result<(), ExampleError> {
    let dir = out_dir("power_plant_adp")?;
    let (a, b) = power_plant();
    let (q, r) = (eye(4), eye(1));
    let p_care = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref())?.p;
    let dt = 0.01;
    let (ad, bd) = zoh(a.as_ref(), b.as_ref(), dt)?;
    let qd = Mat::from_fn(4, 4, |i, j| if i == j { dt } else { 0.0 });
    let rd = Mat::from_fn(1, 1, |_, _| dt);
    let p_dare = dare(ad.as_ref(), bd.as_ref(), qd.as_ref(), rd.as_ref())?.p;

    println!("Kleinman policy iteration (A and B known), K0 = 0 (the plant is open-loop stable):");
    let kl = kleinman(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Mat::zeros(1, 4).as_ref(),
        &LqIterationOptions::default(),
    )?;
    for h in &kl.history {
        println!(
            "  iteration {:>2}  |dP|/|P| {:.3e}  CARE residual {:.3e}",
            h.iteration, h.p_change, h.residual
        );
    }
    let err_kleinman = max_abs_diff(kl.p.as_ref(), p_care.as_ref());
    println!(
        "  {:?} after {} iterations, max |P - P_CARE| = {err_kleinman:.3e}",
        kl.status, kl.iterations
    );

    println!("IRL policy iteration (no A): 0.1 s intervals, update every 1.5 s, 60 s:");
    let (p_irl, irl_rows) = run_irl(IrlUpdate::PolicyIteration, &a, &b)?;
    let err_irl = max_abs_diff(p_irl.as_ref(), p_care.as_ref());
    let (p_cthdp, cthdp_rows) = run_irl(IrlUpdate::Greedy, &a, &b)?;
    let err_cthdp = max_abs_diff(p_cthdp.as_ref(), p_care.as_ref());

    println!("DT ADHDP Q-learning (no A, no B) on the ZOH plant, T = 0.01, 15 samples per update:");
    let (p_adhdp, adhdp_rows) = run_q(QUpdate::Greedy { sweeps: 20 }, &ad, &bd, dt, true)?;
    let err_adhdp = max_abs_diff(p_adhdp.as_ref(), p_dare.as_ref());
    let (p_adhdp1, adhdp1_rows) = run_q(QUpdate::Greedy { sweeps: 1 }, &ad, &bd, dt, false)?;
    let err_adhdp1 = max_abs_diff(p_adhdp1.as_ref(), p_dare.as_ref());
    let (p_qpi, _) = run_q(QUpdate::PolicyIteration, &ad, &bd, dt, false)?;
    let err_qpi = max_abs_diff(p_qpi.as_ref(), p_dare.as_ref());

    let seed_err_ct = max_abs_diff(table(&seed002::P_CT_HDP).as_ref(), p_care.as_ref());
    let seed_err_dt = max_abs_diff(table(&seed002::P_DT_ADHDP).as_ref(), p_dare.as_ref());
    println!("largest entrywise difference to the exact Riccati solution:");
    println!(
        "  CT: IRL policy iteration        {err_irl:.3e}   (seed P_CT-HDP: {seed_err_ct:.3e}, printed to 4 decimals)"
    );
    println!(
        "      CT HDP greedy, same data    {err_cthdp:.3e}   (40 greedy updates with T = 0.1 s: linear convergence)"
    );
    println!("      Kleinman (model-based)      {err_kleinman:.3e}");
    println!(
        "  DT: ADHDP, 20 sweeps per batch  {err_adhdp:.3e}   (seed P_DT-ADHDP: {seed_err_dt:.3e})"
    );
    println!("      ADHDP, 1 sweep (the seed's) {err_adhdp1:.3e}");
    println!("      Q policy iteration          {err_qpi:.3e}");

    let header = ["t", "update", "P11", "P13", "P24", "P44", "change", "rcond"];
    write_csv(&dir.join("irl.csv"), &header, &irl_rows)?;
    write_csv(&dir.join("ct_hdp.csv"), &header, &cthdp_rows)?;
    write_csv(&dir.join("adhdp.csv"), &header, &adhdp_rows)?;
    write_csv(&dir.join("adhdp_one_sweep.csv"), &header, &adhdp1_rows)?;
    plot(
        &dir.join("irl.png"),
        "IRL policy iteration: P entries (power plant)",
        &irl_rows,
        p_care.as_ref(),
    )?;
    plot(
        &dir.join("ct_hdp.png"),
        "CT HDP (greedy): P entries (power plant)",
        &cthdp_rows,
        p_care.as_ref(),
    )?;
    plot(
        &dir.join("adhdp.png"),
        "DT ADHDP Q-learning, 20 sweeps: P entries",
        &adhdp_rows,
        p_dare.as_ref(),
    )?;
    plot(
        &dir.join("adhdp_one_sweep.png"),
        "DT ADHDP Q-learning, 1 sweep (seed): P entries",
        &adhdp1_rows,
        p_dare.as_ref(),
    )?;

    result_line(&serde_json::json!({
        "P_kleinman": mat_json(kl.p.as_ref()),
        "P_irl": mat_json(p_irl.as_ref()),
        "P_adhdp": mat_json(p_adhdp.as_ref()),
        "err_irl": err_irl,
        "err_adhdp": err_adhdp,
        "err_kleinman": err_kleinman,
        "err_ct_hdp_greedy": err_cthdp,
        "err_adhdp_one_sweep": err_adhdp1,
        "err_q_policy_iteration": err_qpi,
        "seed_err_ct_hdp": seed_err_ct,
        "seed_err_dt_adhdp": seed_err_dt,
    }));
    Ok(())
}
