//! Property tests of the engine over random expression graphs.
//!
//! The generator draws a random expression tree ([`Ast`], this file's own type) over three
//! variables `x0, x1, x2 in [-2, 2]` and constants, using every operation of the engine, with
//! up to 8 levels of randomly chosen operations. A taming pass then makes every operand lie
//! in its op's domain and keeps magnitudes moderate, by interval arithmetic over the input
//! box: arguments of `sqrt`, `ln` and `powf` bases that may be small become `a^2 + c`,
//! denominators that may vanish become `1 + d^2`, `tan` arguments `0.7 tanh(a)`, `exp`
//! arguments and large intermediates are squashed with `tanh`. These wrappers are ordinary
//! nodes of the tree, so the engine builds exactly what the reference evaluates.
//!
//! Properties, each over at least 2,000 cases:
//! - (a) simplification is sound: the tree evaluated directly in `f64` (an independent
//!   reference, not the engine's op table) equals the engine's value with [`Graph::new`]
//!   (simplifying), by [`Graph::eval`] and by a [`costate_codegen::Tape`], to 1e-12
//!   relative, and equals [`Graph::without_simplification`] exactly;
//! - (b) the gradient by reverse mode ([`Graph::gradient`]) equals forward mode
//!   ([`Graph::forward`], one seed per variable) and central differences of the reference,
//!   with and without simplification;
//! - (c) the Hessian ([`Graph::hessian`]) is symmetric through `get(i, j)` and equals central
//!   differences of the engine's gradient;
//! - (d) [`Graph::lambda_hessian`] of two random outputs with symbolic multipliers equals
//!   `sum_k lambda_k hessian(output_k)` at random multipliers.
//!
//! Derivative checks skip points within 1e-4 of a kink (abs, min, max, select, the branch
//! cut and the origin of atan2): each case carries four candidate points and uses the first
//! one clear of every kink.

use costate_codegen::{Cmp, Expr, Graph, JacobianMethod};
use proptest::prelude::*;

/// Number of variables.
const N: usize = 3;
/// Half-width of the input box.
const BOX: f64 = 2.0;
/// Magnitude above which an intermediate is squashed back with `tanh`.
const LIMIT: f64 = 10.0;
/// Central-difference step.
const H: f64 = 1e-6;
/// Tolerance of derivatives against central differences (relative, floor 1).
const FD_TOL: f64 = 1e-6;
/// Tolerance between two exact derivative computations (relative, floor 1).
const MODE_TOL: f64 = 1e-10;
/// Tolerance of simplified against reference values (relative to the largest intermediate).
const SIMPLIFY_TOL: f64 = 1e-12;
/// How close to a kink a derivative check may come.
const KINK: f64 = 1e-4;
/// Maximum number of levels of random operations.
const DEPTH: u32 = 8;
/// Weight of a leaf against 15 for the operations, below the root (which is always an op).
const LEAF: u32 = 7;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Un {
    Neg,
    Powi(i32),
    Sqrt,
    Exp,
    Ln,
    Sin,
    Cos,
    Tan,
    Tanh,
    Abs,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Powf,
    Atan2,
    Min,
    Max,
}

/// A random expression: what the engine builds and what the reference evaluates.
#[derive(Clone, Debug, PartialEq)]
enum Ast {
    Var(usize),
    Const(f64),
    Un(Un, Box<Ast>),
    Bin(Bin, Box<Ast>, Box<Ast>),
    /// `if l CMP r { t } else { e }`, operands `[l, r, t, e]`
    Select(Cmp, Box<[Ast; 4]>),
}

fn un(op: Un, a: Ast) -> Ast {
    Ast::Un(op, Box::new(a))
}

fn bin(op: Bin, a: Ast, b: Ast) -> Ast {
    Ast::Bin(op, Box::new(a), Box::new(b))
}

impl Ast {
    fn size(&self) -> usize {
        match self {
            Ast::Var(_) | Ast::Const(_) => 1,
            Ast::Un(_, a) => 1 + a.size(),
            Ast::Bin(_, a, b) => 1 + a.size() + b.size(),
            Ast::Select(_, s) => 1 + s.iter().map(Ast::size).sum::<usize>(),
        }
    }
}

// ---- generation ---------------------------------------------------------------------------

fn leaf() -> impl Strategy<Value = Ast> {
    prop_oneof![
        4 => (0..N).prop_map(Ast::Var),
        1 => prop::sample::select(vec![0.0, 1.0, -1.0, 2.0, 0.5, -0.25]).prop_map(Ast::Const),
        1 => (-3.0..3.0f64).prop_map(Ast::Const),
    ]
}

