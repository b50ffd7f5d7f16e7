//! `sleep-dreaming` — S3 "Sleep Dreaming: Undirected and Directed Threading": dreaming is "the
//! same threading framework as daydreaming and directed reasoning, distinguished only by
//! suppression of motor output. During sleep, the logic loop continues to execute but the
//! Motion Algorithm is inhibited from generating effector commands." Undirected dreaming: with
//! every drive below θ_act the database "is traversed along similarity gradients, re-evoking
//! the highest-IF associations" (S0 Eq. 27, 35, mode (1)). Directed dreaming: "when a dream
//! scenario introduces contextualised autonomic stress, the architecture transitions from
//! undirected to directed threading", with the relaxed CS threshold (S0 M5.4, S3.1). Problem
//! solving during sleep: "candidate approach associations retrieved and RBP-reinforced during
//! directed dream threading" (S0 Eq. 18–19).
//!
//! Protocol, per seed: an agent trained on `food_trials` tutor-assisted navigation trials to
//! food ([`crate::navigation`]), then put to sleep (`Agent::set_asleep`) for `sleep_cycles`
//! cycles in each of four arms, each from the neutral pose, in this order (the agent keeps its
//! database, learning on):
//!
//! - **awake** (control, not asleep): drives held at zero every cycle — waking daydreaming;
//! - **undirected**: asleep, drives held at zero every cycle;
//! - **directed**: asleep, hunger set to `dream_hunger` at sleep onset (the pre-sleep
//!   unsolved need; it rises on as the agent sleeps), the other drives held at zero;
//! - **rest**: fatigue set to `rest_fatigue`, `pre_awake` awake cycles (the tired agent is
//!   active until it falls asleep, so that fatigue is prime when it begins to fall), then
//!   asleep: the motionless body rests and fatigue falls (the one satiation sleep itself can
//!   bring); the other drives held at zero.
//!
//! Criteria (over seeds, 95% bootstrap CIs):
//!
//! 1. motor output is suppressed: in every sleep cycle of every arm and seed the action source
//!    is Sleep and the command is idle, and the robot moves less than 1 mm;
//! 2. undirected dreaming: asleep with the drives quiet, the ECB holds a recalled association
//!    in undirected threading in most cycles (share CI above 0.5), with a mean IF above that
//!    of the associations eligible for recall (paired CI above 0);
//! 3. directed dreaming: with hunger raised, most sleep cycles are in directed threading
//!    (partially directed or directed, S0 M8.3 modes 2–3; not mode 4, "no threading", where
//!    a near-exact match is executed without the TC) with a recalled association in the ECB
//!    and hunger the prime drive (share CI above 0.5);
//! 4. learning goes on in sleep: in the rest arm RBP runs during sleep (rate CI above 0.5);
//! 5. dream problem solving: an association recalled into the ECB during the directed or
//!    rest arm gains IF through RBP during that sleep (rate CI above 0.5).

use std::collections::HashSet;

use serde::Serialize;
use xmmm_core::MotorCommand;
use xmmm_core::agent::IfCause;
use xmmm_core::linking::ThreadingMode;
use xmmm_core::motion::ActionSource;
use xmmm_core::threading::EcbContent;

use super::{QUIET, as_rate, drive, mean_or_nan, place, poses, quiet, scenario, train_food, undirected_recall};
use crate::error::EvalError;
use crate::experiments::figures::{self, Axes};
use crate::experiments::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::run::{CycleView, Run};
use crate::stats;

/// Protocol sizes.
#[derive(Clone, Debug, Serialize)]
pub struct SleepProtocol {
    /// Tutor-assisted navigation trials before sleeping.
    pub food_trials: usize,
    /// Cycles of each arm.
    pub sleep_cycles: u64,
    /// Hunger CV at the onset of the directed arm.
    pub dream_hunger: f32,
    /// Fatigue CV at the onset of the rest arm.
    pub rest_fatigue: f32,
    /// Awake cycles before sleep onset in the rest arm (the tired agent is active until it
    /// falls asleep, so that fatigue is the prime drive when its fall begins).
    pub pre_awake: u64,
}

