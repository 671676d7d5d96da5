//! Bad input is refused clearly; unstable and unsafe runs stop and say why;
//! Ctrl-C ends a run cleanly; the same input gives the same numbers.

mod common;

use common::{
    RunBounds, assert_consistent_summary, decode_file, event_texts, mechlab, recording_chunks, root, scalar_series,
    scratch, setup, staged_size, wait_until,
};

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use mechlab::record::{DEFAULT_RATE_HZ, Recorder};
use mechlab::run::{NoObserver, Observers, Outcome, run};
use mechlab::trace::TraceWriter;
use proptest::prelude::*;

/// Each file in tests/invalid names, on its first line, the key its error must name.
#[test]
fn every_invalid_scene_exits_2_naming_its_key_and_writes_nothing() {
    let dir = root().join("tests/invalid");
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 30, "only {} invalid scenes", scenes.len());
    let out = scratch("corpus");
    for scene in &scenes {
        let text = std::fs::read_to_string(scene).unwrap();
        let key = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .expect("an # expect: line");
        let path = scene.to_str().unwrap();
        let expected = format!("error: {path}: {key}: ");
        let (code, _, stderr) = mechlab(&["check", path]);
        assert_eq!(code, 2, "{path}: check exited {code}: {stderr}");
        assert!(
            stderr.starts_with(&expected),
            "{path}: expected `{expected}...`, got {stderr}"
        );

        let trace = out.join("trace.csv");
        let rrd = out.join("run.rrd");
        let (code, stdout, stderr) = mechlab(&[
            "run",
            path,
            "--json",
            "--trace",
            trace.to_str().unwrap(),
            "--record",
            rrd.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{path}: run exited {code}: {stderr}");
        assert!(stderr.starts_with(&expected), "{path}: {stderr}");
        assert!(!stderr.contains("panicked"), "{path}: {stderr}");
        assert!(stdout.is_empty(), "{path}: printed {stdout}");
        assert!(!trace.exists(), "{path}: wrote a trace");
        assert!(!rrd.exists(), "{path}: wrote a recording");
    }
}

#[test]
fn bad_set_values_exit_2_naming_the_key() {
    let scene = root().join("scenes/drawer_vertical.toml");
    let path = scene.to_str().unwrap();
    for (set, key) in [
        ("controller.kappa=fast", "controller.kappa"),
        ("controller.kappa=-3", "controller.kappa"),
        ("controller.kappa", "controller.kappa"),
        ("mechanism.axis=[1, 0]", "mechanism.axis"),
        ("mechanism.mass.value=3", "mechanism.mass.value"),
        ("robot.initial_q=[0, 0, 0]", "robot.initial_q"),
        ("sim.dt=nan", "sim.dt"),
        ("controller.speling=1", "controller.speling"),
        ("controller.strategy=random", "controller.strategy"),
    ] {
        let (code, _, stderr) = mechlab(&["run", path, "--set", set]);
        assert_eq!(code, 2, "--set {set}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: {path}: {key}: ")),
            "--set {set}: {stderr}"
        );
    }
}

fn trace_rows(path: &Path) -> Vec<csv::StringRecord> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    assert_eq!(reader.headers().unwrap().len(), 54);
    reader.records().map(|r| r.expect("a well-formed row")).collect()
}

