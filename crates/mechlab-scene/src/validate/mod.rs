//! The validation pass: a [`SceneFile`] whose keys have the right types becomes a
//! [`Scene`] once every value lies in its range and the keys agree with each other;
//! what a file leaves out takes its default from [`super::defaults`].

mod environment;
mod mechanism;

use std::path::{Path, PathBuf};

use nalgebra::{Unit, Vector3};
use toml::Value;

use super::defaults::*;
use super::schema::values::{NamedNumbers, Number, PerJoint, Required, Text, Texts, Vec3, Whole};
use super::schema::{ControllerFile, EstimatorFile, GraspFile, RobotFile, SceneFile, SensingFile, SimFile, StopFile};
use super::sweep::{check_sweep_entry, repeated_sweep_key};
use super::{
    ControllerSettings, Grasp, Mechanism, MechanismKind, RobotSettings, Scene, SensingSettings, SimSettings,
    StopSettings, UrdfSource,
};
use mechlab_control::estimator::EstimatorKind;
use mechlab_input::{InputError, shown};
use mechlab_robot::plain_path;

/// The keys of one table, for the errors that name them.
#[derive(Clone, Copy)]
pub(super) struct At<'a> {
    file: &'a Path,
    section: &'a str,
}

impl<'a> At<'a> {
    fn new(file: &'a Path, section: &'a str) -> Self {
        At { file, section }
    }

    pub fn error(&self, key: &str, reason: impl Into<String>) -> InputError {
        let key = if self.section.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.section)
        };
        InputError::new(self.file, key, reason)
    }

    /// A required key's value, or "missing required key".
    pub fn required<T>(&self, key: &str, Required(value): Required<T>) -> Result<T, InputError> {
        value.ok_or_else(|| self.error(key, "missing required key"))
    }

    /// "`x` is outside [lower, upper] unit".
    pub fn out_of_range(&self, key: &str, x: f64, (lower, upper): (f64, f64), unit: &str) -> InputError {
        self.error(
            key,
            format!("{} is outside [{}, {}]{unit}", shown(x), shown(lower), shown(upper)),
        )
    }

    /// A number from `range.0` to `range.1` (`unit` for the message).
    pub fn within(&self, key: &str, Number(x): Number, range: (f64, f64), unit: &str) -> Result<f64, InputError> {
        if (range.0..=range.1).contains(&x) {
            Ok(x)
        } else {
            Err(self.out_of_range(key, x, range, unit))
        }
    }

    /// A number > 0.
    pub fn positive(&self, key: &str, Number(x): Number) -> Result<f64, InputError> {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.error(key, format!("must be positive, not {}", shown(x))))
        }
    }

    /// A number >= 0.
    pub fn non_negative(&self, key: &str, Number(x): Number) -> Result<f64, InputError> {
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.error(key, format!("must not be negative, not {}", shown(x))))
        }
    }

    /// A 3-vector whose elements lie within `limit` of zero (positions in the world).
    pub fn bounded(&self, key: &str, Vec3(v): Vec3, limit: f64, unit: &str) -> Result<Vector3<f64>, InputError> {
        match v.iter().find(|x| x.abs() > limit) {
            Some(x) => Err(self.out_of_range(key, *x, (-limit, limit), unit)),
            None => Ok(v),
        }
    }

    /// A non-zero 3-vector, normalised. It is scaled by its largest element first,
    /// so that neither huge nor tiny elements overflow or vanish in the norm.
    pub fn direction(&self, key: &str, Vec3(v): Vec3) -> Result<Unit<Vector3<f64>>, InputError> {
        if v.amax() == 0.0 {
            return Err(self.error(key, "must be a non-zero direction"));
        }
        Ok(Unit::new_normalize(v / v.amax()))
    }

    /// A whole number from 0 to `upper`.
    fn whole(&self, key: &str, value: Whole, upper: u64) -> Result<u64, InputError> {
        let refused = |x: String| self.error(key, format!("must be a whole number from 0 to {upper}, not {x}"));
        match value {
            Whole::Integer(i) => u64::try_from(i)
                .ok()
                .filter(|n| *n <= upper)
                .ok_or_else(|| refused(i.to_string())),
            Whole::Number(x) if x.fract() != 0.0 || !(0.0..=upper as f64).contains(&x) => Err(refused(shown(x))),
            Whole::Number(x) => Ok(x as u64),
        }
    }
}

