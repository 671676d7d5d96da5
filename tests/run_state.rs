//! A run's state goes back to its start and is copied: a reset run steps on
//! bit for bit as a fresh one, and a run restored from a snapshot as the run
//! that was never interrupted.

mod common;

use common::setup;
use mechlab::run::{Column, End, Outcome, Run, Stepped, columns};
use mechlab::setup::Setup;

/// The bundled LWR's joint count.
const NJ: usize = 7;

/// Hierarchical openings with ideal sensing, and with noisy, delayed encoders and
/// a grasp that slips: state in the controller, the sensing and the grasp besides the physics.
fn scenes() -> [Setup<NJ>; 2] {
    [
        setup("drawer.toml", &[]),
        setup(
            "drawer.toml",
            &[
                "sensing.delay=1",
                "sensing.encoder_noise=1e-5",
                "grasp.slip.friction=0.5",
            ],
        ),
    ]
}

/// What one step gave: every column as bits, the controller's diagnostics, and the end.
type Record = (Vec<u64>, String, Option<End>);

fn record(stepped: Stepped<NJ>) -> Record {
    let mut row = Vec::new();
    columns::row(&Column::ALL, &stepped.sample, &mut row);
    let bits = row.iter().map(|x| x.to_bits()).collect();
    (bits, format!("{:?}", stepped.sample.diagnostics), stepped.end)
}

fn steps(run: &mut Run<NJ>, n: usize) -> Vec<Record> {
    (0..n).map(|_| record(run.advance())).collect()
}

#[test]
fn a_reset_run_steps_as_a_fresh_one() {
    for s in scenes() {
        let mut fresh = Run::new(&s);
        let expected = steps(&mut fresh, 500);
        let mut reset = Run::new(&s);
        steps(&mut reset, 300);
        reset.reset();
        assert_eq!(*reset.q_v(), s.q0, "q_v back at q0");
        assert_eq!(steps(&mut reset, 500), expected);
        assert_eq!(
            reset.summary(Outcome::Timeout, None, 0.0),
            fresh.summary(Outcome::Timeout, None, 0.0)
        );
        reset.reset();
        assert_eq!(reset.advance().sample.step, 0, "the step count starts again");
    }
}

#[test]
fn a_run_restored_from_a_snapshot_steps_as_the_uninterrupted_one() {
    for s in scenes() {
        let mut uninterrupted = Run::new(&s);
        steps(&mut uninterrupted, 300);
        let expected = steps(&mut uninterrupted, 500);

        let mut run = Run::new(&s);
        steps(&mut run, 300);
        let snapshot = run.snapshot();
        let first = steps(&mut run, 500);
        assert_eq!(first, expected, "taking a snapshot changes nothing");
        run.restore(&snapshot);
        assert_eq!(steps(&mut run, 500), expected, "restored at step 300");
        assert_eq!(
            run.summary(Outcome::Timeout, None, 0.0),
            uninterrupted.summary(Outcome::Timeout, None, 0.0)
        );
    }
}
