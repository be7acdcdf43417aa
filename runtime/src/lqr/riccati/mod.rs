//! Infinite-horizon LQR: the discrete (DARE) and continuous (CARE) algebraic Riccati equations
//! and their gains, on faer.
//!
//! ```text
//! DARE:  P = A'PA - A'PB (R + B'PB)^{-1} B'PA + Q,     K = -(R + B'PB)^{-1} B'PA   (u = K x)
//! CARE:  0 = A'P + PA - P B R^{-1} B' P + Q,           K = -R^{-1} B'P             (u = K x)
//! ```
//!
//! ```
//! use costate::lqr::{ToNalgebra, riccati::care};
//! use nalgebra::{DMatrix, dmatrix};
//! // the double integrator x'' = u with Q = I, R = 1: P = [sqrt 3, 1; 1, sqrt 3] exactly
//! let a = dmatrix![0.0, 1.0; 0.0, 0.0];
//! let b = dmatrix![0.0; 1.0];
//! let s = care(&a, &b, DMatrix::<f64>::identity(2, 2), dmatrix![1.0])?;
//! let p = s.p.to_nalgebra();
//! let exact = dmatrix![3f64.sqrt(), 1.0; 1.0, 3f64.sqrt()];
//! assert!((p - exact).amax() < 1e-10);
//! # Ok::<(), costate::lqr::LqrError>(())
//! ```
//!
//! Both return the stabilizing solution `P` (the closed loop `A + BK` has all eigenvalues inside
//! the unit circle / in the open left half plane), the gain, the number of iterations and the
//! **relative residual**, defined as SciPy's peer script does it:
//! `|A'PA - P - A'PB(R+B'PB)^{-1}B'PA + Q|_F / (|A'PA|_F + |P|_F + |A'PB(R+B'PB)^{-1}B'PA|_F + |Q|_F)`
//! for the DARE and `|A'P + PA - PBR^{-1}B'P + Q|_F / (2|A'P|_F + |PBR^{-1}B'P|_F + |Q|_F)` for
//! the CARE.
//!
//! # Method, and why
//!
//! SciPy and SLICOT solve these equations by an ordered (generalised) real Schur decomposition
//! of the Hamiltonian / symplectic pencil. faer has no real Schur form and no eigenvalue
//! reordering, and a hand-written ordered QZ would be a large, delicate piece of code. Instead:
//!
//! 1. **Structure-preserving doubling (SDA)** (Chu, Fan, Lin & Wang 2004 for the DARE; Chu, Fan &
//!    Lin 2005 for the CARE). With `G = B R^{-1} B'`, start from `E_0 = A, G_0 = G, H_0 = Q` for
//!    the DARE, and iterate
//!
//!    ```text
//!    W_k     = I + G_k H_k
//!    E_{k+1} = E_k W_k^{-1} E_k
//!    G_{k+1} = G_k + E_k W_k^{-1} G_k E_k'
//!    H_{k+1} = H_k + E_k' H_k W_k^{-1} E_k
//!    ```
//!
//!    `H_k` converges **quadratically** to the stabilizing `P` (the error is `O(ρ^{2^k})` with
//!    `ρ` the spectral radius of the optimal closed loop), `E_k -> 0` certifies that the limit is
//!    stabilizing, and every step is one LU factorisation and a few GEMMs — exactly what faer is
//!    fast at. It needs no initial stabilizing gain (unlike Newton/Kleinman) and preserves the
//!    symplectic structure, so it does not drift off the solution manifold as the matrix sign
//!    function can. For the CARE, the Hamiltonian is first mapped by the Cayley transform
//!    `(H + γI)(H - γI)^{-1}` (γ > 0), which maps the open left half plane into the unit disc:
//!    with `A_γ = A - γI` and `W_γ = A_γ' + Q A_γ^{-1} G`,
//!    `E_0 = I + 2γ W_γ^{-T}`, `G_0 = 2γ A_γ^{-1} G W_γ^{-1}`, `H_0 = 2γ W_γ^{-1} Q A_γ^{-1}`,
//!    then the same iteration. The Cayley transform maps an eigenvalue λ of the optimal closed
//!    loop to `(λ - γ)/(λ + γ)`, so γ should balance the fastest and the slowest pole: it is
//!    the geometric mean of the moduli of the Hamiltonian's eigenvalues (±λ),
//!    `γ = |det Ham|^{1/(2n)}` with `det Ham = (-1)^n det A det(A' + Q A^{-1} G)
//!    = (-1)^n (det A)² det(I_m + Z'QZ)`, `Z = A^{-1} B L_R^{-T}` (one LU and an m x m
//!    Cholesky), or, when `A` is singular, the RMS scale `|Ham|_F / sqrt(2n)` (an upper
//!    bound of the geometric mean, and the previous choice: it takes more doubling steps,
//!    `docs/lqr.md`). γ is moved if `A_γ` or `W_γ` is ill-conditioned.
//!
//!    **Stopping.** `G_k` and `H_k` stay symmetric positive semidefinite, so
//!    `H_k W_k^{-1} = H_k (I + G_k H_k)^{-1} <= H_k` and the next increment
//!    `E_k' H_k W_k^{-1} E_k` of `H` is at most `|E_k|_F² |H_k|_F` in norm: the iteration
//!    stops as soon as `|E_k|_F² <=` [`RiccatiOptions::tolerance`] (or the change of `H` is
//!    below it, or stalls at the rounding floor), without a confirming step. `E_k -> 0`
//!    certifies the limit as stabilizing in exact arithmetic; in floating point a weakly
//!    controlled unstable mode can be left outside (`B R^{-1} B'` of 2e-11 left one at radius
//!    1.00022), so the refined answer's closed loop is checked by the repeated squaring
//!    below too, and one with a mode outside is refused as
//!    [`LqrError::NotStabilizable`]; when `H_k` has settled and `E_k` has not vanished
//!    (a closed-loop mode at distance 1e-8 from the stability boundary makes `E_k` decay like
//!    `(1 - 1e-8)^{2^k}`, while `H_k` is accurate after the usual few steps), the solver stops
//!    on the solution instead: it refines `P`, and accepts it when its relative residual is at
//!    most 1e-10 and the closed loop is proved stable by repeated squaring (of `A + BK`, resp.
//!    of its Cayley transform) until the norm drops below 1/2 (at most 64 GEMMs).
//! 2. **One Newton step** (Hewer 1971 for the DARE, Kleinman 1968 for the CARE) when the
//!    residual after doubling is above [`RiccatiOptions::refine_above`]: with `K` the gain of
//!    the current `P` and `A_c = A + BK`, solve the Stein equation `Δ - A_c'ΔA_c = Res(P)`
//!    (resp. the Lyapunov equation `A_c'Δ + ΔA_c = -Res(P)`) and take `P + Δ` if it lowers the
//!    residual. The Stein / Lyapunov equation is solved by Smith's doubling
//!    (`X += M'XM, M = M²`), after a Cayley transform in the continuous case (with the shift
//!    `|det A_c|^{1/n}`, the same geometric mean, so the CARE reuses its own shift). Smith
//!    stops when the bound `|M|_F² |X|_F` of the next increment is below `1e-17 |P|_F`: `Δ` is
//!    a correction, it needs only that absolute accuracy. Newton's method is self-correcting,
//!    so this removes the rounding error that doubling accumulates.
//!
//! 3. **Laub's Schur method, near the imaginary axis** (CARE, `n <= 64`). When `H_k` settles
//!    while `E_k` has not vanished, a closed-loop mode is near the stability boundary, and
//!    there the residual stops measuring the error: the closed loop's Lyapunov operator has an
//!    eigenvalue `λ + λ̄ ≈ -2δ`, so an error of size `ε / δ` along the slow mode is invisible
//!    in the residual, and a Newton step that lowers the residual can raise the error (CAREX 14,
//!    poles at -5e-13 ± 1i: `|Δ| = 1.3e3`; the near-marginal member n = 4, δ = 1e-6: the error
//!    of the Schur solution goes from 6.9e-12 to 2.9e-7 under a Newton step that lowers the
//!    residual from 7e-13 to 1e-14). The solver then computes the stable invariant subspace
//!    of the Hamiltonian `[A, -G; -Q, -A']` by a real Schur form (nalgebra's Francis QR)
//!    reordered by Bai & Demmel's direct swap of 1x1 / 2x2 blocks (`lqr::schur`, as LAPACK's
//!    `trexc` / `laexc`), `P = U21 U11^{-1}` (symmetrised), whose accuracy is the subspace's
//!    conditioning `ε / sep` and needs no residual to certify it, and keeps it without a
//!    Newton step when its relative residual is at most 1e-10 (else the doubling candidate is
//!    refined and accepted as before). Its accuracy is bounded by nalgebra's Schur form, which
//!    is not backward stable to rounding (on the double integrator's 4x4 Hamiltonian
//!    `|H - UTU'|_max = 7.9e-14`, `|U'U - I|_max = 4.6e-14`, `P` at 3.8e-14 of the closed
//!    form, where doubling + Newton is at 1e-16): one more reason it is the fallback and not
//!    the default. No balancing: on SciPy's suite and the near-marginal
//!    family it was not needed. The common path (`E_k` vanished) never computes a Schur form.
//!    It is kept up to n = 64 for its accuracy (`ε / sep` without a residual to trust) at under
//!    3x the cost (`docs/lqr.md`), and not beyond, where nalgebra's O(n³) Schur form grows to
//!    seconds.
//!    The DARE has no case that needs the same route (every DARE of SciPy's suite and of the
//!    near-marginal family passes with doubling), so it has none.
//!
//! When doubling fails (no convergence, overflow, `E_k` not going to zero) the solver finds out
//! why: an indefinite `Q` is reported as [`LqrError::NotPositiveSemidefinite`] naming `Q`;
//! otherwise nalgebra's Schur decomposition of `A` and PBH rank tests give
//! [`LqrError::NotStabilizable`] (an eigenvalue outside the stability region that `B` cannot
//! move) or [`LqrError::NotDetectable`] (an eigenvalue in the closed unstable region that `Q`
//! does not see). `Q` must be positive semidefinite for the theory (SDA's convergence and the
//! uniqueness of the stabilizing solution); an indefinite `Q` is not refused up front, as
//! SciPy's benchmark suite has indefinite ones with a stabilizing solution (CAREX 3, 4, 11,
//! DAREX 8), which are solved. The solvers require what SDA's convergence theory requires:
//! `(A, B)` stabilizable and `(A, Q)` detectable. With an unobservable mode strictly
//! *outside* the stability region (e.g. `x+ = 2x + u`, `Q = 0`) a positive *semi*definite
//! stabilizing solution still exists, which SciPy's Schur method returns (P = 3 there);
//! doubling started at `H_0 = Q` stays at the non-stabilizing `P = 0`, so after the diagnosis
//! finds such a mode the solver starts from the solution for `Q + cI` (stabilizing) and runs
//! Newton's iteration on the original problem, which decreases monotonically to the
//! stabilizing solution, and returns it (accepted as a settled iterate is). On the stability
//! boundary no stabilizing solution exists at all, and [`LqrError::NotDetectable`] stays.
//!
//! The generalized equations (cross weight `S`, descriptor `E`) and the DARE with a singular
//! `R` are reduced exactly to the standard form ([`dare_generalized`], [`care_generalized`];
//! [`dare`] takes the singular-`R` route itself when `R` is semidefinite and singular).
//!
//! # SciPy's test suite
//!
//! `runtime/tests/riccati_scipy.rs` runs every case of SciPy's own ARE tests (the CAREX / DAREX
//! collections and the generalized cases) with SciPy's residual formula and bar: every real
//! case SciPy passes passes here; the three DARE cases with complex data are not supported
//! (the solvers are real). The cases, SciPy's known failures against ours, and the cost at
//! small n: `docs/lqr.md`.
//!
//! # Conditioning: how good an answer can be
//!
//! Near the stability boundary the problem itself is ill-conditioned: a closed-loop mode at
//! distance `δ` from the imaginary axis (the unit circle) that `Q` does not weight makes the
//! closed loop's Lyapunov (Stein) operator `Ω` nearly singular, `|Ω^{-1}| ~ 1 / (2δ)`, and an
//! error of `ε / δ` in `P` is what rounding of the data alone causes. With
//! [`RiccatiOptions::condition`] the solution carries a [`RiccatiCondition`]: the relative
//! condition number estimated as SLICOT's SB02QD (CARE) / SB02SD (DARE) estimate it, from
//! `Ω(Z) = A_c'Z + Z A_c` (resp. `A_c'Z A_c - Z`), `A_c = A + BK`, and the perturbation
//! operators in `A` and `G = B R^{-1} B'`,
//! `condition = (|Θ| |A| + |Ω^{-1}| |Q| + |Π| |G|) / |X|` in the 1-norm (the operators in
//! [`RiccatiCondition`]), each operator norm by Higham's 1-norm estimator (LAPACK `dlacn2`:
//! at most five steps and the alternating vector, each step a solve with the operator and
//! one with its transpose), 15-20 solves per estimate. They share one Smith iteration: the
//! closed loop's Cayley factor and squares `M^{2^k}` are computed once
//! (`lqr::lyapunov::SmithPowers`), so a solve, or a solve of the transposed equation, is two
//! GEMMs a step; when Smith does not converge (a computed mode on the wrong side of the
//! boundary) every solve takes the general solvers (`lqr::lyapunov`, Bartels–Stewart among
//! their routes). `Ω` singular to working
//! precision gives an infinite condition number, not an error: the solution stays usable.
//! The forward error bound [`RiccatiCondition::forward_error`] is
//! [`FORWARD_ERROR_FACTOR`]` · condition · u` (`u = 2^-53`).
//!
//! Checked (`runtime/tests/riccati_condition.rs`) on a near-marginal family whose exact
//! solution is known by construction: the measured relative error stays within
//! `0.75 condition u`, so the bound's factor 16 leaves a margin (the table: `docs/lqr.md`).
//!
//! **Cost, and why it is on request.** The estimate costs 2.5-5.2 times the solve (15-20
//! Lyapunov / Stein solves against the solve's doubling steps and one Newton step; the
//! timings: `docs/lqr.md`), so it is not computed by default: a caller who needs to tell a
//! loose answer from a bad solver sets [`RiccatiOptions::condition`]. The generalized solvers
//! ([`dare_generalized`], [`care_generalized`]) report none: their reduced standard problem's
//! estimate would describe `X`, not `P = E^{-T} X E^{-1}`.

