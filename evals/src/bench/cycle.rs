//! `xmmm bench loop`: one full logic-loop cycle (`Agent::step`: sensing, drives, gut feel,
//! emotions, BSOR, Body Map, Linking, recall and threading, motion, satiation, store) against
//! |A|, for the serial agent and the hybrid agent (the same agent with the planes this build
//! has), on the same recorded percepts.
//!
//! Both agents start from the recorded agent's end state holding the same benchmark database,
//! and step through the recorded percept sequence with no tutor, so their decisions can be
//! compared cycle by cycle (the action and its source, [`decision`]). The first cycle of
//! each (the hybrid's index build) is timed apart as the warm-up. Two hybrids by default: the
//! S4 planes (NAI + NGA + NTA) and the same with the S-match index for gut feel.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use serde::Serialize;
use xmmm_core::agent::CycleRecord;
use xmmm_core::association::AssociationId;
use xmmm_core::motion::ActionSource;
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, GutFeel, Recall, exact_nearest};
use xmmm_core::world::NoTutor;
use xmmm_core::{Agent, Planes};
use xmmm_planes::nai::NaiCounters;
use xmmm_planes::{
    HnswParams, Nai, NaiConfig, Nga, NgaConfig, Nta, NtaConfig, NtaCounters, SMatchConfig, SMatchIndex, Storage,
    UsearchParams,
};

use super::data::{ExperienceModel, Recording};
use super::machine::rss_bytes;
use super::stats::{median, percentile};
use crate::error::EvalError;

/// The paper's logic-loop budget per cycle, ms.
pub const BUDGET_MS: f64 = 100.0;
/// The paper's measured cycle at |A| = 10⁴, ms.
pub const PAPER_MS_AT_1E4: f64 = 8.0;

/// Settings.
#[derive(Debug, Clone, Serialize)]
pub struct LoopConfig {
    /// |A| values.
    pub sizes: Vec<usize>,
    /// Timed cycles per size and agent.
    pub cycles: usize,
    /// Graph parameters of the hybrid's NAI and NTA (M, ef at construction and at search).
    #[serde(skip)]
    pub hnsw: HnswParams,
    /// How the NAI stores its vectors (the NTA keeps f32, [`NtaConfig`]'s default).
    #[serde(skip)]
    pub nai_storage: Storage,
    /// The hybrids to run, by their gut feel.
    pub hybrids: Vec<HybridGut>,
    /// Check every store-or-update lookup of the hybrids' NAI against the exact scan
    /// ([`LoopRow::nearest_checked`]); the scan is then inside the timed learning stage, so
    /// the timings of a checked run are not the agent's.
    pub check_nearest: bool,
    /// Seed.
    pub seed: u64,
}

impl Default for LoopConfig {
    fn default() -> Self {
        Self {
            sizes: vec![1_000, 10_000, 100_000, 1_000_000],
            cycles: 300,
            hnsw: HnswParams::default(),
            nai_storage: Storage::F16,
            hybrids: vec![HybridGut::Nga, HybridGut::SMatchIndex],
            check_nearest: false,
            seed: 1,
        }
    }
}

/// One size × agent.
#[derive(Debug, Clone, Serialize)]
pub struct LoopRow {
    /// |A| at the start.
    pub size: usize,
    /// "serial", "hybrid" (NAI + NGA + NTA) or "hybrid-smatch" (NAI + S-match index + NTA).
    pub agent: String,
    /// The planes the agent has.
    pub planes: String,
    /// Cycle time p50, ms.
    pub p50_ms: f64,
    /// Cycle time p99, ms.
    pub p99_ms: f64,
    /// Mean cycle time, ms.
    pub mean_ms: f64,
    /// Cycles per second (1 / mean).
    pub cycles_per_s: f64,
    /// Median per-stage times, ms: drives, gut feel, emotion+Linking, retrieval, learning.
    pub stages_ms: [f64; 5],
    /// Per-stage p99, ms (same order): which stage the cycle's tail comes from.
    pub stages_p99_ms: [f64; 5],
    /// The first cycle (the hybrid builds its index here), s.
    pub warmup_s: f64,
    /// Fraction of cycles whose decision ([`decision`]: action and source) equals the serial
    /// agent's (serial: 1).
    pub agreement: f64,
    /// Resident growth while the agent was built and warmed, MB.
    pub rss_mb: f64,
    /// Fraction of cycles (warm-up included) that called the threading plane: the core
    /// threads only beside an approximate retrieval answer (spec-notes §30); serial: 0.
    pub threading_share: f64,
    /// The NAI's work per cycle (warm-up included; serial: zeros): `candidates` queries, index
    /// searches (each widening is one more), and queries answered by the exact fallback.
    pub nai_per_cycle: [f64; 3],
    /// The NAI's store-or-update lookups per cycle (warm-up included; serial: zeros):
    /// `nearest` calls, their index searches, the calls that returned the best match found
    /// at the widening limit (uncertified), and those answered by the exact scan.
    pub nearest_per_cycle: [f64; 4],
    /// With [`LoopConfig::check_nearest`]: the NAI's `nearest` answers checked against the
    /// exact scan, and how many were the same association (zeros otherwise).
    pub nearest_checked: [u64; 2],
    /// Every timed cycle (for `loop-cycles.csv`; not in the row's JSON or CSV).
    #[serde(skip)]
    pub cycles: Vec<CycleTime>,
}

