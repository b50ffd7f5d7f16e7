//! The arms: what each is, how it is built, trained through the task's episodes, forked for
//! a test layout and scored. XMMM arms are checkpointed after training with the checkpoint
//! format of [`crate::checkpoint`] and loaded back before their tests.

use std::path::Path;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use xmmm_core::agent::Planes;
use xmmm_core::association::DecayTable;
use xmmm_core::seams::AssociationView;
use xmmm_core::world::MotorAction;
use xmmm_core::{Agent, AgentState};
use xmmm_planes::{Nai, NaiConfig, Nga, NgaConfig, Nta, NtaConfig};
use xmmm_seeding::openai::OpenAiConfig;
use xmmm_sim::{SimWorld, TroopyTutor, TutorConfig};

use super::episode::{Driver, EpisodeConfig, EpisodeResult, LearningPolicy, run_episode, shadow_body};
use super::seeds::SeedSet;
use crate::baselines::dqn::{Dqn, DqnConfig};
use crate::baselines::llm::{LlmCounters, LlmPolicy, LlmPolicyConfig};
use crate::baselines::tabular::{QConfig, QTable};
use crate::baselines::{EpsilonSchedule, epsilon_greedy};
use crate::checkpoint;
use crate::error::EvalError;

/// Every arm the eval knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arm {
    /// (a) serial XMMM, empty database, tutor in training only.
    SerialEmpty,
    /// (b) serial XMMM seeded by the FMSI from training-split descriptions.
    SerialFmsi,
    /// (b) control: seeded with the correct (oracle) triples.
    SeedOracle,
    /// (b) control: seeded with the same number of shuffled triples.
    SeedPlacebo,
    /// (c) hybrid XMMM: NAI, NGA and NTA, seeded as (b) (the oracle triples when (b) is
    /// unavailable).
    Hybrid,
    /// (d) tabular Q-learning over a discretised observation.
    TabularQ,
    /// (d) DQN (candle).
    Dqn,
    /// (d) an LLM policy over the percept descriptions (OpenAI-compatible endpoint).
    LlmPolicy,
}

impl Arm {
    /// Every arm, in report order.
    pub const ALL: [Arm; 8] = [
        Arm::SerialEmpty,
        Arm::SerialFmsi,
        Arm::SeedPlacebo,
        Arm::SeedOracle,
        Arm::Hybrid,
        Arm::TabularQ,
        Arm::Dqn,
        Arm::LlmPolicy,
    ];

    /// Stable name.
    pub fn name(self) -> &'static str {
        match self {
            Arm::SerialEmpty => "a_serial_empty",
            Arm::SerialFmsi => "b_serial_fmsi",
            Arm::SeedOracle => "b_oracle_triples",
            Arm::SeedPlacebo => "b_placebo_triples",
            Arm::Hybrid => "c_hybrid",
            Arm::TabularQ => "d_tabular_q",
            Arm::Dqn => "d_dqn",
            Arm::LlmPolicy => "d_llm_policy",
        }
    }

    /// The arms a letter of `--arms` selects.
    pub fn for_letter(letter: &str) -> Option<Vec<Arm>> {
        Some(match letter.trim() {
            "a" => vec![Arm::SerialEmpty],
            "b" => vec![Arm::SerialFmsi, Arm::SeedPlacebo, Arm::SeedOracle],
            "c" => vec![Arm::Hybrid],
            "d" => vec![Arm::TabularQ, Arm::Dqn, Arm::LlmPolicy],
            _ => return None,
        })
    }

    /// Whether the arm is an XMMM agent.
    pub fn is_xmmm(self) -> bool {
        matches!(
            self,
            Arm::SerialEmpty | Arm::SerialFmsi | Arm::SeedOracle | Arm::SeedPlacebo | Arm::Hybrid
        )
    }

    /// Why the arm cannot run in any setting of this build, if it cannot (arm (b) also needs
    /// the MiniLM model: see [`Setting::fmsi`]; the LLM policy an endpoint: [`Setting::llm`]).
    pub fn unavailable(self) -> Option<&'static str> {
        None
    }
}

/// A tuning variant: a TOML patch applied to the arm's parameters (XMMM `Params`,
/// [`QConfig`] or [`DqnConfig`]); empty = the defaults.
pub type Variant = String;

