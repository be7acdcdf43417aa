//! The solver object: its workspace, the argument checks, and the two entry points that set up
//! the doubling start of the DARE and of the CARE.

use crate::lqr::matrix::MatrixInput;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::linalg::lu::partial_pivoting as plu;
use faer::linalg::triangular_solve;
use faer::{Accum, Mat, MatRef};

use super::diagnose::diagnose;
use super::newton::Stability;
use super::options::{RiccatiOptions, RiccatiSolution};
use crate::check::{SYMMETRY_TOL, check_finite, check_shape, check_symmetric, symmetrize};
use crate::lqr::LqrError;
use crate::lqr::Operand;
use crate::lqr::dense::{PAR, cholesky, fro, fro2, mul, shift_diag};
use crate::lqr::lu::Lu;

/// The largest relative residual at which a settled doubling iterate whose `E_k` has not
/// vanished is accepted (with a closed loop proved stable); SciPy's own test bars for the
/// benchmark cases range from 1e-14 to 1e-6 in absolute terms.
pub(super) const SETTLED_RESIDUAL: f64 = 1e-10;

/// The largest relative residual at which a converged doubling answer (its `E_k` vanished)
/// is returned, after the refinement: the loosest of SciPy's bars for its benchmark cases.
pub(super) const CONVERGED_RESIDUAL: f64 = 1e-6;

/// The largest `n` at which a CARE whose doubling leaves a mode near the imaginary axis takes
/// the Schur route: nalgebra's unblocked Francis QR on the 2n x 2n Hamiltonian is O(n³) with
/// a large constant (the route costs 1.0x / 2.5x / 2.9x the doubling path's refinement and
/// checks at n = 4 / 16 / 64, criterion `care_near_marginal`; see the module docs), and no
/// larger case of SciPy's suite or the near-marginal family needs it.
pub(super) const SCHUR_MAX_N: usize = 64;

/// Whether the symmetric `m` is positive semidefinite to rounding: the Cholesky factorisation
/// of `M + 1e-12 |M|_F I` (in `scratch`) succeeds, so an eigenvalue below `-1e-12 |M|_F`, far
/// outside rounding, fails it.
fn psd(m: MatRef<'_, f64>, scratch: &mut Mat<f64>, mem: &mut MemBuffer) -> bool {
    let tau = (1e-12 * fro(m)).max(f64::MIN_POSITIVE.sqrt());
    scratch.copy_from(m);
    shift_diag(scratch.as_mut(), tau);
    let stack = MemStack::new(mem);
    cholesky(scratch.as_mut(), stack)
}

/// The options of a settled iterate whose `E_k` has not vanished: always refine (its relative
/// residual understates its error when the closed loop is barely stable).
fn settled_opts(opts: &RiccatiOptions) -> RiccatiOptions {
    RiccatiOptions {
        refine_above: 0.0,
        ..*opts
    }
}

/// Whether the eigenvalue `re + im i` lies outside the stability region of `p` by more than
/// rounding can move it: a modulus above 1 + 1e-6, resp. a real part above 1e-6 |A|_F (a mode
/// within 1e-8 of the boundary computes within 1e-9 of it, see [`RiccatiSolver::run`]).
fn outside(p: &Problem<'_>, re: f64, im: f64) -> bool {
    match p.kind {
        Kind::Discrete => re.hypot(im) > 1.0 + 1e-6,
        Kind::Continuous => re > 1e-6 * fro(p.a).max(1.0),
    }
}

/// What [`RiccatiSolver::closed_loop_verdict`] found.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Verdict {
    /// Spectral radius below 1 (resp. the open left half plane), proved.
    Stable,
    /// A mode outside the stability region, the worst one.
    Outside { re: f64, im: f64 },
    /// Neither proved: a mode on the boundary to rounding.
    Boundary,
}

/// Discrete (DARE) or continuous (CARE) time.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum Kind {
    Discrete,
    Continuous,
}

/// One Riccati problem: its kind and its matrices.
#[derive(Clone, Copy)]
pub(super) struct Problem<'a> {
    pub(super) kind: Kind,
    pub(super) a: MatRef<'a, f64>,
    pub(super) b: MatRef<'a, f64>,
    pub(super) q: MatRef<'a, f64>,
    pub(super) r: MatRef<'a, f64>,
}

