//! `mechlab report`: the study beside the paper (section IV, Fig. 5 and 6) as a
//! markdown report and PNG figures.

use std::path::{Path, PathBuf};

use crate::commands::{EXIT_OPENED, report_input_error, report_output_error};
use crate::control::strategy::StrategyKind;
use crate::error::InputError;
use crate::files::same_file;
use crate::run::Outcome;
use crate::scene::{FIXED_ESTIMATOR, VELOCITY_FILTER_ESTIMATOR, is_linked_sweep_key, strategy_name, sweep_entry_keys};
use crate::study::claims::{CLAIMS, Force};
use crate::study::generate::GENERATE_MANIFEST;
use crate::study::plan::cell;
use crate::study::plot::{self, Curve, Figure, Panel};
use crate::study::series::{SeriesRow, read_series};
use crate::study::store::{MANIFEST, RunRecord, SUITE_MANIFEST, SweepDir, write_text};
use crate::study::table::{Align, Table, markdown_text};

/// The report's markdown file, beside the figures.
pub const REPORT: &str = "report.md";
/// Pixel size of a figure.
const FIGURE_SIZE: (u32, u32) = (1400, 900);

/// Options of `mechlab report`.
#[derive(Clone, Debug, Default)]
pub struct ReportArgs {
    /// A sweep directory (merged, or one unsharded sweep).
    pub dir: PathBuf,
    /// Where report.md and the figures go; default: the sweep directory.
    pub out: Option<PathBuf>,
    /// `--ablation LABEL=DIR`: the same study with one modelled effect off.
    pub ablations: Vec<String>,
}

/// The sweep of one ablation: its label and its runs.
struct Ablation {
    label: String,
    records: Vec<RunRecord>,
}

/// Parses and opens `--ablation LABEL=DIR`.
fn open_ablation(text: &str) -> Result<Ablation, InputError> {
    let (label, dir) = text
        .split_once('=')
        .filter(|(label, dir)| !label.trim().is_empty() && !dir.is_empty())
        .ok_or_else(|| {
            InputError::new(
                Path::new(text),
                "--ablation",
                "expected LABEL=DIR, e.g. \"no grasp compliance=sweep-rigid\"",
            )
        })?;
    Ok(Ablation {
        label: label.trim().to_string(),
        records: open_sweep(Path::new(dir))?.records,
    })
}

/// Opens a sweep directory; a suite's is refused saying so.
fn open_sweep(dir: &Path) -> Result<SweepDir, InputError> {
    if dir.join(SUITE_MANIFEST).is_file() {
        return Err(InputError::new(
            dir,
            SUITE_MANIFEST,
            "is a directory written by `mechlab suite`; `mechlab report` compares the strategies of a sweep: give \
             a directory written by `mechlab sweep` (or `mechlab merge` of its shards)",
        ));
    }
    SweepDir::open(dir)
}

/// Refuses an `--out` that holds another study (a sweep, suite or generated folder
/// other than the one reported on): the report's files would be mixed into it.
fn check_out(out: &Path, dir: &Path) -> Result<(), InputError> {
    if same_file(out, dir) {
        return Ok(());
    }
    match [MANIFEST, SUITE_MANIFEST, GENERATE_MANIFEST]
        .iter()
        .find(|m| out.join(m).exists())
    {
        Some(manifest) => Err(InputError::new(
            out,
            "--out",
            format!(
                "holds another study ({manifest}); the report goes into the sweep directory itself or a folder of \
                 its own"
            ),
        )),
        None => Ok(()),
    }
}

/// The paper's RMS of ||f_perp|| over its runs (section IV).
struct PaperResult {
    estimator: &'static str,
    conflicting: f64,
    hierarchical: f64,
    /// As the paper states it [%].
    reduction: f64,
}

