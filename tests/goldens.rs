//! Every bundled scene (`scenes/*.toml`) runs as it did when its golden file was
//! recorded: q and the opening at each whole simulated second and the `--json`
//! summary, to within [`SCENE_TOLERANCE`] and [`summary_tolerance`].
//! The scenes open slowly (a 20 % lighter drawer moves `drawer` by 3e-6 rad), so a
//! fast swing of the arm ([`swinging_arm`]) checks the inertial and velocity terms.
//!
//! Re-record (after a change to a bundled scene, with the build whose physics is
//! the reference): `MECHLAB_WRITE_GOLDENS=1 cargo test --release --test goldens`.

mod common;

use std::path::{Path, PathBuf};

use common::{root, setup};
use mechlab::run::{Observer, StepSample, run};
use mechlab::setup::RunModel;
use mechlab::sim::World;
use serde_json::{Value, json};

/// How far a trajectory may leave its golden one: joint angles [rad], opening [m or rad].
#[derive(Clone, Copy)]
struct Tolerance {
    q: f64,
    opening: f64,
}

/// The bundled scenes. The Rapier state is f32 (a 1 rad angle's ulp is 1.2e-7); the
/// drawers and doors drift by at most 1.1e-5 rad when only the rounding changes, but
/// the microwave's latch and dry friction amplify it: a 2e-8 relative change of its
/// stiffness moves it by 1.6e-4 rad, a 5e-7 change of its friction by 3.3e-4 rad.
const SCENE_TOLERANCE: Tolerance = Tolerance { q: 2e-3, opening: 1e-3 };

/// The swing, which ends before the drawer reaches its lower limit (an impact there
/// turns a rounding change into 1e-3 rad): a reordered sum moves it by 1.1e-6 rad.
const SWING_TOLERANCE: Tolerance = Tolerance { q: 1e-5, opening: 1e-5 };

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

/// Seconds the arm swings in [`swinging_arm`], and the period of its samples.
const SWING: (f64, f64) = (0.4, 0.05);

/// `drawer_vertical`'s arm under its joint impedance with set points swinging every
/// joint by 0.5 rad at 1.5 Hz: the arm lifts the drawer 0.18 m and lets it back down
/// in 0.4 s, against the grasp.
fn swinging_arm(sets: &[&str]) -> Value {
    let s = setup("drawer_vertical.toml", sets);
    let dt = s.scene.sim.dt;
    let impedance = RunModel::new(&s).impedance;
    let mut world = World::new(&s);
    let every = (SWING.1 / dt).round() as usize;
    let mut rows = Vec::new();
    for step in 0..(SWING.0 / dt).round() as usize {
        let t = step as f64 * dt;
        let q_v = s.q0.add_scalar(0.5 * (2.0 * std::f64::consts::PI * 1.5 * t).sin());
        let measured = world.measure();
        world.step(&impedance.torque(&s.robot, &measured.q, &measured.qd, &q_v).torque);
        if (step + 1) % every == 0 {
            let q: Vec<f64> = world.measure().q.iter().copied().collect();
            let opening = world.mechanism_state().position;
            rows.push(json!({"t": (step + 1) as f64 * dt, "q": q, "opening": opening}));
        }
    }
    json!({"trajectory": rows, "summary": {}})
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

fn rows(v: &Value) -> Vec<Value> {
    v["trajectory"].as_array().cloned().unwrap_or_default()
}

/// The largest deviation of q [rad] and of the opening from the golden trajectory.
fn largest_deviation(golden: &Value, actual: &Value) -> (f64, f64) {
    let mut largest = (0.0f64, 0.0f64);
    for (g, a) in rows(golden).iter().zip(&rows(actual)) {
        let dq = numbers(&g["q"])
            .zip(numbers(&a["q"]))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let dx = (g["opening"].as_f64().unwrap() - a["opening"].as_f64().unwrap()).abs();
        largest = (largest.0.max(dq), largest.1.max(dx));
    }
    largest
}

/// Where `actual` differs from `golden` by more than the tolerances, one line each.
fn differences(golden: &Value, actual: &Value, tolerance: Tolerance) -> Vec<String> {
    let mut out = Vec::new();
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
        if dq > tolerance.q {
            out.push(format!("t = {t} s: q is {dq:.3e} rad off"));
        }
        let dx = (g["opening"].as_f64().unwrap() - a["opening"].as_f64().unwrap()).abs();
        if dx > tolerance.opening {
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
fn bundled_scenes_and_the_swinging_arm_follow_their_golden_trajectories() {
    let write = std::env::var_os("MECHLAB_WRITE_GOLDENS").is_some();
    let scenes = bundled_scenes();
    let mut records: Vec<(PathBuf, Value, Tolerance)> = std::thread::scope(|scope| {
        let handles: Vec<_> = scenes.iter().map(|scene| scope.spawn(|| record(scene))).collect();
        let records = handles.into_iter().map(|h| h.join().unwrap());
        let paths = scenes.iter().map(|scene| golden_path(scene));
        paths.zip(records).map(|(p, r)| (p, r, SCENE_TOLERANCE)).collect()
    });
    records.push((
        golden_path(Path::new("swinging_arm")),
        swinging_arm(&[]),
        SWING_TOLERANCE,
    ));
    let mut failures = Vec::new();
    for (path, actual, tolerance) in &records {
        if write {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, serde_json::to_string_pretty(actual).unwrap() + "\n").unwrap();
            continue;
        }
        let Ok(text) = std::fs::read_to_string(path) else {
            failures.push(format!(
                "{}: no golden file (record it with MECHLAB_WRITE_GOLDENS=1)",
                path.display()
            ));
            continue;
        };
        let golden: Value = serde_json::from_str(&text).unwrap();
        let (dq, dx) = largest_deviation(&golden, actual);
        println!("{}: largest deviation q {dq:.2e} rad, opening {dx:.2e}", path.display());
        failures.extend(
            differences(&golden, actual, *tolerance)
                .into_iter()
                .map(|d| format!("{}: {d}", path.display())),
        );
    }
    assert!(
        failures.is_empty(),
        "trajectories off their goldens:\n{}",
        failures.join("\n")
    );
}

#[test]
fn a_one_percent_heavier_drawer_moves_the_swinging_arm_past_the_tolerance() {
    let golden: Value =
        serde_json::from_str(&std::fs::read_to_string(golden_path(Path::new("swinging_arm"))).unwrap()).unwrap();
    let heavier = swinging_arm(&["mechanism.mass=1.212"]);
    let (dq, dx) = largest_deviation(&golden, &heavier);
    println!("swinging arm, drawer 1 % heavier: q {dq:.2e} rad, opening {dx:.2e} m off");
    assert!(
        !differences(&golden, &heavier, SWING_TOLERANCE).is_empty(),
        "a 1 % heavier drawer stays within the tolerance"
    );
}

#[test]
fn a_drift_past_the_tolerance_is_reported() {
    let golden = json!({
        "trajectory": [{"t": 1.0, "q": [0.1, 0.2], "opening": 0.01}],
        "summary": {"opening": 0.3, "steps": 1000, "outcome": "opened"}
    });
    let tolerance = SCENE_TOLERANCE;
    assert!(differences(&golden, &golden, tolerance).is_empty());
    let mut moved = golden.clone();
    moved["trajectory"][0]["q"][1] = json!(0.2 + 2.0 * tolerance.q);
    moved["trajectory"][0]["opening"] = json!(0.01 + 2.0 * tolerance.opening);
    moved["summary"]["outcome"] = json!("timeout");
    let found = differences(&golden, &moved, tolerance);
    assert_eq!(found.len(), 3, "{found:?}");
}
