//! The NAI's own graph index: HNSW (Malkov & Yashunin 2018) on flat arrays, hnswlib's layout
//! and algorithm written for this crate.
//!
//! `hnsw_rs` keeps a vector and its neighbour lists in separate heap objects and holds about
//! 2.5 kB per point; USearch is a C++ library behind a call boundary. [`GraphIndex`] stores
//! each point's level-0 neighbour list and its f32 vector side by side in one `u32` arena
//! (`[count, links[2M], vector[d + 1]]` per point, as hnswlib's `data_level0_memory_` does),
//! so expanding a node touches one block, and it prefetches the next neighbour's vector while
//! it scores the current one. Vectors are stored in f32 with the MIPS-to-cosine reduction of
//! the other backends (`[x, √(1 − |x|²)]`, searched with `[q/|q|, 0]`; see [`crate::index`]),
//! so the graph is built on unit vectors and orders by the inner product; the similarities it
//! reports are the f32 inner products rescaled by `|q|` (within 10⁻⁵,
//! [`VectorIndex::similarity_tolerance`]). Built on the raw inner product instead, as
//! hnswlib's `ip` space is, the graph ranked well on the benchmark's data but lost the best
//! match on one agent's anchors of unequal norms (`tests/agreement.rs`: 94 of 3,000 certified
//! decisions differed from the serial agent's).
//!
//! Construction is hnswlib's `addPoint`: a level drawn as `⌊−ln U · 1/ln M⌋` from a seeded
//! generator, a greedy descent through the levels above it, a beam search of width
//! `ef_construction` on each level below, neighbours chosen by the heuristic of the paper's
//! Algorithm 4 (`getNeighborsByHeuristic2`: keep a candidate only if it is nearer the new
//! point than every neighbour already kept), and back-links pruned by the same heuristic when
//! a list is full. Inserts are sequential, so the graph is a function of the insertion order
//! and the seed alone. Tombstoned points stay in the graph as waypoints and are never
//! returned; a filtered search ([`VectorIndex::search_filtered`]) does the same with the
//! points its predicate refuses.

use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap};
use std::sync::Mutex;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use xmmm_core::association::dot_tree;

use crate::index::{HnswParams, VectorIndex, augment_into};

/// The generator's seed: the graph depends only on the insertion order.
const SEED: u64 = 0x4e41_495f_6772_6170;

/// No upper-level slot.
const NONE: u32 = u32::MAX;

/// A point and its similarity, ordered by similarity (then by the smaller point first, so
/// that ties break the same way every run).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Near {
    s: f32,
    i: u32,
}

impl Eq for Near {}

impl PartialOrd for Near {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Near {
    fn cmp(&self, other: &Self) -> Ordering {
        self.s.total_cmp(&other.s).then(other.i.cmp(&self.i))
    }
}

/// Which points a beam search may return.
#[derive(Clone, Copy)]
enum Takes<'a> {
    /// Every point (construction links to tombstoned points too, as hnswlib does).
    All,
    /// Live points that pass the predicate (all live ones when `None`).
    Live(Option<&'a (dyn Fn(u32) -> bool + Sync)>),
}

/// Marks of the points a search has reached: a tag per point, cleared by advancing the tag.
#[derive(Debug, Default)]
struct Visited {
    tags: Vec<u16>,
    now: u16,
}

impl Visited {
    /// Ready for a search over `n` points.
    fn start(&mut self, n: usize) {
        if self.tags.len() < n {
            self.tags.resize(n, 0);
        }
        self.now = self.now.wrapping_add(1);
        if self.now == 0 {
            self.tags.fill(0);
            self.now = 1;
        }
    }

    /// Mark `i`; whether it was unmarked.
    fn first(&mut self, i: u32) -> bool {
        let t = &mut self.tags[i as usize];
        let fresh = *t != self.now;
        *t = self.now;
        fresh
    }
}

/// HNSW on flat arrays (see the module doc). Takes [`HnswParams`] (M, ef at construction and
/// at search, a capacity hint; `parallel_batch` is not used: inserts are sequential).
pub struct GraphIndex {
    dim: usize,
    params: HnswParams,
    /// Level-0 lists hold up to `m0 = 2M`; higher levels up to M.
    m0: usize,
    /// The stored width: `dim + 1` (the augmented vector).
    width: usize,
    /// `u32` words per point in `level0`: `1 + m0 + width`.
    stride: usize,
    /// Per point: `[count, links[m0], augmented vector bits[width]]`.
    level0: Vec<u32>,
    /// Point → the caller's id.
    ids: Vec<u32>,
    /// The caller's id → point.
    points: HashMap<u32, u32>,
    /// Point → its slot in `upper` (`NONE` for points on level 0 only).
    upper_of: Vec<u32>,
    /// Per point above level 0: `level × [count, links[M]]`.
    upper: Vec<Vec<u32>>,
    /// Tombstoned points (never returned).
    dead: Vec<bool>,
    /// How many are tombstoned.
    n_dead: usize,
    entry: Option<u32>,
    top_level: usize,
    rng: ChaCha8Rng,
    /// The construction's marks (inserts hold `&mut self`).
    build_marks: Visited,
    /// Marks for concurrent searches, one taken per search.
    marks: Mutex<Vec<Visited>>,
}

impl std::fmt::Debug for GraphIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphIndex")
            .field("dim", &self.dim)
            .field("len", &self.ids.len())
            .field("top_level", &self.top_level)
            .field("params", &self.params)
            .finish_non_exhaustive()
    }
}

