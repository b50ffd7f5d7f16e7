//! The trained-encoder NAI: a background round never blocks a query (queries issued while a
//! round is held are answered from the old snapshot and the exact segment), the swap
//! preserves every id, and mixed codes keep the certificate (their candidates contain the
//! exact top-k on an exact index backend).

use std::sync::Arc;

use xmmm_core::Params;
use xmmm_core::association::{AssociationId, DecayTable};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, SerialScan, exact_nearest};
use xmmm_models::TrainConfig;
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{FlatIndex, TrainedConfig, TrainedNai, UsearchIndex, UsearchParams, VectorIndex};

fn small_training() -> TrainConfig {
    TrainConfig {
        steps: 15,
        batch: 64,
        ..TrainConfig::default()
    }
}

fn flat() -> Arc<dyn Fn(usize) -> FlatIndex + Send + Sync> {
    Arc::new(FlatIndex::new)
}

#[test]
fn a_held_round_never_blocks_queries_and_the_swap_preserves_every_id() {
    let mut synth = Synth::new(SynthSpec::default(), 5);
    let mut db = synth.empty_db();
    let decay = DecayTable::new(&Params::default());
    let config = TrainedConfig {
        train: small_training(),
        retrain_every: 1000,
        ..TrainedConfig::default()
    };
    let mut nai = TrainedNai::new(config, flat());
    synth.fill(&mut db, 1200);
    nai.sync(&AssociationView::new(&db, &decay, 0, 0));
    assert!(nai.is_rebuilding(), "the first round starts at 1000 new associations");
    nai.finish_rebuild();
    assert_eq!(nai.round(), Some(0));
    assert_eq!(nai.reachable_ids(), (0..1200).collect::<Vec<u32>>());
    assert_eq!(nai.segment_len(), 0);
    assert_eq!(nai.stats().swaps, 1);

    // Hold the next round's swap: every query meanwhile must be answered, from round 0.
    let hold = nai.hold_next_swap();
    synth.fill(&mut db, 1000);
    let view = AssociationView::new(&db, &decay, 0, 0);
    nai.sync(&view);
    assert!(nai.is_rebuilding(), "round 1 started");
    let mut serial = SerialScan::new();
    let mut new_in_top = 0;
    for j in (1200..2200u32).step_by(50) {
        // A query in the state of a new association: every new association (only in the
        // exact segment) of the exact top k is in the answer, the top k of what was found.
        let anchor = db.anchor(AssociationId(j)).to_vec();
        let query = ContextQuery {
            anchor: &anchor,
            prime_drive: None,
            cs_scale: 0.0,
            min_impact: 0.0,
            k: 5,
        };
        let mut got = Vec::new();
        nai.candidates(&view, &query, &mut got);
        let mut exact = Vec::new();
        serial.candidates(&view, &query, &mut exact);
        for id in exact.iter().filter(|id| id.0 >= 1200) {
            new_in_top += 1;
            assert!(
                got.contains(id),
                "new association {} found during the rebuild (query {j})",
                id.0
            );
        }
        assert_eq!(nai.round(), Some(0), "answered from the old snapshot");
        assert!(nai.is_rebuilding());
        assert_eq!(
            nai.reachable_ids(),
            (0..2200).collect::<Vec<u32>>(),
            "old snapshot + segment"
        );
    }
    assert!(
        new_in_top >= 10,
        "the queries' exact top k held {new_in_top} new associations"
    );
    drop(hold);
    nai.finish_rebuild();
    assert_eq!(nai.round(), Some(1));
    assert_eq!(
        nai.reachable_ids(),
        (0..2200).collect::<Vec<u32>>(),
        "the swap kept every id"
    );
    assert_eq!(nai.segment_len(), 0);
    let s = nai.stats();
    assert_eq!((s.rounds_started, s.swaps, s.errors), (2, 2, 0));
    assert!(s.last_loss.1 < s.last_loss.0, "round 1 trained: loss {:?}", s.last_loss);
    assert!(nai.encoder_bytes().is_some());
}

/// Mixed codes on an exact backend: the certificate is a proof, so the candidates contain the
/// serial scan's exact top-k on every query while rounds come and go; `nearest` is exact.
fn check_mixed<I: VectorIndex + Send + 'static>(
    factory: Arc<dyn Fn(usize) -> I + Send + Sync>,
    label: &str,
    max_misses: usize,
) {
    let mut synth = Synth::new(SynthSpec::default(), 21);
    let mut db = synth.empty_db();
    let decay = DecayTable::new(&Params::default());
    let config = TrainedConfig {
        train: small_training(),
        retrain_every: 500,
        mix: Some(0.05),
        synchronous: true,
        audit_every: 1,
        ..TrainedConfig::default()
    };
    let mut nai = TrainedNai::new(config, factory);
    let mut serial = SerialScan::new();
    let mut misses = 0;
    for round in 0..8 {
        synth.fill(&mut db, 250);
        let view = AssociationView::new(&db, &decay, 0, 0);
        for qn in 0..15 {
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
                misses += usize::from(!want.iter().all(|w| got.contains(w)));
            }
            let (pd, act) = ((qn % 4) as u8, (qn % 3) as u8);
            assert_eq!(
                nai.nearest(&view, &q, pd, act, 0.5),
                exact_nearest(&view, &q, pd, act, 0.5),
                "{label} round {round}: nearest"
            );
        }
    }
    let s = nai.stats();
    eprintln!("{label}: {s:?}, top-k misses {misses}");
    assert!(s.swaps >= 3, "{label}: rounds swapped in");
    assert!(misses <= max_misses, "{label}: {misses} queries lack an exact top-k id");
    assert_eq!(s.queries, s.certified + s.fallbacks + s.uncertified);
    assert_eq!(
        s.uncertified, 0,
        "{label}: mixed codes are always certified or fall back"
    );
    assert_eq!(
        s.audit_misses as usize, misses,
        "{label}: the audit sees what the test sees"
    );
}

#[test]
fn mixed_codes_on_an_exact_index_contain_the_exact_top_k() {
    check_mixed(flat(), "mixed/flat", 0);
}

#[test]
fn mixed_codes_on_usearch_contain_the_exact_top_k() {
    let p = UsearchParams::default();
    check_mixed(UsearchIndex::factory(p), "mixed/usearch", 5);
}
