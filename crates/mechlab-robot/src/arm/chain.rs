//! The arm's chain: the joints from the base link to the tool-point link, which of
//! them move, and the rigid bodies they join.

use std::collections::HashMap;

use nalgebra::{Isometry3, Unit, Vector3};
use urdf_rs::JointType;

use super::lock::Locks;
use super::{ArmRequest, UrdfKey, UrdfProblem, in_file, problem};
use crate::problems::Problems;
use crate::tree::{Tree, joint_motion, pose, type_name};
use mechlab_input::names::listed_closest;
use mechlab_input::shown;
use mechlab_kinematics::{Joint, SUPPORTED_JOINT_COUNTS};

/// The least velocity limit of an arm's joint [rad/s].
pub const MIN_JOINT_VELOCITY: f64 = 1e-3;

/// Whether a joint is other than fixed.
pub(super) fn is_movable(joint: &urdf_rs::Joint) -> bool {
    joint.joint_type != JointType::Fixed
}

/// The joints from `base` down to `tcp`, in order.
pub(super) struct Chain<'a> {
    pub base: &'a str,
    pub tcp: &'a str,
    pub joints: Vec<&'a urdf_rs::Joint>,
}

/// The link `name` of the tree, or the key's error listing the links closest first.
fn known_link<'a>(tree: &Tree<'a>, name: &str, key: UrdfKey) -> Result<&'a str, UrdfProblem> {
    tree.link(name).map(|link| link.name.as_str()).map_err(|reason| {
        problem(
            key,
            format!("{reason}; {}", listed_closest(name, "links", tree.link_names())),
        )
    })
}

/// The chain `request` names: from `base_link` (by default the root above
/// `tcp_link`) to `tcp_link`.
pub(super) fn select<'a>(tree: &Tree<'a>, request: &ArmRequest) -> Result<Chain<'a>, UrdfProblem> {
    let tcp = known_link(tree, request.tcp_link, UrdfKey::TcpLink)?;
    let (root, joints) = tree.chain_to(tcp).map_err(in_file)?;
    let Some(name) = request.base_link else {
        return Ok(Chain {
            base: root,
            tcp,
            joints,
        });
    };
    let base = known_link(tree, name, UrdfKey::BaseLink)?;
    if let Some(start) = joints.iter().position(|j| j.parent.link == base) {
        return Ok(Chain {
            base,
            tcp,
            joints: joints[start..].to_vec(),
        });
    }
    let above: Vec<&str> = std::iter::once(root)
        .chain(joints.iter().map(|j| j.child.link.as_str()))
        .filter(|link| *link != tcp)
        .collect();
    Err(problem(
        UrdfKey::BaseLink,
        format!(
            "link '{base}' is not above tcp_link '{tcp}'; the links above it, from the root: {}",
            above.join(", ")
        ),
    ))
}

/// Which rigid body each URDF link belongs to (0 = base, i + 1 = moved by
/// joint i) and the pose of the link's frame in that body's frame.
pub(super) struct Placement<'a> {
    pub body_of: HashMap<&'a str, usize>,
    pub frame_of: HashMap<&'a str, Isometry3<f64>>,
}

impl<'a> Placement<'a> {
    pub fn insert(&mut self, link: &'a str, body: usize, frame: Isometry3<f64>) {
        self.body_of.insert(link, body);
        self.frame_of.insert(link, frame);
    }
}

impl<'a> Chain<'a> {
    /// Whether `joint` of the chain moves: neither fixed nor held.
    pub fn moves(joint: &urdf_rs::Joint, locks: &Locks) -> bool {
        is_movable(joint) && locks.value(joint).is_none()
    }

    /// The names of the rigid bodies: the base link, then each moving joint's child.
    pub fn body_names(&self, locks: &Locks) -> Vec<&'a str> {
        std::iter::once(self.base)
            .chain(
                self.joints
                    .iter()
                    .filter(|j| Self::moves(j, locks))
                    .map(|j| j.child.link.as_str()),
            )
            .collect()
    }

    /// The chain's moving joints are revolute or continuous, independent, and as
    /// many as the model may have.
    pub fn check(&self, locks: &Locks) -> Result<(), UrdfProblem> {
        let (base, tcp) = (self.base, self.tcp);
        let on_chain = |j: &urdf_rs::Joint| format!("joint '{}' on the chain from '{base}' to '{tcp}'", j.name);
        let moving: Vec<&urdf_rs::Joint> = self.joints.iter().copied().filter(|j| Self::moves(j, locks)).collect();
        if let Some(j) = moving
            .iter()
            .find(|j| !matches!(j.joint_type, JointType::Revolute | JointType::Continuous))
        {
            let remedy = if j.joint_type == JointType::Prismatic {
                format!("hold it at a value with robot.locked_joints = {{ {} = ... }}", j.name)
            } else {
                format!("start the arm below it with robot.base_link = \"{}\"", j.child.link)
            };
            return Err(problem(
                UrdfKey::TcpLink,
                format!(
                    "{} is {}; the chain to the tool point may hold only revolute, continuous and fixed joints: \
                     {remedy}",
                    on_chain(j),
                    type_name(&j.joint_type)
                ),
            ));
        }
        if let Some(j) = moving.iter().find(|j| j.mimic.is_some()) {
            return Err(problem(
                UrdfKey::TcpLink,
                format!(
                    "{} has a <mimic>; the arm's joints must move independently",
                    on_chain(j)
                ),
            ));
        }
        if !SUPPORTED_JOINT_COUNTS.contains(&moving.len()) {
            let hint = if moving.len() > 7 {
                "; hold the others with robot.locked_joints"
            } else {
                ""
            };
            return Err(problem(
                UrdfKey::TcpLink,
                format!(
                    "the chain from '{base}' to '{tcp}' has {} revolute or continuous joints; mechlab needs 6 or 7{hint}",
                    moving.len()
                ),
            ));
        }
        Ok(())
    }

    /// Groups the chain's links into rigid bodies (links joined by fixed or held
    /// joints are one body) and builds the model's joints; their problems go to `problems`.
    pub fn place(&self, locks: &Locks, problems: &mut Problems) -> (Placement<'a>, Vec<Joint>) {
        let mut placement = Placement {
            body_of: HashMap::new(),
            frame_of: HashMap::new(),
        };
        placement.insert(self.base, 0, Isometry3::identity());
        let mut joints: Vec<Joint> = Vec::with_capacity(self.joints.len());
        let mut body = 0;
        for joint in &self.joints {
            let child = joint.child.link.as_str();
            let in_body = placement.frame_of[joint.parent.link.as_str()] * pose(&joint.origin);
            if let Some(value) = locks.value(joint) {
                placement.insert(child, body, in_body * joint_motion(joint, value));
            } else if is_movable(joint) {
                joints.extend(problems.note(chain_joint(joint, in_body)));
                body += 1;
                placement.insert(child, body, Isometry3::identity());
            } else {
                placement.insert(child, body, in_body);
            }
        }
        (placement, joints)
    }
}

/// A joint of the chain: revolute (finite limits) or continuous (none: -inf, +inf); its
/// numbers are in range (see [`crate::values::check_values`]).
fn chain_joint(joint: &urdf_rs::Joint, origin: Isometry3<f64>) -> Result<Joint, String> {
    let err = |reason: String| format!("joint '{}': {reason}", joint.name);
    // A direction: see Tree::new.
    let axis = Vector3::from(*joint.axis.xyz);
    let limit = &joint.limit;
    let (lower, upper) = if joint.joint_type == JointType::Continuous {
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
