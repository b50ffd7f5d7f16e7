//! The authority seam (DESIGN.md): the traits through which accelerator planes serve the
//! core, and the serial reference implementation of each.
//!
//! A plane receives an [`AssociationView`] — a shared borrow of the Association Database with
//! the current decay clock — and returns association ids or a scalar. It cannot change an
//! Impact Factor, store an association or choose an action: the view has no mutating method,
//! and nothing a plane returns is used without the Linking Algorithm re-scoring it by the exact
//! IF · sim of S0 Eq. 16 under CS_eff. A plane can therefore make retrieval faster or slower
//! (or miss a candidate), never change what the agent values.
//!
//! Each seam is a small trait with one required method. The serial reference ([`SerialScan`])
//! is an exact linear scan; it serves every seam an agent has not given a plane for, and it
//! shares the cycle's sensory inner products between gut feel and contextual retrieval so the
//! baseline is as fast as an exact scan can be.

use crate::association::{AssociationDb, AssociationId, DecayTable, dot};

/// A read-only view of the Association Database at the current cycle.
#[derive(Clone, Copy)]
pub struct AssociationView<'a> {
    db: &'a AssociationDb,
    decay: &'a DecayTable,
    period: u32,
    cycle: u64,
}

impl<'a> AssociationView<'a> {
    /// A view of `db` at `cycle`, with decay period index `period`.
    pub fn new(db: &'a AssociationDb, decay: &'a DecayTable, period: u32, cycle: u64) -> Self {
        Self {
            db,
            decay,
            period,
            cycle,
        }
    }

    /// The database (shared borrow: every accessor reads).
    pub fn db(&self) -> &'a AssociationDb {
        self.db
    }

    /// The current cycle.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// The current decay period index.
    pub fn period(&self) -> u32 {
        self.period
    }

    /// The decay table.
    pub fn decay(&self) -> &'a DecayTable {
        self.decay
    }

    /// IF_j now (S0 Eq. 15, lazily).
    #[inline]
    pub fn impact(&self, id: AssociationId) -> f32 {
        self.db.impact_at(id, self.decay, self.period)
    }

    /// Number of associations.
    pub fn len(&self) -> usize {
        self.db.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.db.is_empty()
    }
}

/// A contextual-recall query (S0 Eq. 16 / M5.4-i).
#[derive(Clone, Copy, Debug)]
pub struct ContextQuery<'a> {
    /// The current anchor vector.
    pub anchor: &'a [f32],
    /// Only associations stored under this prime drive (partially directed threading's
    /// filter); `None` for undirected recall.
    pub prime_drive: Option<u8>,
    /// CS_eff_j = CS_j · `cs_scale` (the drive-pressure floor, 1 − α_c·|DE_PD|).
    pub cs_scale: f32,
    /// Associations with IF below this are not candidates.
    pub min_impact: f32,
    /// How many candidates the caller will keep.
    pub k: usize,
}

/// Candidate retrieval (DESIGN "authority seam"; serial: exact scan; Plane 1: NAI).
pub trait CandidateRetrieval {
    /// Put ids into `out` that include the exact top-k of S0 Eq. 16 under the query (a
    /// superset is fine: the caller re-scores). `out` arrives empty.
    fn candidates(&mut self, view: &AssociationView<'_>, query: &ContextQuery<'_>, out: &mut Vec<AssociationId>);

    /// The association most similar to `anchor` with this prime drive and action (for
    /// store-or-update), if any has similarity ≥ `min_similarity`. The default is an exact scan.
    fn nearest(
        &mut self,
        view: &AssociationView<'_>,
        anchor: &[f32],
        prime_drive: u8,
        action: u8,
        min_similarity: f32,
    ) -> Option<AssociationId> {
        exact_nearest(view, anchor, prime_drive, action, min_similarity)
    }

    /// A short name for traces and reports.
    fn name(&self) -> &'static str {
        "plane"
    }
}

/// Gut feel (S3.3; serial: S-match sum; Plane 2: NGA).
pub trait GutFeel {
    /// GF(t) ∈ [−1, 1]: the IF-weighted aggregate of the stored autonomic emotions of every
    /// association whose sensory similarity to `sensory_query` is at least `threshold`
    /// (see [`gut_feel_from_sums`] for the exact form).
    /// `sensory_query` is the sensory part of the anchor, √λ_S·Ŝ.
    fn gut_feel(&mut self, view: &AssociationView<'_>, sensory_query: &[f32], threshold: f32) -> f32;

    /// A short name.
    fn name(&self) -> &'static str {
        "plane"
    }
}

