//! The S-match index: the serial gut feel, exactly, without visiting every association.
//!
//! The serial gut feel (S3.3 normalised, spec-notes §5; [`xmmm_core::seams::SerialScan`]) is
//!
//! ```text
//! GF = Σ_{j: s_j ≥ cut} IF_j · (IF_j · AS_j)  /  Σ_{j: s_j ≥ cut} IF_j,     s_j = q · x_j
//! ```
//!
//! over the sensory parts `x_j = √λ_S·Ŝ_j` of every association, with `cut = s·λ_S` for the
//! S-match threshold `s`. The S-match is a spherical cap around the query, so this plane groups
//! the sensory keys into small cones and keeps, per cone, the two sums that GF needs. A query
//! then decides per cone, from the cone's axis and angular radius alone, whether every member
//! is in the cap (add the cone's sums), none is (skip it), or the cap's edge cuts it (score
//! those members, and re-score the few near the cut exactly as the serial scan does). Its cost
//! is the number of cones plus the members of the cones the edge cuts, and it is the same sum
//! (spec-notes §29). How many members the edge cuts depends on the data: on the benchmark's
//! experience-shaped data it is 10–12 % of |A| at every size, so there the index is a
//! constant factor on the serial pass, not a change of order.
//!
//! # What is kept, and how it stays exact
//!
//! - **Cones** (leader clustering, append-only like the anchors): a new key joins the cone
//!   whose axis is nearest, if within [`SMatchConfig::radius`], and otherwise starts a cone of
//!   its own, up to [`SMatchConfig::max_clusters`] (past that it joins the nearest and the
//!   cone's radius grows). An axis starts as its first key's direction and moves to the
//!   members' mean direction each time the cone reaches 2ⁿ ≥ 16 members (the radius then
//!   recomputed over them; O(1) per row amortised). A cone records the largest angle between
//!   its axis and a member (by Kahan's `2·atan2(|x̂ − u|, |x̂ + u|)`, accurate at every angle)
//!   and its members' smallest and largest key norm. Keys that are exactly zero (`s_j = 0`
//!   for any query) form a cone of their own.
//! - **Sums**: per cone, `Σ f_j` and `Σ f_j²·AS_j`, where `f_j` is the association's IF taken
//!   to a reference decay period R: IF at period P is `β^(P−R)·f_j` (S0 Eq. 15), so one factor
//!   per query brings every decaying term to now. Non-modifiable associations do not decay and
//!   have sums of their own. Each association's own two terms are kept (f32) so that a write
//!   can take the old ones out before it puts the new ones in.
//! - **Writes**: the database's write log ([`AssociationDb::writes_since`]) lists every IF and
//!   autonomic-emotion write since the last query; those associations' terms are recomputed.
//!   A log this plane cannot read (another database) rebuilds everything.
//! - **The reference period** moves to the query's period when the query is more than
//!   `L` periods after it (`β^L` ≥ 10⁻⁴, so the terms stay within 10⁴ of the IF) or before it:
//!   every term is recomputed then, O(|A|) once every `L` decay periods (455 periods, 273,000
//!   cycles, with the default β = 0.98 and period of 600 cycles).
//!
//! A cone is "in" when the smallest `s_j` its geometry allows is at least `cut` plus a slack
//! that covers the f32 rounding of the serial inner product (`(ws + 8)·1.2·10⁻⁷·|q|·|x|`) and
//! of the angles (10⁻⁵ rad), "out" when the largest is below `cut` less the slack, and cut
//! otherwise. A cut cone's members are scored from codes: each member's key is held as its
//! difference from the cone's first key (the *leader*, kept in f32), one i8 per channel times
//! a per-member scale (blocks of 16, column-major, only the query's active channels are
//! read), so s_j = q·leader + scale_j·Σ q_k·code_jk within ½·scale_j·Σ|q_k|. The differences
//! are small (a cone is narrow), so this is tighter than an f16 key (`2⁻¹¹·|q|·|x|`) in half
//! its bytes. A member whose estimate is within that bound (plus rounding) of the cut is
//! re-scored from its anchor row with the serial scan's own f32 sum, in its order, so it is
//! in the cap exactly when the serial scan says so. Cut cones holding 32,768 rows or more are scored on every
//! core, their partial sums added in the cones' order (the result does not depend on the
//! thread count). GF differs from the serial value only by the rounding of the sums (both in
//! f64, over cones here, in id order there) and of `β^(P−R)·β^(R−p)` against `β^(P−p)`
//! (relative 10⁻⁶): the tests hold it within 10⁻⁴, and on the benchmark's queries the two are
//! equal in f32.
//!
//! Nothing here writes to the database.

use rayon::prelude::*;
use xmmm_core::association::{AssociationDb, AssociationId, DecayTable, WriteCursor, dot_each};
use xmmm_core::seams::{AssociationView, GutFeel, gut_feel_from_sums};

/// The S-match index's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SMatchConfig {
    /// A new key joins the nearest cone whose axis is within this angle (radians).
    pub radius: f32,
    /// At most this many cones; past it a key joins the nearest one.
    pub max_clusters: usize,
}

impl Default for SMatchConfig {
    fn default() -> Self {
        Self {
            radius: 0.05,
            max_clusters: 4096,
        }
    }
}

