//! Mechanisms from articulated-object URDFs (PartNet-Mobility / SAPIEN style).
//!
//! One joint of the object opens (`mechanism.joint`); every other movable joint is
//! held at 0, or at its lower limit when 0 lies outside its limits. The moving part
//! is every link below the opening joint (through fixed and held joints alike) as
//! one rigid body with the combined mass properties of the URDF. The URDF joint
//! value 0 is "closed"; a joint whose limits lie at or below 0 opens towards
//! negative values and is flipped, so that opening is positive.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::JointType;

use super::reader::Section;
use super::{
    MASS_RANGE, Mechanism, MechanismKind, ObjectLink, check_handle_radius, magnitude, range_problem, read_range,
};
use crate::error::InputError;
use crate::error::shown;
use crate::robot::{Inertial, rotation_from_rpy};
use crate::robot::{PackagePath, plain_path};
use mechlab_robot::urdf::{
    MeshSource, all_finite, check_values, combine, link_inertial, parse_urdf, pose, visual_shapes,
};

/// Largest object URDF mechlab reads [bytes]; meshes live in files of their own.
pub const MAX_OBJECT_URDF_BYTES: u64 = 4 << 20;

/// The v1 keys whose values an object's URDF gives instead.
const FROM_URDF: [&str; 5] = ["kind", "axis", "hinge", "mass", "inertia"];

/// The keys, besides `urdf`, that only a mechanism from URDF has.
pub(super) const OBJECT_KEYS: [&str; 4] = ["joint", "base_position", "base_rpy", "handle_link"];

/// Reads `[mechanism]` with `urdf` given; `scene` is the scene file's path.
pub(super) fn read_object(scene: &Path, s: &Section) -> Result<Mechanism, InputError> {
    if let Some(key) = FROM_URDF.iter().find(|k| s.table().contains_key(**k)) {
        return Err(s.error(key, "comes from the URDF when mechanism.urdf is given; remove it"));
    }
    let file = s.required("urdf", s.string("urdf")?)?;
    if file.trim().is_empty() {
        return Err(s.error("urdf", "must name a file"));
    }
    let path =
        plain_path(&file, scene.parent().unwrap_or(Path::new(""))).map_err(|u| s.error("urdf", u.to_string()))?;
    let joint_name = s.required("joint", s.string("joint")?)?;
    let base_position = s.vector3("base_position")?.unwrap_or_else(Vector3::zeros);
    let rpy = s.vector3("base_rpy")?.unwrap_or_else(Vector3::zeros);
    let handle_point = s.required("handle", s.vector3("handle")?)?;
    let handle_link = s.string("handle_link")?;

    let urdf = read_urdf(&path).map_err(|reason| s.error("urdf", reason))?;
    let file = path.display().to_string();
    let in_urdf = |reason: String| s.error("urdf", format!("{file}: {reason}"));
    check_values(&urdf).map_err(in_urdf)?;
    let tree = Tree::new(&urdf).map_err(in_urdf)?;
    let object = Object {
        s,
        file: &file,
        joint: opening_joint(s, &file, &urdf, &joint_name)?,
    };
    let joint = object.joint;
    let revolute = joint.joint_type != JointType::Prismatic;

    // Every link where it is with the object closed.
    let base = Isometry3::from_parts(
        Translation3::from(base_position),
        rotation_from_rpy([rpy.x, rpy.y, rpy.z]),
    );
    let poses = tree.poses(base, |j| if j.name == joint_name { 0.0 } else { held_position(j) });
    let moving = tree.subtree(joint);
    let joint_frame = poses[joint.parent.link.as_str()] * pose(&joint.origin);
    let (axis, range) = object.opening(&joint_frame)?;

    let inertial = moving_inertial(&urdf, &moving, &poses).map_err(in_urdf)?;
    let moving_names: Vec<&str> = urdf
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|name| moving.contains(name))
        .collect();
    let moving_names = moving_names.join(", ");
    if inertial.mass <= 0.0 {
        return Err(object.joint_error(format!(
            "the links it moves ({moving_names}) have no mass; give them an <inertial>"
        )));
    }
    if inertial.mass > MASS_RANGE.1 {
        return Err(object.joint_error(format!(
            "the links it moves ({moving_names}) weigh {} kg together, more than {} kg",
            shown(inertial.mass),
            shown(MASS_RANGE.1)
        )));
    }
    let handle_link = handle_link.unwrap_or_else(|| joint.child.link.clone());
    let Some(handle_frame) = poses.get(handle_link.as_str()) else {
        return Err(s.error("handle_link", format!("{file}: no <link name=\"{handle_link}\">")));
    };
    if !moving.contains(handle_link.as_str()) {
        return Err(s.error(
            "handle_link",
            format!(
                "{file}: <link name=\"{handle_link}\"> does not move with <joint name=\"{joint_name}\">; the links it moves: {moving_names}"
            ),
        ));
    }
    // In range: see check_values.
    let dynamics = joint.dynamics.clone().unwrap_or_default();
    let mut mechanism = Mechanism {
        kind: if revolute {
            MechanismKind::Revolute {
                hinge: joint_frame.translation.vector,
            }
        } else {
            MechanismKind::Prismatic
        },
        axis,
        handle: handle_frame.transform_point(&handle_point.into()).coords,
        mass: inertial.mass,
        inertia: 0.0,
        com: inertial.com,
        inertia_tensor: inertial.inertia,
        range,
        friction: magnitude(s, "friction")?.unwrap_or(dynamics.friction),
        damping: magnitude(s, "damping")?.unwrap_or(dynamics.damping),
        spring: magnitude(s, "spring")?.unwrap_or(0.0),
        latch: None,
        play: 0.0,
        links: object_links(&urdf, &path, &moving, &poses).map_err(in_urdf)?,
        urdf: Some(path.clone()),
    };
    if revolute {
        check_handle_radius(s, &mechanism)?;
        let r = inertial.com - mechanism.body_origin();
        let about_pivot =
            inertial.inertia + inertial.mass * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
        mechanism.inertia = axis.dot(&(about_pivot * axis.into_inner()));
    }
    Ok(mechanism)
}

