//! `gut-feel` — S3 "Intuition and Gut Feel", S3.3: "When a new sensory input S(t) enters the
//! Body Map, the first pass of the Association Database search matches on sensory state alone,
//! producing a rapid aggregate allostatic response before any contextual threading has been
//! initiated": GF(t) = Σ_{j ∈ A_S-match} IF_j · D_j^AS (S3.3), positive for approach, negative
//! for aversion, "the accumulated reinforcement history of the stimulus delivered in a single
//! cycle without deliberation". The core computes GF (normalised, spec-notes) in the gut-feel
//! stage, before Autonomic Stress, Linking and contextual recall (Eq. 16) of the same cycle.
//!
//! Protocol, per seed (default Troopy arena): one agent gains experience of both stimuli —
//! `food_trials` tutor-assisted navigation trials to food ([`crate::navigation`]; satiation and
//! RBP re-tag the associations near food toward relief), then `pain_trials` placements on the
//! pain band (as in `fear`; pain tags them with stress). Learning is then frozen (so that the
//! probes read one fixed database) and four probes of `probe_cycles` cycles are run, each
//! starting with the robot placed so that the stimulus comes into view on the probe's first
//! cycle: the **food** sight pose with the appetitive drives at zero (no goal: undirected
//! threading), the same pose **hungry** (hunger 0.8: directed threading toward food), the
//! **band** sight pose (no contact) with the drives at zero, and a **neutral** pose (arena
//! centre, facing away from both). A naive agent (same seed, empty database) runs the food
//! and band probes. Two diagnostic arms carry no criterion: an agent with the pain experience
//! only (band and food probes), and the full training with `s_match_threshold` tightened to
//! 0.9 (how selective S-match must be for GF to tell the stimuli apart); the AS_j tags of the
//! pain-prime associations are reported (RBP at the pain drive's satiation re-tags them
//! toward relief).
//!
//! Criteria (each over seeds, 95% bootstrap CIs):
//!
//! 1. positive gut feel: GF > 0 on the first cycle at the food, in most seeds (rate CI above
//!    0.5);
//! 2. aversive gut feel: GF < 0 on the first cycle at the band, in most seeds (rate CI above
//!    0.5);
//! 3. it is the stimulus's history: GF(food) − GF(band) on the first cycle has its paired CI
//!    above 0, and the naive agent's first-cycle GF is 0 at both (every seed);
//! 4. it is non-contextual (sensory state alone, no drive context): the first-cycle GF at the
//!    food is the same hungry as sated (|difference| < 0.02 in every seed), although the
//!    threading mode differs.

use serde::Serialize;
use xmmm_core::linking::ThreadingMode;
use xmmm_core::motion::ActionSource;

use super::{Pose, as_rate, condition_pain, mean_or_nan, place, poses, quiet, scenario, train_food};
use crate::error::EvalError;
use crate::experiments::figures::{self, Axes};
use crate::experiments::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;
use crate::stats;

/// Protocol sizes.
#[derive(Clone, Debug, Serialize)]
pub struct GutFeelProtocol {
    /// Tutor-assisted navigation trials to food.
    pub food_trials: usize,
    /// Placements on the pain band.
    pub pain_trials: usize,
    /// Cycles after each pain placement.
    pub pain_cycles: u64,
    /// Cycles of one probe.
    pub probe_cycles: u64,
    /// Hunger CV of the hungry probe.
    pub hungry_level: f32,
}

