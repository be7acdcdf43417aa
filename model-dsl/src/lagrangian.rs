//! Mechanical systems declared by their Lagrangian: a `#[kinetic_energy]` fn `T(q, qd)`, a
//! `#[potential_energy]` fn `V(q)` and the generalised forces `Q(x, u, p)` as the
//! `#[dynamics(lagrangian, integrator = .., dt = ..)]` fn. The state is positions `q` (its
//! first half) then velocities `qd` (its second half, field by field the same shapes). The
//! equations of motion come from the engine ([`costate_codegen::Graph::lagrange`]):
//! `qdd = M(q)^-1 (Q + dT/dq - dV/dq - (d^2 T / dqd dq) qd)` with `M = d^2 T / dqd^2`, solved
//! by a straight-line `L D L'`. The state derivative `(qd, qdd)` is then what a
//! `#[dynamics(continuous)]` body would have given, so the integrators, the derivatives and
//! the trait implementations of `expand.rs` apply unchanged; the macro also emits it as the
//! plain fn `rate(x, u, p)` that the plain `step` integrates.
//!
//! Here: the declaration (`Declaration`, `parse_energy`, `flag`), its checks (`check`: the
//! energies come in pairs with the forces, signatures, the state's halves) and the derivation
//! (`derived_rate`, with the checks only the built expressions can answer: `V` reads no
//! velocity, `T` is quadratic in them with no coordinate lacking inertia).

use costate_codegen::{Expr, Graph};
use proc_macro2::{Span, TokenStream, TokenTree};
use quote::{ToTokens, quote};
use syn::{Attribute, ItemFn, Type};

use crate::build::{Interp, Val, record};
use crate::errors::Errors;
use crate::kernel::{self, Kernel, Out};
use crate::parse::{Model, Role, Struct, array_len, check_args, kw, type_name};

/// The Lagrangian parts of a model's declaration.
#[derive(Default)]
pub(crate) struct Declaration {
    /// The `#[kinetic_energy]` fn.
    pub kinetic: Option<ItemFn>,
    /// The `#[potential_energy]` fn.
    pub potential: Option<ItemFn>,
    /// Where `lagrangian` stands in the `#[dynamics(..)]` attribute: the dynamics fn is then
    /// the generalised forces.
    pub flag: Option<Span>,
}

impl Declaration {
    /// Whether the dynamics are derived from the energies.
    pub(crate) fn is_lagrangian(&self) -> bool {
        self.flag.is_some()
    }
}

/// The name of the plain state derivative a Lagrangian model gets.
const RATE: &str = "rate";
/// Its kernel when the dynamics are unrolled (in stage mode `rate` calls the dynamics' own
/// `kernels::rate`), named apart from that one.
const RATE_KERNEL: &str = "lagrangian_rate";

/// The error for a second `#[dynamics]` fn when one of the two is Lagrangian.
pub(crate) const SECOND_DYNAMICS: &str = "a model declared by its Lagrangian derives its state derivative from the energies: remove this second #[dynamics] fn, and keep `#[dynamics(lagrangian, integrator = rk4, dt = 0.01)]` on the generalised forces `fn forces(x: &State, u: &Control) -> [f64; N]`";

/// `lagrangian` among the options of a `#[dynamics(..)]` attribute (a top-level identifier,
/// not a value after `=`); with `continuous` beside it, an error there.
pub(crate) fn flag(attr: &Attribute, errors: &mut Errors) -> Option<Span> {
    let syn::Meta::List(list) = &attr.meta else {
        return None;
    };
    let mut found = None;
    let mut continuous = None;
    let mut after_eq = false;
    for tt in list.tokens.clone() {
        match &tt {
            TokenTree::Ident(i) if !after_eq => {
                if i == "lagrangian" {
                    found = Some(i.span());
                } else if i == "continuous" {
                    continuous = Some(i.clone());
                }
            }
            _ => {}
        }
        after_eq = matches!(&tt, TokenTree::Punct(p) if p.as_char() == '=');
    }
    if let (Some(_), Some(c)) = (found, continuous) {
        errors.at(
            c,
            "`lagrangian` dynamics are continuous already (derived from the energies, stepped by the integrator): remove `continuous`",
        );
    }
    found
}

