//! One episode of the generalisation task, the same for every arm: the robot starts at the
//! layout's start pose, hunger is set to the fasted level and thirst, fatigue and nausea to
//! zero (the experimenter's manipulation, as in `crate::navigation`), and the episode runs
//! until hunger's satiation event (*success*, Gymnasium `terminated`) or the time limit
//! (`truncated`).
//!
//! Every arm has a *body*: an XMMM [`Agent`] whose drive stage turns the world's body
//! channels into Extents of Stimulation. For the XMMM arms the body is the agent itself; for
//! the baselines, the random and the oracle policy it is a *shadow* agent (empty database,
//! learning frozen, no tutor) whose action is ignored, so that every arm is scored on the same
//! drives, and the baselines' reward D(H_t) − D(H_{t+1}) is computed from the same ES.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use xmmm_core::Agent;
use xmmm_core::motion::ActionSource;
use xmmm_core::world::{MotorAction, NoTutor, Percept, Tutor};
use xmmm_sim::{Layout, SimWorld, TroopyTutor, World, random_command};

use crate::error::EvalError;

/// The episode's limits and manipulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Hunger CV at the start.
    pub fasted_level: f32,
    /// Drives set to zero at the start.
    pub quiet_drives: Vec<String>,
    /// Cycles before the episode is truncated.
    pub timeout_cycles: u64,
    /// Training only: cycles before the tutor may intervene.
    pub tutor_delay_cycles: u64,
    /// Hunger ES at or above which the agent counts as starving (the survival event).
    pub starvation_es: f32,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        Self {
            fasted_level: 0.8,
            quiet_drives: vec!["thirst".into(), "fatigue".into(), "nausea".into()],
            timeout_cycles: 900,
            tutor_delay_cycles: 150,
            starvation_es: 0.99,
        }
    }
}

/// A learning policy driven by observation features (the baselines).
pub trait LearningPolicy {
    /// The action for `features` (`explore`: training or online behaviour, else evaluation).
    fn act(&mut self, features: &[f32], explore: bool) -> Result<MotorAction, EvalError>;
    /// A transition (only called while learning is on).
    fn learn(
        &mut self,
        features: &[f32],
        action: MotorAction,
        reward: f32,
        next: &[f32],
        terminated: bool,
    ) -> Result<(), EvalError>;
}

/// Who chooses the actions.
pub enum Driver<'a> {
    /// The body agent itself (XMMM arms), with the tutor in training only.
    Xmmm {
        /// The tutor, `None` in test.
        tutor: Option<&'a mut TroopyTutor>,
    },
    /// Uniformly random motor commands (the 0 of normalised scores).
    Random(Box<ChaCha8Rng>),
    /// The scripted oracle: the world's tutor, steering to food from the first cycle (the 1
    /// of normalised scores).
    Oracle(&'a mut TroopyTutor),
    /// A baseline learner.
    Policy {
        /// The learner.
        policy: &'a mut dyn LearningPolicy,
        /// Whether it learns during this episode.
        learn: bool,
        /// Whether it explores (ε) during this episode.
        explore: bool,
    },
}

/// One episode's outcome.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// Hunger satiated within the limit.
    pub success: bool,
    /// Environment steps taken (cycles to satiation, or the limit).
    pub cycles: u64,
    /// Metres travelled.
    pub path_length: f64,
    /// Straight-line free distance from the start to the food's edge (the shortest path's
    /// lower bound used by SPL).
    pub shortest: f64,
    /// SPL = success · l / max(p, l).
    pub spl: f64,
    /// Mean over cycles of the mean ES over all drives (homeostatic deviation).
    pub mean_es: f64,
    /// Cycle of the first starvation (hunger ES ≥ `starvation_es`), if any (the survival
    /// event; censored at the limit otherwise, and when satiated first).
    pub starved_at: Option<u64>,
    /// Cycles the tutor supplied the action.
    pub tutor_cycles: u64,
    /// Cycles a learned association supplied the action.
    pub learned_cycles: u64,
}

/// Build a shadow body: the same agent configuration, empty database, learning frozen.
pub fn shadow_body(template: &Agent, seed: u64) -> Result<Agent, EvalError> {
    let mut a = Agent::new(
        template.params().clone(),
        template.spec().clone(),
        template.percept_spec().clone(),
        seed,
    )?;
    a.set_learning_frozen(true);
    Ok(a)
}

/// Observation features of the baselines: the sensory channels and every drive's ES.
pub fn features(percept: &Percept, es: &[f32]) -> Vec<f32> {
    let mut f = Vec::with_capacity(percept.sensory.len() + es.len());
    f.extend_from_slice(&percept.sensory);
    f.extend_from_slice(es);
    f
}

