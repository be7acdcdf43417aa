//! The kinematic tree as plain data, independent of any file format: bodies in tree order
//! (every parent before its children), each with the joint that moves it, the constant
//! placement of that joint in its parent's frame, the body's spatial inertia, the joint's
//! damping, friction and limits; and named frames fixed to bodies (the links and fixed joints a
//! URDF merges into their movable parent). [`Tree::new`] validates it once, so the algorithms
//! of [`crate::rigid`] never meet an impossible tree.

/// Rotation entries smaller than this are taken as exact zeros by [`Tree::new`]: a few units
/// in the last place of 1, the rounding of `cos(pi/2)` and its products.
pub const ZERO_SNAP: f64 = 1e-15;

/// A rigid transform `aMb` of constants: `rotation` has `b`'s axes as columns in `a`'s frame
/// (row-major), `translation` is `b`'s origin in `a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation matrix, row-major.
    pub rotation: [[f64; 3]; 3],
    /// Translation.
    pub translation: [f64; 3],
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation: [0.0; 3],
    };

    /// URDF's `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`, then the translation.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Transform {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        Transform {
            rotation: [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ],
            translation: xyz,
        }
    }

    /// `self * other` (`aMb * bMc = aMc`).
    pub fn compose(&self, other: &Transform) -> Transform {
        let r =
            |i: usize, j: usize| (0..3).map(move |k| self.rotation[i][k] * other.rotation[k][j]);
        let rotation = std::array::from_fn(|i| std::array::from_fn(|j| r(i, j).sum()));
        let moved = self.rotate(other.translation);
        let translation = std::array::from_fn(|i| self.translation[i] + moved[i]);
        Transform {
            rotation,
            translation,
        }
    }

    /// `R v`.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|k| self.rotation[i][k] * v[k]).sum())
    }

    /// The rotation with entries within `ZERO_SNAP` of zero made exactly zero. A URDF's
    /// `rpy` of a multiple of pi/2 written in decimal leaves cosines of about 6e-17 where the
    /// author meant zero; as exact zeros they fold away (a permutation instead of a dense
    /// rotation), and the values move by no more than `ZERO_SNAP`.
    fn snapped(mut self) -> Transform {
        for x in self.rotation.iter_mut().flatten() {
            if x.abs() < ZERO_SNAP {
                *x = 0.0;
            }
        }
        self
    }

    fn is_finite(&self) -> bool {
        self.rotation
            .iter()
            .flatten()
            .chain(&self.translation)
            .all(|x| x.is_finite())
    }
}

/// A rigid body's spatial inertia: its mass, centre of mass and rotational inertia about the
/// centre of mass, in the body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass.
    pub mass: f64,
    /// Centre of mass.
    pub com: [f64; 3],
    /// Rotational inertia about the centre of mass (symmetric, row-major).
    pub inertia_com: [[f64; 3]; 3],
}

impl Inertia {
    /// No mass, no inertia (a link without `<inertial>`).
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        com: [0.0; 3],
        inertia_com: [[0.0; 3]; 3],
    };

    /// The same body seen from a frame in which the body's frame sits at `placement`.
    pub fn transformed(&self, placement: &Transform) -> Inertia {
        let r = &placement.rotation;
        let ri = |i: usize, j: usize| {
            (0..3)
                .map(|k| r[i][k] * self.inertia_com[k][j])
                .sum::<f64>()
        };
        let inertia_com = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|k| ri(i, k) * r[j][k]).sum())
        });
        let rc = placement.rotate(self.com);
        Inertia {
            mass: self.mass,
            com: std::array::from_fn(|i| rc[i] + placement.translation[i]),
            inertia_com,
        }
    }

    /// Two bodies welded together (both in the same frame): masses add, the centre of mass is
    /// the weighted mean, and each rotational inertia moves to it by the parallel-axis theorem.
    pub fn merged(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            let mut out = *self;
            for i in 0..3 {
                for j in 0..3 {
                    out.inertia_com[i][j] += other.inertia_com[i][j];
                }
            }
            return out;
        }
        let com =
            std::array::from_fn(|i| (self.mass * self.com[i] + other.mass * other.com[i]) / mass);
        let mut inertia_com = [[0.0; 3]; 3];
        for body in [self, other] {
            let d: [f64; 3] = std::array::from_fn(|i| body.com[i] - com[i]);
            let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            for i in 0..3 {
                for j in 0..3 {
                    let delta = if i == j { dd } else { 0.0 };
                    inertia_com[i][j] += body.inertia_com[i][j] + body.mass * (delta - d[i] * d[j]);
                }
            }
        }
        Inertia {
            mass,
            com,
            inertia_com,
        }
    }

    fn is_zero(&self) -> bool {
        self.mass == 0.0 && self.inertia_com.iter().flatten().all(|&x| x == 0.0)
    }

    /// Symmetric, finite, mass positive and the rotational inertia positive definite.
    fn is_physical(&self) -> bool {
        let i = &self.inertia_com;
        let symmetric = (0..3)
            .all(|a| (0..3).all(|b| (i[a][b] - i[b][a]).abs() <= 1e-12 * (1.0 + i[a][b].abs())));
        let finite = self.mass.is_finite()
            && self
                .com
                .iter()
                .chain(i.iter().flatten())
                .all(|x| x.is_finite());
        // leading principal minors (Sylvester's criterion)
        let m1 = i[0][0];
        let m2 = i[0][0] * i[1][1] - i[0][1] * i[1][0];
        let m3 = i[0][0] * (i[1][1] * i[2][2] - i[1][2] * i[2][1])
            - i[0][1] * (i[1][0] * i[2][2] - i[1][2] * i[2][0])
            + i[0][2] * (i[1][0] * i[2][1] - i[1][1] * i[2][0]);
        finite && symmetric && self.mass > 0.0 && m1 > 0.0 && m2 > 0.0 && m3 > 0.0
    }
}

