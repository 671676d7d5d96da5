//! Finding the files a URDF names: `package://NAME/rest` the ROS way, `file://`
//! URIs and paths relative to the URDF file.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use mechlab_input::names::{closest_first, edit_distance};

/// Where `package://` URIs are looked for, in order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PackagePath {
    /// Folders that may hold package folders: the `ROS_PACKAGE_PATH` entries,
    /// then `share/` under each `AMENT_PREFIX_PATH` entry, then the scene's
    /// `robot.package_path`. (The folders above the URDF file come last, see [`resolve`].)
    pub roots: Vec<PathBuf>,
}

impl PackagePath {
    /// The search path of this process's environment followed by `extra` folders.
    pub fn from_environment(extra: &[PathBuf]) -> PackagePath {
        let variable = |name: &str| std::env::var_os(name).unwrap_or_default();
        Self::from_variables(&variable("ROS_PACKAGE_PATH"), &variable("AMENT_PREFIX_PATH"), extra)
    }

    /// The search path given the values of `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`.
    pub fn from_variables(ros_package_path: &OsStr, ament_prefix_path: &OsStr, extra: &[PathBuf]) -> PackagePath {
        let entries = |value: &OsStr| -> Vec<PathBuf> {
            std::env::split_paths(value)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        };
        let mut roots = entries(ros_package_path);
        roots.extend(entries(ament_prefix_path).into_iter().map(|p| p.join("share")));
        roots.extend(extra.iter().cloned());
        PackagePath { roots }
    }
}

/// Why a file a URDF names cannot be found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Unresolved {
    /// No folder on the search path holds a folder of the package's name; `closest`
    /// are the package folders there whose names are near it, closest first.
    UnknownPackage {
        package: String,
        searched: Vec<PathBuf>,
        closest: Vec<String>,
    },
    /// The candidate files do not exist.
    Missing { tried: Vec<PathBuf> },
    /// The path exists but is not a regular file (a directory, a device, a pipe, a link loop).
    NotAFile { path: PathBuf, reason: String },
    /// The URI is not one mechlab can read (another scheme, or empty).
    Unsupported(String),
}

impl std::fmt::Display for Unresolved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = |paths: &[PathBuf]| {
            if paths.is_empty() {
                "nowhere (no folders to search)".to_string()
            } else {
                paths
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        };
        match self {
            Unresolved::UnknownPackage {
                package,
                searched,
                closest,
            } => {
                write!(
                    f,
                    "package '{package}' not found: no folder '{package}' in {} (set ROS_PACKAGE_PATH or robot.package_path)",
                    list(searched)
                )?;
                if !closest.is_empty() {
                    write!(f, "; the closest packages there: {}", closest.join(", "))?;
                }
                Ok(())
            }
            Unresolved::Missing { tried } => write!(f, "no such file; tried {}", list(tried)),
            Unresolved::NotAFile { path, reason } => write!(f, "{} {reason}", path.display()),
            Unresolved::Unsupported(reason) => f.write_str(reason),
        }
    }
}

/// The path a URI without the `package://` scheme names: `file:///abs` an absolute
/// path, a plain path relative to `folder`; any other scheme is not supported.
pub fn plain_path(uri: &str, folder: &Path) -> Result<PathBuf, Unresolved> {
    match uri.strip_prefix("file://") {
        Some(path) => Ok(PathBuf::from(path)),
        None if uri.contains("://") => Err(Unresolved::Unsupported(format!(
            "'{}': only package://, file:// and plain paths are supported",
            mechlab_input::escaped(uri)
        ))),
        None if uri.trim().is_empty() => Err(Unresolved::Unsupported("the file name is empty".into())),
        None => Ok(folder.join(uri)),
    }
}

/// `path` if it is a regular file, else why not.
fn existing_file(path: PathBuf) -> Result<PathBuf, Unresolved> {
    match mechlab_input::regular_file_problem(&path) {
        None => Ok(path),
        Some(_) if std::fs::symlink_metadata(&path).is_err() => Err(Unresolved::Missing { tried: vec![path] }),
        Some(reason) => Err(Unresolved::NotAFile { path, reason }),
    }
}

