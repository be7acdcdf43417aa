//! Emission: a set of outputs becomes one Rust function of straight-line `let` statements over
//! `f64`. Only nodes the outputs need are emitted, each exactly once, in the arena's
//! topological order; inputs are read from `&[f64; N]` arrays or nalgebra `SVector`s and
//! outputs written into caller-provided `&mut` arrays or nalgebra `SVector`s / `SMatrix`es
//! (through their storage arrays, at the caller's path to nalgebra). Structural zeros are
//! stored as literals, never computed.
//! The emitted code allocates nothing, contains no `unsafe` and cannot panic (every index is
//! a constant within its array's length).

use std::fmt;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};
use rustc_hash::{FxHashMap, FxHashSet};

use crate::contract::fuse_multiply_adds;
use crate::cost::emission_form;
use crate::error::{Error, Result};
use crate::expr::{Expr, Graph};
use crate::graph::{Id, Node};
use crate::matrix::{ExprMatrix, SymmetricMatrix};
use crate::op::{Op, OpClass};

/// In a build script: whether the crate being built targets hardware FMA, so that
/// [`FunctionBuilder::fused_multiply_add`] pays off. Reads what cargo tells build scripts
/// (`CARGO_CFG_TARGET_ARCH`, `CARGO_CFG_TARGET_FEATURE`); anywhere else, such as in a proc
/// macro, those are unset and the answer is `false`.
///
/// ```
/// use costate_codegen::{FunctionBuilder, Graph, target_has_fma};
///
/// let g = Graph::new();
/// let x = g.symbols("x", 3);
/// let f = FunctionBuilder::new(&g, "f")
///     .input("x", &x)
///     .output_vector("y", &[x[0] * x[1] + x[2]])
///     .fused_multiply_add(target_has_fma()) // from build.rs: fused only where it is fast
///     .emit()
///     .unwrap();
/// assert_eq!(f.ops.total(), 2);
/// ```
pub fn target_has_fma() -> bool {
    let var = |name| std::env::var(name).unwrap_or_default();
    has_fma(
        &var("CARGO_CFG_TARGET_ARCH"),
        &var("CARGO_CFG_TARGET_FEATURE"),
    )
}

/// FMA is part of the baseline on aarch64; elsewhere it is the `fma` target feature.
fn has_fma(arch: &str, features: &str) -> bool {
    arch == "aarch64" || features.split(',').any(|f| f == "fma")
}

/// How many operations of each kind a function performs: every arithmetic operation and math
/// call counts one, constants and input reads count nothing (as CasADi's `n_instructions`
/// less its input, output and constant instructions).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Divisions.
    pub divs: usize,
    /// Negations.
    pub negs: usize,
    /// Math function calls (`powi`, `sin`, `sqrt`, `min`, ...).
    pub calls: usize,
    /// Comparisons with a branch (`select`).
    pub selects: usize,
    /// Fused multiply-adds; each is also counted in `muls` and `adds`, so totals compare
    /// with unfused code.
    pub fused: usize,
}

impl OpCount {
    /// All operations.
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.divs + self.negs + self.calls + self.selects
    }

    fn record(&mut self, op: Op) {
        match op.class() {
            OpClass::Add => self.adds += 1,
            OpClass::Mul => self.muls += 1,
            OpClass::Div => self.divs += 1,
            OpClass::Neg => self.negs += 1,
            OpClass::Call => self.calls += 1,
            OpClass::Select => self.selects += 1,
            OpClass::MulAdd => {
                self.fused += 1;
                self.muls += 1;
                self.adds += 1;
            }
        }
    }
}

impl fmt::Display for OpCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ops ({} add, {} mul, {} div, {} neg, {} call, {} select{})",
            self.total(),
            self.adds,
            self.muls,
            self.divs,
            self.negs,
            self.calls,
            self.selects,
            if self.fused > 0 {
                format!("; {} fused", self.fused)
            } else {
                String::new()
            }
        )
    }
}

