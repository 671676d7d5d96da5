//! Building a robot model ([`AnyRobot`]) from a URDF file with urdf-rs.
//!
//! The serial chain runs from the root link to the tool-point link. Links joined
//! by fixed joints are merged into one rigid link (mass properties combined), so
//! the model has exactly the revolute and continuous joints of the chain. Side
//! branches (fingers) are locked and merged into the body they hang from. Mesh
//! files are found by [`crate::package`] and read by [`crate::mesh`].

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Unit, Vector3};

use crate::package::PackagePath;
use crate::shapes::{Element, ElementKind, MeshSource, shapes, visual_shapes};
use crate::tree::{Tree, combine, joint_motion, link_inertial, parse_urdf, pose, read_urdf, type_name};
use crate::values::check_values;
use mechlab_input::shown;
use mechlab_kinematics::{AnyRobot, Inertial, Joint, Link, RobotParts, SUPPORTED_JOINT_COUNTS};

/// Which scene key a URDF problem belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UrdfKey {
    /// The file itself (`robot.urdf`).
    File,
    /// The tool-point link name (`robot.tcp_link`).
    TcpLink,
}

/// Why a URDF cannot be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UrdfProblem {
    pub key: UrdfKey,
    pub reason: String,
}

fn problem(key: UrdfKey, reason: impl Into<String>) -> UrdfProblem {
    UrdfProblem {
        key,
        reason: reason.into(),
    }
}

/// A problem of the file itself.
fn in_file(reason: String) -> UrdfProblem {
    problem(UrdfKey::File, reason)
}

/// The least velocity limit of an arm's joint [rad/s].
pub const MIN_JOINT_VELOCITY: f64 = 1e-3;

/// The largest URDF file mechlab reads [bytes] (16 MiB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Reads `path` and extracts the chain from its root to `tcp_link`, placed at
/// `base` in the world; `package://` meshes are looked for in `packages`, then
/// in the folders above `path`.
pub fn load_robot(
    path: &Path,
    tcp_link: &str,
    base: Isometry3<f64>,
    packages: &PackagePath,
) -> Result<AnyRobot, UrdfProblem> {
    let urdf = read_urdf(path, MAX_URDF_BYTES).map_err(in_file)?;
    let meshes = MeshSource { urdf: path, packages };
    build(&urdf, tcp_link, base, Some(&meshes)).map_err(|p| UrdfProblem {
        key: p.key,
        reason: format!("{}: {}", path.display(), p.reason),
    })
}

/// Extracts the serial chain from the text of a URDF (which may not use meshes:
/// without a file there is nowhere to look for them).
pub fn robot_from_urdf(text: &str, tcp_link: &str, base: Isometry3<f64>) -> Result<AnyRobot, UrdfProblem> {
    let urdf = parse_urdf(Path::new("the URDF text"), text).map_err(in_file)?;
    build(&urdf, tcp_link, base, None)
}

fn build(
    urdf: &urdf_rs::Robot,
    tcp_link: &str,
    base: Isometry3<f64>,
    meshes: Option<&MeshSource>,
) -> Result<AnyRobot, UrdfProblem> {
    check_values(urdf).map_err(in_file)?;
    let tree = Tree::new(urdf).map_err(in_file)?;
    tree.link(tcp_link)
        .map_err(|reason| problem(UrdfKey::TcpLink, reason))?;
    let (root, chain) = tree.chain_to(tcp_link).map_err(in_file)?;
    check_chain(&chain, root, tcp_link)?;
    let (mut placement, joints) = place_chain(root, &chain)?;
    place_branches(&tree, &chain, &mut placement)?;
    let bodies = bodies(urdf, &placement, root, &chain, meshes)?;
    Ok(AnyRobot::new(RobotParts {
        name: urdf.name.clone(),
        base,
        links: bodies,
        joints,
        tcp_link: tcp_link.to_string(),
        tcp_offset: placement.frame_of[tcp_link],
    })
    .expect("check_chain allows only supported joint counts"))
}

fn is_movable(joint: &urdf_rs::Joint) -> bool {
    joint.joint_type != urdf_rs::JointType::Fixed
}