/// One probe's record.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Probe {
    /// GF on the first cycle (the stimulus comes into view).
    pub gf_first: f64,
    /// GF on every cycle of the probe.
    pub gf: Vec<f64>,
    /// Threading mode on the first cycle.
    pub mode_first: String,
    /// Autonomic Stress (ES) on the first cycle.
    pub stress_first: f64,
    /// The first cycle (from 0) whose action came from a learned association, if any.
    pub first_learned: Option<u64>,
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// Food, drives quiet.
    pub food: Probe,
    /// Food, hungry.
    pub food_hungry: Probe,
    /// Pain band, drives quiet.
    pub band: Probe,
    /// Neutral pose, drives quiet.
    pub neutral: Probe,
    /// The naive agent at the food.
    pub naive_food: Probe,
    /// The naive agent at the band.
    pub naive_band: Probe,
    /// An agent with the pain experience only, at the band.
    pub pain_only_band: Probe,
    /// The same agent at the food.
    pub pain_only_food: Probe,
    /// The trained agent with `s_match_threshold` tightened to 0.9 (a sensitivity arm, not a
    /// criterion): at the food.
    pub tight_food: Probe,
    /// The tightened arm at the band.
    pub tight_band: Probe,
    /// IF-weighted mean AS_j tag of the pain-prime associations after training.
    pub pain_tag: f64,
    /// Share of the pain-prime associations whose AS_j tag is negative.
    pub pain_negative_share: f64,
    /// Associations after training.
    pub associations: usize,
    /// Successful navigation trials.
    pub food_successes: usize,
}

fn probe(run: &mut Run, pose: Pose, hunger: f32, cycles: u64) -> Result<Probe, EvalError> {
    place(run, pose);
    quiet(run);
    run.agent_mut().set_drive_level("hunger", hunger);
    let mut p = Probe::default();
    let mut k = 0u64;
    run.run(cycles, &mut |v: &CycleView<'_>| {
        let gf = f64::from(v.record.gut_feel);
        if k == 0 {
            p.gf_first = gf;
            p.mode_first = v.record.mode.name().to_string();
            p.stress_first = f64::from(v.record.stress);
        }
        p.gf.push(gf);
        if p.first_learned.is_none() && matches!(v.record.source, ActionSource::Learned { .. }) {
            p.first_learned = Some(k);
        }
        k += 1;
        Ok(())
    })?;
    Ok(p)
}

fn pain_tags(run: &Run) -> Result<(f64, f64), EvalError> {
    let pains = [super::drive(run, "pain_front")?, super::drive(run, "pain_rear")?];
    let db = run.agent().associations();
    let v = run.agent().view();
    let (mut acc, mut w, mut neg, mut n) = (0.0, 0.0, 0usize, 0usize);
    for i in 0..db.len() {
        let id = xmmm_core::AssociationId(i as u32);
        if pains.contains(&usize::from(db.prime_drive(id))) {
            let f = f64::from(v.impact(id));
            acc += f * f64::from(db.autonomic(id));
            w += f;
            n += 1;
            neg += usize::from(db.autonomic(id) < 0.0);
        }
    }
    Ok((
        if w > 0.0 { acc / w } else { f64::NAN },
        if n > 0 { neg as f64 / n as f64 } else { f64::NAN },
    ))
}

fn trained(r: &ResolvedScenario, poses: &super::Poses, p: &GutFeelProtocol) -> Result<(Run, usize), EvalError> {
    let mut run = Run::new(r)?;
    let trials = train_food(&mut run, p.food_trials)?;
    condition_pain(&mut run, poses, p.pain_trials, p.pain_cycles)?;
    run.agent_mut().set_learning_frozen(true);
    run.tutor_mut().set_enabled(false);
    Ok((run, trials.iter().filter(|t| t.success).count()))
}

