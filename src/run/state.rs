//! The mutable state of a run and the one function that steps it.

use nalgebra::{Isometry3, Vector3};

use super::{StepSample, perpendicular};
use crate::control::impedance::ImpedanceTorque;
use crate::control::task::TaskContext;
use crate::control::{ControlError, Controller, Measurement};
use crate::robot::{JointVector, forward_kinematics};
use crate::setup::RunModel;
use crate::sim::{MechanismState, World};

/// What the robot senses at a control instant (between two steps), with the
/// kinematics it evaluates there; and the mechanism's state then (ground truth).
#[derive(Clone, Debug)]
pub struct Sensed<const N: usize> {
    pub measured: Measurement<N>,
    pub mechanism: MechanismState,
    /// Why the state cannot be used (it is not finite): the controller does not tick on it.
    pub unusable: Option<String>,
    /// Kinematics at the measured q and the q_v commanded over the step before;
    /// `None` where they cannot be formed (a non-finite state).
    pub kinematics: Option<TaskContext<N>>,
    /// Tool pose at the measured q.
    pub tcp: Isometry3<f64>,
}

impl<const N: usize> Sensed<N> {
    /// Senses `world` with `q_v` commanded over the step that led to it.
    pub fn new(model: &RunModel<N>, world: &World<N>, q_v: &JointVector<N>) -> Self {
        let robot = &model.setup.robot;
        let measured = world.measure();
        let mechanism = world.mechanism_state();
        let unusable = non_finite_state(world, &measured, &mechanism);
        let mut kinematics =
            TaskContext::new(robot, &measured.q, q_v, &model.strategy.stiffness, &model.strategy.pinv).ok();
        let avoidance = &model.strategy.avoidance;
        if let Some(k) = kinematics.as_mut()
            && avoidance.enabled
        {
            let poses = forward_kinematics(robot, &measured.q);
            let self_collision = model.setup.scene.robot.self_collision;
            k.proximities = world.proximities(robot, &poses, avoidance.safety_distance, self_collision);
        }
        let tcp = match &kinematics {
            Some(k) => k.tcp,
            None => forward_kinematics(robot, &measured.q).tcp,
        };
        Sensed {
            measured,
            mechanism,
            unusable,
            kinematics,
            tcp,
        }
    }

