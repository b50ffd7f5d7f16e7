//! Plane 3, the Neural Threading Accelerator (NTA): K parallel threads of association
//! similarity (S4 Eq. H2.5–H2.6), serving the core's [`Threading`] seam.
//!
//! # What one call does
//!
//! The seeds are the Threading Cache of the last cycle. Each *thread* is one ANN query
//! `T_k = ANN(e_{j_k}, A, top-m)` (H2.5) from the embedding of a seed association `j_k`. The
//! threads run in rounds: round 1 queries from every seed (at most K); each later round
//! queries from the best not-yet-expanded candidates found so far, until K queries in all
//! have run (or nothing is left to expand). The queries of a round run as rayon tasks (not OS
//! threads: research/ann.md §3.7), each against the index's prime-drive part (the directed
//! filter costs nothing) and the exact tail of associations not yet indexed.
//!
//! Every candidate found is scored by H2.6,
//!
//! ```text
//! score_j = IF_j × sim(e_j, e_PD(t)) × recency(t_j),   recency(t_j) = 1 / (1 + (t − t_j)/τ)
//! ```
//!
//! where `e_PD(t)` is the embedding of the current anchor state (the anchor the Linking
//! Algorithm built under the current prime drive: S(t) and the felt drive vector), `sim` the
//! core's similarity clipped to [0, 1] (with the untrained encoder, the inner product of the
//! anchors), `t_j` the cycle the association was last written and τ
//! [`NtaConfig::recency_cycles`]. The best candidates across all threads that pass the
//! query's filters (prime drive, IF floor, CS_eff) are returned, best first; the Linking
//! Algorithm re-scores them by its own rule (Eq. 16 under CS_eff), so the NTA can add or miss
//! a candidate, never choose one. Candidates that fail the filters still seed later rounds
//! (a thread may pass through an association that is not itself a match).
//!
//! The result is deterministic: each round's queries are collected in seed order, and ties
//! are broken by id.
//!
//! # The thread cache
//!
//! Anchors never change once stored, so a thread's answer from seed `j` depends only on what
//! has been stored since. Each answer is kept (by seed, prime-drive filter and m) with the
//! number of associations it covered; asked again, the NTA searches only the associations
//! stored since then (the tail grows by id) and merges them into the kept top m + 1, which
//! is exactly the top m + 1 of the whole (a top-k of a union is the top-k of the parts'
//! top-k). A flush into the index parts changes what the index answers, so it clears the
//! cache; so does a change of configuration. Seeds repeat from cycle to cycle (they are
//! the last cycle's Threading Cache), so most threads are answered without an index search:
//! [`NtaStats::cached`] counts them.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use xmmm_core::association::{AssociationDb, AssociationId, dot};
use xmmm_core::seams::{AssociationView, ContextQuery, Threading};

use crate::graph::GraphIndex;
use crate::index::{FlatIndex, HnswIndex, HnswParams, Layered, SharedIndexFactory, VectorIndex, top_k};
use crate::usearch_index::{Storage, UsearchIndex, UsearchParams};

/// NTA parameters.
#[derive(Debug, Clone, Copy)]
pub struct NtaConfig {
    /// K: ANN queries (threads) per call (S4: 10–100 first, up to 1000).
    pub threads: usize,
    /// m: results per thread (S4: 10).
    pub per_thread: usize,
    /// How many candidates to return (0: the query's `k`).
    pub keep: usize,
    /// τ of the recency term, in cycles.
    pub recency_cycles: f32,
    /// New associations are searched exactly until this many wait, then indexed.
    pub segment_cap: usize,
    /// HNSW parameters (for [`Nta::hnsw`]).
    pub hnsw: HnswParams,
    /// USearch parameters (for [`Nta::usearch`]; f32 storage by default).
    pub usearch: UsearchParams,
}

