//! The collision geometry of [`mechlab_scene::collide`] as Rapier uses it, and the
//! surface of a shape as triangles for the recording's collision view.

use parry3d::shape::TypedShape;

pub use mechlab_scene::collide::{ArmShapes, Obstacle, PlacedShape, ShapeError, obstacles};

/// Segments around a round shape when it is turned into triangles.
const ROUND_SUBDIVISIONS: u32 = 24;

/// The surface of a shape as triangles in its own frame (round shapes with
/// [`ROUND_SUBDIVISIONS`] segments), for drawing.
pub fn surface(shape: &PlacedShape) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let (vertices, triangles) = match shape.shape.as_typed_shape() {
        TypedShape::Cuboid(s) => s.to_trimesh(),
        TypedShape::Cylinder(s) => s.to_trimesh(ROUND_SUBDIVISIONS),
        TypedShape::Capsule(s) => s.to_trimesh(ROUND_SUBDIVISIONS, ROUND_SUBDIVISIONS / 2),
        TypedShape::Ball(s) => s.to_trimesh(ROUND_SUBDIVISIONS, ROUND_SUBDIVISIONS / 2),
        TypedShape::ConvexPolyhedron(s) => s.to_trimesh(),
        TypedShape::TriMesh(s) => (s.vertices().to_vec(), s.indices().to_vec()),
        _ => unreachable!("ArmShapes builds only the shapes above"),
    };
    (vertices.iter().map(|v| [v.x, v.y, v.z]).collect(), triangles)
}
