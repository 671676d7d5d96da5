//! The one pipeline of `sweep` and `suite`: validate every run (also those of
//! other shards, so that all shards fail alike), stage the output directory,
//! simulate this shard's runs in parallel, stop cleanly on a signal, commit the
//! directory, read it back and print it. A [`Study`] says what differs.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::InputError;
use crate::exit::{Exit, report_input_error, report_output_error};
use crate::files::StagedDir;
use crate::interrupt::interrupt_flag;
use crate::run::{NoObserver, Observer, Outcome, run};
use crate::setup::AnySetup;
use crate::study::plan::Shard;
use crate::study::series::SeriesWriter;
use crate::study::store::{FinishedRun, Results, RunFacts, StudyDir, StudyManifest, digests};
use crate::with_setup;

/// More runs at a time than this are not started, whatever `--jobs` says.
pub const MAX_JOBS: usize = 256;
/// At most this many invalid scenes are reported one by one.
const ERRORS_SHOWN: usize = 20;

/// One run of a study, set up.
pub struct PlannedRun {
    /// Its index in the whole study.
    pub run: usize,
    /// Its leading cells in `results.csv`: a sweep's swept values, a suite's file and class.
    pub leading: Vec<String>,
    pub setup: AnySetup,
}

/// A study checked in full: nothing about it can be invalid input any more.
pub struct Plan<M> {
    pub manifest: M,
    /// The runs of this shard, in run order.
    pub runs: Vec<PlannedRun>,
}

/// What a sweep and a suite differ in.
pub trait Study: Sync {
    type Manifest: StudyManifest + Send;
    /// What its runs are called in messages: "runs", "scenes".
    const UNITS: &'static str;

    /// Reads the options and sets up every run in the current thread pool, with
    /// [`check_all`]. After an interrupt the plan may be partial; it is not used.
    fn plan(&self, interrupt: &AtomicBool) -> Result<Plan<Self::Manifest>, StudyError>;

    /// Prints the study directory written.
    fn print(dir: &StudyDir<Self::Manifest>);
}

/// Runs a study with `jobs` runs at a time (default: one per core) into `out`
/// (default: the manifest's directory).
pub fn run_study<S: Study>(study: &S, jobs: Option<usize>, out: Option<&Path>) -> Exit {
    // From here on a signal ends the study cleanly instead of killing it.
    let interrupt = interrupt_flag();
    // Validation is all computation: more threads than cores would not help it.
    let plan = match thread_pool(jobs, cores()).install(|| study.plan(interrupt)) {
        Ok(plan) => plan,
        Err(e) => return e.report(),
    };
    if interrupt.load(Ordering::SeqCst) {
        eprintln!("interrupted while validating the {}: nothing written", S::UNITS);
        return Exit::interrupted();
    }
    let manifest = &plan.manifest;
    let out = out.map_or_else(|| manifest.default_dir(manifest.shard()), Path::to_path_buf);
    let staged = match StagedDir::create::<S::Manifest>(&out, "--out") {
        Ok(staged) => staged,
        Err(e) => return report_input_error(&e),
    };
    let pool = thread_pool(jobs, plan.runs.len());
    let every = manifest.series_every();
    let finished = match pool.install(|| simulate::<S::Manifest>(&plan.runs, staged.path(), every, interrupt)) {
        Ok(finished) => finished,
        Err(e) => return StudyError::cannot_write(&out, &e).report(),
    };
    if interrupt.load(Ordering::SeqCst) {
        eprintln!("interrupted: nothing written to {}", out.display());
        return Exit::interrupted();
    }
    if let Err(e) = commit(staged, manifest, &finished) {
        return StudyError::cannot_write(&out, &e).report();
    }
    match StudyDir::open(&out) {
        Ok(dir) => S::print(&dir),
        Err(e) => return report_input_error(&e),
    }
    Exit::of_runs(finished.iter().all(|run| run.summary.outcome == Outcome::Opened))
}

/// The cores of this machine (at least one).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// A pool of `jobs` threads (default: one per core), never more than `tasks`
/// nor [`MAX_JOBS`], at least one.
pub fn thread_pool(jobs: Option<usize>, tasks: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or_else(cores).min(tasks).clamp(1, MAX_JOBS))
        .build()
        .expect("a thread pool can be started")
}

/// `check(i)` of every `i < count` in parallel in the current thread pool, in
/// order; once interrupted, the rest are skipped (`None`).
pub fn check_all<T: Send>(
    count: usize,
    interrupt: &AtomicBool,
    check: impl Fn(usize) -> Result<T, InputError> + Sync + Send,
) -> Vec<Result<Option<T>, InputError>> {
    (0..count)
        .into_par_iter()
        .map(|i| {
            if interrupt.load(Ordering::Relaxed) {
                return Ok(None);
            }
            check(i).map(Some)
        })
        .collect()
}

