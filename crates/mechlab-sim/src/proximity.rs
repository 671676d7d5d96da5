//! The distances the collision-avoidance rows of the controller need: each arm link
//! against the obstacles and (with self-collision) the links it is not adjacent to,
//! by parry3d contact queries within the safety distance, with the closest points'
//! Jacobians at the measured configuration. Allocation-free.

use std::cell::RefCell;

use nalgebra::Vector3;
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::query;
use rapier3d::prelude::*;

use super::from_rvector;
use mechlab_control::avoidance::{Proximities, Proximity};
use mechlab_robot::{JointVector, LinkPoses, RobotModel, point_jacobian};

/// The colliders the queries run over.
#[derive(Clone, Debug, Default)]
pub struct ProximityColliders {
    /// Each arm collider and its link (0 = base).
    pub arm: Vec<(ColliderHandle, usize)>,
    /// Each obstacle collider, and whether it belongs to the grasped moving part.
    pub obstacles: Vec<(ColliderHandle, bool)>,
    /// Each arm collider's bounding box, then each obstacle's, refilled every tick
    /// (the capacity is reserved once: no allocation).
    boxes: RefCell<Vec<Aabb>>,
}

impl ProximityColliders {
    pub fn new(arm: Vec<(ColliderHandle, usize)>, obstacles: Vec<(ColliderHandle, bool)>) -> Self {
        let boxes = RefCell::new(Vec::with_capacity(arm.len() + obstacles.len()));
        ProximityColliders { arm, obstacles, boxes }
    }
}

/// The linear rows of the Jacobian of `point` on link `link` (none for the base).
fn point_rows<const N: usize>(
    robot: &RobotModel<N>,
    poses: &LinkPoses<N>,
    link: usize,
    point: &Vector3<f64>,
) -> nalgebra::SMatrix<f64, 3, N> {
    point_jacobian(robot, poses, link, point)
        .fixed_rows::<3>(0)
        .into_owned()
}

/// One pair's distance and gradient, if they lie within `safety` of each other;
/// `boxes` are their bounding boxes, the first loosened by `safety`.
fn pair<const N: usize>(
    bodies: (&Collider, &Collider),
    boxes: (&Aabb, &Aabb),
    links: (usize, Option<usize>),
    robot: &RobotModel<N>,
    poses: &LinkPoses<N>,
    safety: f32,
) -> Option<Proximity<N>> {
    let (a, b) = bodies;
    if !boxes.0.intersects(boxes.1) {
        return None;
    }
    let contact = query::contact(a.position(), a.shape(), b.position(), b.shape(), safety).ok()??;
    let normal = from_rvector(contact.normal1);
    let jacobian_a = point_rows(robot, poses, links.0, &from_rvector(contact.point1));
    let jacobian_b = match links.1 {
        Some(j) => point_rows(robot, poses, j, &from_rvector(contact.point2)),
        None => nalgebra::SMatrix::<f64, 3, N>::zeros(),
    };
    let gradient: JointVector<N> = ((jacobian_b - jacobian_a).transpose() * normal).into_owned();
    Some(Proximity {
        distance: contact.dist as f64,
        gradient,
    })
}

/// The pairs within `safety` [m] at the world's current state; `poses` are the links
/// at the measured configuration, `grasped` whether the tool holds the moving part.
pub fn proximities<const N: usize>(
    physics: &PhysicsWorld,
    colliders: &ProximityColliders,
    robot: &RobotModel<N>,
    poses: &LinkPoses<N>,
    (safety, self_collision, grasped): (f64, bool, bool),
) -> Proximities<N> {
    let mut found = Proximities::default();
    let safety = safety as f32;
    let handles = colliders
        .arm
        .iter()
        .map(|(h, _)| *h)
        .chain(colliders.obstacles.iter().map(|(h, _)| *h));
    let mut boxes = colliders.boxes.borrow_mut();
    boxes.clear();
    boxes.extend(handles.map(|h| {
        physics
            .colliders
            .get(h)
            .map_or_else(Aabb::new_invalid, |c| c.compute_aabb())
    }));
    let (arm_boxes, obstacle_boxes) = boxes.split_at(colliders.arm.len());
    for (&(ha, i), box_a) in colliders.arm.iter().zip(arm_boxes).filter(|((_, i), _)| *i > 0) {
        let Some(a) = physics.colliders.get(ha) else { continue };
        let near_a = box_a.loosened(safety);
        for (&(hb, moving), box_b) in colliders.obstacles.iter().zip(obstacle_boxes) {
            if moving && (grasped && i == N) {
                continue;
            }
            // The grasped part moves with the tool: its points follow the tool's Jacobian.
            let carried = (moving && grasped).then_some(N);
            if let Some(b) = physics.colliders.get(hb)
                && let Some(p) = pair((a, b), (&near_a, box_b), (i, carried), robot, poses, safety)
            {
                found.push(p);
            }
        }
        if !self_collision {
            continue;
        }
        for (&(hb, j), box_b) in colliders.arm.iter().zip(arm_boxes).filter(|((_, j), _)| j + 1 < i) {
            if let Some(b) = physics.colliders.get(hb)
                && let Some(p) = pair(
                    (a, b),
                    (&near_a, box_b),
                    (i, (j > 0).then_some(j)),
                    robot,
                    poses,
                    safety,
                )
            {
                found.push(p);
            }
        }
    }
    found
}
