//! The manifests of study directories (`sweep.json`, `suite.json`): what a
//! directory holds and what merge and report check before they trust it.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::files::read_manifest;
use crate::study::plan::{Product, Shard, cell};
use crate::study::store::{MANIFEST, RunDigest, SUITE_MANIFEST};

/// The manifest of a study directory (a sweep's or a suite's): what merge and
/// report check before they trust the directory.
pub trait StudyManifest: Clone + Serialize + DeserializeOwned {
    /// The manifest's file name in the directory.
    const FILE: &'static str;
    /// The command that writes such directories, for messages.
    const COMMAND: &'static str;

    /// The runs of the whole study.
    fn total_runs(&self) -> usize;
    /// The part of the study this directory holds.
    fn shard(&self) -> Shard;
    /// Checksums of every run's files held here, in run order.
    fn digests(&self) -> &[RunDigest];
    /// The same manifest for another part of the study, with that part's checksums.
    fn with_part(&self, shard: Shard, digests: Vec<RunDigest>) -> Self;
    /// The names of the leading columns of `results.csv` (before the `--json` fields).
    fn leading_keys(&self) -> Vec<String>;
    /// The leading cells run `run` of the study has in `results.csv`.
    fn leading_cells(&self, run: usize) -> Vec<String>;
    /// Every how many steps `series/<run>.csv` has a row, if the directory holds series.
    fn series_every(&self) -> Option<u64>;
    /// Whether the directory holds `series/<run>.csv`.
    fn has_series(&self) -> bool {
        self.series_every().is_some()
    }
    /// What makes `other` part of a different study, if anything.
    fn difference(&self, other: &Self) -> Option<&'static str>;
    /// What is inconsistent inside the manifest: (key, reason).
    fn problem(&self) -> Option<(&'static str, String)>;
    /// What names the default output directory: the scene's name, or the suite's.
    fn name(&self) -> &str;
    /// What a report of the study groups its runs by (a sweep's axes, a suite's
    /// "class") and the sets of runs it draws curves of (a sweep's one, a suite's
    /// classes): the report's file names follow from them.
    fn report_names(&self) -> (Vec<String>, Vec<String>);

    /// Where the study of `shard` goes by default: `<command>-<name>[-shard-K-of-N]`.
    fn default_dir(&self, shard: Shard) -> PathBuf {
        default_dir(Self::COMMAND, self.name(), shard)
    }

    /// The run indices this directory holds.
    fn runs(&self) -> Vec<usize> {
        self.shard().runs(self.total_runs()).collect()
    }

    fn read(dir: &Path) -> Result<Self, InputError> {
        let path = dir.join(Self::FILE);
        let text = read_manifest(&path).map_err(|e| {
            InputError::new(
                dir,
                Self::FILE,
                format!(
                    "cannot read ({e}); is this a directory written by `mechlab {}`?",
                    Self::COMMAND
                ),
            )
        })?;
        let manifest: Self = serde_json::from_str(&text)
            .map_err(|e| InputError::new(&path, "file", format!("not a {} manifest: {e}", Self::COMMAND)))?;
        let Shard { index, count } = manifest.shard();
        if count == 0 || index >= count {
            return Err(InputError::new(
                &path,
                "shard",
                format!("{index}/{count} is not a shard"),
            ));
        }
        if let Some((key, reason)) = manifest.problem() {
            return Err(InputError::new(&path, key, reason));
        }
        Ok(manifest)
    }

    fn write(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).expect("a manifest serialises");
        std::fs::write(dir.join(Self::FILE), text + "\n")
    }
}

/// What a sweep directory holds, so that merge and report can check it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The scene file as the user named it.
    pub scene: String,
    /// The scene's `name`.
    pub scene_name: String,
    /// The scene file's text: shards of one sweep must have run the same scene.
    pub scene_toml: String,
    pub mechlab_version: String,
    pub product: Product,
    pub total_runs: usize,
    /// The runs held here: this shard of the product.
    pub shard: Shard,
    /// Checksums of every run's row and series, in run order: edited or cut-off
    /// files are refused.
    pub digests: Vec<RunDigest>,
}

impl StudyManifest for Manifest {
    const FILE: &'static str = MANIFEST;
    const COMMAND: &'static str = "sweep";

    /// Every step.
    fn series_every(&self) -> Option<u64> {
        Some(1)
    }

    fn total_runs(&self) -> usize {
        self.total_runs
    }

    fn shard(&self) -> Shard {
        self.shard
    }

    fn digests(&self) -> &[RunDigest] {
        &self.digests
    }

    fn with_part(&self, shard: Shard, digests: Vec<RunDigest>) -> Self {
        Manifest {
            shard,
            digests,
            ..self.clone()
        }
    }

    fn leading_keys(&self) -> Vec<String> {
        self.product.keys()
    }

    fn leading_cells(&self, run: usize) -> Vec<String> {
        self.product.point(run).iter().map(|o| cell(&o.value)).collect()
    }

