//! The outcome of the run as text in the 3D view, above the handle, at the end.

use nalgebra::Vector3;
use rerun::{Points3D, RecordingStream, RecordingStreamResult};

use crate::run::{Outcome, Summary};

/// The entity of the outcome's label.
pub const OUTCOME: &str = "/world/outcome";
/// How far above the handle the label stands [m].
const LIFT: f64 = 0.12;
/// Longest reason shown [characters].
const REASON_CHARS: usize = 90;

/// An opening as text: degrees for a mechanism that turns, else metres.
pub fn opening_text(opening: f64, revolute: bool) -> String {
    if revolute {
        format!("{:.1} deg", opening.to_degrees())
    } else {
        format!("{opening:.3} m")
    }
}

/// The label: the outcome, the opening reached and, for an abort or a
/// divergence, its reason (shortened).
pub fn outcome_text(summary: &Summary, revolute: bool) -> String {
    let opening = opening_text(summary.opening, revolute);
    let reason = summary.abort_reason.as_deref().map_or(String::new(), |reason| {
        let short: String = if reason.chars().count() > REASON_CHARS {
            reason.chars().take(REASON_CHARS - 1).chain(['…']).collect()
        } else {
            reason.to_string()
        };
        format!(": {short}")
    });
    match summary.outcome {
        Outcome::Opened => format!(
            "opened to {opening} in {:.1} s",
            summary.time_to_open.unwrap_or(summary.sim_time)
        ),
        Outcome::Timeout => format!("timeout after {:.1} s at {opening}", summary.sim_time),
        Outcome::Aborted => format!("aborted after {:.1} s at {opening}{reason}", summary.sim_time),
        Outcome::Diverged => format!("diverged after {:.1} s at {opening}{reason}", summary.sim_time),
    }
}

/// Logs the label above `handle` at the stream's current time (the run's end).
pub fn log_outcome(
    stream: &RecordingStream,
    summary: &Summary,
    revolute: bool,
    handle: Vector3<f64>,
) -> RecordingStreamResult<()> {
    let at = [handle.x as f32, handle.y as f32, (handle.z + LIFT) as f32];
    stream.log(
        OUTCOME,
        &Points3D::new([at])
            .with_radii([0.004])
            .with_labels([outcome_text(summary, revolute)])
            .with_show_labels(true),
    )
}