/// One timed cycle of one agent, ms.
#[derive(Debug, Clone, Serialize)]
pub struct CycleTime {
    /// |A| at the start.
    pub size: usize,
    /// The agent label.
    pub agent: String,
    /// The cycle's index among the timed ones.
    pub cycle: usize,
    /// The whole cycle.
    pub total_ms: f64,
    /// Drives.
    pub drives_ms: f64,
    /// Gut feel.
    pub gut_feel_ms: f64,
    /// Emotion and Linking.
    pub emotion_ms: f64,
    /// Retrieval.
    pub retrieval_ms: f64,
    /// Learning (motion, satiation, store-or-update).
    pub learning_ms: f64,
}

/// Shared counters of a hybrid's planes, readable after they are boxed into the agent.
pub struct PlaneCounters {
    /// The NAI's.
    pub nai: Arc<NaiCounters>,
    /// The NTA's.
    pub nta: Arc<NtaCounters>,
    /// The store-or-update checks, when the retrieval plane is wrapped in a [`CheckedNearest`]
    /// (zeros otherwise).
    pub nearest_check: Arc<NearestCheck>,
}

/// How many store-or-update answers a [`CheckedNearest`] compared, and how many were equal.
#[derive(Debug, Default)]
pub struct NearestCheck {
    calls: AtomicU64,
    equal: AtomicU64,
}

impl NearestCheck {
    /// `[compared, equal]`.
    pub fn get(&self) -> [u64; 2] {
        [self.calls.load(Ordering::Relaxed), self.equal.load(Ordering::Relaxed)]
    }
}

/// A retrieval plane whose every `nearest` answer is compared with [`exact_nearest`] (and
/// returned as the plane gave it, so the agent runs as it would unchecked).
pub struct CheckedNearest {
    inner: Box<dyn CandidateRetrieval + Send>,
    check: Arc<NearestCheck>,
}

impl CheckedNearest {
    /// Check `inner`'s lookups, counting in `check`.
    pub fn new(inner: Box<dyn CandidateRetrieval + Send>, check: Arc<NearestCheck>) -> Self {
        Self { inner, check }
    }
}

impl CandidateRetrieval for CheckedNearest {
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        self.inner.candidates(view, query, out)
    }

    fn nearest(
        &mut self,
        view: &AssociationView<'_>,
        anchor: &[f32],
        prime_drive: u8,
        action: u8,
        min_similarity: f32,
    ) -> Option<AssociationId> {
        let got = self.inner.nearest(view, anchor, prime_drive, action, min_similarity);
        let want = exact_nearest(view, anchor, prime_drive, action, min_similarity);
        self.check.calls.fetch_add(1, Ordering::Relaxed);
        self.check.equal.fetch_add(u64::from(got == want), Ordering::Relaxed);
        got
    }

    fn name(&self) -> &'static str {
        self.inner.name()
    }
}

/// A hybrid agent's gut feel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum HybridGut {
    /// Plane 2 as S4 has it, the NGA (agent label `hybrid`).
    Nga,
    /// The S-match index, the serial sum exactly (agent label `hybrid-smatch`).
    SMatchIndex,
}

impl HybridGut {
    /// The agent's label in the tables.
    pub fn agent(self) -> &'static str {
        match self {
            HybridGut::Nga => "hybrid",
            HybridGut::SMatchIndex => "hybrid-smatch",
        }
    }

    /// Parse a `--hybrids` item (`nga` or `smatch-index`).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "nga" => Some(HybridGut::Nga),
            "smatch-index" => Some(HybridGut::SMatchIndex),
            _ => None,
        }
    }
}