fn run_seed(config: &Config, seed: u64, p: &GutFeelProtocol) -> Result<SeedResult, EvalError> {
    let r = scenario(config, seed, true)?;
    let poses = poses(&r)?;
    let mut naive = Run::new(&r)?;
    naive.agent_mut().set_learning_frozen(true);
    naive.tutor_mut().set_enabled(false);
    let naive_food = probe(&mut naive, poses.food_sight, 0.0, p.probe_cycles)?;
    let naive_band = probe(&mut naive, poses.band_sight, 0.0, p.probe_cycles)?;
    let mut pain_only = Run::new(&r)?;
    condition_pain(&mut pain_only, &poses, p.pain_trials, p.pain_cycles)?;
    pain_only.agent_mut().set_learning_frozen(true);
    pain_only.tutor_mut().set_enabled(false);
    let pain_only_band = probe(&mut pain_only, poses.band_sight, 0.0, p.probe_cycles)?;
    let pain_only_food = probe(&mut pain_only, poses.food_sight, 0.0, p.probe_cycles)?;
    let mut tight_r = r.clone();
    tight_r.scenario.params.s_match_threshold = 0.9;
    let (mut tight, _) = trained(&tight_r, &poses, p)?;
    let tight_food = probe(&mut tight, poses.food_sight, 0.0, p.probe_cycles)?;
    let tight_band = probe(&mut tight, poses.band_sight, 0.0, p.probe_cycles)?;
    let (mut run, food_successes) = trained(&r, &poses, p)?;
    let (pain_tag, pain_negative_share) = pain_tags(&run)?;
    Ok(SeedResult {
        food: probe(&mut run, poses.food_sight, 0.0, p.probe_cycles)?,
        food_hungry: probe(&mut run, poses.food_sight, p.hungry_level, p.probe_cycles)?,
        band: probe(&mut run, poses.band_sight, 0.0, p.probe_cycles)?,
        neutral: probe(&mut run, poses.neutral, 0.0, p.probe_cycles)?,
        naive_food,
        naive_band,
        pain_only_band,
        pain_only_food,
        tight_food,
        tight_band,
        pain_tag,
        pain_negative_share,
        associations: run.agent().associations().len(),
        food_successes,
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = GutFeelProtocol {
        food_trials: config.pick(8, 4),
        pain_trials: config.pick(6, 4),
        pain_cycles: 40,
        probe_cycles: 30,
        hungry_level: 0.8,
    };
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let col = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let gf_food = col(&|r| r.food.gf_first);
    let gf_hungry = col(&|r| r.food_hungry.gf_first);
    let gf_band = col(&|r| r.band.gf_first);
    let gf_neutral = col(&|r| r.neutral.gf_first);
    let naive_food = col(&|r| r.naive_food.gf_first);
    let naive_band = col(&|r| r.naive_band.gf_first);
    report.metric("GF at first sight of food (drives quiet)", "GF", &gf_food, b);
    report.metric("GF at first sight of food (hungry)", "GF", &gf_hungry, b);
    report.metric("GF at first sight of the pain band", "GF", &gf_band, b);
    report.metric("GF at the neutral pose", "GF", &gf_neutral, b);
    report.metric("GF at first sight of food, naive", "GF", &naive_food, b);
    report.metric("GF at first sight of the pain band, naive", "GF", &naive_band, b);
    report.metric(
        "GF at first sight of the pain band, pain experience only",
        "GF",
        &col(&|r| r.pain_only_band.gf_first),
        b,
    );
    report.metric(
        "GF at first sight of food, pain experience only",
        "GF",
        &col(&|r| r.pain_only_food.gf_first),
        b,
    );
    report.metric(
        "GF at first sight of food, s_match_threshold 0.9",
        "GF",
        &col(&|r| r.tight_food.gf_first),
        b,
    );
    report.metric(
        "GF at first sight of the pain band, s_match_threshold 0.9",
        "GF",
        &col(&|r| r.tight_band.gf_first),
        b,
    );
    report.metric(
        "IF-weighted mean AS_j tag of pain-prime associations",
        "AS_j",
        &col(&|r| r.pain_tag),
        b,
    );
    report.metric(
        "share of pain-prime associations with AS_j < 0",
        "",
        &col(&|r| r.pain_negative_share),
        b,
    );
    report.metric(
        "AS at first sight of the pain band",
        "ES",
        &col(&|r| r.band.stress_first),
        b,
    );
    report.metric(
        "AS at first sight of food (drives quiet)",
        "ES",
        &col(&|r| r.food.stress_first),
        b,
    );
    let und = |m: &str| f64::from(u8::from(m == ThreadingMode::Undirected.name()));
    report.metric(
        "first cycle undirected, food (drives quiet)",
        "",
        &col(&|r| und(&r.food.mode_first)),
        b,
    );
    report.metric(
        "first cycle undirected, food (hungry)",
        "",
        &col(&|r| und(&r.food_hungry.mode_first)),
        b,
    );
    report.metric(
        "first cycle undirected, pain band",
        "",
        &col(&|r| und(&r.band.mode_first)),
        b,
    );
    let learned: Vec<f64> = results
        .iter()
        .filter_map(|(_, r)| r.food_hungry.first_learned.map(|c| c as f64))
        .collect();
    if !learned.is_empty() {
        report.metric(
            "first learned action at food (hungry), cycle from sight",
            "cycles",
            &learned,
            b,
        );
    }
    report.metric("associations after training", "", &col(&|r| r.associations as f64), b);
    report.metric(
        "successful navigation trials",
        "trials",
        &col(&|r| r.food_successes as f64),
        b,
    );
    let pos = as_rate(gf_food.iter().map(|&g| g > 0.0));
    let pci = b.ci(&pos, stats::mean);
    report.criterion(
        "positive gut feel: GF > 0 on the first cycle at the food (drives quiet) in most seeds (rate CI above 0.5)",
        format!("rate {}; mean GF {:.4}", fmt_ci(&pci), mean_or_nan(&gf_food)),
        pci.is_some_and(|i| i.low > 0.5),
    );
    let neg = as_rate(gf_band.iter().map(|&g| g < 0.0));
    let nci = b.ci(&neg, stats::mean);
    report.criterion(
        "aversive gut feel: GF < 0 on the first cycle at the pain band in most seeds (rate CI above 0.5)",
        format!("rate {}; mean GF {:.4}", fmt_ci(&nci), mean_or_nan(&gf_band)),
        nci.is_some_and(|i| i.low > 0.5),
    );
    let diff: Vec<f64> = gf_food.iter().zip(&gf_band).map(|(a, c)| a - c).collect();
    let dci = b.ci(&diff, stats::mean);
    let naive_zero = naive_food.iter().chain(&naive_band).all(|&g| g == 0.0);
    report.criterion(
        "the stimulus's history: first-cycle GF(food) − GF(band) has its CI above 0, and the naive agent's first-cycle GF is 0 at both (every seed)",
        format!(
            "difference {}; naive GF zero in every seed: {naive_zero}",
            fmt_ci(&dci)
        ),
        dci.is_some_and(|i| i.low > 0.0) && naive_zero,
    );
    let ctx: Vec<f64> = gf_food.iter().zip(&gf_hungry).map(|(a, c)| (a - c).abs()).collect();
    let max_ctx = ctx.iter().copied().fold(0.0, f64::max);
    let modes_differ = results
        .iter()
        .filter(|(_, r)| r.food.mode_first != r.food_hungry.mode_first)
        .count();
    report.metric("|GF sated − GF hungry| at first sight of food", "GF", &ctx, b);
    report.criterion(
        "non-contextual: the first-cycle GF at the food is the same hungry as with the drives quiet (|difference| < 0.02 in every seed)",
        format!(
            "max |difference| {max_ctx:.4}; first-cycle threading mode differs in {modes_differ}/{} seeds",
            results.len()
        ),
        max_ctx < 0.02,
    );
    report
        .notes
        .push("learning is frozen during the probes, so that each probe reads the same trained database".into());
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        figures::histogram(
            &out.join("gut_feel_first_cycle.png"),
            &Axes {
                title: "gut feel GF on the first cycle a stimulus is in view".into(),
                x: "GF".into(),
                y: "seeds".into(),
                y_zero: true,
            },
            &[
                ("food (trained)".into(), gf_food.clone()),
                ("pain band (trained)".into(), gf_band.clone()),
                ("neutral (trained)".into(), gf_neutral.clone()),
                (
                    "naive (food and band)".into(),
                    naive_food.iter().chain(&naive_band).copied().collect(),
                ),
            ],
            0.02,
        )?;
        let traces = |f: &dyn Fn(&SeedResult) -> &Probe| -> Vec<Vec<f64>> {
            results.iter().map(|(_, r)| f(r).gf.clone()).collect()
        };
        figures::lines(
            &out.join("gut_feel_probe.png"),
            &Axes {
                title: "GF over the probe (mean, 95% CI); cycle 0 = stimulus comes into view".into(),
                x: "cycle".into(),
                y: "GF".into(),
                y_zero: false,
            },
            &[
                figures::mean_band("food, drives quiet", &traces(&|r| &r.food), b),
                figures::mean_band("food, hungry", &traces(&|r| &r.food_hungry), b),
                figures::mean_band("pain band", &traces(&|r| &r.band), b),
                figures::mean_band("neutral", &traces(&|r| &r.neutral), b),
            ],
        )?;
    }
    Ok(report)
}
