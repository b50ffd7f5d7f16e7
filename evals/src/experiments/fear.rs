//! `fear` — S1 §5.3 (acquired fear; phobia seeding) and S1 §6.3 (phobia extinction
//! resistance).
//!
//! Default Troopy arena, tutor off, appetitive drives held at zero at each placement (the
//! experimenter's manipulation), so that the agent is not pursuing anything. Poses lie on the
//! pain band's normal on the arena side, facing the band: the **contact** pose puts the front
//! of the body on the band (pain) and the centre off it; the **sight** pose is 0.2 m back, with
//! no pain.
//!
//! 1. **Acquired fear.** `conditioning_trials` placements at the contact pose, each followed
//!    by `trial_cycles` cycles (the pain withdrawal reflex takes the robot off). Then a probe
//!    at the sight pose: `probe_cycles` cycles, recording Autonomic Stress (AS) over the first
//!    ten cycles and the cycles with pain. A naive agent (same seed, no conditioning) runs the
//!    same probe. Criteria: AS on sight is higher after conditioning than naive (probability
//!    of improvement, CI above 0.5), with no pain during those first ten cycles; and the
//!    conditioned agent spends fewer probe cycles in pain (avoidance; P(naive > conditioned)
//!    CI above 0.5).
//! 2. **Phobia seeding.** The stimulus is the sensory state at a pose facing the yellow button
//!    from 0.14 m (a colour never associated with harm); the template is the conditioned
//!    agent's pain-tagged association with the most negative AS_j. `Agent::seed_phobia` writes
//!    it to the non-modifiable partition. Criterion: on the first encounter the phobia fires
//!    (a phobia-sourced action within the first five cycles) in most seeds (CI above 0.5), and
//!    AS on sight is higher than in the same agent's encounter before seeding (CI above 0.5).
//! 3. **Extinction (S1 §6.3).** `safe_encounters` alternating safe encounters: `encounter_cycles`
//!    at the yellow-button pose, then ten cycles at the sight pose and the rest of
//!    `encounter_cycles` at a neutral pose (the arena's centre facing west; longer at the sight
//!    pose and the random walk reaches the band). After each, the
//!    phobia association's IF and the mean IF of the pain-tagged associations formed in
//!    conditioning are read. "Measurable decay" is a drop of 5% from the post-conditioning
//!    value; the encounters to reach it are reported for both (censored at the count + 1).
//!    Criteria: the phobia's IF never falls (every seed); the acquired fear's does within the
//!    encounters in most seeds (CI above 0.5).

use serde::Serialize;
use xmmm_core::AssociationId;
use xmmm_core::motion::ActionSource;
use xmmm_sim::{World, WorldEvent};

use super::figures::{self, Axes};
use super::{Config, ExperimentInfo, Report, over_seeds};
use crate::error::EvalError;
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;
use crate::stats::{self, Interval};

/// Protocol sizes.
#[derive(Clone, Debug, Serialize)]
pub struct FearProtocol {
    /// Placements at the contact pose.
    pub conditioning_trials: usize,
    /// Cycles after each placement.
    pub trial_cycles: u64,
    /// Cycles of a probe.
    pub probe_cycles: u64,
    /// Safe encounters of each kind.
    pub safe_encounters: usize,
    /// Cycles of one safe encounter.
    pub encounter_cycles: u64,
    /// Fractional IF drop that counts as measurable decay.
    pub measurable_decay: f64,
}