/// Apply a TOML patch to a serialisable configuration: tables merge key by key (recursively),
/// other values replace; an unknown key is an error.
pub fn patch<T: Serialize + serde::de::DeserializeOwned>(base: &T, patch: &str) -> Result<T, EvalError> {
    let mut v = toml::Value::try_from(base).map_err(|e| EvalError::Protocol(format!("patch base: {e}")))?;
    let p: toml::Table = toml::from_str(patch).map_err(|e| EvalError::Protocol(format!("patch {patch:?}: {e}")))?;
    fn merge(into: &mut toml::Table, from: toml::Table) {
        for (k, val) in from {
            match (into.get_mut(&k), val) {
                (Some(toml::Value::Table(t)), toml::Value::Table(f)) => merge(t, f),
                (Some(slot), val) => *slot = val,
                (None, val) => {
                    // Optional keys absent from the serialised base are allowed; the
                    // deserialiser below rejects what the type does not know.
                    into.insert(k, val);
                }
            }
        }
    }
    if let Some(t) = v.as_table_mut() {
        merge(t, p);
    }
    v.try_into()
        .map_err(|e| EvalError::Protocol(format!("patch {patch:?}: {e}")))
}

/// What every arm shares: the agent template (params, body plan, channels), the world
/// settings, the tutor, the episode protocol and the seed sets.
#[derive(Clone)]
pub struct Setting {
    /// An agent with the scenario's params, body plan and channels (empty).
    pub template_params: xmmm_core::Params,
    /// The body plan.
    pub spec: xmmm_core::AgentSpec,
    /// The world's channels.
    pub percept_spec: xmmm_core::world::PerceptSpec,
    /// The world's run-time settings.
    pub world_config: xmmm_sim::WorldConfig,
    /// The tutor (training only).
    pub tutor: TutorConfig,
    /// The episode protocol.
    pub episode: EpisodeConfig,
    /// Arm (b)'s triples from the FMSI, or why there are none.
    pub fmsi: Result<SeedSet, String>,
    /// Oracle triples.
    pub oracle: SeedSet,
    /// Placebo triples: (b)'s with the actions redrawn (the oracle's when (b) is unavailable).
    pub placebo: SeedSet,
    /// ε schedule of the baselines in training.
    pub epsilon: EpsilonSchedule,
    /// ε of the baselines when evaluated (and while adapting online after training).
    pub epsilon_eval: f64,
    /// The LLM policy's client and protocol, when an endpoint is configured.
    pub llm: Option<(OpenAiConfig, LlmPolicyConfig)>,
}

/// A trained arm, ready to be forked for each test layout.
pub enum Trained {
    /// An XMMM agent's state (loaded back from its checkpoint) and its params.
    Xmmm {
        /// The params (a tuning variant's).
        params: xmmm_core::Params,
        /// The state.
        state: Box<AgentState>,
        /// The hybrid's planes, synced to `state`'s database (`None`: a serial arm).
        hybrid: Option<Box<HybridPlanes>>,
    },
    /// A Q-table.
    Q(Box<QTable>),
    /// A DQN.
    D(Box<Dqn>),
    /// The LLM policy (nothing trained): the counters its forks share.
    L(Arc<LlmCounters>),
}

impl Trained {
    /// LLM policy: (chat requests, invalid answers) so far; (0, 0) for every other arm.
    pub fn llm_counts(&self) -> (u64, u64) {
        match self {
            Trained::L(c) => c.get(),
            _ => (0, 0),
        }
    }

    /// Parameter count: stored numbers (XMMM: anchor width + emotions + 4 scalars per
    /// association; Q: table entries; DQN: weights).
    pub fn parameters(&self) -> usize {
        match self {
            Trained::Xmmm { state, .. } => {
                let db = &state.db;
                db.len() * (db.width() + 2 * db.drive_count() + 4)
            }
            Trained::Q(q) => q.parameters(),
            Trained::D(d) => d.parameters(),
            Trained::L(_) => 0,
        }
    }

