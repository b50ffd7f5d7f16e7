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

use crate::association::{AssociationDb, AssociationId, DecayTable, dot, dot_each};
use std::collections::BinaryHeap;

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

/// What a retrieval answer is known to hold (spec-notes §30).
///
/// The core runs threading beside a retrieval plane only for [`Recall::Approximate`] answers:
/// threading exists to add candidates that retrieval missed, and the Linking Algorithm
/// re-scores everything by the same IF · sim, so beside a proven exact top-k it cannot change
/// the decision (the serial agent has never run a threading step beside its exact scan). A
/// plane that claims `Exact` wrongly can only cost the agent threading's candidates; it still
/// cannot choose anything.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recall {
    /// `out` provably holds the exact top-k: an exact scan, or a certificate that does not
    /// rest on an index's recall.
    Exact,
    /// `out` is the plane's best effort (or a certificate conditional on its index's recall).
    Approximate,
}

/// Candidate retrieval (DESIGN "authority seam"; serial: exact scan; Plane 1: NAI).
pub trait CandidateRetrieval {
    /// Put ids into `out` that include the exact top-k of S0 Eq. 16 under the query (a
    /// superset is fine: the caller re-scores), and say whether that is proven ([`Recall`]).
    /// `out` arrives empty.
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall;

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
/// product once (summing the gut feel block by block as it goes); [`CandidateRetrieval::candidates`]
/// and `nearest` reuse them when their query's sensory part is the same, and read the drive
/// part only of the associations that pass the cheap filters (prime drive, IF floor, action,
/// a score bound), from per-prime-drive contiguous copies. At |𝒜| = 10⁵ in `xmmm run`'s
/// scenario this made the cycle 2.3× faster than scattered reads of the anchor rows
/// (`examples/scaling.rs`: 824 → 1,863 cycles/s, same session); the pass over the sensory
/// columns is what remains (≈ 280 µs there).
#[derive(Debug, Default, Clone)]
pub struct SerialScan {
    sensory_query: Vec<f32>,
    /// The query's non-zero sensory channels (index, value), scratch of `fill`.
    active: Vec<(usize, f32)>,
    sensory_dots: Vec<f32>,
    /// A column-major copy of the anchors' sensory part (scratch, rebuilt from the database
    /// as it grows; anchors never change once stored). One query against many rows is then a
    /// sequence of vectorised axpy passes over the columns of the query's non-zero channels.
    columns: Vec<Vec<f32>>,
    /// Ids of the associations stored under each prime drive (scratch, like `columns`).
    by_prime: Vec<Vec<u32>>,
    /// (len, period) the cache was computed for.
    cached_for: Option<(usize, u32)>,
    /// The drive part of the anchors of each `by_prime` list, contiguous and in the list's
    /// order (scratch, like `columns`).
    drive_rows: Vec<Vec<f32>>,
    top: TopK,
}

/// A candidate kept by the top-k scan. The order puts the *worst* first (lowest score, then
/// the higher id), so a max-heap's top is the one to evict and the kept set does not depend on
/// the order rows are visited in.
#[derive(Clone, Copy, Debug)]
struct Kept {
    score: f32,
    id: u32,
}

impl Ord for Kept {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.score.total_cmp(&self.score).then(self.id.cmp(&other.id))
    }
}

impl PartialOrd for Kept {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Kept {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}

impl Eq for Kept {}

/// The best `k` of the (id, IF · sim) pairs offered, ties going to the lower id: the serial
/// scan's kept set, whatever order the pairs are offered in, so a plane that proves it holds
/// the exact top k can return exactly the serial scan's answer (and the core re-scores `k`
/// ids, not every one the plane looked at).
#[derive(Debug, Default, Clone)]
pub struct TopK {
    k: usize,
    heap: BinaryHeap<Kept>,
}

impl TopK {
    /// Empty, keeping at most `k` (at least one).
    pub fn new(k: usize) -> Self {
        Self {
            k: k.max(1),
            heap: BinaryHeap::new(),
        }
    }

