//! Plane 1, the Neural Association Index (NAI): candidate retrieval from a vector index.
//!
//! # Segments
//!
//! The NAI keeps itself in sync with the database through the read-only view: when
//! `view.len()` exceeds what it has indexed, it encodes the new anchors (anchors never change
//! once stored) into a small *mutable segment* searched exactly; when that segment exceeds
//! [`NaiConfig::segment_cap`], it is flushed into the *index segment* (HNSW by default),
//! which is partitioned by prime drive (one index per prime drive, so the directed queries'
//! prime-drive filter costs nothing; an undirected query searches every part). A large
//! backlog (a loaded checkpoint) goes straight to the index in one batch. A query searches
//! both segments: every entry of the mutable segment, and the top `k′` of each index part.
//! Codes whose stored form ([`VectorIndex::stored_form`]: on f16 storage, the f16 rounding)
//! equals an indexed one's are kept out of the graph as aliases of the first.
//! A database that is shorter than what was indexed, of another width, or whose first or
//! last indexed anchor differs (a different database), is re-indexed.
//!
//! # Filters and the certified superset
//!
//! The index knows nothing of Impact Factors or Correlation Sensitivities, so
//! [`Nai::candidates`] over-fetches (`k′ = max(initial_fetch, over_fetch·k)`), recomputes each
//! returned similarity exactly from the database, and keeps those that pass the query's
//! filters (prime drive, IF ≥ min_impact, sim ≥ CS_j · cs_scale). Since every IF is at most
//! `view.db().impact_bound()`, an association not returned, whose similarity is at most the
//! similarity `s_last` of the last index result, scores at most `bound · s_last`. When that is
//! below the k-th best exact score found (the query's `k`; for k = 1 this is "below the best
//! IF · sim found"), the returned set contains the exact top-k: the result is *certified*.
//! Otherwise `k′` doubles, up to [`NaiConfig::max_fetch`]; past that the NAI falls back to the
//! core's exact scan (or, with `exact_fallback` off, returns what it has, *uncertified*).
//!
//! The certificate is exact for an exact index ([`crate::FlatIndex`]). For HNSW it is
//! conditional on the index having returned the true top-k′ by similarity (its recall, which
//! `tests/recall.rs` measures); a point HNSW cannot reach is never returned at any ef. An
//! index answer shorter than `k′` that does not cover the whole index is never certified by
//! this bound.
//!
//! # The IF-tier certificate
//!
//! The bound above uses the largest IF in the database, and experience is skewed: in the
//! benchmark's data 1–2 % of associations have IF near 1 and 90 % about 0.01, so the bound
//! almost never falls below the k-th score. The core keeps [`ImpactTiers`]: per prime drive,
//! who has a written IF above θ_t = 2^−(t+1)/2. Every association outside tiers 0..=t scores
//! at most θ_t · min(1, s_last), so when that is below the k-th best score found, reading the
//! members of tiers 0..=t exactly completes the exact top k ([`NaiStats::tier_certified`]).
//! Taking the similarity bound as 1 gives a *proof* that does not depend on the index's
//! recall ([`NaiStats::tier_proofs`]); it is tried first, then the form with s_last. A
//! member set larger than [`NaiConfig::tier_scan`] × the searched part is not read (the
//! query widens or falls back instead). Since the proof needs nothing the search found, the
//! tiers are read once before any search ([`NaiConfig::tiers_first`]): a query they prove
//! is answered without searching the index (spec-notes §37). IF updates still never touch the index: the tiers
//! are the core's, kept exact on every IF write.
//!
//! Per-query outcomes are counted in [`NaiStats`], readable through a shared handle
//! ([`Nai::stats_handle`]) after the NAI has been boxed into the agent's `Planes`.
//!
//! `nearest` (store-or-update) uses the same index and widening: certified when the last
//! index similarity is below both the best match found and the merge threshold. At the
//! widening limit without that certificate it returns the best match found, uncertified, and
//! scans exactly only when it found none ([`NaiConfig::nearest_exact_fallback`]: always).

use std::collections::{BinaryHeap, HashMap, VecDeque};
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use xmmm_core::association::{AssociationDb, AssociationId, CodedRows, ImpactTiers, dot};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, Recall, SerialScan, TopK, exact_nearest};

use crate::encoder::{AnchorEncoder, Encoder};
use crate::graph::GraphIndex;
use crate::index::{FlatIndex, HnswIndex, HnswParams, Layered, SharedIndexFactory, VectorIndex};
use crate::usearch_index::{Storage, UsearchIndex, UsearchParams};

/// NAI parameters.
#[derive(Debug, Clone, Copy)]
pub struct NaiConfig {
    /// The mutable segment is flushed into the index when it holds more than this.
    pub segment_cap: usize,
    /// The smallest first fetch k′.
    pub initial_fetch: usize,
    /// The first fetch is `over_fetch · k` (at least `initial_fetch`).
    pub over_fetch: usize,
    /// The widening limit: k′ doubles up to this.
    pub max_fetch: usize,
    /// At the limit without a certificate, fall back to the exact scan (else return what was
    /// found, counted as uncertified).
    pub exact_fallback: bool,
    /// `nearest` at the limit without a certificate: `false` (the default) returns the best
    /// match found when there is one and scans exactly only when there is none; `true` always
    /// scans (spec-notes §32).
    pub nearest_exact_fallback: bool,
    /// An index part of at most `scan_ratio · k′` entries is scanned exactly instead of
    /// searched (0: never; and never a part of more than `scan_ratio · max_fetch`, whose ids
    /// the NAI no longer lists). An HNSW search with beam ef ≥ k′ evaluates on the order of
    /// ef · M distances, so below this size a scan costs no more, and it exhausts the part
    /// (the certificate becomes a proof for it). Qdrant's `full_scan_threshold` is the same
    /// idea with a fixed size.
    pub scan_ratio: usize,
    /// Margin added to the last similarity before the certificate comparison (f32 rounding
    /// in the index's distances).
    pub epsilon: f32,
    /// The IF-tier certificate may read at most this fraction of the searched index part's
    /// size in high-IF associations (0: never; see the module doc).
    pub tier_scan: f32,
    /// Read the IF tiers before searching the index: when they prove the top k alone
    /// (every association outside the tiers read scores below the k-th, whatever its
    /// similarity), the query needs no search (spec-notes §37). Otherwise the search runs
    /// as without it and the tiers are read again with what it found.
    pub tiers_first: bool,
    /// HNSW parameters (for [`Nai::hnsw`]).
    pub hnsw: HnswParams,
    /// USearch parameters (for [`Nai::usearch`]).
    pub usearch: UsearchParams,
    /// The vector storage of the crate's graph (for [`Nai::graph`]; f32 by default).
    pub graph_storage: Storage,
}

