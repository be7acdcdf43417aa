//! The check of one random model of [`crate::random`]: its step against its plain function
//! (the generated body compiled by rustc), and every derivative its traits return against
//! central differences (`costate::model::check`), at seeded points in `[-1, 1]`.

use costate::model::check::{self, FdOptions};
use costate::model::{SecondOrderDynamics, StageCost, TerminalCost};
use costate::nalgebra::SVector;
use costate_fuzz::Rng;

/// Points per model.
const POINTS: usize = 4;

fn vector<const N: usize>(rng: &mut Rng) -> SVector<f64, N> {
    SVector::from_fn(|_, _| rng.uniform(-1.0, 1.0))
}

/// `Err` with the first disagreement: the seed, the point and the report.
pub fn check<M, C, T, const NX: usize, const NU: usize>(
    seed: u64,
    model: &M,
    cost: &C,
    terminal: &T,
    plain: impl Fn(&SVector<f64, NX>, &SVector<f64, NU>) -> SVector<f64, NX>,
) -> Result<(), String>
where
    M: SecondOrderDynamics<NX, NU>,
    C: StageCost<NX, NU>,
    T: TerminalCost<NX>,
{
    let opts = FdOptions::default();
    let mut rng = Rng::new(seed);
    for _ in 0..POINTS {
        let (x, u, lambda) = (vector(&mut rng), vector(&mut rng), vector(&mut rng));
        let at = |what: &str, e: &dyn std::fmt::Debug| {
            format!("seed {seed}, {what} at x = {x:?}, u = {u:?}: {e:?}")
        };
        let (step, reference) = (model.step(&x, &u), plain(&x, &u));
        if (step - reference).amax() > 1e-12 * (1.0 + reference.amax()) {
            return Err(at("step against the plain step", &(step, reference)));
        }
        check::dynamics(model, &x, &u, &opts)
            .and_then(|r| r.ensure(1e-6))
            .map_err(|e| at("fx, fu", &e))?;
        check::second_order(model, &x, &u, &lambda, &opts)
            .and_then(|r| r.ensure(1e-6))
            .map_err(|e| at("lambda-Hessian", &e))?;
        check::stage_cost(cost, 0, &x, &u, &opts)
            .and_then(|r| r.ensure(1e-6))
            .map_err(|e| at("stage cost", &e))?;
        check::terminal_cost(terminal, &x, &opts)
            .and_then(|r| r.ensure(1e-6))
            .map_err(|e| at("terminal cost", &e))?;
    }
    Ok(())
}
