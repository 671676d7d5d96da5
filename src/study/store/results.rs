//! `results.csv`: a row per run, the leading keys (a sweep's swept values, a
//! suite's file and class), the `--json` fields, then the facts the report
//! groups by; and the typed record that report, merge and suite read back.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use csv::StringRecord;
use serde::{Deserialize, Deserializer, Serialize};

use crate::control::estimator::EstimatorKind;
use crate::control::strategy::StrategyKind;
use crate::error::InputError;
use crate::run::{Outcome, Summary};
use crate::scene::{FIXED_ESTIMATOR, STRATEGIES, Scene, VELOCITY_FILTER_ESTIMATOR};
use crate::study::store::{RESULTS, open_study_file};

/// `robot.stiffness` of a run: one number when every joint has it, else one per joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Stiffness {
    Uniform(f64),
    PerJoint(Vec<f64>),
}

impl Stiffness {
    /// The stiffness of joints `k` [N m/rad].
    pub fn of(k: &[f64]) -> Stiffness {
        match k {
            [first, ..] if k.iter().all(|x| x == first) => Stiffness::Uniform(*first),
            _ => Stiffness::PerJoint(k.to_vec()),
        }
    }

    /// The stiffness of every joint, when they have one.
    pub fn uniform(&self) -> Option<f64> {
        match self {
            Stiffness::Uniform(k) => Some(*k),
            Stiffness::PerJoint(_) => None,
        }
    }
}

/// As `results.csv` holds it: the number, or the list as TOML.
impl fmt::Display for Stiffness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stiffness::Uniform(k) => write!(f, "{k}"),
            Stiffness::PerJoint(k) => {
                let list = toml::Value::Array(k.iter().map(|x| toml::Value::Float(*x)).collect());
                write!(f, "{list}")
            }
        }
    }
}

impl FromStr for Stiffness {
    type Err = String;
    fn from_str(text: &str) -> Result<Stiffness, String> {
        if let Ok(k) = text.parse() {
            return Ok(Stiffness::Uniform(k));
        }
        text.parse::<toml::Value>()
            .ok()
            .and_then(|list| list.try_into().ok())
            .map(Stiffness::PerJoint)
            .ok_or_else(|| format!("`{text}` is not a stiffness (a number, or a list of them)"))
    }
}

impl From<Stiffness> for String {
    fn from(stiffness: Stiffness) -> String {
        stiffness.to_string()
    }
}

impl TryFrom<String> for Stiffness {
    type Error = String;
    fn try_from(text: String) -> Result<Stiffness, String> {
        text.parse()
    }
}

/// `controller.estimator.kind` of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "&'static str", try_from = "String")]
pub enum Estimator {
    Fixed,
    VelocityFilter,
}

impl Estimator {
    /// In the order the paper reports them.
    pub const ALL: [Estimator; 2] = [Estimator::Fixed, Estimator::VelocityFilter];

    pub fn of(kind: &EstimatorKind) -> Estimator {
        match kind {
            EstimatorKind::Fixed => Estimator::Fixed,
            EstimatorKind::VelocityFilter { .. } => Estimator::VelocityFilter,
        }
    }

    /// The scene's name of it.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Fixed => FIXED_ESTIMATOR,
            Estimator::VelocityFilter => VELOCITY_FILTER_ESTIMATOR,
        }
    }
}

impl From<Estimator> for &'static str {
    fn from(estimator: Estimator) -> &'static str {
        estimator.name()
    }
}

impl TryFrom<String> for Estimator {
    type Error = String;
    fn try_from(name: String) -> Result<Estimator, String> {
        Estimator::ALL
            .into_iter()
            .find(|e| e.name() == name)
            .ok_or_else(|| format!("`{name}` is not an estimator"))
    }
}

/// A strategy by its scene name (the summary's `strategy` field).
fn strategy_named<'de, D: Deserializer<'de>>(deserializer: D) -> Result<StrategyKind, D::Error> {
    let name = String::deserialize(deserializer)?;
    STRATEGIES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, kind)| *kind)
        .ok_or_else(|| serde::de::Error::custom(format!("`{name}` is not a strategy")))
}

/// What a study knows about a run beyond its `--json` summary: its index (in the
/// product, or in the suite's scene list) and the settings the report groups by,
/// whether swept or from the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunFacts {
    pub run: usize,
    pub stiffness: Stiffness,
    pub kappa: f64,
    pub estimator: Estimator,
    /// `controller.orientation_gain` [1/s].
    pub orientation_gain: f64,
}

impl RunFacts {
    /// The facts of run `run` of `scene`.
    pub fn of(run: usize, scene: &Scene) -> RunFacts {
        RunFacts {
            run,
            stiffness: Stiffness::of(scene.robot.stiffness.as_slice()),
            kappa: scene.controller.kappa,
            estimator: Estimator::of(&scene.controller.estimator),
            orientation_gain: scene.controller.orientation_gain,
        }
    }
}