impl Default for NaiConfig {
    fn default() -> Self {
        Self {
            segment_cap: 1024,
            initial_fetch: 32,
            over_fetch: 4,
            max_fetch: 1024,
            exact_fallback: true,
            nearest_exact_fallback: false,
            scan_ratio: 16,
            epsilon: 1e-5,
            tier_scan: 0.25,
            tiers_first: true,
            hnsw: HnswParams::default(),
            usearch: UsearchParams::default(),
            graph_storage: Storage::F32,
        }
    }
}

/// Per-query outcome counters (a snapshot).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NaiStats {
    /// `candidates` calls.
    pub queries: u64,
    /// … whose result was certified (or complete), the tier certificates included.
    pub certified: u64,
    /// … certified by the IF tiers (the high-IF associations read exactly).
    pub tier_certified: u64,
    /// … of which proofs: every association outside the tiers read scores below the k-th
    /// best whatever its similarity, so the index's recall does not matter.
    pub tier_proofs: u64,
    /// … that fell back to the exact scan.
    pub fallbacks: u64,
    /// … returned uncertified (only with `exact_fallback` off).
    pub uncertified: u64,
    /// Index searches in all (each widening is one more).
    pub searches: u64,
    /// `nearest` calls.
    pub nearest_queries: u64,
    /// … certified.
    pub nearest_certified: u64,
    /// … that fell back to the exact scan.
    pub nearest_fallbacks: u64,
    /// … that returned the best match found at the widening limit, uncertified (with
    /// [`NaiConfig::nearest_exact_fallback`] off).
    pub nearest_uncertified: u64,
    /// Index searches made by `nearest` calls (part of [`Self::searches`]).
    pub nearest_searches: u64,
    /// Rows of the copied IF tiers that the tier reads passed over or read, in all (each
    /// read counts its tiers' rows once).
    pub tier_rows: u64,
    /// … of which were bounded one by one: the rows of the blocks whose bound reached the
    /// k-th score (the others were passed over with their block).
    pub tier_rows_bounded: u64,
    /// Tier members whose similarity the tier reads computed from their full anchors, in
    /// all: the copied tiers' members whose row bound reached the k-th score, and the
    /// uncopied tiers' (IF ≤ 0.25) members.
    pub tier_members_read: u64,
}

impl NaiStats {
    /// Fraction of `candidates` queries that were certified.
    pub fn certified_fraction(&self) -> f64 {
        if self.queries == 0 {
            1.0
        } else {
            self.certified as f64 / self.queries as f64
        }
    }
}

/// Shared counters behind [`NaiStats`].
#[derive(Debug, Default)]
pub struct NaiCounters {
    c: [AtomicU64; 15],
}

impl NaiCounters {
    fn bump(&self, i: usize) {
        self.add(i, 1);
    }

    fn add(&self, i: usize, v: u64) {
        self.c[i].fetch_add(v, Ordering::Relaxed);
    }

    /// A snapshot.
    pub fn get(&self) -> NaiStats {
        let g = |i: usize| self.c[i].load(Ordering::Relaxed);
        NaiStats {
            queries: g(0),
            certified: g(1),
            fallbacks: g(2),
            uncertified: g(3),
            searches: g(4),
            nearest_queries: g(5),
            nearest_certified: g(6),
            nearest_fallbacks: g(7),
            tier_certified: g(8),
            tier_proofs: g(9),
            nearest_searches: g(10),
            nearest_uncertified: g(11),
            tier_rows: g(12),
            tier_rows_bounded: g(13),
            tier_members_read: g(14),
        }
    }
}

const QUERIES: usize = 0;
const CERTIFIED: usize = 1;
const FALLBACKS: usize = 2;
const UNCERTIFIED: usize = 3;
const SEARCHES: usize = 4;
const N_QUERIES: usize = 5;
const N_CERTIFIED: usize = 6;
const N_FALLBACKS: usize = 7;
const TIER_CERTIFIED: usize = 8;
const TIER_PROOFS: usize = 9;
const N_SEARCHES: usize = 10;
const N_UNCERTIFIED: usize = 11;
const TIER_ROWS: usize = 12;
const TIER_ROWS_BOUNDED: usize = 13;
const TIER_MEMBERS_READ: usize = 14;

