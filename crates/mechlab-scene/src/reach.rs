//! Whether the arm can follow a mechanism's opening: with a rigid grasp the tool
//! frame moves with the handle, so at opening x it must reach the start tool
//! pose carried along by the mechanism's motion, position and full orientation.
//! The path is followed by continuation from the start configuration (damped
//! least squares, joint centering in the null space), in small steps, within
//! the joint limits. Setup level: robot and scene only, so `check` can use it.

use std::fmt;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::{Mechanism, MechanismKind};
use mechlab_robot::{JointVector, PoseIkFailure, PoseIkOptions, RobotModel, forward_kinematics, solve_tool_pose};

/// How closely the opening path is followed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathOptions {
    /// Largest travel of the handle between two checked points [m].
    pub max_step: f64,
    /// Every joint must stay this far inside its limits [rad].
    pub limit_margin: f64,
    /// A point counts as reached within this position error [m] and orientation error [rad].
    pub tolerance: f64,
    /// Iterations per point.
    pub max_iterations: usize,
    /// Lowest manipulability sqrt(det(J J^T)) allowed along the path.
    pub min_manipulability: f64,
}

impl Default for PathOptions {
    fn default() -> Self {
        PathOptions {
            max_step: 0.01,
            limit_margin: 0.0,
            tolerance: 1e-4,
            max_iterations: 200,
            min_manipulability: 0.0,
        }
    }
}

/// Why the path cannot be followed at some opening.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathProblem {
    /// The start configuration or a solution lies within the margin of joint `joint`'s limit (0-based).
    JointLimit { joint: usize },
    /// The tool pose is out of reach: the closest the solver came.
    OutOfReach { position_error: f64, angle_error: f64 },
    /// The solution is too close to a singularity.
    Singular { manipulability: f64 },
    /// Arm link `link` (1-based) passes `distance` [m] from an obstacle, nearer than allowed.
    Clearance { link: usize, distance: f64 },
}

/// Where and why the opening path cannot be followed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathFailure {
    /// The opening [m or rad] at which the tool cannot follow.
    pub opening: f64,
    pub problem: PathProblem,
}

impl fmt::Display for PathFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at opening {:.4}: ", self.opening)?;
        match self.problem {
            PathProblem::JointLimit { joint } => write!(f, "joint {} would have to pass its limit", joint + 1),
            PathProblem::OutOfReach {
                position_error,
                angle_error,
            } => write!(
                f,
                "the tool cannot reach the handle with the grasp's orientation (closest: {} m away, {:.1} deg off)",
                mechlab_input::rounded(position_error, 3),
                angle_error.to_degrees()
            ),
            PathProblem::Singular { manipulability } => {
                write!(f, "the arm passes a singularity (manipulability {manipulability:.4})")
            }
            PathProblem::Clearance { link, distance } => {
                write!(f, "link {link} passes {distance:.3} m from an obstacle")
            }
        }
    }
}

/// How well the path was followed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathReach {
    /// Points checked, the start included.
    pub points: usize,
    /// Smallest distance of any joint from its limit along the path [rad].
    pub limit_margin: f64,
    /// Smallest manipulability along the path.
    pub manipulability: f64,
}

/// The pose the mechanism's motion by opening `x` applies to points fixed to its moving part.
pub fn mechanism_motion(mechanism: &Mechanism, x: f64) -> Isometry3<f64> {
    match mechanism.kind {
        MechanismKind::Prismatic => Isometry3::from_parts(
            Translation3::from(mechanism.axis.into_inner() * x),
            UnitQuaternion::identity(),
        ),
        MechanismKind::Revolute { hinge } => {
            Translation3::from(hinge) * UnitQuaternion::from_axis_angle(&mechanism.axis, x) * Translation3::from(-hinge)
        }
    }
}

/// Length of the handle's path from closed to `opening` [m].
pub fn handle_travel(mechanism: &Mechanism, opening: f64) -> f64 {
    match mechanism.kind {
        MechanismKind::Prismatic => opening.abs(),
        MechanismKind::Revolute { .. } => opening.abs() * mechanism.handle_radius(),
    }
}

/// Manipulability sqrt(det(J J^T)) of the tool Jacobian at `q`.
pub fn manipulability<const N: usize>(robot: &RobotModel<N>, q: &JointVector<N>) -> f64 {
    mechlab_robot::start_quality(robot, q).manipulability
}

/// Follows the opening from closed (at `q0`, the tool on the handle) to `opening`
/// with a rigid grasp: the tool pose at x is the start pose moved by the mechanism.
/// Checks points at most `options.max_step` of handle travel apart.
pub fn follow_opening<const N: usize>(
    robot: &RobotModel<N>,
    mechanism: &Mechanism,
    q0: &JointVector<N>,
    opening: f64,
    options: &PathOptions,
) -> Result<PathReach, PathFailure> {
    follow_opening_judged(robot, mechanism, q0, opening, options, |_, _| Ok(()))
}

/// [`follow_opening`], with `judge(x, q)` asked at every checked point (the start at
/// x = 0 included): the path fails at the first point it refuses.
pub fn follow_opening_judged<const N: usize>(
    robot: &RobotModel<N>,
    mechanism: &Mechanism,
    q0: &JointVector<N>,
    opening: f64,
    options: &PathOptions,
    mut judge: impl FnMut(f64, &JointVector<N>) -> Result<(), PathProblem>,
) -> Result<PathReach, PathFailure> {
    let fail = |opening: f64, problem| Err(PathFailure { opening, problem });
    let start = forward_kinematics(robot, q0).tcp;
    let (mut margin, joint) = robot.least_limit_distance(q0);
    if margin < options.limit_margin {
        return fail(0.0, PathProblem::JointLimit { joint });
    }
    let mut lowest = manipulability(robot, q0);
    if lowest < options.min_manipulability {
        return fail(0.0, PathProblem::Singular { manipulability: lowest });
    }
    if let Err(problem) = judge(0.0, q0) {
        return fail(0.0, problem);
    }
    let intervals = (handle_travel(mechanism, opening) / options.max_step).ceil().max(1.0) as usize;
    let ik_options = PoseIkOptions {
        max_iterations: options.max_iterations,
        tolerance: options.tolerance,
        limit_margin: options.limit_margin,
    };
    let mut q = *q0;
    for k in 1..=intervals {
        let x = opening * k as f64 / intervals as f64;
        let target = mechanism_motion(mechanism, x) * start;
        q = solve_tool_pose(robot, &q, &target, &ik_options).map_err(|failure| PathFailure {
            opening: x,
            problem: match failure {
                PoseIkFailure::JointLimit { joint } => PathProblem::JointLimit { joint },
                PoseIkFailure::OutOfReach {
                    position_error,
                    angle_error,
                } => PathProblem::OutOfReach {
                    position_error,
                    angle_error,
                },
            },
        })?;
        let (m, joint) = robot.least_limit_distance(&q);
        if m < options.limit_margin {
            return fail(x, PathProblem::JointLimit { joint });
        }
        margin = margin.min(m);
        let w = manipulability(robot, &q);
        if w < options.min_manipulability {
            return fail(x, PathProblem::Singular { manipulability: w });
        }
        lowest = lowest.min(w);
        if let Err(problem) = judge(x, &q) {
            return fail(x, problem);
        }
    }
    Ok(PathReach {
        points: intervals + 1,
        limit_margin: margin,
        manipulability: lowest,
    })
}
