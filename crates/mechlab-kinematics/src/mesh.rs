//! Triangle meshes as plain data: what a mesh file holds once read.

use std::path::PathBuf;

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
    pub fn append(&mut self, vertices: &[[f32; 3]], triangles: &[[u32; 3]]) {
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
