//! `mechlab sweep`: every run of the product, validated first, then simulated in
//! parallel into a sweep directory.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use toml::Table as TomlTable;

use crate::commands::{interrupt_flag, interrupted_exit_code, report_input_error};
use crate::error::InputError;
use crate::run::{Outcome, run};
use crate::scene::{Override, Scene, apply_overrides, parse_toml, read_text};
use crate::setup::AnySetup;
use crate::study::batch::{StudyError, commit_study, cores, exit_code, parse_shard, run_parallel, thread_pool};
use crate::study::plan::{Axis, MAX_RUNS, Product, cell, describe_point};
use crate::study::series::SeriesWriter;
use crate::study::store::{FinishedRun, Manifest, RESULTS, RunFacts, StagedDir, StudyManifest, SweepDir, default_dir};
use crate::study::table::{Align, Table};
use crate::with_setup;

/// Options of `mechlab sweep`.
#[derive(Clone, Debug, Default)]
pub struct SweepArgs {
    pub scene: PathBuf,
    /// `--over KEY=V1,V2,...`
    pub overs: Vec<String>,
    /// Parallel runs; `None`: one per core.
    pub jobs: Option<usize>,
    pub out: Option<PathBuf>,
    /// `--shard K/N`
    pub shard: Option<String>,
}

/// One run of the sweep, set up.
struct PlannedRun {
    run: usize,
    point: Vec<Override>,
    setup: AnySetup,
}

/// A sweep checked in full: nothing about it can be invalid input any more.
struct Plan {
    manifest: Manifest,
    runs: Vec<PlannedRun>,
}

/// `mechlab sweep`: returns the exit code.
pub fn sweep_command(args: &SweepArgs) -> i32 {
    // From here on a signal ends the sweep cleanly instead of killing it.
    let interrupt = interrupt_flag();
    // Validation is all computation: more threads than cores would not help it.
    let plan = match thread_pool(args.jobs, cores()).install(|| plan(args, interrupt)) {
        Ok(plan) => plan,
        Err(e) => return report_input_error(&e),
    };
    if interrupt.load(Ordering::SeqCst) {
        eprintln!("interrupted while validating the runs: nothing written");
        return interrupted_exit_code();
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_dir(Manifest::COMMAND, &plan.manifest.scene_name, plan.manifest.shard));
    let staged = match StagedDir::create::<Manifest>(&out, "--out") {
        Ok(staged) => staged,
        Err(e) => return report_input_error(&e),
    };
    let pool = thread_pool(args.jobs, plan.runs.len());
    let finished = match pool.install(|| execute(&plan, staged.path(), interrupt)) {
        Ok(finished) => finished,
        Err(e) => return StudyError::cannot_write(&out, &e).report(),
    };
    if interrupt.load(Ordering::SeqCst) {
        eprintln!("interrupted: nothing written to {}", out.display());
        return interrupted_exit_code();
    }
    if let Err(e) = commit_study(staged, &plan.manifest, &finished) {
        return StudyError::cannot_write(&out, &e).report();
    }
    match SweepDir::open(&out) {
        Ok(dir) => print_runs(&dir),
        Err(e) => return report_input_error(&e),
    }
    exit_code(&finished)
}

