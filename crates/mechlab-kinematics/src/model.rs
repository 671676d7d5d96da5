//! The immutable description of a serial arm with `N` actuated joints and the
//! algorithms that read it: forward kinematics, the geometric Jacobian at the
//! tool point, gravity torques and the joint-space inertia. Plain functions of
//! (model, configuration), f64 nalgebra only, no heap allocation. The joint
//! count is a const generic: every joint-space vector and matrix has a static size.

use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, Translation3, Unit, UnitQuaternion, Vector3};

/// The joint counts mechlab supports (serial arms with 6 or 7 actuated joints).
pub const SUPPORTED_JOINT_COUNTS: [usize; 2] = [6, 7];

/// A joint-space vector (angles, rates, torques, stiffnesses).
pub type JointVector<const N: usize> = SVector<f64, N>;
/// A 6 x N geometric Jacobian: linear velocity rows first, then angular, world frame.
pub type Jacobian<const N: usize> = SMatrix<f64, 6, N>;
/// A 6-vector twist or wrench: linear (force) part first.
pub type Vector6 = SVector<f64, 6>;

/// Mass properties of one link, in that link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Inertial {
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass in the link frame [m].
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, link-frame axes [kg m^2].
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    /// A link without mass.
    pub fn massless() -> Self {
        Inertial {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }
}

/// A primitive shape for display or collision, placed in its link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    pub geometry: Geometry,
    /// Pose of the shape in the link frame; cylinders and capsules run along its z axis.
    pub origin: Isometry3<f64>,
    /// RGBA colour in 0..1, if the URDF gives one.
    pub color: Option<[f32; 4]>,
}

/// The geometries mechlab understands.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    Box {
        size: Vector3<f64>,
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// Triangles from a mesh file, in the shape's frame ([`Shape::origin`] places it), with
    /// the URDF's `scale` applied and the file's own colour for them if it has one.
    Mesh(crate::mesh::TriangleMesh),
}

/// A rigid link: mass properties and shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    pub name: String,
    pub inertial: Inertial,
    pub visuals: Vec<Shape>,
    pub collisions: Vec<Shape>,
}

/// A revolute joint: the child link's frame sits at `origin` in the parent's
/// frame, rotated by q about `axis`. A continuous joint has no position limits:
/// `lower` is -inf and `upper` +inf.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub origin: Isometry3<f64>,
    pub axis: Unit<Vector3<f64>>,
    /// Position limits [rad]; a continuous joint (no limits) has lower = -inf and upper = +inf.
    pub lower: f64,
    pub upper: f64,
    /// Velocity limit [rad/s].
    pub velocity: f64,
    /// Effort (torque) limit [N m].
    pub effort: f64,
}

/// A fixed-base serial arm with `N` revolute joints and a tool point.
///
/// `links[0]` is the fixed base, `links[i + 1]` the link moved by `joints[i]`
/// (`N + 1` links; [`AnyRobot::new`] checks the counts).
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel<const N: usize> {
    pub name: String,
    /// Pose of the base link frame in the world.
    pub base: Isometry3<f64>,
    links: Vec<Link>,
    pub joints: [Joint; N],
    /// Name of the tool-point link.
    pub tcp_link: String,
    /// Pose of the tool point in the last link's frame.
    pub tcp_offset: Isometry3<f64>,
}

/// A robot model of one of the supported joint counts, as loaded from a description.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyRobot {
    Six(RobotModel<6>),
    Seven(RobotModel<7>),
}

/// What a robot model is made of, before its joint count is checked.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotParts {
    pub name: String,
    /// Pose of the base link frame in the world.
    pub base: Isometry3<f64>,
    /// The links, base first: one more than the joints.
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    pub tcp_link: String,
    /// Pose of the tool point in the last link's frame.
    pub tcp_offset: Isometry3<f64>,
}

impl<const N: usize> RobotModel<N> {
    /// The model of `parts` if it has N joints and N + 1 links.
    fn from_parts(parts: RobotParts) -> Option<Self> {
        (parts.links.len() == N + 1).then_some(())?;
        Some(RobotModel {
            name: parts.name,
            base: parts.base,
            links: parts.links,
            joints: parts.joints.try_into().ok()?,
            tcp_link: parts.tcp_link,
            tcp_offset: parts.tcp_offset,
        })
    }
}