fn un_op() -> impl Strategy<Value = Un> {
    prop_oneof![
        Just(Un::Neg),
        prop::sample::select(vec![-3, -2, -1, 0, 1, 2, 3, 4, 5]).prop_map(Un::Powi),
        Just(Un::Sqrt),
        Just(Un::Exp),
        Just(Un::Ln),
        Just(Un::Sin),
        Just(Un::Cos),
        Just(Un::Tan),
        Just(Un::Tanh),
        Just(Un::Abs),
    ]
}

fn bin_op() -> impl Strategy<Value = Bin> {
    prop::sample::select(vec![
        Bin::Add,
        Bin::Sub,
        Bin::Mul,
        Bin::Div,
        Bin::Powf,
        Bin::Atan2,
        Bin::Min,
        Bin::Max,
    ])
}

fn cmp() -> impl Strategy<Value = Cmp> {
    prop::sample::select(vec![Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge, Cmp::Eq, Cmp::Ne])
}

/// A random tree of at most `depth` levels of operations, before taming. Below the root a
/// node is a leaf with probability `LEAF / (LEAF + 15)`; the mean number of children (about
/// 1.1) makes every depth up to the bound common without making large trees the rule.
fn raw(depth: u32, leaf_weight: u32) -> BoxedStrategy<Ast> {
    if depth == 0 {
        return leaf().boxed();
    }
    let inner = raw(depth - 1, LEAF);
    prop_oneof![
        leaf_weight => leaf(),
        4 => (un_op(), inner.clone()).prop_map(|(op, a)| un(op, a)),
        4 => (bin_op(), inner.clone(), inner.clone()).prop_map(|(op, a, b)| bin(op, a, b)),
        1 => (cmp(), inner.clone(), inner.clone(), inner.clone(), inner.clone())
            .prop_map(|(c, l, r, t, e)| Ast::Select(c, Box::new([l, r, t, e]))),
        // a comparison of a subexpression with itself, which the simplifier decides
        1 => (cmp(), inner.clone(), inner.clone(), inner.clone())
            .prop_map(|(c, l, t, e)| Ast::Select(c, Box::new([l.clone(), l, t, e]))),
        // the same subexpression on both sides of an operation (x - x, x * x, x / x, ..)
        1 => (bin_op(), inner).prop_map(|(op, a)| bin(op, a.clone(), a)),
    ]
    .boxed()
}

/// A random tree with every operand in its op's domain and moderate magnitudes.
fn expr() -> impl Strategy<Value = Ast> {
    raw(DEPTH, 0).prop_map(|a| tame(a).0)
}

/// Bounds of a value over the input box (conservative).
#[derive(Clone, Copy, Debug)]
struct Iv {
    lo: f64,
    hi: f64,
}

impl Iv {
    fn new(a: f64, b: f64) -> Iv {
        Iv {
            lo: a.min(b),
            hi: a.max(b),
        }
    }
    fn hull(vals: &[f64]) -> Iv {
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Iv { lo, hi }
    }
    fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
    fn monotone(self, f: impl Fn(f64) -> f64) -> Iv {
        Iv::new(f(self.lo), f(self.hi))
    }
}

/// `limit * tanh(a / m)` when `|a|` may exceed `limit` (m its bound): a smooth squash into
/// `(-limit, limit)` with a derivative no larger than that of `a`.
fn squash(a: Ast, iv: Iv, limit: f64) -> (Ast, Iv) {
    let m = iv.mag();
    if m <= limit {
        return (a, iv);
    }
    let scaled = bin(Bin::Mul, Ast::Const(1.0 / m), a);
    let out = bin(Bin::Mul, Ast::Const(limit), un(Un::Tanh, scaled));
    (
        out,
        Iv::new(limit * (iv.lo / m).tanh(), limit * (iv.hi / m).tanh()),
    )
}

/// `a^2 + c` (c in [0.25, 1]): positive, and as smooth as `a`. Small operands are squared as
/// `a * a` (which the simplifier turns into `a^2`), larger ones as `a.powi(2)` so the tree
/// does not double.
fn square(a: Ast) -> Ast {
    if a.size() <= 6 {
        bin(Bin::Mul, a.clone(), a)
    } else {
        un(Un::Powi(2), a)
    }
}

