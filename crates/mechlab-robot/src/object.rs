//! Articulated objects from URDF (PartNet-Mobility / SAPIEN style), read into a plain
//! description of the one joint that opens.
//!
//! Every other moving joint is held at 0, or at its lower limit when 0 lies outside
//! its limits. The moving part is every link below the opening joint (through fixed
//! and held joints alike) as one rigid body with the combined mass properties of the
//! URDF. The URDF joint value 0 is "closed"; a joint whose limits lie at or below 0
//! opens towards negative values and is turned round, so that opening is positive.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Unit, Vector3};
use urdf_rs::JointType;

use crate::package::PackagePath;
use crate::shapes::{Element, ElementKind, MeshSource, shapes, visual_shapes};
use crate::tree::{Tree, pose, read_urdf, type_name};
use crate::values::check_values;
use mechlab_input::bounds::MASS_RANGE;
use mechlab_input::names::{closest_first, listed_closest};
use mechlab_input::shown;
use mechlab_kinematics::{Inertial, Shape};

/// Largest object URDF mechlab reads [bytes]; meshes live in files of their own.
pub const MAX_OBJECT_URDF_BYTES: u64 = 4 << 20;

/// Which scene key an object problem belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectKey {
    /// The file itself (`mechanism.urdf`).
    Urdf,
    /// The opening joint (`mechanism.joint`).
    Joint,
    /// The link the handle is given in (`mechanism.handle_link`).
    HandleLink,
}

/// Why an object URDF cannot be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjectProblem {
    pub key: ObjectKey,
    pub reason: String,
}

/// What to read of an object URDF.
pub struct ObjectRequest<'a> {
    pub urdf: &'a Path,
    /// The joint that opens.
    pub joint: &'a str,
    /// Pose of the root link in the world.
    pub base: Isometry3<f64>,
    /// The link whose frame the handle is given in; by default the joint's child.
    pub handle_link: Option<&'a str>,
}

/// One link of an articulated object, to draw and to collide.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectLink {
    pub name: String,
    /// Whether it moves with the opening joint (else it is part of the fixed frame).
    pub moving: bool,
    /// Visual shapes, world frame with the mechanism closed.
    pub visuals: Vec<Shape>,
    /// Collision shapes (`<collision>`), world frame with the mechanism closed.
    pub collisions: Vec<Shape>,
}

/// The `<limit>` of the opening joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    /// As travel from closed, opening positive [m or rad].
    pub travel: [f64; 2],
}

/// An object whose joint opens, world frame, closed.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The opening joint for messages: `FILE: <joint name="NAME">`.
    pub element: String,
    /// Opening direction (sliding) or hinge axis (turning), opening positive.
    pub axis: Unit<Vector3<f64>>,
    /// A point of the hinge axis, for a joint that turns; `None` for one that slides.
    pub hinge: Option<Vector3<f64>>,
    /// `None` for a continuous joint.
    pub limits: Option<JointLimits>,
    /// The frame of the handle's link.
    pub handle_frame: Isometry3<f64>,
    /// The moving part's mass properties.
    pub inertial: Inertial,
    /// The joint's `<dynamics>` friction [N or N m] and damping.
    pub friction: f64,
    pub damping: f64,
    pub links: Vec<ObjectLink>,
}

/// Reads the object URDF of `request` and describes its opening joint.
pub fn read_object(request: &ObjectRequest) -> Result<Object, ObjectProblem> {
    let in_urdf = |reason: String| ObjectProblem {
        key: ObjectKey::Urdf,
        reason,
    };
    let urdf = read_urdf(request.urdf, MAX_OBJECT_URDF_BYTES).map_err(in_urdf)?;
    let file = request.urdf.display().to_string();
    let in_file = |reason: String| in_urdf(format!("{file}: {reason}"));
    check_values(&urdf).map_err(in_file)?;
    let tree = Tree::new(&urdf).map_err(in_file)?;
    one_tree(&tree).map_err(in_file)?;
    let joint = opening_joint(&tree, &file, request.joint)?;
    let element = format!("{file}: <joint name=\"{}\">", joint.name);
    let at_joint = |reason: String| ObjectProblem {
        key: ObjectKey::Joint,
        reason: format!("{element}: {reason}"),
    };
    // Every link where it is with the object closed.
    let poses = tree.poses(
        request.base,
        |j| if j.name == joint.name { 0.0 } else { held_position(j) },
    );
    let moving = tree.subtree(joint);
    let joint_frame = poses[joint.parent.link.as_str()] * pose(&joint.origin);
    let limits = (joint.joint_type != JointType::Continuous).then_some([joint.limit.lower, joint.limit.upper]);
    let flipped = limits.is_some_and(|[lower, upper]| lower < upper && upper <= 0.0);
    let direction = joint_frame.rotation * Vector3::from(*joint.axis.xyz);
    let axis = Unit::new_normalize(if flipped { -direction } else { direction });

    let (inertial, moving_names) = moving_part(&tree, &moving, &poses).map_err(|problem| match problem {
        Part::Urdf(reason) => in_file(reason),
        Part::Joint(reason) => at_joint(reason),
    })?;
    let handle_link = request.handle_link.unwrap_or(&joint.child.link);
    let at_handle = |reason: String| ObjectProblem {
        key: ObjectKey::HandleLink,
        reason: format!("{file}: {reason}"),
    };
    tree.link(handle_link).map_err(|reason| {
        at_handle(format!(
            "{reason}; {}",
            listed_closest(handle_link, "links", tree.link_names())
        ))
    })?;
    if !moving.contains(handle_link) {
        return Err(at_handle(format!(
            "<link name=\"{handle_link}\"> does not move with <joint name=\"{}\">; the links it moves: {moving_names}",
            joint.name
        )));
    }
    // In range: see check_values.
    let dynamics = joint.dynamics.clone().unwrap_or_default();
    Ok(Object {
        element,
        axis,
        hinge: (joint.joint_type != JointType::Prismatic).then_some(joint_frame.translation.vector),
        limits: limits.map(|[lower, upper]| JointLimits {
            lower,
            upper,
            travel: if flipped { [-upper, -lower] } else { [lower, upper] },
        }),
        handle_frame: poses[handle_link],
        inertial,
        friction: dynamics.friction,
        damping: dynamics.damping,
        links: object_links(&urdf, request.urdf, &moving, &poses).map_err(in_file)?,
    })
}

