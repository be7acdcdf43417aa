//! Tabular Q-learning: the temporal-difference update of seed 004,
//!
//! ```text
//! sample  = R(s, a, s') + discount * max_a' Q(s', a')        (just R when s' is terminal)
//! Q(s, a) <- (1 - alpha) Q(s, a) + alpha * sample
//! ```
//!
//! applied to recorded episodes ([`QTable::learn_episode`]) or online, with epsilon-greedy
//! exploration, to episodes drawn from a [`Simulator`] ([`q_learning`]). `Q` starts at zero;
//! the maximum runs over every action of `s'` (unvisited ones count as zero).
//!
//! # Seed 004's worked values
//!
//! The seed's TD example (discount 0.1, alpha 0.5, three recorded episodes on a gridworld whose
//! exit pays +10) gives `Q((1,1), right) = 0.1` after episode 1 and
//! `(1 - 0.5) * 0.1 + 0.5 * 0.001 = 0.0505` after episode 2. Those numbers come from
//! - the update order [`UpdateOrder::Backward`]: each episode's transitions from the last
//!   (the exit) to the first, so a reward reaches the start within the same episode
//!   (`Q(exit) = 10`, then `Q((2,1), right) = 0.1 * 10 = 1`, then `Q((1,1), right) = 0.1 * 1`);
//! - the initialisation [`LearningRate::FirstSampleThenConstant`]: the first update of a pair
//!   takes the sample itself (alpha = 1), later ones average with alpha (episode 2:
//!   `0.5 * 0.1 + 0.5 * 0.1 * 0.01`, the 0.01 being `Q((1,2), right)` set by its first sample).
//!
//! Textbook one-step TD(0) / Q-learning instead updates in the order experienced
//! ([`UpdateOrder::Forward`]) with [`LearningRate::Constant`] from `Q = 0`: the exit reward
//! then moves back one state per episode, so `Q((1,1), right)` stays 0 after episodes 1 and 2
//! and is `0.5 * 0.1 * 0.25 = 0.0125` after episode 3 (the `gridworld_q` example prints both).
//! For online learning the updates are necessarily forward; convergence to `Q*` needs every
//! pair visited infinitely often and step sizes with `sum alpha = inf`, `sum alpha^2 < inf`,
//! as [`LearningRate::Visits`] provides.

use rand::{Rng, RngExt};

use super::table::{Probability, TransitionTable};
use super::{Buffer, Count, DpError, Empty, Index, Payoff, Setting};

/// One recorded step: `(state, action)` gave `reward` and led to `next` (`None`: the episode
/// ended, no value follows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The state the action was taken in.
    pub state: usize,
    /// The action.
    pub action: usize,
    /// The reward received.
    pub reward: f64,
    /// The next state, or `None` when the episode terminated.
    pub next: Option<usize>,
}

/// The step size `alpha` of the `n`-th update of a (state, action) pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LearningRate {
    /// `alpha` for every update, `0 < alpha <= 1`.
    Constant(f64),
    /// `1` for a pair's first update (`Q` takes the sample), then `alpha`: seed 004's rule.
    FirstSampleThenConstant(f64),
    /// `1 / n^power` with `0.5 < power <= 1` (`power = 1` is the running mean): the
    /// Robbins-Monro conditions under which Q-learning converges.
    Visits {
        /// The exponent.
        power: f64,
    },
}

impl LearningRate {
    fn check(&self) -> Result<(), DpError> {
        match *self {
            Self::Constant(a) | Self::FirstSampleThenConstant(a) if !(a > 0.0 && a <= 1.0) => {
                Err(DpError::InvalidOption {
                    option: Setting::LearningRate,
                    requirement: "must be in (0, 1]",
                })
            }
            Self::Visits { power } if !(power > 0.5 && power <= 1.0) => {
                Err(DpError::InvalidOption {
                    option: Setting::LearningRatePower,
                    requirement: "must be in (0.5, 1]",
                })
            }
            _ => Ok(()),
        }
    }

    /// The step of the `n`-th update (`n >= 1`).
    fn alpha(&self, n: u32) -> f64 {
        match *self {
            Self::Constant(a) => a,
            Self::FirstSampleThenConstant(a) => {
                if n <= 1 {
                    1.0
                } else {
                    a
                }
            }
            Self::Visits { power } => f64::from(n).powf(-power),
        }
    }
}

/// The order in which [`QTable::learn_episode`] applies an episode's updates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpdateOrder {
    /// As experienced (online TD).
    Forward,
    /// Last transition first, so a reward propagates to the start within one episode.
    Backward,
}

/// A table of `Q(s, a)` for `n_states x n_actions` pairs (row-major), with visit counts.
#[derive(Debug, Clone, PartialEq)]
pub struct QTable {
    n_actions: usize,
    q: Vec<f64>,
    visits: Vec<u32>,
}

