//! The paper's Fig. 5 and 6 drawn from a sweep's series: both strategies at
//! the paper's conditions, the measured and the estimated force.

use crate::control::strategy::StrategyKind;
use crate::error::InputError;
use crate::run::Outcome;
use crate::study::compare::{Pair, estimators, pairs};
use crate::study::plot::{self, Figure, Panel};
use crate::study::report::tables::estimator_label;
use crate::study::series::{SeriesRow, read_series};
use crate::study::store::{Estimator, PaperFigure, SweepDir};

/// Pixel size of a figure.
const FIGURE_SIZE: (u32, u32) = (1400, 900);

/// Whether two parameter values are the same setting.
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Which runs a figure of the paper shows: both strategies at two conditions.
struct FigureSpec {
    figure: PaperFigure,
    caption: &'static str,
    /// (K [N m/rad], kappa [N/s]) of each curve.
    conditions: [(f64, f64); 2],
    /// The label of a curve.
    label: fn(f64, f64) -> String,
}

const FIGURES: [FigureSpec; 2] = [
    FigureSpec {
        figure: PaperFigure::Fig5,
        caption: "Fig. 5: κ = 10 N/s, K = 40 and 200 N m/rad",
        conditions: [(40.0, 10.0), (200.0, 10.0)],
        label: |k, _| format!("K = {k} N m/rad"),
    },
    FigureSpec {
        figure: PaperFigure::Fig6,
        caption: "Fig. 6: K = 100 N m/rad, κ = 5 and 15 N/s",
        conditions: [(100.0, 5.0), (100.0, 15.0)],
        label: |_, kappa| format!("κ = {kappa} N/s"),
    },
];

/// A figure that was drawn: its file (relative to the report), caption and PNG.
pub struct Drawn {
    pub file: String,
    pub caption: String,
    pub png: Vec<u8>,
}

/// Why a figure was not drawn.
pub enum NotDrawn {
    /// The sweep lacks a run it shows: a note for the report.
    Missing(String),
    /// Its series or its file could not be read or written.
    Failed(InputError),
}

/// The matched pair whose hierarchical run has the paper's condition (K, kappa).
fn find_pair<'a>(pairs: &[Pair<'a>], estimator: Estimator, (k, kappa): (f64, f64)) -> Result<Pair<'a>, String> {
    let matching: Vec<&Pair> = pairs
        .iter()
        .filter(|p| {
            p.estimator == estimator
                && p.stiffness.uniform().is_some_and(|s| same(s, k))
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

/// Draws the paper's figures for the runs of every estimator, one as each is taken.
pub fn draw_figures(dir: &SweepDir) -> impl Iterator<Item = Result<Drawn, NotDrawn>> + '_ {
    estimators(&dir.records)
        .into_iter()
        .flat_map(move |estimator| FIGURES.iter().map(move |spec| draw_figure(dir, spec, estimator)))
}

/// Draws one of the paper's figures for the runs of one estimator.
fn draw_figure(dir: &SweepDir, spec: &FigureSpec, estimator: Estimator) -> Result<Drawn, NotDrawn> {
    let file = spec.figure.file(estimator);
    let missing = |reason: String| NotDrawn::Missing(format!("{file} not drawn: {reason}"));
    let strategies = [
        (StrategyKind::Hierarchical, "hierarchical (task hierarchy)"),
        (StrategyKind::Conflicting, "conflicting (previous approach)"),
    ];
    let pairs = pairs(&dir.records);
    let mut series: Vec<Vec<(String, Vec<SeriesRow>)>> = Vec::new();
    for (strategy, _) in strategies {
        let mut curves = Vec::new();
        for (k, kappa) in spec.conditions {
            let pair = find_pair(&pairs, estimator, (k, kappa)).map_err(missing)?;
            let run = if strategy == StrategyKind::Hierarchical {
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
    let panel = |column: usize, force: &str, value: fn(&SeriesRow) -> f64| {
        Panel::of(
            format!("{}, {force}", strategies[column].1),
            series[column]
                .iter()
                .map(|(label, rows)| (label.clone(), rows.iter().map(|row| (row.t, value(row))).collect())),
        )
    };
    let figure = Figure {
        title: format!("{} ({})", spec.caption, estimator_label(estimator)),
        x_label: "t [s]".to_string(),
        y_label: "||f_perp|| [N]".to_string(),
        own_y: false,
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
    let png = plot::render(&figure, FIGURE_SIZE)
        .map_err(|reason| NotDrawn::Failed(InputError::new(&dir.path, &file, format!("cannot draw: {reason}"))))?;
    Ok(Drawn {
        file,
        caption: figure.title,
        png,
    })
}
