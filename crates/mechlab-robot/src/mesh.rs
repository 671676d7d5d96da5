//! Triangle meshes from STL, OBJ and COLLADA files (read with mesh-loader).

use std::cell::Cell;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Once;

use mechlab_input::shown;
use mechlab_kinematics::{Geometry, RobotModel, Shape, TriangleMesh};

/// The largest mesh file mechlab reads [bytes] (64 MiB).
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// Reads a file of at most [`MAX_MESH_BYTES`]; one that is not a regular file is refused.
fn read_capped(path: &Path) -> io::Result<Vec<u8>> {
    if let Some(reason) = mechlab_input::regular_file_problem(path) {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, reason));
    }
    mechlab_input::read_capped_bytes(path, MAX_MESH_BYTES)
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

/// The mesh formats mechlab reads, by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Stl,
    Obj,
    Collada,
}

/// What a message about an unsupported mesh file says mechlab reads.
const FORMATS: &str = "mechlab reads STL (.stl), OBJ (.obj) and COLLADA (.dae) meshes";

fn format_of(path: &Path) -> Result<Format, String> {
    let extension = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("stl") => Ok(Format::Stl),
        Some("obj") => Ok(Format::Obj),
        Some("dae") => Ok(Format::Collada),
        Some(other) => Err(format!(
            "{}: unsupported file type '.{}'; {FORMATS}",
            path.display(),
            mechlab_input::escaped(other)
        )),
        None => Err(format!("{}: the file name has no extension; {FORMATS}", path.display())),
    }
}

/// A scale factor is finite and a normal number in f32, where the engine uses it.
fn check_scale(scale: [f64; 3]) -> Result<(), String> {
    match scale.iter().find(|s| !(**s as f32).is_normal()) {
        Some(s) => Err(format!(
            "scale [{}] has the factor {}; factors must be finite and not zero in single precision (f32)",
            scale.map(shown).join(", "),
            shown(*s)
        )),
        None => Ok(()),
    }
}

/// Bytes of a binary STL file before its triangles: an 80-byte header and the triangle count.
const STL_HEADER: usize = 84;
/// Bytes of one triangle of a binary STL file.
const STL_TRIANGLE: usize = 50;

/// A binary STL file holds exactly the triangles its header declares (a text one
/// starts with `solid` and holds no NUL byte).
fn check_stl_size(bytes: &[u8]) -> Result<(), String> {
    let text = bytes.trim_ascii_start().starts_with(b"solid") && !bytes.contains(&0);
    if text {
        return Ok(());
    }
    let Some(count) = bytes.get(80..STL_HEADER) else {
        return Err(format!(
            "a binary STL file has at least {STL_HEADER} bytes (header and triangle count), this one {}",
            bytes.len()
        ));
    };
    let count = u32::from_le_bytes(count.try_into().expect("four bytes")) as usize;
    let expected = STL_HEADER + STL_TRIANGLE * count;
    // Some writers end the file with a line break.
    let body = bytes.strip_suffix(b"\r\n").or_else(|| bytes.strip_suffix(b"\n"));
    if bytes.len() != expected && body.is_none_or(|b| b.len() != expected) {
        return Err(format!(
            "the binary STL header declares {count} triangles ({expected} bytes), but the file has {} bytes",
            bytes.len()
        ));
    }
    Ok(())
}

/// The deepest XML elements may nest in a URDF or COLLADA file: the parsers recurse
/// once per level, on threads whose stack holds a few hundred levels.
pub const MAX_XML_DEPTH: usize = 256;

