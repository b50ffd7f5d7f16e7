//! `navigation` — S1 §5.1 (Fig. 2–3) and the controlled study of S1 §6.1.
//!
//! Two arms per seed, each from an empty Association Database in the default scenario:
//!
//! - **matched** (S1 §6.1): the controlled protocol of [`crate::navigation`] — each trial
//!   starts fasted (hunger 0.8) at one of three fixed poses used in turn, the tutor may guide
//!   after `tutor_delay_cycles`, and the trial ends at hunger's satiation event or the time
//!   limit. While it runs, every newly stored association's pose is recorded, so that the
//!   Impact Factor of hunger-tagged anchor states can be mapped over the arena at the end.
//! - **free** (S1 §5.1): the default scenario run continuously; a trial is a hunger pursuit
//!   (from the first directed cycle with hunger prime to its satiation event, [`Metrics`]).
//!
//! Per seed: the OLS slope against trial index of time-to-reward, path length and tutor
//! time, and Spearman's ρ between an association's distance from food (where it was stored)
//! and its IF. Criteria: each matched-arm slope's 95% bootstrap CI (over seeds, of the mean
//! per-seed slope) lies below zero; likewise the free arm's time-to-reward and tutor-time
//! slopes; ρ's CI lies below zero (IF rises toward the reward).

use serde::Serialize;
use xmmm_core::AssociationId;

use super::figures::{self, Axes, Series};
use super::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::error::EvalError;
use crate::metrics::Metrics;
use crate::navigation::{NavTrial, Protocol, navigation_trials_observed};
use crate::run::{CycleView, Run};
use crate::stats;

/// The protocol of both arms.
#[derive(Clone, Debug, Serialize)]
pub struct NavigationProtocol {
    /// The matched-start arm.
    pub matched: Protocol,
    /// Cycles of the free-running arm.
    pub free_cycles: u64,
}

impl NavigationProtocol {
    /// The protocol at the configuration's size.
    pub fn for_config(config: &Config) -> Self {
        let matched = Protocol {
            trials: config.pick(15, 9),
            ..Protocol::default()
        };
        Self {
            matched,
            free_cycles: config.pick(36_000, 9_000),
        }
    }
}

/// One association stored during the matched arm: where, and its IF at the end.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StoredPoint {
    /// x (m).
    pub x: f32,
    /// y (m).
    pub y: f32,
    /// Distance from the food source's centre (m).
    pub distance: f32,
    /// IF at the end of the arm.
    pub impact: f32,
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// Matched-arm trials.
    pub matched: Vec<NavTrial>,
    /// Free-arm trials: (time-to-reward s, path m, tutor s).
    pub free: Vec<(f64, f64, f64)>,
    /// Hunger-tagged associations stored during the matched arm.
    pub stored: Vec<StoredPoint>,
    /// Spearman ρ(distance, IF) over `stored`.
    pub rho: Option<f64>,
}

fn scenario(config: &Config, seed: u64) -> Result<crate::scenario::ResolvedScenario, EvalError> {
    config.scenario(seed)?.resolve("default")
}