impl<'a> Problem<'a> {
    pub(super) fn new(
        kind: Kind,
        a: MatRef<'a, f64>,
        b: MatRef<'a, f64>,
        q: MatRef<'a, f64>,
        r: MatRef<'a, f64>,
    ) -> Self {
        Self { kind, a, b, q, r }
    }
}

/// A Riccati solver for fixed `n` (states) and `m` (inputs) with its workspace, allocated once
/// and reused across calls (the hot loop allocates nothing; only the returned `P` and `K` are
/// new).
///
/// ```
/// use costate::lqr::riccati::{RiccatiOptions, RiccatiSolver};
/// use faer::mat;
/// let mut solver = RiccatiSolver::new(1, 1);
/// let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let d = solver.dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &RiccatiOptions::default())?;
/// let c = solver.care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &RiccatiOptions::default())?;
/// assert!((d.p[(0, 0)] - 1.618033988749895).abs() < 1e-14);
/// assert!((c.p[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-13);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub struct RiccatiSolver {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) e: Mat<f64>,
    pub(super) g: Mat<f64>,
    pub(super) h: Mat<f64>,
    /// `[E_k, G_k]` and then `W_k^{-1} [E_k, G_k]`, n x 2n.
    pub(super) rhs: Mat<f64>,
    pub(super) t1: Mat<f64>,
    pub(super) t2: Mat<f64>,
    pub(super) t3: Mat<f64>,
    pub(super) lu_w: Lu,
    pub(super) lu_a: Lu,
    /// Cholesky factor of R (or R + B'PB), m x m.
    pub(super) lr: Mat<f64>,
    /// m x m scratch of the CARE's shift (so that `lr` keeps chol(R) for the residuals).
    pub(super) ls: Mat<f64>,
    /// The residual matrix, n x n.
    pub(super) res: Mat<f64>,
    /// The refined gain, m x n.
    pub(super) k1: Mat<f64>,
    /// m x n scratch.
    pub(super) bt: Mat<f64>,
    /// m x n scratch.
    pub(super) bt2: Mat<f64>,
    pub(super) mem: MemBuffer,
    /// The Cayley shift of the last CARE (reused by its Newton step), 0 for none.
    pub(super) cayley_gamma: f64,
}

impl std::fmt::Debug for RiccatiSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RiccatiSolver")
            .field("n", &self.n)
            .field("m", &self.m)
            .finish_non_exhaustive()
    }
}

impl RiccatiSolver {
    /// A solver for `n` states and `m` inputs.
    pub fn new(n: usize, m: usize) -> Self {
        let req = StackReq::any_of(&[
            plu::factor::lu_in_place_scratch::<usize, f64>(n, n, PAR, Default::default()),
            plu::solve::solve_in_place_scratch::<usize, f64>(n, 2 * n, PAR),
            plu::solve::solve_transpose_in_place_scratch::<usize, f64>(n, 2 * n, PAR),
            llt::factor::cholesky_in_place_scratch::<f64>(m.max(n), PAR, Default::default()),
            llt::solve::solve_in_place_scratch::<f64>(m, n, PAR),
        ]);
        let sq = || Mat::zeros(n, n);
        Self {
            n,
            m,
            e: sq(),
            g: sq(),
            h: sq(),
            rhs: Mat::zeros(n, 2 * n),
            t1: sq(),
            t2: sq(),
            t3: sq(),
            lu_w: Lu::new(n),
            lu_a: Lu::new(n),
            lr: Mat::zeros(m, m),
            ls: Mat::zeros(m, m),
            res: sq(),
            k1: Mat::zeros(m, n),
            bt: Mat::zeros(m, n),
            bt2: Mat::zeros(m, n),
            mem: MemBuffer::new(req),
            cayley_gamma: 0.0,
        }
    }

