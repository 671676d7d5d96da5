//! `mechlab compare A B`: two suites (or two sweeps) over the same scenes,
//! paired scene by scene (a sweep's runs by the swept values both share): the
//! outcomes side by side, the scenes where only one opened, and paired tests of
//! the differences per class. Markdown on stdout and in `compare.md`, a CSV
//! file of every table, all in a staged output directory.

mod tables;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::exit::{Exit, report_input_error, report_output_error};
use crate::files::{OutputListing, StagedDir};
use crate::study::plan::cell;
use crate::study::store::{
    RunRecord, SUITE_MANIFEST, StudyDir, StudyManifest, SuiteDir, SweepDir, not_a_study, safe_name,
};

/// The compare directory's manifest.
pub const COMPARE_MANIFEST: &str = "compare.json";
/// The markdown of a comparison.
pub const COMPARE_REPORT: &str = "compare.md";

/// Options of `mechlab compare`.
#[derive(Clone, Debug, Default)]
pub struct CompareArgs {
    pub a: PathBuf,
    pub b: PathBuf,
    /// Default: `compare-<A>-vs-<B>` in the working directory.
    pub out: Option<PathBuf>,
}

/// One of the two studies.
pub enum Side {
    Sweep(SweepDir),
    Suite(SuiteDir),
}

impl Side {
    /// Opens a whole sweep or suite directory.
    pub fn open(dir: &Path) -> Result<Side, InputError> {
        if let Some(e) = not_a_study(dir) {
            return Err(e);
        }
        let side = if dir.join(SUITE_MANIFEST).is_file() {
            Side::Suite(StudyDir::open(dir)?)
        } else {
            Side::Sweep(StudyDir::open(dir)?)
        };
        let (shard, file, held, total) = match &side {
            Side::Sweep(d) => (
                d.manifest.shard,
                d.manifest.file(),
                d.records.len(),
                d.manifest.total_runs,
            ),
            Side::Suite(d) => (
                d.manifest.shard,
                d.manifest.file(),
                d.records.len(),
                d.manifest.scenes.len(),
            ),
        };
        if !shard.is_whole() {
            return Err(InputError::new(
                dir,
                file,
                format!("holds shard {shard} only ({held} of {total} runs); `mechlab merge` the shards first"),
            ));
        }
        Ok(side)
    }

    pub fn records(&self) -> &[RunRecord] {
        match self {
            Side::Sweep(d) => &d.records,
            Side::Suite(d) => &d.records,
        }
    }

    pub fn path(&self) -> &Path {
        match self {
            Side::Sweep(d) => &d.path,
            Side::Suite(d) => &d.path,
        }
    }

    /// "sweep of door" or "suite gen77", for the report.
    pub fn describe(&self) -> String {
        match self {
            Side::Sweep(d) => format!("sweep of {}", d.manifest.scene_name),
            Side::Suite(d) => {
                let sets = d.manifest.sets.join(", ");
                let sets = if sets.is_empty() {
                    String::new()
                } else {
                    format!(", --set {sets}")
                };
                format!("suite {}{sets}", d.manifest.name)
            }
        }
    }
}

/// The file name of a study's manifest, for messages.
trait ManifestFile {
    fn file(&self) -> &'static str;
}

impl<M: StudyManifest> ManifestFile for M {
    fn file(&self) -> &'static str {
        M::FILE
    }
}

/// One scene (or run) in both studies.
#[derive(Clone, Debug, PartialEq)]
pub struct Pair {
    pub class: String,
    pub label: String,
    /// Indices into the records of A and of B.
    pub a: usize,
    pub b: usize,
}

/// Pairs the runs of two studies over the same scenes, or says why they are not.
pub fn pair(a: &Side, b: &Side) -> Result<Vec<Pair>, InputError> {
    match (a, b) {
        (Side::Suite(a), Side::Suite(b)) => pair_suites(a, b),
        (Side::Sweep(a), Side::Sweep(b)) => pair_sweeps(a, b),
        (Side::Sweep(_), Side::Suite(s)) | (Side::Suite(s), Side::Sweep(_)) => Err(InputError::new(
            &s.path,
            SUITE_MANIFEST,
            "is a suite, the other study a sweep: compare two suites or two sweeps over the same scenes",
        )),
    }
}