#[test]
fn an_unstable_simulation_stops_as_diverged_with_a_complete_trace_and_recording() {
    let dir = scratch("diverged");
    let trace = dir.join("trace.csv");
    let rrd = dir.join("run.rrd");
    // Scenes may not set a period this long (sim.dt is validated up to 0.002 s):
    // set past validation, it makes the stiff arm diverge.
    let mut unstable = setup("drawer_vertical.toml", &["robot.stiffness=5000", "stop.max_force=1e9"]);
    unstable.scene.sim.dt = 0.01;
    let mut trace_writer = TraceWriter::create(&trace, 7).unwrap();
    let mut recorder = Recorder::create(&rrd, &unstable, DEFAULT_RATE_HZ).unwrap();
    let summary = run(&unstable, &mut Observers(vec![&mut trace_writer, &mut recorder]), None).unwrap();
    assert_eq!(summary.outcome, Outcome::Diverged, "{summary:?}");
    assert!(
        summary.abort_reason.as_ref().is_some_and(|r| !r.is_empty()),
        "{summary:?}"
    );
    let steps = summary.steps;
    assert_eq!(trace_rows(&trace).len() as u64, steps);
    assert_recording_complete(&rrd, steps, "diverged: ");
}

/// The recording decodes to its end, has a sample per step and ends with the event.
fn assert_recording_complete(rrd: &Path, steps: u64, last_event: &str) {
    let chunks = recording_chunks(decode_file(rrd));
    for path in ["/plots/f_perp/estimated", "/plots/f_perp/measured"] {
        assert_eq!(scalar_series(&chunks, path).len() as u64, steps, "{path}");
    }
    let events = event_texts(&chunks);
    assert!(events.last().is_some_and(|e| e.starts_with(last_event)), "{events:?}");
}

#[test]
fn a_grasp_force_over_the_limit_aborts_the_run() {
    let summary = run(
        &setup("drawer_vertical.toml", &["stop.max_force=5"]),
        &mut NoObserver,
        None,
    )
    .unwrap();
    assert_eq!(summary.outcome, Outcome::Aborted);
    let reason = summary.abort_reason.unwrap();
    assert!(reason.contains("stop.max_force"), "{reason}");
    // The pull grows at 10 N/s: 5 N are reached after about half a second.
    assert!(
        (summary.sim_time - 0.5).abs() < 0.05,
        "aborted at {} s",
        summary.sim_time
    );
}

#[test]
fn torques_held_at_their_limits_abort_the_run() {
    let sets = [
        "mechanism.mass=40",
        "stop.max_force=2000",
        // Past the blocked detection, to the torque limits.
        "controller.blocked_pull=2000",
        "controller.kappa=50",
        "sim.duration=30",
    ];
    let summary = run(&setup("drawer_vertical.toml", &sets), &mut NoObserver, None).unwrap();
    assert_eq!(summary.outcome, Outcome::Aborted, "{summary:?}");
    let reason = summary.abort_reason.unwrap();
    assert!(reason.contains("torque held at its limit"), "{reason}");
}