/// Threading (serial: one association per step; Plane 3: NTA, K parallel threads).
pub trait Threading {
    /// From the seed associations (the Threading Cache), follow association similarity to
    /// find further candidates for the query; put their ids, best first, into `out`.
    fn thread(
        &mut self,
        view: &AssociationView<'_>,
        seeds: &[AssociationId],
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    );

    /// A short name.
    fn name(&self) -> &'static str {
        "plane"
    }
}

/// An exact nearest-neighbour scan for store-or-update.
pub fn exact_nearest(
    view: &AssociationView<'_>,
    anchor: &[f32],
    prime_drive: u8,
    action: u8,
    min_similarity: f32,
) -> Option<AssociationId> {
    let db = view.db();
    let w = db.width();
    let (pds, acts) = (db.prime_drives_raw(), db.actions_raw());
    let mut best: Option<(f32, u32)> = None;
    for (j, row) in db.anchors().chunks_exact(w).enumerate() {
        if pds[j] != prime_drive || acts[j] != action || !db.is_modifiable(AssociationId(j as u32)) {
            continue;
        }
        let s = dot(anchor, row);
        if s >= min_similarity && best.is_none_or(|(b, _)| s > b) {
            best = Some((s, j as u32));
        }
    }
    best.map(|(_, j)| AssociationId(j))
}

/// The serial reference for every seam: exact linear scans.
///
/// Within one cycle, [`GutFeel::gut_feel`] computes every association's sensory inner
/// product and current IF once; [`CandidateRetrieval::candidates`] and `nearest` reuse them
/// when their query's sensory part is the same, computing only the drive part for the
/// associations that pass the cheap filters (prime drive, IF floor, action) first.
#[derive(Debug, Default, Clone)]
pub struct SerialScan {
    sensory_query: Vec<f32>,
    sensory_dots: Vec<f32>,
    /// (len, period) the cache was computed for.
    cached_for: Option<(usize, u32)>,
    heap: Vec<(f32, u32)>,
}

impl SerialScan {
    /// A new scanner.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether this cycle's cached sensory products serve a query with `anchor`.
    fn cache_serves(&self, view: &AssociationView<'_>, anchor: &[f32]) -> bool {
        let ws = view.db().sensory_width();
        self.cached_for == Some((view.len(), view.period())) && self.sensory_query[..] == anchor[..ws]
    }

    /// Fill the cache: the sensory product of every association.
    fn fill(&mut self, view: &AssociationView<'_>, sensory_query: &[f32]) {
        let db = view.db();
        let (w, ws) = (db.width(), db.sensory_width());
        self.sensory_query.clear();
        self.sensory_query.extend_from_slice(sensory_query);
        self.sensory_dots.clear();
        self.sensory_dots
            .extend(db.anchors().chunks_exact(w).map(|row| dot(sensory_query, &row[..ws])));
        self.cached_for = Some((db.len(), view.period()));
    }

    /// Make sure the cache serves `anchor`, computing it if not.
    fn ensure(&mut self, view: &AssociationView<'_>, anchor: &[f32]) {
        if !self.cache_serves(view, anchor) {
            let ws = view.db().sensory_width();
            self.fill(view, &anchor[..ws]);
        }
    }
}

impl GutFeel for SerialScan {
    fn gut_feel(&mut self, view: &AssociationView<'_>, sensory_query: &[f32], threshold: f32) -> f32 {
        self.fill(view, sensory_query);
        let db = view.db();
        let cut = threshold * db.sensory_weight().max(1e-12);
        let autonomic = db.autonomic_raw();
        let (mut acc, mut weight) = (0.0f32, 0.0f32);
        for (j, &s) in self.sensory_dots.iter().enumerate() {
            // Sensory similarity alone: cos(S, S′) = (√λ·Ŝ)·(√λ·Ŝ′) / λ.
            if s >= cut {
                let f = view.impact(AssociationId(j as u32));
                acc += f * f * autonomic[j];
                weight += f;
            }
        }
        gut_feel_from_sums(acc, weight)
    }

    fn name(&self) -> &'static str {
        "serial"
    }
}

