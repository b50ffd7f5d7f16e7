//! Seed triples for the seeded arms, frozen and hashed before any test run.
//!
//! Arm (b) proper ([`fmsi`]) grounds (context, action, outcome) triples written from the
//! *training-split* world's own percept, drive and action descriptions through the FMSI
//! (`xmmm-seeding`), exactly as `xmmm seed` does. No hosted foundation model runs here, so its
//! source is the MiniLM zero-shot source (all-MiniLM-L6-v2 ranks the world's actions for each
//! curriculum context); with an OpenAI-compatible endpoint the same pipeline takes
//! `openai:URL`. Its two controls need no foundation model:
//!
//! - **oracle**: correct triples written from the task description ("food is the brown
//!   thing; when hungry and brown is seen to the left, turn left; ahead, go forward; to the
//!   right, turn right"), grounded by construction onto the camera channels at three
//!   closeness levels, in the hungry drive state of the body plan;
//! - **placebo**: arm (b)'s triples (the oracle's when (b) is unavailable) with every action
//!   replaced by a different one drawn by a seeded generator: the same number of triples and
//!   contexts, wrong pairings. (A permutation among the triples would not do: the zero-shot
//!   source proposes one action for every hunger context, and permuting identical actions
//!   changes nothing.)
//!
//! The drive part of every seed is the body plan's own fasted state (hunger at the fasted
//! level, the other drives quiet), read from a fresh agent after one cycle, so a seed lives in
//! the same anchor space as experience.

use std::path::Path;

use rand::SeedableRng;
use rand::seq::IndexedRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use xmmm_core::Agent;
use xmmm_core::agent::{SeedAssociation, SeedContext, SeedSource};
use xmmm_core::world::{MotorAction, NoTutor, Percept, PerceptSpec};
use xmmm_seeding::seeds::read_seed_file;
use xmmm_sim::WorldKind;

use crate::seed::{MatcherArg, SeedOptions, SourceArg, seed_job};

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

/// Arm (b)'s seed set: the FMSI job of `xmmm seed --world troopy --source minilm --matcher
/// minilm --drives hunger --out PATH` (the curriculum generated from the Troopy world's own
/// channel, drive and action descriptions, restricted to the task's drive), written to `out`
/// and read back, so the frozen file is what the arm is seeded with. `Err` says why the arm
/// cannot run (the MiniLM model not found, nothing grounded, a record that does not fit the
/// training world's channels).
pub fn fmsi(spec: &PerceptSpec, drive_names: &[String], out: &Path) -> Result<SeedSet, String> {
    let options = SeedOptions {
        world: WorldKind::Troopy,
        source: SourceArg::MiniLm,
        out: out.to_path_buf(),
        curriculum: None,
        write_curriculum: None,
        matcher: MatcherArg::Minilm,
        model_dir: None,
        drives: vec!["hunger".into()],
        limit_per_drive: None,
    };
    seed_job(&options, &mut |_, _| {}).map_err(|e| format!("the FMSI could not seed: {e}"))?;
    let records = read_seed_file(out).map_err(|e| format!("reading back {}: {e}", out.display()))?;
    let mut triples = Vec::with_capacity(records.len());
    let mut seeds = Vec::with_capacity(records.len());
    for (i, r) in records.iter().enumerate() {
        let a = r
            .to_association(spec, drive_names)
            .map_err(|e| format!("{} record {}: {e}", out.display(), i + 1))?;
        seeds.push(a);
        triples.push(Triple {
            context: r.provenance.context.clone(),
            action: r.action.name().into(),
            outcome: r.provenance.outcome.clone(),
            channels: r.sensory.iter().map(|(k, &v)| (k.clone(), v)).collect(),
        });
    }
    let hash = hash_seeds(&triples, &seeds);
    Ok(SeedSet {
        name: "fmsi".into(),
        triples,
        seeds,
        hash,
    })
}

/// The placebo of `base`: its contexts, each action replaced by a different action drawn by a
/// generator seeded by `seed`.
pub fn placebo(base: &SeedSet, seed: u64) -> SeedSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut triples = base.triples.clone();
    let mut seeds = base.seeds.clone();
    for (t, s) in triples.iter_mut().zip(&mut seeds) {
        let others: Vec<MotorAction> = MotorAction::ALL.iter().copied().filter(|&a| a != s.action).collect();
        if let Some(&a) = others.choose(&mut rng) {
            s.action = a;
            t.action = a.name().into();
        }
        t.outcome = "unknown (placebo: action redrawn)".into();
    }
    let hash = hash_seeds(&triples, &seeds);
    SeedSet {
        name: format!("placebo of {}", base.name),
        triples,
        seeds,
        hash,
    }
}