/// `a^2 + c` with `a` squashed into (-3, 3): at least `c`, at most `9 + c`.
fn plus_square(a: Ast, iv: Iv, c: f64) -> (Ast, Iv) {
    let (a, iv) = squash(a, iv, 3.0);
    let sq_lo = if iv.lo <= 0.0 && iv.hi >= 0.0 {
        0.0
    } else {
        iv.lo.abs().min(iv.hi.abs()).powi(2)
    };
    let sq_hi = iv.mag().powi(2);
    (
        bin(Bin::Add, square(a), Ast::Const(c)),
        Iv::new(sq_lo + c, sq_hi + c),
    )
}

/// A positive wrapper `a^2 + c`, c in {0.25, 0.5, 0.75, 1} (varied by the size of `a`).
fn positive(a: Ast, iv: Iv) -> (Ast, Iv) {
    let c = 0.25 * (1 + a.size() % 4) as f64;
    plus_square(a, iv, c)
}

/// Whether `iv` keeps away from zero by at least `d`.
fn away_from_zero(iv: Iv, d: f64) -> bool {
    iv.lo >= d || iv.hi <= -d
}

/// Puts every operand inside its op's domain, bottom up, and bounds the result.
fn tame(a: Ast) -> (Ast, Iv) {
    let (out, iv) = match a {
        Ast::Var(i) => (Ast::Var(i), Iv::new(-BOX, BOX)),
        Ast::Const(c) => (Ast::Const(c), Iv::new(c, c)),
        Ast::Un(op, a) => {
            let (a, iv) = tame(*a);
            match op {
                Un::Neg => (un(op, a), Iv::new(-iv.hi, -iv.lo)),
                Un::Powi(n) => {
                    let (a, iv) = if n < 0 && !away_from_zero(iv, 0.3) {
                        positive(a, iv)
                    } else {
                        let limit = if n.abs() >= 3 { 2.0 } else { LIMIT };
                        squash(a, iv, limit)
                    };
                    let iv = if iv.lo < 0.0 && iv.hi > 0.0 {
                        // n >= 0 here
                        if n % 2 == 0 {
                            Iv::new(0.0, iv.mag().powi(n))
                        } else {
                            iv.monotone(|v| v.powi(n))
                        }
                    } else {
                        iv.monotone(|v| v.powi(n))
                    };
                    (un(op, a), iv)
                }
                Un::Sqrt | Un::Ln => {
                    // sqrt of a raw even power is kept: the simplifier rewrites sqrt(x^2)
                    let even_power = matches!(a, Ast::Un(Un::Powi(n), _) if n > 0 && n % 2 == 0);
                    let (a, iv) = if iv.lo >= 0.1 || (op == Un::Sqrt && even_power) {
                        (a, iv)
                    } else {
                        positive(a, iv)
                    };
                    let f = if op == Un::Sqrt { f64::sqrt } else { f64::ln };
                    (un(op, a), iv.monotone(f))
                }
                Un::Exp => {
                    let (a, iv) = if iv.hi > 3.0 {
                        squash(a, iv, 3.0)
                    } else {
                        (a, iv)
                    };
                    (un(op, a), iv.monotone(f64::exp))
                }
                Un::Sin | Un::Cos => (un(op, a), Iv::new(-1.0, 1.0)),
                Un::Tanh => (un(op, a), iv.monotone(f64::tanh)),
                Un::Tan => {
                    let (a, iv) = if iv.mag() > 1.2 {
                        let t = un(Un::Tanh, a);
                        (bin(Bin::Mul, Ast::Const(0.7), t), Iv::new(-0.7, 0.7))
                    } else {
                        (a, iv)
                    };
                    (un(op, a), iv.monotone(f64::tan))
                }
                Un::Abs => {
                    let iv = if iv.lo >= 0.0 {
                        iv
                    } else if iv.hi <= 0.0 {
                        Iv::new(-iv.hi, -iv.lo)
                    } else {
                        Iv::new(0.0, iv.mag())
                    };
                    (un(op, a), iv)
                }
            }
        }
        Ast::Bin(op, a, b) => {
            let (a, ia) = tame(*a);
            let (b, ib) = tame(*b);
            match op {
                Bin::Add => (bin(op, a, b), Iv::new(ia.lo + ib.lo, ia.hi + ib.hi)),
                Bin::Sub => (bin(op, a, b), Iv::new(ia.lo - ib.hi, ia.hi - ib.lo)),
                Bin::Mul => {
                    let c = [ia.lo * ib.lo, ia.lo * ib.hi, ia.hi * ib.lo, ia.hi * ib.hi];
                    (bin(op, a, b), Iv::hull(&c))
                }
                Bin::Div => {
                    let (b, ib) = if away_from_zero(ib, 0.3) {
                        (b, ib)
                    } else {
                        plus_square(b, ib, 1.0)
                    };
                    let r = [ia.lo / ib.lo, ia.lo / ib.hi, ia.hi / ib.lo, ia.hi / ib.hi];
                    (bin(op, a, b), Iv::hull(&r))
                }
                Bin::Powf => {
                    let (a, ia) = if ia.lo >= 0.1 {
                        (a, ia)
                    } else {
                        positive(a, ia)
                    };
                    let (b, ib) = squash(b, ib, 2.5);
                    let c = [
                        ia.lo.powf(ib.lo),
                        ia.lo.powf(ib.hi),
                        ia.hi.powf(ib.lo),
                        ia.hi.powf(ib.hi),
                    ];
                    (bin(op, a, b), Iv::hull(&c))
                }
                Bin::Atan2 => (
                    bin(op, a, b),
                    Iv::new(-std::f64::consts::PI, std::f64::consts::PI),
                ),
                Bin::Min => (bin(op, a, b), Iv::new(ia.lo.min(ib.lo), ia.hi.min(ib.hi))),
                Bin::Max => (bin(op, a, b), Iv::new(ia.lo.max(ib.lo), ia.hi.max(ib.hi))),
            }
        }
        Ast::Select(c, s) => {
            let [l, r, t, e] = *s;
            let (l, _) = tame(l);
            let (r, _) = tame(r);
            let (t, it) = tame(t);
            let (e, ie) = tame(e);
            let iv = Iv::new(it.lo.min(ie.lo), it.hi.max(ie.hi));
            (Ast::Select(c, Box::new([l, r, t, e])), iv)
        }
    };
    squash(out, iv, LIMIT)
}

