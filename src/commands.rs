//! What the `mechlab` subcommands do; `main.rs` only parses arguments.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::InputError;
use crate::exit::{Exit, emit, report_input_error, report_output_error};
use crate::files::{NamedPath, check_outputs};
use crate::interrupt::interrupt_flag;
use crate::record::{DEFAULT_RATE_HZ, Recorder, check_rate};
use crate::robot::{PackagePath, mesh_files, resolve, shape_files};
use crate::run::columns::{MAX_SIGNIFICANT, Precision};
use crate::run::{Event, Observer, Observers, Outcome, StepSample, Summary, run};
use crate::scene::{MechanismKind, Override, Scene, UrdfSource, strategy_name};
use crate::setup::{AnySetup, Setup};
use crate::sim::World;
use crate::trace::{TraceFormat, TraceWriter};
use crate::with_setup;

/// Parses `--set KEY=VALUE` arguments; a malformed one names the scene file.
pub fn parse_overrides(scene: &Path, sets: &[String]) -> Result<Vec<Override>, InputError> {
    sets.iter()
        .map(|s| {
            Override::parse(s).map_err(|reason| {
                let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k);
                InputError::new(scene, key, format!("--set: {reason}"))
            })
        })
        .collect()
}

/// Loads, overrides and fully validates a scene (URDF and start pose included); what
/// the robot's loader changed is said on stderr.
pub fn prepare(scene: &Path, overrides: &[Override]) -> Result<AnySetup, InputError> {
    let setup = AnySetup::new(Scene::load(scene, overrides)?)?;
    warn(scene, &setup);
    Ok(setup)
}

/// Says on stderr what the robot's loader changed to make its description usable.
pub fn warn(scene: &Path, setup: &AnySetup) {
    for warning in setup.warnings() {
        eprintln!("warning: {}: robot.urdf: {warning}", scene.display());
    }
    if let (_, Some(note)) = setup.start() {
        eprintln!("note: {}: robot.initial_q: {note}", scene.display());
    }
}

/// The files a run of `setup` reads, which no output may overwrite.
pub fn input_files<const N: usize>(setup: &Setup<N>) -> Vec<(PathBuf, &'static str)> {
    let scene = &setup.scene;
    let mut inputs = vec![(scene.path.clone(), "the scene")];
    let urdf = match &scene.robot.urdf {
        UrdfSource::File(urdf) => Some(urdf.clone()),
        UrdfSource::Package(uri) => resolve(
            uri,
            &scene.path,
            &PackagePath::from_environment(&scene.robot.package_path),
        )
        .ok(),
        UrdfSource::Bundled => None,
    };
    inputs.extend(urdf.map(|urdf| (urdf, "robot.urdf")));
    inputs.extend(
        mesh_files(&setup.robot)
            .into_iter()
            .map(|mesh| (mesh, "a mesh of robot.urdf")),
    );
    let mechanism = &scene.mechanism;
    inputs.extend(mechanism.urdf.iter().map(|urdf| (urdf.clone(), "mechanism.urdf")));
    inputs.extend(
        shape_files(mechanism.links.iter().flat_map(|link| &link.visuals))
            .into_iter()
            .map(|mesh| (mesh, "a mesh of mechanism.urdf")),
    );
    inputs
}

/// One output of `run` (trace or recording) as an observer. A write error stops
/// the run and is kept to be reported with the output's path and flag; a reader
/// that closed its pipe (`--trace /dev/stdout | head`) ends the output quietly.
struct Output<'a, const N: usize> {
    observer: Box<dyn Observer<N> + 'a>,
    path: &'a Path,
    flag: &'static str,
    /// The reader went away: nothing more is written.
    closed: bool,
    failure: Option<String>,
}

impl<'a, const N: usize> Output<'a, N> {
    fn new(observer: impl Observer<N> + 'a, path: &'a Path, flag: &'static str) -> Self {
        Output {
            observer: Box::new(observer),
            path,
            flag,
            closed: false,
            failure: None,
        }
    }

    fn forward(&mut self, write: impl FnOnce(&mut dyn Observer<N>) -> std::io::Result<()>) -> std::io::Result<()> {
        if self.closed {
            return Ok(());
        }
        match write(self.observer.as_mut()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            Err(e) => {
                self.failure = Some(e.to_string());
                Err(e)
            }
            Ok(()) => Ok(()),
        }
    }

    /// The output's write error in the contract's format.
    fn error(&self) -> Option<InputError> {
        let reason = self.failure.as_ref()?;
        Some(InputError::new(self.path, self.flag, format!("cannot write: {reason}")))
    }
}