    /// Approximate multiply-adds per decision at the end of training: XMMM serial scans
    /// |𝒜| anchors of width w (recall and store-or-update: 2·|𝒜|·w); Q: a lookup (≈ the action
    /// count); DQN: one forward pass plus, every `train_every` steps, a minibatch forward on
    /// two networks and a backward pass (≈ 3 forward passes per sample).
    pub fn ops_per_step(&self) -> f64 {
        match self {
            Trained::Xmmm { state, .. } => 2.0 * state.db.len() as f64 * state.db.width() as f64,
            Trained::Q(_) => MotorAction::ALL.len() as f64,
            Trained::L(_) => 0.0,
            Trained::D(d) => {
                let f = d.forward_macs() as f64;
                let c = d.config();
                f + 4.0 * f * c.batch as f64 / c.train_every.max(1) as f64
            }
        }
    }

    /// Associations (XMMM) or states (Q) or 0.
    pub fn size(&self) -> usize {
        match self {
            Trained::Xmmm { state, .. } => state.db.len(),
            Trained::Q(q) => q.states(),
            Trained::D(_) | Trained::L(_) => 0,
        }
    }
}

/// The discretiser of the tabular baseline: for the left, centre and right thirds of the
/// camera fan, the strongest colour seen and whether it is near (> 0.5); the floor colour;
/// front bump; hunger ES in three bins.
pub fn discretise(features: &[f32], setting: &Setting) -> u64 {
    let spec = &setting.percept_spec;
    let n_rays = spec
        .sensory
        .iter()
        .filter(|c| c.name.ends_with(".red") && c.name.starts_with("camera."))
        .count();
    let colours = xmmm_sim::CAMERA_PALETTE.len();
    let mut key = 0u64;
    let third = n_rays.div_ceil(3).max(1);
    for sector in 0..3 {
        let (mut best, mut best_v) = (0usize, 0.0f32);
        for ray in sector * third..((sector + 1) * third).min(n_rays) {
            for c in 0..colours {
                let v = features[ray * colours + c];
                if v > best_v {
                    best_v = v;
                    best = c + 1;
                }
            }
        }
        key = key * 20 + (best * 2 + usize::from(best_v > 0.5)) as u64;
    }
    let floor: Vec<usize> = (0..spec.sensory.len())
        .filter(|&i| spec.sensory[i].name.starts_with("floor."))
        .collect();
    let f = floor.iter().position(|&i| features[i] > 0.5).map_or(0, |p| p + 1);
    key = key * 8 + f as u64;
    let bump = spec.sensory_index("bump.front").is_some_and(|i| features[i] > 0.0);
    key = key * 2 + u64::from(bump);
    let ns = spec.sensory.len();
    let hunger_es = features.get(ns).copied().unwrap_or(0.0);
    key * 3 + ((hunger_es * 3.0) as u64).min(2)
}

struct QPolicy<'a> {
    q: &'a mut QTable,
    setting: &'a Setting,
    epsilon: f64,
    rng: ChaCha8Rng,
}

impl LearningPolicy for QPolicy<'_> {
    fn act(&mut self, features: &[f32], explore: bool) -> Result<MotorAction, EvalError> {
        let s = discretise(features, self.setting);
        let eps = if explore {
            self.epsilon
        } else {
            self.setting.epsilon_eval
        };
        Ok(MotorAction::ALL[epsilon_greedy(&self.q.values(s), eps, &mut self.rng)])
    }

    fn learn(&mut self, f: &[f32], a: MotorAction, r: f32, next: &[f32], terminated: bool) -> Result<(), EvalError> {
        let (s, n) = (discretise(f, self.setting), discretise(next, self.setting));
        self.q.update(s, a.index(), r, n, terminated);
        Ok(())
    }
}

struct DqnPolicy<'a> {
    d: &'a mut Dqn,
    epsilon: f64,
    epsilon_eval: f64,
}

fn baseline_err(e: crate::baselines::BaselineError) -> EvalError {
    EvalError::Protocol(e.to_string())
}

impl LearningPolicy for DqnPolicy<'_> {
    fn act(&mut self, features: &[f32], explore: bool) -> Result<MotorAction, EvalError> {
        let eps = if explore { self.epsilon } else { self.epsilon_eval };
        Ok(MotorAction::ALL[self.d.act(features, eps).map_err(baseline_err)?])
    }

    fn learn(&mut self, f: &[f32], a: MotorAction, r: f32, next: &[f32], terminated: bool) -> Result<(), EvalError> {
        self.d.observe(f, a.index(), r, next, terminated).map_err(baseline_err)
    }
}

