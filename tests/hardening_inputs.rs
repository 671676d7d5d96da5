//! Issue 20, the second adversarial pass: object inputs are inputs, mesh files
//! cannot abort or stall a command, URDF numbers keep the scene's ranges, no
//! command deletes what it did not write, and every message names the real
//! reason. The defect each test covers is named in its comment; the two
//! property tests come last.

mod common;

use common::{Lcg, mechlab_within, root, scene, scratch, spawn, wait_within};

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mechlab::run::{NoObserver, Outcome, run};
use mechlab::scene::{BUNDLED_URDF, Override, Scene};
use mechlab::setup::AnySetup;
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// Limit for a command that must not hang; generous for a loaded two-core machine.
const QUICK: Duration = Duration::from_secs(60);

/// Address space a `check` of hostile files may use [KiB]: an allocation sized by a
/// lying count fails (and would abort) well below what a machine may overcommit.
const ADDRESS_SPACE_KIB: u64 = 4 << 20;

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// `mechlab ARGS` with its address space limited: (exit code, stdout, stderr).
fn limited(args: &[&str], limit: Duration) -> (i32, String, String) {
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
fn refused(scene: &Path, key: &str) -> String {
    let (code, stdout, stderr) = limited(&["check", s(scene)], QUICK);
    assert_eq!(code, 2, "{}: {stdout}{stderr}", scene.display());
    let expected = format!("error: {}: {key}: ", scene.display());
    assert!(stderr.starts_with(&expected), "expected `{expected}`, got {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    stderr
}

/// The bundled `drawer_vertical` scene cut to `duration` seconds, in `dir/name`, with `extra` appended.
fn drawer_scene(dir: &Path, name: &str, duration: f64, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene("drawer_vertical.toml"))
        .unwrap()
        .replace("duration = 40.0", &format!("duration = {duration}"));
    let path = dir.join(name);
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

/// Adds `keys` (TOML lines) to the `[robot]` table of the scene file `path`.
fn add_robot_keys(path: &Path, keys: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, text.replace("[robot]\n", &format!("[robot]\n{keys}\n"))).unwrap();
}

/// A copy of the bundled LWR in `dir/arm.urdf` with `edit` applied, and a drawer scene using it.
fn arm_scene(dir: &Path, edit: impl FnOnce(String) -> String) -> PathBuf {
    std::fs::write(dir.join("arm.urdf"), edit(BUNDLED_URDF.to_string())).unwrap();
    let path = drawer_scene(dir, "arm.toml", 40.0, "");
    add_robot_keys(&path, "urdf = \"arm.urdf\"");
    path
}

/// `urdf` with `element` put before the first element of its kind (`<visual>`,
/// `<collision>`) in `link`: URDF wants the elements of one kind together.
fn add_to_link(urdf: &str, link: &str, kind: &str, element: &str) -> String {
    let start = urdf.find(&format!("<link name=\"{link}\">")).unwrap();
    let at = start + urdf[start..].find(&format!("<{kind}>")).unwrap();
    format!("{}{element}\n    {}", &urdf[..at], &urdf[at..])
}

/// The bundled LWR with a visual and a collision `mesh` (URDF attributes) on link 6.
fn arm_with_mesh(urdf: String, mesh: &str) -> String {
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
fn cabinet_scene(dir: &Path, name: &str, edit: impl FnOnce(String) -> String) -> PathBuf {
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
fn cabinet_with_mesh(urdf: String, mesh: &str) -> String {
    add_to_link(
        &urdf,
        "drawer_top",
        "visual",
        &format!("<visual><geometry><mesh {mesh}/></geometry></visual>"),
    )
}

/// The cabinet's top drawer with `from` replaced by `to` in its link or joint.
fn edit_drawer_top(urdf: &str, from: &str, to: &str) -> String {
    let start = urdf
        .find(if from.starts_with("<limit") || from.starts_with("<dynamics") {
            "<joint name=\"drawer_top_joint\""
        } else {
            "<link name=\"drawer_top\">"
        })
        .unwrap();
    let (head, tail) = urdf.split_at(start);
    assert!(tail.contains(from), "{from}");
    format!("{head}{}", tail.replacen(from, to, 1))
}

const DRAWER_MASS: &str = "<mass value=\"3.565\"/>";
const DRAWER_INERTIA: &str =
    "<inertia ixx=\"0.094533\" ixy=\"0\" ixz=\"-0.011222\" iyy=\"0.127\" iyz=\"0\" izz=\"0.15415\"/>";
const DRAWER_LIMIT: &str = "<limit lower=\"0\" upper=\"0.35\" effort=\"100\" velocity=\"1\"/>";
const DRAWER_DYNAMICS: &str = "<dynamics damping=\"2\" friction=\"2\"/>";

/// An ASCII STL of one tetrahedron with corners `p` (a valid mesh for ordinary values).
fn tetrahedron_stl(p: [[f64; 3]; 4]) -> String {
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

/// A binary STL whose header declares `declared` triangles and which holds `triangles`.
fn binary_stl(declared: u32, triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut bytes = vec![0u8; 80];
    bytes.extend(declared.to_le_bytes());
    for t in triangles {
        bytes.extend([0u8; 12]);
        for v in t {
            for x in v {
                bytes.extend(x.to_le_bytes());
            }
        }
        bytes.extend([0u8; 2]);
    }
    bytes
}

/// Four triangles of a tetrahedron of edge 0.05 m.
fn small_tetrahedron() -> Vec<[[f32; 3]; 3]> {
    let p = [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]];
    [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
        .iter()
        .map(|t| t.map(|i| p[i]))
        .collect()
}

/// A COLLADA file of one geometry: `positions` floats declared as `array_count`,
/// a `<triangles count>` of `triangles` with inputs at `offsets` and indices `p`.
fn collada(positions: &str, array_count: u64, triangles: u64, offsets: &[u64], p: &str) -> String {
    let inputs: String = offsets
        .iter()
        .map(|o| format!("<input semantic=\"VERTEX\" source=\"#v\" offset=\"{o}\"/>"))
        .collect();
    format!(
        "<?xml version=\"1.0\"?>\n<COLLADA version=\"1.4.1\">\
         <library_geometries><geometry id=\"g\"><mesh>\
         <source id=\"s\"><float_array id=\"a\" count=\"{array_count}\">{positions}</float_array>\
         <technique_common><accessor source=\"#a\" count=\"{}\" stride=\"3\">\
         <param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" type=\"float\"/>\
         </accessor></technique_common></source>\
         <vertices id=\"v\"><input semantic=\"POSITION\" source=\"#s\"/></vertices>\
         <triangles count=\"{triangles}\">{inputs}<p>{p}</p></triangles>\
         </mesh></geometry></library_geometries>\
         <library_visual_scenes><visual_scene id=\"sc\"><node><instance_geometry url=\"#g\"/></node></visual_scene>\
         </library_visual_scenes><scene><instance_visual_scene url=\"#sc\"/></scene></COLLADA>\n",
        array_count / 3
    )
}

/// Positions and indices of a small tetrahedron in COLLADA text.
const TETRAHEDRON_POSITIONS: &str = "0 0 0 0.05 0 0 0 0.05 0 0 0 0.05";
const TETRAHEDRON_INDICES: &str = "0 2 1 0 1 3 0 3 2 1 2 3";

/// Defect 1: the object's URDF and its mesh files are inputs: no `--trace` or
/// `--record` may replace them, by any path to them.
#[test]
fn object_urdfs_and_their_meshes_are_inputs_no_output_may_replace() {
    let dir = scratch("object-inputs");
    std::fs::write(dir.join("knob.stl"), tetrahedron_stl(small_corners())).unwrap();
    let path = cabinet_scene(&dir, "drawer.toml", |u| cabinet_with_mesh(u, "filename=\"knob.stl\""));
    std::os::unix::fs::symlink(dir.join("cabinet.urdf"), dir.join("link.urdf")).unwrap();
    let before: Vec<Vec<u8>> = ["cabinet.urdf", "knob.stl"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    for (flag, target, key) in [
        ("--trace", "cabinet.urdf", "mechanism.urdf"),
        ("--record", "cabinet.urdf", "mechanism.urdf"),
        ("--trace", "link.urdf", "mechanism.urdf"),
        ("--trace", "knob.stl", "a mesh of mechanism.urdf"),
        ("--record", "knob.stl", "a mesh of mechanism.urdf"),
    ] {
        let output = dir.join(target);
        let (code, stdout, stderr) = mechlab_within(
            &["run", s(&path), flag, s(&output), "--set", "sim.duration=0.01"],
            QUICK,
        );
        assert_eq!(code, 2, "{flag} {target}: {stdout}{stderr}");
        assert!(
            stderr.starts_with(&format!(
                "error: {}: {flag}: is an input of this command ({key} ",
                output.display()
            )),
            "{stderr}"
        );
    }
    let after: Vec<Vec<u8>> = ["cabinet.urdf", "knob.stl"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    assert_eq!(before, after);
    // A robot URDF found through package:// is an input as well.
    std::fs::create_dir_all(dir.join("packages/arm")).unwrap();
    let urdf = dir.join("packages/arm/arm.urdf");
    std::fs::write(&urdf, BUNDLED_URDF).unwrap();
    let robot = drawer_scene(&dir, "package.toml", 0.01, "");
    add_robot_keys(
        &robot,
        "urdf = \"package://arm/arm.urdf\"\npackage_path = [\"packages\"]",
    );
    let (code, stdout, stderr) = mechlab_within(&["run", s(&robot), "--trace", s(&urdf)], QUICK);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        stderr.contains("--trace: is an input of this command (robot.urdf "),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&urdf).unwrap(), BUNDLED_URDF);
}

/// Corners of a small tetrahedron [m].
fn small_corners() -> [[f64; 3]; 4] {
    [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]]
}

/// Defect 2: a COLLADA file whose counts lie (4e9 triangles, a huge input offset,
/// an array far longer than its text) is refused before anything is reserved, in
/// `check`, `run` and a suite's validation, for robot and object meshes alike.
#[test]
fn collada_files_whose_counts_lie_are_refused_without_aborting() {
    let dir = scratch("collada-counts");
    let lies = [
        collada(TETRAHEDRON_POSITIONS, 12, 4_000_000_000, &[0], TETRAHEDRON_INDICES),
        collada(TETRAHEDRON_POSITIONS, 12, 4, &[1_000_000_000], TETRAHEDRON_INDICES),
        collada(TETRAHEDRON_POSITIONS, 4_000_000_000, 4, &[0], TETRAHEDRON_INDICES),
    ];
    for (i, text) in lies.iter().enumerate() {
        let case = dir.join(format!("case{i}"));
        std::fs::create_dir_all(&case).unwrap();
        std::fs::write(case.join("m.dae"), text).unwrap();
        let robot = arm_scene(&case, |u| arm_with_mesh(u, "filename=\"m.dae\""));
        let line = refused(&robot, "robot.urdf");
        assert!(line.contains("m.dae") && line.contains("declares"), "{line}");
        let object = cabinet_scene(&case, "object.toml", |u| cabinet_with_mesh(u, "filename=\"m.dae\""));
        let line = refused(&object, "mechanism.urdf");
        assert!(line.contains("m.dae") && line.contains("declares"), "{line}");
        let (code, _, stderr) = limited(&["run", s(&object)], QUICK);
        assert_eq!(code, 2, "{stderr}");
        let (code, _, stderr) = limited(&["suite", s(&robot), s(&object), "--out", s(&case.join("out"))], QUICK);
        assert_eq!(code, 2, "{stderr}");
        assert!(stderr.contains("declares"), "{stderr}");
    }
    // The same file with true counts is a mesh.
    std::fs::write(
        dir.join("m.dae"),
        collada(TETRAHEDRON_POSITIONS, 12, 4, &[0], TETRAHEDRON_INDICES),
    )
    .unwrap();
    let object = cabinet_scene(&dir, "object.toml", |u| cabinet_with_mesh(u, "filename=\"m.dae\""));
    let (code, stdout, stderr) = limited(&["check", s(&object)], QUICK);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

/// Defect 2 (its class: no input may abort the process): URDF and COLLADA files whose
/// elements nest deeper than the parsers' recursion can go are refused, not a stack overflow.
#[test]
fn deeply_nested_xml_is_refused_without_overflowing_the_stack() {
    let dir = scratch("deep-xml");
    let deep = |outer: &str, inner: &str| {
        let n = 100_000;
        format!(
            "<{outer}>{}{}</{outer}>",
            format!("<{inner}>").repeat(n),
            format!("</{inner}>").repeat(n)
        )
    };
    std::fs::write(
        dir.join("m.dae"),
        format!("<?xml version=\"1.0\"?>{}", deep("COLLADA", "node")),
    )
    .unwrap();
    let robot = arm_scene(&dir, |u| arm_with_mesh(u, "filename=\"m.dae\""));
    assert!(refused(&robot, "robot.urdf").contains("nest 100001 deep"));
    let object = cabinet_scene(&dir, "object.toml", |u| cabinet_with_mesh(u, "filename=\"m.dae\""));
    assert!(refused(&object, "mechanism.urdf").contains("nest 100001 deep"));
    let robot = arm_scene(&dir, |_| deep("robot name=\"x\"", "link"));
    assert!(refused(&robot, "robot.urdf").contains("is not valid URDF: its elements nest"));
    let object = cabinet_scene(&dir, "object.toml", |_| deep("robot name=\"x\"", "a"));
    assert!(refused(&object, "mechanism.urdf").contains("is not valid URDF: its elements nest"));
}

/// Defect 3: an object's masses, inertias, `<limit>` and `<dynamics>` (and a
/// robot link's mass) keep the ranges of the scene keys, refused naming the element.
#[test]
fn urdf_masses_inertias_limits_and_dynamics_keep_the_scene_ranges() {
    let dir = scratch("urdf-ranges");
    for mass in ["1e30", "3e38", "1e39", "1e-30", "1e5"] {
        let path = cabinet_scene(&dir, "mass.toml", |u| {
            edit_drawer_top(&u, DRAWER_MASS, &format!("<mass value=\"{mass}\"/>"))
        });
        let line = refused(&path, "mechanism.urdf");
        assert!(
            line.contains("link 'drawer_top' <inertial> <mass value="),
            "{mass}: {line}"
        );
    }
    let path = cabinet_scene(&dir, "inertia.toml", |u| {
        edit_drawer_top(
            &u,
            DRAWER_INERTIA,
            "<inertia ixx=\"1e-20\" ixy=\"0\" ixz=\"0\" iyy=\"1e-20\" iyz=\"0\" izz=\"1e-20\"/>",
        )
    });
    let line = refused(&path, "mechanism.urdf");
    assert!(
        line.contains("link 'drawer_top' <inertial>") && line.contains("principal moment"),
        "{line}"
    );
    for (from, to, element) in [
        (
            DRAWER_LIMIT,
            "<limit lower=\"0\" upper=\"150\" effort=\"100\" velocity=\"1\"/>",
            "<limit>",
        ),
        (
            DRAWER_DYNAMICS,
            "<dynamics damping=\"2\" friction=\"1e7\"/>",
            "<dynamics>",
        ),
        (
            DRAWER_DYNAMICS,
            "<dynamics damping=\"-1\" friction=\"2\"/>",
            "<dynamics>",
        ),
    ] {
        let path = cabinet_scene(&dir, "joint.toml", |u| edit_drawer_top(&u, from, to));
        let line = refused(&path, "mechanism.urdf");
        assert!(
            line.contains(&format!("joint 'drawer_top_joint' {element}")),
            "{to}: {line}"
        );
    }
    let robot = arm_scene(&dir, |u| {
        u.replacen("<mass value=\"2.7\"/>", "<mass value=\"1e30\"/>", 1)
    });
    let line = refused(&robot, "robot.urdf");
    assert!(line.contains("<inertial> <mass value=\"1e30\">"), "{line}");
}

/// Defect 4: `generate`, `suite` and `sweep --out` replace only a directory whose
/// manifest is theirs and lists everything in it; the rest is refused, named.
#[test]
fn outputs_replace_only_a_directory_their_manifest_accounts_for() {
    let dir = scratch("out-listing");
    let tiny = drawer_scene(&dir, "tiny.toml", 0.05, "");
    let commands: [(&str, Vec<&str>); 3] = [
        ("generate.json", vec!["generate", "--count", "1", "--seed", "1"]),
        ("suite.json", vec!["suite", s(&tiny)]),
        ("sweep.json", vec!["sweep", s(&tiny)]),
    ];
    for (manifest, args) in &commands {
        // A folder that merely holds a file of the manifest's name.
        let out = dir.join(format!("fake-{manifest}"));
        std::fs::create_dir_all(out.join("results")).unwrap();
        std::fs::write(out.join(manifest), "{}").unwrap();
        std::fs::write(out.join("thesis.tex"), "mine").unwrap();
        std::fs::write(out.join("results/table.csv"), "mine").unwrap();
        let mut all = args.clone();
        all.extend(["--out", s(&out)]);
        let (code, stdout, stderr) = mechlab_within(&all, QUICK);
        assert_eq!(code, 2, "{all:?}: {stdout}{stderr}");
        assert!(
            stderr.starts_with(&format!("error: {}: --out: ", out.display())) && stderr.contains("not a manifest"),
            "{stderr}"
        );
        assert_eq!(std::fs::read_to_string(out.join("thesis.tex")).unwrap(), "mine");
        assert_eq!(std::fs::read_to_string(out.join("results/table.csv")).unwrap(), "mine");

        // A genuine earlier output with a file the user added.
        let real = dir.join(format!("real-{manifest}"));
        let mut first = args.clone();
        first.extend(["--out", s(&real)]);
        let (code, stdout, stderr) = mechlab_within(&first, QUICK);
        assert!(code == 0 || code == 1, "{first:?}: {stdout}{stderr}");
        assert!(real.join(manifest).is_file());
        std::fs::write(real.join("notes.txt"), "mine").unwrap();
        let (code, _, stderr) = mechlab_within(&first, QUICK);
        assert_eq!(code, 2, "{stderr}");
        assert!(stderr.contains("notes.txt"), "{stderr}");
        assert_eq!(std::fs::read_to_string(real.join("notes.txt")).unwrap(), "mine");
        // Without it, the earlier output is replaced.
        std::fs::remove_file(real.join("notes.txt")).unwrap();
        let (code, stdout, stderr) = mechlab_within(&first, QUICK);
        assert!(code == 0 || code == 1, "{stdout}{stderr}");
    }
}

/// Defect 5: `<mimic>` chains resolve in linear time (before: 5000 joints took minutes).
#[test]
fn long_mimic_chains_validate_in_linear_time() {
    let dir = scratch("mimic-chain");
    let count = 5000;
    let mut branch = String::new();
    for i in 0..count {
        let parent = if i == 0 {
            "lwr_link_7".to_string()
        } else {
            format!("f{}", i - 1)
        };
        let mimic = if i == 0 {
            String::new()
        } else {
            format!("<mimic joint=\"j{}\" multiplier=\"1\" offset=\"0\"/>", i - 1)
        };
        branch += &format!(
            "<link name=\"f{i}\"/><joint name=\"j{i}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"f{i}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>\
             {mimic}</joint>\n"
        );
    }
    let path = arm_scene(&dir, |u| u.replace("</robot>", &format!("{branch}</robot>")));
    let started = Instant::now();
    let (code, stdout, stderr) = mechlab_within(&["check", s(&path)], QUICK);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let took = started.elapsed();
    assert!(took < Duration::from_secs(15), "{count} mimic joints took {took:?}");
}

/// Defect 6: URDF numbers that overflow (or vanish in) f32 are refused naming the
/// element, mesh vertices checked after scaling.
#[test]
fn urdf_numbers_beyond_f32_are_refused_naming_the_element() {
    let dir = scratch("urdf-f32");
    for (from, to, element) in [
        (
            DRAWER_DYNAMICS,
            "<dynamics damping=\"2\" friction=\"1e39\"/>",
            "joint 'drawer_top_joint' <dynamics>",
        ),
        (
            DRAWER_LIMIT,
            "<limit lower=\"0\" upper=\"0.35\" effort=\"1e39\" velocity=\"1\"/>",
            "<limit>",
        ),
        (
            DRAWER_LIMIT,
            "<limit lower=\"0\" upper=\"1e39\" effort=\"100\" velocity=\"1\"/>",
            "<limit>",
        ),
        (
            DRAWER_INERTIA,
            "<inertia ixx=\"1e30\" ixy=\"0\" ixz=\"0\" iyy=\"1e30\" iyz=\"0\" izz=\"1e30\"/>",
            "link 'drawer_top' <inertial> <inertia>",
        ),
        (
            DRAWER_INERTIA,
            "<inertia ixx=\"1e39\" ixy=\"0\" ixz=\"0\" iyy=\"1e39\" iyz=\"0\" izz=\"1e39\"/>",
            "link 'drawer_top' <inertial> <inertia>",
        ),
    ] {
        let path = cabinet_scene(&dir, "object.toml", |u| edit_drawer_top(&u, from, to));
        let line = refused(&path, "mechanism.urdf");
        assert!(line.contains(element), "{to}: {line}");
    }
    let robot = arm_scene(&dir, |u| {
        u.replace(
            "<limit lower=\"-2.967060\" upper=\"2.967060\" velocity=\"3.560472\" effort=\"100\"/>",
            "<limit lower=\"-2.967060\" upper=\"2.967060\" velocity=\"3.560472\" effort=\"1e39\"/>",
        )
    });
    assert!(refused(&robot, "robot.urdf").contains("<limit>: effort = 1e39"));
    std::fs::write(dir.join("cube.stl"), tetrahedron_stl(small_corners())).unwrap();
    let mut far = small_corners();
    far[3] = [0.0, 0.0, 3e38];
    std::fs::write(dir.join("far.stl"), tetrahedron_stl(far)).unwrap();
    for (mesh, reason) in [
        ("filename=\"cube.stl\" scale=\"1e39 1 1\"", "the factor 1e39"),
        ("filename=\"cube.stl\" scale=\"1e-50 1 1\"", "the factor 1e-50"),
        ("filename=\"cube.stl\" scale=\"1e-30 1e-30 1e-30\"", "spans"),
        ("filename=\"far.stl\" scale=\"10 10 10\"", "has the coordinate 3.0"),
        ("filename=\"cube.stl\" scale=\"1e4 1 1\"", "coordinate 500"),
    ] {
        let robot = arm_scene(&dir, |u| arm_with_mesh(u, mesh));
        let line = refused(&robot, "robot.urdf");
        assert!(line.contains(reason), "{mesh}: {line}");
        let object = cabinet_scene(&dir, "object.toml", |u| cabinet_with_mesh(u, mesh));
        let line = refused(&object, "mechanism.urdf");
        assert!(line.contains(reason), "{mesh}: {line}");
    }
}

/// Defect 7: a second process writing the same `--out` while the first does is
/// refused saying so (before: it replaced the first result or failed as a disk error).
#[test]
fn a_second_writer_of_the_same_out_is_refused() {
    let dir = scratch("two-writers");
    let long = drawer_scene(&dir, "long.toml", 40.0, "");
    let out = dir.join("out");
    let first = spawn(&[
        "sweep",
        s(&long),
        "--over",
        "controller.kappa=1,2,3,4",
        "--jobs",
        "1",
        "--out",
        s(&out),
    ]);
    // Ready: its staging folder exists.
    let started = Instant::now();
    while !std::fs::read_dir(&dir)
        .unwrap()
        .any(|e| e.unwrap().file_name().to_string_lossy().starts_with(".out.partial-"))
    {
        assert!(started.elapsed() < QUICK, "the first sweep never staged its output");
        std::thread::sleep(Duration::from_millis(20));
    }
    let (code, stdout, stderr) = mechlab_within(&["sweep", s(&long), "--out", s(&out)], QUICK);
    let pid = Pid::from_raw(first.id() as i32);
    kill(pid, Signal::SIGTERM).unwrap();
    let first = wait_within(first, QUICK, "the first sweep");
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        stderr.starts_with(&format!(
            "error: {}: --out: another mechlab process is writing it",
            out.display()
        )),
        "{stderr}"
    );
    assert_eq!(
        first.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(!out.exists());
}

/// Defect 8: a mesh path that exists but is not a regular file says what it is.
#[test]
fn mesh_paths_that_are_not_regular_files_say_what_they_are() {
    let dir = scratch("not-files");
    let fifo = dir.join("pipe.stl");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    std::fs::create_dir_all(dir.join("folder.stl")).unwrap();
    std::os::unix::fs::symlink("loop_b.stl", dir.join("loop_a.stl")).unwrap();
    std::os::unix::fs::symlink("loop_a.stl", dir.join("loop_b.stl")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.stl")).unwrap();
    for (file, reason) in [
        ("pipe.stl", "named pipe"),
        ("folder.stl", "directory"),
        ("loop_a.stl", "loop of symbolic links"),
        ("zero.stl", "character device"),
    ] {
        let robot = arm_scene(&dir, |u| arm_with_mesh(u, &format!("filename=\"{file}\"")));
        let line = refused(&robot, "robot.urdf");
        assert!(
            line.contains(reason) && !line.contains("no such file"),
            "{file}: {line}"
        );
        let object = cabinet_scene(&dir, "object.toml", |u| {
            cabinet_with_mesh(u, &format!("filename=\"{file}\""))
        });
        let line = refused(&object, "mechanism.urdf");
        assert!(line.contains(reason), "{file}: {line}");
    }
}

/// Defect 9: a dangling symbolic link among a suite folder's scenes is refused naming it.
#[test]
fn a_dangling_link_in_a_suite_folder_is_refused_naming_it() {
    let dir = scratch("suite-dangling");
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    drawer_scene(&scenes, "a.toml", 0.05, "");
    let link = scenes.join("b.toml");
    std::os::unix::fs::symlink(dir.join("gone.toml"), &link).unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) = mechlab_within(&["suite", s(&scenes), "--out", s(&out)], QUICK);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: file: is a dangling symbolic link", link.display())),
        "{stderr}"
    );
    assert!(!out.exists());
}

/// Defect 10: a binary STL whose header declares more (or fewer) triangles than it holds is refused.
#[test]
fn a_binary_stl_whose_header_lies_is_refused() {
    let dir = scratch("stl-header");
    let tetrahedron = small_tetrahedron();
    for declared in [1000, u32::MAX, 3] {
        std::fs::write(dir.join("m.stl"), binary_stl(declared, &tetrahedron)).unwrap();
        let robot = arm_scene(&dir, |u| arm_with_mesh(u, "filename=\"m.stl\""));
        let line = refused(&robot, "robot.urdf");
        assert!(line.contains(&format!("declares {declared} triangles")), "{line}");
    }
    std::fs::write(dir.join("m.stl"), binary_stl(4, &tetrahedron)).unwrap();
    let object = cabinet_scene(&dir, "object.toml", |u| cabinet_with_mesh(u, "filename=\"m.stl\""));
    let (code, stdout, stderr) = limited(&["check", s(&object)], QUICK);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

/// Defect 11: a mesh of a type mechlab does not read is named, not a `{path:?}` placeholder.
#[test]
fn meshes_of_unknown_type_are_named() {
    let dir = scratch("mesh-type");
    std::fs::write(dir.join("noext"), tetrahedron_stl(small_corners())).unwrap();
    std::fs::write(dir.join("m.ply"), "ply\n").unwrap();
    for (file, reason) in [
        ("noext", "has no extension"),
        ("m.ply", "unsupported file type '.ply'"),
        ("/proc/self/maps", "has no extension"),
    ] {
        let robot = arm_scene(&dir, |u| arm_with_mesh(u, &format!("filename=\"{file}\"")));
        let line = refused(&robot, "robot.urdf");
        assert!(line.contains(reason) && !line.contains("{path"), "{file}: {line}");
    }
}

/// Whether `text` holds a run of at least 17 digits (a number printed without exponent).
fn has_long_number(text: &str) -> bool {
    text.split(|c: char| !c.is_ascii_digit()).any(|run| run.len() >= 17)
}

/// Defect 12: huge and tiny numbers in messages are in exponent form, and no `-0.0`.
#[test]
fn huge_and_tiny_numbers_print_in_exponent_form() {
    let dir = scratch("exponents");
    let far = arm_scene(&dir, |u| {
        u.replacen(
            "<origin xyz=\"0 0 0.2\" rpy=\"0 0 0\"/>",
            "<origin xyz=\"0 0 1e39\" rpy=\"0 0 0\"/>",
            1,
        )
    });
    let line = refused(&far, "robot.urdf");
    assert!(line.contains("1e39") && !has_long_number(&line), "{line}");
    let slow = arm_scene(&dir, |u| u.replacen("velocity=\"3.560472\"", "velocity=\"1e-300\"", 1));
    let (code, stdout, stderr) = mechlab_within(&["run", s(&slow), "--set", "sim.duration=0.5"], QUICK);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(stderr.contains("1e-300") && !stderr.contains("-0.0"), "{stderr}");
}

/// Defect 13: `package://` names one folder and stays inside it.
#[test]
fn package_uris_stay_inside_their_package() {
    let dir = scratch("package-escape");
    let packages = dir.join("packages");
    std::fs::create_dir_all(packages.join("pkg/meshes")).unwrap();
    std::fs::write(packages.join("pkg/meshes/m.stl"), tetrahedron_stl(small_corners())).unwrap();
    std::fs::write(dir.join("outside.stl"), tetrahedron_stl(small_corners())).unwrap();
    for (uri, reason) in [
        ("package://../outside.stl", "must be the name of a folder"),
        ("package://pkg/../../outside.stl", "leads out of the package folder"),
        (
            "package://pkg/meshes/../../../outside.stl",
            "leads out of the package folder",
        ),
    ] {
        let robot = arm_scene(&dir, |u| arm_with_mesh(u, &format!("filename=\"{uri}\"")));
        add_robot_keys(&robot, "package_path = [\"packages/pkg\"]");
        let line = refused(&robot, "robot.urdf");
        assert!(line.contains(reason), "{uri}: {line}");
    }
    // Inside the package `..` is fine.
    let robot = arm_scene(&dir, |u| {
        arm_with_mesh(
            u,
            "filename=\"package://pkg/meshes/../meshes/m.stl\" scale=\"0.5 0.5 0.5\"",
        )
    });
    add_robot_keys(&robot, "package_path = [\"packages\"]");
    let (code, stdout, stderr) = mechlab_within(&["check", s(&robot)], QUICK);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

/// Defect 14: the staging folder of a killed `generate` is removed by the next one.
#[test]
fn a_killed_generate_leaves_nothing_for_the_next() {
    let dir = scratch("generate-killed");
    let out = dir.join("gen");
    let mut child = spawn(&["generate", "--count", "100000", "--seed", "3", "--out", s(&out)]);
    let started = Instant::now();
    let staged = || {
        std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(".gen."))
            .count()
    };
    while staged() == 0 {
        assert!(started.elapsed() < QUICK, "generate never staged its output");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    // Ready: the process has died (a zombie not yet reaped, as under a shell that has not waited).
    let stat = format!("/proc/{}/stat", child.id());
    while !std::fs::read_to_string(&stat)
        .is_ok_and(|t| t.rsplit(')').next().is_some_and(|r| r.trim_start().starts_with('Z')))
    {
        assert!(started.elapsed() < QUICK, "the killed generate never died");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(staged(), 1);
    let (code, stdout, stderr) = mechlab_within(&["generate", "--count", "2", "--seed", "3", "--out", s(&out)], QUICK);
    child.wait().unwrap();
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(staged(), 0, "the killed generate's staging is left");
    assert!(out.join("generate.json").is_file());
}

/// Defect 15: integers are read as integers: 2^53 + 1 is not rounded to 2^53.
#[test]
fn integer_keys_are_read_exactly() {
    let dir = scratch("integer-seed");
    let exact = drawer_scene(&dir, "exact.toml", 0.05, "[sensing]\nseed = 9007199254740992\n");
    assert_eq!(Scene::load(&exact, &[]).unwrap().sensing.seed, 1 << 53);
    let beyond = drawer_scene(&dir, "beyond.toml", 0.05, "[sensing]\nseed = 9007199254740993\n");
    let error = Scene::load(&beyond, &[]).unwrap_err();
    assert_eq!(error.key, "sensing.seed");
    assert!(error.reason.contains("not 9007199254740993"), "{}", error.reason);
}

/// A sweep of two tiny runs in `dir/name`.
fn tiny_sweep(dir: &Path, name: &str) -> PathBuf {
    let tiny = drawer_scene(dir, &format!("{name}.toml"), 0.05, "");
    let out = dir.join(name);
    let (code, stdout, stderr) = mechlab_within(
        &[
            "sweep",
            s(&tiny),
            "--over",
            "controller.strategy=hierarchical,conflicting",
            "--out",
            s(&out),
        ],
        QUICK,
    );
    assert!(code == 0 || code == 1, "{stdout}{stderr}");
    out
}

/// Defect 2's class (no input may exhaust memory or stall a command): files of a
/// study directory replaced by a device are refused, not read without end.
#[test]
fn study_files_that_are_devices_are_refused_not_read_without_end() {
    let dir = scratch("study-devices");
    for (i, file) in ["sweep.json", "results.csv", "series/0.csv"].iter().enumerate() {
        let sweep = tiny_sweep(&dir, &format!("s{i}"));
        let path = sweep.join(file);
        std::fs::remove_file(&path).unwrap();
        std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
        let (code, _, stderr) = limited(&["report", s(&sweep)], QUICK);
        assert_eq!(code, 2, "{file}: {stderr}");
        assert!(stderr.contains("is a character device"), "{file}: {stderr}");
    }
}

/// Defect 16: `report` refuses a repeated ablation label, an `--out` that is another
/// study, and a suite directory as an ablation, saying so.
#[test]
fn report_refuses_repeated_labels_other_studies_and_suites() {
    let dir = scratch("report-inputs");
    let sweep = tiny_sweep(&dir, "a");
    let other = tiny_sweep(&dir, "b");
    let ablation = format!("off={}", s(&other));
    let (code, _, stderr) = mechlab_within(
        &["report", s(&sweep), "--ablation", &ablation, "--ablation", &ablation],
        QUICK,
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--ablation: the label \"off\" is given more than once"),
        "{stderr}"
    );
    let (code, _, stderr) = mechlab_within(&["report", s(&sweep), "--out", s(&other)], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: --out: holds another study", other.display())),
        "{stderr}"
    );
    assert!(!other.join("report.md").exists());
    let tiny = drawer_scene(&dir, "suite.toml", 0.05, "");
    let suite = dir.join("suite");
    let (code, _, stderr) = mechlab_within(&["suite", s(&tiny), "--out", s(&suite)], QUICK);
    assert!(code == 0 || code == 1, "{stderr}");
    // A suite is reported on, but an ablation of the paper's sweep must be a sweep.
    let (code, _, stderr) = mechlab_within(&["report", s(&suite)], QUICK);
    assert_eq!(code, 0, "{stderr}");
    let ablation = format!("suite={}", s(&suite));
    let (code, _, stderr) = mechlab_within(&["report", s(&sweep), "--ablation", &ablation], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("is a directory written by `mechlab suite`"), "{stderr}");
}

/// Defect 17: `merge --out` inside (or around) an input shard is refused.
#[test]
fn merge_refuses_an_out_inside_or_around_a_shard() {
    let dir = scratch("merge-inside");
    let tiny = drawer_scene(&dir, "tiny.toml", 0.05, "");
    let twin = drawer_scene(&dir, "twin.toml", 0.05, "");
    let shards: Vec<PathBuf> = (0..2).map(|k| dir.join(format!("su{k}"))).collect();
    for (k, shard) in shards.iter().enumerate() {
        let spec = format!("{k}/2");
        let (code, _, stderr) = mechlab_within(
            &["suite", s(&tiny), s(&twin), "--shard", &spec, "--out", s(shard)],
            QUICK,
        );
        assert!(code == 0 || code == 1, "{stderr}");
    }
    for out in [shards[0].join("inner"), dir.clone()] {
        let (code, _, stderr) = mechlab_within(&["merge", s(&shards[0]), s(&shards[1]), "--out", s(&out)], QUICK);
        assert_eq!(code, 2, "{stderr}");
        assert!(
            stderr.starts_with(&format!("error: {}: --out: ", out.display())) && stderr.contains("the input shard"),
            "{stderr}"
        );
    }
    assert!(!shards[0].join("inner").exists());
}

/// Defect 18: `robot.urdf` follows the rule meshes follow: package://, file:// and plain paths.
#[test]
fn robot_urdf_uris_follow_the_rule_meshes_follow() {
    let dir = scratch("urdf-uri");
    let web = drawer_scene(&dir, "web.toml", 0.05, "");
    add_robot_keys(&web, "urdf = \"http://x/y.urdf\"");
    let line = refused(&web, "robot.urdf");
    assert!(
        line.contains("only package://, file:// and plain paths are supported"),
        "{line}"
    );
    let object = cabinet_scene(&dir, "object.toml", |u| u);
    let text = std::fs::read_to_string(&object)
        .unwrap()
        .replace("urdf = \"cabinet.urdf\"", "urdf = \"ftp://x/cabinet.urdf\"");
    std::fs::write(&object, text).unwrap();
    let line = refused(&object, "mechanism.urdf");
    assert!(
        line.contains("only package://, file:// and plain paths are supported"),
        "{line}"
    );
    // file:// names an absolute path.
    std::fs::write(dir.join("arm.urdf"), BUNDLED_URDF).unwrap();
    let absolute = drawer_scene(&dir, "absolute.toml", 0.05, "");
    add_robot_keys(
        &absolute,
        &format!("urdf = \"file://{}\"", dir.join("arm.urdf").display()),
    );
    let (code, stdout, stderr) = mechlab_within(&["check", s(&absolute)], QUICK);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

/// Defect 19: a revolute joint of the arm without `<limit>` says that it is missing.
#[test]
fn a_revolute_joint_without_limit_says_it_is_missing() {
    let dir = scratch("no-limit");
    let path = arm_scene(&dir, |u| {
        u.replace(
            "<limit lower=\"-2.967060\" upper=\"2.967060\" velocity=\"3.560472\" effort=\"100\"/>",
            "",
        )
    });
    let line = refused(&path, "robot.urdf");
    assert!(
        line.contains("joint 'lwr_a4': has no <limit lower=... upper=...>"),
        "{line}"
    );
}

/// Defect 20: an error in `suite --shard` names the command line, not a scene.
#[test]
fn suite_shard_errors_name_the_command_line() {
    let dir = scratch("suite-shard");
    let tiny = drawer_scene(&dir, "tiny.toml", 0.05, "");
    for spec in ["1/2", "x/y", "2/1"] {
        let (code, _, stderr) =
            mechlab_within(&["suite", s(&tiny), "--shard", spec, "--out", s(&dir.join("o"))], QUICK);
        assert_eq!(code, 2, "{stderr}");
        assert!(stderr.starts_with("error: command line: --shard: "), "{spec}: {stderr}");
    }
}

/// Defect 21: a tool point on a finger (a chain through a prismatic joint) is an error on `robot.tcp_link`.
#[test]
fn a_finger_tool_point_is_an_error_on_tcp_link() {
    let path = root().join("tests/descriptions/finger_drawer.toml");
    for link in ["finger_left", "finger_right"] {
        let overrides = [Override::parse(&format!("robot.tcp_link={link}")).unwrap()];
        let error = AnySetup::new(Scene::load(&path, &overrides).unwrap()).unwrap_err();
        assert_eq!(error.key, "robot.tcp_link", "{link}: {}", error.reason);
        assert!(error.reason.contains(&format!("to '{link}'")), "{}", error.reason);
    }
}

/// A random mesh file's name and bytes: STL (text and binary), OBJ or COLLADA, ordinary
/// or hostile (lying counts, truncation, NaN, infinities, huge and tiny values).
fn random_mesh(rng: &mut Lcg, case: usize) -> (String, Vec<u8>) {
    const VALUES: [&str; 10] = [
        "0.05", "-0.03", "0.0", "nan", "inf", "-inf", "3e38", "1e-40", "1e30", "0.02",
    ];
    // Half the files are honest: their values ordinary, their counts true, complete.
    let hostile = rng.uniform() < 0.5;
    let value = |rng: &mut Lcg| -> String {
        if !hostile || rng.uniform() < 0.8 {
            format!("{:.4}", 0.05 * rng.symmetric())
        } else {
            VALUES[(rng.uniform() * VALUES.len() as f64) as usize].to_string()
        }
    };
    let truncate = |rng: &mut Lcg, mut bytes: Vec<u8>| {
        if hostile && rng.uniform() < 0.3 {
            bytes.truncate((rng.uniform() * bytes.len() as f64) as usize);
        }
        bytes
    };
    match case % 4 {
        0 => {
            let mut text = String::from("solid r\n");
            for _ in 0..1 + (rng.uniform() * 6.0) as usize {
                text += "facet normal 0 0 1\nouter loop\n";
                for _ in 0..3 {
                    text += &format!("vertex {} {} {}\n", value(rng), value(rng), value(rng));
                }
                text += "endloop\nendfacet\n";
            }
            text += "endsolid r\n";
            ("r.stl".into(), truncate(rng, text.into_bytes()))
        }
        1 => {
            let held = 1 + (rng.uniform() * 6.0) as usize;
            let declared = match (rng.uniform() * if hostile { 4.0 } else { 1.0 }) as u32 {
                0 => held as u32,
                1 => held as u32 + 1,
                2 => u32::MAX,
                _ => (rng.uniform() * 1e9) as u32,
            };
            let triangles: Vec<[[f32; 3]; 3]> = (0..held)
                .map(|_| [0; 3].map(|_| [0; 3].map(|_| value(rng).parse::<f32>().unwrap_or(0.0))))
                .collect();
            ("r.stl".into(), truncate(rng, binary_stl(declared, &triangles)))
        }
        2 => {
            let mut text = String::new();
            let vertices = 3 + (rng.uniform() * 5.0) as usize;
            for _ in 0..vertices {
                text += &format!("v {} {} {}\n", value(rng), value(rng), value(rng));
            }
            for _ in 0..1 + (rng.uniform() * 4.0) as usize {
                let mut index = || {
                    let draw = if hostile { (rng.uniform() * 8.0) as u32 } else { 3 };
                    match draw {
                        0 => "0".to_string(),
                        1 => "-1".to_string(),
                        2 => "4000000000".to_string(),
                        _ => (1 + (rng.uniform() * vertices as f64) as usize).to_string(),
                    }
                };
                text += &format!("f {} {} {}\n", index(), index(), index());
            }
            ("r.obj".into(), truncate(rng, text.into_bytes()))
        }
        _ => {
            let positions: Vec<String> = (0..12).map(|_| value(rng)).collect();
            let lie = |rng: &mut Lcg, honest: u64| match (rng.uniform() * 5.0) as u32 {
                0 if hostile => 4_000_000_000,
                1 if hostile => honest + 1,
                2 if hostile => 0,
                _ => honest,
            };
            let offsets: Vec<u64> = if hostile && rng.uniform() < 0.3 {
                vec![0, 3_000_000_000]
            } else {
                vec![0]
            };
            let array = lie(rng, 12);
            let triangles = lie(rng, 4);
            let text = collada(&positions.join(" "), array, triangles, &offsets, TETRAHEDRON_INDICES);
            ("r.dae".into(), truncate(rng, text.into_bytes()))
        }
    }
}

/// Property: random and hostile mesh files, at random scales, through a robot and an
/// object URDF: `check` exits 0 or 2 (one line per scene, naming the scene and its
/// URDF key) within a bounded time and address space, never aborts.
#[test]
fn random_and_hostile_meshes_through_check_exit_0_or_2_with_one_line() {
    const CASES: usize = 32;
    const SCALES: [&str; 8] = [
        "1 1 1",
        "0.5 0.5 0.5",
        "-1 2 1",
        "1e-50 1 1",
        "1e39 1 1",
        "1e-30 1e-30 1e-30",
        "10 10 10",
        "0 1 1",
    ];
    let dir = scratch("mesh-property");
    let mut rng = Lcg(20);
    let mut scenes: Vec<(PathBuf, &str)> = Vec::new();
    for case in 0..CASES {
        let folder = dir.join(format!("case{case}"));
        std::fs::create_dir_all(&folder).unwrap();
        let (name, bytes) = random_mesh(&mut rng, case);
        std::fs::write(folder.join(&name), bytes).unwrap();
        // The first three scales are ordinary, drawn half the time.
        let scale = if rng.uniform() < 0.5 {
            SCALES[(rng.uniform() * 3.0) as usize]
        } else {
            SCALES[(rng.uniform() * SCALES.len() as f64) as usize]
        };
        let mesh = format!("filename=\"{name}\" scale=\"{scale}\"");
        scenes.push((arm_scene(&folder, |u| arm_with_mesh(u, &mesh)), "robot.urdf"));
        scenes.push((
            cabinet_scene(&folder, "object.toml", |u| cabinet_with_mesh(u, &mesh)),
            "mechanism.urdf",
        ));
    }
    let mut args = vec!["check"];
    args.extend(scenes.iter().map(|(p, _)| s(p)));
    let started = Instant::now();
    let (code, stdout, stderr) = limited(&args, Duration::from_secs(120));
    let took = started.elapsed();
    assert!(code == 0 || code == 2, "exit {code}: {stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error: ")).collect();
    let oks = stdout.lines().filter(|l| l.starts_with("ok: ")).count();
    assert_eq!(oks + errors.len(), scenes.len(), "{stdout}{stderr}");
    assert_eq!(code == 2, !errors.is_empty());
    for line in &errors {
        let (scene, key) = scenes
            .iter()
            .find(|(p, _)| line.starts_with(&format!("error: {}: ", p.display())))
            .unwrap_or_else(|| panic!("a line naming no scene: {line}"));
        // A problem of the mesh file is one of the URDF naming it.
        if ["r.stl", "r.obj", "r.dae", "scale"].iter().any(|m| line.contains(m)) {
            assert!(
                line.starts_with(&format!("error: {}: {key}: ", scene.display())),
                "{line}"
            );
        }
    }
    let errors = errors.len();
    eprintln!(
        "{} scenes ({CASES} mesh files), {oks} valid, {errors} refused, in {took:?}",
        scenes.len()
    );
    assert!(took < Duration::from_secs(60), "{took:?}");
}

/// Property: object URDFs with extreme masses, inertias, limits and dynamics are
/// refused naming the element, or open without diverging; a heavier drawer never
/// opens sooner than a lighter one at the same pull.
#[test]
fn extreme_object_urdfs_are_refused_naming_the_element_or_open_consistently() {
    // Each list: the ordinary values first (`ORDINARY` of them), then the extreme ones.
    const MASSES: [&str; 8] = ["0.5", "3.565", "20", "1e-30", "0.001", "1e4", "1e30", "1e39"];
    const MOMENTS: [&str; 6] = ["0.05", "0.002", "1e-20", "10", "1e30", "1e39"];
    const UPPERS: [&str; 5] = ["0.35", "0.1", "150", "1e39", "-0.2"];
    const FRICTIONS: [&str; 6] = ["0", "2", "20", "1e7", "1e39", "-1"];
    const ORDINARY: usize = 2;
    let dir = scratch("object-property");
    let mut rng = Lcg(7);
    // An ordinary value two times in three, else any.
    let mut pick = |options: &[&'static str]| {
        let among = if rng.uniform() < 0.67 { ORDINARY } else { options.len() };
        options[(rng.uniform() * among as f64) as usize]
    };
    let elements = [
        "<mass",
        "<inertia",
        "<inertial>",
        "<limit",
        "<dynamics",
        "<joint name=\"drawer_top_joint\">",
    ];
    const CASES: usize = 24;
    let (mut refused_count, mut compared, mut both_opened) = (0, 0, 0);
    let started = Instant::now();
    for case in 0..CASES {
        let mass = pick(&MASSES);
        let moment = pick(&MOMENTS);
        let upper = pick(&UPPERS);
        let friction = pick(&FRICTIONS);
        let damping = pick(&FRICTIONS);
        let variant = |mass: &str| {
            let folder = dir.join(format!("case{case}-{mass}"));
            std::fs::create_dir_all(&folder).unwrap();
            cabinet_scene(&folder, "drawer.toml", |u| {
                let u = edit_drawer_top(&u, DRAWER_MASS, &format!("<mass value=\"{mass}\"/>"));
                let u = edit_drawer_top(
                    &u,
                    DRAWER_INERTIA,
                    &format!(
                        "<inertia ixx=\"{moment}\" ixy=\"0\" ixz=\"0\" iyy=\"{moment}\" iyz=\"0\" izz=\"{moment}\"/>"
                    ),
                );
                let u = edit_drawer_top(
                    &u,
                    DRAWER_LIMIT,
                    &format!("<limit lower=\"0\" upper=\"{upper}\" effort=\"100\" velocity=\"1\"/>"),
                );
                edit_drawer_top(
                    &u,
                    DRAWER_DYNAMICS,
                    &format!("<dynamics damping=\"{damping}\" friction=\"{friction}\"/>"),
                )
            })
        };
        // A short pull to a small opening.
        let overrides: Vec<Override> = ["sim.duration=3.0", "stop.opening=0.01", "controller.kappa=20"]
            .iter()
            .map(|o| Override::parse(o).unwrap())
            .collect();
        let prepared = |mass: &str| Scene::load(&variant(mass), &overrides).and_then(AnySetup::new);
        let setup = match prepared(mass) {
            Err(e) => {
                assert!(
                    ["mechanism.urdf", "mechanism.joint"].contains(&e.key.as_str()),
                    "{mass} {moment} {upper} {friction} {damping}: {e}"
                );
                assert!(elements.iter().any(|el| e.reason.contains(el)), "names no element: {e}");
                assert!(!e.to_string().contains('\n'), "{e}");
                refused_count += 1;
                continue;
            }
            Ok(setup) => setup,
        };
        let heavier: f64 = mass.parse::<f64>().unwrap() * 8.0;
        let Ok(heavy) = prepared(&heavier.to_string()) else {
            continue;
        };
        let [light, heavy] =
            [&setup, &heavy].map(|setup| mechlab::with_setup!(setup, s => run(s, &mut NoObserver, None).unwrap()));
        for summary in [&light, &heavy] {
            assert_ne!(summary.outcome, Outcome::Diverged, "{mass} {moment}: {summary:?}");
            assert!(summary.peak_force_measured.is_finite(), "{summary:?}");
        }
        if heavy.outcome == Outcome::Opened {
            assert_eq!(
                light.outcome,
                Outcome::Opened,
                "the heavier drawer opened, the lighter not: {light:?}"
            );
            let (t_light, t_heavy) = (light.time_to_open.unwrap(), heavy.time_to_open.unwrap());
            assert!(
                t_heavy >= t_light - 0.002,
                "{mass} kg opened in {t_light} s, {heavier} kg in {t_heavy} s"
            );
            both_opened += 1;
        }
        compared += 1;
    }
    eprintln!(
        "{CASES} object URDFs: {refused_count} refused, {compared} compared with a drawer 8 times heavier \
         ({both_opened} pairs both opened), in {:?}",
        started.elapsed()
    );
    assert!(
        refused_count > 0 && both_opened > 0,
        "{refused_count} refused, {both_opened} pairs both opened"
    );
}
