//! Damped least-squares inverse kinematics, one step rule for two targets: a
//! tool-point position with a tool z-axis direction (the rotation about that
//! axis stays free and follows the seed), and a full tool pose followed with
//! joint centering in the null space.

use nalgebra::{Isometry3, Matrix6, SMatrix, Unit, Vector3};

use super::model::{Jacobian, JointVector, RobotModel, Vector6, forward_kinematics, tcp_jacobian};
use super::posture::{POSTURE_ZONE, posture_direction};

/// Where the tool point should be and where its z axis should point.
#[derive(Clone, Copy, Debug)]
pub struct ToolTarget {
    pub position: Vector3<f64>,
    pub z_axis: Unit<Vector3<f64>>,
}

/// How the solver iterates.
#[derive(Clone, Copy, Debug)]
pub struct IkOptions {
    pub max_iterations: usize,
    /// Converged once the position error [m] and the z-axis angle [rad] are both below this.
    pub tolerance: f64,
    /// Damping lambda of J^T (J J^T + lambda^2 I)^-1.
    pub damping: f64,
    /// Largest joint step per iteration [rad].
    pub max_step: f64,
    /// The solution must stay this far inside the joint limits [rad].
    pub limit_margin: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 2000,
            tolerance: 1e-9,
            damping: 0.02,
            max_step: 0.1,
            limit_margin: 0.0,
        }
    }
}

/// The best the solver reached when it did not converge.
#[derive(Clone, Copy, Debug)]
pub struct IkFailure<const N: usize> {
    pub position_error: f64,
    pub angle_error: f64,
    pub q: JointVector<N>,
}

/// Rotation vector (axis * angle) that turns direction `from` onto `to`.
pub fn rotation_between(from: &Vector3<f64>, to: &Vector3<f64>) -> Vector3<f64> {
    let cross = from.cross(to);
    let sin = cross.norm();
    let cos = from.dot(to);
    let angle = sin.atan2(cos);
    if sin > 1e-12 {
        cross * (angle / sin)
    } else if cos > 0.0 {
        Vector3::zeros()
    } else {
        // Opposite directions: any axis perpendicular to `from` will do.
        let helper = if from.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        from.cross(&helper).normalize() * std::f64::consts::PI
    }
}

/// Solves for a configuration near `seed` that puts the tool point on `target`.
pub fn solve_tool_target<const N: usize>(
    model: &RobotModel<N>,
    seed: &JointVector<N>,
    target: &ToolTarget,
    options: &IkOptions,
) -> Result<JointVector<N>, IkFailure<N>> {
    let lower = model.lower_limits().add_scalar(options.limit_margin);
    let upper = model.upper_limits().add_scalar(-options.limit_margin);
    let mut q = seed.sup(&lower).inf(&upper);
    let mut errors = (f64::INFINITY, f64::INFINITY);
    for _ in 0..options.max_iterations {
        let poses = forward_kinematics(model, &q);
        let z = poses.tcp.rotation * Vector3::z();
        let position_error = target.position - poses.tcp.translation.vector;
        let swing = rotation_between(&z, &target.z_axis);
        errors = (position_error.norm(), swing.norm());
        if errors.0 < options.tolerance && errors.1 < options.tolerance {
            return Ok(q);
        }
        // Rotation about z is free: drop it from the angular rows.
        let mut jac = tcp_jacobian(model, &poses);
        let free = z * z.transpose();
        let angular = jac.fixed_rows::<3>(3) - free * jac.fixed_rows::<3>(3);
        jac.fixed_rows_mut::<3>(3).copy_from(&angular);
        let mut error = Vector6::zeros();
        error.fixed_rows_mut::<3>(0).copy_from(&position_error);
        error.fixed_rows_mut::<3>(3).copy_from(&swing);
        let Some(step) = damped_step(&jac, &error, options.damping, None, options.max_step) else {
            break;
        };
        q = (q + step).sup(&lower).inf(&upper);
    }
    Err(IkFailure {
        position_error: errors.0,
        angle_error: errors.1,
        q,
    })
}

/// One damped least-squares step J^T (J J^T + damping^2 I)^-1 error, plus
/// `null_pull` (a direction and its gain) projected into the null space of the damped inverse, scaled so
/// that no joint moves more than `max_step` [rad]. `None` when J J^T + damping^2 I
/// cannot be factored (a non-finite Jacobian).
fn damped_step<const N: usize>(
    jac: &Jacobian<N>,
    error: &Vector6,
    damping: f64,
    null_pull: Option<(JointVector<N>, f64)>,
    max_step: f64,
) -> Option<JointVector<N>> {
    let gram = (jac * jac.transpose() + Matrix6::identity() * damping.powi(2)).cholesky()?;
    let mut step: JointVector<N> = jac.transpose() * gram.solve(error);
    if let Some((direction, gain)) = null_pull {
        let null_projector = SMatrix::<f64, N, N>::identity() - jac.transpose() * gram.solve(jac);
        step += null_projector * direction * gain;
    }
    let largest = step.amax();
    if largest > max_step {
        step *= max_step / largest;
    }
    Some(step)
}

