//! The `usearch` backend of [`VectorIndex`]: the Rust crate over the C++ USearch library
//! (an HNSW graph in flat arrays), with f16 vector storage by default.
//!
//! Vectors are stored with the same MIPS-to-cosine reduction as [`crate::HnswIndex`] (a
//! stored `x`, `|x| ≤ 1`, becomes the unit `[x, √(1 − |x|²)]`; a query `q` becomes
//! `[q/|q|, 0]`), searched with USearch's inner-product metric (distance `1 − a·b`), and the
//! reported similarity is rescaled by `|q|` back to `x·q`.
//!
//! With f16 storage the vectors and queries are rounded here (to nearest, ties to even) and
//! handed to USearch as f16, so the index knows exactly what it stores. Each coordinate carries
//! a relative rounding error of at most 2⁻¹¹, so a reported similarity can be off by about
//! `|q| · 10⁻³` ([`VectorIndex::similarity_tolerance`], the worst case). The index also keeps
//! the largest rounding error `ε = max |a − f16(a)|` of any stored vector, and bounds one
//! query's error by Cauchy–Schwarz ([`VectorIndex::query_tolerance`]):
//! `|q̂·a − f16(q̂)·f16(a)| ≤ |q̂|·ε + |q̂ − f16(q̂)|·max |f16(a)|`, plus the f32 accumulation
//! of USearch's kernels (NumKong's f16 dot converts to f32 and accumulates in f32). On the
//! benchmark's unit anchors that is ≈ 4 · 10⁻⁴ instead of 2 · 10⁻³; the NAI widens its
//! certificate by it.
//!
//! i8 storage (one byte a coordinate, for the memory budget at 10⁷) uses USearch's cosine
//! metric, which renormalises the quantised vectors: USearch scales a vector to 127 / |v| and
//! truncates, so each quantised vector is within an angle `asin(√D / 127)` of its own (D the
//! augmented width), and a reported similarity within `2 · asin(√D / 127) · |q|` of the exact
//! one (≈ 0.13 at D = 65). That tolerance is rigorous but wide: the NAI's graph certificate
//! rarely holds through it, and the answer rests on its IF-tier proof or its exact fallback.
//!
//! Tombstones are USearch's own `remove` (the node stays in the graph as a routing point and
//! is never returned). Filtered search is USearch's `filtered_search`: the predicate is applied
//! during the graph walk, not after it. Capacity is reserved ahead (USearch refuses an add past
//! its reserved capacity) by doubling. Batches of at least [`UsearchParams::parallel_batch`]
//! are added from rayon tasks (USearch's adds are thread-safe); the graph then depends on
//! thread timing. Smaller batches are added in order, which is deterministic.

use half::f16;
use rayon::prelude::*;
use thiserror::Error;
use usearch::{Index, IndexOptions, MetricKind, ScalarKind};

use crate::index::{MaxF32, SharedIndexFactory, VectorIndex, next_up};

/// Failures of the USearch library (a C++ exception carried through `cxx`).
#[derive(Debug, Error)]
pub enum UsearchError {
    /// Creating the index failed.
    #[error("usearch: creating an index of {dimensions} dimensions: {message}")]
    Create {
        /// Vector width (after augmentation).
        dimensions: usize,
        /// The library's message.
        message: String,
    },
    /// Reserving capacity failed (out of memory).
    #[error("usearch: reserving capacity for {capacity} vectors: {message}")]
    Reserve {
        /// The capacity asked for.
        capacity: usize,
        /// The library's message.
        message: String,
    },
}

/// How vectors are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Storage {
    /// Half precision (2 bytes a coordinate): half the memory, similarity error ≈ 10⁻³.
    #[default]
    F16,
    /// Single precision.
    F32,
    /// Signed bytes (USearch's i8 quantisation under its cosine metric): a quarter of f32,
    /// similarity error up to ≈ 0.13 (see the module doc).
    I8,
}

/// USearch construction and search parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UsearchParams {
    /// M: neighbours per node (level 0 holds 2M).
    pub connectivity: usize,
    /// ef at construction.
    pub expansion_add: usize,
    /// ef at search (USearch raises it to k when k is larger).
    pub expansion_search: usize,
    /// Vector storage.
    pub storage: Storage,
    /// Capacity reserved at creation.
    pub capacity: usize,
    /// Batches at least this large are added from rayon tasks (not deterministic).
    pub parallel_batch: usize,
}