/// A suite's scenes by file name and contents, each with its runs in order.
fn scene_index(dir: &SuiteDir) -> BTreeMap<(String, String), Vec<usize>> {
    let mut index: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
    for (i, record) in dir.records.iter().enumerate() {
        let scene = &dir.manifest.scenes[record.run];
        let name = Path::new(&scene.file).file_name().unwrap_or_default();
        index
            .entry((name.to_string_lossy().into_owned(), scene.digest.clone()))
            .or_default()
            .push(i);
    }
    index
}

fn pair_suites(a: &SuiteDir, b: &SuiteDir) -> Result<Vec<Pair>, InputError> {
    let (in_a, in_b) = (scene_index(a), scene_index(b));
    let mismatch = |(name, _): &(String, String), has: &SuiteDir, lacks: &SuiteDir| {
        let other = if in_a.keys().chain(in_b.keys()).filter(|k| &k.0 == name).count() > 1 {
            "with other contents"
        } else {
            "at all"
        };
        InputError::new(
            &b.path,
            format!("{SUITE_MANIFEST}: scenes"),
            format!(
                "the suites are not over the same scenes: {} has {name}, {} does not ({other})",
                has.path.display(),
                lacks.path.display()
            ),
        )
    };
    for (key, runs) in &in_a {
        if in_b.get(key).map(Vec::len) != Some(runs.len()) {
            return Err(mismatch(key, a, b));
        }
    }
    if let Some(key) = in_b.keys().find(|k| !in_a.contains_key(*k)) {
        return Err(mismatch(key, b, a));
    }
    let mut pairs = Vec::new();
    for (key, runs) in &in_a {
        for (&ia, &ib) in runs.iter().zip(&in_b[key]) {
            let scene = &a.manifest.scenes[a.records[ia].run];
            let stem = Path::new(&key.0).file_stem().unwrap_or_default();
            pairs.push(Pair {
                class: scene.class.clone(),
                label: stem.to_string_lossy().into_owned(),
                a: ia,
                b: ib,
            });
        }
    }
    pairs.sort_by_key(|p| a.records[p.a].run);
    Ok(pairs)
}

/// A sweep's scene without its `[sweep]` table.
fn scene_without_sweep(dir: &SweepDir) -> Option<toml::Table> {
    let mut table: toml::Table = dir.manifest.scene_toml.parse().ok()?;
    table.remove("sweep");
    Some(table)
}