const PAPER: [PaperResult; 2] = [
    PaperResult {
        estimator: FIXED_ESTIMATOR,
        conflicting: 0.58,
        hierarchical: 0.17,
        reduction: -70.0,
    },
    PaperResult {
        estimator: VELOCITY_FILTER_ESTIMATOR,
        conflicting: 11.17,
        hierarchical: 1.54,
        reduction: -86.0,
    },
];

/// How the report names an estimator.
fn estimator_label(estimator: &str) -> &str {
    match estimator {
        FIXED_ESTIMATOR => "fixed d",
        VELOCITY_FILTER_ESTIMATOR => "velocity filter",
        other => other,
    }
}

const HIERARCHICAL: StrategyKind = StrategyKind::Hierarchical;
const CONFLICTING: StrategyKind = StrategyKind::Conflicting;

/// The RMS of ||f_perp|| over every step of a set of runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pooled {
    pub runs: usize,
    pub opened: usize,
    pub estimated: f64,
    pub measured: f64,
}

/// Pools runs: sqrt(sum_r steps_r rms_r^2 / sum_r steps_r); `None` without runs.
pub fn pool<'a>(records: impl IntoIterator<Item = &'a RunRecord>) -> Option<Pooled> {
    let (mut runs, mut opened, mut steps, mut estimated, mut measured) = (0, 0, 0.0, 0.0, 0.0);
    for r in records {
        runs += 1;
        opened += usize::from(r.outcome == Outcome::Opened);
        let n = r.steps as f64;
        steps += n;
        estimated += n * r.rms_f_perp_estimated.powi(2);
        measured += n * r.rms_f_perp_measured.powi(2);
    }
    (runs > 0 && steps > 0.0).then(|| Pooled {
        runs,
        opened,
        estimated: (estimated / steps).sqrt(),
        measured: (measured / steps).sqrt(),
    })
}

/// `mechlab report`: returns the exit code.
pub fn report_command(args: &ReportArgs) -> i32 {
    let dir = match open_sweep(&args.dir) {
        Ok(dir) => dir,
        Err(e) => return report_input_error(&e),
    };
    let mut ablations: Vec<Ablation> = Vec::new();
    for text in &args.ablations {
        match open_ablation(text) {
            Ok(ablation) if ablations.iter().any(|a| a.label == ablation.label) => {
                return report_input_error(&InputError::new(
                    Path::new(text),
                    "--ablation",
                    format!("the label \"{}\" is given more than once", ablation.label),
                ));
            }
            Ok(ablation) => ablations.push(ablation),
            Err(e) => return report_input_error(&e),
        }
    }
    let out = args.out.clone().unwrap_or_else(|| dir.path.clone());
    if let Err(e) = check_out(&out, &dir.path) {
        return report_input_error(&e);
    }
    if let Err(e) = std::fs::create_dir_all(&out) {
        return report_input_error(&InputError::new(&out, "--out", format!("cannot create: {e}")));
    }
    let mut notes = Vec::new();
    if !dir.manifest.shard.is_whole() {
        notes.push(format!(
            "this directory holds shard {} only ({} of {} runs); `mechlab merge` the shards for the whole study",
            dir.manifest.shard,
            dir.records.len(),
            dir.manifest.total_runs
        ));
    }
    let mut figures = Vec::new();
    for estimator in estimators(&dir.records) {
        for figure in FIGURES {
            match draw_figure(&dir, &out, &figure, estimator) {
                Ok(drawn) => figures.push(drawn),
                Err(NotDrawn::Missing(note)) => notes.push(note),
                Err(NotDrawn::Failed(e)) => return report_input_error(&e),
            }
        }
    }
    let markdown = render(&dir, &ablations, &figures, &notes);
    if let Err(e) = write_text(&out.join(REPORT), &markdown) {
        return report_output_error(&InputError::new(&out, REPORT, format!("cannot write: {e}")));
    }
    for note in &notes {
        eprintln!("note: {note}");
    }
    print!("{markdown}");
    EXIT_OPENED
}

