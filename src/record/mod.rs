//! Rerun recordings of runs (`mechlab run --record FILE.rrd`, interface.md section 3).
//!
//! The 3D scene lives under `/world` and is logged at a decimated rate; the time
//! series under `/plots` get one sample per control step; events go to the text
//! log `/events`. A blueprint stored in the file lays out the 3D view beside the
//! plots with the time cursor at the end. Timelines: `sim_time` (simulated
//! seconds) and the `step` sequence. The recorder only reads the run.

mod plots;
mod scene;

use std::path::Path;
use std::sync::Arc;

use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, Horizontal, SelectionPanel, Spatial3DView, Tabs, TextLogView, TimePanel, TimeSeriesView,
    Vertical,
};
use rerun::components::TextLogLevel;
use rerun::sink::{FileSinkError, MemorySinkStorage};
use rerun::{
    Color, EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamError, Rgba32, TextLog, TimeColumn,
};

use crate::robot::RobotModel;
use crate::run::{Event, Observer, StepSample, Summary};
use crate::scene::strategy_name;
use crate::setup::Setup;
use crate::sim::World;
use crate::sim::shapes::ArmShapes;
use plots::PlotBuffer;
use scene::{Frame, FrameBuffer, HandlePath};

/// The timeline of simulated time [s].
pub const SIM_TIME: &str = "sim_time";
/// The timeline of control steps.
pub const STEP: &str = "step";
/// Default rate of the 3D state [Hz].
pub const DEFAULT_RATE_HZ: f64 = 30.0;
/// The text log of run events.
pub const EVENTS: &str = "/events";

/// An opaque colour.
const fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color(Rgba32::from_rgb(r, g, b))
}

/// Colours shared by the arrows and the plots of the two forces.
const ESTIMATED_COLOR: Color = rgb(30, 144, 255);
const MEASURED_COLOR: Color = rgb(230, 50, 50);

/// Why a recording cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("must be a positive, finite number of 3D frames per second, got {0}")]
    Rate(f64),
    #[error("cannot create: {0}")]
    Create(std::io::Error),
    #[error(transparent)]
    Stream(RecordingStreamError),
}

impl RecordError {
    /// The command-line flag the error belongs to.
    pub fn flag(&self) -> &'static str {
        match self {
            RecordError::Rate(_) => "--record-rate",
            RecordError::Create(_) | RecordError::Stream(_) => "--record",
        }
    }
}

impl From<RecordingStreamError> for RecordError {
    fn from(error: RecordingStreamError) -> Self {
        match error {
            RecordingStreamError::FileSink(FileSinkError::CreateFile { source, .. }) => RecordError::Create(source),
            other => RecordError::Stream(other),
        }
    }
}

/// The `sim_time` and `step` of buffered rows.
#[derive(Default)]
struct TimeIndex {
    times: Vec<f64>,
    steps: Vec<i64>,
}

impl TimeIndex {
    fn push(&mut self, t: f64, step: u64) {
        self.times.push(t);
        self.steps.push(step as i64);
    }

    fn len(&self) -> usize {
        self.times.len()
    }

    fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The rows' two time columns; empties the index.
    fn take_columns(&mut self) -> [TimeColumn; 2] {
        [
            TimeColumn::new_duration_secs(SIM_TIME, self.times.drain(..)),
            TimeColumn::new_sequence(STEP, self.steps.drain(..)),
        ]
    }
}

fn io_error(error: impl std::error::Error + Send + Sync + 'static) -> std::io::Error {
    std::io::Error::other(error)
}

/// Writes a run to a Rerun recording as it goes (an [`Observer`]).
pub struct Recorder<const N: usize> {
    /// `None` once finished.
    stream: Option<RecordingStream>,
    robot: Arc<RobotModel<N>>,
    dt: f64,
    /// The 3D state is logged every this many steps.
    frame_every: u64,
    /// The entities the frames move.
    moving: Vec<EntityPath>,
    plots: PlotBuffer,
    frames: FrameBuffer,
    handle_path: HandlePath,
    /// The newest 3D state not yet logged, with its step count.
    pending: Option<(u64, Frame)>,
}

/// 3D frames buffered before they are sent.
const FRAME_BATCH: usize = 128;

impl<const N: usize> Recorder<N> {
    /// A recording of `setup`'s run into the file `path`, the 3D state at `rate_hz`.
    pub fn create(path: &Path, setup: &Setup<N>, rate_hz: f64) -> Result<Self, RecordError> {
        let stream = builder(setup, rate_hz)?.save(path)?;
        Ok(Recorder::new(stream, setup, rate_hz))
    }

    /// A recording kept in memory (for tests): the messages are in the returned storage.
    pub fn memory(setup: &Setup<N>, rate_hz: f64) -> Result<(Self, MemorySinkStorage), RecordError> {
        let (stream, storage) = builder(setup, rate_hz)?.memory()?;
        Ok((Recorder::new(stream, setup, rate_hz), storage))
    }

    fn new(stream: RecordingStream, setup: &Setup<N>, rate_hz: f64) -> Self {
        stream.set_log_time_enabled(false);
        let dt = setup.scene.sim.dt;
        Recorder {
            stream: Some(stream),
            robot: setup.robot.clone(),
            dt,
            frame_every: ((1.0 / (rate_hz * dt)).round() as u64).max(1),
            moving: scene::moving_entities(&setup.robot),
            plots: PlotBuffer::default(),
            frames: FrameBuffer::default(),
            handle_path: HandlePath::default(),
            pending: None,
        }
    }

