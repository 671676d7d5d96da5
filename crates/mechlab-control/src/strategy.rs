//! The constrained-manipulation strategies of section III: the hierarchical
//! task stack of this paper (III.B-D) and the previous set-point generator
//! with conflicting subtasks (III.A, eq. 9-11). Both share gains, the tangent
//! estimator and the orientation goal, so that a comparison is fair.

use std::sync::Arc;

use nalgebra::{Isometry3, SMatrix, Unit, UnitQuaternion, Vector3};

use super::avoidance::{AvoidanceLevel, AvoidanceSettings};
use super::estimator::{EstimatorKind, TangentEstimator};
use super::hierarchy::{PinvSettings, PrioritySolver, RateBounds};
use super::limits::{Blocked, BlockedSettings, JointLimitLevel, JointLimitSettings, ProgressWatch, limit_reached};
use super::task::{Goal, Subspace, Task, TaskContext, TaskType, pinv, rotation_about, rotational, translational};
use super::{ControlError, Controller, Diagnostics, LevelDiagnostics, Measurement};
use mechlab_kinematics::{JointVector, POSTURE_ZONE, RobotModel, Vector6, posture_direction, rotation_between};

/// Which set-point generator moves q_v.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StrategyKind {
    /// q_v stays at the start pose: the passive baseline.
    Hold,
    /// This paper's task hierarchy (section III.B-D).
    Hierarchical,
    /// The previous approach, eq. 9-11.
    Conflicting,
    /// q_v is set from outside (a Python controller); between two settings it
    /// stays where it was, at the start pose until the first.
    External,
}

/// How the tool orientation is regulated (section III.C).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrientationMode {
    /// Keep the start orientation.
    Hold,
    /// Keep the rotation about z_ee (task 2) and turn z_ee to follow -d (task 3, pulling).
    Align,
    /// As `Align`, but leave the rotation about y_ee free (caging grasp).
    Caging,
    /// No orientation goal: a wrench task (Table I) on the rotational subspace
    /// regulates the estimated moment at the tool to zero, so that the tool turns
    /// with the handle however it was grasped and puts no moment on the mechanism.
    Comply,
}

/// The task for the remaining degrees of freedom (section III.D).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NullspaceMode {
    /// Joint position task towards the middle of each joint's range.
    JointCentering,
    /// Joint torque task towards tau = 0.
    TorqueMinimization,
    None,
}

/// The immutable description of a constrained-manipulation controller.
#[derive(Clone, Debug, PartialEq)]
pub struct StrategyConfig<const N: usize> {
    pub kind: StrategyKind,
    /// Control period Delta T [s].
    pub dt: f64,
    /// Joint stiffness K of the impedance the controller commands through [N m/rad].
    pub stiffness: JointVector<N>,
    /// Exploration rate kappa [N/s].
    pub kappa: f64,
    /// Least tool speed along d [m/s]: below it the pull rate rises above kappa
    /// (see [`PullRate`]); 0 keeps eq. 12's kappa.
    pub min_speed: f64,
    /// The largest force the exploration may ask for or build up [N]: reaching it ends
    /// the exploration as blocked.
    pub max_pull: f64,
    pub orientation: OrientationMode,
    /// Orientation gain Lambda_2, Lambda_3 (eq. 11: lambda) [1/s].
    pub orientation_gain: f64,
    pub nullspace: NullspaceMode,
    /// Null-space task gain Lambda_4 [1/s].
    pub nullspace_gain: f64,
    pub estimator: EstimatorKind,
    /// Initial (or fixed) estimate of the constraint tangent.
    pub initial_direction: Unit<Vector3<f64>>,
    /// The tool's orientation goal relative to its orientation at the grasp, in the
    /// tool frame (identity: none): both strategies regulate the frame
    /// `rotation * goal_offset^-1` as if it were the tool's.
    pub goal_offset: UnitQuaternion<f64>,
    /// Singular values of the force estimate's (J^T)^+ and the conflicting strategy's J^+.
    pub pinv: PinvSettings,
    /// Singular values of the hierarchy's levels (hierarchical strategy): damped from a
    /// larger onset than `pinv`, since a joint held at its limit, for one, can leave a
    /// level nearly singular in the null space that remains, and its undamped inverse
    /// asks for joint rates the arm cannot follow without a force spike at the grasp.
    pub level_pinv: PinvSettings,
    /// The joint-limit level above the exploration (hierarchical strategy).
    pub joint_limits: JointLimitSettings,
    /// The collision-avoidance rows beside it (hierarchical strategy).
    pub avoidance: AvoidanceSettings,
    /// When the exploration counts as blocked (both strategies).
    pub blocked: BlockedSettings,
}

