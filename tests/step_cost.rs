//! What the step loop evaluates once and shares with the controller gives what an
//! independent computation gives: the tool pose and the force estimate of every
//! sample, against the URDF's own kinematics (tests/common/oracle.rs), with a
//! controller that reuses them (hierarchical) and one that does not (hold).

mod common;

use common::oracle::UrdfArm;
use common::setup;
use mechlab::run::{Run, StepSample, Stepped};
use nalgebra::Vector3;

/// The bundled LWR's joint count.
const NJ: usize = 7;

/// The impedance force of `step`'s q_v at the joint angles `q` sensed after it.
fn independent_estimate(arm: &UrdfArm, step: &StepSample<NJ>, q: &[f64], stiffness: &[f64]) -> Vector3<f64> {
    arm.impedance_force(q, step.q_v.as_slice(), stiffness)
}

#[test]
fn samples_carry_the_kinematics_of_the_sensed_state() {
    let arm = UrdfArm::bundled();
    for strategy in ["hierarchical", "hold"] {
        let s = setup("drawer.toml", &[&format!("controller.strategy={strategy}")]);
        let stiffness: Vec<f64> = s.stiffness.iter().copied().collect();
        let mut run = Run::new(&s);
        let mut previous: Option<StepSample<NJ>> = None;
        for step in 0..300 {
            let Stepped { sample, end, .. } = run.advance();
            assert!(end.is_none(), "{strategy}: the run ended at step {step}");
            let tool = arm.tool(sample.q.as_slice());
            let tcp_error = (tool.translation.vector - sample.tcp.translation.vector).norm()
                + tool.rotation.angle_to(&sample.tcp.rotation);
            assert!(tcp_error < 1e-9, "{strategy} step {step}: tool pose off by {tcp_error}");
            if let Some(previous) = previous {
                let expected = independent_estimate(&arm, &previous, sample.q.as_slice(), &stiffness);
                let error = (expected - previous.f_est).norm();
                assert!(
                    error < 1e-5 * (1.0 + expected.norm()),
                    "{strategy} step {step}: f_est of the step before {:?}, expected {expected:?}",
                    previous.f_est
                );
            }
            previous = Some(sample);
        }
        // The last step of a run senses once more for its estimate.
        let last = previous.expect("300 steps");
        let after: Vec<f64> = run.world().measure().q.iter().copied().collect();
        let expected = independent_estimate(&arm, &last, &after, &stiffness);
        assert!(
            (expected - last.f_est).norm() < 1e-5 * (1.0 + expected.norm()),
            "{strategy}: f_est of the last step {:?}, expected {expected:?}",
            last.f_est
        );
    }
}

#[test]
fn the_estimate_is_not_the_force_the_controller_has_just_cancelled() {
    // Along the vertical guide the hierarchical controller's wrench level cancels the
    // perpendicular estimate at its own tick; the estimate the robot makes at the next
    // instant, after the arm moved, is what the sample carries.
    let arm = UrdfArm::bundled();
    let s = setup("drawer_vertical.toml", &[]);
    let stiffness: Vec<f64> = s.stiffness.iter().copied().collect();
    let mut run = Run::new(&s);
    let mut samples = Vec::new();
    for _ in 0..2000 {
        samples.push(run.advance().sample);
    }
    let (mut sum_sq_sample, mut sum_sq_expected) = (0.0, 0.0);
    for pair in samples.windows(2) {
        let expected = independent_estimate(&arm, &pair[0], pair[1].q.as_slice(), &stiffness);
        let tangent = pair[0].tangent;
        let perp = (expected - tangent * tangent.dot(&expected)).norm();
        assert!(
            (perp - pair[0].f_perp_est).abs() < 1e-6 + 1e-4 * perp,
            "step {}: f_perp_est {}, expected {perp}",
            pair[0].step,
            pair[0].f_perp_est
        );
        sum_sq_sample += pair[0].f_perp_est.powi(2);
        sum_sq_expected += perp.powi(2);
    }
    let rms = (sum_sq_expected / (samples.len() - 1) as f64).sqrt();
    println!(
        "RMS f_perp estimated over 2 s: {} N (independently {rms} N)",
        (sum_sq_sample / (samples.len() - 1) as f64).sqrt()
    );
    // Measured 0.0033 N; the force cancelled at the tick would be ~1e-14 N.
    assert!(
        (0.0017..0.0067).contains(&rms),
        "the estimate's perpendicular part is {rms} N"
    );
}