/// The Neural Association Index over index backend `I`.
pub struct Nai<I: VectorIndex = HnswIndex> {
    config: NaiConfig,
    encoder: AnchorEncoder,
    factory: SharedIndexFactory<I>,
    /// One index segment per prime drive (built on first use; layers shared with forks).
    parts: Vec<Option<Layered<I>>>,
    /// The ids in each index part (representatives; their aliases are in `aliases`), while
    /// the part may be scanned (at most `scan_ratio · max_fetch` of them); `None` once it has
    /// grown past that (4 bytes an association no longer held).
    part_ids: Vec<Option<Vec<u32>>>,
    built: bool,
    /// The first and last indexed anchors, to detect a different database of the same width.
    ends: Vec<f32>,
    segment: FlatIndex,
    width: usize,
    indexed: usize,
    counters: Arc<NaiCounters>,
    serial: SerialScan,
    code: Vec<f32>,
    /// Scratch: a representative's code, for the exact-duplicate lookup.
    rep_code: Vec<f32>,
    /// Scratch: stored forms ([`VectorIndex::stored_form`]) of a code and of a representative's.
    form: Vec<f32>,
    rep_form: Vec<f32>,
    found: Vec<(u32, f32)>,
    /// Scratch: the best candidates of the query being answered.
    top: TopK,
    /// Scratch of the IF-tier read.
    tier_scratch: TierScratch,
    /// Representatives in the index segment, by a hash of their stored form's bits.
    reps: Reps,
    /// Ids whose stored form equals a representative's, by representative (kept out of the
    /// index).
    aliases: HashMap<u32, Vec<u32>>,
}

/// Representatives by a hash of their stored form, folded to 32 bits: one id per key (an
/// 8-byte slot, the NAI's largest structure beside the index), and apart the keys that
/// several share (the callers compare stored forms, so a shared key only costs a look).
#[derive(Debug, Clone, Default)]
struct Reps {
    first: HashMap<u32, u32>,
    more: HashMap<u32, Vec<u32>>,
}

impl Reps {
    fn key(h: u64) -> u32 {
        (h ^ (h >> 32)) as u32
    }

    /// The representatives under hash `h`, in the order they were added.
    fn get(&self, h: u64) -> impl Iterator<Item = u32> + '_ {
        let h = Self::key(h);
        let more = self.more.get(&h).map_or(&[][..], Vec::as_slice);
        self.first.get(&h).copied().into_iter().chain(more.iter().copied())
    }

    fn push(&mut self, h: u64, id: u32) {
        let h = Self::key(h);
        match self.first.entry(h) {
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(id);
            }
            std::collections::hash_map::Entry::Occupied(_) => self.more.entry(h).or_default().push(id),
        }
    }

    fn clear(&mut self) {
        self.first.clear();
        self.more.clear();
    }
}

fn code_hash(code: &[f32]) -> u64 {
    let mut h = DefaultHasher::new();
    for v in code {
        v.to_bits().hash(&mut h);
    }
    h.finish()
}

/// Add `rep` and the ids aliased to it to a search's `found` list (similarity filled later).
pub(crate) fn push_with_aliases(found: &mut Vec<(u32, f32)>, rep: u32, aliases: &HashMap<u32, Vec<u32>>) {
    found.push((rep, 0.0));
    if let Some(al) = aliases.get(&rep) {
        found.extend(al.iter().map(|&j| (j, 0.0)));
    }
}

/// One entry per id in `found` once exact-duplicate lookups appended past `before` (the graph
/// may have returned the same ids).
pub(crate) fn dedup_found(found: &mut Vec<(u32, f32)>, before: usize) {
    if found.len() > before {
        found.sort_unstable_by_key(|f| f.0);
        found.dedup_by_key(|f| f.0);
    }
}

/// Offer `found` (ids with exact similarities) to `top` under `query`'s filters (prime
/// drive, IF ≥ min_impact, sim ≥ CS_j · cs_scale), scored by IF · sim.
pub(crate) fn score_found(view: &AssociationView<'_>, query: &ContextQuery<'_>, found: &[(u32, f32)], top: &mut TopK) {
    let db = view.db();
    for &(id, sim) in found {
        let a = AssociationId(id);
        if query.prime_drive.is_some_and(|pd| db.prime_drive(a) != pd) {
            continue;
        }
        let f = view.impact(a);
        let s = sim.clamp(0.0, 1.0);
        if f < query.min_impact || s < db.correlation_sensitivity(a) * query.cs_scale {
            continue;
        }
        top.offer(id, f * s);
    }
}

