//! The NAI with a trained encoder (S4 Plane 1, H2.1–H2.2, Step 1): candidate generation in a
//! learned embedding space, contrastive training and re-indexing on a background thread,
//! and an atomic swap, so the loop never waits for either.
//!
//! # Segments and the swap
//!
//! The NAI mirrors the columns the encoder needs ([`xmmm_models::Corpus`], in shared chunks, so
//! a training round gets its copy without the loop copying the database). Every
//! [`TrainedConfig::retrain_every`] new associations (default 1000) it starts a *round* on a
//! background `std::thread`: train the encoder (warm start from the last round, seed
//! `seed + round`), re-embed every association covered by the round, build a fresh index
//! (one part per prime drive) and send it back. The loop keeps answering from the current
//! snapshot; associations stored since the current snapshot's round started live in a small
//! mutable segment searched exactly, in anchor space. When a round's result arrives
//! (polled without blocking at the start of each query), it replaces the snapshot in one move
//! and the segment drops the ids the new snapshot covers. A query never sees a half-built index.
//! Before the first round completes everything is in the exact segment.
//!
//! With [`TrainedConfig::synchronous`] the loop waits for each round (reproducible runs and
//! tests); otherwise when a swap happens depends on thread timing, and so, uncertified, may a
//! candidate set.
//!
//! # What is certified, and what is not
//!
//! A learned inner product is not the core's similarity, so the certificate of [`crate::Nai`]
//! (an unseen association's exact similarity is at most the last similarity the index
//! returned) does not carry over. Precisely:
//!
//! - **Pure learned codes** ([`TrainedConfig::mix`] `= None`, the default): the index holds
//!   `e_j = f_enc(…)` and is searched with the query encoder's `q`. Candidates are re-scored
//!   exactly by the core, as always, but nothing bounds the exact score of an association the
//!   index did not return, so such a result is reported **uncertified** (never widened, never
//!   falling back). A result is certified only when every part searched was exhausted (the
//!   index returned all of it) or no learned part exists yet (the exact segment covers
//!   everything). `nearest` (store-or-update) uses the exact scan in this mode, so the
//!   database the core builds is the serial one.
//! - **Mixed codes** (`mix = Some(m)`): the index holds `v_j = [a_j, √m·e_j] / √(1+m)` and is
//!   searched with `u = [q_a, √m·q] / √(1+m)`, so `u·v_j = (q_a·a_j + m·q·e_j)/(1+m)` and, as
//!   `|q·e_j| ≤ 1`, the exact similarity of any association not returned is at most
//!   `(1+m)·s_last + m` (plus the index's rounding). The certificate of [`crate::Nai`] then holds
//!   with that bound (widening, exact fallback), and `nearest` is certified the same way.
//!   The learned term reorders the search; the anchor term keeps it certifiable.
//!
//! - **Either mode**: the IF-tier proof of [`crate::Nai`] (the high-IF associations read
//!   exactly; every other one scores below the k-th best whatever its similarity) does not
//!   depend on the codes, so a pure-code result it covers is certified too.
//!
//! For HNSW-class backends the similarity-bound certificates are still conditional on the
//! index's recall (the tier proof is not), as for [`crate::Nai`]. [`TrainedConfig::audit_every`]
//! runs the exact scan beside every n-th query and counts audits whose candidates miss an
//! exact top-k id: an online measurement of what the certificate cannot see.

use std::collections::HashMap;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use xmmm_core::association::{AssociationDb, AssociationId, dot};
use xmmm_core::seams::{AssociationView, CandidateRetrieval, ContextQuery, Recall, SerialScan, TopK, exact_nearest};
use xmmm_models::{AssociationEncoder, Corpus, EncoderConfig, FrozenEncoder, ModelError, QueryInput, TrainConfig};

use crate::index::{FlatIndex, VectorIndex};
use crate::nai::{TierScratch, dedup_found, push_with_aliases, score_found, tier_certificate};