/// The file `uri` names, for a URDF at `urdf` (a file path).
///
/// `package://NAME/rest` is `ROOT/NAME/rest` for the first root (of
/// `packages`, then the folders above the URDF file, nearest first) that holds
/// a folder `NAME`, or that is itself named `NAME` (then `ROOT/rest`) and holds
/// the file; NAME is one folder name and `rest` stays inside it. `file:///abs`
/// is an absolute path; any other URI without a scheme is a path relative to
/// the URDF's folder.
pub fn resolve(uri: &str, urdf: &Path, packages: &PackagePath) -> Result<PathBuf, Unresolved> {
    if let Some(rest) = uri.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        if package.is_empty() || inner.is_empty() {
            return Err(Unresolved::Unsupported(format!("'{uri}' is not package://NAME/PATH")));
        }
        if matches!(package, "." | "..") || package.contains('\\') {
            return Err(Unresolved::Unsupported(format!(
                "'{uri}': the package name '{package}' must be the name of a folder"
            )));
        }
        let inner = inside(inner).ok_or_else(|| {
            Unresolved::Unsupported(format!("'{uri}': the path '{inner}' leads out of the package folder"))
        })?;
        return resolve_package(package, &inner, urdf, packages);
    }
    existing_file(plain_path(uri, urdf.parent().unwrap_or(Path::new("")))?)
}

/// `path` (relative) with its `.` and `..` parts resolved, if it stays inside the folder it starts in.
fn inside(path: &str) -> Option<PathBuf> {
    use std::path::Component;
    let mut parts: Vec<&OsStr> = Vec::new();
    for part in Path::new(path).components() {
        match part {
            Component::Normal(name) => parts.push(name),
            Component::CurDir => {}
            Component::ParentDir => {
                parts.pop()?;
            }
            Component::RootDir | Component::Prefix(_) => return None,
        }
    }
    (!parts.is_empty()).then(|| parts.iter().collect())
}

fn resolve_package(package: &str, inner: &Path, urdf: &Path, packages: &PackagePath) -> Result<PathBuf, Unresolved> {
    // From the absolute path, so that a relative one still reaches the folders above it.
    let absolute = std::path::absolute(urdf).unwrap_or_else(|_| urdf.to_path_buf());
    let above_urdf = absolute
        .parent()
        .into_iter()
        .flat_map(Path::ancestors)
        .map(Path::to_path_buf);
    let searched: Vec<PathBuf> = packages.roots.iter().cloned().chain(above_urdf).collect();
    let mut tried = Vec::new();
    for root in &searched {
        let folder = if root.file_name() == Some(OsStr::new(package)) {
            root.clone()
        } else {
            root.join(package)
        };
        if folder.is_dir() {
            match existing_file(folder.join(inner)) {
                Err(Unresolved::Missing { tried: candidate }) => tried.extend(candidate),
                found => return found,
            }
        }
    }
    if tried.is_empty() {
        Err(Unresolved::UnknownPackage {
            package: package.to_string(),
            closest: nearby_packages(package, &searched),
            searched,
        })
    } else {
        Err(Unresolved::Missing { tried })
    }
}

