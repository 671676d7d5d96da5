//! Interrupts and outputs: a signal ends a run, sweep or suite cleanly at any
//! point; no output may be an input or another output; write failures exit 3;
//! staged outputs of dead processes are removed; a closed pipe ends quietly.

mod common;

use common::inputs::{QUICK, s, tiny_scene};

use common::{
    Lcg, catches_sigint, decode_file, event_texts, mechlab_within, recording_chunks, root, scalar_series, scene,
    scratch, setup, spawn, staged_size, wait_until, wait_within,
};

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use std::time::Duration;

use mechlab::run::{NoObserver, Outcome, run};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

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
        assert_eq!(reader.headers().unwrap().len(), 54);
        let rows = reader
            .records()
            .map(|r| r.expect("a complete row").len())
            .collect::<Vec<_>>();
        assert_eq!(rows.len() as u64, steps, "{signal} after {delay:?}");
        assert!(rows.iter().all(|n| *n == 54));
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