/// Builds the controller a strategy names, starting at the configuration `q0`.
pub fn build_controller<const N: usize>(
    config: StrategyConfig<N>,
    model: Arc<RobotModel<N>>,
    q0: &JointVector<N>,
) -> Box<dyn Controller<N>> {
    match config.kind {
        StrategyKind::Hold | StrategyKind::External => Box::new(HoldController {
            diagnostics: Diagnostics::new(config.initial_direction.into_inner()),
        }),
        StrategyKind::Hierarchical | StrategyKind::Conflicting => {
            Box::new(ConstrainedManipulation::new(config, model, q0))
        }
    }
}

/// `hold` and `external`: the controller never moves q_v.
#[derive(Clone)]
struct HoldController {
    diagnostics: Diagnostics,
}

impl<const N: usize> Controller<N> for HoldController {
    fn tick(&mut self, _measured: &Measurement<N>, _q_v: &mut JointVector<N>) -> Result<(), ControlError> {
        Ok(())
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }
}

/// Explores along the estimated tangent d with growing force (hierarchical or conflicting).
#[derive(Clone)]
pub struct ConstrainedManipulation<const N: usize> {
    config: StrategyConfig<N>,
    model: Arc<RobotModel<N>>,
    estimator: TangentEstimator,
    /// Tool orientation at the start, sigma_init of section III.C.
    initial_rotation: UnitQuaternion<f64>,
    /// Goal of joint centering: mid-range, or the start angle of a continuous joint.
    centre: JointVector<N>,
    progress: ProgressWatch,
    /// Time since the start [s].
    t: f64,
    /// The first joint the last tick held at a limit.
    held: Option<(usize, bool)>,
    /// The pull along d the exploration has built up, sigma_1d . d of the last tick [N].
    pull: Option<f64>,
    rate: PullRate,
    diagnostics: Diagnostics,
}

impl<const N: usize> ConstrainedManipulation<N> {
    pub fn new(config: StrategyConfig<N>, model: Arc<RobotModel<N>>, q0: &JointVector<N>) -> Self {
        let initial_rotation = mechlab_kinematics::forward_kinematics(&model, q0).tcp.rotation;
        ConstrainedManipulation {
            estimator: TangentEstimator::new(config.estimator, config.initial_direction),
            centre: JointVector::from_fn(|i, _| {
                if model.is_limited(i) {
                    model.mid_range()[i]
                } else {
                    q0[i]
                }
            }),
            diagnostics: Diagnostics::new(config.initial_direction.into_inner()),
            progress: ProgressWatch::new(config.blocked),
            t: 0.0,
            held: None,
            pull: None,
            rate: PullRate::new(&config),
            initial_rotation,
            config,
            model,
        }
    }

    /// Joint limits and collision avoidance (top priority, an active set, see
    /// [`super::limits`] and [`super::avoidance`]) above the levels of section
    /// III.B-D; the resulting qd_v.
    fn limited_rate(&mut self, ctx: &TaskContext<N>, d: &Vector3<f64>) -> Result<JointVector<N>, ControlError> {
        let pull = self.exploration_pull(&ctx.force(), d);
        let mut limits = JointLimitLevel::inactive();
        let mut avoid = AvoidanceLevel::inactive();
        let mut rate = self.hierarchical_rate(ctx, d, pull, (&limits, &avoid))?;
        for _ in 0..N {
            let joints = limits.activate_violations(&self.model, &self.config.joint_limits, &ctx.q_v, &ctx.q, &rate);
            let offset = ctx.q_v - ctx.q;
            let pairs = avoid.activate_violations(&self.config.avoidance, &ctx.proximities, &offset, &rate);
            if !joints && !pairs {
                break;
            }
            rate = self.hierarchical_rate(ctx, d, pull, (&limits, &avoid))?;
        }
        self.held = limits.first();
        Ok(rate)
    }

