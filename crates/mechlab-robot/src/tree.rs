//! The kinematic tree of a URDF, for arms and articulated objects alike: parsing,
//! links and joints by name, the chain between the root and a link, link poses at
//! given joint values, and mass properties lumped into one body.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::JointType;

use crate::inertia::{combine, link_inertial, own_body_problem};
use crate::mesh::xml_nesting_problem;
use crate::problems::Problems;
use mechlab_kinematics::Inertial;

/// Fixed-axis roll, pitch, yaw (URDF and scene convention): R = Rz(yaw) Ry(pitch) Rx(roll).
pub fn rotation_from_rpy(rpy: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// An `<origin>` as a rigid transform.
pub fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        rotation_from_rpy(*p.rpy),
    )
}

pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Reads the URDF file `path` of at most `limit` bytes and parses it.
pub fn read_urdf(path: &Path, limit: u64) -> Result<urdf_rs::Robot, String> {
    let text = mechlab_input::read_capped(path, limit).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_urdf(path, &text)
}

/// Parses the text of the URDF file `path` (robot or object).
pub fn parse_urdf(path: &Path, text: &str) -> Result<urdf_rs::Robot, String> {
    let invalid = |e: &dyn std::fmt::Display| format!("{} is not valid URDF: {e}", path.display());
    if let Some(problem) = xml_nesting_problem(text.as_bytes()) {
        return Err(invalid(&problem));
    }
    urdf_rs::read_from_string(text).map_err(|e| invalid(&e))
}

/// Whether a joint moves (revolute, continuous or prismatic); planar, floating and
/// spherical joints neither open nor can be locked.
pub fn is_moving(joint: &urdf_rs::Joint) -> bool {
    matches!(
        joint.joint_type,
        JointType::Revolute | JointType::Continuous | JointType::Prismatic
    )
}

/// The name of a joint type as URDF writes it (`revolute`).
pub fn type_name(joint_type: &JointType) -> String {
    format!("{joint_type:?}").to_lowercase()
}

/// The motion of a moving joint at position `q`, in its frame (its axis is a direction:
/// see [`Tree::new`]); other joints do not move.
pub fn joint_motion(joint: &urdf_rs::Joint, q: f64) -> Isometry3<f64> {
    let axis = Unit::new_normalize(Vector3::from(*joint.axis.xyz));
    match joint.joint_type {
        JointType::Revolute | JointType::Continuous => {
            Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, q))
        }
        JointType::Prismatic => Isometry3::translation(axis.x * q, axis.y * q, axis.z * q),
        _ => Isometry3::identity(),
    }
}

/// A URDF's links and joints by name: every link has at most one parent joint, every
/// joint names links that exist, and every moving joint's axis is a direction.
pub struct Tree<'a> {
    pub urdf: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    joints: HashMap<&'a str, &'a urdf_rs::Joint>,
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
    /// The links below a root, parents before children; a link on a cycle is not among them.
    order: Vec<&'a str>,
}

impl<'a> Tree<'a> {
    /// The tree of `urdf`, or every problem that keeps it from being one.
    pub fn new(urdf: &'a urdf_rs::Robot) -> Result<Tree<'a>, String> {
        let mut problems = Problems::default();
        let mut links = HashMap::new();
        for link in &urdf.links {
            if links.insert(link.name.as_str(), link).is_some() {
                problems.push(format!("two links are named '{}'", link.name));
            }
        }
        let mut joints = HashMap::new();
        let mut parent_joint = HashMap::new();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for joint in &urdf.joints {
            if joints.insert(joint.name.as_str(), joint).is_some() {
                problems.push(format!("two joints are named '{}'", joint.name));
            }
            let missing: Vec<&String> = [&joint.parent.link, &joint.child.link]
                .into_iter()
                .filter(|name| !links.contains_key(name.as_str()))
                .collect();
            for name in &missing {
                problems.push(format!(
                    "joint '{}' names link '{name}', which does not exist",
                    joint.name
                ));
            }
            if !missing.is_empty() {
                continue;
            }
            if parent_joint.insert(joint.child.link.as_str(), joint).is_some() {
                problems.push(format!(
                    "link '{}' is the child of more than one joint",
                    joint.child.link
                ));
            }
            children.entry(joint.parent.link.as_str()).or_default().push(joint);
            let axis = Vector3::from(*joint.axis.xyz);
            if is_moving(joint) && !(all_finite(axis.as_slice()) && axis.norm() > 1e-9) {
                problems.push(format!(
                    "joint '{}': axis {:?} is not a direction",
                    joint.name, *joint.axis.xyz
                ));
            }
        }
        problems.into_result()?;
        let mut tree = Tree {
            urdf,
            links,
            joints,
            parent_joint,
            children,
            order: Vec::new(),
        };
        let mut order = tree.roots();
        let mut next = 0;
        while let Some(&link) = order.get(next) {
            order.extend(tree.children_of(link).map(|j| j.child.link.as_str()));
            next += 1;
        }
        tree.order = order;
        Ok(tree)
    }

    /// The link named `name`.
    pub fn link(&self, name: &str) -> Result<&'a urdf_rs::Link, String> {
        self.links
            .get(name)
            .copied()
            .ok_or_else(|| format!("no <link name=\"{name}\">"))
    }

