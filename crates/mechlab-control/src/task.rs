//! The four basic task types of Table I, reduced to subspaces (section II.C).
//!
//! | type            | sigma                    | A (= d sigma / d q_v) |
//! |-----------------|--------------------------|-----------------------|
//! | joint position  | q_v                      | I_n                   |
//! | Cartesian pose  | x_v (tool pose at q_v)   | J(q_v)                |
//! | wrench          | h = (J^T)^+ K (q_v - q)  | (J^T)^+ K             |
//! | joint torque    | tau = K (q_v - q)        | K                     |
//!
//! A task reduced to the subspace spanned by the orthonormal columns of S has
//! Â = S^T A and, with the classical law sigma_d_dot = Lambda sigma~ (eq. 6),
//! asks for the rate S^T Lambda sigma~ (eq. 7).

use super::avoidance::Proximities;
use nalgebra::{Isometry3, SMatrix, SVector, Vector3};

use super::hierarchy::{NumericalFailure, PinvSettings};
use super::svd::row_svd;
use mechlab_kinematics::{Jacobian, JointVector, LinkPoses, RobotModel, Vector6, forward_kinematics, tcp_jacobian};

/// The four basic task types of Table I.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskType {
    JointPosition,
    CartesianPose,
    Wrench,
    JointTorque,
}

impl TaskType {
    /// Dimension of the task variable: n (`joints`) for joint-space tasks, 6 for Cartesian ones.
    pub fn dimension(self, joints: usize) -> usize {
        match self {
            TaskType::JointPosition | TaskType::JointTorque => joints,
            TaskType::CartesianPose | TaskType::Wrench => 6,
        }
    }
}

/// Why a task cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TaskError {
    #[error("the columns of the subspace matrix S are not orthonormal (|S^T S - I| = {0:.2e})")]
    NotOrthonormal(f64),
    #[error("a {kind:?} task has dimension {expected}, the subspace matrix has {rows} rows")]
    WrongDimension {
        kind: TaskType,
        expected: usize,
        rows: usize,
    },
    #[error("a pose goal needs a Cartesian pose task, not {0:?}")]
    PoseGoalOnWrongType(TaskType),
    #[error("the gain must be positive and finite, not {0}")]
    BadGain(f64),
}

/// A subspace of a task space: D x M with orthonormal columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Subspace<const D: usize, const M: usize>(SMatrix<f64, D, M>);

impl<const D: usize, const M: usize> Subspace<D, M> {
    /// Checks that the columns are orthonormal (to 1e-9).
    pub fn new(columns: SMatrix<f64, D, M>) -> Result<Self, TaskError> {
        let deviation = (columns.transpose() * columns - SMatrix::<f64, M, M>::identity()).amax();
        if deviation.is_finite() && deviation < 1e-9 {
            Ok(Subspace(columns))
        } else {
            Err(TaskError::NotOrthonormal(deviation))
        }
    }

    pub fn matrix(&self) -> &SMatrix<f64, D, M> {
        &self.0
    }
}

/// S = [I_3; 0]: the translational part of a Cartesian task.
pub fn translational() -> Subspace<6, 3> {
    Subspace(SMatrix::<f64, 6, 3>::identity())
}

/// S = [0; I_3]: the rotational part of a Cartesian task.
pub fn rotational() -> Subspace<6, 3> {
    let mut s = SMatrix::<f64, 6, 3>::zeros();
    s.fixed_view_mut::<3, 3>(3, 0).fill_with_identity();
    Subspace(s)
}

/// Rotational subspace spanned by the given world directions (T_IR applied to
/// end-effector axes, section III.C); the directions must be orthonormal.
pub fn rotation_about<const M: usize>(axes: [Vector3<f64>; M]) -> Result<Subspace<6, M>, TaskError> {
    let mut s = SMatrix::<f64, 6, M>::zeros();
    for (k, axis) in axes.iter().enumerate() {
        s.fixed_view_mut::<3, 1>(3, k).copy_from(axis);
    }
    Subspace::new(s)
}

/// What a task asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal<const D: usize> {
    /// A desired value sigma_d: the task regulates sigma~ = sigma_d - sigma.
    Value(SVector<f64, D>),
    /// A desired tool pose x_d (Cartesian pose tasks): sigma~ is the pose error
    /// [p_d - p_v; log(R_d R_v^T)] in world coordinates.
    Pose(Isometry3<f64>),
    /// A desired rate sigma_d_dot, given directly (task 3 of section III.C).
    Rate(SVector<f64, D>),
}

