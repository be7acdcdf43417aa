//! Rewrite rules applied while a node is built, so the graph never holds the unsimplified form.
//!
//! **Soundness:** a rule may only change the value of an expression at points where the
//! original is undefined (NaN or infinite somewhere inside). Each rule says why it holds.
//! Constant folding that would produce NaN or an infinity is refused, so such expressions stay
//! in the graph and fail at run time exactly as written.
//!
//! Signed zeros: rules treat `-0.0` and `+0.0` as the same value, as IEEE comparison does
//! (`x * 0` becomes `+0.0` even for negative `x`). The one operation that tells them apart on
//! finite values is `atan2(±0, x < 0) = ±π`, a point on its branch cut where it is
//! discontinuous; there the simplified value may have the other sign of π.
//!
//! Rules only ever build nodes that are no larger than what they replace, so rewriting
//! terminates. The rules that keep a select's branch not taken out of derivatives run before
//! these, with or without simplification (`guard.rs`).

use crate::graph::{GraphData, Id};
use crate::op::{Cmp, Op};

/// The simplified form of `op(a)`, or `None` to build the node as given. Operands of
/// commutative operations arrive in canonical order.
pub(crate) fn rewrite(g: &mut GraphData, op: Op, a: &[Id]) -> Option<Id> {
    if let Some(id) = fold(g, op, a) {
        return Some(id);
    }
    // Every operand constant but folding refused: the value is NaN or infinite, and the
    // identities below assume finite operands (`0 / 0` would become 0, `inf - inf` 0,
    // `inf * 0` 0), so the node is kept as written.
    if a.iter().all(|&id| g.as_const(id).is_some()) {
        return None;
    }
    match op {
        Op::Add => add(g, a[0], a[1]),
        Op::Sub => sub(g, a[0], a[1]),
        Op::Mul => mul(g, a[0], a[1]),
        Op::Div => div(g, a[0], a[1]),
        Op::Neg => neg(g, a[0]),
        Op::Powi(n) => powi(g, a[0], n),
        Op::Sqrt => match g.as_apply(a[0]) {
            // sqrt(x^2) = |x| for every finite x
            Some((Op::Powi(2), [x, ..])) => Some(g.make(Op::Abs, &[x])),
            _ => None,
        },
        Op::Exp => match g.as_apply(a[0]) {
            // exp(ln x) = x wherever ln x is defined (x > 0), and at x = 0 (exp(-inf) = 0)
            Some((Op::Ln, [x, ..])) => Some(x),
            _ => None,
        },
        Op::Ln => match g.as_apply(a[0]) {
            // ln(exp x) = x wherever exp x is finite
            Some((Op::Exp, [x, ..])) => Some(x),
            _ => None,
        },
        // cos is even, sin, tan and tanh are odd
        Op::Cos => negated(g, a[0]).map(|x| g.make(Op::Cos, &[x])),
        Op::Sin | Op::Tan | Op::Tanh => negated(g, a[0]).map(|x| {
            let f = g.make(op, &[x]);
            g.make(Op::Neg, &[f])
        }),
        Op::Abs => match g.as_apply(a[0]) {
            // |(|x|)| = |x|; |x^(2k)| = x^(2k)
            Some((Op::Abs, _)) => Some(a[0]),
            Some((Op::Powi(n), _)) if n % 2 == 0 => Some(a[0]),
            // |-x| = |x|
            Some((Op::Neg, [x, ..])) => Some(g.make(Op::Abs, &[x])),
            _ => None,
        },
        Op::Min | Op::Max => (a[0] == a[1]).then_some(a[0]),
        Op::Select(cmp) => select(g, cmp, a),
        Op::Powf | Op::Atan2 | Op::MulAdd | Op::MulSub | Op::NegMulAdd => None,
    }
}

/// Constant folding: every operand constant and a finite result.
fn fold(g: &mut GraphData, op: Op, a: &[Id]) -> Option<Id> {
    let mut v = [0.0; 4];
    for (slot, &id) in v.iter_mut().zip(a) {
        *slot = g.as_const(id)?;
    }
    let r = op.eval(&v[..a.len()]);
    r.is_finite().then(|| g.constant(r))
}

fn is(g: &GraphData, id: Id, value: f64) -> bool {
    g.as_const(id) == Some(value)
}

