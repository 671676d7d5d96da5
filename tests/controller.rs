//! The strategies on the bundled mechanisms (the hierarchy itself is tested
//! in crates/mechlab-control/tests/hierarchy.rs).

mod common;

use common::setup;

use mechlab::robot::forward_kinematics;
use mechlab::run::{Event, NoObserver, Observer, Outcome, Run, StepSample, Summary, run};
use mechlab::sim::World;

/// The bundled LWR's joint count.
const NJ: usize = 7;

#[test]
fn exploration_force_grows_at_kappa_until_the_drawer_moves() {
    let s = setup("drawer_vertical.toml", &["sim.duration=1.5"]);
    let kappa = s.scene.controller.kappa;
    let mut run = Run::new(&s);
    let mut checked = 0;
    let mut samples = Vec::new();
    loop {
        let (sample, end) = run.advance();
        if sample.mech_pos > 1e-5 || sample.mech_vel > 1e-3 || end.is_some() {
            break;
        }
        // The drawer rests on its stop; the pull along d grows at kappa.
        let along = sample.f_est.dot(&sample.d);
        let expected = kappa * (sample.t + s.scene.sim.dt);
        assert!(
            (along - expected).abs() < 0.05,
            "t = {}: {along} N, expected {expected} N",
            sample.t
        );
        samples.push((sample.t, along));
        checked += 1;
    }
    let n = samples.len() as f64;
    let (mean_t, mean_f) = samples.iter().fold((0.0, 0.0), |(a, b), (t, f)| (a + t / n, b + f / n));
    let slope = samples.iter().map(|(t, f)| (t - mean_t) * (f - mean_f)).sum::<f64>()
        / samples.iter().map(|(t, _)| (t - mean_t).powi(2)).sum::<f64>();
    assert!(
        (slope - kappa).abs() < 0.01 * kappa,
        "the pull grew at {slope} N/s, not {kappa}"
    );
    // It lifts once the pull passes the weight (1.2 kg * 9.81 = 11.8 N).
    let lift_time = checked as f64 * s.scene.sim.dt;
    assert!((lift_time - 11.77 / kappa).abs() < 0.15, "lifted after {lift_time} s");
}

fn summary(name: &str, sets: &[&str]) -> Summary {
    run(&setup(name, sets), &mut NoObserver, None).unwrap()
}

#[test]
fn hierarchical_lifts_the_vertical_drawer_with_less_erroneous_force_than_conflicting() {
    let hierarchical = summary("drawer_vertical.toml", &["controller.strategy=hierarchical"]);
    let conflicting = summary("drawer_vertical.toml", &["controller.strategy=conflicting"]);
    assert_eq!(hierarchical.outcome, Outcome::Opened, "{hierarchical:?}");
    assert!(hierarchical.opening >= 0.3 - 1e-3);
    assert!(
        hierarchical.rms_f_perp_estimated < conflicting.rms_f_perp_estimated,
        "{hierarchical:?}\n{conflicting:?}"
    );
    assert!(
        hierarchical.rms_f_perp_measured < conflicting.rms_f_perp_measured,
        "{hierarchical:?}\n{conflicting:?}"
    );
}

/// Watches for the latch's release.
#[derive(Default)]
struct Events(Vec<Event>);

impl Observer<NJ> for Events {
    fn step(&mut self, _sample: &StepSample<NJ>, _world: &World<NJ>) -> std::io::Result<()> {
        Ok(())
    }
    fn event(&mut self, _t: f64, event: &Event) -> std::io::Result<()> {
        self.0.push(event.clone());
        Ok(())
    }
}

#[test]
fn unknown_mechanisms_open_with_the_velocity_filter() {
    for name in ["drawer.toml", "door.toml", "microwave.toml"] {
        let s = setup(name, &[]);
        assert!(
            matches!(
                s.scene.controller.estimator,
                mechlab::control::estimator::EstimatorKind::VelocityFilter { .. }
            ),
            "{name} must estimate d itself"
        );
        let mut events = Events::default();
        let summary = run(&s, &mut events, None).unwrap();
        assert!(
            summary.opening >= 0.9 * s.scene.stop.opening,
            "{name}: opened only {} of {}: {summary:?}",
            summary.opening,
            s.scene.stop.opening
        );
        assert_eq!(summary.outcome, Outcome::Opened, "{name}: {summary:?}");
        if s.scene.mechanism.latch.is_some() {
            assert!(
                events.0.iter().any(|e| matches!(e, Event::LatchReleased { .. })),
                "{name}: latch held"
            );
        }
    }
}

/// Every combination of the orientation and null-space modes opens the drawer, and
/// no two give the same run (a mode that is read but ignored would). What each mode
/// does is checked in tests/features.rs.
#[test]
fn every_orientation_and_nullspace_mode_opens_the_drawer_its_own_way() {
    let mut runs: Vec<(String, Summary)> = Vec::new();
    for orientation in ["align", "hold", "caging"] {
        for nullspace in ["joint_centering", "torque_minimization", "none"] {
            let sets = [
                format!("controller.orientation={orientation}"),
                format!("controller.nullspace={nullspace}"),
            ];
            let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
            let s = summary("drawer.toml", &sets);
            assert_eq!(s.outcome, Outcome::Opened, "{orientation}/{nullspace}: {s:?}");
            runs.push((format!("{orientation}/{nullspace}"), s));
        }
    }
    for (i, (a, first)) in runs.iter().enumerate() {
        for (b, second) in &runs[i + 1..] {
            assert_ne!(
                (first.rms_f_perp_estimated, first.rms_orientation_error, first.steps),
                (second.rms_f_perp_estimated, second.rms_orientation_error, second.steps),
                "{a} and {b} ran alike"
            );
        }
    }
}

#[test]
fn start_orientation_is_the_hold_target() {
    // With `hold` orientation and nothing to explore against, q_v keeps the tool's start orientation.
    let s = setup("drawer.toml", &["controller.orientation=hold", "sim.duration=2"]);
    let mut run = Run::new(&s);
    for _ in 0..2000 {
        run.advance();
    }
    let start = forward_kinematics(&s.robot, &s.q0).tcp.rotation;
    let now = forward_kinematics(&s.robot, run.q_v()).tcp.rotation;
    assert!(
        (start.inverse() * now).angle() < 1e-3,
        "virtual tool turned {} rad",
        (start.inverse() * now).angle()
    );
}
