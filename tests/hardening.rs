//! Issue 13, as a hostile or careless user would try it: no hang, no clobbered
//! input, no silent write failure, no value the engine's f32 cannot hold. The
//! defect each test covers is named in its comment.

mod common;

use common::{
    Lcg, RunBounds, assert_consistent_summary, catches_sigint, decode_file, event_texts, mechlab_within,
    recording_chunks, root, scalar_series, scene, scratch, setup, spawn, staged_size, wait_until, wait_within,
};

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

use mechlab::run::{NoObserver, Outcome, run};
use mechlab::scene::{Override, Scene, parse_value};
use mechlab::setup::AnySetup;
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// Limit for a command that must not hang; generous for a loaded two-core machine.
const QUICK: Duration = Duration::from_secs(60);

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The bundled `drawer_vertical` scene renamed and cut to 0.05 s, in `dir`.
fn tiny_scene(dir: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene("drawer_vertical.toml")).unwrap();
    let text = text
        .replace(
            "name = \"drawer_vertical\"",
            &format!("name = {}", toml::Value::from(name)),
        )
        .replace("duration = 40.0", "duration = 0.05");
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `f` on its own thread; fails the test if it does not end within `limit`.
fn within<T: Send + 'static>(limit: Duration, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (done, result) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = done.send(f());
    });
    result
        .recv_timeout(limit)
        .unwrap_or_else(|_| panic!("{what} did not end within {limit:?}"))
}

/// `run scene --set ...` exits 2 with one line naming `key`; gives that line.
fn assert_refused(scene: &Path, sets: &[&str], key: &str) -> String {
    let mut args = vec!["run", s(scene)];
    for set in sets {
        args.extend(["--set", set]);
    }
    let (code, stdout, stderr) = mechlab_within(&args, QUICK);
    assert_eq!(code, 2, "{sets:?}: {stderr}{stdout}");
    let expected = format!("error: {}: {key}: ", scene.display());
    assert!(
        stderr.starts_with(&expected),
        "{sets:?}: expected `{expected}`, got {stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{sets:?}: {stderr}");
    stderr
}

/// Defects 1 and 5: values that overflow f32 (or vanish in it) are refused naming the key.
#[test]
fn values_beyond_the_engines_f32_are_refused_naming_the_key() {
    let drawer = scene("drawer_vertical.toml");
    for (set, key) in [
        ("mechanism.spring=1e39", "mechanism.spring"),
        ("mechanism.damping=1e39", "mechanism.damping"),
        ("mechanism.friction=1e39", "mechanism.friction"),
        ("mechanism.latch.release=1e300", "mechanism.latch.release"),
        ("mechanism.mass=1e20", "mechanism.mass"),
        ("mechanism.mass=1e30", "mechanism.mass"),
        ("mechanism.mass=1e39", "mechanism.mass"),
        ("mechanism.mass=1e308", "mechanism.mass"),
        ("mechanism.mass=1e-300", "mechanism.mass"),
        ("mechanism.handle=[0.55, 0.0, 1e30]", "mechanism.handle"),
        ("robot.base_position=[1e200, 0, 0]", "robot.base_position"),
        ("robot.stiffness=1e-300", "robot.stiffness"),
        ("mechanism.range=[-1e300, 0.3]", "mechanism.range"),
    ] {
        assert_refused(&drawer, &[set, "sim.duration=0.001"], key);
    }
    let paper = scene("paper_drawer.toml");
    for key in [
        "grasp.linear_stiffness",
        "grasp.angular_stiffness",
        "grasp.linear_damping",
        "grasp.angular_damping",
    ] {
        assert_refused(&paper, &[&format!("{key}=1e39"), "sim.duration=0.001"], key);
    }
    let door = scene("door.toml");
    assert_refused(&door, &["mechanism.inertia=1e300"], "mechanism.inertia");
    assert_refused(&door, &["mechanism.hinge=[1e300, -0.5, 0.6]"], "mechanism.hinge");
}

/// Defect 1: a state that is no longer finite ends the run as diverged before the
/// controller's iterative solves see it (before: nalgebra's SVD spun forever).
#[test]
fn a_non_finite_world_diverges_before_the_controller_runs() {
    let mut overflowing = setup("drawer_vertical.toml", &["sim.duration=0.001"]);
    // What the scene validation refuses, set past it: the spring overflows f32.
    overflowing.scene.mechanism.spring = 1e39;
    let summary = within(QUICK, "a run with an overflowing spring", move || {
        run(&overflowing, &mut NoObserver, None).unwrap()
    });
    assert_eq!(summary.outcome, Outcome::Diverged, "{summary:?}");
    assert!(summary.abort_reason.unwrap().contains("non-finite"));
    assert!(summary.rms_f_perp_estimated.is_finite() && summary.rms_f_perp_measured.is_finite());
}

/// Defect 1: the interrupt flag is looked at before every step, the first included.
#[test]
fn an_interrupt_is_honoured_before_the_next_step() {
    let ready = setup("drawer_vertical.toml", &[]);
    let interrupted = AtomicBool::new(true);
    let summary = run(&ready, &mut NoObserver, Some(&interrupted)).unwrap();
    assert_eq!(summary.outcome, Outcome::Aborted);
    assert_eq!(summary.steps, 0, "a step ran after the interrupt");
    assert!(summary.abort_reason.unwrap().contains("interrupted"));
}

