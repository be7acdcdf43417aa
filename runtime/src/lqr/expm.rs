//! The matrix exponential and zero-order-hold (ZOH) discretisation.
//!
//! [`expm`] is the scaling-and-squaring method with the degree-13 Padé approximant (Higham 2005,
//! "The scaling and squaring method for the matrix exponential revisited", Algorithm 2.3 at its
//! highest degree, which is what SciPy's `expm` uses for all but tiny norms):
//!
//! ```text
//! s = max(0, ceil(log2(|A|_1 / θ13))),  θ13 = 5.371920351148152,  A <- A / 2^s
//! U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
//! V =    A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
//! r13 = (V - U)^{-1} (V + U),   e^A = r13^(2^s)
//! ```
//!
//! [`zoh`] discretises `xdot = A x + B u` with `u` held over a sample time `T`:
//! `expm([[A, B], [0, 0]] T) = [[A_d, B_d], [0, I]]`, so `x_{k+1} = A_d x_k + B_d u_k` exactly.

use crate::lqr::matrix::MatrixInput;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

use super::LqrError;
use crate::check::{all_finite, check_finite, check_shape};
use crate::lqr::Operand;

const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];
const THETA13: f64 = 5.371920351148152;

/// The matrix exponential `e^A` of a square matrix.
///
/// ```
/// use costate::lqr::expm::expm;
/// use faer::mat;
/// // a rotation generator: e^{[[0, -t], [t, 0]]} = [[cos t, -sin t], [sin t, cos t]]
/// let e = expm(mat![[0.0, -1.0], [1.0, 0.0]].as_ref())?;
/// assert!((e[(0, 0)] - 1f64.cos()).abs() < 1e-15 && (e[(1, 0)] - 1f64.sin()).abs() < 1e-15);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn expm(a: impl MatrixInput) -> Result<Mat<f64>, LqrError> {
    let a = a.as_faer();
    let n = a.nrows();
    check_shape(Operand::A, a, n, n)?;
    check_finite(Operand::A, a)?;
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let norm1 = (0..n)
        .map(|j| (0..n).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = if norm1 > THETA13 {
        (norm1 / THETA13).log2().ceil() as i32
    } else {
        0
    };
    let scale = 0.5f64.powi(s);
    let par = Par::Seq;
    let a1 = Mat::from_fn(n, n, |i, j| a[(i, j)] * scale);
    let mut a2 = Mat::zeros(n, n);
    matmul(
        a2.as_mut(),
        Accum::Replace,
        a1.as_ref(),
        a1.as_ref(),
        1.0,
        par,
    );
    let mut a4 = Mat::zeros(n, n);
    matmul(
        a4.as_mut(),
        Accum::Replace,
        a2.as_ref(),
        a2.as_ref(),
        1.0,
        par,
    );
    let mut a6 = Mat::zeros(n, n);
    matmul(
        a6.as_mut(),
        Accum::Replace,
        a4.as_ref(),
        a2.as_ref(),
        1.0,
        par,
    );
    let b = &B13;
    let id = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
    // U = A1 [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
    let inner_u = Mat::from_fn(n, n, |i, j| {
        b[13] * a6[(i, j)] + b[11] * a4[(i, j)] + b[9] * a2[(i, j)]
    });
    let mut tu = Mat::from_fn(n, n, |i, j| {
        b[7] * a6[(i, j)] + b[5] * a4[(i, j)] + b[3] * a2[(i, j)] + b[1] * id(i, j)
    });
    matmul(
        tu.as_mut(),
        Accum::Add,
        a6.as_ref(),
        inner_u.as_ref(),
        1.0,
        par,
    );
    let mut u = Mat::zeros(n, n);
    matmul(
        u.as_mut(),
        Accum::Replace,
        a1.as_ref(),
        tu.as_ref(),
        1.0,
        par,
    );
    // V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
    let inner_v = Mat::from_fn(n, n, |i, j| {
        b[12] * a6[(i, j)] + b[10] * a4[(i, j)] + b[8] * a2[(i, j)]
    });
    let mut v = Mat::from_fn(n, n, |i, j| {
        b[6] * a6[(i, j)] + b[4] * a4[(i, j)] + b[2] * a2[(i, j)] + b[0] * id(i, j)
    });
    matmul(
        v.as_mut(),
        Accum::Add,
        a6.as_ref(),
        inner_v.as_ref(),
        1.0,
        par,
    );
    // r = (V - U)^{-1} (V + U)
    let den = Mat::from_fn(n, n, |i, j| v[(i, j)] - u[(i, j)]);
    let num = Mat::from_fn(n, n, |i, j| v[(i, j)] + u[(i, j)]);
    let lu = den.partial_piv_lu();
    let mut r = faer::linalg::solvers::Solve::solve(&lu, &num);
    if !all_finite(r.as_ref()) {
        return Err(LqrError::Singular {
            what: Operand::PadeDenominator,
        });
    }
    let mut tmp = Mat::zeros(n, n);
    for _ in 0..s {
        matmul(
            tmp.as_mut(),
            Accum::Replace,
            r.as_ref(),
            r.as_ref(),
            1.0,
            par,
        );
        std::mem::swap(&mut r, &mut tmp);
    }
    if all_finite(r.as_ref()) {
        Ok(r)
    } else {
        Err(LqrError::Overflow {
            what: Operand::Exponential,
        })
    }
}

/// Zero-order-hold discretisation of `xdot = A x + B u` at sample time `t`: returns
/// `(A_d, B_d)` from `expm([[A, B], [0, 0]] t)`.
///
/// ```
/// use costate::lqr::expm::zoh;
/// use faer::mat;
/// // double integrator: A_d = [[1, T], [0, 1]], B_d = [T²/2, T]
/// let (ad, bd) = zoh(mat![[0.0, 1.0], [0.0, 0.0]].as_ref(), mat![[0.0], [1.0]].as_ref(), 0.1)?;
/// assert!((ad[(0, 1)] - 0.1).abs() < 1e-15 && (bd[(0, 0)] - 0.005).abs() < 1e-15);
/// # Ok::<(), costate::lqr::LqrError>(())
/// ```
pub fn zoh(
    a: impl MatrixInput,
    b: impl MatrixInput,
    t: f64,
) -> Result<(Mat<f64>, Mat<f64>), LqrError> {
    let (a, b) = (a.as_faer(), b.as_faer());
    let n = a.nrows();
    let m = b.ncols();
    check_shape(Operand::A, a, n, n)?;
    check_shape(Operand::B, b, n, m)?;
    if !t.is_finite() || t < 0.0 {
        return Err(LqrError::NonFinite {
            what: Operand::SampleTime,
            row: 0,
            col: 0,
        });
    }
    let big = Mat::from_fn(n + m, n + m, |i, j| {
        if i < n && j < n {
            a[(i, j)] * t
        } else if i < n {
            b[(i, j - n)] * t
        } else {
            0.0
        }
    });
    let e = expm(big.as_ref())?;
    let ad = Mat::from_fn(n, n, |i, j| e[(i, j)]);
    let bd = Mat::from_fn(n, m, |i, j| e[(i, n + j)]);
    Ok((ad, bd))
}
