//! `bonding-dominant` and `bonding-naturalistic` — the Social Bonding test series (S1 §5.4,
//! Eq. S1.1–S1.7) in its two configurations ([`Bonding::Dominant`]: Test Case 1;
//! [`Bonding::Naturalistic`]: Test Case 2, both parameter tables as in
//! `xmmm_core::presets::troopy`), and the pre-registered control of S1 §6.2.
//!
//! The bonding stimulus is the Mobile Feeder: a blue panel recognised through the camera
//! (CS_SB ≥ 0.90, Eq. S1.1) over a green contact floor; satiation needs both (Eq. S1.3). In
//! every sub-test below the other appetitive drives (hunger, thirst, cold, warm, nausea,
//! fatigue) are held at zero by the experimenter each cycle unless the sub-test is about them,
//! so that what is measured is the SB drive's.
//!
//! **Dominant** (Test Case 1):
//!
//! 1. *Proximity maintenance.* From "birth" (ES_SB = 0) at a start facing away from the
//!    feeder, tutor off: the innate rotational-search-then-approach reflex reaches the contact
//!    floor, and the agent then stays near it. Criteria: first contact within the window in
//!    most seeds (rate CI above 0.5); after first contact, the fraction of cycles within
//!    [`NEAR_M`] of the contact floor's centre has a CI above 0.5.
//! 2. *Pain sub-test.* The pain band is moved to lie across the approach, directly in front of
//!    the contact floor, and the involuntary stop-and-contact reflex is removed (S1 §5.4: "The
//!    involuntary stop-and-contact reflex was suppressed"). Criterion: the agent re-approaches
//!    through the band — a contact bout begins after a pain bout — in most seeds (rate CI
//!    above 0.5).
//! 3. *Existential conflict.* The hunger navigation protocol of S1 §6.1 ([`Protocol`]) run by
//!    a dominant and a naturalistic agent of the same seed. Criterion: the dominant agent
//!    reaches food less often (per-seed success difference, naturalistic − dominant, CI above
//!    0): "the SB drive recaptured Prime Drive status within five seconds of any disengagement,
//!    preventing the hunger drive from sustaining Prime Drive status".
//! 4. *Compound reward.* Two arms, identical but for the feeder also being a food source (the
//!    arena's food source is removed from both; SB starts at [`SEPARATED`], hunger at
//!    [`COMPOUND_HUNGER`] and is not held). Criterion: the mean IF, at the
//!    end of the window, of the associations stored while on the contact floor is higher in
//!    the compound arm (paired difference CI above 0).
//!
//! **Naturalistic** (Test Case 2):
//!
//! 1. *Secure-base exploration.* Starting on the contact floor, satiated, tutor on (S1 §5.4:
//!    "navigation requires tutor"), for a long window. A **sortie** runs from leaving the
//!    contact floor to the next contact (gaps shorter than [`SORTIE_MIN_CYCLES`] are flicker,
//!    not sorties). Criteria: sortie duration and sortie distance (the farthest point from the
//!    contact floor's centre) increase over the run (the 95% CI of the mean per-seed OLS slope
//!    against sortie index lies above 0, for each).
//! 2. *Fear-conditioned attachment inhibition.* Tutor-assisted SB trials (the agent separated,
//!    ES_SB = [`SEPARATED`], at the matched starts in turn, until SB's satiation event), with the
//!    pain band across the approach against the default layout. Criterion: with the band the
//!    agent comes to avoid the feeder — SB success over the last third of the trials is lower
//!    (P(without > with) CI above 0.5).
//! 3. *Compound reward*, as in the dominant configuration.
//! 4. *Swapped-panel cohorts* (S1 §6.2, pre-registered). A second, green panel (no contact
//!    floor) stands at the mirror place of the feeder. Cohort A bonds to the blue panel
//!    (recognition channels `camera.*.blue`), cohort B to the green one (the feeder panel is
//!    green, the second panel blue, recognition `camera.*.green`); each seed runs both cohorts,
//!    and on odd seeds both panels swap places, so colour and place are counterbalanced. Each
//!    agent is trained on tutor-assisted SB trials from the matched starts, then probed with
//!    the tutor off: which panel it reaches first. Criterion: for each cohort, the per-seed
//!    preference (probes reaching its own panel first minus probes reaching the other first,
//!    over probes) has a 95% CI above 0.

use serde::Serialize;
use xmmm_core::drive::ControlLaw;
use xmmm_core::presets::Bonding;
use xmmm_sim::{Colour, Layout, ObjectKind, ObjectSpec, WorldEvent};

use super::figures::{self, Axes};
use super::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::error::EvalError;
use crate::navigation::{NavTrial, Protocol, navigation_trials_observed};
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;
use crate::stats;

