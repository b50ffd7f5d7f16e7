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
    /// A column-major copy of the anchors' sensory part (scratch, rebuilt from the database
    /// as it grows; anchors never change once stored). One query against many rows is then a
    /// sequence of vectorised axpy passes over the columns of the query's non-zero channels.
    columns: Vec<Vec<f32>>,
    /// Ids of the associations stored under each prime drive (scratch, like `columns`).
    by_prime: Vec<Vec<u32>>,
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
            }
            self.by_prime[pd].push(j as u32);
        }
    }

    /// Fill the cache: the sensory product of every association.
    fn fill(&mut self, view: &AssociationView<'_>, sensory_query: &[f32]) {
        let db = view.db();
        self.sync_columns(db);
        self.sensory_query.clear();
        self.sensory_query.extend_from_slice(sensory_query);
        self.sensory_dots.clear();
        self.sensory_dots.resize(db.len(), 0.0);
        // Blocks of rows small enough that their partial sums stay in L1 while every active
        // column streams past once.
        const BLOCK: usize = 1024;
        let active: Vec<(usize, f32)> = sensory_query
            .iter()
            .copied()
            .enumerate()
            .filter(|&(_, q)| q != 0.0)
            .collect();
        for (b, dots) in self.sensory_dots.chunks_mut(BLOCK).enumerate() {
            let start = b * BLOCK;
            for &(k, q) in &active {
                let col = &self.columns[k][start..start + dots.len()];
                for (s, &x) in dots.iter_mut().zip(col) {
                    *s += q * x;
                }
            }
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
        let (w, ws) = (db.width(), db.sensory_width());
        let (pds, cs, anchors) = (db.prime_drives_raw(), db.cs_raw(), db.anchors());
        let k = query.k.max(1);
        self.heap.clear();
        let mut worst = f32::NEG_INFINITY;
        let all = 0..self.sensory_dots.len() as u32;
        let subset: &[u32] = match query.prime_drive {
            Some(pd) => self.by_prime.get(pd as usize).map_or(&[], Vec::as_slice),
            None => &[],
        };
        let ids: Box<dyn Iterator<Item = u32> + '_> = if query.prime_drive.is_some() {
            Box::new(subset.iter().copied())
        } else {
            Box::new(all)
        };
        for j in ids {
            let j = j as usize;
            debug_assert!(query.prime_drive.is_none_or(|pd| pds[j] == pd));
            let f = view.impact(AssociationId(j as u32));
            if f < query.min_impact {
                continue;
            }
            let s =
                (self.sensory_dots[j] + dot(&query.anchor[ws..], &anchors[j * w + ws..(j + 1) * w])).clamp(0.0, 1.0);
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
        let (w, ws) = (db.width(), db.sensory_width());
        let (pds, acts, anchors) = (db.prime_drives_raw(), db.actions_raw(), db.anchors());
        let (_, _, modifiable) = db.impact_raw();
        // The drive part contributes at most 1 − λ_S: skip rows that cannot reach the bar.
        let reach = 1.0 - db.sensory_weight();
        let mut best: Option<(f32, u32)> = None;
        let subset = self.by_prime.get(prime_drive as usize).map_or(&[][..], Vec::as_slice);
        for &j in subset {
            let j = j as usize;
            let sd = self.sensory_dots[j];
            if sd + reach < min_similarity || pds[j] != prime_drive || acts[j] != action || !modifiable[j] {
                continue;
            }
            let s = sd + dot(&anchor[ws..], &anchors[j * w + ws..(j + 1) * w]);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::association::{Origin, Snapshot, similarity};
    use crate::params::Params;
    use crate::world::MotorAction;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_db(n: usize, rng: &mut ChaCha8Rng) -> AssociationDb {
        let mut db = AssociationDb::new(12, 4, 0.7);
        let mut a = Vec::new();
        let emotions = [0.0; 8];
        for j in 0..n {
            let s: Vec<f32> = (0..12)
                .map(|_| if rng.random::<f32>() < 0.4 { rng.random() } else { 0.0 })
                .collect();
            let d: Vec<f32> = (0..4).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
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
            let s: Vec<f32> = (0..12)
                .map(|_| if rng.random::<f32>() < 0.5 { rng.random() } else { 0.0 })
                .collect();
            let d: Vec<f32> = (0..4).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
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
}
