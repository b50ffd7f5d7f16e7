//! Vector indexes for Plane 1 (the NAI): one small trait and two implementations.
//!
//! [`VectorIndex`] stores `(id, vector)` pairs and answers "the `k` stored vectors with the
//! largest inner product with `q`", best first, as `(id, similarity)`. [`FlatIndex`] is the
//! exact reference (a linear scan). [`HnswIndex`] is the approximate backend on `hnsw_rs`.
//!
//! # Inner product on an angular index
//!
//! `hnsw_rs`'s `DistDot` computes `1 − a·b` and asserts `a·b ≤ 1`, so it needs unit vectors.
//! An anchor `[√λ_S·Ŝ, √λ_D·D̂]` has norm ≤ 1, but not always 1 (a zero sensory or drive
//! part makes it shorter), and ranking by cosine is not ranking by inner product when norms
//! differ. Rather than normalising the anchor (which would change the order), the backend
//! uses the standard MIPS-to-cosine reduction: a stored vector `x` (`|x| ≤ 1`) becomes
//! `[x, √(1 − |x|²)]`, which has norm 1, and a query `q` becomes `[q/|q|, 0]`. Then
//! `x′·q′ = x·q / |q|`, so the index orders exactly by the inner product, and the similarity
//! it reports is rescaled by `|q|` back to `x·q` (up to f32 rounding). The core re-scores every
//! returned id exactly anyway; the NAI also recomputes each returned similarity from the
//! database before it uses it for certification.

use std::sync::atomic::{AtomicU32, Ordering};

use hnsw_rs::prelude::{DistDot, Hnsw};
use xmmm_core::association::dot;

/// The MIPS-to-cosine reduction (module doc): `[x, √(1 − |x|²)]`, normalised and scaled by
/// `scale`, into `out` (replaced). Shared by every graph backend.
pub(crate) fn augment_into(x: &[f32], scale: f64, out: &mut Vec<f32>) {
    let n2: f64 = x.iter().map(|&v| f64::from(v) * f64::from(v)).sum();
    let tail = (1.0 - n2).max(0.0).sqrt();
    let norm = (n2 + tail * tail).sqrt().max(1e-30);
    out.clear();
    out.extend(x.iter().map(|&v| (f64::from(v) / norm * scale) as f32));
    out.push((tail / norm * scale) as f32);
}

/// A running maximum of non-negative f32s, updated from parallel adds (the bit patterns of
/// non-negative floats order as the floats do).
#[derive(Debug, Default)]
pub(crate) struct MaxF32(AtomicU32);

impl MaxF32 {
    pub(crate) fn offer(&self, v: f32) {
        self.0.fetch_max(v.max(0.0).to_bits(), Ordering::Relaxed);
    }

    pub(crate) fn get(&self) -> f32 {
        f32::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// The smallest f32 at or above `x` (non-negative `x`), from an f64.
pub(crate) fn next_up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) >= x {
        f
    } else {
        f32::from_bits(f.to_bits() + 1)
    }
}

/// A store of vectors searched by inner product.
pub trait VectorIndex {
    /// Store `v` under `id`. Ids are unique; a vector is never changed once stored.
    fn insert(&mut self, id: u32, v: &[f32]);

    /// Insert many at once (the default inserts one by one).
    fn insert_batch(&mut self, items: &[(u32, &[f32])]) {
        for &(id, v) in items {
            self.insert(id, v);
        }
    }

    /// Hide `id` from later searches (the default does nothing: anchors are never deleted in
    /// this version of the core).
    fn tombstone(&mut self, _id: u32) {}

    /// The (up to) `k` stored vectors with the largest inner product with `q`, as
    /// `(id, similarity)`, best first.
    fn search(&self, q: &[f32], k: usize) -> Vec<(u32, f32)>;

    /// Number of stored vectors (tombstoned ones included).
    fn len(&self) -> usize;

    /// Whether nothing is stored.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether a search is exact (returns the true top-k).
    fn is_exact(&self) -> bool;

    /// The (up to) `k` stored vectors with the largest inner product with `q` among those whose
    /// id passes `keep`, best first. The default searches for `k` and drops what fails `keep`
    /// (so it may return fewer than `k` although more pass); backends that can apply the
    /// filter during the search override it.
    fn search_filtered(&self, q: &[f32], k: usize, keep: &(dyn Fn(u32) -> bool + Sync)) -> Vec<(u32, f32)> {
        let mut v = self.search(q, k);
        v.retain(|r| keep(r.0));
        v
    }

    /// How far a reported similarity may be from the exact inner product (storage rounding:
    /// f16 storage reports ≈ 10⁻³; f32 storage 0). The NAI adds it to its certificate margin.
    fn similarity_tolerance(&self) -> f32 {
        0.0
    }