/// The chain may hold revolute, continuous and fixed joints, and exactly as
/// many movable ones as the model has.
fn check_chain(chain: &[&urdf_rs::Joint], root: &str, tcp_link: &str) -> Result<(), UrdfProblem> {
    use urdf_rs::JointType::{Continuous, Fixed, Revolute};
    if let Some(j) = chain
        .iter()
        .find(|j| !matches!(j.joint_type, Revolute | Continuous | Fixed))
    {
        return Err(problem(
            UrdfKey::TcpLink,
            format!(
                "joint '{}' on the chain from '{root}' to '{tcp_link}' is {}; the chain to the tool point may hold \
                 only revolute, continuous and fixed joints",
                j.name,
                type_name(&j.joint_type)
            ),
        ));
    }
    if let Some(j) = chain.iter().find(|j| is_movable(j) && j.mimic.is_some()) {
        return Err(problem(
            UrdfKey::TcpLink,
            format!(
                "joint '{}' on the chain from '{root}' to '{tcp_link}' has a <mimic>; the arm's joints must move \
                 independently",
                j.name
            ),
        ));
    }
    let movable = chain.iter().filter(|j| is_movable(j)).count();
    if !SUPPORTED_JOINT_COUNTS.contains(&movable) {
        return Err(problem(
            UrdfKey::TcpLink,
            format!(
                "the chain from '{root}' to '{tcp_link}' has {movable} revolute or continuous joints; mechlab needs 6 or 7"
            ),
        ));
    }
    Ok(())
}

/// Which rigid body each URDF link belongs to (0 = base, i + 1 = moved by
/// joint i) and the pose of the link's frame in that body's frame.
struct Placement<'a> {
    body_of: HashMap<&'a str, usize>,
    frame_of: HashMap<&'a str, Isometry3<f64>>,
}

impl<'a> Placement<'a> {
    fn insert(&mut self, link: &'a str, body: usize, frame: Isometry3<f64>) {
        self.body_of.insert(link, body);
        self.frame_of.insert(link, frame);
    }
}

/// Groups the chain's links into rigid bodies (links joined by fixed joints
/// are one body) and builds the model's joints.
fn place_chain<'a>(root: &'a str, chain: &[&'a urdf_rs::Joint]) -> Result<(Placement<'a>, Vec<Joint>), UrdfProblem> {
    let mut placement = Placement {
        body_of: HashMap::new(),
        frame_of: HashMap::new(),
    };
    placement.insert(root, 0, Isometry3::identity());
    let mut joints: Vec<Joint> = Vec::with_capacity(chain.len());
    let mut body = 0;
    for joint in chain {
        let child = joint.child.link.as_str();
        let in_body = placement.frame_of[joint.parent.link.as_str()] * pose(&joint.origin);
        if is_movable(joint) {
            joints.push(chain_joint(joint, in_body)?);
            body += 1;
            placement.insert(child, body, Isometry3::identity());
        } else {
            placement.insert(child, body, in_body);
        }
    }
    Ok((placement, joints))
}

/// Side branches join the body they hang from: fixed ones as they are, movable
/// ones locked at their [`locked_position`]. Links of a tree that never reaches
/// the chain are left out.
fn place_branches<'a>(
    tree: &Tree<'a>,
    chain: &[&'a urdf_rs::Joint],
    placement: &mut Placement<'a>,
) -> Result<(), UrdfProblem> {
    let mut mimics = Mimics {
        tree,
        chain: chain.iter().map(|j| j.name.as_str()).collect(),
        resolved: HashMap::new(),
    };
    let mut placed: Vec<&str> = placement.body_of.keys().copied().collect();
    placed.sort_unstable();
    while let Some(parent) = placed.pop() {
        let body = placement.body_of[parent];
        for joint in tree.children_of(parent) {
            let child = joint.child.link.as_str();
            if placement.body_of.contains_key(child) {
                continue;
            }
            let mut frame = placement.frame_of[parent] * pose(&joint.origin);
            if is_movable(joint) {
                frame *= joint_motion(joint, locked_position(joint, &mut mimics)?);
            }
            placement.insert(child, body, frame);
            placed.push(child);
        }
    }
    Ok(())
}