/// Parameters of the trained-encoder NAI.
#[derive(Debug, Clone, Copy)]
pub struct TrainedConfig {
    /// Embedding width d.
    pub dim: usize,
    /// Hidden width of the encoder towers.
    pub hidden: usize,
    /// Seed of the initial weights (round r trains with `train.seed + r`).
    pub seed: u64,
    /// The contrastive training of each round.
    pub train: TrainConfig,
    /// Start a round after this many new associations.
    pub retrain_every: usize,
    /// No round before the database holds this many.
    pub min_train: usize,
    /// `None`: the index holds pure learned codes (uncertified); `Some(m)`: mixed codes, anchor
    /// plus `√m ×` learned, certified with slack `m` (see the module doc).
    pub mix: Option<f32>,
    /// Wait for each round on the loop's thread (reproducible); default off.
    pub synchronous: bool,
    /// The smallest first fetch k′.
    pub initial_fetch: usize,
    /// The first fetch is `over_fetch · k`.
    pub over_fetch: usize,
    /// Widening limit (mixed codes only).
    pub max_fetch: usize,
    /// Mixed codes: at the widening limit without a certificate, run the exact scan.
    pub exact_fallback: bool,
    /// Certificate margin for f32 rounding.
    pub epsilon: f32,
    /// The IF-tier certificate may read at most this fraction of the searched part's size in
    /// high-IF associations (0: never; [`crate::NaiConfig::tier_scan`]).
    pub tier_scan: f32,
    /// Run the exact scan beside every n-th query and count misses (0: never).
    pub audit_every: u64,
}

impl Default for TrainedConfig {
    fn default() -> Self {
        Self {
            dim: 64,
            hidden: 128,
            seed: 0,
            train: TrainConfig::default(),
            retrain_every: 1000,
            min_train: 256,
            mix: None,
            synchronous: false,
            initial_fetch: 32,
            over_fetch: 4,
            max_fetch: 1024,
            exact_fallback: true,
            epsilon: 1e-5,
            tier_scan: 0.25,
            audit_every: 0,
        }
    }
}

/// Counters of the trained NAI (a snapshot).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrainedStats {
    /// `candidates` calls.
    pub queries: u64,
    /// … certified (see the module doc for what that means per mode), the tier certificates
    /// included.
    pub certified: u64,
    /// … certified by the IF tiers ([`crate::NaiStats::tier_certified`]).
    pub tier_certified: u64,
    /// … of which proofs, independent of the learned codes.
    pub tier_proofs: u64,
    /// Rows in the copied IF tiers the tier reads covered ([`crate::NaiStats::tier_rows`]).
    pub tier_rows: u64,
    /// … of which the reads opened past their block bounds
    /// ([`crate::NaiStats::tier_rows_bounded`]).
    pub tier_rows_bounded: u64,
    /// Tier members read from their anchors ([`crate::NaiStats::tier_members_read`]).
    pub tier_members_read: u64,
    /// … returned uncertified.
    pub uncertified: u64,
    /// … answered by the exact scan (mixed codes, widening exhausted).
    pub fallbacks: u64,
    /// Index searches (each widening is one more).
    pub searches: u64,
    /// Queries audited against the exact scan.
    pub audits: u64,
    /// … whose candidates lacked an exact top-k id.
    pub audit_misses: u64,
    /// `nearest` calls.
    pub nearest_queries: u64,
    /// … certified.
    pub nearest_certified: u64,
    /// … answered by the exact scan.
    pub nearest_fallbacks: u64,
    /// Rounds started.
    pub rounds_started: u64,
    /// Rounds swapped in.
    pub swaps: u64,
    /// Rounds that failed (the old snapshot stays).
    pub errors: u64,
    /// Wall time of the last completed round (training + re-embedding + index build), s.
    pub last_round_seconds: f64,
    /// … of which training, s.
    pub last_train_seconds: f64,
    /// Loss at the start and end of the last round's training.
    pub last_loss: (f32, f32),
    /// Mean cosine of query and temporal positive before and after the last round.
    pub last_positive: (f32, f32),
}

impl TrainedStats {
    /// Fraction of queries certified.
    pub fn certified_fraction(&self) -> f64 {
        if self.queries == 0 {
            1.0
        } else {
            self.certified as f64 / self.queries as f64
        }
    }
}

pub use crate::index::SharedIndexFactory;

/// One round's product: what queries are answered from.
struct Snapshot<I> {
    round: u64,
    frozen: FrozenEncoder,
    /// One index per prime drive.
    parts: Vec<Option<I>>,
    /// Ids per part (aliases included), for coverage checks and exhaustion.
    part_ids: Vec<Vec<u32>>,
    aliases: HashMap<u32, Vec<u32>>,
    /// Representatives by a hash of their anchor's bits and prime drive: an identical anchor
    /// is found by lookup, not left to the graph (see `crate::Nai`'s search).
    anchor_reps: HashMap<u64, Vec<u32>>,
    /// Ids `0..covered` are in the parts.
    covered: usize,
}

