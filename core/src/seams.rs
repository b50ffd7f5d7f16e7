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

use crate::association::{AssociationDb, AssociationId, DecayTable, WriteCursor, dot, dot_each};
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
/// The scanner keeps a copy of the database laid out for its scans: one [`Partition`] per
/// prime drive, holding its rows in id order column by column, in bfloat16, with their IF
/// now. Every answer is still the exact one, computed from the database's f32 anchors: the
/// bf16 columns only *bound* each row's products, and a row is read exactly where the bound
/// cannot decide (see [`Slack`]). Within one cycle, [`GutFeel::gut_feel`] computes every
/// association's bounded sensory product once, partition by partition (testing the S-match
/// cut as each block is finished); [`CandidateRetrieval::candidates`] and `nearest` reuse
/// them when their query's sensory part is the same. The pass streams half the bytes of f32
/// columns, and at |𝒜| = 10⁵ in `xmmm run`'s scenario (`examples/scaling.rs`) it is still
/// most of the cycle (docs/benchmarks.md, tenth run).
#[derive(Debug, Default, Clone)]
pub struct SerialScan {
    sensory_query: Vec<f32>,
    /// The query's non-zero sensory channels (index, value), scratch of `fill`.
    active: Vec<(usize, f32)>,
    /// The bound on |bf16 product − exact product| of the sensory part for this query.
    sensory_slack: f32,
    /// The rows of each prime drive (a copy, extended as the database grows: anchors never
    /// change once stored, and IF changes are read from the database's write log).
    parts: Vec<Partition>,
    /// The largest Euclidean norm of a stored sensory part and drive part.
    norms: [f64; 2],
    /// What the partitions' IF are for: (decay period, β, where the write log stood).
    impact_for: Option<(u32, u32, WriteCursor)>,
    /// (len, period) the sensory products were computed for.
    cached_for: Option<(usize, u32)>,
    /// Every row's gut-feel terms now, (IF, IF²·AS) (S3.3), by id: kept with the
    /// partitions' IF (one per row of the database the copy holds).
    terms: Vec<(f32, f32)>,
    /// Gut-feel matches: one bit per id (scratch).
    match_bits: Vec<u64>,
    /// One block's rows within the slack of the S-match cut, by id (scratch).
    band: Vec<u32>,
    /// One block's score bounds and drive-part products, scratch of `candidates`.
    scores: Vec<f32>,
    drive_dots: Vec<f32>,
    top: TopK,
}

/// The rows stored under one prime drive, in id order.
#[derive(Debug, Default, Clone)]
struct Partition {
    ids: Vec<u32>,
    /// The sensory part in bf16 (its bits), one column per channel.
    sensory: Vec<Vec<u16>>,
    /// The drive part in bf16, one column per drive.
    drives: Vec<Vec<u16>>,
    /// IF now (S0 Eq. 15), as [`AssociationView::impact`] gives it.
    impact: Vec<f32>,
    /// This cycle's sensory products with the query, from the bf16 columns: each within
    /// [`SerialScan::sensory_slack`] of the exact one.
    dots: Vec<f32>,
}

/// A bf16 value as f32 (exact: bf16 is the top half of an f32).
#[inline]
fn widen(bits: u16) -> f32 {
    f32::from_bits(u32::from(bits) << 16)
}

/// An f32 rounded to the nearest bf16 (its bits).
fn narrow(x: f32) -> u16 {
    half::bf16::from_f32(x).to_bits()
}