    /// Shapes, finiteness and symmetry of the arguments.
    pub(super) fn validate(&self, p: &Problem<'_>) -> Result<(), LqrError> {
        let (n, m) = (self.n, self.m);
        check_shape(Operand::A, p.a, n, n)?;
        check_shape(Operand::B, p.b, n, m)?;
        check_shape(Operand::Q, p.q, n, n)?;
        check_shape(Operand::R, p.r, m, m)?;
        check_finite(Operand::A, p.a)?;
        check_finite(Operand::B, p.b)?;
        check_finite(Operand::Q, p.q)?;
        check_finite(Operand::R, p.r)?;
        check_symmetric(Operand::Q, p.q, SYMMETRY_TOL)?;
        check_symmetric(Operand::R, p.r, SYMMETRY_TOL)
    }

    /// `Err(NotPositiveSemidefinite { what: Operand::Q })` unless `Q` passes [`psd`] (one n x n
    /// Cholesky), in `t1`. Checked when a solve has failed, before the diagnosis: an indefinite `Q` may still
    /// have a stabilizing solution (CAREX examples 3, 4 and 11 of SciPy's suite have one), so
    /// it is not refused up front, but a failure with one names `Q`.
    fn check_q_psd(&mut self, q: MatRef<'_, f64>) -> Result<(), LqrError> {
        if psd(q, &mut self.t1, &mut self.mem) {
            Ok(())
        } else {
            Err(LqrError::NotPositiveSemidefinite { what: Operand::Q })
        }
    }

    /// Cholesky of R into `lr`, then `G = B R^{-1} B'` into `g` (via `Y = L^{-1} B'`, `G = Y'Y`).
    pub(super) fn form_g(
        &mut self,
        b: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
    ) -> Result<(), LqrError> {
        self.lr.copy_from(r);
        let stack = MemStack::new(&mut self.mem);
        if !cholesky(self.lr.as_mut(), stack) {
            return Err(LqrError::RNotPositiveDefinite);
        }
        self.bt.copy_from(b.transpose());
        triangular_solve::solve_lower_triangular_in_place(self.lr.as_ref(), self.bt.as_mut(), PAR);
        mul(
            self.g.as_mut(),
            Accum::Replace,
            self.bt.transpose(),
            self.bt.as_ref(),
            1.0,
        );
        symmetrize(self.g.as_mut());
        Ok(())
    }

    /// Solves the DARE (see the module docs).
    pub fn dare(
        &mut self,
        a: impl MatrixInput,
        b: impl MatrixInput,
        q: impl MatrixInput,
        r: impl MatrixInput,
        opts: &RiccatiOptions,
    ) -> Result<RiccatiSolution, LqrError> {
        let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
        let p = Problem::new(Kind::Discrete, a, b, q, r);
        self.validate(&p)?;
        if let Err(err) = self.form_g(b, r) {
            // R singular but semidefinite: the exact shift of `general` needs only
            // R + B'QB positive definite (as SciPy needs only R + B'PB invertible)
            return if psd(r, &mut self.ls, &mut self.mem) {
                super::general::dare_generalized(a, b, q, r, None, None)
            } else {
                Err(err)
            };
        }
        self.cayley_gamma = 0.0;
        self.e.copy_from(a);
        self.h.copy_from(q);
        symmetrize(self.h.as_mut());
        let s = self.run(&p, opts)?;
        self.attach_condition(&p, opts, s)
    }

    /// Solves the CARE (see the module docs).
    pub fn care(
        &mut self,
        a: impl MatrixInput,
        b: impl MatrixInput,
        q: impl MatrixInput,
        r: impl MatrixInput,
        opts: &RiccatiOptions,
    ) -> Result<RiccatiSolution, LqrError> {
        let (a, b, q, r) = (a.as_faer(), b.as_faer(), q.as_faer(), r.as_faer());
        let p = Problem::new(Kind::Continuous, a, b, q, r);
        self.validate(&p)?;
        self.form_g(b, r)?;
        self.cayley_gamma = 0.0;
        let n = self.n;
        let ham = (2.0 * fro2(a) + fro2(self.g.as_ref()) + fro2(q)).sqrt();
        let ham_rms = (ham / ((2 * n).max(1) as f64).sqrt()).max(f64::MIN_POSITIVE.sqrt());
        let mut gamma = match self.hamiltonian_geo_mean(a, q) {
            Some(g) if g.is_finite() && g >= 1e-3 * ham_rms && g <= ham_rms => g,
            _ => ham_rms,
        };
        let mut last = LqrError::Singular {
            what: Operand::ShiftedA,
        };
        for _attempt in 0..6 {
            match self.cayley(a, q, gamma) {
                Ok(()) => {
                    self.cayley_gamma = gamma;
                    let s = self.run(&p, opts)?;
                    return self.attach_condition(&p, opts, s);
                }
                Err(e) => {
                    last = e;
                    gamma *= 1.7;
                }
            }
        }
        self.check_q_psd(q)?;
        Err(diagnose(&p).unwrap_or(last))
    }