/// The estimators among the runs, the paper's order first.
fn estimators(records: &[RunRecord]) -> Vec<&str> {
    let mut found: Vec<&str> = Vec::new();
    for r in records {
        if !found.contains(&r.estimator.as_str()) {
            found.push(&r.estimator);
        }
    }
    found.sort_by_key(|e| PAPER.iter().position(|p| p.estimator == *e).unwrap_or(PAPER.len()));
    found
}

/// The runs of one strategy with one estimator.
fn strategy_runs<'a>(
    records: &'a [RunRecord],
    estimator: &'a str,
    strategy: StrategyKind,
) -> impl Iterator<Item = &'a RunRecord> + Clone {
    records
        .iter()
        .filter(move |r| r.estimator == estimator && r.strategy == strategy_name(strategy))
}

fn newtons(value: Option<f64>) -> String {
    value.map_or("–".to_string(), |v| format!("{v:.3}"))
}

fn percent(value: Option<f64>) -> String {
    value.map_or("–".to_string(), |v| format!("{v:+.0} %"))
}

/// Hierarchical against conflicting [%], negative when hierarchical is lower.
pub fn reduction(conflicting: Option<f64>, hierarchical: Option<f64>) -> Option<f64> {
    match (conflicting, hierarchical) {
        (Some(c), Some(h)) if c > 0.0 => Some(100.0 * (h - c) / c),
        _ => None,
    }
}

/// The pooled comparison beside the paper's numbers.
fn paper_table(records: &[RunRecord]) -> Table {
    let mut table = Table::new()
        .column("estimator", Align::Left)
        .column("force", Align::Left)
        .column("runs (opened)", Align::Right)
        .column("conflicting [N]", Align::Right)
        .column("hierarchical [N]", Align::Right)
        .column("reduction", Align::Right)
        .column("paper: conflicting [N]", Align::Right)
        .column("paper: hierarchical [N]", Align::Right)
        .column("paper: reduction", Align::Right);
    for estimator in estimators(records) {
        let conflicting = pool(strategy_runs(records, estimator, CONFLICTING));
        let hierarchical = pool(strategy_runs(records, estimator, HIERARCHICAL));
        let paper = PAPER.iter().find(|p| p.estimator == estimator);
        let count = |p: Option<Pooled>| p.map_or("0".to_string(), |p| format!("{} ({})", p.runs, p.opened));
        let runs = format!("{} + {}", count(conflicting), count(hierarchical));
        let measured = (conflicting.map(|p| p.measured), hierarchical.map(|p| p.measured));
        let estimated = (conflicting.map(|p| p.estimated), hierarchical.map(|p| p.estimated));
        for (force, (c, h)) in [("measured", measured), ("estimated", estimated)] {
            table.row(vec![
                estimator_label(estimator).to_string(),
                force.to_string(),
                runs.clone(),
                newtons(c),
                newtons(h),
                percent(reduction(c, h)),
                newtons(paper.map(|p| p.conflicting)),
                newtons(paper.map(|p| p.hierarchical)),
                percent(paper.map(|p| p.reduction)),
            ]);
        }
    }
    table
}

/// Whether two parameter values are the same setting.
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Travel of the paper's drawer [m], for the mean speed of a run.
fn travel(run: &RunRecord) -> f64 {
    run.opening.abs().max(f64::EPSILON)
}

/// RMS ||f_perp|| per unit mean opening speed [N s/m]: RMS x T / travel.
fn per_speed(rms: f64, run: &RunRecord) -> f64 {
    rms * run.time_to_open.unwrap_or(run.sim_time) / travel(run)
}

/// One comparison at matched speed: the hierarchy at the paper's (K, kappa) and
/// the conflicting run paired with it.
#[derive(Clone, Copy, Debug)]
pub struct Pair<'a> {
    pub estimator: &'a str,
    pub stiffness: &'a str,
    pub hierarchical: &'a RunRecord,
    pub conflicting: &'a RunRecord,
}