//! # Layout
//!
//! | file | concept |
//! |---|---|
//! | `options.rs` | [`RiccatiOptions`], [`RiccatiSolution`] |
//! | `solver.rs` | [`RiccatiSolver`]: workspace, argument checks, the DARE and CARE starts |
//! | `doubling.rs` | the CARE's Cayley start and shift, the doubling iteration |
//! | `newton.rs` | the Newton refinement (Smith's doubling) and the returned solution |
//! | `residual.rs` | gains and relative residuals ([`dare_residual`], [`care_residual`]) |
//! | `general.rs` | cross weights `S`, descriptor `E`, singular `R`: reduced to the standard form |
//! | `hamiltonian.rs` | the CARE by the ordered Schur form of the Hamiltonian (near the axis) |
//! | `diagnose.rs` | why a solve failed (PBH tests) |
//! | `condition.rs` | the condition estimate and forward error bound ([`RiccatiCondition`]) |
//!
//! The LU (`lqr::lu`), norms and one-line GEMMs (`lqr::dense`) are shared with `lyapunov`.

mod condition;
mod diagnose;
mod doubling;
mod general;
mod hamiltonian;
mod newton;
mod options;
mod residual;
mod solver;

use crate::lqr::matrix::MatrixInput;
use core::ops::Neg;
use faer::{Col, ColRef, Mat};
use nalgebra::{SMatrix, SVector};
use options::feedback;

