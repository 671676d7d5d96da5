//! What the `mechlab` subcommands do; `main.rs` only parses arguments.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use crate::error::InputError;
use crate::record::{DEFAULT_RATE_HZ, Recorder, check_rate};
use crate::run::{Observer, Observers, Outcome, StepSample, Summary, run};
use crate::scene::{Override, Scene};
use crate::setup::{AnySetup, Setup};
use crate::sim::World;
use crate::trace::TraceWriter;
use crate::with_setup;

/// Exit code of a run that opened its mechanism (sweep: every run opened).
pub const EXIT_OPENED: i32 = 0;
/// Exit code of a run that ended without opening.
pub const EXIT_NOT_OPENED: i32 = 1;
/// Exit code of invalid input or usage.
pub const EXIT_INPUT: i32 = 2;
/// Exit code after Ctrl-C (128 + SIGINT).
pub const EXIT_INTERRUPTED: i32 = 130;

/// Writes a line to stdout; a reader that closed the pipe (`| head`) is not an error.
pub fn emit(text: &str) {
    let _ = writeln!(std::io::stdout().lock(), "{text}");
}

/// Prints an input error in the contract's format and gives its exit code.
pub fn report_input_error(error: &InputError) -> i32 {
    eprintln!("error: {error}");
    EXIT_INPUT
}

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

/// Loads, overrides and fully validates a scene (URDF and start pose included).
pub fn prepare(scene: &Path, overrides: &[Override]) -> Result<AnySetup, InputError> {
    AnySetup::new(Scene::load(scene, overrides)?)
}

/// The Ctrl-C flag, installed once per process.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let handler_flag = flag.clone();
        // Without a handler Ctrl-C still stops the process, only less cleanly.
        let _ = ctrlc::set_handler(move || handler_flag.store(true, Ordering::SeqCst));
        flag
    })
    .clone()
}

/// Options of `mechlab run`.
#[derive(Clone, Debug, Default)]
pub struct RunArgs {
    pub scene: PathBuf,
    pub sets: Vec<String>,
    pub trace: Option<PathBuf>,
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

/// A one-paragraph, human-readable account of a run.
pub fn describe(summary: &Summary) -> String {
    let outcome = match summary.outcome {
        Outcome::Opened => format!(
            "opened to {:.4} in {:.2} s",
            summary.opening,
            summary.time_to_open.unwrap_or(summary.sim_time)
        ),
        Outcome::Timeout => format!(
            "timeout after {:.2} s at opening {:.4}",
            summary.sim_time, summary.opening
        ),
        Outcome::Aborted | Outcome::Diverged => format!(
            "{} after {:.2} s at opening {:.4}: {}",
            if summary.outcome == Outcome::Aborted {
                "aborted"
            } else {
                "diverged"
            },
            summary.sim_time,
            summary.opening,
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
        summary.strategy,
        summary.steps,
        summary.wall_time_s,
        summary.rms_f_perp_estimated,
        summary.rms_f_perp_measured,
        summary.peak_force_measured
    )
}

/// `mechlab run`: returns the exit code.
pub fn run_command(args: &RunArgs) -> i32 {
    match parse_overrides(&args.scene, &args.sets).and_then(|o| prepare(&args.scene, &o)) {
        Ok(setup) => with_setup!(&setup, s => run_prepared(s, args)),
        Err(e) => report_input_error(&e),
    }
}

/// `mechlab run` of a set-up scene: the outputs, the run, the summary; returns the exit code.
fn run_prepared<const N: usize>(setup: &Setup<N>, args: &RunArgs) -> i32 {
    // Check every output before creating any, so that a bad one leaves nothing behind.
    let rate = args.record_rate.unwrap_or(DEFAULT_RATE_HZ);
    if let (Some(path), Err(e)) = (&args.record, check_rate(rate)) {
        return report_input_error(&InputError::new(path, e.flag(), e.to_string()));
    }
    let mut trace = match &args.trace {
        Some(path) => match TraceWriter::create(path, N) {
            Ok(t) => Some(t),
            Err(e) => return report_input_error(&InputError::new(path, "--trace", format!("cannot create: {e}"))),
        },
        None => None,
    };
    let mut recorder = match &args.record {
        Some(path) => match Recorder::create(path, setup, rate) {
            Ok(r) => Some(r),
            Err(e) => {
                if let Some(trace) = &args.trace {
                    let _ = std::fs::remove_file(trace);
                }
                return report_input_error(&InputError::new(path, e.flag(), e.to_string()));
            }
        },
        None => None,
    };
    let mut progress = Progress::new(setup);
    let mut observers: Vec<&mut dyn Observer<N>> = Vec::new();
    if let Some(t) = trace.as_mut() {
        observers.push(t);
    }
    if let Some(r) = recorder.as_mut() {
        observers.push(r);
    }
    if let Some(p) = progress.as_mut() {
        observers.push(p);
    }
    let interrupt = interrupt_flag();
    let summary = match run(setup, &mut Observers(observers), Some(&interrupt)) {
        Ok(summary) => summary,
        Err(e) => {
            eprintln!("error: {}: output: {e}", args.scene.display());
            return EXIT_INPUT;
        }
    };
    if args.json {
        emit(&summary.to_json());
    } else {
        emit(&describe(&summary));
    }
    if interrupt.load(Ordering::SeqCst) {
        EXIT_INTERRUPTED
    } else if summary.outcome == Outcome::Opened {
        EXIT_OPENED
    } else {
        EXIT_NOT_OPENED
    }
}

/// `mechlab check`: validates every scene; returns the exit code.
pub fn check_command(scenes: &[PathBuf]) -> i32 {
    let mut code = EXIT_OPENED;
    for scene in scenes {
        match prepare(scene, &[]) {
            Ok(setup) => emit(&format!(
                "ok: {} ({}): q0 = [{}]",
                scene.display(),
                setup.scene().name,
                setup
                    .q0()
                    .iter()
                    .map(|q| format!("{q:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            Err(e) => code = report_input_error(&e),
        }
    }
    code
}
