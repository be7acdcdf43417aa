//! Guarded terms: what keeps a select's branch not taken out of every derivative.
//!
//! A select with a literal zero branch, `select(c, 0, w)`, is a *guarded* term: where `c`
//! holds it is exactly zero, whatever `w` is, even NaN. Differentiation makes such terms. The
//! partials of `select(c, t, e)` are `select(c, 1, 0)` and `select(c, 0, 1)`, so the adjoint
//! it sends into its `else` branch is `select(c, 0, bar)`, and the tangent it takes from there
//! `select(c, 0, de)`. The branch's own partials may be non-finite where it is not taken
//! (`1 / sqrt(x)` of a negative `x`, `1 / x` at 0: `if x > 0.0 { x.sqrt() } else { 0.0 }`),
//! and a plain product `k * select(c, 0, w)` would turn them into `NaN * 0 = NaN`.
//!
//! The rules here move every product, quotient and negation of a guarded term inside the
//! select (`k * select(c, 0, w) = select(c, 0, k w)`), distribute a product or quotient over a
//! sum of guarded terms, and merge sums of guarded terms on the same condition. So a branch not
//! taken contributes an exact zero to every derivative, forward or reverse, first or second
//! order: the derivative of a select is the select of its branches' derivatives. Each rule
//! keeps the value of the expression wherever it is defined (it changes `NaN * 0` to 0 only).
//!
//! They run in [`GraphData::make`] before the simplifier, and also in a graph without
//! simplification: they are part of what a derivative means, not an optimisation. None makes
//! an expression costlier, except the distribution over a sum of guarded terms (one product
//! per term), which recurses into strictly smaller operands and is bounded in depth.

use crate::graph::{GraphData, Id};
use crate::op::{Cmp, Op};
use crate::simplify::is_zero;

/// The guarded form of `op(a)`, or `None` if no rule applies. Operands of commutative
/// operations arrive in canonical order.
pub(crate) fn rewrite(g: &mut GraphData, op: Op, a: &[Id]) -> Option<Id> {
    match op {
        Op::Mul => {
            let (x, y) = (a[0], a[1]);
            into_guards(g, y, &|g, w| g.make(Op::Mul, &[x, w]))
                .or_else(|| into_guards(g, x, &|g, w| g.make(Op::Mul, &[w, y])))
        }
        Op::Div => {
            let d = a[1];
            into_guards(g, a[0], &|g, w| g.make(Op::Div, &[w, d]))
        }
        // -0 is 0: a negation needs no guard of its own, but moving it inside lets the
        // products around it see the select
        Op::Neg => {
            let (c, l, r, t, e) = guarded(g, a[0])?;
            let (t, e) = (negate(g, t), negate(g, e));
            Some(g.make(Op::Select(c), &[l, r, t, e]))
        }
        Op::Add | Op::Sub => merge(g, op, a[0], a[1]),
        _ => None,
    }
}

/// The condition and branches of `id` if it is a guarded term.
fn guarded(g: &GraphData, id: Id) -> Option<(Cmp, Id, Id, Id, Id)> {
    match g.as_apply(id) {
        Some((Op::Select(c), [l, r, t, e])) if is_zero(g, t) || is_zero(g, e) => {
            Some((c, l, r, t, e))
        }
        _ => None,
    }
}

/// `-x`, a literal zero kept as it is.
fn negate(g: &mut GraphData, x: Id) -> Id {
    if is_zero(g, x) {
        x
    } else {
        g.make(Op::Neg, &[x])
    }
}

/// How many levels of a sum of guarded terms a product is distributed over (2^3 terms at
/// most); past that the sum is taken as it is.
const SUM_DEPTH: u32 = 3;

/// The operation and terms of `id` if it is a sum or difference whose terms are all guarded
/// (or such sums, `depth` levels deep).
fn guarded_sum(g: &GraphData, id: Id, depth: u32) -> Option<(Op, Id, Id)> {
    let Some((op @ (Op::Add | Op::Sub), [a, b, ..])) = g.as_apply(id) else {
        return None;
    };
    let term = |x| guarded(g, x).is_some() || (depth > 0 && guarded_sum(g, x, depth - 1).is_some());
    (term(a) && term(b)).then_some((op, a, b))
}

/// `f(select(c, t, e)) = select(c, f(t), f(e))` for a guarded term, its zero branch kept
/// literal, or `f(a ± b) = f(a) ± f(b)` for a sum of guarded terms; `f` is one product or
/// quotient with `x` as an operand.
fn into_guards(g: &mut GraphData, x: Id, f: &dyn Fn(&mut GraphData, Id) -> Id) -> Option<Id> {
    if let Some((c, l, r, t, e)) = guarded(g, x) {
        let apply = |g: &mut GraphData, b| if is_zero(g, b) { b } else { f(g, b) };
        let (t, e) = (apply(g, t), apply(g, e));
        return Some(g.make(Op::Select(c), &[l, r, t, e]));
    }
    let (op, a, b) = guarded_sum(g, x, SUM_DEPTH)?;
    let (a, b) = (f(g, a), f(g, b));
    Some(g.make(op, &[a, b]))
}

/// `select(c, t1, e1) ± select(c, t2, e2) = select(c, t1 ± t2, e1 ± e2)` for two guarded
/// terms on the same condition: fewer operations, and the result is one guarded term again
/// (`select(c, t, 0) + select(c, 0, e) = select(c, t, e)`: the branches never both count).
fn merge(g: &mut GraphData, op: Op, a: Id, b: Id) -> Option<Id> {
    let (c1, l1, r1, t1, e1) = guarded(g, a)?;
    let (c2, l2, r2, t2, e2) = guarded(g, b)?;
    if (c1, l1, r1) != (c2, l2, r2) {
        return None;
    }
    let combine = |g: &mut GraphData, x, y| match (is_zero(g, x), is_zero(g, y)) {
        (_, true) => x,
        (true, false) if op == Op::Add => y,
        (true, false) => g.make(Op::Neg, &[y]),
        (false, false) => g.make(op, &[x, y]),
    };
    let (t, e) = (combine(g, t1, t2), combine(g, e1, e2));
    Some(g.make(Op::Select(c1), &[l1, r1, t, e]))
}
