//! Figures computed here, not by the code under test: forward kinematics, the
//! tool Jacobian and gravity torques of a URDF arm from its text alone (read with
//! urdf-rs and composed joint by joint), and the trace's rows as numbers.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

/// One joint on the path from the root link to the tool link.
struct ChainJoint {
    origin: Isometry3<f64>,
    /// `None` for a fixed joint.
    axis: Option<Unit<Vector3<f64>>>,
    /// Mass and centre of mass (in the child link's frame) of the child link.
    mass: f64,
    com: Vector3<f64>,
}

/// The arm as its URDF describes it, from the root link to `tcp_link`.
pub struct UrdfArm {
    base: Isometry3<f64>,
    root_mass: f64,
    root_com: Vector3<f64>,
    chain: Vec<ChainJoint>,
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz.0[0], p.xyz.0[1], p.xyz.0[2]),
        UnitQuaternion::from_euler_angles(p.rpy.0[0], p.rpy.0[1], p.rpy.0[2]),
    )
}

impl UrdfArm {
    /// The arm of URDF `text` mounted at `base`, up to the link `tcp_link`.
    pub fn new(text: &str, base: Isometry3<f64>, tcp_link: &str) -> Self {
        let robot = urdf_rs::read_from_string(text).expect("a readable URDF");
        let links: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let parent_joint: HashMap<&str, &urdf_rs::Joint> =
            robot.joints.iter().map(|j| (j.child.link.as_str(), j)).collect();
        let mut path = Vec::new();
        let mut link = tcp_link;
        while let Some(joint) = parent_joint.get(link) {
            path.push(*joint);
            link = joint.parent.link.as_str();
        }
        path.reverse();
        let inertial = |name: &str| {
            let i = &links[name].inertial;
            (i.mass.value, Vector3::from(i.origin.xyz.0))
        };
        let (root_mass, root_com) = inertial(link);
        let chain = path
            .into_iter()
            .map(|j| {
                let (mass, com) = inertial(&j.child.link);
                let axis = match j.joint_type {
                    urdf_rs::JointType::Fixed => None,
                    _ => Some(Unit::new_normalize(Vector3::from(j.axis.xyz.0))),
                };
                ChainJoint {
                    origin: pose(&j.origin),
                    axis,
                    mass,
                    com,
                }
            })
            .collect();
        UrdfArm {
            base,
            root_mass,
            root_com,
            chain,
        }
    }

    /// The bundled LWR 4+ at the world origin, tool link `tcp`.
    pub fn bundled() -> Self {
        UrdfArm::new(mechlab::scene::BUNDLED_URDF, Isometry3::identity(), "tcp")
    }

    /// The arm of the URDF file at `path`.
    pub fn from_file(path: &Path, base: Isometry3<f64>, tcp_link: &str) -> Self {
        UrdfArm::new(&std::fs::read_to_string(path).unwrap(), base, tcp_link)
    }

    /// The number of movable joints on the chain.
    pub fn dof(&self) -> usize {
        self.chain.iter().filter(|j| j.axis.is_some()).count()
    }

