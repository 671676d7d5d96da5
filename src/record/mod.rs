//! Rerun recordings of runs (`mechlab run --record FILE.rrd`; docs/commands.md, "Recordings").
//!
//! The 3D scene lives under `/world` and is logged at a decimated rate; of the
//! time series under `/plots` the two f_perp series get one sample per control
//! step, the others one per 3D frame; events go to the text
//! log `/events`, and the outcome stands as a label in the 3D view at the end.
//! A blueprint stored in the file lays out the 3D view beside the plots, which
//! show the whole run, with the time cursor at the end. Timelines: `sim_time` (simulated
//! seconds) and the `step` sequence. The recorder only reads the run.

mod contacts;
mod ending;
mod layout;
mod plots;
mod scene;

use std::io::BufWriter;
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use rerun::components::TextLogLevel;
use rerun::external::re_build_info::CrateVersion;
use rerun::external::re_log_encoding::{EncodeError, Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, MemorySinkStorage, SinkFlushError};
use rerun::{
    Color, EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamError, Rgba32, TextLog, TimeColumn,
};

use crate::files::StagedFile;
use crate::robot::RobotModel;
use crate::run::{Event, Observer, StepSample, Summary};
use crate::scene::{MechanismKind, strategy_name};
use crate::setup::Setup;
use crate::sim::World;
use crate::sim::shapes::ArmShapes;
use plots::{Cadence, PlotBuffer};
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
    Stream(#[from] RecordingStreamError),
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

/// A recording file being written, shared by the stream's sink and the recorder.
struct RrdFile {
    /// `None` once finished.
    encoder: Option<Encoder<BufWriter<StagedFile>>>,
    /// The first write error, its kind kept (a closed pipe stays `BrokenPipe`);
    /// what comes after it is dropped.
    error: Option<(std::io::ErrorKind, String)>,
}

/// An encoder's error as the kind and text of an I/O error.
fn write_failure(error: &EncodeError) -> (std::io::ErrorKind, String) {
    let kind = match error {
        EncodeError::Write(e) => e.kind(),
        _ => std::io::ErrorKind::Other,
    };
    (kind, error.to_string())
}

fn io_failure((kind, message): &(std::io::ErrorKind, String)) -> std::io::Error {
    std::io::Error::new(*kind, message.clone())
}

fn lock(file: &Mutex<RrdFile>) -> MutexGuard<'_, RrdFile> {
    file.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The stream's sink: encodes every message into the staged file and keeps the
/// first write error (Rerun's own file sink only logs it).
struct RrdSink(Arc<Mutex<RrdFile>>);

impl LogSink for RrdSink {
    fn send(&self, message: LogMsg) {
        let mut guard = lock(&self.0);
        let file = &mut *guard;
        if let (None, Some(encoder)) = (&file.error, file.encoder.as_mut())
            && let Err(e) = encoder.append(&message)
        {
            file.error = Some(write_failure(&e));
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut guard = lock(&self.0);
        let file = &mut *guard;
        if let (None, Some(encoder)) = (&file.error, file.encoder.as_mut())
            && let Err(e) = encoder.flush_blocking()
        {
            file.error = Some(write_failure(&e));
        }
        match &file.error {
            Some((_, message)) => Err(SinkFlushError::failed(message.clone())),
            None => Ok(()),
        }
    }
}

/// Ends the file with Rerun's footer and moves it into place, or gives its write error.
fn finish_file(file: &Mutex<RrdFile>) -> std::io::Result<()> {
    let mut file = lock(file);
    if let Some(error) = &file.error {
        return Err(io_failure(error));
    }
    let mut encoder = file
        .encoder
        .take()
        .ok_or_else(|| std::io::Error::other("the recording is already finished"))?;
    encoder.finish().map_err(|e| io_failure(&write_failure(&e)))?;
    let buffered = encoder.into_inner().map_err(io_error)?;
    buffered.into_inner().map_err(|e| e.into_error())?.commit()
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
    /// The file written, `None` for a recording in memory.
    file: Option<Arc<Mutex<RrdFile>>>,
    robot: Arc<RobotModel<N>>,
    dt: f64,
    /// The 3D state is logged every this many steps.
    frame_every: u64,
    /// The entities the frames move.
    moving: Vec<EntityPath>,
    /// The series plotted at every step.
    plots: PlotBuffer,
    /// The series plotted with the 3D state.
    frame_plots: PlotBuffer,
    frames: FrameBuffer,
    handle_path: HandlePath,
    /// Whether the last 3D frame drew contacts.
    contacts_shown: bool,
    /// The newest 3D state not yet logged, with its step count and sample (none at the start).
    pending: Option<(u64, Frame, Option<StepSample<N>>)>,
    /// Whether the mechanism turns (its opening is shown in degrees).
    revolute: bool,
}

/// 3D frames buffered before they are sent.
const FRAME_BATCH: usize = 128;

impl<const N: usize> Recorder<N> {
    /// A recording of `setup`'s run into the file `path`, the 3D state at `rate_hz`.
    /// It is written under a temporary name and moved into place by [`Observer::finish`].
    pub fn create(path: &Path, setup: &Setup<N>, rate_hz: f64) -> Result<Self, RecordError> {
        let builder = builder(setup, rate_hz)?;
        let staged = StagedFile::create(path).map_err(RecordError::Create)?;
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            BufWriter::new(staged),
        )
        .map_err(|e| RecordError::Create(io_error(e)))?;
        let file = Arc::new(Mutex::new(RrdFile {
            encoder: Some(encoder),
            error: None,
        }));
        let stream = builder.buffered()?;
        stream.set_sink(Box::new(RrdSink(file.clone())));
        layout::send(&stream, &setup.robot)?;
        let mut recorder = Recorder::new(stream, setup, rate_hz);
        recorder.file = Some(file);
        Ok(recorder)
    }

    /// A recording kept in memory (for tests): the messages are in the returned storage.
    pub fn memory(setup: &Setup<N>, rate_hz: f64) -> Result<(Self, MemorySinkStorage), RecordError> {
        let (stream, storage) = builder(setup, rate_hz)?.memory()?;
        layout::send(&stream, &setup.robot)?;
        Ok((Recorder::new(stream, setup, rate_hz), storage))
    }

    fn new(stream: RecordingStream, setup: &Setup<N>, rate_hz: f64) -> Self {
        stream.set_log_time_enabled(false);
        let dt = setup.scene.sim.dt;
        Recorder {
            stream: Some(stream),
            file: None,
            robot: setup.robot.clone(),
            dt,
            frame_every: ((1.0 / (rate_hz * dt)).round() as u64).max(1),
            moving: scene::moving_entities(&setup.robot),
            plots: PlotBuffer::new(Cadence::EveryStep),
            frame_plots: PlotBuffer::new(Cadence::WithFrames),
            frames: FrameBuffer::default(),
            handle_path: HandlePath::default(),
            contacts_shown: false,
            pending: None,
            revolute: matches!(setup.scene.mechanism.kind, MechanismKind::Revolute { .. }),
        }
    }

    /// The file's first write error, if one is known now (not waiting for the sink).
    fn write_error(&self) -> std::io::Result<()> {
        match self.file.as_ref().and_then(|file| file.try_lock().ok()) {
            Some(file) => file.error.as_ref().map_or(Ok(()), |e| Err(io_failure(e))),
            None => Ok(()),
        }
    }

    /// Records the pending 3D state, if any, at its time; sends a full batch of frames.
    fn record_pending_frame(&mut self) -> std::io::Result<()> {
        self.write_error()?;
        let Some((steps, frame, sample)) = self.pending.take() else {
            return Ok(());
        };
        let stream = open(&self.stream)?;
        if let Some(sample) = sample {
            self.frame_plots.push(stream, &sample).map_err(io_error)?;
        }
        let t = steps as f64 * self.dt;
        self.frames.push(t, steps, &frame);
        if self.frames.len() >= FRAME_BATCH {
            self.frames.send(stream, &self.moving).map_err(io_error)?;
        }
        set_time(stream, t, steps);
        contacts::log_frame(stream, &frame.contacts, &mut self.contacts_shown).map_err(io_error)?;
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

/// Checks a 3D frame rate [Hz].
pub fn check_rate(rate_hz: f64) -> Result<(), RecordError> {
    if rate_hz.is_finite() && rate_hz > 0.0 {
        Ok(())
    } else {
        Err(RecordError::Rate(rate_hz))
    }
}

/// The stream's settings: application `mechlab`, the recording named after the scene.
fn builder<const N: usize>(setup: &Setup<N>, rate_hz: f64) -> Result<RecordingStreamBuilder, RecordError> {
    check_rate(rate_hz)?;
    let scene = &setup.scene;
    Ok(RecordingStreamBuilder::new("mechlab")
        .enabled(true)
        .recording_name(format!("{} ({})", scene.name, strategy_name(scene.controller.strategy))))
}

impl<const N: usize> Observer<N> for Recorder<N> {
    fn start(&mut self, setup: &Setup<N>, world: &World<N>) -> std::io::Result<()> {
        let stream = open(&self.stream)?;
        let collision = ArmShapes::new(&setup.robot).map_err(io_error)?;
        scene::log_static(stream, &setup.robot, &collision, &setup.scene.mechanism, world).map_err(io_error)?;
        contacts::log_environment(stream, &setup.scene).map_err(io_error)?;
        self.handle_path.extend(world.mechanism_state().handle);
        self.pending = Some((0, Frame::capture(world, &self.robot, None), None));
        self.record_pending_frame()
    }

    fn step(&mut self, sample: &StepSample<N>, world: &World<N>) -> std::io::Result<()> {
        self.plots.push(open(&self.stream)?, sample).map_err(io_error)?;
        self.handle_path.extend(world.mechanism_state().handle);
        let steps = sample.step + 1;
        self.pending = Some((steps, Frame::capture(world, &self.robot, Some(sample)), Some(*sample)));
        if steps.is_multiple_of(self.frame_every) {
            self.record_pending_frame()?;
        }
        Ok(())
    }

    fn event(&mut self, t: f64, event: &Event) -> std::io::Result<()> {
        let level = match event {
            Event::StartPose | Event::LatchReleased { .. } | Event::Opened { .. } => TextLogLevel::INFO,
            Event::Timeout { .. } => TextLogLevel::WARN,
            Event::Aborted(_) | Event::Diverged(_) => TextLogLevel::ERROR,
        };
        let stream = open(&self.stream)?;
        set_time(stream, t, (t / self.dt).round() as u64);
        stream
            .log(EVENTS, &TextLog::new(event.to_string()).with_level(level))
            .map_err(io_error)
    }

    /// Sends what is buffered and closes the recording; the file is then complete
    /// and in place.
    fn finish(&mut self, summary: &Summary) -> std::io::Result<()> {
        self.record_pending_frame()?;
        let stream = open(&self.stream)?;
        if let Some(handle) = self.handle_path.last() {
            ending::log_outcome(stream, summary, self.revolute, handle).map_err(io_error)?;
        }
        self.frames.send(stream, &self.moving).map_err(io_error)?;
        self.plots.send(stream).map_err(io_error)?;
        self.frame_plots.send(stream).map_err(io_error)?;
        let flushed = stream.flush_blocking().map_err(io_error);
        // Dropping the stream joins its sending thread: every message is in the file.
        self.stream = None;
        match &self.file {
            // The file's own write error, of its kind, comes first.
            Some(file) => finish_file(file).and(flushed),
            None => flushed,
        }
    }
}
