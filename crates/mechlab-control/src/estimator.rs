//! Estimation of the constraint tangent d from what the robot itself senses
//! (section III.A: the "simple velocity filter" of the previous approach).

use nalgebra::{Unit, Vector3};

/// How d is obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatorKind {
    /// d stays the initial direction.
    Fixed,
    /// The tool's translational velocity, low-pass filtered with `time_constant`
    /// [s] and normalised; held while the filtered speed is below `min_speed` [m/s]
    /// or the filtered velocity points against the current estimate (the tool
    /// pulled along d and moved back: that is not the mechanism opening).
    VelocityFilter { time_constant: f64, min_speed: f64 },
}

/// The fastest the velocity filter's estimate turns [rad/s]: a door of 0.2 m radius
/// opened at 0.1 m/s turns its tangent at 0.5 rad/s; a first guess 45 degrees off is
/// corrected in 0.4 s.
pub const MAX_TURN_RATE: f64 = 2.0;

/// Mutable state of the tangent estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TangentEstimator {
    kind: EstimatorKind,
    direction: Unit<Vector3<f64>>,
    filtered_velocity: Vector3<f64>,
}

impl TangentEstimator {
    pub fn new(kind: EstimatorKind, initial: Unit<Vector3<f64>>) -> Self {
        TangentEstimator {
            kind,
            direction: initial,
            filtered_velocity: Vector3::zeros(),
        }
    }

    /// Feeds one control period's tool velocity and returns the current estimate.
    pub fn update(&mut self, tool_velocity: &Vector3<f64>, dt: f64) -> Unit<Vector3<f64>> {
        if let EstimatorKind::VelocityFilter {
            time_constant,
            min_speed,
        } = self.kind
        {
            // First-order low-pass, discretised exactly for a constant input over dt.
            let alpha = 1.0 - (-dt / time_constant).exp();
            self.filtered_velocity += (tool_velocity - self.filtered_velocity) * alpha;
            let speed = self.filtered_velocity.norm();
            let along = self.filtered_velocity.dot(&self.direction);
            if speed >= min_speed && speed > 0.0 && speed.is_finite() && along > 0.0 {
                let measured = Unit::new_unchecked(self.filtered_velocity / speed);
                // Turn towards it by at most MAX_TURN_RATE: a bounce of the tool (a latch
                // letting go) cannot swing d round by half a turn in a few periods.
                let angle = self.direction.angle(&measured);
                let step = if angle > 0.0 {
                    (MAX_TURN_RATE * dt / angle).min(1.0)
                } else {
                    1.0
                };
                // Renormalised: slerp's round-off would otherwise accumulate over the steps.
                let turned = self.direction.try_slerp(&measured, step, 1e-12).unwrap_or(measured);
                self.direction = Unit::new_normalize(turned.into_inner());
            }
        }
        self.direction
    }

    /// The current estimate d.
    pub fn direction(&self) -> Unit<Vector3<f64>> {
        self.direction
    }
}
