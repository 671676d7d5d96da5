//! `mechlab merge`: joins the shards of a sweep or of a suite into one
//! directory, as if the study had run on one machine.

use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::exit::Exit;
use crate::files::{StagedDir, is_within, same_file};
use crate::study::pipeline::StudyError;
use crate::study::plan::Shard;
use crate::study::series::series_path;
use crate::study::store::{
    Manifest, Results, SERIES, SUITE_MANIFEST, StudyDir, StudyManifest, SuiteDir, SuiteManifest, SweepDir, run_list,
};
use crate::study::suite::print_suite;
use crate::study::sweep::print_runs;

/// Options of `mechlab merge`.
#[derive(Clone, Debug, Default)]
pub struct MergeArgs {
    /// The shard directories (at least one).
    pub dirs: Vec<PathBuf>,
    pub out: Option<PathBuf>,
}

/// `mechlab merge`. The first directory says whether the shards are a suite's
/// (`suite.json`) or a sweep's.
pub fn merge_command(args: &MergeArgs) -> Exit {
    let suite = args.dirs.first().is_some_and(|d| d.join(SUITE_MANIFEST).is_file());
    let merged = if suite {
        merge::<SuiteManifest>(args).map(|dir: SuiteDir| print_suite(&dir))
    } else {
        merge::<Manifest>(args).map(|dir: SweepDir| print_runs(&dir))
    };
    match merged {
        Ok(()) => Exit::Done,
        Err(e) => e.report(),
    }
}

fn merge<M: StudyManifest>(args: &MergeArgs) -> Result<StudyDir<M>, StudyError> {
    let shards = args
        .dirs
        .iter()
        .map(|dir| StudyDir::<M>::open(dir))
        .collect::<Result<Vec<_>, _>>()?;
    let first = shards.first().expect("clap requires a directory");
    for shard in &shards[1..] {
        if let Some(difference) = first.manifest.difference(&shard.manifest) {
            return Err(InputError::new(
                &shard.path,
                M::FILE,
                format!(
                    "is not a shard of the same {} as {}: they differ in {difference}",
                    M::COMMAND,
                    first.path.display()
                ),
            )
            .into());
        }
    }
    check_coverage(&shards)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| first.manifest.default_dir(Shard::WHOLE));
    for shard in &shards {
        let clash = if same_file(&out, &shard.path) {
            "is"
        } else if is_within(&out, &shard.path) {
            "lies inside"
        } else if is_within(&shard.path, &out) {
            "holds"
        } else {
            continue;
        };
        return Err(InputError::new(
            &out,
            "--out",
            format!(
                "{clash} the input shard {}; merge into a directory apart from the shards",
                shard.path.display()
            ),
        )
        .into());
    }
    let staged = StagedDir::create::<M>(&out, "--out")?;
    let cannot_write = |e: std::io::Error| StudyError::cannot_write(&out, &e);
    if first.manifest.has_series() {
        std::fs::create_dir_all(staged.path().join(SERIES)).map_err(cannot_write)?;
    }
    let mut rows = Vec::new();
    for shard in &shards {
        for (record, row) in shard.records.iter().zip(&shard.results.rows) {
            if first.manifest.has_series() {
                copy_series(&shard.path, staged.path(), record.run)?;
            }
            rows.push((record.run, row.clone()));
        }
    }
    rows.sort_by_key(|(run, _)| *run);
    let results = Results {
        rows: rows.into_iter().map(|(_, row)| row).collect(),
        ..first.results.clone()
    };
    let mut digests: Vec<_> = shards.iter().flat_map(|s| s.manifest.digests().to_vec()).collect();
    digests.sort_by_key(|d| d.run);
    results
        .write(staged.path())
        .and_then(|()| first.manifest.with_part(Shard::WHOLE, digests).write(staged.path()))
        .and_then(|()| staged.commit())
        .map_err(cannot_write)?;
    Ok(StudyDir::open(&out)?)
}

/// Copies run `run`'s series from a shard into the merged directory.
fn copy_series(shard: &Path, merged: &Path, run: usize) -> Result<(), InputError> {
    std::fs::copy(series_path(shard, run), series_path(merged, run))
        .map(drop)
        .map_err(|e| InputError::new(shard, format!("{SERIES}/{run}.csv"), format!("cannot copy: {e}")))
}

/// Every run of the study in exactly one shard.
fn check_coverage<M: StudyManifest>(shards: &[StudyDir<M>]) -> Result<(), InputError> {
    let total = shards[0].manifest.total_runs();
    let mut holder: Vec<Option<&StudyDir<M>>> = vec![None; total];
    for shard in shards {
        for run in shard.manifest.runs() {
            if let Some(other) = holder[run] {
                return Err(InputError::new(
                    &shard.path,
                    M::FILE,
                    format!(
                        "shard {} overlaps {} (shard {}): both hold run {run}",
                        shard.manifest.shard(),
                        other.path.display(),
                        other.manifest.shard()
                    ),
                ));
            }
            holder[run] = Some(shard);
        }
    }
    let missing: Vec<usize> = (0..total).filter(|run| holder[*run].is_none()).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let count = shards[0].manifest.shard().count;
    let hint = if shards.iter().all(|s| s.manifest.shard().count == count) {
        let absent: Vec<String> = (0..count)
            .filter(|index| shards.iter().all(|s| s.manifest.shard().index != *index))
            .map(|index| Shard { index, count }.to_string())
            .collect();
        format!(": shard {} not given", absent.join(", "))
    } else {
        String::new()
    };
    Err(InputError::new(
        &shards[0].path,
        "shards",
        format!(
            "runs {} of the {total} in the {} are missing{hint}",
            run_list(&missing),
            M::COMMAND
        ),
    ))
}