impl Default for UsearchParams {
    fn default() -> Self {
        Self {
            connectivity: 16,
            expansion_add: 128,
            expansion_search: 64,
            storage: Storage::F16,
            capacity: 1024,
            parallel_batch: 4096,
        }
    }
}

/// The approximate backend on USearch (see the module doc).
pub struct UsearchIndex {
    dim: usize,
    params: UsearchParams,
    index: Index,
    len: usize,
    /// f16 storage: the largest `|a − f16(a)|` of any stored (augmented) vector.
    f16_error: MaxF32,
    /// f16 storage: the largest `|f16(a)|`.
    f16_norm: MaxF32,
}

/// Round `x` to f16 (to nearest, ties to even) into `bits`; return `(|x − f16(x)|, |f16(x)|)`.
fn to_f16(x: &[f32], bits: &mut Vec<i16>) -> (f64, f64) {
    bits.clear();
    let (mut err, mut norm) = (0.0f64, 0.0f64);
    for &v in x {
        let h = f16::from_f32(v);
        bits.push(h.to_bits() as i16);
        let r = f64::from(h.to_f32());
        err += (f64::from(v) - r).powi(2);
        norm += r * r;
    }
    (err.sqrt(), norm.sqrt())
}

impl std::fmt::Debug for UsearchIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UsearchIndex")
            .field("dim", &self.dim)
            .field("len", &self.len)
            .field("params", &self.params)
            .finish()
    }
}

/// Keep the augmented vectors' norm a hair under 1 (as for hnsw_rs), so rounding never makes
/// an inner product exceed 1.
const UNIT: f64 = 1.0 - 1e-6;

impl UsearchIndex {
    /// A factory of indexes with `params`, for a plane and its forks. The indexes it makes
    /// panic if USearch cannot create one (it fails only on allocation).
    pub fn factory(params: UsearchParams) -> SharedIndexFactory<UsearchIndex> {
        std::sync::Arc::new(move |d| UsearchIndex::new(d, params).unwrap_or_else(|e| panic!("{e}")))
    }

    /// An empty index of vectors of width `dim` (norm ≤ 1).
    pub fn new(dim: usize, params: UsearchParams) -> Result<Self, UsearchError> {
        let options = IndexOptions {
            dimensions: dim + 1,
            // i8 needs the cosine metric: the inner product of raw i8 codes is scaled by 127².
            metric: match params.storage {
                Storage::I8 => MetricKind::Cos,
                Storage::F16 | Storage::F32 => MetricKind::IP,
            },
            quantization: match params.storage {
                Storage::F16 => ScalarKind::F16,
                Storage::F32 => ScalarKind::F32,
                Storage::I8 => ScalarKind::I8,
            },
            connectivity: params.connectivity,
            expansion_add: params.expansion_add,
            expansion_search: params.expansion_search,
            multi: false,
        };
        let index = Index::new(&options).map_err(|e| UsearchError::Create {
            dimensions: dim + 1,
            message: e.to_string(),
        })?;
        let this = Self {
            dim,
            params,
            index,
            len: 0,
            f16_error: MaxF32::default(),
            f16_norm: MaxF32::default(),
        };
        this.reserve(params.capacity.max(16))?;
        Ok(this)
    }

    /// The parameters.
    pub fn params(&self) -> UsearchParams {
        self.params
    }

    /// Bytes the library holds for this index (graph, vectors, key map, the unused tails of
    /// its arenas, the reserved capacity and the thread contexts).
    pub fn memory_usage(&self) -> usize {
        self.index.memory_usage()
    }

    fn reserve(&self, capacity: usize) -> Result<(), UsearchError> {
        let threads = rayon::current_num_threads().max(1);
        self.index
            .reserve_capacity_and_threads(capacity, threads)
            .map_err(|e| UsearchError::Reserve {
                capacity,
                message: e.to_string(),
            })
    }

    /// Make room for `more` vectors (doubling).
    fn grow(&mut self, more: usize) {
        let need = self.index.size() + more;
        if need > self.index.capacity() {
            let cap = need.max(2 * self.index.capacity());
            // An allocation failure here is out-of-memory: there is no way to store the vector.
            if let Err(e) = self.reserve(cap) {
                panic!("{e}");
            }
        }
    }

