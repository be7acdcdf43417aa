//! Expansion: the checked model is built into one graph, differentiated, and emitted as the
//! module the user declared (their items as plain Rust) plus the generated items: sizes,
//! names, array conversions, the plain discrete `step`, the straight-line kernels, and the
//! `costate::model` trait implementations that call them.

use costate_codegen::{Expr, ExprMatrix, Graph, SymmetricMatrix, integrate};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use syn::Item;

use crate::build::{Interp, Val, flatten, record};
use crate::errors::Errors;
use crate::kernel::{self, Kernel, Out};
use crate::parse::{self, CostKind, Derivatives, Discretisation, Integrator, Model, Role, Struct};

/// The whole macro on token streams: what `#[costate::model]` returns for `attr` and `item`.
pub fn expand(attr: TokenStream, item: TokenStream) -> TokenStream {
    match expansion(attr, item, Depth::Full) {
        Ok(tokens) | Err(tokens) => tokens,
    }
}

/// How far [`expansion`] goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Depth {
    /// The declaration parsed, its bodies interpreted and every check on the user's input
    /// made, nothing derived or emitted (a model with dynamics; a control-affine one is always
    /// expanded in full): what the fuzzer runs on most cases, as the derivatives and the
    /// emission cost about 8 times the checks (`fuzz.rs`).
    Checks,
    /// The whole expansion.
    Full,
}

/// The expansion to `depth`: `Ok` with the module (empty at [`Depth::Checks`]), or `Err` with
/// the errors as `compile_error!`s and the fallback module.
pub(crate) fn expansion(
    attr: TokenStream,
    item: TokenStream,
    depth: Depth,
) -> Result<TokenStream, TokenStream> {
    let mut errors = Errors::default();
    let Some(model) = parse::parse(attr, item, &mut errors) else {
        return Err(errors.to_compile_errors());
    };
    if errors.is_empty()
        && let Some(tokens) = generate(&model, &mut errors, depth)
        && errors.is_empty()
    {
        return Ok(tokens);
    }
    Err(fallback(&model, &errors))
}

