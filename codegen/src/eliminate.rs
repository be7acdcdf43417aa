//! Jacobian accumulation by vertex elimination on the linearised graph ("cross-country"
//! elimination, Griewank & Walther, *Evaluating Derivatives*, ch. 9–10).
//!
//! Every edge `a -> v` of the function's graph carries its local partial `dv/da`. A Jacobian
//! entry is the sum, over all paths from an input to an output, of the products of the labels.
//! Eliminating an intermediate vertex `v` folds it away: every pair of a predecessor `p` and a
//! successor `s` gets `e(p,s) += e(p,v) * e(v,s)`. Eliminating in increasing order is forward
//! mode, in decreasing order reverse mode; any other order is also exact, and a good one needs
//! far fewer multiplications when the graph has narrow waists (an RK4 step funnels through
//! the few states of each stage). The order here is greedy Markowitz: always the vertex whose
//! elimination forms the fewest products right now (its degree |preds| |succs|). Greedy orders
//! can fill in badly on long chains, so an elimination that forms more products than forward
//! mode would is abandoned.

use std::collections::{BTreeMap, BTreeSet};

use rustc_hash::FxHashMap;

use crate::graph::{GraphData, Id, Node};
use crate::op::{Op, PartialsCache};

/// The order in which intermediate vertices are eliminated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Order {
    /// Least Markowitz degree |preds| |succs| first (the products its elimination forms now);
    /// among equal degrees the vertex nearest the inputs, or with `ties_to_outputs` the
    /// outputs. Neither tie rule is better on every graph, so callers try both
    /// ([`MARKOWITZ_ORDERS`]).
    Markowitz { ties_to_outputs: bool },
    /// Increasing ids: forward mode, as vertex elimination (used to cross-check).
    #[cfg(test)]
    Forward,
}

/// The greedy orders worth trying. (Costing a vertex by the operations its elimination would
/// create, with products by ±1 free, was tried: it never won on the reference models and lost
/// by 15-20% on their Hessians, since eliminating cheap pass-through vertices early fills in.)
pub(crate) const MARKOWITZ_ORDERS: [Order; 2] = [
    Order::Markowitz {
        ties_to_outputs: false,
    },
    Order::Markowitz {
        ties_to_outputs: true,
    },
];

/// One vertex of the linearised graph: labelled in-edges, and the vertices it feeds.
#[derive(Default)]
struct Vertex {
    preds: BTreeMap<u32, Id>,
    succs: BTreeSet<u32>,
}

struct Linearised {
    vertices: Vec<Vertex>,
}

impl Linearised {
    /// Adds `label` to the edge `p -> s`, creating it if needed.
    fn add_edge(&mut self, g: &mut GraphData, p: u32, s: u32, label: Id) {
        let entry = self.vertices[s as usize].preds.entry(p);
        match entry {
            std::collections::btree_map::Entry::Occupied(mut e) => {
                let sum = g.make(Op::Add, &[*e.get(), label]);
                e.insert(sum);
            }
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(label);
                self.vertices[p as usize].succs.insert(s);
            }
        }
    }

    /// The Markowitz degree of `v`: the products its elimination would form.
    fn degree(&self, v: u32) -> usize {
        let vx = &self.vertices[v as usize];
        vx.preds.len() * vx.succs.len()
    }

    /// Folds `v` into its neighbours and removes it; returns the number of products formed.
    fn eliminate(&mut self, g: &mut GraphData, v: u32) -> usize {
        let vx = std::mem::take(&mut self.vertices[v as usize]);
        let products = vx.preds.len() * vx.succs.len();
        for &s in &vx.succs {
            // every successor has the in-edge (add_edge keeps both sides in step)
            let Some(out) = self.vertices[s as usize].preds.remove(&v) else {
                continue;
            };
            for (&p, &inp) in &vx.preds {
                let term = g.make(Op::Mul, &[inp, out]);
                if g.as_const(term) != Some(0.0) {
                    self.add_edge(g, p, s, term);
                }
            }
        }
        for &p in vx.preds.keys() {
            self.vertices[p as usize].succs.remove(&v);
        }
        products
    }
}

