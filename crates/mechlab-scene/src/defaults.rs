//! The defaults of the scene keys a file may leave out, and the ranges of those it sets.

use mechlab_control::strategy::{NullspaceMode, OrientationMode, StrategyKind};
pub use mechlab_input::bounds::*;

/// `sim.dt` [s].
pub const DEFAULT_DT: f64 = 0.001;
/// `sim.gravity` [m/s^2].
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];
/// `sim.solver_iterations` [substeps per period].
pub const DEFAULT_SOLVER_ITERATIONS: usize = 1;

/// `robot.base_position` [m].
pub const DEFAULT_BASE_POSITION: [f64; 3] = [0.0; 3];
/// `robot.base_rpy` [rad].
pub const DEFAULT_BASE_RPY: [f64; 3] = [0.0; 3];
/// `robot.damping_ratio` [1].
pub const DEFAULT_DAMPING_RATIO: f64 = 0.7;
/// `robot.tcp_link`: the URDF link of the tool point.
pub const DEFAULT_TCP_LINK: &str = "tcp";
/// `robot.tcp_offset`: the tool point in the frame of `robot.tcp_link` [m].
pub const DEFAULT_TCP_OFFSET: [f64; 3] = [0.0; 3];
/// `robot.tcp_rpy`: the tool frame's orientation in the frame of `robot.tcp_link` [rad].
pub const DEFAULT_TCP_RPY: [f64; 3] = [0.0; 3];
/// `robot.armature`, every joint [kg m^2].
pub const DEFAULT_ARMATURE: f64 = 0.0;
/// `robot.joint_friction`, every joint [N m].
pub const DEFAULT_JOINT_FRICTION: f64 = 0.0;

/// `mechanism.friction` without an object URDF's `<dynamics>` [N or N m].
pub const DEFAULT_FRICTION: f64 = 0.0;
/// `mechanism.damping` without an object URDF's `<dynamics>` [N s/m or N m s/rad].
pub const DEFAULT_DAMPING: f64 = 0.0;
/// `mechanism.spring` [N/m or N m/rad].
pub const DEFAULT_SPRING: f64 = 0.0;
/// `mechanism.play` [m].
pub const DEFAULT_PLAY: f64 = 0.0;
/// `mechanism.base_position` of an object [m].
pub const DEFAULT_OBJECT_POSITION: [f64; 3] = [0.0; 3];
/// `mechanism.base_rpy` of an object [rad].
pub const DEFAULT_OBJECT_RPY: [f64; 3] = [0.0; 3];
/// The spherical inertia of a drawer given by the v1 keys, per kg of its mass [m^2]
/// (its mass sits at the handle).
pub const DRAWER_INERTIA_PER_KG: f64 = 0.01;

/// `grasp.linear_damping` and `grasp.angular_damping` per unit of the matching
/// stiffness [s].
pub const DEFAULT_GRASP_DAMPING_TIME: f64 = 0.01;
/// `grasp.slip.normal_force` [N].
pub const DEFAULT_NORMAL_FORCE: f64 = 20.0;
/// `grasp.slip.friction` [1].
pub const DEFAULT_SLIP_FRICTION: f64 = 0.5;

/// `controller.strategy`.
pub const DEFAULT_STRATEGY: StrategyKind = StrategyKind::Hierarchical;
/// `controller.kappa` [N/s].
pub const DEFAULT_KAPPA: f64 = 10.0;
/// `controller.orientation`.
pub const DEFAULT_ORIENTATION: OrientationMode = OrientationMode::Comply;
/// `controller.orientation_gain` [1/s].
pub const DEFAULT_ORIENTATION_GAIN: f64 = 1.0;
/// `controller.nullspace`.
pub const DEFAULT_NULLSPACE: NullspaceMode = NullspaceMode::JointCentering;
/// `controller.nullspace_gain` [1/s].
pub const DEFAULT_NULLSPACE_GAIN: f64 = 0.5;
/// `controller.joint_limit_margin` [rad].
pub const DEFAULT_JOINT_LIMIT_MARGIN: f64 = 0.1;
/// `controller.blocked_travel` [m].
pub const DEFAULT_BLOCKED_TRAVEL: f64 = 0.002;
/// `controller.blocked_pull` [N].
pub const DEFAULT_BLOCKED_PULL: f64 = 25.0;
/// `controller.blocked_lift_mass` [kg].
pub const DEFAULT_BLOCKED_LIFT_MASS: f64 = 5.0;
/// `controller.min_speed` [m/s]: the mean speed of the time budget rule
/// (docs/scene-format.md), so a mechanism opened no slower fits its budget.
pub const DEFAULT_EXPLORATION_SPEED: f64 = 0.01;
/// `controller.estimator.time_constant` [s].
pub const DEFAULT_TIME_CONSTANT: f64 = 0.05;
/// `controller.estimator.min_speed` [m/s].
pub const DEFAULT_MIN_SPEED: f64 = 0.005;

