//! A sweep or a suite directory as the report reads it: its runs, how they
//! group (a sweep's axes, a suite's classes), a label per run, and what the
//! curves and the failure kinds need from each run's series.

use std::path::Path;

use toml::Value;

use crate::error::InputError;
use crate::study::failures::{FailureKind, classify, end_rate};
use crate::study::plan::{Axis, cell};
use crate::study::plot::thin;
use crate::study::series::{SeriesRow, read_series};
use crate::study::store::{RunRecord, SUITE_MANIFEST, StudyManifest, SuiteDir, SweepDir, not_a_study};

/// Points kept of each curve for drawing.
const CURVE_POINTS: usize = 1500;

/// The study directory read.
pub enum Source {
    Sweep(SweepDir),
    Suite(SuiteDir),
}

/// How the opening of a set of runs is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpeningUnit {
    Metres,
    Degrees,
    /// Mixed or unknown: as the series hold it.
    AsGiven,
}

impl OpeningUnit {
    pub fn label(self) -> &'static str {
        match self {
            OpeningUnit::Metres => "opening [m]",
            OpeningUnit::Degrees => "opening [deg]",
            OpeningUnit::AsGiven => "opening [m or rad]",
        }
    }

    fn scale(self) -> f64 {
        match self {
            OpeningUnit::Degrees => 180.0 / std::f64::consts::PI,
            _ => 1.0,
        }
    }

    /// The unit of a mechanism kind named `kind` (a class or a `mechanism.kind`).
    pub fn of_kind(kind: &str) -> OpeningUnit {
        match kind {
            "revolute" | "door" | "latched_door" => OpeningUnit::Degrees,
            "prismatic" | "drawer" | "sliding_door" => OpeningUnit::Metres,
            _ => OpeningUnit::AsGiven,
        }
    }
}

/// One way of grouping the runs: a swept axis, or a suite's classes.
pub struct Grouping {
    /// The axis' key, or "class".
    pub name: String,
    /// A label per value.
    pub values: Vec<String>,
    /// A shorter label per value, for the ticks of a heat map.
    pub ticks: Vec<String>,
    /// What the ticks name: the axis' key, with the keys of table values.
    pub tick_name: String,
    /// The value index of every run.
    pub of_run: Vec<usize>,
}

/// The runs whose curves share a figure: a sweep's all, a suite's of one class.
pub struct CurveSet {
    /// The class, or empty for a sweep.
    pub name: String,
    pub unit: OpeningUnit,
    /// Indices into the study's runs.
    pub runs: Vec<usize>,
}

/// What the report keeps of a run's series.
pub struct RunSeries {
    pub end_rate: Option<f64>,
    pub f_perp_measured: Vec<(f64, f64)>,
    pub f_perp_estimated: Vec<(f64, f64)>,
    /// In the unit of its curve set.
    pub opening: Vec<(f64, f64)>,
}

/// A study directory read for the report.
pub struct StudyData {
    pub source: Source,
    pub records: Vec<RunRecord>,
    /// A short label per run: its swept values, or its scene file.
    pub labels: Vec<String>,
    pub groupings: Vec<Grouping>,
    pub curve_sets: Vec<CurveSet>,
    /// Per run, if the directory holds series.
    pub series: Vec<Option<RunSeries>>,
}

impl StudyData {
    /// Reads the sweep or suite directory `dir`, its series included.
    pub fn open(dir: &Path) -> Result<StudyData, InputError> {
        if let Some(e) = not_a_study(dir) {
            return Err(e);
        }
        let mut data = if dir.join(SUITE_MANIFEST).is_file() {
            suite_data(SuiteDir::open(dir)?)
        } else {
            sweep_data(SweepDir::open(dir)?)
        };
        data.read_series(dir)?;
        Ok(data)
    }

    /// The name the report is titled by: the scene's, or the suite's.
    pub fn name(&self) -> &str {
        match &self.source {
            Source::Sweep(dir) => &dir.manifest.scene_name,
            Source::Suite(dir) => &dir.manifest.name,
        }
    }

    /// The directory read.
    pub fn path(&self) -> &Path {
        match &self.source {
            Source::Sweep(dir) => &dir.path,
            Source::Suite(dir) => &dir.path,
        }
    }

    pub fn has_series(&self) -> bool {
        match &self.source {
            Source::Sweep(dir) => dir.manifest.has_series(),
            Source::Suite(dir) => dir.manifest.has_series(),
        }
    }

