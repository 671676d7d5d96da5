//! `mechlab report`: the study beside the paper (section IV, Fig. 5 and 6) as a
//! markdown report and PNG figures.

mod figures;
mod tables;

use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::exit::{Exit, report_input_error, report_output_error};
use crate::files::{same_file, write_file};
use crate::run::Outcome;
use crate::scene::{is_linked_sweep_key, sweep_entry_keys};
use crate::study::compare::MATCHED_TIME_PERCENT;
use crate::study::generate::GENERATE_MANIFEST;
use crate::study::plan::cell;
use crate::study::store::{MANIFEST, REPORT, SUITE_MANIFEST, SweepDir};
use crate::study::table::markdown_text;
use figures::{Drawn, NotDrawn, draw_figures};
use tables::{Ablation, ablation_table, claims_table, pairs_table, paper_table};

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

/// `mechlab report`.
pub fn report_command(args: &ReportArgs) -> Exit {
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
    for drawn in draw_figures(&dir, &out) {
        match drawn {
            Ok(drawn) => figures.push(drawn),
            Err(NotDrawn::Missing(note)) => notes.push(note),
            Err(NotDrawn::Failed(e)) => return report_input_error(&e),
        }
    }
    let markdown = render(&dir, &ablations, &figures, &notes);
    if let Err(e) = write_file(&out.join(REPORT), markdown.as_bytes()) {
        return report_output_error(&InputError::new(&out, REPORT, format!("cannot write: {e}")));
    }
    for note in &notes {
        eprintln!("note: {note}");
    }
    print!("{markdown}");
    Exit::Done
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
