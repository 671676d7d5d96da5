//! `mechlab report`: a report of any sweep or suite (per swept axis or per
//! class the opened rate with its 95 % interval, times and forces; heat maps
//! over pairs of axes; overlaid curves; failures by kind), with the paper's
//! comparison (section IV, Fig. 5 and 6) first when the sweep is the paper's
//! study. Markdown, PNG figures and a CSV file of every table.

mod data;
mod document;
mod figures;
mod generic;
mod paper;
mod tables;
mod visuals;

use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::exit::{Exit, report_input_error, report_output_error};
use crate::files::{same_file, write_file};
use crate::run::Outcome;
use crate::scene::{is_linked_sweep_key, sweep_entry_keys};
use crate::study::generate::GENERATE_MANIFEST;
use crate::study::plan::cell;
use crate::study::store::{MANIFEST, REPORT, SUITE_MANIFEST, StudyManifest, SweepDir};
use crate::study::table::markdown_text;
use data::{Source, StudyData};
use document::Document;
use figures::NotDrawn;
use tables::Ablation;

/// Options of `mechlab report`.
#[derive(Clone, Debug, Default)]
pub struct ReportArgs {
    /// A sweep or suite directory (merged, or one unsharded study).
    pub dir: PathBuf,
    /// Where report.md, the figures and the tables go; default: the study directory.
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

/// Opens the sweep directory of an ablation; a suite's is refused saying so.
fn open_sweep(dir: &Path) -> Result<SweepDir, InputError> {
    if dir.join(SUITE_MANIFEST).is_file() {
        return Err(InputError::new(
            dir,
            SUITE_MANIFEST,
            "is a directory written by `mechlab suite`; an ablation is the paper's sweep with one thing changed: \
             give a directory written by `mechlab sweep` (or `mechlab merge` of its shards)",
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
                "holds another study ({manifest}); the report goes into the study directory itself or a folder of \
                 its own"
            ),
        )),
        None => Ok(()),
    }
}

/// `mechlab report`.
pub fn report_command(args: &ReportArgs) -> Exit {
    let data = match StudyData::open(&args.dir) {
        Ok(data) => data,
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
    let out = args.out.clone().unwrap_or_else(|| args.dir.clone());
    if let Err(e) = check_out(&out, &args.dir) {
        return report_input_error(&e);
    }
    let doc = match build(&data, &ablations) {
        Ok(doc) => doc,
        Err(e) => return report_input_error(&e),
    };
    if let Err(e) = std::fs::create_dir_all(&out) {
        return report_input_error(&InputError::new(&out, "--out", format!("cannot create: {e}")));
    }
    let markdown = doc.markdown();
    let files = doc
        .files()
        .chain([(REPORT, std::borrow::Cow::Borrowed(markdown.as_bytes()))]);
    for (name, contents) in files {
        if let Err(e) = write_file(&out.join(name), &contents) {
            return report_output_error(&InputError::new(&out, name, format!("cannot write: {e}")));
        }
    }
    for note in &doc.notes {
        eprintln!("note: {note}");
    }
    print!("{markdown}");
    Exit::Done
}

/// The report of `data`: the paper's sections first for the paper's study, then
/// those of any study. Reads and draws everything; writes nothing.
fn build(data: &StudyData, ablations: &[Ablation]) -> Result<Document, InputError> {
    let mut doc = Document::new();
    let paper = match &data.source {
        Source::Sweep(dir) if paper::is_paper_study(&dir.records) => Some(dir),
        _ => None,
    };
    let opened = data.records.iter().filter(|r| r.outcome == Outcome::Opened).count();
    let name = markdown_text(data.name());
    match &data.source {
        Source::Sweep(dir) => {
            let what = if paper.is_some() {
                "hierarchical vs conflicting"
            } else {
                "sweep report"
            };
            doc.text(format!("# {name}: {what}\n\n"));
            doc.text(format!(
                "Generated by `mechlab report` from the sweep of `{}` ({} runs, {opened} opened). Swept: {}.\n\n",
                markdown_text(&dir.manifest.scene),
                dir.records.len(),
                swept_axes(dir)
            ));
        }
        Source::Suite(dir) => {
            doc.text(format!("# {name}: suite report\n\n"));
            let sets = if dir.manifest.sets.is_empty() {
                String::new()
            } else {
                format!("; --set {}", markdown_text(&dir.manifest.sets.join(", --set ")))
            };
            doc.text(format!(
                "Generated by `mechlab report` from the suite `{name}` ({} scenes, {opened} opened{sets}).\n\n",
                dir.records.len()
            ));
        }
    }
    shard_note(&mut doc, data);
    if let Some(dir) = paper {
        match paper::paper_sections(&mut doc, dir, ablations) {
            Ok(()) => {}
            Err(NotDrawn::Failed(e)) => return Err(e),
            Err(NotDrawn::Missing(note)) => doc.note(note),
        }
    } else if !ablations.is_empty() {
        doc.note("--ablation is not used: the sweep is not the paper's study (no matched pairs of both strategies)");
    }
    generic::key_figures_section(&mut doc, data);
    visuals::heatmaps_section(&mut doc, data)?;
    visuals::curves_section(&mut doc, data)?;
    generic::failures_section(&mut doc, data);
    Ok(doc)
}

/// A note when the directory holds one shard of the study only.
fn shard_note(doc: &mut Document, data: &StudyData) {
    let (shard, total) = match &data.source {
        Source::Sweep(dir) => (dir.manifest.shard(), dir.manifest.total_runs()),
        Source::Suite(dir) => (dir.manifest.shard(), dir.manifest.total_runs()),
    };
    if !shard.is_whole() {
        doc.note(format!(
            "this directory holds shard {shard} only ({} of {total} runs); `mechlab merge` the shards for the whole \
             study",
            data.records.len(),
        ));
    }
}

/// The swept axes and their values, for the report's first paragraph.
fn swept_axes(dir: &SweepDir) -> String {
    let axes: Vec<String> = dir
        .manifest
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
    if axes.is_empty() {
        "nothing".to_string()
    } else {
        axes.join(" x ")
    }
}
