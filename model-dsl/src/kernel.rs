//! One kernel of the expansion: a straight-line function writing the nalgebra matrices the
//! model traits hand in, emitted twice from the same optimised expressions, because a proc
//! macro cannot see the target's features but the runtime can:
//!
//! - `{name}_fused`: every single-use product feeding a sum fused into a multiply-add
//!   (`f64::mul_add`), math through `f64`'s methods (the platform's libm; LLVM turns the sine
//!   and cosine of one argument into one `sincos` call), within rounding of the plain
//!   variant; `#[inline(always)]`, so that where the runtime runs it compiled for AVX2 + FMA
//!   each multiply-add is one instruction. Without the runtime's `std` feature,
//!   multiply-adds and math go through `__costate::libm` instead: that crate's `fma` (0.2.16)
//!   dispatches through a function pointer on x86-64, an out-of-line call per multiply-add,
//!   which made the fused variant of the cart-pole twice as slow as the plain one where `std`
//!   gives the hardware instruction inline.
//! - `{name}_plain`: bit for bit what the engine's interpreter computes on the same
//!   expressions (`f64` methods), or, with the runtime's `std` feature off (this crate's
//!   `std`), libm calls for `no_std` targets.
//! - `{name}`, what the trait implementations call: `costate::__kernel_variant!` picks one of
//!   the two (`costate::model::kernels` says which a build and a CPU get: the default x86-64
//!   build runs the fused one compiled for AVX2 + FMA where the CPU has them).

use costate_codegen::{Expr, ExprMatrix, FunctionBuilder, Graph, SymmetricMatrix};
use proc_macro2::{Delimiter, Group, Ident, TokenStream, TokenTree};
use quote::{format_ident, quote};
use syn::{FnArg, ItemFn, Pat};

