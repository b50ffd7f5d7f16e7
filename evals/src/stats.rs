//! Statistics for experiments and evals, following the conventions of `research/evals.md`
//! (rliable, Agarwal et al. 2021): the mean and the **interquartile mean** (IQM) of per-seed
//! scores, **95% percentile bootstrap** confidence intervals (optionally **stratified**: runs
//! resampled within each task), least-squares **trend slopes** with a bootstrap CI, and the
//! **probability of improvement** P(X > Y).
//!
//! Every resampling is seeded ([`Bootstrap::seed`]) and uses ChaCha8, so a summary is
//! reproducible to the bit. Empty input gives `None` rather than a NaN.
//!
//! Conventions, stated once:
//!
//! - IQM is scipy's `trim_mean(x, 0.25)`: sort, drop ⌊n/4⌋ values at each end, average the
//!   rest (rliable's `aggregate_iqm`). For n < 4 nothing is dropped and it is the mean.
//! - The percentile interval at confidence c takes the (1 − c)/2 and (1 + c)/2 quantiles of
//!   the bootstrap distribution, with linear interpolation between order statistics (numpy's
//!   default `percentile`).
//! - A trend over trials is summarised per seed by the OLS slope of the score against the
//!   trial index; the experiment-level statistic is the mean of the per-seed slopes, and its
//!   CI resamples seeds ([`trend_over_seeds`]). For one series, [`pairs_bootstrap_slope`]
//!   resamples (x, y) pairs.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use serde::{Deserialize, Serialize};

/// The arithmetic mean; `None` for no values.
pub fn mean(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        None
    } else {
        Some(x.iter().sum::<f64>() / x.len() as f64)
    }
}

/// The median; `None` for no values.
pub fn median(x: &[f64]) -> Option<f64> {
    quantile(x, 0.5)
}

/// The `q` quantile (0 ≤ q ≤ 1) with linear interpolation between order statistics (numpy's
/// default); `None` for no values.
pub fn quantile(x: &[f64], q: f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    Some(quantile_sorted(&s, q))
}

fn quantile_sorted(s: &[f64], q: f64) -> f64 {
    let pos = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    s[lo] + (s[hi] - s[lo]) * (pos - lo as f64)
}

/// The interquartile mean: the mean of the values left after dropping ⌊n/4⌋ from each end
/// of the sorted sample (scipy `trim_mean(x, 0.25)`); `None` for no values.
pub fn iqm(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    let cut = s.len() / 4;
    mean(&s[cut..s.len() - cut])
}

/// The sample standard deviation (n − 1); `None` for fewer than two values.
pub fn std_dev(x: &[f64]) -> Option<f64> {
    if x.len() < 2 {
        return None;
    }
    let m = mean(x)?;
    Some((x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt())
}

/// A least-squares line y = intercept + slope · x.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineFit {
    /// The slope.
    pub slope: f64,
    /// The intercept.
    pub intercept: f64,
    /// The coefficient of determination (1 when y is constant and fitted exactly).
    pub r2: f64,
}

/// Ordinary least squares of `y` on `x`; `None` when there are fewer than two points, the
/// lengths differ, or every x is the same.
pub fn ols(x: &[f64], y: &[f64]) -> Option<LineFit> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let mx = mean(x)?;
    let my = mean(y)?;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_tot: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let ss_res: f64 = x.iter().zip(y).map(|(a, b)| (b - intercept - slope * a).powi(2)).sum();
    let r2 = if ss_tot > 0.0 { 1.0 - ss_res / ss_tot } else { 1.0 };
    Some(LineFit { slope, intercept, r2 })
}

/// The OLS slope of `y` against its index 0, 1, 2, …; `None` for fewer than two values.
pub fn index_slope(y: &[f64]) -> Option<f64> {
    let x: Vec<f64> = (0..y.len()).map(|i| i as f64).collect();
    ols(&x, y).map(|f| f.slope)
}

