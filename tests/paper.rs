//! The paper study compared fairly (issue 11): matched speed, what the robot
//! senses, and the velocity filter finding the tangent from a wrong first guess.

mod common;

use common::oracle::UrdfArm;
use common::setup;
use mechlab::run::{Run, Stepped};
use mechlab::scene::{Scene, sweep_overrides};
use nalgebra::Vector3;

/// The paper scene with the speed-matched comparison's `[sweep]`
/// (docs/paper/matched.toml) instead of its own, as docs/paper/reproduce.sh builds it.
fn matched_scene() -> Scene {
    let text = std::fs::read_to_string(common::scene("paper_drawer.toml")).unwrap();
    let matched = std::fs::read_to_string(common::root().join("docs/paper/matched.toml")).unwrap();
    let sweep = |t: &str| t.find("\n[sweep]").map(|i| i + 1).expect("a [sweep] table");
    let combined = format!("{}{}", &text[..sweep(&text)], &matched[sweep(&matched)..]);
    let path = common::scratch("matched_scene").join("paper_drawer_matched.toml");
    std::fs::write(&path, combined).unwrap();
    Scene::load(&path, &[]).unwrap()
}

/// The `--set` arguments of the speed-matched sweep's `matched` entry at (K, kappa)
/// of the paper: the hierarchy's run and the conflicting run paired with it.
fn matched_pair(k: f64, kappa: f64) -> [Vec<String>; 2] {
    let scene = matched_scene();
    let (key, values) = scene
        .sweep
        .iter()
        .find(|(key, _)| key == "matched")
        .expect("the paper scene sweeps a linked entry `matched`");
    let runs: Vec<Vec<String>> = values
        .iter()
        .map(|v| {
            sweep_overrides(key, v)
                .iter()
                .map(|o| format!("{}={}", o.key, o.value))
                .collect()
        })
        .collect();
    let value = |run: &[String], key: &str| -> f64 {
        run.iter()
            .find_map(|s| s.strip_prefix(&format!("{key}=")))
            .unwrap_or_else(|| panic!("{key} not in {run:?}"))
            .parse()
            .unwrap()
    };
    let at = runs
        .iter()
        .position(|r| {
            value(r, "robot.stiffness") == k
                && value(r, "controller.kappa") == kappa
                && r.contains(&"controller.strategy=\"hierarchical\"".to_string())
        })
        .unwrap_or_else(|| panic!("no hierarchical run at K = {k}, kappa = {kappa}"));
    let next = runs[at + 1].clone();
    assert!(
        next.contains(&"controller.strategy=\"conflicting\"".to_string()),
        "{next:?}"
    );
    [runs[at].clone(), next]
}

/// The time from the drawer's first millimetre to the opening [s].
fn time_in_motion(sets: &[String]) -> f64 {
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let s = setup("paper_drawer.toml", &sets);
    let mut run = Run::new(&s);
    let mut start = None;
    loop {
        let Stepped { sample, end, .. } = run.advance();
        if sample.mech_pos >= 0.001 {
            start.get_or_insert(sample.t);
        }
        if let Some((outcome, event)) = end {
            assert_eq!(outcome, mechlab::run::Outcome::Opened, "{event}");
            return sample.t - start.expect("moved");
        }
    }
}

/// The speed-matched pairs move at the same speed: their times in motion (from
/// the first millimetre to the opening) are within 10 % (the calibration aims at
/// 3 %). K = 40, kappa = 15: the fastest pair.
#[test]
fn matched_speed_runs_move_for_the_same_time_within_ten_percent() {
    let [hierarchical, conflicting] = matched_pair(40.0, 15.0);
    let (t_h, t_c) = (time_in_motion(&hierarchical), time_in_motion(&conflicting));
    println!("time in motion: hierarchical {t_h} s, conflicting {t_c} s ({conflicting:?})");
    assert!((t_c - t_h).abs() < 0.10 * t_h, "{t_c} s against {t_h} s");
}

