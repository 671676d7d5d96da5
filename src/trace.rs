//! The `--trace` CSV: one row per control step (or every `--trace-every`-th and
//! the last), the columns of [`Column::ALL`], numbers in full or rounded to
//! `--trace-precision` significant digits.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use crate::files::StagedFile;
use crate::run::columns::{Precision, Thinning};
use crate::run::{Column, Observer, StepSample, Summary, columns};
use crate::sim::World;

/// The trace's header row for an arm with `joints` joints, in column order.
pub fn header(joints: usize) -> Vec<String> {
    columns::header(&Column::ALL, joints)
}

/// A CSV error as the I/O error it is, its kind kept: a closed pipe stays `BrokenPipe`.
fn io_error(error: csv::Error) -> std::io::Error {
    match error.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => std::io::Error::other(format!("{other:?}")),
    }
}

/// Which rows a trace holds and how its numbers are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceFormat {
    /// Every this many steps (1: every step), and the last.
    pub every: u64,
    pub precision: Precision,
}

impl Default for TraceFormat {
    fn default() -> Self {
        TraceFormat {
            every: 1,
            precision: Precision::default(),
        }
    }
}

/// Writes the trace as the run goes, under a temporary name; [`Observer::finish`]
/// moves the complete file into place (an earlier file there stays until then).
pub struct TraceWriter {
    csv: csv::Writer<BufWriter<File>>,
    /// The file `csv` writes to, moved into place when complete.
    staged: StagedFile,
    field: String,
    /// The values of the row being written.
    row: Vec<f64>,
    thinning: Thinning,
    precision: Precision,
}

impl TraceWriter {
    /// Starts the trace for `path` and writes the header for an arm with `joints` joints.
    pub fn create(path: &Path, joints: usize) -> std::io::Result<Self> {
        TraceWriter::with_format(path, joints, TraceFormat::default())
    }

    /// A trace of the rows and precision `format` says.
    pub fn with_format(path: &Path, joints: usize, format: TraceFormat) -> std::io::Result<Self> {
        let staged = StagedFile::create(path)?;
        let mut csv = csv::Writer::from_writer(BufWriter::new(staged.handle()?));
        csv.write_record(header(joints)).map_err(io_error)?;
        Ok(TraceWriter {
            csv,
            staged,
            field: String::with_capacity(32),
            row: Vec::new(),
            thinning: Thinning::new(format.every),
            precision: format.precision,
        })
    }

    /// Writes one row of values.
    fn write_row(&mut self, row: &[f64]) -> std::io::Result<()> {
        for &x in row {
            self.precision.write(x, &mut self.field);
            self.csv.write_field(self.field.as_bytes()).map_err(io_error)?;
        }
        self.csv.write_record(None::<&[u8]>).map_err(io_error)
    }
}

impl<const N: usize> Observer<N> for TraceWriter {
    fn step(&mut self, s: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        let mut row = std::mem::take(&mut self.row);
        columns::row(&Column::ALL, s, &mut row);
        let written = if self.thinning.keep(s.step, &row) {
            self.write_row(&row)
        } else {
            Ok(())
        };
        self.row = row;
        written
    }

    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        if let Some(last) = self.thinning.last() {
            self.write_row(&last)?;
        }
        self.csv.flush()?;
        self.staged.commit()
    }
}
