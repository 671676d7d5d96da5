//! Arms other than the bundled 7-joint LWR: the joint count is a property of the
//! model, and the controller, impedance, trace, summary and recording follow it.

mod common;

use common::{mechlab, scratch, six_joint_scene, six_joint_setup};
use mechlab::run::{NoObserver, Outcome, run};

#[test]
fn a_six_joint_arm_lifts_the_vertical_drawer() {
    let s = six_joint_setup(&[]);
    let summary = run(&s, &mut NoObserver, None).unwrap();
    assert_eq!(summary.outcome, Outcome::Opened, "{summary:?}");
    assert_eq!(summary.q0.len(), 6);
    assert!(s.robot.within_limits(&s.q0, 0.0));
}

#[test]
fn a_six_joint_arm_has_no_null_space_below_exploration_and_orientation() {
    let s = six_joint_setup(&["sim.duration=0.2"]);
    let mut run = mechlab::run::Run::new(&s);
    let sample = run.advance().sample;
    let levels = &sample.diagnostics.levels[..sample.diagnostics.level_count];
    let ranks: Vec<usize> = levels.iter().map(|l| l.rank).collect();
    // No joint near a limit; wrench (3), twist about z_ee (1), swing (2) use all six
    // joints; centering gets none.
    assert_eq!(ranks, vec![0, 3, 1, 2, 0]);
}

#[test]
fn trace_json_and_check_follow_the_joint_count() {
    let dir = scratch("six-joint-outputs");
    let scene = six_joint_scene(&dir, "");
    let trace = dir.join("trace.csv");
    let (code, stdout, stderr) = mechlab(&[
        "run",
        scene.to_str().unwrap(),
        "--set",
        "sim.duration=0.05",
        "--json",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "a 0.05 s run times out: {stdout}{stderr}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(summary["q0"].as_array().unwrap().len(), 6, "{stdout}");
    let text = std::fs::read_to_string(&trace).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for prefix in ["q", "qv", "qd", "tau"] {
        assert!(header.contains(&format!("{prefix}5").as_str()), "{header:?}");
        assert!(!header.contains(&format!("{prefix}6").as_str()), "{header:?}");
    }
    assert_eq!(header.len(), 1 + 4 * 6 + 25);
    assert!(text.lines().skip(1).all(|row| row.split(',').count() == header.len()));

    let (code, stdout, _) = mechlab(&["check", scene.to_str().unwrap()]);
    assert_eq!(code, 0);
    let q0 = stdout.split("q0 = [").nth(1).unwrap().trim_end().trim_end_matches(']');
    assert_eq!(q0.split(", ").count(), 6, "{stdout}");
}

#[test]
fn per_joint_keys_take_as_many_numbers_as_the_arm_has_joints() {
    let dir = scratch("six-joint-keys");
    let scene = six_joint_scene(&dir, "");
    let path = scene.to_str().unwrap();
    let short = "sim.duration=0.001";
    let (code, _, stderr) = mechlab(&[
        "run",
        path,
        "--set",
        short,
        "--set",
        "robot.stiffness=[100, 100, 100, 80, 60, 40]",
    ]);
    assert_eq!(code, 1, "a valid 1 ms run times out: {stderr}");
    for (key, value) in [
        ("robot.stiffness", "[100, 100, 100, 100, 80, 60, 40]"),
        ("robot.initial_q", "[0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]"),
    ] {
        let (code, _, stderr) = mechlab(&["run", path, "--set", short, "--set", &format!("{key}={value}")]);
        assert_eq!(code, 2, "{key}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: {path}: {key}: ")) && stderr.contains("6 numbers"),
            "{stderr}"
        );
    }
}