/// Records a `#[kinetic_energy]` or `#[potential_energy]` fn.
pub(crate) fn parse_energy(
    name: &str,
    attr: &Attribute,
    f: &ItemFn,
    model: &mut Model,
    errors: &mut Errors,
) {
    if !matches!(attr.meta, syn::Meta::Path(_)) {
        errors.at(attr, format!("write `#[{name}]` without arguments"));
    }
    let slot = if name == kw::KINETIC_ENERGY {
        &mut model.lagrangian.kinetic
    } else {
        &mut model.lagrangian.potential
    };
    if slot.is_some() {
        errors.at(
            &f.sig.ident,
            format!("a model has one #[{name}] fn; this is the second (write a sum of the bodies' energies in one)"),
        );
        return;
    }
    *slot = Some(f.clone());
}

/// The declaration checks: energies in pairs and with `#[dynamics(lagrangian, ..)]`, their
/// signatures, the forces' length and the state's halves.
pub(crate) fn check(model: &Model, errors: &mut Errors) {
    let l = &model.lagrangian;
    let lagrangian_dynamics = l.is_lagrangian();
    let energies = [
        (
            &l.kinetic,
            "a kinetic energy",
            "`#[potential_energy] fn v(x: &State) -> f64` (return `0.0` if there is none)",
        ),
        (
            &l.potential,
            "a potential energy",
            "`#[kinetic_energy] fn t(x: &State) -> f64`",
        ),
    ];
    for (k, (this, what, other)) in energies.iter().enumerate() {
        let partner = energies[1 - k].0;
        if let (Some(f), None) = (this, partner) {
            errors.at(
                &f.sig.ident,
                format!("{what} comes with its partner in Lagrange's equations: add {other}"),
            );
        }
    }
    let declared = l.kinetic.as_ref().or(l.potential.as_ref());
    match (&model.dynamics, declared) {
        (Some(d), Some(_)) if !lagrangian_dynamics => errors.at(
            &d.item.sig.ident,
            "this model declares energies, from which its state derivative is derived: replace this fn by the generalised forces `#[dynamics(lagrangian, integrator = rk4, dt = 0.01)] fn forces(x: &State, u: &Control) -> [f64; N]`",
        ),
        (None, Some(f)) if !model.dynamics_declared => errors.at(
            &f.sig.ident,
            "the energies need the generalised forces: add `#[dynamics(lagrangian, integrator = rk4, dt = 0.01)] fn forces(x: &State, u: &Control) -> [f64; N]`",
        ),
        (Some(d), None) if lagrangian_dynamics => errors.at(
            &d.item.sig.ident,
            "`#[dynamics(lagrangian)]` derives the equations of motion from the energies: add `#[kinetic_energy] fn t(x: &State) -> f64` and `#[potential_energy] fn v(x: &State) -> f64`",
        ),
        _ => {}
    }
    let state = model.by_role(Role::State);
    let params = model.by_role(Role::Params).map(|s| s.ident().to_string());
    let state_name = state.map(|s| s.ident().to_string());
    for (f, what) in [
        (&l.kinetic, "the kinetic energy"),
        (&l.potential, "the potential energy"),
    ] {
        let Some(f) = f else { continue };
        let mut want = vec![state_name.as_ref()];
        want.extend(params.as_ref().map(Some));
        let shape = match &params {
            Some(p) => format!("(x: &{}, p: &{p})", or_state(&state_name)),
            None => format!("(x: &{})", or_state(&state_name)),
        };
        check_args(f, &want, params.is_some(), &shape, what, errors);
        if let Some(extra) = f.sig.inputs.iter().nth(want.len()) {
            errors.at(
                extra,
                format!("{what} takes {shape} (energies read no control; a force that does is a generalised force); remove this argument"),
            );
        }
        if returns(f).and_then(|t| type_name(&t)).as_deref() != Some("f64") {
            errors.at(return_tokens(f), format!("{what} returns one `f64`"));
        }
    }
    if !lagrangian_dynamics && declared.is_none() {
        return;
    }
    let Some(state) = state else { return };
    let halves = check_halves(state, errors);
    if let (Some(d), Some(n)) = (&model.dynamics, halves)
        && lagrangian_dynamics
    {
        let ok = match returns(&d.item) {
            Some(Type::Array(a)) => {
                type_name(&a.elem).as_deref() == Some("f64") && array_len(model, &a.len) == Some(n)
            }
            _ => false,
        };
        if !ok {
            errors.at(
                return_tokens(&d.item),
                format!("the generalised forces are one f64 per coordinate: return `[f64; {n}]` (the state's {} entries are positions then velocities)", 2 * n),
            );
        }
    }
    if lagrangian_dynamics {
        let mut names: Vec<&syn::Ident> = model.helpers.iter().map(|f| &f.sig.ident).collect();
        names.extend(model.costs.iter().map(|c| &c.item.sig.ident));
        names.extend(model.structs.iter().map(Struct::ident));
        names.extend(
            [&l.kinetic, &l.potential]
                .into_iter()
                .flatten()
                .map(|f| &f.sig.ident),
        );
        for ident in names.into_iter().filter(|i| *i == RATE) {
            errors.at(
                ident,
                "`rate` is the state derivative the macro derives for a Lagrangian model: choose another name",
            );
        }
    }
}