/// A learner under test or training: the XMMM agent or a baseline, with its body.
pub enum Live {
    /// An XMMM agent (it is its own body).
    Xmmm(Box<Agent>),
    /// A Q-table and its shadow body.
    Q(Box<QTable>, Box<Agent>),
    /// A DQN and its shadow body.
    D(Box<Dqn>, Box<Agent>),
    /// The LLM policy and its shadow body.
    L(Box<LlmPolicy>, Box<Agent>),
}

/// The hybrid arm's NAI, NGA and NTA, each in its default configuration.
///
/// A trained hybrid is tested on every layout of every test set, each from the trained state;
/// its planes are synced to the trained database once ([`HybridPlanes::synced`]) and each test
/// agent gets [forks](Nai::fork) of them, which share the indexes built so far instead of
/// rebuilding an HNSW graph of the whole database for every layout and regime. A fork answers
/// as freshly built planes would, up to the HNSW graph itself (one graph built once rather than
/// one per fork; large batches are inserted in parallel, which makes a graph depend on thread
/// timing).
pub struct HybridPlanes {
    nai: Nai,
    nga: Nga,
    nta: Nta,
}

impl HybridPlanes {
    /// Fresh planes (indexes built as the database grows).
    pub fn new() -> Self {
        Self {
            nai: Nai::hnsw(NaiConfig::default()),
            nga: Nga::new(NgaConfig::default()),
            nta: Nta::hnsw(NtaConfig::default()),
        }
    }

    /// Planes synced to `state`'s database.
    pub fn synced(state: &AgentState, params: &xmmm_core::Params) -> Self {
        let mut p = Self::new();
        let decay = DecayTable::new(params);
        p.nai.sync(&AssociationView::new(&state.db, &decay, 0, state.cycle));
        p.nga.sync(&state.db);
        p.nta.sync(&state.db);
        p
    }

    /// Forks to plug into one more agent.
    pub fn fork(&self) -> Planes {
        Planes {
            retrieval: Some(Box::new(self.nai.fork())),
            gut_feel: Some(Box::new(self.nga.clone())),
            threading: Some(Box::new(self.nta.fork())),
        }
    }

    fn into_planes(self) -> Planes {
        Planes {
            retrieval: Some(Box::new(self.nai)),
            gut_feel: Some(Box::new(self.nga)),
            threading: Some(Box::new(self.nta)),
        }
    }
}

impl Default for HybridPlanes {
    fn default() -> Self {
        Self::new()
    }
}

fn xmmm_agent(
    setting: &Setting,
    params: &xmmm_core::Params,
    seed: u64,
    planes: Option<Planes>,
) -> Result<Agent, EvalError> {
    let mut a = Agent::new(params.clone(), setting.spec.clone(), setting.percept_spec.clone(), seed)?;
    if let Some(p) = planes {
        a.set_planes(p);
    }
    Ok(a)
}

/// The planes the hybrid arm plugs in, in words (`fmsi`: whether arm (b)'s FMSI seeds exist).
pub fn hybrid_planes(fmsi: bool) -> String {
    let seeds = if fmsi {
        "the FMSI seed triples of arm (b) (Plane 4)"
    } else {
        "the oracle seed triples as the FMSI stand-in (Plane 4: arm (b)'s FMSI seeds are unavailable)"
    };
    format!("NAI (Plane 1, HNSW), NGA (Plane 2), NTA (Plane 3, HNSW), each with its default configuration, + {seeds}")
}