/// The IF-tier certificate (spec-notes §26). `found` holds what a search returned and `top`
/// the best of those that passed the filters ([`score_found`]); `unseen` bounds the exact
/// similarity of every association the search did not return (`+∞`: unknown).
///
/// Tiers are read best first. A member of tier t has IF ≤ θ_{t−1}, so one whose similarity
/// cannot lift that to the k-th score kept so far is passed over without reading its IF or
/// CS, and the others are offered to `top`. In the copied tiers (IF > 0.25) members are
/// bounded in two steps ([`CodedRows`]): per block of 32 from the block's centre and
/// radius, and in the blocks whose bound reaches the k-th score per member from its row (its
/// IF now, exactly, times an upper bound of its similarity from the f16 code of its
/// anchor's offset from the block's centre, half the anchor's bytes: spec-notes §36). Blocks
/// are opened best bound first, and in each the members whose bound reaches the k-th score
/// are read at once (spec-notes §37): their similarity computed exactly from the row's own
/// copy of their anchor (the database's f32 values, in block order: spec-notes §34), their
/// IF now from the row, and their CS read only when the score reaches the k-th, until no
/// block's bound reaches the k-th score. Once
/// tiers 0..=t are read, every other association has IF ≤ θ_t and so scores at most
/// θ_t · min(1, unseen⁺): when that is below the k-th best score, `top` holds the exact top
/// k. With the similarity bound taken as 1 this is a *proof*, independent of the index;
/// reading goes on for one while the members read stay within `budget`, and otherwise the
/// first form that held with `unseen` is returned. `None`: no certificate within the budget.
///
/// `scratch` keeps the uncopied members' similarities to the query between calls for the
/// same query (members are read in the same order each time), so that a second read after
/// the search has widened costs no dot products for what the first one read: call
/// [`TierScratch::new_query`] before the first read of a query.
pub(crate) fn tier_certificate(
    view: &AssociationView<'_>,
    query: &ContextQuery<'_>,
    found: &[(u32, f32)],
    top: &mut TopK,
    unseen: f32,
    budget: usize,
    scratch: &mut TierScratch,
) -> Option<bool> {
    if budget == 0 {
        return None;
    }
    let db = view.db();
    let tiers = db.impact_tiers();
    let drives: Vec<u8> = match query.prime_drive {
        Some(pd) => vec![pd],
        None => (0..db.drive_count().min(256)).map(|d| d as u8).collect(),
    };
    let s_unseen = if unseen.is_finite() {
        unseen.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let mut seen: Vec<u32> = found.iter().map(|f| f.0).collect();
    seen.sort_unstable();
    let (mut read, mut conditional) = (0, false);
    let mut at = 0usize;
    let q_norm = CodedRows::query_norm(query.anchor);
    let TierScratch {
        sims,
        bounds,
        order,
        counts,
    } = scratch;
    for t in 0..ImpactTiers::COUNT {
        let n: usize = drives.iter().map(|&pd| tiers.members(pd, t).len()).sum();
        if read + n > budget {
            break;
        }
        read += n;
        let ceiling = if t == 0 { 1.0 } else { ImpactTiers::threshold(t - 1) };
        for &pd in &drives {
            let ids = tiers.members(pd, t);
            let base = at;
            at += ids.len();
            // Offer member `m` (not yet offered) to `top`, from its exact similarity `s` and
            // IF now `f`. A score below the k-th cannot enter `top`, so its CS is not read.
            let offer = |m: usize, s: f32, f: f32, top: &mut TopK| {
                let j = ids[m];
                if f * s < top.floor() {
                    return;
                }
                let a = AssociationId(j);
                if f < query.min_impact || s < db.correlation_sensitivity(a) * query.cs_scale {
                    return;
                }
                top.offer(j, f * s);
            };
            let Some(rows) = tiers.member_codes(pd, t) else {
                for (m, &j) in ids.iter().enumerate() {
                    if seen.binary_search(&j).is_ok() {
                        continue;
                    }
                    let ordinal = base + m;
                    let s = match sims.get(ordinal) {
                        Some(&v) if !v.is_nan() => v,
                        _ => {
                            counts[2] += 1;
                            let v = dot(query.anchor, db.anchor(AssociationId(j))).clamp(0.0, 1.0);
                            if sims.len() <= ordinal {
                                sims.resize(ordinal + 1, f32::NAN);
                            }
                            sims[ordinal] = v;
                            v
                        }
                    };
                    if ceiling * s < top.floor() {
                        continue;
                    }
                    offer(m, s, view.impact(AssociationId(j)), top);
                }
                continue;
            };
            // A copied tier: bound each block's members from its centre, then, best bound
            // first, open blocks: bound each member from its f16 code and written IF (the
            // decayed IF exactly) and read at once, exactly from the row's anchor, each whose
            // bound reaches the k-th score. The k-th score reaches its final value within the
            // first few blocks, and reading stops when no block's bound reaches it. No bound
            // is below the score from the anchor (rounding is monotone), so a member passed
            // over, alone or with its block, would not have entered `top`, and the answer
            // does not depend on the order of reading (spec-notes §37).
            let (decay, now) = (view.decay(), view.period());
            counts[0] += rows.len() as u64;
            rows.block_bounds(query.anchor, q_norm, decay, now, bounds);
            let floor = top.floor();
            order.clear();
            order.extend(
                bounds
                    .iter()
                    .enumerate()
                    .filter(|&(_, &b)| b >= floor)
                    .map(|(b, &v)| ByBound(v, b as u32)),
            );
            let mut blocks = BinaryHeap::from(std::mem::take(order));
            // The next few blocks to open, taken from the heap early so that their rows load
            // (`prefetch_block`) while the ones before them are read; the order is the heap's.
            let mut ahead: VecDeque<ByBound> = VecDeque::with_capacity(PREFETCH_BLOCKS);
            loop {
                while ahead.len() < PREFETCH_BLOCKS {
                    match blocks.pop() {
                        Some(next) if next.0 >= top.floor() => {
                            rows.prefetch_block(next.1 as usize);
                            ahead.push_back(next);
                        }
                        // The floor only rises: no block left in the heap reaches it again.
                        Some(_) => blocks.clear(),
                        None => break,
                    }
                }
                let Some(ByBound(bound, b)) = ahead.pop_front() else {
                    break;
                };
                if bound < top.floor() {
                    break;
                }
                let span = rows.block_rows(b as usize);
                counts[1] += span.len() as u64;
                bounds.clear();
                rows.score_bounds_of(query.anchor, q_norm, decay, now, span.clone(), bounds);
                for (m, &v) in span.zip(bounds.iter()) {
                    if v < top.floor() {
                        continue;
                    }
                    let j = ids[m];
                    if seen.binary_search(&j).is_ok() {
                        continue;
                    }
                    counts[2] += 1;
                    // The row's own copy of the anchor: the same f32 values as the
                    // database's, in block order (not one cache miss per member).
                    let s = dot(query.anchor, rows.anchor(m, db.width())).clamp(0.0, 1.0);
                    // The IF now from the row: bit-identical to `view.impact`, without
                    // reading the database's IF, period and decay flag.
                    offer(m, s, rows.written(m).at(decay, now), top);
                }
            }
            *order = blocks.into_vec();
        }
        let kth = top.floor();
        if ImpactTiers::threshold(t) < kth {
            return Some(true);
        }
        conditional |= ImpactTiers::threshold(t) * s_unseen < kth;
    }
    conditional.then_some(false)
}

/// How many blocks of a copied tier [`tier_certificate`] asks the CPU to load ahead of the
/// one it reads.
const PREFETCH_BLOCKS: usize = 2;

/// Buffers of [`tier_certificate`], kept between queries.
#[derive(Debug, Default)]
pub(crate) struct TierScratch {
    /// Per member read in order: its exact similarity (NaN: not computed), uncopied tiers only.
    sims: Vec<f32>,
    /// Score bounds of one copied tier's blocks, or of one block's members.
    bounds: Vec<f32>,
    /// The blocks whose bound reaches the k-th score (a heap's storage).
    order: Vec<ByBound>,
    /// Copied-tier rows read, of those bounded one by one, and members read from their
    /// anchors, since [`Self::take_counts`].
    counts: [u64; 3],
}

impl TierScratch {
    /// Forget the last query's similarities.
    pub(crate) fn new_query(&mut self) {
        self.sims.clear();
    }

    /// The copied-tier rows read and bounded one by one, and the members read from their
    /// anchors, since the last call ([`NaiStats::tier_rows`], [`NaiStats::tier_rows_bounded`],
    /// [`NaiStats::tier_members_read`]).
    pub(crate) fn take_counts(&mut self) -> [u64; 3] {
        std::mem::take(&mut self.counts)
    }
}

/// A member of a copied tier by its score bound (then by position, for a total order).
#[derive(Debug, Clone, Copy, PartialEq)]
struct ByBound(f32, u32);

impl Eq for ByBound {}

impl PartialOrd for ByBound {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for ByBound {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0).then(other.1.cmp(&self.1))
    }
}