/// The joint named `name`: prismatic, revolute or continuous.
fn opening_joint<'a>(
    s: &Section,
    file: &str,
    urdf: &'a urdf_rs::Robot,
    name: &str,
) -> Result<&'a urdf_rs::Joint, InputError> {
    let Some(joint) = urdf.joints.iter().find(|j| j.name == name) else {
        let names: Vec<String> = urdf
            .joints
            .iter()
            .map(|j| format!("{} ({})", j.name, type_name(&j.joint_type)))
            .collect();
        return Err(s.error(
            "joint",
            format!("{file}: no <joint name=\"{name}\">; its joints: {}", names.join(", ")),
        ));
    };
    match joint.joint_type {
        JointType::Prismatic | JointType::Revolute | JointType::Continuous => Ok(joint),
        ref other => Err(s.error(
            "joint",
            format!(
                "{file}: <joint name=\"{name}\"> is {}; a mechanism opens a prismatic, revolute or continuous joint",
                type_name(other)
            ),
        )),
    }
}

/// The opening joint of an object URDF, for the questions that concern it alone.
struct Object<'a> {
    s: &'a Section<'a>,
    file: &'a str,
    joint: &'a urdf_rs::Joint,
}

impl Object<'_> {
    /// An error on `mechanism.joint` about the joint's element.
    fn joint_error(&self, reason: String) -> InputError {
        let (file, name) = (self.file, &self.joint.name);
        self.s
            .error("joint", format!("{file}: <joint name=\"{name}\">: {reason}"))
    }

    /// The opening direction or hinge axis (world, with the joint's frame `joint_frame`
    /// when closed) and the travel from closed: `range`, else the joint's `<limit>`.
    /// Opening is positive: a joint whose limits lie at or below 0 is turned round.
    fn opening(&self, joint_frame: &Isometry3<f64>) -> Result<(Unit<Vector3<f64>>, [f64; 2]), InputError> {
        let joint = self.joint;
        let revolute = joint.joint_type != JointType::Prismatic;
        let limits = (joint.joint_type != JointType::Continuous).then_some([joint.limit.lower, joint.limit.upper]);
        let flipped = limits.is_some_and(|[lower, upper]| lower < upper && upper <= 0.0);
        let direction = joint_frame.rotation * Vector3::from(*joint.axis.xyz);
        let axis = Unit::new_normalize(if flipped { -direction } else { direction });
        if let Some(range) = read_range(self.s, revolute)? {
            return Ok((axis, range));
        }
        let Some([lower, upper]) = limits else {
            let (file, name) = (self.file, &joint.name);
            return Err(self.s.error(
                "range",
                format!("{file}: <joint name=\"{name}\"> is continuous, without limits: give the travel to open"),
            ));
        };
        let range = if flipped { [-upper, -lower] } else { [lower, upper] };
        match range_problem(range, revolute) {
            Some(reason) => Err(self.joint_error(format!(
                "<limit lower=\"{}\" upper=\"{}\">, as travel from the closed position 0 (opening positive) [{}, {}]: \
                 {reason}; or set mechanism.range",
                shown(lower),
                shown(upper),
                shown(range[0]),
                shown(range[1])
            ))),
            None => Ok((axis, range)),
        }
    }
}

