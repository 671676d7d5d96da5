//! The `--trace` CSV: one row per control step, the columns of [`Column::ALL`].

use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use crate::files::StagedFile;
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

/// Writes the trace as the run goes, under a temporary name; [`Observer::finish`]
/// moves the complete file into place (an earlier file there stays until then).
pub struct TraceWriter {
    csv: csv::Writer<BufWriter<File>>,
    /// The file `csv` writes to, moved into place when complete.
    staged: StagedFile,
    field: String,
    /// The values of the row being written.
    row: Vec<f64>,
}

impl TraceWriter {
    /// Starts the trace for `path` and writes the header for an arm with `joints` joints.
    pub fn create(path: &Path, joints: usize) -> std::io::Result<Self> {
        let staged = StagedFile::create(path)?;
        let mut csv = csv::Writer::from_writer(BufWriter::new(staged.handle()?));
        csv.write_record(header(joints)).map_err(io_error)?;
        Ok(TraceWriter {
            csv,
            staged,
            field: String::with_capacity(32),
            row: Vec::new(),
        })
    }

    fn number(&mut self, x: f64) -> std::io::Result<()> {
        self.field.clear();
        write!(self.field, "{x}").expect("writing to a String");
        self.csv.write_field(self.field.as_bytes()).map_err(io_error)?;
        Ok(())
    }
}

impl<const N: usize> Observer<N> for TraceWriter {
    fn step(&mut self, s: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        let mut row = std::mem::take(&mut self.row);
        columns::row(&Column::ALL, s, &mut row);
        let written = row.iter().try_for_each(|&x| self.number(x));
        self.row = row;
        written?;
        self.csv.write_record(None::<&[u8]>).map_err(io_error)?;
        Ok(())
    }

    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        self.csv.flush()?;
        self.staged.commit()
    }
}
