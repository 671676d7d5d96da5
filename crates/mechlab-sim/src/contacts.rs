//! Colliders and contacts: every arm link carries its `<collision>` shapes, the
//! mechanism's links theirs (the carcass on the fixed frame, the moving part on the
//! moving body), the environment's objects are fixed colliders. Which pairs may touch:
//! - adjacent arm links never (their multibody joints disable contacts), nor the tool
//!   and the grasped part (the grasp joint does), nor the moving part and its own frame
//!   (the mechanism's joint does);
//! - arm links among themselves only with `robot.self_collision`;
//! - everything else, the moving part against the environment included.
//!
//! Arm colliders have friction 0, the mechanism's `collide::MECHANISM_FRICTION`, the
//! environment's its `friction` key; a contact takes the larger of its two.

use nalgebra::{Isometry3, Vector3};
use rapier3d::prelude::*;

use super::{from_rvector, to_rpose};
use mechlab_scene::collide::{ArmShapes, Obstacle, PlacedShape};

/// `user_data` of an arm link's collider: link index + [`LINK_TAG`]; of an obstacle's:
/// its index + [`OBJECT_TAG`].
const LINK_TAG: u128 = 1;
const OBJECT_TAG: u128 = 1 << 32;

/// What a collider belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    /// Arm link i (as in `RobotModel::links`: 0 = base).
    Link(usize),
    /// Obstacle k (as in [`mechlab_scene::collide::obstacles`]).
    Object(usize),
}

fn owner(collider: &Collider) -> Option<Owner> {
    match collider.user_data {
        0 => None,
        d if d >= OBJECT_TAG => Some(Owner::Object((d - OBJECT_TAG) as usize)),
        d => Some(Owner::Link((d - LINK_TAG) as usize)),
    }
}

/// The arm's and the others' collision groups.
fn groups(arm: bool, self_collision: bool) -> InteractionGroups {
    let (arm_group, other) = (Group::GROUP_1, Group::GROUP_2);
    if !arm {
        return InteractionGroups::new(other, Group::ALL, InteractionTestMode::And);
    }
    let filter = if self_collision { Group::ALL } else { other };
    InteractionGroups::new(arm_group, filter, InteractionTestMode::And)
}

fn insert(
    physics: &mut PhysicsWorld,
    body: RigidBodyHandle,
    shape: &PlacedShape,
    builder: ColliderBuilder,
) -> ColliderHandle {
    let collider = builder
        .position(to_rpose(&shape.pose))
        .density(0.0)
        .friction_combine_rule(CoefficientCombineRule::Max);
    physics.insert_collider(collider, Some(body))
}

/// Adds the arm's colliders: `bodies[i]` carries link i's shapes (0 = base); returns
/// each collider with its link.
pub fn add_arm(
    physics: &mut PhysicsWorld,
    shapes: &ArmShapes,
    bodies: &[RigidBodyHandle],
    self_collision: bool,
) -> Vec<(ColliderHandle, usize)> {
    let mut added = Vec::new();
    for (i, (link, body)) in shapes.links.iter().zip(bodies).enumerate() {
        for shape in link {
            let builder = ColliderBuilder::new(shape.shape.clone())
                .friction(0.0)
                .collision_groups(groups(true, self_collision))
                .user_data(LINK_TAG + i as u128);
            added.push((insert(physics, *body, shape, builder), i));
        }
    }
    added
}

/// Adds obstacle `index` on `body` whose world pose is `body_pose` (its shapes are in
/// the world frame); returns its colliders.
pub fn add_obstacle(
    physics: &mut PhysicsWorld,
    index: usize,
    obstacle: &Obstacle,
    body: RigidBodyHandle,
    body_pose: &Isometry3<f64>,
) -> Vec<ColliderHandle> {
    let mut added = Vec::new();
    for shape in &obstacle.shapes {
        let local = PlacedShape {
            pose: body_pose.inverse() * shape.pose,
            shape: shape.shape.clone(),
        };
        let builder = ColliderBuilder::new(shape.shape.clone())
            .friction(obstacle.friction as f32)
            .collision_groups(groups(false, true))
            .user_data(OBJECT_TAG + index as u128);
        added.push(insert(physics, body, &local, builder));
    }
    added
}

/// One touching pair with an arm link over the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmContact {
    /// The arm link (0 = base).
    pub link: usize,
    /// What it touches: another arm link or an obstacle.
    pub other: Owner,
    /// Normal contact force [N].
    pub force: f64,
}

/// The arm's contacts over the last step: their total force and the strongest pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactSummary {
    /// Sum of the magnitudes of the pairs' normal forces [N].
    pub total: f64,
    pub strongest: Option<ArmContact>,
}

/// Calls `each` with every touching pair that involves an arm link, with its normal
/// force over the last step `dt`, and the contact points and normal of the pair.
pub fn for_each_arm_contact(
    physics: &PhysicsWorld,
    dt: f64,
    mut each: impl FnMut(ArmContact, &ContactPair, Vector3<f64>),
) {
    for pair in physics.contact_pairs() {
        if !pair.has_any_active_contact() {
            continue;
        }
        let (Some(a), Some(b)) = (
            physics.colliders.get(pair.collider1).and_then(owner),
            physics.colliders.get(pair.collider2).and_then(owner),
        ) else {
            continue;
        };
        let (link, other, sign) = match (a, b) {
            // The pair's impulse pushes collider 2 along the normal, collider 1 against it.
            (Owner::Link(i), other) => (i, other, -1.0),
            (other, Owner::Link(i)) => (i, other, 1.0),
            _ => continue,
        };
        let impulse = from_rvector(pair.total_impulse());
        let force = impulse.norm() / dt;
        // Within the contact prediction distance but not pressing: no contact.
        if force == 0.0 {
            continue;
        }
        each(ArmContact { link, other, force }, pair, impulse * (sign / dt));
    }
}

/// The total and strongest arm contact of the last step (allocation-free).
pub fn summary(physics: &PhysicsWorld, dt: f64) -> ContactSummary {
    let mut summary = ContactSummary::default();
    for_each_arm_contact(physics, dt, |contact, _, _| {
        summary.total += contact.force;
        if summary.strongest.is_none_or(|s| contact.force > s.force) {
            summary.strongest = Some(contact);
        }
    });
    summary
}

/// Every arm contact point of the last step (world frame) with the force on the arm
/// link there (the pair's force shared out over its points), for drawing.
pub fn points(physics: &PhysicsWorld, dt: f64) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let mut points = Vec::new();
    for_each_arm_contact(physics, dt, |_, pair, force| {
        let Some(collider) = physics.colliders.get(pair.collider1) else {
            return;
        };
        let pose = collider.position();
        let at: Vec<Vector3<f64>> = pair
            .manifolds()
            .iter()
            .flat_map(|m| m.points.iter().filter(|p| p.data.impulse > 0.0))
            .map(|p| from_rvector(pose.transform_point(p.local_p1)))
            .collect();
        let share = force / at.len().max(1) as f64;
        points.extend(at.into_iter().map(|p| (p, share)));
    });
    points
}
