//! The interpreter: evaluates outputs of a graph at a point. The reference against which
//! emitted code, differentiation and simplification are tested.

use crate::error::{Error, Result};
use crate::expr::{Expr, Graph};
use crate::graph::{Id, Node};
use crate::op::Op;

/// A flattened, reusable evaluation program for fixed outputs and inputs: what the emitter
/// writes as Rust, executed instead. Build it once, evaluate it at many points.
#[derive(Debug, Clone)]
pub struct Tape {
    /// Per slot, in evaluation order.
    steps: Vec<Step>,
    n_inputs: usize,
    outputs: Vec<usize>,
}

#[derive(Debug, Clone, Copy)]
enum Step {
    Input(usize),
    Const(f64),
    Apply(Op, [usize; 4]),
}

impl Tape {
    /// Number of input values [`Tape::eval`] expects.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of values [`Tape::eval`] returns.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// The outputs at `inputs` (in the order the tape's inputs were given).
    pub fn eval(&self, inputs: &[f64]) -> Result<Vec<f64>> {
        if inputs.len() != self.n_inputs {
            return Err(Error::LengthMismatch {
                context: "Tape::eval inputs",
                expected: self.n_inputs,
                found: inputs.len(),
            });
        }
        let mut v = vec![0.0; self.steps.len()];
        for (k, step) in self.steps.iter().enumerate() {
            v[k] = match *step {
                Step::Input(i) => inputs[i],
                Step::Const(c) => c,
                Step::Apply(op, a) => {
                    let args = [v[a[0]], v[a[1]], v[a[2]], v[a[3]]];
                    op.eval(&args[..op.arity()])
                }
            };
        }
        Ok(self.outputs.iter().map(|&k| v[k]).collect())
    }
}

impl Graph {
    /// A [`Tape`] computing `outputs` from the symbols `inputs`.
    pub fn tape(&self, outputs: &[Expr<'_>], inputs: &[Expr<'_>]) -> Result<Tape> {
        let out_ids = self.ids("Graph::tape outputs", outputs)?;
        let in_ids = self.symbol_ids("Graph::tape inputs", inputs)?;
        let g = self.data();
        let cone = g.cone(&out_ids);
        let mut slot = vec![usize::MAX; g.len()];
        let mut steps = Vec::with_capacity(cone.len());
        for &id in &cone {
            let step = match g.node(id) {
                Node::Const(bits) => Step::Const(f64::from_bits(bits)),
                Node::Symbol(_) => match in_ids.iter().position(|&s| s == id) {
                    Some(i) => Step::Input(i),
                    None => {
                        let name = g.symbol_name(id).unwrap_or_default().to_owned();
                        return Err(Error::UnboundSymbol(name));
                    }
                },
                Node::Apply(op, args) => {
                    let mut a = [0; 4];
                    for (s, c) in a.iter_mut().zip(&args[..op.arity()]) {
                        *s = slot[c.index()];
                    }
                    Step::Apply(op, a)
                }
            };
            slot[id.index()] = steps.len();
            steps.push(step);
        }
        Ok(Tape {
            steps,
            n_inputs: in_ids.len(),
            outputs: out_ids.iter().map(|id| slot[id.index()]).collect(),
        })
    }

    /// The values of `outputs` where each bound symbol takes its value.
    pub fn eval(&self, outputs: &[Expr<'_>], bindings: &[(Expr<'_>, f64)]) -> Result<Vec<f64>> {
        let symbols: Vec<Expr<'_>> = bindings.iter().map(|b| b.0).collect();
        let values: Vec<f64> = bindings.iter().map(|b| b.1).collect();
        self.tape(outputs, &symbols)?.eval(&values)
    }

    /// [`Graph::eval`] with symbols named by strings.
    pub fn eval_named(&self, outputs: &[Expr<'_>], bindings: &[(&str, f64)]) -> Result<Vec<f64>> {
        let bound = bindings
            .iter()
            .map(|&(name, v)| {
                let s = self
                    .find_symbol(name)
                    .ok_or_else(|| Error::UnknownSymbol(name.to_owned()))?;
                Ok((s, v))
            })
            .collect::<Result<Vec<_>>>()?;
        self.eval(outputs, &bound)
    }

    /// The ids of `exprs`, checking they belong to this graph.
    pub(crate) fn ids(&self, context: &'static str, exprs: &[Expr<'_>]) -> Result<Vec<Id>> {
        if self.is_mixed() {
            return Err(Error::MixedGraphs { context });
        }
        exprs
            .iter()
            .map(|e| {
                if std::ptr::eq(self, e.graph) {
                    Ok(e.id)
                } else {
                    Err(Error::ForeignExpr { context })
                }
            })
            .collect()
    }

    /// The ids of `exprs`, checking each is a distinct symbol of this graph.
    pub(crate) fn symbol_ids(&self, context: &'static str, exprs: &[Expr<'_>]) -> Result<Vec<Id>> {
        let ids = self.ids(context, exprs)?;
        let g = self.data();
        for (index, &id) in ids.iter().enumerate() {
            let Some(name) = g.symbol_name(id) else {
                return Err(Error::NotASymbol {
                    context,
                    index,
                    found: format!("{:?}", exprs[index]),
                });
            };
            if ids[..index].contains(&id) {
                return Err(Error::DuplicateSymbol {
                    context,
                    name: name.to_owned(),
                });
            }
        }
        Ok(ids)
    }
}
