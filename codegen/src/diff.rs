//! Differentiation on the DAG. Forward mode pushes tangents from the inputs up, reverse mode
//! pulls adjoints from the outputs down; both create their results as nodes of the same arena,
//! so derivative code shares every subexpression with the function and between sweeps
//! (hash-consing does the common-subexpression elimination).
//!
//! Each node's local derivative comes from [`Op::partials`](crate::Op), computed once per node
//! and reused by all sweeps. Structural zeros are `None` and never become nodes, which keeps
//! the work proportional to the part of the graph that actually depends on the seeds: the
//! cheap-gradient principle holds for reverse mode (one sweep, a bounded number of operations
//! per edge of the function).

use rustc_hash::FxHashMap;

use crate::cost::emitted_ops;
use crate::eliminate;
use crate::error::{Error, Result};
use crate::expr::{Expr, Graph};
use crate::graph::{GraphData, Id, Node};
use crate::matrix::{ExprMatrix, SymmetricMatrix};
use crate::op::{Op, PartialsCache};

/// `acc + term`, where `None` is a structural zero.
fn accumulate(g: &mut GraphData, acc: Option<Id>, term: Id) -> Option<Id> {
    Some(match acc {
        None => term,
        Some(a) => g.make(Op::Add, &[a, term]),
    })
}

/// `None` for a constant zero, so zeros produced by simplification stay structural.
fn nonzero(g: &GraphData, id: Id) -> Option<Id> {
    (g.as_const(id) != Some(0.0)).then_some(id)
}

/// One forward sweep over `cone` (increasing ids): the tangent of every node, given the
/// tangents of some symbols.
fn forward_sweep(
    g: &mut GraphData,
    cache: &mut PartialsCache,
    cone: &[Id],
    seeds: &[(Id, Id)],
) -> FxHashMap<Id, Id> {
    let mut tangent: FxHashMap<Id, Id> = FxHashMap::default();
    for &(s, t) in seeds {
        if let Some(t) = nonzero(g, t) {
            tangent.insert(s, t);
        }
    }
    for &v in cone {
        let Node::Apply(op, args) = g.node(v) else {
            continue;
        };
        let args = &args[..op.arity()];
        if !args.iter().any(|a| tangent.contains_key(a)) {
            continue;
        }
        let p = cache.get(g, v, op, args);
        let mut acc = None;
        for (i, a) in args.iter().enumerate() {
            if let (Some(&t), Some(c)) = (tangent.get(a), p.coefs[i]) {
                let term = g.make(Op::Mul, &[c, t]);
                acc = accumulate(g, acc, term);
            }
        }
        if let (Some(a), Some(s)) = (acc, p.scale) {
            acc = Some(g.make(Op::Div, &[a, s]));
        }
        if let Some(t) = acc.and_then(|a| nonzero(g, a)) {
            tangent.insert(v, t);
        }
    }
    tangent
}

/// One reverse sweep over `cone` (visited in decreasing ids): the adjoint of every node,
/// given the adjoints of some nodes.
fn reverse_sweep(
    g: &mut GraphData,
    cache: &mut PartialsCache,
    cone: &[Id],
    seeds: &[(Id, Id)],
) -> FxHashMap<Id, Id> {
    let mut adjoint: FxHashMap<Id, Id> = FxHashMap::default();
    for &(v, a) in seeds {
        if let Some(a) = nonzero(g, a) {
            let sum = accumulate(g, adjoint.get(&v).copied(), a);
            adjoint.extend(sum.map(|s| (v, s)));
        }
    }
    for &v in cone.iter().rev() {
        let Some(&bar) = adjoint.get(&v) else {
            continue;
        };
        let Node::Apply(op, args) = g.node(v) else {
            continue;
        };
        let args = &args[..op.arity()];
        let p = cache.get(g, v, op, args);
        let t = match p.scale {
            Some(s) => g.make(Op::Div, &[bar, s]),
            None => bar,
        };
        for (i, &a) in args.iter().enumerate() {
            if let Some(c) = p.coefs[i] {
                let term = g.make(Op::Mul, &[c, t]);
                if let Some(term) = nonzero(g, term) {
                    let sum = accumulate(g, adjoint.get(&a).copied(), term);
                    adjoint.extend(sum.map(|s| (a, s)));
                }
            }
        }
    }
    adjoint
}

