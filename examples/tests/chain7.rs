//! The 7-link chain of `examples/chain7.rs`: its step conserves the declared energy with the
//! torques off (an independent check of the mass matrix and the velocity terms the macro
//! derives), its derivatives match central differences, and the reach converges by both
//! solvers to the same optimum with the chain held out horizontally at rest.

use costate::ddp::{Options, Solver};
use costate::model::check::{self, FdOptions};
use costate::nalgebra::SVector;
use costate_examples::models::chain7::{self, Control, Reach, State};
use costate_examples::ocp::Method;
use costate_examples::problems::{CHAIN7_HORIZON, chain7_reach};

/// A deterministic xorshift64 generator of uniform numbers in `[-scale, scale]`.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, scale: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        scale * ((self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    }
}

fn random_state(rng: &mut Rng) -> State {
    State {
        q: core::array::from_fn(|_| rng.uniform(1.5)),
        qd: core::array::from_fn(|_| rng.uniform(2.0)),
    }
}

/// With zero torques the chain is conservative. The state derivative the macro derives
/// (`chain7::rate`), integrated over 0.1 s by a classical RK4 of our own with a step of 1 ms,
/// keeps `T + V` to the integrator's error (at most 1.6e-9 of the energy scale here, 7,400
/// times less than with 10 ms steps: RK4's `h^4`), which a wrong mass matrix, Coriolis term or
/// gravity term would exceed by orders of magnitude (their work over 0.1 s is of the order of
/// the energy itself). The model's own 10 ms step keeps it only to about 1e-5 of the energy
/// scale: the outer links swing on a time scale `sqrt(L / g)` of 0.16 s.
#[test]
fn the_unforced_motion_conserves_energy() {
    let mut rng = Rng(0x5eed_c4a1_0007);
    let zero = Control { tau: [0.0; 7] };
    let rate = |x: &[f64; 14]| chain7::rate(&State::from_array(x), &zero).to_array();
    let h = 1e-3;
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let x = random_state(&mut rng);
        let energy = |s: &State| chain7::kinetic(s) + chain7::potential(s);
        let mut y = x.to_array();
        for _ in 0..100 {
            let k1 = rate(&y);
            let k2 = rate(&core::array::from_fn(|i| y[i] + h / 2.0 * k1[i]));
            let k3 = rate(&core::array::from_fn(|i| y[i] + h / 2.0 * k2[i]));
            let k4 = rate(&core::array::from_fn(|i| y[i] + h * k3[i]));
            y = core::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        let scale = chain7::M * chain7::G * chain7::L * 28.0 + chain7::kinetic(&x);
        worst = worst.max((energy(&State::from_array(&y)) - energy(&x)).abs() / scale);
    }
    assert!(worst < 1e-8, "energy drift {worst:e} over 0.1 s");
    println!("worst energy drift over 0.1 s: {worst:e}");
}

/// The run-time stage sensitivities against central differences of the plain step, at 100
/// random points.
#[test]
fn derivatives_match_differences() {
    let mut rng = Rng(0x0c4a_1700_0007);
    let model = chain7::Model;
    for _ in 0..100 {
        let x = random_state(&mut rng).to_vector();
        let u = SVector::<f64, 7>::from_fn(|_, _| rng.uniform(5.0));
        let lambda = SVector::<f64, 14>::from_fn(|_, _| rng.uniform(1.0));
        let fd = FdOptions::default();
        let r = check::dynamics(&model, &x, &u, &fd).expect("finite");
        assert!(r.ensure(1e-6).is_ok(), "{r}");
        // second differences of an RK step: `huu` is O(dt^2) below the values the error
        // floor is relative to, so its differences carry ~1e-6 relative noise
        let r = check::second_order(&model, &x, &u, &lambda, &fd).expect("finite");
        assert!(r.ensure(1e-5).is_ok(), "{r}");
    }
    let reach = Reach::default();
    let x = random_state(&mut rng).to_vector();
    let u = SVector::<f64, 7>::from_fn(|_, _| rng.uniform(5.0));
    let r = check::stage_cost(
        &chain7::Running::new(reach),
        0,
        &x,
        &u,
        &FdOptions::default(),
    )
    .expect("finite");
    assert!(r.ensure(1e-6).is_ok(), "{r}");
    let r = check::terminal_cost(&chain7::Terminal::new(reach), &x, &FdOptions::default())
        .expect("finite");
    assert!(r.ensure(1e-6).is_ok(), "{r}");
}

#[test]
fn both_solvers_hold_the_chain_out_at_rest() {
    let mut solver = Solver::<14, 7>::new(CHAIN7_HORIZON);
    let mut costs = Vec::new();
    for method in Method::BOTH {
        let sol = chain7_reach()
            .solve(&mut solver, method, &Options::default())
            .expect("solves");
        assert!(sol.converged(), "{method:?}: {sol:?}");
        let x_t = solver.states()[CHAIN7_HORIZON];
        assert!(x_t.amax() < 1e-2, "{method:?}: final state {x_t}");
        costs.push(sol.cost);
    }
    assert!(
        (costs[0] - costs[1]).abs() < 1e-6 * costs[0],
        "DDP {} vs iLQR {}",
        costs[0],
        costs[1]
    );
}
