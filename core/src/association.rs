//! The Association Algorithm's store (S0 M5): the Association Database, anchor states and their
//! similarity, the Impact Factor with reinforcement (Eq. 14), RBP increments (Eq. 19) and lazy
//! passive decay (Eq. 15), Correlation Sensitivity, and the non-modifiable partition.
//!
//! Storage is struct-of-arrays with dense ids: one contiguous anchor matrix (f32, fixed width
//! per agent) and parallel arrays for IF, CS, time, action, prime drive, AS and emotions.
//! Passive decay is lazy: each association keeps the IF written last and the decay period in
//! which it was written, and the decayed value is computed when read. Nothing here touches
//! every association on every cycle.
//!
//! The anchor state AS_j = {S_j, D_j} (S0 M5.3) is stored as one vector
//! `[√λ_S · Ŝ, √λ_D · D̂]`, where Ŝ is the unit sensory vector and D̂ the drive vector divided by
//! max(|D|, 0.25). The inner product of two anchors is then λ_S·cos(S, S′) + λ_D·(D̂·D̂′), a
//! normalised similarity in [−1, 1] that Eq. 16 clips to [0, 1]. Because it is an inner
//! product of fixed-width vectors, an index over anchors can serve exact retrieval.

use std::collections::BTreeMap;

use half::f16;
use half::slice::HalfFloatSliceExt;
use serde::{Deserialize, Serialize};

use crate::error::SpecError;
use crate::params::Params;
use crate::world::MotorAction;

/// Drive vectors shorter than this are not stretched to unit length (so near-homeostasis
/// does not look like a strong drive state; see spec-notes).
pub const DRIVE_NORM_FLOOR: f32 = 0.25;

/// A dense association index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct AssociationId(pub u32);

impl AssociationId {
    /// As a usize index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Where an association came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// Stored by the agent's own logic loop.
    Experience,
    /// Seeded before the first cycle (FMSI, S4 Plane 4).
    Seed,
    /// A phobia written to the non-modifiable partition (S1 §5.3).
    Phobia,
}

/// Where a seeded association came from and how it was grounded (S4 H2.7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The seed source (for example `file:seeds.jsonl` or `openai:http://…`).
    pub source: String,
    /// The original context text.
    pub context: String,
    /// The original action text.
    pub action: String,
    /// The original outcome text.
    pub outcome: String,
    /// The source's confidence.
    pub confidence: f32,
    /// Grounding score of the context.
    pub context_score: f32,
    /// Grounding score of the action.
    pub action_score: f32,
}

/// A snapshot to store: the association A(t) of S0 Eq. 13 before it has an id.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot<'a> {
    /// The anchor vector (built by [`AssociationDb::build_anchor`]).
    pub anchor: &'a [f32],
    /// EM_j, the motor action executed.
    pub action: MotorAction,
    /// The prime drive at encoding.
    pub prime_drive: u8,
    /// AS_j: the signed autonomic-stress emotion D_AS at encoding (negative = stress,
    /// positive = relief).
    pub autonomic: f32,
    /// The emotion vector [DE_1, SE_1, …, DE_N, SE_N].
    pub emotions: &'a [f32],
}

/// The Association Database 𝒜, struct-of-arrays.
///
/// Serialised as its [`AssociationColumns`] and deserialised through
/// [`AssociationDb::from_columns`], so a deserialised database is checked and its derived
/// parts (the non-modifiable partition, the [`ImpactTiers`]) are rebuilt.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "AssociationColumns", into = "AssociationColumns")]
pub struct AssociationDb {
    sensory_width: usize,
    drive_count: usize,
    sensory_weight: f32,
    anchors: Vec<f32>,
    impact: Vec<f32>,
    written_period: Vec<u32>,
    cs: Vec<f32>,
    cycle: Vec<u64>,
    created: Vec<u64>,
    action: Vec<u8>,
    prime_drive: Vec<u8>,
    autonomic: Vec<f32>,
    emotions: Vec<f32>,
    modifiable: Vec<bool>,
    origin: Vec<Origin>,
    provenance: BTreeMap<u32, Provenance>,
    /// Every id in the non-modifiable partition, for the phobia check.
    non_modifiable: Vec<u32>,
    /// An upper bound on every association's current IF (the largest IF ever written).
    impact_bound: f32,
    /// Who has a high written IF, per prime drive (derived from `impact`).
    tiers: ImpactTiers,
    /// Which associations had their IF or autonomic emotion written, in order (derived;
    /// neither serialised nor compared).
    writes: WriteLog,
}

impl AssociationDb {
    /// An empty database for anchors of `sensory_width` sensory channels and `drive_count` drives.
    pub fn new(sensory_width: usize, drive_count: usize, sensory_weight: f32) -> Self {
        Self {
            sensory_width,
            drive_count,
            sensory_weight,
            anchors: Vec::new(),
            impact: Vec::new(),
            written_period: Vec::new(),
            cs: Vec::new(),
            cycle: Vec::new(),
            created: Vec::new(),
            action: Vec::new(),
            prime_drive: Vec::new(),
            autonomic: Vec::new(),
            emotions: Vec::new(),
            modifiable: Vec::new(),
            origin: Vec::new(),
            provenance: BTreeMap::new(),
            writes: WriteLog::new(),
            non_modifiable: Vec::new(),
            impact_bound: 0.0,
            tiers: ImpactTiers::new(),
        }
    }

    /// Number of associations.
    pub fn len(&self) -> usize {
        self.impact.len()
    }

    /// Whether the database is empty.
    pub fn is_empty(&self) -> bool {
        self.impact.is_empty()
    }

    /// Anchor width: sensory channels + drives.
    pub fn width(&self) -> usize {
        self.sensory_width + self.drive_count
    }

    /// Number of sensory components at the start of each anchor.
    pub fn sensory_width(&self) -> usize {
        self.sensory_width
    }

    /// Number of drives.
    pub fn drive_count(&self) -> usize {
        self.drive_count
    }

    /// λ_S, the weight of the sensory part.
    pub fn sensory_weight(&self) -> f32 {
        self.sensory_weight
    }

    /// Build the anchor vector `[√λ_S·Ŝ, √λ_D·D̂]` of a sensory state and drive vector.
    pub fn build_anchor(&self, sensory: &[f32], drives: &[f32], out: &mut Vec<f32>) {
        build_anchor(self.sensory_weight, sensory, drives, out);
    }

    /// The whole anchor matrix, row-major, `len() × width()`.
    pub fn anchors(&self) -> &[f32] {
        &self.anchors
    }

    /// The anchor of one association.
    pub fn anchor(&self, id: AssociationId) -> &[f32] {
        let w = self.width();
        &self.anchors[id.index() * w..(id.index() + 1) * w]
    }

    /// EM_j.
    pub fn action(&self, id: AssociationId) -> MotorAction {
        MotorAction::from_index(self.action[id.index()] as usize).unwrap_or(MotorAction::Stop)
    }

    /// Action indices of every association (parallel to ids).
    pub fn actions_raw(&self) -> &[u8] {
        &self.action
    }

    /// The prime drive at encoding.
    pub fn prime_drive(&self, id: AssociationId) -> u8 {
        self.prime_drive[id.index()]
    }

    /// Prime drives of every association (parallel to ids).
    pub fn prime_drives_raw(&self) -> &[u8] {
        &self.prime_drive
    }

    /// AS_j, the signed autonomic emotion at encoding.
    pub fn autonomic(&self, id: AssociationId) -> f32 {
        self.autonomic[id.index()]
    }

    /// AS_j of every association (parallel to ids).
    pub fn autonomic_raw(&self) -> &[f32] {
        &self.autonomic
    }

    /// The emotion vector [DE_1, SE_1, …].
    pub fn emotions(&self, id: AssociationId) -> &[f32] {
        let w = 2 * self.drive_count;
        &self.emotions[id.index() * w..(id.index() + 1) * w]
    }

    /// CS_j.
    pub fn correlation_sensitivity(&self, id: AssociationId) -> f32 {
        self.cs[id.index()]
    }

    /// CS of every association (parallel to ids).
    pub fn cs_raw(&self) -> &[f32] {
        &self.cs
    }

    /// t_j: the cycle the association was last stored or updated.
    pub fn cycle(&self, id: AssociationId) -> u64 {
        self.cycle[id.index()]
    }

    /// The cycle the association was first stored.
    pub fn created(&self, id: AssociationId) -> u64 {
        self.created[id.index()]
    }

    /// Whether RBP, Eq. 14 and Eq. 15 may change this association.
    pub fn is_modifiable(&self, id: AssociationId) -> bool {
        self.modifiable[id.index()]
    }

    /// Where it came from.
    pub fn origin(&self, id: AssociationId) -> Origin {
        self.origin[id.index()]
    }

    /// Seeding provenance, if seeded.
    pub fn provenance(&self, id: AssociationId) -> Option<&Provenance> {
        self.provenance.get(&id.0)
    }

    /// Ids of the non-modifiable partition.
    pub fn non_modifiable(&self) -> impl Iterator<Item = AssociationId> + '_ {
        self.non_modifiable.iter().map(|&i| AssociationId(i))
    }

    /// An upper bound on every association's current IF.
    pub fn impact_bound(&self) -> f32 {
        self.impact_bound
    }

    /// Which associations have a written IF above each tier threshold, per prime drive.
    pub fn impact_tiers(&self) -> &ImpactTiers {
        &self.tiers
    }

    /// The IF stored at the last write, before decay.
    pub fn impact_written(&self, id: AssociationId) -> f32 {
        self.impact[id.index()]
    }

    /// IF_j now: the written IF decayed by Eq. 15 once per whole decay period since it was written.
    #[inline]
    pub fn impact_at(&self, id: AssociationId, decay: &DecayTable, period: u32) -> f32 {
        let i = id.index();
        decayed_impact(
            self.impact[i],
            self.written_period[i],
            self.modifiable[i],
            decay,
            period,
        )
    }

    /// Raw arrays for a fast scan: (written IF, written period, modifiable).
    pub fn impact_raw(&self) -> (&[f32], &[u32], &[bool]) {
        (&self.impact, &self.written_period, &self.modifiable)
    }

    /// Where the write log ends now: pass it to [`Self::writes_since`] later.
    pub fn write_cursor(&self) -> WriteCursor {
        self.writes.cursor()
    }

    /// The ids whose IF (Eq. 14, Eq. 19) or autonomic emotion (update, secondary
    /// reinforcement) was written since `cursor`, in write order, with repeats. `None` when
    /// the cursor is from another database (a clone counts as another) or older than the log
    /// keeps (the last [`WriteLog::KEEP`] writes at least): the caller must then rebuild what
    /// it derives from those columns. New associations are not in the log; they are the ids
    /// from the caller's last [`Self::len`] on (the database only grows).
    ///
    /// This is how a plane keeps aggregates of the database exact without scanning it (the
    /// S-match index of `xmmm_planes`): it reads, it never writes.
    pub fn writes_since(&self, cursor: WriteCursor) -> Option<&[u32]> {
        self.writes.since(cursor)
    }

    /// Reserve room for `additional` more associations in every array.
    pub fn reserve(&mut self, additional: usize) {
        let (w, e) = (self.width(), 2 * self.drive_count);
        self.anchors.reserve(additional * w);
        self.emotions.reserve(additional * e);
        self.impact.reserve(additional);
        self.written_period.reserve(additional);
        self.cs.reserve(additional);
        self.cycle.reserve(additional);
        self.created.reserve(additional);
        self.action.reserve(additional);
        self.prime_drive.reserve(additional);
        self.autonomic.reserve(additional);
        self.modifiable.reserve(additional);
        self.origin.reserve(additional);
        self.tiers.tier.reserve(additional);
        self.tiers.pos.reserve(additional);
    }

    /// Append a new association with the given IF (S0 Eq. 13).
    pub fn insert(
        &mut self,
        snapshot: &Snapshot<'_>,
        impact: f32,
        cs: f32,
        cycle: u64,
        period: u32,
        origin: Origin,
    ) -> AssociationId {
        assert_eq!(snapshot.anchor.len(), self.width(), "anchor width");
        assert_eq!(snapshot.emotions.len(), 2 * self.drive_count, "emotion width");
        let id = AssociationId(u32::try_from(self.len()).expect("at most 2^32 associations"));
        self.anchors.extend_from_slice(snapshot.anchor);
        self.impact.push(impact.clamp(0.0, 1.0));
        self.written_period.push(period);
        self.cs.push(cs);
        self.cycle.push(cycle);
        self.created.push(cycle);
        self.action.push(snapshot.action.index() as u8);
        self.prime_drive.push(snapshot.prime_drive);
        self.autonomic.push(snapshot.autonomic.clamp(-1.0, 1.0));
        self.emotions.extend_from_slice(snapshot.emotions);
        let modifiable = origin != Origin::Phobia;
        self.modifiable.push(modifiable);
        self.origin.push(origin);
        if !modifiable {
            self.non_modifiable.push(id.0);
        }
        self.impact_bound = self.impact_bound.max(impact.clamp(0.0, 1.0));
        self.tiers.push(
            snapshot.prime_drive,
            Written::new(impact.clamp(0.0, 1.0), period, modifiable),
            snapshot.anchor,
        );
        id
    }

    /// Attach seeding provenance.
    pub fn set_provenance(&mut self, id: AssociationId, provenance: Provenance) {
        self.provenance.insert(id.0, provenance);
    }

    /// "Used to update an existing entry" (S0 M5): refresh t_j and blend AS_j and the
    /// emotion vector toward the new snapshot at rate 1 − α. The anchor (the key) and IF are
    /// unchanged. Non-modifiable associations are never updated.
    pub fn update(&mut self, id: AssociationId, snapshot: &Snapshot<'_>, alpha: f32, cycle: u64) {
        let i = id.index();
        if !self.modifiable[i] {
            return;
        }
        self.cycle[i] = cycle;
        self.writes.push(id.0);
        self.autonomic[i] = alpha * self.autonomic[i] + (1.0 - alpha) * snapshot.autonomic.clamp(-1.0, 1.0);
        let w = 2 * self.drive_count;
        for (old, new) in self.emotions[i * w..(i + 1) * w].iter_mut().zip(snapshot.emotions) {
            *old = alpha * *old + (1.0 - alpha) * new;
        }
    }

    fn write_impact(&mut self, id: AssociationId, value: f32, period: u32) -> f32 {
        let i = id.index();
        let v = value.clamp(0.0, 1.0);
        self.writes.push(id.0);
        self.impact[i] = v;
        self.written_period[i] = period;
        self.impact_bound = self.impact_bound.max(v);
        let w = self.width();
        let written = Written::new(v, period, self.modifiable[i]);
        self.tiers
            .set(id.0, self.prime_drive[i], written, &self.anchors[i * w..(i + 1) * w]);
        v
    }

    /// S0 Eq. 14: IF ← α·IF + (1 − α)·SE_PD. Returns (old, new); non-modifiable ones are unchanged.
    pub fn reinforce(
        &mut self,
        id: AssociationId,
        se_pd: f32,
        alpha: f32,
        decay: &DecayTable,
        period: u32,
    ) -> (f32, f32) {
        let old = self.impact_at(id, decay, period);
        if !self.modifiable[id.index()] {
            return (old, old);
        }
        let new = self.write_impact(id, reinforcement_update(old, se_pd, alpha), period);
        (old, new)
    }

    /// S0 Eq. 19: IF ← IF + ΔIF·(1 − IF), clipped to [0, 1]. Returns (old, new).
    pub fn backpropagate(&mut self, id: AssociationId, delta: f32, decay: &DecayTable, period: u32) -> (f32, f32) {
        let old = self.impact_at(id, decay, period);
        if !self.modifiable[id.index()] {
            return (old, old);
        }
        let new = self.write_impact(id, rbp_update(old, delta), period);
        (old, new)
    }

    /// Secondary reinforcement (S0 M10.2): a cue followed by satiation comes to evoke relief.
    /// Moves AS_j toward the satiation value `se` by the RBP increment `delta`.
    pub fn retag_autonomic(&mut self, id: AssociationId, delta: f32, se: f32) {
        let i = id.index();
        if self.modifiable[i] {
            let d = delta.clamp(0.0, 1.0);
            self.writes.push(id.0);
            self.autonomic[i] = (self.autonomic[i] + d * (se - self.autonomic[i])).clamp(-1.0, 1.0);
        }
    }

    /// Set CS_j (clamped to [0, cap]); non-modifiable associations keep theirs.
    pub fn set_cs(&mut self, id: AssociationId, cs: f32, cap: f32) {
        if self.modifiable[id.index()] {
            self.cs[id.index()] = cs.clamp(0.0, cap);
        }
    }
}

