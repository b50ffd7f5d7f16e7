//! One test body, run for every retrieval arm (STYLE "a simple reference path beside every
//! fast path"): the serial reference, the NAI on each backend (flat, HNSW, USearch with f16
//! storage and with i8 storage in a graph of M = 8), the NGA
//! (the CPU kernel, and the candle pass on the CPU device),
//! the NTA on each approximate backend (HNSW, USearch), and the NAI with the NTA. For each arm:
//!
//! 1. **Decision agreement** at default settings: a serial agent and an agent with the arm's
//!    planes see the same percepts of the core's scripted corridor world (driven by the serial
//!    agent's actions, tutor on for the first half); their prime drive agrees on ≥ 99 % of
//!    cycles (the NGA's criterion, S4 Step 2), and for the other arms also the action and its
//!    source.
//! 2. At |A| = 10⁴ and 10⁵ (clustered synthetic databases): the arm's own quality measure
//!    against the exact reference — recall@10 of the exact top-10 (NAI: candidates; NTA: the
//!    approximate NTA against the same NTA on the exact flat index), the decision agreement
//!    (the exact best candidate returned), self-reachability (an association is found by its
//!    own anchor), and for the NGA the GF error against the serial S-match sum.
//!
//! The figures are printed (`--nocapture`) and recorded in docs/planes.md.

#[path = "../../core/tests/common/mod.rs"]
mod common;

use common::{LineTutor, LineWorld, agent};
use xmmm_core::Params;
use xmmm_core::agent::Planes;
use xmmm_core::association::{AssociationDb, AssociationId, DecayTable, dot};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, GutFeel, SerialScan, Threading};
use xmmm_models::attention::{DType, Device};
use xmmm_planes::synth::{Synth, SynthSpec};
use xmmm_planes::{Nai, NaiConfig, Nga, NgaConfig, NgaDevice, Nta, NtaConfig, Storage, UsearchParams, VectorIndex};

