//! Featherstone's spatial algebra over expressions: placements in SE(3), motion and force
//! vectors, rigid and articulated spatial inertias, and the joint products (the motion subspace
//! `S`, `S qd`, `S' f`). Vectors are `(linear, angular)`, Pinocchio's order; a placement `aMb`
//! holds `b`'s axes in `a` and `b`'s origin in `a`, and stores rotation and translation (not
//! a 6x6 Plücker matrix). Constants fold as the entries are built (a URDF's origins, axes and
//! inertias are constants), so a product with a constant zero or one costs nothing and an
//! axis-aligned joint costs what Pinocchio's `JointModelRX` .. `PZ` cost.

use crate::expr::{Expr, Graph};
use crate::rigid::tree::{Axis, Inertia, JointKind, Transform};

/// A 3-vector of expressions.
pub type Vec3<'g> = [Expr<'g>; 3];
/// A 3x3 matrix of expressions, row-major.
pub type Mat3<'g> = [[Expr<'g>; 3]; 3];

fn add<'g>(a: Vec3<'g>, b: Vec3<'g>) -> Vec3<'g> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub<'g>(a: Vec3<'g>, b: Vec3<'g>) -> Vec3<'g> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale<'g>(k: Expr<'g>, a: Vec3<'g>) -> Vec3<'g> {
    [k * a[0], k * a[1], k * a[2]]
}

pub(crate) fn dot3<'g>(a: Vec3<'g>, b: Vec3<'g>) -> Expr<'g> {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross<'g>(a: Vec3<'g>, b: Vec3<'g>) -> Vec3<'g> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn mat_vec<'g>(m: &Mat3<'g>, v: Vec3<'g>) -> Vec3<'g> {
    [dot3(m[0], v), dot3(m[1], v), dot3(m[2], v)]
}

fn mat_tr_vec<'g>(m: &Mat3<'g>, v: Vec3<'g>) -> Vec3<'g> {
    std::array::from_fn(|j| m[0][j] * v[0] + m[1][j] * v[1] + m[2][j] * v[2])
}

fn mat_mul<'g>(a: &Mat3<'g>, b: &Mat3<'g>) -> Mat3<'g> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}

/// `R S R'` for a symmetric `S`, computing the lower triangle and mirroring it.
fn congruence<'g>(r: &Mat3<'g>, s: &Mat3<'g>) -> Mat3<'g> {
    let rs = mat_mul(r, s);
    symmetric_from(|i, j| rs[i][0] * r[j][0] + rs[i][1] * r[j][1] + rs[i][2] * r[j][2])
}

fn symmetric_from<'g>(mut f: impl FnMut(usize, usize) -> Expr<'g>) -> Mat3<'g> {
    let lower: [[Option<Expr<'g>>; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| (j <= i).then(|| f(i, j))));
    std::array::from_fn(|i| {
        std::array::from_fn(|j| lower[i.max(j)][i.min(j)].expect("lower triangle"))
    })
}

/// `[p]x M` (each column crossed with `p`).
fn skew_mul<'g>(p: Vec3<'g>, m: &Mat3<'g>) -> Mat3<'g> {
    let cols: [Vec3<'g>; 3] = std::array::from_fn(|j| cross(p, [m[0][j], m[1][j], m[2][j]]));
    std::array::from_fn(|i| std::array::from_fn(|j| cols[j][i]))
}

fn constant3(g: &Graph, v: [f64; 3]) -> Vec3<'_> {
    v.map(|x| g.constant(x))
}

fn constant33(g: &Graph, m: [[f64; 3]; 3]) -> Mat3<'_> {
    m.map(|row| row.map(|x| g.constant(x)))
}

/// A spatial motion vector (a twist or a spatial acceleration).
#[derive(Debug, Clone, Copy)]
pub struct Motion<'g> {
    /// Linear part (the velocity of the point at the frame's origin).
    pub linear: Vec3<'g>,
    /// Angular part.
    pub angular: Vec3<'g>,
}