/// Defects 2 and 4: no output may be an input (scene, URDF; by any path to it) or the other output.
#[test]
fn outputs_that_resolve_to_an_input_or_each_other_are_refused() {
    let dir = scratch("clobber");
    let urdf = dir.join("arm.urdf");
    std::fs::copy(root().join("assets/lwr4/lwr4.urdf"), &urdf).unwrap();
    let text = std::fs::read_to_string(scene("drawer_vertical.toml"))
        .unwrap()
        .replace("[robot]\n", "[robot]\nurdf = \"arm.urdf\"\n");
    let scene_path = dir.join("v.toml");
    std::fs::write(&scene_path, &text).unwrap();
    let link = dir.join("link.toml");
    std::os::unix::fs::symlink(&scene_path, &link).unwrap();
    let hard = dir.join("hard.toml");
    std::fs::hard_link(&scene_path, &hard).unwrap();
    let dotted = format!("{}/./v.toml", dir.display());
    let other = dir.join("out.csv");
    let urdf_text = std::fs::read(&urdf).unwrap();
    for (flag, target) in [
        ("--trace", s(&scene_path)),
        ("--record", s(&scene_path)),
        ("--trace", dotted.as_str()),
        ("--trace", s(&link)),
        ("--record", s(&hard)),
        ("--trace", s(&urdf)),
    ] {
        let (code, stdout, stderr) = mechlab_within(&["run", s(&scene_path), "--json", flag, target], QUICK);
        assert_eq!(code, 2, "{flag} {target}: {stderr}");
        assert!(stdout.is_empty());
        assert!(
            stderr.starts_with(&format!("error: {target}: {flag}: is an input of this command")),
            "{flag} {target}: {stderr}"
        );
    }
    let (code, _, stderr) = mechlab_within(
        &[
            "run",
            s(&scene_path),
            "--trace",
            s(&other),
            "--record",
            &format!("{}/./out.csv", dir.display()),
        ],
        QUICK,
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains(": --record: is another output of this command (--trace"),
        "{stderr}"
    );
    assert!(!other.exists());
    assert_eq!(
        std::fs::read_to_string(&scene_path).unwrap(),
        text,
        "the scene was changed"
    );
    assert_eq!(std::fs::read(&urdf).unwrap(), urdf_text, "the URDF was changed");
}

/// Defects 3 and 13: a write error names the output and its flag, exits 3, and an
/// earlier file at an output's path stays as it was.
#[test]
fn write_failures_name_the_output_exit_3_and_leave_earlier_files_alone() {
    let dir = scratch("full");
    let scene_path = tiny_scene(&dir, "full");
    for flag in ["--trace", "--record"] {
        let (code, stdout, stderr) = mechlab_within(&["run", s(&scene_path), "--json", flag, "/dev/full"], QUICK);
        assert_eq!(code, 3, "{flag}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: /dev/full: {flag}: cannot write: ")),
            "{flag}: {stderr}"
        );
        assert!(stdout.is_empty(), "{flag}: {stdout}");
    }
    let trace = dir.join("trace.csv");
    std::fs::write(&trace, "an earlier trace\n").unwrap();
    let (code, _, stderr) = mechlab_within(
        &["run", s(&scene_path), "--trace", s(&trace), "--record", "/dev/full"],
        QUICK,
    );
    assert_eq!(code, 3, "{stderr}");
    assert_eq!(std::fs::read_to_string(&trace).unwrap(), "an earlier trace\n");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Defect 6: huge elements of a direction are scaled before normalising.
#[test]
fn directions_with_huge_or_tiny_elements_normalise_safely() {
    let path = scene("drawer_vertical.toml");
    for (set, get) in [
        (
            "mechanism.axis=[0, 0, 1e200]",
            (|s: &Scene| s.mechanism.axis.into_inner()) as fn(&Scene) -> _,
        ),
        ("controller.estimator.direction=[0, 0, 1e300]", |s| {
            s.controller.direction.into_inner()
        }),
        ("grasp.approach=[0, 0, -1e300]", |s| -s.grasp.approach.into_inner()),
        ("mechanism.axis=[0, 0, 1e-300]", |s| s.mechanism.axis.into_inner()),
    ] {
        let loaded = Scene::load(&path, &[Override::parse(set).unwrap()]).unwrap();
        let v = get(&loaded);
        assert!((v - nalgebra::Vector3::z()).norm() < 1e-15, "{set}: {v}");
    }
}