    /// The pull along d task 1 asks for this tick, eq. 12's d^T f + Delta T kappa, with
    /// d^T f at most the last tick's pull plus Delta T kappa: the pull rises at kappa and
    /// never faster than twice that (the margin leaves eq. 12 as it is for an estimate
    /// that follows the command to within its tick-to-tick noise). Eq. 12 alone keeps
    /// whatever the estimate gains between ticks, so a mechanism that speeds up (a latch
    /// letting go) would be pulled ever harder (docs/controller.md).
    /// The rate is [`PullRate`]'s, kappa unless the tool creeps; the pull never passes
    /// `max_pull`.
    fn exploration_pull(&mut self, force: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
        let estimated = d.dot(force);
        let step = self.config.dt * self.rate.kappa();
        let built = self.pull.map_or(estimated, |last| estimated.min(last + step));
        let pull = (built + step).min(self.config.max_pull);
        self.pull = Some(pull);
        pull
    }

    /// Section III.B-D below the joint-limit level `limits`, task 1 asking for `pull`:
    /// the levels of eq. 8 and the resulting qd_v.
    fn hierarchical_rate(
        &mut self,
        ctx: &TaskContext<N>,
        d: &Vector3<f64>,
        pull: f64,
        (limits, avoid): (&JointLimitLevel<N>, &AvoidanceLevel),
    ) -> Result<JointVector<N>, ControlError> {
        let cfg = &self.config;
        let mut stack = Stack {
            solver: PrioritySolver::new(cfg.level_pinv),
            diagnostics: &mut self.diagnostics,
            count: 0,
            ctx,
            bounds: RateBounds::unbounded(),
        };
        let intrusion = limits
            .intrusion(&self.model, &cfg.joint_limits, &ctx.q_v, &ctx.q)
            .max(avoid.intrusion(&cfg.avoidance, &ctx.proximities, &(ctx.q_v - ctx.q)));
        if limits.any() || avoid.any() {
            let mut level = limits.level();
            let free = limits.held().map(|h| !h);
            avoid.fill(&cfg.avoidance, &ctx.proximities, &(ctx.q_v - ctx.q), &free, &mut level);
            stack.push_level(&level.0, &level.1, intrusion)?;
        } else {
            stack.skip_level();
        }

        // Task 1 (eq. 12): wrench on the translational subspace,
        // sigma_1d = d (d^T f + Delta T kappa) (see `exploration_pull`), with
        // Lambda_1 = 1 / Delta T so that one period moves f onto sigma_1d, as the
        // exploration increment of eq. 10 does.
        let f_d = d * pull;
        let goal = Vector6::new(f_d.x, f_d.y, f_d.z, 0.0, 0.0, 0.0);
        stack.push(Task::new(
            TaskType::Wrench,
            translational(),
            1.0 / cfg.dt,
            Goal::Value(goal),
        )?)?;

        // Tasks 2-4 are scaled to stay within the joint-limit level's bounds.
        stack.bounds = limits.rate_bounds(&self.model, &cfg.joint_limits, &ctx.q_v, &ctx.q);
        push_orientation(&mut stack, cfg, &self.initial_rotation, d)?;
        push_posture(&mut stack, &self.model)?;
        push_nullspace(&mut stack, cfg, &self.centre)?;
        stack.diagnostics.level_count = stack.count;
        Ok(*stack.solver.velocity())
    }

    /// The orientation error sigma~ of eq. 11 for the configured goal, world frame.
    fn orientation_error(&self, ctx: &TaskContext<N>, d: &Vector3<f64>) -> Vector3<f64> {
        let rotation = regulated(&ctx.virtual_tcp.rotation, &self.config.goal_offset);
        let (x_ee, z_ee) = (rotation * Vector3::x(), rotation * Vector3::z());
        match self.config.orientation {
            OrientationMode::Hold => (self.initial_rotation * rotation.inverse()).scaled_axis(),
            // Eq. 11 with no orientation goal.
            OrientationMode::Comply => Vector3::zeros(),
            OrientationMode::Align | OrientationMode::Caging => {
                let twist = (twist_reference(&self.initial_rotation, &z_ee) * rotation.inverse()).scaled_axis();
                let turn = -z_ee.cross(d);
                let turn = if self.config.orientation == OrientationMode::Align {
                    turn
                } else {
                    x_ee * x_ee.dot(&turn)
                };
                z_ee * z_ee.dot(&twist) + turn
            }
        }
    }

