//! Recall@10 of the HNSW backend against the exact flat index on clustered synthetic anchors
//! at 10⁴, and self-reachability (an inserted vector found as its own nearest neighbour).

use std::time::Instant;

use xmmm_core::association::AssociationId;
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{FlatIndex, HnswIndex, HnswParams, VectorIndex};

#[test]
fn hnsw_recall_and_self_reachability_at_1e4() {
    let n = 10_000;
    let mut synth = Synth::new(SynthSpec::default(), 11);
    let mut db = synth.empty_db();
    synth.fill(&mut db, n);
    let w = db.width();
    let mut flat = FlatIndex::new(w);
    let mut hnsw = HnswIndex::new(w, HnswParams::default());
    let t = Instant::now();
    let items: Vec<(u32, &[f32])> = (0..n as u32).map(|j| (j, db.anchor(AssociationId(j)))).collect();
    hnsw.insert_batch(&items);
    let build = t.elapsed();
    flat.insert_batch(&items);
    assert_eq!(hnsw.len(), n);

    let (queries, k) = (200, 10);
    let mut hits = 0usize;
    let mut max_sim_err = 0.0f32;
    for _ in 0..queries {
        let q = synth.anchor(&db);
        let exact = flat.search(&q, k);
        let approx = hnsw.search(&q, k);
        // Ties at the k-th similarity count as hits.
        let kth = exact.last().map_or(f32::NEG_INFINITY, |e| e.1);
        hits += approx.iter().filter(|a| a.1 >= kth - 1e-6).count().min(k);
        for a in &approx {
            let s = xmmm_core::association::dot(&q, db.anchor(AssociationId(a.0)));
            max_sim_err = max_sim_err.max((s - a.1).abs());
        }
        for pair in approx.windows(2) {
            assert!(pair[0].1 >= pair[1].1, "sorted by similarity");
        }
    }
    let recall = hits as f64 / (queries * k) as f64;

    let probes = 1000;
    let mut self_found = 0usize;
    for j in (0..n as u32).step_by(n / probes) {
        let a = db.anchor(AssociationId(j));
        let own = xmmm_core::association::dot(a, a);
        let r = hnsw.search(a, 1);
        if r.first().is_some_and(|&(id, s)| id == j || s >= own - 1e-6) {
            self_found += 1;
        }
    }
    let reach = self_found as f64 / probes as f64;
    eprintln!(
        "hnsw 10^4 (d={w}, M=16, ef_c=100, ef=64): build {:.2} s, recall@10 {recall:.4}, \
         self-reachability {reach:.4}, max |sim error| {max_sim_err:.2e}",
        build.as_secs_f64()
    );
    assert!(recall >= 0.9, "recall@10 {recall}");
    assert!(reach >= 0.97, "self-reachability {reach}");
    assert!(max_sim_err < 1e-4, "rescaled similarity is the inner product");
}

/// The flat index is exact and the tombstone hides an id.
#[test]
fn flat_index_is_exact_and_tombstones() {
    let mut synth = Synth::new(SynthSpec::default(), 3);
    let mut db = synth.empty_db();
    synth.fill(&mut db, 500);
    let mut flat = FlatIndex::new(db.width());
    for j in 0..500u32 {
        flat.insert(j, db.anchor(AssociationId(j)));
    }
    let q = synth.anchor(&db);
    let mut all: Vec<(u32, f32)> = (0..500u32)
        .map(|j| (j, xmmm_core::association::dot(&q, db.anchor(AssociationId(j)))))
        .collect();
    all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let got = flat.search(&q, 10);
    assert_eq!(got, all[..10].to_vec());
    flat.tombstone(got[0].0);
    assert!(!flat.search(&q, 10).iter().any(|r| r.0 == got[0].0));
}

/// Floors for i8 storage, set below what it measured here (recall@10 0.969, self-reachability
/// 1.000, largest similarity error 9·10⁻³ against a stated tolerance of 0.128): a regression
/// guard, not a claim.
const I8_RECALL_FLOOR: f64 = 0.9;
const I8_REACH_FLOOR: f64 = 0.98;