/// Defect 7: scene and URDF files are read up to a stated size; /dev/zero does not exhaust memory.
#[test]
fn endless_scene_and_urdf_files_are_refused_at_their_size_limit() {
    let (code, _, stderr) = mechlab_within(&["run", "/dev/zero"], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with("error: /dev/zero: file: cannot read: larger than the 1 MiB"),
        "{stderr}"
    );
    let dir = scratch("zero");
    let text = std::fs::read_to_string(scene("drawer_vertical.toml"))
        .unwrap()
        .replace("[robot]\n", "[robot]\nurdf = \"/dev/zero\"\n");
    let path = dir.join("zero.toml");
    std::fs::write(&path, text).unwrap();
    let (code, _, stderr) = mechlab_within(&["check", s(&path)], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: robot.urdf: ", path.display())) && stderr.contains("16 MiB"),
        "{stderr}"
    );
}

/// Defect 8: `--jobs` far beyond the runs is clamped instead of spawning a billion threads.
#[test]
fn a_billion_jobs_are_clamped_to_the_runs() {
    let dir = scratch("jobs");
    let scene_path = tiny_scene(&dir, "jobs");
    let out = dir.join("sweep");
    let (code, _, stderr) = mechlab_within(
        &[
            "sweep",
            s(&scene_path),
            "--over",
            "controller.kappa=5,10",
            "--jobs",
            "1000000000",
            "--out",
            s(&out),
        ],
        QUICK,
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(out.join("results.csv").is_file());
    let out = dir.join("suite");
    let (code, _, stderr) = mechlab_within(
        &["suite", s(&scene_path), "--jobs", "1000000000", "--out", s(&out)],
        QUICK,
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(out.join("results.csv").is_file());
}

/// Stale staging left by killed processes (`.<name>.partial-<pid>`) in `dir`.
fn staging_entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.contains(".partial-") || name.contains(".old-"))
        .collect()
}

/// Defects 1 and 9: SIGTERM (and Ctrl-C) end a sweep with 143 (130) and leave no partial directory.
#[test]
fn signals_end_a_sweep_cleanly_without_a_partial_directory() {
    let dir = scratch("sweep-signal");
    // At dt 1e-4 each run needs over 200,000 steps to open: the runs are long by construction.
    let long = std::fs::read_to_string(scene("drawer_vertical.toml"))
        .unwrap()
        .replace("duration = 40.0", "duration = 3000.0")
        .replace("dt = 0.001", "dt = 0.0001");
    let scene_path = dir.join("long.toml");
    std::fs::write(&scene_path, long).unwrap();
    for (signal, expected) in [(Signal::SIGTERM, 143), (Signal::SIGINT, 130)] {
        let out = dir.join("sweep");
        let mut child = spawn(&[
            "sweep",
            s(&scene_path),
            "--over",
            "controller.kappa=5,10,15",
            "--jobs",
            "2",
            "--out",
            s(&out),
        ]);
        // Ready once the runs have started: validation is over and the staging directory is there.
        let staged = dir.join(format!(".sweep.partial-{}", child.id()));
        wait_until(&mut child, "the sweep's staging directory", || staged.is_dir());
        kill(Pid::from_raw(child.id() as i32), signal).unwrap();
        let output = wait_within(child, QUICK, "an interrupted sweep");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(expected), "{signal}: {stderr}");
        assert!(!out.exists(), "{signal}: wrote {}", out.display());
        assert!(
            staging_entries(&dir).is_empty(),
            "{signal}: {:?}",
            staging_entries(&dir)
        );
    }
}

