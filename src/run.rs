//! The step loop: sense, tick the controller, apply the impedance torques,
//! step the physics, update the metrics; and the summary of a run.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::Measurement;
use crate::control::hierarchy::PinvSettings;
use crate::control::impedance::{ImpedanceTorque, JointImpedance};
use crate::control::limits::{Blocked, BlockedSettings, JointLimitSettings};
use crate::control::strategy::{OrientationMode, StrategyConfig, build_controller, twist_reference};
use crate::control::task::transpose_pinv;
use crate::control::{ControlError, Controller, Diagnostics};
use crate::robot::{JointVector, LinkPoses, RobotModel, forward_kinematics, tcp_jacobian};
use crate::scene::strategy_name;
use crate::setup::Setup;
use crate::sim::{MechanismState, World};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Opened,
    Timeout,
    Aborted,
    Diverged,
}

/// The `--json` summary of interface.md section 2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub scene: String,
    pub strategy: String,
    pub outcome: Outcome,
    pub abort_reason: Option<String>,
    /// Final opening [m or rad].
    pub opening: f64,
    pub time_to_open: Option<f64>,
    pub sim_time: f64,
    pub steps: u64,
    pub rms_f_perp_estimated: f64,
    pub rms_f_perp_measured: f64,
    pub peak_force_measured: f64,
    pub wall_time_s: f64,
    /// RMS over the run of the angle between the tool's orientation goal and its
    /// actual orientation [rad] (see [`orientation_error`]); `None` without a goal
    /// (`controller.orientation = "comply"`).
    pub rms_orientation_error: Option<f64>,
    /// The start configuration used, one angle per joint (interface.md section 4).
    /// Not a CSV column (a list); [`Summary::to_json`] writes it last.
    #[serde(skip)]
    pub q0: Vec<f64>,
}

impl Summary {
    /// The `--json` object: the fields in declaration order, then `q0`.
    pub fn to_json(&self) -> String {
        #[derive(Serialize)]
        struct WithStart<'a> {
            #[serde(flatten)]
            summary: &'a Summary,
            q0: &'a [f64],
        }
        serde_json::to_string(&WithStart {
            summary: self,
            q0: &self.q0,
        })
        .expect("a summary serialises")
    }
}

/// Something worth telling in the event log.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    StartPose,
    LatchReleased { opening: f64 },
    Opened { opening: f64 },
    Timeout,
    Aborted(String),
    Diverged(String),
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Event::StartPose => write!(f, "start pose reached: tool point on the handle, grasp closed"),
            Event::LatchReleased { opening } => write!(f, "latch released at opening {opening:.4}"),
            Event::Opened { opening } => write!(f, "opened: reached {opening:.4}"),
            Event::Timeout => write!(f, "timeout: the time budget ran out before the mechanism opened"),
            Event::Aborted(reason) => write!(f, "aborted: {reason}"),
            Event::Diverged(reason) => write!(f, "diverged: {reason}"),
        }
    }
}

/// Everything known about one control step (row `step` of the trace).
#[derive(Clone, Copy, Debug)]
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
    /// (J^T)^+ K (q_v - q), translational part (what the robot estimates), from
    /// what it senses at the next control instant: q and J at the end of this step,
    /// q_v commanded over it.
    pub f_est: Vector3<f64>,
    /// Force on the handle from the grasp constraint over this step (ground truth).
    pub f_meas: Vector3<f64>,
    /// Current tangent estimate d.
    pub d: Vector3<f64>,
    /// True constraint tangent.
    pub tangent: Vector3<f64>,
    pub mech_pos: f64,
    pub mech_vel: f64,
    pub f_perp_est: f64,
    pub f_perp_meas: f64,
    pub diagnostics: Diagnostics,
}

/// Receives what a run produces (trace, recording, progress).
pub trait Observer<const N: usize> {
    fn start(&mut self, _setup: &Setup<N>, _world: &World<N>) -> std::io::Result<()> {
        Ok(())
    }
    fn step(&mut self, sample: &StepSample<N>, world: &World<N>) -> std::io::Result<()>;
    fn event(&mut self, _t: f64, _event: &Event) -> std::io::Result<()> {
        Ok(())
    }
    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        Ok(())
    }
}

