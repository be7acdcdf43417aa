//! The planar quadrotor of `examples/quadrotor.rs`: the model against Tedrake's equations
//! (`Quadrotor2D`) and its derivatives against central differences at 100 random points; the
//! flight converges by both solvers to the same optimum, reaches the goal within 5e-3 in every
//! coordinate, and keeps every thrust within its bounds, some of them active.

use costate::ddp::{Options, Solver};
use costate::model::Dynamics;
use costate::model::check::{self, CheckError, DerivativeReport, FdOptions};
use costate::nalgebra::SVector;
use costate_examples::models::quadrotor::{self, DT, G, Quadrotor, Task};
use costate_examples::ocp::Method;
use costate_examples::problems::{
    QUADROTOR_HORIZON, QUADROTOR_MAX_THRUST, QUADROTOR_MIN_THRUST, quadrotor_flight,
};

/// A deterministic xorshift64 generator of uniform numbers in `[-scale, scale]`.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, scale: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        scale * ((self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    }

    fn vector<const N: usize>(&mut self, scales: [f64; N]) -> SVector<f64, N> {
        SVector::from_fn(|i, _| self.uniform(scales[i]))
    }
}

/// `Quadrotor2D`'s state derivative (Tedrake, *Underactuated Robotics*, ch. 3), written here
/// independently of the model's declaration.
fn tedrake(q: &Quadrotor, x: &SVector<f64, 6>, u: &SVector<f64, 2>) -> SVector<f64, 6> {
    let (s, c) = x[2].sin_cos();
    let thrust = u[0] + u[1];
    SVector::from([
        x[3],
        x[4],
        x[5],
        -thrust * s / q.m,
        thrust * c / q.m - G,
        q.l * (u[0] - u[1]) / q.inertia,
    ])
}

/// The classical RK4 step of [`tedrake`].
fn rk4(q: &Quadrotor, x: &SVector<f64, 6>, u: &SVector<f64, 2>) -> SVector<f64, 6> {
    let k1 = tedrake(q, x, u);
    let k2 = tedrake(q, &(x + 0.5 * DT * k1), u);
    let k3 = tedrake(q, &(x + 0.5 * DT * k2), u);
    let k4 = tedrake(q, &(x + DT * k3), u);
    x + DT / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
}

const STATE_SCALES: [f64; 6] = [3.0, 3.0, 3.2, 5.0, 5.0, 20.0];
const THRUST_SCALE: f64 = 4.0;

#[test]
fn the_step_is_rk4_of_tedrakes_equations_and_hover_is_an_equilibrium() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    // run-time parameters: a heavier body with a longer arm steps differently, as it should
    let models = [
        Quadrotor::default(),
        Quadrotor {
            m: 0.7,
            inertia: 0.006,
            l: 0.3,
        },
    ];
    for q in &models {
        for _ in 0..100 {
            let x = rng.vector(STATE_SCALES);
            let u = rng.vector([THRUST_SCALE; 2]);
            let (ours, theirs) = (q.step(&x, &u), rk4(q, &x, &u));
            assert!(
                (ours - theirs).amax() <= 1e-12 * (1.0 + theirs.amax()),
                "{x} {u}: {ours} vs {theirs}"
            );
        }
        let hover = SVector::<f64, 2>::repeat(0.5 * q.m * G);
        let x = SVector::from([0.3, -1.2, 0.0, 0.0, 0.0, 0.0]);
        assert!((q.step(&x, &hover) - x).amax() < 1e-15);
    }
}

/// Fails with the point and the worst entry unless every block is within 1e-6.
fn ensure<const K: usize>(report: Result<DerivativeReport<K>, CheckError>, at: &str) {
    if let Err(e) = report.and_then(|r| r.ensure(1e-6)) {
        panic!("{at}: {e}");
    }
}

#[test]
fn derivatives_match_central_differences_at_100_points() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (model, task) = (Quadrotor::default(), Task::default());
    let opts = FdOptions::default();
    // The default step moves a parameter by 6e-6 absolute (it is relative to max(1, |p|)),
    // 0.16 % of the inertia of 0.00383, whose truncation error on `1 / I` is 2.5e-6 relative:
    // a step of 1e-7 brings that under 1e-9.
    let parameter_opts = FdOptions { step: 1e-7, ..opts };
    for _ in 0..100 {
        let x = rng.vector(STATE_SCALES);
        let u = rng.vector([THRUST_SCALE; 2]);
        let lambda = rng.vector([1.0; 6]);
        let at = format!("x = {x}, u = {u}");
        ensure(check::dynamics(&model, &x, &u, &opts), &at);
        ensure(check::second_order(&model, &x, &u, &lambda, &opts), &at);
        ensure(check::parameters(&model, &x, &u, &parameter_opts), &at);
        ensure(
            check::stage_cost(&quadrotor::Running::new(task), 0, &x, &u, &opts),
            &at,
        );
        ensure(
            check::terminal_cost(&quadrotor::Terminal::new(task), &x, &opts),
            &at,
        );
    }
}

#[test]
fn both_solvers_fly_to_the_goal_within_the_thrust_bounds() {
    let (model, task) = (Quadrotor::default(), Task::default());
    let target = SVector::<f64, 6>::from(task.target);
    let options = Options {
        max_iterations: 500,
        ..Options::default()
    };
    let mut solver = Solver::<6, 2>::new(QUADROTOR_HORIZON);
    let mut costs = Vec::new();
    for method in Method::BOTH {
        let sol = quadrotor_flight(model, &task)
            .solve(&mut solver, method, &options)
            .unwrap();
        assert!(sol.converged(), "{method:?}: {sol:?}");
        let e = solver.states()[QUADROTOR_HORIZON] - target;
        assert!(e.amax() < 5e-3, "{method:?}: goal error {e}");
        let thrusts = || solver.controls().iter().flat_map(|u| u.iter().copied());
        assert!(
            thrusts().all(|t| (QUADROTOR_MIN_THRUST..=QUADROTOR_MAX_THRUST).contains(&t)),
            "{method:?}: a thrust outside its bounds"
        );
        let at_bound =
            thrusts().filter(|&t| t == QUADROTOR_MIN_THRUST || t == QUADROTOR_MAX_THRUST);
        assert!(
            at_bound.count() >= 5,
            "{method:?}: the bounds should be active"
        );
        // the trajectory is the rollout of its controls
        let mut x = SVector::zeros();
        for (u, xt) in solver.controls().iter().zip(solver.states()) {
            assert!((x - xt).amax() < 1e-12);
            x = model.step(&x, u);
        }
        costs.push(sol.cost);
    }
    assert!((costs[0] - costs[1]).abs() < 1e-6 * costs[0], "{costs:?}");
}