/// One output parameter of a kernel.
pub(crate) enum Out<'g> {
    /// `&mut [f64; n]`.
    Array(Vec<Expr<'g>>),
    /// `&mut SVector<f64, n>`.
    Vector(Vec<Expr<'g>>),
    /// `&mut SMatrix<f64, r, c>`.
    Matrix(ExprMatrix<'g>),
    /// `&mut SMatrix<f64, n, n>` of a symmetric matrix: the lower triangle computed once,
    /// stored in both triangles.
    Symmetric(SymmetricMatrix<'g>),
}

impl<'g> Out<'g> {
    /// The entries, in the order `FunctionBuilder` takes them.
    fn entries(&self) -> &[Expr<'g>] {
        match self {
            Out::Array(v) | Out::Vector(v) => v,
            Out::Matrix(m) => m.entries(),
            Out::Symmetric(s) => s.lower(),
        }
    }

    /// The same shape holding `entries` instead.
    fn with(&self, entries: &[Expr<'g>]) -> costate_codegen::Result<Self> {
        Ok(match self {
            Out::Array(_) => Out::Array(entries.to_vec()),
            Out::Vector(_) => Out::Vector(entries.to_vec()),
            Out::Matrix(m) => Out::Matrix(ExprMatrix::from_row_major(
                m.rows(),
                m.cols(),
                entries.to_vec(),
            )?),
            Out::Symmetric(s) => Out::Symmetric(SymmetricMatrix::from_packed_lower(
                s.dim(),
                entries.to_vec(),
            )?),
        })
    }
}

/// One input parameter of a kernel: its name, its symbols, and whether it is an `&SVector`
/// (else an `&[f64; n]`).
pub(crate) type Input<'a, 'g> = (&'static str, &'a [Expr<'g>], bool);

/// A kernel to emit: its name, what its doc says it computes, inputs (`true`: an
/// `&SVector`, `false`: an `&[f64; n]`) and outputs, in parameter order.
pub(crate) struct Kernel<'a, 'g> {
    pub(crate) name: String,
    pub(crate) doc: String,
    pub(crate) inputs: Vec<Input<'a, 'g>>,
    pub(crate) outputs: Vec<(&'static str, Out<'g>)>,
}

/// The two variants of `k`, the function `{name}` that runs one of them, and a const
/// `{NAME}_OPS` with its operation count (that of the plain variant; a fused multiply-add
/// counts as its multiplication and addition).
pub(crate) fn emit(g: &Graph, k: Kernel<'_, '_>) -> costate_codegen::Result<TokenStream> {
    // The emission rewrites once, shared by both variants.
    let all: Vec<Expr<'_>> = k
        .outputs
        .iter()
        .flat_map(|o| o.1.entries().iter().copied())
        .collect();
    let formed = g.emission_form(&all)?;
    let mut at = 0;
    let mut outputs = Vec::with_capacity(k.outputs.len());
    for (name, out) in &k.outputs {
        let n = out.entries().len();
        outputs.push((*name, out.with(&formed[at..at + n])?));
        at += n;
    }
    let libm = quote!(__costate::libm);
    let builder = |name: &Ident, fused: bool| {
        let mut b = FunctionBuilder::new(g, &name.to_string())
            .nalgebra(quote!(__costate::nalgebra))
            .optimise(false)
            .fused_multiply_add(fused);
        if !cfg!(feature = "std") {
            b = b.libm(libm.clone());
        }
        for &(name, symbols, vector) in &k.inputs {
            b = if vector {
                b.input_svector(name, symbols)
            } else {
                b.input(name, symbols)
            };
        }
        for (name, out) in &outputs {
            b = match out {
                Out::Array(v) => b.output_vector(name, v),
                Out::Vector(v) => b.output_svector(name, v),
                Out::Matrix(m) => b.output_smatrix(name, m),
                Out::Symmetric(s) => b.output_symmetric_smatrix(name, s),
            };
        }
        b
    };
    let (plain_name, fused_name) = (
        format_ident!("{}_plain", k.name),
        format_ident!("{}_fused", k.name),
    );
    let plain = builder(&plain_name, false).emit()?;
    // A body split into `#[inline(never)]` parts would run its multiply-adds as library calls
    // when dispatched (the parts compiled for the baseline), and two variants would double the
    // compile time of the largest kernels: those keep one variant per build, chosen by the
    // target's features, as the runtime's choice for a target with FMA would be.
    let split = plain.parts > 0;
    let fma = quote!(any(target_arch = "aarch64", target_feature = "fma"));
    let fused = builder(&fused_name, true)
        .attribute(if split {
            quote!(#[cfg(#fma)])
        } else {
            quote!(#[inline(always)])
        })
        .emit()?;
    let ops = plain.ops;
    let (doc, plain_doc, fused_doc) = (
        format!(
            "{}: {ops}; runs `{fused_name}` or `{plain_name}` (`costate::model::kernels` says which).",
            k.doc
        ),
        format!("{} (plain, as the engine's interpreter): {ops}.", k.doc),
        format!("{} (fused multiply-adds): {}.", k.doc, fused.ops),
    );
    let (p, f) = (&plain.tokens, &fused.tokens);
    let (chooser, p) = if split {
        let wrapper = wrapper(&k.name, p, |args| {
            quote! {
                #[cfg(#fma)]
                #fused_name(#(#args),*);
                #[cfg(not(#fma))]
                #plain_name(#(#args),*);
            }
        });
        (wrapper, quote!(#[cfg(not(#fma))] #p))
    } else {
        let wrapper = wrapper(&k.name, p, |args| {
            quote!(__costate::__kernel_variant!(#fused_name(#(#args),*), #plain_name(#(#args),*)))
        });
        (wrapper, p.clone())
    };
    let count = ops_item(&k.name, ops);
    Ok(quote! {
        #[doc = #doc] #chooser
        #[doc = #fused_doc] #f
        #[doc = #plain_doc] #p
        #count
    })
}

/// `{NAME}_OPS`, the operation count of the kernel `name`.
fn ops_item(name: &str, ops: costate_codegen::OpCount) -> TokenStream {
    let count = ops_const(name);
    let total = proc_macro2::Literal::usize_unsuffixed(ops.total());
    let count_doc = format!("Operations per call of [`{name}`].");
    quote! {
        #[doc = #count_doc]
        pub const #count: usize = #total;
    }
}

/// `{name}` with the plain variant's signature (`plain`, its tokens), whose body `body` makes
/// of its arguments.
fn wrapper(
    name: &str,
    plain: &TokenStream,
    body: impl Fn(&[&Ident]) -> TokenStream,
) -> TokenStream {
    // Only the signature is wanted: the body (the last token, a brace group of up to
    // thousands of statements) is left out of the parse. The emitter's output always parses;
    // were it not to, the user gets this message as a compile error rather than a proc-macro
    // panic.
    let mut head: Vec<TokenTree> = plain.clone().into_iter().collect();
    head.pop();
    head.push(TokenTree::Group(Group::new(
        Delimiter::Brace,
        TokenStream::new(),
    )));
    let item: ItemFn = match syn::parse2(head.into_iter().collect()) {
        Ok(item) => item,
        Err(e) => {
            let message = format!("costate: the emitted kernel {name} does not parse ({e})");
            return quote!(::core::compile_error!(#message););
        }
    };
    let mut sig = item.sig;
    sig.ident = format_ident!("{name}");
    let args: Vec<&Ident> = sig
        .inputs
        .iter()
        .filter_map(|a| match a {
            FnArg::Typed(t) => match &*t.pat {
                Pat::Ident(p) => Some(&p.ident),
                _ => None,
            },
            FnArg::Receiver(_) => None,
        })
        .collect();
    let body = body(&args);
    quote! {
        #[inline]
        pub #sig {
            #body
        }
    }
}

/// `step` -> `STEP_OPS`.
pub(crate) fn ops_const(kernel: &str) -> Ident {
    format_ident!("{}_OPS", kernel.to_uppercase())
}