/// Distance from the start pose to the nearest food source's edge, minus the robot radius.
pub fn shortest_distance(layout: &Layout) -> f64 {
    let (rx, ry) = (layout.robot.x, layout.robot.y);
    layout
        .objects
        .iter()
        .filter(|o| o.kind.is_food())
        .map(|o| (((o.x - rx).powi(2) + (o.y - ry).powi(2)).sqrt() - o.extent() - layout.robot.radius).max(0.0))
        .fold(f32::INFINITY, f32::min)
        .min(10.0) as f64
}

/// Run one episode of at most `max_cycles` (≤ the configured limit) on the world's current
/// layout. The world's layout must already be set; the robot is placed at its start pose.
pub fn run_episode(
    world: &mut SimWorld,
    body: &mut Agent,
    driver: &mut Driver<'_>,
    config: &EpisodeConfig,
    max_cycles: u64,
) -> Result<EpisodeResult, EvalError> {
    let hunger = body
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("the agent has no hunger drive".into()))?;
    let start = world.layout().robot.clone();
    world.place_robot(start.x, start.y, start.heading_deg.to_radians());
    let mut percept = world.observe();
    body.set_drive_level("hunger", config.fasted_level);
    for d in &config.quiet_drives {
        body.set_drive_level(d, 0.0);
    }
    let limit = max_cycles.min(config.timeout_cycles);
    let mut out = EpisodeResult {
        shortest: shortest_distance(world.layout()),
        ..EpisodeResult::default()
    };
    let mut last = world.pose();
    let mut es_sum = 0.0f64;
    let mut pending: Option<(Vec<f32>, MotorAction, Vec<f32>)> = None;
    let mut t = 0u64;
    loop {
        let is_xmmm = matches!(driver, Driver::Xmmm { .. });
        let rec = match driver {
            Driver::Xmmm { tutor: Some(tutor) } => {
                tutor.config_mut().enabled = t >= config.tutor_delay_cycles;
                body.step(&percept, &mut **tutor)
            }
            _ => body.step(&percept, &mut NoTutor),
        }
        .map_err(|source| EvalError::Step { cycle: t, source })?;
        let es: Vec<f32> = rec.drives.iter().map(|d| d.es).collect();
        let done = rec.drives[hunger].satiation_event || rec.rbp.is_some_and(|e| e.drive == hunger);
        let (xmmm_action, source) = (rec.command, rec.source.clone());
        es_sum += es.iter().map(|&e| f64::from(e)).sum::<f64>() / es.len().max(1) as f64;
        if out.starved_at.is_none() && es[hunger] >= config.starvation_es {
            out.starved_at = Some(t);
        }
        let feats = (!is_xmmm).then(|| features(&percept, &es));
        if let (
            Some((f0, a0, es0)),
            Driver::Policy {
                policy, learn: true, ..
            },
        ) = (pending.take(), &mut *driver)
        {
            let reward = crate::baselines::drive_reduction(&es0, &es);
            policy.learn(&f0, a0, reward, feats.as_deref().unwrap_or(&[]), done)?;
        }
        if done || t >= limit {
            out.success = done;
            break;
        }
        let command = match driver {
            Driver::Xmmm { .. } => {
                match source {
                    ActionSource::Tutor => out.tutor_cycles += 1,
                    ActionSource::Learned { .. } => out.learned_cycles += 1,
                    _ => {}
                }
                xmmm_action
            }
            Driver::Random(rng) => random_command(&mut **rng),
            Driver::Oracle(tutor) => tutor
                .guide("hunger", 1.0)
                .unwrap_or(MotorAction::RotationalSearch)
                .command(),
            Driver::Policy { policy, explore, .. } => {
                let f = feats.expect("features are built for policies");
                let a = policy.act(&f, *explore)?;
                pending = Some((f, a, es));
                a.command()
            }
        };
        let step = world.step(&command);
        percept = step.observation;
        let p = step.info.pose;
        out.path_length += f64::from(((p.x - last.x).powi(2) + (p.y - last.y).powi(2)).sqrt());
        last = p;
        t += 1;
    }
    out.cycles = t;
    out.mean_es = es_sum / (t + 1) as f64;
    out.spl = if out.success && out.shortest <= 1e-9 {
        1.0
    } else if out.success {
        out.shortest / out.path_length.max(out.shortest)
    } else {
        0.0
    };
    Ok(out)
}

/// A seeded random driver.
pub fn random_driver(seed: u64) -> Driver<'static> {
    Driver::Random(Box::new(ChaCha8Rng::seed_from_u64(seed)))
}