use super::LqrError;
pub use condition::{FORWARD_ERROR_FACTOR, RiccatiCondition};
pub use general::{care_generalized, dare_generalized};
pub use options::{RiccatiOptions, RiccatiSolution};
pub use residual::{care_residual, dare_residual};
pub use solver::RiccatiSolver;

/// Solves the DARE `P = A'PA - A'PB(R + B'PB)^{-1}B'PA + Q` with default options.
///
/// ```
/// use costate::lqr::riccati::dare;
/// use faer::mat;
/// // x+ = x + u, Q = R = 1: P is the golden ratio, K = -P / (1 + P).
/// let s = dare(mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref())?;
/// let phi = (1.0 + 5f64.sqrt()) / 2.0;
/// assert!((s.p[(0, 0)] - phi).abs() < 1e-14);
/// assert!((s.k[(0, 0)] + phi / (1.0 + phi)).abs() < 1e-14);
/// assert!(s.residual < 1e-15);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn dare(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
) -> Result<RiccatiSolution, LqrError> {
    let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
    RiccatiSolver::new(a.nrows(), b.ncols()).dare(a, b, q, r, &RiccatiOptions::default())
}

/// The discrete LQR design in the field's convention (MATLAB's, python-control's and Drake's
/// `dlqr`): the law is **`u = -K x`** with `K = (R + B'PB)^{-1}B'PA`, the negative of
/// [`dare`]'s `solution.k` (costate's gains mean `u = K x`, seed 001's form; these two
/// functions exist for code ported from those tools, and the field is named
/// [`LqrGain::k_matlab`] for it). [`LqrGain::control`] applies the law with its sign.
///
/// ```
/// use costate::lqr::riccati::dlqr;
/// use faer::mat;
/// let s = dlqr(mat![[1.0, 1.0], [0.0, 1.0]].as_ref(), mat![[0.5], [1.0]].as_ref(),
///              mat![[1.0, 0.0], [0.0, 0.0]].as_ref(), mat![[1.0]].as_ref())?;
/// // closed loop A - BK is stable (Jury: |det| < 1, |trace| < 1 + det)
/// let (k0, k1) = (s.k_matlab[(0, 0)], s.k_matlab[(0, 1)]);
/// let (tr, det) = (2.0 - 0.5 * k0 - k1, 1.0 - k1 + 0.5 * k0);
/// assert!(det.abs() < 1.0 && tr.abs() < 1.0 + det);
/// assert!(s.residual < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn dlqr(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
) -> Result<LqrGain, LqrError> {
    let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
    dare(a, b, q, r).map(LqrGain::from)
}

