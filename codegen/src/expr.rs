//! The user-facing builder: a [`Graph`] and copyable [`Expr`] handles into it, with operator
//! overloading and `f64`-style methods, so model code reads like the mathematics.

use std::cell::{Cell, Ref, RefCell, RefMut};
use std::fmt;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::graph::{GraphData, Id, Node};
use crate::op::{Cmp, Op};

/// An expression graph: the arena every [`Expr`] of one model lives in.
///
/// Nodes are hash-consed, so building the same subexpression twice yields the same node, and
/// simplified as they are built (see the `simplify` rules in the crate docs). Derivatives are
/// new nodes in the same graph.
///
/// Every expression of one function must come from one graph. An operator that combines
/// expressions of two graphs cannot return an error, so it marks both graphs as *mixed* and
/// yields a NaN constant; from then on every fallible call of a mixed graph (differentiation, evaluation,
/// emission) then returns [`Error::MixedGraphs`](crate::Error::MixedGraphs) instead of a wrong
/// answer or a panic:
///
/// ```
/// use costate_codegen::{Error, Graph};
///
/// let (g, h) = (Graph::new(), Graph::new());
/// let (x, y) = (g.symbol("x"), h.symbol("y"));
/// let f = x * y; // two graphs: no panic here ...
/// assert!(matches!(g.gradient(f, &[x]), Err(Error::MixedGraphs { .. }))); // ... but an error
/// assert!(matches!(h.eval(&[y], &[(y, 1.0)]), Err(Error::MixedGraphs { .. })));
/// // a mixed graph stays mixed; built in one graph, as intended:
/// let g = Graph::new();
/// let (x, y) = (g.symbol("x"), g.symbol("y"));
/// assert_eq!(g.eval(&g.gradient(x * y, &[x]).unwrap(), &[(x, 2.0), (y, 3.0)]).unwrap(), [3.0]);
/// ```
pub struct Graph {
    data: RefCell<GraphData>,
    /// An operator combined an expression of this graph with one of another.
    mixed: Cell<bool>,
}

impl Default for Graph {
    fn default() -> Self {
        Self::new()
    }
}

impl fmt::Debug for Graph {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Graph({} nodes)", self.len())
    }
}

impl Graph {
    /// An empty graph that simplifies as it builds.
    pub fn new() -> Self {
        Graph {
            data: RefCell::new(GraphData::new(true)),
            mixed: Cell::new(false),
        }
    }

    /// An empty graph that only hash-conses: what is built is kept exactly as written. Used to
    /// check the simplifier against the expressions it rewrites.
    pub fn without_simplification() -> Self {
        Graph {
            data: RefCell::new(GraphData::new(false)),
            mixed: Cell::new(false),
        }
    }

    pub(crate) fn data(&self) -> Ref<'_, GraphData> {
        self.data.borrow()
    }

    pub(crate) fn data_mut(&self) -> RefMut<'_, GraphData> {
        self.data.borrow_mut()
    }

    pub(crate) fn wrap(&self, id: Id) -> Expr<'_> {
        Expr { graph: self, id }
    }

    /// Number of nodes in the arena (every node ever built, live or not).
    pub fn len(&self) -> usize {
        self.data().len()
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The symbol (a named input) called `name`; the same name always yields the same node.
    pub fn symbol(&self, name: &str) -> Expr<'_> {
        let id = self.data_mut().symbol(name);
        self.wrap(id)
    }

    /// `n` symbols named `name[0]`, `name[1]`, ...
    pub fn symbols(&self, name: &str, n: usize) -> Vec<Expr<'_>> {
        (0..n)
            .map(|i| self.symbol(&format!("{name}[{i}]")))
            .collect()
    }

    /// The symbol called `name`, if one was made.
    pub fn find_symbol(&self, name: &str) -> Option<Expr<'_>> {
        let id = self.data().symbol_by_name(name)?;
        Some(self.wrap(id))
    }

    /// A constant.
    pub fn constant(&self, value: f64) -> Expr<'_> {
        let id = self.data_mut().constant(value);
        self.wrap(id)
    }

    /// `if cond { then } else { otherwise }`, with the derivative of the branch taken.
    pub fn select<'g>(&'g self, cond: Cond<'g>, then: Expr<'g>, otherwise: Expr<'g>) -> Expr<'g> {
        let args = [cond.lhs, cond.rhs, then, otherwise].map(|e| self.own(e));
        let id = self.data_mut().make(Op::Select(cond.cmp), &args);
        self.wrap(id)
    }

    /// The id of `e` if it belongs to this graph. Otherwise (its id would name an unrelated
    /// node here) both graphs are marked mixed and a NaN constant stands in for it: the next
    /// fallible call of either graph reports [`crate::Error::MixedGraphs`].
    fn own(&self, e: Expr<'_>) -> Id {
        if std::ptr::eq(self, e.graph) {
            return e.id;
        }
        self.mixed.set(true);
        e.graph.mixed.set(true);
        self.data_mut().constant(f64::NAN)
    }

    /// Whether an operator combined this graph's expressions with another graph's.
    pub(crate) fn is_mixed(&self) -> bool {
        self.mixed.get()
    }
}

