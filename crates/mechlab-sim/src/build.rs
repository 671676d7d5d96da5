//! Building the world: the arm as a multibody, the mechanism on its fixed frame,
//! and the grasp that closes the loop.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::grasp::SlipContact;
use super::{MechanismJoint, RVector, to_rmatrix, to_rpose, to_rvector, x_onto};
use mechlab_robot::{JointVector, RobotModel, forward_kinematics};
use mechlab_scene::{Grasp, GraspKind, Mechanism, MechanismKind};

/// Rapier mass properties of a body: centre of mass in its frame, mass, and inertia tensor
/// about the centre of mass in its axes. A tensor diagonal in the body's axes keeps them
/// as principal axes; the eigen solve would pick an arbitrary frame among equal moments.
fn mass_properties(com: &Vector3<f64>, mass: f64, inertia: &Matrix3<f64>) -> MassProperties {
    let diagonal = inertia.diagonal();
    if *inertia == Matrix3::from_diagonal(&diagonal) {
        MassProperties::new(to_rvector(com), mass as f32, to_rvector(&diagonal))
    } else {
        MassProperties::with_inertia_matrix(to_rvector(com), mass as f32, to_rmatrix(inertia))
    }
}

/// The arm's bodies and joints in a physics world.
pub(super) struct Arm<const N: usize> {
    pub base: RigidBodyHandle,
    pub links: [RigidBodyHandle; N],
    pub joints: [MultibodyJointHandle; N],
    pub joint_axes: [RVector; N],
}

/// Adds the arm as a multibody with a fixed base, placed at `q0`, with the reflected
/// motor inertia `armature` and the Coulomb friction torque `friction` of its joints
/// (Rapier's per-dof multibody armature, added to the mass matrix diagonal, and its
/// dry joint friction, a velocity constraint bounded by the friction torque).
pub(super) fn build_arm<const N: usize>(
    physics: &mut PhysicsWorld,
    robot: &RobotModel<N>,
    q0: &JointVector<N>,
    armature: &JointVector<N>,
    friction: &JointVector<N>,
) -> Arm<N> {
    let poses = forward_kinematics(robot, q0);
    let base = physics.insert_body(RigidBodyBuilder::fixed().pose(to_rpose(&poses.base)));
    let links: [RigidBodyHandle; N] = std::array::from_fn(|i| {
        let inertial = &robot.links()[i + 1].inertial;
        let mass = MassProperties::with_inertia_matrix(
            to_rvector(&inertial.com),
            inertial.mass as f32,
            to_rmatrix(&inertial.inertia),
        );
        physics.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(to_rpose(&poses.moving[i]))
                .additional_mass_properties(mass)
                .can_sleep(false),
        )
    });
    let joints: [MultibodyJointHandle; N] = std::array::from_fn(|i| {
        let joint = &robot.joints[i];
        let align = x_onto(&joint.axis);
        let frame1 = joint.origin * Isometry3::from_parts(Translation3::identity(), align);
        let frame2 = Isometry3::from_parts(Translation3::identity(), align);
        let mut data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(to_rpose(&frame1))
            .local_frame2(to_rpose(&frame2))
            .contacts_enabled(false);
        if robot.is_limited(i) {
            data = data.limits(JointAxis::AngX, [joint.lower as f32, joint.upper as f32]);
        }
        let parent = if i == 0 { base } else { links[i - 1] };
        physics
            .insert_multibody_joint(parent, links[i], data)
            .expect("a serial chain has no loop")
    });
    let (arm, _) = physics.multibody_joints.get_mut(joints[0]).expect("arm multibody");
    arm.forward_kinematics(&physics.bodies, true);
    let mut displacement = vec![0.0f32; arm.ndofs()];
    let dofs = joints.map(|handle| {
        let link_id = physics.multibody_joints.get(handle).expect("joint").1;
        let (arm, _) = physics.multibody_joints.get(joints[0]).expect("arm multibody");
        arm.link(link_id).expect("link").assembly_id()
    });
    for (i, &dof) in dofs.iter().enumerate() {
        displacement[dof] = q0[i] as f32;
    }
    let (arm, _) = physics.multibody_joints.get_mut(joints[0]).expect("arm multibody");
    arm.apply_displacements(&displacement);
    // No hidden joint damping: the impedance law is the only damping.
    arm.damping_mut().fill(0.0);
    for (i, &dof) in dofs.iter().enumerate() {
        arm.armature_mut()[dof] = armature[i] as f32;
        arm.frictions_mut()[dof] = friction[i] as f32;
    }
    arm.forward_kinematics(&physics.bodies, true);
    arm.update_rigid_bodies(&mut physics.bodies, true);
    Arm {
        base,
        links,
        joints,
        joint_axes: robot.joints.each_ref().map(|j| to_rvector(&j.axis)),
    }
}

