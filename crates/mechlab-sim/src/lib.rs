//! The physical world in Rapier: the arm as a multibody, the mechanism as a
//! one-joint multibody on a fixed frame (with limits, dry friction, viscous
//! damping, return spring and latch), and the grasp as an impulse joint that
//! closes the loop. Also what is sensed: joint state for the robot, ground
//! truth (grasp force, mechanism state, true tangent) for metrics only.
//!
//! Rapier works in f32 with glam types; everything here converts at the boundary.

mod build;
pub mod contacts;
mod grasp;
mod proximity;
pub mod sensing;
pub mod shapes;

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use build::{build_arm, build_grasp, build_mechanism};
use contacts::ContactSummary;
use grasp::SlipContact;
use mechlab_control::Measurement;
use mechlab_control::avoidance::Proximities;
use mechlab_robot::{JointVector, LinkPoses, RobotModel, forward_kinematics};
use mechlab_scene::Latch;
use mechlab_scene::collide::{ArmShapes, Obstacle};
use mechlab_scene::setup::Setup;
use proximity::ProximityColliders;
use sensing::Sensing;

type RVector = rapier3d::math::Vector;
type RPose = rapier3d::math::Pose;
type RRotation = rapier3d::math::Rotation;

fn to_rvector(v: &Vector3<f64>) -> RVector {
    RVector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn from_rvector(v: RVector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn to_rrotation(q: &UnitQuaternion<f64>) -> RRotation {
    RRotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize()
}

fn to_rpose(iso: &Isometry3<f64>) -> RPose {
    RPose::from_parts(to_rvector(&iso.translation.vector), to_rrotation(&iso.rotation))
}

/// A Rapier pose as an f64 isometry.
pub fn from_rpose(pose: &RPose) -> Isometry3<f64> {
    let r = pose.rotation;
    Isometry3::from_parts(
        Translation3::from(from_rvector(pose.translation)),
        UnitQuaternion::new_normalize(Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64)),
    )
}

fn to_rmatrix(m: &Matrix3<f64>) -> rapier3d::math::Matrix {
    rapier3d::math::Matrix::from_cols(
        to_rvector(&m.column(0).into_owned()),
        to_rvector(&m.column(1).into_owned()),
        to_rvector(&m.column(2).into_owned()),
    )
}

/// The rotation that takes the x axis onto `axis` (Rapier joints move along or about their frame's x).
fn x_onto(axis: &Unit<Vector3<f64>>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(mechlab_robot::rotation_between(&Vector3::x(), axis))
}

/// The mechanism as the simulator knows it (ground truth: metrics and logs only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MechanismState {
    /// Opening [m or rad] and its rate.
    pub position: f64,
    pub velocity: f64,
    /// Unit direction the handle moves in when opening.
    pub tangent: Vector3<f64>,
    /// Handle point, world frame.
    pub handle: Vector3<f64>,
}

/// How the mechanism's joint coordinate is stored in its multibody.
#[derive(Clone, Copy, Debug)]
struct MechanismJoint {
    handle: MultibodyJointHandle,
    /// The fixed frame and the moving part.
    frame: RigidBodyHandle,
    body: RigidBodyHandle,
    /// Index into the joint's spatial coordinates: 0 (linear x) or 3 (angular x).
    coordinate: usize,
    /// Index of the opening among the joint's free dofs (the lateral ones of play come first).
    opening_dof: usize,
    /// Handle point in the moving body's frame.
    handle_local: Vector3<f64>,
    /// The moving body's world pose when closed.
    closed_pose: Isometry3<f64>,
    /// Opening direction or hinge axis, world frame.
    axis: Vector3<f64>,
    /// Hinge point (revolute).
    hinge: Option<Vector3<f64>>,
}

/// The mutable physical state of a run and the handles into it.
pub struct World<const N: usize> {
    physics: PhysicsWorld,
    base: RigidBodyHandle,
    /// `links[i]`: the body moved by joint i.
    links: [RigidBodyHandle; N],
    joints: [MultibodyJointHandle; N],
    /// Joint axes in their child link's frame.
    joint_axes: [RVector; N],
    mechanism: MechanismJoint,
    latch: Option<Latch>,
    grasp: ImpulseJointHandle,
    /// The grasp's slipping contact along the handle, if it can slip.
    slip: Option<SlipContact>,
    dt: f64,
    /// Joint rates over the last step, from successive joint readings.
    joint_rates: JointVector<N>,
    /// The encoder model, unless sensing is ideal (`[sensing]` all zero).
    sensing: Option<Sensing<N>>,
    /// The arm's contacts over the last step.
    contacts: ContactSummary,
    /// The colliders the avoidance's distance queries run over.
    proximity: ProximityColliders,
    /// Whether the grasp is closed.
    grasped: bool,
}

