//! A set-up scene compiled for one run: the parameters the step reads, derived
//! once before the first step (the model beside the run's mutable state).

use nalgebra::UnitQuaternion;

use crate::setup::Setup;
use mechlab_control::avoidance::AvoidanceSettings;
use mechlab_control::hierarchy::PinvSettings;
use mechlab_control::impedance::JointImpedance;
use mechlab_control::limits::{BlockedSettings, JointLimitSettings};
use mechlab_control::strategy::StrategyConfig;
use mechlab_robot::{JointVector, forward_kinematics};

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
/// The exploration's force bound as a fraction of `stop.max_force`: the pull it asks
/// for stays below it and reaching it ends the run `blocked:`, before the safety stop.
pub const PULL_BOUND: f64 = 0.9;
/// Rate at which q_v may approach a joint's bound of the joint-limit level [1/s].
pub const JOINT_LIMIT_GAIN: f64 = 1.0;
/// Rate at which an arm link may close on an object inside the safety distance [1/s].
pub const AVOIDANCE_GAIN: f64 = 2.0;
/// Joint rates beyond this multiple of the velocity limits count as divergence.
pub const DIVERGENCE_RATE_FACTOR: f64 = 10.0;
/// The mechanism counts as open within this of `stop.opening` [m or rad].
pub const OPENING_TOLERANCE: f64 = 1e-4;

/// The thresholds at which a run ends.
#[derive(Clone, Debug, PartialEq)]
pub struct StopRules<const N: usize> {
    /// Opening at which the mechanism counts as open: `stop.opening` less the tolerance.
    pub opened_at: f64,
    /// `stop.max_force` [N], against the windowed grasp force.
    pub max_force: f64,
    /// Steps a torque may stay at its limit.
    pub saturation_steps: u64,
    /// The joints' velocity limits [rad/s]; [`DIVERGENCE_RATE_FACTOR`] times them is divergence.
    pub velocity_limits: JointVector<N>,
    /// Time after a step from which the run is out of time [s]: half a step before `sim.duration`.
    pub timeout_at: f64,
}

/// A set-up scene compiled for one run: the impedance law, the controller
/// configuration and the stop rules, with the set-up they come from.
#[derive(Clone, Debug)]
pub struct RunModel<'a, const N: usize> {
    pub setup: &'a Setup<N>,
    /// The joint impedance: the only way the controller acts on the arm.
    pub impedance: JointImpedance<N>,
    /// The configuration of the scene's strategy.
    pub strategy: StrategyConfig<N>,
    pub stop: StopRules<N>,
    /// Control period [s].
    pub dt: f64,
    /// Steps the world settles at q0 before t = 0.
    pub settle_steps: usize,
    /// Steps the grasp force is averaged over ([`FORCE_WINDOW_S`]).
    pub force_window: usize,
    /// Tool orientation at q0 (section III.C, sigma_init).
    pub initial_rotation: UnitQuaternion<f64>,
}

impl<'a, const N: usize> RunModel<'a, N> {
    /// Compiles `setup` as it stands (a scene edited after set-up is compiled with its edits).
    pub fn new(setup: &'a Setup<N>) -> Self {
        let scene = &setup.scene;
        let dt = scene.sim.dt;
        RunModel {
            setup,
            impedance: JointImpedance {
                stiffness: setup.stiffness,
                damping_ratio: scene.robot.damping_ratio,
                armature: setup.armature,
                gravity: scene.sim.gravity,
                effort_limits: setup.robot.effort_limits(),
            },
            strategy: strategy_config(setup),
            stop: StopRules {
                opened_at: scene.stop.opening - OPENING_TOLERANCE,
                max_force: scene.stop.max_force,
                saturation_steps: (SATURATION_LIMIT_S / dt).ceil() as u64,
                velocity_limits: setup.robot.velocity_limits(),
                timeout_at: scene.sim.duration - 0.5 * dt,
            },
            dt,
            settle_steps: (SETTLE_TIME_S / dt).ceil() as usize,
            force_window: (FORCE_WINDOW_S / dt).round() as usize,
            initial_rotation: forward_kinematics(&setup.robot, &setup.q0).tcp.rotation,
        }
    }
}

/// The controller configuration a set-up scene describes.
fn strategy_config<const N: usize>(setup: &Setup<N>) -> StrategyConfig<N> {
    let c = &setup.scene.controller;
    StrategyConfig {
        kind: c.strategy,
        dt: setup.scene.sim.dt,
        stiffness: setup.stiffness,
        kappa: c.kappa,
        min_speed: c.min_speed,
        max_pull: PULL_BOUND * setup.scene.stop.max_force,
        orientation: c.orientation,
        orientation_gain: c.orientation_gain,
        nullspace: c.nullspace,
        nullspace_gain: c.nullspace_gain,
        estimator: c.estimator,
        initial_direction: c.direction,
        goal_offset: setup.scene.grasp.goal_offset(),
        pinv: Default::default(),
        level_pinv: LEVEL_PINV,
        joint_limits: JointLimitSettings {
            margin: c.joint_limit_margin,
            gain: JOINT_LIMIT_GAIN,
        },
        avoidance: AvoidanceSettings {
            enabled: c.collision_avoidance,
            safety_distance: c.safety_distance,
            gain: AVOIDANCE_GAIN,
        },
        blocked: BlockedSettings {
            travel: c.blocked_travel,
            pull_rise: c.blocked_pull,
            held_time: BLOCKED_HELD_TIME_S,
            lift: -setup.scene.sim.gravity * c.blocked_lift_mass,
        },
    }
}