/// `value` checked by `check`, or `default` where the file leaves it out.
pub(super) fn or<T, U>(
    value: Option<T>,
    default: U,
    check: impl FnOnce(T) -> Result<U, InputError>,
) -> Result<U, InputError> {
    value.map_or(Ok(default), check)
}

/// Validates a scene file read from `path`.
pub(super) fn scene(path: &Path, file: SceneFile) -> Result<Scene, InputError> {
    let root = At::new(path, "");
    let name = root.required("name", file.name)?.0;
    if name.trim().is_empty() {
        return Err(root.error("name", "must not be empty"));
    }
    let class = file.class.map(|c| c.0);
    if class.as_ref().is_some_and(|c| c.trim().is_empty()) {
        return Err(root.error("class", "must not be empty"));
    }
    let sim = sim(&At::new(path, "sim"), file.sim)?;
    let robot = robot(path, &At::new(path, "robot"), file.robot)?;
    let facing = mechanism::Facing {
        approach: match &file.grasp {
            GraspFile::Rigid(r) => r.approach,
            GraspFile::Compliant(c) => c.approach,
        },
        robot_base: robot.base_position,
    };
    let mechanism = mechanism::mechanism(path, &At::new(path, "mechanism"), file.mechanism, &facing)?;
    let grasp = mechanism::grasp(&At::new(path, "grasp"), file.grasp, &mechanism)?;
    let controller = controller(&At::new(path, "controller"), file.controller, &grasp)?;
    let stop = stop(&At::new(path, "stop"), file.stop, &mechanism)?;
    let sensing = sensing(&At::new(path, "sensing"), file.sensing)?;
    Ok(Scene {
        path: path.to_path_buf(),
        name,
        description: file.description.map(|d| d.0),
        class,
        sim,
        robot,
        mechanism,
        grasp,
        controller,
        stop,
        sensing,
        sweep: sweep(path, file.sweep.map(|s| s.0))?,
        environment: environment::environment(path, file.environment.unwrap_or_default())?,
    })
}

fn sim(s: &At, f: SimFile) -> Result<SimSettings, InputError> {
    let dt = or(f.dt, DEFAULT_DT, |x| {
        s.within("dt", x, DT_RANGE, " s (the supported periods)")
    })?;
    let duration = s.within(
        "duration",
        s.required("duration", f.duration)?,
        (dt, MAX_DURATION),
        " s (one period sim.dt to an hour)",
    )?;
    let gravity = f.gravity.map_or(Vector3::from(DEFAULT_GRAVITY), |g| g.0);
    if gravity.norm() > MAX_GRAVITY {
        return Err(s.error(
            "gravity",
            format!("|g| = {} m/s^2 is not plausible", shown(gravity.norm())),
        ));
    }
    let iterations = or(f.solver_iterations, DEFAULT_SOLVER_ITERATIONS as f64, |x| {
        s.positive("solver_iterations", x)
    })?;
    if iterations.fract() != 0.0 || iterations > MAX_SOLVER_ITERATIONS {
        return Err(s.error(
            "solver_iterations",
            format!(
                "must be a whole number from 1 to {MAX_SOLVER_ITERATIONS}, not {}",
                shown(iterations)
            ),
        ));
    }
    Ok(SimSettings {
        dt,
        duration,
        gravity,
        solver_iterations: iterations as usize,
    })
}

