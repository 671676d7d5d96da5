//! The per-step columns: one definition of their names and values, which the
//! trace, the recording's plots and a sweep's series take theirs from.

use super::StepSample;

/// A group of per-step columns: a scalar, a vector (x, y, z), the tool pose
/// (position and quaternion) or one value per joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    T,
    Q,
    Qv,
    Qd,
    Tau,
    Tcp,
    FEst,
    FMeas,
    D,
    Tangent,
    MechPos,
    MechVel,
    FPerpEst,
    FPerpMeas,
    FPerpSensed,
    ContactForce,
}

/// Suffixes of the tool pose's columns.
const POSE: [&str; 7] = ["x", "y", "z", "qw", "qx", "qy", "qz"];
/// Suffixes of a vector's columns.
const AXES: [&str; 3] = ["x", "y", "z"];

impl Column {
    /// Every group, in the trace's order.
    pub const ALL: [Column; 16] = [
        Column::T,
        Column::Q,
        Column::Qv,
        Column::Qd,
        Column::Tau,
        Column::Tcp,
        Column::FEst,
        Column::FMeas,
        Column::D,
        Column::Tangent,
        Column::MechPos,
        Column::MechVel,
        Column::FPerpEst,
        Column::FPerpMeas,
        Column::FPerpSensed,
        Column::ContactForce,
    ];

    /// The group's name: a scalar column's own, else the prefix of its columns.
    pub fn name(self) -> &'static str {
        match self {
            Column::T => "t",
            Column::Q => "q",
            Column::Qv => "qv",
            Column::Qd => "qd",
            Column::Tau => "tau",
            Column::Tcp => "tcp",
            Column::FEst => "f_est",
            Column::FMeas => "f_meas",
            Column::D => "d",
            Column::Tangent => "tangent",
            Column::MechPos => "mech_pos",
            Column::MechVel => "mech_vel",
            Column::FPerpEst => "f_perp_est",
            Column::FPerpMeas => "f_perp_meas",
            Column::FPerpSensed => "f_perp_sensed",
            Column::ContactForce => "contact_force",
        }
    }

    /// The names of the group's columns for an arm with `joints` joints.
    pub fn names(self, joints: usize) -> Vec<String> {
        let name = self.name();
        match self {
            Column::Q | Column::Qv | Column::Qd | Column::Tau => (0..joints).map(|i| format!("{name}{i}")).collect(),
            Column::Tcp => POSE.iter().map(|s| format!("{name}_{s}")).collect(),
            Column::FEst | Column::FMeas | Column::D | Column::Tangent => {
                AXES.iter().map(|s| format!("{name}_{s}")).collect()
            }
            _ => vec![name.to_string()],
        }
    }

    /// Values per step for an arm with `joints` joints.
    pub fn width(self, joints: usize) -> usize {
        match self {
            Column::Q | Column::Qv | Column::Qd | Column::Tau => joints,
            Column::Tcp => POSE.len(),
            Column::FEst | Column::FMeas | Column::D | Column::Tangent => AXES.len(),
            _ => 1,
        }
    }

    /// Appends the group's values of step `s` to `out`, in the order of [`Column::names`].
    pub fn push_values<const N: usize>(self, s: &StepSample<N>, out: &mut Vec<f64>) {
        let scalar = match self {
            Column::T => s.t,
            Column::Q => return out.extend(s.q.iter()),
            Column::Qv => return out.extend(s.q_v.iter()),
            Column::Qd => return out.extend(s.qd.iter()),
            Column::Tau => return out.extend(s.tau.iter()),
            Column::Tcp => {
                let (p, r) = (s.tcp.translation.vector, s.tcp.rotation);
                return out.extend([p.x, p.y, p.z, r.w, r.i, r.j, r.k]);
            }
            Column::FEst => return out.extend(s.f_est.iter()),
            Column::FMeas => return out.extend(s.f_meas.iter()),
            Column::D => return out.extend(s.d.iter()),
            Column::Tangent => return out.extend(s.tangent.iter()),
            Column::MechPos => s.mech_pos,
            Column::MechVel => s.mech_vel,
            Column::FPerpEst => s.f_perp_est,
            Column::FPerpMeas => s.f_perp_meas,
            Column::FPerpSensed => s.f_perp_sensed,
            Column::ContactForce => s.contacts.total,
        };
        out.push(scalar);
    }
}

