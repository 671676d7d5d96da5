//! The visual and collision shapes of a URDF link: primitives, or the triangles of
//! the mesh files they name (found by [`crate::package`], read by [`crate::mesh`]).

use std::path::Path;

use nalgebra::{Isometry3, Vector3};

use crate::mesh::load_mesh;
use crate::package::{PackagePath, resolve};
use crate::tree::pose;
use mechlab_input::bounds::MAX_POSITION;
use mechlab_kinematics::{Geometry, Shape, TriangleMesh};

/// Where the mesh files of a URDF are looked for.
pub struct MeshSource<'a> {
    /// The URDF file (relative paths and the folders above it).
    pub urdf: &'a Path,
    pub packages: &'a PackagePath,
}

/// The colour of a material, given in place or by name among the URDF's materials.
pub fn material_color(urdf: &urdf_rs::Robot, material: &urdf_rs::Material) -> Option<[f64; 4]> {
    material.color.as_ref().map(|c| *c.rgba).or_else(|| {
        urdf.materials
            .iter()
            .find(|m| m.name == material.name)
            .and_then(|m| m.color.as_ref())
            .map(|c| *c.rgba)
    })
}

/// The shapes of a link's `<visual>`, placed by `frame` and coloured by its material.
pub fn visual_shapes(
    urdf: &urdf_rs::Robot,
    link: &str,
    visual: &urdf_rs::Visual,
    frame: &Isometry3<f64>,
    meshes: Option<&MeshSource>,
) -> Result<Vec<Shape>, String> {
    let color = visual
        .material
        .as_ref()
        .and_then(|m| material_color(urdf, m))
        .map(|c| c.map(|v| v as f32));
    let element = Element {
        link,
        kind: ElementKind::Visual,
    };
    shapes(element, &visual.geometry, frame * pose(&visual.origin), color, meshes)
}

/// Which element of which link a shape comes from (for messages).
#[derive(Clone, Copy)]
pub struct Element<'a> {
    pub link: &'a str,
    pub kind: ElementKind,
}

#[derive(Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    Visual,
    Collision,
}

impl std::fmt::Display for Element<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.kind {
            ElementKind::Visual => "visual",
            ElementKind::Collision => "collision",
        };
        write!(f, "link '{}' <{kind}>", self.link)
    }
}

/// The shapes of one `<visual>` or `<collision>`: one primitive, or a mesh file's
/// triangles (a visual mesh as one shape per colour the file gives, a collision mesh as one).
pub fn shapes(
    element: Element,
    geometry: &urdf_rs::Geometry,
    origin: Isometry3<f64>,
    color: Option<[f32; 4]>,
    meshes: Option<&MeshSource>,
) -> Result<Vec<Shape>, String> {
    let err = |what: &str| format!("{element}: {what}");
    // Positive also in the engine's f32, and no larger than a scene's positions.
    let positive = |v: f64| (v as f32).is_normal() && v > 0.0 && v <= MAX_POSITION;
    let geometry = match geometry {
        urdf_rs::Geometry::Box { size } if size.iter().all(|&s| positive(s)) => Geometry::Box {
            size: Vector3::from(**size),
        },
        urdf_rs::Geometry::Cylinder { radius, length } if positive(*radius) && positive(*length) => {
            Geometry::Cylinder {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } if positive(*radius) && positive(*length) => Geometry::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } if positive(*radius) => Geometry::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let err = |reason: String| format!("{element} mesh '{filename}': {reason}");
            let Some(source) = meshes else {
                return Err(err("a URDF without a file has no folder to look for meshes in".into()));
            };
            let file = resolve(filename, source.urdf, source.packages).map_err(|u| err(u.to_string()))?;
            let parts = load_mesh(&file, scale.as_ref().map_or([1.0; 3], |s| **s)).map_err(err)?;
            let parts = match element.kind {
                ElementKind::Visual => parts,
                ElementKind::Collision => vec![TriangleMesh::merged(&parts)],
            };
            return Ok(parts
                .into_iter()
                .map(|part| Shape {
                    geometry: Geometry::Mesh(part),
                    origin,
                    color,
                })
                .collect());
        }
        _ => {
            return Err(err(&format!(
                "a shape has a size that is not positive or is larger than {MAX_POSITION} m"
            )));
        }
    };
    Ok(vec![Shape {
        geometry,
        origin,
        color,
    }])
}