impl<const N: usize> Observer<N> for Output<'_, N> {
    fn start(&mut self, setup: &Setup<N>, world: &World<N>) -> std::io::Result<()> {
        self.forward(|o| o.start(setup, world))
    }
    fn step(&mut self, sample: &StepSample<N>, world: &World<N>) -> std::io::Result<()> {
        self.forward(|o| o.step(sample, world))
    }
    fn event(&mut self, t: f64, event: &Event) -> std::io::Result<()> {
        self.forward(|o| o.event(t, event))
    }
    fn finish(&mut self, summary: &Summary) -> std::io::Result<()> {
        self.forward(|o| o.finish(summary))
    }
}

/// Options of `mechlab run`.
#[derive(Clone, Debug, Default)]
pub struct RunArgs {
    pub scene: PathBuf,
    pub sets: Vec<String>,
    pub trace: Option<PathBuf>,
    /// `--trace-every N`: a trace row every N steps (and the last), as given.
    pub trace_every: Option<String>,
    /// `--trace-precision DIGITS`: significant digits of the trace's numbers, as given.
    pub trace_precision: Option<String>,
    /// `--record FILE.rrd`: a Rerun recording of the run.
    pub record: Option<PathBuf>,
    /// `--record-rate HZ`: rate of the recording's 3D state (default [`DEFAULT_RATE_HZ`]).
    pub record_rate: Option<f64>,
    pub json: bool,
}

/// Shows simulated time on stderr when it is a terminal.
struct Progress {
    bar: indicatif::ProgressBar,
    every: u64,
}

impl Progress {
    fn new<const N: usize>(setup: &Setup<N>) -> Option<Self> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        let duration = setup.scene.sim.duration;
        let bar = indicatif::ProgressBar::new((duration * 1000.0) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ms simulated ({elapsed})")
                .expect("valid template"),
        );
        bar.set_message(setup.scene.name.clone());
        Some(Progress {
            bar,
            every: (0.05 / setup.scene.sim.dt).max(1.0) as u64,
        })
    }
}

