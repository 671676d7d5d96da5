//! What sweeps and suites share: the thread pool, running set-up scenes in
//! parallel with progress and Ctrl-C, the `--shard` option and writing a study
//! directory into place.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::commands::{EXIT_NOT_OPENED, EXIT_OPENED};
use crate::error::InputError;
use crate::run::Outcome;
use crate::study::plan::Shard;
use crate::study::store::{FinishedRun, Results, StagedDir, StudyManifest};

/// A pool of `jobs` threads (default: one per core), never more than `tasks`.
pub fn thread_pool(jobs: Option<usize>, tasks: usize) -> rayon::ThreadPool {
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.min(tasks).max(1))
        .build()
        .expect("a thread pool can be started")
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

/// Writes `results.csv` of the finished runs and the manifest into the staged
/// directory and moves it into place.
pub fn commit_study<M: StudyManifest>(
    staged: StagedDir,
    manifest: &M,
    finished: &[FinishedRun],
) -> std::io::Result<()> {
    Results::new(&manifest.leading_keys(), finished)
        .write(staged.path())
        .and_then(|()| manifest.write(staged.path()))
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
