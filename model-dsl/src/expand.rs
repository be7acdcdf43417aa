//! Expansion: the checked model is built into one graph, differentiated, and emitted as the
//! module the user declared (their items as plain Rust) plus the generated items: sizes,
//! names, array conversions, the plain discrete `step`, the straight-line kernels, and the
//! `costate::model` trait implementations that call them.

use costate_codegen::{Expr, FunctionBuilder, Graph, SymmetricMatrix, integrate};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use syn::Item;

use crate::build::{Interp, Val, flatten, record};
use crate::errors::Errors;
use crate::parse::{self, CostKind, Discretisation, Integrator, Model, Role, Struct};

/// The whole macro on token streams: what `#[costate::model]` returns for `attr` and `item`.
pub fn expand(attr: TokenStream, item: TokenStream) -> TokenStream {
    let mut errors = Errors::default();
    let Some(model) = parse::parse(attr, item, &mut errors) else {
        return errors.to_compile_errors();
    };
    if errors.is_empty()
        && let Some(tokens) = generate(&model, &mut errors)
        && errors.is_empty()
    {
        return tokens;
    }
    fallback(&model, &errors)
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
                out.push(quote!(#f));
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
                let d = Literal::f64_suffixed(f.default[0]);
                defaults.push(quote!(#name: #d));
                k += 1;
            }
            Some(len) => {
                let idx: Vec<Literal> = (0..len).map(lit).collect();
                let at: Vec<Literal> = (k..k + len).map(lit).collect();
                reads.extend(idx.iter().map(|i| quote!(self.#name[#i])));
                builds.push(quote!(#name: [#(a[#at]),*]));
                let d = f.default.iter().map(|v| Literal::f64_suffixed(*v));
                defaults.push(quote!(#name: [#(#d),*]));
                k += len;
            }
        }
    }
    let na = quote!(::costate::nalgebra);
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
                // they are the user's literals re-emitted as parsed: a user who writes pi's
                // digits means pi, and the lint would point at the attribute, not at them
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
struct Parts {
    kernels: Vec<TokenStream>,
    impls: Vec<TokenStream>,
}

fn generate(model: &Model, errors: &mut Errors) -> Option<TokenStream> {
    let g = Graph::new();
    generate_in(&g, model, errors)
}

fn generate_in<'g>(g: &'g Graph, model: &Model, errors: &mut Errors) -> Option<TokenStream> {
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
    let mut interp = Interp::new(g, model);
    match interp.call(&dynamics.item, args(&x, &u)) {
        Ok(Val::Rec(name, _)) if state.ident() == &name => {}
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
            Ok(Val::F(v)) => cost_values.push((cost, inputs, c, v)),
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
    if !errors.is_empty() {
        return None;
    }
    let ode = |xv: &[Expr<'g>], uv: &[Expr<'g>]| -> Vec<Expr<'g>> {
        let mut out = Vec::new();
        // Checked above: the body builds at any arguments of these shapes.
        if let Ok(v) = Interp::new(g, model).call(&dynamics.item, args(xv, uv)) {
            flatten(&v, &mut out);
        }
        out
    };
    let step = match dynamics.kind {
        Discretisation::Discrete => Ok(ode(&x, &u)),
        Discretisation::Continuous { integrator, dt } => match integrator {
            Integrator::Euler => integrate::euler(ode, &x, &u, dt),
            Integrator::Rk4 => integrate::rk4(ode, &x, &u, dt),
            Integrator::SemiImplicitEuler => {
                let h = nx / 2;
                let k = ode(&x, &u);
                let v_next: Vec<Expr<'_>> = (h..nx).map(|i| x[i] + dt * k[i]).collect();
                let mid: Vec<Expr<'_>> = x[..h].iter().chain(&v_next).copied().collect();
                let k2 = ode(&mid, &u);
                Ok((0..h).map(|i| x[i] + dt * k2[i]).chain(v_next).collect())
            }
        },
    };
    let step: Vec<Expr<'_>> = match step {
        Ok(step) => step,
        Err(e) => {
            errors.at(
                &dynamics.item.sig.ident,
                format!("internal error of costate-codegen: {e}"),
            );
            return None;
        }
    };
    if step.len() != nx {
        return None;
    }
    let ty = params.map_or_else(|| format_ident!("Model"), |s| s.ident().clone());
    let mut parts = Parts {
        kernels: Vec::new(),
        impls: Vec::new(),
    };
    let emitted = dynamics_parts(g, model, &ty, (&x, &u, &p), &step, &mut parts);
    if let Err(e) = emitted {
        errors.at(
            &dynamics.item.sig.ident,
            format!("internal error of costate-codegen: {e}"),
        );
        return None;
    }
    for (cost, inputs, c, value) in cost_values {
        if let Err(e) = cost_parts(g, cost, inputs, (&x, &u, &c), value, &mut parts) {
            errors.at(
                &cost.item.sig.ident,
                format!("internal error of costate-codegen: {e}"),
            );
            return None;
        }
    }

    let m = &model.module;
    let (attrs, vis, ident) = (&m.attrs, &m.vis, &m.ident);
    let items = user_items(model);
    let structs = model.structs.iter().map(struct_impls);
    let (nx_l, nu_l, np_l) = (lit(nx), lit(nu), lit(np));
    let unit_model = params.is_none().then(|| {
        quote! {
            /// The model (it has no run-time parameters).
            #[derive(Debug, Clone, Copy, Default, PartialEq)]
            pub struct Model;
        }
    });
    let unit_costs = model.costs.iter().filter(|c| c.inputs.is_none()).map(|c| {
        let name = parse::camel(&c.item.sig.ident);
        let doc = format!(
            "The cost `{}` (it has no run-time inputs).",
            c.item.sig.ident
        );
        quote! {
            #[doc = #doc]
            #[derive(Debug, Clone, Copy, Default, PartialEq)]
            pub struct #name;
        }
    });
    let plain_step = plain_step(model, state, control, params, dynamics.kind);
    let Parts { kernels, impls } = parts;
    Some(quote! {
        #(#attrs)*
        #vis mod #ident {
            #(#items)*
            /// Number of states.
            pub const NX: usize = #nx_l;
            /// Number of controls.
            pub const NU: usize = #nu_l;
            /// Number of run-time parameters.
            pub const NP: usize = #np_l;
            #(#structs)*
            #unit_model
            #(#unit_costs)*
            #plain_step
            /// The straight-line functions over arrays the macro emitted (values and exact
            /// derivatives); the trait implementations call them.
            pub mod kernels {
                #(#kernels)*
            }
            #(#impls)*
        }
    })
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

/// `x.data.0[0]` of a nalgebra vector: its `[f64; N]`.
fn array_of(v: &TokenStream) -> TokenStream {
    quote!(&#v.data.0[0])
}

/// Writes a column-major flat array `a` (rows x cols) into nalgebra matrix `m`.
fn copy_matrix(m: TokenStream, a: &TokenStream, rows: usize, cols: usize) -> TokenStream {
    let mut out = Vec::new();
    for j in 0..cols {
        for i in 0..rows {
            let (il, jl, kl) = (lit(i), lit(j), lit(j * rows + i));
            out.push(quote!(#m.data.0[#jl][#il] = #a[#kl];));
        }
    }
    quote!(#(#out)*)
}

/// Writes the block `rows x cols` at `(r0, c0)` of the symmetric matrix packed in `h` into `m`.
fn copy_block(
    m: TokenStream,
    h: &TokenStream,
    (r0, c0): (usize, usize),
    rows: usize,
    cols: usize,
) -> TokenStream {
    let mut out = Vec::new();
    for j in 0..cols {
        for i in 0..rows {
            let k = SymmetricMatrix::packed_index(r0 + i, c0 + j);
            let (il, jl, kl) = (lit(i), lit(j), lit(k));
            out.push(quote!(#m.data.0[#jl][#il] = #h[#kl];));
        }
    }
    quote!(#(#out)*)
}

/// Column-major entries of `d outputs / d wrt`.
fn column_major<'g>(m: &costate_codegen::ExprMatrix<'g>) -> Vec<Expr<'g>> {
    let mut out = Vec::new();
    for j in 0..m.cols() {
        for i in 0..m.rows() {
            out.extend(m.get(i, j));
        }
    }
    out
}

type Symbols<'a, 'g> = (&'a [Expr<'g>], &'a [Expr<'g>], &'a [Expr<'g>]);

fn dynamics_parts<'g>(
    g: &'g Graph,
    model: &Model,
    ty: &syn::Ident,
    (x, u, p): Symbols<'_, 'g>,
    step: &[Expr<'g>],
    parts: &mut Parts,
) -> costate_codegen::Result<()> {
    let (nx, nu, np) = (x.len(), u.len(), p.len());
    let na = quote!(::costate::nalgebra);
    let tr = quote!(::costate::model);
    let with_p = |b: FunctionBuilder<'g>| if np > 0 { b.input("p", p) } else { b };
    let xu: Vec<Expr<'g>> = x.iter().chain(u).copied().collect();

    let f = with_p(FunctionBuilder::new(g, "step").input("x", x).input("u", u))
        .output_vector("next", step)
        .emit()?;
    let jac = g.jacobian(step, &xu)?;
    let cm = column_major(&jac);
    let (fx, fu) = cm.split_at(nx * nx);
    let lin = with_p(
        FunctionBuilder::new(g, "linearize")
            .input("x", x)
            .input("u", u),
    )
    .output_vector("next", step)
    .output_vector("fx", fx)
    .output_vector("fu", fu)
    .emit()?;
    let lam = g.symbols("lam", nx);
    let h = g.lambda_hessian(step, &lam, &xu)?;
    let hess = with_p(
        FunctionBuilder::new(g, "lambda_hessian")
            .input("x", x)
            .input("u", u),
    )
    .input("lam", &lam)
    .output_lower("h", &h)
    .emit()?;
    let docs = [
        (&f, "The discrete step `x+ = F(x, u, p)`"),
        (&lin, "The step and its Jacobians `fx`, `fu` (column-major)"),
        (
            &hess,
            "The lower triangle of `d^2 (lambda' F) / d(x, u)^2`, packed by rows",
        ),
    ];
    for (e, doc) in docs {
        let doc = format!("{doc}: {}.", e.ops);
        let t = &e.tokens;
        parts.kernels.push(quote!(#[doc = #doc] #t));
    }

    let p_let = (np > 0).then(|| quote!(let p = self.to_array();));
    let p_arg = (np > 0).then(|| quote!(&p,));
    let (nx_l, nu_l, nxx, nxu) = (lit(nx), lit(nu), lit(nx * nx), lit(nx * nu));
    let (xa, ua) = (array_of(&quote!(x)), array_of(&quote!(u)));
    let state = model
        .by_role(Role::State)
        .map(|s| s.names())
        .unwrap_or_default();
    let control = model
        .by_role(Role::Control)
        .map(|s| s.names())
        .unwrap_or_default();
    let copy_fx = copy_matrix(quote!(fx), &quote!(a), nx, nx);
    let copy_fu = copy_matrix(quote!(fu), &quote!(b), nx, nu);
    let hl = lit(h.lower().len());
    let hxx = copy_block(quote!(hxx), &quote!(h), (0, 0), nx, nx);
    let hux = copy_block(quote!(hux), &quote!(h), (nx, 0), nu, nx);
    let huu = copy_block(quote!(huu), &quote!(h), (nx, nx), nu, nu);
    parts.impls.push(quote! {
        impl #tr::Dynamics<#nx_l, #nu_l> for #ty {
            const STATE_NAMES: [&'static str; #nx_l] = [#(#state),*];
            const CONTROL_NAMES: [&'static str; #nu_l] = [#(#control),*];
            fn step(&self, x: &#na::SVector<f64, #nx_l>, u: &#na::SVector<f64, #nu_l>) -> #na::SVector<f64, #nx_l> {
                #p_let
                let mut next = #na::SVector::<f64, #nx_l>::zeros();
                kernels::step(#xa, #ua, #p_arg &mut next.data.0[0]);
                next
            }
            fn linearize(
                &self,
                x: &#na::SVector<f64, #nx_l>,
                u: &#na::SVector<f64, #nu_l>,
                fx: &mut #na::SMatrix<f64, #nx_l, #nx_l>,
                fu: &mut #na::SMatrix<f64, #nx_l, #nu_l>,
            ) -> #na::SVector<f64, #nx_l> {
                #p_let
                let mut next = #na::SVector::<f64, #nx_l>::zeros();
                let mut a = [0.0f64; #nxx];
                let mut b = [0.0f64; #nxu];
                kernels::linearize(#xa, #ua, #p_arg &mut next.data.0[0], &mut a, &mut b);
                #copy_fx
                #copy_fu
                next
            }
        }
        impl #tr::SecondOrderDynamics<#nx_l, #nu_l> for #ty {
            fn lambda_hessian(
                &self,
                x: &#na::SVector<f64, #nx_l>,
                u: &#na::SVector<f64, #nu_l>,
                lambda: &#na::SVector<f64, #nx_l>,
                hxx: &mut #na::SMatrix<f64, #nx_l, #nx_l>,
                hux: &mut #na::SMatrix<f64, #nu_l, #nx_l>,
                huu: &mut #na::SMatrix<f64, #nu_l, #nu_l>,
            ) {
                #p_let
                let mut h = [0.0f64; #hl];
                kernels::lambda_hessian(#xa, #ua, #p_arg &lambda.data.0[0], &mut h);
                #hxx
                #hux
                #huu
            }
        }
    });
    if np > 0 {
        // Few columns: forward mode is the natural method, and trying the others (as
        // `jacobian` does) costs expansion time for a kernel off the solvers' hot path.
        let jp = g.jacobian_by(step, p, costate_codegen::JacobianMethod::Forward)?;
        let fp = FunctionBuilder::new(g, "parameter_jacobian")
            .input("x", x)
            .input("u", u)
            .input("p", p)
            .output_vector("fp", &column_major(&jp))
            .emit()?;
        let doc = format!(
            "The parameter Jacobian `fp = dF/dp` (column-major): {}.",
            fp.ops
        );
        let t = &fp.tokens;
        parts.kernels.push(quote!(#[doc = #doc] #t));
        let np_l = lit(np);
        let nxp = lit(nx * np);
        let names = model
            .by_role(Role::Params)
            .map(|s| s.names())
            .unwrap_or_default();
        let copy_fp = copy_matrix(quote!(fp), &quote!(a), nx, np);
        parts.impls.push(quote! {
            impl #tr::ParametricDynamics<#nx_l, #nu_l, #np_l> for #ty {
                const PARAMETER_NAMES: [&'static str; #np_l] = [#(#names),*];
                fn parameters(&self) -> #na::SVector<f64, #np_l> {
                    self.to_vector()
                }
                fn set_parameters(&mut self, p: &#na::SVector<f64, #np_l>) {
                    *self = Self::from_vector(p);
                }
                fn parameter_jacobian(
                    &self,
                    x: &#na::SVector<f64, #nx_l>,
                    u: &#na::SVector<f64, #nu_l>,
                    fp: &mut #na::SMatrix<f64, #nx_l, #np_l>,
                ) {
                    let p = self.to_array();
                    let mut a = [0.0f64; #nxp];
                    kernels::parameter_jacobian(#xa, #ua, &p, &mut a);
                    #copy_fp
                }
            }
        });
    }
    Ok(())
}

fn cost_parts<'g>(
    g: &'g Graph,
    cost: &parse::Cost,
    inputs: Option<&Struct>,
    (x, u, c): Symbols<'_, 'g>,
    value: Expr<'g>,
    parts: &mut Parts,
) -> costate_codegen::Result<()> {
    let stage = cost.kind == CostKind::Stage;
    let name = &cost.item.sig.ident;
    let ty = inputs.map_or_else(|| parse::camel(name), |s| s.ident().clone());
    let wrt: Vec<Expr<'g>> = if stage {
        x.iter().chain(u).copied().collect()
    } else {
        x.to_vec()
    };
    let base = |suffix: &str| {
        let b = FunctionBuilder::new(g, &format!("{name}_{suffix}")).input("x", x);
        let b = if stage { b.input("u", u) } else { b };
        if c.is_empty() { b } else { b.input("c", c) }
    };
    let val = base("value").output_vector("value", &[value]).emit()?;
    let grad = g.gradient(value, &wrt)?;
    let hess = g.hessian(value, &wrt)?;
    let der = base("derivatives")
        .output_vector("value", &[value])
        .output_vector("grad", &grad)
        .output_lower("hess", &hess)
        .emit()?;
    for (e, doc) in [
        (&val, format!("The value of the cost `{name}`")),
        (
            &der,
            format!("The value, gradient and Hessian (lower triangle, packed by rows) of `{name}`"),
        ),
    ] {
        let doc = format!("{doc}: {}.", e.ops);
        let t = &e.tokens;
        parts.kernels.push(quote!(#[doc = #doc] #t));
    }
    let (nx, nu) = (x.len(), u.len());
    let na = quote!(::costate::nalgebra);
    let tr = quote!(::costate::model);
    let (nx_l, nu_l) = (lit(nx), lit(nu));
    let c_let = (!c.is_empty()).then(|| quote!(let c = self.to_array();));
    let c_arg = (!c.is_empty()).then(|| quote!(&c,));
    let (vname, dname) = (
        format_ident!("{name}_value"),
        format_ident!("{name}_derivatives"),
    );
    let xa = array_of(&quote!(x));
    let ua = stage.then(|| {
        let a = array_of(&quote!(u));
        quote!(#a,)
    });
    let n = wrt.len();
    let (gl, hl) = (lit(n), lit(hess.lower().len()));
    let copy_grad = |target: TokenStream, from: usize, len: usize| {
        let s = (0..len).map(|i| {
            let (il, kl) = (lit(i), lit(from + i));
            quote!(#target.data.0[0][#il] = grad[#kl];)
        });
        quote!(#(#s)*)
    };
    let lx = copy_grad(quote!(d.lx), 0, nx);
    let lxx = copy_block(quote!(d.lxx), &quote!(hess), (0, 0), nx, nx);
    let body = quote! {
        #c_let
        let mut value = [0.0f64; 1];
        let mut grad = [0.0f64; #gl];
        let mut hess = [0.0f64; #hl];
        kernels::#dname(#xa, #ua #c_arg &mut value, &mut grad, &mut hess);
    };
    if stage {
        let lu = copy_grad(quote!(d.lu), nx, nu);
        let lux = copy_block(quote!(d.lux), &quote!(hess), (nx, 0), nu, nx);
        let luu = copy_block(quote!(d.luu), &quote!(hess), (nx, nx), nu, nu);
        parts.impls.push(quote! {
            impl #tr::StageCost<#nx_l, #nu_l> for #ty {
                fn value(&self, _t: usize, x: &#na::SVector<f64, #nx_l>, u: &#na::SVector<f64, #nu_l>) -> f64 {
                    #c_let
                    let mut value = [0.0f64; 1];
                    kernels::#vname(#xa, #ua #c_arg &mut value);
                    value[0]
                }
                fn derivatives(
                    &self,
                    _t: usize,
                    x: &#na::SVector<f64, #nx_l>,
                    u: &#na::SVector<f64, #nu_l>,
                    d: &mut #tr::StageDerivatives<#nx_l, #nu_l>,
                ) -> f64 {
                    #body
                    #lx #lu #lxx #lux #luu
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
                    kernels::#vname(#xa, #c_arg &mut value);
                    value[0]
                }
                fn derivatives(&self, x: &#na::SVector<f64, #nx_l>, d: &mut #tr::TerminalDerivatives<#nx_l>) -> f64 {
                    #body
                    #lx #lxx
                    value[0]
                }
            }
        });
    }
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
    let f = &d.item.sig.ident;
    let (s, c) = (state.ident(), control.ident());
    let n = lit(state.len());
    let p_param = params.map(|p| {
        let p = p.ident();
        quote!(, p: &#p)
    });
    let p_arg = (d.item.sig.inputs.len() == 3).then(|| quote!(, p));
    let call = quote!(|x: &[f64; #n]| -> [f64; #n] { #f(&#s::from_array(x), u #p_arg).to_array() });
    let body = match kind {
        Discretisation::Discrete => quote!(#f(x, u #p_arg)),
        Discretisation::Continuous { integrator, dt } => {
            let dt = Literal::f64_suffixed(dt);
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