/// How far a product taken from bf16 copies can lie from the exact f32 one.
///
/// A row `x` is stored rounded to nearest in bf16 (8 significant bits, so each value within
/// a relative 2⁻⁸), and both the bounded and the exact products are f32 sums of n terms, each
/// within γₙ = n·2⁻²⁴ (to first order) of the real sum of its terms. So
/// |Σ q·x̃ (f32) − Σ q·x (f32)| ≤ (2⁻⁸ + 2.02·γₙ)·Σ|q|·|x| ≤ (2⁻⁸ + 2.02·γₙ)·‖q‖·‖x‖, with
/// ‖x‖ at most the largest stored norm (Cauchy–Schwarz), plus what underflow can lose
/// (2⁻¹⁴⁹ per term). The slack is taken a little wider (1 %, and 10⁻⁶ for the roundings of
/// the comparisons that use it).
struct Slack;

impl Slack {
    fn of(query: impl IntoIterator<Item = f32>, row_norm: f64) -> f32 {
        let (mut n, mut norm2) = (0usize, 0.0f64);
        for q in query {
            if q != 0.0 {
                n += 1;
                norm2 += f64::from(q) * f64::from(q);
            }
        }
        let gamma = n as f64 * 2f64.powi(-24);
        let relative = 2f64.powi(-8) + 2.02 * gamma;
        (1.01 * relative * norm2.sqrt() * row_norm + n as f64 * 2f64.powi(-149) + 1e-6) as f32
    }
}

impl Partition {
    /// The bounded drive parts of rows `range` against `q` into `out`, one column at a time.
    fn drive_dots(&self, q: &[f32], range: std::ops::Range<usize>, out: &mut Vec<f32>) {
        out.clear();
        out.resize(range.len(), 0.0);
        for (col, &x) in self.drives.iter().zip(q) {
            for (s, &c) in out.iter_mut().zip(&col[range.clone()]) {
                *s += x * widen(c);
            }
        }
    }
}

/// A row's gut-feel terms from its IF and autonomic emotion: (IF, IF²·AS) (S3.3 normalised,
/// see [`gut_feel_from_sums`]).
#[inline]
fn gut_terms(impact: f32, autonomic: f32) -> (f32, f32) {
    (impact, impact * impact * autonomic)
}

/// The exact sensory product of an anchor row with the query's non-zero channels, summed in
/// index order from +0 (the operations of a column-by-column pass over f32 columns, whose
/// skipped zero channels would add ±0 and change no value).
#[inline]
fn exact_sensory(active: &[(usize, f32)], row: &[f32]) -> f32 {
    let mut s = 0.0f32;
    for &(k, q) in active {
        s += q * row[k];
    }
    s
}

