//! `mechlab suite`: many scenes (files, or every `*.toml` of a folder), all
//! validated first, then run in parallel into a suite directory
//! ([`crate::study::pipeline`]), with a summary per class of mechanism.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use crate::commands::parse_overrides;
use crate::error::InputError;
use crate::exit::{Exit, emit};
use crate::files::regular_file_problem;
use crate::run::Outcome;
use crate::scene::{MechanismKind, Override, Scene, apply_overrides, parse_toml, read_text};
use crate::setup::AnySetup;
use crate::study::compare::pool;
use crate::study::pipeline::{Plan, PlannedRun, Study, StudyError, check_all, check_shard, run_study};
use crate::study::plan::Shard;
use crate::study::store::{RESULTS, RunRecord, SuiteDir, SuiteManifest, SuiteScene, checksum};
use crate::study::table::{Align, Table};

/// Options of `mechlab suite`.
#[derive(Clone, Debug, Default)]
pub struct SuiteArgs {
    /// Scene files and folders of scene files.
    pub inputs: Vec<PathBuf>,
    /// Parallel runs; `None`: one per core (never more than the scenes).
    pub jobs: Option<usize>,
    pub out: Option<PathBuf>,
    /// `--set KEY=VALUE`, applied to every scene.
    pub sets: Vec<String>,
    pub shard: Option<Shard>,
    /// `--series-every N`: write `series/<run>.csv` with a row every N steps.
    pub series_every: Option<u64>,
}

/// What an error in the options of `suite` (not in one of its scenes) names as its file.
pub const COMMAND_LINE: &str = "command line";

/// `mechlab suite`.
pub fn suite_command(args: &SuiteArgs) -> Exit {
    run_study(args, args.jobs, args.out.as_deref())
}

impl Study for SuiteArgs {
    type Manifest = SuiteManifest;
    const UNITS: &'static str = "scenes";

    /// Every scene is validated, and every invalid one reported.
    fn plan(&self, interrupt: &AtomicBool) -> Result<Plan<SuiteManifest>, StudyError> {
        let files = scene_files(&self.inputs)?;
        let shard = check_shard(Path::new(COMMAND_LINE), self.shard, files.len())?;
        let overrides = parse_overrides(&files[0], &self.sets)?;
        let checked = check_all(files.len(), interrupt, |i| check_scene(&files[i], &overrides));
        let errors: Vec<InputError> = checked.iter().filter_map(|c| c.as_ref().err().cloned()).collect();
        if !errors.is_empty() {
            return Err(StudyError::Scenes {
                errors,
                total: files.len(),
            });
        }
        let mut scenes = Vec::new();
        let mut runs = Vec::new();
        for (run, checked) in checked.into_iter().enumerate() {
            let Some((scene, setup)) = checked.expect("no errors") else {
                continue;
            };
            if shard.holds(run) {
                let leading = vec![scene.file.clone(), scene.class.clone()];
                runs.push(PlannedRun { run, leading, setup });
            }
            scenes.push(scene);
        }
        let manifest = SuiteManifest {
            name: input_name(&self.inputs[0]),
            scenes,
            sets: self.sets.clone(),
            series_every: self.series_every,
            mechlab_version: env!("CARGO_PKG_VERSION").to_string(),
            shard,
            digests: Vec::new(),
        };
        Ok(Plan { manifest, runs })
    }

    fn print(dir: &SuiteDir) {
        print_suite(dir);
    }
}

/// A scene of the suite, read, overridden and set up.
fn check_scene(path: &Path, overrides: &[Override]) -> Result<(SuiteScene, AnySetup), InputError> {
    let text = read_text(path)?;
    let mut table = parse_toml(path, &text)?;
    apply_overrides(path, &mut table, overrides)?;
    let setup = AnySetup::new(Scene::from_table(path, &table)?)?;
    crate::commands::warn(path, &setup);
    let scene = SuiteScene {
        file: path.display().to_string(),
        class: class_of(setup.scene()),
        digest: checksum([text.as_bytes()]),
    };
    Ok((scene, setup))
}

/// The scene files: each file as given, each folder's `*.toml` files by name.
fn scene_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, InputError> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let listing = std::fs::read_dir(input)
                .map_err(|e| InputError::new(input, "file", format!("cannot list the folder: {e}")))?;
            let mut found: Vec<PathBuf> = listing
                .filter_map(|entry| entry.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect();
            if let Some((path, reason)) = found
                .iter()
                .find_map(|p| regular_file_problem(p).map(|reason| (p, reason)))
            {
                return Err(InputError::new(
                    path,
                    "file",
                    format!("{reason}: a *.toml entry of the folder must be a scene file"),
                ));
            }
            if found.is_empty() {
                return Err(InputError::new(
                    input,
                    "file",
                    "the folder holds no scene files (*.toml)",
                ));
            }
            found.sort();
            files.extend(found);
        } else if input.is_file() {
            files.push(input.clone());
        } else {
            return Err(InputError::new(input, "file", "no such scene file or folder"));
        }
    }
    let mut seen = BTreeSet::new();
    if let Some(file) = files.iter().find(|file| !seen.insert(*file)) {
        return Err(InputError::new(file, "file", "given more than once"));
    }
    Ok(files)
}

