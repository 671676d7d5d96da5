//! What a study directory may hold, so that a command may replace it: its
//! manifest, its results, its series, and what `mechlab report` writes into it.
//! The report's file names follow from the manifest alone.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::files::OutputListing;
use crate::study::series::series_path;
use crate::study::store::manifest::safe_name;
use crate::study::store::{Estimator, RESULTS, StudyManifest};

/// The report's markdown file, beside the figures.
pub const REPORT: &str = "report.md";
/// The tables of the paper's comparison, as CSV.
pub const PAPER_TABLES: [&str; 4] = ["claims.csv", "ablations.csv", "paper_rms.csv", "pairs.csv"];
/// The table of all runs together, when nothing groups them.
pub const OVERALL_TABLE: &str = "overall.csv";
/// The failures counted by kind, and every run that did not open.
pub const FAILURE_TABLES: [&str; 2] = ["failure_kinds.csv", "failures.csv"];

/// The paper's figures a report draws (section IV).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaperFigure {
    Fig5,
    Fig6,
}

impl PaperFigure {
    pub const ALL: [PaperFigure; 2] = [PaperFigure::Fig5, PaperFigure::Fig6];

    /// The figure's file for the runs of one estimator: `fig5.png` for fixed d,
    /// `fig5_<estimator>.png` for another.
    pub fn file(self, estimator: Estimator) -> String {
        let name = match self {
            PaperFigure::Fig5 => "fig5",
            PaperFigure::Fig6 => "fig6",
        };
        match estimator {
            Estimator::Fixed => format!("{name}.png"),
            other => format!("{name}_{}.png", other.name()),
        }
    }
}

/// The table of the runs grouped by `grouping` (an axis' key, or "class").
pub fn group_table_file(grouping: &str) -> String {
    format!("by_{}.csv", safe_name(grouping))
}

/// The heat map over two groupings, as `<stem>.png` and `<stem>.csv`.
pub fn heatmap_stem(down: &str, across: &str) -> String {
    format!("heatmap_{}_x_{}", safe_name(down), safe_name(across))
}

/// The curves of a set of runs: a sweep's (`set` empty), or a suite's class.
pub fn curves_file(set: &str) -> String {
    if set.is_empty() {
        "curves.png".to_string()
    } else {
        format!("curves_{}.png", safe_name(set))
    }
}

/// Every file a report of a study with `groupings` and curve sets `sets` may write.
pub fn report_files(groupings: &[String], sets: &[String]) -> Vec<String> {
    let mut files = vec![REPORT.to_string(), OVERALL_TABLE.to_string()];
    files.extend(PAPER_TABLES.map(String::from));
    files.extend(FAILURE_TABLES.map(String::from));
    let figures = Estimator::ALL
        .into_iter()
        .flat_map(|estimator| PaperFigure::ALL.map(|figure| figure.file(estimator)));
    files.extend(figures);
    files.extend(groupings.iter().map(|g| group_table_file(g)));
    for (i, down) in groupings.iter().enumerate() {
        for across in &groupings[i + 1..] {
            for (a, b) in [(down, across), (across, down)] {
                let stem = heatmap_stem(a, b);
                files.extend([format!("{stem}.png"), format!("{stem}.csv")]);
            }
        }
    }
    files.extend(sets.iter().map(|s| curves_file(s)));
    files
}

/// The files of a study directory: manifest, results, series (if it has
/// them), and what `mechlab report` writes into it.
fn study_files<M: StudyManifest>(text: &str) -> Result<BTreeSet<PathBuf>, String> {
    let manifest: M = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let mut files: BTreeSet<PathBuf> = [M::FILE, RESULTS].iter().map(PathBuf::from).collect();
    if manifest.has_series() {
        files.extend(manifest.digests().iter().map(|d| series_path(Path::new(""), d.run)));
    }
    let (groupings, sets) = manifest.report_names();
    files.extend(report_files(&groupings, &sets).into_iter().map(PathBuf::from));
    Ok(files)
}

impl<M: StudyManifest> OutputListing for M {
    const LISTING: &'static str = M::FILE;
    const WRITER: &'static str = M::COMMAND;
    fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String> {
        study_files::<M>(text)
    }
}
