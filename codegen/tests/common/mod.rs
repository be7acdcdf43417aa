//! Helpers shared by the integration tests.

use costate_codegen::{Expr, Graph};

/// Asserts that the Jacobian of `outputs` with respect to the symbols `wrt`, built by
/// [`Graph::jacobian`], equals central differences of the outputs at `point` (step `1e-6`)
/// within `tol` relative to the larger of the entry and 1.
pub fn assert_jacobian_equals_differences<'g>(
    g: &'g Graph,
    outputs: &[Expr<'g>],
    wrt: &[Expr<'g>],
    point: &[f64],
    tol: f64,
) {
    let jac = g.jacobian(outputs, wrt).unwrap();
    let tape = g.tape(outputs, wrt).unwrap();
    let bound: Vec<_> = wrt.iter().copied().zip(point.iter().copied()).collect();
    let exact = g.eval(jac.entries(), &bound).unwrap();
    let h = 1e-6;
    for j in 0..wrt.len() {
        let (mut plus, mut minus) = (point.to_vec(), point.to_vec());
        plus[j] += h;
        minus[j] -= h;
        let (fp, fm) = (tape.eval(&plus).unwrap(), tape.eval(&minus).unwrap());
        for i in 0..outputs.len() {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let e = exact[i * wrt.len() + j];
            assert!(
                (fd - e).abs() <= tol * e.abs().max(1.0),
                "d{i}/d{j}: {e} vs differences {fd}"
            );
        }
    }
}
