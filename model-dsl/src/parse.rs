//! Parse and check: the inline module becomes a [`Model`] (its structs with their flattened
//! fields, its constants, the dynamics and cost functions, the helpers), and every declaration
//! the grammar does not allow is reported at its token. Bodies are checked later, when the
//! interpreter (`build.rs`) walks them.

use proc_macro2::Span;
use syn::spanned::Spanned;
use syn::{Attribute, Expr, FnArg, Item, ItemFn, ItemMod, ItemStruct, Lit, Type, UnOp};

use crate::errors::Errors;

/// Attribute names of the grammar, kept in one place.
pub(crate) mod kw {
    pub const STATE: &str = "state";
    pub const CONTROL: &str = "control";
    pub const PARAMS: &str = "params";
    pub const COST_INPUTS: &str = "cost_inputs";
    pub const DEFAULT: &str = "default";
    pub const DYNAMICS: &str = "dynamics";
    pub const STAGE_COST: &str = "stage_cost";
    pub const TERMINAL_COST: &str = "terminal_cost";
    pub const KINETIC_ENERGY: &str = "kinetic_energy";
    pub const POTENTIAL_ENERGY: &str = "potential_energy";
    pub const STAGE_CONSTRAINT: &str = "stage_constraint";
    pub const TERMINAL_CONSTRAINT: &str = "terminal_constraint";
    pub const STAGE_RESIDUAL: &str = "stage_residual";
    pub const TERMINAL_RESIDUAL: &str = "terminal_residual";
}

/// Names the expansion defines in the model's module; user items may not take them (`DT`
/// only where the model states a step).
const RESERVED: &[&str] = &["NX", "NU", "NP", "step", "kernels", "Model"];

/// The emitted const of the model's step.
pub(crate) const DT: &str = "DT";

/// What a struct declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    State,
    Control,
    Params,
    CostInputs,
}

impl Role {
    fn attr(self) -> &'static str {
        match self {
            Role::State => kw::STATE,
            Role::Control => kw::CONTROL,
            Role::Params => kw::PARAMS,
            Role::CostInputs => kw::COST_INPUTS,
        }
    }
}

/// One field of a declared struct: a scalar (`len == None`) or a fixed-size array.
pub(crate) struct Field {
    pub ident: syn::Ident,
    pub len: Option<usize>,
    /// Declared default, one value per flattened entry (zeros when none is declared).
    pub default: Vec<ConstF64>,
}

/// A struct of f64 fields with a role.
pub(crate) struct Struct {
    pub role: Role,
    pub item: ItemStruct,
    pub fields: Vec<Field>,
}

impl Struct {
    pub fn ident(&self) -> &syn::Ident {
        &self.item.ident
    }

    /// Number of f64 values.
    pub fn len(&self) -> usize {
        self.fields.iter().map(|f| f.len.unwrap_or(1)).sum()
    }

    /// Names of the flattened entries: `p`, `q[0]`, `q[1]`, ...
    pub fn names(&self) -> Vec<String> {
        let mut names = Vec::new();
        for f in &self.fields {
            match f.len {
                None => names.push(f.ident.to_string()),
                Some(n) => names.extend((0..n).map(|i| format!("{}[{i}]", f.ident))),
            }
        }
        names
    }
}

/// A compile-time constant: folded into the expressions.
pub(crate) enum ConstValue {
    F64(f64),
    Usize(i64),
}

pub(crate) struct Const {
    pub ident: syn::Ident,
    pub value: ConstValue,
}

/// How continuous dynamics become the discrete map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Integrator {
    Euler,
    SemiImplicitEuler,
    Rk4,
}

/// How the derivatives of continuous dynamics are obtained (`derivatives = ..`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Derivatives {
    /// Differentiate the unrolled integrator step symbolically.
    Unrolled,
    /// Generate the ODE's derivatives only and propagate sensitivities through the stages at
    /// run time (`costate::model::ode`).
    Stages,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Discretisation {
    Continuous {
        integrator: Integrator,
        /// `None`: chosen by the measured rule in `expand`.
        derivatives: Option<Derivatives>,
    },
    Discrete,
}

/// An f64 constant of the declaration (`dt`, a default): its value where the macro can fold
/// it, else `None` (it names a const the macro cannot see, such as `super::DT`), and the
/// expression as written, which is what the emitted code says (the compiler folds it to the
/// same IEEE value, and the consts it names are then used).
#[derive(Clone)]
pub(crate) struct ConstF64 {
    pub value: Option<f64>,
    pub expr: Expr,
}

pub(crate) struct Dynamics {
    pub kind: Discretisation,
    /// The step `dt` (continuous dynamics need one; discrete ones may state their sampling
    /// period), emitted as `DT`.
    pub dt: Option<ConstF64>,
    pub item: ItemFn,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CostKind {
    Stage,
    Terminal,
}

pub(crate) struct Cost {
    pub kind: CostKind,
    pub item: ItemFn,
    /// The `#[cost_inputs]` struct it reads, the `inputs` field of its type.
    pub inputs: Option<syn::Ident>,
    /// A cost declared by its residual (`#[stage_residual(..)]`): the body gives `r`, the
    /// cost is `0.5 r' W r`.
    pub residual: Option<Residual>,
}

/// The diagonal of a residual cost's weight `W`.
pub(crate) enum Weights {
    /// `weights = [1.0, 0.1, ..]`: float literals or f64 consts of the model, with the list's
    /// tokens for a length error.
    Fixed(Vec<f64>, proc_macro2::TokenStream),
    /// `weights = w`: the `[f64; N]` field `w` of the cost's #[cost_inputs] struct.
    Field(syn::Ident),
}

pub(crate) struct Residual {
    pub weights: Weights,
    /// `N` of the declared `-> [f64; N]` (0 when the return type is wrong: already reported).
    pub len: usize,
}

/// What a constraint row asks: `c_i = 0` or `c_i <= 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Row {
    Eq,
    Le,
}

/// The rows a constraint attribute declares: one kind for every row (`eq`, `le`), or one per
/// row (`kinds = [eq, le]`, with the list's tokens for a length error).
pub(crate) enum Rows {
    All(Row),
    Each(Vec<Row>, proc_macro2::TokenStream),
}

/// A `#[stage_constraint(..)]` or `#[terminal_constraint(..)]` fn returning `[f64; N]`.
pub(crate) struct Constraint {
    /// Stage `c(x, u)` or terminal `c_T(x)`: the arguments are those of the costs.
    pub kind: CostKind,
    pub item: ItemFn,
    /// The `#[cost_inputs]` struct it reads, the `inputs` field of its type.
    pub inputs: Option<syn::Ident>,
    pub rows: Rows,
    /// `N` of the declared `[f64; N]` (0 when the return type is wrong: already reported).
    pub len: usize,
}