/// The folders in `roots` whose names lie within half the length of `package` (at
/// least 2) in edit distance, closest first.
fn nearby_packages(package: &str, roots: &[PathBuf]) -> Vec<String> {
    let within = (package.chars().count() / 2).max(2);
    let mut names: Vec<String> = roots
        .iter()
        .filter_map(|root| std::fs::read_dir(root).ok())
        .flat_map(|entries| entries.filter_map(Result::ok))
        .filter(|entry| entry.path().is_dir())
        .filter_map(|entry| entry.file_name().into_string().ok())
        .filter(|name| edit_distance(package, name) <= within)
        .collect();
    names.sort_unstable();
    names.dedup();
    closest_first(package, names.iter().map(String::as_str))
        .into_iter()
        .map(str::to_string)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder tree under the system temp folder, removed afterwards.
    struct Tree(PathBuf);

    impl Tree {
        fn new(name: &str, files: &[&str]) -> Tree {
            let root = std::env::temp_dir().join(format!("mechlab-package-{}-{name}", std::process::id()));
            let _ = std::fs::remove_dir_all(&root);
            for file in files {
                let path = root.join(file);
                std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                std::fs::write(path, "x").unwrap();
            }
            Tree(root)
        }
    }

    impl Drop for Tree {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn package_uris_resolve_in_search_order_then_above_the_urdf() {
        let tree = Tree::new(
            "order",
            &[
                "a/pkg/m.stl",
                "b/pkg/m.stl",
                "b/pkg/only_b.stl",
                "desc/pkg/up.stl",
                "desc/robot/r.urdf",
            ],
        );
        let urdf = tree.0.join("desc/robot/r.urdf");
        let packages = PackagePath {
            roots: vec![tree.0.join("missing"), tree.0.join("a"), tree.0.join("b")],
        };
        assert_eq!(
            resolve("package://pkg/m.stl", &urdf, &packages),
            Ok(tree.0.join("a/pkg/m.stl"))
        );
        // A package folder without the file does not stop the search.
        assert_eq!(
            resolve("package://pkg/only_b.stl", &urdf, &packages),
            Ok(tree.0.join("b/pkg/only_b.stl"))
        );
        assert_eq!(
            resolve("package://pkg/up.stl", &urdf, &PackagePath::default()),
            Ok(tree.0.join("desc/pkg/up.stl"))
        );
        // A root that is itself the package.
        let itself = PackagePath {
            roots: vec![tree.0.join("a/pkg")],
        };
        assert_eq!(
            resolve("package://pkg/m.stl", &urdf, &itself),
            Ok(tree.0.join("a/pkg/m.stl"))
        );
    }

    #[test]
    fn unresolved_uris_say_what_was_tried() {
        let tree = Tree::new("errors", &["a/pkg/m.stl", "desc/r.urdf", "desc/meshes/rel.obj"]);
        let urdf = tree.0.join("desc/r.urdf");
        let packages = PackagePath {
            roots: vec![tree.0.join("a")],
        };
        match resolve("package://nopkg/m.stl", &urdf, &packages) {
            Err(Unresolved::UnknownPackage {
                package,
                searched,
                closest,
            }) => {
                assert_eq!(package, "nopkg");
                assert_eq!(closest, ["pkg"]);
                assert_eq!(searched[0], tree.0.join("a"));
                assert!(searched.contains(&tree.0.join("desc")));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            resolve("package://pkg/gone.stl", &urdf, &packages),
            Err(Unresolved::Missing {
                tried: vec![tree.0.join("a/pkg/gone.stl")]
            })
        );
        assert_eq!(
            resolve("meshes/rel.obj", &urdf, &packages),
            Ok(tree.0.join("desc/meshes/rel.obj"))
        );
        let absolute = tree.0.join("a/pkg/m.stl");
        assert_eq!(
            resolve(&format!("file://{}", absolute.display()), &urdf, &packages),
            Ok(absolute)
        );
        assert!(matches!(
            resolve("ftp:///m.stl", &urdf, &packages),
            Err(Unresolved::Unsupported(_))
        ));
        assert!(matches!(
            resolve("package://pkg", &urdf, &packages),
            Err(Unresolved::Unsupported(_))
        ));
    }

    #[test]
    fn environment_variables_give_roots_in_order() {
        let ros = std::env::join_paths(["/r1", "/r2"]).unwrap();
        let ament = std::env::join_paths(["/opt/a"]).unwrap();
        let p = PackagePath::from_variables(&ros, &ament, &[PathBuf::from("/scene/descriptions")]);
        let expected: Vec<PathBuf> = ["/r1", "/r2", "/opt/a/share", "/scene/descriptions"]
            .iter()
            .map(PathBuf::from)
            .collect();
        assert_eq!(p.roots, expected);
        assert!(
            PackagePath::from_variables(OsStr::new(""), OsStr::new(""), &[])
                .roots
                .is_empty()
        );
    }
}
