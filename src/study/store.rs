//! Study directories on disk. A sweep's: `sweep.json` (the manifest), `results.csv`
//! (one row per run) and `series/<run>.csv` (the per-step forces the plots need);
//! a suite's: `suite.json` and `results.csv`. Sweeps, suites, merges and generated
//! benchmarks build a directory under a temporary name and move it into place when
//! complete; single files are written to a temporary name and renamed.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use csv::StringRecord;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::files::{process_exists, staging_path};
use crate::run::{Outcome, Summary};
use crate::scene::{Scene, estimator_name};
use crate::study::plan::{Product, Shard, cell};
use crate::study::series::series_path;

pub const MANIFEST: &str = "sweep.json";
pub const SUITE_MANIFEST: &str = "suite.json";
pub const RESULTS: &str = "results.csv";
pub const SERIES: &str = "series";

/// The manifest of a study directory (a sweep's or a suite's): what merge and
/// report check before they trust the directory.
pub trait StudyManifest: Clone + Serialize + DeserializeOwned {
    /// The manifest's file name in the directory.
    const FILE: &'static str;
    /// The command that writes such directories, for messages.
    const COMMAND: &'static str;
    /// Whether the directory holds `series/<run>.csv`.
    const HAS_SERIES: bool;

    /// The runs of the whole study.
    fn total_runs(&self) -> usize;
    /// The part of the study this directory holds.
    fn shard(&self) -> Shard;
    /// Checksums of every run's files held here, in run order.
    fn digests(&self) -> &[RunDigest];
    /// The same manifest for another part of the study, with that part's checksums.
    fn with_part(&self, shard: Shard, digests: Vec<RunDigest>) -> Self;
    /// The names of the leading columns of `results.csv` (before the `--json` fields).
    fn leading_keys(&self) -> Vec<String>;
    /// The leading cells run `run` of the study has in `results.csv`.
    fn leading_cells(&self, run: usize) -> Vec<String>;
    /// What makes `other` part of a different study, if anything.
    fn difference(&self, other: &Self) -> Option<&'static str>;
    /// What is inconsistent inside the manifest: (key, reason).
    fn problem(&self) -> Option<(&'static str, String)>;
    /// The directory a merge writes by default.
    fn default_merge_out(&self) -> PathBuf;

    /// The run indices this directory holds.
    fn runs(&self) -> Vec<usize> {
        self.shard().runs(self.total_runs()).collect()
    }

    fn read(dir: &Path) -> Result<Self, InputError> {
        let path = dir.join(Self::FILE);
        let text = read_study_text(&path).map_err(|e| {
            InputError::new(
                dir,
                Self::FILE,
                format!(
                    "cannot read ({e}); is this a directory written by `mechlab {}`?",
                    Self::COMMAND
                ),
            )
        })?;
        let manifest: Self = serde_json::from_str(&text)
            .map_err(|e| InputError::new(&path, "file", format!("not a {} manifest: {e}", Self::COMMAND)))?;
        let Shard { index, count } = manifest.shard();
        if count == 0 || index >= count {
            return Err(InputError::new(
                &path,
                "shard",
                format!("{index}/{count} is not a shard"),
            ));
        }
        if let Some((key, reason)) = manifest.problem() {
            return Err(InputError::new(&path, key, reason));
        }
        Ok(manifest)
    }

    fn write(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).expect("a manifest serialises");
        std::fs::write(dir.join(Self::FILE), text + "\n")
    }
}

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

impl StudyManifest for Manifest {
    const FILE: &'static str = MANIFEST;
    const COMMAND: &'static str = "sweep";
    const HAS_SERIES: bool = true;

    fn total_runs(&self) -> usize {
        self.total_runs
    }

    fn shard(&self) -> Shard {
        self.shard
    }

    fn digests(&self) -> &[RunDigest] {
        &self.digests
    }

    fn with_part(&self, shard: Shard, digests: Vec<RunDigest>) -> Self {
        Manifest {
            shard,
            digests,
            ..self.clone()
        }
    }

    fn leading_keys(&self) -> Vec<String> {
        self.product.keys()
    }

    fn leading_cells(&self, run: usize) -> Vec<String> {
        self.product.point(run).iter().map(|o| cell(&o.value)).collect()
    }

    /// Shards and the path the scene was named by aside.
    fn difference(&self, other: &Manifest) -> Option<&'static str> {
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

