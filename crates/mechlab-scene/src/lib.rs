//! Scene files: parsing, `--set` overrides and validation into an immutable [`Scene`].
//! A table is read into its typed form by [`schema`], then checked by [`validate`];
//! every problem is an [`InputError`] naming the file, the dotted key and the reason.

pub mod collide;
pub mod defaults;
pub mod furniture;
mod io;
mod overrides;
pub mod reach;
pub mod schema;
pub mod setup;
mod sweep;
mod validate;

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Unit, UnitQuaternion, Vector3};
use toml::{Table, Value};

pub use defaults::*;
pub use io::{parse_toml, read_table, read_text};
use mechlab_control::estimator::EstimatorKind;
use mechlab_control::strategy::{NullspaceMode, OrientationMode, StrategyKind};
use mechlab_input::InputError;
pub use mechlab_robot::object::ObjectLink;
pub use overrides::{Override, apply_overrides, key_parts, parse_value};
pub use schema::values::{FIXED_ESTIMATOR, STRATEGIES, VELOCITY_FILTER_ESTIMATOR, estimator_name, strategy_name};
pub use sweep::{check_sweep_entry, is_linked_sweep_key, repeated_sweep_key, sweep_entry_keys, sweep_overrides};

/// The bundled KUKA LWR 4+ description, used when a scene names no URDF.
pub const BUNDLED_URDF: &str = include_str!("../../../assets/lwr4/lwr4.urdf");

/// A validated scene: everything a run needs, nothing mutable.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The scene file as the user named it.
    pub path: PathBuf,
    pub name: String,
    pub description: Option<String>,
    /// `class`: what kind of mechanism this is (`mechlab suite` groups by it), if the file says.
    pub class: Option<String>,
    pub sim: SimSettings,
    pub robot: RobotSettings,
    pub mechanism: Mechanism,
    pub grasp: Grasp,
    pub controller: ControllerSettings,
    pub stop: StopSettings,
    /// `[sensing]`: what the robot's encoders add to the joint angles it senses.
    pub sensing: SensingSettings,
    /// `[sweep]`: key -> values, in file order.
    pub sweep: Vec<(String, Vec<Value>)>,
    /// `[[environment]]`: the fixed objects of the world, in file order.
    pub environment: Vec<EnvironmentObject>,
}

/// A fixed object of the world (`[[environment]]`).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentObject {
    pub name: String,
    /// Its shape, placed in the world.
    pub shape: mechlab_robot::Shape,
    /// Coulomb friction coefficient.
    pub friction: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SimSettings {
    /// Control and physics period [s].
    pub dt: f64,
    /// Simulated time budget [s].
    pub duration: f64,
    pub gravity: Vector3<f64>,
    /// Rapier substeps per period (its `num_solver_iterations`).
    pub solver_iterations: usize,
}

/// Where the robot description comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum UrdfSource {
    /// The LWR 4+ compiled into mechlab.
    Bundled,
    /// A file, resolved against the scene's folder.
    File(PathBuf),
    /// A `package://NAME/PATH` URI, found on the package search path (see `robot.package_path`).
    Package(String),
}

#[derive(Clone, Debug, PartialEq)]
pub struct RobotSettings {
    pub urdf: UrdfSource,
    pub base_position: Vector3<f64>,
    pub base_rpy: [f64; 3],
    /// Seed of the start pose, one angle per joint (the count is checked against the
    /// robot); without it the start is chosen from several (see [`crate::setup`]).
    pub initial_q: Option<Vec<f64>>,
    /// Joint stiffness K [N m/rad]: one number for all joints or one per joint.
    pub stiffness: Vec<f64>,
    pub damping_ratio: f64,
    pub tcp_link: String,
    /// `robot.base_link`: where the arm starts; `None`: the URDF's root.
    pub base_link: Option<String>,
    /// `robot.locked_joints`: joints held at a value [rad or m], in file order.
    pub locked_joints: Vec<(String, f64)>,
    /// `robot.tcp_offset`: the tool point in the frame of `tcp_link` [m].
    pub tcp_offset: Vector3<f64>,
    /// `robot.tcp_rpy`: the tool frame's orientation in the frame of `tcp_link` [rad].
    pub tcp_rpy: [f64; 3],
    /// `robot.package_path`: folders for `package://` meshes, resolved against the scene's folder.
    pub package_path: Vec<PathBuf>,
    /// Reflected motor inertia per joint [kg m^2] (Rapier's multibody armature): one number or one per joint.
    pub armature: Vec<f64>,
    /// Coulomb friction torque per joint [N m] (Rapier's multibody joint friction): one number or one per joint.
    pub joint_friction: Vec<f64>,
    /// Contacts between arm links that are not neighbours in the chain.
    pub self_collision: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MechanismKind {
    /// Opens by translating along `axis`.
    Prismatic,
    /// Opens by positive rotation about `axis` through `hinge`.
    Revolute { hinge: Vector3<f64> },
}

/// The catch of a latched mechanism.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Latch {
    /// Force [N] or torque [N m] needed to break free.
    pub release: f64,
    /// Travel [m or rad] over which the catch acts.
    pub engage: f64,
}

