//! Rerun recordings (`--record`): what a decoded recording holds, that it agrees
//! with the run's summary, that recording leaves the run's numbers alone, and
//! the errors of the recording flags.

mod common;

use common::{chunks_of, decode_file, event_texts, mechlab, recording_chunks, scalar_series, scene, series};

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use mechlab::commands::prepare;
use mechlab::record::{DEFAULT_RATE_HZ, EVENTS, Recorder, STEP};
use mechlab::run::{Summary, run};
use mechlab::scene::Override;
use rerun::log::Chunk;
use rerun::{StoreKind, Transform3D};

/// A short run: enough steps for several plot batches and 3D frames.
const SHORT: &str = "sim.duration=2";

fn output(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("recording-{}-{name}", std::process::id()))
}

fn entity_paths(chunks: &[Chunk]) -> BTreeSet<String> {
    chunks.iter().map(|c| c.entity_path().to_string()).collect()
}

/// How many times the entity at `path` was moved (temporal transforms).
fn transform_count(chunks: &[Chunk], path: &str) -> usize {
    let component = Transform3D::descriptor_translation().component;
    chunks_of(chunks, path)
        .filter(|c| !c.is_static())
        .map(|c| c.iter_component_indices(STEP.into(), component).count())
        .sum()
}

fn rms(values: &[(i64, f64)]) -> f64 {
    (values.iter().map(|(_, v)| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

fn assert_relative_eq(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300),
        "{what}: {a} vs {b}"
    );
}

/// The f_perp series have one sample per control step, and their RMS is the summary's.
fn assert_f_perp_matches(chunks: &[Chunk], steps: u64, rms_estimated: f64, rms_measured: f64) {
    for (path, expected) in [
        ("/plots/f_perp/estimated", rms_estimated),
        ("/plots/f_perp/measured", rms_measured),
    ] {
        let values = scalar_series(chunks, path);
        assert_eq!(values.len() as u64, steps, "{path}: samples vs steps");
        assert!(
            values.iter().enumerate().all(|(i, (step, _))| *step == i as i64),
            "{path}: not one sample at each step 0..{steps}"
        );
        assert_relative_eq(rms(&values), expected, path);
    }
}

fn run_in_memory(scene_name: &str, sets: &[&str]) -> (Summary, Vec<Chunk>, mechlab::setup::Setup<7>) {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let setup = common::seven(prepare(&scene(scene_name), &overrides).unwrap());
    let (mut recorder, storage) = Recorder::memory(&setup, DEFAULT_RATE_HZ).unwrap();
    let summary = run(&setup, &mut recorder, None).unwrap();
    (summary, recording_chunks(storage.take()), setup)
}

#[test]
fn recording_holds_the_scene_the_plots_and_the_events() {
    let (summary, chunks, setup) = run_in_memory("microwave.toml", &["sim.duration=8"]);
    let paths = entity_paths(&chunks);
    let mut expected: Vec<String> = [
        "/world",
        "/world/mechanism/frame",
        "/world/mechanism/axis",
        "/world/mechanism/moving",
        "/world/mechanism/moving/part",
        "/world/mechanism/moving/handle",
        "/world/forces/estimated",
        "/world/forces/measured",
        "/world/tangent/estimated",
        "/world/tangent/true",
        "/world/handle_path",
        "/plots/f_perp/estimated",
        "/plots/f_perp/measured",
        "/plots/f_along_d/estimated",
        "/plots/f_along_d/measured",
        "/plots/opening",
        "/plots/q",
        "/plots/q_v",
        "/plots/tau",
        EVENTS,
    ]
    .map(String::from)
    .to_vec();
    for link in setup.robot.links() {
        expected.push(format!("/world/robot/{}", link.name));
        expected.extend((0..link.visuals.len()).map(|k| format!("/world/robot/{}/visual_{k}", link.name)));
    }
    let levels = 5; // hierarchical with joint centring: joint limits, force, twist, alignment, null space
    expected.extend((1..=levels).map(|l| format!("/plots/task_error/level_{l}")));
    for path in &expected {
        assert!(paths.contains(path), "{path} missing from {paths:?}");
    }
    assert!(!paths.contains(&format!("/plots/task_error/level_{}", levels + 1)));

    assert_f_perp_matches(
        &chunks,
        summary.steps,
        summary.rms_f_perp_estimated,
        summary.rms_f_perp_measured,
    );
    // The 3D state: at the start, every 1/30 s, and the final state; the other plots
    // with every 3D frame after the start.
    let frame_every = (1.0 / (DEFAULT_RATE_HZ * setup.scene.sim.dt)).round() as u64;
    let frames = 1 + summary.steps / frame_every + u64::from(!summary.steps.is_multiple_of(frame_every));
    for path in ["/plots/q", "/plots/q_v", "/plots/tau"] {
        let rows = series(&chunks, path);
        assert_eq!(rows.len() as u64, frames - 1, "{path}");
        assert!(
            rows.iter().all(|(step, _)| {
                let steps = *step as u64 + 1;
                steps.is_multiple_of(frame_every) || steps == summary.steps
            }),
            "{path}: a row off the 3D frames"
        );
        assert!(
            rows.iter().all(|(_, joints)| joints.len() == 7),
            "{path}: one value per joint"
        );
    }
    let opening = scalar_series(&chunks, "/plots/opening");
    assert!(opening.last().unwrap().1 > 0.03, "the door should be past its latch");

    let link = format!("/world/robot/{}", setup.robot.links()[3].name);
    assert_eq!(transform_count(&chunks, &link) as u64, frames, "{link}");
    assert_eq!(transform_count(&chunks, "/world/mechanism/moving") as u64, frames);

    let events = event_texts(&chunks);
    assert_eq!(events.len(), 3, "{events:?}");
    assert!(events[0].starts_with("start pose reached"), "{events:?}");
    assert!(events[1].starts_with("latch released"), "{events:?}");
    assert!(events[2].starts_with("timeout"), "{events:?}");
}

/// Size of the recording of `microwave` over `duration` seconds, and its step count.
fn microwave_recording(duration: &str) -> (u64, u64) {
    let rrd = output(&format!("microwave-{duration}.rrd"));
    let set = format!("sim.duration={duration}");
    let (_, stdout, stderr) = mechlab(&[
        "run",
        scene("microwave.toml").to_str().unwrap(),
        "--set",
        &set,
        "--json",
        "--record",
        rrd.to_str().unwrap(),
    ]);
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap_or_else(|_| panic!("{stderr}"));
    let size = std::fs::metadata(&rrd).unwrap().len();
    std::fs::remove_file(&rrd).unwrap();
    (size, summary["steps"].as_u64().unwrap())
}

#[test]
fn a_recording_costs_at_most_100_bytes_per_step_at_the_default_rate() {
    // The difference of two runs leaves out what is logged once (meshes, blueprint).
    let (short, short_steps) = microwave_recording("0.5");
    let (long, long_steps) = microwave_recording("8");
    let per_step = (long - short) as f64 / (long_steps - short_steps) as f64;
    assert!(per_step <= 100.0, "{per_step:.1} bytes per step");
}

#[test]
fn recorded_file_decodes_and_agrees_with_the_json_summary() {
    let rrd = output("short.rrd");
    let (code, stdout, stderr) = mechlab(&[
        "run",
        scene("drawer_vertical.toml").to_str().unwrap(),
        "--set",
        SHORT,
        "--json",
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "a 2 s run times out: {stderr}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let msgs = decode_file(&rrd);
    assert!(
        msgs.iter().any(|m| m.store_id().kind() == StoreKind::Blueprint),
        "the file holds no blueprint"
    );
    let chunks = recording_chunks(msgs);
    assert_f_perp_matches(
        &chunks,
        summary["steps"].as_u64().unwrap(),
        summary["rms_f_perp_estimated"].as_f64().unwrap(),
        summary["rms_f_perp_measured"].as_f64().unwrap(),
    );
    std::fs::remove_file(&rrd).unwrap();
}

#[test]
fn an_aborted_run_leaves_a_complete_recording_with_the_reason() {
    let rrd = output("aborted.rrd");
    let (code, stdout, stderr) = mechlab(&[
        "run",
        scene("drawer_vertical.toml").to_str().unwrap(),
        "--set",
        "stop.max_force=5",
        "--json",
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(summary["outcome"], "aborted");
    let chunks = recording_chunks(decode_file(&rrd));
    let events = event_texts(&chunks);
    assert!(
        events
            .last()
            .unwrap()
            .starts_with("aborted: blocked: the force the robot exerts reached"),
        "{events:?}"
    );
    assert_eq!(
        scalar_series(&chunks, "/plots/f_perp/measured").len() as u64,
        summary["steps"].as_u64().unwrap()
    );
    std::fs::remove_file(&rrd).unwrap();
}

/// The `--json` summary without its wall time.
fn json_without_wall_time(stdout: &str) -> serde_json::Value {
    let mut value: serde_json::Value = serde_json::from_str(stdout).unwrap();
    value
        .as_object_mut()
        .unwrap()
        .remove("wall_time_s")
        .expect("a wall time");
    value
}

#[test]
fn recording_does_not_change_the_run() {
    let rrd = output("unchanged.rrd");
    let scene = scene("door.toml");
    let args = ["run", scene.to_str().unwrap(), "--set", "sim.duration=3", "--json"];
    let (_, plain, _) = mechlab(&args);
    let mut recorded_args = args.to_vec();
    recorded_args.extend(["--record", rrd.to_str().unwrap(), "--record-rate", "1000"]);
    let (_, recorded, stderr) = mechlab(&recorded_args);
    assert!(rrd.exists(), "{stderr}");
    assert_eq!(json_without_wall_time(&plain), json_without_wall_time(&recorded));
    std::fs::remove_file(&rrd).unwrap();
}

#[test]
fn recording_flags_are_checked_before_simulating() {
    let scene = scene("drawer_vertical.toml");
    let scene = scene.to_str().unwrap();
    let missing_dir = output("no-such-dir").join("run.rrd");
    let (code, stdout, stderr) = mechlab(&["run", scene, "--record", missing_dir.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stdout.is_empty(), "simulated anyway: {stdout}");
    let expected = format!("error: {}: --record: cannot create: ", missing_dir.display());
    assert!(stderr.starts_with(&expected), "{stderr}");

    let rrd = output("rate.rrd");
    for rate in ["0", "-5", "inf", "NaN"] {
        let (code, stdout, stderr) = mechlab(&["run", scene, "--record", rrd.to_str().unwrap(), "--record-rate", rate]);
        assert_eq!(code, 2, "rate {rate}: {stderr}");
        assert!(stdout.is_empty(), "rate {rate}: simulated anyway");
        let expected = format!("error: {}: --record-rate: ", rrd.display());
        assert!(stderr.starts_with(&expected), "rate {rate}: {stderr}");
        assert!(!rrd.exists(), "rate {rate}: wrote a recording");
    }

    let (code, _, stderr) = mechlab(&["run", scene, "--record-rate", "10"]);
    assert_eq!(code, 2, "--record-rate without --record: {stderr}");
}

#[test]
fn an_invalid_scene_writes_no_recording() {
    let rrd = output("invalid.rrd");
    let scene = scene("drawer_vertical.toml");
    let (code, _, stderr) = mechlab(&[
        "run",
        scene.to_str().unwrap(),
        "--set",
        "mechanism.mass=-1",
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("mechanism.mass"), "{stderr}");
    assert!(!rrd.exists(), "a recording was written for an invalid scene");
}

/// The plots cover the whole run: every view's time axis is set to all of it
/// (the viewer's own default for a run over a minute is 30 s around the time
/// cursor). The outcome, with the opening in degrees for a door, stands as a
/// label in the 3D view at the run's end.
#[test]
fn plots_show_the_whole_run_and_the_3d_view_ends_with_the_outcome() {
    use rerun::Points3D;
    use rerun::blueprint::components::TimeRange;
    use rerun::external::re_sdk_types::blueprint::archetypes::TimeAxis;
    use rerun::external::re_sdk_types::datatypes::TimeRange as Range;
    use rerun::log::LogMsg;

    let setup = common::seven(prepare(&scene("door.toml"), &[Override::parse("sim.duration=1.5").unwrap()]).unwrap());
    let (mut recorder, storage) = Recorder::memory(&setup, DEFAULT_RATE_HZ).unwrap();
    let summary = run(&setup, &mut recorder, None).unwrap();
    let msgs = storage.take();
    let blueprint: Vec<Chunk> = msgs
        .iter()
        .filter_map(|m| match m {
            LogMsg::ArrowMsg(store, arrow) if store.kind() == StoreKind::Blueprint => Chunk::from_arrow_msg(arrow).ok(),
            _ => None,
        })
        .collect();
    let paths = entity_paths(&blueprint);
    let views: Vec<&String> = paths
        .iter()
        .filter(|p| p.starts_with("/view/") && p.matches('/').count() == 2)
        .collect();
    // 7 plots, 2 3D views and the event log.
    assert_eq!(views.len(), 10, "{paths:?}");
    let component = TimeAxis::descriptor_view_range().component;
    for view in views {
        let axis = format!("{view}/TimeAxis");
        let ranges: Vec<TimeRange> = chunks_of(&blueprint, &axis)
            .flat_map(|c| {
                c.iter_component::<TimeRange>(component)
                    .flat_map(|row| row.to_vec())
                    .collect::<Vec<_>>()
            })
            .collect();
        assert_eq!(ranges, [TimeRange(Range::EVERYTHING)], "{axis}");
    }

    let chunks = recording_chunks(msgs);
    let labels = Points3D::descriptor_labels().component;
    let ends: Vec<(f64, String)> = chunks_of(&chunks, "/world/outcome")
        .flat_map(|c| {
            let times = c.iter_component_indices(mechlab::record::SIM_TIME.into(), labels);
            let texts = c.iter_component::<rerun::components::Text>(labels);
            times
                .zip(texts)
                .map(|((t, _), text)| (t.as_i64() as f64 * 1e-9, text[0].as_str().to_string()))
                .collect::<Vec<_>>()
        })
        .collect();
    let degrees = summary.opening * 180.0 / std::f64::consts::PI;
    let expected = format!("timeout after {:.1} s at {degrees:.1} deg", summary.sim_time);
    assert_eq!(ends.len(), 1, "{ends:?}");
    assert_eq!(ends[0].1, expected);
    assert!(
        (ends[0].0 - summary.sim_time).abs() < 1e-9,
        "{ends:?} at {}",
        summary.sim_time
    );
}