    fn problem(&self) -> Option<(&'static str, String)> {
        (self.product.run_count() != Some(self.total_runs)).then(|| {
            (
                "total_runs",
                format!("{} is not the number of runs of the product", self.total_runs),
            )
        })
    }

    fn default_merge_out(&self) -> PathBuf {
        default_dir(Self::COMMAND, &self.scene_name, Shard::WHOLE)
    }
}

/// One scene of a suite as its manifest holds it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SuiteScene {
    /// The scene file as the suite found it.
    pub file: String,
    /// The scene's class (its `class` key, else its mechanism kind).
    pub class: String,
    /// FNV-1a hash of the file's text, hex: shards must have run the same files.
    pub digest: String,
}

/// What a suite directory holds (`suite.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteManifest {
    /// Names the default output directory (`suite-<name>`).
    pub name: String,
    /// Every scene of the suite in run order, also those outside this shard.
    pub scenes: Vec<SuiteScene>,
    /// The `--set` overrides applied to every scene, as given.
    pub sets: Vec<String>,
    pub mechlab_version: String,
    /// The runs held here: this shard of the scenes.
    pub shard: Shard,
    /// Checksums of every run's row, in run order: edited files are refused.
    pub digests: Vec<RunDigest>,
}

impl StudyManifest for SuiteManifest {
    const FILE: &'static str = SUITE_MANIFEST;
    const COMMAND: &'static str = "suite";
    const HAS_SERIES: bool = false;

    fn total_runs(&self) -> usize {
        self.scenes.len()
    }

    fn shard(&self) -> Shard {
        self.shard
    }

    fn digests(&self) -> &[RunDigest] {
        &self.digests
    }

    fn with_part(&self, shard: Shard, digests: Vec<RunDigest>) -> Self {
        SuiteManifest {
            shard,
            digests,
            ..self.clone()
        }
    }

    fn leading_keys(&self) -> Vec<String> {
        SUITE_KEYS.iter().map(|k| k.to_string()).collect()
    }

    fn leading_cells(&self, run: usize) -> Vec<String> {
        let scene = &self.scenes[run];
        vec![scene.file.clone(), scene.class.clone()]
    }

    /// Shards and the folder the scenes were found in aside.
    fn difference(&self, other: &SuiteManifest) -> Option<&'static str> {
        let identity = |m: &SuiteManifest| -> Vec<(String, String)> {
            m.scenes
                .iter()
                .map(|s| {
                    let name = Path::new(&s.file).file_name().unwrap_or_default();
                    (name.to_string_lossy().into_owned(), s.digest.clone())
                })
                .collect()
        };
        if identity(self) != identity(other) {
            Some("the scene list (file names or contents)")
        } else if self.sets != other.sets {
            Some("the --set overrides")
        } else if self.mechlab_version != other.mechlab_version {
            Some("the mechlab version")
        } else {
            None
        }
    }

    fn problem(&self) -> Option<(&'static str, String)> {
        self.scenes
            .is_empty()
            .then(|| ("scenes", "a suite has at least one scene".to_string()))
    }

    fn default_merge_out(&self) -> PathBuf {
        default_dir(Self::COMMAND, &self.name, Shard::WHOLE)
    }
}

/// The leading columns of a suite's `results.csv`.
pub const SUITE_KEYS: [&str; 2] = ["file", "class"];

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
    Ok(checksum([read_study_file(&series_path(dir, run))?.as_slice()]))
}

/// A file of a study directory, opened: it must be a regular file (not a device or a
/// pipe put in its place, which would never end).
pub(crate) fn open_study_file(path: &Path) -> std::io::Result<File> {
    match crate::files::regular_file_problem(path) {
        Some(reason) => Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, reason)),
        None => File::open(path),
    }
}

/// A file of a study directory, read whole.
fn read_study_file(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut open_study_file(path)?, &mut bytes)?;
    Ok(bytes)
}