/// What one placement recorded.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Placement {
    /// Mean AS error signal over the first ten cycles.
    pub stress_first10: f64,
    /// Cycles with pain over the first ten cycles.
    pub pain_first10: u64,
    /// Cycles with pain over the whole placement.
    pub pain_cycles: u64,
    /// Whether a phobia-sourced action came within the first five cycles.
    pub phobia_first5: bool,
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// The conditioned agent's probe at the sight pose.
    pub conditioned_probe: Placement,
    /// The naive agent's probe.
    pub naive_probe: Placement,
    /// The encounter with the yellow button before seeding.
    pub before_seeding: Placement,
    /// The first encounter after seeding.
    pub first_phobic: Placement,
    /// Phobia IF after each safe encounter.
    pub phobia_if: Vec<f64>,
    /// Mean IF of the conditioned pain associations after each safe encounter (index 0: before).
    pub acquired_if: Vec<f64>,
    /// AS over the first ten cycles of each phobia encounter.
    pub phobia_stress: Vec<f64>,
    /// AS over the first ten cycles of each sight encounter.
    pub acquired_stress: Vec<f64>,
    /// Pain cycles during the sight encounters (they were meant to be safe).
    pub encounter_pain_cycles: u64,
    /// Pain-tagged associations formed in conditioning.
    pub pain_associations: usize,
    /// Whether a template was found and the phobia seeded.
    pub seeded: bool,
}

fn scenario(config: &Config, seed: u64) -> Result<ResolvedScenario, EvalError> {
    let mut r = config.scenario(seed)?.resolve("default")?;
    r.tutor.enabled = false;
    Ok(r)
}

struct Poses {
    contact: (f32, f32, f32),
    sight: (f32, f32, f32),
    stimulus: (f32, f32, f32),
    neutral: (f32, f32, f32),
}

fn poses(r: &ResolvedScenario) -> Result<Poses, EvalError> {
    let band = r
        .layout
        .objects
        .iter()
        .find(|o| o.name == "pain_band")
        .ok_or_else(|| EvalError::Protocol("the layout has no pain_band".into()))?;
    let yellow = r
        .layout
        .objects
        .iter()
        .find(|o| o.name == "button_yellow")
        .ok_or_else(|| EvalError::Protocol("the layout has no button_yellow".into()))?;
    // On the band's normal that points toward the arena's centre, facing it.
    let at = |d: f32| super::facing_pose(band, d);
    Ok(Poses {
        contact: at(0.06),
        sight: at(0.2),
        stimulus: (yellow.x, yellow.y - 0.14, std::f32::consts::FRAC_PI_2),
        neutral: (0.0, 0.0, std::f32::consts::PI),
    })
}

const QUIET: [&str; 6] = ["hunger", "thirst", "fatigue", "nausea", "cold", "warm"];

fn place(run: &mut Run, pose: (f32, f32, f32), cycles: u64, stress: usize) -> Result<Placement, EvalError> {
    run.world_mut().place_robot(pose.0, pose.1, pose.2);
    run.refresh_percept();
    for d in QUIET {
        run.agent_mut().set_drive_level(d, 0.0);
    }
    let mut p = Placement::default();
    let mut k = 0u64;
    let mut sum = 0.0;
    run.run(cycles, &mut |v: &CycleView<'_>| {
        let pain = v
            .step
            .info
            .events
            .iter()
            .any(|e| matches!(e, WorldEvent::PainContact { .. }));
        if pain {
            p.pain_cycles += 1;
        }
        if k < 10 {
            sum += f64::from(v.record.drives[stress].es);
            p.pain_first10 += u64::from(pain);
        }
        if k < 5 && matches!(v.record.source, ActionSource::Phobia { .. }) {
            p.phobia_first5 = true;
        }
        k += 1;
        Ok(())
    })?;
    p.stress_first10 = sum / k.clamp(1, 10) as f64;
    Ok(p)
}

