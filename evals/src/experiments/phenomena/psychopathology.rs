//! `psychopathology` — S3 "Psychopathology: Anxiety, Depression and Addiction" and S2
//! "Psychopathology as Parameter Derangement": "psychiatric conditions correspond to specific
//! measurable derangements of architectural parameters". Three deranged arms against a control
//! arm, all on the same seeds and the same protocol:
//!
//! - **control**: the default parameters;
//! - **depression**: κ+ (BSOR+ gain, S0 Eq. 23) reduced from 0.6 to `depression_kappa_plus`
//!   ("anhedonia: SE values are chronically suppressed through reduced BSOR gain κ+";
//!   "learned helplessness: … few high-IF associations linking current sensory states to
//!   effective satiation actions");
//! - **anxiety**: the recall term of Autonomic Stress (S0 Eq. 3/29 second term, the gut-feel
//!   coupling) raised to `anxiety_recall_gain` ("amygdala–hippocampus coupling strength during
//!   memory retrieval") and `anxiety_pain_factor` times the pain experience ("many high-IF
//!   associations involving aversive outcomes"); predicted: "during default-mode threading,
//!   these are repeatedly re-evoked, maintaining ES_AS at a chronically elevated level without
//!   any immediate threat";
//! - **addiction**: an artificially large BSOR effect (κ+ = 1, θ_BSOR = 0, δ_max =
//!   `addiction_delta_max`: any positive prediction error gives full BSOR+), "producing SE
//!   values far exceeding the biological ceiling of ≈ 0.3 and creating associations with IF
//!   values approaching 1.0 after very few exposures … domination of prime drive selection
//!   across all drive contexts". The core's κ+ is one gain for every drive, so the one
//!   satiation source the protocol offers (food) stands for the drug.
//!
//! Protocol per arm and seed: `food_trials` tutor-assisted navigation trials to food
//! ([`crate::navigation`]; the SE of hunger in its satiation regime is recorded), then
//! `pain_trials` placements on the pain band; then a **rest** window of `rest_cycles` at the
//! neutral pose with every appetitive drive held at zero, tutor off (no threat, nothing to
//! do: default-mode threading); then a **free** window of `free_cycles` from the first
//! matched start with thirst at 0.6 and hunger at 0.4 (thirst the larger need), tutor on, no
//! drive held.
//!
//! Criteria (each arm against control, probability of improvement over seeds with its 95%
//! bootstrap CI above 0.5):
//!
//! 1. depression, anhedonia: lower mean SE of hunger in its satiation regime;
//! 2. depression, learned helplessness: fewer high-IF (≥ 0.5) hunger associations;
//! 3. anxiety: higher mean ES_AS in undirected threading in the rest window, with no pain in
//!    the preceding 20 cycles;
//! 4. addiction, SE beyond the ceiling: a higher largest SE of hunger, above 0.3 in most
//!    seeds (rate CI above 0.5);
//! 5. addiction, escalating IF: a higher mean IF of the 20 strongest hunger associations;
//! 6. addiction, domination: a higher share of the free window with hunger the prime drive.

use serde::Serialize;
use xmmm_core::bsor::BsorSign;

use super::{QUIET, condition_pain, drive, is_pain, mean_or_nan, place, poses, quiet, scenario};
use crate::error::EvalError;
use crate::experiments::figures::{self, Axes};
use crate::experiments::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::navigation::{Protocol, navigation_trials_observed};
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;
use crate::stats;

/// Protocol sizes and derangements.
#[derive(Clone, Debug, Serialize)]
pub struct PsychoProtocol {
    /// Tutor-assisted navigation trials to food.
    pub food_trials: usize,
    /// Placements on the pain band (anxiety: times `anxiety_pain_factor`).
    pub pain_trials: usize,
    /// Cycles after each pain placement.
    pub pain_cycles: u64,
    /// Cycles of the rest window.
    pub rest_cycles: u64,
    /// Cycles of the free window.
    pub free_cycles: u64,
    /// κ+ of the depression arm.
    pub depression_kappa_plus: f32,
    /// Recall gain of Autonomic Stress in the anxiety arm.
    pub anxiety_recall_gain: f32,
    /// Pain experience multiplier of the anxiety arm.
    pub anxiety_pain_factor: usize,
    /// δ_max of the addiction arm (κ+ = 1, θ_BSOR = 0).
    pub addiction_delta_max: f32,
}