impl QTable {
    /// A zero table.
    pub fn new(n_states: usize, n_actions: usize) -> Result<Self, DpError> {
        if n_states == 0 || n_actions == 0 {
            return Err(DpError::Empty {
                what: Empty::QTable {
                    states: n_states,
                    actions: n_actions,
                },
            });
        }
        let len = n_states.checked_mul(n_actions).ok_or(DpError::TooLarge {
            what: Count::QTable,
        })?;
        Ok(Self {
            n_actions,
            q: vec![0.0; len],
            visits: vec![0; len],
        })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.q.len() / self.n_actions
    }

    /// Number of actions per state.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn index(&self, state: usize, action: usize) -> Result<usize, DpError> {
        if state >= self.n_states() {
            return Err(DpError::BadIndex {
                what: Index::State,
                index: state,
                len: self.n_states(),
            });
        }
        if action >= self.n_actions {
            return Err(DpError::BadIndex {
                what: Index::Action,
                index: action,
                len: self.n_actions,
            });
        }
        Ok(state * self.n_actions + action)
    }

    /// `Q(state, action)`.
    pub fn value(&self, state: usize, action: usize) -> Result<f64, DpError> {
        Ok(self.q[self.index(state, action)?])
    }

    /// How many updates `(state, action)` has had.
    pub fn visits(&self, state: usize, action: usize) -> Result<u32, DpError> {
        Ok(self.visits[self.index(state, action)?])
    }

    /// The whole table, row-major (`q[s * n_actions + a]`).
    pub fn as_slice(&self) -> &[f64] {
        &self.q
    }

    /// The row of `state` (panics if `state >= n_states()`).
    fn row(&self, state: usize) -> &[f64] {
        &self.q[state * self.n_actions..(state + 1) * self.n_actions]
    }

    /// `max_a Q(state, a)` and the lowest maximising action (panics if out of range).
    fn best(&self, state: usize) -> (f64, usize) {
        let row = self.row(state);
        let mut arg = 0;
        for (a, &q) in row.iter().enumerate() {
            if q > row[arg] {
                arg = a;
            }
        }
        (row[arg], arg)
    }

    /// The greedy action of `state` (the lowest index among ties).
    pub fn greedy_action(&self, state: usize) -> Result<usize, DpError> {
        self.index(state, 0)?;
        Ok(self.best(state).1)
    }

    /// `V(s) = max_a Q(s, a)` for every state, into `out`.
    pub fn state_values(&self, out: &mut [f64]) -> Result<(), DpError> {
        if out.len() != self.n_states() {
            return Err(DpError::LengthMismatch {
                what: Buffer::StateValues,
                len: out.len(),
                expected: self.n_states(),
            });
        }
        for (s, o) in out.iter_mut().enumerate() {
            *o = self.best(s).0;
        }
        Ok(())
    }

    /// One TD update (see the [module docs](self)); returns the new `Q(s, a)`.
    pub fn update(
        &mut self,
        t: &Transition,
        discount: f64,
        rate: LearningRate,
    ) -> Result<f64, DpError> {
        super::sweep::check_discount(discount, false)?;
        rate.check()?;
        self.update_checked(t, discount, rate)
    }

    fn update_checked(
        &mut self,
        t: &Transition,
        discount: f64,
        rate: LearningRate,
    ) -> Result<f64, DpError> {
        let k = self.index(t.state, t.action)?;
        if !t.reward.is_finite() {
            return Err(DpError::NonFiniteReward {
                what: Payoff::Reward,
                state: t.state,
                action: t.action,
                value: t.reward,
            });
        }
        let future = match t.next {
            Some(next) => {
                self.index(next, 0).map_err(|_| DpError::BadIndex {
                    what: Index::NextState,
                    index: next,
                    len: self.n_states(),
                })?;
                self.best(next).0
            }
            None => 0.0,
        };
        let sample = t.reward + discount * future;
        self.visits[k] = self.visits[k].saturating_add(1);
        let alpha = rate.alpha(self.visits[k]);
        self.q[k] = (1.0 - alpha) * self.q[k] + alpha * sample;
        Ok(self.q[k])
    }

    /// The updates of one recorded episode, in `order`.
    pub fn learn_episode(
        &mut self,
        episode: &[Transition],
        discount: f64,
        rate: LearningRate,
        order: UpdateOrder,
    ) -> Result<(), DpError> {
        super::sweep::check_discount(discount, false)?;
        rate.check()?;
        match order {
            UpdateOrder::Forward => {
                for t in episode {
                    self.update_checked(t, discount, rate)?;
                }
            }
            UpdateOrder::Backward => {
                for t in episode.iter().rev() {
                    self.update_checked(t, discount, rate)?;
                }
            }
        }
        Ok(())
    }
}

/// What happened after one action in a [`Simulator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The reward received.
    pub reward: f64,
    /// The next state, or `None` when the episode terminated.
    pub next: Option<usize>,
}