fn or_state(name: &Option<String>) -> &str {
    name.as_deref().unwrap_or("State")
}

fn returns(f: &ItemFn) -> Option<Type> {
    match &f.sig.output {
        syn::ReturnType::Type(_, ty) => Some((**ty).clone()),
        syn::ReturnType::Default => None,
    }
}

/// The return type, or the fn's name where it has none: where a return-type error points.
fn return_tokens(f: &ItemFn) -> TokenStream {
    match &f.sig.output {
        syn::ReturnType::Type(_, ty) => ty.to_token_stream(),
        syn::ReturnType::Default => f.sig.ident.to_token_stream(),
    }
}

/// The state is positions then velocities: an even number of entries, split at a field
/// boundary into two halves whose fields have the same shapes in the same order (so
/// `x.qd[i]` is the rate of `x.q[i]`). The number of coordinates, or `None` after an error.
fn check_halves(state: &Struct, errors: &mut Errors) -> Option<usize> {
    let total = state.len();
    if total % 2 == 1 || total == 0 {
        errors.at(
            state.ident(),
            format!("a Lagrangian model's state is positions then velocities, an even number of entries; `{}` has {total}", state.ident()),
        );
        return None;
    }
    let n = total / 2;
    let mut at = 0;
    let mut split = None;
    for (k, f) in state.fields.iter().enumerate() {
        let len = f.len.unwrap_or(1);
        if at < n && at + len > n {
            errors.at(
                &f.ident,
                format!("the state's first {n} entries are the positions and the rest the velocities, so a field may not straddle the middle: split `{}`", f.ident),
            );
            return None;
        }
        at += len;
        if at == n {
            split = Some(k + 1);
            break;
        }
    }
    let split = split?;
    let (q, qd) = state.fields.split_at(split);
    let shape =
        |len: Option<usize>| len.map_or_else(|| "f64".to_string(), |n| format!("[f64; {n}]"));
    for (k, v) in qd.iter().enumerate() {
        match q.get(k) {
            Some(p) if p.len == v.len => {}
            Some(p) => {
                errors.at(
                    &v.ident,
                    format!("the velocities mirror the positions field by field: `{}` ({}) stands against the position `{}` ({})", v.ident, shape(v.len), p.ident, shape(p.len)),
                );
                return None;
            }
            None => {
                errors.at(
                    &v.ident,
                    format!("the velocities mirror the positions field by field: the positions have {} fields, the velocities more", q.len()),
                );
                return None;
            }
        }
    }
    if qd.len() < q.len() {
        errors.at(
            state.ident(),
            format!("the velocities mirror the positions field by field: the positions have {} fields, the velocities {}", q.len(), qd.len()),
        );
        return None;
    }
    Some(n)
}

/// For a Lagrangian model, the state derivative `(qd, qdd)` at the symbols `x`, `u` as the
/// state struct value a continuous body would have returned; `None` for other models.
pub(crate) fn derived_rate<'g>(
    g: &'g Graph,
    model: &Model,
    (x, u): (&[Expr<'g>], &[Expr<'g>]),
    params: Option<&Val<'g>>,
) -> Option<syn::Result<Val<'g>>> {
    let l = &model.lagrangian;
    if !l.is_lagrangian() {
        return None;
    }
    let (Some(kinetic), Some(potential), Some(forces), Some(state), Some(control)) = (
        &l.kinetic,
        &l.potential,
        model.dynamics.as_ref().map(|d| &d.item),
        model.by_role(Role::State),
        model.by_role(Role::Control),
    ) else {
        return None;
    };
    Some(derive(
        g,
        model,
        [kinetic, potential, forces],
        (state, control),
        (x, u),
        params,
    ))
}

