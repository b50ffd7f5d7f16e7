//! The agent: one logic-loop cycle from a sensory state to a motor command (S0 "Logic loop
//! pseudocode", M2–M10), written as a flat list of named stages in the order the paper gives.
//!
//! ```text
//! sensing → drives → gut feel → autonomic stress → emotions → BSOR → Body Map
//!   → Linking (prime drive, Focus, mode) → reflex and phobia check → contextual recall
//!   → Motion → satiation / RBP / CS → store or update A(t) (Eq. 14) → temporal buffer
//! ```
//!
//! [`AgentState`] is everything a checkpoint must keep; the rest of [`Agent`] is configuration
//! resolved at construction or scratch reused between cycles.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::association::{
    AssociationDb, AssociationId, DecayTable, Origin, Provenance, Snapshot, build_anchor, dot, push_drive_part,
    push_sensory_part, rbp_update,
};
use crate::bsor::{BsorOutput, BsorSign, BsorState, enhance_deprivation, enhance_satiation};
use crate::drive::{self, Coupling, DerivedIndex, Drive, DriveClass, DriveSpec, DriveState, Law};
use crate::emotion::{BodyMap, Emotion, perceived_emotion};
use crate::error::{SpecError, StepError};
use crate::linking::{self, ThreadingMode};
use crate::motion::{ActionSource, MotionInputs, arbitrate};
use crate::params::{BondingSatiation, Params, RbpExecutedCredit};
use crate::rbp::{TemporalBuffer, rbp_increment};
use crate::reflex::{Reflex, ReflexSpec};
use crate::seams::{AssociationView, CandidateRetrieval, ContextQuery, GutFeel, Recall, SerialScan, Threading};
use crate::threading::{EcbContent, ThreadingState};
use crate::world::{MotorAction, MotorCommand, Percept, PerceptSpec, Tutor};

/// Range of a seeded association's IF (S4 H2.8).
pub const SEED_IMPACT_RANGE: (f32, f32) = (0.05, 0.20);

/// An agent's body plan: its drives, their couplings and its reflexes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSpec {
    /// The drives, in Body Map order.
    pub drives: Vec<DriveSpec>,
    /// Suppressive couplings (S0 M2.5-i).
    #[serde(default)]
    pub couplings: Vec<Coupling>,
    /// Reflexes, in priority order.
    #[serde(default)]
    pub reflexes: Vec<ReflexSpec>,
}

/// Accelerator planes plugged into the core's seams; `None` uses the serial reference.
#[derive(Default)]
pub struct Planes {
    /// Candidate retrieval (Plane 1, NAI).
    pub retrieval: Option<Box<dyn CandidateRetrieval + Send>>,
    /// Gut feel (Plane 2, NGA).
    pub gut_feel: Option<Box<dyn GutFeel + Send>>,
    /// Threading (Plane 3, NTA).
    pub threading: Option<Box<dyn Threading + Send>>,
}

/// A seed association produced by a seed source (S4 Plane 4, H2.7): the core decides what
/// of it enters the database.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedAssociation {
    /// Sensory state S, one value per sensory channel.
    pub sensory: Vec<f32>,
    /// Signed drive vector D, one value per drive.
    pub drives: Vec<f32>,
    /// The action.
    pub action: MotorAction,
    /// The drive it relieves (its prime drive).
    pub prime_drive: usize,
    /// Signed autonomic emotion.
    pub autonomic: f32,
    /// Emotion vector [DE_1, SE_1, …].
    pub emotions: Vec<f32>,
    /// Proposed IF (clamped into [`SEED_IMPACT_RANGE`]).
    pub impact: f32,
    /// Where it came from.
    pub provenance: Option<Provenance>,
}

/// What a seed source is told about the agent.
pub struct SeedContext<'a> {
    /// The world's channels.
    pub percept_spec: &'a PerceptSpec,
    /// Drive names in order.
    pub drive_names: &'a [String],
}

/// A source of seed associations before the first cycle (DESIGN "authority seam": seeding).
pub trait SeedSource {
    /// The seeds to offer.
    fn seeds(&mut self, context: &SeedContext<'_>) -> Vec<SeedAssociation>;
}

/// Everything about an agent that must survive a checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentState {
    /// Cycles completed.
    pub cycle: u64,
    /// Per-drive state.
    pub drives: Vec<DriveState>,
    /// Body Map emotion values of the previous cycle (for the rising-urgency tie-break).
    pub previous_values: Vec<f32>,
    /// The prime drive of the previous cycle.
    pub previous_prime: Option<usize>,
    /// BSOR.
    pub bsor: BsorState,
    /// TB.
    pub temporal_buffer: TemporalBuffer,
    /// TC, ECB and outcome bookkeeping.
    pub threading: ThreadingState,
    /// 𝒜.
    pub db: AssociationDb,
    /// The random-number generator.
    pub rng: ChaCha8Rng,
    /// The exploratory action and the cycles it has left.
    pub exploration: (MotorAction, u32),
    /// Whether the agent sleeps (motor output suppressed).
    pub asleep: bool,
}

/// One drive's line in a cycle record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DriveRecord {
    /// ES_i.
    pub es: f32,
    /// D_i as placed in the Body Map (BSOR-enhanced).
    pub d: f32,
    /// A satiation event this cycle (Eq. 28).
    pub satiation_event: bool,
}

/// Why an IF changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IfCause {
    /// S0 Eq. 14 during the satiation regime of the prime drive.
    Reinforcement,
    /// S0 Eq. 18–19 at a satiation event.
    Backpropagation,
}

/// One IF change.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IfUpdate {
    /// The association.
    pub id: AssociationId,
    /// IF before.
    pub old: f32,
    /// IF after.
    pub new: f32,
    /// Why.
    pub cause: IfCause,
}

/// An RBP pass: which drive's satiation event triggered it and with what SE.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbpEvent {
    /// The drive.
    pub drive: usize,
    /// SE at the event.
    pub satiation: f32,
}

/// Wall-clock time per stage of the last cycle, in nanoseconds (not part of the trace).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    /// Sensing and drives.
    pub drives_ns: u64,
    /// Gut feel.
    pub gut_feel_ns: u64,
    /// AS, emotions, BSOR, Body Map, Linking.
    pub emotion_ns: u64,
    /// Contextual recall and threading.
    pub retrieval_ns: u64,
    /// Motion, satiation/RBP, store.
    pub learning_ns: u64,
}