/// A run as `results.csv` holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct FinishedRun {
    /// The leading cells: a sweep's swept values, a suite's file and class.
    pub leading: Vec<String>,
    pub summary: Summary,
    pub facts: RunFacts,
}

/// The columns of `results.csv` that report and merge read back.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct RunRecord {
    #[serde(deserialize_with = "strategy_named")]
    pub strategy: StrategyKind,
    pub outcome: Outcome,
    pub abort_reason: Option<String>,
    pub opening: f64,
    pub time_to_open: Option<f64>,
    pub sim_time: f64,
    pub steps: u64,
    pub rms_f_perp_estimated: f64,
    pub rms_f_perp_measured: f64,
    pub peak_force_measured: f64,
    /// Absent from the results of older versions.
    #[serde(default)]
    pub rms_orientation_error: Option<f64>,
    pub run: usize,
    pub stiffness: Stiffness,
    pub kappa: f64,
    pub estimator: Estimator,
    /// Absent from the results of older versions.
    #[serde(default)]
    pub orientation_gain: Option<f64>,
    /// RMS f_perp of the joint-torque channel [N], in results that have it.
    #[serde(default)]
    pub rms_f_perp_sensed: Option<f64>,
    /// Speed along d over the last 2 s [m/s], in results that have it.
    #[serde(default)]
    pub final_speed: Option<f64>,
    /// Estimated pull along d at the end [N], in results that have it.
    #[serde(default)]
    pub final_pull: Option<f64>,
    /// RMS and peak moment on the handle [N m], in results that have them.
    #[serde(default)]
    pub rms_handle_moment: Option<f64>,
    #[serde(default)]
    pub peak_handle_moment: Option<f64>,
    /// RMS orientation error of x_v [rad], in results that have it.
    #[serde(default)]
    pub rms_orientation_error_virtual: Option<f64>,
}

/// `results.csv`: the leading keys, the `--json` fields, then the [`RunFacts`].
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    pub header: StringRecord,
    /// How many leading columns there are.
    pub swept: usize,
    pub rows: Vec<StringRecord>,
}

impl Results {
    /// The table of finished runs, in run order, under the leading columns `keys`.
    pub fn new(keys: &[String], runs: &[FinishedRun]) -> Results {
        let records: Vec<_> = runs
            .iter()
            .map(|run| (&run.leading, csv_record(&(&run.summary, &run.facts))))
            .collect();
        let header = records
            .first()
            .map(|(_, (fields, _))| keys.iter().map(String::as_str).chain(fields.iter()).collect())
            .unwrap_or_default();
        let rows = records
            .iter()
            .map(|(leading, (_, values))| leading.iter().map(String::as_str).chain(values.iter()).collect())
            .collect();
        Results {
            header,
            swept: keys.len(),
            rows,
        }
    }

    /// Reads `dir/results.csv`; `swept` is the number of leading columns.
    pub fn read(dir: &Path, swept: usize) -> Result<Results, InputError> {
        let path = dir.join(RESULTS);
        let problem = |e: &dyn std::fmt::Display| InputError::new(dir, RESULTS, format!("cannot read: {e}"));
        let mut reader = csv::Reader::from_reader(open_study_file(&path).map_err(|e| problem(&e))?);
        let header = reader.headers().map_err(|e| problem(&e))?.clone();
        let rows = reader
            .records()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| problem(&e))?;
        Ok(Results { header, swept, rows })
    }

    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let mut writer = csv::Writer::from_path(dir.join(RESULTS))?;
        writer.write_record(&self.header)?;
        for row in &self.rows {
            writer.write_record(row)?;
        }
        writer.flush()
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The leading keys.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.header.iter().take(self.swept)
    }

    /// Every row's [`RunRecord`], or what is wrong with a row.
    pub fn records(&self) -> Result<Vec<RunRecord>, String> {
        self.rows
            .iter()
            .enumerate()
            .map(|(i, row)| {
                row.deserialize(Some(&self.header))
                    .map_err(|e| format!("row {}: {e}", i + 1))
            })
            .collect()
    }
}

/// The header and the record a serialisable row gives in CSV (field names in
/// declaration order, the way the csv crate writes them).
fn csv_record(row: &impl Serialize) -> (StringRecord, StringRecord) {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.serialize(row).expect("summaries serialise to CSV");
    let bytes = writer.into_inner().expect("writing to memory");
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader.headers().expect("the header just written").clone();
    let record = reader
        .records()
        .next()
        .expect("the record just written")
        .expect("the record just written");
    (header, record)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stiffness_reads_back_as_written() {
        for (k, text) in [
            (vec![100.0; 7], "100"),
            (vec![0.5; 6], "0.5"),
            (vec![40.0, 200.0, 1e-3], "[40.0, 200.0, 0.001]"),
        ] {
            let stiffness = Stiffness::of(&k);
            assert_eq!(stiffness.to_string(), text);
            assert_eq!(text.parse::<Stiffness>(), Ok(stiffness));
        }
        assert!("soft".parse::<Stiffness>().is_err());
    }
}