/// A position in an [`AssociationDb`]'s write log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteCursor {
    instance: u64,
    at: u64,
}

impl WriteCursor {
    /// Whether both cursors were taken from the same database (not a clone of it).
    pub fn same_log(self, other: WriteCursor) -> bool {
        self.instance == other.instance
    }
}

/// The ids written to an [`AssociationDb`] (IF or autonomic emotion), in order, the oldest
/// dropped in halves once [`Self::KEEP`] have built up. Each database (and each clone) has its
/// own instance number, so a cursor cannot be read against a database it was not taken from.
#[derive(Debug)]
pub struct WriteLog {
    instance: u64,
    /// How many writes were dropped from the front.
    base: u64,
    ids: Vec<u32>,
}

impl WriteLog {
    /// The log keeps at least the last `KEEP` writes.
    pub const KEEP: usize = 1 << 15;

    fn new() -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        Self {
            instance: NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            base: 0,
            ids: Vec::new(),
        }
    }

    fn push(&mut self, id: u32) {
        if self.ids.len() >= 2 * Self::KEEP {
            self.ids.drain(..Self::KEEP);
            self.base += Self::KEEP as u64;
        }
        self.ids.push(id);
    }

    fn cursor(&self) -> WriteCursor {
        WriteCursor {
            instance: self.instance,
            at: self.base + self.ids.len() as u64,
        }
    }

    fn since(&self, cursor: WriteCursor) -> Option<&[u32]> {
        if cursor.instance != self.instance || cursor.at < self.base {
            return None;
        }
        self.ids.get((cursor.at - self.base) as usize..)
    }
}

/// A clone is another database: it starts an empty log of its own.
impl Clone for WriteLog {
    fn clone(&self) -> Self {
        Self::new()
    }
}

/// The log is not part of a database's value.
impl PartialEq for WriteLog {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Every column of an [`AssociationDb`], owned: what a checkpoint writes and reads back
/// (the checkpoint format itself lives outside the core, which does no IO).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AssociationColumns {
    /// Sensory channels per anchor.
    pub sensory_width: usize,
    /// Drives per anchor.
    pub drive_count: usize,
    /// λ_S.
    pub sensory_weight: f32,
    /// Anchor matrix, row-major, `len × (sensory_width + drive_count)`.
    pub anchors: Vec<f32>,
    /// IF at the last write.
    pub impact: Vec<f32>,
    /// Decay period of the last IF write.
    pub written_period: Vec<u32>,
    /// CS.
    pub cs: Vec<f32>,
    /// t_j.
    pub cycle: Vec<u64>,
    /// Cycle first stored.
    pub created: Vec<u64>,
    /// Action indices.
    pub action: Vec<u8>,
    /// Prime drives at encoding.
    pub prime_drive: Vec<u8>,
    /// AS_j.
    pub autonomic: Vec<f32>,
    /// Emotion vectors, row-major, `len × 2·drive_count`.
    pub emotions: Vec<f32>,
    /// Modifiable flags.
    pub modifiable: Vec<bool>,
    /// Origins.
    pub origin: Vec<Origin>,
    /// Seeding provenance by id.
    pub provenance: BTreeMap<u32, Provenance>,
    /// The IF upper bound.
    pub impact_bound: f32,
}

/// Borrowed columns of an [`AssociationDb`] (see [`AssociationColumns`]).
#[derive(Clone, Copy, Debug)]
pub struct AssociationColumnsRef<'a> {
    /// Sensory channels per anchor.
    pub sensory_width: usize,
    /// Drives per anchor.
    pub drive_count: usize,
    /// λ_S.
    pub sensory_weight: f32,
    /// Anchor matrix.
    pub anchors: &'a [f32],
    /// IF at the last write.
    pub impact: &'a [f32],
    /// Decay period of the last IF write.
    pub written_period: &'a [u32],
    /// CS.
    pub cs: &'a [f32],
    /// t_j.
    pub cycle: &'a [u64],
    /// Cycle first stored.
    pub created: &'a [u64],
    /// Action indices.
    pub action: &'a [u8],
    /// Prime drives at encoding.
    pub prime_drive: &'a [u8],
    /// AS_j.
    pub autonomic: &'a [f32],
    /// Emotion vectors.
    pub emotions: &'a [f32],
    /// Modifiable flags.
    pub modifiable: &'a [bool],
    /// Origins.
    pub origin: &'a [Origin],
    /// Seeding provenance by id.
    pub provenance: &'a BTreeMap<u32, Provenance>,
    /// The IF upper bound.
    pub impact_bound: f32,
}

impl AssociationDb {
    /// Every column, borrowed (for a checkpoint writer).
    pub fn columns(&self) -> AssociationColumnsRef<'_> {
        AssociationColumnsRef {
            sensory_width: self.sensory_width,
            drive_count: self.drive_count,
            sensory_weight: self.sensory_weight,
            anchors: &self.anchors,
            impact: &self.impact,
            written_period: &self.written_period,
            cs: &self.cs,
            cycle: &self.cycle,
            created: &self.created,
            action: &self.action,
            prime_drive: &self.prime_drive,
            autonomic: &self.autonomic,
            emotions: &self.emotions,
            modifiable: &self.modifiable,
            origin: &self.origin,
            provenance: &self.provenance,
            impact_bound: self.impact_bound,
        }
    }

    /// Rebuild a database from its columns, checking that every column has the length the
    /// association count implies, that actions, prime drives and provenance ids are in range
    /// and that every float is finite. The non-modifiable partition is rebuilt from the flags.
    /// The error names the first offending column.
    pub fn from_columns(c: AssociationColumns) -> Result<Self, SpecError> {
        let bad = |column: &'static str, message: String| SpecError::BadColumn { column, message };
        let n = c.impact.len();
        let too_wide = || bad("anchors", "the sensory width and drive count overflow".into());
        let w = c.sensory_width.checked_add(c.drive_count).ok_or_else(too_wide)?;
        let e = c.drive_count.checked_mul(2).ok_or_else(too_wide)?;
        let (nw, ne) = (
            n.checked_mul(w).ok_or_else(too_wide)?,
            n.checked_mul(e).ok_or_else(too_wide)?,
        );
        let lens: [(&'static str, usize, usize); 11] = [
            ("anchors", c.anchors.len(), nw),
            ("written_period", c.written_period.len(), n),
            ("cs", c.cs.len(), n),
            ("cycle", c.cycle.len(), n),
            ("created", c.created.len(), n),
            ("action", c.action.len(), n),
            ("prime_drive", c.prime_drive.len(), n),
            ("autonomic", c.autonomic.len(), n),
            ("emotions", c.emotions.len(), ne),
            ("modifiable", c.modifiable.len(), n),
            ("origin", c.origin.len(), n),
        ];
        for (name, got, want) in lens {
            if got != want {
                return Err(bad(name, format!("{got} values, expected {want} for {n} associations")));
            }
        }
        if u32::try_from(n).is_err() {
            return Err(bad("impact", format!("{n} associations is more than 2^32")));
        }
        if !(0.0..=1.0).contains(&c.sensory_weight) {
            return Err(bad("sensory_weight", format!("{} is not in [0, 1]", c.sensory_weight)));
        }
        if let Some(i) = c
            .action
            .iter()
            .position(|&a| MotorAction::from_index(a as usize).is_none())
        {
            return Err(bad(
                "action",
                format!("association {i} has action index {}", c.action[i]),
            ));
        }
        if let Some(i) = c.prime_drive.iter().position(|&p| p as usize >= c.drive_count.max(1)) {
            return Err(bad(
                "prime_drive",
                format!(
                    "association {i} has prime drive {} of {} drives",
                    c.prime_drive[i], c.drive_count
                ),
            ));
        }
        for (name, col) in [
            ("anchors", &c.anchors),
            ("impact", &c.impact),
            ("cs", &c.cs),
            ("autonomic", &c.autonomic),
            ("emotions", &c.emotions),
        ] {
            if let Some(i) = col.iter().position(|v| !v.is_finite()) {
                return Err(bad(name, format!("a non-finite value at index {i}")));
            }
        }
        if let Some(&id) = c.provenance.keys().find(|&&id| id as usize >= n) {
            return Err(bad("provenance", format!("provenance for association {id} of {n}")));
        }
        let non_modifiable = c
            .modifiable
            .iter()
            .enumerate()
            .filter(|(_, m)| !**m)
            .map(|(i, _)| i as u32)
            .collect();
        let mut tiers = ImpactTiers::new();
        for (j, (&pd, &v)) in c.prime_drive.iter().zip(&c.impact).enumerate() {
            let written = Written::new(v, c.written_period[j], c.modifiable[j]);
            tiers.push(pd, written, &c.anchors[j * w..(j + 1) * w]);
        }
        Ok(Self {
            sensory_width: c.sensory_width,
            drive_count: c.drive_count,
            sensory_weight: c.sensory_weight,
            anchors: c.anchors,
            impact: c.impact,
            written_period: c.written_period,
            cs: c.cs,
            cycle: c.cycle,
            created: c.created,
            action: c.action,
            prime_drive: c.prime_drive,
            autonomic: c.autonomic,
            emotions: c.emotions,
            modifiable: c.modifiable,
            origin: c.origin,
            provenance: c.provenance,
            non_modifiable,
            impact_bound: c.impact_bound,
            tiers,
            writes: WriteLog::new(),
        })
    }

    /// Every column, owned.
    pub fn into_columns(self) -> AssociationColumns {
        AssociationColumns {
            sensory_width: self.sensory_width,
            drive_count: self.drive_count,
            sensory_weight: self.sensory_weight,
            anchors: self.anchors,
            impact: self.impact,
            written_period: self.written_period,
            cs: self.cs,
            cycle: self.cycle,
            created: self.created,
            action: self.action,
            prime_drive: self.prime_drive,
            autonomic: self.autonomic,
            emotions: self.emotions,
            modifiable: self.modifiable,
            origin: self.origin,
            provenance: self.provenance,
            impact_bound: self.impact_bound,
        }
    }
}

