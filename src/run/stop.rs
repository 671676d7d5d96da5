//! The rules that end a run, each its own type judging every step, in order of precedence.

use super::metrics::Saturation;
use super::{End, Event, Outcome, Sensed, StepReport, contact_pair};
use crate::control::ControlError;
use crate::control::limits::Blocked;
use crate::error::{rounded, shown};
use crate::robot::RobotModel;
use crate::setup::{DIVERGENCE_RATE_FACTOR, FORCE_WINDOW_S, PULL_BOUND, RunModel, SATURATION_LIMIT_S};

/// What the stop rules judge a step by.
pub struct Judged<'a, const N: usize> {
    pub model: &'a RunModel<'a, N>,
    pub report: &'a StepReport<N>,
    /// The instant after the step, as sensed.
    pub after: &'a Sensed<N>,
    /// The windowed grasp force [N].
    pub grasp_force: f64,
    /// The windowed total contact force of the arm [N].
    pub contact_force: f64,
    pub saturation: &'a Saturation<N>,
    /// The tool's speed along d over the last seconds [m/s] and the pull along d [N].
    pub progress: (f64, f64),
    /// Time after the step [s].
    pub t: f64,
}

/// A reason to end the run after a step.
pub trait StopRule<const N: usize> {
    fn check(&self, step: &Judged<N>) -> Option<End>;
}

/// The rules in order of precedence: the first that ends the run tells why.
pub fn rules<const N: usize>() -> [&'static dyn StopRule<N>; 8] {
    [
        &UnusableStart,
        &Diverged,
        &ControllerFailed,
        &Opened,
        &SafetyStop,
        &ContactStop,
        &TorqueSaturated,
        &Timeout,
    ]
}

fn aborted(reason: String) -> Option<End> {
    Some((Outcome::Aborted, Event::Aborted(reason)))
}

fn diverged(reason: String) -> Option<End> {
    Some((Outcome::Diverged, Event::Diverged(reason)))
}

/// The step started from a state that is not finite, and did not run.
struct UnusableStart;

impl<const N: usize> StopRule<N> for UnusableStart {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        diverged(step.report.unusable.clone()?)
    }
}

/// The state after the step left what physics allows.
struct Diverged;

impl<const N: usize> StopRule<N> for Diverged {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if let Some(reason) = &step.after.unusable {
            return diverged(reason.clone());
        }
        let s = &step.report.sample;
        if !finite(s.q_v.as_slice())
            || !finite(s.tau.as_slice())
            || !finite(s.f_meas.as_slice())
            || !finite(s.f_est.as_slice())
        {
            return diverged("the commanded configuration, torques or a force became non-finite".into());
        }
        let qd = &step.after.measured.qd;
        let limits = &step.model.stop.velocity_limits;
        let i = (0..N).find(|&i| qd[i].abs() > DIVERGENCE_RATE_FACTOR * limits[i])?;
        diverged(format!(
            "joint {} turns at {} rad/s, over {DIVERGENCE_RATE_FACTOR} times its velocity limit {} rad/s",
            i + 1,
            shown(qd[i]),
            shown(limits[i])
        ))
    }
}

/// The controller's tick at the step's start failed: blocked, or numerically.
struct ControllerFailed;

impl<const N: usize> StopRule<N> for ControllerFailed {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        match step.report.control_error.as_ref()? {
            error @ ControlError::Numerical(_) => diverged(format!("controller: {error}")),
            ControlError::Blocked(blocked) => aborted(blocked_reason(blocked, &step.model.setup.robot)),
            error => aborted(format!("controller: {error}")),
        }
    }
}

/// The mechanism reached `stop.opening`.
struct Opened;

impl<const N: usize> StopRule<N> for Opened {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        let opening = step.after.mechanism.position;
        (opening >= step.model.stop.opened_at).then_some((Outcome::Opened, Event::Opened { opening }))
    }
}

/// The windowed grasp force exceeded `stop.max_force`.
struct SafetyStop;

impl<const N: usize> StopRule<N> for SafetyStop {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        let max = step.model.stop.max_force;
        if step.grasp_force > max {
            return aborted(format!(
                "measured grasp force {} N (over {FORCE_WINDOW_S} s) exceeded stop.max_force = {} N",
                rounded(step.grasp_force, 1),
                shown(max)
            ));
        }
        None
    }
}

/// The windowed contact force of the arm exceeded `stop.max_contact_force`.
struct ContactStop;

impl<const N: usize> StopRule<N> for ContactStop {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        let max = step.model.setup.scene.stop.max_contact_force;
        let pair = step.report.sample.contacts.strongest?;
        if step.contact_force > max {
            return aborted(format!(
                "contact: {}: contact force {} N (over {FORCE_WINDOW_S} s) exceeded stop.max_contact_force = {} N",
                contact_pair(step.model.setup, &pair),
                rounded(step.contact_force, 1),
                shown(max)
            ));
        }
        None
    }
}

/// A joint's torque stayed at its limit for [`SATURATION_LIMIT_S`].
struct TorqueSaturated;

impl<const N: usize> StopRule<N> for TorqueSaturated {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        let i = step.saturation.held_for(step.model.stop.saturation_steps)?;
        let joint = &step.model.setup.robot.joints[i];
        aborted(format!(
            "joint {} ({}) torque held at its limit of {} N m for {SATURATION_LIMIT_S} s",
            i + 1,
            joint.name,
            joint.effort
        ))
    }
}

/// The time budget `sim.duration` ran out.
struct Timeout;

impl<const N: usize> StopRule<N> for Timeout {
    fn check(&self, step: &Judged<N>) -> Option<End> {
        let (speed, pull) = step.progress;
        (step.t >= step.model.stop.timeout_at).then_some((Outcome::Timeout, Event::Timeout { speed, pull }))
    }
}

/// The `abort_reason` of a blocked run: starts with `blocked:` and says why.
fn blocked_reason<const N: usize>(blocked: &Blocked, model: &RobotModel<N>) -> String {
    match *blocked {
        Blocked::JointLimit {
            joint,
            upper,
            pull,
            seconds,
        } => {
            let j = &model.joints[joint];
            let (which, limit) = if upper { ("upper", j.upper) } else { ("lower", j.lower) };
            format!(
                "blocked: joint {} ({}) is at its {which} limit ({limit:.3} rad, less the margin) under a force of \
                 {} N; the tool last advanced along d {seconds:.2} s ago",
                joint + 1,
                j.name,
                rounded(pull, 1)
            )
        }
        Blocked::ForceBound { pull, bound } => format!(
            "blocked: the force the robot exerts reached {} N, the exploration's bound of {} N ({PULL_BOUND} of \
             stop.max_force)",
            rounded(pull, 1),
            rounded(bound, 1)
        ),
        Blocked::NoProgress { pull, seconds } => {
            format!(
                "blocked: the tool has not advanced along d for {seconds:.2} s while the force rose to {} N",
                rounded(pull, 1)
            )
        }
    }
}