    /// Records the pending 3D state, if any, at its time; sends a full batch of frames.
    fn record_pending_frame(&mut self) -> std::io::Result<()> {
        let Some((steps, frame)) = self.pending.take() else {
            return Ok(());
        };
        let stream = open(&self.stream)?;
        let t = steps as f64 * self.dt;
        self.frames.push(t, steps, &frame);
        if self.frames.len() >= FRAME_BATCH {
            self.frames.send(stream, &self.moving).map_err(io_error)?;
        }
        set_time(stream, t, steps);
        self.handle_path.log(stream).map_err(io_error)
    }
}

/// The stream of a recording not yet finished.
fn open(stream: &Option<RecordingStream>) -> std::io::Result<&RecordingStream> {
    stream
        .as_ref()
        .ok_or_else(|| std::io::Error::other("the recording is already finished"))
}

/// Sets the stream's clock to time `t` after `steps` control steps.
fn set_time(stream: &RecordingStream, t: f64, steps: u64) {
    stream.set_duration_secs(SIM_TIME, t);
    stream.set_time_sequence(STEP, steps as i64);
}

/// The stream's settings: application `mechlab`, the recording named after the scene, the blueprint.
/// Checks a 3D frame rate [Hz].
pub fn check_rate(rate_hz: f64) -> Result<(), RecordError> {
    if rate_hz.is_finite() && rate_hz > 0.0 {
        Ok(())
    } else {
        Err(RecordError::Rate(rate_hz))
    }
}

fn builder<const N: usize>(setup: &Setup<N>, rate_hz: f64) -> Result<RecordingStreamBuilder, RecordError> {
    check_rate(rate_hz)?;
    let scene = &setup.scene;
    Ok(RecordingStreamBuilder::new("mechlab")
        .enabled(true)
        .recording_name(format!("{} ({})", scene.name, strategy_name(scene.controller.strategy)))
        .with_blueprint(blueprint(&setup.robot)))
}

/// The layout: the 3D views (the arm as it looks, and its collision shapes) and
/// the events on the left, the plots on the right, time at the end.
fn blueprint<const N: usize>(robot: &RobotModel<N>) -> Blueprint {
    let plot = |name: &str, origin: &str| TimeSeriesView::new(name).with_origin(origin).into();
    let (visuals, collisions) = scene::shape_entities(robot);
    let world_without = |hidden: &[rerun::EntityPath]| {
        let rules = hidden.iter().map(|path| format!("- {path}"));
        std::iter::once("+ /world/**".to_string())
            .chain(rules)
            .collect::<Vec<_>>()
    };
    let views = Tabs::new([
        Spatial3DView::new("arm and mechanism")
            .with_origin("/world")
            .with_contents(world_without(&collisions))
            .into(),
        Spatial3DView::new("collision shapes")
            .with_origin("/world")
            .with_contents(world_without(&visuals))
            .into(),
    ]);
    let left = Vertical::new([views.into(), TextLogView::new("events").with_origin(EVENTS).into()])
        .with_row_shares([5.0, 1.0]);
    let joints = Tabs::new([
        plot("q [rad]", "/plots/q"),
        plot("q_v [rad]", "/plots/q_v"),
        plot("commanded torque [N m]", "/plots/tau"),
        plot("task error per priority level", "/plots/task_error"),
    ]);
    let right = Vertical::new([
        plot("f_perp: force across the true tangent [N]", "/plots/f_perp"),
        plot("force along d [N]", "/plots/f_along_d"),
        plot("opening [m or rad]", "/plots/opening"),
        joints.into(),
    ]);
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([3.0, 2.0]))
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(SIM_TIME)
                .with_play_state(PlayState::Following),
        )
}

impl<const N: usize> Observer<N> for Recorder<N> {
    fn start(&mut self, setup: &Setup<N>, world: &World<N>) -> std::io::Result<()> {
        let stream = open(&self.stream)?;
        let collision = ArmShapes::new(&setup.robot).map_err(io_error)?;
        scene::log_static(stream, &setup.robot, &collision, &setup.scene.mechanism, world).map_err(io_error)?;
        self.handle_path.extend(world.mechanism_state().handle);
        self.pending = Some((0, Frame::capture(world, &self.robot, None)));
        self.record_pending_frame()
    }

    fn step(&mut self, sample: &StepSample<N>, world: &World<N>) -> std::io::Result<()> {
        self.plots.push(open(&self.stream)?, sample).map_err(io_error)?;
        self.handle_path.extend(world.mechanism_state().handle);
        let steps = sample.step + 1;
        self.pending = Some((steps, Frame::capture(world, &self.robot, Some(sample))));
        if steps.is_multiple_of(self.frame_every) {
            self.record_pending_frame()?;
        }
        Ok(())
    }

    fn event(&mut self, t: f64, event: &Event) -> std::io::Result<()> {
        let level = match event {
            Event::StartPose | Event::LatchReleased { .. } | Event::Opened { .. } => TextLogLevel::INFO,
            Event::Timeout => TextLogLevel::WARN,
            Event::Aborted(_) | Event::Diverged(_) => TextLogLevel::ERROR,
        };
        let stream = open(&self.stream)?;
        set_time(stream, t, (t / self.dt).round() as u64);
        stream
            .log(EVENTS, &TextLog::new(event.to_string()).with_level(level))
            .map_err(io_error)
    }

    /// Sends what is buffered and closes the recording, so the file is complete.
    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        self.record_pending_frame()?;
        let stream = open(&self.stream)?;
        self.frames.send(stream, &self.moving).map_err(io_error)?;
        self.plots.send(stream).map_err(io_error)?;
        stream.flush_blocking().map_err(io_error)?;
        self.stream = None;
        Ok(())
    }
}