    /// Empty again, keeping at most `k` (at least one); the allocation is reused.
    pub fn reset(&mut self, k: usize) {
        self.k = k.max(1);
        self.heap.clear();
    }

    /// How many are kept.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether none are kept.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// The k-th best score kept, −∞ while fewer than `k` are: an offer scoring below it is
    /// not kept, so a bound below it rules a candidate out without computing its score.
    pub fn floor(&self) -> f32 {
        if self.heap.len() < self.k {
            f32::NEG_INFINITY
        } else {
            self.heap.peek().map_or(f32::NEG_INFINITY, |w| w.score)
        }
    }

    /// Offer `id` with `score` (offer each id at most once).
    #[inline]
    pub fn offer(&mut self, id: u32, score: f32) {
        // `+ 0.0` turns a −0 product into +0, so zero scores tie and fall to the id.
        let kept = Kept { score: score + 0.0, id };
        if self.heap.len() < self.k {
            self.heap.push(kept);
        } else if let Some(mut worst) = self.heap.peek_mut()
            && kept < *worst
        {
            *worst = kept;
        }
    }

    /// Append the kept ids to `out`, best first (a deterministic order), and empty this.
    pub fn drain_into(&mut self, out: &mut Vec<AssociationId>) {
        let mut kept = std::mem::take(&mut self.heap).into_sorted_vec();
        out.extend(kept.iter().map(|e| AssociationId(e.id)));
        kept.clear();
        self.heap = BinaryHeap::from(kept);
    }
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

    /// Bring the column copy up to date with the database.
    fn sync_columns(&mut self, db: &AssociationDb) {
        let (w, ws) = (db.width(), db.sensory_width());
        let synced: usize = self.by_prime.iter().map(Vec::len).sum();
        // The copy must be of this database: same width, not longer, and the same first and
        // last synced rows (anchors never change once stored, so this detects a swap).
        let same_row = |j: usize| {
            self.columns
                .iter()
                .zip(&db.anchors()[j * w..j * w + ws])
                .all(|(c, &x)| c[j] == x)
        };
        let stale = self.columns.len() != ws
            || synced > db.len()
            || self.columns.first().is_some_and(|c| c.len() != synced)
            || (synced > 0 && !(same_row(0) && same_row(synced - 1)));
        if stale {
            self.columns = vec![Vec::new(); ws];
            self.by_prime.clear();
            self.drive_rows.clear();
        }
        let have = self.columns.first().map_or(0, Vec::len);
        for row in db.anchors()[have * w..].chunks_exact(w) {
            for (col, &x) in self.columns.iter_mut().zip(&row[..ws]) {
                col.push(x);
            }
        }
        for (j, &pd) in db.prime_drives_raw().iter().enumerate().skip(have) {
            let pd = pd as usize;
            if self.by_prime.len() <= pd {
                self.by_prime.resize(pd + 1, Vec::new());
                self.drive_rows.resize(pd + 1, Vec::new());
            }
            self.by_prime[pd].push(j as u32);
            if w > ws {
                self.drive_rows[pd].extend_from_slice(&db.anchors()[j * w + ws..(j + 1) * w]);
            } else {
                // No drive part: one placeholder per row keeps the rows aligned with the ids
                // (the scans read rows of max(1, width) and the empty query part ignores it).
                self.drive_rows[pd].push(0.0);
            }
        }
    }

    /// Fill the cache: the sensory product of every association.
    ///
    /// Blocks of rows small enough that their partial sums stay in L1 while every active column
    /// streams past once (the query's non-zero channels, in index order). Spreading the blocks
    /// over rayon's pool was measured slower here (two vCPUs, the pass bound by memory: 1,650
    /// against 1,923 cycles/s at |𝒜| = 10⁵), so the per-cycle pass stays on one thread; the
    /// benchmark's all-cores figures run queries in parallel instead.
    fn fill(&mut self, view: &AssociationView<'_>, sensory_query: &[f32]) {
        self.fill_then(view, sensory_query, |_, _| {});
    }