    /// The same bound for one query `q` (what the search with `q` may report off the exact
    /// inner product); by default [`Self::similarity_tolerance`]. Backends that can bound it
    /// tighter per query (f16 storage, [`crate::UsearchIndex`]) override it; it must never
    /// be smaller than the true error.
    fn query_tolerance(&self, _q: &[f32]) -> f32 {
        self.similarity_tolerance()
    }

    /// The form in which this index would store `v`, into `out` (by default `v` itself).
    /// Two vectors of equal stored form are one point to the index, so the NAI keeps the
    /// later ones out of the graph as aliases of the first ([`Self::cover`]): a graph of many
    /// identical points forms islands that a search cannot reach.
    fn stored_form(&self, v: &[f32], out: &mut Vec<f32>) {
        out.clear();
        out.extend_from_slice(v);
    }

    /// Count `v`, an alias of a stored vector of the same [`Self::stored_form`], in
    /// [`Self::query_tolerance`] as if it were stored: a reported similarity then bounds the
    /// alias's exact one as well as its representative's. Backends whose tolerance does not
    /// depend on what is stored do nothing (the default).
    fn cover(&self, _v: &[f32]) {}

    /// Set the search's beam width (HNSW's ef at search; a search for `k` still widens it to
    /// `k`). Backends without one ignore it (the default).
    fn set_beam(&mut self, _ef: usize) {}

    /// Bytes held by the index, where the backend can tell (`None`: measure the process).
    fn memory_bytes(&self) -> Option<usize> {
        None
    }

    /// Bytes of what the index stores (its vectors and its graph), without the allocator's
    /// slack that [`Self::memory_bytes`] may include; by default the same.
    fn stored_bytes(&self) -> Option<usize> {
        self.memory_bytes()
    }
}

/// Builds one index part for vectors of a given width (shared by a plane and its forks).
pub type SharedIndexFactory<I> = std::sync::Arc<dyn Fn(usize) -> I + Send + Sync>;

/// An index part that forks share: a stack of layers behind [`Arc`]s, copy-on-write.
///
/// A plane that is [forked](crate::Nai::fork) (one trained agent tested on many layouts)
/// shares the layers it has built with its forks instead of rebuilding them: cloning a
/// `Layered` clones only the `Arc`s. An insert goes into the top layer while that layer is
/// owned by this part alone ([`Arc::get_mut`]); once it is shared, a fresh layer is started, so
/// nothing a fork stores is ever seen by its parent or its siblings. A search asks every layer
/// for its top `k` and merges them: the merged top `k` is exactly the top `k` of the union of
/// the layers' answers, and an entry no layer returned is, for each layer that returned `k`, at
/// most as similar as that layer's last answer, hence at most the merged `k`-th. The
/// certificates built on [`VectorIndex::search`] (the `k`-th result bounds what was not
/// returned; a short answer that covers the whole part bounds nothing) therefore carry over.
pub struct Layered<I> {
    layers: Vec<std::sync::Arc<I>>,
}

impl<I> Clone for Layered<I> {
    fn clone(&self) -> Self {
        Self {
            layers: self.layers.clone(),
        }
    }
}

impl<I> Default for Layered<I> {
    fn default() -> Self {
        Self { layers: Vec::new() }
    }
}

impl<I: VectorIndex> Layered<I> {
    /// A part of one (empty or not) layer.
    pub(crate) fn with_layer(index: I) -> Self {
        Self {
            layers: vec![std::sync::Arc::new(index)],
        }
    }

    /// The top layer, where inserts go (`None` while there is none).
    pub(crate) fn top(&self) -> Option<&std::sync::Arc<I>> {
        self.layers.last()
    }

    /// Insert `items` into the top layer, or into a new one made by `make` when the top layer
    /// is shared with a fork (or there is none yet).
    pub fn insert_batch(&mut self, items: &[(u32, &[f32])], make: impl FnOnce() -> I) {
        if items.is_empty() {
            return;
        }
        let owned = self.layers.last_mut().and_then(std::sync::Arc::get_mut);
        match owned {
            Some(top) => top.insert_batch(items),
            None => {
                let mut fresh = make();
                fresh.insert_batch(items);
                self.layers.push(std::sync::Arc::new(fresh));
            }
        }
    }

    /// The (up to) `k` stored vectors with the largest inner product with `q` over every
    /// layer, best first (ties: lower id first).
    pub fn search(&self, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        match &self.layers[..] {
            [] => Vec::new(),
            [one] => one.search(q, k),
            layers => top_k(layers.iter().flat_map(|l| l.search(q, k)).collect(), k),
        }
    }

