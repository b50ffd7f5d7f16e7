//! The NAI on synthetic clustered databases: its candidates contain the exact top-k of
//! S0 Eq. 16 under the filters (the serial scan's answer): always for the flat backend, on
//! ≥ 99 % of queries for HNSW (observed: 1 miss in 480),
//! while the database grows through both segments; `nearest` matches the exact scan.

use xmmm_core::Params;
use xmmm_core::association::DecayTable;
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, Recall, SerialScan, exact_nearest};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{Nai, NaiConfig, VectorIndex};

/// `max_misses`: queries (of 480) whose candidates may lack an exact top-k id: 0 for the exact
/// index, where the certificate is a proof; a few for HNSW, whose certificate inherits its recall.
/// An answer the NAI calls [`Recall::Exact`] must be the serial scan's (the same ids, best
/// first, ties to the lower id). Returns how many it called exact.
fn check<I: VectorIndex + Send + Sync>(mut nai: Nai<I>, label: &str, max_misses: usize) -> usize {
    let mut synth = Synth::new(SynthSpec::default(), 21);
    let mut db = synth.empty_db();
    let decay = DecayTable::new(&Params::default());
    let mut serial = SerialScan::new();
    let (mut misses, mut exact) = (0, 0);
    for round in 0..12 {
        synth.fill(&mut db, 250);
        let view = AssociationView::new(&db, &decay, 0, 0);
        for qn in 0..20 {
            let q = synth.anchor(&db);
            for pd in [None, Some((qn % 4) as u8)] {
                let query = ContextQuery {
                    anchor: &q,
                    prime_drive: pd,
                    cs_scale: 0.5,
                    min_impact: 0.05,
                    k: 10,
                };
                let (mut want, mut got) = (Vec::new(), Vec::new());
                serial.candidates(&view, &query, &mut want);
                let recall = nai.candidates(&view, &query, &mut got);
                let complete = want.iter().all(|w| got.contains(w));
                if recall == Recall::Exact {
                    exact += 1;
                    assert_eq!(
                        got, want,
                        "{label} round {round}: an answer called exact is the serial scan's"
                    );
                }
                assert!(got.len() <= query.k, "{label}: at most k candidates");
                misses += usize::from(!complete);
            }
            let (pd, act) = ((qn % 4) as u8, (qn % 3) as u8);
            // A low merge bar so that `nearest` has something to find.
            let got = nai.nearest(&view, &q, pd, act, 0.5);
            assert_eq!(
                got,
                exact_nearest(&view, &q, pd, act, 0.5),
                "{label} round {round}: nearest"
            );
        }
        assert!(
            nai.indexed() == db.len() && nai.segment_len() <= 64,
            "{label}: segments synced"
        );
    }
    let s = nai.stats();
    eprintln!(
        "{label}: {s:?}, certified fraction {:.3}, top-k misses {misses}, called exact {exact}",
        s.certified_fraction()
    );
    assert!(misses <= max_misses, "{label}: {misses} queries lack an exact top-k id");
    assert_eq!(s.queries, s.certified + s.fallbacks);
    exact
}

/// The graph itself answers (no small-part scan), so that these tests measure its recall.
fn config() -> NaiConfig {
    NaiConfig {
        segment_cap: 64,
        scan_ratio: 0,
        ..NaiConfig::default()
    }
}

#[test]
fn flat_nai_contains_the_exact_top_k() {
    // The exact index's every certificate is a proof: each answer is called exact.
    assert_eq!(check(Nai::flat(config()), "flat", 0), 480);
}

#[test]
fn hnsw_nai_contains_the_exact_top_k() {
    check(Nai::hnsw(config()), "hnsw", 5);
}

/// With every part small enough to scan, the HNSW NAI never searches its graph, and must then
/// miss nothing.
#[test]
fn a_scanned_part_gives_the_exact_top_k() {
    let scan_all = NaiConfig {
        scan_ratio: 1 << 20,
        ..config()
    };
    assert_eq!(check(Nai::hnsw(scan_all), "hnsw, parts scanned", 0), 480);
}

#[test]
fn usearch_nai_contains_the_exact_top_k() {
    check(Nai::usearch(config()), "usearch", 5);
}

/// A different database of the same width, longer than the first, is re-indexed.
#[test]
fn a_swapped_database_is_reindexed() {
    let decay = DecayTable::new(&Params::default());
    let mut nai = Nai::flat(config());
    let mut serial = SerialScan::new();
    for seed in [1, 2] {
        let mut synth = Synth::new(SynthSpec::default(), seed);
        let mut db = synth.empty_db();
        synth.fill(&mut db, 200 * seed as usize);
        let view = AssociationView::new(&db, &decay, 0, 0);
        let q = synth.anchor(&db);
        let query = ContextQuery {
            anchor: &q,
            prime_drive: None,
            cs_scale: 0.0,
            min_impact: 0.0,
            k: 5,
        };
        let (mut want, mut got) = (Vec::new(), Vec::new());
        serial.candidates(&view, &query, &mut want);
        nai.candidates(&view, &query, &mut got);
        assert!(want.iter().all(|w| got.contains(w)), "seed {seed}");
        assert_eq!(nai.indexed(), db.len());
    }
}