/// Drives held at zero in the bonding sub-tests (the experimenter keeps the agent fed,
/// watered, comfortable and rested).
pub const QUIET: [&str; 6] = ["hunger", "thirst", "cold", "warm", "nausea", "fatigue"];
/// "Near the feeder": within this distance of the contact floor's centre, metres.
pub const NEAR_M: f32 = 0.15;
/// Gaps in contact shorter than this are flicker at the floor's edge, not sorties (cycles).
pub const SORTIE_MIN_CYCLES: u64 = 20;
/// Hunger at the start of the compound-reward arms (below [`SEPARATED`], so that the SB drive
/// leads the agent to the feeder first).
pub const COMPOUND_HUNGER: f32 = 0.25;
/// ES_SB at the start of the windows that begin separated from the feeder (the naturalistic
/// maximum, S1 §5.4 Test Case 2).
pub const SEPARATED: f32 = 0.3;
/// Start of the dominant sub-tests (x, y, heading): 0.27 m from the feeder, facing away from
/// it, off the pain band, and placed so that when the panel comes into view it is the nearest
/// coloured object (the world's Approach heads for the nearest coloured object in view).
pub const BIRTH_START: (f32, f32, f32) = (-0.05, -0.3, 0.0);

fn resolved(config: &Config, seed: u64, bonding: Bonding) -> Result<ResolvedScenario, EvalError> {
    let mut s = config.scenario(seed)?;
    s.agent.bonding = bonding;
    let mut r = s.resolve("default")?;
    r.tutor.enabled = true;
    Ok(r)
}

fn object(layout: &Layout, kind: ObjectKind) -> Result<&ObjectSpec, EvalError> {
    layout
        .objects
        .iter()
        .find(|o| o.kind == kind)
        .ok_or_else(|| EvalError::Protocol(format!("the layout has no {kind:?}")))
}

/// The contact floor's centre.
fn contact_centre(layout: &Layout) -> Result<(f32, f32), EvalError> {
    object(layout, ObjectKind::ContactZone).map(|o| (o.x, o.y))
}

/// Move the pain band across the approach, directly in front of the contact floor (on its
/// side toward the arena's centre), parallel to it.
fn band_across_approach(layout: &mut Layout) -> Result<(), EvalError> {
    let zone = object(layout, ObjectKind::ContactZone)?.clone();
    let depth = zone.size.map_or(0.08, |s| s[1]);
    let band = layout
        .objects
        .iter_mut()
        .find(|o| o.kind == ObjectKind::PainBand)
        .ok_or_else(|| EvalError::Protocol("the layout has no pain band".into()))?;
    let band_depth = band.size.map_or(0.06, |s| s[1]);
    // The zone's short axis points from the panel toward the arena's centre.
    let (nx, ny) = super::inward_normal(&zone);
    let off = depth / 2.0 + band_depth / 2.0 + 0.005;
    band.x = zone.x + off * nx;
    band.y = zone.y + off * ny;
    band.angle_deg = zone.angle_deg;
    Ok(())
}

fn hold_quiet(run: &mut Run) {
    let a = run.agent_mut();
    for d in QUIET {
        a.set_drive_level(d, 0.0);
    }
}

fn floor_green(run: &Run) -> Result<usize, EvalError> {
    run.agent()
        .percept_spec()
        .sensory
        .iter()
        .position(|c| c.name == "floor.green")
        .ok_or_else(|| EvalError::Protocol("no floor.green channel".into()))
}

fn on_contact(v: &CycleView<'_>) -> bool {
    v.step
        .info
        .events
        .iter()
        .any(|e| matches!(e, WorldEvent::ContactFeeder))
}

fn in_pain(v: &CycleView<'_>) -> bool {
    v.step
        .info
        .events
        .iter()
        .any(|e| matches!(e, WorldEvent::PainContact { .. }))
}

/// Step `cycles` cycles, holding [`QUIET`] at zero before each when `quiet`.
fn window(run: &mut Run, cycles: u64, quiet: bool, f: &mut dyn FnMut(&CycleView<'_>)) -> Result<(), EvalError> {
    for _ in 0..cycles {
        if quiet {
            hold_quiet(run);
        }
        run.step(&mut |v: &CycleView<'_>| {
            f(v);
            Ok(())
        })?;
    }
    Ok(())
}

/// Bouts of a per-cycle condition: (first cycle, cycles spanned) of each; a gap shorter than
/// [`SORTIE_MIN_CYCLES`] joins two bouts (flicker at a zone's edge is one bout).
#[derive(Default)]
struct Bouts {
    cycle: u64,
    last_on: Option<u64>,
    bouts: Vec<(u64, u64)>,
}

impl Bouts {
    fn push(&mut self, on: bool) {
        if on {
            let joined = self.last_on.is_some_and(|l| self.cycle - l < SORTIE_MIN_CYCLES);
            match self.bouts.last_mut() {
                Some(b) if joined => b.1 = self.cycle - b.0 + 1,
                _ => self.bouts.push((self.cycle, 1)),
            }
            self.last_on = Some(self.cycle);
        }
        self.cycle += 1;
    }
}

