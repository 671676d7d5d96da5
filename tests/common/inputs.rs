//! Helpers of the input and output tests: limited commands, edited copies of
//! the bundled scenes, URDFs and meshes.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use mechlab::scene::BUNDLED_URDF;

use super::{root, scene, wait_within};

/// Limit for a command that must not hang; generous for a loaded two-core machine.
pub const QUICK: Duration = Duration::from_secs(60);

/// Address space a `check` of hostile files may use [KiB]: an allocation sized by a
/// lying count fails (and would abort) well below what a machine may overcommit.
pub const ADDRESS_SPACE_KIB: u64 = 4 << 20;

pub fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// `mechlab ARGS` with its address space limited: (exit code, stdout, stderr).
pub fn limited(args: &[&str], limit: Duration) -> (i32, String, String) {
    let child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_mechlab"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = wait_within(child, limit, &args.join(" "));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `check SCENE` exits 2 with one line naming the scene and `key`; gives that line.
pub fn refused(scene: &Path, key: &str) -> String {
    let (code, stdout, stderr) = limited(&["check", s(scene)], QUICK);
    assert_eq!(code, 2, "{}: {stdout}{stderr}", scene.display());
    let expected = format!("error: {}: {key}: ", scene.display());
    assert!(stderr.starts_with(&expected), "expected `{expected}`, got {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    stderr
}

/// The bundled `drawer_vertical` scene cut to `duration` seconds, in `dir/name`, with `extra` appended.
pub fn drawer_scene(dir: &Path, name: &str, duration: f64, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene("drawer_vertical.toml"))
        .unwrap()
        .replace("duration = 40.0", &format!("duration = {duration}"));
    let path = dir.join(name);
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

/// Adds `keys` (TOML lines) to the `[robot]` table of the scene file `path`.
pub fn add_robot_keys(path: &Path, keys: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, text.replace("[robot]\n", &format!("[robot]\n{keys}\n"))).unwrap();
}

/// A copy of the bundled LWR in `dir/arm.urdf` with `edit` applied, and a drawer scene using it.
pub fn arm_scene(dir: &Path, edit: impl FnOnce(String) -> String) -> PathBuf {
    std::fs::write(dir.join("arm.urdf"), edit(BUNDLED_URDF.to_string())).unwrap();
    let path = drawer_scene(dir, "arm.toml", 40.0, "");
    add_robot_keys(&path, "urdf = \"arm.urdf\"");
    path
}

/// `urdf` with `element` put before the first element of its kind (`<visual>`,
/// `<collision>`) in `link`: URDF wants the elements of one kind together.
pub fn add_to_link(urdf: &str, link: &str, kind: &str, element: &str) -> String {
    let start = urdf.find(&format!("<link name=\"{link}\">")).unwrap();
    let at = start + urdf[start..].find(&format!("<{kind}>")).unwrap();
    format!("{}{element}\n    {}", &urdf[..at], &urdf[at..])
}

/// The bundled LWR with a visual and a collision `mesh` (URDF attributes) on link 6.
pub fn arm_with_mesh(urdf: String, mesh: &str) -> String {
    let geometry = format!("<geometry><mesh {mesh}/></geometry>");
    let urdf = add_to_link(&urdf, "lwr_link_6", "visual", &format!("<visual>{geometry}</visual>"));
    add_to_link(
        &urdf,
        "lwr_link_6",
        "collision",
        &format!("<collision>{geometry}</collision>"),
    )
}

/// The bundled cabinet in `dir/cabinet.urdf` with `edit` applied, and its drawer scene using it.
pub fn cabinet_scene(dir: &Path, name: &str, edit: impl FnOnce(String) -> String) -> PathBuf {
    let urdf = std::fs::read_to_string(root().join("assets/objects/cabinet.urdf")).unwrap();
    std::fs::write(dir.join("cabinet.urdf"), edit(urdf)).unwrap();
    let text = std::fs::read_to_string(scene("cabinet_drawer.toml"))
        .unwrap()
        .replace("../assets/objects/cabinet.urdf", "cabinet.urdf");
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The cabinet with a visual `mesh` (URDF attributes) on the top drawer.
pub fn cabinet_with_mesh(urdf: String, mesh: &str) -> String {
    add_to_link(
        &urdf,
        "drawer_top",
        "visual",
        &format!("<visual><geometry><mesh {mesh}/></geometry></visual>"),
    )
}

/// An ASCII STL of one tetrahedron with corners `p` (a valid mesh for ordinary values).
pub fn tetrahedron_stl(p: [[f64; 3]; 4]) -> String {
    let mut text = String::from("solid t\n");
    for [a, b, c] in [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]] {
        text += "facet normal 0 0 0\nouter loop\n";
        for i in [a, b, c] {
            text += &format!("vertex {:e} {:e} {:e}\n", p[i][0], p[i][1], p[i][2]);
        }
        text += "endloop\nendfacet\n";
    }
    text + "endsolid t\n"
}

/// Corners of a small tetrahedron [m].
pub fn small_corners() -> [[f64; 3]; 4] {
    [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]]
}

/// The bundled `drawer_vertical` scene renamed and cut to 0.05 s, in `dir`.
pub fn tiny_scene(dir: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene("drawer_vertical.toml")).unwrap();
    let text = text
        .replace(
            "name = \"drawer_vertical\"",
            &format!("name = {}", toml::Value::from(name)),
        )
        .replace("duration = 40.0", "duration = 0.05");
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}
