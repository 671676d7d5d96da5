//! Mechanisms from articulated-object URDFs: the bundled cabinet's drawer and door
//! open, the moving subtree's mass properties, range, axis, friction and damping come
//! from the URDF (scene keys override), the recording draws the object's links, and
//! every error names its key and the URDF element.

mod common;

use common::oracle::combined;
use common::{chunks_of, decode_file, mechlab, recording_chunks, root, scratch, setup};

use std::path::{Path, PathBuf};

use mechlab::robot::JointVector;
use mechlab::run::{NoObserver, Outcome, run};
use mechlab::scene::{MechanismKind, Override, Scene};
use mechlab::sim::World;
use nalgebra::{Matrix3, Vector3};

/// A scene whose `[mechanism]` table holds `mechanism`.
fn object_scene(test: &str, mechanism: &str) -> PathBuf {
    let path = scratch(test).join("scene.toml");
    let text = format!(
        "name = \"{test}\"\n[sim]\nduration = 1.0\n[robot]\ninitial_q = [0.0, 0.3, 0.0, -1.6, 0.0, -0.3, 0.0]\n\
         stiffness = 50.0\n[mechanism]\n{mechanism}\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// A scene opening `joint` of tests/objects/test_object.urdf, with more `[mechanism]` keys.
fn test_object_scene(test: &str, joint: &str, keys: &str) -> PathBuf {
    let urdf = root().join("tests/objects/test_object.urdf");
    object_scene(
        test,
        &format!("urdf = \"{}\"\njoint = \"{joint}\"\n{keys}", urdf.display()),
    )
}

fn load(path: &Path, sets: &[&str]) -> Scene {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    Scene::load(path, &overrides).unwrap()
}

#[test]
fn the_moving_subtree_combines_fixed_and_held_links_as_computed_by_hand() {
    let path = test_object_scene(
        "subtree",
        "slide",
        "base_position = [1.0, 0.0, 0.0]\nhandle_link = \"knob\"\nhandle = [0.0, 0.05, 0.0]",
    );
    let m = load(&path, &[]).mechanism;
    // The drawer's frame is at (1.5, 0, 0.4); the knob is turned 90 degrees about z, so
    // its x and y moments swap; the flap is held at its lower limit, 0.2 rad about y.
    let (s, c) = (0.2f64.sin(), 0.2f64.cos());
    let parts = [
        (
            2.0,
            Vector3::new(1.6, 0.0, 0.4),
            Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.04)),
        ),
        (
            1.0,
            Vector3::new(1.7, 0.0, 0.5),
            Matrix3::from_diagonal(&Vector3::new(0.002, 0.001, 0.0025)),
        ),
        (
            0.5,
            Vector3::new(1.5 - 0.1 * s, 0.0, 0.3 - 0.1 * c),
            Matrix3::identity() * 0.001,
        ),
    ];
    let (mass, com, inertia) = combined(&parts);
    assert!(
        (m.mass - 3.5).abs() < 1e-12 && (m.mass - mass).abs() < 1e-12,
        "mass {}",
        m.mass
    );
    assert!((m.com - com).norm() < 1e-12, "com {:?} vs {com:?}", m.com);
    assert!(
        (m.inertia_tensor - inertia).amax() < 1e-12,
        "{:?} vs {inertia:?}",
        m.inertia_tensor
    );
    assert!(inertia[(0, 2)].abs() > 1e-4, "the case has a product of inertia");
    // The knob's frame is turned: its y axis is the world's -x.
    assert!(
        (m.handle - Vector3::new(1.65, 0.0, 0.5)).norm() < 1e-12,
        "{:?}",
        m.handle
    );
    assert_eq!(m.kind, MechanismKind::Prismatic);
    assert!((m.axis.into_inner() - Vector3::x()).norm() < 1e-12);
    assert_eq!(m.range, [-0.1, 0.3]);
    assert_eq!((m.friction, m.damping, m.spring), (1.5, 3.0, 0.0));
    let moving: Vec<&str> = m.links.iter().filter(|l| l.moving).map(|l| l.name.as_str()).collect();
    assert_eq!(moving, ["drawer", "knob", "flap"]);
}

#[test]
fn scene_keys_override_range_friction_and_damping_and_add_spring_and_latch() {
    let path = test_object_scene("overrides", "slide", "handle_link = \"knob\"\nhandle = [0.0, 0.0, 0.0]");
    let m = load(
        &path,
        &[
            "mechanism.range=[0.0, 0.2]",
            "mechanism.friction=4",
            "mechanism.damping=0",
            "mechanism.spring=7",
            "mechanism.latch.release=2",
            "mechanism.latch.engage=0.01",
        ],
    )
    .mechanism;
    assert_eq!(m.range, [0.0, 0.2]);
    assert_eq!((m.friction, m.damping, m.spring), (4.0, 0.0, 7.0));
    assert_eq!(m.latch.map(|l| (l.release, l.engage)), Some((2.0, 0.01)));
}