/// What one widened search found.
struct Found {
    /// Upper bound on the similarity of any indexed association not in `found`
    /// (`-∞`: none left; `+∞`: unknown).
    unseen: f32,
    /// Whether every part searched answered exactly (so `unseen` does not rest on a graph's
    /// recall).
    exact: bool,
    /// The size of the largest index part searched.
    largest: usize,
}

impl Nai<HnswIndex> {
    /// An NAI on `hnsw_rs`.
    pub fn hnsw(config: NaiConfig) -> Self {
        let p = config.hnsw;
        Self::with_index(config, Arc::new(move |d| HnswIndex::new(d, p)))
    }
}

impl Nai<GraphIndex> {
    /// An NAI on the crate's own flat-array HNSW ([`GraphIndex`], with `config.hnsw`'s M and
    /// ef and `config.graph_storage`; in f32 its similarities are the inner products, in f16
    /// and i8 within the index's stated tolerance).
    pub fn graph(config: NaiConfig) -> Self {
        let (p, storage) = (config.hnsw, config.graph_storage);
        Self::with_index(config, Arc::new(move |d| GraphIndex::with_storage(d, p, storage)))
    }
}

impl Nai<UsearchIndex> {
    /// An NAI on USearch (f16 storage by default). Panics if USearch cannot create an index
    /// (it fails only on allocation).
    pub fn usearch(config: NaiConfig) -> Self {
        Self::with_index(config, UsearchIndex::factory(config.usearch))
    }
}

impl Nai<FlatIndex> {
    /// An NAI on the exact flat index (the reference: every certificate is a proof).
    pub fn flat(config: NaiConfig) -> Self {
        Self::with_index(config, Arc::new(FlatIndex::new))
    }
}

impl<I: VectorIndex> Nai<I> {
    /// An NAI whose index segment is built by `factory(width)`.
    pub fn with_index(config: NaiConfig, factory: SharedIndexFactory<I>) -> Self {
        Self {
            config,
            encoder: AnchorEncoder,
            factory,
            parts: Vec::new(),
            part_ids: Vec::new(),
            built: false,
            ends: Vec::new(),
            segment: FlatIndex::new(0),
            width: 0,
            indexed: 0,
            counters: Arc::new(NaiCounters::default()),
            serial: SerialScan::new(),
            code: Vec::new(),
            rep_code: Vec::new(),
            form: Vec::new(),
            rep_form: Vec::new(),
            found: Vec::new(),
            top: TopK::default(),
            tier_scratch: TierScratch::default(),
            reps: Reps::default(),
            aliases: HashMap::new(),
        }
    }

    /// A copy for one more agent forked from the same database (a trained agent tested on many
    /// layouts): it shares the index built so far instead of rebuilding it (copy-on-write
    /// [`Layered`] parts) and has its own mutable segment, duplicate maps and counters, so that
    /// nothing the fork stores is seen here or by another fork. It answers every query exactly
    /// as this NAI would, until the two databases diverge.
    pub fn fork(&self) -> Self {
        Self {
            config: self.config,
            encoder: self.encoder,
            factory: Arc::clone(&self.factory),
            parts: self.parts.clone(),
            part_ids: self.part_ids.clone(),
            built: self.built,
            ends: self.ends.clone(),
            segment: self.segment.clone(),
            width: self.width,
            indexed: self.indexed,
            counters: Arc::new(NaiCounters::default()),
            serial: SerialScan::new(),
            code: Vec::new(),
            rep_code: Vec::new(),
            form: Vec::new(),
            rep_form: Vec::new(),
            found: Vec::new(),
            top: TopK::default(),
            tier_scratch: TierScratch::default(),
            reps: self.reps.clone(),
            aliases: self.aliases.clone(),
        }
    }

    /// The counters, shared: still readable after the NAI is boxed into `Planes`.
    pub fn stats_handle(&self) -> Arc<NaiCounters> {
        Arc::clone(&self.counters)
    }

    /// A snapshot of the counters.
    pub fn stats(&self) -> NaiStats {
        self.counters.get()
    }

    /// Associations kept out of the index's graph as aliases of one with the same stored
    /// form (returned with it; see [`VectorIndex::stored_form`]).
    pub fn aliased(&self) -> usize {
        self.aliases.values().map(Vec::len).sum()
    }

