//! The condition estimate of `RiccatiSolution` (SLICOT SB02QD / SB02SD) against the measured
//! error on near-marginal systems whose exact solution is known by construction, and against
//! the exact condition number (the Kronecker form of the operators) at small n.
//!
//! The family: a fast part with a known solution `X_f` and a slow part that the cost does not
//! see (`Q = diag(Q_f, 0)`), whose modes lie at distance `δ` from the stability boundary
//! (the closed loop keeps them, it is block triangular), so `P = diag(X_f, 0)` exactly and
//! `Ω^{-1}` grows like `1 / δ`. CARE: `X_f = diag(x_i)`, `A_f = X_f^{-1}(S - D)` (`S` skew,
//! `D` positive diagonal), `Q_f = 2D + X_f G_f X_f`. DARE: `B_f = I`, `R = X_f`, so
//! `(I + G_f X_f)^{-1} = I / 2` and `Q_f = X_f - A_f' X_f A_f / 2`. Every entry is a dyadic
//! rational of few bits and the structure is hidden by `U = Π H D` (a Sylvester–Hadamard
//! matrix `H` with permuted rows and signed columns, `UU' = nI`): `(UAU'/n, UB, UQU'/n, nR)`
//! has the solution `UPU'/n`, and every product is exact in f64 (checked in integers, so
//! the reference has no rounding error at all).

mod common;

use costate::adp::plant::ProbingNoise;
use costate::lqr::riccati::{FORWARD_ERROR_FACTOR, RiccatiOptions, RiccatiSolver};
use faer::Mat;
use nalgebra::DMatrix;

/// Seeded integers from the crate's SplitMix64 stream (the same numbers everywhere).
struct Rng(ProbingNoise);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(ProbingNoise::new(0.5, seed))
    }
    /// A bit.
    fn coin(&mut self) -> bool {
        self.0.sample() >= 0.0
    }
    /// An integer in `lo..=hi`.
    fn int(&mut self, lo: i64, hi: i64) -> i64 {
        let unit = self.0.sample() + 0.5; // [0, 1)
        (lo + (unit * (hi - lo + 1) as f64) as i64).min(hi)
    }
    /// `k / 16` for `k` in `lo..=hi`.
    fn sixteenth(&mut self, lo: i64, hi: i64) -> f64 {
        self.int(lo, hi) as f64 / 16.0
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Care,
    Dare,
}

/// One member of the family: the data and the exact solution.
struct Case {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    x: Mat<f64>,
}

/// The Sylvester–Hadamard matrix of order `n` (a power of two), rows permuted and columns
/// signed by `rng`.
fn hadamard(n: usize, rng: &mut Rng) -> Mat<f64> {
    let mut perm: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        perm.swap(i, rng.int(0, i as i64) as usize);
    }
    let sign: Vec<f64> = (0..n)
        .map(|_| if rng.coin() { 1.0 } else { -1.0 })
        .collect();
    Mat::from_fn(n, n, |i, j| {
        let h = if (perm[i] & j).count_ones().is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        h * sign[j]
    })
}

/// `a b` by plain loops (exact here: dyadic entries, checked by [`exact_product`]).
fn mm(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), b.ncols(), |i, j| {
        (0..a.ncols()).map(|k| a[(i, k)] * b[(k, j)]).sum()
    })
}

/// The scale `2^s` that makes every entry an integer.
const FIX: i32 = 60;

fn to_int(x: f64) -> i128 {
    let v = x * 2f64.powi(FIX);
    assert!(
        v.fract() == 0.0 && v.abs() < 2f64.powi(120),
        "{x} is not dyadic enough"
    );
    v as i128
}

/// Panics unless `c == a b` holds exactly (the products in `i128`, `a` of `±1`).
fn exact_product(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>) {
    for i in 0..a.nrows() {
        for j in 0..b.ncols() {
            let s: i128 = (0..a.ncols())
                .map(|k| a[(i, k)] as i128 * to_int(b[(k, j)]))
                .sum();
            assert_eq!(s, to_int(c[(i, j)]), "inexact transform at ({i}, {j})");
        }
    }
}

