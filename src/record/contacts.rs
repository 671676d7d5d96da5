//! The recording's environment and contacts: the `[[environment]]` objects under
//! `/world/environment`, every obstacle's colliders under `/world/colliders` (a view
//! of its own, beside the arm's `collision` shapes, that the viewer can hide), and at
//! each 3D frame the arm's contact points and the contact forces on the arm.

use nalgebra::Vector3;
use rerun::{Arrows3D, Color, EntityPath, Points3D, RecordingStream, RecordingStreamResult};

use super::rgb;
use super::scene::{log_collision, log_shape};
use crate::scene::Scene;
use crate::scene::collide::obstacles;

const ENVIRONMENT: &str = "/world/environment";
const COLLIDERS: &str = "/world/colliders";
const CONTACT_POINTS: &str = "/world/contacts/points";
const CONTACT_FORCES: &str = "/world/contacts/forces";
const ENVIRONMENT_COLOR: [f32; 4] = [0.7, 0.72, 0.75, 1.0];
const CONTACT_COLOR: Color = rgb(255, 60, 40);
/// Arrow length per newton of contact force [m/N].
const CONTACT_FORCE_SCALE: f32 = 0.005;
const CONTACT_POINT_RADIUS: f32 = 0.006;
const CONTACT_ARROW_RADIUS: f32 = 0.004;

fn named(parent: &str, name: &str) -> EntityPath {
    EntityPath::from(parent).join(&EntityPath::from_single_string(name))
}

/// The environment's shapes and the obstacles' colliders (the mechanism's where it is
/// closed: the moving part's stay at their start in this view).
pub fn log_environment(stream: &RecordingStream, scene: &Scene) -> RecordingStreamResult<()> {
    for object in &scene.environment {
        let shape = crate::robot::Shape {
            color: Some(object.shape.color.unwrap_or(ENVIRONMENT_COLOR)),
            ..object.shape.clone()
        };
        log_shape(stream, &named(ENVIRONMENT, &object.name), &shape)?;
    }
    let Ok(obstacles) = obstacles(scene) else {
        return Ok(());
    };
    for obstacle in obstacles.iter().filter(|o| !o.moving) {
        let path = named(COLLIDERS, &obstacle.name);
        for (k, shape) in obstacle.shapes.iter().enumerate() {
            log_collision(
                stream,
                &path.join(&EntityPath::from(format!("shape_{k}").as_str())),
                shape,
            )?;
        }
    }
    Ok(())
}

/// The contacts of one 3D frame (points, forces on the arm); `shown` says whether the
/// last frame drew any, so that a frame without contacts clears them.
pub fn log_frame(
    stream: &RecordingStream,
    contacts: &[(Vector3<f64>, Vector3<f64>)],
    shown: &mut bool,
) -> RecordingStreamResult<()> {
    if contacts.is_empty() && !*shown {
        return Ok(());
    }
    *shown = !contacts.is_empty();
    let f32x3 = |v: &Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
    let points: Vec<[f32; 3]> = contacts.iter().map(|(p, _)| f32x3(p)).collect();
    let vectors: Vec<[f32; 3]> = contacts
        .iter()
        .map(|(_, f)| f32x3(&(f * CONTACT_FORCE_SCALE as f64)))
        .collect();
    stream.log(
        CONTACT_POINTS,
        &Points3D::new(points.clone())
            .with_colors([CONTACT_COLOR])
            .with_radii([CONTACT_POINT_RADIUS]),
    )?;
    stream.log(
        CONTACT_FORCES,
        &Arrows3D::from_vectors(vectors)
            .with_origins(points)
            .with_colors([CONTACT_COLOR])
            .with_radii([CONTACT_ARROW_RADIUS]),
    )
}