#[test]
fn ctrl_c_ends_a_run_cleanly_with_exit_130() {
    let dir = scratch("interrupt");
    let trace = dir.join("trace.csv");
    let rrd = dir.join("run.rrd");
    let scene = root().join("scenes/door.toml");
    // At dt 1e-4 the door needs over 100,000 steps to open: the run is long by construction.
    let mut child = Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--json",
            "--trace",
            trace.to_str().unwrap(),
        ])
        .args([
            "--record",
            rrd.to_str().unwrap(),
            "--set",
            "sim.duration=3000",
            "--set",
            "sim.dt=0.0001",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Ready once the staged trace holds rows: the step loop runs.
    let pid = child.id();
    wait_until(&mut child, "the trace's first rows", || {
        staged_size(&trace, pid) > 16_384
    });
    let status = Command::new("kill").args(["-INT", &pid.to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["outcome"], "aborted");
    assert_eq!(summary["abort_reason"], "interrupted by the user");
    assert!(summary["time_to_open"].is_null());
    let rows = trace_rows(&trace);
    let steps = summary["steps"].as_u64().unwrap();
    assert!(steps > 0);
    assert_eq!(rows.len() as u64, steps, "the trace stops short of the last step");
    assert!(rows.iter().all(|r| r.len() == 54));
    let sim_time = summary["sim_time"].as_f64().unwrap();
    assert!((sim_time - steps as f64 * 1e-4).abs() < 1e-9, "{summary}");
    assert_recording_complete(&rrd, steps, "aborted: interrupted by the user");
}

/// The JSON summary without the measured wall time.
fn numbers(stdout: &str) -> serde_json::Value {
    let mut summary: serde_json::Value = serde_json::from_str(stdout).unwrap();
    summary.as_object_mut().unwrap().remove("wall_time_s");
    summary
}

#[test]
fn the_same_input_gives_bit_identical_summaries_and_traces() {
    let dir = scratch("determinism");
    let scene = root().join("scenes/microwave.toml");
    let mut outputs = Vec::new();
    for i in 0..2 {
        let trace = dir.join(format!("trace{i}.csv"));
        let (code, stdout, stderr) = mechlab(&[
            "run",
            scene.to_str().unwrap(),
            "--json",
            "--trace",
            trace.to_str().unwrap(),
            "--set",
            "sim.duration=8",
            "--set",
            "controller.kappa=12",
        ]);
        assert_eq!(code, 1, "{stderr}");
        outputs.push((numbers(&stdout), std::fs::read(&trace).unwrap()));
    }
    assert_eq!(outputs[0].0, outputs[1].0);
    assert!(outputs[0].1 == outputs[1].1, "the traces differ");
}

/// A scene text with the given values in its numeric and choice fields.
#[allow(clippy::too_many_arguments)]
fn scene_text(
    mass: f64,
    friction: f64,
    damping: f64,
    spring: f64,
    kappa: f64,
    stiffness: f64,
    strategy: &str,
    revolute: bool,
    compliant: bool,
    latch: Option<(f64, f64)>,
) -> String {
    let mechanism = if revolute {
        "kind = \"revolute\"\naxis = [0.0, 0.0, 1.0]\nhinge = [0.85, -0.5, 0.6]\nhandle = [0.85, 0.0, 0.6]\nrange = [0.0, 1.2]"
    } else {
        "kind = \"prismatic\"\naxis = [0.0, 0.0, 1.0]\nhandle = [0.55, 0.0, 0.25]\nrange = [0.0, 0.3]"
    };
    let grasp = if compliant {
        "kind = \"compliant\"\nlinear_stiffness = 5000.0\nangular_stiffness = 50.0"
    } else {
        "kind = \"rigid\""
    };
    let latch = latch
        .map(|(release, engage)| format!("\n[mechanism.latch]\nrelease = {release}\nengage = {engage}\n"))
        .unwrap_or_default();
    format!(
        "name = \"random\"\n[sim]\nduration = 0.2\n[robot]\ninitial_q = [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]\n\
         stiffness = {stiffness}\n[mechanism]\n{mechanism}\nmass = {mass}\nfriction = {friction}\n\
         damping = {damping}\nspring = {spring}\n{latch}[grasp]\n{grasp}\n[controller]\nstrategy = \"{strategy}\"\n\
         kappa = {kappa}\n[controller.estimator]\nkind = \"velocity_filter\"\n"
    )
}

/// Writes `text` as a scene file and runs it from the command line:
/// (exit code, stdout, stderr, the file's path).
fn run_text(text: &str) -> (i32, String, String, String) {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = scratch(&format!("random-{call}"));
    let path = dir.join("random.toml");
    std::fs::write(&path, text).unwrap();
    let path = path.to_str().unwrap().to_string();
    let (code, stdout, stderr) = mechlab(&["run", &path, "--json"]);
    std::fs::remove_dir_all(&dir).unwrap();
    (code, stdout, stderr, path)
}

/// The key an `error: <file>: <key>: <reason>` line names; fails unless the line has that form.
fn error_key<'a>(stderr: &'a str, path: &str) -> &'a str {
    assert_eq!(stderr.lines().count(), 1, "not one line: {stderr}");
    let rest = stderr
        .strip_prefix(&format!("error: {path}: "))
        .unwrap_or_else(|| panic!("not `error: {path}: ...`: {stderr}"));
    let (key, reason) = rest.split_once(": ").unwrap_or_else(|| panic!("no reason: {stderr}"));
    assert!(!reason.trim().is_empty(), "{stderr}");
    key
}