/// The per-cycle record of the agent's internal state (DESIGN "Runs and their outputs").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleRecord {
    /// The cycle index t.
    pub cycle: u64,
    /// Simulated time in seconds.
    pub time_s: f64,
    /// Indices of the sensory channels above threshold.
    pub senses: Vec<u16>,
    /// Every drive.
    pub drives: Vec<DriveRecord>,
    /// GF(t).
    pub gut_feel: f32,
    /// ES_AS(t).
    pub stress: f32,
    /// BSOR.
    pub bsor: BsorOutput,
    /// PD(t).
    pub prime_drive: usize,
    /// Focus(t).
    pub focus: f32,
    /// θ_act after stress modulation.
    pub theta: f32,
    /// Threading mode.
    pub mode: ThreadingMode,
    /// Directed threading was needed but threading is disabled (lesion).
    pub threading_blocked: bool,
    /// CS_eff for an association at the default CS.
    pub cs_eff: f32,
    /// Threading Cache: (id, IF·sim).
    pub tc: Vec<(AssociationId, f32)>,
    /// ECB.
    pub ecb: EcbContent,
    /// The executed action.
    pub action: MotorAction,
    /// MC(t).
    pub command: MotorCommand,
    /// Where the action came from.
    pub source: ActionSource,
    /// Drives with a satiation event.
    pub satiation_events: Vec<usize>,
    /// The RBP pass, if one ran.
    pub rbp: Option<RbpEvent>,
    /// IF changes.
    pub if_updates: Vec<IfUpdate>,
    /// CS changes: (id, new CS).
    pub cs_updates: Vec<(AssociationId, f32)>,
    /// The association A(t) was stored as or merged into.
    pub stored: AssociationId,
    /// Whether A(t) was a new entry.
    pub stored_new: bool,
    /// |𝒜| after the cycle.
    pub associations: usize,
    /// Whether the agent was asleep.
    pub asleep: bool,
    /// Stage timings (skipped in traces: they differ between runs).
    #[serde(skip)]
    pub timings: StageTimes,
}

#[derive(Default)]
struct Scratch {
    sensory: Vec<f32>,
    sensory_anchor: Vec<f32>,
    anchor: Vec<f32>,
    key: Vec<f32>,
    emotions: Vec<Emotion>,
    values: Vec<f32>,
    emotion_vector: Vec<f32>,
    ids: Vec<AssociationId>,
    extra: Vec<AssociationId>,
    /// This cycle's failures that apply here (sorted), for the directed rescore.
    rejected_here: Vec<AssociationId>,
    scored: Vec<(AssociationId, f32, f32)>,
}

/// An XMMM agent.
pub struct Agent {
    params: Params,
    spec: AgentSpec,
    percept_spec: PerceptSpec,
    drives: Vec<Drive>,
    names: Vec<String>,
    classes: Vec<DriveClass>,
    complement: Vec<bool>,
    /// Weight of each sensory channel in an anchor's sensory part (`proprioceptive_weight`
    /// on proprioceptive channels, 1 elsewhere); `None` when every weight is 1.
    anchor_weights: Option<Vec<f32>>,
    couplings: Vec<(usize, usize, f32)>,
    reflexes: Vec<(String, Reflex)>,
    derived: DerivedIndex,
    decay: DecayTable,
    state: AgentState,
    serial: SerialScan,
    planes: Planes,
    body_map: BodyMap,
    scratch: Scratch,
    record: CycleRecord,
    /// Learning frozen (evaluation switch, not state): see [`Agent::set_learning_frozen`].
    learning_frozen: bool,
}

fn drive_index(names: &[String], owner: &str, key: &'static str, name: &str) -> Result<usize, SpecError> {
    names
        .iter()
        .position(|n| n == name)
        .ok_or_else(|| SpecError::UnknownDrive {
            owner: owner.to_string(),
            key,
            drive: name.to_string(),
        })
}