/// A handle to one node of a [`Graph`]: cheap to copy, combined with `+ - * /` and `f64`-style
/// methods. Mixing handles of two graphs in one operation is reported by the graphs' next
/// fallible call ([`Graph`]).
#[derive(Clone, Copy)]
pub struct Expr<'g> {
    pub(crate) graph: &'g Graph,
    pub(crate) id: Id,
}

impl fmt::Debug for Expr<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let g = self.graph.data();
        match g.node(self.id) {
            Node::Const(bits) => write!(f, "{}", f64::from_bits(bits)),
            Node::Symbol(_) => write!(f, "{}", g.symbol_name(self.id).unwrap_or("?")),
            Node::Apply(op, _) => write!(f, "t{}: {:?}", self.id.0, op),
        }
    }
}

impl PartialEq for Expr<'_> {
    /// Structural equality: the same node of the same graph.
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self.graph, other.graph) && self.id == other.id
    }
}

impl Eq for Expr<'_> {}

/// A comparison of two expressions, consumed by [`Graph::select`].
#[derive(Clone, Copy, Debug)]
pub struct Cond<'g> {
    cmp: Cmp,
    lhs: Expr<'g>,
    rhs: Expr<'g>,
}

impl<'g> Cond<'g> {
    /// `if self { then } else { otherwise }`.
    pub fn select(self, then: impl IntoExpr<'g>, otherwise: impl IntoExpr<'g>) -> Expr<'g> {
        let g = self.lhs.graph;
        g.select(self, then.into_expr(g), otherwise.into_expr(g))
    }
}

/// Things that become an [`Expr`] of a given graph: expressions themselves and `f64` constants.
pub trait IntoExpr<'g> {
    /// The expression in `graph`.
    fn into_expr(self, graph: &'g Graph) -> Expr<'g>;
}

impl<'g> IntoExpr<'g> for Expr<'g> {
    fn into_expr(self, _: &'g Graph) -> Expr<'g> {
        self
    }
}

impl<'g> IntoExpr<'g> for f64 {
    fn into_expr(self, graph: &'g Graph) -> Expr<'g> {
        graph.constant(self)
    }
}

impl<'g> Expr<'g> {
    /// The graph this expression lives in.
    pub fn graph(&self) -> &'g Graph {
        self.graph
    }

    /// The node id.
    pub fn id(&self) -> Id {
        self.id
    }

    /// The value if this is a constant.
    pub fn as_const(&self) -> Option<f64> {
        self.graph.data().as_const(self.id)
    }

    /// Whether this is the constant zero: a structural zero.
    pub fn is_zero(&self) -> bool {
        self.as_const() == Some(0.0)
    }

    /// The name if this is a symbol.
    pub fn symbol_name(&self) -> Option<String> {
        self.graph.data().symbol_name(self.id).map(str::to_owned)
    }

