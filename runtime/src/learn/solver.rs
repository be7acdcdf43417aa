//! The outer loop: sample around the nominal trajectory, fit, run the LQR backward pass of
//! [`crate::lqr::finite`] on the fitted models, and step by a line search on real rollouts.

use nalgebra::{Cholesky, SMatrix, SVector};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use super::fit::{LocalModel, Transition, fit_local_model};
use super::{IterationLog, LearnError, Options, Prior, Solution, Status};
use crate::ddp::Argument;
use crate::lqr::LqrError;
use crate::lqr::finite::{FiniteHorizonLqr, Stage, Terminal};
use crate::model::{StageCost, StageDerivatives, TerminalCost, TerminalDerivatives};

/// The workspace of iLQR on learned local models for a fixed horizon: the nominal trajectory,
/// the stochastic controller around it, the sampled transitions and the fitted models.
///
/// The simulator is any `FnMut(&x, &u) -> x+`; the solver never sees its derivatives.
#[derive(Debug)]
pub struct LearnedIlqr<const NX: usize, const NU: usize> {
    options: Options,
    states: Vec<SVector<f64, NX>>,
    controls: Vec<SVector<f64, NU>>,
    gains: Vec<SMatrix<f64, NU, NX>>,
    covariances: Vec<SMatrix<f64, NU, NU>>,
    noise_factors: Vec<SMatrix<f64, NU, NU>>,
    models: Vec<LocalModel<NX, NU>>,
    fitted_states: Vec<SVector<f64, NX>>,
    fitted_controls: Vec<SVector<f64, NU>>,
    data: Vec<Vec<Transition<NX, NU>>>,
    stages: Vec<Stage<NX, NU>>,
    lqr: FiniteHorizonLqr<NX, NU>,
    trial_states: Vec<SVector<f64, NX>>,
    trial_controls: Vec<SVector<f64, NU>>,
    rng: StdRng,
}

/// The backward pass on the fitted models about the nominal trajectory, in deviations
/// `dx = x - x_t`, `du = u - u_t`: its predicted change and where it failed.
enum Backward {
    Solved { predicted: f64 },
    Indefinite,
}

impl<const NX: usize, const NU: usize> LearnedIlqr<NX, NU> {
    /// A workspace for `horizon` steps (allocates every buffer once).
    pub fn new(horizon: usize, options: Options) -> Result<Self, LearnError> {
        if horizon == 0 {
            return Err(LearnError::EmptyHorizon);
        }
        options.check()?;
        let zero_stage = Stage::lti(
            SMatrix::zeros(),
            SMatrix::zeros(),
            SMatrix::zeros(),
            SMatrix::zeros(),
        );
        Ok(Self {
            options,
            states: vec![SVector::zeros(); horizon + 1],
            controls: vec![SVector::zeros(); horizon],
            gains: vec![SMatrix::zeros(); horizon],
            covariances: vec![SMatrix::zeros(); horizon],
            noise_factors: vec![SMatrix::zeros(); horizon],
            models: vec![LocalModel::default(); horizon],
            fitted_states: vec![SVector::zeros(); horizon + 1],
            fitted_controls: vec![SVector::zeros(); horizon],
            data: vec![Vec::with_capacity(options.samples + 1); horizon],
            stages: vec![zero_stage; horizon],
            lqr: FiniteHorizonLqr::new(horizon),
            trial_states: vec![SVector::zeros(); horizon + 1],
            trial_controls: vec![SVector::zeros(); horizon],
            rng: StdRng::seed_from_u64(options.seed),
        })
    }

    /// The horizon.
    pub fn horizon(&self) -> usize {
        self.controls.len()
    }

    /// The nominal states `x_0 .. x_N` (a deterministic rollout of [`Self::controls`]).
    pub fn states(&self) -> &[SVector<f64, NX>] {
        &self.states
    }

    /// The nominal controls `u_0 .. u_{N-1}`.
    pub fn controls(&self) -> &[SVector<f64, NU>] {
        &self.controls
    }

    /// The feedback gains `K_t` of the controller around the nominal trajectory.
    pub fn gains(&self) -> &[SMatrix<f64, NU, NX>] {
        &self.gains
    }

    /// The sampling covariances `Sigma_t = s Q_uu,t^-1` of the last backward pass (before
    /// the first one: `initial_control_std^2 I`).
    pub fn covariances(&self) -> &[SMatrix<f64, NU, NU>] {
        &self.covariances
    }

