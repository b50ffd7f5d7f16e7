//! `xmmm bench retrieval`: candidate retrieval per database size and arm.
//!
//! Arms (each a [`CandidateRetrieval`], so a new plane joins by adding one constructor to
//! [`make_arm`]):
//!
//! - `exact-scan`: a row-major streaming scan computing the exact top-k by IF · sim under the
//!   query's filters. It is also the reference every other arm is scored against.
//! - `serial`: the core's [`SerialScan`] (column-major sensory copy, prime-drive lists), the
//!   serial agent's own retrieval, with a fresh anchor per query so no cycle cache helps.
//! - `nai-flat`: the NAI over the exact flat index (its certificates are proofs).
//! - `nai-hnsw`: the NAI over `hnsw_rs`.
//! - `nai-graph`: the NAI over the crate's own flat-array HNSW (`GraphIndex`, f32).
//! - `nai-graph-i8-m8`: the same with i8 codes and M = 8 (the memory budget).
//! - `nai-usearch`: the NAI over USearch (f16 storage).
//! - `nai-usearch-f32`: the same with f32 storage.
//! - `nai-usearch-i8-m8`: the same with i8 storage and M = 8, the configuration that fits the
//!   memory budget (its graph answers are loose; its certificates rest on the IF tiers).
//! - `nai-trained`: the trained-encoder NAI (`nai_backend = "trained"`: mixed codes on
//!   USearch f16, one synchronous training round at the first sync).
//!
//! Per size × arm: per-query latency p50/p99 and queries/s on one thread; queries/s on all
//! cores where the arm can be shared across threads; tie-aware recall@k of the arm's
//! candidates re-scored exactly, against the exact top-k; decision agreement (the best
//! candidate) with the exact reference; self-reachability (a stored anchor, queried under its
//! own prime drive, is returned without the exact fallback); certified fraction; build time;
//! the incremental insert rate with queries interleaved; bytes per association per part (the
//! index's from its own count where every part of it can count itself — USearch's serialised
//! length, the flat index's arrays — otherwise the process's growth while it is built).
//!
//! A separate index-level section ([`AnnRow`]) sweeps HNSW's ef on the same vectors and
//! queries for the recall-against-latency plot and the peers' comparison.

use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use xmmm_core::Params;
use xmmm_core::association::{AssociationDb, AssociationId, DecayTable, dot, dot_each, dot4};
use xmmm_core::seams::{
    AssociationView, CandidateRetrieval, ContextQuery, GutFeel, Recall, SerialScan, Threading, TopK,
};
use xmmm_planes::nai::NaiCounters;
use xmmm_planes::{
    GraphIndex, HnswIndex, HnswParams, Nai, NaiConfig, Nga, NgaConfig, Nta, NtaConfig, SMatchConfig, SMatchIndex,
    Storage, TrainedNai, UsearchIndex, UsearchParams, VectorIndex,
};

use super::data::{BenchQuery, ExperienceModel, IntrinsicDimension, intrinsic_dimension};
use super::machine::{Bandwidth, rss_bytes, time_read};
use super::stats::{decision_agrees, median, percentile, recall_at_k, top_k};

/// Memory the "largest size that fits" is computed against: 24 GiB less 4 GiB of room.
pub const USABLE_BYTES: f64 = 20.0 * 1024.0 * 1024.0 * 1024.0;

/// Benchmark settings.
#[derive(Debug, Clone, Serialize)]
pub struct RetrievalConfig {
    /// Database sizes |A|.
    pub sizes: Vec<usize>,
    /// Queries per size and arm.
    pub queries: usize,
    /// Candidates kept (the query's k).
    pub k: usize,
    /// CS_eff scale of the queries.
    pub cs_scale: f32,
    /// IF floor of the queries.
    pub min_impact: f32,
    /// Stored anchors probed for self-reachability.
    pub self_probes: usize,
    /// Associations inserted one by one (queries interleaved) for the insert rate.
    pub inserts: usize,
    /// Arms to run (names from [`ARMS`]); empty: all.
    pub arms: Vec<String>,
    /// Index-level ef sweep (and the peers) at sizes up to this.
    pub ann_max: usize,
    /// ef values of the sweep.
    pub ef_sweep: Vec<usize>,
    /// Our indexes in the sweep (short names from [`OUR_LIBS`], e.g. `graph`); empty: all.
    pub ann_libs: Vec<String>,
    /// Give the sweep's vectors to every index (ours and the peers) in a seeded random order
    /// instead of the database's (which follows the agent's trajectory).
    pub ann_shuffle: bool,
    /// HNSW parameters.
    #[serde(skip)]
    pub hnsw: HnswParams,
    /// Generator seed.
    pub seed: u64,
    /// Show progress bars.
    pub progress: bool,
}

impl Default for RetrievalConfig {
    fn default() -> Self {
        Self {
            sizes: vec![1_000, 10_000, 100_000, 1_000_000],
            queries: 300,
            k: 10,
            cs_scale: 0.5,
            min_impact: 0.0,
            self_probes: 300,
            inserts: 2_000,
            arms: Vec::new(),
            ann_max: 1_000_000,
            ef_sweep: vec![10, 16, 32, 64, 128, 256],
            ann_libs: Vec::new(),
            ann_shuffle: false,
            hnsw: HnswParams {
                max_connections: 16,
                ef_construction: 100,
                ef_search: 64,
                capacity: 1_000_000,
                parallel_batch: 4096,
            },
            seed: 1,
            progress: true,
        }
    }
}

/// The retrieval arms this build has.
pub const ARMS: [&str; 10] = [
    "exact-scan",
    "serial",
    "nai-flat",
    "nai-hnsw",
    "nai-graph",
    "nai-graph-i8-m8",
    "nai-usearch",
    "nai-usearch-f32",
    "nai-usearch-i8-m8",
    "nai-trained",
];

/// Bytes per association, per part.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Bytes {
    /// The anchors in the database (|A| × d f32).
    pub anchors: f64,
    /// The arm's own copy of the vectors it searches.
    pub embeddings: f64,
    /// The index graph and the arm's other structures (measured resident growth of the build
    /// less `embeddings`).
    pub index_graph: f64,
    /// The database's other columns (IF, decay period, CS, cycles, action, prime drive,
    /// emotions, flags), from their types.
    pub metadata: f64,
}

impl Bytes {
    /// All parts.
    pub fn total(&self) -> f64 {
        self.anchors + self.embeddings + self.index_graph + self.metadata
    }
}

/// One size × arm.
#[derive(Debug, Clone, Serialize)]
pub struct ArmRow {
    /// |A|.
    pub size: usize,
    /// Arm name.
    pub arm: String,
    /// Latency p50, µs.
    pub p50_us: f64,
    /// Latency p99, µs.
    pub p99_us: f64,
    /// Queries per second, one thread.
    pub qps_one: f64,
    /// Queries per second on all cores (None where the arm is one mutable object per agent).
    pub qps_all: Option<f64>,
    /// Tie-aware recall@k against the exact top-k by IF · sim.
    pub recall: f64,
    /// Fraction of queries whose best candidate agrees with the exact best.
    pub agreement: f64,
    /// Fraction of probed stored associations for which the store-or-merge lookup (`nearest`),
    /// given their own anchor, prime drive and action, returns an association as similar as
    /// the exact lookup's, without the exact fallback.
    pub self_reach: f64,
    /// Fraction of queries answered with a certificate (exact arms: 1).
    pub certified: f64,
    /// Fraction of queries that fell back to the exact scan.
    pub fallbacks: f64,
    /// Fraction of queries certified by an IF-tier proof (independent of the index's recall).
    pub tier_proofs: f64,
    /// Build (first sync) seconds.
    pub build_s: f64,
    /// Associations inserted per second (database insert + the arm's sync), queries interleaved.
    pub insert_per_s: f64,
    /// Query latency p99 during the insert phase, µs.
    pub insert_query_p99_us: f64,
    /// Bytes per association.
    pub bytes: Bytes,
    /// Bytes per association, all parts.
    pub bytes_total: f64,
    /// The largest |A| whose parts fit in [`USABLE_BYTES`].
    pub max_fit: f64,
    /// Bytes per association the index's library has allocated (its stored content plus the
    /// unused tails of its arenas, reserved capacity and thread contexts), where it can tell.
    pub index_allocated: Option<f64>,
    /// Bytes per association the process grew by while the arm was built (resident memory;
    /// memory an earlier arm freed may be reused and not show).
    pub build_growth: f64,
    /// Median time of one insert (database insert + the arm's sync), µs: the insert rate
    /// without the one-off costs (a reallocation, a segment flush) that the mean carries.
    pub insert_p50_us: f64,
}