/// How [`Graph::jacobian_by`] accumulates a Jacobian. All methods give the same values up to
/// rounding; they differ in how many operations the result needs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum JacobianMethod {
    /// Every method below; the one needing the fewest operations once emitted is kept.
    #[default]
    Cheapest,
    /// One tangent sweep per column (per symbol of `wrt`).
    Forward,
    /// One adjoint sweep per row (per output).
    Reverse,
    /// Vertex elimination on the linearised graph in Markowitz order, with both tie rules; the
    /// cheaper is kept. Usually the fewest operations when the graph has narrow waists, such
    /// as the stages of a Runge-Kutta step. An order that forms more products than forward
    /// mode would is abandoned; if both are, the result is forward mode's.
    Elimination,
}

/// A way of accumulating a derivative, tried by [`cheapest_of`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Candidate {
    Forward,
    Reverse,
    Elimination(eliminate::Order),
}

/// The cheapest of `candidates` once emitted ([`emitted_ops`]), built by `build`, which may
/// give up on one (`None`: an elimination past its budget).
///
/// Every candidate is built, counted and then rolled out of the arena again (nodes, memo
/// entries and cached partials), so the arena never holds more than one candidate beyond what
/// it held before: only the winner stays. The winner is rebuilt, unless it was the last one
/// tried, which is kept as built (so put the usual winner last). Rebuilding from the same
/// arena state gives the same nodes, so the result is what keeping every candidate gave, at
/// a fraction of the memory. Ties go to the earlier candidate.
fn cheapest_of<T>(
    g: &mut GraphData,
    cache: &mut PartialsCache,
    candidates: &[Candidate],
    mut build: impl FnMut(&mut GraphData, &mut PartialsCache, Candidate) -> Option<T>,
    entries: impl Fn(&T) -> Vec<Id>,
) -> Option<T> {
    let mut best: Option<(usize, Candidate)> = None;
    // the smallest operation count as built (before the emission rewrites) so far
    let mut best_built = usize::MAX;
    for (k, &candidate) in candidates.iter().enumerate() {
        let (before, mark) = (g.checkpoint(), cache.mark());
        if let Some(built) = build(g, cache, candidate) {
            let roots = entries(&built);
            let as_built = g.ops(&roots);
            best_built = best_built.min(as_built);
            // The emission rewrites remove a few percent of the operations, never a third:
            // a candidate that many operations dearer as built cannot win, and counting it
            // as emitted (the rewrites are most of the cost of choosing) is skipped.
            let ops = if as_built.saturating_mul(2) > best_built.saturating_mul(3) {
                usize::MAX
            } else {
                let counted = g.checkpoint();
                let ops = emitted_ops(g, &roots);
                g.rollback(counted);
                ops
            };
            let better = ops != usize::MAX && best.is_none_or(|(b, _)| ops < b);
            if better {
                best = Some((ops, candidate));
                if k + 1 == candidates.len() {
                    return Some(built);
                }
            }
        }
        g.rollback(before);
        cache.rollback(mark);
    }
    let (_, winner) = best?;
    build(g, cache, winner)
}

/// The Jacobian `d outputs / d wrt` (rows = outputs) by `method`.
fn jacobian_ids(
    g: &mut GraphData,
    outputs: &[Id],
    wrt: &[Id],
    method: JacobianMethod,
) -> Vec<Vec<Id>> {
    use JacobianMethod::{Cheapest, Elimination, Forward, Reverse};
    let zero = g.constant(0.0);
    let one = g.constant(1.0);
    if outputs.is_empty() || wrt.is_empty() {
        return vec![vec![zero; wrt.len()]; outputs.len()];
    }
    let cone = g.cone(outputs);
    let mut cache = PartialsCache::default();
    let build = |g: &mut GraphData, cache: &mut PartialsCache, c: Candidate| match c {
        Candidate::Forward => {
            let mut jac = vec![vec![zero; wrt.len()]; outputs.len()];
            for (j, &w) in wrt.iter().enumerate() {
                let t = forward_sweep(g, cache, &cone, &[(w, one)]);
                for (i, o) in outputs.iter().enumerate() {
                    jac[i][j] = t.get(o).copied().unwrap_or(zero);
                }
            }
            Some(jac)
        }
        Candidate::Reverse => {
            let mut jac = vec![vec![zero; wrt.len()]; outputs.len()];
            for (i, &o) in outputs.iter().enumerate() {
                let a = reverse_sweep(g, cache, &cone, &[(o, one)]);
                for (j, w) in wrt.iter().enumerate() {
                    jac[i][j] = a.get(w).copied().unwrap_or(zero);
                }
            }
            Some(jac)
        }
        Candidate::Elimination(order) => eliminate::jacobian(g, cache, &cone, outputs, wrt, order),
    };
    let mut candidates = Vec::new();
    if matches!(method, Cheapest | Forward) {
        candidates.push(Candidate::Forward);
    }
    // A reverse sweep costs about what a forward sweep does, so with several times more
    // outputs than inputs reverse mode cannot win and is not tried.
    if method == Reverse || (method == Cheapest && outputs.len() <= 4 * wrt.len()) {
        candidates.push(Candidate::Reverse);
    }
    if matches!(method, Cheapest | Elimination) {
        candidates.extend(eliminate::MARKOWITZ_ORDERS.map(Candidate::Elimination));
    }
    let mut build = build;
    cheapest_of(g, &mut cache, &candidates, &mut build, |jac| jac.concat())
        // every order abandoned as worse than forward mode: forward mode it is
        .or_else(|| build(g, &mut cache, Candidate::Forward))
        .unwrap_or_default()
}