impl Constraint {
    /// The kind of every row.
    pub fn kinds(&self) -> Vec<Row> {
        match &self.rows {
            Rows::All(r) => vec![*r; self.len],
            Rows::Each(rows, _) => rows.clone(),
        }
    }
}

/// A parsed model.
pub(crate) struct Model {
    /// The path of the runtime crate the emitted code names (`crate = ..`, else `::costate`).
    pub krate: syn::Path,
    pub module: ItemMod,
    pub structs: Vec<Struct>,
    pub consts: Vec<Const>,
    pub dynamics: Option<Dynamics>,
    pub costs: Vec<Cost>,
    pub constraints: Vec<Constraint>,
    pub helpers: Vec<ItemFn>,
    /// `use` items, passed through.
    pub uses: Vec<Item>,
    /// A `#[dynamics]` fn was declared, even if its attribute was wrong.
    pub dynamics_declared: bool,
    /// The control-affine system and value-function bases for `hjb` (`affine.rs`).
    pub affine: crate::affine::Affine,
    /// The energies of a model declared by its Lagrangian (`crate::lagrangian`).
    pub lagrangian: crate::lagrangian::Declaration,
    /// The robot of a model declared from its URDF (`crate::robot`).
    pub robot: Option<crate::robot::Robot>,
}

impl Model {
    pub fn by_role(&self, role: Role) -> Option<&Struct> {
        self.structs.iter().find(|s| s.role == role)
    }

    /// Whether the macro derives the state derivative (from the energies, or the robot's
    /// forward dynamics) from the dynamics fn, which then gives generalised forces: the model
    /// gets the plain `rate(x, u, p)` that its plain `step` integrates.
    pub fn derives_rate(&self) -> bool {
        self.lagrangian.is_lagrangian() || self.robot.is_some()
    }

    /// The step `dt` the dynamics declare, if any.
    pub fn dt(&self) -> Option<&ConstF64> {
        self.dynamics.as_ref().and_then(|d| d.dt.as_ref())
    }

    pub fn struct_named(&self, name: &str) -> Option<&Struct> {
        self.structs.iter().find(|s| s.ident() == name)
    }

    pub fn constant(&self, name: &str) -> Option<&ConstValue> {
        self.consts
            .iter()
            .find(|c| c.ident == name)
            .map(|c| &c.value)
    }

    pub fn helper(&self, name: &str) -> Option<&ItemFn> {
        self.helpers.iter().find(|f| f.sig.ident == name)
    }

    pub fn fn_named(&self, name: &str) -> Option<&ItemFn> {
        self.helper(name)
            .or_else(|| {
                self.dynamics
                    .as_ref()
                    .map(|d| &d.item)
                    .filter(|f| f.sig.ident == name)
            })
            .or_else(|| {
                self.costs
                    .iter()
                    .map(|c| &c.item)
                    .find(|f| f.sig.ident == name)
            })
            .or_else(|| {
                self.constraints
                    .iter()
                    .map(|c| &c.item)
                    .find(|f| f.sig.ident == name)
            })
    }
}

/// The single identifier of a path attribute (`#[state]`), if it is one of ours.
fn our_attr(attr: &Attribute) -> Option<String> {
    let name = attr.path().get_ident()?.to_string();
    [
        kw::STATE,
        kw::CONTROL,
        kw::PARAMS,
        kw::COST_INPUTS,
        kw::DEFAULT,
        kw::DYNAMICS,
        kw::STAGE_COST,
        kw::TERMINAL_COST,
        kw::KINETIC_ENERGY,
        kw::POTENTIAL_ENERGY,
        kw::STAGE_CONSTRAINT,
        kw::TERMINAL_CONSTRAINT,
        kw::STAGE_RESIDUAL,
        kw::TERMINAL_RESIDUAL,
    ]
    .contains(&name.as_str())
    .then(|| name.clone())
    .or_else(|| crate::affine::our_attr(&name))
}

/// Removes the grammar's attributes, so the items compile as plain Rust.
pub(crate) fn strip(attrs: &mut Vec<Attribute>) {
    attrs.retain(|a| our_attr(a).is_none());
}

/// The attribute's one option, `crate = path`: the runtime crate's path in the emitted code
/// (for a renamed dependency), `::costate` without it.
fn parse_options(attr: proc_macro2::TokenStream, errors: &mut Errors) -> syn::Path {
    let mut krate: Option<syn::Path> = None;
    let parser = syn::meta::parser(|meta| {
        if meta.path.is_ident("crate") && krate.is_some() {
            return Err(meta.error("`crate = ..` is given twice: name the runtime crate once"));
        }
        if !meta.path.is_ident("crate") {
            return Err(meta.error(
                "#[costate::model] takes one option, `crate = path` (the runtime crate's path where the dependency is renamed, e.g. `crate = ctl`); the dynamics and costs go inside the module",
            ));
        }
        match meta.value()?.parse::<Expr>()? {
            Expr::Path(p) if p.qself.is_none() && p.attrs.is_empty() => krate = Some(p.path),
            Expr::Lit(l) => {
                return crate::errors::err(
                    l,
                    "`crate = ..` takes the runtime crate's path, not a string: `crate = ctl`",
                );
            }
            other => {
                return crate::errors::err(
                    other,
                    "`crate = ..` takes the runtime crate's path, such as `ctl` or `::ctl`",
                );
            }
        }
        Ok(())
    });
    if let Err(e) = syn::parse::Parser::parse2(parser, attr) {
        errors.push(e);
    }
    krate.unwrap_or_else(|| syn::parse_quote!(::costate))
}

