//! `problem-solving` — S1 §5.2: trained to obtain food from one button of four, the agent
//! meets a changed rewarding button without cues; rising hunger crosses θ_act, directed
//! threading tries stored candidates, and it finds the new button.
//!
//! Layout: the default Troopy arena without its food source, so that the button panel is the
//! only food (red rewarding during training). Per seed:
//!
//! 1. **training**: `train_trials` tutor-assisted hunger trials with the controlled protocol of
//!    [`crate::navigation`] (fasted starts at the three matched poses);
//! 2. **switch**: the rewarding button becomes blue, with no cue;
//! 3. **search**: one fasted trial from the first start pose with the tutor off, until hunger's
//!    satiation event or `search_cycles`; recorded: cycles to reward (the search cycles), the
//!    buttons pressed in order, the cycles in directed threading (modes 2–3) and the distinct
//!    learned associations executed;
//! 4. **naive control**: the same search trial by a fresh agent (empty database) of the same
//!    seed, in the same switched layout.
//!
//! Criteria: the trained agent finds the new button within the limit in most seeds (the
//! success rate's 95% CI lies above 0.5); it tries stored candidates (the mean number of
//! distinct learned associations executed during search has its CI above 1); and it finds
//! the button faster than the naive agent (probability that the naive agent needs more
//! search cycles, 95% CI above 0.5; failures count as the limit).

use serde::Serialize;
use xmmm_core::linking::ThreadingMode;
use xmmm_core::motion::ActionSource;
use xmmm_sim::{Colour, WorldEvent};

use super::figures::{self, Axes};
use super::{Config, ExperimentInfo, Report, over_seeds};
use crate::error::EvalError;
use crate::navigation::{Protocol, navigation_trials, navigation_trials_observed};
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;
use crate::stats;

/// One search trial's record.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Search {
    /// Whether hunger was satiated within the limit.
    pub success: bool,
    /// Cycles to the satiation event (the limit on failure).
    pub cycles: u64,
    /// Button presses in order (colour names).
    pub presses: Vec<String>,
    /// Cycles in directed threading (partially directed or directed).
    pub directed_cycles: u64,
    /// Distinct learned associations whose action was executed.
    pub candidates_tried: usize,
    /// Cycles acted by learned associations.
    pub learned_cycles: u64,
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// Training trials' time-to-reward (cycles) and success.
    pub training: Vec<(u64, bool)>,
    /// The trained agent's search.
    pub trained: Search,
    /// The naive agent's search.
    pub naive: Search,
}

pub(super) fn layout_without_food(config: &Config, seed: u64) -> Result<ResolvedScenario, EvalError> {
    let mut r = config.scenario(seed)?.resolve("default")?;
    r.layout.objects.retain(|o| !o.kind.is_food());
    r.layout.buttons.rewarding = Some(Colour::Red);
    r.layout.name = "troopy_default_without_food".into();
    r.layout.validate().map_err(|source| EvalError::Sim {
        context: "problem-solving layout".into(),
        source,
    })?;
    Ok(r)
}

pub(super) fn search(run: &mut Run, start: (f32, f32, f32), limit: u64) -> Result<Search, EvalError> {
    let protocol = Protocol {
        trials: 1,
        starts: vec![start],
        timeout_cycles: limit,
        tutor_delay_cycles: limit + 1,
        meal_cycles: 0,
        ..Protocol::default()
    };
    let hunger = run
        .agent()
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("no hunger drive".into()))?;
    let mut s = Search::default();
    let mut tried = std::collections::BTreeSet::new();
    let mut done = false;
    let trials = navigation_trials_observed(run, &protocol, &mut |v: &CycleView<'_>| {
        if done {
            return Ok(());
        }
        for e in &v.step.info.events {
            if let WorldEvent::PressedButton { colour, .. } = e {
                s.presses.push(format!("{colour:?}").to_lowercase());
            }
        }
        if matches!(
            v.record.mode,
            ThreadingMode::Directed | ThreadingMode::PartiallyDirected
        ) {
            s.directed_cycles += 1;
        }
        if let ActionSource::Learned { association, .. } = v.record.source {
            tried.insert(association.index());
            s.learned_cycles += 1;
        }
        if v.record.drives[hunger].satiation_event {
            done = true;
        }
        Ok(())
    })?;
    let t = trials
        .first()
        .copied()
        .ok_or_else(|| EvalError::Protocol("no search trial ran".into()))?;
    s.success = t.success;
    s.cycles = t.cycles;
    s.candidates_tried = tried.len();
    s.presses.dedup();
    Ok(s)
}

