//! Building a [`RobotModel`] from a URDF file with urdf-rs.
//!
//! The serial chain runs from the root link to the tool-point link. Links joined
//! by fixed joints are merged into one rigid link (mass properties combined), so
//! the model has exactly the revolute joints of the chain.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::model::{Geometry, Inertial, Joint, Link, NJ, RobotModel, Shape};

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

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        rotation_from_rpy(*p.rpy),
    )
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Reads `path` and extracts the chain from its root to `tcp_link`, placed at `base` in the world.
pub fn load_robot(path: &Path, tcp_link: &str, base: Isometry3<f64>) -> Result<RobotModel, UrdfProblem> {
    let text = crate::files::read_capped(path, crate::files::MAX_URDF_BYTES)
        .map_err(|e| problem(UrdfKey::File, format!("cannot read {}: {e}", path.display())))?;
    let urdf = urdf_rs::read_from_string(&text)
        .map_err(|e| problem(UrdfKey::File, format!("{} is not valid URDF: {e}", path.display())))?;
    robot_from_urdf(&urdf, tcp_link, base).map_err(|p| UrdfProblem {
        key: p.key,
        reason: format!("{}: {}", path.display(), p.reason),
    })
}

/// Extracts the serial chain from an already parsed URDF.
pub fn robot_from_urdf(urdf: &urdf_rs::Robot, tcp_link: &str, base: Isometry3<f64>) -> Result<RobotModel, UrdfProblem> {
    let links: HashMap<&str, &urdf_rs::Link> = urdf.links.iter().map(|l| (l.name.as_str(), l)).collect();
    if !links.contains_key(tcp_link) {
        return Err(problem(
            UrdfKey::TcpLink,
            format!("no link named '{tcp_link}' in the URDF"),
        ));
    }
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for joint in &urdf.joints {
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

    // Walk up from the tool point to the root.
    let mut chain: Vec<&urdf_rs::Joint> = Vec::new();
    let mut name = tcp_link;
    while let Some(joint) = parent_joint.get(name) {
        if chain.len() > urdf.joints.len() {
            return Err(problem(UrdfKey::File, "the joints form a cycle"));
        }
        chain.push(joint);
        name = joint.parent.link.as_str();
    }
    chain.reverse();
    let root = name;

    let movable: Vec<&&urdf_rs::Joint> = chain
        .iter()
        .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
        .collect();
    if let Some(j) = movable.iter().find(|j| j.joint_type != urdf_rs::JointType::Revolute) {
        return Err(problem(
            UrdfKey::File,
            format!(
                "joint '{}' is {:?}; the chain to the tool point may hold only revolute (with limits) and fixed joints",
                j.name, j.joint_type
            ),
        ));
    }
    if movable.len() != NJ {
        return Err(problem(
            UrdfKey::TcpLink,
            format!(
                "the chain from '{root}' to '{tcp_link}' has {} revolute joints; mechlab needs {NJ}",
                movable.len()
            ),
        ));
    }

    // Group the URDF links into NJ + 1 rigid bodies. `frame_of[name]` is the
    // pose of a URDF link's frame in the frame of the rigid body it belongs to.
    let mut body_of: HashMap<&str, usize> = HashMap::new();
    let mut frame_of: HashMap<&str, Isometry3<f64>> = HashMap::new();
    body_of.insert(root, 0);
    frame_of.insert(root, Isometry3::identity());
    let mut joints: Vec<Joint> = Vec::with_capacity(NJ);
    let mut body = 0;
    for joint in &chain {
        let parent = joint.parent.link.as_str();
        let child = joint.child.link.as_str();
        let in_body = frame_of[parent] * pose(&joint.origin);
        if joint.joint_type == urdf_rs::JointType::Fixed {
            body_of.insert(child, body);
            frame_of.insert(child, in_body);
        } else {
            joints.push(revolute_joint(joint, in_body)?);
            body += 1;
            body_of.insert(child, body);
            frame_of.insert(child, Isometry3::identity());
        }
    }
    let tcp_offset = frame_of[tcp_link];

    // Side branches: rigidly attached links join their parent's body; moving ones are refused.
    let mut pending: Vec<&urdf_rs::Joint> = urdf
        .joints
        .iter()
        .filter(|j| !body_of.contains_key(j.child.link.as_str()))
        .collect();
    while !pending.is_empty() {
        let before = pending.len();
        let mut rest = Vec::new();
        for joint in pending {
            let parent = joint.parent.link.as_str();
            match body_of.get(parent).copied() {
                Some(b) => {
                    if joint.joint_type != urdf_rs::JointType::Fixed {
                        return Err(problem(
                            UrdfKey::File,
                            format!(
                                "joint '{}' moves link '{}' off the chain to '{tcp_link}'; only fixed side branches are supported",
                                joint.name, joint.child.link
                            ),
                        ));
                    }
                    let frame = frame_of[parent] * pose(&joint.origin);
                    body_of.insert(joint.child.link.as_str(), b);
                    frame_of.insert(joint.child.link.as_str(), frame);
                }
                None => rest.push(joint),
            }
        }
        if rest.len() == before {
            // Links of another tree that never reaches the chain.
            break;
        }
        pending = rest;
    }

    let mut bodies: Vec<Link> = (0..=NJ)
        .map(|_| Link {
            name: String::new(),
            inertial: Inertial::massless(),
            visuals: Vec::new(),
            collisions: Vec::new(),
        })
        .collect();
    bodies[0].name = root.to_string();
    for (i, joint) in chain
        .iter()
        .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
        .enumerate()
    {
        bodies[i + 1].name = joint.child.link.clone();
    }
    for link in &urdf.links {
        let Some(&b) = body_of.get(link.name.as_str()) else {
            continue;
        };
        let frame = frame_of[link.name.as_str()];
        let inertial = link_inertial(link, &frame)?;
        bodies[b].inertial = combine(&bodies[b].inertial, &inertial);
        for visual in &link.visual {
            let color = visual
                .material
                .as_ref()
                .and_then(|m| material_color(urdf, m))
                .map(|c| c.map(|v| v as f32));
            bodies[b].visuals.push(shape(
                &link.name,
                &visual.geometry,
                frame * pose(&visual.origin),
                color,
            )?);
        }
        for collision in &link.collision {
            bodies[b].collisions.push(shape(
                &link.name,
                &collision.geometry,
                frame * pose(&collision.origin),
                None,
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

    Ok(RobotModel {
        name: urdf.name.clone(),
        base,
        links: bodies.try_into().expect("NJ + 1 bodies"),
        joints: joints.try_into().expect("NJ joints"),
        tcp_link: tcp_link.to_string(),
        tcp_offset,
    })
}

fn revolute_joint(joint: &urdf_rs::Joint, origin: Isometry3<f64>) -> Result<Joint, UrdfProblem> {
    let err = |reason: String| problem(UrdfKey::File, format!("joint '{}': {reason}", joint.name));
    let axis = Vector3::from(*joint.axis.xyz);
    if !all_finite(axis.as_slice()) || axis.norm() < 1e-9 {
        return Err(err(format!("axis {:?} is not a direction", *joint.axis.xyz)));
    }
    let limit = &joint.limit;
    if !all_finite(&[limit.lower, limit.upper]) || limit.lower >= limit.upper {
        return Err(err(format!(
            "position limits [{}, {}] are not a finite range",
            limit.lower, limit.upper
        )));
    }
    if !(limit.velocity.is_finite() && limit.velocity > 0.0) {
        return Err(err(format!("velocity limit {} must be positive", limit.velocity)));
    }
    if !(limit.effort.is_finite() && limit.effort > 0.0) {
        return Err(err(format!("effort limit {} must be positive", limit.effort)));
    }
    if !all_finite(origin.translation.vector.as_slice()) || !all_finite(origin.rotation.coords.as_slice()) {
        return Err(err("origin is not finite".into()));
    }
    Ok(Joint {
        name: joint.name.clone(),
        origin,
        axis: Unit::new_normalize(axis),
        lower: limit.lower,
        upper: limit.upper,
        velocity: limit.velocity,
        effort: limit.effort,
    })
}

/// A link's inertial expressed in the frame of its rigid body.
fn link_inertial(link: &urdf_rs::Link, frame: &Isometry3<f64>) -> Result<Inertial, UrdfProblem> {
    let i = &link.inertial;
    let err = |reason: String| problem(UrdfKey::File, format!("link '{}' <inertial>: {reason}", link.name));
    let m = i.mass.value;
    let t = &i.inertia;
    if !all_finite(&[m, t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz]) || !all_finite(&*i.origin.xyz) {
        return Err(err("a value is not finite".into()));
    }
    if m < 0.0 {
        return Err(err(format!("mass {m} is negative")));
    }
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
fn combine(a: &Inertial, b: &Inertial) -> Inertial {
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

fn material_color(urdf: &urdf_rs::Robot, material: &urdf_rs::Material) -> Option<[f64; 4]> {
    material.color.as_ref().map(|c| *c.rgba).or_else(|| {
        urdf.materials
            .iter()
            .find(|m| m.name == material.name)
            .and_then(|m| m.color.as_ref())
            .map(|c| *c.rgba)
    })
}

fn shape(
    link: &str,
    geometry: &urdf_rs::Geometry,
    origin: Isometry3<f64>,
    color: Option<[f32; 4]>,
) -> Result<Shape, UrdfProblem> {
    let err = |what: &str| problem(UrdfKey::File, format!("link '{link}': {what}"));
    let positive = |v: f64| v.is_finite() && v > 0.0;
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
        urdf_rs::Geometry::Mesh { filename, .. } => {
            return Err(err(&format!(
                "mesh '{filename}' is not supported; use box, cylinder, capsule or sphere shapes"
            )));
        }
        _ => return Err(err("a shape has a size that is not positive")),
    };
    Ok(Shape {
        geometry,
        origin,
        color,
    })
}