/// On error: the errors, and the module with its structs and consts only, so code naming them
/// does not add a second wave of errors.
fn fallback(model: &Model, errors: &Errors) -> TokenStream {
    let m = &model.module;
    let (attrs, vis, ident) = (&m.attrs, &m.vis, &m.ident);
    let items = m
        .content
        .iter()
        .flat_map(|c| &c.1)
        .filter_map(|item| match item {
            Item::Struct(s) => {
                let mut s = s.clone();
                parse::strip(&mut s.attrs);
                s.fields.iter_mut().for_each(|f| parse::strip(&mut f.attrs));
                Some(quote!(#s))
            }
            Item::Const(c) => Some(quote!(#c)),
            _ => None,
        });
    let errors = errors.to_compile_errors();
    quote! {
        #errors
        #(#attrs)* #vis mod #ident { #(#items)* }
    }
}

fn lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// The model's items with the grammar's attributes removed and the derives added.
fn user_items(model: &Model) -> Vec<TokenStream> {
    let mut out = Vec::new();
    for item in model.module.content.iter().flat_map(|c| &c.1) {
        match item {
            Item::Struct(s) => {
                let role = model.struct_named(&s.ident.to_string()).map(|d| d.role);
                let mut s = s.clone();
                parse::strip(&mut s.attrs);
                s.fields.iter_mut().for_each(|f| parse::strip(&mut f.attrs));
                let default = match role {
                    Some(Role::State | Role::Control) => quote!(Default,),
                    _ => quote!(),
                };
                out.push(quote! {
                    #[derive(Debug, Clone, Copy, PartialEq, #default)]
                    #s
                });
            }
            Item::Fn(f) => {
                let mut f = f.clone();
                parse::strip(&mut f.attrs);
                out.push(match &model.robot {
                    Some(robot) => crate::robot::plain_frame_calls(quote!(#f), robot),
                    None => quote!(#f),
                });
            }
            other => out.push(quote!(#other)),
        }
    }
    out
}

/// Sizes, names, array conversions and (for parameters and cost inputs) `Default`.
fn struct_impls(s: &Struct) -> TokenStream {
    let ident = s.ident();
    let n = lit(s.len());
    let names = s.names();
    let mut k = 0usize;
    let mut reads = Vec::new();
    let mut builds = Vec::new();
    let mut defaults = Vec::new();
    for f in &s.fields {
        let name = &f.ident;
        match f.len {
            None => {
                let i = lit(k);
                reads.push(quote!(self.#name));
                builds.push(quote!(#name: a[#i]));
                let d = &f.default[0].expr;
                defaults.push(quote!(#name: #d));
                k += 1;
            }
            Some(len) => {
                let idx: Vec<Literal> = (0..len).map(lit).collect();
                let at: Vec<Literal> = (k..k + len).map(lit).collect();
                reads.extend(idx.iter().map(|i| quote!(self.#name[#i])));
                builds.push(quote!(#name: [#(a[#at]),*]));
                let d = f.default.iter().map(|d| &d.expr);
                defaults.push(quote!(#name: [#(#d),*]));
                k += len;
            }
        }
    }
    let na = quote!(__costate::nalgebra);
    let vectors = matches!(s.role, Role::State | Role::Control | Role::Params).then(|| {
        quote! {
            /// The entries as a nalgebra vector, in declaration order.
            pub fn to_vector(&self) -> #na::SVector<f64, #n> {
                #na::SVector::<f64, #n>::from(self.to_array())
            }
            /// From a nalgebra vector of the entries in declaration order.
            pub fn from_vector(v: &#na::SVector<f64, #n>) -> Self {
                Self::from_array(&v.data.0[0])
            }
        }
    });
    let default = matches!(s.role, Role::Params | Role::CostInputs).then(|| {
        quote! {
            impl Default for #ident {
                /// The declared defaults.
                // they are the user's expressions re-emitted as written: a user who writes
                // pi's digits means pi, and the lint would point at the attribute, not at them
                #[allow(clippy::approx_constant)]
                fn default() -> Self {
                    #ident { #(#defaults),* }
                }
            }
        }
    });
    quote! {
        impl #ident {
            /// Number of f64 entries.
            pub const LEN: usize = #n;
            /// Names of the entries, in declaration order (array fields as `q[0]`, `q[1]`, ..).
            pub const NAMES: [&'static str; #n] = [#(#names),*];
            /// The entries in declaration order.
            pub fn to_array(&self) -> [f64; #n] {
                [#(#reads),*]
            }
            /// From the entries in declaration order.
            #[allow(unused_variables)]
            pub fn from_array(a: &[f64; #n]) -> Self {
                #ident { #(#builds),* }
            }
            #vectors
        }
        #default
    }
}

/// Everything the graph gives: the kernels and the trait implementations.
#[derive(Default)]
pub(crate) struct Parts {
    pub(crate) kernels: Vec<TokenStream>,
    pub(crate) impls: Vec<TokenStream>,
}

fn generate(model: &Model, errors: &mut Errors, depth: Depth) -> Option<TokenStream> {
    let g = Graph::new();
    if model.dynamics.is_none() {
        // a control-affine system or bases only (`affine.rs`)
        return crate::affine::generate(&g, model, errors);
    }
    generate_in(&g, model, errors, depth)
}

fn generate_in<'g>(
    g: &'g Graph,
    model: &Model,
    errors: &mut Errors,
    depth: Depth,
) -> Option<TokenStream> {
    let state = model.by_role(Role::State)?;
    let control = model.by_role(Role::Control)?;
    let params = model.by_role(Role::Params);
    let dynamics = model.dynamics.as_ref()?;
    let (nx, nu, np) = (state.len(), control.len(), params.map_or(0, Struct::len));

    let x = g.symbols("x", nx);
    let u = g.symbols("u", nu);
    let p = g.symbols("p", np);
    let takes_p = dynamics.item.sig.inputs.len() == 3;
    let ps = params.map(|s| record(s, &p));
    let args = |xv: &[Expr<'g>], uv: &[Expr<'g>]| -> Vec<Val<'g>> {
        let mut a = vec![record(state, xv), record(control, uv)];
        a.extend(ps.clone().filter(|_| takes_p));
        a
    };
    // The body is interpreted once, at the symbols `x`, `u`: the continuous dynamics are
    // then applied at each integrator stage by substitution (`Function::call`).
    let mut rate = Vec::new();
    // a model declared by its Lagrangian: the state derivative derived from its energies
    let derived = crate::lagrangian::derived_rate(g, model, (&x, &u), ps.as_ref())
        .or_else(|| crate::robot::derived_rate(g, model, (&x, &u), ps.as_ref()));
    if model.affine.discretised.is_some() {
        // a control-affine model stepped through its drift: `f(x) + g(x) u`
        rate = crate::affine::rate(g, model, (&x, &u, &p), errors).unwrap_or_default();
    } else {
        match derived.unwrap_or_else(|| Interp::new(g, model).call(&dynamics.item, args(&x, &u))) {
            Ok(v @ Val::Rec(..)) if matches!(&v, Val::Rec(name, _) if state.ident() == name) => {
                flatten(&v, &mut rate);
            }
            Ok(other) => {
                let what = match other {
                    Val::F(_) => "an f64",
                    Val::Arr(_) => "an array",
                    _ => "another value",
                };
                errors.at(
                &dynamics.item.block,
                format!("the dynamics end with `{} {{ .. }}`, a value for every state; this body gives {what}", state.ident()),
            );
            }
            Err(e) => errors.push(e),
        }
    }
    // The costs are checked before anything is emitted, so all errors come at once.
    let mut cost_values = Vec::new();
    for cost in &model.costs {
        let inputs = cost
            .inputs
            .as_ref()
            .and_then(|i| model.struct_named(&i.to_string()));
        let c = g.symbols("c", inputs.map_or(0, Struct::len));
        let mut a = vec![record(state, &x)];
        if cost.kind == CostKind::Stage {
            a.push(record(control, &u));
        }
        a.extend(inputs.map(|s| record(s, &c)));
        match Interp::new(g, model).call(&cost.item, a) {
            Ok(value) if cost.residual.is_some() => {
                let residual = cost.residual.as_ref().map_or(0, |r| r.len);
                let Some(rows) = f64_rows(&value, residual) else {
                    errors.at(
                        tail(&cost.item.block),
                        format!("a residual cost ends with its {residual} rows `[r0, r1, ..]`, as `-> [f64; {residual}]` says; this body gives {}", gives(&value)),
                    );
                    continue;
                };
                let weights = residual_weights(g, cost, inputs, &c);
                // 0.5 r' W r, W diagonal
                let terms = rows.iter().zip(&weights).map(|(r, w)| *w * *r * *r);
                let value = 0.5 * g.sum(terms);
                cost_values.push((cost, c, value, Some((rows, weights))));
            }
            Ok(Val::F(v)) => cost_values.push((cost, c, v, None)),
            Ok(other) => errors.at(
                &cost.item.block,
                format!(
                    "a cost ends with one f64 value; this body gives {}",
                    kind_of(&other)
                ),
            ),
            Err(e) => errors.push(e),
        }
    }
    let constraint_values = constraint_rows(g, model, (state, control), (&x, &u), errors);
    if !errors.is_empty() {
        return None;
    }
    if depth == Depth::Checks {
        // a basis's and a state cost's value are checked where their kernels are emitted
        let mut unused = Parts::default();
        let system = crate::affine::system(g, model, &x, &mut unused, errors);
        let bases = crate::affine::bases(g, model, &x, &mut unused, errors);
        return system.and(bases).map(|()| TokenStream::new());
    }
    let ty = params.map_or_else(|| format_ident!("Model"), |s| s.ident().clone());
    let mut parts = Parts::default();
    let emitted = match dynamics.kind {
        Discretisation::Discrete => dynamics_parts(
            g,
            model,
            &ty,
            (&x, &u, &p),
            &rate,
            Mode::Discrete,
            &mut parts,
        )
        .map(|()| false),
        Discretisation::Continuous {
            integrator,
            derivatives,
        } => {
            // a step the macro cannot fold (a const from outside the model) leaves the
            // derivatives to the run-time integrator; the parser refused it with `unrolled`
            let dt = model.dt().and_then(|dt| dt.value);
            match (derivatives, dt) {
                (Some(d), _) => Ok(d),
                (None, None) => Ok(Derivatives::Stages),
                (None, Some(_)) => default_derivatives(g, &rate),
            }
            .and_then(|derivatives| match (derivatives, dt) {
                (Derivatives::Unrolled, Some(dt)) => {
                    let step = unrolled_step(g, integrator, dt, (&x, &u), &rate)?;
                    let mode = Mode::Discrete;
                    dynamics_parts(g, model, &ty, (&x, &u, &p), &step, mode, &mut parts)
                        .map(|()| false)
                }
                _ => {
                    let mode = Mode::Stages { integrator };
                    dynamics_parts(g, model, &ty, (&x, &u, &p), &rate, mode, &mut parts)
                        .map(|()| true)
                }
            })
        }
    };
    // a Lagrangian model's derived state derivative as a plain fn (and its kernel, unless stage
    // mode emitted the ODE's already)
    let emitted = emitted.and_then(|stage_mode| {
        let items = crate::lagrangian::rate_items(g, model, (&x, &u, &p), &rate, stage_mode)?;
        if let Some((kernel, plain)) = items {
            parts.kernels.extend(kernel);
            parts.impls.push(plain);
        }
        if let Some((kernels, methods)) =
            crate::lagrangian::mechanics_items(g, model, &ty, (&x, &p))?
        {
            parts.kernels.extend(kernels);
            parts.impls.push(methods);
        }
        if let Some(robot) = &model.robot {
            let (kernel, plain) = crate::robot::items(g, robot, &x)?;
            parts.kernels.push(kernel);
            parts.impls.push(plain);
        }
        Ok(())
    });
    if let Err(e) = emitted {
        errors.at(
            &dynamics.item.sig.ident,
            format!("internal error of costate-codegen: {e}"),
        );
        return None;
    }
    for (cost, c, value, residual) in cost_values {
        let residual = residual.as_ref().map(|(r, w)| (&r[..], &w[..]));
        if let Err(e) = cost_parts(g, cost, (&x, &u, &c), value, &mut parts)
            .and_then(|()| residual_parts(g, cost, (&x, &u, &c), residual, &mut parts))
        {
            errors.at(
                &cost.item.sig.ident,
                format!("internal error of costate-codegen: {e}"),
            );
            return None;
        }
    }

    for (constraint, c, rows) in constraint_values {
        if let Err(e) = constraint_parts(g, constraint, (&x, &u, &c), &rows, &mut parts) {
            errors.at(
                &constraint.item.sig.ident,
                format!("internal error of costate-codegen: {e}"),
            );
            return None;
        }
    }
    crate::affine::system(g, model, &x, &mut parts, errors)?;
    crate::affine::bases(g, model, &x, &mut parts, errors)?;
    if model.affine.discretised.is_some() {
        parts.impls.push(crate::affine::plain_rate(model));
    }
    let plain_step = plain_step(model, state, control, params, dynamics.kind);
    Some(module(model, (nx, nu, np), plain_step, parts))
}

/// The emitted module: the user's items, the sizes, the structs' impls, the unit structs,
/// the plain step, the kernels and the trait implementations.
pub(crate) fn module(
    model: &Model,
    (nx, nu, np): (usize, usize, usize),
    plain_step: TokenStream,
    parts: Parts,
) -> TokenStream {
    let params = model.by_role(Role::Params);
    let m = &model.module;
    let (attrs, vis, ident) = (&m.attrs, &m.vis, &m.ident);
    let items = user_items(model);
    let structs = model.structs.iter().map(struct_impls);
    let (nx_l, nu_l, np_l) = (lit(nx), lit(nu), lit(np));
    let model_type = match params {
        None => quote! {
            /// The model (it has no run-time parameters).
            #[derive(Debug, Clone, Copy, Default, PartialEq)]
            pub struct Model;
        },
        Some(p) => {
            let p = p.ident();
            let doc = format!("The model: `{p}`, whose fields are its run-time parameters.");
            quote! {
                #[doc = #doc]
                pub type Model = #p;
            }
        }
    };
    let step = model.dt().map(|dt| {
        let value = &dt.expr;
        // a step the macro could not fold is checked where the compiler evaluates it
        let check = dt.value.is_none().then(|| {
            quote::quote_spanned! {syn::spanned::Spanned::span(&dt.expr)=>
                const _: () = ::core::assert!(DT > 0.0 && DT.is_finite(), "the step `dt` must be positive");
            }
        });
        quote! {
            /// The step of the discrete-time model (s), the `dt` it declares.
            pub const DT: f64 = #value;
            #check
        }
    });
    let costs = model.costs.iter().map(|c| {
        let what = match (c.kind, c.residual.is_some()) {
            (CostKind::Stage, false) => "stage cost",
            (CostKind::Terminal, false) => "terminal cost",
            (CostKind::Stage, true) => "stage residual cost",
            (CostKind::Terminal, true) => "terminal residual cost",
        };
        (what, c.inputs.as_ref(), &c.item)
    });
    let constraints = model.constraints.iter().map(|c| {
        let what = match c.kind {
            CostKind::Stage => "stage constraint",
            CostKind::Terminal => "terminal constraint",
        };
        (what, c.inputs.as_ref(), &c.item)
    });
    let cost_types = costs.chain(constraints).map(|(what, inputs, item)| {
        let (name, f) = (parse::camel(&item.sig.ident), &item.sig.ident);
        match inputs {
            None => {
                let doc = format!("The {what} `{f}` (it has no run-time inputs).");
                quote! {
                    #[doc = #doc]
                    #[derive(Debug, Clone, Copy, Default, PartialEq)]
                    pub struct #name;
                }
            }
            Some(inputs) => {
                let doc = format!("The {what} `{f}` of its run-time inputs.");
                let new_doc = format!("The {what} `{f}` of `inputs`.");
                let field_doc = format!("What the body reads as its `&{inputs}` argument.");
                quote! {
                    #[doc = #doc]
                    #[derive(Debug, Clone, Copy, Default, PartialEq)]
                    pub struct #name {
                        #[doc = #field_doc]
                        pub inputs: #inputs,
                    }
                    impl #name {
                        #[doc = #new_doc]
                        pub const fn new(inputs: #inputs) -> Self {
                            Self { inputs }
                        }
                    }
                }
            }
        }
    });
    let Parts { kernels, impls } = parts;
    // The user's bodies and the plain kernels call f64's methods (`x.sin()`), which only std
    // has. A crate without std still finds them through these traits (nalgebra's, over libm
    // without std); with std the inherent methods take precedence and the imports go unused.
    // Imported unconditionally, not by this crate's `std` feature: Cargo's feature
    // unification can give the macro `std` while the calling crate is `no_std`.
    let float_methods = quote! {
        #[allow(unused_imports)]
        use __costate::nalgebra::{ComplexField as _, RealField as _};
    };
    // the runtime crate, by the path `crate = ..` gives (a renamed dependency), in one place
    let krate = &model.krate;
    quote! {
        #(#attrs)*
        #vis mod #ident {
            #[allow(unused_imports)]
            use #krate as __costate;
            #float_methods
            #(#items)*
            /// Number of states.
            pub const NX: usize = #nx_l;
            /// Number of controls.
            pub const NU: usize = #nu_l;
            /// Number of run-time parameters.
            pub const NP: usize = #np_l;
            #step
            #(#structs)*
            #model_type
            #(#cost_types)*
            #plain_step
            /// The straight-line functions the macro emitted (values and exact derivatives,
            /// written into the nalgebra matrices the traits hand in), each in a fused
            /// variant for targets with hardware FMA and a plain one; the trait
            /// implementations call them.
            pub mod kernels {
                #[allow(unused_imports)]
                use super::__costate;
                #float_methods
                #(#kernels)*
            }
            #(#impls)*
        }
    }
}

fn kind_of(v: &Val<'_>) -> &'static str {
    match v {
        Val::F(_) => "an f64",
        Val::I(_) => "an integer",
        Val::Arr(_) => "an array",
        Val::Rec(..) => "a struct",
        Val::Tup(_) => "a tuple",
        Val::Unit => "no value (the last statement ends with `;`)",
    }
}

/// The ODE's operation count (its `rate` kernel's) above which continuous dynamics default
/// to `derivatives = stages`: between the closed-form 2-link arm (33, unrolled) and the
/// 2-link chain written by its mass matrix (57, stages). The measurements behind it (both
/// modes' expansion times and ns per call) are in the grammar docs on `model`.
pub(crate) const STAGES_ABOVE_ODE_OPS: usize = 45;

/// The default derivatives mode of a continuous model whose ODE is `rate`, by
/// [`STAGES_ABOVE_ODE_OPS`].
fn default_derivatives<'g>(
    g: &'g Graph,
    rate: &[Expr<'g>],
) -> costate_codegen::Result<Derivatives> {
    // counted as the `rate` kernel would be emitted (its `RATE_OPS` in stage mode)
    let ops = g.op_count(&g.emission_form(rate)?)?.total();
    Ok(if ops > STAGES_ABOVE_ODE_OPS {
        Derivatives::Stages
    } else {
        Derivatives::Unrolled
    })
}

/// The integrator's step as expressions, the ODE `rate` applied at each stage by substitution.
fn unrolled_step<'g>(
    g: &'g Graph,
    integrator: Integrator,
    dt: f64,
    (x, u): (&[Expr<'g>], &[Expr<'g>]),
    rate: &[Expr<'g>],
) -> costate_codegen::Result<Vec<Expr<'g>>> {
    let nx = x.len();
    let ode = g.function(&[x, u], rate)?;
    match integrator {
        Integrator::Euler => integrate::euler(&ode, x, u, dt),
        Integrator::Rk4 => integrate::rk4(&ode, x, u, dt),
        Integrator::SemiImplicitEuler => {
            // the velocities first, then the positions at the new velocities
            let h = nx / 2;
            let v_next: Vec<Expr<'_>> = (h..nx).map(|i| x[i] + dt * rate[i]).collect();
            let mid: Vec<Expr<'_>> = x[..h].iter().chain(&v_next).copied().collect();
            let k2 = ode.call(&[&mid, u])?;
            Ok((0..h).map(|i| x[i] + dt * k2[i]).chain(v_next).collect())
        }
    }
}

/// What the dynamics kernels are of.
#[derive(Clone, Copy)]
enum Mode {
    /// The discrete step itself (discrete dynamics, or continuous ones unrolled): the traits
    /// call its kernels directly.
    Discrete,
    /// The continuous ODE: the kernels are its own, the traits call the runtime integrator.
    Stages { integrator: Integrator },
}

/// Names and docs of the dynamics kernels in one mode.
struct Names {
    value: &'static str,
    jacobians: &'static str,
    hessian: &'static str,
    parameters: &'static str,
    weight: &'static str,
    docs: [&'static str; 4],
}

impl Mode {
    fn names(self) -> Names {
        match self {
            Mode::Discrete => Names {
                value: "step",
                jacobians: "linearize",
                hessian: "lambda_hessian",
                parameters: "parameter_jacobian",
                weight: "lambda",
                docs: [
                    "The discrete step `x+ = F(x, u, p)`",
                    "The step and its Jacobians `fx`, `fu`",
                    "The blocks `hxx`, `hux`, `huu` of `d^2 (lambda' F) / d(x, u)^2`",
                    "The parameter Jacobian `fp = dF/dp`",
                ],
            },
            Mode::Stages { .. } => Names {
                value: "rate",
                jacobians: "rate_jacobians",
                hessian: "rate_lambda_hessian",
                parameters: "rate_parameter_jacobian",
                weight: "mu",
                docs: [
                    "The continuous dynamics `xdot = f(x, u, p)`",
                    "The rate and its Jacobians `fx`, `fu`",
                    "The blocks `hxx`, `hux`, `huu` of `d^2 (mu' f) / d(x, u)^2`",
                    "The parameter Jacobian `fp = df/dp`",
                ],
            },
        }
    }
}

type Symbols<'a, 'g> = (&'a [Expr<'g>], &'a [Expr<'g>], &'a [Expr<'g>]);

/// The dynamics kernels of `map` (the discrete step, or the ODE in stage mode) and the trait
/// implementations on `ty` that call them.
fn dynamics_parts<'g>(
    g: &'g Graph,
    model: &Model,
    ty: &syn::Ident,
    (x, u, p): Symbols<'_, 'g>,
    map: &[Expr<'g>],
    mode: Mode,
    parts: &mut Parts,
) -> costate_codegen::Result<()> {
    let (nx, nu, np) = (x.len(), u.len(), p.len());
    let names = mode.names();
    let value_out = match mode {
        Mode::Discrete => "next",
        Mode::Stages { .. } => "xdot",
    };
    let lam = g.symbols("lam", nx);
    let inputs = |with_lambda: bool| {
        let mut i = vec![("x", x, true), ("u", u, true)];
        if np > 0 {
            i.push(("p", p, false));
        }
        if with_lambda {
            i.push((names.weight, &lam[..], true));
        }
        i
    };
    let xu: Vec<Expr<'g>> = x.iter().chain(u).copied().collect();

    parts.kernels.push(kernel::emit(
        g,
        Kernel {
            name: names.value.into(),
            doc: names.docs[0].into(),
            inputs: inputs(false),
            outputs: vec![(value_out, Out::Vector(map.to_vec()))],
        },
    )?);
    let jac = g.jacobian(map, &xu)?;
    let block = |m: &ExprMatrix<'g>, rows: std::ops::Range<usize>, cols| {
        m.block(rows, cols)
            .ok_or(costate_codegen::Error::LengthMismatch {
                context: "costate-model-dsl: a block of a derivative",
                expected: nx + nu,
                found: m.cols(),
            })
    };
    parts.kernels.push(kernel::emit(
        g,
        Kernel {
            name: names.jacobians.into(),
            doc: names.docs[1].into(),
            inputs: inputs(false),
            outputs: vec![
                (value_out, Out::Vector(map.to_vec())),
                ("fx", Out::Matrix(block(&jac, 0..nx, 0..nx)?)),
                ("fu", Out::Matrix(block(&jac, 0..nx, nx..nx + nu)?)),
            ],
        },
    )?);
    let h = g.lambda_hessian(map, &lam, &xu)?;
    let (hxx, hux, huu) = hessian_blocks(&h, nx)?;
    parts.kernels.push(kernel::emit(
        g,
        Kernel {
            name: names.hessian.into(),
            doc: names.docs[2].into(),
            inputs: inputs(true),
            outputs: vec![
                ("hxx", Out::Symmetric(hxx)),
                ("hux", Out::Matrix(hux)),
                ("huu", Out::Symmetric(huu)),
            ],
        },
    )?);
    if np > 0 {
        // Few columns: forward mode is the natural method, and trying the others (as
        // `jacobian` does) costs expansion time for a kernel off the solvers' hot path.
        let jp = g.jacobian_by(map, p, costate_codegen::JacobianMethod::Forward)?;
        parts.kernels.push(kernel::emit(
            g,
            Kernel {
                name: names.parameters.into(),
                doc: names.docs[3].into(),
                inputs: inputs(false),
                outputs: vec![("fp", Out::Matrix(jp))],
            },
        )?);
    }
    if np > 0 {
        parts.impls.push(parameters_impl(model, ty, np));
    }
    parts.impls.push(match mode {
        Mode::Discrete => discrete_impls(model, ty, (nx, nu, np)),
        Mode::Stages { integrator } => {
            // `qdot = v` symbol for symbol: the positions' rates are the velocities themselves
            let half = nx / 2;
            let mechanical = nx.is_multiple_of(2) && map[..half] == x[half..];
            stage_impls(model, ty, (nx, nu, np), integrator, mechanical)
        }
    });
    Ok(())
}

/// The declared names of the states, controls and parameters.
fn declared_names(model: &Model) -> [Vec<String>; 3] {
    [Role::State, Role::Control, Role::Params]
        .map(|role| model.by_role(role).map(|s| s.names()).unwrap_or_default())
}

/// `Parameters` on the model type: once, whichever parametric families the mode implements
/// (stage mode has both the ODE's and the discrete map's), so `model.parameters()` names one
/// method.
fn parameters_impl(model: &Model, ty: &syn::Ident, np: usize) -> TokenStream {
    let na = quote!(__costate::nalgebra);
    let np_l = lit(np);
    let [_, _, names] = declared_names(model);
    quote! {
        impl __costate::model::Parameters<#np_l> for #ty {
            const PARAMETER_NAMES: [&'static str; #np_l] = [#(#names),*];
            fn parameters(&self) -> #na::SVector<f64, #np_l> {
                self.to_vector()
            }
            fn set_parameters(&mut self, p: &#na::SVector<f64, #np_l>) {
                *self = Self::from_vector(p);
            }
        }
    }
}

/// One family of model traits: the discrete map's (`Dynamics`, `SecondOrderDynamics`,
/// `ParametricDynamics`) or the ODE's (`Ode`, `SecondOrderOde`, `ParametricOde`), with the
/// names of their methods.
struct TraitFamily {
    /// The first-order, second-order and parametric traits.
    traits: [TokenStream; 3],
    /// The value, Jacobians, lambda-Hessian and parameter-Jacobian methods.
    methods: [&'static str; 4],
    /// The name of the lambda-Hessian's weight argument.
    weight: &'static str,
    /// Whether the first-order trait carries the state and control names.
    names: bool,
    /// Further items of the first-order trait's implementation.
    first_items: TokenStream,
    /// Further items of the second-order trait's implementation.
    second_items: TokenStream,
}

impl TraitFamily {
    fn dynamics() -> Self {
        let tr = quote!(__costate::model);
        Self {
            traits: [
                quote!(#tr::Dynamics),
                quote!(#tr::SecondOrderDynamics),
                quote!(#tr::ParametricDynamics),
            ],
            methods: ["step", "linearize", "lambda_hessian", "parameter_jacobian"],
            weight: "lambda",
            names: true,
            first_items: TokenStream::new(),
            second_items: TokenStream::new(),
        }
    }

    fn ode() -> Self {
        let ode = quote!(__costate::model::ode);
        Self {
            traits: [
                quote!(#ode::Ode),
                quote!(#ode::SecondOrderOde),
                quote!(#ode::ParametricOde),
            ],
            methods: [
                "rate",
                "rate_jacobians",
                "rate_lambda_hessian",
                "rate_parameter_jacobian",
            ],
            weight: "mu",
            names: false,
            first_items: TokenStream::new(),
            second_items: TokenStream::new(),
        }
    }
}

/// The bodies of a family's four methods (value, Jacobians, lambda-Hessian, parameter
/// Jacobian), over the arguments the signatures name (`x`, `u`, the weight, `fx`, `fu`, `hxx`,
/// `hux`, `huu`, `fp`).
type Bodies = [TokenStream; 4];

/// A family's implementations on the model type `ty`: the first- and second-order traits,
/// and the parametric one (its Jacobian; the values are [`parameters_impl`]'s) if the model
/// has parameters.
fn trait_impls(
    model: &Model,
    ty: &syn::Ident,
    (nx, nu, np): (usize, usize, usize),
    family: &TraitFamily,
    [value, jacobians, hessian, parameters]: Bodies,
) -> TokenStream {
    let na = quote!(__costate::nalgebra);
    let (nx_l, nu_l) = (lit(nx), lit(nu));
    let [first, second, parametric] = &family.traits;
    let [f_value, f_jacobians, f_hessian, f_parameters] =
        family.methods.map(|m| format_ident!("{m}"));
    let weight = format_ident!("{}", family.weight);
    let [state, control, _] = declared_names(model);
    let names = family.names.then(|| {
        quote! {
            const STATE_NAMES: [&'static str; #nx_l] = [#(#state),*];
            const CONTROL_NAMES: [&'static str; #nu_l] = [#(#control),*];
        }
    });
    let (first_items, second_items) = (&family.first_items, &family.second_items);
    // the methods are thin (a kernel call, or an integrator's sweep around the ODE's kernels):
    // inlined into the solvers' sweeps, which run in the CPU's widest build, so are the
    // sweeps' own products
    let mut out = quote! {
        impl #first<#nx_l, #nu_l> for #ty {
            #names
            #first_items
            #[inline(always)]
            fn #f_value(&self, x: &#na::SVector<f64, #nx_l>, u: &#na::SVector<f64, #nu_l>) -> #na::SVector<f64, #nx_l> {
                #value
            }
            #[inline(always)]
            fn #f_jacobians(
                &self,
                x: &#na::SVector<f64, #nx_l>,
                u: &#na::SVector<f64, #nu_l>,
                fx: &mut #na::SMatrix<f64, #nx_l, #nx_l>,
                fu: &mut #na::SMatrix<f64, #nx_l, #nu_l>,
            ) -> #na::SVector<f64, #nx_l> {
                #jacobians
            }
        }
        impl #second<#nx_l, #nu_l> for #ty {
            #[inline(always)]
            fn #f_hessian(
                &self,
                x: &#na::SVector<f64, #nx_l>,
                u: &#na::SVector<f64, #nu_l>,
                #weight: &#na::SVector<f64, #nx_l>,
                hxx: &mut #na::SMatrix<f64, #nx_l, #nx_l>,
                hux: &mut #na::SMatrix<f64, #nu_l, #nx_l>,
                huu: &mut #na::SMatrix<f64, #nu_l, #nu_l>,
            ) {
                #hessian
            }
            #second_items
        }
    };
    if np > 0 {
        let np_l = lit(np);
        out.extend(quote! {
            impl #parametric<#nx_l, #nu_l, #np_l> for #ty {
                fn #f_parameters(
                    &self,
                    x: &#na::SVector<f64, #nx_l>,
                    u: &#na::SVector<f64, #nu_l>,
                    fp: &mut #na::SMatrix<f64, #nx_l, #np_l>,
                ) {
                    #parameters
                }
            }
        });
    }
    out
}

/// Bodies that call the family's kernels of the same names (`kernels::step`, ..), with the
/// parameters read from `self` and the value written into `out`.
fn kernel_bodies(family: &TraitFamily, nx: usize, np: usize, out: &str) -> Bodies {
    let na = quote!(__costate::nalgebra);
    let nx_l = lit(nx);
    let p_let = (np > 0).then(|| quote!(let p = self.to_array();));
    let p_arg = (np > 0).then(|| quote!(&p,));
    let [value, jacobians, hessian, parameters] = family.methods.map(|m| format_ident!("{m}"));
    let weight = format_ident!("{}", family.weight);
    let out = format_ident!("{out}");
    [
        quote! {
            #p_let
            let mut #out = #na::SVector::<f64, #nx_l>::zeros();
            kernels::#value(x, u, #p_arg &mut #out);
            #out
        },
        quote! {
            #p_let
            let mut #out = #na::SVector::<f64, #nx_l>::zeros();
            kernels::#jacobians(x, u, #p_arg &mut #out, fx, fu);
            #out
        },
        quote! {
            #p_let
            kernels::#hessian(x, u, #p_arg #weight, hxx, hux, huu);
        },
        quote! {
            let p = self.to_array();
            kernels::#parameters(x, u, &p, fp);
        },
    ]
}

/// The traits on the discrete step's kernels.
fn discrete_impls(model: &Model, ty: &syn::Ident, sizes: (usize, usize, usize)) -> TokenStream {
    let family = TraitFamily::dynamics();
    let bodies = kernel_bodies(&family, sizes.0, sizes.2, "next");
    trait_impls(model, ty, sizes, &family, bodies)
}

/// The ODE traits on the ODE's kernels, and the discrete-map traits through the runtime's
/// integrator (`costate::model::ode`), which propagates sensitivities through the stages.
fn stage_impls(
    model: &Model,
    ty: &syn::Ident,
    sizes: (usize, usize, usize),
    integrator: Integrator,
    mechanical: bool,
) -> TokenStream {
    let ode = quote!(__costate::model::ode);
    let scheme = match integrator {
        Integrator::Euler => quote!(#ode::Integrator::Euler),
        Integrator::SemiImplicitEuler => quote!(#ode::Integrator::SemiImplicitEuler),
        Integrator::Rk4 => quote!(#ode::Integrator::Rk4),
    };
    // the emitted `DT`: a run-time value for the integrator, so it may be a const the macro
    // cannot see
    let dt = quote!(DT);
    let mut family = TraitFamily::ode();
    if mechanical {
        // semi-implicit Euler then runs one stage of two (`costate::model::ode::Ode`)
        family.first_items = quote! {
            fn position_rates_are_velocities(&self) -> bool {
                true
            }
        };
    }
    let bodies = kernel_bodies(&family, sizes.0, sizes.2, "xdot");
    let mut out = trait_impls(model, ty, sizes, &family, bodies);
    let through_stages = [
        quote!(#scheme.step(self, #dt, x, u)),
        quote!(#scheme.linearize(self, #dt, x, u, fx, fu)),
        quote!(#scheme.lambda_hessian(self, #dt, x, u, lambda, hxx, hux, huu);),
        quote!(#scheme.parameter_jacobian(self, #dt, x, u, fp);),
    ];
    let mut discrete = TraitFamily::dynamics();
    // what DDP's derivative pass leaves for its backward pass (`StageSensitivities`)
    let (na, nx, nu) = (quote!(__costate::nalgebra), lit(sizes.0), lit(sizes.1));
    discrete.second_items = quote! {
        fn keeps_stage_sensitivities(&self) -> bool {
            #scheme.keeps_sensitivities(self)
        }
        #[inline(always)]
        fn linearize_keeping(
            &self,
            x: &#na::SVector<f64, #nx>,
            u: &#na::SVector<f64, #nu>,
            fx: &mut #na::SMatrix<f64, #nx, #nx>,
            fu: &mut #na::SMatrix<f64, #nx, #nu>,
            kept: &mut #ode::StageSensitivities<#nx, #nu>,
        ) -> #na::SVector<f64, #nx> {
            #scheme.linearize_keeping(self, #dt, x, u, fx, fu, kept)
        }
        #[inline(always)]
        fn lambda_hessian_kept(
            &self,
            x: &#na::SVector<f64, #nx>,
            u: &#na::SVector<f64, #nu>,
            lambda: &#na::SVector<f64, #nx>,
            kept: &#ode::StageSensitivities<#nx, #nu>,
            hxx: &mut #na::SMatrix<f64, #nx, #nx>,
            hux: &mut #na::SMatrix<f64, #nu, #nx>,
            huu: &mut #na::SMatrix<f64, #nu, #nu>,
        ) {
            #scheme.lambda_hessian_kept(self, #dt, x, u, lambda, kept, hxx, hux, huu);
        }
    };
    out.extend(trait_impls(model, ty, sizes, &discrete, through_stages));
    out
}

/// The kernel inputs of a cost, residual or constraint body (`x`, `u` at a stage, `c` where it
/// has inputs) and the symbols it is differentiated in (`x`, then `u` at a stage).
fn body_arguments<'a, 'g>(
    (x, u, c): Symbols<'a, 'g>,
    stage: bool,
) -> (Vec<kernel::Input<'a, 'g>>, Vec<Expr<'g>>) {
    let mut args = vec![("x", x, true)];
    let mut wrt = x.to_vec();
    if stage {
        args.push(("u", u, true));
        wrt.extend_from_slice(u);
    }
    if !c.is_empty() {
        args.push(("c", c, false));
    }
    (args, wrt)
}

/// The `(x, x)`, `(u, x)` and `(u, u)` blocks of a symmetric matrix over `(x, u)`.
fn hessian_blocks<'g>(
    h: &SymmetricMatrix<'g>,
    nx: usize,
) -> costate_codegen::Result<(SymmetricMatrix<'g>, ExprMatrix<'g>, SymmetricMatrix<'g>)> {
    let n = h.dim();
    let missing = costate_codegen::Error::LengthMismatch {
        context: "costate-model-dsl: a block of a Hessian",
        expected: nx,
        found: n,
    };
    match (
        h.principal(0..nx),
        h.block(nx..n, 0..nx),
        h.principal(nx..n),
    ) {
        (Some(xx), Some(ux), Some(uu)) => Ok((xx, ux, uu)),
        _ => Err(missing),
    }
}

fn cost_parts<'g>(
    g: &'g Graph,
    cost: &parse::Cost,
    (x, u, c): Symbols<'_, 'g>,
    value: Expr<'g>,
    parts: &mut Parts,
) -> costate_codegen::Result<()> {
    let stage = cost.kind == CostKind::Stage;
    let name = &cost.item.sig.ident;
    let ty = parse::camel(name);
    let (nx, nu) = (x.len(), u.len());
    let (args, wrt) = body_arguments((x, u, c), stage);
    parts.kernels.push(kernel::emit(
        g,
        Kernel {
            name: format!("{name}_value"),
            doc: format!("The value of the cost `{name}`"),
            inputs: args.clone(),
            outputs: vec![("value", Out::Array(vec![value]))],
        },
    )?);
    let grad = g.gradient(value, &wrt)?;
    let hess = g.hessian(value, &wrt)?;
    let (lxx, lux, luu) = hessian_blocks(&hess, nx)?;
    let mut outputs = vec![
        ("value", Out::Array(vec![value])),
        ("lx", Out::Vector(grad[..nx].to_vec())),
    ];
    if stage {
        outputs.push(("lu", Out::Vector(grad[nx..].to_vec())));
    }
    outputs.push(("lxx", Out::Symmetric(lxx)));
    if stage {
        outputs.push(("lux", Out::Matrix(lux)));
        outputs.push(("luu", Out::Symmetric(luu)));
    }
    parts.kernels.push(kernel::emit(
        g,
        Kernel {
            name: format!("{name}_derivatives"),
            doc: format!("The value, gradient and Hessian of the cost `{name}`"),
            inputs: args,
            outputs,
        },
    )?);
    let na = quote!(__costate::nalgebra);
    let tr = quote!(__costate::model);
    let (nx_l, nu_l) = (lit(nx), lit(nu));
    let c_let = (!c.is_empty()).then(|| quote!(let c = self.inputs.to_array();));
    let c_arg = (!c.is_empty()).then(|| quote!(&c,));
    let (vname, dname) = (
        format_ident!("{name}_value"),
        format_ident!("{name}_derivatives"),
    );
    if stage {
        parts.impls.push(quote! {
            impl #tr::StageCost<#nx_l, #nu_l> for #ty {
                fn value(&self, _t: usize, x: &#na::SVector<f64, #nx_l>, u: &#na::SVector<f64, #nu_l>) -> f64 {
                    #c_let
                    let mut value = [0.0f64; 1];
                    kernels::#vname(x, u, #c_arg &mut value);
                    value[0]
                }
                fn derivatives(
                    &self,
                    _t: usize,
                    x: &#na::SVector<f64, #nx_l>,
                    u: &#na::SVector<f64, #nu_l>,
                    d: &mut #tr::StageDerivatives<#nx_l, #nu_l>,
                ) -> f64 {
                    #c_let
                    let mut value = [0.0f64; 1];
                    kernels::#dname(x, u, #c_arg &mut value, &mut d.lx, &mut d.lu, &mut d.lxx, &mut d.lux, &mut d.luu);
                    value[0]
                }
            }
        });
    } else {
        parts.impls.push(quote! {
            impl #tr::TerminalCost<#nx_l> for #ty {
                fn value(&self, x: &#na::SVector<f64, #nx_l>) -> f64 {
                    #c_let
                    let mut value = [0.0f64; 1];
                    kernels::#vname(x, #c_arg &mut value);
                    value[0]
                }
                fn derivatives(&self, x: &#na::SVector<f64, #nx_l>, d: &mut #tr::TerminalDerivatives<#nx_l>) -> f64 {
                    #c_let
                    let mut value = [0.0f64; 1];
                    kernels::#dname(x, #c_arg &mut value, &mut d.lx, &mut d.lxx);
                    value[0]
                }
            }
        });
    }
    Ok(())
}

/// A constraint with what its body gives: the inputs' symbols, the rows.
type ConstraintRows<'m, 'g> = (&'m parse::Constraint, Vec<Expr<'g>>, Vec<Expr<'g>>);

/// Interprets each constraint at the symbols `x`, `u` (and its inputs'): its rows, each
/// checked to be a function of the state or the control (a row that is not would be one no
/// solver can change). Every mistake is reported at its token.
fn constraint_rows<'m, 'g>(
    g: &'g Graph,
    model: &'m Model,
    (state, control): (&Struct, &Struct),
    (x, u): (&[Expr<'g>], &[Expr<'g>]),
    errors: &mut Errors,
) -> Vec<ConstraintRows<'m, 'g>> {
    let mut out = Vec::new();
    for constraint in &model.constraints {
        let inputs = (constraint.inputs.as_ref()).and_then(|i| model.struct_named(&i.to_string()));
        let c = g.symbols("c", inputs.map_or(0, Struct::len));
        let stage = constraint.kind == CostKind::Stage;
        let mut a = vec![record(state, x)];
        if stage {
            a.push(record(control, u));
        }
        a.extend(inputs.map(|s| record(s, &c)));
        let body = &constraint.item.block;
        let value = match Interp::new(g, model).call(&constraint.item, a) {
            Ok(v) => v,
            Err(e) => {
                errors.push(e);
                continue;
            }
        };
        let n = constraint.len;
        let Some(rows) = f64_rows(&value, n) else {
            errors.at(
                tail(body),
                format!("a constraint ends with its {n} rows `[c0, c1, ..]`, as `-> [f64; {n}]` says; this body gives {}", gives(&value)),
            );
            continue;
        };
        let (_, wrt) = body_arguments((x, u, &[]), stage);
        let what = if stage {
            "the state or the control"
        } else {
            "the state"
        };
        for (i, row) in rows.iter().enumerate() {
            // exact: a row is constant in (x, u) iff its gradient simplifies to zeros
            let constant = g
                .gradient(*row, &wrt)
                .is_ok_and(|d| d.iter().all(Expr::is_zero));
            if constant {
                errors.at(
                    row_token(body, i),
                    format!("row {i} of this constraint does not depend on {what}: no solver can change it; remove it or make it a function of the arguments"),
                );
            }
        }
        out.push((constraint, c, rows));
    }
    out
}

/// The entries of an array of `n` f64 values.
fn f64_rows<'g>(value: &Val<'g>, n: usize) -> Option<Vec<Expr<'g>>> {
    let Val::Arr(items) = value else {
        return None;
    };
    let rows: Option<Vec<Expr<'g>>> = items
        .iter()
        .map(|v| match v {
            Val::F(e) => Some(*e),
            _ => None,
        })
        .collect();
    rows.filter(|r| r.len() == n)
}

/// What a body gives, for an error saying it is not the declared array.
fn gives(value: &Val<'_>) -> String {
    match value {
        Val::Arr(items) if items.iter().all(|v| matches!(v, Val::F(_))) => {
            format!("an array of {} f64s", items.len())
        }
        Val::Arr(items) => format!("an array of {} values, not all f64", items.len()),
        other => kind_of(other).to_string(),
    }
}

/// The diagonal of a residual cost's weight: its constants, or the symbols of its inputs'
/// weight field.
fn residual_weights<'g>(
    g: &'g Graph,
    cost: &parse::Cost,
    inputs: Option<&Struct>,
    c: &[Expr<'g>],
) -> Vec<Expr<'g>> {
    match cost.residual.as_ref().map(|r| &r.weights) {
        Some(parse::Weights::Fixed(w, _)) => w.iter().map(|&v| g.constant(v)).collect(),
        Some(parse::Weights::Field(field)) => {
            let mut at = 0;
            for f in inputs.map_or(&[][..], |s| &s.fields[..]) {
                let len = f.len.unwrap_or(1);
                if f.ident == *field {
                    return c[at..at + len].to_vec();
                }
                at += len;
            }
            Vec::new()
        }
        None => Vec::new(),
    }
}

/// A residual cost's kernels (`{name}_residual`: `r`; `{name}_residual_jacobians`: `r`,
/// `rx`, `ru`) and its `StageResidual` or `TerminalResidual` implementation, beside the
/// `StageCost` / `TerminalCost` of `0.5 r' W r` that `cost_parts` emits.
fn residual_parts<'g>(
    g: &'g Graph,
    cost: &parse::Cost,
    (x, u, c): Symbols<'_, 'g>,
    residual: Option<(&[Expr<'g>], &[Expr<'g>])>,
    parts: &mut Parts,
) -> costate_codegen::Result<()> {
    let (Some((rows, _)), Some(declared)) = (residual, &cost.residual) else {
        return Ok(());
    };
    let stage = cost.kind == CostKind::Stage;
    let name = &cost.item.sig.ident;
    let ty = parse::camel(name);
    let nr = rows.len();
    let jacobians = row_kernels(
        g,
        (stage, name, "residual"),
        ("r", ["rx", "ru"]),
        (x, u, c),
        rows,
        parts,
    )?;
    let na = quote!(__costate::nalgebra);
    let tr = quote!(__costate::model);
    let (nx_l, nu_l, nr_l) = (lit(x.len()), lit(u.len()), lit(nr));
    let diagonal = match &declared.weights {
        parse::Weights::Field(field) => quote!(self.inputs.#field),
        parse::Weights::Fixed(w, _) => {
            let w = w.iter().map(|v| Literal::f64_suffixed(*v));
            quote!([#(#w),*])
        }
    };
    let weight = quote! {
        #na::SMatrix::<f64, #nr_l, #nr_l>::from_diagonal(&#na::SVector::<f64, #nr_l>::from(#diagonal))
    };
    let c_let = (!c.is_empty()).then(|| quote!(let c = self.inputs.to_array();));
    let c_arg = (!c.is_empty()).then(|| quote!(&c,));
    let rname = format_ident!("{name}_residual");
    parts.impls.push(if stage {
        quote! {
            impl #tr::StageResidual<#nx_l, #nu_l, #nr_l> for #ty {
                fn residual(&self, _t: usize, x: &#na::SVector<f64, #nx_l>, u: &#na::SVector<f64, #nu_l>) -> #na::SVector<f64, #nr_l> {
                    #c_let
                    let mut r = #na::SVector::<f64, #nr_l>::zeros();
                    kernels::#rname(x, u, #c_arg &mut r);
                    r
                }
                fn residual_jacobians(
                    &self,
                    _t: usize,
                    x: &#na::SVector<f64, #nx_l>,
                    u: &#na::SVector<f64, #nu_l>,
                    rx: &mut #na::SMatrix<f64, #nr_l, #nx_l>,
                    ru: &mut #na::SMatrix<f64, #nr_l, #nu_l>,
                ) -> #na::SVector<f64, #nr_l> {
                    #c_let
                    let mut r = #na::SVector::<f64, #nr_l>::zeros();
                    kernels::#jacobians(x, u, #c_arg &mut r, rx, ru);
                    r
                }
                fn weight(&self, _t: usize) -> #na::SMatrix<f64, #nr_l, #nr_l> {
                    #weight
                }
                fn weight_diagonal(&self, _t: usize) -> ::core::option::Option<#na::SVector<f64, #nr_l>> {
                    ::core::option::Option::Some(#na::SVector::<f64, #nr_l>::from(#diagonal))
                }
            }
        }
    } else {
        quote! {
            impl #tr::TerminalResidual<#nx_l, #nr_l> for #ty {
                fn residual(&self, x: &#na::SVector<f64, #nx_l>) -> #na::SVector<f64, #nr_l> {
                    #c_let
                    let mut r = #na::SVector::<f64, #nr_l>::zeros();
                    kernels::#rname(x, #c_arg &mut r);
                    r
                }
                fn residual_jacobian(&self, x: &#na::SVector<f64, #nx_l>, rx: &mut #na::SMatrix<f64, #nr_l, #nx_l>) -> #na::SVector<f64, #nr_l> {
                    #c_let
                    let mut r = #na::SVector::<f64, #nr_l>::zeros();
                    kernels::#jacobians(x, #c_arg &mut r, rx);
                    r
                }
                fn weight(&self) -> #na::SMatrix<f64, #nr_l, #nr_l> {
                    #weight
                }
                fn weight_diagonal(&self) -> ::core::option::Option<#na::SVector<f64, #nr_l>> {
                    ::core::option::Option::Some(#na::SVector::<f64, #nr_l>::from(#diagonal))
                }
            }
        }
    });
    Ok(())
}

/// The two kernels of a vector of rows over `(x, u)` (a constraint's or a residual's):
/// `{name}_{what}` writing the rows into `value`, and `{name}_{what}_jacobians` (or
/// `{name}_jacobians` for `what = ""`) writing them and the Jacobian blocks `jx`, `ju` (`ju`
/// only at a stage). Returns the name of the second.
fn row_kernels<'g>(
    g: &'g Graph,
    (stage, name, what): (bool, &syn::Ident, &str),
    (value, [jx, ju]): (&'static str, [&'static str; 2]),
    (x, u, c): Symbols<'_, 'g>,
    rows: &[Expr<'g>],
    parts: &mut Parts,
) -> costate_codegen::Result<syn::Ident> {
    let (nx, nu, n) = (x.len(), u.len(), rows.len());
    let (label, suffix) = match what {
        "" => (format!("the constraint `{name}`"), "value".to_string()),
        w => (format!("the {w} of the cost `{name}`"), w.to_string()),
    };
    let jacobians = match what {
        "" => format_ident!("{name}_jacobians"),
        w => format_ident!("{name}_{w}_jacobians"),
    };
    let (args, wrt) = body_arguments((x, u, c), stage);
    parts.kernels.push(kernel::emit(
        g,
        Kernel {
            name: format!("{name}_{suffix}"),
            doc: format!("The rows of {label}"),
            inputs: args.clone(),
            outputs: vec![(value, Out::Vector(rows.to_vec()))],
        },
    )?);
    let jac = g.jacobian(rows, &wrt)?;
    let block = |cols: std::ops::Range<usize>| {
        jac.block(0..n, cols)
            .ok_or(costate_codegen::Error::LengthMismatch {
                context: "costate-model-dsl: a block of a Jacobian of rows",
                expected: wrt.len(),
                found: jac.cols(),
            })
    };
    let mut outputs = vec![
        (value, Out::Vector(rows.to_vec())),
        (jx, Out::Matrix(block(0..nx)?)),
    ];
    if stage {
        outputs.push((ju, Out::Matrix(block(nx..nx + nu)?)));
    }
    parts.kernels.push(kernel::emit(
        g,
        Kernel {
            name: jacobians.to_string(),
            doc: format!("The rows of {label} and their Jacobians"),
            inputs: args,
            outputs,
        },
    )?);
    Ok(jacobians)
}

/// The body's last expression (where its value is written), or the block.
fn tail(body: &syn::Block) -> TokenStream {
    match body.stmts.last() {
        Some(syn::Stmt::Expr(e, None)) => quote!(#e),
        _ => quote!(#body),
    }
}

/// Row `i` of a body ending with an array literal `[a, b, ..]`, else the body's last
/// expression.
fn row_token(body: &syn::Block, i: usize) -> TokenStream {
    match body.stmts.last() {
        Some(syn::Stmt::Expr(syn::Expr::Array(a), None)) if i < a.elems.len() => {
            let e = &a.elems[i];
            quote!(#e)
        }
        _ => tail(body),
    }
}

/// The kernels of a constraint (`{name}_value`: the rows; `{name}_jacobians`: the rows and
/// `cx`, `cu`) and its `StageConstraint` or `TerminalConstraint` implementation.
fn constraint_parts<'g>(
    g: &'g Graph,
    constraint: &parse::Constraint,
    (x, u, c): Symbols<'_, 'g>,
    rows: &[Expr<'g>],
    parts: &mut Parts,
) -> costate_codegen::Result<()> {
    let stage = constraint.kind == CostKind::Stage;
    let name = &constraint.item.sig.ident;
    let ty = parse::camel(name);
    let (nx, nu, nc) = (x.len(), u.len(), rows.len());
    let jname = row_kernels(
        g,
        (stage, name, ""),
        ("value", ["cx", "cu"]),
        (x, u, c),
        rows,
        parts,
    )?;
    let na = quote!(__costate::nalgebra);
    let tr = quote!(__costate::model);
    let (nx_l, nu_l, nc_l) = (lit(nx), lit(nu), lit(nc));
    let kinds = constraint.kinds().into_iter().map(|k| match k {
        parse::Row::Eq => quote!(#tr::ConstraintKind::Equality),
        parse::Row::Le => quote!(#tr::ConstraintKind::Inequality),
    });
    let kinds = quote! {
        fn kinds(&self) -> [#tr::ConstraintKind; #nc_l] {
            [#(#kinds),*]
        }
    };
    let c_let = (!c.is_empty()).then(|| quote!(let c = self.inputs.to_array();));
    let c_arg = (!c.is_empty()).then(|| quote!(&c,));
    let vname = format_ident!("{name}_value");
    parts.impls.push(if stage {
        quote! {
            impl #tr::StageConstraint<#nx_l, #nu_l, #nc_l> for #ty {
                #kinds
                fn value(&self, _t: usize, x: &#na::SVector<f64, #nx_l>, u: &#na::SVector<f64, #nu_l>) -> #na::SVector<f64, #nc_l> {
                    #c_let
                    let mut value = #na::SVector::<f64, #nc_l>::zeros();
                    kernels::#vname(x, u, #c_arg &mut value);
                    value
                }
                fn jacobians(
                    &self,
                    _t: usize,
                    x: &#na::SVector<f64, #nx_l>,
                    u: &#na::SVector<f64, #nu_l>,
                    cx: &mut #na::SMatrix<f64, #nc_l, #nx_l>,
                    cu: &mut #na::SMatrix<f64, #nc_l, #nu_l>,
                ) -> #na::SVector<f64, #nc_l> {
                    #c_let
                    let mut value = #na::SVector::<f64, #nc_l>::zeros();
                    kernels::#jname(x, u, #c_arg &mut value, cx, cu);
                    value
                }
            }
        }
    } else {
        quote! {
            impl #tr::TerminalConstraint<#nx_l, #nc_l> for #ty {
                #kinds
                fn value(&self, x: &#na::SVector<f64, #nx_l>) -> #na::SVector<f64, #nc_l> {
                    #c_let
                    let mut value = #na::SVector::<f64, #nc_l>::zeros();
                    kernels::#vname(x, #c_arg &mut value);
                    value
                }
                fn jacobian(&self, x: &#na::SVector<f64, #nx_l>, cx: &mut #na::SMatrix<f64, #nc_l, #nx_l>) -> #na::SVector<f64, #nc_l> {
                    #c_let
                    let mut value = #na::SVector::<f64, #nc_l>::zeros();
                    kernels::#jname(x, #c_arg &mut value, cx);
                    value
                }
            }
        }
    });
    Ok(())
}

/// The discrete step as plain f64 Rust over the user's own function: the reference the
/// generated derivatives are tested against.
fn plain_step(
    model: &Model,
    state: &Struct,
    control: &Struct,
    params: Option<&Struct>,
    kind: Discretisation,
) -> TokenStream {
    let Some(d) = &model.dynamics else {
        return quote!();
    };
    let (s, c) = (state.ident(), control.ident());
    let n = lit(state.len());
    let p_param = params.map(|p| {
        let p = p.ident();
        quote!(, p: &#p)
    });
    let mut p_arg = (d.item.sig.inputs.len() == 3).then(|| quote!(, p));
    let mut f = d.item.sig.ident.clone();
    if model.derives_rate() || model.affine.discretised.is_some() {
        // the derived state derivative (`crate::lagrangian`, `crate::robot`, `crate::affine`),
        // which takes every parameter
        f = format_ident!("rate");
        p_arg = params.is_some().then(|| quote!(, p));
    }
    let call = quote!(|x: &[f64; #n]| -> [f64; #n] { #f(&#s::from_array(x), u #p_arg).to_array() });
    let body = match kind {
        Discretisation::Discrete => quote!(#f(x, u #p_arg)),
        Discretisation::Continuous { integrator, .. } => {
            let dt = quote!(DT);
            let update = match integrator {
                Integrator::Euler => quote! {
                    let k = f(&x0);
                    ::core::array::from_fn(|i| x0[i] + #dt * k[i])
                },
                Integrator::Rk4 => quote! {
                    let k1 = f(&x0);
                    let k2 = f(&::core::array::from_fn(|i| x0[i] + #dt / 2.0 * k1[i]));
                    let k3 = f(&::core::array::from_fn(|i| x0[i] + #dt / 2.0 * k2[i]));
                    let k4 = f(&::core::array::from_fn(|i| x0[i] + #dt * k3[i]));
                    ::core::array::from_fn(|i| {
                        x0[i] + #dt / 6.0 * (k1[i] + k4[i]) + #dt / 3.0 * (k2[i] + k3[i])
                    })
                },
                Integrator::SemiImplicitEuler => {
                    let h = lit(state.len() / 2);
                    quote! {
                        let k = f(&x0);
                        let mid: [f64; #n] = ::core::array::from_fn(|i| {
                            if i < #h { x0[i] } else { x0[i] + #dt * k[i] }
                        });
                        let k2 = f(&mid);
                        ::core::array::from_fn(|i| if i < #h { x0[i] + #dt * k2[i] } else { mid[i] })
                    }
                }
            };
            quote! {
                let f = #call;
                let x0 = x.to_array();
                let next: [f64; #n] = { #update };
                #s::from_array(&next)
            }
        }
    };
    quote! {
        /// One step of the discrete map in plain f64, through the declared dynamics function:
        /// the reference implementation the generated derivatives are tested against.
        pub fn step(x: &#s, u: &#c #p_param) -> #s {
            #body
        }
    }
}
