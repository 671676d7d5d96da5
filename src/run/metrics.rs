//! The figures a run's summary reports, each its own type fed every step.

use nalgebra::{UnitQuaternion, Vector3};

use super::{Event, StepSample};
use crate::control::strategy::{OrientationMode, twist_reference};
use crate::sim::contacts::ArmContact;

/// Longest moving-average window in steps (0.01 s at the smallest dt of 0.0001 s).
const MAX_WINDOW: usize = 100;

/// Mean of the last n force vectors (1 <= n <= MAX_WINDOW), allocation-free.
#[derive(Clone, Copy, Debug)]
struct MovingAverage {
    values: [Vector3<f64>; MAX_WINDOW],
    len: usize,
    next: usize,
    filled: usize,
}

impl MovingAverage {
    fn new(len: usize) -> Self {
        MovingAverage {
            values: [Vector3::zeros(); MAX_WINDOW],
            len: len.clamp(1, MAX_WINDOW),
            next: 0,
            filled: 0,
        }
    }

    /// Adds a value and returns the mean.
    fn push(&mut self, value: &Vector3<f64>) -> Vector3<f64> {
        self.values[self.next] = *value;
        self.next = (self.next + 1) % self.len;
        self.filled = (self.filled + 1).min(self.len);
        self.mean()
    }

    fn mean(&self) -> Vector3<f64> {
        self.values[..self.filled].iter().sum::<Vector3<f64>>() / self.filled.max(1) as f64
    }
}

/// Sums of the squared f_perp, estimated and measured, over the steps where both are finite
/// (all but a diverging last one).
#[derive(Clone, Copy, Debug, Default)]
pub struct PerpendicularForce {
    sum_sq_est: f64,
    sum_sq_meas: f64,
}

impl PerpendicularForce {
    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        if s.f_perp_est.is_finite() && s.f_perp_meas.is_finite() {
            self.sum_sq_est += s.f_perp_est.powi(2);
            self.sum_sq_meas += s.f_perp_meas.powi(2);
        }
    }

    /// RMS (estimated, measured) over `steps` steps.
    pub fn rms(&self, steps: f64) -> (f64, f64) {
        ((self.sum_sq_est / steps).sqrt(), (self.sum_sq_meas / steps).sqrt())
    }
}

/// The angle [rad] between the tool's orientation goal and its actual orientation
/// `actual`, with `initial` the start orientation and `d` the controller's current
/// tangent estimate: `hold` aims at the start orientation; `align` at z_ee along -d
/// with the start's rotation about z_ee (section III.C, pulling); `caging` the
/// same with the rotation about y_ee not counted; `comply` has no goal (`None`).
pub fn orientation_error(
    mode: OrientationMode,
    initial: &UnitQuaternion<f64>,
    actual: &UnitQuaternion<f64>,
    d: &Vector3<f64>,
) -> Option<f64> {
    let goal = match mode {
        OrientationMode::Comply => return None,
        OrientationMode::Hold => *initial,
        OrientationMode::Align | OrientationMode::Caging => twist_reference(initial, &-d),
    };
    let error = (goal * actual.inverse()).scaled_axis();
    Some(match mode {
        OrientationMode::Caging => {
            let y_ee = actual * Vector3::y();
            (error - y_ee * y_ee.dot(&error)).norm()
        }
        _ => error.norm(),
    })
}

/// The sum over steps of the squared [`orientation_error`].
#[derive(Clone, Copy, Debug)]
pub struct OrientationAccuracy {
    mode: OrientationMode,
    initial: UnitQuaternion<f64>,
    sum_sq: f64,
}

impl OrientationAccuracy {
    pub fn new(mode: OrientationMode, initial: UnitQuaternion<f64>) -> Self {
        OrientationAccuracy {
            mode,
            initial,
            sum_sq: 0.0,
        }
    }

    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        if let Some(error) = orientation_error(self.mode, &self.initial, &s.tcp.rotation, &s.d)
            && error.is_finite()
        {
            self.sum_sq += error * error;
        }
    }

    /// RMS over `steps` steps; `None` without a goal.
    pub fn rms(&self, steps: f64) -> Option<f64> {
        (self.mode != OrientationMode::Comply).then(|| (self.sum_sq / steps).sqrt())
    }
}

