//! Why a run did not open, by kind: read from its outcome and abort reason
//! (docs/controller.md, how a run ends) and, for a timeout, from whether the
//! mechanism still moved at the end.

use crate::run::Outcome;
use crate::study::series::SeriesRow;
use crate::study::store::RunRecord;

/// The window at the end of a run over which its motion is judged [s].
pub const END_WINDOW_S: f64 = 2.0;
/// A timed-out run whose opening still grew at least this fast over the last
/// [`END_WINDOW_S`] was still moving [m/s or rad/s; for `final_speed`, m/s along d].
pub const STILL_MOVING_RATE: f64 = 1e-4;

/// The kinds of failure, in the order reports list them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FailureKind {
    /// `blocked:` with a joint held at, or dragged to, its limit.
    JointLimit,
    /// `blocked:` because the tool did not advance while the pull grew by its budget.
    NoProgress,
    /// The time budget ran out while the mechanism was still opening.
    TimeoutMoving,
    /// The time budget ran out with the mechanism at rest.
    TimeoutStalled,
    /// The time budget ran out; without a series the end's motion is unknown.
    Timeout,
    /// The measured grasp force passed `stop.max_force`, or a torque stayed at its limit.
    SafetyStop,
    /// The arm touched the environment harder than `stop.max_contact_force`.
    Contact,
    /// The state became non-finite or a joint turned far beyond its velocity limit.
    Diverged,
    /// Any other abort (a signal, a controller error).
    Other,
}

impl FailureKind {
    pub const ALL: [FailureKind; 9] = [
        FailureKind::JointLimit,
        FailureKind::NoProgress,
        FailureKind::TimeoutMoving,
        FailureKind::TimeoutStalled,
        FailureKind::Timeout,
        FailureKind::SafetyStop,
        FailureKind::Contact,
        FailureKind::Diverged,
        FailureKind::Other,
    ];

    /// How reports name it.
    pub fn label(self) -> &'static str {
        match self {
            FailureKind::JointLimit => "blocked at a joint limit",
            FailureKind::NoProgress => "blocked without progress",
            FailureKind::TimeoutMoving => "timeout, still moving",
            FailureKind::TimeoutStalled => "timeout, not moving",
            FailureKind::Timeout => "timeout (motion at the end unknown: no series)",
            FailureKind::SafetyStop => "safety stop",
            FailureKind::Contact => "contact",
            FailureKind::Diverged => "diverged",
            FailureKind::Other => "other abort",
        }
    }

    /// Its name in CSV files.
    pub fn id(self) -> &'static str {
        match self {
            FailureKind::JointLimit => "joint_limit",
            FailureKind::NoProgress => "no_progress",
            FailureKind::TimeoutMoving => "timeout_moving",
            FailureKind::TimeoutStalled => "timeout_stalled",
            FailureKind::Timeout => "timeout",
            FailureKind::SafetyStop => "safety_stop",
            FailureKind::Contact => "contact",
            FailureKind::Diverged => "diverged",
            FailureKind::Other => "other",
        }
    }
}

/// The abort reasons of the safety stop (run/stop.rs).
const SAFETY_REASONS: [&str; 2] = ["measured grasp force", "torque held at its limit"];

/// The kind of failure of `run` (`None` if it opened). `end_rate` is how fast
/// its opening grew over the last [`END_WINDOW_S`], if its series is known; the
/// results' `final_speed` is used first where they have it.
pub fn classify(run: &RunRecord, end_rate: Option<f64>) -> Option<FailureKind> {
    let reason = run.abort_reason.as_deref().unwrap_or("");
    Some(match run.outcome {
        Outcome::Opened => return None,
        Outcome::Diverged => FailureKind::Diverged,
        Outcome::Timeout => match run.final_speed.or(end_rate) {
            Some(rate) if rate >= STILL_MOVING_RATE => FailureKind::TimeoutMoving,
            Some(_) => FailureKind::TimeoutStalled,
            None => FailureKind::Timeout,
        },
        Outcome::Aborted => match reason.strip_prefix("blocked:") {
            Some(rest) if rest.trim_start().starts_with("joint ") => FailureKind::JointLimit,
            Some(_) => FailureKind::NoProgress,
            None if reason.starts_with("contact:") => FailureKind::Contact,
            None if SAFETY_REASONS.iter().any(|r| reason.contains(r)) => FailureKind::SafetyStop,
            None => FailureKind::Other,
        },
    })
}