impl Default for NtaConfig {
    fn default() -> Self {
        Self {
            threads: 100,
            per_thread: 10,
            keep: 0,
            recency_cycles: 36_000.0,
            segment_cap: 1024,
            // A thread needs only m approximate neighbours: a smaller beam than the NAI's.
            hnsw: HnswParams {
                ef_search: 32,
                ..HnswParams::default()
            },
            // f32: on recorded experience f16 rounding halves a small beam's recall (at 10⁵,
            // ef = 32: 0.65 against 0.94; docs/benchmarks.md), and a thread has no certificate.
            usearch: UsearchParams {
                expansion_search: 32,
                storage: Storage::F32,
                ..UsearchParams::default()
            },
        }
    }
}

/// Counters (a snapshot): calls, ANN queries, candidates scored.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NtaStats {
    /// `thread` calls.
    pub calls: u64,
    /// ANN queries run (threads).
    pub queries: u64,
    /// Distinct candidates scored.
    pub explored: u64,
    /// Candidates returned.
    pub returned: u64,
    /// Threads answered from the thread cache (no index search).
    pub cached: u64,
}

/// Shared counters behind [`NtaStats`].
#[derive(Debug, Default)]
pub struct NtaCounters {
    c: [AtomicU64; 5],
}

impl NtaCounters {
    fn add(&self, i: usize, n: u64) {
        self.c[i].fetch_add(n, Ordering::Relaxed);
    }

    /// A snapshot.
    pub fn get(&self) -> NtaStats {
        let g = |i: usize| self.c[i].load(Ordering::Relaxed);
        NtaStats {
            calls: g(0),
            queries: g(1),
            explored: g(2),
            returned: g(3),
            cached: g(4),
        }
    }
}

/// The Neural Threading Accelerator over index backend `I`.
pub struct Nta<I: VectorIndex = HnswIndex> {
    config: NtaConfig,
    factory: SharedIndexFactory<I>,
    /// One index per prime drive (layers shared with forks).
    parts: Vec<Option<Layered<I>>>,
    /// Ids not yet indexed, by prime drive: every id from `tail_from` on.
    tail: Vec<Vec<u32>>,
    tail_len: usize,
    tail_from: usize,
    /// Thread answers by (seed, prime-drive filter, m): the associations covered (ids below
    /// it) and the top m + 1 among them.
    cache: HashMap<CacheKey, Kept>,
    width: usize,
    indexed: usize,
    first: Vec<f32>,
    counters: Arc<NtaCounters>,
}

impl Nta<HnswIndex> {
    /// An NTA on `hnsw_rs`.
    pub fn hnsw(config: NtaConfig) -> Self {
        let p = config.hnsw;
        Self::with_index(config, Arc::new(move |d| HnswIndex::new(d, p)))
    }
}

impl Nta<GraphIndex> {
    /// An NTA on the crate's own flat-array HNSW ([`GraphIndex`], with `config.hnsw`).
    pub fn graph(config: NtaConfig) -> Self {
        let p = config.hnsw;
        Self::with_index(config, Arc::new(move |d| GraphIndex::new(d, p)))
    }
}

impl Nta<UsearchIndex> {
    /// An NTA on USearch (with `config.usearch`: f32 storage by default). Panics if USearch
    /// cannot create an index (it fails only on allocation).
    pub fn usearch(config: NtaConfig) -> Self {
        Self::with_index(config, UsearchIndex::factory(config.usearch))
    }
}

impl Nta<FlatIndex> {
    /// An NTA on the exact flat index (each thread an exact top-m).
    pub fn flat(config: NtaConfig) -> Self {
        Self::with_index(config, Arc::new(FlatIndex::new))
    }
}