/// A cycle's decision, for agreement between agents: the action and its source (which
/// association, reflex, …), without the source's score, whose last bits follow every rounding
/// difference in the IFs the two agents have reinforced.
pub fn decision(r: &CycleRecord) -> String {
    match &r.source {
        ActionSource::Learned { association, .. } => format!("{:?}/learned {}", r.action, association.0),
        other => format!("{:?}/{other:?}", r.action),
    }
}

/// A hybrid agent's planes, and their names: the planes a scenario with `retrieval = "nai"`,
/// `gut_feel = "nga"` (or `"smatch-index"`, as `gut` says) and `threading = "nta"` gets by
/// default (the NAI on USearch with `nai_storage`, f16 by default, and the NTA on USearch f32,
/// both with the graph parameters `hnsw`, room reserved for `capacity` associations).
pub fn hybrid_planes(
    hnsw: HnswParams,
    nai_storage: Storage,
    capacity: usize,
    gut: HybridGut,
) -> (Planes, String, PlaneCounters) {
    let graph = |p: UsearchParams| UsearchParams {
        connectivity: hnsw.max_connections,
        expansion_add: hnsw.ef_construction,
        capacity: capacity.max(1),
        ..p
    };
    let nai = Nai::usearch(NaiConfig {
        usearch: graph(UsearchParams {
            expansion_search: hnsw.ef_search,
            storage: nai_storage,
            ..UsearchParams::default()
        }),
        ..NaiConfig::default()
    });
    let nta_config = NtaConfig::default();
    let nta = Nta::usearch(NtaConfig {
        usearch: graph(nta_config.usearch),
        ..nta_config
    });
    let counters = PlaneCounters {
        nai: nai.stats_handle(),
        nta: nta.stats_handle(),
        nearest_check: Arc::default(),
    };
    let (gut_feel, name): (Box<dyn GutFeel + Send>, _) = match gut {
        HybridGut::Nga => (Box::new(Nga::new(NgaConfig::default())), "nga"),
        HybridGut::SMatchIndex => (Box::new(SMatchIndex::new(SMatchConfig::default())), "smatch-index"),
    };
    (
        Planes {
            retrieval: Some(Box::new(nai)),
            gut_feel: Some(gut_feel),
            threading: Some(Box::new(nta)),
        },
        format!(
            "{} + {name} + nta-usearch",
            nai_label(nai_storage, hnsw.max_connections)
        ),
        counters,
    )
}

/// The NAI's label: `nai-usearch` for the default (f16, M = 16), else with its storage and M.
fn nai_label(storage: Storage, m: usize) -> String {
    let st = match storage {
        Storage::F16 => "",
        Storage::F32 => "-f32",
        Storage::I8 => "-i8",
    };
    let m = if m == 16 { String::new() } else { format!("-m{m}") };
    format!("nai-usearch{st}{m}")
}

/// Step `agent` through `percepts` (cycling) for `cycles` + 1 cycles (the first is warm-up).
fn drive(agent: &mut Agent, percepts: &[xmmm_core::Percept], cycles: usize) -> Result<Driven, EvalError> {
    let mut times = Vec::with_capacity(cycles);
    let mut stages = Vec::with_capacity(cycles);
    let mut decisions = Vec::with_capacity(cycles);
    let mut warm = 0.0;
    for c in 0..=cycles {
        let p = &percepts[c % percepts.len().max(1)];
        let cycle = agent.state().cycle;
        let t = Instant::now();
        let r = agent
            .step(p, &mut NoTutor)
            .map_err(|source| EvalError::Step { cycle, source })?;
        let dt = t.elapsed().as_secs_f64();
        if c == 0 {
            warm = dt;
            continue;
        }
        let s = r.timings;
        times.push(dt * 1e3);
        stages.push([
            s.drives_ns as f64 / 1e6,
            s.gut_feel_ns as f64 / 1e6,
            s.emotion_ns as f64 / 1e6,
            s.retrieval_ns as f64 / 1e6,
            s.learning_ns as f64 / 1e6,
        ]);
        decisions.push(decision(r));
    }
    Ok(Driven {
        times,
        stages,
        warm,
        decisions,
    })
}

/// What [`drive`] measured: per-cycle ms, per-stage ms, the warm-up seconds, the decisions.
struct Driven {
    times: Vec<f64>,
    stages: Vec<[f64; 5]>,
    warm: f64,
    decisions: Vec<String>,
}