impl Pair<'_> {
    /// The conflicting run's time to open against the hierarchy's [%].
    pub fn time_mismatch(&self) -> Option<f64> {
        match (self.conflicting.time_to_open, self.hierarchical.time_to_open) {
            (Some(c), Some(h)) if h > 0.0 => Some(100.0 * (c - h) / h),
            _ => None,
        }
    }
}

/// The matching rule: for each estimator and K, the hierarchy's runs and the
/// conflicting strategy's, each in order of kappa, pair up in that order (the
/// conflicting strategy's calibrated kappa rises with the hierarchy's; with one
/// kappa for both, runs of equal kappa pair). Runs left over stay unpaired.
pub fn pairs(records: &[RunRecord]) -> Vec<Pair<'_>> {
    let mut found = Vec::new();
    for estimator in estimators(records) {
        let mut stiffnesses: Vec<&str> = Vec::new();
        for r in records.iter().filter(|r| r.estimator == estimator) {
            if !stiffnesses.contains(&r.stiffness.as_str()) {
                stiffnesses.push(&r.stiffness);
            }
        }
        for stiffness in stiffnesses {
            let sorted = |strategy| {
                let mut runs: Vec<&RunRecord> = strategy_runs(records, estimator, strategy)
                    .filter(|r| r.stiffness == stiffness)
                    .collect();
                runs.sort_by(|a, b| a.kappa.total_cmp(&b.kappa));
                runs
            };
            for (hierarchical, conflicting) in sorted(HIERARCHICAL).into_iter().zip(sorted(CONFLICTING)) {
                found.push(Pair {
                    estimator,
                    stiffness,
                    hierarchical,
                    conflicting,
                });
            }
        }
    }
    found
}

fn degrees(radians: Option<f64>) -> String {
    radians.map_or("–".to_string(), |r| format!("{:.2}", r.to_degrees()))
}

fn seconds(run: &RunRecord) -> String {
    run.time_to_open.map_or("not opened".to_string(), |t| format!("{t:.1}"))
}

/// Both strategies at every matched pair, and in how many the hierarchy is lower.
fn pairs_table(records: &[RunRecord]) -> (Table, Vec<String>) {
    let mut table = Table::new()
        .column("estimator", Align::Left)
        .column("K [N m/rad]", Align::Right)
        .column("κ hier. / confl. [N/s]", Align::Right)
        .column("λ hier. / confl. [1/s]", Align::Right)
        .column("time to open hier. / confl. [s]", Align::Right)
        .column("time mismatch", Align::Right)
        .column("orientation error hier. / confl. [deg]", Align::Right)
        .column("est. hier. / confl. [N]", Align::Right)
        .column("meas. hier. / confl. [N]", Align::Right)
        .column("meas. per speed hier. / confl. [N s/m]", Align::Right);
    let mut verdicts = Vec::new();
    for estimator in estimators(records) {
        let (mut lower, mut lower_per_speed, mut matched, mut count) = (0, 0, 0, 0);
        for pair in pairs(records).iter().filter(|p| p.estimator == estimator) {
            let (h, c) = (pair.hierarchical, pair.conflicting);
            count += 1;
            lower += usize::from(h.rms_f_perp_measured < c.rms_f_perp_measured);
            let (ph, pc) = (per_speed(h.rms_f_perp_measured, h), per_speed(c.rms_f_perp_measured, c));
            lower_per_speed += usize::from(ph < pc);
            matched += usize::from(pair.time_mismatch().is_some_and(|m| m.abs() <= MATCHED_TIME_PERCENT));
            table.row(vec![
                estimator_label(estimator).to_string(),
                pair.stiffness.to_string(),
                format!("{} / {}", h.kappa, c.kappa),
                format!("{} / {}", gain(h), gain(c)),
                format!("{} / {}", seconds(h), seconds(c)),
                percent(pair.time_mismatch()),
                format!(
                    "{} / {}",
                    degrees(h.rms_orientation_error),
                    degrees(c.rms_orientation_error)
                ),
                format!(
                    "{} / {}",
                    newtons(Some(h.rms_f_perp_estimated)),
                    newtons(Some(c.rms_f_perp_estimated))
                ),
                format!(
                    "{} / {}",
                    newtons(Some(h.rms_f_perp_measured)),
                    newtons(Some(c.rms_f_perp_measured))
                ),
                format!("{ph:.1} / {pc:.1}"),
            ]);
        }
        verdicts.push(format!(
            "{}: times to open matched within {MATCHED_TIME_PERCENT} % in {matched} of {count} pairs; the hierarchy has \
             the lower measured RMS in {lower} and the lower measured RMS per unit speed in {lower_per_speed} of {count}.",
            estimator_label(estimator),
        ));
    }
    (table, verdicts)
}