    /// [`Self::fill`], handing each finished block (its first row, its products) to `then`
    /// while the block is still in L1.
    fn fill_then(&mut self, view: &AssociationView<'_>, sensory_query: &[f32], mut then: impl FnMut(usize, &[f32])) {
        const BLOCK: usize = 1024;
        let db = view.db();
        self.sync_columns(db);
        self.sensory_query.clear();
        self.sensory_query.extend_from_slice(sensory_query);
        self.active.clear();
        self.active
            .extend(sensory_query.iter().copied().enumerate().filter(|&(_, q)| q != 0.0));
        // Every element is written below, so stale values are never read.
        self.sensory_dots.resize(db.len(), 0.0);
        let (active, columns) = (&self.active, &self.columns);
        for (b, dots) in self.sensory_dots.chunks_mut(BLOCK).enumerate() {
            let start = b * BLOCK;
            if let Some((&(k0, q0), rest)) = active.split_first() {
                for (s, &x) in dots.iter_mut().zip(&columns[k0][start..]) {
                    *s = q0 * x;
                }
                for &(k, q) in rest {
                    for (s, &x) in dots.iter_mut().zip(&columns[k][start..]) {
                        *s += q * x;
                    }
                }
            } else {
                dots.fill(0.0);
            }
            then(start, dots);
        }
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
        let db = view.db();
        let cut = threshold * db.sensory_weight().max(1e-12);
        let autonomic = db.autonomic_raw();
        // Summed in id order block by block as the cache is filled, in f64: an f32 running sum
        // over 10⁷ matches drifts by ~10⁻² (measured against two f64 planes, spec-notes §29).
        let (mut acc, mut weight) = (0.0f64, 0.0f64);
        self.fill_then(view, sensory_query, |start, dots| {
            for (j, &s) in (start..).zip(dots) {
                // Sensory similarity alone: cos(S, S′) = (√λ·Ŝ)·(√λ·Ŝ′) / λ.
                if s >= cut {
                    let f = view.impact(AssociationId(j as u32));
                    acc += f64::from(f * f * autonomic[j]);
                    weight += f64::from(f);
                }
            }
        });
        gut_feel_from_sums(acc as f32, weight as f32)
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
    /// The exact top `k` by IF · sim under the query's filters, ties going to the lower id.
    ///
    /// Rows are visited partition by partition (one prime drive at a time), reading each row's
    /// drive part from the partition's contiguous copy rather than from the scattered anchor
    /// rows. The kept set does not depend on the visiting order (see [`TopK`]), so this is the
    /// same answer as a scan in id order. Once `k` are kept, a row whose bound
    /// IF · min(1, sensory + 1 − λ_S) cannot beat the worst kept score skips its drive part
    /// (both anchor parts are weighted unit vectors; the slack covers rounding).
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        self.ensure(view, query.anchor);
        let db = view.db();
        let ws = db.sensory_width();
        let wd = db.width() - ws;
        let cs = db.cs_raw();
        let k = query.k.max(1);
        let reach = 1.0 - db.sensory_weight() + 1e-5;
        let q = &query.anchor[ws..];
        let dots = &self.sensory_dots;
        let top = &mut self.top;
        top.reset(k);
        let partitions = match query.prime_drive {
            Some(pd) => pd as usize..(pd as usize + 1).min(self.by_prime.len()),
            None => 0..self.by_prime.len(),
        };
        for p in partitions {
            let rows = self.drive_rows[p].chunks_exact(wd.max(1));
            for (&j, row) in self.by_prime[p].iter().zip(rows) {
                let f = view.impact(AssociationId(j));
                let sd = dots[j as usize];
                if f < query.min_impact || f * (sd + reach).min(1.0) < top.floor() {
                    continue;
                }
                let s = (sd + dot(q, row)).clamp(0.0, 1.0);
                if s < cs[j as usize] * query.cs_scale {
                    continue;
                }
                top.offer(j, f * s);
            }
        }
        top.drain_into(out);
        Recall::Exact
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
        let (w, ws) = (db.width(), db.sensory_width());
        let (pds, acts) = (db.prime_drives_raw(), db.actions_raw());
        let (_, _, modifiable) = db.impact_raw();
        // The drive part contributes at most 1 − λ_S: skip rows that cannot reach the bar.
        let reach = 1.0 - db.sensory_weight();
        let mut best: Option<(f32, u32)> = None;
        let p = prime_drive as usize;
        let subset = self.by_prime.get(p).map_or(&[][..], Vec::as_slice);
        let rows = self
            .drive_rows
            .get(p)
            .map_or(&[][..], Vec::as_slice)
            .chunks_exact((w - ws).max(1));
        for (&j, row) in subset.iter().zip(rows) {
            let j = j as usize;
            let sd = self.sensory_dots[j];
            if sd + reach < min_similarity || pds[j] != prime_drive || acts[j] != action || !modifiable[j] {
                continue;
            }
            let s = sd + dot(&anchor[ws..], row);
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
        let anchors = db.anchors();
        let row = |j: usize| &anchors[j * w..(j + 1) * w];
        let mut best: Option<(f32, u32)> = None;
        // Offered in id order, so the first best is kept as by a row-by-row scan.
        let rows = (0..db.len()).filter_map(|j| {
            let id = AssociationId(j as u32);
            if id == seed || query.prime_drive.is_some_and(|pd| db.prime_drive(id) != pd) {
                return None;
            }
            let f = view.impact(id);
            (f >= query.min_impact).then_some((j, f))
        });
        dot_each(seed_anchor, rows, row, |j, f, d| {
            let score = f * d.clamp(0.0, 1.0);
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, j as u32));
            }
        });
        out.extend(best.map(|(_, j)| AssociationId(j)));
    }

    fn name(&self) -> &'static str {
        "serial"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::association::{Origin, Snapshot, similarity};
    use crate::params::Params;
    use crate::world::MotorAction;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A random sensory part (12 channels, each lit with probability `density`) and drive
    /// part (4 drives in [−1, 1]).
    fn random_parts(rng: &mut ChaCha8Rng, density: f32) -> (Vec<f32>, Vec<f32>) {
        let s = (0..12)
            .map(|_| {
                if rng.random::<f32>() < density {
                    rng.random()
                } else {
                    0.0
                }
            })
            .collect();
        let d = (0..4).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
        (s, d)
    }

    fn random_db(n: usize, rng: &mut ChaCha8Rng) -> AssociationDb {
        let mut db = AssociationDb::new(12, 4, 0.7);
        let mut a = Vec::new();
        let emotions = [0.0; 8];
        for j in 0..n {
            let (s, d) = random_parts(rng, 0.4);
            db.build_anchor(&s, &d, &mut a);
            let snap = Snapshot {
                anchor: &a,
                action: MotorAction::ALL[j % 4],
                prime_drive: (j % 3) as u8,
                autonomic: rng.random::<f32>() * 2.0 - 1.0,
                emotions: &emotions,
            };
            let id = db.insert(
                &snap,
                rng.random::<f32>(),
                rng.random::<f32>() * 0.3,
                0,
                rng.random_range(0..3),
                Origin::Experience,
            );
            let _ = id;
        }
        db
    }

    /// The serial scan agrees with a brute-force reference on random data: candidates are the
    /// exact top-k of Eq. 16 under the filters, gut feel matches S3.3's normalised sum, and
    /// `nearest` matches the exact nearest scan.
    #[test]
    fn serial_scan_matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let decay = DecayTable::new(&Params::default());
        let mut scan = SerialScan::new();
        for round in 0..20 {
            let db = random_db(300 + 37 * round, &mut rng);
            let view = AssociationView::new(&db, &decay, 4, 2400);
            let (s, d) = random_parts(&mut rng, 0.5);
            let mut q = Vec::new();
            db.build_anchor(&s, &d, &mut q);
            // Gut feel.
            let got = scan.gut_feel(&view, &q[..12], 0.6);
            let (mut acc, mut wsum) = (0.0f32, 0.0f32);
            for j in 0..db.len() {
                let id = AssociationId(j as u32);
                if dot(&q[..12], &db.anchor(id)[..12]) / 0.7 >= 0.6 {
                    let f = view.impact(id);
                    acc += f * f * db.autonomic(id);
                    wsum += f;
                }
            }
            assert!((got - gut_feel_from_sums(acc, wsum)).abs() < 1e-4, "round {round}: GF");
            // Candidates for each prime-drive filter.
            for pd in [None, Some(0u8), Some(2)] {
                let query = ContextQuery {
                    anchor: &q,
                    prime_drive: pd,
                    cs_scale: 0.7,
                    min_impact: 0.05,
                    k: 10,
                };
                let mut out = Vec::new();
                scan.candidates(&view, &query, &mut out);
                let mut exact: Vec<(f32, u32)> = (0..db.len() as u32)
                    .filter_map(|j| {
                        let id = AssociationId(j);
                        let sim = similarity(&q, db.anchor(id));
                        let f = view.impact(id);
                        let ok = pd.is_none_or(|p| db.prime_drive(id) == p)
                            && f >= 0.05
                            && sim >= db.correlation_sensitivity(id) * 0.7;
                        ok.then_some((f * sim, j))
                    })
                    .collect();
                exact.sort_by(|a, b| b.0.total_cmp(&a.0));
                let mut got: Vec<u32> = out.iter().map(|i| i.0).collect();
                got.sort_unstable();
                let mut want: Vec<u32> = exact.iter().take(10).map(|e| e.1).collect();
                want.sort_unstable();
                assert_eq!(got, want, "round {round}, filter {pd:?}: exact top-10");
            }
            // Nearest for store-or-update.
            for (pd, act) in [(0u8, 0u8), (1, 1), (2, 3)] {
                assert_eq!(
                    scan.nearest(&view, &q, pd, act, 0.5),
                    exact_nearest(&view, &q, pd, act, 0.5),
                    "round {round}: nearest"
                );
            }
        }
    }

    /// The serial threading step returns the first association (in id order) with the best
    /// IF · sim to the seed's anchor under the filters, the seed itself excluded: the rows it
    /// scores four at a time give the answer of a row-by-row scan. Every anchor is stored twice,
    /// so best scores tie.
    #[test]
    fn serial_threading_step_is_the_first_best_by_if_times_sim() {
        let mut rng = ChaCha8Rng::seed_from_u64(33);
        let decay = DecayTable::new(&Params::default());
        let mut db = random_db(501, &mut rng);
        let copy: Vec<u32> = (0..db.len() as u32).step_by(7).collect();
        let mut a = Vec::new();
        for j in copy {
            let id = AssociationId(j);
            a.clear();
            a.extend_from_slice(db.anchor(id));
            let emotions = [0.0; 8];
            let snap = Snapshot {
                anchor: &a,
                action: db.action(id),
                prime_drive: db.prime_drive(id),
                autonomic: 0.0,
                emotions: &emotions,
            };
            let f = db.impact_written(id);
            db.insert(&snap, f, 0.0, 0, 0, Origin::Experience);
        }
        let view = AssociationView::new(&db, &decay, 0, 0);
        let mut scan = SerialScan::new();
        for round in 0..30u32 {
            let seed = AssociationId(rng.random_range(0..db.len() as u32));
            let pd = (round % 2 == 0).then_some((round % 3) as u8);
            let query = ContextQuery {
                anchor: db.anchor(seed),
                prime_drive: pd,
                cs_scale: 0.0,
                min_impact: 0.2,
                k: 1,
            };
            let mut want: Option<(f32, u32)> = None;
            for j in 0..db.len() as u32 {
                let id = AssociationId(j);
                let f = view.impact(id);
                if id == seed || pd.is_some_and(|p| db.prime_drive(id) != p) || f < 0.2 {
                    continue;
                }
                let score = f * dot(db.anchor(seed), db.anchor(id)).clamp(0.0, 1.0);
                if want.is_none_or(|(b, _)| score > b) {
                    want = Some((score, j));
                }
            }
            let mut got = Vec::new();
            scan.thread(&view, &[seed], &query, &mut got);
            assert_eq!(
                got,
                want.map(|w| AssociationId(w.1)).into_iter().collect::<Vec<_>>(),
                "round {round}"
            );
        }
    }

    /// Candidates come best first, ties to the lower id, whatever `k` (so the bound that skips
    /// rows never drops one that belongs): every row is stored twice, so the k-th place often
    /// falls inside a tied pair.
    #[test]
    fn candidates_are_ordered_and_ties_go_to_the_lower_id() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let decay = DecayTable::new(&Params::default());
        let mut db = AssociationDb::new(12, 4, 0.7);
        let (mut a, emotions) = (Vec::new(), [0.0; 8]);
        for j in 0..400 {
            let (s, d) = random_parts(&mut rng, 0.4);
            db.build_anchor(&s, &d, &mut a);
            let snap = Snapshot {
                anchor: &a,
                action: MotorAction::ALL[j % 4],
                prime_drive: (j % 2) as u8,
                autonomic: 0.0,
                emotions: &emotions,
            };
            let (f, cs) = (rng.random::<f32>(), rng.random::<f32>() * 0.3);
            for _ in 0..2 {
                db.insert(&snap, f, cs, 0, 0, Origin::Experience);
            }
        }
        let view = AssociationView::new(&db, &decay, 0, 0);
        let mut scan = SerialScan::new();
        for round in 0..10 {
            let (s, d) = random_parts(&mut rng, 0.5);
            let mut q = Vec::new();
            db.build_anchor(&s, &d, &mut q);
            for pd in [None, Some(1u8)] {
                // The reference computes each score as the scan does (sensory part, then the
                // drive part), so equal rows give bit-equal scores.
                let mut want: Vec<(f32, u32)> = (0..db.len() as u32)
                    .filter_map(|j| {
                        let id = AssociationId(j);
                        let r = db.anchor(id);
                        let sim = (dot(&q[..12], &r[..12]) + dot(&q[12..], &r[12..])).clamp(0.0, 1.0);
                        let f = view.impact(id);
                        let ok = pd.is_none_or(|p| db.prime_drive(id) == p)
                            && f >= 0.05
                            && sim >= db.correlation_sensitivity(id) * 0.5;
                        ok.then_some((f * sim + 0.0, j))
                    })
                    .collect();
                want.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
                for k in [1, 3, 7, 10, 25, 2000] {
                    let query = ContextQuery {
                        anchor: &q,
                        prime_drive: pd,
                        cs_scale: 0.5,
                        min_impact: 0.05,
                        k,
                    };
                    let mut out = Vec::new();
                    scan.candidates(&view, &query, &mut out);
                    let got: Vec<u32> = out.iter().map(|i| i.0).collect();
                    let want: Vec<u32> = want.iter().take(k).map(|e| e.1).collect();
                    assert_eq!(got, want, "round {round}, filter {pd:?}, k {k}");
                }
            }
        }
    }

    /// An anchor with no drive part (a database of zero drives) is still scanned: every row is
    /// a candidate, by its sensory similarity alone.
    #[test]
    fn candidates_without_a_drive_part() {
        let decay = DecayTable::new(&Params::default());
        let mut db = AssociationDb::new(3, 0, 1.0);
        let mut a = Vec::new();
        for (j, s) in [[1.0, 0.0, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, 1.0]].iter().enumerate() {
            db.build_anchor(s, &[], &mut a);
            let snap = Snapshot {
                anchor: &a,
                action: MotorAction::ALL[0],
                prime_drive: 0,
                autonomic: 0.0,
                emotions: &[],
            };
            db.insert(&snap, 0.5 + 0.1 * j as f32, 0.0, 0, 0, Origin::Experience);
        }
        let view = AssociationView::new(&db, &decay, 0, 0);
        let mut q = Vec::new();
        db.build_anchor(&[1.0, 0.0, 0.0], &[], &mut q);
        let query = ContextQuery {
            anchor: &q,
            prime_drive: Some(0),
            cs_scale: 1.0,
            min_impact: 0.0,
            k: 3,
        };
        let mut out = Vec::new();
        SerialScan::new().candidates(&view, &query, &mut out);
        assert_eq!(out, [AssociationId(0), AssociationId(1), AssociationId(2)]);
    }
}
