//! Plane 2, the Neural Gut-Feel Aggregator (NGA): GF(t) as one IF-weighted attention pass over
//! the key matrix of every association (S4 Eq. H2.4), replacing the serial S-match sum.
//!
//! # The form, and its exact relation to the serial sum
//!
//! The serial gut feel ([`xmmm_core::seams::SerialScan`], S3.3 normalised, spec-notes §5) is
//!
//! ```text
//! GF_serial = Σ_{j: c_j ≥ s} IF_j · (IF_j · AS_j)  /  Σ_{j: c_j ≥ s} IF_j
//! ```
//!
//! where `c_j = cos(S(t), S_j)` is the sensory similarity and `s` the S-match threshold. H2.4
//! writes GF as attention with query `e_S(t)`, keys `E_A` and values `W^IF · D^AS`. Read as
//! attention, the serial sum *is* already an attention: a weighted mean of the values
//! `v_j = IF_j · AS_j` with weights `w_j = IF_j · 1[c_j ≥ s]`. The NGA keeps exactly that
//! structure and only replaces the indicator by a gate `g` of the similarity:
//!
//! ```text
//! GF_nga = Σ_j w_j · IF_j·AS_j  /  (ε + Σ_j w_j),     w_j = IF_j · g(c_j)
//! ```
//!
//! which is `softmax_j(ln IF_j + ln g(c_j))` attention over the values `IF_j·AS_j`, with one
//! extra "sink" slot of weight `ε` and value 0 (so that a query matching nothing gives GF ≈ 0,
//! as the serial sum's empty match does, instead of the mean of a vanishing tail). The gates
//! ([`Gate`]):
//!
//! - [`Gate::Threshold`]: `g = 1[c ≥ s]`, ε = 0. The serial sum itself, evaluated on f16 keys:
//!   it differs from the serial value only where f16 rounding of a key (relative 2⁻¹¹) moves
//!   a similarity across `s`.
//! - [`Gate::Sigmoid`] (the default): `g = σ(β·(c − s))`, a soft threshold of width ≈ 4.6/β
//!   (1 %–99 %) around `s`. As β → ∞ and ε → 0 it tends to the serial sum; at finite β
//!   associations just below `s` get a little weight and those just above a little less. It is
//!   the differentiable form (what a trained query encoder would be trained through).
//! - [`Gate::Softmax`]: the literal scaled-dot-product softmax of H2.4,
//!   `w_j = IF_j · exp(c_j / T)`. It does *not* approximate the S-match: as T → 0 it keeps
//!   only the most similar association(s), not every match; it is here to measure that
//!   (docs/planes.md). Its kernel carries an online-softmax running maximum.
//!
//! # The kernel
//!
//! Keys are the sensory part of each anchor (`√λ_S·Ŝ_j`, what the untrained encoder gives; a
//! trained sensory encoder would supply these instead), stored as f16 in column-major order,
//! appended as the database grows (anchors never change once stored). One pass streams, block
//! by block (`BLOCK` rows, so the block's scratch stays in L1), only the columns of the
//! query's non-zero channels, converting f16 → f32 with the `half` slice conversions (SIMD)
//! and accumulating every query's dot products with vectorised axpy loops; then each block's
//! gate, and for the rows the gate lets through (a soft gate's weights below e⁻²⁰ are dropped)
//! the current IF (lazy decay, read from the database's raw arrays) and the weighted sums. A
//! batch of queries shares each converted key block. Rows are split into fixed chunks run as
//! rayon tasks; the chunk partials are merged in order, so the result does not depend on the
//! number of threads. Nothing here writes to the database.

use half::f16;
use half::slice::HalfFloatSliceExt;
use rayon::prelude::*;
use xmmm_core::association::AssociationDb;
use xmmm_core::seams::{AssociationView, GutFeel, gut_feel_from_sums};

