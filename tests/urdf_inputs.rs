//! Robot and object URDFs as inputs: their numbers keep the scene's ranges,
//! their meshes are inputs no output may replace, package URIs stay inside
//! their package, and every message names the element at fault.

mod common;

use common::inputs::{
    QUICK, add_robot_keys, arm_scene, arm_with_mesh, cabinet_scene, cabinet_with_mesh, drawer_scene, refused, s,
    small_corners, tetrahedron_stl,
};

use common::{Lcg, mechlab_within, root, scratch};

use std::time::{Duration, Instant};

use mechlab::run::{NoObserver, Outcome, run};
use mechlab::scene::{BUNDLED_URDF, Override, Scene};
use mechlab::setup::AnySetup;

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