    /// `[x, √(1 − |x|²)]`, normalised (norm `UNIT`).
    fn augment(&self, x: &[f32], out: &mut Vec<f32>) {
        assert_eq!(x.len(), self.dim, "vector width");
        crate::index::augment_into(x, UNIT, out);
    }

    /// The query `[q/|q|, 0]` and `|q|` (`None` for a zero query).
    fn query(&self, q: &[f32]) -> Option<(Vec<f32>, f64)> {
        let qn = q.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt();
        if qn <= 0.0 {
            return None;
        }
        let mut qa: Vec<f32> = q.iter().map(|&v| (f64::from(v) / qn * UNIT) as f32).collect();
        qa.push(0.0);
        Some((qa, qn))
    }

    fn results(&self, m: usearch::ffi::Matches, qn: f64) -> Vec<(u32, f32)> {
        // The inner product of the two stored vectors carries UNIT²; the cosine does not.
        let scale = match self.params.storage {
            Storage::I8 => qn,
            Storage::F16 | Storage::F32 => qn / (UNIT * UNIT),
        };
        let mut out: Vec<(u32, f32)> = m
            .keys
            .iter()
            .zip(&m.distances)
            .map(|(&key, &d)| (key as u32, ((1.0 - f64::from(d)) * scale) as f32))
            .collect();
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        out
    }

    /// Round the augmented `a` to f16 into `bits` and count its rounding in the tolerance.
    fn round_and_count(&self, a: &[f32], bits: &mut Vec<i16>) {
        let (err, norm) = to_f16(a, bits);
        // Rounded up so that the bound stays a bound after the cast.
        self.f16_error.offer(next_up(err));
        self.f16_norm.offer(next_up(norm));
    }

    /// Add the augmented `a` (rounded to f16 first with f16 storage; `bits` is scratch).
    fn add_one(&self, id: u32, a: &[f32], bits: &mut Vec<i16>) {
        let key = u64::from(id);
        let added = if self.params.storage == Storage::F16 {
            self.round_and_count(a, bits);
            self.index.add(key, usearch::f16::from_i16s(bits))
        } else {
            self.index.add(key, a)
        };
        // The capacity was reserved and the width checked, so an error is a broken invariant
        // (a duplicate key in a non-multi index).
        if let Err(e) = added {
            panic!("usearch add {id}: {e}");
        }
    }

    /// Search for the augmented query `qa` (rounded to f16 first with f16 storage, as the
    /// tolerance assumes), through `keep` when given.
    fn search_augmented(
        &self,
        qa: &[f32],
        k: usize,
        keep: Option<&(dyn Fn(u32) -> bool + Sync)>,
    ) -> usearch::ffi::Matches {
        let found = if self.params.storage == Storage::F16 {
            let mut bits = Vec::with_capacity(qa.len());
            to_f16(qa, &mut bits);
            let q = usearch::f16::from_i16s(&bits);
            match keep {
                Some(keep) => self.index.filtered_search(q, k, |key| keep(key as u32)),
                None => self.index.search(q, k),
            }
        } else {
            match keep {
                Some(keep) => self.index.filtered_search(qa, k, |key| keep(key as u32)),
                None => self.index.search(qa, k),
            }
        };
        // The width is checked by `query`'s construction; USearch fails only on allocation.
        found.unwrap_or_else(|e| panic!("usearch search: {e}"))
    }
}

impl VectorIndex for UsearchIndex {
    fn insert(&mut self, id: u32, v: &[f32]) {
        self.grow(1);
        let mut a = Vec::with_capacity(self.dim + 1);
        self.augment(v, &mut a);
        self.add_one(id, &a, &mut Vec::new());
        self.len += 1;
    }

    fn insert_batch(&mut self, items: &[(u32, &[f32])]) {
        self.grow(items.len());
        if items.len() < self.params.parallel_batch {
            let (mut a, mut bits) = (Vec::with_capacity(self.dim + 1), Vec::new());
            for &(id, v) in items {
                self.augment(v, &mut a);
                self.add_one(id, &a, &mut bits);
            }
        } else {
            let this = &*self;
            items.par_iter().for_each_init(
                || (Vec::new(), Vec::new()),
                |(a, bits), &(id, v)| {
                    this.augment(v, a);
                    this.add_one(id, a, bits);
                },
            );
        }
        self.len += items.len();
    }

