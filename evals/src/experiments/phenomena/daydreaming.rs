//! `daydreaming` — undirected threading after satiation: S0 Eq. 27 and 35 (mode (1),
//! Focus < θ_act: "all drives below threshold; Association Database traversal uses OR-gated,
//! drive-agnostic partial similarity; the ECB is populated by recalled rather than incoming
//! associations; corresponds to mind-wandering"), with the returned associations "sampled from
//! a probability distribution weighted by IF values, rather than selecting the maximum-IF
//! entry"; S1 §5.4 step 4 ("Post-satiation: all drives below θ_act; Troopy enters undirected
//! threading (exploratory play / daydreaming)"); S3 sleep dreaming ("formally identical to
//! waking daydreaming").
//!
//! Protocol, per seed: an agent is trained on `food_trials` tutor-assisted navigation trials
//! to food ([`crate::navigation`]). Then one free **meal**: the robot at the first matched
//! start, hunger at 0.8, tutor on, learning on; the other appetitive and allostatic drives are
//! held at zero every cycle (the experimenter's manipulation, so that hunger alone governs the
//! mode). The **deprivation** phase runs from the start to hunger's satiation event (at most
//! `limit` cycles), the **post-satiation** phase the `post_window` cycles after it (hunger
//! then rises again at its own rate). A **daydream episode** is a run of at least `min_episode`
//! consecutive cycles in undirected threading with a recalled association in the ECB.
//!
//! Criteria (over seeds, 95% bootstrap CIs):
//!
//! 1. after satiation the agent daydreams: an episode begins within the post-satiation
//!    window in most seeds (rate CI above 0.5);
//! 2. daydreaming belongs to satiation, not deprivation: the share of cycles in undirected
//!    recall is higher after satiation than during deprivation (paired difference CI above 0);
//! 3. the recall is IF-weighted: the mean IF of the associations recalled in undirected
//!    threading exceeds the mean IF of the associations eligible for recall (IF ≥ the
//!    retrieval floor) at the end of the meal (paired difference CI above 0);
//! 4. it wanders: an episode visits more than one association (mean distinct associations per
//!    episode, CI above 1).

use std::collections::HashSet;

use serde::Serialize;

use super::{QUIET, as_rate, drive, mean_or_nan, place, quiet, scenario, train_food, undirected_recall};
use crate::error::EvalError;
use crate::experiments::figures::{self, Axes};
use crate::experiments::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::navigation::Protocol;
use crate::run::{CycleView, Run};
use crate::stats;

/// Protocol sizes.
#[derive(Clone, Debug, Serialize)]
pub struct DaydreamProtocol {
    /// Tutor-assisted navigation trials before the meal.
    pub food_trials: usize,
    /// Cycles allowed to reach hunger's satiation event.
    pub limit: u64,
    /// Cycles after the satiation event.
    pub post_window: u64,
    /// Consecutive undirected-recall cycles that make an episode.
    pub min_episode: u64,
    /// Hunger CV at the start of the meal.
    pub hunger: f32,
    /// Cycles before the satiation event shown in the timeline plot.
    pub plot_before: u64,
}

/// One phase's counts.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Phase {
    /// Cycles in the phase.
    pub cycles: u64,
    /// Cycles in undirected threading.
    pub undirected: u64,
    /// Cycles in undirected threading with a recalled association in the ECB.
    pub undirected_recall: u64,
    /// Episode lengths (cycles).
    pub episodes: Vec<u64>,
    /// Distinct associations recalled per episode.
    pub distinct: Vec<u64>,
    /// First cycle of the first episode, from the phase's start.
    pub first_episode: Option<u64>,
}

