//! The NAI's own graph index: HNSW (Malkov & Yashunin 2018) on flat arrays, hnswlib's layout
//! and algorithm written for this crate.
//!
//! `hnsw_rs` keeps a vector and its neighbour lists in separate heap objects and holds about
//! 2.5 kB per point; USearch is a C++ library behind a call boundary. [`GraphIndex`] stores
//! each point's level-0 neighbour list and its vector side by side in one `u32` arena
//! (`[count, links[2M], vector]` per point, as hnswlib's `data_level0_memory_` does), so
//! expanding a node touches one block. A beam search marks a node's unreached neighbours and
//! prefetches their vectors first, then scores them, so their loads are in flight together
//! and none is spent on a neighbour already reached (hnswlib prefetches the next neighbour
//! as it scores the current one, reached or not; the change made queries at 10⁶ 1.5–1.65×
//! faster with the same results, docs/benchmarks.md, twenty-first run). Vectors are stored
//! with the MIPS-to-cosine reduction of the other backends (`[x, √(1 − |x|²)]`, searched
//! with `[q/|q|, 0]`; see [`crate::index`]), so the graph is built on unit vectors and orders
//! by the inner product; the similarities it reports are inner products rescaled by `|q|`.
//!
//! # Storage
//!
//! [`Storage::F32`] (the default) stores the unit vector as it is: a reported similarity is
//! within 10⁻⁵ of the exact one ([`VectorIndex::similarity_tolerance`]). [`Storage::F16`]
//! rounds each coordinate to half precision and [`Storage::I8`] to a signed byte
//! `round(127·a)` (one scale for every vector: the coordinates of a unit vector lie in
//! [−1, 1]), so that at d = 64 a point's block is 136 bytes at M = 8 against 328 in f32. The
//! query stays in f32 (an asymmetric product), so only the stored side is rounded, and the
//! index keeps the largest rounding error `ε = max |a − â|` of any vector it stores or
//! [covers](VectorIndex::cover): a reported similarity is then within
//! `|q|·(ε + γ·(1 + ε))` of the exact one, `γ` the f32 accumulation's
//! ([`VectorIndex::query_tolerance`]; at most `2⁻¹¹` for f16 and `√(d + 1)/254` for i8, the
//! worst case that [`VectorIndex::similarity_tolerance`] states; a typical i8 vector's error
//! is nearer `√((d + 1)/12)/127`, about 0.018 at d = 64). USearch's i8 bound is 0.13 at the
//! same width: it rounds both sides and renormalises ([`crate::UsearchIndex`]).
//!
//! Built on the raw inner product instead, as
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
//!
//! A batch ([`VectorIndex::insert_batch`]) is stored in its order and linked as FAISS's
//! `hnsw_add_vertices` links the points it adds: the highest level first, and within a level
//! in a random order drawn from the same seeded generator. An agent's associations arrive
//! along its trajectory, runs of near-duplicate anchors, and linked in that order they make a
//! graph that finds fewer of a query's true neighbours at the same beam (at 10⁵, recall@10 at
//! ef = 32 0.940 against 0.965 shuffled; spec-notes §42); linked shuffled but with the levels
//! interleaved, the graph stopped near 0.95 at 10⁶, where linking the upper levels first
//! reaches 0.987 at ef = 256 (d = 80, M = 16, ef_construction = 100; docs/benchmarks.md,
//! twenty-first run; spec-notes §43). Inserts one at a time are linked as they come.

use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap};
use std::sync::Mutex;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use half::f16;
use half::slice::{HalfBitsSliceExt, HalfFloatSliceExt};
use xmmm_core::association::{dot_half, dot_i8, dot_tree};

use crate::Storage;
use crate::index::{HnswParams, MaxF32, VectorIndex, augment_into, next_up};

/// The generator's seed: the graph depends only on the insertion order.
const SEED: u64 = 0x4e41_495f_6772_6170;