impl<const N: usize> Clone for World<N> {
    /// A copy that steps on exactly as the original. Rapier's pipelines hold only
    /// workspace and start afresh (what the last step quarantined is not copied).
    fn clone(&self) -> Self {
        let p = &self.physics;
        World {
            physics: PhysicsWorld {
                gravity: p.gravity,
                integration_parameters: p.integration_parameters,
                islands: p.islands.clone(),
                broad_phase: p.broad_phase.clone(),
                narrow_phase: p.narrow_phase.clone(),
                bodies: p.bodies.clone(),
                colliders: p.colliders.clone(),
                impulse_joints: p.impulse_joints.clone(),
                multibody_joints: p.multibody_joints.clone(),
                soft_bodies: p.soft_bodies.clone(),
                ccd_solver: p.ccd_solver.clone(),
                ..PhysicsWorld::default()
            },
            base: self.base,
            links: self.links,
            joints: self.joints,
            joint_axes: self.joint_axes,
            mechanism: self.mechanism,
            latch: self.latch,
            grasp: self.grasp,
            slip: self.slip,
            dt: self.dt,
            joint_rates: self.joint_rates,
            sensing: self.sensing.clone(),
            contacts: self.contacts,
            proximity: self.proximity.clone(),
            grasped: self.grasped,
        }
    }
}

impl<const N: usize> World<N> {
    /// Builds the world of a set-up scene with the arm at its start pose and the grasp
    /// closed, every collider in place (see [`contacts`]). `shapes` and `obstacles` are
    /// the arm's and the scene's collision geometry (`ArmShapes::new`, `collide::obstacles`).
    pub fn with_colliders(setup: &Setup<N>, shapes: &ArmShapes, obstacles: &[Obstacle]) -> World<N> {
        let scene = &setup.scene;
        let robot = &setup.robot;
        let mut physics = PhysicsWorld::new();
        physics.gravity = to_rvector(&scene.sim.gravity);
        physics.integration_parameters.dt = scene.sim.dt as f32;
        physics.integration_parameters.num_solver_iterations = scene.sim.solver_iterations;
        // No continuous collision detection: at 1 ms a link moving 2 m/s advances 2 mm
        // a step, less than the thinnest board of a carcass.
        physics.integration_parameters.max_ccd_substeps = 0;

        let arm = build_arm(&mut physics, robot, &setup.q0, &setup.armature, &setup.joint_friction);
        let mechanism = build_mechanism(&mut physics, &scene.mechanism);
        let bodies: Vec<RigidBodyHandle> = std::iter::once(arm.base).chain(arm.links).collect();
        let proximity = ProximityColliders::new(
            contacts::add_arm(&mut physics, shapes, &bodies, scene.robot.self_collision),
            add_obstacles(&mut physics, obstacles, &mechanism),
        );
        let tcp = forward_kinematics(robot, &setup.q0).tcp;
        let tool = arm.links[N - 1];
        let slip = scene.grasp.slip.map(|slip| SlipContact::new(&slip, &scene.grasp.kind));
        let grasp = build_grasp(
            &mut physics,
            &scene.grasp,
            slip.as_ref(),
            tool,
            &robot.tcp_offset,
            &tcp,
            &mechanism,
        );
        let mut world = World {
            physics,
            base: arm.base,
            links: arm.links,
            joints: arm.joints,
            joint_axes: arm.joint_axes,
            mechanism,
            latch: scene.mechanism.latch,
            grasp,
            slip,
            dt: scene.sim.dt,
            joint_rates: JointVector::zeros(),
            sensing: None,
            contacts: ContactSummary::default(),
            proximity,
            grasped: true,
        };
        if !scene.sensing.is_ideal() {
            world.sensing = Some(Sensing::new(scene.sensing, &world.joint_angles()));
        }
        world
    }

