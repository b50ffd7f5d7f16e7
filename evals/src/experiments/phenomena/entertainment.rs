//! `entertainment` — S3 "Entertainment, Humour and Voluntary Deprivation", S3.4: "When all
//! drives are near homeostasis, a moderate self-generated deprivation — for which the agent
//! has high-IF associations guaranteeing likely satiation — produces a higher expected SE than
//! idle default-mode threading: E[SE | voluntary deprivation] = P(satiation) · SE_expected −
//! |DE_self-generated| (S3.4)". Entertainment is "controlled AS deprivation where prior
//! learning confirms safe termination. The BSOR amplifies the satiation event."
//!
//! The core has no mechanism that generates a deprivation on purpose: with every drive below
//! θ_act the Linking Algorithm is in undirected threading (S0 Eq. 27), whose recall supplies
//! no motor action, and Motion falls back to exploration. This experiment measures whether
//! the S3.4 behaviour emerges all the same.
//!
//! Protocol, per seed: a **trained** agent has the S3.4 precondition — high-IF associations
//! guaranteeing satiation (`food_trials` tutor-assisted navigation trials to food,
//! [`crate::navigation`]) and experience of a controlled stressor that terminates safely
//! (`pain_trials` placements on the pain band, each ended by the withdrawal reflex, as in
//! `fear`). A **naive** agent (same seed, empty database) is the idle baseline. Each is then
//! left at homeostasis for `window` cycles from the neutral pose, tutor off, learning on,
//! every appetitive drive held at zero every cycle (the experimenter's manipulation: nothing
//! needs doing). A **self-generated deprivation** cycle is one with Autonomic Stress at or
//! above θ_act and no pain contact in the preceding `pain_gap` cycles (AS raised by the
//! agent's own recall or approach, not by injury); the **stressor zone** is within `zone_m`
//! of the band's centre.
//!
//! Criteria (over seeds, 95% bootstrap CIs):
//!
//! 1. precondition: the trained agent has high-IF associations guaranteeing satiation (its
//!    largest IF ≥ 0.5 in every seed);
//! 2. voluntary deprivation: at homeostasis the trained agent spends more cycles in
//!    self-generated deprivation than the naive agent (P(trained > naive) CI above 0.5);
//! 3. it seeks the controlled stressor: the trained agent spends more cycles in the stressor
//!    zone than the naive agent (P(trained > naive) CI above 0.5);
//! 4. the payoff of S3.4: the trained agent's mean SE per cycle at homeostasis exceeds the
//!    idle baseline's (P(trained > naive) CI above 0.5).

use serde::Serialize;
use xmmm_core::bsor::BsorSign;
use xmmm_core::motion::ActionSource;

use super::{QUIET, condition_pain, drive, is_pain, mean_or_nan, place, poses, quiet, scenario, train_food};
use crate::error::EvalError;
use crate::experiments::figures::{self, Axes};
use crate::experiments::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::run::{CycleView, Run};
use crate::stats;

/// Protocol sizes.
#[derive(Clone, Debug, Serialize)]
pub struct EntertainmentProtocol {
    /// Tutor-assisted navigation trials to food.
    pub food_trials: usize,
    /// Placements on the pain band.
    pub pain_trials: usize,
    /// Cycles after each pain placement.
    pub pain_cycles: u64,
    /// Cycles at homeostasis.
    pub window: u64,
    /// Cycles after a pain contact during which raised AS does not count as self-generated.
    pub pain_gap: u64,
    /// Radius of the stressor zone around the band's centre (metres).
    pub zone_m: f32,
}

/// What one homeostasis window recorded.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Window {
    /// Cycles with AS ≥ θ_act and no recent pain.
    pub self_deprivation: u64,
    /// Onsets of such runs.
    pub episodes: u64,
    /// Episodes during which BSOR+ fired.
    pub episodes_with_bsor_plus: u64,
    /// Cycles in the stressor zone.
    pub zone_cycles: u64,
    /// Cycles with pain contact.
    pub pain_cycles: u64,
    /// Mean SE per cycle, summed over the drives (the positive part of every D_i).
    pub se_per_cycle: f64,
    /// Mean SE per cycle by drive (the drives that contribute).
    pub se_by_drive: std::collections::BTreeMap<String, f64>,
    /// Mean ES of Autonomic Stress.
    pub stress: f64,
    /// Cycles in undirected threading.
    pub undirected: u64,
    /// Cycles whose action came from a learned association.
    pub learned: u64,
    /// Cycles whose action came from exploration.
    pub exploration: u64,
    /// AS per cycle, in bins of 50 cycles (mean).
    pub stress_trace: Vec<f64>,
}