/// Ranks (1-based, ties given their average rank).
pub fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Pearson's correlation; `None` for fewer than two points, different lengths, or a
/// constant series.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let mx = mean(x)?;
    let my = mean(y)?;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    Some(sxy / (sxx * syy).sqrt())
}

/// Spearman's rank correlation (Pearson's on average ranks).
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() {
        return None;
    }
    pearson(&ranks(x), &ranks(y))
}

/// The probability of improvement P(X > Y) + ½ P(X = Y) over all pairs (the normalised
/// Mann–Whitney U; rliable's `probability_of_improvement` for one task); `None` if either
/// sample is empty.
pub fn probability_of_improvement(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.is_empty() || y.is_empty() {
        return None;
    }
    let mut wins = 0.0;
    for a in x {
        for b in y {
            if a > b {
                wins += 1.0;
            } else if a == b {
                wins += 0.5;
            }
        }
    }
    Some(wins / (x.len() * y.len()) as f64)
}

/// A point estimate with its confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The statistic on the original sample.
    pub estimate: f64,
    /// Lower end of the interval.
    pub low: f64,
    /// Upper end of the interval.
    pub high: f64,
}

impl Interval {
    /// Whether the interval lies strictly below zero.
    pub fn below_zero(&self) -> bool {
        self.high < 0.0
    }

    /// Whether the interval lies strictly above zero.
    pub fn above_zero(&self) -> bool {
        self.low > 0.0
    }

    /// Whether the interval excludes `v`.
    pub fn excludes(&self, v: f64) -> bool {
        self.high < v || self.low > v
    }
}

/// Settings of a percentile bootstrap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bootstrap {
    /// Resamples.
    pub reps: usize,
    /// Confidence level (0.95 for a 95% interval).
    pub confidence: f64,
    /// Seed of the resampling generator.
    pub seed: u64,
}

impl Default for Bootstrap {
    fn default() -> Self {
        Self {
            reps: 10_000,
            confidence: 0.95,
            seed: 0x5EED,
        }
    }
}

/// A uniform index in 0..n (Lemire's multiply-shift; n ≥ 1).
fn draw(rng: &mut ChaCha8Rng, n: usize) -> usize {
    ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize
}

impl Bootstrap {
    fn interval(&self, estimate: f64, mut stats: Vec<f64>) -> Interval {
        stats.retain(|v| v.is_finite());
        if stats.is_empty() {
            return Interval {
                estimate,
                low: estimate,
                high: estimate,
            };
        }
        stats.sort_by(f64::total_cmp);
        let a = (1.0 - self.confidence) / 2.0;
        Interval {
            estimate,
            low: quantile_sorted(&stats, a),
            high: quantile_sorted(&stats, 1.0 - a),
        }
    }

    /// Percentile CI of `statistic` over `x`, resampling values with replacement; `None`
    /// for no values or a statistic undefined on the sample.
    pub fn ci(&self, x: &[f64], statistic: impl Fn(&[f64]) -> Option<f64>) -> Option<Interval> {
        let estimate = statistic(x)?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut buf = vec![0.0; x.len()];
        let stats = (0..self.reps)
            .filter_map(|_| {
                for b in &mut buf {
                    *b = x[draw(&mut rng, x.len())];
                }
                statistic(&buf)
            })
            .collect();
        Some(self.interval(estimate, stats))
    }

    /// Stratified percentile CI: each stratum (a task, a layout, a condition) is resampled
    /// within itself, the resampled strata are pooled and `statistic` is taken on the pool
    /// (rliable's stratified bootstrap over runs within tasks). `None` when every stratum is
    /// empty or the statistic is undefined.
    pub fn stratified_ci(&self, strata: &[Vec<f64>], statistic: impl Fn(&[f64]) -> Option<f64>) -> Option<Interval> {
        let pooled: Vec<f64> = strata.iter().flatten().copied().collect();
        let estimate = statistic(&pooled)?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut buf = Vec::with_capacity(pooled.len());
        let stats = (0..self.reps)
            .filter_map(|_| {
                buf.clear();
                for s in strata.iter().filter(|s| !s.is_empty()) {
                    for _ in 0..s.len() {
                        buf.push(s[draw(&mut rng, s.len())]);
                    }
                }
                statistic(&buf)
            })
            .collect();
        Some(self.interval(estimate, stats))
    }