/// How deep the elements of XML text nest, counted without recursion (comments,
/// CDATA sections, declarations and quoted attribute values skipped).
fn xml_depth(text: &[u8]) -> usize {
    let (mut depth, mut deepest, mut i) = (0usize, 0usize, 0usize);
    while let Some(at) = text[i..].iter().position(|&b| b == b'<') {
        i += at + 1;
        let rest = &text[i..];
        let past = |end: &[u8]| {
            rest.windows(end.len())
                .position(|w| w == end)
                .map_or(rest.len(), |p| p + end.len())
        };
        if rest.starts_with(b"!--") {
            i += past(b"-->");
        } else if rest.starts_with(b"![CDATA[") {
            i += past(b"]]>");
        } else if rest.starts_with(b"?") || rest.starts_with(b"!") {
            i += past(b">");
        } else {
            let mut quote = None;
            let end = rest
                .iter()
                .position(|&b| match quote {
                    Some(q) => {
                        if b == q {
                            quote = None;
                        }
                        false
                    }
                    None if b == b'"' || b == b'\'' => {
                        quote = Some(b);
                        false
                    }
                    None => b == b'>',
                })
                .unwrap_or(rest.len());
            if rest.starts_with(b"/") {
                depth = depth.saturating_sub(1);
            } else if end == 0 || rest[end - 1] != b'/' {
                depth += 1;
                deepest = deepest.max(depth);
            }
            i += end;
        }
    }
    deepest
}

/// Why XML text cannot be handed to a parser, if its elements nest too deep.
pub(crate) fn xml_nesting_problem(text: &[u8]) -> Option<String> {
    let depth = xml_depth(text);
    (depth > MAX_XML_DEPTH)
        .then(|| format!("its elements nest {depth} deep, more than the {MAX_XML_DEPTH} mechlab reads"))
}

/// The declared sizes of a COLLADA file fit in it, as the parser reserves memory by
/// them before it reads the values: an array of `count` values, a primitive's
/// `<vcount>` of `count` numbers and its `<p>` of (indices per primitive) x
/// (inputs) indices each take at least two bytes of text (a digit and a separator).
/// Its elements nest at most [`MAX_XML_DEPTH`] deep.
fn check_collada_counts(bytes: &[u8]) -> Result<(), String> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Err("a COLLADA file must be UTF-8 text".into());
    };
    if let Some(problem) = xml_nesting_problem(bytes) {
        return Err(problem);
    }
    let document = match roxmltree::Document::parse(text) {
        Ok(document) => document,
        Err(e) => return Err(format!("not valid XML: {e}")),
    };
    let number = |node: roxmltree::Node, name: &str| node.attribute(name).and_then(|v| v.trim().parse::<u64>().ok());
    // Values that `length` bytes of text can hold.
    let room = |length: usize| (length as u64).div_ceil(2);
    let too_many = |node: roxmltree::Node, declared: u64, what: &str| {
        format!(
            "<{}> (line {}) declares {declared} {what}, more than its text can hold",
            mechlab_input::escaped(node.tag_name().name()),
            document.text_pos_at(node.range().start).row
        )
    };
    for node in document.descendants().filter(roxmltree::Node::is_element) {
        let name = node.tag_name().name();
        let Some(count) = number(node, "count") else {
            continue;
        };
        let child_text = |child: &str| {
            node.children()
                .find(|c| c.tag_name().name() == child)
                .map(|c| c.text().unwrap_or("").trim())
        };
        if name.ends_with("_array") {
            let length = node.text().unwrap_or("").trim().len();
            if length > 0 && count > room(length) {
                return Err(too_many(node, count, "values"));
            }
            continue;
        }
        let per_primitive = match name {
            "triangles" => Some(3),
            "lines" => Some(2),
            "polylist" => None,
            "polygons" | "trifans" | "tristrips" | "linestrips" => {
                if count > room(bytes.len()) {
                    return Err(too_many(node, count, "primitives"));
                }
                continue;
            }
            _ => continue,
        };
        let vcount = child_text("vcount");
        if let Some(vcount) = vcount
            && count > room(vcount.len())
        {
            return Err(too_many(node, count, "polygons"));
        }
        let Some(indices) = child_text("p") else {
            continue;
        };
        let corners = match per_primitive {
            Some(n) => count.saturating_mul(n),
            None => vcount
                .unwrap_or("")
                .split_ascii_whitespace()
                .take(count as usize)
                .map(|v| v.parse::<u64>().unwrap_or(0))
                .fold(0u64, u64::saturating_add),
        };
        let stride = node
            .children()
            .filter(|c| c.tag_name().name() == "input")
            .filter_map(|c| number(c, "offset"))
            .map(|offset| offset.saturating_add(1))
            .max()
            .unwrap_or(0);
        let declared = corners.saturating_mul(stride);
        if count > 0 && declared > room(indices.len()) {
            return Err(too_many(node, declared, "indices in <p>"));
        }
    }
    Ok(())
}

