//! A sweep directory on disk: `sweep.json` (the manifest), `results.csv` (one row
//! per run) and `series/<run>.csv` (the per-step forces the plots need).
//! Sweeps and merges build a directory under a temporary name and move it into
//! place when complete; single files are written to a temporary name and renamed.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use csv::StringRecord;
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::files::{remove_stale_staging, staging_path};
use crate::run::{Observer, Outcome, StepSample, Summary};
use crate::sim::World;
use crate::study::plan::{Product, Shard, cell};

pub const MANIFEST: &str = "sweep.json";
pub const RESULTS: &str = "results.csv";
pub const SERIES: &str = "series";

/// What a sweep directory holds, so that merge and report can check it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The scene file as the user named it.
    pub scene: String,
    /// The scene's `name`.
    pub scene_name: String,
    /// The scene file's text: shards of one sweep must have run the same scene.
    pub scene_toml: String,
    pub mechlab_version: String,
    pub product: Product,
    pub total_runs: usize,
    /// The runs held here: this shard of the product.
    pub shard: Shard,
    /// Checksums of every run's row and series, in run order: edited or cut-off
    /// files are refused.
    pub digests: Vec<RunDigest>,
}

/// Checksums of one run's files (FNV-1a, 64 bit, in hex).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunDigest {
    pub run: usize,
    /// Of its row of `results.csv`.
    pub row: String,
    /// Of `series/<run>.csv`.
    pub series: String,
}

/// FNV-1a over the parts, each ended by a unit separator: notices edited and
/// cut-off files (not a defence against forgery).
fn checksum<'a>(parts: impl IntoIterator<Item = &'a [u8]>) -> String {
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
    Ok(checksum([std::fs::read(series_path(dir, run))?.as_slice()]))
}

/// The digests of the runs in `results`, whose series are in `dir`.
pub fn digests(results: &Results, dir: &Path) -> std::io::Result<Vec<RunDigest>> {
    let run = results.column("run").expect("results.csv has a run column");
    results
        .rows
        .iter()
        .map(|row| {
            let index: usize = row[run].parse().expect("a run index just written");
            Ok(RunDigest {
                run: index,
                row: row_checksum(row),
                series: series_checksum(dir, index)?,
            })
        })
        .collect()
}

/// `sweep-<scene name>` with every character but letters, digits, `-`, `_` and
/// `.` replaced by `_`, so that no scene name leads out of the working directory.
pub fn default_dir_name(scene_name: &str) -> String {
    let safe: String = scene_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("sweep-{safe}")
}

impl Manifest {
    /// The run indices this directory holds.
    pub fn runs(&self) -> Vec<usize> {
        self.shard.runs(self.total_runs).collect()
    }

    /// What makes `other` part of a different sweep, if anything (shards and the
    /// path the scene was named by aside).
    pub fn difference(&self, other: &Manifest) -> Option<&'static str> {
        if self.scene_name != other.scene_name {
            Some("the scene name")
        } else if self.scene_toml != other.scene_toml {
            Some("the scene file's contents")
        } else if self.product != other.product {
            Some("the swept keys or values")
        } else if self.mechlab_version != other.mechlab_version {
            Some("the mechlab version")
        } else {
            None
        }
    }

    pub fn read(dir: &Path) -> Result<Manifest, InputError> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            InputError::new(
                dir,
                MANIFEST,
                format!("cannot read ({e}); is this a directory written by `mechlab sweep`?"),
            )
        })?;
        let manifest: Manifest = serde_json::from_str(&text)
            .map_err(|e| InputError::new(&path, "file", format!("not a sweep manifest: {e}")))?;
        let Shard { index, count } = manifest.shard;
        if count == 0 || index >= count {
            return Err(InputError::new(
                &path,
                "shard",
                format!("{index}/{count} is not a shard"),
            ));
        }
        if manifest.product.run_count() != Some(manifest.total_runs) {
            return Err(InputError::new(
                &path,
                "total_runs",
                format!("{} is not the number of runs of the product", manifest.total_runs),
            ));
        }
        Ok(manifest)
    }

    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).expect("a manifest serialises");
        std::fs::write(dir.join(MANIFEST), text + "\n")
    }
}

/// What a sweep knows about a run beyond its `--json` summary: its index in the
/// product and the settings the report groups by, whether swept or from the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunFacts {
    pub run: usize,
    /// `robot.stiffness`: one number, or the per-joint list as TOML.
    pub stiffness: String,
    pub kappa: f64,
    /// `controller.estimator.kind`.
    pub estimator: String,
}

/// A run as `results.csv` holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct FinishedRun {
    /// The swept values, as cells.
    pub swept: Vec<String>,
    pub summary: Summary,
    pub facts: RunFacts,
}

