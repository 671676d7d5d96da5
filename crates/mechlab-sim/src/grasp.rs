//! A grasp that can slip along the handle (`[grasp.slip]`): along the handle the
//! fingers' pads hold by dry friction, modelled as a stiff contact spring in
//! series with a Coulomb slider. The spring is a Rapier joint motor on the
//! grasp joint's x axis (which runs along the handle), its force capped at mu N;
//! after every step, where the pads were pulled beyond the spring's reach the
//! contact sticks again at the new place (friction has no memory).

use nalgebra::Isometry3;
use rapier3d::prelude::*;

use super::from_rpose;
use mechlab_scene::{GraspKind, GraspSlip};

/// Stiffness of the pads' contact along the handle for a rigid grasp [N/m]:
/// 0.1 mm of give at 10 N.
const RIGID_PAD_STIFFNESS: f64 = 1e5;

/// The slipping contact of one grasp.
#[derive(Clone, Copy, Debug)]
pub(super) struct SlipContact {
    /// Contact spring along the handle [N/m] and its damping [N s/m].
    stiffness: f32,
    damping: f32,
    /// mu N [N].
    holding_force: f32,
}

impl SlipContact {
    /// The contact of a grasp of `kind` that slips as `slip` says: a compliant grasp's
    /// own linear spring, or stiff pads for a rigid one.
    pub fn new(slip: &GraspSlip, kind: &GraspKind) -> Self {
        let (stiffness, damping) = match *kind {
            GraspKind::Rigid => (RIGID_PAD_STIFFNESS, 0.01 * RIGID_PAD_STIFFNESS),
            GraspKind::Compliant {
                linear_stiffness,
                linear_damping,
                ..
            } => (linear_stiffness, linear_damping),
        };
        SlipContact {
            stiffness: stiffness as f32,
            damping: damping as f32,
            holding_force: slip.holding_force() as f32,
        }
    }

    /// The grasp joint's motor along the handle (its x axis): the contact spring, capped at mu N.
    pub fn motor(&self, builder: GenericJointBuilder) -> GenericJointBuilder {
        builder
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_position(JointAxis::LinX, 0.0, self.stiffness, self.damping)
            .motor_max_force(JointAxis::LinX, self.holding_force)
    }

    /// After a step: moves the contact's rest point along the handle so that the
    /// spring is stretched by at most mu N / k (where the pads slid, they stick again).
    pub fn follow(&self, joint: &mut ImpulseJoint, tool: &Isometry3<f64>, part: &Isometry3<f64>) {
        let frame1 = tool * from_rpose(&joint.data.local_frame1);
        let frame2 = part * from_rpose(&joint.data.local_frame2);
        // Rapier's joint coordinate along x: (frame2 - frame1) . x1, world frame.
        let along =
            (frame2.translation.vector - frame1.translation.vector).dot(&(frame1.rotation * nalgebra::Vector3::x()));
        let reach = f64::from(self.holding_force / self.stiffness);
        let rest = f64::from(joint.data.motors[0].target_pos);
        let stretch = along - rest;
        if stretch.abs() > reach {
            let rest = along - reach * stretch.signum();
            joint
                .data
                .set_motor_position(JointAxis::LinX, rest as f32, self.stiffness, self.damping);
        }
    }
}
