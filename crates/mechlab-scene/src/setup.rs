//! A scene made ready to run: its robot model loaded and the start pose solved.
//!
//! The robot's joint count N is known only once its URDF is read, so a set-up
//! scene is an [`AnySetup`] holding a [`Setup<N>`] of one supported count;
//! [`with_setup!`](crate::with_setup) runs generic code on whichever it holds.

use std::sync::Arc;

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::collide::{ArmShapes, Obstacle, first_intersection, nearer_than, obstacles};
use crate::reach::{
    PathFailure, PathOptions, PathProblem, PathReach, follow_opening, follow_opening_judged, mechanism_motion,
};
use crate::{BUNDLED_URDF, Scene, UrdfSource};
use mechlab_input::{InputError, rounded};
use mechlab_robot::{
    AnyRobot, ArmRequest, JointVector, LoadedArm, POSTURE_ZONE, PackagePath, RobotModel, StartCriteria, StartFailure,
    ToolTarget, UrdfKey, UrdfProblem, arm_from_urdf, forward_kinematics, load_arm, resolve, rotation_from_rpy,
    start_candidates,
};

mod model;
pub use model::{
    BLOCKED_HELD_TIME_S, DIVERGENCE_RATE_FACTOR, FORCE_WINDOW_S, JOINT_LIMIT_GAIN, LEVEL_PINV, OPENING_TOLERANCE,
    PULL_BOUND, RunModel, SATURATION_LIMIT_S, SETTLE_TIME_S, StopRules,
};

/// Everything `run` checks before it simulates (`mechlab check` stops here), for an
/// arm with N joints; a run compiles it to its [`RunModel`].
#[derive(Clone, Debug)]
pub struct Setup<const N: usize> {
    pub scene: Scene,
    pub robot: Arc<RobotModel<N>>,
    /// Joint stiffness K [N m/rad], one per joint.
    pub stiffness: JointVector<N>,
    /// Reflected motor inertia [kg m^2], one per joint (`robot.armature`).
    pub armature: JointVector<N>,
    /// Coulomb friction torque [N m], one per joint (`robot.joint_friction`).
    pub joint_friction: JointVector<N>,
    /// Start configuration: the tool point on the handle, z along `grasp.approach`.
    pub q0: JointVector<N>,
    /// Whether `robot.initial_q` led to `q0`.
    pub start: Start,
    /// Why the start `robot.initial_q` leads to was not used, if it was given and not.
    pub start_note: Option<String>,
    /// How the path check followed the opening from `q0`.
    pub path: PathReach,
    /// What was changed in the robot's description to make it usable (see
    /// [`mechlab_robot::LoadedArm`]).
    pub warnings: Vec<String>,
    /// The names of the objects an arm link may touch, as indexed by the contacts
    /// (the order of [`crate::collide::obstacles`]).
    pub obstacle_names: Vec<String>,
}

/// Where the start pose came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// `robot.initial_q` led to it.
    Given,
    /// The workbench chose it from its own candidates.
    Chosen,
}

impl Start {
    /// The word `--json` writes.
    pub fn name(self) -> &'static str {
        match self {
            Start::Given => "given",
            Start::Chosen => "chosen",
        }
    }
}

/// A set-up scene for a robot of one of the supported joint counts.
#[derive(Clone, Debug)]
pub enum AnySetup {
    Six(Setup<6>),
    Seven(Setup<7>),
}

/// Evaluates `$body` with `$setup` bound to the [`Setup<N>`] inside an [`AnySetup`],
/// for whichever joint count it has (the body is compiled once per count).
#[macro_export]
macro_rules! with_setup {
    ($any:expr, $setup:ident => $body:expr) => {
        match $any {
            $crate::setup::AnySetup::Six($setup) => $body,
            $crate::setup::AnySetup::Seven($setup) => $body,
        }
    };
}

