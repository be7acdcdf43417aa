//! ns per call of `linearize` and `lambda_hessian` in both derivative modes of continuous
//! dynamics (`derivatives = unrolled`: the unrolled RK4 step differentiated symbolically;
//! `= stages`: the ODE's kernels with sensitivities through the stages at run time), on the
//! cart-pole, the 2-link arm and the body-subset chain with 2 and 3 links, side by side in
//! one run. The 3-link chain unrolled needs the feature `large-models`:
//!
//! `cargo bench -p costate-tests --features large-models --bench derivative_modes`

use std::hint::black_box;
use std::time::Duration;

use costate::model::SecondOrderDynamics;
use costate::nalgebra::{SMatrix, SVector};
use costate_tests::modes::{
    arm2_stages, arm2_unrolled, cartpole_stages, cartpole_unrolled, chain_stages, chain_unrolled,
    chain3,
};
use criterion::{
    BenchmarkGroup, Criterion, criterion_group, criterion_main, measurement::WallTime,
};

/// A fixed, generic point: every entry different, none special.
fn point<const N: usize>(seed: f64) -> SVector<f64, N> {
    SVector::from_fn(|i, _| (seed + 0.37 * i as f64).sin())
}

fn both<M: SecondOrderDynamics<NX, NU>, const NX: usize, const NU: usize>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    model: &M,
) {
    let (x, u, lambda) = (point::<NX>(0.3), point::<NU>(1.1), point::<NX>(2.3));
    let (mut fx, mut fu) = (SMatrix::zeros(), SMatrix::zeros());
    g.bench_function(format!("{name}/linearize"), |b| {
        b.iter(|| {
            black_box(model.linearize(black_box(&x), black_box(&u), &mut fx, &mut fu));
            black_box((&fx, &fu));
        })
    });
    let (mut hxx, mut hux, mut huu) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
    g.bench_function(format!("{name}/lambda_hessian"), |b| {
        b.iter(|| {
            model.lambda_hessian(
                black_box(&x),
                black_box(&u),
                black_box(&lambda),
                &mut hxx,
                &mut hux,
                &mut huu,
            );
            black_box((&hxx, &hux, &huu));
        })
    });
}

fn modes(c: &mut Criterion) {
    let mut g = c.benchmark_group("derivative_modes");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    both(
        &mut g,
        "cartpole/unrolled",
        &cartpole_unrolled::Cartpole::default(),
    );
    both(
        &mut g,
        "cartpole/stages",
        &cartpole_stages::Cartpole::default(),
    );
    both(&mut g, "arm2/unrolled", &arm2_unrolled::Model);
    both(&mut g, "arm2/stages", &arm2_stages::Model);
    both(&mut g, "chain2/unrolled", &chain_unrolled::Model);
    both(&mut g, "chain2/stages", &chain_stages::Model);
    #[cfg(feature = "large-models")]
    both(
        &mut g,
        "chain3/unrolled",
        &costate_tests::modes::chain3_unrolled::Model,
    );
    both(&mut g, "chain3/stages", &chain3::Model);
    g.finish();
}

criterion_group!(benches, modes);
criterion_main!(benches);
