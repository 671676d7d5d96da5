//! Contacts: colliders from the descriptions and the environment, the filters of
//! what may touch, the contact metrics and stop rule, the start-pose check and the
//! collision-avoidance rows.

mod common;

use std::path::{Path, PathBuf};

use common::{mechlab, root, scratch, setup, seven};
use mechlab::commands::prepare;
use mechlab::control::{ControlError, Controller, Diagnostics, Measurement};
use mechlab::robot::{JointVector, forward_kinematics};
use mechlab::run::{NoObserver, Outcome, Run, run};
use mechlab::scene::Override;
use mechlab::scene::collide::{ArmShapes, first_intersection, obstacles, parry_pose};
use mechlab::setup::Setup;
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
    let touching = |i: usize| {
        let (a, b) = (&arm.links[i][0], &arm.links[i + 1][0]);
        parry3d_touch(&(links[i] * a.pose), a, &(links[i + 1] * b.pose), b)
    };
    assert!(
        (1..6).all(touching),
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

fn parry3d_touch(
    pa: &Isometry3<f64>,
    a: &mechlab::scene::collide::PlacedShape,
    pb: &Isometry3<f64>,
    b: &mechlab::scene::collide::PlacedShape,
) -> bool {
    let distance =
        parry3d::query::distance(&parry_pose(pa), a.shape.as_ref(), &parry_pose(pb), b.shape.as_ref()).unwrap();
    distance.distance < 1e-3
}

#[test]
fn the_wrist_turning_into_the_forearm_ends_with_contact_without_avoidance_and_opens_with_it() {
    // The cabinet door's opening turns the tool about the handle until link 7 meets
    // link 5 (the rigid grasp makes the tool turn with the door); the posture task
    // keeps that contact near 60 N, so the stop here is at 30 N.
    let stop = "stop.max_contact_force=30";
    let without = run(
        &setup("cabinet_door.toml", &["controller.collision_avoidance=false", stop]),
        &mut NoObserver,
        None,
    )
    .unwrap();
    assert_eq!(without.outcome, Outcome::Aborted, "{without:?}");
    let reason = without.abort_reason.clone().unwrap_or_default();
    assert!(reason.starts_with("contact: lwr_link_5 / lwr_link_7"), "{reason}");
    let with = run(&setup("cabinet_door.toml", &[stop]), &mut NoObserver, None).unwrap();
    assert_eq!(with.outcome, Outcome::Opened, "{with:?}");
    assert_eq!(with.first_contact, None, "{with:?}");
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

#[test]
fn a_self_collision_between_the_forearm_and_the_hand_is_detected() {
    // Bending the wrist (joint 6) folds the hand (link 7) back onto the forearm (link 5);
    // the LWR's elbow limit keeps the forearm off the upper arm (link 3).
    let s = setup("drawer_vertical.toml", &[]);
    let arm = ArmShapes::new(&s.robot).unwrap();
    let touching = |q: &JointVector<7>, (i, j): (usize, usize)| {
        let poses = forward_kinematics(&s.robot, q);
        let links: Vec<Isometry3<f64>> = std::iter::once(poses.base).chain(poses.moving).collect();
        let (a, b) = (&arm.links[i][0], &arm.links[j][0]);
        parry3d_touch(&(links[i] * a.pose), a, &(links[j] * b.pose), b)
    };
    assert!(!touching(&s.q0, (5, 7)));
    let mut bent = s.q0;
    bent[5] = 2.0;
    assert!(touching(&bent, (5, 7)));
    let mut folded = s.q0;
    folded[3] = s.robot.joints[3].lower;
    assert!(!touching(&folded, (3, 5)));
    // In the simulation: the arm, let go of the drawer, bends its wrist onto its forearm.
    #[derive(Clone)]
    struct Bend(Diagnostics);
    impl Controller<7> for Bend {
        fn tick(&mut self, _m: &Measurement<7>, q_v: &mut JointVector<7>) -> Result<(), ControlError> {
            q_v[5] = (q_v[5] + 0.001).min(2.0);
            Ok(())
        }
        fn diagnostics(&self) -> &Diagnostics {
            &self.0
        }
    }
    let mut run = Run::with_controller(&s, Box::new(Bend(Diagnostics::new(Vector3::z()))));
    run.world_mut().release_grasp();
    let mut pair = None;
    for _ in 0..2000 {
        if let Some(c) = run.advance().sample.contacts.strongest {
            pair = Some(mechlab::run::contact_pair(&s, &c));
            break;
        }
    }
    let pair = pair.expect("the hand never touched the forearm");
    assert!(
        pair == "lwr_link_5 / lwr_link_7" || pair == "lwr_link_7 / lwr_link_5",
        "{pair}"
    );
}
