//! `xmmm eval generalisation`: the four-way generalisation eval of S4 Step 5 (issue 9).
//!
//! Arms (see [`arms::Arm`]): (a) serial XMMM from an empty database, tutor in training
//! only; (b) serial XMMM seeded by the FMSI, with placebo and oracle seed controls; (c) the
//! hybrid; (d) conventional baselines (tabular Q, a candle DQN; an LLM policy only with an
//! endpoint) rewarded with the homeostatic drive reduction D(H_t) − D(H_{t+1}). The baselines
//! stand in for the paper's "RLHF-augmented LLM", which cannot run here.
//!
//! Pipeline: generate the splits ([`splits`]) and hash every layout (the train/test overlap
//! must be zero or the eval stops); build and hash the seed triples ([`seeds`]) before any
//! test; score the random policy (0) and the scripted oracle (1) on every test layout; for
//! every arm spend the same tuning budget on validation layouts only; train each arm for
//! the same number of environment steps per training seed on the same layout stream;
//! checkpoint the XMMM agents; test every arm on every test layout in two regimes (frozen,
//! and online adaptation with a fixed interaction budget, each from the trained state);
//! aggregate with IQM, stratified bootstrap CIs, the probability of improvement for the
//! pre-registered contrasts, performance profiles; write the report ([`report`]).
//!
//! The sealed split is generated and used only with `--size full`.

pub mod arms;
pub mod cli;
pub mod episode;
pub mod report;
pub mod seeds;
pub mod splits;
pub mod stats;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use xmmm_sim::{SimWorld, TroopyTutor, World};

use arms::{Arm, Live, Phase, Setting, Trained};
use episode::{Driver, EpisodeConfig, EpisodeResult, random_driver, run_episode, shadow_body};
use splits::{Overlap, Split, SplitSpec};

use crate::baselines::EpsilonSchedule;
use crate::baselines::llm::LlmPolicyConfig;
use crate::error::EvalError;
use crate::scenario::Scenario;

/// The run's size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Size {
    /// A few seeds and layouts (the test suite's).
    Smoke,
    /// The pre-registered size (≥ 10 training seeds × ≥ 100 test layouts), with the sealed set.
    Full,
}

/// Tuning variants per arm family (TOML patches); each arm tries the first `tuning_trials`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variants {
    /// XMMM `Params` patches (all XMMM arms).
    pub xmmm: Vec<String>,
    /// `QConfig` patches.
    pub tabular_q: Vec<String>,
    /// `DqnConfig` patches.
    pub dqn: Vec<String>,
}

impl Default for Variants {
    fn default() -> Self {
        Self {
            xmmm: vec![String::new(), "sensory_weight = 0.8".into(), "gamma = 0.95".into()],
            tabular_q: vec![String::new(), "alpha = 0.3".into(), "gamma = 0.95".into()],
            dqn: vec![String::new(), "lr = 0.001".into(), "hidden = 128".into()],
        }
    }
}

/// Everything that sizes and shapes a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalConfig {
    /// The size preset this configuration started from.
    pub size: Size,
    /// Training seeds per arm.
    pub train_seeds: usize,
    /// Training layouts (cycled in order).
    pub train_layouts: usize,
    /// Environment steps per training seed (every arm).
    pub train_budget: u64,
    /// Validation layouts (tuning only).
    pub validation_layouts: usize,
    /// Layouts per test set.
    pub test_layouts: usize,
    /// Online regime: environment steps of adaptation on each test layout before the
    /// measured episode (every arm).
    pub online_adapt_steps: u64,
    /// Variants tried per arm on validation (the same number for every arm; 1 = no tuning).
    pub tuning_trials: usize,
    /// Learning-curve points.
    pub curve_points: usize,
    /// Bootstrap resamples.
    pub bootstrap_resamples: usize,
    /// The episode protocol.
    pub episode: EpisodeConfig,
    /// Tuning variants.
    pub variants: Variants,
    /// ε schedule of the baselines in training.
    pub epsilon: EpsilonSchedule,
    /// ε of the baselines in test (and the online regime's adaptation).
    pub epsilon_eval: f64,
    /// The LLM-policy arm's endpoint and protocol (it runs only with an endpoint).
    #[serde(default)]
    pub llm_policy: LlmPolicyConfig,
}

