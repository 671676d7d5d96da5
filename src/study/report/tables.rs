//! The report's tables: the claims, the ablations, the pooled RMS beside the
//! paper's numbers and every matched pair.

use crate::control::strategy::StrategyKind;
use crate::run::Outcome;
use crate::study::claims::{CLAIMS, Force, Outcome as ClaimOutcome};
use crate::study::compare::{MATCHED_TIME_PERCENT, Pair, Pooled, estimators, pairs, pool, reduction, strategy_runs};
use crate::study::store::{Estimator, RunRecord};
use crate::study::table::{Align, Table};

/// The sweep of one ablation: its label and its runs.
pub struct Ablation {
    pub label: String,
    pub records: Vec<RunRecord>,
}

/// The paper's RMS of ||f_perp|| over its runs (section IV).
struct PaperResult {
    estimator: Estimator,
    conflicting: f64,
    hierarchical: f64,
    /// As the paper states it [%].
    reduction: f64,
}

const PAPER: [PaperResult; 2] = [
    PaperResult {
        estimator: Estimator::Fixed,
        conflicting: 0.58,
        hierarchical: 0.17,
        reduction: -70.0,
    },
    PaperResult {
        estimator: Estimator::VelocityFilter,
        conflicting: 11.17,
        hierarchical: 1.54,
        reduction: -86.0,
    },
];

/// How the report names an estimator.
pub fn estimator_label(estimator: Estimator) -> &'static str {
    match estimator {
        Estimator::Fixed => "fixed d",
        Estimator::VelocityFilter => "velocity filter",
    }
}

fn newtons(value: Option<f64>) -> String {
    value.map_or("–".to_string(), |v| format!("{v:.3}"))
}

fn percent(value: Option<f64>) -> String {
    value.map_or("–".to_string(), |v| format!("{v:+.0} %"))
}

