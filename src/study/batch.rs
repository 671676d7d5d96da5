//! What sweeps and suites share: the thread pool, running set-up scenes in
//! parallel with progress and Ctrl-C, the `--shard` option and writing a study
//! directory into place, and the exit codes of its errors.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::commands::{EXIT_NOT_OPENED, EXIT_OPENED, report_input_error, report_output_error};
use crate::error::InputError;
use crate::run::Outcome;
use crate::study::plan::Shard;
use crate::study::store::{FinishedRun, Results, StagedDir, StudyManifest, digests};

/// More runs at a time than this are not started, whatever `--jobs` says.
pub const MAX_JOBS: usize = 256;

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

/// Why a study command stopped: bad input (exit 2) or an output that could
/// not be written (exit 3).
#[derive(Debug)]
pub enum StudyError {
    Input(InputError),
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

    /// Prints the error; returns its exit code.
    pub fn report(&self) -> i32 {
        match self {
            StudyError::Input(e) => report_input_error(e),
            StudyError::Output(e) => report_output_error(e),
        }
    }
}

/// `--shard K/N` of a study of `total` runs (none: the whole study); `file` is
/// what an error names.
pub fn parse_shard(file: &Path, text: Option<&str>, total: usize) -> Result<Shard, InputError> {
    let Some(text) = text else {
        return Ok(Shard::WHOLE);
    };
    let shard = Shard::parse(text).map_err(|reason| InputError::new(file, "--shard", reason))?;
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

/// Runs `run_one` on every item in the current thread pool, with a progress bar
/// on a terminal (`what`: "sweep", "suite"). Returns the results in item order;
/// after an interrupt, those that finished.
pub fn run_parallel<T: Sync>(
    items: &[T],
    what: &str,
    interrupt: &AtomicBool,
    run_one: impl Fn(&T) -> std::io::Result<FinishedRun> + Sync,
) -> std::io::Result<Vec<FinishedRun>> {
    let bar = progress_bar(items.len(), what);
    let finished: Vec<Option<FinishedRun>> = items
        .par_iter()
        .map(|item| {
            if interrupt.load(Ordering::SeqCst) {
                return Ok(None);
            }
            let run = run_one(item)?;
            bar.inc(1);
            Ok(Some(run))
        })
        .collect::<std::io::Result<_>>()?;
    bar.finish_and_clear();
    Ok(finished.into_iter().flatten().collect())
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
pub fn commit_study<M: StudyManifest>(
    staged: StagedDir,
    manifest: &M,
    finished: &[FinishedRun],
) -> std::io::Result<()> {
    let results = Results::new(&manifest.leading_keys(), finished);
    results
        .write(staged.path())
        .and_then(|()| digests(&results, staged.path(), M::HAS_SERIES))
        .and_then(|digests| manifest.with_part(manifest.shard(), digests).write(staged.path()))
        .and_then(|()| staged.commit())
}

/// Exit code of a study: 0 when every run opened.
pub fn exit_code(finished: &[FinishedRun]) -> i32 {
    if finished.iter().all(|run| run.summary.outcome == Outcome::Opened) {
        EXIT_OPENED
    } else {
        EXIT_NOT_OPENED
    }
}