// ---- the reference and the engine ---------------------------------------------------------

/// What the reference evaluation observed besides the value.
#[derive(Clone, Copy, Debug)]
struct Stats {
    /// The largest magnitude of any intermediate value.
    scale: f64,
    /// The distance to the nearest kink of a variable-dependent operand (abs, min, max,
    /// select, the atan2 branch cut and origin, sqrt at 0).
    kink: f64,
    /// The distance to the nearest discontinuity of the value itself (a select condition,
    /// the sign of a zero on the atan2 branch cut): where rounding could flip a branch.
    tie: f64,
}

impl Default for Stats {
    fn default() -> Self {
        Stats {
            scale: 0.0,
            kink: f64::INFINITY,
            tie: f64::INFINITY,
        }
    }
}

/// The value of `a` at `x` in plain `f64`, and whether it depends on the variables.
fn reference(a: &Ast, x: &[f64; N], st: &mut Stats) -> (f64, bool) {
    let (v, dep) = match a {
        Ast::Var(i) => (x[*i], true),
        Ast::Const(c) => (*c, false),
        Ast::Un(op, a) => {
            let (u, dep) = reference(a, x, st);
            let v = match op {
                Un::Neg => -u,
                Un::Powi(n) => u.powi(*n),
                Un::Sqrt => u.sqrt(),
                Un::Exp => u.exp(),
                Un::Ln => u.ln(),
                Un::Sin => u.sin(),
                Un::Cos => u.cos(),
                Un::Tan => u.tan(),
                Un::Tanh => u.tanh(),
                Un::Abs => u.abs(),
            };
            if dep {
                match op {
                    Un::Abs => st.kink = st.kink.min(u.abs()),
                    Un::Sqrt => st.kink = st.kink.min(v),
                    _ => {}
                }
            }
            (v, dep)
        }
        Ast::Bin(op, a, b) => {
            let (u, da) = reference(a, x, st);
            let (w, db) = reference(b, x, st);
            let v = match op {
                Bin::Add => u + w,
                Bin::Sub => u - w,
                Bin::Mul => u * w,
                Bin::Div => u / w,
                Bin::Powf => u.powf(w),
                Bin::Atan2 => u.atan2(w),
                Bin::Min => u.min(w),
                Bin::Max => u.max(w),
            };
            let dep = da || db;
            match op {
                Bin::Min | Bin::Max if dep && a != b => st.kink = st.kink.min((u - w).abs()),
                Bin::Atan2 if dep => {
                    // the derivative grows like 1/r near the origin; the value jumps across
                    // the negative x axis
                    st.kink = st.kink.min(1e-2 * u.hypot(w));
                    if w < 0.0 {
                        st.kink = st.kink.min(u.abs());
                    }
                    // On the cut itself (a zero y, x < 0 or x = -0) the value depends on the
                    // sign of the zero y (and, at the origin, of x), which the simplifier does
                    // not preserve: `0 * x` becomes the constant +0 where x < 0 gives -0, so
                    // atan2(0 * x, -1) at x = -2 is +pi simplified and -pi as written. A known
                    // limitation (reported with these tests), excluded from property (a) here,
                    // and only here.
                    if u == 0.0 && w <= 0.0 {
                        st.tie = 0.0;
                    }
                }
                _ => {}
            }
            (v, dep)
        }
        Ast::Select(c, s) => {
            let (l, dl) = reference(&s[0], x, st);
            let (r, dr) = reference(&s[1], x, st);
            let (t, dt) = reference(&s[2], x, st);
            let (e, de) = reference(&s[3], x, st);
            let holds = match c {
                Cmp::Lt => l < r,
                Cmp::Le => l <= r,
                Cmp::Gt => l > r,
                Cmp::Ge => l >= r,
                Cmp::Eq => l == r,
                Cmp::Ne => l != r,
            };
            // a condition on constants, or on one subexpression twice, never flips
            if (dl || dr) && s[0] != s[1] {
                st.kink = st.kink.min((l - r).abs());
                st.tie = st.tie.min((l - r).abs());
            }
            (if holds { t } else { e }, dl || dr || dt || de)
        }
    };
    st.scale = st.scale.max(v.abs());
    (v, dep)
}