fn robot(path: &Path, s: &At, f: RobotFile) -> Result<RobotSettings, InputError> {
    let scene_dir = path.parent().unwrap_or(Path::new(""));
    let urdf = match f.urdf {
        None => UrdfSource::Bundled,
        Some(Text(file)) if file.trim().is_empty() => return Err(s.error("urdf", "must name a file")),
        Some(Text(uri)) if uri.starts_with("package://") => UrdfSource::Package(uri),
        Some(Text(uri)) => UrdfSource::File(plain_path(&uri, scene_dir).map_err(|u| s.error("urdf", u.to_string()))?),
    };
    let base_position = or(f.base_position, Vector3::from(DEFAULT_BASE_POSITION), |v| {
        s.bounded("base_position", v, MAX_POSITION, " m")
    })?;
    let rpy = or(f.base_rpy, Vector3::from(DEFAULT_BASE_RPY), |v| {
        s.bounded("base_rpy", v, MAX_ANGLE, " rad")
    })?;
    let initial_q = f.initial_q.map(|q| q.0);
    if let Some(q) = initial_q.iter().flatten().find(|q| q.abs() > MAX_ANGLE) {
        return Err(s.out_of_range("initial_q", *q, (-MAX_ANGLE, MAX_ANGLE), " rad"));
    }
    let stiffness = per_joint(
        s,
        "stiffness",
        s.required("stiffness", f.stiffness)?,
        STIFFNESS_RANGE,
        " N m/rad",
    )?;
    let armature = or(f.armature, vec![DEFAULT_ARMATURE], |v| {
        per_joint(s, "armature", v, (0.0, MAX_ARMATURE), " kg m^2")
    })?;
    let joint_friction = or(f.joint_friction, vec![DEFAULT_JOINT_FRICTION], |v| {
        per_joint(s, "joint_friction", v, (0.0, MAX_JOINT_FRICTION), " N m")
    })?;
    let damping_ratio = or(f.damping_ratio, DEFAULT_DAMPING_RATIO, |x| {
        s.non_negative("damping_ratio", x)
    })?;
    if damping_ratio > MAX_DAMPING_RATIO {
        return Err(s.error(
            "damping_ratio",
            format!("{} is above {MAX_DAMPING_RATIO}", shown(damping_ratio)),
        ));
    }
    let tcp_link = f.tcp_link.map_or_else(|| DEFAULT_TCP_LINK.to_string(), |t| t.0);
    let base_link = f.base_link.map(|t| t.0);
    if base_link.as_ref().is_some_and(|b| b.trim().is_empty()) {
        return Err(s.error("base_link", "must name a link"));
    }
    let locked_joints = locked_joints(s, f.locked_joints)?;
    let tcp_offset = or(f.tcp_offset, Vector3::from(DEFAULT_TCP_OFFSET), |v| {
        s.bounded("tcp_offset", v, MAX_POSITION, " m")
    })?;
    let tcp_rpy = or(f.tcp_rpy, Vector3::from(DEFAULT_TCP_RPY), |v| {
        s.bounded("tcp_rpy", v, MAX_ANGLE, " rad")
    })?;
    let package_path = package_path(s, scene_dir, f.package_path)?;
    Ok(RobotSettings {
        urdf,
        base_position,
        base_rpy: [rpy.x, rpy.y, rpy.z],
        initial_q,
        stiffness,
        damping_ratio,
        tcp_link,
        base_link,
        locked_joints,
        tcp_offset,
        tcp_rpy: [tcp_rpy.x, tcp_rpy.y, tcp_rpy.z],
        package_path,
        armature,
        joint_friction,
        self_collision: f.self_collision.is_none_or(|f| f.0),
    })
}

/// `robot.locked_joints`: every value within [`MAX_POSITION`] (rad or m; the URDF's
/// limits are checked with the robot).
fn locked_joints(s: &At, table: Option<NamedNumbers>) -> Result<Vec<(String, f64)>, InputError> {
    let values = table.map(|t| t.0).unwrap_or_default();
    match values.iter().find(|(_, x)| x.abs() > MAX_POSITION) {
        Some((name, x)) => Err(s.error(
            "locked_joints",
            format!(
                "`{name}` = {} is outside [{}, {}] (rad or m)",
                shown(*x),
                shown(-MAX_POSITION),
                shown(MAX_POSITION)
            ),
        )),
        None => Ok(values),
    }
}

/// `robot.package_path`: folders relative to the scene's, each of which must exist.
fn package_path(s: &At, scene_dir: &Path, folders: Option<Texts>) -> Result<Vec<PathBuf>, InputError> {
    let package_path: Vec<PathBuf> = folders
        .map(|p| p.0)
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
    Ok(package_path)
}