/// Whether `position` lies within the joint's limits (a continuous joint has none).
fn within_limits(joint: &urdf_rs::Joint, position: f64) -> bool {
    let tolerance = 1e-12;
    joint.joint_type == urdf_rs::JointType::Continuous
        || (joint.limit.lower - tolerance..=joint.limit.upper + tolerance).contains(&position)
}

/// How a joint follows another through `<mimic>` (directly or along a chain of them):
/// position = multiplier * position(leader) + offset; a joint without one is its own leader.
#[derive(Clone, Copy)]
struct Follows<'a> {
    multiplier: f64,
    offset: f64,
    leader: &'a urdf_rs::Joint,
}

/// The `<mimic>` chains of a URDF's side branches, each joint's resolved once.
struct Mimics<'a, 't> {
    tree: &'t Tree<'a>,
    /// The joints of the arm's chain, which no side branch may follow.
    chain: HashSet<&'a str>,
    resolved: HashMap<&'a str, Follows<'a>>,
}

impl<'a> Mimics<'a, '_> {
    /// Whom `joint` follows, or why it cannot follow anyone.
    fn follows(&mut self, joint: &'a urdf_rs::Joint) -> Result<Follows<'a>, String> {
        let mut path: Vec<&'a urdf_rs::Joint> = Vec::new();
        let mut on_path: HashSet<&str> = HashSet::new();
        let mut current = joint;
        let end = loop {
            if let Some(known) = self.resolved.get(current.name.as_str()) {
                break *known;
            }
            let Some(mimic) = &current.mimic else {
                break Follows {
                    multiplier: 1.0,
                    offset: 0.0,
                    leader: current,
                };
            };
            if self.chain.contains(mimic.joint.as_str()) {
                return Err(format!(
                    "'{}' mimics '{}', a joint of the arm's chain",
                    current.name, mimic.joint
                ));
            }
            let Some(next) = self.tree.joint(&mimic.joint) else {
                return Err(format!(
                    "'{}' mimics joint '{}', which does not exist",
                    current.name, mimic.joint
                ));
            };
            on_path.insert(current.name.as_str());
            path.push(current);
            if on_path.contains(next.name.as_str()) {
                let names: Vec<&str> = path.iter().map(|j| j.name.as_str()).collect();
                return Err(format!(
                    "its <mimic> joints form a cycle: {} -> {}",
                    names.join(" -> "),
                    next.name
                ));
            }
            current = next;
        };
        let mut follows = end;
        for &j in path.iter().rev() {
            let mimic = j.mimic.as_ref().expect("the path holds joints with a <mimic>");
            let (m, o) = (mimic.multiplier.unwrap_or(1.0), mimic.offset.unwrap_or(0.0));
            follows = Follows {
                multiplier: m * follows.multiplier,
                offset: m * follows.offset + o,
                leader: follows.leader,
            };
            self.resolved.insert(j.name.as_str(), follows);
        }
        Ok(follows)
    }
}

/// Where a movable side branch (a finger) is locked: at its zero, or, with a
/// `<mimic>` of another locked joint, at the position the mimic gives when
/// that joint's leader sits at its zero. A branch that cannot be locked so is an
/// error naming the joint.
fn locked_position<'a>(joint: &'a urdf_rs::Joint, mimics: &mut Mimics<'a, '_>) -> Result<f64, UrdfProblem> {
    use urdf_rs::JointType::{Continuous, Prismatic, Revolute};
    let err = |reason: String| {
        problem(
            UrdfKey::File,
            format!(
                "joint '{}' moves side-branch link '{}' and cannot be locked: {reason}",
                joint.name, joint.child.link
            ),
        )
    };
    let Follows { offset, leader, .. } = mimics.follows(joint).map_err(err)?;
    for j in [joint, leader] {
        if !matches!(j.joint_type, Revolute | Continuous | Prismatic) {
            return Err(err(format!(
                "'{}' is {}; only revolute, continuous and prismatic side branches can be locked",
                j.name,
                type_name(&j.joint_type)
            )));
        }
    }
    if !within_limits(leader, 0.0) {
        let whose = if leader.name == joint.name {
            "its zero lies".to_string()
        } else {
            format!("the zero of '{}', which it mimics, lies", leader.name)
        };
        return Err(err(format!(
            "{whose} outside the limits [{}, {}] and there is no <mimic> to follow",
            shown(leader.limit.lower),
            shown(leader.limit.upper)
        )));
    }
    // The leader at its zero.
    let position = offset;
    if !within_limits(joint, position) {
        return Err(err(format!(
            "its <mimic>-consistent position {} lies outside its limits [{}, {}]",
            shown(position),
            shown(joint.limit.lower),
            shown(joint.limit.upper)
        )));
    }
    Ok(position)
}

