//! Scale propagation before emission: constant factors and signs are carried outwards, where
//! they merge with other constants, instead of being multiplied in at every step.
//!
//! Derivative code is full of constant factors: step sizes, masses, the `2` of `d x^2`, the
//! `-1` of `d cos`. Written as built, `0.3 * (2 * (s * c))` costs three multiplications;
//! carried as the pair `(0.6, s * c)` it costs two, and the `0.6` may fold into whatever
//! consumes it. Every node is rewritten as `value = c * base` with a constant `c` and a node
//! `base` free of outer constant factors; a product multiplies the `c`s, a negation flips the
//! sign of `c`, a sum factors out one `c` (`c0 b0 + c1 b1 = c0 (b0 + (c1/c0) b1)`), and a
//! non-linear operation multiplies its argument out (`sin(c b)`), except where an identity
//! lets the factor pass (`(c b)^n = c^n b^n`, `sqrt(c b) = sqrt(c) sqrt(b)` for `c > 0`,
//! `|c b| = |c| |b|`, `sin(-b) = -sin(b)`, `cos(-b) = cos(b)`).
//!
//! Constant factors are re-associated, so results may differ from the graph in the last bits
//! (checked by a property test). The pass is kept only if it lowers the operation count.

use rustc_hash::FxHashMap;

use crate::graph::{GraphData, Id, Node};
use crate::op::Op;

/// `value = c * base`; `base == None` means the value is the constant `c`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Scaled {
    c: f64,
    base: Option<Id>,
}

impl Scaled {
    fn plain(id: Id) -> Self {
        Scaled {
            c: 1.0,
            base: Some(id),
        }
    }
}

/// `roots` with constant factors carried outwards, or `roots` itself if that is not cheaper.
///
/// A factor carried out of a node with several consumers is multiplied in again by each
/// consumer that cannot absorb it, and saved by each that can; which wins depends on the
/// graph, so both variants are built (carrying factors out of every node, or only out of
/// single-use nodes) and the cheapest of the two and the original is kept.
pub(crate) fn propagate_scales(g: &mut GraphData, roots: &[Id]) -> Vec<Id> {
    let everywhere = carry_factors(g, roots, false);
    let single_use = carry_factors(g, roots, true);
    [everywhere, single_use]
        .into_iter()
        .fold(roots.to_vec(), |best, c| {
            if g.ops(&c) < g.ops(&best) { c } else { best }
        })
}

/// The roots rebuilt with constant factors carried outwards; with `single_use_only`, nodes
/// with several consumers are computed whole.
fn carry_factors(g: &mut GraphData, roots: &[Id], single_use_only: bool) -> Vec<Id> {
    let cone = g.cone(roots);
    let mut uses: FxHashMap<Id, usize> = FxHashMap::default();
    for &v in &cone {
        for &c in g.node(v).children() {
            *uses.entry(c).or_default() += 1;
        }
    }
    for &r in roots {
        *uses.entry(r).or_default() += 1;
    }
    let mut scaled: FxHashMap<Id, Scaled> = FxHashMap::default();
    for &v in &cone {
        let s = match g.node(v) {
            Node::Const(bits) => Scaled {
                c: f64::from_bits(bits),
                base: None,
            },
            Node::Symbol(_) => Scaled::plain(v),
            Node::Apply(op, args) => {
                let a: Vec<Scaled> = args[..op.arity()].iter().map(|x| scaled[x]).collect();
                let s = rule(g, op, &a);
                if single_use_only && uses.get(&v).is_some_and(|&n| n > 1) && s.base.is_some() {
                    Scaled::plain(materialize(g, s))
                } else if s.c.is_finite() && s.c != 0.0 || s.base.is_none() && s.c.is_finite() {
                    s
                } else {
                    // a factor over- or underflowed: compute this node as it was written
                    let args: Vec<Id> = a.iter().map(|&x| materialize(g, x)).collect();
                    Scaled::plain(g.make(op, &args))
                }
            }
        };
        scaled.insert(v, s);
    }
    roots.iter().map(|r| materialize(g, scaled[r])).collect()
}

/// The node computing `s`.
fn materialize(g: &mut GraphData, s: Scaled) -> Id {
    match s.base {
        None => g.constant(s.c),
        Some(b) if s.c == 1.0 => b,
        Some(b) if s.c == -1.0 => g.make(Op::Neg, &[b]),
        Some(b) => {
            let k = g.constant(s.c);
            g.make(Op::Mul, &[k, b])
        }
    }
}

