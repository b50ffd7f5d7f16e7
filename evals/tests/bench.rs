//! The benchmarks at small size (|A| = 10³–10⁴): the tables have the expected shape, and
//! recall, decision agreement and the exact reference are computed correctly (a
//! hand-constructed database whose answers are known, and a brute-force reference). Speed is
//! reported by the benchmarks, never asserted here.

use xmmm_core::Params;
use xmmm_core::association::{AssociationDb, AssociationId, DecayTable, Origin, Snapshot};
use xmmm_core::seams::{AssociationView, ContextQuery};
use xmmm_core::world::MotorAction;
use xmmm_evals::bench::cli::{loop_markdown, retrieval_markdown};
use xmmm_evals::bench::cycle::{LoopConfig, run_loop};
use xmmm_evals::bench::data::BenchQuery;
use xmmm_evals::bench::data::{ExperienceModel, record_experience};
use xmmm_evals::bench::machine::measure_bandwidth;
use xmmm_evals::bench::peers::ratios;
use xmmm_evals::bench::retrieval::{
    ARMS, OUR_LIBS, RetrievalConfig, exact_top_k, exact_top_k_par, measure_gut_feel, rescore, run_retrieval,
};
use xmmm_evals::bench::stats::{decision_agrees, recall_at_k};

/// A database of 4 sensory channels + 2 drives whose anchors and IF are chosen by hand.
fn hand_db() -> AssociationDb {
    let mut db = AssociationDb::new(4, 2, 0.7);
    let rows: [([f32; 4], u8, f32); 6] = [
        ([1.0, 0.0, 0.0, 0.0], 0, 0.9), // 0: same direction as the query, strong
        ([1.0, 0.0, 0.0, 0.0], 0, 0.3), // 1: same direction, weak
        ([0.0, 1.0, 0.0, 0.0], 0, 1.0), // 2: orthogonal sensory part, strongest IF
        ([1.0, 1.0, 0.0, 0.0], 0, 0.8), // 3: 45°
        ([1.0, 0.0, 0.0, 0.0], 1, 1.0), // 4: best, but another prime drive
        ([0.0, 0.0, 1.0, 1.0], 0, 0.5), // 5: far
    ];
    let emotions = [0.0; 4];
    let mut a = Vec::new();
    for (s, pd, f) in rows {
        db.build_anchor(&s, &[1.0, 0.0], &mut a);
        let snap = Snapshot {
            anchor: &a,
            action: MotorAction::ALL[0],
            prime_drive: pd,
            autonomic: 0.0,
            emotions: &emotions,
        };
        db.insert(&snap, f, 0.0, 0, 0, Origin::Experience);
    }
    db
}

/// The undirected scan passes over rows whose written IF times similarity cannot enter the
/// top k before it reads their decay, CS and period: on a database with decayed and
/// non-decaying rows, CS floors, an IF floor and tied scores, it keeps exactly what the full
/// test of every row keeps, on one thread and on all cores.
#[test]
fn the_bounded_undirected_scan_keeps_what_the_full_test_keeps() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut db = AssociationDb::new(4, 2, 0.7);
    let emotions = [0.0; 4];
    let mut a = Vec::new();
    for j in 0..3000 {
        // Every seventh row is the query's own state with the same IF and period: exact ties.
        let tied = j % 7 == 0;
        let s: [f32; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let d = [rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)];
        if tied {
            db.build_anchor(&[0.6, -0.2, 0.5, 0.1], &[0.8, 0.3], &mut a);
        } else {
            db.build_anchor(&s, &d, &mut a);
        }
        let snap = Snapshot {
            anchor: &a,
            action: MotorAction::ALL[j % MotorAction::ALL.len()],
            prime_drive: (j % 2) as u8,
            autonomic: 0.0,
            emotions: &emotions,
        };
        // Phobias do not decay.
        let (f, cs, period) = if tied {
            (0.5, 0.0, 10)
        } else {
            (
                rng.random_range(0.0..1.0),
                rng.random_range(0.0..0.6),
                rng.random_range(0..60),
            )
        };
        let origin = if j % 11 == 0 && !tied {
            Origin::Phobia
        } else {
            Origin::Experience
        };
        db.insert(&snap, f, cs, 0, period, origin);
    }
    let decay = DecayTable::new(&Params::default());
    for (period, cs_scale, min_impact, k) in [
        (0, 0.0, 0.0, 10),
        (60, 1.0, 0.05, 10),
        (30, 0.5, 0.2, 1),
        (60, 1.0, 0.0, 400),
    ] {
        let view = AssociationView::new(&db, &decay, period, 0);
        let mut q = Vec::new();
        db.build_anchor(&[0.6, -0.2, 0.5, 0.1], &[0.8, 0.3], &mut q);
        let query = ContextQuery {
            anchor: &q,
            prime_drive: None,
            cs_scale,
            min_impact,
            k,
        };
        let mut full: Vec<(u32, f32)> = (0..db.len() as u32)
            .filter_map(|j| {
                let id = AssociationId(j);
                let (f, s) = (view.impact(id), xmmm_core::association::similarity(&q, db.anchor(id)));
                (f >= min_impact && s >= db.correlation_sensitivity(id) * cs_scale).then_some((j, f * s))
            })
            .collect();
        full.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        full.truncate(k);
        assert_eq!(full.len(), k, "the case keeps k rows");
        assert_eq!(
            exact_top_k(&view, &query),
            full,
            "period {period}, CS scale {cs_scale}, k {k}"
        );
        assert_eq!(
            exact_top_k_par(&view, &query),
            full,
            "all cores: period {period}, k {k}"
        );
    }
}

