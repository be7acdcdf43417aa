//! The optimal-control problems the examples solve, defined in one place so that an example,
//! the test that checks its numbers and the benchmark that times it solve the same problem.
//! A definition says what the problem is (model, costs, bounds, start, first guess); the
//! example builds the solver, its options and the solve call itself, which is its lesson.

use costate::ddp::{
    AlOptions, DdpError, Method, MultiplierStart, Options, Problem, Solution, Solver, Storage,
    WarmStart,
};
use costate::hjb::policy_iteration::InputCost;
use costate::learn::{self, LearnedIlqr};
use costate::model::{Dynamics, SecondOrderDynamics, StageCost, TerminalCost};
use costate::mpc::{ClosedLoop, ConstrainedMpc, Mpc};
use costate::nalgebra::{SMatrix, SVector, vector};

use crate::models::cartpole::{self, Cartpole, Task};
use crate::models::chain7;
use crate::models::panda;
use crate::models::pendulum::{self, Pendulum, Task as PendulumTask};
use crate::models::quadrotor::{self, G as QUADROTOR_G, Quadrotor, Task as QuadrotorTask};
pub use crate::track::CartTrack;

/// A trajectory-optimisation problem as an example and the tests and benchmarks that pin its
/// numbers share it: the model, the costs, the control bounds, the start and the first
/// controls. It says what the problem is; an example builds the solver's [`Problem`] from its
/// fields and calls the solver itself, and a test calls [`Ocp::solve`].
#[derive(Debug, Clone)]
pub struct Ocp<M, C, T, const NX: usize, const NU: usize> {
    /// The dynamics.
    pub model: M,
    /// The stage cost.
    pub running: C,
    /// The terminal cost.
    pub terminal: T,
    /// Lower and upper control bounds, if any.
    pub bounds: Option<(SVector<f64, NU>, SVector<f64, NU>)>,
    /// The initial state.
    pub x0: SVector<f64, NX>,
    /// The first controls `u_0 .. u_{T-1}`, rolled out from `x0` (single shooting); there
    /// are as many as the horizon has steps.
    pub guess: Vec<SVector<f64, NU>>,
}

impl<M, C, T, const NX: usize, const NU: usize> Ocp<M, C, T, NX, NU> {
    /// The problem the solver sees, with the bounds if there are any.
    pub fn problem(&self) -> Problem<'_, M, C, T, NU> {
        let problem = Problem::new(&self.model, &self.running, &self.terminal);
        match self.bounds {
            Some((lower, upper)) => problem.with_bounds(lower, upper),
            None => problem,
        }
    }

    /// One solve by `method` from [`Ocp::x0`] and [`Ocp::guess`].
    pub fn solve<S: Storage>(
        &self,
        solver: &mut Solver<NX, NU, S>,
        method: Method,
        options: &Options,
    ) -> Result<Solution, DdpError>
    where
        M: SecondOrderDynamics<NX, NU>,
        C: StageCost<NX, NU>,
        T: TerminalCost<NX>,
    {
        let warm = WarmStart::Controls(&self.guess);
        solver.solve(method, &self.problem(), &self.x0, warm, options)
    }
}

/// The cart-pole swing-up of `examples/cartpole.rs`.
pub type CartpoleSwingUp = Ocp<Cartpole, cartpole::Running, cartpole::Terminal, 4, 1>;

/// The cart-pole swing-up: from hanging down at rest (`x0 = 0`) to the task's target (upright
/// at rest at the origin by default) over [`CARTPOLE_HORIZON`] knots, starting from zero force
/// (single shooting).
pub fn cartpole_swing_up(model: Cartpole, task: &Task) -> CartpoleSwingUp {
    Ocp {
        model,
        running: cartpole::Running::new(*task),
        terminal: cartpole::Terminal::new(*task),
        bounds: None,
        x0: SVector::zeros(),
        guess: vec![SVector::zeros(); CARTPOLE_HORIZON],
    }
}

/// Knots of the cart-pole swing-up: 4 s at the model's dt = 0.05.
pub const CARTPOLE_HORIZON: usize = 80;