/// The NAI's configuration with USearch storing i8 codes in a graph of M = 8.
fn nai_i8_config() -> NaiConfig {
    let c = NaiConfig::default();
    NaiConfig {
        usearch: UsearchParams {
            storage: Storage::I8,
            connectivity: 8,
            ..c.usearch
        },
        ..c
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Arm {
    Serial,
    NaiFlat,
    NaiHnsw,
    NaiUsearch,
    /// The NAI on USearch with i8 storage and M = 8 (the memory-budget configuration).
    NaiUsearchI8,
    Nga,
    NgaDevice,
    Nta,
    NtaUsearch,
    NaiHnswNta,
}

/// The NGA in candle on the CPU, with f16 keys like the CPU kernel's.
fn nga_device() -> NgaDevice {
    NgaDevice::new(NgaConfig::default(), Device::Cpu, DType::F16).expect("the sigmoid gate")
}

fn planes(arm: Arm) -> Planes {
    let nai_hnsw = || -> Box<dyn CandidateRetrieval + Send> { Box::new(Nai::hnsw(NaiConfig::default())) };
    match arm {
        Arm::Serial => Planes::default(),
        Arm::NaiFlat => Planes {
            retrieval: Some(Box::new(Nai::flat(NaiConfig::default()))),
            ..Planes::default()
        },
        Arm::NaiHnsw => Planes {
            retrieval: Some(nai_hnsw()),
            ..Planes::default()
        },
        Arm::NaiUsearch => Planes {
            retrieval: Some(Box::new(Nai::usearch(NaiConfig::default()))),
            ..Planes::default()
        },
        Arm::NaiUsearchI8 => Planes {
            retrieval: Some(Box::new(Nai::usearch(nai_i8_config()))),
            ..Planes::default()
        },
        Arm::Nga => Planes {
            gut_feel: Some(Box::new(Nga::new(NgaConfig::default()))),
            ..Planes::default()
        },
        Arm::NgaDevice => Planes {
            gut_feel: Some(Box::new(nga_device())),
            ..Planes::default()
        },
        Arm::Nta => Planes {
            threading: Some(Box::new(Nta::hnsw(NtaConfig::default()))),
            ..Planes::default()
        },
        Arm::NtaUsearch => Planes {
            threading: Some(Box::new(Nta::usearch(NtaConfig::default()))),
            ..Planes::default()
        },
        Arm::NaiHnswNta => Planes {
            retrieval: Some(nai_hnsw()),
            threading: Some(Box::new(Nta::hnsw(NtaConfig::default()))),
            ..Planes::default()
        },
    }
}

/// Lockstep run: (cycles where PD, action and source agree, cycles where PD agrees, cycles,
/// |GF error| per cycle).
fn lockstep(arm: Arm, cycles: usize, seed: u64) -> (usize, usize, usize, Vec<f32>) {
    let mut world = LineWorld::new(12, 6, Some(9), Some(1));
    let mut serial = agent(Params::default(), &world, 0.6, 0.4, seed);
    let mut hybrid = agent(Params::default(), &world, 0.6, 0.4, seed);
    hybrid.set_planes(planes(arm));
    let (mut agree, mut agree_pd) = (0, 0);
    let mut gf_err = Vec::with_capacity(cycles);
    for t in 0..cycles {
        let percept = world.percept();
        let tutor = |w: &LineWorld| LineTutor {
            pos: w.pos,
            food: w.food,
            water: w.water,
            enabled: t < cycles / 2,
        };
        let a = serial.step(&percept, &mut tutor(&world)).expect("step").clone();
        let b = hybrid.step(&percept, &mut tutor(&world)).expect("step").clone();
        agree_pd += usize::from(a.prime_drive == b.prime_drive);
        agree += usize::from(a.prime_drive == b.prime_drive && a.action == b.action && a.source == b.source);
        gf_err.push((a.gut_feel - b.gut_feel).abs());
        world.act(a.action);
    }
    (agree, agree_pd, cycles, gf_err)
}

fn pct(v: &mut [f32], p: f64) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f32::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

/// What the synthetic check measured.
#[derive(Debug, Default)]
struct Quality {
    recall: f64,
    agreement: f64,
    self_reach: f64,
    gf_p50: f32,
    gf_p99: f32,
    gf_max: f32,
}

fn exact_best(view: &AssociationView<'_>, q: &ContextQuery<'_>, ids: &[AssociationId]) -> Option<u32> {
    let db = view.db();
    ids.iter()
        .filter(|a| a.index() < db.len())
        .filter_map(|&a| {
            let sim = dot(q.anchor, db.anchor(a)).clamp(0.0, 1.0);
            let f = view.impact(a);
            let ok = q.prime_drive.is_none_or(|pd| db.prime_drive(a) == pd)
                && f >= q.min_impact
                && sim >= db.correlation_sensitivity(a) * q.cs_scale;
            ok.then_some((f * sim, a.0))
        })
        .max_by(|x, y| x.0.total_cmp(&y.0).then(y.1.cmp(&x.1)))
        .map(|x| x.1)
}

fn same_anchor(db: &AssociationDb, i: u32, j: u32) -> bool {
    db.anchor(AssociationId(i)) == db.anchor(AssociationId(j))
}

fn synthetic(arm: Arm, n: usize, queries: usize) -> Quality {
    let mut synth = Synth::new(SynthSpec::default(), 11);
    let mut db = synth.empty_db();
    synth.fill(&mut db, n);
    let decay = DecayTable::new(&Params::default());
    let view = AssociationView::new(&db, &decay, 0, 1000);
    let mut serial = SerialScan::new();
    let anchors: Vec<Vec<f32>> = (0..queries).map(|_| synth.anchor(&db)).collect();
    let probes: Vec<u32> = (0..200).map(|i| ((i * 7919 + 13) % n) as u32).collect();
    let mut quality = Quality::default();
    match arm {
        Arm::Serial | Arm::NaiFlat | Arm::NaiHnsw | Arm::NaiUsearch | Arm::NaiUsearchI8 => {
            let mut plane: Box<dyn CandidateRetrieval> = match arm {
                Arm::Serial => Box::new(SerialScan::new()),
                Arm::NaiFlat => Box::new(Nai::flat(NaiConfig::default())),
                Arm::NaiUsearch => Box::new(Nai::usearch(NaiConfig::default())),
                Arm::NaiUsearchI8 => Box::new(Nai::usearch(nai_i8_config())),
                _ => Box::new(Nai::hnsw(NaiConfig::default())),
            };
            let (mut hit, mut total, mut agree) = (0usize, 0usize, 0usize);
            for (i, a) in anchors.iter().enumerate() {
                let q = ContextQuery {
                    anchor: a,
                    prime_drive: Some((i % 4) as u8),
                    cs_scale: 0.5,
                    min_impact: 0.05,
                    k: 10,
                };
                let (mut exact, mut got) = (Vec::new(), Vec::new());
                serial.candidates(&view, &q, &mut exact);
                plane.candidates(&view, &q, &mut got);
                total += exact.len();
                hit += exact.iter().filter(|x| got.contains(x)).count();
                agree += usize::from(exact_best(&view, &q, &exact) == exact_best(&view, &q, &got));
            }
            quality.recall = hit as f64 / total.max(1) as f64;
            quality.agreement = agree as f64 / queries as f64;
            let mut reach = 0;
            for &j in &probes {
                let id = AssociationId(j);
                let found = plane.nearest(&view, db.anchor(id), db.prime_drive(id), db.action(id) as u8, 0.999);
                reach +=
                    usize::from(found.is_some_and(|f| f.0 == j || same_anchor(&db, f.0, j)) || !db.is_modifiable(id));
            }
            quality.self_reach = reach as f64 / probes.len() as f64;
        }
        Arm::Nga | Arm::NgaDevice => {
            let mut nga: Box<dyn GutFeel> = if arm == Arm::Nga {
                Box::new(Nga::new(NgaConfig::default()))
            } else {
                Box::new(nga_device())
            };
            let ws = db.sensory_width();
            let mut err: Vec<f32> = anchors
                .iter()
                .map(|a| (nga.gut_feel(&view, &a[..ws], 0.6) - serial.gut_feel(&view, &a[..ws], 0.6)).abs())
                .collect();
            quality.agreement = err.iter().filter(|&&e| e <= 0.02).count() as f64 / err.len() as f64;
            quality.gf_p50 = pct(&mut err, 0.5);
            quality.gf_p99 = pct(&mut err, 0.99);
            quality.gf_max = pct(&mut err, 1.0);
            quality.recall = 1.0;
            quality.self_reach = 1.0;
        }
        Arm::Nta | Arm::NaiHnswNta => {
            quality = nta_quality(Nta::hnsw(NtaConfig::default()), &db, &view, &anchors, &probes, n);
        }
        Arm::NtaUsearch => {
            quality = nta_quality(Nta::usearch(NtaConfig::default()), &db, &view, &anchors, &probes, n);
        }
    }
    quality
}

/// The NTA's synthetic quality: its threads against the same NTA on the exact flat index.
fn nta_quality<I: VectorIndex + Send + Sync>(
    mut approx: Nta<I>,
    db: &AssociationDb,
    view: &AssociationView<'_>,
    anchors: &[Vec<f32>],
    probes: &[u32],
    n: usize,
) -> Quality {
    let mut serial = SerialScan::new();
    let mut quality = Quality::default();
    let mut exact = Nta::flat(*approx.config());
    let (mut hit, mut total, mut agree) = (0usize, 0usize, 0usize);
    let nq = if n > 50_000 { 15 } else { 40 };
    for (i, a) in anchors.iter().take(nq).enumerate() {
        let q = ContextQuery {
            anchor: a,
            prime_drive: Some((i % 4) as u8),
            cs_scale: 0.5,
            min_impact: 0.05,
            k: 10,
        };
        // The seeds: the Threading Cache a directed query would leave (its exact top-10).
        let mut seeds = Vec::new();
        serial.candidates(view, &q, &mut seeds);
        let (mut want, mut got) = (Vec::new(), Vec::new());
        exact.thread(view, &seeds, &q, &mut want);
        approx.thread(view, &seeds, &q, &mut got);
        total += want.len();
        hit += want.iter().filter(|x| got.contains(x)).count();
        agree += usize::from(exact_best(view, &q, &want) == exact_best(view, &q, &got));
    }
    quality.recall = hit as f64 / total.max(1) as f64;
    quality.agreement = agree as f64 / nq as f64;
    let mut reach = 0;
    for &j in probes {
        let id = AssociationId(j);
        let found = approx.similar(db, db.anchor(id), Some(db.prime_drive(id)), 10);
        reach += usize::from(found.iter().any(|f| f.0 == j || same_anchor(db, f.0, j)));
    }
    quality.self_reach = reach as f64 / probes.len() as f64;
    quality
}

fn check(arm: Arm) {
    let (agree, agree_pd, cycles, mut gf) = lockstep(arm, 2000, 7);
    eprintln!(
        "{arm:?}: corridor lockstep {cycles} cycles: PD+action+source agree {:.4}, PD agree {:.4}; \
         |GF error| p50 {:.2e} p99 {:.2e} max {:.2e}",
        agree as f64 / cycles as f64,
        agree_pd as f64 / cycles as f64,
        pct(&mut gf, 0.5),
        pct(&mut gf, 0.99),
        pct(&mut gf, 1.0),
    );
    // The decision each plane can affect: the NGA's output enters only the Body Map's AS row,
    // so its decision is the prime drive (S4 Step 2); the others', the action and its source.
    assert!(
        agree_pd as f64 >= 0.99 * cycles as f64,
        "{arm:?}: PD agreement {agree_pd}/{cycles}"
    );
    if arm != Arm::Nga && arm != Arm::NgaDevice {
        assert!(
            agree as f64 >= 0.99 * cycles as f64,
            "{arm:?}: decision agreement {agree}/{cycles}"
        );
    }
    if arm == Arm::NaiHnswNta {
        // Its synthetic halves are `arm_nai_hnsw`'s and `arm_nta`'s.
        return;
    }
    for (n, queries) in [(10_000, 200), (100_000, 100)] {
        // USearch adds a large batch from rayon tasks, so its graph depends on thread timing
        // (`UsearchParams::parallel_batch`); in a one-thread pool the adds run in order and the
        // check is deterministic. (With the parallel build the NTA agreed on 15 of 15 queries at 10⁵
        // alone and on 14 of 15 once under a loaded CI run, 25 Dec 2026.)
        let q = if matches!(arm, Arm::NaiUsearch | Arm::NaiUsearchI8 | Arm::NtaUsearch) {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .expect("a one-thread pool")
                .install(|| synthetic(arm, n, queries))
        } else {
            synthetic(arm, n, queries)
        };
        eprintln!("{arm:?}: |A| = {n}: {q:?}");
        assert!(q.recall >= 0.95, "{arm:?} at {n}: recall@10 {}", q.recall);
        assert!(
            q.agreement >= 0.95,
            "{arm:?} at {n}: decision agreement {}",
            q.agreement
        );
        assert!(
            q.self_reach >= 0.97,
            "{arm:?} at {n}: self-reachability {}",
            q.self_reach
        );
        if arm == Arm::Serial || arm == Arm::NaiFlat {
            assert_eq!(q.recall, 1.0, "{arm:?}: an exact arm misses");
        }
    }
}

#[test]
fn arm_serial() {
    check(Arm::Serial);
}

#[test]
fn arm_nai_flat() {
    check(Arm::NaiFlat);
}

#[test]
fn arm_nai_hnsw() {
    check(Arm::NaiHnsw);
}

#[test]
fn arm_nga() {
    check(Arm::Nga);
}

#[test]
fn arm_nga_device() {
    check(Arm::NgaDevice);
}

#[test]
fn arm_nta() {
    check(Arm::Nta);
}

#[test]
fn arm_nai_usearch() {
    check(Arm::NaiUsearch);
}

#[test]
fn arm_nai_usearch_i8() {
    check(Arm::NaiUsearchI8);
}

#[test]
fn arm_nta_usearch() {
    check(Arm::NtaUsearch);
}

#[test]
fn arm_nai_hnsw_with_nta() {
    check(Arm::NaiHnswNta);
}

/// The device NGA with the threshold gate on f32 keys is the serial S-match sum (up to the
/// summation order), also after the database grows between calls; the softmax gate, which has
/// no tensor form here, is refused.
#[test]
fn nga_device_threshold_gate_on_f32_keys_is_the_serial_sum() {
    let mut synth = Synth::new(SynthSpec::default(), 5);
    let mut db = synth.empty_db();
    synth.fill(&mut db, 20_000);
    let decay = DecayTable::new(&Params::default());
    let config = NgaConfig {
        gate: xmmm_planes::Gate::Threshold,
        ..NgaConfig::default()
    };
    let mut device = NgaDevice::new(config, Device::Cpu, DType::F32).expect("threshold gate");
    let mut serial = SerialScan::new();
    let ws = db.sensory_width();
    let mut matched = 0;
    for round in 0..3 {
        let view = AssociationView::new(&db, &decay, 0, 1000);
        for _ in 0..20 {
            let a = synth.anchor(&db);
            let (got, want) = (
                device.gut_feel(&view, &a[..ws], 0.6),
                serial.gut_feel(&view, &a[..ws], 0.6),
            );
            assert!((got - want).abs() < 1e-4, "round {round}: {got} against {want}");
            matched += usize::from(want != 0.0);
        }
        assert_eq!(device.len(), db.len());
        synth.fill(&mut db, 3_000);
    }
    assert!(matched > 10, "the queries must match something ({matched} of 60 did)");
    let softmax = NgaConfig {
        gate: xmmm_planes::Gate::Softmax {
            temperature: 0.05,
            sink: 1e-4,
        },
        ..NgaConfig::default()
    };
    assert!(NgaDevice::new(softmax, Device::Cpu, DType::F32).is_err());
}