/// What the index did, summed over its queries.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SMatchStats {
    /// Queries answered.
    pub queries: u64,
    /// Cones wholly inside the S-match cap (their sums added).
    pub cones_in: u64,
    /// Cones wholly outside it (skipped).
    pub cones_out: u64,
    /// Cones the cap's edge cut (their members scanned).
    pub cones_scanned: u64,
    /// Members of cut cones whose similarity was estimated (from their codes).
    pub rows_scanned: u64,
    /// Of those, the ones so close to the cut that their anchor row was read for the serial
    /// scan's exact sum.
    pub rows_exact: u64,
    /// Full recomputations of every term (the first sync, a new reference period, or a log
    /// that could not be read).
    pub rebuilds: u64,
}

/// The number of decay periods after which the reference period moves, for this table.
const TERM_RANGE: f32 = 1e-4;
/// New rows past this many are assigned to cones in parallel blocks.
const BULK: usize = 256;
/// Cut cones holding at least this many rows in all are scored on every core.
const PARALLEL_ROWS: usize = 32_768;
/// Members per key block of a cone (one AVX-512 register of f32).
const SCAN_ROWS: usize = 16;
/// A cone's axis moves to its members' mean when it reaches 2ⁿ members, from this size on.
const RECENTRE_FROM: usize = 16;
/// Key blocks per piece of work when cut cones are scored on every core.
const PIECE_BLOCKS: usize = 128;
/// Angle slack (radians) for the rounding of axis and member angles.
const ANGLE_SLACK: f64 = 1e-5;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Sums {
    /// Σ f_j, Σ f_j²·AS_j of decaying members (at the reference period).
    decaying: [f64; 2],
    /// The same of members whose IF does not decay now (non-modifiable, or written after the
    /// query's period).
    fixed: [f64; 2],
}

#[derive(Debug, Clone, Default)]
struct Cone {
    /// Largest angle between the axis and a member's direction (radians, slack included).
    radius: f64,
    /// cos and sin of `radius` + [`ANGLE_SLACK`] (at most π).
    trig: [f64; 2],
    /// Smallest and largest member key norm.
    norm: [f32; 2],
    /// The first member's key (f32): every member's key is coded as its difference from it.
    leader: Vec<f32>,
    /// Per member, in the order they joined: its id, its key's difference from the leader
    /// (`scale · code`, codes in i8; blocks of [`SCAN_ROWS`] members, column-major within a
    /// block, the last block zero-padded), the scale, its two terms and how they enter the
    /// sums.
    ids: Vec<u32>,
    codes: Vec<i8>,
    scales: Vec<f32>,
    terms: Vec<[f32; 2]>,
    kinds: Vec<Kind>,
    sums: Sums,
}

/// How a row's terms enter the sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Kind {
    Decaying,
    Fixed,
}

/// Plane 2, exact: GF from cones of sensory keys (see the module doc).
#[derive(Debug, Clone, Default)]
pub struct SMatchIndex {
    config: SMatchConfig,
    width: usize,
    /// Rows assigned to cones.
    synced: usize,
    cursor: Option<WriteCursor>,
    /// The reference decay period R, and the (β, L) it was taken with.
    reference: u32,
    decay_key: Option<(u32, u32)>,
    /// Cone axes, row-major unit vectors.
    axes: Vec<f32>,
    cones: Vec<Cone>,
    /// Rows whose key is zero.
    zero: Cone,
    /// Per row: its cone (`ZERO`: the zero cone) and its place there.
    cone_of: Vec<u32>,
    slot: Vec<u32>,
    /// Modifiable rows held as fixed because they were written after the query's period.
    future: usize,
    stats: SMatchStats,
    unit: Vec<f32>,
    active: Vec<(usize, f32)>,
    scan: Vec<usize>,
}

const ZERO: u32 = u32::MAX;

/// The angle between unit vectors `a` and `b`, by Kahan's formula (accurate at every angle).
fn angle(a: &[f32], b: &[f32]) -> f64 {
    let (mut minus, mut plus) = (0.0f64, 0.0f64);
    for (&x, &y) in a.iter().zip(b) {
        let (x, y) = (f64::from(x), f64::from(y));
        minus += (x - y) * (x - y);
        plus += (x + y) * (x + y);
    }
    2.0 * minus.sqrt().atan2(plus.sqrt())
}

fn norm(x: &[f32]) -> f64 {
    x.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt()
}