impl AnySetup {
    /// Loads the scene's robot, checks the per-joint keys against it and solves the start pose.
    pub fn new(scene: Scene) -> Result<AnySetup, InputError> {
        let LoadedArm { robot, warnings } = scene_robot(&scene)?;
        Ok(match robot {
            AnyRobot::Six(model) => AnySetup::Six(Setup::new(scene, model, warnings)?),
            AnyRobot::Seven(model) => AnySetup::Seven(Setup::new(scene, model, warnings)?),
        })
    }

    /// The validated scene.
    pub fn scene(&self) -> &Scene {
        crate::with_setup!(self, s => &s.scene)
    }

    /// The number of actuated joints of the robot.
    pub fn joint_count(&self) -> usize {
        match self {
            AnySetup::Six(_) => 6,
            AnySetup::Seven(_) => 7,
        }
    }

    /// What was changed in the robot's description to make it usable, each naming its link.
    pub fn warnings(&self) -> &[String] {
        crate::with_setup!(self, s => &s.warnings)
    }

    /// Whether `robot.initial_q` led to the start, and why not if it was given and did not.
    pub fn start(&self) -> (Start, Option<&str>) {
        crate::with_setup!(self, s => (s.start, s.start_note.as_deref()))
    }

    /// How the path check followed the opening from the start.
    pub fn path(&self) -> PathReach {
        crate::with_setup!(self, s => s.path)
    }

    /// The start configuration, one angle per joint.
    pub fn q0(&self) -> Vec<f64> {
        crate::with_setup!(self, s => s.q0.iter().copied().collect())
    }
}

/// The robot model `scene`'s `[robot]` keys describe, with the loader's warnings; a
/// problem is an input error on the key it belongs to.
pub fn scene_robot(scene: &Scene) -> Result<LoadedArm, InputError> {
    let settings = &scene.robot;
    let tool = (settings.tcp_offset != Vector3::zeros() || settings.tcp_rpy != [0.0; 3]).then(|| {
        Isometry3::from_parts(
            Translation3::from(settings.tcp_offset),
            rotation_from_rpy(settings.tcp_rpy),
        )
    });
    let request = ArmRequest {
        tcp_link: &settings.tcp_link,
        base_link: settings.base_link.as_deref(),
        locked_joints: &settings.locked_joints,
        tool,
        base: Isometry3::from_parts(
            Translation3::from(settings.base_position),
            rotation_from_rpy(settings.base_rpy),
        ),
    };
    let packages = PackagePath::from_environment(&settings.package_path);
    match &settings.urdf {
        UrdfSource::Bundled => arm_from_urdf(BUNDLED_URDF, &request),
        UrdfSource::File(path) => load_arm(path, &request, &packages),
        UrdfSource::Package(uri) => {
            let path = resolve(uri, &scene.path, &packages)
                .map_err(|u| InputError::new(&scene.path, "robot.urdf", format!("'{uri}': {u}")))?;
            load_arm(&path, &request, &packages)
        }
    }
    .map_err(|UrdfProblem { key, reason }| {
        let key = match key {
            UrdfKey::File => "robot.urdf",
            UrdfKey::TcpLink => "robot.tcp_link",
            UrdfKey::BaseLink => "robot.base_link",
            UrdfKey::LockedJoints => "robot.locked_joints",
        };
        InputError::new(&scene.path, key, reason)
    })
}