impl EvalConfig {
    /// The preset of `size`.
    pub fn preset(size: Size) -> Self {
        let base = Self {
            size,
            train_seeds: 10,
            train_layouts: 200,
            train_budget: 60_000,
            validation_layouts: 20,
            test_layouts: 100,
            online_adapt_steps: 900,
            tuning_trials: 3,
            curve_points: 12,
            bootstrap_resamples: 2000,
            episode: EpisodeConfig::default(),
            variants: Variants::default(),
            epsilon: EpsilonSchedule::default(),
            epsilon_eval: 0.05,
            llm_policy: LlmPolicyConfig::default(),
        };
        match size {
            Size::Full => base,
            Size::Smoke => Self {
                train_seeds: 2,
                train_layouts: 4,
                train_budget: 1_500,
                validation_layouts: 2,
                test_layouts: 2,
                online_adapt_steps: 150,
                tuning_trials: 2,
                curve_points: 4,
                bootstrap_resamples: 200,
                episode: EpisodeConfig {
                    timeout_cycles: 300,
                    tutor_delay_cycles: 30,
                    ..EpisodeConfig::default()
                },
                ..base
            },
        }
    }

    /// The preset of `size` with the keys of a TOML file's text patched over it.
    pub fn from_toml_over(size: Size, text: &str) -> Result<Self, EvalError> {
        let mut c = arms::patch(&Self::preset(size), text)?;
        c.size = size;
        Ok(c)
    }
}

/// One measured episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Arm name, or `random` / `oracle` for the references.
    pub arm: String,
    /// Training seed (references: 0).
    pub seed: usize,
    /// `frozen` or `online` (references: `reference`).
    pub regime: String,
    /// Test split.
    pub split: String,
    /// Layout index in the split.
    pub layout: usize,
    /// The episode.
    pub result: EpisodeResult,
}

/// One learning-curve point: training episodes of one arm and seed ending in a step bin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Arm.
    pub arm: String,
    /// Seed.
    pub seed: usize,
    /// Upper edge of the bin, environment steps.
    pub steps: u64,
    /// Success rate of the training episodes that ended in the bin.
    pub success: f64,
    /// Mean cycles of those episodes.
    pub cycles: f64,
    /// Tutor cycles in the bin.
    pub tutor_cycles: u64,
}

/// Compute of one arm and seed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Compute {
    /// Arm.
    pub arm: String,
    /// Seed.
    pub seed: usize,
    /// Training environment steps.
    pub train_steps: u64,
    /// Wall-clock seconds of training.
    pub train_seconds: f64,
    /// Wall-clock seconds of testing (both regimes).
    pub test_seconds: f64,
    /// Parameters (stored numbers) after training.
    pub parameters: usize,
    /// Approximate multiply-adds per decision after training.
    pub ops_per_step: f64,
    /// Associations (XMMM) or visited states (Q) after training.
    pub size: usize,
    /// Tutor-supplied cycles in training.
    pub tutor_cycles: u64,
    /// Training episodes.
    pub episodes: u64,
    /// LLM policy: chat requests sent in testing (other arms: 0).
    pub llm_requests: u64,
    /// LLM policy: answers that were not a valid action (the held action was kept).
    pub llm_invalid: u64,
}

/// A tuning trial.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TuningTrial {
    /// Arm.
    pub arm: String,
    /// The variant patch.
    pub variant: String,
    /// Validation success rate (frozen regime).
    pub success: f64,
    /// Validation mean cycles.
    pub cycles: f64,
    /// Whether it was selected.
    pub selected: bool,
}