#[test]
fn exact_reference_recall_and_agreement_on_a_hand_constructed_database() {
    let db = hand_db();
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 0);
    let mut q = Vec::new();
    db.build_anchor(&[1.0, 0.0, 0.0, 0.0], &[1.0, 0.0], &mut q);
    let query = ContextQuery {
        anchor: &q,
        prime_drive: Some(0),
        cs_scale: 0.0,
        min_impact: 0.0,
        k: 3,
    };
    // sim = 0.7·cos_S + 0.3·cos_D: row 0 → 1.0 (score 0.9), row 3 → 0.7/√2 + 0.3 ≈ 0.795
    // (0.636), row 2 → 0.3 (0.3), row 1 → 1.0 (0.3), row 5 → 0.3 (0.15); row 4 is filtered.
    let exact = exact_top_k(&view, &query);
    let ids: Vec<u32> = exact.iter().map(|e| e.0).collect();
    assert_eq!(ids[..2], [0, 3], "exact top-2 by IF·sim under the prime-drive filter");
    assert!(ids[2] == 1 || ids[2] == 2, "third is one of the two tied at 0.3");
    assert!((exact[0].1 - 0.9).abs() < 1e-5 && (exact[1].1 - 0.8 * (0.7 / 2f32.sqrt() + 0.3)).abs() < 1e-5);
    assert_eq!(exact_top_k_par(&view, &query), exact, "the all-core scan agrees");

    // A brute-force reference over every row.
    let mut brute: Vec<(u32, f32)> = (0..db.len() as u32)
        .filter(|&j| db.prime_drive(AssociationId(j)) == 0)
        .map(|j| {
            let s = xmmm_core::association::similarity(&q, db.anchor(AssociationId(j)));
            (j, view.impact(AssociationId(j)) * s)
        })
        .collect();
    brute.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    assert_eq!(recall_at_k(&exact, &brute[..3]), 1.0);

    // An arm that returns a superset in any order is re-scored to the exact answer.
    let superset = [5u32, 2, 1, 3, 0, 4].map(AssociationId);
    let got = rescore(&view, &query, &superset);
    assert_eq!(recall_at_k(&got, &exact), 1.0);
    assert!(decision_agrees(got.first().copied(), exact.first().copied()));
    // The tied alternative (1 for 2 or 2 for 1) counts as a hit.
    let tied = rescore(&view, &query, &[0u32, 3, 1].map(AssociationId));
    let other = rescore(&view, &query, &[0u32, 3, 2].map(AssociationId));
    assert_eq!(recall_at_k(&tied, &exact), 1.0);
    assert_eq!(recall_at_k(&other, &exact), 1.0);
    // Missing the best: recall 2/3, the decision disagrees.
    let miss = rescore(&view, &query, &[3u32, 1, 5].map(AssociationId));
    assert!((recall_at_k(&miss, &exact) - 2.0 / 3.0).abs() < 1e-12);
    assert!(!decision_agrees(miss.first().copied(), exact.first().copied()));
    // The other prime drive's row is filtered out even when returned.
    let wrong = rescore(&view, &query, &[4u32].map(AssociationId));
    assert!(wrong.is_empty());
    assert!(!decision_agrees(wrong.first().copied(), exact.first().copied()));
}