fn run_seed(config: &Config, seed: u64, train_trials: usize, limit: u64) -> Result<SeedResult, EvalError> {
    let r = layout_without_food(config, seed)?;
    let start = Protocol::default().starts[0];
    let mut run = Run::new(&r)?;
    let training = navigation_trials(
        &mut run,
        &Protocol {
            trials: train_trials,
            ..Protocol::default()
        },
    )?
    .iter()
    .map(|t| (t.cycles, t.success))
    .collect();
    let switch = |run: &mut Run| -> Result<(), EvalError> {
        run.world_mut()
            .set_rewarding_button(Some(Colour::Blue))
            .map_err(|source| EvalError::Sim {
                context: "switching the rewarding button".into(),
                source,
            })
    };
    switch(&mut run)?;
    let trained = search(&mut run, start, limit)?;
    let mut naive_run = Run::new(&r)?;
    switch(&mut naive_run)?;
    let naive = search(&mut naive_run, start, limit)?;
    Ok(SeedResult {
        training,
        trained,
        naive,
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let train_trials = config.pick(12, 6);
    let limit: u64 = config.pick(3000, 1500);
    let results = over_seeds(config, |s| run_seed(config, s, train_trials, limit))?;
    let protocol = serde_json::json!({
        "layout": "troopy_default without the food source",
        "training": {"trials": train_trials, "rewarding": "red", "protocol": Protocol::default()},
        "switch_to": "blue", "search_limit_cycles": limit, "tutor_during_search": false,
    });
    let mut report = Report::new(info, config, protocol);
    let b = &config.bootstrap;
    let train_success: Vec<f64> = results
        .iter()
        .map(|(_, r)| r.training.iter().filter(|t| t.1).count() as f64 / r.training.len().max(1) as f64)
        .collect();
    report.metric("training success rate", "", &train_success, b);
    let ok = |s: &Search| if s.success { 1.0 } else { 0.0 };
    let ts: Vec<f64> = results.iter().map(|(_, r)| ok(&r.trained)).collect();
    let ns: Vec<f64> = results.iter().map(|(_, r)| ok(&r.naive)).collect();
    let tc: Vec<f64> = results.iter().map(|(_, r)| r.trained.cycles as f64).collect();
    let nc: Vec<f64> = results.iter().map(|(_, r)| r.naive.cycles as f64).collect();
    let tried: Vec<f64> = results.iter().map(|(_, r)| r.trained.candidates_tried as f64).collect();
    let dshare: Vec<f64> = results
        .iter()
        .map(|(_, r)| r.trained.directed_cycles as f64 / r.trained.cycles.max(1) as f64)
        .collect();
    let first_red: Vec<f64> = results
        .iter()
        .map(|(_, r)| f64::from(u8::from(r.trained.presses.first().is_some_and(|c| c == "red"))))
        .collect();
    report.metric("trained search success", "", &ts, b);
    report.metric("naive search success", "", &ns, b);
    report.metric("trained search cycles", "cycles", &tc, b);
    report.metric("naive search cycles", "cycles", &nc, b);
    let success_cycles: Vec<f64> = results
        .iter()
        .filter(|(_, r)| r.trained.success)
        .map(|(_, r)| r.trained.cycles as f64)
        .collect();
    // Defined over the seeds that succeeded, so absent when none did (as daydreaming's
    // episode length is).
    if !success_cycles.is_empty() {
        report.metric("trained search cycles, successful seeds", "cycles", &success_cycles, b);
    }
    report.metric("trained distinct learned candidates executed", "", &tried, b);
    report.metric("trained share of search cycles in directed threading", "", &dshare, b);
    report.metric("trained first press is the old (red) button", "", &first_red, b);
    let sci = b.ci(&ts, stats::mean);
    report.criterion(
        "the trained agent finds the new button: the 95% CI of its success rate lies above 0.5",
        format!(
            "success {}",
            sci.map_or("undefined".into(), |i| format!(
                "{:.2} [{:.2}, {:.2}]",
                i.estimate, i.low, i.high
            ))
        ),
        sci.is_some_and(|i| i.low > 0.5),
    );
    let tci = b.ci(&tried, stats::mean);
    report.criterion(
        "directed threading tries stored candidates: the 95% CI of the mean number of distinct learned associations executed during search lies above 1",
        format!(
            "candidates {}",
            tci.map_or("undefined".into(), |i| format!("{:.2} [{:.2}, {:.2}]", i.estimate, i.low, i.high))
        ),
        tci.is_some_and(|i| i.low > 1.0),
    );
    let poi = b.two_sample_ci(&nc, &tc, stats::probability_of_improvement);
    report.criterion(
        "faster than a naive agent: P(naive search cycles > trained search cycles) has its 95% CI above 0.5",
        format!(
            "P {}; median search cycles trained {:.0}, naive {:.0}",
            poi.map_or("undefined".into(), |i| format!(
                "{:.2} [{:.2}, {:.2}]",
                i.estimate, i.low, i.high
            )),
            stats::median(&tc).unwrap_or(f64::NAN),
            stats::median(&nc).unwrap_or(f64::NAN)
        ),
        poi.is_some_and(|i| i.low > 0.5),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        figures::histogram(
            &out.join("search_cycles.png"),
            &Axes {
                title: format!("search cycles to the new button (limit {limit} = not found)"),
                x: "cycles (100 ms)".into(),
                y: "seeds".into(),
                y_zero: true,
            },
            &[("trained".into(), tc.clone()), ("naive".into(), nc.clone())],
            (limit as f64 / 15.0).max(1.0),
        )?;
    }
    Ok(report)
}