/// The options of the learned-dynamics cart-pole swing-up: 160 sampled rollouts per
/// iteration (the fits have 6 coefficients per row; fewer samples leave the weakly excited
/// state directions noisier: 80 gave Jacobian errors of 2.3-3.4e-3 over five seeds, 160 gave 1.1-2.0e-3 over twelve), the
/// maximum-entropy covariance `Q_uu^-1` scaled by `1e-8` (a force spread of about 1e-4 N,
/// small against the dynamics' curvature, so the fits approach the Jacobians and the loop the
/// exact-derivative optimum), initial states spread by `1e-5` so that `A_0` is identified too.
/// Shared with the test that pins the example's numbers.
pub fn cartpole_learned_options() -> learn::Options {
    learn::Options {
        samples: 160,
        noise_scale: 1e-8,
        initial_control_std: 0.01,
        initial_state_std: 1e-5,
        max_iterations: 500,
        tolerance: 1e-9,
        ..learn::Options::default()
    }
}

/// The largest relative error `|[A_t B_t] - [F_x F_u]|_F / |[F_x F_u]|_F` over the steps of
/// the learned models against the model's exact Jacobians along the trajectory they were
/// fitted around.
pub fn learned_jacobian_error<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    solver: &LearnedIlqr<NX, NU>,
) -> f64 {
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    let along = solver.fitted_states().iter().zip(solver.fitted_controls());
    along
        .zip(solver.models())
        .map(|((x, u), m)| {
            model.linearize(x, u, &mut fx, &mut fu);
            m.jacobian_error(&fx, &fu)
        })
        .fold(0.0, f64::max)
}

/// Knots of the pendulum swing-up: 5 s at the model's dt = 0.02.
pub const PENDULUM_HORIZON: usize = 250;

/// The pendulum's torque limit (N m): under a third of what holding it horizontal takes (9.81 N m).
pub const PENDULUM_TORQUE_LIMIT: f64 = 3.0;

/// The torque-limited pendulum swing-up: from hanging down at rest to upright at rest over
/// [`PENDULUM_HORIZON`] knots with `|tau| <= PENDULUM_TORQUE_LIMIT`, starting from zero torque.
pub fn pendulum_swing_up(
    model: Pendulum,
    task: &PendulumTask,
) -> Ocp<Pendulum, pendulum::Running, pendulum::Terminal, 2, 1> {
    let limit = SVector::<f64, 1>::new(PENDULUM_TORQUE_LIMIT);
    Ocp {
        model,
        running: pendulum::Running::new(*task),
        terminal: pendulum::Terminal::new(*task),
        bounds: Some((-limit, limit)),
        x0: SVector::zeros(),
        guess: vec![SVector::zeros(); PENDULUM_HORIZON],
    }
}

/// Knots of the 7-link chain's reach: 1 s at the model's dt = 0.01.
pub const CHAIN7_HORIZON: usize = 100;

/// The 7-link chain's reach (`models::chain7`, its `Reach` task): from hanging straight down
/// at rest (`q_0 = -pi/2`, every other joint straight, an equilibrium at zero torque) to held
/// out horizontally at rest over [`CHAIN7_HORIZON`] knots, from zero torques.
pub fn chain7_reach() -> Ocp<chain7::Model, chain7::Running, chain7::Terminal, 14, 7> {
    let mut x0 = SVector::<f64, 14>::zeros();
    x0[0] = -std::f64::consts::FRAC_PI_2;
    Ocp {
        model: chain7::Model,
        running: chain7::Running::default(),
        terminal: chain7::Terminal::default(),
        bounds: None,
        x0,
        guess: vec![SVector::zeros(); CHAIN7_HORIZON],
    }
}

/// Knots of the Panda's reach: 1 s at the model's 10 ms.
pub const PANDA_HORIZON: usize = 100;