impl AnyRobot {
    /// The model of `parts`; `None` for an unsupported joint count.
    pub fn new(parts: RobotParts) -> Option<AnyRobot> {
        match parts.joints.len() {
            6 => RobotModel::from_parts(parts).map(AnyRobot::Six),
            7 => RobotModel::from_parts(parts).map(AnyRobot::Seven),
            _ => None,
        }
    }

    /// The number of actuated joints.
    pub fn joint_count(&self) -> usize {
        match self {
            AnyRobot::Six(_) => 6,
            AnyRobot::Seven(_) => 7,
        }
    }
}

/// World poses of every link frame for one configuration.
#[derive(Clone, Copy, Debug)]
pub struct LinkPoses<const N: usize> {
    /// The base link.
    pub base: Isometry3<f64>,
    /// `moving[i]`: the link moved by joint i.
    pub moving: [Isometry3<f64>; N],
    pub tcp: Isometry3<f64>,
}

impl<const N: usize> LinkPoses<N> {
    /// World pose of link `i` (0 = base, i = the link moved by joint i - 1).
    pub fn link(&self, i: usize) -> &Isometry3<f64> {
        if i == 0 { &self.base } else { &self.moving[i - 1] }
    }

    /// World poses of all N + 1 links, base first.
    pub fn iter(&self) -> impl Iterator<Item = &Isometry3<f64>> {
        std::iter::once(&self.base).chain(self.moving.iter())
    }

    /// World axis of joint `i`.
    pub fn joint_axis(&self, model: &RobotModel<N>, i: usize) -> Vector3<f64> {
        self.moving[i].rotation * model.joints[i].axis.into_inner()
    }

    /// World position of joint `i`'s origin (a point on its axis).
    pub fn joint_origin(&self, i: usize) -> Vector3<f64> {
        self.moving[i].translation.vector
    }

    /// World centre of mass of link `i` (0 = base).
    pub fn link_com(&self, model: &RobotModel<N>, i: usize) -> Vector3<f64> {
        self.link(i).transform_point(&model.links[i].inertial.com.into()).coords
    }
}

impl<const N: usize> RobotModel<N> {
    /// The N + 1 links, base first.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Joint i's position limits are finite (not a continuous joint).
    pub fn is_limited(&self, i: usize) -> bool {
        self.joints[i].lower.is_finite() && self.joints[i].upper.is_finite()
    }

    /// Lower joint limits (-inf for continuous joints).
    pub fn lower_limits(&self) -> JointVector<N> {
        JointVector::from_fn(|i, _| self.joints[i].lower)
    }

    /// Upper joint limits (+inf for continuous joints).
    pub fn upper_limits(&self) -> JointVector<N> {
        JointVector::from_fn(|i, _| self.joints[i].upper)
    }

    /// Middle of each joint's range: the configuration farthest from the limits
    /// (0 for a continuous joint, which has no limits to keep away from).
    pub fn mid_range(&self) -> JointVector<N> {
        JointVector::from_fn(|i, _| {
            if self.is_limited(i) {
                (self.joints[i].lower + self.joints[i].upper) * 0.5
            } else {
                0.0
            }
        })
    }

    /// Effort limits [N m].
    pub fn effort_limits(&self) -> JointVector<N> {
        JointVector::from_fn(|i, _| self.joints[i].effort)
    }

    /// Velocity limits [rad/s].
    pub fn velocity_limits(&self) -> JointVector<N> {
        JointVector::from_fn(|i, _| self.joints[i].velocity)
    }

    /// The distance of each joint of `q` from its nearer limit [rad]; infinite for a continuous joint.
    pub fn limit_distances(&self, q: &JointVector<N>) -> JointVector<N> {
        JointVector::from_fn(|i, _| (q[i] - self.joints[i].lower).min(self.joints[i].upper - q[i]))
    }

    /// The least of [`Self::limit_distances`] and its joint (0-based): infinite (and joint 0)
    /// when no joint has limits.
    pub fn least_limit_distance(&self, q: &JointVector<N>) -> (f64, usize) {
        let distances = self.limit_distances(q);
        (0..N)
            .map(|i| (distances[i], i))
            .fold((f64::INFINITY, 0), |best, m| if m.0 < best.0 { m } else { best })
    }

