//! Collision geometry as parry3d shapes (the shapes Rapier's colliders are made of):
//! the arm's links, the mechanism's links and the environment's objects, and the
//! check that a start configuration intersects none of them. A mesh on a body that
//! moves becomes its convex hull; a fixed one keeps its triangles.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::{Pose, Rotation, Vector as PVector};
use parry3d::query;
use parry3d::shape::{SharedShape, TriMesh};

use crate::Scene;
use mechlab_robot::{Geometry, RobotModel, Shape};

/// One collision shape placed in its body's frame.
#[derive(Clone)]
pub struct PlacedShape {
    /// Pose of the shape's own frame in the body frame (parry's cylinders run along
    /// their y axis, URDF's along z: the pose includes that turn).
    pub pose: Isometry3<f64>,
    pub shape: SharedShape,
}

/// Each arm link's collision shapes (index as in [`RobotModel::links`], 0 = base).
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

/// A parry pose of an f64 isometry.
pub fn parry_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation;
    Pose::from_parts(
        PVector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// An f64 isometry of a parry pose.
pub fn from_parry_pose(pose: &Pose) -> Isometry3<f64> {
    let (t, r) = (pose.translation, pose.rotation);
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::new_normalize(Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64)),
    )
}

fn pvector(v: &[f32; 3]) -> PVector {
    PVector::new(v[0], v[1], v[2])
}

/// The parry shape of one geometry and the turn from its frame to parry's. A mesh
/// becomes its convex hull (what contact with a moving body can use), unless `fixed`;
/// a flat mesh, or one on a fixed body, keeps its triangles.
pub fn parry_shape(shape: &Shape, fixed: bool) -> Result<(SharedShape, Isometry3<f64>), String> {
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
        Geometry::Mesh(mesh) => {
            let points: Vec<PVector> = mesh.vertices.iter().map(pvector).collect();
            match (fixed, SharedShape::convex_hull(&points)) {
                (false, Some(hull)) => (hull, none),
                _ => {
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

/// The placed parry shapes of `shapes`, each given in the frame `frame` puts in the world.
pub fn placed_shapes(
    shapes: &[Shape],
    frame: &Isometry3<f64>,
    fixed: bool,
) -> Result<Vec<PlacedShape>, (usize, String)> {
    shapes
        .iter()
        .enumerate()
        .map(|(index, shape)| {
            let (parry, turn) = parry_shape(shape, fixed).map_err(|reason| (index, reason))?;
            Ok(PlacedShape {
                pose: frame.inverse() * shape.origin * turn,
                shape: parry,
            })
        })
        .collect()
}

impl ArmShapes {
    /// The parry shapes of every link's `<collision>` geometry.
    pub fn new<const N: usize>(robot: &RobotModel<N>) -> Result<ArmShapes, ShapeError> {
        let links = robot
            .links()
            .iter()
            .map(|link| {
                placed_shapes(&link.collisions, &Isometry3::identity(), false).map_err(|(index, reason)| ShapeError {
                    link: link.name.clone(),
                    index,
                    reason,
                })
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
                    .map(|s| s.shape.compute_aabb(&parry_pose(&(link * s.pose))))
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

/// A fixed or moving object an arm link may meet, world frame (the mechanism closed).
#[derive(Clone)]
pub struct Obstacle {
    /// `environment.name`, or the mechanism's link (`frame`, `part`, or a URDF link name).
    pub name: String,
    /// Its shapes in the world.
    pub shapes: Vec<PlacedShape>,
    /// Whether it moves with the mechanism (the grasped part: the tool does not meet it).
    pub moving: bool,
    /// Whether it is an `[[environment]]` entry (else a link of the mechanism).
    pub environment: bool,
    /// Coulomb friction coefficient of its colliders.
    pub friction: f64,
}

/// Friction coefficient of the mechanism's colliders (frame and moving part).
pub const MECHANISM_FRICTION: f64 = 0.5;

/// Every object of `scene` an arm link may meet: the mechanism's links, then the environment.
pub fn obstacles(scene: &Scene) -> Result<Vec<Obstacle>, (String, usize, String)> {
    let world = Isometry3::identity();
    let mechanism = scene
        .mechanism
        .links
        .iter()
        .filter(|l| !l.collisions.is_empty())
        .map(|link| {
            let shapes = placed_shapes(&link.collisions, &world, !link.moving);
            (link.name.clone(), shapes, link.moving, None)
        });
    let environment = scene.environment.iter().map(|object| {
        let shapes = placed_shapes(std::slice::from_ref(&object.shape), &world, true);
        (object.name.clone(), shapes, false, Some(object.friction))
    });
    mechanism
        .chain(environment)
        .map(|(name, shapes, moving, friction)| match shapes {
            Ok(shapes) => Ok(Obstacle {
                name,
                shapes,
                moving,
                environment: friction.is_some(),
                friction: friction.unwrap_or(MECHANISM_FRICTION),
            }),
            Err((index, reason)) => Err((name, index, reason)),
        })
        .collect()
}

/// The first arm link (by name) that intersects an obstacle at the world link poses
/// `link_poses` (base first), and that obstacle's name. The tool (the last link) does
/// not count against the moving part it grasps.
pub fn first_intersection<const N: usize>(
    robot: &RobotModel<N>,
    arm: &ArmShapes,
    link_poses: &[Isometry3<f64>],
    obstacles: &[Obstacle],
) -> Option<(String, String)> {
    for (i, (shapes, link)) in arm.links.iter().zip(link_poses).enumerate() {
        for obstacle in obstacles.iter().filter(|o| !(o.moving && i == N)) {
            let hit = shapes.iter().any(|a| {
                let pa = parry_pose(&(link * a.pose));
                obstacle.shapes.iter().any(|b| {
                    query::intersection_test(&pa, a.shape.as_ref(), &parry_pose(&b.pose), b.shape.as_ref())
                        .is_ok_and(|r| r.intersecting)
                })
            });
            if hit {
                return Some((robot.links()[i].name.clone(), obstacle.name.clone()));
            }
        }
    }
    None
}

/// The first moving arm link (index as in [`ArmShapes::links`]) that comes nearer than
/// `clearance` [m] to an obstacle at the world link poses `link_poses` (base first),
/// with the mechanism's moving links carried by `motion`, and that distance. The tool
/// (the last link) is not judged against the moving part it grasps.
pub fn nearer_than<const N: usize>(
    arm: &ArmShapes,
    link_poses: &[Isometry3<f64>],
    obstacles: &[Obstacle],
    motion: &Isometry3<f64>,
    clearance: f64,
) -> Option<(usize, f64)> {
    for (i, (shapes, link)) in arm.links.iter().zip(link_poses).enumerate().skip(1) {
        for obstacle in obstacles.iter().filter(|o| !(o.moving && i == N)) {
            let carried = if obstacle.moving {
                *motion
            } else {
                Isometry3::identity()
            };
            for a in shapes {
                let pa = parry_pose(&(link * a.pose));
                for b in &obstacle.shapes {
                    let pb = parry_pose(&(carried * b.pose));
                    if let Ok(d) = query::distance(&pa, a.shape.as_ref(), &pb, b.shape.as_ref())
                        && (d.distance as f64) < clearance
                    {
                        return Some((i, d.distance as f64));
                    }
                }
            }
        }
    }
    None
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
        let (parry, _) = parry_shape(&shape, false).unwrap();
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
            parry_shape(&shape, false).unwrap().0.mass_properties(1.0).mass()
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
