//! `drive-constraints` — S2 §1.1: the two Drive Algorithm constraints found by observing the
//! robot.
//!
//! 1. **Gustatory delay** (S2 §1.1.1). Without it, "brief food contact reduced the hunger
//!    control variable just below the detection threshold, causing the agent to disengage and
//!    move away, whereupon the drive immediately resumed its upward trajectory and pulled the
//!    agent back". Two arms per seed, identical but for `gustatory_delay_s` (Troopy's 20 s, or
//!    0 for hunger and thirst): a fasted start (hunger 0.8, the other appetitive drives 0) at
//!    the first matched start pose, the tutor on from the first cycle, `window` cycles. An
//!    **oscillation** is a return to food: an eating bout (a run of cycles with food intake)
//!    that begins after the robot had left the food (more than `leave_m` from its edge) since
//!    the previous bout. Criterion: the arm without the delay returns more often
//!    (P(without > with) CI above 0.5) and the arm with it returns rarely (mean below 1 per
//!    window).
//! 2. **Thirst→hunger inhibition** (S0 M2.5-i, α = 0.10). Combined deprivation: hunger and
//!    thirst both set to 0.8, tutor on. With the coupling, hunger's effective ES is
//!    0.8·(1 − 0.1·0.8) = 0.736 < thirst's, so thirst is prime and is served first (first intake: food or water); without
//!    it (couplings removed) the two tie and the faster-rising hunger wins the tie-break.
//!    Criterion: with the coupling the first intake is water in most seeds (CI above
//!    0.5), and the rate of drinking first is higher than without (P CI above 0.5).

use serde::Serialize;
use xmmm_core::drive::ControlLaw;
use xmmm_sim::WorldEvent;

use super::figures::{self, Axes};
use super::{Config, ExperimentInfo, Report, over_seeds};
use crate::error::EvalError;
use crate::navigation::Protocol;
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;
use crate::stats::{self, Interval};

/// One gustatory-delay arm.
#[derive(Clone, Debug, Default, Serialize)]
pub struct DelayArm {
    /// Eating bouts in the window.
    pub bouts: u64,
    /// Returns to food (bouts after having left).
    pub returns: u64,
    /// Cycles with food intake.
    pub eating_cycles: u64,
    /// Cycles hunger was the prime drive.
    pub hunger_prime_cycles: u64,
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// With Troopy's gustatory delay.
    pub with_delay: DelayArm,
    /// Without it.
    pub without_delay: DelayArm,
    /// First drive served (first intake) under combined deprivation, with the coupling ("hunger", "thirst" or "none").
    pub first_with_coupling: String,
    /// The same without the coupling.
    pub first_without_coupling: String,
}

fn base(config: &Config, seed: u64) -> Result<ResolvedScenario, EvalError> {
    let mut r = config.scenario(seed)?.resolve("default")?;
    r.tutor.enabled = true;
    Ok(r)
}

fn without_delay(r: &mut ResolvedScenario) {
    for d in &mut r.spec.drives {
        match &mut d.law {
            ControlLaw::Proxy { gustatory_delay_s, .. } | ControlLaw::MultiVariable { gustatory_delay_s, .. } => {
                *gustatory_delay_s = 0.0;
            }
            _ => {}
        }
    }
}

fn start(run: &mut Run, hunger: f32, thirst: f32) {
    let (x, y, h) = Protocol::default().starts[0];
    run.world_mut().place_robot(x, y, h);
    run.refresh_percept();
    let a = run.agent_mut();
    for d in ["fatigue", "nausea", "cold", "warm"] {
        a.set_drive_level(d, 0.0);
    }
    a.set_drive_level("hunger", hunger);
    a.set_drive_level("thirst", thirst);
}

fn delay_arm(r: &ResolvedScenario, window: u64, leave_m: f32) -> Result<DelayArm, EvalError> {
    let food = r
        .layout
        .objects
        .iter()
        .find(|o| o.kind.is_food())
        .map(|o| (o.x, o.y, o.radius.unwrap_or(0.05)))
        .ok_or_else(|| EvalError::Protocol("no food source".into()))?;
    let mut run = Run::new(r)?;
    let hunger = run
        .agent()
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("no hunger drive".into()))?;
    start(&mut run, 0.8, 0.0);
    let mut arm = DelayArm::default();
    let (mut eating, mut left, mut first) = (false, false, true);
    run.run(window, &mut |v: &CycleView<'_>| {
        let ate = v
            .step
            .info
            .events
            .iter()
            .any(|e| matches!(e, WorldEvent::AteFood { .. }));
        let p = v.step.info.pose;
        let dist = ((p.x - food.0).powi(2) + (p.y - food.1).powi(2)).sqrt() - food.2;
        if dist > leave_m {
            left = true;
        }
        if ate {
            arm.eating_cycles += 1;
            if !eating {
                arm.bouts += 1;
                if !first && left {
                    arm.returns += 1;
                }
                first = false;
                left = false;
            }
        }
        eating = ate;
        if v.record.prime_drive == hunger {
            arm.hunger_prime_cycles += 1;
        }
        Ok(())
    })?;
    Ok(arm)
}