#[test]
fn retrieval_and_loop_tables_have_their_shape_and_exact_arms_are_exact() {
    let rec = record_experience(400, 3).expect("recording");
    let model = ExperienceModel::fit(&rec.db).expect("fit");
    let cfg = RetrievalConfig {
        sizes: vec![1_000, 10_000],
        queries: 40,
        self_probes: 40,
        inserts: 100,
        ann_max: 10_000,
        ef_sweep: vec![16, 64],
        progress: false,
        seed: 5,
        ..RetrievalConfig::default()
    };
    let bw = measure_bandwidth(16 << 20, 1);
    let report = run_retrieval(&cfg, &model, bw, None);
    assert_eq!(
        report.rows.len(),
        cfg.sizes.len() * ARMS.len(),
        "one row per size × arm"
    );
    assert_eq!(report.scans.len(), cfg.sizes.len());
    assert_eq!(
        report.ann.len(),
        cfg.sizes.len() * cfg.ef_sweep.len() * OUR_LIBS.len(),
        "one row per size × ef × our library"
    );
    assert_eq!(report.id_by_size.len(), cfg.sizes.len());
    assert_eq!(report.db_bytes.len(), cfg.sizes.len());
    // The anchors alone are 4·d bytes.
    assert!(
        report
            .db_bytes
            .iter()
            .all(|&(_, parts, _)| parts > (4 * report.width) as f64)
    );
    assert_eq!(
        report.unavailable.len() + ARMS.len() + 2,
        12,
        "every arm the issue names (USearch with three storages, and the crate's own graph in f32 and i8) is accounted for (the NGA and the NTA in their own tables)"
    );
    // The threading table: the serial step and the NTA on each backend per size up to
    // `ann_max`; the serial step scores every row of the query's prime drive, and each NTA runs
    // its K threads.
    assert_eq!(report.threading.len(), 3 * cfg.sizes.len());
    for (group, &n) in report.threading.chunks(3).zip(&cfg.sizes) {
        let [serial, ntas @ ..] = group else { unreachable!() };
        assert_eq!((serial.arm.as_str(), serial.size), ("serial step", n));
        assert_eq!(serial.queries_per_call, 1.0);
        assert!(
            serial.explored_per_call > 0.0 && serial.explored_per_call <= n as f64,
            "{serial:?}"
        );
        for (nta, arm) in ntas.iter().zip(["nta-hnsw", "nta-usearch"]) {
            assert_eq!((nta.arm.as_str(), nta.size, nta.threads), (arm, n, 100));
            assert!(nta.queries_per_call >= 1.0 && nta.queries_per_call <= 100.0, "{nta:?}");
            assert!(nta.explored_per_call >= 1.0 && nta.build_s > 0.0, "{nta:?}");
        }
        for r in group {
            assert!(
                r.p50_ms.is_finite() && r.p99_ms >= r.p50_ms && r.explored_per_s > 0.0,
                "{r:?}"
            );
        }
    }
    // The gut-feel table: serial, NGA and the S-match index per size; the serial row is the
    // reference (error 0, agreement 1); `gut_feel_table_against_a_hand_computed_sum` checks the
    // values themselves.
    assert_eq!(report.gut_feel.len(), 3 * cfg.sizes.len());
    for r in &report.gut_feel {
        assert!(r.p50_ms.is_finite() && r.p50_ms >= 0.0 && r.p99_ms >= r.p50_ms, "{r:?}");
        assert!((0.0..=1.0).contains(&r.sign_agreement), "{r:?}");
        assert!(r.err_p50 <= r.err_p99 && r.err_p99 <= r.err_max, "{r:?}");
        if r.arm == "serial" {
            assert_eq!((r.err_max, r.sign_agreement), (0.0, 1.0), "{r:?}");
        } else if r.arm == "smatch-index" {
            assert!(r.err_max <= 1e-4, "the S-match index is the serial sum: {r:?}");
            assert_eq!(r.sign_agreement, 1.0, "{r:?}");
        } else {
            assert_eq!(r.arm, "nga");
            assert!(
                r.err_max < 0.05,
                "the NGA's default gate stays near the serial sum: {r:?}"
            );
        }
    }
    for r in &report.rows {
        for v in [r.p50_us, r.p99_us, r.qps_one, r.build_s, r.insert_per_s, r.bytes_total] {
            assert!(v.is_finite() && v >= 0.0, "{}: {v}", r.arm);
        }
        for v in [
            r.recall,
            r.agreement,
            r.self_reach,
            r.certified,
            r.fallbacks,
            r.tier_proofs,
        ] {
            assert!((0.0..=1.0).contains(&v), "{}: {v}", r.arm);
        }
        assert!(r.tier_proofs <= r.certified, "{}: proofs are certificates", r.arm);
        assert!(r.bytes.anchors == (model.width() * 4) as f64);
        // Exact arms (and the NAI on the exact index, whose certificates are proofs) find the
        // exact top-k.
        if ["exact-scan", "serial", "nai-flat"].contains(&r.arm.as_str()) {
            assert_eq!(r.recall, 1.0, "{} at {}", r.arm, r.size);
            assert_eq!(r.agreement, 1.0, "{} at {}", r.arm, r.size);
        }
        if r.arm == "nai-flat" {
            assert_eq!(r.self_reach, 1.0);
        }
        // The USearch arms count their index by the library: what it stores is its vectors
        // (one i8, two f16 or four f32 bytes a coordinate, the MIPS coordinate included) plus
        // a graph, and what it has allocated is at least that.
        let stored_vectors = match r.arm.as_str() {
            "nai-usearch" => Some(2),
            "nai-usearch-f32" => Some(4),
            "nai-usearch-i8-m8" => Some(1),
            _ => None,
        };
        match stored_vectors {
            Some(b) => {
                assert_eq!(r.bytes.embeddings, ((model.width() + 1) * b) as f64, "{}", r.arm);
                assert!(r.bytes.index_graph > 0.0, "{}: a graph is stored", r.arm);
                let allocated = r.index_allocated.expect("USearch counts its allocation");
                assert!(allocated >= r.bytes.embeddings + r.bytes.index_graph, "{}", r.arm);
            }
            // The scans hold no index (an NAI on another backend reports its count only while
            // everything it holds is in its flat segment or flat index).
            None if ["exact-scan", "serial"].contains(&r.arm.as_str()) => {
                assert!(r.index_allocated.is_none(), "{}", r.arm);
            }
            None => {}
        }
        assert!(r.insert_p50_us > 0.0 && r.insert_p50_us.is_finite(), "{}", r.arm);
    }
    for a in &report.ann {
        assert!((0.0..=1.0).contains(&a.recall10));
    }
    assert!(ratios(&report.ann, &[0.9]).is_empty(), "no peers ran");
    let md = retrieval_markdown(&report, &[]);
    assert!(md.contains("| 10000 | nai-hnsw |") && md.contains("| 10000 | nai-trained |"));
    assert!(!md.contains("not available"), "every retrieval arm ran");
    assert_eq!(
        xmmm_evals::bench::report::csv_lines(&report.rows).len(),
        report.rows.len() + 1
    );

    let lcfg = LoopConfig {
        sizes: vec![1_000],
        cycles: 30,
        check_nearest: true,
        ..LoopConfig::default()
    };
    let rows = run_loop(&lcfg, &rec, &model, &mut |_| {}).expect("loop");
    let agents: Vec<&str> = rows.iter().map(|r| r.agent.as_str()).collect();
    assert_eq!(agents, ["serial", "hybrid", "hybrid-smatch"]);
    assert!((0.0..=1.0).contains(&rows[1].agreement));
    // The S-match index is the serial gut feel: with the NAI's exact answers and the NTA's
    // rescored candidates, this hybrid decides as the serial agent does.
    assert_eq!(rows[2].agreement, 1.0, "{:?}", rows[2]);
    assert!(rows.iter().all(|r| r.p50_ms > 0.0 && r.cycles_per_s > 0.0));
    // The serial agent has no threading plane; a hybrid's share is a fraction of its cycles.
    assert_eq!(rows[0].threading_share, 0.0);
    assert_eq!(rows[0].nai_per_cycle, [0.0; 3]);
    for r in &rows[1..] {
        let [queries, searches, fallbacks] = r.nai_per_cycle;
        // Every query searches at least once; a fallback is one of the queries.
        assert!(queries > 0.0 && searches >= queries && fallbacks <= queries, "{r:?}");
    }
    assert!(
        rows[1..].iter().all(|r| (0.0..=1.0).contains(&r.threading_share)),
        "{rows:?}"
    );
    // Every hybrid lookup was checked against the exact scan; at 10³ the NAI's parts are small
    // enough to scan, so each answer is the exact one.
    assert_eq!(rows[0].nearest_checked, [0, 0]);
    for r in &rows[1..] {
        let [checked, same] = r.nearest_checked;
        assert!(checked > 0 && same == checked, "{r:?}");
    }
    let md = loop_markdown(&rows, rec.seconds_per_cycle);
    assert!(
        md.contains("| 1000 | hybrid |") && md.contains("lookups checked"),
        "{md}"
    );
    // `--hybrids` names what it refuses.
    let parse = xmmm_evals::bench::cli::parse_hybrids;
    assert_eq!(parse(" smatch-index ,nga").unwrap().len(), 2);
    let storage = xmmm_evals::bench::cli::parse_storage("f8").unwrap_err().to_string();
    assert!(storage.contains("--nai-storage") && storage.contains("`f8`") && storage.contains("i8"));
    let msg = parse("nga,attention").unwrap_err().to_string();
    assert!(
        msg.contains("--hybrids") && msg.contains("attention") && msg.contains("smatch-index"),
        "{msg}"
    );
}