    /// Number of stored vectors over every layer.
    pub fn len(&self) -> usize {
        self.layers.iter().map(|l| l.len()).sum()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of layers (1 for a part that was never forked).
    pub fn layers(&self) -> usize {
        self.layers.len()
    }

    /// Whether a search is exact (every layer's is).
    pub fn is_exact(&self) -> bool {
        self.layers.iter().all(|l| l.is_exact())
    }

    /// [`VectorIndex::cover`] in the top layer (every layer's tolerance counts in
    /// [`Self::query_tolerance`]; a layer shared with forks only grows looser for them).
    pub fn cover(&self, v: &[f32]) {
        if let Some(top) = self.layers.last() {
            top.cover(v);
        }
    }

    /// The largest similarity tolerance of any layer.
    pub fn similarity_tolerance(&self) -> f32 {
        self.layers.iter().map(|l| l.similarity_tolerance()).fold(0.0, f32::max)
    }

    /// The largest tolerance of any layer for the query `q` ([`VectorIndex::query_tolerance`]).
    pub fn query_tolerance(&self, q: &[f32]) -> f32 {
        self.layers.iter().map(|l| l.query_tolerance(q)).fold(0.0, f32::max)
    }

    /// Bytes held by every layer, where each backend can tell (layers shared with forks are
    /// counted in full).
    pub fn memory_bytes(&self) -> Option<usize> {
        self.layers.iter().map(|l| l.memory_bytes()).sum()
    }

    /// Bytes stored by every layer ([`VectorIndex::stored_bytes`]).
    pub fn stored_bytes(&self) -> Option<usize> {
        self.layers.iter().map(|l| l.stored_bytes()).sum()
    }
}

/// The exact reference: a flat matrix scanned in full.
#[derive(Debug, Clone, Default)]
pub struct FlatIndex {
    dim: usize,
    ids: Vec<u32>,
    data: Vec<f32>,
    dead: Vec<bool>,
}

impl FlatIndex {
    /// An empty index of vectors of width `dim`.
    pub fn new(dim: usize) -> Self {
        Self { dim, ..Self::default() }
    }

    /// Remove everything.
    pub fn clear(&mut self) {
        self.ids.clear();
        self.data.clear();
        self.dead.clear();
    }

    /// The stored `(id, vector)` pairs, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &[f32])> + '_ {
        self.ids.iter().copied().zip(self.data.chunks_exact(self.dim.max(1)))
    }
}

/// Sort `(id, sim)` best first (ties: lower id first) and keep `k`: the top k selected, then
/// only those sorted (a total order, so the same as the first k of a full sort).
pub(crate) fn top_k(mut v: Vec<(u32, f32)>, k: usize) -> Vec<(u32, f32)> {
    let by = |a: &(u32, f32), b: &(u32, f32)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0));
    if v.len() > k && k > 0 {
        v.select_nth_unstable_by(k - 1, by);
        v.truncate(k);
    }
    v.sort_by(by);
    v.truncate(k);
    v
}

impl VectorIndex for FlatIndex {
    fn insert(&mut self, id: u32, v: &[f32]) {
        assert_eq!(v.len(), self.dim, "vector width");
        self.ids.push(id);
        self.data.extend_from_slice(v);
        self.dead.push(false);
    }

    fn tombstone(&mut self, id: u32) {
        if let Some(i) = self.ids.iter().position(|&j| j == id) {
            self.dead[i] = true;
        }
    }

    fn search(&self, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        let all = self
            .iter()
            .zip(&self.dead)
            .filter(|(_, dead)| !**dead)
            .map(|((id, row), _)| (id, dot(q, row)))
            .collect();
        top_k(all, k)
    }

    fn len(&self) -> usize {
        self.ids.len()
    }

    fn is_exact(&self) -> bool {
        true
    }

    fn search_filtered(&self, q: &[f32], k: usize, keep: &(dyn Fn(u32) -> bool + Sync)) -> Vec<(u32, f32)> {
        let all = self
            .iter()
            .zip(&self.dead)
            .filter(|((id, _), dead)| !**dead && keep(*id))
            .map(|((id, row), _)| (id, dot(q, row)))
            .collect();
        top_k(all, k)
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(self.ids.capacity() * 4 + self.data.capacity() * 4 + self.dead.capacity())
    }
}

/// HNSW construction and search parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HnswParams {
    /// M: neighbours per node (level 0 holds 2M).
    pub max_connections: usize,
    /// ef at construction.
    pub ef_construction: usize,
    /// ef at search (raised to k when k is larger).
    pub ef_search: usize,
    /// A capacity hint.
    pub capacity: usize,
    /// Batches at least this large are inserted with `parallel_insert_slice` (rayon), which
    /// makes the graph depend on thread timing; smaller ones are inserted sequentially, which
    /// is deterministic.
    pub parallel_batch: usize,
}

impl Default for HnswParams {
    fn default() -> Self {
        Self {
            max_connections: 16,
            ef_construction: 100,
            ef_search: 64,
            capacity: 100_000,
            parallel_batch: 4096,
        }
    }
}