/// Reads the scene and the options, and sets up every run of the product (the
/// runs left after an interrupt are not set up).
fn plan(args: &SweepArgs, interrupt: &AtomicBool) -> Result<Plan, InputError> {
    let path = &args.scene;
    let text = read_text(path)?;
    let table = parse_toml(path, &text)?;
    let scene = Scene::from_table(path, &table)?;
    let mut overs: Vec<Axis> = Vec::new();
    for over in &args.overs {
        let key = over.split_once('=').map_or(over.as_str(), |(k, _)| k.trim());
        let axis = Axis::parse_over(over).map_err(|reason| InputError::new(path, key, format!("--over: {reason}")))?;
        if overs.iter().any(|a| a.key == axis.key) {
            return Err(InputError::new(path, key, "--over: given more than once"));
        }
        overs.push(axis);
    }
    let product = Product::new(&scene.sweep, overs);
    if let Some(key) = product.repeated_key() {
        return Err(InputError::new(
            path,
            "--over",
            format!("`{key}` is swept by more than one entry of [sweep] and --over"),
        ));
    }
    let total = product.run_count().ok_or_else(|| {
        InputError::new(
            path,
            "--over",
            format!("the product of the swept values has more than {MAX_RUNS} runs"),
        )
    })?;
    let shard = parse_shard(path, args.shard.as_deref(), total)?;
    let mut run_table = table;
    run_table.remove("sweep");
    // Every run is validated, also outside this shard: all shards fail alike.
    let checked: Vec<Result<Option<PlannedRun>, InputError>> = (0..total)
        .into_par_iter()
        .map(|run| {
            if interrupt.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let point = product.point(run);
            let setup = set_up(path, &run_table, &point).map_err(|e| InputError {
                reason: format!("{} (sweep run {run}: {})", e.reason, describe_point(&point)),
                ..e
            })?;
            Ok((run % shard.count == shard.index).then_some(PlannedRun { run, point, setup }))
        })
        .collect();
    let mut runs = Vec::new();
    for planned in checked {
        runs.extend(planned?);
    }
    Ok(Plan {
        manifest: Manifest {
            scene: path.display().to_string(),
            scene_name: scene.name,
            scene_toml: text,
            mechlab_version: env!("CARGO_PKG_VERSION").to_string(),
            product,
            total_runs: total,
            shard,
            digests: Vec::new(),
        },
        runs,
    })
}

/// The scene of one run, set up.
fn set_up(path: &Path, table: &TomlTable, point: &[Override]) -> Result<AnySetup, InputError> {
    let mut table = table.clone();
    apply_overrides(path, &mut table, point)?;
    AnySetup::new(Scene::from_table(path, &table)?)
}

/// Simulates the plan's runs in the current thread pool, writing their series into
/// `dir`. Returns them in run order; after an interrupt, what finished.
fn execute(plan: &Plan, dir: &Path, interrupt: &AtomicBool) -> std::io::Result<Vec<FinishedRun>> {
    run_parallel(&plan.runs, "sweep", interrupt, |planned| {
        let mut series = SeriesWriter::create(dir, planned.run)?;
        let summary = with_setup!(&planned.setup, s => run(s, &mut series, Some(interrupt)))?;
        Ok(FinishedRun {
            leading: planned.point.iter().map(|o| cell(&o.value)).collect(),
            summary,
            facts: RunFacts::of(planned.run, planned.setup.scene()),
        })
    })
}

/// Prints the table of a sweep directory's runs and a one-line account.
pub fn print_runs(dir: &SweepDir) {
    print!("{}", runs_table(dir).render());
    let opened = dir.records.iter().filter(|r| r.outcome == Outcome::Opened).count();
    let shard = &dir.manifest.shard;
    let part = if shard.is_whole() {
        String::new()
    } else {
        format!(" (shard {shard} of {} runs)", dir.manifest.total_runs)
    };
    println!(
        "\n{} runs{part}, {opened} opened; results in {}",
        dir.records.len(),
        dir.path.join(RESULTS).display()
    );
}

/// One row per run: its index, swept values, outcome and forces.
fn runs_table(dir: &SweepDir) -> Table {
    let mut table = dir
        .results
        .keys()
        .fold(Table::new().column("run", Align::Right), |t, key| {
            t.column(key, Align::Left)
        })
        .column("outcome", Align::Left)
        .column("time [s]", Align::Right)
        .column("RMS f_perp est. [N]", Align::Right)
        .column("RMS f_perp meas. [N]", Align::Right)
        .column("peak force [N]", Align::Right);
    let outcome = dir
        .results
        .column("outcome")
        .expect("results.csv has the --json fields");
    for (row, record) in dir.results.rows.iter().zip(&dir.records) {
        let mut cells = vec![record.run.to_string()];
        cells.extend(row.iter().take(dir.results.swept).map(str::to_string));
        cells.push(row[outcome].to_string());
        cells.push(format!("{:.2}", record.time_to_open.unwrap_or(record.sim_time)));
        for force in [
            record.rms_f_perp_estimated,
            record.rms_f_perp_measured,
            record.peak_force_measured,
        ] {
            cells.push(format!("{force:.3}"));
        }
        table.row(cells);
    }
    table
}
