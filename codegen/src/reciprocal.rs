//! Strength reduction before emission: divisions that share a denominator become
//! multiplications by its reciprocal, computed once. Derivative code divides many tangents by
//! the same denominator (the quotient rule's scale), and a division costs several times a
//! multiplication; `a * (1 / b)` may differ from `a / b` in the last bit.

use rustc_hash::FxHashMap;

use crate::graph::{GraphData, Id, Node};
use crate::op::Op;

/// How many divisions must share a denominator before it is inverted: with two, one division
/// and two multiplications replace two divisions, which is one operation more for a small gain.
const MIN_USES: usize = 3;

/// The roots rebuilt so that every denominator used by `MIN_USES` or more divisions is
/// inverted once.
pub(crate) fn share_reciprocals(g: &mut GraphData, roots: &[Id]) -> Vec<Id> {
    let cone = g.cone(roots);
    let mut uses: FxHashMap<Id, usize> = FxHashMap::default();
    let mut recip: FxHashMap<Id, Id> = FxHashMap::default();
    for &v in &cone {
        if let Some((Op::Div, [a, b, ..])) = g.as_apply(v) {
            if g.as_const(a) == Some(1.0) {
                recip.insert(b, v); // already a reciprocal
            } else {
                *uses.entry(b).or_default() += 1;
            }
        }
    }
    let mut map: FxHashMap<Id, Id> = FxHashMap::default();
    for &v in &cone {
        let Node::Apply(op, args) = g.node(v) else {
            continue;
        };
        let mut a = args;
        for x in &mut a[..op.arity()] {
            *x = map.get(x).copied().unwrap_or(*x);
        }
        let shared = op == Op::Div && uses.get(&args[1]).is_some_and(|&n| n >= MIN_USES);
        let new = if shared {
            let r = match recip.get(&a[1]) {
                Some(&r) => r,
                None => {
                    let one = g.constant(1.0);
                    let r = g.make(Op::Div, &[one, a[1]]);
                    recip.insert(a[1], r);
                    r
                }
            };
            g.make(Op::Mul, &[a[0], r])
        } else if a != args {
            g.make(op, &a[..op.arity()])
        } else {
            v
        };
        if new != v {
            map.insert(v, new);
        }
    }
    roots
        .iter()
        .map(|r| map.get(r).copied().unwrap_or(*r))
        .collect()
}