/// A task of an arm with N joints: type, subspace S, gain Lambda (a scalar times
/// identity) and goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Task<const N: usize, const D: usize, const M: usize> {
    pub kind: TaskType,
    pub subspace: Subspace<D, M>,
    pub gain: f64,
    pub goal: Goal<D>,
}

/// One task evaluated for the hierarchy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskLevel<const N: usize, const M: usize> {
    /// Â = S^T A.
    pub jacobian: SMatrix<f64, M, N>,
    /// Desired rate S^T Lambda sigma~ (or S^T sigma_d_dot for rate goals).
    pub rate: SVector<f64, M>,
    /// Task error in the subspace, S^T sigma~ (S^T sigma_d_dot / Lambda for rate goals).
    pub error: SVector<f64, M>,
}

impl<const N: usize, const D: usize, const M: usize> Task<N, D, M> {
    pub fn new(kind: TaskType, subspace: Subspace<D, M>, gain: f64, goal: Goal<D>) -> Result<Self, TaskError> {
        if kind.dimension(N) != D {
            return Err(TaskError::WrongDimension {
                kind,
                expected: kind.dimension(N),
                rows: D,
            });
        }
        if matches!(goal, Goal::Pose(_)) && kind != TaskType::CartesianPose {
            return Err(TaskError::PoseGoalOnWrongType(kind));
        }
        if !(gain.is_finite() && gain > 0.0) {
            return Err(TaskError::BadGain(gain));
        }
        Ok(Task {
            kind,
            subspace,
            gain,
            goal,
        })
    }

    /// Task variable sigma and task Jacobian A of Table I at this tick.
    pub fn variable_and_jacobian(&self, ctx: &TaskContext<N>) -> (SVector<f64, D>, SMatrix<f64, D, N>) {
        match self.kind {
            TaskType::JointPosition => (
                SVector::from_fn(|r, _| ctx.q_v[r]),
                SMatrix::from_fn(|r, c| if r == c { 1.0 } else { 0.0 }),
            ),
            TaskType::JointTorque => (
                SVector::from_fn(|r, _| ctx.torque[r]),
                SMatrix::from_fn(|r, c| if r == c { ctx.stiffness[c] } else { 0.0 }),
            ),
            TaskType::Wrench => (
                SVector::from_fn(|r, _| ctx.wrench[r]),
                SMatrix::from_fn(|r, c| ctx.jacobian_t_pinv[(r, c)] * ctx.stiffness[c]),
            ),
            TaskType::CartesianPose => {
                let p = ctx.virtual_tcp.translation.vector;
                let o = ctx.virtual_tcp.rotation.scaled_axis();
                let x = [p.x, p.y, p.z, o.x, o.y, o.z];
                (
                    SVector::from_fn(|r, _| x[r]),
                    SMatrix::from_fn(|r, c| ctx.virtual_jacobian[(r, c)]),
                )
            }
        }
    }

    /// Â, the desired rate and the error of this task at this tick.
    pub fn level(&self, ctx: &TaskContext<N>) -> TaskLevel<N, M> {
        let (sigma, a) = self.variable_and_jacobian(ctx);
        let s_t = self.subspace.matrix().transpose();
        let jacobian = s_t * a;
        match self.goal {
            Goal::Value(desired) => {
                let error = s_t * (desired - sigma);
                TaskLevel {
                    jacobian,
                    rate: error * self.gain,
                    error,
                }
            }
            Goal::Pose(desired) => {
                let e = pose_error(&desired, &ctx.virtual_tcp);
                let error = s_t * SVector::<f64, D>::from_fn(|r, _| e[r]);
                TaskLevel {
                    jacobian,
                    rate: error * self.gain,
                    error,
                }
            }
            Goal::Rate(rate) => {
                let rate = s_t * rate;
                TaskLevel {
                    jacobian,
                    rate,
                    error: rate / self.gain,
                }
            }
        }
    }
}

