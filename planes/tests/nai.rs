//! The NAI on synthetic clustered databases: its candidates contain the exact top-k of
//! S0 Eq. 16 under the filters (the serial scan's answer): always for the flat backend, on
//! ≥ 99 % of queries for HNSW (observed: 1 miss in 480),
//! while the database grows through both segments; `nearest` matches the exact scan.

use xmmm_core::Params;
use xmmm_core::association::{DecayTable, dot};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, Recall, SerialScan, exact_nearest};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{Nai, NaiConfig, Storage, VectorIndex};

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

/// A part grown past `scan_ratio · max_fetch` no longer lists its ids, so a query whose
/// fetch would make it small enough to scan (a large k) searches it instead: the answers
/// stay the serial scan's.
#[test]
fn a_part_past_the_scan_limit_is_searched() {
    let cfg = NaiConfig {
        segment_cap: 64,
        scan_ratio: 4,
        initial_fetch: 32,
        max_fetch: 32,
        ..NaiConfig::default()
    };
    let mut nai = Nai::flat(cfg);
    let mut synth = Synth::new(SynthSpec::default(), 8);
    let mut db = synth.empty_db();
    synth.fill(&mut db, 3000);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let mut serial = SerialScan::new();
    for qn in 0..20 {
        let q = synth.anchor(&db);
        for (pd, k) in [
            (None, 10),
            (Some((qn % 4) as u8), 10),
            (Some((qn % 4) as u8), 200),
            (None, 300),
        ] {
            let query = ContextQuery {
                anchor: &q,
                prime_drive: pd,
                cs_scale: 0.5,
                min_impact: 0.05,
                k,
            };
            let (mut want, mut got) = (Vec::new(), Vec::new());
            serial.candidates(&view, &query, &mut want);
            assert_eq!(nai.candidates(&view, &query, &mut got), Recall::Exact);
            assert_eq!(got, want, "query {qn}, prime drive {pd:?}, k {k}");
        }
    }
}

#[test]
fn graph_nai_contains_the_exact_top_k() {
    check(Nai::graph(config()), "graph", 5);
}

/// The memory-budget graph (i8 codes, M = 8): rounded similarities, exact answers.
#[test]
fn i8_graph_nai_contains_the_exact_top_k() {
    let mut c = config();
    c.graph_storage = Storage::I8;
    c.hnsw.max_connections = 8;
    check(Nai::graph(c), "graph-i8", 5);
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
    skewed_db_written(n, seed, 1)
}

/// [`skewed_db`] with each IF written in a decay period drawn from `0..periods`, and one in
/// twenty of the high-IF associations a phobia (non-decaying), when `periods` > 1.
fn skewed_db_written(n: usize, seed: u64, periods: u32) -> (Synth, xmmm_core::AssociationDb) {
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
        let high = rng.random_bool(0.02);
        let f = if high {
            0.8 + 0.2 * rng.random::<f32>()
        } else {
            0.005 + 0.02 * rng.random::<f32>()
        };
        let cs = 0.1 * rng.random::<f32>();
        let (period, origin) = if periods > 1 {
            let phobia = high && rng.random_bool(0.05);
            let origin = if phobia { Origin::Phobia } else { Origin::Experience };
            (rng.random_range(0..periods), origin)
        } else {
            (0, Origin::Experience)
        };
        db.insert(&snap, f, cs, 0, period, origin);
    }
    (synth, db)
}

/// A widening limit well under the partitions' size (≈ 1,500), as at large |A|.
fn widening_limited() -> NaiConfig {
    NaiConfig {
        segment_cap: 64,
        scan_ratio: 0,
        max_fetch: 128,
        ..NaiConfig::default()
    }
}

