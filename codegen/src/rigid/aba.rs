//! Forward dynamics, two ways: the articulated-body algorithm (Featherstone, table 7.1;
//! Pinocchio's `aba.hxx`), O(n), and the mass matrix of `crba.rs` with the bias of `rnea.rs`
//! solved by the straight-line `L D L'` of [`crate::SymmetricMatrix::solve`], O(n^3). Which
//! is cheaper depends on the tree and on what is differentiated; `op_count_table` in
//! `codegen/tests/rigid_body.rs` counts both. On panda truncated to 2..7 DoF, ur5 and
//! talos_left_arm, CRBA + `L D L'` needs fewer operations for the accelerations at every size
//! (6-22%) and for their lambda-Hessian from 3 DoF on (6-21%; at 2 DoF they tie); the ABA's
//! Jacobian is the cheaper one on ur5 and the 7-DoF arms (2-7%), CRBA + `L D L'`'s below.

use crate::error::Result;
use crate::expr::Expr;
use crate::rigid::kinematics::RigidBody;
use crate::rigid::spatial::{Articulated, Force, Motion};

impl<'g> RigidBody<'g, '_> {
    /// The accelerations `qdd = M(q)^-1 (tau - C(q, v) v - g(q))` by the articulated-body
    /// algorithm: velocities and bias accelerations outwards, articulated inertias and bias
    /// forces inwards (each joint's own direction eliminated by a rank-one update), then the
    /// accelerations outwards. The tree's damping and friction do not enter (Pinocchio's
    /// `aba` convention).
    ///
    /// # Errors
    /// [`crate::Error::LengthMismatch`] unless `tau` has one entry per degree of freedom;
    /// [`crate::Error::ForeignExpr`] for an expression of another graph.
    pub fn aba(&self, tau: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        self.check_len("RigidBody::aba torques", tau)?;
        let g = self.graph;
        let bodies = self.tree.bodies();
        let n = bodies.len();
        let mut bias_acc: Vec<Motion<'g>> = Vec::with_capacity(n);
        let mut inertia: Vec<Articulated<'g>> = Vec::with_capacity(n);
        let mut bias_force: Vec<Force<'g>> = Vec::with_capacity(n);
        for (i, (&vi, &rigid)) in self.velocity.iter().zip(&self.inertias).enumerate() {
            bias_acc.push(vi.cross(&self.joint_velocity[i]));
            inertia.push(rigid.articulated());
            bias_force.push(vi.cross_force(&rigid.mul_motion(&vi)));
        }
        let mut u_force: Vec<Option<Force<'g>>> = vec![None; n];
        let mut inv_d = vec![g.constant(0.0); n];
        let mut u = vec![g.constant(0.0); n];
        for i in (0..n).rev() {
            let joint = self.joints[i];
            let ui = inertia[i].mul_motion(&joint.motion(g.constant(1.0)));
            let d = joint.project(&ui);
            let k = 1.0 / d;
            u[i] = tau[i] - joint.project(&bias_force[i]);
            if let Some(p) = bodies[i].parent {
                let ia = joint.eliminate(&inertia[i], &ui, k);
                let gain = u[i] * k;
                let pa = bias_force[i].add(&ia.mul_motion(&bias_acc[i])).add(&Force {
                    linear: ui.linear.map(|x| x * gain),
                    angular: ui.angular.map(|x| x * gain),
                });
                inertia[p] = inertia[p].add(&self.local[i].act_articulated(&ia));
                bias_force[p] = bias_force[p].add(&self.local[i].act_force(&pa));
            }
            u_force[i] = Some(ui);
            inv_d[i] = k;
        }
        let base = self.base_acceleration();
        let mut acc: Vec<Motion<'g>> = Vec::with_capacity(n);
        let mut qdd = Vec::with_capacity(n);
        for (i, body) in bodies.iter().enumerate() {
            let parent = body.parent.map_or(base, |p| acc[p]);
            let ai = self.local[i].act_inv_motion(&parent).add(&bias_acc[i]);
            let ui = u_force[i].expect("set by the backward pass");
            let qi = (u[i] - ai.dot(&ui)) * inv_d[i];
            acc.push(ai.add(&self.joints[i].motion(qi)));
            qdd.push(qi);
        }
        Ok(qdd)
    }

    /// The same accelerations as [`RigidBody::aba`], as `M(q)^-1 (tau - nle)`: the mass matrix
    /// by [`RigidBody::crba`], the bias by [`RigidBody::nonlinear_effects`], solved by the
    /// straight-line `L D L'`.
    ///
    /// # Errors
    /// As [`RigidBody::aba`].
    pub fn forward_dynamics_ldl(&self, tau: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        self.check_len("RigidBody::forward_dynamics_ldl torques", tau)?;
        let bias = self.nonlinear_effects();
        let rhs: Vec<Expr<'g>> = tau.iter().zip(&bias).map(|(&t, &b)| t - b).collect();
        self.crba().solve(&rhs)
    }
}