/// Solves the CARE `0 = A'P + PA - PBR^{-1}B'P + Q` with default options.
///
/// ```
/// use costate::lqr::riccati::care;
/// use faer::mat;
/// // xdot = u, Q = R = 1: P = 1, K = -1.
/// let s = care(mat![[0.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref())?;
/// assert!((s.p[(0, 0)] - 1.0).abs() < 1e-14 && (s.k[(0, 0)] + 1.0).abs() < 1e-14);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn care(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
) -> Result<RiccatiSolution, LqrError> {
    let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
    RiccatiSolver::new(a.nrows(), b.ncols()).care(a, b, q, r, &RiccatiOptions::default())
}

/// The continuous LQR design in the field's convention (MATLAB's, python-control's and
/// Drake's `lqr`): the law is **`u = -K x`** with `K = R^{-1}B'P`, the negative of [`care`]'s
/// `solution.k`, in [`LqrGain::k_matlab`].
///
/// ```
/// use costate::lqr::riccati::lqr;
/// use faer::mat;
/// // double integrator, Q = I, R = 1: K = [1, sqrt(3)], as MATLAB's lqr gives.
/// let s = lqr(mat![[0.0, 1.0], [0.0, 0.0]].as_ref(), mat![[0.0], [1.0]].as_ref(),
///             mat![[1.0, 0.0], [0.0, 1.0]].as_ref(), mat![[1.0]].as_ref())?;
/// assert!((s.k_matlab[(0, 0)] - 1.0).abs() < 1e-13);
/// assert!((s.k_matlab[(0, 1)] - 3f64.sqrt()).abs() < 1e-13);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn lqr(
    a: impl MatrixInput,
    b: impl MatrixInput,
    q: impl MatrixInput,
    r: impl MatrixInput,
) -> Result<LqrGain, LqrError> {
    let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
    care(a, b, q, r).map(LqrGain::from)
}

