//! The `[[environment]]` entries: fixed boxes, cylinders, spheres and meshes with a pose.

use std::path::Path;

use nalgebra::{Isometry3, Translation3, Vector3};

use super::{At, or};
use crate::EnvironmentObject;
use crate::defaults::*;
use crate::schema::EnvironmentFile;
use crate::schema::values::{Choice, EnvironmentShape, Number, Required, Text};
use mechlab_input::InputError;
use mechlab_robot::{Geometry, Shape, TriangleMesh, load_mesh, plain_path, rotation_from_rpy};

/// Every entry of `[[environment]]` of the scene file `path`.
pub(super) fn environment(path: &Path, entries: Vec<EnvironmentFile>) -> Result<Vec<EnvironmentObject>, InputError> {
    let mut objects: Vec<EnvironmentObject> = Vec::new();
    for (i, entry) in entries.into_iter().enumerate() {
        let section = format!("environment[{i}]");
        let s = At::new(path, &section);
        let object = entry_object(path, &s, entry)?;
        if objects.iter().any(|o| o.name == object.name) {
            return Err(s.error("name", format!("\"{}\" names an earlier entry too", object.name)));
        }
        objects.push(object);
    }
    Ok(objects)
}

/// A length of a shape [m].
fn size(s: &At, key: &str, x: Number) -> Result<f64, InputError> {
    s.within(key, x, (MIN_OBJECT_SIZE, MAX_OBJECT_SIZE), " m")
}

/// What a shape needs: a key of another shape is refused by name.
fn shape_keys(s: &At, shape: EnvironmentShape, e: &EnvironmentFile) -> Result<(), InputError> {
    let given = [
        ("size", e.size.is_some(), &[EnvironmentShape::Box][..], "box"),
        (
            "radius",
            e.radius.is_some(),
            &[EnvironmentShape::Cylinder, EnvironmentShape::Sphere][..],
            "cylinder or sphere",
        ),
        (
            "length",
            e.length.is_some(),
            &[EnvironmentShape::Cylinder][..],
            "cylinder",
        ),
        ("path", e.path.is_some(), &[EnvironmentShape::Mesh][..], "mesh"),
        ("scale", e.scale.is_some(), &[EnvironmentShape::Mesh][..], "mesh"),
    ];
    for (key, present, shapes, words) in given {
        if present && !shapes.contains(&shape) {
            return Err(s.error(key, format!("applies to shape = {words} only")));
        }
        if !present && shapes.contains(&shape) && key != "scale" {
            return Err(s.error(key, "missing required key"));
        }
    }
    Ok(())
}

fn entry_object(path: &Path, s: &At, mut e: EnvironmentFile) -> Result<EnvironmentObject, InputError> {
    let Text(name) = s.required("name", std::mem::replace(&mut e.name, Required(None)))?;
    if name.trim().is_empty() {
        return Err(s.error("name", "must not be empty"));
    }
    let Choice(shape) = s.required("shape", std::mem::replace(&mut e.shape, Required(None)))?;
    shape_keys(s, shape, &e)?;
    let geometry = match shape {
        EnvironmentShape::Box => {
            let v = e.size.expect("checked").0;
            for x in v.iter() {
                size(s, "size", Number(*x))?;
            }
            Geometry::Box { size: v }
        }
        EnvironmentShape::Cylinder => Geometry::Cylinder {
            radius: size(s, "radius", e.radius.expect("checked"))?,
            length: size(s, "length", e.length.expect("checked"))?,
        },
        EnvironmentShape::Sphere => Geometry::Sphere {
            radius: size(s, "radius", e.radius.expect("checked"))?,
        },
        EnvironmentShape::Mesh => mesh(path, s, e.path.expect("checked"), e.scale.map(|v| v.0))?,
    };
    let position = or(e.position, Vector3::zeros(), |v| {
        s.bounded("position", v, MAX_POSITION, " m")
    })?;
    let rpy = or(e.rpy, Vector3::zeros(), |v| s.bounded("rpy", v, MAX_ANGLE, " rad"))?;
    let friction = or(e.friction, DEFAULT_ENVIRONMENT_FRICTION, |x| {
        s.within("friction", x, (0.0, MAX_ENVIRONMENT_FRICTION), "")
    })?;
    Ok(EnvironmentObject {
        name,
        shape: Shape {
            geometry,
            origin: Isometry3::from_parts(Translation3::from(position), rotation_from_rpy([rpy.x, rpy.y, rpy.z])),
            color: None,
        },
        friction,
    })
}

/// A mesh file's triangles, scaled.
fn mesh(path: &Path, s: &At, Text(file): Text, scale: Option<Vector3<f64>>) -> Result<Geometry, InputError> {
    let scale = scale.unwrap_or_else(|| Vector3::repeat(1.0));
    let file = plain_path(&file, path.parent().unwrap_or(Path::new(""))).map_err(|u| s.error("path", u.to_string()))?;
    let parts = load_mesh(&file, [scale.x, scale.y, scale.z]).map_err(|reason| s.error("path", reason))?;
    let mesh = TriangleMesh::merged(&parts);
    if mesh.triangles.is_empty() {
        return Err(s.error("path", format!("{}: has no triangles", file.display())));
    }
    Ok(Geometry::Mesh(mesh))
}