/// The shard of `--shard` (none: the whole study) of a study of `total` runs;
/// `file` is what an error names.
pub fn check_shard(file: &Path, shard: Option<Shard>, total: usize) -> Result<Shard, InputError> {
    let shard = shard.unwrap_or(Shard::WHOLE);
    if shard.count > total {
        return Err(InputError::new(
            file,
            "--shard",
            format!(
                "{shard}: {} shards of {total} runs would leave some empty; use N <= {total}",
                shard.count
            ),
        ));
    }
    Ok(shard)
}

/// Why a study command stopped: bad input (exit 2) or an output that could
/// not be written (exit 3).
#[derive(Debug)]
pub enum StudyError {
    Input(InputError),
    /// Some of a suite's scenes are invalid: at most [`ERRORS_SHOWN`] are named.
    Scenes {
        errors: Vec<InputError>,
        total: usize,
    },
    Output(InputError),
}

impl From<InputError> for StudyError {
    fn from(error: InputError) -> Self {
        StudyError::Input(error)
    }
}

impl StudyError {
    /// `dir` given by `--out` could not be written.
    pub fn cannot_write(dir: &Path, error: &std::io::Error) -> StudyError {
        StudyError::Output(InputError::new(dir, "--out", format!("cannot write: {error}")))
    }

    /// Prints the error; gives its exit.
    pub fn report(&self) -> Exit {
        match self {
            StudyError::Input(e) => report_input_error(e),
            StudyError::Scenes { errors, total } => {
                for e in errors.iter().take(ERRORS_SHOWN) {
                    report_input_error(e);
                }
                if errors.len() > ERRORS_SHOWN {
                    eprintln!("... and {} more invalid scenes", errors.len() - ERRORS_SHOWN);
                }
                eprintln!("{} of {total} scenes are invalid: nothing run", errors.len());
                Exit::InvalidInput
            }
            StudyError::Output(e) => report_output_error(e),
        }
    }
}

/// Simulates the runs in the current thread pool, with a progress bar on a
/// terminal, writing a study's series into `dir`. Gives them in run order;
/// after an interrupt, those that finished.
fn simulate<M: StudyManifest>(
    runs: &[PlannedRun],
    dir: &Path,
    series_every: Option<u64>,
    interrupt: &AtomicBool,
) -> std::io::Result<Vec<FinishedRun>> {
    let bar = progress_bar(runs.len(), M::COMMAND);
    let finished: Vec<Option<FinishedRun>> = runs
        .par_iter()
        .map(|planned| {
            if interrupt.load(Ordering::SeqCst) {
                return Ok(None);
            }
            let run = simulate_one(planned, dir, series_every, interrupt)?;
            bar.inc(1);
            Ok(Some(run))
        })
        .collect::<std::io::Result<_>>()?;
    bar.finish_and_clear();
    Ok(finished.into_iter().flatten().collect())
}

/// Simulates one run; a study with series writes its series (a row every
/// `every` steps) into `dir` as it goes.
fn simulate_one(
    planned: &PlannedRun,
    dir: &Path,
    every: Option<u64>,
    interrupt: &AtomicBool,
) -> std::io::Result<FinishedRun> {
    let mut series = every
        .map(|every| SeriesWriter::create(dir, planned.run, every))
        .transpose()?;
    let mut none = NoObserver;
    let summary = with_setup!(&planned.setup, s => {
        let observer: &mut dyn Observer<_> = match series.as_mut() {
            Some(series) => series,
            None => &mut none,
        };
        run(s, observer, Some(interrupt))
    })?;
    Ok(FinishedRun {
        leading: planned.leading.clone(),
        summary,
        facts: RunFacts::of(planned.run, planned.setup.scene()),
    })
}

/// Runs done out of `len`, on stderr when it is a terminal.
fn progress_bar(len: usize, what: &str) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    indicatif::ProgressBar::new(len as u64).with_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} [{{bar:40}}] {{pos}}/{{len}} runs ({{elapsed}}, eta {{eta}}) {{msg}}"
        ))
        .expect("valid template"),
    )
}

/// Writes `results.csv` of the finished runs and the manifest, with their
/// checksums, into the staged directory and moves it into place.
fn commit<M: StudyManifest>(staged: StagedDir, manifest: &M, finished: &[FinishedRun]) -> std::io::Result<()> {
    let results = Results::new(&manifest.leading_keys(), finished);
    results
        .write(staged.path())
        .and_then(|()| digests(&results, staged.path(), manifest.has_series()))
        .and_then(|digests| manifest.with_part(manifest.shard(), digests).write(staged.path()))
        .and_then(|()| staged.commit())
}