impl<const N: usize> Observer<N> for Progress {
    fn step(&mut self, sample: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        if sample.step.is_multiple_of(self.every) {
            self.bar.set_position((sample.t * 1000.0) as u64);
        }
        Ok(())
    }

    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

/// A one-paragraph, human-readable account of a run; the opening of a `revolute`
/// mechanism is given in radians and degrees.
pub fn describe(summary: &Summary, revolute: bool) -> String {
    let opening = if revolute {
        format!("{:.4} rad ({:.1} deg)", summary.opening, summary.opening.to_degrees())
    } else {
        format!("{:.4}", summary.opening)
    };
    let outcome = match summary.outcome {
        Outcome::Opened => format!(
            "opened to {opening} in {:.2} s",
            summary.time_to_open.unwrap_or(summary.sim_time)
        ),
        Outcome::Timeout => format!(
            "timeout after {:.2} s at opening {opening} (speed along d over the last 2 s: {:.1} mm/s, pull {:.1} N)",
            summary.sim_time,
            summary.final_speed * 1e3,
            summary.final_pull
        ),
        Outcome::Aborted | Outcome::Diverged => format!(
            "{} after {:.2} s at opening {opening}: {}",
            if summary.outcome == Outcome::Aborted {
                "aborted"
            } else {
                "diverged"
            },
            summary.sim_time,
            summary.abort_reason.as_deref().unwrap_or("no reason given")
        ),
    };
    let speed = if summary.wall_time_s > 0.0 {
        format!(", {:.0}x real time", summary.sim_time / summary.wall_time_s)
    } else {
        String::new()
    };
    format!(
        "{} ({}): {outcome}\n  {} steps in {:.2} s wall{speed}\n  RMS erroneous force: {:.3} N estimated, {:.3} N measured; peak grasp force {:.2} N",
        summary.scene,
        strategy_name(summary.strategy),
        summary.steps,
        summary.wall_time_s,
        summary.rms_f_perp_estimated,
        summary.rms_f_perp_measured,
        summary.peak_force_measured
    )
}

/// `mechlab run`.
pub fn run_command(args: &RunArgs) -> Exit {
    // From here on a signal ends the run cleanly instead of killing it.
    let interrupt = interrupt_flag();
    match parse_overrides(&args.scene, &args.sets).and_then(|o| prepare(&args.scene, &o)) {
        Ok(setup) => with_setup!(&setup, s => run_prepared(s, args, interrupt)),
        Err(e) => report_input_error(&e),
    }
}

/// A whole number in `range`, or why not.
fn whole_number(text: &str, range: std::ops::RangeInclusive<u64>, what: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .ok()
        .filter(|n| range.contains(n))
        .ok_or_else(|| {
            format!(
                "must be a whole number of {what} from {} to {}, got \"{}\"",
                range.start(),
                range.end(),
                crate::error::escaped(text)
            )
        })
}

/// The rows and precision of the trace at `path` from `--trace-every` and `--trace-precision`.
pub fn trace_format(path: &Path, every: Option<&str>, precision: Option<&str>) -> Result<TraceFormat, InputError> {
    let mut format = TraceFormat::default();
    if let Some(text) = every {
        format.every = whole_number(text, 1..=u64::from(u32::MAX), "steps")
            .map_err(|reason| InputError::new(path, "--trace-every", reason))?;
    }
    if let Some(text) = precision {
        let digits = whole_number(text, 1..=u64::from(MAX_SIGNIFICANT), "significant digits")
            .map_err(|reason| InputError::new(path, "--trace-precision", reason))?;
        format.precision = Precision {
            significant: Some(digits as u32),
        };
    }
    Ok(format)
}

/// Why [`run_with_outputs`] gave no summary.
#[derive(Clone, Debug, PartialEq)]
pub enum RunFailure {
    /// An output flag or path was refused before anything ran.
    Input(InputError),
    /// An output could not be written in full.
    Output(InputError),
}

/// `mechlab run` of a set-up scene: the outputs, the run, the summary.
fn run_prepared<const N: usize>(setup: &Setup<N>, args: &RunArgs, interrupt: &AtomicBool) -> Exit {
    let summary = match run_with_outputs(setup, args, Some(interrupt)) {
        Ok(summary) => summary,
        Err(RunFailure::Input(e)) => return report_input_error(&e),
        Err(RunFailure::Output(e)) => return report_output_error(&e),
    };
    if args.json {
        emit(&summary.to_json());
    } else {
        let revolute = setup.scene.mechanism.kind != MechanismKind::Prismatic;
        emit(&describe(&summary, revolute));
    }
    if interrupt.load(Ordering::SeqCst) {
        Exit::interrupted()
    } else {
        Exit::of_runs(summary.outcome == Outcome::Opened)
    }
}

/// Runs a set-up scene with the trace and recording `args` ask for (checked before
/// any is created, written under temporary names): its summary.
pub fn run_with_outputs<const N: usize>(
    setup: &Setup<N>,
    args: &RunArgs,
    interrupt: Option<&AtomicBool>,
) -> Result<Summary, RunFailure> {
    let mut writers = create_outputs(setup, args).map_err(RunFailure::Input)?;
    let mut progress = Progress::new(setup);
    let mut observers: Vec<&mut dyn Observer<N>> = writers.iter_mut().map(|w| w as &mut dyn Observer<N>).collect();
    if let Some(p) = progress.as_mut() {
        observers.push(p);
    }
    run(setup, &mut Observers(observers), interrupt).map_err(|e| {
        RunFailure::Output(
            writers
                .iter()
                .find_map(Output::error)
                .unwrap_or_else(|| InputError::new(&args.scene, "output", format!("cannot write: {e}"))),
        )
    })
}

/// The trace and recording `args` ask for, every output checked before any is created.
fn create_outputs<'a, const N: usize>(setup: &Setup<N>, args: &'a RunArgs) -> Result<Vec<Output<'a, N>>, InputError> {
    let rate = args.record_rate.unwrap_or(DEFAULT_RATE_HZ);
    if let (Some(path), Err(e)) = (&args.record, check_rate(rate)) {
        return Err(InputError::new(path, e.flag(), e.to_string()));
    }
    let named = [(&args.trace, "--trace"), (&args.record, "--record")];
    let outputs: Vec<NamedPath> = named
        .iter()
        .filter_map(|(path, name)| path.as_deref().map(|path| NamedPath { path, name }))
        .collect();
    let inputs = input_files(setup);
    let inputs: Vec<NamedPath> = inputs.iter().map(|(path, name)| NamedPath { path, name }).collect();
    check_outputs(&inputs, &outputs)?;
    let mut writers: Vec<Output<N>> = Vec::new();
    if let Some(path) = &args.trace {
        let format = trace_format(path, args.trace_every.as_deref(), args.trace_precision.as_deref())?;
        let trace = TraceWriter::with_format(path, N, format)
            .map_err(|e| InputError::new(path, "--trace", format!("cannot create: {e}")))?;
        writers.push(Output::new(trace, path, "--trace"));
    }
    if let Some(path) = &args.record {
        let recorder =
            Recorder::create(path, setup, rate).map_err(|e| InputError::new(path, e.flag(), e.to_string()))?;
        writers.push(Output::new(recorder, path, "--record"));
    }
    Ok(writers)
}

/// `mechlab check`: validates every scene.
pub fn check_command(scenes: &[PathBuf], sets: &[String]) -> Exit {
    let mut code = Exit::Done;
    for scene in scenes {
        match parse_overrides(scene, sets).and_then(|o| prepare(scene, &o)) {
            Ok(setup) => {
                let path = setup.path();
                emit(&format!(
                    "ok: {} ({}): start {}; along the opening: least joint-limit margin {:.3} rad, least \
                     manipulability {:.4}; q0 = [{}]",
                    scene.display(),
                    setup.scene().name,
                    setup.start().0.name(),
                    path.limit_margin,
                    path.manipulability,
                    setup
                        .q0()
                        .iter()
                        .map(|q| format!("{q:.4}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
            Err(e) => code = report_input_error(&e),
        }
    }
    code
}
