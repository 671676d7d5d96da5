//! Building a robot model ([`AnyRobot`]) from a URDF file with urdf-rs.
//!
//! The serial chain runs from the root link to the tool-point link. Links joined
//! by fixed joints are merged into one rigid link (mass properties combined), so
//! the model has exactly the revolute and continuous joints of the chain. Side
//! branches (fingers) are locked and merged into the body they hang from. Mesh
//! files are found by [`crate::package`] and read by [`crate::mesh`].

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::mesh::{load_mesh, xml_nesting_problem};
use crate::package::{PackagePath, resolve};
use mechlab_input::bounds::{MASS_RANGE, MAX_INERTIA, MAX_MAGNITUDE, MAX_POSITION};
use mechlab_input::shown;
use mechlab_kinematics::{
    AnyRobot, Geometry, Inertial, Joint, Link, RobotParts, SUPPORTED_JOINT_COUNTS, Shape, TriangleMesh,
};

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

/// Fixed-axis roll, pitch, yaw (URDF and scene convention): R = Rz(yaw) Ry(pitch) Rx(roll).
pub fn rotation_from_rpy(rpy: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

pub fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        rotation_from_rpy(*p.rpy),
    )
}

pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The least principal moment of inertia of a link with mass [kg m^2] (a 1 g bead of 0.1 mm
/// has 1e-11): the engine inverts it in f32.
pub const MIN_INERTIA: f64 = 1e-12;
/// The least velocity limit of an arm's joint [rad/s].
pub const MIN_JOINT_VELOCITY: f64 = 1e-3;

/// "`what` = x is outside [lower, upper]unit".
fn outside(what: &str, x: f64, (lower, upper): (f64, f64), unit: &str) -> String {
    format!(
        "{what} = {} is outside [{}, {}]{unit}",
        shown(x),
        shown(lower),
        shown(upper)
    )
}

/// The first of `values` (named) outside `range`, as a reason, if any.
fn out_of(values: &[(&str, f64)], range: (f64, f64), unit: &str) -> Option<String> {
    values
        .iter()
        .find(|(_, x)| !(range.0..=range.1).contains(x))
        .map(|(what, x)| outside(what, *x, range, unit))
}

/// An `<origin>` lies within [`MAX_POSITION`] of its frame, its angles likewise.
fn origin_problem(origin: &urdf_rs::Pose) -> Option<String> {
    let [x, y, z] = *origin.xyz;
    let [r, p, yaw] = *origin.rpy;
    let bound = (-MAX_POSITION, MAX_POSITION);
    out_of(&[("x", x), ("y", y), ("z", z)], bound, " m")
        .or_else(|| out_of(&[("roll", r), ("pitch", p), ("yaw", yaw)], bound, " rad"))
        .map(|reason| format!("<origin>: {reason}"))
}

/// Every number of a URDF (robot or object) within the ranges the scene keys have,
/// so that none overflows or vanishes in the engine's f32: masses, inertias,
/// origins, `<limit>`, `<dynamics>` and `<mimic>` (shape sizes: see [`shapes`]). The reason names the element.
pub fn check_values(urdf: &urdf_rs::Robot) -> Result<(), String> {
    for link in &urdf.links {
        let i = &link.inertial;
        let m = i.mass.value;
        if m != 0.0 && !(MASS_RANGE.0..=MASS_RANGE.1).contains(&m) {
            return Err(format!(
                "link '{}' <inertial> <mass value=\"{}\">: outside [{}, {}] kg (or 0 for a link without mass)",
                link.name,
                shown(m),
                shown(MASS_RANGE.0),
                shown(MASS_RANGE.1)
            ));
        }
        let t = &i.inertia;
        let moments = [
            ("ixx", t.ixx),
            ("ixy", t.ixy),
            ("ixz", t.ixz),
            ("iyy", t.iyy),
            ("iyz", t.iyz),
            ("izz", t.izz),
        ];
        let problem = out_of(&moments, (-MAX_INERTIA, MAX_INERTIA), " kg m^2")
            .map(|reason| format!("<inertia>: {reason}"))
            .or_else(|| origin_problem(&i.origin));
        if let Some(reason) = problem {
            return Err(format!("link '{}' <inertial> {reason}", link.name));
        }
        let origins = link
            .visual
            .iter()
            .map(|v| ("visual", &v.origin))
            .chain(link.collision.iter().map(|c| ("collision", &c.origin)));
        for (kind, origin) in origins {
            if let Some(reason) = origin_problem(origin) {
                return Err(format!("link '{}' <{kind}> {reason}", link.name));
            }
        }
    }
    for joint in &urdf.joints {
        let l = &joint.limit;
        let d = joint.dynamics.clone().unwrap_or_default();
        let bound = (-MAX_POSITION, MAX_POSITION);
        let problem = origin_problem(&joint.origin)
            .or_else(|| {
                out_of(&[("lower", l.lower), ("upper", l.upper)], bound, "")
                    .or_else(|| {
                        out_of(
                            &[("effort", l.effort), ("velocity", l.velocity)],
                            (0.0, MAX_MAGNITUDE),
                            "",
                        )
                    })
                    .map(|reason| format!("<limit>: {reason}"))
            })
            .or_else(|| {
                out_of(
                    &[("damping", d.damping), ("friction", d.friction)],
                    (0.0, MAX_MAGNITUDE),
                    "",
                )
                .map(|reason| format!("<dynamics>: {reason}"))
            })
            .or_else(|| {
                let mimic = joint.mimic.as_ref()?;
                let (m, o) = (mimic.multiplier.unwrap_or(1.0), mimic.offset.unwrap_or(0.0));
                out_of(&[("multiplier", m)], (-MAX_MAGNITUDE, MAX_MAGNITUDE), "")
                    .or_else(|| out_of(&[("offset", o)], bound, ""))
                    .map(|reason| format!("<mimic>: {reason}"))
            });
        if let Some(reason) = problem {
            return Err(format!("joint '{}' {reason}", joint.name));
        }
    }
    Ok(())
}

/// The largest URDF file mechlab reads [bytes] (16 MiB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Where the mesh files of a URDF are looked for.
pub struct MeshSource<'a> {
    /// The URDF file (relative paths and the folders above it).
    pub urdf: &'a Path,
    pub packages: &'a PackagePath,
}

