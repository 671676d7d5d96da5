//! Robot descriptions as ROS ships them (issue 22), on the small URDFs of
//! tests/descriptions: links on fixed joints lumped into their parent, every
//! problem of a URDF in one error, an arm cut out of a bigger tree with the other
//! joints held (`robot.base_link`, `robot.locked_joints`), a tool frame
//! (`robot.tcp_offset`, `robot.tcp_rpy`), candidates listed for a misspelt name,
//! and doors given by `mechanism.hinge_side`. The comparison with Pinocchio on
//! example-robot-data's robots runs when asked (see `example_robot_data_*`).

mod common;

use std::path::{Path, PathBuf};

use common::oracle::combined;
use common::{Lcg, mechlab, root, scene, scratch, seven};
use mechlab::commands::prepare;
use mechlab::robot::{AnyRobot, JointVector, RobotModel, forward_kinematics, gravity_torques, rotation_from_rpy};
use mechlab::run::{Observer, Outcome, StepSample, run};
use mechlab::scene::{Override, Scene};
use mechlab::setup::{Setup, scene_robot};
use mechlab::sim::World;
use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};

fn descriptions(name: &str) -> PathBuf {
    root().join("tests/descriptions").join(name)
}

fn overrides(sets: &[&str]) -> Vec<Override> {
    sets.iter().map(|s| Override::parse(s).unwrap()).collect()
}

fn set_up(path: &Path, sets: &[&str]) -> Setup<7> {
    seven(prepare(path, &overrides(sets)).unwrap())
}

/// The error `check` gives for `path` with `sets`: (key, reason).
fn refusal(path: &Path, sets: &[&str]) -> (String, String) {
    let e = prepare(path, &overrides(sets)).unwrap_err();
    (e.key, e.reason)
}

#[test]
fn a_fixed_point_mass_is_lumped_into_its_parent_and_a_point_link_is_regularised() {
    let s = set_up(&descriptions("lumped_drawer.toml"), &[]);
    let lwr = common::setup("drawer_vertical.toml", &[]);
    // Link 7: 0.3 kg at (0, 0, 0.03) with diag(4.8e-4, 4.8e-4, 2.4e-4); the point mass
    // 0.2 kg at (0, 0.05, 0.1) on a fixed joint; the massless frame adds nothing.
    let hand = &s.robot.links()[7].inertial;
    let own = Matrix3::from_diagonal(&Vector3::new(0.00048, 0.00048, 0.00024));
    let (mass, com, inertia) = combined(&[
        (0.3, Vector3::new(0.0, 0.0, 0.03), own),
        (0.2, Vector3::new(0.0, 0.05, 0.1), Matrix3::zeros()),
    ]);
    assert!(
        (hand.mass - 0.5).abs() < 1e-12 && (mass - 0.5).abs() < 1e-12,
        "{}",
        hand.mass
    );
    assert!(
        (hand.com - Vector3::new(0.0, 0.02, 0.058)).norm() < 1e-12,
        "{:?}",
        hand.com
    );
    assert!((hand.com - com).norm() < 1e-12);
    assert!(
        (hand.inertia - inertia).amax() < 1e-12,
        "{:?} vs {inertia:?}",
        hand.inertia
    );
    // Link 6, a 1 kg point mass of its own: each moment raised to m (1 cm)^2.
    let wrist = &s.robot.links()[6].inertial;
    assert_eq!(wrist.inertia, Matrix3::identity() * 1e-4);
    assert_eq!(wrist.com, lwr.robot.links()[6].inertial.com);
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(s.warnings[0].contains("link 'lwr_link_6' has an inertia the engine cannot invert"));
    for i in 0..6 {
        assert_eq!(s.robot.links()[i].inertial, lwr.robot.links()[i].inertial, "link {i}");
    }
    let path = descriptions("lumped_drawer.toml").display().to_string();
    let (code, stdout, stderr) = mechlab(&["check", &path]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stderr.starts_with(&format!("warning: {path}: robot.urdf: ")) && stderr.contains("lwr_link_6"),
        "{stderr}"
    );
}