    /// Percentile CI of a statistic of two independent samples (each resampled within
    /// itself), for example [`probability_of_improvement`] or a difference of means.
    pub fn two_sample_ci(
        &self,
        x: &[f64],
        y: &[f64],
        statistic: impl Fn(&[f64], &[f64]) -> Option<f64>,
    ) -> Option<Interval> {
        let estimate = statistic(x, y)?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let (mut bx, mut by) = (vec![0.0; x.len()], vec![0.0; y.len()]);
        let stats = (0..self.reps)
            .filter_map(|_| {
                for b in &mut bx {
                    *b = x[draw(&mut rng, x.len())];
                }
                for b in &mut by {
                    *b = y[draw(&mut rng, y.len())];
                }
                statistic(&bx, &by)
            })
            .collect();
        Some(self.interval(estimate, stats))
    }
}

/// The trend of a per-trial score over seeds: the mean of per-seed OLS slopes (score per
/// trial) with a bootstrap CI over seeds. Seeds with fewer than two trials are skipped;
/// `None` when none is left.
pub fn trend_over_seeds(per_seed: &[Vec<f64>], bootstrap: &Bootstrap) -> Option<Interval> {
    let slopes: Vec<f64> = per_seed.iter().filter_map(|y| index_slope(y)).collect();
    bootstrap.ci(&slopes, mean)
}

/// The OLS slope of one series with a pairs-bootstrap CI (resampling (x, y) points).
pub fn pairs_bootstrap_slope(x: &[f64], y: &[f64], bootstrap: &Bootstrap) -> Option<Interval> {
    if x.len() != y.len() {
        return None;
    }
    let estimate = ols(x, y)?.slope;
    let mut rng = ChaCha8Rng::seed_from_u64(bootstrap.seed);
    let (mut bx, mut by) = (vec![0.0; x.len()], vec![0.0; y.len()]);
    let stats = (0..bootstrap.reps)
        .filter_map(|_| {
            for (a, b) in bx.iter_mut().zip(by.iter_mut()) {
                let k = draw(&mut rng, x.len());
                *a = x[k];
                *b = y[k];
            }
            ols(&bx, &by).map(|f| f.slope)
        })
        .collect();
    Some(bootstrap.interval(estimate, stats))
}

/// The summary of one metric over seeds: n, mean, IQM and 95% bootstrap CIs of both.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricSummary {
    /// The metric's name.
    pub name: String,
    /// Its unit (free text; empty for a dimensionless quantity).
    pub unit: String,
    /// Values summarised (one per seed, unless the metric says otherwise).
    pub n: usize,
    /// The mean.
    pub mean: f64,
    /// The interquartile mean.
    pub iqm: f64,
    /// Bootstrap CI of the mean: lower end.
    pub mean_ci_low: f64,
    /// Bootstrap CI of the mean: upper end.
    pub mean_ci_high: f64,
    /// Bootstrap CI of the IQM: lower end.
    pub iqm_ci_low: f64,
    /// Bootstrap CI of the IQM: upper end.
    pub iqm_ci_high: f64,
    /// The values.
    pub values: Vec<f64>,
}

impl MetricSummary {
    /// Summarise `values` (non-finite ones are dropped). With no values, every statistic is
    /// NaN and n is 0 (serialised as `null` in JSON).
    pub fn new(name: &str, unit: &str, values: &[f64], bootstrap: &Bootstrap) -> Self {
        let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let nan = Interval {
            estimate: f64::NAN,
            low: f64::NAN,
            high: f64::NAN,
        };
        let m = bootstrap.ci(&v, mean).unwrap_or(nan);
        let q = bootstrap.ci(&v, iqm).unwrap_or(nan);
        Self {
            name: name.to_string(),
            unit: unit.to_string(),
            n: v.len(),
            mean: m.estimate,
            iqm: q.estimate,
            mean_ci_low: m.low,
            mean_ci_high: m.high,
            iqm_ci_low: q.low,
            iqm_ci_high: q.high,
            values: v,
        }
    }