impl TryFrom<AssociationColumns> for AssociationDb {
    type Error = SpecError;

    fn try_from(c: AssociationColumns) -> Result<Self, SpecError> {
        Self::from_columns(c)
    }
}

impl From<AssociationDb> for AssociationColumns {
    fn from(db: AssociationDb) -> Self {
        db.into_columns()
    }
}

/// Which associations have a high Impact Factor, per prime drive: a derived index that the
/// database keeps exact on every IF write, so that a retrieval plane can bound the score of
/// every association it has not looked at by far less than the database-wide
/// [`AssociationDb::impact_bound`] (the NAI's tier certificate; spec-notes §26).
///
/// Tier t (0 ≤ t < [`ImpactTiers::COUNT`]) has the threshold θ_t = 2^−(t+1)/2 (0.707, 0.5,
/// 0.354, …, 2^−8). An association is in tier t when θ_t is the largest threshold its written
/// IF exceeds, and in no tier when its IF is at most θ_15 = 2^−8. The decayed IF (Eq. 15) is
/// never above the written one, so every association outside tiers 0..=t has a current IF of
/// at most θ_t.
///
/// Storage: one byte and one position per association, and per (prime drive, tier) a list of
/// ids (9 bytes per association in all). The members of the first [`ImpactTiers::COPIED`]
/// tiers (IF > 0.25) also have their anchors copied, exactly and as half-precision offsets
/// from their block's centre, with their written IFs ([`CodedRows`], 6w + 20 bytes a row), in list order, so that a plane bounds
/// their scores from one stream and reads the few it must score exactly from the same rows,
/// instead of several cache misses each; in the NAI benchmark's experience-shaped database at
/// 10⁶ they are 4.3 % of it (43,169 rows, 15.8 MB before the exact copies). An IF
/// write that changes an association's tier moves it between lists in O(1) (swap-remove,
/// rows with it), so membership is always a function of the written IFs alone; equality
/// compares that membership, not the lists' order.
#[derive(Clone, Debug, Default)]
pub struct ImpactTiers {
    /// Tier per association ([`Self::NONE`]: below every threshold).
    tier: Vec<u8>,
    /// Position of each association in its tier's list.
    pos: Vec<u32>,
    /// Per prime drive, per tier: the ids in it.
    lists: Vec<[Vec<u32>; ImpactTiers::COUNT]>,
    /// Per prime drive, per copied tier: the members' anchors as codes, in list order.
    rows: Vec<[CodedRows; ImpactTiers::COPIED]>,
}

impl PartialEq for ImpactTiers {
    fn eq(&self, other: &Self) -> bool {
        self.tier == other.tier
    }
}

impl ImpactTiers {
    /// Number of tiers.
    pub const COUNT: usize = 16;
    /// Tiers 0..COPIED keep a copy of their members' anchors.
    pub const COPIED: usize = 4;
    /// The tier of an association whose IF is at most every threshold.
    pub const NONE: u8 = u8::MAX;
    /// θ_t = 2^−(t+1)/2, written out so that membership is the same on every platform.
    const THRESHOLDS: [f32; Self::COUNT] = [
        0.707_106_77,
        0.5,
        0.353_553_38,
        0.25,
        0.176_776_69,
        0.125,
        0.088_388_346,
        0.0625,
        0.044_194_173,
        0.031_25,
        0.022_097_087,
        0.015_625,
        0.011_048_543,
        0.007_812_5,
        0.005_524_271_6,
        0.003_906_25,
    ];

    /// Empty.
    pub fn new() -> Self {
        Self::default()
    }

    /// θ_t.
    pub fn threshold(t: usize) -> f32 {
        Self::THRESHOLDS[t]
    }

    /// The tier of a written IF `v`.
    pub fn tier_of(v: f32) -> u8 {
        Self::THRESHOLDS
            .iter()
            .position(|&th| v > th)
            .map_or(Self::NONE, |t| t as u8)
    }

    /// Associations covered (the database's length).
    pub fn len(&self) -> usize {
        self.tier.len()
    }

    /// Whether none are covered.
    pub fn is_empty(&self) -> bool {
        self.tier.is_empty()
    }

    /// The tier of association `id`.
    pub fn tier(&self, id: AssociationId) -> u8 {
        self.tier[id.index()]
    }

    /// Ids of prime drive `pd` in tier `t` (written IF in (θ_t, θ_{t−1}], θ_{−1} = ∞).
    pub fn members(&self, pd: u8, t: usize) -> &[u32] {
        self.lists.get(pd as usize).map_or(&[], |l| &l[t])
    }

    /// The anchors of [`Self::members`]`(pd, t)` as codes, row `m` for member `m`, for the
    /// copied tiers (`t < COPIED`); `None` for the others.
    pub fn member_codes(&self, pd: u8, t: usize) -> Option<&CodedRows> {
        static EMPTY: CodedRows = CodedRows::empty();
        (t < Self::COPIED).then(|| self.rows.get(pd as usize).map_or(&EMPTY, |r| &r[t]))
    }

    /// Bytes held (ids, positions, tiers and the coded anchors).
    pub fn bytes(&self) -> usize {
        let ids: usize = self.lists.iter().flatten().map(Vec::len).sum();
        let rows: usize = self.rows.iter().flatten().map(CodedRows::bytes).sum();
        self.tier.len() * 5 + ids * 4 + rows
    }

    /// Append `id` (with its anchor and written IF, for a copied tier) to tier `t` of prime
    /// drive `pd`, and record its position.
    fn add(&mut self, pd: u8, t: u8, id: u32, anchor: &[f32], written: Written) {
        let p = pd as usize;
        if self.lists.len() <= p {
            self.lists.resize_with(p + 1, Default::default);
            self.rows.resize_with(p + 1, Default::default);
        }
        let list = &mut self.lists[p][t as usize];
        list.push(id);
        self.pos[id as usize] = (list.len() - 1) as u32;
        if (t as usize) < Self::COPIED {
            self.rows[p][t as usize].push(anchor, written);
            self.organize_if_due(p, t as usize);
        }
    }

    /// Reorder a copied tier's rows (and its list with them) once they have changed enough
    /// ([`CodedRows::wants_organizing`]).
    fn organize_if_due(&mut self, p: usize, t: usize) {
        if self.rows[p][t].wants_organizing() {
            self.organize(p, t);
        }
    }

    /// Reorder the rows of a copied tier, and its list with them ([`CodedRows::organize`]).
    fn organize(&mut self, p: usize, t: usize) {
        let perm = self.rows[p][t].organize();
        let list = &mut self.lists[p][t];
        let old = std::mem::take(list);
        list.extend(perm.iter().map(|&o| old[o as usize]));
        for (k, &id) in list.iter().enumerate() {
            self.pos[id as usize] = k as u32;
        }
    }

    /// Remove the entry at `at` of tier `t` of prime drive `pd` (swap-remove).
    fn remove(&mut self, pd: u8, t: u8, at: usize) {
        let p = pd as usize;
        let list = &mut self.lists[p][t as usize];
        list.swap_remove(at);
        if let Some(&moved) = list.get(at) {
            self.pos[moved as usize] = at as u32;
        }
        if (t as usize) < Self::COPIED {
            self.rows[p][t as usize].swap_remove(at);
            self.organize_if_due(p, t as usize);
        }
    }

    /// Account for a new association (the next id) of prime drive `pd` with its written IF.
    fn push(&mut self, pd: u8, written: Written, anchor: &[f32]) {
        let id = self.tier.len() as u32;
        let t = Self::tier_of(written.impact);
        self.tier.push(t);
        self.pos.push(0);
        if t != Self::NONE {
            self.add(pd, t, id, anchor, written);
        }
    }

    /// Association `id` of prime drive `pd` (anchor `anchor`) now has this written IF.
    fn set(&mut self, id: u32, pd: u8, written: Written, anchor: &[f32]) {
        let i = id as usize;
        let (old, new) = (self.tier[i], Self::tier_of(written.impact));
        if old == new {
            if (new as usize) < Self::COPIED {
                self.rows[pd as usize][new as usize].set_written(self.pos[i] as usize, written);
            }
            return;
        }
        if old != Self::NONE {
            self.remove(pd, old, self.pos[i] as usize);
        }
        self.tier[i] = new;
        if new != Self::NONE {
            self.add(pd, new, id, anchor, written);
        }
    }
}

/// An association's IF as last written, with what its decay (S0 Eq. 15) needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Written {
    /// The written IF.
    pub impact: f32,
    /// The decay period it was written in.
    pub period: u32,
    /// Whether it decays (modifiable associations do; phobias do not).
    pub decays: bool,
}

impl Written {
    /// What was written.
    pub fn new(impact: f32, period: u32, decays: bool) -> Self {
        Self { impact, period, decays }
    }

    /// The IF in decay period `now`, exactly as [`AssociationDb::impact_at`] computes it.
    pub fn at(self, decay: &DecayTable, now: u32) -> f32 {
        decayed_impact(self.impact, self.period, self.decays, decay, now)
    }
}

/// S0 Eq. 15 on a written IF (the one expression both the database and the tiers' rows use).
#[inline]
fn decayed_impact(impact: f32, period: u32, decays: bool, decay: &DecayTable, now: u32) -> f32 {
    if decays {
        impact * decay.factor(now.saturating_sub(period))
    } else {
        impact
    }
}

/// Anchor rows coded in half precision with what bounds them, for a plane that must pass
/// over most of a list of associations without reading their anchors and IFs one cache miss
/// at a time. Rows are grouped in blocks of [`Self::BLOCK`] consecutive rows, each with an
/// f32 centre `c`; row `m` keeps its offset from its block's centre in f16,
/// `h = f16(a − c)` (each coordinate rounded to nearest: a residual code, spec-notes §36),
/// the error `e = |a − c − h|` and the coefficient of `|q|` in its slack (both rounded up),
/// and the association's written IF ([`Written`], so that its decayed IF is computed from
/// the row exactly). For any query `q`, `q·a = q·c + q·h + q·(a − c − h)`, so
/// [`Self::upper_bound`] is `q·c + q·h + |q|·e` plus the f32 rounding of the sums. The f16
/// rounding is relative to the offset, not to the anchor: in a block of near anchors (the
/// near-duplicate memories a recorded experience repeats) `e` is a small fraction of what
/// coding `a` itself would leave. Each row also keeps the anchor itself
/// ([`Self::anchor`]), so that a plane reads a member's exact similarity from the rows, in
/// block order, rather than from the database's anchors one cache miss at a time:
/// `6w + 20` bytes a row (the database's anchor is `4w`).
///
/// Each block also keeps what bounds every member's score from its centre
/// ([`Self::block_bounds`]: `q·a ≤ q·c + |q|·max|a − c|`, and an angular bound from the
/// block's angular radius), so that a plane can pass over whole blocks without reading
/// their rows. Blocks stay valid bounds under every change (a row that moves into a
/// block widens its radius, a new IF raises its IF bound); [`Self::organize`] reorders the
/// rows so that each block holds near anchors, and the tiers call it once the rows have
/// changed an eighth as many times as they are long (amortised O(log n) work per change).
#[derive(Clone, Debug, Default)]
pub struct CodedRows {
    /// The f16 codes of each row's offset from its block's centre, row-major.
    half: Vec<f16>,
    /// The anchors, row-major (the f32 values, exactly as the database holds them).
    exact: Vec<f32>,
    /// Per row: `e = |a − c − h|`, and the coefficient of `|q|` in the bound's slack,
    /// `e + γ_w·(|a| + |c| + |h|)` (both rounded up; see [`Self::code`]).
    error: Vec<[f32; 2]>,
    /// Per row: the written IF.
    written: Vec<Written>,
    /// Per block: its centre, row-major (w per block).
    centres: Vec<f32>,
    /// Per block: what bounds its members.
    blocks: Vec<Block>,
    /// Rows pushed, removed or rewritten since they were last organized ([`Self::organize`]).
    changes: usize,
}