    /// `s` with its condition estimate when `opts` asks for one.
    fn attach_condition(
        &mut self,
        p: &Problem<'_>,
        opts: &RiccatiOptions,
        s: RiccatiSolution,
    ) -> Result<RiccatiSolution, LqrError> {
        if opts.condition {
            self.with_condition(p, s)
        } else {
            Ok(s)
        }
    }

    /// Doubling from the start in `(e, g, h)`, then the refinement; on failure, the diagnosis.
    ///
    /// When `E_k` vanished, the refined candidate is returned if its relative residual is at
    /// most [`CONVERGED_RESIDUAL`] and its closed loop has no mode outside the stability region
    /// ([`Self::closed_loop_verdict`]): `E_k -> 0` certifies the limit only in exact arithmetic.
    ///
    /// When `H_k` settled while `E_k` had not vanished, the candidate is accepted on its own
    /// merits: a relative residual of at most [`SETTLED_RESIDUAL`] and either a closed loop
    /// proved stable ([`Self::closed_loop_stable`]) or no defect found by the diagnosis
    /// (`(A, B)` stabilizable and `(A, Q)` detectable: then the stabilizing solution is the
    /// only semidefinite one). The second is needed when a mode sits closer to the boundary
    /// than `P`'s own accuracy lets the computed closed loop show (1e-8 with an error of
    /// 1e-9 in `P`); a mode on the boundary that `Q` does not see still fails it.
    /// That is the case of a barely stable mode that `Q` does not weight: `E_k` decays like
    /// `ρ^{2^k}` with ρ = 1 - 1e-8, while `H_k` is exact after the usual few steps.
    fn run(&mut self, p: &Problem<'_>, opts: &RiccatiOptions) -> Result<RiccatiSolution, LqrError> {
        let e0 = fro(self.e.as_ref()).max(1.0);
        let failed = match self.doubling(opts, e0) {
            Ok((iterations, true)) => {
                // E_k vanished, but rounding can still leave H_k far from a solution (found
                // by `tests/fuzz_solvers.rs`: Q = 1.2e9 I against R = 1 at n = 7 came back
                // with a relative residual of 0.69), or leave a weakly controlled unstable
                // mode outside (|B| 7e-3 against R = 2e6 at n = 6: a residual of 2.7e-11
                // and a closed loop of radius 1.00022): neither candidate is an answer
                let s = self.finish(p, opts, iterations)?;
                if s.residual > CONVERGED_RESIDUAL {
                    LqrError::NoConvergence {
                        iterations,
                        residual: s.residual,
                    }
                } else {
                    match self.closed_loop_verdict(p, s.k.as_ref()) {
                        Verdict::Outside { re, im } => LqrError::NotStabilizable { re, im },
                        Verdict::Stable | Verdict::Boundary => return Ok(s),
                    }
                }
            }
            Ok((iterations, false)) => match self.near_boundary(p, opts, iterations) {
                Ok(s) => return Ok(s),
                Err(e) => e,
            },
            Err(e) => e,
        };
        self.check_q_psd(p.q)?;
        let why = diagnose(p);
        if let Some(LqrError::NotDetectable { re, im }) = why
            && outside(p, re, im)
            && let Ok(s) = self.semidefinite(p, opts)
        {
            return Ok(s);
        }
        Err(why.unwrap_or(failed))
    }