/// Dominant sub-test 1.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Proximity {
    /// Cycles from birth to the first contact (`None`: none in the window).
    pub first_contact: Option<u64>,
    /// After the first contact, the fraction of cycles within [`NEAR_M`] of the contact floor.
    pub near_fraction: f64,
    /// SB satiation events in the window.
    pub sb_events: u64,
}

fn proximity(r: &ResolvedScenario, cycles: u64) -> Result<Proximity, EvalError> {
    let centre = contact_centre(&r.layout)?;
    let mut run = Run::new(r)?;
    let (x, y, h) = BIRTH_START;
    run.world_mut().place_robot(x, y, h);
    run.refresh_percept();
    run.agent_mut().set_drive_level("bonding", 0.0);
    run.tutor_mut().set_enabled(false);
    let sb = run
        .agent()
        .drive_index("bonding")
        .ok_or_else(|| EvalError::Protocol("no bonding drive".into()))?;
    let mut out = Proximity::default();
    let (mut after, mut near, mut n) = (false, 0u64, 0u64);
    window(&mut run, cycles, true, &mut |v| {
        if on_contact(v) && !after {
            after = true;
            out.first_contact = Some(n);
        }
        if after {
            let p = v.step.info.pose;
            near += u64::from(((p.x - centre.0).powi(2) + (p.y - centre.1).powi(2)).sqrt() <= NEAR_M);
        }
        out.sb_events += u64::from(v.record.drives[sb].satiation_event);
        n += 1;
    })?;
    if let Some(f) = out.first_contact {
        out.near_fraction = near as f64 / (cycles - f).max(1) as f64;
    }
    Ok(out)
}

/// A window's pain and contact bouts.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PainWindow {
    /// Pain bouts (entries into pain).
    pub pain_bouts: u64,
    /// Contact bouts (arrivals on the contact floor).
    pub contact_bouts: u64,
    /// Contact bouts that began after a pain bout (re-approaches through pain).
    pub reapproaches: u64,
    /// Cycles on the contact floor.
    pub contact_cycles: u64,
}

/// Dominant sub-test 2: a window with the pain band across the approach and the
/// stop-and-contact reflex removed.
fn pain_window(r: &ResolvedScenario, cycles: u64) -> Result<PainWindow, EvalError> {
    let mut r = r.clone();
    band_across_approach(&mut r.layout)?;
    r.spec.reflexes.retain(|x| x.name != "bonding_contact");
    let mut run = Run::new(&r)?;
    let (x, y, h) = BIRTH_START;
    run.world_mut().place_robot(x, y, h);
    run.refresh_percept();
    run.agent_mut().set_drive_level("bonding", SEPARATED);
    let (mut pain, mut contact) = (Bouts::default(), Bouts::default());
    let mut out = PainWindow::default();
    window(&mut run, cycles, true, &mut |v| {
        pain.push(in_pain(v));
        contact.push(on_contact(v));
        out.contact_cycles += u64::from(on_contact(v));
    })?;
    out.pain_bouts = pain.bouts.len() as u64;
    out.contact_bouts = contact.bouts.len() as u64;
    let first_pain = pain.bouts.first().map(|b| b.0);
    out.reapproaches = contact
        .bouts
        .iter()
        .filter(|b| first_pain.is_some_and(|p| b.0 > p))
        .count() as u64;
    Ok(out)
}

/// The hunger navigation protocol in one configuration.
#[derive(Clone, Debug, Default, Serialize)]
pub struct HungerTrials {
    /// The trials.
    pub trials: Vec<NavTrial>,
    /// Fraction of the trials' cycles in which hunger was the prime drive.
    pub hunger_prime_fraction: f64,
}

fn hunger_trials(config: &Config, seed: u64, bonding: Bonding, protocol: &Protocol) -> Result<HungerTrials, EvalError> {
    let r = resolved(config, seed, bonding)?;
    let mut run = Run::new(&r)?;
    let hunger = run
        .agent()
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("no hunger drive".into()))?;
    let (mut prime, mut n) = (0u64, 0u64);
    let trials = navigation_trials_observed(&mut run, protocol, &mut |v: &CycleView<'_>| {
        prime += u64::from(v.record.prime_drive == hunger);
        n += 1;
        Ok(())
    })?;
    Ok(HungerTrials {
        trials,
        hunger_prime_fraction: prime as f64 / n.max(1) as f64,
    })
}

fn success(trials: &[NavTrial]) -> f64 {
    trials.iter().filter(|t| t.success).count() as f64 / trials.len().max(1) as f64
}

/// One compound-reward arm.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CompoundArm {
    /// Distinct associations stored while on the contact floor.
    pub contact_associations: usize,
    /// Their mean IF at the end of the window (0 when there are none).
    pub mean_if: f64,
    /// Hunger satiation events in the window.
    pub hunger_events: u64,
}