    /// The CI of the mean as an [`Interval`].
    pub fn mean_interval(&self) -> Interval {
        Interval {
            estimate: self.mean,
            low: self.mean_ci_low,
            high: self.mean_ci_high,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn mean_median_quantile_by_hand() {
        assert_eq!(mean(&[]), None);
        assert!(close(mean(&[1.0, 2.0, 6.0]).unwrap(), 3.0));
        assert!(close(median(&[5.0, 1.0, 3.0]).unwrap(), 3.0));
        assert!(close(median(&[4.0, 1.0, 3.0, 2.0]).unwrap(), 2.5));
        // numpy.percentile([1, 2, 3, 4, 5], 10) = 1.4
        assert!(close(quantile(&[5.0, 4.0, 3.0, 2.0, 1.0], 0.1).unwrap(), 1.4));
        assert!(close(
            std_dev(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap(),
            (32.0f64 / 7.0).sqrt()
        ));
    }

    #[test]
    fn iqm_matches_scipy_trim_mean() {
        // trim_mean([1..8], 0.25): drop 2 each end → mean(3, 4, 5, 6) = 4.5
        let x: Vec<f64> = (1..=8).map(f64::from).collect();
        assert!(close(iqm(&x).unwrap(), 4.5));
        // An outlier does not move it: trim_mean([1, 2, 3, 4, 1000], 0.25) drops 1 each end.
        assert!(close(iqm(&[1000.0, 2.0, 3.0, 4.0, 1.0]).unwrap(), 3.0));
        // Fewer than four values: the mean.
        assert!(close(iqm(&[1.0, 2.0, 6.0]).unwrap(), 3.0));
        assert_eq!(iqm(&[]), None);
    }

    #[test]
    fn ols_by_hand() {
        // y = 1 + 2x exactly.
        let f = ols(&[0.0, 1.0, 2.0, 3.0], &[1.0, 3.0, 5.0, 7.0]).unwrap();
        assert!(close(f.slope, 2.0) && close(f.intercept, 1.0) && close(f.r2, 1.0));
        // x = 1, 2, 3; y = 2, 1, 3: slope = Sxy/Sxx = 1/2, intercept = 2 − 0.5·2 = 1,
        // SS_res = 0.25 + 1 + 0.25 = 1.5, SS_tot = 2, r² = 0.25.
        let f = ols(&[1.0, 2.0, 3.0], &[2.0, 1.0, 3.0]).unwrap();
        assert!(close(f.slope, 0.5) && close(f.intercept, 1.0) && close(f.r2, 0.25));
        assert_eq!(ols(&[1.0, 1.0], &[1.0, 2.0]), None);
        assert_eq!(ols(&[1.0], &[1.0]), None);
        assert!(close(index_slope(&[10.0, 8.0, 6.0]).unwrap(), -2.0));
    }

    #[test]
    fn ranks_and_correlations_by_hand() {
        assert_eq!(ranks(&[10.0, 20.0, 20.0, 5.0]), vec![2.0, 3.5, 3.5, 1.0]);
        assert!(close(pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]).unwrap(), 1.0));
        // Monotone but not linear: Spearman 1, Pearson below 1.
        let (x, y) = ([1.0, 2.0, 3.0, 4.0], [1.0, 4.0, 9.0, 100.0]);
        assert!(close(spearman(&x, &y).unwrap(), 1.0));
        assert!(pearson(&x, &y).unwrap() < 1.0);
        assert!(close(spearman(&x, &[4.0, 3.0, 2.0, 1.0]).unwrap(), -1.0));
        assert_eq!(pearson(&x, &[1.0; 4]), None);
    }

    #[test]
    fn probability_of_improvement_by_hand() {
        // Pairs: (3 > 1), (3 > 2), (1 = 1) → ½, (1 < 2) → (1 + 1 + 0.5 + 0) / 4.
        assert!(close(
            probability_of_improvement(&[3.0, 1.0], &[1.0, 2.0]).unwrap(),
            0.625
        ));
        assert!(close(probability_of_improvement(&[5.0], &[1.0, 2.0]).unwrap(), 1.0));
        assert_eq!(probability_of_improvement(&[], &[1.0]), None);
    }

    #[test]
    fn bootstrap_is_seeded_and_brackets_the_estimate() {
        let x: Vec<f64> = (0..30).map(|i| f64::from(i % 7) + 0.1 * f64::from(i)).collect();
        let b = Bootstrap {
            reps: 2000,
            ..Default::default()
        };
        let ci = b.ci(&x, mean).unwrap();
        assert_eq!(ci, b.ci(&x, mean).unwrap(), "same seed, same interval");
        assert!(ci.low < ci.estimate && ci.estimate < ci.high);
        // Roughly ±1.96 standard errors.
        let se = std_dev(&x).unwrap() / (x.len() as f64).sqrt();
        assert!(
            (ci.high - ci.low - 2.0 * 1.96 * se).abs() < 0.35 * se * 4.0,
            "{ci:?} vs se {se}"
        );
        // A constant sample has a zero-width interval.
        let c = b.ci(&[2.0; 5], mean).unwrap();
        assert!(close(c.low, 2.0) && close(c.high, 2.0));
        assert_eq!(b.ci(&[], mean), None);
    }

    #[test]
    fn stratified_bootstrap_keeps_strata_sizes() {
        // Two strata with constant values: every resample has 2 zeros and 3 ones, so the
        // mean is always 0.6 — an unstratified bootstrap would vary.
        let strata = vec![vec![0.0, 0.0], vec![1.0, 1.0, 1.0]];
        let b = Bootstrap {
            reps: 500,
            ..Default::default()
        };
        let ci = b.stratified_ci(&strata, mean).unwrap();
        assert!(close(ci.low, 0.6) && close(ci.high, 0.6), "{ci:?}");
        let pooled = b.ci(&[0.0, 0.0, 1.0, 1.0, 1.0], mean).unwrap();
        assert!(pooled.high - pooled.low > 0.3);
    }

    #[test]
    fn trends_and_two_sample_intervals() {
        let b = Bootstrap {
            reps: 1000,
            ..Default::default()
        };
        // Every seed falls by 1 to 3 per trial.
        let seeds: Vec<Vec<f64>> = (0..8)
            .map(|s| (0..10).map(|t| 100.0 - f64::from(1 + s % 3) * f64::from(t)).collect())
            .collect();
        let tr = trend_over_seeds(&seeds, &b).unwrap();
        assert!(tr.below_zero() && tr.estimate < -1.0 && tr.estimate > -3.0, "{tr:?}");
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|v| 3.0 * v + if (*v as i32) % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = pairs_bootstrap_slope(&x, &y, &b).unwrap();
        assert!(s.low > 2.5 && s.high < 3.5, "{s:?}");
        let poi = b
            .two_sample_ci(&[5.0, 6.0, 7.0, 8.0], &[1.0, 2.0, 3.0, 4.0], probability_of_improvement)
            .unwrap();
        assert!(close(poi.estimate, 1.0) && poi.low > 0.5, "{poi:?}");
    }

    #[test]
    fn metric_summary_drops_non_finite_values() {
        let m = MetricSummary::new("t", "s", &[1.0, f64::NAN, 3.0], &Bootstrap::default());
        assert_eq!(m.n, 2);
        assert!(close(m.mean, 2.0) && close(m.iqm, 2.0));
        assert!(m.mean_ci_low >= 1.0 && m.mean_ci_high <= 3.0);
        let e = MetricSummary::new("e", "", &[], &Bootstrap::default());
        assert_eq!(e.n, 0);
        assert!(e.mean.is_nan());
    }
}