/// The input error of a start pose that could not be found.
fn start_error<const N: usize>(
    scene: &Scene,
    robot: &RobotModel<N>,
    seeded: bool,
    criteria: &StartCriteria,
    failure: &StartFailure<N>,
) -> InputError {
    let from = if seeded {
        "starting from robot.initial_q".to_string()
    } else {
        format!("from any of {} starts", criteria.seeds)
    };
    match failure {
        StartFailure::Unreachable(closest) => InputError::new(
            &scene.path,
            "mechanism.handle",
            format!(
                "the arm cannot put its tool point on the handle with z along grasp.approach within its joint \
                 limits, {from} (closest: {} m away, z off by {:.1} deg)",
                rounded(closest.position_error, 3),
                closest.angle_error.to_degrees()
            ),
        ),
        StartFailure::Poor(q, quality) => {
            let (key, what) = if seeded {
                ("robot.initial_q", "the start it leads to")
            } else {
                ("mechanism.handle", "the best start that reaches the handle")
            };
            let problem = if quality.limit_margin < criteria.min_limit_margin {
                let joint = (0..N)
                    .filter(|&i| robot.is_limited(i))
                    .min_by(|&a, &b| {
                        let m = |i: usize| (q[i] - robot.joints[i].lower).min(robot.joints[i].upper - q[i]);
                        m(a).total_cmp(&m(b))
                    })
                    .unwrap_or(0);
                format!(
                    "lies {:.3} rad from a limit of joint {} ({}); at least {} rad is needed",
                    quality.limit_margin,
                    joint + 1,
                    robot.joints[joint].name,
                    criteria.min_limit_margin
                )
            } else {
                format!(
                    "is near a singularity (manipulability {:.2e}, at least {:.0e} is needed)",
                    quality.manipulability, criteria.min_manipulability
                )
            };
            InputError::new(&scene.path, key, format!("{what} {problem}"))
        }
    }
}

/// The arm's and the scene's collision shapes; a shape parry cannot build is an input
/// error on the robot's URDF, the mechanism's, or the environment entry.
fn collision_geometry<const N: usize>(
    scene: &Scene,
    robot: &RobotModel<N>,
) -> Result<(ArmShapes, Vec<Obstacle>), InputError> {
    let arm = ArmShapes::new(robot).map_err(|e| InputError::new(&scene.path, "robot.urdf", e.to_string()))?;
    let obstacles = obstacles(scene).map_err(|(name, index, reason)| {
        let key = match scene.environment.iter().position(|o| o.name == name) {
            Some(i) => format!("environment[{i}]"),
            None => "mechanism.urdf".to_string(),
        };
        InputError::new(&scene.path, key, format!("'{name}': collision shape {index}: {reason}"))
    })?;
    Ok((arm, obstacles))
}

impl<const N: usize> Setup<N> {
    /// Checks `scene`'s per-joint keys against `robot` and solves the start pose;
    /// `warnings` are the robot loader's.
    pub fn new(scene: Scene, robot: RobotModel<N>, warnings: Vec<String>) -> Result<Setup<N>, InputError> {
        let settings = &scene.robot;
        let per_joint = |key: &str, values: &[f64], one_for_all: bool| -> Result<JointVector<N>, InputError> {
            match values.len() {
                1 if one_for_all => Ok(JointVector::repeat(values[0])),
                n if n == N => Ok(JointVector::from_column_slice(values)),
                n => Err(InputError::new(
                    &scene.path,
                    key,
                    format!(
                        "expected {}{N} numbers (one per joint of '{}'), found {n}",
                        if one_for_all { "one number or " } else { "" },
                        robot.name
                    ),
                )),
            }
        };
        let stiffness = per_joint("robot.stiffness", &settings.stiffness, true)?;
        let armature = per_joint("robot.armature", &settings.armature, true)?;
        let joint_friction = per_joint("robot.joint_friction", &settings.joint_friction, true)?;
        let seed = match &settings.initial_q {
            Some(q) => Some(per_joint("robot.initial_q", q, false)?),
            None => None,
        };
        let (arm_shapes, obstacles) = collision_geometry(&scene, &robot)?;
        let (q0, start, start_note, path) = choose_start(&scene, &robot, seed.as_ref(), (&arm_shapes, &obstacles))?;
        Ok(Setup {
            scene,
            robot: Arc::new(robot),
            stiffness,
            armature,
            joint_friction,
            q0,
            start,
            start_note,
            path,
            warnings,
            obstacle_names: obstacles.into_iter().map(|o| o.name).collect(),
        })
    }
}