/// One arm's record.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SleepArm {
    /// Cycles.
    pub cycles: u64,
    /// Cycles whose action source was Sleep.
    pub sleep_source: u64,
    /// Cycles whose command was idle.
    pub idle_command: u64,
    /// Largest distance of the robot from where the arm began (metres).
    pub max_displacement: f64,
    /// Cycles in undirected threading with a recalled ECB.
    pub undirected_recall: u64,
    /// Cycles in directed threading (partially directed or directed, S0 M8.3 modes 2–3) with
    /// a recalled association in the ECB and the arm's drive prime.
    pub directed_on_drive: u64,
    /// Cycles by threading mode.
    pub modes: std::collections::BTreeMap<String, u64>,
    /// Cycles with any recalled association in the ECB.
    pub recalled: u64,
    /// Mean IF of the recalled associations (at recall).
    pub recalled_if: f64,
    /// Mean CS_eff.
    pub cs_eff: f64,
    /// Mean Autonomic Stress (ES).
    pub stress: f64,
    /// RBP events.
    pub rbp_events: u64,
    /// IF changes by RBP.
    pub rbp_if_updates: u64,
    /// IF changes by RBP to an association that had been recalled into the ECB in this arm.
    pub recalled_reinforced: u64,
    /// Per cycle: 1 when a recalled association was in the ECB.
    pub recall_trace: Vec<f64>,
}

/// One seed's result.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SeedResult {
    /// Awake, drives quiet.
    pub awake: SleepArm,
    /// Asleep, drives quiet.
    pub undirected: SleepArm,
    /// Asleep, hunger raised.
    pub directed: SleepArm,
    /// Asleep, fatigue raised.
    pub rest: SleepArm,
    /// Mean IF of the eligible associations (IF ≥ floor) after training.
    pub eligible_if: f64,
}

struct ArmSpec<'a> {
    asleep: bool,
    set: Option<(&'a str, f32)>,
    focus_drive: usize,
    /// Awake cycles between the placement and sleep onset (not recorded).
    pre_awake: u64,
}

fn arm(run: &mut Run, pose: super::Pose, spec: &ArmSpec<'_>, cycles: u64) -> Result<SleepArm, EvalError> {
    place(run, pose);
    quiet(run);
    if let Some((d, v)) = spec.set {
        run.agent_mut().set_drive_level(d, v);
    }
    run.run(spec.pre_awake, &mut |_: &CycleView<'_>| Ok(()))?;
    run.agent_mut().set_asleep(spec.asleep);
    let start = run.world().pose();
    let mut a = SleepArm::default();
    let mut seen: HashSet<u32> = HashSet::new();
    let (mut if_sum, mut cs_sum, mut stress_sum) = (0.0, 0.0, 0.0);
    for _ in 0..cycles {
        run.step(&mut |v: &CycleView<'_>| {
            let r = v.record;
            a.cycles += 1;
            a.sleep_source += u64::from(r.source == ActionSource::Sleep);
            a.idle_command += u64::from(r.command == MotorCommand::idle());
            let p = v.step.info.pose;
            let d = f64::from(((p.x - start.x).powi(2) + (p.y - start.y).powi(2)).sqrt());
            a.max_displacement = a.max_displacement.max(d);
            a.undirected_recall += u64::from(undirected_recall(v).is_some());
            *a.modes.entry(r.mode.name().to_string()).or_default() += 1;
            let threading = matches!(r.mode, ThreadingMode::PartiallyDirected | ThreadingMode::Directed);
            if threading && matches!(r.ecb, EcbContent::Recalled(_)) && r.prime_drive == spec.focus_drive {
                a.directed_on_drive += 1;
            }
            let recalled = match r.ecb {
                EcbContent::Recalled(id) => {
                    a.recalled += 1;
                    if_sum += f64::from(v.agent.view().impact(id));
                    seen.insert(id.0);
                    true
                }
                EcbContent::Incoming => false,
            };
            a.recall_trace.push(f64::from(u8::from(recalled)));
            cs_sum += f64::from(r.cs_eff);
            stress_sum += f64::from(r.stress);
            a.rbp_events += u64::from(r.rbp.is_some());
            for u in r.if_updates.iter().filter(|u| u.cause == IfCause::Backpropagation) {
                a.rbp_if_updates += 1;
                if seen.contains(&u.id.0) && u.new > u.old {
                    a.recalled_reinforced += 1;
                }
            }
            Ok(())
        })?;
        // Hold every drive but the arm's own at zero.
        for d in QUIET.iter().filter(|d| spec.set.is_none_or(|(n, _)| n != **d)) {
            run.agent_mut().set_drive_level(d, 0.0);
        }
    }
    run.agent_mut().set_asleep(false);
    let n = a.cycles.max(1) as f64;
    a.recalled_if = if a.recalled > 0 {
        if_sum / a.recalled as f64
    } else {
        f64::NAN
    };
    a.cs_eff = cs_sum / n;
    a.stress = stress_sum / n;
    Ok(a)
}

