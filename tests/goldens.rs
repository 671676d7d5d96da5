//! Every bundled scene (`scenes/*.toml`) runs as it did when its golden file was
//! recorded: q and the opening at each whole simulated second and the `--json`
//! summary, to within [`Q_TOLERANCE`], [`OPENING_TOLERANCE`] and [`summary_tolerance`].
//!
//! Re-record (after a change to a bundled scene, with the build whose physics is
//! the reference): `MECHLAB_WRITE_GOLDENS=1 cargo test --release --test goldens`.

mod common;

use std::path::{Path, PathBuf};

use common::{root, setup};
use mechlab::run::{Observer, StepSample, run};
use mechlab::sim::World;
use serde_json::{Value, json};

/// Joint angles [rad]: the Rapier state is f32 (a 1 rad angle's ulp is 1.2e-7), and
/// a change that only reorders its sums moves a whole run by less than 1e-5.
const Q_TOLERANCE: f64 = 2e-4;
/// The opening [m or rad], as the joint angles.
const OPENING_TOLERANCE: f64 = 2e-4;

/// The tolerance of one `--json` number: the end of a run falls on the step where
/// the opening crosses its goal, so a drift of a few steps is allowed there.
fn summary_tolerance(key: &str, golden: f64) -> f64 {
    match key {
        "time_to_open" | "sim_time" => 0.01,
        "steps" => 10.0,
        _ => 1e-4 + 0.02 * golden.abs(),
    }
}

/// The keys of the summary that do not describe the physics.
const UNCHECKED: &[&str] = &["wall_time_s"];

/// q and the opening at each whole simulated second.
#[derive(Default)]
struct EverySecond {
    rows: Vec<Value>,
}

impl<const N: usize> Observer<N> for EverySecond {
    fn step(&mut self, sample: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        let second = sample.t.round();
        if (sample.t - second).abs() < 1e-9 {
            let q: Vec<f64> = sample.q.iter().copied().collect();
            self.rows.push(json!({"t": second, "q": q, "opening": sample.mech_pos}));
        }
        Ok(())
    }
}

/// The golden record of a scene: its trajectory and its summary.
fn record(scene: &Path) -> Value {
    let name = scene.file_name().unwrap().to_str().unwrap();
    let s = setup(name, &[]);
    let mut seconds = EverySecond::default();
    let summary = run(&s, &mut seconds, None).unwrap();
    let mut summary: Value = serde_json::from_str(&summary.to_json()).unwrap();
    for key in UNCHECKED {
        summary.as_object_mut().unwrap().remove(*key);
    }
    json!({"trajectory": seconds.rows, "summary": summary})
}

fn bundled_scenes() -> Vec<PathBuf> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    scenes
}

fn golden_path(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().unwrap().to_str().unwrap();
    root().join("tests/goldens").join(format!("{stem}.json"))
}

/// Where `actual` differs from `golden` by more than the tolerances, one line each.
fn differences(golden: &Value, actual: &Value) -> Vec<String> {
    let mut out = Vec::new();
    let rows = |v: &Value| v["trajectory"].as_array().cloned().unwrap_or_default();
    let (golden_rows, actual_rows) = (rows(golden), rows(actual));
    if golden_rows.len() != actual_rows.len() {
        out.push(format!(
            "{} seconds recorded, {} now",
            golden_rows.len(),
            actual_rows.len()
        ));
    }
    for (g, a) in golden_rows.iter().zip(&actual_rows) {
        let t = &g["t"];
        let dq = numbers(&g["q"])
            .zip(numbers(&a["q"]))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        if dq > Q_TOLERANCE {
            out.push(format!("t = {t} s: q is {dq:.3e} rad off"));
        }
        let dx = (g["opening"].as_f64().unwrap() - a["opening"].as_f64().unwrap()).abs();
        if dx > OPENING_TOLERANCE {
            out.push(format!("t = {t} s: the opening is {dx:.3e} off"));
        }
    }
    let (g, a) = (&golden["summary"], &actual["summary"]);
    for (key, golden_value) in g.as_object().unwrap() {
        let actual_value = &a[key];
        let close = match (golden_value.as_f64(), actual_value.as_f64()) {
            (Some(x), Some(y)) => (x - y).abs() <= summary_tolerance(key, x),
            _ if key == "q0" => numbers(golden_value)
                .zip(numbers(actual_value))
                .all(|(x, y)| (x - y).abs() <= 1e-12),
            _ => golden_value == actual_value,
        };
        if !close {
            out.push(format!("summary `{key}`: {golden_value} recorded, {actual_value} now"));
        }
    }
    out
}

fn numbers(v: &Value) -> impl Iterator<Item = f64> + '_ {
    v.as_array().into_iter().flatten().map(|x| x.as_f64().unwrap())
}

#[test]
fn bundled_scenes_follow_their_golden_trajectories() {
    let write = std::env::var_os("MECHLAB_WRITE_GOLDENS").is_some();
    let scenes = bundled_scenes();
    let records: Vec<Value> = std::thread::scope(|scope| {
        let handles: Vec<_> = scenes.iter().map(|scene| scope.spawn(|| record(scene))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut failures = Vec::new();
    for (scene, actual) in scenes.iter().zip(&records) {
        let path = golden_path(scene);
        if write {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, serde_json::to_string_pretty(actual).unwrap() + "\n").unwrap();
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&path) else {
            failures.push(format!(
                "{}: no golden file (record it with MECHLAB_WRITE_GOLDENS=1)",
                path.display()
            ));
            continue;
        };
        let golden: Value = serde_json::from_str(&text).unwrap();
        failures.extend(
            differences(&golden, actual)
                .into_iter()
                .map(|d| format!("{}: {d}", scene.display())),
        );
    }
    assert!(
        failures.is_empty(),
        "trajectories off their goldens:\n{}",
        failures.join("\n")
    );
}

#[test]
fn a_drift_past_the_tolerance_is_reported() {
    let golden = json!({
        "trajectory": [{"t": 1.0, "q": [0.1, 0.2], "opening": 0.01}],
        "summary": {"opening": 0.3, "steps": 1000, "outcome": "opened"}
    });
    assert!(differences(&golden, &golden).is_empty());
    let mut moved = golden.clone();
    moved["trajectory"][0]["q"][1] = json!(0.2 + 2.0 * Q_TOLERANCE);
    moved["trajectory"][0]["opening"] = json!(0.01 + 2.0 * OPENING_TOLERANCE);
    moved["summary"]["outcome"] = json!("timeout");
    assert_eq!(
        differences(&golden, &moved).len(),
        3,
        "{:?}",
        differences(&golden, &moved)
    );
}