/// A full undirected exact scan (every row, IF · sim top-k): its bandwidth.
#[derive(Debug, Clone, Serialize)]
pub struct ScanRow {
    /// |A|.
    pub size: usize,
    /// Bytes every query reads: each row's anchor and written IF (a row's decay period,
    /// modifiable flag and CS are read only when its written IF could put it in the top k).
    pub bytes_per_query: f64,
    /// Median ms per query, one thread.
    pub one_thread_ms: f64,
    /// Median ms per query split over every core.
    pub all_cores_ms: f64,
    /// GB/s one thread.
    pub one_thread_gbs: f64,
    /// GB/s all cores.
    pub all_cores_gbs: f64,
    /// % of the one-thread read bandwidth measured at the start of the run (best of its repeats).
    pub one_thread_pct: f64,
    /// % of the all-core read bandwidth measured at the start of the run (best of its repeats).
    pub all_cores_pct: f64,
    /// Median GB/s of a plain read of the same anchors ([`stream_sum`](super::machine::stream_sum)), one thread, each
    /// read just before a scan: the bandwidth paired with the scans, under the same load.
    pub read_one_thread_gbs: f64,
    /// The same, split over every core.
    pub read_all_cores_gbs: f64,
    /// Median scan GB/s as a % of the median paired read's, one thread.
    pub paired_one_thread_pct: f64,
    /// The same, all cores.
    pub paired_all_cores_pct: f64,
}

/// The gut-feel pass (S3.3) on one database: the serial S-match sum or the NGA, on every
/// query's sensory part, against the serial sum as the reference.
#[derive(Debug, Clone, Serialize)]
pub struct GutFeelRow {
    /// |A|.
    pub size: usize,
    /// `serial` (the core's S-match sum), `nga` (the default sigmoid gate, f16 keys) or
    /// `smatch-index` (the serial sum from cones, `xmmm_planes::smatch`).
    pub arm: String,
    /// Median ms per query, one call at a time.
    pub p50_ms: f64,
    /// 99th percentile ms per query.
    pub p99_ms: f64,
    /// |GF − serial GF|: median, 99th percentile and maximum over the queries.
    pub err_p50: f64,
    /// See `err_p50`.
    pub err_p99: f64,
    /// See `err_p50`.
    pub err_max: f64,
    /// Mean GF over the queries.
    pub mean_gf: f64,
    /// Fraction of queries whose GF has the serial GF's sign — relief or recalled stress, the
    /// only way GF enters a decision (S0 Eq. 3); |GF| < [`GF_NEUTRAL`] counts as neutral.
    pub sign_agreement: f64,
    /// Bytes per association of the arm's own copy (the serial sensory columns; NGA's f16 keys;
    /// the S-match index's keys, terms and cone lists).
    pub key_bytes: f64,
    /// First sync, seconds: the NGA's f16 key build; the S-match index's cones and sums; for
    /// the serial sum its first call (the column copy plus one pass).
    pub sync_s: f64,
}

/// Below this |GF| a gut feel counts as neutral when signs are compared.
pub const GF_NEUTRAL: f32 = 1e-3;

/// The gut-feel table for `db`: the serial sum, the NGA and the S-match index on the sensory
/// part of every query, with the default S-match threshold.
pub fn measure_gut_feel(db: &AssociationDb, decay: &DecayTable, queries: &[BenchQuery]) -> Vec<GutFeelRow> {
    let view = AssociationView::new(db, decay, 0, 0);
    let threshold = Params::default().s_match_threshold;
    let ws = db.sensory_width();
    let sensory: Vec<&[f32]> = queries.iter().map(|q| &q.anchor[..ws]).collect();
    let mut serial = SerialScan::new();
    let t = Instant::now();
    serial.gut_feel(&view, sensory.first().copied().unwrap_or(&[]), threshold);
    let serial_sync = t.elapsed().as_secs_f64();
    let mut nga = Nga::new(NgaConfig::default());
    let t = Instant::now();
    nga.sync(db);
    let nga_sync = t.elapsed().as_secs_f64();
    let mut smatch = SMatchIndex::new(SMatchConfig::default());
    let t = Instant::now();
    smatch.sync(&view);
    let smatch_sync = t.elapsed().as_secs_f64();
    let sign = |g: f32| if g.abs() < GF_NEUTRAL { 0 } else { g.signum() as i8 };
    let mut reference = Vec::with_capacity(sensory.len());
    let mut rows = Vec::new();
    for arm in ["serial", "nga", "smatch-index"] {
        let (mut ms, mut err, mut agree, mut sum) = (Vec::new(), Vec::new(), 0usize, 0.0f64);
        for (i, q) in sensory.iter().enumerate() {
            let t = Instant::now();
            let g = match arm {
                "serial" => serial.gut_feel(&view, q, threshold),
                "nga" => nga.gut_feel(&view, q, threshold),
                _ => smatch.gut_feel(&view, q, threshold),
            };
            ms.push(t.elapsed().as_secs_f64() * 1e3);
            if arm == "serial" {
                reference.push(g);
            }
            err.push(f64::from((g - reference[i]).abs()));
            sum += f64::from(g);
            agree += usize::from(sign(g) == sign(reference[i]));
        }
        let (key_bytes, sync_s) = match arm {
            "serial" => ((ws * 4) as f64, serial_sync),
            "nga" => (nga.key_bytes() as f64 / db.len().max(1) as f64, nga_sync),
            _ => (smatch.bytes() as f64 / db.len().max(1) as f64, smatch_sync),
        };
        rows.push(GutFeelRow {
            size: db.len(),
            arm: arm.to_string(),
            p50_ms: median(&ms),
            p99_ms: percentile(&ms, 0.99),
            err_p50: median(&err),
            err_p99: percentile(&err, 0.99),
            err_max: percentile(&err, 1.0),
            mean_gf: sum / sensory.len().max(1) as f64,
            sign_agreement: agree as f64 / sensory.len().max(1) as f64,
            key_bytes,
            sync_s,
        });
    }
    rows
}

/// Threading (S0 M8.3; S4 Plane 3) on one database, seeded with each query's exact top k (what
/// the Threading Cache holds after a cycle): the serial step (one association per step, an
/// exact scan from the first seed) against the NTA (K threads of m = 10) on each backend.
#[derive(Debug, Clone, Serialize)]
pub struct ThreadingRow {
    /// |A|.
    pub size: usize,
    /// `serial step`, `nta-hnsw` or `nta-usearch`.
    pub arm: String,
    /// Threads per call (K; the serial step follows one).
    pub threads: usize,
    /// Index build (first sync), seconds (0 for the serial step).
    pub build_s: f64,
    /// Median ms per call.
    pub p50_ms: f64,
    /// 99th percentile ms per call.
    pub p99_ms: f64,
    /// Threads run per call, each an ANN query or a thread-cache answer (the serial step: one
    /// exact scan).
    pub queries_per_call: f64,
    /// Of those, threads answered from the NTA's thread cache (no index search; the queries
    /// share seeds, as consecutive cycles do).
    pub cached_per_call: f64,
    /// Associations scored per call (the serial step: every row of the prime drive above the
    /// IF floor).
    pub explored_per_call: f64,
    /// Associations scored per second of threading.
    pub explored_per_s: f64,
}