    /// Run `i`'s final opening as text, in degrees where its mechanism turns.
    pub fn opening_text(&self, i: usize) -> String {
        let opening = self.records[i].opening;
        let unit = self.curve_sets.iter().find(|s| s.runs.contains(&i)).map(|s| s.unit);
        match unit {
            Some(OpeningUnit::Degrees) => format!("{:.1} deg", opening.to_degrees()),
            Some(OpeningUnit::Metres) => format!("{opening:.4} m"),
            _ => format!("{opening:.4}"),
        }
    }

    /// Why run `i` did not open, if it did not.
    pub fn failure(&self, i: usize) -> Option<FailureKind> {
        let rate = self.series[i].as_ref().and_then(|s| s.end_rate);
        classify(&self.records[i], rate)
    }

    fn read_series(&mut self, dir: &Path) -> Result<(), InputError> {
        self.series = (0..self.records.len()).map(|_| None).collect();
        if !self.has_series() {
            return Ok(());
        }
        for set in &self.curve_sets {
            let scale = set.unit.scale();
            for &i in &set.runs {
                let rows = read_series(dir, self.records[i].run)?;
                let curve = |value: &dyn Fn(&SeriesRow) -> f64| {
                    thin(&rows.iter().map(|r| (r.t, value(r))).collect::<Vec<_>>(), CURVE_POINTS)
                };
                self.series[i] = Some(RunSeries {
                    end_rate: end_rate(&rows),
                    f_perp_measured: curve(&|r| r.f_perp_meas),
                    f_perp_estimated: curve(&|r| r.f_perp_est),
                    opening: curve(&|r| r.mech_pos * scale),
                });
            }
        }
        Ok(())
    }
}

/// How the values of a sweep axis are named.
pub struct AxisLabels {
    /// A plain value as written; a table (a linked entry, or a key set to a
    /// table) by the entries that differ among the axis' values, `key=value`
    /// with the key's last part.
    pub values: Vec<String>,
    /// The same without the keys, for the ticks of a heat map.
    pub ticks: Vec<String>,
    /// The keys the ticks leave out (empty for plain values).
    pub keys: Vec<String>,
}