/// The gut-feel table on a database whose S3.3 sum is known by hand: rows at sensory cosine 1,
/// 0.707 and 0 to the query (threshold 0.6), IF 0.9 / 0.5 / 1.0, autonomic 0.5 / −1 / −1, so
/// GF = (0.9²·0.5 − 0.5²) / (0.9 + 0.5) = 0.1107; the NGA's error is |GF_NGA − GF|.
#[test]
fn gut_feel_table_against_a_hand_computed_sum() {
    let mut db = AssociationDb::new(4, 2, 0.7);
    let (mut a, emotions) = (Vec::new(), [0.0; 4]);
    for (s, f, autonomic) in [
        ([1.0, 0.0, 0.0, 0.0], 0.9, 0.5),
        ([1.0, 1.0, 0.0, 0.0], 0.5, -1.0),
        ([0.0, 1.0, 0.0, 0.0], 1.0, -1.0),
    ] {
        db.build_anchor(&s, &[1.0, 0.0], &mut a);
        let snap = Snapshot {
            anchor: &a,
            action: MotorAction::ALL[0],
            prime_drive: 0,
            autonomic,
            emotions: &emotions,
        };
        db.insert(&snap, f, 0.0, 0, 0, Origin::Experience);
    }
    let decay = DecayTable::new(&Params::default());
    let mut q = Vec::new();
    db.build_anchor(&[1.0, 0.0, 0.0, 0.0], &[1.0, 0.0], &mut q);
    let rows = measure_gut_feel(
        &db,
        &decay,
        &[BenchQuery {
            anchor: q,
            prime_drive: Some(0),
        }],
    );
    let [serial, nga, smatch] = &rows[..] else {
        panic!("three rows: {rows:?}")
    };
    assert_eq!(
        (serial.arm.as_str(), nga.arm.as_str(), smatch.arm.as_str()),
        ("serial", "nga", "smatch-index")
    );
    let want = (0.81 * 0.5 - 0.25) / 1.4;
    assert!(
        (smatch.mean_gf - want).abs() < 1e-5,
        "S-match index GF {} against {want}",
        smatch.mean_gf
    );
    assert!(
        (serial.mean_gf - want).abs() < 1e-5,
        "serial GF {} against {want}",
        serial.mean_gf
    );
    assert_eq!((serial.err_max, serial.sign_agreement), (0.0, 1.0));
    assert!(
        (nga.err_max - (nga.mean_gf - serial.mean_gf).abs()).abs() < 1e-9,
        "{nga:?}"
    );
    assert!(nga.err_max < 0.1, "the NGA's soft gate stays near the sum: {nga:?}");
    assert_eq!(nga.sign_agreement, 1.0, "{nga:?}");
}

