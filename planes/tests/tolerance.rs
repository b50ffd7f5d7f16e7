//! The USearch backend's similarity tolerance: every reported similarity lies within
//! `query_tolerance(q)` of the exact inner product, and on f16 storage that per-query bound
//! is well inside the worst-case constant the NAI used before.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xmmm_planes::{Storage, UsearchIndex, UsearchParams, VectorIndex};

/// `n` vectors of width `d` with norm ≤ 1: clusters of near-duplicates around random centres
/// (the shape that made the f16 certificate widen), and some short ones.
fn clustered(n: usize, d: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f32>> {
    let centres: Vec<Vec<f32>> = (0..8)
        .map(|_| (0..d).map(|_| rng.random_range(-1.0f32..1.0)).collect())
        .collect();
    (0..n)
        .map(|i| {
            let c = &centres[i % centres.len()];
            let spread = if i % 3 == 0 { 1e-3 } else { 0.1 };
            let v: Vec<f32> = c.iter().map(|&x| x + spread * rng.random_range(-1.0f32..1.0)).collect();
            let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
            let scale = if i % 5 == 0 { 0.6 } else { 1.0 };
            v.iter().map(|x| x / norm * scale).collect()
        })
        .collect()
}

fn exact(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(&x, &y)| f64::from(x) * f64::from(y)).sum()
}

#[test]
fn reported_similarities_lie_within_the_query_tolerance() {
    let (n, d) = (3000, 64);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let vectors = clustered(n, d, &mut rng);
    for storage in [Storage::F16, Storage::F32] {
        let params = UsearchParams {
            storage,
            capacity: n,
            ..UsearchParams::default()
        };
        let mut index = UsearchIndex::new(d, params).expect("usearch index");
        let items: Vec<(u32, &[f32])> = vectors.iter().enumerate().map(|(i, v)| (i as u32, &v[..])).collect();
        index.insert_batch(&items);
        let mut worst_ratio = 0.0f64;
        let mut checked = 0usize;
        for t in 0..60 {
            // Queries near stored vectors (the store-or-update case) and random ones, of
            // norms 1 and 0.7.
            let base = &vectors[(t * 37) % n];
            let q: Vec<f32> = if t % 2 == 0 {
                base.iter()
                    .map(|&x| x + 1e-4 * rng.random_range(-1.0f32..1.0))
                    .collect()
            } else {
                (0..d).map(|_| rng.random_range(-0.2f32..0.2)).collect()
            };
            let q: Vec<f32> = if t % 4 == 1 {
                q.iter().map(|x| x * 0.7).collect()
            } else {
                q
            };
            let tol = f64::from(index.query_tolerance(&q));
            assert!(
                tol <= f64::from(index.similarity_tolerance()),
                "{storage:?}: above the constant"
            );
            for (id, reported) in index.search(&q, 200) {
                let err = (f64::from(reported) - exact(&q, &vectors[id as usize])).abs();
                assert!(
                    err <= tol,
                    "{storage:?}, query {t}, id {id}: reported {reported} is {err:e} off, tolerance {tol:e}"
                );
                worst_ratio = worst_ratio.max(err / tol);
                checked += 1;
            }
        }
        eprintln!(
            "{storage:?}: tolerance {:e} (constant {:e}), largest error / tolerance {worst_ratio:.3}",
            index.query_tolerance(&vectors[0]),
            index.similarity_tolerance()
        );
        assert!(checked >= 60 * 200, "{storage:?}: {checked} results checked");
        if storage == Storage::F16 {
            // The per-query bound is the point: well inside the 2·10⁻³ worst case, and not so
            // loose that no error comes near it.
            let q = &vectors[0];
            let tol = index.query_tolerance(q);
            assert!(
                tol < 0.4 * index.similarity_tolerance(),
                "f16 tolerance {tol:e} is not tighter"
            );
            assert!(
                worst_ratio > 0.05,
                "f16: the largest error is {worst_ratio:.3} of the bound"
            );
        }
    }
}

/// An alias (a vector of the same f16 stored form as a stored one, kept out of the graph by
/// the NAI) is bounded by the tolerance once [`VectorIndex::cover`]ed: the stored vector's
/// reported similarity is within `query_tolerance` of the alias's exact inner product. The
/// stored vector and the query are exact in f16 (nothing to count but the accumulation), so
/// without `cover` the alias's offset exceeds the tolerance.
#[test]
fn a_covered_alias_lies_within_the_query_tolerance() {
    let d = 64;
    // 48 coordinates of 0.125 (exact in f16, spacing 2⁻¹³ ≈ 1.2·10⁻⁴ there) and 16 zeros:
    // |v|² = 3/4, so the augmenting coordinate √(1 − |v|²) = 1/2 is exact too.
    let stored: Vec<f32> = (0..d).map(|i| if i < 48 { 0.125 } else { 0.0 }).collect();
    // Moved by ±2.5·10⁻⁵ (under half the spacing) on 32 of them, the norm kept.
    let alias: Vec<f32> = stored
        .iter()
        .enumerate()
        .map(|(i, &x)| match i {
            0..16 => x + 2.5e-5,
            16..32 => x - 2.5e-5,
            _ => x,
        })
        .collect();
    let mut index = UsearchIndex::new(d, UsearchParams::default()).expect("usearch index");
    let (mut a, mut b) = (Vec::new(), Vec::new());
    index.stored_form(&stored, &mut a);
    index.stored_form(&alias, &mut b);
    assert_eq!(a, b, "one stored form");
    index.insert(0, &stored);
    // Unit weight on the 16 raised coordinates: q/|q| = 1/4 there, exact in f16.
    let q: Vec<f32> = (0..d).map(|i| if i < 16 { 1.0 } else { 0.0 }).collect();
    let offset = |index: &UsearchIndex| {
        let (_, reported) = index.search(&q, 1)[0];
        (
            (f64::from(reported) - exact(&q, &alias)).abs(),
            f64::from(index.query_tolerance(&q)),
        )
    };
    let (err, before) = offset(&index);
    assert!(
        err > before,
        "uncovered: the alias is {err:e} off, tolerance {before:e}"
    );
    index.cover(&alias);
    let (err, after) = offset(&index);
    assert!(err <= after, "covered: the alias is {err:e} off, tolerance {after:e}");
}