/// Adds the mechanism: a fixed frame and the moving part on one joint, with its
/// limits, dry friction, viscous damping and return spring. The moving part's frame
/// sits at [`Mechanism::body_origin`] with world axes and carries its full mass properties.
/// With play (prismatic guides), the joint's two linear axes across the opening axis
/// are free between Rapier joint limits at +-play/2: lateral backlash.
pub(super) fn build_mechanism(physics: &mut PhysicsWorld, m: &Mechanism) -> MechanismJoint {
    let align = x_onto(&m.axis);
    let origin = m.body_origin();
    let (mut mask, axis, coordinate, hinge) = match m.kind {
        MechanismKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX, 0, None),
        MechanismKind::Revolute { .. } => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX, 3, Some(origin)),
    };
    let lateral = [JointAxis::LinY, JointAxis::LinZ];
    if m.play > 0.0 {
        mask.remove(JointAxesMask::LIN_Y | JointAxesMask::LIN_Z);
    }
    // Rapier orders a joint's free dofs by axis: linear x, y, z, then angular x, y, z.
    let opening_dof = (!mask.bits() & ((1u8 << coordinate) - 1)).count_ones() as usize;
    let frame = physics.insert_body(RigidBodyBuilder::fixed());
    let body = physics.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(to_rvector(&origin))
            .additional_mass_properties(mass_properties(&(m.com - origin), m.mass, &m.inertia_tensor))
            .can_sleep(false),
    );
    let mut data = GenericJointBuilder::new(mask)
        .local_frame1(to_rpose(&Isometry3::from_parts(Translation3::from(origin), align)))
        .local_frame2(to_rpose(&Isometry3::from_parts(Translation3::identity(), align)))
        .limits(axis, [m.range[0] as f32, m.range[1] as f32])
        .contacts_enabled(false);
    if m.play > 0.0 {
        let half = (m.play / 2.0) as f32;
        for a in lateral {
            data = data.limits(a, [-half, half]);
        }
    }
    let handle = physics
        .insert_multibody_joint(frame, body, data)
        .expect("the mechanism joint has no loop");
    let (mb, link_id) = physics.multibody_joints.get_mut(handle).expect("mechanism");
    mb.forward_kinematics(&physics.bodies, true);
    let dof = mb.link(link_id).expect("link").assembly_id() + opening_dof;
    mb.damping_mut().fill(0.0);
    mb.damping_mut()[dof] = m.damping as f32;
    mb.frictions_mut()[dof] = m.friction as f32;
    if let Some(link) = mb.link_mut(link_id) {
        link.joint.set_spring(coordinate, m.spring as f32, 0.0);
    }
    MechanismJoint {
        handle,
        frame,
        body,
        coordinate,
        opening_dof,
        handle_local: m.handle - origin,
        closed_pose: Isometry3::from_parts(Translation3::from(origin), UnitQuaternion::identity()),
        axis: m.axis.into_inner(),
        hinge,
    }
}

/// Closes the grasp between the tool link (tool point at `tcp_offset` in it, at
/// world pose `tcp`) and the mechanism's moving part, satisfied at the start:
/// rigid, or a 6-d spring-damper (Rapier joint motors). A grasp that can slip
/// has the joint's x axis along the handle, held instead by the contact `slip`.
pub(super) fn build_grasp(
    physics: &mut PhysicsWorld,
    grasp: &Grasp,
    slip: Option<&SlipContact>,
    tool: RigidBodyHandle,
    tcp_offset: &Isometry3<f64>,
    tcp: &Isometry3<f64>,
    mechanism: &MechanismJoint,
) -> ImpulseJointHandle {
    let handle_in_part = mechanism.closed_pose.inverse() * tcp;
    let (mut frame1, mut frame2) = (*tcp_offset, handle_in_part);
    let mut locked = match grasp.kind {
        GraspKind::Rigid => JointAxesMask::LOCKED_FIXED_AXES,
        GraspKind::Compliant { .. } => JointAxesMask::empty(),
    };
    if let Some(slip) = grasp.slip {
        let along = Isometry3::from_parts(Translation3::identity(), x_onto(&(tcp.rotation.inverse() * slip.axis)));
        frame1 *= along;
        frame2 *= along;
        locked.remove(JointAxesMask::LIN_X);
    }
    let mut builder = GenericJointBuilder::new(locked)
        .local_frame1(to_rpose(&frame1))
        .local_frame2(to_rpose(&frame2))
        .contacts_enabled(false);
    if let GraspKind::Compliant {
        linear_stiffness,
        angular_stiffness,
        linear_damping,
        angular_damping,
    } = grasp.kind
    {
        for (axes, k, c) in [
            (
                [JointAxis::LinX, JointAxis::LinY, JointAxis::LinZ],
                linear_stiffness,
                linear_damping,
            ),
            (
                [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ],
                angular_stiffness,
                angular_damping,
            ),
        ] {
            for a in axes {
                builder = builder
                    .motor_model(a, MotorModel::ForceBased)
                    .motor_position(a, 0.0, k as f32, c as f32);
            }
        }
    }
    if let Some(slip) = slip {
        builder = slip.motor(builder);
    }
    physics
        .impulse_joints
        .insert(tool, mechanism.body, builder.build(), true)
}
