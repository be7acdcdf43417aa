//! The interpreter: walks a body of the Rust subset and builds its value in a
//! [`costate_codegen::Graph`]. Every construct outside the subset is an error at its token,
//! with a sentence naming what is allowed.
//!
//! Values are f64 expressions, integers (literals, `usize` consts, loop variables: they index
//! arrays, bound loops, and fold into f64 by `as f64`), fixed-size arrays, structs and tuples.
//! Loops with constant bounds are unrolled; `if`/`else` on a comparison of f64 values becomes
//! a `select` of every value the branches produce or assign (both branches are built, as a
//! select needs); a comparison of integers picks its branch at expansion time. Helper fns are
//! inlined at each call.

use costate_codegen::{Cond, Expr, Graph};
use syn::{BinOp, Block, Lit, Pat, Stmt, UnOp};

use crate::errors::err;
use crate::parse::{ConstValue, Model, Struct, array_len, type_name};

/// A value of the subset.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Val<'g> {
    F(Expr<'g>),
    I(i64),
    Arr(Vec<Val<'g>>),
    Rec(String, Vec<(String, Val<'g>)>),
    Tup(Vec<Val<'g>>),
    Unit,
}

impl Val<'_> {
    fn kind(&self) -> &'static str {
        match self {
            Val::F(_) => "an f64",
            Val::I(_) => "an integer",
            Val::Arr(_) => "an array",
            Val::Rec(..) => "a struct",
            Val::Tup(_) => "a tuple",
            Val::Unit => "`()`",
        }
    }
}

/// The value of a struct whose entries are `symbols`, in declaration order.
pub(crate) fn record<'g>(s: &Struct, symbols: &[Expr<'g>]) -> Val<'g> {
    let mut k = 0;
    let mut fields = Vec::new();
    for f in &s.fields {
        let v = match f.len {
            None => {
                k += 1;
                Val::F(symbols[k - 1])
            }
            Some(n) => {
                k += n;
                Val::Arr(symbols[k - n..k].iter().map(|&e| Val::F(e)).collect())
            }
        };
        fields.push((f.ident.to_string(), v));
    }
    Val::Rec(s.ident().to_string(), fields)
}

/// The entries of a struct value, in declaration order (the interpreter built it from a struct
/// literal, so every field is there with its declared shape).
pub(crate) fn flatten<'g>(v: &Val<'g>, out: &mut Vec<Expr<'g>>) {
    match v {
        Val::F(e) => out.push(*e),
        Val::Arr(a) | Val::Tup(a) => a.iter().for_each(|v| flatten(v, out)),
        Val::Rec(_, fields) => fields.iter().for_each(|(_, v)| flatten(v, out)),
        Val::I(_) | Val::Unit => {}
    }
}

struct Binding<'g> {
    name: String,
    val: Val<'g>,
    mutable: bool,
    input: bool,
}

/// Loops are unrolled; beyond this many iterations in one body the expansion would be slower
/// to compile than it is worth.
const MAX_ITERATIONS: i64 = 100_000;

/// Interprets the functions of one model into one graph.
pub(crate) struct Interp<'m, 'g> {
    g: &'g Graph,
    model: &'m Model,
    scopes: Vec<Vec<Binding<'g>>>,
    calls: Vec<String>,
    iterations: i64,
}

const INT_IN_F64: &str =
    "integer literal where an f64 is needed: write it with a decimal point, e.g. `2.0`";

impl<'m, 'g> Interp<'m, 'g> {
    pub(crate) fn new(g: &'g Graph, model: &'m Model) -> Self {
        Interp {
            g,
            model,
            scopes: Vec::new(),
            calls: Vec::new(),
            iterations: 0,
        }
    }

