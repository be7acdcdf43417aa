//! The robot form: `#[robot(urdf = "robots/ur5.urdf", integrator = rk4, dt = 0.01)] pub struct
//! Ur5;` declares a rigid-body tree from its URDF (read at expansion time by `urdf.rs`).
//!
//! It is a declaration that writes declarations: [`prepare`] runs before the parse, reads the
//! file and replaces the item by what a user would otherwise write by hand, so every later
//! phase reads an ordinary model and knows of the robot only where it must:
//! - `#[state] pub struct State { pub q: [f64; N], pub v: [f64; N] }` and `#[control] pub struct
//!   Control { pub tau: [f64; N] }`, one entry per movable joint in tree order ([`JOINTS`]);
//! - `#[params] pub struct Ur5 { pub gravity: [f64; 3] }` (default `[0.0, 0.0, -9.81]`,
//!   Pinocchio's), so gravity is a run-time parameter; with `payload = "tool0"`, also
//!   `payload_mass: f64` and `payload_com: [f64; 3]` (default 0: no payload), a point mass at
//!   that frame (its coordinates), which [`derived_rate`] adds to the inertia of the body the
//!   frame is fixed to (`RigidBody::add_payload`), so the parameter Jacobian covers it too;
//! - `#[dynamics(continuous, integrator = rk4, dt = 0.01)] pub fn joint_forces(x: &State, u:
//!   &Control) -> [f64; N]`: the generalised forces, `tau - damping v - friction tanh(v /
//!   FRICTION_VELOCITY)` from each joint's `<dynamics>`, as a plain body the interpreter reads.
//!
//! Then [`derived_rate`] turns those forces into the state derivative `(v, qdd)`, `qdd` by
//! CRBA + `L D L'` (`costate_codegen::rigid`): on the arms measured in `aba.rs`'s docs it
//! takes 6-22% fewer operations than the ABA for the accelerations and 6-21% fewer for their
//! lambda-Hessian (what DDP calls per knot); only the Jacobian is 2-7% cheaper by the ABA,
//! and stage mode differentiates one expression, so one algorithm serves all three kernels.
//! The rest (integrators, stage or unrolled derivatives, the plain `rate` and `step`) is the
//! Lagrangian form's path (`Model::derives_rate`). [`frame_position`] is the interpreter's
//! `frame_position("ee_link", x)` in cost bodies, and [`items`] the emitted constants, the
//! `Frame` type and the plain `frame_position` those bodies call as ordinary Rust.

use std::path::PathBuf;

use costate_codegen::rigid::{Tree, orientation_distance, orientation_error, placement_error};
use costate_codegen::{Expr, Graph};
use proc_macro2::{Delimiter, Group, Literal, TokenStream, TokenTree};
use quote::quote;
use syn::{Item, ItemMod, ItemStruct, parse_quote};

use crate::build::{Interp, Val, flatten, record};
use crate::errors::{Errors, err};
use crate::kernel::{self, Kernel, Out};
use crate::parse::{Model, Role};

/// The attribute that declares a robot.
pub(crate) const ROBOT: &str = "robot";
/// The call of cost bodies that gives a frame's position in the world.
const FRAME_POSITION: &str = "frame_position";
/// The params' default gravity (Pinocchio's), which `gravity_torque(x)` in a cost body uses:
/// a cost does not read the dynamics' parameters.
const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];
/// The speed (rad/s or m/s) over which Coulomb friction `F sign(v)` is smoothed to
/// `F tanh(v / FRICTION_VELOCITY)`: differentiable, and within 1 - tanh(3) = 0.5% of `F` above
/// three times this speed.
const FRICTION_VELOCITY: f64 = 0.01;

/// A robot read from its URDF.
pub(crate) struct Robot {
    /// The file, absolute (the expansion `include_bytes!`s it, so cargo rebuilds on a change).
    pub path: PathBuf,
    /// Its tree: the movable joints' bodies and every named frame.
    pub tree: Tree,
    /// The frame `payload = ".."` names, a frame of the tree on a moving body: the params
    /// then carry the payload's mass and centre of mass after gravity.
    pub payload: Option<String>,
}

