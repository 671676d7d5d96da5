//! What a run writes, value by value, from the command line: the `--json`
//! summary, every `--trace` column and the recording, checked against each other
//! and against figures computed here (the URDF's own kinematics and gravity, the
//! definitions in docs/commands.md), never against the code that wrote them.

mod common;

use std::path::Path;

use common::oracle::{Trace, UrdfArm, trace_header};
use common::{decode_file, mechlab, recording_chunks, scene, scratch, timed_events, timed_scalar_series};
use nalgebra::{UnitQuaternion, Vector3};
use rerun::log::Chunk;
use serde_json::Value;

/// The bundled LWR's joint count.
const NJ: usize = 7;
/// The force window of the safety stop and the peak (docs/commands.md: 10 ms).
const FORCE_WINDOW_S: f64 = 0.01;

/// What one `mechlab run --json --trace [--record]` wrote.
struct Outputs {
    code: i32,
    summary: Value,
    trace: Trace,
    /// `None` without `--record`.
    chunks: Option<Vec<Chunk>>,
}

fn run_with_outputs(test: &str, scene_file: &Path, sets: &[&str], record: bool) -> Outputs {
    let dir = scratch(test);
    let trace = dir.join("trace.csv");
    let rrd = dir.join("run.rrd");
    let mut args = vec![
        "run".to_string(),
        scene_file.to_str().unwrap().to_string(),
        "--json".into(),
        "--trace".into(),
        trace.to_str().unwrap().into(),
    ];
    if record {
        args.extend(["--record".into(), rrd.to_str().unwrap().into()]);
    }
    for set in sets {
        args.extend(["--set".into(), set.to_string()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, stdout, stderr) = mechlab(&args);
    let summary: Value = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{test}: {e}: `{stdout}` {stderr}"));
    let outputs = Outputs {
        code,
        summary,
        trace: Trace::read(&trace),
        chunks: record.then(|| recording_chunks(decode_file(&rrd))),
    };
    std::fs::remove_dir_all(&dir).unwrap();
    outputs
}

fn number(summary: &Value, key: &str) -> f64 {
    summary[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {summary}"))
}

fn close(a: f64, b: f64, relative: f64) -> bool {
    (a - b).abs() <= relative * a.abs().max(b.abs()).max(1e-12)
}

fn rms(values: &[f64]) -> f64 {
    (values.iter().map(|x| x * x).sum::<f64>() / values.len() as f64).sqrt()
}

/// The summary's figures recomputed from the trace's rows; the exit code from the outcome.
fn assert_summary_is_the_trace_s(out: &Outputs, dt: f64, stop_opening: f64) {
    let (s, trace) = (&out.summary, &out.trace);
    assert_eq!(trace.header, trace_header(NJ));
    let steps = s["steps"].as_u64().unwrap() as usize;
    assert_eq!(trace.rows.len(), steps, "one row per step");
    for (k, t) in trace.values("t").iter().enumerate() {
        assert!((t - k as f64 * dt).abs() < 1e-9, "row {k}: t = {t}");
    }
    let sim_time = number(s, "sim_time");
    assert!(
        (sim_time - steps as f64 * dt).abs() < 1e-9,
        "sim_time {sim_time}, {steps} steps"
    );
    let outcome = s["outcome"].as_str().unwrap();
    assert_eq!(out.code, if outcome == "opened" { 0 } else { 1 }, "{s}");
    match outcome {
        "opened" => assert_eq!(s["time_to_open"].as_f64(), Some(sim_time), "{s}"),
        _ => assert!(s["time_to_open"].is_null(), "{s}"),
    }

    // f_perp: the part of each force across the true tangent, per row and as RMS.
    for (force, perp, key) in [
        ("f_est", "f_perp_est", "rms_f_perp_estimated"),
        ("f_meas", "f_perp_meas", "rms_f_perp_measured"),
    ] {
        let perps = trace.values(perp);
        for (k, p) in perps.iter().enumerate() {
            let (f, tangent) = (trace.vector(k, force), trace.vector(k, "tangent"));
            let across = (f - tangent * tangent.dot(&f)).norm();
            assert!(
                (p - across).abs() < 1e-9 * (1.0 + f.norm()),
                "row {k}: {perp} {p}, {force} gives {across}"
            );
        }
        assert!(
            close(rms(&perps), number(s, key), 1e-9),
            "{key}: trace {} vs {s}",
            rms(&perps)
        );
    }
    for k in 0..steps {
        assert!(
            (trace.vector(k, "tangent").norm() - 1.0).abs() < 1e-9,
            "row {k}: tangent not unit"
        );
        assert!(
            (trace.vector(k, "d").norm() - 1.0).abs() < 1e-9,
            "row {k}: d not unit: {}",
            trace.vector(k, "d").norm()
        );
    }

    // The peak: the largest mean of the measured force over the 10 ms window.
    let window = (FORCE_WINDOW_S / dt).round() as usize;
    let peak = (0..steps)
        .map(|k| {
            let from = (k + 1).saturating_sub(window);
            let sum: Vector3<f64> = (from..=k).map(|i| trace.vector(i, "f_meas")).sum();
            (sum / (k + 1 - from) as f64).norm()
        })
        .fold(0.0, f64::max);
    assert!(
        close(peak, number(s, "peak_force_measured"), 1e-9),
        "peak {peak} vs {s}"
    );

    // The opening: the mechanism's position after the last row's step.
    let positions = trace.values("mech_pos");
    let velocities = trace.values("mech_vel");
    let opening = number(s, "opening");
    let (last, speed) = (positions[steps - 1], velocities[steps - 1].abs());
    // Over a diverging last step the speed itself jumps.
    let slack = if outcome == "diverged" { 1e-3 } else { 1e-6 };
    assert!(
        (opening - last).abs() <= 2.0 * dt * speed + slack,
        "opening {opening}, last row at {last} moving at {speed}"
    );
    if outcome == "opened" {
        assert!(
            last < stop_opening - 1e-4 && opening >= stop_opening - 1e-4,
            "{last} -> {opening}"
        );
    }
}

/// The angle between the tool's orientation goal and its orientation, as
/// docs/commands.md defines it (`rms_orientation_error`), for `mode` with the start orientation `start`.
fn orientation_error(mode: &str, start: &UnitQuaternion<f64>, actual: &UnitQuaternion<f64>, d: &Vector3<f64>) -> f64 {
    let goal = match mode {
        "hold" => *start,
        _ => {
            let turn = UnitQuaternion::rotation_between(&(start * Vector3::z()), &-d).expect("not opposite");
            turn * start
        }
    };
    let error = (goal * actual.inverse()).scaled_axis();
    match mode {
        "caging" => {
            let y = actual * Vector3::y();
            (error - y * y.dot(&error)).norm()
        }
        _ => error.norm(),
    }
}

/// `rms_orientation_error` from the traced tool orientations and d, the start
/// orientation from the kinematics of the summary's `q0`.
fn assert_orientation_error_is_the_trace_s(out: &Outputs, arm: &UrdfArm, mode: &str) {
    let q0: Vec<f64> = out.summary["q0"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let start = arm.tool(&q0).rotation;
    let errors: Vec<f64> = (0..out.trace.rows.len())
        .map(|k| orientation_error(mode, &start, &out.trace.tool(k).rotation, &out.trace.vector(k, "d")))
        .collect();
    let expected = rms(&errors);
    let reported = number(&out.summary, "rms_orientation_error");
    assert!(
        (expected - reported).abs() < 1e-9 + 1e-6 * expected,
        "{mode}: trace gives {expected}, summary {reported}"
    );
}

/// Every `stride`-th row: the tool pose is the kinematics of q, qd the difference
/// of successive q, f_est the impedance force of q_v and the next row's q, and tau
/// the impedance torque: stiffness, gravity and a damping that opposes qd.
fn assert_trace_kinematics(trace: &Trace, arm: &UrdfArm, stiffness: &[f64], dt: f64, stride: usize) {
    let gravity = Vector3::new(0.0, 0.0, -9.81);
    let mut worst_damping_share: f64 = 0.0;
    for k in (0..trace.rows.len() - 1).step_by(stride) {
        let q = trace.joints(k, "q", NJ);
        let (tool, traced) = (arm.tool(&q), trace.tool(k));
        let position_error = (tool.translation.vector - traced.translation.vector).norm();
        let angle_error = tool.rotation.angle_to(&traced.rotation);
        assert!(
            position_error < 1e-9 && angle_error < 1e-9,
            "row {k}: tool {position_error} m, {angle_error} rad off"
        );

        let next = trace.joints(k + 1, "q", NJ);
        let qd = trace.joints(k + 1, "qd", NJ);
        for i in 0..NJ {
            let difference = (next[i] - q[i]) / dt;
            assert!(
                (qd[i] - difference).abs() < 1e-6,
                "row {}: qd{i} {} vs {difference}",
                k + 1,
                qd[i]
            );
        }

        let q_v = trace.joints(k, "qv", NJ);
        let expected = arm.impedance_force(&next, &q_v, stiffness);
        let f_est = trace.vector(k, "f_est");
        assert!(
            (f_est - expected).norm() < 1e-4 * (1.0 + expected.norm()),
            "row {k}: f_est {f_est:?}, the impedance gives {expected:?}"
        );

        let tau = trace.joints(k, "tau", NJ);
        let qd = trace.joints(k, "qd", NJ);
        let hold = arm.gravity_torques(&q, &gravity);
        for i in 0..NJ {
            let spring = stiffness[i] * (q_v[i] - q[i]);
            let rest = tau[i] - spring - hold[i];
            // What is left is damping: against the joint's motion, never with it.
            assert!(
                rest * qd[i] <= 1e-9 || rest.abs() < 1e-6,
                "row {k} joint {i}: tau {} - spring {spring} - gravity {} = {rest} with qd {}",
                tau[i],
                hold[i],
                qd[i]
            );
            worst_damping_share = worst_damping_share.max(rest.abs() / (1.0 + tau[i].abs()));
        }
    }
    assert!(
        worst_damping_share < 0.5,
        "damping took {worst_damping_share} of a torque"
    );
}

/// The recording's per-step series are the trace's columns at the same step and
/// sim_time; its events say what the summary says, at the summary's sim_time.
fn assert_recording_is_the_trace_s(out: &Outputs, dt: f64) -> Vec<(f64, String)> {
    let chunks = out.chunks.as_ref().expect("a recording");
    for (path, column) in [
        ("/plots/f_perp/estimated", "f_perp_est"),
        ("/plots/f_perp/measured", "f_perp_meas"),
    ] {
        let series = timed_scalar_series(chunks, path);
        let values = out.trace.values(column);
        assert_eq!(series.len(), values.len(), "{path}");
        for (k, (step, time, value)) in series.iter().enumerate() {
            assert_eq!(*step, k as i64, "{path}");
            assert!(
                (time - k as f64 * dt).abs() < 1e-8,
                "{path} step {k} at sim_time {time}"
            );
            assert_eq!(*value, values[k], "{path} step {k}");
        }
    }
    // The plots that come with the 3D frames show the row of their step.
    let positions = out.trace.values("mech_pos");
    let opening = timed_scalar_series(chunks, "/plots/opening");
    // The 3D state comes at 30 Hz: every 33rd step at dt = 1 ms.
    let expected = (positions.len() as f64 * dt * 30.0).floor();
    assert!(
        opening.len() as f64 >= expected && !opening.is_empty(),
        "{} opening samples for {} steps",
        opening.len(),
        positions.len()
    );
    for (step, time, value) in opening {
        assert!(
            (time - step as f64 * dt).abs() < 1e-8,
            "/plots/opening step {step} at {time}"
        );
        assert_eq!(value, positions[step as usize], "/plots/opening step {step}");
    }
    let events = timed_events(chunks);
    let (first, last) = (&events[0], events.last().unwrap());
    assert_eq!(first.0, 0.0);
    assert!(first.1.starts_with("start pose reached"), "{events:?}");
    assert!(
        (last.0 - number(&out.summary, "sim_time")).abs() < 1e-8,
        "{events:?} vs {}",
        out.summary
    );
    events
}

#[test]
fn a_drawer_s_summary_trace_and_recording_agree_value_by_value() {
    let out = run_with_outputs("drawer", &scene("drawer_vertical.toml"), &[], true);
    assert_eq!(out.summary["outcome"], "opened", "{}", out.summary);
    assert_summary_is_the_trace_s(&out, 0.001, 0.3);
    let arm = UrdfArm::bundled();
    assert_orientation_error_is_the_trace_s(&out, &arm, "align");
    assert_trace_kinematics(&out.trace, &arm, &[100.0; NJ], 0.001, 97);
    // A prismatic guide along z: the tangent is its axis; d is fixed at the scene's direction.
    for k in 0..out.trace.rows.len() {
        assert_eq!(out.trace.vector(k, "tangent"), Vector3::z(), "row {k}");
        assert_eq!(out.trace.vector(k, "d"), Vector3::z(), "row {k}");
    }
    // mech_vel is the rate of mech_pos (the engine integrates the position with the
    // new velocity and corrects it a little, in f32); the grasp carries the drawer's weight, 1.2 kg, wherever it
    // moves steadily.
    let (positions, velocities) = (out.trace.values("mech_pos"), out.trace.values("mech_vel"));
    let integral: f64 = velocities[1..].iter().sum::<f64>() * 0.001;
    let travel = positions.last().unwrap() - positions[0];
    assert!(
        (integral - travel).abs() < 0.01 * travel,
        "mech_vel integrates to {integral} m, mech_pos moved {travel} m"
    );
    for k in 1000..positions.len() {
        let rate = (positions[k] - positions[k - 1]) / 0.001;
        assert!(
            (velocities[k] - rate).abs() < 3e-3,
            "row {k}: mech_vel {} vs {rate}",
            velocities[k]
        );
    }
    let steady: Vec<f64> = (2..positions.len())
        .filter(|&k| (velocities[k] - velocities[k - 1]).abs() < 1e-5 && velocities[k] > 1e-3)
        .map(|k| out.trace.vector(k, "f_meas").z)
        .collect();
    let mean = steady.iter().sum::<f64>() / steady.len() as f64;
    println!("{} steady rows, mean measured lift {mean} N", steady.len());
    assert!(
        steady.len() > 1000 && (mean - 1.2 * 9.81).abs() < 0.01 * 1.2 * 9.81,
        "{} rows, {mean} N",
        steady.len()
    );
    // The rigid grasp carries the tool with the drawer.
    let (lift, travel) = (
        out.trace.tool(out.trace.rows.len() - 1).translation.z - out.trace.tool(0).translation.z,
        out.trace.values("mech_pos").last().unwrap() - out.trace.values("mech_pos")[0],
    );
    assert!(
        (lift - travel).abs() < 1e-3,
        "the tool rose {lift} m, the drawer {travel} m"
    );
    let events = assert_recording_is_the_trace_s(&out, 0.001);
    let opened = format!("opened: reached {:.4}", number(&out.summary, "opening"));
    assert_eq!(events.last().unwrap().1, opened, "{events:?}");
}

#[test]
fn a_latched_door_s_events_come_at_the_rows_where_they_happen() {
    let out = run_with_outputs("microwave", &scene("microwave.toml"), &[], true);
    assert_eq!(out.summary["outcome"], "opened", "{}", out.summary);
    let dt = 0.001;
    assert_summary_is_the_trace_s(&out, dt, 1.396);
    assert_orientation_error_is_the_trace_s(&out, &UrdfArm::bundled(), "align");
    // A hinge about z: the tangent is horizontal and across the radius to the handle.
    let axis = Vector3::z();
    for k in (0..out.trace.rows.len()).step_by(101) {
        let tangent = out.trace.vector(k, "tangent");
        assert!(
            tangent.dot(&axis).abs() < 1e-9,
            "row {k}: tangent {tangent:?} not across the hinge"
        );
    }
    let events = assert_recording_is_the_trace_s(&out, dt);
    // The latch event at the step after which the door first stood past the catch.
    let positions = out.trace.values("mech_pos");
    let past = positions.iter().position(|x| *x >= 0.03).expect("past the catch");
    let latch = events
        .iter()
        .find(|(_, text)| text.starts_with("latch released"))
        .unwrap_or_else(|| panic!("{events:?}"));
    assert_eq!(latch.1, format!("latch released at opening {:.4}", positions[past]));
    assert!((latch.0 - past as f64 * dt).abs() < 1e-8, "{latch:?} vs row {past}");
    let opened = format!("opened: reached {:.4}", number(&out.summary, "opening"));
    assert_eq!(events.last().unwrap().1, opened, "{events:?}");
}

#[test]
fn each_orientation_mode_reports_the_error_of_its_own_goal() {
    let arm = UrdfArm::bundled();
    for mode in ["hold", "caging"] {
        let out = run_with_outputs(
            mode,
            &scene("door.toml"),
            &[&format!("controller.orientation={mode}"), "sim.duration=4"],
            false,
        );
        assert_summary_is_the_trace_s(&out, 0.001, 1.2);
        assert_orientation_error_is_the_trace_s(&out, &arm, mode);
    }
}

#[test]
fn a_blocked_run_exits_1_and_its_recording_ends_with_the_reason() {
    let out = run_with_outputs(
        "blocked",
        &scene("microwave.toml"),
        &["mechanism.latch.release=1000"],
        true,
    );
    assert_eq!(out.summary["outcome"], "aborted", "{}", out.summary);
    let reason = out.summary["abort_reason"].as_str().unwrap();
    assert!(reason.starts_with("blocked: "), "{reason}");
    assert_summary_is_the_trace_s(&out, 0.001, 1.396);
    let events = assert_recording_is_the_trace_s(&out, 0.001);
    assert_eq!(events.last().unwrap().1, format!("aborted: {reason}"));
}

#[test]
fn a_run_out_of_time_exits_1_at_its_duration() {
    let out = run_with_outputs("timeout", &scene("drawer_vertical.toml"), &["sim.duration=2"], true);
    assert_eq!(out.summary["outcome"], "timeout", "{}", out.summary);
    assert!(out.summary["abort_reason"].is_null());
    assert_eq!(out.summary["steps"], 2000);
    assert_summary_is_the_trace_s(&out, 0.001, 0.3);
    let events = assert_recording_is_the_trace_s(&out, 0.001);
    assert!(events.last().unwrap().1.starts_with("timeout: "), "{events:?}");
}

/// Runs `mechlab args` with files limited to `bytes` (RLIMIT_FSIZE, SIGXFSZ
/// ignored): every write past that fails with EFBIG, as on a full disk.
fn mechlab_with_file_limit(args: &[&str], bytes: u64) -> (i32, String, String) {
    use std::os::unix::process::CommandExt;
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_mechlab"));
    command.args(args).stdin(std::process::Stdio::null());
    // SAFETY: between fork and exec only the async-signal-safe setrlimit and signal are called.
    unsafe {
        command.pre_exec(move || {
            use nix::libc;
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let limit = libc::rlimit {
                rlim_cur: bytes,
                rlim_max: bytes,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let out = common::wait_within(
        command
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
        common::HANG,
        &args.join(" "),
    );
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The entries of `dir` other than `keep`.
fn entries_besides(dir: &Path, keep: &[&str]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| !keep.contains(&name.as_str()))
        .collect()
}

#[test]
fn studies_that_cannot_write_their_out_directory_exit_3_naming_it() {
    let dir = scratch("study-write-failure");
    let text = std::fs::read_to_string(scene("drawer_vertical.toml"))
        .unwrap()
        .replace("duration = 40.0", "duration = 0.05");
    let tiny = dir.join("tiny.toml");
    std::fs::write(&tiny, text).unwrap();
    let out = dir.join("out");
    let (tiny, out_str) = (tiny.to_str().unwrap(), out.to_str().unwrap());
    for args in [
        vec!["sweep", tiny, "--over", "controller.kappa=5,10", "--out", out_str],
        vec!["suite", tiny, "--out", out_str],
        vec!["generate", "--count", "4", "--seed", "3", "--out", out_str],
    ] {
        let (code, stdout, stderr) = mechlab_with_file_limit(&args, 100);
        assert_eq!(code, 3, "{args:?}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: {out_str}: --out: cannot write: ")),
            "{args:?}: {stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}: {stdout}");
        assert!(!out.exists(), "{args:?}: left {out_str}");
        assert!(
            entries_besides(&dir, &["tiny.toml"]).is_empty(),
            "{args:?}: left {:?}",
            entries_besides(&dir, &["tiny.toml"])
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A joint turning at over ten times its velocity limit is divergence: an arm whose
/// shoulder (joint 2) may turn at only 1 mrad/s (the least a URDF may give) diverges
/// as soon as the pull moves it.
#[test]
fn a_run_that_diverges_exits_1_with_a_complete_trace_and_recording() {
    let dir = scratch("diverged-scene");
    let urdf = mechlab::scene::BUNDLED_URDF;
    let shoulder = urdf.find(r#"<joint name="lwr_a2""#).expect("the LWR's joint lwr_a2");
    let velocity = shoulder + urdf[shoulder..].find(r#"velocity=""#).unwrap() + r#"velocity=""#.len();
    let end = velocity + urdf[velocity..].find('"').unwrap();
    let slow = format!("{}0.001{}", &urdf[..velocity], &urdf[end..]);
    std::fs::write(dir.join("slow.urdf"), slow).unwrap();
    let text = std::fs::read_to_string(scene("drawer_vertical.toml"))
        .unwrap()
        .replace("[robot]\n", "[robot]\nurdf = \"slow.urdf\"\n");
    let scene_file = dir.join("slow.toml");
    std::fs::write(&scene_file, text).unwrap();
    let out = run_with_outputs("diverged", &scene_file, &[], true);
    assert_eq!(out.summary["outcome"], "diverged", "{}", out.summary);
    let reason = out.summary["abort_reason"].as_str().unwrap();
    assert!(reason.starts_with("joint 2 turns at "), "{reason}");
    assert_summary_is_the_trace_s(&out, 0.001, 0.3);
    let events = assert_recording_is_the_trace_s(&out, 0.001);
    assert_eq!(events.last().unwrap().1, format!("diverged: {reason}"), "{events:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