fn derive<'g>(
    g: &'g Graph,
    model: &Model,
    [kinetic, potential, forces]: [&ItemFn; 3],
    (state, control): (&Struct, &Struct),
    (x, u): (&[Expr<'g>], &[Expr<'g>]),
    params: Option<&Val<'g>>,
) -> syn::Result<Val<'g>> {
    let n = x.len() / 2;
    let (q, qd) = x.split_at(n);
    let with_params = |f: &ItemFn, mut args: Vec<Val<'g>>| {
        if f.sig.inputs.len() > args.len() {
            args.extend(params.cloned());
        }
        args
    };
    let scalar = |f: &ItemFn, what: &str| -> syn::Result<Expr<'g>> {
        match Interp::new(g, model).call(f, with_params(f, vec![record(state, x)]))? {
            Val::F(e) => Ok(e),
            other => crate::errors::err(
                &f.block,
                format!(
                    "{what} ends with one f64 value; this body gives {}",
                    kind(&other)
                ),
            ),
        }
    };
    let (t, v) = (
        scalar(kinetic, "the kinetic energy"),
        scalar(potential, "the potential energy"),
    );
    let q_forces = Interp::new(g, model)
        .call(forces, with_params(forces, vec![record(state, x), record(control, u)]))
        .and_then(|value| match value {
            Val::Arr(a) if a.len() == n => a
                .iter()
                .map(|e| match e {
                    Val::F(e) => Ok(*e),
                    other => crate::errors::err(&forces.block, format!("a generalised force is an f64; this body gives {}", kind(other))),
                })
                .collect::<syn::Result<Vec<_>>>(),
            other => crate::errors::err(
                &forces.block,
                format!("the generalised forces end with an array of {n} f64 values, one per coordinate; this body gives {}", kind(&other)),
            ),
        });
    let ((t, v), q_forces) = both(both(t, v), q_forces)?;
    let internal = |e: costate_codegen::Error| {
        syn::Error::new_spanned(
            &forces.sig.ident,
            format!("internal error of costate-codegen: {e}"),
        )
    };
    if g.depends_on(&[v], qd).map_err(internal)? {
        return crate::errors::err(
            &potential.sig.ident,
            "the potential energy depends on the velocities: V is a function of the positions (the state's first half) only; a velocity-dependent force belongs in the generalised forces",
        );
    }
    let eom = g.lagrange(q, qd, t, v, &q_forces).map_err(internal)?;
    let names = state.names();
    let kinetic_error = |message: String| crate::errors::err(&kinetic.sig.ident, message);
    if eom.mass.lower().iter().all(Expr::is_zero) {
        return kinetic_error("the kinetic energy has no term quadratic in the velocities, so its mass matrix d2T/dqd2 is zero: write T = 1/2 qd' M(q) qd, e.g. `0.5 * M * x.qd[0].powi(2)`".into());
    }
    if g.depends_on(eom.mass.lower(), qd).map_err(internal)? {
        return kinetic_error("the kinetic energy is not quadratic in the velocities: its mass matrix d2T/dqd2 depends on them; write T = 1/2 qd' M(q) qd, with M a function of the positions".into());
    }
    if let Some(i) = (0..n).find(|&i| eom.mass.get(i, i).is_some_and(|e| e.is_zero())) {
        return kinetic_error(format!(
            "the velocity `{}` has no inertia: its diagonal entry of the mass matrix d2T/dqd2 is zero, so the accelerations cannot be solved for",
            names[n + i]
        ));
    }
    let rate: Vec<Expr<'g>> = qd.iter().copied().chain(eom.accelerations).collect();
    Ok(record(state, &rate))
}