impl SMatchIndex {
    /// An index with `config`.
    pub fn new(config: SMatchConfig) -> Self {
        Self {
            config,
            ..Self::default()
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SMatchConfig {
        &self.config
    }

    /// What it did so far.
    pub fn stats(&self) -> SMatchStats {
        self.stats
    }

    /// Number of cones (the zero-key cone not counted).
    pub fn cones(&self) -> usize {
        self.cones.len()
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.synced
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.synced == 0
    }

    /// Bytes this index holds: per row its cone and place (8 B), id (4 B), key code (1 B per
    /// sensory channel) and scale (4 B), terms (8 B) and kind (1 B); and per cone its axis and
    /// leader key (f32).
    pub fn bytes(&self) -> usize {
        let per_row = 8 + 4 + self.width + 4 + 8 + 1;
        self.synced * per_row + 2 * self.axes.len() * 4 + (self.cones.len() + 1) * std::mem::size_of::<Cone>()
    }

    fn reset(&mut self, width: usize) {
        *self = Self {
            config: self.config,
            width,
            stats: self.stats,
            ..Self::default()
        };
    }

    /// The largest L with β^L ≥ [`TERM_RANGE`] (0 if β^1 is already below it).
    fn term_periods(decay: &DecayTable) -> u32 {
        let mut n = 0u32;
        while n < u16::MAX as u32 && decay.factor(n + 1) >= TERM_RANGE {
            n += 1;
        }
        n
    }

    /// Row `j`'s terms at reference `r` for a query at period `p_now`, and how they enter.
    fn term(db: &AssociationDb, decay: &DecayTable, j: usize, r: u32, p_now: u32) -> ([f32; 2], Kind) {
        let (impact, written, modifiable) = db.impact_raw();
        let (w, a, p) = (impact[j], db.autonomic_raw()[j], written[j]);
        if !modifiable[j] || p > p_now {
            // The serial IF is the written one: no decay yet (saturating period difference).
            return ([w, w * w * a], Kind::Fixed);
        }
        let f = if p <= r {
            w * decay.factor(r - p)
        } else {
            w / decay.factor(p - r)
        };
        ([f, f * f * a], Kind::Decaying)
    }

    fn add(sums: &mut Sums, t: [f32; 2], kind: Kind, sign: f64) {
        let s = match kind {
            Kind::Decaying => &mut sums.decaying,
            Kind::Fixed => &mut sums.fixed,
        };
        s[0] += sign * f64::from(t[0]);
        s[1] += sign * f64::from(t[1]);
    }

    fn is_future(db: &AssociationDb, j: usize, kind: Kind) -> usize {
        usize::from(kind == Kind::Fixed && db.is_modifiable(AssociationId(j as u32)))
    }

    /// Set row `j`'s terms (recomputed) and move the difference into its cone's sums.
    fn refresh(&mut self, db: &AssociationDb, decay: &DecayTable, j: usize, p_now: u32, had: bool) {
        let (new, kind) = Self::term(db, decay, j, self.reference, p_now);
        let i = self.slot[j] as usize;
        let cone = match self.cone_of[j] {
            ZERO => &mut self.zero,
            c => &mut self.cones[c as usize],
        };
        if had {
            let old_kind = cone.kinds[i];
            Self::add(&mut cone.sums, cone.terms[i], old_kind, -1.0);
            self.future -= Self::is_future(db, j, old_kind);
        }
        Self::add(&mut cone.sums, new, kind, 1.0);
        self.future += Self::is_future(db, j, kind);
        cone.terms[i] = new;
        cone.kinds[i] = kind;
    }

    /// Every term and sum from scratch, at reference `r`.
    fn rebuild_sums(&mut self, db: &AssociationDb, decay: &DecayTable, r: u32, p_now: u32) {
        self.reference = r;
        self.future = 0;
        for cone in self.cones.iter_mut().chain(std::iter::once(&mut self.zero)) {
            cone.sums = Sums::default();
        }
        for j in 0..self.synced {
            self.refresh(db, decay, j, p_now, false);
        }
        self.stats.rebuilds += 1;
    }

    /// The nearest axis among `axes` (`width` each) to the unit vector `x`, and its cosine.
    fn nearest_axis(axes: &[f32], width: usize, x: &[f32]) -> Option<(usize, f32)> {
        let mut best: Option<(usize, f32)> = None;
        dot_each(
            x,
            (0..axes.len() / width.max(1)).map(|c| (c, ())),
            |c| &axes[c * width..(c + 1) * width],
            |c, (), d| {
                if best.is_none_or(|(_, b)| d > b) {
                    best = Some((c, d));
                }
            },
        );
        best
    }

    /// Move cone `c`'s axis to its members' mean direction and take its radius anew: the
    /// first key, where the axis starts, lies off its cluster's centre, so the mean gives the
    /// same members a narrower cone (fewer cones cut by a cap's edge). Done each time a cone
    /// doubles, O(1) per row amortised.
    fn recentre(&mut self, db: &AssociationDb, c: usize) {
        let (w, ws) = (db.width(), self.width);
        let unit = |j: u32, out: &mut Vec<f32>| {
            let x = &db.anchors()[j as usize * w..j as usize * w + ws];
            let m = norm(x);
            out.clear();
            out.extend(x.iter().map(|&v| (f64::from(v) / m) as f32));
        };
        let mut x = Vec::with_capacity(ws);
        let mut mean = vec![0.0f64; ws];
        for &j in &self.cones[c].ids {
            unit(j, &mut x);
            for (s, &v) in mean.iter_mut().zip(&x) {
                *s += f64::from(v);
            }
        }
        let length = mean.iter().map(|v| v * v).sum::<f64>().sqrt();
        if length == 0.0 {
            return;
        }
        let axis: Vec<f32> = mean.iter().map(|&v| (v / length) as f32).collect();
        let mut radius = 0.0f64;
        for &j in &self.cones[c].ids {
            unit(j, &mut x);
            radius = radius.max(angle(&x, &axis) + 1e-6);
        }
        self.axes[c * ws..(c + 1) * ws].copy_from_slice(&axis);
        let cone = &mut self.cones[c];
        cone.radius = radius;
        let r = (radius + ANGLE_SLACK).min(std::f64::consts::PI);
        cone.trig = [r.cos(), r.sin()];
    }

    /// Assign rows `synced..db.len()` to cones and add their terms.
    fn append(&mut self, db: &AssociationDb, decay: &DecayTable, p_now: u32) {
        let (n, w, ws) = (db.len(), db.width(), self.width);
        let cos_radius = f64::from(self.config.radius).cos() as f32;
        let max = self.config.max_clusters.max(1);
        self.cone_of.reserve(n - self.synced);
        self.slot.reserve(n - self.synced);
        let mut units: Vec<f32> = Vec::new();
        let mut start = self.synced;
        while start < n {
            let end = (start + BULK * 16).min(n);
            // Unit keys of the block, and each one's nearest axis among those existing now
            // (in parallel; the result does not depend on the thread count).
            units.clear();
            let mut norms = Vec::with_capacity(end - start);
            for j in start..end {
                let x = &db.anchors()[j * w..j * w + ws];
                let m = norm(x);
                norms.push(m);
                units.extend(x.iter().map(|&v| if m > 0.0 { (f64::from(v) / m) as f32 } else { 0.0 }));
            }
            let existing = self.cones.len();
            let axes = &self.axes[..existing * ws];
            let near: Vec<Option<(usize, f32)>> = if end - start > BULK && existing > 0 {
                units
                    .par_chunks(ws.max(1))
                    .map(|x| Self::nearest_axis(axes, ws, x))
                    .collect()
            } else {
                units
                    .chunks(ws.max(1))
                    .map(|x| Self::nearest_axis(axes, ws, x))
                    .collect()
            };
            for (i, j) in (start..end).enumerate() {
                let m = norms[i];
                let key = &db.anchors()[j * w..j * w + ws];
                let c = if m == 0.0 {
                    ZERO
                } else {
                    let x = &units[i * ws..(i + 1) * ws];
                    // Axes made earlier in this block were not in the parallel pass.
                    let mut best = near[i];
                    if let Some((c, d)) = Self::nearest_axis(&self.axes[existing * ws..], ws, x)
                        && best.is_none_or(|(_, b)| d > b)
                    {
                        best = Some((c + existing, d));
                    }
                    let c = match best {
                        Some((c, d)) if d >= cos_radius || self.cones.len() >= max => c,
                        _ => {
                            self.axes.extend_from_slice(x);
                            self.cones.push(Cone {
                                norm: [m as f32, m as f32],
                                leader: key.to_vec(),
                                ..Cone::default()
                            });
                            self.cones.len() - 1
                        }
                    };
                    let theta = angle(x, &self.axes[c * ws..(c + 1) * ws]);
                    let cone = &mut self.cones[c];
                    cone.radius = cone.radius.max(theta + 1e-6);
                    let r = (cone.radius + ANGLE_SLACK).min(std::f64::consts::PI);
                    cone.trig = [r.cos(), r.sin()];
                    cone.norm = [cone.norm[0].min(m as f32), cone.norm[1].max(m as f32)];
                    c as u32
                };
                let cone = match c {
                    ZERO => &mut self.zero,
                    c => &mut self.cones[c as usize],
                };
                let at = cone.ids.len();
                self.slot.push(at as u32);
                cone.ids.push(j as u32);
                if c != ZERO {
                    if at % SCAN_ROWS == 0 {
                        cone.codes.resize(cone.codes.len() + SCAN_ROWS * ws, 0);
                    }
                    let block = (at / SCAN_ROWS) * SCAN_ROWS * ws;
                    // The difference from the leader is exact in f64; with the scale taken
                    // from 126.5 every code rounds to within half a step without clipping.
                    let diff = |k: usize| f64::from(key[k]) - f64::from(cone.leader[k]);
                    let largest = (0..ws).map(|k| diff(k).abs()).fold(0.0, f64::max);
                    let scale = (largest / 126.5) as f32;
                    for k in 0..ws {
                        let code = if scale > 0.0 {
                            (diff(k) / f64::from(scale)).round()
                        } else {
                            0.0
                        };
                        cone.codes[block + k * SCAN_ROWS + at % SCAN_ROWS] = code as i8;
                    }
                    cone.scales.push(scale);
                }
                cone.terms.push([0.0; 2]);
                cone.kinds.push(Kind::Fixed);
                if c != ZERO && (at + 1).is_power_of_two() && at + 1 >= RECENTRE_FROM {
                    self.recentre(db, c as usize);
                }
                self.cone_of.push(c);
                self.synced = j + 1;
                self.refresh(db, decay, j, p_now, false);
            }
            start = end;
        }
    }

    /// Bring cones and sums up to date with the database at the view's period.
    pub fn sync(&mut self, view: &AssociationView<'_>) {
        let (db, decay, p) = (view.db(), view.decay(), view.period());
        let now = db.write_cursor();
        let readable = match self.cursor {
            Some(c) => c.same_log(now) && self.synced <= db.len() && self.width == db.sensory_width(),
            None => self.synced == 0 && self.width == db.sensory_width(),
        };
        if !readable {
            self.reset(db.sensory_width());
        }
        // L depends on β alone (the table is its powers); recompute it only when β changes.
        let beta = decay.factor(1).to_bits();
        let key = match self.decay_key {
            Some(key) if key.0 == beta => key,
            _ => (beta, Self::term_periods(decay)),
        };
        let rebase = Some(key) != self.decay_key
            || p < self.reference
            || p - self.reference > key.1
            || (self.future > 0 && p != self.reference);
        match self.cursor.and_then(|c| db.writes_since(c)) {
            Some(written) if !rebase => {
                for &j in written {
                    if (j as usize) < self.synced {
                        self.refresh(db, decay, j as usize, p, true);
                    }
                }
            }
            _ => {
                self.decay_key = Some(key);
                self.rebuild_sums(db, decay, p, p);
            }
        }
        self.append(db, decay, p);
        self.cursor = Some(now);
    }
}

impl GutFeel for SMatchIndex {
    fn gut_feel(&mut self, view: &AssociationView<'_>, sensory_query: &[f32], threshold: f32) -> f32 {
        self.sync(view);
        let db = view.db();
        let (w, ws) = (db.width(), self.width);
        let cut = threshold * db.sensory_weight().max(1e-12);
        let q = &sensory_query[..ws.min(sensory_query.len())];
        let qn = norm(q);
        let g = f64::from(view.decay().factor(view.period() - self.reference));
        let mut total = [0.0f64; 2];
        let take = |total: &mut [f64; 2], s: &Sums| {
            total[0] += g * s.decaying[0] + s.fixed[0];
            total[1] += g * g * s.decaying[1] + s.fixed[1];
        };
        self.stats.queries += 1;
        // The zero cone, and every cone when the query is zero: s_j = 0 exactly.
        if 0.0 >= cut {
            take(&mut total, &self.zero.sums);
        }
        if qn == 0.0 {
            if 0.0 >= cut {
                for cone in &self.cones {
                    take(&mut total, &cone.sums);
                }
                self.stats.cones_in += self.cones.len() as u64;
            } else {
                self.stats.cones_out += self.cones.len() as u64;
            }
            return finish(total);
        }
        self.unit.clear();
        self.unit.extend(q.iter().map(|&v| (f64::from(v) / qn) as f32));
        self.active.clear();
        self.active
            .extend(q.iter().copied().enumerate().filter(|&(_, v)| v != 0.0));
        let rounding = (ws as f64 + 8.0) * 1.2e-7;
        let cut64 = f64::from(cut);
        let mut scan = std::mem::take(&mut self.scan);
        scan.clear();
        // The cosine of the query to an axis, from an f32 inner product of unit vectors, is
        // within `err` of the truth; the members' angles to the query are within the cone's
        // radius of the axis's (triangle inequality on the sphere). So every member's cosine
        // to the query lies in [cos(min(π, θ + r)), cos(max(0, θ − r))] for the θ of
        // cos θ ∈ [c − err, c + err], which bounds s_j by the members' norms.
        let err = (ws as f64 + 4.0) * 1.2e-7;
        let classify = |c: f64, cone: &Cone| -> std::cmp::Ordering {
            let [cr, sr] = cone.trig;
            let sin = |x: f64| (1.0 - x * x).max(0.0).sqrt();
            let near = (c + err).min(1.0); // the smallest θ
            let c_hi = if near >= cr { 1.0 } else { near * cr + sin(near) * sr };
            let far = (c - err).max(-1.0); // the largest θ
            let c_lo = if far <= -cr { -1.0 } else { far * cr - sin(far) * sr };
            let [nmin, nmax] = cone.norm.map(f64::from);
            let s_lo = qn * if c_lo >= 0.0 { nmin * c_lo } else { nmax * c_lo };
            let s_hi = qn * if c_hi >= 0.0 { nmax * c_hi } else { nmin * c_hi };
            let pad = rounding * qn * nmax;
            if s_lo - pad >= cut64 {
                std::cmp::Ordering::Greater
            } else if s_hi + pad < cut64 {
                std::cmp::Ordering::Less
            } else {
                std::cmp::Ordering::Equal
            }
        };
        let (axes, cones, unit) = (&self.axes, &self.cones, &self.unit);
        let (mut inside, mut outside) = (0u64, 0u64);
        dot_each(
            unit,
            (0..cones.len()).map(|c| (c, ())),
            |c| &axes[c * ws..(c + 1) * ws],
            |c, (), cos| match classify(f64::from(cos), &cones[c]) {
                std::cmp::Ordering::Greater => {
                    take(&mut total, &cones[c].sums);
                    inside += 1;
                }
                std::cmp::Ordering::Less => outside += 1,
                std::cmp::Ordering::Equal => scan.push(c),
            },
        );
        // The cut cones, each scored on its own (in parallel when they hold many rows; the
        // partial sums are added in the cones' order, so the result does not depend on it).
        let qabs: f64 = q.iter().map(|&v| f64::from(v.abs())).sum();
        let cut_rows: usize = scan.iter().map(|&c| cones[c].ids.len()).sum();
        let pass = CutPass {
            active: &self.active,
            anchors: db.anchors(),
            w,
            ws,
            cut,
            qabs,
            band: (2.0 * rounding * qn, 3e-8 * qabs),
        };
        let parts: Vec<(Sums, u64)> = if cut_rows >= PARALLEL_ROWS {
            // Pieces of at most PIECE_BLOCKS key blocks, so that one large cone does not
            // leave a core idle; they are added in order, as the cones are.
            let pieces: Vec<(usize, usize)> = scan
                .iter()
                .flat_map(|&c| {
                    let blocks = cones[c].ids.len().div_ceil(SCAN_ROWS);
                    (0..blocks.div_ceil(PIECE_BLOCKS)).map(move |p| (c, p * PIECE_BLOCKS))
                })
                .collect();
            pieces
                .par_iter()
                .map(|&(c, first)| pass.cone(&cones[c], first..first + PIECE_BLOCKS))
                .collect()
        } else {
            scan.iter().map(|&c| pass.cone(&cones[c], 0..usize::MAX)).collect()
        };
        let (mut matched, mut exact) = (Sums::default(), 0u64);
        for (part, e) in &parts {
            for k in 0..2 {
                matched.decaying[k] += part.decaying[k];
                matched.fixed[k] += part.fixed[k];
            }
            exact += e;
        }
        let rows = cut_rows as u64;
        take(&mut total, &matched);
        self.stats.cones_in += inside;
        self.stats.cones_out += outside;
        self.stats.cones_scanned += scan.len() as u64;
        self.stats.rows_scanned += rows;
        self.stats.rows_exact += exact;
        self.scan = scan;
        finish(total)
    }

    fn name(&self) -> &'static str {
        "smatch-index"
    }
}

/// [`Sums`] per lane of a key block (added up once per cone).
#[derive(Default)]
struct Lanes {
    decaying: [[f64; SCAN_ROWS]; 2],
    fixed: [[f64; SCAN_ROWS]; 2],
}

/// What scoring a cut cone needs from the query.
struct CutPass<'a> {
    active: &'a [(usize, f32)],
    anchors: &'a [f32],
    w: usize,
    ws: usize,
    cut: f32,
    /// Σ |q_k| over the query's channels.
    qabs: f64,
    /// The rounding of the serial sum and of the estimate, `band.0 · |x|max + band.1`; a
    /// member's code adds half its scale times `qabs`.
    band: (f64, f64),
}