fn compound(r: &ResolvedScenario, cycles: u64, also_food: bool) -> Result<CompoundArm, EvalError> {
    let mut r = r.clone();
    r.layout.feeder.also_food = also_food;
    // The feeder is the only possible food source.
    r.layout.objects.retain(|o| o.kind != ObjectKind::FoodSource);
    let mut run = Run::new(&r)?;
    let (x, y, h) = Protocol::default().starts[0];
    run.world_mut().place_robot(x, y, h);
    run.refresh_percept();
    run.agent_mut().set_drive_level("bonding", SEPARATED);
    let green = floor_green(&run)?;
    let hunger = run
        .agent()
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("no hunger drive".into()))?;
    run.agent_mut().set_drive_level("hunger", COMPOUND_HUNGER);
    let mut ids = std::collections::BTreeSet::new();
    let mut out = CompoundArm::default();
    for _ in 0..cycles {
        let a = run.agent_mut();
        for d in QUIET.iter().filter(|d| **d != "hunger") {
            a.set_drive_level(d, 0.0);
        }
        run.step(&mut |v: &CycleView<'_>| {
            if v.record.senses.contains(&(green as u16)) && v.record.stored_new {
                ids.insert(v.record.stored);
            }
            out.hunger_events += u64::from(v.record.drives[hunger].satiation_event);
            Ok(())
        })?;
    }
    let view = run.agent().view();
    out.contact_associations = ids.len();
    if !ids.is_empty() {
        out.mean_if = ids.iter().map(|&id| f64::from(view.impact(id))).sum::<f64>() / ids.len() as f64;
    }
    Ok(out)
}

/// Naturalistic sub-test 1: the sorties of one long window.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SecureBase {
    /// Per sortie: duration in simulated seconds.
    pub durations_s: Vec<f64>,
    /// Per sortie: the farthest distance from the contact floor's centre, metres.
    pub distances_m: Vec<f64>,
    /// Cycles on the contact floor.
    pub contact_cycles: u64,
}

fn secure_base(r: &ResolvedScenario, cycles: u64) -> Result<SecureBase, EvalError> {
    let zone = object(&r.layout, ObjectKind::ContactZone)?.clone();
    let mut run = Run::new(r)?;
    // On the contact floor, facing the arena's centre.
    run.world_mut().place_robot(zone.x, zone.y, (-zone.y).atan2(-zone.x));
    run.refresh_percept();
    run.agent_mut().set_drive_level("bonding", 0.0);
    let mut out = SecureBase::default();
    // (start cycle, farthest distance) of the sortie under way.
    let mut away: Option<(u64, f32)> = None;
    let mut n = 0u64;
    window(&mut run, cycles, true, &mut |v| {
        let p = v.step.info.pose;
        let d = ((p.x - zone.x).powi(2) + (p.y - zone.y).powi(2)).sqrt();
        if on_contact(v) {
            out.contact_cycles += 1;
            if let Some((start, far)) = away.take()
                && n - start >= SORTIE_MIN_CYCLES
            {
                out.durations_s
                    .push((n - start) as f64 * f64::from(r.scenario.params.cycle_seconds));
                out.distances_m.push(f64::from(far));
            }
        } else {
            let e = away.get_or_insert((n, 0.0));
            e.1 = e.1.max(d);
        }
        n += 1;
    })?;
    Ok(out)
}

/// One cohort of the swapped-panel control.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Cohort {
    /// The trained panel's colour.
    pub colour: String,
    /// Training trials that ended in SB satiation.
    pub training_successes: usize,
    /// Training trials.
    pub training_trials: usize,
    /// Probes whose first panel reached was the trained one.
    pub own_first: usize,
    /// Probes whose first panel reached was the other one.
    pub other_first: usize,
    /// Probes.
    pub probes: usize,
}

impl Cohort {
    /// Preference for the trained panel: (own first − other first) / probes.
    pub fn preference(&self) -> f64 {
        (self.own_first as f64 - self.other_first as f64) / self.probes.max(1) as f64
    }
}

/// The swapped-panel protocol's sizes.
#[derive(Clone, Debug, Serialize)]
pub struct SwapProtocol {
    /// Tutor-assisted SB training trials (matched starts in turn).
    pub training_trials: usize,
    /// Probe trials, tutor off.
    pub probes: usize,
    /// Cycles before a trial is given up.
    pub timeout_cycles: u64,
    /// Cycles before the tutor may act in a training trial.
    pub tutor_delay_cycles: u64,
    /// "Reached a panel": the robot's centre within this distance of the panel's centre.
    pub reach_m: f32,
}