impl Live {
    /// A fresh, untrained learner of `arm` (variant `variant`), seeded by `seed`.
    pub fn new(arm: Arm, variant: &str, setting: &Setting, seed: u64) -> Result<Self, EvalError> {
        Ok(match arm {
            Arm::TabularQ => Live::Q(
                Box::new(QTable::new(
                    patch(
                        &QConfig {
                            alpha: 0.1,
                            ..QConfig::default()
                        },
                        variant,
                    )?,
                    MotorAction::ALL.len(),
                )),
                Box::new(shadow(setting, seed)?),
            ),
            Arm::Dqn => {
                let inputs = setting.percept_spec.sensory.len() + setting.spec.drives.len();
                let config = patch(&DqnConfig::default(), variant)?;
                Live::D(
                    Box::new(Dqn::new(config, inputs, MotorAction::ALL.len(), seed).map_err(baseline_err)?),
                    Box::new(shadow(setting, seed)?),
                )
            }
            Arm::LlmPolicy => Live::L(
                Box::new(llm_policy(setting, Arc::default())?),
                Box::new(shadow(setting, seed)?),
            ),
            _ => {
                let params = patch(&setting.template_params, variant)?;
                let mut a = xmmm_agent(
                    setting,
                    &params,
                    seed,
                    (arm == Arm::Hybrid).then(|| HybridPlanes::new().into_planes()),
                )?;
                match arm {
                    Arm::SerialFmsi => {
                        let set = setting.fmsi.as_ref().map_err(|why| {
                            EvalError::Protocol(format!("arm {} is not available: {why}", arm.name()))
                        })?;
                        a.seed(&mut set.clone());
                    }
                    Arm::Hybrid => {
                        a.seed(&mut setting.fmsi.as_ref().unwrap_or(&setting.oracle).clone());
                    }
                    Arm::SeedOracle => {
                        a.seed(&mut setting.oracle.clone());
                    }
                    Arm::SeedPlacebo => {
                        a.seed(&mut setting.placebo.clone());
                    }
                    _ => {}
                }
                Live::Xmmm(Box::new(a))
            }
        })
    }

    /// A learner forked from a trained arm for one test layout.
    pub fn fork(trained: &Trained, setting: &Setting, seed: u64) -> Result<Self, EvalError> {
        Ok(match trained {
            Trained::Xmmm { params, state, hybrid } => {
                let mut a = xmmm_agent(setting, params, seed, hybrid.as_ref().map(|h| h.fork()))?;
                a.restore_state((**state).clone())?;
                Live::Xmmm(Box::new(a))
            }
            Trained::Q(q) => Live::Q(q.clone(), Box::new(shadow(setting, seed)?)),
            Trained::D(d) => Live::D(
                Box::new(d.fork(seed).map_err(baseline_err)?),
                Box::new(shadow(setting, seed)?),
            ),
            Trained::L(counters) => Live::L(
                Box::new(llm_policy(setting, Arc::clone(counters))?),
                Box::new(shadow(setting, seed)?),
            ),
        })
    }

    /// Freeze it into a [`Trained`]; XMMM agents go through a checkpoint file at `path`
    /// (saved, loaded back and checked equal); for the `hybrid`, planes are synced to the
    /// loaded database once and forked into each test agent.
    pub fn into_trained(self, path: &Path, scenario: &str, seed: u64, hybrid: bool) -> Result<Trained, EvalError> {
        Ok(match self {
            Live::Xmmm(a) => {
                checkpoint::save(path, &a, scenario, seed).map_err(|e| EvalError::Protocol(e.to_string()))?;
                let loaded = checkpoint::load(path)
                    .and_then(|c| c.into_agent())
                    .map_err(|e| EvalError::Protocol(e.to_string()))?;
                if loaded.state() != a.state() {
                    return Err(EvalError::Protocol(format!(
                        "checkpoint {} did not round-trip",
                        path.display()
                    )));
                }
                let state = Box::new(loaded.state().clone());
                let params = loaded.params().clone();
                let hybrid = hybrid.then(|| Box::new(HybridPlanes::synced(&state, &params)));
                Trained::Xmmm { params, state, hybrid }
            }
            Live::Q(q, _) => Trained::Q(q),
            Live::D(d, _) => Trained::D(d),
            Live::L(p, _) => Trained::L(p.counters()),
        })
    }