impl GraphIndex {
    /// An empty index of vectors of width `dim`.
    pub fn new(dim: usize, params: HnswParams) -> Self {
        let m = params.max_connections.max(2);
        let params = HnswParams {
            max_connections: m,
            ..params
        };
        let m0 = 2 * m;
        let width = dim + 1;
        let stride = 1 + m0 + width;
        let cap = params.capacity.min(1 << 24);
        Self {
            dim,
            width,
            params,
            m0,
            stride,
            level0: Vec::with_capacity(cap * stride),
            ids: Vec::with_capacity(cap),
            points: HashMap::with_capacity(cap),
            upper_of: Vec::with_capacity(cap),
            upper: Vec::new(),
            dead: Vec::with_capacity(cap),
            n_dead: 0,
            entry: None,
            top_level: 0,
            rng: ChaCha8Rng::seed_from_u64(SEED),
            build_marks: Visited::default(),
            marks: Mutex::new(Vec::new()),
        }
    }

    /// The parameters.
    pub fn params(&self) -> HnswParams {
        self.params
    }

    /// The highest level of the graph (0 when empty).
    pub fn top_level(&self) -> usize {
        self.top_level
    }

    /// Point `p`'s vector.
    fn vector(&self, p: u32) -> &[f32] {
        let at = p as usize * self.stride + 1 + self.m0;
        bytemuck::cast_slice(&self.level0[at..at + self.width])
    }

    /// Point `p`'s neighbours on `level` (`p` must reach that level).
    fn links(&self, p: u32, level: usize) -> &[u32] {
        if level == 0 {
            let at = p as usize * self.stride;
            let n = self.level0[at] as usize;
            &self.level0[at + 1..at + 1 + n]
        } else {
            let m = self.params.max_connections;
            let list = &self.upper[self.upper_of[p as usize] as usize];
            let at = (level - 1) * (1 + m);
            let n = list[at] as usize;
            &list[at + 1..at + 1 + n]
        }
    }

    /// Replace `p`'s neighbours on `level` with `to`.
    fn set_links(&mut self, p: u32, level: usize, to: &[u32]) {
        let list = if level == 0 {
            let at = p as usize * self.stride;
            &mut self.level0[at..at + 1 + self.m0]
        } else {
            let m = self.params.max_connections;
            let at = (level - 1) * (1 + m);
            &mut self.upper[self.upper_of[p as usize] as usize][at..at + 1 + m]
        };
        list[0] = to.len() as u32;
        list[1..=to.len()].copy_from_slice(to);
    }

    fn sim(&self, q: &[f32], p: u32) -> f32 {
        dot_tree(q, self.vector(p))
    }

    /// Greedy descent on `level` from `from` (similarity `s`) to a local best.
    fn greedy(&self, q: &[f32], mut from: Near, level: usize) -> Near {
        loop {
            let mut moved = false;
            for &j in self.links(from.i, level) {
                let s = self.sim(q, j);
                if s > from.s {
                    from = Near { s, i: j };
                    moved = true;
                }
            }
            if !moved {
                return from;
            }
        }
    }