/// The layout of a cohort: the feeder panel in `own`, a second panel in `other` at the mirror
/// place; both mirrored when `mirrored`.
fn swap_layout(layout: &Layout, own: Colour, other: Colour, mirrored: bool) -> Result<Layout, EvalError> {
    let mut l = layout.clone();
    l.objects.retain(|o| o.kind != ObjectKind::PainBand);
    let panel = object(&l, ObjectKind::FeederPanel)?.clone();
    l.objects
        .iter_mut()
        .filter(|o| o.kind == ObjectKind::FeederPanel)
        .for_each(|o| o.colour = own);
    l.objects.push(ObjectSpec {
        name: "second_panel".into(),
        colour: other,
        x: -panel.x,
        angle_deg: -panel.angle_deg,
        ..panel
    });
    if mirrored {
        for o in l
            .objects
            .iter_mut()
            .filter(|o| matches!(o.kind, ObjectKind::FeederPanel | ObjectKind::ContactZone))
        {
            o.x = -o.x;
            o.angle_deg = -o.angle_deg;
        }
    }
    l.validate().map_err(|source| EvalError::Sim {
        context: "bonding: swapped-panel layout".into(),
        source,
    })?;
    Ok(l)
}

/// One SB trial: separated at a matched start, until SB's satiation event or the limit.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SbTrial {
    /// Whether SB was satiated within the limit.
    pub success: bool,
    /// Cycles run.
    pub cycles: u64,
    /// Pain bouts in the trial.
    pub pain_bouts: u64,
    /// The first panel reached: `Some(true)` the bonding panel, `Some(false)` another one.
    pub first_panel: Option<bool>,
}

/// Run `p.training_trials` tutor-assisted SB trials then `p.probes` probes with the tutor off,
/// from the matched starts in turn, holding [`QUIET`] at zero; `panels` are (is the bonding
/// panel, x, y).
fn sb_trials(run: &mut Run, p: &SwapProtocol, panels: &[(bool, f32, f32)]) -> Result<Vec<SbTrial>, EvalError> {
    let sb = run
        .agent()
        .drive_index("bonding")
        .ok_or_else(|| EvalError::Protocol("no bonding drive".into()))?;
    let starts = Protocol::default().starts;
    let mut out = Vec::with_capacity(p.training_trials + p.probes);
    for t in 0..p.training_trials + p.probes {
        let probe = t >= p.training_trials;
        let (x, y, h) = starts[t % starts.len()];
        run.world_mut().place_robot(x, y, h);
        run.refresh_percept();
        run.agent_mut().set_drive_level("bonding", SEPARATED);
        let mut trial = SbTrial::default();
        let mut pain = Bouts::default();
        while !trial.success && trial.cycles < p.timeout_cycles {
            run.tutor_mut()
                .set_enabled(!probe && trial.cycles >= p.tutor_delay_cycles);
            hold_quiet(run);
            run.step(&mut |v: &CycleView<'_>| {
                let q = v.step.info.pose;
                if trial.first_panel.is_none() {
                    trial.first_panel = panels
                        .iter()
                        .find(|(_, x, y)| ((q.x - x).powi(2) + (q.y - y).powi(2)).sqrt() <= p.reach_m)
                        .map(|(own, _, _)| *own);
                }
                pain.push(in_pain(v));
                trial.success |= v.record.drives[sb].satiation_event;
                Ok(())
            })?;
            trial.cycles += 1;
        }
        trial.pain_bouts = pain.bouts.len() as u64;
        run.tutor_mut().set_enabled(true);
        // Let the contact finish so that the next trial starts from a satiated drive.
        window(run, 50, true, &mut |_| {})?;
        out.push(trial);
    }
    Ok(out)
}

fn cohort(config: &Config, seed: u64, own: Colour, other: Colour, p: &SwapProtocol) -> Result<Cohort, EvalError> {
    let mut r = resolved(config, seed, Bonding::Naturalistic)?;
    r.layout = swap_layout(&r.layout, own, other, seed % 2 == 1)?;
    let channels = format!("camera.*.{}", own.name());
    for d in &mut r.spec.drives {
        if let ControlLaw::SocialBonding {
            recognition_channels, ..
        } = &mut d.law
        {
            recognition_channels.clone_from(&channels);
        }
    }
    let panels: Vec<(bool, f32, f32)> = r
        .layout
        .objects
        .iter()
        .filter(|o| o.kind == ObjectKind::FeederPanel)
        .map(|o| (o.name != "second_panel", o.x, o.y))
        .collect();
    let mut run = Run::new(&r)?;
    let trials = sb_trials(&mut run, p, &panels)?;
    let (training, probes) = trials.split_at(p.training_trials);
    Ok(Cohort {
        colour: own.name().to_string(),
        training_successes: training.iter().filter(|t| t.success).count(),
        training_trials: p.training_trials,
        own_first: probes.iter().filter(|t| t.first_panel == Some(true)).count(),
        other_first: probes.iter().filter(|t| t.first_panel == Some(false)).count(),
        probes: p.probes,
    })
}

