//! `mechlab sweep`: every run of the product, validated first, then simulated in
//! parallel into a sweep directory.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use toml::Table as TomlTable;

use crate::commands::{EXIT_INTERRUPTED, interrupt_flag, report_input_error};
use crate::error::InputError;
use crate::run::{Outcome, run};
use crate::scene::{Override, Scene, apply_overrides, parse_toml, read_text};
use crate::setup::AnySetup;
use crate::study::batch::{commit_study, exit_code, parse_shard, run_parallel, thread_pool};
use crate::study::plan::{Axis, MAX_RUNS, Product, Shard, cell, describe_point};
use crate::study::store::{FinishedRun, MANIFEST, Manifest, RESULTS, RunFacts, SeriesWriter, StagedDir, SweepDir};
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
    let pool = thread_pool(args.jobs, usize::MAX);
    let plan = match pool.install(|| plan(args)) {
        Ok(plan) => plan,
        Err(e) => return report_input_error(&e),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&plan.manifest.scene_name, plan.manifest.shard));
    let staged = match StagedDir::create(&out, "--out", MANIFEST) {
        Ok(staged) => staged,
        Err(e) => return report_input_error(&e),
    };
    let interrupt = interrupt_flag();
    let finished = match pool.install(|| execute(&plan, staged.path(), &interrupt)) {
        Ok(finished) => finished,
        Err(e) => return report_input_error(&InputError::new(&out, "--out", format!("cannot write: {e}"))),
    };
    if interrupt.load(Ordering::SeqCst) {
        eprintln!("interrupted: nothing written to {}", out.display());
        return EXIT_INTERRUPTED;
    }
    if let Err(e) = commit_study(staged, &plan.manifest, &finished) {
        return report_input_error(&InputError::new(&out, "--out", format!("cannot write: {e}")));
    }
    match SweepDir::open(&out) {
        Ok(dir) => print_runs(&dir),
        Err(e) => return report_input_error(&e),
    }
    exit_code(&finished)
}

/// `sweep-<scene name>`, with the shard when it is one.
fn default_out(scene_name: &str, shard: Shard) -> PathBuf {
    if shard.is_whole() {
        PathBuf::from(format!("sweep-{scene_name}"))
    } else {
        PathBuf::from(format!("sweep-{scene_name}-shard-{}-of-{}", shard.index, shard.count))
    }
}

/// Reads the scene and the options, and sets up every run of the product.
fn plan(args: &SweepArgs) -> Result<Plan, InputError> {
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