/// An observer that keeps nothing.
pub struct NoObserver;

impl<const N: usize> Observer<N> for NoObserver {
    fn step(&mut self, _sample: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        Ok(())
    }
}

/// Forwards to several observers.
pub struct Observers<'a, const N: usize>(pub Vec<&'a mut dyn Observer<N>>);

impl<const N: usize> Observer<N> for Observers<'_, N> {
    fn start(&mut self, setup: &Setup<N>, world: &World<N>) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.start(setup, world))
    }
    fn step(&mut self, sample: &StepSample<N>, world: &World<N>) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.step(sample, world))
    }
    fn event(&mut self, t: f64, event: &Event) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.event(t, event))
    }
    fn finish(&mut self, summary: &Summary) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.finish(summary))
    }
}

/// The safety stop and `peak_force_measured` see the grasp force averaged over
/// this window [s], as behind a force sensor's filter: a single step of the
/// constraint solver at a joint limit can show several newtons that no
/// physical force has.
pub const FORCE_WINDOW_S: f64 = 0.01;
/// Time the world settles at the start pose, q_v = q0, before t = 0 [s].
pub const SETTLE_TIME_S: f64 = 0.05;
/// How long a torque may stay at its limit before the safety stop [s].
pub const SATURATION_LIMIT_S: f64 = 0.25;
/// Time without progress with a joint held at its limit that ends the run as blocked [s].
pub const BLOCKED_HELD_TIME_S: f64 = 3.0;
/// Singular-value handling of the task hierarchy's levels: damped below 5 % of a
/// level's norm (the force estimate keeps the default, damped below 0.1 %).
pub const LEVEL_PINV: PinvSettings = PinvSettings {
    truncation: 1e-6,
    damping_onset: 0.05,
    max_damping: 0.05,
};
/// Rate at which q_v may approach a joint's bound of the joint-limit level [1/s].
pub const JOINT_LIMIT_GAIN: f64 = 1.0;
/// Joint rates beyond this multiple of the velocity limits count as divergence.
pub const DIVERGENCE_RATE_FACTOR: f64 = 10.0;
/// The mechanism counts as open within this of `stop.opening` [m or rad].
pub const OPENING_TOLERANCE: f64 = 1e-4;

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

/// The estimated tool force (J(q)^T)^+ K (q_v - q), translational part, with
/// `poses` the forward kinematics at q; NaN where the pseudo-inverse cannot be
/// formed (a non-finite state, which the divergence check then reports).
pub fn estimated_force<const N: usize>(
    model: &RobotModel<N>,
    poses: &LinkPoses<N>,
    q: &JointVector<N>,
    q_v: &JointVector<N>,
    stiffness: &JointVector<N>,
) -> Vector3<f64> {
    match transpose_pinv(&tcp_jacobian(model, poses), &Default::default()) {
        Ok(pinv) => (pinv * stiffness.component_mul(&(q_v - q)))
            .fixed_rows::<3>(0)
            .into_owned(),
        Err(_) => Vector3::repeat(f64::NAN),
    }
}

