//! How a run ended, what it logs on the way, and its `--json` summary.

use serde::{Deserialize, Serialize, Serializer};

use super::metrics::PROGRESS_WINDOW_S;
use crate::control::strategy::StrategyKind;
use crate::scene::strategy_name;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Opened,
    Timeout,
    Aborted,
    Diverged,
}

/// Something worth telling in the event log.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    StartPose,
    LatchReleased {
        opening: f64,
    },
    Opened {
        opening: f64,
    },
    /// With the tool's speed along d over the last seconds [m/s] and the pull along d [N].
    Timeout {
        speed: f64,
        pull: f64,
    },
    Aborted(String),
    Diverged(String),
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Event::StartPose => write!(f, "start pose reached: tool point on the handle, grasp closed"),
            Event::LatchReleased { opening } => write!(f, "latch released at opening {opening:.4}"),
            Event::Opened { opening } => write!(f, "opened: reached {opening:.4}"),
            Event::Timeout { speed, pull } => write!(
                f,
                "timeout: the time budget ran out before the mechanism opened; the tool advanced along d at \
                 {:.1} mm/s over the last {PROGRESS_WINDOW_S} s under a pull of {pull:.1} N",
                speed * 1e3
            ),
            Event::Aborted(reason) => write!(f, "aborted: {reason}"),
            Event::Diverged(reason) => write!(f, "diverged: {reason}"),
        }
    }
}

/// The end of a run: its outcome and the event that tells why.
pub type End = (Outcome, Event);

/// The `--json` summary of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub scene: String,
    /// Written by its scene name.
    #[serde(serialize_with = "by_scene_name")]
    pub strategy: StrategyKind,
    pub outcome: Outcome,
    pub abort_reason: Option<String>,
    /// Final opening [m or rad].
    pub opening: f64,
    pub time_to_open: Option<f64>,
    pub sim_time: f64,
    pub steps: u64,
    pub rms_f_perp_estimated: f64,
    pub rms_f_perp_measured: f64,
    pub peak_force_measured: f64,
    pub wall_time_s: f64,
    /// RMS over the run of the angle between the tool's orientation goal and its
    /// actual orientation [rad] (see [`orientation_error`](super::orientation_error));
    /// `None` without a goal (`controller.orientation = "comply"`).
    pub rms_orientation_error: Option<f64>,
    /// `given` when `robot.initial_q` led to the start used, else `chosen`.
    pub start: &'static str,
    /// The tool's speed along d over the last 2 s at the end [m/s].
    pub final_speed: f64,
    /// The estimated pull along d at the end [N].
    pub final_pull: f64,
    /// RMS f_perp of the joint-torque channel (J^T)^+ (K (q_v - q) - D qd) [N].
    pub rms_f_perp_sensed: f64,
    /// RMS and peak (over the grasp force's window) of the moment the robot
    /// exerts on the handle about the grasp point (measured) [N m].
    pub rms_handle_moment: f64,
    pub peak_handle_moment: f64,
    /// As `rms_orientation_error`, of the virtual tool x_v (what both strategies regulate) [rad].
    pub rms_orientation_error_virtual: Option<f64>,
    /// Peak of the windowed total contact force between the arm and everything but the
    /// grasped handle [N], and its RMS over the run (per step).
    pub peak_contact_force: f64,
    pub rms_contact_force: f64,
    /// When the arm first touched something [s], and the pair `"<link> / <object>"`.
    pub first_contact_time: Option<f64>,
    pub first_contact: Option<String>,
    /// The start configuration used, one angle per joint. Not a CSV column (a
    /// list); [`Summary::to_json`] writes it last.
    #[serde(skip)]
    pub q0: Vec<f64>,
}

fn by_scene_name<S: Serializer>(kind: &StrategyKind, serializer: S) -> Result<S::Ok, S::Error> {
    serializer.serialize_str(strategy_name(*kind))
}

impl Summary {
    /// The `--json` object: the fields in declaration order, then `q0`.
    pub fn to_json(&self) -> String {
        #[derive(Serialize)]
        struct WithStart<'a> {
            #[serde(flatten)]
            summary: &'a Summary,
            q0: &'a [f64],
        }
        serde_json::to_string(&WithStart {
            summary: self,
            q0: &self.q0,
        })
        .expect("a summary serialises")
    }
}
