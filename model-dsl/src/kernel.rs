//! One kernel of the expansion: a straight-line function writing the nalgebra matrices the
//! model traits hand in, emitted twice from the same optimised expressions, because a proc
//! macro cannot see the target's features but its output can:
//!
//! - `#[cfg(any(target_arch = "aarch64", target_feature = "fma"))]`: every single-use product
//!   feeding a sum fused into a multiply-add (`f64::mul_add`, one instruction there), math
//!   through `f64`'s methods (the platform's libm; LLVM turns the sine and cosine of one
//!   argument into one `sincos` call), within rounding of the plain variant. Without the
//!   runtime's `std` feature, multiply-adds and math go through `::costate::libm` instead:
//!   that crate's `fma` (0.2.16) dispatches through a function pointer on x86-64, an
//!   out-of-line call per multiply-add, which made the fused variant of the cart-pole twice as
//!   slow as the plain one where `std` gives the hardware instruction inline.
//! - its negation: plain, bit for bit what the engine's interpreter computes on the same
//!   expressions (`f64` methods), or, with the runtime's `std` feature off (this crate's
//!   `std`), libm calls for `no_std` targets.

use costate_codegen::{Expr, ExprMatrix, FunctionBuilder, Graph, SymmetricMatrix};
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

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

/// A kernel to emit: its name, what its doc says it computes, inputs (`true`: an
/// `&SVector`, `false`: an `&[f64; n]`) and outputs, in parameter order.
pub(crate) struct Kernel<'a, 'g> {
    pub(crate) name: String,
    pub(crate) doc: String,
    pub(crate) inputs: Vec<(&'static str, &'a [Expr<'g>], bool)>,
    pub(crate) outputs: Vec<(&'static str, Out<'g>)>,
}

/// The cfg under which the fused variant is compiled: targets with hardware FMA (baseline on
/// aarch64, the `fma` feature on x86-64 with `-C target-cpu=haswell` or later).
fn fma_cfg() -> TokenStream {
    quote!(any(target_arch = "aarch64", target_feature = "fma"))
}

/// The two variants of `k` and a const `{NAME}_OPS` with its operation count (the same for
/// both: a fused multiply-add counts as its multiplication and addition).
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
    let libm = quote!(::costate::libm);
    let builder = |fused: bool| {
        let mut b = FunctionBuilder::new(g, &k.name)
            .nalgebra(quote!(::costate::nalgebra))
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
    let fma = fma_cfg();
    let plain = builder(false).attribute(quote!(#[cfg(not(#fma))]));
    let plain = plain.emit()?;
    let fused = builder(true).attribute(quote!(#[cfg(#fma)])).emit()?;
    let ops = plain.ops;
    let (plain_doc, fused_doc) = (
        format!("{}: {ops}.", k.doc),
        format!("{} (fused multiply-adds): {}.", k.doc, fused.ops),
    );
    let (p, f) = (&plain.tokens, &fused.tokens);
    let count = ops_const(&k.name);
    let total = proc_macro2::Literal::usize_unsuffixed(ops.total());
    let count_doc = format!("Operations per call of [`{}`].", k.name);
    Ok(quote! {
        #[doc = #fused_doc] #f
        #[doc = #plain_doc] #p
        #[doc = #count_doc]
        pub const #count: usize = #total;
    })
}

/// `step` -> `STEP_OPS`.
pub(crate) fn ops_const(kernel: &str) -> Ident {
    format_ident!("{}_OPS", kernel.to_uppercase())
}