/// The header row of `columns` for an arm with `joints` joints.
pub fn header(columns: &[Column], joints: usize) -> Vec<String> {
    columns.iter().flat_map(|c| c.names(joints)).collect()
}

/// Replaces `row` with the values of `columns` at step `s`.
pub fn row<const N: usize>(columns: &[Column], s: &StepSample<N>, row: &mut Vec<f64>) {
    row.clear();
    for column in columns {
        column.push_values(s, row);
    }
}

/// Which steps a thinned per-step output keeps: every `every`-th from the
/// first, and the last (held back until the run ends).
#[derive(Clone, Debug)]
pub struct Thinning {
    every: u64,
    /// The newest row, if the newest step was not kept.
    row: Vec<f64>,
    held: bool,
}

impl Thinning {
    /// Keeps every `every`-th step (at least 1: every step).
    pub fn new(every: u64) -> Thinning {
        Thinning {
            every: every.max(1),
            row: Vec::new(),
            held: false,
        }
    }

    /// Whether step `step` (0-based) is written now; if not, `row` is held as
    /// the possible last one.
    pub fn keep(&mut self, step: u64, row: &[f64]) -> bool {
        self.held = !step.is_multiple_of(self.every);
        if self.held {
            self.row.clear();
            self.row.extend_from_slice(row);
        }
        !self.held
    }

    /// The last row, if it was held back: written when the run ends.
    pub fn last(&mut self) -> Option<Vec<f64>> {
        std::mem::take(&mut self.held).then(|| std::mem::take(&mut self.row))
    }
}

/// How a value is written: in full (the shortest text that reads back as the
/// same number), or rounded to `significant` digits (in exponent form below
/// 1e-3 and from 1e7 on, `3.08102e-6`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Precision {
    pub significant: Option<u32>,
}

/// The most significant digits a value can be rounded to (an f64 holds 17).
pub const MAX_SIGNIFICANT: u32 = 17;

impl Precision {
    /// Writes `x` into `out` (cleared first).
    pub fn write(self, x: f64, out: &mut String) {
        use std::fmt::Write as _;
        out.clear();
        match self.significant {
            Some(digits) if x.is_finite() && x != 0.0 => {
                let rounded = format!("{:.*e}", digits.clamp(1, MAX_SIGNIFICANT) as usize - 1, x);
                let rounded = rounded.parse::<f64>().unwrap_or(x);
                // Exponent form where plain digits would run long.
                if (1e-3..1e7).contains(&rounded.abs()) {
                    write!(out, "{rounded}")
                } else {
                    write!(out, "{rounded:e}")
                }
            }
            _ => write!(out, "{x}"),
        }
        .expect("writing to a String");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_every_nth_step_and_the_last() {
        let mut thinning = Thinning::new(10);
        let kept: Vec<u64> = (0..25).filter(|&s| thinning.keep(s, &[s as f64])).collect();
        assert_eq!(kept, [0, 10, 20]);
        assert_eq!(thinning.last(), Some(vec![24.0]));
        assert_eq!(thinning.last(), None);
        let mut every = Thinning::new(1);
        assert!((0..5).all(|s| every.keep(s, &[])) && every.last().is_none());
    }

    #[test]
    fn precision_rounds_to_significant_digits() {
        let mut out = String::new();
        let shown = |digits: Option<u32>, x: f64, out: &mut String| {
            Precision { significant: digits }.write(x, out);
            out.clone()
        };
        assert_eq!(shown(None, 0.1 + 0.2, &mut out), "0.30000000000000004");
        assert_eq!(shown(Some(6), 0.1 + 0.2, &mut out), "0.3");
        assert_eq!(shown(Some(3), -123456.0, &mut out), "-123000");
        assert_eq!(shown(Some(4), 0.000123456, &mut out), "1.235e-4");
        assert_eq!(shown(Some(4), 0.00123456, &mut out), "0.001235");
        assert_eq!(shown(Some(2), 0.0, &mut out), "0");
        assert_eq!(shown(Some(2), f64::NAN, &mut out), "NaN");
    }
}
