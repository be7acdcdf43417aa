//! Contraction before emission, on request: a product whose only use is a sum or difference
//! becomes one fused multiply-add, `a.mul_add(b, c)`. On a target with hardware FMA (x86-64
//! from Haswell with `-C target-cpu`, aarch64) that is one instruction instead of two and half
//! the latency on the chain, which is what gcc's default `-ffp-contract=fast` gives C code.
//!
//! Unlike gcc's contraction, the result does not depend on the target: `f64::mul_add` rounds
//! once everywhere, in hardware or in software. Without hardware FMA it is a library call, so
//! the rewrite is opt-in ([`crate::FunctionBuilder::fused_multiply_add`]).

use rustc_hash::FxHashMap;

use crate::graph::{GraphData, Id, Node};
use crate::op::Op;

/// The roots rebuilt with every single-use product that feeds an addition or subtraction
/// fused into it.
pub(crate) fn fuse_multiply_adds(g: &mut GraphData, roots: &[Id]) -> Vec<Id> {
    let cone = g.cone(roots);
    let mut uses: FxHashMap<Id, usize> = FxHashMap::default();
    for &v in &cone {
        for &a in g.node(v).children() {
            *uses.entry(a).or_default() += 1;
        }
    }
    for &r in roots {
        *uses.entry(r).or_default() += 1;
    }
    let single_product = |g: &GraphData, id: Id| match g.as_apply(id) {
        Some((Op::Mul, [p, q, ..])) if uses.get(&id) == Some(&1) => Some((p, q)),
        _ => None,
    };

    let mut new: FxHashMap<Id, Id> = FxHashMap::default();
    for &v in &cone {
        let Node::Apply(op, args) = g.node(v) else {
            new.insert(v, v);
            continue;
        };
        let (a, b) = (args[0], args[1]);
        // Of two fusable products, the later one is fused: it is usually the one the sum
        // waits for, and the earlier one is ready as the addend.
        let fused = match op {
            Op::Add | Op::Sub => {
                let later_first = if b > a {
                    [(b, a), (a, b)]
                } else {
                    [(a, b), (b, a)]
                };
                later_first.into_iter().find_map(|(product, other)| {
                    single_product(g, product).map(|pq| (pq, product == b, other))
                })
            }
            _ => None,
        };
        let id = match fused {
            Some(((p, q), product_is_rhs, other)) => {
                let (p, q, other) = (new[&p], new[&q], new[&other]);
                let fused_op = match (op, product_is_rhs) {
                    (Op::Sub, true) => Op::NegMulAdd, // other - p q
                    (Op::Sub, false) => Op::MulSub,   // p q - other
                    _ => Op::MulAdd,
                };
                g.make(fused_op, &[p, q, other])
            }
            None => {
                let mut mapped = args;
                for m in &mut mapped[..op.arity()] {
                    *m = new[m];
                }
                g.make(op, &mapped[..op.arity()])
            }
        };
        new.insert(v, id);
    }
    roots.iter().map(|r| new[r]).collect()
}