/// `U M U' / n`, checked exact.
fn congruence(u: &Mat<f64>, m: &Mat<f64>) -> Mat<f64> {
    let n = u.nrows() as f64;
    let um = mm(u, m);
    exact_product(u, m, &um);
    let ut = u.transpose().to_owned();
    let mut c = mm(&um, &ut);
    // (UM)U' = (U (UM)')' is a product with ±1 on the left, checked the same way
    exact_product(u, &um.transpose().to_owned(), &c.transpose().to_owned());
    for j in 0..c.ncols() {
        for i in 0..c.nrows() {
            c[(i, j)] /= n;
        }
    }
    c
}

/// The member of size `n` (a power of two) with slow modes at about `delta` from the boundary.
fn case(kind: Kind, n: usize, delta: f64, seed: u64) -> Case {
    let mut rng = Rng::new(seed);
    // the gap as a power of two, so the data stay dyadic
    let delta = 2f64.powi(delta.log2().round() as i32);
    let nf = (n / 4).max(2);
    let xf: Vec<f64> = (0..nf)
        .map(|_| [0.5, 1.0, 2.0][rng.int(0, 2) as usize])
        .collect();
    let m = match kind {
        Kind::Care => (n / 8).max(1),
        Kind::Dare => nf,
    };
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, m);
    let mut q = Mat::<f64>::zeros(n, n);
    let mut r = Mat::<f64>::zeros(m, m);
    let mut x = Mat::<f64>::zeros(n, n);
    for i in 0..nf {
        x[(i, i)] = xf[i];
    }
    match kind {
        Kind::Care => {
            let d: Vec<f64> = (0..nf).map(|_| rng.sixteenth(4, 32)).collect();
            let mut s = Mat::<f64>::zeros(nf, nf);
            for j in 0..nf {
                for i in 0..j {
                    s[(i, j)] = rng.sixteenth(-16, 16);
                    s[(j, i)] = -s[(i, j)];
                }
            }
            for i in 0..nf {
                for j in 0..nf {
                    let sd = s[(i, j)] - if i == j { d[i] } else { 0.0 };
                    a[(i, j)] = sd / xf[i];
                }
            }
            for i in 0..nf {
                for j in 0..m {
                    b[(i, j)] = rng.sixteenth(-16, 16);
                }
            }
            for i in 0..m {
                r[(i, i)] = 1.0;
            }
            // Q_f = 2D + X_f B_f B_f' X_f
            for i in 0..nf {
                for j in 0..nf {
                    let g: f64 = (0..m).map(|k| b[(i, k)] * b[(j, k)]).sum();
                    q[(i, j)] = xf[i] * g * xf[j] + if i == j { 2.0 * d[i] } else { 0.0 };
                }
            }
            // slow blocks [-d, w; -w, -d]
            let mut k = nf;
            while k < n {
                let d = delta * (1.0 + rng.int(0, 15) as f64 / 8.0);
                if k + 1 < n {
                    let w = rng.sixteenth(8, 32);
                    a[(k, k)] = -d;
                    a[(k + 1, k + 1)] = -d;
                    a[(k, k + 1)] = w;
                    a[(k + 1, k)] = -w;
                    k += 2;
                } else {
                    a[(k, k)] = -d;
                    k += 1;
                }
            }
        }
        Kind::Dare => {
            // |A_f|_F <= 1/2, so A_f' X_f A_f / 2 <= X_f / 2 (x_i within a factor 4)
            let scale = 1.0 / (2 * nf).next_power_of_two() as f64;
            for i in 0..nf {
                for j in 0..nf {
                    a[(i, j)] = rng.sixteenth(-16, 16) * scale;
                }
                b[(i, i)] = 1.0;
                r[(i, i)] = xf[i];
            }
            // Q_f = X_f - A_f' X_f A_f / 2
            for i in 0..nf {
                for j in 0..nf {
                    let t: f64 = (0..nf).map(|k| a[(k, i)] * xf[k] * a[(k, j)]).sum();
                    q[(i, j)] = if i == j { xf[i] } else { 0.0 } - 0.5 * t;
                }
            }
            // slow blocks [c, s; -s, c] with c² + s² = (1 - d)² (s rounded to 2^-36: the
            // gap is d to 1e-11, the data stay exact)
            let mut k = nf;
            while k < n {
                let rho = 1.0 - delta * (1.0 + rng.int(0, 15) as f64 / 8.0);
                if k + 1 < n {
                    let c = (rho * rng.sixteenth(-12, 12) * 256.0).round() / 256.0;
                    let s = ((rho * rho - c * c).sqrt() * 2f64.powi(36)).round() / 2f64.powi(36);
                    a[(k, k)] = c;
                    a[(k + 1, k + 1)] = c;
                    a[(k, k + 1)] = s;
                    a[(k + 1, k)] = -s;
                    k += 2;
                } else {
                    a[(k, k)] = (rho * 2f64.powi(36)).round() / 2f64.powi(36);
                    k += 1;
                }
            }
        }
    }
    // the slow states are driven by the fast ones and the input
    for i in nf..n {
        for j in 0..nf {
            a[(i, j)] = rng.sixteenth(-4, 4);
        }
        for j in 0..m {
            b[(i, j)] = rng.sixteenth(-16, 16);
        }
    }
    let u = hadamard(n, &mut rng);
    let ub = mm(&u, &b);
    exact_product(&u, &b, &ub);
    let mut rn = r.clone();
    for i in 0..m {
        rn[(i, i)] *= n as f64;
    }
    Case {
        a: congruence(&u, &a),
        b: ub,
        q: congruence(&u, &q),
        r: rn,
        x: congruence(&u, &x),
    }
}