pub(crate) fn is_zero(g: &GraphData, id: Id) -> bool {
    g.as_const(id) == Some(0.0) // true for -0.0 too
}

/// `x` if `id` is `-x`.
fn negated(g: &GraphData, id: Id) -> Option<Id> {
    match g.as_apply(id) {
        Some((Op::Neg, [x, ..])) => Some(x),
        _ => None,
    }
}

fn add(g: &mut GraphData, a: Id, b: Id) -> Option<Id> {
    if is_zero(g, a) {
        return Some(b); // 0 + b = b
    }
    if is_zero(g, b) {
        return Some(a);
    }
    // a + (-y) = a - y, exactly
    if let Some(y) = negated(g, b) {
        return Some(g.make(Op::Sub, &[a, y]));
    }
    if let Some(y) = negated(g, a) {
        return Some(g.make(Op::Sub, &[b, y]));
    }
    // a + (-k) = a - k for a constant k > 0, exactly (reads as written)
    for (x, k) in [(a, b), (b, a)] {
        if let Some(k) = g.as_const(k)
            && k < 0.0
        {
            let m = g.constant(-k);
            return Some(g.make(Op::Sub, &[x, m]));
        }
    }
    // a + a = 2 a, exactly
    if a == b {
        let two = g.constant(2.0);
        return Some(g.make(Op::Mul, &[two, a]));
    }
    // (select(c, t, 0) + select(c, 0, e) = select(c, t, e) is a rule of `guard.rs`)
    None
}

fn sub(g: &mut GraphData, a: Id, b: Id) -> Option<Id> {
    if is_zero(g, b) {
        return Some(a);
    }
    if is_zero(g, a) {
        return Some(g.make(Op::Neg, &[b])); // 0 - b = -b
    }
    if a == b {
        return Some(g.constant(0.0)); // x - x = 0 for finite x
    }
    // a - (-y) = a + y, exactly
    if let Some(y) = negated(g, b) {
        return Some(g.make(Op::Add, &[a, y]));
    }
    // (-x) - b = -(x + b), exactly: the negation moves outwards, where a sum can absorb it
    if let Some(x) = negated(g, a) {
        let s = g.make(Op::Add, &[x, b]);
        return Some(g.make(Op::Neg, &[s]));
    }
    None
}

fn mul(g: &mut GraphData, a: Id, b: Id) -> Option<Id> {
    if is_zero(g, a) || is_zero(g, b) {
        return Some(g.constant(0.0)); // 0 x = 0 for finite x
    }
    for (k, x) in [(a, b), (b, a)] {
        if is(g, k, 1.0) {
            return Some(x);
        }
        if is(g, k, -1.0) {
            return Some(g.make(Op::Neg, &[x]));
        }
    }
    // (-x) y = -(x y), exactly: negations move outwards, where sums absorb them
    if let Some(x) = negated(g, a) {
        let p = g.make(Op::Mul, &[x, b]);
        return Some(g.make(Op::Neg, &[p]));
    }
    if let Some(y) = negated(g, b) {
        let p = g.make(Op::Mul, &[a, y]);
        return Some(g.make(Op::Neg, &[p]));
    }
    // k1 (k2 x) = (k1 k2) x when k1 k2 is finite (one rounding moves)
    for (k, other) in [(a, b), (b, a)] {
        if let (Some(k1), Some((Op::Mul, [p, q, ..]))) = (g.as_const(k), g.as_apply(other)) {
            for (k2, x) in [(p, q), (q, p)] {
                if let Some(k2) = g.as_const(k2) {
                    let k12 = k1 * k2;
                    if k12.is_finite() && k12 != 0.0 {
                        let c = g.constant(k12);
                        return Some(g.make(Op::Mul, &[c, x]));
                    }
                }
            }
        }
    }
    if a == b {
        return Some(g.make(Op::Powi(2), &[a])); // x x = x^2 (powi(2) is one multiplication)
    }
    // x x^n = x^(n+1)
    for (x, p) in [(a, b), (b, a)] {
        if let Some((Op::Powi(n), [y, ..])) = g.as_apply(p)
            && y == x
            && n > 0
            && n < i32::MAX
        {
            return Some(g.make(Op::Powi(n + 1), &[x]));
        }
    }
    // x select(c, k1, k2) = select(c, k1 x, k2 x) when both products are trivial (k in {0, 1, -1})
    for (x, s) in [(a, b), (b, a)] {
        if let Some((Op::Select(c), [l, r, t, e])) = g.as_apply(s) {
            let trivial = |id| [0.0, 1.0, -1.0].iter().any(|&k| is(g, id, k));
            if trivial(t) && trivial(e) {
                let xt = g.make(Op::Mul, &[x, t]);
                let xe = g.make(Op::Mul, &[x, e]);
                return Some(g.make(Op::Select(c), &[l, r, xt, xe]));
            }
        }
    }
    None
}