    /// The estimated tool force (J(q)^T)^+ K (q_v - q), translational part; NaN
    /// where the kinematics cannot be formed (the divergence check then reports it).
    pub fn force(&self) -> Vector3<f64> {
        self.kinematics
            .as_ref()
            .map_or(Vector3::repeat(f64::NAN), TaskContext::force)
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

/// The mutable state of a run: the world, the controller, q_v, the step count,
/// and what was sensed where the next step starts. A clone is a snapshot.
#[derive(Clone)]
pub struct State<const N: usize> {
    pub world: World<N>,
    pub controller: Box<dyn Controller<N>>,
    /// q_v commanded over the last step (q0 before the first).
    pub q_v: JointVector<N>,
    /// Steps taken.
    pub steps: u64,
    /// The instant the next step starts from.
    pub sensed: Sensed<N>,
}

impl<const N: usize> State<N> {
    /// The start state: the world built at q0 with the grasp closed and settled,
    /// `controller` before its first tick.
    pub fn new(model: &RunModel<N>, controller: Box<dyn Controller<N>>) -> Self {
        let setup = model.setup;
        let mut world = World::new(setup);
        // The robot has closed the grasp and stands still: let the constraint solver's
        // warm-started impulses settle before the clock starts (without this the first
        // 20 ms show spurious grasp forces of several newtons).
        for _ in 0..model.settle_steps {
            let measured = world.measure();
            world.step(
                &model
                    .impedance
                    .torque(&setup.robot, &measured.q, &measured.qd, &setup.q0)
                    .torque,
            );
        }
        let sensed = Sensed::new(model, &world, &setup.q0);
        State {
            world,
            controller,
            q_v: setup.q0,
            steps: 0,
            sensed,
        }
    }

    /// Time at the start of the next step [s].
    pub fn time(&self, dt: f64) -> f64 {
        self.steps as f64 * dt
    }
}

/// What a step did, for the metrics and stop rules: its sample and what else they judge it by.
#[derive(Clone, Debug)]
pub struct StepReport<const N: usize> {
    pub sample: StepSample<N>,
    /// Joints whose commanded torque was held at its limit.
    pub saturated: [bool; N],
    /// Why the state the step started from could not be used: the step did not run.
    pub unusable: Option<String>,
    /// Why the controller's tick at the step's start failed, if it did.
    pub control_error: Option<ControlError>,
}

/// One control period: at its start the controller ticks on what was sensed
/// there and commands q_v over the step (a failed tick leaves q_v where it
/// left it); the impedance torques of q_v drive one physics step; at its end
/// the robot senses again and estimates the force of the step. A state that is
/// not finite ends the run before the controller or the physics see it.
pub fn step<const N: usize>(model: &RunModel<N>, state: &mut State<N>) -> StepReport<N> {
    let t = state.time(model.dt);
    let unusable = state.sensed.unusable.clone();
    let (command, control_error, start) = match unusable {
        None => {
            let control_error = tick(state);
            let start = &state.sensed.measured;
            let robot = &model.setup.robot;
            // The link poses at q that the sensing evaluated, when it could.
            let command = match &state.sensed.kinematics {
                Some(k) => model
                    .impedance
                    .torque_at(robot, &k.poses, &start.q, &start.qd, &state.q_v),
                None => model.impedance.torque(robot, &start.q, &start.qd, &state.q_v),
            };
            state.world.step(&command.torque);
            let after = Sensed::new(model, &state.world, &state.q_v);
            (command, control_error, std::mem::replace(&mut state.sensed, after))
        }
        Some(_) => {
            let idle = ImpedanceTorque {
                torque: JointVector::zeros(),
                saturated: [false; N],
                spring_damper: JointVector::repeat(f64::NAN),
            };
            (idle, None, state.sensed.clone())
        }
    };
    state.steps += 1;
    let f_meas = state.world.grasp_force();
    let f_est = match unusable {
        None => state.sensed.force(),
        Some(_) => Vector3::repeat(f64::NAN),
    };
    let f_sensed = start.kinematics.as_ref().map_or(Vector3::repeat(f64::NAN), |k| {
        (k.jacobian_t_pinv * command.spring_damper)
            .fixed_rows::<3>(0)
            .into_owned()
    });
    let virtual_tcp = match &state.sensed.kinematics {
        Some(k) => k.virtual_tcp,
        None => forward_kinematics(&model.setup.robot, &state.q_v).tcp,
    };
    let diagnostics = *state.controller.diagnostics();
    let before = start.mechanism;
    let sample = StepSample {
        step: state.steps - 1,
        t,
        q: start.measured.q,
        q_v: state.q_v,
        qd: start.measured.qd,
        tau: command.torque,
        tcp: start.tcp,
        virtual_tcp,
        f_est,
        f_meas,
        f_sensed,
        handle_moment: state.world.grasp_moment(),
        d: diagnostics.direction,
        tangent: before.tangent,
        mech_pos: before.position,
        mech_vel: before.velocity,
        f_perp_est: perpendicular(&f_est, &before.tangent),
        f_perp_meas: perpendicular(&f_meas, &before.tangent),
        f_perp_sensed: perpendicular(&f_sensed, &before.tangent),
        diagnostics,
        contacts: *state.world.contacts(),
    };
    StepReport {
        sample,
        saturated: command.saturated,
        unusable,
        control_error,
    }
}

/// The controller's tick on what was sensed at the step's start, with the
/// kinematics evaluated there.
fn tick<const N: usize>(state: &mut State<N>) -> Option<ControlError> {
    let sensed = &state.sensed;
    let controller = state.controller.as_mut();
    match &sensed.kinematics {
        Some(kinematics) => controller.tick_with(&sensed.measured, kinematics, &mut state.q_v),
        None => controller.tick(&sensed.measured, &mut state.q_v),
    }
    .err()
}