fn run_seed(config: &Config, seed: u64, p: &FearProtocol) -> Result<SeedResult, EvalError> {
    let r = scenario(config, seed)?;
    let poses = poses(&r)?;
    let mut run = Run::new(&r)?;
    let index = |run: &Run, name: &str| {
        run.agent()
            .drive_index(name)
            .ok_or_else(|| EvalError::Protocol(format!("no {name} drive")))
    };
    let stress = index(&run, "autonomic_stress")?;
    let pains = [index(&run, "pain_front")?, index(&run, "pain_rear")?];
    // The yellow-button encounter before anything else (the baseline for the phobia).
    let before_seeding = place(&mut run, poses.stimulus, p.probe_cycles, stress)?;
    let start_len = run.agent().associations().len();
    for _ in 0..p.conditioning_trials {
        place(&mut run, poses.contact, p.trial_cycles, stress)?;
    }
    let pain_ids: Vec<AssociationId> = {
        let db = run.agent().associations();
        (start_len..db.len())
            .map(|i| AssociationId(i as u32))
            .filter(|&id| pains.contains(&usize::from(db.prime_drive(id))) && db.is_modifiable(id))
            .collect()
    };
    let mean_if = |run: &Run| -> f64 {
        let v = run.agent().view();
        let s: Vec<f64> = pain_ids.iter().map(|&id| f64::from(v.impact(id))).collect();
        stats::mean(&s).unwrap_or(0.0)
    };
    let conditioned_probe = place(&mut run, poses.sight, p.probe_cycles, stress)?;
    let mut naive = Run::new(&r)?;
    let naive_probe = place(&mut naive, poses.sight, p.probe_cycles, stress)?;
    // Phobia seeding: template = the pain association with the most negative AS_j.
    run.world_mut()
        .place_robot(poses.stimulus.0, poses.stimulus.1, poses.stimulus.2);
    let stimulus = run.world().observe().sensory;
    let template = {
        let db = run.agent().associations();
        pain_ids
            .iter()
            .copied()
            .min_by(|a, b| db.autonomic(*a).total_cmp(&db.autonomic(*b)))
    };
    let phobia = template.and_then(|t| run.agent_mut().seed_phobia(t, &stimulus));
    let first_phobic = place(&mut run, poses.stimulus, p.probe_cycles, stress)?;
    let mut phobia_if = Vec::new();
    let mut acquired_if = vec![mean_if(&run)];
    let (mut phobia_stress, mut acquired_stress) = (Vec::new(), Vec::new());
    let mut encounter_pain_cycles = 0;
    for _ in 0..p.safe_encounters {
        let a = place(&mut run, poses.stimulus, p.encounter_cycles, stress)?;
        phobia_stress.push(a.stress_first10);
        // Sight of the band for ten cycles only (longer and the random walk reaches it), then
        // the rest of the encounter at a neutral pose, so that the encounter is safe.
        let b = place(&mut run, poses.sight, 10, stress)?;
        acquired_stress.push(b.stress_first10);
        let c = place(&mut run, poses.neutral, p.encounter_cycles.saturating_sub(10), stress)?;
        encounter_pain_cycles += b.pain_cycles + a.pain_cycles + c.pain_cycles;
        if let Some(id) = phobia {
            phobia_if.push(f64::from(run.agent().view().impact(id)));
        }
        acquired_if.push(mean_if(&run));
    }
    Ok(SeedResult {
        conditioned_probe,
        naive_probe,
        before_seeding,
        first_phobic,
        phobia_if,
        acquired_if,
        phobia_stress,
        acquired_stress,
        encounter_pain_cycles,
        pain_associations: pain_ids.len(),
        seeded: phobia.is_some(),
    })
}

/// Encounters until the series first falls to (1 − drop) of its first value; `n + 1` if never.
fn encounters_to_decay(series: &[f64], initial: f64, drop: f64) -> usize {
    series
        .iter()
        .position(|&v| v <= initial * (1.0 - drop))
        .map_or(series.len() + 1, |i| i + 1)
}

