//! Online contrastive training of the encoders (S4 Plane 1: "associations that share high IF
//! and co-occur in temporal buffer windows are pulled together in embedding space;
//! associations that have consistently led to different outcomes are pushed apart").
//!
//! # The objective
//!
//! InfoNCE over query–association pairs. Each step samples a batch of associations `i`; the
//! *query* of row `i` is the query encoder of `i`'s own anchor state and prime drive (the
//! prime drive dropped, "undirected", with probability [`TrainConfig::undirected`]) — the
//! query the agent would issue in that state. Its *positive* is, with probability
//! [`TrainConfig::self_positive`], association `i` itself (a query made in the state an
//! association was stored in must find it: self-reachability), and otherwise a temporal
//! partner: an association stored within [`TrainConfig::window`] ids and
//! [`TrainConfig::window_cycles`] cycles of `i` (the temporal buffer's window, S0 §6.1), with
//! both IFs at least [`TrainConfig::high_impact`]. When `i` has no such partner the positive is
//! `i` itself. Its explicit *negative* is an association of the opposite outcome: the sign of
//! its stored AS differs from `i`'s (same prime drive when one is found in a few tries). The
//! logits are every query against every positive and negative of the batch (`B × 2B`) over a
//! temperature, so the other rows' positives and negatives are negatives too; the loss is the
//! cross-entropy of the diagonal. AdamW.
//!
//! All sampling is from [`TrainConfig::seed`], so training is deterministic for a seed, a
//! corpus and a starting encoder (candle's CPU matmul does not depend on thread timing).

use candle_core::Tensor;
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{AssociationEncoder, AssociationInput, ModelError, shape_err};

/// An owned copy of the association columns the training and the re-embedding need.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Corpus {
    width: usize,
    emotion_width: usize,
    anchors: Vec<f32>,
    actions: Vec<u8>,
    emotions: Vec<f32>,
    autonomic: Vec<f32>,
    impact: Vec<f32>,
    prime_drives: Vec<u8>,
    created: Vec<u64>,
}

impl Corpus {
    /// An empty corpus of anchors of width `width` and emotion vectors of width `emotion_width`.
    pub fn new(width: usize, emotion_width: usize) -> Self {
        Self {
            width,
            emotion_width,
            ..Self::default()
        }
    }

    /// Append one association (its anchor state, action id, emotion vector, AS, current IF,
    /// prime drive and creation cycle). Panics on a wrong width (a caller bug).
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        anchor: &[f32],
        action: u8,
        emotions: &[f32],
        autonomic: f32,
        impact: f32,
        prime_drive: u8,
        created: u64,
    ) {
        assert_eq!(anchor.len(), self.width, "anchor width");
        assert_eq!(emotions.len(), self.emotion_width, "emotion width");
        self.anchors.extend_from_slice(anchor);
        self.actions.push(action);
        self.emotions.extend_from_slice(emotions);
        self.autonomic.push(autonomic);
        self.impact.push(impact);
        self.prime_drives.push(prime_drive);
        self.created.push(created);
    }

    /// Append every row of `other` (same widths).
    pub fn extend(&mut self, other: &Corpus) {
        assert_eq!(
            (other.width, other.emotion_width),
            (self.width, self.emotion_width),
            "widths"
        );
        self.anchors.extend_from_slice(&other.anchors);
        self.actions.extend_from_slice(&other.actions);
        self.emotions.extend_from_slice(&other.emotions);
        self.autonomic.extend_from_slice(&other.autonomic);
        self.impact.extend_from_slice(&other.impact);
        self.prime_drives.extend_from_slice(&other.prime_drives);
        self.created.extend_from_slice(&other.created);
    }

    /// Replace the IF column (IFs change every cycle; the rest never does).
    pub fn set_impacts(&mut self, impact: &[f32]) -> Result<(), ModelError> {
        if impact.len() != self.len() {
            return Err(shape_err("impact column", self.len(), impact.len()));
        }
        self.impact.clear();
        self.impact.extend_from_slice(impact);
        Ok(())
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Anchor width.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Emotion-vector width.
    pub fn emotion_width(&self) -> usize {
        self.emotion_width
    }

    /// Every anchor, row-major.
    pub fn anchors(&self) -> &[f32] {
        &self.anchors
    }

    /// Row `j`'s anchor.
    pub fn anchor(&self, j: usize) -> &[f32] {
        &self.anchors[j * self.width..(j + 1) * self.width]
    }

    /// Action ids.
    pub fn actions(&self) -> &[u8] {
        &self.actions
    }

    /// Every emotion vector, row-major.
    pub fn emotions(&self) -> &[f32] {
        &self.emotions
    }

    /// AS per row.
    pub fn autonomic(&self) -> &[f32] {
        &self.autonomic
    }

    /// IF per row (as of the copy).
    pub fn impacts(&self) -> &[f32] {
        &self.impact
    }

    /// Prime drive per row.
    pub fn prime_drives(&self) -> &[u8] {
        &self.prime_drives
    }

    /// Creation cycle per row.
    pub fn created(&self) -> &[u64] {
        &self.created
    }

    /// Row `j` as f_enc input.
    pub fn input(&self, j: usize) -> AssociationInput<'_> {
        AssociationInput {
            anchor: self.anchor(j),
            action: self.actions[j],
            emotions: &self.emotions[j * self.emotion_width..(j + 1) * self.emotion_width],
            autonomic: self.autonomic[j],
        }
    }

    /// A temporal partner of `i` (see the module doc), drawn with `rng`.
    fn temporal_partner(&self, i: usize, c: &TrainConfig, rng: &mut ChaCha8Rng) -> Option<usize> {
        if self.impact[i] < c.high_impact {
            return None;
        }
        let lo = i.saturating_sub(c.window);
        let hi = (i + c.window + 1).min(self.len());
        let ok = |j: usize| {
            j != i && self.impact[j] >= c.high_impact && self.created[i].abs_diff(self.created[j]) <= c.window_cycles
        };
        let n = (lo..hi).filter(|&j| ok(j)).count();
        if n == 0 {
            return None;
        }
        let pick = rng.random_range(0..n);
        (lo..hi).filter(|&j| ok(j)).nth(pick)
    }

    /// An association of the other outcome (opposite sign of AS), same prime drive if one is
    /// found in a few tries; else any other row.
    fn other_outcome(&self, i: usize, rng: &mut ChaCha8Rng) -> usize {
        let sign = self.autonomic[i] >= 0.0;
        let mut fallback = None;
        for _ in 0..16 {
            let j = rng.random_range(0..self.len());
            if j == i || (self.autonomic[j] >= 0.0) == sign {
                continue;
            }
            if self.prime_drives[j] == self.prime_drives[i] {
                return j;
            }
            fallback.get_or_insert(j);
        }
        fallback.unwrap_or_else(|| (i + 1 + rng.random_range(0..self.len().max(2) - 1)) % self.len())
    }
}