/// Replaces a `#[robot(urdf = "..", ..)]` struct in `module` by the items it stands for (see
/// the module docs). `Ok(None)` when there is none; `Err(())` after an error in the
/// declaration or the file, recorded in `errors` (the model is then not built: its state
/// does not exist).
pub(crate) fn prepare(module: &mut ItemMod, errors: &mut Errors) -> Result<Option<Robot>, ()> {
    let Some((_, items)) = &mut module.content else {
        return Ok(None);
    };
    let Some(at) = items.iter().position(|i| robot_attr(i).is_some()) else {
        return Ok(None);
    };
    let mut bad = false;
    let Item::Struct(s) = items[at].clone() else {
        unreachable!("robot_attr matches structs only")
    };
    if let Some(second) = items.iter().skip(at + 1).find_map(robot_attr) {
        errors.at(
            second,
            "a model has one #[robot]; declare another robot in its own module",
        );
        bad = true;
    }
    if !matches!(s.fields, syn::Fields::Unit) {
        errors.at(
            &s.fields,
            format!("the robot's struct is its parameters, generated from the URDF (`gravity: [f64; 3]`, and with `payload = \"frame\"` `payload_mass: f64`, `payload_com: [f64; 3]`): write `pub struct {};`", s.ident),
        );
        bad = true;
    }
    let attr = robot_attr(&items[at]).expect("found above").clone();
    let Options {
        file,
        payload,
        rest: options,
    } = match options(&attr) {
        Ok(o) => o,
        Err(e) => {
            errors.push(e);
            return Err(());
        }
    };
    let dir = std::env::var_os("CARGO_MANIFEST_DIR").map_or_else(PathBuf::new, PathBuf::from);
    let path = dir.join(file.value());
    if !path.is_file() {
        // the message names the literal, not the absolute path: it reads the same on any machine
        errors.at(
            &file,
            format!("no URDF file at `{}`: the path is relative to the directory of the crate's Cargo.toml (`CARGO_MANIFEST_DIR`)", file.value()),
        );
        return Err(());
    }
    let tree = match crate::urdf::read_tree(&path) {
        Ok(t) => t,
        Err(e) => {
            errors.at(&file, format!("{e}"));
            return Err(());
        }
    };
    if let Some(frame) = &payload
        && let Err(e) = payload_frame(&tree, frame)
    {
        errors.push(e);
        bad = true;
    }
    if bad {
        return Err(());
    }
    let payload = payload.map(|f| f.value());
    let generated = declarations(&s, &tree, payload.as_deref(), options);
    items.splice(at..=at, generated);
    Ok(Some(Robot {
        path,
        tree,
        payload,
    }))
}

/// The `#[robot(..)]` attribute of a struct item.
fn robot_attr(item: &Item) -> Option<&syn::Attribute> {
    let Item::Struct(s) = item else { return None };
    s.attrs.iter().find(|a| a.path().is_ident(ROBOT))
}

/// What a `#[robot(..)]` says.
struct Options {
    /// The `urdf = ".."` literal.
    file: syn::LitStr,
    /// The `payload = ".."` literal, a frame's name.
    payload: Option<syn::LitStr>,
    /// The other options, which go to the generated `#[dynamics(continuous, ..)]` as they
    /// are (its parser checks them, at their tokens).
    rest: TokenStream,
}