/// One seed's result.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SeedResult {
    /// Whether hunger's satiation event came within the limit.
    pub satiated: bool,
    /// Cycle of the satiation event from the meal's start.
    pub satiation_cycle: u64,
    /// The deprivation phase.
    pub deprivation: Phase,
    /// The post-satiation phase.
    pub post: Phase,
    /// Mean IF of the associations recalled in undirected threading (at recall).
    pub recalled_if: f64,
    /// Mean IF of the eligible associations (IF ≥ floor) at the end.
    pub eligible_if: f64,
    /// Prime drives of the recalled associations (distinct count).
    pub recalled_prime_drives: usize,
    /// Post-satiation cycles not in undirected threading, by prime drive.
    pub post_directed_by_prime: std::collections::BTreeMap<String, u64>,
    /// Mean Focus over the post-satiation phase.
    pub post_focus: f64,
    /// Per cycle of the meal: 1 in undirected recall, else 0 (from `plot_before` cycles
    /// before satiation to the end of the window).
    pub timeline: Vec<f64>,
}

struct Tracker {
    run_len: u64,
    ids: HashSet<u32>,
    start: u64,
}

impl Phase {
    fn close(&mut self, t: &mut Tracker, min: u64) {
        if t.run_len >= min {
            self.episodes.push(t.run_len);
            self.distinct.push(t.ids.len() as u64);
            self.first_episode.get_or_insert(t.start);
        }
        t.run_len = 0;
        t.ids.clear();
    }
}

fn run_seed(config: &Config, seed: u64, p: &DaydreamProtocol) -> Result<SeedResult, EvalError> {
    let r = scenario(config, seed, true)?;
    let floor = f64::from(r.scenario.params.if_retrieval_floor);
    let mut run = Run::new(&r)?;
    train_food(&mut run, p.food_trials)?;
    let hunger = drive(&run, "hunger")?;
    place(&mut run, Protocol::default().starts[0]);
    quiet(&mut run);
    run.agent_mut().set_drive_level("hunger", p.hunger);
    run.tutor_mut().set_enabled(true);
    let mut res = SeedResult::default();
    let mut sat: Option<u64> = None;
    let mut k = 0u64;
    let mut t = Tracker {
        run_len: 0,
        ids: HashSet::new(),
        start: 0,
    };
    let mut flags = Vec::new();
    let (mut if_sum, mut if_n) = (0.0, 0u64);
    let mut pds = HashSet::new();
    loop {
        let in_post = sat.is_some();
        if (!in_post && k >= p.limit) || sat.is_some_and(|s| k >= s + p.post_window) {
            break;
        }
        let mut recalled = None;
        let mut undirected = false;
        let mut event = false;
        let mut pd_name = String::new();
        let mut focus = 0.0;
        run.step(&mut |v: &CycleView<'_>| {
            pd_name.clone_from(&v.agent.drive_names()[v.record.prime_drive]);
            focus = f64::from(v.record.focus);
            recalled = undirected_recall(v);
            undirected = v.record.mode == xmmm_core::linking::ThreadingMode::Undirected;
            event = v.record.drives[hunger].satiation_event || v.record.rbp.is_some_and(|e| e.drive == hunger);
            if let Some(id) = recalled {
                if_sum += f64::from(v.agent.view().impact(id));
                if_n += 1;
                pds.insert(v.agent.associations().prime_drive(id));
            }
            Ok(())
        })?;
        for d in QUIET.iter().filter(|d| **d != "hunger") {
            run.agent_mut().set_drive_level(d, 0.0);
        }
        if !in_post && event {
            // The satiation cycle opens the post-satiation phase.
            sat = Some(k);
            res.deprivation.close(&mut t, p.min_episode);
        }
        let start = sat.unwrap_or(0);
        let phase = if sat.is_some() {
            &mut res.post
        } else {
            &mut res.deprivation
        };
        phase.cycles += 1;
        phase.undirected += u64::from(undirected);
        if sat.is_some() {
            res.post_focus += focus;
            if !undirected {
                *res.post_directed_by_prime.entry(pd_name).or_default() += 1;
            }
        }
        flags.push(f64::from(u8::from(recalled.is_some())));
        match recalled {
            Some(id) => {
                if t.run_len == 0 {
                    t.start = k - start;
                }
                t.run_len += 1;
                t.ids.insert(id.0);
                phase.undirected_recall += 1;
            }
            None => phase.close(&mut t, p.min_episode),
        }
        k += 1;
    }
    let phase = if sat.is_some() {
        &mut res.post
    } else {
        &mut res.deprivation
    };
    phase.close(&mut t, p.min_episode);
    res.satiated = sat.is_some();
    res.post_focus /= res.post.cycles.max(1) as f64;
    res.satiation_cycle = sat.unwrap_or(k);
    res.recalled_if = if if_n > 0 { if_sum / if_n as f64 } else { f64::NAN };
    res.recalled_prime_drives = pds.len();
    let v = run.agent().view();
    let eligible: Vec<f64> = (0..run.agent().associations().len())
        .map(|i| f64::from(v.impact(xmmm_core::AssociationId(i as u32))))
        .filter(|&f| f >= floor)
        .collect();
    res.eligible_if = mean_or_nan(&eligible);
    if let Some(s) = sat {
        let from = s.saturating_sub(p.plot_before) as usize;
        res.timeline = flags[from..].to_vec();
        // Align: pad when the satiation came earlier than `plot_before`.
        let pad = (p.plot_before as usize).saturating_sub(s as usize);
        res.timeline.splice(0..0, std::iter::repeat_n(f64::NAN, pad));
    }
    Ok(res)
}

