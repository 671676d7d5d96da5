//! Checksums of a study's rows and series, and a study directory read back and
//! checked against its manifest: edited, cut-off or misplaced files are refused.

use std::path::{Path, PathBuf};

use csv::StringRecord;
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::study::series::series_path;
use crate::study::store::{
    MANIFEST, Manifest, RESULTS, Results, RunRecord, SERIES, SUITE_MANIFEST, StudyManifest, SuiteManifest,
    open_study_file,
};

/// Checksums of one run's files (FNV-1a, 64 bit, in hex).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunDigest {
    pub run: usize,
    /// Of its row of `results.csv`.
    pub row: String,
    /// Of `series/<run>.csv`, in a study that writes series.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<String>,
}

/// FNV-1a (64 bit) over the parts, each ended by a unit separator, as 16 hex
/// digits: stable across builds and platforms; notices edited and cut-off files
/// (not a defence against forgery).
pub fn checksum<'a>(parts: impl IntoIterator<Item = &'a [u8]>) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for byte in part.iter().chain([&0x1f]) {
            hash = (hash ^ u64::from(*byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{hash:016x}")
}

fn row_checksum(row: &StringRecord) -> String {
    checksum(row.iter().map(str::as_bytes))
}

fn series_checksum(dir: &Path, run: usize) -> std::io::Result<String> {
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut open_study_file(&series_path(dir, run))?, &mut bytes)?;
    Ok(checksum([bytes.as_slice()]))
}

/// The digests of the runs in `results`, whose series (if `with_series`) are in `dir`.
pub fn digests(results: &Results, dir: &Path, with_series: bool) -> std::io::Result<Vec<RunDigest>> {
    let run = results.column("run").expect("results.csv has a run column");
    results
        .rows
        .iter()
        .map(|row| {
            let index: usize = row[run].parse().expect("a run index just written");
            Ok(RunDigest {
                run: index,
                row: row_checksum(row),
                series: with_series.then(|| series_checksum(dir, index)).transpose()?,
            })
        })
        .collect()
}

/// A study directory read back and checked: its rows are the manifest's runs, in order.
#[derive(Clone, Debug)]
pub struct StudyDir<M> {
    pub path: PathBuf,
    pub manifest: M,
    pub results: Results,
    pub records: Vec<RunRecord>,
}

/// A sweep directory.
pub type SweepDir = StudyDir<Manifest>;
/// A suite directory.
pub type SuiteDir = StudyDir<SuiteManifest>;

/// A directory that holds neither a sweep's nor a suite's manifest, said so.
pub fn not_a_study(dir: &Path) -> Option<InputError> {
    let holds = |file: &str| dir.join(file).exists();
    (dir.is_dir() && !holds(MANIFEST) && !holds(SUITE_MANIFEST)).then(|| {
        InputError::new(
            dir,
            MANIFEST,
            format!(
                "not a study: it holds neither {MANIFEST} (written by `mechlab sweep`) nor {SUITE_MANIFEST} (written \
                 by `mechlab suite`)"
            ),
        )
    })
}

impl<M: StudyManifest> StudyDir<M> {
    pub fn open(dir: &Path) -> Result<StudyDir<M>, InputError> {
        let manifest = M::read(dir)?;
        let keys = manifest.leading_keys();
        let results = Results::read(dir, keys.len())?;
        let problem = |reason: String| InputError::new(dir, RESULTS, reason);
        if !results.keys().eq(keys.iter().map(String::as_str)) {
            return Err(problem(format!(
                "its first columns ({}) are not the leading keys of {} ({})",
                results.keys().collect::<Vec<_>>().join(", "),
                M::FILE,
                keys.join(", ")
            )));
        }
        let records = results.records().map_err(problem)?;
        let runs: Vec<usize> = records.iter().map(|r| r.run).collect();
        if runs != manifest.runs() {
            return Err(problem(format!(
                "holds runs {} but {} says shard {} of {} runs: runs {}",
                run_list(&runs),
                M::FILE,
                manifest.shard(),
                manifest.total_runs(),
                run_list(&manifest.runs())
            )));
        }
        check_rows(dir, &manifest, &results, &runs)?;
        Ok(StudyDir {
            path: dir.to_path_buf(),
            manifest,
            results,
            records,
        })
    }
}

/// Every row's leading cells are those of its run index, and every row (and
/// series file) matches its checksum in the manifest.
fn check_rows<M: StudyManifest>(dir: &Path, manifest: &M, results: &Results, runs: &[usize]) -> Result<(), InputError> {
    let digests: Vec<usize> = manifest.digests().iter().map(|d| d.run).collect();
    if digests != runs {
        return Err(InputError::new(
            dir,
            M::FILE,
            format!("has checksums of runs {}, not of its runs", run_list(&digests)),
        ));
    }
    let keys = manifest.leading_keys();
    for ((row, &run), digest) in results.rows.iter().zip(runs).zip(manifest.digests()) {
        for (column, expected) in manifest.leading_cells(run).iter().enumerate() {
            if &row[column] != expected {
                return Err(InputError::new(
                    dir,
                    RESULTS,
                    format!(
                        "run {run} has {} = {}, but run {run} of the {} has {expected}",
                        keys[column],
                        &row[column],
                        M::COMMAND
                    ),
                ));
            }
        }
        if row_checksum(row) != digest.row {
            return Err(InputError::new(
                dir,
                RESULTS,
                format!(
                    "the row of run {run} does not match its checksum in {}: the file was edited",
                    M::FILE
                ),
            ));
        }
        if manifest.has_series() {
            check_series::<M>(dir, run, digest)?;
        }
    }
    Ok(())
}

/// Run `run`'s series matches its checksum.
fn check_series<M: StudyManifest>(dir: &Path, run: usize, digest: &RunDigest) -> Result<(), InputError> {
    let series = format!("{SERIES}/{run}.csv");
    let actual = series_checksum(dir, run).map_err(|e| InputError::new(dir, &series, format!("cannot read: {e}")))?;
    if Some(&actual) == digest.series.as_ref() {
        return Ok(());
    }
    Err(InputError::new(
        dir,
        series,
        format!(
            "does not match its checksum in {}: the file was edited or cut off",
            M::FILE
        ),
    ))
}

/// Run indices for a message, the middle of long lists left out.
pub fn run_list(runs: &[usize]) -> String {
    const SHOWN: usize = 8;
    let show = |runs: &[usize]| runs.iter().map(usize::to_string).collect::<Vec<_>>().join(", ");
    if runs.len() <= SHOWN {
        show(runs)
    } else {
        format!(
            "{}, ..., {} ({} runs)",
            show(&runs[..SHOWN - 2]),
            show(&runs[runs.len() - 2..]),
            runs.len()
        )
    }
}