/// With d on the true tangent and ideal sensing the hierarchy's wrench task
/// cancels the force across d in the virtual configuration; what the robot senses
/// at the next control instant is not cancelled (the arm moved in between). The
/// summary's RMS is the one computed here from each step's q_v and the next q.
#[test]
fn the_hierarchys_estimated_f_perp_with_fixed_d_is_what_the_next_instant_senses() {
    let s = setup(
        "paper_drawer.toml",
        &[
            "robot.stiffness=40",
            "controller.kappa=15",
            "controller.strategy=hierarchical",
            "controller.estimator={kind = \"fixed\", direction = [0.0, 0.0, 1.0]}",
            "sensing={}",
        ],
    );
    let arm = UrdfArm::bundled();
    let stiffness: Vec<f64> = s.stiffness.iter().copied().collect();
    let mut run = Run::new(&s);
    let mut samples = Vec::new();
    let outcome = loop {
        let Stepped { sample, end, .. } = run.advance();
        samples.push(sample);
        if let Some((outcome, _)) = end {
            break outcome;
        }
    };
    assert_eq!(outcome, mechlab::run::Outcome::Opened);
    let mut after: Vec<Vec<f64>> = samples.iter().skip(1).map(|s| s.q.iter().copied().collect()).collect();
    after.push(run.world().measure().q.iter().copied().collect());
    let sum_sq: f64 = samples
        .iter()
        .zip(&after)
        .map(|(sample, q)| {
            let f = arm.impedance_force(q, sample.q_v.as_slice(), &stiffness);
            let t = sample.tangent;
            (f - t * t.dot(&f)).norm_squared()
        })
        .sum();
    let expected = (sum_sq / samples.len() as f64).sqrt();
    let reported = run.summary(outcome, None, 0.0).rms_f_perp_estimated;
    println!("RMS f_perp estimated {reported} N, independently {expected} N");
    assert!(
        (reported - expected).abs() < 1e-4 * expected,
        "{reported} N against {expected} N"
    );
    // Measured 0.014 N at issue 11; the cancelled force at the tick would be ~1e-14 N.
    assert!((0.007..0.028).contains(&expected), "{expected} N");
}

/// The velocity filter started 20 degrees off the straight guide turns onto it:
/// within 2 degrees once the drawer has risen half-way, and still at the end.
#[test]
fn the_velocity_filter_starting_20_degrees_off_converges_within_2_degrees() {
    let off = 20f64.to_radians();
    let guess = format!(
        "controller.estimator={{kind = \"velocity_filter\", direction = [{}, 0.0, {}], time_constant = 0.5}}",
        -off.sin(),
        off.cos()
    );
    let setup = setup(
        "paper_drawer.toml",
        &["robot.stiffness=40", "controller.kappa=15", &guess],
    );
    let mut run = Run::new(&setup);
    let angle = |d: &Vector3<f64>, tangent: &Vector3<f64>| d.angle(tangent).to_degrees();
    let (mut first, mut worst_after_half) = (None, 0f64);
    let last = loop {
        let Stepped { sample, end, .. } = run.advance();
        let a = angle(&sample.d, &sample.tangent);
        first.get_or_insert(a);
        if sample.mech_pos >= 0.15 {
            worst_after_half = worst_after_half.max(a);
        }
        if let Some((outcome, event)) = end {
            assert_eq!(outcome, mechlab::run::Outcome::Opened, "{event}");
            break a;
        }
    };
    println!(
        "angle of d from the tangent: {first:?} deg at the start, at most {worst_after_half} deg after half-way, {last} deg at the end"
    );
    assert!((first.unwrap() - 20.0).abs() < 0.5, "started {first:?} deg off");
    assert!(worst_after_half < 2.0, "{worst_after_half} deg");
    assert!(last < 2.0, "{last} deg");
}