impl Agent {
    /// Build an agent for a world with the given channels; `seed` seeds all its randomness.
    pub fn new(params: Params, spec: AgentSpec, percept_spec: PerceptSpec, seed: u64) -> Result<Self, SpecError> {
        params.validate()?;
        if spec.drives.len() > 255 {
            return Err(SpecError::TooManyDrives(spec.drives.len()));
        }
        let names: Vec<String> = spec.drives.iter().map(|d| d.name.clone()).collect();
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(SpecError::DuplicateDrive(n.clone()));
            }
        }
        let drives = spec
            .drives
            .iter()
            .map(|d| Drive::resolve(d, &percept_spec, &params))
            .collect::<Result<Vec<_>, _>>()?;
        let mut derived = DerivedIndex::default();
        for (i, d) in drives.iter().enumerate() {
            match d.law {
                Law::Stress => derived.stress = Some(i),
                Law::Anger => derived.anger = Some(i),
                Law::Fear => derived.fear = Some(i),
                _ => {}
            }
        }
        let couplings = spec
            .couplings
            .iter()
            .map(|c| {
                let owner = format!("coupling {} → {}", c.from, c.to);
                if !(0.0..=1.0).contains(&c.alpha) {
                    return Err(SpecError::BadValue {
                        owner,
                        key: "alpha",
                        value: c.alpha,
                        allowed: "a value in [0, 1]",
                    });
                }
                Ok((
                    drive_index(&names, &owner, "to", &c.to)?,
                    drive_index(&names, &owner, "from", &c.from)?,
                    c.alpha,
                ))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let reflexes = spec
            .reflexes
            .iter()
            .map(|r| Ok((r.name.clone(), Reflex::resolve(r, &percept_spec, &names)?)))
            .collect::<Result<Vec<_>, SpecError>>()?;
        let complement = drives
            .iter()
            .map(|d| matches!(d.law, Law::Bonding { .. }) && params.bonding_satiation == BondingSatiation::Complement)
            .collect();
        let anchor_weights = (params.proprioceptive_weight != 1.0).then(|| {
            percept_spec
                .sensory
                .iter()
                .map(|c| {
                    if c.modality == crate::world::Modality::Proprioceptive {
                        params.proprioceptive_weight
                    } else {
                        1.0
                    }
                })
                .collect()
        });
        let states: Vec<DriveState> = drives
            .iter()
            .zip(&spec.drives)
            .map(|(d, s)| d.initial_state(s.initial_cv))
            .collect();
        let n = drives.len();
        let state = AgentState {
            cycle: 0,
            drives: states,
            previous_values: vec![0.0; n],
            previous_prime: None,
            bsor: BsorState::default(),
            temporal_buffer: TemporalBuffer::new(params.k_tb as usize),
            threading: ThreadingState::default(),
            db: AssociationDb::new(percept_spec.sensory.len(), n, params.sensory_weight),
            rng: ChaCha8Rng::seed_from_u64(seed),
            exploration: (MotorAction::Forward, 0),
            asleep: false,
        };
        Ok(Self {
            decay: DecayTable::new(&params),
            classes: spec.drives.iter().map(|d| d.class).collect(),
            params,
            spec,
            percept_spec,
            drives,
            names,
            complement,
            anchor_weights,
            couplings,
            reflexes,
            derived,
            state,
            serial: SerialScan::new(),
            planes: Planes::default(),
            body_map: BodyMap::default(),
            scratch: Scratch::default(),
            record: CycleRecord::empty(),
            learning_frozen: false,
        })
    }

    /// Reserve room for `additional` more associations (avoids reallocation pauses).
    pub fn reserve_associations(&mut self, additional: usize) {
        self.state.db.reserve(additional);
    }

    /// Freeze or unfreeze learning (an evaluation switch for the frozen test regime of the
    /// generalisation eval, not part of the model): while frozen, the cycle stores no
    /// association, updates none (no Eq. 13 merge, no Eq. 14 reinforcement, no Eq. 18–19
    /// backpropagation, no CS tightening or relaxation) and pushes nothing into the temporal
    /// buffer. Drives, emotions, recall, the Threading Cache/ECB working memory and motion run
    /// as usual, and passive decay (Eq. 15) still follows simulated time. The record's
    /// `stored` is then `AssociationId(u32::MAX)` with `stored_new` false. Not saved in
    /// checkpoints; a new agent is unfrozen.
    pub fn set_learning_frozen(&mut self, frozen: bool) {
        self.learning_frozen = frozen;
    }

    /// Whether learning is frozen (see [`Agent::set_learning_frozen`]).
    pub fn learning_frozen(&self) -> bool {
        self.learning_frozen
    }

    /// Plug accelerator planes into the seams.
    pub fn set_planes(&mut self, planes: Planes) {
        self.planes = planes;
    }

    /// The name of the plane serving each seam, `None` where the serial reference serves it:
    /// `[("retrieval", …), ("gut_feel", …), ("threading", …)]` (for reports and checkpoints).
    pub fn plane_names(&self) -> [(&'static str, Option<&'static str>); 3] {
        [
            ("retrieval", self.planes.retrieval.as_ref().map(|p| p.name())),
            ("gut_feel", self.planes.gut_feel.as_ref().map(|p| p.name())),
            ("threading", self.planes.threading.as_ref().map(|p| p.name())),
        ]
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The body plan.
    pub fn spec(&self) -> &AgentSpec {
        &self.spec
    }

    /// The world's channels this agent was built for.
    pub fn percept_spec(&self) -> &PerceptSpec {
        &self.percept_spec
    }

    /// Drive names in order.
    pub fn drive_names(&self) -> &[String] {
        &self.names
    }

    /// Index of the drive called `name`.
    pub fn drive_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The checkpointable state.
    pub fn state(&self) -> &AgentState {
        &self.state
    }

    /// Replace the state (checkpoint load); the shapes must match this agent.
    pub fn restore_state(&mut self, state: AgentState) -> Result<(), SpecError> {
        if state.drives.len() != self.drives.len()
            || state.db.drive_count() != self.drives.len()
            || state.db.sensory_width() != self.percept_spec.sensory.len()
        {
            return Err(SpecError::BadValue {
                owner: "checkpoint".into(),
                key: "state",
                value: state.drives.len() as f32,
                allowed: "a state with this agent's drive and channel counts",
            });
        }
        self.state = state;
        self.serial = SerialScan::new();
        Ok(())
    }

    /// The Association Database (read-only).
    pub fn associations(&self) -> &AssociationDb {
        &self.state.db
    }

    /// A read-only view for planes and reports.
    pub fn view(&self) -> AssociationView<'_> {
        AssociationView::new(&self.state.db, &self.decay, self.period(), self.state.cycle)
    }

    /// The Body Map of the last cycle.
    pub fn body_map(&self) -> &BodyMap {
        &self.body_map
    }

    /// The record of the last cycle.
    pub fn record(&self) -> &CycleRecord {
        &self.record
    }

    /// Set a drive's control variables (every component of a multi-variable drive) to `cv`
    /// and its error signal to match, as an experimenter's manipulation would (a fasted
    /// start, S1 §6.1; drive-state manipulation, S2 §2.3). Derived drives (AS, anger, fear)
    /// cannot be set: they follow the others. Returns false for an unknown or derived drive.
    pub fn set_drive_level(&mut self, name: &str, cv: f32) -> bool {
        let Some(i) = self.drive_index(name) else { return false };
        if self.drives[i].is_derived() || !cv.is_finite() {
            return false;
        }
        let s = &mut self.state.drives[i];
        for c in &mut s.cv {
            *c = cv.clamp(0.0, 1.0);
        }
        s.es = cv.clamp(0.0, 1.0);
        s.es_prev = s.es;
        s.des_prev = 0.0;
        s.hold_cycles = 0;
        // The SB drive's ES is a function of absence time (S1.2): set the time that gives it.
        if let Law::Bonding { k_dep, .. } = self.drives[i].law {
            s.absence_s = s.es / k_dep.max(f32::MIN_POSITIVE);
        }
        true
    }

    /// Put the agent to sleep or wake it (S3 sleep dreaming: motor output suppressed,
    /// threading and RBP continue).
    pub fn set_asleep(&mut self, asleep: bool) {
        self.state.asleep = asleep;
    }

    fn period(&self) -> u32 {
        (self.state.cycle / self.params.decay_period_cycles as u64).min(u32::MAX as u64) as u32
    }

    /// Insert seed associations before the first cycle (S4 Plane 4): IF clamped into
    /// [0.05, 0.20] (H2.8), t = 0, origin Seed. Seeds of the wrong shape are skipped; returns
    /// how many entered.
    pub fn seed(&mut self, source: &mut dyn SeedSource) -> usize {
        let ctx = SeedContext {
            percept_spec: &self.percept_spec,
            drive_names: &self.names,
        };
        let seeds = source.seeds(&ctx);
        let mut n = 0;
        let mut anchor = Vec::new();
        for s in seeds {
            let ok = s.sensory.len() == self.percept_spec.sensory.len()
                && s.drives.len() == self.drives.len()
                && s.emotions.len() == 2 * self.drives.len()
                && s.prime_drive < self.drives.len()
                && s.sensory
                    .iter()
                    .chain(&s.drives)
                    .chain(&s.emotions)
                    .all(|v| v.is_finite())
                && s.autonomic.is_finite()
                && s.impact.is_finite();
            if !ok {
                continue;
            }
            let sensory = weighted_for_anchor(self.anchor_weights.as_deref(), &s.sensory);
            build_anchor(self.params.sensory_weight, &sensory, &s.drives, &mut anchor);
            let snap = Snapshot {
                anchor: &anchor,
                action: s.action,
                prime_drive: s.prime_drive as u8,
                autonomic: s.autonomic,
                emotions: &s.emotions,
            };
            let impact = s.impact.clamp(SEED_IMPACT_RANGE.0, SEED_IMPACT_RANGE.1);
            let id = self
                .state
                .db
                .insert(&snap, impact, self.params.cs_default, 0, 0, Origin::Seed);
            if let Some(p) = s.provenance {
                self.state.db.set_provenance(id, p);
            }
            n += 1;
        }
        n
    }

    /// Phobia seeding by sensory substitution (S1 §5.3): copy the affective content of the
    /// `template` association (acquired from genuine noxious exposure) with its sensory part
    /// replaced by `stimulus`, into the non-modifiable partition at IF = 1.
    pub fn seed_phobia(&mut self, template: AssociationId, stimulus: &[f32]) -> Option<AssociationId> {
        let db = &self.state.db;
        if template.index() >= db.len() || stimulus.len() != db.sensory_width() {
            return None;
        }
        let ws = db.sensory_width();
        let mut anchor = Vec::with_capacity(db.width());
        let stimulus = weighted_for_anchor(self.anchor_weights.as_deref(), stimulus);
        push_sensory_part(db.sensory_weight(), &stimulus, &mut anchor);
        anchor.extend_from_slice(&db.anchor(template)[ws..]);
        let emotions = db.emotions(template).to_vec();
        let snap = Snapshot {
            anchor: &anchor,
            action: MotorAction::Withdraw,
            prime_drive: db.prime_drive(template),
            autonomic: db.autonomic(template).min(-0.5),
            emotions: &emotions,
        };
        let cycle = self.state.cycle;
        let period = self.period();
        Some(
            self.state
                .db
                .insert(&snap, 1.0, self.params.cs_exact, cycle, period, Origin::Phobia),
        )
    }

    /// Run one logic-loop cycle on `percept`, consulting `tutor` last (S0 M9), and return the
    /// record of what the agent felt and did.
    pub fn step(&mut self, percept: &Percept, tutor: &mut dyn Tutor) -> Result<&CycleRecord, StepError> {
        let t0 = Instant::now();
        self.sensing(percept)?;
        self.drive_stage(percept);
        let t1 = Instant::now();
        let gut_feel = self.gut_feel_stage();
        let t2 = Instant::now();
        let stress = self.stress_stage(gut_feel);
        self.emotion_stage();
        let bsor = self.bsor_stage();
        self.body_map_stage();
        let (pd, focus, theta, directed, cs_scale) = self.linking_stage(stress);
        let t3 = Instant::now();
        let (mode, blocked, learned) = self.recall_stage(pd, directed, cs_scale);
        let t4 = Instant::now();
        let (action, source) = self.motion_stage(pd, focus, directed, learned, tutor);
        self.record.if_updates.clear();
        self.record.cs_updates.clear();
        let (events, rbp) = self.satiation_stage(&bsor);
        let executed = match source {
            ActionSource::Learned { association, .. } => Some(association),
            _ => None,
        };
        let (stored, stored_new) = self.store_stage(pd, action, executed);
        let t5 = Instant::now();

        let p = &self.params;
        let r = &mut self.record;
        r.cycle = self.state.cycle;
        r.time_s = self.state.cycle as f64 * p.cycle_seconds as f64;
        r.senses.clear();
        r.senses.extend(
            self.scratch
                .sensory
                .iter()
                .enumerate()
                .filter(|(_, v)| **v > 0.0)
                .map(|(i, _)| i as u16),
        );
        r.drives.clear();
        r.drives.extend(
            self.state
                .drives
                .iter()
                .zip(&self.scratch.values)
                .zip(&self.scratch.emotions)
                .map(|((s, &d), e)| DriveRecord {
                    es: s.es,
                    d,
                    satiation_event: e.satiation_event,
                }),
        );
        r.gut_feel = gut_feel;
        r.stress = stress;
        r.bsor = bsor;
        r.prime_drive = pd;
        r.focus = focus;
        r.theta = theta;
        r.mode = mode;
        r.threading_blocked = blocked;
        r.cs_eff = p.cs_default * cs_scale;
        r.tc.clear();
        r.tc.extend_from_slice(&self.state.threading.cache);
        r.ecb = self.state.threading.ecb;
        r.action = action;
        r.command = if self.state.asleep {
            MotorCommand::idle()
        } else {
            action.command()
        };
        r.source = source;
        r.satiation_events = events;
        r.rbp = rbp;
        r.stored = stored;
        r.stored_new = stored_new;
        r.associations = self.state.db.len();
        r.asleep = self.state.asleep;
        r.timings = StageTimes {
            drives_ns: (t1 - t0).as_nanos() as u64,
            gut_feel_ns: (t2 - t1).as_nanos() as u64,
            emotion_ns: (t3 - t2).as_nanos() as u64,
            retrieval_ns: (t4 - t3).as_nanos() as u64,
            learning_ns: (t5 - t4).as_nanos() as u64,
        };

        self.state.previous_values.clear();
        self.state.previous_values.extend_from_slice(&self.scratch.values);
        self.state.previous_prime = Some(pd);
        self.state.cycle += 1;
        Ok(&self.record)
    }

    /// Sensing (S0 step 1): S(t) with every channel below its detection threshold at zero.
    fn sensing(&mut self, percept: &Percept) -> Result<(), StepError> {
        let spec = &self.percept_spec;
        for (kind, got, expected) in [
            ("sensory", percept.sensory.len(), spec.sensory.len()),
            ("body", percept.body.len(), spec.body.len()),
        ] {
            if got != expected {
                return Err(StepError::Shape { kind, got, expected });
            }
        }
        for (kind, values, channels) in [
            ("sensory", &percept.sensory, &spec.sensory),
            ("body", &percept.body, &spec.body),
        ] {
            if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(StepError::NonFinite {
                    kind,
                    channel: channels[i].name.clone(),
                    value: *v,
                });
            }
        }
        let s = &mut self.scratch.sensory;
        s.clear();
        s.extend(
            percept
                .sensory
                .iter()
                .zip(&spec.sensory)
                .map(|(&v, c)| if v >= c.threshold { v.clamp(0.0, 1.0) } else { 0.0 }),
        );
        Ok(())
    }

    /// Drive Algorithm (S0 step 2): every non-derived drive's ES, then M2.5-i coupling.
    fn drive_stage(&mut self, percept: &Percept) {
        let sensory = &self.scratch.sensory;
        for (d, s) in self.drives.iter().zip(self.state.drives.iter_mut()) {
            s.es_prev = s.es;
            if !d.is_derived() {
                d.update(s, &percept.body, sensory);
            }
        }
        if !self.couplings.is_empty() {
            let raw: Vec<f32> = self.state.drives.iter().map(|s| s.es).collect();
            for &(to, from, alpha) in &self.couplings {
                let st = &mut self.state.drives[to];
                st.es = drive::suppress(st.es, alpha, raw[from]);
            }
        }
    }

    /// Gut feel (S3.3): non-contextual recall by sensory state alone.
    fn gut_feel_stage(&mut self) -> f32 {
        self.scratch.sensory_anchor.clear();
        let sensory = weighted_for_anchor(self.anchor_weights.as_deref(), &self.scratch.sensory);
        push_sensory_part(self.params.sensory_weight, &sensory, &mut self.scratch.sensory_anchor);
        let db = &self.state.db;
        if db.is_empty() {
            return 0.0;
        }
        let period = (self.state.cycle / self.params.decay_period_cycles as u64).min(u32::MAX as u64) as u32;
        let view = AssociationView::new(db, &self.decay, period, self.state.cycle);
        let q = &self.scratch.sensory_anchor;
        let thr = self.params.s_match_threshold;
        let gf = match &mut self.planes.gut_feel {
            // A plane's value is only an estimate of the serial sum: one that is not a number
            // is discarded and the serial sum serves this cycle instead.
            Some(plane) => Some(plane.gut_feel(&view, q, thr)).filter(|g| g.is_finite()),
            None => None,
        };
        gf.unwrap_or_else(|| self.serial.gut_feel(&view, q, thr))
            .clamp(-1.0, 1.0)
    }

    /// Autonomic Stress (S0 Eq. 3 / 29), anger and fear (Eq. 4–5). The recalled term enters
    /// as in spec-notes: recalled stress competes in the max, recalled relief subtracts.
    fn stress_stage(&mut self, gut_feel: f32) -> f32 {
        let Some(si) = self.derived.stress else { return 0.0 };
        let term = drive::stress_drive_term(&self.drives, &self.state.drives, self.params.stress_coupling);
        let g = self.params.stress_recall_gain;
        let recalled_stress = g * (-gut_feel).max(0.0);
        let relief = g * gut_feel.max(0.0);
        let es_as = (term.max(recalled_stress) - relief).clamp(0.0, 1.0);
        self.state.drives[si].es = es_as;
        self.state.drives[si].cv[0] = es_as;
        if let Some(a) = self.derived.anger {
            self.state.drives[a].es = drive::anger(es_as);
            self.state.drives[a].cv[0] = self.state.drives[a].es;
        }
        if let Some(f) = self.derived.fear {
            self.state.drives[f].es = drive::fear(es_as);
            self.state.drives[f].cv[0] = self.state.drives[f].es;
        }
        es_as
    }

    /// Emotion generation (S0 Eq. 6–8, 28) for every drive.
    fn emotion_stage(&mut self) {
        self.scratch.emotions.clear();
        for ((d, s), &c) in self
            .drives
            .iter()
            .zip(self.state.drives.iter_mut())
            .zip(&self.complement)
        {
            let perceptible = self.params.satiation_perceptible_se;
            let mut e = perceived_emotion(s.es, s.es_prev, s.des_prev, d.es_dot_max, c, perceptible);
            // Eq. 28 with a perceptibility floor: a fall too slow to feel is not an event.
            e.satiation_event &= e.satiation >= self.params.satiation_min_se;
            s.des_prev = e.des;
            self.scratch.emotions.push(e);
        }
    }

    /// BSOR (S0 Eq. 20–24): the enhanced emotion values that go to the Body Map.
    fn bsor_stage(&mut self) -> BsorOutput {
        // ΔAS is taken on the calm level −ES_AS, which is continuous: the signed D_AS of Eq. 8
        // jumps from −ES to +SE at every regime change, and a prediction error on it would fire
        // BSOR at every flicker of stress (spec-notes).
        let calm = self.derived.stress.map_or(0.0, |i| -self.state.drives[i].es);
        let out = self.state.bsor.step(calm, &self.params);
        let p = &self.params;
        self.scratch.values.clear();
        self.scratch
            .values
            .extend(self.scratch.emotions.iter().map(|e| match out.in_force {
                Some((m, BsorSign::Positive)) if e.signed > 0.0 => enhance_satiation(e.signed, m, p.kappa_plus),
                Some((m, BsorSign::Negative)) if e.signed < 0.0 => enhance_deprivation(e.signed, m, p.kappa_minus),
                _ => e.signed,
            }));
        out
    }

    /// Body Map (S0 M3.4): emotion rows, then genuine sense rows.
    fn body_map_stage(&mut self) {
        let emotions = self
            .spec
            .drives
            .iter()
            .zip(&self.scratch.values)
            .map(|(d, &v)| (d.region.as_str(), v));
        let senses = self
            .percept_spec
            .sensory
            .iter()
            .zip(&self.scratch.sensory)
            .filter(|(_, v)| **v > 0.0)
            .map(|(c, &v)| (c.region.as_str(), c.modality, v));
        self.body_map.rebuild(emotions, senses);
    }

    /// Linking (S0 M8.1–8.3): PD, Focus, θ_eff, whether directed, and the CS_eff scale. Reads
    /// only the Body Map (and net stress, which it also reads from there).
    fn linking_stage(&mut self, stress: f32) -> (usize, f32, f32, bool, f32) {
        self.scratch.values.clear();
        self.scratch.values.extend(self.body_map.emotion_values());
        let values = &self.scratch.values;
        let pd = linking::prime_drive(values, &self.state.previous_values, &self.classes);
        let p = &self.params;
        let focus = linking::focus(values[pd], p.focus_clamp);
        let theta = linking::modulated_theta(p.theta_act, p.theta_act_stress_gain, p.stress_reference, stress);
        let directed = linking::is_directed(focus, theta);
        // CS_eff = CS·(1 − α_c·|DE_PD|), |DE_PD| = ES_PD (Eq. 6); the clamp stands in for it.
        let de_pd = p.focus_clamp.unwrap_or(self.state.drives[pd].es);
        let cs_scale = 1.0 - p.alpha_c * de_pd.clamp(0.0, 1.0);
        // The anchor state of this cycle: S(t) and the signed drive vector as felt, without the
        // derived drives (AS, anger, fear): they are functions of the others and of recall
        // itself, and a key that recall changes would make matching self-referential
        // (spec-notes).
        let key = &mut self.scratch.key;
        key.clear();
        key.extend_from_slice(values);
        for i in [self.derived.stress, self.derived.anger, self.derived.fear]
            .into_iter()
            .flatten()
        {
            key[i] = 0.0;
        }
        let anchor = &mut self.scratch.anchor;
        anchor.clear();
        anchor.extend_from_slice(&self.scratch.sensory_anchor);
        push_drive_part(p.sensory_weight, key, anchor);
        (pd, focus, theta, directed, cs_scale)
    }

    /// Re-score candidates exactly (Eq. 16 under CS_eff) and keep the best `k`.
    fn rescore(&mut self, prime: Option<u8>, cs_scale: f32, skip_rejected: bool, k: usize) {
        let view = AssociationView::new(&self.state.db, &self.decay, self.period(), self.state.cycle);
        let db = view.db();
        let anchor = &self.scratch.anchor;
        let p = &self.params;
        let scored = &mut self.scratch.scored;
        scored.clear();
        self.scratch.ids.extend_from_slice(&self.scratch.extra);
        self.scratch.ids.sort_unstable();
        self.scratch.ids.dedup();
        for &id in &self.scratch.ids {
            if id.index() >= db.len() || prime.is_some_and(|pd| db.prime_drive(id) != pd) {
                continue;
            }
            let sim = dot(anchor, db.anchor(id)).clamp(0.0, 1.0);
            let impact = view.impact(id);
            if impact < p.if_retrieval_floor || sim < db.correlation_sensitivity(id) * cs_scale {
                continue;
            }
            if skip_rejected && self.scratch.rejected_here.binary_search(&id).is_ok() {
                continue;
            }
            scored.push((id, impact * sim, sim));
        }
        scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        scored.truncate(k);
    }

    fn retrieve(&mut self, prime: Option<u8>, cs_scale: f32, k: usize) -> Recall {
        self.scratch.ids.clear();
        self.scratch.extra.clear();
        if self.state.db.is_empty() {
            return Recall::Exact;
        }
        let view = AssociationView::new(&self.state.db, &self.decay, self.period(), self.state.cycle);
        let query = ContextQuery {
            anchor: &self.scratch.anchor,
            prime_drive: prime,
            cs_scale,
            min_impact: self.params.if_retrieval_floor,
            k,
        };
        match &mut self.planes.retrieval {
            Some(plane) => plane.candidates(&view, &query, &mut self.scratch.ids),
            None => self.serial.candidates(&view, &query, &mut self.scratch.ids),
        }
    }

    /// Contextual recall through the Threading Cache and ECB (S0 Eq. 16, M5.4-i, M5.5, M8.3).
    fn recall_stage(
        &mut self,
        pd: usize,
        directed: bool,
        cs_scale: f32,
    ) -> (ThreadingMode, bool, Option<(AssociationId, f32, MotorAction)>) {
        let p = self.params.clone();
        let k_tc = p.k_tc as usize;
        if !directed {
            // Undirected threading: drive-agnostic, IF-weighted sampling; the ECB holds the
            // recalled association (daydreaming); no motor action comes from it.
            self.retrieve(None, 1.0, k_tc);
            self.rescore(None, 1.0, false, k_tc);
            let total: f32 = self.scratch.scored.iter().map(|s| s.1).sum();
            let t = &mut self.state.threading;
            t.cache.clear();
            t.ecb = EcbContent::Incoming;
            if total > 0.0 {
                let mut x = self.state.rng.random::<f32>() * total;
                for &(id, score, _) in &self.scratch.scored {
                    x -= score;
                    if x <= 0.0 {
                        t.ecb = EcbContent::Recalled(id);
                        break;
                    }
                }
            }
            return (ThreadingMode::Undirected, false, None);
        }
        let pd8 = pd as u8;
        // At most the failures that apply here are skipped, so the best eligible candidate is
        // within the exact top k_TC + |rejected here|.
        self.state
            .threading
            .rejected_here(&self.scratch.anchor, p.cs_exact, &mut self.scratch.rejected_here);
        let wanted = k_tc + self.scratch.rejected_here.len();
        let recall = self.retrieve(Some(pd8), cs_scale, wanted);
        // Threading: follow association similarity from the cache of the last cycle. Beside a
        // proven exact top-k, threading cannot add a candidate that the top-k lacks (the
        // Linking Algorithm re-scores everything against the current anchor by the same
        // IF · sim), so it runs only beside a retrieval plane whose answer is approximate
        // (spec-notes §30), or with a threading plane beside the serial scan (S4 Step 3
        // studies the NTA alone there).
        let threading_adds = match self.planes.retrieval {
            Some(_) => recall == Recall::Approximate,
            None => self.planes.threading.is_some(),
        };
        if p.threading_enabled && threading_adds && !self.state.db.is_empty() {
            let seeds: Vec<AssociationId> = self.state.threading.cache.iter().map(|c| c.0).collect();
            if !seeds.is_empty() {
                let view = AssociationView::new(&self.state.db, &self.decay, self.period(), self.state.cycle);
                let query = ContextQuery {
                    anchor: &self.scratch.anchor,
                    prime_drive: Some(pd8),
                    cs_scale,
                    min_impact: p.if_retrieval_floor,
                    k: k_tc,
                };
                match &mut self.planes.threading {
                    Some(plane) => plane.thread(&view, &seeds, &query, &mut self.scratch.extra),
                    None => self.serial.thread(&view, &seeds, &query, &mut self.scratch.extra),
                }
            }
        }
        self.rescore(Some(pd8), cs_scale, true, k_tc);
        let Some(&(best, score, sim)) = self.scratch.scored.first() else {
            // Partially directed: only the PD ID constrains; the goal is identified (WHAT?)
            // but no candidate passes CS_eff, so no action comes from memory.
            self.retrieve(Some(pd8), 0.0, k_tc);
            self.rescore(Some(pd8), 0.0, false, k_tc);
            let t = &mut self.state.threading;
            t.cache.clear();
            t.cache.extend(self.scratch.scored.iter().map(|s| (s.0, s.1)));
            t.ecb = t
                .cache
                .first()
                .map_or(EcbContent::Incoming, |c| EcbContent::Recalled(c.0));
            return (ThreadingMode::PartiallyDirected, false, None);
        };
        let action = self.state.db.action(best);
        let t = &mut self.state.threading;
        if sim >= p.cs_exact {
            // No threading: a near-exact match is executed directly, without the TC.
            t.cache.clear();
            t.ecb = EcbContent::Incoming;
            return (ThreadingMode::NoThreading, false, Some((best, score, action)));
        }
        if !p.threading_enabled {
            t.cache.clear();
            t.ecb = EcbContent::Incoming;
            return (ThreadingMode::Directed, true, None);
        }
        t.cache.clear();
        t.cache.extend(self.scratch.scored.iter().map(|s| (s.0, s.1)));
        t.ecb = EcbContent::Recalled(best);
        (ThreadingMode::Directed, false, Some((best, score, action)))
    }

    /// Motion (S0 M9): reflex > phobia > learned > tutor, then exploration; sleep suppresses.
    fn motion_stage(
        &mut self,
        pd: usize,
        focus: f32,
        directed: bool,
        learned: Option<(AssociationId, f32, MotorAction)>,
        tutor: &mut dyn Tutor,
    ) -> (MotorAction, ActionSource) {
        let sensory = &self.scratch.sensory;
        let values = &self.scratch.values;
        let mut inputs = MotionInputs {
            learned,
            ..Default::default()
        };
        for (name, r) in &self.reflexes {
            let slot = if r.kind.is_learn_modifiable() {
                &mut inputs.modifiable
            } else {
                &mut inputs.involuntary
            };
            if slot.is_none()
                && let Some(a) = r.fire(sensory, values, pd)
            {
                *slot = Some((name.as_str(), a));
            }
        }
        inputs.phobia = self.phobia_check();
        if self.state.asleep {
            return (MotorAction::Stop, ActionSource::Sleep);
        }
        // A distress call is answered: when a learn-modifiable vocalisation fires (the agent's
        // own attempts have not relieved its prime drive), the tutor it calls may act instead,
        // ahead of the learned candidates that failed (S1 §5.4: "distress signal only;
        // navigation requires tutor").
        let calling = inputs.involuntary.is_none()
            && inputs.phobia.is_none()
            && inputs.modifiable.is_some_and(|(_, a)| a == MotorAction::Vocalise);
        if calling && let Some(a) = tutor.guide(&self.names[pd], focus) {
            return (a, ActionSource::Tutor);
        }
        // The tutor takes over when no learned association *applies*: a candidate scoring
        // below `tutor_yield_score` is too weak to pre-empt guidance (it still acts alone).
        if inputs.involuntary.is_none()
            && inputs.phobia.is_none()
            && inputs.modifiable.is_none()
            && directed
            && let Some((_, score, _)) = inputs.learned
            && score < self.params.tutor_yield_score
            && let Some(a) = tutor.guide(&self.names[pd], focus)
        {
            return (a, ActionSource::Tutor);
        }
        let chosen = arbitrate(&inputs, self.params.reflex_override_score);
        let (action, source) = match chosen {
            Some(c) => c,
            None => match directed.then(|| tutor.guide(&self.names[pd], focus)).flatten() {
                Some(a) => (a, ActionSource::Tutor),
                None => (self.explore(), ActionSource::Exploration),
            },
        };
        if let ActionSource::Learned { association, .. } = source {
            let sim = dot(&self.scratch.anchor, self.state.db.anchor(association));
            let partial = sim < self.params.cs_exact;
            self.state
                .threading
                .note_executed(association, self.state.cycle, partial, &self.scratch.anchor);
        }
        if source != ActionSource::Exploration {
            self.state.exploration.1 = 0;
        }
        (action, source)
    }

    /// The phobia check: the best-matching non-modifiable association by sensory similarity.
    fn phobia_check(&self) -> Option<AssociationId> {
        let db = &self.state.db;
        let ws = db.sensory_width();
        let lambda = db.sensory_weight().max(1e-12);
        let q = &self.scratch.sensory_anchor;
        db.non_modifiable()
            .filter(|&id| db.origin(id) == Origin::Phobia)
            .map(|id| (id, dot(q, &db.anchor(id)[..ws]) / lambda))
            .filter(|&(_, s)| s >= self.params.phobia_threshold)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    /// A persistent random walk over the locomotion actions.
    fn explore(&mut self) -> MotorAction {
        let (a, left) = &mut self.state.exploration;
        if *left == 0 {
            let x: f32 = self.state.rng.random();
            *a = match x {
                x if x < 0.5 => MotorAction::Forward,
                x if x < 0.7 => MotorAction::TurnLeft,
                x if x < 0.9 => MotorAction::TurnRight,
                _ => MotorAction::Reverse,
            };
            *left = self.params.exploration_persistence;
        }
        *left -= 1;
        *a
    }

    /// Satiation events (S0 Eq. 28) → RBP over the temporal buffer (Eq. 18–19), CS
    /// tightening and relaxation (M5.4), TC cleared (M8.4).
    fn satiation_stage(&mut self, bsor: &BsorOutput) -> (Vec<usize>, Option<RbpEvent>) {
        let events: Vec<usize> = self
            .scratch
            .emotions
            .iter()
            .enumerate()
            .filter(|(_, e)| e.satiation_event)
            .map(|(i, _)| i)
            .collect();
        // RBP runs on a satiation event of the drive that was prime while the agent acted,
        // or of Autonomic Stress (secondary reinforcement, S0 M10.2; spec-notes).
        let secondary = self.params.secondary_reinforcement;
        let candidates = events.iter().copied().filter(|&i| {
            Some(i) == self.state.previous_prime
                || (secondary
                    && Some(i) == self.derived.stress
                    && self.scratch.emotions[i].satiation >= self.params.secondary_min_se)
        });
        let trigger = candidates.max_by(|&a, &b| {
            self.scratch.emotions[a]
                .satiation
                .total_cmp(&self.scratch.emotions[b].satiation)
        });
        let p = self.params.clone();
        let period = self.period();
        let t_star = self.state.cycle;
        let mut rbp = None;
        if let Some(i) = trigger {
            let se = self.scratch.emotions[i].satiation;
            // Secondary reinforcement is AS relief while another drive is prime (a recognised
            // cue, S0 M10.2). When AS is itself the prime drive (pain raises it as much as pain,
            // and allostatic drives win the tie), its relief is a primary event for AS and
            // credits only what was done for AS (spec-notes §14).
            let secondary = secondary && Some(i) == self.derived.stress && self.state.previous_prime != Some(i);
            // Frozen: the event is reported, no Impact Factor changes.
            let entries: Vec<_> = if self.learning_frozen {
                Vec::new()
            } else {
                self.state.temporal_buffer.entries().collect()
            };
            for (id, t_j) in entries {
                // Only snapshots taken in pursuit of the satiated drive are credited, unless the
                // event is Autonomic Stress relief (secondary reinforcement from any drive).
                if p.rbp_prime_drive_only && !secondary && self.state.db.prime_drive(id) as usize != i {
                    continue;
                }
                let delta = rbp_increment(p.gamma, t_star, t_j, se);
                self.state.db.retag_autonomic(id, delta, se);
                let (old, new) = self.state.db.backpropagate(id, delta, &self.decay, period);
                debug_assert!((new - rbp_update(old, delta)).abs() < 1e-6 || !self.state.db.is_modifiable(id));
                self.record.if_updates.push(IfUpdate {
                    id,
                    old,
                    new,
                    cause: IfCause::Backpropagation,
                });
            }
            rbp = Some(RbpEvent {
                drive: i,
                satiation: se,
            });
        }
        // M5.4: satiation within the window tightens a partial match's CS, its absence relaxes
        // it; M5.5: a candidate with neither satiation nor BSOR+ is abandoned (ECB advances).
        if matches!(bsor.in_force, Some((_, BsorSign::Positive))) && bsor.activation > 0.0 {
            self.state.threading.note_bsor_plus();
        }
        let mut outcome: Vec<(crate::threading::Pending, bool)> = Vec::new();
        // Success is satiation of the drive being pursued; AS relief alone (secondary
        // reinforcement) credits the buffer but does not settle the candidates.
        let primary = rbp.is_some_and(|e| Some(e.drive) != self.derived.stress);
        if let Some(e) = rbp.filter(|_| primary) {
            let db = &self.state.db;
            let settled = self
                .state
                .threading
                .satiation(|id| id.index() < db.len() && db.prime_drive(id) as usize == e.drive);
            outcome.extend(settled.into_iter().map(|p| (p, true)));
        }
        outcome.extend(
            self.state
                .threading
                .take_expired(t_star, p.ecb_patience)
                .into_iter()
                .map(|p| (p, false)),
        );
        for (pending, satiated) in outcome {
            let id = pending.id;
            if pending.partial && !self.learning_frozen {
                let cs = self.state.db.correlation_sensitivity(id);
                let new = if satiated { cs + p.cs_tighten } else { cs - p.cs_relax };
                self.state.db.set_cs(id, new, p.cs_max);
                self.record
                    .cs_updates
                    .push((id, self.state.db.correlation_sensitivity(id)));
            }
            if !satiated {
                self.state.threading.reject(pending);
            }
        }
        (events, rbp)
    }

    /// Store or update A(t) (S0 Eq. 13, step 8), apply Eq. 14 while the prime drive is in
    /// its satiation regime (BSOR-enhanced SE), and push A(t) into the temporal buffer, with
    /// the association `executed` this cycle's action came from when `rbp_credit_executed`
    /// admits it (S4 (i); spec-notes §22).
    fn store_stage(
        &mut self,
        pd: usize,
        action: MotorAction,
        executed: Option<AssociationId>,
    ) -> (AssociationId, bool) {
        if self.learning_frozen {
            return (AssociationId(u32::MAX), false);
        }
        let p = &self.params;
        let period = (self.state.cycle / p.decay_period_cycles as u64).min(u32::MAX as u64) as u32;
        let cycle = self.state.cycle;
        self.scratch.emotion_vector.clear();
        for e in &self.scratch.emotions {
            self.scratch.emotion_vector.push(e.deprivation);
            self.scratch.emotion_vector.push(e.satiation);
        }
        // AS_j: the stress level at encoding (≤ 0); satiation re-tags it toward relief.
        let autonomic = self.derived.stress.map_or(0.0, |i| -self.state.drives[i].es);
        let snapshot = Snapshot {
            anchor: &self.scratch.anchor,
            action,
            prime_drive: pd as u8,
            autonomic,
            emotions: &self.scratch.emotion_vector,
        };
        let existing = if self.state.db.is_empty() {
            None
        } else {
            let view = AssociationView::new(&self.state.db, &self.decay, period, cycle);
            let (a, m) = (action.index() as u8, p.merge_similarity);
            match &mut self.planes.retrieval {
                Some(plane) => plane.nearest(&view, &self.scratch.anchor, pd as u8, a, m),
                None => self.serial.nearest(&view, &self.scratch.anchor, pd as u8, a, m),
            }
        };
        let (id, new) = match existing {
            Some(id) => {
                self.state.db.update(id, &snapshot, p.alpha, cycle);
                (id, false)
            }
            None => (
                self.state
                    .db
                    .insert(&snapshot, p.if_init, p.cs_default, cycle, period, Origin::Experience),
                true,
            ),
        };
        let d_pd = self.scratch.values[pd];
        if d_pd > 0.0 {
            let (old, new_if) = self.state.db.reinforce(id, d_pd, p.alpha, &self.decay, period);
            self.state.db.retag_autonomic(id, 1.0 - p.alpha, d_pd);
            if old != new_if {
                self.record.if_updates.push(IfUpdate {
                    id,
                    old,
                    new: new_if,
                    cause: IfCause::Reinforcement,
                });
            }
        }
        self.state.temporal_buffer.push(id, cycle);
        if let Some(association) = executed
            && association != id
            && match self.params.rbp_credit_executed {
                RbpExecutedCredit::None => false,
                RbpExecutedCredit::Seeds => self.state.db.origin(association) == Origin::Seed,
                RbpExecutedCredit::All => true,
            }
        {
            self.state.temporal_buffer.push_executed(association, cycle);
        }
        (id, new)
    }
}