    /// Eq. 9-11: q_v[i+1] = q[i] + d_q d_q^T (q_v[i] - q[i]) + dq_exp + dq_omega.
    fn conflicting_update(
        &mut self,
        ctx: &TaskContext<N>,
        d: &Vector3<f64>,
        q_v: &mut JointVector<N>,
    ) -> Result<(), ControlError> {
        let cfg = &self.config;
        let exploration = Vector6::new(cfg.kappa * d.x, cfg.kappa * d.y, cfg.kappa * d.z, 0.0, 0.0, 0.0);
        let dq_exp = (ctx.jacobian.transpose() * exploration).component_div(&cfg.stiffness) * cfg.dt;
        let deviation = *q_v - ctx.q;
        let projected = match dq_exp.try_normalize(1e-300) {
            Some(d_q) => d_q * d_q.dot(&deviation),
            None => deviation,
        };
        let sigma = self.orientation_error(ctx, d);
        let rotation_rate = Vector6::new(0.0, 0.0, 0.0, sigma.x, sigma.y, sigma.z);
        let dq_omega = pinv(&ctx.jacobian, &cfg.pinv)? * rotation_rate * (cfg.orientation_gain * cfg.dt);
        *q_v = ctx.q + projected + dq_exp + dq_omega;

        let f = ctx.force();
        let diag = &mut self.diagnostics;
        diag.levels[0].error = (f - d * d.dot(&f)).norm();
        diag.levels[1].error = sigma.norm();
        diag.level_count = 2;
        Ok(())
    }
}

impl<const N: usize> Controller<N> for ConstrainedManipulation<N> {
    fn tick(&mut self, measured: &Measurement<N>, q_v: &mut JointVector<N>) -> Result<(), ControlError> {
        let ctx = TaskContext::new(&self.model, &measured.q, q_v, &self.config.stiffness, &self.config.pinv)?;
        self.tick_with(measured, &ctx, q_v)
    }

    fn tick_with(
        &mut self,
        measured: &Measurement<N>,
        ctx: &TaskContext<N>,
        q_v: &mut JointVector<N>,
    ) -> Result<(), ControlError> {
        debug_assert!(ctx.q == measured.q && ctx.q_v == *q_v, "kinematics of another state");
        let tool_velocity = (ctx.jacobian * measured.qd).fixed_rows::<3>(0).into_owned();
        let d = self.estimator.update(&tool_velocity, self.config.dt).into_inner();
        self.rate
            .update(tool_velocity.dot(&d), self.pull, self.held.is_some(), &self.config);
        self.diagnostics.direction = d;
        self.diagnostics.force = ctx.force();
        // The force the robot exerts: the pull along d, or anything else it turns into
        // (a pull that runs away against d counts as much as one along it).
        let pull = ctx.force().norm();
        if let Some(blocked) = self
            .progress
            .update(self.t, &ctx.tcp.translation.vector, &d, pull, self.held)
        {
            return Err(ControlError::Blocked(blocked));
        }
        if pull >= self.config.max_pull {
            return Err(ControlError::Blocked(Blocked::ForceBound {
                pull,
                bound: self.config.max_pull,
            }));
        }
        if let Some(joint) = limit_reached(&self.model, &self.config.joint_limits, &measured.q) {
            return Err(ControlError::Blocked(self.progress.blocked_now(
                self.t,
                Some(joint),
                pull,
            )));
        }
        self.t += self.config.dt;
        match self.config.kind {
            StrategyKind::Conflicting => self.conflicting_update(ctx, &d, q_v)?,
            _ => {
                let rate = self.limited_rate(ctx, &d)?;
                *q_v += rate * self.config.dt;
            }
        }
        Ok(())
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }
}

/// The frame whose orientation goal is the grasp's: `rotation` with the goal
/// offset undone, `rotation * goal_offset^-1`.
pub fn regulated(rotation: &UnitQuaternion<f64>, goal_offset: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    rotation * goal_offset.inverse()
}