/// A black-box environment Q-learning samples episodes from.
pub trait Simulator {
    /// The state an episode starts in.
    fn start<R: Rng + ?Sized>(&mut self, rng: &mut R) -> usize;
    /// Takes `action` in `state`.
    fn step<R: Rng + ?Sized>(&mut self, state: usize, action: usize, rng: &mut R) -> Outcome;
}

/// A [`Simulator`] that samples a [`TransitionTable`]: episodes start in a uniformly drawn
/// state, each step receives the row's expected reward and draws the successor from the row's
/// probabilities; episodes never terminate (they end after
/// [`QLearningOptions::max_steps`]). Q-learning on it converges to the table's `Q*`.
#[derive(Debug, Clone, Copy)]
pub struct TableSimulator<'a, P: Probability> {
    table: &'a TransitionTable<P>,
}

impl<'a, P: Probability> TableSimulator<'a, P> {
    /// A simulator of `table`, whose states must all have the same number of actions (the
    /// shape of a [`QTable`]); returns that number too.
    pub fn new(table: &'a TransitionTable<P>) -> Result<(Self, usize), DpError> {
        let na = table.n_actions(0);
        if let Some(s) = (0..table.n_states()).find(|&s| table.n_actions(s) != na) {
            return Err(DpError::UnequalActions {
                state: s,
                actions: table.n_actions(s),
                expected: na,
            });
        }
        Ok((Self { table }, na))
    }
}

impl<P: Probability> Simulator for TableSimulator<'_, P> {
    fn start<R: Rng + ?Sized>(&mut self, rng: &mut R) -> usize {
        rng.random_range(0..self.table.n_states())
    }

    fn step<R: Rng + ?Sized>(&mut self, state: usize, action: usize, rng: &mut R) -> Outcome {
        // out-of-range actions are caught by q_learning before the call; a direct caller gets
        // the reward NaN and no successor, which q_learning would report
        let Ok((reward, row)) = self.table.row(state, action) else {
            return Outcome {
                reward: f64::NAN,
                next: None,
            };
        };
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut next = row[row.len() - 1].state;
        for e in row {
            acc += e.probability.to_f64();
            if u < acc {
                next = e.state;
                break;
            }
        }
        Outcome {
            reward,
            next: Some(next as usize),
        }
    }
}

/// Options of [`q_learning`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QLearningOptions {
    /// Discount in `[0, 1]`. Default `0.9`.
    pub discount: f64,
    /// Step sizes. Default `Visits { power: 0.8 }`.
    pub learning_rate: LearningRate,
    /// Probability of a uniformly random action instead of the greedy one, in `[0, 1]`.
    /// Default `0.1`.
    pub epsilon: f64,
    /// Episodes to run. Default `1_000`.
    pub episodes: usize,
    /// Steps after which an episode that has not terminated is cut off. Default `100`.
    pub max_steps: usize,
}

impl Default for QLearningOptions {
    fn default() -> Self {
        Self {
            discount: 0.9,
            learning_rate: LearningRate::Visits { power: 0.8 },
            epsilon: 0.1,
            episodes: 1_000,
            max_steps: 100,
        }
    }
}

/// What [`q_learning`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QLearningReport {
    /// Episodes run.
    pub episodes: usize,
    /// Updates made (steps taken).
    pub steps: usize,
    /// Episodes that reached a terminal state (the others were cut off at `max_steps`).
    pub terminated: usize,
}

/// Online Q-learning: `options.episodes` episodes from `simulator`, epsilon-greedy in `q`,
/// one TD update per step in the order experienced. A reward that is not finite or a state
/// out of the table's range from the simulator is an error.
pub fn q_learning<S: Simulator, R: Rng + ?Sized>(
    simulator: &mut S,
    q: &mut QTable,
    options: &QLearningOptions,
    rng: &mut R,
) -> Result<QLearningReport, DpError> {
    super::sweep::check_discount(options.discount, false)?;
    options.learning_rate.check()?;
    if !(0.0..=1.0).contains(&options.epsilon) {
        return Err(DpError::InvalidOption {
            option: Setting::Epsilon,
            requirement: "must be in [0, 1]",
        });
    }
    let mut report = QLearningReport {
        episodes: 0,
        steps: 0,
        terminated: 0,
    };
    let na = q.n_actions();
    for _ in 0..options.episodes {
        let mut s = simulator.start(rng);
        q.index(s, 0).map_err(|_| DpError::BadIndex {
            what: Index::StartState,
            index: s,
            len: q.n_states(),
        })?;
        for _ in 0..options.max_steps {
            let a = if rng.random::<f64>() < options.epsilon {
                rng.random_range(0..na)
            } else {
                q.best(s).1
            };
            let o = simulator.step(s, a, rng);
            let t = Transition {
                state: s,
                action: a,
                reward: o.reward,
                next: o.next,
            };
            q.update_checked(&t, options.discount, options.learning_rate)?;
            report.steps += 1;
            match o.next {
                Some(next) => s = next,
                None => {
                    report.terminated += 1;
                    break;
                }
            }
        }
        report.episodes += 1;
    }
    Ok(report)
}