impl Graph {
    /// `exprs` as [`FunctionBuilder`] emits them by default (see
    /// [`FunctionBuilder::optimise`]): the same values up to re-associated constants.
    pub fn emission_form<'g>(&'g self, exprs: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        let ids = self.ids("Graph::emission_form", exprs)?;
        let new = emission_form(&mut self.data_mut(), &ids);
        Ok(new.into_iter().map(|id| self.wrap(id)).collect())
    }

    /// `exprs` with every product whose only use is a sum or difference fused into it, as
    /// [`FunctionBuilder::fused_multiply_add`] emits them (apply it after
    /// [`Graph::emission_form`] to get what an optimised, fused function computes).
    pub fn fused_multiply_adds<'g>(&'g self, exprs: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        let ids = self.ids("Graph::fused_multiply_adds", exprs)?;
        let new = fuse_multiply_adds(&mut self.data_mut(), &ids);
        Ok(new.into_iter().map(|id| self.wrap(id)).collect())
    }

    /// The operations needed to compute `outputs` together (shared work counted once).
    pub fn op_count(&self, outputs: &[Expr<'_>]) -> Result<OpCount> {
        let ids = self.ids("Graph::op_count", outputs)?;
        let g = self.data();
        let mut count = OpCount::default();
        for id in g.cone(&ids) {
            if let Node::Apply(op, _) = g.node(id) {
                count.record(op);
            }
        }
        Ok(count)
    }
}

/// The shape of one output parameter of an emitted function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// `&mut [f64; n]`
    Vector(usize),
    /// `&mut [[f64; cols]; rows]`, row-major
    Matrix {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
    },
    /// `&mut [f64; n (n + 1) / 2]`: the lower triangle of a symmetric `n x n` matrix, packed
    /// row by row as [`SymmetricMatrix::lower`].
    LowerTriangle(usize),
    /// `&mut nalgebra::SVector<f64, n>` (see [`FunctionBuilder::nalgebra`]).
    SVector(usize),
    /// `&mut nalgebra::SMatrix<f64, rows, cols>`, column-major as nalgebra stores it.
    SMatrix {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
    },
    /// `&mut nalgebra::SMatrix<f64, n, n>` holding a symmetric matrix whole: each entry of
    /// the lower triangle is computed once and stored in both triangles.
    SymmetricSMatrix(usize),
}

impl Shape {
    /// Number of `f64` values the output holds.
    pub fn len(&self) -> usize {
        match *self {
            Shape::Vector(n) | Shape::SVector(n) => n,
            Shape::Matrix { rows, cols } | Shape::SMatrix { rows, cols } => rows * cols,
            Shape::LowerTriangle(n) => n * (n + 1) / 2,
            Shape::SymmetricSMatrix(n) => n * n,
        }
    }

    /// Whether the output holds no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

struct Param<'g> {
    name: String,
    shape: Shape,
    /// Row-major for the matrix shapes, the packed lower triangle for the symmetric ones.
    entries: Vec<Expr<'g>>,
}

/// How an input parameter is typed.
#[derive(Clone, Copy, PartialEq, Eq)]
enum InputFormat {
    /// `&[f64; n]`
    Array,
    /// `&nalgebra::SVector<f64, n>`
    SVector,
}

struct Input<'g> {
    name: String,
    symbols: Vec<Expr<'g>>,
    format: InputFormat,
}

/// Describes one function to emit: its name, its inputs (lists of symbols, each becoming a
/// `&[f64; N]` or `&nalgebra::SVector<f64, N>` parameter) and its outputs (each a `&mut`
/// array or nalgebra fixed-size matrix parameter), in the order they are added.
///
/// ```
/// use costate_codegen::{FunctionBuilder, Graph};
/// let g = Graph::new();
/// let x = g.symbols("x", 2);
/// let f = x[0] * x[1].sin();
/// let grad = g.gradient(f, &x).unwrap();
/// let emitted = FunctionBuilder::new(&g, "grad_f")
///     .input("x", &x)
///     .output_vector("grad", &grad)
///     .emit()
///     .unwrap();
/// assert_eq!(emitted.ops.total(), 3); // sin, cos, and one product
/// assert!(emitted.tokens.to_string().contains("fn grad_f"));
/// ```
pub struct FunctionBuilder<'g> {
    graph: &'g Graph,
    name: String,
    inputs: Vec<Input<'g>>,
    outputs: Vec<Param<'g>>,
    attributes: Vec<TokenStream>,
    doc: Option<String>,
    max_statements: usize,
    optimise: bool,
    fused: bool,
    libm: Option<TokenStream>,
    nalgebra: TokenStream,
}