/// Reads `path` and extracts the chain from its root to `tcp_link`, placed at
/// `base` in the world; `package://` meshes are looked for in `packages`, then
/// in the folders above `path`.
pub fn load_robot(
    path: &Path,
    tcp_link: &str,
    base: Isometry3<f64>,
    packages: &PackagePath,
) -> Result<AnyRobot, UrdfProblem> {
    let text = mechlab_input::read_capped(path, MAX_URDF_BYTES)
        .map_err(|e| problem(UrdfKey::File, format!("cannot read {}: {e}", path.display())))?;
    let urdf = parse_urdf(path, &text).map_err(|reason| problem(UrdfKey::File, reason))?;
    let meshes = MeshSource { urdf: path, packages };
    build(&urdf, tcp_link, base, Some(&meshes)).map_err(|p| UrdfProblem {
        key: p.key,
        reason: format!("{}: {}", path.display(), p.reason),
    })
}

/// Parses the text of the URDF file `path` (robot or object).
pub fn parse_urdf(path: &Path, text: &str) -> Result<urdf_rs::Robot, String> {
    let invalid = |e: &dyn std::fmt::Display| format!("{} is not valid URDF: {e}", path.display());
    if let Some(problem) = xml_nesting_problem(text.as_bytes()) {
        return Err(invalid(&problem));
    }
    urdf_rs::read_from_string(text).map_err(|e| invalid(&e))
}

/// Extracts the serial chain from an already parsed URDF (which may not use meshes:
/// without a file there is nowhere to look for them).
pub fn robot_from_urdf(urdf: &urdf_rs::Robot, tcp_link: &str, base: Isometry3<f64>) -> Result<AnyRobot, UrdfProblem> {
    build(urdf, tcp_link, base, None)
}

