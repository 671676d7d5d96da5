//! Files in and out: inputs are read up to a stated size, outputs are staged
//! beside their target and moved into place once complete (`files::staging`), and no
//! output may be an input or another output of the same command.

mod staging;

use std::path::{Path, PathBuf};

use crate::error::InputError;
pub use mechlab_input::{MAX_SCENE_BYTES, read_capped, read_capped_bytes, regular_file_problem};
pub use staging::{OutputListing, StagedDir, StagedFile, read_manifest, write_file};

/// Where a path leads: the canonical path if it exists, else its canonical folder
/// joined with its name, else the path itself.
fn resolve(path: &Path) -> PathBuf {
    if let Ok(real) = std::fs::canonicalize(path) {
        return real;
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (std::fs::canonicalize(folder), path.file_name()) {
        (Ok(folder), Some(name)) => folder.join(name),
        _ => path.to_path_buf(),
    }
}

/// Whether two paths name the same file: the same device and inode (hard and
/// symbolic links included) or, for files not yet there, the same resolved path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => resolve(a) == resolve(b),
    }
}

/// Whether `path` lies inside `folder` (at any depth; not `folder` itself), as the paths resolve.
pub fn is_within(path: &Path, folder: &Path) -> bool {
    let (path, folder) = (resolve(path), resolve(folder));
    path != folder && path.starts_with(&folder)
}

/// A file a command reads or writes, with what names it on the command line or in the scene.
#[derive(Clone, Copy, Debug)]
pub struct NamedPath<'a> {
    pub path: &'a Path,
    /// `--trace`, `robot.urdf`, "the scene file", ...
    pub name: &'a str,
}

/// Refuses an output that is one of the inputs or another output, before anything is written.
pub fn check_outputs(inputs: &[NamedPath], outputs: &[NamedPath]) -> Result<(), InputError> {
    for (i, output) in outputs.iter().enumerate() {
        let clash = inputs
            .iter()
            .map(|input| (input, "an input"))
            .chain(outputs[..i].iter().map(|other| (other, "another output")))
            .find(|(other, _)| same_file(output.path, other.path));
        if let Some((other, role)) = clash {
            return Err(InputError::new(
                output.path,
                output.name,
                format!(
                    "is {role} of this command ({} {}); choose another file",
                    other.name,
                    other.path.display()
                ),
            ));
        }
    }
    Ok(())
}