/// Parses the attribute's options and the module.
pub(crate) fn parse(
    attr: proc_macro2::TokenStream,
    item: proc_macro2::TokenStream,
    errors: &mut Errors,
) -> Option<Model> {
    let krate = parse_options(attr, errors);
    let mut module: ItemMod = match syn::parse2(item.clone()) {
        Ok(m) => m,
        Err(_) => {
            errors.push(syn::Error::new(
                first_span(&item),
                "#[costate::model] goes on an inline module: `pub mod name { ... }`",
            ));
            return None;
        }
    };
    if module.content.is_none() {
        errors.at(
            &module,
            "#[costate::model] needs an inline module with its items in braces, not `mod name;`",
        );
        return None;
    }
    // a `#[robot(urdf = ..)]` writes the declarations it stands for into the module
    let robot = crate::robot::prepare(&mut module, errors).ok()?;
    let Some((_, items)) = &module.content else {
        return None;
    };
    let mut model = Model {
        krate,
        module: module.clone(),
        structs: Vec::new(),
        consts: Vec::new(),
        dynamics: None,
        costs: Vec::new(),
        constraints: Vec::new(),
        helpers: Vec::new(),
        uses: Vec::new(),
        dynamics_declared: false,
        affine: Default::default(),
        lagrangian: crate::lagrangian::Declaration::default(),
        robot,
    };
    // Constants first: struct fields and loops may use them as lengths.
    for item in items {
        if let Item::Const(c) = item {
            parse_const(c, &mut model, errors);
        }
    }
    let mut names: Vec<syn::Ident> = model.consts.iter().map(|c| c.ident.clone()).collect();
    for item in items {
        let ident = match item {
            Item::Struct(s) => Some(&s.ident),
            Item::Fn(f) => Some(&f.sig.ident),
            _ => None,
        };
        if let Some(ident) = ident {
            if RESERVED.contains(&ident.to_string().as_str()) {
                errors.at(
                    ident,
                    format!("`{ident}` is defined by the macro in the model's module: choose another name"),
                );
            }
            if names.iter().any(|n| n == ident) {
                errors.at(
                    ident,
                    format!("`{ident}` is declared twice in this model: every name must be unique"),
                );
            }
            names.push(ident.clone());
        }
        match item {
            Item::Const(_) => {}
            Item::Struct(s) => parse_struct(s, &mut model, errors),
            Item::Fn(f) => parse_fn(f, &mut model, errors),
            Item::Use(_) => model.uses.push(item.clone()),
            other => errors.at(
                other,
                "a model holds only structs (#[state], #[control], #[params], #[cost_inputs]), consts, fns and `use` items",
            ),
        }
    }
    check_roles(&model, errors);
    check_generated_names(&model, items, errors);
    check_signatures(&mut model, errors);
    crate::affine::check(&mut model, errors);
    crate::lagrangian::check(&model, errors);
    Some(model)
}

/// The types the macro names after fns (`fn running` -> `Running`, for each cost, residual,
/// constraint and basis) and `DT` (where the model states a step) must not take a name the
/// module already has.
fn check_generated_names(model: &Model, items: &[Item], errors: &mut Errors) {
    let declared: Vec<&syn::Ident> = items
        .iter()
        .filter_map(|item| match item {
            Item::Struct(s) => Some(&s.ident),
            Item::Fn(f) => Some(&f.sig.ident),
            Item::Const(c) => Some(&c.ident),
            _ => None,
        })
        .collect();
    if model.dt().is_some() {
        for ident in declared.iter().filter(|i| **i == DT) {
            errors.at(
                ident,
                "the macro emits `DT`, the step `dt` of the dynamics attribute: remove this item and read `DT`",
            );
        }
    }
    let named_fns = (model.costs.iter().map(|c| &c.item))
        .chain(model.constraints.iter().map(|c| &c.item))
        .chain(model.affine.bases.iter().map(|b| &b.item));
    let mut generated: Vec<String> = Vec::new();
    for f in named_fns {
        let ty = camel(&f.sig.ident).to_string();
        let taken = declared.iter().any(|i| *i == ty.as_str())
            || RESERVED.contains(&ty.as_str())
            || ty == DT
            || generated.contains(&ty);
        if taken {
            errors.at(
                &f.sig.ident,
                format!("`{}` is implemented on the type `{ty}`, named after it, and that name is taken in this model: rename the fn or the other item", f.sig.ident),
            );
        }
        generated.push(ty);
    }
}

fn first_span(tokens: &proc_macro2::TokenStream) -> Span {
    tokens
        .clone()
        .into_iter()
        .next()
        .map_or_else(Span::call_site, |t| t.span())
}

fn check_roles(model: &Model, errors: &mut Errors) {
    let span = &model.module.ident;
    for role in [Role::State, Role::Control, Role::Params] {
        let all: Vec<&Struct> = model.structs.iter().filter(|s| s.role == role).collect();
        if let [_, second, ..] = all.as_slice() {
            errors.at(
                second.ident(),
                format!(
                    "a model has one #[{}] struct; this is the second",
                    role.attr()
                ),
            );
        }
    }
    if model.by_role(Role::State).is_none() {
        errors.at(
            span,
            "the model declares no state: add `#[state] pub struct State { pub x: f64, .. }`",
        );
    }
    let has_control = model.by_role(Role::Control).is_some();
    let needs_control = model.dynamics.is_some()
        || model.costs.iter().any(|c| c.kind == CostKind::Stage)
        || model.constraints.iter().any(|c| c.kind == CostKind::Stage);
    if !has_control && needs_control {
        errors.at(
            span,
            "the model declares no control: add `#[control] pub struct Control { pub u: f64 }`",
        );
    }
    if model.dynamics.is_none() && !model.dynamics_declared && !model.affine.is_empty() {
        for c in &model.constraints {
            errors.at(
                &c.item.sig.ident,
                "a constraint belongs to a trajectory problem: it needs the model's #[dynamics] fn (a control-affine model has none)",
            );
        }
    }
    if model.dynamics.is_none() && !model.dynamics_declared && model.affine.is_empty() {
        errors.at(
            span,
            "the model has no dynamics: add a `#[dynamics(continuous, integrator = rk4, dt = 0.05)]` or `#[dynamics(discrete)]` fn",
        );
    }
}

fn parse_const(c: &syn::ItemConst, model: &mut Model, errors: &mut Errors) {
    let value = match type_name(&c.ty).as_deref() {
        Some("f64") => match const_f64(model, &c.expr) {
            Ok(Some(v)) => ConstValue::F64(v),
            Ok(None) => {
                return errors.at(
                    &c.expr,
                    "an f64 const of a model is folded into the expressions, so the macro needs its value: build it from float literals, the model's earlier f64 consts, `std::f64::consts::*` and `+ - * /` (a const from outside the model may give `dt = ..` or a default)",
                );
            }
            Err(e) => return errors.push(e),
        },
        Some("usize") => match literal(&c.expr) {
            Some(Lit::Int(i)) if matches!(&*c.expr, Expr::Lit(_)) => {
                match i.base10_parse::<i64>() {
                    Ok(v) => ConstValue::Usize(v),
                    Err(e) => return errors.push(e),
                }
            }
            _ => {
                return errors.at(
                    &c.expr,
                    "a usize const of a model is an integer literal such as `3`",
                );
            }
        },
        _ => {
            return errors.at(
                &c.ty,
                "a const of a model is `f64` (folded into the expressions) or `usize` (a length or loop bound)",
            );
        }
    };
    model.consts.push(Const {
        ident: c.ident.clone(),
        value,
    });
}

