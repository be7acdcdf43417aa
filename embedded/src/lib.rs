//! costate embedded: iLQR / DDP MPC without `std` and without `alloc`.
//!
//! This crate is `#![no_std]` and depends on costate with `default-features = false`: the
//! cart-pole model is declared with `#[costate::model]` (the same file as the examples',
//! `examples/src/models/cartpole.rs`, whose generated kernels then call libm), and the
//! controller is a [`Controller`], an [`Mpc`] on [`Fixed`] storage: horizon and sizes are
//! const generics and the whole workspace is one plain value ([`WORKSPACE_BYTES`] bytes) that
//! the caller owns: here, `main`'s stack frame.
//!
//! [`prepare`] sets the first guess and [`run`] is the scenario the binary (`src/main.rs`, feature `bare-main`) executes: from a
//! 0.2 rad tilt, one MPC step from the upright guess, the plant (its pole 20 % heavier than
//! the model's, as in the `mpc_cartpole` example) moves, and one warm-started step from the
//! shifted solution. The binary checks both controls against [`EXPECTED_CONTROLS`], which the
//! tests here check against the same scenario on the heap workspace of the `std` build.
//! It then runs one step of a [`ConstrainedController`] (the augmented Lagrangian around DDP,
//! [`ConstrainedMpc`] on [`Fixed`] storage) on the cart track of the `mpc_cartpole_track`
//! example from a state whose unconstrained prediction leaves the track
//! ([`run_constrained`]), checked against [`EXPECTED_CONSTRAINED_CONTROL`] the same way.
//! Last, a robot declared from its URDF (the tests' `robot_slider`: a revolute, a prismatic and
//! a fixed joint): [`run_robot`] steps it, linearises the step and takes its lambda-Hessian, and
//! runs one DDP MPC step of a [`RobotController`], checked against [`EXPECTED_ROBOT`]. The
//! controllers live in consecutive frames: the peak stack went from 42 KiB (massif
//! 38,400 B) with the unconstrained controller alone to 47 KiB (41,376 B) with both
//! (`embedded/stack.sh`); the robot's controller (a 20,144 B workspace, smaller than the
//! others) in a third frame leaves it there (44-49 KiB over three bisections, massif
//! 41,280 B).
//!
//! Build and run without std (a separate build: inside the workspace's own test run costate
//! has `std` from the other members):
//!
//! ```text
//! cargo build -p costate-embedded --features bare-main --profile embedded
//! target/embedded/costate-embedded     # exit status 0: both controls as expected
//! bash embedded/stack.sh               # its peak stack (ulimit -s bisection, massif)
//! ```
#![cfg_attr(not(test), no_std)]

use costate::ddp::{AlOptions, AlSolution, DdpError, Fixed, Method, Options, Storage};
use costate::model::Dynamics;
use costate::mpc::{ConstrainedMpc, Mpc, MpcStep};
use costate::nalgebra::SVector;

include!("../../examples/src/models/cartpole.rs");
// A control-affine system and basis for `hjb` (a feature on std): without it the macro's `hjb` trait
// implementations drop out (`costate::__hjb_only!`) and its kernels still build.
include!("../../examples/src/models/vamvoudakis_lewis.rs");
// The cart-track constraint of the examples' `mpc_cartpole_track`.
include!("../../examples/src/track.rs");
// A robot declared from its URDF (the tests' small `slider.urdf`, its path relative to a crate
// one level below the workspace, as this one is): the robot form's expansion (frames, the
// rigid-body kernels, the plain twins) builds without std too.
include!("../../tests/src/models/robot_slider.rs");

use cartpole::{Cartpole, Running, Task, Terminal};
use track::CartTrack;

/// Knots of the horizon: 40 controls of 0.05 s (2 s), as the `mpc_cartpole` example.
pub const KNOTS: usize = 41;

/// The controller: DDP MPC on the cart-pole in a fixed-size workspace (no allocation).
pub type Controller = Mpc<4, 1, Fixed<KNOTS>>;

/// The size of a [`Controller`] (the solver's per-knot buffers and the warm start), bytes.
pub const WORKSPACE_BYTES: usize = core::mem::size_of::<Controller>();

/// The controls of [`run`]'s two steps (N), from the `std` build's heap workspace (the tests
/// check them against it); the binary accepts a relative difference of [`TOLERANCE`] (its
/// model kernels call libm, the `std` build's f64's methods; they agree to 1e-14).
pub const EXPECTED_CONTROLS: [f64; 2] = [11.020026342083073, 4.758973904294612];

