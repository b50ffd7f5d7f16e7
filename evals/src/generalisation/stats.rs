//! The eval's statistics, after rliable (Agarwal et al. 2021): the interquartile mean, its
//! 95% stratified bootstrap confidence interval, the probability of improvement and
//! performance profiles. Self-contained so that the hand-checked examples in the tests pin
//! exactly what the report computes.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Interquartile mean: the mean of what is left after trimming ⌊n/4⌋ values from each end
/// of the sorted sample (`scipy.stats.trim_mean(x, 0.25)`, which rliable uses).
pub fn iqm(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let k = v.len() / 4;
    let mid = &v[k..v.len() - k];
    Some(mid.iter().sum::<f64>() / mid.len() as f64)
}

/// P(X > Y) over all pairs, ties counting one half (the Mann-Whitney form rliable uses per
/// task).
pub fn prob_greater(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.is_empty() || y.is_empty() {
        return None;
    }
    let mut s = 0.0;
    for a in x {
        for b in y {
            s += if a > b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            };
        }
    }
    Some(s / (x.len() * y.len()) as f64)
}

/// Probability of improvement of X over Y across tasks: the mean over tasks of P(X_task >
/// Y_task), each over runs (training seeds).
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> Option<f64> {
    let per: Vec<f64> = x.iter().zip(y).filter_map(|(a, b)| prob_greater(a, b)).collect();
    (!per.is_empty()).then(|| per.iter().sum::<f64>() / per.len() as f64)
}

/// A point estimate with a 95% confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// The point estimate.
    pub value: f64,
    /// Lower 2.5% bound.
    pub lo: f64,
    /// Upper 97.5% bound.
    pub hi: f64,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// Stratified bootstrap: resample runs with replacement within each stratum (task), pool,
/// apply `statistic`; percentile interval over `resamples` draws from `seed`.
pub fn stratified_bootstrap(
    strata: &[Vec<f64>],
    statistic: impl Fn(&[f64]) -> Option<f64>,
    resamples: usize,
    seed: u64,
) -> Option<Estimate> {
    let pooled: Vec<f64> = strata.iter().flatten().copied().collect();
    let value = statistic(&pooled)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = Vec::with_capacity(resamples);
    let mut buf = Vec::with_capacity(pooled.len());
    for _ in 0..resamples {
        buf.clear();
        for s in strata.iter().filter(|s| !s.is_empty()) {
            for _ in 0..s.len() {
                buf.push(s[rng.random_range(0..s.len())]);
            }
        }
        if let Some(v) = statistic(&buf) {
            stats.push(v);
        }
    }
    if stats.is_empty() {
        return None;
    }
    stats.sort_by(f64::total_cmp);
    Some(Estimate {
        value,
        lo: percentile(&stats, 0.025),
        hi: percentile(&stats, 0.975),
    })
}

/// The probability of improvement with a stratified bootstrap interval (runs resampled
/// within each task, independently for X and Y).
pub fn poi_with_ci(x: &[Vec<f64>], y: &[Vec<f64>], resamples: usize, seed: u64) -> Option<Estimate> {
    let value = probability_of_improvement(x, y)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draw = |v: &Vec<f64>, rng: &mut ChaCha8Rng| -> Vec<f64> {
        (0..v.len()).map(|_| v[rng.random_range(0..v.len())]).collect()
    };
    let mut stats = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        let xs: Vec<Vec<f64>> = x
            .iter()
            .map(|v| if v.is_empty() { v.clone() } else { draw(v, &mut rng) })
            .collect();
        let ys: Vec<Vec<f64>> = y
            .iter()
            .map(|v| if v.is_empty() { v.clone() } else { draw(v, &mut rng) })
            .collect();
        if let Some(p) = probability_of_improvement(&xs, &ys) {
            stats.push(p);
        }
    }
    stats.sort_by(f64::total_cmp);
    Some(Estimate {
        value,
        lo: percentile(&stats, 0.025),
        hi: percentile(&stats, 0.975),
    })
}