    /// One episode on the world's current layout.
    ///
    /// `phase`: training (tutor for XMMM, ε schedule for baselines, learning on), `Frozen`
    /// test (no tutor, no learning, ε_eval) or `Online` test (no tutor, learning on, ε_eval).
    pub fn episode(
        &mut self,
        world: &mut SimWorld,
        setting: &Setting,
        phase: Phase,
        max_cycles: u64,
        rng: &mut ChaCha8Rng,
    ) -> Result<EpisodeResult, EvalError> {
        let learn = phase != Phase::Frozen;
        match self {
            Live::Xmmm(a) => {
                a.set_learning_frozen(!learn);
                if let Phase::Training { .. } = phase {
                    let mut tutor =
                        TroopyTutor::new(world, setting.tutor.clone()).map_err(|source| EvalError::Sim {
                            context: "tutor".into(),
                            source,
                        })?;
                    run_episode(
                        world,
                        a,
                        &mut Driver::Xmmm {
                            tutor: Some(&mut tutor),
                        },
                        &setting.episode,
                        max_cycles,
                    )
                } else {
                    run_episode(
                        world,
                        a,
                        &mut Driver::Xmmm { tutor: None },
                        &setting.episode,
                        max_cycles,
                    )
                }
            }
            Live::Q(q, body) => {
                let epsilon = match phase {
                    Phase::Training { step, budget } => setting.epsilon.at(step, budget),
                    _ => setting.epsilon_eval,
                };
                let mut p = QPolicy {
                    q,
                    setting,
                    epsilon,
                    rng: ChaCha8Rng::seed_from_u64(rng.random()),
                };
                let explore = matches!(phase, Phase::Training { .. });
                let mut d = Driver::Policy {
                    policy: &mut p,
                    learn,
                    explore,
                };
                run_episode(world, body, &mut d, &setting.episode, max_cycles)
            }
            Live::D(dq, body) => {
                let epsilon = match phase {
                    Phase::Training { step, budget } => setting.epsilon.at(step, budget),
                    _ => setting.epsilon_eval,
                };
                let mut p = DqnPolicy {
                    d: dq,
                    epsilon,
                    epsilon_eval: setting.epsilon_eval,
                };
                let explore = matches!(phase, Phase::Training { .. });
                let mut d = Driver::Policy {
                    policy: &mut p,
                    learn,
                    explore,
                };
                run_episode(world, body, &mut d, &setting.episode, max_cycles)
            }
            Live::L(p, body) => {
                let mut p = LlmDriver { p, setting };
                let mut d = Driver::Policy {
                    policy: &mut p,
                    learn: false,
                    explore: false,
                };
                run_episode(world, body, &mut d, &setting.episode, max_cycles)
            }
        }
    }
}

/// An LLM policy for `setting`'s endpoint, counting into `counters`.
fn llm_policy(setting: &Setting, counters: Arc<LlmCounters>) -> Result<LlmPolicy, EvalError> {
    let (client, config) = setting
        .llm
        .as_ref()
        .ok_or_else(|| EvalError::Protocol("arm d_llm_policy: no OpenAI-compatible endpoint is configured".into()))?;
    LlmPolicy::new(client.clone(), config.clone(), counters)
        .map_err(|e| EvalError::Protocol(format!("d_llm_policy: {e}")))
}

struct LlmDriver<'a> {
    p: &'a mut LlmPolicy,
    setting: &'a Setting,
}

impl LearningPolicy for LlmDriver<'_> {
    fn act(&mut self, features: &[f32], _explore: bool) -> Result<MotorAction, EvalError> {
        let drives: Vec<String> = self.setting.spec.drives.iter().map(|d| d.name.clone()).collect();
        self.p
            .act(features, &self.setting.percept_spec, &drives)
            .map_err(|e| EvalError::Protocol(format!("d_llm_policy: {e}")))
    }

    fn learn(&mut self, _: &[f32], _: MotorAction, _: f32, _: &[f32], _: bool) -> Result<(), EvalError> {
        Ok(())
    }
}

fn shadow(setting: &Setting, seed: u64) -> Result<Agent, EvalError> {
    let template = Agent::new(
        setting.template_params.clone(),
        setting.spec.clone(),
        setting.percept_spec.clone(),
        seed,
    )?;
    shadow_body(&template, seed)
}

/// Which phase an episode belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    /// Training, at `step` of `budget` environment steps.
    Training {
        /// Steps so far.
        step: u64,
        /// The budget.
        budget: u64,
    },
    /// Test, learning frozen.
    Frozen,
    /// Test, learning on (online adaptation).
    Online,
}
