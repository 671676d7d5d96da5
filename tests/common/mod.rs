//! Helpers shared by the integration tests: the CLI, bundled scenes, scratch
//! folders, random configurations and decoding of recordings.
#![allow(dead_code)] // each test binary uses a different part

pub mod inputs;
pub mod oracle;

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use mechlab::commands::prepare;
use mechlab::random::{Random, SplitMix64};
use mechlab::record::{EVENTS, SIM_TIME, STEP};
use mechlab::robot::{JointVector, RobotModel};
use mechlab::scene::Override;
use mechlab::setup::AnySetup;
use mechlab::setup::Setup;
use rerun::components::{Scalar, Text};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{Scalars, StoreKind, TextLog};

/// How long a command of the tests may take before it counts as hung.
pub const HANG: Duration = Duration::from_secs(600);

/// Runs the `mechlab` binary: (exit code, stdout, stderr); fails after [`HANG`].
pub fn mechlab(args: &[&str]) -> (i32, String, String) {
    mechlab_within(args, HANG)
}

/// Runs the `mechlab` binary, killing it and failing the test after `limit`, so
/// that a regression that hangs fails instead of stalling the suite.
pub fn mechlab_within(args: &[&str], limit: Duration) -> (i32, String, String) {
    outcome(wait_within(spawn(args), limit, &args.join(" ")))
}

/// Runs the `mechlab` binary with environment variables set (`Some`) or removed
/// (`None`) for that process only.
pub fn mechlab_with_env(args: &[&str], env: &[(&str, Option<&str>)]) -> (i32, String, String) {
    outcome(wait_within(spawn_with_env(args, env), HANG, &args.join(" ")))
}

/// Exit code, stdout and stderr of a finished run.
fn outcome(out: Output) -> (i32, String, String) {
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Starts the `mechlab` binary with stdout and stderr piped.
pub fn spawn(args: &[&str]) -> Child {
    spawn_with_env(args, &[])
}

/// Starts the `mechlab` binary with stdout and stderr piped and `env` set or removed.
pub fn spawn_with_env(args: &[&str], env: &[(&str, Option<&str>)]) -> Child {
    let mut command = Command::new(env!("CARGO_BIN_EXE_mechlab"));
    command
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (name, value) in env {
        match value {
            Some(value) => command.env(name, value),
            None => command.env_remove(name),
        };
    }
    command.spawn().unwrap()
}

/// Waits for `child` and collects its output; kills it and panics after `limit`.
pub fn wait_within(mut child: Child, limit: Duration, what: &str) -> Output {
    let reader = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let stdout = reader(child.stdout.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let stderr = reader(child.stderr.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`mechlab {what}` still ran after {limit:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    }
}

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A bundled scene file.
pub fn scene(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// A bundled scene with `--set`-style overrides, ready to run.
pub fn setup_any(name: &str, sets: &[&str]) -> AnySetup {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    prepare(&scene(name), &overrides).unwrap()
}

/// A bundled scene of the 7-joint LWR with overrides, ready to run.
pub fn setup(name: &str, sets: &[&str]) -> Setup<7> {
    seven(setup_any(name, sets))
}

/// The set-up of a 7-joint arm.
pub fn seven(setup: AnySetup) -> Setup<7> {
    match setup {
        AnySetup::Seven(s) => s,
        other => panic!("expected a 7-joint arm, got {} joints", other.joint_count()),
    }
}

/// The bundled LWR as a 6-joint arm: its redundant elbow joint `lwr_e1` fixed at zero.
pub fn six_joint_urdf() -> String {
    let text = mechlab::scene::BUNDLED_URDF.replace(
        r#"<joint name="lwr_e1" type="revolute">"#,
        r#"<joint name="lwr_e1" type="fixed">"#,
    );
    assert_ne!(text, mechlab::scene::BUNDLED_URDF, "the LWR has a joint lwr_e1");
    text
}

/// A scene file for the 6-joint arm, written into `dir`: `drawer_vertical` with the
/// robot's URDF, initial_q and per-joint keys for six joints; `extra` is appended.
pub fn six_joint_scene(dir: &Path, extra: &str) -> PathBuf {
    std::fs::write(dir.join("lwr6.urdf"), six_joint_urdf()).unwrap();
    let scene = std::fs::read_to_string(scene("drawer_vertical.toml")).unwrap().replace(
        "initial_q = [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]",
        "urdf = \"lwr6.urdf\"\ninitial_q = [0.0, 0.6, -1.3, 0.0, 0.9, 0.0]",
    );
    let path = dir.join("drawer_vertical_6.toml");
    std::fs::write(&path, format!("{scene}\n{extra}")).unwrap();
    path
}

/// `drawer_vertical` on the 6-joint arm with overrides, ready to run.
pub fn six_joint_setup(sets: &[&str]) -> Setup<6> {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = scratch(&format!("six-joint-{call}"));
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    match prepare(&six_joint_scene(&dir, ""), &overrides).unwrap() {
        AnySetup::Six(s) => s,
        other => panic!("expected 6 joints, got {}", other.joint_count()),
    }
}

/// The columns of a study's `results.csv` after its leading keys: the `--json`
/// fields (`wall_time_s` left out), then the run facts.
pub const RESULT_FIELDS: [&str; 28] = [
    "scene",
    "strategy",
    "outcome",
    "abort_reason",
    "opening",
    "time_to_open",
    "sim_time",
    "steps",
    "rms_f_perp_estimated",
    "rms_f_perp_measured",
    "peak_force_measured",
    "rms_orientation_error",
    "start",
    "final_speed",
    "final_pull",
    "rms_f_perp_sensed",
    "rms_handle_moment",
    "peak_handle_moment",
    "rms_orientation_error_virtual",
    "peak_contact_force",
    "rms_contact_force",
    "first_contact_time",
    "first_contact",
    "run",
    "stiffness",
    "kappa",
    "estimator",
    "orientation_gain",
];

/// A study's results.csv as header and rows, without the measured `wall_time_s` column.
pub fn results(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let wall = header
        .iter()
        .position(|h| h == "wall_time_s")
        .expect("a wall_time_s column");
    let rows = reader
        .records()
        .map(|r| {
            r.unwrap()
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, c)| c.to_string())
                .collect()
        })
        .collect();
    let header = header.into_iter().filter(|h| h != "wall_time_s").collect();
    (header, rows)
}

/// A fresh, empty folder for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mechlab-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Random numbers and configurations of the tests: mechlab's [`SplitMix64`]
/// stream, its state kept here so that a test names it by its seed (`Lcg(7)`).
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        let mut stream = SplitMix64::new(self.0);
        let u = stream.unit();
        self.0 = stream.state();
        u
    }

    /// Uniform in [-1, 1).
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }

    /// A vector of M values uniform in [-1, 1).
    pub fn vector<const M: usize>(&mut self) -> nalgebra::SVector<f64, M> {
        nalgebra::SVector::from_fn(|_, _| self.symmetric())
    }

    /// A configuration inside the joint limits, `margin` (a fraction of each range) away
    /// from them; a continuous joint's angle is uniform in [-pi, pi).
    pub fn configuration<const N: usize>(&mut self, model: &RobotModel<N>, margin: f64) -> JointVector<N> {
        let (lower, upper) = (model.lower_limits(), model.upper_limits());
        JointVector::from_fn(|i, _| {
            if model.is_limited(i) {
                lower[i] + (upper[i] - lower[i]) * (margin + (1.0 - 2.0 * margin) * self.uniform())
            } else {
                std::f64::consts::PI * self.symmetric()
            }
        })
    }
}

