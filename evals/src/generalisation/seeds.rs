//! Seed triples for the seeded arms, frozen and hashed before any test run.
//!
//! Arm (b) proper grounds (context, action, outcome) triples that a foundation model wrote
//! from the *training-split* descriptions through the FMSI (`xmmm-seeding`). Its two
//! controls need no foundation model:
//!
//! - **oracle**: correct triples written from the task description ("food is the brown
//!   thing; when hungry and brown is seen to the left, turn left; ahead, go forward; to the
//!   right, turn right"), grounded by construction onto the camera channels at three
//!   closeness levels, in the hungry drive state of the body plan;
//! - **placebo**: the same contexts with the actions permuted among them by a seeded shuffle
//!   (same number of triples, same action frequencies, wrong pairings).
//!
//! The drive part of every seed is the body plan's own fasted state (hunger at the fasted
//! level, the other drives quiet), read from a fresh agent after one cycle, so a seed lives in
//! the same anchor space as experience.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use xmmm_core::Agent;
use xmmm_core::agent::{SeedAssociation, SeedContext, SeedSource};
use xmmm_core::world::{MotorAction, NoTutor, Percept};

use crate::checkpoint::Fnv1a;
use crate::error::EvalError;

/// One triple in words and its grounding, as written to `triples.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Triple {
    /// The context in words.
    pub context: String,
    /// The action.
    pub action: String,
    /// The outcome in words.
    pub outcome: String,
    /// The sensory channels set and their values.
    pub channels: Vec<(String, f32)>,
}

/// A frozen set of seed associations and its hash.
#[derive(Clone, Debug)]
pub struct SeedSet {
    /// Its name (`oracle`, `placebo`).
    pub name: String,
    /// The triples in words.
    pub triples: Vec<Triple>,
    /// The seed associations.
    pub seeds: Vec<SeedAssociation>,
    /// FNV-1a of the canonical JSON of `triples` and the seed vectors.
    pub hash: u64,
}

impl SeedSource for SeedSet {
    fn seeds(&mut self, _context: &SeedContext<'_>) -> Vec<SeedAssociation> {
        self.seeds.clone()
    }
}

/// The hash of a seed list (triples in words and every number of every seed).
pub fn hash_seeds(triples: &[Triple], seeds: &[SeedAssociation]) -> u64 {
    let mut h = Fnv1a::default();
    h.update(serde_json::to_string(triples).unwrap_or_default().as_bytes());
    for s in seeds {
        for v in s.sensory.iter().chain(&s.drives).chain(&s.emotions) {
            h.update(&v.to_le_bytes());
        }
        h.update(&[s.action.index() as u8, s.prime_drive as u8]);
        h.update(&s.autonomic.to_le_bytes());
        h.update(&s.impact.to_le_bytes());
    }
    h.finish()
}

/// The oracle triples for `agent`'s body plan and channels (`agent` is consumed only to read
/// the fasted drive state: build a fresh one).
pub fn oracle(mut agent: Agent, fasted_level: f32, quiet: &[String]) -> Result<SeedSet, EvalError> {
    let spec = agent.percept_spec().clone();
    let hunger = agent
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("the agent has no hunger drive".into()))?;
    agent.set_drive_level("hunger", fasted_level);
    for d in quiet {
        agent.set_drive_level(d, 0.0);
    }
    let percept = Percept {
        sensory: vec![0.0; spec.sensory.len()],
        body: vec![0.0; spec.body.len()],
    };
    let rec = agent
        .step(&percept, &mut NoTutor)
        .map_err(|source| EvalError::Step { cycle: 0, source })?;
    let drives: Vec<f32> = rec.drives.iter().map(|d| d.d).collect();
    let emotions: Vec<f32> = drives.iter().flat_map(|&d| [d.min(0.0), d.max(0.0)]).collect();
    let rays: Vec<usize> = spec
        .sensory
        .iter()
        .filter_map(|c| c.name.strip_prefix("camera.")?.split('.').next()?.parse().ok())
        .collect();
    let n_rays = rays.iter().max().map_or(0, |m| m + 1);
    let mid = n_rays / 2;
    let mut triples = Vec::new();
    let mut seeds = Vec::new();
    for ray in 0..n_rays {
        let name = format!("camera.{ray}.brown");
        let Some(idx) = spec.sensory_index(&name) else {
            continue;
        };
        let (action, side) = match ray.cmp(&mid) {
            std::cmp::Ordering::Less => (MotorAction::TurnLeft, "to the left"),
            std::cmp::Ordering::Equal => (MotorAction::Forward, "ahead"),
            std::cmp::Ordering::Greater => (MotorAction::TurnRight, "to the right"),
        };
        for level in [0.3f32, 0.6, 0.9] {
            let mut sensory = vec![0.0; spec.sensory.len()];
            sensory[idx] = level;
            triples.push(Triple {
                context: format!("hungry, brown food seen {side} (closeness {level})"),
                action: action.name().into(),
                outcome: "gets closer to the food, then eats: hunger falls".into(),
                channels: vec![(name.clone(), level)],
            });
            seeds.push(SeedAssociation {
                sensory,
                drives: drives.clone(),
                action,
                prime_drive: hunger,
                autonomic: 0.5,
                emotions: emotions.clone(),
                impact: 0.2,
                provenance: None,
            });
        }
    }
    let hash = hash_seeds(&triples, &seeds);
    Ok(SeedSet {
        name: "oracle".into(),
        triples,
        seeds,
        hash,
    })
}

/// The placebo: `oracle`'s contexts with the actions permuted by a shuffle seeded by `seed`.
pub fn placebo(oracle: &SeedSet, seed: u64) -> SeedSet {
    let mut order: Vec<usize> = (0..oracle.seeds.len()).collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut triples = oracle.triples.clone();
    let mut seeds = oracle.seeds.clone();
    for (i, &j) in order.iter().enumerate() {
        seeds[i].action = oracle.seeds[j].action;
        triples[i].action = oracle.triples[j].action.clone();
        triples[i].outcome = "unknown (placebo: shuffled action)".into();
    }
    let hash = hash_seeds(&triples, &seeds);
    SeedSet {
        name: "placebo".into(),
        triples,
        seeds,
        hash,
    }
}