/// How fast the opening grew over the last [`END_WINDOW_S`] of a series (over
/// the whole run if it is shorter) [per s]; `None` for fewer than two rows.
pub fn end_rate(rows: &[SeriesRow]) -> Option<f64> {
    let last = rows.last()?;
    let from = rows
        .iter()
        .find(|r| r.t >= last.t - END_WINDOW_S)
        .filter(|r| r.t < last.t)?;
    Some((last.mech_pos - from.mech_pos) / (last.t - from.t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::strategy::StrategyKind;
    use crate::study::store::{Estimator, Stiffness};

    fn run(outcome: Outcome, reason: Option<&str>) -> RunRecord {
        RunRecord {
            strategy: StrategyKind::Hierarchical,
            outcome,
            abort_reason: reason.map(str::to_string),
            opening: 0.1,
            time_to_open: None,
            sim_time: 10.0,
            steps: 10_000,
            rms_f_perp_estimated: 0.0,
            rms_f_perp_measured: 0.0,
            peak_force_measured: 0.0,
            rms_orientation_error: None,
            run: 0,
            stiffness: Stiffness::Uniform(50.0),
            kappa: 10.0,
            estimator: Estimator::VelocityFilter,
            orientation_gain: None,
            rms_f_perp_sensed: None,
            final_speed: None,
            final_pull: None,
            rms_handle_moment: None,
            peak_handle_moment: None,
            rms_orientation_error_virtual: None,
        }
    }

    /// A series whose opening grows at `rate` per s over `seconds`, a row every 10 ms.
    fn series(rate: f64, seconds: f64) -> Vec<SeriesRow> {
        (0..=(seconds * 100.0) as usize)
            .map(|i| {
                let t = i as f64 / 100.0;
                SeriesRow {
                    t,
                    f_perp_est: 0.0,
                    f_perp_meas: 0.0,
                    mech_pos: 0.05 + rate * t,
                }
            })
            .collect()
    }

    #[test]
    fn each_kind_of_failure_is_classified_as_that_kind() {
        // The reasons as run/stop.rs words them.
        let cases = [
            (
                Outcome::Aborted,
                Some(
                    "blocked: joint 4 (lwr_a3) is at its upper limit (2.094 rad, less the margin) under a force of \
                     17.1 N; the tool last advanced along d 3.28 s ago",
                ),
                None,
                FailureKind::JointLimit,
            ),
            (
                Outcome::Aborted,
                Some("blocked: the tool has not advanced along d for 1.67 s while the force rose to 27.2 N"),
                None,
                FailureKind::NoProgress,
            ),
            (Outcome::Timeout, None, Some(3e-3), FailureKind::TimeoutMoving),
            (Outcome::Timeout, None, Some(1e-6), FailureKind::TimeoutStalled),
            (Outcome::Timeout, None, None, FailureKind::Timeout),
            (
                Outcome::Aborted,
                Some("measured grasp force 101.3 N (over 0.01 s) exceeded stop.max_force = 100 N"),
                None,
                FailureKind::SafetyStop,
            ),
            (
                Outcome::Aborted,
                Some("joint 2 (lwr_a1) torque held at its limit of 176 N m for 0.25 s"),
                None,
                FailureKind::SafetyStop,
            ),
            (
                Outcome::Aborted,
                Some("contact: lwr_a4 / wall at 151 N over stop.max_contact_force = 150 N"),
                None,
                FailureKind::Contact,
            ),
            (
                Outcome::Diverged,
                Some("joint 1 turns at 40 rad/s, over 10 times its velocity limit 1.9 rad/s"),
                None,
                FailureKind::Diverged,
            ),
            (
                Outcome::Aborted,
                Some("interrupted by the user"),
                None,
                FailureKind::Other,
            ),
        ];
        for (outcome, reason, rate, kind) in cases {
            assert_eq!(classify(&run(outcome, reason), rate), Some(kind), "{reason:?}");
        }
        assert_eq!(classify(&run(Outcome::Opened, None), None), None);
        let mut with_speed = run(Outcome::Timeout, None);
        with_speed.final_speed = Some(0.0);
        assert_eq!(classify(&with_speed, Some(1.0)), Some(FailureKind::TimeoutStalled));
    }

    #[test]
    fn the_end_rate_is_read_over_the_last_two_seconds() {
        let moving = end_rate(&series(2e-3, 10.0)).unwrap();
        assert!((moving - 2e-3).abs() < 1e-9, "{moving}");
        // Still for 8 s, then 1 mm in the last 2 s.
        let mut late = series(0.0, 8.0);
        late.extend(
            series(5e-4, 2.0)
                .into_iter()
                .skip(1)
                .map(|r| SeriesRow { t: r.t + 8.0, ..r }),
        );
        let rate = end_rate(&late).unwrap();
        assert!((rate - 5e-4).abs() < 1e-9, "{rate}");
        assert_eq!(end_rate(&series(1.0, 0.0)), None);
        assert!(end_rate(&series(0.0, 1.0)).unwrap().abs() < 1e-12);
    }
}
