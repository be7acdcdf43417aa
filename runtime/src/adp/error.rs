//! The typed errors of the ADP and HJB solvers.

use crate::lqr::{LqrError, Operand};

/// Why an approximate-dynamic-programming or HJB computation could not return a result.
///
/// Every learner checks the data it is given and what it computed: a failure is one of these
/// values, never a panic and never a silently non-finite matrix. [`crate::hjb`] uses the same
/// type. Argument errors (shapes, finiteness) and singular systems are not repeated here: they
/// are [`LqrError`] values in [`AdpError::Lqr`], the one vocabulary the crate's solvers share.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AdpError {
    /// An option or scalar argument is out of its domain (for example a zero batch size or a
    /// negative tolerance).
    #[error("invalid option `{option}`: {requirement}")]
    InvalidOption {
        /// Which option or argument.
        option: Setting,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The least-squares problem for the weights is rank deficient: the data are not
    /// persistently exciting (too few samples, no probing noise, a trajectory that has lost
    /// directions). The problem is reported, not solved by a pseudo-inverse.
    #[error(
        "rank-deficient least squares: numerical rank {rank} of {unknowns} unknowns from {rows} \
         samples (reciprocal condition estimate {rcond:e}); the data are not persistently exciting"
    )]
    RankDeficient {
        /// Number of unknown weights.
        unknowns: usize,
        /// Numerical rank found by the pivoted QR factorisation.
        rank: usize,
        /// Number of equations (samples).
        rows: usize,
        /// `|R_kk| / |R_11|` at the first rejected pivot (0 when rows < unknowns).
        rcond: f64,
    },
    /// A model-based policy iteration was started from a gain that does not stabilise the
    /// plant: the closed loop has an eigenvalue with real part >= 0 (continuous time) or modulus
    /// >= 1 (discrete time).
    #[error("the gain is not stabilizing: closed-loop {measure} is {value}")]
    NotStabilizing {
        /// [`Measure::SpectralAbscissa`] (continuous) or [`Measure::SpectralRadius`] (discrete).
        measure: Measure,
        /// Its value.
        value: f64,
    },
    /// A matrix that must be positive (or negative) definite is not. For the model-free policy
    /// iterations this is how a non-stabilizing policy shows up: the value matrix of an
    /// unstable closed loop that solves the Bellman/Lyapunov equation is indefinite.
    #[error("{what} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix (its `Display` says what it usually means).
        what: Operand,
    },
    /// The zero-sum game has no saddle point for this `gamma`: `gamma^2 I - E'PE` is not
    /// positive definite, or the game Riccati iteration has no stabilizing solution. `gamma` is
    /// below (or too close to) the smallest achievable L2 gain.
    #[error("the zero-sum game has no saddle point: {what} (gamma = {gamma})")]
    GameNotSolvable {
        /// What failed.
        what: GameFailure,
        /// The attenuation level tried.
        gamma: f64,
    },
    /// An iteration blew up: the iterate became non-finite or larger than the divergence bound.
    #[error("diverged at iteration {iteration}: |{what}| reached {norm:e}")]
    Diverged {
        /// Iteration at which the bound was crossed.
        iteration: usize,
        /// Which quantity ([`Operand::P`], [`Operand::PlantState`], [`Operand::HjbWeights`]).
        what: Operand,
        /// Its Frobenius norm (or `inf`).
        norm: f64,
    },
    /// An argument error in the crate's shared vocabulary (a wrong shape, a non-finite entry:
    /// the checks `lqr`, `adp` and `hjb` share), a singular linear system, or a failure of a
    /// solver of [`crate::lqr`] used inside (the Lyapunov / Stein solves of the policy
    /// iterations, the Riccati residuals). Its message is the [`LqrError`]'s, unchanged.
    #[error(transparent)]
    Lqr(#[from] LqrError),
}

impl AdpError {
    /// [`AdpError::InvalidOption`], for [`crate::ddp::error::first_invalid`].
    pub(crate) fn invalid(option: Setting, requirement: &'static str) -> Self {
        AdpError::InvalidOption {
            option,
            requirement,
        }
    }
}