/// The options of a `#[robot(..)]` attribute.
fn options(attr: &syn::Attribute) -> syn::Result<Options> {
    const SHAPE: &str = "write `#[robot(urdf = \"robots/arm.urdf\", integrator = rk4, dt = 0.01)]` (the path relative to the crate's Cargo.toml; `payload = \"frame\"` and `derivatives = stages` or `unrolled` may follow)";
    let syn::Meta::List(list) = &attr.meta else {
        return err(attr, SHAPE);
    };
    let metas = list.parse_args_with(
        syn::punctuated::Punctuated::<syn::MetaNameValue, syn::Token![,]>::parse_terminated,
    )?;
    let mut file = None;
    let mut payload = None;
    let mut rest = Vec::new();
    for m in metas {
        if m.path.is_ident("payload") {
            match &m.value {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => payload = Some(s.clone()),
                other => {
                    return err(
                        other,
                        "the payload's frame is named by a string literal: `payload = \"tool0\"`",
                    );
                }
            }
        } else if m.path.is_ident("urdf") {
            match &m.value {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => file = Some(s.clone()),
                other => {
                    return err(
                        other,
                        "the URDF's path is a string literal: `urdf = \"robots/arm.urdf\"`",
                    );
                }
            }
        } else {
            rest.push(m);
        }
    }
    let Some(file) = file else {
        return err(attr, SHAPE);
    };
    Ok(Options {
        file,
        payload,
        rest: quote!(#(#rest),*),
    })
}

/// The frame a `payload = ".."` literal names: an error on the literal unless it is a frame
/// of the URDF (listing them, as a cost body's `frame_position` does) on a moving body (a
/// payload on the fixed base moves with nothing: its parameters would change no dynamics).
fn payload_frame(tree: &Tree, name: &syn::LitStr) -> syn::Result<usize> {
    let k = frame_named(tree, name)?;
    if tree.frames()[k].parent.is_none() {
        return err(
            name,
            format!(
                "frame `{}` is fixed to the base: a payload there moves with nothing and changes no dynamics; name a frame on a moving body (the last link, or a tool frame fixed to it)",
                name.value()
            ),
        );
    }
    Ok(k)
}

fn lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// What the `#[robot]` struct stands for: the state, the control, the parameters (gravity,
/// then the payload's mass and centre of mass at the frame `payload` names, if it names one)
/// and the generalised forces as the dynamics fn.
fn declarations(
    s: &ItemStruct,
    tree: &Tree,
    payload: Option<&str>,
    options: TokenStream,
) -> Vec<Item> {
    let n = lit(tree.dof());
    let (vis, ident) = (&s.vis, &s.ident);
    let docs = s.attrs.iter().filter(|a| !a.path().is_ident(ROBOT));
    let forces = tree.bodies().iter().enumerate().map(|(i, b)| {
        let i = lit(i);
        let mut e = quote!(u.tau[#i]);
        if b.damping != 0.0 {
            let d = Literal::f64_suffixed(b.damping);
            e = quote!(#e - #d * x.v[#i]);
        }
        if b.friction != 0.0 {
            let (f, w) = (
                Literal::f64_suffixed(b.friction),
                Literal::f64_suffixed(FRICTION_VELOCITY),
            );
            e = quote!(#e - #f * (x.v[#i] / #w).tanh());
        }
        e
    });
    let friction = Literal::f64_unsuffixed(FRICTION_VELOCITY);
    let gravity = DEFAULT_GRAVITY.map(|x| {
        let magnitude = Literal::f64_unsuffixed(x.abs());
        if x < 0.0 {
            quote!(-#magnitude)
        } else {
            quote!(#magnitude)
        }
    });
    // a robot without payload gets exactly the params it had before payloads existed
    let payload_fields = payload.map(|frame| {
        let mass_doc = format!(
            " The payload's mass (kg): a point mass at `payload_com` in the frame `{frame}`, added to the inertia of the body that frame is fixed to (0: no payload)."
        );
        let com_doc = format!(
            " The payload's centre of mass in the frame `{frame}`'s coordinates (m)."
        );
        quote! {
            #[doc = #mass_doc]
            #[default = 0.0]
            pub payload_mass: f64,
            #[doc = #com_doc]
            #[default = [0.0, 0.0, 0.0]]
            pub payload_com: [f64; 3],
        }
    });
    let forces_doc = format!(
        " The generalised forces: the joint torques less each joint's `<dynamics>` viscous damping `damping v` and Coulomb friction, smoothed as `friction tanh(v / {friction})` (differentiable; within 0.5% of `friction sign(v)` above three times that speed). The macro's forward dynamics turn them into the accelerations."
    );
    vec![
        parse_quote! {
            /// Joint positions (rad, or m for prismatic joints) then velocities, one entry per
            /// movable joint of the URDF in tree order (`JOINTS` names them).
            #[state]
            pub struct State {
                /// Positions.
                pub q: [f64; #n],
                /// Velocities.
                pub v: [f64; #n],
            }
        },
        parse_quote! {
            /// Joint torques (N m, or N for prismatic joints), in `JOINTS` order.
            #[control]
            pub struct Control {
                /// Torques.
                pub tau: [f64; #n],
            }
        },
        parse_quote! {
            #(#docs)*
            #[params]
            #vis struct #ident {
                /// Gravity in the world frame (m/s^2).
                #[default = [#(#gravity),*]]
                pub gravity: [f64; 3],
                #payload_fields
            }
        },
        parse_quote! {
            #[doc = #forces_doc]
            #[dynamics(continuous, #options)]
            pub fn joint_forces(x: &State, u: &Control) -> [f64; #n] {
                [#(#forces),*]
            }
        },
    ]
}

/// For a robot model, the state derivative `(v, qdd)` at the symbols `x`, `u` under the
/// parameters `params` (gravity, then the payload's mass and centre of mass if the robot has
/// one), `qdd` by CRBA + `L D L'` from the generalised forces the dynamics fn gives; `None`
/// for other models.
pub(crate) fn derived_rate<'g>(
    g: &'g Graph,
    model: &Model,
    (x, u): (&[Expr<'g>], &[Expr<'g>]),
    params: Option<&Val<'g>>,
) -> Option<syn::Result<Val<'g>>> {
    let robot = model.robot.as_ref()?;
    let (d, state, control) = (
        model.dynamics.as_ref()?,
        model.by_role(Role::State)?,
        model.by_role(Role::Control)?,
    );
    let rate = || -> syn::Result<Val<'g>> {
        let value =
            Interp::new(g, model).call(&d.item, vec![record(state, x), record(control, u)])?;
        let mut tau = Vec::new();
        flatten(&value, &mut tau);
        let mut p = Vec::new();
        if let Some(v) = params {
            flatten(v, &mut p);
        }
        let internal = |e: costate_codegen::Error| {
            syn::Error::new_spanned(
                &d.item.sig.ident,
                format!("internal error of costate-codegen: {e}"),
            )
        };
        let n = robot.tree.dof();
        let (q, v) = x.split_at(n);
        let gravity = [p[0], p[1], p[2]];
        let mut body = g.rigid_body(&robot.tree, q, v, gravity).map_err(internal)?;
        if let Some(frame) = &robot.payload {
            // the params' fields after gravity (`declarations`): mass, then the centre of mass
            body.add_payload(frame, p[3], [p[4], p[5], p[6]])
                .map_err(internal)?;
        }
        let qdd = body.forward_dynamics_ldl(&tau).map_err(internal)?;
        let rate: Vec<Expr<'g>> = v.iter().copied().chain(qdd).collect();
        Ok(record(state, &rate))
    };
    Some(rate())
}

/// What a robot's cost bodies may call, by name; every one takes the state, and all but
/// `gravity_torque` a frame's name first (see the grammar's docs in `lib.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RobotFn {
    /// `frame_position("f", x) -> [f64; 3]`: the origin in the world.
    Position,
    /// `frame_rotation("f", x) -> [[f64; 3]; 3]`: the axes in the world (columns), by rows.
    Rotation,
    /// `frame_velocity("f", x) -> [f64; 6]`: linear then angular, world-aligned axes.
    Velocity,
    /// `orientation_error("f", x, target) -> [f64; 3]`: `sin(theta) a` of `target' R`.
    OrientationError,
    /// `orientation_distance("f", x, target) -> f64`: `1 - cos(theta)`.
    OrientationDistance,
    /// `placement_error("f", x, rotation, position) -> [f64; 6]`: `log6(M*^-1 M)`, linear
    /// then angular.
    PlacementError,
    /// `gravity_torque(x) -> [f64; N]`: `g(q)` under the default gravity.
    GravityTorque,
}

impl RobotFn {
    const ALL: [RobotFn; 7] = [
        RobotFn::Position,
        RobotFn::Rotation,
        RobotFn::Velocity,
        RobotFn::OrientationError,
        RobotFn::OrientationDistance,
        RobotFn::PlacementError,
        RobotFn::GravityTorque,
    ];

    /// The fn called `name`, if a robot has one.
    pub(crate) fn named(name: &str) -> Option<RobotFn> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    fn name(self) -> &'static str {
        match self {
            RobotFn::Position => FRAME_POSITION,
            RobotFn::Rotation => "frame_rotation",
            RobotFn::Velocity => "frame_velocity",
            RobotFn::OrientationError => "orientation_error",
            RobotFn::OrientationDistance => "orientation_distance",
            RobotFn::PlacementError => "placement_error",
            RobotFn::GravityTorque => "gravity_torque",
        }
    }

    /// How a call is written, for the errors.
    fn shape(self) -> &'static str {
        match self {
            RobotFn::Position => {
                "`frame_position` takes a frame's name and the state: `frame_position(\"ee_link\", x)`"
            }
            RobotFn::Rotation => {
                "`frame_rotation` takes a frame's name and the state: `frame_rotation(\"ee_link\", x)`"
            }
            RobotFn::Velocity => {
                "`frame_velocity` takes a frame's name and the state: `frame_velocity(\"ee_link\", x)`"
            }
            RobotFn::OrientationError => {
                "`orientation_error` takes a frame's name, the state and the target rotation (`[[f64; 3]; 3]` by rows, or its 9 entries row by row): `orientation_error(\"ee_link\", x, c.rotation)`"
            }
            RobotFn::OrientationDistance => {
                "`orientation_distance` takes a frame's name, the state and the target rotation (`[[f64; 3]; 3]` by rows, or its 9 entries row by row): `orientation_distance(\"ee_link\", x, c.rotation)`"
            }
            RobotFn::PlacementError => {
                "`placement_error` takes a frame's name, the state, the target rotation (`[[f64; 3]; 3]` by rows, or its 9 entries row by row) and the target position (`[f64; 3]`): `placement_error(\"ee_link\", x, c.rotation, c.position)`"
            }
            RobotFn::GravityTorque => "`gravity_torque` takes the state: `gravity_torque(x)`",
        }
    }

    /// Whether its first argument is a frame's name.
    fn takes_frame(self) -> bool {
        self != RobotFn::GravityTorque
    }

    /// Whether a target rotation follows the state.
    fn takes_target(self) -> bool {
        matches!(
            self,
            RobotFn::OrientationError | RobotFn::OrientationDistance | RobotFn::PlacementError
        )
    }

    /// Whether a target position follows the target rotation.
    fn takes_position(self) -> bool {
        self == RobotFn::PlacementError
    }
}

/// A call of a robot's fn in a body (see [`RobotFn`]), with exact derivatives as any
/// expression. A frame name that is not a frame of the URDF is an error on it, listing the
/// frames; a state that is not the model's `State`, a target rotation that is not nine
/// numbers or a target position that is not three, an error on that argument.
pub(crate) fn call<'g>(
    interp: &mut Interp<'_, 'g>,
    robot: &Robot,
    f: RobotFn,
    call: &syn::ExprCall,
) -> syn::Result<Val<'g>> {
    let shape = f.shape();
    let args: Vec<&syn::Expr> = call.args.iter().collect();
    let want = 1
        + usize::from(f.takes_frame())
        + usize::from(f.takes_target())
        + usize::from(f.takes_position());
    if args.len() != want {
        return err(call, shape);
    }
    let frame = if f.takes_frame() {
        Some(frame_index(robot, args[0], shape)?)
    } else {
        None
    };
    let state = args[usize::from(f.takes_frame())];
    let value = interp.expr(state)?;
    let model = interp.model();
    let state_ident = model.by_role(Role::State).map(|s| s.ident().to_string());
    let mut x = Vec::new();
    match &value {
        Val::Rec(ty, _) if Some(ty) == state_ident.as_ref() => flatten(&value, &mut x),
        _ => return err(state, shape),
    }
    let target = if f.takes_target() {
        let arg = args[2];
        let value = interp.expr(arg)?;
        let mut t = Vec::new();
        let nine = match &value {
            Val::Arr(rows) if rows.len() == 3 => rows
                .iter()
                .all(|r| matches!(r, Val::Arr(r) if r.len() == 3 && r.iter().all(|e| matches!(e, Val::F(_))))),
            Val::Arr(entries) => {
                entries.len() == 9 && entries.iter().all(|e| matches!(e, Val::F(_)))
            }
            _ => false,
        };
        if !nine {
            return err(arg, shape);
        }
        flatten(&value, &mut t);
        Some([0, 1, 2].map(|i| [t[3 * i], t[3 * i + 1], t[3 * i + 2]]))
    } else {
        None
    };
    let position = if f.takes_position() {
        let arg = args[3];
        let value = interp.expr(arg)?;
        match &value {
            Val::Arr(entries)
                if entries.len() == 3 && entries.iter().all(|e| matches!(e, Val::F(_))) => {}
            _ => return err(arg, shape),
        }
        let mut t = Vec::new();
        flatten(&value, &mut t);
        Some([t[0], t[1], t[2]])
    } else {
        None
    };
    let g = interp.graph();
    let n = robot.tree.dof();
    let internal = |e: costate_codegen::Error| {
        syn::Error::new_spanned(call, format!("internal error of costate-codegen: {e}"))
    };
    let gravity = if f == RobotFn::GravityTorque {
        DEFAULT_GRAVITY.map(|x| g.constant(x))
    } else {
        [g.constant(0.0); 3]
    };
    let body = g
        .rigid_body(&robot.tree, &x[..n], &x[n..], gravity)
        .map_err(internal)?;
    let floats = |v: &[Expr<'g>]| Val::Arr(v.iter().map(|&e| Val::F(e)).collect());
    let Some(k) = frame else {
        return Ok(floats(&body.gravity_torques()));
    };
    let state = body.frame_state(k).expect("k is a frame of the tree");
    let r = &state.placement.rotation;
    Ok(match f {
        RobotFn::Position => floats(&state.placement.translation),
        RobotFn::Rotation => Val::Arr(r.iter().map(|row| floats(row)).collect()),
        RobotFn::Velocity => {
            let m = state.world_aligned_velocity();
            floats(&[m.linear, m.angular].concat())
        }
        RobotFn::OrientationError => {
            floats(&orientation_error(&target.expect("takes a target"), r))
        }
        RobotFn::OrientationDistance => {
            Val::F(orientation_distance(&target.expect("takes a target"), r))
        }
        RobotFn::PlacementError => floats(&placement_error(
            &target.expect("takes a target"),
            &position.expect("takes a position"),
            r,
            &state.placement.translation,
        )),
        RobotFn::GravityTorque => unreachable!("takes no frame"),
    })
}

/// The frame a name literal names: an error on the literal unless it is one of the URDF's,
/// listing them.
fn frame_index(robot: &Robot, name: &syn::Expr, shape: &str) -> syn::Result<usize> {
    let syn::Expr::Lit(syn::ExprLit {
        lit: syn::Lit::Str(name),
        ..
    }) = name
    else {
        return err(name, shape);
    };
    frame_named(&robot.tree, name)
}

/// The frame of the tree a string literal names: an error on the literal listing the frames
/// if there is none.
fn frame_named(tree: &Tree, name: &syn::LitStr) -> syn::Result<usize> {
    tree.frame(&name.value()).ok_or_else(|| {
        let frames: Vec<&str> = tree.frames().iter().map(|f| f.name.as_str()).collect();
        let e = costate_codegen::Error::UnknownFrame {
            name: name.value(),
            frames: frames.join(", "),
        };
        syn::Error::new_spanned(name, format!("{e}"))
    })
}

/// The plain Rust of a fn of a robot model: each `frame_position("name", ..)` (and every other
/// [`RobotFn`] of a frame) becomes `frame_position(Frame(k), ..)`, the emitted fn over the
/// frame's index (resolved here, so the plain code cannot name a frame that does not exist
/// either).
pub(crate) fn plain_frame_calls(tokens: TokenStream, robot: &Robot) -> TokenStream {
    let mut out = Vec::new();
    let mut after_call = false;
    for tt in tokens {
        let tt = match tt {
            TokenTree::Group(group) => {
                let inner = if after_call && group.delimiter() == Delimiter::Parenthesis {
                    resolve_name(group.stream(), robot)
                } else {
                    group.stream()
                };
                let mut new = Group::new(group.delimiter(), plain_frame_calls(inner, robot));
                new.set_span(group.span());
                TokenTree::Group(new)
            }
            other => other,
        };
        after_call = matches!(&tt, TokenTree::Ident(i)
            if RobotFn::named(&i.to_string()).is_some_and(RobotFn::takes_frame));
        out.push(tt);
    }
    out.into_iter().collect()
}

/// The arguments of a frame's [`RobotFn`] call with its leading name literal as `Frame(k)`.
fn resolve_name(args: TokenStream, robot: &Robot) -> TokenStream {
    let mut tokens = args.into_iter();
    let Some(first) = tokens.next() else {
        return TokenStream::new();
    };
    let k = match &first {
        TokenTree::Literal(l) => syn::parse2::<syn::LitStr>(TokenTree::Literal(l.clone()).into())
            .ok()
            .and_then(|s| robot.tree.frame(&s.value())),
        _ => None,
    };
    let first = match k {
        Some(k) => {
            let k = lit(k);
            quote!(Frame(#k))
        }
        None => first.into(),
    };
    first.into_iter().chain(tokens).collect()
}

/// The emitted items of a robot model: the joints' names and limits, the frames, the plain
/// twins of the [`RobotFn`]s and their kernels, and the `include_bytes!` of the URDF that
/// makes cargo rebuild when it changes.
pub(crate) fn items<'g>(
    g: &'g Graph,
    robot: &Robot,
    x: &[Expr<'g>],
) -> costate_codegen::Result<(TokenStream, TokenStream)> {
    let tree = &robot.tree;
    let n = tree.dof();
    let (q, v) = x.split_at(n);
    let zero = g.constant(0.0);
    let body = g.rigid_body(tree, q, v, [zero; 3])?;
    let frames = tree.frames();
    let (mut positions, mut rotations, mut velocities) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..frames.len() {
        let f = body.frame_state(k).expect("k is a frame");
        positions.extend(f.placement.translation);
        rotations.extend(f.placement.rotation.iter().flatten());
        let m = f.world_aligned_velocity();
        velocities.extend(m.linear.into_iter().chain(m.angular));
    }
    let weighed = g.rigid_body(tree, q, v, DEFAULT_GRAVITY.map(|x| g.constant(x)))?;
    let kernel = |name: &str, doc: &str, inputs, out| {
        kernel::emit(
            g,
            Kernel {
                name: name.into(),
                doc: doc.into(),
                inputs,
                outputs: vec![("out", Out::Array(out))],
            },
        )
    };
    let kernels = [
        kernel(
            "frame_positions",
            "Every frame's position in the world (`FRAMES` order, x y z each) at the joint positions `q`",
            vec![("q", q, false)],
            positions,
        )?,
        kernel(
            "frame_rotations",
            "Every frame's rotation in the world (`FRAMES` order, 9 entries by rows each) at the joint positions `q`",
            vec![("q", q, false)],
            rotations,
        )?,
        kernel(
            "frame_velocities",
            "Every frame's velocity in world-aligned axes (`FRAMES` order, linear then angular) at the joint positions `q` and velocities `v`",
            vec![("q", q, false), ("v", v, false)],
            velocities,
        )?,
        kernel(
            "gravity_torques",
            "The gravity torques `g(q)` under the default gravity at the joint positions `q`",
            vec![("q", q, false)],
            weighed.gravity_torques(),
        )?,
    ];
    let kernel = quote!(#(#kernels)*);
    let float = |x: f64| {
        if x.is_finite() {
            let l = Literal::f64_suffixed(x);
            quote!(#l)
        } else if x > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        }
    };
    let limit = |f: fn(&costate_codegen::rigid::Limits) -> f64| -> Vec<TokenStream> {
        tree.bodies().iter().map(|b| float(f(&b.limits))).collect()
    };
    let (lower, upper, velocity, effort) = (
        limit(|l| l.lower),
        limit(|l| l.upper),
        limit(|l| l.velocity),
        limit(|l| l.effort),
    );
    let joints = tree.bodies().iter().map(|b| b.joint.as_str());
    let names = frames.iter().map(|f| f.name.as_str());
    let (n_l, nf) = (lit(n), lit(frames.len()));
    let path = robot.path.display().to_string();
    let small_angle = Literal::f64_suffixed(costate_codegen::rigid::orientation::SMALL_ANGLE);
    let near_pi = Literal::f64_suffixed(costate_codegen::rigid::orientation::NEAR_PI);
    let path_doc = format!(
        " The URDF the robot was read from, `{path}`: included so that cargo rebuilds the model when it changes."
    );
    let plain = quote! {
        #[doc = #path_doc]
        const _: &[u8] = include_bytes!(#path);
        /// The movable joints' names, in tree order: the order of `State::q`, `State::v` and
        /// `Control::tau`.
        pub const JOINTS: [&str; #n_l] = [#(#joints),*];
        /// Each joint's lowest position from its URDF `<limit>` (`-inf` where it has none,
        /// as for a continuous joint).
        // the URDF's literals (a limit of 3.14159265359 is what the file says, not pi)
        #[allow(clippy::approx_constant)]
        pub const POSITION_LOWER: [f64; #n_l] = [#(#lower),*];
        /// Each joint's highest position (`inf` where it has none).
        #[allow(clippy::approx_constant)]
        pub const POSITION_UPPER: [f64; #n_l] = [#(#upper),*];
        /// Each joint's largest speed magnitude (`inf` where the URDF gives none).
        pub const VELOCITY_LIMIT: [f64; #n_l] = [#(#velocity),*];
        /// Each joint's largest torque magnitude (`inf` where the URDF gives none).
        pub const EFFORT_LIMIT: [f64; #n_l] = [#(#effort),*];
        /// The robot's frames (links, joints, fixed joints), Pinocchio's order.
        pub const FRAMES: [&str; #nf] = [#(#names),*];
        /// A frame of the robot: an index into `FRAMES` that is always valid.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct Frame(usize);
        impl Frame {
            /// The frame of that name (the first, if several share it), if there is one.
            pub fn named(name: &str) -> Option<Frame> {
                FRAMES.iter().position(|f| *f == name).map(Frame)
            }
            /// Its name.
            pub fn name(self) -> &'static str {
                FRAMES[self.0]
            }
        }
        /// The frame's origin in the world at the state's joint positions: what
        /// `frame_position("name", x)` gives in a cost body (where the name is checked at
        /// compile time and becomes a `Frame`).
        pub fn frame_position(frame: Frame, x: &State) -> [f64; 3] {
            let mut all = [0.0f64; 3 * #nf];
            kernels::frame_positions(&x.q, &mut all);
            [all[3 * frame.0], all[3 * frame.0 + 1], all[3 * frame.0 + 2]]
        }
        /// The frame's rotation in the world (its axes are the columns), by rows:
        /// `frame_rotation("name", x)` of a cost body.
        pub fn frame_rotation(frame: Frame, x: &State) -> [[f64; 3]; 3] {
            let mut all = [0.0f64; 9 * #nf];
            kernels::frame_rotations(&x.q, &mut all);
            let r = &all[9 * frame.0..9 * frame.0 + 9];
            [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]]
        }
        /// The frame's velocity in world-aligned axes at its origin, linear (its origin's
        /// velocity in the world) then angular (Pinocchio's `LOCAL_WORLD_ALIGNED`):
        /// `frame_velocity("name", x)` of a cost body.
        pub fn frame_velocity(frame: Frame, x: &State) -> [f64; 6] {
            let mut all = [0.0f64; 6 * #nf];
            kernels::frame_velocities(&x.q, &x.v, &mut all);
            let m = &all[6 * frame.0..6 * frame.0 + 6];
            [m[0], m[1], m[2], m[3], m[4], m[5]]
        }
        /// The joint torques that hold the state's positions against the default gravity
        /// `[0.0, 0.0, -9.81]` (RNEA at zero velocity and acceleration):
        /// `gravity_torque(x)` of a cost body.
        pub fn gravity_torque(x: &State) -> [f64; #n_l] {
            let mut tau = [0.0f64; #n_l];
            kernels::gravity_torques(&x.q, &mut tau);
            tau
        }
        /// A target rotation for `orientation_error` and `orientation_distance`: a 3x3 by
        /// rows, or its 9 entries row by row (as a `#[cost_inputs]` field holds it).
        pub trait RotationRows: Copy {
            /// The rows.
            fn rows(self) -> [[f64; 3]; 3];
        }
        impl RotationRows for [[f64; 3]; 3] {
            fn rows(self) -> [[f64; 3]; 3] {
                self
            }
        }
        impl RotationRows for [f64; 9] {
            fn rows(self) -> [[f64; 3]; 3] {
                let r = self;
                [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]]
            }
        }
        /// The frame's orientation error from `target`: the vee of the skew part of
        /// `E = target' R`, `sin(theta) a` for `E` the rotation by `theta` about `a`
        /// (the SO(3) log to first order, zero again at `theta = pi`; see
        /// `costate_codegen::rigid::orientation`): `orientation_error("name", x, target)`
        /// of a cost body.
        pub fn orientation_error(frame: Frame, x: &State, target: impl RotationRows) -> [f64; 3] {
            let (t, r) = (target.rows(), frame_rotation(frame, x));
            let e = |i: usize, j: usize| t[0][i] * r[0][j] + t[1][i] * r[1][j] + t[2][i] * r[2][j];
            [
                0.5 * (e(2, 1) - e(1, 2)),
                0.5 * (e(0, 2) - e(2, 0)),
                0.5 * (e(1, 0) - e(0, 1)),
            ]
        }
        /// `1 - cos(theta)` for the frame's rotation `E = target' R` from `target` by
        /// `theta`: zero only at the target, 2 at the opposite orientation, `theta^2 / 2`
        /// near it: `orientation_distance("name", x, target)` of a cost body.
        pub fn orientation_distance(frame: Frame, x: &State, target: impl RotationRows) -> f64 {
            let (t, r) = (target.rows(), frame_rotation(frame, x));
            let trace = t
                .iter()
                .flatten()
                .zip(r.iter().flatten())
                .fold(0.0, |sum, (a, b)| sum + a * b);
            1.5 - 0.5 * trace
        }
        /// The frame's placement error from the target placement `(target_rotation,
        /// target_position)`: Pinocchio's `log6(M*^-1 M)`, linear part first, then the angle
        /// times the axis of `target' R` (Crocoddyl's frame placement residual):
        /// `placement_error("name", x, rotation, position)` of a cost body.
        pub fn placement_error(
            frame: Frame,
            x: &State,
            target_rotation: impl RotationRows,
            target_position: [f64; 3],
        ) -> [f64; 6] {
            let (t, r) = (target_rotation.rows(), frame_rotation(frame, x));
            let p = frame_position(frame, x);
            let e: [[f64; 3]; 3] = ::core::array::from_fn(|i| {
                ::core::array::from_fn(|j| t[0][i] * r[0][j] + t[1][i] * r[1][j] + t[2][i] * r[2][j])
            });
            let dp = [p[0] - target_position[0], p[1] - target_position[1], p[2] - target_position[2]];
            let d: [f64; 3] =
                ::core::array::from_fn(|i| t[0][i] * dp[0] + t[1][i] * dp[1] + t[2][i] * dp[2]);
            placement_log(e, d)
        }
        /// Pinocchio's `log6` of the placement `(rotation, translation)` (rotation by rows):
        /// the linear part `V(w)^-1 translation`, then `w = log3(rotation)`, by the branches
        /// of `costate_codegen::rigid::placement_error` (a Taylor series within about 1e-2
        /// of the identity, the axis from the symmetric part within about 1e-2 of `pi`).
        pub fn placement_log(rotation: [[f64; 3]; 3], translation: [f64; 3]) -> [f64; 6] {
            let (e, d) = (rotation, translation);
            let s = [
                0.5 * (e[2][1] - e[1][2]),
                0.5 * (e[0][2] - e[2][0]),
                0.5 * (e[1][0] - e[0][1]),
            ];
            let ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
            let c = 0.5 * (e[0][0] + e[1][1] + e[2][2]) - 0.5;
            let (w, alpha, beta) = if c > 1.0 - #small_angle {
                let k = 1.0 + ss * (1.0 / 6.0 + ss * (3.0 / 40.0 + ss * (5.0 / 112.0)));
                let t2 = k * k * ss;
                (
                    s.map(|si| k * si),
                    1.0 - t2 * (1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0))),
                    1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0)),
                )
            } else {
                let n = ss.sqrt();
                let theta = n.atan2(c);
                let w = if c < #near_pi - 1.0 {
                    let b = |i: usize, j: usize| {
                        if i == j { e[i][i] - c } else { 0.5 * (e[i][j] + e[j][i]) }
                    };
                    let k = if b(0, 0) >= b(1, 1) {
                        if b(0, 0) >= b(2, 2) { 0 } else { 2 }
                    } else if b(1, 1) >= b(2, 2) {
                        1
                    } else {
                        2
                    };
                    let scale = theta / ((1.0 - c) * b(k, k)).max(1.0).sqrt();
                    let signed = if s[k] < 0.0 { -scale } else { scale };
                    [0, 1, 2].map(|i| signed * b(i, k))
                } else {
                    let k = theta / n;
                    s.map(|si| k * si)
                };
                let half_cot = theta * if c >= 0.0 { (1.0 + c) / n } else { n / (1.0 - c) } * 0.5;
                (w, half_cot, (1.0 - half_cot) / (theta * theta))
            };
            let wd = w[0] * d[0] + w[1] * d[1] + w[2] * d[2];
            let cross = [
                w[1] * d[2] - w[2] * d[1],
                w[2] * d[0] - w[0] * d[2],
                w[0] * d[1] - w[1] * d[0],
            ];
            let v: [f64; 3] =
                ::core::array::from_fn(|i| alpha * d[i] - 0.5 * cross[i] + beta * wd * w[i]);
            [v[0], v[1], v[2], w[0], w[1], w[2]]
        }
    };
    Ok((kernel, plain))
}