/// An LQR design as [`lqr`] and [`dlqr`] return it (faer), or
/// [`fixed::lqr`](crate::lqr::fixed::lqr) and [`fixed::dlqr`](crate::lqr::fixed::dlqr)
/// (fixed-size nalgebra, [`FixedLqrGain`](crate::lqr::fixed::FixedLqrGain)).
///
/// Its matrix is the `K` of MATLAB, python-control and Drake, whose law is **`u = -K x`**; the
/// field's name says so, since every other gain in costate (`RiccatiSolution::k`,
/// `lqr::finite`, `ddp`, `mpc`) means `u = K x`. [`control`](Self::control) applies the law,
/// so a caller who only needs `u` never handles the sign.
///
/// `#[non_exhaustive]`, as [`RiccatiSolution`] is.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct LqrGain<P = Mat<f64>, K = Mat<f64>> {
    /// MATLAB's `K` (m x n): the law is `u = -k_matlab x`, and costate's `K` is `-k_matlab`.
    pub k_matlab: K,
    /// The stabilizing Riccati solution `P` (n x n, symmetric).
    pub p: P,
    /// The relative residual of `P`.
    pub residual: f64,
}

impl<P, K: Neg<Output = K>> From<RiccatiSolution<P, K>> for LqrGain<P, K> {
    fn from(s: RiccatiSolution<P, K>) -> Self {
        Self {
            k_matlab: -s.k,
            p: s.p,
            residual: s.residual,
        }
    }
}

impl LqrGain {
    /// The control `u = -K x` at the state `x` (n entries), or
    /// [`LqrError::DimensionMismatch`] naming `x` if it has not `n` rows.
    ///
    /// ```
    /// use costate::lqr::lqr;
    /// use faer::{col, mat};
    /// // xdot = u, Q = R = 1: K = 1, u = -x
    /// let g = lqr(mat![[0.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref())?;
    /// assert!((g.control(col![3.0].as_ref())?[0] + 3.0).abs() < 1e-13);
    /// # Ok::<(), costate::lqr::LqrError>(())
    /// ```
    pub fn control(&self, x: ColRef<'_, f64>) -> Result<Col<f64>, LqrError> {
        feedback(&self.k_matlab, x).map(|u| -u)
    }
}

impl<const N: usize, const M: usize> LqrGain<SMatrix<f64, N, N>, SMatrix<f64, M, N>> {
    /// The control `u = -K x` at the state `x`.
    pub fn control(&self, x: &SVector<f64, N>) -> SVector<f64, M> {
        -(self.k_matlab * x)
    }
}