fn run_seed(config: &Config, seed: u64, p: &NavigationProtocol) -> Result<SeedResult, EvalError> {
    let r = scenario(config, seed)?;
    let food = r
        .layout
        .objects
        .iter()
        .find(|o| o.kind.is_food())
        .map(|o| (o.x, o.y))
        .ok_or_else(|| EvalError::Protocol("the default layout has no food source".into()))?;
    // Matched arm.
    let mut run = Run::new(&r)?;
    let hunger = run
        .agent()
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("no hunger drive".into()))?;
    let mut poses: Vec<Option<(f32, f32)>> = Vec::new();
    let matched = navigation_trials_observed(&mut run, &p.matched, &mut |v: &CycleView<'_>| {
        if v.record.stored_new {
            let i = v.record.stored.index();
            if poses.len() <= i {
                poses.resize(i + 1, None);
            }
            let pose = v.step.info.pose;
            poses[i] = Some((pose.x, pose.y));
        }
        Ok(())
    })?;
    let agent = run.agent();
    let view = agent.view();
    let db = agent.associations();
    let stored: Vec<StoredPoint> = poses
        .iter()
        .enumerate()
        .filter_map(|(i, p)| p.map(|p| (AssociationId(i as u32), p)))
        .filter(|(id, _)| usize::from(db.prime_drive(*id)) == hunger && db.is_modifiable(*id))
        .map(|(id, (x, y))| StoredPoint {
            x,
            y,
            distance: ((x - food.0).powi(2) + (y - food.1).powi(2)).sqrt(),
            impact: view.impact(id),
        })
        .collect();
    let d: Vec<f64> = stored.iter().map(|s| f64::from(s.distance)).collect();
    let f: Vec<f64> = stored.iter().map(|s| f64::from(s.impact)).collect();
    let rho = stats::spearman(&d, &f);
    // Free arm.
    let mut run = Run::new(&r)?;
    let mut metrics = Metrics::new(
        r.drive_names(),
        hunger,
        f64::from(r.scenario.params.cycle_seconds),
        p.free_cycles,
    );
    run.run(p.free_cycles, &mut metrics)?;
    let dt = f64::from(r.scenario.params.cycle_seconds);
    let free = metrics
        .trials()
        .iter()
        .map(|t| (t.seconds, t.path_length, t.tutor_cycles as f64 * dt))
        .collect();
    Ok(SeedResult {
        matched,
        free,
        stored,
        rho,
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = NavigationProtocol::for_config(config);
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let dt = config.cycle_seconds()?;
    let ttr: Vec<Vec<f64>> = results
        .iter()
        .map(|(_, r)| r.matched.iter().map(|t| t.cycles as f64 * dt).collect())
        .collect();
    let path: Vec<Vec<f64>> = results
        .iter()
        .map(|(_, r)| r.matched.iter().map(|t| t.path_length).collect())
        .collect();
    let tutor: Vec<Vec<f64>> = results
        .iter()
        .map(|(_, r)| r.matched.iter().map(|t| t.tutor_cycles as f64 * dt).collect())
        .collect();
    let free_ttr: Vec<Vec<f64>> = results
        .iter()
        .map(|(_, r)| r.free.iter().map(|t| t.0).collect())
        .collect();
    let free_path: Vec<Vec<f64>> = results
        .iter()
        .map(|(_, r)| r.free.iter().map(|t| t.1).collect())
        .collect();
    let free_tutor: Vec<Vec<f64>> = results
        .iter()
        .map(|(_, r)| r.free.iter().map(|t| t.2).collect())
        .collect();
    let slopes = |v: &[Vec<f64>]| -> Vec<f64> { v.iter().filter_map(|y| stats::index_slope(y)).collect() };
    let thirds = |v: &[Vec<f64>], last: bool| -> Vec<f64> {
        v.iter()
            .filter_map(|y| crate::metrics::thirds(y).map(|(f, l)| if last { l } else { f }))
            .collect()
    };
    report.metric("matched time-to-reward slope", "s/trial", &slopes(&ttr), b);
    report.metric("matched path-length slope", "m/trial", &slopes(&path), b);
    report.metric("matched tutor-time slope", "s/trial", &slopes(&tutor), b);
    report.metric("matched time-to-reward, first third", "s", &thirds(&ttr, false), b);
    report.metric("matched time-to-reward, last third", "s", &thirds(&ttr, true), b);
    report.metric("matched tutor time, first third", "s", &thirds(&tutor, false), b);
    report.metric("matched tutor time, last third", "s", &thirds(&tutor, true), b);
    let success: Vec<f64> = results
        .iter()
        .map(|(_, r)| r.matched.iter().filter(|t| t.success).count() as f64 / r.matched.len().max(1) as f64)
        .collect();
    report.metric("matched success rate", "", &success, b);
    let learned_share: Vec<f64> = results
        .iter()
        .map(|(_, r)| {
            let l: u64 = r.matched.iter().map(|t| t.learned_cycles).sum();
            let c: u64 = r.matched.iter().map(|t| t.cycles).sum();
            l as f64 / c.max(1) as f64
        })
        .collect();
    report.metric(
        "matched share of cycles acted by learned associations",
        "",
        &learned_share,
        b,
    );
    report.metric("free time-to-reward slope", "s/trial", &slopes(&free_ttr), b);
    report.metric("free path-length slope", "m/trial", &slopes(&free_path), b);
    report.metric("free tutor-time slope", "s/trial", &slopes(&free_tutor), b);
    let free_n: Vec<f64> = results.iter().map(|(_, r)| r.free.len() as f64).collect();
    report.metric("free hunger trials", "", &free_n, b);
    let rhos: Vec<f64> = results.iter().filter_map(|(_, r)| r.rho).collect();
    report.metric("Spearman rho(distance from food, IF)", "", &rhos, b);

    let crit = |report: &mut Report, what: &str, name: &str, v: &[Vec<f64>]| {
        let ci = stats::trend_over_seeds(v, b);
        let held = ci.is_some_and(|i| i.below_zero());
        report.criterion(
            format!("{what}: the 95% CI of the mean per-seed slope lies below zero"),
            format!("{name} slope {}", fmt_ci(&ci)),
            held,
        );
    };
    crit(&mut report, "matched time-to-reward falls", "time-to-reward", &ttr);
    crit(&mut report, "matched path length falls", "path length", &path);
    crit(&mut report, "matched tutor time falls", "tutor time", &tutor);
    crit(&mut report, "free time-to-reward falls", "time-to-reward", &free_ttr);
    crit(&mut report, "free tutor time falls", "tutor time", &free_tutor);
    let rho_ci = b.ci(&rhos, stats::mean);
    report.criterion(
        "IF gradient: the 95% CI of the mean Spearman rho(distance from food, IF) lies below zero",
        format!("rho {} over {} seeds", fmt_ci(&rho_ci), rhos.len()),
        rho_ci.is_some_and(|i| i.below_zero()),
    );
    let (ttr_slopes, tutor_slopes) = (slopes(&ttr), slopes(&tutor));
    let mean = |v: Vec<f64>| stats::mean(&v).unwrap_or(f64::NAN);
    report.notes.push(format!(
        "matched, as evals/tests/learning.rs counts them: time-to-reward {:.1} → {:.1} s (first → last \
         third), slope < 0 in {}/{} seeds; tutor time {:.1} → {:.1} s, slope ≤ 0 in {}/{} seeds",
        mean(thirds(&ttr, false)),
        mean(thirds(&ttr, true)),
        ttr_slopes.iter().filter(|&&x| x < 0.0).count(),
        ttr_slopes.len(),
        mean(thirds(&tutor, false)),
        mean(thirds(&tutor, true)),
        tutor_slopes.iter().filter(|&&x| x <= 0.0).count(),
        tutor_slopes.len(),
    ));
    report.notes.push(
        "FIXME(core): see docs/experiments.md — matched trials get shorter, more direct and need less \
         tutoring (over 20 seeds every matched slope CI lies below zero), but in the free arm later hunger \
         trials take longer (one cause seen in seed 1: a fatigue superstition loop at the red button, a \
         single idle cycle being a full satiation by S0 Eq. 7)"
            .into(),
    );
    report.set_per_seed(&results);

    if let (Some(out), true) = (&config.out, config.plots) {
        figures::lines(
            &out.join("matched_trials.png"),
            &Axes {
                title: "matched starts (S1 §6.1): mean over seeds, 95% CI".into(),
                x: "trial".into(),
                y: "simulated seconds".into(),
                y_zero: true,
            },
            &[
                figures::mean_band("time-to-reward", &ttr, b),
                figures::mean_band("tutor time", &tutor, b),
            ],
        )?;
        figures::lines(
            &out.join("matched_path.png"),
            &Axes {
                title: "matched starts: path length per trial (mean, 95% CI)".into(),
                x: "trial".into(),
                y: "metres".into(),
                y_zero: true,
            },
            &[figures::mean_band("path length", &path, b)],
        )?;
        figures::lines(
            &out.join("free_trials.png"),
            &Axes {
                title: "free run (S1 §5.1): hunger trials (mean, 95% CI)".into(),
                x: "trial".into(),
                y: "simulated seconds".into(),
                y_zero: true,
            },
            &[
                figures::mean_band("time-to-reward", &free_ttr, b),
                figures::mean_band("tutor time", &free_tutor, b),
            ],
        )?;
        // IF over the arena: mean IF of hunger associations stored in each cell, all seeds.
        let layout = scenario(config, config.first_seed)?.layout;
        let r = f64::from(layout.arena.radius.unwrap_or(0.56));
        let n = 20usize;
        let mut sum = vec![vec![(0.0f64, 0usize); n]; n];
        for (_, res) in &results {
            for s in &res.stored {
                let c = (((f64::from(s.x) + r) / (2.0 * r)) * n as f64)
                    .floor()
                    .clamp(0.0, (n - 1) as f64) as usize;
                let row = (((f64::from(s.y) + r) / (2.0 * r)) * n as f64)
                    .floor()
                    .clamp(0.0, (n - 1) as f64) as usize;
                sum[row][c].0 += f64::from(s.impact);
                sum[row][c].1 += 1;
            }
        }
        let cells: Vec<Vec<Option<f64>>> = sum
            .iter()
            .map(|row| {
                row.iter()
                    .map(|&(s, k)| (k > 0).then_some(s / k.max(1) as f64))
                    .collect()
            })
            .collect();
        figures::arena_heatmap(
            &out.join("if_over_arena.png"),
            "mean IF of hunger-tagged associations by where they were stored (all seeds)",
            &layout,
            &cells,
        )?;
        let pts: Vec<(f64, f64)> = results
            .iter()
            .flat_map(|(_, r)| r.stored.iter().map(|s| (f64::from(s.distance), f64::from(s.impact))))
            .collect();
        figures::lines(
            &out.join("if_vs_distance.png"),
            &Axes {
                title: "IF of hunger-tagged associations against distance from food".into(),
                x: "distance from food where stored (m)".into(),
                y: "IF at the end".into(),
                y_zero: true,
            },
            &[Series {
                name: "association".into(),
                points: pts,
                markers_only: true,
                ..Default::default()
            }],
        )?;
    }
    Ok(report)
}