/// Magnitude of the part of `force` orthogonal to the unit `tangent`.
pub fn perpendicular(force: &Vector3<f64>, tangent: &Vector3<f64>) -> f64 {
    (force - tangent * tangent.dot(force)).norm()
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

/// The sum over steps of the squared [`orientation_error`], for the summary.
#[derive(Clone, Copy, Debug)]
struct OrientationAccuracy {
    mode: OrientationMode,
    initial: UnitQuaternion<f64>,
    sum_sq: f64,
}

impl OrientationAccuracy {
    fn add<const N: usize>(&mut self, sample: &StepSample<N>) {
        if let Some(error) = orientation_error(self.mode, &self.initial, &sample.tcp.rotation, &sample.d)
            && error.is_finite()
        {
            self.sum_sq += error * error;
        }
    }

    fn rms(&self, steps: f64) -> Option<f64> {
        (self.mode != OrientationMode::Comply).then(|| (self.sum_sq / steps).sqrt())
    }
}

/// The joint impedance a set-up scene describes: the only way the controller acts on the arm.
pub fn joint_impedance<const N: usize>(setup: &Setup<N>) -> JointImpedance<N> {
    JointImpedance {
        stiffness: setup.stiffness,
        damping_ratio: setup.scene.robot.damping_ratio,
        armature: setup.armature,
        gravity: setup.scene.sim.gravity,
        effort_limits: setup.robot.effort_limits(),
    }
}

/// The controller configuration a set-up scene describes.
pub fn strategy_config<const N: usize>(setup: &Setup<N>) -> StrategyConfig<N> {
    let c = &setup.scene.controller;
    StrategyConfig {
        kind: c.strategy,
        dt: setup.scene.sim.dt,
        stiffness: setup.stiffness,
        kappa: c.kappa,
        orientation: c.orientation,
        orientation_gain: c.orientation_gain,
        nullspace: c.nullspace,
        nullspace_gain: c.nullspace_gain,
        estimator: c.estimator,
        initial_direction: c.direction,
        pinv: Default::default(),
        level_pinv: LEVEL_PINV,
        joint_limits: JointLimitSettings {
            margin: c.joint_limit_margin,
            gain: JOINT_LIMIT_GAIN,
        },
        blocked: BlockedSettings {
            travel: c.blocked_travel,
            pull_rise: c.blocked_pull,
            held_time: BLOCKED_HELD_TIME_S,
            lift: -setup.scene.sim.gravity * c.blocked_lift_mass,
        },
    }
}

/// One control instant: what the robot sensed, and what the controller made of it.
#[derive(Clone, Debug)]
struct ControlInstant<const N: usize> {
    measured: Measurement<N>,
    /// The mechanism's state at the same instant (ground truth).
    mechanism: MechanismState,
    /// Why the state cannot be used (it is not finite); the controller did not tick then.
    unusable: Option<String>,
    /// Why the tick failed, if it did.
    error: Option<ControlError>,
    /// q_v after the tick: commanded over the step that follows.
    q_v: JointVector<N>,
    diagnostics: Diagnostics,
    /// Tool pose at the measured q.
    tcp: Isometry3<f64>,
    /// The force the robot estimates here for the step that led to this instant:
    /// (J(q)^T)^+ K (q_v - q) with the measured q and the q_v commanded over that step.
    force: Vector3<f64>,
}

/// A run in progress: the model/data split of one simulation.
pub struct Run<'a, const N: usize> {
    setup: &'a Setup<N>,
    world: World<N>,
    controller: Box<dyn Controller<N>>,
    impedance: JointImpedance<N>,
    /// q_v commanded over the last step.
    q_v: JointVector<N>,
    /// The instant the next step starts from: sensed, and the controller has ticked.
    next: ControlInstant<N>,
    step: u64,
    sum_sq_est: f64,
    sum_sq_meas: f64,
    orientation: OrientationAccuracy,
    /// The measured grasp force over the last `FORCE_WINDOW_S`, for the safety stop and the peak.
    grasp_force: MovingAverage,
    peak: f64,
    saturated_steps: [u64; N],
    latch_released: bool,
}

/// Senses the world, ticks the controller from `q_v` (unless the state is unusable)
/// and keeps the kinematics at the sensed q, the controller's where it evaluated them.
fn control_instant<const N: usize>(
    setup: &Setup<N>,
    world: &World<N>,
    controller: &mut dyn Controller<N>,
    q_v: &JointVector<N>,
) -> ControlInstant<N> {
    let measured = world.measure();
    let mechanism = world.mechanism_state();
    let unusable = non_finite_state(world, &measured, &mechanism);
    let mut next_q_v = *q_v;
    let error = match unusable {
        None => controller.tick(&measured, &mut next_q_v).err(),
        Some(_) => None,
    };
    let (tcp, force) = match controller.context().filter(|c| c.q == measured.q && c.q_v == *q_v) {
        Some(ctx) => (ctx.tcp, ctx.force()),
        None => {
            let poses = forward_kinematics(&setup.robot, &measured.q);
            let force = estimated_force(&setup.robot, &poses, &measured.q, q_v, &setup.stiffness);
            (poses.tcp, force)
        }
    };
    ControlInstant {
        measured,
        mechanism,
        unusable,
        error,
        q_v: next_q_v,
        diagnostics: *controller.diagnostics(),
        tcp,
        force,
    }
}