/// A per-joint key (one number for every joint, or one per joint; the count is checked
/// against the robot by [`crate::setup::Setup`]) whose values lie in `range`.
fn per_joint(s: &At, key: &str, values: PerJoint, range: (f64, f64), unit: &str) -> Result<Vec<f64>, InputError> {
    match values.0.iter().find(|x| !(range.0..=range.1).contains(*x)) {
        Some(x) => Err(s.out_of_range(key, *x, range, unit)),
        None => Ok(values.0),
    }
}

/// The `[controller]` table; the first guess of d defaults to minus `grasp.approach`
/// (pull straight back out of the handle): the controller never reads the true tangent.
fn controller(s: &At, f: ControllerFile, grasp: &Grasp) -> Result<ControllerSettings, InputError> {
    let kappa = or(f.kappa, DEFAULT_KAPPA, |x| s.positive("kappa", x))?;
    let orientation_gain = or(f.orientation_gain, DEFAULT_ORIENTATION_GAIN, |x| {
        s.positive("orientation_gain", x)
    })?;
    let nullspace_gain = or(f.nullspace_gain, DEFAULT_NULLSPACE_GAIN, |x| {
        s.positive("nullspace_gain", x)
    })?;
    let joint_limit_margin = or(f.joint_limit_margin, DEFAULT_JOINT_LIMIT_MARGIN, |x| {
        s.non_negative("joint_limit_margin", x)
    })?;
    if joint_limit_margin > MAX_JOINT_LIMIT_MARGIN {
        return Err(s.error(
            "joint_limit_margin",
            format!("{joint_limit_margin} rad is more than {MAX_JOINT_LIMIT_MARGIN} rad"),
        ));
    }
    let blocked_travel = or(f.blocked_travel, DEFAULT_BLOCKED_TRAVEL, |x| {
        s.positive("blocked_travel", x)
    })?;
    let blocked_pull = or(f.blocked_pull, DEFAULT_BLOCKED_PULL, |x| s.positive("blocked_pull", x))?;
    let blocked_lift_mass = or(f.blocked_lift_mass, DEFAULT_BLOCKED_LIFT_MASS, |x| {
        s.within("blocked_lift_mass", x, (0.0, MAX_LIFT_MASS), " kg")
    })?;
    let min_speed = or(f.min_speed, DEFAULT_EXPLORATION_SPEED, |x| {
        s.within("min_speed", x, (0.0, MAX_EXPLORATION_SPEED), " m/s")
    })?;
    let (estimator, direction) = estimator(&At::new(s.file, "controller.estimator"), f.estimator, grasp)?;
    let safety_distance = or(f.safety_distance, DEFAULT_SAFETY_DISTANCE, |x| {
        s.within("safety_distance", x, (MIN_OBJECT_SIZE, MAX_SAFETY_DISTANCE), " m")
    })?;
    Ok(ControllerSettings {
        strategy: f.strategy.map_or(DEFAULT_STRATEGY, |c| c.0),
        kappa,
        orientation: f.orientation.map_or(DEFAULT_ORIENTATION, |c| c.0),
        orientation_gain,
        nullspace: f.nullspace.map_or(DEFAULT_NULLSPACE, |c| c.0),
        nullspace_gain,
        joint_limit_margin,
        blocked_travel,
        blocked_pull,
        blocked_lift_mass,
        min_speed,
        estimator,
        direction,
        collision_avoidance: f.collision_avoidance.is_none_or(|f| f.0),
        safety_distance,
    })
}

/// The velocity filter with its default time constant and least speed.
fn default_filter() -> EstimatorKind {
    EstimatorKind::VelocityFilter {
        time_constant: DEFAULT_TIME_CONSTANT,
        min_speed: DEFAULT_MIN_SPEED,
    }
}