/// The literal of `e` or of `-e`.
fn literal(e: &Expr) -> Option<&Lit> {
    match e {
        Expr::Lit(l) => Some(&l.lit),
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => literal(&u.expr),
        Expr::Paren(p) => literal(&p.expr),
        _ => None,
    }
}

const INT_IN_F64: &str =
    "integer literal where an f64 is needed: write it with a decimal point, e.g. `2.0`";

/// The value of an f64 constant expression (a step, a default, a weight, an f64 const of the
/// model): float literals, the model's f64 consts, `std::f64::consts::*` (or `core::`), an
/// integer literal or usize const `as f64`, unary `-`, `+ - * /` and parentheses, folded as
/// the compiler folds them (IEEE arithmetic). `Ok(None)` where it names a const the macro
/// cannot see (`super::STEP`, an imported one): the compiler evaluates it then. Anything
/// else is an error at its token.
pub(crate) fn const_f64(model: &Model, e: &Expr) -> syn::Result<Option<f64>> {
    const NOT_CONST: &str = "not a constant expression: an f64 constant here is made of float literals, f64 consts (the model's or any in scope), `std::f64::consts::*`, `N as f64` and `+ - * /`";
    match e {
        Expr::Lit(l) => match &l.lit {
            Lit::Float(f) => f.base10_parse().map(Some),
            Lit::Int(_) => crate::errors::err(e, INT_IN_F64),
            _ => crate::errors::err(e, NOT_CONST),
        },
        Expr::Paren(p) => const_f64(model, &p.expr),
        Expr::Group(g) => const_f64(model, &g.expr),
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => {
            Ok(const_f64(model, &u.expr)?.map(|v| -v))
        }
        Expr::Binary(b) => {
            let op: fn(f64, f64) -> f64 = match b.op {
                syn::BinOp::Add(_) => |a, b| a + b,
                syn::BinOp::Sub(_) => |a, b| a - b,
                syn::BinOp::Mul(_) => |a, b| a * b,
                syn::BinOp::Div(_) => |a, b| a / b,
                _ => return crate::errors::err(b.op, NOT_CONST),
            };
            let (l, r) = (const_f64(model, &b.left)?, const_f64(model, &b.right)?);
            Ok(l.zip(r).map(|(l, r)| op(l, r)))
        }
        Expr::Cast(c) if type_name(&c.ty).as_deref() == Some("f64") => match &*c.expr {
            Expr::Lit(syn::ExprLit {
                lit: Lit::Int(i), ..
            }) => Ok(Some(i.base10_parse::<u64>()? as f64)),
            Expr::Path(p) => match p
                .path
                .get_ident()
                .and_then(|i| model.constant(&i.to_string()))
            {
                Some(ConstValue::Usize(n)) => Ok(Some(*n as f64)),
                _ => Ok(None),
            },
            other => crate::errors::err(other, NOT_CONST),
        },
        Expr::Path(p) if p.qself.is_none() => {
            if let Some(ident) = p.path.get_ident() {
                return match model.constant(&ident.to_string()) {
                    Some(ConstValue::F64(v)) => Ok(Some(*v)),
                    Some(ConstValue::Usize(_)) => crate::errors::err(
                        e,
                        format!(
                            "`{ident}` is a usize const; where an f64 is needed write `{ident} as f64`"
                        ),
                    ),
                    None => Ok(None),
                };
            }
            Ok(crate::build::std_f64_constant(&p.path))
        }
        _ => crate::errors::err(e, NOT_CONST),
    }
}

/// `f64`, `usize`, `State`, ... for a single-identifier path type.
pub(crate) fn type_name(ty: &Type) -> Option<String> {
    match ty {
        Type::Path(p) if p.qself.is_none() => p.path.get_ident().map(|i| i.to_string()),
        Type::Paren(p) => type_name(&p.elem),
        _ => None,
    }
}

/// The length of an array type `[f64; N]` (a literal or a usize const of the model).
pub(crate) fn array_len(model: &Model, len: &Expr) -> Option<usize> {
    match len {
        Expr::Lit(l) => match &l.lit {
            Lit::Int(i) => i.base10_parse().ok(),
            _ => None,
        },
        Expr::Path(p) => {
            let name = p.path.get_ident()?.to_string();
            match model.constant(&name) {
                Some(ConstValue::Usize(n)) => usize::try_from(*n).ok(),
                _ => None,
            }
        }
        _ => None,
    }
}

fn parse_struct(s: &ItemStruct, model: &mut Model, errors: &mut Errors) {
    let mut role = None;
    for attr in &s.attrs {
        let r = match our_attr(attr).as_deref() {
            Some(kw::STATE) => Role::State,
            Some(kw::CONTROL) => Role::Control,
            Some(kw::PARAMS) => Role::Params,
            Some(kw::COST_INPUTS) => Role::CostInputs,
            Some(_) => {
                errors.at(
                    attr,
                    "this attribute belongs on a fn or a field; a struct takes #[state], #[control], #[params] or #[cost_inputs]",
                );
                continue;
            }
            None => continue,
        };
        if !matches!(attr.meta, syn::Meta::Path(_)) {
            errors.at(attr, format!("write `#[{}]` without arguments", r.attr()));
        }
        if role.is_some() {
            errors.at(
                attr,
                "a struct has one role: #[state], #[control], #[params] or #[cost_inputs]",
            );
        }
        role = Some(r);
    }
    let Some(role) = role else {
        errors.at(
            &s.ident,
            "a struct of a model needs its role: #[state], #[control], #[params] (run-time parameters of the dynamics) or #[cost_inputs] (run-time inputs of a cost)",
        );
        return;
    };
    if !s.generics.params.is_empty() {
        errors.at(&s.generics, "a model's structs have no generic parameters");
    }
    let syn::Fields::Named(named) = &s.fields else {
        errors.at(
            &s.ident,
            "a model's struct has named f64 fields: `struct State { pub p: f64, .. }`",
        );
        return;
    };
    let mut fields: Vec<Field> = Vec::new();
    for f in &named.named {
        let Some(ident) = f.ident.clone() else {
            continue;
        };
        if fields.iter().any(|g| g.ident == ident) {
            errors.at(&ident, format!("field `{ident}` is declared twice"));
        }
        let len = match &f.ty {
            ty if type_name(ty).as_deref() == Some("f64") => None,
            Type::Array(a) if type_name(&a.elem).as_deref() == Some("f64") => {
                match array_len(model, &a.len) {
                    Some(n) => Some(n),
                    None => {
                        errors.at(
                            &a.len,
                            "an array length is an integer literal or a usize const of the model",
                        );
                        continue;
                    }
                }
            }
            ty => {
                errors.at(
                    ty,
                    "fields of a model's structs are `f64` or fixed-size arrays `[f64; N]`",
                );
                continue;
            }
        };
        let n = len.unwrap_or(1);
        let zero = ConstF64 {
            value: Some(0.0),
            expr: syn::parse_quote!(0.0),
        };
        let mut default = vec![zero; n];
        for attr in &f.attrs {
            match our_attr(attr).as_deref() {
                Some(kw::DEFAULT) => {}
                Some(_) => {
                    errors.at(attr, "a field takes only #[default = <f64>]");
                    continue;
                }
                None => continue,
            }
            if !matches!(role, Role::Params | Role::CostInputs) {
                errors.at(
                    attr,
                    "#[default = ..] belongs on fields of #[params] and #[cost_inputs] structs",
                );
                continue;
            }
            match parse_default(attr, n, model) {
                Ok(v) => default = v,
                Err(e) => errors.push(e),
            }
        }
        fields.push(Field {
            ident,
            len,
            default,
        });
    }
    if fields.is_empty() && role != Role::CostInputs {
        errors.at(
            &s.ident,
            "this struct declares no fields: add at least one `pub name: f64`",
        );
    }
    model.structs.push(Struct {
        role,
        item: s.clone(),
        fields,
    });
}