/// The relative difference [`EXPECTED_CONTROLS`] allows.
pub const TOLERANCE: f64 = 1e-12;

/// The task: upright at rest at the origin, the weights of the `mpc_cartpole` example.
pub fn task() -> Task {
    Task {
        q: [1.0, 10.0, 0.1, 0.1],
        qf: [10.0, 100.0, 1.0, 1.0],
        r: 0.01,
        ..Task::default()
    }
}

/// Real-time iteration: at most 5 DDP iterations per step.
pub fn options() -> Options {
    Options {
        max_iterations: 5,
        ..Options::default()
    }
}

/// Sets the controller's first guess: sitting upright (multiple shooting) rather than the
/// rollout of zero force, which falls over first.
pub fn prepare<S: Storage>(mpc: &mut Mpc<4, 1, S>) -> Result<(), DdpError> {
    let target = SVector::<f64, 4>::from(task().target);
    let upright = [target; KNOTS];
    mpc.set_initial_trajectory(&upright, &[SVector::zeros(); KNOTS - 1])
}

/// The fixed-size controller of the binary (prepare it before [`run`]).
pub fn controller() -> Controller {
    Controller::fixed(Method::Ddp, options())
}

/// The scenario: MPC steps from a 0.2 rad tilt, then, after the plant (pole 20 % heavier)
/// applied the first control, the warm-started step from the shifted solution.
pub fn run<S: Storage>(mpc: &mut Mpc<4, 1, S>) -> Result<[MpcStep<4, 1>; 2], DdpError> {
    let model = Cartpole::default();
    let plant = Cartpole {
        mp: 1.2 * model.mp,
        ..model
    };
    let (running, terminal) = (Running::new(task()), Terminal::new(task()));
    let problem = costate::ddp::Problem::new(&model, &running, &terminal);
    let x0 = SVector::<f64, 4>::new(0.0, core::f64::consts::PI - 0.2, 0.0, 0.0);
    let first = mpc.step(&problem, &x0)?;
    let x1 = plant.step(&x0, &first.control);
    let second = mpc.step(&problem, &x1)?;
    Ok([first, second])
}

/// Whether the controls of `steps` are [`EXPECTED_CONTROLS`] within [`TOLERANCE`].
pub fn as_expected(steps: &[MpcStep<4, 1>; 2]) -> bool {
    steps.iter().zip(EXPECTED_CONTROLS).all(|(s, expected)| {
        let u = s.control[0];
        u.is_finite() && (u - expected).abs() <= TOLERANCE * expected.abs().max(1.0)
    })
}

/// The constrained controller: [`Controller`]'s MPC on the cart track `|p| <= `
/// [`TRACK_LIMIT`] by the augmented Lagrangian around DDP, in a fixed-size workspace.
pub type ConstrainedController = ConstrainedMpc<4, 1, 2, 2, Fixed<KNOTS>>;

/// The size of a [`ConstrainedController`], bytes.
pub const CONSTRAINED_WORKSPACE_BYTES: usize = core::mem::size_of::<ConstrainedController>();

/// The track's half-length (m), as the `mpc_cartpole_track` example's.
pub const TRACK_LIMIT: f64 = 0.3;

/// The control of [`run_constrained`]'s step (N), from the `std` build's heap workspace.
pub const EXPECTED_CONSTRAINED_CONTROL: f64 = 8.343434943589415;

/// The options of the constrained steps: at most 5 inner iterations per inner solve, 8 outer
/// iterations, the track met to 1e-4 m (the `mpc_cartpole_track` example's).
pub fn constrained_options() -> AlOptions {
    AlOptions {
        inner: options(),
        constraint_tolerance: 1e-4,
        max_outer_iterations: 8,
        multipliers: costate::ddp::MultiplierStart::KeptWithPenalty,
        ..AlOptions::default()
    }
}

/// The fixed-size constrained controller (prepare it before [`run_constrained`]).
pub fn constrained_controller() -> ConstrainedController {
    let mut mpc = ConstrainedController::fixed(Method::Ddp, constrained_options());
    let target = SVector::<f64, 4>::from(task().target);
    // lengths match the horizon: cannot fail
    let _ = mpc.set_initial_trajectory(&[target; KNOTS], &[SVector::zeros(); KNOTS - 1]);
    mpc
}

