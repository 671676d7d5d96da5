//! Study directories as inputs and outputs: an output replaces only what its
//! manifest accounts for, a second writer is refused, a killed `generate`
//! leaves nothing behind, devices and dangling links are named, and shard
//! errors name the command line.

mod common;

use common::inputs::{QUICK, arm_scene, drawer_scene, limited, refused, s};

use common::{mechlab_within, scratch, spawn, wait_within};

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mechlab::scene::Scene;

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// Defect 4: `generate`, `suite` and `sweep --out` replace only a directory whose
/// manifest is theirs and lists everything in it; the rest is refused, named.
#[test]
fn outputs_replace_only_a_directory_their_manifest_accounts_for() {
    let dir = scratch("out-listing");
    let tiny = drawer_scene(&dir, "tiny.toml", 0.05, "");
    let commands: [(&str, Vec<&str>); 3] = [
        ("generate.json", vec!["generate", "--count", "1", "--seed", "1"]),
        ("suite.json", vec!["suite", s(&tiny)]),
        ("sweep.json", vec!["sweep", s(&tiny)]),
    ];
    for (manifest, args) in &commands {
        // A folder that merely holds a file of the manifest's name.
        let out = dir.join(format!("fake-{manifest}"));
        std::fs::create_dir_all(out.join("results")).unwrap();
        std::fs::write(out.join(manifest), "{}").unwrap();
        std::fs::write(out.join("thesis.tex"), "mine").unwrap();
        std::fs::write(out.join("results/table.csv"), "mine").unwrap();
        let mut all = args.clone();
        all.extend(["--out", s(&out)]);
        let (code, stdout, stderr) = mechlab_within(&all, QUICK);
        assert_eq!(code, 2, "{all:?}: {stdout}{stderr}");
        assert!(
            stderr.starts_with(&format!("error: {}: --out: ", out.display())) && stderr.contains("not a manifest"),
            "{stderr}"
        );
        assert_eq!(std::fs::read_to_string(out.join("thesis.tex")).unwrap(), "mine");
        assert_eq!(std::fs::read_to_string(out.join("results/table.csv")).unwrap(), "mine");

        // A genuine earlier output with a file the user added.
        let real = dir.join(format!("real-{manifest}"));
        let mut first = args.clone();
        first.extend(["--out", s(&real)]);
        let (code, stdout, stderr) = mechlab_within(&first, QUICK);
        assert!(code == 0 || code == 1, "{first:?}: {stdout}{stderr}");
        assert!(real.join(manifest).is_file());
        std::fs::write(real.join("notes.txt"), "mine").unwrap();
        let (code, _, stderr) = mechlab_within(&first, QUICK);
        assert_eq!(code, 2, "{stderr}");
        assert!(stderr.contains("notes.txt"), "{stderr}");
        assert_eq!(std::fs::read_to_string(real.join("notes.txt")).unwrap(), "mine");
        // Without it, the earlier output is replaced.
        std::fs::remove_file(real.join("notes.txt")).unwrap();
        let (code, stdout, stderr) = mechlab_within(&first, QUICK);
        assert!(code == 0 || code == 1, "{stdout}{stderr}");
    }
}

/// Defect 7: a second process writing the same `--out` while the first does is
/// refused saying so (before: it replaced the first result or failed as a disk error).
#[test]
fn a_second_writer_of_the_same_out_is_refused() {
    let dir = scratch("two-writers");
    let long = drawer_scene(&dir, "long.toml", 40.0, "");
    let out = dir.join("out");
    let first = spawn(&[
        "sweep",
        s(&long),
        "--over",
        "controller.kappa=1,2,3,4",
        "--jobs",
        "1",
        "--out",
        s(&out),
    ]);
    // Ready: its staging folder exists.
    let started = Instant::now();
    while !std::fs::read_dir(&dir)
        .unwrap()
        .any(|e| e.unwrap().file_name().to_string_lossy().starts_with(".out.partial-"))
    {
        assert!(started.elapsed() < QUICK, "the first sweep never staged its output");
        std::thread::sleep(Duration::from_millis(20));
    }
    let (code, stdout, stderr) = mechlab_within(&["sweep", s(&long), "--out", s(&out)], QUICK);
    let pid = Pid::from_raw(first.id() as i32);
    kill(pid, Signal::SIGTERM).unwrap();
    let first = wait_within(first, QUICK, "the first sweep");
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        stderr.starts_with(&format!(
            "error: {}: --out: another mechlab process is writing it",
            out.display()
        )),
        "{stderr}"
    );
    assert_eq!(
        first.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(!out.exists());
}