/// How the attention weight depends on the sensory similarity (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gate {
    /// The hard S-match `1[c ≥ s]`: the serial sum on f16 keys.
    Threshold,
    /// A soft threshold `σ(β·(c − s))` plus a sink of weight `sink`.
    Sigmoid {
        /// β, per unit of cosine similarity.
        sharpness: f32,
        /// ε, in units of IF.
        sink: f32,
    },
    /// The literal softmax `exp(c / T)` of H2.4 (IF-weighted), plus a sink of weight `sink`
    /// (relative to the largest weight).
    Softmax {
        /// T, in units of cosine similarity.
        temperature: f32,
        /// ε.
        sink: f32,
    },
}

impl Default for Gate {
    fn default() -> Self {
        Gate::Sigmoid {
            sharpness: 500.0,
            sink: 1e-4,
        }
    }
}

/// NGA parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NgaConfig {
    /// The attention gate.
    pub gate: Gate,
    /// Rows per rayon task (rounded up to a whole number of blocks).
    pub chunk_rows: usize,
    /// Below this many rows the pass runs on the calling thread (same result).
    pub parallel_min_rows: usize,
}

impl Default for NgaConfig {
    fn default() -> Self {
        Self {
            gate: Gate::default(),
            chunk_rows: 1 << 15,
            parallel_min_rows: 1 << 16,
        }
    }
}

/// Gate logits below this (a weight below e⁻²⁰ ≈ 2·10⁻⁹ of the largest possible) are
/// dropped: the soft gates get compact support, so the far tail costs no IF read.
pub(crate) const CUTOFF: f32 = -20.0;

/// Rows per block: the block's f32 scratch (a few queries × `BLOCK`) stays in L1.
const BLOCK: usize = 512;

/// The Neural Gut-Feel Aggregator.
#[derive(Debug, Clone, Default)]
pub struct Nga {
    config: NgaConfig,
    /// One f16 column per sensory channel (`√λ_S·Ŝ_j`), append-only.
    columns: Vec<Vec<f16>>,
    /// The first row as stored (to detect a different database of the same shape).
    first: Vec<f32>,
}

/// One chunk's sums: weighted values, weights, and the running maximum logit (softmax only;
/// 0 for the other gates). Accumulated in f64 across blocks.
#[derive(Debug, Clone, Copy)]
struct Partial {
    acc: f64,
    weight: f64,
    max: f32,
}

impl Partial {
    const EMPTY: Partial = Partial {
        acc: 0.0,
        weight: 0.0,
        max: f32::NEG_INFINITY,
    };

    /// Merge `o` into `self` (rescaling to the larger maximum: online softmax).
    fn merge(&mut self, o: Partial) {
        if o.max > self.max {
            let r = if self.max == f32::NEG_INFINITY {
                0.0
            } else {
                f64::from(fast_exp(self.max - o.max))
            };
            self.acc = self.acc * r + o.acc;
            self.weight = self.weight * r + o.weight;
            self.max = o.max;
        } else if o.max > f32::NEG_INFINITY {
            let r = f64::from(fast_exp(o.max - self.max));
            self.acc += o.acc * r;
            self.weight += o.weight * r;
        }
    }
}

/// e^x in f32, written so the compiler vectorises it (no libm call): x = k·ln 2 + r with
/// k = round(x·log₂e) (Cody–Waite split of ln 2, so r is exact to f32 rounding), e^r by a
/// degree-6 polynomial on |r| ≤ ln2/2, and 2^k built in the exponent bits (relative error
/// < 10⁻⁶). Below −87 it returns 0, above 88 infinity.
#[inline(always)]
pub fn fast_exp(x: f32) -> f32 {
    let xc = x.clamp(-87.0, 88.0);
    let k = (xc * std::f32::consts::LOG2_E + 0.5).floor();
    let r = xc - k * 0.693_359_4 + k * 2.121_944_4e-4;
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let scale = f32::from_bits((((k as i32) + 127) as u32) << 23);
    if x < -87.0 {
        0.0
    } else if x > 88.0 {
        f32::INFINITY
    } else {
        p * scale
    }
}