/// A study directory's manifest as text: a regular file of at most [`MAX_MANIFEST_BYTES`].
fn read_study_text(path: &Path) -> std::io::Result<String> {
    open_study_file(path)?;
    crate::files::read_capped(path, MAX_MANIFEST_BYTES)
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

/// `<command>-<name>`, with `-shard-K-of-N` for a shard, in the working directory;
/// every character of the name but letters, digits, `-`, `_` and `.` replaced by
/// `_`, so that no scene name leads out of the working directory.
pub fn default_dir(command: &str, name: &str, shard: Shard) -> PathBuf {
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if shard.is_whole() {
        PathBuf::from(format!("{command}-{safe}"))
    } else {
        PathBuf::from(format!("{command}-{safe}-shard-{}-of-{}", shard.index, shard.count))
    }
}

/// What a study knows about a run beyond its `--json` summary: its index (in the
/// product, or in the suite's scene list) and the settings the report groups by,
/// whether swept or from the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunFacts {
    pub run: usize,
    /// `robot.stiffness`: one number, or the per-joint list as TOML.
    pub stiffness: String,
    pub kappa: f64,
    /// `controller.estimator.kind`.
    pub estimator: String,
    /// `controller.orientation_gain` [1/s].
    pub orientation_gain: f64,
}

impl RunFacts {
    /// The facts of run `run` of `scene`.
    pub fn of(run: usize, scene: &Scene) -> RunFacts {
        let k = &scene.robot.stiffness;
        let stiffness = if k.iter().all(|x| *x == k[0]) {
            k[0].to_string()
        } else {
            toml::Value::Array(k.iter().map(|x| toml::Value::Float(*x)).collect()).to_string()
        };
        RunFacts {
            run,
            stiffness,
            kappa: scene.controller.kappa,
            estimator: estimator_name(&scene.controller.estimator).to_string(),
            orientation_gain: scene.controller.orientation_gain,
        }
    }
}

/// A run as `results.csv` holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct FinishedRun {
    /// The leading cells: a sweep's swept values, a suite's file and class.
    pub leading: Vec<String>,
    pub summary: Summary,
    pub facts: RunFacts,
}

/// The columns of `results.csv` that report and merge read back.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct RunRecord {
    pub strategy: String,
    pub outcome: Outcome,
    pub abort_reason: Option<String>,
    pub opening: f64,
    pub time_to_open: Option<f64>,
    pub sim_time: f64,
    pub steps: u64,
    pub rms_f_perp_estimated: f64,
    pub rms_f_perp_measured: f64,
    pub peak_force_measured: f64,
    /// Absent from the results of older versions.
    #[serde(default)]
    pub rms_orientation_error: Option<f64>,
    pub run: usize,
    pub stiffness: String,
    pub kappa: f64,
    pub estimator: String,
    /// Absent from the results of older versions.
    #[serde(default)]
    pub orientation_gain: Option<f64>,
}

/// `results.csv`: the leading keys (a sweep's swept keys, a suite's file and
/// class), the `--json` fields, then the [`RunFacts`].
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    pub header: StringRecord,
    /// How many leading columns there are.
    pub swept: usize,
    pub rows: Vec<StringRecord>,
}

impl Results {
    /// The table of finished runs, in run order, under the leading columns `keys`.
    pub fn new(keys: &[String], runs: &[FinishedRun]) -> Results {
        let records: Vec<_> = runs
            .iter()
            .map(|run| (&run.leading, csv_record(&(&run.summary, &run.facts))))
            .collect();
        let header = records
            .first()
            .map(|(_, (fields, _))| keys.iter().map(String::as_str).chain(fields.iter()).collect())
            .unwrap_or_default();
        let rows = records
            .iter()
            .map(|(leading, (_, values))| leading.iter().map(String::as_str).chain(values.iter()).collect())
            .collect();
        Results {
            header,
            swept: keys.len(),
            rows,
        }
    }