/// Pose error [p_d - p; log(R_d R^T)], world frame.
pub fn pose_error(desired: &Isometry3<f64>, actual: &Isometry3<f64>) -> Vector6 {
    let dp = desired.translation.vector - actual.translation.vector;
    let dr = (desired.rotation * actual.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Everything the task types read, evaluated once per tick from (model, q, q_v).
#[derive(Clone, Copy, Debug)]
pub struct TaskContext<const N: usize> {
    pub q: JointVector<N>,
    pub q_v: JointVector<N>,
    pub stiffness: JointVector<N>,
    /// Tool pose at q (the physical robot).
    pub tcp: Isometry3<f64>,
    /// Every link's pose at q.
    pub poses: LinkPoses<N>,
    /// J(q).
    pub jacobian: Jacobian<N>,
    /// (J(q)^T)^+, the map from joint torques to the tool wrench (eq. 3).
    pub jacobian_t_pinv: SMatrix<f64, 6, N>,
    /// Tool pose x_v at q_v (the virtual robot).
    pub virtual_tcp: Isometry3<f64>,
    /// J(q_v).
    pub virtual_jacobian: Jacobian<N>,
    /// tau = K (q_v - q) (eq. 4).
    pub torque: JointVector<N>,
    /// h = (J^T)^+ K (q_v - q), the static wrench the robot applies.
    pub wrench: Vector6,
    /// The arm's links near objects or each other at q (none unless the world hands them in).
    pub proximities: Proximities<N>,
}

impl<const N: usize> TaskContext<N> {
    pub fn new(
        model: &RobotModel<N>,
        q: &JointVector<N>,
        q_v: &JointVector<N>,
        stiffness: &JointVector<N>,
        settings: &PinvSettings,
    ) -> Result<Self, NumericalFailure> {
        let poses = forward_kinematics(model, q);
        let jacobian = tcp_jacobian(model, &poses);
        let jacobian_t_pinv = transpose_pinv(&jacobian, settings)?;
        let virtual_poses = forward_kinematics(model, q_v);
        let torque = stiffness.component_mul(&(q_v - q));
        Ok(TaskContext {
            q: *q,
            q_v: *q_v,
            stiffness: *stiffness,
            tcp: poses.tcp,
            poses,
            jacobian,
            jacobian_t_pinv,
            virtual_tcp: virtual_poses.tcp,
            virtual_jacobian: tcp_jacobian(model, &virtual_poses),
            torque,
            wrench: jacobian_t_pinv * torque,
            proximities: Proximities::default(),
        })
    }

    /// Translational part f of the estimated wrench.
    pub fn force(&self) -> Vector3<f64> {
        self.wrench.fixed_rows::<3>(0).into_owned()
    }
}

/// (J^T)^+ = (J J^T)^-1 J for a well-conditioned J (Cholesky); near a
/// singularity (a Cholesky pivot below the damping onset) from the SVD
/// J = U Sigma V^T as (J^T)^+ = sum_k u_k (1/s_k) v_k^T, with the singular-value
/// handling of `settings`. A non-finite J is an error.
pub fn transpose_pinv<const N: usize>(
    jacobian: &Jacobian<N>,
    settings: &PinvSettings,
) -> Result<SMatrix<f64, 6, N>, NumericalFailure> {
    let scale = jacobian.norm();
    if !scale.is_finite() {
        return Err(NumericalFailure);
    }
    let gram = jacobian * jacobian.transpose();
    if let Some(cholesky) = gram.cholesky() {
        let smallest_pivot = cholesky.l_dirty().diagonal().min();
        if smallest_pivot >= settings.damping_onset * scale {
            return Ok(cholesky.solve(jacobian));
        }
    }
    let svd = row_svd(jacobian).ok_or(NumericalFailure)?;
    let mut result = SMatrix::<f64, 6, N>::zeros();
    for k in 0..6 {
        if let Some(inverse) = settings.inverse(svd.sigma[k], scale) {
            result += svd.u_t.row(k).transpose() * svd.v_t.row(k) * inverse;
        }
    }
    Ok(result)
}

/// J^+, as [`transpose_pinv`] computes it.
pub fn pinv<const N: usize>(
    jacobian: &Jacobian<N>,
    settings: &PinvSettings,
) -> Result<SMatrix<f64, N, 6>, NumericalFailure> {
    transpose_pinv(jacobian, settings).map(|p| p.transpose())
}
