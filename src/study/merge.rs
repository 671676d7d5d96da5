//! `mechlab merge`: joins the shards of a sweep into one directory, as if the
//! sweep had run on one machine.

use std::path::PathBuf;

use crate::commands::{EXIT_OPENED, report_input_error, report_output_error};
use crate::error::InputError;
use crate::files::same_file;
use crate::study::plan::Shard;
use crate::study::store::{
    MANIFEST, Manifest, Results, SERIES, StagedDir, SweepDir, default_dir_name, run_list, series_path,
};
use crate::study::sweep::print_runs;

/// Options of `mechlab merge`.
#[derive(Clone, Debug, Default)]
pub struct MergeArgs {
    /// The shard directories (at least one).
    pub dirs: Vec<PathBuf>,
    pub out: Option<PathBuf>,
}

/// Why a merge did not happen: bad shards (exit 2) or an output that could not be written (3).
enum MergeError {
    Input(InputError),
    Output(InputError),
}

impl From<InputError> for MergeError {
    fn from(error: InputError) -> Self {
        MergeError::Input(error)
    }
}

/// `mechlab merge`: returns the exit code.
pub fn merge_command(args: &MergeArgs) -> i32 {
    match merge(args) {
        Ok(dir) => {
            print_runs(&dir);
            EXIT_OPENED
        }
        Err(MergeError::Input(e)) => report_input_error(&e),
        Err(MergeError::Output(e)) => report_output_error(&e),
    }
}

fn merge(args: &MergeArgs) -> Result<SweepDir, MergeError> {
    let shards = args
        .dirs
        .iter()
        .map(|dir| SweepDir::open(dir))
        .collect::<Result<Vec<_>, _>>()?;
    let first = shards.first().expect("clap requires a directory");
    for shard in &shards[1..] {
        if let Some(difference) = first.manifest.difference(&shard.manifest) {
            return Err(InputError::new(
                &shard.path,
                MANIFEST,
                format!(
                    "is not a shard of the same sweep as {}: they differ in {difference}",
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
        .unwrap_or_else(|| PathBuf::from(default_dir_name(&first.manifest.scene_name)));
    if let Some(shard) = shards.iter().find(|shard| same_file(&out, &shard.path)) {
        return Err(InputError::new(
            &out,
            "--out",
            format!(
                "is the input shard {}; merge into another directory",
                shard.path.display()
            ),
        )
        .into());
    }
    let staged = StagedDir::create(&out, "--out")?;
    let cannot_write =
        |e: std::io::Error| MergeError::Output(InputError::new(&out, "--out", format!("cannot write: {e}")));
    std::fs::create_dir_all(staged.path().join(SERIES)).map_err(cannot_write)?;
    let mut rows = Vec::new();
    for shard in &shards {
        for (record, row) in shard.records.iter().zip(&shard.results.rows) {
            std::fs::copy(
                series_path(&shard.path, record.run),
                series_path(staged.path(), record.run),
            )
            .map_err(|e| {
                InputError::new(
                    &shard.path,
                    format!("{SERIES}/{}.csv", record.run),
                    format!("cannot copy: {e}"),
                )
            })?;
            rows.push((record.run, row.clone()));
        }
    }
    rows.sort_by_key(|(run, _)| *run);
    let results = Results {
        rows: rows.into_iter().map(|(_, row)| row).collect(),
        ..first.results.clone()
    };
    let mut digests: Vec<_> = shards.iter().flat_map(|s| s.manifest.digests.clone()).collect();
    digests.sort_by_key(|d| d.run);
    let manifest = Manifest {
        shard: Shard::WHOLE,
        digests,
        ..first.manifest.clone()
    };
    results
        .write(staged.path())
        .and_then(|()| manifest.write(staged.path()))
        .and_then(|()| staged.commit())
        .map_err(cannot_write)?;
    Ok(SweepDir::open(&out)?)
}

/// Every run of the product in exactly one shard.
fn check_coverage(shards: &[SweepDir]) -> Result<(), InputError> {
    let total = shards[0].manifest.total_runs;
    let mut holder: Vec<Option<&SweepDir>> = vec![None; total];
    for shard in shards {
        for run in shard.manifest.runs() {
            if let Some(other) = holder[run] {
                return Err(InputError::new(
                    &shard.path,
                    MANIFEST,
                    format!(
                        "shard {} overlaps {} (shard {}): both hold run {run}",
                        shard.manifest.shard,
                        other.path.display(),
                        other.manifest.shard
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
    let count = shards[0].manifest.shard.count;
    let hint = if shards.iter().all(|s| s.manifest.shard.count == count) {
        let absent: Vec<String> = (0..count)
            .filter(|index| shards.iter().all(|s| s.manifest.shard.index != *index))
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
            "runs {} of the {total} in the sweep are missing{hint}",
            run_list(&missing)
        ),
    ))
}
