//! Control-affine systems and value-function bases for `costate::hjb`: a model written as
//! `xdot = f(x) + g(x) u` with a state cost `Q(x)`, and bases `phi(x)` of `V(x) = W' phi(x)`.
//!
//! - `#[drift] fn f(x: &State, p: &Params) -> State`: the drift (`p` may be left out; the
//!   control may not appear: it enters through the gain);
//! - `#[input_gain] fn g(x: &State, p: &Params) -> [[f64; NU]; NX]`: row `i` holds the gains
//!   of `xdot_i` on each control, so `xdot_i = f_i(x) + sum_j g[i][j] u_j`;
//! - `#[state_cost] fn q(x: &State, p: &Params) -> f64`: `Q(x) >= 0`;
//! - `#[basis] fn phi(x: &State) -> [f64; K]`: a basis, implemented on a unit struct named
//!   after the fn (`fn monomials` -> `Monomials`), with its exact gradient.
//!
//! The model type (the `#[params]` struct, or `Model`) then implements `hjb::ControlAffine` and
//! `hjb::ControlAffineJacobians` (`df/dx`, `dg_j/dx`). A model is either this or `#[dynamics]`
//! (the discrete map of the trajectory solvers); a basis may go in either. Given an integrator,
//! `#[drift(integrator = rk4, dt = 0.05)]`, a control-affine model is also the continuous
//! dynamics `xdot = f(x) + g(x) u` ([`rate`]), discretised and differentiated as a
//! `#[dynamics(continuous, ..)]` body is (with its costs and constraints, for DDP), and emits
//! the plain `rate(x, u, p)` its plain `step` integrates. `hjb` is a feature
//! of the runtime (off in the lean `std` build and without `std`), so the trait
//! implementations go through `costate::__hjb_only!`, which drops them when the runtime is
//! built without it; the kernels stay.

use costate_codegen::{Expr, ExprMatrix, Graph};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use syn::{Attribute, ItemFn, ReturnType, Type};

use crate::build::{Interp, Val, flatten, record};
use crate::errors::Errors;
use crate::expand::{Parts, module};
use crate::kernel::{self, Kernel, Out};
use crate::parse::{self, Model, Role, Struct};

/// The attributes of this part of the grammar.
mod kw {
    pub const DRIFT: &str = "drift";
    pub const INPUT_GAIN: &str = "input_gain";
    pub const STATE_COST: &str = "state_cost";
    pub const BASIS: &str = "basis";
    pub const ALL: [&str; 4] = [DRIFT, INPUT_GAIN, STATE_COST, BASIS];
}

/// A `#[basis]` fn and its length `K`.
pub(crate) struct BasisFn {
    pub item: ItemFn,
    pub len: usize,
}

/// What a model declares for `hjb`.
#[derive(Default)]
pub(crate) struct Affine {
    pub drift: Option<ItemFn>,
    pub gain: Option<ItemFn>,
    pub state_cost: Option<ItemFn>,
    /// Bases, with their lengths once the return types are checked.
    pub bases: Vec<BasisFn>,
    /// Where `#[drift(integrator = .., dt = ..)]` gave the drift an integrator: the model is
    /// then also the continuous dynamics `f(x) + g(x) u` (`model.dynamics` holds the drift).
    pub discretised: Option<proc_macro2::Span>,
}

impl Affine {
    /// Nothing of this part of the grammar was declared.
    pub(crate) fn is_empty(&self) -> bool {
        self.drift.is_none()
            && self.gain.is_none()
            && self.state_cost.is_none()
            && self.bases.is_empty()
    }

    fn system(&self) -> Option<(&ItemFn, &ItemFn, &ItemFn)> {
        Some((
            self.drift.as_ref()?,
            self.gain.as_ref()?,
            self.state_cost.as_ref()?,
        ))
    }
}

/// The error for a control-affine model with a `#[dynamics]` fn besides.
pub(crate) const AND_DYNAMICS: &str = "a control-affine model whose drift has an integrator (`#[drift(integrator = rk4, dt = 0.05)]`) is stepped as `f(x) + g(x) u` already: remove this #[dynamics] fn";