/// Defect 9: a dangling symbolic link among a suite folder's scenes is refused naming it.
#[test]
fn a_dangling_link_in_a_suite_folder_is_refused_naming_it() {
    let dir = scratch("suite-dangling");
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    drawer_scene(&scenes, "a.toml", 0.05, "");
    let link = scenes.join("b.toml");
    std::os::unix::fs::symlink(dir.join("gone.toml"), &link).unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) = mechlab_within(&["suite", s(&scenes), "--out", s(&out)], QUICK);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: file: is a dangling symbolic link", link.display())),
        "{stderr}"
    );
    assert!(!out.exists());
}

/// Whether `text` holds a run of at least 17 digits (a number printed without exponent).
fn has_long_number(text: &str) -> bool {
    text.split(|c: char| !c.is_ascii_digit()).any(|run| run.len() >= 17)
}

/// Defect 12: huge and tiny numbers in messages are in exponent form, and no `-0.0`.
#[test]
fn huge_and_tiny_numbers_print_in_exponent_form() {
    let dir = scratch("exponents");
    let far = arm_scene(&dir, |u| {
        u.replacen(
            "<origin xyz=\"0 0 0.2\" rpy=\"0 0 0\"/>",
            "<origin xyz=\"0 0 1e39\" rpy=\"0 0 0\"/>",
            1,
        )
    });
    let line = refused(&far, "robot.urdf");
    assert!(line.contains("1e39") && !has_long_number(&line), "{line}");
    let slow = arm_scene(&dir, |u| u.replacen("velocity=\"3.560472\"", "velocity=\"1e-300\"", 1));
    let (code, stdout, stderr) = mechlab_within(&["run", s(&slow), "--set", "sim.duration=0.5"], QUICK);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(stderr.contains("1e-300") && !stderr.contains("-0.0"), "{stderr}");
}