/// The Panda's reach (`panda::Reach`'s default pose) from rest in the reach's posture
/// (`panda::Reach::posture`, Franka's "ready" pose, the tool pointing down in front of the
/// base) in [`PANDA_HORIZON`] knots, each torque within the URDF's effort limits
/// (`panda::EFFORT_LIMIT`), starting from the gravity torques at the start (the controls that
/// hold it still).
pub fn panda_reach() -> Ocp<panda::Model, panda::Running, panda::Arrive, 14, 7> {
    let start = panda::State {
        q: panda::Reach::default().posture,
        v: [0.0; 7],
    };
    let hold = SVector::<f64, 7>::from(panda::gravity_torque(&start));
    let limit = SVector::<f64, 7>::from(panda::EFFORT_LIMIT);
    Ocp {
        model: panda::Model::default(),
        running: panda::Running::default(),
        terminal: panda::Arrive::default(),
        bounds: Some((-limit, limit)),
        x0: start.to_vector(),
        guess: vec![hold; PANDA_HORIZON],
    }
}

/// Knots of Crocoddyl's arm benchmark (`benchmark/factory/arm.hpp`): 100 steps of 10 ms.
#[cfg(feature = "talos")]
pub const TALOS_HORIZON: usize = 100;

/// The start of the TALOS arm benchmark: example-robot-data 6.0.0's SRDF `half_sitting` for
/// the left arm's joints (`JOINTS` order), at rest. Crocoddyl's benchmark starts from the SRDF's
/// `arm_up`, which that SRDF no longer has.
#[cfg(feature = "talos")]
pub const TALOS_HALF_SITTING: [f64; 7] = [0.173046, -0.0002, -0.525366, 0.0, 0.0, 0.1, 0.0];

/// Crocoddyl's arm benchmark on talos_left_arm (`models::talos_arm`: `gripper_left_joint` to
/// `SE3(identity, (0, 0, 0.4))`) from rest in [`TALOS_HALF_SITTING`], over [`TALOS_HORIZON`]
/// knots, unbounded, the costs' Hessians Gauss-Newton's (Crocoddyl's); the first controls are the benchmark's quasi-static ones, the gravity
/// torques at the start (which hold it: the rollout stays at `x0`, the benchmark's `xs`).
#[cfg(feature = "talos")]
pub fn talos_arm() -> Ocp<
    crate::models::talos_arm::Model,
    costate::ddp::GaussNewton<crate::models::talos_arm::Running, 27>,
    costate::ddp::GaussNewton<crate::models::talos_arm::Arrive, 6>,
    14,
    7,
> {
    use crate::models::talos_arm;
    use costate::ddp::GaussNewton;
    let start = talos_arm::State {
        q: TALOS_HALF_SITTING,
        v: [0.0; 7],
    };
    let hold = SVector::<f64, 7>::from(talos_arm::gravity_torque(&start));
    Ocp {
        model: talos_arm::Model::default(),
        running: GaussNewton::new(talos_arm::Running::default()),
        terminal: GaussNewton::new(talos_arm::Arrive::default()),
        bounds: None,
        x0: start.to_vector(),
        guess: vec![hold; TALOS_HORIZON],
    }
}

/// Knots of the quadrotor's flight: 1.4 s at the model's dt = 0.02, short enough that the
/// optimal flight saturates the rotors.
pub const QUADROTOR_HORIZON: usize = 70;

/// The least thrust a rotor gives (N): it spins one way only.
pub const QUADROTOR_MIN_THRUST: f64 = 0.0;

/// The most thrust a rotor gives (N): 1.3 times what hovering takes, so the climb and the
/// sideways acceleration compete for the margin.
pub const QUADROTOR_MAX_THRUST: f64 = 3.1;

/// The planar quadrotor from hovering at the origin to the task's target (hovering at `(2, 1)`
/// by default) in [`QUADROTOR_HORIZON`] knots, each thrust within
/// `[QUADROTOR_MIN_THRUST, QUADROTOR_MAX_THRUST]`, starting from the hover thrust `m g / 2`.
pub fn quadrotor_flight(
    model: Quadrotor,
    task: &QuadrotorTask,
) -> Ocp<Quadrotor, quadrotor::Running, quadrotor::Terminal, 6, 2> {
    let hover = 0.5 * model.m * QUADROTOR_G;
    Ocp {
        model,
        running: quadrotor::Running::new(*task),
        terminal: quadrotor::Terminal::new(*task),
        bounds: Some((
            SVector::repeat(QUADROTOR_MIN_THRUST),
            SVector::repeat(QUADROTOR_MAX_THRUST),
        )),
        x0: SVector::zeros(),
        guess: vec![SVector::repeat(hover); QUADROTOR_HORIZON],
    }
}

