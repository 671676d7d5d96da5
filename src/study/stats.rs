//! The statistics of the study reports: the Wilson interval of a rate, medians
//! and percentiles, and the paired tests of `mechlab compare` (the sign test and
//! the Wilcoxon signed-rank test, two-sided).

/// z of a two-sided 95 % interval: the 0.975 quantile of the standard normal.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Above this many non-zero differences (or with ties among them) the
/// Wilcoxon test uses the normal approximation instead of the exact law.
pub const WILCOXON_EXACT_MAX: usize = 50;

/// The Wilson score interval of `successes` of `trials` at `z` (E. B. Wilson,
/// 1927); `None` without trials.
pub fn wilson(successes: usize, trials: usize, z: f64) -> Option<(f64, f64)> {
    if trials == 0 {
        return None;
    }
    let (k, n) = (successes as f64, trials as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// The value at fraction `p` of sorted `values` (nearest rank); `None` if empty.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let rank = (p * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted.get(rank - 1).copied()
}

/// The median (the mean of the two middle values for an even count); `None` if empty.
pub fn median(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut values: Vec<f64> = values.into_iter().collect();
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(values[n / 2]),
        _ => Some(0.5 * (values[n / 2 - 1] + values[n / 2])),
    }
}

/// ln C(n, k).
fn ln_choose(n: u64, k: u64) -> f64 {
    let lgamma = |x: u64| libm::lgamma(x as f64 + 1.0);
    lgamma(n) - lgamma(k) - lgamma(n - k)
}

/// The two-sided exact sign test of `above` positive and `below` negative
/// differences (zeros left out): 2 P(X <= min) for X ~ Binomial(n, 1/2), at most 1.
pub fn sign_test(above: usize, below: usize) -> f64 {
    let n = (above + below) as u64;
    let k = above.min(below) as u64;
    let tail: f64 = (0..=k)
        .map(|i| (ln_choose(n, i) - n as f64 * std::f64::consts::LN_2).exp())
        .sum();
    (2.0 * tail).min(1.0)
}

/// The standard normal's upper tail P(Z > z).
fn normal_upper_tail(z: f64) -> f64 {
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
}

/// The Wilcoxon signed-rank test of paired differences.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignedRank {
    /// Non-zero differences ranked.
    pub n: usize,
    /// The sum of the ranks of the positive differences.
    pub w_plus: f64,
    /// Two-sided p-value.
    pub p: f64,
    /// Whether `p` comes from the exact law (else the normal approximation).
    pub exact: bool,
}

/// The Wilcoxon signed-rank test (two-sided) of `differences`: zeros are left
/// out, ties get their mean rank. Exact for at most [`WILCOXON_EXACT_MAX`]
/// differences without ties; otherwise the normal approximation with the tie
/// correction of the variance and a continuity correction of 1/2.
pub fn wilcoxon(differences: &[f64]) -> SignedRank {
    let mut nonzero: Vec<f64> = differences.iter().copied().filter(|d| *d != 0.0).collect();
    nonzero.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    let n = nonzero.len();
    if n == 0 {
        return SignedRank {
            n,
            w_plus: 0.0,
            p: 1.0,
            exact: true,
        };
    }
    // Mean ranks of runs of equal magnitude, and the sizes of those runs.
    let mut ranks = vec![0.0; n];
    let mut ties = Vec::new();
    let mut start = 0;
    while start < n {
        let end = (start..n)
            .find(|&j| nonzero[j].abs() != nonzero[start].abs())
            .unwrap_or(n);
        let rank = (start + 1 + end) as f64 / 2.0;
        ranks[start..end].iter_mut().for_each(|r| *r = rank);
        ties.push((end - start) as f64);
        start = end;
    }
    let w_plus: f64 = nonzero
        .iter()
        .zip(&ranks)
        .filter(|(d, _)| **d > 0.0)
        .map(|(_, r)| r)
        .sum();
    let tied = ties.iter().any(|t| *t > 1.0);
    if n <= WILCOXON_EXACT_MAX && !tied {
        return SignedRank {
            n,
            w_plus,
            p: exact_signed_rank_p(n, w_plus.round() as usize),
            exact: true,
        };
    }
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let variance = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - ties.iter().map(|t| t * t * t - t).sum::<f64>() / 48.0;
    let z = ((w_plus - mean).abs() - 0.5).max(0.0) / variance.sqrt();
    SignedRank {
        n,
        w_plus,
        p: (2.0 * normal_upper_tail(z)).min(1.0),
        exact: false,
    }
}

