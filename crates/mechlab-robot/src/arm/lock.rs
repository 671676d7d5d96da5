//! The joints that do not move with the arm: those `robot.locked_joints` holds at a
//! value, side branches (fingers, another arm) locked where their zero or `<mimic>`
//! puts them, and the joints above the base link.

use std::collections::{HashMap, HashSet};

use urdf_rs::JointType::{self, Continuous, Prismatic, Revolute};

use super::chain::{Chain, Placement, is_movable};
use super::{UrdfKey, UrdfProblem, problem};
use crate::problems::Problems;
use crate::tree::{Tree, joint_motion, pose, type_name};
use mechlab_input::names::listed_closest;
use mechlab_input::shown;

/// Whether `position` lies within the joint's limits (a continuous joint has none).
fn within_limits(joint: &urdf_rs::Joint, position: f64) -> bool {
    let tolerance = 1e-12;
    joint.joint_type == Continuous
        || (joint.limit.lower - tolerance..=joint.limit.upper + tolerance).contains(&position)
}

/// The joints `robot.locked_joints` holds, at their values.
pub(super) struct Locks<'a> {
    values: HashMap<&'a str, f64>,
}

impl<'a> Locks<'a> {
    /// The held joints of `list`: each a revolute, continuous or prismatic joint of the
    /// tree, at a value within its limits. Every problem is reported.
    pub fn new(tree: &Tree<'a>, list: &[(String, f64)]) -> Result<Self, UrdfProblem> {
        let mut values = HashMap::new();
        let mut problems = Problems::default();
        for (name, value) in list {
            let Some(joint) = tree.joint(name) else {
                problems.push(format!(
                    "no <joint name=\"{name}\">; {}",
                    listed_closest(name, "joints", tree.joint_names())
                ));
                continue;
            };
            if !matches!(joint.joint_type, Revolute | Continuous | Prismatic) {
                problems.push(format!(
                    "joint '{name}' is {}; only revolute, continuous and prismatic joints are held at a value",
                    type_name(&joint.joint_type)
                ));
            } else if !within_limits(joint, *value) {
                problems.push(format!(
                    "joint '{name}' = {} lies outside its limits [{}, {}]",
                    shown(*value),
                    shown(joint.limit.lower),
                    shown(joint.limit.upper)
                ));
            }
            values.insert(joint.name.as_str(), *value);
        }
        problems
            .into_result()
            .map_err(|reason| problem(UrdfKey::LockedJoints, reason))?;
        Ok(Locks { values })
    }

    /// The value `joint` is held at, if it is held.
    pub fn value(&self, joint: &urdf_rs::Joint) -> Option<f64> {
        self.values.get(joint.name.as_str()).copied()
    }
}

/// How a joint follows another through `<mimic>` (directly or along a chain of them):
/// position = multiplier * position(leader) + offset; a joint without one, or held,
/// is its own leader.
#[derive(Clone, Copy)]
struct Follows<'a> {
    multiplier: f64,
    offset: f64,
    leader: &'a urdf_rs::Joint,
}

/// The `<mimic>` chains of the joints that do not move, each joint's resolved once.
pub(super) struct Mimics<'a, 't> {
    tree: &'t Tree<'a>,
    locks: &'t Locks<'a>,
    /// The joints of the arm's chain that are not held, which no locked joint may follow.
    chain: HashSet<&'a str>,
    resolved: HashMap<&'a str, Follows<'a>>,
}

impl<'a, 't> Mimics<'a, 't> {
    pub fn new(tree: &'t Tree<'a>, chain: &Chain<'a>, locks: &'t Locks<'a>) -> Self {
        let chain = chain
            .joints
            .iter()
            .filter(|j| locks.value(j).is_none())
            .map(|j| j.name.as_str())
            .collect();
        Mimics {
            tree,
            locks,
            chain,
            resolved: HashMap::new(),
        }
    }

    /// Whom `joint` follows, or why it cannot follow anyone.
    fn follows(&mut self, joint: &'a urdf_rs::Joint) -> Result<Follows<'a>, String> {
        let mut path: Vec<&'a urdf_rs::Joint> = Vec::new();
        let mut on_path: HashSet<&str> = HashSet::new();
        let mut current = joint;
        let end = loop {
            if let Some(known) = self.resolved.get(current.name.as_str()) {
                break *known;
            }
            let own = Follows {
                multiplier: 1.0,
                offset: 0.0,
                leader: current,
            };
            let Some(mimic) = current.mimic.as_ref().filter(|_| self.locks.value(current).is_none()) else {
                break own;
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

    /// Where a joint that does not move is locked: at its value in `robot.locked_joints`;
    /// else at its zero, or, with a `<mimic>`, at the position the mimic gives with the
    /// joint it follows at its value or zero. A joint that cannot be locked so is an
    /// error naming it.
    fn locked_position(&mut self, joint: &'a urdf_rs::Joint) -> Result<f64, String> {
        if let Some(value) = self.locks.value(joint) {
            return Ok(value);
        }
        let err = |reason: String| {
            format!(
                "joint '{}' moves side-branch link '{}' and cannot be locked: {reason}",
                joint.name, joint.child.link
            )
        };
        let Follows {
            multiplier,
            offset,
            leader,
        } = self.follows(joint).map_err(err)?;
        for j in [joint, leader] {
            if !matches!(j.joint_type, Revolute | Continuous | Prismatic) {
                return Err(err(format!(
                    "'{}' is {}; only revolute, continuous and prismatic side branches can be locked",
                    j.name,
                    type_name(&j.joint_type)
                )));
            }
        }
        let leader_at = match self.locks.value(leader) {
            Some(value) => value,
            None if within_limits(leader, 0.0) => 0.0,
            None => {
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
        };
        let position = offset + multiplier * leader_at;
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
}

/// Whether a joint has no single position to be held at (floating, planar): above
/// the base it stays at its origin.
fn is_free(joint: &urdf_rs::Joint) -> bool {
    matches!(
        joint.joint_type,
        JointType::Floating | JointType::Planar | JointType::Spherical
    )
}

/// The links above the base link (when it is not the root) join the fixed base,
/// their joints locked as side branches are; problems go to `problems`.
pub(super) fn place_above<'a>(
    tree: &Tree<'a>,
    chain: &Chain<'a>,
    placement: &mut Placement<'a>,
    mimics: &mut Mimics<'a, '_>,
    problems: &mut Problems,
) {
    let mut link = chain.base;
    while let Some(joint) = tree.parent_joint(link) {
        let position = if is_movable(joint) && !is_free(joint) {
            problems.note(mimics.locked_position(joint)).unwrap_or(0.0)
        } else {
            0.0
        };
        let above = (pose(&joint.origin) * joint_motion(joint, position)).inverse();
        let parent = joint.parent.link.as_str();
        placement.insert(parent, 0, placement.frame_of[link] * above);
        link = parent;
    }
}

/// Side branches join the body they hang from: fixed ones as they are, the others
/// locked at [`Mimics::locked_position`]; problems go to `problems`. Links of a
/// tree that never reaches the chain are left out.
pub(super) fn place_branches<'a>(
    tree: &Tree<'a>,
    placement: &mut Placement<'a>,
    mimics: &mut Mimics<'a, '_>,
    problems: &mut Problems,
) {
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
                let position = problems.note(mimics.locked_position(joint)).unwrap_or(0.0);
                frame *= joint_motion(joint, position);
            }
            placement.insert(child, body, frame);
            placed.push(child);
        }
    }
}
