//! Scene files (interface.md section 1): parsing, `--set` overrides and
//! validation into an immutable [`Scene`]. Every problem is an [`InputError`]
//! naming the file, the dotted key and the reason.

mod reader;

use std::path::{Path, PathBuf};

use nalgebra::{Unit, Vector3};
use toml::{Table, Value};

use crate::control::estimator::EstimatorKind;
use crate::control::strategy::{NullspaceMode, OrientationMode, StrategyKind};
use crate::error::InputError;
use reader::{Section, dotted};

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
}

#[derive(Clone, Debug, PartialEq)]
pub struct RobotSettings {
    pub urdf: UrdfSource,
    pub base_position: Vector3<f64>,
    pub base_rpy: [f64; 3],
    /// Seed of the start pose, one angle per joint (the count is checked against the robot).
    pub initial_q: Vec<f64>,
    /// Joint stiffness K [N m/rad]: one number for all joints or one per joint.
    pub stiffness: Vec<f64>,
    pub damping_ratio: f64,
    pub tcp_link: String,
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
    /// Travel from closed [m or rad]; 0 is closed.
    pub range: [f64; 2],
    pub friction: f64,
    pub damping: f64,
    pub spring: f64,
    pub latch: Option<Latch>,
}

impl Mechanism {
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

#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    pub kind: GraspKind,
    /// World direction of the tool z axis at the start.
    pub approach: Unit<Vector3<f64>>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSettings {
    pub strategy: StrategyKind,
    pub kappa: f64,
    pub orientation: OrientationMode,
    pub orientation_gain: f64,
    pub nullspace: NullspaceMode,
    pub nullspace_gain: f64,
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
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(format!("`{key}` is not a dotted key"));
        }
        Ok(Override {
            key: key.to_string(),
            value: parse_value(value.trim()),
        })
    }
}

