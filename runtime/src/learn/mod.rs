//! iLQR with learned time-varying linear dynamics: trajectory optimisation against a
//! black-box simulator `x+ = sim(x, u)` whose derivatives are never seen (seed 001, "learning
//! time-varying linear dynamics"; Levine & Koltun 2013, guided policy search's local models).
//!
//! # The iteration
//!
//! Around the nominal trajectory `(x_t, u_t)` (a deterministic rollout of the simulator):
//!
//! 1. **Sample.** Roll out [`Options::samples`] times the stochastic controller
//!    `u ~ N(u_t + K_t (x - x_t), Sigma_t)` with `Sigma_t = s Q_uu,t^-1` from the last backward
//!    pass (`s` = [`Options::noise_scale`]; `s = 1` is the maximum-entropy controller, the
//!    minimiser of `E[cost] - entropy` for the local quadratic model; before the first pass
//!    `Sigma = initial_control_std^2 I`). The noise is what makes the fit possible: under a
//!    deterministic linear feedback `u` is a linear function of `x` and `[A B]` is not
//!    identifiable. Large `Q_uu` (controls that cost much, or move the value steeply) get
//!    little noise, so exploration goes where it is cheap.
//! 2. **Fit** `x_{t+1} = A_t x_t + B_t u_t + D_t` per step by ridge least squares over the
//!    samples and the nominal rollout ([`fit`]), the last step first, each shrunk towards its
//!    neighbour's fit ([`Prior::NeighbouringStep`]) by [`Options::ridge`] pseudo-samples.
//! 3. **Backward pass** of [`crate::lqr::finite`] on the deviations `dx = x - x_t`,
//!    `du = u - u_t`: dynamics `dx+ = A_t dx + B_t du + f_t` with `f_t = A_t x_t + B_t u_t +
//!    D_t - x_{t+1}` (where the fit puts the nominal successor, relative to the real one), the
//!    cost's gradient and Hessian from [`crate::model::StageCost`] /
//!    [`crate::model::TerminalCost`], and `mu I` added to `C_uu`. It gives `du = K_t dx + k_t`
//!    and the predicted change `s_0` of a full step. Converged when `-s_0 <= tolerance |cost|`
//!    with `mu` at its floor: the models are then fitted along the final trajectory.
//! 4. **Line search on real rollouts.** `u = u_t + alpha k_t + K_t (x - x_t)` through the
//!    simulator for `alpha = 1, 1/2, ...`, accepting the first whose real reduction is at least
//!    [`Options::acceptance`] times the predicted `(2 alpha - alpha^2) (-s_0)`; `mu` shrinks by
//!    [`Options::mu_factor`] on acceptance and grows on failure (a non-positive-definite
//!    `Q_uu` also grows it).
//!
//! # Why a line search and not a KL bound
//!
//! Guided policy search bounds the KL divergence between successive trajectory distributions
//! because its rollouts are physical trials, too costly to spend on probing a step. Here the
//! simulator is a function: the real cost of a candidate step is one deterministic rollout, so
//! each candidate is simply checked against reality. The data stay near the trajectory
//! because every iteration re-samples around the accepted one, a step the models mispredict
//! is shortened (and `mu`, a penalty `mu/2 |du|^2` on the step, grows). The sampling
//! covariance leaves `mu` out of `Q_uu` (where that stays positive definite): `mu` limits the
//! step, not the exploration, and a covariance that collapsed with a large `mu` would leave
//! the control directions of the next fit unexplored.
//!
//! # Accuracy
//!
//! For a noise-free simulator the fit's slope is the average Jacobian over the samples'
//! spread: its error has a part from the dynamics' curvature, which shrinks with the spread
//! (`noise_scale`, `initial_state_std`), and a part from directions of `[x; u]` the samples
//! excite far less than others (the closed loop contracts some state directions), which does
//! not shrink with the spread but with the number of samples. Where the fixed point lands
//! depends on that error: the loop stops where the cost gradient *through the fitted models*
//! vanishes. For linear dynamics the fit is exact and the loop reaches
//! [`crate::lqr::finite`]'s optimum in one step (`runtime/tests/learn.rs`).
//!
//! On the cart-pole swing-up (`examples/learned_dynamics.rs`) the loop reaches a cost within
//! `1e-7` relative of iLQR's with exact derivatives; its iterations, rollouts and fit errors:
//! `docs/ddp.md`.
//!
//! Control bounds are not handled (the backward pass is the unconstrained LQR).
//!
//! # Errors
//!
//! Malformed input (horizon 0, controls of the wrong length, non-finite `x0` or controls,
//! options out of range) is a [`LearnError`] before any simulation; so are a simulator that
//! returns NaN or infinity on the nominal or a sampling rollout (a line-search trial that does
//! is rejected instead), a cost that is not finite on the nominal trajectory, and a fit the
//! data cannot determine ([`FitError::TooFewSamples`], [`FitError::RankDeficient`] with
//! `ridge = 0`). The fitting allocates its small normal matrices; a solve allocates nothing
//! else after [`LearnedIlqr::new`] (except the log).
//!
//! ```
//! use costate::learn::{LearnedIlqr, Options};
//! use costate::model::{QuadraticCost, QuadraticTerminalCost};
//! use nalgebra::{matrix, vector, SMatrix, SVector};
//!
//! // a double integrator the solver knows only by simulation
//! let sim = |x: &SVector<f64, 2>, u: &SVector<f64, 1>| {
//!     vector![x[0] + 0.1 * x[1] + 0.005 * u[0], x[1] + 0.1 * u[0]]
//! };
//! let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
//! let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, SVector::zeros());
//! let options = Options { initial_state_std: 0.1, ..Options::default() };
//! let mut solver = LearnedIlqr::<2, 1>::new(30, options)?;
//! let sol = solver.solve(sim, &cost, &terminal, &vector![1.0, 0.0], &[SVector::zeros(); 30])?;
//! assert!(sol.converged());
//! assert!((solver.models()[10].b - matrix![0.005; 0.1]).amax() < 1e-9);
//! # Ok::<(), costate::learn::LearnError>(())
//! ```

mod error;
pub mod fit;
mod report;
mod solver;

pub use error::{FitError, LearnError, Setting};
pub use fit::{Fit, LocalModel, Transition, fit_local_model};
pub use report::{IterationLog, Options, Prior, Solution, Status};
pub use solver::LearnedIlqr;