    /// The beam search of width `ef` on `level` from `from` (the paper's Algorithm 2): the
    /// best `ef` points found that `takes` admits, in a heap whose top is the worst. Points
    /// it refuses are still expanded as waypoints.
    fn beam(
        &self,
        q: &[f32],
        from: Near,
        (ef, level): (usize, usize),
        marks: &mut Visited,
        takes: Takes<'_>,
    ) -> BinaryHeap<Reverse<Near>> {
        let (skip_dead, keep) = match takes {
            Takes::All => (false, None),
            Takes::Live(keep) => (self.n_dead > 0, keep),
        };
        let takes = |p: u32| (!skip_dead || !self.dead[p as usize]) && keep.is_none_or(|k| k(self.ids[p as usize]));
        marks.start(self.ids.len());
        let mut best: BinaryHeap<Reverse<Near>> = BinaryHeap::with_capacity(ef + 1);
        let mut front: BinaryHeap<Near> = BinaryHeap::with_capacity(4 * ef);
        marks.first(from.i);
        if takes(from.i) {
            best.push(Reverse(from));
        }
        front.push(from);
        let mut floor = if best.len() >= ef { from.s } else { f32::NEG_INFINITY };
        while let Some(c) = front.pop() {
            if c.s < floor {
                break;
            }
            let links = self.links(c.i, level);
            if let Some(&j) = links.first() {
                self.prefetch(j);
            }
            for (n, &j) in links.iter().enumerate() {
                if let Some(&next) = links.get(n + 1) {
                    self.prefetch(next);
                }
                if !marks.first(j) {
                    continue;
                }
                let s = self.sim(q, j);
                if best.len() < ef || s > floor {
                    front.push(Near { s, i: j });
                    if takes(j) {
                        best.push(Reverse(Near { s, i: j }));
                        if best.len() > ef {
                            best.pop();
                        }
                    }
                    if best.len() >= ef {
                        floor = best.peek().map_or(f32::NEG_INFINITY, |w| w.0.s);
                    }
                }
            }
        }
        best
    }