/// A TOML value, or the text itself as a string when it is not one.
pub fn parse_value(text: &str) -> Value {
    format!("v = {text}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(text.to_string()))
}

/// Sets `key` (dotted) in `table`, creating tables on the way.
fn set_key(table: &mut Table, key: &str, value: Value) -> Result<(), String> {
    let mut parts = key.split('.').peekable();
    let mut current = table;
    let mut path = String::new();
    while let Some(part) = parts.next() {
        path = dotted(&path, part);
        if parts.peek().is_none() {
            current.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = current
            .entry(part.to_string())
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
        const TOP: &[&str] = &[
            "name",
            "description",
            "class",
            "sim",
            "robot",
            "mechanism",
            "grasp",
            "controller",
            "stop",
            "sweep",
        ];
        let root = Section::new(path, "", table, TOP)?;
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
                ],
            )?,
        )?;
        let mechanism_section = sub(
            "mechanism",
            &[
                "kind", "axis", "hinge", "handle", "mass", "inertia", "range", "friction", "damping", "spring", "latch",
            ],
        )?;
        let mechanism = read_mechanism(&mechanism_section)?;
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
                    "estimator",
                ],
            )?,
            &mechanism,
        )?;
        let stop = read_stop(&sub("stop", &["opening", "max_force"])?, &mechanism)?;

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
                if key.starts_with("sweep") {
                    return Err(InputError::new(path, key_name, "cannot sweep over the sweep table"));
                }
                sweep.push((key.clone(), values.clone()));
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
            sweep,
        };
        // Every swept value must itself give a valid scene.
        for (key, values) in &scene.sweep {
            for value in values {
                let mut t = table.clone();
                t.remove("sweep");
                set_key(&mut t, key, value.clone())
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

/// Reads and parses a scene file without validating it.
pub fn read_table(path: &Path) -> Result<Table, InputError> {
    parse_toml(path, &read_text(path)?)
}

/// Reads a scene file's text.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", format!("cannot read: {e}")))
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
    let dt = s.positive("dt")?.unwrap_or(0.001);
    if !(1e-4..=0.01).contains(&dt) {
        return Err(s.error("dt", format!("{dt} s is outside the supported range 0.0001 to 0.01 s")));
    }
    let duration = s.required("duration", s.positive("duration")?)?;
    if duration > 3600.0 {
        return Err(s.error(
            "duration",
            format!("{duration} s is more than the 3600 s a run may take"),
        ));
    }
    let gravity = s.vector3("gravity")?.unwrap_or(Vector3::new(0.0, 0.0, -9.81));
    if gravity.norm() > 100.0 {
        return Err(s.error("gravity", format!("|g| = {:.1} m/s^2 is not plausible", gravity.norm())));
    }
    let iterations = s.positive("solver_iterations")?.unwrap_or(1.0);
    if iterations.fract() != 0.0 || iterations > 64.0 {
        return Err(s.error(
            "solver_iterations",
            format!("must be a whole number from 1 to 64, not {iterations}"),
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
    let urdf = match s.string("urdf")? {
        None => UrdfSource::Bundled,
        Some(file) if file.trim().is_empty() => return Err(s.error("urdf", "must name a file")),
        Some(file) => UrdfSource::File(path.parent().unwrap_or(Path::new("")).join(file)),
    };
    let base_position = s.vector3("base_position")?.unwrap_or_else(Vector3::zeros);
    let rpy = s.vector3("base_rpy")?.unwrap_or_else(Vector3::zeros);
    let initial_q = s.required("initial_q", s.numbers("initial_q")?)?;
    let stiffness = match s.table().get("stiffness") {
        None => return Err(s.error("stiffness", "missing required key")),
        Some(Value::Array(_)) => s.numbers("stiffness")?.expect("present"),
        Some(_) => vec![s.number("stiffness")?.expect("present")],
    };
    if let Some(k) = stiffness.iter().find(|k| **k <= 0.0 || **k > 1e5) {
        return Err(s.error("stiffness", format!("{k} N m/rad is outside (0, 100000]")));
    }
    let damping_ratio = s.non_negative("damping_ratio")?.unwrap_or(0.7);
    if damping_ratio > 10.0 {
        return Err(s.error("damping_ratio", format!("{damping_ratio} is above 10")));
    }
    let tcp_link = s.string("tcp_link")?.unwrap_or_else(|| "tcp".to_string());
    Ok(RobotSettings {
        urdf,
        base_position,
        base_rpy: [rpy.x, rpy.y, rpy.z],
        initial_q,
        stiffness,
        damping_ratio,
        tcp_link,
    })
}

fn read_mechanism(s: &Section) -> Result<Mechanism, InputError> {
    let kind = s.required("kind", s.choice("kind", &[("prismatic", false), ("revolute", true)])?)?;
    let axis = s.required("axis", s.direction("axis")?)?;
    let hinge = s.vector3("hinge")?;
    let handle = s.required("handle", s.vector3("handle")?)?;
    let mass = s.required("mass", s.positive("mass")?)?;
    let kind = if kind {
        MechanismKind::Revolute {
            hinge: s.required("hinge", hinge)?,
        }
    } else {
        MechanismKind::Prismatic
    };
    let range = s.required("range", s.fixed_numbers("range", 2)?)?;
    let range = [range[0], range[1]];
    if range[0] >= range[1] {
        return Err(s.error("range", format!("[{}, {}] is reversed or empty", range[0], range[1])));
    }
    if range[0] > 0.0 || range[1] <= 0.0 {
        return Err(s.error(
            "range",
            "must contain the closed position 0 with room to open (lower <= 0 < upper)",
        ));
    }
    let mut mechanism = Mechanism {
        kind,
        axis,
        handle,
        mass,
        inertia: 0.0,
        range,
        friction: s.non_negative("friction")?.unwrap_or(0.0),
        damping: s.non_negative("damping")?.unwrap_or(0.0),
        spring: s.non_negative("spring")?.unwrap_or(0.0),
        latch: None,
    };
    let inertia = s.non_negative("inertia")?.unwrap_or(0.0);
    if let MechanismKind::Revolute { .. } = kind {
        if range[1] - range[0] > std::f64::consts::TAU {
            return Err(s.error("range", "a revolute range may span at most one turn (2 pi rad)"));
        }
        let r = mechanism.handle_radius();
        if r < 0.02 {
            return Err(s.error(
                "handle",
                format!("lies {r:.3} m from the hinge axis; it must be at least 0.02 m away"),
            ));
        }
        // The door's centre of mass lies halfway between hinge and handle.
        let minimum = mass * r * r / 4.0;
        mechanism.inertia = if inertia == 0.0 { mass * r * r / 3.0 } else { inertia };
        if mechanism.inertia < minimum {
            return Err(s.error(
                "inertia",
                format!(
                    "{inertia} kg m^2 is less than mass * r^2 / 4 = {minimum:.4}, impossible with the centre of mass halfway to the handle"
                ),
            ));
        }
    } else if inertia != 0.0 {
        return Err(s.error("inertia", "applies to revolute mechanisms only"));
    }
    if let Some(latch) = s.section("latch", &["release", "engage"])? {
        let release = latch.required("release", latch.positive("release")?)?;
        let engage = latch.required("engage", latch.positive("engage")?)?;
        if engage >= range[1] {
            return Err(latch.error(
                "engage",
                format!("{engage} must be less than the range end {}", range[1]),
            ));
        }
        mechanism.latch = Some(Latch { release, engage });
    }
    Ok(mechanism)
}

fn read_grasp(s: &Section, mechanism: &Mechanism) -> Result<Grasp, InputError> {
    let compliant = s
        .choice("kind", &[("rigid", false), ("compliant", true)])?
        .unwrap_or(false);
    let linear = s.positive("linear_stiffness")?;
    let angular = s.positive("angular_stiffness")?;
    let linear_damping = s.non_negative("linear_damping")?;
    let angular_damping = s.non_negative("angular_damping")?;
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
    Ok(Grasp { kind, approach })
}

fn read_controller(s: &Section, mechanism: &Mechanism) -> Result<ControllerSettings, InputError> {
    let strategy = s.choice("strategy", &STRATEGIES)?.unwrap_or(StrategyKind::Hierarchical);
    let kappa = s.positive("kappa")?.unwrap_or(10.0);
    let orientation = s
        .choice(
            "orientation",
            &[
                ("align", OrientationMode::Align),
                ("hold", OrientationMode::Hold),
                ("caging", OrientationMode::Caging),
            ],
        )?
        .unwrap_or(OrientationMode::Align);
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
    let e = s.section("estimator", &["kind", "direction", "time_constant", "min_speed"])?;
    let (estimator, direction) = match e {
        None => (EstimatorKind::Fixed, mechanism.tangent_at(0.0)),
        Some(e) => {
            let velocity = e
                .choice("kind", &[(FIXED_ESTIMATOR, false), (VELOCITY_FILTER_ESTIMATOR, true)])?
                .unwrap_or(false);
            let time_constant = e.positive("time_constant")?.unwrap_or(0.05);
            let min_speed = e.positive("min_speed")?.unwrap_or(0.005);
            let direction = e.direction("direction")?.unwrap_or_else(|| mechanism.tangent_at(0.0));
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
        estimator,
        direction,
    })
}

fn read_stop(s: &Section, mechanism: &Mechanism) -> Result<StopSettings, InputError> {
    let opening = s.number("opening")?.unwrap_or(mechanism.range[1]);
    if opening <= 0.0 || opening > mechanism.range[1] {
        return Err(s.error(
            "opening",
            format!(
                "{opening} is outside the mechanism's opening range (0, {}]",
                mechanism.range[1]
            ),
        ));
    }
    let max_force = s.positive("max_force")?.unwrap_or(100.0);
    Ok(StopSettings { opening, max_force })
}