/// What a background round sends back.
struct RoundResult<I> {
    generation: u64,
    encoder: AssociationEncoder,
    outcome: Result<(Snapshot<I>, RoundTimes), ModelError>,
}

struct RoundTimes {
    total: f64,
    train: f64,
    loss: (f32, f32),
    positive: (f32, f32),
}

/// Rows per shared corpus chunk.
const CHUNK: usize = 4096;

/// The trained-encoder NAI over index backend `I` (see the module doc).
pub struct TrainedNai<I: VectorIndex + Send + 'static> {
    config: TrainedConfig,
    factory: SharedIndexFactory<I>,
    /// Database generation (bumped on a reset; stale rounds are dropped).
    generation: u64,
    width: usize,
    ends: Vec<f32>,
    /// The corpus mirror: full chunks shared with rounds, and the open tail.
    chunks: Vec<Arc<Corpus>>,
    tail: Corpus,
    mirrored: usize,
    /// The latest trainable encoder (absent while a round holds it).
    encoder: Option<AssociationEncoder>,
    snapshot: Option<Snapshot<I>>,
    /// Exact anchor-space segment of ids `covered..mirrored`.
    segment: FlatIndex,
    job: Option<(Receiver<RoundResult<I>>, JoinHandle<()>)>,
    last_trigger: usize,
    next_round: u64,
    gate: Option<Receiver<()>>,
    stats: Arc<Mutex<TrainedStats>>,
    serial: SerialScan,
    code: Vec<f32>,
    qcode: Vec<f32>,
    found: Vec<(u32, f32)>,
}

impl<I: VectorIndex + Send + 'static> std::fmt::Debug for TrainedNai<I> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrainedNai")
            .field("config", &self.config)
            .field("mirrored", &self.mirrored)
            .field("round", &self.round())
            .finish()
    }
}

fn code_hash(code: &[f32], pd: u8) -> u64 {
    let mut h = DefaultHasher::new();
    pd.hash(&mut h);
    for v in code {
        v.to_bits().hash(&mut h);
    }
    h.finish()
}

/// The index code of an association from its embedding (and anchor, for mixed codes).
fn assoc_code(mix: Option<f32>, anchor: &[f32], e: &[f32], out: &mut Vec<f32>) {
    out.clear();
    match mix {
        None => out.extend_from_slice(e),
        Some(m) => {
            let (s, r) = ((1.0 + m).sqrt().recip(), m.sqrt());
            out.extend(anchor.iter().map(|&x| x * s));
            out.extend(e.iter().map(|&x| x * r * s));
        }
    }
}