    /// The graph the bodies are built into.
    pub(crate) fn graph(&self) -> &'g Graph {
        self.g
    }

    /// The model whose bodies these are.
    pub(crate) fn model(&self) -> &'m Model {
        self.model
    }

    /// Calls `f` with `args` (already values), as the macro calls the dynamics and costs.
    pub(crate) fn call(&mut self, f: &syn::ItemFn, args: Vec<Val<'g>>) -> syn::Result<Val<'g>> {
        let name = f.sig.ident.to_string();
        if self.calls.contains(&name) {
            return err(
                &f.sig.ident,
                format!(
                    "recursion is not allowed: `{name}` calls itself (a model body is unrolled at compile time; use a `for` loop with constant bounds)"
                ),
            );
        }
        let mut scope = Vec::new();
        for (arg, val) in f.sig.inputs.iter().zip(args) {
            let syn::FnArg::Typed(t) = arg else {
                return err(arg, "model functions take no `self`: write a free fn");
            };
            let Pat::Ident(p) = &*t.pat else {
                return err(&t.pat, "an argument is a plain name, as `x: &State`");
            };
            scope.push(Binding {
                name: p.ident.to_string(),
                val,
                mutable: false,
                input: true,
            });
        }
        self.calls.push(name);
        let saved = std::mem::replace(&mut self.scopes, vec![scope]);
        let result = self.block(&f.block);
        self.scopes = saved;
        self.calls.pop();
        result
    }

    fn lookup(&self, name: &str) -> Option<&Binding<'g>> {
        self.scopes
            .iter()
            .rev()
            .flat_map(|s| s.iter().rev())
            .find(|b| b.name == name)
    }

    fn lookup_mut(&mut self, name: &str) -> Option<&mut Binding<'g>> {
        self.scopes
            .iter_mut()
            .rev()
            .flat_map(|s| s.iter_mut().rev())
            .find(|b| b.name == name)
    }

    fn bind(&mut self, name: String, val: Val<'g>, mutable: bool) {
        if let Some(scope) = self.scopes.last_mut() {
            scope.push(Binding {
                name,
                val,
                mutable,
                input: false,
            });
        }
    }

    fn block(&mut self, block: &Block) -> syn::Result<Val<'g>> {
        self.scopes.push(Vec::new());
        let result = self.statements(&block.stmts);
        self.scopes.pop();
        result
    }

    fn statements(&mut self, stmts: &[Stmt]) -> syn::Result<Val<'g>> {
        let mut value = Val::Unit;
        for (k, stmt) in stmts.iter().enumerate() {
            let last = k + 1 == stmts.len();
            match stmt {
                Stmt::Local(local) => self.local(local)?,
                // an empty statement (`;;`), as rustc accepts it (found by the fuzzing: its
                // "not supported" error had no token to be spanned on)
                Stmt::Expr(syn::Expr::Verbatim(v), Some(_)) if v.is_empty() => {}
                Stmt::Expr(e, semi) => {
                    let v = self.statement_expr(e)?;
                    if last && semi.is_none() {
                        value = v;
                    }
                }
                Stmt::Item(item) => {
                    return err(
                        item,
                        "items inside a model body are not supported: declare fns and consts in the model's module",
                    );
                }
                Stmt::Macro(m) => {
                    return err(
                        &m.mac,
                        "macros are not supported in a model body: write the expression",
                    );
                }
            }
        }
        Ok(value)
    }

    fn local(&mut self, local: &syn::Local) -> syn::Result<()> {
        let Some(init) = &local.init else {
            return err(local, "a `let` needs a value here: `let a = ...;`");
        };
        if let Some((else_token, _)) = &init.diverge {
            return err(else_token, "`let .. else` is not supported in a model body");
        }
        let val = self.expr(&init.expr)?;
        self.bind_pattern(&local.pat, val)
    }

    fn bind_pattern(&mut self, pat: &Pat, val: Val<'g>) -> syn::Result<()> {
        match pat {
            Pat::Ident(p) => {
                if p.by_ref.is_some() || p.subpat.is_some() {
                    return err(p, "bind a plain name: `let a = ...` or `let mut a = ...`");
                }
                self.bind(p.ident.to_string(), val, p.mutability.is_some());
                Ok(())
            }
            Pat::Type(t) => {
                self.check_type(&t.ty, &val)?;
                self.bind_pattern(&t.pat, val)
            }
            Pat::Wild(_) => Ok(()),
            Pat::Tuple(t) => {
                let Val::Tup(items) = val else {
                    return err(
                        t,
                        format!("this pattern is a tuple, the value is {}", val.kind()),
                    );
                };
                if items.len() != t.elems.len() {
                    return err(t, format!("the value is a tuple of {} items", items.len()));
                }
                for (p, v) in t.elems.iter().zip(items) {
                    self.bind_pattern(p, v)?;
                }
                Ok(())
            }
            other => err(other, "a `let` binds a name, a tuple of names or `_`"),
        }
    }

    /// `f64`, `usize`, `[f64; N]` annotations are checked against the value.
    fn check_type(&self, ty: &syn::Type, val: &Val<'g>) -> syn::Result<()> {
        let ok = match (ty, val) {
            (syn::Type::Array(a), Val::Arr(items)) => {
                array_len(self.model, &a.len) == Some(items.len())
            }
            (syn::Type::Reference(r), v) => return self.check_type(&r.elem, v),
            (ty, v) => match (type_name(ty).as_deref(), v) {
                (Some("f64"), Val::F(_)) | (Some("usize" | "i32" | "i64"), Val::I(_)) => true,
                (Some(name), Val::Rec(n, _)) => name == n,
                _ => false,
            },
        };
        if ok {
            Ok(())
        } else {
            err(
                ty,
                format!(
                    "this type does not match the value, which is {}",
                    val.kind()
                ),
            )
        }
    }

    /// An expression in statement position: assignments and loops are allowed here.
    fn statement_expr(&mut self, e: &syn::Expr) -> syn::Result<Val<'g>> {
        match e {
            syn::Expr::Assign(a) => {
                let v = self.expr(&a.right)?;
                self.assign(&a.left, v)?;
                Ok(Val::Unit)
            }
            syn::Expr::Binary(b) if compound(&b.op).is_some() => {
                let current = self.expr(&b.left)?;
                let rhs = self.expr(&b.right)?;
                let Some(op) = compound(&b.op) else {
                    return Ok(Val::Unit);
                };
                let v = self.arith(op, current, rhs, &b.left, &b.right, &b.op)?;
                self.assign(&b.left, v)?;
                Ok(Val::Unit)
            }
            syn::Expr::ForLoop(f) => {
                self.for_loop(f)?;
                Ok(Val::Unit)
            }
            _ => self.expr(e),
        }
    }

    fn for_loop(&mut self, f: &syn::ExprForLoop) -> syn::Result<()> {
        let Pat::Ident(var) = &*f.pat else {
            return err(&f.pat, "a loop variable is a plain name: `for i in 0..N`");
        };
        let syn::Expr::Range(r) = &*f.expr else {
            return err(
                &f.expr,
                "a loop runs over a range with constant bounds: `for i in 0..N`",
            );
        };
        let bound = |this: &mut Self, e: &Option<Box<syn::Expr>>| -> syn::Result<i64> {
            let Some(e) = e else {
                return err(r, "a loop range needs both bounds: `0..N`");
            };
            match this.expr(e) {
                Ok(Val::I(i)) => Ok(i),
                _ => err(
                    e,
                    "a loop bound must be a constant integer (a literal, a usize const of the model, or an outer loop variable)",
                ),
            }
        };
        let start = bound(self, &r.start)?;
        let mut end = bound(self, &r.end)?;
        if matches!(r.limits, syn::RangeLimits::Closed(_)) {
            end += 1;
        }
        self.iterations += (end - start).max(0);
        if self.iterations > MAX_ITERATIONS {
            return err(
                r,
                format!(
                    "more than {MAX_ITERATIONS} loop iterations in one model: the unrolled code would take too long to compile"
                ),
            );
        }
        for i in start..end {
            self.scopes.push(vec![Binding {
                name: var.ident.to_string(),
                val: Val::I(i),
                mutable: false,
                input: false,
            }]);
            let v = self.block(&f.body);
            self.scopes.pop();
            if let Val::Unit = v? {
            } else {
                return err(
                    &f.body,
                    "a loop body has no value: end its last statement with `;`",
                );
            }
        }
        Ok(())
    }

    /// `place = v` for a place `a`, `a[i]`, `a.f`, `a[i].f[j]`, ... of a `let mut` binding.
    fn assign(&mut self, place: &syn::Expr, v: Val<'g>) -> syn::Result<()> {
        enum Step {
            Index(usize),
            Field(String),
        }
        let mut steps = Vec::new();
        let mut cur = place;
        let root = loop {
            match cur {
                syn::Expr::Path(p) if p.path.get_ident().is_some() => {
                    break p.path.get_ident().cloned();
                }
                syn::Expr::Index(i) => {
                    let k = self.index(&i.index)?;
                    steps.push((Step::Index(k), &*i.index));
                    cur = &i.expr;
                }
                syn::Expr::Field(f) => {
                    let syn::Member::Named(n) = &f.member else {
                        return err(
                            &f.member,
                            "tuple fields are not supported: bind the tuple with `let (a, b) = ..`",
                        );
                    };
                    steps.push((Step::Field(n.to_string()), &*f.base));
                    cur = &f.base;
                }
                syn::Expr::Paren(p) => cur = &p.expr,
                _ => break None,
            }
        };
        let Some(root) = root else {
            return err(
                place,
                "you can assign to a `let mut` variable, an element `a[i]` or a field `s.f` of one",
            );
        };
        let name = root.to_string();
        let Some(b) = self.lookup_mut(&name) else {
            return err(
                &root,
                format!("unknown variable `{name}`: declare it first with `let mut {name} = ...;`"),
            );
        };
        if b.input {
            return err(
                &root,
                format!(
                    "`{name}` is an input of the function and cannot be assigned: bind a new value with `let`"
                ),
            );
        }
        if !b.mutable {
            return err(
                &root,
                format!("`{name}` is not mutable: declare it with `let mut {name} = ...;`"),
            );
        }
        let mut target = &mut b.val;
        for (step, at) in steps.iter().rev() {
            target = match (step, target) {
                (Step::Index(k), Val::Arr(items)) => match items.get_mut(*k) {
                    Some(t) => t,
                    None => return err(at, "index out of bounds"),
                },
                (Step::Field(f), Val::Rec(_, fields)) => {
                    match fields.iter_mut().find(|(n, _)| n == f) {
                        Some((_, t)) => t,
                        None => return err(place, format!("no field `{f}` here")),
                    }
                }
                _ => {
                    return err(
                        place,
                        "this place is not an array element or a struct field",
                    );
                }
            };
        }
        if std::mem::discriminant(target) != std::mem::discriminant(&v) {
            return err(
                place,
                format!(
                    "this holds {}, the value assigned is {}",
                    target.kind(),
                    v.kind()
                ),
            );
        }
        *target = v;
        Ok(())
    }

    fn index(&mut self, e: &syn::Expr) -> syn::Result<usize> {
        match self.expr(e)? {
            Val::I(i) if i >= 0 => Ok(i as usize),
            Val::I(_) => err(e, "an index is not negative"),
            _ => err(
                e,
                "an index must be a constant integer: a literal, a usize const or a `for` loop variable",
            ),
        }
    }

    fn scalar(&self, v: Val<'g>, at: &syn::Expr) -> syn::Result<Expr<'g>> {
        match v {
            Val::F(e) => Ok(e),
            Val::I(_) if is_int_literal(at) => err(at, INT_IN_F64),
            Val::I(_) => err(
                at,
                "this is an integer where an f64 is needed: convert it with `as f64`",
            ),
            other => err(
                at,
                format!("an f64 is needed here, this is {}", other.kind()),
            ),
        }
    }

    fn arith(
        &mut self,
        op: Arith,
        a: Val<'g>,
        b: Val<'g>,
        ea: &syn::Expr,
        eb: &syn::Expr,
        at: &BinOp,
    ) -> syn::Result<Val<'g>> {
        if let (Val::I(x), Val::I(y)) = (&a, &b) {
            let r = match op {
                Arith::Add => x.checked_add(*y),
                Arith::Sub => x.checked_sub(*y),
                Arith::Mul => x.checked_mul(*y),
                Arith::Div => x.checked_div(*y),
            };
            return match r {
                Some(r) => Ok(Val::I(r)),
                None => err(at, "this integer operation overflows or divides by zero"),
            };
        }
        let (x, y) = (self.scalar(a, ea)?, self.scalar(b, eb)?);
        Ok(Val::F(match op {
            Arith::Add => x + y,
            Arith::Sub => x - y,
            Arith::Mul => x * y,
            Arith::Div => x / y,
        }))
    }

    pub(crate) fn expr(&mut self, e: &syn::Expr) -> syn::Result<Val<'g>> {
        match e {
            syn::Expr::Lit(l) => match &l.lit {
                Lit::Float(f) => Ok(Val::F(self.g.constant(f.base10_parse()?))),
                Lit::Int(i) => Ok(Val::I(i.base10_parse()?)),
                other => err(other, "only number literals are allowed in a model body"),
            },
            syn::Expr::Path(p) => self.path(p),
            syn::Expr::Paren(p) => self.expr(&p.expr),
            syn::Expr::Group(g) => self.expr(&g.expr),
            syn::Expr::Unary(u) => {
                let v = self.expr(&u.expr)?;
                match (&u.op, v) {
                    (UnOp::Neg(_), Val::I(i)) => Ok(Val::I(-i)),
                    (UnOp::Neg(_), v) => Ok(Val::F(-self.scalar(v, &u.expr)?)),
                    (UnOp::Deref(_), v) => Ok(v),
                    (op, _) => err(
                        op,
                        "only `-` (and `*` on a reference) are allowed as unary operators",
                    ),
                }
            }
            syn::Expr::Reference(r) => {
                if r.mutability.is_some() {
                    return err(r, "`&mut` is not allowed in a model body");
                }
                self.expr(&r.expr)
            }
            syn::Expr::Binary(b) => self.binary(b),
            syn::Expr::Field(f) => {
                let base = self.expr(&f.base)?;
                let syn::Member::Named(n) = &f.member else {
                    return err(
                        &f.member,
                        "tuple fields are not supported: bind the tuple with `let (a, b) = ..`",
                    );
                };
                match base {
                    Val::Rec(ty, fields) => {
                        let found = fields
                            .iter()
                            .find(|(name, _)| n == name)
                            .map(|(_, v)| v.clone());
                        found.map_or_else(
                            || {
                                let names: Vec<&str> =
                                    fields.iter().map(|(n, _)| n.as_str()).collect();
                                err(
                                    n,
                                    format!(
                                        "`{ty}` has no field `{n}`; its fields are {}",
                                        names.join(", ")
                                    ),
                                )
                            },
                            Ok,
                        )
                    }
                    other => err(
                        &f.base,
                        format!("field access needs a struct, this is {}", other.kind()),
                    ),
                }
            }
            syn::Expr::Index(i) => {
                let base = self.expr(&i.expr)?;
                let k = self.index(&i.index)?;
                match base {
                    Val::Arr(items) => {
                        let n = items.len();
                        items.into_iter().nth(k).map_or_else(
                            || {
                                err(
                                    &i.index,
                                    format!(
                                        "index {k} is out of bounds for an array of length {n}"
                                    ),
                                )
                            },
                            Ok,
                        )
                    }
                    other => err(
                        &i.expr,
                        format!("indexing needs an array, this is {}", other.kind()),
                    ),
                }
            }
            syn::Expr::MethodCall(m) => self.method(m),
            syn::Expr::Call(c) => self.call_expr(c),
            syn::Expr::Struct(s) => self.struct_literal(s),
            syn::Expr::Array(a) => {
                let items = a
                    .elems
                    .iter()
                    .map(|e| self.expr(e))
                    .collect::<syn::Result<Vec<_>>>()?;
                Ok(Val::Arr(items))
            }
            syn::Expr::Repeat(r) => {
                let v = self.expr(&r.expr)?;
                let Val::I(n) = self.expr(&r.len)? else {
                    return err(
                        &r.len,
                        "an array length is an integer literal or a usize const",
                    );
                };
                Ok(Val::Arr(vec![v; n.max(0) as usize]))
            }
            syn::Expr::Tuple(t) => {
                let items = t
                    .elems
                    .iter()
                    .map(|e| self.expr(e))
                    .collect::<syn::Result<Vec<_>>>()?;
                Ok(Val::Tup(items))
            }
            syn::Expr::Block(b) => {
                if b.label.is_some() {
                    return err(b, "labelled blocks are not supported");
                }
                self.block(&b.block)
            }
            syn::Expr::If(i) => self.if_else(i),
            syn::Expr::Cast(c) => {
                let v = self.expr(&c.expr)?;
                match (type_name(&c.ty).as_deref(), v) {
                    (Some("f64"), Val::I(i)) => Ok(Val::F(self.g.constant(i as f64))),
                    (Some("f64"), Val::F(x)) => Ok(Val::F(x)),
                    _ => err(c, "the only cast allowed is an integer `as f64`"),
                }
            }
            syn::Expr::Return(r) => {
                err(r, "`return` is not supported: end the body with its value")
            }
            syn::Expr::Assign(a) => err(a, "an assignment is a statement: end it with `;`"),
            syn::Expr::ForLoop(f) => err(
                f.for_token,
                "a `for` loop is a statement: end it with `;` or put it before the value",
            ),
            syn::Expr::Match(m) => err(
                m.match_token,
                "`match` is not supported in a model body: use `if`/`else` on a comparison",
            ),
            syn::Expr::Closure(c) => err(
                c,
                "closures are not supported in a model body: declare a helper fn in the model",
            ),
            syn::Expr::Macro(m) => err(
                &m.mac,
                "macros are not supported in a model body: write the expression",
            ),
            syn::Expr::While(w) => err(
                w.while_token,
                "`while` loops are not supported: write `for i in 0..N` with constant bounds",
            ),
            syn::Expr::Loop(l) => err(
                l.loop_token,
                "`loop` is not supported: write `for i in 0..N` with constant bounds",
            ),
            other => err(
                other,
                "this expression is not supported in a model body; the subset is arithmetic, f64 methods, field access, arrays and indexing, struct literals, calls of the model's fns, `if`/`else` on comparisons and `for` loops with constant bounds",
            ),
        }
    }

    fn path(&mut self, p: &syn::ExprPath) -> syn::Result<Val<'g>> {
        if let Some(ident) = p.path.get_ident() {
            let name = ident.to_string();
            if let Some(b) = self.lookup(&name) {
                return Ok(b.val.clone());
            }
            return match self.model.constant(&name) {
                Some(ConstValue::F64(v)) => Ok(Val::F(self.g.constant(*v))),
                Some(ConstValue::Usize(v)) => Ok(Val::I(*v)),
                None if name == crate::parse::DT && self.model.dt().is_some() => err(
                    ident,
                    "`DT` is the step `dt`, which names a const the macro cannot see, so a body cannot fold it: give `dt` a value the macro can evaluate (float literals, the model's f64 consts, `std::f64::consts::*`), or read another const",
                ),
                None => err(
                    ident,
                    format!(
                        "unknown identifier `{name}`: a model body can use its arguments, `let` bindings, loop variables and consts of the model"
                    ),
                ),
            };
        }
        if let Some(v) = std_f64_constant(&p.path) {
            return Ok(Val::F(self.g.constant(v)));
        }
        err(
            p,
            "unknown path: a model body can name its arguments, `let` bindings, consts of the model and `std::f64::consts::*`",
        )
    }

    fn binary(&mut self, b: &syn::ExprBinary) -> syn::Result<Val<'g>> {
        let op = match b.op {
            BinOp::Add(_) => Arith::Add,
            BinOp::Sub(_) => Arith::Sub,
            BinOp::Mul(_) => Arith::Mul,
            BinOp::Div(_) => Arith::Div,
            BinOp::Lt(_)
            | BinOp::Le(_)
            | BinOp::Gt(_)
            | BinOp::Ge(_)
            | BinOp::Eq(_)
            | BinOp::Ne(_) => {
                return err(
                    b,
                    "a comparison is allowed only as the condition of an `if`/`else`",
                );
            }
            _ if compound(&b.op).is_some() => {
                return err(b, "a compound assignment is a statement: end it with `;`");
            }
            op => {
                return err(
                    op,
                    "this operator is not supported: the operators are + - * / and comparisons in `if` conditions",
                );
            }
        };
        let l = self.expr(&b.left)?;
        let r = self.expr(&b.right)?;
        self.arith(op, l, r, &b.left, &b.right, &b.op)
    }

    fn method(&mut self, m: &syn::ExprMethodCall) -> syn::Result<Val<'g>> {
        let recv = self.expr(&m.receiver)?;
        let args: Vec<&syn::Expr> = m.args.iter().collect();
        self.math(&m.method, &m.receiver, recv, &args, m)
    }

    /// `x.name(args)` on an f64 `x`.
    fn math(
        &mut self,
        method: &syn::Ident,
        recv_expr: &syn::Expr,
        recv: Val<'g>,
        args: &[&syn::Expr],
        at: &dyn quote::ToTokens,
    ) -> syn::Result<Val<'g>> {
        let name = method.to_string();
        let Some(arity) = method_arity(&name) else {
            return err(
                method,
                format!(
                    "`{name}` is not a supported f64 method; the methods are {}",
                    METHODS.iter().map(|m| m.0).collect::<Vec<_>>().join(", ")
                ),
            );
        };
        if args.len() != arity {
            return err(
                at,
                format!(
                    "`{name}` takes {arity} argument{}, found {}",
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
            );
        }
        let x = self.scalar(recv, recv_expr)?;
        if name == "powi" {
            return match self.expr(args[0])? {
                Val::I(n) => match i32::try_from(n) {
                    Ok(n) => Ok(Val::F(x.powi(n))),
                    Err(_) => err(args[0], "this exponent does not fit in an i32"),
                },
                _ => err(
                    args[0],
                    "`powi` takes an integer exponent such as `2`; use `powf` for an f64 exponent",
                ),
            };
        }
        let mut ys = Vec::new();
        for a in args {
            let v = self.expr(a)?;
            ys.push(self.scalar(v, a)?);
        }
        let g = self.g;
        let one_minus_sq = |x: Expr<'g>| (1.0 - x.powi(2)).sqrt();
        Ok(match name.as_str() {
            "sin" => Val::F(x.sin()),
            "cos" => Val::F(x.cos()),
            "tan" => Val::F(x.tan()),
            "tanh" => Val::F(x.tanh()),
            "exp" => Val::F(x.exp()),
            "ln" => Val::F(x.ln()),
            "log10" => Val::F(x.ln() / std::f64::consts::LN_10),
            "log2" => Val::F(x.ln() / std::f64::consts::LN_2),
            "sqrt" => Val::F(x.sqrt()),
            "abs" => Val::F(x.abs()),
            "recip" => Val::F(1.0 / x),
            "sinh" => Val::F((x.exp() - (-x).exp()) / 2.0),
            "cosh" => Val::F((x.exp() + (-x).exp()) / 2.0),
            "atan" => Val::F(x.atan2(g.constant(1.0))),
            "asin" => Val::F(x.atan2(one_minus_sq(x))),
            "acos" => Val::F(one_minus_sq(x).atan2(x)),
            "sin_cos" => Val::Tup(vec![Val::F(x.sin()), Val::F(x.cos())]),
            "powf" => Val::F(x.powf(ys[0])),
            "atan2" => Val::F(x.atan2(ys[0])),
            "min" => Val::F(x.min(ys[0])),
            "max" => Val::F(x.max(ys[0])),
            "hypot" => Val::F((x.powi(2) + ys[0].powi(2)).sqrt()),
            "mul_add" => Val::F(x * ys[0] + ys[1]),
            _ => return err(method, format!("`{name}` is not a supported f64 method")),
        })
    }

    fn call_expr(&mut self, c: &syn::ExprCall) -> syn::Result<Val<'g>> {
        let syn::Expr::Path(p) = &*c.func else {
            return err(
                &c.func,
                "call a fn of the model by its name: `helper(a, b)`",
            );
        };
        let args: Vec<&syn::Expr> = c.args.iter().collect();
        let segs: Vec<String> = p
            .path
            .segments
            .iter()
            .map(|s| s.ident.to_string())
            .collect();
        // `f64::sin(x)` is `x.sin()`.
        if segs.len() == 2 && segs[0] == "f64" {
            let Some((first, rest)) = args.split_first() else {
                return err(
                    c,
                    format!(
                        "`f64::{}` needs its receiver as the first argument",
                        segs[1]
                    ),
                );
            };
            let recv = self.expr(first)?;
            let method = &p.path.segments[1].ident;
            return self.math(method, first, recv, rest, c);
        }
        let Some(ident) = p.path.get_ident() else {
            return err(
                p,
                "only fns of this model can be called: declare the function in the model's module",
            );
        };
        let name = ident.to_string();
        if let Some(robot) = &self.model.robot
            && let Some(f) = crate::robot::RobotFn::named(&name)
        {
            return crate::robot::call(self, robot, f, c);
        }
        let Some(f) = self.model.fn_named(&name) else {
            return err(
                ident,
                format!(
                    "`{name}` is not a fn of this model: call a fn declared in the model's module, or an f64 method such as `x.sin()`"
                ),
            );
        };
        if self.calls.contains(&name) {
            return err(
                ident,
                format!(
                    "recursion is not allowed: `{name}` is called while it runs (a model body is unrolled at compile time; use a `for` loop with constant bounds)"
                ),
            );
        }
        if f.sig.inputs.len() != args.len() {
            return err(
                c,
                format!(
                    "`{name}` takes {} argument{}, found {}",
                    f.sig.inputs.len(),
                    if f.sig.inputs.len() == 1 { "" } else { "s" },
                    args.len()
                ),
            );
        }
        let mut vals = Vec::new();
        for (a, param) in args.iter().zip(&f.sig.inputs) {
            let v = self.expr(a)?;
            if let syn::FnArg::Typed(t) = param
                && self.check_type(&t.ty, &v).is_err()
            {
                let ty = &t.ty;
                return err(
                    a,
                    format!(
                        "`{name}` expects `{}` here; this is {}",
                        quote::quote!(#ty),
                        v.kind()
                    ),
                );
            }
            vals.push(v);
        }
        let f = f.clone();
        self.call(&f, vals)
    }

    fn struct_literal(&mut self, s: &syn::ExprStruct) -> syn::Result<Val<'g>> {
        let Some(ident) = s.path.get_ident() else {
            return err(&s.path, "a struct literal names a struct of the model");
        };
        let name = ident.to_string();
        let Some(decl) = self.model.struct_named(&name) else {
            return err(ident, format!("`{name}` is not a struct of this model"));
        };
        if let Some(rest) = &s.rest {
            return err(
                rest,
                "`..` is not supported in a struct literal: give every field",
            );
        }
        let role = decl.role;
        let what = |field: &str| match role {
            crate::parse::Role::State => format!("state `{field}`"),
            crate::parse::Role::Control => format!("control `{field}`"),
            _ => format!("field `{field}`"),
        };
        let mut fields = Vec::new();
        for fv in &s.fields {
            let syn::Member::Named(n) = &fv.member else {
                return err(&fv.member, "name the field");
            };
            if !decl.fields.iter().any(|f| n == &f.ident) {
                let names: Vec<String> = decl.fields.iter().map(|f| f.ident.to_string()).collect();
                return err(
                    n,
                    format!(
                        "`{n}` is not a field of `{name}`: declare it there, or use one of {}",
                        names.join(", ")
                    ),
                );
            }
            if fields.iter().any(|(f, _): &(String, _)| n == f) {
                return err(n, format!("field `{n}` is given twice"));
            }
            let v = self.expr(&fv.expr)?;
            fields.push((n.to_string(), (v, &fv.expr)));
        }
        let mut out = Vec::new();
        for f in &decl.fields {
            let fname = f.ident.to_string();
            let Some(pos) = fields.iter().position(|(n, _)| *n == fname) else {
                return err(
                    s,
                    format!(
                        "{} has no value: add `{fname}: <expr>` (for continuous dynamics, its derivative)",
                        what(&fname)
                    ),
                );
            };
            let (_, (v, at)) = fields.swap_remove(pos);
            let v = match (f.len, v) {
                (None, v) => Val::F(self.scalar(v, at)?),
                (Some(n), Val::Arr(items)) if items.len() == n => {
                    let items = items
                        .into_iter()
                        .map(|v| self.scalar(v, at).map(Val::F))
                        .collect::<syn::Result<_>>()?;
                    Val::Arr(items)
                }
                (Some(n), v) => {
                    return err(
                        at,
                        format!(
                            "`{fname}` holds an array of {n} f64 values, this is {}",
                            v.kind()
                        ),
                    );
                }
            };
            out.push((fname, v));
        }
        Ok(Val::Rec(name, out))
    }

    fn condition(&mut self, c: &syn::Expr) -> syn::Result<Result<Cond<'g>, bool>> {
        let c = strip_parens(c);
        let syn::Expr::Binary(b) = c else {
            return err(
                c,
                "an `if` condition is one comparison of two values: `a < b`, `a >= b`, ...",
            );
        };
        if matches!(b.op, BinOp::And(_) | BinOp::Or(_)) {
            return err(
                b.op,
                "`&&` and `||` are not supported in a condition: nest two `if`s, each on one comparison",
            );
        }
        let l = self.expr(&b.left)?;
        let r = self.expr(&b.right)?;
        if let (Val::I(x), Val::I(y)) = (&l, &r) {
            let holds = match b.op {
                BinOp::Lt(_) => x < y,
                BinOp::Le(_) => x <= y,
                BinOp::Gt(_) => x > y,
                BinOp::Ge(_) => x >= y,
                BinOp::Eq(_) => x == y,
                BinOp::Ne(_) => x != y,
                _ => {
                    return err(
                        b,
                        "an `if` condition is one comparison of two values: `a < b`, `a >= b`, ...",
                    );
                }
            };
            return Ok(Err(holds));
        }
        let (x, y) = (self.scalar(l, &b.left)?, self.scalar(r, &b.right)?);
        Ok(Ok(match b.op {
            BinOp::Lt(_) => x.lt(y),
            BinOp::Le(_) => x.le(y),
            BinOp::Gt(_) => x.gt(y),
            BinOp::Ge(_) => x.ge(y),
            BinOp::Eq(_) => x.eq_to(y),
            BinOp::Ne(_) => x.ne_to(y),
            _ => {
                return err(
                    b,
                    "an `if` condition is one comparison (`<`, `<=`, `>`, `>=`, `==`, `!=`); `&&` and `||` are not supported, nest the `if`s",
                );
            }
        }))
    }

    fn if_else(&mut self, i: &syn::ExprIf) -> syn::Result<Val<'g>> {
        let cond = self.condition(&i.cond)?;
        let else_expr = i.else_branch.as_ref().map(|(_, e)| &**e);
        match cond {
            Err(true) => self.block(&i.then_branch),
            Err(false) => match else_expr {
                Some(e) => self.expr(e),
                None => Ok(Val::Unit),
            },
            Ok(cond) => {
                let before = self.snapshot();
                let then = self.block(&i.then_branch)?;
                let after_then = self.snapshot();
                self.restore(before);
                let otherwise = match else_expr {
                    Some(e) => self.expr(e)?,
                    None => Val::Unit,
                };
                let after_else = self.snapshot();
                // Every variable a branch assigned becomes a select of the two.
                let mut merged = Vec::new();
                for (a, b) in after_then.into_iter().zip(after_else) {
                    merged.push(self.select(cond, a, b, i)?);
                }
                self.restore(merged);
                self.select(cond, then, otherwise, i)
            }
        }
    }

    fn snapshot(&self) -> Vec<Val<'g>> {
        self.scopes
            .iter()
            .flatten()
            .map(|b| b.val.clone())
            .collect()
    }

    fn restore(&mut self, vals: Vec<Val<'g>>) {
        for (b, v) in self.scopes.iter_mut().flatten().zip(vals) {
            b.val = v;
        }
    }

    fn select(
        &self,
        cond: Cond<'g>,
        a: Val<'g>,
        b: Val<'g>,
        at: &syn::ExprIf,
    ) -> syn::Result<Val<'g>> {
        if a == b {
            return Ok(a);
        }
        match (a, b) {
            (Val::F(x), Val::F(y)) => Ok(Val::F(cond.select(x, y))),
            (Val::Arr(x), Val::Arr(y)) if x.len() == y.len() => Ok(Val::Arr(
                x.into_iter()
                    .zip(y)
                    .map(|(x, y)| self.select(cond, x, y, at))
                    .collect::<syn::Result<_>>()?,
            )),
            (Val::Tup(x), Val::Tup(y)) if x.len() == y.len() => Ok(Val::Tup(
                x.into_iter()
                    .zip(y)
                    .map(|(x, y)| self.select(cond, x, y, at))
                    .collect::<syn::Result<_>>()?,
            )),
            (Val::Rec(n, x), Val::Rec(m, y)) if n == m => Ok(Val::Rec(
                n,
                x.into_iter()
                    .zip(y)
                    .map(|((f, x), (_, y))| Ok((f, self.select(cond, x, y, at)?)))
                    .collect::<syn::Result<_>>()?,
            )),
            (Val::Unit, _) | (_, Val::Unit) => err(
                at,
                "an `if` used as a value needs an `else` branch of the same kind",
            ),
            (a, b) => err(
                at,
                format!(
                    "the branches of this `if` give different kinds of value: {} and {}",
                    a.kind(),
                    b.kind()
                ),
            ),
        }
    }
}