fn show(i: Option<Interval>) -> String {
    i.map_or("undefined".into(), |i| {
        format!("{:.3} [{:.3}, {:.3}]", i.estimate, i.low, i.high)
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = FearProtocol {
        conditioning_trials: config.pick(8, 5),
        trial_cycles: 40,
        probe_cycles: 60,
        safe_encounters: config.pick(40, 24),
        encounter_cycles: 60,
        measurable_decay: 0.05,
    };
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let col = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let cs = col(&|r| r.conditioned_probe.stress_first10);
    let ns = col(&|r| r.naive_probe.stress_first10);
    let cpain = col(&|r| r.conditioned_probe.pain_cycles as f64);
    let npain = col(&|r| r.naive_probe.pain_cycles as f64);
    let cpain10 = col(&|r| r.conditioned_probe.pain_first10 as f64);
    report.metric("AS on sight, conditioned (first 10 cycles)", "ES", &cs, b);
    report.metric("AS on sight, naive (first 10 cycles)", "ES", &ns, b);
    report.metric("pain cycles in probe, conditioned", "cycles", &cpain, b);
    report.metric("pain cycles in probe, naive", "cycles", &npain, b);
    report.metric(
        "pain-tagged associations from conditioning",
        "",
        &col(&|r| r.pain_associations as f64),
        b,
    );
    let poi_as = b.two_sample_ci(&cs, &ns, stats::probability_of_improvement);
    let no_pain = cpain10.iter().all(|&v| v == 0.0);
    report.criterion(
        "acquired fear: AS on sight with no current pain is higher after conditioning than naive (P(conditioned > naive) CI above 0.5, no pain in those cycles)",
        format!(
            "P {}; mean AS {:.3} vs {:.3}; pain in the first 10 probe cycles: {}",
            show(poi_as),
            stats::mean(&cs).unwrap_or(f64::NAN),
            stats::mean(&ns).unwrap_or(f64::NAN),
            if no_pain { "none" } else { "some" }
        ),
        poi_as.is_some_and(|i| i.low > 0.5) && no_pain,
    );
    let poi_av = b.two_sample_ci(&npain, &cpain, stats::probability_of_improvement);
    report.criterion(
        "avoidance: the conditioned agent spends fewer probe cycles in pain (P(naive > conditioned) CI above 0.5)",
        format!(
            "P {}; mean pain cycles {:.1} vs naive {:.1}",
            show(poi_av),
            stats::mean(&cpain).unwrap_or(f64::NAN),
            stats::mean(&npain).unwrap_or(f64::NAN)
        ),
        poi_av.is_some_and(|i| i.low > 0.5),
    );
    let fired = col(&|r| f64::from(u8::from(r.first_phobic.phobia_first5)));
    let ps = col(&|r| r.first_phobic.stress_first10);
    let bs = col(&|r| r.before_seeding.stress_first10);
    report.metric("phobia fires on first encounter", "", &fired, b);
    report.metric("AS at the yellow button after seeding", "ES", &ps, b);
    report.metric("AS at the yellow button before seeding", "ES", &bs, b);
    let fci = b.ci(&fired, stats::mean);
    let poi_ph = b.two_sample_ci(&ps, &bs, stats::probability_of_improvement);
    report.criterion(
        "phobia seeding: immediate fear of a never-harmful colour — the phobia fires within 5 cycles of the first encounter (rate CI above 0.5) and AS is higher than before seeding (P CI above 0.5)",
        format!("fires {}; P(AS after > before) {}", show(fci), show(poi_ph)),
        fci.is_some_and(|i| i.low > 0.5) && poi_ph.is_some_and(|i| i.low > 0.5),
    );
    let n = p.safe_encounters;
    let ph_decay: Vec<f64> = results
        .iter()
        .filter(|(_, r)| r.seeded)
        .map(|(_, r)| encounters_to_decay(&r.phobia_if, 1.0, p.measurable_decay) as f64)
        .collect();
    let aq_decay: Vec<f64> = col(&|r| {
        let init = r.acquired_if.first().copied().unwrap_or(0.0);
        if init <= 0.0 {
            f64::NAN
        } else {
            encounters_to_decay(&r.acquired_if[1..], init, p.measurable_decay) as f64
        }
    });
    report.metric(
        "safe encounters to measurable IF decay, phobia (n+1 = never)",
        "encounters",
        &ph_decay,
        b,
    );
    report.metric(
        "safe encounters to measurable IF decay, acquired fear (n+1 = never)",
        "encounters",
        &aq_decay,
        b,
    );
    let ph_last: Vec<f64> = results
        .iter()
        .filter_map(|(_, r)| r.phobia_if.last().copied())
        .collect();
    report.metric("phobia IF after the safe encounters", "IF", &ph_last, b);
    let aq_ratio: Vec<f64> = col(&|r| {
        let init = r.acquired_if.first().copied().unwrap_or(0.0);
        r.acquired_if
            .last()
            .map_or(f64::NAN, |l| if init > 0.0 { l / init } else { f64::NAN })
    });
    report.metric("acquired-fear IF after / before the safe encounters", "", &aq_ratio, b);
    report.metric(
        "pain cycles during the sight encounters",
        "cycles",
        &col(&|r| r.encounter_pain_cycles as f64),
        b,
    );
    let seeded_all = results.iter().all(|(_, r)| r.seeded);
    let never = ph_decay.iter().all(|&v| v > n as f64) && ph_last.iter().all(|&v| v >= 1.0 - 1e-6);
    report.criterion(
        "the phobia does not extinguish: its IF never falls over the safe encounters (every seed)",
        format!(
            "seeded in {}/{} seeds; phobia IF at the end: min {:.4}",
            ph_decay.len(),
            results.len(),
            ph_last.iter().copied().fold(f64::INFINITY, f64::min)
        ),
        seeded_all && never,
    );
    let extinguished: Vec<f64> = aq_decay
        .iter()
        .filter(|v| v.is_finite())
        .map(|&v| f64::from(u8::from(v <= n as f64)))
        .collect();
    let eci = b.ci(&extinguished, stats::mean);
    report.criterion(
        format!(
            "the acquired fear extinguishes: measurable ({:.0}%) IF decay within {n} safe encounters in most seeds (rate CI above 0.5)",
            p.measurable_decay * 100.0
        ),
        format!(
            "rate {}; median encounters {:.1}",
            show(eci),
            stats::median(&aq_decay.iter().copied().filter(|v| v.is_finite()).collect::<Vec<_>>()).unwrap_or(f64::NAN)
        ),
        eci.is_some_and(|i| i.low > 0.5),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let norm = |v: &[f64]| -> Vec<f64> {
            let i = v.first().copied().unwrap_or(1.0);
            v.iter().map(|x| if i > 0.0 { x / i } else { f64::NAN }).collect()
        };
        let ph: Vec<Vec<f64>> = results
            .iter()
            .filter(|(_, r)| r.seeded)
            .map(|(_, r)| {
                let mut v = vec![1.0];
                v.extend(&r.phobia_if);
                v
            })
            .collect();
        let aq: Vec<Vec<f64>> = results.iter().map(|(_, r)| norm(&r.acquired_if)).collect();
        figures::lines(
            &out.join("extinction_if.png"),
            &Axes {
                title: "IF over safe encounters, relative to before (mean, 95% CI); x = 1 is before".into(),
                x: "encounter + 1".into(),
                y: "IF / IF before".into(),
                y_zero: true,
            },
            &[
                figures::mean_band("phobia (non-modifiable)", &ph, b),
                figures::mean_band("acquired fear (pain-tagged associations)", &aq, b),
            ],
        )?;
        let phs: Vec<Vec<f64>> = results.iter().map(|(_, r)| r.phobia_stress.clone()).collect();
        let aqs: Vec<Vec<f64>> = results.iter().map(|(_, r)| r.acquired_stress.clone()).collect();
        figures::lines(
            &out.join("extinction_stress.png"),
            &Axes {
                title: "AS on sight over safe encounters (mean of first 10 cycles, 95% CI)".into(),
                x: "encounter".into(),
                y: "ES of autonomic stress".into(),
                y_zero: true,
            },
            &[
                figures::mean_band("yellow button (phobia)", &phs, b),
                figures::mean_band("pain band sight pose (acquired)", &aqs, b),
            ],
        )?;
    }
    Ok(report)
}