/// The rigid bodies: every placed link's mass and shapes, in its body's frame.
fn bodies(
    urdf: &urdf_rs::Robot,
    placement: &Placement,
    root: &str,
    chain: &[&urdf_rs::Joint],
    meshes: Option<&MeshSource>,
) -> Result<Vec<Link>, UrdfProblem> {
    let names = std::iter::once(root).chain(chain.iter().filter(|j| is_movable(j)).map(|j| j.child.link.as_str()));
    let mut bodies: Vec<Link> = names
        .map(|name| Link {
            name: name.to_string(),
            inertial: Inertial::massless(),
            visuals: Vec::new(),
            collisions: Vec::new(),
        })
        .collect();
    for link in &urdf.links {
        let Some(&b) = placement.body_of.get(link.name.as_str()) else {
            continue;
        };
        let frame = placement.frame_of[link.name.as_str()];
        let inertial = link_inertial(link, &frame).map_err(in_file)?;
        bodies[b].inertial = combine(&bodies[b].inertial, &inertial);
        for visual in &link.visual {
            bodies[b]
                .visuals
                .extend(visual_shapes(urdf, &link.name, visual, &frame, meshes).map_err(in_file)?);
        }
        for collision in &link.collision {
            let element = Element {
                link: &link.name,
                kind: ElementKind::Collision,
            };
            bodies[b].collisions.extend(
                shapes(
                    element,
                    &collision.geometry,
                    frame * pose(&collision.origin),
                    None,
                    meshes,
                )
                .map_err(in_file)?,
            );
        }
    }
    for body in &bodies[1..] {
        if body.inertial.mass <= 0.0 {
            return Err(problem(
                UrdfKey::File,
                format!("link '{}' moves but has no mass; give it an <inertial>", body.name),
            ));
        }
    }
    Ok(bodies)
}

/// A joint of the chain: revolute (finite limits) or continuous (none: -inf, +inf); its
/// numbers are in range (see [`check_values`]).
fn chain_joint(joint: &urdf_rs::Joint, origin: Isometry3<f64>) -> Result<Joint, UrdfProblem> {
    let err = |reason: String| problem(UrdfKey::File, format!("joint '{}': {reason}", joint.name));
    // A direction: see Tree::new.
    let axis = Vector3::from(*joint.axis.xyz);
    let limit = &joint.limit;
    let (lower, upper) = if joint.joint_type == urdf_rs::JointType::Continuous {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        if limit.lower == 0.0 && limit.upper == 0.0 {
            return Err(err(
                "has no <limit lower=... upper=...> (both are 0); a revolute joint needs its range, a joint \
                 without one is continuous"
                    .into(),
            ));
        }
        if limit.lower >= limit.upper {
            return Err(err(format!(
                "position limits [{}, {}] are not a finite range",
                shown(limit.lower),
                shown(limit.upper)
            )));
        }
        (limit.lower, limit.upper)
    };
    if !(limit.velocity.is_finite() && limit.velocity >= MIN_JOINT_VELOCITY) {
        return Err(err(format!(
            "velocity limit {} must be at least {MIN_JOINT_VELOCITY} rad/s (<limit velocity=...>)",
            shown(limit.velocity)
        )));
    }
    if !(limit.effort.is_finite() && limit.effort > 0.0) {
        return Err(err(format!(
            "effort limit {} must be positive (<limit effort=...>; missing is 0); mechlab limits the joint torque to it",
            shown(limit.effort)
        )));
    }
    Ok(Joint {
        name: joint.name.clone(),
        origin,
        axis: Unit::new_normalize(axis),
        lower,
        upper,
        velocity: limit.velocity,
        effort: limit.effort,
    })
}