/// The lower triangle of the Jacobian of a gradient `grad` (a symmetric Hessian), by
/// forward-over-reverse (column j from a tangent sweep), by reverse-over-reverse (row i from
/// an adjoint sweep) and by vertex elimination; the cheapest is kept. Only entries `i >= j`
/// are requested, so the upper triangle is never built into the result.
fn hessian_of_gradient(g: &mut GraphData, grad: &[Id], wrt: &[Id]) -> Vec<Id> {
    let n = wrt.len();
    let zero = g.constant(0.0);
    let one = g.constant(1.0);
    let cone = g.cone(grad);
    let mut cache = PartialsCache::default();
    let packed = |i: usize, j: usize| i * (i + 1) / 2 + j;
    let build = |g: &mut GraphData, cache: &mut PartialsCache, c: Candidate| match c {
        Candidate::Forward => {
            let mut lower = vec![zero; n * (n + 1) / 2];
            for j in 0..n {
                let sub_cone = g.cone(&grad[j..]);
                let t = forward_sweep(g, cache, &sub_cone, &[(wrt[j], one)]);
                for i in j..n {
                    lower[packed(i, j)] = t.get(&grad[i]).copied().unwrap_or(zero);
                }
            }
            Some(lower)
        }
        Candidate::Reverse => {
            let mut lower = vec![zero; n * (n + 1) / 2];
            for i in 0..n {
                let a = reverse_sweep(g, cache, &cone, &[(grad[i], one)]);
                for j in 0..=i {
                    lower[packed(i, j)] = a.get(&wrt[j]).copied().unwrap_or(zero);
                }
            }
            Some(lower)
        }
        Candidate::Elimination(order) => {
            let full = eliminate::jacobian(g, cache, &cone, grad, wrt, order)?;
            Some((0..n).flat_map(|i| full[i][..=i].to_vec()).collect())
        }
    };
    let mut candidates = vec![Candidate::Forward, Candidate::Reverse];
    candidates.extend(eliminate::MARKOWITZ_ORDERS.map(Candidate::Elimination));
    // forward mode never gives up, so there is always a winner
    cheapest_of(g, &mut cache, &candidates, build, |lower| lower.clone())
        .unwrap_or_else(|| vec![zero; n * (n + 1) / 2])
}

