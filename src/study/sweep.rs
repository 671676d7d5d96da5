//! `mechlab sweep`: every run of the product, validated first, then simulated in
//! parallel into a sweep directory ([`crate::study::pipeline`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use toml::Table as TomlTable;

use crate::error::InputError;
use crate::exit::Exit;
use crate::run::Outcome;
use crate::scene::{Override, Scene, apply_overrides, parse_toml, read_text};
use crate::setup::AnySetup;
use crate::study::pipeline::{Plan, PlannedRun, Study, StudyError, check_all, check_shard, run_study};
use crate::study::plan::{Axis, MAX_RUNS, Product, Shard, cell, describe_point};
use crate::study::store::{Manifest, RESULTS, SweepDir};
use crate::study::table::{Align, Table};

/// Options of `mechlab sweep`.
#[derive(Clone, Debug, Default)]
pub struct SweepArgs {
    pub scene: PathBuf,
    /// `--over KEY=V1,V2,...`
    pub overs: Vec<String>,
    /// Parallel runs; `None`: one per core.
    pub jobs: Option<usize>,
    pub out: Option<PathBuf>,
    pub shard: Option<Shard>,
}

/// `mechlab sweep`.
pub fn sweep_command(args: &SweepArgs) -> Exit {
    run_study(args, args.jobs, args.out.as_deref())
}

impl Study for SweepArgs {
    type Manifest = Manifest;
    const UNITS: &'static str = "runs";

    fn plan(&self, interrupt: &AtomicBool) -> Result<Plan<Manifest>, StudyError> {
        Ok(plan(self, interrupt)?)
    }

    fn print(dir: &SweepDir) {
        print_runs(dir);
    }
}

/// Reads the scene and the options, and sets up every run of the product.
fn plan(args: &SweepArgs, interrupt: &AtomicBool) -> Result<Plan<Manifest>, InputError> {
    let path = &args.scene;
    let text = read_text(path)?;
    let table = parse_toml(path, &text)?;
    let scene = Scene::from_table(path, &table)?;
    let product = product(path, &scene, &args.overs)?;
    let total = product.run_count().ok_or_else(|| {
        InputError::new(
            path,
            "--over",
            format!("the product of the swept values has more than {MAX_RUNS} runs"),
        )
    })?;
    let shard = check_shard(path, args.shard, total)?;
    let mut run_table = table;
    run_table.remove("sweep");
    let checked = check_all(total, interrupt, |run| {
        let point = product.point(run);
        let setup = set_up(path, &run_table, &point).map_err(|e| InputError {
            reason: format!("{} (sweep run {run}: {})", e.reason, describe_point(&point)),
            ..e
        })?;
        let leading = point.iter().map(|o| cell(&o.value)).collect();
        Ok(shard.holds(run).then_some(PlannedRun { run, leading, setup }))
    });
    let mut runs = Vec::new();
    for planned in checked {
        runs.extend(planned?.flatten());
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

/// The product of the scene's `[sweep]` table and the `--over` lists.
fn product(path: &Path, scene: &Scene, overs: &[String]) -> Result<Product, InputError> {
    let mut axes: Vec<Axis> = Vec::new();
    for over in overs {
        let key = over.split_once('=').map_or(over.as_str(), |(k, _)| k.trim());
        let axis = Axis::parse_over(over).map_err(|reason| InputError::new(path, key, format!("--over: {reason}")))?;
        if axes.iter().any(|a| a.key == axis.key) {
            return Err(InputError::new(path, key, "--over: given more than once"));
        }
        axes.push(axis);
    }
    let product = Product::new(&scene.sweep, axes);
    match product.repeated_key() {
        Some(key) => Err(InputError::new(
            path,
            "--over",
            format!("`{key}` is swept by more than one entry of [sweep] and --over"),
        )),
        None => Ok(product),
    }
}

/// The scene of one run, set up.
fn set_up(path: &Path, table: &TomlTable, point: &[Override]) -> Result<AnySetup, InputError> {
    let mut table = table.clone();
    apply_overrides(path, &mut table, point)?;
    AnySetup::new(Scene::from_table(path, &table)?)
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