    /// Associations indexed so far (both segments).
    pub fn indexed(&self) -> usize {
        self.indexed
    }

    /// Bytes held by the index parts and the mutable segment, from the backends' own
    /// accounting (`None` when a backend cannot tell, as hnsw_rs cannot). The duplicate maps are
    /// not counted.
    pub fn index_memory_bytes(&self) -> Option<usize> {
        let parts: Option<usize> = self.parts.iter().flatten().map(Layered::memory_bytes).sum();
        Some(parts? + self.segment.memory_bytes()?)
    }

    /// Bytes stored by the index parts and the mutable segment (vectors and graph, without
    /// allocator slack: [`VectorIndex::stored_bytes`]).
    pub fn index_stored_bytes(&self) -> Option<usize> {
        let parts: Option<usize> = self.parts.iter().flatten().map(Layered::stored_bytes).sum();
        Some(parts? + self.segment.stored_bytes()?)
    }

    /// Entries in the mutable segment.
    pub fn segment_len(&self) -> usize {
        self.segment.len()
    }

    /// Bring the segments up to date with the database.
    pub fn sync(&mut self, view: &AssociationView<'_>) {
        let db = view.db();
        let w = db.width();
        let moved = self.indexed > 0
            && db.len() >= self.indexed
            && (db.anchor(AssociationId(0)) != &self.ends[..w.min(self.ends.len())]
                || db.anchor(AssociationId(self.indexed as u32 - 1)) != &self.ends[w.min(self.ends.len())..]);
        if w != self.width || db.len() < self.indexed || !self.built || moved {
            self.width = w;
            self.indexed = 0;
            self.built = true;
            self.parts.clear();
            self.part_ids.clear();
            self.segment = FlatIndex::new(self.encoder.dim(w));
            self.reps.clear();
            self.aliases.clear();
        }
        let n = db.len();
        if n == self.indexed {
            return;
        }
        // A large backlog goes straight to the index, keeping at most `segment_cap` recent ones.
        if n - self.indexed > self.config.segment_cap {
            let upto = n - self.config.segment_cap / 2;
            // One flat array of codes (one allocation, returned whole when dropped).
            let count = upto - self.indexed + self.segment.len();
            let dim = self.encoder.dim(self.width);
            let mut codes: Vec<f32> = Vec::with_capacity(count * dim);
            let mut ids: Vec<u32> = Vec::with_capacity(count);
            for (id, v) in self.segment.iter() {
                ids.push(id);
                codes.extend_from_slice(v);
            }
            self.segment.clear();
            for j in self.indexed..upto {
                self.encoder.encode(db.anchor(AssociationId(j as u32)), &mut self.code);
                ids.push(j as u32);
                codes.extend_from_slice(&self.code);
            }
            debug_assert_eq!(codes.len(), count * dim, "every code has the encoder's width");
            let items: Vec<(u32, &[f32])> = ids.iter().copied().zip(codes.chunks_exact(dim.max(1))).collect();
            self.add_to_index(db, &items);
            self.indexed = upto;
        }
        for j in self.indexed..n {
            self.encoder.encode(db.anchor(AssociationId(j as u32)), &mut self.code);
            self.segment.insert(j as u32, &self.code);
        }
        self.indexed = n;
        self.ends.clear();
        self.ends.extend_from_slice(db.anchor(AssociationId(0)));
        self.ends.extend_from_slice(db.anchor(AssociationId(n as u32 - 1)));
        if self.segment.len() > self.config.segment_cap {
            let segment = std::mem::take(&mut self.segment);
            let items: Vec<(u32, &[f32])> = segment.iter().collect();
            self.add_to_index(db, &items);
            self.segment = segment;
            self.segment.clear();
        }
    }