/// A reason if the world's state, or what the robot senses of it, is not finite.
fn non_finite_state<const N: usize>(
    world: &World<N>,
    measured: &Measurement<N>,
    mechanism: &MechanismState,
) -> Option<String> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if world.quarantined() {
        return Some("the physics engine disabled a body whose state became non-finite".into());
    }
    if !finite(measured.q.as_slice())
        || !finite(measured.qd.as_slice())
        || !finite(&[mechanism.position, mechanism.velocity])
    {
        return Some("the joint or mechanism state became non-finite".into());
    }
    None
}

impl<'a, const N: usize> Run<'a, N> {
    /// A run of the scene's own strategy.
    pub fn new(setup: &'a Setup<N>) -> Self {
        let controller = build_controller(strategy_config(setup), setup.robot.clone(), &setup.q0);
        Run::with_controller(setup, controller)
    }

    /// A run in which `controller` moves q_v instead of the scene's strategy.
    pub fn with_controller(setup: &'a Setup<N>, mut controller: Box<dyn Controller<N>>) -> Self {
        let scene = &setup.scene;
        let impedance = joint_impedance(setup);
        let mut world = World::new(setup);
        // The robot has closed the grasp and stands still: let the constraint solver's
        // warm-started impulses settle before the clock starts (without this the first
        // 20 ms show spurious grasp forces of several newtons).
        for _ in 0..(SETTLE_TIME_S / scene.sim.dt).ceil() as usize {
            let measured = world.measure();
            world.step(
                &impedance
                    .torque(&setup.robot, &measured.q, &measured.qd, &setup.q0)
                    .torque,
            );
        }
        let next = control_instant(setup, &world, controller.as_mut(), &setup.q0);
        Run {
            setup,
            world,
            controller,
            impedance,
            q_v: setup.q0,
            next,
            step: 0,
            sum_sq_est: 0.0,
            sum_sq_meas: 0.0,
            orientation: OrientationAccuracy {
                mode: scene.controller.orientation,
                initial: forward_kinematics(&setup.robot, &setup.q0).tcp.rotation,
                sum_sq: 0.0,
            },
            grasp_force: MovingAverage::new((FORCE_WINDOW_S / scene.sim.dt).round() as usize),
            peak: 0.0,
            saturated_steps: [0; N],
            latch_released: scene.mechanism.latch.is_none(),
        }
    }

    pub fn world(&self) -> &World<N> {
        &self.world
    }

    pub fn world_mut(&mut self) -> &mut World<N> {
        &mut self.world
    }

    /// The virtual configuration q_v commanded over the last step (q0 before the first).
    pub fn q_v(&self) -> &JointVector<N> {
        &self.q_v
    }