/// The Jacobian `d outputs / d wrt` (rows = outputs) by vertex elimination in `order`, or
/// `None` when the elimination forms more products than forward mode would (one per edge and
/// column): a heuristic order can fill in badly on long chains, and is then abandoned rather
/// than left to grow quadratically.
pub(crate) fn jacobian(
    g: &mut GraphData,
    cache: &mut PartialsCache,
    cone: &[Id],
    outputs: &[Id],
    wrt: &[Id],
    order: Order,
) -> Option<Vec<Vec<Id>>> {
    jacobian_within(g, cache, cone, outputs, wrt, order, wrt.len() + 1)
}

/// [`jacobian`], abandoned past `products_per_edge` products per edge of the linearised graph.
fn jacobian_within(
    g: &mut GraphData,
    cache: &mut PartialsCache,
    cone: &[Id],
    outputs: &[Id],
    wrt: &[Id],
    order: Order,
    products_per_edge: usize,
) -> Option<Vec<Vec<Id>>> {
    let zero = g.constant(0.0);
    let one = g.constant(1.0);

    // The vertices: nodes of the cone that depend on `wrt`, then one sink per output (so an
    // output that also feeds other nodes can be eliminated like any intermediate).
    let mut index: FxHashMap<Id, u32> = FxHashMap::default();
    let mut ids: Vec<Id> = Vec::new();
    for &w in wrt {
        index.entry(w).or_insert_with(|| {
            ids.push(w);
            (ids.len() - 1) as u32
        });
    }
    let inputs = ids.len();
    let mut lin = Linearised {
        vertices: Vec::new(),
    };
    let mut edges: Vec<(u32, u32, Id)> = Vec::new();
    for &v in cone {
        let Node::Apply(op, args) = g.node(v) else {
            continue;
        };
        let args = &args[..op.arity()];
        if !args.iter().any(|a| index.contains_key(a)) {
            continue;
        }
        let p = cache.get(g, v, op, args);
        let vi = ids.len() as u32;
        ids.push(v);
        index.insert(v, vi);
        for (i, a) in args.iter().enumerate() {
            if let (Some(&ai), Some(c)) = (index.get(a), p.coefs[i]) {
                let label = match p.scale {
                    Some(s) => g.make(Op::Div, &[c, s]),
                    None => c,
                };
                edges.push((ai, vi, label));
            }
        }
    }
    let sinks = ids.len() as u32;
    lin.vertices
        .resize_with(ids.len() + outputs.len(), Vertex::default);
    for (p, s, label) in edges {
        if g.as_const(label) != Some(0.0) {
            lin.add_edge(g, p, s, label);
        }
    }
    for (i, o) in outputs.iter().enumerate() {
        if let Some(&oi) = index.get(o) {
            lin.add_edge(g, oi, sinks + i as u32, one);
        }
    }

    let intermediates = (inputs as u32)..sinks;
    let edges: usize = lin.vertices.iter().map(|v| v.preds.len()).sum();
    let budget = edges * products_per_edge;
    let mut products = 0;
    match order {
        #[cfg(test)]
        Order::Forward => {
            for v in intermediates {
                products += lin.eliminate(g, v);
                if products > budget {
                    return None;
                }
            }
        }
        Order::Markowitz { ties_to_outputs } => {
            let mut cost: Vec<usize> = vec![0; ids.len()];
            // Ties go to the vertex nearest the inputs or the outputs, by the order's choice.
            let tie = |v: u32| if ties_to_outputs { u32::MAX - v } else { v };
            let mut queue: BTreeSet<(usize, u32)> = BTreeSet::new();
            for v in intermediates.clone() {
                cost[v as usize] = lin.degree(v);
                queue.insert((cost[v as usize], tie(v)));
            }
            while let Some((_, key)) = queue.pop_first() {
                let v = tie(key);
                let neighbours: BTreeSet<u32> = {
                    let vx = &lin.vertices[v as usize];
                    vx.preds.keys().chain(&vx.succs).copied().collect()
                };
                products += lin.eliminate(g, v);
                if products > budget {
                    return None;
                }
                for n in neighbours {
                    if intermediates.contains(&n) && queue.remove(&(cost[n as usize], tie(n))) {
                        cost[n as usize] = lin.degree(n);
                        queue.insert((cost[n as usize], tie(n)));
                    }
                }
            }
        }
    }

    let mut columns: FxHashMap<u32, Vec<usize>> = FxHashMap::default();
    for (j, w) in wrt.iter().enumerate() {
        columns.entry(index[w]).or_default().push(j);
    }
    let mut jac = vec![vec![zero; wrt.len()]; outputs.len()];
    for (i, row) in jac.iter_mut().enumerate() {
        for (&p, &label) in &lin.vertices[sinks as usize + i].preds {
            for &j in &columns[&p] {
                row[j] = label;
            }
        }
    }
    Some(jac)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Graph, JacobianMethod, integrate, models};

    /// Eliminating in increasing order is forward mode: the same values, and on the reference
    /// models Markowitz order needs no more operations than either pure mode.
    #[test]
    fn orders_agree_and_markowitz_is_no_worse_than_forward() {
        for name in ["cartpole", "arm2", "rocket"] {
            let g = Graph::new();
            let m = models::by_name(&g, name).unwrap();
            let xu = m.xu();
            let out = g.ids("test", &m.step).unwrap();
            let wrt = g.ids("test", &xu).unwrap();
            let mut results = Vec::new();
            for order in std::iter::once(Order::Forward).chain(MARKOWITZ_ORDERS) {
                let mut data = g.data_mut();
                let cone = data.cone(&out);
                let jac = jacobian(
                    &mut data,
                    &mut PartialsCache::default(),
                    &cone,
                    &out,
                    &wrt,
                    order,
                )
                .expect("within budget");
                let ops = data.ops(&jac.concat());
                drop(data);
                let exprs: Vec<_> = jac.concat().into_iter().map(|id| g.wrap(id)).collect();
                results.push((ops, exprs));
            }
            let point: Vec<_> = xu
                .iter()
                .enumerate()
                .map(|(k, &s)| (s, 0.3 + 0.1 * k as f64))
                .collect();
            let forward = g
                .jacobian_by(&m.step, &xu, JacobianMethod::Forward)
                .unwrap();
            let reference = g.eval(forward.entries(), &point).unwrap();
            for (ops, exprs) in &results {
                let v = g.eval(exprs, &point).unwrap();
                for (a, b) in v.iter().zip(&reference) {
                    assert!(
                        (a - b).abs() <= 1e-13 * b.abs().max(1.0),
                        "{name}: {a} vs {b}"
                    );
                }
                assert!(*ops > 0);
            }
            let forward_ops = results[0].0;
            let markowitz_ops = results[1..].iter().map(|r| r.0).min().unwrap();
            assert!(
                markowitz_ops <= forward_ops,
                "{name}: Markowitz {markowitz_ops} ops, forward {forward_ops}"
            );
        }
    }

    /// An elimination past its product budget is abandoned, and the public method then still
    /// returns the exact Jacobian (on ten composed RK4 steps of the arm, where the default
    /// budget is never reached).
    #[test]
    fn an_order_past_its_budget_is_abandoned() {
        let g = Graph::new();
        let (x, u) = (g.symbols("x", 4), g.symbols("u", 2));
        let mut state = x.clone();
        for _ in 0..10 {
            state = integrate::rk4(models::arm2_ode, &state, &u, 0.01).unwrap();
        }
        let xu: Vec<_> = x.iter().chain(&u).copied().collect();
        let (out, wrt) = (g.ids("t", &state).unwrap(), g.ids("t", &xu).unwrap());
        let within = |per_edge: usize| {
            let mut data = g.data_mut();
            let cone = data.cone(&out);
            let mut cache = PartialsCache::default();
            jacobian_within(
                &mut data,
                &mut cache,
                &cone,
                &out,
                &wrt,
                MARKOWITZ_ORDERS[1],
                per_edge,
            )
            .is_some()
        };
        assert!(!within(1));
        assert!(within(wrt.len() + 1));
        let point: Vec<_> = xu.iter().map(|&s| (s, 0.2)).collect();
        let forward = g.jacobian_by(&state, &xu, JacobianMethod::Forward).unwrap();
        let elim = g
            .jacobian_by(&state, &xu, JacobianMethod::Elimination)
            .unwrap();
        let f = g.eval(forward.entries(), &point).unwrap();
        let e = g.eval(elim.entries(), &point).unwrap();
        for (a, b) in e.iter().zip(&f) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
        }
    }
}