/// How fast the exploration raises its pull: eq. 12's kappa until the tool has
/// advanced `blocked.travel` along d (breaking free is eq. 12's) and while it
/// advances at `min_speed` or faster; slower, the rate grows by e every
/// [`PULL_RATE_TIME`] up to the rate that spends the blocked budget in
/// [`BUDGET_TIME`], and falls back towards kappa as fast once the tool is quicker.
/// The tool's speed along d is low-passed over [`PULL_RATE_TIME`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct PullRate {
    kappa: f64,
    speed: f64,
    /// How far the tool has advanced along d since the start [m].
    advanced: f64,
    /// The pull when the rate last rose above kappa [N]; `None` while the tool is quick.
    raised_from: Option<f64>,
}

/// Time constant of [`PullRate`]'s speed filter and of its rise and fall [s].
pub const PULL_RATE_TIME: f64 = 1.0;
/// The raised pull rate spends the blocked budget (`blocked.pull_rise`) in no less than this [s].
pub const BUDGET_TIME: f64 = 0.25;

impl PullRate {
    fn new<const N: usize>(config: &StrategyConfig<N>) -> Self {
        PullRate {
            kappa: config.kappa,
            speed: 0.0,
            advanced: 0.0,
            raised_from: None,
        }
    }

    fn kappa(&self) -> f64 {
        self.kappa
    }

    /// One tick with the tool's speed along d `along` [m/s], the pull of the last tick
    /// `pull` [N] and whether the joint-limit level holds a joint (`held`).
    fn update<const N: usize>(&mut self, along: f64, pull: Option<f64>, held: bool, config: &StrategyConfig<N>) {
        if config.min_speed <= 0.0 || !along.is_finite() {
            return;
        }
        let alpha = 1.0 - (-config.dt / PULL_RATE_TIME).exp();
        self.speed += (along - self.speed) * alpha;
        self.advanced += along * config.dt;
        if self.advanced < config.blocked.travel {
            return;
        }
        let fastest = config.kappa.max(config.blocked.pull_rise / BUDGET_TIME);
        let factor = (config.dt / PULL_RATE_TIME).exp();
        let pull = pull.unwrap_or(0.0);
        // A raise adds at most the blocked budget to the pull it began at, and none
        // while a joint is held: there the arm, not the load, is what stops the tool.
        let within_budget = self
            .raised_from
            .is_none_or(|from| pull - from < config.blocked.pull_rise);
        if self.speed < config.min_speed && within_budget && !held {
            self.raised_from.get_or_insert(pull);
            self.kappa = (self.kappa * factor).min(fastest);
        } else {
            self.kappa = (self.kappa / factor).max(config.kappa);
            if self.speed >= config.min_speed {
                self.raised_from = None;
            }
        }
    }
}

/// Orientation whose rotation about z_ee is the start's: the start orientation
/// carried along by the smallest rotation that takes its z axis onto `z`.
pub fn twist_reference(initial: &UnitQuaternion<f64>, z: &Vector3<f64>) -> UnitQuaternion<f64> {
    let z_init = initial * Vector3::z();
    UnitQuaternion::from_scaled_axis(rotation_between(&z_init, z)) * initial
}

/// Tasks 2 (and 3) of section III.C: the tool's orientation in the null space of the force task.
fn push_orientation<const N: usize>(
    stack: &mut Stack<'_, N>,
    cfg: &StrategyConfig<N>,
    initial_rotation: &UnitQuaternion<f64>,
    d: &Vector3<f64>,
) -> Result<(), ControlError> {
    let ctx = stack.ctx;
    let rotation = regulated(&ctx.virtual_tcp.rotation, &cfg.goal_offset);
    let (x_ee, y_ee, z_ee) = (
        rotation * Vector3::x(),
        rotation * Vector3::y(),
        rotation * Vector3::z(),
    );
    let gain = cfg.orientation_gain;
    // A goal of the regulated frame, as the goal of the tool frame the task compares it with.
    let at = |r: UnitQuaternion<f64>| Isometry3::from_parts(ctx.virtual_tcp.translation, r * cfg.goal_offset);
    if cfg.orientation == OrientationMode::Comply {
        // sigma_2d = 0 for the moment, with Lambda_2 = 1 / Delta T as for task 1.
        let goal = Goal::Value(Vector6::zeros());
        stack.push(Task::new(TaskType::Wrench, rotational(), 1.0 / cfg.dt, goal)?)?;
    } else if cfg.orientation == OrientationMode::Hold {
        let goal = Goal::Pose(at(*initial_rotation));
        stack.push(Task::new(TaskType::CartesianPose, rotational(), gain, goal)?)?;
    } else {
        // Task 2: S_2 = T_IR e_6, the rotation about z_ee stays the start's.
        let goal = Goal::Pose(at(twist_reference(initial_rotation, &z_ee)));
        stack.push(Task::new(TaskType::CartesianPose, rotation_about([z_ee])?, gain, goal)?)?;
        // Task 3: sigma_3d_dot = Lambda_3 S_3^T [0; -z_ee x d] (pulling).
        let turn = -z_ee.cross(d) * gain;
        let rate = Goal::Rate(Vector6::new(0.0, 0.0, 0.0, turn.x, turn.y, turn.z));
        if cfg.orientation == OrientationMode::Align {
            stack.push(Task::new(
                TaskType::CartesianPose,
                rotation_about([x_ee, y_ee])?,
                gain,
                rate,
            )?)?;
        } else {
            stack.push(Task::new(TaskType::CartesianPose, rotation_about([x_ee])?, gain, rate)?)?;
        }
    }
    Ok(())
}