impl<I: VectorIndex + Send + 'static> TrainedNai<I> {
    /// A trained NAI whose index parts are built by `factory(code width)`.
    pub fn new(config: TrainedConfig, factory: SharedIndexFactory<I>) -> Self {
        Self {
            config,
            factory,
            generation: 0,
            width: 0,
            ends: Vec::new(),
            chunks: Vec::new(),
            tail: Corpus::default(),
            mirrored: 0,
            encoder: None,
            snapshot: None,
            segment: FlatIndex::new(0),
            job: None,
            last_trigger: 0,
            next_round: 0,
            gate: None,
            stats: Arc::new(Mutex::new(TrainedStats::default())),
            serial: SerialScan::new(),
            code: Vec::new(),
            qcode: Vec::new(),
            found: Vec::new(),
        }
    }

    /// The counters, shared (readable after the NAI is boxed into the agent's `Planes`).
    pub fn stats_handle(&self) -> Arc<Mutex<TrainedStats>> {
        Arc::clone(&self.stats)
    }

    /// A snapshot of the counters.
    pub fn stats(&self) -> TrainedStats {
        *self.stats.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn bump(&self, f: impl FnOnce(&mut TrainedStats)) {
        f(&mut self.stats.lock().unwrap_or_else(|e| e.into_inner()));
    }

    /// The round the current snapshot came from (`None` before the first swap).
    pub fn round(&self) -> Option<u64> {
        self.snapshot.as_ref().map(|s| s.round)
    }

    /// Whether a round is running in the background.
    pub fn is_rebuilding(&self) -> bool {
        self.job.is_some()
    }

    /// Associations mirrored so far.
    pub fn indexed(&self) -> usize {
        self.mirrored
    }

    /// Entries in the exact segment.
    pub fn segment_len(&self) -> usize {
        self.segment.len()
    }

    /// The current frozen encoder, if a round has completed.
    pub fn encoder(&self) -> Option<&FrozenEncoder> {
        self.snapshot.as_ref().map(|s| &s.frozen)
    }

    /// The trainable encoder's weights as safetensors bytes (`None` while a round holds it or
    /// before the first sync).
    pub fn encoder_bytes(&self) -> Option<Result<Vec<u8>, ModelError>> {
        self.encoder.as_ref().map(AssociationEncoder::to_bytes)
    }

    /// Every id the NAI can return (the snapshot's parts, aliases included, and the exact
    /// segment), sorted.
    pub fn reachable_ids(&self) -> Vec<u32> {
        let mut v: Vec<u32> = self.segment.iter().map(|(id, _)| id).collect();
        if let Some(s) = &self.snapshot {
            for ids in &s.part_ids {
                v.extend_from_slice(ids);
            }
        }
        v.sort_unstable();
        v
    }

    /// Hold the next round's swap until the returned sender sends or is dropped (for tests:
    /// queries issued meanwhile are answered from the old snapshot).
    pub fn hold_next_swap(&mut self) -> Sender<()> {
        let (tx, rx) = channel();
        self.gate = Some(rx);
        tx
    }

    /// Block until the running round (if any) has finished, and swap it in.
    pub fn finish_rebuild(&mut self) {
        if let Some((rx, handle)) = self.job.take() {
            let got = rx.recv();
            let _ = handle.join();
            if let Ok(r) = got {
                self.accept(r);
            }
        }
    }

    fn reset(&mut self, db: &AssociationDb) {
        self.finish_rebuild();
        self.generation += 1;
        self.width = db.width();
        self.chunks.clear();
        self.tail = Corpus::new(db.width(), 2 * db.drive_count());
        self.mirrored = 0;
        self.snapshot = None;
        self.segment = FlatIndex::new(db.width());
        self.last_trigger = 0;
        let ec = EncoderConfig {
            actions: 256,
            prime_drives: 256,
            dim: self.config.dim,
            hidden: self.config.hidden,
            seed: self.config.seed,
            ..EncoderConfig::new(db.width(), 2 * db.drive_count())
        };
        self.encoder = match AssociationEncoder::new(ec) {
            Ok(e) => Some(e),
            Err(_) => {
                self.bump(|s| s.errors += 1);
                None
            }
        };
    }

    /// Bring the mirror and the exact segment up to date, swap in a finished round, and start
    /// one when due.
    pub fn sync(&mut self, view: &AssociationView<'_>) {
        let db = view.db();
        let w = db.width();
        let moved = self.mirrored > 0
            && db.len() >= self.mirrored
            && (db.anchor(AssociationId(0)) != &self.ends[..w.min(self.ends.len())]
                || db.anchor(AssociationId(self.mirrored as u32 - 1)) != &self.ends[w.min(self.ends.len())..]);
        if w != self.width || db.len() < self.mirrored || moved || self.tail.width() != w {
            self.reset(db);
        }
        let n = db.len();
        for j in self.mirrored..n {
            let id = AssociationId(j as u32);
            let a = db.anchor(id);
            self.tail.push(
                a,
                db.actions_raw()[j],
                db.emotions(id),
                db.autonomic(id),
                0.0,
                db.prime_drive(id),
                db.created(id),
            );
            self.segment.insert(j as u32, a);
            if self.tail.len() == CHUNK {
                let full = std::mem::replace(&mut self.tail, Corpus::new(w, 2 * db.drive_count()));
                self.chunks.push(Arc::new(full));
            }
        }
        if n > self.mirrored {
            self.mirrored = n;
            self.ends.clear();
            self.ends.extend_from_slice(db.anchor(AssociationId(0)));
            self.ends.extend_from_slice(db.anchor(AssociationId(n as u32 - 1)));
        }
        self.poll();
        let due = n >= self.config.min_train.max(2) && n - self.last_trigger >= self.config.retrain_every;
        if due && self.job.is_none() && self.encoder.is_some() {
            self.start_round(view);
            if self.config.synchronous {
                self.finish_rebuild();
            }
        }
    }

    fn poll(&mut self) {
        let Some((rx, _)) = &self.job else { return };
        match rx.try_recv() {
            Ok(r) => {
                if let Some((_, handle)) = self.job.take() {
                    let _ = handle.join();
                }
                self.accept(r);
            }
            Err(TryRecvError::Empty) => {}
            Err(TryRecvError::Disconnected) => {
                // The round panicked: keep the old snapshot and start over with fresh weights.
                self.job = None;
                self.bump(|s| s.errors += 1);
            }
        }
    }

    fn accept(&mut self, r: RoundResult<I>) {
        if r.generation != self.generation {
            return;
        }
        self.encoder = Some(r.encoder);
        match r.outcome {
            Ok((snap, times)) => {
                let covered = snap.covered;
                self.snapshot = Some(snap);
                // The segment keeps only what the new snapshot does not cover.
                let keep: Vec<(u32, Vec<f32>)> = self
                    .segment
                    .iter()
                    .filter(|(id, _)| *id as usize >= covered)
                    .map(|(id, v)| (id, v.to_vec()))
                    .collect();
                self.segment.clear();
                for (id, v) in &keep {
                    self.segment.insert(*id, v);
                }
                self.bump(|s| {
                    s.swaps += 1;
                    s.last_round_seconds = times.total;
                    s.last_train_seconds = times.train;
                    s.last_loss = times.loss;
                    s.last_positive = times.positive;
                });
            }
            Err(_) => self.bump(|s| s.errors += 1),
        }
    }

    fn start_round(&mut self, view: &AssociationView<'_>) {
        let Some(mut encoder) = self.encoder.take() else { return };
        let n = self.mirrored;
        // IFs change every cycle: snapshot them now (n lazy reads, once per round).
        let impacts: Vec<f32> = (0..n as u32).map(|j| view.impact(AssociationId(j))).collect();
        let chunks = self.chunks.clone();
        let tail = self.tail.clone();
        let (config, factory, generation) = (self.config, Arc::clone(&self.factory), self.generation);
        let round = self.next_round;
        self.next_round += 1;
        self.last_trigger = n;
        let gate = self.gate.take();
        let (tx, rx) = channel();
        let handle = std::thread::spawn(move || {
            let outcome = run_round(&mut encoder, &chunks, &tail, &impacts, &config, &factory, round);
            if let Some(g) = gate {
                let _ = g.recv();
            }
            let _ = tx.send(RoundResult {
                generation,
                encoder,
                outcome,
            });
        });
        self.job = Some((rx, handle));
        self.bump(|s| s.rounds_started += 1);
    }

    /// Search the segment and the snapshot for `anchor` (`prime`: only that part), filling
    /// `self.found` with `(id, exact similarity)`. Returns the bound on the exact similarity of
    /// anything not found (`-∞`: nothing left; `+∞`: no bound) and the largest part searched.
    fn search(&mut self, view: &AssociationView<'_>, anchor: &[f32], prime: Option<u8>, fetch: usize) -> (f32, usize) {
        self.bump(|s| s.searches += 1);
        let db = view.db();
        self.found.clear();
        for (id, _) in self.segment.iter() {
            self.found.push((id, 0.0));
        }
        let mut unseen = f32::NEG_INFINITY;
        let mut largest = 0;
        if let Some(snap) = &self.snapshot {
            let q = QueryInput {
                anchor,
                prime_drive: prime,
            };
            let encoded = snap.frozen.encode_query(&q, &mut self.qcode).is_ok();
            if !encoded {
                // The query cannot be encoded (a prime drive past the vocabulary): no bound.
                unseen = f32::INFINITY;
            }
            assoc_code(self.config.mix, anchor, &self.qcode, &mut self.code);
            for (pd, part) in snap.parts.iter().enumerate().filter(|_| encoded) {
                let Some(index) = part else { continue };
                if prime.is_some_and(|p| p as usize != pd) {
                    continue;
                }
                largest = largest.max(index.len());
                let res = index.search(&self.code, fetch);
                let u = if res.len() >= index.len() {
                    f32::NEG_INFINITY
                } else if let (Some(m), true) = (self.config.mix, res.len() >= fetch) {
                    let last = res.last().map_or(f32::NEG_INFINITY, |r| r.1);
                    (1.0 + m) * (last + self.config.epsilon + index.query_tolerance(&self.code)) + m
                } else {
                    f32::INFINITY
                };
                unseen = unseen.max(u);
                for r in &res {
                    push_with_aliases(&mut self.found, r.0, &snap.aliases);
                }
                // An identical anchor by lookup (the graph can miss it, see `crate::Nai`).
                let before = self.found.len();
                for &rep in snap.anchor_reps.get(&code_hash(anchor, pd as u8)).into_iter().flatten() {
                    if (rep as usize) < db.len() && db.anchor(AssociationId(rep)) == anchor {
                        push_with_aliases(&mut self.found, rep, &snap.aliases);
                    }
                }
                dedup_found(&mut self.found, before);
            }
        }
        for f in &mut self.found {
            f.1 = dot(anchor, db.anchor(AssociationId(f.0)));
        }
        (unseen, largest)
    }

    fn audit(&mut self, view: &AssociationView<'_>, query: &ContextQuery<'_>, got: &[AssociationId]) {
        let every = self.config.audit_every;
        let q = self.stats().queries;
        if every == 0 || !q.is_multiple_of(every) {
            return;
        }
        let mut want = Vec::new();
        self.serial.candidates(view, query, &mut want);
        let miss = !want.iter().all(|w| got.contains(w));
        self.bump(|s| {
            s.audits += 1;
            s.audit_misses += u64::from(miss);
        });
    }
}