/// `evals/scenarios/troopy-d64.toml` (the benchmark's `--scenario` for the memory budget) parses
/// and records anchors of width 64: five camera rays × eight colours, twelve other sensory
/// channels and twelve drives.
#[test]
fn the_d64_scenario_records_anchors_of_width_64() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/troopy-d64.toml");
    let scenario = xmmm_evals::Scenario::from_file(&path).expect("the d = 64 scenario parses");
    let rec = xmmm_evals::bench::data::record_scenario(scenario, 200, 1).expect("recording");
    assert_eq!(rec.db.width(), 64);
    assert!(!rec.db.is_empty(), "the agent stored experience");
    let model = ExperienceModel::fit(&rec.db).expect("fit");
    assert_eq!(model.width(), 64);
}

/// The sweep's base vectors are the database's distinct anchors, first occurrences in row
/// order, and its streamed exact top 10 is the brute-force one (every product sorted, ties to
/// the lower id), here on the base twice over so that every score ties.
#[test]
fn the_sweeps_base_and_truth_are_the_brute_force_ones() {
    use xmmm_core::association::dot;
    use xmmm_evals::bench::retrieval::{distinct_vectors, exact_ip};
    let rec = record_experience(400, 3).expect("recording");
    let model = ExperienceModel::fit(&rec.db).expect("fit");
    let db = model.database(3_000, 5);
    let bits = |r: &[f32]| r.iter().map(|v| v.to_bits()).collect::<Vec<u32>>();
    let mut seen = std::collections::BTreeSet::new();
    let reference: Vec<Vec<f32>> = db
        .anchors()
        .chunks_exact(db.width())
        .filter(|r| seen.insert(bits(r)))
        .map(<[f32]>::to_vec)
        .collect();
    assert_eq!(distinct_vectors(&db), reference);
    let twice = [reference.clone(), reference].concat();
    let queries: Vec<Vec<f32>> = model.queries(20, 6).into_iter().map(|q| q.anchor).collect();
    for (q, got) in queries.iter().zip(exact_ip(&twice, &queries, 10)) {
        let mut all: Vec<(u32, f32)> = twice.iter().enumerate().map(|(i, b)| (i as u32, dot(q, b))).collect();
        all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        all.truncate(10);
        assert_eq!(got, all);
    }
}