/// `#[default = 1.0]` or `#[default = [1.0, 2.0]]`, each value an f64 constant expression.
fn parse_default(attr: &Attribute, n: usize, model: &Model) -> syn::Result<Vec<ConstF64>> {
    let syn::Meta::NameValue(nv) = &attr.meta else {
        return crate::errors::err(attr, "write the default as `#[default = 1.0]`");
    };
    let value = |e: &Expr| -> syn::Result<ConstF64> {
        if let Expr::Array(a) = e {
            return crate::errors::err(
                a,
                "a default is an f64 constant, or an array of them for an array field",
            );
        }
        Ok(ConstF64 {
            value: const_f64(model, e)?,
            expr: e.clone(),
        })
    };
    match &nv.value {
        Expr::Array(a) => {
            if a.elems.len() != n {
                return crate::errors::err(
                    a,
                    format!(
                        "the field holds {n} values; the default gives {}",
                        a.elems.len()
                    ),
                );
            }
            a.elems.iter().map(value).collect()
        }
        e => Ok(vec![value(e)?; n]),
    }
}

fn parse_fn(f: &ItemFn, model: &mut Model, errors: &mut Errors) {
    if crate::affine::parse_fn(f, model, errors) {
        return;
    }
    let mut role: Option<(&Attribute, String)> = None;
    for attr in &f.attrs {
        if let Some(name) = our_attr(attr) {
            if ![
                kw::DYNAMICS,
                kw::STAGE_COST,
                kw::TERMINAL_COST,
                kw::KINETIC_ENERGY,
                kw::POTENTIAL_ENERGY,
                kw::STAGE_CONSTRAINT,
                kw::TERMINAL_CONSTRAINT,
                kw::STAGE_RESIDUAL,
                kw::TERMINAL_RESIDUAL,
            ]
            .contains(&name.as_str())
            {
                errors.at(
                    attr,
                    "a fn takes #[dynamics(..)], #[stage_cost], #[terminal_cost], #[stage_residual(..)], #[terminal_residual(..)], #[stage_constraint(..)], #[terminal_constraint(..)], #[kinetic_energy] or #[potential_energy]; struct roles go on structs",
                );
                continue;
            }
            if role.is_some() {
                errors.at(attr, "a fn has one role: dynamics, a cost or a constraint");
                continue;
            }
            role = Some((attr, name));
        }
    }
    if let Some(c) = &f.sig.constness {
        errors.at(c, "model functions are plain `fn`s: remove `const`");
    }
    if let Some(a) = &f.sig.asyncness {
        errors.at(a, "model functions are plain `fn`s: remove `async`");
    }
    if let syn::Safety::Unsafe(u) = &f.sig.safety {
        errors.at(u, "model functions are plain `fn`s: remove `unsafe`");
    }
    if !f.sig.generics.params.is_empty() {
        errors.at(
            &f.sig.generics,
            "model functions have no generic parameters",
        );
    }
    let Some((attr, name)) = role else {
        model.helpers.push(f.clone());
        return;
    };
    match name.as_str() {
        kw::KINETIC_ENERGY | kw::POTENTIAL_ENERGY => {
            crate::lagrangian::parse_energy(&name, attr, f, model, errors);
        }
        kw::DYNAMICS => {
            let (kind, dt) = match parse_dynamics_attr(attr, model, Form::Dynamics) {
                Ok(k) => k,
                Err(e) => {
                    errors.push(e);
                    model.dynamics_declared = true;
                    return;
                }
            };
            let lagrangian = crate::lagrangian::flag(attr, errors);
            if model.dynamics.is_some() {
                let message = if lagrangian.is_some() || model.lagrangian.flag.is_some() {
                    crate::lagrangian::SECOND_DYNAMICS
                } else if model.affine.discretised.is_some() {
                    crate::affine::AND_DYNAMICS
                } else {
                    "a model has one #[dynamics] fn; declare another plant in its own module"
                };
                errors.at(&f.sig.ident, message);
                return;
            }
            model.lagrangian.flag = lagrangian;
            set_dynamics(model, kind, dt, f);
        }
        kw::STAGE_CONSTRAINT | kw::TERMINAL_CONSTRAINT => {
            let kind = if name == kw::STAGE_CONSTRAINT {
                CostKind::Stage
            } else {
                CostKind::Terminal
            };
            match parse_constraint_attr(attr, &name) {
                Ok(rows) => model.constraints.push(Constraint {
                    kind,
                    item: f.clone(),
                    inputs: None,
                    rows,
                    len: 0,
                }),
                Err(e) => errors.push(e),
            }
        }
        kw::STAGE_RESIDUAL | kw::TERMINAL_RESIDUAL => {
            let kind = if name == kw::STAGE_RESIDUAL {
                CostKind::Stage
            } else {
                CostKind::Terminal
            };
            match parse_residual_attr(attr, &name, model) {
                Ok(weights) => model.costs.push(Cost {
                    kind,
                    item: f.clone(),
                    inputs: None,
                    residual: Some(Residual { weights, len: 0 }),
                }),
                Err(e) => errors.push(e),
            }
        }
        _ => {
            if !matches!(attr.meta, syn::Meta::Path(_)) {
                errors.at(attr, format!("write `#[{name}]` without arguments"));
            }
            let kind = if name == kw::STAGE_COST {
                CostKind::Stage
            } else {
                CostKind::Terminal
            };
            model.costs.push(Cost {
                kind,
                item: f.clone(),
                inputs: None,
                residual: None,
            });
        }
    }
}