/// Two-sided p of W+ = `w` among `n` untied ranks: the number of subsets of
/// 1..=n of each sum, by dynamic programming, over 2^n.
fn exact_signed_rank_p(n: usize, w: usize) -> f64 {
    let total = n * (n + 1) / 2;
    let mut counts = vec![0.0f64; total + 1];
    counts[0] = 1.0;
    for rank in 1..=n {
        for sum in (rank..=total).rev() {
            counts[sum] += counts[sum - rank];
        }
    }
    let all = 2f64.powi(n as i32);
    let below: f64 = counts[..=w].iter().sum::<f64>() / all;
    let above: f64 = counts[w..].iter().sum::<f64>() / all;
    (2.0 * below.min(above)).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_of_19_of_20_is_the_textbook_value() {
        // (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), p = 0.95,
        // n = 20, z = 1.959964: 0.763869 to 0.991119.
        let (low, high) = wilson(19, 20, Z95).unwrap();
        assert!((low - 0.763_869).abs() < 1e-6, "{low}");
        assert!((high - 0.991_119).abs() < 1e-6, "{high}");
        // Newcombe (1998), Table I: 81 of 263, 0.2553 to 0.3662.
        let (low, high) = wilson(81, 263, Z95).unwrap();
        assert!(
            (low - 0.2553).abs() < 1e-4 && (high - 0.3662).abs() < 1e-4,
            "{low} {high}"
        );
        let (low, high) = wilson(0, 10, Z95).unwrap();
        assert_eq!(low, 0.0);
        assert!((high - 0.277_533).abs() < 1e-6, "{high}");
        assert_eq!(wilson(0, 0, Z95), None);
    }

    #[test]
    fn sign_test_is_the_binomial_tail() {
        // 2 (1 + 9) / 2^10 for 1 of 10; 2 (1 + 8) / 2^9 for 1 of 9.
        assert!((sign_test(1, 9) - 0.021_484_375).abs() < 1e-12);
        assert!((sign_test(8, 1) - 0.039_062_5).abs() < 1e-12);
        assert!((sign_test(0, 5) - 0.0625).abs() < 1e-12);
        assert_eq!(sign_test(3, 3), 1.0);
        assert_eq!(sign_test(0, 0), 1.0);
    }

    #[test]
    fn wilcoxon_exact_and_approximate() {
        // All five positive: the smallest sum's probability, 2 / 2^5.
        let all_up = wilcoxon(&[0.1, 0.2, 0.3, 0.4, 0.5]);
        assert_eq!((all_up.n, all_up.w_plus, all_up.exact), (5, 15.0, true));
        assert!((all_up.p - 0.0625).abs() < 1e-12);
        // n = 10, the negative ones ranked 1 and 7: W- = 8, P(W <= 8) = 25 / 1024, doubled.
        let ten = wilcoxon(&[1.5, -0.2, 3.0, 4.0, 5.5, 6.0, -7.1, 8.0, 9.0, 10.0, 0.0]);
        assert_eq!((ten.n, ten.w_plus), (10, 47.0));
        assert!((ten.p - 0.048_828_125).abs() < 1e-12, "{}", ten.p);
        // Ties: mean ranks, variance 12 13 25 / 24 - (2 x 6 + 6) / 48 = 161.5,
        // W+ = 71, z = (71 - 39 - 0.5) / sqrt(161.5) = 2.4787, p = 0.013186.
        let tied = wilcoxon(&[1.0, 1.0, 2.0, 2.0, 3.0, -1.0, 4.0, 5.0, -2.0, 6.0, 7.0, 8.0]);
        assert!(!tied.exact);
        assert_eq!(tied.w_plus, 71.0);
        assert!((tied.p - 0.013_186).abs() < 1e-6, "{}", tied.p);
        let none = wilcoxon(&[0.0, 0.0]);
        assert_eq!((none.n, none.p), (0, 1.0));
    }

    #[test]
    fn medians_and_percentiles() {
        assert_eq!(median([3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median([4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median([]), None);
        let values: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&values, 0.5), Some(10.0));
        assert_eq!(percentile(&values, 0.95), Some(19.0));
        assert_eq!(percentile(&[], 0.5), None);
    }
}
