//! The robot-side software: what would run on the real arm at 1 kHz.
//!
//! Depends on nalgebra and the robot model only (never on the simulator), and
//! allocates nothing per tick. A [`Controller`] sees what a real robot sees
//! (measured q and qd, its own q_v and its model) and moves q_v; the
//! [`impedance`] law turns q_v into joint torques.

pub mod avoidance;
pub mod estimator;
pub mod hierarchy;
pub mod impedance;
pub mod limits;
pub mod strategy;
pub mod svd;
pub mod task;

use nalgebra::Vector3;

use mechlab_kinematics::JointVector;

/// The most priority levels a controller reports (joint limits, wrench, twist, swing,
/// posture, null space).
pub const MAX_LEVELS: usize = 6;

/// What the robot measures at one control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<const N: usize> {
    /// Joint angles [rad].
    pub q: JointVector<N>,
    /// Joint rates [rad/s].
    pub qd: JointVector<N>,
}

/// Diagnostics of one priority level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LevelDiagnostics {
    /// Norm of the task error in its subspace, || S^T sigma~ ||.
    pub error: f64,
    /// Rank the level received.
    pub rank: usize,
    /// What the level asked for and did not get, || r - Â qd_v ||.
    pub residual: f64,
}

/// What a controller reports about its last tick (for logs, never for control).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics {
    /// Current estimate d of the constraint tangent.
    pub direction: Vector3<f64>,
    /// Estimated force f = (J^T)^+ K (q_v - q) at the tick, translational part.
    pub force: Vector3<f64>,
    pub levels: [LevelDiagnostics; MAX_LEVELS],
    /// How many entries of `levels` are in use.
    pub level_count: usize,
}

impl Diagnostics {
    pub fn new(direction: Vector3<f64>) -> Self {
        Diagnostics {
            direction,
            force: Vector3::zeros(),
            levels: [LevelDiagnostics::default(); MAX_LEVELS],
            level_count: 0,
        }
    }
}

/// A controller that cannot go on.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("task: {0}")]
    Task(#[from] task::TaskError),
    /// The state or a solve turned non-finite: the run has diverged.
    #[error("{0}")]
    Numerical(#[from] hierarchy::NumericalFailure),
    /// The force rose without the tool following: the exploration stops.
    #[error("blocked: {0:?}")]
    Blocked(limits::Blocked),
}

/// A set-point generator for an indirect-force-controlled (joint-impedance) robot.
pub trait Controller<const N: usize>: Send + CloneController<N> {
    /// One control period: reads the measurement and updates the virtual configuration q_v.
    fn tick(&mut self, measured: &Measurement<N>, q_v: &mut JointVector<N>) -> Result<(), ControlError>;

    /// The same period with the kinematics at (measured q, q_v) already evaluated,
    /// as [`task::TaskContext::new`] gives them with the controller's stiffness and
    /// pseudo-inverse settings, so that the loop's force estimate and the tick share them.
    fn tick_with(
        &mut self,
        measured: &Measurement<N>,
        _kinematics: &task::TaskContext<N>,
        q_v: &mut JointVector<N>,
    ) -> Result<(), ControlError> {
        self.tick(measured, q_v)
    }

    /// What the last tick did.
    fn diagnostics(&self) -> &Diagnostics;
}

/// A boxed copy of a controller, its state included (a run's snapshot holds one).
pub trait CloneController<const N: usize> {
    fn clone_boxed(&self) -> Box<dyn Controller<N>>;
}

impl<const N: usize, T: Controller<N> + Clone + 'static> CloneController<N> for T {
    fn clone_boxed(&self) -> Box<dyn Controller<N>> {
        Box::new(self.clone())
    }
}

impl<const N: usize> Clone for Box<dyn Controller<N>> {
    fn clone(&self) -> Self {
        (**self).clone_boxed()
    }
}