/// The labels of the values of `axis`.
pub fn value_labels(axis: &Axis) -> AxisLabels {
    let tables: Option<Vec<&toml::Table>> = axis.values.iter().map(Value::as_table).collect();
    let Some(tables) = tables.filter(|t| !t.is_empty()) else {
        let values: Vec<String> = axis.values.iter().map(cell).collect();
        return AxisLabels {
            ticks: values.clone(),
            values,
            keys: Vec::new(),
        };
    };
    let mut keys: Vec<&String> = Vec::new();
    for key in tables.iter().flat_map(|t| t.keys()) {
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    keys.retain(|k| tables.iter().any(|t| t.get(*k) != tables[0].get(*k)));
    let short = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let mut labels = AxisLabels {
        values: Vec::new(),
        ticks: Vec::new(),
        keys: keys.iter().map(|k| short(k)).collect(),
    };
    for (table, value) in tables.iter().zip(&axis.values) {
        let parts: Vec<(String, String)> = keys
            .iter()
            .filter_map(|k| table.get(*k).map(|v| (short(k), cell(v))))
            .collect();
        if parts.is_empty() {
            labels.values.push(cell(value));
            labels.ticks.push(cell(value));
        } else {
            let named: Vec<String> = parts.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let bare: Vec<&str> = parts.iter().map(|(_, v)| v.as_str()).collect();
            labels.values.push(named.join(", "));
            labels.ticks.push(bare.join(", "));
        }
    }
    labels
}

/// The unit of a sweep's openings: from the scene's `mechanism.kind`, unless swept.
fn sweep_unit(dir: &SweepDir) -> OpeningUnit {
    let swept = dir.manifest.product.keys().iter().any(|k| k.starts_with("mechanism."));
    let scene: Option<toml::Table> = dir.manifest.scene_toml.parse().ok();
    let mechanism = scene
        .as_ref()
        .and_then(|s| s.get("mechanism"))
        .and_then(Value::as_table);
    match mechanism {
        Some(m) if !swept && !m.contains_key("urdf") => {
            OpeningUnit::of_kind(m.get("kind").and_then(Value::as_str).unwrap_or(""))
        }
        _ => OpeningUnit::AsGiven,
    }
}

/// A sweep run's label: its index and its value on every axis.
fn run_label(run: usize, groupings: &[Grouping], axes: &[Axis], i: usize) -> String {
    let values: Vec<String> = groupings
        .iter()
        .zip(axes)
        .map(|(g, axis)| {
            let label = &g.values[g.of_run[i]];
            if axis.values.iter().all(Value::is_table) {
                label.clone()
            } else {
                format!("{}={label}", axis.key.rsplit('.').next().unwrap_or(&axis.key))
            }
        })
        .collect();
    if values.is_empty() {
        format!("run {run}")
    } else {
        format!("run {run}: {}", values.join(", "))
    }
}

fn sweep_data(dir: SweepDir) -> StudyData {
    let product = &dir.manifest.product;
    let digits: Vec<Vec<usize>> = dir.records.iter().map(|r| product.digits(r.run)).collect();
    let groupings: Vec<Grouping> = product
        .axes
        .iter()
        .enumerate()
        .map(|(a, axis)| {
            let labels = value_labels(axis);
            Grouping {
                name: axis.key.clone(),
                tick_name: if labels.keys.is_empty() {
                    axis.key.clone()
                } else {
                    format!("{} ({})", axis.key, labels.keys.join(", "))
                },
                values: labels.values,
                ticks: labels.ticks,
                of_run: digits.iter().map(|d| d[a]).collect(),
            }
        })
        .collect();
    let labels = (dir.records.iter().enumerate())
        .map(|(i, r)| run_label(r.run, &groupings, &product.axes, i))
        .collect();
    let curve_sets = vec![CurveSet {
        name: String::new(),
        unit: sweep_unit(&dir),
        runs: (0..dir.records.len()).collect(),
    }];
    StudyData {
        records: dir.records.clone(),
        labels,
        groupings,
        curve_sets,
        series: Vec::new(),
        source: Source::Sweep(dir),
    }
}

fn suite_data(dir: SuiteDir) -> StudyData {
    let scenes = &dir.manifest.scenes;
    let runs: Vec<usize> = dir.records.iter().map(|r| r.run).collect();
    let mut classes: Vec<String> = runs.iter().map(|run| scenes[*run].class.clone()).collect();
    classes.sort();
    classes.dedup();
    let of_run: Vec<usize> = runs
        .iter()
        .map(|run| classes.iter().position(|c| *c == scenes[*run].class).expect("listed"))
        .collect();
    let labels = runs
        .iter()
        .map(|run| {
            let file = Path::new(&scenes[*run].file);
            file.file_stem()
                .unwrap_or(file.as_os_str())
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    let curve_sets = classes
        .iter()
        .enumerate()
        .map(|(c, class)| CurveSet {
            name: class.clone(),
            unit: OpeningUnit::of_kind(class),
            runs: (0..runs.len()).filter(|i| of_run[*i] == c).collect(),
        })
        .collect();
    StudyData {
        records: dir.records.clone(),
        labels,
        groupings: vec![Grouping {
            name: "class".to_string(),
            tick_name: "class".to_string(),
            ticks: classes.clone(),
            values: classes,
            of_run,
        }],
        curve_sets,
        series: Vec::new(),
        source: Source::Suite(dir),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(items: &[&str]) -> Vec<String> {
        items.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn table_values_are_labelled_by_the_entries_that_differ() {
        let axis = Axis::parse_over(
            r#"pair={"robot.stiffness" = 40.0, "controller.strategy" = "hierarchical"},{"robot.stiffness" = 40.0, "controller.strategy" = "conflicting"}"#,
        )
        .unwrap();
        let labels = value_labels(&axis);
        assert_eq!(
            labels.values,
            strings(&["strategy=hierarchical", "strategy=conflicting"])
        );
        assert_eq!(labels.ticks, strings(&["hierarchical", "conflicting"]));
        assert_eq!(labels.keys, strings(&["strategy"]));
        let plain = value_labels(&Axis::parse_over("controller.kappa=5,10.5").unwrap());
        assert_eq!(plain.values, strings(&["5", "10.5"]));
        assert!(plain.keys.is_empty());
        assert_eq!(OpeningUnit::of_kind("latched_door"), OpeningUnit::Degrees);
        assert_eq!(OpeningUnit::of_kind("shelf"), OpeningUnit::AsGiven);
    }
}