impl Nga {
    /// An NGA with `config`.
    pub fn new(config: NgaConfig) -> Self {
        Self {
            config,
            ..Self::default()
        }
    }

    /// The configuration.
    pub fn config(&self) -> &NgaConfig {
        &self.config
    }

    /// Rows held (synced from the database).
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes of key storage.
    pub fn key_bytes(&self) -> usize {
        self.columns.iter().map(|c| c.len() * 2).sum()
    }

    /// Bring the key matrix up to date with the database (append-only; a database of another
    /// width, a shorter one, or one whose first anchor differs is re-keyed from scratch).
    pub fn sync(&mut self, db: &AssociationDb) {
        let (w, ws) = (db.width(), db.sensory_width());
        let have = self.len();
        let stale = self.columns.len() != ws
            || have > db.len()
            || (have > 0 && self.first[..] != db.anchors()[..ws])
            || (have > 0 && !self.row_matches(db, have - 1));
        if stale {
            self.columns = vec![Vec::new(); ws];
            self.first.clear();
        }
        let have = self.len();
        if have == db.len() {
            return;
        }
        if have == 0 && !db.is_empty() {
            self.first.clear();
            self.first.extend_from_slice(&db.anchors()[..ws]);
        }
        for col in &mut self.columns {
            col.reserve(db.len() - have);
        }
        for row in db.anchors()[have * w..].chunks_exact(w) {
            for (col, &x) in self.columns.iter_mut().zip(&row[..ws]) {
                col.push(f16::from_f32(x));
            }
        }
    }

    fn row_matches(&self, db: &AssociationDb, j: usize) -> bool {
        let w = db.width();
        self.columns
            .iter()
            .zip(&db.anchors()[j * w..])
            .all(|(c, &x)| c[j] == f16::from_f32(x))
    }

    /// GF for each of `queries` (sensory parts `√λ_S·Ŝ`) in one pass over the keys: the batched
    /// form of [`GutFeel::gut_feel`]. Syncs first.
    pub fn gut_feel_batch(&mut self, view: &AssociationView<'_>, queries: &[&[f32]], threshold: f32) -> Vec<f32> {
        let db = view.db();
        self.sync(db);
        let n = db.len();
        if n == 0 || queries.is_empty() {
            return vec![0.0; queries.len()];
        }
        let lambda = db.sensory_weight().max(1e-12);
        let ws = db.sensory_width();
        // The union of the queries' active channels, each with every query's weight on it.
        let mut active: Vec<(usize, Vec<f32>)> = Vec::new();
        for k in 0..ws {
            let qs: Vec<f32> = queries.iter().map(|q| q.get(k).copied().unwrap_or(0.0)).collect();
            if qs.iter().any(|&v| v != 0.0) {
                active.push((k, qs));
            }
        }
        let chunk = self.config.chunk_rows.max(BLOCK).div_ceil(BLOCK) * BLOCK;
        let pass = Pass {
            columns: &self.columns,
            active: &active,
            view,
            gate: self.config.gate,
            cut: threshold * lambda,
            inv_lambda: 1.0 / lambda,
            threshold,
            nq: queries.len(),
        };
        let chunks = n.div_ceil(chunk);
        let partials: Vec<Vec<Partial>> = if n >= self.config.parallel_min_rows && chunks > 1 {
            (0..chunks)
                .into_par_iter()
                .map(|c| pass.run(c * chunk, ((c + 1) * chunk).min(n)))
                .collect()
        } else {
            (0..chunks)
                .map(|c| pass.run(c * chunk, ((c + 1) * chunk).min(n)))
                .collect()
        };
        let mut total = vec![Partial::EMPTY; queries.len()];
        for p in &partials {
            for (t, &x) in total.iter_mut().zip(p) {
                t.merge(x);
            }
        }
        total
            .iter()
            .map(|t| {
                let sink = match self.config.gate {
                    Gate::Threshold => 0.0,
                    Gate::Sigmoid { sink, .. } => f64::from(sink),
                    // The sink is relative to the largest weight (max logit rescaled to 0).
                    Gate::Softmax { sink, .. } => f64::from(sink),
                };
                let weight = t.weight + if t.weight > 0.0 { sink } else { 0.0 };
                gut_feel_from_sums(t.acc as f32, weight as f32)
            })
            .collect()
    }
}