fn ref_value(a: &Ast, x: &[f64; N]) -> f64 {
    reference(a, x, &mut Stats::default()).0
}

fn ref_stats(a: &Ast, x: &[f64; N]) -> Stats {
    let mut st = Stats::default();
    reference(a, x, &mut st);
    st
}

fn build<'g>(g: &'g Graph, x: &[Expr<'g>], a: &Ast) -> Expr<'g> {
    match a {
        Ast::Var(i) => x[*i],
        Ast::Const(c) => g.constant(*c),
        Ast::Un(op, a) => {
            let u = build(g, x, a);
            match op {
                Un::Neg => -u,
                Un::Powi(n) => u.powi(*n),
                Un::Sqrt => u.sqrt(),
                Un::Exp => u.exp(),
                Un::Ln => u.ln(),
                Un::Sin => u.sin(),
                Un::Cos => u.cos(),
                Un::Tan => u.tan(),
                Un::Tanh => u.tanh(),
                Un::Abs => u.abs(),
            }
        }
        Ast::Bin(op, a, b) => {
            let (u, w) = (build(g, x, a), build(g, x, b));
            match op {
                Bin::Add => u + w,
                Bin::Sub => u - w,
                Bin::Mul => u * w,
                Bin::Div => u / w,
                Bin::Powf => u.powf(w),
                Bin::Atan2 => u.atan2(w),
                Bin::Min => u.min(w),
                Bin::Max => u.max(w),
            }
        }
        Ast::Select(c, s) => {
            let [l, r, t, e] = [0, 1, 2, 3].map(|k| build(g, x, &s[k]));
            let cond = match c {
                Cmp::Lt => l.lt(r),
                Cmp::Le => l.le(r),
                Cmp::Gt => l.gt(r),
                Cmp::Ge => l.ge(r),
                Cmp::Eq => l.eq_to(r),
                Cmp::Ne => l.ne_to(r),
            };
            cond.select(t, e)
        }
    }
}

fn bindings<'g>(x: &[Expr<'g>], p: &[f64; N]) -> Vec<(Expr<'g>, f64)> {
    x.iter().copied().zip(p.iter().copied()).collect()
}

fn shifted(p: &[f64; N], k: usize, by: f64) -> [f64; N] {
    let mut q = *p;
    q[k] += by;
    q
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

/// The first candidate point clear of every kink (by `KINK`) and branch flip, if any.
fn smooth_point(a: &Ast, points: &[[f64; N]]) -> Option<([f64; N], Stats)> {
    points.iter().find_map(|p| {
        let st = ref_stats(a, p);
        (st.kink > KINK * st.scale.max(1.0)).then_some((*p, st))
    })
}

/// The first of `points` at which both `a` and `b` are clear of kinks.
fn smooth_for_both(a: &Ast, b: &Ast, points: &[[f64; N]]) -> Option<[f64; N]> {
    points
        .iter()
        .copied()
        .find(|p| smooth_point(a, &[*p]).is_some() && smooth_point(b, &[*p]).is_some())
}

fn point() -> impl Strategy<Value = [f64; N]> {
    prop::array::uniform3(-BOX..BOX)
}

fn points() -> impl Strategy<Value = [[f64; N]; 4]> {
    prop::array::uniform4(point())
}

/// 2,000 cases per property; `PROPTEST_CASES` may raise it (for a longer search), not lower it.
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .map_or(2000, |n: u32| n.max(2000));
    ProptestConfig {
        cases,
        max_global_rejects: cases * 10,
        ..ProptestConfig::default()
    }
}