/// Defect 1: a signal while a sweep validates its runs stops it there, not after
/// validating all of them (20000 runs here, about 20 s of validation).
#[test]
fn a_signal_stops_a_sweep_while_it_validates() {
    let dir = scratch("sweep-validating");
    let scene_path = tiny_scene(&dir, "validating");
    let list = |n: usize, from: f64| {
        (0..n)
            .map(|i| format!("{}", from + i as f64))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let sweep = format!(
        "\n[sweep]\n\"controller.kappa\" = [{}]\n\"robot.stiffness\" = [{}]\n",
        list(200, 1.0),
        list(100, 50.0)
    );
    let mut text = std::fs::read_to_string(&scene_path).unwrap();
    text.push_str(&sweep);
    std::fs::write(&scene_path, text).unwrap();
    let out = dir.join("sweep");
    let mut child = spawn(&["sweep", s(&scene_path), "--shard", "0/20000", "--out", s(&out)]);
    // Ready once the handlers are in place, which is where validation begins.
    let pid = child.id();
    wait_until(&mut child, "the sweep's signal handlers", || catches_sigint(pid));
    kill(Pid::from_raw(child.id() as i32), Signal::SIGINT).unwrap();
    let signalled = std::time::Instant::now();
    let output = wait_within(child, QUICK, "a sweep interrupted while validating");
    let stopped = signalled.elapsed();
    assert_eq!(
        output.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(stopped < Duration::from_secs(5), "stopped {stopped:?} after the signal");
    assert!(!out.exists() && staging_entries(&dir).is_empty());
}

/// Defect 1 for suites: a signal while a suite validates its scenes stops it
/// there (20000 scenes here, about 8 s of validation on two cores).
#[test]
fn a_signal_stops_a_suite_while_it_validates() {
    let dir = scratch("suite-validating");
    let text = std::fs::read_to_string(tiny_scene(&dir, "validating")).unwrap();
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    for i in 0..20_000 {
        std::fs::write(scenes.join(format!("{i:05}.toml")), &text).unwrap();
    }
    let out = dir.join("suite");
    let mut child = spawn(&["suite", s(&scenes), "--shard", "0/20000", "--out", s(&out)]);
    let pid = child.id();
    wait_until(&mut child, "the suite's signal handlers", || catches_sigint(pid));
    kill(Pid::from_raw(child.id() as i32), Signal::SIGINT).unwrap();
    let signalled = std::time::Instant::now();
    let output = wait_within(child, QUICK, "a suite interrupted while validating");
    let stopped = signalled.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted while validating the scenes"), "{stderr}");
    assert!(stopped < Duration::from_secs(5), "stopped {stopped:?} after the signal");
    assert!(!out.exists() && staging_entries(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Defect 10: the default sweep (suite) directory is named from a sanitised scene
/// (first input's) name.
#[test]
fn a_scene_name_cannot_lead_a_sweep_out_of_the_working_directory() {
    let dir = scratch("escape");
    let work = dir.join("a/b");
    std::fs::create_dir_all(&work).unwrap();
    let scene_path = tiny_scene(&dir, "../../escaped");
    let exit_in_work = |args: &[&str]| {
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_mechlab"))
            .args(args)
            .current_dir(&work)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let out = wait_within(child, QUICK, &format!("mechlab {args:?}"));
        assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    };
    exit_in_work(&["sweep", s(&scene_path), "--over", "controller.kappa=5"]);
    let made: Vec<String> = std::fs::read_dir(&work)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(made, ["sweep-.._.._escaped"]);
    assert!(!dir.join("sweep-escaped").exists() && !dir.join("escaped").exists());

    let odd = dir.join("odd name|x.toml");
    std::fs::copy(&scene_path, &odd).unwrap();
    exit_in_work(&["suite", s(&odd)]);
    assert!(work.join("suite-odd_name_x").join("suite.json").is_file());
}

/// A two-run sweep of the tiny scene in `dir/name`.
fn tiny_sweep(dir: &Path, name: &str, shard: Option<&str>) -> PathBuf {
    let scene_path = tiny_scene(dir, "tiny");
    let out = dir.join(name);
    let mut args = vec![
        "sweep",
        s(&scene_path),
        "--over",
        "controller.kappa=5,10",
        "--out",
        s(&out),
    ];
    if let Some(shard) = shard {
        args.extend(["--shard", shard]);
    }
    let (code, _, stderr) = mechlab_within(&args, QUICK);
    assert_eq!(code, 1, "{stderr}");
    out
}

/// Replaces the first `from` in `dir/file` by `to`.
fn edit(dir: &Path, file: &str, from: &str, to: &str) {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{file} has no `{from}`");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.join("series")).unwrap();
    for file in ["sweep.json", "results.csv", "series/0.csv", "series/1.csv"] {
        if from.join(file).exists() {
            std::fs::copy(from.join(file), to.join(file)).unwrap();
        }
    }
}

/// Defects 11 and 23: merge checks every row against its run and its checksum, the
/// series too, and never replaces an input shard.
#[test]
fn merge_refuses_edited_shards_and_an_output_that_is_an_input() {
    let dir = scratch("merge-edits");
    let shards = [tiny_sweep(&dir, "s0", Some("0/2")), tiny_sweep(&dir, "s1", Some("1/2"))];
    let merged = dir.join("merged");
    let (code, _, stderr) = mechlab_within(&["merge", s(&shards[0]), s(&shards[1]), "--out", s(&merged)], QUICK);
    assert_eq!(code, 0, "{stderr}");

    let (code, _, stderr) = mechlab_within(&["merge", s(&shards[0]), s(&shards[1]), "--out", s(&shards[0])], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: --out: is the input shard", shards[0].display())),
        "{stderr}"
    );
    assert!(shards[0].join("sweep.json").is_file());

    let results = std::fs::read_to_string(shards[1].join("results.csv")).unwrap();
    let row = results.lines().nth(1).unwrap().to_string();
    // Columns: controller.kappa, scene, strategy, outcome, ..., rms_f_perp_estimated (9), ...
    let with = |column: usize, value: &str| {
        let mut fields: Vec<&str> = row.split(',').collect();
        assert!(fields[3] == "timeout", "{row}");
        fields[column] = value;
        fields.join(",")
    };
    let (outcome, swept, number) = (with(3, "opened"), with(0, "7"), with(9, "0.5"));
    for (what, file, from, to) in [
        ("an outcome", "results.csv", row.as_str(), outcome.as_str()),
        ("a swept value", "results.csv", row.as_str(), swept.as_str()),
        ("a number", "results.csv", row.as_str(), number.as_str()),
        ("a series value", "series/1.csv", "\n0.", "\n1."),
    ] {
        let edited = dir.join("edited");
        let _ = std::fs::remove_dir_all(&edited);
        copy_dir(&shards[1], &edited);
        edit(&edited, file, from, to);
        let (code, _, stderr) =
            mechlab_within(&["merge", s(&shards[0]), s(&edited), "--out", s(&dir.join("m"))], QUICK);
        assert_eq!(code, 2, "{what}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: {}: {file}: ", edited.display())),
            "{what}: {stderr}"
        );
    }
    // A series cut off mid-row.
    let edited = dir.join("edited");
    let _ = std::fs::remove_dir_all(&edited);
    copy_dir(&shards[1], &edited);
    let series = std::fs::read(edited.join("series/1.csv")).unwrap();
    std::fs::write(edited.join("series/1.csv"), &series[..series.len() - 7]).unwrap();
    let (code, _, stderr) = mechlab_within(&["merge", s(&shards[0]), s(&edited), "--out", s(&dir.join("m"))], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("series/1.csv: does not match its checksum"), "{stderr}");
}

/// Defect 12: report refuses an empty, wrong-header or cut-off series instead of drawing empty curves.
#[test]
fn report_refuses_broken_series() {
    let dir = scratch("report-series");
    let sweep = tiny_sweep(&dir, "sweep", None);
    for (what, contents) in [
        ("empty", String::new()),
        ("wrong header", "a,b,c,d\n1,2,3,4\n".to_string()),
        ("cut off", {
            let text = std::fs::read_to_string(sweep.join("series/0.csv")).unwrap();
            text[..text.len() / 2].to_string()
        }),
    ] {
        let broken = dir.join("broken");
        let _ = std::fs::remove_dir_all(&broken);
        copy_dir(&sweep, &broken);
        std::fs::write(broken.join("series/0.csv"), contents).unwrap();
        let (code, stdout, stderr) = mechlab_within(&["report", s(&broken)], QUICK);
        assert_eq!(code, 2, "{what}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: {}: series/0.csv: ", broken.display())),
            "{what}: {stderr}"
        );
        assert!(stdout.is_empty() && !broken.join("report.md").exists(), "{what}");
    }
}

/// Defect 14: a trace (or recording) into a pipe that the reader closed ends
/// quietly, as stdout does.
#[test]
fn an_output_into_a_closed_pipe_ends_quietly() {
    use std::io::Read;
    let dir = scratch("pipe");
    let scene_path = tiny_scene(&dir, "pipe");
    for flag in ["--trace", "--record"] {
        let mut child = spawn(&["run", s(&scene_path), flag, "/dev/stdout", "--set", "sim.duration=2"]);
        let mut head = [0u8; 4];
        child.stdout.as_mut().unwrap().read_exact(&mut head).unwrap();
        if flag == "--trace" {
            assert_eq!(&head, b"t,q0");
        }
        drop(child.stdout.take());
        let output = wait_within(child, QUICK, "a run into a closed pipe");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{flag}: {stderr}");
        assert!(stderr.is_empty(), "{flag}: {stderr}");
    }
}

/// Defects 15, 16 and 17: numbers print as given or in exponent form, a value is
/// exactly one TOML value, control characters are escaped, quoted key parts work.
#[test]
fn messages_stay_short_single_lines_and_keys_parse_as_toml() {
    let drawer = scene("drawer_vertical.toml");
    let stderr = assert_refused(&drawer, &["mechanism.mass=-1e308"], "mechanism.mass");
    assert!(stderr.contains("-1e308") && stderr.len() < 200, "{stderr}");

    assert_refused(&drawer, &["controller.kappa=5\n[evil]\nx=1"], "controller.kappa");
    assert_eq!(
        parse_value("5\n[evil]\nx = 1"),
        toml::Value::String("5\n[evil]\nx = 1".into())
    );
    assert_eq!(parse_value("[1, 2]"), toml::Value::Array(vec![1.into(), 2.into()]));

    let stderr = assert_refused(
        &drawer,
        &["controller.strategy=hold\u{1b}[2J\nfake"],
        "controller.strategy",
    );
    assert!(stderr.contains("\\u{1b}[2J\\nfake"), "{stderr}");

    let quoted = Scene::load(&drawer, &[Override::parse("\"controller\".kappa=7").unwrap()]).unwrap();
    assert_eq!(quoted.controller.kappa, 7.0);
    assert_refused(&drawer, &["'controller'.\"kappa\"=-3"], "controller.kappa");
    assert!(Override::parse("controller..kappa=3").is_err());
}

/// Defect 18: a key for one kind of mechanism, grasp or estimator is refused on another.
#[test]
fn kind_specific_keys_on_another_kind_are_refused() {
    let drawer = scene("drawer_vertical.toml");
    for (set, key) in [
        ("mechanism.hinge=[0, 0, 0]", "mechanism.hinge"),
        ("mechanism.inertia=0.5", "mechanism.inertia"),
        ("mechanism.inertia=0", "mechanism.inertia"),
        ("grasp.linear_stiffness=5000", "grasp.linear_stiffness"),
        ("grasp.angular_damping=1", "grasp.angular_damping"),
        (
            "controller.estimator.time_constant=0.5",
            "controller.estimator.time_constant",
        ),
        ("controller.estimator.min_speed=0.01", "controller.estimator.min_speed"),
    ] {
        let stderr = assert_refused(&drawer, &[set], key);
        assert!(stderr.contains("applies to"), "{stderr}");
    }
}

/// Defect 20: every bundled scene opens at the largest period scenes may set,
/// and at twice it (0.004 s, past the validation); at 0.005 s `drawer_vertical`
/// no longer opens, so the range keeps a margin of two.
#[test]
fn every_bundled_scene_opens_at_the_largest_dt_with_a_margin_of_two() {
    let largest = mechlab::scene::DT_RANGE.1;
    let names = [
        "drawer_vertical.toml",
        "drawer.toml",
        "door.toml",
        "microwave.toml",
        "paper_drawer.toml",
    ];
    let mut runs: Vec<(String, f64)> = Vec::new();
    for dt in [largest, 2.0 * largest] {
        runs.extend(names.iter().map(|name| (name.to_string(), dt)));
    }
    runs.push(("drawer_vertical.toml".to_string(), 0.005));
    let outcomes: Vec<Outcome> = std::thread::scope(|scope| {
        let handles: Vec<_> = runs
            .iter()
            .map(|(name, dt)| {
                let mut ready = setup(name, &[]);
                ready.scene.sim.dt = *dt;
                scope.spawn(move || run(&ready, &mut NoObserver, None).unwrap().outcome)
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let (last, opened) = outcomes.split_last().unwrap();
    for ((name, dt), outcome) in runs.iter().zip(opened) {
        assert_eq!(*outcome, Outcome::Opened, "{name} at dt = {dt}");
    }
    assert_ne!(*last, Outcome::Opened, "drawer_vertical opened at dt = 0.005");
    let scene_path = scene("drawer_vertical.toml");
    let accepted = Scene::load(&scene_path, &[Override::parse(&format!("sim.dt={largest}")).unwrap()]);
    assert_eq!(accepted.unwrap().sim.dt, largest);
    assert_refused(&scene_path, &[&format!("sim.dt={}", 1.5 * largest)], "sim.dt");
}

/// Defect 21: a run aims at a least travel and lasts at least one period.
#[test]
fn a_run_needs_a_least_travel_and_one_period() {
    let drawer = scene("drawer_vertical.toml");
    assert_refused(
        &drawer,
        &["mechanism.range=[0, 1e-300]", "stop.opening=1e-300"],
        "mechanism.range",
    );
    assert_refused(&drawer, &["stop.opening=1e-300"], "stop.opening");
    assert_refused(&drawer, &["sim.duration=1e-320"], "sim.duration");
    let one = setup("drawer_vertical.toml", &["sim.duration=0.001"]);
    assert_eq!(run(&one, &mut NoObserver, None).unwrap().steps, 1);
}

/// Defect 22: staging of sweeps whose process is gone is removed; a live one's is kept.
#[test]
fn stale_staging_of_dead_processes_is_removed() {
    let dir = scratch("stale");
    let scene_path = tiny_scene(&dir, "stale");
    let stale = dir.join(".sweep.partial-999999999");
    let old = dir.join(".sweep.old-999999998");
    let live = dir.join(format!(".sweep.partial-{}", std::process::id()));
    for d in [&stale, &old, &live] {
        std::fs::create_dir_all(d.join("series")).unwrap();
    }
    let (code, _, stderr) = mechlab_within(
        &[
            "sweep",
            s(&scene_path),
            "--over",
            "controller.kappa=5",
            "--out",
            s(&dir.join("sweep")),
        ],
        QUICK,
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(
        !stale.exists() && !old.exists(),
        "stale staging left: {:?}",
        staging_entries(&dir)
    );
    assert!(live.exists(), "the staging of a live process was removed");
}

/// Defect 24: a scene name with a newline or `|` cannot break report.md or the stdout table.
#[test]
fn scene_names_and_values_are_escaped_in_markdown() {
    let dir = scratch("markdown");
    let scene_path = tiny_scene(&dir, "evil | name\n# heading");
    let out = dir.join("sweep");
    let (code, stdout, stderr) = mechlab_within(
        &[
            "sweep",
            s(&scene_path),
            "--over",
            "description=x|y,\"two\nlines\"",
            "--out",
            s(&out),
        ],
        QUICK,
    );
    assert_eq!(code, 1, "{stderr}");
    // run, description, outcome, time and three forces: 7 cells, 6 inner separators.
    let table: Vec<&str> = stdout.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(table.len(), 4, "{stdout}");
    assert!(table.iter().all(|l| l.matches(" | ").count() == 6), "{stdout}");
    assert!(stdout.contains("x\\|y") && stdout.contains("two\\nlines"), "{stdout}");
    let (code, report, stderr) = mechlab_within(&["report", s(&out)], QUICK);
    assert_eq!(code, 0, "{stderr}");
    let heading = report.lines().next().unwrap();
    assert_eq!(heading, "# evil \\| name\\n# heading: sweep report");
    assert_eq!(report.lines().filter(|l| l.starts_with("# ")).count(), 1, "{report}");
}

/// The numeric keys of the bundled scenes, with the scene where each applies and,
/// for arrays, their value there.
const NUMERIC_KEYS: &[(&str, &str, &[f64])] = &[
    ("drawer_vertical.toml", "sim.dt", &[]),
    ("drawer_vertical.toml", "sim.duration", &[]),
    ("drawer_vertical.toml", "sim.gravity", &[0.0, 0.0, -9.81]),
    ("drawer_vertical.toml", "sim.solver_iterations", &[]),
    ("drawer_vertical.toml", "robot.base_position", &[0.0, 0.0, 0.0]),
    ("drawer_vertical.toml", "robot.base_rpy", &[0.0, 0.0, 0.0]),
    (
        "drawer_vertical.toml",
        "robot.initial_q",
        &[0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0],
    ),
    ("drawer_vertical.toml", "robot.stiffness", &[]),
    ("drawer_vertical.toml", "robot.stiffness", &[100.0; 7]),
    ("drawer_vertical.toml", "robot.damping_ratio", &[]),
    ("drawer_vertical.toml", "mechanism.axis", &[0.0, 0.0, 1.0]),
    ("drawer_vertical.toml", "mechanism.handle", &[0.55, 0.0, 0.25]),
    ("drawer_vertical.toml", "mechanism.mass", &[]),
    ("drawer_vertical.toml", "mechanism.range", &[0.0, 0.3]),
    ("drawer_vertical.toml", "mechanism.friction", &[]),
    ("drawer_vertical.toml", "mechanism.damping", &[]),
    ("drawer_vertical.toml", "mechanism.spring", &[]),
    ("drawer_vertical.toml", "grasp.approach", &[0.0, 0.0, -1.0]),
    ("drawer_vertical.toml", "controller.kappa", &[]),
    ("drawer_vertical.toml", "controller.orientation_gain", &[]),
    ("drawer_vertical.toml", "controller.nullspace_gain", &[]),
    (
        "drawer_vertical.toml",
        "controller.estimator.direction",
        &[0.0, 0.0, 1.0],
    ),
    ("drawer_vertical.toml", "stop.opening", &[]),
    ("drawer_vertical.toml", "stop.max_force", &[]),
    ("door.toml", "mechanism.hinge", &[0.85, -0.5, 0.6]),
    ("door.toml", "mechanism.inertia", &[]),
    ("door.toml", "controller.estimator.time_constant", &[]),
    ("door.toml", "controller.estimator.min_speed", &[]),
    ("microwave.toml", "mechanism.latch.release", &[]),
    ("microwave.toml", "mechanism.latch.engage", &[]),
    ("paper_drawer.toml", "grasp.linear_stiffness", &[]),
    ("paper_drawer.toml", "grasp.angular_stiffness", &[]),
    ("paper_drawer.toml", "grasp.linear_damping", &[]),
    ("paper_drawer.toml", "grasp.angular_damping", &[]),
];

/// Checks of one key against another that name the other key: (the key changed,
/// the key named, what the reason says).
/// The start pose's reachability is keyed on the handle; the default approach
/// depends on the hinge.
const RELATED_CHECKS: [(&str, &str, &str); 5] = [
    ("mechanism.hinge", "mechanism.handle", "from the hinge axis"),
    (
        "mechanism.hinge",
        "mechanism.handle",
        "the arm cannot put its tool point on the handle",
    ),
    (
        "grasp.approach",
        "mechanism.handle",
        "the arm cannot put its tool point on the handle",
    ),
    ("mechanism.axis", "stop.opening", "the tool cannot follow the opening"),
    ("mechanism.range", "stop.opening", "the least travel to the range end"),
];

/// How a case ended: refused naming a key, or run to a summary with the bounds
/// it must keep, and the exit code `mechlab run` gives it.
enum Ended {
    Refused(mechlab::error::InputError),
    Ran(serde_json::Value, i32, RunBounds),
}

fn end_of(scene_file: &Path, overrides: &[Override]) -> Ended {
    match Scene::load(scene_file, overrides).and_then(AnySetup::new) {
        Err(e) => Ended::Refused(e),
        Ok(ready) => {
            let summary = mechlab::with_setup!(&ready, s => run(s, &mut NoObserver, None)).unwrap();
            let scene = ready.scene();
            let bounds = RunBounds {
                dt: scene.sim.dt,
                duration: scene.sim.duration,
                range: scene.mechanism.range,
                stop_opening: scene.stop.opening,
            };
            let code = if summary.outcome == Outcome::Opened { 0 } else { 1 };
            Ended::Ran(serde_json::from_str(&summary.to_json()).unwrap(), code, bounds)
        }
    }
}

/// Every numeric scene key (each array element on its own) through extreme finite
/// values, 1e-300 to 1e300 of both signs and random magnitudes between: every case
/// ends within a bounded time, refused naming its own key or run to a finite
/// summary consistent with the scene.
#[test]
fn every_numeric_key_at_extreme_values_is_refused_by_name_or_runs_consistently() {
    let mut random = Lcg(13);
    let mut cases: Vec<(PathBuf, Override)> = Vec::new();
    for (file, key, base) in NUMERIC_KEYS {
        let mut magnitudes: Vec<f64> = [-300, -100, -30, -5, 5, 30, 100, 300]
            .iter()
            .map(|e| 10f64.powi(*e))
            .collect();
        magnitudes.extend((0..2).map(|_| 10f64.powf(600.0 * random.uniform() - 300.0)));
        let values: Vec<f64> = magnitudes.iter().flat_map(|m| [*m, -*m]).collect();
        for value in values {
            let overridden: Vec<toml::Value> = if base.is_empty() {
                vec![value.into()]
            } else {
                (0..base.len())
                    .map(|i| {
                        let mut v = base.to_vec();
                        v[i] = value;
                        toml::Value::Array(v.into_iter().map(toml::Value::from).collect())
                    })
                    .collect()
            };
            for v in overridden {
                cases.push((
                    scene(file),
                    Override {
                        key: key.to_string(),
                        value: v,
                    },
                ));
            }
        }
    }
    assert!(cases.len() > 1000, "{} cases", cases.len());
    let short = Override::parse("sim.duration=0.05").unwrap();
    // Two workers over the cases; each case must end within the limit.
    let (done, finished) = mpsc::channel::<(usize, Ended)>();
    let cases = std::sync::Arc::new(cases);
    for worker in 0..2 {
        let (cases, done, short) = (cases.clone(), done.clone(), short.clone());
        std::thread::spawn(move || {
            for (i, (file, o)) in cases.iter().enumerate().skip(worker).step_by(2) {
                let ended = end_of(file, &[short.clone(), o.clone()]);
                if done.send((i, ended)).is_err() {
                    return;
                }
            }
        });
    }
    drop(done);
    let (mut seen, mut refused) = (0, 0);
    while seen < cases.len() {
        let (i, ended) = finished.recv_timeout(QUICK).unwrap_or_else(|_| {
            panic!(
                "a run did not end within {QUICK:?} (after {seen} of {} cases)",
                cases.len()
            )
        });
        let (file, o) = &cases[i];
        match ended {
            Ended::Refused(e) => {
                let related = RELATED_CHECKS
                    .iter()
                    .any(|(changed, named, says)| *changed == o.key && e.key == *named && e.reason.contains(says));
                assert!(
                    e.key == o.key || related,
                    "{} {}={}: refused naming {}: {}",
                    file.display(),
                    o.key,
                    o.value,
                    e.key,
                    e.reason
                );
                refused += 1;
            }
            Ended::Ran(summary, code, bounds) => assert_consistent_summary(&summary, code, &bounds),
        }
        seen += 1;
    }
    // Both kinds occur: the extremes are refused, values between them run.
    assert!(
        refused > cases.len() / 4 && refused < cases.len(),
        "{refused} of {} refused",
        cases.len()
    );
}

/// SIGINT, SIGTERM and SIGHUP at random points of a run with `--trace` and
/// `--record`: exit 128 + the signal, and both files complete.
#[test]
fn signals_at_random_points_leave_complete_trace_and_recording() {
    let dir = scratch("signals");
    let mut random = Lcg(9);
    let signals = [
        (Signal::SIGINT, 130),
        (Signal::SIGTERM, 143),
        (Signal::SIGHUP, 129),
        (Signal::SIGTERM, 143),
        (Signal::SIGINT, 130),
    ];
    for (case, (signal, expected)) in signals.into_iter().enumerate() {
        let trace = dir.join(format!("trace{case}.csv"));
        let rrd = dir.join(format!("run{case}.rrd"));
        let mut child = spawn(&[
            "run",
            s(&scene("door.toml")),
            "--json",
            "--trace",
            s(&trace),
            "--record",
            s(&rrd),
            "--set",
            "sim.duration=3000",
            // At dt 1e-4 the door needs over 100,000 steps to open: the run is long by construction.
            "--set",
            "sim.dt=0.0001",
        ]);
        // A random number of steps into the run: the signal lands mid-run.
        let rows = 20 + (2000.0 * random.uniform()) as u64;
        let pid = child.id();
        wait_until(&mut child, "the trace's rows", || staged_size(&trace, pid) > 500 * rows);
        let delay = format!("{rows} rows");
        kill(Pid::from_raw(child.id() as i32), signal).unwrap();
        let output = wait_within(child, QUICK, "an interrupted run");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(
            output.status.code(),
            Some(expected),
            "{signal} after {delay:?}: {stderr}"
        );
        let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        let steps = summary["steps"].as_u64().unwrap();
        let mut reader = csv::Reader::from_path(&trace).unwrap();
        assert_eq!(reader.headers().unwrap().len(), 52);
        let rows = reader
            .records()
            .map(|r| r.expect("a complete row").len())
            .collect::<Vec<_>>();
        assert_eq!(rows.len() as u64, steps, "{signal} after {delay:?}");
        assert!(rows.iter().all(|n| *n == 52));
        let chunks = recording_chunks(decode_file(&rrd));
        assert_eq!(scalar_series(&chunks, "/plots/f_perp/measured").len() as u64, steps);
        let events = event_texts(&chunks);
        assert!(
            events.last().is_some_and(|e| e.starts_with("aborted: interrupted")),
            "{events:?}"
        );
        assert!(staging_entries(&dir).is_empty(), "{:?}", staging_entries(&dir));
    }
}
