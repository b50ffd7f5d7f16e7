//! `generalisation-urgency` — "Generalisation emerges from homeostatic urgency" (S3 §1.1,
//! Eq. S3.1; S0 M5.4).
//!
//! S3 §1.1's proposed validation experiment: "Shift Troopy's reward location to a new
//! position not occupied during training, while surrounding arena features remain partially
//! matched. The XMMM predicts that generalisation probability is a monotonically increasing
//! function of drive deprivation magnitude |DE_PD| at the moment of the novel encounter."
//! The mechanism is the CS floor reduction CS_global = CS_0·(1 − α_c·|DE_PD|) (Eq. S3.1): the
//! hungrier the agent, the weaker a partial match it will act on.
//!
//! Per seed: one agent is trained from an empty database on the controlled navigation
//! protocol (as in `lesion`). The food source is then moved to [`NEW_FOOD`], a place no food
//! occupied in training (the arena, the panel, the water and the zones stay where they were).
//! The trained state is copied into one agent per fasted hunger level (|DE_hunger| = ES_hunger
//! at the start, S0 Eq. 6), and each copy runs test trials from the training starts with the
//! tutor off and learning on (a successful transfer is reinforced by RBP, as S3 §1.1 says).
//! A trial **generalises** when hunger is satiated at the moved food within the limit. The
//! deprivation at the novel encounter is measured, not assumed: ES_hunger on the first cycle
//! the moved food is in the camera's view (hunger keeps rising during a trial).
//!
//! Criteria: P(generalisation) rises with |DE_PD| (the 95% CI of the mean per-seed OLS slope
//! of success against the fasted level lies above 0), and it rises monotonically (the Spearman
//! correlation of the mean success per level with the level is at least 0.8, a threshold
//! chosen here because the paper names none).

use serde::Serialize;

use super::figures::{self, Axes, Series};
use super::lesion::{ArmTest, test_protocol, train};
use super::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::error::EvalError;
use crate::navigation::{NavTrial, Protocol, navigation_trials_observed};
use crate::run::{CycleView, Run};
use crate::stats;

/// Where the food is moved for the test (x, y in metres): 0.16 m from its trained place
/// (−0.35, 0.2), toward the colour panel, on free floor.
pub const NEW_FOOD: (f32, f32) = (-0.24, 0.31);

/// The protocol.
#[derive(Clone, Debug, Serialize)]
pub struct UrgencyProtocol {
    /// Training (intact agent, tutor after its delay), with the food in its layout place.
    pub training: Protocol,
    /// The fasted hunger levels of the test arms (|DE_PD| at the trial start).
    pub levels: Vec<f32>,
    /// Test trials per level (the training starts in turn; tutor never enabled).
    pub test_trials: usize,
    /// Cycles before a test trial is given up (short, so that hunger's own rise of about
    /// 1/2400 per cycle does not wash out the manipulation).
    pub test_timeout_cycles: u64,
    /// The moved food's position.
    pub new_food: (f32, f32),
}

impl UrgencyProtocol {
    /// The protocol at the configuration's size.
    pub fn for_config(config: &Config) -> Self {
        Self {
            training: Protocol {
                trials: config.pick(15, 6),
                ..Protocol::default()
            },
            levels: config.pick(vec![0.15, 0.3, 0.45, 0.6, 0.75, 0.9], vec![0.15, 0.5, 0.85]),
            test_trials: config.pick(6, 3),
            test_timeout_cycles: 600,
            new_food: NEW_FOOD,
        }
    }
}

/// One test arm (one fasted level).
#[derive(Clone, Debug, Serialize)]
pub struct LevelTest {
    /// The fasted level.
    pub level: f32,
    /// The trials.
    pub trials: Vec<NavTrial>,
    /// ES_hunger on the first cycle of each trial with the moved food in view (`None`: never
    /// seen).
    pub es_at_encounter: Vec<Option<f32>>,
}

impl LevelTest {
    /// Fraction of trials that reached the moved food.
    pub fn success(&self) -> f64 {
        ArmTest {
            trials: self.trials.clone(),
            distress_cycles: 0,
            blocked_cycles: 0,
        }
        .success()
    }
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// The training trials.
    pub training: Vec<NavTrial>,
    /// One test per level, in the protocol's order.
    pub tests: Vec<LevelTest>,
}

