//! Robot descriptions as users have them (tests/descriptions, written by its
//! generate.py): STL, OBJ and COLLADA meshes found through package://, a
//! continuous joint, a locked two-finger branch, a 6-joint arm; the collision
//! shapes built from them; and the errors for descriptions mechlab cannot use.

mod common;

use std::path::{Path, PathBuf};

use common::{Lcg, chunks_of, decode_file, mechlab, mechlab_with_env, recording_chunks, root, scratch};
use mechlab::commands::prepare;
use mechlab::robot::{
    Geometry, Jacobian, JointVector, RobotModel, TriangleMesh, forward_kinematics, gravity_torques, mesh_files,
    tcp_jacobian,
};
use mechlab::scene::Override;
use mechlab::setup::{AnySetup, Setup};

/// The joint count of the 7-joint test arms.
const NJ: usize = 7;
use mechlab::sim::World;
use mechlab::sim::shapes::ArmShapes;
use nalgebra::{Point3, Vector3};
use rerun::components::Position3D;
use rerun::{LineStrips3D, Mesh3D};

fn descriptions() -> PathBuf {
    root().join("tests/descriptions")
}

fn packages() -> String {
    descriptions().join("packages").display().to_string()
}

/// A scene of tests/descriptions, set up in this process (no environment variables).
fn described_any(name: &str, sets: &[&str]) -> AnySetup {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    prepare(&descriptions().join(name), &overrides).unwrap()
}

/// A scene of a 7-joint test arm, set up in this process.
fn described(name: &str, sets: &[&str]) -> Setup<NJ> {
    common::seven(described_any(name, sets))
}

/// The mesh arm with its package found through the scene key.
fn mesh_arm() -> Setup<NJ> {
    described("mesh_arm_drawer.toml", &["robot.package_path=[\"packages\"]"])
}

fn scene_arg(name: &str) -> String {
    descriptions().join(name).display().to_string()
}

const NO_SEARCH_PATH: [(&str, Option<&str>); 2] = [("ROS_PACKAGE_PATH", None), ("AMENT_PREFIX_PATH", None)];

#[test]
fn mesh_arm_finds_its_package_through_ros_package_path_or_ament_prefix_path() {
    let scene = scene_arg("mesh_arm_drawer.toml");
    let (code, _, stderr) = mechlab_with_env(&["check", &scene], &NO_SEARCH_PATH);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.starts_with(&format!("error: {scene}: robot.urdf: ")), "{stderr}");
    assert!(
        stderr.contains(
            "link 'lwr_base' <visual> mesh 'package://mechlab_test_meshes/meshes/box.dae': package \
             'mechlab_test_meshes' not found"
        ),
        "{stderr}"
    );

    let packages = packages();
    let ros = [
        ("ROS_PACKAGE_PATH", Some(packages.as_str())),
        ("AMENT_PREFIX_PATH", None),
    ];
    let (code, stdout, stderr) = mechlab_with_env(&["check", &scene], &ros);
    assert_eq!(code, 0, "{stdout}{stderr}");

    // An ament prefix holds its packages under share/.
    let prefix = scratch("ament-prefix");
    std::fs::create_dir_all(prefix.join("share")).unwrap();
    std::os::unix::fs::symlink(
        descriptions().join("packages/mechlab_test_meshes"),
        prefix.join("share/mechlab_test_meshes"),
    )
    .unwrap();
    let prefix = prefix.display().to_string();
    let ament = [("ROS_PACKAGE_PATH", None), ("AMENT_PREFIX_PATH", Some(prefix.as_str()))];
    let (code, stdout, stderr) = mechlab_with_env(&["check", &scene], &ament);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

/// The `--json` summary without the measured wall time and the scene name.
fn summary_without_timing(stdout: &str) -> serde_json::Value {
    let mut summary: serde_json::Value = serde_json::from_str(stdout).unwrap();
    let fields = summary.as_object_mut().unwrap();
    fields.remove("wall_time_s");
    fields.remove("scene");
    summary
}

