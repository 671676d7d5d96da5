//! The joint-impedance law of the robot's own controller (section II.B, eq. 4,
//! plus damping and gravity compensation as on the KUKA LWR):
//! tau = K (q_v - q) - D qd + g(q), clamped to the effort limits,
//! with D_jj = 2 zeta sqrt(K_jj (M_jj(q) + a_j)), a_j the reflected motor inertia
//! (armature) of joint j, which the robot's own controller knows.

use nalgebra::Vector3;

use mechlab_kinematics::{
    JointVector, LinkPoses, RobotModel, forward_kinematics, gravity_torques, mass_matrix_diagonal,
};

/// The immutable parameters of the impedance.
#[derive(Clone, Debug, PartialEq)]
pub struct JointImpedance<const N: usize> {
    /// K [N m/rad].
    pub stiffness: JointVector<N>,
    /// zeta: D_jj = 2 zeta sqrt(K_jj (M_jj(q) + a_j)).
    pub damping_ratio: f64,
    /// a_j: reflected motor inertia [kg m^2] on top of the links' M_jj.
    pub armature: JointVector<N>,
    /// Gravity the compensation cancels [m/s^2].
    pub gravity: Vector3<f64>,
    /// |tau_j| is clamped to these [N m].
    pub effort_limits: JointVector<N>,
}

/// One evaluation of the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceTorque<const N: usize> {
    /// The commanded torque, after clamping.
    pub torque: JointVector<N>,
    /// Which joints were clamped.
    pub saturated: [bool; N],
    /// K (q_v - q) - D qd: the torque less gravity compensation, before clamping
    /// (what the LWR's joint torque sensors see of the impedance).
    pub spring_damper: JointVector<N>,
}

impl<const N: usize> JointImpedance<N> {
    /// tau = K (q_v - q) - D qd + g(q), clamped.
    pub fn torque(
        &self,
        model: &RobotModel<N>,
        q: &JointVector<N>,
        qd: &JointVector<N>,
        q_v: &JointVector<N>,
    ) -> ImpedanceTorque<N> {
        self.torque_at(model, &forward_kinematics(model, q), q, qd, q_v)
    }

    /// [`JointImpedance::torque`] with the link poses at q already evaluated.
    pub fn torque_at(
        &self,
        model: &RobotModel<N>,
        poses: &LinkPoses<N>,
        q: &JointVector<N>,
        qd: &JointVector<N>,
        q_v: &JointVector<N>,
    ) -> ImpedanceTorque<N> {
        let inertia = mass_matrix_diagonal(model, poses) + self.armature;
        let damping = (self.stiffness.component_mul(&inertia)).map(f64::sqrt) * (2.0 * self.damping_ratio);
        let spring_damper = self.stiffness.component_mul(&(q_v - q)) - damping.component_mul(qd);
        let raw = spring_damper + gravity_torques(model, poses, &self.gravity);
        let mut saturated = [false; N];
        let torque = JointVector::from_fn(|i, _| {
            let limit = self.effort_limits[i];
            saturated[i] = raw[i].abs() > limit;
            raw[i].clamp(-limit, limit)
        });
        ImpedanceTorque {
            torque,
            saturated,
            spring_damper,
        }
    }
}