fn row(
    size: usize,
    agent: &str,
    planes: &str,
    d: &Driven,
    agree: f64,
    rss: f64,
    planes_seen: Option<&PlaneCounters>,
) -> LoopRow {
    let (t, st, warm) = (&d.times, &d.stages, d.warm);
    let cycles = (t.len() + 1) as f64;
    let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
    let mut stages_ms = [0.0; 5];
    let mut stages_p99_ms = [0.0; 5];
    for i in 0..5 {
        let col: Vec<f64> = st.iter().map(|x| x[i]).collect();
        stages_ms[i] = median(&col);
        stages_p99_ms[i] = percentile(&col, 0.99);
    }
    LoopRow {
        size,
        agent: agent.into(),
        planes: planes.into(),
        p50_ms: median(t),
        p99_ms: percentile(t, 0.99),
        mean_ms: mean,
        cycles_per_s: 1e3 / mean.max(1e-12),
        stages_ms,
        stages_p99_ms,
        cycles: t
            .iter()
            .zip(st)
            .enumerate()
            .map(|(cycle, (&total_ms, x))| CycleTime {
                size,
                agent: agent.into(),
                cycle,
                total_ms,
                drives_ms: x[0],
                gut_feel_ms: x[1],
                emotion_ms: x[2],
                retrieval_ms: x[3],
                learning_ms: x[4],
            })
            .collect(),
        warmup_s: warm,
        agreement: agree,
        rss_mb: rss / 1e6,
        threading_share: planes_seen.map_or(0.0, |c| c.nta.get().calls as f64 / cycles),
        nai_per_cycle: planes_seen.map_or([0.0; 3], |c| {
            let n = c.nai.get();
            [n.queries, n.searches, n.fallbacks].map(|v| v as f64 / cycles)
        }),
        nearest_per_cycle: planes_seen.map_or([0.0; 4], |c| {
            let n = c.nai.get();
            [
                n.nearest_queries,
                n.nearest_searches,
                n.nearest_uncertified,
                n.nearest_fallbacks,
            ]
            .map(|v| v as f64 / cycles)
        }),
        nearest_checked: planes_seen.map_or([0, 0], |c| c.nearest_check.get()),
    }
}

/// Run the loop benchmark; `on_size` is told each size as it starts.
pub fn run_loop(
    cfg: &LoopConfig,
    rec: &Recording,
    model: &ExperienceModel,
    on_size: &mut dyn FnMut(usize),
) -> Result<Vec<LoopRow>, EvalError> {
    let mut rows = Vec::new();
    for &n in &cfg.sizes {
        on_size(n);
        // The last agent takes the database itself: at 10⁷ a third copy would not fit.
        let mut db = Some(model.database(n, cfg.seed ^ n as u64));
        let mut take = |last: bool| if last { db.take() } else { db.clone() };
        let r0 = rss_bytes();
        let mut serial = rec.agent_with(
            take(cfg.hybrids.is_empty()).expect("held until the last agent"),
            cfg.seed,
        )?;
        let s = drive(&mut serial, &rec.percepts, cfg.cycles)?;
        let rs = rss_bytes().saturating_sub(r0) as f64;
        drop(serial);
        rows.push(row(n, "serial", "none", &s, 1.0, rs, None));
        for (i, &gut) in cfg.hybrids.iter().enumerate() {
            let r0 = rss_bytes();
            let last = i + 1 == cfg.hybrids.len();
            let mut hybrid = rec.agent_with(take(last).expect("held until the last agent"), cfg.seed)?;
            let (mut planes, names, counters) = hybrid_planes(cfg.hnsw, cfg.nai_storage, n + cfg.cycles + 16, gut);
            if cfg.check_nearest {
                let check = Arc::clone(&counters.nearest_check);
                planes.retrieval = planes
                    .retrieval
                    .map(|p| Box::new(CheckedNearest::new(p, check)) as Box<dyn CandidateRetrieval + Send>);
            }
            hybrid.set_planes(planes);
            let h = drive(&mut hybrid, &rec.percepts, cfg.cycles)?;
            let rh = rss_bytes().saturating_sub(r0) as f64;
            let agree = s.decisions.iter().zip(&h.decisions).filter(|(a, b)| a == b).count() as f64
                / s.decisions.len().max(1) as f64;
            rows.push(row(n, gut.agent(), &names, &h, agree, rh, Some(&counters)));
        }
    }
    Ok(rows)
}
