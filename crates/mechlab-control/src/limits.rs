//! Keeping the joints off their limits and telling when the exploration is blocked.
//!
//! **Joint limits** are the top priority level, above the exploration (eq. 12): a
//! level of the hierarchy of eq. 8 with one row e_i^T per *active* joint, whose rate
//! is the largest the joint may turn at, qd_max = gain (upper - margin - q_v,i)
//! (or the smallest, towards the lower limit). Joints are activated as in an active
//! set (the saturation-in-the-null-space idea of Flacco et al., 2012): solve the
//! stack, activate every joint within the margin of its bound (twice the margin of
//! its limit) whose rate passes its bound, solve again, at most n times. A joint
//! farther from its limit never constrains anything: the wrench tasks regulate with
//! Lambda = 1 / Delta T and may ask for tens of rad/s during one period, which a
//! bound gain * distance on every joint would clip into a motion no task asked for.
//! A joint at its bound is held there while the levels below keep the null space that is left;
//! the strictness of eq. 8 between the remaining levels is unchanged. The bound
//! is measured from whichever of q_v and the measured q is nearer the limit: under
//! load q lags q_v by the impedance's deflection K^-1 tau, so both must stay clear.
//!
//! **Blocked** is when the force the robot exerts keeps rising and the tool does not
//! follow: since the tool last advanced `travel` along d, the magnitude of the
//! estimated force (the pull along d, as the exploration commands it) has grown by `pull_rise`,
//! or a joint has been held at its limit for `held_time` (the exploration then
//! cannot raise the pull in every direction any more). A joint the mechanism's
//! motion drags on towards its limit through the closed loop (q follows the tool,
//! not q_v, when the impedance yields) ends the exploration as soon as the measured
//! q comes within half the margin of the limit: the arm cannot follow further.
//! A robot cannot tell a locked door from one that needs more force, so `pull_rise`
//! is the force budget the exploration may spend without motion. It can tell a pull
//! that lifts: a drawer tilted upwards needs its moving part's weight (times the sine
//! of the tilt) before it moves, so a pull with an upward component gets the weight
//! of the heaviest part it may be lifting on top, times that component.

use nalgebra::{SMatrix, SVector, Vector3};

use super::hierarchy::RateBounds;
use mechlab_kinematics::{Joint, JointVector, RobotModel};

/// How the joint-limit level works.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimitSettings {
    /// Distance from each limit that q_v keeps [rad].
    pub margin: f64,
    /// Rate at which q_v may approach that bound [1/s].
    pub gain: f64,
}

/// The joint-limit level of one tick: which joints are held and at what rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimitLevel<const N: usize> {
    active: [bool; N],
    rate: JointVector<N>,
    /// For each held joint: whether it is held at its upper bound.
    upper: [bool; N],
}

/// The first joint whose measured angle lies within half the margin of a limit,
/// and whether that is its upper limit.
pub fn limit_reached<const N: usize>(
    model: &RobotModel<N>,
    settings: &JointLimitSettings,
    q: &JointVector<N>,
) -> Option<(usize, bool)> {
    let close = 0.5 * settings.margin;
    (0..N).find_map(|i| {
        let joint = &model.joints[i];
        if q[i] > joint.upper - close {
            Some((i, true))
        } else if q[i] < joint.lower + close {
            Some((i, false))
        } else {
            None
        }
    })
}

impl<const N: usize> JointLimitLevel<N> {
    /// No joint held.
    pub fn inactive() -> Self {
        JointLimitLevel {
            active: [false; N],
            rate: JointVector::zeros(),
            upper: [false; N],
        }
    }

    /// Which joints are held.
    pub fn held(&self) -> [bool; N] {
        self.active
    }

    /// Whether any joint is held.
    pub fn any(&self) -> bool {
        self.active.iter().any(|a| *a)
    }

    /// The first joint held at its bound, and whether that is its upper limit.
    pub fn first(&self) -> Option<(usize, bool)> {
        let i = (0..N).find(|&i| self.active[i])?;
        Some((i, self.upper[i]))
    }

