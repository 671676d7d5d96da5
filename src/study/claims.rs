//! The paper's five claims (section IV, Fig. 5 and 6), each checked against the
//! matched pairs of a sweep, for the estimated and for the measured force.

use crate::study::compare::{Pair, Pooled, pool, reduction};
use crate::study::store::{Estimator, RunRecord};

/// Which ||f_perp|| a verdict is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Force {
    /// (J^T)^+ K (q_v - q): what the robot sees.
    Estimated,
    /// The grasp constraint's force: ground truth.
    Measured,
}

impl Force {
    fn rms(self, run: &RunRecord) -> f64 {
        match self {
            Force::Estimated => run.rms_f_perp_estimated,
            Force::Measured => run.rms_f_perp_measured,
        }
    }
}

/// Conflicting over hierarchical within these bounds counts as "almost equal" /
/// "not noticeably changed"; at or above the upper one as "worse" / "higher".
pub const NEAR_EQUAL: (f64, f64) = (0.8, 1.25);
/// The hierarchy counts as "near zero" at or below this fraction of the conflicting strategy.
pub const NEAR_ZERO_FRACTION: f64 = 0.25;

/// What a claim came out as in one sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The simulated figures the verdict rests on.
    pub figure: String,
    /// The one number (or two) an ablation table shows.
    pub key: String,
    pub reproduced: bool,
}

/// One of the paper's claims and the rule that decides whether a sweep reproduces it.
pub struct Claim {
    pub name: &'static str,
    pub paper: &'static str,
    pub criterion: &'static str,
    /// `None` when the sweep lacks the runs the claim needs.
    pub check: fn(&[Pair], Force) -> Option<Outcome>,
}

pub const CLAIMS: [Claim; 5] = [
    Claim {
        name: "(1) fixed d: RMS reduction",
        paper: "0.58 -> 0.17 N, -70 %",
        criterion: "pooled over the pairs in which both opened, reduction at least half the paper's: <= -35 %",
        check: |pairs, force| pooled(pairs, Estimator::Fixed, force, -35.0),
    },
    Claim {
        name: "(2) velocity filter: RMS reduction",
        paper: "11.17 -> 1.54 N, -86 %",
        criterion: "pooled over the pairs in which both opened, reduction at least half the paper's: <= -43 %",
        check: |pairs, force| pooled(pairs, Estimator::VelocityFilter, force, -43.0),
    },
    Claim {
        name: "(3) Fig. 5, κ = 10: near-equal at K = 40, old worse at K = 200",
        paper: "K = 40 about equal; K = 200 conflicting higher",
        criterion: "conflicting / hierarchical in [0.8, 1.25] at K = 40, >= 1.25 at K = 200",
        check: fig5,
    },
    Claim {
        name: "(4) Fig. 6, K = 100: hierarchy near zero at κ = 5, slightly up at 15; old unchanged by κ",
        paper: "hierarchy ~0 at κ = 5, rises slightly at 15; conflicting not noticeably changed",
        criterion: "hierarchy <= 0.25 x conflicting at κ = 5 and higher at 15; conflicting 15 / 5 in [0.8, 1.25]",
        check: fig6,
    },
    Claim {
        name: "(5) higher K -> longer execution",
        paper: "K = 200 slower than K = 40 (Fig. 5)",
        criterion: "the hierarchy's time to open at K = 200 above K = 40 (κ = 10)",
        check: longer,
    },
];

fn with_estimator<'p, 'a>(pairs: &'p [Pair<'a>], estimator: Estimator) -> impl Iterator<Item = &'p Pair<'a>> + Clone {
    pairs.iter().filter(move |p| p.estimator == estimator)
}

/// The pooled reduction over the pairs in which both runs opened: a run that ended
/// blocked is a pair the estimator cannot serve (the pairs table names them), and its
/// erroneous force is that of a failure, not of the strategy at work.
fn pooled(pairs: &[Pair], estimator: Estimator, force: Force, threshold: f64) -> Option<Outcome> {
    let all = with_estimator(pairs, estimator).count();
    let runs = with_estimator(pairs, estimator)
        .filter(|p| p.hierarchical.time_to_open.is_some() && p.conflicting.time_to_open.is_some());
    let served = runs.clone().count();
    let value = |p: Pooled| match force {
        Force::Estimated => p.estimated,
        Force::Measured => p.measured,
    };
    let c = value(pool(runs.clone().map(|p| p.conflicting))?);
    let h = value(pool(runs.map(|p| p.hierarchical))?);
    let r = reduction(Some(c), Some(h))?;
    Some(Outcome {
        figure: if served < all {
            format!("{c:.3} -> {h:.3} N, {r:+.0} % ({served} of {all} pairs, both opened)")
        } else {
            format!("{c:.3} -> {h:.3} N, {r:+.0} %")
        },
        key: format!("{r:+.0} %"),
        reproduced: r <= threshold,
    })
}

/// The fixed-d pair at the paper's (K, kappa).
fn at<'a>(pairs: &[Pair<'a>], k: f64, kappa: f64) -> Option<Pair<'a>> {
    with_estimator(pairs, Estimator::Fixed)
        .find(|p| {
            p.stiffness.uniform().is_some_and(|s| (s - k).abs() < 1e-9) && (p.hierarchical.kappa - kappa).abs() < 1e-9
        })
        .copied()
}