fn run_seed(config: &Config, seed: u64, p: &UrgencyProtocol) -> Result<SeedResult, EvalError> {
    let (mut resolved, training, run) = train(config, seed, &p.training)?;
    let trained = run.agent();
    let food = resolved
        .layout
        .objects
        .iter()
        .position(|o| o.kind.is_food())
        .ok_or_else(|| EvalError::Protocol("the layout has no food source".into()))?;
    resolved.layout.objects[food].x = p.new_food.0;
    resolved.layout.objects[food].y = p.new_food.1;
    let food_channels: Vec<usize> = trained
        .percept_spec()
        .sensory
        .iter()
        .enumerate()
        .filter(|(_, c)| c.name.starts_with("camera.") && c.name.ends_with(".brown"))
        .map(|(i, _)| i)
        .collect();
    let hunger = trained
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("the agent has no hunger drive".into()))?;
    let mut tests = Vec::with_capacity(p.levels.len());
    for &level in &p.levels {
        let mut agent = xmmm_core::Agent::new(
            trained.params().clone(),
            trained.spec().clone(),
            trained.percept_spec().clone(),
            0,
        )?;
        agent.restore_state(trained.state().clone())?;
        let mut test = Run::new(&resolved)?;
        test.replace_agent(agent)?;
        let mut out = LevelTest {
            level,
            trials: Vec::with_capacity(p.test_trials),
            es_at_encounter: Vec::with_capacity(p.test_trials),
        };
        // One trial at a time (the agent keeps what it learns), so that each trial's first
        // sight of the moved food is its own.
        for k in 0..p.test_trials {
            let start = p.training.starts[k % p.training.starts.len()];
            let protocol = Protocol {
                fasted_level: level,
                timeout_cycles: p.test_timeout_cycles,
                ..test_protocol(&p.training, 1, vec![start])
            };
            let (mut es, mut fed) = (None, false);
            let trial = navigation_trials_observed(&mut test, &protocol, &mut |v: &CycleView<'_>| {
                // Only sightings before the meal count (the meal's cycles are observed too).
                fed |= v.record.drives[hunger].satiation_event;
                if !fed && es.is_none() && v.record.senses.iter().any(|&s| food_channels.contains(&(s as usize))) {
                    es = Some(v.record.drives[hunger].es);
                }
                Ok(())
            })?;
            out.trials.extend(trial);
            out.es_at_encounter.push(es);
        }
        tests.push(out);
    }
    Ok(SeedResult { training, tests })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = UrgencyProtocol::for_config(config);
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let per = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    report.metric(
        "training success rate",
        "",
        &per(&|r| r.training.iter().filter(|t| t.success).count() as f64 / r.training.len().max(1) as f64),
        b,
    );
    let mut mean_success = Vec::with_capacity(p.levels.len());
    let mut band = Series {
        name: "P(generalisation), mean over seeds (95% CI)".into(),
        ..Default::default()
    };
    for (k, &level) in p.levels.iter().enumerate() {
        let success = per(&|r| r.tests[k].success());
        report.metric(&format!("|DE_PD| {level:.2}: generalisation rate"), "", &success, b);
        let es: Vec<f64> = results
            .iter()
            .flat_map(|(_, r)| r.tests[k].es_at_encounter.iter().flatten().map(|&e| f64::from(e)))
            .collect();
        if !es.is_empty() {
            report.metric(
                &format!("|DE_PD| {level:.2}: ES_hunger at the novel encounter"),
                "",
                &es,
                b,
            );
        }
        report.metric(
            &format!("|DE_PD| {level:.2}: trials with the moved food seen"),
            "",
            &per(&|r| {
                let t = &r.tests[k].es_at_encounter;
                t.iter().filter(|e| e.is_some()).count() as f64 / t.len().max(1) as f64
            }),
            b,
        );
        if let Some(ci) = b.ci(&success, stats::mean) {
            band.points.push((f64::from(level), ci.estimate));
            band.band.push((f64::from(level), ci.low, ci.high));
        }
        mean_success.push(stats::mean(&success).unwrap_or(f64::NAN));
    }
    let levels: Vec<f64> = p.levels.iter().map(|&l| f64::from(l)).collect();
    let slopes: Vec<f64> = results
        .iter()
        .filter_map(|(_, r)| {
            let y: Vec<f64> = r.tests.iter().map(LevelTest::success).collect();
            stats::ols(&levels, &y).map(|f| f.slope)
        })
        .collect();
    report.metric(
        "per-seed slope of generalisation rate against |DE_PD|",
        "per unit",
        &slopes,
        b,
    );
    let slope = b.ci(&slopes, stats::mean);
    report.criterion(
        "P(generalisation) increases with |DE_PD| (the 95% CI of the mean per-seed OLS slope of the success rate \
         against the fasted level lies above 0)",
        format!("slope {}", fmt_ci(&slope)),
        slope.is_some_and(|i| i.above_zero()),
    );
    // The paper's variable: deprivation at the moment of the novel encounter, per trial.
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (_, r) in &results {
        for t in &r.tests {
            for (trial, es) in t.trials.iter().zip(&t.es_at_encounter) {
                if let Some(es) = es {
                    x.push(f64::from(*es));
                    y.push(f64::from(u8::from(trial.success)));
                }
            }
        }
    }
    let pooled = stats::pairs_bootstrap_slope(&x, &y, b);
    report.criterion(
        "success rises with the deprivation measured at the novel encounter (pairs-bootstrap 95% CI of the OLS \
         slope of success against ES_hunger at first sight of the moved food, over all trials that saw it, lies \
         above 0)",
        format!("slope {} over {} trials", fmt_ci(&pooled), x.len()),
        pooled.is_some_and(|i| i.above_zero()),
    );
    let rho = stats::spearman(&levels, &mean_success);
    report.criterion(
        "the increase is monotonic (Spearman correlation of the mean success rate per level with the level ≥ 0.8)",
        format!(
            "ρ = {}; mean success per level {}",
            rho.map_or("undefined".into(), |r| format!("{r:.3}")),
            mean_success
                .iter()
                .zip(&p.levels)
                .map(|(s, l)| format!("{l:.2}: {s:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        rho.is_some_and(|r| r >= 0.8),
    );
    report.notes.push(format!(
        "The food moves from its trained place to ({:.2}, {:.2}); every level starts from the same trained state; \
         the tutor is off in the test, learning on.",
        p.new_food.0, p.new_food.1
    ));
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        figures::lines(
            &out.join("generalisation_vs_deprivation.png"),
            &Axes {
                title: "S3 §1.1: generalisation to the moved food against |DE_PD| (tutor off)".into(),
                x: "fasted hunger level |DE_PD|".into(),
                y: "P(food reached within the limit)".into(),
                y_zero: true,
            },
            &[band],
        )?;
    }
    Ok(report)
}