/// The threading table for `db` (see [`ThreadingRow`]).
pub fn measure_threading(
    db: &AssociationDb,
    decay: &DecayTable,
    queries: &[BenchQuery],
    cfg: &RetrievalConfig,
) -> Vec<ThreadingRow> {
    let view = AssociationView::new(db, decay, 0, 0);
    let mut serial = SerialScan::new();
    let seeds: Vec<Vec<AssociationId>> = queries
        .iter()
        .map(|q| {
            let mut out = Vec::new();
            serial.candidates(&view, &context(q, cfg), &mut out);
            out
        })
        .collect();
    let scored = |q: &BenchQuery| {
        (0..db.len() as u32)
            .filter(|&j| {
                let id = AssociationId(j);
                q.prime_drive.is_none_or(|pd| db.prime_drive(id) == pd) && view.impact(id) >= cfg.min_impact
            })
            .count() as f64
    };
    let row = |arm: &str, threads: usize, build_s: f64, ms: &[f64], (queries_n, cached): (f64, f64), explored: f64| {
        ThreadingRow {
            size: db.len(),
            arm: arm.to_string(),
            threads,
            build_s,
            p50_ms: median(ms),
            p99_ms: percentile(ms, 0.99),
            queries_per_call: queries_n / ms.len().max(1) as f64,
            cached_per_call: cached / ms.len().max(1) as f64,
            explored_per_call: explored / ms.len().max(1) as f64,
            explored_per_s: explored / (ms.iter().sum::<f64>() / 1e3).max(1e-12),
        }
    };
    let (mut ms, mut explored) = (Vec::new(), 0.0);
    for (q, s) in queries.iter().zip(&seeds) {
        let mut out = Vec::new();
        let t = Instant::now();
        serial.thread(&view, s, &context(q, cfg), &mut out);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        explored += if s.is_empty() { 0.0 } else { scored(q) };
    }
    let mut rows = vec![row("serial step", 1, 0.0, &ms, (ms.len() as f64, 0.0), explored)];
    let capacity = db.len().max(1);
    let config = NtaConfig::default();
    let hnsw = Nta::hnsw(NtaConfig {
        hnsw: HnswParams {
            capacity,
            ..config.hnsw
        },
        ..config
    });
    let usearch = Nta::usearch(NtaConfig {
        usearch: UsearchParams {
            capacity,
            ..config.usearch
        },
        ..config
    });
    for (arm, (threads, build_s, ms, counts, explored)) in [
        ("nta-hnsw", time_nta(hnsw, db, &view, queries, &seeds, cfg)),
        ("nta-usearch", time_nta(usearch, db, &view, queries, &seeds, cfg)),
    ] {
        rows.push(row(arm, threads, build_s, &ms, counts, explored));
    }
    rows
}

/// One NTA's part of the threading table: (K, build s, ms per call, (threads run, of them from
/// the cache), associations scored), the build being the first sync.
fn time_nta<I: VectorIndex + Send + Sync>(
    mut nta: Nta<I>,
    db: &AssociationDb,
    view: &AssociationView<'_>,
    queries: &[BenchQuery],
    seeds: &[Vec<AssociationId>],
    cfg: &RetrievalConfig,
) -> (usize, f64, Vec<f64>, (f64, f64), f64) {
    let t = Instant::now();
    nta.sync(db);
    let build_s = t.elapsed().as_secs_f64();
    let before = nta.stats();
    let mut ms = Vec::new();
    for (q, s) in queries.iter().zip(seeds) {
        let mut out = Vec::new();
        let t = Instant::now();
        nta.thread(view, s, &context(q, cfg), &mut out);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let after = nta.stats();
    (
        nta.config().threads,
        build_s,
        ms,
        (
            (after.queries - before.queries) as f64,
            (after.cached - before.cached) as f64,
        ),
        (after.explored - before.explored) as f64,
    )
}

/// One point of the index-level sweep.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct AnnRow {
    /// Points indexed.
    pub size: usize,
    /// Library.
    pub lib: String,
    /// ef at search.
    pub ef: usize,
    /// Tie-aware recall@10 by inner product.
    pub recall10: f64,
    /// p50 µs, one thread.
    pub p50_us: f64,
    /// p99 µs, one thread.
    pub p99_us: f64,
    /// Queries/s, one thread.
    pub qps_one: f64,
    /// Queries/s, all cores.
    pub qps_all: f64,
    /// Build seconds (all cores).
    pub build_s: f64,
    /// Resident bytes per point of the index.
    pub bytes_per_point: f64,
    /// Self-reachability at this ef (own vector in the top 10).
    pub self_reach: f64,
}

/// Everything `xmmm bench retrieval` measured.
#[derive(Debug, Clone, Serialize)]
pub struct RetrievalReport {
    /// Settings.
    pub config: RetrievalConfig,
    /// The machine.
    pub machine: String,
    /// Memory bandwidth measured in this run.
    pub bandwidth: Bandwidth,
    /// Recorded associations (the rest of each database is generated).
    pub recorded: usize,
    /// Anchor width d.
    pub width: usize,
    /// Fraction of recorded anchors that repeat an earlier one exactly.
    pub recorded_duplicates: f64,
    /// Intrinsic dimension of the recorded data.
    pub id_recorded: IntrinsicDimension,
    /// Intrinsic dimension of each benchmark database (size, estimate).
    pub id_by_size: Vec<(usize, IntrinsicDimension)>,
    /// Each benchmark database's bytes per association (size, computed from its parts as
    /// in [`Bytes`], the process's resident growth while it was generated).
    pub db_bytes: Vec<(usize, f64, f64)>,
    /// Size × arm rows.
    pub rows: Vec<ArmRow>,
    /// Full-scan bandwidth rows.
    pub scans: Vec<ScanRow>,
    /// Gut-feel rows (serial and NGA) per size.
    pub gut_feel: Vec<GutFeelRow>,
    /// Threading rows (serial step and NTA) per size up to `ann_max`.
    pub threading: Vec<ThreadingRow>,
    /// Index-level sweep rows (ours; the peers append theirs).
    pub ann: Vec<AnnRow>,
    /// Arms asked for by the issue that this build lacks, with the reason.
    pub unavailable: Vec<(String, String)>,
}

/// Bytes per association of the database's non-anchor columns (from their types).
pub fn metadata_bytes(db: &AssociationDb) -> f64 {
    // impact f32, written period u32, CS f32, cycle u64, created u64, action u8, prime drive
    // u8, autonomic f32, modifiable bool, origin (1 byte), emotions 2·N f32; and the IF tiers
    // as held (ids, positions, the copied anchors of the top tiers).
    let tiers = db.impact_tiers().bytes() as f64 / db.len().max(1) as f64;
    (4 + 4 + 4 + 8 + 8 + 1 + 1 + 4 + 1 + 1 + 2 * db.drive_count() * 4) as f64 + tiers
}

/// An undirected query with no filters (no prime drive, CS or IF floor): what a full exact
/// scan reads every row for.
pub fn undirected(anchor: &[f32], k: usize) -> ContextQuery<'_> {
    ContextQuery {
        anchor,
        prime_drive: None,
        cs_scale: 0.0,
        min_impact: 0.0,
        k,
    }
}

/// The exact top-k by IF · sim (clipped) under the query's filters, by a streaming scan of
/// every row (the reference).
pub fn exact_top_k(view: &AssociationView<'_>, q: &ContextQuery<'_>) -> Vec<(u32, f32)> {
    scan_range(view, q, 0, view.len())
}