/// What bounds every member of one block of [`CodedRows`] from the block's centre `c`
/// (all rounded up).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Block {
    /// `max |a − c|` over the rows that are or were in the block (`a` the anchor).
    radius: f32,
    /// `max |a|` over the same rows.
    norm: f32,
    /// `|c|`.
    centre_norm: f32,
    /// The coefficient of `|q|` in the slack on top of `q·c`:
    /// `radius + γ_w·(|c| + norm)`, the rounding of both f32 sums on top of the geometry.
    coef: f32,
    /// The largest written IF over the same rows.
    impact: f32,
    /// The newest decay period one of them was written in.
    newest: u32,
    /// Whether one of them does not decay.
    constant: bool,
    /// A lower bound on `cos ∠(a, c)` over the same rows (of nonzero `a`; −1 if `c` is 0):
    /// the cosine of the block's angular radius R.
    cos_radius: f64,
    /// An upper bound on `sin R`.
    sin_radius: f64,
    /// `|c|` in f64 (from the f32 centre; relative error under 10⁻¹⁵).
    centre_len: f64,
}

impl Default for Block {
    /// A block of no rows: radius 0 either way.
    fn default() -> Self {
        Self {
            radius: 0.0,
            norm: 0.0,
            centre_norm: 0.0,
            coef: 0.0,
            impact: 0.0,
            newest: 0,
            constant: false,
            cos_radius: 1.0,
            sin_radius: 0.0,
            centre_len: 0.0,
        }
    }
}

impl Block {
    /// An upper bound on every member's IF in decay period `now` ([`Written::at`]): β ≤ 1, so
    /// the factor never grows with age and the f32 product is monotone in both terms.
    fn impact_at(&self, decay: &DecayTable, now: u32) -> f32 {
        if self.constant {
            self.impact
        } else {
            decayed_impact(self.impact, self.newest, true, decay, now)
        }
    }
}

/// γ_n = n·u / (1 − n·u) for n = w + 1 (u = 2⁻²⁴): an f32 sum of w products `x_i·y_i` is
/// within γ·|x|·|y| of the exact one.
fn gamma(w: usize) -> f64 {
    let u = f64::powi(2.0, -24);
    let n = (w + 1) as f64;
    n * u / (1.0 - n * u)
}

impl CodedRows {
    /// Rows per block.
    pub const BLOCK: usize = 32;

    const fn empty() -> Self {
        Self {
            half: Vec::new(),
            exact: Vec::new(),
            error: Vec::new(),
            written: Vec::new(),
            centres: Vec::new(),
            blocks: Vec::new(),
            changes: 0,
        }
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.error.len()
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.error.is_empty()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.half.len() * 2
            + self.exact.len() * 4
            + self.error.len() * 8
            + self.written.len() * std::mem::size_of::<Written>()
            + self.centres.len() * 4
            + self.blocks.len() * std::mem::size_of::<Block>()
    }

    /// Blocks held: block `b` is rows `b·BLOCK .. min((b + 1)·BLOCK, len)`.
    pub fn block_count(&self) -> usize {
        self.blocks.len()
    }

    /// The rows of block `b`.
    pub fn block_rows(&self, b: usize) -> std::ops::Range<usize> {
        b * Self::BLOCK..((b + 1) * Self::BLOCK).min(self.len())
    }

    /// For every block `b`, an upper bound on the score `IF · sim` of each of its members, as
    /// the one computed from its anchor and [`AssociationDb::impact_at`] gives it (and so on
    /// each row's bound of [`Self::score_bounds`]): `IF_max(now) · min(1, max(0, ub))`, into
    /// `out` (cleared first), where `ub` is the smaller of two bounds on `q·a` plus `dot`'s
    /// rounding (spec-notes §33, §35):
    ///
    /// - linear: `q·c + |q|·coef` (Cauchy–Schwarz on `a − c`);
    /// - angular: `|q|·N·(max(0, cos(max(0, ∠(q, c) − R))) + γ_w)`, N the block's largest `|a|` and R
    ///   its angular radius. The angle between `q` and `a` is at least `∠(q, c) − R`
    ///   (the triangle inequality on the sphere), so near the query this is far tighter
    ///   than the linear bound: a block at angle θ with radius R is passed over once
    ///   `cos(θ − R)` is below the k-th score, against `1 − θ²/2 + R` for the linear one.
    ///
    /// One f32 inner product per block, `dot(q, c)`, serves both bounds (the angular one
    /// takes its rounding, `γ_w·|q|·|c|`, on the cosine).
    pub fn block_bounds(&self, q: &[f32], q_norm: f32, decay: &DecayTable, now: u32, out: &mut Vec<f32>) {
        out.clear();
        let w = q.len();
        if w == 0 {
            // Every score is IF · max(0, 0) = 0.
            out.resize(self.blocks.len(), 0.0);
            return;
        }
        let g = gamma(w);
        let q_len = q.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt();
        out.extend(self.blocks.iter().zip(self.centres.chunks_exact(w)).map(|(block, c)| {
            let qc = dot(q, c);
            let linear = f64::from(qc) + f64::from(block.coef) * f64::from(q_norm);
            let angular = Self::angular_bound(qc, q_len, block, g);
            block.impact_at(decay, now) * up_unit(linear.min(angular))
        }));
    }

    /// The angular bound of [`Self::block_bounds`] on `dot(q, a)` for every member `a` of
    /// `block` (centre `c`), in f64, never below it, from `qc = dot(q, c)` in f32: the exact
    /// `q·c` is at most `qc + γ_w·|q|·|c|`, so `cos ∠(q, c)` is at most `qc / (|q|·|c|) + γ_w`.
    /// The norms, quotient and products in f64 are within 10⁻¹⁴ relative here, so a margin
    /// of 10⁻¹² on the cosine and on the product covers them.
    fn angular_bound(qc: f32, q_len: f64, block: &Block, g: f64) -> f64 {
        const MARGIN: f64 = 1e-12;
        let cos = if q_len > 0.0 && block.centre_len > 0.0 {
            // An upper bound on cos ∠(q, c), so a lower bound on the angle.
            let cq = (f64::from(qc) / (q_len * block.centre_len) + g + MARGIN).clamp(-1.0, 1.0);
            if cq <= block.cos_radius {
                // ∠(q, c) ≥ R: cos(∠(q, c) − R) = cos∠·cos R + sin∠·sin R, increasing in cos∠.
                (cq * block.cos_radius + (1.0 - cq * cq).max(0.0).sqrt() * block.sin_radius).min(1.0)
            } else {
                1.0
            }
        } else {
            1.0
        };
        // |a| ≤ N only bounds |q|·|a|·cos∠ from above while the cosine is not negative.
        q_len * f64::from(block.norm) * (cos.max(0.0) + MARGIN + g) * (1.0 + MARGIN)
    }

    /// The `|q|` that [`Self::upper_bound`] takes, rounded up.
    pub fn query_norm(q: &[f32]) -> f32 {
        next_up_f32(q.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt())
    }

    /// Row `m`'s upper bound on `q·a` from `qc = dot(q, c)` (its block's centre) and
    /// `qh = dot_half(q, h)` (its code), for a query of norm `q_norm`: `qc + qh` plus the row's
    /// slack coefficient ([`Self::code`]) times `q_norm`, summed in f64 with a relative
    /// margin of 10⁻¹⁵ for that sum (not yet rounded to f32).
    fn row_bound(&self, m: usize, qc: f32, qh: f32, q_norm: f32) -> f64 {
        let (qc, qh) = (f64::from(qc), f64::from(qh));
        let slack = f64::from(self.error[m][1]) * f64::from(q_norm);
        qc + qh + slack + 1e-15 * (qc.abs() + qh.abs() + slack)
    }

    /// Block `b`'s centre (width `w`).
    fn centre(&self, b: usize, w: usize) -> &[f32] {
        &self.centres[b * w..(b + 1) * w]
    }

    /// An upper bound on `q · a` for row `m`'s anchor `a`, never below it nor below
    /// [`dot`]`(q, a)` (`q_norm` from [`Self::query_norm`]); within `|q|·(e + coefficient)`
    /// of it ([`Self::row`]).
    pub fn upper_bound(&self, m: usize, q: &[f32], q_norm: f32) -> f32 {
        let w = q.len();
        let qc = dot(q, self.centre(m / Self::BLOCK, w));
        next_up_f32(self.row_bound(m, qc, dot_half(q, &self.half[m * w..(m + 1) * w]), q_norm))
    }

    /// For every row `m`, `IF_m(now) · min(1, max(0, upper_bound(m, q, q_norm)))` (f32
    /// products; `IF_m(now)` is [`Written::at`]), into `out` (cleared first): an upper bound
    /// on each member's score `IF · sim` that no rounding puts below the one computed from
    /// its anchor and [`AssociationDb::impact_at`]. Each row's code is decoded 16 values at
    /// a time (F16C where the CPU has it) into its inner product with the query
    /// ([`dot_half`]).
    pub fn score_bounds(&self, q: &[f32], q_norm: f32, decay: &DecayTable, now: u32, out: &mut Vec<f32>) {
        out.clear();
        self.score_bounds_of(q, q_norm, decay, now, 0..self.len(), out);
    }

    /// [`Self::score_bounds`] for rows `rows` only, appended to `out`.
    pub fn score_bounds_of(
        &self,
        q: &[f32],
        q_norm: f32,
        decay: &DecayTable,
        now: u32,
        rows: std::ops::Range<usize>,
        out: &mut Vec<f32>,
    ) {
        out.reserve(rows.len());
        let w = q.len();
        let mut m = rows.start;
        while m < rows.end {
            // One block at a time: its rows share `dot(q, c)`.
            let b = m / Self::BLOCK;
            let end = rows.end.min((b + 1) * Self::BLOCK);
            let qc = dot(q, self.centre(b, w));
            // Two passes: the rows' inner products, independent of one another (the CPU
            // overlaps them), then the bounds, which branch on nothing but the decay
            // (`up_unit`, not `next_up_f32` and a clamp, whose branch on the rounding
            // direction was mispredicted about every other row).
            let mut qh = [0.0f32; Self::BLOCK];
            for (s, r) in qh.iter_mut().zip(m..end) {
                *s = dot_half(q, &self.half[r * w..(r + 1) * w]);
            }
            out.extend(
                qh.iter()
                    .zip(m..end)
                    .map(|(&qh, r)| self.written[r].at(decay, now) * up_unit(self.row_bound(r, qc, qh, q_norm))),
            );
            m = end;
        }
    }

    /// Ask the CPU to start loading what [`Self::score_bounds_of`] reads of block `b` (its
    /// rows' codes, slack and written IFs) into cache. A hint, with no effect on any result:
    /// a plane that knows which block it opens next overlaps that block's loads, from
    /// anywhere in memory, with the arithmetic of the one it is reading.
    pub fn prefetch_block(&self, b: usize) {
        let rows = self.block_rows(b);
        if rows.is_empty() {
            return;
        }
        let w = self.half.len() / self.len();
        prefetch(&self.half[rows.start * w..rows.end * w]);
        prefetch(&self.error[rows.clone()]);
        prefetch(&self.written[rows]);
    }

    /// The written IF kept with row `m`.
    pub fn written(&self, m: usize) -> Written {
        self.written[m]
    }

    /// Row `m`'s anchor, exactly as the database holds it (width `w`): [`dot`] of a query and
    /// it is bit-identical to `dot` of the query and [`AssociationDb::anchor`].
    pub fn anchor(&self, m: usize, w: usize) -> &[f32] {
        &self.exact[m * w..(m + 1) * w]
    }

    /// Row `m`'s f16 code `h` of its offset from its block's centre (width `w`), and its
    /// `[e = |a − c − h|, slack coefficient]`.
    pub fn row(&self, m: usize, w: usize) -> (&[f16], [f32; 2]) {
        (&self.half[m * w..(m + 1) * w], self.error[m])
    }

    /// Append the row of anchor `a`; a new block is centred on it exactly.
    fn push(&mut self, a: &[f32], written: Written) {
        let m = self.len();
        self.exact.extend_from_slice(a);
        self.half.extend(std::iter::repeat_n(f16::ZERO, a.len()));
        self.error.push([0.0; 2]);
        self.written.push(written);
        if m.is_multiple_of(Self::BLOCK) {
            self.centres.extend_from_slice(a);
            self.blocks.push(Block::default());
        }
        self.code(m);
        self.include(m / Self::BLOCK, m);
        self.changes += 1;
    }

