//! Which variant of the `#[costate::model]` kernels runs. The macro emits every kernel twice
//! from the same optimised expressions: `{name}_plain`, bit for bit what the engine's
//! interpreter computes, and `{name}_fused`, single-use products feeding a sum fused into
//! multiply-adds (one rounding each, so within rounding of the plain one). A proc macro
//! cannot see the target's features, so the choice is made here, where the emitted `{name}`
//! calls [`crate::__kernel_variant!`]:
//!
//! - built for a target with hardware FMA (aarch64, or x86-64 with `-C target-cpu=haswell`
//!   or later): the fused variant, inlined;
//! - built for baseline x86-64 with `std` (a default `cargo build`), on a CPU with AVX2 and
//!   FMA: the fused variant compiled for that instruction set (pulp's `V3` token) and chosen
//!   once per process, at the cost of one atomic load per call;
//! - otherwise, or with the environment variable `COSTATE_PLAIN_KERNELS=1` set when the
//!   first kernel runs: the plain variant.

/// How the emitted kernels run on this machine; read by the code the macro writes.
#[doc(hidden)]
#[derive(Clone, Copy)]
pub enum KernelVariant {
    /// The fused variant, compiled in for the target's own FMA.
    Native,
    /// The fused variant, compiled for AVX2 + FMA and run through pulp's token.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    Dispatched(Fma),
    /// The plain variant.
    Plain,
}

/// pulp's AVX2 + FMA token: proof that the CPU runs it.
#[doc(hidden)]
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[derive(Clone, Copy)]
pub struct Fma(pulp::x86::V3);

#[cfg(all(feature = "std", target_arch = "x86_64"))]
impl Fma {
    /// `f()` compiled for AVX2 + FMA, where `f` is an `#[inline(always)]` closure around an
    /// `#[inline(always)]` fused kernel, so that its `mul_add`s are single instructions.
    #[inline(always)]
    pub fn run<R>(self, f: impl FnOnce() -> R) -> R {
        self.0.vectorize(f)
    }
}

/// The variant the emitted kernels run, decided on the first call.
#[doc(hidden)]
#[inline]
pub fn kernel_variant() -> KernelVariant {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        static VARIANT: std::sync::OnceLock<KernelVariant> = std::sync::OnceLock::new();
        *VARIANT.get_or_init(|| {
            if std::env::var_os("COSTATE_PLAIN_KERNELS").is_some_and(|v| v != "0") {
                KernelVariant::Plain
            } else if cfg!(target_feature = "fma") {
                KernelVariant::Native
            } else {
                pulp::x86::V3::try_new().map_or(KernelVariant::Plain, |v3| {
                    KernelVariant::Dispatched(Fma(v3))
                })
            }
        })
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    {
        if cfg!(any(target_arch = "aarch64", target_feature = "fma")) {
            KernelVariant::Native
        } else {
            KernelVariant::Plain
        }
    }
}

/// Whether the `#[costate::model]` kernels run their fused (multiply-add) variant in this
/// process: within rounding of the engine's interpreter, where the plain variant is bit for
/// bit. See the [module](self) for which one a build gets.
pub fn fused_kernels() -> bool {
    !matches!(kernel_variant(), KernelVariant::Plain)
}