/// For a Lagrangian model: the kernels `mass_matrix` (`M(q) = d2T/dqd2`, of the positions
/// alone) and `inverse_dynamics` (`Q = M(q) qdd + b(q, qd)`, the generalised forces that give
/// the accelerations `qdd`), and the model type's methods of the same names that call them:
/// for computed-torque control and feed-forward terms, and a run-time check that `M` is
/// positive definite where a trajectory goes (a Cholesky factorisation of it). `None` for
/// other models, and where the energies do not evaluate (their errors come from `derive`).
pub(crate) fn mechanics_items<'g>(
    g: &'g Graph,
    model: &Model,
    ty: &syn::Ident,
    (x, p): (&[Expr<'g>], &[Expr<'g>]),
) -> costate_codegen::Result<Option<(Vec<TokenStream>, TokenStream)>> {
    let l = &model.lagrangian;
    let (true, Some(kinetic), Some(potential), Some(state)) = (
        l.is_lagrangian(),
        &l.kinetic,
        &l.potential,
        model.by_role(Role::State),
    ) else {
        return Ok(None);
    };
    let params = model.by_role(Role::Params);
    let energy = |f: &ItemFn| {
        let mut args = vec![record(state, x)];
        if f.sig.inputs.len() > 1 {
            args.extend(params.map(|s| record(s, p)));
        }
        match Interp::new(g, model).call(f, args) {
            Ok(Val::F(e)) => Some(e),
            _ => None,
        }
    };
    let (Some(t), Some(v)) = (energy(kinetic), energy(potential)) else {
        return Ok(None);
    };
    let n = x.len() / 2;
    let (q, qd) = x.split_at(n);
    let qdd = g.symbols("qdd", n);
    // the forces do not enter `M` or the bias `b = (d2T/dqd dq) qd - dT/dq + dV/dq`
    let eom = g.lagrange(q, qd, t, v, &vec![g.constant(0.0); n])?;
    let inertial = eom.mass.mul_vec(&qdd)?;
    let forces: Vec<Expr<'g>> = inertial
        .iter()
        .zip(&eom.bias)
        .map(|(a, b)| *a + *b)
        .collect();
    let p_input: Option<kernel::Input<'_, 'g>> = params.map(|_| ("p", p, false));
    let mut mass_inputs = vec![("q", q, true)];
    let mut inverse_inputs = vec![("x", x, true), ("qdd", &qdd[..], true)];
    mass_inputs.extend(p_input);
    inverse_inputs.extend(p_input);
    let kernels = vec![
        kernel::emit(
            g,
            Kernel {
                name: "mass_matrix".into(),
                doc: "The mass matrix `M(q) = d2T/dqd2` of the Lagrangian".into(),
                inputs: mass_inputs,
                outputs: vec![("mass", Out::Symmetric(eom.mass.clone()))],
            },
        )?,
        kernel::emit(
            g,
            Kernel {
                name: "inverse_dynamics".into(),
                doc:
                    "The generalised forces `M(q) qdd + b(q, qd)` that give the accelerations `qdd`"
                        .into(),
                inputs: inverse_inputs,
                outputs: vec![("forces", Out::Vector(forces))],
            },
        )?,
    ];
    let na = quote!(__costate::nalgebra);
    let (n_l, nx_l) = (
        proc_macro2::Literal::usize_unsuffixed(n),
        proc_macro2::Literal::usize_unsuffixed(x.len()),
    );
    let (p_let, p_arg) = match params {
        Some(_) => (quote!(let p = self.to_array();), quote!(&p,)),
        None => (quote!(), quote!()),
    };
    let methods = quote! {
        impl #ty {
            /// The mass matrix `M(q) = d2T/dqd2` at the positions `q` (the state's first half),
            /// both triangles. Positive definite for a physical model: a Cholesky factorisation
            /// of it checks that at run time, where a trajectory goes.
            pub fn mass_matrix(&self, q: &#na::SVector<f64, #n_l>) -> #na::SMatrix<f64, #n_l, #n_l> {
                #p_let
                let mut mass = #na::SMatrix::<f64, #n_l, #n_l>::zeros();
                kernels::mass_matrix(q, #p_arg &mut mass);
                mass
            }
            /// Inverse dynamics: the generalised forces `Q = M(q) qdd + b(q, qd)` under which
            /// the state `x` has the accelerations `qdd` (the forward dynamics' inverse).
            pub fn inverse_dynamics(
                &self,
                x: &#na::SVector<f64, #nx_l>,
                qdd: &#na::SVector<f64, #n_l>,
            ) -> #na::SVector<f64, #n_l> {
                #p_let
                let mut forces = #na::SVector::<f64, #n_l>::zeros();
                kernels::inverse_dynamics(x, qdd, #p_arg &mut forces);
                forces
            }
        }
    };
    Ok(Some((kernels, methods)))
}