/// An emitted function: its tokens and what it costs.
#[derive(Debug, Clone)]
pub struct Emitted {
    /// The function's name.
    pub name: String,
    /// The function item, ready to be spliced into a module or written to a file.
    pub tokens: TokenStream,
    /// The operations it performs per call.
    pub ops: OpCount,
    /// How many nested parts its body was split into (0: whole; see
    /// [`FunctionBuilder::max_statements`]).
    pub parts: usize,
}

impl<'g> FunctionBuilder<'g> {
    /// A function called `name` over expressions of `graph`.
    pub fn new(graph: &'g Graph, name: &str) -> Self {
        FunctionBuilder {
            graph,
            name: name.to_owned(),
            inputs: Vec::new(),
            outputs: Vec::new(),
            attributes: Vec::new(),
            doc: None,
            max_statements: DEFAULT_MAX_STATEMENTS,
            optimise: true,
            fused: false,
            libm: None,
            nalgebra: quote!(::nalgebra),
        }
    }

    /// An input parameter `name: &[f64; symbols.len()]`; element `i` is symbol `symbols[i]`.
    pub fn input(self, name: &str, symbols: &[Expr<'g>]) -> Self {
        self.input_as(name, symbols, InputFormat::Array)
    }

    /// An input parameter `name: &nalgebra::SVector<f64, symbols.len()>`; element `i` is
    /// symbol `symbols[i]`. Read through the storage array (`name.data.0[0][i]`), so no index
    /// is checked at run time and none can be out of range.
    pub fn input_svector(self, name: &str, symbols: &[Expr<'g>]) -> Self {
        self.input_as(name, symbols, InputFormat::SVector)
    }

    fn input_as(mut self, name: &str, symbols: &[Expr<'g>], format: InputFormat) -> Self {
        self.inputs.push(Input {
            name: name.to_owned(),
            symbols: symbols.to_vec(),
            format,
        });
        self
    }

    /// An output parameter `name: &mut [f64; values.len()]`.
    pub fn output_vector(self, name: &str, values: &[Expr<'g>]) -> Self {
        self.output(name, Shape::Vector(values.len()), values.to_vec())
    }

    /// An output parameter `name: &mut [[f64; cols]; rows]`.
    pub fn output_matrix(self, name: &str, m: &ExprMatrix<'g>) -> Self {
        let shape = Shape::Matrix {
            rows: m.rows(),
            cols: m.cols(),
        };
        self.output(name, shape, m.entries().to_vec())
    }

    /// An output parameter holding the packed lower triangle of `m`.
    pub fn output_lower(self, name: &str, m: &SymmetricMatrix<'g>) -> Self {
        self.output(name, Shape::LowerTriangle(m.dim()), m.lower().to_vec())
    }

    /// An output parameter `name: &mut nalgebra::SVector<f64, values.len()>`.
    pub fn output_svector(self, name: &str, values: &[Expr<'g>]) -> Self {
        self.output(name, Shape::SVector(values.len()), values.to_vec())
    }

    /// An output parameter `name: &mut nalgebra::SMatrix<f64, rows, cols>`, written entry by
    /// entry in nalgebra's column-major storage order.
    pub fn output_smatrix(self, name: &str, m: &ExprMatrix<'g>) -> Self {
        let shape = Shape::SMatrix {
            rows: m.rows(),
            cols: m.cols(),
        };
        self.output(name, shape, m.entries().to_vec())
    }

    /// An output parameter `name: &mut nalgebra::SMatrix<f64, n, n>` holding the symmetric
    /// `m` whole: each entry of the lower triangle is computed once (only the lower triangle
    /// is ever differentiated) and stored at `(i, j)` and `(j, i)`, so a caller reads the
    /// matrix as any other, at the price of `n (n - 1) / 2` extra stores and no arithmetic.
    pub fn output_symmetric_smatrix(self, name: &str, m: &SymmetricMatrix<'g>) -> Self {
        self.output(name, Shape::SymmetricSMatrix(m.dim()), m.lower().to_vec())
    }

    /// The path of the nalgebra crate in the emitted code (default `::nalgebra`), for the
    /// `SVector` and `SMatrix` parameters: the code lives in the caller's crate, which may
    /// reach nalgebra through a re-export, e.g. `quote!(::costate::nalgebra)`. Entries are
    /// read and written through the public storage array (`m.data.0[column][row]`), whose
    /// constant indices the compiler checks, so the emitted code cannot panic.
    pub fn nalgebra(mut self, path: TokenStream) -> Self {
        self.nalgebra = path;
        self
    }

    fn output(mut self, name: &str, shape: Shape, entries: Vec<Expr<'g>>) -> Self {
        self.outputs.push(Param {
            name: name.to_owned(),
            shape,
            entries,
        });
        self
    }

    /// An outer attribute for the function, e.g. `quote!(#[inline(never)])`.
    pub fn attribute(mut self, attr: TokenStream) -> Self {
        self.attributes.push(attr);
        self
    }

    /// A doc comment for the function.
    pub fn doc(mut self, doc: &str) -> Self {
        self.doc = Some(doc.to_owned());
        self
    }

    /// The most `let` statements one emitted function body may hold; a larger function is
    /// split into nested parts of at most this many statements each, which pass
    /// intermediates through one `work` array. See [`DEFAULT_MAX_STATEMENTS`].
    pub fn max_statements(mut self, n: usize) -> Self {
        self.max_statements = n.max(1);
        self
    }

    /// Emit math functions as calls into the `libm` crate at `path` (for example
    /// `quote!(::libm)`) instead of `f64` methods: for `no_std` targets. Sine and cosine of
    /// one argument become one `sincos` call, `powi` multiplications, and a fused multiply-add
    /// `fma`, which libm 0.2.16 dispatches through a function pointer on x86-64: with
    /// [`FunctionBuilder::fused_multiply_add`] and `std` available, `f64`'s `mul_add` (one
    /// inline instruction on a target with FMA) is the faster choice (the cart-pole's DDP
    /// solve built with `+fma`: 2.46 ms through libm, 1.16 ms through `f64`'s methods).
    /// Results may differ from `f64`'s methods in the last bit.
    pub fn libm(mut self, path: TokenStream) -> Self {
        self.libm = Some(path);
        self
    }

    /// Fuse every product whose only use is a sum or difference into one `mul_add` (default:
    /// no; from a build script, [`target_has_fma`] tells whether the crate being built can). On a target with hardware FMA (x86-64 with `-C target-cpu=haswell` or later,
    /// aarch64) this is the contraction gcc applies to C by default: fewer instructions and
    /// shorter dependency chains. `mul_add` rounds once on every target, so results do not
    /// depend on the CPU, but without hardware FMA each one is a slow library call: enable it
    /// only for such targets. [`Graph::fused_multiply_adds`] gives the rewritten expressions.
    pub fn fused_multiply_add(mut self, yes: bool) -> Self {
        self.fused = yes;
        self
    }

    /// Whether the outputs are rewritten before emission (default: yes): constant factors
    /// carried outwards to where they merge (`scale.rs`), then divisions that share a
    /// denominator turned into multiplications by one reciprocal (`reciprocal.rs`). Both
    /// re-associate constants, so results may differ from the graph's in the last bits;
    /// [`Graph::emission_form`] gives the rewritten expressions.
    pub fn optimise(mut self, yes: bool) -> Self {
        self.optimise = yes;
        self
    }

    /// Emits the function.
    pub fn emit(self) -> Result<Emitted> {
        let fn_name = ident(&self.name)?;
        self.check_names()?;

        // Where each symbol is read from: (parameter, element).
        let mut reads: FxHashMap<Id, (usize, usize)> = FxHashMap::default();
        let mut input_idents = Vec::new();
        let mut all_symbols = Vec::new();
        for (k, input) in self.inputs.iter().enumerate() {
            input_idents.push(ident(&input.name)?);
            all_symbols.extend_from_slice(&input.symbols);
            let ids = self.graph.ids("FunctionBuilder inputs", &input.symbols)?;
            for (i, id) in ids.into_iter().enumerate() {
                reads.insert(id, (k, i));
            }
        }
        // Every input entry a distinct symbol.
        self.graph
            .symbol_ids("FunctionBuilder inputs", &all_symbols)?;
        let mut outputs = Vec::new();
        for out in &self.outputs {
            outputs.push((
                ident(&out.name)?,
                out.shape,
                self.graph.ids("FunctionBuilder outputs", &out.entries)?,
            ));
        }
        let mut roots: Vec<Id> = outputs.iter().flat_map(|o| o.2.iter().copied()).collect();
        if self.optimise || self.fused {
            let mut g = self.graph.data_mut();
            if self.optimise {
                roots = emission_form(&mut g, &roots);
            }
            if self.fused {
                roots = fuse_multiply_adds(&mut g, &roots);
            }
            drop(g);
            let mut k = 0;
            for out in &mut outputs {
                for id in &mut out.2 {
                    *id = roots[k];
                    k += 1;
                }
            }
        }

        // Leaves become tokens in place; every operation becomes one statement.
        let g = self.graph.data();
        let mut leaf: FxHashMap<Id, TokenStream> = FxHashMap::default();
        let mut statements: Vec<(Id, Op, [Id; 4])> = Vec::new();
        let mut ops = OpCount::default();
        // Which inputs the outputs read at all.
        let mut read = vec![false; self.inputs.len()];
        for id in g.cone(&roots) {
            match g.node(id) {
                Node::Const(bits) => {
                    leaf.insert(id, constant(f64::from_bits(bits)));
                }
                Node::Symbol(_) => {
                    let Some(&(k, i)) = reads.get(&id) else {
                        return Err(Error::FreeSymbol {
                            function: self.name.clone(),
                            symbol: g.symbol_name(id).unwrap_or_default().to_owned(),
                        });
                    };
                    read[k] = true;
                    let param = &input_idents[k];
                    let i = Literal::usize_unsuffixed(i);
                    let read = match self.inputs[k].format {
                        InputFormat::Array => quote!(#param[#i]),
                        InputFormat::SVector => quote!(#param.data.0[0][#i]),
                    };
                    leaf.insert(id, read);
                }
                Node::Apply(op, args) => {
                    ops.record(op);
                    statements.push((id, op, args));
                }
            }
        }
        let as_const = |id: Id| g.as_const(id);

        let chunks: Vec<&[(Id, Op, [Id; 4])]> = statements.chunks(self.max_statements).collect();
        let split = chunks.len() > 1;
        // Which chunk defines each statement, and (when split) the `work` slot of every value
        // used outside its chunk.
        let mut home: FxHashMap<Id, usize> = FxHashMap::default();
        for (c, chunk) in chunks.iter().enumerate() {
            for s in chunk.iter() {
                home.insert(s.0, c);
            }
        }
        let mut slot: FxHashMap<Id, usize> = FxHashMap::default();
        if split {
            let mut needs_slot = |id: Id, user_chunk: Option<usize>| {
                if let Some(&c) = home.get(&id)
                    && user_chunk != Some(c)
                {
                    let n = slot.len();
                    slot.entry(id).or_insert(n);
                }
            };
            for (c, chunk) in chunks.iter().enumerate() {
                for (_, op, args) in chunk.iter() {
                    for &a in &args[..op.arity()] {
                        needs_slot(a, Some(c));
                    }
                }
            }
            for &r in &roots {
                needs_slot(r, None);
            }
        }
        let work = format_ident!("work");
        let n_work = Literal::usize_unsuffixed(slot.len());
        let order: FxHashMap<Id, usize> = statements
            .iter()
            .enumerate()
            .map(|(k, s)| (s.0, k))
            .collect();
        let local = |id: Id| format_ident!("t{}", order[&id]);
        // How chunk `c` (or the outer function, `None`) refers to a value.
        let operand = |id: Id, user: Option<usize>| -> TokenStream {
            if let Some(t) = leaf.get(&id) {
                return t.clone();
            }
            match (home.get(&id), slot.get(&id)) {
                (Some(&c), _) if Some(c) == user => {
                    let t = local(id);
                    quote!(#t)
                }
                (_, Some(&k)) => {
                    let k = Literal::usize_unsuffixed(k);
                    quote!(#work[#k])
                }
                _ => {
                    let t = local(id);
                    quote!(#t)
                }
            }
        };
        let root_set: FxHashSet<Id> = roots.iter().copied().collect();
        let libm = self.libm.as_ref();
        let nalgebra = &self.nalgebra;
        let chunk_body = |c: usize, chunk: &[(Id, Op, [Id; 4])]| -> Vec<TokenStream> {
            let user = split.then_some(c);
            // With libm, sin and cos of one argument are one `sincos` call, emitted where the
            // first of the two stands.
            let mut sincos: FxHashMap<Id, (Id, Id)> = FxHashMap::default();
            if libm.is_some() {
                let of = |want: Op| -> FxHashMap<Id, Id> {
                    chunk
                        .iter()
                        .filter(|s| s.1 == want)
                        .map(|s| (s.2[0], s.0))
                        .collect()
                };
                let (sins, coss) = (of(Op::Sin), of(Op::Cos));
                for (arg, &sin) in &sins {
                    if let Some(&cos) = coss.get(arg) {
                        sincos.insert(sin.min(cos), (sin, cos));
                        sincos.insert(sin.max(cos), (sin, cos));
                    }
                }
            }
            let mut lets = Vec::with_capacity(chunk.len());
            for (id, op, args) in chunk {
                let (id, op) = (*id, *op);
                let args = &args[..op.arity()];
                let mut operands: Vec<TokenStream> =
                    args.iter().map(|&a| operand(a, user)).collect();
                if let (Some(m), Some(&(sin, cos))) = (libm, sincos.get(&id)) {
                    if id == sin.min(cos) {
                        let x = &operands[0];
                        let (ts, tc) = (local(sin), local(cos));
                        lets.push((
                            vec![sin, cos],
                            args,
                            quote!(let (#ts, #tc) = #m::sincos(#x);),
                        ));
                    }
                    continue;
                }
                // A literal receiver of a method call needs its type spelled out.
                if is_method(op)
                    && let Some(v) = as_const(args[0])
                {
                    operands[0] = typed_constant(v);
                }
                let t = local(id);
                let expr = op.emit(&operands, libm);
                lets.push((vec![id], args, quote!(let #t = #expr;)));
            }
            if !split {
                return scoped(lets, &root_set, &local);
            }
            let stored: FxHashSet<Id> = chunk
                .iter()
                .map(|s| s.0)
                .filter(|id| slot.contains_key(id))
                .collect();
            let mut body = scoped(lets, &stored, &local);
            for &(id, ..) in chunk {
                if let Some(&k) = slot.get(&id) {
                    let (t, k) = (local(id), Literal::usize_unsuffixed(k));
                    body.push(quote!(#work[#k] = #t;));
                }
            }
            body
        };

        let params_in: Vec<TokenStream> = input_idents
            .iter()
            .zip(&self.inputs)
            .map(|(name, input)| {
                let n = Literal::usize_unsuffixed(input.symbols.len());
                match input.format {
                    InputFormat::Array => quote!(#name: &[f64; #n]),
                    InputFormat::SVector => quote!(#name: &#nalgebra::SVector<f64, #n>),
                }
            })
            .collect();
        // Inputs a body never reads are discarded explicitly, so no warning fires.
        let discard_unused = |body: &mut Vec<TokenStream>| {
            for name in &input_idents {
                let text = name.to_string();
                let used = body.iter().any(|s| mentions(s, &text));
                if !used {
                    body.push(quote!(let _ = #name;));
                }
            }
        };

        let mut body = Vec::new();
        if split {
            body.push(quote!(let mut #work = [0.0f64; #n_work];));
            for (c, chunk) in chunks.iter().enumerate() {
                let part = format_ident!("part_{}", c);
                let mut inner = chunk_body(c, chunk);
                discard_unused(&mut inner);
                let names = &input_idents;
                body.push(quote! {
                    #[inline(never)]
                    fn #part(#(#params_in,)* #work: &mut [f64; #n_work]) {
                        #(#inner)*
                    }
                    #part(#(#names,)* &mut #work);
                });
            }
        } else if let Some(chunk) = chunks.first() {
            body = chunk_body(0, chunk);
        }

        let mut params = params_in.clone();
        let unsuffixed = Literal::usize_unsuffixed;
        let mut writes = Vec::new();
        for (name, shape, ids) in &outputs {
            match *shape {
                Shape::Vector(_) | Shape::LowerTriangle(_) => {
                    let len = Literal::usize_unsuffixed(shape.len());
                    params.push(quote!(#name: &mut [f64; #len]));
                    for (i, &id) in ids.iter().enumerate() {
                        let i = Literal::usize_unsuffixed(i);
                        let v = operand(id, None);
                        writes.push(quote!(#name[#i] = #v;));
                    }
                }
                Shape::Matrix { cols, rows } => {
                    let (r, c) = (
                        Literal::usize_unsuffixed(rows),
                        Literal::usize_unsuffixed(cols),
                    );
                    params.push(quote!(#name: &mut [[f64; #c]; #r]));
                    for (k, &id) in ids.iter().enumerate() {
                        let i = Literal::usize_unsuffixed(k / cols);
                        let j = Literal::usize_unsuffixed(k % cols);
                        let v = operand(id, None);
                        writes.push(quote!(#name[#i][#j] = #v;));
                    }
                }
                Shape::SVector(n) => {
                    let n = unsuffixed(n);
                    params.push(quote!(#name: &mut #nalgebra::SVector<f64, #n>));
                    for (i, &id) in ids.iter().enumerate() {
                        let (i, v) = (unsuffixed(i), operand(id, None));
                        writes.push(quote!(#name.data.0[0][#i] = #v;));
                    }
                }
                Shape::SMatrix { rows, cols } => {
                    let (r, c) = (unsuffixed(rows), unsuffixed(cols));
                    params.push(quote!(#name: &mut #nalgebra::SMatrix<f64, #r, #c>));
                    // column by column, as the storage lies
                    for j in 0..cols {
                        for i in 0..rows {
                            let v = operand(ids[i * cols + j], None);
                            let (i, j) = (unsuffixed(i), unsuffixed(j));
                            writes.push(quote!(#name.data.0[#j][#i] = #v;));
                        }
                    }
                }
                Shape::SymmetricSMatrix(n) => {
                    let nn = unsuffixed(n);
                    params.push(quote!(#name: &mut #nalgebra::SMatrix<f64, #nn, #nn>));
                    for j in 0..n {
                        for i in 0..n {
                            let v = operand(ids[SymmetricMatrix::packed_index(i, j)], None);
                            let (i, j) = (unsuffixed(i), unsuffixed(j));
                            writes.push(quote!(#name.data.0[#j][#i] = #v;));
                        }
                    }
                }
            }
        }
        body.extend(writes);
        if !split {
            // Whole, the body reads an input exactly where the outputs' cone holds one of its
            // symbols, so no need to search its tokens.
            for (name, _) in input_idents.iter().zip(&read).filter(|(_, r)| !**r) {
                body.push(quote!(let _ = #name;));
            }
        }
        let attributes = &self.attributes;
        let doc = self.doc.iter();
        let tokens = quote! {
            #(#[doc = #doc])*
            #(#attributes)*
            #[allow(clippy::all, unused_parens)]
            pub fn #fn_name(#(#params),*) {
                #(#body)*
            }
        };
        Ok(Emitted {
            name: self.name,
            tokens,
            ops,
            parts: if split { chunks.len() } else { 0 },
        })
    }

    /// Parameter names: distinct, and none that the emitted body uses for itself.
    fn check_names(&self) -> Result<()> {
        let mut names: Vec<&str> = Vec::new();
        for name in self
            .inputs
            .iter()
            .map(|i| i.name.as_str())
            .chain(self.outputs.iter().map(|o| o.name.as_str()))
        {
            ident(name)?;
            if names.contains(&name) {
                return Err(Error::DuplicateName {
                    function: self.name.clone(),
                    name: name.to_owned(),
                });
            }
            let local = name
                .strip_prefix('t')
                .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()));
            let part = name.strip_prefix("part_").is_some();
            if local || part || name == "work" {
                return Err(Error::ReservedName {
                    function: self.name.clone(),
                    name: name.to_owned(),
                });
            }
            names.push(name);
        }
        Ok(())
    }
}

/// Statements per lexical scope: see [`scoped`].
const SCOPE_GROUP: usize = 256;

/// The `let` statements of one body, wrapped so no scope nests more than about
/// [`SCOPE_GROUP`] deep: rustc's debug-info generation recurses once per nested `let` and
/// overflows its stack at about 2,500 chained `let`s. Each group of statements becomes
/// `let (a, b, ..) = { ..; (a, b, ..) };`, handing on the values later statements or `live_after`
/// use; the optimiser sees through the tuples, so this costs nothing at run time.
fn scoped(
    lets: Vec<(Vec<Id>, &[Id], TokenStream)>,
    live_after: &FxHashSet<Id>,
    local: &impl Fn(Id) -> Ident,
) -> Vec<TokenStream> {
    if lets.len() <= SCOPE_GROUP {
        return lets.into_iter().map(|l| l.2).collect();
    }
    let group_of: FxHashMap<Id, usize> = lets
        .iter()
        .enumerate()
        .flat_map(|(k, l)| l.0.iter().map(move |&id| (id, k / SCOPE_GROUP)))
        .collect();
    let mut handed_on: FxHashSet<Id> = live_after
        .iter()
        .copied()
        .filter(|id| group_of.contains_key(id))
        .collect();
    for (k, (_, args, _)) in lets.iter().enumerate() {
        for a in args.iter() {
            if group_of.get(a).is_some_and(|&g| g != k / SCOPE_GROUP) {
                handed_on.insert(*a);
            }
        }
    }
    let mut body = Vec::new();
    for group in lets.chunks(SCOPE_GROUP) {
        let outs: Vec<Ident> = group
            .iter()
            .flat_map(|l| l.0.iter())
            .filter(|id| handed_on.contains(id))
            .map(|&id| local(id))
            .collect();
        let stmts = group.iter().map(|l| &l.2);
        body.push(quote! {
            let (#(#outs,)*) = {
                #(#stmts)*
                (#(#outs,)*)
            };
        });
    }
    body
}

/// Whether the tokens of a statement mention identifier `name`.
fn mentions(tokens: &TokenStream, name: &str) -> bool {
    tokens.clone().into_iter().any(|t| match t {
        proc_macro2::TokenTree::Ident(i) => i == name,
        proc_macro2::TokenTree::Group(g) => mentions(&g.stream(), name),
        _ => false,
    })
}

/// The default bound on statements per emitted function body. LLVM's time grows faster than
/// linearly with one function's size; parts keep it linear, at a run-time price of roughly 10%
/// for the work array between parts. Measured with `scripts/compile_time.sh` (rustc 1.95,
/// `-C opt-level=3`, one 2-core machine): the Jacobian of composed RK4 steps of the 2-link arm
/// with 11,084 operations compiles in 3.4 s unsplit, 2.5 s with parts of 4,000, 1.6 s with
/// parts of 1,000; with 45,164 operations in 31.6 s unsplit, 10.9 s, 10.4 s and 7.0 s with
/// parts of 4,000, 1,000 and 250. Functions up to this size (most models' derivatives) stay
/// whole and fastest; [`FunctionBuilder::max_statements`] trades run time for compile time.
pub const DEFAULT_MAX_STATEMENTS: usize = 4000;

/// Operations spelled as a method call on their first operand.
fn is_method(op: Op) -> bool {
    !matches!(
        op,
        Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Neg | Op::Select(_)
    )
}

/// A constant as an operand: a plain literal, parenthesised when negative.
fn constant(c: f64) -> TokenStream {
    if c.is_nan() {
        quote!(f64::NAN)
    } else if c.is_infinite() {
        if c > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        }
    } else if c.is_sign_negative() {
        let lit = Literal::f64_unsuffixed(-c);
        quote!((-#lit))
    } else {
        let lit = Literal::f64_unsuffixed(c);
        quote!(#lit)
    }
}

/// A constant as a method receiver: `(2.0f64).sin()` needs the type.
fn typed_constant(c: f64) -> TokenStream {
    if !c.is_finite() {
        return constant(c);
    }
    let lit = Literal::f64_suffixed(c.abs());
    if c.is_sign_negative() {
        quote!((-#lit))
    } else {
        quote!(#lit)
    }
}

const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield", "_",
];

/// `name` as an identifier, or an error if it is not one (`Ident::new` would panic).
fn ident(name: &str) -> Result<Ident> {
    let mut chars = name.chars();
    let valid = chars
        .next()
        .is_some_and(|c| c == '_' || c.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
        && !KEYWORDS.contains(&name);
    if valid {
        Ok(Ident::new(name, Span::call_site()))
    } else {
        Err(Error::InvalidIdentifier(name.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::has_fma;

    #[test]
    fn fma_is_read_from_the_target_features() {
        assert!(has_fma("x86_64", "avx,avx2,fma,fxsr,sse,sse2"));
        assert!(!has_fma("x86_64", "fxsr,sse,sse2"));
        assert!(!has_fma("x86_64", "fma4"));
        assert!(has_fma("aarch64", "neon"));
        assert!(!has_fma("", ""));
    }
}