/// max over a block of max(written IF, 0) · sim (NaN products ignored: such a row never
/// passes the full test), in eight lanes so that it vectorises.
#[inline]
fn block_bound(written: &[f32], dots: &[f32]) -> f32 {
    let mut m = [f32::NEG_INFINITY; 8];
    let (w8, d8) = (written.chunks_exact(8), dots.chunks_exact(8));
    let (wr, dr) = (w8.remainder(), d8.remainder());
    for (w, d) in w8.zip(d8) {
        for l in 0..8 {
            m[l] = m[l].max(w[l].max(0.0) * d[l].clamp(0.0, 1.0));
        }
    }
    let tail = wr.iter().zip(dr).map(|(w, d)| w.max(0.0) * d.clamp(0.0, 1.0));
    m.into_iter().chain(tail).fold(f32::NEG_INFINITY, f32::max)
}

fn scan_range(view: &AssociationView<'_>, q: &ContextQuery<'_>, from: usize, to: usize) -> Vec<(u32, f32)> {
    let db = view.db();
    let w = db.width();
    let (pds, cs) = (db.prime_drives_raw(), db.cs_raw());
    let anchors = db.anchors();
    let row = |j: usize| &anchors[j * w..(j + 1) * w];
    let mut kept = TopK::new(q.k);
    // The full test of one row: IF floor, CS floor (S0 Eq. 16), score IF · sim.
    let test = |kept: &mut TopK, j: usize, f: f32, dot: f32| {
        let s = dot.clamp(0.0, 1.0);
        if f >= q.min_impact && s >= cs[j] * q.cs_scale {
            kept.offer(j as u32, f * s);
        }
    };
    let done = |mut kept: TopK| {
        let mut out = Vec::with_capacity(kept.len());
        kept.drain_scored_into(&mut out);
        out
    };
    if q.prime_drive.is_none() {
        // Every row is read: score blocks of consecutive rows four at a time (`dot4`: the same
        // products as `dot`, with the four horizontal sums overlapped) in one streaming pass,
        // then filter the block, in row order, so the kept set is the one a row-by-row scan
        // keeps.
        //
        // A decayed IF is at most max(written IF, 0) when no decay factor exceeds 1 (β ≤ 1),
        // and rounding is monotone, so a row whose written IF times its similarity would not
        // be kept is passed over before its decay, CS and period are read: the kept set is
        // the one the full test keeps, and most rows cost one IF read and one product. (Rows
        // come in increasing id order, so one whose bound ties the k-th score, which has a
        // lower id, would not be kept either.)
        let bound = view.decay().max_factor() <= 1.0;
        let (written, _, _) = db.impact_raw();
        const BLOCK: usize = 256;
        let mut dots = [0.0f32; BLOCK];
        let mut start = from;
        while start < to {
            let end = (start + BLOCK).min(to);
            let mut j = start;
            while j + 4 <= end {
                let d = dot4(q.anchor, [row(j), row(j + 1), row(j + 2), row(j + 3)]);
                dots[j - start..j - start + 4].copy_from_slice(&d);
                j += 4;
            }
            for j in j..end {
                dots[j - start] = dot(q.anchor, row(j));
            }
            let dots = &dots[..end - start];
            if bound && block_bound(&written[start..end], dots) <= kept.floor() {
                start = end;
                continue;
            }
            for (j, &d) in (start..end).zip(dots) {
                if bound && written[j].max(0.0) * d.clamp(0.0, 1.0) <= kept.floor() {
                    continue;
                }
                test(&mut kept, j, view.impact(AssociationId(j as u32)), d);
            }
            start = end;
        }
        return done(kept);
    }
    // A directed query reads only its prime drive's rows: those that pass the cheap filters
    // are scored four at a time, in row order.
    let rows = pds.iter().enumerate().take(to).skip(from).filter_map(|(j, &pd)| {
        if q.prime_drive.is_some_and(|p| pd != p) {
            return None;
        }
        let f = view.impact(AssociationId(j as u32));
        (f >= q.min_impact).then_some((j, f))
    });
    dot_each(q.anchor, rows, row, &mut |j, f, d| test(&mut kept, j, f, d));
    done(kept)
}

/// The same scan split over every core (chunks merged).
pub fn exact_top_k_par(view: &AssociationView<'_>, q: &ContextQuery<'_>) -> Vec<(u32, f32)> {
    let n = view.len();
    let parts = (rayon::current_num_threads() * 4).max(1);
    let chunk = n.div_ceil(parts).max(1);
    let all: Vec<(u32, f32)> = (0..n.div_ceil(chunk))
        .into_par_iter()
        .flat_map_iter(|c| scan_range(view, q, c * chunk, ((c + 1) * chunk).min(n)))
        .collect();
    top_k(&all, q.k.max(1))
}

/// The exact scan as a [`CandidateRetrieval`] arm.
#[derive(Debug, Default)]
pub struct ExactScan;

impl CandidateRetrieval for ExactScan {
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        out.extend(exact_top_k(view, query).into_iter().map(|(j, _)| AssociationId(j)));
        Recall::Exact
    }

    fn name(&self) -> &'static str {
        "exact-scan"
    }
}

/// Re-score `ids` exactly (dropping any that fail the filters) and keep the top k.
pub fn rescore(view: &AssociationView<'_>, q: &ContextQuery<'_>, ids: &[AssociationId]) -> Vec<(u32, f32)> {
    let db = view.db();
    let scored: Vec<(u32, f32)> = ids
        .iter()
        .filter(|&&a| a.index() < db.len())
        .filter(|&&a| q.prime_drive.is_none_or(|p| db.prime_drive(a) == p))
        .filter_map(|&a| {
            let f = view.impact(a);
            let s = dot(q.anchor, db.anchor(a)).clamp(0.0, 1.0);
            (f >= q.min_impact && s >= db.correlation_sensitivity(a) * q.cs_scale).then_some((a.0, f * s))
        })
        .collect();
    top_k(&scored, q.k.max(1))
}

/// An arm under test.
pub struct Arm {
    /// Name.
    pub name: String,
    /// The retrieval.
    pub retrieval: Box<dyn CandidateRetrieval + Send>,
    /// The NAI's counters, if it is one.
    pub counters: Option<CountsFn>,
    /// Whether it syncs an index (timed as the build).
    sync: Option<SyncFn>,
    /// Bytes per association of the vectors it copies (given its width).
    embedding_bytes: fn(&AssociationDb) -> f64,
    /// Bytes its index (stored, held) by the backend's own accounting, where the backend can
    /// tell; otherwise the graph is measured as the process's growth.
    held_bytes: Option<HeldFn>,
}

/// Reads the bytes an arm's index (stores, holds): its vectors and graph, and that with the
/// allocator's slack.
type HeldFn = Box<dyn Fn() -> Option<(usize, usize)> + Send>;

/// Reads the bytes a plane's index (stores, holds).
type HeldOf<T> = fn(&T) -> Option<(usize, usize)>;

/// A shared NAI, so the bench can call `sync` and `candidates` on the same object.
struct Shared<T>(std::sync::Arc<std::sync::Mutex<T>>);

impl<T: CandidateRetrieval + Send> CandidateRetrieval for Shared<T> {
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        match self.0.lock() {
            Ok(mut g) => g.candidates(view, query, out),
            Err(_) => Recall::Approximate,
        }
    }
}

/// What the benchmark reads from an NAI's counters (either kind), a snapshot.
#[derive(Debug, Clone, Copy, Default)]
pub struct ArmCounts {
    /// `candidates` calls.
    pub queries: u64,
    /// … certified.
    pub certified: u64,
    /// … answered by the exact scan.
    pub fallbacks: u64,
    /// … certified by an IF-tier proof.
    pub tier_proofs: u64,
    /// `nearest` calls answered by the exact scan.
    pub nearest_fallbacks: u64,
    /// Rows of the copied IF tiers the tier reads covered (`NaiStats::tier_rows`).
    pub tier_rows: u64,
    /// … of which in blocks the reads opened (`NaiStats::tier_rows_bounded`).
    pub tier_rows_bounded: u64,
    /// Index searches (each widening is one more; `nearest` calls' included).
    pub searches: u64,
    /// Tier members the tier reads computed from their anchors (`NaiStats::tier_members_read`).
    pub tier_members_read: u64,
}