#[test]
fn five_broken_inertias_are_reported_in_one_error() {
    let path = root()
        .join("tests/invalid/urdf_five_inertias.toml")
        .display()
        .to_string();
    let (code, _, stderr) = mechlab(&["check", &path]);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with(&format!("error: {path}: robot.urdf: ")), "{stderr}");
    assert!(
        stderr.contains("five_inertias.urdf: 5 problems: link 'lwr_link_1' <inertial>: "),
        "{stderr}"
    );
    for i in 1..=5 {
        let problem = format!("link 'lwr_link_{i}' <inertial>: inertia violates the triangle inequality");
        assert!(stderr.contains(&problem), "{problem}: {stderr}");
    }
}

/// The world z of the left arm's first joint at every step.
struct ShoulderHeight(Vec<f64>);

impl<const N: usize> Observer<N> for ShoulderHeight {
    fn step(&mut self, _: &StepSample<N>, world: &World<N>) -> std::io::Result<()> {
        self.0.push(world.link_poses(&Isometry3::identity()).joint_origin(0).z);
        Ok(())
    }
}

#[test]
fn locked_joints_hold_a_prismatic_torso_at_its_value_under_load() {
    let path = descriptions("torso_drawer.toml");
    let s = set_up(&path, &[]);
    // The torso held 0.2 m up, the left arm's first joint 0.11 m above it.
    assert_eq!(s.robot.joints[0].name, "left_a1");
    assert!((s.robot.joints[0].origin.translation.vector - Vector3::new(0.0, 0.0, 0.31)).norm() < 1e-15);
    let mut heights = ShoulderHeight(Vec::new());
    let summary = run(&s, &mut heights, None).unwrap();
    assert_eq!(summary.outcome, Outcome::Opened, "{summary:?}");
    let off = heights.0.iter().map(|z| (z - 0.31).abs()).fold(0.0, f64::max);
    assert!(
        heights.0.len() as u64 >= summary.steps && off < 1e-6,
        "the shoulder moved {off} m"
    );

    let (key, reason) = refusal(&path, &["robot.locked_joints={ right_a2 = 0.5 }"]);
    assert_eq!(key, "robot.tcp_link");
    assert!(
        reason.contains("joint 'torso_lift' on the chain from 'pedestal' to 'left_tcp' is prismatic")
            && reason.contains("robot.locked_joints = { torso_lift = ... }"),
        "{reason}"
    );
    let (key, reason) = refusal(&path, &["robot.locked_joints={ torso_lift = 0.5 }"]);
    assert_eq!(key, "robot.locked_joints");
    assert!(
        reason.ends_with("joint 'torso_lift' = 0.5 lies outside its limits [0, 0.4]"),
        "{reason}"
    );
}

#[test]
fn base_link_cuts_the_arm_out_of_the_tree_with_the_rest_held_in_the_base() {
    let path = descriptions("torso_drawer.toml");
    let cut = set_up(
        &path,
        &["robot.base_link=left_base", "robot.base_position=[0.0, 0.0, 0.2]"],
    );
    let lwr = common::setup("drawer_vertical.toml", &["robot.base_position=[0.0, 0.0, 0.2]"]);
    let mut rng = Lcg(22);
    for _ in 0..10 {
        let q = rng.configuration(&lwr.robot, 0.0);
        let (a, b) = (forward_kinematics(&cut.robot, &q), forward_kinematics(&lwr.robot, &q));
        assert!((a.tcp.to_homogeneous() - b.tcp.to_homogeneous()).amax() < 1e-12);
    }
    for i in 1..=7 {
        assert_eq!(cut.robot.links()[i].inertial, lwr.robot.links()[i].inertial, "link {i}");
    }
    // The right arm, held with its joint 2 at 0.5 rad, is drawn in the base: link 3's
    // cylinder where the LWR's would be, 0.6 m to the right.
    let mut q = JointVector::<7>::zeros();
    q[1] = 0.5;
    let right = Isometry3::from_parts(Translation3::new(0.0, -0.6, 0.0), Default::default());
    let model = Isometry3::from_parts(Translation3::new(0.0, 0.0, -0.2), Default::default());
    let link3 = model * forward_kinematics(&lwr.robot, &q).link(3);
    let expected = right * link3 * Translation3::new(0.0, 0.0, 0.1);
    let found = cut.robot.links()[0]
        .visuals
        .iter()
        .any(|v| (v.origin.to_homogeneous() - expected.to_homogeneous()).amax() < 1e-12);
    assert!(found, "no base visual at {expected:?}");

    let (key, reason) = refusal(&path, &["robot.base_link=right_base"]);
    assert_eq!(key, "robot.base_link");
    assert!(
        reason.ends_with(
            "link 'right_base' is not above tcp_link 'left_tcp'; the links above it, from the root: \
             pedestal, torso, left_base, left_link_1, left_link_2, left_link_3, left_link_4, left_link_5, left_link_6, \
             left_link_7"
        ),
        "{reason}"
    );
}