impl CutPass<'_> {
    /// The serial s_j of one anchor row: its sum over the query's active channels, in order.
    fn exact(&self, id: u32) -> f32 {
        let x = &self.anchors[id as usize * self.w..];
        let mut s = 0.0f32;
        if let Some((&(k0, q0), rest)) = self.active.split_first() {
            s = q0 * x[k0];
            for &(k, qk) in rest {
                s += qk * x[k];
            }
        }
        s
    }

    /// The matched members' sums of key blocks `blocks` of one cone, and how many were
    /// re-scored exactly. Each
    /// member's s_j is estimated as `q · leader + scale_j · Σ_k q_k · code_jk`; its codes are
    /// within half a step of its difference from the leader, so the estimate is within
    /// `½ · scale_j · Σ|q_k|` of the true s_j, and within that plus both f32 sums' rounding of
    /// the serial value. A member that close to the cut gets the serial scan's own sum from its
    /// anchor row, in a second loop so that the rows' cache misses overlap.
    fn cone(&self, cone: &Cone, blocks: std::ops::Range<usize>) -> (Sums, u64) {
        let ws = self.ws;
        let fixed = (self.band.0 * f64::from(cone.norm[1]) + self.band.1) as f32;
        // Half a step, with room for the f32 sum of up to 127 · Σ|q_k| and the last product.
        let per_scale = (0.5 + (ws as f64 + 4.0) * 1.2e-7 * 127.0) * self.qabs;
        let per_scale = per_scale as f32 * (1.0 + 1e-6);
        let base: f64 = self
            .active
            .iter()
            .map(|&(k, qk)| f64::from(qk) * f64::from(cone.leader[k]))
            .sum();
        let (base, cut) = (base as f32, self.cut);
        let mut matched = Sums::default();
        let mut lanes = Lanes::default();
        let mut close: Vec<usize> = Vec::new();
        let chunks = cone.codes.chunks(SCAN_ROWS * ws.max(1)).enumerate();
        for (b, codes) in chunks.skip(blocks.start).take(blocks.len()) {
            // Two partial sums, so that the additions do not wait on each other.
            let (mut a0, mut a1) = ([0.0f32; SCAN_ROWS], [0.0f32; SCAN_ROWS]);
            let mut pairs = self.active.chunks_exact(2);
            for pair in &mut pairs {
                let (k0, q0, k1, q1) = (pair[0].0, pair[0].1, pair[1].0, pair[1].1);
                let c0: &[i8; SCAN_ROWS] = codes[k0 * SCAN_ROWS..(k0 + 1) * SCAN_ROWS].try_into().expect("block");
                let c1: &[i8; SCAN_ROWS] = codes[k1 * SCAN_ROWS..(k1 + 1) * SCAN_ROWS].try_into().expect("block");
                for i in 0..SCAN_ROWS {
                    a0[i] += q0 * f32::from(c0[i]);
                    a1[i] += q1 * f32::from(c1[i]);
                }
            }
            if let [(k, qk)] = *pairs.remainder() {
                let c: &[i8; SCAN_ROWS] = codes[k * SCAN_ROWS..(k + 1) * SCAN_ROWS].try_into().expect("block");
                for i in 0..SCAN_ROWS {
                    a0[i] += qk * f32::from(c[i]);
                }
            }
            let mut acc = [0.0f32; SCAN_ROWS];
            for i in 0..SCAN_ROWS {
                acc[i] = a0[i] + a1[i];
            }
            let base_i = b * SCAN_ROWS;
            let n = (cone.ids.len() - base_i).min(SCAN_ROWS);
            if n < SCAN_ROWS {
                for (i, &a) in acc.iter().enumerate().take(n) {
                    let scale = cone.scales[base_i + i];
                    let s = base + scale * a;
                    let band = fixed + per_scale * scale;
                    if s >= cut + band {
                        SMatchIndex::add(&mut matched, cone.terms[base_i + i], cone.kinds[base_i + i], 1.0);
                    } else if s >= cut - band {
                        close.push(base_i + i);
                    }
                }
                continue;
            }
            // A whole block without branches: each lane adds its terms times 0 or 1.
            let scales: &[f32; SCAN_ROWS] = cone.scales[base_i..base_i + SCAN_ROWS].try_into().expect("block");
            let terms: &[[f32; 2]; SCAN_ROWS] = cone.terms[base_i..base_i + SCAN_ROWS].try_into().expect("block");
            let kinds: &[Kind; SCAN_ROWS] = cone.kinds[base_i..base_i + SCAN_ROWS].try_into().expect("block");
            let mut near = 0u32;
            for i in 0..SCAN_ROWS {
                let s = base + scales[i] * acc[i];
                let band = fixed + per_scale * scales[i];
                let inside = s >= cut + band;
                near |= u32::from(!inside && s >= cut - band) << i;
                let decaying = f64::from(u8::from(inside && kinds[i] == Kind::Decaying));
                let fixed_kind = f64::from(u8::from(inside && kinds[i] == Kind::Fixed));
                let t = terms[i].map(f64::from);
                lanes.decaying[0][i] += decaying * t[0];
                lanes.decaying[1][i] += decaying * t[1];
                lanes.fixed[0][i] += fixed_kind * t[0];
                lanes.fixed[1][i] += fixed_kind * t[1];
            }
            while near != 0 {
                close.push(base_i + near.trailing_zeros() as usize);
                near &= near - 1;
            }
        }
        for k in 0..2 {
            matched.decaying[k] += lanes.decaying[k].iter().sum::<f64>();
            matched.fixed[k] += lanes.fixed[k].iter().sum::<f64>();
        }
        // Touch the rows first: a tight loop of independent loads keeps many of their cache
        // misses in flight, so the exact sums below mostly read from cache.
        let mut touched = 0.0f32;
        for &i in &close {
            let at = cone.ids[i] as usize * self.w;
            for &x in self.anchors[at..at + ws].iter().step_by(16) {
                touched += x;
            }
        }
        std::hint::black_box(touched);
        for &i in &close {
            if self.exact(cone.ids[i]) >= self.cut {
                SMatchIndex::add(&mut matched, cone.terms[i], cone.kinds[i], 1.0);
            }
        }
        (matched, close.len() as u64)
    }
}

