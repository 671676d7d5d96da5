//! One control step as the outputs see it.

use nalgebra::{Isometry3, Vector3};

use crate::control::Diagnostics;
use crate::robot::JointVector;
use crate::sim::contacts::ContactSummary;

/// Everything known about one control step (row `step` of the trace; its
/// columns are [`Column`](super::Column)s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSample<const N: usize> {
    pub step: u64,
    /// Time at the start of the step [s].
    pub t: f64,
    pub q: JointVector<N>,
    pub q_v: JointVector<N>,
    pub qd: JointVector<N>,
    /// Commanded joint torque including gravity compensation.
    pub tau: JointVector<N>,
    pub tcp: Isometry3<f64>,
    /// Virtual tool pose x_v at the q_v commanded over the step.
    pub virtual_tcp: Isometry3<f64>,
    /// (J^T)^+ K (q_v - q), translational part (what the robot estimates), from
    /// what it senses at the end of the step: q and J there, q_v commanded over it.
    pub f_est: Vector3<f64>,
    /// Force on the handle from the grasp constraint over this step (ground truth).
    pub f_meas: Vector3<f64>,
    /// (J^T)^+ (K (q_v - q) - D qd), translational part, at the step's start with
    /// the q_v commanded over it: the force the LWR's joint torque sensors show.
    pub f_sensed: Vector3<f64>,
    /// Moment on the handle about the grasp point over this step (ground truth) [N m].
    pub handle_moment: Vector3<f64>,
    /// Current tangent estimate d.
    pub d: Vector3<f64>,
    /// True constraint tangent.
    pub tangent: Vector3<f64>,
    pub mech_pos: f64,
    pub mech_vel: f64,
    pub f_perp_est: f64,
    pub f_perp_meas: f64,
    pub f_perp_sensed: f64,
    pub diagnostics: Diagnostics,
    /// The arm's contacts over this step (ground truth).
    pub contacts: ContactSummary,
}

/// Magnitude of the part of `force` orthogonal to the unit `tangent`.
pub fn perpendicular(force: &Vector3<f64>, tangent: &Vector3<f64>) -> f64 {
    (force - tangent * tangent.dot(force)).norm()
}
