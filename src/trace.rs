//! The `--trace` CSV of interface.md section 2: one row per control step.

use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use crate::files::StagedFile;
use crate::run::{Observer, StepSample, Summary};
use crate::sim::World;

/// The trace's header row for an arm with `joints` joints, in column order.
pub fn header(joints: usize) -> Vec<String> {
    let mut columns = vec!["t".to_string()];
    for prefix in ["q", "qv", "qd", "tau"] {
        columns.extend((0..joints).map(|i| format!("{prefix}{i}")));
    }
    for name in [
        "tcp_x",
        "tcp_y",
        "tcp_z",
        "tcp_qw",
        "tcp_qx",
        "tcp_qy",
        "tcp_qz",
        "f_est_x",
        "f_est_y",
        "f_est_z",
        "f_meas_x",
        "f_meas_y",
        "f_meas_z",
        "d_x",
        "d_y",
        "d_z",
        "tangent_x",
        "tangent_y",
        "tangent_z",
        "mech_pos",
        "mech_vel",
        "f_perp_est",
        "f_perp_meas",
    ] {
        columns.push(name.to_string());
    }
    columns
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
        self.number(s.t)?;
        for v in [&s.q, &s.q_v, &s.qd, &s.tau] {
            for &x in v.iter() {
                self.number(x)?;
            }
        }
        let p = s.tcp.translation.vector;
        let r = s.tcp.rotation;
        for x in [p.x, p.y, p.z, r.w, r.i, r.j, r.k] {
            self.number(x)?;
        }
        for v in [&s.f_est, &s.f_meas, &s.d, &s.tangent] {
            for &x in v.iter() {
                self.number(x)?;
            }
        }
        for x in [s.mech_pos, s.mech_vel, s.f_perp_est, s.f_perp_meas] {
            self.number(x)?;
        }
        self.csv.write_record(None::<&[u8]>).map_err(io_error)?;
        Ok(())
    }

    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        self.csv.flush()?;
        self.staged.commit()
    }
}