/// The pooled comparison beside the paper's numbers.
pub fn paper_table(records: &[RunRecord]) -> Table {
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
        let conflicting = pool(strategy_runs(records, estimator, StrategyKind::Conflicting));
        let hierarchical = pool(strategy_runs(records, estimator, StrategyKind::Hierarchical));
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

/// Travel of the paper's drawer [m], for the mean speed of a run.
/// RMS ||f_perp|| per unit mean opening speed [N s/m]: RMS x T / travel, for a run that opened
/// (one that did not has no mean opening speed to divide by).
fn per_speed(rms: f64, run: &RunRecord) -> Option<f64> {
    run.time_to_open.map(|t| rms * t / run.opening.abs())
}

fn one_decimal(value: Option<f64>) -> String {
    value.map_or("–".to_string(), |v| format!("{v:.1}"))
}

fn degrees(radians: Option<f64>) -> String {
    radians.map_or("–".to_string(), |r| format!("{:.2}", r.to_degrees()))
}

fn seconds(run: &RunRecord) -> String {
    run.time_to_open.map_or("not opened".to_string(), |t| format!("{t:.1}"))
}

/// Both strategies at every matched pair, and in how many the hierarchy is lower.
pub fn pairs_table(records: &[RunRecord]) -> (Table, Vec<String>) {
    let mut table = Table::new()
        .column("estimator", Align::Left)
        .column("K [N m/rad]", Align::Right)
        .column("κ hier. / confl. [N/s]", Align::Right)
        .column("λ hier. / confl. [1/s]", Align::Right)
        .column("time to open hier. / confl. [s]", Align::Right)
        .column("time mismatch", Align::Right)
        .column("orientation error hier. / confl. [deg]", Align::Right)
        .column("x_v orientation error hier. / confl. [deg]", Align::Right)
        .column("est. hier. / confl. [N]", Align::Right)
        .column("meas. hier. / confl. [N]", Align::Right)
        .column("sensed hier. / confl. [N]", Align::Right)
        .column("handle moment hier. / confl. [N m]", Align::Right)
        .column("meas. per speed hier. / confl. [N s/m]", Align::Right);
    let mut verdicts = Vec::new();
    for estimator in estimators(records) {
        let (mut lower, mut lower_per_speed, mut matched, mut count, mut both_opened) = (0, 0, 0, 0, 0);
        let mut unserved = Vec::new();
        for pair in pairs(records).iter().filter(|p| p.estimator == estimator) {
            let (h, c) = (pair.hierarchical, pair.conflicting);
            count += 1;
            if h.time_to_open.is_none() || c.time_to_open.is_none() {
                unserved.push(format!("K = {}, κ = {} / {}", pair.stiffness, h.kappa, c.kappa));
            }
            lower += usize::from(h.rms_f_perp_measured < c.rms_f_perp_measured);
            let (ph, pc) = (per_speed(h.rms_f_perp_measured, h), per_speed(c.rms_f_perp_measured, c));
            if let (Some(ph), Some(pc)) = (ph, pc) {
                both_opened += 1;
                lower_per_speed += usize::from(ph < pc);
            }
            matched += usize::from(pair.time_mismatch().is_some_and(|m| m.abs() <= MATCHED_TIME_PERCENT));
            table.row(pair_cells(pair, (ph, pc)));
        }
        let unserved = if unserved.is_empty() {
            String::new()
        } else {
            format!(
                " Pairs with a run that did not open (this estimator cannot serve them): {}.",
                unserved.join("; ")
            )
        };
        verdicts.push(format!(
            "{}: times to open matched within {MATCHED_TIME_PERCENT} % in {matched} of {count} pairs; the hierarchy has \
             the lower measured RMS in {lower} and the lower measured RMS per unit speed in {lower_per_speed} of \
             the {both_opened} in which both opened.{unserved}",
            estimator_label(estimator),
        ));
    }
    (table, verdicts)
}

/// One row of the pairs table; `(ph, pc)` the measured RMS per unit speed of each strategy.
fn pair_cells(pair: &Pair, (ph, pc): (Option<f64>, Option<f64>)) -> Vec<String> {
    let (h, c) = (pair.hierarchical, pair.conflicting);
    vec![
        estimator_label(pair.estimator).to_string(),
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
            degrees(h.rms_orientation_error_virtual),
            degrees(c.rms_orientation_error_virtual)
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
        format!("{} / {}", newtons(h.rms_f_perp_sensed), newtons(c.rms_f_perp_sensed)),
        format!("{} / {}", newtons(h.rms_handle_moment), newtons(c.rms_handle_moment)),
        format!("{} / {}", one_decimal(ph), one_decimal(pc)),
    ]
}

/// The orientation gain of a run, as swept (the column of `results.csv`), if known.
fn gain(run: &RunRecord) -> String {
    run.orientation_gain.map_or("–".to_string(), |g| g.to_string())
}

fn verdict(reproduced: Option<bool>) -> &'static str {
    match reproduced {
        Some(true) => "reproduced",
        Some(false) => "not reproduced",
        None => "–",
    }
}

/// The claims, each with its figures and verdicts for both forces.
pub fn claims_table(records: &[RunRecord], ablations: &[Ablation]) -> Table {
    let mut table = Table::new()
        .column("claim", Align::Left)
        .column("paper", Align::Left)
        .column("reproduced when", Align::Left)
        .column("simulated, estimated", Align::Left)
        .column_csv("verdict", Align::Left, ["verdict estimated"])
        .column("simulated, measured", Align::Left)
        .column_csv("verdict", Align::Left, ["verdict measured"])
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
        let changes = |force, here: &Option<ClaimOutcome>| -> Vec<&str> {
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
        let figure = |o: &Option<ClaimOutcome>| o.as_ref().map_or("–".to_string(), |o| o.figure.clone());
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
pub fn ablation_table(records: &[RunRecord], ablations: &[Ablation]) -> Table {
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
