//! Scene files (interface.md section 1): parsing, `--set` overrides and
//! validation into an immutable [`Scene`]. Every problem is an [`InputError`]
//! naming the file, the dotted key and the reason.

mod object;
mod reader;

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Unit, Vector3};
use toml::{Table, Value};

use crate::control::estimator::EstimatorKind;
use crate::control::strategy::{NullspaceMode, OrientationMode, StrategyKind};
use crate::error::InputError;
use crate::files::{MAX_SCENE_BYTES, read_capped};
use crate::robot::{Shape, plain_path};
use reader::{Section, dotted, shown};

/// The range of `sim.dt` [s]. Every bundled scene opens at twice the upper end
/// (0.004 s); at 0.005 s `drawer_vertical` stops on a torque limit.
pub const DT_RANGE: (f64, f64) = (1e-4, 0.002);
pub use mechlab_input::bounds::*;
/// `controller.blocked_lift_mass` at most [kg]: far beyond what the arm can lift.
pub const MAX_LIFT_MASS: f64 = 1000.0;
/// `robot.stiffness` [N m/rad].
pub const STIFFNESS_RANGE: (f64, f64) = (1.0, 1e5);
/// `robot.armature` at most [kg m^2]: beyond the reflected rotor inertia of any arm's drive.
pub const MAX_ARMATURE: f64 = 100.0;
/// `robot.joint_friction` at most [N m]: above every joint torque limit of an arm this size.
pub const MAX_JOINT_FRICTION: f64 = 1000.0;
/// `grasp.slip.friction` at most: beyond the dry friction of any gripper pad.
pub const MAX_SLIP_FRICTION: f64 = 10.0;
/// How far `grasp.slip.axis` may tilt out of the plane across `grasp.approach` [deg].
pub const MAX_SLIP_AXIS_TILT_DEG: f64 = 1.0;
/// `mechanism.play` at most [m].
pub const MAX_PLAY: f64 = 0.05;
/// The smallest opening a run may aim at [m or rad] (`stop.opening`, the range end):
/// ten times the tolerance within which a mechanism counts as open.
pub const MIN_TRAVEL: f64 = 1e-3;

/// The bundled KUKA LWR 4+ description, used when a scene names no URDF.
pub const BUNDLED_URDF: &str = include_str!("../../assets/lwr4/lwr4.urdf");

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
    /// robot); without it the start is chosen from several (see [`crate::robot::choose_start`]).
    pub initial_q: Option<Vec<f64>>,
    /// Joint stiffness K [N m/rad]: one number for all joints or one per joint.
    pub stiffness: Vec<f64>,
    pub damping_ratio: f64,
    pub tcp_link: String,
    /// `robot.package_path`: folders for `package://` meshes, resolved against the scene's folder.
    pub package_path: Vec<PathBuf>,
    /// Reflected motor inertia per joint [kg m^2] (Rapier's multibody armature): one number or one per joint.
    pub armature: Vec<f64>,
    /// Coulomb friction torque per joint [N m] (Rapier's multibody joint friction): one number or one per joint.
    pub joint_friction: Vec<f64>,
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
    /// The links of an object from URDF with their visual shapes (world frame, closed);
    /// empty for a mechanism given by the v1 keys.
    pub links: Vec<ObjectLink>,
    /// The object's URDF file (`mechanism.urdf`), for a mechanism from one.
    pub urdf: Option<PathBuf>,
}

/// One link of an articulated object, for drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectLink {
    pub name: String,
    /// Whether it moves with the opening joint (else it is part of the fixed frame).
    pub moving: bool,
    /// Visual shapes, world frame with the mechanism closed.
    pub visuals: Vec<Shape>,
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
    /// Present: the grasp can slip along the handle.
    pub slip: Option<GraspSlip>,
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
    pub estimator: EstimatorKind,
    /// Fixed d, or the first estimate.
    pub direction: Unit<Vector3<f64>>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct StopSettings {
    /// Success once the mechanism reaches this opening.
    pub opening: f64,
    /// Abort once the measured grasp force exceeds this [N].
    pub max_force: f64,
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

/// `sensing.encoder_noise` and `sensing.encoder_resolution` at most [rad].
pub const MAX_ENCODER_ERROR: f64 = 0.1;
/// `sensing.delay` at most [control periods].
pub const MAX_SENSING_DELAY: u64 = 1000;
/// `sensing.seed` at most: every whole number up to it is exact in a TOML float as well.
pub const MAX_SEED: u64 = 1 << 53;

/// Names of the strategies, as written in scene files.
pub const STRATEGIES: [(&str, StrategyKind); 3] = [
    ("hierarchical", StrategyKind::Hierarchical),
    ("conflicting", StrategyKind::Conflicting),
    ("hold", StrategyKind::Hold),
];

/// The scene name of a strategy.
pub fn strategy_name(kind: StrategyKind) -> &'static str {
    STRATEGIES
        .iter()
        .find(|(_, k)| *k == kind)
        .map(|(n, _)| *n)
        .expect("every strategy is named")
}