/// One pass's shared inputs.
struct Pass<'a> {
    columns: &'a [Vec<f16>],
    active: &'a [(usize, Vec<f32>)],
    view: &'a AssociationView<'a>,
    gate: Gate,
    /// `s · λ_S`: the threshold on the raw sensory inner product.
    cut: f32,
    inv_lambda: f32,
    threshold: f32,
    nq: usize,
}

impl Pass<'_> {
    /// Rows `start..end` (a whole number of blocks, or the tail).
    fn run(&self, start: usize, end: usize) -> Vec<Partial> {
        let nq = self.nq;
        let db = self.view.db();
        let (impact, written, modifiable) = db.impact_raw();
        let autonomic = db.autonomic_raw();
        let decay = self.view.decay();
        let period = self.view.period();
        let mut out = vec![Partial::EMPTY; nq];
        let mut keys = vec![0.0f32; BLOCK];
        let mut dots = vec![0.0f32; nq * BLOCK];
        let mut b0 = start;
        while b0 < end {
            let b1 = (b0 + BLOCK).min(end);
            let m = b1 - b0;
            dots[..nq * BLOCK].fill(0.0);
            for (k, qs) in self.active {
                let keys = &mut keys[..m];
                self.columns[*k][b0..b1].convert_to_f32_slice(keys);
                for (qi, &q) in qs.iter().enumerate() {
                    if q == 0.0 {
                        continue;
                    }
                    let d = &mut dots[qi * BLOCK..qi * BLOCK + m];
                    for (s, &x) in d.iter_mut().zip(keys.iter()) {
                        *s += q * x;
                    }
                }
            }
            // Current IF (S0 Eq. 15, lazily, as `AssociationView::impact`) and the value IF·AS,
            // read only for rows the gate lets through (most rows match nothing).
            let iv = |j: usize| {
                let fj = if modifiable[j] {
                    impact[j] * decay.factor(period.saturating_sub(written[j]))
                } else {
                    impact[j]
                };
                (fj, fj * autonomic[j])
            };
            for (qi, o) in out.iter_mut().enumerate() {
                let d = &dots[qi * BLOCK..qi * BLOCK + m];
                let (acc, weight) = match self.gate {
                    Gate::Threshold => {
                        let cut = self.cut;
                        let (mut a, mut w) = (0.0f32, 0.0f32);
                        for (i, &c) in d.iter().enumerate() {
                            if c >= cut {
                                let (f, v) = iv(b0 + i);
                                a += f * v;
                                w += f;
                            }
                        }
                        (a, w)
                    }
                    Gate::Sigmoid { sharpness, .. } => {
                        let (beta, il, s) = (sharpness, self.inv_lambda, self.threshold);
                        let (mut a, mut w) = (0.0f32, 0.0f32);
                        for (i, &c) in d.iter().enumerate() {
                            let x = beta * (c * il - s);
                            if x > CUTOFF {
                                let g = 1.0 / (1.0 + fast_exp(-x));
                                let (f, v) = iv(b0 + i);
                                a += g * f * v;
                                w += g * f;
                            }
                        }
                        (a, w)
                    }
                    Gate::Softmax { temperature, .. } => {
                        let scale = self.inv_lambda / temperature.max(1e-6);
                        let bmax = d.iter().fold(f32::NEG_INFINITY, |a, &x| a.max(x * scale));
                        let (mut a, mut w) = (0.0f32, 0.0f32);
                        for (i, &c) in d.iter().enumerate() {
                            let x = c * scale - bmax;
                            if x > CUTOFF {
                                let g = fast_exp(x);
                                let (f, v) = iv(b0 + i);
                                a += g * f * v;
                                w += g * f;
                            }
                        }
                        o.merge(Partial {
                            acc: f64::from(a),
                            weight: f64::from(w),
                            max: bmax,
                        });
                        continue;
                    }
                };
                o.max = 0.0;
                o.acc += f64::from(acc);
                o.weight += f64::from(weight);
            }
            b0 = b1;
        }
        out
    }
}

