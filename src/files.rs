//! Files in and out: inputs are read up to a stated size, outputs are written
//! under a temporary name beside their target and renamed into place once
//! complete, and no output may be an input or another output of the same command.

use std::ffi::OsString;
use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::error::InputError;
pub use mechlab_input::{MAX_SCENE_BYTES, read_capped, read_capped_bytes, regular_file_problem};

/// `.<name>.<what>-<pid>` beside `target`: where staged outputs live until they are complete.
pub fn staging_path(target: &Path, what: &str) -> PathBuf {
    let mut file = OsString::from(".");
    file.push(target.file_name().unwrap_or_default());
    file.push(format!(".{what}-{}", std::process::id()));
    target.with_file_name(file)
}

/// Removes the files killed mechlab processes left beside `target` (`.<name>.partial-<pid>`,
/// `.<name>.old-<pid>`) when process `pid` no longer exists. (Staged directories
/// are locked while they are written; see `study::store::StagedDir`.)
pub fn remove_stale_staging(target: &Path) {
    let Some(name) = target.file_name().and_then(|n| n.to_str()) else {
        return;
    };
    let folder = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    let prefix = format!(".{name}.");
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(rest) = file.to_str().and_then(|f| f.strip_prefix(&prefix)) else {
            continue;
        };
        let pid = ["partial-", "old-"]
            .iter()
            .find_map(|what| rest.strip_prefix(what))
            .and_then(|pid| pid.parse::<i32>().ok());
        let file = entry.file_type().is_ok_and(|t| t.is_file());
        if file && pid.is_some_and(|pid| !process_exists(pid)) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Whether a process with this id runs (or exists under another user); one that
/// has ended but is not yet reaped by its parent (a zombie) does not.
pub fn process_exists(pid: i32) -> bool {
    use nix::errno::Errno;
    use nix::sys::signal::kill;
    use nix::unistd::Pid;
    let zombie = || {
        std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
            stat.rsplit(')')
                .next()
                .is_some_and(|rest| rest.trim_start().starts_with('Z'))
        })
    };
    pid > 0 && !matches!(kill(Pid::from_raw(pid), None), Err(Errno::ESRCH)) && !zombie()
}

/// An output file being written. A regular file (or a new one) is written under a
/// temporary name beside it and renamed into place by [`StagedFile::commit`];
/// dropped before that, it leaves the target as it was. A target that is a
/// symbolic link or not a regular file (a terminal, a pipe, `/dev/stdout`) is
/// written in place.
#[derive(Debug)]
pub struct StagedFile {
    file: File,
    target: PathBuf,
    /// The temporary file, until committed; `None` when writing in place.
    temporary: Option<PathBuf>,
}

impl StagedFile {
    pub fn create(target: &Path) -> io::Result<StagedFile> {
        let in_place = target.symlink_metadata().is_ok_and(|m| !m.is_file());
        if in_place {
            return Ok(StagedFile {
                file: File::create(target)?,
                target: target.to_path_buf(),
                temporary: None,
            });
        }
        remove_stale_staging(target);
        let temporary = staging_path(target, "partial");
        Ok(StagedFile {
            file: File::create(&temporary)?,
            target: target.to_path_buf(),
            temporary: Some(temporary),
        })
    }

    /// Another handle of the file being written, for a writer that wants to own one.
    pub fn handle(&self) -> io::Result<File> {
        self.file.try_clone()
    }

    /// Makes the written contents durable and moves them into place (once; a
    /// second call does nothing).
    pub fn commit(&mut self) -> io::Result<()> {
        self.file.flush()?;
        if let Some(temporary) = &self.temporary {
            self.file.sync_all()?;
            std::fs::rename(temporary, &self.target)?;
            self.temporary = None;
        }
        Ok(())
    }
}

impl Write for StagedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        if let Some(temporary) = &self.temporary {
            let _ = std::fs::remove_file(temporary);
        }
    }
}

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
