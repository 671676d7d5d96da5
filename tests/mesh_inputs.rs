//! Mesh files as inputs: STL, OBJ and COLLADA files whose counts or headers
//! lie, deep XML, files that are not regular, unknown types and random or
//! hostile bytes are refused with one line naming the file, never an abort or
//! a stall.

mod common;

use common::inputs::{
    QUICK, arm_scene, arm_with_mesh, cabinet_scene, cabinet_with_mesh, limited, refused, s, small_corners,
    tetrahedron_stl,
};

use common::{Lcg, scratch};

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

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