/// The columns of `results.csv` that report and merge read back.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct RunRecord {
    pub strategy: String,
    pub outcome: Outcome,
    pub time_to_open: Option<f64>,
    pub sim_time: f64,
    pub steps: u64,
    pub rms_f_perp_estimated: f64,
    pub rms_f_perp_measured: f64,
    pub peak_force_measured: f64,
    pub run: usize,
    pub stiffness: String,
    pub kappa: f64,
    pub estimator: String,
}

/// `results.csv`: the swept keys, the `--json` fields, then the [`RunFacts`].
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    pub header: StringRecord,
    /// How many leading columns are swept keys.
    pub swept: usize,
    pub rows: Vec<StringRecord>,
}

impl Results {
    /// The table of finished runs, in run order; `runs` is not empty.
    pub fn new(product: &Product, runs: &[FinishedRun]) -> Results {
        let records: Vec<_> = runs
            .iter()
            .map(|run| (&run.swept, csv_record(&(&run.summary, &run.facts))))
            .collect();
        let header = records
            .first()
            .map(|(_, (fields, _))| product.keys().chain(fields.iter()).collect())
            .unwrap_or_default();
        let rows = records
            .iter()
            .map(|(swept, (_, values))| swept.iter().map(String::as_str).chain(values.iter()).collect())
            .collect();
        Results {
            header,
            swept: product.axes.len(),
            rows,
        }
    }

    /// Reads `dir/results.csv`; `swept` is the number of swept keys.
    pub fn read(dir: &Path, swept: usize) -> Result<Results, InputError> {
        let path = dir.join(RESULTS);
        let problem = |e: &dyn std::fmt::Display| InputError::new(dir, RESULTS, format!("cannot read: {e}"));
        let mut reader = csv::Reader::from_path(&path).map_err(|e| problem(&e))?;
        let header = reader.headers().map_err(|e| problem(&e))?.clone();
        let rows = reader
            .records()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| problem(&e))?;
        Ok(Results { header, swept, rows })
    }

    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let mut writer = csv::Writer::from_path(dir.join(RESULTS))?;
        writer.write_record(&self.header)?;
        for row in &self.rows {
            writer.write_record(row)?;
        }
        writer.flush()
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The swept keys.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.header.iter().take(self.swept)
    }

    /// Every row's [`RunRecord`], or what is wrong with a row.
    pub fn records(&self) -> Result<Vec<RunRecord>, String> {
        self.rows
            .iter()
            .enumerate()
            .map(|(i, row)| {
                row.deserialize(Some(&self.header))
                    .map_err(|e| format!("row {}: {e}", i + 1))
            })
            .collect()
    }
}

/// A sweep directory read back and checked: its rows are the manifest's runs, in order.
#[derive(Clone, Debug)]
pub struct SweepDir {
    pub path: PathBuf,
    pub manifest: Manifest,
    pub results: Results,
    pub records: Vec<RunRecord>,
}

impl SweepDir {
    pub fn open(dir: &Path) -> Result<SweepDir, InputError> {
        let manifest = Manifest::read(dir)?;
        let results = Results::read(dir, manifest.product.axes.len())?;
        let problem = |reason: String| InputError::new(dir, RESULTS, reason);
        if !results.keys().eq(manifest.product.keys()) {
            return Err(problem(format!(
                "its first columns ({}) are not the swept keys of {MANIFEST} ({})",
                results.keys().collect::<Vec<_>>().join(", "),
                manifest.product.keys().collect::<Vec<_>>().join(", ")
            )));
        }
        let records = results.records().map_err(problem)?;
        let runs: Vec<usize> = records.iter().map(|r| r.run).collect();
        if runs != manifest.runs() {
            return Err(problem(format!(
                "holds runs {} but {MANIFEST} says shard {} of {} runs: runs {}",
                run_list(&runs),
                manifest.shard,
                manifest.total_runs,
                run_list(&manifest.runs())
            )));
        }
        check_rows(dir, &manifest, &results, &runs)?;
        Ok(SweepDir {
            path: dir.to_path_buf(),
            manifest,
            results,
            records,
        })
    }
}

