//! A URDF file into the engine's kinematic tree ([`costate_codegen::rigid::Tree`]), by the
//! urdf-rs parser: the movable joints (revolute, continuous, prismatic) in depth-first tree
//! order from the root link, a link's children in the order of their joints' names
//! (urdfdom's, so Pinocchio's); fixed joints
//! merged into their movable parent (the child link's inertia added to the parent body's, its
//! frames kept as named frames); `<dynamics>` damping and friction and `<limit>` read.
//!
//! What urdf-rs 0.10 keeps and drops: it reads `<origin>`, `<axis>`, `<limit>` (lower, upper,
//! effort, velocity), `<dynamics>` (damping, friction), `<mimic>`, `<calibration>`,
//! `<safety_controller>` and `<inertial>`; it drops `<transmission>`, `<gazebo>` and any
//! unknown element or attribute (panda's `<dynamics K D mu_coulomb ..>` extras). An absent
//! `<inertial>` reads as no inertia and an absent `<dynamics>` as no damping or friction, as
//! the URDF specification says; urdf-rs reads an absent `<limit>` as zeros, which [`limits`]
//! turns into no bounds. Its XML errors come from
//! serde-xml-rs with the line and column in the message where the XML itself is malformed.
//!
//! The robot form (`robot.rs`) reads its URDF here; the unit tests check this reader against
//! Pinocchio's reading of the same files.
#![allow(dead_code)] // used by the robot form of the DSL, which comes next

use std::collections::HashMap;
use std::path::Path;

use costate_codegen::rigid::{
    Axis, Body, Frame, FrameKind, Inertia, JointKind, Limits, Transform, Tree, TreeError,
};

/// Why a URDF cannot become a tree.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(crate) enum UrdfError {
    /// The file cannot be read.
    #[error("cannot read the URDF `{path}`: {message}")]
    Unreadable {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// urdf-rs rejects the text: malformed XML, a missing required element or attribute, a
    /// number that does not parse, an unknown joint type. urdf-rs's own XML errors carry no
    /// position, so the line is quick-xml's, where the XML itself is malformed.
    #[error("malformed URDF{}: {message}", line.map_or_else(String::new, |l| format!(" at line {l}")))]
    Malformed {
        /// The line of the first XML error, if the XML itself is malformed.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// A joint kind the engine does not model.
    #[error(
        "joint `{joint}` is {kind}: supported joints are revolute, continuous, prismatic and fixed (a floating base is not supported yet)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: &'static str,
    },
    /// A `<mimic>` joint (a coordinate tied to another's).
    #[error(
        "joint `{joint}` mimics `{of}`: mimic joints are not supported; make it fixed or an independent joint"
    )]
    Mimic {
        /// The joint.
        joint: String,
        /// The joint it follows.
        of: String,
    },
    /// A joint names a link the file does not declare.
    #[error("joint `{joint}` names the link `{link}`, which is not declared")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// The undeclared link.
        link: String,
    },
    /// A link is the child of two joints, or the joints form a cycle.
    #[error(
        "link `{link}` closes a loop (joint `{joint}` makes it a child a second time, or no root reaches it): only kinematic trees are supported"
    )]
    ClosedLoop {
        /// The link.
        link: String,
        /// The joint that closes the loop.
        joint: String,
    },
    /// Not exactly one link without a parent joint.
    #[error("the URDF has {found} root links ({names}); a robot has exactly one")]
    Roots {
        /// How many.
        found: usize,
        /// Their names.
        names: String,
    },
    /// A movable joint's axis is zero.
    #[error("joint `{joint}`: its axis is zero")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// The tree the file describes is not physical (an inertia that is not positive
    /// definite, a joint with no inertia beyond it, ..).
    #[error("{0}")]
    Tree(#[from] TreeError),
}

/// The tree of the URDF file at `path`.
pub(crate) fn read_tree(path: &Path) -> Result<Tree, UrdfError> {
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Unreadable {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    tree_from_str(&text)
}

/// The tree of a URDF document.
pub(crate) fn tree_from_str(text: &str) -> Result<Tree, UrdfError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| match xml_error(text) {
        Some((line, message)) => UrdfError::Malformed {
            line: Some(line),
            message,
        },
        None => UrdfError::Malformed {
            line: None,
            message: e.to_string(),
        },
    })?;
    tree_of(&robot)
}

/// The line and message of the first well-formedness error of `text`, by quick-xml.
fn xml_error(text: &str) -> Option<(usize, String)> {
    let mut reader = quick_xml::Reader::from_str(text);
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Eof) => return None,
            Ok(_) => {}
            Err(e) => {
                let at = usize::try_from(reader.error_position()).unwrap_or(usize::MAX);
                let line = 1 + text.bytes().take(at).filter(|&b| b == b'\n').count();
                return Some((line, e.to_string()));
            }
        }
    }
}