/// A spatial force vector (a wrench).
#[derive(Debug, Clone, Copy)]
pub struct Force<'g> {
    /// Linear part (the force).
    pub linear: Vec3<'g>,
    /// Angular part (the moment about the frame's origin).
    pub angular: Vec3<'g>,
}

impl<'g> Motion<'g> {
    /// The zero motion.
    pub fn zero(g: &'g Graph) -> Self {
        let z = g.constant(0.0);
        Motion {
            linear: [z; 3],
            angular: [z; 3],
        }
    }

    /// `self + other`.
    pub fn add(&self, other: &Motion<'g>) -> Motion<'g> {
        Motion {
            linear: add(self.linear, other.linear),
            angular: add(self.angular, other.angular),
        }
    }

    /// The motion cross product `self x m` (Featherstone's `crm(self) m`).
    pub fn cross(&self, m: &Motion<'g>) -> Motion<'g> {
        Motion {
            linear: add(cross(self.angular, m.linear), cross(self.linear, m.angular)),
            angular: cross(self.angular, m.angular),
        }
    }

    /// The force cross product `self x* f` (Featherstone's `crf(self) f`).
    pub fn cross_force(&self, f: &Force<'g>) -> Force<'g> {
        Force {
            linear: cross(self.angular, f.linear),
            angular: add(cross(self.angular, f.angular), cross(self.linear, f.linear)),
        }
    }

    /// The power `self . f`.
    pub fn dot(&self, f: &Force<'g>) -> Expr<'g> {
        dot3(self.linear, f.linear) + dot3(self.angular, f.angular)
    }
}

impl<'g> Force<'g> {
    /// The zero force.
    pub fn zero(g: &'g Graph) -> Self {
        let z = g.constant(0.0);
        Force {
            linear: [z; 3],
            angular: [z; 3],
        }
    }

    /// `self + other`.
    pub fn add(&self, other: &Force<'g>) -> Force<'g> {
        Force {
            linear: add(self.linear, other.linear),
            angular: add(self.angular, other.angular),
        }
    }
}

/// A placement `aMb` in SE(3): `b`'s axes (the columns of `rotation`) and origin in `a`.
#[derive(Debug, Clone, Copy)]
pub struct Placement<'g> {
    /// Rotation, row-major.
    pub rotation: Mat3<'g>,
    /// Translation.
    pub translation: Vec3<'g>,
}

impl<'g> Placement<'g> {
    /// The identity.
    pub fn identity(g: &'g Graph) -> Self {
        Self::constant(g, &Transform::IDENTITY)
    }

    /// A constant placement.
    pub fn constant(g: &'g Graph, t: &Transform) -> Self {
        Placement {
            rotation: constant33(g, t.rotation),
            translation: constant3(g, t.translation),
        }
    }

    /// `self * other` (`aMb * bMc = aMc`).
    pub fn compose(&self, other: &Placement<'g>) -> Placement<'g> {
        Placement {
            rotation: mat_mul(&self.rotation, &other.rotation),
            translation: add(self.translation, mat_vec(&self.rotation, other.translation)),
        }
    }

    /// A point given in `b`, in `a`.
    pub fn act_point(&self, p: Vec3<'g>) -> Vec3<'g> {
        add(self.translation, mat_vec(&self.rotation, p))
    }

    /// A motion given in `b`, expressed in `a`.
    pub fn act_motion(&self, m: &Motion<'g>) -> Motion<'g> {
        let angular = mat_vec(&self.rotation, m.angular);
        let linear = add(
            mat_vec(&self.rotation, m.linear),
            cross(self.translation, angular),
        );
        Motion { linear, angular }
    }

    /// A motion given in `a`, expressed in `b`.
    pub fn act_inv_motion(&self, m: &Motion<'g>) -> Motion<'g> {
        let angular = mat_tr_vec(&self.rotation, m.angular);
        let linear = mat_tr_vec(
            &self.rotation,
            sub(m.linear, cross(self.translation, m.angular)),
        );
        Motion { linear, angular }
    }

    /// A force given in `b`, expressed in `a`.
    pub fn act_force(&self, f: &Force<'g>) -> Force<'g> {
        let linear = mat_vec(&self.rotation, f.linear);
        let angular = add(
            mat_vec(&self.rotation, f.angular),
            cross(self.translation, linear),
        );
        Force { linear, angular }
    }

    /// A rigid inertia given in `b`, expressed in `a`.
    pub fn act_inertia(&self, i: &RigidInertia<'g>) -> RigidInertia<'g> {
        // about the new origin: I' = R I R' - [p][Rh] - [Rh][p] - m [p]^2 (parallel axes)
        let h = mat_vec(&self.rotation, i.first_moment);
        let p = self.translation;
        let rotated = congruence(&self.rotation, &i.rotational);
        let pp = dot3(p, p);
        let ph = dot3(p, h);
        let rotational = symmetric_from(|a, b| {
            // -[p][h] - [h][p] = 2 (p.h) I - p h' - h p';  -m[p]^2 = m (|p|^2 I - p p')
            let mut e = rotated[a][b] - p[a] * h[b] - h[a] * p[b] - i.mass * p[a] * p[b];
            if a == b {
                e = e + 2.0 * ph + i.mass * pp;
            }
            e
        });
        RigidInertia {
            mass: i.mass,
            first_moment: add(h, scale(i.mass, p)),
            rotational,
        }
    }

    /// An articulated inertia given in `b`, expressed in `a`: `X* I X^-1`.
    pub fn act_articulated(&self, i: &Articulated<'g>) -> Articulated<'g> {
        let r = &self.rotation;
        let a1 = congruence(r, &i.a);
        let c1 = congruence(r, &i.c);
        let rb = mat_mul(r, &i.b);
        let b1: Mat3<'g> = std::array::from_fn(|x| std::array::from_fn(|y| dot3(rb[x], r[y])));
        let p = self.translation;
        // with P = [p]x: A = A1, B = B1 - A1 P, C = C1 - B1' P + P B1 - P A1 P
        let pa1 = skew_mul(p, &a1); // P A1 (A1 P = -(P A1)')
        let b = std::array::from_fn(|x| std::array::from_fn(|y| b1[x][y] + pa1[y][x]));
        let pb1 = skew_mul(p, &b1);
        // P A1 P = -(P (P A1)')
        let pa1t: Mat3<'g> = std::array::from_fn(|x| std::array::from_fn(|y| pa1[y][x]));
        let pa1p = skew_mul(p, &pa1t);
        let c = symmetric_from(|x, y| c1[x][y] + pb1[y][x] + pb1[x][y] + pa1p[x][y]);
        Articulated { a: a1, b, c }
    }
}

/// A rigid body's spatial inertia about a frame's origin: mass `m`, first moment `h = m c`
/// and rotational inertia about the origin `I = Ic - m [c]^2`. In this form moving and adding
/// inertias needs no division.
#[derive(Debug, Clone, Copy)]
pub struct RigidInertia<'g> {
    /// Mass.
    pub mass: Expr<'g>,
    /// First moment of mass, `m c`.
    pub first_moment: Vec3<'g>,
    /// Rotational inertia about the origin (symmetric).
    pub rotational: Mat3<'g>,
}

impl<'g> RigidInertia<'g> {
    /// A constant inertia (a link's).
    pub fn constant(g: &'g Graph, i: &Inertia) -> Self {
        let c = i.com;
        let m = i.mass;
        let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        let rot = std::array::from_fn(|a| {
            std::array::from_fn(|b| {
                let delta = if a == b { cc } else { 0.0 };
                i.inertia_com[a][b] + m * (delta - c[a] * c[b])
            })
        });
        RigidInertia {
            mass: g.constant(m),
            first_moment: constant3(g, c.map(|x| m * x)),
            rotational: constant33(g, rot),
        }
    }

    /// `self + other` (both about the same origin).
    pub fn add(&self, other: &RigidInertia<'g>) -> RigidInertia<'g> {
        RigidInertia {
            mass: self.mass + other.mass,
            first_moment: add(self.first_moment, other.first_moment),
            rotational: symmetric_from(|a, b| self.rotational[a][b] + other.rotational[a][b]),
        }
    }

    /// The momentum `I m`: `(m v - h x w, I w + h x v)`.
    pub fn mul_motion(&self, m: &Motion<'g>) -> Force<'g> {
        Force {
            linear: sub(
                scale(self.mass, m.linear),
                cross(self.first_moment, m.angular),
            ),
            angular: add(
                mat_vec(&self.rotational, m.angular),
                cross(self.first_moment, m.linear),
            ),
        }
    }

    /// As a general symmetric 6x6 inertia.
    pub fn articulated(&self) -> Articulated<'g> {
        let g = self.mass.graph();
        let z = g.constant(0.0);
        let h = self.first_moment;
        Articulated {
            a: std::array::from_fn(|i| std::array::from_fn(|j| if i == j { self.mass } else { z })),
            // B w = -h x w
            b: [[z, h[2], -h[1]], [-h[2], z, h[0]], [h[1], -h[0], z]],
            c: self.rotational,
        }
    }
}

/// A symmetric 6x6 spatial inertia `[[A, B], [B', C]]` (linear-linear, linear-angular,
/// angular-angular blocks): an articulated-body inertia of the ABA.
#[derive(Debug, Clone, Copy)]
pub struct Articulated<'g> {
    /// The linear-linear block (symmetric).
    pub a: Mat3<'g>,
    /// The linear-angular block.
    pub b: Mat3<'g>,
    /// The angular-angular block (symmetric).
    pub c: Mat3<'g>,
}

impl<'g> Articulated<'g> {
    /// `self m`.
    pub fn mul_motion(&self, m: &Motion<'g>) -> Force<'g> {
        Force {
            linear: add(mat_vec(&self.a, m.linear), mat_vec(&self.b, m.angular)),
            angular: add(mat_tr_vec(&self.b, m.linear), mat_vec(&self.c, m.angular)),
        }
    }

    /// `self + other`.
    pub fn add(&self, other: &Articulated<'g>) -> Articulated<'g> {
        Articulated {
            a: symmetric_from(|i, j| self.a[i][j] + other.a[i][j]),
            b: std::array::from_fn(|i| std::array::from_fn(|j| self.b[i][j] + other.b[i][j])),
            c: symmetric_from(|i, j| self.c[i][j] + other.c[i][j]),
        }
    }

    /// `self - u u' k`: the rank-one update of the ABA's backward pass (`k = 1 / D`).
    pub fn sub_outer(&self, u: &Force<'g>, k: Expr<'g>) -> Articulated<'g> {
        let ul = scale(k, u.linear);
        let ua = scale(k, u.angular);
        Articulated {
            a: symmetric_from(|i, j| self.a[i][j] - ul[i] * u.linear[j]),
            b: std::array::from_fn(|i| {
                std::array::from_fn(|j| self.b[i][j] - ul[i] * u.angular[j])
            }),
            c: symmetric_from(|i, j| self.c[i][j] - ua[i] * u.angular[j]),
        }
    }

    /// `self` with row and column `k` of the 6x6 matrix (`0..3` linear, `3..6` angular) set
    /// to the constant zero.
    fn without(&self, k: usize) -> Articulated<'g> {
        let z = self.a[0][0].graph().constant(0.0);
        let mut out = *self;
        for i in 0..3 {
            if k < 3 {
                out.a[k][i] = z;
                out.a[i][k] = z;
                out.b[k][i] = z;
            } else {
                out.b[i][k - 3] = z;
                out.c[k - 3][i] = z;
                out.c[i][k - 3] = z;
            }
        }
        out
    }
}

/// One joint's motion: its kind and axis, and the products with its motion subspace `S`
/// (`(0, axis)` for a revolute joint, `(axis, 0)` for a prismatic one). A coordinate axis is
/// its own case: `S qd` has one non-zero entry, `S' f` reads one.
#[derive(Debug, Clone, Copy)]
pub struct JointMotion {
    /// Whether the joint rotates (revolute, continuous) or slides.
    pub rotates: bool,
    /// The axis.
    pub axis: Axis,
}

impl JointMotion {
    /// The motion of a joint of `kind` about or along `axis`.
    pub fn new(kind: JointKind, axis: Axis) -> Self {
        JointMotion {
            rotates: kind != JointKind::Prismatic,
            axis,
        }
    }

    /// `axis * x`.
    fn along<'g>(&self, x: Expr<'g>) -> Vec3<'g> {
        let z = x.graph().constant(0.0);
        match self.axis {
            Axis::X => [x, z, z],
            Axis::Y => [z, x, z],
            Axis::Z => [z, z, x],
            Axis::Unaligned(u) => u.map(|c| c * x),
        }
    }

    /// `axis . v`.
    fn component<'g>(&self, v: Vec3<'g>) -> Expr<'g> {
        match self.axis {
            Axis::X => v[0],
            Axis::Y => v[1],
            Axis::Z => v[2],
            Axis::Unaligned(u) => u[0] * v[0] + u[1] * v[1] + u[2] * v[2],
        }
    }

    /// `S x`: the joint's motion at speed (or acceleration) `x`.
    pub fn motion<'g>(&self, x: Expr<'g>) -> Motion<'g> {
        let z = x.graph().constant(0.0);
        if self.rotates {
            Motion {
                linear: [z; 3],
                angular: self.along(x),
            }
        } else {
            Motion {
                linear: self.along(x),
                angular: [z; 3],
            }
        }
    }

    /// The articulated inertia the parent sees through this joint, `I - U U' / D` with
    /// `U = I S`, `D = S' U`, `inv_d = 1 / D`. It annihilates `S` (`(I - U U'/D) S = U - U`);
    /// for a coordinate axis that is one row and column of exact zeros, which the rank-one
    /// formula would only give as `x - x x / x`, so they are written as constants.
    pub fn eliminate<'g>(
        &self,
        inertia: &Articulated<'g>,
        u: &Force<'g>,
        inv_d: Expr<'g>,
    ) -> Articulated<'g> {
        let reduced = inertia.sub_outer(u, inv_d);
        let offset = if self.rotates { 3 } else { 0 };
        match self.axis {
            Axis::X => reduced.without(offset),
            Axis::Y => reduced.without(offset + 1),
            Axis::Z => reduced.without(offset + 2),
            Axis::Unaligned(_) => reduced,
        }
    }

    /// `S' f`: the force's component the joint transmits (its torque or force).
    pub fn project<'g>(&self, f: &Force<'g>) -> Expr<'g> {
        self.component(if self.rotates { f.angular } else { f.linear })
    }