/// One step of [`solve_tool_pose`] with the joints it would push past their bounds
/// held (their columns out of J), as the controller's joint-limit level holds them,
/// so that the other joints take up their motion; at most N passes.
fn held_step<const N: usize>(
    jac: &Jacobian<N>,
    error: &Vector6,
    pull: &JointVector<N>,
    (q, lower, upper): (&JointVector<N>, &JointVector<N>, &JointVector<N>),
) -> Option<JointVector<N>> {
    // Small, so that the centering leaks little into the tool pose (the damped
    // projector's leak grows with DAMPING^2); near singularities the step cap holds.
    const DAMPING: f64 = 1e-3;
    const CENTERING_GAIN: f64 = 0.05;
    const MAX_JOINT_STEP: f64 = 0.1;
    let mut held = [false; N];
    let mut step = JointVector::zeros();
    for _ in 0..=N {
        let free = |v: &JointVector<N>| JointVector::<N>::from_fn(|i, _| if held[i] { 0.0 } else { v[i] });
        let mut j = *jac;
        for (i, h) in held.iter().enumerate() {
            if *h {
                j.column_mut(i).fill(0.0);
            }
        }
        step = free(&damped_step(
            &j,
            error,
            DAMPING,
            Some((free(pull), CENTERING_GAIN)),
            MAX_JOINT_STEP,
        )?);
        let next = q + step;
        let mut added = false;
        for i in 0..N {
            if !held[i] && (next[i] < lower[i] || next[i] > upper[i]) {
                held[i] = true;
                added = true;
            }
        }
        if !added {
            break;
        }
    }
    Some(step)
}

/// How [`solve_tool_pose`] iterates.
#[derive(Clone, Copy, Debug)]
pub struct PoseIkOptions {
    pub max_iterations: usize,
    /// Converged once the position error [m] and the rotation error [rad] are both below this.
    pub tolerance: f64,
    /// The solution must stay this far inside the joint limits [rad].
    pub limit_margin: f64,
}

/// Why [`solve_tool_pose`] did not converge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PoseIkFailure {
    /// Joint `joint` (0-based) ended on its limit (less the margin).
    JointLimit { joint: usize },
    /// The closest the solver came.
    OutOfReach { position_error: f64, angle_error: f64 },
}

/// Damped least-squares steps from `seed` to the tool pose `target`, the joints
/// kept inside their limits (less the margin) and drawn towards mid-range in the
/// null space of the tool Jacobian: a continuation step along a path of poses.
pub fn solve_tool_pose<const N: usize>(
    model: &RobotModel<N>,
    seed: &JointVector<N>,
    target: &Isometry3<f64>,
    options: &PoseIkOptions,
) -> Result<JointVector<N>, PoseIkFailure> {
    let lower = model.lower_limits().add_scalar(options.limit_margin);
    let upper = model.upper_limits().add_scalar(-options.limit_margin);
    let mid = model.mid_range();
    let mut q = *seed;
    let mut errors = (f64::INFINITY, f64::INFINITY);
    for _ in 0..options.max_iterations {
        let poses = forward_kinematics(model, &q);
        let position_error = target.translation.vector - poses.tcp.translation.vector;
        let rotation_error = (target.rotation * poses.tcp.rotation.inverse()).scaled_axis();
        errors = (position_error.norm(), rotation_error.norm());
        if errors.0 < options.tolerance && errors.1 < options.tolerance {
            return Ok(q);
        }
        let jac = tcp_jacobian(model, &poses);
        let mut error = Vector6::zeros();
        error.fixed_rows_mut::<3>(0).copy_from(&position_error);
        error.fixed_rows_mut::<3>(3).copy_from(&rotation_error);
        // Mid-range and, near a limit or a singularity, the controller's posture task.
        let pull = mid - q + posture_direction(model, &q, &POSTURE_ZONE);
        let Some(step) = held_step(&jac, &error, &pull, (&q, &lower, &upper)) else {
            break;
        };
        q = (q + step).sup(&lower).inf(&upper);
    }
    match (0..N).find(|&i| q[i] <= lower[i] || q[i] >= upper[i]) {
        Some(joint) => Err(PoseIkFailure::JointLimit { joint }),
        None => Err(PoseIkFailure::OutOfReach {
            position_error: errors.0,
            angle_error: errors.1,
        }),
    }
}
