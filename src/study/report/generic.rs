//! The tables of any study: per swept axis (or per class) the opened rate with
//! its 95 % Wilson interval, the time to open and the forces; the failures by kind.

use crate::run::Outcome;
use crate::study::compare::pool;
use crate::study::failures::FailureKind;
use crate::study::report::data::{Grouping, StudyData};
use crate::study::report::document::Document;
use crate::study::stats::{Z95, percentile, wilson};
use crate::study::store::{FAILURE_TABLES, OVERALL_TABLE, RunRecord, group_table_file};
use crate::study::table::{Align, Cell, Table, markdown_text};

/// Rows of the list of runs that did not open shown in markdown (the CSV has all).
const FAILURES_SHOWN: usize = 30;
/// Examples named per kind of failure.
const EXAMPLES: usize = 3;
/// Longest abort reason shown in an example [characters].
const REASON_CHARS: usize = 100;

/// The key figures of a set of runs.
pub struct KeyFigures {
    pub runs: usize,
    pub opened: usize,
    pub time_median: Option<f64>,
    pub time_p95: Option<f64>,
    pub peak_median: Option<f64>,
    pub peak_max: Option<f64>,
    pub rms_estimated: Option<f64>,
    pub rms_measured: Option<f64>,
    /// When every run has it.
    pub rms_sensed: Option<f64>,
}

impl KeyFigures {
    pub fn of(records: &[&RunRecord]) -> KeyFigures {
        let sorted = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v
        };
        let times = sorted(records.iter().filter_map(|r| r.time_to_open).collect());
        let peaks = sorted(records.iter().map(|r| r.peak_force_measured).collect());
        let pooled = pool(records.iter().copied());
        let sensed: Option<Vec<(f64, f64)>> = records
            .iter()
            .map(|r| r.rms_f_perp_sensed.map(|s| (r.steps as f64, s)))
            .collect();
        let rms_sensed = sensed.filter(|s| !s.is_empty()).and_then(|s| {
            let steps: f64 = s.iter().map(|(n, _)| n).sum();
            (steps > 0.0).then(|| (s.iter().map(|(n, v)| n * v * v).sum::<f64>() / steps).sqrt())
        });
        KeyFigures {
            runs: records.len(),
            opened: records.iter().filter(|r| r.outcome == Outcome::Opened).count(),
            time_median: percentile(&times, 0.5),
            time_p95: percentile(&times, 0.95),
            peak_median: percentile(&peaks, 0.5),
            peak_max: peaks.last().copied(),
            rms_estimated: pooled.map(|p| p.estimated),
            rms_measured: pooled.map(|p| p.measured),
            rms_sensed,
        }
    }

    /// The opened share with its Wilson interval: shown "95.0 % [76.4, 99.1]",
    /// written as three fractions.
    pub fn rate_cell(&self) -> Cell {
        match wilson(self.opened, self.runs, Z95) {
            Some((low, high)) => {
                let rate = self.opened as f64 / self.runs as f64;
                Cell {
                    shown: format!("{:.1} % [{:.1}, {:.1}]", 100.0 * rate, 100.0 * low, 100.0 * high),
                    fields: vec![rate.to_string(), low.to_string(), high.to_string()],
                }
            }
            None => Cell {
                shown: "–".to_string(),
                fields: vec![String::new(); 3],
            },
        }
    }
}

/// The CSV columns of a rate cell.
pub const RATE_CSV: [&str; 3] = ["opened_rate", "opened_rate_low95", "opened_rate_high95"];

