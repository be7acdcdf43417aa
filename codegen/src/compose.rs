//! Composition: expressions built once at their own symbols, applied at other expressions by
//! substitution (CasADi's `Function` call, inlined). A model's continuous dynamics `f(x, u)`
//! is built, or derived, once at fresh symbols and then evaluated at every Runge-Kutta stage
//! state `x + dt/2 k1`, ... without rebuilding it.
//!
//! Substitution rebuilds the cone of the outputs bottom-up through the arena's `make`, so the
//! result is simplified and hash-consed like anything built directly: applying a function
//! twice at the same arguments yields the same nodes, and nodes that do not depend on a
//! substituted symbol are reused as they are.

use rustc_hash::FxHashMap;

use crate::error::{Error, Result};
use crate::expr::{Expr, Graph};
use crate::graph::{GraphData, Id, Node};

/// `outputs` (a cone of the arena, increasing ids) rebuilt with each symbol of `map` replaced
/// by its image. Nodes none of whose operands change are kept as they are.
fn substitute_ids(
    g: &mut GraphData,
    cone: &[Id],
    map: &FxHashMap<Id, Id>,
    roots: &[Id],
) -> Vec<Id> {
    if map.iter().all(|(s, t)| s == t) {
        return roots.to_vec();
    }
    let mut new: FxHashMap<Id, Id> = map.clone();
    for &v in cone {
        let Node::Apply(op, args) = g.node(v) else {
            continue;
        };
        let arity = op.arity();
        if !args[..arity].iter().any(|a| new.contains_key(a)) {
            continue;
        }
        let mut mapped = args;
        for a in &mut mapped[..arity] {
            *a = new.get(a).copied().unwrap_or(*a);
        }
        let id = g.make(op, &mapped[..arity]);
        new.insert(v, id);
    }
    roots
        .iter()
        .map(|r| new.get(r).copied().unwrap_or(*r))
        .collect()
}

impl Graph {
    /// `outputs` with every symbol `bindings[k].0` replaced by the expression `bindings[k].1`
    /// (all at once: an image is not itself substituted). Symbols without a binding stay as
    /// they are. The result is simplified and shares nodes like a direct construction, and
    /// can be differentiated like any expression.
    ///
    /// ```
    /// use costate_codegen::Graph;
    /// let g = Graph::new();
    /// let (x, y) = (g.symbol("x"), g.symbol("y"));
    /// let f = x.sin() * x;
    /// let at = g.substitute(&[f], &[(x, y + 1.0)]).unwrap();
    /// assert_eq!(at[0], (y + 1.0).sin() * (y + 1.0)); // the very same node
    /// ```
    ///
    /// # Errors
    /// [`Error::NotASymbol`] or [`Error::DuplicateSymbol`] if the bound expressions are not
    /// distinct symbols; [`Error::ForeignExpr`] for an expression of another graph.
    pub fn substitute<'g>(
        &'g self,
        outputs: &[Expr<'g>],
        bindings: &[(Expr<'g>, Expr<'g>)],
    ) -> Result<Vec<Expr<'g>>> {
        let roots = self.ids("Graph::substitute outputs", outputs)?;
        let symbols: Vec<Expr<'g>> = bindings.iter().map(|b| b.0).collect();
        let symbols = self.symbol_ids("Graph::substitute bindings", &symbols)?;
        let images: Vec<Expr<'g>> = bindings.iter().map(|b| b.1).collect();
        let images = self.ids("Graph::substitute images", &images)?;
        let map = symbols.into_iter().zip(images).collect();
        let mut g = self.data_mut();
        let cone = g.cone(&roots);
        let new = substitute_ids(&mut g, &cone, &map, &roots);
        drop(g);
        Ok(new.into_iter().map(|id| self.wrap(id)).collect())
    }

    /// A [`Function`]: `outputs` as a function of the input lists `inputs` (each a list of
    /// distinct symbols), to be applied at other expressions with [`Function::call`].
    /// Symbols the outputs use that are in no input list are free: a call leaves them as they
    /// are (parameters shared by every call, for instance).
    ///
    /// # Errors
    /// [`Error::NotASymbol`] or [`Error::DuplicateSymbol`] unless the inputs, all lists
    /// together, are distinct symbols; [`Error::ForeignExpr`] for an expression of another
    /// graph.
    pub fn function<'g>(
        &'g self,
        inputs: &[&[Expr<'g>]],
        outputs: &[Expr<'g>],
    ) -> Result<Function<'g>> {
        let all: Vec<Expr<'g>> = inputs.iter().flat_map(|i| i.iter().copied()).collect();
        self.symbol_ids("Graph::function inputs", &all)?;
        let roots = self.ids("Graph::function outputs", outputs)?;
        let cone = self.data().cone(&roots);
        Ok(Function {
            graph: self,
            inputs: inputs.iter().map(|i| i.to_vec()).collect(),
            outputs: outputs.to_vec(),
            cone,
        })
    }
}