fn pair_sweeps(a: &SweepDir, b: &SweepDir) -> Result<Vec<Pair>, InputError> {
    let problem = |key: &str, reason: String| InputError::new(&b.path, format!("sweep.json: {key}"), reason);
    if scene_without_sweep(a).is_none() || scene_without_sweep(a) != scene_without_sweep(b) {
        return Err(problem(
            "scene_toml",
            format!(
                "the sweeps are not of the same scene ({} of {}, {} of {}; their [sweep] tables aside)",
                a.path.display(),
                a.manifest.scene,
                b.path.display(),
                b.manifest.scene
            ),
        ));
    }
    let (keys_a, keys_b) = (a.manifest.product.keys(), b.manifest.product.keys());
    let common: Vec<&String> = keys_a.iter().filter(|k| keys_b.contains(k)).collect();
    let cells = |dir: &SweepDir, keys: &[String], run: usize| -> Vec<String> {
        let point = dir.manifest.product.point(run);
        common
            .iter()
            .map(|k| {
                point[keys.iter().position(|x| x == *k).expect("a common key")]
                    .value
                    .clone()
            })
            .map(|v| cell(&v))
            .collect()
    };
    let index = |dir: &SweepDir, keys: &[String]| {
        let mut index: BTreeMap<Vec<String>, Vec<usize>> = BTreeMap::new();
        for (i, r) in dir.records.iter().enumerate() {
            index.entry(cells(dir, keys, r.run)).or_default().push(i);
        }
        index
    };
    let (in_a, in_b) = (index(a, &keys_a), index(b, &keys_b));
    let shared = if common.is_empty() {
        "none".to_string()
    } else {
        common.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(", ")
    };
    let one_to_one = in_a.len() == in_b.len()
        && in_a
            .iter()
            .all(|(values, runs)| runs.len() == 1 && in_b.get(values).is_some_and(|r| r.len() == 1));
    if !one_to_one {
        return Err(problem(
            "product",
            format!(
                "the runs do not pair one to one on the keys both sweeps sweep ({shared}): {} has {} runs in {} \
                 combinations of them, {} has {} runs in {}",
                a.path.display(),
                a.records.len(),
                in_a.len(),
                b.path.display(),
                b.records.len(),
                in_b.len()
            ),
        ));
    }
    let mut pairs: Vec<Pair> = in_a
        .iter()
        .map(|(values, runs)| {
            let label: Vec<String> = common.iter().zip(values).map(|(k, v)| format!("{k}={v}")).collect();
            Pair {
                class: "all".to_string(),
                label: format!("run {}: {}", a.records[runs[0]].run, label.join(", ")),
                a: runs[0],
                b: in_b[values][0],
            }
        })
        .collect();
    pairs.sort_by_key(|p| a.records[p.a].run);
    Ok(pairs)
}

/// `compare.json`: the two studies and the files written.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CompareManifest {
    pub a: String,
    pub b: String,
    pub files: Vec<String>,
}

impl OutputListing for CompareManifest {
    const LISTING: &'static str = COMPARE_MANIFEST;
    const WRITER: &'static str = "compare";
    fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String> {
        let manifest: CompareManifest = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if let Some(bad) = manifest
            .files
            .iter()
            .find(|f| f.contains(['/', '\\']) || f.starts_with('.'))
        {
            return Err(format!("lists `{bad}`, not a file of the directory"));
        }
        Ok(std::iter::once(COMPARE_MANIFEST.to_string())
            .chain(manifest.files)
            .map(PathBuf::from)
            .collect())
    }
}

/// The last part of a path, for the default output directory.
fn stem(path: &Path) -> String {
    let name = path.file_name().unwrap_or(path.as_os_str()).to_string_lossy();
    safe_name(&name)
}

/// `mechlab compare`.
pub fn compare_command(args: &CompareArgs) -> Exit {
    let sides = Side::open(&args.a).and_then(|a| Side::open(&args.b).map(|b| (a, b)));
    let (a, b) = match sides {
        Ok(sides) => sides,
        Err(e) => return report_input_error(&e),
    };
    let pairs = match pair(&a, &b) {
        Ok(pairs) => pairs,
        Err(e) => return report_input_error(&e),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("compare-{}-vs-{}", stem(&args.a), stem(&args.b))));
    let staged = match StagedDir::create::<CompareManifest>(&out, "--out") {
        Ok(staged) => staged,
        Err(e) => return report_input_error(&e),
    };
    let (markdown, files) = tables::render(&a, &b, &pairs);
    let manifest = CompareManifest {
        a: args.a.display().to_string(),
        b: args.b.display().to_string(),
        files: std::iter::once(COMPARE_REPORT.to_string())
            .chain(files.iter().map(|(name, _)| name.clone()))
            .collect(),
    };
    let text = serde_json::to_string_pretty(&manifest).expect("a manifest serialises") + "\n";
    let written = std::fs::write(staged.path().join(COMPARE_REPORT), &markdown)
        .and_then(|()| {
            files
                .iter()
                .try_for_each(|(name, bytes)| std::fs::write(staged.path().join(name), bytes))
        })
        .and_then(|()| std::fs::write(staged.path().join(COMPARE_MANIFEST), text))
        .and_then(|()| staged.commit());
    if let Err(e) = written {
        return report_output_error(&InputError::new(&out, "--out", format!("cannot write: {e}")));
    }
    print!("{markdown}");
    Exit::Done
}
