//! Outputs staged beside their target and moved into place once complete. A
//! file or a directory is written as `.<name>.partial-<pid>`, locked while it is
//! written; an earlier directory a commit replaces waits as `.<name>.old-<pid>`.
//! What killed processes left under these names (their process gone, no lock
//! held) is removed by the next command that writes the same target, or a
//! directory that holds it.

use std::collections::BTreeSet;
use std::ffi::OsString;
use std::fs::{DirEntry, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::error::InputError;

/// What a staging entry holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    /// An output being written.
    Partial,
    /// An earlier output being replaced.
    Old,
}

impl Stage {
    const ALL: [Stage; 2] = [Stage::Partial, Stage::Old];

    fn name(self) -> &'static str {
        match self {
            Stage::Partial => "partial",
            Stage::Old => "old",
        }
    }
}

/// `.<name>.<stage>-<pid>` beside `target`, for this process.
fn staging_path(target: &Path, stage: Stage) -> PathBuf {
    let mut file = OsString::from(".");
    file.push(target.file_name().unwrap_or_default());
    file.push(format!(".{}-{}", stage.name(), std::process::id()));
    target.with_file_name(file)
}

/// The folder `target` lies in.
fn folder_of(target: &Path) -> &Path {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Whether a process with this id runs (or exists under another user); one that
/// has ended but is not yet reaped by its parent (a zombie) does not.
fn process_exists(pid: i32) -> bool {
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

/// A file or folder opened to hold an exclusive lock on it (released when
/// dropped or when the process ends, however it ends); `None` if another holds it.
fn try_lock(path: &Path) -> io::Result<Option<File>> {
    let file = File::open(path)?;
    match file.try_lock() {
        Ok(()) => Ok(Some(file)),
        Err(std::fs::TryLockError::WouldBlock) => Ok(None),
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

/// A staging entry found in a folder.
struct Leftover {
    path: PathBuf,
    /// The name of the target it stages.
    target: String,
    stage: Stage,
    /// The process that made it, if its name holds a number there.
    pid: Option<i32>,
    is_dir: bool,
}

impl Leftover {
    /// The entry, if it is named `.<target>.<stage>-<pid>`.
    fn of(entry: &DirEntry) -> Option<Leftover> {
        let name = entry.file_name().into_string().ok()?;
        let (target, what) = name.strip_prefix('.')?.rsplit_once('.')?;
        let (stage, pid) = what.split_once('-').unwrap_or((what, ""));
        Some(Leftover {
            path: entry.path(),
            target: target.to_string(),
            stage: Stage::ALL.into_iter().find(|s| s.name() == stage)?,
            pid: pid.parse().ok(),
            is_dir: entry.file_type().ok()?.is_dir(),
        })
    }
}

/// Removes the staging entries in `folder` of the targets `owns` names whose
/// process is gone and whose lock nobody holds: files and partial directories
/// whole, old directories the files `listed` names in them (what was added
/// meanwhile stays). Gives a partial directory that a live process holds locked.
fn remove_stale(
    folder: &Path,
    owns: impl Fn(&str) -> bool,
    listed: &dyn Fn(&Path) -> BTreeSet<PathBuf>,
) -> io::Result<Option<PathBuf>> {
    let mut live = None;
    for entry in std::fs::read_dir(folder)?.flatten() {
        let Some(leftover) = Leftover::of(&entry).filter(|l| owns(&l.target)) else {
            continue;
        };
        let lock = try_lock(&leftover.path);
        if leftover.is_dir && leftover.stage == Stage::Partial && matches!(lock, Ok(None)) {
            live = Some(leftover.path);
            continue;
        }
        let gone = leftover.pid.is_some_and(|pid| !process_exists(pid));
        if !(gone && matches!(lock, Ok(Some(_)))) {
            continue;
        }
        let _ = match (leftover.is_dir, leftover.stage) {
            (false, _) => std::fs::remove_file(&leftover.path),
            (true, Stage::Partial) => std::fs::remove_dir_all(&leftover.path),
            (true, Stage::Old) => remove_listed(&leftover.path, &listed(&leftover.path)).map(drop),
        };
    }
    Ok(live)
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
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned());
        let _ = remove_stale(folder_of(target), |t| Some(t) == name.as_deref(), &|_| BTreeSet::new());
        let temporary = staging_path(target, Stage::Partial);
        let file = File::create(&temporary)?;
        // Best effort: a file system without locks leaves the process id to tell it is live.
        let _ = file.try_lock();
        Ok(StagedFile {
            file,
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

/// Writes `contents` to `target` through a [`StagedFile`]: complete, or not at all.
pub fn write_file(target: &Path, contents: &[u8]) -> io::Result<()> {
    let mut file = StagedFile::create(target)?;
    file.write_all(contents)?;
    file.commit()
}

/// What a command's output directory holds, as its manifest lists it: a directory
/// is replaced only when its manifest is this command's and lists all it holds.
pub trait OutputListing {
    /// The manifest's file name.
    const LISTING: &'static str;
    /// The command that writes such directories, for messages.
    const WRITER: &'static str;
    /// The files (relative to the directory, the manifest included) that the
    /// manifest `text` lists, or why it is not this command's manifest.
    fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String>;
}

/// The largest manifest read [bytes] (64 MiB: the checksums of about half a million runs).
const MAX_MANIFEST_BYTES: u64 = 64 << 20;

/// A manifest's text: a regular file (not a device or a pipe put in its place,
/// which would never end) of at most [`MAX_MANIFEST_BYTES`].
pub fn read_manifest(path: &Path) -> io::Result<String> {
    if let Some(reason) = crate::files::regular_file_problem(path) {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, reason));
    }
    crate::files::read_capped(path, MAX_MANIFEST_BYTES)
}

/// Every entry under `dir` (files, links and folders), relative to it, folders after their contents.
fn entries(dir: &Path) -> io::Result<Vec<(PathBuf, bool)>> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = PathBuf::from(entry.file_name());
        if entry.file_type()?.is_dir() {
            found.extend(entries(&entry.path())?.into_iter().map(|(p, d)| (name.join(p), d)));
            found.push((name, true));
        } else {
            found.push((name, false));
        }
    }
    Ok(found)
}

/// The entries of `dir` that `listed` does not account for: files not listed,
/// folders that hold no listed file.
fn foreign(dir: &Path, listed: &BTreeSet<PathBuf>) -> io::Result<Vec<PathBuf>> {
    Ok(entries(dir)?
        .into_iter()
        .filter(|(path, folder)| {
            if *folder {
                !listed.iter().any(|file| file.starts_with(path))
            } else {
                !listed.contains(path)
            }
        })
        .map(|(path, _)| path)
        .collect())
}

/// Removes the files of `dir` that `listed` names, then its folders that are left
/// empty: what another process added stays. Whether `dir` is gone.
fn remove_listed(dir: &Path, listed: &BTreeSet<PathBuf>) -> io::Result<bool> {
    for (path, folder) in entries(dir)? {
        if folder {
            let _ = std::fs::remove_dir(dir.join(path));
        } else if listed.contains(&path) {
            std::fs::remove_file(dir.join(path))?;
        }
    }
    Ok(std::fs::remove_dir(dir).is_ok())
}

/// The files an earlier output at `dir` lists, or why it is not one to replace.
fn earlier_output<L: OutputListing>(dir: &Path) -> Result<BTreeSet<PathBuf>, String> {
    let manifest = dir.join(L::LISTING);
    if !manifest.is_file() {
        return Err(format!(
            "exists and is not an earlier output of this command (no {}); choose another directory",
            L::LISTING
        ));
    }
    let text = read_manifest(&manifest).map_err(|e| {
        format!(
            "exists and its {} cannot be read ({e}); choose another directory",
            L::LISTING
        )
    })?;
    L::listed_files(&text).map_err(|e| {
        format!(
            "exists and its {} is not a manifest of `mechlab {}` ({e}); choose another directory",
            L::LISTING,
            L::WRITER
        )
    })
}

/// At most this many unexpected files are named in a refusal.
const FOREIGN_SHOWN: usize = 5;

/// The files of the earlier output at `target` that a commit replaces (none when
/// `target` is absent or empty), or why it may not be replaced. Stale staging of
/// its files is removed first: it is no part of it.
fn replaceable<L: OutputListing>(target: &Path) -> Result<BTreeSet<PathBuf>, String> {
    let Ok(meta) = target.symlink_metadata() else {
        return Ok(BTreeSet::new());
    };
    if !meta.is_dir() {
        return Err("exists and is not a directory; choose another directory".into());
    }
    let listing = entries(target).map_err(|e| format!("exists and cannot be listed: {e}"))?;
    if listing.is_empty() {
        return Ok(BTreeSet::new());
    }
    let replaced = earlier_output::<L>(target)?;
    let _ = remove_stale(target, |name| replaced.contains(Path::new(name)), &|_| BTreeSet::new());
    let unknown = foreign(target, &replaced).map_err(|e| format!("cannot be listed: {e}"))?;
    if unknown.is_empty() {
        return Ok(replaced);
    }
    let shown: Vec<String> = unknown
        .iter()
        .take(FOREIGN_SHOWN)
        .map(|p| p.display().to_string())
        .collect();
    let more = match unknown.len().saturating_sub(FOREIGN_SHOWN) {
        0 => String::new(),
        more => format!(" and {more} more"),
    };
    Err(format!(
        "is an earlier output of `mechlab {}` but also holds what its {} does not list: {}{more}; move them away \
         or choose another directory",
        L::WRITER,
        L::LISTING,
        shown.join(", ")
    ))
}

/// A directory being written under a temporary name beside its target.
/// Dropped without [`StagedDir::commit`], it leaves nothing behind. The staging
/// folder is locked while it lives: a second process that stages the same
/// target meanwhile is refused.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    /// The files the earlier output at `target` lists, if there is one (a commit removes those only).
    replaced: BTreeSet<PathBuf>,
    /// The lock on the staging folder.
    _lock: File,
    committed: bool,
}

impl StagedDir {
    /// Starts writing `target`, which must be absent, empty or an earlier output
    /// of the same command (its manifest, `L::LISTING`, lists everything in it; the
    /// commit replaces it). `flag` names the option it came from.
    pub fn create<L: OutputListing>(target: &Path, flag: &str) -> Result<StagedDir, InputError> {
        let error = |reason: String| InputError::new(target, flag, reason);
        let name = target
            .file_name()
            .ok_or_else(|| error("must name a directory (not `.`, `..` or `/`)".to_string()))?
            .to_string_lossy()
            .into_owned();
        let replaced = replaceable::<L>(target).map_err(error)?;
        let folder = folder_of(target);
        std::fs::create_dir_all(folder).map_err(|e| error(format!("cannot create {}: {e}", folder.display())))?;
        // One process at a time looks at and adds staging folders beside the target.
        let claim = File::open(folder).and_then(|f| f.lock().map(|()| f));
        let _claim = claim.map_err(|e| error(format!("cannot lock {}: {e}", folder.display())))?;
        let old_files = |old: &Path| earlier_output::<L>(old).unwrap_or_default();
        let live = remove_stale(folder, |t| t == name, &old_files)
            .map_err(|e| error(format!("cannot list {}: {e}", folder.display())))?;
        if let Some(path) = live {
            return Err(error(format!(
                "another mechlab process is writing it now (into {}); wait for it to finish or choose another \
                 directory",
                path.display()
            )));
        }
        let staging = staging_path(target, Stage::Partial);
        std::fs::create_dir(&staging).map_err(|e| error(format!("cannot create {}: {e}", staging.display())))?;
        let lock = try_lock(&staging)
            .ok()
            .flatten()
            .ok_or_else(|| error(format!("cannot lock {}", staging.display())))?;
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            replaced,
            _lock: lock,
            committed: false,
        })
    }

    /// Where to write the contents.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves the contents into place, replacing an earlier output there (its
    /// listed files; anything added to it since stays in `.<name>.old-<pid>`).
    pub fn commit(mut self) -> io::Result<()> {
        let old = staging_path(&self.target, Stage::Old);
        let replacing = self.target.exists();
        if replacing {
            std::fs::rename(&self.target, &old)?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if replacing {
                // Put the earlier directory back; the new one stays staged for the drop to remove.
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(e);
        }
        self.committed = true;
        if replacing && !remove_listed(&old, &self.replaced)? {
            eprintln!(
                "note: {} held files added while this command ran; they are kept in {}",
                self.target.display(),
                old.display()
            );
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder for one test.
    fn scratch(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mechlab-staging-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Staging of a process that cannot exist (beyond the largest process id), and of init.
    const GONE: &str = "999999999";
    const ALIVE: &str = "1";

    #[test]
    fn a_file_cleans_up_what_killed_writers_of_it_left() {
        let dir = scratch("file");
        let stale = dir.join(format!(".report.md.partial-{GONE}"));
        let live = dir.join(format!(".report.md.partial-{ALIVE}"));
        let other = dir.join(format!(".fig5.png.partial-{GONE}"));
        for path in [&stale, &live, &other] {
            std::fs::write(path, "left").unwrap();
        }
        write_file(&dir.join("report.md"), b"new").unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), "new");
        assert!(!stale.exists(), "a killed writer's file is left");
        assert!(
            live.exists() && other.exists(),
            "a live writer's or another target's file was removed"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    struct Listing;

    impl OutputListing for Listing {
        const LISTING: &'static str = "list.json";
        const WRITER: &'static str = "test";
        fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String> {
            Ok(text.lines().map(PathBuf::from).collect())
        }
    }

    #[test]
    fn a_replaced_directory_cleans_up_stale_staging_inside_and_beside_it() {
        let dir = scratch("dir");
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("list.json"), "list.json\nreport.md\n").unwrap();
        std::fs::write(out.join("report.md"), "old").unwrap();
        let inside = out.join(format!(".report.md.partial-{GONE}"));
        let beside = dir.join(format!(".out.partial-{GONE}"));
        std::fs::write(&inside, "left").unwrap();
        std::fs::create_dir_all(beside.join("series")).unwrap();
        let staged = StagedDir::create::<Listing>(&out, "--out").unwrap();
        assert!(!inside.exists() && !beside.exists());
        std::fs::write(staged.path().join("list.json"), "list.json\n").unwrap();
        staged.commit().unwrap();
        assert!(out.join("list.json").exists() && !out.join("report.md").exists());
        std::fs::write(out.join("mine.txt"), "kept").unwrap();
        let refused = StagedDir::create::<Listing>(&out, "--out").err().unwrap();
        assert!(refused.reason.contains("does not list: mine.txt"), "{refused}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