    /// Code row `m` from its anchor against its block's centre: `h = f16(a − c)` (the
    /// offset in f64, then rounded to nearest), `e = |a − c − h|` and the slack coefficient
    /// `e + γ_w·(|a| + |c| + |h|)`. An f32 sum of w products x_i·y_i is within
    /// γ_w·|x|·|y| of the exact one (γ_w = n·u / (1 − n·u), u = 2⁻²⁴, n = w + 1 for the
    /// products), once for each of `dot(q, c)`, `dot(q, h)` and `dot(q, a)`, on top of
    /// `|q·(a − c − h)| ≤ |q|·e`; all rounded up, with 1 + 10⁻¹² over for the f64 sums
    /// and roots.
    fn code(&mut self, m: usize) {
        let w = self.half.len() / self.len();
        let b = m / Self::BLOCK;
        let (mut e2, mut a2, mut c2, mut h2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in 0..w {
            let (a, c) = (f64::from(self.exact[m * w + i]), f64::from(self.centres[b * w + i]));
            let h = f16::from_f64(a - c);
            self.half[m * w + i] = h;
            let h = f64::from(h.to_f32());
            e2 += (a - c - h).powi(2);
            a2 += a * a;
            c2 += c * c;
            h2 += h * h;
        }
        let e = e2.sqrt();
        let coef = e + gamma(w) * (a2.sqrt() + c2.sqrt() + h2.sqrt());
        let up = |x: f64| next_up_f32(x * (1.0 + 1e-12));
        self.error[m] = [up(e), up(coef)];
    }

    fn set_written(&mut self, m: usize, written: Written) {
        self.written[m] = written;
        self.include_written(m / Self::BLOCK, written);
        self.changes += 1;
    }

    fn swap_remove(&mut self, at: usize) {
        let last = self.error.len() - 1;
        let w = self.half.len() / self.error.len();
        if at != last {
            self.half.copy_within(last * w..(last + 1) * w, at * w);
            self.exact.copy_within(last * w..(last + 1) * w, at * w);
        }
        self.half.truncate(last * w);
        self.exact.truncate(last * w);
        self.error.swap_remove(at);
        self.written.swap_remove(at);
        if self.blocks.len() > last.div_ceil(Self::BLOCK) {
            // The last block lost its only row.
            self.blocks.pop();
            self.centres.truncate(self.blocks.len() * w);
        }
        if at != last {
            // Row `at` now holds what was the last row: coded against its new block's
            // centre, which must bound it too.
            self.code(at);
            self.include(at / Self::BLOCK, at);
        }
        self.changes += 1;
    }

    /// Whether the rows have been pushed, removed or rewritten an eighth as many times as
    /// they are long since they were last organized (and are more than four blocks): each
    /// change costs O(log n) amortized, and at most a ninth of the rows were placed since.
    fn wants_organizing(&self) -> bool {
        let n = self.len();
        n > 4 * Self::BLOCK && self.changes * 8 >= n
    }

    /// Widen block `b` to bound row `m`: its distance from the centre, its norm, its angle
    /// from the centre (all from the anchor, in f64) and its written IF.
    fn include(&mut self, b: usize, m: usize) {
        let w = self.half.len() / self.len();
        let centre = &self.centres[b * w..(b + 1) * w];
        let a = &self.exact[m * w..(m + 1) * w];
        let (mut d2, mut a2, mut c2, mut ac) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (&x, &c) in a.iter().zip(centre) {
            let (x, c) = (f64::from(x), f64::from(c));
            d2 += (x - c).powi(2);
            a2 += x * x;
            c2 += c * c;
            ac += x * c;
        }
        // 1 + 10⁻¹² over for the f64 sums and roots.
        let up = |x: f64| next_up_f32(x * (1.0 + 1e-12));
        let block = &mut self.blocks[b];
        block.radius = block.radius.max(up(d2.sqrt()));
        block.norm = block.norm.max(up(a2.sqrt()));
        block.centre_norm = up(c2.sqrt());
        block.centre_len = c2.sqrt();
        // A lower bound on the cosine of the angle from the centre.
        if a2 > 0.0 {
            let cos = if c2 > 0.0 {
                (ac / (a2.sqrt() * c2.sqrt()) - 1e-12).max(-1.0)
            } else {
                -1.0
            };
            block.cos_radius = block.cos_radius.min(cos);
            block.sin_radius = ((1.0 - block.cos_radius * block.cos_radius).max(0.0).sqrt() + 1e-12).min(1.0);
        }
        let g = gamma(w);
        block.coef = up(f64::from(block.radius) + g * (f64::from(block.centre_norm) + f64::from(block.norm)));
        let written = self.written[m];
        self.include_written(b, written);
    }

    fn include_written(&mut self, b: usize, written: Written) {
        let block = &mut self.blocks[b];
        block.impact = block.impact.max(written.impact);
        block.newest = block.newest.max(written.period);
        block.constant |= !written.decays;
    }

    /// Reorder the rows so that each block holds near anchors, centre each block on its
    /// members' mean and code them against it, and bound every block afresh from its
    /// members alone. The order: the anchors are split at a block
    /// boundary near the median of their projections on their principal direction, and each
    /// half again, down to one block ([`split_into_blocks`]; deterministic). Returns the permutation: new row `k` is old row `perm[k]`.
    fn organize(&mut self) -> Vec<u32> {
        let n = self.len();
        let mut perm: Vec<u32> = (0..n as u32).collect();
        if n == 0 {
            return perm;
        }
        let w = self.half.len() / n;
        split_into_blocks(&self.exact, w, &mut perm);
        let old = std::mem::take(self);
        for &o in &perm {
            let o = o as usize;
            self.exact.extend_from_slice(&old.exact[o * w..(o + 1) * w]);
            self.written.push(old.written[o]);
        }
        self.half = vec![f16::ZERO; n * w];
        self.error = vec![[0.0; 2]; n];
        for b in 0..n.div_ceil(Self::BLOCK) {
            let members = self.block_rows(b);
            let mut centre = vec![0.0f64; w];
            for m in members.clone() {
                for (c, &v) in centre.iter_mut().zip(&self.exact[m * w..(m + 1) * w]) {
                    *c += f64::from(v);
                }
            }
            let k = members.len() as f64;
            self.centres.extend(centre.iter().map(|&c| (c / k) as f32));
            self.blocks.push(Block::default());
            for m in members {
                self.code(m);
                self.include(b, m);
            }
        }
        perm
    }
}

/// `q · f32(h)` for an f16 row `h` (as long as `q`), in f32: decoded 16 values at a time
/// (F16C where the CPU has it) into 16 lane sums, which are then added as a tree. Not
/// bit-identical to [`dot`] of the decoded row (another order), but like any order of the
/// same sums within `γ_w·|q|·|h|` of the exact value, which is what the bounds of
/// [`CodedRows`] take; each row's sum is independent of every other's, so the rows of a
/// block overlap in the CPU without being interleaved by hand.
#[inline]
pub fn dot_half(q: &[f32], h: &[f16]) -> f32 {
    let mut acc = [0.0f32; 16];
    let mut x = [0.0f32; 16];
    let (qs, hs) = (q.chunks_exact(16), h.chunks_exact(16));
    let (qr, hr) = (qs.remainder(), hs.remainder());
    for (a, b) in qs.zip(hs) {
        b.convert_to_f32_slice(&mut x);
        let a: &[f32; 16] = a.try_into().expect("16-lane chunk");
        for k in 0..16 {
            acc[k] += a[k] * x[k];
        }
    }
    let n = qr.len().min(hr.len());
    if n > 0 {
        let mut x = [0.0f32; 16];
        hr[..n].convert_to_f32_slice(&mut x[..n]);
        for k in 0..n {
            acc[k] += qr[k] * x[k];
        }
    }
    tree_sum(acc)
}

/// `q · c` for a row of signed byte codes `c` (as long as `q`), in f32: each code converted
/// exactly, 16 lane sums added as a tree, like [`dot_tree`] (the caller applies the codes'
/// scale). Within `γ_w·Σ|q_i·c_i|` of the exact value.
#[inline]
pub fn dot_i8(q: &[f32], c: &[i8]) -> f32 {
    let n = q.len().min(c.len());
    let (q, c) = (&q[..n], &c[..n]);
    let mut acc = [0.0f32; 16];
    let (qs, cs) = (q.chunks_exact(16), c.chunks_exact(16));
    let (qr, cr) = (qs.remainder(), cs.remainder());
    for (a, b) in qs.zip(cs) {
        let a: &[f32; 16] = a.try_into().expect("16-lane chunk");
        let b: &[i8; 16] = b.try_into().expect("16-lane chunk");
        for k in 0..16 {
            acc[k] += a[k] * f32::from(b[k]);
        }
    }
    for (k, (x, &y)) in qr.iter().zip(cr).enumerate() {
        acc[k] += x * f32::from(y);
    }
    tree_sum(acc)
}

/// `a · b` in 16 lane sums added as a tree: a short dependency chain where one inner
/// product's latency matters (a graph search scores one neighbour after another). Not
/// bit-identical to [`dot`]; within the same rounding bound as any order of the sum.
#[inline]
pub fn dot_tree(a: &[f32], b: &[f32]) -> f32 {
    let (mut acc, ra, rb) = lane_sums(a, b);
    for (k, (x, y)) in ra.iter().zip(rb).enumerate() {
        acc[k] += x * y;
    }
    tree_sum(acc)
}

/// The 16 lane sums added pairwise (8 + 8, 4 + 4, 2 + 2, 1 + 1).
#[inline]
fn tree_sum(mut acc: [f32; 16]) -> f32 {
    let mut width = 16;
    while width > 1 {
        width /= 2;
        for k in 0..width {
            acc[k] += acc[k + width];
        }
    }
    acc[0]
}

/// Prefetch every 64-byte cache line of `s` (x86-64; elsewhere nothing).
fn prefetch<T>(s: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        let step = (64 / std::mem::size_of::<T>().max(1)).max(1);
        for x in s.iter().step_by(step) {
            safe_arch::prefetch_t0(x);
        }
        if let Some(last) = s.last() {
            safe_arch::prefetch_t0(last);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = s;
}

/// Order `perm` (row indices into `rows`, `w` wide) so that consecutive runs of
/// [`CodedRows::BLOCK`] are near: split at a block boundary near the median of the rows'
/// projections on their principal direction, ties by index, recursively (a PCA tree's
/// leaves, in order). The direction is found by [`principal_direction`]. On the NAI
/// benchmark's anchors at 10⁶, organized from scratch, a probe (not committed; spec-notes
/// §33) found 40 % of the top tier's rows in blocks whose bound reached the k-th score, and
/// 70 % when split at the widest coordinate.
fn split_into_blocks(rows: &[f32], w: usize, perm: &mut [u32]) {
    let b = CodedRows::BLOCK;
    if perm.len() <= b || w == 0 {
        return;
    }
    let dir = principal_direction(rows, w, perm);
    let project = |r: u32| -> f64 {
        rows[r as usize * w..(r as usize + 1) * w]
            .iter()
            .zip(&dir)
            .map(|(&x, &d)| f64::from(x) * d)
            .sum()
    };
    let mut keyed: Vec<(f64, u32)> = perm.iter().map(|&r| (project(r), r)).collect();
    let mid = (perm.len() / 2).div_ceil(b) * b;
    keyed.select_nth_unstable_by(mid, |x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    for (p, &(_, r)) in perm.iter_mut().zip(&keyed) {
        *p = r;
    }
    let (left, right) = perm.split_at_mut(mid);
    split_into_blocks(rows, w, left);
    split_into_blocks(rows, w, right);
}

/// The direction along which rows `perm` of `rows` spread most, approximately: a few power
/// iterations of their covariance (in f64, deterministic), from the offset of the row
/// farthest from their mean.
fn principal_direction(rows: &[f32], w: usize, perm: &[u32]) -> Vec<f64> {
    const ITERATIONS: usize = 4;
    let row = |r: u32| &rows[r as usize * w..(r as usize + 1) * w];
    let mut mean = vec![0.0f64; w];
    for &r in perm {
        for (m, &x) in mean.iter_mut().zip(row(r)) {
            *m += f64::from(x);
        }
    }
    let k = perm.len() as f64;
    mean.iter_mut().for_each(|m| *m /= k);
    let offset = |r: u32, i: usize| f64::from(row(r)[i]) - mean[i];
    let far = perm
        .iter()
        .map(|&r| ((0..w).map(|i| offset(r, i).powi(2)).sum::<f64>(), r))
        .max_by(|x, y| x.0.total_cmp(&y.0).then(y.1.cmp(&x.1)))
        .map_or(0, |(_, r)| r);
    let mut dir: Vec<f64> = (0..w).map(|i| offset(far, i)).collect();
    for _ in 0..ITERATIONS {
        let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
        if norm == 0.0 {
            break;
        }
        dir.iter_mut().for_each(|d| *d /= norm);
        let mut next = vec![0.0f64; w];
        for &r in perm {
            let p: f64 = (0..w).map(|i| offset(r, i) * dir[i]).sum();
            for (i, n) in next.iter_mut().enumerate() {
                *n += p * offset(r, i);
            }
        }
        dir = next;
    }
    dir
}

/// The smallest f32 at or above `x` (rounded up, not to nearest).
fn next_up_f32(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) >= x {
        f
    } else if f >= 0.0 {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f32::from_bits(f.to_bits() - 1)
    }
}

/// `next_up_f32(x).clamp(0.0, 1.0)`, the bound on a similarity that a score bound takes
/// (but +0 where `x` is in (−2⁻¹⁵⁰, 0), for which that gives −0), without a branch: in
/// [0, 1] an f32 one ulp up is its bits plus one, and whether it is needed is a flag.
#[inline]
fn up_unit(x: f64) -> f32 {
    let x = x.clamp(0.0, 1.0);
    let f = x as f32;
    f32::from_bits(f.to_bits() + u32::from(f64::from(f) < x))
}

/// Build `[√λ_S·Ŝ, √λ_D·D̂]` (see the module docs).
pub fn build_anchor(sensory_weight: f32, sensory: &[f32], drives: &[f32], out: &mut Vec<f32>) {
    out.clear();
    push_sensory_part(sensory_weight, sensory, out);
    push_drive_part(sensory_weight, drives, out);
}

/// Append √λ_S·Ŝ, the sensory part of an anchor.
pub fn push_sensory_part(sensory_weight: f32, sensory: &[f32], out: &mut Vec<f32>) {
    let norm = sensory.iter().map(|x| x * x).sum::<f32>().sqrt();
    if norm > 0.0 {
        let k = sensory_weight.sqrt() / norm;
        out.extend(sensory.iter().map(|x| x * k));
    } else {
        out.extend(std::iter::repeat_n(0.0, sensory.len()));
    }
}

/// Append √λ_D·D̂, the drive part of an anchor (D divided by max(|D|, floor)).
pub fn push_drive_part(sensory_weight: f32, drives: &[f32], out: &mut Vec<f32>) {
    let norm = drives.iter().map(|x| x * x).sum::<f32>().sqrt();
    let k = (1.0 - sensory_weight).sqrt() / norm.max(DRIVE_NORM_FLOOR);
    out.extend(drives.iter().map(|x| x * k));
}

/// The 16 lane sums of `a · b` over the whole 16-wide chunks (lane `k` sums the products
/// at `k`, `k + 16`, …), and the two remainders (of equal length).
#[inline(always)]
fn lane_sums<'a>(a: &'a [f32], b: &'a [f32]) -> ([f32; 16], &'a [f32], &'a [f32]) {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f32; 16];
    let (ca, cb) = (a.chunks_exact(16), b.chunks_exact(16));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        let x: &[f32; 16] = x.try_into().expect("16-lane chunk");
        let y: &[f32; 16] = y.try_into().expect("16-lane chunk");
        for k in 0..16 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc, ra, rb)
}