/// Reverse, forward and central-difference gradients of `a` in `g` at `p` agree.
fn check_gradient(g: &Graph, a: &Ast, p: &[f64; N], st: &Stats) -> Result<(), TestCaseError> {
    let x = g.symbols("x", N);
    let f = build(g, &x, a);
    let rev = g.gradient(f, &x).unwrap();
    let one = g.constant(1.0);
    let fwd: Vec<Expr<'_>> = (0..N)
        .map(|k| g.forward(&[f], &[(x[k], one)]).unwrap()[0])
        .collect();
    let rev_v = g.eval(&rev, &bindings(&x, p)).unwrap();
    let fwd_v = g.eval(&fwd, &bindings(&x, p)).unwrap();
    for k in 0..N {
        let fd = (ref_value(a, &shifted(p, k, H)) - ref_value(a, &shifted(p, k, -H))) / (2.0 * H);
        // central differences cannot resolve better than the rounding of the function
        let fd_tol = FD_TOL + 8.0 * f64::EPSILON * st.scale / H;
        prop_assert!(
            close(rev_v[k], fwd_v[k], MODE_TOL),
            "d/dx{k}: reverse {} vs forward {}",
            rev_v[k],
            fwd_v[k]
        );
        prop_assert!(
            close(rev_v[k], fd, fd_tol),
            "d/dx{k}: reverse {} vs central difference {fd}",
            rev_v[k]
        );
        prop_assert!(
            close(fwd_v[k], fd, fd_tol),
            "d/dx{k}: forward {} vs central difference {fd}",
            fwd_v[k]
        );
    }
    Ok(())
}