/// `ann_shuffle` hands every index (ours and, through the exporter, the peers) one seeded
/// permutation of the same distinct anchors: the same vectors in another order, the exact top
/// 10 of each query the same vectors at the same inner products, and the same permutation on
/// every run.
#[test]
fn the_shuffled_sweep_hands_out_a_permutation_of_the_same_vectors() {
    use xmmm_evals::bench::retrieval::index_level;
    let rec = record_experience(400, 3).expect("recording");
    let model = ExperienceModel::fit(&rec.db).expect("fit");
    let db = model.database(2_000, 9);
    let queries = model.queries(20, 10);
    type Seen = (Vec<Vec<f32>>, Vec<Vec<(u32, f32)>>);
    let handed = |shuffle: bool| -> Seen {
        let cfg = RetrievalConfig {
            ef_sweep: vec![16],
            ann_libs: vec!["graph".into()],
            ann_shuffle: shuffle,
            self_probes: 10,
            progress: false,
            ..RetrievalConfig::default()
        };
        let seen = std::cell::RefCell::new(None);
        let export = |_n: usize, base: &[Vec<f32>], _q: &[Vec<f32>], t: &[Vec<(u32, f32)>], _p: &[u32]| {
            *seen.borrow_mut() = Some((base.to_vec(), t.to_vec()));
            Vec::new()
        };
        let rows = index_level(&db, &queries, &cfg, Some(&export));
        assert_eq!(rows.len(), 1, "one row: the graph at ef = 16");
        assert!(rows[0].recall10 > 0.5, "recall {}", rows[0].recall10);
        seen.into_inner().expect("the exporter was called")
    };
    let (base, truth) = handed(false);
    let (shuffled, shuffled_truth) = handed(true);
    assert_eq!(handed(true).0, shuffled, "the same permutation every run");
    assert_ne!(base, shuffled, "another order");
    let sorted = |v: &[Vec<f32>]| {
        let mut v: Vec<Vec<u32>> = v.iter().map(|x| x.iter().map(|f| f.to_bits()).collect()).collect();
        v.sort();
        v
    };
    assert_eq!(sorted(&base), sorted(&shuffled), "the same vectors");
    for (t, s) in truth.iter().zip(&shuffled_truth) {
        let sims = |t: &[(u32, f32)]| t.iter().map(|x| x.1).collect::<Vec<_>>();
        assert_eq!(sims(t), sims(s), "the same exact top 10");
        for (&(i, si), &(j, _)) in t.iter().zip(s) {
            if t.iter().filter(|x| x.1 == si).count() == 1 {
                assert_eq!(
                    base[i as usize], shuffled[j as usize],
                    "an untied neighbour is the same vector"
                );
            }
        }
    }
}