/// Both results, or every error of the two.
fn both<A, B>(a: syn::Result<A>, b: syn::Result<B>) -> syn::Result<(A, B)> {
    match (a, b) {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (Err(mut e), Err(f)) => {
            e.combine(f);
            Err(e)
        }
        (Err(e), _) | (_, Err(e)) => Err(e),
    }
}

fn kind(v: &Val<'_>) -> &'static str {
    match v {
        Val::F(_) => "an f64",
        Val::I(_) => "an integer",
        Val::Arr(_) => "an array",
        Val::Rec(..) => "a struct",
        Val::Tup(_) => "a tuple",
        Val::Unit => "no value (the last statement ends with `;`)",
    }
}

/// For a Lagrangian model: the plain fn `rate(x, u, p)`, which the plain `step` integrates
/// (the user wrote no state derivative), and the kernel it calls. `rate` is the ODE at the
/// symbols `x`, `u`, `p`. In stage mode the dynamics already have that kernel
/// (`kernels::rate`, over nalgebra vectors), so none is emitted a second time.
pub(crate) fn rate_items<'g>(
    g: &'g Graph,
    model: &Model,
    (x, u, p): (&[Expr<'g>], &[Expr<'g>], &[Expr<'g>]),
    rate: &[Expr<'g>],
    stage_mode: bool,
) -> costate_codegen::Result<Option<(Option<TokenStream>, TokenStream)>> {
    let (Some(state), Some(control)) = (model.by_role(Role::State), model.by_role(Role::Control))
    else {
        return Ok(None);
    };
    if !model.derives_rate() {
        return Ok(None);
    }
    let params = model.by_role(Role::Params);
    let (s, c) = (state.ident(), control.ident());
    let n = proc_macro2::Literal::usize_unsuffixed(state.len());
    let (p_param, p_arg) = match params {
        Some(p) => {
            let p = p.ident();
            (quote!(, p: &#p), quote!(&p.to_array(),))
        }
        None => (quote!(), quote!()),
    };
    let ident = syn::Ident::new(RATE, Span::call_site());
    let doc = if model.robot.is_some() {
        quote! {
            /// The state derivative `(v, qdd)` of the robot, `qdd = M(q)^-1 (joint_forces(x, u)
            /// - C(q, v) v - g(q))` by the macro's rigid-body dynamics of the URDF: what the
            /// plain `step` integrates.
        }
    } else {
        quote! {
            /// The state derivative `(qd, qdd)` of Lagrange's equations, `qdd = M(q)^-1 (Q + dT/dq
            /// - dV/dq - (d^2 T / dqd dq) qd)` with `M = d^2 T / dqd^2`, derived by the macro from
            /// the declared energies and forces: what the plain `step` integrates.
        }
    };
    if stage_mode {
        let plain = quote! {
            #doc
            pub fn #ident(x: &#s, u: &#c #p_param) -> #s {
                let mut xdot = __costate::nalgebra::SVector::<f64, #n>::zeros();
                kernels::rate(&x.to_vector(), &u.to_vector(), #p_arg &mut xdot);
                #s::from_vector(&xdot)
            }
        };
        return Ok(Some((None, plain)));
    }
    let mut inputs = vec![("x", x, false), ("u", u, false)];
    if params.is_some() {
        inputs.push(("p", p, false));
    }
    let kernel = kernel::emit(
        g,
        Kernel {
            name: RATE_KERNEL.into(),
            doc: "The state derivative `(qd, qdd)` derived from the Lagrangian".into(),
            inputs,
            outputs: vec![("rate", Out::Array(rate.to_vec()))],
        },
    )?;
    let kernel_ident = syn::Ident::new(RATE_KERNEL, Span::call_site());
    let plain = quote! {
        #doc
        pub fn #ident(x: &#s, u: &#c #p_param) -> #s {
            let mut rate = [0.0f64; #n];
            kernels::#kernel_ident(&x.to_array(), &u.to_array(), #p_arg &mut rate);
            #s::from_array(&rate)
        }
    };
    Ok(Some((Some(kernel), plain)))
}