/// One seed's result.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SeedResult {
    /// The trained agent.
    pub trained: Window,
    /// The naive agent.
    pub naive: Window,
    /// The trained agent's largest IF after training.
    pub max_if: f64,
    /// Its associations with IF ≥ 0.5.
    pub high_if: usize,
}

fn window(
    run: &mut Run,
    r: &crate::scenario::ResolvedScenario,
    p: &EntertainmentProtocol,
) -> Result<Window, EvalError> {
    let ps = poses(r)?;
    let band = r
        .layout
        .objects
        .iter()
        .find(|o| o.name == "pain_band")
        .map(|o| (o.x, o.y))
        .ok_or_else(|| EvalError::Protocol("no pain_band".into()))?;
    let stress = drive(run, "autonomic_stress")?;
    let theta = r.scenario.params.theta_act;
    place(run, ps.neutral);
    quiet(run);
    run.tutor_mut().set_enabled(false);
    let mut w = Window::default();
    let mut since_pain = u64::MAX / 2;
    let (mut in_ep, mut ep_bsor) = (false, false);
    let (mut se_sum, mut as_sum, mut bin_sum) = (0.0, 0.0, 0.0);
    for k in 0..p.window {
        run.step(&mut |v: &CycleView<'_>| {
            let rec = v.record;
            if is_pain(v) {
                w.pain_cycles += 1;
                since_pain = 0;
            } else {
                since_pain += 1;
            }
            let es = rec.drives[stress].es;
            let selfdep = es >= theta && since_pain > p.pain_gap;
            if selfdep {
                w.self_deprivation += 1;
                if !in_ep {
                    w.episodes += 1;
                    ep_bsor = false;
                }
                if matches!(rec.bsor.in_force, Some((_, BsorSign::Positive))) {
                    ep_bsor = true;
                }
            } else if in_ep && ep_bsor {
                w.episodes_with_bsor_plus += 1;
            }
            in_ep = selfdep;
            let pos = v.step.info.pose;
            if ((pos.x - band.0).powi(2) + (pos.y - band.1).powi(2)).sqrt() <= p.zone_m {
                w.zone_cycles += 1;
            }
            se_sum += rec.drives.iter().map(|d| f64::from(d.d.max(0.0))).sum::<f64>();
            for (name, d) in v.agent.drive_names().iter().zip(&rec.drives) {
                if d.d > 0.0 {
                    *w.se_by_drive.entry(name.clone()).or_default() += f64::from(d.d);
                }
            }
            as_sum += f64::from(es);
            bin_sum += f64::from(es);
            w.undirected += u64::from(rec.mode == xmmm_core::linking::ThreadingMode::Undirected);
            match rec.source {
                ActionSource::Learned { .. } => w.learned += 1,
                ActionSource::Exploration => w.exploration += 1,
                _ => {}
            }
            Ok(())
        })?;
        if (k + 1) % 50 == 0 {
            w.stress_trace.push(bin_sum / 50.0);
            bin_sum = 0.0;
        }
        for d in QUIET {
            run.agent_mut().set_drive_level(d, 0.0);
        }
    }
    let n = p.window.max(1) as f64;
    w.se_per_cycle = se_sum / n;
    for v in w.se_by_drive.values_mut() {
        *v /= n;
    }
    w.stress = as_sum / n;
    Ok(w)
}

