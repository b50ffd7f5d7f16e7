//! Forked planes (one trained agent tested on many layouts): a fork of a synced NAI or NTA
//! shares the index built so far and answers exactly as planes built afresh on its own
//! database would (checked on the exact flat index, where "exactly" is decidable), while the
//! parent it was forked from keeps answering as before, although the fork has stored more
//! and flushed it into its own index layer. And the NTA's thread cache changes no answer.

use xmmm_core::Params;
use xmmm_core::association::{AssociationDb, AssociationId, DecayTable};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, Threading};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{HnswIndex, Nai, NaiConfig, Nta, NtaConfig, VectorIndex};

/// Candidates of `nai` for `queries` (undirected and directed) on `db`.
fn nai_answers<I: VectorIndex + Send + Sync>(
    nai: &mut Nai<I>,
    db: &AssociationDb,
    queries: &[Vec<f32>],
) -> Vec<Vec<AssociationId>> {
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(db, &decay, 0, 0);
    let mut all = Vec::new();
    for (i, q) in queries.iter().enumerate() {
        for pd in [None, Some((i % 4) as u8)] {
            let query = ContextQuery {
                anchor: q,
                prime_drive: pd,
                cs_scale: 0.5,
                min_impact: 0.05,
                k: 10,
            };
            let mut got = Vec::new();
            nai.candidates(&view, &query, &mut got);
            all.push(got);
        }
    }
    all
}

/// What `nta` threads from a few seeds of each prime drive, for each of `queries`, on `db`
/// (`cold`: its thread cache cleared before each call).
fn nta_answers<I: VectorIndex + Send + Sync>(
    nta: &mut Nta<I>,
    db: &AssociationDb,
    queries: &[Vec<f32>],
    cold: bool,
) -> Vec<Vec<AssociationId>> {
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(db, &decay, 0, 100);
    let mut all = Vec::new();
    for (i, q) in queries.iter().enumerate() {
        let pd = (i % 4) as u8;
        let seeds: Vec<AssociationId> = (0..db.len() as u32)
            .map(AssociationId)
            .filter(|&a| db.prime_drive(a) == pd)
            .step_by(7)
            .take(6)
            .collect();
        let query = ContextQuery {
            anchor: q,
            prime_drive: Some(pd),
            cs_scale: 0.5,
            min_impact: 0.05,
            k: 10,
        };
        let mut got = Vec::new();
        if cold {
            nta.config_mut();
        }
        nta.thread(&view, &seeds, &query, &mut got);
        all.push(got);
    }
    all
}

/// A database of `n`, and the same database grown by `more`, with probe queries.
fn dbs(n: usize, more: usize) -> (AssociationDb, AssociationDb, Vec<Vec<f32>>) {
    let mut synth = Synth::new(SynthSpec::default(), 5);
    let mut db = synth.empty_db();
    synth.fill(&mut db, n);
    let queries: Vec<Vec<f32>> = (0..24).map(|_| synth.anchor(&db)).collect();
    let mut grown = db.clone();
    synth.fill(&mut grown, more);
    (db, grown, queries)
}

#[test]
fn a_forked_nai_answers_as_a_fresh_one_and_leaves_its_parent_alone() {
    let config = NaiConfig {
        segment_cap: 256,
        ..NaiConfig::default()
    };
    let (db, grown, queries) = dbs(3000, 1200);
    let mut parent = Nai::flat(config);
    let before = nai_answers(&mut parent, &db, &queries);
    let mut fork = parent.fork();
    let got = nai_answers(&mut fork, &grown, &queries);
    assert!(
        fork.indexed() == grown.len() && fork.segment_len() <= 256,
        "the fork synced and flushed"
    );
    assert_eq!(
        got,
        nai_answers(&mut Nai::flat(config), &grown, &queries),
        "fork vs fresh"
    );
    assert_ne!(got, before, "the probe must see the grown database");
    assert_eq!(
        nai_answers(&mut parent, &db, &queries),
        before,
        "the parent after the fork"
    );
    assert_eq!(parent.indexed(), db.len());
}

#[test]
fn a_forked_nta_answers_as_a_fresh_one_and_leaves_its_parent_alone() {
    let config = NtaConfig {
        threads: 30,
        segment_cap: 256,
        ..NtaConfig::default()
    };
    let (db, grown, queries) = dbs(3000, 1200);
    let mut parent = Nta::flat(config);
    let before = nta_answers(&mut parent, &db, &queries, false);
    let mut fork = parent.fork();
    let got = nta_answers(&mut fork, &grown, &queries, false);
    assert_eq!(fork.synced(), grown.len());
    assert_eq!(
        got,
        nta_answers(&mut Nta::flat(config), &grown, &queries, false),
        "fork vs fresh"
    );
    assert_ne!(got, before, "the probe must see the grown database");
    assert_eq!(
        nta_answers(&mut parent, &db, &queries, false),
        before,
        "the parent after the fork"
    );
}

/// The same NTA twice, on HNSW (small batches are inserted sequentially, so both graphs are
/// the same): one keeps its thread cache, the other has it cleared before every call. As the
/// database grows through the tail and flushes, every answer must be the same, and the cache
/// must actually have answered threads.
#[test]
fn the_thread_cache_changes_no_answer() {
    let config = NtaConfig {
        threads: 40,
        segment_cap: 300,
        hnsw: xmmm_planes::HnswParams {
            parallel_batch: usize::MAX,
            ..NtaConfig::default().hnsw
        },
        ..NtaConfig::default()
    };
    let mut synth = Synth::new(SynthSpec::default(), 9);
    let mut db = synth.empty_db();
    let (mut warm, mut cold): (Nta<HnswIndex>, Nta<HnswIndex>) = (Nta::hnsw(config), Nta::hnsw(config));
    for round in 0..8 {
        synth.fill(&mut db, 170);
        let queries: Vec<Vec<f32>> = (0..6).map(|_| synth.anchor(&db)).collect();
        for pass in 0..2 {
            let a = nta_answers(&mut warm, &db, &queries, false);
            let b = nta_answers(&mut cold, &db, &queries, true);
            assert_eq!(a, b, "round {round}, pass {pass}");
        }
    }
    let s = warm.stats();
    assert!(
        s.cached > s.queries / 3,
        "cache hits {} of {} threads",
        s.cached,
        s.queries
    );
    assert_eq!(cold.stats().cached, 0);
}