fn build(
    urdf: &urdf_rs::Robot,
    tcp_link: &str,
    base: Isometry3<f64>,
    meshes: Option<&MeshSource>,
) -> Result<AnyRobot, UrdfProblem> {
    check_values(urdf).map_err(|reason| problem(UrdfKey::File, reason))?;
    let tree = Tree::new(urdf)?;
    if !tree.links.contains_key(tcp_link) {
        return Err(problem(
            UrdfKey::TcpLink,
            format!("no link named '{tcp_link}' in the URDF"),
        ));
    }
    let (root, chain) = tree.chain_to(tcp_link)?;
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

/// The URDF's links and joints by name, and the joint above each link.
struct Tree<'a> {
    urdf: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    joints: HashMap<&'a str, &'a urdf_rs::Joint>,
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
}

impl<'a> Tree<'a> {
    fn new(urdf: &'a urdf_rs::Robot) -> Result<Tree<'a>, UrdfProblem> {
        let mut links = HashMap::new();
        for link in &urdf.links {
            if links.insert(link.name.as_str(), link).is_some() {
                return Err(problem(UrdfKey::File, format!("two links are named '{}'", link.name)));
            }
        }
        let mut joints = HashMap::new();
        let mut parent_joint = HashMap::new();
        for joint in &urdf.joints {
            if joints.insert(joint.name.as_str(), joint).is_some() {
                return Err(problem(UrdfKey::File, format!("two joints are named '{}'", joint.name)));
            }
            for name in [&joint.parent.link, &joint.child.link] {
                if !links.contains_key(name.as_str()) {
                    return Err(problem(
                        UrdfKey::File,
                        format!("joint '{}' names link '{name}', which does not exist", joint.name),
                    ));
                }
            }
            if parent_joint.insert(joint.child.link.as_str(), joint).is_some() {
                return Err(problem(
                    UrdfKey::File,
                    format!("link '{}' is the child of more than one joint", joint.child.link),
                ));
            }
        }
        Ok(Tree {
            urdf,
            links,
            joints,
            parent_joint,
        })
    }

    /// The root link and the joints from it down to `tcp_link`, in order.
    fn chain_to(&self, tcp_link: &'a str) -> Result<(&'a str, Vec<&'a urdf_rs::Joint>), UrdfProblem> {
        let mut chain = Vec::new();
        let mut name = tcp_link;
        while let Some(joint) = self.parent_joint.get(name) {
            if chain.len() > self.joints.len() {
                return Err(problem(UrdfKey::File, "the joints form a cycle"));
            }
            chain.push(*joint);
            name = joint.parent.link.as_str();
        }
        chain.reverse();
        Ok((name, chain))
    }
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
                "joint '{}' on the chain from '{root}' to '{tcp_link}' is {:?}; the chain to the tool point may hold \
                 only revolute, continuous and fixed joints",
                j.name, j.joint_type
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
/// ones locked (see [`locked_position`]). Links of a tree that never reaches
/// the chain are left out.
fn place_branches<'a>(
    tree: &Tree<'a>,
    chain: &[&'a urdf_rs::Joint],
    placement: &mut Placement<'a>,
) -> Result<(), UrdfProblem> {
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for joint in &tree.urdf.joints {
        children.entry(joint.parent.link.as_str()).or_default().push(joint);
    }
    let mut mimics = Mimics {
        tree,
        chain: chain.iter().map(|j| j.name.as_str()).collect(),
        resolved: HashMap::new(),
    };
    let mut placed: Vec<&str> = placement.body_of.keys().copied().collect();
    placed.sort_unstable();
    while let Some(parent) = placed.pop() {
        let body = placement.body_of[parent];
        for joint in children.get(parent).into_iter().flatten() {
            let child = joint.child.link.as_str();
            if placement.body_of.contains_key(child) {
                continue;
            }
            let mut frame = placement.frame_of[parent] * pose(&joint.origin);
            if is_movable(joint) {
                frame *= locked_motion(joint, &mut mimics)?;
            }
            placement.insert(child, body, frame);
            placed.push(child);
        }
    }
    Ok(())
}

/// The motion of a locked side-branch joint at its [`locked_position`].
fn locked_motion<'a>(joint: &'a urdf_rs::Joint, mimics: &mut Mimics<'a, '_>) -> Result<Isometry3<f64>, UrdfProblem> {
    let position = locked_position(joint, mimics)?;
    let axis = Vector3::from(*joint.axis.xyz);
    if !all_finite(axis.as_slice()) || axis.norm() < 1e-9 {
        return Err(problem(
            UrdfKey::File,
            format!("joint '{}': axis {:?} is not a direction", joint.name, *joint.axis.xyz),
        ));
    }
    let axis = Unit::new_normalize(axis);
    Ok(match joint.joint_type {
        urdf_rs::JointType::Prismatic => Isometry3::from_parts(
            Translation3::from(axis.into_inner() * position),
            UnitQuaternion::identity(),
        ),
        _ => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&axis, position),
        ),
    })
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
            let Some(&next) = self.tree.joints.get(mimic.joint.as_str()) else {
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
                "'{}' is {:?}; only revolute, continuous and prismatic side branches can be locked",
                j.name, j.joint_type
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
        let inertial = link_inertial(link, &frame)?;
        bodies[b].inertial = combine(&bodies[b].inertial, &inertial);
        for visual in &link.visual {
            bodies[b]
                .visuals
                .extend(visual_shapes(urdf, &link.name, visual, &frame, meshes)?);
        }
        for collision in &link.collision {
            let element = Element {
                link: &link.name,
                kind: ElementKind::Collision,
            };
            bodies[b].collisions.extend(shapes(
                element,
                &collision.geometry,
                frame * pose(&collision.origin),
                None,
                meshes,
            )?);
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
    let axis = Vector3::from(*joint.axis.xyz);
    if !all_finite(axis.as_slice()) || axis.norm() < 1e-9 {
        return Err(err(format!("axis {:?} is not a direction", *joint.axis.xyz)));
    }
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

/// A link's inertial expressed in the frame of its rigid body (its numbers in range:
/// see [`check_values`]).
pub fn link_inertial(link: &urdf_rs::Link, frame: &Isometry3<f64>) -> Result<Inertial, UrdfProblem> {
    let i = &link.inertial;
    let err = |reason: String| problem(UrdfKey::File, format!("link '{}' <inertial>: {reason}", link.name));
    let m = i.mass.value;
    let t = &i.inertia;
    let local = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    if m > 0.0 {
        let eig = local.symmetric_eigenvalues();
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        let tol = 1e-12 * (a.abs() + b.abs() + c.abs()).max(1e-12);
        if eig.min() <= 0.0 {
            return Err(err(format!(
                "inertia is not positive definite (principal moments {a:.3e}, {b:.3e}, {c:.3e})"
            )));
        }
        if eig.min() < MIN_INERTIA {
            return Err(err(format!(
                "a principal moment of inertia is below {MIN_INERTIA:e} kg m^2 (principal moments {a:.3e}, {b:.3e}, \
                 {c:.3e}); the engine cannot invert it in f32"
            )));
        }
        if a + b < c - tol || a + c < b - tol || b + c < a - tol {
            return Err(err(format!(
                "inertia violates the triangle inequality (principal moments {a:.3e}, {b:.3e}, {c:.3e})"
            )));
        }
    }
    let in_link = pose(&i.origin);
    let placed = frame * in_link;
    let r = placed.rotation.to_rotation_matrix();
    Ok(Inertial {
        mass: m,
        com: placed.translation.vector,
        inertia: r.matrix() * local * r.matrix().transpose(),
    })
}

/// Two rigidly joined mass distributions as one (parallel-axis theorem).
pub fn combine(a: &Inertial, b: &Inertial) -> Inertial {
    let mass = a.mass + b.mass;
    if mass <= 0.0 {
        return Inertial::massless();
    }
    let com = (a.com * a.mass + b.com * b.mass) / mass;
    let shift = |i: &Inertial| {
        let r = i.com - com;
        i.inertia + i.mass * (Matrix3::identity() * r.norm_squared() - r * r.transpose())
    };
    Inertial {
        mass,
        com,
        inertia: shift(a) + shift(b),
    }
}

pub fn material_color(urdf: &urdf_rs::Robot, material: &urdf_rs::Material) -> Option<[f64; 4]> {
    material.color.as_ref().map(|c| *c.rgba).or_else(|| {
        urdf.materials
            .iter()
            .find(|m| m.name == material.name)
            .and_then(|m| m.color.as_ref())
            .map(|c| *c.rgba)
    })
}

/// The shapes of a link's `<visual>`, placed by `frame` and coloured by its material.
pub fn visual_shapes(
    urdf: &urdf_rs::Robot,
    link: &str,
    visual: &urdf_rs::Visual,
    frame: &Isometry3<f64>,
    meshes: Option<&MeshSource>,
) -> Result<Vec<Shape>, UrdfProblem> {
    let color = visual
        .material
        .as_ref()
        .and_then(|m| material_color(urdf, m))
        .map(|c| c.map(|v| v as f32));
    let element = Element {
        link,
        kind: ElementKind::Visual,
    };
    shapes(element, &visual.geometry, frame * pose(&visual.origin), color, meshes)
}

/// Which element of which link a shape comes from (for messages).
#[derive(Clone, Copy)]
pub struct Element<'a> {
    pub link: &'a str,
    pub kind: ElementKind,
}

#[derive(Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    Visual,
    Collision,
}