/// Ask 200 directed queries (drawn from `synth`) of each arm and of the serial scan; check
/// that every answer holds the exact top k and that an answer called exact is the serial
/// scan's, ids and order. Returns how many answers each arm called exact.
fn exact_answers(
    view: &AssociationView<'_>,
    synth: &mut Synth,
    arms: &mut [(&str, &mut dyn CandidateRetrieval)],
) -> Vec<usize> {
    let mut serial = SerialScan::new();
    let mut exact = vec![0usize; arms.len()];
    for qn in 0..200 {
        let q = synth.anchor(view.db());
        let query = ContextQuery {
            anchor: &q,
            prime_drive: Some((qn % SynthSpec::default().prime_drives as usize) as u8),
            cs_scale: 0.5,
            min_impact: 0.0,
            k: 10,
        };
        let mut want = Vec::new();
        serial.candidates(view, &query, &mut want);
        for ((label, nai), exact) in arms.iter_mut().zip(&mut exact) {
            let mut got = Vec::new();
            let recall = nai.candidates(view, &query, &mut got);
            *exact += usize::from(recall == Recall::Exact);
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
    exact
}

/// The tier proofs read each copied member's IF now from its row (written IF and period)
/// and its anchor from the row's copy: with IFs written in different decay periods, some of
/// them phobias that do not decay, and the queries asked periods later, every answer called
/// exact is still the serial scan's.
#[test]
fn tier_proofs_hold_through_decay() {
    let (mut synth, db) = skewed_db_written(6000, 7, 5);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 9, 9 * 600);
    let base = widening_limited();
    // Searched first, so that the tiers are read after a search that found nothing useful.
    let search_first = NaiConfig {
        tiers_first: false,
        ..base
    };
    let mut unhelpful = Nai::with_index(search_first, std::sync::Arc::new(|_| Unhelpful { ids: Vec::new() }));
    let mut flat = Nai::flat(base);
    let exact = exact_answers(
        &view,
        &mut synth,
        &mut [("unhelpful", &mut unhelpful), ("flat", &mut flat)],
    );
    let u = unhelpful.stats();
    eprintln!("unhelpful {u:?}, exact {exact:?}");
    assert_eq!(exact[0] as u64, u.tier_proofs + u.fallbacks, "unhelpful: {exact:?}");
    assert!(u.tier_proofs >= 150, "tier proofs on most queries: {u:?}");
    assert!(u.tier_members_read >= u.tier_proofs, "members read: {u:?}");
    assert_eq!(exact[1], 200, "flat: {exact:?}");
}

/// On skewed IFs the database-wide bound (max IF · s_last) cannot certify; the IF-tier
/// certificate reads the 2 % high-IF associations instead. With an index that returns
/// nothing useful, every certified answer is a tier proof, and every answer still holds the
/// exact top k; with the exact flat index, tiers turn fallbacks into certificates. Read
/// before the search (the default), the tiers prove most answers without one; read after
/// it, every query searches, and the answers are the same.
#[test]
fn tier_proofs_hold_whatever_the_index_returns() {
    let (mut synth, db) = skewed_db(6000, 5);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let base = widening_limited();
    // Searched first, so that the tiers are read after a search that found nothing useful.
    let search_first = NaiConfig {
        tiers_first: false,
        ..base
    };
    let mut unhelpful = Nai::with_index(search_first, std::sync::Arc::new(|_| Unhelpful { ids: Vec::new() }));
    let mut flat = Nai::flat(base);
    let mut flat_no_tiers = Nai::flat(NaiConfig { tier_scan: 0.0, ..base });
    let mut flat_search_first = Nai::flat(search_first);
    let exact = exact_answers(
        &view,
        &mut synth,
        &mut [
            ("unhelpful", &mut unhelpful),
            ("flat", &mut flat),
            ("flat, no tiers", &mut flat_no_tiers),
            ("flat, search first", &mut flat_search_first),
        ],
    );
    let (u, f, n, s) = (
        unhelpful.stats(),
        flat.stats(),
        flat_no_tiers.stats(),
        flat_search_first.stats(),
    );
    eprintln!("unhelpful {u:?}\nflat {f:?}\nflat, no tiers {n:?}\nflat, search first {s:?}");
    assert!(
        f.searches * 2 < f.queries,
        "read first, the tiers prove most answers without a search: {f:?}"
    );
    assert!(s.searches >= s.queries, "search first: {s:?}");
    assert_eq!(
        u.tier_certified, u.tier_proofs,
        "the unhelpful index certifies only by proof"
    );
    assert_eq!(u.certified, u.tier_proofs);
    // A tier proof and the exact fallback are both proofs; so is every flat certificate.
    assert_eq!(exact[0] as u64, u.tier_proofs + u.fallbacks, "unhelpful: {exact:?}");
    assert_eq!(exact[1..], [200, 200, 200], "flat arms: {exact:?}");
    assert!(u.tier_proofs >= 180, "tier proofs on most queries: {u:?}");
    assert!(u.searches <= 2 * u.queries, "the proofs need no widening: {u:?}");
    // The unhelpful index finds nothing, so every proven top k was read from the tiers: at
    // least one member read exactly per proof. Rows opened are rows covered; no tiers, no reads.
    assert!(u.tier_members_read >= u.tier_proofs, "members read: {u:?}");
    assert!(u.tier_rows_bounded <= u.tier_rows, "{u:?}");
    assert_eq!((n.tier_rows, n.tier_members_read), (0, 0), "{n:?}");
    assert_eq!(n.tier_certified, 0);
    assert!(n.fallbacks >= 100, "without tiers most queries fall back: {n:?}");
    assert!(
        f.fallbacks * 10 <= n.fallbacks,
        "tiers remove most fallbacks: {f:?} against {n:?}"
    );
}

/// A database of `n_cluster` anchors around one centre, each coordinate of the centre's
/// sensory part moved by up to `spread`, of which every `every`-th is of the action `target`
/// (the rest of `other`), after 1,000 random ones of either action; one prime drive.
fn cluster_db(spread: f32, n_cluster: usize, every: usize) -> (xmmm_core::AssociationDb, Vec<f32>, Vec<f32>) {
    use rand::{Rng, SeedableRng};
    use xmmm_core::association::{Origin, Snapshot};
    use xmmm_core::world::MotorAction;

    let (sensory, drives) = (24, 8);
    let mut db = xmmm_core::AssociationDb::new(sensory, drives, 0.5);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let emotions = vec![0.0; 2 * drives];
    let centre: Vec<f32> = (0..sensory).map(|_| rng.random::<f32>()).collect();
    let centre_drives: Vec<f32> = (0..drives).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
    let (target, other) = (MotorAction::LOCOMOTION[0], MotorAction::LOCOMOTION[1]);
    let mut anchor = Vec::new();
    let mut add = |db: &mut xmmm_core::AssociationDb, s: &[f32], d: &[f32], action: MotorAction| {
        db.build_anchor(s, d, &mut anchor);
        let snap = Snapshot {
            anchor: &anchor,
            action,
            prime_drive: 0,
            autonomic: 0.0,
            emotions: &emotions,
        };
        db.insert(&snap, 0.5, 0.1, 0, 0, Origin::Experience);
    };
    for i in 0..1000 {
        let s: Vec<f32> = (0..sensory).map(|_| rng.random::<f32>()).collect();
        let d: Vec<f32> = (0..drives).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
        add(&mut db, &s, &d, if i % 2 == 0 { target } else { other });
    }
    for i in 0..n_cluster {
        let s: Vec<f32> = centre.iter().map(|&x| x + spread * rng.random::<f32>()).collect();
        add(&mut db, &s, &centre_drives, if i % every == 0 { target } else { other });
    }
    (db, centre, centre_drives)
}

/// The store-or-update match for queries at the centre of `cluster_db`, against the exact scan.
fn check_cluster_nearest<I: VectorIndex + Send + Sync>(
    nai: &mut Nai<I>,
    db: &xmmm_core::AssociationDb,
    centre: &[f32],
    centre_drives: &[f32],
) {
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(db, &decay, 0, 0);
    for t in 0..8 {
        let s: Vec<f32> = centre.iter().map(|&x| x + 1e-5 * t as f32).collect();
        let mut q = Vec::new();
        db.build_anchor(&s, centre_drives, &mut q);
        let locomotion = xmmm_core::world::MotorAction::LOCOMOTION;
        for action in [locomotion[0].index() as u8, locomotion[1].index() as u8] {
            let want = exact_nearest(&view, &q, 0, action, 0.9);
            assert!(want.is_some(), "the cluster holds mergeable matches");
            assert_eq!(
                nai.nearest(&view, &q, 0, action, 0.9),
                want,
                "query {t}, action {action}"
            );
        }
    }
}

/// Anchors that differ by less than f16 rounding are one point to an f16 index: the NAI keeps
/// all but one of them out of the graph (aliases, returned with their representative), and
/// `nearest` still finds the exact match among them. On f32 storage they stay distinct.
#[test]
fn anchors_equal_in_f16_are_aliases() {
    use xmmm_planes::{Storage, UsearchParams};
    // Centre coordinates are ≥ 0.14 after the anchor's scaling, where the f16 spacing is
    // ≥ 6·10⁻⁵; moves of up to 10⁻⁷ leave most coordinates' rounding unchanged.
    let (db, centre, centre_drives) = cluster_db(1e-7, 600, 7);
    for (storage, aliased) in [(Storage::F16, true), (Storage::F32, false)] {
        let mut nai = Nai::usearch(NaiConfig {
            segment_cap: 64,
            scan_ratio: 0,
            usearch: UsearchParams {
                storage,
                ..UsearchParams::default()
            },
            ..NaiConfig::default()
        });
        check_cluster_nearest(&mut nai, &db, &centre, &centre_drives);
        let n = nai.aliased();
        eprintln!("{storage:?}: {n} aliases, {:?}", nai.stats());
        // Observed: 255 on f16 (the rest differ in the rounding of a coordinate near a
        // rounding boundary, or sit in the mutable segment), 0 on f32.
        if aliased {
            assert!(n >= 200, "{storage:?}: {n} of 600 near-identical anchors aliased");
        } else {
            assert_eq!(n, 0, "{storage:?}: distinct f32 anchors are not aliases");
        }
    }
}

/// Known limitation (spec-notes §27): a cluster of 3,000 anchors that are distinct in f16 but
/// all within its tolerance of each other. The graph cannot order them (their f16
/// similarities differ by less than the rounding), a search of 1,024 misses some of them, and
/// the certificate (the 1,024th similarity plus the tolerance below the best match) holds
/// for a match that is not the exact one (observed: the fourth of the 16 lookups). Run with
/// `--ignored`.
#[test]
#[ignore = "known: the graph's recall fails inside a cluster denser than the f16 tolerance (spec-notes §27)"]
fn nearest_in_a_cluster_denser_than_the_f16_tolerance() {
    let (db, centre, centre_drives) = cluster_db(1e-5, 3000, 75);
    let mut nai = Nai::usearch(NaiConfig {
        segment_cap: 64,
        scan_ratio: 0,
        ..NaiConfig::default()
    });
    check_cluster_nearest(&mut nai, &db, &centre, &centre_drives);
}

/// At the widening limit `nearest` settles for the best match it found (spec-notes §32). In a
/// crowd of 3,000 anchors around one centre, each coordinate within 10⁻⁷ of it, the 1,024th
/// most similar lies within the certificate's margin (10⁻⁵) of the best match, so no lookup
/// certifies; the exact (flat) index makes that so whatever a graph would return. Each
/// lookup then returns by default a match found: the lookup's prime drive and action,
/// modifiable, above the merge bar, within the margin of the exact match's similarity (never
/// a store where the exact scan would update). With `nearest_exact_fallback` the same lookups
/// go to the exact scan and return its answer.
#[test]
fn nearest_settles_for_a_match_found_past_the_widening_limit() {
    let (db, centre, centre_drives) = cluster_db(1e-7, 3000, 2);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let config = NaiConfig {
        segment_cap: 64,
        scan_ratio: 0,
        ..NaiConfig::default()
    };
    let mut settling = Nai::flat(config);
    let mut scanning = Nai::flat(NaiConfig {
        nearest_exact_fallback: true,
        ..config
    });
    let locomotion = xmmm_core::world::MotorAction::LOCOMOTION;
    let bar = 0.9;
    for t in 0..4 {
        let s: Vec<f32> = centre.iter().map(|&x| x + 1e-7 * t as f32).collect();
        let mut q = Vec::new();
        db.build_anchor(&s, &centre_drives, &mut q);
        for action in [locomotion[0].index() as u8, locomotion[1].index() as u8] {
            let label = format!("query {t}, action {action}");
            let want = exact_nearest(&view, &q, 0, action, bar).expect("the crowd holds mergeable matches");
            let got = settling
                .nearest(&view, &q, 0, action, bar)
                .expect("a match where the exact scan finds one");
            assert!(
                db.prime_drive(got) == 0 && db.action(got) as u8 == action && db.is_modifiable(got),
                "{label}: a mergeable match"
            );
            let (sg, sw) = (dot(&q, db.anchor(got)), dot(&q, db.anchor(want)));
            assert!(sg >= bar && sw - sg <= config.epsilon, "{label}: {sg} against {sw}");
            assert_eq!(
                scanning.nearest(&view, &q, 0, action, bar),
                Some(want),
                "{label}: the exact fallback"
            );
        }
    }
    let (a, b) = (settling.stats(), scanning.stats());
    eprintln!("settling {a:?}\nscanning {b:?}");
    assert_eq!(
        (a.nearest_uncertified, a.nearest_fallbacks),
        (8, 0),
        "every lookup reached the limit and settled"
    );
    assert_eq!(
        (b.nearest_uncertified, b.nearest_fallbacks),
        (0, 8),
        "with the option, every one scanned"
    );
}