fn run_seed(config: &Config, seed: u64, p: &SleepProtocol) -> Result<SeedResult, EvalError> {
    let r = scenario(config, seed, true)?;
    let floor = f64::from(r.scenario.params.if_retrieval_floor);
    let pose = poses(&r)?.neutral;
    let mut run = Run::new(&r)?;
    train_food(&mut run, p.food_trials)?;
    run.tutor_mut().set_enabled(false);
    let (hunger, fatigue) = (drive(&run, "hunger")?, drive(&run, "fatigue")?);
    let v = run.agent().view();
    let eligible: Vec<f64> = (0..run.agent().associations().len())
        .map(|i| f64::from(v.impact(xmmm_core::AssociationId(i as u32))))
        .filter(|&f| f >= floor)
        .collect();
    let eligible_if = mean_or_nan(&eligible);
    let n = p.sleep_cycles;
    Ok(SeedResult {
        awake: arm(
            &mut run,
            pose,
            &ArmSpec {
                asleep: false,
                set: None,
                focus_drive: hunger,
                pre_awake: 0,
            },
            n,
        )?,
        undirected: arm(
            &mut run,
            pose,
            &ArmSpec {
                asleep: true,
                set: None,
                focus_drive: hunger,
                pre_awake: 0,
            },
            n,
        )?,
        directed: arm(
            &mut run,
            pose,
            &ArmSpec {
                asleep: true,
                set: Some(("hunger", p.dream_hunger)),
                focus_drive: hunger,
                pre_awake: 0,
            },
            n,
        )?,
        rest: arm(
            &mut run,
            pose,
            &ArmSpec {
                asleep: true,
                set: Some(("fatigue", p.rest_fatigue)),
                focus_drive: fatigue,
                pre_awake: p.pre_awake,
            },
            n,
        )?,
        eligible_if,
    })
}

fn asleep(r: &SeedResult) -> [&SleepArm; 3] {
    [&r.undirected, &r.directed, &r.rest]
}

fn share(a: &SleepArm, f: impl Fn(&SleepArm) -> u64) -> f64 {
    f(a) as f64 / a.cycles.max(1) as f64
}