/// The direction of a joint's axis in the joint's frame. The coordinate axes are their own
/// cases, so the algorithms build the one-entry products of Pinocchio's `JointModelRX` ..
/// `PZ` and not a general rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Axis {
    /// `(1, 0, 0)`.
    X,
    /// `(0, 1, 0)`.
    Y,
    /// `(0, 0, 1)`.
    Z,
    /// Any other unit vector.
    Unaligned([f64; 3]),
}

impl Axis {
    /// The axis along `v` (normalised; a coordinate axis when `v` is one, up to its length).
    /// `None` for a zero or non-finite `v`. A negative coordinate axis stays `Unaligned`.
    pub fn new(v: [f64; 3]) -> Option<Axis> {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if !n.is_finite() || n == 0.0 {
            return None;
        }
        let u = v.map(|x| x / n);
        Some(match u {
            [1.0, 0.0, 0.0] => Axis::X,
            [0.0, 1.0, 0.0] => Axis::Y,
            [0.0, 0.0, 1.0] => Axis::Z,
            _ => Axis::Unaligned(u),
        })
    }

    /// The unit vector.
    pub fn vector(&self) -> [f64; 3] {
        match *self {
            Axis::X => [1.0, 0.0, 0.0],
            Axis::Y => [0.0, 1.0, 0.0],
            Axis::Z => [0.0, 0.0, 1.0],
            Axis::Unaligned(u) => u,
        }
    }
}

/// What a joint lets its body do relative to the parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// A rotation about the axis by the coordinate, within position limits.
    Revolute,
    /// A rotation about the axis without position limits (coordinate: the angle).
    Continuous,
    /// A translation along the axis by the coordinate.
    Prismatic,
}

/// Position, velocity and effort limits of one joint, as a URDF's `<limit>` gives them (a
/// missing bound is infinite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest position.
    pub lower: f64,
    /// Highest position.
    pub upper: f64,
    /// Largest speed magnitude.
    pub velocity: f64,
    /// Largest torque (force) magnitude.
    pub effort: f64,
}

impl Limits {
    /// No limits.
    pub const NONE: Limits = Limits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
    };
}

/// One movable joint and the body it moves: one coordinate of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The joint's name (the coordinate's).
    pub joint: String,
    /// The name of the link the joint moves.
    pub link: String,
    /// The parent body's index, `None` for the fixed base.
    pub parent: Option<usize>,
    /// The joint's kind.
    pub kind: JointKind,
    /// The joint's axis, in the joint's frame.
    pub axis: Axis,
    /// The joint's frame in the parent body's frame at zero coordinate (`parent M joint`).
    pub placement: Transform,
    /// The body's inertia in the joint's frame, with the links fixed to it merged in.
    pub inertia: Inertia,
    /// Viscous damping coefficient (torque per speed), zero if none.
    pub damping: f64,
    /// Coulomb friction magnitude, zero if none.
    pub friction: f64,
    /// The joint's limits.
    pub limits: Limits,
}

/// What a named frame comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// A movable joint's frame.
    Joint,
    /// A fixed joint's frame (merged into its movable parent).
    FixedJoint,
    /// A link's frame.
    Link,
}

/// A frame fixed to a body: a link, a fixed joint or a movable joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Its name.
    pub name: String,
    /// Where it comes from.
    pub kind: FrameKind,
    /// The body it is fixed to, `None` for the fixed base.
    pub parent: Option<usize>,
    /// Its placement in that body's frame (in the world for the base).
    pub placement: Transform,
}