    fn tombstone(&mut self, id: u32) {
        // Removing an absent key is not an error worth surfacing: the id is not returned either way.
        let _ = self.index.remove(u64::from(id));
    }

    fn set_beam(&mut self, ef: usize) {
        self.params.expansion_search = ef;
        self.index.change_expansion_search(ef);
    }

    fn search(&self, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        if self.len == 0 || k == 0 {
            return Vec::new();
        }
        let Some((qa, qn)) = self.query(q) else {
            return Vec::new();
        };
        self.results(self.search_augmented(&qa, k, None), qn)
    }

    fn search_filtered(&self, q: &[f32], k: usize, keep: &(dyn Fn(u32) -> bool + Sync)) -> Vec<(u32, f32)> {
        if self.len == 0 || k == 0 {
            return Vec::new();
        }
        let Some((qa, qn)) = self.query(q) else {
            return Vec::new();
        };
        self.results(self.search_augmented(&qa, k, Some(keep)), qn)
    }

    fn len(&self) -> usize {
        self.len
    }

    fn is_exact(&self) -> bool {
        false
    }

    /// f16 storage: the augmented vector rounded to f16 (what USearch holds); other storage:
    /// `v` (i8 quantisation happens inside USearch and is not reproduced here).
    fn stored_form(&self, v: &[f32], out: &mut Vec<f32>) {
        out.clear();
        if self.params.storage != Storage::F16 {
            out.extend_from_slice(v);
            return;
        }
        self.augment(v, out);
        for x in out.iter_mut() {
            *x = f16::from_f32(*x).to_f32();
        }
    }

    fn cover(&self, v: &[f32]) {
        if self.params.storage == Storage::F16 {
            let mut a = Vec::with_capacity(self.dim + 1);
            self.augment(v, &mut a);
            self.round_and_count(&a, &mut Vec::new());
        }
    }

    fn similarity_tolerance(&self) -> f32 {
        match self.params.storage {
            // Both operands rounded to f16 (relative 2⁻¹¹ each) on unit vectors: ≤ 2·2⁻¹¹ ≈ 9.8e-4,
            // doubled for the accumulation; times |q| ≤ 1.
            Storage::F16 => 2e-3,
            Storage::F32 => 1e-5,
            // Each side within asin(√D/127) of its true direction, so the angle between them
            // is off by at most twice that, and the cosine (1-Lipschitz in the angle) too;
            // 10⁻³ more for USearch's own f32 accumulation.
            Storage::I8 => {
                let d = (self.dim + 1) as f64;
                (2.0 * (d.sqrt() / 127.0).min(1.0).asin() + 1e-3) as f32
            }
        }
    }

    /// f16 storage: the Cauchy–Schwarz bound of the module doc for this query, never above
    /// [`Self::similarity_tolerance`]; other storage: that constant.
    fn query_tolerance(&self, q: &[f32]) -> f32 {
        let worst = self.similarity_tolerance();
        if self.params.storage != Storage::F16 || self.len == 0 {
            return worst;
        }
        let Some((qa, qn)) = self.query(q) else {
            return 0.0;
        };
        let mut bits = Vec::with_capacity(qa.len());
        let (q_err, q16_norm) = to_f16(&qa, &mut bits);
        let qa_norm = qa.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt();
        let (a_err, a16_norm) = (f64::from(self.f16_error.get()), f64::from(self.f16_norm.get()));
        // f32 accumulation of `n` products (γₙ = n·u / (1 − n·u), u = 2⁻²⁴), then USearch's
        // `1 − ip` and the cast of the rescaled similarity back to f32 (2⁻²⁴ each).
        let u = f64::powi(2.0, -24);
        let n = qa.len() as f64;
        let gamma = n * u / (1.0 - n * u);
        let ip = qa_norm * a_err + q_err * a16_norm + gamma * q16_norm * a16_norm + u;
        let tol = qn / (UNIT * UNIT) * ip + u * qn;
        // 1 % over, for the rounding of this sum itself.
        ((tol * 1.01) as f32).min(worst)
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(self.memory_usage())
    }

    /// USearch's serialised length: the vectors, the graph and the header, without the
    /// arenas' unused tails, the reserved capacity and the thread contexts that
    /// `memory_usage` counts.
    fn stored_bytes(&self) -> Option<usize> {
        Some(self.index.serialized_length())
    }
}