#[test]
fn a_door_with_negative_limits_is_flipped_to_open_positive() {
    let path = test_object_scene(
        "flipped",
        "door_joint",
        "base_rpy = [0.0, 0.0, 1.5707963267948966]\nhandle = [0.0, 0.35, 0.0]",
    );
    let m = load(&path, &[]).mechanism;
    assert!((m.axis.into_inner() + Vector3::z()).norm() < 1e-12, "axis {:?}", m.axis);
    assert_eq!(m.range, [0.0, 1.2]);
    let MechanismKind::Revolute { hinge } = m.kind else {
        panic!("{:?}", m.kind)
    };
    // Turned 90 degrees about z, the URDF's (0.5, -0.3, 0.4) lies at (0.3, 0.5, 0.4).
    assert!((hinge - Vector3::new(0.3, 0.5, 0.4)).norm() < 1e-12, "{hinge:?}");
    assert!((m.handle_radius() - 0.35).abs() < 1e-12);
    // Opening moves the handle the way the URDF's negative angles do: out of the front.
    let lever = m.handle - hinge;
    let urdf_opening = Vector3::z().cross(&lever) * -1.0;
    assert!((m.tangent_at(0.0).into_inner() - urdf_opening.normalize()).norm() < 1e-12);
    // The door's 3 kg at 0.2 m from the hinge: about the hinge 0.04 + 3 * 0.2^2.
    assert!((m.inertia - (0.04 + 3.0 * 0.04)).abs() < 1e-12, "{}", m.inertia);
}

#[test]
fn the_simulated_part_swings_with_the_urdf_inertia_about_a_tilted_hinge() {
    // Pitched 90 degrees the door's hinge lies horizontal, turned 30 degrees about z it is
    // no world axis, so the world inertia tensor is full; its centre of mass lies 0.2 m
    // beside the hinge, level with it. Gravity starts it at m g 0.2 / (I_zz + m 0.2^2).
    let path = test_object_scene(
        "swing",
        "door_joint",
        "base_rpy = [0.0, 1.5707963267948966, 0.5235987755982988]\nhandle = [0.0, 0.35, 0.0]",
    );
    let m = load(&path, &[]).mechanism;
    assert!(m.inertia_tensor[(0, 1)].abs() > 1e-3, "{:?}", m.inertia_tensor);
    let mut s = setup("cabinet_door.toml", &[]);
    s.scene.mechanism = m;
    let mut world = World::new(&s);
    world.release_grasp();
    let steps = 10;
    for _ in 0..steps {
        world.step(&JointVector::zeros());
    }
    let t = steps as f64 * s.scene.sim.dt;
    let acceleration = world.mechanism_state().velocity / t;
    let expected = 3.0 * 9.81 * 0.2 / (0.04 + 3.0 * 0.2 * 0.2);
    assert!(
        (acceleration / expected - 1.0).abs() < 0.01,
        "{acceleration} rad/s^2, expected {expected}"
    );
}

#[test]
fn a_continuous_joint_opens_over_the_range_the_scene_gives() {
    let path = test_object_scene(
        "continuous",
        "wheel_joint",
        "handle = [0.0, 0.1, 0.0]\nrange = [0.0, 3.0]",
    );
    let m = load(&path, &[]).mechanism;
    assert!(matches!(m.kind, MechanismKind::Revolute { .. }));
    assert_eq!(m.range, [0.0, 3.0]);
    assert!((m.axis.into_inner() - Vector3::x()).norm() < 1e-12);
}

#[test]
fn v1_mechanisms_keep_their_mass_model() {
    let drawer = setup("drawer.toml", &[]).scene.mechanism;
    assert_eq!(drawer.com, drawer.handle);
    assert_eq!(drawer.inertia_tensor, Matrix3::identity() * (drawer.mass * 0.01));
    // Its frame: the carcass and the moving part, boxes that collide but weigh nothing.
    let names: Vec<&str> = drawer.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["frame", "part"]);
    assert!(
        setup("drawer.toml", &["mechanism.frame=false"])
            .scene
            .mechanism
            .links
            .is_empty()
    );
    let door = setup("door.toml", &[]).scene.mechanism;
    // The door's 4 kg halfway to the handle 0.5 m from the hinge, m r^2 / 3 about the hinge.
    assert!(
        (door.com - Vector3::new(0.85, -0.25, 0.6)).norm() < 1e-12,
        "{:?}",
        door.com
    );
    let about_com = 4.0 * 0.25 / 3.0 - 4.0 * 0.0625;
    assert!((door.inertia_tensor - Matrix3::identity() * about_com).amax() < 1e-12);
}

#[test]
fn the_cabinet_drawer_and_door_open() {
    for name in ["cabinet_drawer.toml", "cabinet_door.toml"] {
        let s = setup(name, &[]);
        assert!(!s.scene.mechanism.links.is_empty(), "{name}: not from URDF");
        let summary = run(&s, &mut NoObserver, None).unwrap();
        assert_eq!(summary.outcome, Outcome::Opened, "{name}: {summary:?}");
        // Peaks of 2.2 and 2.9 N, RMS f_perp of 0.54 and 0.87 N.
        assert!(summary.peak_force_measured < 6.0, "{name}: {summary:?}");
        assert!(summary.rms_f_perp_measured < 1.2, "{name}: {summary:?}");
    }
}