    fn apply(self, op: Op, others: &[Expr<'g>]) -> Expr<'g> {
        let mut args = [self.id; 4];
        for (slot, e) in args[1..].iter_mut().zip(others) {
            *slot = self.graph.own(*e);
        }
        let id = self.graph.data_mut().make(op, &args[..op.arity()]);
        self.graph.wrap(id)
    }

    fn apply2(self, op: Op, other: impl IntoExpr<'g>) -> Expr<'g> {
        let other = other.into_expr(self.graph);
        self.apply(op, &[other])
    }

    /// `self * b + c` rounded once, as `f64::mul_add`.
    pub fn mul_add(self, b: impl IntoExpr<'g>, c: impl IntoExpr<'g>) -> Self {
        let (b, c) = (b.into_expr(self.graph), c.into_expr(self.graph));
        self.apply(Op::MulAdd, &[b, c])
    }

    /// `self^n` for an integer `n`, as `f64::powi`.
    pub fn powi(self, n: i32) -> Self {
        self.apply(Op::Powi(n), &[])
    }
    /// `self^b`, as `f64::powf`.
    pub fn powf(self, b: impl IntoExpr<'g>) -> Self {
        self.apply2(Op::Powf, b)
    }
    /// Square root.
    pub fn sqrt(self) -> Self {
        self.apply(Op::Sqrt, &[])
    }
    /// `e^self`.
    pub fn exp(self) -> Self {
        self.apply(Op::Exp, &[])
    }
    /// Natural logarithm.
    pub fn ln(self) -> Self {
        self.apply(Op::Ln, &[])
    }
    /// Sine.
    pub fn sin(self) -> Self {
        self.apply(Op::Sin, &[])
    }
    /// Cosine.
    pub fn cos(self) -> Self {
        self.apply(Op::Cos, &[])
    }
    /// Tangent.
    pub fn tan(self) -> Self {
        self.apply(Op::Tan, &[])
    }
    /// Hyperbolic tangent.
    pub fn tanh(self) -> Self {
        self.apply(Op::Tanh, &[])
    }
    /// The four-quadrant arctangent of `self / x`, as `f64::atan2` (`self` is y).
    pub fn atan2(self, x: impl IntoExpr<'g>) -> Self {
        self.apply2(Op::Atan2, x)
    }
    /// Absolute value.
    pub fn abs(self) -> Self {
        self.apply(Op::Abs, &[])
    }
    /// The smaller of two values, as `f64::min`.
    pub fn min(self, other: impl IntoExpr<'g>) -> Self {
        self.apply2(Op::Min, other)
    }
    /// The larger of two values, as `f64::max`.
    pub fn max(self, other: impl IntoExpr<'g>) -> Self {
        self.apply2(Op::Max, other)
    }

    fn cmp(self, cmp: Cmp, rhs: impl IntoExpr<'g>) -> Cond<'g> {
        let rhs = rhs.into_expr(self.graph);
        Cond {
            cmp,
            lhs: self,
            rhs,
        }
    }
    /// The condition `self < rhs`.
    pub fn lt(self, rhs: impl IntoExpr<'g>) -> Cond<'g> {
        self.cmp(Cmp::Lt, rhs)
    }
    /// The condition `self <= rhs`.
    pub fn le(self, rhs: impl IntoExpr<'g>) -> Cond<'g> {
        self.cmp(Cmp::Le, rhs)
    }
    /// The condition `self > rhs`.
    pub fn gt(self, rhs: impl IntoExpr<'g>) -> Cond<'g> {
        self.cmp(Cmp::Gt, rhs)
    }
    /// The condition `self >= rhs`.
    pub fn ge(self, rhs: impl IntoExpr<'g>) -> Cond<'g> {
        self.cmp(Cmp::Ge, rhs)
    }
    /// The condition `self == rhs`.
    pub fn eq_to(self, rhs: impl IntoExpr<'g>) -> Cond<'g> {
        self.cmp(Cmp::Eq, rhs)
    }
    /// The condition `self != rhs`.
    pub fn ne_to(self, rhs: impl IntoExpr<'g>) -> Cond<'g> {
        self.cmp(Cmp::Ne, rhs)
    }
}

macro_rules! binary_operator {
    ($trait:ident, $method:ident, $assign_trait:ident, $assign_method:ident, $op:expr) => {
        impl<'g> $trait<Expr<'g>> for Expr<'g> {
            type Output = Expr<'g>;
            fn $method(self, rhs: Expr<'g>) -> Expr<'g> {
                self.apply($op, &[rhs])
            }
        }
        impl<'g> $trait<f64> for Expr<'g> {
            type Output = Expr<'g>;
            fn $method(self, rhs: f64) -> Expr<'g> {
                self.apply2($op, rhs)
            }
        }
        impl<'g> $trait<Expr<'g>> for f64 {
            type Output = Expr<'g>;
            fn $method(self, rhs: Expr<'g>) -> Expr<'g> {
                rhs.graph.constant(self).apply($op, &[rhs])
            }
        }
        impl<'g> $assign_trait<Expr<'g>> for Expr<'g> {
            fn $assign_method(&mut self, rhs: Expr<'g>) {
                *self = self.apply($op, &[rhs]);
            }
        }
        impl<'g> $assign_trait<f64> for Expr<'g> {
            fn $assign_method(&mut self, rhs: f64) {
                *self = self.apply2($op, rhs);
            }
        }
    };
}

binary_operator!(Add, add, AddAssign, add_assign, Op::Add);
binary_operator!(Sub, sub, SubAssign, sub_assign, Op::Sub);
binary_operator!(Mul, mul, MulAssign, mul_assign, Op::Mul);
binary_operator!(Div, div, DivAssign, div_assign, Op::Div);

impl<'g> Neg for Expr<'g> {
    type Output = Expr<'g>;
    fn neg(self) -> Expr<'g> {
        self.apply(Op::Neg, &[])
    }
}