/// One background round: train, re-embed, build.
fn run_round<I: VectorIndex>(
    encoder: &mut AssociationEncoder,
    chunks: &[Arc<Corpus>],
    tail: &Corpus,
    impacts: &[f32],
    config: &TrainedConfig,
    factory: &SharedIndexFactory<I>,
    round: u64,
) -> Result<(Snapshot<I>, RoundTimes), ModelError> {
    let t0 = Instant::now();
    let mut corpus = Corpus::new(tail.width(), tail.emotion_width());
    for c in chunks {
        corpus.extend(c);
    }
    corpus.extend(tail);
    corpus.set_impacts(impacts)?;
    let train = TrainConfig {
        seed: config.train.seed.wrapping_add(round),
        ..config.train
    };
    let report = if train.steps > 0 {
        Some(encoder.train(&corpus, &train)?)
    } else {
        None
    };
    let train_s = t0.elapsed().as_secs_f64();
    let frozen = encoder.freeze()?;
    let emb = encoder.encode_corpus(&corpus)?;
    let d = encoder.config().dim;
    let mut fresh: Vec<Vec<(u32, Vec<f32>)>> = Vec::new();
    let mut part_ids: Vec<Vec<u32>> = Vec::new();
    let mut reps: HashMap<u64, Vec<u32>> = HashMap::new();
    let mut aliases: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut anchor_reps: HashMap<u64, Vec<u32>> = HashMap::new();
    let mut code = Vec::new();
    let mut codes: Vec<Vec<f32>> = Vec::with_capacity(corpus.len());
    'rows: for j in 0..corpus.len() {
        assoc_code(config.mix, corpus.anchor(j), &emb[j * d..(j + 1) * d], &mut code);
        let pd = corpus.prime_drives()[j];
        codes.push(code.clone());
        let list = reps.entry(code_hash(&code, pd)).or_default();
        // Exact duplicates are kept out of the graph as aliases of the first (see crate::Nai).
        for &rep in list.iter() {
            if corpus.prime_drives()[rep as usize] == pd && codes[rep as usize] == code {
                aliases.entry(rep).or_default().push(j as u32);
                part_ids[pd as usize].push(j as u32);
                continue 'rows;
            }
        }
        list.push(j as u32);
        anchor_reps
            .entry(code_hash(corpus.anchor(j), pd))
            .or_default()
            .push(j as u32);
        let p = pd as usize;
        if fresh.len() <= p {
            fresh.resize_with(p + 1, Vec::new);
            part_ids.resize_with(p + 1, Vec::new);
        }
        fresh[p].push((j as u32, code.clone()));
        part_ids[p].push(j as u32);
    }
    drop(codes);
    let width = code.len();
    let parts = fresh
        .into_iter()
        .map(|batch| {
            (!batch.is_empty()).then(|| {
                let mut index = factory(width);
                let items: Vec<(u32, &[f32])> = batch.iter().map(|(id, c)| (*id, c.as_slice())).collect();
                index.insert_batch(&items);
                index
            })
        })
        .collect();
    let snap = Snapshot {
        round,
        frozen,
        parts,
        part_ids,
        aliases,
        anchor_reps,
        covered: corpus.len(),
    };
    let times = RoundTimes {
        total: t0.elapsed().as_secs_f64(),
        train: train_s,
        loss: report.map_or((f32::NAN, f32::NAN), |r| (r.first_loss, r.last_loss)),
        positive: report.map_or((f32::NAN, f32::NAN), |r| (r.positive_before, r.positive_after)),
    };
    Ok((snap, times))
}

