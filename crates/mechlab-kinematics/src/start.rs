//! Choosing the start configuration: several inverse-kinematics starts, each
//! solution scored on its distance from the joint limits and from singularities.

use super::ik::{IkFailure, IkOptions, ToolTarget, solve_tool_target};
use super::model::{JointVector, RobotModel};

/// How a start configuration is judged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartCriteria {
    /// A start closer than this to a joint limit is refused [rad].
    pub min_limit_margin: f64,
    /// A start whose manipulability sqrt(det(J J^T)) is below this is refused as
    /// singular (the LWR reaches about 0.02-0.06 in its workspace).
    pub min_manipulability: f64,
    /// How many starts are tried when no seed is given.
    pub seeds: usize,
}

impl Default for StartCriteria {
    fn default() -> Self {
        StartCriteria {
            min_limit_margin: 0.05,
            min_manipulability: 2e-3,
            seeds: 24,
        }
    }
}

/// What a start configuration is like.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartQuality {
    /// The least distance of a limited joint from its limits [rad] (infinite without limits).
    pub limit_margin: f64,
    /// sqrt(det(J J^T)) of the tool Jacobian.
    pub manipulability: f64,
}

impl StartQuality {
    /// One number to rank starts by: the limit margin, up to 0.5 rad, times the manipulability.
    pub fn score(&self) -> f64 {
        self.limit_margin.min(0.5) * self.manipulability
    }
}

/// The quality of configuration `q`.
pub fn start_quality<const N: usize>(model: &RobotModel<N>, q: &JointVector<N>) -> StartQuality {
    let (limit_margin, _) = model.least_limit_distance(q);
    StartQuality {
        limit_margin,
        manipulability: crate::manipulability(model, q),
    }
}

/// Why no start configuration was found.
#[derive(Clone, Copy, Debug)]
pub enum StartFailure<const N: usize> {
    /// No start reached the target; the closest one.
    Unreachable(IkFailure<N>),
    /// The starts that reached it were all too close to a limit or a singularity; the best one.
    Poor(JointVector<N>, StartQuality),
}

/// The start configurations tried without a seed: the middle of the joint ranges,
/// then configurations spread over them by a fixed low-discrepancy sequence.
fn seeds<const N: usize>(model: &RobotModel<N>, count: usize) -> impl Iterator<Item = JointVector<N>> + '_ {
    // Golden-ratio (Kronecker) sequence, one irrational step per joint.
    let steps: [f64; N] = std::array::from_fn(|i| (((i + 2) as f64).sqrt()).fract());
    let middle = model.mid_range();
    (0..count).map(move |k| {
        JointVector::from_fn(|i, _| {
            if k == 0 {
                return middle[i];
            }
            let (lower, upper) = if model.is_limited(i) {
                (model.joints[i].lower, model.joints[i].upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            let u = (0.5 + k as f64 * steps[i]).fract();
            // The inner 80 % of the range.
            lower + (upper - lower) * (0.1 + 0.8 * u)
        })
    })
}

/// The start configurations that put the tool on `target`, best first: from `seed`
/// if given, else from several starts; those on a limit or a singularity are left
/// out, and if that leaves none, the failure says why.
pub fn start_candidates<const N: usize>(
    model: &RobotModel<N>,
    target: &ToolTarget,
    seed: Option<&JointVector<N>>,
    criteria: &StartCriteria,
) -> Result<Vec<(JointVector<N>, StartQuality)>, StartFailure<N>> {
    let options = IkOptions::default();
    let tries: Vec<JointVector<N>> = match seed {
        Some(seed) => vec![*seed],
        None => seeds(model, criteria.seeds).collect(),
    };
    let mut closest: Option<IkFailure<N>> = None;
    let mut found: Vec<(JointVector<N>, StartQuality)> = Vec::new();
    for start in &tries {
        match solve_tool_target(model, start, target, &options) {
            Ok(q) => found.push((q, start_quality(model, &q))),
            Err(failure) => {
                if closest.is_none_or(|c| failure.position_error < c.position_error) {
                    closest = Some(failure);
                }
            }
        }
    }
    found.sort_by(|a, b| b.1.score().total_cmp(&a.1.score()));
    let Some(&(best, best_quality)) = found.first() else {
        return Err(StartFailure::Unreachable(
            closest.expect("at least one start was tried"),
        ));
    };
    found.retain(|(_, quality)| {
        quality.limit_margin >= criteria.min_limit_margin && quality.manipulability >= criteria.min_manipulability
    });
    if found.is_empty() {
        return Err(StartFailure::Poor(best, best_quality));
    }
    Ok(found)
}
