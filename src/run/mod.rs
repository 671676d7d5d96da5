//! A run as model, state and step: the set-up scene compiled once
//! ([`RunModel`]), the mutable [`State`] (world, controller, q_v), the one
//! function that steps it ([`step`]), and the metrics and stop rules that judge
//! every step and make up the [`Summary`].

pub mod columns;
mod metrics;
mod observer;
mod sample;
mod state;
mod stop;
mod summary;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

pub use columns::Column;
pub use metrics::orientation_error;
pub use observer::{NoObserver, Observer, Observers};
pub use sample::{StepSample, perpendicular};
pub use state::{Sensed, State, StepReport, step};
pub use summary::{End, Event, Outcome, Summary};

use metrics::{
    ContactForce, FinalProgress, GraspForce, HandleMoment, LatchRelease, OrientationAccuracy, PerpendicularForce,
    Saturation,
};
use stop::{Judged, rules};

use crate::control::Controller;
use crate::control::strategy::build_controller;
use crate::robot::JointVector;
use crate::setup::{RunModel, Setup};
use crate::sim::World;
use crate::sim::contacts::{ArmContact, Owner};

/// The metrics of a run and the state of its stop rules, fed every step.
#[derive(Clone, Debug)]
pub struct Monitors<const N: usize> {
    perpendicular: PerpendicularForce,
    orientation: OrientationAccuracy,
    grasp: GraspForce,
    moment: HandleMoment,
    contact: ContactForce,
    saturation: Saturation<N>,
    latch: LatchRelease,
    progress: FinalProgress,
}

impl<const N: usize> Monitors<N> {
    pub fn new(model: &RunModel<N>) -> Self {
        let scene = &model.setup.scene;
        Monitors {
            perpendicular: PerpendicularForce::default(),
            orientation: OrientationAccuracy::new(
                scene.controller.orientation,
                model.initial_rotation,
                model.strategy.goal_offset,
            ),
            grasp: GraspForce::new(model.force_window),
            moment: HandleMoment::new(model.force_window),
            contact: ContactForce::new(model.force_window),
            saturation: Saturation::default(),
            latch: LatchRelease::new(scene.mechanism.latch.map(|l| l.engage)),
            progress: FinalProgress::default(),
        }
    }

    /// Feeds a step that left `state`: the event it is worth telling, and the end
    /// of the run if the stop rules end it here.
    pub fn observe(
        &mut self,
        model: &RunModel<N>,
        report: &StepReport<N>,
        state: &State<N>,
    ) -> (Option<Event>, Option<End>) {
        let sample = &report.sample;
        self.perpendicular.observe(sample);
        self.orientation.observe(sample);
        self.grasp.observe(sample);
        self.progress.observe(sample);
        self.moment.observe(sample);
        self.contact.observe(sample);
        self.saturation.observe(&report.saturated);
        let event = self.latch.observe(state.sensed.mechanism.position);
        let judged = Judged {
            model,
            report,
            after: &state.sensed,
            grasp_force: self.grasp.current(),
            contact_force: self.contact.current(),
            saturation: &self.saturation,
            progress: self.progress.at_end(),
            t: state.time(model.dt),
        };
        (event, rules().iter().find_map(|rule| rule.check(&judged)))
    }

    /// The summary of a run that ended in `state`.
    pub fn summary(
        &self,
        model: &RunModel<N>,
        state: &State<N>,
        (outcome, abort_reason): (Outcome, Option<String>),
        wall: f64,
    ) -> Summary {
        let scene = &model.setup.scene;
        let steps = state.steps.max(1) as f64;
        let sim_time = state.time(model.dt);
        let (rms_est, rms_meas) = self.perpendicular.rms(steps);
        let (final_speed, final_pull) = self.progress.at_end();
        let orientation = self.orientation.rms(steps);
        Summary {
            scene: scene.name.clone(),
            strategy: scene.controller.strategy,
            outcome,
            abort_reason,
            opening: state.world.mechanism_state().position,
            time_to_open: (outcome == Outcome::Opened).then_some(sim_time),
            sim_time,
            steps: state.steps,
            rms_f_perp_estimated: rms_est,
            rms_f_perp_measured: rms_meas,
            peak_force_measured: self.grasp.peak(),
            wall_time_s: wall,
            rms_orientation_error: orientation.map(|o| o.0),
            rms_f_perp_sensed: self.perpendicular.rms_sensed(steps),
            rms_handle_moment: self.moment.rms(steps),
            peak_handle_moment: self.moment.peak(),
            rms_orientation_error_virtual: orientation.map(|o| o.1),
            start: model.setup.start.name(),
            final_speed,
            final_pull,
            peak_contact_force: self.contact.peak(),
            rms_contact_force: self.contact.rms(steps),
            first_contact_time: self.contact.first().map(|(t, _)| t),
            first_contact: self.contact.first().map(|(_, c)| contact_pair(model.setup, &c)),
            q0: model.setup.q0.iter().copied().collect(),
        }
    }
}

