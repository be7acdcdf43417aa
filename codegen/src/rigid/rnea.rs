//! Inverse dynamics by the recursive Newton-Euler algorithm (Featherstone, *Rigid Body
//! Dynamics Algorithms*, table 5.1; Pinocchio's `rnea.hxx`): accelerations outwards from the
//! base, each body's net force from its momentum rate, then the forces inwards, each joint
//! taking its axis's component. O(n) in the degrees of freedom.

use crate::error::{Error, Result};
use crate::expr::Expr;
use crate::rigid::kinematics::RigidBody;
use crate::rigid::spatial::{Force, Motion};

impl<'g> RigidBody<'g, '_> {
    /// The joint torques (forces, for prismatic joints) `tau = M(q) a + C(q, v) v + g(q)`
    /// that give the accelerations `a`. Gravity enters as the base's upward acceleration;
    /// the tree's damping and friction do not enter (Pinocchio's `rnea` convention).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `a` has one entry per degree of freedom;
    /// [`Error::ForeignExpr`] for an expression of another graph.
    pub fn rnea(&self, a: &[Expr<'g>]) -> Result<Vec<Expr<'g>>> {
        self.check_len("RigidBody::rnea accelerations", a)?;
        Ok(self.inverse_dynamics(Some(a), true))
    }

    /// The bias `C(q, v) v + g(q)`: [`RigidBody::rnea`] at zero acceleration (Pinocchio's
    /// nonlinear effects).
    pub fn nonlinear_effects(&self) -> Vec<Expr<'g>> {
        self.inverse_dynamics(None, true)
    }

    /// The gravity torques `g(q)`: [`RigidBody::rnea`] at zero velocity and acceleration.
    pub fn gravity_torques(&self) -> Vec<Expr<'g>> {
        self.inverse_dynamics(None, false)
    }

    fn inverse_dynamics(&self, a: Option<&[Expr<'g>]>, with_velocity: bool) -> Vec<Expr<'g>> {
        let g = self.graph;
        let bodies = self.tree.bodies();
        let n = bodies.len();
        let zero = Motion::zero(g);
        let base = self.base_acceleration();
        let mut acc: Vec<Motion<'g>> = Vec::with_capacity(n);
        let mut force: Vec<Force<'g>> = Vec::with_capacity(n);
        for (i, body) in bodies.iter().enumerate() {
            let parent = body.parent.map_or(base, |p| acc[p]);
            let mut ai = self.local[i].act_inv_motion(&parent);
            if let Some(a) = a {
                ai = ai.add(&self.joints[i].motion(a[i]));
            }
            let vi = if with_velocity {
                self.velocity[i]
            } else {
                zero
            };
            if with_velocity {
                ai = ai.add(&vi.cross(&self.joint_velocity[i]));
            }
            let inertia = self.inertias[i];
            let mut fi = inertia.mul_motion(&ai);
            if with_velocity {
                fi = fi.add(&vi.cross_force(&inertia.mul_motion(&vi)));
            }
            acc.push(ai);
            force.push(fi);
        }
        let mut tau = vec![g.constant(0.0); n];
        for i in (0..n).rev() {
            tau[i] = self.joints[i].project(&force[i]);
            if let Some(p) = bodies[i].parent {
                let up = self.local[i].act_force(&force[i]);
                force[p] = force[p].add(&up);
            }
        }
        tau
    }

    /// The base's spatial acceleration: `-gravity`, so every body feels its weight.
    pub(crate) fn base_acceleration(&self) -> Motion<'g> {
        let z = self.graph.constant(0.0);
        Motion {
            linear: self.gravity.map(|x| -x),
            angular: [z; 3],
        }
    }

    pub(crate) fn check_len(&self, context: &'static str, x: &[Expr<'g>]) -> Result<()> {
        if x.len() != self.dof() {
            return Err(Error::LengthMismatch {
                context,
                expected: self.dof(),
                found: x.len(),
            });
        }
        self.graph.ids(context, x).map(|_| ())
    }
}