/// The chunks of the recording (not the blueprint) among `msgs`.
pub fn recording_chunks(msgs: impl IntoIterator<Item = LogMsg>) -> Vec<Chunk> {
    msgs.into_iter()
        .filter_map(|msg| match msg {
            LogMsg::ArrowMsg(store, arrow) if store.kind() == StoreKind::Recording => {
                Some(Chunk::from_arrow_msg(&arrow).unwrap())
            }
            _ => None,
        })
        .collect()
}

/// Every message of an .rrd file; fails the test if the file does not decode to its end.
pub fn decode_file(path: &Path) -> Vec<LogMsg> {
    DecoderApp::decode_lazy(BufReader::new(File::open(path).unwrap()))
        .map(|msg| msg.unwrap())
        .collect()
}

pub fn chunks_of<'a>(chunks: &'a [Chunk], path: &'a str) -> impl Iterator<Item = &'a Chunk> + 'a {
    chunks.iter().filter(move |c| c.entity_path().to_string() == path)
}

/// The scalar series at `path` with both timelines: (step, sim_time [s], values
/// of the step), in step order.
pub fn timed_series(chunks: &[Chunk], path: &str) -> Vec<(i64, f64, Vec<f64>)> {
    let component = Scalars::descriptor_scalars().component;
    let mut rows: Vec<(i64, f64, Vec<f64>)> = chunks_of(chunks, path)
        .filter(|c| !c.is_static())
        .flat_map(|c| {
            let steps = c
                .iter_component_indices(STEP.into(), component)
                .map(|(t, _)| t.as_i64());
            let times = c
                .iter_component_indices(SIM_TIME.into(), component)
                .map(|(t, _)| t.as_i64() as f64 * 1e-9);
            let values = c
                .iter_component::<Scalar>(component)
                .map(|row| row.iter().map(|s| s.0.0).collect::<Vec<f64>>());
            steps
                .zip(times)
                .zip(values)
                .map(|((s, t), v)| (s, t, v))
                .collect::<Vec<_>>()
        })
        .collect();
    rows.sort_by_key(|(step, _, _)| *step);
    rows
}

/// The scalar series at `path`: (step, values of the step), in step order.
pub fn series(chunks: &[Chunk], path: &str) -> Vec<(i64, Vec<f64>)> {
    timed_series(chunks, path)
        .into_iter()
        .map(|(step, _, values)| (step, values))
        .collect()
}

/// The single-valued series at `path`, in step order.
pub fn scalar_series(chunks: &[Chunk], path: &str) -> Vec<(i64, f64)> {
    series(chunks, path)
        .into_iter()
        .map(|(step, values)| {
            assert_eq!(values.len(), 1, "{path} step {step}: {values:?}");
            (step, values[0])
        })
        .collect()
}

