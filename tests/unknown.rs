//! Mechanisms nobody tuned for: the start pose is chosen without `initial_q`,
//! the joints stay off their limits, a blocked exploration ends as `blocked:`
//! well below the safety stop, and the velocity filter corrects a wrong first guess.

mod common;

use common::{scratch, setup, seven};
use mechlab::commands::prepare;
use mechlab::control::limits::{BlockedSettings, JointLimitLevel, JointLimitSettings, ProgressWatch};
use mechlab::robot::JointVector;
use mechlab::robot::{AnyRobot, robot_from_urdf};
use mechlab::run::{NoObserver, Outcome, Run, Stepped, run};
use mechlab::scene::BUNDLED_URDF;
use mechlab::scene::Override;
use mechlab::setup::SKIP_PATH_CHECK;
use nalgebra::{Isometry3, Vector3};

/// The margin a run ends at, at the latest: half the joint-limit level's margin (0.1 rad).
const LIMIT_CLEARANCE: f64 = 0.05;

#[test]
fn a_drawer_pulled_onto_a_joint_limit_ends_blocked_with_the_joint_clear_of_it() {
    // Pulled towards the base, the elbow (joint 4) folds onto its limit near 0.39 m.
    // `check` refuses 0.42 m; run with the path check bypassed (the test-only switch),
    // the controller must still end blocked with every joint clear of its limit.
    let dir = scratch("limit-drawer");
    let trace = dir.join("trace.csv");
    let drawer = common::scene("drawer.toml");
    let sets = ["mechanism.range=[0, 0.5]", "stop.opening=0.42", "sim.duration=120"];
    let with_sets = |command: &'static str| {
        let mut args = vec![command, drawer.to_str().unwrap()];
        for set in &sets {
            args.extend(["--set", *set]);
        }
        args
    };
    let (code, _, stderr) = common::mechlab_with_env(&with_sets("check"), &[(SKIP_PATH_CHECK, None)]);
    assert_eq!(code, 2, "refused by check without the switch: {stderr}");
    let mut args = with_sets("run");
    args.extend(["--json", "--trace", trace.to_str().unwrap()]);
    let (code, stdout, stderr) = common::mechlab_with_env(&args, &[(SKIP_PATH_CHECK, Some("1"))]);
    assert_eq!(code, 1, "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(summary["outcome"], "aborted", "{summary}");
    let reason = summary["abort_reason"].as_str().unwrap();
    assert!(reason.contains("blocked: joint 4 (lwr_a3)"), "{reason}");
    let robot = match robot_from_urdf(BUNDLED_URDF, "tcp", Isometry3::identity()).unwrap() {
        AnyRobot::Seven(robot) => robot,
        AnyRobot::Six(_) => unreachable!("the bundled LWR has 7 joints"),
    };
    let mut reader = csv::Reader::from_path(&trace).unwrap();
    let header = reader.headers().unwrap().clone();
    let mut closest = f64::INFINITY;
    for row in reader.records() {
        let row = row.unwrap();
        for (i, joint) in robot.joints.iter().enumerate() {
            let column = header.iter().position(|h| h == format!("q{i}")).unwrap();
            let q: f64 = row[column].parse().unwrap();
            closest = closest.min(q - joint.lower).min(joint.upper - q);
        }
    }
    assert!(
        closest >= LIMIT_CLEARANCE - 1e-3,
        "a joint came {closest} rad from its limit"
    );
}

#[test]
fn a_locked_latch_ends_blocked_below_30_n() {
    let summary = run(
        &setup("microwave.toml", &["mechanism.latch.release=1000"]),
        &mut NoObserver,
        None,
    )
    .unwrap();
    assert_eq!(summary.outcome, Outcome::Aborted, "{summary:?}");
    let reason = summary.abort_reason.as_deref().unwrap_or_default();
    assert!(reason.starts_with("blocked: "), "{reason}");
    assert!(summary.peak_force_measured < 30.0, "{summary:?}");
}