/// The class of a scene: its `class` key, else its mechanism kind.
pub fn class_of(scene: &Scene) -> String {
    match (&scene.class, scene.mechanism.kind) {
        (Some(class), _) => class.clone(),
        (None, MechanismKind::Prismatic) => "prismatic".to_string(),
        (None, MechanismKind::Revolute { .. }) => "revolute".to_string(),
    }
}

/// The last component of the first input, for the default output directory.
fn input_name(input: &Path) -> String {
    input
        .file_stem()
        .map_or_else(|| "scenes".to_string(), |s| s.to_string_lossy().into_owned())
}

pub use crate::study::stats::percentile;

/// Prints the summary of a suite directory: a line per class and overall, then
/// every scene that did not open with its reason.
pub fn print_suite(dir: &SuiteDir) {
    let column = |name: &str| {
        dir.results
            .column(name)
            .unwrap_or_else(|| panic!("a suite's results have a {name} column"))
    };
    let (file, class, outcome) = (column("file"), column("class"), column("outcome"));
    let mut by_class: BTreeMap<&str, Vec<&RunRecord>> = BTreeMap::new();
    for (row, record) in dir.results.rows.iter().zip(&dir.records) {
        by_class.entry(&row[class]).or_default().push(record);
    }
    let mut table = Table::new()
        .column("class", Align::Left)
        .column("scenes", Align::Right)
        .column("opened", Align::Right)
        .column("opened %", Align::Right)
        .column("time to open median [s]", Align::Right)
        .column("p95 [s]", Align::Right)
        .column("peak force median [N]", Align::Right)
        .column("max [N]", Align::Right)
        .column("RMS f_perp est. [N]", Align::Right)
        .column("RMS f_perp meas. [N]", Align::Right);
    for (name, records) in &by_class {
        table.row(summary_cells(name, records));
    }
    table.row(summary_cells("all", &dir.records.iter().collect::<Vec<_>>()));
    let mut text = table.render();
    let failures: Vec<String> = dir
        .results
        .rows
        .iter()
        .zip(&dir.records)
        .filter(|(_, r)| r.outcome != Outcome::Opened)
        .map(|(row, r)| {
            let progress = match (r.final_speed, r.final_pull) {
                (Some(speed), Some(pull)) => format!(" (final speed {:.1} mm/s, pull {pull:.1} N)", speed * 1e3),
                _ => String::new(),
            };
            format!(
                "- {} ({}): {} at opening {:.4} after {:.2} s{progress}{}",
                &row[file],
                &row[class],
                &row[outcome],
                r.opening,
                r.sim_time,
                r.abort_reason
                    .as_ref()
                    .map(|reason| format!(": {reason}"))
                    .unwrap_or_default()
            )
        })
        .collect();
    if !failures.is_empty() {
        text += &format!("\nnot opened ({}):\n{}\n", failures.len(), failures.join("\n"));
    }
    let shard = dir.manifest.shard;
    let part = if shard.is_whole() {
        String::new()
    } else {
        format!(" (shard {shard} of {} scenes)", dir.manifest.scenes.len())
    };
    let opened = dir.records.len() - failures.len();
    text += &format!(
        "\n{} scenes{part}, {opened} opened; results in {}",
        dir.records.len(),
        dir.path.join(RESULTS).display()
    );
    emit(&text);
}

/// One line of the summary: the runs of one class (or all).
fn summary_cells(name: &str, records: &[&RunRecord]) -> Vec<String> {
    let opened: Vec<&&RunRecord> = records.iter().filter(|r| r.outcome == Outcome::Opened).collect();
    let sorted = |values: Vec<f64>| {
        let mut values = values;
        values.sort_by(f64::total_cmp);
        values
    };
    let times = sorted(opened.iter().filter_map(|r| r.time_to_open).collect());
    let peaks = sorted(records.iter().map(|r| r.peak_force_measured).collect());
    let show = |value: Option<f64>, digits: usize| value.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"));
    let pooled = pool(records.iter().copied());
    vec![
        name.to_string(),
        records.len().to_string(),
        opened.len().to_string(),
        format!("{:.1}", 100.0 * opened.len() as f64 / records.len().max(1) as f64),
        show(percentile(&times, 0.5), 2),
        show(percentile(&times, 0.95), 2),
        show(percentile(&peaks, 0.5), 2),
        show(peaks.last().copied(), 2),
        show(pooled.map(|p| p.estimated), 3),
        show(pooled.map(|p| p.measured), 3),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let values: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&values, 0.5), Some(10.0));
        assert_eq!(percentile(&values, 0.95), Some(19.0));
        assert_eq!(percentile(&values, 1.0), Some(20.0));
        assert_eq!(percentile(&[3.0], 0.95), Some(3.0));
        assert_eq!(percentile(&[], 0.5), None);
    }
}
