//! The higher-order phenomena of Document S3 as experiments: gut feel (S3.3), daydreaming
//! (undirected threading, S0 Eq. 27, 35; S1 §5.4 step 4), sleep dreaming (S3), entertainment and
//! voluntary deprivation (S3.4), and psychopathology as parameter derangement (S3; S2
//! "Psychopathology as Parameter Derangement").
//!
//! S3 calls these "predicted emergent consequences of the five-algorithm architecture": none has
//! a dedicated module in `xmmm-core`. Each experiment therefore sets up the conditions S3 names
//! (experience with food and the pain band, satiation, sleep, homeostasis, deranged
//! parameters), runs the ordinary logic loop, and measures what the paper predicts would
//! emerge. A prediction the core as implemented does not produce is reported as a failing
//! criterion with what was observed, never loosened.
//!
//! This module holds what the five share: the scenario (default Troopy arena, naturalistic
//! bonding switched off, see [`scenario`]), the poses (sight and contact of the pain band, sight of the food, a neutral pose),
//! the experimenter's manipulation of holding the appetitive drives at zero, and the two kinds
//! of experience: tutor-assisted navigation trials to food ([`crate::navigation`]) and pain
//! conditioning at the band (as in `fear`).

pub mod daydreaming;
pub mod entertainment;
pub mod gut_feel;
pub mod psychopathology;
pub mod sleep_dreaming;

use xmmm_core::linking::ThreadingMode;
use xmmm_core::threading::EcbContent;
use xmmm_sim::WorldEvent;

use super::Config;
use crate::error::EvalError;
use crate::navigation::{NavTrial, Protocol, navigation_trials};
use crate::run::{CycleView, Run};
use crate::scenario::ResolvedScenario;

/// The drives the experimenter sets to zero so that no drive pursues anything (every drive
/// but pain, bonding, which [`scenario`] switches off, and the derived ones).
pub const QUIET: [&str; 6] = ["hunger", "thirst", "fatigue", "nausea", "cold", "warm"];

/// Social Bonding's accumulation rate in these experiments: effectively off (ES_SB stays
/// below 1e-4 over a day).
pub const BONDING_OFF_PER_S: f32 = 1e-9;

/// A pose: x, y (metres) and heading (radians).
pub type Pose = (f32, f32, f32);

/// The default scenario at `seed` with `config`'s `--set` settings, tutor on or off, with Social Bonding switched off.
///
/// Bonding is not the subject here: left on, it rises to its naturalistic maximum 0.30 (above
/// θ_act) within minutes and keeps the agent in directed threading toward the feeder. Its
/// accumulation rate is set to [`BONDING_OFF_PER_S`], so no experiment has to hold it down.
pub fn scenario(config: &Config, seed: u64, tutor: bool) -> Result<ResolvedScenario, EvalError> {
    let mut r = config.scenario(seed)?.resolve("default")?;
    r.tutor.enabled = tutor;
    for d in &mut r.spec.drives {
        if let xmmm_core::drive::ControlLaw::SocialBonding { k_dep_per_s, .. } = &mut d.law {
            *k_dep_per_s = BONDING_OFF_PER_S;
        }
    }
    Ok(r)
}

/// The poses the experiments use.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Poses {
    /// Front of the body on the pain band (pain), facing it.
    pub band_contact: Pose,
    /// 0.2 m back from the band on its normal, facing it (sight, no pain).
    pub band_sight: Pose,
    /// 0.2 m from the food's edge toward the arena centre, facing the food.
    pub food_sight: Pose,
    /// The arena centre facing north-east: the food (north-west) and the band (south-east)
    /// are both outside the camera's field of view.
    pub neutral: Pose,
}

/// The poses of the scenario's layout.
pub fn poses(r: &ResolvedScenario) -> Result<Poses, EvalError> {
    let band = r
        .layout
        .objects
        .iter()
        .find(|o| o.name == "pain_band")
        .ok_or_else(|| EvalError::Protocol("the layout has no pain_band".into()))?;
    let food = r
        .layout
        .objects
        .iter()
        .find(|o| o.kind.is_food())
        .ok_or_else(|| EvalError::Protocol("the layout has no food source".into()))?;
    // On the band's normal that points toward the arena's centre, facing it (as in `fear`).
    let at = |d: f32| super::facing_pose(band, d);
    let len = (food.x * food.x + food.y * food.y).sqrt().max(1e-6);
    let u = (-food.x / len, -food.y / len);
    let d = food.radius.unwrap_or(0.05) + 0.2;
    Ok(Poses {
        band_contact: at(0.06),
        band_sight: at(0.2),
        food_sight: (food.x + u.0 * d, food.y + u.1 * d, (-u.1).atan2(-u.0)),
        neutral: (0.0, 0.0, std::f32::consts::FRAC_PI_4),
    })
}

/// Place the robot at `pose` and take the world's percept as the next input.
pub fn place(run: &mut Run, pose: Pose) {
    run.world_mut().place_robot(pose.0, pose.1, pose.2);
    run.refresh_percept();
}

/// Set every drive of [`QUIET`] to zero.
pub fn quiet(run: &mut Run) {
    for d in QUIET {
        run.agent_mut().set_drive_level(d, 0.0);
    }
}

/// The index of drive `name`.
pub fn drive(run: &Run, name: &str) -> Result<usize, EvalError> {
    run.agent()
        .drive_index(name)
        .ok_or_else(|| EvalError::Protocol(format!("the agent has no {name} drive")))
}

/// Food experience: `trials` tutor-assisted navigation trials to food ([`Protocol`] defaults).
pub fn train_food(run: &mut Run, trials: usize) -> Result<Vec<NavTrial>, EvalError> {
    let protocol = Protocol {
        trials,
        ..Protocol::default()
    };
    navigation_trials(run, &protocol)
}

/// Pain experience: `trials` placements at the band-contact pose with the drives quiet, each
/// followed by `cycles` cycles (the withdrawal reflex takes the robot off). Returns the cycles
/// with pain.
pub fn condition_pain(run: &mut Run, poses: &Poses, trials: usize, cycles: u64) -> Result<u64, EvalError> {
    let mut pain = 0;
    for _ in 0..trials {
        place(run, poses.band_contact);
        quiet(run);
        run.run(cycles, &mut |v: &CycleView<'_>| {
            pain += u64::from(is_pain(v));
            Ok(())
        })?;
    }
    Ok(pain)
}

/// Whether the world reported pain contact this cycle.
pub fn is_pain(v: &CycleView<'_>) -> bool {
    v.step
        .info
        .events
        .iter()
        .any(|e| matches!(e, WorldEvent::PainContact { .. }))
}

/// Whether the cycle was in undirected threading with a recalled association in the ECB.
pub fn undirected_recall(v: &CycleView<'_>) -> Option<xmmm_core::AssociationId> {
    match (v.record.mode, v.record.ecb) {
        (ThreadingMode::Undirected, EcbContent::Recalled(id)) => Some(id),
        _ => None,
    }
}

/// The mean of `v`, NaN when empty.
pub fn mean_or_nan(v: &[f64]) -> f64 {
    crate::stats::mean(v).unwrap_or(f64::NAN)
}

/// The fraction of `flags` that hold, as 0/1 values (for a rate CI).
pub fn as_rate(flags: impl IntoIterator<Item = bool>) -> Vec<f64> {
    flags.into_iter().map(|b| f64::from(u8::from(b))).collect()
}