/// Reads an arm's counters.
pub type CountsFn = Box<dyn Fn() -> ArmCounts + Send>;

/// [`ArmCounts`] from either NAI's stats (`NaiStats`, `TrainedStats`: same field names).
macro_rules! arm_counts {
    ($s:expr) => {{
        let s = $s;
        ArmCounts {
            queries: s.queries,
            certified: s.certified,
            fallbacks: s.fallbacks,
            tier_proofs: s.tier_proofs,
            nearest_fallbacks: s.nearest_fallbacks,
            tier_rows: s.tier_rows,
            tier_rows_bounded: s.tier_rows_bounded,
            searches: s.searches,
            tier_members_read: s.tier_members_read,
        }
    }};
}

fn nai_counts(c: std::sync::Arc<NaiCounters>) -> CountsFn {
    Box::new(move || arm_counts!(c.get()))
}

fn nai_arm<I: VectorIndex + Send + Sync + 'static>(name: &str, nai: Nai<I>, emb: fn(&AssociationDb) -> f64) -> Arm {
    let counters = nai_counts(nai.stats_handle());
    let held = |n: &Nai<I>| Some((n.index_stored_bytes()?, n.index_memory_bytes()?));
    shared_arm(name, nai, Nai::sync, counters, emb, Some(held))
}

/// The trained-encoder NAI as a scenario with `nai_backend = "trained"` builds it (mixed codes,
/// m = 0.05, on USearch f16; rounds synchronous, so the first sync trains one round on the
/// whole database and indexes its codes).
fn trained_arm(name: &str, cfg: &RetrievalConfig, capacity: usize) -> Arm {
    let p = UsearchParams {
        connectivity: cfg.hnsw.max_connections,
        expansion_add: cfg.hnsw.ef_construction,
        expansion_search: cfg.hnsw.ef_search,
        capacity: capacity.max(1),
        ..UsearchParams::default()
    };
    let config = crate::planes::NaiSection::default().trained();
    let nai = TrainedNai::new(config, UsearchIndex::factory(p));
    let handle = nai.stats_handle();
    let counters: CountsFn = Box::new(move || arm_counts!(*handle.lock().unwrap_or_else(|e| e.into_inner())));
    // The mixed code [a, √m·e] (+ the MIPS coordinate) in f16, and the mirror of the anchors
    // the rounds train on.
    let emb = |db: &AssociationDb| {
        ((db.width() + crate::planes::NaiSection::default().trained().dim + 1) * 2 + db.width() * 4) as f64
    };
    shared_arm(name, nai, TrainedNai::sync, counters, emb, None)
}

/// An arm around a plane that the benchmark syncs (timed as the build) and queries.
fn shared_arm<T: CandidateRetrieval + Send + 'static>(
    name: &str,
    plane: T,
    sync: fn(&mut T, &AssociationView<'_>),
    counters: CountsFn,
    emb: fn(&AssociationDb) -> f64,
    held: Option<HeldOf<T>>,
) -> Arm {
    let shared = std::sync::Arc::new(std::sync::Mutex::new(plane));
    let s2 = std::sync::Arc::clone(&shared);
    let held_bytes = held.map(|f| {
        let s3 = std::sync::Arc::clone(&shared);
        Box::new(move || s3.lock().ok().and_then(|g| f(&g))) as HeldFn
    });
    Arm {
        name: name.into(),
        retrieval: Box::new(Shared(shared)),
        counters: Some(counters),
        sync: Some(Box::new(move |v| {
            if let Ok(mut g) = s2.lock() {
                sync(&mut g, v);
            }
        })),
        embedding_bytes: emb,
        held_bytes,
    }
}

/// Build the arm called `name` (None if this build has no such arm).
pub fn make_arm(name: &str, cfg: &RetrievalConfig, capacity: usize) -> Option<Arm> {
    let nai_cfg = NaiConfig {
        hnsw: HnswParams {
            capacity: capacity.max(1),
            ..cfg.hnsw
        },
        ..NaiConfig::default()
    };
    match name {
        "exact-scan" => Some(Arm {
            name: name.into(),
            retrieval: Box::new(ExactScan),
            counters: None,
            sync: None,
            embedding_bytes: |_| 0.0,
            held_bytes: None,
        }),
        "serial" => Some(Arm {
            name: name.into(),
            retrieval: Box::new(SerialScan::new()),
            counters: None,
            sync: None,
            // The bf16 copy of the whole anchor width, column by column per prime drive, its
            // id lists, the IF now and this cycle's sensory products per row (4 bytes each),
            // and the gut-feel terms by id (8 bytes; spec-notes §31).
            embedding_bytes: |db| (db.width() * 2 + 20) as f64,
            held_bytes: None,
        }),
        "nai-flat" => Some(nai_arm(name, Nai::flat(nai_cfg), |db| (db.width() * 4 + 4 + 1) as f64)),
        // hnsw_rs keeps its own copy of each (augmented, d + 1) vector.
        "nai-hnsw" => Some(nai_arm(name, Nai::hnsw(nai_cfg), |db| ((db.width() + 1) * 4) as f64)),
        // The crate's own graph keeps each (augmented) f32 vector beside its level-0 list.
        "nai-graph" => Some(nai_arm(name, Nai::graph(nai_cfg), |db| ((db.width() + 1) * 4) as f64)),
        // The same graph with i8 codes (padded to whole words) and M = 8, for the memory budget
        // (spec-notes §40).
        "nai-graph-i8-m8" => {
            let config = NaiConfig {
                hnsw: HnswParams {
                    max_connections: 8,
                    ..nai_cfg.hnsw
                },
                graph_storage: Storage::I8,
                ..nai_cfg
            };
            Some(nai_arm(name, Nai::graph(config), |db| {
                ((db.width() + 1).div_ceil(4) * 4) as f64
            }))
        }
        // USearch with f16 storage (the default) of the augmented vector.
        "nai-usearch" => Some(nai_arm(name, Nai::usearch(nai_cfg), |db| ((db.width() + 1) * 2) as f64)),
        "nai-usearch-f32" => {
            let config = NaiConfig {
                usearch: UsearchParams {
                    storage: Storage::F32,
                    ..nai_cfg.usearch
                },
                ..nai_cfg
            };
            Some(nai_arm(name, Nai::usearch(config), |db| ((db.width() + 1) * 4) as f64))
        }
        // The small configuration: i8 storage (one byte a coordinate) and M = 8, for the
        // memory budget (spec-notes §28). Its answers still rest on the IF-tier proof or the
        // exact fallback, so they stay exact.
        "nai-usearch-i8-m8" => {
            let config = NaiConfig {
                usearch: UsearchParams {
                    storage: Storage::I8,
                    connectivity: 8,
                    ..nai_cfg.usearch
                },
                ..nai_cfg
            };
            Some(nai_arm(name, Nai::usearch(config), |db| (db.width() + 1) as f64))
        }
        "nai-trained" => Some(trained_arm(name, cfg, capacity)),
        _ => None,
    }
}

fn bar(progress: bool, len: u64, what: &str) -> ProgressBar {
    if !progress {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{spinner} {msg:40} {bar:30.cyan/blue} {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.set_message(what.to_string());
    b
}

fn context<'a>(q: &'a BenchQuery, cfg: &RetrievalConfig) -> ContextQuery<'a> {
    ContextQuery {
        anchor: &q.anchor,
        prime_drive: q.prime_drive,
        cs_scale: cfg.cs_scale,
        min_impact: cfg.min_impact,
        k: cfg.k,
    }
}