    /// The joint named `name`, if there is one.
    pub fn joint(&self, name: &str) -> Option<&'a urdf_rs::Joint> {
        self.joints.get(name).copied()
    }

    /// The joint whose child is `link`, if it has one.
    pub fn parent_joint(&self, link: &str) -> Option<&'a urdf_rs::Joint> {
        self.parent_joint.get(link).copied()
    }

    /// Every link's name, in file order.
    pub fn link_names(&self) -> impl Iterator<Item = &'a str> + '_ {
        self.urdf.links.iter().map(|l| l.name.as_str())
    }

    /// Every joint's name, in file order.
    pub fn joint_names(&self) -> impl Iterator<Item = &'a str> + '_ {
        self.urdf.joints.iter().map(|j| j.name.as_str())
    }

    /// The links without a parent joint, in file order.
    pub fn roots(&self) -> Vec<&'a str> {
        self.urdf
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|name| !self.parent_joint.contains_key(name))
            .collect()
    }

    /// Whether some links lie on a cycle of joints (and so below no root).
    pub fn has_cycle(&self) -> bool {
        self.order.len() < self.urdf.links.len()
    }

    /// The joints whose parent is `link`, in file order.
    pub fn children_of(&self, link: &str) -> impl Iterator<Item = &'a urdf_rs::Joint> + '_ {
        self.children.get(link).into_iter().flatten().copied()
    }

    /// The root above `link` and the joints from it down to `link`, in order.
    pub fn chain_to(&self, link: &'a str) -> Result<(&'a str, Vec<&'a urdf_rs::Joint>), String> {
        if !self.order.contains(&link) {
            return Err("the joints form a cycle".into());
        }
        let mut chain = Vec::new();
        let mut name = link;
        while let Some(joint) = self.parent_joint.get(name) {
            chain.push(*joint);
            name = joint.parent.link.as_str();
        }
        chain.reverse();
        Ok((name, chain))
    }

    /// World pose of every link below a root, with the roots at `base` and each joint
    /// at `position(joint)`.
    pub fn poses(
        &self,
        base: Isometry3<f64>,
        position: impl Fn(&urdf_rs::Joint) -> f64,
    ) -> HashMap<&'a str, Isometry3<f64>> {
        let mut poses = HashMap::new();
        for &link in &self.order {
            let placed = match self.parent_joint.get(link) {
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
    pub fn subtree(&self, joint: &urdf_rs::Joint) -> HashSet<&'a str> {
        let mut below = HashSet::new();
        for &link in &self.order {
            let inside = link == joint.child.link
                || self
                    .parent_joint
                    .get(link)
                    .is_some_and(|p| below.contains(p.parent.link.as_str()));
            if inside {
                below.insert(link);
            }
        }
        below
    }

    /// The mass properties of the links in `group` as one rigid body, in the frame
    /// `frames` places them in; each link with mass must be one the engine could move
    /// alone (see [`own_body_problem`]): every problem is reported.
    pub fn lumped_inertial(
        &self,
        group: &HashSet<&str>,
        frames: &HashMap<&str, Isometry3<f64>>,
    ) -> Result<Inertial, String> {
        let mut total = Inertial::massless();
        let mut problems = Problems::default();
        for link in self.urdf.links.iter().filter(|l| group.contains(l.name.as_str())) {
            problems.extend(own_body_problem(link));
            total = combine(&total, &link_inertial(link, &frames[link.name.as_str()]));
        }
        problems.into_result().map(|()| total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn urdf(joints: &str) -> urdf_rs::Robot {
        let links: String = ["base", "arm", "tip", "finger"]
            .iter()
            .map(|l| format!("<link name=\"{l}\"/>"))
            .collect();
        urdf_rs::read_from_string(&format!("<robot name=\"r\">{links}{joints}</robot>")).unwrap()
    }

    fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
        format!(
            "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/>\
             <origin xyz=\"0 0 1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        )
    }

    #[test]
    fn the_tree_gives_chains_subtrees_and_poses() {
        let joints = [
            joint("shoulder", "prismatic", "base", "arm"),
            joint("wrist", "fixed", "arm", "tip"),
            joint("grip", "revolute", "arm", "finger"),
        ];
        let urdf = urdf(&joints.concat());
        let tree = Tree::new(&urdf).unwrap();
        assert_eq!(tree.roots(), ["base"]);
        assert!(!tree.has_cycle());
        let (root, chain) = tree.chain_to("tip").unwrap();
        let names: Vec<&str> = chain.iter().map(|j| j.name.as_str()).collect();
        assert_eq!((root, names), ("base", vec!["shoulder", "wrist"]));
        let mut moved: Vec<&str> = tree.subtree(tree.joint("shoulder").unwrap()).into_iter().collect();
        moved.sort_unstable();
        assert_eq!(moved, ["arm", "finger", "tip"]);
        let poses = tree.poses(Isometry3::identity(), |j| if j.name == "shoulder" { 0.5 } else { 0.0 });
        assert_eq!(poses["tip"].translation.vector, Vector3::new(0.0, 0.0, 2.5));
        assert_eq!(tree.link("elbow").unwrap_err(), "no <link name=\"elbow\">");
    }

    #[test]
    fn a_cycle_is_below_no_root() {
        let joints = [joint("a", "fixed", "arm", "tip"), joint("b", "fixed", "tip", "arm")];
        let urdf = urdf(&joints.concat());
        let tree = Tree::new(&urdf).unwrap();
        assert!(tree.has_cycle());
        assert_eq!(tree.roots(), ["base", "finger"]);
        assert_eq!(tree.chain_to("tip").unwrap_err(), "the joints form a cycle");
    }

    #[test]
    fn a_link_with_two_parents_or_a_missing_link_is_refused() {
        let two = urdf(&[joint("a", "fixed", "base", "tip"), joint("b", "fixed", "arm", "tip")].concat());
        assert_eq!(
            Tree::new(&two).err().unwrap(),
            "link 'tip' is the child of more than one joint"
        );
        let missing = urdf(&joint("a", "fixed", "base", "elbow"));
        assert_eq!(
            Tree::new(&missing).err().unwrap(),
            "joint 'a' names link 'elbow', which does not exist"
        );
    }
}
