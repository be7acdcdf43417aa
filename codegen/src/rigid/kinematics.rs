//! Forward kinematics: [`RigidBody`] (the tree at symbolic joint positions and velocities)
//! with each body's placement in its parent and its spatial velocity, every frame's placement
//! in the world and its velocity, and the energies. The dynamics (`rnea.rs`, `crba.rs`,
//! `aba.rs`) read the same per-body quantities.

use crate::error::{Error, Result};
use crate::expr::{Expr, Graph};
use crate::rigid::spatial::{JointMotion, Motion, Placement, RigidInertia, Vec3, dot3};
use crate::rigid::tree::Tree;

/// A kinematic tree at joint positions `q` and velocities `v` (expressions, usually
/// symbols), under gravity `gravity` (the world's linear acceleration of free fall, e.g.
/// `(0, 0, -9.81)`, which may be run-time parameters): made by [`Graph::rigid_body`].
///
/// Every body's placement in its parent and its spatial velocity (in its own frame) are built
/// when it is made; the algorithms are its methods: [`RigidBody::frame_placement`],
/// [`RigidBody::rnea`], [`RigidBody::crba`], [`RigidBody::aba`],
/// [`RigidBody::forward_dynamics_ldl`].
#[derive(Debug, Clone)]
pub struct RigidBody<'g, 't> {
    pub(crate) graph: &'g Graph,
    pub(crate) tree: &'t Tree,
    pub(crate) q: Vec<Expr<'g>>,
    pub(crate) v: Vec<Expr<'g>>,
    pub(crate) gravity: Vec3<'g>,
    pub(crate) joints: Vec<JointMotion>,
    /// `parent M body` at `q`.
    pub(crate) local: Vec<Placement<'g>>,
    /// The body's spatial velocity in its own frame.
    pub(crate) velocity: Vec<Motion<'g>>,
    /// `S v_i`: the joint's own contribution to it.
    pub(crate) joint_velocity: Vec<Motion<'g>>,
    /// Each body's inertia: the tree's constants plus any payloads.
    pub(crate) inertias: Vec<RigidInertia<'g>>,
}

/// A frame's placement in the world and its spatial velocity in its own frame (Pinocchio's
/// `data.oMf` and `getFrameVelocity(.., LOCAL)`).
#[derive(Debug, Clone, Copy)]
pub struct FrameState<'g> {
    /// `world M frame`.
    pub placement: Placement<'g>,
    /// The frame's spatial velocity, in the frame.
    pub velocity: Motion<'g>,
}

impl<'g> FrameState<'g> {
    /// The frame's velocity in world-aligned axes at its origin (Pinocchio's
    /// `LOCAL_WORLD_ALIGNED`): the linear part is its origin's velocity in the world, the
    /// angular part its angular velocity in the world.
    pub fn world_aligned_velocity(&self) -> Motion<'g> {
        let r = &self.placement.rotation;
        let rotate =
            |v: [Expr<'g>; 3]| [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2]);
        Motion {
            linear: rotate(self.velocity.linear),
            angular: rotate(self.velocity.angular),
        }
    }
}