/// `drawer.toml` without its `initial_q`, written to a scratch folder.
fn drawer_without_initial_q(test: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::scene("drawer.toml")).unwrap();
    let text: String = text
        .lines()
        .filter(|l| !l.starts_with("initial_q"))
        .map(|l| format!("{l}\n"))
        .collect();
    let path = scratch(test).join("drawer.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_velocity_filter_corrects_a_first_guess_45_degrees_off_on_a_sliding_door() {
    let path = drawer_without_initial_q("sliding-door");
    for guess in ["[0.707107, -0.707107, 0.0]", "[-0.707107, -0.707107, 0.0]"] {
        // A door sliding sideways (-y) with 2 N friction and 2 N s/m damping.
        let sets = [
            "mechanism.handle=[0.5, 0.2, 0.4]".to_string(),
            "mechanism.axis=[0.0, -1.0, 0.0]".to_string(),
            "mechanism.friction=2".to_string(),
            "mechanism.damping=2".to_string(),
            format!("controller.estimator.direction={guess}"),
        ];
        let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
        let s = seven(prepare(&path, &overrides).unwrap());
        let mut run = Run::new(&s);
        let (mut corrected_at, mut worst_after) = (None, 0.0f64);
        let outcome = loop {
            let Stepped { sample, end, .. } = run.advance();
            let off = sample.d.angle(&sample.tangent).to_degrees();
            if corrected_at.is_none() && off < 2.0 {
                corrected_at = Some(sample.t);
            }
            if corrected_at.is_some() {
                worst_after = worst_after.max(off);
            }
            if let Some((outcome, _)) = end {
                break outcome;
            }
        };
        assert_eq!(outcome, Outcome::Opened, "guess {guess}");
        let corrected_at = corrected_at.expect("d came within 2 degrees of the guide");
        assert!(
            corrected_at < 3.0,
            "guess {guess}: corrected only after {corrected_at} s"
        );
        assert!(
            worst_after < 5.0,
            "guess {guess}: d strayed {worst_after} degrees afterwards"
        );
    }
}

#[test]
fn a_scene_without_initial_q_gets_a_start_pose_and_opens() {
    let path = drawer_without_initial_q("no-initial-q");
    let s = seven(prepare(&path, &[]).unwrap());
    assert!(s.robot.within_limits(&s.q0, 0.05), "{:?}", s.q0);
    let summary = run(&s, &mut NoObserver, None).unwrap();
    assert_eq!(summary.outcome, Outcome::Opened, "{summary:?}");
    assert_eq!(summary.q0.len(), 7);
}

