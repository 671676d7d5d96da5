//! Values and files a careless or hostile user gives: refused naming the key,
//! or run consistently. Numbers the engine's f32 cannot hold, non-finite
//! worlds, tiny and huge directions, endless files, kind-specific keys on
//! another kind, the largest period, escaped names, and every numeric key at
//! extreme values.

mod common;

use common::inputs::{QUICK, s, tiny_scene};

use common::{Lcg, RunBounds, assert_consistent_summary, mechlab_within, scene, scratch, setup};

use std::path::{Path, PathBuf};

use std::sync::mpsc;
use std::time::Duration;

use mechlab::run::{NoObserver, Outcome, run};
use mechlab::scene::{Override, Scene, parse_value};
use mechlab::setup::AnySetup;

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
    ("drawer_vertical.toml", "grasp.misalignment", &[]),
    ("drawer_vertical.toml", "grasp.misalignment_axis", &[0.0, 1.0, 0.0]),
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
const RELATED_CHECKS: [(&str, &str, &str); 11] = [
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
    // A mechanism's frame follows its axis, handle and size: every start may then lie
    // in it (the seed's and the workbench's own, whose key the error names).
    ("mechanism.axis", "mechanism.handle", "intersects"),
    ("mechanism.front_size", "mechanism.handle", "intersects"),
    ("mechanism.frame_depth", "mechanism.handle", "intersects"),
    ("mechanism.hinge", "mechanism.handle", "intersects"),
    ("mechanism.range", "mechanism.handle", "intersects"),
    // The tool turned with another approach: an arm link may then lie in the moving part.
    ("grasp.approach", "mechanism.handle", "intersects"),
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