#[test]
fn tcp_offset_and_tcp_rpy_move_the_tool_point_by_the_stated_transform() {
    let drawer = scene("drawer_vertical.toml");
    let lwr = common::setup("drawer_vertical.toml", &[]);
    let offset = Vector3::new(0.01, -0.02, 0.12);
    let rpy = [0.3, -0.2, 0.5];
    let tool = set_up(
        &drawer,
        &[
            "robot.tcp_link=lwr_link_7",
            "robot.tcp_offset=[0.01, -0.02, 0.12]",
            "robot.tcp_rpy=[0.3, -0.2, 0.5]",
            "grasp.approach=[0.0, 0.3, -1.0]",
        ],
    );
    let flange = Isometry3::from_parts(Translation3::new(0.0, 0.0, -0.12), Default::default());
    let stated = Isometry3::from_parts(Translation3::from(offset), rotation_from_rpy(rpy));
    let mut rng = Lcg(7);
    for _ in 0..10 {
        let q = rng.configuration(&lwr.robot, 0.0);
        let expected = forward_kinematics(&lwr.robot, &q).tcp * flange * stated;
        let actual = forward_kinematics(&tool.robot, &q).tcp;
        assert!((actual.to_homogeneous() - expected.to_homogeneous()).amax() < 1e-12);
    }
    // The start pose puts the stated tool point on the handle, its z along the approach.
    let start = forward_kinematics(&tool.robot, &tool.q0).tcp;
    assert!((start.translation.vector - Vector3::new(0.55, 0.0, 0.25)).norm() < 1e-6);
    let approach = Vector3::new(0.0, 0.3, -1.0).normalize();
    assert!((start.rotation * Vector3::z() - approach).norm() < 1e-6);

    // The flange and the bundled tool offset as a key: the same run to the last digit.
    let (code, plain, stderr) = mechlab(&["run", drawer.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let args = [
        "run",
        drawer.to_str().unwrap(),
        "--json",
        "--set",
        "robot.tcp_link=lwr_link_7",
        "--set",
        "robot.tcp_offset=[0.0, 0.0, 0.12]",
    ];
    let (code, moved, stderr) = mechlab(&args);
    assert_eq!(code, 0, "{stderr}");
    let without_wall = |text: &str| {
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        v.as_object_mut().unwrap().remove("wall_time_s");
        v
    };
    assert_eq!(without_wall(&plain), without_wall(&moved));
}

#[test]
fn a_misspelt_link_joint_or_package_lists_the_closest_names() {
    let drawer = scene("drawer_vertical.toml");
    let (key, reason) = refusal(&drawer, &["robot.tcp_link=lwr_link7"]);
    assert_eq!(key, "robot.tcp_link");
    assert!(
        reason.starts_with("no <link name=\"lwr_link7\">; its links, closest first: lwr_link_7, lwr_link_1, "),
        "{reason}"
    );
    let (key, reason) = refusal(&drawer, &["robot.base_link=lwr_bsae"]);
    assert_eq!(key, "robot.base_link");
    assert!(reason.contains("its links, closest first: lwr_base, "), "{reason}");
    let (key, reason) = refusal(&drawer, &["robot.locked_joints={ lwr_el = 0.1 }"]);
    assert_eq!(key, "robot.locked_joints");
    assert!(
        reason.contains("no <joint name=\"lwr_el\">; its joints, closest first: lwr_e1, "),
        "{reason}"
    );

    let dir = scratch("misspelt-package");
    let urdf = std::fs::read_to_string(descriptions("urdf/mesh_arm.urdf"))
        .unwrap()
        .replace("package://mechlab_test_meshes/", "package://mechlab_test_mesh/");
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    let packages = descriptions("packages").display().to_string();
    let text = std::fs::read_to_string(descriptions("mesh_arm_drawer.toml"))
        .unwrap()
        .replace(
            "urdf = \"urdf/mesh_arm.urdf\"",
            &format!("urdf = \"arm.urdf\"\npackage_path = [\"{packages}\"]"),
        );
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let (key, reason) = refusal(&dir.join("scene.toml"), &[]);
    assert_eq!(key, "robot.urdf");
    assert!(
        reason.contains("package 'mechlab_test_mesh' not found")
            && reason.contains("; the closest packages there: mechlab_test_meshes"),
        "{reason}"
    );
}

/// `door.toml` with its hinge given by `hinge_side` (and the approach the door's default gives).
fn door_by_side(dir: &Path, side: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene("door.toml"))
        .unwrap()
        .replace(
            "axis = [0.0, 0.0, 1.0]\nhinge = [0.85, -0.5, 0.6]",
            &format!("hinge_side = \"{side}\"\nhinge_distance = 0.5"),
        )
        .replace("[grasp]\n", "[grasp]\napproach = [1.0, 0.0, 0.0]\n");
    let path = dir.join(format!("door_{side}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn hinge_side_gives_the_hinge_of_the_equivalent_axis_and_point() {
    let dir = scratch("hinge-side");
    let given = Scene::load(&scene("door.toml"), &[]).unwrap();
    let right = Scene::load(&door_by_side(&dir, "right"), &[]).unwrap();
    let (a, b) = (&given.mechanism, &right.mechanism);
    assert!((a.axis.into_inner() - b.axis.into_inner()).norm() < 1e-15);
    assert!((a.body_origin() - b.body_origin()).norm() < 1e-15);
    assert!((a.inertia - b.inertia).abs() < 1e-12 && (a.com - b.com).norm() < 1e-15);
    assert!((given.grasp.approach.into_inner() - right.grasp.approach.into_inner()).norm() < 1e-15);
    // Every side: the hinge that far from the handle on that edge, opening towards the robot (-x).
    let handle = Vector3::new(0.85, 0.0, 0.6);
    for (side, offset) in [
        ("left", Vector3::y()),
        ("right", -Vector3::y()),
        ("top", Vector3::z()),
        ("bottom", -Vector3::z()),
    ] {
        let m = Scene::load(&door_by_side(&dir, side), &[]).unwrap().mechanism;
        assert!(
            (m.body_origin() - (handle + offset * 0.5)).norm() < 1e-15,
            "{side}: {:?}",
            m.body_origin()
        );
        assert!((m.tangent_at(0.0).into_inner() + Vector3::x()).norm() < 1e-15, "{side}");
    }
    let both = door_by_side(&dir, "left");
    let (key, reason) = refusal(&both, &["mechanism.axis=[0.0, 0.0, 1.0]"]);
    assert_eq!(
        (key.as_str(), reason.contains("not both")),
        ("mechanism.axis", true),
        "{reason}"
    );
}

#[test]
fn degrees_are_accepted_for_revolute_openings_and_reported_beside_radians() {
    let door = scene("door.toml");
    let radians = Scene::load(&door, &[]).unwrap();
    let in_degrees = scratch("degrees").join("door.toml");
    let text = std::fs::read_to_string(&door).unwrap();
    std::fs::write(&in_degrees, text.replace("opening = 1.134", "opening_deg = 65.0")).unwrap();
    let degrees = Scene::load(&in_degrees, &[]).unwrap();
    assert!((degrees.stop.opening - 65f64.to_radians()).abs() < 1e-15);
    assert!((radians.stop.opening - degrees.stop.opening).abs() < 1e-3);
    for key in ["mechanism.range_deg=[0.0, 80.0]", "stop.opening_deg=65.0"] {
        let (key, reason) = refusal(&door, &[key]);
        assert!(key.ends_with("_deg") && reason.contains("not both"), "{key}: {reason}");
    }
    let (key, _) = refusal(&scene("drawer.toml"), &["stop.opening_deg=10.0"]);
    assert_eq!(key, "stop.opening_deg");
    let (code, stdout, _) = mechlab(&["run", door.to_str().unwrap(), "--set", "sim.duration=0.01"]);
    assert_eq!(code, 1, "{stdout}");
    assert!(
        stdout.contains("at opening ") && stdout.contains(" rad (") && stdout.contains(" deg)"),
        "{stdout}"
    );
}

/// Tool poses and gravity torques of example-robot-data's arms against Pinocchio:
/// `/work/venv-erd/bin/python scripts/erd_compare.py OUT`, then
/// `MECHLAB_ERD_REFERENCE=OUT/reference.json cargo test --release --test chains -- --ignored example_robot_data`.
#[test]
#[ignore = "needs example-robot-data and a reference from scripts/erd_compare.py"]
fn example_robot_data_arms_match_pinocchio() {
    let Some(reference) = std::env::var_os("MECHLAB_ERD_REFERENCE") else {
        eprintln!("skipped: MECHLAB_ERD_REFERENCE names no reference (see scripts/erd_compare.py)");
        return;
    };
    let text = std::fs::read_to_string(&reference).unwrap();
    let robots: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text).unwrap();
    println!("| robot | joints | tool position [m] | tool rotation | gravity torque [N m] |");
    println!("|---|---|---|---|---|");
    for (name, robot) in &robots {
        let scene = Scene::load(Path::new(robot["scene"].as_str().unwrap()), &[]).unwrap();
        let model = scene_robot(&scene).unwrap().robot;
        let errors = match model {
            AnyRobot::Six(m) => compare(&m, robot, &scene),
            AnyRobot::Seven(m) => compare(&m, robot, &scene),
        };
        println!(
            "| {name} | {} | {:.1e} | {:.1e} | {:.1e} |",
            errors.0, errors.1, errors.2, errors.3
        );
        assert!(
            errors.1 < 1e-6 && errors.2 < 1e-6 && errors.3 < 1e-6,
            "{name}: {errors:?}"
        );
    }
}

/// The largest differences of the tool position, rotation matrix and gravity torques
/// from the reference cases of one robot, with its joint count.
fn compare<const N: usize>(model: &RobotModel<N>, robot: &serde_json::Value, scene: &Scene) -> (usize, f64, f64, f64) {
    let numbers =
        |v: &serde_json::Value| -> Vec<f64> { v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    let names: Vec<&str> = robot["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    let (mut position, mut rotation, mut gravity) = (0.0f64, 0.0f64, 0.0f64);
    for case in robot["cases"].as_array().unwrap() {
        let given = numbers(&case["q"]);
        let q = JointVector::<N>::from_fn(|i, _| {
            let at = names
                .iter()
                .position(|n| *n == model.joints[i].name)
                .expect("the same joints");
            given[at]
        });
        let poses = forward_kinematics(model, &q);
        let p = Vector3::from_column_slice(&numbers(&case["position"]));
        position = position.max((poses.tcp.translation.vector - p).amax());
        let r = poses.tcp.rotation.to_rotation_matrix();
        for (row, values) in case["rotation"].as_array().unwrap().iter().enumerate() {
            for (col, x) in numbers(values).iter().enumerate() {
                rotation = rotation.max((r[(row, col)] - x).abs());
            }
        }
        let tau = gravity_torques(model, &poses, &scene.sim.gravity);
        let expected = numbers(&case["gravity"]);
        for i in 0..N {
            let at = names.iter().position(|n| *n == model.joints[i].name).unwrap();
            gravity = gravity.max((tau[i] - expected[at]).abs());
        }
    }
    (N, position, rotation, gravity)
}