#[test]
fn an_initial_q_whose_start_sits_on_a_joint_limit_is_replaced_by_a_chosen_start_that_opens() {
    // Joint 7 turns the tool about its own z axis, which the start pose leaves free:
    // seeded on its limit, the seed's start stays there, so the workbench's own is used.
    let path = common::scene("drawer_vertical.toml");
    let (code, stdout, stderr) = common::mechlab(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "robot.initial_q=[0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 2.967]",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let expected = format!(
        "note: {}: robot.initial_q: not used: the start it leads to lies ",
        path.display()
    );
    assert!(stderr.starts_with(&expected), "{stderr}");
    assert!(stderr.contains("joint 7 (lwr_a6)"), "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(summary["start"], "chosen", "{summary}");
    assert_eq!(summary["outcome"], "opened", "{summary}");
    let q7 = summary["q0"][6].as_f64().unwrap();
    assert!(q7 < 2.967 - 0.05, "joint 7 starts at {q7}");
}

#[test]
fn a_joint_far_from_its_limits_is_never_held_however_fast_the_levels_ask() {
    let s = setup("drawer.toml", &[]);
    let settings = JointLimitSettings { margin: 0.1, gain: 1.0 };
    let mid = s.robot.mid_range();
    // One period of a 1/dt wrench task can ask for tens of rad/s.
    let fast = JointVector::<7>::repeat(40.0);
    let mut level = JointLimitLevel::inactive();
    assert!(!level.activate_violations(&s.robot, &settings, &mid, &mid, &fast));
    assert!(level.first().is_none());
    // Within the margin of its bound (twice the margin of the limit), joint 4 is held.
    let mut near = mid;
    near[3] = s.robot.joints[3].upper - 0.15;
    assert!(level.activate_violations(&s.robot, &settings, &near, &near, &fast));
    assert_eq!(level.first(), Some((3, true)));
    let (_, rate) = level.level();
    assert!((rate[3] - 1.0 * (0.15 - 0.1)).abs() < 1e-12, "{}", rate[3]);
}

#[test]
fn a_pull_that_lifts_may_rise_by_the_lifted_weight_on_top_of_the_budget() {
    let settings = BlockedSettings {
        travel: 0.002,
        pull_rise: 25.0,
        held_time: 3.0,
        lift: Vector3::new(0.0, 0.0, 5.0 * 9.81),
    };
    let tool = Vector3::zeros();
    let blocked_at = |d: Vector3<f64>| {
        let mut watch = ProgressWatch::new(settings);
        (0..1000)
            .map(|i| i as f64 * 0.1)
            .find(|&pull| watch.update(pull, &tool, &d, pull, None).is_some())
            .unwrap()
    };
    // Horizontal: the budget; upwards at 30 degrees: half the weight on top.
    assert!((blocked_at(Vector3::x()) - 25.0).abs() < 0.11);
    let up = Vector3::new(30f64.to_radians().cos(), 0.0, 0.5);
    assert!((blocked_at(up) - (25.0 + 0.5 * 49.05)).abs() < 0.11);
    // Downwards the weight helps: no allowance.
    assert!((blocked_at(Vector3::new(up.x, 0.0, -0.5)) - 25.0).abs() < 0.11);
}

#[test]
fn the_lifted_mass_allowance_is_the_scene_key_blocked_lift_mass() {
    // A 3 kg drawer on a vertical guide needs its 29.4 N weight before it moves:
    // more than the 25 N budget, less than the budget plus 5 kg x g.
    let lifted = |mass: &str| {
        let sets = ["mechanism.mass=3", mass, "sim.duration=40"];
        run(&setup("drawer_vertical.toml", &sets), &mut NoObserver, None).unwrap()
    };
    let default = lifted("controller.blocked_lift_mass=5");
    assert_eq!(default.outcome, Outcome::Opened, "{default:?}");
    let none = lifted("controller.blocked_lift_mass=0");
    assert_eq!(none.outcome, Outcome::Aborted, "{none:?}");
    let reason = none.abort_reason.as_deref().unwrap_or_default();
    assert!(reason.starts_with("blocked: "), "{reason}");
    assert!(none.peak_force_measured < 30.0, "{none:?}");
}

#[test]
fn a_negative_lifted_mass_is_refused_naming_the_key() {
    let (code, _, stderr) = common::mechlab(&[
        "run",
        "scenes/drawer_vertical.toml",
        "--set",
        "controller.blocked_lift_mass=-1",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("controller.blocked_lift_mass"), "{stderr}");
}

/// The JSON summary of `mechlab run FILE --json`.
fn summary_of(path: &std::path::Path) -> serde_json::Value {
    let (_, stdout, stderr) = common::mechlab(&["run", path.to_str().unwrap(), "--json"]);
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}{stderr}"))
}

#[test]
fn generated_mechanisms_that_ended_blocked_at_the_start_or_at_the_safety_stop_open() {
    // Seed 1 #32 (a drawer tilted down, far out): every joint was held by the limit level
    // within 0.07 s. Seed 2 #19 (a latched door letting go): the pull ran away to the
    // safety stop; #138 (a sliding door, joint 6 held): a nearly singular level did.
    // #20 (a 4.6 kg drawer raised 38 degrees): blocked at the 25 N budget.
    let dir = scratch("generated-failures");
    for (seed, count, scenes) in [
        (1, 33, &["0032-drawer"][..]),
        (2, 139, &["0019-latched_door", "0020-drawer", "0138-sliding_door"][..]),
    ] {
        let out = dir.join(format!("seed{seed}"));
        let (code, stdout, stderr) = common::mechlab(&[
            "generate",
            "--count",
            &count.to_string(),
            "--seed",
            &seed.to_string(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{stdout}{stderr}");
        for name in scenes {
            let summary = summary_of(&out.join(format!("{name}.toml")));
            assert_eq!(summary["outcome"], "opened", "seed {seed} {name}: {summary}");
            let peak = summary["peak_force_measured"].as_f64().unwrap();
            assert!(peak < 50.0, "seed {seed} {name}: peak {peak} N");
        }
    }
}

#[test]
fn latched_doors_whose_self_motion_ran_to_the_safety_stop_open_well_below_it() {
    // Generated scenes (seed 9302, scenes 147 and 107) in which the joint-limit level held
    // a joint and the comply orientation, nearly singular in the null space left, swung
    // the arm's self-motion until the grasp force passed 100 N. The levels below the
    // exploration are now scaled to the joint-rate bounds instead.
    for name in ["latched_door_shoulder_near_limit", "latched_door_quick_release"] {
        let path = common::root()
            .join("tests/generated_failures")
            .join(format!("{name}.toml"));
        let summary = summary_of(&path);
        assert_eq!(summary["outcome"], "opened", "{name}: {summary}");
        let peak = summary["peak_force_measured"].as_f64().unwrap();
        assert!(peak < 40.0, "{name}: peak grasp force {peak} N");
    }
}