/// GF from the two totals; a total weight under 10⁻⁹ (every match's IF below it, so |GF| is
/// too) reads as no match, so that the sums' rounding residue is not divided by itself.
fn finish([weight, acc]: [f64; 2]) -> f32 {
    if weight < 1e-9 {
        return 0.0;
    }
    gut_feel_from_sums(acc as f32, weight as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{Synth, SynthSpec};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use xmmm_core::Params;
    use xmmm_core::association::{Origin, Snapshot};
    use xmmm_core::seams::SerialScan;
    use xmmm_core::world::MotorAction;

    /// A database of `n` associations in tight clusters (most cones then lie wholly inside or
    /// outside a cap), its generator, and `m` sensory queries.
    fn tight(seed: u64, n: usize, m: usize) -> (Synth, AssociationDb, Vec<Vec<f32>>) {
        let spec = SynthSpec {
            spread: 0.02,
            ..SynthSpec::default()
        };
        let mut synth = Synth::new(spec, seed);
        let mut db = synth.empty_db();
        synth.fill(&mut db, n);
        let ws = db.sensory_width();
        let queries = (0..m).map(|_| synth.anchor(&db)[..ws].to_vec()).collect();
        (synth, db, queries)
    }

    fn check(index: &mut SMatchIndex, view: &AssociationView<'_>, queries: &[Vec<f32>], what: &str) {
        let mut serial = SerialScan::new();
        for (i, q) in queries.iter().enumerate() {
            for threshold in [0.3, 0.6, 0.9] {
                let (got, want) = (index.gut_feel(view, q, threshold), serial.gut_feel(view, q, threshold));
                assert!(
                    (got - want).abs() <= 1e-4,
                    "{what}, query {i}, threshold {threshold}: index {got}, serial {want}"
                );
            }
        }
    }

    /// The index gives the serial sum (within the sums' rounding) on a clustered database
    /// through IF and AS writes, inserts, zero keys, non-modifiable rows, decay over many
    /// periods (a new reference period), a period that goes back, and a cloned database, while
    /// computing fewer similarities than a scan.
    #[test]
    fn it_is_the_serial_sum_through_writes_growth_and_decay() {
        let (mut synth, mut db, queries) = tight(11, 6000, 12);
        let decay = DecayTable::new(&Params::default());
        let ws = db.sensory_width();
        let mut index = SMatchIndex::new(SMatchConfig::default());
        check(&mut index, &AssociationView::new(&db, &decay, 0, 0), &queries, "fresh");
        let stats = index.stats();
        assert!(
            index.cones() > 1 && index.cones() < db.len() / 4,
            "{} cones",
            index.cones()
        );
        assert!(stats.cones_in > 0 && stats.cones_out > 0, "{stats:?}");
        let full = stats.queries * db.len() as u64;
        assert!(
            stats.rows_scanned * 2 < full,
            "scanned {} of {full} rows",
            stats.rows_scanned
        );

        // Zero keys and non-modifiable rows, written at period 2.
        let emotions = vec![0.0; 2 * db.drive_count()];
        let mut anchor = Vec::new();
        for i in 0..40 {
            let sensory = if i % 2 == 0 { vec![0.0; ws] } else { synth.state().0 };
            db.build_anchor(&sensory, &synth.state().1, &mut anchor);
            let snap = Snapshot {
                anchor: &anchor,
                action: MotorAction::ALL[i % MotorAction::ALL.len()],
                prime_drive: 0,
                autonomic: if i % 3 == 0 { -0.8 } else { 0.6 },
                emotions: &emotions,
            };
            let origin = if i % 4 < 2 { Origin::Phobia } else { Origin::Experience };
            db.insert(&snap, 0.9, 0.1, 0, 2, origin);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut periods = vec![2u32, 5, 5, 40, 700, 701, 1500, 3];
        periods.reverse();
        while let Some(p) = periods.pop() {
            for _ in 0..200 {
                let id = AssociationId(rng.random_range(0..db.len() as u32));
                match rng.random_range(0..3) {
                    0 => {
                        db.reinforce(id, rng.random(), 0.7, &decay, p);
                    }
                    1 => {
                        db.backpropagate(id, rng.random::<f32>() * 0.4, &decay, p);
                    }
                    _ => db.retag_autonomic(id, 0.5, rng.random::<f32>() * 2.0 - 1.0),
                }
            }
            synth.fill(&mut db, 300);
            check(
                &mut index,
                &AssociationView::new(&db, &decay, p, 0),
                &queries,
                &format!("period {p}"),
            );
        }
        // Rebuilt for each new reference period (40 → 700 → 1500), the period going back to 3,
        // and the first sync.
        let rebuilds = index.stats().rebuilds;
        assert!((4..=8).contains(&rebuilds), "{rebuilds} rebuilds");
        let copy = db.clone();
        check(
            &mut index,
            &AssociationView::new(&copy, &decay, 3, 0),
            &queries,
            "a clone",
        );
        assert_eq!(index.stats().rebuilds, rebuilds + 1, "a clone's log is another log");
        // An all-zero query: every s_j is 0, so everything matches a threshold ≤ 0 and nothing
        // matches a positive one.
        let zero = vec![0.0; ws];
        let mut serial = SerialScan::new();
        let view = AssociationView::new(&copy, &decay, 3, 0);
        for t in [0.0, 0.6] {
            let (got, want) = (index.gut_feel(&view, &zero, t), serial.gut_feel(&view, &zero, t));
            assert!((got - want).abs() <= 1e-4, "zero query at {t}: {got} vs {want}");
        }
    }

    /// Cones stay within their radius unless the cone count is capped, and a cap of a few
    /// cones (radii grown past the configured one, so the cut cones hold more rows than
    /// [`PARALLEL_ROWS`] and are scored in parallel) still gives the serial sum.
    #[test]
    fn a_capped_cone_count_is_still_exact() {
        let (_, db, queries) = tight(12, PARALLEL_ROWS + 8000, 8);
        let decay = DecayTable::new(&Params::default());
        let view = AssociationView::new(&db, &decay, 1, 0);
        let mut free = SMatchIndex::new(SMatchConfig::default());
        free.sync(&view);
        let limit = f64::from(free.config().radius) + 1e-5;
        assert!(free.cones() < free.config().max_clusters, "{} cones", free.cones());
        assert!(free.cones.iter().all(|c| c.radius <= limit), "a cone past its radius");
        for cap in [1, 3] {
            let mut few = SMatchIndex::new(SMatchConfig {
                max_clusters: cap,
                ..SMatchConfig::default()
            });
            check(&mut few, &view, &queries, &format!("{cap} cones"));
            assert_eq!((few.cones(), few.len()), (cap, db.len()));
            let stats = few.stats();
            assert!(
                stats.rows_scanned >= (PARALLEL_ROWS as u64) * stats.queries,
                "the parallel path ran: {stats:?}"
            );
        }
    }
}