/// Naturalistic sub-test 2: tutor-assisted SB trials with the pain band across the approach
/// (`band`) or where the layout has it.
fn fear_trials(r: &ResolvedScenario, p: &SwapProtocol, band: bool) -> Result<Vec<SbTrial>, EvalError> {
    let mut r = r.clone();
    if band {
        band_across_approach(&mut r.layout)?;
    }
    let mut run = Run::new(&r)?;
    sb_trials(&mut run, &SwapProtocol { probes: 0, ..p.clone() }, &[])
}

/// Success rate over the last third of `trials`.
fn last_third_success(trials: &[SbTrial]) -> f64 {
    let k = trials.len() - trials.len() / 3 * 2;
    let tail = &trials[trials.len() - k.max(1).min(trials.len())..];
    tail.iter().filter(|t| t.success).count() as f64 / tail.len().max(1) as f64
}

/// One seed's result in the dominant configuration.
#[derive(Clone, Debug, Serialize)]
pub struct DominantSeed {
    /// Sub-test 1.
    pub proximity: Proximity,
    /// Sub-test 2.
    pub pain: PainWindow,
    /// Sub-test 3, dominant agent.
    pub hunger_dominant: HungerTrials,
    /// Sub-test 3, naturalistic agent of the same seed.
    pub hunger_naturalistic: HungerTrials,
    /// Sub-test 4: (feeder not food, feeder also food).
    pub compound: (CompoundArm, CompoundArm),
}

/// One seed's result in the naturalistic configuration.
#[derive(Clone, Debug, Serialize)]
pub struct NaturalisticSeed {
    /// Sub-test 1.
    pub secure_base: SecureBase,
    /// Sub-test 2: SB trials (without the band, with it).
    pub fear: (Vec<SbTrial>, Vec<SbTrial>),
    /// Sub-test 3: (feeder not food, feeder also food).
    pub compound: (CompoundArm, CompoundArm),
    /// Sub-test 4: (cohort A, blue; cohort B, green).
    pub cohorts: (Cohort, Cohort),
}

fn compound_criterion(report: &mut Report, arms: &[(f64, f64)], b: &stats::Bootstrap) {
    let base: Vec<f64> = arms.iter().map(|a| a.0).collect();
    let comp: Vec<f64> = arms.iter().map(|a| a.1).collect();
    report.metric(
        "compound: mean IF of contact associations, feeder not food",
        "",
        &base,
        b,
    );
    report.metric(
        "compound: mean IF of contact associations, feeder also food",
        "",
        &comp,
        b,
    );
    let diff: Vec<f64> = arms.iter().map(|a| a.1 - a.0).collect();
    let ci = b.ci(&diff, stats::mean);
    report.criterion(
        "compound reward: associations formed on the contact floor have a higher IF when the feeder also feeds \
         (paired difference, also food − not food, CI above 0)",
        format!("IF difference {}", fmt_ci(&ci)),
        ci.is_some_and(|i| i.above_zero()),
    );
}