/// The orientation gain of a run, as swept (the column of `results.csv`), if known.
fn gain(run: &RunRecord) -> String {
    run.orientation_gain.map_or("–".to_string(), |g| g.to_string())
}

/// Times to open within this of each other count as matched speed [%].
pub const MATCHED_TIME_PERCENT: f64 = 10.0;

fn verdict(reproduced: Option<bool>) -> &'static str {
    match reproduced {
        Some(true) => "reproduced",
        Some(false) => "not reproduced",
        None => "–",
    }
}

/// The claims, each with its figures and verdicts for both forces.
fn claims_table(records: &[RunRecord], ablations: &[Ablation]) -> Table {
    let mut table = Table::new()
        .column("claim", Align::Left)
        .column("paper", Align::Left)
        .column("reproduced when", Align::Left)
        .column("simulated, estimated", Align::Left)
        .column("verdict", Align::Left)
        .column("simulated, measured", Align::Left)
        .column("verdict", Align::Left)
        .column("verdict differs in", Align::Left);
    let main = pairs(records);
    let ablated: Vec<(&str, Vec<Pair>)> = ablations
        .iter()
        .map(|a| (a.label.as_str(), pairs(&a.records)))
        .collect();
    for claim in &CLAIMS {
        let outcome = |pairs: &[Pair], force| (claim.check)(pairs, force);
        let (est, meas) = (outcome(&main, Force::Estimated), outcome(&main, Force::Measured));
        // The ablations in which the verdict on one force differs from this sweep's.
        let changes = |force, here: &Option<crate::study::claims::Outcome>| -> Vec<&str> {
            ablated
                .iter()
                .filter(|(_, pairs)| outcome(pairs, force).map(|o| o.reproduced) != here.as_ref().map(|o| o.reproduced))
                .map(|(label, _)| *label)
                .collect()
        };
        let (changes_est, changes_meas) = (changes(Force::Estimated, &est), changes(Force::Measured, &meas));
        let listed = |labels: &[&str]| {
            if labels.is_empty() {
                "none".to_string()
            } else {
                labels.join(", ")
            }
        };
        let figure =
            |o: &Option<crate::study::claims::Outcome>| o.as_ref().map_or("–".to_string(), |o| o.figure.clone());
        table.row(vec![
            claim.name.to_string(),
            claim.paper.to_string(),
            claim.criterion.to_string(),
            figure(&est),
            verdict(est.as_ref().map(|o| o.reproduced)).to_string(),
            figure(&meas),
            verdict(meas.as_ref().map(|o| o.reproduced)).to_string(),
            if ablations.is_empty() {
                "(no ablation given)".to_string()
            } else {
                format!("est.: {}; meas.: {}", listed(&changes_est), listed(&changes_meas))
            },
        ]);
    }
    table
}