#[derive(Clone, Copy)]
enum Arith {
    Add,
    Sub,
    Mul,
    Div,
}

fn compound(op: &BinOp) -> Option<Arith> {
    match op {
        BinOp::AddAssign(_) => Some(Arith::Add),
        BinOp::SubAssign(_) => Some(Arith::Sub),
        BinOp::MulAssign(_) => Some(Arith::Mul),
        BinOp::DivAssign(_) => Some(Arith::Div),
        _ => None,
    }
}

fn strip_parens(e: &syn::Expr) -> &syn::Expr {
    match e {
        syn::Expr::Paren(p) => strip_parens(&p.expr),
        e => e,
    }
}

fn is_int_literal(e: &syn::Expr) -> bool {
    match strip_parens(e) {
        syn::Expr::Lit(l) => matches!(l.lit, Lit::Int(_)),
        syn::Expr::Unary(u) => is_int_literal(&u.expr),
        _ => false,
    }
}

/// The f64 methods of the subset with their argument counts (the engine's operations, and
/// a few written through them).
pub(crate) const METHODS: &[(&str, usize)] = &[
    ("sin", 0),
    ("cos", 0),
    ("tan", 0),
    ("tanh", 0),
    ("sinh", 0),
    ("cosh", 0),
    ("asin", 0),
    ("acos", 0),
    ("atan", 0),
    ("exp", 0),
    ("ln", 0),
    ("log10", 0),
    ("log2", 0),
    ("sqrt", 0),
    ("abs", 0),
    ("recip", 0),
    ("sin_cos", 0),
    ("powi", 1),
    ("powf", 1),
    ("atan2", 1),
    ("min", 1),
    ("max", 1),
    ("hypot", 1),
    ("mul_add", 2),
];