    /// One control period: the impedance torques of the instant the controller has
    /// ticked at, a physics step, then the next instant (sensing and tick). Returns
    /// the sample and, if the run ends here, why.
    pub fn advance(&mut self) -> (StepSample<N>, Option<(Outcome, Event)>) {
        let dt = self.setup.scene.sim.dt;
        let t = self.step as f64 * dt;
        let model = &self.setup.robot;
        let now = self.next.clone();
        // The controller's iterative solves need finite input: a state that is not
        // finite ends the run here, before the controller or the physics see it.
        let command = if now.unusable.is_none() {
            self.q_v = now.q_v;
            let command = self
                .impedance
                .torque(model, &now.measured.q, &now.measured.qd, &self.q_v);
            self.world.step(&command.torque);
            command
        } else {
            ImpedanceTorque {
                torque: JointVector::zeros(),
                saturated: [false; N],
            }
        };
        self.step += 1;
        let f_meas = self.world.grasp_force();
        // The robot estimates the force of this step at the next control instant, from
        // what it senses there (the tick that follows evaluates the same kinematics).
        let f_est = match now.unusable {
            None => {
                self.next = control_instant(self.setup, &self.world, self.controller.as_mut(), &self.q_v);
                self.next.force
            }
            Some(_) => Vector3::repeat(f64::NAN),
        };
        let before = now.mechanism;
        let sample = StepSample {
            step: self.step - 1,
            t,
            q: now.measured.q,
            q_v: self.q_v,
            qd: now.measured.qd,
            tau: command.torque,
            tcp: now.tcp,
            f_est,
            f_meas,
            d: now.diagnostics.direction,
            tangent: before.tangent,
            mech_pos: before.position,
            mech_vel: before.velocity,
            f_perp_est: perpendicular(&f_est, &before.tangent),
            f_perp_meas: perpendicular(&f_meas, &before.tangent),
            diagnostics: now.diagnostics,
        };
        // The RMS covers the steps with finite forces (all but a diverging last one).
        if sample.f_perp_est.is_finite() && sample.f_perp_meas.is_finite() {
            self.sum_sq_est += sample.f_perp_est.powi(2);
            self.sum_sq_meas += sample.f_perp_meas.powi(2);
        }
        self.orientation.add(&sample);
        let force = self.grasp_force.push(&f_meas).norm();
        if force.is_finite() {
            self.peak = self.peak.max(force);
        }
        for (i, saturated) in command.saturated.iter().enumerate() {
            self.saturated_steps[i] = if *saturated { self.saturated_steps[i] + 1 } else { 0 };
        }
        let end = match now.unusable {
            Some(reason) => Some((Outcome::Diverged, Event::Diverged(reason))),
            None => self.check(&sample, now.error),
        };
        (sample, end)
    }

    /// Whether the run ends after this step.
    fn check(&mut self, sample: &StepSample<N>, controller_error: Option<ControlError>) -> Option<(Outcome, Event)> {
        let scene = &self.setup.scene;
        let model = &self.setup.robot;
        let after = self.next.mechanism;
        let t = self.step as f64 * scene.sim.dt;
        if let Some(reason) = self.divergence(sample) {
            return Some((Outcome::Diverged, Event::Diverged(reason)));
        }
        match controller_error {
            Some(error @ ControlError::Numerical(_)) => {
                return Some((Outcome::Diverged, Event::Diverged(format!("controller: {error}"))));
            }
            Some(ControlError::Blocked(blocked)) => {
                return Some((Outcome::Aborted, Event::Aborted(blocked_reason(&blocked, model))));
            }
            Some(error) => return Some((Outcome::Aborted, Event::Aborted(format!("controller: {error}")))),
            None => {}
        }
        if after.position >= scene.stop.opening - OPENING_TOLERANCE {
            return Some((
                Outcome::Opened,
                Event::Opened {
                    opening: after.position,
                },
            ));
        }
        let force = self.grasp_force.mean().norm();
        if force > scene.stop.max_force {
            let reason = format!(
                "measured grasp force {} N (over {FORCE_WINDOW_S} s) exceeded stop.max_force = {} N",
                crate::error::rounded(force, 1),
                crate::error::shown(scene.stop.max_force)
            );
            return Some((Outcome::Aborted, Event::Aborted(reason)));
        }
        let limit_steps = (SATURATION_LIMIT_S / scene.sim.dt).ceil() as u64;
        if let Some(i) = self.saturated_steps.iter().position(|&n| n >= limit_steps) {
            let reason = format!(
                "joint {} ({}) torque held at its limit of {} N m for {SATURATION_LIMIT_S} s",
                i + 1,
                model.joints[i].name,
                model.joints[i].effort
            );
            return Some((Outcome::Aborted, Event::Aborted(reason)));
        }
        if t >= scene.sim.duration - 0.5 * scene.sim.dt {
            return Some((Outcome::Timeout, Event::Timeout));
        }
        None
    }