    /// Shards and the path the scene was named by aside.
    fn difference(&self, other: &Manifest) -> Option<&'static str> {
        if self.scene_name != other.scene_name {
            Some("the scene name")
        } else if self.scene_toml != other.scene_toml {
            Some("the scene file's contents")
        } else if self.product != other.product {
            Some("the swept keys or values")
        } else if self.mechlab_version != other.mechlab_version {
            Some("the mechlab version")
        } else {
            None
        }
    }

    fn problem(&self) -> Option<(&'static str, String)> {
        (self.product.run_count() != Some(self.total_runs)).then(|| {
            (
                "total_runs",
                format!("{} is not the number of runs of the product", self.total_runs),
            )
        })
    }

    fn name(&self) -> &str {
        &self.scene_name
    }

    fn report_names(&self) -> (Vec<String>, Vec<String>) {
        let axes = self.product.axes.iter().map(|a| a.key.clone()).collect();
        (axes, vec![String::new()])
    }
}

/// One scene of a suite as its manifest holds it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SuiteScene {
    /// The scene file as the suite found it.
    pub file: String,
    /// The scene's class (its `class` key, else its mechanism kind).
    pub class: String,
    /// FNV-1a hash of the file's text, hex: shards must have run the same files.
    pub digest: String,
}

/// What a suite directory holds (`suite.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteManifest {
    /// Names the default output directory (`suite-<name>`).
    pub name: String,
    /// Every scene of the suite in run order, also those outside this shard.
    pub scenes: Vec<SuiteScene>,
    /// The `--set` overrides applied to every scene, as given.
    pub sets: Vec<String>,
    /// `--series-every N`: the directory holds `series/<run>.csv` with a row every N steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series_every: Option<u64>,
    pub mechlab_version: String,
    /// The runs held here: this shard of the scenes.
    pub shard: Shard,
    /// Checksums of every run's row, in run order: edited files are refused.
    pub digests: Vec<RunDigest>,
}

impl StudyManifest for SuiteManifest {
    const FILE: &'static str = SUITE_MANIFEST;
    const COMMAND: &'static str = "suite";

    fn series_every(&self) -> Option<u64> {
        self.series_every
    }

    fn total_runs(&self) -> usize {
        self.scenes.len()
    }

    fn shard(&self) -> Shard {
        self.shard
    }

    fn digests(&self) -> &[RunDigest] {
        &self.digests
    }

    fn with_part(&self, shard: Shard, digests: Vec<RunDigest>) -> Self {
        SuiteManifest {
            shard,
            digests,
            ..self.clone()
        }
    }

    fn leading_keys(&self) -> Vec<String> {
        SUITE_KEYS.iter().map(|k| k.to_string()).collect()
    }

    fn leading_cells(&self, run: usize) -> Vec<String> {
        let scene = &self.scenes[run];
        vec![scene.file.clone(), scene.class.clone()]
    }

    /// Shards and the folder the scenes were found in aside.
    fn difference(&self, other: &SuiteManifest) -> Option<&'static str> {
        let identity = |m: &SuiteManifest| -> Vec<(String, String)> {
            m.scenes
                .iter()
                .map(|s| {
                    let name = Path::new(&s.file).file_name().unwrap_or_default();
                    (name.to_string_lossy().into_owned(), s.digest.clone())
                })
                .collect()
        };
        if identity(self) != identity(other) {
            Some("the scene list (file names or contents)")
        } else if self.sets != other.sets {
            Some("the --set overrides")
        } else if self.series_every != other.series_every {
            Some("the --series-every setting")
        } else if self.mechlab_version != other.mechlab_version {
            Some("the mechlab version")
        } else {
            None
        }
    }

    fn problem(&self) -> Option<(&'static str, String)> {
        self.scenes
            .is_empty()
            .then(|| ("scenes", "a suite has at least one scene".to_string()))
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn report_names(&self) -> (Vec<String>, Vec<String>) {
        let mut classes: Vec<String> = self.scenes.iter().map(|s| s.class.clone()).collect();
        classes.sort();
        classes.dedup();
        (vec!["class".to_string()], classes)
    }
}

/// The leading columns of a suite's `results.csv`.
pub const SUITE_KEYS: [&str; 2] = ["file", "class"];

/// `name` with every character but letters, digits, `-`, `_` and `.` replaced
/// by `_`: safe as (part of) a file name, never leading out of a folder.
pub fn safe_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `<command>-<name>`, with `-shard-K-of-N` for a shard, in the working directory;
/// the name made [`safe_name`], so that no scene name leads out of the working directory.
fn default_dir(command: &str, name: &str, shard: Shard) -> PathBuf {
    let safe = safe_name(name);
    if shard.is_whole() {
        PathBuf::from(format!("{command}-{safe}"))
    } else {
        PathBuf::from(format!("{command}-{safe}-shard-{}-of-{}", shard.index, shard.count))
    }
}