    /// The solution when `H_k` settled with `E_k` not vanished (a closed-loop mode near the
    /// stability boundary), or the failure to diagnose. For the CARE with `n <=`
    /// [`SCHUR_MAX_N`] the candidate is the Schur route's ([`Self::care_schur`]) when that
    /// succeeds with a relative residual of at most [`SETTLED_RESIDUAL`]; otherwise it is the
    /// refined doubling iterate. Either is accepted as [`Self::run`] says.
    fn near_boundary(
        &mut self,
        p: &Problem<'_>,
        opts: &RiccatiOptions,
        iterations: usize,
    ) -> Result<RiccatiSolution, LqrError> {
        let mut schur = None;
        if p.kind == Kind::Continuous && self.n <= SCHUR_MAX_N {
            // the doubling candidate in `h` is overwritten by the Schur route: keep it
            let candidate = self.h.clone();
            match self.care_schur(p) {
                Ok(s) if s.residual <= SETTLED_RESIDUAL => schur = Some(s),
                _ => self.h.copy_from(&candidate),
            }
        }
        let s = match schur {
            Some(s) => RiccatiSolution { iterations, ..s },
            None => self.finish(p, &settled_opts(opts), iterations)?,
        };
        // a closed loop proved unstable is not the stabilizing solution, however small its
        // residual: a mode that `B R^-1 B'` moves only below working precision (found by
        // `tests/fuzz_solvers.rs`: |B| 2e-6 against R = 2e9 left a mode at radius 1.0028)
        match self.closed_loop_verdict(p, s.k.as_ref()) {
            Verdict::Outside { re, im } => Err(LqrError::NotStabilizable { re, im }),
            verdict
                if s.residual <= SETTLED_RESIDUAL
                    && (verdict == Verdict::Stable || diagnose(p).is_none()) =>
            {
                Ok(s)
            }
            _ => Err(LqrError::NoConvergence {
                iterations,
                residual: s.residual,
            }),
        }
    }

    /// What the closed loop `A + BK` of a candidate is: proved stable by squaring
    /// ([`Self::closed_loop_stability`]), or with a mode outside the stability region, proved by
    /// the squares' blow-up or, when squaring left it undecided, by the eigenvalues (a mode at
    /// radius 1.00022 is past the 20 squarings in which a blow-up counts as proof), or else on
    /// the boundary to within [`outside`]'s margin. The eigenvalues (nalgebra's Schur form) are
    /// computed only when squaring was undecided.
    fn closed_loop_verdict(&mut self, p: &Problem<'_>, k: MatRef<'_, f64>) -> Verdict {
        let stability = self.closed_loop_stability(p, k);
        if stability == Stability::Stable {
            return Verdict::Stable;
        }
        let (re, im) = self.worst_closed_loop_mode(p, k);
        if stability == Stability::Unstable || outside(p, re, im) {
            Verdict::Outside { re, im }
        } else {
            Verdict::Boundary
        }
    }

    /// The stabilizing, only semidefinite solution when `Q` does not see a mode strictly
    /// outside the stability region (`x+ = 2x + u`, `Q = 0`: P = 3, as SciPy): the problem with
    /// `Q + cI` (c = max(|Q|_F, 1)) gives a stabilizing start, from which Newton's iteration
    /// (Hewer / Kleinman) on the original problem decreases monotonically to the stabilizing
    /// solution. Accepted as [`Self::run`] accepts a settled iterate.
    fn semidefinite(
        &mut self,
        p: &Problem<'_>,
        opts: &RiccatiOptions,
    ) -> Result<RiccatiSolution, LqrError> {
        let mut q1 = p.q.to_owned();
        shift_diag(q1.as_mut(), fro(p.q).max(1.0));
        // the start needs no condition estimate
        let opts = RiccatiOptions {
            condition: false,
            ..*opts
        };
        let start = match p.kind {
            Kind::Discrete => self.dare(p.a, p.b, q1.as_ref(), p.r, &opts),
            Kind::Continuous => self.care(p.a, p.b, q1.as_ref(), p.r, &opts),
        }?;
        let s = self.newton_from(p, start.p, 60)?;
        if s.residual <= SETTLED_RESIDUAL && self.closed_loop_stable(p, s.k.as_ref()) {
            Ok(s)
        } else {
            Err(LqrError::NoConvergence {
                iterations: s.newton_steps,
                residual: s.residual,
            })
        }
    }
}