/// Inner product. Fixed-size 16-lane blocks let the compiler keep the accumulators in
/// full-width vector registers.
#[inline(always)]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    let (acc, ra, rb) = lane_sums(a, b);
    let mut s = 0.0;
    if ra.is_empty() {
        // `acc[k] + 0` is `acc[k]` to the sum (see [`dot4`]).
        for v in acc {
            s += v;
        }
        return s;
    }
    let mut tail = [0.0f32; 16];
    for (k, (x, y)) in ra.iter().zip(rb).enumerate() {
        tail[k] = x * y;
    }
    for k in 0..16 {
        s += acc[k] + tail[k];
    }
    s
}

/// Four inner products of `a` with four rows, each computed with exactly the operations of
/// [`dot`] (so each result is bit-identical to `dot(a, row)`), interleaved so that the four
/// horizontal sums overlap instead of running one after another: a row-major exact scan runs
/// 2.2–2.45× faster (`cargo run --release -p xmmm-evals --example exact_scan`: 10⁶ rows of
/// d = 80 in 23.5 against 57.5 ms, same run).
#[inline]
pub fn dot4(a: &[f32], rows: [&[f32]; 4]) -> [f32; 4] {
    let n = a.len();
    if rows.iter().any(|r| r.len() != n) {
        return rows.map(|r| dot(a, r));
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    if n.is_multiple_of(16) {
        return avx::dot4(a, rows);
    }
    let mut acc = [[0.0f32; 16]; 4];
    let chunks = n / 16;
    for (r, row) in rows.iter().enumerate() {
        for (x, y) in a.chunks_exact(16).zip(row.chunks_exact(16)) {
            let x: &[f32; 16] = x.try_into().expect("16-lane chunk");
            let y: &[f32; 16] = y.try_into().expect("16-lane chunk");
            for k in 0..16 {
                acc[r][k] += x[k] * y[k];
            }
        }
    }
    let mut s = [0.0f32; 4];
    if n == chunks * 16 {
        // No tail: `dot` adds `acc[k] + 0`, which is `acc[k]` for the sum (one that starts at
        // +0 never becomes −0), so the results stay bit-identical with half the additions.
        for k in 0..16 {
            for (s, row) in s.iter_mut().zip(&acc) {
                *s += row[k];
            }
        }
        return s;
    }
    let mut tail = [[0.0f32; 16]; 4];
    for (r, row) in rows.iter().enumerate() {
        for (k, (x, y)) in a[chunks * 16..].iter().zip(&row[chunks * 16..]).enumerate() {
            tail[r][k] = x * y;
        }
    }
    for k in 0..16 {
        for r in 0..4 {
            s[r] += acc[r][k] + tail[r][k];
        }
    }
    s
}

/// [`dot4`] on AVX for widths of whole 16-lane chunks, bit-identical to [`dot`]: each row's 16
/// lane sums are two 8-wide registers (the products and additions of `lane_sums`, lane for
/// lane), then the four rows' lanes are transposed (unpack, shuffle) so that the horizontal
/// sums run as four-wide additions in lane order, `((0 + l₀) + l₁) + … + l₁₅` for each row,
/// as `dot` adds them: 16 additions and 16 shuffles for four rows where the scalar order
/// costs 64 additions and as many extractions. The product pass alone ran 5–24 % faster at
/// d = 64 in a probe, and the exact scan went from 66–67 % to 71–72 % of a paired read
/// (benchmarks.md, nineteenth run).
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
mod avx {
    use safe_arch::{
        add_m128, add_m256, cast_to_m128_from_m256, extract_m128_from_m256, load_unaligned_m256, m128, m256, mul_m256,
        shuffle_m256, unpack_hi_m256, unpack_lo_m256, zeroed_m128, zeroed_m256,
    };

    /// A row's lane sums 0..8 and 8..16.
    #[inline(always)]
    fn lane_sums(a: &[f32], row: &[f32]) -> (m256, m256) {
        let (mut lo, mut hi) = (zeroed_m256(), zeroed_m256());
        for (x, y) in a.chunks_exact(16).zip(row.chunks_exact(16)) {
            let (x0, x1) = x.split_at(8);
            let (y0, y1) = y.split_at(8);
            let load = |v: &[f32]| load_unaligned_m256(v.try_into().expect("8 lanes"));
            lo = add_m256(lo, mul_m256(load(x0), load(y0)));
            hi = add_m256(hi, mul_m256(load(x1), load(y1)));
        }
        (lo, hi)
    }

    /// `s + l₀ + l₁ + … + l₇` in that order, `l_k` holding lane k of rows a, b, c, d.
    #[inline(always)]
    fn add_in_lane_order(s: m128, [a, b, c, d]: [m256; 4]) -> m128 {
        let (ab_lo, ab_hi) = (unpack_lo_m256(a, b), unpack_hi_m256(a, b));
        let (cd_lo, cd_hi) = (unpack_lo_m256(c, d), unpack_hi_m256(c, d));
        // Lane k (k < 4) of the four rows in the low half of `l[k]`, lane k + 4 in its high.
        let l = [
            shuffle_m256::<0x44>(ab_lo, cd_lo),
            shuffle_m256::<0xEE>(ab_lo, cd_lo),
            shuffle_m256::<0x44>(ab_hi, cd_hi),
            shuffle_m256::<0xEE>(ab_hi, cd_hi),
        ];
        let mut s = s;
        for v in l {
            s = add_m128(s, cast_to_m128_from_m256(v));
        }
        for v in l {
            s = add_m128(s, extract_m128_from_m256::<1>(v));
        }
        s
    }

    #[inline]
    pub(super) fn dot4(a: &[f32], rows: [&[f32]; 4]) -> [f32; 4] {
        let sums = rows.map(|r| lane_sums(a, r));
        let s = add_in_lane_order(zeroed_m128(), sums.map(|l| l.0));
        add_in_lane_order(s, sums.map(|l| l.1)).to_array()
    }
}

/// Score rows against `a` in the order `items` gives them: `each(j, payload, dot(a, row(j)))`
/// for every `(j, payload)`, the inner products taken four at a time with [`dot4`] (so each is
/// bit-identical to [`dot`]). For scans that filter rows first and keep the first best.
#[inline]
pub fn dot_each<'r, T: Copy>(
    a: &[f32],
    items: impl IntoIterator<Item = (usize, T)>,
    row: impl Fn(usize) -> &'r [f32],
    mut each: impl FnMut(usize, T, f32),
) {
    let mut pending: [Option<(usize, T)>; 4] = [None; 4];
    let mut held = 0;
    for item in items {
        pending[held] = Some(item);
        held += 1;
        if held == 4 {
            let got = pending.map(|p| p.expect("four held"));
            let d = dot4(a, got.map(|(j, _)| row(j)));
            for ((j, t), d) in got.into_iter().zip(d) {
                each(j, t, d);
            }
            held = 0;
        }
    }
    for &(j, t) in pending[..held].iter().flatten() {
        each(j, t, dot(a, row(j)));
    }
}

/// sim(AS_j, AS(t)) of S0 Eq. 16: the anchor inner product clipped to [0, 1].
#[inline]
pub fn similarity(a: &[f32], b: &[f32]) -> f32 {
    dot(a, b).clamp(0.0, 1.0)
}

/// S0 Eq. 14.
pub fn reinforcement_update(impact: f32, se_pd: f32, alpha: f32) -> f32 {
    (alpha * impact + (1.0 - alpha) * se_pd).clamp(0.0, 1.0)
}

/// S0 Eq. 19.
pub fn rbp_update(impact: f32, delta: f32) -> f32 {
    (impact + delta * (1.0 - impact)).clamp(0.0, 1.0)
}

/// S0 M5.4 drive-pressure global modulation: CS_eff = CS·(1 − α_c·|DE_PD|).
pub fn effective_cs(cs: f32, alpha_c: f32, focus: f32) -> f32 {
    cs * (1.0 - alpha_c * focus.clamp(0.0, 1.0))
}

/// Powers of β for lazy passive decay (S0 Eq. 15 applied once per decay period).
#[derive(Clone, Debug, PartialEq)]
pub struct DecayTable {
    powers: Vec<f32>,
}

impl DecayTable {
    /// Table for the given parameters.
    pub fn new(params: &Params) -> Self {
        let mut powers = vec![1.0f32];
        let mut v = 1.0f32;
        while powers.len() < (1 << 16) {
            v *= params.beta;
            powers.push(v);
            if v < 1e-9 {
                break;
            }
        }
        Self { powers }
    }

    /// The largest factor the table gives (1 when β ≤ 1, as [`Params`] validates): a decayed
    /// IF of a written `f ≥ 0` is at most `f · max_factor()`, which a scan uses to reject a
    /// row from its written IF alone.
    pub fn max_factor(&self) -> f32 {
        self.powers.iter().copied().fold(0.0, f32::max)
    }