/// Everything a run produced (the report is written from it).
#[derive(Clone, Debug, Serialize)]
pub struct EvalResults {
    /// The configuration.
    pub config: EvalConfig,
    /// Split definitions used.
    pub splits: Vec<SplitSpec>,
    /// (split, index, layout seed, generator seed, hash).
    pub layout_hashes: Vec<(String, usize, u64, u64, String)>,
    /// Pairwise overlaps of train with every other split.
    pub overlaps: Vec<Overlap>,
    /// Seed-set name → hash (hex), fixed before any test.
    pub triple_hashes: Vec<(String, String, usize)>,
    /// Whether the triple hashes were unchanged after the tests.
    pub triple_hashes_verified: bool,
    /// Arms run.
    pub arms: Vec<Arm>,
    /// Arms requested but not available, with the reason.
    pub unavailable: Vec<(Arm, String)>,
    /// Tuning trials.
    pub tuning: Vec<TuningTrial>,
    /// Every measured test episode (and the references).
    pub rows: Vec<Row>,
    /// Learning curves.
    pub curves: Vec<CurvePoint>,
    /// Compute table.
    pub compute: Vec<Compute>,
    /// Whether the sealed split was used.
    pub sealed_used: bool,
    /// The hybrid's planes in words.
    pub hybrid_planes: String,
    /// Total wall-clock seconds.
    pub wall_seconds: f64,
}

/// A hook told of progress: (arm, seed, phase).
pub type Progress<'a> = &'a (dyn Fn(&str, usize, &str) + Sync);

/// Seed for tuning runs (disjoint from the main training seeds 0..train_seeds).
pub const TUNING_SEED: u64 = 9_999;

fn setting(config: &EvalConfig, train: &Split, out: &Path) -> Result<Setting, EvalError> {
    let resolved = Scenario::default_scenario()?.resolve("<generalisation>")?;
    let world = SimWorld::new(train.layouts[0].layout.clone(), resolved.world_config.clone()).map_err(|source| {
        EvalError::Sim {
            context: "generalisation world".into(),
            source,
        }
    })?;
    let percept_spec = world.percept_spec().clone();
    let params = resolved.scenario.params.clone();
    let template = xmmm_core::Agent::new(params.clone(), resolved.spec.clone(), percept_spec.clone(), 0)?;
    let drive_names = template.drive_names().to_vec();
    let oracle = seeds::oracle(template, config.episode.fasted_level, &config.episode.quiet_drives)?;
    let fmsi = seeds::fmsi(&percept_spec, &drive_names, &out.join("fmsi_seeds.jsonl"));
    let placebo = seeds::placebo(fmsi.as_ref().unwrap_or(&oracle), 17);
    let llm = match config.llm_policy.client_config() {
        None => None,
        Some(Ok(client)) => Some((client, config.llm_policy.clone())),
        Some(Err(e)) => return Err(EvalError::Protocol(format!("[llm_policy]: {e}"))),
    };
    Ok(Setting {
        template_params: params,
        spec: resolved.spec.clone(),
        percept_spec,
        world_config: resolved.world_config.clone(),
        tutor: resolved.tutor.clone(),
        episode: config.episode.clone(),
        fmsi,
        oracle,
        placebo,
        epsilon: config.epsilon,
        epsilon_eval: config.epsilon_eval,
        llm,
    })
}

fn world_for(setting: &Setting, split: &Split) -> Result<SimWorld, EvalError> {
    SimWorld::new(split.layouts[0].layout.clone(), setting.world_config.clone()).map_err(|source| EvalError::Sim {
        context: "generalisation world".into(),
        source,
    })
}

fn set_layout(world: &mut SimWorld, split: &Split, i: usize, seed: u64) -> Result<(), EvalError> {
    world
        .set_layout(split.layouts[i].layout.clone())
        .map_err(|source| EvalError::Sim {
            context: format!("{} layout {i}", split.spec.name),
            source,
        })?;
    world.reset(seed);
    Ok(())
}