/// Each claim's key figures and verdicts in this sweep and in every ablation.
fn ablation_table(records: &[RunRecord], ablations: &[Ablation]) -> Table {
    let mut table = Table::new()
        .column("claim", Align::Left)
        .column("this sweep", Align::Left);
    for ablation in ablations {
        table = table.column(ablation.label.clone(), Align::Left);
    }
    let all: Vec<&[RunRecord]> = std::iter::once(records)
        .chain(ablations.iter().map(|a| a.records.as_slice()))
        .collect();
    let opened = |runs: &[RunRecord]| {
        let opened = runs.iter().filter(|r| r.outcome == Outcome::Opened).count();
        format!("{opened} of {}", runs.len())
    };
    table.row(
        std::iter::once("runs opened".to_string())
            .chain(all.iter().map(|runs| opened(runs)))
            .collect(),
    );
    let sweeps: Vec<Vec<Pair>> = all.iter().map(|runs| pairs(runs)).collect();
    for claim in &CLAIMS {
        let mut cells = vec![claim.name.to_string()];
        for pairs in &sweeps {
            let shown = |force| {
                (claim.check)(pairs, force).map_or("–".to_string(), |o| {
                    format!("{} ({})", o.key, if o.reproduced { "yes" } else { "no" })
                })
            };
            cells.push(format!(
                "est. {}; meas. {}",
                shown(Force::Estimated),
                shown(Force::Measured)
            ));
        }
        table.row(cells);
    }
    table
}

/// Which runs a figure of the paper shows: both strategies at two conditions.
struct FigureSpec {
    name: &'static str,
    caption: &'static str,
    /// (K [N m/rad], kappa [N/s]) of each curve.
    conditions: [(f64, f64); 2],
    /// The label of a curve.
    label: fn(f64, f64) -> String,
}

const FIGURES: [FigureSpec; 2] = [
    FigureSpec {
        name: "fig5",
        caption: "Fig. 5: κ = 10 N/s, K = 40 and 200 N m/rad",
        conditions: [(40.0, 10.0), (200.0, 10.0)],
        label: |k, _| format!("K = {k} N m/rad"),
    },
    FigureSpec {
        name: "fig6",
        caption: "Fig. 6: K = 100 N m/rad, κ = 5 and 15 N/s",
        conditions: [(100.0, 5.0), (100.0, 15.0)],
        label: |_, kappa| format!("κ = {kappa} N/s"),
    },
];

/// A figure that was drawn: its file (relative to the report) and caption.
struct Drawn {
    file: String,
    caption: String,
}

/// Why a figure was not drawn.
enum NotDrawn {
    /// The sweep lacks a run it shows: a note for the report.
    Missing(String),
    /// Its series or its file could not be read or written.
    Failed(InputError),
}

/// Every file `report` may write into its output folder.
pub fn report_files() -> Vec<String> {
    let figures = [FIXED_ESTIMATOR, VELOCITY_FILTER_ESTIMATOR]
        .into_iter()
        .flat_map(|estimator| FIGURES.iter().map(move |spec| figure_file(spec, estimator)));
    std::iter::once(REPORT.to_string()).chain(figures).collect()
}

fn figure_file(spec: &FigureSpec, estimator: &str) -> String {
    if estimator == FIXED_ESTIMATOR {
        format!("{}.png", spec.name)
    } else {
        format!("{}_{estimator}.png", spec.name)
    }
}

