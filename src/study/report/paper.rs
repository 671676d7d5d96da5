//! The paper's comparison as sections of a report: the claims, the ablations,
//! the pooled RMS beside the paper's numbers, the matched pairs and Fig. 5/6.
//! A report has them when its sweep is the paper's study: both strategies in
//! matched pairs, and at least one claim that the runs decide.

use crate::study::claims::{CLAIMS, Force};
use crate::study::compare::{MATCHED_TIME_PERCENT, pairs};
use crate::study::report::document::Document;
use crate::study::report::figures::{NotDrawn, draw_figures};
use crate::study::report::tables::{Ablation, ablation_table, claims_table, pairs_table, paper_table};
use crate::study::store::{PAPER_TABLES, RunRecord, SweepDir};

/// Whether the runs are the paper's study: matched pairs of both strategies, and
/// a claim those pairs decide.
pub fn is_paper_study(records: &[RunRecord]) -> bool {
    let found = pairs(records);
    !found.is_empty()
        && CLAIMS
            .iter()
            .any(|claim| (claim.check)(&found, Force::Estimated).is_some())
}

/// Appends the paper's sections; a figure the sweep lacks the runs for is a note.
pub fn paper_sections(doc: &mut Document, dir: &SweepDir, ablations: &[Ablation]) -> Result<(), NotDrawn> {
    doc.text("## The paper's claims\n\n");
    doc.table(PAPER_TABLES[0], claims_table(&dir.records, ablations));
    doc.text(
        "Each claim is checked on the matched pairs (see below) for the estimated force (what the robot sees) and \
         the measured one (ground truth). Verdicts: reproduced / not reproduced / – (the sweep lacks the runs). \
         \"Verdict differs in\": the ablations (`--ablation LABEL=DIR`, the same sweep with one thing changed) in \
         which a verdict differs from this sweep's.\n\n",
    );
    if !ablations.is_empty() {
        doc.text("## Factors and ablations: one thing changed at a time\n\n");
        doc.table(PAPER_TABLES[1], ablation_table(&dir.records, ablations));
        doc.text(
            "Each cell: the claim's key figure for the estimated and the measured force, and whether that \
             reproduces the claim (yes / no).\n\n",
        );
    }
    doc.text("## RMS of ||f_perp|| over all steps of all runs, beside the paper\n\n");
    doc.table(PAPER_TABLES[2], paper_table(&dir.records));
    doc.text(
        "measured: the force the grasp constraint transmits (physics engine); estimated: (J^T)^+ K (q_v - q), what \
         the robot sees. Pooled: sqrt(sum steps * rms^2 / sum steps). Reduction: hierarchical against conflicting. \
         Runs: conflicting + hierarchical.\n\n",
    );
    doc.text(format!(
        "## Both strategies pair by pair\n\nMatching rule: at each estimator and K, the hierarchy's runs and the \
         conflicting strategy's pair up in order of κ; a pair is matched when the times to open differ by at most \
         {MATCHED_TIME_PERCENT} %. Per speed: RMS x time to open / travel. Orientation errors: RMS of the tool's and of x_v's \
         (what both strategies regulate); sensed: (J^T)^+ (K (q_v - q) - D qd), the joint torque sensors' channel; \
         handle moment: RMS of the moment the robot exerts on the handle at the grasp (measured).\n\n"
    ));
    let (table, verdicts) = pairs_table(&dir.records);
    doc.table(PAPER_TABLES[3], table);
    let mut verdict_lines = String::new();
    for verdict in verdicts {
        verdict_lines += &format!("{verdict}\n");
    }
    doc.text(verdict_lines);
    let mut heading = false;
    for drawn in draw_figures(dir) {
        match drawn {
            Ok(drawn) => {
                if !heading {
                    doc.text("\n## Figures of the paper\n\n");
                    heading = true;
                }
                doc.figure(drawn.file, drawn.caption, drawn.png);
            }
            Err(NotDrawn::Missing(note)) => doc.note(note),
            Err(failed) => return Err(failed),
        }
    }
    doc.text("\n");
    Ok(())
}