/// `"<link> / <object>"`: the arm link of `contact` and what it touches.
pub fn contact_pair<const N: usize>(setup: &Setup<N>, contact: &ArmContact) -> String {
    let links = setup.robot.links();
    let other = match contact.other {
        Owner::Link(j) => &links[j].name,
        Owner::Object(k) => &setup.obstacle_names[k],
    };
    format!("{} / {other}", links[contact.link].name)
}

/// What [`Run::advance`] tells of a step.
#[derive(Clone, Debug)]
pub struct Stepped<const N: usize> {
    pub sample: StepSample<N>,
    /// An event of the step that does not end the run (the latch's release).
    pub event: Option<Event>,
    /// The end of the run, if it ends with this step.
    pub end: Option<End>,
}

/// A copy of a run's state and monitors, to go on from later.
#[derive(Clone)]
pub struct Snapshot<const N: usize> {
    state: State<N>,
    monitors: Monitors<N>,
}

/// A run in progress: its model, its state and the monitors that judge its steps.
pub struct Run<'a, const N: usize> {
    model: RunModel<'a, N>,
    state: State<N>,
    monitors: Monitors<N>,
    /// The controller before its first tick, for [`Run::reset`].
    fresh_controller: Box<dyn Controller<N>>,
}

impl<'a, const N: usize> Run<'a, N> {
    /// A run of the scene's own strategy.
    pub fn new(setup: &'a Setup<N>) -> Self {
        let model = RunModel::new(setup);
        let controller = build_controller(model.strategy.clone(), setup.robot.clone(), &setup.q0);
        Run::from_model(model, controller)
    }

    /// A run in which `controller` moves q_v instead of the scene's strategy.
    pub fn with_controller(setup: &'a Setup<N>, controller: Box<dyn Controller<N>>) -> Self {
        Run::from_model(RunModel::new(setup), controller)
    }

    fn from_model(model: RunModel<'a, N>, controller: Box<dyn Controller<N>>) -> Self {
        Run {
            state: State::new(&model, controller.clone()),
            monitors: Monitors::new(&model),
            fresh_controller: controller,
            model,
        }
    }

    pub fn model(&self) -> &RunModel<'a, N> {
        &self.model
    }

    pub fn state(&self) -> &State<N> {
        &self.state
    }

    pub fn world(&self) -> &World<N> {
        &self.state.world
    }

    pub fn world_mut(&mut self) -> &mut World<N> {
        &mut self.state.world
    }

    /// The virtual configuration q_v commanded over the last step (q0 before the first).
    pub fn q_v(&self) -> &JointVector<N> {
        &self.state.q_v
    }

    /// Sets the q_v the next steps command until set again; only a run whose
    /// strategy is `external` keeps it (the others move q_v on from there).
    pub fn set_q_v(&mut self, q_v: JointVector<N>) {
        self.state.q_v = q_v;
    }

    /// One control step, judged.
    pub fn advance(&mut self) -> Stepped<N> {
        let report = step(&self.model, &mut self.state);
        let (event, end) = self.monitors.observe(&self.model, &report, &self.state);
        Stepped {
            sample: report.sample,
            event,
            end,
        }
    }

    /// Back to the start state, as a new run begins.
    pub fn reset(&mut self) {
        self.state = State::new(&self.model, self.fresh_controller.clone());
        self.monitors = Monitors::new(&self.model);
    }

    /// A copy of where the run is now.
    pub fn snapshot(&self) -> Snapshot<N> {
        Snapshot {
            state: self.state.clone(),
            monitors: self.monitors.clone(),
        }
    }

    /// Goes on from `snapshot` (of this run) instead.
    pub fn restore(&mut self, snapshot: &Snapshot<N>) {
        self.state = snapshot.state.clone();
        self.monitors = snapshot.monitors.clone();
    }

    /// The summary after the steps so far.
    pub fn summary(&self, outcome: Outcome, abort_reason: Option<String>, wall: f64) -> Summary {
        self.monitors
            .summary(&self.model, &self.state, (outcome, abort_reason), wall)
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
    let dt = run.model.dt;
    let (outcome, reason) = loop {
        if interrupt.is_some_and(|flag| flag.load(Ordering::Relaxed)) {
            let reason = "interrupted by the user".to_string();
            observer.event(run.state.time(dt), &Event::Aborted(reason.clone()))?;
            break (Outcome::Aborted, Some(reason));
        }
        let stepped = run.advance();
        observer.step(&stepped.sample, run.world())?;
        let t = run.state.time(dt);
        if let Some(event) = &stepped.event {
            observer.event(t, event)?;
        }
        if let Some((outcome, event)) = stepped.end {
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
