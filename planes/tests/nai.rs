//! The NAI on synthetic clustered databases: its candidates contain the exact top-k of
//! S0 Eq. 16 under the filters (the serial scan's answer): always for the flat backend, on
//! ≥ 99 % of queries for HNSW (observed: 1 miss in 480),
//! while the database grows through both segments; `nearest` matches the exact scan.

use xmmm_core::Params;
use xmmm_core::association::DecayTable;
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, SerialScan, exact_nearest};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{Nai, NaiConfig, VectorIndex};

/// `max_misses`: queries (of 480) whose candidates may lack an exact top-k id: 0 for the exact
/// index, where the certificate is a proof; a few for HNSW, whose certificate inherits its recall.
fn check<I: VectorIndex + Send + Sync>(mut nai: Nai<I>, label: &str, max_misses: usize) {
    let mut synth = Synth::new(SynthSpec::default(), 21);
    let mut db = synth.empty_db();
    let decay = DecayTable::new(&Params::default());
    let mut serial = SerialScan::new();
    let mut misses = 0;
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
                nai.candidates(&view, &query, &mut got);
                if !want.iter().all(|w| got.contains(w)) {
                    misses += 1;
                }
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
        "{label}: {s:?}, certified fraction {:.3}, top-k misses {misses}",
        s.certified_fraction()
    );
    assert!(misses <= max_misses, "{label}: {misses} queries lack an exact top-k id");
    assert_eq!(s.queries, s.certified + s.fallbacks);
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
    check(Nai::flat(config()), "flat", 0);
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
    check(Nai::hnsw(scan_all), "hnsw, parts scanned", 0);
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
