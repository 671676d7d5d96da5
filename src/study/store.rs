//! Study directories on disk. A sweep's: `sweep.json` (the manifest), `results.csv`
//! (one row per run) and `series/<run>.csv` (the per-step forces the plots need);
//! a suite's: `suite.json`, `results.csv` and, with `--series-every`, series. They
//! are built under a temporary name and moved into place when complete
//! ([`crate::files::StagedDir`]); a report may add its files.

mod listing;
mod manifest;
mod results;
mod verify;

use std::fs::File;
use std::path::Path;

pub use listing::{
    FAILURE_TABLES, OVERALL_TABLE, PAPER_TABLES, PaperFigure, REPORT, curves_file, group_table_file, heatmap_stem,
    report_files,
};
pub use manifest::{Manifest, SUITE_KEYS, StudyManifest, SuiteManifest, SuiteScene, safe_name};
pub use results::{Estimator, FinishedRun, Results, RunFacts, RunRecord, Stiffness};
pub use verify::{RunDigest, StudyDir, SuiteDir, SweepDir, checksum, digests, not_a_study, run_list};

pub const MANIFEST: &str = "sweep.json";
pub const SUITE_MANIFEST: &str = "suite.json";
pub const RESULTS: &str = "results.csv";
pub const SERIES: &str = "series";

/// A file of a study directory, opened: it must be a regular file (not a device or a
/// pipe put in its place, which would never end).
pub(crate) fn open_study_file(path: &Path) -> std::io::Result<File> {
    match crate::files::regular_file_problem(path) {
        Some(reason) => Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, reason)),
        None => File::open(path),
    }
}