/// The exact drive-part product of an anchor row, summed drive by drive: for fewer than 16
/// drives these are the operations of [`dot`] (its lanes hold one product each, and the zeros
/// it adds change no sum), so the value is `dot`'s.
#[inline]
fn exact_drive(q: &[f32], row: &[f32]) -> f32 {
    let mut s = 0.0f32;
    for (&x, &c) in q.iter().zip(row) {
        s += x * c;
    }
    s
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

    /// Append the kept (id, score) pairs to `out`, best first, and empty this.
    pub fn drain_scored_into(&mut self, out: &mut Vec<(u32, f32)>) {
        let mut kept = std::mem::take(&mut self.heap).into_sorted_vec();
        out.extend(kept.iter().map(|e| (e.id, e.score)));
        kept.clear();
        self.heap = BinaryHeap::from(kept);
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

    /// Where row `j` of the copy lies: (partition, position).
    fn locate(&self, db: &AssociationDb, j: u32) -> Option<(usize, usize)> {
        let p = *db.prime_drives_raw().get(j as usize)? as usize;
        let m = self.parts.get(p)?.ids.binary_search(&j).ok()?;
        Some((p, m))
    }

    /// Bring the copy up to date with the database: new rows, then IF now.
    fn sync(&mut self, view: &AssociationView<'_>) {
        let db = view.db();
        let (w, ws) = (db.width(), db.sensory_width());
        // The copy must be of this database: same width, not longer, and the same first and
        // last synced rows (to bf16; anchors never change once stored, so this detects a swap).
        // One gut-feel term is kept per synced row, so their count is the rows synced.
        let synced = self.terms.len();
        let same_row = |j: usize| {
            self.locate(db, j as u32).is_some_and(|(p, m)| {
                let part = &self.parts[p];
                let anchor = &db.anchors()[j * w..(j + 1) * w];
                part.sensory.iter().zip(&anchor[..ws]).all(|(c, &x)| c[m] == narrow(x))
                    && part.drives.iter().zip(&anchor[ws..]).all(|(c, &x)| c[m] == narrow(x))
            })
        };
        let shape_ok = self
            .parts
            .iter()
            .all(|p| p.sensory.len() == ws && p.drives.len() == w - ws);
        let stale = !shape_ok || synced > db.len() || (synced > 0 && !(same_row(0) && same_row(synced - 1)));
        if stale {
            self.parts.clear();
            self.norms = [0.0; 2];
            self.terms.clear();
            self.impact_for = None;
            self.cached_for = None;
        }
        let pds = db.prime_drives_raw();
        for (j, &p) in pds.iter().enumerate().skip(self.terms.len()) {
            let p = p as usize;
            if self.parts.len() <= p {
                self.parts.resize_with(p + 1, || Partition {
                    sensory: vec![Vec::new(); ws],
                    drives: vec![Vec::new(); w - ws],
                    ..Partition::default()
                });
            }
            let part = &mut self.parts[p];
            let anchor = &db.anchors()[j * w..(j + 1) * w];
            part.ids.push(j as u32);
            for (half, (cols, norm)) in [&anchor[..ws], &anchor[ws..]]
                .into_iter()
                .zip([&mut part.sensory, &mut part.drives].into_iter().zip(&mut self.norms))
            {
                let mut norm2 = 0.0f64;
                for (col, &x) in cols.iter_mut().zip(half) {
                    col.push(narrow(x));
                    norm2 += f64::from(x) * f64::from(x);
                }
                *norm = norm.max(norm2.sqrt());
            }
            let f = view.impact(AssociationId(j as u32));
            part.impact.push(f);
            self.terms.push(gut_terms(f, db.autonomic_raw()[j]));
        }
        self.sync_impact(view);
    }

    /// Make the partitions' IF (and the gut-feel terms) those of `view`: all of them again
    /// when the decay period (or the decay table) changed or the write log cannot say what
    /// was written, otherwise only the rows written since (the log has IF and AS writes).
    fn sync_impact(&mut self, view: &AssociationView<'_>) {
        let db = view.db();
        let autonomic = db.autonomic_raw();
        let now = (view.period(), view.decay().factor(1).to_bits(), db.write_cursor());
        let written = match self.impact_for {
            Some((period, beta, cursor)) if (period, beta) == (now.0, now.1) => db.writes_since(cursor),
            _ => None,
        };
        match written {
            Some(ids) => {
                for &j in ids {
                    if let Some((p, m)) = self.locate(db, j) {
                        let f = view.impact(AssociationId(j));
                        self.parts[p].impact[m] = f;
                        self.terms[j as usize] = gut_terms(f, autonomic[j as usize]);
                    }
                }
            }
            None => {
                for part in &mut self.parts {
                    for (f, &j) in part.impact.iter_mut().zip(&part.ids) {
                        *f = view.impact(AssociationId(j));
                        self.terms[j as usize] = gut_terms(*f, autonomic[j as usize]);
                    }
                }
            }
        }
        self.impact_for = Some(now);
    }

    /// Fill the cache: the bounded sensory product of every association.
    ///
    /// Blocks of rows small enough that their partial sums stay in L1 while every active column
    /// streams past once (the query's non-zero channels, in index order). Spreading the blocks
    /// over rayon's pool was measured slower here (two vCPUs, the pass bound by memory: 1,650
    /// against 1,923 cycles/s at |𝒜| = 10⁵), so the per-cycle pass stays on one thread; the
    /// benchmark's all-cores figures run queries in parallel instead.
    fn fill(&mut self, view: &AssociationView<'_>, sensory_query: &[f32]) {
        self.fill_then(view, sensory_query, |_, _, _, _, _| {});
    }

    /// [`Self::fill`], handing each finished block (its partition, first position, bounded
    /// products, the query's active channels and the products' slack) to `then` while the
    /// block is still in L1.
    fn fill_then(
        &mut self,
        view: &AssociationView<'_>,
        sensory_query: &[f32],
        mut then: impl FnMut(&Partition, usize, &[f32], &[(usize, f32)], f32),
    ) {
        const BLOCK: usize = 1024;
        self.sync(view);
        self.sensory_query.clear();
        self.sensory_query.extend_from_slice(sensory_query);
        self.active.clear();
        self.active
            .extend(sensory_query.iter().copied().enumerate().filter(|&(_, q)| q != 0.0));
        self.sensory_slack = Slack::of(sensory_query.iter().copied(), self.norms[0]);
        let (active, slack) = (&self.active, self.sensory_slack);
        for part in &mut self.parts {
            // Every element is written below, so stale values are never read.
            let mut dots = std::mem::take(&mut part.dots);
            dots.resize(part.ids.len(), 0.0);
            for (b, block) in dots.chunks_mut(BLOCK).enumerate() {
                let start = b * BLOCK;
                // Channel by channel in index order, two to a pass over the block (the same
                // additions in the same order, with half the reads and writes of the sums).
                let len = block.len();
                let col = |k: usize| &part.sensory[k][start..start + len];
                let (first, rest) = active.split_first().map_or((None, &[][..]), |(f, r)| (Some(f), r));
                match first {
                    Some(&(k, q)) => {
                        for (s, &x) in block.iter_mut().zip(col(k)) {
                            *s = q * widen(x);
                        }
                    }
                    None => block.fill(0.0),
                }
                let mut pairs = rest.chunks_exact(2);
                for pair in &mut pairs {
                    let ((k1, q1), (k2, q2)) = (pair[0], pair[1]);
                    for ((s, &x1), &x2) in block.iter_mut().zip(col(k1)).zip(col(k2)) {
                        *s = (*s + q1 * widen(x1)) + q2 * widen(x2);
                    }
                }
                for &(k, q) in pairs.remainder() {
                    for (s, &x) in block.iter_mut().zip(col(k)) {
                        *s += q * widen(x);
                    }
                }
                then(part, start, block, active, slack);
            }
            part.dots = dots;
        }
        self.cached_for = Some((view.len(), view.period()));
    }

    /// Make sure the cache serves `anchor`, computing it if not; the IF are brought up to date
    /// either way.
    fn ensure(&mut self, view: &AssociationView<'_>, anchor: &[f32]) {
        if self.cache_serves(view, anchor) {
            self.sync_impact(view);
        } else {
            let ws = view.db().sensory_width();
            self.fill(view, &anchor[..ws]);
        }
    }
}

impl GutFeel for SerialScan {
    fn gut_feel(&mut self, view: &AssociationView<'_>, sensory_query: &[f32], threshold: f32) -> f32 {
        let db = view.db();
        let cut = threshold * db.sensory_weight().max(1e-12);
        let (w, anchors) = (db.width(), db.anchors());
        // Where few rows can match (0.6 % in `examples/scaling.rs` at 10⁵), each chunk of 16
        // is first tested at once (a vectorised comparison) and only a chunk holding a
        // possible match is walked. A row whose bounded product is beyond the slack on
        // either side of the cut is decided by it; one within the slack is computed exactly.
        // The matches are summed in id order, in f64 (an f32 running sum over 10⁷ matches
        // drifts by ~10⁻², measured against two f64 planes, spec-notes §29); the partitions
        // interleave in id order, so each match is marked in a bitmap over the ids with its
        // terms beside it, and the set bits are then read in order.
        const CHUNK: usize = 16;
        let mut bits = std::mem::take(&mut self.match_bits);
        bits.clear();
        bits.resize(db.len().div_ceil(64), 0);
        let ws = db.sensory_width();
        // The rows within the slack of a block are read after it, together: their anchor rows
        // are far apart in memory, and reads that do not wait on one another's branches
        // overlap.
        let mut band = std::mem::take(&mut self.band);
        self.fill_then(view, sensory_query, |part, start, dots, active, slack| {
            let (maybe, sure) = (cut - slack, cut + slack);
            band.clear();
            for (c, chunk) in dots.chunks(CHUNK).enumerate() {
                if !chunk.iter().fold(false, |any, &s| any | (s >= maybe)) {
                    continue;
                }
                let at = start + c * CHUNK;
                for (m, &s) in (at..).zip(chunk) {
                    if s < maybe {
                        continue;
                    }
                    let j = part.ids[m];
                    if s < sure {
                        band.push(j);
                    } else {
                        bits[j as usize / 64] |= 1 << (j % 64);
                    }
                }
            }
            for &j in &band {
                let j = j as usize;
                // Sensory similarity alone: cos(S, S′) = (√λ·Ŝ)·(√λ·Ŝ′) / λ.
                let matched = exact_sensory(active, &anchors[j * w..j * w + ws]) >= cut;
                bits[j / 64] |= u64::from(matched) << (j % 64);
            }
        });
        let (mut acc, mut weight) = (0.0f64, 0.0f64);
        for (word_at, &word) in bits.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                let (f, term) = self.terms[word_at * 64 + rest.trailing_zeros() as usize];
                acc += f64::from(term);
                weight += f64::from(f);
                rest &= rest - 1;
            }
        }
        (self.match_bits, self.band) = (bits, band);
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
    /// Rows are visited partition by partition (one prime drive at a time), in blocks. The
    /// kept set does not depend on the visiting order (see [`TopK`]), so this is the same
    /// answer as a scan in id order. A block's bounded drive parts are summed column by
    /// column and its score bounds IF · min(1, bounded sim + slack) computed together
    /// (vectorised streams); each chunk of 16 is then tested at once against the worst kept
    /// score as it stood at the block's start (it only rises, so a row below it is never
    /// kept), and only a chunk with a row through is walked: a row whose bound reaches the
    /// current floor has its similarity computed exactly from its anchor, its CS read, and is
    /// offered. About k·ln(n/k) rows of a random order ever enter the top k, so few are read.
    fn candidates(
        &mut self,
        view: &AssociationView<'_>,
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) -> Recall {
        const ROWS: usize = 256;
        const CHUNK: usize = 16;
        self.ensure(view, query.anchor);
        let db = view.db();
        let (w, ws) = (db.width(), db.sensory_width());
        let (anchors, cs) = (db.anchors(), db.cs_raw());
        let k = query.k.max(1);
        let q = &query.anchor[ws..];
        let slack = self.sensory_slack + Slack::of(q.iter().copied(), self.norms[1]);
        let active = &self.active;
        let (top, scores, drive_dots) = (&mut self.top, &mut self.scores, &mut self.drive_dots);
        top.reset(k);
        let n = self.parts.len();
        let partitions = match query.prime_drive {
            Some(pd) => (pd as usize).min(n)..(pd as usize + 1).min(n),
            None => 0..n,
        };
        let min_impact = query.min_impact;
        for part in &self.parts[partitions] {
            for start in (0..part.ids.len()).step_by(ROWS) {
                let range = start..(start + ROWS).min(part.ids.len());
                let (impact, dots) = (&part.impact[range.clone()], &part.dots[range.clone()]);
                part.drive_dots(q, range.clone(), drive_dots);
                scores.clear();
                scores.extend(
                    impact
                        .iter()
                        .zip(dots.iter().zip(drive_dots.iter()))
                        .map(|(&f, (&sd, &dd))| f * (sd + dd + slack).clamp(0.0, 1.0)),
                );
                let floor = top.floor();
                for (c, chunk) in scores.chunks(CHUNK).enumerate() {
                    let at = c * CHUNK;
                    let through = impact[at..]
                        .iter()
                        .zip(chunk)
                        .fold(false, |any, (&f, &v)| any | !(f < min_impact || v < floor));
                    if !through {
                        continue;
                    }
                    for (i, &v) in (at..).zip(chunk) {
                        if impact[i] < min_impact || v < top.floor() {
                            continue;
                        }
                        let j = part.ids[start + i];
                        let row = &anchors[j as usize * w..(j as usize + 1) * w];
                        let s = (exact_sensory(active, &row[..ws]) + exact_drive(q, &row[ws..])).clamp(0.0, 1.0);
                        if s >= cs[j as usize] * query.cs_scale {
                            top.offer(j, impact[i] * s);
                        }
                    }
                }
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
        let (anchors, acts) = (db.anchors(), db.actions_raw());
        let (_, _, modifiable) = db.impact_raw();
        // The drive part contributes at most 1 − λ_S: skip rows that cannot reach the bar.
        let reach = 1.0 - db.sensory_weight() + self.sensory_slack;
        let mut best: Option<(f32, u32)> = None;
        let part = self.parts.get(prime_drive as usize)?;
        for (&j, &sd) in part.ids.iter().zip(&part.dots) {
            let i = j as usize;
            if sd + reach < min_similarity || acts[i] != action || !modifiable[i] {
                continue;
            }
            let row = &anchors[i * w..(i + 1) * w];
            let s = exact_sensory(&self.active, &row[..ws]) + exact_drive(&anchor[ws..], &row[ws..]);
            if s >= min_similarity && best.is_none_or(|(b, _)| s > b) {
                best = Some((s, j));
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

    /// The exact top `query.k` ids by IF · sim under the query's filters, by brute force: best
    /// first, ties to the lower id.
    fn brute_top_k(view: &AssociationView<'_>, query: &ContextQuery<'_>) -> Vec<u32> {
        let db = view.db();
        let mut exact: Vec<(f32, u32)> = (0..db.len() as u32)
            .filter_map(|j| {
                let id = AssociationId(j);
                let sim = similarity(query.anchor, db.anchor(id));
                let f = view.impact(id);
                let ok = query.prime_drive.is_none_or(|p| db.prime_drive(id) == p)
                    && f >= query.min_impact
                    && sim >= db.correlation_sensitivity(id) * query.cs_scale;
                ok.then_some((f * sim, j))
            })
            .collect();
        exact.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        exact.iter().take(query.k).map(|e| e.1).collect()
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
                let mut got: Vec<u32> = out.iter().map(|i| i.0).collect();
                got.sort_unstable();
                let mut want = brute_top_k(&view, &query);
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

    /// The bf16 columns' products lie within the slack of the exact ones, for every row of
    /// random databases (dense and sparse, with unnormalised queries), and the slack is not
    /// loose by orders of magnitude (it is what keeps the exact reads few).
    #[test]
    fn bounded_products_lie_within_the_slack() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let decay = DecayTable::new(&Params::default());
        let mut worst = 0.0f32;
        for round in 0..12 {
            let db = random_db(500, &mut rng);
            let view = AssociationView::new(&db, &decay, 0, 0);
            let density = [0.1f32, 0.5, 1.0][round % 3];
            let (s, _) = random_parts(&mut rng, density);
            let scale = [1.0f32, 0.2, 3.0][round / 4];
            let q: Vec<f32> = s.iter().map(|v| v * scale).collect();
            let mut scan = SerialScan::new();
            scan.fill(&view, &q);
            let slack = scan.sensory_slack;
            let (w, ws) = (db.width(), db.sensory_width());
            for part in &scan.parts {
                for (&j, &bounded) in part.ids.iter().zip(&part.dots) {
                    let row = &db.anchors()[j as usize * w..j as usize * w + ws];
                    let exact = exact_sensory(&scan.active, row);
                    assert!(
                        (bounded - exact).abs() <= slack,
                        "round {round}, row {j}: {bounded} against {exact}, slack {slack}"
                    );
                    worst = worst.max((bounded - exact).abs() / slack);
                }
            }
        }
        assert!(worst > 0.01, "the largest error is {worst} of the slack");
    }

    /// One scanner over one database that grows, has IF written and decays between queries
    /// (its copy follows by appending rows, reading the write log and recomputing IF when the
    /// period turns), and is queried twice within a cycle after IF writes: every answer is
    /// the brute-force one, and the gut feel is bit-identical to a row-by-row sum in id order.
    #[test]
    fn serial_scan_follows_a_growing_database() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let decay = DecayTable::new(&Params::default());
        let mut scan = SerialScan::new();
        let mut db = AssociationDb::new(12, 4, 0.7);
        let (mut a, emotions) = (Vec::new(), [0.0; 8]);
        for round in 0..24u32 {
            let period = round / 3;
            for _ in 0..60 {
                let (s, d) = random_parts(&mut rng, 0.4);
                db.build_anchor(&s, &d, &mut a);
                let snap = Snapshot {
                    anchor: &a,
                    action: MotorAction::ALL[rng.random_range(0..4)],
                    prime_drive: rng.random_range(0..3),
                    autonomic: rng.random::<f32>() * 2.0 - 1.0,
                    emotions: &emotions,
                };
                let impact = rng.random::<f32>() * 0.2;
                db.insert(&snap, impact, rng.random::<f32>() * 0.3, 0, period, Origin::Experience);
            }
            let (s, d) = random_parts(&mut rng, 0.5);
            let mut q = Vec::new();
            db.build_anchor(&s, &d, &mut q);
            for pass in 0..2 {
                if pass == 1 {
                    for _ in 0..25 {
                        let id = AssociationId(rng.random_range(0..db.len() as u32));
                        db.reinforce(id, rng.random(), 0.5, &decay, period);
                    }
                }
                let view = AssociationView::new(&db, &decay, period, u64::from(round));
                let got = scan.gut_feel(&view, &q[..12], 0.6);
                let cut = 0.6 * db.sensory_weight();
                let (mut acc, mut weight) = (0.0f64, 0.0f64);
                for j in 0..db.len() {
                    let id = AssociationId(j as u32);
                    if dot(&q[..12], &db.anchor(id)[..12]) >= cut {
                        let f = view.impact(id);
                        acc += f64::from(f * f * db.autonomic(id));
                        weight += f64::from(f);
                    }
                }
                let want = gut_feel_from_sums(acc as f32, weight as f32);
                assert_eq!(got.to_bits(), want.to_bits(), "round {round}, pass {pass}: GF");
                for pd in [None, Some(1u8), Some(7)] {
                    let query = ContextQuery {
                        anchor: &q,
                        prime_drive: pd,
                        cs_scale: 0.5,
                        min_impact: 0.05,
                        k: 10,
                    };
                    let mut out = Vec::new();
                    scan.candidates(&view, &query, &mut out);
                    let want = brute_top_k(&view, &query);
                    let got: Vec<u32> = out.iter().map(|i| i.0).collect();
                    assert_eq!(got, want, "round {round}, pass {pass}, filter {pd:?}: exact top-10");
                }
                for (pd, act) in [(0u8, 0u8), (1, 1), (2, 3), (9, 0)] {
                    assert_eq!(
                        scan.nearest(&view, &q, pd, act, 0.3),
                        exact_nearest(&view, &q, pd, act, 0.3),
                        "round {round}, pass {pass}: nearest"
                    );
                }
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
