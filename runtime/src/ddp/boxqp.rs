//! The box-constrained QP of control-limited DDP (Tassa, Mansard & Todorov 2014):
//! `min 0.5 k'H k + g'k  s.t.  lower <= k <= upper`, by projected Newton.
//!
//! Each iteration splits the components into clamped (at a bound with the gradient pushing
//! outwards) and free; takes the Newton step on the free ones with the clamped ones fixed; and
//! backtracks along the projection of that step onto the box (an Armijo test on the projected
//! arc). The result carries the Cholesky factor of the free block of `H`, which the backward
//! pass needs for the feedback gain (zero in the clamped rows).

use nalgebra::{Cholesky, Const, SMatrix, SVector};

/// The solution of one box QP.
pub(crate) struct BoxQpSolution<const N: usize> {
    /// The minimiser.
    pub x: SVector<f64, N>,
    /// Which components are clamped at a bound.
    pub clamped: [bool; N],
    /// Cholesky factor of `H` with the clamped rows and columns replaced by the identity, so
    /// that solving with it gives the free-block solution and zero in the clamped rows (for a
    /// right-hand side zeroed there).
    pub free_factor: Cholesky<f64, Const<N>>,
}

const MAX_ITERATIONS: usize = 100;
const GRADIENT_TOLERANCE: f64 = 1e-10;
const ARMIJO: f64 = 0.1;
const SHRINK: f64 = 0.6;
const MIN_STEP: f64 = 1e-12;

fn value<const N: usize>(h: &SMatrix<f64, N, N>, g: &SVector<f64, N>, x: &SVector<f64, N>) -> f64 {
    0.5 * x.dot(&(h * x)) + g.dot(x)
}

fn clamp<const N: usize>(
    x: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
) -> SVector<f64, N> {
    x.zip_zip_map(lower, upper, |v, l, u| v.max(l).min(u))
}

fn clamped_set<const N: usize>(
    x: &SVector<f64, N>,
    grad: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
) -> [bool; N] {
    core::array::from_fn(|i| {
        (x[i] <= lower[i] && grad[i] > 0.0) || (x[i] >= upper[i] && grad[i] < 0.0)
    })
}

/// `H` with the clamped rows and columns replaced by those of the identity, factored; `None`
/// if the free block is not positive definite.
fn factor_free<const N: usize>(
    h: &SMatrix<f64, N, N>,
    clamped: &[bool; N],
) -> Option<Cholesky<f64, Const<N>>> {
    let mut hf = *h;
    for i in 0..N {
        if clamped[i] {
            for j in 0..N {
                hf[(i, j)] = 0.0;
                hf[(j, i)] = 0.0;
            }
            hf[(i, i)] = 1.0;
        }
    }
    Cholesky::new(hf)
}

/// Solves the box QP from the warm start `x0` (projected onto the box first). `None` if the
/// free block of `H` is not positive definite (the caller regularises and retries). Allocates
/// nothing.
pub(crate) fn solve<const N: usize>(
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
    x0: &SVector<f64, N>,
) -> Option<BoxQpSolution<N>> {
    let mut x = clamp(x0, lower, upper);
    let mut val = value(h, g, &x);
    for _ in 0..MAX_ITERATIONS {
        let grad = g + h * x;
        let clamped = clamped_set(&x, &grad, lower, upper);
        if clamped.iter().all(|&c| c) {
            break;
        }
        let factor = factor_free(h, &clamped)?;
        let free_grad_norm = (0..N)
            .filter(|&i| !clamped[i])
            .map(|i| grad[i].abs())
            .fold(0.0, f64::max);
        if free_grad_norm < GRADIENT_TOLERANCE {
            break;
        }
        // Newton step on the free components with the clamped ones held where they are:
        // the free minimiser is -H_ff^{-1} (g_f + H_fc x_c).
        let x_clamped = SVector::<f64, N>::from_fn(|i, _| if clamped[i] { x[i] } else { 0.0 });
        let mut rhs = g + h * x_clamped;
        for i in 0..N {
            if clamped[i] {
                rhs[i] = 0.0;
            }
        }
        let target = -factor.solve(&rhs);
        let search =
            SVector::<f64, N>::from_fn(|i, _| if clamped[i] { 0.0 } else { target[i] - x[i] });
        let slope = search.dot(&grad);
        if slope >= 0.0 {
            break;
        }
        let mut step = 1.0;
        let mut accepted = false;
        while step >= MIN_STEP {
            let trial = clamp(&(x + search * step), lower, upper);
            let trial_val = value(h, g, &trial);
            if trial_val - val <= ARMIJO * step * slope {
                x = trial;
                val = trial_val;
                accepted = true;
                break;
            }
            step *= SHRINK;
        }
        if !accepted {
            break;
        }
    }
    let grad = g + h * x;
    let clamped = clamped_set(&x, &grad, lower, upper);
    let free_factor = factor_free(h, &clamped)?;
    Some(BoxQpSolution {
        x,
        clamped,
        free_factor,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{matrix, vector};

    #[test]
    fn interior_minimum_is_the_newton_step() {
        let h = matrix![2.0, 0.5; 0.5, 1.0];
        let g = vector![-1.0, 0.3];
        let big = vector![1e3, 1e3];
        let s = solve(&h, &g, &-big, &big, &SVector::zeros()).unwrap();
        let newton = -h.cholesky().unwrap().solve(&g);
        assert!((s.x - newton).norm() < 1e-12);
        assert_eq!(s.clamped, [false, false]);
    }

    #[test]
    fn active_bound_satisfies_kkt() {
        // unconstrained minimum at (2, -2); the box [-1, 1]^2 clamps both
        let h = SMatrix::<f64, 2, 2>::identity();
        let g = vector![-2.0, 2.0];
        let s = solve(
            &h,
            &g,
            &vector![-1.0, -1.0],
            &vector![1.0, 1.0],
            &SVector::zeros(),
        )
        .unwrap();
        assert!((s.x - vector![1.0, -1.0]).norm() < 1e-12);
        assert_eq!(s.clamped, [true, true]);
        // one clamped, one free with coupling: KKT checked by the projected gradient
        let h = matrix![2.0, 0.8; 0.8, 1.0];
        let g = vector![-6.0, 0.0];
        let (lo, hi) = (vector![-1.0, -1.0], vector![1.0, 1.0]);
        let s = solve(&h, &g, &lo, &hi, &SVector::zeros()).unwrap();
        let grad = g + h * s.x;
        assert_eq!(s.clamped, [true, false]);
        assert!((s.x[0] - 1.0).abs() < 1e-12 && grad[0] < 0.0);
        assert!(grad[1].abs() < 1e-9);
    }
}