/// Gain of the posture task [1/s].
pub const POSTURE_GAIN: f64 = 1.0;

/// The posture task, below the exploration and the orientation, above task 4: within
/// [`POSTURE_ZONE`] of a joint limit or a singularity, a joint-rate task (S = I_n)
/// asks for [`POSTURE_GAIN`] times the posture direction, so q_v moves by its
/// projection into the self-motion the levels above leave (never faster than
/// asked). Outside the zone there is no level and task 4 has the self-motion.
fn push_posture<const N: usize>(stack: &mut Stack<'_, N>, model: &RobotModel<N>) -> Result<(), ControlError> {
    let direction = posture_direction(model, &stack.ctx.q_v, &POSTURE_ZONE);
    let length = direction.norm();
    if length == 0.0 || !length.is_finite() {
        return Ok(());
    }
    stack.push_level(&SMatrix::<f64, N, N>::identity(), &(direction * POSTURE_GAIN), length)
}

/// Task 4: the remaining degrees of freedom (section III.D), S = I_n.
fn push_nullspace<const N: usize>(
    stack: &mut Stack<'_, N>,
    cfg: &StrategyConfig<N>,
    centre: &JointVector<N>,
) -> Result<(), ControlError> {
    let all_joints = Subspace::new(SMatrix::<f64, N, N>::identity())?;
    match cfg.nullspace {
        NullspaceMode::JointCentering => stack.push(Task::new(
            TaskType::JointPosition,
            all_joints,
            cfg.nullspace_gain,
            Goal::Value(*centre),
        )?)?,
        NullspaceMode::TorqueMinimization => stack.push(Task::new(
            TaskType::JointTorque,
            all_joints,
            cfg.nullspace_gain,
            Goal::Value(JointVector::zeros()),
        )?)?,
        NullspaceMode::None => {}
    }
    Ok(())
}

/// The levels of one tick's hierarchy, with their diagnostics.
struct Stack<'a, const N: usize> {
    solver: PrioritySolver<N>,
    diagnostics: &'a mut Diagnostics,
    count: usize,
    ctx: &'a TaskContext<N>,
    /// Rate bounds the levels pushed from now on are scaled to keep within.
    bounds: RateBounds<N>,
}

impl<const N: usize> Stack<'_, N> {
    /// Adds `task` below the levels pushed so far.
    fn push<const D: usize, const M: usize>(&mut self, task: Task<N, D, M>) -> Result<(), ControlError> {
        let level = task.level(self.ctx);
        self.push_level(&level.jacobian, &level.rate, level.error.norm())
    }

    /// Adds a level Â, rate, with task error `error`, below the levels pushed so far.
    fn push_level<const M: usize>(
        &mut self,
        jacobian: &SMatrix<f64, M, N>,
        rate: &nalgebra::SVector<f64, M>,
        error: f64,
    ) -> Result<(), ControlError> {
        let report = self.solver.push_within(jacobian, rate, &self.bounds)?;
        self.diagnostics.levels[self.count] = LevelDiagnostics {
            error,
            rank: report.rank,
            residual: report.residual,
        };
        self.count += 1;
        Ok(())
    }

    /// Reports a level that asks for nothing this tick (rank 0).
    fn skip_level(&mut self) {
        self.diagnostics.levels[self.count] = LevelDiagnostics::default();
        self.count += 1;
    }
}