/// Reads and parses an object URDF of at most [`MAX_OBJECT_URDF_BYTES`].
fn read_urdf(path: &Path) -> Result<urdf_rs::Robot, String> {
    let text = crate::files::read_capped(path, MAX_OBJECT_URDF_BYTES)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_urdf(path, &text)
}

fn type_name(joint_type: &JointType) -> String {
    format!("{joint_type:?}").to_lowercase()
}

/// Where a joint that does not open is held: at 0, or at its lower limit when 0 is outside its limits.
fn held_position(joint: &urdf_rs::Joint) -> f64 {
    let limit = &joint.limit;
    match joint.joint_type {
        JointType::Revolute | JointType::Prismatic if !(limit.lower..=limit.upper).contains(&0.0) => limit.lower,
        _ => 0.0,
    }
}

/// The motion of a joint at position `q`, in its frame.
fn joint_motion(joint: &urdf_rs::Joint, q: f64) -> Isometry3<f64> {
    let axis = Unit::new_normalize(Vector3::from(*joint.axis.xyz));
    match joint.joint_type {
        JointType::Revolute | JointType::Continuous => {
            Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, q))
        }
        JointType::Prismatic => Isometry3::translation(axis.x * q, axis.y * q, axis.z * q),
        _ => Isometry3::identity(),
    }
}

/// The kinematic tree of an object's URDF: one root, each other link with one parent joint.
struct Tree<'a> {
    /// Link names, parents before children.
    order: Vec<&'a str>,
    parent: HashMap<&'a str, &'a urdf_rs::Joint>,
}

