//! `controller.strategy = "external"`: q_v is the caller's; the run holds it
//! where it was last set (at the start pose until then), and the arm follows it.

mod common;

use common::setup;
use mechlab::run::{NoObserver, Outcome, Run, run};

#[test]
fn an_external_run_holds_q_v_at_the_start_pose() {
    let s = setup(
        "drawer_vertical.toml",
        &["controller.strategy=external", "sim.duration=0.3"],
    );
    let mut stepping = Run::new(&s);
    for _ in 0..300 {
        assert_eq!(stepping.advance().sample.q_v, s.q0);
    }
    let summary = run(&s, &mut NoObserver, None).unwrap();
    assert_eq!(summary.outcome, Outcome::Timeout);
    assert!(
        summary.opening.abs() < 1e-3,
        "opened {} without a command",
        summary.opening
    );
}

#[test]
fn the_arm_follows_the_q_v_set_from_outside() {
    let s = setup(
        "drawer_vertical.toml",
        &["controller.strategy=external", "sim.duration=1"],
    );
    let mut stepping = Run::new(&s);
    let mut q_v = s.q0;
    // Lift the wrist's pitch a little: the drawer (vertical guide) is pulled up.
    q_v[3] += 0.02;
    stepping.set_q_v(q_v);
    let mut last = None;
    for _ in 0..800 {
        let stepped = stepping.advance();
        assert_eq!(stepped.sample.q_v, q_v);
        last = Some(stepped.sample);
    }
    let moved = last.unwrap().q[3] - s.q0[3];
    assert!(
        moved.abs() > 1e-4,
        "joint 3 moved {moved} rad towards a q_v 0.02 rad away"
    );
    assert!(moved.signum() == 1.0 && moved < 0.02, "joint 3 moved {moved} rad");
}