/// No upper-level slot.
const NONE: u32 = u32::MAX;

/// The value of one step of an i8 code (`a ≈ code / 127`).
const I8_STEP: f32 = 1.0 / 127.0;

/// What f32 storage may report off the exact product (the augmentation's and the sum's
/// rounding; measured ≤ 10⁻⁶).
const F32_TOLERANCE: f32 = 1e-5;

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
/// at search, a capacity hint; `parallel_batch` is not used: inserts are sequential) and a
/// [`Storage`] (f32 unless [`GraphIndex::with_storage`] says otherwise).
pub struct GraphIndex {
    dim: usize,
    params: HnswParams,
    storage: Storage,
    /// Level-0 lists hold up to `m0 = 2M`; higher levels up to M.
    m0: usize,
    /// The stored width: `dim + 1` (the augmented vector).
    width: usize,
    /// `u32` words of one stored vector: `width` in f32, `⌈width / 2⌉` in f16, `⌈width / 4⌉`
    /// in i8.
    words: usize,
    /// `u32` words per point in `level0`: `1 + m0 + words`.
    stride: usize,
    /// Per point: `[count, links[m0], the augmented vector's codes[words]]`.
    level0: Vec<u32>,
    /// The largest `|a − â|` of a stored or covered vector (f16 and i8; 0 in f32).
    error: MaxF32,
    /// Point → the caller's id.
    ids: Vec<u32>,
    /// The caller's id → point, once ids have come out of order; while they rise (as the
    /// NAI's do) `ids` is sorted and searched instead, and no map is held.
    points: Option<HashMap<u32, u32>>,
    /// Point → its block in `upper` (`NONE` for points on level 0 only).
    upper_of: Vec<u32>,
    /// Per point above level 0: `[levels, levels × [count, links[M]]]`.
    upper: Vec<u32>,
    /// Tombstoned points (never returned).
    dead: Vec<bool>,
    /// How many are tombstoned.
    n_dead: usize,
    entry: Option<u32>,
    top_level: usize,
    rng: ChaCha8Rng,
    /// Marks for concurrent searches, one taken per search; an insert (holding `&mut self`)
    /// takes one too, so a graph built and searched on one thread keeps one tag per point.
    marks: Mutex<Vec<Visited>>,
}

impl std::fmt::Debug for GraphIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphIndex")
            .field("dim", &self.dim)
            .field("storage", &self.storage)
            .field("len", &self.ids.len())
            .field("top_level", &self.top_level)
            .field("params", &self.params)
            .finish_non_exhaustive()
    }
}

impl GraphIndex {
    /// An empty index of vectors of width `dim`, stored in f32.
    pub fn new(dim: usize, params: HnswParams) -> Self {
        Self::with_storage(dim, params, Storage::F32)
    }

    /// An empty index of vectors of width `dim`, stored as `storage` says (module doc).
    pub fn with_storage(dim: usize, params: HnswParams, storage: Storage) -> Self {
        let m = params.max_connections.max(2);
        let params = HnswParams {
            max_connections: m,
            ..params
        };
        let m0 = 2 * m;
        let width = dim + 1;
        let words = match storage {
            Storage::F32 => width,
            Storage::F16 => width.div_ceil(2),
            Storage::I8 => width.div_ceil(4),
        };
        let stride = 1 + m0 + words;
        // Room for the capacity hint, up to 2¹⁶ points (the arrays grow beyond it).
        let cap = params.capacity.min(1 << 16);
        Self {
            dim,
            width,
            words,
            params,
            storage,
            m0,
            stride,
            level0: Vec::with_capacity(cap * stride),
            error: MaxF32::default(),
            ids: Vec::with_capacity(cap),
            points: None,
            upper_of: Vec::with_capacity(cap),
            upper: Vec::new(),
            dead: Vec::with_capacity(cap),
            n_dead: 0,
            entry: None,
            top_level: 0,
            rng: ChaCha8Rng::seed_from_u64(SEED),
            marks: Mutex::new(Vec::new()),
        }
    }