/// The samples of the HJB policy iteration on the Vamvoudakis-Lewis system: an 11 x 11 grid
/// on `[-1, 1]^2`.
pub fn hjb_samples() -> Vec<SVector<f64, 2>> {
    (0..11)
        .flat_map(|i| (0..11).map(move |j| vector![-1.0 + 0.2 * i as f64, -1.0 + 0.2 * j as f64]))
        .collect()
}

/// The input cost of the HJB problem: `R = 1`.
pub const HJB_INPUT_COST: InputCost<1> = InputCost::Quadratic(SMatrix::<f64, 1, 1>::new(1.0));

/// The admissible policy HJB policy iteration starts from on the Vamvoudakis-Lewis system
/// (`models::vamvoudakis_lewis`): `u0 = -2 x2`. From it, over [`hjb_samples`] with the monomial
/// basis, the exact weights are `(1/2, 0, 1, 0, ..., 0)` (`V* = x1^2 / 2 + x2^2`).
pub fn hjb_initial_policy(x: &SVector<f64, 2>) -> SVector<f64, 1> {
    vector![-2.0 * x[1]]
}

/// The MPC horizon of the cart-pole (2 s).
pub const MPC_HORIZON: usize = 40;

/// Closed-loop steps of the cart-pole MPC run (8 s).
pub const MPC_STEPS: usize = 160;

/// The plant the cart-pole MPC controls: the model with a pole 20 % heavier.
pub fn cartpole_mpc_plant() -> Cartpole {
    let model = Cartpole::default();
    Cartpole {
        mp: 1.2 * model.mp,
        ..model
    }
}

/// The weights of the cart-pole MPC: upright at rest at the origin.
pub fn cartpole_mpc_task() -> Task {
    Task {
        q: [1.0, 10.0, 0.1, 0.1],
        qf: [10.0, 100.0, 1.0, 1.0],
        r: 0.01,
        ..Task::default()
    }
}

/// The cart-pole MPC scenario of `examples/mpc_cartpole.rs` and `examples/mpc_cartpole_track.rs`:
/// hold the pole upright at the origin from a 0.2 rad tilt at rest, against
/// [`cartpole_mpc_plant`] and two pushes (the pole's rate jumps by 1 rad/s at step 40, 2 s,
/// the cart's velocity by -1 m/s at step 100, 5 s). The first solve starts from sitting
/// upright (multiple shooting), not from the rollout of zero force, which falls over first.
#[derive(Debug, Clone)]
pub struct CartpoleMpc {
    /// The controller's model.
    pub model: Cartpole,
    /// The plant it controls.
    pub plant: Cartpole,
    /// The stage cost ([`cartpole_mpc_task`]).
    pub running: cartpole::Running,
    /// The terminal cost.
    pub terminal: cartpole::Terminal,
    /// The plant's start.
    pub x0: SVector<f64, 4>,
    /// The first solve's states: upright at rest, [`MPC_HORIZON`]` + 1` of them.
    pub upright: Vec<SVector<f64, 4>>,
    /// The first solve's controls: zero force, [`MPC_HORIZON`] of them.
    pub zero_force: Vec<SVector<f64, 1>>,
}

impl Default for CartpoleMpc {
    fn default() -> Self {
        let task = cartpole_mpc_task();
        Self {
            model: Cartpole::default(),
            plant: cartpole_mpc_plant(),
            running: cartpole::Running::new(task),
            terminal: cartpole::Terminal::new(task),
            x0: vector![0.0, std::f64::consts::PI - 0.2, 0.0, 0.0],
            upright: vec![SVector::from(task.target); MPC_HORIZON + 1],
            zero_force: vec![SVector::zeros(); MPC_HORIZON],
        }
    }
}

impl CartpoleMpc {
    /// The plant's step `k`: the plant's dynamics, then the push of that step, if any.
    pub fn plant_step(
        &self,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 1>,
        k: usize,
    ) -> SVector<f64, 4> {
        let push = match k {
            40 => vector![0.0, 0.0, 0.0, 1.0],
            100 => vector![0.0, 0.0, -1.0, 0.0],
            _ => SVector::zeros(),
        };
        self.plant.step(x, u) + push
    }