#[test]
fn mesh_arm_opens_the_drawer_exactly_as_the_lwr_does() {
    // Same kinematics and masses as the bundled LWR: the meshes change nothing in the
    // physics but the collision shapes, whose distances the avoidance would see.
    let packages = packages();
    let ros = [("ROS_PACKAGE_PATH", Some(packages.as_str()))];
    let no_avoidance = "controller.collision_avoidance=false";
    let (code, meshes, stderr) = mechlab_with_env(
        &[
            "run",
            &scene_arg("mesh_arm_drawer.toml"),
            "--json",
            "--set",
            no_avoidance,
        ],
        &ros,
    );
    assert_eq!(code, 0, "{meshes}{stderr}");
    let lwr = root().join("scenes/drawer_vertical.toml").display().to_string();
    let (code, primitives, stderr) = mechlab(&["run", &lwr, "--json", "--set", no_avoidance]);
    assert_eq!(code, 0, "{primitives}{stderr}");
    assert_eq!(summary_without_timing(&meshes), summary_without_timing(&primitives));
}

/// The first visual (or collision) shape of a link, which must be a mesh.
fn mesh_of(model: &RobotModel<NJ>, link: usize, visual: bool) -> &TriangleMesh {
    let shapes = if visual {
        &model.links()[link].visuals
    } else {
        &model.links()[link].collisions
    };
    match &shapes[0].geometry {
        Geometry::Mesh(mesh) => mesh,
        other => panic!("link {link}: {other:?} is not a mesh"),
    }
}

/// Smallest and largest vertex coordinate along each axis.
fn extents(vertices: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut low = [f32::INFINITY; 3];
    let mut high = [f32::NEG_INFINITY; 3];
    for v in vertices {
        for k in 0..3 {
            low[k] = low[k].min(v[k]);
            high[k] = high[k].max(v[k]);
        }
    }
    (low, high)
}

fn assert_near(actual: [f32; 3], expected: [f32; 3], what: &str) {
    let off = (0..3).map(|k| (actual[k] - expected[k]).abs()).fold(0.0, f32::max);
    assert!(off < 1e-6, "{what}: {actual:?} vs {expected:?}");
}

#[test]
fn meshes_load_scaled_with_their_own_colours() {
    let s = mesh_arm();
    let robot = &s.robot;
    let meshes = descriptions().join("packages/mechlab_test_meshes/meshes");
    let expected: Vec<PathBuf> = ["box.dae", "cube.stl", "prism.obj"]
        .iter()
        .map(|f| meshes.join(f))
        .collect();
    assert_eq!(mesh_files(robot), expected);

    // OBJ: a hexagonal prism of radius 1 and height 1 scaled to (0.065, 0.065, 0.2005),
    // two hexagons (4 triangles each) and six sides (2 each); colour from its .mtl.
    let TriangleMesh {
        file,
        vertices,
        triangles,
        color,
    } = mesh_of(robot, 1, true);
    assert_eq!(*file, meshes.join("prism.obj"));
    assert_eq!(triangles.len(), 20);
    let (low, high) = extents(vertices);
    assert_near(high, [0.065, 0.065 * 3f32.sqrt() / 2.0, 0.10025], "prism top");
    assert_near(low, [-0.065, -0.065 * 3f32.sqrt() / 2.0, -0.10025], "prism bottom");
    let [r, g, b, _] = color.expect("the .mtl gives a colour");
    assert_near([r, g, b], [0.9, 0.5, 0.1], "prism colour");
    assert_eq!(
        robot.links()[1].visuals[0].color,
        Some([1.0, 0.45, 0.0, 1.0]),
        "URDF material"
    );

    // STL: a unit cube scaled to (0.11, 0.11, 0.078), no colour of its own.
    let TriangleMesh {
        vertices,
        triangles,
        color,
        ..
    } = mesh_of(robot, 6, true);
    assert_eq!((triangles.len(), *color), (12, None));
    assert_near(extents(vertices).1, [0.055, 0.055, 0.039], "cube");

    // COLLADA: a unit cube with a blue material, scaled to (0.08, 0.08, 0.06).
    let TriangleMesh {
        vertices,
        triangles,
        color,
        ..
    } = mesh_of(robot, 7, true);
    assert_eq!(triangles.len(), 12);
    assert_near(extents(vertices).1, [0.04, 0.04, 0.03], "box");
    let [r, g, b, _] = color.expect("the material gives a colour");
    assert_near([r, g, b], [0.1, 0.3, 0.8], "box colour");

    // Collision meshes: one shape per file, no colour.
    for link in 0..=NJ {
        assert_eq!(robot.links()[link].collisions.len(), 1, "link {link}");
        assert_eq!(mesh_of(robot, link, false).color, None, "link {link}");
    }
}