struct TrainOutcome {
    live: Live,
    curve: Vec<(u64, EpisodeResult)>,
    steps: u64,
}

fn train(
    arm: Arm,
    variant: &str,
    setting: &Setting,
    train: &Split,
    budget: u64,
    seed: u64,
) -> Result<TrainOutcome, EvalError> {
    let mut live = Live::new(arm, variant, setting, seed)?;
    if arm == Arm::LlmPolicy {
        // A zero-shot policy: nothing to train.
        return Ok(TrainOutcome {
            live,
            curve: Vec::new(),
            steps: 0,
        });
    }
    let mut world = world_for(setting, train)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xa5a5);
    let (mut steps, mut ep) = (0u64, 0usize);
    let mut curve = Vec::new();
    while steps < budget {
        set_layout(
            &mut world,
            train,
            ep % train.layouts.len(),
            seed * 1_000_003 + ep as u64,
        )?;
        let r = live.episode(
            &mut world,
            setting,
            Phase::Training { step: steps, budget },
            budget - steps,
            &mut rng,
        )?;
        steps += r.cycles.max(1);
        curve.push((steps, r));
        ep += 1;
    }
    Ok(TrainOutcome { live, curve, steps })
}

/// Test `trained` on layout `i` of `split` in `regime`.
fn test_one(
    trained: &Trained,
    setting: &Setting,
    split: &Split,
    i: usize,
    online: bool,
    adapt_steps: u64,
    seed: u64,
) -> Result<EpisodeResult, EvalError> {
    let fork_seed = seed * 7_919 + i as u64;
    let mut live = Live::fork(trained, setting, fork_seed)?;
    let mut world = world_for(setting, split)?;
    let mut rng = ChaCha8Rng::seed_from_u64(fork_seed);
    set_layout(&mut world, split, i, fork_seed)?;
    if online {
        let mut used = 0u64;
        while used < adapt_steps {
            let r = live.episode(&mut world, setting, Phase::Online, adapt_steps - used, &mut rng)?;
            used += r.cycles.max(1);
        }
        live.episode(&mut world, setting, Phase::Online, u64::MAX, &mut rng)
    } else {
        live.episode(&mut world, setting, Phase::Frozen, u64::MAX, &mut rng)
    }
}

fn references(setting: &Setting, tests: &[Split]) -> Result<Vec<Row>, EvalError> {
    let jobs: Vec<(usize, usize)> = tests
        .iter()
        .enumerate()
        .flat_map(|(s, sp)| (0..sp.layouts.len()).map(move |i| (s, i)))
        .collect();
    let rows: Vec<Vec<Row>> = jobs
        .par_iter()
        .map(|&(s, i)| {
            let split = &tests[s];
            let mut world = world_for(setting, split)?;
            let template = xmmm_core::Agent::new(
                setting.template_params.clone(),
                setting.spec.clone(),
                setting.percept_spec.clone(),
                0,
            )?;
            let mut out = Vec::new();
            for name in ["random", "oracle"] {
                set_layout(&mut world, split, i, 31 * i as u64 + 5)?;
                let mut body = shadow_body(&template, i as u64)?;
                let result = if name == "random" {
                    run_episode(
                        &mut world,
                        &mut body,
                        &mut random_driver(1_000 + i as u64),
                        &setting.episode,
                        u64::MAX,
                    )?
                } else {
                    let mut tutor = TroopyTutor::new(
                        &world,
                        xmmm_sim::TutorConfig {
                            urgency_threshold: 0.0,
                            ..setting.tutor.clone()
                        },
                    )
                    .map_err(|source| EvalError::Sim {
                        context: "oracle tutor".into(),
                        source,
                    })?;
                    run_episode(
                        &mut world,
                        &mut body,
                        &mut Driver::Oracle(&mut tutor),
                        &setting.episode,
                        u64::MAX,
                    )?
                };
                out.push(Row {
                    arm: name.into(),
                    seed: 0,
                    regime: "reference".into(),
                    split: split.spec.name.clone(),
                    layout: i,
                    result,
                });
            }
            Ok(out)
        })
        .collect::<Result<_, EvalError>>()?;
    Ok(rows.into_iter().flatten().collect())
}