    /// The joint's own placement at coordinate `q`: a rotation about the axis or a
    /// translation along it.
    pub fn placement<'g>(&self, q: Expr<'g>) -> Placement<'g> {
        let g = q.graph();
        let (o, z) = (g.constant(1.0), g.constant(0.0));
        if !self.rotates {
            return Placement {
                rotation: [[o, z, z], [z, o, z], [z, z, o]],
                translation: self.along(q),
            };
        }
        let (c, s) = (q.cos(), q.sin());
        let rotation = match self.axis {
            Axis::X => [[o, z, z], [z, c, -s], [z, s, c]],
            Axis::Y => [[c, z, s], [z, o, z], [-s, z, c]],
            Axis::Z => [[c, -s, z], [s, c, z], [z, z, o]],
            Axis::Unaligned(u) => {
                // Rodrigues: c I + s [u]x + (1 - c) u u'
                let k = 1.0 - c;
                let su = u.map(|x| x * s);
                let skew = [[z, -su[2], su[1]], [su[2], z, -su[0]], [-su[1], su[0], z]];
                std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        let diag = if i == j { c } else { z };
                        diag + skew[i][j] + (u[i] * u[j]) * k
                    })
                })
            }
        };
        Placement {
            rotation,
            translation: [z; 3],
        }
    }
}