    /// The closed loop of `mpc_cartpole` for `steps` steps by `method` (horizon
    /// [`MPC_HORIZON`], at most 5 iterations per step).
    pub fn run(&self, method: Method, steps: usize) -> Result<ClosedLoop<4, 1>, DdpError> {
        let problem = Problem::new(&self.model, &self.running, &self.terminal);
        let options = Options {
            max_iterations: 5,
            ..Options::default()
        };
        let mut mpc = Mpc::<4, 1>::new(MPC_HORIZON, method, options)
            .with_initial_trajectory(&self.upright, &self.zero_force)?;
        mpc.closed_loop(&problem, &self.x0, steps, |x, u, k| {
            self.plant_step(x, u, k)
        })
    }

    /// The closed loop of `mpc_cartpole_track`: [`CartpoleMpc::run`] on a cart track of
    /// half-length `p_max` ([`CartTrack`], stage and terminal rows) by [`ConstrainedMpc`];
    /// `options` (see [`cartpole_mpc_track_options`]) say how each step's multipliers start.
    pub fn run_on_track(
        &self,
        method: Method,
        steps: usize,
        p_max: f64,
        options: AlOptions,
    ) -> Result<ClosedLoop<4, 1>, DdpError> {
        let track = CartTrack { p_max };
        let problem = Problem::new(&self.model, &self.running, &self.terminal)
            .with_constraints(&track, &track);
        let mut mpc = ConstrainedMpc::<4, 1, 2, 2>::new(MPC_HORIZON, method, options);
        mpc.set_initial_trajectory(&self.upright, &self.zero_force)?;
        mpc.closed_loop(&problem, &self.x0, steps, |x, u, k| {
            self.plant_step(x, u, k)
        })
    }
}

/// The cart-track limit of `mpc_cartpole_track` (m): the unconstrained run of
/// [`CartpoleMpc::run`] drives the cart to 0.46 m from the origin after the second push.
pub const TRACK_LIMIT: f64 = 0.3;

/// The options of every step of `mpc_cartpole_track`: at most 5 inner iterations per inner
/// solve and 8 outer iterations per step (a bounded step; with 4 the plant overran the track
/// by 0.07 m from cold multipliers), the track met to 1e-4 m in the prediction, the
/// multipliers started as `multipliers` says. Shared with its test and benchmark.
pub fn cartpole_mpc_track_options(multipliers: MultiplierStart) -> AlOptions {
    AlOptions {
        inner: Options {
            max_iterations: 5,
            ..Options::default()
        },
        constraint_tolerance: 1e-4,
        max_outer_iterations: 8,
        multipliers,
        ..AlOptions::default()
    }
}

/// The cart-pole's upright equilibrium (at rest at the origin, pole up).
pub const UPRIGHT: [f64; 4] = [0.0, std::f64::consts::PI, 0.0, 0.0];

/// The weights of the infinite-horizon LQR design at the cart-pole's upright equilibrium
/// (`examples/cartpole_lqr.rs`, seed 001's sign `u = K (x - x*)`): `Q = diag(1, 10, 0.1, 0.1)`
/// and `R = 0.01` per step.
pub fn cartpole_upright_weights() -> (SMatrix<f64, 4, 4>, SMatrix<f64, 1, 1>) {
    let q = SMatrix::<f64, 4, 4>::from_diagonal(&vector![1.0, 10.0, 0.1, 0.1]);
    (q, SMatrix::<f64, 1, 1>::new(0.01))
}