    /// A reason if the state after a step left what physics allows.
    fn divergence(&self, sample: &StepSample<N>) -> Option<String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if let Some(reason) = &self.next.unusable {
            return Some(reason.clone());
        }
        let next = &self.next.measured;
        if !finite(sample.q_v.as_slice())
            || !finite(sample.tau.as_slice())
            || !finite(sample.f_meas.as_slice())
            || !finite(sample.f_est.as_slice())
        {
            return Some("the commanded configuration, torques or a force became non-finite".into());
        }
        let limits = self.setup.robot.velocity_limits();
        if let Some(i) = (0..N).find(|&i| next.qd[i].abs() > DIVERGENCE_RATE_FACTOR * limits[i]) {
            return Some(format!(
                "joint {} turns at {} rad/s, over {DIVERGENCE_RATE_FACTOR} times its velocity limit {} rad/s",
                i + 1,
                crate::error::shown(next.qd[i]),
                crate::error::shown(limits[i])
            ));
        }
        None
    }

    /// Logs the latch's release once the mechanism has travelled past the catch.
    fn latch_event(&mut self) -> Option<Event> {
        let latch = self.setup.scene.mechanism.latch?;
        let position = self.next.mechanism.position;
        if !self.latch_released && position >= latch.engage {
            self.latch_released = true;
            return Some(Event::LatchReleased { opening: position });
        }
        None
    }

    /// The summary after `self.step` steps.
    pub fn summary(&self, outcome: Outcome, abort_reason: Option<String>, wall: f64) -> Summary {
        let scene = &self.setup.scene;
        let steps = self.step.max(1) as f64;
        let sim_time = self.step as f64 * scene.sim.dt;
        Summary {
            scene: scene.name.clone(),
            strategy: strategy_name(scene.controller.strategy).to_string(),
            outcome,
            abort_reason,
            opening: self.world.mechanism_state().position,
            time_to_open: (outcome == Outcome::Opened).then_some(sim_time),
            sim_time,
            steps: self.step,
            rms_f_perp_estimated: (self.sum_sq_est / steps).sqrt(),
            rms_f_perp_measured: (self.sum_sq_meas / steps).sqrt(),
            peak_force_measured: self.peak,
            wall_time_s: wall,
            rms_orientation_error: self.orientation.rms(steps),
            q0: self.setup.q0.iter().copied().collect(),
        }
    }
}

/// The `abort_reason` of a blocked run: starts with `blocked:` and says why.
pub fn blocked_reason<const N: usize>(blocked: &Blocked, model: &RobotModel<N>) -> String {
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
                crate::error::rounded(pull, 1)
            )
        }
        Blocked::NoProgress { pull, seconds } => {
            format!(
                "blocked: the tool has not advanced along d for {seconds:.2} s while the force rose to {} N",
                crate::error::rounded(pull, 1)
            )
        }
    }
}

/// Runs a set-up scene to its end. `interrupt`, when set, stops the run cleanly
/// (outcome `aborted`, reason "interrupted") before the next step.
pub fn run<const N: usize>(
    setup: &Setup<N>,
    observer: &mut dyn Observer<N>,
    interrupt: Option<&AtomicBool>,
) -> std::io::Result<Summary> {
    let started = Instant::now();
    let mut run = Run::new(setup);
    observer.start(setup, run.world())?;
    observer.event(0.0, &Event::StartPose)?;
    let (outcome, reason) = loop {
        if interrupt.is_some_and(|flag| flag.load(Ordering::Relaxed)) {
            let reason = "interrupted by the user".to_string();
            let t = run.step as f64 * setup.scene.sim.dt;
            observer.event(t, &Event::Aborted(reason.clone()))?;
            break (Outcome::Aborted, Some(reason));
        }
        let (sample, end) = run.advance();
        observer.step(&sample, run.world())?;
        let t = run.step as f64 * setup.scene.sim.dt;
        if let Some(event) = run.latch_event() {
            observer.event(t, &event)?;
        }
        if let Some((outcome, event)) = end {
            observer.event(t, &event)?;
            let reason = match event {
                Event::Aborted(r) | Event::Diverged(r) => Some(r),
                _ => None,
            };
            break (outcome, reason);
        }
    };
    let summary = run.summary(outcome, reason, started.elapsed().as_secs_f64());
    observer.finish(&summary)?;
    Ok(summary)
}