/// Measure one arm on `db` (the exact answers precomputed in `exact`).
#[allow(clippy::too_many_arguments)]
pub fn measure_arm(
    mut arm: Arm,
    db: &AssociationDb,
    model: &ExperienceModel,
    queries: &[BenchQuery],
    exact: &[Vec<(u32, f32)>],
    decay: &DecayTable,
    cfg: &RetrievalConfig,
) -> ArmRow {
    let n = db.len();
    let view = AssociationView::new(db, decay, 0, 0);
    let pb = bar(cfg.progress, 1, &format!("|A|={n} {}: build", arm.name));
    let rss0 = rss_bytes();
    let t = Instant::now();
    if let Some(sync) = arm.sync.as_mut() {
        sync(&view);
    } else if let Some(q) = queries.first() {
        // The serial scan builds its column copy on its first query.
        let mut out = Vec::new();
        arm.retrieval.candidates(&view, &context(q, cfg), &mut out);
    }
    let build_s = t.elapsed().as_secs_f64();
    let grown = rss_bytes().saturating_sub(rss0) as f64 / n.max(1) as f64;
    let held = arm.held_bytes.as_ref().and_then(|f| f());
    pb.finish_and_clear();
    let stats0 = arm.counters.as_ref().map(|c| c());
    // Queries.
    let pb = bar(
        cfg.progress,
        queries.len() as u64,
        &format!("|A|={n} {}: queries", arm.name),
    );
    let mut lat = Vec::with_capacity(queries.len());
    let (mut recall, mut agree) = (0.0, 0usize);
    let mut out = Vec::new();
    for (q, ex) in queries.iter().zip(exact) {
        let cq = context(q, cfg);
        out.clear();
        let t = Instant::now();
        arm.retrieval.candidates(&view, &cq, &mut out);
        lat.push(t.elapsed().as_secs_f64() * 1e6);
        let got = rescore(&view, &cq, &out);
        recall += recall_at_k(&got, ex);
        agree += usize::from(decision_agrees(got.first().copied(), ex.first().copied()));
        pb.inc(1);
    }
    pb.finish_and_clear();
    let m = queries.len().max(1) as f64;
    let (certified, fallbacks, tier_proofs) = match (&arm.counters, stats0) {
        (Some(c), Some(s0)) => {
            let s = c();
            let qn = (s.queries - s0.queries).max(1) as f64;
            (
                (s.certified - s0.certified) as f64 / qn,
                (s.fallbacks - s0.fallbacks) as f64 / qn,
                (s.tier_proofs - s0.tier_proofs) as f64 / qn,
            )
        }
        _ => (1.0, 0.0, 0.0),
    };
    // All cores: arms that are plain functions of the view can run one instance per thread.
    let qps_all = match arm.name.as_str() {
        "exact-scan" | "serial" => {
            let t = Instant::now();
            let serial = arm.name == "serial";
            queries.par_iter().for_each_init(SerialScan::new, |scan, q| {
                let mut out = Vec::new();
                if serial {
                    scan.candidates(&view, &context(q, cfg), &mut out);
                } else {
                    out.extend(
                        exact_top_k(&view, &context(q, cfg))
                            .into_iter()
                            .map(|e| AssociationId(e.0)),
                    );
                }
                std::hint::black_box(&out);
            });
            Some(m / t.elapsed().as_secs_f64())
        }
        _ => None,
    };
    // Self-reachability: the store-or-merge lookup (`nearest`, S0 Eq. 13) queried with a stored
    // association's own anchor, prime drive and action returns, without the exact fallback,
    // an association as similar as the exact lookup's (itself, a duplicate, or a longer vector
    // in the same direction: anchors are not unit vectors, so an inner product can exceed the
    // self-product). The floor is 0.98 of the self-product, so the probe always qualifies. A
    // top-k by IF·sim is not the right probe: a low-IF association is legitimately outranked.
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ n as u64);
    let probes = cfg.self_probes.min(n);
    let mut reached = 0usize;
    for _ in 0..probes {
        let id = AssociationId(rng.random_range(0..n) as u32);
        let a = db.anchor(id);
        if !db.is_modifiable(id) {
            reached += 1;
            continue;
        }
        let (pd, act) = (db.prime_drive(id), db.action(id) as u8);
        let floor = 0.98 * dot(a, a);
        let want = xmmm_core::seams::exact_nearest(&view, a, pd, act, floor).map(|w| dot(a, db.anchor(w)));
        let before = arm.counters.as_ref().map(|c| c().nearest_fallbacks);
        let got = arm
            .retrieval
            .nearest(&view, a, pd, act, floor)
            .map(|g| dot(a, db.anchor(g)));
        let fell_back = match (&arm.counters, before) {
            (Some(c), Some(b)) => c().nearest_fallbacks > b,
            _ => false,
        };
        let found = match (got, want) {
            (Some(g), Some(w)) => g >= w - 1e-5,
            (None, None) => true,
            _ => false,
        };
        reached += usize::from(found && !fell_back);
    }
    // Inserts with queries interleaved (on a copy of the database, with room reserved: a
    // clone has no spare capacity, and the first insert would otherwise reallocate, and fault
    // in, every column of the copy inside the timed window).
    let mut db2 = db.clone();
    db2.reserve(cfg.inserts);
    let mut irng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xabc ^ n as u64);
    let (mut insert_s, mut qlat) = (0.0, Vec::with_capacity(cfg.inserts));
    let mut ilat = Vec::with_capacity(cfg.inserts);
    let pb = bar(
        cfg.progress,
        cfg.inserts as u64,
        &format!("|A|={n} {}: inserts", arm.name),
    );
    for i in 0..cfg.inserts {
        let t = Instant::now();
        model.extend(&mut db2, 1, &mut irng);
        let v2 = AssociationView::new(&db2, decay, 0, 0);
        if let Some(sync) = arm.sync.as_mut() {
            sync(&v2);
        }
        let dt = t.elapsed().as_secs_f64();
        insert_s += dt;
        ilat.push(dt * 1e6);
        let q = &queries[i % queries.len().max(1)];
        out.clear();
        let t = Instant::now();
        arm.retrieval.candidates(&v2, &context(q, cfg), &mut out);
        qlat.push(t.elapsed().as_secs_f64() * 1e6);
        pb.inc(1);
    }
    pb.finish_and_clear();
    drop(db2);
    let emb = (arm.embedding_bytes)(db);
    // The backend's own count where it has one (the process's growth also counts memory freed
    // by an earlier arm and reused, or not, by the allocator).
    let per = |b: usize| b as f64 / n.max(1) as f64;
    let index_bytes = held.map_or(grown, |(stored, _)| per(stored));
    let bytes = Bytes {
        anchors: (db.width() * 4) as f64,
        embeddings: emb,
        index_graph: (index_bytes - emb).max(0.0),
        metadata: metadata_bytes(db),
    };
    let total = lat.iter().sum::<f64>() / 1e6;
    ArmRow {
        size: n,
        arm: arm.name.clone(),
        p50_us: median(&lat),
        p99_us: percentile(&lat, 0.99),
        qps_one: m / total.max(1e-12),
        qps_all,
        recall: recall / m,
        agreement: agree as f64 / m,
        self_reach: if probes == 0 {
            1.0
        } else {
            reached as f64 / probes as f64
        },
        certified,
        fallbacks,
        tier_proofs,
        build_s,
        insert_per_s: cfg.inserts as f64 / insert_s.max(1e-12),
        insert_query_p99_us: percentile(&qlat, 0.99),
        bytes,
        bytes_total: bytes.total(),
        max_fit: USABLE_BYTES / bytes.total().max(1.0),
        index_allocated: held.map(|(_, allocated)| per(allocated)),
        build_growth: grown,
        insert_p50_us: median(&ilat),
    }
}