    /// Insert into the index segment, keeping codes whose stored form equals an indexed one's
    /// out of it (as aliases of the first, returned with it): an HNSW graph with many
    /// identical points forms islands that a search cannot reach (hnsw_rs keeps the nearest
    /// 2M back-edges, which are then all duplicates of each other; on f16 storage, anchors
    /// that differ by less than its rounding are identical points). Each alias is
    /// [covered](VectorIndex::cover) by its part, so the part's tolerance bounds it too.
    fn add_to_index(&mut self, db: &AssociationDb, items: &[(u32, &[f32])]) {
        let pds = db.prime_drives_raw();
        let mut fresh: Vec<Vec<(u32, &[f32])>> = Vec::new();
        let mut covered: Vec<(usize, &[f32])> = Vec::new();
        let dim = self.encoder.dim(self.width);
        if items.is_empty() {
            return;
        }
        // Stored forms are told by an index part (any: one factory makes them all); the first
        // batch makes the first part, empty, for that.
        if self.keyer().is_none() {
            let pd = pds[items[0].0 as usize] as usize;
            if self.parts.len() <= pd {
                self.parts.resize_with(pd + 1, || None);
                self.part_ids.resize_with(pd + 1, || Some(Vec::new()));
            }
            self.parts[pd] = Some(Layered::with_layer((self.factory)(dim)));
        }
        // A clone of the part's `Arc`, dropped before the inserts below (a shared top layer
        // would not take them).
        let keyer = Arc::clone(self.keyer().expect("a part exists"));
        let (mut rep_code, mut form, mut rep_form) = (Vec::new(), Vec::new(), Vec::new());
        'items: for &(id, code) in items {
            let pd = pds[id as usize];
            keyer.stored_form(code, &mut form);
            let h = code_hash(&form) ^ u64::from(pd);
            for rep in self.reps.get(h) {
                self.encoder.encode(db.anchor(AssociationId(rep)), &mut rep_code);
                keyer.stored_form(&rep_code, &mut rep_form);
                if pds[rep as usize] == pd && rep_form == form {
                    self.aliases.entry(rep).or_default().push(id);
                    covered.push((pd as usize, code));
                    continue 'items;
                }
            }
            self.reps.push(h, id);
            let pd = pd as usize;
            if fresh.len() <= pd {
                fresh.resize_with(pd + 1, Vec::new);
            }
            fresh[pd].push((id, code));
        }
        if self.parts.len() < fresh.len() {
            self.parts.resize_with(fresh.len(), || None);
            self.part_ids.resize_with(fresh.len(), || Some(Vec::new()));
        }
        drop(keyer);
        for (pd, batch) in fresh.iter().enumerate() {
            if batch.is_empty() {
                continue;
            }
            let part = self.parts[pd].get_or_insert_with(Layered::default);
            part.insert_batch(batch, || (self.factory)(dim));
            let ids = &mut self.part_ids[pd];
            if part.len() > self.config.scan_ratio.saturating_mul(self.config.max_fetch) {
                *ids = None;
            } else if let Some(ids) = ids {
                ids.extend(batch.iter().map(|b| b.0));
            }
        }
        for (pd, code) in covered {
            // A representative is in its part already (from this batch or an earlier one).
            if let Some(part) = &self.parts[pd] {
                part.cover(code);
            }
        }
    }

    /// Search both segments for `anchor`: the top `fetch` of each index part searched (every
    /// part, or `prime`'s), every entry of the mutable segment and of the parts small enough to
    /// scan, and the representatives of the query's stored form, each with its aliases; fills
    /// `self.found` with `(id, exact similarity)` (unclipped inner product).
    fn search(&mut self, view: &AssociationView<'_>, anchor: &[f32], fetch: usize, prime: Option<u8>) -> Found {
        self.counters.bump(SEARCHES);
        let db = view.db();
        let pds = db.prime_drives_raw();
        self.found.clear();
        self.encoder.encode(anchor, &mut self.code);
        for (id, _) in self.segment.iter() {
            self.found.push((id, 0.0));
        }
        let mut unseen = f32::NEG_INFINITY;
        let mut largest = 0;
        let mut exact = true;
        for (pd, part) in self.parts.iter().enumerate() {
            let Some(index) = part else { continue };
            if prime.is_some_and(|p| p as usize != pd) {
                continue;
            }
            largest = largest.max(index.len());
            if let Some(ids) = &self.part_ids[pd]
                && index.len() <= fetch.saturating_mul(self.config.scan_ratio)
            {
                // Small enough to scan: every entry is found, so nothing here is unseen.
                for &id in ids {
                    push_with_aliases(&mut self.found, id, &self.aliases);
                }
                continue;
            }
            let res = index.search(&self.code, fetch);
            exact &= index.is_exact();
            let u = if res.len() >= fetch {
                // The index's similarity can be off by its storage rounding (f16: ≤ 2·10⁻³,
                // bounded per query).
                let margin = self.config.epsilon + index.query_tolerance(&self.code);
                res.last().map_or(f32::NEG_INFINITY, |r| r.1 + margin)
            } else if res.len() >= index.len() || index.is_exact() {
                // Everything (an exact index returns fewer only when the rest are tombstoned).
                f32::NEG_INFINITY
            } else {
                f32::INFINITY
            };
            unseen = unseen.max(u);
            for r in &res {
                push_with_aliases(&mut self.found, r.0, &self.aliases);
            }
        }
        // Duplicates of the query's stored form are looked up by hash, not left to the graph:
        // an identical anchor is the store-or-update match (sim 1.0), and a graph search from
        // an entry point in an orthogonal cluster can miss it while the certificate passes
        // (observed in the corridor world of `tests/agreement.rs`).
        let before = self.found.len();
        let keyer = self.parts.iter().flatten().find_map(Layered::top);
        if let Some(keyer) = keyer {
            keyer.stored_form(&self.code, &mut self.form);
        }
        for (pd, part) in self.parts.iter().enumerate() {
            if part.is_none() || prime.is_some_and(|p| p as usize != pd) {
                continue;
            }
            let Some(keyer) = keyer else {
                continue;
            };
            for rep in self.reps.get(code_hash(&self.form) ^ pd as u64) {
                self.encoder.encode(db.anchor(AssociationId(rep)), &mut self.rep_code);
                keyer.stored_form(&self.rep_code, &mut self.rep_form);
                if pds[rep as usize] as usize == pd && self.rep_form == self.form {
                    push_with_aliases(&mut self.found, rep, &self.aliases);
                }
            }
        }
        dedup_found(&mut self.found, before);
        for f in &mut self.found {
            f.1 = dot(anchor, db.anchor(AssociationId(f.0)));
        }
        Found { unseen, exact, largest }
    }

    /// An index part's top layer, to tell stored forms with (`None` before the first part).
    fn keyer(&self) -> Option<&Arc<I>> {
        self.parts.iter().flatten().find_map(Layered::top)
    }

    /// The size of the largest index part a query with prime-drive filter `prime` searches
    /// (what [`Self::search`] reports as `largest`).
    fn largest_part(&self, prime: Option<u8>) -> usize {
        self.parts
            .iter()
            .enumerate()
            .filter(|&(pd, _)| prime.is_none_or(|p| p as usize == pd))
            .filter_map(|(_, part)| part.as_ref().map(|index| index.len()))
            .max()
            .unwrap_or(0)
    }

    /// Add a tier read's counts to the counters.
    fn count_tier_read(&self, scratch: &mut TierScratch) {
        let [rows, bounded, members] = scratch.take_counts();
        self.counters.add(TIER_ROWS, rows);
        self.counters.add(TIER_ROWS_BOUNDED, bounded);
        self.counters.add(TIER_MEMBERS_READ, members);
    }

    fn first_fetch(&self, k: usize) -> usize {
        (self.config.over_fetch * k).max(self.config.initial_fetch).max(1)
    }
}

