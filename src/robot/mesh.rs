//! Triangle meshes from STL, OBJ and COLLADA files (read with mesh-loader).

use std::cell::Cell;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Once;

use super::model::{Geometry, RobotModel};

/// The largest mesh file mechlab reads [bytes] (64 MiB).
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// Triangles of a mesh file (all, or those of one colour): vertices in the mesh's
/// frame with the URDF's `scale` applied.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// The file they were read from.
    pub file: PathBuf,
    pub vertices: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// The file's own diffuse colour for these triangles (RGBA in 0..1), if it has one.
    pub color: Option<[f32; 4]>,
}

impl TriangleMesh {
    fn append(&mut self, vertices: &[[f32; 3]], triangles: &[[u32; 3]]) {
        let offset = self.vertices.len() as u32;
        self.vertices.extend_from_slice(vertices);
        self.triangles.extend(triangles.iter().map(|t| t.map(|i| i + offset)));
    }

    /// All parts (of one file) as one mesh without a colour.
    pub fn merged(parts: &[TriangleMesh]) -> TriangleMesh {
        let mut all = TriangleMesh {
            file: parts.first().map(|p| p.file.clone()).unwrap_or_default(),
            ..TriangleMesh::default()
        };
        for part in parts {
            all.append(&part.vertices, &part.triangles);
        }
        all
    }
}

/// Reads a file of at most [`MAX_MESH_BYTES`].
fn read_capped(path: &Path) -> io::Result<Vec<u8>> {
    crate::files::read_capped_bytes(path, MAX_MESH_BYTES)
}

thread_local! {
    /// Whether this thread is inside [`catching_panics`].
    static CATCHING: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f`, turning a panic into `None` without printing it: the parsers
/// panic on some malformed files, which must be an input error instead.
fn catching_panics<T>(f: impl FnOnce() -> T) -> Option<T> {
    static QUIET_HOOK: Once = Once::new();
    QUIET_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CATCHING.get() {
                previous(info);
            }
        }));
    });
    CATCHING.set(true);
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CATCHING.set(false);
    result.ok()
}

/// Loads a mesh file, scaled by `scale` per axis, as parts of one colour each
/// (files without colours give one part). Every problem is a reason naming the file.
pub fn load_mesh(path: &Path, scale: [f64; 3]) -> Result<Vec<TriangleMesh>, String> {
    if let Some(s) = scale.iter().find(|s| !s.is_finite() || **s == 0.0) {
        return Err(format!(
            "scale {scale:?} has the factor {s}; factors must be finite and not zero"
        ));
    }
    let loader = mesh_loader::Loader::default().custom_reader(read_capped);
    let scene = catching_panics(|| loader.load(path))
        .ok_or_else(|| format!("cannot read {}: the file is malformed", path.display()))?
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let factor = scale.map(|s| s as f32);
    // A mirroring scale turns the triangles inside out; keep them facing outwards.
    let mirrored = scale.iter().filter(|s| **s < 0.0).count() % 2 == 1;
    let mut parts: Vec<TriangleMesh> = Vec::new();
    for (k, mesh) in scene.meshes.iter().enumerate() {
        if mesh.faces.is_empty() {
            continue;
        }
        let count = mesh.vertices.len() as u64;
        if let Some(face) = mesh.faces.iter().find(|f| f.iter().any(|&i| u64::from(i) >= count)) {
            return Err(format!(
                "{}: triangle {face:?} refers to a vertex that does not exist ({count} vertices)",
                path.display()
            ));
        }
        if mesh.vertices.iter().flatten().any(|v| !v.is_finite()) {
            return Err(format!("{}: a vertex is not finite", path.display()));
        }
        let vertices: Vec<[f32; 3]> = mesh
            .vertices
            .iter()
            .map(|v| [v[0] * factor[0], v[1] * factor[1], v[2] * factor[2]])
            .collect();
        let triangles: Vec<[u32; 3]> = if mirrored {
            mesh.faces.iter().map(|&[a, b, c]| [a, c, b]).collect()
        } else {
            mesh.faces.clone()
        };
        let color = scene.materials.get(k).and_then(|m| m.color.diffuse);
        match parts.iter_mut().find(|p| p.color == color) {
            Some(part) => part.append(&vertices, &triangles),
            None => {
                let mut part = TriangleMesh {
                    file: path.to_path_buf(),
                    color,
                    ..TriangleMesh::default()
                };
                part.append(&vertices, &triangles);
                parts.push(part);
            }
        }
    }
    if parts.is_empty() {
        return Err(format!("{} holds no triangles", path.display()));
    }
    Ok(parts)
}

/// Every mesh file the model's shapes were read from, sorted, each once.
pub fn mesh_files<const N: usize>(robot: &RobotModel<N>) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = robot
        .links()
        .iter()
        .flat_map(|link| link.visuals.iter().chain(&link.collisions))
        .filter_map(|shape| match &shape.geometry {
            Geometry::Mesh(mesh) => Some(mesh.file.clone()),
            _ => None,
        })
        .collect();
    files.sort();
    files.dedup();
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_mesh(file: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/descriptions/packages/mechlab_test_meshes/meshes")
            .join(file)
    }

    /// The volume the triangles enclose, positive when they face outwards.
    fn signed_volume(part: &TriangleMesh) -> f64 {
        let v = |i: u32| nalgebra::Vector3::from(part.vertices[i as usize].map(f64::from));
        part.triangles
            .iter()
            .map(|&[a, b, c]| v(a).dot(&v(b).cross(&v(c))) / 6.0)
            .sum()
    }

    #[test]
    fn scaled_and_mirrored_meshes_keep_facing_outwards() {
        for file in ["cube.stl", "box.dae", "prism.obj"] {
            let plain = TriangleMesh::merged(&load_mesh(&test_mesh(file), [1.0; 3]).unwrap());
            let mirrored = TriangleMesh::merged(&load_mesh(&test_mesh(file), [-2.0, 1.0, 3.0]).unwrap());
            let volume = signed_volume(&plain);
            assert!(volume > 0.9, "{file}: {volume}");
            assert!((signed_volume(&mirrored) - 6.0 * volume).abs() < 1e-4, "{file}");
        }
    }

    #[test]
    fn zero_scale_and_malformed_files_are_reasons_not_panics() {
        let zero = load_mesh(&test_mesh("cube.stl"), [1.0, 0.0, 1.0]).unwrap_err();
        assert!(zero.contains("the factor 0"), "{zero}");
        let missing = load_mesh(&test_mesh("none.stl"), [1.0; 3]).unwrap_err();
        assert!(missing.contains("none.stl"), "{missing}");
        assert_eq!(catching_panics(|| 3), Some(3));
        assert_eq!(catching_panics(|| -> i32 { panic!("a parser bug") }), None);
    }
}