/// Performance profile: for each threshold τ, the fraction of `scores` above τ.
pub fn performance_profile(scores: &[f64], taus: &[f64]) -> Vec<f64> {
    taus.iter()
        .map(|&t| {
            if scores.is_empty() {
                0.0
            } else {
                scores.iter().filter(|&&s| s > t).count() as f64 / scores.len() as f64
            }
        })
        .collect()
}

/// Restricted mean survival time at `tau` from right-censored times: the area under the
/// Kaplan-Meier curve on [0, tau]. `events[i]` is `Some(t)` for an event at t, `None` for
/// a run censored at `tau`.
pub fn rmst(events: &[Option<u64>], tau: u64) -> Option<f64> {
    if events.is_empty() {
        return None;
    }
    let mut times: Vec<u64> = events.iter().filter_map(|e| *e).filter(|&t| t <= tau).collect();
    times.sort_unstable();
    times.dedup();
    let at_risk_of = |t: u64| events.iter().filter(|e| e.is_none_or(|x| x >= t)).count();
    let (mut s, mut last, mut area) = (1.0f64, 0u64, 0.0f64);
    for t in times {
        area += s * (t - last) as f64;
        let d = events.iter().filter(|e| **e == Some(t)).count();
        let n = at_risk_of(t);
        if n > 0 {
            s *= 1.0 - d as f64 / n as f64;
        }
        last = t;
    }
    area += s * (tau - last) as f64;
    Some(area)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqm_matches_hand_computed_examples() {
        // n = 8: trim 2 each side → mean(3, 4, 5, 6) = 4.5.
        assert_eq!(iqm(&[8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]), Some(4.5));
        // n = 5: trim 1 each side → mean(2, 3, 100) = 35.
        assert_eq!(iqm(&[1.0, 2.0, 3.0, 100.0, 1000.0]), Some(35.0));
        // n = 3: nothing trimmed.
        assert_eq!(iqm(&[1.0, 2.0, 6.0]), Some(3.0));
        assert_eq!(iqm(&[]), None);
    }

    #[test]
    fn probability_of_improvement_matches_hand_count() {
        // 9 pairs: 1>0, 2>0, 2=2 (½), 3>0, 3>2 → 4.5 / 9 = 0.5.
        assert_eq!(prob_greater(&[1.0, 2.0, 3.0], &[0.0, 2.0, 4.0]), Some(0.5));
        // Two tasks: 1.0 and 0.0 → 0.5.
        let p = probability_of_improvement(&[vec![2.0], vec![0.0]], &[vec![1.0], vec![1.0]]);
        assert_eq!(p, Some(0.5));
    }

    #[test]
    fn bootstrap_interval_brackets_and_degenerates() {
        let e = stratified_bootstrap(&[vec![1.0, 2.0, 3.0, 4.0], vec![5.0, 6.0]], iqm, 500, 1).unwrap();
        assert!(e.lo <= e.value && e.value <= e.hi);
        assert!(e.lo < e.hi);
        let c = stratified_bootstrap(&[vec![0.5; 4]], iqm, 100, 1).unwrap();
        assert_eq!((c.value, c.lo, c.hi), (0.5, 0.5, 0.5));
    }

    #[test]
    fn profile_and_rmst_match_hand_computation() {
        assert_eq!(
            performance_profile(&[0.1, 0.5, 0.9], &[0.0, 0.5, 1.0]),
            vec![1.0, 1.0 / 3.0, 0.0]
        );
        // Events at 2 and 4 among 4 runs, 2 censored; tau = 6.
        // S = 1 on [0,2), 3/4 on [2,4), 3/4·2/3 = 1/2 on [4,6]: area 2 + 1.5 + 1 = 4.5.
        assert_eq!(rmst(&[Some(2), Some(4), None, None], 6), Some(4.5));
        assert_eq!(rmst(&[None, None], 10), Some(10.0));
    }
}