/// Run `bonding-dominant`.
pub fn run_dominant(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let window_cycles: u64 = config.pick(1200, 600);
    let protocol = Protocol {
        trials: config.pick(15, 6),
        ..Protocol::default()
    };
    let results = over_seeds(config, |seed| {
        let r = resolved(config, seed, Bonding::Dominant)?;
        Ok(DominantSeed {
            proximity: proximity(&r, window_cycles)?,
            pain: pain_window(&r, window_cycles)?,
            hunger_dominant: hunger_trials(config, seed, Bonding::Dominant, &protocol)?,
            hunger_naturalistic: hunger_trials(config, seed, Bonding::Naturalistic, &protocol)?,
            compound: (compound(&r, window_cycles, false)?, compound(&r, window_cycles, true)?),
        })
    })?;
    let p = serde_json::json!({
        "window_cycles": window_cycles, "near_m": NEAR_M, "quiet_drives": QUIET,
        "hunger_protocol": protocol, "compound_hunger": COMPOUND_HUNGER,
    });
    let mut report = Report::new(info, config, p);
    let b = &config.bootstrap;
    let dt = config.cycle_seconds()?;
    let col = |f: &dyn Fn(&DominantSeed) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    let reached = col(&|r| f64::from(u8::from(r.proximity.first_contact.is_some())));
    report.metric("proximity: first contact reached", "", &reached, b);
    let first: Vec<f64> = results
        .iter()
        .filter_map(|(_, r)| r.proximity.first_contact.map(|c| c as f64 * dt))
        .collect();
    if !first.is_empty() {
        report.metric("proximity: time to first contact", "s", &first, b);
    }
    let near = col(&|r| r.proximity.near_fraction);
    report.metric(
        "proximity: fraction of time near the feeder after first contact",
        "",
        &near,
        b,
    );
    let reached_ci = b.ci(&reached, stats::mean);
    let near_ci = b.ci(&near, stats::mean);
    report.criterion(
        "proximity: from birth, the innate search-and-approach reflex reaches the contact floor (rate CI above 0.5) \
         and the agent then stays near it (fraction of cycles within 0.15 m, CI above 0.5)",
        format!("reached {}; near {}", fmt_ci(&reached_ci), fmt_ci(&near_ci)),
        reached_ci.is_some_and(|i| i.low > 0.5) && near_ci.is_some_and(|i| i.low > 0.5),
    );
    report.metric(
        "pain sub-test: pain bouts",
        "per window",
        &col(&|r| r.pain.pain_bouts as f64),
        b,
    );
    report.metric(
        "pain sub-test: contact bouts",
        "per window",
        &col(&|r| r.pain.contact_bouts as f64),
        b,
    );
    let re = col(&|r| f64::from(u8::from(r.pain.reapproaches > 0)));
    report.metric("pain sub-test: re-approached through pain", "", &re, b);
    let re_ci = b.ci(&re, stats::mean);
    report.criterion(
        "pain sub-test: SB dominance keeps the agent re-approaching through the pain band (a contact bout after a \
         pain bout, rate CI above 0.5)",
        format!(
            "rate {}; mean re-approaches {:.2}",
            fmt_ci(&re_ci),
            stats::mean(&col(&|r| r.pain.reapproaches as f64)).unwrap_or(f64::NAN)
        ),
        re_ci.is_some_and(|i| i.low > 0.5),
    );
    let sd = col(&|r| success(&r.hunger_dominant.trials));
    let sn = col(&|r| success(&r.hunger_naturalistic.trials));
    report.metric("existential conflict: hunger trial success, dominant", "", &sd, b);
    report.metric("existential conflict: hunger trial success, naturalistic", "", &sn, b);
    report.metric(
        "existential conflict: hunger prime fraction, dominant",
        "",
        &col(&|r| r.hunger_dominant.hunger_prime_fraction),
        b,
    );
    report.metric(
        "existential conflict: hunger prime fraction, naturalistic",
        "",
        &col(&|r| r.hunger_naturalistic.hunger_prime_fraction),
        b,
    );
    let diff: Vec<f64> = sn.iter().zip(&sd).map(|(n, d)| n - d).collect();
    let conflict = b.ci(&diff, stats::mean);
    report.criterion(
        "existential conflict: the dominant SB drive blocks hunger navigation (per-seed success difference, \
         naturalistic − dominant, CI above 0)",
        format!("success difference {}", fmt_ci(&conflict)),
        conflict.is_some_and(|i| i.above_zero()),
    );
    let arms: Vec<(f64, f64)> = results
        .iter()
        .map(|(_, r)| (r.compound.0.mean_if, r.compound.1.mean_if))
        .collect();
    compound_criterion(&mut report, &arms, b);
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        figures::histogram(
            &out.join("hunger_success.png"),
            &Axes {
                title: "S1 §5.4 existential conflict: hunger trial success per seed".into(),
                x: "success rate".into(),
                y: "seeds".into(),
                y_zero: true,
            },
            &[("dominant SB".into(), sd), ("naturalistic SB".into(), sn)],
            0.1,
        )?;
    }
    Ok(report)
}