/// S3.3 normalised: GF = Σ IF_j·(IF_j·AS_j) / Σ IF_j, the IF-weighted mean of the terms
/// IF_j·AS_j of S3.3, so that GF stays in [−1, 1], weak memories give a weak gut feel and the
/// count of matches does not inflate it (see spec-notes). `weighted_sum` is Σ IF_j²·AS_j.
pub fn gut_feel_from_sums(weighted_sum: f32, impact_sum: f32) -> f32 {
    if impact_sum > 0.0 {
        (weighted_sum / impact_sum).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

impl CandidateRetrieval for SerialScan {
    fn candidates(&mut self, view: &AssociationView<'_>, query: &ContextQuery<'_>, out: &mut Vec<AssociationId>) {
        self.ensure(view, query.anchor);
        let db = view.db();
        let w = db.width();
        let (pds, cs, anchors) = (db.prime_drives_raw(), db.cs_raw(), db.anchors());
        let k = query.k.max(1);
        self.heap.clear();
        let mut worst = f32::NEG_INFINITY;
        for j in 0..self.sensory_dots.len() {
            if query.prime_drive.is_some_and(|pd| pds[j] != pd) {
                continue;
            }
            let f = view.impact(AssociationId(j as u32));
            if f < query.min_impact {
                continue;
            }
            let s = dot(query.anchor, &anchors[j * w..(j + 1) * w]).clamp(0.0, 1.0);
            if s < cs[j] * query.cs_scale {
                continue;
            }
            let score = f * s;
            if self.heap.len() < k {
                self.heap.push((score, j as u32));
                if self.heap.len() == k {
                    worst = self.heap.iter().map(|e| e.0).fold(f32::INFINITY, f32::min);
                }
            } else if score > worst {
                let at = self.heap.iter().position(|e| e.0 == worst).unwrap_or(0);
                self.heap[at] = (score, j as u32);
                worst = self.heap.iter().map(|e| e.0).fold(f32::INFINITY, f32::min);
            }
        }
        out.extend(self.heap.iter().map(|&(_, j)| AssociationId(j)));
    }

    fn nearest(
        &mut self,
        view: &AssociationView<'_>,
        anchor: &[f32],
        prime_drive: u8,
        action: u8,
        min_similarity: f32,
    ) -> Option<AssociationId> {
        if !self.cache_serves(view, anchor) {
            return exact_nearest(view, anchor, prime_drive, action, min_similarity);
        }
        let db = view.db();
        let w = db.width();
        let (pds, acts, anchors) = (db.prime_drives_raw(), db.actions_raw(), db.anchors());
        let (_, _, modifiable) = db.impact_raw();
        // The drive part contributes at most 1 − λ_S: skip rows that cannot reach the bar.
        let reach = 1.0 - db.sensory_weight();
        let mut best: Option<(f32, u32)> = None;
        for (j, &sd) in self.sensory_dots.iter().enumerate() {
            if sd + reach < min_similarity || pds[j] != prime_drive || acts[j] != action || !modifiable[j] {
                continue;
            }
            let s = dot(anchor, &anchors[j * w..(j + 1) * w]);
            if s >= min_similarity && best.is_none_or(|(b, _)| s > b) {
                best = Some((s, j as u32));
            }
        }
        best.map(|(_, j)| AssociationId(j))
    }

    fn name(&self) -> &'static str {
        "serial"
    }
}

impl Threading for SerialScan {
    /// One association per step: from the first seed's anchor, the best association by
    /// IF · sim(anchor_seed, anchor_j) under the query's filters.
    fn thread(
        &mut self,
        view: &AssociationView<'_>,
        seeds: &[AssociationId],
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) {
        let Some(&seed) = seeds.first() else { return };
        let db = view.db();
        let seed_anchor = db.anchor(seed);
        let w = db.width();
        let mut best: Option<(f32, u32)> = None;
        for (j, row) in db.anchors().chunks_exact(w).enumerate() {
            let id = AssociationId(j as u32);
            if id == seed || query.prime_drive.is_some_and(|pd| db.prime_drive(id) != pd) {
                continue;
            }
            let f = view.impact(id);
            if f < query.min_impact {
                continue;
            }
            let score = f * dot(seed_anchor, row).clamp(0.0, 1.0);
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, j as u32));
            }
        }
        out.extend(best.map(|(_, j)| AssociationId(j)));
    }

    fn name(&self) -> &'static str {
        "serial"
    }
}
