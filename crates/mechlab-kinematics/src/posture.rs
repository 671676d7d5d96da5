//! A posture measure for the arm's self-motion: how close the joints are to their
//! limits and the tool Jacobian to a singularity, and the joint direction that
//! improves both. The controller's posture task and the opening path check both
//! move along it, so that they treat the arm's redundancy alike.

use nalgebra::Matrix6;

use crate::{JointVector, RobotModel, forward_kinematics, tcp_jacobian};

/// Where the posture measure acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostureZone {
    /// A joint closer than this to a limit is pushed away from it [rad].
    pub limit_distance: f64,
    /// Below this manipulability sqrt(det(J J^T)) the arm is pushed up its gradient.
    pub manipulability: f64,
}

/// The zone of the bundled LWR's workspace: 0.3 rad from a limit (the joint-limit
/// level acts within 0.2 rad at the default margin), manipulability 0.01 (the LWR
/// has 0.02-0.06 in its workspace).
pub const POSTURE_ZONE: PostureZone = PostureZone {
    limit_distance: 0.3,
    manipulability: 0.01,
};

/// Step of the manipulability's finite-difference gradient [rad].
const GRADIENT_STEP: f64 = 1e-6;

/// Manipulability sqrt(det(J J^T)) of the tool Jacobian at `q` (0 at a singularity).
pub fn manipulability<const N: usize>(model: &RobotModel<N>, q: &JointVector<N>) -> f64 {
    let jacobian = tcp_jacobian(model, &forward_kinematics(model, q));
    let gram: Matrix6<f64> = jacobian * jacobian.transpose();
    gram.cholesky().map_or(0.0, |c| c.l_dirty().diagonal().product())
}

/// The joint direction that improves the posture at `q` [rad], zero outside `zone`:
/// minus the gradient of P(q) = 1/2 sum_i max(0, z - d_i)^2 (d_i the distance of
/// joint i from its nearer limit, z the zone's), plus, below the zone's
/// manipulability w_0, the gradient of w scaled to (w_0 - w) / w_0 times z.
pub fn posture_direction<const N: usize>(
    model: &RobotModel<N>,
    q: &JointVector<N>,
    zone: &PostureZone,
) -> JointVector<N> {
    let z = zone.limit_distance;
    let mut direction = JointVector::from_fn(|i, _| {
        let joint = &model.joints[i];
        if !model.is_limited(i) {
            return 0.0;
        }
        let (below, above) = (q[i] - joint.lower, joint.upper - q[i]);
        if below < above {
            (z - below).max(0.0)
        } else {
            -(z - above).max(0.0)
        }
    });
    let w = manipulability(model, q);
    if w < zone.manipulability {
        let gradient = JointVector::<N>::from_fn(|i, _| {
            let mut moved = *q;
            moved[i] += GRADIENT_STEP;
            (manipulability(model, &moved) - w) / GRADIENT_STEP
        });
        if let Some(up) = gradient.try_normalize(1e-12) {
            direction += up * (z * (zone.manipulability - w) / zone.manipulability);
        }
    }
    direction
}
