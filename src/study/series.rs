//! `series/<run>.csv` of a sweep: the per-step forces and opening its plots need,
//! written as the run goes and read back by `mechlab report`.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::run::{Observer, StepSample, Summary};
use crate::sim::World;
use crate::study::store::{SERIES, open_study_file};

/// One row of `series/<run>.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesRow {
    pub t: f64,
    pub f_perp_est: f64,
    pub f_perp_meas: f64,
    pub mech_pos: f64,
}

/// The path of a run's series inside a sweep directory.
pub fn series_path(dir: &Path, run: usize) -> PathBuf {
    dir.join(SERIES).join(format!("{run}.csv"))
}

/// Writes a run's series as it goes (an [`Observer`]).
pub struct SeriesWriter {
    csv: csv::Writer<BufWriter<File>>,
}

impl SeriesWriter {
    pub fn create(dir: &Path, run: usize) -> std::io::Result<SeriesWriter> {
        let path = series_path(dir, run);
        std::fs::create_dir_all(path.parent().expect("series files live in a folder"))?;
        Ok(SeriesWriter {
            csv: csv::Writer::from_writer(BufWriter::new(File::create(path)?)),
        })
    }
}

impl<const N: usize> Observer<N> for SeriesWriter {
    fn step(&mut self, s: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        self.csv.serialize(SeriesRow {
            t: s.t,
            f_perp_est: s.f_perp_est,
            f_perp_meas: s.f_perp_meas,
            mech_pos: s.mech_pos,
        })?;
        Ok(())
    }

    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        self.csv.flush()
    }
}

/// Reads a run's series.
pub fn read_series(dir: &Path, run: usize) -> Result<Vec<SeriesRow>, InputError> {
    let path = series_path(dir, run);
    let problem =
        |e: &dyn std::fmt::Display| InputError::new(dir, format!("{SERIES}/{run}.csv"), format!("cannot read: {e}"));
    csv::Reader::from_reader(open_study_file(&path).map_err(|e| problem(&e))?)
        .deserialize()
        .collect::<Result<Vec<SeriesRow>, _>>()
        .map_err(|e| problem(&e))
}