/// Names of the tangent estimators, as written in scene files.
pub const FIXED_ESTIMATOR: &str = "fixed";
pub const VELOCITY_FILTER_ESTIMATOR: &str = "velocity_filter";

/// The scene name of an estimator kind.
pub fn estimator_name(kind: &EstimatorKind) -> &'static str {
    match kind {
        EstimatorKind::Fixed => FIXED_ESTIMATOR,
        EstimatorKind::VelocityFilter { .. } => VELOCITY_FILTER_ESTIMATOR,
    }
}

/// One `--set KEY=VALUE` (or one sweep coordinate).
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: Value,
}

impl Override {
    /// Parses `KEY=VALUE`; VALUE is a TOML value, or else taken as a string.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| format!("`{text}` is not KEY=VALUE"))?;
        let key = key.trim();
        key_parts(key)?;
        Ok(Override {
            key: key.to_string(),
            value: parse_value(value.trim()),
        })
    }
}

/// Exactly one TOML value, or else the text itself as a string (so that
/// `5\n[other]\nx = 1` is a string, not 5 with the rest dropped).
pub fn parse_value(text: &str) -> Value {
    match format!("v = {text}").parse::<Table>() {
        Ok(mut table) if table.len() == 1 => table.remove("v").expect("the one key"),
        _ => Value::String(text.to_string()),
    }
}

/// The parts of a dotted key as TOML reads them: `a.b`, `"a".b`, and `a."b.c"`
/// (two parts, the second with a dot in it).
pub fn key_parts(key: &str) -> Result<Vec<String>, String> {
    let not_a_key = || format!("`{key}` is not a dotted key");
    let table: Table = format!("{key} = 0").parse().map_err(|_| not_a_key())?;
    let mut parts = Vec::new();
    let mut current = &table;
    loop {
        let mut entries = current.iter();
        let (Some((part, value)), None) = (entries.next(), entries.next()) else {
            return Err(not_a_key());
        };
        parts.push(part.clone());
        match value {
            Value::Table(inner) => current = inner,
            Value::Integer(0) => return Ok(parts),
            _ => return Err(not_a_key()),
        }
    }
}