/// Every row's swept values are those of its run index, and every row and series
/// file matches its checksum in the manifest.
fn check_rows(dir: &Path, manifest: &Manifest, results: &Results, runs: &[usize]) -> Result<(), InputError> {
    let digests: Vec<usize> = manifest.digests.iter().map(|d| d.run).collect();
    if digests != runs {
        return Err(InputError::new(
            dir,
            MANIFEST,
            format!("has checksums of runs {}, not of its runs", run_list(&digests)),
        ));
    }
    for ((row, &run), digest) in results.rows.iter().zip(runs).zip(&manifest.digests) {
        for (column, expected) in manifest.product.point(run).iter().enumerate() {
            if row[column] != cell(&expected.value) {
                return Err(InputError::new(
                    dir,
                    RESULTS,
                    format!(
                        "run {run} has {} = {}, but run {run} of the sweep has {}",
                        expected.key,
                        &row[column],
                        cell(&expected.value)
                    ),
                ));
            }
        }
        if row_checksum(row) != digest.row {
            return Err(InputError::new(
                dir,
                RESULTS,
                format!("the row of run {run} does not match its checksum in {MANIFEST}: the file was edited"),
            ));
        }
        let series = format!("{SERIES}/{run}.csv");
        let actual =
            series_checksum(dir, run).map_err(|e| InputError::new(dir, &series, format!("cannot read: {e}")))?;
        if actual != digest.series {
            return Err(InputError::new(
                dir,
                series,
                format!("does not match its checksum in {MANIFEST}: the file was edited or cut off"),
            ));
        }
    }
    Ok(())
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

/// The header and the record a serialisable row gives in CSV (field names in
/// declaration order, the way the csv crate writes them).
fn csv_record(row: &impl Serialize) -> (StringRecord, StringRecord) {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.serialize(row).expect("summaries serialise to CSV");
    let bytes = writer.into_inner().expect("writing to memory");
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader.headers().expect("the header just written").clone();
    let record = reader
        .records()
        .next()
        .expect("the record just written")
        .expect("the record just written");
    (header, record)
}

/// One row of `series/<run>.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesRow {
    pub t: f64,
    pub f_perp_est: f64,
    pub f_perp_meas: f64,
    pub mech_pos: f64,
}

/// The path of a run's series inside a sweep directory.
pub fn series_path(dir: &Path, run: usize) -> PathBuf {
    dir.join(SERIES).join(format!("{run}.csv"))
}

/// Writes a run's series as it goes (an [`Observer`]).
pub struct SeriesWriter {
    csv: csv::Writer<BufWriter<File>>,
}

impl SeriesWriter {
    pub fn create(dir: &Path, run: usize) -> std::io::Result<SeriesWriter> {
        let path = series_path(dir, run);
        std::fs::create_dir_all(path.parent().expect("series files live in a folder"))?;
        Ok(SeriesWriter {
            csv: csv::Writer::from_writer(BufWriter::new(File::create(path)?)),
        })
    }
}

impl<const N: usize> Observer<N> for SeriesWriter {
    fn step(&mut self, s: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        self.csv.serialize(SeriesRow {
            t: s.t,
            f_perp_est: s.f_perp_est,
            f_perp_meas: s.f_perp_meas,
            mech_pos: s.mech_pos,
        })?;
        Ok(())
    }

    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        self.csv.flush()
    }
}

/// Reads a run's series.
pub fn read_series(dir: &Path, run: usize) -> Result<Vec<SeriesRow>, InputError> {
    let path = series_path(dir, run);
    let problem = |e: csv::Error| InputError::new(dir, format!("{SERIES}/{run}.csv"), format!("cannot read: {e}"));
    csv::Reader::from_path(&path)
        .map_err(problem)?
        .deserialize()
        .collect::<Result<Vec<SeriesRow>, _>>()
        .map_err(problem)
}

/// A sweep directory being written under a temporary name beside its target.
/// Dropped without [`StagedDir::commit`], it leaves nothing behind.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Starts writing `target`, which must be absent, empty or an earlier sweep
    /// directory (which the commit replaces). `flag` names the option it came from.
    pub fn create(target: &Path, flag: &str) -> Result<StagedDir, InputError> {
        let error = |reason: String| InputError::new(target, flag, reason);
        target
            .file_name()
            .ok_or_else(|| error("must name a directory (not `.`, `..` or `/`)".to_string()))?;
        if target.exists() {
            let entries = std::fs::read_dir(target)
                .map_err(|e| error(format!("exists and cannot be listed as a directory: {e}")))?;
            if entries.count() > 0 && !target.join(MANIFEST).is_file() {
                return Err(error(format!(
                    "exists and is not a sweep directory (no {MANIFEST}); choose another directory"
                )));
            }
        }
        remove_stale_staging(target);
        let staging = staging_path(target, "partial");
        std::fs::create_dir_all(&staging).map_err(|e| error(format!("cannot create {}: {e}", staging.display())))?;
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// Where to write the contents.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The directory the contents go to.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the contents into place, replacing an earlier sweep directory there.
    pub fn commit(mut self) -> std::io::Result<()> {
        let old = staging_path(&self.target, "old");
        let replacing = self.target.exists();
        if replacing {
            std::fs::rename(&self.target, &old)?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if replacing {
                // Put the earlier directory back; the new one stays staged for the drop to remove.
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(e);
        }
        self.committed = true;
        if replacing {
            std::fs::remove_dir_all(&old)?;
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Writes `path` through `write`, which gets a temporary path with the same
/// extension beside it; the file appears only once `write` succeeded.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> std::io::Result<()>) -> std::io::Result<()> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let temporary = path.with_file_name(format!(".partial-{}-{name}", std::process::id()));
    let result = write(&temporary).and_then(|()| std::fs::rename(&temporary, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// Writes text to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> std::io::Result<()> {
    write_atomically(path, |temporary| {
        let mut file = File::create(temporary)?;
        file.write_all(text.as_bytes())?;
        file.sync_all()
    })
}