fn div(g: &mut GraphData, a: Id, b: Id) -> Option<Id> {
    if is_zero(g, a) {
        return Some(g.constant(0.0)); // 0 / b = 0 for b != 0
    }
    if is(g, b, 1.0) {
        return Some(a);
    }
    if is(g, b, -1.0) {
        return Some(g.make(Op::Neg, &[a]));
    }
    if a == b {
        return Some(g.constant(1.0)); // x / x = 1 for finite x != 0
    }
    if let Some(x) = negated(g, a) {
        let q = g.make(Op::Div, &[x, b]);
        return Some(g.make(Op::Neg, &[q]));
    }
    if let Some(y) = negated(g, b) {
        let q = g.make(Op::Div, &[a, y]);
        return Some(g.make(Op::Neg, &[q]));
    }
    // a / (k b) = (1/k) (a / b): the constant moves outwards, where it can fold with other
    // constant factors (one rounding moves)
    if let Some((Op::Mul, [p, q, ..])) = g.as_apply(b) {
        for (k, y) in [(p, q), (q, p)] {
            if let Some(k) = g.as_const(k) {
                let r = 1.0 / k;
                if r.is_finite() && r != 0.0 && g.as_const(y).is_none() {
                    let q = g.make(Op::Div, &[a, y]);
                    let c = g.constant(r);
                    return Some(g.make(Op::Mul, &[c, q]));
                }
            }
        }
    }
    // x / 2^k = x 2^-k exactly; as a product it can fold with other constant factors
    if let Some(k) = g.as_const(b) {
        let r = 1.0 / k;
        if r.is_finite() && r * k == 1.0 && is_power_of_two(k) {
            let c = g.constant(r);
            return Some(g.make(Op::Mul, &[c, a]));
        }
    }
    None
}

fn is_power_of_two(k: f64) -> bool {
    let bits = k.abs().to_bits();
    k.is_normal() && bits & ((1u64 << 52) - 1) == 0
}

fn neg(g: &mut GraphData, a: Id) -> Option<Id> {
    if let Some(x) = negated(g, a) {
        return Some(x); // -(-x) = x
    }
    // -(x - y) = y - x, exactly
    if let Some((Op::Sub, [x, y, ..])) = g.as_apply(a) {
        return Some(g.make(Op::Sub, &[y, x]));
    }
    None
}

fn powi(g: &mut GraphData, a: Id, n: i32) -> Option<Id> {
    match n {
        0 => return Some(g.constant(1.0)), // x^0 = 1, as f64::powi
        1 => return Some(a),
        _ => {}
    }
    // (x^m)^n = x^(m n) for integer m, n
    if let Some((Op::Powi(m), [x, ..])) = g.as_apply(a)
        && let Some(mn) = m.checked_mul(n)
    {
        return Some(g.make(Op::Powi(mn), &[x]));
    }
    // (-x)^n = x^n for even n, -(x^n) for odd n
    if let Some(x) = negated(g, a) {
        let p = g.make(Op::Powi(n), &[x]);
        return Some(if n % 2 == 0 { p } else { g.make(Op::Neg, &[p]) });
    }
    None
}

fn select(g: &mut GraphData, cmp: Cmp, a: &[Id]) -> Option<Id> {
    let (l, r, t, e) = (a[0], a[1], a[2], a[3]);
    if t == e {
        return Some(t);
    }
    if let (Some(lv), Some(rv)) = (g.as_const(l), g.as_const(r)) {
        return Some(if cmp.holds(lv, rv) { t } else { e });
    }
    // x CMP x is decided for every non-NaN x
    if l == r {
        let holds = matches!(cmp, Cmp::Le | Cmp::Ge | Cmp::Eq);
        return Some(if holds { t } else { e });
    }
    None
}