fn pose(p: &urdf_rs::Pose) -> Transform {
    Transform::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

/// A link's inertia in its own frame (`<inertial>`'s origin places the centre of mass and
/// the axes of its inertia tensor).
fn link_inertia(link: &urdf_rs::Link) -> Inertia {
    let i = &link.inertial.inertia;
    let at_com = Inertia {
        mass: link.inertial.mass.value,
        com: [0.0; 3],
        inertia_com: [
            [i.ixx, i.ixy, i.ixz],
            [i.ixy, i.iyy, i.iyz],
            [i.ixz, i.iyz, i.izz],
        ],
    };
    at_com.transformed(&pose(&link.inertial.origin))
}

fn joint_kind(joint: &urdf_rs::Joint) -> Result<Option<JointKind>, UrdfError> {
    use urdf_rs::JointType as T;
    let unsupported = |kind| UrdfError::UnsupportedJoint {
        joint: joint.name.clone(),
        kind,
    };
    match joint.joint_type {
        T::Revolute => Ok(Some(JointKind::Revolute)),
        T::Continuous => Ok(Some(JointKind::Continuous)),
        T::Prismatic => Ok(Some(JointKind::Prismatic)),
        T::Fixed => Ok(None),
        T::Floating => Err(unsupported("floating")),
        T::Planar => Err(unsupported("planar")),
        T::Spherical => Err(unsupported("spherical")),
    }
}

/// The joint's limits. urdf-rs reads an absent `<limit>` as all zeros, indistinguishable
/// from a written one; a movable joint with zero speed and effort limits cannot move, so that
/// pair is read as "no `<limit>`": no bounds (as Pinocchio reads it). A continuous joint has
/// no position bounds whatever its `<limit>` says.
fn limits(joint: &urdf_rs::Joint, kind: JointKind) -> Limits {
    let l = &joint.limit;
    if l.velocity == 0.0 && l.effort == 0.0 && l.lower == 0.0 && l.upper == 0.0 {
        return Limits::NONE;
    }
    let (lower, upper) = match kind {
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => (l.lower, l.upper),
    };
    Limits {
        lower,
        upper,
        velocity: l.velocity,
        effort: l.effort,
    }
}

/// The walk from the root: a joint still to visit, the movable body its parent link belongs
/// to, and that link's placement in the body's frame (in the world's for the base).
struct Visit {
    joint: usize,
    body: Option<usize>,
    placement: Transform,
}

fn tree_of(robot: &urdf_rs::Robot) -> Result<Tree, UrdfError> {
    let index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let link_of = |joint: &urdf_rs::Joint, name: &str| {
        index
            .get(name)
            .copied()
            .ok_or_else(|| UrdfError::UnknownLink {
                joint: joint.name.clone(),
                link: name.to_owned(),
            })
    };
    // children of each link; every link a child at most once
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut has_parent = vec![false; robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        // a fixed joint's <mimic> ties nothing (talos's gripper has such joints)
        if let Some(m) = joint
            .mimic
            .as_ref()
            .filter(|_| joint.joint_type != urdf_rs::JointType::Fixed)
        {
            return Err(UrdfError::Mimic {
                joint: joint.name.clone(),
                of: m.joint.clone(),
            });
        }
        joint_kind(joint)?;
        let parent = link_of(joint, &joint.parent.link)?;
        let child = link_of(joint, &joint.child.link)?;
        if has_parent[child] {
            return Err(UrdfError::ClosedLoop {
                link: joint.child.link.clone(),
                joint: joint.name.clone(),
            });
        }
        has_parent[child] = true;
        children[parent].push(j);
    }
    // urdfdom keeps joints in a map by name, so Pinocchio (and ROS) visit a link's children
    // in the order of their joints' names; the coordinates follow that order
    for c in &mut children {
        c.sort_by(|&x, &y| robot.joints[x].name.cmp(&robot.joints[y].name));
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&l| !has_parent[l]).collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&l| robot.links[l].name.as_str())
            .collect();
        return Err(UrdfError::Roots {
            found: roots.len(),
            names: names.join(", "),
        });
    }
    let root = roots[0];
    let mut bodies: Vec<Body> = Vec::new();
    let mut frames = vec![Frame {
        name: robot.links[root].name.clone(),
        kind: FrameKind::Link,
        parent: None,
        placement: Transform::IDENTITY,
    }];
    let mut reached = vec![false; robot.links.len()];
    reached[root] = true;
    // depth first: a stack of joints, each link's pushed in reverse so the first pops first
    let visits = |link: usize, body: Option<usize>, placement: Transform| {
        children[link].iter().rev().map(move |&joint| Visit {
            joint,
            body,
            placement,
        })
    };
    let mut stack: Vec<Visit> = visits(root, None, Transform::IDENTITY).collect();
    while let Some(visit) = stack.pop() {
        let joint = &robot.joints[visit.joint];
        let child = index[joint.child.link.as_str()];
        reached[child] = true;
        let placement = visit.placement.compose(&pose(&joint.origin));
        let child_inertia = link_inertia(&robot.links[child]);
        let (body, at) = match joint_kind(joint)? {
            None => {
                // welded to the current body: its inertia merges, its frames stay
                if let Some(b) = visit.body {
                    let moved = child_inertia.transformed(&placement);
                    bodies[b].inertia = bodies[b].inertia.merged(&moved);
                }
                frames.push(Frame {
                    name: joint.name.clone(),
                    kind: FrameKind::FixedJoint,
                    parent: visit.body,
                    placement,
                });
                (visit.body, placement)
            }
            Some(kind) => {
                let axis = Axis::new(joint.axis.xyz.0).ok_or_else(|| UrdfError::ZeroAxis {
                    joint: joint.name.clone(),
                })?;
                let (damping, friction) = joint
                    .dynamics
                    .as_ref()
                    .map_or((0.0, 0.0), |d| (d.damping, d.friction));
                bodies.push(Body {
                    joint: joint.name.clone(),
                    link: joint.child.link.clone(),
                    parent: visit.body,
                    kind,
                    axis,
                    placement,
                    inertia: child_inertia,
                    damping,
                    friction,
                    limits: limits(joint, kind),
                });
                let b = bodies.len() - 1;
                frames.push(Frame {
                    name: joint.name.clone(),
                    kind: FrameKind::Joint,
                    parent: Some(b),
                    placement: Transform::IDENTITY,
                });
                (Some(b), Transform::IDENTITY)
            }
        };
        frames.push(Frame {
            name: joint.child.link.clone(),
            kind: FrameKind::Link,
            parent: body,
            placement: at,
        });
        stack.extend(visits(child, body, at));
    }
    if let Some(l) = reached.iter().position(|r| !r) {
        let joint = robot
            .joints
            .iter()
            .find(|j| j.child.link == robot.links[l].name)
            .map_or_else(String::new, |j| j.name.clone());
        return Err(UrdfError::ClosedLoop {
            link: robot.links[l].name.clone(),
            joint,
        });
    }
    Ok(Tree::new(bodies, frames)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use costate_codegen::Graph;
    use serde_json::Value;

    fn robots_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../codegen/tests/fixtures/robots")
    }

    fn floats(v: &Value) -> Vec<f64> {
        match v {
            Value::Array(items) => items.iter().flat_map(floats).collect(),
            Value::Number(n) => vec![n.as_f64().expect("a float")],
            other => panic!("not a number: {other}"),
        }
    }

    fn close(ours: &[f64], theirs: &[f64], what: &str) {
        assert_eq!(ours.len(), theirs.len(), "{what}");
        for (a, b) in ours.iter().zip(theirs) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{what}: ours {a}, Pinocchio {b}"
            );
        }
    }

    fn transform_floats(t: &Transform) -> Vec<f64> {
        t.rotation
            .iter()
            .flatten()
            .chain(&t.translation)
            .copied()
            .collect()
    }

    fn placement_floats(v: &Value) -> Vec<f64> {
        [floats(&v["rotation"]), floats(&v["translation"])].concat()
    }

    /// The tree read from each committed URDF is Pinocchio's reading of the same file:
    /// joints in its order with their parents, axes, placements, merged inertias, damping,
    /// friction and limits; every frame Pinocchio names, on the same body at the same place.
    /// Then `M(q)` at the first fixture state, through the engine, end to end.
    #[test]
    fn urdf_trees_match_pinocchio() {
        for name in ["panda", "ur5", "branched", "slider"] {
            matches_pinocchio(&robots_dir(), name);
        }
    }

    /// talos_left_arm, not committed (its URDF's header says CC BY-NC-ND 3.0): from
    /// `peers/pinocchio_fixtures.py --out DIR`, then
    /// `COSTATE_PINOCCHIO_FIXTURES=DIR cargo test -p costate-model-dsl --lib -- --ignored talos`.
    #[test]
    #[ignore = "needs COSTATE_PINOCCHIO_FIXTURES (peers/pinocchio_fixtures.py --out DIR)"]
    fn talos_urdf_matches_pinocchio() {
        let dir =
            std::env::var_os("COSTATE_PINOCCHIO_FIXTURES").expect("COSTATE_PINOCCHIO_FIXTURES");
        matches_pinocchio(Path::new(&dir), "talos_left_arm");
    }

    fn matches_pinocchio(dir: &Path, name: &str) {
        {
            let tree = read_tree(&dir.join(format!("{name}.urdf"))).expect("reads");
            let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
            let fixture: Value = serde_json::from_str(&text).unwrap();
            let joints = fixture["tree"]["joints"].as_array().unwrap();
            assert_eq!(tree.dof(), joints.len(), "{name}");
            for (b, j) in tree.bodies().iter().zip(joints) {
                let what = |field: &str| format!("{name} {} {field}", b.joint);
                assert_eq!(b.joint, j["name"].as_str().unwrap());
                assert_eq!(
                    b.parent.map_or(-1, |p| p as i64),
                    j["parent"].as_i64().unwrap()
                );
                close(&b.axis.vector(), &floats(&j["axis"]), &what("axis"));
                close(
                    &transform_floats(&b.placement),
                    &placement_floats(&j["placement"]),
                    &what("placement"),
                );
                close(
                    &[b.inertia.mass],
                    &[j["mass"].as_f64().unwrap()],
                    &what("mass"),
                );
                close(&b.inertia.com, &floats(&j["com"]), &what("com"));
                let ic: Vec<f64> = b.inertia.inertia_com.iter().flatten().copied().collect();
                close(&ic, &floats(&j["inertia_com"]), &what("inertia"));
                let lim = [
                    b.damping,
                    b.friction,
                    b.limits.lower,
                    b.limits.upper,
                    b.limits.velocity,
                    b.limits.effort,
                ];
                let want: Vec<f64> = [
                    "damping", "friction", "lower", "upper", "velocity", "effort",
                ]
                .iter()
                .map(|k| j[*k].as_f64().unwrap())
                .collect();
                close(&lim, &want, &what("dynamics and limits"));
            }
            for f in fixture["tree"]["frames"].as_array().unwrap() {
                let fname = f["name"].as_str().unwrap();
                if fname == "universe" {
                    continue;
                }
                let kind = match f["type"].as_str().unwrap() {
                    "JOINT" => FrameKind::Joint,
                    "FIXED_JOINT" => FrameKind::FixedJoint,
                    _ => FrameKind::Link,
                };
                let ours = tree
                    .frames()
                    .iter()
                    .find(|o| o.name == fname && o.kind == kind)
                    .unwrap_or_else(|| panic!("{name}: no frame {fname}"));
                let parent = f["parent"].as_i64().unwrap();
                assert_eq!(
                    ours.parent.map_or(-1, |p| p as i64),
                    parent,
                    "{name} frame {fname}"
                );
                close(
                    &transform_floats(&ours.placement),
                    &placement_floats(&f["placement"]),
                    fname,
                );
            }
            // end to end: the URDF's tree through the engine
            let state = &fixture["states"][0];
            let g = Graph::new();
            let n = tree.dof();
            let (q, v) = (g.symbols("q", n), g.symbols("v", n));
            let gravity = [0.0, 0.0, -9.81].map(|x| g.constant(x));
            let robot = g.rigid_body(&tree, &q, &v, gravity).unwrap();
            let m = robot.crba().to_matrix();
            let at: Vec<_> = q.iter().copied().zip(floats(&state["q"])).collect();
            close(
                &g.eval(m.entries(), &at).unwrap(),
                &floats(&state["mass"]),
                name,
            );
        }
    }

    const LINK: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

    fn two_links(joint: &str) -> String {
        format!(
            r#"<robot name="r"><link name="a">{LINK}</link><link name="b">{LINK}</link>{joint}</robot>"#
        )
    }

    fn error_of(text: &str) -> UrdfError {
        tree_from_str(text).expect_err("rejected")
    }

    #[test]
    fn unsupported_joints_are_named() {
        for kind in ["floating", "planar", "spherical"] {
            let text = two_links(&format!(
                r#"<joint name="j" type="{kind}"><parent link="a"/><child link="b"/></joint>"#
            ));
            let err = error_of(&text);
            assert_eq!(
                err,
                UrdfError::UnsupportedJoint {
                    joint: "j".into(),
                    kind: ["floating", "planar", "spherical"]
                        .into_iter()
                        .find(|k| *k == kind)
                        .expect("one of them"),
                }
            );
            let message = err.to_string();
            assert!(
                message.contains("joint `j` is")
                    && message.contains("revolute, continuous, prismatic and fixed"),
                "{message}"
            );
        }
        let mimic = two_links(
            r#"<link name="c">LINK</link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit effort="1" velocity="1"/></joint><joint name="k" type="revolute"><parent link="b"/><child link="c"/><mimic joint="j"/><limit effort="1" velocity="1"/></joint>"#,
        )
        .replace("LINK", LINK);
        assert_eq!(
            error_of(&mimic),
            UrdfError::Mimic {
                joint: "k".into(),
                of: "j".into()
            }
        );
    }

    /// A continuous joint has no position bounds; an absent `<limit>` is no bounds at all;
    /// `<dynamics>` gives damping and friction, its absence zeros.
    #[test]
    fn continuous_joints_and_absent_limits() {
        let continuous = two_links(
            r#"<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit effort="3" velocity="2"/><dynamics damping="0.5" friction="0.25"/></joint>"#,
        );
        let tree = tree_from_str(&continuous).expect("valid");
        let b = &tree.bodies()[0];
        assert_eq!((b.kind, b.axis), (JointKind::Continuous, Axis::Y));
        let want = Limits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: 2.0,
            effort: 3.0,
        };
        assert_eq!(b.limits, want);
        assert_eq!((b.damping, b.friction), (0.5, 0.25));
        let bare = two_links(
            r#"<joint name="j" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/></joint>"#,
        );
        let b = tree_from_str(&bare).expect("valid").bodies()[0].clone();
        assert_eq!((b.limits, b.damping, b.friction), (Limits::NONE, 0.0, 0.0));
    }

    #[test]
    fn loops_roots_and_unknown_links_are_errors() {
        let revolute = |name: &str, parent: &str, child: &str| {
            format!(
                r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>"#
            )
        };
        let ring = two_links(&(revolute("j", "a", "b") + &revolute("k", "b", "a")));
        assert!(matches!(error_of(&ring), UrdfError::Roots { found: 0, .. }));
        let three = format!(
            r#"<robot name="r"><link name="a">{LINK}</link><link name="b">{LINK}</link><link name="c">{LINK}</link>{}{}</robot>"#,
            revolute("j", "a", "c"),
            revolute("k", "b", "c")
        );
        assert_eq!(
            error_of(&three),
            UrdfError::ClosedLoop {
                link: "c".into(),
                joint: "k".into()
            }
        );
        let two_roots = two_links("");
        assert!(
            error_of(&two_roots)
                .to_string()
                .contains("2 root links (a, b)")
        );
        let unknown = two_links(&revolute("j", "a", "nowhere"));
        assert_eq!(
            error_of(&unknown),
            UrdfError::UnknownLink {
                joint: "j".into(),
                link: "nowhere".into()
            }
        );
        let zero_axis = two_links(&revolute("j", "a", "b").replace("0 0 1", "0 0 0"));
        assert_eq!(
            error_of(&zero_axis),
            UrdfError::ZeroAxis { joint: "j".into() }
        );
    }

    #[test]
    fn unphysical_trees_name_the_link() {
        let joint = r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>"#;
        let bad = two_links(joint).replacen(r#"iyy="0.1""#, r#"iyy="-0.1""#, 2);
        let message = error_of(&bad).to_string();
        assert!(
            message.starts_with("link `b`: its inertia is not positive definite"),
            "{message}"
        );
        let massless = format!(
            r#"<robot name="r"><link name="a">{LINK}</link><link name="b"/>{joint}</robot>"#
        );
        let message = error_of(&massless).to_string();
        assert!(
            message.contains("joint `j`: no link beyond it has inertia"),
            "{message}"
        );
    }

    #[test]
    fn malformed_xml_and_missing_files_are_errors() {
        let err = error_of("<robot name=\"r\">\n  <link name=\"a\">\n  </lnk>\n</robot>");
        let UrdfError::Malformed { line, .. } = &err else {
            panic!("{err:?}")
        };
        assert_eq!(*line, Some(3), "the line of the bad tag: {err}");
        assert!(
            err.to_string().starts_with("malformed URDF at line 3: "),
            "{err}"
        );
        // well-formed XML that is not a URDF: urdf-rs's message, no line
        let err = error_of(
            r#"<robot name="r"><link name="a"><inertial><mass/></inertial></link></robot>"#,
        );
        assert!(
            matches!(err, UrdfError::Malformed { line: None, .. }),
            "{err:?}"
        );
        let err = read_tree(Path::new("/nonexistent/robot.urdf")).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("cannot read the URDF `/nonexistent/robot.urdf`"),
            "{err}"
        );
    }
}