fn scaled(c: f64, base: Id) -> Scaled {
    Scaled {
        c,
        base: Some(base),
    }
}

/// The scaled form of `op(a)`.
fn rule(g: &mut GraphData, op: Op, a: &[Scaled]) -> Scaled {
    match op {
        Op::Mul => {
            let base = match (a[0].base, a[1].base) {
                (None, b) | (b, None) => b,
                (Some(x), Some(y)) => Some(g.make(Op::Mul, &[x, y])),
            };
            Scaled {
                c: a[0].c * a[1].c,
                base,
            }
        }
        Op::Div => match (a[0].base, a[1].base) {
            (x, None) => Scaled {
                c: a[0].c / a[1].c,
                base: x,
            },
            (x, Some(y)) => {
                let num = match x {
                    Some(x) => x,
                    None => g.constant(1.0),
                };
                scaled(a[0].c / a[1].c, g.make(Op::Div, &[num, y]))
            }
        },
        Op::Neg => Scaled {
            c: -a[0].c,
            base: a[0].base,
        },
        Op::Add => sum(g, a[0], a[1]),
        Op::Sub => sum(
            g,
            a[0],
            Scaled {
                c: -a[1].c,
                base: a[1].base,
            },
        ),
        Op::Powi(n) => match a[0].base {
            Some(b) => scaled(a[0].c.powi(n), g.make(Op::Powi(n), &[b])),
            None => plain_op(g, op, a),
        },
        Op::Sqrt if a[0].c > 0.0 => match a[0].base {
            Some(b) => scaled(a[0].c.sqrt(), g.make(Op::Sqrt, &[b])),
            None => plain_op(g, op, a),
        },
        Op::Abs => match a[0].base {
            Some(b) => scaled(a[0].c.abs(), g.make(Op::Abs, &[b])),
            None => plain_op(g, op, a),
        },
        // odd functions pass a sign, cos drops it
        Op::Sin | Op::Tan | Op::Tanh if a[0].c == -1.0 => match a[0].base {
            Some(b) => scaled(-1.0, g.make(op, &[b])),
            None => plain_op(g, op, a),
        },
        Op::Cos if a[0].c == -1.0 => match a[0].base {
            Some(b) => Scaled::plain(g.make(Op::Cos, &[b])),
            None => plain_op(g, op, a),
        },
        // select(c, k t, k e) = k select(c, t, e)
        Op::Select(cmp) if a[2].c == a[3].c => match (a[2].base, a[3].base) {
            (Some(t), Some(e)) => {
                let (l, r) = (materialize(g, a[0]), materialize(g, a[1]));
                scaled(a[2].c, g.make(Op::Select(cmp), &[l, r, t, e]))
            }
            _ => plain_op(g, op, a),
        },
        _ => plain_op(g, op, a),
    }
}

/// `op` applied to its operands multiplied out.
fn plain_op(g: &mut GraphData, op: Op, a: &[Scaled]) -> Scaled {
    let args: Vec<Id> = a.iter().map(|&x| materialize(g, x)).collect();
    Scaled::plain(g.make(op, &args))
}

/// `a + b`, factoring out one scale: `c0 b0 + c1 b1 = c0 (b0 + (c1 / c0) b1)`; the factor kept
/// outside is 1 when either scale is.
fn sum(g: &mut GraphData, a: Scaled, b: Scaled) -> Scaled {
    if a.base == b.base {
        // c0 x + c1 x = (c0 + c1) x, and constants add
        return Scaled {
            c: a.c + b.c,
            base: a.base,
        };
    }
    // factor out the scale of a term with a base (a constant term has none to share)
    let (outer, inner) = match (a.base, b.base) {
        (None, _) => (b, a),
        _ if b.c == 1.0 && b.base.is_some() => (b, a),
        _ => (a, b),
    };
    let ratio = inner.c / outer.c;
    let Some(x) = outer.base.filter(|_| ratio.is_finite() && ratio != 0.0) else {
        let (p, q) = (materialize(g, a), materialize(g, b));
        return Scaled::plain(g.make(Op::Add, &[p, q]));
    };
    let rest = match inner.base {
        None => g.constant(ratio),
        Some(y) if ratio == 1.0 => y,
        Some(y) if ratio == -1.0 => return scaled(outer.c, g.make(Op::Sub, &[x, y])),
        Some(y) => {
            let k = g.constant(ratio);
            g.make(Op::Mul, &[k, y])
        }
    };
    scaled(outer.c, g.make(Op::Add, &[x, rest]))
}