fn run_seed(config: &Config, seed: u64, p: &EntertainmentProtocol) -> Result<SeedResult, EvalError> {
    let r = scenario(config, seed, true)?;
    let ps = poses(&r)?;
    let mut run = Run::new(&r)?;
    train_food(&mut run, p.food_trials)?;
    condition_pain(&mut run, &ps, p.pain_trials, p.pain_cycles)?;
    let v = run.agent().view();
    let ifs: Vec<f64> = (0..run.agent().associations().len())
        .map(|i| f64::from(v.impact(xmmm_core::AssociationId(i as u32))))
        .collect();
    let max_if = ifs.iter().copied().fold(0.0, f64::max);
    let high_if = ifs.iter().filter(|&&f| f >= 0.5).count();
    let trained = window(&mut run, &r, p)?;
    let mut naive = Run::new(&r)?;
    let naive = window(&mut naive, &r, p)?;
    Ok(SeedResult {
        trained,
        naive,
        max_if,
        high_if,
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = EntertainmentProtocol {
        food_trials: config.pick(8, 4),
        pain_trials: config.pick(6, 4),
        pain_cycles: 40,
        window: config.pick(3000, 1200),
        pain_gap: 20,
        zone_m: 0.3,
    };
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let col = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let both = |name: &str, unit: &str, f: fn(&Window) -> f64, report: &mut Report| -> (Vec<f64>, Vec<f64>) {
        let t = col(&|r| f(&r.trained));
        let n = col(&|r| f(&r.naive));
        report.metric(&format!("{name}, trained"), unit, &t, b);
        report.metric(&format!("{name}, naive"), unit, &n, b);
        (t, n)
    };
    let (dt, dn) = both(
        "self-generated deprivation cycles",
        "cycles",
        |w| w.self_deprivation as f64,
        &mut report,
    );
    both(
        "self-generated deprivation episodes",
        "episodes",
        |w| w.episodes as f64,
        &mut report,
    );
    both(
        "episodes with BSOR+",
        "episodes",
        |w| w.episodes_with_bsor_plus as f64,
        &mut report,
    );
    let (zt, zn) = both(
        "cycles in the stressor zone",
        "cycles",
        |w| w.zone_cycles as f64,
        &mut report,
    );
    both("pain cycles", "cycles", |w| w.pain_cycles as f64, &mut report);
    let (st, sn) = both("mean SE per cycle", "SE", |w| w.se_per_cycle, &mut report);
    both("mean AS", "ES", |w| w.stress, &mut report);
    both("undirected cycles", "cycles", |w| w.undirected as f64, &mut report);
    both("learned-action cycles", "cycles", |w| w.learned as f64, &mut report);
    both("exploration cycles", "cycles", |w| w.exploration as f64, &mut report);
    let max_if = col(&|r| r.max_if);
    report.metric("largest IF after training, trained", "IF", &max_if, b);
    report.metric(
        "associations with IF ≥ 0.5, trained",
        "",
        &col(&|r| r.high_if as f64),
        b,
    );
    let pre = max_if.iter().all(|&f| f >= 0.5);
    report.criterion(
        "precondition: the trained agent has high-IF associations guaranteeing satiation (largest IF ≥ 0.5 in every seed)",
        format!(
            "smallest largest-IF {:.3}",
            max_if.iter().copied().fold(f64::INFINITY, f64::min)
        ),
        pre,
    );
    let poi = |a: &[f64], c: &[f64]| b.two_sample_ci(a, c, stats::probability_of_improvement);
    let pd = poi(&dt, &dn);
    report.criterion(
        "voluntary deprivation: at homeostasis the trained agent spends more cycles in self-generated deprivation (AS ≥ θ_act, no recent pain) than the naive agent (P(trained > naive) CI above 0.5)",
        format!(
            "P {}; mean {:.1} vs {:.1} cycles",
            fmt_ci(&pd),
            mean_or_nan(&dt),
            mean_or_nan(&dn)
        ),
        pd.is_some_and(|i| i.low > 0.5),
    );
    let pz = poi(&zt, &zn);
    report.criterion(
        "it seeks the controlled stressor: the trained agent spends more cycles in the stressor zone than the naive agent (P(trained > naive) CI above 0.5)",
        format!(
            "P {}; mean {:.1} vs {:.1} cycles",
            fmt_ci(&pz),
            mean_or_nan(&zt),
            mean_or_nan(&zn)
        ),
        pz.is_some_and(|i| i.low > 0.5),
    );
    let ps = poi(&st, &sn);
    report.criterion(
        "the payoff of S3.4: the trained agent's mean SE per cycle at homeostasis exceeds the idle baseline's (P(trained > naive) CI above 0.5)",
        format!(
            "P {}; mean {:.4} vs {:.4}",
            fmt_ci(&ps),
            mean_or_nan(&st),
            mean_or_nan(&sn)
        ),
        ps.is_some_and(|i| i.low > 0.5),
    );
    report.notes.push(
        "the core has no mechanism for self-generated deprivation: with every drive below θ_act the agent is in undirected threading, whose recall supplies no action, and it explores".into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let tr: Vec<Vec<f64>> = results.iter().map(|(_, r)| r.trained.stress_trace.clone()).collect();
        let nv: Vec<Vec<f64>> = results.iter().map(|(_, r)| r.naive.stress_trace.clone()).collect();
        figures::lines(
            &out.join("entertainment_stress.png"),
            &Axes {
                title: "Autonomic Stress at homeostasis (50-cycle bins, mean, 95% CI)".into(),
                x: "bin".into(),
                y: "ES of autonomic stress".into(),
                y_zero: true,
            },
            &[
                figures::mean_band("trained", &tr, b),
                figures::mean_band("naive", &nv, b),
            ],
        )?;
        figures::histogram(
            &out.join("entertainment_zone.png"),
            &Axes {
                title: format!("cycles within {} m of the pain band at homeostasis", p.zone_m),
                x: "cycles".into(),
                y: "seeds".into(),
                y_zero: true,
            },
            &[("trained".into(), zt.clone()), ("naive".into(), zn.clone())],
            (p.window as f64 / 20.0).max(1.0),
        )?;
    }
    Ok(report)
}