impl<'a> Tree<'a> {
    fn new(urdf: &'a urdf_rs::Robot) -> Result<Self, String> {
        let mut names = HashSet::new();
        for link in &urdf.links {
            if !names.insert(link.name.as_str()) {
                return Err(format!("two links are named '{}'", link.name));
            }
        }
        let mut parent = HashMap::new();
        let mut children: HashMap<&str, Vec<&str>> = HashMap::new();
        let mut joint_names = HashSet::new();
        for joint in &urdf.joints {
            let element = format!("<joint name=\"{}\">", joint.name);
            if !joint_names.insert(joint.name.as_str()) {
                return Err(format!("two joints are named '{}'", joint.name));
            }
            for link in [&joint.parent.link, &joint.child.link] {
                if !names.contains(link.as_str()) {
                    return Err(format!("{element} names link '{link}', which does not exist"));
                }
            }
            if parent.insert(joint.child.link.as_str(), joint).is_some() {
                return Err(format!(
                    "link '{}' is the child of more than one joint",
                    joint.child.link
                ));
            }
            children
                .entry(joint.parent.link.as_str())
                .or_default()
                .push(joint.child.link.as_str());
            let movable = matches!(
                joint.joint_type,
                JointType::Revolute | JointType::Continuous | JointType::Prismatic
            );
            let axis = Vector3::from(*joint.axis.xyz);
            if movable && !(all_finite(axis.as_slice()) && axis.norm() > 1e-9) {
                return Err(format!(
                    "{element} <axis xyz=\"{:?}\"> is not a direction",
                    *joint.axis.xyz
                ));
            }
        }
        let roots: Vec<&str> = urdf
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|name| !parent.contains_key(name))
            .collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => return Err("has no root link (no <link> at all, or the joints form a cycle)".into()),
            many => {
                return Err(format!(
                    "links {} have no parent joint; an object must be one tree",
                    many.join(", ")
                ));
            }
        };
        let mut order = vec![root];
        let mut next = 0;
        while let Some(&link) = order.get(next) {
            order.extend(children.get(link).into_iter().flatten());
            next += 1;
        }
        if order.len() < urdf.links.len() {
            return Err("the joints form a cycle".into());
        }
        Ok(Tree { order, parent })
    }

    /// World pose of every link with the root at `base` and each joint at `position(joint)`.
    fn poses(
        &self,
        base: Isometry3<f64>,
        position: impl Fn(&urdf_rs::Joint) -> f64,
    ) -> HashMap<&'a str, Isometry3<f64>> {
        let mut poses = HashMap::new();
        for &link in &self.order {
            let placed = match self.parent.get(link) {
                None => base,
                Some(joint) => {
                    poses[joint.parent.link.as_str()] * pose(&joint.origin) * joint_motion(joint, position(joint))
                }
            };
            poses.insert(link, placed);
        }
        poses
    }

    /// The links that `joint` moves: its child and everything below it.
    fn subtree(&self, joint: &urdf_rs::Joint) -> HashSet<&'a str> {
        let mut below = HashSet::new();
        for &link in &self.order {
            let inside = link == joint.child.link
                || self
                    .parent
                    .get(link)
                    .is_some_and(|p| below.contains(p.parent.link.as_str()));
            if inside {
                below.insert(link);
            }
        }
        below
    }
}

/// The mass properties of the `moving` links as one body, world frame.
fn moving_inertial(
    urdf: &urdf_rs::Robot,
    moving: &HashSet<&str>,
    poses: &HashMap<&str, Isometry3<f64>>,
) -> Result<Inertial, String> {
    let mut total = Inertial::massless();
    for link in urdf.links.iter().filter(|l| moving.contains(l.name.as_str())) {
        let part = link_inertial(link, &poses[link.name.as_str()]).map_err(|p| p.reason)?;
        total = combine(&total, &part);
    }
    Ok(total)
}

/// Every link with its visual shapes placed in the world; meshes are looked for
/// beside `path` (relative paths, `file://`, and `package://` in the folders above it).
fn object_links(
    urdf: &urdf_rs::Robot,
    path: &Path,
    moving: &HashSet<&str>,
    poses: &HashMap<&str, Isometry3<f64>>,
) -> Result<Vec<ObjectLink>, String> {
    urdf.links
        .iter()
        .map(|link| {
            let frame = poses[link.name.as_str()];
            let visuals = link
                .visual
                .iter()
                .map(|visual| {
                    let meshes = MeshSource {
                        urdf: path,
                        packages: &PackagePath::from_environment(&[]),
                    };
                    visual_shapes(urdf, &link.name, visual, &frame, Some(&meshes)).map_err(|p| p.reason)
                })
                .collect::<Result<Vec<Vec<_>>, String>>()?
                .into_iter()
                .flatten()
                .collect();
            Ok(ObjectLink {
                name: link.name.clone(),
                moving: moving.contains(link.name.as_str()),
                visuals,
            })
        })
        .collect()
}