impl Graph {
    /// The tree `tree` at joint positions `q`, velocities `v`, under `gravity`.
    ///
    /// ```
    /// use costate_codegen::Graph;
    /// use costate_codegen::rigid::{Axis, Body, Inertia, JointKind, Limits, Transform, Tree};
    /// // a pendulum: a point mass 2 kg at 0.5 m below a revolute joint about y
    /// let body = Body {
    ///     joint: "pivot".into(),
    ///     link: "bob".into(),
    ///     parent: None,
    ///     kind: JointKind::Revolute,
    ///     axis: Axis::Y,
    ///     placement: Transform::IDENTITY,
    ///     inertia: Inertia { mass: 2.0, com: [0.0, 0.0, -0.5], inertia_com: [[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1e-3]] },
    ///     damping: 0.0,
    ///     friction: 0.0,
    ///     limits: Limits::NONE,
    /// };
    /// let tree = Tree::new(vec![body], vec![]).unwrap();
    /// let g = Graph::new();
    /// let (q, v, tau) = (g.symbols("q", 1), g.symbols("v", 1), g.symbols("tau", 1));
    /// let gravity = [g.constant(0.0), g.constant(0.0), g.constant(-9.81)];
    /// let robot = g.rigid_body(&tree, &q, &v, gravity).unwrap();
    /// let qdd = robot.aba(&tau).unwrap();
    /// let at = [(q[0], 0.3), (v[0], 0.0), (tau[0], 0.0)];
    /// let want = -2.0 * 9.81 * 0.5 * 0.3f64.sin() / (2.0 * 0.25 + 1e-3);
    /// assert!((g.eval(&qdd, &at).unwrap()[0] - want).abs() < 1e-13);
    /// ```
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `q` and `v` have one entry per degree of freedom;
    /// [`Error::ForeignExpr`] for an expression of another graph.
    pub fn rigid_body<'g, 't>(
        &'g self,
        tree: &'t Tree,
        q: &[Expr<'g>],
        v: &[Expr<'g>],
        gravity: Vec3<'g>,
    ) -> Result<RigidBody<'g, 't>> {
        let n = tree.dof();
        for (context, found) in [
            ("Graph::rigid_body positions", q.len()),
            ("Graph::rigid_body velocities", v.len()),
        ] {
            if found != n {
                return Err(Error::LengthMismatch {
                    context,
                    expected: n,
                    found,
                });
            }
        }
        self.ids("Graph::rigid_body positions", q)?;
        self.ids("Graph::rigid_body velocities", v)?;
        self.ids("Graph::rigid_body gravity", &gravity)?;
        let mut robot = RigidBody {
            graph: self,
            tree,
            q: q.to_vec(),
            v: v.to_vec(),
            gravity,
            joints: Vec::with_capacity(n),
            local: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            joint_velocity: Vec::with_capacity(n),
            inertias: tree
                .bodies()
                .iter()
                .map(|b| RigidInertia::constant(self, &b.inertia))
                .collect(),
        };
        for (i, body) in tree.bodies().iter().enumerate() {
            let joint = JointMotion::new(body.kind, body.axis);
            let local = Placement::constant(self, &body.placement).compose(&joint.placement(q[i]));
            let own = joint.motion(v[i]);
            let velocity = match body.parent {
                Some(p) => local.act_inv_motion(&robot.velocity[p]).add(&own),
                None => own,
            };
            robot.joints.push(joint);
            robot.local.push(local);
            robot.velocity.push(velocity);
            robot.joint_velocity.push(own);
        }
        Ok(robot)
    }
}

impl<'g, 't> RigidBody<'g, 't> {
    /// The tree.
    pub fn tree(&self) -> &'t Tree {
        self.tree
    }

    /// The graph the expressions live in.
    pub fn graph(&self) -> &'g Graph {
        self.graph
    }

    /// The joint positions it was built at.
    pub fn q(&self) -> &[Expr<'g>] {
        &self.q
    }

    /// The joint velocities it was built at.
    pub fn v(&self) -> &[Expr<'g>] {
        &self.v
    }

    /// The number of degrees of freedom.
    pub fn dof(&self) -> usize {
        self.tree.dof()
    }