    /// [`World::with_colliders`] with the scene's own collision geometry; panics if a
    /// shape cannot be built (`Setup` has checked that they can).
    pub fn new(setup: &Setup<N>) -> World<N> {
        let shapes = ArmShapes::new(&setup.robot).expect("the set-up checked the arm's shapes");
        let obstacles = mechlab_scene::collide::obstacles(&setup.scene).expect("the set-up checked the obstacles");
        World::with_colliders(setup, &shapes, &obstacles)
    }

    /// The arm's contacts over the last step.
    pub fn contacts(&self) -> &ContactSummary {
        &self.contacts
    }

    /// The arm's links within `safety` [m] of an obstacle or (with `self_collision`) of
    /// each other, with the distances' gradients at the links' poses `poses` (at the
    /// measured configuration).
    pub fn proximities(
        &self,
        robot: &RobotModel<N>,
        poses: &LinkPoses<N>,
        safety: f64,
        self_collision: bool,
    ) -> Proximities<N> {
        proximity::proximities(
            &self.physics,
            &self.proximity,
            robot,
            poses,
            (safety, self_collision, self.grasped),
        )
    }

    /// Every arm contact point of the last step with the force on the arm there (for drawing).
    pub fn contact_points(&self) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        contacts::points(&self.physics, self.dt)
    }

    /// Joint angles and rates as the robot gets them: encoder angles, and rates
    /// as differences of successive readings over the last step (zero at the start).
    /// The engine's own joint velocities are not used: they come from the
    /// velocity solve before the loop-closure correction and differ from the
    /// motion that actually happened (by 10 % and more at a compliant grasp).
    /// With `[sensing]` set, the encoders' noisy, quantised, delayed readings instead.
    pub fn measure(&self) -> Measurement<N> {
        match &self.sensing {
            Some(sensing) => sensing.measurement(self.dt),
            None => Measurement {
                q: self.joint_angles(),
                qd: self.joint_rates,
            },
        }
    }

    fn joint_angles(&self) -> JointVector<N> {
        JointVector::from_fn(|i, _| {
            let (mb, link_id) = self.physics.multibody_joints.get(self.joints[i]).expect("arm joint");
            mb.link(link_id).expect("arm link").joint().coords()[3] as f64
        })
    }

    /// The mechanism's state (ground truth).
    pub fn mechanism_state(&self) -> MechanismState {
        let m = &self.mechanism;
        let (mb, link_id) = self.physics.multibody_joints.get(m.handle).expect("mechanism joint");
        let link = mb.link(link_id).expect("mechanism link");
        let position = link.joint().coords()[m.coordinate] as f64;
        let velocity = mb.joint_velocity(link)[m.opening_dof] as f64;
        let body = from_rpose(self.physics.bodies[m.body].position());
        let handle = body.transform_point(&m.handle_local.into()).coords;
        let tangent = match m.hinge {
            None => m.axis,
            Some(hinge) => m.axis.cross(&(handle - hinge)).normalize(),
        };
        MechanismState {
            position,
            velocity,
            tangent,
            handle,
        }
    }

    /// Force the robot exerted on the handle during the last step (ground truth).
    /// The joint's impulses act on body 1 (the tool link) along its frame-1 axes,
    /// over the last solver substep: a locked axis's in the joint's impulses, a
    /// free one's in its motor (the springs of a compliant grasp, a slipping grasp's friction).
    pub fn grasp_force(&self) -> Vector3<f64> {
        self.grasp_impulse_rate(0)
    }

    /// Moment the robot exerted on the handle during the last step, about the grasp
    /// point (ground truth), from the joint's angular impulses as [`World::grasp_force`].
    pub fn grasp_moment(&self) -> Vector3<f64> {
        self.grasp_impulse_rate(3)
    }

    /// The grasp joint's impulses along its frame-1 axes `first..first + 3` over the
    /// last solver substep, as the world-frame rate the robot exerts on the handle.
    fn grasp_impulse_rate(&self, first: usize) -> Vector3<f64> {
        let Some(joint) = self.physics.impulse_joints.get(self.grasp) else {
            return Vector3::zeros();
        };
        let locked = joint.data.locked_axes.bits();
        let along = |i: usize| {
            if locked & (1 << i) != 0 {
                joint.impulses[i]
            } else {
                joint.data.motors[i].impulse
            }
        };
        let impulse = RVector::new(along(first), along(first + 1), along(first + 2));
        let tool = self.physics.bodies[self.links[N - 1]].position();
        let frame1 = tool.rotation * joint.data.local_frame1.rotation;
        let substep = self.dt / self.physics.integration_parameters.num_solver_iterations as f64;
        -from_rvector(frame1 * impulse) / substep
    }

    /// World poses of the base, every link and the tool point (at `tcp_offset`
    /// in the last link), as simulated.
    pub fn link_poses(&self, tcp_offset: &Isometry3<f64>) -> LinkPoses<N> {
        let pose = |h: RigidBodyHandle| from_rpose(self.physics.bodies[h].position());
        let moving = self.links.map(pose);
        LinkPoses {
            base: pose(self.base),
            moving,
            tcp: moving[N - 1] * tcp_offset,
        }
    }

    /// World pose of the mechanism's moving part (origin on the hinge or at the closed handle).
    pub fn mechanism_pose(&self) -> Isometry3<f64> {
        from_rpose(self.physics.bodies[self.mechanism.body].position())
    }

    /// Opens the grasp: the arm and the mechanism move apart from now on.
    pub fn release_grasp(&mut self) {
        self.physics.impulse_joints.remove(self.grasp, true);
        self.grasped = false;
    }

    /// Whether Rapier disabled a body whose state went non-finite.
    pub fn quarantined(&self) -> bool {
        !self.physics.quarantine().bodies().is_empty()
    }

    /// Applies joint torques `tau` (and the latch force) for one period and steps the physics.
    pub fn step(&mut self, tau: &JointVector<N>) {
        let bodies = &mut self.physics.bodies;
        for &h in std::iter::once(&self.base).chain(&self.links) {
            bodies[h].reset_forces(false);
            bodies[h].reset_torques(false);
        }
        // A joint torque is an equal and opposite pair of body torques about the joint axis.
        for i in 0..N {
            let parent = if i == 0 { self.base } else { self.links[i - 1] };
            let axis = *bodies[self.links[i]].rotation() * self.joint_axes[i];
            let torque = axis * tau[i] as f32;
            bodies[self.links[i]].add_torque(torque, false);
            bodies[parent].add_torque(-torque, false);
        }
        let m = self.mechanism;
        let body = &mut bodies[m.body];
        body.reset_forces(false);
        body.reset_torques(false);
        if let Some(latch) = self.latch {
            let (mb, link_id) = self.physics.multibody_joints.get(m.handle).expect("mechanism joint");
            let x = mb.link(link_id).expect("mechanism link").joint().coords()[m.coordinate] as f64;
            let generalized = to_rvector(&(m.axis * latch.force(x)));
            let body = &mut self.physics.bodies[m.body];
            if m.hinge.is_some() {
                body.add_torque(generalized, false);
            } else {
                body.add_force(generalized, false);
            }
        }
        let before = self.joint_angles();
        self.physics.step();
        let after = self.joint_angles();
        self.joint_rates = (after - before) / self.dt;
        self.contacts = contacts::summary(&self.physics, self.dt);
        if let Some(sensing) = &mut self.sensing {
            sensing.record(&after);
        }
        if let Some(slip) = &self.slip {
            let tool = from_rpose(self.physics.bodies[self.links[N - 1]].position());
            let part = from_rpose(self.physics.bodies[self.mechanism.body].position());
            if let Some(joint) = self.physics.impulse_joints.get_mut(self.grasp, false) {
                slip.follow(joint, &tool, &part);
            }
        }
    }
}

/// Adds the obstacles' colliders: the mechanism's fixed links on its frame, its moving
/// ones on the moving part (their joint keeps the two apart), the environment's
/// objects on a fixed body of their own.
fn add_obstacles(
    physics: &mut PhysicsWorld,
    obstacles: &[Obstacle],
    mechanism: &MechanismJoint,
) -> Vec<(ColliderHandle, bool)> {
    let environment = physics.insert_body(RigidBodyBuilder::fixed());
    let mut added = Vec::new();
    for (k, obstacle) in obstacles.iter().enumerate() {
        let (body, pose) = match (obstacle.moving, obstacle.environment) {
            (true, _) => (mechanism.body, mechanism.closed_pose),
            (false, false) => (mechanism.frame, Isometry3::identity()),
            (false, true) => (environment, Isometry3::identity()),
        };
        let colliders = contacts::add_obstacle(physics, k, obstacle, body, &pose);
        added.extend(colliders.into_iter().map(|h| (h, obstacle.moving)));
    }
    added
}