impl<I: VectorIndex> Nta<I> {
    /// An NTA whose index parts are built by `factory(width)`.
    pub fn with_index(config: NtaConfig, factory: SharedIndexFactory<I>) -> Self {
        Self {
            config,
            factory,
            parts: Vec::new(),
            tail: Vec::new(),
            tail_len: 0,
            tail_from: 0,
            cache: HashMap::new(),
            width: 0,
            indexed: 0,
            first: Vec::new(),
            counters: Arc::new(NtaCounters::default()),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &NtaConfig {
        &self.config
    }

    /// The configuration, to change K, m or the recency between calls (the index is kept;
    /// the thread cache is cleared).
    pub fn config_mut(&mut self) -> &mut NtaConfig {
        self.cache.clear();
        &mut self.config
    }

    /// A copy for one more agent forked from the same database: it shares the index built so
    /// far (copy-on-write [`Layered`] parts) and has its own tail and counters, so that nothing
    /// the fork stores is seen here or by another fork (see [`crate::Nai::fork`]).
    pub fn fork(&self) -> Self {
        Self {
            config: self.config,
            factory: Arc::clone(&self.factory),
            parts: self.parts.clone(),
            tail: self.tail.clone(),
            tail_len: self.tail_len,
            tail_from: self.tail_from,
            cache: self.cache.clone(),
            width: self.width,
            indexed: self.indexed,
            first: self.first.clone(),
            counters: Arc::new(NtaCounters::default()),
        }
    }

    /// The counters, shared: still readable after the NTA is boxed into `Planes`.
    pub fn stats_handle(&self) -> Arc<NtaCounters> {
        Arc::clone(&self.counters)
    }

    /// A snapshot of the counters.
    pub fn stats(&self) -> NtaStats {
        self.counters.get()
    }

    /// Associations synced so far (indexed or in the tail).
    pub fn synced(&self) -> usize {
        self.indexed
    }

    /// Bring the index up to date with the database (anchors never change once stored).
    pub fn sync(&mut self, db: &AssociationDb) {
        let w = db.width();
        let stale =
            w != self.width || db.len() < self.indexed || (self.indexed > 0 && self.first[..] != db.anchors()[..w]);
        if stale {
            self.width = w;
            self.indexed = 0;
            self.parts.clear();
            self.tail.clear();
            self.tail_len = 0;
            self.tail_from = 0;
            self.cache.clear();
            self.first.clear();
        }
        let n = db.len();
        if n == self.indexed {
            return;
        }
        if self.indexed == 0 {
            self.first.extend_from_slice(&db.anchors()[..w]);
        }
        let pds = db.prime_drives_raw();
        for (j, &pd) in pds.iter().enumerate().take(n).skip(self.indexed) {
            let pd = pd as usize;
            if self.tail.len() <= pd {
                self.tail.resize_with(pd + 1, Vec::new);
            }
            self.tail[pd].push(j as u32);
        }
        self.tail_len += n - self.indexed;
        self.indexed = n;
        if self.tail_len > self.config.segment_cap {
            self.flush(db);
        }
    }

    /// The `m` associations most similar to `v` (an anchor-width vector) under the prime-drive
    /// filter, as one thread sees them (index parts and tail), best first. Syncs first.
    pub fn similar(&mut self, db: &AssociationDb, v: &[f32], prime: Option<u8>, m: usize) -> Vec<(u32, f32)> {
        self.sync(db);
        search_parts(&self.parts, &self.tail, m, db, v, prime)
    }

    /// Move the tail into the index parts.
    fn flush(&mut self, db: &AssociationDb) {
        if self.parts.len() < self.tail.len() {
            self.parts.resize_with(self.tail.len(), || None);
        }
        for (pd, ids) in self.tail.iter_mut().enumerate() {
            if ids.is_empty() {
                continue;
            }
            let items: Vec<(u32, &[f32])> = ids.iter().map(|&j| (j, db.anchor(AssociationId(j)))).collect();
            let width = self.width;
            self.parts[pd]
                .get_or_insert_with(Layered::default)
                .insert_batch(&items, || (self.factory)(width));
            ids.clear();
        }
        self.tail_len = 0;
        self.tail_from = self.indexed;
        self.cache.clear();
    }
}

/// H2.6's recency factor.
#[inline]
fn recency(now: u64, then: u64, tau: f32) -> f32 {
    1.0 / (1.0 + now.saturating_sub(then) as f32 / tau.max(1e-6))
}

/// A thread cache key: (seed, prime-drive filter, m).
type CacheKey = (u32, Option<u8>, usize);

/// A kept thread answer: the associations it covered (ids below), and their top m + 1.
type Kept = (usize, Vec<(u32, f32)>);

/// The thread cache's bound on entries (cleared when full; it is also cleared at every flush).
const CACHE_CAP: usize = 1 << 16;

/// What one thread found: the top m + 1 over the associations below `covered` (the entry the
/// thread cache keeps), and the thread's answer.
struct ThreadResult {
    covered: usize,
    top: Vec<(u32, f32)>,
    answer: Vec<(u32, f32)>,
}

/// One thread from `seed`: the top m + 1 by similarity to its anchor among the associations
/// below `n` under the prime-drive filter — from `kept` (an earlier answer, covering those
/// below `kept.0`) and the ids stored since (all in the tail), or by a fresh search of the
/// index parts and the tail — and its answer: those without the seed (usually its own
/// nearest neighbour), m at most.
#[allow(clippy::too_many_arguments)]
fn one_thread<I: VectorIndex>(
    parts: &[Option<Layered<I>>],
    tail: &[Vec<u32>],
    n: usize,
    m: usize,
    db: &AssociationDb,
    seed: u32,
    prime: Option<u8>,
    kept: Option<&Kept>,
) -> ThreadResult {
    let q = db.anchor(AssociationId(seed));
    let top = match kept {
        Some((covered, top)) if *covered == n => top.clone(),
        Some((covered, top)) => {
            let pds = db.prime_drives_raw();
            let mut found = top.clone();
            found.extend(
                (*covered..n)
                    .filter(|&j| prime.is_none_or(|p| pds[j] == p))
                    .map(|j| (j as u32, dot(q, db.anchor(AssociationId(j as u32))))),
            );
            top_k(found, m + 1)
        }
        None => search_parts(parts, tail, m + 1, db, q, prime),
    };
    let mut answer: Vec<(u32, f32)> = top.iter().copied().filter(|&(j, _)| j != seed).collect();
    answer.truncate(m.max(1));
    ThreadResult {
        covered: n,
        top,
        answer,
    }
}

/// The top `m` by inner product with `q` over the searched parts and the tail.
fn search_parts<I: VectorIndex>(
    parts: &[Option<Layered<I>>],
    tail: &[Vec<u32>],
    m: usize,
    db: &AssociationDb,
    q: &[f32],
    prime: Option<u8>,
) -> Vec<(u32, f32)> {
    let m = m.max(1);
    let searched = |pd: usize| prime.is_none_or(|p| p as usize == pd);
    let tail_n: usize = tail
        .iter()
        .enumerate()
        .filter(|&(pd, _)| searched(pd))
        .map(|(_, t)| t.len())
        .sum();
    let mut found: Vec<(u32, f32)> = Vec::with_capacity(parts.len() * m + tail_n);
    for (pd, part) in parts.iter().enumerate() {
        if let Some(index) = part
            && searched(pd)
        {
            found.extend(index.search(q, m));
        }
    }
    for (pd, ids) in tail.iter().enumerate() {
        if searched(pd) {
            found.extend(ids.iter().map(|&j| (j, dot(q, db.anchor(AssociationId(j))))));
        }
    }
    top_k(found, m)
}

impl<I: VectorIndex + Send + Sync> Threading for Nta<I> {
    fn thread(
        &mut self,
        view: &AssociationView<'_>,
        seeds: &[AssociationId],
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) {
        let db = view.db();
        self.sync(db);
        self.counters.add(0, 1);
        let n = db.len() as u32;
        let now = view.cycle();
        let tau = self.config.recency_cycles;
        // H2.6 for one candidate, and whether it passes the query's filters.
        let score = |j: u32| -> (f32, bool) {
            let a = AssociationId(j);
            let sim = dot(query.anchor, db.anchor(a)).clamp(0.0, 1.0);
            let f = view.impact(a);
            let ok = query.prime_drive.is_none_or(|pd| db.prime_drive(a) == pd)
                && f >= query.min_impact
                && sim >= db.correlation_sensitivity(a) * query.cs_scale;
            (f * sim * recency(now, db.cycle(a), tau), ok)
        };
        let mut scored: HashMap<u32, (f32, bool)> = HashMap::new();
        let mut expanded: HashSet<u32> = HashSet::new();
        let mut frontier: Vec<u32> = Vec::new();
        for s in seeds {
            if s.0 < n && !frontier.contains(&s.0) {
                frontier.push(s.0);
            }
        }
        frontier.truncate(self.config.threads);
        let mut budget = self.config.threads;
        let mut queries = 0u64;
        let mut cached = 0u64;
        while budget > 0 && !frontier.is_empty() {
            let round: Vec<u32> = frontier.drain(..frontier.len().min(budget)).collect();
            expanded.extend(&round);
            budget -= round.len();
            queries += round.len() as u64;
            let (parts, tail, m, cache) = (&self.parts[..], &self.tail[..], self.config.per_thread, &self.cache);
            let key = |s: u32| (s, query.prime_drive, m);
            let results: Vec<ThreadResult> = round
                .par_iter()
                .map(|&s| one_thread(parts, tail, n as usize, m, db, s, query.prime_drive, cache.get(&key(s))))
                .collect();
            cached += round.iter().filter(|&&s| cache.contains_key(&key(s))).count() as u64;
            if self.cache.len() + round.len() > CACHE_CAP {
                self.cache.clear();
            }
            for (&s, r) in round.iter().zip(results) {
                for &(j, _) in &r.answer {
                    if j < n && !scored.contains_key(&j) {
                        scored.insert(j, score(j));
                    }
                }
                self.cache.insert(key(s), (r.covered, r.top));
            }
            // The next round: the best unexpanded candidates by H2.6.
            let mut next: Vec<(f32, u32)> = scored
                .iter()
                .filter(|(j, _)| !expanded.contains(j))
                .map(|(&j, &(s, _))| (s, j))
                .collect();
            next.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            frontier = next.into_iter().take(budget).map(|(_, j)| j).collect();
        }
        let keep = if self.config.keep == 0 {
            query.k.max(1)
        } else {
            self.config.keep
        };
        let mut best: Vec<(f32, u32)> = scored.iter().filter(|(_, v)| v.1).map(|(&j, &(s, _))| (s, j)).collect();
        best.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        best.truncate(keep);
        self.counters.add(1, queries);
        self.counters.add(2, scored.len() as u64);
        self.counters.add(3, best.len() as u64);
        self.counters.add(4, cached);
        out.extend(best.into_iter().map(|(_, j)| AssociationId(j)));
    }

    fn name(&self) -> &'static str {
        "nta"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{Synth, SynthSpec};
    use xmmm_core::Params;
    use xmmm_core::association::DecayTable;

    /// With the exact index and enough threads, the NTA's round 1 covers the exact top-m of
    /// each seed; every returned id passes the filters; results are deterministic.
    #[test]
    fn nta_returns_filtered_candidates_deterministically() {
        let mut synth = Synth::new(SynthSpec::default(), 8);
        let mut db = synth.empty_db();
        synth.fill(&mut db, 5000);
        let decay = DecayTable::new(&Params::default());
        let view = AssociationView::new(&db, &decay, 0, 100);
        let q = synth.anchor(&db);
        let query = ContextQuery {
            anchor: &q,
            prime_drive: Some(1),
            cs_scale: 0.5,
            min_impact: 0.05,
            k: 10,
        };
        let seeds: Vec<AssociationId> = (0..5000u32)
            .filter(|&j| db.prime_drive(AssociationId(j)) == 1)
            .take(5)
            .map(AssociationId)
            .collect();
        let config = NtaConfig {
            threads: 20,
            segment_cap: 100,
            ..NtaConfig::default()
        };
        let mut a = Nta::flat(config);
        let mut b = Nta::flat(config);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        a.thread(&view, &seeds, &query, &mut x);
        b.thread(&view, &seeds, &query, &mut y);
        assert_eq!(x, y);
        assert!(!x.is_empty() && x.len() <= 10);
        for id in &x {
            assert_eq!(db.prime_drive(*id), 1);
            let sim = dot(&q, db.anchor(*id)).clamp(0.0, 1.0);
            assert!(view.impact(*id) >= 0.05 && sim >= db.correlation_sensitivity(*id) * 0.5);
        }
        let s = a.stats();
        assert_eq!(s.queries, 20);
        assert!(s.explored >= 10);
    }
}