/// The constrained scenario: upright but with the cart 0.2 m out and running outwards at
/// 0.3 m/s, one step whose unconstrained prediction leaves the 0.3 m track.
pub fn run_constrained<S: Storage>(
    mpc: &mut ConstrainedMpc<4, 1, 2, 2, S>,
) -> Result<MpcStep<4, 1, AlSolution>, DdpError> {
    let model = Cartpole::default();
    let (running, terminal) = (Running::new(task()), Terminal::new(task()));
    let track = CartTrack { p_max: TRACK_LIMIT };
    let problem =
        costate::ddp::Problem::new(&model, &running, &terminal).with_constraints(&track, &track);
    let x0 = SVector::<f64, 4>::new(0.2, core::f64::consts::PI, 0.3, 0.0);
    mpc.step(&problem, &x0)
}

/// Whether the constrained step gave [`EXPECTED_CONSTRAINED_CONTROL`] within [`TOLERANCE`]
/// with its prediction on the track (to the options' constraint tolerance).
pub fn constrained_as_expected(step: &MpcStep<4, 1, AlSolution>) -> bool {
    let (u, expected) = (step.control[0], EXPECTED_CONSTRAINED_CONTROL);
    u.is_finite()
        && (u - expected).abs() <= TOLERANCE * expected.abs().max(1.0)
        && step.solution.violation <= constrained_options().constraint_tolerance
}

/// Knots of the robot's horizon: 20 steps of 10 ms.
pub const ROBOT_KNOTS: usize = 21;

/// DDP MPC on the small robot (`robot_slider`) in a fixed-size workspace.
pub type RobotController = Mpc<4, 2, Fixed<ROBOT_KNOTS>>;

/// The robot's state and torques of [`run_robot`]: the arm raised 0.4 rad, the carriage out
/// 5 cm, both moving, under constant torques.
pub const ROBOT_START: ([f64; 4], [f64; 2]) = ([0.4, 0.05, 0.5, -0.2], [3.0, -1.0]);

/// [`run_robot`]'s result from the `std` build (the tests check it there): the state after
/// [`ROBOT_STEPS`] steps, the trait's `fx[(2, 0)]`, `fu[(3, 1)]` and `hxx[(2, 2)]` at it, and
/// the MPC's first control.
pub const EXPECTED_ROBOT: RobotRun = RobotRun {
    state: [
        0.6374871163076845,
        0.06380294107456753,
        3.807490968565905,
        0.5247786644761878,
    ],
    fx_20: -0.12226486801232962,
    fu_31: 0.012606244937544395,
    hxx_22: 0.01091664711096812,
    control: [-15.281716267282116, -8.577466308360375],
};

/// How many steps [`run_robot`] takes before it linearises.
pub const ROBOT_STEPS: usize = 10;

/// What [`run_robot`] computes: a few entries of each derivative, enough to tell a wrong
/// kernel (every entry is checked against differences in the `std` tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotRun {
    /// The state after [`ROBOT_STEPS`] steps of the model from [`ROBOT_START`].
    pub state: [f64; 4],
    /// `d x+_2 / d x_0` there (the shoulder's speed by its angle).
    pub fx_20: f64,
    /// `d x+_3 / d u_1` there (the slide's speed by its force).
    pub fu_31: f64,
    /// The lambda-Hessian's `hxx[(2, 2)]` there (the shoulder's speed squared: the slide's
    /// centrifugal force), for `lambda = (1, 1, 1, 1)`.
    pub hxx_22: f64,
    /// The first control of one DDP MPC step from there to the tool target.
    pub control: [f64; 2],
}

/// The fixed-size robot controller (its first guess is the rollout of zero torque).
pub fn robot_controller() -> RobotController {
    RobotController::fixed(Method::Ddp, options())
}

