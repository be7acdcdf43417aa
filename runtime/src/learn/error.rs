//! The typed errors of [`super::fit_local_model`] and [`super::LearnedIlqr`].

use crate::ddp::Argument;
use crate::lqr::LqrError;

/// Why a per-step least-squares fit was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// Without a ridge term the fit of `[A B D]` needs at least `unknowns = NX + NU + 1`
    /// samples.
    #[error(
        "{samples} samples cannot determine the {unknowns} coefficients per row of [A B D] without a ridge term"
    )]
    TooFewSamples {
        /// Samples given.
        samples: usize,
        /// Coefficients per row, `NX + NU + 1`.
        unknowns: usize,
    },
    /// Without a ridge term, the centred samples of `[x; u]` do not span every direction (a
    /// component that never varies, or a control that is an exact linear function of the
    /// state: a deterministic controller).
    #[error(
        "rank-deficient fit: the {samples} samples of [x; u] do not span all {dims} directions (reciprocal condition {rcond:e}); add exploration noise or a ridge term"
    )]
    RankDeficient {
        /// Samples given.
        samples: usize,
        /// `NX + NU`.
        dims: usize,
        /// Smallest over largest eigenvalue of the samples' correlation matrix.
        rcond: f64,
    },
    /// A sample has a NaN or infinite entry.
    #[error("sample {sample} has a NaN or infinite entry")]
    NonFinite {
        /// Index of the sample.
        sample: usize,
    },
    /// The ridge weight is negative or not finite.
    #[error("the ridge weight must be finite and >= 0, got {0}")]
    InvalidRidge(f64),
}

/// Why [`super::LearnedIlqr`] refused or abandoned a problem. What happens to a well-formed
/// problem (converged, iteration limit, stalled) is a [`super::Status`] instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError {
    /// The workspace was built for horizon 0.
    #[error("the horizon is 0: there is no control to optimise")]
    EmptyHorizon,
    /// The initial controls do not have the horizon's length.
    #[error("the initial controls have {got} entries, the horizon needs {expected}")]
    LengthMismatch {
        /// The horizon.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// `x0` or an initial control has a NaN or infinite entry.
    #[error("non-finite input: {what} has a NaN or infinite entry at knot {knot}")]
    NonFiniteInput {
        /// [`Argument::InitialState`] or [`Argument::Controls`].
        what: Argument,
        /// The knot (0 for `x0`).
        knot: usize,
    },
    /// The simulator returned a NaN or infinite state on a rollout the fits need (the
    /// initial rollout or a sampling rollout; a line-search trial that does so is rejected
    /// instead).
    #[error(
        "the simulator returned a non-finite state at step {step} of rollout {rollout} (iteration {iteration})"
    )]
    NonFiniteSimulation {
        /// The outer iteration (0: the initial rollout).
        iteration: usize,
        /// The rollout of that iteration (0: the nominal one).
        rollout: usize,
        /// The step whose successor was not finite.
        step: usize,
    },
    /// A cost returned a NaN or infinite value or derivative along the nominal trajectory.
    #[error("the cost is not finite at knot {knot} of the nominal trajectory")]
    NonFiniteCost {
        /// The knot (the horizon: the terminal cost).
        knot: usize,
    },
    /// The fit of one step failed.
    #[error("fit of step {step}: {source}")]
    Fit {
        /// The step `t` of the model `x_{t+1} = A_t x_t + B_t u_t + D_t`.
        step: usize,
        /// Why.
        source: FitError,
    },
    /// The LQR backward pass on the fitted models failed for a reason regularisation cannot
    /// cure.
    #[error("backward pass on the fitted models: {0}")]
    Lqr(LqrError),
    /// An option of [`super::Options`] is out of its range.
    #[error("invalid option `{option}`: {requirement}")]
    InvalidOption {
        /// Which option.
        option: Setting,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

/// An option of [`super::Options`], by its field's name ([`LearnError::InvalidOption`]); its
/// `Display` is that name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Setting {
    /// `Options::samples`.
    Samples,
    /// `Options::noise_scale`.
    NoiseScale,
    /// `Options::initial_control_std`.
    InitialControlStd,
    /// `Options::initial_state_std`.
    InitialStateStd,
    /// `Options::ridge`.
    Ridge,
    /// `Options::tolerance`.
    Tolerance,
    /// `Options::mu_min` / `mu_max` (checked together).
    Mu,
    /// `Options::mu_factor`.
    MuFactor,
    /// `Options::line_search_steps`.
    LineSearchSteps,
    /// `Options::acceptance`.
    Acceptance,
}

impl core::fmt::Display for Setting {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Setting::Samples => "samples",
            Setting::NoiseScale => "noise_scale",
            Setting::InitialControlStd => "initial_control_std",
            Setting::InitialStateStd => "initial_state_std",
            Setting::Ridge => "ridge",
            Setting::Tolerance => "tolerance",
            Setting::Mu => "mu_min / mu_max",
            Setting::MuFactor => "mu_factor",
            Setting::LineSearchSteps => "line_search_steps",
            Setting::Acceptance => "acceptance",
        })
    }
}