fn method_arity(name: &str) -> Option<usize> {
    METHODS.iter().find(|m| m.0 == name).map(|m| m.1)
}

/// The value of `std::f64::consts::NAME` (or `core::`, or any path ending `f64::consts::NAME`).
pub(crate) fn std_f64_constant(path: &syn::Path) -> Option<f64> {
    let segs: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
    match segs.as_slice() {
        [.., f, consts, name] if f == "f64" && consts == "consts" => f64_constant(name),
        _ => None,
    }
}

fn f64_constant(name: &str) -> Option<f64> {
    use std::f64::consts::*;
    Some(match name {
        "PI" => PI,
        "TAU" => TAU,
        "E" => E,
        "FRAC_PI_2" => FRAC_PI_2,
        "FRAC_PI_3" => FRAC_PI_3,
        "FRAC_PI_4" => FRAC_PI_4,
        "FRAC_PI_6" => FRAC_PI_6,
        "FRAC_PI_8" => FRAC_PI_8,
        "FRAC_1_PI" => FRAC_1_PI,
        "FRAC_2_PI" => FRAC_2_PI,
        "SQRT_2" => SQRT_2,
        "FRAC_1_SQRT_2" => FRAC_1_SQRT_2,
        "LN_2" => LN_2,
        "LN_10" => LN_10,
        _ => return None,
    })
}