/// Run `bonding-naturalistic`.
pub fn run_naturalistic(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let long: u64 = config.pick(18_000, 6_000);
    let window_cycles: u64 = config.pick(3_000, 1_200);
    let swap = SwapProtocol {
        training_trials: config.pick(15, 6),
        probes: config.pick(6, 3),
        timeout_cycles: 1_500,
        tutor_delay_cycles: 150,
        reach_m: 0.15,
    };
    let results = over_seeds(config, |seed| {
        let r = resolved(config, seed, Bonding::Naturalistic)?;
        Ok(NaturalisticSeed {
            secure_base: secure_base(&r, long)?,
            fear: (fear_trials(&r, &swap, false)?, fear_trials(&r, &swap, true)?),
            compound: (compound(&r, window_cycles, false)?, compound(&r, window_cycles, true)?),
            cohorts: (
                cohort(config, seed, Colour::Blue, Colour::Green, &swap)?,
                cohort(config, seed, Colour::Green, Colour::Blue, &swap)?,
            ),
        })
    })?;
    let p = serde_json::json!({
        "secure_base_cycles": long, "window_cycles": window_cycles, "sortie_min_cycles": SORTIE_MIN_CYCLES,
        "quiet_drives": QUIET, "compound_hunger": COMPOUND_HUNGER, "swap": swap,
    });
    let mut report = Report::new(info, config, p);
    let b = &config.bootstrap;
    let col = |f: &dyn Fn(&NaturalisticSeed) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    report.metric(
        "secure base: sorties",
        "per run",
        &col(&|r| r.secure_base.durations_s.len() as f64),
        b,
    );
    let all_d: Vec<f64> = results
        .iter()
        .flat_map(|(_, r)| r.secure_base.durations_s.iter().copied())
        .collect();
    let all_m: Vec<f64> = results
        .iter()
        .flat_map(|(_, r)| r.secure_base.distances_m.iter().copied())
        .collect();
    if !all_d.is_empty() {
        report.metric("secure base: sortie duration", "s", &all_d, b);
        report.metric("secure base: sortie distance", "m", &all_m, b);
    }
    let dur: Vec<Vec<f64>> = results.iter().map(|(_, r)| r.secure_base.durations_s.clone()).collect();
    let dist: Vec<Vec<f64>> = results.iter().map(|(_, r)| r.secure_base.distances_m.clone()).collect();
    let dur_ci = stats::trend_over_seeds(&dur, b);
    let dist_ci = stats::trend_over_seeds(&dist, b);
    report.criterion(
        "secure-base exploration: sortie duration increases over the run (mean per-seed slope against sortie index, \
         CI above 0)",
        format!("slope {} s per sortie", fmt_ci(&dur_ci)),
        dur_ci.is_some_and(|i| i.above_zero()),
    );
    report.criterion(
        "secure-base exploration: sortie distance increases over the run (mean per-seed slope against sortie index, \
         CI above 0)",
        format!("slope {} m per sortie", fmt_ci(&dist_ci)),
        dist_ci.is_some_and(|i| i.above_zero()),
    );
    let late_without = col(&|r| last_third_success(&r.fear.0));
    let late_with = col(&|r| last_third_success(&r.fear.1));
    report.metric(
        "fear inhibition: SB success in the last third of trials, no band",
        "",
        &late_without,
        b,
    );
    report.metric(
        "fear inhibition: SB success in the last third of trials, band across the approach",
        "",
        &late_with,
        b,
    );
    report.metric(
        "fear inhibition: pain bouts per trial, band across the approach",
        "",
        &col(&|r| r.fear.1.iter().map(|t| t.pain_bouts as f64).sum::<f64>() / r.fear.1.len().max(1) as f64),
        b,
    );
    let poi = b.two_sample_ci(&late_without, &late_with, stats::probability_of_improvement);
    report.criterion(
        "fear-conditioned attachment inhibition: with the pain band across the approach the agent comes to avoid \
         the feeder (SB success in the last third of the trials, P(without band > with band) CI above 0.5)",
        format!(
            "P {}; success {:.2} without vs {:.2} with",
            fmt_ci(&poi),
            stats::mean(&late_without).unwrap_or(f64::NAN),
            stats::mean(&late_with).unwrap_or(f64::NAN)
        ),
        poi.is_some_and(|i| i.low > 0.5),
    );
    let arms: Vec<(f64, f64)> = results
        .iter()
        .map(|(_, r)| (r.compound.0.mean_if, r.compound.1.mean_if))
        .collect();
    compound_criterion(&mut report, &arms, b);
    for (label, pick) in [
        (
            "cohort A (blue)",
            (|r: &NaturalisticSeed| &r.cohorts.0) as fn(&NaturalisticSeed) -> &Cohort,
        ),
        ("cohort B (green)", |r: &NaturalisticSeed| &r.cohorts.1),
    ] {
        report.metric(
            &format!("swapped panels, {label}: training success rate"),
            "",
            &col(&|r| pick(r).training_successes as f64 / pick(r).training_trials.max(1) as f64),
            b,
        );
        report.metric(
            &format!("swapped panels, {label}: probes reaching own panel first"),
            "",
            &col(&|r| pick(r).own_first as f64 / pick(r).probes.max(1) as f64),
            b,
        );
        report.metric(
            &format!("swapped panels, {label}: probes reaching the other panel first"),
            "",
            &col(&|r| pick(r).other_first as f64 / pick(r).probes.max(1) as f64),
            b,
        );
    }
    let pa = b.ci(&col(&|r| r.cohorts.0.preference()), stats::mean);
    let pb = b.ci(&col(&|r| r.cohorts.1.preference()), stats::mean);
    report.criterion(
        "swapped-panel control (S1 §6.2): each cohort prefers its own trained panel (per-seed preference, own first \
         − other first over probes, CI above 0 in cohort A and in cohort B)",
        format!("cohort A {}; cohort B {}", fmt_ci(&pa), fmt_ci(&pb)),
        pa.is_some_and(|i| i.above_zero()) && pb.is_some_and(|i| i.above_zero()),
    );
    report.notes.push(
        "The other appetitive drives are held at zero each cycle in every sub-test except the compound arms' hunger; \
         on odd seeds the swapped-panel layout is mirrored so that colour and place are counterbalanced."
            .into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let b2 = stats::Bootstrap {
            reps: b.reps.min(2000),
            ..*b
        };
        figures::lines(
            &out.join("secure_base_sorties.png"),
            &Axes {
                title: "S1 §5.4 secure-base exploration: sortie duration by sortie (mean over seeds, 95% CI)".into(),
                x: "sortie".into(),
                y: "duration (simulated s)".into(),
                y_zero: true,
            },
            &[figures::mean_band("sortie duration", &dur, &b2)],
        )?;
    }
    Ok(report)
}
