//! The joint-space mass matrix by the composite-rigid-body algorithm (Featherstone, table
//! 6.2; Pinocchio's `crba.hxx`): each body's composite inertia (itself and everything beyond
//! it) summed inwards, then each column from the joint's axis times it, carried towards the
//! base.

use crate::expr::Expr;
use crate::matrix::SymmetricMatrix;
use crate::rigid::kinematics::RigidBody;
use crate::rigid::spatial::RigidInertia;

impl<'g> RigidBody<'g, '_> {
    /// The mass matrix `M(q)` (symmetric positive definite for a valid tree). Composite
    /// inertias are kept as mass, first moment and rotational inertia about the body's origin,
    /// so summing them needs no division.
    pub fn crba(&self) -> SymmetricMatrix<'g> {
        let g = self.graph;
        let bodies = self.tree.bodies();
        let n = bodies.len();
        let mut composite: Vec<RigidInertia<'g>> = self.inertias.clone();
        for i in (0..n).rev() {
            if let Some(p) = bodies[i].parent {
                let moved = self.local[i].act_inertia(&composite[i]);
                composite[p] = composite[p].add(&moved);
            }
        }
        let mut lower: Vec<Option<Expr<'g>>> = vec![None; n * (n + 1) / 2];
        let zero = g.constant(0.0);
        for i in 0..n {
            let mut f = composite[i].mul_motion(&self.joints[i].motion(g.constant(1.0)));
            lower[SymmetricMatrix::packed_index(i, i)] = Some(self.joints[i].project(&f));
            let mut j = i;
            while let Some(p) = bodies[j].parent {
                f = self.local[j].act_force(&f);
                j = p;
                lower[SymmetricMatrix::packed_index(i, j)] = Some(self.joints[j].project(&f));
            }
        }
        // entries of joints on different branches are structurally zero
        let lower = lower.into_iter().map(|e| e.unwrap_or(zero)).collect();
        SymmetricMatrix::from_packed_lower(n, lower).expect("n (n + 1) / 2 entries")
    }
}