/// An index that answers with arbitrary stored ids, each claimed at similarity 1: it never
/// helps and, since it claims the largest similarity, never lets a similarity bound certify.
struct Unhelpful {
    ids: Vec<u32>,
}

impl VectorIndex for Unhelpful {
    fn insert(&mut self, id: u32, _v: &[f32]) {
        self.ids.push(id);
    }

    fn search(&self, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        let start = (q[0].to_bits() as usize) % self.ids.len().max(1);
        self.ids
            .iter()
            .cycle()
            .skip(start)
            .take(k.min(self.ids.len()))
            .map(|&i| (i, 1.0))
            .collect()
    }

    fn len(&self) -> usize {
        self.ids.len()
    }

    fn is_exact(&self) -> bool {
        false
    }
}

/// A database shaped like recorded experience: 2 % of associations with IF in [0.8, 1], the
/// rest in [0.005, 0.025] (the benchmark's data: 1–2 % near 1, 90 % about 0.01).
fn skewed_db(n: usize, seed: u64) -> (Synth, xmmm_core::AssociationDb) {
    use rand::{Rng, SeedableRng};
    use xmmm_core::MotorAction;
    use xmmm_core::association::{Origin, Snapshot};
    let mut synth = Synth::new(SynthSpec::default(), seed);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut db = synth.empty_db();
    let emotions = vec![0.0; 2 * SynthSpec::default().drives];
    for _ in 0..n {
        let a = synth.anchor(&db);
        let snap = Snapshot {
            anchor: &a,
            action: MotorAction::ALL[rng.random_range(0..MotorAction::ALL.len())],
            prime_drive: rng.random_range(0..SynthSpec::default().prime_drives),
            autonomic: 0.0,
            emotions: &emotions,
        };
        let f = if rng.random_bool(0.02) {
            0.8 + 0.2 * rng.random::<f32>()
        } else {
            0.005 + 0.02 * rng.random::<f32>()
        };
        db.insert(&snap, f, 0.1 * rng.random::<f32>(), 0, 0, Origin::Experience);
    }
    (synth, db)
}

/// On skewed IFs the database-wide bound (max IF · s_last) cannot certify; the IF-tier
/// certificate reads the 2 % high-IF associations instead. With an index that returns
/// nothing useful, every certified answer is a tier proof, and every answer still holds the
/// exact top k; with the exact flat index, tiers turn fallbacks into certificates.
#[test]
fn tier_proofs_hold_whatever_the_index_returns() {
    let (mut synth, db) = skewed_db(6000, 5);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    // A widening limit well under the partitions' size (≈ 1,500), as at large |A|.
    let base = NaiConfig {
        segment_cap: 64,
        scan_ratio: 0,
        max_fetch: 128,
        ..NaiConfig::default()
    };
    let mut unhelpful = Nai::with_index(base, std::sync::Arc::new(|_| Unhelpful { ids: Vec::new() }));
    let mut flat = Nai::flat(base);
    let mut flat_no_tiers = Nai::flat(NaiConfig { tier_scan: 0.0, ..base });
    let mut serial = SerialScan::new();
    let mut exact = [0usize; 3];
    for qn in 0..200 {
        let q = synth.anchor(&db);
        let query = ContextQuery {
            anchor: &q,
            prime_drive: Some((qn % SynthSpec::default().prime_drives as usize) as u8),
            cs_scale: 0.5,
            min_impact: 0.0,
            k: 10,
        };
        let mut want = Vec::new();
        serial.candidates(&view, &query, &mut want);
        for (i, (label, nai)) in [
            ("unhelpful", &mut unhelpful as &mut dyn CandidateRetrieval),
            ("flat", &mut flat),
            ("flat, no tiers", &mut flat_no_tiers),
        ]
        .into_iter()
        .enumerate()
        {
            let mut got = Vec::new();
            let recall = nai.candidates(&view, &query, &mut got);
            exact[i] += usize::from(recall == Recall::Exact);
            if recall == Recall::Exact {
                assert_eq!(
                    got, want,
                    "{label}, query {qn}: an answer called exact is the serial scan's"
                );
            }
            assert!(
                want.iter().all(|w| got.contains(w)),
                "{label}, query {qn}: an exact top-k id is missing"
            );
        }
    }
    let (u, f, n) = (unhelpful.stats(), flat.stats(), flat_no_tiers.stats());
    eprintln!("unhelpful {u:?}\nflat {f:?}\nflat, no tiers {n:?}");
    assert_eq!(
        u.tier_certified, u.tier_proofs,
        "the unhelpful index certifies only by proof"
    );
    assert_eq!(u.certified, u.tier_proofs);
    // A tier proof and the exact fallback are both proofs; so is every flat certificate.
    assert_eq!(exact[0] as u64, u.tier_proofs + u.fallbacks, "unhelpful: {exact:?}");
    assert_eq!(exact[1..], [200, 200], "flat arms: {exact:?}");
    assert!(u.tier_proofs >= 180, "tier proofs on most queries: {u:?}");
    assert!(u.searches <= 2 * u.queries, "the proofs need no widening: {u:?}");
    assert_eq!(n.tier_certified, 0);
    assert!(n.fallbacks >= 100, "without tiers most queries fall back: {n:?}");
    assert!(
        f.fallbacks * 10 <= n.fallbacks,
        "tiers remove most fallbacks: {f:?} against {n:?}"
    );
}