fn within(ratio: f64, (low, high): (f64, f64)) -> bool {
    (low..=high).contains(&ratio)
}

fn fig5(pairs: &[Pair], force: Force) -> Option<Outcome> {
    let (soft, stiff) = (at(pairs, 40.0, 10.0)?, at(pairs, 200.0, 10.0)?);
    let ratio = |p: &Pair| force.rms(p.conflicting) / force.rms(p.hierarchical);
    let (r40, r200) = (ratio(&soft), ratio(&stiff));
    let shown = |p: &Pair| format!("{:.3} / {:.3} N", force.rms(p.conflicting), force.rms(p.hierarchical));
    Some(Outcome {
        figure: format!(
            "confl. / hier.: K = 40 {} (x{r40:.2}), K = 200 {} (x{r200:.2})",
            shown(&soft),
            shown(&stiff)
        ),
        key: format!("x{r40:.2} / x{r200:.2}"),
        reproduced: within(r40, NEAR_EQUAL) && r200 >= NEAR_EQUAL.1,
    })
}

fn fig6(pairs: &[Pair], force: Force) -> Option<Outcome> {
    let (slow, fast) = (at(pairs, 100.0, 5.0)?, at(pairs, 100.0, 15.0)?);
    let (h5, h15) = (force.rms(slow.hierarchical), force.rms(fast.hierarchical));
    let (c5, c15) = (force.rms(slow.conflicting), force.rms(fast.conflicting));
    Some(Outcome {
        figure: format!("hier. {h5:.3} -> {h15:.3} N, confl. {c5:.3} -> {c15:.3} N (κ 5 -> 15)"),
        key: format!("hier./confl. x{:.2}; confl. x{:.2}", h5 / c5, c15 / c5),
        reproduced: h5 <= NEAR_ZERO_FRACTION * c5 && h15 > h5 && within(c15 / c5, NEAR_EQUAL),
    })
}

fn longer(pairs: &[Pair], _force: Force) -> Option<Outcome> {
    let (soft, stiff) = (at(pairs, 40.0, 10.0)?, at(pairs, 200.0, 10.0)?);
    let (t40, t200) = (soft.hierarchical.time_to_open?, stiff.hierarchical.time_to_open?);
    Some(Outcome {
        figure: format!("hierarchy {t40:.1} s at K = 40, {t200:.1} s at K = 200"),
        key: format!("x{:.2}", t200 / t40),
        reproduced: t200 > t40,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::strategy::StrategyKind;
    use crate::run::Outcome as RunOutcome;
    use crate::study::compare::pairs;
    use crate::study::store::Stiffness;

    fn run(strategy: StrategyKind, k: f64, kappa: f64, measured: f64, time: f64) -> RunRecord {
        RunRecord {
            strategy,
            outcome: RunOutcome::Opened,
            abort_reason: None,
            opening: 0.3,
            time_to_open: Some(time),
            sim_time: time,
            steps: 1000,
            rms_f_perp_estimated: 0.1,
            rms_f_perp_measured: measured,
            peak_force_measured: 0.0,
            rms_orientation_error: None,
            run: 0,
            stiffness: Stiffness::Uniform(k),
            kappa,
            estimator: Estimator::Fixed,
            orientation_gain: None,
            rms_f_perp_sensed: None,
            final_speed: None,
            final_pull: None,
            rms_handle_moment: None,
            peak_handle_moment: None,
            rms_orientation_error_virtual: None,
        }
    }

    /// Fig. 5's runs: the hierarchy at the paper's kappa = 10, the conflicting
    /// strategy at a lower, matched kappa, with the measured RMS given.
    fn fig5_runs(conflicting_at_40: f64, conflicting_at_200: f64) -> Vec<RunRecord> {
        vec![
            run(StrategyKind::Hierarchical, 40.0, 10.0, 1.0, 15.0),
            run(StrategyKind::Conflicting, 40.0, 2.7, conflicting_at_40, 15.2),
            run(StrategyKind::Hierarchical, 200.0, 10.0, 1.0, 68.0),
            run(StrategyKind::Conflicting, 200.0, 2.2, conflicting_at_200, 67.5),
        ]
    }

    #[test]
    fn pairs_follow_kappa_order_and_fig5_reads_the_paired_runs() {
        let records = fig5_runs(1.1, 2.0);
        let found = pairs(&records);
        assert_eq!(found.len(), 2);
        assert_eq!((found[0].hierarchical.kappa, found[0].conflicting.kappa), (10.0, 2.7));
        assert!(found[1].time_mismatch().unwrap().abs() < 1.0);
        assert!(fig5(&found, Force::Measured).unwrap().reproduced);
        let worse_when_soft = fig5_runs(2.0, 2.0);
        assert!(!fig5(&pairs(&worse_when_soft), Force::Measured).unwrap().reproduced);
        assert!(fig6(&found, Force::Measured).is_none(), "no K = 100 runs");
        assert!(longer(&found, Force::Measured).unwrap().reproduced);
    }

    #[test]
    fn near_equal_bounds_are_inclusive() {
        assert!(within(0.8, NEAR_EQUAL) && within(1.25, NEAR_EQUAL));
        assert!(!within(1.26, NEAR_EQUAL) && !within(0.79, NEAR_EQUAL));
    }
}
