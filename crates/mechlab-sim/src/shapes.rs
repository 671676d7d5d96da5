//! The arm's collision geometry as parry3d shapes (the shapes Rapier's colliders
//! are made of): boxes, cylinders, capsules, balls, and a mesh file's convex hull.
//! They give the arm's bounding boxes at any configuration (what a path or
//! reach check needs) and the recording's collision view.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::Vector as PVector;
use parry3d::shape::{SharedShape, TriMesh, TypedShape};

use super::to_rpose;
use mechlab_robot::{Geometry, RobotModel, Shape};

/// Segments around a round shape when it is turned into triangles.
const ROUND_SUBDIVISIONS: u32 = 24;

/// One collision shape placed in its link's frame.
#[derive(Clone)]
pub struct PlacedShape {
    /// Pose of the shape's own frame in the link frame (parry's cylinders run along
    /// their y axis, URDF's along z: the pose includes that turn).
    pub pose: Isometry3<f64>,
    pub shape: SharedShape,
}

/// Each link's collision shapes (index as in [`RobotModel::links`], 0 = base).
#[derive(Clone)]
pub struct ArmShapes {
    pub links: Vec<Vec<PlacedShape>>,
}

/// A collision shape parry cannot build.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("link '{link}': collision shape {index}: {reason}")]
pub struct ShapeError {
    pub link: String,
    pub index: usize,
    pub reason: String,
}

fn pvector(v: &[f32; 3]) -> PVector {
    PVector::new(v[0], v[1], v[2])
}

/// The parry shape of one URDF geometry and the turn from the URDF's frame to parry's.
fn parry_shape(shape: &Shape) -> Result<(SharedShape, Isometry3<f64>), String> {
    let none = Isometry3::identity();
    Ok(match &shape.geometry {
        Geometry::Box { size } => (
            SharedShape::cuboid(size.x as f32 * 0.5, size.y as f32 * 0.5, size.z as f32 * 0.5),
            none,
        ),
        Geometry::Cylinder { radius, length } => (
            SharedShape::cylinder(*length as f32 * 0.5, *radius as f32),
            // Parry's y axis onto URDF's z axis.
            Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
            ),
        ),
        Geometry::Capsule { radius, length } => (SharedShape::capsule_z(*length as f32 * 0.5, *radius as f32), none),
        Geometry::Sphere { radius } => (SharedShape::ball(*radius as f32), none),
        // The hull: what contact with a dynamic body can use; a flat mesh keeps its triangles.
        Geometry::Mesh(mesh) => {
            let points: Vec<PVector> = mesh.vertices.iter().map(pvector).collect();
            match SharedShape::convex_hull(&points) {
                Some(hull) => (hull, none),
                None => {
                    let proper: Vec<[u32; 3]> = mesh
                        .triangles
                        .iter()
                        .copied()
                        .filter(|[a, b, c]| a != b && b != c && a != c)
                        .collect();
                    let mesh = TriMesh::new(points, proper).map_err(|e| format!("not a usable mesh: {e}"))?;
                    (SharedShape::new(mesh), none)
                }
            }
        }
    })
}

impl ArmShapes {
    /// The parry shapes of every link's `<collision>` geometry.
    pub fn new<const N: usize>(robot: &RobotModel<N>) -> Result<ArmShapes, ShapeError> {
        let links = robot
            .links()
            .iter()
            .map(|link| {
                link.collisions
                    .iter()
                    .enumerate()
                    .map(|(index, shape)| {
                        let (parry, turn) = parry_shape(shape).map_err(|reason| ShapeError {
                            link: link.name.clone(),
                            index,
                            reason,
                        })?;
                        Ok(PlacedShape {
                            pose: shape.origin * turn,
                            shape: parry,
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ArmShapes { links })
    }

    /// The world bounding box of each link's collision shapes with the links at
    /// world poses `link_poses` (from `forward_kinematics(..).links` or the
    /// simulation); `None` for a link without collision shapes.
    pub fn link_aabbs(&self, link_poses: &[Isometry3<f64>]) -> Vec<Option<Aabb>> {
        self.links
            .iter()
            .zip(link_poses)
            .map(|(shapes, link)| {
                shapes
                    .iter()
                    .map(|s| s.shape.compute_aabb(&to_rpose(&(link * s.pose))))
                    .reduce(|a, b| a.merged(&b))
            })
            .collect()
    }

    /// The world bounding box of the whole arm at `link_poses`.
    pub fn arm_aabb(&self, link_poses: &[Isometry3<f64>]) -> Option<Aabb> {
        self.link_aabbs(link_poses)
            .into_iter()
            .flatten()
            .reduce(|a, b| a.merged(&b))
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use mechlab_robot::load_mesh;

    /// The convex hull's volume of a test mesh (tests/descriptions) scaled by `scale`.
    fn hull_volume(file: &str, scale: [f64; 3]) -> f32 {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/descriptions/packages/mechlab_test_meshes/meshes")
            .join(file);
        let parts = load_mesh(&path, scale).unwrap();
        let shape = Shape {
            geometry: Geometry::Mesh(mechlab_robot::TriangleMesh::merged(&parts)),
            origin: Isometry3::identity(),
            color: None,
        };
        let (parry, _) = parry_shape(&shape).unwrap();
        parry.mass_properties(1.0).mass()
    }

    #[test]
    fn mesh_hulls_have_the_volume_of_their_solids() {
        assert!((hull_volume("cube.stl", [1.0; 3]) - 1.0).abs() < 1e-5);
        assert!((hull_volume("box.dae", [1.0; 3]) - 1.0).abs() < 1e-5);
        assert!((hull_volume("cube.stl", [2.0, 3.0, -4.0]) - 24.0).abs() < 1e-4);
        // A regular hexagon of radius 1 has the area 3 sqrt(3) / 2; the prism is 1 high.
        let hexagon = 1.5 * 3f32.sqrt();
        assert!((hull_volume("prism.obj", [1.0; 3]) - hexagon).abs() < 1e-5);
    }

    #[test]
    fn primitives_have_their_volumes() {
        let volume = |geometry: Geometry| {
            let shape = Shape {
                geometry,
                origin: Isometry3::identity(),
                color: None,
            };
            parry_shape(&shape).unwrap().0.mass_properties(1.0).mass()
        };
        let pi = std::f32::consts::PI;
        assert!(
            (volume(Geometry::Box {
                size: Vector3::new(1.0, 2.0, 3.0)
            }) - 6.0)
                .abs()
                < 1e-5
        );
        let cylinder = volume(Geometry::Cylinder {
            radius: 0.5,
            length: 2.0,
        });
        assert!((cylinder - pi * 0.5).abs() < 1e-5);
        let sphere = volume(Geometry::Sphere { radius: 1.0 });
        assert!((sphere - 4.0 / 3.0 * pi).abs() < 1e-5);
        let capsule = volume(Geometry::Capsule {
            radius: 1.0,
            length: 2.0,
        });
        assert!((capsule - (2.0 * pi + 4.0 / 3.0 * pi)).abs() < 1e-4);
    }
}
