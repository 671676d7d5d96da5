//! The two strategies of a sweep compared: runs pooled per strategy, and the
//! matched pairs (a hierarchical run and the conflicting run of the same speed)
//! that the claims and the report read.

use crate::control::strategy::StrategyKind;
use crate::run::Outcome;
use crate::study::store::{Estimator, RunRecord, Stiffness};

/// Times to open within this of each other count as matched speed [%].
pub const MATCHED_TIME_PERCENT: f64 = 10.0;

/// The RMS of ||f_perp|| over every step of a set of runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pooled {
    pub runs: usize,
    pub opened: usize,
    pub estimated: f64,
    pub measured: f64,
}

/// Pools runs: sqrt(sum_r steps_r rms_r^2 / sum_r steps_r); `None` without runs.
pub fn pool<'a>(records: impl IntoIterator<Item = &'a RunRecord>) -> Option<Pooled> {
    let (mut runs, mut opened, mut steps, mut estimated, mut measured) = (0, 0, 0.0, 0.0, 0.0);
    for r in records {
        runs += 1;
        opened += usize::from(r.outcome == Outcome::Opened);
        let n = r.steps as f64;
        steps += n;
        estimated += n * r.rms_f_perp_estimated.powi(2);
        measured += n * r.rms_f_perp_measured.powi(2);
    }
    (runs > 0 && steps > 0.0).then(|| Pooled {
        runs,
        opened,
        estimated: (estimated / steps).sqrt(),
        measured: (measured / steps).sqrt(),
    })
}

/// Hierarchical against conflicting [%], negative when hierarchical is lower.
pub fn reduction(conflicting: Option<f64>, hierarchical: Option<f64>) -> Option<f64> {
    match (conflicting, hierarchical) {
        (Some(c), Some(h)) if c > 0.0 => Some(100.0 * (h - c) / c),
        _ => None,
    }
}

/// The estimators among the runs, the paper's order.
pub fn estimators(records: &[RunRecord]) -> Vec<Estimator> {
    Estimator::ALL
        .into_iter()
        .filter(|e| records.iter().any(|r| r.estimator == *e))
        .collect()
}

/// The runs of one strategy with one estimator.
pub fn strategy_runs(
    records: &[RunRecord],
    estimator: Estimator,
    strategy: StrategyKind,
) -> impl Iterator<Item = &RunRecord> + Clone {
    records
        .iter()
        .filter(move |r| r.estimator == estimator && r.strategy == strategy)
}

/// One comparison at matched speed: the hierarchy at the paper's (K, kappa) and
/// the conflicting run paired with it.
#[derive(Clone, Copy, Debug)]
pub struct Pair<'a> {
    pub estimator: Estimator,
    pub stiffness: &'a Stiffness,
    pub hierarchical: &'a RunRecord,
    pub conflicting: &'a RunRecord,
}

impl Pair<'_> {
    /// The conflicting run's time to open against the hierarchy's [%].
    pub fn time_mismatch(&self) -> Option<f64> {
        match (self.conflicting.time_to_open, self.hierarchical.time_to_open) {
            (Some(c), Some(h)) if h > 0.0 => Some(100.0 * (c - h) / h),
            _ => None,
        }
    }
}

/// The matching rule: for each estimator and K, the hierarchy's runs and the
/// conflicting strategy's, each in order of kappa, pair up in that order (the
/// conflicting strategy's calibrated kappa rises with the hierarchy's; with one
/// kappa for both, runs of equal kappa pair). Runs left over stay unpaired.
pub fn pairs(records: &[RunRecord]) -> Vec<Pair<'_>> {
    let mut found = Vec::new();
    for estimator in estimators(records) {
        let mut stiffnesses: Vec<&Stiffness> = Vec::new();
        for r in records.iter().filter(|r| r.estimator == estimator) {
            if !stiffnesses.contains(&&r.stiffness) {
                stiffnesses.push(&r.stiffness);
            }
        }
        for stiffness in stiffnesses {
            let sorted = |strategy| {
                let mut runs: Vec<&RunRecord> = strategy_runs(records, estimator, strategy)
                    .filter(|r| &r.stiffness == stiffness)
                    .collect();
                runs.sort_by(|a, b| a.kappa.total_cmp(&b.kappa));
                runs
            };
            let hierarchical = sorted(StrategyKind::Hierarchical);
            for (hierarchical, conflicting) in hierarchical.into_iter().zip(sorted(StrategyKind::Conflicting)) {
                found.push(Pair {
                    estimator,
                    stiffness,
                    hierarchical,
                    conflicting,
                });
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(steps: u64, estimated: f64, measured: f64) -> RunRecord {
        RunRecord {
            strategy: StrategyKind::Hierarchical,
            outcome: Outcome::Opened,
            abort_reason: None,
            opening: 0.0,
            time_to_open: None,
            sim_time: 0.0,
            steps,
            rms_f_perp_estimated: estimated,
            rms_f_perp_measured: measured,
            peak_force_measured: 0.0,
            rms_orientation_error: None,
            run: 0,
            stiffness: Stiffness::Uniform(100.0),
            kappa: 10.0,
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

    #[test]
    fn pooling_weights_runs_by_their_steps() {
        let runs = [record(1000, 1.0, 2.0), record(3000, 3.0, 0.0)];
        let pooled = pool(&runs).unwrap();
        assert!((pooled.estimated - (7.0f64).sqrt()).abs() < 1e-12);
        assert!((pooled.measured - 1.0).abs() < 1e-12);
        assert_eq!((pooled.runs, pooled.opened), (2, 2));
        assert_eq!(pool(&[]), None);
    }

    #[test]
    fn reductions_are_relative_to_conflicting() {
        assert_eq!(reduction(Some(0.5), Some(0.1)).map(f64::round), Some(-80.0));
        assert_eq!(reduction(None, Some(0.1)), None);
        assert_eq!(reduction(Some(0.0), Some(0.1)), None);
    }
}