/// The texts of the event log, in order.
pub fn event_texts(chunks: &[Chunk]) -> Vec<String> {
    let component = TextLog::descriptor_text().component;
    chunks_of(chunks, EVENTS)
        .flat_map(|c| {
            c.iter_component::<Text>(component)
                .map(|row| row[0].as_str().to_string())
        })
        .collect()
}

/// The single-valued series at `path` with both timelines: (step, sim_time [s], value), in step order.
pub fn timed_scalar_series(chunks: &[Chunk], path: &str) -> Vec<(i64, f64, f64)> {
    timed_series(chunks, path)
        .into_iter()
        .map(|(step, time, values)| {
            assert_eq!(values.len(), 1, "{path} step {step}: {values:?}");
            (step, time, values[0])
        })
        .collect()
}

/// The event log: (sim_time [s], text), in time order.
pub fn timed_events(chunks: &[Chunk]) -> Vec<(f64, String)> {
    let component = TextLog::descriptor_text().component;
    let mut events: Vec<(f64, String)> = chunks_of(chunks, EVENTS)
        .flat_map(|c| {
            let times = c
                .iter_component_indices(SIM_TIME.into(), component)
                .map(|(t, _)| t.as_i64() as f64 * 1e-9);
            let texts = c
                .iter_component::<Text>(component)
                .map(|row| row[0].as_str().to_string());
            times.zip(texts).collect::<Vec<_>>()
        })
        .collect();
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    events
}

/// Waits until `ready()` holds, polling every 5 ms: the readiness marker a test
/// sends a signal after. Fails if `child` ends first or after [`HANG`].
pub fn wait_until(child: &mut Child, what: &str, ready: impl Fn() -> bool) {
    let started = Instant::now();
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("`mechlab` ended ({status}) before {what}");
        }
        if started.elapsed() > HANG {
            let _ = child.kill();
            panic!("{what}: not after {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The size of the file mechlab stages for `target` (`.<name>.partial-<pid>`), 0 if none yet.
pub fn staged_size(target: &Path, pid: u32) -> u64 {
    let name = target.file_name().unwrap().to_string_lossy();
    let staged = target.with_file_name(format!(".{name}.partial-{pid}"));
    std::fs::metadata(staged).map_or(0, |m| m.len())
}

/// Whether process `pid` has installed its handler for SIGINT (its `SigCgt` mask
/// in /proc): from then on it ends cleanly on a signal.
pub fn catches_sigint(pid: u32) -> bool {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigCgt:"))
        .and_then(|mask| u64::from_str_radix(mask.trim(), 16).ok())
        .is_some_and(|mask| mask & (1 << (nix::libc::SIGINT - 1)) != 0)
}

/// What a run's summary must agree with: the scene's period, budget and travel.
pub struct RunBounds {
    pub dt: f64,
    pub duration: f64,
    pub range: [f64; 2],
    pub stop_opening: f64,
}

/// A `--json` summary is finite and consistent with itself, the scene and the exit code.
pub fn assert_consistent_summary(summary: &serde_json::Value, code: i32, bounds: &RunBounds) {
    let number = |key: &str| {
        summary[key]
            .as_f64()
            .unwrap_or_else(|| panic!("`{key}` is not a finite number in {summary}"))
    };
    let outcome = summary["outcome"].as_str().unwrap_or_default();
    let expected_code = match outcome {
        "opened" => 0,
        "timeout" | "aborted" | "diverged" => 1,
        other => panic!("outcome `{other}` in {summary}"),
    };
    assert_eq!(code, expected_code, "{summary}");
    let steps = summary["steps"].as_u64().unwrap();
    let sim_time = number("sim_time");
    assert!((sim_time - steps as f64 * bounds.dt).abs() < 1e-9, "{summary}");
    assert!(sim_time <= bounds.duration + 0.5 * bounds.dt, "{summary}");
    if outcome == "timeout" {
        assert!(sim_time >= bounds.duration - 1.5 * bounds.dt, "{summary}");
    }
    let opening = number("opening");
    let slack = 0.01 * (bounds.range[1] - bounds.range[0]);
    assert!(
        opening >= bounds.range[0] - slack && opening <= bounds.range[1] + slack,
        "opening outside {:?}: {summary}",
        bounds.range
    );
    match outcome {
        "opened" => {
            assert_eq!(summary["time_to_open"].as_f64(), Some(sim_time), "{summary}");
            assert!(opening >= bounds.stop_opening - 1e-4, "{summary}");
        }
        _ => assert!(summary["time_to_open"].is_null(), "{summary}"),
    }
    match outcome {
        "aborted" | "diverged" => assert!(
            summary["abort_reason"].as_str().is_some_and(|r| !r.is_empty()),
            "{summary}"
        ),
        _ => assert!(summary["abort_reason"].is_null(), "{summary}"),
    }
    for key in ["rms_f_perp_estimated", "rms_f_perp_measured", "peak_force_measured"] {
        assert!(number(key) >= 0.0, "{key}: {summary}");
    }
}