/// The `[controller.estimator]` table: the estimator and the first d.
fn estimator(
    s: &At,
    f: Option<EstimatorFile>,
    grasp: &Grasp,
) -> Result<(EstimatorKind, Unit<Vector3<f64>>), InputError> {
    let (kind, direction) = match f {
        None => (default_filter(), None),
        Some(EstimatorFile::Fixed(e)) => (EstimatorKind::Fixed, e.direction),
        Some(EstimatorFile::VelocityFilter(e)) => {
            let time_constant = or(e.time_constant, DEFAULT_TIME_CONSTANT, |x| {
                s.positive("time_constant", x)
            })?;
            let min_speed = or(e.min_speed, DEFAULT_MIN_SPEED, |x| s.positive("min_speed", x))?;
            let kind = EstimatorKind::VelocityFilter {
                time_constant,
                min_speed,
            };
            (kind, e.direction)
        }
    };
    Ok((kind, or(direction, -grasp.approach, |d| s.direction("direction", d))?))
}

fn stop(s: &At, f: StopFile, mechanism: &Mechanism) -> Result<StopSettings, InputError> {
    let end = mechanism.range[1];
    let degrees = match f.opening_deg {
        Some(_) if mechanism.kind == MechanismKind::Prismatic => {
            return Err(s.error("opening_deg", "applies to revolute mechanisms only"));
        }
        Some(_) if f.opening.is_some() => {
            return Err(s.error(
                "opening_deg",
                "give stop.opening [rad] or stop.opening_deg [deg], not both",
            ));
        }
        Some(Number(x)) => {
            let (lower, upper) = (MIN_TRAVEL.to_degrees(), end.to_degrees());
            if !(lower..=upper).contains(&x) {
                return Err(s.error(
                    "opening_deg",
                    format!(
                        "{} is outside [{lower:.3}, {upper:.3}] deg (the least travel to the range end)",
                        shown(x)
                    ),
                ));
            }
            Some(x.to_radians().min(end))
        }
        None => None,
    };
    let opening = degrees.unwrap_or_else(|| f.opening.map_or(end, |x| x.0));
    if !(MIN_TRAVEL..=end).contains(&opening) {
        return Err(s.out_of_range(
            "opening",
            opening,
            (MIN_TRAVEL, end),
            " (the least travel to the range end)",
        ));
    }
    let max_force = or(f.max_force, DEFAULT_MAX_FORCE, |x| s.positive("max_force", x))?;
    let max_contact_force = or(f.max_contact_force, DEFAULT_MAX_CONTACT_FORCE, |x| {
        s.positive("max_contact_force", x)
    })?;
    Ok(StopSettings {
        opening,
        max_force,
        max_contact_force,
    })
}

fn sensing(s: &At, f: SensingFile) -> Result<SensingSettings, InputError> {
    let error = |key: &str, value: Option<Number>, default: f64| {
        or(value, default, |x| s.within(key, x, (0.0, MAX_ENCODER_ERROR), " rad"))
    };
    Ok(SensingSettings {
        encoder_noise: error("encoder_noise", f.encoder_noise, DEFAULT_ENCODER_NOISE)?,
        encoder_resolution: error("encoder_resolution", f.encoder_resolution, DEFAULT_ENCODER_RESOLUTION)?,
        delay: or(f.delay, DEFAULT_SENSING_DELAY, |w| {
            s.whole("delay", w, MAX_SENSING_DELAY)
        })? as usize,
        seed: or(f.seed, DEFAULT_SEED, |w| s.whole("seed", w, MAX_SEED))?,
    })
}

/// The `[sweep]` table: key -> values, in file order.
fn sweep(path: &Path, table: Option<Value>) -> Result<Vec<(String, Vec<Value>)>, InputError> {
    let table = match table {
        None => return Ok(Vec::new()),
        Some(Value::Table(table)) => table,
        Some(other) => {
            return Err(InputError::new(
                path,
                "sweep",
                format!("expected a table, found {other}"),
            ));
        }
    };
    let mut sweep = Vec::new();
    for (key, values) in table {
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
        check_sweep_entry(&key, &values).map_err(|reason| InputError::new(path, &key_name, reason))?;
        sweep.push((key, values));
    }
    if let Some(key) = repeated_sweep_key(sweep.iter().map(|(k, v)| (k.as_str(), v.as_slice()))) {
        return Err(InputError::new(
            path,
            "sweep",
            format!("`{key}` is swept by more than one entry"),
        ));
    }
    Ok(sweep)
}