/// A problem of the moving part: in the URDF's elements, or of the joint's links as a whole.
enum Part {
    Urdf(String),
    Joint(String),
}

/// The mass properties of the `moving` links as one body, world frame, and their names.
fn moving_part(
    tree: &Tree,
    moving: &HashSet<&str>,
    poses: &HashMap<&str, Isometry3<f64>>,
) -> Result<(Inertial, String), Part> {
    let inertial = tree.lumped_inertial(moving, poses).map_err(Part::Urdf)?;
    let names: Vec<&str> = tree
        .urdf
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|name| moving.contains(name))
        .collect();
    let names = names.join(", ");
    if inertial.mass <= 0.0 {
        return Err(Part::Joint(format!(
            "the links it moves ({names}) have no mass; give them an <inertial>"
        )));
    }
    if inertial.mass > MASS_RANGE.1 {
        return Err(Part::Joint(format!(
            "the links it moves ({names}) weigh {} kg together, more than {} kg",
            shown(inertial.mass),
            shown(MASS_RANGE.1)
        )));
    }
    Ok((inertial, names))
}

/// An object is one tree: one root, and no link on a cycle of joints.
fn one_tree(tree: &Tree) -> Result<(), String> {
    match tree.roots().as_slice() {
        [_] if tree.has_cycle() => Err("the joints form a cycle".into()),
        [_] => Ok(()),
        [] => Err("has no root link (no <link> at all, or the joints form a cycle)".into()),
        many => Err(format!(
            "links {} have no parent joint; an object must be one tree",
            many.join(", ")
        )),
    }
}

/// The joint named `name`: prismatic, revolute or continuous.
fn opening_joint<'a>(tree: &Tree<'a>, file: &str, name: &str) -> Result<&'a urdf_rs::Joint, ObjectProblem> {
    let at_joint = |reason: String| ObjectProblem {
        key: ObjectKey::Joint,
        reason: format!("{file}: {reason}"),
    };
    let Some(joint) = tree.joint(name) else {
        let closest = closest_first(name, tree.joint_names());
        let names: Vec<String> = closest
            .iter()
            .filter_map(|n| tree.joint(n))
            .map(|j| format!("{} ({})", j.name, type_name(&j.joint_type)))
            .collect();
        let more = if names.len() < tree.urdf.joints.len() {
            format!(" ({} in all)", tree.urdf.joints.len())
        } else {
            String::new()
        };
        return Err(at_joint(format!(
            "no <joint name=\"{name}\">; its joints, closest first: {}{more}",
            names.join(", ")
        )));
    };
    match joint.joint_type {
        JointType::Prismatic | JointType::Revolute | JointType::Continuous => Ok(joint),
        ref other => Err(at_joint(format!(
            "<joint name=\"{name}\"> is {}; a mechanism opens a prismatic, revolute or continuous joint",
            type_name(other)
        ))),
    }
}

/// Where a joint that does not open is held: at 0, or at its lower limit when 0 is outside its limits.
fn held_position(joint: &urdf_rs::Joint) -> f64 {
    let limit = &joint.limit;
    match joint.joint_type {
        JointType::Revolute | JointType::Prismatic if !(limit.lower..=limit.upper).contains(&0.0) => limit.lower,
        _ => 0.0,
    }
}

/// Every link with its visual and collision shapes placed in the world; meshes are looked for
/// beside `path` (relative paths, `file://`, and `package://` in the folders above it).
fn object_links(
    urdf: &urdf_rs::Robot,
    path: &Path,
    moving: &HashSet<&str>,
    poses: &HashMap<&str, Isometry3<f64>>,
) -> Result<Vec<ObjectLink>, String> {
    let packages = PackagePath::from_environment(&[]);
    let meshes = MeshSource {
        urdf: path,
        packages: &packages,
    };
    urdf.links
        .iter()
        .map(|link| {
            let frame = poses[link.name.as_str()];
            let visuals = link
                .visual
                .iter()
                .map(|visual| visual_shapes(urdf, &link.name, visual, &frame, Some(&meshes)))
                .collect::<Result<Vec<Vec<_>>, String>>()?
                .into_iter()
                .flatten()
                .collect();
            let element = Element {
                link: &link.name,
                kind: ElementKind::Collision,
            };
            let collisions = link
                .collision
                .iter()
                .map(|c| shapes(element, &c.geometry, frame * pose(&c.origin), None, Some(&meshes)))
                .collect::<Result<Vec<Vec<_>>, String>>()?
                .into_iter()
                .flatten()
                .collect();
            Ok(ObjectLink {
                name: link.name.clone(),
                moving: moving.contains(link.name.as_str()),
                visuals,
                collisions,
            })
        })
        .collect()
}
