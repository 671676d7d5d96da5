//! Contacts: colliders from the descriptions and the environment, the filters of
//! what may touch, the contact metrics and stop rule, the start-pose check and the
//! collision-avoidance rows.

mod common;

use std::path::{Path, PathBuf};

use common::inputs::arm_scene;
use common::{mechlab, root, scratch, setup, seven};
use mechlab::commands::prepare;
use mechlab::control::{ControlError, Controller, Diagnostics, Measurement};
use mechlab::reach::{PathOptions, PathProblem, follow_opening};
use mechlab::robot::{JointVector, forward_kinematics};
use mechlab::run::{NoObserver, Outcome, Run, run};
use mechlab::scene::Override;
use mechlab::scene::collide::{ArmShapes, first_intersection, obstacles, parry_pose};
use mechlab::setup::Setup;
use mechlab::study::generate::{LIMIT_MARGIN, MIN_MANIPULABILITY, placement_path};
use nalgebra::{Isometry3, Vector3};

/// A bundled scene with `extra` TOML appended, written to a scratch folder.
fn scene_with(test: &str, name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes").join(name)).unwrap();
    let path = scratch(test).join(name);
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

fn prepared(path: &Path, sets: &[&str]) -> Setup<7> {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    seven(prepare(path, &overrides).unwrap())
}

#[test]
fn a_box_across_a_drawers_path_stops_the_drawer() {
    // The drawer's front (x = 0.84 m, y 0.1-0.5 m, z 0.4-0.6 m) comes out along -x; the
    // bar stands 6 cm in front of it beside the gripper, clear of the arm.
    let path = scene_with(
        "box_across_drawer",
        "drawer.toml",
        "[[environment]]\nname = \"bar\"\nshape = \"box\"\nsize = [0.04, 0.06, 0.16]\nposition = [0.76, 0.15, 0.5]\n",
    );
    let summary = run(&prepared(&path, &["sim.duration=20"]), &mut NoObserver, None).unwrap();
    assert_ne!(summary.outcome, Outcome::Opened, "{summary:?}");
    let reason = summary.abort_reason.clone().unwrap_or_default();
    assert!(
        reason.starts_with("blocked:") || reason.starts_with("contact:"),
        "{summary:?}"
    );
    // Stopped where the front meets the bar, 6 cm out.
    assert!((summary.opening - 0.06).abs() < 0.01, "{summary:?}");
}

/// Turns joint 1 at a constant rate: the whole arm swings about the base axis.
#[derive(Clone)]
struct Swing {
    rate: f64,
    dt: f64,
    diagnostics: Diagnostics,
}

impl Controller<7> for Swing {
    fn tick(&mut self, _measured: &Measurement<7>, q_v: &mut JointVector<7>) -> Result<(), ControlError> {
        q_v[0] += self.rate * self.dt;
        Ok(())
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }
}

#[test]
fn an_arm_link_pushed_into_a_wall_meets_its_contact_force() {
    // The arm, let go of the drawer, swings about joint 1 into a wall beside it; held
    // there, the contact's moment about joint 1 balances the impedance torque K (q_v - q).
    let path = scene_with(
        "link_into_wall",
        "drawer_vertical.toml",
        "[[environment]]\nname = \"wall\"\nshape = \"box\"\nsize = [1.0, 0.1, 1.2]\nposition = [0.4, 0.3, 0.6]\n",
    );
    let s = prepared(&path, &["stop.max_contact_force=1000"]);
    let swing = Swing {
        rate: 0.4,
        dt: s.scene.sim.dt,
        diagnostics: Diagnostics::new(Vector3::z()),
    };
    let mut run = Run::with_controller(&s, Box::new(swing));
    run.world_mut().release_grasp();
    let mut first = None;
    for _ in 0..3000 {
        let stepped = run.advance();
        if first.is_none() && stepped.sample.contacts.total > 0.0 {
            first = Some(stepped.sample.contacts.strongest.unwrap());
        }
    }
    let contact = first.expect("the arm never touched the wall");
    let links = s.robot.links();
    let name = mechlab::run::contact_pair(&s, &contact);
    assert!(name.ends_with(" / wall"), "{name}");
    assert!(links.iter().any(|l| name.starts_with(&l.name)), "{name}");
    // Moment of the contact forces on the arm about the joint-1 axis against K (q_v - q).
    let axis_point = forward_kinematics(&s.robot, &s.q0).moving[0].translation.vector;
    let moment: f64 = run
        .world()
        .contact_points()
        .iter()
        .map(|(p, f)| (p - axis_point).cross(f).z)
        .sum();
    let q = run.world().measure().q;
    let torque = s.stiffness[0] * (run.q_v()[0] - q[0]);
    assert!(torque > 5.0, "the impedance pushes with {torque} N m");
    assert!(
        (moment + torque).abs() < 0.25 * torque,
        "contact moment {moment} N m against the impedance torque {torque} N m"
    );
}

#[test]
fn adjacent_links_and_the_grasped_handle_never_report_contacts() {
    // The shapes do overlap: the gripper closes around the handle bar and the link
    // cylinders meet at their joints; the filters keep them apart.
    let s = setup("cabinet_door.toml", &["sim.duration=8"]);
    let arm = ArmShapes::new(&s.robot).unwrap();
    let obstacles = obstacles(&s.scene).unwrap();
    let poses = forward_kinematics(&s.robot, &s.q0);
    let links: Vec<Isometry3<f64>> = std::iter::once(poses.base).chain(poses.moving).collect();
    let handle: Vec<_> = obstacles.iter().filter(|o| o.name == "door_handle").cloned().collect();
    let mut as_fixed = handle.clone();
    as_fixed[0].moving = false;
    assert_eq!(first_intersection(&s.robot, &arm, &links, &handle), None);
    let hit = first_intersection(&s.robot, &arm, &links, &as_fixed);
    assert_eq!(hit, Some(("lwr_link_7".into(), "door_handle".into())));
    assert!(
        (1..7).all(|i| link_distance(&arm, &links, (i, i + 1)) < 1e-3),
        "adjacent link shapes should touch at their joints"
    );

    let mut run = Run::new(&s);
    loop {
        let stepped = run.advance();
        assert_eq!(stepped.sample.contacts.strongest, None, "at t = {}", stepped.sample.t);
        if stepped.end.is_some() {
            break;
        }
    }
}

#[test]
fn a_door_whose_panel_sweeps_through_the_forearm_ends_with_contact_without_avoidance_and_opens_with_it() {
    let path = root().join("tests/contact_scenes/flap_sweeping_the_forearm.toml");
    // Without avoidance link 4 meets the panel (93.5 N at the default stop): with a
    // 50 N contact stop the run ends `contact:` naming that pair.
    let without = run(
        &prepared(
            &path,
            &["controller.collision_avoidance=false", "stop.max_contact_force=50"],
        ),
        &mut NoObserver,
        None,
    )
    .unwrap();
    assert_eq!(without.outcome, Outcome::Aborted, "{without:?}");
    let reason = without.abort_reason.as_deref().unwrap_or_default();
    assert!(reason.starts_with("contact: lwr_link_4 / part"), "{without:?}");
    assert_eq!(
        without.first_contact.as_deref(),
        Some("lwr_link_4 / part"),
        "{without:?}"
    );
    assert!(without.peak_contact_force > 20.0, "{without:?}");
    // The avoidance carries the grasped panel with the tool: link 4 gets out of its way.
    let with = run(&prepared(&path, &[]), &mut NoObserver, None).unwrap();
    assert_eq!(with.outcome, Outcome::Opened, "{with:?}");
    assert_eq!(with.first_contact, None, "{with:?}");
}

#[test]
fn the_generators_path_check_keeps_the_arm_clear_of_the_swinging_panel() {
    // The flap's opening passes the joint limits but brings the panel at link 4.
    let options = PathOptions {
        limit_margin: LIMIT_MARGIN,
        min_manipulability: MIN_MANIPULABILITY,
        ..PathOptions::default()
    };
    let flap = prepared(&root().join("tests/contact_scenes/flap_sweeping_the_forearm.toml"), &[]);
    let (mechanism, opening) = (&flap.scene.mechanism, flap.scene.stop.opening);
    assert!(follow_opening(&flap.robot, mechanism, &flap.q0, opening, &options).is_ok());
    let arm = ArmShapes::new(&flap.robot).unwrap();
    let near = obstacles(&flap.scene).unwrap();
    let failure = placement_path(&flap.robot, (&arm, &near), &flap.scene, &flap.q0, &options).unwrap_err();
    assert!(
        matches!(failure.problem, PathProblem::Clearance { link: 4, .. }) && failure.opening > 0.0,
        "{failure}"
    );
    let door = setup("door.toml", &[]);
    let near = obstacles(&door.scene).unwrap();
    let reach = placement_path(&door.robot, (&arm, &near), &door.scene, &door.q0, &options);
    assert!(reach.is_ok(), "{reach:?}");
}

#[test]
fn a_start_pose_inside_a_wall_is_refused_naming_the_link_and_the_wall() {
    let scene = root().join("tests/invalid/start_inside_wall.toml");
    let (code, _, stderr) = mechlab(&["check", scene.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("robot.initial_q: the start it leads to intersects: link 'lwr_link_3' is inside 'wall'"),
        "{stderr}"
    );
    // Without the seed, every start that reaches the handle passes through the wall.
    let text = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("initial_q = ", "# initial_q = ");
    let unseeded = scratch("start_inside_wall").join("unseeded.toml");
    std::fs::write(&unseeded, text).unwrap();
    let (code, _, stderr) = mechlab(&["check", unseeded.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("mechanism.handle: every start"), "{stderr}");
    assert!(stderr.contains("is inside 'wall'"), "{stderr}");
}

/// The least distance between any collision shape of link `i` and any of link `j`
/// at the link poses `links` (base first).
fn link_distance(arm: &ArmShapes, links: &[Isometry3<f64>], (i, j): (usize, usize)) -> f32 {
    let mut least = f32::MAX;
    for a in &arm.links[i] {
        for b in &arm.links[j] {
            let (pa, pb) = (parry_pose(&(links[i] * a.pose)), parry_pose(&(links[j] * b.pose)));
            least = least.min(
                parry3d::query::distance(&pa, a.shape.as_ref(), &pb, b.shape.as_ref())
                    .unwrap()
                    .distance,
            );
        }
    }
    least
}

/// The link poses (base first) of `s`'s arm at `q`.
fn link_poses(s: &Setup<7>, q: &JointVector<7>) -> Vec<Isometry3<f64>> {
    let poses = forward_kinematics(&s.robot, q);
    std::iter::once(poses.base).chain(poses.moving).collect()
}

/// The least distance between the hand (link 7) and the forearm (link 5) with the
/// wrist `lwr_a5` at `a5` [rad], over `lwr_a6` in 15 degree steps.
fn wrist_distance(s: &Setup<7>, arm: &ArmShapes, a5: f64) -> f32 {
    (0..24)
        .map(|k| {
            let mut q = JointVector::<7>::zeros();
            q[5] = a5;
            q[6] = (15.0 * k as f64 - 180.0).to_radians();
            link_distance(arm, &link_poses(s, &q), (7, 5))
        })
        .fold(f32::MAX, f32::min)
}

/// The wrist angle [deg] at which the hand first touches the forearm, `lwr_a5` turned
/// from 0 to its upper limit in 0.1 degree steps; `None` if they never touch.
fn wrist_first_touch(s: &Setup<7>) -> Option<f64> {
    let arm = ArmShapes::new(&s.robot).unwrap();
    let upper = s.robot.joints[5].upper.to_degrees();
    (0..)
        .map(|k| 0.1 * k as f64)
        .take_while(|deg| *deg <= upper)
        .find(|deg| wrist_distance(s, &arm, deg.to_radians()) <= 0.0)
}

/// The bundled LWR's link 5 and link 7 as plain cylinders (link 5 r 0.06 up to the
/// A5 axis, link 7 r 0.04), the shapes before the forearm narrowed towards the wrist.
fn cylinder_wrist(urdf: String) -> String {
    let replaced = |urdf: &str, name: &str, with: &dyn Fn(&str) -> String| {
        let start = urdf.find(&format!("<link name=\"{name}\">")).unwrap();
        let end = start + urdf[start..].find("</link>").unwrap();
        format!("{}{}{}", &urdf[..start], with(&urdf[start..end]), &urdf[end..])
    };
    let forearm = |_: &str| {
        "<link name=\"lwr_link_5\">\n<inertial><origin xyz=\"0 0.01 0.095\"/><mass value=\"1.7\"/>\
        <inertia ixx=\"0.006644\" ixy=\"0\" ixz=\"0\" iyy=\"0.006644\" iyz=\"0\" izz=\"0.003060\"/></inertial>\
        <collision><origin xyz=\"0 0 0.095\"/><geometry><cylinder radius=\"0.06\" length=\"0.19\"/></geometry></collision>\n"
            .to_string()
    };
    let hand = |link: &str| link.replace("radius=\"0.0315\"", "radius=\"0.04\"");
    replaced(&replaced(&urdf, "lwr_link_5", &forearm), "lwr_link_7", &hand)
}

#[test]
fn the_hand_meets_the_forearm_inside_the_wrist_limit_only_with_the_cylinder_wrist() {
    // The forearm narrows below the A5 housing and the flange is the ISO 9409-1-A50
    // flange: the hand stays off the forearm over the whole range of A5. The cylinder
    // wrist met it at 109.7 degrees, inside the 120 degree limit.
    let s = setup("drawer_vertical.toml", &[]);
    assert_eq!(wrist_first_touch(&s), None);
    let arm = ArmShapes::new(&s.robot).unwrap();
    let upper = s.robot.joints[5].upper;
    let at_limit = wrist_distance(&s, &arm, upper);
    assert!((0.007..0.009).contains(&at_limit), "{at_limit} m at the limit");
    // Inside the joint-limit level's margin the pair is at least half the safety distance apart.
    let margin = s.scene.controller.joint_limit_margin;
    let held = wrist_distance(&s, &arm, upper - margin);
    assert!(
        held >= 0.5 * s.scene.controller.safety_distance as f32,
        "{held} m at the margin"
    );

    let dir = scratch("cylinder_wrist");
    let old = prepared(&arm_scene(&dir, cylinder_wrist), &[]);
    let touch = wrist_first_touch(&old).expect("the cylinder wrist never touched");
    assert!((touch - 109.7).abs() < 0.15, "first touch at {touch} degrees");
}

#[test]
fn a_self_collision_between_the_forearm_and_the_upper_arm_is_detected() {
    // The LWR's elbow limit (A3, 120 degrees) keeps the forearm (links 4 and 5) off the
    // upper arm (links 2 and 3); a copy of the arm whose elbow folds to 170 degrees
    // folds them onto each other.
    let s = setup("drawer_vertical.toml", &[]);
    let arm = ArmShapes::new(&s.robot).unwrap();
    let mut folded = s.q0;
    folded[3] = s.robot.joints[3].lower;
    let clear = link_distance(&arm, &link_poses(&s, &folded), (5, 3)).min(link_distance(
        &arm,
        &link_poses(&s, &folded),
        (4, 2),
    ));
    assert!(clear > 0.05, "{clear} m");

    let dir = scratch("folding_elbow");
    let path = arm_scene(&dir, |urdf| {
        let (range, wider) = (
            "lower=\"-2.094395\" upper=\"2.094395\"",
            "lower=\"-2.967060\" upper=\"2.967060\"",
        );
        let at = urdf.find("<joint name=\"lwr_a3\"").unwrap();
        let limit = at + urdf[at..].find(range).unwrap();
        format!("{}{wider}{}", &urdf[..limit], &urdf[limit + range.len()..])
    });
    let s = prepared(&path, &["mechanism.frame=false"]);
    let arm = ArmShapes::new(&s.robot).unwrap();
    folded = s.q0;
    folded[3] = s.robot.joints[3].lower;
    folded[5] = -1.0;
    let links = link_poses(&s, &folded);
    let overlap = [(4, 2), (5, 2), (5, 3)].map(|pair| link_distance(&arm, &links, pair));
    assert!(overlap.iter().any(|d| *d <= 0.0), "{overlap:?}");
    // In the simulation: the arm, let go of the drawer, folds its elbow and turns its
    // hand (A5) away from the shoulder.
    #[derive(Clone)]
    struct Fold(Diagnostics, f64);
    impl Controller<7> for Fold {
        fn tick(&mut self, _m: &Measurement<7>, q_v: &mut JointVector<7>) -> Result<(), ControlError> {
            q_v[3] = (q_v[3] - 0.001).max(self.1);
            q_v[5] = (q_v[5] - 0.001).max(-1.0);
            Ok(())
        }
        fn diagnostics(&self) -> &Diagnostics {
            &self.0
        }
    }
    let fold = Fold(Diagnostics::new(Vector3::z()), s.robot.joints[3].lower);
    let mut run = Run::with_controller(&s, Box::new(fold));
    run.world_mut().release_grasp();
    let mut pair = None;
    for _ in 0..3000 {
        if let Some(c) = run.advance().sample.contacts.strongest {
            pair = Some(mechlab::run::contact_pair(&s, &c));
            break;
        }
    }
    let pair = pair.expect("the forearm never touched the upper arm");
    let forearm = ["lwr_link_4", "lwr_link_5"];
    let upper_arm = ["lwr_link_2", "lwr_link_3"];
    let named = |a: &[&str], b: &[&str]| {
        pair.split_once(" / ")
            .is_some_and(|(x, y)| a.contains(&x) && b.contains(&y))
    };
    assert!(named(&forearm, &upper_arm) || named(&upper_arm, &forearm), "{pair}");
}