/// The approximate backend: `hnsw_rs` with `DistDot` on augmented unit vectors (see the
/// module doc).
pub struct HnswIndex {
    dim: usize,
    params: HnswParams,
    hnsw: Hnsw<'static, f32, DistDot>,
    len: usize,
    dead: Vec<bool>,
}

impl std::fmt::Debug for HnswIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HnswIndex")
            .field("dim", &self.dim)
            .field("len", &self.len)
            .field("params", &self.params)
            .finish()
    }
}

/// Scale so that rounding can never push a unit dot product above 1 (DistDot asserts it).
const UNIT: f64 = 1.0 - 1e-6;

impl HnswIndex {
    /// An empty index of vectors of width `dim` (norm ≤ 1).
    pub fn new(dim: usize, params: HnswParams) -> Self {
        let max_layer = 16;
        let hnsw = Hnsw::new(
            params.max_connections,
            params.capacity.max(1),
            max_layer,
            params.ef_construction,
            DistDot {},
        );
        Self {
            dim,
            params,
            hnsw,
            len: 0,
            dead: Vec::new(),
        }
    }

    /// `[x, √(1 − |x|²)]`, normalised (norm `UNIT`).
    fn augment(&self, x: &[f32]) -> Vec<f32> {
        assert_eq!(x.len(), self.dim, "vector width");
        let mut out = Vec::with_capacity(x.len() + 1);
        augment_into(x, UNIT, &mut out);
        out
    }

    fn mark_alive(&mut self, id: u32) {
        let i = id as usize;
        if self.dead.len() <= i {
            self.dead.resize(i + 1, false);
        }
        self.len += 1;
    }
}

impl VectorIndex for HnswIndex {
    fn insert(&mut self, id: u32, v: &[f32]) {
        let a = self.augment(v);
        self.hnsw.insert_slice((&a, id as usize));
        self.mark_alive(id);
    }

    fn insert_batch(&mut self, items: &[(u32, &[f32])]) {
        if items.len() < self.params.parallel_batch {
            for &(id, v) in items {
                self.insert(id, v);
            }
            return;
        }
        let aug: Vec<Vec<f32>> = items.iter().map(|&(_, v)| self.augment(v)).collect();
        let refs: Vec<(&[f32], usize)> = aug
            .iter()
            .zip(items)
            .map(|(a, &(id, _))| (&a[..], id as usize))
            .collect();
        self.hnsw.parallel_insert_slice(&refs);
        for &(id, _) in items {
            self.mark_alive(id);
        }
    }

    fn tombstone(&mut self, id: u32) {
        if let Some(d) = self.dead.get_mut(id as usize) {
            *d = true;
        }
    }

    fn set_beam(&mut self, ef: usize) {
        self.params.ef_search = ef;
    }

    fn search(&self, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        if self.len == 0 || k == 0 {
            return Vec::new();
        }
        let qn = q.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt();
        if qn <= 0.0 {
            // Every inner product is 0: any k ids are a correct answer.
            return Vec::new();
        }
        let mut qa: Vec<f32> = q.iter().map(|&v| (f64::from(v) / qn * UNIT) as f32).collect();
        qa.push(0.0);
        let ef = self.params.ef_search.max(k);
        let scale = qn / (UNIT * UNIT);
        let res = self.hnsw.search(&qa, k, ef);
        let mut out: Vec<(u32, f32)> = res
            .into_iter()
            .filter(|n| !self.dead.get(n.d_id).copied().unwrap_or(false))
            .map(|n| (n.d_id as u32, ((1.0 - f64::from(n.distance)) * scale) as f32))
            .collect();
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        out
    }

    fn search_filtered(&self, q: &[f32], k: usize, keep: &(dyn Fn(u32) -> bool + Sync)) -> Vec<(u32, f32)> {
        if self.len == 0 || k == 0 {
            return Vec::new();
        }
        let qn = q.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt();
        if qn <= 0.0 {
            return Vec::new();
        }
        let mut qa: Vec<f32> = q.iter().map(|&v| (f64::from(v) / qn * UNIT) as f32).collect();
        qa.push(0.0);
        let ef = self.params.ef_search.max(k);
        let scale = qn / (UNIT * UNIT);
        // hnsw_rs applies the filter during the level-0 walk (with its early exit off).
        let filter = |id: &usize| !self.dead.get(*id).copied().unwrap_or(false) && keep(*id as u32);
        let res = self.hnsw.search_filter(&qa, k, ef, Some(&filter));
        let mut out: Vec<(u32, f32)> = res
            .into_iter()
            .map(|n| (n.d_id as u32, ((1.0 - f64::from(n.distance)) * scale) as f32))
            .collect();
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        out
    }

    fn len(&self) -> usize {
        self.len
    }

    fn is_exact(&self) -> bool {
        false
    }
}
