//! The time series under `/plots`, buffered in memory and sent in columns (one
//! chunk per entity and batch) so that recording costs little per step. The two
//! f_perp series (the paper's figures) get one value per control step; the others
//! are sampled with the 3D state, at the recording's frame rate.

use rerun::{EntityPath, RecordingStream, RecordingStreamResult, Scalars, SeriesLines};

use super::{ESTIMATED_COLOR, MEASURED_COLOR, TimeIndex};
use crate::run::{Column, StepSample};

/// Steps buffered before they are sent.
const BATCH_STEPS: usize = 4096;

/// One plotted entity: a per-step column (one line, or one per joint), or a
/// figure of the step that is not a column.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Quantity {
    Column(Column),
    FAlongDEstimated,
    FAlongDMeasured,
    /// The task error of a priority level (0 = highest).
    TaskError(usize),
}

/// How often a quantity is plotted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cadence {
    /// At every control step.
    EveryStep,
    /// With the 3D state, at the recording's frame rate.
    WithFrames,
}

impl Quantity {
    /// The quantities of `cadence` of a step whose controller reports `levels` priority levels.
    fn all(levels: usize, cadence: Cadence) -> Vec<Quantity> {
        let mut all = vec![
            Quantity::Column(Column::FPerpEst),
            Quantity::Column(Column::FPerpMeas),
            Quantity::FAlongDEstimated,
            Quantity::FAlongDMeasured,
            Quantity::Column(Column::MechPos),
            Quantity::Column(Column::Q),
            Quantity::Column(Column::Qv),
            Quantity::Column(Column::Tau),
        ];
        all.extend((0..levels).map(Quantity::TaskError));
        all.retain(|q| q.cadence() == cadence);
        all
    }

    fn cadence(self) -> Cadence {
        match self {
            Quantity::Column(Column::FPerpEst | Column::FPerpMeas) => Cadence::EveryStep,
            _ => Cadence::WithFrames,
        }
    }

    fn path(self) -> String {
        match self {
            Quantity::Column(Column::FPerpEst) => "/plots/f_perp/estimated".into(),
            Quantity::Column(Column::FPerpMeas) => "/plots/f_perp/measured".into(),
            Quantity::Column(Column::MechPos) => "/plots/opening".into(),
            Quantity::Column(Column::Qv) => "/plots/q_v".into(),
            Quantity::Column(column) => format!("/plots/{}", column.name()),
            Quantity::FAlongDEstimated => "/plots/f_along_d/estimated".into(),
            Quantity::FAlongDMeasured => "/plots/f_along_d/measured".into(),
            Quantity::TaskError(level) => format!("/plots/task_error/level_{}", level + 1),
        }
    }

    /// Values per step: one, or one per joint of an arm with `joints` joints.
    fn width(self, joints: usize) -> usize {
        match self {
            Quantity::Column(column) => column.width(joints),
            _ => 1,
        }
    }

    /// Appends the step's `width()` values to `column`.
    fn push_values<const N: usize>(self, s: &StepSample<N>, column: &mut Vec<f64>) {
        let scalar = match self {
            Quantity::Column(c) => return c.push_values(s, column),
            Quantity::FAlongDEstimated => s.f_est.dot(&s.d),
            Quantity::FAlongDMeasured => s.f_meas.dot(&s.d),
            Quantity::TaskError(level) => s.diagnostics.levels[level].error,
        };
        column.push(scalar);
    }

    /// The legend entries (and colour) of the lines of an arm with `joints` joints.
    fn style(self, joints: usize) -> SeriesLines {
        let names = |name: &str| SeriesLines::new().with_names([name.to_string()]);
        match self {
            Quantity::Column(Column::FPerpEst) | Quantity::FAlongDEstimated => {
                names("estimated").with_colors([ESTIMATED_COLOR])
            }
            Quantity::Column(Column::FPerpMeas) | Quantity::FAlongDMeasured => {
                names("measured").with_colors([MEASURED_COLOR])
            }
            Quantity::Column(Column::MechPos) => names("opening"),
            Quantity::Column(Column::Q | Column::Qv | Column::Qd | Column::Tau) => {
                SeriesLines::new().with_names((1..=joints).map(|j| format!("joint {j}")))
            }
            Quantity::Column(column) => names(column.name()),
            Quantity::TaskError(level) => names(&format!("level {}", level + 1)),
        }
    }
}

/// The quantities of one cadence of the steps not yet sent, column by column.
pub struct PlotBuffer {
    cadence: Cadence,
    quantities: Vec<(Quantity, EntityPath)>,
    /// Priority levels the buffered steps report.
    levels: Option<usize>,
    /// Joints of the arm.
    joints: usize,
    times: TimeIndex,
    /// `values[i]` belongs to `quantities[i]`.
    values: Vec<Vec<f64>>,
}

impl PlotBuffer {
    pub fn new(cadence: Cadence) -> Self {
        PlotBuffer {
            cadence,
            quantities: Vec::new(),
            levels: None,
            joints: 0,
            times: TimeIndex::default(),
            values: Vec::new(),
        }
    }

    /// Buffers one step; sends a full batch, or the steps before the controller's level count changed.
    pub fn push<const N: usize>(
        &mut self,
        stream: &RecordingStream,
        sample: &StepSample<N>,
    ) -> RecordingStreamResult<()> {
        let levels = sample.diagnostics.level_count;
        if self.levels != Some(levels) {
            self.send(stream)?;
            self.joints = N;
            self.start_series(stream, levels)?;
        }
        self.times.push(sample.t, sample.step);
        for ((quantity, _), column) in self.quantities.iter().zip(&mut self.values) {
            quantity.push_values(sample, column);
        }
        if self.times.len() >= BATCH_STEPS {
            self.send(stream)?;
        }
        Ok(())
    }

    /// Switches to the quantities of a controller with `levels` priority levels and logs their legends.
    fn start_series(&mut self, stream: &RecordingStream, levels: usize) -> RecordingStreamResult<()> {
        self.levels = Some(levels);
        self.quantities = Quantity::all(levels, self.cadence)
            .into_iter()
            .map(|q| (q, EntityPath::from(q.path().as_str())))
            .collect();
        self.values = self
            .quantities
            .iter()
            .map(|(q, _)| Vec::with_capacity(BATCH_STEPS * q.width(self.joints)))
            .collect();
        for (quantity, path) in &self.quantities {
            stream.log_static(path.clone(), &quantity.style(self.joints))?;
        }
        Ok(())
    }

    /// Sends the buffered steps, one chunk per quantity.
    pub fn send(&mut self, stream: &RecordingStream) -> RecordingStreamResult<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let rows = self.times.len();
        let times = self.times.take_columns();
        for ((quantity, path), column) in self.quantities.iter().zip(&mut self.values) {
            let width = quantity.width(self.joints);
            let scalars = Scalars::new(column.drain(..)).columns(std::iter::repeat_n(width, rows))?;
            stream.send_columns(path.clone(), times.clone(), scalars)?;
        }
        Ok(())
    }
}
