//! The arena: nodes stored once each in a vector, addressed by index, deduplicated by a memo
//! table (hash-consing), so structurally equal subexpressions are one node by construction.
//!
//! **Invariant:** every child id of a node is smaller than the node's own id. Iterating ids in
//! increasing order is therefore a topological order (children before parents), which the
//! interpreter, both differentiation modes and the emitter rely on.

use rustc_hash::FxHashMap;

use crate::op::Op;
use crate::{guard, simplify};

/// The index of a node in its graph's arena.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Id(pub(crate) u32);

impl Id {
    /// The position of the node in the arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One node of the graph. Constants are stored by their bit pattern, so `0.0` and `-0.0` are
/// distinct nodes, and hashing is exact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, as `f64::to_bits`.
    Const(u64),
    /// A named input; the number indexes the graph's symbol table.
    Symbol(u32),
    /// An operation; only the first `op.arity()` children are meaningful, the rest are
    /// `Id(0)` so that equal applications hash equally.
    Apply(Op, [Id; 4]),
}

impl Node {
    /// The operands of the node (empty for constants and symbols).
    pub fn children(&self) -> &[Id] {
        match self {
            Node::Apply(op, args) => &args[..op.arity()],
            _ => &[],
        }
    }
}

/// A point in the arena's history to return to with [`GraphData::rollback`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Checkpoint {
    nodes: usize,
    symbols: usize,
}

/// The arena and its memo table; [`crate::Graph`] wraps it for the operator-overloading API.
#[derive(Debug, Default)]
pub(crate) struct GraphData {
    nodes: Vec<Node>,
    memo: FxHashMap<Node, Id>,
    symbol_names: Vec<String>,
    symbol_index: FxHashMap<String, u32>,
    /// When false, `make` only hash-conses: the graph keeps exactly what was built (used to
    /// test that simplification never changes values).
    pub(crate) simplify: bool,
}

impl GraphData {
    pub(crate) fn new(simplify: bool) -> Self {
        GraphData {
            simplify,
            ..Default::default()
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    pub(crate) fn node(&self, id: Id) -> Node {
        self.nodes[id.index()]
    }

    pub(crate) fn as_const(&self, id: Id) -> Option<f64> {
        match self.nodes[id.index()] {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// The operation and operands of `id`, if it is an application.
    pub(crate) fn as_apply(&self, id: Id) -> Option<(Op, [Id; 4])> {
        match self.nodes[id.index()] {
            Node::Apply(op, args) => Some((op, args)),
            _ => None,
        }
    }

    pub(crate) fn symbol_name(&self, id: Id) -> Option<&str> {
        match self.nodes[id.index()] {
            Node::Symbol(k) => Some(&self.symbol_names[k as usize]),
            _ => None,
        }
    }

    pub(crate) fn symbol_by_name(&self, name: &str) -> Option<Id> {
        let k = *self.symbol_index.get(name)?;
        self.memo.get(&Node::Symbol(k)).copied()
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.memo.get(&node) {
            return id;
        }
        let id = Id(u32::try_from(self.nodes.len()).expect("more than 2^32 nodes in one graph"));
        self.nodes.push(node);
        self.memo.insert(node, id);
        id
    }

    pub(crate) fn constant(&mut self, value: f64) -> Id {
        self.intern(Node::Const(value.to_bits()))
    }

    /// The symbol called `name`; the same name always gives the same node.
    pub(crate) fn symbol(&mut self, name: &str) -> Id {
        let k = match self.symbol_index.get(name) {
            Some(&k) => k,
            None => {
                let k = self.symbol_names.len() as u32;
                self.symbol_names.push(name.to_owned());
                self.symbol_index.insert(name.to_owned(), k);
                k
            }
        };
        self.intern(Node::Symbol(k))
    }

    /// The arena as it is now, to return to with [`GraphData::rollback`].
    pub(crate) fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            nodes: self.nodes.len(),
            symbols: self.symbol_names.len(),
        }
    }

    /// Forgets every node (and symbol) made since `checkpoint`, so an arena used to build and
    /// count a candidate that is then discarded does not keep it. Ids made since are invalid
    /// afterwards; anything holding them (a [`crate::op::PartialsCache`]) is rolled back too.
    pub(crate) fn rollback(&mut self, checkpoint: Checkpoint) {
        let removed = self.nodes.len() - checkpoint.nodes;
        for node in self.nodes.drain(checkpoint.nodes..) {
            self.memo.remove(&node);
        }
        // After a large rollback, rehash the memo into a table sized for what is left: the
        // table does not keep the capacity (and tombstones) of the largest candidate (peak
        // memory of the 5-link chain's derivatives 123 -> 107 MB).
        if removed > self.nodes.len() / 4 {
            self.memo.shrink_to(self.nodes.len());
        }
        for name in self.symbol_names.drain(checkpoint.symbols..) {
            self.symbol_index.remove(&name);
        }
    }

    /// Builds `op(args)`: canonical operand order for commutative operations, then the rules
    /// that keep guarded terms guarded (always: they decide what derivatives of a select
    /// are), the simplifier's rewrite rules (when enabled), then hash-consing.
    pub(crate) fn make(&mut self, op: Op, args: &[Id]) -> Id {
        debug_assert_eq!(args.len(), op.arity());
        let mut a = [Id(0); 4];
        a[..args.len()].copy_from_slice(args);
        if op.is_commutative() && a[1] < a[0] {
            a.swap(0, 1);
        }
        if let Some(id) = guard::rewrite(self, op, &a[..args.len()]) {
            return id;
        }
        if self.simplify
            && let Some(id) = simplify::rewrite(self, op, &a[..args.len()])
        {
            return id;
        }
        self.intern(Node::Apply(op, a))
    }

    /// Number of operations needed to compute `roots` together (constants and symbols are
    /// free, shared nodes count once).
    pub(crate) fn ops(&self, roots: &[Id]) -> usize {
        self.cone(roots)
            .iter()
            .filter(|&&id| matches!(self.node(id), Node::Apply(..)))
            .count()
    }

    /// All nodes that `roots` depend on (themselves included), in increasing id order.
    pub(crate) fn cone(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            stack.extend_from_slice(self.nodes[id.index()].children());
        }
        seen.iter()
            .enumerate()
            .filter(|&(_, &s)| s)
            .map(|(i, _)| Id(i as u32))
            .collect()
    }
}