    /// β^periods.
    #[inline]
    pub fn factor(&self, periods: u32) -> f32 {
        match self.powers.get(periods as usize) {
            Some(&f) => f,
            None => {
                let last = *self.powers.last().unwrap_or(&0.0);
                if last < 1e-9 { 0.0 } else { last }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db_with(n: usize) -> (AssociationDb, DecayTable) {
        let mut db = AssociationDb::new(2, 1, 0.5);
        let mut a = Vec::new();
        for i in 0..n {
            db.build_anchor(&[1.0, i as f32], &[-0.5], &mut a);
            let s = Snapshot {
                anchor: &a,
                action: MotorAction::Forward,
                prime_drive: 0,
                autonomic: -0.2,
                emotions: &[-0.5, 0.0],
            };
            db.insert(&s, 0.5, 0.1, 0, 0, Origin::Experience);
        }
        (db, DecayTable::new(&Params::default()))
    }

    #[test]
    fn dot4_is_four_dots_bit_for_bit() {
        let mut x = 0x9e37_79b9_u32;
        let mut r = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x as f32 / u32::MAX as f32) * 2.0 - 1.0
        };
        // (On AVX the widths of whole chunks take the transposed kernel.)
        for w in [0, 1, 7, 16, 17, 32, 64, 80, 95, 128] {
            for _ in 0..50 {
                let a: Vec<f32> = (0..w).map(|_| r()).collect();
                let rows: Vec<Vec<f32>> = (0..4).map(|_| (0..w).map(|_| r()).collect()).collect();
                let got = dot4(&a, [&rows[0], &rows[1], &rows[2], &rows[3]]);
                for (g, row) in got.iter().zip(&rows) {
                    assert_eq!(g.to_bits(), dot(&a, row).to_bits(), "width {w}");
                }
            }
        }
        // A width of whole 16-lane chunks, summed as before the tail-free path: every lane
        // plus its (zero) tail lane. Skipping the zero tail must change no bit.
        let reference = |a: &[f32], b: &[f32]| {
            let mut acc = [0.0f32; 16];
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                acc[i % 16] += x * y;
            }
            let tail = [0.0f32; 16];
            let mut s = 0.0f32;
            for k in 0..16 {
                s += acc[k] + tail[k];
            }
            s
        };
        let signed_zeros = vec![-0.0f32; 32];
        for (a, b) in [
            (signed_zeros.clone(), vec![1.0f32; 32]),
            (vec![1.5; 64], signed_zeros.repeat(2)),
        ] {
            assert_eq!(dot(&a, &b).to_bits(), reference(&a, &b).to_bits());
        }
        for w in [16, 32, 64, 80] {
            let a: Vec<f32> = (0..w).map(|_| r()).collect();
            let b: Vec<f32> = (0..w).map(|_| r()).collect();
            assert_eq!(dot(&a, &b).to_bits(), reference(&a, &b).to_bits(), "width {w}");
        }
        // Rows of another length take the per-row path, which `dot` truncates to the shorter.
        let a = [1.0, 2.0, 3.0];
        let got = dot4(&a, [&[1.0, 1.0], &[1.0; 3], &[0.0; 5], &[2.0; 3]]);
        assert_eq!(got, [3.0, 6.0, 0.0, 12.0]);
    }

    #[test]
    fn the_write_log_lists_if_and_autonomic_writes_and_refuses_foreign_cursors() {
        let (mut db, decay) = db_with(8);
        let start = db.write_cursor();
        assert_eq!(db.writes_since(start), Some(&[][..]));
        db.reinforce(AssociationId(3), 0.9, 0.5, &decay, 1);
        db.backpropagate(AssociationId(5), 0.2, &decay, 1);
        db.retag_autonomic(AssociationId(1), 0.5, 0.8);
        db.set_cs(AssociationId(2), 0.3, 1.0); // CS is not logged
        assert_eq!(db.writes_since(start), Some(&[3, 5, 1][..]));
        let mid = db.write_cursor();
        assert_eq!(db.writes_since(mid), Some(&[][..]));
        // A clone is another database; so is one rebuilt from columns.
        let copy = db.clone();
        assert_eq!(copy, db, "the log is not part of the value");
        assert_eq!(copy.writes_since(mid), None);
        let rebuilt = AssociationDb::from_columns(db.clone().into_columns()).unwrap();
        assert_eq!(rebuilt.writes_since(mid), None);
        // Past the kept window, an old cursor is refused, a recent one still served.
        for i in 0..3 * WriteLog::KEEP {
            db.backpropagate(AssociationId((i % 8) as u32), 0.01, &decay, 1);
        }
        assert_eq!(db.writes_since(start), None);
        let recent = db.write_cursor();
        db.reinforce(AssociationId(7), 0.1, 0.5, &decay, 2);
        assert_eq!(db.writes_since(recent), Some(&[7][..]));
    }