fn share(p: &Phase, f: impl Fn(&Phase) -> u64) -> f64 {
    if p.cycles == 0 {
        f64::NAN
    } else {
        f(p) as f64 / p.cycles as f64
    }
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = DaydreamProtocol {
        food_trials: config.pick(8, 4),
        limit: 1500,
        post_window: config.pick(600, 400),
        min_episode: 10,
        hunger: 0.8,
        plot_before: 200,
    };
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let col = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let sated: Vec<&SeedResult> = results.iter().map(|(_, r)| r).filter(|r| r.satiated).collect();
    let scol = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { sated.iter().map(|r| f(r)).collect() };
    report.metric(
        "hunger satiated within the limit",
        "",
        &as_rate(results.iter().map(|(_, r)| r.satiated)),
        b,
    );
    report.metric("cycles to satiation", "cycles", &scol(&|r| r.satiation_cycle as f64), b);
    let dep = scol(&|r| share(&r.deprivation, |p| p.undirected_recall));
    let post = scol(&|r| share(&r.post, |p| p.undirected_recall));
    report.metric("undirected-recall share, deprivation", "", &dep, b);
    report.metric("undirected-recall share, post-satiation", "", &post, b);
    report.metric(
        "undirected share, deprivation",
        "",
        &scol(&|r| share(&r.deprivation, |p| p.undirected)),
        b,
    );
    report.metric(
        "undirected share, post-satiation",
        "",
        &scol(&|r| share(&r.post, |p| p.undirected)),
        b,
    );
    report.metric(
        "daydream episodes, deprivation",
        "episodes",
        &scol(&|r| r.deprivation.episodes.len() as f64),
        b,
    );
    report.metric(
        "daydream episodes, post-satiation",
        "episodes",
        &scol(&|r| r.post.episodes.len() as f64),
        b,
    );
    let lens: Vec<f64> = sated
        .iter()
        .filter(|r| !r.post.episodes.is_empty())
        .map(|r| mean_or_nan(&r.post.episodes.iter().map(|&e| e as f64).collect::<Vec<_>>()))
        .collect();
    if !lens.is_empty() {
        report.metric("mean episode length, post-satiation", "cycles", &lens, b);
    }
    let first: Vec<f64> = sated
        .iter()
        .filter_map(|r| r.post.first_episode.map(|c| c as f64))
        .collect();
    if !first.is_empty() {
        report.metric("first episode after satiation", "cycles", &first, b);
    }
    let rif = col(&|r| r.recalled_if);
    let eif = col(&|r| r.eligible_if);
    report.metric("mean IF of recalled associations (undirected)", "IF", &rif, b);
    report.metric("mean IF of eligible associations (IF ≥ floor)", "IF", &eif, b);
    report.metric(
        "prime drives among recalled associations",
        "drives",
        &col(&|r| r.recalled_prime_drives as f64),
        b,
    );
    let began = as_rate(results.iter().map(|(_, r)| r.satiated && !r.post.episodes.is_empty()));
    let bci = b.ci(&began, stats::mean);
    report.criterion(
        format!(
            "after satiation the agent daydreams: an episode (≥ {} cycles of undirected threading with a recalled ECB) begins within {} cycles of hunger's satiation event in most seeds (rate CI above 0.5)",
            p.min_episode, p.post_window
        ),
        format!("rate {}; satiated in {}/{} seeds", fmt_ci(&bci), sated.len(), results.len()),
        bci.is_some_and(|i| i.low > 0.5),
    );
    let diff: Vec<f64> = post.iter().zip(&dep).map(|(a, d)| a - d).collect();
    let dci = b.ci(&diff, stats::mean);
    report.criterion(
        "daydreaming belongs to satiation: the undirected-recall share is higher after satiation than during deprivation (paired difference CI above 0)",
        format!(
            "difference {}; shares {:.3} after vs {:.3} during deprivation",
            fmt_ci(&dci),
            mean_or_nan(&post),
            mean_or_nan(&dep)
        ),
        dci.is_some_and(|i| i.low > 0.0),
    );
    let idiff: Vec<f64> = rif
        .iter()
        .zip(&eif)
        .map(|(a, e)| a - e)
        .filter(|v| v.is_finite())
        .collect();
    let ici = b.ci(&idiff, stats::mean);
    report.criterion(
        "the recall is IF-weighted: the mean IF of associations recalled in undirected threading exceeds the mean IF of those eligible (paired difference CI above 0)",
        format!(
            "difference {} over {} seeds with recall; {:.3} recalled vs {:.3} eligible",
            fmt_ci(&ici),
            idiff.len(),
            mean_or_nan(&rif.iter().copied().filter(|v| v.is_finite()).collect::<Vec<_>>()),
            mean_or_nan(&eif)
        ),
        ici.is_some_and(|i| i.low > 0.0),
    );
    let distinct: Vec<f64> = sated
        .iter()
        .filter(|r| !r.post.distinct.is_empty())
        .map(|r| mean_or_nan(&r.post.distinct.iter().map(|&e| e as f64).collect::<Vec<_>>()))
        .collect();
    let wci = b.ci(&distinct, stats::mean);
    if !distinct.is_empty() {
        report.metric("distinct associations per episode", "", &distinct, b);
    }
    report.criterion(
        "it wanders: a daydream episode visits more than one association (mean distinct associations per episode, CI above 1)",
        format!("distinct per episode {} over {} seeds with episodes", fmt_ci(&wci), distinct.len()),
        wci.is_some_and(|i| i.low > 1.0),
    );
    report.notes.push(
        "every drive but hunger is held at zero during the meal, so that hunger alone decides the threading mode"
            .into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let bin = 20usize;
        let binned: Vec<Vec<f64>> = sated
            .iter()
            .map(|r| {
                r.timeline
                    .chunks(bin)
                    .map(|c| {
                        let v: Vec<f64> = c.iter().copied().filter(|x| x.is_finite()).collect();
                        mean_or_nan(&v)
                    })
                    .collect()
            })
            .collect();
        // Bins before an early satiation are NaN for that seed: each bin's mean and CI is over
        // the seeds that have it.
        let mut s = figures::Series {
            name: "undirected threading with a recalled ECB".into(),
            ..Default::default()
        };
        let len = binned.iter().map(Vec::len).max().unwrap_or(0);
        for k in 0..len {
            let col: Vec<f64> = binned
                .iter()
                .filter_map(|v| v.get(k).copied())
                .filter(|x| x.is_finite())
                .collect();
            if let Some(ci) = b.ci(&col, stats::mean) {
                let x = k as f64 * bin as f64 - p.plot_before as f64;
                s.points.push((x, ci.estimate));
                s.band.push((x, ci.low, ci.high));
            }
        }
        figures::lines(
            &out.join("daydreaming_timeline.png"),
            &Axes {
                title: format!(
                    "share of cycles in undirected recall ({bin}-cycle bins, mean, 95% CI); 0 = hunger satiation"
                ),
                x: "cycles from the satiation event".into(),
                y: "share".into(),
                y_zero: true,
            },
            &[s],
        )?;
    }
    Ok(report)
}