impl std::fmt::Display for Element<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.kind {
            ElementKind::Visual => "visual",
            ElementKind::Collision => "collision",
        };
        write!(f, "link '{}' <{kind}>", self.link)
    }
}

/// The shapes of one `<visual>` or `<collision>`: one primitive, or a mesh file's
/// triangles (a visual mesh as one shape per colour the file gives, a collision mesh as one).
pub fn shapes(
    element: Element,
    geometry: &urdf_rs::Geometry,
    origin: Isometry3<f64>,
    color: Option<[f32; 4]>,
    meshes: Option<&MeshSource>,
) -> Result<Vec<Shape>, UrdfProblem> {
    let err = |what: &str| problem(UrdfKey::File, format!("{element}: {what}"));
    // Positive also in the engine's f32, and no larger than a scene's positions.
    let positive = |v: f64| (v as f32).is_normal() && v > 0.0 && v <= MAX_POSITION;
    let geometry = match geometry {
        urdf_rs::Geometry::Box { size } if size.iter().all(|&s| positive(s)) => Geometry::Box {
            size: Vector3::from(**size),
        },
        urdf_rs::Geometry::Cylinder { radius, length } if positive(*radius) && positive(*length) => {
            Geometry::Cylinder {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } if positive(*radius) && positive(*length) => Geometry::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } if positive(*radius) => Geometry::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let err = |reason: String| problem(UrdfKey::File, format!("{element} mesh '{filename}': {reason}"));
            let Some(source) = meshes else {
                return Err(err("a URDF without a file has no folder to look for meshes in".into()));
            };
            let file = resolve(filename, source.urdf, source.packages).map_err(|u| err(u.to_string()))?;
            let parts = load_mesh(&file, scale.as_ref().map_or([1.0; 3], |s| **s)).map_err(err)?;
            let parts = match element.kind {
                ElementKind::Visual => parts,
                ElementKind::Collision => vec![TriangleMesh::merged(&parts)],
            };
            return Ok(parts
                .into_iter()
                .map(|part| Shape {
                    geometry: Geometry::Mesh(part),
                    origin,
                    color,
                })
                .collect());
        }
        _ => {
            return Err(err(&format!(
                "a shape has a size that is not positive or is larger than {MAX_POSITION} m"
            )));
        }
    };
    Ok(vec![Shape {
        geometry,
        origin,
        color,
    }])
}