    /// The parameters.
    pub fn params(&self) -> HnswParams {
        self.params
    }

    /// The vector storage.
    pub fn storage(&self) -> Storage {
        self.storage
    }

    /// The highest level of the graph (0 when empty).
    pub fn top_level(&self) -> usize {
        self.top_level
    }

    /// Where point `p`'s list on `level` ≥ 1 starts in `upper`.
    fn upper_at(&self, p: u32, level: usize) -> usize {
        self.upper_of[p as usize] as usize + 1 + (level - 1) * (1 + self.params.max_connections)
    }

    /// The point that holds the caller's `id`.
    fn point_of(&self, id: u32) -> Option<u32> {
        match &self.points {
            Some(map) => map.get(&id).copied(),
            None => self.ids.binary_search(&id).ok().map(|p| p as u32),
        }
    }

    /// Point `p`'s stored codes.
    fn code(&self, p: u32) -> &[u32] {
        let at = p as usize * self.stride + 1 + self.m0;
        &self.level0[at..at + self.words]
    }

    /// The augmented unit vector `a` as stored, appended to `out`; returns `|a − â|`.
    fn encode(&self, a: &[f32], out: &mut Vec<u32>) -> f64 {
        // Native byte order, as `bytemuck` reads the words back.
        fn pack(out: &mut Vec<u32>, bytes: impl Iterator<Item = u8>) {
            let bytes: Vec<u8> = bytes.collect();
            out.extend(bytes.chunks(4).map(|c| {
                let mut w = [0u8; 4];
                w[..c.len()].copy_from_slice(c);
                u32::from_ne_bytes(w)
            }));
        }
        let err = |decoded: &mut dyn Iterator<Item = f64>| {
            a.iter()
                .zip(decoded)
                .map(|(&x, y)| (f64::from(x) - y).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        match self.storage {
            Storage::F32 => {
                out.extend(a.iter().map(|x| x.to_bits()));
                0.0
            }
            Storage::F16 => {
                let h: Vec<f16> = a.iter().map(|&x| f16::from_f32(x)).collect();
                pack(out, h.iter().flat_map(|x| x.to_bits().to_ne_bytes()));
                err(&mut h.iter().map(|x| f64::from(x.to_f32())))
            }
            Storage::I8 => {
                let c: Vec<i8> = a
                    .iter()
                    .map(|&x| (x * 127.0).round().clamp(-127.0, 127.0) as i8)
                    .collect();
                pack(out, c.iter().map(|&x| x.to_ne_bytes()[0]));
                err(&mut c.iter().map(|&x| f64::from(x) / 127.0))
            }
        }
    }

    /// Stored codes as the f32 vector they stand for, into `out` (replaced).
    fn decode(&self, code: &[u32], out: &mut Vec<f32>) {
        out.clear();
        match self.storage {
            Storage::F32 => out.extend_from_slice(bytemuck::cast_slice(code)),
            Storage::F16 => {
                let h: &[f16] = bytemuck::cast_slice::<u32, u16>(code)[..self.width].reinterpret_cast();
                out.resize(self.width, 0.0);
                h.convert_to_f32_slice(out);
            }
            Storage::I8 => {
                let c = &bytemuck::cast_slice::<u32, i8>(code)[..self.width];
                out.extend(c.iter().map(|&x| f32::from(x) * I8_STEP));
            }
        }
    }

    /// Point `p`'s vector as stored, in f32.
    fn vector(&self, p: u32) -> Vec<f32> {
        let mut v = Vec::with_capacity(self.width);
        self.decode(self.code(p), &mut v);
        v
    }

    /// What a reported similarity may be off the exact product when the stored vectors are
    /// within `err` of their own and the query has norm `qn` (module doc).
    fn bound(&self, err: f64, qn: f64) -> f32 {
        let u = f64::powi(2.0, -24);
        // The sum of `width` products, the i8 step and the rescaling by |q|.
        let n = (self.width + 2) as f64;
        let gamma = n * u / (1.0 - n * u);
        let tol = f64::from(F32_TOLERANCE) * qn.max(1.0) + qn * (err + gamma * (1.0 + err));
        next_up(tol * 1.01)
    }

    /// Point `p`'s neighbours on `level` (`p` must reach that level).
    fn links(&self, p: u32, level: usize) -> &[u32] {
        if level == 0 {
            let at = p as usize * self.stride;
            let n = self.level0[at] as usize;
            &self.level0[at + 1..at + 1 + n]
        } else {
            let at = self.upper_at(p, level);
            let n = self.upper[at] as usize;
            &self.upper[at + 1..at + 1 + n]
        }
    }

    /// Replace `p`'s neighbours on `level` with `to`.
    fn set_links(&mut self, p: u32, level: usize, to: &[u32]) {
        let list = self.list_mut(p, level);
        list[0] = to.len() as u32;
        list[1..=to.len()].copy_from_slice(to);
    }

    /// Point `p`'s list on `level` as stored: `[count, room for 2M links (level 0) or M]`.
    fn list_mut(&mut self, p: u32, level: usize) -> &mut [u32] {
        if level == 0 {
            let at = p as usize * self.stride;
            &mut self.level0[at..at + 1 + self.m0]
        } else {
            let at = self.upper_at(p, level);
            &mut self.upper[at..at + 1 + self.params.max_connections]
        }
    }

    #[inline]
    fn sim(&self, q: &[f32], p: u32) -> f32 {
        let code = self.code(p);
        match self.storage {
            Storage::F32 => dot_tree(q, bytemuck::cast_slice(code)),
            Storage::F16 => dot_half(
                q,
                bytemuck::cast_slice::<u32, u16>(code)[..self.width].reinterpret_cast(),
            ),
            Storage::I8 => dot_i8(q, &bytemuck::cast_slice::<u32, i8>(code)[..self.width]) * I8_STEP,
        }
    }

    /// Greedy descent on `level` from `from` (similarity `s`) to a local best.
    fn greedy(&self, q: &[f32], mut from: Near, level: usize) -> Near {
        loop {
            let mut moved = false;
            let links = self.links(from.i, level);
            // Every neighbour's vector asked for before the first is scored (−8 to −11 µs a
            // query at 10⁶, the same answers; twenty-first run).
            for &j in links {
                self.prefetch(j);
            }
            for &j in links {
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
        let mut fresh: Vec<u32> = Vec::with_capacity(self.m0);
        while let Some(c) = front.pop() {
            if c.s < floor {
                break;
            }
            // The unreached neighbours first, each vector prefetched as it is found, then
            // scored: the loads of a node's new neighbours are in flight together, and none
            // is spent on a neighbour already reached.
            fresh.clear();
            for &j in self.links(c.i, level) {
                if marks.first(j) {
                    self.prefetch(j);
                    fresh.push(j);
                }
            }
            for &j in &fresh {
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
            for x in self.code(p).iter().step_by(16) {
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
        let mut v = Vec::with_capacity(self.width);
        for c in cands {
            self.decode(self.code(c.i), &mut v);
            if kept.iter().all(|&r| self.sim(&v, r) <= c.s) {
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
        let q = self.vector(p);
        let m = self.params.max_connections;
        let mut at = Near {
            s: self.sim(&q, entry),
            i: entry,
        };
        for l in (level + 1..=self.top_level).rev() {
            at = self.greedy(&q, at, l);
        }
        let pool = self.marks.get_mut().unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut marks = pool.pop().unwrap_or_default();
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
        self.marks
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push(marks);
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
            let list = self.list_mut(n, level);
            let len = list[0] as usize;
            list[1 + len] = p;
            list[0] += 1;
            return;
        }
        let base = self.vector(n);
        let mut cands: Vec<Near> = have
            .iter()
            .chain(std::iter::once(&p))
            .map(|&j| Near {
                s: self.sim(&base, j),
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

    /// Store `v` under `id` as a new point, not yet linked; returns the point and its level.
    fn append(&mut self, id: u32, v: &[f32]) -> (u32, usize) {
        assert_eq!(v.len(), self.dim, "vector width");
        assert!(self.point_of(id).is_none(), "id {id} is already stored");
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
        let mut code = Vec::with_capacity(self.words);
        let err = self.encode(&a, &mut code);
        self.error.offer(next_up(err));
        self.level0.extend(code);
        if self.points.is_none() && self.ids.last().is_some_and(|&last| id < last) {
            self.points = Some(self.ids.iter().enumerate().map(|(p, &i)| (i, p as u32)).collect());
        }
        self.ids.push(id);
        if let Some(map) = &mut self.points {
            map.insert(id, p);
        }
        self.dead.push(false);
        if level > 0 {
            self.upper_of
                .push(u32::try_from(self.upper.len()).expect("upper levels fit u32 offsets"));
            self.upper.push(level as u32);
            self.upper.extend(std::iter::repeat_n(0, level * (1 + m)));
        } else {
            self.upper_of.push(NONE);
        }
        (p, level)
    }
}

/// The order a batch of points on `levels` is linked in (FAISS's `hnsw_add_vertices`): the
/// highest level first, and within a level a random order drawn from `rng`. The points of
/// the upper levels are then all linked before the bulk of level 0 arrives; linked in one
/// shuffled order instead, the graph on the benchmark's data at 10⁶ found 0.923 of the true
/// top 10 at ef = 64 and 0.942 at ef = 256 where this order finds 0.960 and 0.987
/// (docs/benchmarks.md, twenty-first run; spec-notes §43).
fn link_order(levels: &[u8], rng: &mut ChaCha8Rng) -> Vec<u32> {
    let mut order: Vec<u32> = (0..levels.len() as u32).collect();
    order.shuffle(rng);
    // Stable: the shuffle stays the order within a level.
    order.sort_by_key(|&i| Reverse(levels[i as usize]));
    order
}

impl VectorIndex for GraphIndex {
    fn insert(&mut self, id: u32, v: &[f32]) {
        let (p, level) = self.append(id, v);
        self.connect(p, level);
    }

    /// Stores the batch's points in its order (so ids that rise keep rising), then links them
    /// the highest level first, each level in an order shuffled by the graph's generator
    /// ([`link_order`], module doc).
    fn insert_batch(&mut self, items: &[(u32, &[f32])]) {
        // The batch's points are consecutive; a level is at most 30. Five bytes a point of
        // temporaries (a level and the order), two more while the stable sort runs, freed
        // before the call returns.
        // Room for the whole batch at once (`reserve`, so that batches of one still grow
        // the arrays geometrically): a large batch then never holds an array and its doubled
        // copy together, which at 10⁷ points is gigabytes.
        let n = items.len();
        self.level0.reserve(n * self.stride);
        self.ids.reserve(n);
        self.upper_of.reserve(n);
        self.dead.reserve(n);
        let first = self.ids.len() as u32;
        let levels: Vec<u8> = items.iter().map(|&(id, v)| self.append(id, v).1 as u8).collect();
        for i in link_order(&levels, &mut self.rng) {
            self.connect(first + i, usize::from(levels[i as usize]));
        }
    }

    fn tombstone(&mut self, id: u32) {
        if let Some(p) = self.point_of(id)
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

    /// f32: the inner product of the unit vectors, rescaled by `|q|` (measured ≤ 10⁻⁶); f16
    /// and i8: the bound of the module doc with the storage's worst rounding, for `|q| ≤ 1`.
    fn similarity_tolerance(&self) -> f32 {
        let worst = match self.storage {
            Storage::F32 => return F32_TOLERANCE,
            // Relative 2⁻¹¹ per coordinate of a unit vector, and subnormals' 2⁻²⁵ each.
            Storage::F16 => f64::powi(2.0, -11) + f64::powi(2.0, -25) * (self.width as f64).sqrt(),
            // Half a step per coordinate.
            Storage::I8 => 0.5 / 127.0 * (self.width as f64).sqrt(),
        };
        self.bound(worst, 1.0)
    }

    /// f16 and i8: the bound of the module doc with the largest rounding of any vector stored
    /// or covered, for this query's norm.
    fn query_tolerance(&self, q: &[f32]) -> f32 {
        if self.storage == Storage::F32 {
            return F32_TOLERANCE;
        }
        let qn = q.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt();
        self.bound(f64::from(self.error.get()), qn)
    }

    /// f16 and i8: the augmented vector as it would be stored (two vectors with the same codes
    /// are one point); f32: `v`.
    fn stored_form(&self, v: &[f32], out: &mut Vec<f32>) {
        if self.storage == Storage::F32 {
            out.clear();
            out.extend_from_slice(v);
            return;
        }
        let mut a = Vec::with_capacity(self.width);
        augment_into(v, 1.0, &mut a);
        let mut code = Vec::with_capacity(self.words);
        self.encode(&a, &mut code);
        self.decode(&code, out);
    }

    fn cover(&self, v: &[f32]) {
        if self.storage != Storage::F32 {
            let mut a = Vec::with_capacity(self.width);
            augment_into(v, 1.0, &mut a);
            let err = self.encode(&a, &mut Vec::with_capacity(self.words));
            self.error.offer(next_up(err));
        }
    }

    fn memory_bytes(&self) -> Option<usize> {
        // A map slot is a key, a value and a control byte; a visit tag two bytes.
        let map = self.points.as_ref().map_or(0, |m| m.capacity() * 9);
        let tags: usize = self
            .marks
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .iter()
            .map(|v| v.tags.capacity() * 2)
            .sum();
        Some(
            (self.level0.capacity() + self.ids.capacity() + self.upper_of.capacity() + self.upper.capacity()) * 4
                + self.dead.capacity()
                + map
                + tags,
        )
    }

    fn stored_bytes(&self) -> Option<usize> {
        let map = self.points.as_ref().map_or(0, |m| m.len() * 8);
        Some((self.level0.len() + self.upper.len()) * 4 + self.ids.len() * 9 + map)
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

    /// f16 and i8 storage: every reported similarity lies within the index's tolerance for
    /// the query of the exact inner product, the per-query tolerance never exceeds the worst
    /// case, the stored form is what the search scores, and the top 10 found are the exact
    /// top 10 up to that tolerance. i8 at d = 64, M = 8 stores under 160 bytes a point.
    #[test]
    fn rounded_storage_reports_within_its_tolerance() {
        let (n, d) = (3000, 64);
        let data = clustered(n, d, 11);
        let mut flat = FlatIndex::new(d);
        for (i, v) in data.iter().enumerate() {
            flat.insert(i as u32, v);
        }
        for storage in [Storage::F16, Storage::I8] {
            let params = HnswParams {
                max_connections: 8,
                ef_search: 256,
                ..HnswParams::default()
            };
            let mut g = GraphIndex::with_storage(d, params, storage);
            for (i, v) in data.iter().enumerate() {
                g.insert(i as u32, v);
            }
            assert_eq!(g.storage(), storage);
            let queries = clustered(100, d, 12);
            let (mut total, mut worst_seen) = (0.0, 0.0f32);
            for q in &queries {
                let tol = g.query_tolerance(q);
                assert!(tol > 0.0 && tol <= g.similarity_tolerance(), "{storage:?}: {tol}");
                let got = g.search(q, 10);
                assert_eq!(got.len(), 10);
                for &(id, s) in &got {
                    let off = (s - dot_tree(q, &data[id as usize])).abs();
                    worst_seen = worst_seen.max(off);
                    assert!(off <= tol, "{storage:?}: id {id} off by {off} > {tol}");
                    let mut form = Vec::new();
                    g.stored_form(&data[id as usize], &mut form);
                    let mut qa = q.clone();
                    qa.push(0.0);
                    assert!(
                        (dot_tree(&qa, &form) - s).abs() < 1e-5,
                        "{storage:?}: the stored form is scored"
                    );
                }
                let truth = flat.search(q, 10);
                let kth = truth[9].1 - 2.0 * tol;
                let hits = got
                    .iter()
                    .filter(|&&(id, _)| dot_tree(q, &data[id as usize]) >= kth)
                    .count();
                total += hits as f64 / 10.0;
            }
            let r = total / queries.len() as f64;
            assert!(r >= 0.98, "{storage:?}: recall@10 within the tolerance {r}");
            assert!(worst_seen > 0.0, "{storage:?}: the storage rounds");
            if storage == Storage::I8 {
                let per_point = g.stored_bytes().expect("counted") as f64 / n as f64;
                assert!(per_point < 160.0, "i8, M = 8, d = 64: {per_point} bytes a point");
            }
        }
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
                let levels = g.upper[slot as usize] as usize;
                assert!(levels >= 1);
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

    /// An alias (the same i8 codes as a stored vector, kept out of the graph by the NAI) is
    /// bounded by the tolerance once covered: `e₀` is stored exactly, so before the cover the
    /// tolerance counts no rounding and the alias's offset exceeds it.
    #[test]
    fn a_covered_alias_lies_within_the_query_tolerance() {
        let d = 16;
        let stored: Vec<f32> = (0..d).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect();
        // Under half a step (0.5 / 127) off e₀ on coordinate 1, renormalised.
        let delta = 0.003f32;
        let n = (1.0 + delta * delta).sqrt();
        let alias: Vec<f32> = (0..d)
            .map(|i| [1.0 / n, delta / n].get(i).copied().unwrap_or(0.0))
            .collect();
        let mut g = GraphIndex::with_storage(d, HnswParams::default(), Storage::I8);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        g.stored_form(&stored, &mut a);
        g.stored_form(&alias, &mut b);
        assert_eq!(a, b, "one stored form");
        g.insert(0, &stored);
        let q: Vec<f32> = (0..d).map(|i| if i == 1 { 1.0 } else { 0.0 }).collect();
        let offset = |g: &GraphIndex| {
            (
                (g.search(&q, 1)[0].1 - dot_tree(&q, &alias)).abs(),
                g.query_tolerance(&q),
            )
        };
        let (err, before) = offset(&g);
        assert!(
            err > before,
            "uncovered: the alias is {err:e} off, tolerance {before:e}"
        );
        g.cover(&alias);
        let (err, after) = offset(&g);
        assert!(err <= after, "covered: the alias is {err:e} off, tolerance {after:e}");
    }

    /// Ids that arrive out of order are found by a map (in order, by searching the ids).
    #[test]
    fn ids_in_any_order_are_found() {
        let (n, d) = (600, 16);
        let data = clustered(n, d, 4);
        let order: Vec<u32> = (0..n as u32).map(|i| (i * 7919) % n as u32).collect();
        for ids in [(0..n as u32).collect::<Vec<_>>(), order] {
            let mut g = GraphIndex::new(d, HnswParams::default());
            for &i in &ids {
                g.insert(i, &data[i as usize]);
            }
            assert_eq!(g.points.is_some(), !ids.is_sorted());
            g.tombstone(5);
            for (i, v) in data.iter().enumerate().skip(1).step_by(37) {
                let got = g.search(v, 3);
                assert_eq!(got[0].0, i as u32, "a point is its own nearest");
                assert!(got.iter().all(|r| r.0 != 5));
            }
        }
    }

    /// Points along a walk, as an agent's anchors arrive: each a small step from the one
    /// before (renormalised), a jump to a fresh direction every `run` points.
    fn trajectory(n: usize, d: usize, run: usize, seed: u64) -> Vec<Vec<f32>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut at = unit(&mut rng, d);
        (0..n)
            .map(|i| {
                if i % run == 0 {
                    at = unit(&mut rng, d);
                }
                let v: Vec<f32> = at.iter().map(|x| x + 0.08 * (rng.random::<f32>() - 0.5)).collect();
                let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
                at = v.into_iter().map(|x| x / norm).collect();
                at.clone()
            })
            .collect()
    }

    /// A batch is stored in its order (rising ids need no map) and linked in a shuffled one,
    /// the same each time; along a trajectory that graph finds more of a query's true
    /// neighbours at a small beam than the one linked in arrival order (module doc).
    #[test]
    fn a_batch_is_linked_in_a_shuffled_order() {
        let (n, d) = (4000, 16);
        let data = trajectory(n, d, 400, 21);
        let params = HnswParams {
            ef_search: 10,
            ..HnswParams::default()
        };
        let items: Vec<(u32, &[f32])> = data.iter().enumerate().map(|(i, v)| (i as u32, &v[..])).collect();
        let batch = || {
            let mut g = GraphIndex::new(d, params);
            g.insert_batch(&items);
            g
        };
        let (a, b) = (batch(), batch());
        assert_eq!(a.level0, b.level0, "the same batch links the same graph");
        assert_eq!(a.ids, (0..n as u32).collect::<Vec<_>>(), "points in the batch's order");
        assert!(a.points.is_none(), "rising ids need no map");
        let mut one_by_one = GraphIndex::new(d, params);
        for &(id, v) in &items {
            one_by_one.insert(id, v);
        }
        let mut flat = FlatIndex::new(d);
        for &(id, v) in &items {
            flat.insert(id, v);
        }
        let queries = trajectory(300, d, 10, 22);
        let recall_of = |g: &GraphIndex| {
            queries
                .iter()
                .map(|q| recall(&g.search(q, 10), &flat.search(q, 10)))
                .sum::<f64>()
                / queries.len() as f64
        };
        let (shuffled, arrival) = (recall_of(&a), recall_of(&one_by_one));
        assert!(
            shuffled > arrival + 0.01,
            "recall@10 at ef = 10: linked shuffled {shuffled:.3}, in arrival order {arrival:.3}"
        );
    }

    /// A batch is linked the highest level first, each level in a shuffled order.
    #[test]
    fn a_batch_is_linked_level_by_level_from_the_top() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let levels: Vec<u8> = (0..2000)
            .map(|i| [0, 0, 0, 0, 0, 1, 0, 2, 0, 1][i % 10] + u8::from(i == 1234) * 3)
            .collect();
        let order = link_order(&levels, &mut ChaCha8Rng::seed_from_u64(7));
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..2000).collect::<Vec<u32>>(), "every point once");
        assert_eq!(order[0], 1234, "the one point on level 3 first");
        let along: Vec<u8> = order.iter().map(|&i| levels[i as usize]).collect();
        assert!(
            along.windows(2).all(|w| w[0] >= w[1]),
            "levels never rise along the order"
        );
        let zero: Vec<u32> = order.iter().copied().filter(|&i| levels[i as usize] == 0).collect();
        assert!(zero.windows(2).any(|w| w[0] > w[1]), "level 0 is not in arrival order");
        assert_eq!(
            order,
            link_order(&levels, &mut ChaCha8Rng::seed_from_u64(7)),
            "the same seed, the same order"
        );
        assert_ne!(order, link_order(&levels, &mut rng), "another seed, another order");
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