    /// Â (rows e_i^T of the held joints, zero rows for the others) and the rate.
    pub fn level(&self) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
        (
            SMatrix::from_fn(|r, c| if r == c && self.active[r] { 1.0 } else { 0.0 }),
            self.rate,
        )
    }

    /// Activates every joint within the margin of its bound whose `rate` passes that
    /// bound at `q_v`; whether any was added.
    pub fn activate_violations(
        &mut self,
        model: &RobotModel<N>,
        settings: &JointLimitSettings,
        q_v: &JointVector<N>,
        q: &JointVector<N>,
        rate: &JointVector<N>,
    ) -> bool {
        let mut added = false;
        for i in 0..N {
            if self.active[i] || !model.is_limited(i) {
                continue;
            }
            let (fastest_down, fastest_up) = fastest(&model.joints[i], settings, q_v[i], q[i]);
            // A bound rate below gain * margin: within the margin of the bound.
            let zone = settings.gain * settings.margin;
            let (bound, upper) = if rate[i] > fastest_up && fastest_up < zone {
                (fastest_up, true)
            } else if rate[i] < fastest_down && fastest_down > -zone {
                (fastest_down, false)
            } else {
                continue;
            };
            self.active[i] = true;
            self.rate[i] = bound;
            self.upper[i] = upper;
            added = true;
        }
        added
    }

    /// The rate bounds of the joints not held: the joint's velocity limit and, for a
    /// joint within the margin of its bound (twice the margin of its limit), the rate
    /// [`Self::activate_violations`] would hold it at. The levels below the
    /// exploration are scaled to keep within them instead of holding a joint, which
    /// would take a degree of freedom from the exploration's null space.
    pub fn rate_bounds(
        &self,
        model: &RobotModel<N>,
        settings: &JointLimitSettings,
        q_v: &JointVector<N>,
        q: &JointVector<N>,
    ) -> RateBounds<N> {
        let mut bounds = RateBounds::unbounded();
        let zone = settings.gain * settings.margin;
        for i in 0..N {
            if self.active[i] {
                continue;
            }
            let joint = &model.joints[i];
            if joint.velocity > 0.0 {
                bounds.upper[i] = joint.velocity;
                bounds.lower[i] = -joint.velocity;
            }
            let (fastest_down, fastest_up) = fastest(joint, settings, q_v[i], q[i]);
            if fastest_up < zone {
                bounds.upper[i] = bounds.upper[i].min(fastest_up);
            }
            if fastest_down > -zone {
                bounds.lower[i] = bounds.lower[i].max(fastest_down);
            }
        }
        bounds
    }

    /// How far q_v or q reaches into the margin of the held joints [rad] (the level's task error).
    pub fn intrusion(
        &self,
        model: &RobotModel<N>,
        settings: &JointLimitSettings,
        q_v: &JointVector<N>,
        q: &JointVector<N>,
    ) -> f64 {
        (0..N)
            .filter(|&i| self.active[i])
            .map(|i| {
                let joint = &model.joints[i];
                (q_v[i].max(q[i]) - (joint.upper - settings.margin))
                    .max(joint.lower + settings.margin - q_v[i].min(q[i]))
                    .max(0.0)
            })
            .fold(0.0, f64::max)
    }
}

/// The most negative and the most positive rate the joint-limit level allows a joint
/// at `q_v` (measured `q`): gain times the distance to the bound `margin` inside each
/// limit, from whichever of q_v and q is nearer it.
fn fastest(joint: &Joint, settings: &JointLimitSettings, q_v: f64, q: f64) -> (f64, f64) {
    (
        settings.gain * (joint.lower + settings.margin - q_v.min(q)),
        settings.gain * (joint.upper - settings.margin - q_v.max(q)),
    )
}

/// When the exploration counts as blocked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockedSettings {
    /// Advance of the tool along d that counts as progress [m].
    pub travel: f64,
    /// Growth of the pull along d without progress that counts as blocked [N].
    pub pull_rise: f64,
    /// Time without progress with a joint held at its limit that counts as blocked [s].
    pub held_time: f64,
    /// Weight of the heaviest moving part the exploration may be lifting [N, world
    /// frame, along minus gravity]: a pull along d may rise by `pull_rise` plus
    /// `max(0, d . lift)` without progress, since lifting costs that much before anything moves.
    pub lift: Vector3<f64>,
}

/// Why the exploration cannot go on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Blocked {
    /// Joint `joint` (0-based) is held off its upper (or lower) limit and the tool stopped.
    JointLimit {
        joint: usize,
        upper: bool,
        pull: f64,
        seconds: f64,
    },
    /// The tool stopped: no progress for `seconds` while the force rose to `pull` N.
    NoProgress { pull: f64, seconds: f64 },
    /// The force the robot exerts reached `bound`, the most the exploration may ask for [N].
    ForceBound { pull: f64, bound: f64 },
}

/// Watches the tool's progress along d against the growth of the pull.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgressWatch {
    settings: BlockedSettings,
    /// Tool position, pull along d and time when the tool last made progress.
    anchor: Option<(Vector3<f64>, f64, f64)>,
}

impl ProgressWatch {
    pub fn new(settings: BlockedSettings) -> Self {
        ProgressWatch { settings, anchor: None }
    }

    /// One tick at time `t`: the tool point, the estimate d and the pull f . d;
    /// `held` is the first joint held at a limit, if any.
    pub fn update(
        &mut self,
        t: f64,
        tool: &Vector3<f64>,
        d: &Vector3<f64>,
        pull: f64,
        held: Option<(usize, bool)>,
    ) -> Option<Blocked> {
        let (position, pull_then, since) = *self.anchor.get_or_insert((*tool, pull, t));
        if (tool - position).dot(d) >= self.settings.travel {
            self.anchor = Some((*tool, pull, t));
            return None;
        }
        let seconds = t - since;
        let held_too_long = held.is_some() && seconds >= self.settings.held_time;
        let budget = self.settings.pull_rise + d.dot(&self.settings.lift).max(0.0);
        if pull - pull_then < budget && !held_too_long {
            return None;
        }
        Some(self.reason(held, pull, seconds))
    }

    /// The reason for stopping now: `held` is the joint at its limit, if any.
    pub fn blocked_now(&self, t: f64, held: Option<(usize, bool)>, pull: f64) -> Blocked {
        let since = self.anchor.map_or(t, |(_, _, since)| since);
        self.reason(held, pull, t - since)
    }

    fn reason(&self, held: Option<(usize, bool)>, pull: f64, seconds: f64) -> Blocked {
        match held {
            Some((joint, upper)) => Blocked::JointLimit {
                joint,
                upper,
                pull,
                seconds,
            },
            None => Blocked::NoProgress { pull, seconds },
        }
    }
}