impl Latch {
    /// Generalized force of the catch at opening `x`: it resists opening,
    /// rising linearly to `release` at `engage`, and vanishes beyond.
    pub fn force(&self, x: f64) -> f64 {
        if (0.0..self.engage).contains(&x) {
            -self.release * x / self.engage
        } else {
            0.0
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Mechanism {
    pub kind: MechanismKind,
    /// Opening direction (prismatic) or hinge axis (revolute), unit length.
    pub axis: Unit<Vector3<f64>>,
    /// Grasp point when closed, world frame.
    pub handle: Vector3<f64>,
    pub mass: f64,
    /// Revolute: inertia about the hinge [kg m^2].
    pub inertia: f64,
    /// Centre of mass of the moving part when closed, world frame.
    pub com: Vector3<f64>,
    /// Inertia tensor of the moving part about its centre of mass when closed, world axes [kg m^2].
    pub inertia_tensor: Matrix3<f64>,
    /// Travel from closed [m or rad]; 0 is closed.
    pub range: [f64; 2],
    pub friction: f64,
    pub damping: f64,
    pub spring: f64,
    pub latch: Option<Latch>,
    /// Lateral backlash of the guide [m]: the moving part may shift across the axis
    /// within +-play/2 of its nominal path; 0 = none.
    pub play: f64,
    /// The links of an object from URDF with their shapes (world frame, closed), or
    /// the frame and moving part of one given by its keys ([`furniture`]); empty
    /// for one given by its keys with `mechanism.frame = false`.
    pub links: Vec<ObjectLink>,
    /// The object's URDF file (`mechanism.urdf`), for a mechanism from one.
    pub urdf: Option<PathBuf>,
}

impl Mechanism {
    /// The origin of the moving part's frame: the handle (prismatic) or the point of
    /// the hinge axis closest to the handle (revolute).
    pub fn body_origin(&self) -> Vector3<f64> {
        match self.kind {
            MechanismKind::Prismatic => self.handle,
            MechanismKind::Revolute { hinge } => {
                let a = self.axis.into_inner();
                hinge + a * a.dot(&(self.handle - hinge))
            }
        }
    }

    /// Distance of the handle from the hinge axis (revolute), zero for prismatic.
    pub fn handle_radius(&self) -> f64 {
        match self.kind {
            MechanismKind::Prismatic => 0.0,
            MechanismKind::Revolute { hinge } => {
                let r = self.handle - hinge;
                (r - self.axis.into_inner() * self.axis.dot(&r)).norm()
            }
        }
    }

    /// Unit direction in which the handle moves when opening from position `x`.
    pub fn tangent_at(&self, x: f64) -> Unit<Vector3<f64>> {
        match self.kind {
            MechanismKind::Prismatic => self.axis,
            MechanismKind::Revolute { hinge } => {
                let rotation = nalgebra::UnitQuaternion::from_axis_angle(&self.axis, x);
                let lever = rotation * (self.handle - hinge);
                Unit::new_normalize(self.axis.cross(&lever))
            }
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GraspKind {
    Rigid,
    /// A 6-d spring-damper between tool point and handle.
    Compliant {
        linear_stiffness: f64,
        angular_stiffness: f64,
        linear_damping: f64,
        angular_damping: f64,
    },
}

/// A grasp that can slip along the handle (`[grasp.slip]`): the gripper's
/// fingers press with `normal_force` and dry friction holds up to
/// `friction * normal_force` along the handle; across it and in rotation the grasp
/// stays as its kind makes it (rigid, or the springs of a compliant grasp; along
/// the handle the friction replaces the compliant grasp's spring).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspSlip {
    /// Gripper normal force N [N].
    pub normal_force: f64,
    /// Friction coefficient mu.
    pub friction: f64,
    /// World direction of the handle bar at the start, across `grasp.approach`.
    pub axis: Unit<Vector3<f64>>,
}

impl GraspSlip {
    /// The largest force along the handle the grasp holds, mu N [N].
    pub fn holding_force(&self) -> f64 {
        self.friction * self.normal_force
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    pub kind: GraspKind,
    /// World direction of the tool z axis at the start.
    pub approach: Unit<Vector3<f64>>,
    /// Offset of the tool's orientation goal from its orientation at the grasp [deg].
    pub misalignment: f64,
    /// Tool-frame axis of that offset.
    pub misalignment_axis: Unit<Vector3<f64>>,
    /// Present: the grasp can slip along the handle.
    pub slip: Option<GraspSlip>,
}

impl Grasp {
    /// The tool's orientation goal relative to its orientation at the grasp, tool frame.
    pub fn goal_offset(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&self.misalignment_axis, self.misalignment.to_radians())
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSettings {
    pub strategy: StrategyKind,
    pub kappa: f64,
    pub orientation: OrientationMode,
    pub orientation_gain: f64,
    pub nullspace: NullspaceMode,
    pub nullspace_gain: f64,
    /// Distance q_v keeps from each joint limit [rad].
    pub joint_limit_margin: f64,
    /// Advance of the tool along d that counts as progress [m].
    pub blocked_travel: f64,
    /// Growth of the pull along d without progress that ends the run as blocked [N].
    pub blocked_pull: f64,
    /// Mass of the heaviest moving part a pull may be lifting [kg]: a pull with an
    /// upward component gets its weight times that component on top of `blocked_pull`.
    pub blocked_lift_mass: f64,
    /// Least exploration speed along d [m/s]: below it the pull rate rises; 0 = eq. 12.
    pub min_speed: f64,
    pub estimator: EstimatorKind,
    /// Fixed d, or the first estimate.
    pub direction: Unit<Vector3<f64>>,
    /// The collision-avoidance level above the exploration.
    pub collision_avoidance: bool,
    /// Where that level becomes active [m].
    pub safety_distance: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct StopSettings {
    /// Success once the mechanism reaches this opening.
    pub opening: f64,
    /// Abort once the measured grasp force exceeds this [N].
    pub max_force: f64,
    /// Abort once a contact force between the arm and anything but the grasped handle exceeds this [N].
    pub max_contact_force: f64,
}

/// The joint encoders as the controller sees them (`[sensing]`); all zero is ideal sensing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensingSettings {
    /// Standard deviation of white noise on each sensed joint angle [rad].
    pub encoder_noise: f64,
    /// Quantisation step of the sensed joint angles [rad]; 0 = none.
    pub encoder_resolution: f64,
    /// The sensed state is this many control periods old.
    pub delay: usize,
    /// Seed of the noise.
    pub seed: u64,
}

impl SensingSettings {
    /// Whether the robot senses the joint angles exactly and at once.
    pub fn is_ideal(&self) -> bool {
        self.encoder_noise == 0.0 && self.encoder_resolution == 0.0 && self.delay == 0
    }
}

impl Scene {
    /// Reads, overrides and validates a scene file. The URDF and the start pose
    /// are checked by [`crate::setup::Setup`].
    pub fn load(path: &Path, overrides: &[Override]) -> Result<Scene, InputError> {
        let mut table = read_table(path)?;
        apply_overrides(path, &mut table, overrides)?;
        Scene::from_table(path, &table)
    }

    /// Validates a parsed scene table.
    pub fn from_table(path: &Path, table: &Table) -> Result<Scene, InputError> {
        let scene = validate::scene(path, schema::parse(path, table)?)?;
        // Every swept value must itself give a valid scene.
        let mut unswept = table.clone();
        unswept.remove("sweep");
        for (key, values) in &scene.sweep {
            for value in values {
                let mut t = unswept.clone();
                sweep_overrides(key, value)
                    .into_iter()
                    .try_for_each(|o| overrides::set_key(&mut t, &o.key, o.value))
                    .and_then(|()| {
                        Scene::from_table(path, &t)
                            .map(drop)
                            .map_err(|e| format!("{}: {}", e.key, e.reason))
                    })
                    .map_err(|reason| {
                        InputError::new(path, format!("sweep.\"{key}\""), format!("value {value}: {reason}"))
                    })?;
            }
        }
        Ok(scene)
    }
}