/// One arm's measurements.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Arm {
    /// Mean SE (BSOR-enhanced D) of hunger over its satiation-regime cycles in training.
    pub hunger_se_mean: f64,
    /// Largest such SE.
    pub hunger_se_max: f64,
    /// Share of those cycles with BSOR+ in force (the enhancement κ+ scales).
    pub bsor_plus_share: f64,
    /// Mean SE of hunger on the cycles with BSOR+ in force.
    pub hunger_se_bsor_plus: f64,
    /// Hunger associations with IF ≥ 0.5 after the pain experience.
    pub hunger_high_if: usize,
    /// Mean IF of the 20 strongest hunger associations.
    pub hunger_top_if: f64,
    /// Mean cycles to reward over the training trials.
    pub trial_cycles: f64,
    /// Mean ES_AS over undirected rest cycles without recent pain.
    pub rest_stress: f64,
    /// Rest cycles counted for `rest_stress`.
    pub rest_counted: u64,
    /// Pain cycles in the rest window.
    pub rest_pain: u64,
    /// Share of the free window with hunger the prime drive.
    pub hunger_prime_share: f64,
    /// Satiation events of hunger in the free window.
    pub free_hunger_events: u64,
    /// IF of the strongest hunger association after each training trial.
    pub top_if_by_trial: Vec<f64>,
}

/// One seed's result.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SeedResult {
    /// Default parameters.
    pub control: Arm,
    /// Reduced κ+.
    pub depression: Arm,
    /// Strong recall coupling, more pain.
    pub anxiety: Arm,
    /// Artificially large BSOR.
    pub addiction: Arm,
}

fn hunger_ifs(run: &Run, hunger: usize) -> Vec<f64> {
    let db = run.agent().associations();
    let v = run.agent().view();
    let mut ifs: Vec<f64> = (0..db.len())
        .map(|i| xmmm_core::AssociationId(i as u32))
        .filter(|&id| usize::from(db.prime_drive(id)) == hunger)
        .map(|id| f64::from(v.impact(id)))
        .collect();
    ifs.sort_by(|a, b| b.total_cmp(a));
    ifs
}

fn arm(r: &ResolvedScenario, p: &PsychoProtocol, pain_trials: usize) -> Result<Arm, EvalError> {
    let ps = poses(r)?;
    let mut run = Run::new(r)?;
    let hunger = drive(&run, "hunger")?;
    let stress = drive(&run, "autonomic_stress")?;
    let mut a = Arm::default();
    let (mut se_sum, mut se_n) = (0.0, 0u64);
    let (mut bp_sum, mut bp_n) = (0.0, 0u64);
    let mut trials = Vec::new();
    for _ in 0..p.food_trials {
        let one = Protocol {
            trials: 1,
            starts: vec![Protocol::default().starts[trials.len() % Protocol::default().starts.len()]],
            ..Protocol::default()
        };
        let t = navigation_trials_observed(&mut run, &one, &mut |v: &CycleView<'_>| {
            let d = f64::from(v.record.drives[hunger].d);
            if d > 0.0 {
                se_sum += d;
                se_n += 1;
                a.hunger_se_max = a.hunger_se_max.max(d);
                if matches!(v.record.bsor.in_force, Some((_, BsorSign::Positive))) {
                    bp_sum += d;
                    bp_n += 1;
                }
            }
            Ok(())
        })?;
        trials.extend(t);
        a.top_if_by_trial
            .push(hunger_ifs(&run, hunger).first().copied().unwrap_or(0.0));
    }
    a.hunger_se_mean = if se_n > 0 { se_sum / se_n as f64 } else { 0.0 };
    a.bsor_plus_share = if se_n > 0 { bp_n as f64 / se_n as f64 } else { f64::NAN };
    a.hunger_se_bsor_plus = if bp_n > 0 { bp_sum / bp_n as f64 } else { f64::NAN };
    a.trial_cycles = mean_or_nan(&trials.iter().map(|t| t.cycles as f64).collect::<Vec<_>>());
    condition_pain(&mut run, &ps, pain_trials, p.pain_cycles)?;
    let ifs = hunger_ifs(&run, hunger);
    a.hunger_high_if = ifs.iter().filter(|&&f| f >= 0.5).count();
    a.hunger_top_if = mean_or_nan(&ifs[..ifs.len().min(20)]);
    // Rest: no threat, nothing to do.
    place(&mut run, ps.neutral);
    quiet(&mut run);
    run.tutor_mut().set_enabled(false);
    let mut since_pain = u64::MAX / 2;
    let mut rest_sum = 0.0;
    for _ in 0..p.rest_cycles {
        run.step(&mut |v: &CycleView<'_>| {
            if is_pain(v) {
                a.rest_pain += 1;
                since_pain = 0;
            } else {
                since_pain += 1;
            }
            if v.record.mode == xmmm_core::linking::ThreadingMode::Undirected && since_pain > 20 {
                rest_sum += f64::from(v.record.drives[stress].es);
                a.rest_counted += 1;
            }
            Ok(())
        })?;
        for d in QUIET {
            run.agent_mut().set_drive_level(d, 0.0);
        }
    }
    a.rest_stress = if a.rest_counted > 0 {
        rest_sum / a.rest_counted as f64
    } else {
        f64::NAN
    };
    // Free: thirst the larger need, nothing held.
    place(&mut run, Protocol::default().starts[0]);
    quiet(&mut run);
    run.agent_mut().set_drive_level("thirst", 0.6);
    run.agent_mut().set_drive_level("hunger", 0.4);
    run.tutor_mut().set_enabled(true);
    let mut hp = 0u64;
    run.run(p.free_cycles, &mut |v: &CycleView<'_>| {
        hp += u64::from(v.record.prime_drive == hunger);
        a.free_hunger_events += u64::from(v.record.drives[hunger].satiation_event);
        Ok(())
    })?;
    a.hunger_prime_share = hp as f64 / p.free_cycles.max(1) as f64;
    Ok(a)
}

