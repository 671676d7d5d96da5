//! `mechlab suite`: many scenes (files, or every `*.toml` of a folder), all
//! validated first, then run in parallel into a suite directory, with a summary
//! per class of mechanism.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use rayon::prelude::*;

use crate::commands::{EXIT_INPUT, emit, interrupt_flag, interrupted_exit_code, parse_overrides, report_input_error};
use crate::error::InputError;
use crate::files::regular_file_problem;
use crate::run::{NoObserver, Outcome, run};
use crate::scene::{MechanismKind, Scene, apply_overrides, parse_toml, read_text};
use crate::setup::AnySetup;
use crate::study::batch::{StudyError, commit_study, cores, exit_code, parse_shard, run_parallel, thread_pool};
use crate::study::report::pool;
use crate::study::store::{
    FinishedRun, RESULTS, RunFacts, RunRecord, StagedDir, StudyManifest, SuiteDir, SuiteManifest, SuiteScene, checksum,
    default_dir,
};
use crate::study::table::{Align, Table};
use crate::with_setup;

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
    /// `--shard K/N`
    pub shard: Option<String>,
}

/// What an error in the options of `suite` (not in one of its scenes) names as its file.
const COMMAND_LINE: &str = "command line";

/// At most this many invalid scenes are reported one by one.
const ERRORS_SHOWN: usize = 20;

/// One scene of the suite, set up.
struct PlannedScene {
    run: usize,
    file: String,
    class: String,
    setup: AnySetup,
}

/// `mechlab suite`: returns the exit code.
pub fn suite_command(args: &SuiteArgs) -> i32 {
    // From here on a signal ends the suite cleanly instead of killing it.
    let interrupt = interrupt_flag();
    let files = match scene_files(&args.inputs) {
        Ok(files) => files,
        Err(e) => return report_input_error(&e),
    };
    let first = files[0].clone();
    let shard = match parse_shard(Path::new(COMMAND_LINE), args.shard.as_deref(), files.len()) {
        Ok(shard) => shard,
        Err(e) => return report_input_error(&e),
    };
    let overrides = match parse_overrides(&first, &args.sets) {
        Ok(overrides) => overrides,
        Err(e) => return report_input_error(&e),
    };
    // Every scene is validated, also outside this shard: all shards fail alike.
    // Validation is all computation: more threads than cores would not help it.
    let checked: Vec<Result<Option<(SuiteScene, AnySetup)>, InputError>> =
        thread_pool(args.jobs, cores()).install(|| {
            files
                .par_iter()
                .map(|path| {
                    if interrupt.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                    let text = read_text(path)?;
                    let mut table = parse_toml(path, &text)?;
                    apply_overrides(path, &mut table, &overrides)?;
                    let setup = AnySetup::new(Scene::from_table(path, &table)?)?;
                    let scene = SuiteScene {
                        file: path.display().to_string(),
                        class: class_of(setup.scene()),
                        digest: checksum([text.as_bytes()]),
                    };
                    Ok(Some((scene, setup)))
                })
                .collect()
        });
    let errors: Vec<&InputError> = checked.iter().filter_map(|c| c.as_ref().err()).collect();
    if !errors.is_empty() {
        for e in errors.iter().take(ERRORS_SHOWN) {
            report_input_error(e);
        }
        if errors.len() > ERRORS_SHOWN {
            eprintln!("... and {} more invalid scenes", errors.len() - ERRORS_SHOWN);
        }
        eprintln!("{} of {} scenes are invalid: nothing run", errors.len(), files.len());
        return EXIT_INPUT;
    }
    if interrupt.load(Ordering::SeqCst) {
        eprintln!("interrupted while validating the scenes: nothing written");
        return interrupted_exit_code();
    }
    let mut scenes = Vec::new();
    let mut planned = Vec::new();
    let checked = checked
        .into_iter()
        .map(|c| c.expect("no errors").expect("not interrupted"));
    for (run, (scene, setup)) in checked.enumerate() {
        if run % shard.count == shard.index {
            planned.push(PlannedScene {
                run,
                file: scene.file.clone(),
                class: scene.class.clone(),
                setup,
            });
        }
        scenes.push(scene);
    }
    let manifest = SuiteManifest {
        name: input_name(&args.inputs[0]),
        scenes,
        sets: args.sets.clone(),
        mechlab_version: env!("CARGO_PKG_VERSION").to_string(),
        shard,
        digests: Vec::new(),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_dir(SuiteManifest::COMMAND, &manifest.name, shard));
    let staged = match StagedDir::create::<SuiteManifest>(&out, "--out") {
        Ok(staged) => staged,
        Err(e) => return report_input_error(&e),
    };
    let finished = thread_pool(args.jobs, planned.len()).install(|| {
        run_parallel(&planned, "suite", interrupt, |scene| {
            let summary = with_setup!(&scene.setup, s => run(s, &mut NoObserver, Some(interrupt)))?;
            Ok(FinishedRun {
                leading: vec![scene.file.clone(), scene.class.clone()],
                summary,
                facts: RunFacts::of(scene.run, scene.setup.scene()),
            })
        })
    });
    let finished = match finished {
        Ok(finished) => finished,
        Err(e) => return StudyError::cannot_write(&out, &e).report(),
    };
    if interrupt.load(Ordering::SeqCst) {
        eprintln!("interrupted: nothing written to {}", out.display());
        return interrupted_exit_code();
    }
    if let Err(e) = commit_study(staged, &manifest, &finished) {
        return StudyError::cannot_write(&out, &e).report();
    }
    match SuiteDir::open(&out) {
        Ok(dir) => print_suite(&dir),
        Err(e) => return report_input_error(&e),
    }
    exit_code(&finished)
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

/// The value at fraction `p` of sorted `values` (nearest rank); `None` if empty.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let rank = (p * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted.get(rank - 1).copied()
}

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
            format!(
                "- {} ({}): {} at opening {:.4} after {:.2} s{}",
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