impl GutFeel for Nga {
    fn gut_feel(&mut self, view: &AssociationView<'_>, sensory_query: &[f32], threshold: f32) -> f32 {
        self.gut_feel_batch(view, &[sensory_query], threshold)[0]
    }

    fn name(&self) -> &'static str {
        "nga"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{Synth, SynthSpec};
    use xmmm_core::Params;
    use xmmm_core::association::DecayTable;
    use xmmm_core::seams::SerialScan;

    #[test]
    fn fast_exp_is_accurate() {
        for i in -8700..880 {
            let x = i as f32 / 10.0;
            let (a, b) = (fast_exp(x), x.exp());
            assert!((a - b).abs() <= 1e-6 * b + 1e-37, "exp({x}) = {a}, want {b}");
        }
        assert_eq!(fast_exp(-200.0), 0.0);
    }

    /// The threshold gate is the serial sum on f16 keys; the sigmoid gate is close to it; the
    /// batched form equals the one-query form; 1 and many chunks give the same result.
    #[test]
    fn gates_against_the_serial_sum() {
        let mut synth = Synth::new(SynthSpec::default(), 4);
        let mut db = synth.empty_db();
        synth.fill(&mut db, 20_000);
        let decay = DecayTable::new(&Params::default());
        let view = AssociationView::new(&db, &decay, 3, 300);
        let ws = db.sensory_width();
        let queries: Vec<Vec<f32>> = (0..20).map(|_| synth.anchor(&db)[..ws].to_vec()).collect();
        let refs: Vec<&[f32]> = queries.iter().map(Vec::as_slice).collect();
        let mut serial = SerialScan::new();
        let want: Vec<f32> = refs.iter().map(|q| serial.gut_feel(&view, q, 0.6)).collect();
        let mut hard = Nga::new(NgaConfig {
            gate: Gate::Threshold,
            chunk_rows: 2048,
            parallel_min_rows: 0,
        });
        let got = hard.gut_feel_batch(&view, &refs, 0.6);
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!((g - w).abs() < 2e-2, "query {i}: threshold gate {g} vs serial {w}");
        }
        let one: Vec<f32> = refs.iter().map(|q| hard.gut_feel(&view, q, 0.6)).collect();
        let mut seq = Nga::new(NgaConfig {
            gate: Gate::Threshold,
            chunk_rows: 1 << 20,
            parallel_min_rows: usize::MAX,
        });
        let got_seq = seq.gut_feel_batch(&view, &refs, 0.6);
        for i in 0..refs.len() {
            assert!((one[i] - got[i]).abs() < 1e-6, "batch vs single");
            assert!((got_seq[i] - got[i]).abs() < 1e-5, "chunking");
        }
        let mut soft = Nga::new(NgaConfig::default());
        let got = soft.gut_feel_batch(&view, &refs, 0.6);
        let err = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0f32, f32::max);
        assert!(err < 0.1, "sigmoid gate max error {err}");
    }

    /// A query that matches nothing gives 0 with every gate (the sink), as the serial sum.
    #[test]
    fn no_match_gives_zero() {
        let mut synth = Synth::new(SynthSpec::default(), 5);
        let mut db = synth.empty_db();
        synth.fill(&mut db, 3000);
        let decay = DecayTable::new(&Params::default());
        let view = AssociationView::new(&db, &decay, 0, 0);
        let q = vec![0.0f32; db.sensory_width()];
        for gate in [Gate::Threshold, Gate::default()] {
            let mut nga = Nga::new(NgaConfig {
                gate,
                ..NgaConfig::default()
            });
            assert_eq!(nga.gut_feel(&view, &q, 0.6), 0.0, "{gate:?}");
        }
    }
}