    /// Prefetch point `p`'s vector (x86-64; elsewhere nothing).
    #[inline]
    fn prefetch(&self, p: u32) {
        #[cfg(target_arch = "x86_64")]
        {
            let at = p as usize * self.stride + 1 + self.m0;
            let v = &self.level0[at..at + self.width];
            for x in v.iter().step_by(16) {
                safe_arch::prefetch_t0(x);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = p;
    }

    /// The paper's Algorithm 4 (hnswlib's `getNeighborsByHeuristic2`): from `cands` (best
    /// first), keep at most `m`, each nearer the base point than every one kept before it.
    fn select(&self, cands: &[Near], m: usize) -> Vec<u32> {
        if cands.len() < m {
            return cands.iter().map(|c| c.i).collect();
        }
        let mut kept: Vec<u32> = Vec::with_capacity(m);
        for c in cands {
            let v = self.vector(c.i);
            if kept.iter().all(|&r| dot_tree(v, self.vector(r)) <= c.s) {
                kept.push(c.i);
                if kept.len() == m {
                    break;
                }
            }
        }
        kept
    }

    /// Link point `p` (just appended, on levels `0..=level`) into the graph.
    fn connect(&mut self, p: u32, level: usize) {
        let Some(entry) = self.entry else {
            self.entry = Some(p);
            self.top_level = level;
            return;
        };
        let q = self.vector(p).to_vec();
        let m = self.params.max_connections;
        let mut at = Near {
            s: self.sim(&q, entry),
            i: entry,
        };
        for l in (level + 1..=self.top_level).rev() {
            at = self.greedy(&q, at, l);
        }
        let mut marks = std::mem::take(&mut self.build_marks);
        for l in (0..=level.min(self.top_level)).rev() {
            let found = self.beam(&q, at, (self.params.ef_construction.max(m), l), &mut marks, Takes::All);
            let mut cands: Vec<Near> = found.into_iter().map(|r| r.0).collect();
            cands.sort_unstable_by(|a, b| b.cmp(a));
            let chosen = self.select(&cands, m);
            self.set_links(p, l, &chosen);
            let cap = if l == 0 { self.m0 } else { m };
            for &n in &chosen {
                self.link_back(n, p, l, cap);
            }
            if let Some(&best) = cands.first() {
                at = best;
            }
        }
        self.build_marks = marks;
        if level > self.top_level {
            self.entry = Some(p);
            self.top_level = level;
        }
    }

    /// Add `p` to `n`'s list on `level` (at most `cap`), pruning by the heuristic when full.
    fn link_back(&mut self, n: u32, p: u32, level: usize, cap: usize) {
        let have = self.links(n, level);
        if have.contains(&p) {
            return;
        }
        if have.len() < cap {
            let mut to = have.to_vec();
            to.push(p);
            self.set_links(n, level, &to);
            return;
        }
        let base = self.vector(n);
        let mut cands: Vec<Near> = have
            .iter()
            .chain(std::iter::once(&p))
            .map(|&j| Near {
                s: dot_tree(base, self.vector(j)),
                i: j,
            })
            .collect();
        cands.sort_unstable_by(|a, b| b.cmp(a));
        let to = self.select(&cands, cap);
        self.set_links(n, level, &to);
    }

    /// The `k` best points for `q` that pass `keep`, best first, as the caller's ids.
    fn search_with(&self, q: &[f32], k: usize, keep: Option<&(dyn Fn(u32) -> bool + Sync)>) -> Vec<(u32, f32)> {
        assert_eq!(q.len(), self.dim, "vector width");
        let qn = q.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt();
        let Some(entry) = self.entry.filter(|_| k > 0 && qn > 0.0) else {
            return Vec::new();
        };
        let mut qa: Vec<f32> = q.iter().map(|&v| (f64::from(v) / qn) as f32).collect();
        qa.push(0.0);
        let q = &qa[..];
        let mut at = Near {
            s: self.sim(q, entry),
            i: entry,
        };
        for l in (1..=self.top_level).rev() {
            at = self.greedy(q, at, l);
        }
        let mut marks = self
            .marks
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .pop()
            .unwrap_or_default();
        let found = self.beam(q, at, (self.params.ef_search.max(k), 0), &mut marks, Takes::Live(keep));
        self.marks
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push(marks);
        let mut out: Vec<(u32, f32)> = found
            .into_iter()
            .map(|r| (self.ids[r.0.i as usize], (f64::from(r.0.s) * qn) as f32))
            .collect();
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        out.truncate(k);
        out
    }
}

impl VectorIndex for GraphIndex {
    fn insert(&mut self, id: u32, v: &[f32]) {
        assert_eq!(v.len(), self.dim, "vector width");
        assert!(!self.points.contains_key(&id), "id {id} is already stored");
        let p = self.ids.len() as u32;
        let m = self.params.max_connections;
        let ml = 1.0 / (m as f64).ln();
        let u: f64 = self.rng.random::<f64>();
        let level = ((-(1.0 - u).ln() * ml) as usize).min(30);
        self.level0.push(0);
        self.level0.extend(std::iter::repeat_n(0, self.m0));
        // The MIPS-to-cosine reduction of the other backends: unit vectors, so that the graph
        // is built on a metric.
        let mut a = Vec::with_capacity(self.width);
        augment_into(v, 1.0, &mut a);
        self.level0.extend(a.iter().map(|x| x.to_bits()));
        self.ids.push(id);
        self.points.insert(id, p);
        self.dead.push(false);
        if level > 0 {
            self.upper_of.push(self.upper.len() as u32);
            self.upper.push(vec![0; level * (1 + m)]);
        } else {
            self.upper_of.push(NONE);
        }
        self.connect(p, level);
    }

    fn tombstone(&mut self, id: u32) {
        if let Some(&p) = self.points.get(&id)
            && !std::mem::replace(&mut self.dead[p as usize], true)
        {
            self.n_dead += 1;
        }
    }

    fn set_beam(&mut self, ef: usize) {
        self.params.ef_search = ef;
    }

    fn search(&self, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        self.search_with(q, k, None)
    }

    fn search_filtered(&self, q: &[f32], k: usize, keep: &(dyn Fn(u32) -> bool + Sync)) -> Vec<(u32, f32)> {
        self.search_with(q, k, Some(keep))
    }

    fn len(&self) -> usize {
        self.ids.len()
    }

    fn is_exact(&self) -> bool {
        false
    }

    /// The f32 inner product of the unit vectors, rescaled by `|q|` (measured ≤ 10⁻⁶).
    fn similarity_tolerance(&self) -> f32 {
        1e-5
    }

    fn memory_bytes(&self) -> Option<usize> {
        let upper: usize = self.upper.iter().map(|u| u.capacity() * 4 + 24).sum();
        Some(
            self.level0.capacity() * 4
                + self.ids.capacity() * 4
                + self.upper_of.capacity() * 4
                + self.dead.capacity()
                + self.points.capacity() * 8
                + self.upper.capacity() * 24
                + upper,
        )
    }

    fn stored_bytes(&self) -> Option<usize> {
        let upper: usize = self.upper.iter().map(|u| u.len() * 4).sum();
        Some(self.level0.len() * 4 + self.ids.len() * 13 + upper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::FlatIndex;
    use rand::Rng;

    fn unit(rng: &mut ChaCha8Rng, d: usize) -> Vec<f32> {
        let v: Vec<f32> = (0..d).map(|_| rng.random::<f32>() - 0.5).collect();
        let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
        v.into_iter().map(|x| x / n).collect()
    }

    fn clustered(n: usize, d: usize, seed: u64) -> Vec<Vec<f32>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let centres: Vec<Vec<f32>> = (0..20).map(|_| unit(&mut rng, d)).collect();
        (0..n)
            .map(|i| {
                let c = &centres[i % centres.len()];
                let v: Vec<f32> = c.iter().map(|x| x + 0.15 * (rng.random::<f32>() - 0.5)).collect();
                let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
                v.into_iter().map(|x| x / norm).collect()
            })
            .collect()
    }

    fn recall(got: &[(u32, f32)], truth: &[(u32, f32)]) -> f64 {
        let kth = truth.last().map_or(f32::INFINITY, |t| t.1);
        got.iter().filter(|g| g.1 >= kth - 1e-6).count().min(truth.len()) as f64 / truth.len() as f64
    }

    #[test]
    fn finds_the_exact_top_k_on_clustered_data() {
        let (n, d) = (4000, 24);
        let data = clustered(n, d, 7);
        let params = HnswParams {
            max_connections: 16,
            ef_search: 256,
            ..HnswParams::default()
        };
        let mut g = GraphIndex::new(d, params);
        let mut flat = FlatIndex::new(d);
        for (i, v) in data.iter().enumerate() {
            g.insert(10 * i as u32 + 3, v);
            flat.insert(10 * i as u32 + 3, v);
        }
        assert_eq!(g.len(), n);
        assert!(g.top_level() >= 1, "a graph of 4000 points at M = 16 has upper levels");
        let queries = clustered(200, d, 8);
        let mut total = 0.0;
        for q in &queries {
            let got = g.search(q, 10);
            let truth = flat.search(q, 10);
            assert_eq!(got.len(), 10);
            assert!(got.windows(2).all(|w| w[0].1 >= w[1].1), "best first");
            for &(id, s) in &got {
                let i = ((id - 3) / 10) as usize;
                assert!(
                    (s - dot_tree(q, &data[i])).abs() < 1e-6,
                    "reported similarity is the inner product"
                );
            }
            total += recall(&got, &truth);
        }
        let r = total / queries.len() as f64;
        // On these data (fuzzy clusters of 200) USearch reaches 1.000 at this ef as well.
        assert!(r >= 0.99, "recall@10 {r}");
        // Every stored point is reachable by its own vector.
        let missed = data
            .iter()
            .enumerate()
            .filter(|(i, v)| !g.search(v, 10).iter().any(|&(id, _)| id == 10 * *i as u32 + 3))
            .count();
        assert!(missed <= n / 200, "{missed} points not found by their own vector");
    }

    #[test]
    fn lists_stay_within_their_caps_and_point_to_stored_points() {
        let (n, d) = (1500, 16);
        let data = clustered(n, d, 3);
        let mut g = GraphIndex::new(d, HnswParams::default());
        for (i, v) in data.iter().enumerate() {
            g.insert(i as u32, v);
        }
        let m = g.params().max_connections;
        for p in 0..n as u32 {
            let l0 = g.links(p, 0);
            assert!(l0.len() <= 2 * m && !l0.is_empty());
            assert!(l0.iter().all(|&j| (j as usize) < n && j != p));
            let slot = g.upper_of[p as usize];
            if slot != NONE {
                let levels = g.upper[slot as usize].len() / (1 + m);
                for l in 1..=levels {
                    assert!(g.links(p, l).len() <= m);
                }
            }
        }
    }

    #[test]
    fn tombstones_and_filters_are_never_returned() {
        let (n, d) = (2000, 16);
        let data = clustered(n, d, 5);
        let mut g = GraphIndex::new(d, HnswParams::default());
        for (i, v) in data.iter().enumerate() {
            g.insert(i as u32, v);
        }
        for i in (0..n as u32).step_by(3) {
            g.tombstone(i);
        }
        let keep = |id: u32| id.is_multiple_of(2);
        for q in data.iter().take(50) {
            let got = g.search(q, 10);
            assert_eq!(got.len(), 10);
            assert!(got.iter().all(|&(id, _)| id % 3 != 0));
            let got = g.search_filtered(q, 10, &keep);
            assert_eq!(got.len(), 10);
            assert!(got.iter().all(|&(id, _)| id % 3 != 0 && id.is_multiple_of(2)));
        }
    }

    #[test]
    fn the_same_insertions_give_the_same_graph() {
        let data = clustered(800, 12, 9);
        let build = || {
            let mut g = GraphIndex::new(12, HnswParams::default());
            for (i, v) in data.iter().enumerate() {
                g.insert(i as u32, v);
            }
            g
        };
        let (a, b) = (build(), build());
        assert_eq!(a.level0, b.level0);
        assert_eq!(a.upper, b.upper);
        assert_eq!(a.entry, b.entry);
    }
}