/// A tree that cannot describe a physical robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TreeError {
    /// Bodies must come in tree order: a parent before its children.
    #[error(
        "joint `{joint}`: its parent body {parent} does not come before it (bodies must be in tree order)"
    )]
    NotInTreeOrder {
        /// The joint.
        joint: String,
        /// The parent index it names.
        parent: usize,
    },
    /// A frame names a body that does not exist.
    #[error("frame `{frame}`: there is no body {parent}")]
    UnknownParent {
        /// The frame.
        frame: String,
        /// The parent index it names.
        parent: usize,
    },
    /// A placement, axis or limit is NaN or infinite where it must be finite.
    #[error("joint or frame `{name}`: its {what} is not finite")]
    NotFinite {
        /// The joint or frame.
        name: String,
        /// Which value.
        what: &'static str,
    },
    /// A link's inertia is neither zero nor physical (positive mass, symmetric positive
    /// definite rotational inertia).
    #[error(
        "link `{link}`: its inertia is not positive definite (mass {mass}, rotational inertia {inertia_com:?}); a link has either no inertia or a positive mass and a symmetric positive-definite rotational inertia"
    )]
    InertiaNotPositiveDefinite {
        /// The link.
        link: String,
        /// Its mass.
        mass: f64,
        /// Its rotational inertia about the centre of mass.
        inertia_com: [[f64; 3]; 3],
    },
    /// A movable joint moves nothing with mass: its row of the mass matrix is zero.
    #[error(
        "joint `{joint}`: no link beyond it has inertia, so its acceleration is undefined (link `{link}`)"
    )]
    NoInertiaBeyond {
        /// The joint.
        joint: String,
        /// The link it moves.
        link: String,
    },
    /// Two movable joints share a name.
    #[error("joint `{0}` appears twice")]
    DuplicateJoint(String),
    /// The lower position limit is above the upper.
    #[error("joint `{joint}`: lower limit {lower} is above the upper limit {upper}")]
    InvertedLimits {
        /// The joint.
        joint: String,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
}

/// A validated kinematic tree: bodies in tree order and frames fixed to them.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    bodies: Vec<Body>,
    frames: Vec<Frame>,
}

impl Tree {
    /// The tree of `bodies` (in tree order) and `frames`, checked: parents before children,
    /// finite placements, every link's inertia zero or physical, mass beyond every movable
    /// joint, distinct joint names, `lower <= upper`. Rotation entries below [`ZERO_SNAP`]
    /// become exact zeros.
    ///
    /// # Errors
    /// The first [`TreeError`] found, naming the joint, link or frame.
    pub fn new(mut bodies: Vec<Body>, mut frames: Vec<Frame>) -> Result<Tree, TreeError> {
        for b in &mut bodies {
            b.placement = b.placement.snapped();
        }
        for f in &mut frames {
            f.placement = f.placement.snapped();
        }
        for (i, b) in bodies.iter().enumerate() {
            if let Some(p) = b.parent
                && p >= i
            {
                return Err(TreeError::NotInTreeOrder {
                    joint: b.joint.clone(),
                    parent: p,
                });
            }
            if bodies[..i].iter().any(|o| o.joint == b.joint) {
                return Err(TreeError::DuplicateJoint(b.joint.clone()));
            }
            let not_finite = |what| TreeError::NotFinite {
                name: b.joint.clone(),
                what,
            };
            if !b.placement.is_finite() {
                return Err(not_finite("placement"));
            }
            if !b.axis.vector().iter().all(|x| x.is_finite()) {
                return Err(not_finite("axis"));
            }
            if !(b.damping.is_finite() && b.friction.is_finite()) {
                return Err(not_finite("damping or friction"));
            }
            if b.limits.lower > b.limits.upper {
                return Err(TreeError::InvertedLimits {
                    joint: b.joint.clone(),
                    lower: b.limits.lower,
                    upper: b.limits.upper,
                });
            }
            if !(b.inertia.is_zero() || b.inertia.is_physical()) {
                return Err(TreeError::InertiaNotPositiveDefinite {
                    link: b.link.clone(),
                    mass: b.inertia.mass,
                    inertia_com: b.inertia.inertia_com,
                });
            }
        }
        // mass beyond each joint: a subtree sum, children after parents
        let mut beyond: Vec<f64> = bodies.iter().map(|b| b.inertia.mass).collect();
        for i in (0..bodies.len()).rev() {
            if let Some(p) = bodies[i].parent {
                beyond[p] += beyond[i];
            }
        }
        if let Some(i) = beyond.iter().position(|&m| m <= 0.0) {
            return Err(TreeError::NoInertiaBeyond {
                joint: bodies[i].joint.clone(),
                link: bodies[i].link.clone(),
            });
        }
        for f in &frames {
            if let Some(p) = f.parent
                && p >= bodies.len()
            {
                return Err(TreeError::UnknownParent {
                    frame: f.name.clone(),
                    parent: p,
                });
            }
            if !f.placement.is_finite() {
                return Err(TreeError::NotFinite {
                    name: f.name.clone(),
                    what: "placement",
                });
            }
        }
        Ok(Tree { bodies, frames })
    }

    /// The bodies, one per coordinate, in tree order.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// The named frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The number of coordinates (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }

    /// The index of the frame called `name` (the first, if a joint and a link share it).
    pub fn frame(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
}