/// Expressions built once at their own input symbols, applied at other expressions by
/// substitution: CasADi's `Function` call, inlined into the caller's graph. Made by
/// [`Graph::function`]; a `Function` with the two inputs `(x, u)` is also an
/// [`Ode`](crate::integrate::Ode) for the integrators of [`crate::integrate`].
///
/// ```
/// use costate_codegen::{Expr, Graph, integrate};
/// // a damped pendulum
/// fn pendulum<'g>(x: &[Expr<'g>], u: &[Expr<'g>]) -> Vec<Expr<'g>> {
///     vec![x[1], -x[0].sin() - 0.1 * x[1] + u[0]]
/// }
/// let g = Graph::new();
/// // built once at its own symbols
/// let (xs, us) = (g.symbols("xs", 2), g.symbols("us", 1));
/// let f = g.function(&[&xs, &us], &pendulum(&xs, &us)).unwrap();
/// let (x, u) = (g.symbols("x", 2), g.symbols("u", 1));
/// let step = integrate::rk4(&f, &x, &u, 0.01).unwrap();
/// let direct = integrate::rk4(pendulum, &x, &u, 0.01).unwrap();
/// assert_eq!(step, direct); // hash-consing: the same nodes
/// ```
#[derive(Debug, Clone)]
pub struct Function<'g> {
    graph: &'g Graph,
    inputs: Vec<Vec<Expr<'g>>>,
    outputs: Vec<Expr<'g>>,
    /// The live nodes of the outputs, computed once for all calls.
    cone: Vec<Id>,
}

impl<'g> Function<'g> {
    /// The input lists, as given to [`Graph::function`].
    pub fn inputs(&self) -> &[Vec<Expr<'g>>] {
        &self.inputs
    }

    /// The outputs at the function's own symbols.
    pub fn outputs(&self) -> &[Expr<'g>] {
        &self.outputs
    }

    /// The outputs with input list `k` replaced by `args[k]`, element by element.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless there is one argument list per input list, each as
    /// long as its input; [`Error::ForeignExpr`] for an expression of another graph.
    pub fn call(&self, args: &[&[Expr<'g>]]) -> Result<Vec<Expr<'g>>> {
        if args.len() != self.inputs.len() {
            return Err(Error::LengthMismatch {
                context: "Function::call argument lists",
                expected: self.inputs.len(),
                found: args.len(),
            });
        }
        let mut map: FxHashMap<Id, Id> = FxHashMap::default();
        for (input, arg) in self.inputs.iter().zip(args) {
            if input.len() != arg.len() {
                return Err(Error::LengthMismatch {
                    context: "Function::call arguments",
                    expected: input.len(),
                    found: arg.len(),
                });
            }
            let ids = self.graph.ids("Function::call arguments", arg)?;
            map.extend(input.iter().map(|s| s.id).zip(ids));
        }
        let roots: Vec<Id> = self.outputs.iter().map(|o| o.id).collect();
        let new = substitute_ids(&mut self.graph.data_mut(), &self.cone, &map, &roots);
        Ok(new.into_iter().map(|id| self.graph.wrap(id)).collect())
    }
}