/// Selects one arm of a seed's result.
type ArmOf = fn(&SeedResult) -> &SleepArm;

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = SleepProtocol {
        food_trials: config.pick(8, 4),
        sleep_cycles: config.pick(600, 300),
        dream_hunger: 0.6,
        rest_fatigue: 0.5,
        pre_awake: 10,
    };
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let col = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let arms: [(&str, ArmOf); 4] = [
        ("awake, drives quiet", |r| &r.awake),
        ("asleep, drives quiet", |r| &r.undirected),
        ("asleep, hunger raised", |r| &r.directed),
        ("asleep, fatigue raised", |r| &r.rest),
    ];
    for (name, f) in arms {
        report.metric(
            &format!("undirected-recall share, {name}"),
            "",
            &col(&|r| share(f(r), |a| a.undirected_recall)),
            b,
        );
        report.metric(
            &format!("recalled-ECB share, {name}"),
            "",
            &col(&|r| share(f(r), |a| a.recalled)),
            b,
        );
        report.metric(&format!("mean CS_eff, {name}"), "CS", &col(&|r| f(r).cs_eff), b);
        report.metric(&format!("mean AS, {name}"), "ES", &col(&|r| f(r).stress), b);
        report.metric(
            &format!("max displacement, {name}"),
            "m",
            &col(&|r| f(r).max_displacement),
            b,
        );
        report.metric(
            &format!("RBP events, {name}"),
            "events",
            &col(&|r| f(r).rbp_events as f64),
            b,
        );
    }
    for mode in ["undirected", "partially_directed", "directed", "no_threading"] {
        report.metric(
            &format!("{mode} share, asleep, hunger raised"),
            "",
            &col(&|r| share(&r.directed, |a| a.modes.get(mode).copied().unwrap_or(0))),
            b,
        );
    }
    report.metric(
        "directed share on hunger, asleep, hunger raised",
        "",
        &col(&|r| share(&r.directed, |a| a.directed_on_drive)),
        b,
    );
    report.metric(
        "directed share on fatigue, asleep, fatigue raised",
        "",
        &col(&|r| share(&r.rest, |a| a.directed_on_drive)),
        b,
    );
    report.metric(
        "mean IF of recalled associations, asleep, drives quiet",
        "IF",
        &col(&|r| r.undirected.recalled_if),
        b,
    );
    report.metric("mean IF of eligible associations", "IF", &col(&|r| r.eligible_if), b);
    report.metric(
        "RBP IF updates to dream-recalled associations (directed + rest)",
        "updates",
        &col(&|r| (r.directed.recalled_reinforced + r.rest.recalled_reinforced) as f64),
        b,
    );
    let suppressed = results.iter().all(|(_, r)| {
        asleep(r)
            .iter()
            .all(|a| a.sleep_source == a.cycles && a.idle_command == a.cycles && a.max_displacement < 1e-3)
    });
    let max_disp = results
        .iter()
        .flat_map(|(_, r)| asleep(r).map(|a| a.max_displacement))
        .fold(0.0, f64::max);
    let awake_disp = mean_or_nan(&col(&|r| r.awake.max_displacement));
    report.criterion(
        "motor output is suppressed: every sleep cycle of every arm has source Sleep and an idle command, and the robot moves < 1 mm (every seed)",
        format!("all suppressed: {suppressed}; largest displacement asleep {max_disp:.5} m (awake arm: mean {awake_disp:.3} m)"),
        suppressed,
    );
    let und = col(&|r| share(&r.undirected, |a| a.undirected_recall));
    let uci = b.ci(&und, stats::mean);
    let idiff: Vec<f64> = col(&|r| r.undirected.recalled_if - r.eligible_if)
        .into_iter()
        .filter(|v| v.is_finite())
        .collect();
    let ici = b.ci(&idiff, stats::mean);
    report.criterion(
        "undirected dreaming: asleep with the drives quiet, the ECB holds a recalled association in undirected threading in most cycles (share CI above 0.5), of higher IF than the eligible associations (paired CI above 0)",
        format!(
            "share {}; recalled − eligible IF {}; awake share {:.3}",
            fmt_ci(&uci),
            fmt_ci(&ici),
            mean_or_nan(&col(&|r| share(&r.awake, |a| a.undirected_recall)))
        ),
        uci.is_some_and(|i| i.low > 0.5) && ici.is_some_and(|i| i.low > 0.0),
    );
    let dir = col(&|r| share(&r.directed, |a| a.directed_on_drive));
    let dci = b.ci(&dir, stats::mean);
    report.criterion(
        "directed dreaming: with hunger raised, most sleep cycles are in directed threading (partially directed or directed) with a recalled ECB and hunger prime (share CI above 0.5)",
        format!(
            "share {}; no-threading share {:.3}; CS_eff {:.3} vs {:.3} with the drives quiet",
            fmt_ci(&dci),
            mean_or_nan(&col(&|r| share(&r.directed, |a| a.modes.get("no_threading").copied().unwrap_or(0)))),
            mean_or_nan(&col(&|r| r.directed.cs_eff)),
            mean_or_nan(&col(&|r| r.undirected.cs_eff))
        ),
        dci.is_some_and(|i| i.low > 0.5),
    );
    let rbp = as_rate(results.iter().map(|(_, r)| r.rest.rbp_events > 0));
    let rci = b.ci(&rbp, stats::mean);
    report.criterion(
        "learning goes on in sleep: RBP runs during sleep in the rest arm in most seeds (rate CI above 0.5)",
        format!(
            "rate {}; mean RBP events {:.1}, IF updates {:.1}",
            fmt_ci(&rci),
            mean_or_nan(&col(&|r| r.rest.rbp_events as f64)),
            mean_or_nan(&col(&|r| r.rest.rbp_if_updates as f64))
        ),
        rci.is_some_and(|i| i.low > 0.5),
    );
    let solved = as_rate(
        results
            .iter()
            .map(|(_, r)| r.directed.recalled_reinforced + r.rest.recalled_reinforced > 0),
    );
    let sci = b.ci(&solved, stats::mean);
    report.criterion(
        "dream problem solving: an association recalled into the ECB while asleep (directed or rest arm) gains IF through RBP during that sleep, in most seeds (rate CI above 0.5)",
        format!("rate {}", fmt_ci(&sci)),
        sci.is_some_and(|i| i.low > 0.5),
    );
    report.notes.push(
        "RBP credits the temporal buffer (the snapshots stored in the last K_TB cycles), not the associations recalled into the ECB; criterion 5 measures whether a dream recall is reinforced all the same".into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let bin = 10usize;
        let binned = |f: ArmOf| -> Vec<Vec<f64>> {
            results
                .iter()
                .map(|(_, r)| f(r).recall_trace.chunks(bin).map(mean_or_nan).collect())
                .collect()
        };
        let series: Vec<figures::Series> = arms
            .iter()
            .map(|(name, f)| {
                let mut s = figures::mean_band(name, &binned(*f), b);
                for pt in &mut s.points {
                    pt.0 *= bin as f64;
                }
                for pt in &mut s.band {
                    pt.0 *= bin as f64;
                }
                s
            })
            .collect();
        figures::lines(
            &out.join("sleep_recall.png"),
            &Axes {
                title: format!(
                    "share of cycles with a recalled association in the ECB ({bin}-cycle bins, mean, 95% CI)"
                ),
                x: "cycles since sleep onset".into(),
                y: "share".into(),
                y_zero: true,
            },
            &series,
        )?;
    }
    Ok(report)
}