    /// Whether every joint of `q` lies within its limits (with `margin` rad inside).
    pub fn within_limits(&self, q: &JointVector<N>, margin: f64) -> bool {
        (0..N).all(|i| q[i] >= self.joints[i].lower + margin && q[i] <= self.joints[i].upper - margin)
    }

    /// Total mass of the moving links [kg].
    pub fn moving_mass(&self) -> f64 {
        self.links[1..].iter().map(|l| l.inertial.mass).sum()
    }
}

/// Forward kinematics: world poses of all links and of the tool point.
pub fn forward_kinematics<const N: usize>(model: &RobotModel<N>, q: &JointVector<N>) -> LinkPoses<N> {
    let mut moving = [model.base; N];
    let mut parent = model.base;
    for (i, joint) in model.joints.iter().enumerate() {
        let rotation = UnitQuaternion::from_axis_angle(&joint.axis, q[i]);
        parent = parent * joint.origin * Isometry3::from_parts(Translation3::identity(), rotation);
        moving[i] = parent;
    }
    LinkPoses {
        base: model.base,
        moving,
        tcp: parent * model.tcp_offset,
    }
}

/// Geometric Jacobian of the tool point, world frame, linear rows first:
/// column i = [a_i x (p_tcp - p_i); a_i].
pub fn tcp_jacobian<const N: usize>(model: &RobotModel<N>, poses: &LinkPoses<N>) -> Jacobian<N> {
    point_jacobian(model, poses, N, &poses.tcp.translation.vector)
}

/// Geometric Jacobian of a point fixed to link `link` (1..=N), world frame.
pub fn point_jacobian<const N: usize>(
    model: &RobotModel<N>,
    poses: &LinkPoses<N>,
    link: usize,
    point: &Vector3<f64>,
) -> Jacobian<N> {
    let mut jac = Jacobian::<N>::zeros();
    for i in 0..link {
        let axis = poses.joint_axis(model, i);
        let lever = point - poses.joint_origin(i);
        jac.fixed_view_mut::<3, 1>(0, i).copy_from(&axis.cross(&lever));
        jac.fixed_view_mut::<3, 1>(3, i).copy_from(&axis);
    }
    jac
}

/// Joint torques that hold the arm still against `gravity` (the generalized
/// gravity force G(q) of M qdd + C qd + G = tau).
pub fn gravity_torques<const N: usize>(
    model: &RobotModel<N>,
    poses: &LinkPoses<N>,
    gravity: &Vector3<f64>,
) -> JointVector<N> {
    // Backward pass: mass and first moment of the subtree moved by each joint.
    let mut tau = JointVector::zeros();
    let mut mass = 0.0;
    let mut moment = Vector3::zeros(); // sum of m_i c_i
    for i in (0..N).rev() {
        let link = &model.links[i + 1];
        mass += link.inertial.mass;
        moment += link.inertial.mass * poses.link_com(model, i + 1);
        let lever = moment - mass * poses.joint_origin(i);
        tau[i] = -poses.joint_axis(model, i).dot(&lever.cross(gravity));
    }
    tau
}

/// Diagonal of the joint-space inertia matrix M(q): the inertia each joint
/// sees with all other joints locked (composite rigid body about its axis).
pub fn mass_matrix_diagonal<const N: usize>(model: &RobotModel<N>, poses: &LinkPoses<N>) -> JointVector<N> {
    // Index i: the link moved by joint i (model link i + 1).
    let mut world_inertia = [Matrix3::zeros(); N];
    let mut com = [Vector3::zeros(); N];
    for i in 0..N {
        let rotation = poses.moving[i].rotation.to_rotation_matrix();
        world_inertia[i] = rotation.matrix() * model.links[i + 1].inertial.inertia * rotation.matrix().transpose();
        com[i] = poses.link_com(model, i + 1);
    }
    JointVector::from_fn(|j, _| {
        let axis = poses.joint_axis(model, j);
        let origin = poses.joint_origin(j);
        (j..N)
            .map(|i| {
                let r = com[i] - origin;
                let r_perp = r - axis * axis.dot(&r);
                axis.dot(&(world_inertia[i] * axis)) + model.links[i + 1].inertial.mass * r_perp.norm_squared()
            })
            .sum()
    })
}