/// A full undirected exact scan of `db`: time and bandwidth. Each scan (up to 20 queries,
/// on one thread and on every core) follows a plain read of the same anchors, so that the
/// medians compare the scan with the read rate of its own rows under the same load as well
/// as with the run's bandwidth `bw`.
pub fn measure_scan(db: &AssociationDb, decay: &DecayTable, queries: &[BenchQuery], bw: &Bandwidth) -> ScanRow {
    let view = AssociationView::new(db, decay, 0, 0);
    let reps = queries.len().clamp(1, 20);
    let [mut one, mut all, mut read_one, mut read_all] = [(); 4].map(|_| Vec::with_capacity(reps));
    for q in queries.iter().take(reps) {
        let cq = undirected(&q.anchor, 10);
        read_one.push(time_read(db.anchors(), false));
        let t = Instant::now();
        std::hint::black_box(exact_top_k(&view, &cq));
        one.push(t.elapsed().as_secs_f64());
        read_all.push(time_read(db.anchors(), true));
        let t = Instant::now();
        std::hint::black_box(exact_top_k_par(&view, &cq));
        all.push(t.elapsed().as_secs_f64());
    }
    let bytes = (db.len() * (db.width() * 4 + 4)) as f64;
    let read_bytes = (db.anchors().len() * 4) as f64;
    let gbs = |bytes: f64, secs: &[f64]| bytes / median(secs) / 1e9;
    let (ogbs, agbs) = (gbs(bytes, &one), gbs(bytes, &all));
    let (rogbs, ragbs) = (gbs(read_bytes, &read_one), gbs(read_bytes, &read_all));
    ScanRow {
        size: db.len(),
        bytes_per_query: bytes,
        one_thread_ms: median(&one) * 1e3,
        all_cores_ms: median(&all) * 1e3,
        one_thread_gbs: ogbs,
        all_cores_gbs: agbs,
        one_thread_pct: 100.0 * ogbs / bw.one_thread_gbs,
        all_cores_pct: 100.0 * agbs / bw.all_cores_gbs,
        read_one_thread_gbs: rogbs,
        read_all_cores_gbs: ragbs,
        paired_one_thread_pct: 100.0 * ogbs / rogbs,
        paired_all_cores_pct: 100.0 * agbs / ragbs,
    }
}

/// The base vectors of the index-level sweep: every distinct anchor of `db`, first
/// occurrences in row order. Rows are compared by their bits through references into the
/// database, so the set costs a reference a row, not a copy.
pub fn distinct_vectors(db: &AssociationDb) -> Vec<Vec<f32>> {
    /// A row hashed and compared by its bits.
    struct Bits<'a>(&'a [f32]);
    impl PartialEq for Bits<'_> {
        fn eq(&self, other: &Self) -> bool {
            self.0
                .iter()
                .map(|v| v.to_bits())
                .eq(other.0.iter().map(|v| v.to_bits()))
        }
    }
    impl Eq for Bits<'_> {}
    impl std::hash::Hash for Bits<'_> {
        fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
            self.0.iter().for_each(|v| h.write_u32(v.to_bits()));
        }
    }
    let mut seen = std::collections::HashSet::with_capacity(db.len());
    db.anchors()
        .chunks_exact(db.width())
        .filter(|r| seen.insert(Bits(r)))
        .map(<[f32]>::to_vec)
        .collect()
}

/// The exact top-`k` by inner product of each query over `base` (ids, sims; ties to the
/// lower id), all cores. Each query keeps its best k as it streams (`TopK`): sorting every
/// product held 120 MB a query on each core at 10⁷.
pub fn exact_ip(base: &[Vec<f32>], queries: &[Vec<f32>], k: usize) -> Vec<Vec<(u32, f32)>> {
    queries
        .par_iter()
        .map(|q| {
            let mut kept = TopK::new(k);
            for (i, b) in base.iter().enumerate() {
                kept.offer(i as u32, dot(q, b));
            }
            let mut out = Vec::with_capacity(k);
            kept.drain_scored_into(&mut out);
            out
        })
        .collect()
}

/// Our index libraries in the index-level sweep: the name each row carries, and how the index
/// is built for `dim` and `n` points at sweep point ef = 1 (a search for k′ results then runs at
/// ef = k′, so each sweep point asks for max(ef, 10) and keeps the best 10).
/// USearch runs with both storages, so that what f16 rounding costs the graph shows beside
/// what the graph costs.
pub const OUR_LIBS: [&str; 4] = ["xmmm hnsw_rs", "xmmm usearch f16", "xmmm usearch f32", "xmmm graph"];

/// A lib's name on the command line: `xmmm usearch f32` is `usearch-f32`.
pub fn short_lib(lib: &str) -> String {
    lib.trim_start_matches("xmmm ").replace(' ', "-")
}

fn our_index(lib: &str, dim: usize, n: usize, cfg: &RetrievalConfig) -> Box<dyn VectorIndex + Sync> {
    let usearch = |storage| {
        UsearchIndex::new(
            dim,
            UsearchParams {
                connectivity: cfg.hnsw.max_connections,
                expansion_add: cfg.hnsw.ef_construction,
                expansion_search: 1,
                storage,
                capacity: n.max(1),
                ..UsearchParams::default()
            },
        )
        .unwrap_or_else(|e| panic!("usearch index: {e}"))
    };
    match lib {
        "xmmm usearch f16" => Box::new(usearch(Storage::F16)),
        "xmmm usearch f32" => Box::new(usearch(Storage::F32)),
        "xmmm graph" => Box::new(GraphIndex::new(
            dim,
            HnswParams {
                ef_search: 1,
                capacity: n.max(1),
                ..cfg.hnsw
            },
        )),
        _ => Box::new(HnswIndex::new(
            dim,
            HnswParams {
                ef_search: 1,
                capacity: n.max(1),
                ..cfg.hnsw
            },
        )),
    }
}

/// Search `kk` and keep the best 10 by the exact inner product (timed with the search: an
/// f16 index orders its results by rounded scores, and near-ties are common in experience
/// data, so its own first 10 are not the best 10 it found; the NAI re-scores the same way).
fn search_reranked(index: &(dyn VectorIndex + Sync), base: &[Vec<f32>], q: &[f32], kk: usize) -> Vec<(u32, f32)> {
    let mut got: Vec<(u32, f32)> = index
        .search(q, kk)
        .iter()
        .map(|&(i, _)| (i, dot(q, &base[i as usize])))
        .collect();
    got.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    got.truncate(10);
    got
}

/// The index-level ef sweep of each of our backends ([`OUR_LIBS`]) on `base` with `queries`
/// (and ground truth).
pub fn ann_sweep(
    base: &[Vec<f32>],
    queries: &[Vec<f32>],
    truth: &[Vec<(u32, f32)>],
    probes: &[u32],
    cfg: &RetrievalConfig,
) -> Vec<AnnRow> {
    OUR_LIBS
        .iter()
        .filter(|lib| cfg.ann_libs.is_empty() || cfg.ann_libs.iter().any(|s| *s == short_lib(lib)))
        .flat_map(|lib| ann_sweep_one(lib, base, queries, truth, probes, cfg))
        .collect()
}