/// Defect 14: the staging folder of a killed `generate` is removed by the next one.
#[test]
fn a_killed_generate_leaves_nothing_for_the_next() {
    let dir = scratch("generate-killed");
    let out = dir.join("gen");
    let mut child = spawn(&["generate", "--count", "100000", "--seed", "3", "--out", s(&out)]);
    let started = Instant::now();
    let staged = || {
        std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(".gen."))
            .count()
    };
    while staged() == 0 {
        assert!(started.elapsed() < QUICK, "generate never staged its output");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    // Ready: the process has died (a zombie not yet reaped, as under a shell that has not waited).
    let stat = format!("/proc/{}/stat", child.id());
    while !std::fs::read_to_string(&stat)
        .is_ok_and(|t| t.rsplit(')').next().is_some_and(|r| r.trim_start().starts_with('Z')))
    {
        assert!(started.elapsed() < QUICK, "the killed generate never died");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(staged(), 1);
    let (code, stdout, stderr) = mechlab_within(&["generate", "--count", "2", "--seed", "3", "--out", s(&out)], QUICK);
    child.wait().unwrap();
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(staged(), 0, "the killed generate's staging is left");
    assert!(out.join("generate.json").is_file());
}

/// Defect 15: integers are read as integers: 2^53 + 1 is not rounded to 2^53.
#[test]
fn integer_keys_are_read_exactly() {
    let dir = scratch("integer-seed");
    let exact = drawer_scene(&dir, "exact.toml", 0.05, "[sensing]\nseed = 9007199254740992\n");
    assert_eq!(Scene::load(&exact, &[]).unwrap().sensing.seed, 1 << 53);
    let beyond = drawer_scene(&dir, "beyond.toml", 0.05, "[sensing]\nseed = 9007199254740993\n");
    let error = Scene::load(&beyond, &[]).unwrap_err();
    assert_eq!(error.key, "sensing.seed");
    assert!(error.reason.contains("not 9007199254740993"), "{}", error.reason);
}

/// A sweep of two tiny runs in `dir/name`.
fn tiny_sweep(dir: &Path, name: &str) -> PathBuf {
    let tiny = drawer_scene(dir, &format!("{name}.toml"), 0.05, "");
    let out = dir.join(name);
    let (code, stdout, stderr) = mechlab_within(
        &[
            "sweep",
            s(&tiny),
            "--over",
            "controller.strategy=hierarchical,conflicting",
            "--out",
            s(&out),
        ],
        QUICK,
    );
    assert!(code == 0 || code == 1, "{stdout}{stderr}");
    out
}

/// Defect 2's class (no input may exhaust memory or stall a command): files of a
/// study directory replaced by a device are refused, not read without end.
#[test]
fn study_files_that_are_devices_are_refused_not_read_without_end() {
    let dir = scratch("study-devices");
    for (i, file) in ["sweep.json", "results.csv", "series/0.csv"].iter().enumerate() {
        let sweep = tiny_sweep(&dir, &format!("s{i}"));
        let path = sweep.join(file);
        std::fs::remove_file(&path).unwrap();
        std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
        let (code, _, stderr) = limited(&["report", s(&sweep)], QUICK);
        assert_eq!(code, 2, "{file}: {stderr}");
        assert!(stderr.contains("is a character device"), "{file}: {stderr}");
    }
}

/// Defect 16: `report` refuses a repeated ablation label, an `--out` that is another
/// study, and a suite directory as an ablation, saying so.
#[test]
fn report_refuses_repeated_labels_other_studies_and_suites() {
    let dir = scratch("report-inputs");
    let sweep = tiny_sweep(&dir, "a");
    let other = tiny_sweep(&dir, "b");
    let ablation = format!("off={}", s(&other));
    let (code, _, stderr) = mechlab_within(
        &["report", s(&sweep), "--ablation", &ablation, "--ablation", &ablation],
        QUICK,
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--ablation: the label \"off\" is given more than once"),
        "{stderr}"
    );
    let (code, _, stderr) = mechlab_within(&["report", s(&sweep), "--out", s(&other)], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: --out: holds another study", other.display())),
        "{stderr}"
    );
    assert!(!other.join("report.md").exists());
    let tiny = drawer_scene(&dir, "suite.toml", 0.05, "");
    let suite = dir.join("suite");
    let (code, _, stderr) = mechlab_within(&["suite", s(&tiny), "--out", s(&suite)], QUICK);
    assert!(code == 0 || code == 1, "{stderr}");
    // A suite is reported on, but an ablation of the paper's sweep must be a sweep.
    let (code, _, stderr) = mechlab_within(&["report", s(&suite)], QUICK);
    assert_eq!(code, 0, "{stderr}");
    let ablation = format!("suite={}", s(&suite));
    let (code, _, stderr) = mechlab_within(&["report", s(&sweep), "--ablation", &ablation], QUICK);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("is a directory written by `mechlab suite`"), "{stderr}");
}

/// Defect 17: `merge --out` inside (or around) an input shard is refused.
#[test]
fn merge_refuses_an_out_inside_or_around_a_shard() {
    let dir = scratch("merge-inside");
    let tiny = drawer_scene(&dir, "tiny.toml", 0.05, "");
    let twin = drawer_scene(&dir, "twin.toml", 0.05, "");
    let shards: Vec<PathBuf> = (0..2).map(|k| dir.join(format!("su{k}"))).collect();
    for (k, shard) in shards.iter().enumerate() {
        let spec = format!("{k}/2");
        let (code, _, stderr) = mechlab_within(
            &["suite", s(&tiny), s(&twin), "--shard", &spec, "--out", s(shard)],
            QUICK,
        );
        assert!(code == 0 || code == 1, "{stderr}");
    }
    for out in [shards[0].join("inner"), dir.clone()] {
        let (code, _, stderr) = mechlab_within(&["merge", s(&shards[0]), s(&shards[1]), "--out", s(&out)], QUICK);
        assert_eq!(code, 2, "{stderr}");
        assert!(
            stderr.starts_with(&format!("error: {}: --out: ", out.display())) && stderr.contains("the input shard"),
            "{stderr}"
        );
    }
    assert!(!shards[0].join("inner").exists());
}

/// Defect 20: an error in `suite --shard` names the command line, not a scene.
#[test]
fn suite_shard_errors_name_the_command_line() {
    let dir = scratch("suite-shard");
    let tiny = drawer_scene(&dir, "tiny.toml", 0.05, "");
    for spec in ["1/2", "x/y", "2/1"] {
        let (code, _, stderr) =
            mechlab_within(&["suite", s(&tiny), "--shard", spec, "--out", s(&dir.join("o"))], QUICK);
        assert_eq!(code, 2, "{stderr}");
        assert!(stderr.starts_with("error: command line: --shard: "), "{spec}: {stderr}");
    }
}