/// Seed 000's five-state staged graph (states A..E = 0..4) as a deterministic
/// [`costate::dp::TransitionTable`], with the terminal values `V_N` (the node rewards).
///
/// Each state may stay (edge reward 0) or traverse an edge to a neighbour; an action's reward
/// is the current node's reward plus the traversed edge's. Node rewards: A 0, B 0, C 0, D 100,
/// E 0. Edges ([`SEED_GRAPH_EDGES`]) as read off the lecture's tables (every entry there is a
/// backup over them). Actions per state: stay first, then the neighbours in alphabetical order.
pub fn seed_graph() -> Result<(costate::dp::TransitionTable, Vec<f64>), costate::dp::DpError> {
    let mut b = costate::dp::TableBuilder::new(5);
    for s in 0..5 {
        b.action(s, SEED_GRAPH_NODES[s], [(s, 1.0)])?;
        for (t, r) in seed_graph_neighbours(s) {
            b.action(s, SEED_GRAPH_NODES[s] + r, [(t, 1.0)])?;
        }
    }
    Ok((b.build()?, SEED_GRAPH_NODES.to_vec()))
}

/// The neighbours of `s` in seed 000's graph with the edge rewards, in index order.
pub fn seed_graph_neighbours(s: usize) -> Vec<(usize, f64)> {
    let mut n: Vec<(usize, f64)> = SEED_GRAPH_EDGES
        .iter()
        .filter_map(|&(i, j, r)| {
            if i == s {
                Some((j, r))
            } else if j == s {
                Some((i, r))
            } else {
                None
            }
        })
        .collect();
    n.sort_by_key(|e| e.0);
    n
}

/// Node rewards of seed 000's graph, A..E.
pub const SEED_GRAPH_NODES: [f64; 5] = [0.0, 0.0, 0.0, 100.0, 0.0];

/// Edges of seed 000's graph `(i, j, reward)`: A-D -35, B-C -15, B-E -5, C-D -5, D-E -10.
pub const SEED_GRAPH_EDGES: [(usize, usize, f64); 5] = [
    (0, 3, -35.0),
    (1, 2, -15.0),
    (1, 4, -5.0),
    (2, 3, -5.0),
    (3, 4, -10.0),
];

/// Seed 000's tables at stages N-3, N-2, N-1 (values; policy as the target state), A..E. The
/// extracted slide shows 165 for A at N-3 under policy D, which its own backup contradicts
/// (`-35 + V_{N-2}(D) = -35 + 300 = 265`, and staying gives only 165 under policy "stay"):
/// an extraction error, corrected here to 265.
pub const SEED_GRAPH_TABLE: [([f64; 5], [usize; 5]); 3] = [
    ([265.0, 185.0, 295.0, 400.0, 290.0], [3, 4, 3, 3, 3]),
    ([165.0, 85.0, 195.0, 300.0, 190.0], [3, 4, 3, 3, 3]),
    ([65.0, 0.0, 95.0, 200.0, 90.0], [3, 1, 3, 3, 3]),
];

/// Seed 004's gridworld: cells `(x, y)`, `x = 1..3`, `y = 1..2`, as states `(y-1) * 3 + (x-1)`.
pub fn seed_cell(x: usize, y: usize) -> usize {
    (y - 1) * 3 + (x - 1)
}

/// Seed 004's actions: up, right, down, left, exit.
pub const SEED_ACTIONS: [&str; 5] = ["up", "right", "down", "left", "exit"];

/// Seed 004's three recorded episodes (rewards 0 except the exit from (3,1), +10, which ends
/// the episode).
pub fn seed_episodes() -> Vec<Vec<costate::dp::Transition>> {
    use costate::dp::Transition;
    let (up, right, exit) = (0, 1, 4);
    let mv = |from: (usize, usize), action, to: (usize, usize)| Transition {
        state: seed_cell(from.0, from.1),
        action,
        reward: 0.0,
        next: Some(seed_cell(to.0, to.1)),
    };
    let out = Transition {
        state: seed_cell(3, 1),
        action: exit,
        reward: 10.0,
        next: None,
    };
    vec![
        vec![mv((1, 1), right, (2, 1)), mv((2, 1), right, (3, 1)), out],
        vec![
            mv((1, 1), right, (1, 2)),
            mv((1, 2), right, (2, 2)),
            mv((2, 2), right, (2, 1)),
            mv((2, 1), right, (3, 1)),
            out,
        ],
        vec![
            mv((1, 1), right, (2, 1)),
            mv((2, 1), right, (2, 2)),
            mv((2, 2), right, (3, 2)),
            mv((3, 2), up, (3, 1)),
            out,
        ],
    ]
}
