//! The figures of any study: a heat map of the key figures for every pair of
//! swept axes, and the runs' f_perp(t) and opening(t) curves overlaid.

use crate::error::InputError;
use crate::run::Outcome;
use crate::study::plot::heat::{HeatFigure, HeatPanel, render_heat};
use crate::study::plot::{self, Curve, Figure, Panel};
use crate::study::report::data::{CurveSet, Grouping, StudyData};
use crate::study::report::document::Document;
use crate::study::report::generic::{KeyFigures, figures_cells, figures_table, has_sensed};
use crate::study::store::{RunRecord, curves_file, heatmap_stem};
use crate::study::table::{Cell, markdown_text};

/// Pixel size of a curves figure.
const CURVES_SIZE: (u32, u32) = (1400, 900);
/// A curve set of at most this many runs gets a colour per run; a larger one a
/// colour per outcome.
const RUN_COLOURS: usize = 10;

/// A figure that could not be drawn: the report stops with it.
fn cannot_draw(data: &StudyData, file: &str, reason: String) -> InputError {
    InputError::new(data.path(), file, format!("cannot draw: {reason}"))
}

/// The key figure a heat map panel shows.
struct Metric {
    title: &'static str,
    digits: usize,
    value: fn(&KeyFigures) -> Option<f64>,
}

const METRICS: [Metric; 4] = [
    Metric {
        title: "opened [%]",
        digits: 0,
        value: |f| (f.runs > 0).then(|| 100.0 * f.opened as f64 / f.runs as f64),
    },
    Metric {
        title: "time to open, median [s]",
        digits: 1,
        value: |f| f.time_median,
    },
    Metric {
        title: "peak grasp force, median [N]",
        digits: 1,
        value: |f| f.peak_median,
    },
    Metric {
        title: "RMS f_perp measured [N]",
        digits: 3,
        value: |f| f.rms_measured,
    },
];

/// The key figures of the runs in each cell of `down` x `across`.
fn cells(data: &StudyData, down: &Grouping, across: &Grouping) -> Vec<Vec<KeyFigures>> {
    (0..down.values.len())
        .map(|d| {
            (0..across.values.len())
                .map(|a| {
                    let runs: Vec<&RunRecord> = (0..data.records.len())
                        .filter(|&i| down.of_run[i] == d && across.of_run[i] == a)
                        .map(|i| &data.records[i])
                        .collect();
                    KeyFigures::of(&runs)
                })
                .collect()
        })
        .collect()
}

/// A heat map (figure and table) for every pair of groupings with at least two values each.
pub fn heatmaps_section(doc: &mut Document, data: &StudyData) -> Result<(), InputError> {
    let varied: Vec<&Grouping> = data.groupings.iter().filter(|g| g.values.len() > 1).collect();
    if varied.len() < 2 {
        return Ok(());
    }
    doc.text(
        "## Heat maps\n\nFor every pair of swept axes, the key figures of the runs at each pair of values (the other \
         axes' runs pooled). Colours run from dark (lowest) to yellow (highest) within each panel; grey: no run \
         opened.\n\n",
    );
    for (i, first) in varied.iter().enumerate() {
        for second in &varied[i + 1..] {
            // The axis with more values goes down, where there is more room.
            let (down, across) = if second.values.len() > first.values.len() {
                (*second, *first)
            } else {
                (*first, *second)
            };
            heatmap(doc, data, down, across)?;
        }
    }
    Ok(())
}

fn heatmap(doc: &mut Document, data: &StudyData, down: &Grouping, across: &Grouping) -> Result<(), InputError> {
    let figures = cells(data, down, across);
    let panels = METRICS
        .iter()
        .map(|metric| HeatPanel {
            title: metric.title.to_string(),
            x_label: across.tick_name.clone(),
            y_label: down.tick_name.clone(),
            x_values: across.ticks.clone(),
            y_values: down.ticks.clone(),
            cells: figures
                .iter()
                .map(|row| row.iter().map(|f| (metric.value)(f)).collect())
                .collect(),
            digits: metric.digits,
        })
        .collect();
    let title = format!("{} (down) x {} (across)", down.name, across.name);
    let height = (2 * (150 + 28 * down.values.len() as u32)).max(900);
    let stem = heatmap_stem(&down.name, &across.name);
    let png = render_heat(
        &HeatFigure {
            title: title.clone(),
            panels,
            columns: 2,
        },
        (1400, height),
    )
    .map_err(|reason| cannot_draw(data, &format!("{stem}.png"), reason))?;
    doc.text(format!("### {}\n\n", markdown_text(&title)));
    doc.figure(format!("{stem}.png"), format!("Heat map: {title}"), png);
    let sensed = has_sensed(data);
    let mut table = figures_table(&[&down.name, &across.name], sensed);
    for (d, row) in figures.iter().enumerate() {
        for (a, f) in row.iter().enumerate() {
            let mut cells = vec![Cell::text(down.values[d].clone()), Cell::text(across.values[a].clone())];
            cells.extend(figures_cells(f, sensed));
            table.row(cells);
        }
    }
    doc.table(format!("{stem}.csv"), table);
    Ok(())
}