/// The least extent of a mesh after scaling [m]: below it the engine's f32 cannot tell its vertices apart.
pub const MIN_MESH_EXTENT: f64 = 1e-6;

/// Loads a mesh file, scaled by `scale` per axis, as parts of one colour each
/// (files without colours give one part). Every problem is a reason naming the file.
pub fn load_mesh(path: &Path, scale: [f64; 3]) -> Result<Vec<TriangleMesh>, String> {
    check_scale(scale)?;
    let format = format_of(path)?;
    let bytes = read_capped(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    match format {
        Format::Stl => check_stl_size(&bytes),
        Format::Collada => check_collada_counts(&bytes),
        Format::Obj => Ok(()),
    }
    .map_err(|reason| format!("cannot read {}: {reason}", path.display()))?;
    let loader = mesh_loader::Loader::default().custom_reader(read_capped);
    let loaded = catching_panics(|| match format {
        Format::Stl => loader.load_stl_from_slice(&bytes, path),
        Format::Obj => loader.load_obj_from_slice(&bytes, path),
        Format::Collada => loader.load_collada_from_slice(&bytes, path),
    });
    let scene = loaded
        .ok_or_else(|| format!("cannot read {}: the file is malformed", path.display()))?
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    // A mirroring scale turns the triangles inside out; keep them facing outwards.
    let mirrored = scale.iter().filter(|s| **s < 0.0).count() % 2 == 1;
    let mut parts: Vec<TriangleMesh> = Vec::new();
    let (mut lowest, mut highest) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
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
        let mut vertices: Vec<[f32; 3]> = Vec::with_capacity(mesh.vertices.len());
        for v in &mesh.vertices {
            let scaled = [0, 1, 2].map(|i| f64::from(v[i]) * scale[i]);
            if let Some(x) = scaled
                .iter()
                .find(|x| x.is_nan() || x.abs() > mechlab_input::bounds::MAX_POSITION)
            {
                return Err(format!(
                    "{}: vertex [{}] scaled by [{}] has the coordinate {}; a mesh lies within {} m of its origin",
                    path.display(),
                    v.map(|x| shown(f64::from(x))).join(", "),
                    scale.map(shown).join(", "),
                    shown(*x),
                    mechlab_input::bounds::MAX_POSITION
                ));
            }
            for i in 0..3 {
                lowest[i] = lowest[i].min(scaled[i]);
                highest[i] = highest[i].max(scaled[i]);
            }
            vertices.push(scaled.map(|x| x as f32));
        }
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
    let extent = (0..3).map(|i| highest[i] - lowest[i]).fold(0.0, f64::max);
    if extent < MIN_MESH_EXTENT {
        return Err(format!(
            "{}: the mesh scaled by [{}] spans {} m; the least is {} m",
            path.display(),
            scale.map(shown).join(", "),
            shown(extent),
            shown(MIN_MESH_EXTENT)
        ));
    }
    Ok(parts)
}

/// Every mesh file the model's shapes were read from, sorted, each once.
pub fn mesh_files<const N: usize>(robot: &RobotModel<N>) -> Vec<PathBuf> {
    shape_files(
        robot
            .links()
            .iter()
            .flat_map(|link| link.visuals.iter().chain(&link.collisions)),
    )
}

/// Every mesh file `shapes` were read from, sorted, each once.
pub fn shape_files<'a>(shapes: impl IntoIterator<Item = &'a Shape>) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = shapes
        .into_iter()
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
            .join("../../tests/descriptions/packages/mechlab_test_meshes/meshes")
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