/// The measured grasp force over a moving window (as behind a force sensor's
/// filter), for the safety stop and the peak.
#[derive(Clone, Copy, Debug)]
pub struct GraspForce {
    window: MovingAverage,
    peak: f64,
}

impl GraspForce {
    /// A window of `steps` steps.
    pub fn new(steps: usize) -> Self {
        GraspForce {
            window: MovingAverage::new(steps),
            peak: 0.0,
        }
    }

    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        let force = self.window.push(&s.f_meas).norm();
        if force.is_finite() {
            self.peak = self.peak.max(force);
        }
    }

    /// The force over the window [N].
    pub fn current(&self) -> f64 {
        self.window.mean().norm()
    }

    /// The largest finite windowed force so far [N].
    pub fn peak(&self) -> f64 {
        self.peak
    }
}

/// The total contact force between the arm and everything but the grasped handle:
/// windowed as the grasp force (for the stop rule and the peak), its per-step RMS,
/// and the first step with a contact.
#[derive(Clone, Copy, Debug)]
pub struct ContactForce {
    /// The total along x (a scalar in the vector window).
    window: MovingAverage,
    peak: f64,
    sum_sq: f64,
    /// Time and the strongest pair of the first step with a contact.
    first: Option<(f64, ArmContact)>,
}

impl ContactForce {
    pub fn new(steps: usize) -> Self {
        ContactForce {
            window: MovingAverage::new(steps),
            peak: 0.0,
            sum_sq: 0.0,
            first: None,
        }
    }

    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        let total = s.contacts.total;
        let windowed = self.window.push(&(Vector3::x() * total)).x;
        if windowed.is_finite() {
            self.peak = self.peak.max(windowed);
            self.sum_sq += total * total;
        }
        if self.first.is_none()
            && let Some(contact) = s.contacts.strongest
        {
            self.first = Some((s.t, contact));
        }
    }

    /// The windowed total [N].
    pub fn current(&self) -> f64 {
        self.window.mean().x
    }

    pub fn peak(&self) -> f64 {
        self.peak
    }

    /// RMS over `steps` steps [N].
    pub fn rms(&self, steps: f64) -> f64 {
        (self.sum_sq / steps).sqrt()
    }

    pub fn first(&self) -> Option<(f64, ArmContact)> {
        self.first
    }
}

/// For how many steps in a row each joint's torque has been held at its limit.
#[derive(Clone, Copy, Debug)]
pub struct Saturation<const N: usize> {
    held: [u64; N],
}

impl<const N: usize> Default for Saturation<N> {
    fn default() -> Self {
        Saturation { held: [0; N] }
    }
}

impl<const N: usize> Saturation<N> {
    pub fn observe(&mut self, saturated: &[bool; N]) {
        for (held, saturated) in self.held.iter_mut().zip(saturated) {
            *held = if *saturated { *held + 1 } else { 0 };
        }
    }

    /// The first joint held at its limit for `steps` steps or more.
    pub fn held_for(&self, steps: u64) -> Option<usize> {
        self.held.iter().position(|&n| n >= steps)
    }
}

/// Tells once when the mechanism has travelled past its latch's catch.
#[derive(Clone, Copy, Debug)]
pub struct LatchRelease {
    /// The catch's travel; `None` without a latch or once released.
    engage: Option<f64>,
}

impl LatchRelease {
    pub fn new(engage: Option<f64>) -> Self {
        LatchRelease { engage }
    }

    /// The release, if the opening `position` after a step is past the catch for the first time.
    pub fn observe(&mut self, position: f64) -> Option<Event> {
        let engage = self.engage?;
        (position >= engage).then(|| {
            self.engage = None;
            Event::LatchReleased { opening: position }
        })
    }
}
