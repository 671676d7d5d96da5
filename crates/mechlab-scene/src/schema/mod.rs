//! The scene file as written: one type per table, every key typed, no other key
//! accepted. A mechanism, a grasp and an estimator are enums tagged by their table's
//! `kind`, each variant with the keys of that kind alone, so that a key of another
//! kind is refused by construction. A [`Required`] key is refused as missing by the
//! validation pass, after the keys before it, as a reader of the file would. [`parse`] reads a table into a [`SceneFile`];
//! ranges and the rules across keys are [`super::validate`]'s.

mod de;
pub mod keys;
pub mod values;

use std::path::Path;

use serde::Deserialize;
use toml::{Table, Value};

use mechlab_control::strategy::{NullspaceMode, OrientationMode, StrategyKind};
use mechlab_input::InputError;
use values::{
    Choice, EnvironmentShape, Flag, HingeSide, NamedNumbers, Number, Numbers, Pair, PerJoint, Raw, Required, Text,
    Texts, Vec3, Whole,
};

/// The tables of a scene; one the file leaves out is read as empty.
pub const SECTIONS: [&str; 7] = ["sim", "robot", "mechanism", "grasp", "controller", "stop", "sensing"];

/// Reads a scene table into its typed form; every error names the dotted key.
pub fn parse(path: &Path, table: &Table) -> Result<SceneFile, InputError> {
    let mut table = table.clone();
    for section in SECTIONS {
        table.entry(section).or_insert_with(|| Value::Table(Table::new()));
    }
    de::from_table(path, table)
}

/// How the table of a kinded section names its variant.
pub struct Tagging {
    /// The enum's name in the schema.
    pub name: &'static str,
    /// The table's dotted key.
    pub section: &'static str,
    /// The words `kind` may take.
    pub kinds: &'static [&'static str],
    /// The variant without `kind`, if it has a default.
    pub default: Option<&'static str>,
    /// A key whose presence chooses a variant whatever `kind` says (the variant then
    /// refuses `kind`).
    pub chosen_by: Option<(&'static str, &'static str)>,
}

/// The kinded sections.
pub const TAGGINGS: [Tagging; 3] = [
    Tagging {
        name: "Mechanism",
        section: "mechanism",
        kinds: &["prismatic", "revolute"],
        default: None,
        chosen_by: Some(("urdf", "object")),
    },
    Tagging {
        name: "Grasp",
        section: "grasp",
        kinds: &["rigid", "compliant"],
        default: Some("rigid"),
        chosen_by: None,
    },
    Tagging {
        name: "Estimator",
        section: "controller.estimator",
        kinds: &[values::FIXED_ESTIMATOR, values::VELOCITY_FILTER_ESTIMATOR],
        default: Some(values::VELOCITY_FILTER_ESTIMATOR),
        chosen_by: None,
    },
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub name: Required<Text>,
    pub description: Option<Text>,
    pub class: Option<Text>,
    pub sim: SimFile,
    pub robot: RobotFile,
    pub mechanism: MechanismFile,
    pub grasp: GraspFile,
    pub controller: ControllerFile,
    pub stop: StopFile,
    pub sensing: SensingFile,
    pub sweep: Option<Raw>,
    pub environment: Option<Vec<EnvironmentFile>>,
}

/// One `[[environment]]` entry: a fixed object of the world.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentFile {
    pub name: Required<Text>,
    pub shape: Required<Choice<EnvironmentShape>>,
    pub size: Option<Vec3>,
    pub radius: Option<Number>,
    pub length: Option<Number>,
    pub path: Option<Text>,
    pub scale: Option<Vec3>,
    pub position: Option<Vec3>,
    pub rpy: Option<Vec3>,
    pub friction: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimFile {
    pub dt: Option<Number>,
    pub duration: Required<Number>,
    pub gravity: Option<Vec3>,
    pub solver_iterations: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub urdf: Option<Text>,
    pub base_position: Option<Vec3>,
    pub base_rpy: Option<Vec3>,
    pub initial_q: Option<Numbers>,
    pub stiffness: Required<PerJoint>,
    pub damping_ratio: Option<Number>,
    pub tcp_link: Option<Text>,
    pub base_link: Option<Text>,
    pub locked_joints: Option<NamedNumbers>,
    pub tcp_offset: Option<Vec3>,
    pub tcp_rpy: Option<Vec3>,
    pub package_path: Option<Texts>,
    pub armature: Option<PerJoint>,
    pub joint_friction: Option<PerJoint>,
    pub self_collision: Option<Flag>,
}