/// The usearch backend (f16, f32 and i8 storage) at 10⁴: recall@10 against the exact index,
/// self-reachability, every reported similarity within the stated tolerance, a tombstone hides
/// its id, and a filtered search returns only ids that pass the filter. i8 is held to lower
/// recall floors (its graph is built on quantised vectors); its tolerance must still hold.
#[test]
fn usearch_recall_self_reachability_tombstone_and_filter_at_1e4() {
    use xmmm_planes::{Storage, UsearchIndex, UsearchParams};
    let n = 10_000;
    let mut synth = Synth::new(SynthSpec::default(), 11);
    let mut db = synth.empty_db();
    synth.fill(&mut db, n);
    let w = db.width();
    let items: Vec<(u32, &[f32])> = (0..n as u32).map(|j| (j, db.anchor(AssociationId(j)))).collect();
    let mut flat = FlatIndex::new(w);
    flat.insert_batch(&items);
    let queries: Vec<Vec<f32>> = (0..200).map(|_| synth.anchor(&db)).collect();
    for storage in [Storage::F16, Storage::F32, Storage::I8] {
        let (recall_floor, reach_floor, filtered_floor) = match storage {
            Storage::I8 => (I8_RECALL_FLOOR, I8_REACH_FLOOR, 6),
            _ => (0.95, 0.99, 8),
        };
        let mut index = UsearchIndex::new(
            w,
            UsearchParams {
                storage,
                ..UsearchParams::default()
            },
        )
        .expect("usearch");
        index.insert_batch(&items);
        assert_eq!(index.len(), n);
        let k = 10;
        let tol = index.similarity_tolerance();
        let (mut hits, mut max_err) = (0usize, 0.0f32);
        for q in &queries {
            let kth = flat.search(q, k).last().map_or(f32::NEG_INFINITY, |e| e.1);
            let got = index.search(q, k);
            for pair in got.windows(2) {
                assert!(pair[0].1 >= pair[1].1, "sorted by similarity");
            }
            for a in &got {
                let s = xmmm_core::association::dot(q, db.anchor(AssociationId(a.0)));
                max_err = max_err.max((s - a.1).abs());
                hits += usize::from(s >= kth - 1e-6);
            }
        }
        let recall = hits as f64 / (queries.len() * k) as f64;
        let mut self_found = 0;
        for j in (0..n as u32).step_by(10) {
            let a = db.anchor(AssociationId(j));
            let own = xmmm_core::association::dot(a, a);
            let r = index.search(a, 1);
            let s = r.first().map_or(f32::NEG_INFINITY, |&(id, _)| {
                xmmm_core::association::dot(a, db.anchor(AssociationId(id)))
            });
            self_found += usize::from(r.first().is_some_and(|&(id, _)| id == j) || s >= own - 1e-6);
        }
        let reach = self_found as f64 / 1000.0;
        eprintln!(
            "usearch {storage:?} 10^4: recall@10 {recall:.4}, self-reachability {reach:.4}, max |sim error| {max_err:.2e}"
        );
        assert!(recall >= recall_floor, "{storage:?}: recall@10 {recall}");
        assert!(reach >= reach_floor, "{storage:?}: self-reachability {reach}");
        assert!(
            max_err <= tol,
            "{storage:?}: similarity error {max_err} within the stated tolerance {tol}"
        );

        let q = &queries[0];
        let top = index.search(q, 10);
        index.tombstone(top[0].0);
        assert!(
            !index.search(q, 10).iter().any(|r| r.0 == top[0].0),
            "tombstoned id hidden"
        );
        let even = index.search_filtered(q, 10, &|id| id % 2 == 0);
        assert_eq!(even.len(), 10);
        assert!(even.iter().all(|r| r.0 % 2 == 0), "filtered search obeys the filter");
        let exact_even = flat.search_filtered(q, 10, &|id| id % 2 == 0 && id != top[0].0);
        let kth = exact_even.last().map_or(f32::NEG_INFINITY, |e| e.1);
        let good = even.iter().filter(|r| r.1 >= kth - tol).count();
        assert!(good >= filtered_floor, "{storage:?}: filtered recall {good}/10");
    }
}