impl CycleRecord {
    fn empty() -> Self {
        Self {
            cycle: 0,
            time_s: 0.0,
            senses: Vec::new(),
            drives: Vec::new(),
            gut_feel: 0.0,
            stress: 0.0,
            bsor: BsorOutput::default(),
            prime_drive: 0,
            focus: 0.0,
            theta: 0.0,
            mode: ThreadingMode::Undirected,
            threading_blocked: false,
            cs_eff: 0.0,
            tc: Vec::new(),
            ecb: EcbContent::Incoming,
            action: MotorAction::Stop,
            command: MotorCommand::idle(),
            source: ActionSource::Exploration,
            satiation_events: Vec::new(),
            rbp: None,
            if_updates: Vec::new(),
            cs_updates: Vec::new(),
            stored: AssociationId(0),
            stored_new: false,
            associations: 0,
            asleep: false,
            timings: StageTimes::default(),
        }
    }
}

/// A sensory vector as an anchor's sensory part weighs it (`proprioceptive_weight`, S0 M5.3;
/// spec-notes): the vector itself when there are no weights.
fn weighted_for_anchor<'a>(weights: Option<&[f32]>, sensory: &'a [f32]) -> std::borrow::Cow<'a, [f32]> {
    match weights {
        None => std::borrow::Cow::Borrowed(sensory),
        Some(w) => std::borrow::Cow::Owned(sensory.iter().zip(w).map(|(v, w)| v * w).collect()),
    }
}