/// The Hessian of `a` in `g` is symmetric through `get` and equals central differences of
/// the engine's gradient at `p`, column by column.
fn check_hessian(g: &Graph, a: &Ast, p: &[f64; N], st: &Stats) -> Result<(), TestCaseError> {
    let x = g.symbols("x", N);
    let f = build(g, &x, a);
    let grad = g.gradient(f, &x).unwrap();
    let hess = g.hessian(f, &x).unwrap();
    prop_assert_eq!(hess.dim(), N);
    prop_assert!(hess.get(N, 0).is_none());
    let mut full = Vec::new();
    for i in 0..N {
        for j in 0..N {
            prop_assert_eq!(hess.get(i, j), hess.get(j, i));
            full.push(hess.get(i, j).unwrap());
        }
    }
    let h = g.eval(&full, &bindings(&x, p)).unwrap();
    let grad_tape = g.tape(&grad, &x).unwrap();
    let g0 = grad_tape.eval(p).unwrap();
    let gscale = g0.iter().fold(st.scale, |m, v| m.max(v.abs()));
    let fd_tol = FD_TOL + 8.0 * f64::EPSILON * gscale / H;
    for j in 0..N {
        let plus = grad_tape.eval(&shifted(p, j, H)).unwrap();
        let minus = grad_tape.eval(&shifted(p, j, -H)).unwrap();
        for i in 0..N {
            let fd = (plus[i] - minus[i]) / (2.0 * H);
            let hij = h[i * N + j];
            prop_assert_eq!(hij, h[j * N + i]);
            // H[i][j] against d grad_i / d x_j, and so (by the loop over all i, j) against
            // d grad_j / d x_i as well: numerical symmetry, not only shared storage
            prop_assert!(
                close(hij, fd, fd_tol),
                "H[{i}][{j}] = {hij} vs central difference of gradient {i} in x{j}: {fd}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// (a) The simplifying graph computes what was written, the non-simplifying one exactly so.
    #[test]
    fn simplified_equals_original(a in expr(), p in point()) {
        let mut st = Stats::default();
        let (reference, _) = reference(&a, &p, &mut st);
        prop_assert!(reference.is_finite(), "the generator left the domain: {reference}");
        // where a select condition or an atan2 branch cut is within rounding of flipping,
        // two roundings of the same mathematics may legitimately take different branches
        prop_assume!(st.tie > 1e-9 * st.scale.max(1.0));

        let raw = Graph::without_simplification();
        let x = raw.symbols("x", N);
        let e = build(&raw, &x, &a);
        let v = raw.eval(&[e], &bindings(&x, &p)).unwrap()[0];
        prop_assert_eq!(v, reference, "without simplification");

        let g = Graph::new();
        let x = g.symbols("x", N);
        let e = build(&g, &x, &a);
        let v = g.eval(&[e], &bindings(&x, &p)).unwrap()[0];
        let tape = g.tape(&[e], &x).unwrap();
        let t = tape.eval(&p).unwrap()[0];
        prop_assert_eq!(v.to_bits(), t.to_bits(), "Graph::eval vs Tape");
        // Rewrites such as k1 (k2 x) = (k1 k2) x, (x^m)^n = x^(mn) or exp(ln x) = x move
        // roundings: each changes an intermediate by a few ulps of its own magnitude, and
        // the tamed ops pass such an absolute error on with bounded gain. So the error is
        // relative to the largest intermediate, not to the result (which may be a small
        // difference of large terms); the floor 1 covers results near zero.
        let tol = SIMPLIFY_TOL * st.scale.max(1.0);
        let within = |what: &str, e: Expr<'_>| -> Result<(), TestCaseError> {
            let w = g.eval(&[e], &bindings(&x, &p)).unwrap()[0];
            prop_assert!(
                (w - reference).abs() <= tol,
                "{what} {w} vs reference {reference} (scale {})",
                st.scale
            );
            Ok(())
        };
        within("simplified", e)?;
        // The emitter's rewrites (scale propagation, shared reciprocals) re-associate
        // constant factors the same way, so the same tolerance holds for what is emitted;
        // fusing multiply-adds only drops roundings, so it holds after that too.
        let emitted = g.emission_form(&[e]).unwrap()[0];
        within("emission form", emitted)?;
        within("fused emission form", g.fused_multiply_adds(&[emitted]).unwrap()[0])?;
    }

    /// (b) Reverse mode == forward mode == central differences, with and without simplification.
    #[test]
    fn gradient_modes_agree_with_differences(a in expr(), ps in points()) {
        let found = smooth_point(&a, &ps);
        prop_assume!(found.is_some());
        let (p, st) = found.unwrap();
        check_gradient(&Graph::new(), &a, &p, &st)?;
        check_gradient(&Graph::without_simplification(), &a, &p, &st)?;
    }

    /// (c) The Hessian is symmetric and is the derivative of the gradient.
    #[test]
    fn hessian_is_symmetric_and_differentiates_the_gradient(a in expr(), ps in points()) {
        let found = smooth_point(&a, &ps);
        prop_assume!(found.is_some());
        let (p, st) = found.unwrap();
        check_hessian(&Graph::new(), &a, &p, &st)?;
        check_hessian(&Graph::without_simplification(), &a, &p, &st)?;
    }

    /// (e) Every Jacobian method gives the same matrix: forward mode, reverse mode and vertex
    /// elimination, on outputs that share subexpressions (and one output feeding another).
    #[test]
    fn jacobian_methods_agree(a in expr(), b in expr(), ps in points()) {
        let p = smooth_for_both(&a, &b, &ps);
        prop_assume!(p.is_some());
        let p = p.unwrap();
        let g = Graph::new();
        let x = g.symbols("x", N);
        let (fa, fb) = (build(&g, &x, &a), build(&g, &x, &b));
        let outputs = [fa, fb, fa * fb + x[0]];
        let value = |method| {
            let jac = g.jacobian_by(&outputs, &x, method).unwrap();
            g.eval(jac.entries(), &bindings(&x, &p)).unwrap()
        };
        let reference = value(JacobianMethod::Forward);
        for method in [
            JacobianMethod::Reverse,
            JacobianMethod::Elimination,
            JacobianMethod::Cheapest,
        ] {
            let v = value(method);
            for (k, (&e, &r)) in v.iter().zip(&reference).enumerate() {
                prop_assert!(
                    close(e, r, MODE_TOL),
                    "{method:?} entry {k}: {e} vs forward {r}"
                );
            }
        }
    }

    /// (d) The lambda-contracted Hessian is the lambda-weighted sum of the Hessians (at a
    /// point where both outputs are twice differentiable: atan2 has none at the origin).
    #[test]
    fn lambda_hessian_is_the_weighted_sum(
        a in expr(),
        b in expr(),
        ps in points(),
        lambda in prop::array::uniform2(-2.0..2.0f64),
    ) {
        let p = smooth_for_both(&a, &b, &ps);
        prop_assume!(p.is_some());
        let p = p.unwrap();
        let g = Graph::new();
        let x = g.symbols("x", N);
        let lam = g.symbols("lambda", 2);
        let outputs = [build(&g, &x, &a), build(&g, &x, &b)];
        let lh = g.lambda_hessian(&outputs, &lam, &x).unwrap();
        let h0 = g.hessian(outputs[0], &x).unwrap();
        let h1 = g.hessian(outputs[1], &x).unwrap();
        prop_assert_eq!(lh.dim(), N);
        let mut all = Vec::new();
        for i in 0..N {
            for j in 0..=i {
                prop_assert_eq!(lh.get(i, j), lh.get(j, i));
                all.extend([lh.get(i, j).unwrap(), h0.get(i, j).unwrap(), h1.get(i, j).unwrap()]);
            }
        }
        let mut at = bindings(&x, &p);
        at.extend([(lam[0], lambda[0]), (lam[1], lambda[1])]);
        let v = g.eval(&all, &at).unwrap();
        for (k, c) in v.chunks(3).enumerate() {
            let sum = lambda[0] * c[1] + lambda[1] * c[2];
            let scale = (lambda[0] * c[1]).abs().max((lambda[1] * c[2]).abs());
            prop_assert!(
                (c[0] - sum).abs() <= MODE_TOL * scale.max(1.0),
                "packed entry {k}: lambda-Hessian {} vs sum {sum}",
                c[0]
            );
        }
    }
}

/// The generator reaches what the properties claim to cover: every op and comparison,
/// negative and zero integer powers, eight levels of random operations, and points clear of
/// kinks for nearly every tree.
#[test]
fn generator_covers_every_op_and_depth() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;

    fn visit(a: &Ast, seen: &mut Vec<String>) -> usize {
        let (name, depth) = match a {
            Ast::Var(_) | Ast::Const(_) => return 0,
            Ast::Un(op, a) => (format!("{op:?}"), visit(a, seen)),
            Ast::Bin(op, a, b) => (format!("{op:?}"), visit(a, seen).max(visit(b, seen))),
            Ast::Select(c, s) => {
                let d = s.iter().map(|a| visit(a, seen)).max().unwrap_or(0);
                (format!("Select({c:?})"), d)
            }
        };
        if !seen.contains(&name) {
            seen.push(name);
        }
        depth + 1
    }

    let mut runner = TestRunner::deterministic();
    let cases = 2000;
    let (mut seen, mut max_depth, mut smooth, mut nontrivial) = (Vec::new(), 0, 0, 0);
    for _ in 0..cases {
        let r = raw(DEPTH, 0).new_tree(&mut runner).unwrap().current();
        max_depth = max_depth.max(visit(&r, &mut Vec::new()));
        let a = tame(r).0;
        visit(&a, &mut seen);
        let ps = points().new_tree(&mut runner).unwrap().current();
        if let Some((p, _)) = smooth_point(&a, &ps) {
            smooth += 1;
            let g = Graph::new();
            let x = g.symbols("x", N);
            let grad = g.gradient(build(&g, &x, &a), &x).unwrap();
            if g.eval(&grad, &bindings(&x, &p))
                .unwrap()
                .iter()
                .any(|&d| d != 0.0)
            {
                nontrivial += 1;
            }
        }
    }
    for op in [
        "Neg",
        "Powi(-3)",
        "Powi(-1)",
        "Powi(0)",
        "Powi(5)",
        "Sqrt",
        "Exp",
        "Ln",
        "Sin",
        "Cos",
        "Tan",
        "Tanh",
        "Abs",
        "Add",
        "Sub",
        "Mul",
        "Div",
        "Powf",
        "Atan2",
        "Min",
        "Max",
        "Select(Lt)",
        "Select(Le)",
        "Select(Gt)",
        "Select(Ge)",
        "Select(Eq)",
        "Select(Ne)",
    ] {
        assert!(seen.iter().any(|s| s == op), "{op} never generated");
    }
    assert_eq!(max_depth, DEPTH as usize);
    assert!(
        smooth >= cases * 95 / 100,
        "only {smooth} of {cases} trees had a smooth point"
    );
    assert!(
        nontrivial >= cases / 2,
        "only {nontrivial} of {cases} gradients were non-zero"
    );
}