impl Graph {
    /// Forward mode: the directional derivatives of `outputs` when each symbol `seeds[k].0`
    /// moves with tangent `seeds[k].1` (a Jacobian-vector product).
    pub fn forward<'g>(
        &'g self,
        outputs: &[Expr<'g>],
        seeds: &[(Expr<'g>, Expr<'g>)],
    ) -> Result<Vec<Expr<'g>>> {
        let out = self.ids("Graph::forward outputs", outputs)?;
        let symbols: Vec<Expr<'g>> = seeds.iter().map(|s| s.0).collect();
        let sym = self.symbol_ids("Graph::forward seeds", &symbols)?;
        let tangents: Vec<Expr<'g>> = seeds.iter().map(|s| s.1).collect();
        let tan = self.ids("Graph::forward seed tangents", &tangents)?;
        let seeds: Vec<(Id, Id)> = sym.into_iter().zip(tan).collect();
        let mut g = self.data_mut();
        let cone = g.cone(&out);
        let t = forward_sweep(&mut g, &mut PartialsCache::default(), &cone, &seeds);
        let zero = g.constant(0.0);
        drop(g);
        Ok(out
            .iter()
            .map(|o| self.wrap(t.get(o).copied().unwrap_or(zero)))
            .collect())
    }

    /// Reverse mode: `sum_k adjoints[k] * d outputs[k] / d wrt` (a vector-Jacobian product),
    /// one entry per symbol of `wrt`.
    pub fn reverse<'g>(
        &'g self,
        outputs: &[Expr<'g>],
        adjoints: &[Expr<'g>],
        wrt: &[Expr<'g>],
    ) -> Result<Vec<Expr<'g>>> {
        let out = self.ids("Graph::reverse outputs", outputs)?;
        let adj = self.ids("Graph::reverse adjoints", adjoints)?;
        check_len("Graph::reverse adjoints", out.len(), adj.len())?;
        let w = self.symbol_ids("Graph::reverse wrt", wrt)?;
        let seeds: Vec<(Id, Id)> = out.into_iter().zip(adj).collect();
        Ok(self.wrap_all(self.reverse_ids(&seeds, &w)))
    }

    fn reverse_ids(&self, seeds: &[(Id, Id)], wrt: &[Id]) -> Vec<Id> {
        let mut g = self.data_mut();
        let roots: Vec<Id> = seeds.iter().map(|s| s.0).collect();
        let cone = g.cone(&roots);
        let a = reverse_sweep(&mut g, &mut PartialsCache::default(), &cone, seeds);
        let zero = g.constant(0.0);
        wrt.iter()
            .map(|w| a.get(w).copied().unwrap_or(zero))
            .collect()
    }

    fn wrap_all(&self, ids: Vec<Id>) -> Vec<Expr<'_>> {
        ids.into_iter().map(|id| self.wrap(id)).collect()
    }

    /// The Jacobian `d outputs / d wrt`: one row per output, one column per symbol of `wrt`.
    /// Built by forward mode, reverse mode and vertex elimination; the variant needing the
    /// fewest operations is kept ([`JacobianMethod::Cheapest`]).
    pub fn jacobian<'g>(
        &'g self,
        outputs: &[Expr<'g>],
        wrt: &[Expr<'g>],
    ) -> Result<ExprMatrix<'g>> {
        self.jacobian_by(outputs, wrt, JacobianMethod::Cheapest)
    }

    /// The Jacobian `d outputs / d wrt` accumulated by `method`: to compare the methods, or to
    /// pin one (forward mode, for instance, leaves the least work after the last primal
    /// operation, which can matter more than the operation count on a latency-bound target).
    pub fn jacobian_by<'g>(
        &'g self,
        outputs: &[Expr<'g>],
        wrt: &[Expr<'g>],
        method: JacobianMethod,
    ) -> Result<ExprMatrix<'g>> {
        let out = self.ids("Graph::jacobian outputs", outputs)?;
        let w = self.symbol_ids("Graph::jacobian wrt", wrt)?;
        let rows = jacobian_ids(&mut self.data_mut(), &out, &w, method);
        let data = rows.into_iter().flatten().map(|id| self.wrap(id)).collect();
        Ok(ExprMatrix::new(outputs.len(), wrt.len(), data))
    }

    /// The gradient of a scalar `f` with respect to the symbols `wrt`, by one reverse sweep.
    pub fn gradient<'g>(&'g self, f: Expr<'g>, wrt: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        let one = self.constant(1.0);
        self.reverse(&[f], &[one], wrt)
    }

    /// The Hessian of a scalar `f` with respect to the symbols `wrt` (lower triangle):
    /// a reverse sweep for the gradient, then the cheaper of forward-over-reverse and
    /// reverse-over-reverse for its Jacobian.
    pub fn hessian<'g>(&'g self, f: Expr<'g>, wrt: &[Expr<'g>]) -> Result<SymmetricMatrix<'g>> {
        let one = self.constant(1.0);
        self.lambda_hessian(&[f], &[one], wrt)
    }

    /// The lambda-contracted Hessian `d^2 (lambda' outputs) / d wrt^2` (lower triangle): the
    /// second-order term of DDP as one symmetric matrix instead of one Hessian per output.
    /// `lambda` is usually a vector of symbols (the costate), but any expressions work.
    pub fn lambda_hessian<'g>(
        &'g self,
        outputs: &[Expr<'g>],
        lambda: &[Expr<'g>],
        wrt: &[Expr<'g>],
    ) -> Result<SymmetricMatrix<'g>> {
        let out = self.ids("Graph::lambda_hessian outputs", outputs)?;
        let lam = self.ids("Graph::lambda_hessian lambda", lambda)?;
        check_len("Graph::lambda_hessian lambda", out.len(), lam.len())?;
        let w = self.symbol_ids("Graph::lambda_hessian wrt", wrt)?;
        let seeds: Vec<(Id, Id)> = out.into_iter().zip(lam).collect();
        let grad = self.reverse_ids(&seeds, &w);
        let lower = hessian_of_gradient(&mut self.data_mut(), &grad, &w);
        Ok(SymmetricMatrix::from_lower(wrt.len(), self.wrap_all(lower)))
    }
}

fn check_len(context: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            context,
            expected,
            found,
        })
    }
}
