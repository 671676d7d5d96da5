//! Mechanisms written from the docs alone, with no controller keys: they open on
//! the first run with the defaults (the velocity filter, `controller.min_speed`, the
//! time budget rule of docs/scene-format.md), and a timeout says how far it got.

mod common;

use std::path::PathBuf;

fn scene(name: &str) -> PathBuf {
    common::root().join("tests/unknown_scenes").join(name)
}

/// The `--json` summary of `mechlab run` on `path` with `sets`, and its exit code.
fn run_json(path: &std::path::Path, sets: &[&str]) -> (i32, serde_json::Value) {
    let mut args = vec!["run", path.to_str().unwrap(), "--json"];
    for set in sets {
        args.extend(["--set", set]);
    }
    let (code, stdout, stderr) = common::mechlab(&args);
    let summary = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}{stderr}"));
    (code, summary)
}

fn opens_on_the_first_run(name: &str) {
    let (code, summary) = run_json(&scene(name), &[]);
    assert_eq!(summary["outcome"], "opened", "{name}: {summary}");
    assert_eq!(code, 0, "{summary}");
    let peak = summary["peak_force_measured"].as_f64().unwrap();
    assert!(peak < 50.0, "{name}: peak grasp force {peak} N");
}

#[test]
fn a_left_hinged_cabinet_door_opens() {
    opens_on_the_first_run("left_door.toml");
}

#[test]
fn a_top_hinged_flap_opens() {
    opens_on_the_first_run("top_flap.toml");
}

#[test]
fn a_latched_microwave_door_opens() {
    opens_on_the_first_run("latched_microwave.toml");
}

#[test]
fn the_drawer_of_a_self_written_sideboard_urdf_opens() {
    opens_on_the_first_run("sideboard_drawer.toml");
}

#[test]
fn the_door_of_a_self_written_sideboard_urdf_opens() {
    opens_on_the_first_run("sideboard_door.toml");
}

#[test]
fn a_10_kg_drawer_with_15_n_friction_opens_with_the_least_speed_and_creeps_without_it() {
    let path = scene("heavy_drawer.toml");
    let (_, default) = run_json(&path, &[]);
    assert_eq!(default["outcome"], "opened", "{default}");
    let (_, eq12) = run_json(&path, &["controller.min_speed=0"]);
    assert_eq!(eq12["outcome"], "timeout", "{eq12}");
    // Still moving at the end, slower than the default least speed of 10 mm/s,
    // with the pull just above the drawer's 15 N of friction.
    let speed = eq12["final_speed"].as_f64().unwrap();
    assert!(speed > 1e-3 && speed < 0.01, "final speed {speed} m/s");
    let pull = eq12["final_pull"].as_f64().unwrap();
    assert!(pull > 15.0 && pull < 25.0, "final pull {pull} N");
}

#[test]
fn a_timeout_says_its_final_speed_and_pull() {
    let path = common::scene("drawer.toml");
    let (code, summary) = run_json(&path, &["sim.duration=3"]);
    assert_eq!(code, 1, "{summary}");
    assert_eq!(summary["outcome"], "timeout", "{summary}");
    let speed = summary["final_speed"].as_f64().unwrap();
    let pull = summary["final_pull"].as_f64().unwrap();
    assert!(speed > 1e-3 && speed < 0.05, "{summary}");
    assert!(pull > 1.0 && pull < 20.0, "{summary}");
    let (_, stdout, _) = common::mechlab(&["run", path.to_str().unwrap(), "--set", "sim.duration=3"]);
    let expected = format!(
        "(speed along d over the last 2 s: {:.1} mm/s, pull {pull:.1} N)",
        speed * 1e3
    );
    assert!(stdout.contains(&expected), "{expected} not in {stdout}");
}

#[test]
fn check_takes_set_and_prints_the_start_margin_and_manipulability() {
    let path = common::scene("drawer_vertical.toml");
    let (code, stdout, stderr) = common::mechlab(&[
        "check",
        path.to_str().unwrap(),
        "--set",
        "robot.initial_q=[0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 2.967]",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("start chosen; along the opening: least joint-limit margin "),
        "{stdout}"
    );
    assert!(stdout.contains("least manipulability "), "{stdout}");
    let (_, given, _) = common::mechlab(&["check", path.to_str().unwrap()]);
    assert!(given.contains("start given;"), "{given}");
}

#[test]
fn a_gravity_opened_drawer_is_held_from_the_first_step() {
    use mechlab::run::{Run, Stepped};
    let s = common::seven(mechlab::commands::prepare(&scene("gravity_drawer.toml"), &[]).unwrap());
    // The drawer's weight along its opening: 4 kg x g x sin(37 deg).
    let load = 4.0 * 9.81 * 0.6;
    let mut run = Run::new(&s);
    let (mut first, mut outcome) = (0.0f64, None);
    while outcome.is_none() {
        let Stepped { sample, end, .. } = run.advance();
        if sample.t < 0.1 {
            first = first.max(sample.f_meas.norm());
        }
        outcome = end.map(|(o, _)| o);
    }
    assert!(
        first < 2.0 * load,
        "{first} N in the first 0.1 s against a static load of {load} N"
    );
    assert_eq!(outcome, Some(mechlab::run::Outcome::Opened));
}

#[test]
fn a_hinged_cabinet_beside_the_base_with_the_elbow_near_its_limit_at_the_start_opens() {
    let s = common::seven(mechlab::commands::prepare(&scene("side_cabinet.toml"), &[]).unwrap());
    let elbow = &s.robot.joints[3];
    let clearance = (s.q0[3] - elbow.lower).min(elbow.upper - s.q0[3]);
    assert!(clearance < 0.15, "the elbow starts {clearance} rad from its limit");
    let summary = mechlab::run::run(&s, &mut mechlab::run::NoObserver, None).unwrap();
    assert_eq!(summary.outcome, mechlab::run::Outcome::Opened, "{summary:?}");
}