#[test]
fn a_fixed_estimate_on_the_cabinet_door_pushes_across_the_turning_tangent() {
    let fixed = run(
        &setup("cabinet_door.toml", &["controller.estimator.kind=fixed"]),
        &mut NoObserver,
        None,
    )
    .unwrap();
    let filtered = run(&setup("cabinet_door.toml", &[]), &mut NoObserver, None).unwrap();
    // The pull along the first tangent grows as the door turns away from it.
    assert!(
        fixed.peak_force_measured > 5.0 * filtered.peak_force_measured,
        "{fixed:?}\n{filtered:?}"
    );
    assert!(
        fixed.rms_f_perp_measured > 5.0 * filtered.rms_f_perp_measured,
        "{fixed:?}\n{filtered:?}"
    );
}

#[test]
fn the_cabinet_parts_take_the_urdf_dynamics_and_mass() {
    let m = setup("cabinet_door.toml", &[]).scene.mechanism;
    assert_eq!((m.friction, m.damping), (0.5, 0.5));
    assert_eq!(m.range, [0.0, 1.75]);
    assert!((m.mass - 2.8518).abs() < 1e-3, "door and handle: {} kg", m.mass);
    let m = setup("cabinet_drawer.toml", &[]).scene.mechanism;
    assert_eq!((m.friction, m.damping, m.range), (2.0, 2.0, [0.0, 0.35]));
    assert!((m.mass - 3.7151).abs() < 1e-3, "drawer and handle: {} kg", m.mass);
    // The cabinet faces the robot: the drawer opens towards -x.
    assert!((m.axis.into_inner() + Vector3::x()).norm() < 1e-9, "{:?}", m.axis);
}

#[test]
fn the_recording_draws_the_objects_links_moving_and_fixed() {
    let dir = scratch("object-recording");
    let rrd = dir.join("run.rrd");
    let scene = root().join("scenes/cabinet_drawer.toml");
    let (code, _, stderr) = mechlab(&[
        "run",
        scene.to_str().unwrap(),
        "--set",
        "sim.duration=0.5",
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "a 0.5 s run times out: {stderr}");
    let chunks = recording_chunks(decode_file(&rrd));
    for path in [
        "/world/mechanism/moving/part/drawer_top/visual_0",
        "/world/mechanism/moving/part/drawer_top_handle/visual_0",
        "/world/mechanism/frame/base/visual_6",
        "/world/mechanism/frame/door/visual_0",
        "/world/mechanism/frame/drawer_bottom/visual_4",
    ] {
        assert!(chunks_of(&chunks, path).next().is_some(), "{path} is not drawn");
    }
    assert!(
        chunks_of(&chunks, "/world/mechanism/moving/part").next().is_none(),
        "the generic drawer box is drawn too"
    );
}

/// The object cases of tests/invalid (the corpus test checks exit code and key):
/// the second line names the URDF element the message must show.
#[test]
fn object_errors_name_the_urdf_element() {
    let dir = root().join("tests/invalid");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if !path.file_name().unwrap().to_str().unwrap().starts_with("object_") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let element = text
            .lines()
            .nth(1)
            .and_then(|l| l.strip_prefix("# element: "))
            .expect("an # element: line");
        let (code, _, stderr) = mechlab(&["check", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{}: {stderr}", path.display());
        assert!(
            stderr.contains(element),
            "{}: `{element}` not in {stderr}",
            path.display()
        );
        count += 1;
    }
    assert!(count >= 14, "only {count} object cases");
}

#[test]
fn an_unknown_joint_lists_the_joints_there_are() {
    let path = root().join("tests/invalid/object_unknown_joint.toml");
    let (_, _, stderr) = mechlab(&["check", path.to_str().unwrap()]);
    for joint in [
        "drawer_top_joint (prismatic)",
        "door_joint (revolute)",
        "door_handle_joint (fixed)",
    ] {
        assert!(stderr.contains(joint), "{joint} not in {stderr}");
    }
}

#[test]
fn an_oversized_urdf_is_refused_before_it_is_parsed() {
    let dir = scratch("object-oversized");
    let urdf = dir.join("huge.urdf");
    let comment = "x".repeat(1 << 20);
    let text = format!("<robot name=\"huge\"><!-- {} --></robot>", comment.repeat(5));
    std::fs::write(&urdf, text).unwrap();
    let path = object_scene(
        "oversized",
        &format!("urdf = \"{}\"\njoint = \"j\"\nhandle = [0.0, 0.0, 0.0]", urdf.display()),
    );
    let (code, _, stderr) = mechlab(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: mechanism.urdf: ", path.display())) && stderr.contains("larger than"),
        "{stderr}"
    );
}