/// Sets `key` (dotted, as TOML reads it) in `table`, creating tables on the way.
fn set_key(table: &mut Table, key: &str, value: Value) -> Result<(), String> {
    let parts = key_parts(key)?;
    let mut parts = parts.iter().peekable();
    let mut current = table;
    let mut path = String::new();
    while let Some(part) = parts.next() {
        path = dotted(&path, part);
        if parts.peek().is_none() {
            current.insert(part.clone(), value);
            return Ok(());
        }
        let entry = current
            .entry(part.clone())
            .or_insert_with(|| Value::Table(Table::new()));
        current = match entry {
            Value::Table(t) => t,
            _ => return Err(format!("`{path}` is a value, not a table")),
        };
    }
    Ok(())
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
        let root = Section::new(path, "", table, TOP_KEYS)?;
        let name = root.required("name", root.string("name")?)?;
        if name.trim().is_empty() {
            return Err(root.error("name", "must not be empty"));
        }
        let description = root.string("description")?;
        let class = root.string("class")?;
        if class.as_ref().is_some_and(|c| c.trim().is_empty()) {
            return Err(root.error("class", "must not be empty"));
        }
        let empty = Table::new();
        let sub = |key: &str, allowed: &[&str]| -> Result<Section, InputError> {
            Ok(root
                .section(key, allowed)?
                .unwrap_or(Section::new(path, key, &empty, allowed)?))
        };

        let sim = read_sim(&sub("sim", &["dt", "duration", "gravity", "solver_iterations"])?)?;
        let robot = read_robot(
            path,
            &sub(
                "robot",
                &[
                    "urdf",
                    "base_position",
                    "base_rpy",
                    "initial_q",
                    "stiffness",
                    "damping_ratio",
                    "tcp_link",
                    "package_path",
                    "armature",
                    "joint_friction",
                ],
            )?,
        )?;
        let mechanism_section = sub(
            "mechanism",
            &[
                "kind",
                "axis",
                "hinge",
                "handle",
                "mass",
                "inertia",
                "range",
                "friction",
                "damping",
                "spring",
                "latch",
                "play",
                "urdf",
                "joint",
                "base_position",
                "base_rpy",
                "handle_link",
            ],
        )?;
        let mechanism = read_mechanism(path, &mechanism_section)?;
        let grasp = read_grasp(
            &sub(
                "grasp",
                &[
                    "kind",
                    "approach",
                    "linear_stiffness",
                    "angular_stiffness",
                    "linear_damping",
                    "angular_damping",
                    "slip",
                ],
            )?,
            &mechanism,
        )?;
        let controller = read_controller(
            &sub(
                "controller",
                &[
                    "strategy",
                    "kappa",
                    "orientation",
                    "orientation_gain",
                    "nullspace",
                    "nullspace_gain",
                    "joint_limit_margin",
                    "blocked_travel",
                    "blocked_pull",
                    "blocked_lift_mass",
                    "estimator",
                ],
            )?,
            &grasp,
        )?;
        let stop = read_stop(&sub("stop", &["opening", "max_force"])?, &mechanism)?;
        let sensing = read_sensing(&sub(
            "sensing",
            &["encoder_noise", "encoder_resolution", "delay", "seed"],
        )?)?;

        let mut sweep = Vec::new();
        if let Some(Value::Table(t)) = table.get("sweep") {
            for (key, values) in t {
                let key_name = format!("sweep.\"{key}\"");
                let Value::Array(values) = values else {
                    return Err(InputError::new(
                        path,
                        key_name,
                        "expected an array of values to sweep over",
                    ));
                };
                if values.is_empty() {
                    return Err(InputError::new(path, key_name, "needs at least one value"));
                }
                check_sweep_entry(key, values).map_err(|reason| InputError::new(path, &key_name, reason))?;
                sweep.push((key.clone(), values.clone()));
            }
            if let Some(key) = repeated_sweep_key(sweep.iter().map(|(k, v)| (k.as_str(), v.as_slice()))) {
                return Err(InputError::new(
                    path,
                    "sweep",
                    format!("`{key}` is swept by more than one entry"),
                ));
            }
        } else if let Some(other) = table.get("sweep") {
            return Err(InputError::new(
                path,
                "sweep",
                format!("expected a table, found {other}"),
            ));
        }

        let scene = Scene {
            path: path.to_path_buf(),
            name,
            description,
            class,
            sim,
            robot,
            mechanism,
            grasp,
            controller,
            stop,
            sensing,
            sweep,
        };
        // Every swept value must itself give a valid scene.
        let mut unswept = table.clone();
        unswept.remove("sweep");
        for (key, values) in &scene.sweep {
            for value in values {
                let mut t = unswept.clone();
                sweep_overrides(key, value)
                    .into_iter()
                    .try_for_each(|o| set_key(&mut t, &o.key, o.value))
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

/// The top-level keys of a scene file.
const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "class",
    "sim",
    "robot",
    "mechanism",
    "grasp",
    "controller",
    "stop",
    "sensing",
    "sweep",
];

/// Whether a `[sweep]` (or `--over`) entry is linked: its name is no scene key
/// (its first part is not a top-level key), and each of its values is a table of
/// scene keys set together in one run, e.g.
/// `strategy = [{ "controller.strategy" = "hierarchical" }, { "controller.strategy" = "conflicting", "controller.kappa" = 2.0 }]`.
pub fn is_linked_sweep_key(key: &str) -> bool {
    key_parts(key).map_or(true, |parts| !TOP_KEYS.contains(&parts[0].as_str()))
}

/// The scene keys one value of a sweep entry sets: the entry's key itself, or
/// for a linked entry the keys of the value's table, in table order.
pub fn sweep_overrides(key: &str, value: &Value) -> Vec<Override> {
    match value {
        Value::Table(linked) if is_linked_sweep_key(key) => linked
            .iter()
            .map(|(key, value)| Override {
                key: key.clone(),
                value: value.clone(),
            })
            .collect(),
        _ => vec![Override {
            key: key.to_string(),
            value: value.clone(),
        }],
    }
}

/// The scene keys a sweep entry sets in every run (those of its first value).
pub fn sweep_entry_keys(key: &str, values: &[Value]) -> Vec<String> {
    values
        .first()
        .map(|value| sweep_overrides(key, value).into_iter().map(|o| o.key).collect())
        .unwrap_or_default()
}

/// A scene key that two sweep entries set, if any.
pub fn repeated_sweep_key<'a>(entries: impl IntoIterator<Item = (&'a str, &'a [Value])>) -> Option<String> {
    let mut seen: Vec<String> = Vec::new();
    for (key, values) in entries {
        for set in sweep_entry_keys(key, values) {
            if seen.contains(&set) {
                return Some(set);
            }
            seen.push(set);
        }
    }
    None
}

/// What is wrong with a sweep entry's shape, if anything: the sweep table itself
/// swept, or a linked entry whose values are not tables of the same scene keys.
pub fn check_sweep_entry(key: &str, values: &[Value]) -> Result<(), String> {
    if key_parts(key).is_ok_and(|parts| parts[0] == "sweep") {
        return Err("cannot sweep over the sweep table".to_string());
    }
    if !is_linked_sweep_key(key) {
        return Ok(());
    }
    let keys = sweep_entry_keys(key, values);
    for (i, value) in values.iter().enumerate() {
        let Value::Table(linked) = value else {
            return Err(format!(
                "`{key}` is not a scene key, so it is a linked entry: each value must be a table of scene keys set \
                 together, e.g. {{ \"controller.kappa\" = 5.0, \"controller.strategy\" = \"conflicting\" }}; value {} is {value}",
                i + 1
            ));
        };
        if linked.is_empty() {
            return Err(format!("value {} sets no key", i + 1));
        }
        for set in linked.keys() {
            if is_linked_sweep_key(set) || key_parts(set).is_ok_and(|parts| parts[0] == "sweep") {
                return Err(format!("value {}: `{set}` is not a scene key", i + 1));
            }
        }
        if !linked.keys().eq(keys.iter()) {
            return Err(format!(
                "value {} sets {}, value 1 sets {}: every value of a linked entry sets the same keys in the same order \
                 (they are the columns of results.csv)",
                i + 1,
                linked.keys().map(String::as_str).collect::<Vec<_>>().join(", "),
                keys.join(", ")
            ));
        }
    }
    Ok(())
}

/// Reads and parses a scene file without validating it.
pub fn read_table(path: &Path) -> Result<Table, InputError> {
    parse_toml(path, &read_text(path)?)
}

/// Reads a scene file's text (at most [`MAX_SCENE_BYTES`]).
pub fn read_text(path: &Path) -> Result<String, InputError> {
    read_capped(path, MAX_SCENE_BYTES).map_err(|e| InputError::new(path, "file", format!("cannot read: {e}")))
}

/// Applies `--set` overrides (or one sweep run's values) to a scene table.
pub fn apply_overrides(path: &Path, table: &mut Table, overrides: &[Override]) -> Result<(), InputError> {
    for o in overrides {
        set_key(table, &o.key, o.value.clone()).map_err(|reason| InputError::new(path, &o.key, reason))?;
    }
    Ok(())
}

/// Parses TOML text; a syntax error names the line and column.
pub fn parse_toml(path: &Path, text: &str) -> Result<Table, InputError> {
    text.parse::<Table>().map_err(|e| {
        let place = e
            .span()
            .map(|span| {
                let before = &text[..span.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                format!("line {line}, column {column}")
            })
            .unwrap_or_else(|| "toml".to_string());
        InputError::new(path, place, format!("invalid TOML: {}", e.message().trim()))
    })
}

fn read_sim(s: &Section) -> Result<SimSettings, InputError> {
    let dt = s
        .within("dt", DT_RANGE.0, DT_RANGE.1, " s (the supported periods)")?
        .unwrap_or(0.001);
    let duration = s.required(
        "duration",
        s.within("duration", dt, 3600.0, " s (one period sim.dt to an hour)")?,
    )?;
    let gravity = s.vector3("gravity")?.unwrap_or(Vector3::new(0.0, 0.0, -9.81));
    if gravity.norm() > 100.0 {
        return Err(s.error(
            "gravity",
            format!("|g| = {} m/s^2 is not plausible", shown(gravity.norm())),
        ));
    }
    let iterations = s.positive("solver_iterations")?.unwrap_or(1.0);
    if iterations.fract() != 0.0 || iterations > 64.0 {
        return Err(s.error(
            "solver_iterations",
            format!("must be a whole number from 1 to 64, not {}", shown(iterations)),
        ));
    }
    Ok(SimSettings {
        dt,
        duration,
        gravity,
        solver_iterations: iterations as usize,
    })
}

fn read_robot(path: &Path, s: &Section) -> Result<RobotSettings, InputError> {
    let scene_dir = path.parent().unwrap_or(Path::new(""));
    let urdf = match s.string("urdf")? {
        None => UrdfSource::Bundled,
        Some(file) if file.trim().is_empty() => return Err(s.error("urdf", "must name a file")),
        Some(uri) if uri.starts_with("package://") => UrdfSource::Package(uri),
        Some(uri) => UrdfSource::File(plain_path(&uri, scene_dir).map_err(|u| s.error("urdf", u.to_string()))?),
    };
    let base_position = s
        .bounded_vector3("base_position", MAX_POSITION, " m")?
        .unwrap_or_else(Vector3::zeros);
    let rpy = s
        .bounded_vector3("base_rpy", MAX_ANGLE, " rad")?
        .unwrap_or_else(Vector3::zeros);
    let initial_q = s.numbers("initial_q")?;
    if let Some(q) = initial_q.iter().flatten().find(|q| q.abs() > MAX_ANGLE) {
        return Err(s.out_of_range("initial_q", *q, -MAX_ANGLE, MAX_ANGLE, " rad"));
    }
    let stiffness = s.required("stiffness", per_joint(s, "stiffness", STIFFNESS_RANGE, " N m/rad")?)?;
    let armature = per_joint(s, "armature", (0.0, MAX_ARMATURE), " kg m^2")?.unwrap_or(vec![0.0]);
    let joint_friction = per_joint(s, "joint_friction", (0.0, MAX_JOINT_FRICTION), " N m")?.unwrap_or(vec![0.0]);
    let damping_ratio = s.non_negative("damping_ratio")?.unwrap_or(0.7);
    if damping_ratio > 10.0 {
        return Err(s.error("damping_ratio", format!("{} is above 10", shown(damping_ratio))));
    }
    let tcp_link = s.string("tcp_link")?.unwrap_or_else(|| "tcp".to_string());
    let package_path: Vec<PathBuf> = s
        .strings("package_path")?
        .unwrap_or_default()
        .iter()
        .map(|folder| scene_dir.join(folder))
        .collect();
    if let Some((i, folder)) = package_path.iter().enumerate().find(|(_, f)| !f.is_dir()) {
        return Err(s.error(
            "package_path",
            format!("element {i}: {} is not a folder", folder.display()),
        ));
    }
    Ok(RobotSettings {
        urdf,
        base_position,
        base_rpy: [rpy.x, rpy.y, rpy.z],
        initial_q,
        stiffness,
        damping_ratio,
        tcp_link,
        package_path,
        armature,
        joint_friction,
    })
}

/// A per-joint key (one number for every joint, or one per joint; the count is checked
/// against the robot by [`crate::setup::Setup`]) whose values lie in `range`.
fn per_joint(s: &Section, key: &str, range: (f64, f64), unit: &str) -> Result<Option<Vec<f64>>, InputError> {
    let values = s.one_or_many(key)?;
    if let Some(x) = values.iter().flatten().find(|x| !(range.0..=range.1).contains(*x)) {
        return Err(s.out_of_range(key, *x, range.0, range.1, unit));
    }
    Ok(values)
}

/// The `[mechanism]` table: the v1 keys, or an articulated object from URDF
/// (`mechanism.urdf`, see [`object`]).
fn read_mechanism(path: &Path, s: &Section) -> Result<Mechanism, InputError> {
    let mut mechanism = if s.table().contains_key("urdf") {
        object::read_object(path, s)?
    } else {
        read_v1_mechanism(s)?
    };
    mechanism.latch = read_latch(s, mechanism.range)?;
    // A hinge with lateral play in Rapier (free linear axes beside the angular one of
    // one multibody joint) stuck the door at its closed position: prismatic guides only.
    let prismatic = mechanism.kind == MechanismKind::Prismatic;
    s.only_where(prismatic, &["play"], "prismatic mechanisms")?;
    mechanism.play = s.within("play", 0.0, MAX_PLAY, " m")?.unwrap_or(0.0);
    Ok(mechanism)
}

/// A mechanism given by the v1 keys (kind, axis, hinge, handle, mass, inertia, range).
fn read_v1_mechanism(s: &Section) -> Result<Mechanism, InputError> {
    if let Some(key) = object::OBJECT_KEYS.iter().find(|k| s.table().contains_key(**k)) {
        return Err(s.error(key, "applies only to a mechanism from URDF (mechanism.urdf)"));
    }
    let kind = s.required("kind", s.choice("kind", &[("prismatic", false), ("revolute", true)])?)?;
    s.only_where(kind, &["hinge", "inertia"], "revolute mechanisms")?;
    let axis = s.required("axis", s.direction("axis")?)?;
    let hinge = s.bounded_vector3("hinge", MAX_POSITION, " m")?;
    let handle = s.required("handle", s.bounded_vector3("handle", MAX_POSITION, " m")?)?;
    let mass = s.required("mass", s.within("mass", MASS_RANGE.0, MASS_RANGE.1, " kg")?)?;
    let kind = if kind {
        MechanismKind::Revolute {
            hinge: s.required("hinge", hinge)?,
        }
    } else {
        MechanismKind::Prismatic
    };
    let revolute = matches!(kind, MechanismKind::Revolute { .. });
    let range = s.required("range", read_range(s, revolute)?)?;
    // A drawer's mass sits at the handle with a small spherical inertia.
    let mut mechanism = Mechanism {
        kind,
        axis,
        handle,
        mass,
        inertia: 0.0,
        com: handle,
        inertia_tensor: Matrix3::identity() * (mass * 0.01),
        range,
        friction: magnitude(s, "friction")?.unwrap_or(0.0),
        damping: magnitude(s, "damping")?.unwrap_or(0.0),
        spring: magnitude(s, "spring")?.unwrap_or(0.0),
        latch: None,
        play: 0.0,
        links: Vec::new(),
        urdf: None,
    };
    let inertia = s.within("inertia", 0.0, MAX_INERTIA, " kg m^2")?.unwrap_or(0.0);
    if revolute {
        let r = check_handle_radius(s, &mechanism)?;
        // The door's centre of mass lies halfway between hinge and handle.
        let minimum = mass * r * r / 4.0;
        mechanism.inertia = if inertia == 0.0 { mass * r * r / 3.0 } else { inertia };
        if mechanism.inertia < minimum {
            return Err(s.error(
                "inertia",
                format!(
                    "{} kg m^2 is less than mass * r^2 / 4 = {minimum:.4}, impossible with the centre of mass halfway to the handle",
                    shown(inertia)
                ),
            ));
        }
        if mechanism.inertia > MAX_INERTIA {
            return Err(s.out_of_range("inertia", mechanism.inertia, minimum, MAX_INERTIA, " kg m^2"));
        }
        let pivot = mechanism.body_origin();
        let lever = (handle - pivot) * 0.5;
        mechanism.com = pivot + lever;
        mechanism.inertia_tensor = Matrix3::identity() * (mechanism.inertia - mass * lever.norm_squared()).max(1e-6);
    }
    Ok(mechanism)
}

/// A non-negative magnitude (friction, damping, spring) of at most [`MAX_MAGNITUDE`].
fn magnitude(s: &Section, key: &str) -> Result<Option<f64>, InputError> {
    s.within(key, 0.0, MAX_MAGNITUDE, "")
}

/// The `range` key, if given: the travel from closed.
fn read_range(s: &Section, revolute: bool) -> Result<Option<[f64; 2]>, InputError> {
    let Some(range) = s.fixed_numbers("range", 2)? else {
        return Ok(None);
    };
    let range = [range[0], range[1]];
    if let Some(x) = range.iter().find(|x| x.abs() > MAX_POSITION) {
        return Err(s.out_of_range("range", *x, -MAX_POSITION, MAX_POSITION, ""));
    }
    match range_problem(range, revolute) {
        Some(reason) => Err(s.error("range", reason)),
        None => Ok(Some(range)),
    }
}

/// Why `range` cannot be a mechanism's travel from closed, if it cannot.
fn range_problem(range: [f64; 2], revolute: bool) -> Option<String> {
    if range[0] >= range[1] {
        Some(format!(
            "[{}, {}] is reversed or empty",
            shown(range[0]),
            shown(range[1])
        ))
    } else if range[0] > 0.0 || range[1] <= 0.0 {
        Some("must contain the closed position 0 with room to open (lower <= 0 < upper)".into())
    } else if range[1] < MIN_TRAVEL {
        Some(format!(
            "opens by {} only; the least travel is {MIN_TRAVEL}",
            shown(range[1])
        ))
    } else if revolute && range[1] - range[0] > std::f64::consts::TAU {
        Some("a revolute range may span at most one turn (2 pi rad)".into())
    } else {
        None
    }
}

/// The handle's distance from the hinge axis of a revolute mechanism, refused below 0.02 m.
fn check_handle_radius(s: &Section, mechanism: &Mechanism) -> Result<f64, InputError> {
    let r = mechanism.handle_radius();
    if r < 0.02 {
        return Err(s.error(
            "handle",
            format!("lies {r:.3} m from the hinge axis; it must be at least 0.02 m away"),
        ));
    }
    Ok(r)
}

/// The `[mechanism.latch]` table, if given.
fn read_latch(s: &Section, range: [f64; 2]) -> Result<Option<Latch>, InputError> {
    let Some(latch) = s.section("latch", &["release", "engage"])? else {
        return Ok(None);
    };
    let release = latch.required("release", latch.positive("release")?)?;
    if release > MAX_MAGNITUDE {
        return Err(latch.out_of_range("release", release, 0.0, MAX_MAGNITUDE, ""));
    }
    let engage = latch.required("engage", latch.positive("engage")?)?;
    if engage >= range[1] {
        return Err(latch.error(
            "engage",
            format!("{} must be less than the range end {}", shown(engage), shown(range[1])),
        ));
    }
    Ok(Some(Latch { release, engage }))
}

fn read_grasp(s: &Section, mechanism: &Mechanism) -> Result<Grasp, InputError> {
    let compliant = s
        .choice("kind", &[("rigid", false), ("compliant", true)])?
        .unwrap_or(false);
    let keys = [
        "linear_stiffness",
        "angular_stiffness",
        "linear_damping",
        "angular_damping",
    ];
    s.only_where(compliant, &keys, "compliant grasps")?;
    let stiffness = |key: &str| match s.positive(key)? {
        Some(k) if k > MAX_MAGNITUDE => Err(s.out_of_range(key, k, 0.0, MAX_MAGNITUDE, "")),
        other => Ok(other),
    };
    let linear = stiffness("linear_stiffness")?;
    let angular = stiffness("angular_stiffness")?;
    let linear_damping = s.within("linear_damping", 0.0, MAX_MAGNITUDE, "")?;
    let angular_damping = s.within("angular_damping", 0.0, MAX_MAGNITUDE, "")?;
    let kind = if compliant {
        let linear_stiffness = s.required("linear_stiffness", linear)?;
        let angular_stiffness = s.required("angular_stiffness", angular)?;
        GraspKind::Compliant {
            linear_stiffness,
            angular_stiffness,
            linear_damping: linear_damping.unwrap_or(0.01 * linear_stiffness),
            angular_damping: angular_damping.unwrap_or(0.01 * angular_stiffness),
        }
    } else {
        GraspKind::Rigid
    };
    let approach = match s.direction("approach")? {
        Some(a) => a,
        None => -mechanism.tangent_at(0.0),
    };
    let slip = match s.section("slip", &["normal_force", "friction", "axis"])? {
        Some(slip) => Some(read_slip(&slip, &approach)?),
        None => None,
    };
    Ok(Grasp { kind, approach, slip })
}

/// The `[grasp.slip]` table of a rigid grasp whose tool z axis starts along `approach`.
fn read_slip(s: &Section, approach: &Unit<Vector3<f64>>) -> Result<GraspSlip, InputError> {
    let normal_force = s.within("normal_force", 0.0, MAX_MAGNITUDE, " N")?.unwrap_or(20.0);
    let friction = s.within("friction", 0.0, MAX_SLIP_FRICTION, "")?.unwrap_or(0.5);
    // Default: a horizontal bar across the approach (world x when the approach is vertical).
    let across = |up: Vector3<f64>| Unit::new_normalize(approach.cross(&up));
    let axis = match s.direction("axis")? {
        Some(axis) => axis,
        None if approach.cross(&Vector3::z()).norm() > 0.1 => across(Vector3::z()),
        None => across(Vector3::x()),
    };
    let off = axis.dot(approach).abs().asin().to_degrees();
    if off > MAX_SLIP_AXIS_TILT_DEG {
        return Err(s.error(
            "axis",
            format!("must lie across grasp.approach; it is {off:.1} deg off the plane across it"),
        ));
    }
    Ok(GraspSlip {
        normal_force,
        friction,
        axis,
    })
}

/// The `[controller]` table; the first guess of d defaults to minus `grasp.approach`
/// (pull straight back out of the handle): the controller never reads the true tangent.
fn read_controller(s: &Section, grasp: &Grasp) -> Result<ControllerSettings, InputError> {
    let strategy = s.choice("strategy", &STRATEGIES)?.unwrap_or(StrategyKind::Hierarchical);
    let kappa = s.positive("kappa")?.unwrap_or(10.0);
    let orientation = s
        .choice(
            "orientation",
            &[
                ("align", OrientationMode::Align),
                ("hold", OrientationMode::Hold),
                ("caging", OrientationMode::Caging),
                ("comply", OrientationMode::Comply),
            ],
        )?
        .unwrap_or(OrientationMode::Comply);
    let orientation_gain = s.positive("orientation_gain")?.unwrap_or(1.0);
    let nullspace = s
        .choice(
            "nullspace",
            &[
                ("joint_centering", NullspaceMode::JointCentering),
                ("torque_minimization", NullspaceMode::TorqueMinimization),
                ("none", NullspaceMode::None),
            ],
        )?
        .unwrap_or(NullspaceMode::JointCentering);
    let nullspace_gain = s.positive("nullspace_gain")?.unwrap_or(0.5);
    let joint_limit_margin = s.non_negative("joint_limit_margin")?.unwrap_or(0.1);
    if joint_limit_margin > 0.5 {
        return Err(s.error(
            "joint_limit_margin",
            format!("{joint_limit_margin} rad is more than 0.5 rad"),
        ));
    }
    let blocked_travel = s.positive("blocked_travel")?.unwrap_or(0.002);
    let blocked_pull = s.positive("blocked_pull")?.unwrap_or(25.0);
    let blocked_lift_mass = s.within("blocked_lift_mass", 0.0, MAX_LIFT_MASS, " kg")?.unwrap_or(5.0);
    let e = s.section("estimator", &["kind", "direction", "time_constant", "min_speed"])?;
    let (estimator, direction) = match e {
        None => (EstimatorKind::Fixed, -grasp.approach),
        Some(e) => {
            let velocity = e
                .choice("kind", &[(FIXED_ESTIMATOR, false), (VELOCITY_FILTER_ESTIMATOR, true)])?
                .unwrap_or(false);
            e.only_where(
                velocity,
                &["time_constant", "min_speed"],
                "the velocity_filter estimator",
            )?;
            let time_constant = e.positive("time_constant")?.unwrap_or(0.05);
            let min_speed = e.positive("min_speed")?.unwrap_or(0.005);
            let direction = e.direction("direction")?.unwrap_or(-grasp.approach);
            let kind = if velocity {
                EstimatorKind::VelocityFilter {
                    time_constant,
                    min_speed,
                }
            } else {
                EstimatorKind::Fixed
            };
            (kind, direction)
        }
    };
    Ok(ControllerSettings {
        strategy,
        kappa,
        orientation,
        orientation_gain,
        nullspace,
        nullspace_gain,
        joint_limit_margin,
        blocked_travel,
        blocked_pull,
        blocked_lift_mass,
        estimator,
        direction,
    })
}

fn read_stop(s: &Section, mechanism: &Mechanism) -> Result<StopSettings, InputError> {
    let opening = s.number("opening")?.unwrap_or(mechanism.range[1]);
    if !(MIN_TRAVEL..=mechanism.range[1]).contains(&opening) {
        return Err(s.out_of_range(
            "opening",
            opening,
            MIN_TRAVEL,
            mechanism.range[1],
            " (the least travel to the range end)",
        ));
    }
    let max_force = s.positive("max_force")?.unwrap_or(100.0);
    Ok(StopSettings { opening, max_force })
}

fn read_sensing(s: &Section) -> Result<SensingSettings, InputError> {
    let error = |key: &str| s.within(key, 0.0, MAX_ENCODER_ERROR, " rad");
    Ok(SensingSettings {
        encoder_noise: error("encoder_noise")?.unwrap_or(0.0),
        encoder_resolution: error("encoder_resolution")?.unwrap_or(0.0),
        delay: s.whole("delay", MAX_SENSING_DELAY)?.unwrap_or(0) as usize,
        seed: s.whole("seed", MAX_SEED)?.unwrap_or(0),
    })
}