fn variants_for(arm: Arm, config: &EvalConfig) -> Vec<String> {
    let v = match arm {
        Arm::TabularQ => &config.variants.tabular_q,
        Arm::Dqn => &config.variants.dqn,
        Arm::LlmPolicy => &Vec::new(),
        _ => &config.variants.xmmm,
    };
    let mut v: Vec<String> = v.iter().take(config.tuning_trials.max(1)).cloned().collect();
    if v.is_empty() {
        v.push(String::new());
    }
    v
}

fn tune(
    arm: Arm,
    config: &EvalConfig,
    setting: &Setting,
    train_split: &Split,
    validation: &Split,
    ckpt_dir: &Path,
) -> Result<(String, Vec<TuningTrial>), EvalError> {
    let variants = variants_for(arm, config);
    if variants.len() == 1 {
        return Ok((variants[0].clone(), Vec::new()));
    }
    let mut trials: Vec<TuningTrial> = variants
        .par_iter()
        .enumerate()
        .map(|(k, v)| {
            let out = train(arm, v, setting, train_split, config.train_budget, TUNING_SEED)?;
            let path = ckpt_dir.join(format!("tuning-{}-{k}.xmmm", arm.name()));
            let trained = out
                .live
                .into_trained(&path, "generalisation-tuning", TUNING_SEED, arm == Arm::Hybrid)?;
            let results: Vec<EpisodeResult> = (0..validation.layouts.len())
                .map(|i| test_one(&trained, setting, validation, i, false, 0, TUNING_SEED))
                .collect::<Result<_, _>>()?;
            let n = results.len().max(1) as f64;
            Ok(TuningTrial {
                arm: arm.name().into(),
                variant: v.clone(),
                success: results.iter().filter(|r| r.success).count() as f64 / n,
                cycles: results.iter().map(|r| r.cycles as f64).sum::<f64>() / n,
                selected: false,
            })
        })
        .collect::<Result<_, EvalError>>()?;
    let best = (0..trials.len())
        .min_by(|&a, &b| {
            trials[b]
                .success
                .total_cmp(&trials[a].success)
                .then(trials[a].cycles.total_cmp(&trials[b].cycles))
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    trials[best].selected = true;
    Ok((trials[best].variant.clone(), trials))
}

fn bin_curve(arm: Arm, seed: usize, curve: &[(u64, EpisodeResult)], budget: u64, points: usize) -> Vec<CurvePoint> {
    let points = points.max(1);
    (1..=points)
        .map(|k| {
            let hi = budget * k as u64 / points as u64;
            let lo = budget * (k as u64 - 1) / points as u64;
            let eps: Vec<&EpisodeResult> = curve
                .iter()
                .filter(|(s, _)| *s > lo && *s <= hi)
                .map(|(_, r)| r)
                .collect();
            let n = eps.len();
            CurvePoint {
                arm: arm.name().into(),
                seed,
                steps: hi,
                success: if n > 0 {
                    eps.iter().filter(|r| r.success).count() as f64 / n as f64
                } else {
                    f64::NAN
                },
                cycles: if n > 0 {
                    eps.iter().map(|r| r.cycles as f64).sum::<f64>() / n as f64
                } else {
                    f64::NAN
                },
                tutor_cycles: eps.iter().map(|r| r.tutor_cycles).sum(),
            }
        })
        .collect()
}

/// Run the eval: `arms` in order (unavailable ones are reported, not run); checkpoints go
/// under `out/checkpoints`.
pub fn run(config: &EvalConfig, arms: &[Arm], out: &Path, progress: Progress<'_>) -> Result<EvalResults, EvalError> {
    let t0 = Instant::now();
    let ckpt_dir: PathBuf = out.join("checkpoints");
    std::fs::create_dir_all(&ckpt_dir).map_err(|source| EvalError::Write {
        path: ckpt_dir.clone(),
        source,
    })?;
    // Splits and hashes.
    progress("splits", 0, "generating layouts");
    let specs = splits::standard_splits();
    let sealed_used = config.size == Size::Full;
    let mut generated = Vec::new();
    for s in &specs {
        if s.sealed && !sealed_used {
            continue;
        }
        let count = match s.name.as_str() {
            "train" => config.train_layouts,
            "validation" => config.validation_layouts,
            _ => config.test_layouts,
        };
        generated.push(splits::generate_split(s, count)?);
    }
    if sealed_used {
        let log = out.join("sealed_access.log");
        std::fs::write(
            &log,
            format!(
                "sealed split generated and used by a --size full run, split version {}\n",
                splits::SPLIT_VERSION
            ),
        )
        .map_err(|source| EvalError::Write { path: log, source })?;
    }
    let train_split = generated[0].clone();
    let validation = generated[1].clone();
    let tests: Vec<Split> = generated[2..].to_vec();
    let overlaps: Vec<Overlap> = generated[1..]
        .iter()
        .map(|b| splits::overlap(&train_split, b))
        .collect();
    if let Some(o) = overlaps.iter().find(|o| o.shared_hashes > 0 || o.shared_seeds > 0) {
        return Err(EvalError::Protocol(format!(
            "train and {} share {} layouts ({} seeds): the split is not disjoint",
            o.b, o.shared_hashes, o.shared_seeds
        )));
    }
    let layout_hashes = generated
        .iter()
        .flat_map(|s| {
            s.layouts.iter().enumerate().map(|(i, l)| {
                (
                    s.spec.name.clone(),
                    i,
                    l.seed,
                    l.generator_seed,
                    format!("{:016x}", l.hash),
                )
            })
        })
        .collect();
    // Seeds, frozen and hashed before any test.
    let setting = setting(config, &train_split, out)?;
    let mut triple_hashes = vec![
        (
            setting.oracle.name.clone(),
            format!("{:016x}", setting.oracle.hash),
            setting.oracle.seeds.len(),
        ),
        (
            setting.placebo.name.clone(),
            format!("{:016x}", setting.placebo.hash),
            setting.placebo.seeds.len(),
        ),
    ];
    if let Ok(f) = &setting.fmsi {
        triple_hashes.insert(0, (f.name.clone(), format!("{:016x}", f.hash), f.seeds.len()));
    }
    report::write_json(
        &out.join("triples.json"),
        &serde_json::json!({
            "hashes": triple_hashes,
            "fmsi": setting.fmsi.as_ref().map(|f| &f.triples).ok(),
            "fmsi_unavailable": setting.fmsi.as_ref().err(),
            "oracle": setting.oracle.triples,
            "placebo": setting.placebo.triples,
        }),
    )?;
    progress("references", 0, "random and oracle policies");
    let mut rows = references(&setting, &tests)?;
    let (mut run_arms, mut unavailable) = (Vec::new(), Vec::new());
    for &a in arms {
        let why = a
            .unavailable()
            .map(str::to_string)
            .or_else(|| match (&setting.fmsi, a) {
                (Err(why), Arm::SerialFmsi) => Some(format!("not available: {why}")),
                (_, Arm::LlmPolicy) if setting.llm.is_none() => Some(
                    "not run: no OpenAI-compatible endpoint is configured (`[llm_policy] base_url` in the \
                     config, or XMMM_FM_BASE_URL)"
                        .to_string(),
                ),
                _ => None,
            });
        match why {
            Some(why) => unavailable.push((a, why)),
            None => run_arms.push(a),
        }
    }
    let rows_m = Mutex::new(Vec::new());
    let mut curves = Vec::new();
    let mut compute = Vec::new();
    let mut tuning = Vec::new();
    for &arm in &run_arms {
        progress(arm.name(), 0, "tuning on validation");
        let (variant, trials) = tune(arm, config, &setting, &train_split, &validation, &ckpt_dir)?;
        tuning.extend(trials);
        let per_seed: Vec<(Vec<CurvePoint>, Compute)> = (0..config.train_seeds)
            .into_par_iter()
            .map(|seed| {
                progress(arm.name(), seed, "training");
                let t = Instant::now();
                let outcome = train(arm, &variant, &setting, &train_split, config.train_budget, seed as u64)?;
                let train_seconds = t.elapsed().as_secs_f64();
                let tutor_cycles = outcome.curve.iter().map(|(_, r)| r.tutor_cycles).sum();
                let episodes = outcome.curve.len() as u64;
                let curve = bin_curve(arm, seed, &outcome.curve, config.train_budget, config.curve_points);
                let path = ckpt_dir.join(format!("{}-seed{seed}.xmmm", arm.name()));
                let trained = outcome
                    .live
                    .into_trained(&path, "generalisation", seed as u64, arm == Arm::Hybrid)?;
                progress(arm.name(), seed, "testing (frozen, online)");
                let t = Instant::now();
                let jobs: Vec<(usize, usize, bool)> = tests
                    .iter()
                    .enumerate()
                    .flat_map(|(s, sp)| (0..sp.layouts.len()).flat_map(move |i| [(s, i, false), (s, i, true)]))
                    .collect();
                let results: Vec<Row> = jobs
                    .par_iter()
                    .map(|&(s, i, online)| {
                        let r = test_one(
                            &trained,
                            &setting,
                            &tests[s],
                            i,
                            online,
                            config.online_adapt_steps,
                            seed as u64,
                        )?;
                        Ok(Row {
                            arm: arm.name().into(),
                            seed,
                            regime: if online { "online" } else { "frozen" }.into(),
                            split: tests[s].spec.name.clone(),
                            layout: i,
                            result: r,
                        })
                    })
                    .collect::<Result<_, EvalError>>()?;
                rows_m
                    .lock()
                    .map_err(|_| EvalError::Protocol("poisoned".into()))?
                    .extend(results);
                Ok((
                    curve,
                    Compute {
                        arm: arm.name().into(),
                        seed,
                        train_steps: outcome.steps,
                        train_seconds,
                        test_seconds: t.elapsed().as_secs_f64(),
                        parameters: trained.parameters(),
                        ops_per_step: trained.ops_per_step(),
                        size: trained.size(),
                        tutor_cycles,
                        episodes,
                        llm_requests: trained.llm_counts().0,
                        llm_invalid: trained.llm_counts().1,
                    },
                ))
            })
            .collect::<Result<_, EvalError>>()?;
        for (c, m) in per_seed {
            curves.extend(c);
            compute.push(m);
        }
        progress(arm.name(), config.train_seeds, "done");
    }
    let mut arm_rows = rows_m
        .into_inner()
        .map_err(|_| EvalError::Protocol("poisoned".into()))?;
    arm_rows.sort_by(|a, b| {
        (&a.arm, a.seed, &a.regime, &a.split, a.layout).cmp(&(&b.arm, b.seed, &b.regime, &b.split, b.layout))
    });
    rows.extend(arm_rows);
    let verified = setting
        .fmsi
        .iter()
        .chain([&setting.oracle, &setting.placebo])
        .all(|s| seeds::hash_seeds(&s.triples, &s.seeds) == s.hash);
    Ok(EvalResults {
        config: config.clone(),
        splits: generated.iter().map(|s| s.spec.clone()).collect(),
        layout_hashes,
        overlaps,
        triple_hashes,
        triple_hashes_verified: verified,
        arms: run_arms,
        unavailable,
        tuning,
        rows,
        curves,
        compute,
        sealed_used,
        hybrid_planes: arms::hybrid_planes(setting.fmsi.is_ok()),
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}
