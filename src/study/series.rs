//! `series/<run>.csv` of a sweep (and of a suite run with `--series-every`): the
//! per-step forces and opening the report's plots need, written as the run goes
//! (every step, or every N-th and the last) and read back by `mechlab report`.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::run::columns::Thinning;
use crate::run::{Column, Observer, StepSample, Summary, columns};
use crate::sim::World;
use crate::study::store::{SERIES, open_study_file};

/// The columns of `series/<run>.csv`.
pub const SERIES_COLUMNS: [Column; 4] = [Column::T, Column::FPerpEst, Column::FPerpMeas, Column::MechPos];

/// One row of `series/<run>.csv` as read back: its fields are [`SERIES_COLUMNS`].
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
    /// Whether the header is written (with the first row).
    started: bool,
    /// The values of the row being written.
    row: Vec<f64>,
    thinning: Thinning,
}

impl SeriesWriter {
    /// The series of run `run`, a row every `every` steps and the last.
    pub fn create(dir: &Path, run: usize, every: u64) -> std::io::Result<SeriesWriter> {
        let path = series_path(dir, run);
        std::fs::create_dir_all(path.parent().expect("series files live in a folder"))?;
        Ok(SeriesWriter {
            csv: csv::Writer::from_writer(BufWriter::new(File::create(path)?)),
            started: false,
            row: Vec::with_capacity(SERIES_COLUMNS.len()),
            thinning: Thinning::new(every),
        })
    }
}

impl<const N: usize> Observer<N> for SeriesWriter {
    fn step(&mut self, s: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        if !self.started {
            self.csv.write_record(columns::header(&SERIES_COLUMNS, N))?;
            self.started = true;
        }
        columns::row(&SERIES_COLUMNS, s, &mut self.row);
        if self.thinning.keep(s.step, &self.row) {
            self.csv.serialize(&self.row)?;
        }
        Ok(())
    }

    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        if let Some(last) = self.thinning.last() {
            self.csv.serialize(&last)?;
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_read_back_are_the_series_columns() {
        let mut csv = csv::Writer::from_writer(Vec::new());
        csv.serialize(SeriesRow {
            t: 0.0,
            f_perp_est: 0.0,
            f_perp_meas: 0.0,
            mech_pos: 0.0,
        })
        .unwrap();
        let written = String::from_utf8(csv.into_inner().unwrap()).unwrap();
        let header = written.lines().next().unwrap();
        assert_eq!(header, columns::header(&SERIES_COLUMNS, 7).join(","));
    }
}