/// A table of key figures: `leading` columns (markdown and CSV name), then the figures.
pub fn figures_table(leading: &[&str], sensed: bool) -> Table {
    let mut table = leading
        .iter()
        .fold(Table::new(), |t, name| t.column(*name, Align::Left));
    table = table
        .column("runs", Align::Right)
        .column("opened", Align::Right)
        .column_csv("opened % [95 % CI]", Align::Right, RATE_CSV)
        .column_csv("time to open median [s]", Align::Right, ["time_to_open_median_s"])
        .column_csv("p95 [s]", Align::Right, ["time_to_open_p95_s"])
        .column_csv(
            "peak force meas. median [N]",
            Align::Right,
            ["peak_force_measured_median_n"],
        )
        .column_csv("max [N]", Align::Right, ["peak_force_measured_max_n"])
        .column_csv("RMS f_perp est. [N]", Align::Right, ["rms_f_perp_estimated_n"])
        .column_csv("RMS f_perp meas. [N]", Align::Right, ["rms_f_perp_measured_n"]);
    if sensed {
        table = table.column_csv("RMS f_perp sensed [N]", Align::Right, ["rms_f_perp_sensed_n"]);
    }
    table
}

/// The cells of a row of [`figures_table`] after its leading cells.
pub fn figures_cells(figures: &KeyFigures, sensed: bool) -> Vec<Cell> {
    let mut cells = vec![
        Cell::text(figures.runs.to_string()),
        Cell::text(figures.opened.to_string()),
        figures.rate_cell(),
        Cell::number(figures.time_median, 2),
        Cell::number(figures.time_p95, 2),
        Cell::number(figures.peak_median, 2),
        Cell::number(figures.peak_max, 2),
        Cell::number(figures.rms_estimated, 3),
        Cell::number(figures.rms_measured, 3),
    ];
    if sensed {
        cells.push(Cell::number(figures.rms_sensed, 3));
    }
    cells
}

/// Whether the runs have the sensed channel (results of versions that write it).
pub fn has_sensed(data: &StudyData) -> bool {
    !data.records.is_empty() && data.records.iter().all(|r| r.rms_f_perp_sensed.is_some())
}

/// The runs of `data` with value `value` of `grouping`.
fn members<'a>(data: &'a StudyData, grouping: &Grouping, value: usize) -> Vec<&'a RunRecord> {
    data.records
        .iter()
        .zip(&grouping.of_run)
        .filter(|(_, v)| **v == value)
        .map(|(r, _)| r)
        .collect()
}

/// A row per value of `grouping`, then one of all runs.
pub fn group_table(data: &StudyData, grouping: &Grouping) -> Table {
    let sensed = has_sensed(data);
    let mut table = figures_table(&[&grouping.name], sensed);
    for (v, label) in grouping.values.iter().enumerate() {
        let mut cells = vec![Cell::text(label.clone())];
        cells.extend(figures_cells(&KeyFigures::of(&members(data, grouping, v)), sensed));
        table.row(cells);
    }
    let mut cells = vec![Cell::text("all")];
    cells.extend(figures_cells(
        &KeyFigures::of(&data.records.iter().collect::<Vec<_>>()),
        sensed,
    ));
    table.row(cells);
    table
}

/// The section of key figures: one table per grouping (or one of all runs).
pub fn key_figures_section(doc: &mut Document, data: &StudyData) {
    doc.text("## Opened, time to open and forces\n\n");
    doc.text(
        "Per value: runs, how many opened and the opened share with its 95 % Wilson score interval; the time to \
         open over the runs that opened (median and 95th percentile, by nearest rank); the peak measured grasp \
         force (median by nearest rank, largest); the RMS of f_perp estimated and measured (and sensed, where the results have it), \
         pooled over every step of the runs.\n\n",
    );
    if data.groupings.is_empty() {
        let sensed = has_sensed(data);
        let mut table = figures_table(&["runs of"], sensed);
        let mut cells = vec![Cell::text("all")];
        cells.extend(figures_cells(
            &KeyFigures::of(&data.records.iter().collect::<Vec<_>>()),
            sensed,
        ));
        table.row(cells);
        doc.table(OVERALL_TABLE, table);
        return;
    }
    for grouping in &data.groupings {
        doc.text(format!("### By {}\n\n", markdown_text(&grouping.name)));
        doc.table(group_table_file(&grouping.name), group_table(data, grouping));
    }
}