    /// The local models of the last fit, along [`Self::fitted_states`] and
    /// [`Self::fitted_controls`].
    pub fn models(&self) -> &[LocalModel<NX, NU>] {
        &self.models
    }

    /// The nominal states the last fit was sampled around (after convergence: the final
    /// ones).
    pub fn fitted_states(&self) -> &[SVector<f64, NX>] {
        &self.fitted_states
    }

    /// The nominal controls the last fit was sampled around.
    pub fn fitted_controls(&self) -> &[SVector<f64, NU>] {
        &self.fitted_controls
    }

    /// Minimises `sum_t cost(t, x_t, u_t) + terminal(x_N)` subject to `x_{t+1} = sim(x_t, u_t)`
    /// from `x0`, starting from `controls`, with no access to the simulator's derivatives.
    pub fn solve<S, C, T>(
        &mut self,
        sim: S,
        cost: &C,
        terminal: &T,
        x0: &SVector<f64, NX>,
        controls: &[SVector<f64, NU>],
    ) -> Result<Solution, LearnError>
    where
        S: FnMut(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        self.solve_with(sim, cost, terminal, x0, controls, |_, _| {})
    }

    /// [`Self::solve`], calling `inspect` after every outer iteration with its log line and
    /// the solver (whose [`Self::models`] are then those fitted in that iteration, along
    /// [`Self::fitted_states`]).
    pub fn solve_with<S, C, T, F>(
        &mut self,
        mut sim: S,
        cost: &C,
        terminal: &T,
        x0: &SVector<f64, NX>,
        controls: &[SVector<f64, NU>],
        mut inspect: F,
    ) -> Result<Solution, LearnError>
    where
        S: FnMut(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
        F: FnMut(&IterationLog, &Self),
    {
        let n = self.horizon();
        if controls.len() != n {
            return Err(LearnError::LengthMismatch {
                expected: n,
                got: controls.len(),
            });
        }
        if !x0.iter().all(|v| v.is_finite()) {
            return Err(LearnError::NonFiniteInput {
                what: Argument::InitialState,
                knot: 0,
            });
        }
        if let Some(t) = controls
            .iter()
            .position(|u| !u.iter().all(|v| v.is_finite()))
        {
            return Err(LearnError::NonFiniteInput {
                what: Argument::Controls,
                knot: t,
            });
        }
        let o = self.options;
        self.rng = StdRng::seed_from_u64(o.seed);
        self.controls.copy_from_slice(controls);
        self.states[0] = *x0;
        for t in 0..n {
            let next = sim(&self.states[t], &self.controls[t]);
            if !next.iter().all(|v| v.is_finite()) {
                return Err(LearnError::NonFiniteSimulation {
                    iteration: 0,
                    rollout: 0,
                    step: t,
                });
            }
            self.states[t + 1] = next;
        }
        let mut current = total_cost(cost, terminal, &self.states, &self.controls)
            .ok_or(LearnError::NonFiniteCost { knot: 0 })?;
        self.gains.fill(SMatrix::zeros());
        let std = o.initial_control_std;
        self.noise_factors.fill(SMatrix::identity() * std);
        self.covariances.fill(SMatrix::identity() * (std * std));

        let mut rollouts = 1;
        let mut mu = o.mu_min;
        let mut log = Vec::with_capacity(o.max_iterations);
        let mut status = Status::IterationLimit;
        for iteration in 1..=o.max_iterations {
            self.sample(&mut sim, x0, iteration)?;
            rollouts += o.samples;
            let fit_residual = self.fit(iteration > 1)?;
            self.fitted_states.copy_from_slice(&self.states);
            self.fitted_controls.copy_from_slice(&self.controls);

            let predicted = loop {
                match self.backward(cost, terminal, mu)? {
                    Backward::Solved { predicted } => break Some(predicted),
                    Backward::Indefinite => {
                        mu *= o.mu_factor;
                        if mu > o.mu_max {
                            break None;
                        }
                    }
                }
            };
            let mut entry = IterationLog {
                iteration,
                cost: current,
                rollouts,
                fit_residual,
                predicted: predicted.unwrap_or(0.0),
                step: 0.0,
                cost_after: current,
                mu,
            };
            let Some(predicted) = predicted else {
                status = Status::Stalled;
                log.push(entry);
                inspect(&entry, self);
                break;
            };
            if -predicted <= o.tolerance * current.abs() && mu <= o.mu_min {
                self.update_controller(mu);
                status = Status::Converged;
                log.push(entry);
                inspect(&entry, self);
                break;
            }

            let mut accepted = None;
            for j in 0..o.line_search_steps {
                let alpha = 0.5f64.powi(j as i32);
                rollouts += 1;
                let Some(trial) = self.trial(&mut sim, cost, terminal, x0, alpha) else {
                    continue;
                };
                let expected = (2.0 * alpha - alpha * alpha) * -predicted;
                if current - trial >= o.acceptance * expected && trial < current {
                    accepted = Some((alpha, trial));
                    break;
                }
            }
            entry.rollouts = rollouts;
            match accepted {
                Some((alpha, trial)) => {
                    self.states.copy_from_slice(&self.trial_states);
                    self.controls.copy_from_slice(&self.trial_controls);
                    current = trial;
                    self.update_controller(mu);
                    entry.step = alpha;
                    entry.cost_after = trial;
                    mu = (mu / o.mu_factor).max(o.mu_min);
                }
                None => {
                    mu *= o.mu_factor;
                    if mu > o.mu_max {
                        status = Status::Stalled;
                        log.push(entry);
                        inspect(&entry, self);
                        break;
                    }
                }
            }
            log.push(entry);
            inspect(&entry, self);
        }
        Ok(Solution {
            status,
            cost: current,
            iterations: log.len(),
            rollouts,
            log,
        })
    }

    /// The nominal rollout and `samples` rollouts of the stochastic controller
    /// `u = u_t + K_t (x - x_t) + L_t xi` (`L_t L_t' = Sigma_t`, `xi ~ N(0, I)`) from
    /// `x0 + initial_state_std xi`, stored per step.
    fn sample<S>(
        &mut self,
        sim: &mut S,
        x0: &SVector<f64, NX>,
        iteration: usize,
    ) -> Result<(), LearnError>
    where
        S: FnMut(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
    {
        let n = self.horizon();
        for t in 0..n {
            self.data[t].clear();
            self.data[t].push(Transition {
                x: self.states[t],
                u: self.controls[t],
                next: self.states[t + 1],
            });
        }
        let std0 = self.options.initial_state_std;
        for rollout in 1..=self.options.samples {
            let mut x = x0 + gaussian::<NX>(&mut self.rng) * std0;
            for t in 0..n {
                let xi = gaussian::<NU>(&mut self.rng);
                let u = self.controls[t]
                    + self.gains[t] * (x - self.states[t])
                    + self.noise_factors[t] * xi;
                let next = sim(&x, &u);
                if !next.iter().all(|v| v.is_finite()) {
                    return Err(LearnError::NonFiniteSimulation {
                        iteration,
                        rollout,
                        step: t,
                    });
                }
                self.data[t].push(Transition { x, u, next });
                x = next;
            }
        }
        Ok(())
    }

    /// Fits every step, the last first (so that [`Prior::NeighbouringStep`] can lean on
    /// `t + 1`; the last step leans on its own fit of the previous iteration, if
    /// `have_previous`); returns the unexplained fraction over all steps.
    fn fit(&mut self, have_previous: bool) -> Result<f64, LearnError> {
        let (mut residual, mut total) = (0.0, 0.0);
        let n = self.horizon();
        for t in (0..n).rev() {
            let prior = match self.options.prior {
                Prior::NeighbouringStep if t + 1 < n => Some(self.models[t + 1]),
                Prior::NeighbouringStep if have_previous => Some(self.models[t]),
                _ => None,
            };
            let fit = fit_local_model(&self.data[t], self.options.ridge, prior.as_ref())
                .map_err(|source| LearnError::Fit { step: t, source })?;
            self.models[t] = fit.model;
            residual += fit.residual_ss;
            total += fit.total_ss;
        }
        Ok(if total > 0.0 {
            (residual / total).sqrt()
        } else {
            0.0
        })
    }

    /// Builds the LQR stages on the fitted models about the nominal trajectory (cost
    /// derivatives from the cost traits, `mu I` added to `C_uu`) and runs the backward pass.
    fn backward<C, T>(&mut self, cost: &C, terminal: &T, mu: f64) -> Result<Backward, LearnError>
    where
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        let n = self.horizon();
        let mut d = StageDerivatives::default();
        for t in 0..n {
            let (x, u) = (&self.states[t], &self.controls[t]);
            let l = cost.derivatives(t, x, u, &mut d);
            if !l.is_finite() {
                return Err(LearnError::NonFiniteCost { knot: t });
            }
            let m = &self.models[t];
            self.stages[t] = Stage {
                a: m.a,
                b: m.b,
                // where the fitted model puts the nominal successor, relative to the real one
                f: m.predict(x, u) - self.states[t + 1],
                cxx: d.lxx,
                cxu: d.lux.transpose(),
                cuu: d.luu + SMatrix::identity() * mu,
                cx: d.lx,
                cu: d.lu,
            };
        }
        let mut dt = TerminalDerivatives::default();
        let lf = terminal.derivatives(&self.states[n], &mut dt);
        if !lf.is_finite() {
            return Err(LearnError::NonFiniteCost { knot: n });
        }
        let term = Terminal {
            vxx: dt.lxx,
            vx: dt.lx,
        };
        match self.lqr.backward(&self.stages, &term) {
            Ok(()) => Ok(Backward::Solved {
                predicted: self.lqr.cost_to_go(0, &SVector::zeros()),
            }),
            Err(LqrError::QuuNotPositiveDefinite { .. } | LqrError::Overflow { .. }) => {
                Ok(Backward::Indefinite)
            }
            Err(e) => Err(LearnError::Lqr(e)),
        }
    }

    /// After an accepted step (a rejected one keeps the controller the data came from, whose
    /// covariances a large `mu` would shrink), takes the gains of the last backward pass and
    /// the covariances `Sigma_t = s Q_uu,t^-1` with
    /// `Q_uu,t = C_uu + B_t' V_{t+1} B_t` without `mu` (a step-length device, not part of the
    /// cost, so the exploration does not collapse while `mu` is large), or with it where that
    /// is not positive definite.
    fn update_controller(&mut self, mu: f64) {
        let s = self.options.noise_scale;
        for t in 0..self.horizon() {
            self.gains[t] = self.lqr.gains()[t];
            let st = &self.stages[t];
            let v = &self.lqr.value_hessians()[t + 1];
            let quu = st.cuu + st.b.transpose() * v * st.b;
            let quu = (quu + quu.transpose()) * 0.5;
            let unregularised = quu - SMatrix::identity() * mu;
            // the backward pass factored `quu`, so one of the two is positive definite
            let chol = Cholesky::new(unregularised).or_else(|| Cholesky::new(quu));
            if let Some(chol) = chol {
                let sigma = chol.inverse() * s;
                let sigma = (sigma + sigma.transpose()) * 0.5;
                if let Some(f) = Cholesky::new(sigma) {
                    self.covariances[t] = sigma;
                    self.noise_factors[t] = f.l();
                }
            }
        }
    }

    /// The deterministic rollout of `u = u_t + alpha k_t + K_t (x - x_t)` through the real
    /// simulator into the trial buffers; its cost, or `None` if it left the finite numbers.
    fn trial<S, C, T>(
        &mut self,
        sim: &mut S,
        cost: &C,
        terminal: &T,
        x0: &SVector<f64, NX>,
        alpha: f64,
    ) -> Option<f64>
    where
        S: FnMut(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        self.trial_states[0] = *x0;
        for t in 0..self.horizon() {
            let x = self.trial_states[t];
            let u = self.controls[t]
                + self.lqr.feedforwards()[t] * alpha
                + self.lqr.gains()[t] * (x - self.states[t]);
            let next = sim(&x, &u);
            if !next.iter().all(|v| v.is_finite()) {
                return None;
            }
            self.trial_controls[t] = u;
            self.trial_states[t + 1] = next;
        }
        total_cost(cost, terminal, &self.trial_states, &self.trial_controls)
    }
}

/// `sum_t l(t, x_t, u_t) + lf(x_N)`, or `None` if not finite.
fn total_cost<C, T, const NX: usize, const NU: usize>(
    cost: &C,
    terminal: &T,
    states: &[SVector<f64, NX>],
    controls: &[SVector<f64, NU>],
) -> Option<f64>
where
    C: StageCost<NX, NU>,
    T: TerminalCost<NX>,
{
    let running: f64 = controls
        .iter()
        .zip(states)
        .enumerate()
        .map(|(t, (u, x))| cost.value(t, x, u))
        .sum();
    let total = running + terminal.value(&states[controls.len()]);
    total.is_finite().then_some(total)
}

/// A standard normal vector.
fn gaussian<const N: usize>(rng: &mut StdRng) -> SVector<f64, N> {
    SVector::from_fn(|_, _| StandardNormal.sample(rng))
}