/// The bounds of a run of [`scene_text`].
fn bounds(revolute: bool) -> RunBounds {
    let end = if revolute { 1.2 } else { 0.3 };
    RunBounds {
        dt: 0.001,
        duration: 0.2,
        range: [0.0, end],
        stop_opening: end,
    }
}

/// The dotted key of each `key = value` line of `text`: (line index, key).
fn dotted_keys(text: &str) -> Vec<(usize, String)> {
    let mut table = String::new();
    let mut keys = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            table = header.to_string();
        } else if let Some((key, _)) = line.split_once(" = ") {
            let full = if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            keys.push((i, full));
        }
    }
    keys
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Valid values run to a summary consistent with the scene and the exit code;
    /// values at the edge may be refused, but naming a key the scene sets.
    #[test]
    fn random_valid_scenes_run_to_consistent_summaries(
        mass in 0.05f64..30.0,
        friction in 0.0f64..50.0,
        damping in 0.0f64..50.0,
        spring in 0.0f64..200.0,
        kappa in 0.1f64..100.0,
        stiffness in 5.0f64..3000.0,
        strategy in prop::sample::select(vec!["hierarchical", "conflicting", "hold"]),
        revolute in any::<bool>(),
        compliant in any::<bool>(),
        latch in prop::option::of((0.1f64..50.0, 0.001f64..0.2)),
    ) {
        let text = scene_text(mass, friction, damping, spring, kappa, stiffness, strategy, revolute, compliant, latch);
        let (code, stdout, stderr, path) = run_text(&text);
        if code == 2 {
            let key = error_key(&stderr, &path);
            let keys: Vec<String> = dotted_keys(&text).into_iter().map(|(_, k)| k).collect();
            // The door's inertia is derived from its mass when not given.
            prop_assert!(keys.iter().any(|k| k == key) || key == "mechanism.inertia", "{key} in {stderr}");
        } else {
            let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
            prop_assert_eq!(summary["strategy"].as_str(), Some(strategy));
            assert_consistent_summary(&summary, code, &bounds(revolute));
        }
    }

    /// Any text in any value: an error naming that key (or the TOML line it broke),
    /// or, where the text is a valid value, a consistent run.
    #[test]
    fn random_strings_in_any_field_give_an_error_naming_it_or_a_run(field in 0usize..60, junk in "\\PC{0,12}") {
        let base = scene_text(1.2, 0.0, 0.0, 0.0, 10.0, 100.0, "hierarchical", false, false, Some((3.0, 0.01)));
        let keys = dotted_keys(&base);
        let (target, full_key) = keys[field % keys.len()].clone();
        let lines: Vec<&str> = base.lines().collect();
        let key = lines[target].split(" = ").next().unwrap();
        let replaced: Vec<String> = lines
            .iter()
            .enumerate()
            .map(|(i, l)| if i == target { format!("{key} = {junk}") } else { l.to_string() })
            .collect();
        let (code, stdout, stderr, path) = run_text(&replaced.join("\n"));
        if code == 2 {
            let named = error_key(&stderr, &path);
            let line = named
                .strip_prefix("line ")
                .and_then(|l| l.split(',').next())
                .and_then(|n| n.parse::<usize>().ok());
            prop_assert!(
                named == full_key || line.is_some_and(|l| l > target),
                "{full_key} = {junk:?}: {stderr}"
            );
        } else {
            let summary: serde_json::Value = serde_json::from_str(&stdout)
                .unwrap_or_else(|e| panic!("{full_key} = {junk:?}: exit {code}, {e}: {stdout}{stderr}"));
            assert_consistent_summary(&summary, code, &bounds(false));
        }
    }
}