/// The curves of every curve set, or a note why there are none.
pub fn curves_section(doc: &mut Document, data: &StudyData) -> Result<(), InputError> {
    if !data.has_series() {
        doc.note(
            "no curves: the directory has no series/ (run the suite with --series-every N to record them); \
             timeouts are not told apart by their motion at the end",
        );
        return Ok(());
    }
    doc.text("## Curves\n\nf_perp (measured and estimated) and the opening over time, every run overlaid.\n\n");
    for set in &data.curve_sets {
        if set.runs.is_empty() {
            continue;
        }
        let file = curves_file(&set.name);
        let figure = curves_figure(data, set);
        let png = plot::render(&figure, CURVES_SIZE).map_err(|reason| cannot_draw(data, &file, reason))?;
        doc.figure(file, figure.title.clone(), png);
    }
    Ok(())
}

/// The colour and legend entry of each run of `set`: one per run for a few
/// runs; else one per value of the first grouping that has two to ten values
/// among them, or else one per outcome (opened, did not open), each named once.
fn colours(data: &StudyData, set: &CurveSet) -> Vec<(usize, usize, Option<String>)> {
    if set.runs.len() <= RUN_COLOURS {
        return set
            .runs
            .iter()
            .enumerate()
            .map(|(c, &i)| (i, c, Some(data.labels[i].clone())))
            .collect();
    }
    let distinct = |g: &Grouping| {
        let mut values: Vec<usize> = set.runs.iter().map(|&i| g.of_run[i]).collect();
        values.sort_unstable();
        values.dedup();
        values
    };
    let by_value = data
        .groupings
        .iter()
        .find(|g| (2..=RUN_COLOURS).contains(&distinct(g).len()));
    let groups: Vec<(String, Vec<usize>)> = match by_value {
        Some(g) => distinct(g)
            .into_iter()
            .map(|v| {
                let name = format!("{}={}", g.name.rsplit('.').next().unwrap_or(&g.name), g.ticks[v]);
                (name, set.runs.iter().copied().filter(|&i| g.of_run[i] == v).collect())
            })
            .collect(),
        None => {
            let opened = |i: &usize| data.records[*i].outcome == Outcome::Opened;
            let (ok, failed): (Vec<usize>, Vec<usize>) = set.runs.iter().partition(|i| opened(i));
            vec![("opened".to_string(), ok), ("did not open".to_string(), failed)]
        }
    };
    let mut order = Vec::new();
    for (colour, (name, runs)) in groups.iter().enumerate() {
        for (k, &i) in runs.iter().enumerate() {
            order.push((i, colour, (k == 0).then(|| format!("{name} ({})", runs.len()))));
        }
    }
    order
}

fn curves_figure(data: &StudyData, set: &CurveSet) -> Figure {
    let colours = colours(data, set);
    let panel = |title: &str, y_label: Option<String>, legend: bool, pick: &dyn Fn(usize) -> Vec<(f64, f64)>| Panel {
        title: title.to_string(),
        curves: colours
            .iter()
            .map(|(i, colour, label)| Curve {
                label: label.clone().unwrap_or_default(),
                points: pick(*i),
                colour: *colour,
                in_legend: legend && label.is_some(),
            })
            .collect(),
        y_label,
    };
    let series = |i: usize| data.series[i].as_ref().expect("a study with series");
    let named = if set.name.is_empty() {
        data.name().to_string()
    } else {
        format!("{}: {}", data.name(), set.name)
    };
    Figure {
        title: format!("{named}: {} runs", set.runs.len()),
        x_label: "t [s]".to_string(),
        y_label: "||f_perp|| [N]".to_string(),
        own_y: true,
        rows: vec![
            vec![
                panel("f_perp measured", None, true, &|i| series(i).f_perp_measured.clone()),
                panel("f_perp estimated", None, false, &|i| series(i).f_perp_estimated.clone()),
            ],
            vec![panel("opening", Some(set.unit.label().to_string()), false, &|i| {
                series(i).opening.clone()
            })],
        ],
    }
}