/// `weights = [w0, w1, ..]` or `weights = field`.
fn parse_residual_attr(attr: &Attribute, name: &str, model: &Model) -> syn::Result<Weights> {
    let usage = format!(
        "give the diagonal of the weight `W` of `0.5 r' W r`: `#[{name}(weights = [1.0, 0.1, ..])]` (one per row: float literals or f64 consts) or `#[{name}(weights = w)]` (a `[f64; N]` field of the cost's #[cost_inputs] struct)"
    );
    let syn::Meta::List(_) = &attr.meta else {
        return crate::errors::err(attr, usage);
    };
    let mut weights = None;
    attr.parse_nested_meta(|meta| {
        if !meta.path.is_ident("weights") || weights.is_some() {
            return Err(meta.error(usage.clone()));
        }
        let value: Expr = meta.value()?.parse()?;
        weights = Some(match &value {
            Expr::Array(list) => {
                let mut w = Vec::new();
                for e in &list.elems {
                    match const_f64(model, e)? {
                        Some(v) if v >= 0.0 && v.is_finite() => w.push(v),
                        Some(_) => {
                            return crate::errors::err(
                                e,
                                "a weight is finite and not negative (`W` is positive semidefinite)",
                            );
                        }
                        None => {
                            return crate::errors::err(
                                e,
                                "a weight is folded into the cost's Hessian, so the macro needs its value: a float literal such as `1.0`, an f64 const of the model, `std::f64::consts::*`, `+ - * /`",
                            );
                        }
                    }
                }
                Weights::Fixed(w, quote::quote!(#list))
            }
            Expr::Path(p) => match p.path.get_ident() {
                Some(ident) => Weights::Field(ident.clone()),
                None => return crate::errors::err(&value, usage.clone()),
            },
            _ => return crate::errors::err(&value, usage.clone()),
        });
        Ok(())
    })?;
    weights.ok_or_else(|| syn::Error::new_spanned(attr, usage))
}

/// `N` of a declared `-> [f64; N]`.
fn returned_len(model: &Model, f: &ItemFn) -> Option<usize> {
    match &f.sig.output {
        syn::ReturnType::Type(_, ty) => match &**ty {
            Type::Array(a) if type_name(&a.elem).as_deref() == Some("f64") => {
                array_len(model, &a.len).filter(|&n| n > 0)
            }
            _ => None,
        },
        syn::ReturnType::Default => None,
    }
}

/// `eq`, `le` or `kinds = [eq, le, ..]`.
fn parse_constraint_attr(attr: &Attribute, name: &str) -> syn::Result<Rows> {
    let usage = format!(
        "say what the rows ask: `#[{name}(eq)]` (every row `= 0`), `#[{name}(le)]` (every row `<= 0`) or `#[{name}(kinds = [eq, le, ..])]` (one per row)"
    );
    let syn::Meta::List(_) = &attr.meta else {
        return crate::errors::err(attr, usage);
    };
    let row = |ident: &syn::Ident| match ident.to_string().as_str() {
        "eq" => Ok(Row::Eq),
        "le" => Ok(Row::Le),
        _ => Err(syn::Error::new_spanned(
            ident,
            "a row is `eq` (`c_i = 0`) or `le` (`c_i <= 0`); write `lo <= g <= hi` as two `le` rows, `lo - g` and `g - hi`",
        )),
    };
    let mut rows: Option<Rows> = None;
    attr.parse_nested_meta(|meta| {
        if rows.is_some() {
            return Err(meta.error(format!("one of `eq`, `le` or `kinds = [..]`: {usage}")));
        }
        if meta.path.is_ident("kinds") {
            let list: syn::ExprArray = meta.value()?.parse()?;
            let mut each = Vec::new();
            for e in &list.elems {
                match e {
                    Expr::Path(p) => match p.path.get_ident() {
                        Some(ident) => each.push(row(ident)?),
                        None => return crate::errors::err(e, "a row is `eq` or `le`"),
                    },
                    _ => return crate::errors::err(e, "a row is `eq` or `le`"),
                }
            }
            rows = Some(Rows::Each(each, quote::quote!(#list)));
            return Ok(());
        }
        let Some(ident) = meta.path.get_ident() else {
            return Err(meta.error(usage.clone()));
        };
        match row(ident) {
            Ok(r) => rows = Some(Rows::All(r)),
            Err(_) => {
                return Err(syn::Error::new_spanned(
                    ident,
                    format!("unknown constraint option: {usage}"),
                ));
            }
        }
        Ok(())
    })?;
    rows.ok_or_else(|| syn::Error::new_spanned(attr, usage))
}

/// The kind of the dynamics and their step `dt`.
/// Which attribute carries the dynamics options.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Form {
    /// `#[dynamics(continuous | discrete | lagrangian, ..)]`.
    Dynamics,
    /// `#[drift(integrator = .., dt = ..)]` of a control-affine model: continuous, implied.
    Drift,
}

/// The model's dynamics are `f` (for a control-affine model its drift), and the bodies may
/// read the step as `DT`.
pub(crate) fn set_dynamics(
    model: &mut Model,
    kind: Discretisation,
    dt: Option<ConstF64>,
    f: &ItemFn,
) {
    if let Some(ConstF64 { value: Some(v), .. }) = &dt {
        model.consts.push(Const {
            ident: syn::Ident::new(DT, Span::call_site()),
            value: ConstValue::F64(*v),
        });
    }
    model.dynamics = Some(Dynamics {
        kind,
        dt,
        item: f.clone(),
    });
}

pub(crate) fn parse_dynamics_attr(
    attr: &Attribute,
    model: &Model,
    form: Form,
) -> syn::Result<(Discretisation, Option<ConstF64>)> {
    let syn::Meta::List(_) = &attr.meta else {
        return crate::errors::err(
            attr,
            "say how the dynamics are meant: `#[dynamics(continuous, integrator = rk4, dt = 0.05)]` or `#[dynamics(discrete)]`",
        );
    };
    let mut continuous: Option<Span> = (form == Form::Drift).then(|| attr.pound_token.span);
    let mut discrete = false;
    let mut integrator = None;
    let mut dt = None;
    let mut derivatives = None;
    let mut derivatives_span: Option<Span> = None;
    attr.parse_nested_meta(|meta| {
        let path = &meta.path;
        let kinds = ["continuous", "discrete", "lagrangian"];
        if form == Form::Drift && kinds.iter().any(|k| path.is_ident(k)) {
            return Err(meta.error(
                "a drift is continuous and control-affine already: give it only the integrator and the step, `#[drift(integrator = rk4, dt = 0.05)]`",
            ));
        }
        // `lagrangian`: continuous dynamics derived from the energies (`crate::lagrangian`)
        if path.is_ident("continuous") || path.is_ident("lagrangian") {
            continuous = Some(path.span());
        } else if path.is_ident("discrete") {
            discrete = true;
        } else if path.is_ident("integrator") {
            let value: syn::Ident = meta.value()?.parse()?;
            integrator = Some(match value.to_string().as_str() {
                "rk4" => Integrator::Rk4,
                "euler" => Integrator::Euler,
                "semi_implicit_euler" => Integrator::SemiImplicitEuler,
                _ => {
                    return Err(syn::Error::new_spanned(
                        &value,
                        "unknown integrator: choose `rk4`, `euler` or `semi_implicit_euler`",
                    ));
                }
            });
        } else if path.is_ident("derivatives") {
            derivatives_span = Some(path.span());
            let value: syn::Ident = meta.value()?.parse()?;
            derivatives = Some(match value.to_string().as_str() {
                "unrolled" => Derivatives::Unrolled,
                "stages" => Derivatives::Stages,
                _ => {
                    return Err(syn::Error::new_spanned(
                        &value,
                        "unknown derivatives mode: choose `unrolled` (differentiate the unrolled integrator step) or `stages` (sensitivities through the stages at run time)",
                    ));
                }
            });
        } else if path.is_ident("dt") {
            let expr: Expr = meta.value()?.parse()?;
            let value = const_f64(model, &expr)?;
            if let Some(v) = value.filter(|v| !(*v > 0.0 && v.is_finite())) {
                return crate::errors::err(
                    &expr,
                    format!("the step `dt` must be positive; this is {v}"),
                );
            }
            dt = Some(ConstF64 { value, expr });
        } else {
            return Err(meta.error(
                "unknown dynamics option: the options are `continuous`, `discrete`, `lagrangian`, `integrator = ..`, `dt = ..` and `derivatives = ..`",
            ));
        }
        Ok(())
    })?;
    match (continuous, discrete) {
        (Some(_), true) => crate::errors::err(
            attr,
            "dynamics are either `continuous` or `discrete`, not both",
        ),
        (None, true) => {
            if let Some(span) = derivatives_span {
                return Err(syn::Error::new(
                    span,
                    "`derivatives = ..` chooses how continuous dynamics are differentiated; discrete dynamics are differentiated as written: remove it",
                ));
            }
            if integrator.is_some() {
                return crate::errors::err(
                    attr,
                    "discrete dynamics are the step itself: remove `integrator` (a `dt = ..` may state their sampling period)",
                );
            }
            Ok((Discretisation::Discrete, dt))
        }
        (Some(_), false) => {
            let Some(integrator) = integrator else {
                return crate::errors::err(
                    attr,
                    "continuous dynamics need an integrator: add `integrator = rk4` (or `euler`, `semi_implicit_euler`)",
                );
            };
            let Some(dt) = dt else {
                return crate::errors::err(
                    attr,
                    "continuous dynamics need a step: add `dt = 0.05`",
                );
            };
            if derivatives == Some(Derivatives::Unrolled) && dt.value.is_none() {
                return crate::errors::err(
                    &dt.expr,
                    "`derivatives = unrolled` folds `dt` into the expressions, so the macro needs its value: build it from float literals, the model's f64 consts and `std::f64::consts::*`, or choose `derivatives = stages` (the step is then a run-time value)",
                );
            }
            Ok((
                Discretisation::Continuous {
                    integrator,
                    derivatives,
                },
                Some(dt),
            ))
        }
        (None, false) => crate::errors::err(
            attr,
            "say how the dynamics are meant: `continuous` (with an integrator and `dt`) or `discrete`",
        ),
    }
}

/// The type behind `&T` or `T`, as a single identifier.
pub(crate) fn arg_type(arg: &FnArg) -> Option<(syn::Ident, String)> {
    let FnArg::Typed(t) = arg else {
        return None;
    };
    let syn::Pat::Ident(p) = &*t.pat else {
        return None;
    };
    let ty = match &*t.ty {
        Type::Reference(r) => &*r.elem,
        ty => ty,
    };
    Some((p.ident.clone(), type_name(ty)?))
}

/// `running_cost` -> `RunningCost`: the type a cost, residual, constraint or basis is
/// implemented on.
pub(crate) fn camel(ident: &syn::Ident) -> syn::Ident {
    let mut out = String::new();
    for part in ident.to_string().split('_').filter(|p| !p.is_empty()) {
        let mut chars = part.chars();
        if let Some(c) = chars.next() {
            out.extend(c.to_uppercase());
            out.push_str(chars.as_str());
        }
    }
    syn::Ident::new(&out, ident.span())
}

/// The arguments and return types of the dynamics and costs.
fn check_signatures(model: &mut Model, errors: &mut Errors) {
    let name = |role| model.by_role(role).map(|s| s.ident().to_string());
    let (state, control, params) = (name(Role::State), name(Role::Control), name(Role::Params));
    let inputs: Vec<String> = model
        .structs
        .iter()
        .filter(|s| s.role == Role::CostInputs)
        .map(|s| s.ident().to_string())
        .collect();
    let returns = |f: &ItemFn| match &f.sig.output {
        syn::ReturnType::Type(_, ty) => type_name(ty),
        syn::ReturnType::Default => None,
    };
    let return_span = |f: &ItemFn| -> proc_macro2::TokenStream {
        match &f.sig.output {
            syn::ReturnType::Type(_, ty) => quote::quote!(#ty),
            syn::ReturnType::Default => {
                let i = &f.sig.ident;
                quote::quote!(#i)
            }
        }
    };
    // a discretised control-affine model's dynamics are its drift, checked in `crate::affine`
    if let Some(d) = model
        .dynamics
        .as_ref()
        .filter(|_| model.affine.discretised.is_none())
    {
        let f = &d.item;
        let mut want: Vec<Option<&String>> = vec![state.as_ref(), control.as_ref()];
        want.extend(params.as_ref().map(Some));
        let shape = match &params {
            Some(p) => format!("(x: &{}, u: &{}, p: &{p})", or_q(&state), or_q(&control)),
            None => format!("(x: &{}, u: &{})", or_q(&state), or_q(&control)),
        };
        check_args(f, &want, params.is_some(), &shape, "the dynamics", errors);
        if let Some(extra) = f.sig.inputs.iter().nth(want.len()) {
            errors.at(
                extra,
                format!("the dynamics take {shape}; remove this argument"),
            );
        }
        if let Some(state) = &state
            && !model.derives_rate()
            && returns(f).as_ref() != Some(state)
        {
            let what = match d.kind {
                Discretisation::Discrete => "the next state",
                Discretisation::Continuous { .. } => "the state derivative",
            };
            errors.at(
                return_span(f),
                format!("the dynamics return {what} as `-> {state}`"),
            );
        }
        if let Discretisation::Continuous {
            integrator: Integrator::SemiImplicitEuler,
            ..
        } = d.kind
            && let Some(s) = model.by_role(Role::State)
            && s.len() % 2 == 1
        {
            errors.at(
                &f.sig.ident,
                "semi_implicit_euler needs a state of positions then velocities (an even number of entries); use rk4 or euler",
            );
        }
    }
    let names = (state.as_ref(), control.as_ref(), &inputs[..]);
    let mut costs = std::mem::take(&mut model.costs);
    for cost in &mut costs {
        let f = &cost.item;
        let what = match cost.kind {
            CostKind::Stage => "a stage cost",
            CostKind::Terminal => "a terminal cost",
        };
        cost.inputs = cost_like_args(f, cost.kind, what, names, errors);
        if let Some(residual) = &mut cost.residual {
            check_residual(
                model,
                f,
                cost.inputs.as_ref(),
                residual,
                &return_span(f),
                errors,
            );
        } else if returns(f).as_deref() != Some("f64") {
            errors.at(
                return_span(f),
                format!("{what} returns one `f64`; write a vector cost as a sum, e.g. `r[0].powi(2) + r[1].powi(2)`, or declare it by its residual with #[stage_residual(weights = ..)]"),
            );
        }
    }
    model.costs = costs;
    let mut constraints = std::mem::take(&mut model.constraints);
    for constraint in &mut constraints {
        let f = &constraint.item;
        let what = match constraint.kind {
            CostKind::Stage => "a stage constraint",
            CostKind::Terminal => "a terminal constraint",
        };
        constraint.inputs = cost_like_args(f, constraint.kind, what, names, errors);
        match returned_len(model, f) {
            Some(n) => constraint.len = n,
            None => errors.at(
                return_span(f),
                format!(
                    "{what} returns its rows as `-> [f64; N]` (N > 0, a literal or a usize const)"
                ),
            ),
        }
        if let Rows::Each(rows, list) = &constraint.rows
            && constraint.len > 0
            && rows.len() != constraint.len
        {
            errors.at(
                list,
                format!(
                    "{} kinds for the {} rows of `-> [f64; {}]`: give one per row",
                    rows.len(),
                    constraint.len,
                    constraint.len
                ),
            );
        }
    }
    model.constraints = constraints;
}

/// A residual cost's `-> [f64; N]` and its weights: `N` of them, or a `[f64; N]` field of its
/// inputs.
fn check_residual(
    model: &Model,
    f: &ItemFn,
    inputs: Option<&syn::Ident>,
    residual: &mut Residual,
    return_span: &proc_macro2::TokenStream,
    errors: &mut Errors,
) {
    let Some(n) = returned_len(model, f) else {
        return errors.at(
            return_span,
            "a residual cost returns its residual `r` as `-> [f64; N]` (N > 0, a literal or a usize const); the cost is `0.5 r' W r`",
        );
    };
    residual.len = n;
    match &residual.weights {
        Weights::Fixed(w, list) if w.len() != n => errors.at(
            list,
            format!(
                "{} weights for the {n} rows of `-> [f64; {n}]`: give one per row",
                w.len()
            ),
        ),
        Weights::Fixed(..) => {}
        Weights::Field(field) => {
            let found = inputs
                .and_then(|i| model.struct_named(&i.to_string()))
                .and_then(|s| s.fields.iter().find(|g| g.ident == *field));
            if found.is_none_or(|g| g.len != Some(n)) {
                errors.at(
                    field,
                    format!("`weights = {field}` names a `[f64; {n}]` field of the cost's #[cost_inputs] argument (one weight per row of `-> [f64; {n}]`)"),
                );
            }
        }
    }
}

/// The arguments of a cost or a constraint: `(x: &State, u: &Control)` at a stage, `(x:
/// &State)` at the end, then at most one `&Inputs` of a #[cost_inputs] struct, which is
/// returned.
fn cost_like_args(
    f: &ItemFn,
    kind: CostKind,
    what: &str,
    (state, control, inputs): (Option<&String>, Option<&String>, &[String]),
    errors: &mut Errors,
) -> Option<syn::Ident> {
    let (fixed, shape) = match kind {
        CostKind::Stage => (
            2,
            format!(
                "(x: &{}, u: &{})",
                state.map_or("State", |s| s),
                control.map_or("Control", |s| s)
            ),
        ),
        CostKind::Terminal => (1, format!("(x: &{})", state.map_or("State", |s| s))),
    };
    let mut want = vec![state, control];
    want.truncate(fixed);
    check_args(f, &want, false, &shape, what, errors);
    let mut found = None;
    if let Some(arg) = f.sig.inputs.iter().nth(fixed) {
        match arg_type(arg) {
            Some((_, ty)) if inputs.contains(&ty) => {
                found = Some(syn::Ident::new(&ty, arg.span()));
            }
            _ => errors.at(
                arg,
                format!("after {shape}, {what} may take one `&Inputs` argument, a #[cost_inputs] struct of the model"),
            ),
        }
    }
    if f.sig.inputs.len() > fixed + 1 {
        errors.at(
            f.sig.inputs.iter().nth(fixed + 1),
            format!("{what} takes {shape} and at most one #[cost_inputs] argument"),
        );
    }
    found
}

fn or_q(name: &Option<String>) -> &str {
    name.as_deref().unwrap_or("State")
}

/// The first arguments of `f` must be references to the types `want`, in order; the last may
/// be left out when `last_optional`.
pub(crate) fn check_args(
    f: &ItemFn,
    want: &[Option<&String>],
    last_optional: bool,
    shape: &str,
    what: &str,
    errors: &mut Errors,
) {
    let args: Vec<&FnArg> = f.sig.inputs.iter().collect();
    let min = want.len() - usize::from(last_optional);
    if args.len() < min {
        errors.at(
            &f.sig.ident,
            format!(
                "{what} take{} {shape}",
                if what.starts_with("the") { "" } else { "s" }
            ),
        );
        return;
    }
    for (arg, ty) in args.iter().zip(want) {
        let Some(ty) = ty else { continue };
        match arg_type(arg) {
            Some((_, found)) if &found == *ty => {}
            _ => errors.at(
                arg,
                format!(
                    "expected an argument of type `&{ty}` here: {what} take{} {shape}",
                    if what.starts_with("the") { "" } else { "s" }
                ),
            ),
        }
    }
}