fn first_satiated(r: &ResolvedScenario, limit: u64) -> Result<String, EvalError> {
    let mut run = Run::new(r)?;
    start(&mut run, 0.8, 0.8);
    let mut first: Option<String> = None;
    let mut n = 0;
    // The first intake, not the first satiation event: setting both drives at once makes the
    // inhibited hunger ES drop on the first cycle, which Eq. 28 reads as a (spurious) event.
    while first.is_none() && n < limit {
        run.step(&mut |v: &CycleView<'_>| {
            for e in &v.step.info.events {
                match e {
                    WorldEvent::AteFood { .. } if first.is_none() => first = Some("hunger".into()),
                    WorldEvent::Drank { .. } if first.is_none() => first = Some("thirst".into()),
                    _ => {}
                }
            }
            Ok(())
        })?;
        n += 1;
    }
    Ok(first.unwrap_or_else(|| "none".into()))
}

fn run_seed(config: &Config, seed: u64, window: u64, leave_m: f32, limit: u64) -> Result<SeedResult, EvalError> {
    let r = base(config, seed)?;
    let mut nd = r.clone();
    without_delay(&mut nd);
    let mut nc = r.clone();
    nc.spec.couplings.clear();
    Ok(SeedResult {
        with_delay: delay_arm(&r, window, leave_m)?,
        without_delay: delay_arm(&nd, window, leave_m)?,
        first_with_coupling: first_satiated(&r, limit)?,
        first_without_coupling: first_satiated(&nc, limit)?,
    })
}

fn show(i: Option<Interval>) -> String {
    i.map_or("undefined".into(), |i| {
        format!("{:.3} [{:.3}, {:.3}]", i.estimate, i.low, i.high)
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let window: u64 = config.pick(3000, 1200);
    let leave_m = 0.1;
    let limit: u64 = config.pick(1500, 900);
    let results = over_seeds(config, |s| run_seed(config, s, window, leave_m, limit))?;
    let protocol = serde_json::json!({
        "window_cycles": window, "leave_m": leave_m, "start": Protocol::default().starts[0],
        "fasted_hunger": 0.8, "combined_deprivation": {"hunger": 0.8, "thirst": 0.8, "limit_cycles": limit},
        "gustatory_delay_s": {"with": 20.0, "without": 0.0}, "coupling_thirst_to_hunger": 0.10,
    });
    let mut report = Report::new(info, config, protocol);
    let b = &config.bootstrap;
    let col = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let rw = col(&|r| r.with_delay.returns as f64);
    let rn = col(&|r| r.without_delay.returns as f64);
    report.metric("returns to food, with gustatory delay", "per window", &rw, b);
    report.metric("returns to food, without gustatory delay", "per window", &rn, b);
    report.metric(
        "eating bouts, with delay",
        "per window",
        &col(&|r| r.with_delay.bouts as f64),
        b,
    );
    report.metric(
        "eating bouts, without delay",
        "per window",
        &col(&|r| r.without_delay.bouts as f64),
        b,
    );
    report.metric(
        "eating cycles, with delay",
        "cycles",
        &col(&|r| r.with_delay.eating_cycles as f64),
        b,
    );
    report.metric(
        "eating cycles, without delay",
        "cycles",
        &col(&|r| r.without_delay.eating_cycles as f64),
        b,
    );
    let poi = b.two_sample_ci(&rn, &rw, stats::probability_of_improvement);
    let mw = stats::mean(&rw).unwrap_or(f64::NAN);
    report.criterion(
        "the gustatory delay removes approach–retreat oscillation: more returns to food without it (P(without > with) CI above 0.5) and fewer than 1 per window with it",
        format!(
            "P {}; mean returns {:.2} without vs {:.2} with",
            show(poi),
            stats::mean(&rn).unwrap_or(f64::NAN),
            mw
        ),
        poi.is_some_and(|i| i.low > 0.5) && mw < 1.0,
    );
    let tw = col(&|r| f64::from(u8::from(r.first_with_coupling == "thirst")));
    let tn = col(&|r| f64::from(u8::from(r.first_without_coupling == "thirst")));
    report.metric("water taken first, with coupling", "", &tw, b);
    report.metric("water taken first, without coupling", "", &tn, b);
    let tci = b.ci(&tw, stats::mean);
    let tpoi = b.two_sample_ci(&tw, &tn, stats::probability_of_improvement);
    report.criterion(
        "thirst→hunger inhibition reprioritises combined deprivation: with the coupling water is taken first in most seeds (CI above 0.5) and more often than without (P CI above 0.5)",
        format!("rate with {}; without {:.2}; P {}", show(tci), stats::mean(&tn).unwrap_or(f64::NAN), show(tpoi)),
        tci.is_some_and(|i| i.low > 0.5) && tpoi.is_some_and(|i| i.low > 0.5),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        figures::histogram(
            &out.join("returns_to_food.png"),
            &Axes {
                title: format!("returns to food in {window} cycles, with and without the gustatory delay"),
                x: "returns".into(),
                y: "seeds".into(),
                y_zero: true,
            },
            &[
                ("with delay (20 s)".into(), rw.clone()),
                ("without delay".into(), rn.clone()),
            ],
            1.0,
        )?;
    }
    Ok(report)
}