    #[test]
    fn dot_tree_is_the_inner_product() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for d in [0usize, 1, 5, 16, 17, 64, 81] {
            let a: Vec<f32> = (0..d).map(|_| rng.random::<f32>() - 0.5).collect();
            let b: Vec<f32> = (0..d).map(|_| rng.random::<f32>() - 0.5).collect();
            let exact: f64 = a.iter().zip(&b).map(|(x, y)| f64::from(*x) * f64::from(*y)).sum();
            let tol = 1e-6 * (1.0 + d as f64);
            assert!((f64::from(dot_tree(&a, &b)) - exact).abs() < tol, "d = {d}");
            // Every lane counts, the remainder's too.
            let ones = vec![1.0f32; d];
            assert_eq!(dot_tree(&ones, &ones), d as f32, "d = {d}");
        }
    }

    #[test]
    fn dot_i8_is_the_inner_product_with_the_codes() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for d in [0usize, 1, 5, 16, 17, 65, 81] {
            let q: Vec<f32> = (0..d).map(|_| rng.random::<f32>() - 0.5).collect();
            let c: Vec<i8> = (0..d).map(|_| rng.random_range(-127i8..=127)).collect();
            let exact: f64 = q.iter().zip(&c).map(|(x, &y)| f64::from(*x) * f64::from(y)).sum();
            let tol = 1e-6 * 127.0 * (1.0 + d as f64);
            assert!((f64::from(dot_i8(&q, &c)) - exact).abs() < tol, "d = {d}");
            // Every lane counts, the remainder's too, and the codes keep their sign.
            assert_eq!(dot_i8(&vec![1.0; d], &vec![-3; d]), -3.0 * d as f32, "d = {d}");
        }
    }

    /// The coded rows' bound is never below `dot` (nor the exact product), and is tight:
    /// within `|q|·(e + slack coefficient)` of the exact product, `e = |a − c − h|` the
    /// code's error. Rows moved by swap removals are coded against their new block's
    /// centre. The batched score bounds equal the one-row bound times the IF.
    #[test]
    fn coded_rows_bound_the_inner_product() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for w in [5usize, 16, 64, 80] {
            let mut rows = CodedRows::default();
            let mut anchors: Vec<Vec<f32>> = Vec::new();
            for i in 0..300 {
                let scale = if i % 7 == 0 { 1e-3 } else { 1.0 / (w as f32).sqrt() };
                let a: Vec<f32> = (0..w).map(|_| rng.random_range(-1.0f32..1.0) * scale).collect();
                let a = if i % 11 == 0 { vec![0.0; w] } else { a };
                rows.push(&a, Written::new(i as f32 / 300.0, i as u32 % 5, i % 4 != 0));
                anchors.push(a);
            }
            for at in [0usize, 17, 150] {
                rows.swap_remove(at);
                anchors.swap_remove(at);
            }
            assert_eq!(rows.len(), anchors.len());
            let mut widest = 0.0f64;
            for _ in 0..40 {
                let q: Vec<f32> = (0..w).map(|_| rng.random_range(-1.0f32..1.0)).collect();
                let qn = CodedRows::query_norm(&q);
                for (m, a) in anchors.iter().enumerate() {
                    let ub = rows.upper_bound(m, &q, qn);
                    let exact: f64 = q.iter().zip(a).map(|(&x, &y)| f64::from(x) * f64::from(y)).sum();
                    let d = dot(&q, a);
                    assert!(
                        f64::from(ub) >= exact && ub >= d,
                        "w {w}, row {m}: bound {ub} under {d} ({exact})"
                    );
                    let [error, coef] = rows.row(m, w).1;
                    assert!(code_error(&rows, m, a) <= f64::from(error), "w {w}, row {m}: code off");
                    let gap = f64::from(ub) - exact;
                    let slack = f64::from(coef) * f64::from(qn);
                    assert!(
                        gap <= f64::from(error) * f64::from(qn) + slack + 1e-6,
                        "w {w}, row {m}: loose by {gap}"
                    );
                    widest = widest.max(gap / slack.max(1e-12));
                }
            }
            assert!(
                widest > 0.1,
                "w {w}: the bound never came near its error term ({widest})"
            );
            let q: Vec<f32> = (0..w).map(|_| rng.random_range(-1.0f32..1.0)).collect();
            let qn = CodedRows::query_norm(&q);
            let mut bounds = Vec::new();
            let decay = DecayTable::new(&Params::default());
            rows.score_bounds(&q, qn, &decay, 7, &mut bounds);
            assert_eq!(bounds.len(), rows.len());
            for (m, (&b, a)) in bounds.iter().zip(&anchors).enumerate() {
                let f = rows.written(m).at(&decay, 7);
                let one = f * rows.upper_bound(m, &q, qn).clamp(0.0, 1.0);
                assert_eq!(b.to_bits(), one.to_bits(), "w {w}, row {m}: batched bound");
                assert!(b >= f * dot(&q, a).clamp(0.0, 1.0), "w {w}, row {m}: score bound");
            }
        }
    }

    /// The tiers after random inserts and IF writes (both directions, three prime drives)
    /// hold exactly the associations a brute-force pass over the written IFs puts there, and
    /// a database rebuilt from its columns (or through serde) has the same tiers.
    #[test]
    fn impact_tiers_track_every_write() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let decay = DecayTable::new(&Params::default());
        let mut db = AssociationDb::new(2, 3, 0.5);
        let mut a = Vec::new();
        for step in 0..4000 {
            if db.is_empty() || rng.random_bool(0.3) {
                db.build_anchor(&[1.0, rng.random()], &[-0.5, 0.1, 0.0], &mut a);
                let s = forward(&a, rng.random_range(0..3u8), &[0.0; 6]);
                // Mostly low IFs, a few high ones, some exactly on a threshold.
                let v = match rng.random_range(0..4) {
                    0 => ImpactTiers::threshold(rng.random_range(0..ImpactTiers::COUNT)),
                    1 => rng.random::<f32>(),
                    _ => rng.random::<f32>() * 0.02,
                };
                db.insert(&s, v, 0.1, step, 0, Origin::Experience);
            } else {
                let id = AssociationId(rng.random_range(0..db.len() as u32));
                if rng.random_bool(0.5) {
                    db.backpropagate(id, rng.random::<f32>() * 0.5, &decay, 0);
                } else {
                    db.reinforce(id, rng.random::<f32>() * 0.1, 0.5, &decay, 0);
                }
            }
        }
        let tiers = db.impact_tiers();
        assert_eq!(tiers.len(), db.len());
        let mut listed = 0;
        for pd in 0..3u8 {
            for t in 0..ImpactTiers::COUNT {
                let mut got: Vec<u32> = (0..=t).flat_map(|u| tiers.members(pd, u).iter().copied()).collect();
                got.sort_unstable();
                let want: Vec<u32> = (0..db.len() as u32)
                    .filter(|&j| {
                        let id = AssociationId(j);
                        db.prime_drive(id) == pd && db.impact_written(id) > ImpactTiers::threshold(t)
                    })
                    .collect();
                assert_eq!(got, want, "prime drive {pd}, tier {t}");
                if let Some(rows) = tiers.member_codes(pd, t) {
                    let ids = tiers.members(pd, t);
                    assert_eq!(rows.len(), ids.len());
                    for (m, &j) in ids.iter().enumerate() {
                        let id = AssociationId(j);
                        let a = db.anchor(id);
                        let [error, _] = rows.row(m, db.width()).1;
                        let written = rows.written(m);
                        assert_eq!(
                            written.impact,
                            db.impact_written(id),
                            "prime drive {pd}, tier {t}: written IF"
                        );
                        for now in [0, 3, 40] {
                            assert_eq!(
                                written.at(&decay, now).to_bits(),
                                db.impact_at(id, &decay, now).to_bits(),
                                "prime drive {pd}, tier {t}: decayed IF"
                            );
                        }
                        let off = code_error(rows, m, a);
                        assert!(off <= f64::from(error), "prime drive {pd}, tier {t}: row off by {off}");
                        assert_eq!(rows.anchor(m, db.width()), a, "prime drive {pd}, tier {t}: anchor copy");
                    }
                }
                listed += want.len();
            }
        }
        assert!(listed > 1000, "the writes reached the tiers ({listed})");
        let rebuilt = AssociationDb::from_columns(db.clone().into_columns()).unwrap();
        assert_eq!(rebuilt, db);
        assert_eq!(rebuilt.impact_tiers(), db.impact_tiers());
        let text = serde_json::to_string(&db).unwrap();
        let back: AssociationDb = serde_json::from_str(&text).unwrap();
        assert_eq!(back, db);
        assert_eq!(back.impact_tiers().len(), db.len());
        assert_eq!(ImpactTiers::tier_of(0.5), 2, "on a threshold is not above it");
        assert_eq!(ImpactTiers::tier_of(1.0), 0);
        assert_eq!(ImpactTiers::tier_of(0.003), ImpactTiers::NONE);
    }

    /// The copied tiers' block bounds hold through inserts, IF writes in both directions and
    /// the reorderings they trigger: every block bounds every member's score as the NAI
    /// computes it (IF now from the database times `dot` with the anchor), in every decay
    /// period tried; the rows still match their lists; and once organized, the blocks of
    /// clustered anchors inserted in random order are tight enough that most of them fall
    /// below the best score for a query at one of 8 clusters (they would not, with blocks of
    /// insertion order).
    #[test]
    fn copied_tier_blocks_bound_their_members_through_every_change() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let decay = DecayTable::new(&Params::default());
        let mut db = AssociationDb::new(6, 2, 0.5);
        let centres: Vec<Vec<f32>> = (0..8)
            .map(|_| (0..6).map(|_| rng.random_range(-1.0f32..1.0)).collect())
            .collect();
        let mut a = Vec::new();
        let mut organized = 0usize;
        let mut last_changes = 0usize;
        for step in 0..6000u32 {
            if db.len() < 200 || rng.random_bool(0.6) {
                let c = &centres[rng.random_range(0..centres.len())];
                let s: Vec<f32> = c.iter().map(|&x| x + rng.random_range(-0.01f32..0.01)).collect();
                db.build_anchor(&s, &[0.2, -0.1], &mut a);
                let snap = forward(&a, rng.random_range(0..2u8), &[0.0; 4]);
                db.insert(
                    &snap,
                    0.26 + 0.74 * rng.random::<f32>(),
                    0.1,
                    u64::from(step),
                    step / 50,
                    Origin::Experience,
                );
            } else {
                let id = AssociationId(rng.random_range(0..db.len() as u32));
                if rng.random_bool(0.5) {
                    db.backpropagate(id, rng.random::<f32>() * 0.5, &decay, step / 50);
                } else {
                    db.reinforce(id, rng.random::<f32>() * 0.2, 0.5, &decay, step / 50);
                }
            }
            let rows = db.impact_tiers().member_codes(0, 0).unwrap();
            if rows.changes < last_changes {
                organized += 1;
            }
            last_changes = rows.changes;
        }
        assert!(organized >= 2, "the tier was reorganized ({organized} times)");
        let (blocks, below) = check_blocks(&db, &decay);
        // Rows moved into blocks by removals since the last organize widen them: fewer fall
        // below, and all still bound.
        for p in 0..2 {
            for t in 0..ImpactTiers::COPIED {
                db.tiers.organize(p, t);
            }
        }
        let (organized_blocks, organized_below) = check_blocks(&db, &decay);
        assert!(
            organized_below * 2 > organized_blocks,
            "organized blocks of 8 clusters pass over most blocks ({organized_below} of {organized_blocks} \
             below the best score; {below} of {blocks} before)"
        );
    }

    /// A snapshot of moving forward, with no autonomic drive.
    fn forward<'a>(anchor: &'a [f32], prime_drive: u8, emotions: &'a [f32]) -> Snapshot<'a> {
        Snapshot {
            anchor,
            action: MotorAction::Forward,
            prime_drive,
            autonomic: 0.0,
            emotions,
        }
    }

    /// `|a − c − h|` in f64: how far row `m`'s code is from its anchor's offset from its
    /// block's centre.
    fn code_error(rows: &CodedRows, m: usize, a: &[f32]) -> f64 {
        let w = a.len();
        let (half, _) = rows.row(m, w);
        let c = rows.centre(m / CodedRows::BLOCK, w);
        a.iter()
            .zip(c)
            .zip(half)
            .map(|((&v, &c), &h)| (f64::from(v) - f64::from(c) - f64::from(h.to_f32())).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Check every copied tier's rows and blocks against the database; count the blocks,
    /// and those whose bound is below the best score, for queries at members in period 0.
    fn check_blocks(db: &AssociationDb, decay: &DecayTable) -> (usize, usize) {
        let tiers = db.impact_tiers();
        let w = db.width();
        let (mut blocks, mut below) = (0usize, 0usize);
        for pd in 0..2u8 {
            for t in 0..ImpactTiers::COPIED {
                let ids = tiers.members(pd, t);
                let rows = tiers.member_codes(pd, t).unwrap();
                assert_eq!(rows.len(), ids.len());
                assert_eq!(rows.block_count(), ids.len().div_ceil(CodedRows::BLOCK));
                for (m, &j) in ids.iter().enumerate() {
                    assert_eq!(tiers.tier(AssociationId(j)) as usize, t);
                    assert_eq!(rows.written(m).impact, db.impact_written(AssociationId(j)));
                    let [error, _] = rows.row(m, w).1;
                    assert!(
                        code_error(rows, m, db.anchor(AssociationId(j))) <= f64::from(error),
                        "pd {pd}, tier {t}, row {m} is not its member's"
                    );
                    assert_eq!(
                        rows.anchor(m, w),
                        db.anchor(AssociationId(j)),
                        "pd {pd}, tier {t}, row {m}'s anchor"
                    );
                }
                for qi in 0..20 {
                    let q = db.anchor(AssociationId(ids[(qi * 7919) % ids.len().max(1)])).to_vec();
                    let qn = CodedRows::query_norm(&q);
                    for now in [0, 40, 200] {
                        let mut bounds = Vec::new();
                        rows.block_bounds(&q, qn, decay, now, &mut bounds);
                        assert_eq!(bounds.len(), rows.block_count());
                        let mut best = 0.0f32;
                        for (m, &j) in ids.iter().enumerate() {
                            let id = AssociationId(j);
                            let score = db.impact_at(id, decay, now) * dot(&q, db.anchor(id)).clamp(0.0, 1.0);
                            let b = bounds[m / CodedRows::BLOCK];
                            assert!(
                                b >= score,
                                "pd {pd}, tier {t}, row {m}, period {now}: block bound {b} < {score}"
                            );
                            best = best.max(score);
                        }
                        if now == 0 {
                            blocks += bounds.len();
                            below += bounds.iter().filter(|&&b| b < best).count();
                        }
                    }
                }
            }
        }
        (blocks, below)
    }

    #[test]
    fn anchor_is_weighted_unit_parts_and_self_similarity_is_one() {
        let mut a = Vec::new();
        build_anchor(0.7, &[3.0, 4.0], &[-0.8, 0.0], &mut a);
        let s: f32 = a[..2].iter().map(|x| x * x).sum();
        let d: f32 = a[2..].iter().map(|x| x * x).sum();
        assert!((s - 0.7).abs() < 1e-6 && (d - 0.3).abs() < 1e-6);
        assert!((similarity(&a, &a) - 1.0).abs() < 1e-6);
        // A weak drive vector is not stretched: |D| = 0.1 < floor 0.25.
        build_anchor(0.7, &[1.0, 0.0], &[0.1, 0.0], &mut a);
        let d: f32 = a[2..].iter().map(|x| x * x).sum();
        assert!((d - 0.3 * 0.16).abs() < 1e-6, "{d}");
    }

    #[test]
    fn eq16_same_senses_different_drive_state_is_less_similar() {
        let (mut hungry, mut thirsty) = (Vec::new(), Vec::new());
        build_anchor(0.7, &[1.0, 0.0], &[-0.8, 0.0], &mut hungry);
        build_anchor(0.7, &[1.0, 0.0], &[0.0, -0.8], &mut thirsty);
        assert!(
            (similarity(&hungry, &thirsty) - 0.7).abs() < 1e-6,
            "only the sensory part matches"
        );
        let mut sated = Vec::new();
        build_anchor(0.7, &[1.0, 0.0], &[0.8, 0.0], &mut sated);
        assert!(
            (similarity(&hungry, &sated) - 0.4).abs() < 1e-6,
            "opposite drive sign subtracts"
        );
    }

    #[test]
    fn eq14_running_average() {
        assert!((reinforcement_update(0.5, 1.0, 0.9) - 0.55).abs() < 1e-6);
        assert!((reinforcement_update(0.5, 0.0, 0.9) - 0.45).abs() < 1e-6);
        assert_eq!(reinforcement_update(1.0, 1.0, 0.9), 1.0);
    }

    #[test]
    fn eq19_diminishing_returns_and_clip() {
        assert!((rbp_update(0.2, 0.5) - 0.6).abs() < 1e-6, "0.2 + 0.5·0.8");
        assert_eq!(rbp_update(1.0, 0.5), 1.0, "saturated gets nothing");
        assert_eq!(rbp_update(0.5, 3.0), 1.0, "clipped");
    }

    #[test]
    fn eq15_lazy_passive_decay_per_period() {
        let (mut db, decay) = db_with(1);
        let id = AssociationId(0);
        assert_eq!(db.impact_at(id, &decay, 0), 0.5);
        assert!((db.impact_at(id, &decay, 1) - 0.49).abs() < 1e-6, "β = 0.98 once");
        assert!((db.impact_at(id, &decay, 10) - 0.5 * 0.98f32.powi(10)).abs() < 1e-6);
        assert_eq!(db.impact_at(id, &decay, 100_000), 0.0, "long-forgotten");
        // A write materialises the decayed value and restarts decay from it.
        let (old, new) = db.backpropagate(id, 0.5, &decay, 10);
        assert!((old - 0.5 * 0.98f32.powi(10)).abs() < 1e-6);
        assert!((new - (old + 0.5 * (1.0 - old))).abs() < 1e-6);
        assert_eq!(db.impact_at(id, &decay, 10), new);
    }

    #[test]
    fn non_modifiable_partition_is_never_changed() {
        let mut db = AssociationDb::new(2, 1, 0.5);
        let decay = DecayTable::new(&Params::default());
        let mut a = Vec::new();
        db.build_anchor(&[1.0, 0.0], &[-1.0], &mut a);
        let s = Snapshot {
            anchor: &a,
            action: MotorAction::Withdraw,
            prime_drive: 0,
            autonomic: -1.0,
            emotions: &[-1.0, 0.0],
        };
        let id = db.insert(&s, 1.0, 0.9, 0, 0, Origin::Phobia);
        assert_eq!(db.impact_at(id, &decay, 1_000_000), 1.0, "no passive decay");
        assert_eq!(db.reinforce(id, 0.0, 0.9, &decay, 5).1, 1.0);
        assert_eq!(db.backpropagate(id, 1.0, &decay, 5).1, 1.0);
        db.set_cs(id, 0.0, 0.95);
        assert_eq!(db.correlation_sensitivity(id), 0.9);
        let safe = Snapshot { autonomic: 0.5, ..s };
        db.update(id, &safe, 0.9, 99);
        assert_eq!(db.autonomic(id), -1.0);
        assert_eq!(db.non_modifiable().collect::<Vec<_>>(), vec![id]);
    }

    #[test]
    fn cs_effective_floor() {
        assert!((effective_cs(0.10, 0.5, 0.8) - 0.06).abs() < 1e-6);
        assert_eq!(effective_cs(0.10, 0.5, 0.0), 0.10);
    }

    #[test]
    fn update_blends_and_refreshes_time() {
        let (mut db, _) = db_with(2);
        let a = db.anchor(AssociationId(1)).to_vec();
        let s = Snapshot {
            anchor: &a,
            action: MotorAction::Forward,
            prime_drive: 0,
            autonomic: 0.8,
            emotions: &[0.0, 1.0],
        };
        db.update(AssociationId(1), &s, 0.9, 42);
        assert_eq!(db.cycle(AssociationId(1)), 42);
        assert!((db.autonomic(AssociationId(1)) - (0.9 * -0.2 + 0.1 * 0.8)).abs() < 1e-6);
        assert_eq!(db.created(AssociationId(1)), 0);
    }

    #[test]
    fn columns_round_trip_and_bad_columns_are_named() {
        let (mut db, _) = db_with(3);
        let mut a = Vec::new();
        db.build_anchor(&[0.0, 1.0], &[-1.0], &mut a);
        let s = Snapshot {
            anchor: &a,
            action: MotorAction::Withdraw,
            prime_drive: 0,
            autonomic: -1.0,
            emotions: &[-1.0, 0.0],
        };
        db.insert(&s, 1.0, 0.9, 4, 0, Origin::Phobia);
        let c = db.columns();
        let owned = AssociationColumns {
            sensory_width: c.sensory_width,
            drive_count: c.drive_count,
            sensory_weight: c.sensory_weight,
            anchors: c.anchors.to_vec(),
            impact: c.impact.to_vec(),
            written_period: c.written_period.to_vec(),
            cs: c.cs.to_vec(),
            cycle: c.cycle.to_vec(),
            created: c.created.to_vec(),
            action: c.action.to_vec(),
            prime_drive: c.prime_drive.to_vec(),
            autonomic: c.autonomic.to_vec(),
            emotions: c.emotions.to_vec(),
            modifiable: c.modifiable.to_vec(),
            origin: c.origin.to_vec(),
            provenance: c.provenance.clone(),
            impact_bound: c.impact_bound,
        };
        assert_eq!(AssociationDb::from_columns(owned.clone()).unwrap(), db);
        let mut bad = owned.clone();
        bad.cs.pop();
        assert!(matches!(
            AssociationDb::from_columns(bad).unwrap_err(),
            SpecError::BadColumn { column: "cs", .. }
        ));
        let mut bad = owned;
        bad.action[0] = 200;
        assert!(matches!(
            AssociationDb::from_columns(bad).unwrap_err(),
            SpecError::BadColumn { column: "action", .. }
        ));
    }

    #[test]
    fn dot_matches_naive() {
        let a: Vec<f32> = (0..37).map(|i| i as f32 * 0.1).collect();
        let b: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.01).collect();
        let naive: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - naive).abs() < 1e-3);
    }
}