impl<I: VectorIndex + Send + 'static> CandidateRetrieval for TrainedNai<I> {
    /// [`Recall::Exact`] only for what does not rest on the learned embedding: everything
    /// searched, an IF-tier proof, or the exact fallback.
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        self.bump(|s| s.queries += 1);
        let mut recall = Recall::Approximate;
        self.sync(view);
        let k = query.k.max(1);
        let bound = view.db().impact_bound();
        let mut fetch = (self.config.over_fetch * k).max(self.config.initial_fetch).max(1);
        let mut top = TopK::new(k);
        let mut tier_tried = false;
        let mut tier_scratch = TierScratch::default();
        loop {
            let (unseen, largest) = self.search(view, query.anchor, query.prime_drive, fetch);
            top.reset(k);
            score_found(view, query, &self.found, &mut top);
            let kth = top.floor();
            if unseen == f32::NEG_INFINITY || (unseen.is_finite() && bound * unseen.max(0.0) < kth) {
                self.bump(|s| s.certified += 1);
                if unseen == f32::NEG_INFINITY {
                    recall = Recall::Exact;
                }
                top.drain_into(out);
                break;
            }
            let can_widen =
                unseen.is_finite() && self.config.mix.is_some() && fetch < self.config.max_fetch && fetch < largest;
            // As in `crate::Nai`: the tiers after the first search and once more at the end.
            if !tier_tried || !can_widen {
                tier_tried = true;
                let budget = (largest as f32 * self.config.tier_scan) as usize;
                let proof = tier_certificate(view, query, &self.found, &mut top, unseen, budget, &mut tier_scratch);
                let [rows, bounded, members] = tier_scratch.take_counts();
                self.bump(|s| {
                    s.tier_rows += rows;
                    s.tier_rows_bounded += bounded;
                    s.tier_members_read += members;
                });
                if let Some(proof) = proof {
                    self.bump(|s| {
                        s.certified += 1;
                        s.tier_certified += 1;
                        s.tier_proofs += u64::from(proof);
                    });
                    if proof {
                        recall = Recall::Exact;
                    }
                    top.drain_into(out);
                    break;
                }
            }
            if can_widen {
                fetch = (fetch * 2).min(self.config.max_fetch);
                continue;
            }
            if self.config.mix.is_some() && self.config.exact_fallback {
                self.bump(|s| s.fallbacks += 1);
                recall = self.serial.candidates(view, query, out);
            } else {
                self.bump(|s| s.uncertified += 1);
                top.drain_into(out);
            }
            break;
        }
        if self.config.audit_every > 0 {
            let got = out.clone();
            self.audit(view, query, &got);
        }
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
        self.bump(|s| s.nearest_queries += 1);
        self.sync(view);
        if self.config.mix.is_none() && self.snapshot.is_some() {
            self.bump(|s| s.nearest_fallbacks += 1);
            return exact_nearest(view, anchor, prime_drive, action, min_similarity);
        }
        let db = view.db();
        let (pds, acts) = (db.prime_drives_raw(), db.actions_raw());
        let mut fetch = self.config.initial_fetch.max(1);
        loop {
            let (unseen, largest) = self.search(view, anchor, Some(prime_drive), fetch);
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
            if unseen == f32::NEG_INFINITY || (unseen.is_finite() && unseen < bar) {
                self.bump(|s| s.nearest_certified += 1);
                return best.map(|(_, j)| AssociationId(j));
            }
            if !unseen.is_finite() || fetch >= self.config.max_fetch || fetch >= largest {
                self.bump(|s| s.nearest_fallbacks += 1);
                return exact_nearest(view, anchor, prime_drive, action, min_similarity);
            }
            fetch = (fetch * 2).min(self.config.max_fetch);
        }
    }

    fn name(&self) -> &'static str {
        "nai-trained"
    }
}

impl<I: VectorIndex + Send + 'static> Drop for TrainedNai<I> {
    fn drop(&mut self) {
        // A running round is detached, not joined: it may be held by a swap gate whose sender
        // outlives this NAI. It finishes on its own and its result is dropped with the channel.
        drop(self.job.take());
    }
}