/// The start pose: the first candidate from which the tool can follow the whole
/// opening. `seed` (`robot.initial_q`) is tried first; when the start it leads to is
/// poor or cannot follow the opening, the workbench's own candidates are tried, and
/// the note says why the seed's was not used. Without any that works, the error says
/// what the closest lacked.
fn choose_start<const N: usize>(
    scene: &Scene,
    robot: &RobotModel<N>,
    seed: Option<&JointVector<N>>,
    geometry: Geometry,
) -> Result<(JointVector<N>, Start, Option<String>, PathReach), InputError> {
    let Some(seed) = seed else {
        let (q0, path) = follow_from(scene, robot, None, geometry)?;
        return Ok((q0, Start::Chosen, None, path));
    };
    let refused = match follow_from(scene, robot, Some(seed), geometry) {
        Ok((q0, path)) => return Ok((q0, Start::Given, None, path)),
        Err(refused) => refused,
    };
    let (q0, path) = follow_from(scene, robot, None, geometry).map_err(|e| {
        InputError::new(
            &scene.path,
            &e.key,
            format!("{}; robot.initial_q: {}", e.reason, refused.reason),
        )
    })?;
    let note = format!(
        "not used: {}; the workbench's own start is used instead",
        refused.reason
    );
    Ok((q0, Start::Chosen, Some(note), path))
}

/// The path check's options for `scene`: every joint stays as far inside its limits
/// as the run needs, half `controller.joint_limit_margin` (where the run ends as
/// blocked at a limit).
pub fn path_options(scene: &Scene) -> PathOptions {
    PathOptions {
        limit_margin: 0.5 * scene.controller.joint_limit_margin,
        ..PathOptions::default()
    }
}

/// With this environment variable set, a start from which the opening path check
/// fails is used anyway (the best-ranked one that intersects nothing): a test-only switch that measures
/// whether the check refuses what the controller can do (`scripts/check_agreement.py`).
pub const SKIP_PATH_CHECK: &str = "MECHLAB_SKIP_PATH_CHECK";

/// The path check from `q0` with every arm link also kept `clearance` [m] from the
/// obstacles (the moving ones carried by the opening) at each checked point.
pub fn follow_opening_clear<const N: usize>(
    robot: &RobotModel<N>,
    (arm, obstacles): Geometry,
    scene: &Scene,
    q0: &JointVector<N>,
    options: &PathOptions,
    clearance: f64,
) -> Result<PathReach, PathFailure> {
    let clear = |x: f64, q: &JointVector<N>| {
        let poses = forward_kinematics(robot, q);
        let links: Vec<Isometry3<f64>> = std::iter::once(poses.base).chain(poses.moving).collect();
        let motion = mechanism_motion(&scene.mechanism, x);
        match nearer_than::<N>(arm, &links, obstacles, &motion, clearance) {
            Some((link, distance)) => Err(PathProblem::Clearance { link, distance }),
            None => Ok(()),
        }
    };
    follow_opening_judged(robot, &scene.mechanism, q0, scene.stop.opening, options, clear)
}

/// Of the starts whose path passes (in rank order, with whether the path keeps the
/// safety distance from the obstacles), the one with the most room: among those that
/// keep clear if any, the best-ranked whose path keeps every joint `margin` inside its
/// limits and the manipulability at or above the posture task's zone; failing that,
/// of those at or above that manipulability the one whose path keeps farthest from
/// the limits; failing that, the best-ranked.
fn roomiest<const N: usize>(
    passed: &[(JointVector<N>, PathReach, bool)],
    margin: f64,
) -> Option<(JointVector<N>, PathReach)> {
    let any_clear = passed.iter().any(|(_, _, clear)| *clear);
    let pool = || passed.iter().filter(move |(_, _, clear)| *clear || !any_clear);
    let conditioned = |path: &PathReach| path.manipulability >= POSTURE_ZONE.manipulability;
    pool()
        .find(|(_, path, _)| conditioned(path) && path.limit_margin >= margin)
        .or_else(|| {
            pool().filter(|(_, path, _)| conditioned(path)).fold(
                None,
                |widest: Option<&(JointVector<N>, PathReach, bool)>, c| match widest {
                    Some(w) if w.1.limit_margin >= c.1.limit_margin => Some(w),
                    _ => Some(c),
                },
            )
        })
        .or_else(|| pool().next())
        .map(|(q, path, _)| (*q, *path))
}

