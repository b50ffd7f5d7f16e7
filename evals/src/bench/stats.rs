//! Summary statistics for the benchmarks: percentiles, tie-aware recall@k and decision
//! agreement against an exact reference, and least-squares growth exponents.

/// The `p`-quantile (0 ≤ p ≤ 1) of `v` by nearest rank on a sorted copy; 0 for an empty slice.
pub fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() as f64 - 1.0) * p.clamp(0.0, 1.0)).round() as usize]
}

/// The median of `v`.
pub fn median(v: &[f64]) -> f64 {
    percentile(v, 0.5)
}

/// Scores are compared with this slack (f32 rounding of IF · sim).
pub const SCORE_EPS: f32 = 1e-6;

/// The best `k` of `scored` (id, score), best first; ties by lower id.
pub fn top_k(scored: &[(u32, f32)], k: usize) -> Vec<(u32, f32)> {
    let mut v = scored.to_vec();
    v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    v.dedup_by_key(|e| e.0);
    v.truncate(k);
    v
}

/// Tie-aware recall@k of `got` (an arm's candidates re-scored exactly and cut to its top k)
/// against `exact` (the exact top-k, best first): the fraction of the exact list's slots that
/// `got` fills with an item scoring at least the exact k-th score. Items tied with the k-th
/// exact item are interchangeable (duplicate anchors are common in recorded experience), so
/// they count; ids not in the exact list but scoring below it do not. An empty exact list
/// has recall 1.
pub fn recall_at_k(got: &[(u32, f32)], exact: &[(u32, f32)]) -> f64 {
    if exact.is_empty() {
        return 1.0;
    }
    let kth = exact[exact.len() - 1].1;
    let mut seen = Vec::with_capacity(got.len());
    let mut hits = 0usize;
    for &(id, s) in got.iter().take(exact.len()) {
        if seen.contains(&id) {
            continue;
        }
        seen.push(id);
        let in_exact = exact.iter().any(|e| e.0 == id);
        if in_exact || s >= kth - SCORE_EPS {
            hits += 1;
        }
    }
    hits.min(exact.len()) as f64 / exact.len() as f64
}

/// Whether an arm's decision (its best candidate after exact re-scoring) agrees with the
/// serial Linking Algorithm's (the exact best): the same id, or a different id with the same
/// score (a tie the Linking Algorithm could have broken either way). Both empty agree.
pub fn decision_agrees(got_best: Option<(u32, f32)>, exact_best: Option<(u32, f32)>) -> bool {
    match (got_best, exact_best) {
        (None, None) => true,
        (Some(g), Some(e)) => g.0 == e.0 || (g.1 - e.1).abs() <= SCORE_EPS,
        _ => false,
    }
}

/// Least-squares slope and intercept of `y` on `x`.
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len().min(y.len()) as f64;
    if n < 2.0 {
        return (f64::NAN, f64::NAN);
    }
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}

/// The growth exponent b of `t ≈ c · n^b` (slope of log t on log n).
pub fn growth_exponent(n: &[f64], t: &[f64]) -> f64 {
    let lx: Vec<f64> = n.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = t.iter().map(|v| v.max(1e-12).ln()).collect();
    linear_fit(&lx, &ly).0
}

/// The exponent `|A| log |A|` has over the same range (what S2 prediction 1 expects of the
/// serial agent), for comparison with [`growth_exponent`]: the slope of log(n ln n) on log n.
pub fn n_log_n_exponent(n: &[f64]) -> f64 {
    let t: Vec<f64> = n.iter().map(|v| v * v.ln().max(1e-9)).collect();
    growth_exponent(n, &t)
}

/// The exponent `log |A|` has over the same range (the hybrid's bound): slope of log(ln n).
pub fn log_n_exponent(n: &[f64]) -> f64 {
    let t: Vec<f64> = n.iter().map(|v| v.ln().max(1e-9)).collect();
    growth_exponent(n, &t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recall_counts_ties_and_misses() {
        let exact = [(1, 0.9), (2, 0.8), (3, 0.5)];
        assert_eq!(recall_at_k(&[(1, 0.9), (2, 0.8), (3, 0.5)], &exact), 1.0);
        // 4 ties with the k-th exact item: interchangeable.
        assert_eq!(recall_at_k(&[(1, 0.9), (2, 0.8), (4, 0.5)], &exact), 1.0);
        // 5 scores below the k-th: a miss.
        assert!((recall_at_k(&[(1, 0.9), (2, 0.8), (5, 0.4)], &exact) - 2.0 / 3.0).abs() < 1e-12);
        assert!((recall_at_k(&[(1, 0.9)], &exact) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(recall_at_k(&[], &[]), 1.0);
    }

    #[test]
    fn growth_exponent_recovers_powers() {
        let n = [1e3, 1e4, 1e5, 1e6];
        let t: Vec<f64> = n.iter().map(|v: &f64| 3.0 * v.powf(0.7)).collect();
        assert!((growth_exponent(&n, &t) - 0.7).abs() < 1e-9);
        assert!(n_log_n_exponent(&n) > 1.0 && n_log_n_exponent(&n) < 1.2);
        assert!(log_n_exponent(&n) > 0.0 && log_n_exponent(&n) < 0.3);
    }
}
