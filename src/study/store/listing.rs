//! What a study directory may hold, so that a command may replace it: its
//! manifest, its results, a sweep's series, and what `mechlab report` writes
//! into a sweep's.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::files::OutputListing;
use crate::study::series::series_path;
use crate::study::store::{Estimator, RESULTS, StudyManifest};

/// The report's markdown file, beside the figures.
pub const REPORT: &str = "report.md";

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

/// The files of a study directory: manifest, results and (a sweep's) series,
/// and the report `mechlab report` writes into it.
fn study_files<M: StudyManifest>(text: &str) -> Result<BTreeSet<PathBuf>, String> {
    let manifest: M = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let mut files: BTreeSet<PathBuf> = [M::FILE, RESULTS].iter().map(PathBuf::from).collect();
    if manifest.has_series() {
        files.extend(manifest.digests().iter().map(|d| series_path(Path::new(""), d.run)));
        files.insert(PathBuf::from(REPORT));
        let figures = Estimator::ALL
            .into_iter()
            .flat_map(|estimator| PaperFigure::ALL.map(|figure| figure.file(estimator)));
        files.extend(figures.map(PathBuf::from));
    }
    Ok(files)
}

impl<M: StudyManifest> OutputListing for M {
    const LISTING: &'static str = M::FILE;
    const WRITER: &'static str = M::COMMAND;
    fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String> {
        study_files::<M>(text)
    }
}