/// The arm's collision shapes and the objects it must not start inside.
pub type Geometry<'a> = (&'a ArmShapes, &'a [Obstacle]);

/// The start pose from `seed` (or from the workbench's candidates without it) that
/// intersects nothing and from which the tool follows the whole opening, the one of
/// [`roomiest`]. The path check's own bound is half the joint-limit margin, and the
/// run's q trails the path under load by the impedance's deflection.
fn follow_from<const N: usize>(
    scene: &Scene,
    robot: &RobotModel<N>,
    seed: Option<&JointVector<N>>,
    (arm_shapes, obstacles): Geometry,
) -> Result<(JointVector<N>, PathReach), InputError> {
    let target = ToolTarget {
        position: scene.mechanism.handle,
        z_axis: scene.grasp.approach,
    };
    let criteria = StartCriteria::default();
    let candidates = start_candidates(robot, &target, seed, &criteria)
        .map_err(|failure| start_error(scene, robot, seed.is_some(), &criteria, &failure))?;
    let options = path_options(scene);
    let mut first_failure = None;
    let mut first_collision = None;
    let mut first_free = None;
    // The candidates whose path passes, in rank order, and whether that path also keeps
    // every link `controller.safety_distance` from the obstacles.
    let mut passed = Vec::new();
    for (q, _) in &candidates {
        let poses = forward_kinematics(robot, q);
        let links: Vec<Isometry3<f64>> = std::iter::once(poses.base).chain(poses.moving).collect();
        if let Some(hit) = first_intersection(robot, arm_shapes, &links, obstacles) {
            first_collision.get_or_insert(hit);
            continue;
        }
        first_free.get_or_insert(*q);
        match follow_opening(robot, &scene.mechanism, q, scene.stop.opening, &options) {
            Ok(path) => {
                let geometry = (arm_shapes, obstacles);
                let clearance = scene.controller.safety_distance;
                let keeps_clear = follow_opening_clear(robot, geometry, scene, q, &options, clearance).is_ok();
                passed.push((*q, path, keeps_clear));
            }
            Err(failure) => {
                first_failure.get_or_insert(failure);
            }
        }
    }
    if let Some(start) = roomiest(&passed, scene.controller.joint_limit_margin) {
        return Ok(start);
    }
    let Some(failure) = first_failure else {
        let (link, object) = first_collision.expect("at least one start was checked");
        let (key, what) = if seed.is_some() {
            ("robot.initial_q", "the start it leads to")
        } else {
            ("mechanism.handle", "every start that reaches the handle")
        };
        return Err(InputError::new(
            &scene.path,
            key,
            format!("{what} intersects: link '{link}' is inside '{object}'"),
        ));
    };
    if let (Some(q), Some(_)) = (first_free, std::env::var_os(SKIP_PATH_CHECK)) {
        let (limit_margin, _) = robot.least_limit_distance(&q);
        let manipulability = crate::reach::manipulability(robot, &q);
        return Ok((
            q,
            PathReach {
                points: 1,
                limit_margin,
                manipulability,
            },
        ));
    }
    Err(InputError::new(
        &scene.path,
        "stop.opening",
        format!(
            "the tool cannot follow the opening with the grasp's orientation within the joint limits from {}: \
             {failure}",
            if seed.is_some() {
                "the start robot.initial_q leads to".to_string()
            } else {
                format!("any of the {} starts that reach the handle", candidates.len())
            }
        ),
    ))
}
