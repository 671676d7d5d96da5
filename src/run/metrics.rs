//! The figures a run's summary reports, each its own type fed every step.

use nalgebra::{UnitQuaternion, Vector3};

use super::{Event, StepSample};
use crate::control::strategy::{OrientationMode, regulated, twist_reference};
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
/// (all but a diverging last one), and of the sensed one where it is finite.
#[derive(Clone, Copy, Debug, Default)]
pub struct PerpendicularForce {
    sum_sq_est: f64,
    sum_sq_meas: f64,
    sum_sq_sensed: f64,
}

impl PerpendicularForce {
    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        if s.f_perp_est.is_finite() && s.f_perp_meas.is_finite() {
            self.sum_sq_est += s.f_perp_est.powi(2);
            self.sum_sq_meas += s.f_perp_meas.powi(2);
        }
        if s.f_perp_sensed.is_finite() {
            self.sum_sq_sensed += s.f_perp_sensed.powi(2);
        }
    }

    /// RMS (estimated, measured) over `steps` steps.
    pub fn rms(&self, steps: f64) -> (f64, f64) {
        ((self.sum_sq_est / steps).sqrt(), (self.sum_sq_meas / steps).sqrt())
    }

    /// RMS of the sensed f_perp over `steps` steps.
    pub fn rms_sensed(&self, steps: f64) -> f64 {
        (self.sum_sq_sensed / steps).sqrt()
    }
}

/// The moment on the handle: the sum of its squared magnitude, and its peak over
/// the same moving window as the grasp force's.
#[derive(Clone, Copy, Debug)]
pub struct HandleMoment {
    window: MovingAverage,
    sum_sq: f64,
    peak: f64,
}

impl HandleMoment {
    /// A window of `steps` steps.
    pub fn new(steps: usize) -> Self {
        HandleMoment {
            window: MovingAverage::new(steps),
            sum_sq: 0.0,
            peak: 0.0,
        }
    }

    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        let moment = s.handle_moment.norm();
        if moment.is_finite() {
            self.sum_sq += moment * moment;
        }
        let windowed = self.window.push(&s.handle_moment).norm();
        if windowed.is_finite() {
            self.peak = self.peak.max(windowed);
        }
    }

    /// RMS over `steps` steps [N m].
    pub fn rms(&self, steps: f64) -> f64 {
        (self.sum_sq / steps).sqrt()
    }

    /// The largest finite windowed moment [N m].
    pub fn peak(&self) -> f64 {
        self.peak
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

/// The sums over steps of the squared [`orientation_error`] of the tool and of
/// x_v, against the goal turned by the grasp's misalignment `goal_offset`.
#[derive(Clone, Copy, Debug)]
pub struct OrientationAccuracy {
    mode: OrientationMode,
    initial: UnitQuaternion<f64>,
    goal_offset: UnitQuaternion<f64>,
    sum_sq: f64,
    sum_sq_virtual: f64,
}

impl OrientationAccuracy {
    pub fn new(mode: OrientationMode, initial: UnitQuaternion<f64>, goal_offset: UnitQuaternion<f64>) -> Self {
        OrientationAccuracy {
            mode,
            initial,
            goal_offset,
            sum_sq: 0.0,
            sum_sq_virtual: 0.0,
        }
    }

    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        let error = |rotation: &UnitQuaternion<f64>| {
            let frame = regulated(rotation, &self.goal_offset);
            orientation_error(self.mode, &self.initial, &frame, &s.d).filter(|e| e.is_finite())
        };
        if let Some(e) = error(&s.tcp.rotation) {
            self.sum_sq += e * e;
        }
        if let Some(e) = error(&s.virtual_tcp.rotation) {
            self.sum_sq_virtual += e * e;
        }
    }

    /// RMS of the tool's and of x_v's error over `steps` steps; `None` without a goal.
    pub fn rms(&self, steps: f64) -> Option<(f64, f64)> {
        (self.mode != OrientationMode::Comply)
            .then(|| ((self.sum_sq / steps).sqrt(), (self.sum_sq_virtual / steps).sqrt()))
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

/// The window over which [`FinalProgress`] measures the speed along d [s].
pub const PROGRESS_WINDOW_S: f64 = 2.0;
/// [`FinalProgress`] keeps the tool position this often [s].
const PROGRESS_SAMPLE_S: f64 = 0.1;
/// Positions kept: one window's, both ends included.
const PROGRESS_SAMPLES: usize = 21;

/// The tool's progress at the end of a run: its speed along the current d over the
/// last [`PROGRESS_WINDOW_S`] and the estimated pull along d.
#[derive(Clone, Copy, Debug)]
pub struct FinalProgress {
    /// (time, tool position) every [`PROGRESS_SAMPLE_S`], oldest overwritten.
    kept: [(f64, Vector3<f64>); PROGRESS_SAMPLES],
    next: usize,
    filled: usize,
    last: Option<(f64, Vector3<f64>, Vector3<f64>, f64)>,
}

impl Default for FinalProgress {
    fn default() -> Self {
        FinalProgress {
            kept: [(0.0, Vector3::zeros()); PROGRESS_SAMPLES],
            next: 0,
            filled: 0,
            last: None,
        }
    }
}

impl FinalProgress {
    pub fn observe<const N: usize>(&mut self, s: &StepSample<N>) {
        let position = s.tcp.translation.vector;
        let newest = (self.next + PROGRESS_SAMPLES - 1) % PROGRESS_SAMPLES;
        if self.filled == 0 || s.t >= self.kept[newest].0 + PROGRESS_SAMPLE_S - 1e-9 {
            self.kept[self.next] = (s.t, position);
            self.next = (self.next + 1) % PROGRESS_SAMPLES;
            self.filled = (self.filled + 1).min(PROGRESS_SAMPLES);
        }
        self.last = Some((s.t, position, s.d, s.d.dot(&s.f_est)));
    }

    /// (speed along d [m/s], pull along d [N]) at the last step; zeros before any.
    pub fn at_end(&self) -> (f64, f64) {
        let Some((t, position, d, pull)) = self.last else {
            return (0.0, 0.0);
        };
        let oldest = if self.filled < PROGRESS_SAMPLES { 0 } else { self.next };
        let (t0, p0) = self.kept[oldest];
        let speed = if t > t0 {
            (position - p0).dot(&d) / (t - t0)
        } else {
            0.0
        };
        (speed, pull)
    }
}