/// `reason` cut to [`REASON_CHARS`].
fn short_reason(reason: &str) -> String {
    if reason.chars().count() <= REASON_CHARS {
        reason.to_string()
    } else {
        reason.chars().take(REASON_CHARS - 1).chain(['…']).collect()
    }
}

/// The failures by kind (every kind, with its count and examples) and every run that did not open.
pub fn failures_section(doc: &mut Document, data: &StudyData) {
    let failed: Vec<(usize, FailureKind)> = (0..data.records.len())
        .filter_map(|i| data.failure(i).map(|kind| (i, kind)))
        .collect();
    doc.text("## Failures by kind\n\n");
    let mut kinds = Table::new()
        .column_csv("kind", Align::Left, ["kind", "label"])
        .column("runs", Align::Right)
        .column_csv("share of all runs", Align::Right, ["share"])
        .column("examples", Align::Left);
    let total = data.records.len().max(1) as f64;
    for kind in FailureKind::ALL {
        let of_kind: Vec<usize> = failed.iter().filter(|(_, k)| *k == kind).map(|(i, _)| *i).collect();
        let examples: Vec<String> = of_kind
            .iter()
            .take(EXAMPLES)
            .map(|&i| match &data.records[i].abort_reason {
                Some(reason) => format!("{} ({})", data.labels[i], short_reason(reason)),
                None => format!("{} (opening {})", data.labels[i], data.opening_text(i)),
            })
            .collect();
        let share = of_kind.len() as f64 / total;
        kinds.row(vec![
            Cell {
                shown: kind.label().to_string(),
                fields: vec![kind.id().to_string(), kind.label().to_string()],
            },
            Cell::text(of_kind.len().to_string()),
            Cell {
                shown: format!("{:.1} %", 100.0 * share),
                fields: vec![share.to_string()],
            },
            Cell::text(examples.join("; ")),
        ]);
    }
    doc.table(FAILURE_TABLES[0], kinds);
    doc.text(format!(
        "{} of {} runs did not open. A timeout was still moving when its opening grew by at least 1e-4 per s \
         (m/s or rad/s) over its last 2 s ({}).\n\n",
        failed.len(),
        data.records.len(),
        if data.has_series() {
            "from its series"
        } else {
            "unknown here: the directory has no series/"
        }
    ));
    doc.text("### Runs that did not open\n\n");
    let mut list = Table::new()
        .column("run", Align::Left)
        .column("outcome", Align::Left)
        .column_csv("kind", Align::Left, ["kind"])
        .column_csv("opening", Align::Right, ["opening_m_or_rad"])
        .column_csv("time [s]", Align::Right, ["sim_time_s"])
        .column_csv("opening rate at the end [1/s]", Align::Right, ["end_rate_per_s"])
        .column("reason", Align::Left);
    for &(i, kind) in &failed {
        let record = &data.records[i];
        let rate = data.series[i].as_ref().and_then(|s| s.end_rate);
        list.row(vec![
            Cell::text(data.labels[i].clone()),
            Cell::text(format!("{:?}", record.outcome).to_lowercase()),
            Cell {
                shown: kind.label().to_string(),
                fields: vec![kind.id().to_string()],
            },
            Cell {
                shown: data.opening_text(i),
                fields: vec![record.opening.to_string()],
            },
            Cell::number(Some(record.sim_time), 2),
            Cell {
                shown: rate.map_or("–".to_string(), |r| format!("{r:.2e}")),
                fields: vec![rate.map_or(String::new(), |r| r.to_string())],
            },
            Cell::text(record.abort_reason.clone().unwrap_or_default()),
        ]);
    }
    doc.table_shown(FAILURE_TABLES[1], list, Some(FAILURES_SHOWN));
}