/// Contrastive training parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainConfig {
    /// Optimiser steps per training round.
    pub steps: usize,
    /// Rows per step (B; the logits are B × 2B).
    pub batch: usize,
    /// AdamW learning rate.
    pub learning_rate: f64,
    /// Softmax temperature τ.
    pub temperature: f64,
    /// Temporal window, in ids either side (associations are stored in cycle order).
    pub window: usize,
    /// Temporal window, in cycles.
    pub window_cycles: u64,
    /// "High IF": both members of a temporal positive pair have at least this IF.
    pub high_impact: f32,
    /// Probability that a row's positive is the association itself.
    pub self_positive: f64,
    /// Probability that a row's query is undirected (no prime drive).
    pub undirected: f64,
    /// Seed of the sampling.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            steps: 150,
            batch: 256,
            learning_rate: 3e-3,
            temperature: 0.1,
            window: 4,
            window_cycles: 5,
            high_impact: 0.5,
            self_positive: 0.5,
            undirected: 0.25,
            seed: 0,
        }
    }
}

/// What a training round did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainReport {
    /// Steps run.
    pub steps: usize,
    /// Mean loss over the first tenth of the steps.
    pub first_loss: f32,
    /// Mean loss over the last tenth of the steps.
    pub last_loss: f32,
    /// Mean cosine between query and temporal positive over a fixed evaluation sample, before.
    pub positive_before: f32,
    /// … after.
    pub positive_after: f32,
    /// Mean cosine between query and other-outcome negative over the same sample, before.
    pub negative_before: f32,
    /// … after.
    pub negative_after: f32,
    /// Rows of the evaluation sample that had a temporal partner.
    pub temporal_pairs: usize,
}

/// One batch of (query, positive, negative) row indices.
struct Batch {
    rows: Vec<usize>,
    drives: Vec<Option<u8>>,
    pos: Vec<usize>,
    neg: Vec<usize>,
}

fn sample(corpus: &Corpus, c: &TrainConfig, n: usize, rng: &mut ChaCha8Rng, temporal_only: bool) -> Batch {
    let mut b = Batch {
        rows: Vec::with_capacity(n),
        drives: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        neg: Vec::with_capacity(n),
    };
    let mut tries = 0;
    while b.rows.len() < n && tries < 50 * n {
        tries += 1;
        let i = rng.random_range(0..corpus.len());
        let partner = if !temporal_only && rng.random_bool(c.self_positive.clamp(0.0, 1.0)) {
            Some(i)
        } else {
            corpus.temporal_partner(i, c, rng)
        };
        let p = match partner {
            Some(p) => p,
            None if temporal_only => continue,
            None => i,
        };
        b.rows.push(i);
        b.drives
            .push((!rng.random_bool(c.undirected.clamp(0.0, 1.0))).then_some(corpus.prime_drives[i]));
        b.pos.push(p);
        b.neg.push(corpus.other_outcome(i, rng));
    }
    b
}