    /// Reads `dir/results.csv`; `swept` is the number of leading columns.
    pub fn read(dir: &Path, swept: usize) -> Result<Results, InputError> {
        let path = dir.join(RESULTS);
        let problem = |e: &dyn std::fmt::Display| InputError::new(dir, RESULTS, format!("cannot read: {e}"));
        let mut reader = csv::Reader::from_reader(open_study_file(&path).map_err(|e| problem(&e))?);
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

    /// The leading keys.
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
        if M::HAS_SERIES {
            let series = format!("{SERIES}/{run}.csv");
            let actual =
                series_checksum(dir, run).map_err(|e| InputError::new(dir, &series, format!("cannot read: {e}")))?;
            if Some(&actual) != digest.series.as_ref() {
                return Err(InputError::new(
                    dir,
                    series,
                    format!(
                        "does not match its checksum in {}: the file was edited or cut off",
                        M::FILE
                    ),
                ));
            }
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

/// What a command's output directory holds, as its manifest lists it: a directory
/// is replaced only when its manifest is this command's and lists all it holds.
pub trait OutputListing {
    /// The manifest's file name.
    const LISTING: &'static str;
    /// The command that writes such directories, for messages.
    const WRITER: &'static str;
    /// The files (relative to the directory, the manifest included) that the
    /// manifest `text` lists, or why it is not this command's manifest.
    fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String>;
}

/// The files of a study directory: manifest, results and (a sweep's) series,
/// and the report `mechlab report` writes into it.
fn study_files<M: StudyManifest>(text: &str) -> Result<BTreeSet<PathBuf>, String> {
    let manifest: M = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let mut files: BTreeSet<PathBuf> = [M::FILE, RESULTS].iter().map(PathBuf::from).collect();
    if M::HAS_SERIES {
        files.extend(manifest.digests().iter().map(|d| series_path(Path::new(""), d.run)));
        files.extend(crate::study::report::report_files().into_iter().map(PathBuf::from));
    }
    Ok(files)
}

impl<M: StudyManifest> OutputListing for M {
    const LISTING: &'static str = M::FILE;
    const WRITER: &'static str = M::COMMAND;
    fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String> {
        study_files::<M>(text)
    }
}

/// Every entry under `dir` (files, links and folders), relative to it, folders after their contents.
fn entries(dir: &Path) -> std::io::Result<Vec<(PathBuf, bool)>> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = PathBuf::from(entry.file_name());
        if entry.file_type()?.is_dir() {
            found.extend(entries(&entry.path())?.into_iter().map(|(p, d)| (name.join(p), d)));
            found.push((name, true));
        } else {
            found.push((name, false));
        }
    }
    Ok(found)
}

/// The entries of `dir` that `listed` does not account for: files not listed,
/// folders that hold no listed file.
fn foreign(dir: &Path, listed: &BTreeSet<PathBuf>) -> std::io::Result<Vec<PathBuf>> {
    Ok(entries(dir)?
        .into_iter()
        .filter(|(path, folder)| {
            if *folder {
                !listed.iter().any(|file| file.starts_with(path))
            } else {
                !listed.contains(path)
            }
        })
        .map(|(path, _)| path)
        .collect())
}

/// Removes the files of `dir` that `listed` names, then its folders that are left
/// empty: what another process added stays. Whether `dir` is gone.
fn remove_listed(dir: &Path, listed: &BTreeSet<PathBuf>) -> std::io::Result<bool> {
    for (path, folder) in entries(dir)? {
        if folder {
            let _ = std::fs::remove_dir(dir.join(path));
        } else if listed.contains(&path) {
            std::fs::remove_file(dir.join(path))?;
        }
    }
    Ok(std::fs::remove_dir(dir).is_ok())
}

/// The largest manifest read to decide whether a directory may be replaced [bytes]
/// (64 MiB: the checksums of about half a million runs).
const MAX_MANIFEST_BYTES: u64 = 64 << 20;

/// The files an earlier output at `dir` lists, or why it is not one to replace.
fn earlier_output<L: OutputListing>(dir: &Path) -> Result<BTreeSet<PathBuf>, String> {
    let manifest = dir.join(L::LISTING);
    if !manifest.is_file() {
        return Err(format!(
            "exists and is not an earlier output of this command (no {}); choose another directory",
            L::LISTING
        ));
    }
    let text = read_study_text(&manifest).map_err(|e| {
        format!(
            "exists and its {} cannot be read ({e}); choose another directory",
            L::LISTING
        )
    })?;
    L::listed_files(&text).map_err(|e| {
        format!(
            "exists and its {} is not a manifest of `mechlab {}` ({e}); choose another directory",
            L::LISTING,
            L::WRITER
        )
    })
}

/// At most this many unexpected files are named in a refusal.
const FOREIGN_SHOWN: usize = 5;

/// A folder opened to hold an exclusive lock on it (released when dropped or
/// when the process ends, however it ends).
fn lock_folder(dir: &Path, wait: bool) -> std::io::Result<Option<File>> {
    let folder = File::open(dir)?;
    if wait {
        folder.lock()?;
        return Ok(Some(folder));
    }
    match folder.try_lock() {
        Ok(()) => Ok(Some(folder)),
        Err(std::fs::TryLockError::WouldBlock) => Ok(None),
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

/// A study directory being written under a temporary name beside its target.
/// Dropped without [`StagedDir::commit`], it leaves nothing behind. The staging
/// folder is locked while it lives: a second process that stages the same
/// target meanwhile is refused, and one nobody locks whose process is gone is stale.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    /// The files the earlier output at `target` lists, if there is one (a commit removes those only).
    replaced: BTreeSet<PathBuf>,
    /// The lock on the staging folder.
    _lock: File,
    committed: bool,
}

impl StagedDir {
    /// Starts writing `target`, which must be absent, empty or an earlier output
    /// of the same command (its manifest, `L::LISTING`, lists everything in it; the
    /// commit replaces it). `flag` names the option it came from.
    pub fn create<L: OutputListing>(target: &Path, flag: &str) -> Result<StagedDir, InputError> {
        let error = |reason: String| InputError::new(target, flag, reason);
        let name = target
            .file_name()
            .ok_or_else(|| error("must name a directory (not `.`, `..` or `/`)".to_string()))?;
        let mut replaced = BTreeSet::new();
        if let Ok(meta) = target.symlink_metadata() {
            if !meta.is_dir() {
                return Err(error("exists and is not a directory; choose another directory".into()));
            }
            let listing = entries(target).map_err(|e| error(format!("exists and cannot be listed: {e}")))?;
            if !listing.is_empty() {
                replaced = earlier_output::<L>(target).map_err(error)?;
                let unknown = foreign(target, &replaced).map_err(|e| error(format!("cannot be listed: {e}")))?;
                if !unknown.is_empty() {
                    let shown: Vec<String> = unknown
                        .iter()
                        .take(FOREIGN_SHOWN)
                        .map(|p| p.display().to_string())
                        .collect();
                    let more = unknown.len().saturating_sub(FOREIGN_SHOWN);
                    let more = if more > 0 {
                        format!(" and {more} more")
                    } else {
                        String::new()
                    };
                    return Err(error(format!(
                        "is an earlier output of `mechlab {}` but also holds what its {} does not list: {}{more}; \
                         move them away or choose another directory",
                        L::WRITER,
                        L::LISTING,
                        shown.join(", ")
                    )));
                }
            }
        }
        let folder = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        std::fs::create_dir_all(folder).map_err(|e| error(format!("cannot create {}: {e}", folder.display())))?;
        // One process at a time looks at and adds staging folders beside the target.
        let _claim = lock_folder(folder, true).map_err(|e| error(format!("cannot lock {}: {e}", folder.display())))?;
        let prefix = format!(".{}.", name.to_string_lossy());
        let siblings =
            std::fs::read_dir(folder).map_err(|e| error(format!("cannot list {}: {e}", folder.display())))?;
        for entry in siblings.flatten() {
            let file = entry.file_name().to_string_lossy().into_owned();
            let Some(what) = file.strip_prefix(&prefix) else {
                continue;
            };
            let path = entry.path();
            if !entry.file_type().is_ok_and(|t| t.is_dir()) {
                continue;
            }
            let (kind, pid) = what.split_once('-').unwrap_or((what, ""));
            let alive = pid.parse::<i32>().map_or(true, process_exists);
            match kind {
                "partial" => match lock_folder(&path, false) {
                    Ok(None) => {
                        return Err(error(format!(
                            "another mechlab process is writing it now (into {}); wait for it to finish or choose \
                             another directory",
                            path.display()
                        )));
                    }
                    Ok(Some(unlocked)) if !alive => {
                        drop(unlocked);
                        let _ = std::fs::remove_dir_all(&path);
                    }
                    _ => {}
                },
                // An earlier output a killed commit left: what its manifest lists, and empty folders.
                "old" if !alive => {
                    let _ = remove_listed(&path, &earlier_output::<L>(&path).unwrap_or_default());
                }
                _ => {}
            }
        }
        let staging = staging_path(target, "partial");
        std::fs::create_dir(&staging).map_err(|e| error(format!("cannot create {}: {e}", staging.display())))?;
        let lock = lock_folder(&staging, false)
            .ok()
            .flatten()
            .ok_or_else(|| error(format!("cannot lock {}", staging.display())))?;
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            replaced,
            _lock: lock,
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

    /// Moves the contents into place, replacing an earlier output there (its
    /// listed files; anything added to it since stays in `.<name>.old-<pid>`).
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
        if replacing && !remove_listed(&old, &self.replaced)? {
            eprintln!(
                "note: {} held files added while this command ran; they are kept in {}",
                self.target.display(),
                old.display()
            );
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