/// The robot scenario: [`ROBOT_STEPS`] steps of the trait's `step` under the start's torques,
/// the step's Jacobians and lambda-Hessian there, and one MPC step from there.
pub fn run_robot<S: Storage>(mpc: &mut Mpc<4, 2, S>) -> Result<RobotRun, DdpError> {
    use costate::model::SecondOrderDynamics;
    use costate::nalgebra::SMatrix;
    use robot_slider::{Arrive, Effort, Place, Slider};
    let model = Slider::default();
    let (x0, u0) = ROBOT_START;
    let u = SVector::<f64, 2>::from(u0);
    let mut x = SVector::<f64, 4>::from(x0);
    for _ in 0..ROBOT_STEPS {
        x = model.step(&x, &u);
    }
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    model.linearize(&x, &u, &mut fx, &mut fu);
    let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
    let lambda = SVector::<f64, 4>::repeat(1.0);
    model.lambda_hessian(&x, &u, &lambda, &mut hxx, &mut hux, &mut huu);
    let place = Place::default();
    let (running, terminal) = (Effort::new(place), Arrive::new(place));
    let problem = costate::ddp::Problem::new(&model, &running, &terminal);
    let step = mpc.step(&problem, &x)?;
    Ok(RobotRun {
        state: x.into(),
        fx_20: fx[(2, 0)],
        fu_31: fu[(3, 1)],
        hxx_22: hxx[(2, 2)],
        control: step.control.into(),
    })
}

