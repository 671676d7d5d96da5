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
}

/// Suffixes of the tool pose's columns.
const POSE: [&str; 7] = ["x", "y", "z", "qw", "qx", "qy", "qz"];
/// Suffixes of a vector's columns.
const AXES: [&str; 3] = ["x", "y", "z"];

impl Column {
    /// Every group, in the trace's order.
    pub const ALL: [Column; 14] = [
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
