//! Damped least-squares inverse kinematics for a tool-point position and tool
//! z-axis direction (the rotation about that axis stays free and follows the seed).

use nalgebra::{Matrix6, Unit, Vector3};

use super::model::{JointVector, RobotModel, Vector6, forward_kinematics, tcp_jacobian};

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
        let gram = jac * jac.transpose() + Matrix6::identity() * options.damping.powi(2);
        let Some(chol) = gram.cholesky() else { break };
        let mut step: JointVector<N> = jac.transpose() * chol.solve(&error);
        let largest = step.amax();
        if largest > options.max_step {
            step *= options.max_step / largest;
        }
        q = (q + step).sup(&lower).inf(&upper);
    }
    Err(IkFailure {
        position_error: errors.0,
        angle_error: errors.1,
        q,
    })
}