fn norm1(m: &Mat<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn rel_err1(p: &Mat<f64>, x: &Mat<f64>) -> f64 {
    norm1(&(p - x)) / norm1(x)
}

fn solve(kind: Kind, c: &Case) -> costate::lqr::RiccatiSolution {
    let opts = RiccatiOptions {
        condition: true,
        ..RiccatiOptions::default()
    };
    let mut s = RiccatiSolver::new(c.a.nrows(), c.b.ncols());
    let (a, b, q, r) = (c.a.as_ref(), c.b.as_ref(), c.q.as_ref(), c.r.as_ref());
    match kind {
        Kind::Care => s.care(a, b, q, r, &opts),
        Kind::Dare => s.dare(a, b, q, r, &opts),
    }
    .expect("solves")
}

const DELTAS: [f64; 3] = [1e-4, 1e-6, 1e-8];

/// The measured error against the exact solution stays within the reported bound
/// `FORWARD_ERROR_FACTOR · condition · u` on every member of sizes `ns`; prints the table of
/// the module docs (`cargo test -p costate --test riccati_condition -- --nocapture`).
fn error_within_bound(ns: &[usize]) {
    let u = f64::EPSILON / 2.0;
    let mut failed = Vec::new();
    println!("| eq | n | δ | rel. error | condition | error / (cond u) | solves |");
    println!("|---|---|---|---|---|---|---|");
    for kind in [Kind::Care, Kind::Dare] {
        for &n in ns {
            for (k, &delta) in DELTAS.iter().enumerate() {
                let c = case(kind, n, delta, 1000 + 10 * n as u64 + k as u64);
                let s = solve(kind, &c);
                let cond = s.condition.expect("asked for");
                let err = rel_err1(&s.p, &c.x);
                println!(
                    "| {kind:?} | {n} | {delta:.0e} | {err:.1e} | {:.1e} | {:.2} | {} |",
                    cond.condition,
                    err / (cond.condition * u),
                    cond.solves
                );
                if err.is_nan() || err > cond.forward_error {
                    failed.push(format!(
                        "{kind:?} n = {n} δ = {delta:e}: error {err:e} > bound {:e}",
                        cond.forward_error
                    ));
                }
                // the conditioning grows like 1/δ: the estimate must see it
                if cond.condition < 0.01 / delta {
                    failed.push(format!(
                        "{kind:?} n = {n} δ = {delta:e}: condition {:e} below 0.01/δ",
                        cond.condition
                    ));
                }
            }
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
fn measured_error_within_condition_bound() {
    error_within_bound(&[4, 16, 64]);
}

/// The same at n = 128 (about 6 s in the test profile, 2 shared cores):
/// `cargo test -p costate --release --test riccati_condition -- --ignored --nocapture`.
#[test]
#[ignore]
fn measured_error_within_condition_bound_n128() {
    error_within_bound(&[128]);
}

/// The `n² x n²` matrix of a linear map on `n x n` matrices (column-major `vec`).
fn kron_of(n: usize, f: impl Fn(&DMatrix<f64>) -> DMatrix<f64>) -> DMatrix<f64> {
    let mut k = DMatrix::zeros(n * n, n * n);
    for c in 0..n * n {
        let mut e = DMatrix::zeros(n, n);
        e[c] = 1.0;
        let y = f(&e);
        for r in 0..n * n {
            k[(r, c)] = y[r];
        }
    }
    k
}

fn dnorm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The exact condition number of the estimate's formula, from the Kronecker forms of `Ω`,
/// `Θ` and `Π` at the exact solution: `(|Θ| |A| + |Ω^{-1}| |Q| + |Π| |G|) / |X|` and the
/// three norms.
fn exact_condition(kind: Kind, c: &Case) -> [f64; 4] {
    let d = |m: &Mat<f64>| DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    let (a, b, q, r, x) = (d(&c.a), d(&c.b), d(&c.q), d(&c.r), d(&c.x));
    let n = a.nrows();
    let g = &b * r.clone().try_inverse().expect("R") * b.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    let ac = match kind {
        Kind::Care => &a - &g * &x,
        Kind::Dare => (&eye + &g * &x).try_inverse().expect("I + GX") * &a,
    };
    let y = match kind {
        Kind::Care => x.clone(),
        Kind::Dare => &x * &ac,
    };
    let omega = kron_of(n, |z| match kind {
        Kind::Care => ac.transpose() * z + z * &ac,
        Kind::Dare => ac.transpose() * z * &ac - z,
    });
    let inv = omega.try_inverse().expect("Ω nonsingular");
    let theta = &inv * kron_of(n, |w| w.transpose() * &y + y.transpose() * w);
    let pi = &inv * kron_of(n, |w| y.transpose() * w * &y);
    let (ni, nt, np) = (dnorm1(&inv), dnorm1(&theta), dnorm1(&pi));
    let cond = (nt * dnorm1(&a) + ni * dnorm1(&q) + np * dnorm1(&g)) / dnorm1(&x);
    [cond, ni, nt, np]
}

/// The estimate is a lower bound of the exact formula (Higham's estimator) and within a
/// factor 3 of it, for n = 4 and 8 (well-conditioned members and near-marginal ones with
/// δ = 1e-4); for δ = 1e-6, 1e-8 it is computed at the computed `P`, whose closed loop is
/// that close to the exact one only to `|dP| / δ`, so the condition number and `|Ω^{-1}|` are
/// only checked within a factor 10 there, and `|Θ|`, `|Π|` not at all (an error `ε / δ` of
/// `P` along the slow modes, amplified by `|Ω^{-1}| ~ 1 / δ`, changes `Θ` at order one: 24
/// against 1.5 for the CARE at n = 8, δ = 1e-8 of an earlier seed).
#[test]
fn estimate_matches_the_kronecker_form() {
    let mut failed = Vec::new();
    for kind in [Kind::Care, Kind::Dare] {
        for n in [4usize, 8] {
            for (k, &delta) in [0.25, 1e-4, 1e-6, 1e-8].iter().enumerate() {
                let c = case(kind, n, delta, 7 + 10 * n as u64 + k as u64);
                let s = solve(kind, &c);
                let est = s.condition.expect("asked for");
                let [cond, ni, nt, np] = exact_condition(kind, &c);
                println!(
                    "{kind:?} n = {n} δ = {delta:.0e}: condition {:.3e} / exact {cond:.3e}, \
                     |Ω^-1| {:.3e} / {ni:.3e}, |Θ| {:.3e} / {nt:.3e}, |Π| {:.3e} / {np:.3e}",
                    est.condition, est.omega_inverse, est.theta, est.pi
                );
                let (lo, hi) = if delta >= 1e-4 {
                    (1.0 / 3.0, 1.0 + 1e-6)
                } else {
                    (0.1, 10.0)
                };
                let checks = [
                    ("condition", est.condition, cond),
                    ("|Ω^-1|", est.omega_inverse, ni),
                    ("|Θ|", est.theta, nt),
                    ("|Π|", est.pi, np),
                ];
                let checked = if delta >= 1e-4 { 4 } else { 2 };
                for &(what, e, t) in &checks[..checked] {
                    let ratio = e / t;
                    if !(lo..=hi).contains(&ratio) {
                        failed.push(format!(
                            "{kind:?} n = {n} δ = {delta:e}: {what} estimate / exact = {ratio}"
                        ));
                    }
                }
            }
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

/// Without the option there is no estimate (and no cost); the bound is reported for the
/// scalar DARE `x+ = x + u`, `Q = R = 1` (P the golden ratio), whose operators are scalars:
/// `Ω = a_c² - 1`, so the estimate is exact there.
#[test]
fn option_off_and_scalar_case() {
    let one = Mat::from_fn(1, 1, |_, _| 1.0);
    let mut s = RiccatiSolver::new(1, 1);
    let plain = s
        .dare(&one, &one, &one, &one, &RiccatiOptions::default())
        .expect("solves");
    assert!(plain.condition.is_none());
    let opts = RiccatiOptions {
        condition: true,
        ..RiccatiOptions::default()
    };
    let sol = s.dare(&one, &one, &one, &one, &opts).expect("solves");
    let c = sol.condition.expect("asked for");
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let ac = 1.0 / (1.0 + phi); // (1 + G X)^{-1} A
    let omega_inv = 1.0 / (1.0 - ac * ac);
    let theta = 2.0 * phi * ac * omega_inv;
    let pi = (phi * ac).powi(2) * omega_inv;
    let exact = (theta + omega_inv + pi) / phi;
    assert!((c.omega_inverse / omega_inv - 1.0).abs() < 1e-12, "{c:?}");
    assert!(
        (c.condition / exact - 1.0).abs() < 1e-12,
        "{c:?} vs {exact}"
    );
    assert!(
        (c.forward_error / (FORWARD_ERROR_FACTOR * exact * f64::EPSILON / 2.0) - 1.0).abs() < 1e-12
    );
}

/// On every standard real case of SciPy's ARE suite with n <= 64 (CAREX / DAREX, indefinite
/// `Q`s and near-singular closed loops among them), the estimate is a number a user can read:
/// positive and finite, or infinite, never NaN, with a forward error bound in `[0, 1]`; and
/// CAREX 14 (`#13`, closed-loop poles at -5e-13 ± 1i) is reported as ill-conditioned.
#[test]
fn scipy_suite_estimates_are_readable() {
    let d = common::fixture("scipy_are.json");
    let opts = RiccatiOptions {
        condition: true,
        ..RiccatiOptions::default()
    };
    let mut failed = Vec::new();
    for c in d["cases"].as_array().expect("cases") {
        let general = ["E", "S", "complex"].iter().any(|k| c.get(k).is_some());
        if general || c["n"].as_u64().expect("n") > 64 {
            continue;
        }
        let kind = c["kind"].as_str().expect("kind");
        let name = format!("{kind} {} #{}", c["suite"], c["index"]);
        let [a, b, q, r] = [&c["A"], &c["B"], &c["Q"], &c["R"]].map(common::mat);
        let mut s = RiccatiSolver::new(a.nrows(), b.ncols());
        let sol = if kind == "care" {
            s.care(&a, &b, &q, &r, &opts)
        } else {
            s.dare(&a, &b, &q, &r, &opts)
        };
        let Ok(sol) = sol else { continue };
        // the singular-R DARE goes the generalized route, which reports none
        let Some(k) = sol.condition else { continue };
        println!(
            "{name}: condition {:.1e}, forward error bound {:.1e}, {} solves",
            k.condition, k.forward_error, k.solves
        );
        let readable = (k.condition > 0.0 || k.condition == f64::INFINITY)
            && !k.condition.is_nan()
            && (0.0..=1.0).contains(&k.forward_error);
        if !readable {
            failed.push(format!("{name}: {k:?}"));
        }
        if kind == "care" && c["index"] == 13 && k.condition < 1e8 {
            failed.push(format!(
                "{name}: condition {:e} for poles at 5e-13",
                k.condition
            ));
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}