/// Whether `run` is [`EXPECTED_ROBOT`] within [`TOLERANCE`], entry by entry.
pub fn robot_as_expected(run: &RobotRun) -> bool {
    let e = EXPECTED_ROBOT;
    let ours = [run.fx_20, run.fu_31, run.hxx_22];
    let want = [e.fx_20, e.fu_31, e.hxx_22];
    run.state
        .iter()
        .chain(&ours)
        .chain(&run.control)
        .zip(e.state.iter().chain(&want).chain(&e.control))
        .all(|(a, b)| a.is_finite() && (a - b).abs() <= TOLERANCE * b.abs().max(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use costate::ddp::Status;

    fn heap() -> [MpcStep<4, 1>; 2] {
        let mut mpc = Mpc::<4, 1>::new(KNOTS - 1, Method::Ddp, options());
        prepare(&mut mpc).unwrap();
        run(&mut mpc).unwrap()
    }

    #[test]
    fn the_fixed_workspace_computes_what_the_heap_one_does() {
        let mut fixed = controller();
        prepare(&mut fixed).unwrap();
        let steps = run(&mut fixed).unwrap();
        // the same code on the same numbers: equal to the bit, gains and statuses included
        assert_eq!(steps, heap());
        assert_eq!(fixed.horizon(), KNOTS - 1);
        // the warm start worked: the second step is a shifted solve, not a cold one
        assert!(steps[1].solution.iterations <= steps[0].solution.iterations);
        for s in &steps {
            assert!(matches!(
                s.solution.status,
                Status::Converged | Status::IterationLimit
            ));
        }
    }

    #[test]
    fn workspace_size() {
        // printed for embedded/stack.sh, next to the measured peak stack
        println!("workspace bytes: {WORKSPACE_BYTES}");
        println!("constrained workspace bytes: {CONSTRAINED_WORKSPACE_BYTES}");
        println!(
            "robot workspace bytes: {}",
            core::mem::size_of::<RobotController>()
        );
        // per knot, in f64s: the solver's states, trial states, gaps and V_x (4 NX), controls,
        // trial controls and feedforwards (3 NU), F_x, F_u, K, V_xx, the stage derivatives
        // (NX + NU + NX^2 + NU NX + NU^2) and the MPC's warm start and initial guess
        // (2 NX + 2 NU): the workspace is that, plus a few hundred bytes (buffer lengths, the
        // terminal derivatives, the options, the log, the clamped flags), nothing more
        let (nx, nu) = (4, 1);
        let per_knot = 4 * nx
            + 3 * nu
            + 2 * nx * nx
            + 2 * nx * nu
            + (nx + nu + nx * nx + nu * nx + nu * nu)
            + 2 * nx
            + 2 * nu;
        let buffers = KNOTS * per_knot * 8;
        assert!(
            WORKSPACE_BYTES >= buffers && WORKSPACE_BYTES <= buffers + 1024,
            "{WORKSPACE_BYTES} bytes for {buffers} bytes of buffers"
        );
    }

    fn heap_constrained() -> (MpcStep<4, 1, AlSolution>, f64) {
        let mut mpc =
            ConstrainedMpc::<4, 1, 2, 2>::new(KNOTS - 1, Method::Ddp, constrained_options());
        let target = SVector::<f64, 4>::from(task().target);
        mpc.set_initial_trajectory(&[target; KNOTS], &[SVector::zeros(); KNOTS - 1])
            .unwrap();
        let step = run_constrained(&mut mpc).unwrap();
        let farthest = mpc
            .solver()
            .solver()
            .states()
            .iter()
            .map(|x| x[0].abs())
            .fold(0.0, f64::max);
        (step, farthest)
    }

    #[test]
    fn the_constrained_step_is_the_heap_solvers_and_keeps_the_prediction_on_the_track() {
        let mut fixed = constrained_controller();
        let step = run_constrained(&mut fixed).unwrap();
        let (heap, farthest) = heap_constrained();
        println!("constrained control: {:?}", heap.control[0]);
        // the same numbers (the profile's wall times aside)
        let untimed = |s: &MpcStep<4, 1, AlSolution>| {
            let mut s = *s;
            s.solution.profile = Default::default();
            s
        };
        assert_eq!(untimed(&step), untimed(&heap));
        // the outer iterations run out on the last tight solve, the track met in the prediction
        assert!(step.solution.violation <= 1e-4, "{:?}", step.solution);
        assert!(farthest <= TRACK_LIMIT + 1e-4, "{farthest}");
        // without the track the same step's prediction leaves it: the constraint is active
        let mut free = Mpc::<4, 1>::new(KNOTS - 1, Method::Ddp, options());
        prepare(&mut free).unwrap();
        let model = Cartpole::default();
        let (running, terminal) = (Running::new(task()), Terminal::new(task()));
        let problem = costate::ddp::Problem::new(&model, &running, &terminal);
        // only the prediction the step leaves in the solver is read
        let _ = free
            .step(
                &problem,
                &SVector::<f64, 4>::new(0.2, core::f64::consts::PI, 0.3, 0.0),
            )
            .unwrap();
        let free_farthest = free
            .solver()
            .states()
            .iter()
            .map(|x| x[0].abs())
            .fold(0.0, f64::max);
        assert!(free_farthest > TRACK_LIMIT + 0.02, "{free_farthest}");
        assert!(constrained_as_expected(&step), "{}", step.control[0]);
        assert_eq!(TRACK_LIMIT, costate_examples::problems::TRACK_LIMIT);
    }

    fn heap_robot() -> RobotRun {
        let mut mpc = Mpc::<4, 2>::new(ROBOT_KNOTS - 1, Method::Ddp, options());
        run_robot(&mut mpc).unwrap()
    }

    /// The robot in the fixed workspace computes what the heap one does, to the bit, and the
    /// binary's expected numbers are the `std` build's; the step it linearises at moved (the
    /// arm is not at rest), and the derivatives there are the step's (against differences).
    #[test]
    fn the_robot_run_is_the_heap_solvers_and_the_binarys_expected() {
        let mut fixed = robot_controller();
        let run = run_robot(&mut fixed).unwrap();
        let heap = heap_robot();
        println!("robot run: {heap:?}");
        assert_eq!(run, heap);
        assert!(robot_as_expected(&heap), "{heap:?} vs {EXPECTED_ROBOT:?}");
        assert_ne!(heap.state, ROBOT_START.0);
        assert!(heap.control.iter().any(|u| u.abs() > 1e-3), "{heap:?}");
        assert!(heap.hxx_22.abs() > 1e-6, "a curved step: {heap:?}");
        let opts = costate::model::check::FdOptions::default();
        let model = robot_slider::Slider::default();
        let (x, u) = (SVector::from(heap.state), SVector::from(ROBOT_START.1));
        costate::model::check::dynamics(&model, &x, &u, &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
        costate::model::check::second_order(&model, &x, &u, &SVector::repeat(1.0), &opts)
            .unwrap()
            .ensure(1e-6)
            .unwrap();
    }

    #[test]
    fn the_binarys_expected_controls_are_the_heap_solvers() {
        let steps = heap();
        assert!(as_expected(&steps), "{:?}", steps.map(|s| s.control[0]));
    }

    #[test]
    fn the_scenario_is_the_first_two_steps_of_the_mpc_cartpole_example() {
        // the example's closed loop (heap storage, its own problem definition) applies the
        // same two controls first: this crate runs that controller, not another one
        let scenario = costate_examples::problems::CartpoleMpc::default();
        let run = scenario.run(Method::Ddp, 2).unwrap();
        let steps = heap();
        for k in 0..2 {
            assert_eq!(run.controls[k], steps[k].control);
        }
    }
}
