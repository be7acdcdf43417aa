//! The run-time choice of instruction set: pulp's tokens (the dispatch faer uses), so that one
//! build of the crate for baseline x86-64 runs its hot loops with the CPU's vectors. Used by
//! the DDP solver (the whole solve, and the backward kernel's tiles) and by the dense
//! Lyapunov / Riccati passes.

/// Which instruction set runs, detected once (for a solve, a backward pass, a norm) rather
/// than at every use: the feature checks behind a pulp token are one atomic load each,
/// nineteen for AVX-512.
#[derive(Clone, Copy)]
pub enum Isa {
    /// AVX-512 (pulp's `V4`).
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    Avx512(pulp::x86::V4),
    /// AVX2 + FMA (pulp's `V3`).
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    Avx2(pulp::x86::V3),
    /// The target's baseline, plain loops.
    Baseline,
}

impl Isa {
    /// The widest build the CPU runs.
    pub fn detect() -> Self {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            if let Some(simd) = pulp::x86::V4::try_new() {
                return Isa::Avx512(simd);
            }
            if let Some(simd) = pulp::x86::V3::try_new() {
                return Isa::Avx2(simd);
            }
        }
        Isa::Baseline
    }

    /// `f()` compiled for this instruction set: `f` and what it inlines (the sweeps' small
    /// fixed-size products, the models' steps, the norms' loops) are vectorised for it, with
    /// the same numbers as the baseline build (no contraction into fused multiply-adds is
    /// allowed, and the order of every sum is kept). A body left out of line is compiled for
    /// the baseline: pass a type whose `call` is `#[inline(always)]` (as the solve does) or,
    /// for a short loop, an `#[inline(always)]` closure (as the dense passes do), and check
    /// the profile.
    #[inline(always)]
    pub fn vectorize<F: pulp::NullaryFnOnce>(self, f: F) -> F::Output {
        match self {
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Isa::Avx512(simd) => simd.vectorize(f),
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Isa::Avx2(simd) => simd.vectorize(f),
            Isa::Baseline => f.call(),
        }
    }
}