    /// World poses of the root link and of every child link along the chain, at `q`.
    fn frames(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.dof());
        let mut frames = vec![self.base];
        let mut pose = self.base;
        let mut angles = q.iter();
        for joint in &self.chain {
            pose *= joint.origin;
            if let Some(axis) = joint.axis {
                let angle = *angles.next().unwrap();
                pose *= UnitQuaternion::from_axis_angle(&axis, angle);
            }
            frames.push(pose);
        }
        frames
    }

    /// World pose of the tool link at `q`.
    pub fn tool(&self, q: &[f64]) -> Isometry3<f64> {
        *self.frames(q).last().unwrap()
    }

    /// The 6 x n Jacobian [linear velocity of the tool point; angular velocity], world
    /// frame, by central differences of [`UrdfArm::tool`].
    pub fn jacobian(&self, q: &[f64]) -> DMatrix<f64> {
        let h = 1e-6;
        let n = self.dof();
        let mut jacobian = DMatrix::zeros(6, n);
        for i in 0..n {
            let shifted = |delta: f64| {
                let mut q = q.to_vec();
                q[i] += delta;
                self.tool(&q)
            };
            let (plus, minus) = (shifted(h), shifted(-h));
            let linear = (plus.translation.vector - minus.translation.vector) / (2.0 * h);
            let angular = (plus.rotation * minus.rotation.inverse()).scaled_axis() / (2.0 * h);
            jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
            jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&angular);
        }
        jacobian
    }

    /// Potential energy of the links in `gravity` at `q` [J].
    pub fn potential_energy(&self, q: &[f64], gravity: &Vector3<f64>) -> f64 {
        let frames = self.frames(q);
        let masses = std::iter::once((self.root_mass, self.root_com)).chain(self.chain.iter().map(|j| (j.mass, j.com)));
        frames
            .iter()
            .zip(masses)
            .map(|(frame, (mass, com))| -mass * gravity.dot(&(frame * nalgebra::Point3::from(com)).coords))
            .sum()
    }

    /// The torques that hold the arm against `gravity` at `q`: the gradient of the
    /// potential energy, by central differences.
    pub fn gravity_torques(&self, q: &[f64], gravity: &Vector3<f64>) -> DVector<f64> {
        let h = 1e-6;
        DVector::from_fn(self.dof(), |i, _| {
            let mut plus = q.to_vec();
            let mut minus = q.to_vec();
            plus[i] += h;
            minus[i] -= h;
            (self.potential_energy(&plus, gravity) - self.potential_energy(&minus, gravity)) / (2.0 * h)
        })
    }

    /// The translational part of (J(q)^T)^+ K (q_v - q): the force the impedance's
    /// deflection stands for at the tool point.
    pub fn impedance_force(&self, q: &[f64], q_v: &[f64], stiffness: &[f64]) -> Vector3<f64> {
        let torque = DVector::from_fn(q.len(), |i, _| stiffness[i] * (q_v[i] - q[i]));
        let pinv = self
            .jacobian(q)
            .transpose()
            .pseudo_inverse(1e-12)
            .expect("a pseudo-inverse");
        let wrench = pinv * torque;
        Vector3::new(wrench[0], wrench[1], wrench[2])
    }
}

/// A `--trace` file: its header and its rows as numbers.
pub struct Trace {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Trace {
    pub fn read(path: &Path) -> Self {
        let mut reader = csv::Reader::from_path(path).unwrap();
        let header = reader.headers().unwrap().iter().map(String::from).collect();
        let rows = reader
            .records()
            .map(|r| {
                r.expect("a complete row")
                    .iter()
                    .map(|x| x.parse::<f64>().unwrap_or_else(|e| panic!("`{x}`: {e}")))
                    .collect()
            })
            .collect();
        Trace { header, rows }
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    /// Column `name` of every row.
    pub fn values(&self, name: &str) -> Vec<f64> {
        let c = self.column(name);
        self.rows.iter().map(|r| r[c]).collect()
    }

    /// Columns `{prefix}0..{prefix}{n-1}` of row `row`.
    pub fn joints(&self, row: usize, prefix: &str, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| self.rows[row][self.column(&format!("{prefix}{i}"))])
            .collect()
    }

    /// Columns `{name}_x`, `_y`, `_z` of row `row`.
    pub fn vector(&self, row: usize, name: &str) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.rows[row][self.column(&format!("{name}_{}", ["x", "y", "z"][i]))])
    }

    /// The tool pose of row `row`.
    pub fn tool(&self, row: usize) -> Isometry3<f64> {
        let c = |name: &str| self.rows[row][self.column(name)];
        Isometry3::from_parts(
            Translation3::from(self.vector(row, "tcp")),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                c("tcp_qw"),
                c("tcp_qx"),
                c("tcp_qy"),
                c("tcp_qz"),
            )),
        )
    }
}

/// The trace's column names for `joints` joints, written out as docs/commands.md gives them.
pub fn trace_header(joints: usize) -> Vec<String> {
    let fixed = "tcp_x tcp_y tcp_z tcp_qw tcp_qx tcp_qy tcp_qz f_est_x f_est_y f_est_z f_meas_x f_meas_y \
                 f_meas_z d_x d_y d_z tangent_x tangent_y tangent_z mech_pos mech_vel f_perp_est f_perp_meas f_perp_sensed \
                 contact_force";
    let mut header = vec!["t".to_string()];
    for prefix in ["q", "qv", "qd", "tau"] {
        header.extend((0..joints).map(|i| format!("{prefix}{i}")));
    }
    header.extend(fixed.split_whitespace().map(String::from));
    assert_eq!(header.len(), 1 + 4 * joints + 25);
    header
}

/// Mass, centre of mass and inertia tensor about it of point-like parts (mass,
/// world centre of mass, inertia about it in world axes), by the parallel-axis theorem.
pub fn combined(parts: &[(f64, Vector3<f64>, Matrix3<f64>)]) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    let com = parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass;
    let inertia = parts
        .iter()
        .map(|(m, c, i)| {
            let r = c - com;
            i + (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *m
        })
        .sum();
    (mass, com, inertia)
}
