// The cart-pole's track constraint, included by `lib.rs` here and by `costate-embedded` (which
// runs the constrained MPC step without std), so both constrain the same rows.

/// The cart-pole's track constraint (`include!`d by `costate-embedded` too).
pub mod track {
    use costate::model::{ConstraintKind, StageConstraint, TerminalConstraint};
    use costate::nalgebra::{SMatrix, SVector};

    /// The cart's track, `|p| <= p_max` at every knot after the first: the rows
    /// `p - p_max <= 0` and `-p - p_max <= 0`. At knot 0 the state is the measured one,
    /// which no control can move: a violated row there (a push can carry the plant past the
    /// limit) would only drive the penalty up to its maximum, so both rows are held inactive
    /// at `-p_max` with zero Jacobians.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct CartTrack {
        /// The half-length `p_max` of the track (m).
        pub p_max: f64,
    }

    impl StageConstraint<4, 1, 2> for CartTrack {
        fn kinds(&self) -> [ConstraintKind; 2] {
            [ConstraintKind::Inequality; 2]
        }

        fn value(&self, t: usize, x: &SVector<f64, 4>, _: &SVector<f64, 1>) -> SVector<f64, 2> {
            let p = if t == 0 { 0.0 } else { x[0] };
            SVector::from([p - self.p_max, -p - self.p_max])
        }

        fn jacobians(
            &self,
            t: usize,
            x: &SVector<f64, 4>,
            u: &SVector<f64, 1>,
            cx: &mut SMatrix<f64, 2, 4>,
            cu: &mut SMatrix<f64, 2, 1>,
        ) -> SVector<f64, 2> {
            *cx = SMatrix::zeros();
            if t > 0 {
                cx[(0, 0)] = 1.0;
                cx[(1, 0)] = -1.0;
            }
            *cu = SMatrix::zeros();
            StageConstraint::value(self, t, x, u)
        }
    }

    impl TerminalConstraint<4, 2> for CartTrack {
        fn kinds(&self) -> [ConstraintKind; 2] {
            [ConstraintKind::Inequality; 2]
        }

        fn value(&self, x: &SVector<f64, 4>) -> SVector<f64, 2> {
            StageConstraint::value(self, 1, x, &SVector::zeros())
        }

        fn jacobian(&self, x: &SVector<f64, 4>, cx: &mut SMatrix<f64, 2, 4>) -> SVector<f64, 2> {
            self.jacobians(1, x, &SVector::zeros(), cx, &mut SMatrix::zeros())
        }
    }
}