impl<I: VectorIndex + Send + Sync> CandidateRetrieval for Nai<I> {
    /// [`Recall::Exact`] for a proof: everything searched, a certificate from an exact
    /// index, an IF-tier proof, or the exact fallback; a certificate that rests on the graph's
    /// recall, or none, is [`Recall::Approximate`].
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        self.counters.bump(QUERIES);
        self.sync(view);
        let k = query.k.max(1);
        let bound = view.db().impact_bound();
        let mut fetch = self.first_fetch(k);
        let mut top = std::mem::take(&mut self.top);
        let mut tier_tried = false;
        let mut tier_scratch = std::mem::take(&mut self.tier_scratch);
        tier_scratch.new_query();
        if self.config.tiers_first {
            // Nothing found yet: the tiers' proof alone (`unseen` unknown), or nothing.
            top.reset(k);
            let budget = (self.largest_part(query.prime_drive) as f32 * self.config.tier_scan) as usize;
            let proof = tier_certificate(view, query, &[], &mut top, f32::INFINITY, budget, &mut tier_scratch);
            self.count_tier_read(&mut tier_scratch);
            if proof == Some(true) {
                self.counters.bump(CERTIFIED);
                self.counters.bump(TIER_CERTIFIED);
                self.counters.bump(TIER_PROOFS);
                top.drain_into(out);
                self.top = top;
                self.tier_scratch = tier_scratch;
                return Recall::Exact;
            }
        }
        let recall = loop {
            let found = self.search(view, query.anchor, fetch, query.prime_drive);
            top.reset(k);
            score_found(view, query, &self.found, &mut top);
            let kth = top.floor();
            let certified =
                found.unseen == f32::NEG_INFINITY || (found.unseen.is_finite() && bound * found.unseen.max(0.0) < kth);
            if certified {
                self.counters.bump(CERTIFIED);
                break if found.unseen == f32::NEG_INFINITY || found.exact {
                    Recall::Exact
                } else {
                    Recall::Approximate
                };
            }
            let last = fetch >= self.config.max_fetch || fetch >= found.largest || found.unseen == f32::INFINITY;
            // The tiers are read after the first search and, if that failed, once more before
            // falling back (a failed read can cost up to the budget; widening rarely changes it).
            if !tier_tried || last {
                tier_tried = true;
                let budget = (found.largest as f32 * self.config.tier_scan) as usize;
                let proof = tier_certificate(
                    view,
                    query,
                    &self.found,
                    &mut top,
                    found.unseen,
                    budget,
                    &mut tier_scratch,
                );
                self.count_tier_read(&mut tier_scratch);
                if let Some(proof) = proof {
                    self.counters.bump(CERTIFIED);
                    self.counters.bump(TIER_CERTIFIED);
                    if proof {
                        self.counters.bump(TIER_PROOFS);
                    }
                    // The form with `unseen` is a proof too when an exact index gave `unseen`.
                    break if proof || found.exact {
                        Recall::Exact
                    } else {
                        Recall::Approximate
                    };
                }
            }
            if last {
                if self.config.exact_fallback {
                    self.counters.bump(FALLBACKS);
                    self.top = top;
                    self.tier_scratch = tier_scratch;
                    return self.serial.candidates(view, query, out);
                }
                self.counters.bump(UNCERTIFIED);
                break Recall::Approximate;
            }
            fetch = (fetch * 2).min(self.config.max_fetch);
        };
        top.drain_into(out);
        self.top = top;
        self.tier_scratch = tier_scratch;
        recall
    }

    fn nearest(
        &mut self,
        view: &AssociationView<'_>,
        anchor: &[f32],
        prime_drive: u8,
        action: u8,
        min_similarity: f32,
    ) -> Option<AssociationId> {
        self.counters.bump(N_QUERIES);
        self.sync(view);
        let db = view.db();
        let (pds, acts) = (db.prime_drives_raw(), db.actions_raw());
        let mut fetch = self.config.initial_fetch.max(1);
        loop {
            self.counters.bump(N_SEARCHES);
            let found = self.search(view, anchor, fetch, Some(prime_drive));
            let mut best: Option<(f32, u32)> = None;
            for &(id, s) in &self.found {
                let j = id as usize;
                if pds[j] != prime_drive || acts[j] != action || !db.is_modifiable(AssociationId(id)) {
                    continue;
                }
                if s >= min_similarity && best.is_none_or(|(b, bj)| s > b || (s == b && id < bj)) {
                    best = Some((s, id));
                }
            }
            let bar = best.map_or(min_similarity, |b| b.0.max(min_similarity));
            if found.unseen == f32::NEG_INFINITY || (found.unseen.is_finite() && found.unseen < bar) {
                self.counters.bump(N_CERTIFIED);
                return best.map(|(_, j)| AssociationId(j));
            }
            if fetch >= self.config.max_fetch || fetch >= found.largest || found.unseen == f32::INFINITY {
                // At the limit the graph still returns matches above the bar: a cluster of
                // near-identical anchors. By the graph, no association it did not return is
                // more than `unseen` similar, so the best found is within `unseen − best` of
                // the exact match, where the exact scan would cost a pass over every row
                // (spec-notes §32).
                let settle = !self.config.nearest_exact_fallback && found.unseen.is_finite();
                if let Some((_, j)) = best.filter(|_| settle) {
                    self.counters.bump(N_UNCERTIFIED);
                    return Some(AssociationId(j));
                }
                self.counters.bump(N_FALLBACKS);
                return exact_nearest(view, anchor, prime_drive, action, min_similarity);
            }
            fetch = (fetch * 2).min(self.config.max_fetch);
        }
    }

    fn name(&self) -> &'static str {
        "nai"
    }
}