#[test]
fn continuous_joint_has_no_limits_and_the_arm_opens_the_drawer() {
    let s = described("continuous_drawer.toml", &[]);
    let last = &s.robot.joints[NJ - 1];
    assert_eq!((last.lower, last.upper), (f64::NEG_INFINITY, f64::INFINITY));
    assert!(s.robot.mid_range().iter().all(|m| m.is_finite()));
    let mut far = JointVector::<NJ>::zeros();
    far[NJ - 1] = 12.0;
    assert!(s.robot.within_limits(&far, 0.1));
    let (code, stdout, stderr) = mechlab(&["run", &scene_arg("continuous_drawer.toml"), "--json"]);
    assert_eq!(code, 0, "{stdout}{stderr}");

    // Beyond the half turn a revolute joint of the LWR may reach, in the model and in Rapier.
    let turned = described(
        "continuous_drawer.toml",
        &["robot.initial_q=[0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 4.0]"],
    );
    assert!(turned.q0[NJ - 1] > 3.5, "{:?}", turned.q0);
    let read_back = World::new(&turned).measure().q;
    assert!(
        (read_back - turned.q0).amax() < 1e-5,
        "{read_back:?} vs {:?}",
        turned.q0
    );
}

#[test]
fn fingers_are_locked_at_their_mimic_position_and_carried_by_the_last_link() {
    let s = described("finger_drawer.toml", &[]);
    let hand = &s.robot.links()[NJ];
    // The flange cylinder (0.3 kg, centre of mass 0.03 m up) and two 0.1 kg fingers 0.08 m up,
    // the right one locked 0.015 m along its axis -y by its mimic's offset.
    assert!((hand.inertial.mass - 0.5).abs() < 1e-12, "{}", hand.inertial.mass);
    let com = Vector3::new(0.0, 0.1 * -0.015, 0.3 * 0.03 + 0.2 * 0.08) / 0.5;
    assert!((hand.inertial.com - com).norm() < 1e-12, "{:?}", hand.inertial.com);
    let finger_origins: Vec<Vector3<f64>> = hand.visuals[1..].iter().map(|v| v.origin.translation.vector).collect();
    let expected = [Vector3::new(0.0, 0.0, 0.08), Vector3::new(0.0, -0.015, 0.08)];
    for (origin, expected) in finger_origins.iter().zip(expected) {
        assert!((origin - expected).norm() < 1e-12, "{finger_origins:?}");
    }
    assert_eq!(finger_origins.len(), 2);
    let (code, stdout, stderr) = mechlab(&["run", &scene_arg("finger_drawer.toml"), "--json"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

#[test]
fn six_joint_arm_opens_the_drawer() {
    let (code, stdout, stderr) = mechlab(&["run", &scene_arg("six_joint_drawer.toml"), "--json"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

/// The tool-point Jacobian by central differences of forward kinematics.
fn numerical_jacobian<const N: usize>(model: &RobotModel<N>, q: &JointVector<N>) -> Jacobian<N> {
    let h = 1e-6;
    Jacobian::from_fn(|row, joint| {
        let mut plus = *q;
        let mut minus = *q;
        plus[joint] += h;
        minus[joint] -= h;
        let (a, b) = (
            forward_kinematics(model, &plus).tcp,
            forward_kinematics(model, &minus).tcp,
        );
        let twist = if row < 3 {
            a.translation.vector - b.translation.vector
        } else {
            (a.rotation * b.rotation.inverse()).scaled_axis()
        };
        twist[row % 3] / (2.0 * h)
    })
}

/// Gravity torques as the gradient of the potential energy, by central differences.
fn numerical_gravity<const N: usize>(model: &RobotModel<N>, q: &JointVector<N>, g: &Vector3<f64>) -> JointVector<N> {
    let potential = |q: &JointVector<N>| {
        let poses = forward_kinematics(model, q);
        (1..=N)
            .map(|i| -model.links()[i].inertial.mass * g.dot(&poses.link_com(model, i)))
            .sum::<f64>()
    };
    JointVector::from_fn(|joint, _| {
        let mut plus = *q;
        let mut minus = *q;
        plus[joint] += 1e-6;
        minus[joint] -= 1e-6;
        (potential(&plus) - potential(&minus)) / 2e-6
    })
}

/// The Jacobian and gravity torques of `model` against finite differences at 20 configurations.
fn check_kinematics<const N: usize>(model: &RobotModel<N>, rng: &mut Lcg) {
    let g = Vector3::new(0.0, 0.0, -9.81);
    for _ in 0..20 {
        let q = rng.configuration(model, 0.1);
        let poses = forward_kinematics(model, &q);
        let jacobian_error = (tcp_jacobian(model, &poses) - numerical_jacobian(model, &q)).amax();
        assert!(
            jacobian_error < 1e-6,
            "{}: Jacobian off by {jacobian_error}",
            model.name
        );
        let gravity_error = (gravity_torques(model, &poses, &g) - numerical_gravity(model, &q, &g)).amax();
        assert!(gravity_error < 1e-6, "{}: gravity off by {gravity_error}", model.name);
    }
}

#[test]
fn kinematics_of_every_test_arm_match_finite_differences_and_potential_energy() {
    let mut rng = Lcg(23);
    for name in ["continuous_drawer.toml", "finger_drawer.toml", "six_joint_drawer.toml"] {
        mechlab::with_setup!(&described_any(name, &[]), s => check_kinematics(&s.robot, &mut rng));
    }
    check_kinematics(&mesh_arm().robot, &mut rng);
}

#[test]
fn collision_boxes_hold_every_collision_vertex_at_random_configurations() {
    let s = mesh_arm();
    let shapes = ArmShapes::new(&s.robot).unwrap();
    let mut rng = Lcg(5);
    for _ in 0..10 {
        let q = rng.configuration(&s.robot, 0.0);
        let poses: Vec<_> = forward_kinematics(&s.robot, &q).iter().copied().collect();
        let boxes = shapes.link_aabbs(&poses);
        let arm = shapes.arm_aabb(&poses).unwrap();
        for (i, link) in s.robot.links().iter().enumerate() {
            let aabb = boxes[i].expect("every link has a collision mesh");
            let vertices = &mesh_of(&s.robot, i, false).vertices;
            for v in vertices {
                let local = Point3::new(v[0] as f64, v[1] as f64, v[2] as f64);
                let world = (poses[i] * link.collisions[0].origin).transform_point(&local);
                for k in 0..3 {
                    let (low, high) = (aabb.mins[k] as f64 - 1e-5, aabb.maxs[k] as f64 + 1e-5);
                    assert!((low..=high).contains(&world[k]), "link {i}: {world:?} outside {aabb:?}");
                    assert!(arm.mins[k] <= aabb.mins[k] && aabb.maxs[k] <= arm.maxs[k]);
                }
            }
        }
    }
}

#[test]
fn collision_box_of_a_cylinder_follows_its_urdf_axis() {
    // The LWR's first link: a cylinder of radius 0.065 and length 0.2005 along z from 0.11 m.
    let s = common::setup("drawer_vertical.toml", &[]);
    let shapes = ArmShapes::new(&s.robot).unwrap();
    let poses: Vec<_> = forward_kinematics(&s.robot, &JointVector::zeros())
        .iter()
        .copied()
        .collect();
    let aabb = shapes.link_aabbs(&poses)[1].unwrap();
    let (mins, maxs) = ([-0.065, -0.065, 0.11], [0.065, 0.065, 0.3105]);
    for k in 0..3 {
        assert!((aabb.mins[k] as f64 - mins[k]).abs() < 1e-5, "{aabb:?}");
        assert!((aabb.maxs[k] as f64 - maxs[k]).abs() < 1e-5, "{aabb:?}");
    }
}

#[test]
fn recording_shows_the_meshes_and_the_collision_view() {
    let dir = scratch("mesh-recording");
    let rrd = dir.join("meshes.rrd");
    let packages = packages();
    let ros = [("ROS_PACKAGE_PATH", Some(packages.as_str()))];
    let args = [
        "run",
        &scene_arg("mesh_arm_drawer.toml"),
        "--set",
        "sim.duration=0.05",
        "--record",
        rrd.to_str().unwrap(),
    ];
    let (code, stdout, stderr) = mechlab_with_env(&args, &ros);
    assert_eq!(code, 1, "a 0.05 s run times out: {stdout}{stderr}");
    let chunks = recording_chunks(decode_file(&rrd));
    let s = mesh_arm();
    for (i, link) in s.robot.links().iter().enumerate() {
        let vertices = &mesh_of(&s.robot, i, true).vertices;
        let visual = format!("/world/robot/{}/visual_0", link.name);
        let positions: usize = chunks_of(&chunks, &visual)
            .flat_map(|c| c.iter_component::<Position3D>(Mesh3D::descriptor_vertex_positions().component))
            .map(|row| row.len())
            .sum();
        assert_eq!(positions, vertices.len(), "{visual}");
        let collision = format!("/world/robot/{}/collision_0", link.name);
        let strips = chunks_of(&chunks, &collision)
            .filter(|c| {
                c.components()
                    .contains_component(LineStrips3D::descriptor_strips().component)
            })
            .count();
        assert_eq!(strips, 1, "{collision}");
    }
}

/// Each invalid description in tests/invalid exits 2 naming the key, its URDF and the element at fault.
#[test]
fn invalid_descriptions_name_the_urdf_element() {
    let cases = [
        (
            "urdf_mesh_missing",
            "link 'lwr_link_6' <visual> mesh 'package://mechlab_test_meshes/meshes/no_such_mesh.stl': no such file; \
             tried ",
        ),
        (
            "urdf_mesh_unknown_package",
            "mesh 'package://no_such_package/meshes/cube.stl': package 'no_such_package' not found",
        ),
        (
            "urdf_mesh_unreadable",
            "link 'lwr_link_6' <visual> mesh 'not_a_mesh.stl': cannot read ",
        ),
        (
            "urdf_branch_unlockable",
            "joint 'finger_left_joint' moves side-branch link 'finger_left' and cannot be locked: its zero lies \
             outside the limits [0.01, 0.04]",
        ),
        ("urdf_mimic_cycle", "<mimic> joints form a cycle: finger_"),
        (
            "urdf_five_joints",
            "the chain from 'lwr_base' to 'tcp' has 5 revolute or continuous joints; mechlab needs 6 or 7",
        ),
        (
            "urdf_eight_joints",
            "has 8 revolute or continuous joints; mechlab needs 6 or 7",
        ),
        ("urdf_no_effort", "joint 'lwr_a4': effort limit 0 must be positive"),
        ("urdf_duplicate_link", "two links are named 'lwr_link_5'"),
        ("urdf_duplicate_joint", "two joints are named 'lwr_a4'"),
    ];
    for (name, reason) in cases {
        let scene = root().join(format!("tests/invalid/{name}.toml"));
        let (code, _, stderr) = mechlab_with_env(&["check", scene.to_str().unwrap()], &NO_SEARCH_PATH);
        assert_eq!(code, 2, "{name}: {stderr}");
        assert!(
            stderr.contains("tests/invalid/urdf/"),
            "{name} does not name its URDF: {stderr}"
        );
        assert!(stderr.contains(reason), "{name}: expected `{reason}` in {stderr}");
    }
}

#[test]
fn oversized_urdf_and_mesh_files_are_refused_by_size() {
    let dir = scratch("oversized");
    let scene = |urdf: &Path| {
        let text = std::fs::read_to_string(descriptions().join("mesh_arm_drawer.toml")).unwrap();
        let text = text.replace(
            "urdf = \"urdf/mesh_arm.urdf\"",
            &format!("urdf = \"{}\"\npackage_path = [\"{}\"]", urdf.display(), packages()),
        );
        let path = dir.join("scene.toml");
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    // Sparse files: no more than the limit is read before the refusal.
    let big_urdf = dir.join("big.urdf");
    std::fs::File::create(&big_urdf).unwrap().set_len(17 << 20).unwrap();
    let (code, _, stderr) = mechlab(&["check", &scene(&big_urdf)]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("robot.urdf: ") && stderr.contains("larger than the 16 MiB mechlab reads"),
        "{stderr}"
    );

    let big_mesh = dir.join("big.stl");
    std::fs::File::create(&big_mesh).unwrap().set_len(65 << 20).unwrap();
    let urdf = std::fs::read_to_string(descriptions().join("urdf/mesh_arm.urdf"))
        .unwrap()
        .replace(
            "package://mechlab_test_meshes/meshes/cube.stl",
            &format!("file://{}", big_mesh.display()),
        );
    let urdf_path = dir.join("big_mesh.urdf");
    std::fs::write(&urdf_path, urdf).unwrap();
    let (code, _, stderr) = mechlab(&["check", &scene(&urdf_path)]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains(&format!("{}", big_mesh.display())) && stderr.contains("larger than the 64 MiB mechlab reads"),
        "{stderr}"
    );
}

#[test]
fn robot_urdf_may_be_a_package_uri() {
    let dir = scratch("urdf-package");
    let package = dir.join("descriptions/arm_description/urdf");
    std::fs::create_dir_all(&package).unwrap();
    std::fs::copy(
        descriptions().join("urdf/continuous_arm.urdf"),
        package.join("arm.urdf"),
    )
    .unwrap();
    let text = std::fs::read_to_string(descriptions().join("continuous_drawer.toml")).unwrap();
    let scene = |uri: &str| {
        let path = dir.join("scene.toml");
        let robot = format!("urdf = \"{uri}\"\npackage_path = [\"descriptions\"]");
        std::fs::write(&path, text.replace("urdf = \"urdf/continuous_arm.urdf\"", &robot)).unwrap();
        path.display().to_string()
    };
    let found = scene("package://arm_description/urdf/arm.urdf");
    let (code, stdout, stderr) = mechlab_with_env(&["check", &found], &NO_SEARCH_PATH);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let unknown = scene("package://other_description/urdf/arm.urdf");
    let (code, _, stderr) = mechlab_with_env(&["check", &unknown], &NO_SEARCH_PATH);
    assert_eq!(code, 2, "{stderr}");
    let expected = format!(
        "error: {unknown}: robot.urdf: 'package://other_description/urdf/arm.urdf': package 'other_description' not found"
    );
    assert!(stderr.starts_with(&expected), "{stderr}");
}

/// The Franka Panda of example-robot-data (not part of mechlab, see the README):
/// `ROS_PACKAGE_PATH=<its share folder> cargo test --release --test descriptions -- --ignored panda`.
#[test]
#[ignore = "needs example-robot-data on ROS_PACKAGE_PATH"]
fn panda_opens_the_vertical_drawer() {
    let scene = root().join("scenes/external/panda_drawer.toml").display().to_string();
    let (code, stdout, stderr) = mechlab(&["run", &scene, "--json"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
}