/// The matched pair whose hierarchical run has the paper's condition (K, kappa).
fn find_pair<'a>(pairs: &[Pair<'a>], estimator: &str, (k, kappa): (f64, f64)) -> Result<Pair<'a>, String> {
    let matching: Vec<&Pair> = pairs
        .iter()
        .filter(|p| {
            p.estimator == estimator
                && p.stiffness.parse().is_ok_and(|s: f64| same(s, k))
                && same(p.hierarchical.kappa, kappa)
        })
        .collect();
    let what = format!(
        "pair of a hierarchical run with K = {k} N m/rad, κ = {kappa} N/s and a conflicting run ({})",
        estimator_label(estimator)
    );
    match matching[..] {
        [pair] => Ok(*pair),
        [] => Err(format!("the sweep has no {what}")),
        _ => Err(format!(
            "the sweep has {} of a {what}, hierarchical runs {}: one is expected (sweep fewer keys)",
            matching.len(),
            matching
                .iter()
                .map(|p| p.hierarchical.run.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Draws one of the paper's figures for the runs of one estimator.
fn draw_figure(dir: &SweepDir, out: &Path, spec: &FigureSpec, estimator: &str) -> Result<Drawn, NotDrawn> {
    let file = figure_file(spec, estimator);
    let missing = |reason: String| NotDrawn::Missing(format!("{file} not drawn: {reason}"));
    let strategies = [
        (HIERARCHICAL, "hierarchical (task hierarchy)"),
        (CONFLICTING, "conflicting (previous approach)"),
    ];
    let pairs = pairs(&dir.records);
    let mut series: Vec<Vec<(String, Vec<SeriesRow>)>> = Vec::new();
    for (strategy, _) in strategies {
        let mut curves = Vec::new();
        for (k, kappa) in spec.conditions {
            let pair = find_pair(&pairs, estimator, (k, kappa)).map_err(missing)?;
            let run = if strategy == HIERARCHICAL {
                pair.hierarchical
            } else {
                pair.conflicting
            };
            let rows = read_series(&dir.path, run.run).map_err(NotDrawn::Failed)?;
            let mut label = (spec.label)(k, kappa);
            if !same(run.kappa, kappa) {
                label += &format!(" (its κ = {} N/s)", run.kappa);
            }
            if run.outcome != Outcome::Opened {
                label += " (did not open)";
            }
            curves.push((label, rows));
        }
        series.push(curves);
    }
    let panel = |column: usize, force: &str, value: fn(&SeriesRow) -> f64| Panel {
        title: format!("{}, {force}", strategies[column].1),
        curves: series[column]
            .iter()
            .map(|(label, rows)| Curve {
                label: label.clone(),
                points: rows.iter().map(|row| (row.t, value(row))).collect(),
            })
            .collect(),
    };
    let figure = Figure {
        title: format!("{} ({})", spec.caption, estimator_label(estimator)),
        x_label: "t [s]".to_string(),
        y_label: "||f_perp|| [N]".to_string(),
        rows: vec![
            vec![
                panel(0, "measured", |r| r.f_perp_meas),
                panel(1, "measured", |r| r.f_perp_meas),
            ],
            vec![
                panel(0, "estimated", |r| r.f_perp_est),
                panel(1, "estimated", |r| r.f_perp_est),
            ],
        ],
    };
    plot::draw(&figure, &out.join(&file), FIGURE_SIZE)
        .map_err(|reason| NotDrawn::Failed(InputError::new(out, &file, format!("cannot draw: {reason}"))))?;
    Ok(Drawn {
        file,
        caption: figure.title,
    })
}

/// The report as markdown.
fn render(dir: &SweepDir, ablations: &[Ablation], figures: &[Drawn], notes: &[String]) -> String {
    let manifest = &dir.manifest;
    let axes: Vec<String> = manifest
        .product
        .axes
        .iter()
        .map(|a| {
            let values = if is_linked_sweep_key(&a.key) {
                format!(
                    "{} linked values of {}",
                    a.values.len(),
                    sweep_entry_keys(&a.key, &a.values).join(", ")
                )
            } else {
                a.values.iter().map(cell).collect::<Vec<_>>().join(", ")
            };
            format!("`{}` ({})", markdown_text(&a.key), markdown_text(&values))
        })
        .collect();
    let opened = dir.records.iter().filter(|r| r.outcome == Outcome::Opened).count();
    let mut md = format!(
        "# {}: hierarchical vs conflicting\n\n",
        markdown_text(&manifest.scene_name)
    );
    md += &format!(
        "Generated by `mechlab report` from the sweep of `{}` ({} runs, {opened} opened). Swept: {}.\n\n",
        markdown_text(&manifest.scene),
        dir.records.len(),
        if axes.is_empty() {
            "nothing".to_string()
        } else {
            axes.join(" x ")
        }
    );
    md += "## The paper's claims at matched speed\n\n";
    md += &claims_table(&dir.records, ablations).render();
    md += "\nEach claim is checked on the matched pairs (see below) for the estimated force (what the robot sees) and \
         the measured one (ground truth). Verdicts: reproduced / not reproduced / – (the sweep lacks the runs). \
         \"Verdict differs in\": the ablations (`--ablation LABEL=DIR`, the same sweep with one thing changed) in \
         which a verdict differs from this sweep's.\n\n";
    if !ablations.is_empty() {
        md += "## Ablation: one thing changed at a time\n\n";
        md += &ablation_table(&dir.records, ablations).render();
        md += "\nEach cell: the claim's key figure for the estimated and the measured force, and whether that \
               reproduces the claim (yes / no).\n\n";
    }
    md += "## RMS of ||f_perp|| over all steps of all runs, beside the paper\n\n";
    md += &paper_table(&dir.records).render();
    md += "\nmeasured: the force the grasp constraint transmits (physics engine); estimated: \
           (J^T)^+ K (q_v - q), what the robot sees. Pooled: sqrt(sum steps * rms^2 / sum steps). \
           Reduction: hierarchical against conflicting. Runs: conflicting + hierarchical.\n\n";
    md += &format!(
        "## Both strategies at matched speed\n\nMatching rule: at each estimator and K, the hierarchy's runs and the \
         conflicting strategy's pair up in order of κ; a pair is matched when the times to open differ by at most \
         {MATCHED_TIME_PERCENT} %. Per speed: RMS x time to open / travel.\n\n"
    );
    let (pairs, verdicts) = pairs_table(&dir.records);
    md += &pairs.render();
    md += "\n";
    for verdict in verdicts {
        md += &format!("{verdict}\n");
    }
    if !figures.is_empty() {
        md += "\n## Figures\n\n";
        for figure in figures {
            md += &format!("![{}]({})\n\n", figure.caption, figure.file);
        }
    }
    if !notes.is_empty() {
        md += "\n## Notes\n\n";
        for note in notes {
            md += &format!("- {note}\n");
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(steps: u64, estimated: f64, measured: f64) -> RunRecord {
        RunRecord {
            strategy: "hierarchical".into(),
            outcome: Outcome::Opened,
            abort_reason: None,
            opening: 0.0,
            time_to_open: None,
            sim_time: 0.0,
            steps,
            rms_f_perp_estimated: estimated,
            rms_f_perp_measured: measured,
            peak_force_measured: 0.0,
            rms_orientation_error: None,
            run: 0,
            stiffness: "100".into(),
            kappa: 10.0,
            estimator: FIXED_ESTIMATOR.into(),
            orientation_gain: None,
        }
    }

    #[test]
    fn pooling_weights_runs_by_their_steps() {
        let runs = [record(1000, 1.0, 2.0), record(3000, 3.0, 0.0)];
        let pooled = pool(&runs).unwrap();
        assert!((pooled.estimated - (7.0f64).sqrt()).abs() < 1e-12);
        assert!((pooled.measured - 1.0).abs() < 1e-12);
        assert_eq!((pooled.runs, pooled.opened), (2, 2));
        assert_eq!(pool(&[]), None);
    }

    #[test]
    fn reductions_are_relative_to_conflicting() {
        assert_eq!(reduction(Some(0.5), Some(0.1)).map(f64::round), Some(-80.0));
        assert_eq!(reduction(None, Some(0.1)), None);
        assert_eq!(reduction(Some(0.0), Some(0.1)), None);
    }
}