/// `Some(name)` if `name` is an attribute of this part of the grammar (so `parse::strip`
/// removes it).
pub(crate) fn our_attr(name: &str) -> Option<String> {
    kw::ALL.contains(&name).then(|| name.to_string())
}

fn role_of(attr: &Attribute) -> Option<&'static str> {
    let ident = attr.path().get_ident()?;
    kw::ALL.into_iter().find(|k| ident == k)
}

/// Takes `f` if it carries one of this part's attributes (returns whether it did).
pub(crate) fn parse_fn(f: &ItemFn, model: &mut Model, errors: &mut Errors) -> bool {
    let ours: Vec<(&Attribute, &'static str)> = f
        .attrs
        .iter()
        .filter_map(|a| role_of(a).map(|r| (a, r)))
        .collect();
    let Some(&(_, role)) = ours.first() else {
        return false;
    };
    let others = f.attrs.iter().filter(|a| {
        let other = ["dynamics", "stage_cost", "terminal_cost"];
        a.path()
            .get_ident()
            .is_some_and(|i| other.iter().any(|o| i == o))
    });
    for attr in ours.iter().skip(1).map(|o| o.0).chain(others) {
        errors.at(
            attr,
            "a fn has one role: drift, input gain, state cost, basis, dynamics or a cost",
        );
    }
    for (attr, r) in &ours {
        if *r == kw::DRIFT && matches!(attr.meta, syn::Meta::List(_)) {
            discretise(attr, f, model, errors);
        } else if !matches!(attr.meta, syn::Meta::Path(_)) {
            errors.at(attr, format!("write `#[{r}]` without arguments"));
        }
    }
    if !f.sig.generics.params.is_empty() {
        errors.at(
            &f.sig.generics,
            "model functions have no generic parameters",
        );
    }
    let a = &mut model.affine;
    let slot = match role {
        kw::DRIFT => &mut a.drift,
        kw::INPUT_GAIN => &mut a.gain,
        kw::STATE_COST => &mut a.state_cost,
        _ => {
            a.bases.push(BasisFn {
                item: f.clone(),
                len: 0,
            });
            return true;
        }
    };
    if slot.is_some() {
        errors.at(
            &f.sig.ident,
            format!("a model has one #[{role}] fn; this is the second"),
        );
    } else {
        *slot = Some(f.clone());
    }
    true
}

/// `#[drift(integrator = .., dt = ..)]`: the drift stands for the model's continuous dynamics
/// (the options of `#[dynamics(continuous, ..)]`, `continuous` implied).
fn discretise(attr: &Attribute, f: &ItemFn, model: &mut Model, errors: &mut Errors) {
    let (kind, dt) = match parse::parse_dynamics_attr(attr, model, parse::Form::Drift) {
        Ok(k) => k,
        Err(e) => {
            // meant as the dynamics: no second error for a model without them
            errors.push(e);
            model.dynamics_declared = true;
            model.affine.discretised = Some(attr.pound_token.span);
            return;
        }
    };
    // a #[dynamics] fn came first: `check` says to keep one of the two
    if model.dynamics.is_none() {
        model.affine.discretised = Some(attr.pound_token.span);
        parse::set_dynamics(model, kind, dt, f);
    }
}

/// The declaration checks, after every item is parsed.
pub(crate) fn check(model: &mut Model, errors: &mut Errors) {
    let state = model
        .by_role(Role::State)
        .map(|s| (s.ident().to_string(), s.len()));
    let control = model
        .by_role(Role::Control)
        .map(|s| (s.ident().to_string(), s.len()));
    let params = model.by_role(Role::Params).map(|s| s.ident().to_string());
    let a = &model.affine;
    let present = [
        (&a.drift, kw::DRIFT),
        (&a.gain, kw::INPUT_GAIN),
        (&a.state_cost, kw::STATE_COST),
    ];
    let declared: Vec<(&ItemFn, &str)> = present
        .iter()
        .filter_map(|(f, k)| f.as_ref().map(|f| (f, *k)))
        .collect();
    if let Some((f, _)) = declared.first() {
        if (model.dynamics.is_some() || model.dynamics_declared) && a.discretised.is_none() {
            errors.at(
                &f.sig.ident,
                "a model is either control-affine (#[drift], #[input_gain], #[state_cost], for hjb) or #[dynamics] (the discrete map of the trajectory solvers), not both: to step a control-affine model for the trajectory solvers, give its drift the integrator, `#[drift(integrator = rk4, dt = 0.05)]`, and remove the #[dynamics] fn",
            );
        }
        for (slot, k) in present {
            if slot.is_none() {
                errors.at(
                    &f.sig.ident,
                    format!(
                        "a control-affine model declares #[drift], #[input_gain] and #[state_cost]; #[{k}] is missing"
                    ),
                );
            }
        }
        if control.is_none() {
            errors.at(
                &f.sig.ident,
                "a control-affine model declares its control: add `#[control] pub struct Control { pub u: f64 }`",
            );
        }
        if model.dynamics.is_none() && !model.dynamics_declared {
            for c in &model.costs {
                errors.at(
                    &c.item.sig.ident,
                    "stage and terminal costs go with #[dynamics]; a control-affine model has its #[state_cost] (the input cost is hjb's `InputCost`)",
                );
            }
        }
    }
    let Some((state, nx)) = state else {
        return;
    };
    let shape = |what: &str| match &params {
        Some(p) => format!("{what}(x: &{state}, p: &{p})"),
        None => format!("{what}(x: &{state})"),
    };
    let a = &model.affine;
    if let Some(f) = &a.drift {
        check_args(
            f,
            &state,
            params.as_deref(),
            control.as_ref().map(|c| &c.0),
            &shape("the drift "),
            errors,
        );
        if returns(f).as_deref() != Some(state.as_str()) {
            errors.at(
                return_tokens(f),
                format!("the drift returns the state derivative `f(x)` as `-> {state}`"),
            );
        }
    }
    if let Some(f) = &a.state_cost {
        check_args(
            f,
            &state,
            params.as_deref(),
            control.as_ref().map(|c| &c.0),
            &shape("the state cost "),
            errors,
        );
        if returns(f).as_deref() != Some("f64") {
            errors.at(return_tokens(f), "the state cost returns one `f64`, `Q(x)`");
        }
    }
    if let Some(f) = &a.gain {
        check_args(
            f,
            &state,
            params.as_deref(),
            control.as_ref().map(|c| &c.0),
            &shape("the input gain "),
            errors,
        );
        let nu = control.as_ref().map_or(0, |c| c.1);
        check_gain_type(model, f, nx, nu, errors);
    }
    let mut lens = Vec::new();
    for b in &model.affine.bases {
        check_args(
            &b.item,
            &state,
            None,
            control.as_ref().map(|c| &c.0),
            &format!("a basis (x: &{state})"),
            errors,
        );
        lens.push(basis_len(model, &b.item, errors));
    }
    for (b, len) in model.affine.bases.iter_mut().zip(lens) {
        b.len = len;
    }
}

fn returns(f: &ItemFn) -> Option<String> {
    match &f.sig.output {
        ReturnType::Type(_, ty) => parse::type_name(ty),
        ReturnType::Default => None,
    }
}

/// The return type, or the fn's name where there is none.
fn return_tokens(f: &ItemFn) -> TokenStream {
    match &f.sig.output {
        ReturnType::Type(_, ty) => quote!(#ty),
        ReturnType::Default => {
            let i = &f.sig.ident;
            quote!(#i)
        }
    }
}

/// `(x: &State)` and optionally `p: &Params`; the control is refused by name.
fn check_args(
    f: &ItemFn,
    state: &str,
    params: Option<&str>,
    control: Option<&String>,
    shape: &str,
    errors: &mut Errors,
) {
    let args: Vec<&syn::FnArg> = f.sig.inputs.iter().collect();
    if args.is_empty() {
        return errors.at(&f.sig.ident, format!("{shape} is the signature"));
    }
    for (k, arg) in args.iter().enumerate() {
        let ty = parse::arg_type(arg).map(|t| t.1);
        if ty.is_some() && ty.as_ref() == control {
            errors.at(
                arg,
                "this is a function of the state alone: the control enters the model as `g(x) u` through #[input_gain]",
            );
            continue;
        }
        let want = match k {
            0 => Some(state),
            1 => params,
            _ => None,
        };
        match want {
            Some(w) if ty.as_deref() == Some(w) => {}
            _ => errors.at(arg, format!("expected {shape}; this argument does not fit")),
        }
    }
}

/// `[[f64; NU]; NX]`, each length spanned where it is wrong.
fn check_gain_type(model: &Model, f: &ItemFn, nx: usize, nu: usize, errors: &mut Errors) {
    let want = format!(
        "the input gain returns `[[f64; {nu}]; {nx}]`: a row per state, a column per control"
    );
    let ReturnType::Type(_, ty) = &f.sig.output else {
        return errors.at(&f.sig.ident, want);
    };
    let Type::Array(rows) = &**ty else {
        return errors.at(ty, want);
    };
    let Type::Array(row) = &*rows.elem else {
        return errors.at(&rows.elem, want);
    };
    if parse::type_name(&row.elem).as_deref() != Some("f64") {
        return errors.at(&row.elem, want);
    }
    if parse::array_len(model, &rows.len) != Some(nx) {
        errors.at(
            &rows.len,
            format!("{want}; this length should be {nx}, the number of states"),
        );
    }
    if parse::array_len(model, &row.len) != Some(nu) {
        errors.at(
            &row.len,
            format!("{want}; this length should be {nu}, the number of controls"),
        );
    }
}

/// `K` of a basis returning `[f64; K]`, 0 (and an error) otherwise.
fn basis_len(model: &Model, f: &ItemFn, errors: &mut Errors) -> usize {
    let want = "a basis returns its functions' values as an array `[f64; K]`";
    let ty = match &f.sig.output {
        ReturnType::Type(_, ty) => ty,
        ReturnType::Default => {
            errors.at(&f.sig.ident, want);
            return 0;
        }
    };
    match &**ty {
        Type::Array(a) if parse::type_name(&a.elem).as_deref() == Some("f64") => {
            match parse::array_len(model, &a.len) {
                Some(n) if n > 0 => n,
                _ => {
                    errors.at(&a.len, "the length of a basis is a positive integer literal or a usize const of the model");
                    0
                }
            }
        }
        _ => {
            errors.at(ty, want);
            0
        }
    }
}

fn lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// The expansion of a model without `#[dynamics]`: its control-affine system and its bases.
pub(crate) fn generate(g: &Graph, model: &Model, errors: &mut Errors) -> Option<TokenStream> {
    let state = model.by_role(Role::State)?;
    let nx = state.len();
    let nu = model.by_role(Role::Control).map_or(0, Struct::len);
    let np = model.by_role(Role::Params).map_or(0, Struct::len);
    let x = g.symbols("x", nx);
    let mut parts = Parts::default();
    system(g, model, &x, &mut parts, errors)?;
    bases(g, model, &x, &mut parts, errors)?;
    Some(module(model, (nx, nu, np), quote!(), parts))
}

/// The value of a fn of the state (and the parameters, if it takes them).
fn interpret<'g>(
    g: &'g Graph,
    model: &Model,
    f: &ItemFn,
    x: &[Expr<'g>],
    p: &[Expr<'g>],
    errors: &mut Errors,
) -> Option<Val<'g>> {
    let state = model.by_role(Role::State)?;
    let mut args = vec![record(state, x)];
    if f.sig.inputs.len() == 2
        && let Some(params) = model.by_role(Role::Params)
    {
        args.push(record(params, p));
    }
    match Interp::new(g, model).call(f, args) {
        Ok(v) => Some(v),
        Err(e) => {
            errors.push(e);
            None
        }
    }
}

/// `[[a, b], [c, d]]` -> the entries row by row, if the shape is `rows x cols` of f64s.
fn table<'g>(v: &Val<'g>, rows: usize, cols: usize) -> Option<Vec<Expr<'g>>> {
    let Val::Arr(r) = v else { return None };
    if r.len() != rows {
        return None;
    }
    let mut out = Vec::with_capacity(rows * cols);
    for row in r {
        match row {
            Val::Arr(c) if c.len() == cols => {
                for e in c {
                    let Val::F(e) = e else { return None };
                    out.push(*e);
                }
            }
            _ => return None,
        }
    }
    Some(out)
}

/// The value a body ends with (its tail expression), where a wrong value is spanned; the
/// block when it has none.
fn tail(f: &ItemFn) -> TokenStream {
    match f.block.stmts.last() {
        Some(syn::Stmt::Expr(e, None)) => quote!(#e),
        _ => {
            let b = &f.block;
            quote!(#b)
        }
    }
}

fn internal(errors: &mut Errors, f: &ItemFn, e: costate_codegen::Error) -> Option<()> {
    errors.at(
        &f.sig.ident,
        format!("internal error of costate-codegen: {e}"),
    );
    None
}

/// The drift `f(x)` (one rate per state) and the gain's entries `g_ij` row by row, at the
/// symbols `x` and `p`; `None` with the errors spanned on the bodies.
fn drift_and_gain<'g>(
    g: &'g Graph,
    model: &Model,
    x: &[Expr<'g>],
    p: &[Expr<'g>],
    errors: &mut Errors,
) -> Option<(Vec<Expr<'g>>, Vec<Expr<'g>>)> {
    let (drift, gain) = (model.affine.drift.as_ref()?, model.affine.gain.as_ref()?);
    let state = model.by_role(Role::State)?;
    let (nx, nu) = (x.len(), model.by_role(Role::Control)?.len());
    let f_val = interpret(g, model, drift, x, p, errors);
    let g_val = interpret(g, model, gain, x, p, errors);
    let (f_val, g_val) = (f_val?, g_val?);
    let mut rate = Vec::new();
    match &f_val {
        Val::Rec(name, _) if state.ident() == name => flatten(&f_val, &mut rate),
        _ => errors.at(
            tail(drift),
            format!(
                "the drift ends with `{} {{ .. }}`, a rate for every state",
                state.ident()
            ),
        ),
    }
    let gains = table(&g_val, nx, nu);
    if gains.is_none() {
        errors.at(
            tail(gain),
            format!(
                "the input gain ends with an array of {nx} rows of {nu} f64s, `[[..; {nu}]; {nx}]`"
            ),
        );
    }
    let gains = gains?;
    (rate.len() == nx).then_some((rate, gains))
}

/// The state derivative `f(x) + g(x) u` of a discretised control-affine model at the symbols
/// `x`, `u`, `p` (what a `#[dynamics(continuous)]` body would have given); `None` with the
/// errors spanned.
pub(crate) fn rate<'g>(
    g: &'g Graph,
    model: &Model,
    (x, u, p): (&[Expr<'g>], &[Expr<'g>], &[Expr<'g>]),
    errors: &mut Errors,
) -> Option<Vec<Expr<'g>>> {
    let (f, gains) = drift_and_gain(g, model, x, p, errors)?;
    let nu = u.len();
    Some(
        f.iter()
            .enumerate()
            .map(|(i, &fi)| fi + g.sum((0..nu).map(|j| gains[i * nu + j] * u[j])))
            .collect(),
    )
}

/// The plain `rate(x, u, p)` of a discretised control-affine model, through the declared
/// drift and gain, which the plain `step` integrates.
pub(crate) fn plain_rate(model: &Model) -> TokenStream {
    let (Some(drift), Some(gain), Some(state), Some(control)) = (
        &model.affine.drift,
        &model.affine.gain,
        model.by_role(Role::State),
        model.by_role(Role::Control),
    ) else {
        return quote!();
    };
    let (s, c) = (state.ident(), control.ident());
    let params = model.by_role(Role::Params).map(Struct::ident);
    let p_param = params.map(|p| quote!(, p: &#p));
    let p_of = |f: &ItemFn| (f.sig.inputs.len() == 2).then(|| quote!(, p));
    let (fd, fg) = (&drift.sig.ident, &gain.sig.ident);
    let (pd, pg) = (p_of(drift), p_of(gain));
    quote! {
        /// The state derivative `f(x) + g(x) u` in plain f64, through the declared drift and
        /// input gain.
        pub fn rate(x: &#s, u: &#c #p_param) -> #s {
            let (f, g, u) = (#fd(x #pd).to_array(), #fg(x #pg), u.to_array());
            #s::from_array(&::core::array::from_fn(|i| {
                let mut rate = f[i];
                for (gij, uj) in g[i].iter().zip(&u) {
                    rate += gij * uj;
                }
                rate
            }))
        }
    }
}

/// The drift, gain and state cost: their kernels and the `hjb` trait implementations.
pub(crate) fn system<'g>(
    g: &'g Graph,
    model: &Model,
    x: &[Expr<'g>],
    parts: &mut Parts,
    errors: &mut Errors,
) -> Option<()> {
    let Some((drift, _, cost)) = model.affine.system() else {
        return Some(());
    };
    let (nx, nu) = (x.len(), model.by_role(Role::Control)?.len());
    let params = model.by_role(Role::Params);
    let p = g.symbols("p", params.map_or(0, Struct::len));
    let system = drift_and_gain(g, model, x, &p, errors);
    let q = match interpret(g, model, cost, x, &p, errors)? {
        Val::F(q) => Some(q),
        _ => {
            errors.at(tail(cost), "the state cost ends with one f64 value");
            None
        }
    };
    let ((rate, gains), q) = (system?, q?);
    let mut inputs = vec![("x", x, true)];
    if !p.is_empty() {
        inputs.push(("p", &p[..], false));
    }
    let emitted = (|| -> costate_codegen::Result<()> {
        let gain_matrix = ExprMatrix::from_row_major(nx, nu, gains.clone())?;
        let kernels = [
            (
                "drift",
                "The drift `f(x)`",
                vec![("f", Out::Vector(rate.clone()))],
            ),
            (
                "drift_jacobian",
                "The drift's Jacobian `df/dx`",
                vec![("fx", Out::Matrix(g.jacobian(&rate, x)?))],
            ),
            (
                "input_gain",
                "The input gain `g(x)`",
                vec![("g", Out::Matrix(gain_matrix))],
            ),
            (
                "input_gain_jacobian",
                "The Jacobian of the gain's entries, row `i NU + j` holding `d g_ij / dx`",
                vec![("gx", Out::Matrix(g.jacobian(&gains, x)?))],
            ),
            (
                "state_cost",
                "The state cost `Q(x)`",
                vec![("value", Out::Array(vec![q]))],
            ),
        ];
        for (name, doc, outputs) in kernels {
            parts.kernels.push(kernel::emit(
                g,
                Kernel {
                    name: name.into(),
                    doc: doc.into(),
                    inputs: inputs.clone(),
                    outputs,
                },
            )?);
        }
        Ok(())
    })();
    if let Err(e) = emitted {
        return internal(errors, drift, e);
    }
    let ty = params.map_or_else(|| format_ident!("Model"), |s| s.ident().clone());
    let (nx_l, nu_l, nxu_l) = (lit(nx), lit(nu), lit(nx * nu));
    let na = quote!(__costate::nalgebra);
    let hjb = quote!(__costate::hjb);
    let p_let = (!p.is_empty()).then(|| quote!(let p = self.to_array();));
    let p_arg = (!p.is_empty()).then(|| quote!(&p,));
    parts.impls.push(quote! {
        __costate::__hjb_only! {
            impl #hjb::ControlAffine<#nx_l, #nu_l> for #ty {
                fn f(&self, x: &#na::SVector<f64, #nx_l>) -> #na::SVector<f64, #nx_l> {
                    #p_let
                    let mut f = #na::SVector::<f64, #nx_l>::zeros();
                    kernels::drift(x, #p_arg &mut f);
                    f
                }
                fn g(&self, x: &#na::SVector<f64, #nx_l>) -> #na::SMatrix<f64, #nx_l, #nu_l> {
                    #p_let
                    let mut g = #na::SMatrix::<f64, #nx_l, #nu_l>::zeros();
                    kernels::input_gain(x, #p_arg &mut g);
                    g
                }
                fn state_cost(&self, x: &#na::SVector<f64, #nx_l>) -> f64 {
                    #p_let
                    let mut value = [0.0f64; 1];
                    kernels::state_cost(x, #p_arg &mut value);
                    value[0]
                }
            }
            impl #hjb::ControlAffineJacobians<#nx_l, #nu_l> for #ty {
                fn drift_jacobian(&self, x: &#na::SVector<f64, #nx_l>) -> #na::SMatrix<f64, #nx_l, #nx_l> {
                    #p_let
                    let mut fx = #na::SMatrix::<f64, #nx_l, #nx_l>::zeros();
                    kernels::drift_jacobian(x, #p_arg &mut fx);
                    fx
                }
                fn gain_jacobians(&self, x: &#na::SVector<f64, #nx_l>) -> [#na::SMatrix<f64, #nx_l, #nx_l>; #nu_l] {
                    #p_let
                    let mut gx = #na::SMatrix::<f64, #nxu_l, #nx_l>::zeros();
                    kernels::input_gain_jacobian(x, #p_arg &mut gx);
                    // row i NU + j of gx is d g_ij / dx: in range for i < NX, j < NU
                    ::core::array::from_fn(|j| {
                        #na::SMatrix::<f64, #nx_l, #nx_l>::from_fn(|i, k| gx[(i * #nu_l + j, k)])
                    })
                }
            }
        }
    });
    Some(())
}

/// Each `#[basis]`: its kernel (values and gradients) and its `hjb::basis::Basis` on a unit
/// struct named after it.
pub(crate) fn bases<'g>(
    g: &'g Graph,
    model: &Model,
    x: &[Expr<'g>],
    parts: &mut Parts,
    errors: &mut Errors,
) -> Option<()> {
    let nx = x.len();
    let mut ok = true;
    for b in &model.affine.bases {
        let Some(v) = interpret(g, model, &b.item, x, &[], errors) else {
            ok = false;
            continue;
        };
        let phi: Option<Vec<Expr<'g>>> = match &v {
            Val::Arr(a) if a.len() == b.len => a
                .iter()
                .map(|e| match e {
                    Val::F(e) => Some(*e),
                    _ => None,
                })
                .collect(),
            _ => None,
        };
        let Some(phi) = phi else {
            errors.at(
                tail(&b.item),
                format!(
                    "this basis ends with an array of {} f64 values, `[..; {}]`",
                    b.len, b.len
                ),
            );
            ok = false;
            continue;
        };
        let name = &b.item.sig.ident;
        let kernel_name = format!("basis_{name}");
        let emitted = g.jacobian(&phi, x).and_then(|grad| {
            kernel::emit(
                g,
                Kernel {
                    name: kernel_name.clone(),
                    doc: format!("The basis `{name}` and its gradients (row `k`: `grad phi_k`)"),
                    inputs: vec![("x", x, true)],
                    outputs: vec![
                        ("phi", Out::Array(phi.clone())),
                        ("grad", Out::Matrix(grad)),
                    ],
                },
            )
        });
        match emitted {
            Ok(k) => parts.kernels.push(k),
            Err(e) => {
                internal(errors, &b.item, e);
                ok = false;
                continue;
            }
        }
        let ty = parse::camel(name);
        let kernel = format_ident!("{kernel_name}");
        let (nx_l, k_l) = (lit(nx), lit(b.len));
        let na = quote!(__costate::nalgebra);
        let doc = format!("The basis `{name}` of `V(x) = W' phi(x)`, with exact gradients.");
        parts.impls.push(quote! {
            #[doc = #doc]
            #[derive(Debug, Clone, Copy, Default, PartialEq)]
            pub struct #ty;
            impl #ty {
                /// Number of basis functions.
                pub const LEN: usize = #k_l;
            }
            __costate::__hjb_only! {
                impl __costate::hjb::basis::Basis<#nx_l> for #ty {
                    fn len(&self) -> usize {
                        #k_l
                    }
                    fn eval(&self, x: &#na::SVector<f64, #nx_l>, phi: &mut [f64], grad: &mut [#na::SVector<f64, #nx_l>]) {
                        let mut values = [0.0f64; #k_l];
                        let mut jac = #na::SMatrix::<f64, #k_l, #nx_l>::zeros();
                        kernels::#kernel(x, &mut values, &mut jac);
                        for (out, v) in phi.iter_mut().zip(values) {
                            *out = v;
                        }
                        for (k, out) in grad.iter_mut().enumerate().take(#k_l) {
                            *out = jac.row(k).transpose();
                        }
                    }
                }
            }
        });
    }
    ok.then_some(())
}