/// `stop.max_force` [N].
pub const DEFAULT_MAX_FORCE: f64 = 100.0;
/// `stop.max_contact_force` [N].
pub const DEFAULT_MAX_CONTACT_FORCE: f64 = 150.0;
/// `controller.safety_distance` [m].
pub const DEFAULT_SAFETY_DISTANCE: f64 = 0.03;
/// Largest `controller.safety_distance` [m].
pub const MAX_SAFETY_DISTANCE: f64 = 0.5;
/// `environment.friction` [1].
pub const DEFAULT_ENVIRONMENT_FRICTION: f64 = 0.5;
/// Largest friction coefficient of an `[[environment]]` entry [1].
pub const MAX_ENVIRONMENT_FRICTION: f64 = 10.0;
/// Smallest edge, radius or length of an `[[environment]]` shape or a mechanism's frame [m].
pub const MIN_OBJECT_SIZE: f64 = 0.001;
/// Smallest width or height of a mechanism's front, and depth of its frame [m].
pub const MIN_FRONT_SIZE: f64 = 0.05;
/// Largest edge, radius or length of an `[[environment]]` shape or a mechanism's frame [m].
pub const MAX_OBJECT_SIZE: f64 = 20.0;

/// `sensing.encoder_noise` [rad].
pub const DEFAULT_ENCODER_NOISE: f64 = 0.0;
/// `sensing.encoder_resolution` [rad].
pub const DEFAULT_ENCODER_RESOLUTION: f64 = 0.0;
/// `sensing.delay` [control periods].
pub const DEFAULT_SENSING_DELAY: u64 = 0;
/// `sensing.seed`.
pub const DEFAULT_SEED: u64 = 0;

/// The range of `sim.dt` [s]. Every bundled scene opens at twice the upper end
/// (0.004 s); at 0.005 s `drawer_vertical` stops on a torque limit.
pub const DT_RANGE: (f64, f64) = (1e-4, 0.002);
/// `sim.duration` at most [s].
pub const MAX_DURATION: f64 = 3600.0;
/// `|sim.gravity|` at most [m/s^2].
pub const MAX_GRAVITY: f64 = 100.0;
/// `sim.solver_iterations` at most.
pub const MAX_SOLVER_ITERATIONS: f64 = 64.0;
/// `robot.stiffness` [N m/rad].
pub const STIFFNESS_RANGE: (f64, f64) = (1.0, 1e5);
/// `robot.damping_ratio` at most [1].
pub const MAX_DAMPING_RATIO: f64 = 10.0;
/// `robot.armature` at most [kg m^2]: beyond the reflected rotor inertia of any arm's drive.
pub const MAX_ARMATURE: f64 = 100.0;
/// `robot.joint_friction` at most [N m]: above every joint torque limit of an arm this size.
pub const MAX_JOINT_FRICTION: f64 = 1000.0;
/// `mechanism.play` at most [m].
pub const MAX_PLAY: f64 = 0.05;
/// The least distance of a revolute mechanism's handle from its hinge axis [m].
pub const MIN_HANDLE_RADIUS: f64 = 0.02;
/// For an approach within this of vertical [deg], `mechanism.hinge_side`'s up is the
/// horizontal direction from the robot's base to the handle instead of world z.
pub const MAX_HINGE_VIEW_TILT_DEG: f64 = 10.0;
/// The smallest opening a run may aim at [m or rad] (`stop.opening`, the range end):
/// ten times the tolerance within which a mechanism counts as open.
pub const MIN_TRAVEL: f64 = 1e-3;
/// `grasp.slip.friction` at most: beyond the dry friction of any gripper pad.
pub const MAX_SLIP_FRICTION: f64 = 10.0;
/// How far `grasp.slip.axis` may tilt out of the plane across `grasp.approach` [deg].
pub const MAX_SLIP_AXIS_TILT_DEG: f64 = 1.0;
/// `grasp.misalignment` at most, either sign [deg].
pub const MAX_MISALIGNMENT_DEG: f64 = 45.0;
/// `grasp.misalignment_axis`: tool-frame y.
pub const DEFAULT_MISALIGNMENT_AXIS: [f64; 3] = [0.0, 1.0, 0.0];
/// `controller.joint_limit_margin` at most [rad].
pub const MAX_JOINT_LIMIT_MARGIN: f64 = 0.5;
/// `controller.blocked_lift_mass` at most [kg]: far beyond what the arm can lift.
pub const MAX_LIFT_MASS: f64 = 1000.0;
/// `controller.min_speed` at most [m/s]: beyond any household mechanism's opening speed.
pub const MAX_EXPLORATION_SPEED: f64 = 1.0;
/// `sensing.encoder_noise` and `sensing.encoder_resolution` at most [rad].
pub const MAX_ENCODER_ERROR: f64 = 0.1;
/// `sensing.delay` at most [control periods].
pub const MAX_SENSING_DELAY: u64 = 1000;
/// `sensing.seed` at most: every whole number up to it is exact in a TOML float as well.
pub const MAX_SEED: u64 = 1 << 53;