    /// Body `i`'s placement in its parent's frame (in the world's for a root body).
    pub fn local_placement(&self, i: usize) -> Option<Placement<'g>> {
        self.local.get(i).copied()
    }

    /// Body `i`'s spatial velocity, in its own frame.
    pub fn body_velocity(&self, i: usize) -> Option<Motion<'g>> {
        self.velocity.get(i).copied()
    }

    /// Every body's placement in the world, by composing along the tree.
    pub fn body_placements(&self) -> Vec<Placement<'g>> {
        let mut world: Vec<Placement<'g>> = Vec::with_capacity(self.dof());
        for (i, body) in self.tree.bodies().iter().enumerate() {
            let m = match body.parent {
                Some(p) => world[p].compose(&self.local[i]),
                None => self.local[i],
            };
            world.push(m);
        }
        world
    }

    /// Frame `k`'s placement in the world and its spatial velocity (`None` if there is no
    /// frame `k`). Builds only the bodies on the frame's path to the base.
    pub fn frame_state(&self, k: usize) -> Option<FrameState<'g>> {
        let frame = self.tree.frames().get(k)?;
        let fixed = Placement::constant(self.graph, &frame.placement);
        Some(match frame.parent {
            None => FrameState {
                placement: fixed,
                velocity: Motion::zero(self.graph),
            },
            Some(i) => FrameState {
                placement: self.world_placement(i).compose(&fixed),
                velocity: fixed.act_inv_motion(&self.velocity[i]),
            },
        })
    }

    /// Frame `k`'s placement in the world (`None` if there is no frame `k`).
    pub fn frame_placement(&self, k: usize) -> Option<Placement<'g>> {
        self.frame_state(k).map(|f| f.placement)
    }

    fn world_placement(&self, i: usize) -> Placement<'g> {
        let mut path = vec![i];
        while let Some(p) = self.tree.bodies()[*path.last().expect("non-empty")].parent {
            path.push(p);
        }
        let root = path.pop().expect("non-empty");
        path.iter()
            .rev()
            .fold(self.local[root], |m, &j| m.compose(&self.local[j]))
    }

    /// The kinetic energy `1/2 sum_i v_i' I_i v_i` (equal to `1/2 v' M(q) v`).
    pub fn kinetic_energy(&self) -> Expr<'g> {
        let terms = self
            .inertias
            .iter()
            .zip(&self.velocity)
            .map(|(inertia, vel)| 0.5 * vel.dot(&inertia.mul_motion(vel)));
        self.graph.sum(terms)
    }

    /// The potential energy of gravity, `-sum_i m_i g . c_i` with `c_i` body `i`'s centre of
    /// mass in the world (zero at the world's origin).
    pub fn potential_energy(&self) -> Expr<'g> {
        let world = self.body_placements();
        let terms = self.inertias.iter().zip(&world).map(|(inertia, m)| {
            // m_i c_i in the world: R h + m p
            let moment = m.act_inertia(inertia).first_moment;
            -dot3(self.gravity, moment)
        });
        self.graph.sum(terms)
    }

    /// Adds a point mass `mass` at `com` (coordinates in the frame called `frame`) to the body
    /// that frame is fixed to: a payload, whose mass and position may be run-time parameters.
    /// Every algorithm called afterwards sees it; a payload on a frame of the fixed base
    /// changes nothing.
    ///
    /// # Errors
    /// [`Error::UnknownFrame`] (listing the frames) if the tree has no frame `frame`;
    /// [`Error::ForeignExpr`] for an expression of another graph.
    pub fn add_payload(&mut self, frame: &str, mass: Expr<'g>, com: Vec3<'g>) -> Result<()> {
        self.graph.ids("RigidBody::add_payload mass", &[mass])?;
        self.graph.ids("RigidBody::add_payload position", &com)?;
        let tree = self.tree;
        let Some(k) = tree.frame(frame) else {
            let names: Vec<&str> = tree.frames().iter().map(|f| f.name.as_str()).collect();
            return Err(Error::UnknownFrame {
                name: frame.to_owned(),
                frames: names.join(", "),
            });
        };
        let f = &tree.frames()[k];
        let Some(body) = f.parent else {
            return Ok(());
        };
        let c = Placement::constant(self.graph, &f.placement).act_point(com);
        let z = self.graph.constant(0.0);
        let at_origin = RigidInertia {
            mass,
            first_moment: [z; 3],
            rotational: [[z; 3]; 3],
        };
        // moved to c: first moment m c, inertia about the origin m (|c|^2 I - c c')
        let at_c = Placement {
            rotation: Placement::identity(self.graph).rotation,
            translation: c,
        };
        let shifted = at_c.act_inertia(&at_origin);
        self.inertias[body] = self.inertias[body].add(&shifted);
        Ok(())
    }
}
