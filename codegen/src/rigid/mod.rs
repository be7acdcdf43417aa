//! Rigid-body dynamics over expressions: a kinematic tree ([`Tree`], plain data from a URDF
//! or written by hand) becomes, at symbolic joint positions `q` and velocities `v`
//! ([`Graph::rigid_body`](crate::Graph::rigid_body)), the placements and velocities of its
//! frames, the inverse dynamics (RNEA), the mass matrix (CRBA) and the forward dynamics (ABA,
//! or the mass matrix solved by `L D L'`), as ordinary expressions to differentiate and emit.
//!
//! One file per concept, as Pinocchio has one per algorithm: `tree` (the data and its
//! validation), `spatial` (motions, forces, placements, inertias, joint products),
//! `kinematics` (the tree at `q`, `v`; frames; energies), `orientation` (errors of a frame's
//! rotation from a target), `rnea`, `crba`, `aba`. The
//! algorithms follow Featherstone's *Rigid Body Dynamics Algorithms* (2008) in body-local
//! coordinates and Pinocchio's conventions (vectors `(linear, angular)`, gravity as the
//! base's acceleration `-g`), and are checked against Pinocchio 4.0.0 in
//! `codegen/tests/rigid_body.rs`.

mod aba;
mod crba;
mod kinematics;
pub mod orientation;
mod rnea;
pub mod spatial;
mod tree;

pub use kinematics::{FrameState, RigidBody};
pub use orientation::{log6, orientation_distance, orientation_error, placement_error};
pub use spatial::{Articulated, Force, JointMotion, Mat3, Motion, Placement, RigidInertia, Vec3};
pub use tree::{
    Axis, Body, Frame, FrameKind, Inertia, JointKind, Limits, Transform, Tree, TreeError, ZERO_SNAP,
};