fn ann_sweep_one(
    lib: &str,
    base: &[Vec<f32>],
    queries: &[Vec<f32>],
    truth: &[Vec<(u32, f32)>],
    probes: &[u32],
    cfg: &RetrievalConfig,
) -> Vec<AnnRow> {
    let n = base.len();
    let dim = base.first().map_or(0, Vec::len);
    let pb = bar(cfg.progress, 1, &format!("ann n={n}: {lib} build"));
    let rss0 = rss_bytes();
    let t = Instant::now();
    let mut index = our_index(lib, dim, n, cfg);
    let items: Vec<(u32, &[f32])> = base.iter().enumerate().map(|(i, v)| (i as u32, &v[..])).collect();
    // One batch, as a library's bulk add takes them (the graph links a batch the highest
    // level first, each level shuffled; hnsw_rs and USearch insert it from all cores).
    index.insert_batch(&items);
    let build_s = t.elapsed().as_secs_f64();
    let bpp = rss_bytes().saturating_sub(rss0) as f64 / n.max(1) as f64;
    pb.finish_and_clear();
    let mut rows = Vec::new();
    // An index whose similarities are the f32 inner products (to 10⁻⁴) is searched as the
    // peers are: a beam of ef, its best 10 returned (and re-ranked, which changes nothing).
    // One that reports rounded similarities (f16) returns its whole beam, re-ranked exactly.
    let exact_sims = index.similarity_tolerance() < 1e-4;
    for &ef in &cfg.ef_sweep {
        let kk = if exact_sims { 10 } else { ef.max(10) };
        index.set_beam(if exact_sims { ef.max(10) } else { 1 });
        let mut lat = Vec::with_capacity(queries.len());
        let mut recall = 0.0;
        for (q, tr) in queries.iter().zip(truth) {
            let t = Instant::now();
            let got = search_reranked(index.as_ref(), base, q, kk);
            lat.push(t.elapsed().as_secs_f64() * 1e6);
            recall += recall_at_k(&got, tr);
        }
        let t = Instant::now();
        queries.par_iter().for_each(|q| {
            std::hint::black_box(search_reranked(index.as_ref(), base, q, kk));
        });
        let qps_all = queries.len() as f64 / t.elapsed().as_secs_f64();
        let reach = probes
            .iter()
            .filter(|&&j| {
                let v = &base[j as usize];
                let own = dot(v, v);
                search_reranked(index.as_ref(), base, v, kk)
                    .iter()
                    .any(|&(i, s)| i == j || s >= own - 1e-6)
            })
            .count();
        let m = queries.len().max(1) as f64;
        rows.push(AnnRow {
            size: n,
            lib: lib.into(),
            ef,
            recall10: recall / m,
            p50_us: median(&lat),
            p99_us: percentile(&lat, 0.99),
            qps_one: m / (lat.iter().sum::<f64>() / 1e6).max(1e-12),
            qps_all,
            build_s,
            bytes_per_point: bpp,
            self_reach: reach as f64 / probes.len().max(1) as f64,
        });
    }
    rows
}

/// The index-level section at one size: our indexes' ef sweep ([`ann_sweep`]) and, when
/// `export` is given, the peers' on the same distinct anchors (in the database's order, or
/// shuffled with [`RetrievalConfig::ann_shuffle`]), queries (the queries' anchors,
/// undirected), exact top 10 by the inner product and self-reachability probes.
pub fn index_level(
    db: &AssociationDb,
    queries: &[BenchQuery],
    cfg: &RetrievalConfig,
    export: Option<&PeerRunner<'_>>,
) -> Vec<AnnRow> {
    let (base, qv) = index_level_data(db, queries, cfg);
    index_level_on(db.len(), &base, &qv, cfg, export)
}

/// The vectors [`index_level`] indexes and asks: the distinct anchors of `db` (shuffled with
/// [`RetrievalConfig::ann_shuffle`]) and the queries' anchors.
pub fn index_level_data(
    db: &AssociationDb,
    queries: &[BenchQuery],
    cfg: &RetrievalConfig,
) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let mut base = distinct_vectors(db);
    if cfg.ann_shuffle {
        base.shuffle(&mut ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5_4ff1e));
    }
    (base, queries.iter().map(|q| q.anchor.clone()).collect())
}

/// [`index_level`] on its vectors ([`index_level_data`]) for a database of `size` rows, so
/// that a caller can drop the database before the indexes are built, as
/// `examples/ann_sweep` does for 10⁷.
pub fn index_level_on(
    size: usize,
    base: &[Vec<f32>],
    qv: &[Vec<f32>],
    cfg: &RetrievalConfig,
    export: Option<&PeerRunner<'_>>,
) -> Vec<AnnRow> {
    let truth = exact_ip(base, qv, 10);
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 77);
    let probes: Vec<u32> = (0..cfg.self_probes.min(base.len()))
        .map(|_| rng.random_range(0..base.len()) as u32)
        .collect();
    let mut rows = ann_sweep(base, qv, &truth, &probes, cfg);
    if let Some(f) = export {
        rows.extend(f(size, base, qv, &truth, &probes));
    }
    rows
}

/// Brings an arm's index up to date with the view (timed as the build).
type SyncFn = Box<dyn FnMut(&AssociationView<'_>) + Send>;

/// Runs the peers on one size's exported data: (n, base vectors, queries, exact top-k per
/// query, self-reachability probes) → their sweep rows.
pub type PeerRunner<'a> = dyn Fn(usize, &[Vec<f32>], &[Vec<f32>], &[Vec<(u32, f32)>], &[u32]) -> Vec<AnnRow> + 'a;

/// The whole benchmark. `peers` (if given) runs the Python peers on each sweep's exported
/// data in `dir` and returns their rows.
pub fn run_retrieval(
    cfg: &RetrievalConfig,
    model: &ExperienceModel,
    bandwidth: Bandwidth,
    export: Option<&PeerRunner<'_>>,
) -> RetrievalReport {
    let decay = DecayTable::new(&Params::default());
    let arms: Vec<String> = if cfg.arms.is_empty() {
        ARMS.iter().map(|s| s.to_string()).collect()
    } else {
        cfg.arms.clone()
    };
    let mut rows = Vec::new();
    let mut scans = Vec::new();
    let mut gut_feel = Vec::new();
    let mut threading = Vec::new();
    let mut ann = Vec::new();
    let mut id_by_size = Vec::new();
    let mut db_bytes = Vec::new();
    let recorded_db = model.database(model.recorded_len(), cfg.seed);
    let id_recorded = intrinsic_dimension(&recorded_db, 2000);
    for &n in &cfg.sizes {
        let rss0 = rss_bytes();
        let db = model.database(n, cfg.seed ^ n as u64);
        let grown = rss_bytes().saturating_sub(rss0) as f64 / n.max(1) as f64;
        db_bytes.push((n, (db.width() * 4) as f64 + metadata_bytes(&db), grown));
        id_by_size.push((n, intrinsic_dimension(&db, 2000)));
        let queries = model.queries(cfg.queries.max(1), cfg.seed ^ (n as u64).rotate_left(17));
        let view = AssociationView::new(&db, &decay, 0, 0);
        let exact: Vec<Vec<(u32, f32)>> = queries
            .par_iter()
            .map(|q| exact_top_k(&view, &context(q, cfg)))
            .collect();
        scans.push(measure_scan(&db, &decay, &queries, &bandwidth));
        // The arms before the gut-feel section: an arm's growth while built is then measured
        // before the gut-feel planes' temporaries are freed for it to reuse (at the first size,
        // the first arm's growth is what it holds).
        for name in &arms {
            if let Some(arm) = make_arm(name, cfg, n) {
                rows.push(measure_arm(arm, &db, model, &queries, &exact, &decay, cfg));
            }
        }
        gut_feel.extend(measure_gut_feel(&db, &decay, &queries));
        if n <= cfg.ann_max {
            threading.extend(measure_threading(&db, &decay, &queries, cfg));
            ann.extend(index_level(&db, &queries, cfg, export));
        }
    }
    let (_, missing) = super::arm_availability();
    RetrievalReport {
        config: cfg.clone(),
        machine: super::machine::cpu_description(),
        bandwidth,
        recorded: model.recorded_len(),
        width: model.width(),
        recorded_duplicates: model.duplicate_fraction,
        id_recorded,
        id_by_size,
        db_bytes,
        rows,
        scans,
        gut_feel,
        threading,
        ann,
        unavailable: missing
            .into_iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
    }
}

/// Where `xmmm bench retrieval` writes by default.
pub fn default_out() -> PathBuf {
    PathBuf::from("bench-out/retrieval")
}