/// An option or scalar argument of an ADP or HJB solver, by its name ([`AdpError::InvalidOption`]);
/// its `Display` is that name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Setting {
    /// `max_iterations` (of [`crate::adp::lq::LqIterationOptions`] and the HJB policy
    /// iteration's options).
    MaxIterations,
    /// `tolerance` (of the same options).
    Tolerance,
    /// `divergence_bound` (of [`crate::adp::lq::LqIterationOptions`]).
    DivergenceBound,
    /// `batch`, the samples per least-squares solve of a model-free learner.
    Batch,
    /// `window`, the samples kept by the model-free Q-learning.
    Window,
    /// `rank_tol`, the rank threshold of the least-squares fits.
    RankTol,
    /// `sweeps`, the policy-evaluation sweeps per update.
    Sweeps,
    /// `gamma`, the attenuation level of the zero-sum game.
    Gamma,
    /// `substeps` of a plant's integration.
    Substeps,
    /// `duration` of a plant's integration.
    Duration,
    /// `min_degree` / `max_degree` of [`crate::hjb::basis::Monomials`].
    Degrees,
    /// The state dimension `NX` of [`crate::hjb::basis::Monomials`].
    StateDimension,
    /// The weights `r` and `lambda` of [`crate::hjb::policy_iteration::InputCost::Bounded`].
    BoundedInputCost,
    /// The initial policy `u0` of [`crate::hjb::policy_iteration::policy_iteration`].
    InitialPolicy,
    /// `steps` of [`crate::hjb::fixed_time::fixed_final_time`].
    Steps,
    /// The interval `t0` / `tf` of [`crate::hjb::fixed_time::fixed_final_time`].
    Interval,
}

impl core::fmt::Display for Setting {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Setting::MaxIterations => "max_iterations",
            Setting::Tolerance => "tolerance",
            Setting::DivergenceBound => "divergence_bound",
            Setting::Batch => "batch",
            Setting::Window => "window",
            Setting::RankTol => "rank_tol",
            Setting::Sweeps => "sweeps",
            Setting::Gamma => "gamma",
            Setting::Substeps => "substeps",
            Setting::Duration => "duration",
            Setting::Degrees => "min_degree / max_degree",
            Setting::StateDimension => "NX",
            Setting::BoundedInputCost => "InputCost::Bounded",
            Setting::InitialPolicy => "u0",
            Setting::Steps => "steps",
            Setting::Interval => "t0 / tf",
        })
    }
}

/// How the stability of a closed loop is measured ([`AdpError::NotStabilizing`]); its
/// `Display` is the measure's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Measure {
    /// The largest real part of an eigenvalue (continuous time: stable below 0).
    SpectralAbscissa,
    /// The largest modulus of an eigenvalue (discrete time: stable below 1).
    SpectralRadius,
}

impl core::fmt::Display for Measure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Measure::SpectralAbscissa => "spectral abscissa",
            Measure::SpectralRadius => "spectral radius",
        })
    }
}

/// Why a zero-sum game has no saddle point ([`AdpError::GameNotSolvable`]); its `Display`
/// says it in words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum GameFailure {
    /// `Rt + Bt'P Bt` (controls and disturbances stacked) is singular.
    SingularHessian,
    /// The game Riccati iteration diverged.
    Diverged,
    /// `R + B'PB` is not positive definite (no minimum in `u`).
    ControlIndefinite,
    /// `gamma^2 I - E'PE` is not positive definite (no maximum in `w`).
    DisturbanceIndefinite,
    /// The saddle-point closed loop `A + BL + EK` is not stable.
    Unstable,
    /// The learned `H_ww` is not negative definite (no maximum in `w`).
    LearnedDisturbanceIndefinite,
}

impl core::fmt::Display for GameFailure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            GameFailure::SingularHessian => "Rt + Bt'P Bt is singular",
            GameFailure::Diverged => "the game Riccati iteration diverged",
            GameFailure::ControlIndefinite => "R + B'PB is not positive definite",
            GameFailure::DisturbanceIndefinite => "gamma^2 I - E'PE is not positive definite",
            GameFailure::Unstable => "the saddle-point closed loop A + BL + EK is not stable",
            GameFailure::LearnedDisturbanceIndefinite => {
                "H_ww is not negative definite (no maximum in w)"
            }
        })
    }
}