fn run_seed(config: &Config, seed: u64, p: &PsychoProtocol) -> Result<SeedResult, EvalError> {
    let control = scenario(config, seed, true)?;
    let mut depression = control.clone();
    depression.scenario.params.kappa_plus = p.depression_kappa_plus;
    let mut anxiety = control.clone();
    anxiety.scenario.params.stress_recall_gain = p.anxiety_recall_gain;
    let mut addiction = control.clone();
    let q = &mut addiction.scenario.params;
    q.kappa_plus = 1.0;
    q.theta_bsor = 0.0;
    q.delta_max = p.addiction_delta_max;
    Ok(SeedResult {
        control: arm(&control, p, p.pain_trials)?,
        depression: arm(&depression, p, p.pain_trials)?,
        anxiety: arm(&anxiety, p, p.pain_trials * p.anxiety_pain_factor)?,
        addiction: arm(&addiction, p, p.pain_trials)?,
    })
}

/// Selects one arm of a seed's result.
type ArmOf = fn(&SeedResult) -> &Arm;
/// One measure of an arm.
type Measure = fn(&Arm) -> f64;

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = PsychoProtocol {
        food_trials: config.pick(8, 4),
        pain_trials: config.pick(6, 4),
        pain_cycles: 40,
        rest_cycles: config.pick(1500, 600),
        free_cycles: config.pick(3000, 1500),
        depression_kappa_plus: 0.1,
        anxiety_recall_gain: 3.0,
        anxiety_pain_factor: 3,
        addiction_delta_max: 0.05,
    };
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let arms: [(&str, ArmOf); 4] = [
        ("control", |r| &r.control),
        ("depression", |r| &r.depression),
        ("anxiety", |r| &r.anxiety),
        ("addiction", |r| &r.addiction),
    ];
    let col = |arm: ArmOf, f: Measure| -> Vec<f64> { results.iter().map(|(_, r)| f(arm(r))).collect() };
    let measures: [(&str, &str, Measure); 11] = [
        ("mean SE of hunger in its satiation regime", "SE", |a| a.hunger_se_mean),
        ("share of hunger's satiation regime with BSOR+ in force", "", |a| {
            a.bsor_plus_share
        }),
        ("mean SE of hunger while BSOR+ is in force", "SE", |a| {
            a.hunger_se_bsor_plus
        }),
        ("largest SE of hunger", "SE", |a| a.hunger_se_max),
        ("hunger associations with IF ≥ 0.5", "", |a| a.hunger_high_if as f64),
        ("mean IF of the 20 strongest hunger associations", "IF", |a| {
            a.hunger_top_if
        }),
        ("mean cycles to reward in training", "cycles", |a| a.trial_cycles),
        ("mean AS in undirected rest, no recent pain", "ES", |a| a.rest_stress),
        ("pain cycles in the rest window", "cycles", |a| a.rest_pain as f64),
        ("hunger prime-drive share, free window", "", |a| a.hunger_prime_share),
        ("hunger satiation events, free window", "events", |a| {
            a.free_hunger_events as f64
        }),
    ];
    for (m, unit, f) in measures {
        for (name, a) in arms {
            report.metric(&format!("{m}, {name}"), unit, &col(a, f), b);
        }
    }
    let ctl = |f: fn(&Arm) -> f64| col(arms[0].1, f);
    let poi = |x: &[f64], y: &[f64]| b.two_sample_ci(x, y, stats::probability_of_improvement);
    let crit = |report: &mut Report, text: &str, better: &[f64], worse: &[f64], extra: Option<(bool, String)>| {
        let pci = poi(better, worse);
        let (ok, more) = extra.unwrap_or((true, String::new()));
        report.criterion(
            text,
            format!(
                "P {}; means {:.4} vs {:.4}{more}",
                fmt_ci(&pci),
                mean_or_nan(better),
                mean_or_nan(worse)
            ),
            pci.is_some_and(|i| i.low > 0.5) && ok,
        );
    };
    let dep = |f: fn(&Arm) -> f64| col(arms[1].1, f);
    let anx = |f: fn(&Arm) -> f64| col(arms[2].1, f);
    let add = |f: fn(&Arm) -> f64| col(arms[3].1, f);
    crit(
        &mut report,
        "depression, anhedonia: lower mean SE of hunger in its satiation regime than control (P(control > depression) CI above 0.5)",
        &ctl(|a| a.hunger_se_mean),
        &dep(|a| a.hunger_se_mean),
        None,
    );
    crit(
        &mut report,
        "depression, learned helplessness: fewer high-IF (≥ 0.5) hunger associations than control (P(control > depression) CI above 0.5)",
        &ctl(|a| a.hunger_high_if as f64),
        &dep(|a| a.hunger_high_if as f64),
        None,
    );
    let finite = |v: Vec<f64>| -> Vec<f64> { v.into_iter().filter(|x| x.is_finite()).collect() };
    crit(
        &mut report,
        "anxiety: higher mean ES_AS in undirected threading at rest with no threat than control (P(anxiety > control) CI above 0.5)",
        &finite(anx(|a| a.rest_stress)),
        &finite(ctl(|a| a.rest_stress)),
        None,
    );
    let above = super::as_rate(add(|a| a.hunger_se_max).into_iter().map(|v| v > 0.3));
    let aci = b.ci(&above, stats::mean);
    crit(
        &mut report,
        "addiction, SE beyond the ceiling: a higher largest SE of hunger than control (P CI above 0.5), above 0.3 in most seeds (rate CI above 0.5)",
        &add(|a| a.hunger_se_max),
        &ctl(|a| a.hunger_se_max),
        Some((
            aci.is_some_and(|i| i.low > 0.5),
            format!("; rate above 0.3 {}", fmt_ci(&aci)),
        )),
    );
    crit(
        &mut report,
        "addiction, escalating IF: a higher mean IF of the 20 strongest hunger associations than control (P(addiction > control) CI above 0.5)",
        &add(|a| a.hunger_top_if),
        &ctl(|a| a.hunger_top_if),
        None,
    );
    crit(
        &mut report,
        "addiction, domination: a higher share of the free window with hunger prime than control (P(addiction > control) CI above 0.5)",
        &add(|a| a.hunger_prime_share),
        &ctl(|a| a.hunger_prime_share),
        None,
    );
    let spec = poi(&anx(|a| a.hunger_prime_share), &ctl(|a| a.hunger_prime_share));
    report.notes.push(format!(
        "specificity of the domination signature: the anxiety arm (no BSOR change) against control, P(anxiety > control) of the hunger prime-drive share {}",
        fmt_ci(&spec)
    ));
    report.notes.push(
        "κ+ is one gain for every drive in the core; a per-source BSOR gain (a drug) would need a new parameter, so food stands for the addictive source".into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let series: Vec<figures::Series> = arms
            .iter()
            .map(|(name, a)| {
                let per: Vec<Vec<f64>> = results.iter().map(|(_, r)| a(r).top_if_by_trial.clone()).collect();
                figures::mean_band(name, &per, b)
            })
            .collect();
        figures::lines(
            &out.join("psychopathology_if.png"),
            &Axes {
                title: "IF of the strongest hunger association after each training trial (mean, 95% CI)".into(),
                x: "trial".into(),
                y: "IF".into(),
                y_zero: true,
            },
            &series,
        )?;
        figures::histogram(
            &out.join("psychopathology_rest_stress.png"),
            &Axes {
                title: "mean ES_AS in undirected rest with no threat, per seed".into(),
                x: "ES of autonomic stress".into(),
                y: "seeds".into(),
                y_zero: true,
            },
            &arms
                .iter()
                .map(|(name, a)| (name.to_string(), finite(col(*a, |x| x.rest_stress))))
                .collect::<Vec<_>>(),
            0.01,
        )?;
    }
    Ok(report)
}