impl AssociationEncoder {
    fn association_tensors(&self, corpus: &Corpus, rows: &[usize]) -> Result<Tensor, ModelError> {
        let (w, e, dev) = (corpus.width(), corpus.emotion_width(), self.device());
        let n = rows.len();
        let mut anchors = Vec::with_capacity(n * w);
        let mut emotions = Vec::with_capacity(n * e);
        let mut acts = Vec::with_capacity(n);
        let mut autonomic = Vec::with_capacity(n);
        for &j in rows {
            let a = corpus.input(j);
            anchors.extend_from_slice(a.anchor);
            emotions.extend_from_slice(a.emotions);
            acts.push(self.action_token(a.action)?);
            autonomic.push(a.autonomic);
        }
        self.forward_associations(
            &Tensor::from_vec(anchors, (n, w), dev)?,
            &Tensor::from_vec(acts, n, dev)?,
            &Tensor::from_vec(emotions, (n, e), dev)?,
            &Tensor::from_vec(autonomic, (n, 1), dev)?,
        )
    }

    fn query_tensors(&self, corpus: &Corpus, rows: &[usize], drives: &[Option<u8>]) -> Result<Tensor, ModelError> {
        let (w, dev) = (corpus.width(), self.device());
        let n = rows.len();
        let mut anchors = Vec::with_capacity(n * w);
        let mut tokens = Vec::with_capacity(n);
        for (&j, &d) in rows.iter().zip(drives) {
            anchors.extend_from_slice(corpus.anchor(j));
            tokens.push(self.drive_token(d)?);
        }
        self.forward_queries(
            &Tensor::from_vec(anchors, (n, w), dev)?,
            &Tensor::from_vec(tokens, n, dev)?,
        )
    }

    /// Mean query–positive and query–negative cosines over `b`.
    fn pair_similarity(&self, corpus: &Corpus, b: &Batch) -> Result<(f32, f32), ModelError> {
        if b.rows.is_empty() {
            return Ok((0.0, 0.0));
        }
        let q = self.query_tensors(corpus, &b.rows, &b.drives)?;
        let p = self.association_tensors(corpus, &b.pos)?;
        let n = self.association_tensors(corpus, &b.neg)?;
        let sp = (&q * &p)?.sum(1)?.mean_all()?.to_scalar::<f32>()?;
        let sn = (&q * &n)?.sum(1)?.mean_all()?.to_scalar::<f32>()?;
        Ok((sp, sn))
    }

    /// One training round over `corpus` (see the module doc), continuing from the current
    /// weights.
    pub fn train(&mut self, corpus: &Corpus, c: &TrainConfig) -> Result<TrainReport, ModelError> {
        self.check_corpus(corpus)?;
        if corpus.len() < 2 {
            return Err(shape_err("training corpus", "at least 2 associations", corpus.len()));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(c.seed);
        let eval = sample(corpus, c, 512.min(corpus.len()), &mut rng, true);
        let (positive_before, negative_before) = self.pair_similarity(corpus, &eval)?;
        let params = ParamsAdamW {
            lr: c.learning_rate,
            weight_decay: 1e-4,
            ..ParamsAdamW::default()
        };
        let mut opt = AdamW::new(self.vars().to_vec(), params)?;
        let dev = self.device().clone();
        let mut losses = Vec::with_capacity(c.steps);
        for _ in 0..c.steps {
            let b = sample(corpus, c, c.batch.max(2), &mut rng, false);
            let n = b.rows.len();
            let q = self.query_tensors(corpus, &b.rows, &b.drives)?;
            let keys: Vec<usize> = b.pos.iter().chain(&b.neg).copied().collect();
            let k = self.association_tensors(corpus, &keys)?;
            let logits = q.matmul(&k.t()?)?.affine(1.0 / c.temperature, 0.0)?;
            let labels = Tensor::from_vec((0..n as u32).collect::<Vec<u32>>(), n, &dev)?;
            let loss = candle_nn::loss::cross_entropy(&logits, &labels)?;
            opt.backward_step(&loss)?;
            losses.push(loss.to_scalar::<f32>()?);
        }
        let (positive_after, negative_after) = self.pair_similarity(corpus, &eval)?;
        let tenth = (losses.len() / 10).max(1);
        let mean = |v: &[f32]| {
            if v.is_empty() {
                f32::NAN
            } else {
                v.iter().sum::<f32>() / v.len() as f32
            }
        };
        Ok(TrainReport {
            steps: c.steps,
            first_loss: mean(&losses[..tenth.min(losses.len())]),
            last_loss: mean(&losses[losses.len().saturating_sub(tenth)..]),
            positive_before,
            positive_after,
            negative_before,
            negative_after,
            temporal_pairs: eval.rows.len(),
        })
    }
}