/// `[mechanism]`: by `kind`, or an articulated object when `urdf` is given.
#[derive(Debug, Deserialize)]
#[serde(rename = "Mechanism", rename_all = "snake_case")]
pub enum MechanismFile {
    Prismatic(PrismaticFile),
    Revolute(RevoluteFile),
    Object(ObjectFile),
}

/// A drawer: it opens along `axis`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrismaticFile {
    pub axis: Required<Vec3>,
    pub handle: Required<Vec3>,
    pub mass: Required<Number>,
    pub range: Required<Pair>,
    pub friction: Option<Number>,
    pub damping: Option<Number>,
    pub spring: Option<Number>,
    pub latch: Option<LatchFile>,
    pub play: Option<Number>,
    pub frame: Option<Flag>,
    pub front_size: Option<Pair>,
    pub frame_depth: Option<Number>,
}

/// A door: it opens about `axis` through `hinge`, or about the edge `hinge_side`
/// `hinge_distance` from the handle.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RevoluteFile {
    pub axis: Required<Vec3>,
    pub hinge: Required<Vec3>,
    pub hinge_side: Option<Choice<HingeSide>>,
    pub hinge_distance: Option<Number>,
    pub handle: Required<Vec3>,
    pub mass: Required<Number>,
    pub inertia: Option<Number>,
    pub range: Required<Pair>,
    pub range_deg: Option<Pair>,
    pub friction: Option<Number>,
    pub damping: Option<Number>,
    pub spring: Option<Number>,
    pub latch: Option<LatchFile>,
    pub frame: Option<Flag>,
    pub front_size: Option<Pair>,
    pub frame_depth: Option<Number>,
}

/// One joint of an articulated object's URDF.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    pub urdf: Required<Text>,
    pub joint: Required<Text>,
    pub base_position: Option<Vec3>,
    pub base_rpy: Option<Vec3>,
    pub handle: Required<Vec3>,
    pub handle_link: Option<Text>,
    pub range: Option<Pair>,
    pub range_deg: Option<Pair>,
    pub friction: Option<Number>,
    pub damping: Option<Number>,
    pub spring: Option<Number>,
    pub latch: Option<LatchFile>,
    pub play: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatchFile {
    pub release: Required<Number>,
    pub engage: Required<Number>,
}

/// `[grasp]`: rigid unless `kind` says otherwise.
#[derive(Debug, Deserialize)]
#[serde(rename = "Grasp", rename_all = "snake_case")]
pub enum GraspFile {
    Rigid(RigidGrasp),
    Compliant(CompliantGrasp),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidGrasp {
    pub approach: Option<Vec3>,
    pub misalignment: Option<Number>,
    pub misalignment_axis: Option<Vec3>,
    pub slip: Option<SlipFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompliantGrasp {
    pub approach: Option<Vec3>,
    pub linear_stiffness: Required<Number>,
    pub angular_stiffness: Required<Number>,
    pub linear_damping: Option<Number>,
    pub angular_damping: Option<Number>,
    pub misalignment: Option<Number>,
    pub misalignment_axis: Option<Vec3>,
    pub slip: Option<SlipFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipFile {
    pub normal_force: Option<Number>,
    pub friction: Option<Number>,
    pub axis: Option<Vec3>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    pub strategy: Option<Choice<StrategyKind>>,
    pub kappa: Option<Number>,
    pub orientation: Option<Choice<OrientationMode>>,
    pub orientation_gain: Option<Number>,
    pub nullspace: Option<Choice<NullspaceMode>>,
    pub nullspace_gain: Option<Number>,
    pub joint_limit_margin: Option<Number>,
    pub blocked_travel: Option<Number>,
    pub blocked_pull: Option<Number>,
    pub blocked_lift_mass: Option<Number>,
    pub min_speed: Option<Number>,
    pub collision_avoidance: Option<Flag>,
    pub safety_distance: Option<Number>,
    pub estimator: Option<EstimatorFile>,
}

/// `[controller.estimator]`: the velocity filter unless `kind` says otherwise.
#[derive(Debug, Deserialize)]
#[serde(rename = "Estimator")]
pub enum EstimatorFile {
    #[serde(rename = "fixed")]
    Fixed(FixedEstimator),
    #[serde(rename = "velocity_filter")]
    VelocityFilter(VelocityFilterEstimator),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedEstimator {
    pub direction: Option<Vec3>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityFilterEstimator {
    pub direction: Option<Vec3>,
    pub time_constant: Option<Number>,
    pub min_speed: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopFile {
    pub opening: Option<Number>,
    pub opening_deg: Option<Number>,
    pub max_force: Option<Number>,
    pub max_contact_force: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingFile {
    pub encoder_noise: Option<Number>,
    pub encoder_resolution: Option<Number>,
    pub delay: Option<Whole>,
    pub seed: Option<Whole>,
}
