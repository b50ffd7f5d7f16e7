//! The Drive Algorithm (S0 M2): homeostatic and allostatic control loops producing the
//! normalised error signals ES_i(t).
//!
//! Each drive has a [`ControlLaw`] that says how its control variable CV_i moves and how ES_i
//! follows from it:
//!
//! - [`ControlLaw::Level`]: CV is a body channel read directly (pain, temperature), ES by S0 Eq. 1;
//! - [`ControlLaw::Proxy`]: a time-based proxy homeostat whose CV rises with time and falls with
//!   intake (Troopy's hunger, S1 §3), with the gustatory delay of S2 §1.1.1;
//! - [`ControlLaw::MultiVariable`]: several CVs combined by the weighted sum of S0 Eq. 2 (thirst);
//! - [`ControlLaw::Integrator`]: a CV integrating an input and recovering (fatigue, nausea);
//! - [`ControlLaw::SocialBonding`]: S1.2–S1.3, linear accumulation during absence and exponential
//!   satiation on recognition and contact;
//! - [`ControlLaw::AutonomicStress`], [`ControlLaw::Anger`], [`ControlLaw::Fear`]: the coupled
//!   Autonomic Stress drive (S0 Eq. 3 / Eq. 29) and the derived drives of Eq. 4–5.
//!
//! Suppressive inter-drive coupling (M2.5-i) is applied after every drive's own ES is known.
//! Raw CVs never leave this module: the executive sees only the emotions built from ES
//! (the Epistemic Isolation Principle).

use serde::{Deserialize, Serialize};

use crate::error::SpecError;
use crate::params::{Params, StressCoupling};
use crate::world::PerceptSpec;

/// Homeostatic drives change only through their CVs; allostatic drives also through recall
/// (S0 M2.2). Allostatic drives win Prime Drive ties (S0 M8.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveClass {
    /// Changed only by physical CV changes.
    Homeostatic,
    /// Also changed by recalled associations.
    Allostatic,
}

/// Which side of the set-point counts as error for a [`ControlLaw::Level`] drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// |CV − SP| (S0 Eq. 1 as written).
    #[default]
    Both,
    /// Only CV below SP is error (cold).
    Below,
    /// Only CV above SP is error (warm).
    Above,
}

/// One control variable of a multi-variable drive (S0 Eq. 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    /// Name of the component (for example `osmolality`).
    pub name: String,
    /// Weight w in Eq. 2; the weights of a drive sum to 1.
    pub weight: f32,
    /// Rise of the normalised CV per second of deprivation.
    pub rise_per_s: f32,
    /// Fall of the normalised CV per second at full intake.
    pub intake_per_s: f32,
}

/// How a drive's control variable evolves and maps to ES (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControlLaw {
    /// CV is the body channel `channel`; ES = |CV − SP| / CV_max (S0 Eq. 1), one-sided if `side` says so.
    Level {
        /// Body channel name.
        channel: String,
        /// Set-point SP.
        set_point: f32,
        /// Normalisation CV_max.
        cv_max: f32,
        /// Which side of SP is error.
        #[serde(default)]
        side: Side,
    },
    /// A time-based proxy homeostat (S1 §3): CV rises by `rise_per_s`, falls by
    /// `intake_per_s` × the intake channel, and holds for the gustatory delay after intake
    /// ends (S2 §1.1.1). ES = CV.
    Proxy {
        /// Body channel carrying intake in [0, 1].
        intake_channel: String,
        /// Rise of CV per second.
        rise_per_s: f32,
        /// Fall of CV per second at full intake.
        intake_per_s: f32,
        /// Seconds CV holds after intake ends before it rises again.
        gustatory_delay_s: f32,
    },
    /// Several proxy CVs combined by the weighted sum of S0 Eq. 2, sharing one intake channel
    /// and one gustatory delay.
    MultiVariable {
        /// Body channel carrying intake in [0, 1].
        intake_channel: String,
        /// The components and their weights.
        components: Vec<Component>,
        /// Seconds the CVs hold after intake ends.
        gustatory_delay_s: f32,
    },
    /// CV integrates `input_per_s` × input, recovers by `recovery_per_s` × recovery channel,
    /// and decays exponentially at `decay_per_s`. ES = CV.
    Integrator {
        /// Body channel that raises CV.
        input_channel: String,
        /// Gain of the input per second.
        input_per_s: f32,
        /// Body channel that lowers CV, if any.
        #[serde(default)]
        recovery_channel: Option<String>,
        /// Gain of the recovery per second.
        #[serde(default)]
        recovery_per_s: f32,
        /// Exponential decay rate per second.
        #[serde(default)]
        decay_per_s: f32,
    },
    /// The Social Bonding drive (S1.1–S1.3).
    SocialBonding {
        /// Sensory channels (a `*` pattern) whose maximum is CS_SB, the recognition of the
        /// bonding stimulus (S1.1).
        recognition_channels: String,
        /// θ_CS: recognition threshold (S1.1: 0.90).
        theta_cs: f32,
        /// Sensory channel that signals contact (the green floor panel).
        contact_channel: String,
        /// κ_dep: ES per second of absence (S1.2).
        k_dep_per_s: f32,
        /// Largest ES_SB (S1 configurations: 1.0 or 0.30).
        max_es: f32,
        /// κ_sat: exponential satiation rate per second (S1.3).
        k_sat_per_s: f32,
    },
    /// The Autonomic Stress drive, coupled to every other drive and to recall (S0 Eq. 3 / 29).
    AutonomicStress,
    /// Anger, derived from ES_AS (S0 Eq. 4).
    Anger,
    /// Acute fear, derived from ES_AS (S0 Eq. 5).
    Fear,
}

/// One drive of an agent.
///
/// No `deny_unknown_fields` here: serde cannot combine it with the flattened `law` (it rejects
/// the law's own keys, so no spec would deserialise). Unknown keys are still rejected, by
/// [`ControlLaw`], which receives every key this struct does not know (except for the unit
/// laws, which serde lets ignore extra keys).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriveSpec {
    /// Unique name (`hunger`, `thirst`, `pain_front`, …).
    pub name: String,
    /// Homeostatic or allostatic.
    pub class: DriveClass,
    /// Body Map region the drive's emotions are felt at (S0 M3.4).
    pub region: String,
    /// The control law.
    #[serde(flatten)]
    pub law: ControlLaw,
    /// Coupling weight w_i onto Autonomic Stress; `None` takes `Params::stress_weight`.
    #[serde(default)]
    pub stress_weight: Option<f32>,
    /// The maximum rate of ES reduction per second (the denominator of S0 Eq. 7); `None`
    /// derives it from the control law.
    #[serde(default)]
    pub es_rate_max_per_s: Option<f32>,
    /// CV at birth.
    #[serde(default)]
    pub initial_cv: f32,
}

/// Suppressive coupling from drive `from` onto drive `to` (S0 M2.5-i):
/// ES_to ← ES_to · (1 − α · ES_from).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    /// The inhibiting drive.
    pub from: String,
    /// The inhibited drive.
    pub to: String,
    /// α_ij ∈ [0, 1].
    pub alpha: f32,
}

/// A drive with its channels resolved to indices and its rates in per-cycle units.
#[derive(Clone, Debug)]
pub(crate) struct Drive {
    pub(crate) law: Law,
    pub(crate) stress_weight: f32,
    /// Maximum ES reduction per cycle (S0 Eq. 7 denominator).
    pub(crate) es_dot_max: f32,
}

#[derive(Clone, Debug)]
pub(crate) enum Law {
    Level {
        channel: usize,
        set_point: f32,
        cv_max: f32,
        side: Side,
    },
    Proxy {
        intake: usize,
        rise: f32,
        fall: f32,
        delay_cycles: u32,
    },
    Multi {
        intake: usize,
        weights: Vec<f32>,
        rise: Vec<f32>,
        fall: Vec<f32>,
        delay_cycles: u32,
    },
    Integrator {
        input: usize,
        gain: f32,
        recovery: Option<usize>,
        recovery_gain: f32,
        decay: f32,
    },
    Bonding {
        recognition: Vec<usize>,
        theta_cs: f32,
        contact: usize,
        k_dep: f32,
        max_es: f32,
        k_sat: f32,
        dt: f32,
    },
    Stress,
    Anger,
    Fear,
}

/// The evolving state of one drive: what a checkpoint must keep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriveState {
    /// Control variables (one, or one per component of a multi-variable drive).
    pub cv: Vec<f32>,
    /// ES(t).
    pub es: f32,
    /// ES(t − 1).
    pub es_prev: f32,
    /// dES/dt at t − 1 (for S0 Eq. 28).
    pub des_prev: f32,
    /// Cycles of gustatory delay left.
    pub hold_cycles: u32,
    /// Social bonding: seconds of absence t_abs (S1.2).
    pub absence_s: f32,
    /// Social bonding: recognition CS_SB this cycle.
    pub recognition: f32,
}

/// Indices of the derived drives, when present.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct DerivedIndex {
    pub(crate) stress: Option<usize>,
    pub(crate) anger: Option<usize>,
    pub(crate) fear: Option<usize>,
}

fn channel(spec: &PerceptSpec, drive: &str, key: &'static str, name: &str, sensory: bool) -> Result<usize, SpecError> {
    let found = if sensory {
        spec.sensory_index(name)
    } else {
        spec.body_index(name)
    };
    found.ok_or_else(|| SpecError::UnknownChannel {
        drive: drive.to_string(),
        key,
        channel: name.to_string(),
        kind: if sensory { "sensory" } else { "body" },
    })
}

fn positive(drive: &str, key: &'static str, v: f32, allow_zero: bool) -> Result<f32, SpecError> {
    if v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0)) {
        Ok(v)
    } else {
        Err(SpecError::BadValue {
            owner: drive.to_string(),
            key,
            value: v,
            allowed: if allow_zero {
                "a finite value ≥ 0"
            } else {
                "a finite value > 0"
            },
        })
    }
}

/// `*` wildcard match of a channel name against a pattern.
pub fn matches_pattern(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || !name.ends_with(last) || name.len() < first.len() + last.len() {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for part in &parts[1..parts.len() - 1] {
        match rest.find(part) {
            Some(at) => rest = &rest[at + part.len()..],
            None => return false,
        }
    }
    true
}

impl Drive {
    /// Resolve a drive against the world's channels.
    pub(crate) fn resolve(d: &DriveSpec, spec: &PerceptSpec, params: &Params) -> Result<Self, SpecError> {
        let dt = params.cycle_seconds;
        let n = d.name.as_str();
        let delay =
            |s: f32| -> Result<u32, SpecError> { Ok((positive(n, "gustatory_delay_s", s, true)? / dt).round() as u32) };
        let (law, default_rate_per_s) = match &d.law {
            ControlLaw::Level {
                channel: c,
                set_point,
                cv_max,
                side,
            } => {
                positive(n, "cv_max", *cv_max, false)?;
                let law = Law::Level {
                    channel: channel(spec, n, "channel", c, false)?,
                    set_point: *set_point,
                    cv_max: *cv_max,
                    side: *side,
                };
                // Removing the stimulus can clear a level drive within one cycle.
                (law, 1.0 / dt)
            }
            ControlLaw::Proxy {
                intake_channel,
                rise_per_s,
                intake_per_s,
                gustatory_delay_s,
            } => {
                let law = Law::Proxy {
                    intake: channel(spec, n, "intake_channel", intake_channel, false)?,
                    rise: positive(n, "rise_per_s", *rise_per_s, true)? * dt,
                    fall: positive(n, "intake_per_s", *intake_per_s, false)? * dt,
                    delay_cycles: delay(*gustatory_delay_s)?,
                };
                (law, *intake_per_s)
            }
            ControlLaw::MultiVariable {
                intake_channel,
                components,
                gustatory_delay_s,
            } => {
                let total: f32 = components.iter().map(|c| c.weight).sum();
                if components.is_empty() || (total - 1.0).abs() > 1e-3 {
                    return Err(SpecError::BadValue {
                        owner: n.to_string(),
                        key: "components.weight",
                        value: total,
                        allowed: "weights summing to 1 (S0 Eq. 2)",
                    });
                }
                let mut rise = Vec::new();
                let mut fall = Vec::new();
                for c in components {
                    positive(n, "components.weight", c.weight, true)?;
                    rise.push(positive(n, "components.rise_per_s", c.rise_per_s, true)? * dt);
                    fall.push(positive(n, "components.intake_per_s", c.intake_per_s, false)? * dt);
                }
                let rate = components.iter().map(|c| c.weight * c.intake_per_s).sum();
                let law = Law::Multi {
                    intake: channel(spec, n, "intake_channel", intake_channel, false)?,
                    weights: components.iter().map(|c| c.weight).collect(),
                    rise,
                    fall,
                    delay_cycles: delay(*gustatory_delay_s)?,
                };
                (law, rate)
            }
            ControlLaw::Integrator {
                input_channel,
                input_per_s,
                recovery_channel,
                recovery_per_s,
                decay_per_s,
            } => {
                let law = Law::Integrator {
                    input: channel(spec, n, "input_channel", input_channel, false)?,
                    gain: positive(n, "input_per_s", *input_per_s, true)? * dt,
                    recovery: match recovery_channel {
                        Some(c) => Some(channel(spec, n, "recovery_channel", c, false)?),
                        None => None,
                    },
                    recovery_gain: positive(n, "recovery_per_s", *recovery_per_s, true)? * dt,
                    decay: positive(n, "decay_per_s", *decay_per_s, true)? * dt,
                };
                (law, (*recovery_per_s + *decay_per_s).max(1e-3))
            }
            ControlLaw::SocialBonding {
                recognition_channels,
                theta_cs,
                contact_channel,
                k_dep_per_s,
                max_es,
                k_sat_per_s,
            } => {
                let recognition: Vec<usize> = spec
                    .sensory
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| matches_pattern(recognition_channels, &c.name))
                    .map(|(i, _)| i)
                    .collect();
                if recognition.is_empty() {
                    return Err(SpecError::UnknownChannel {
                        drive: n.to_string(),
                        key: "recognition_channels",
                        channel: recognition_channels.clone(),
                        kind: "sensory",
                    });
                }
                let law = Law::Bonding {
                    recognition,
                    theta_cs: *theta_cs,
                    contact: channel(spec, n, "contact_channel", contact_channel, true)?,
                    k_dep: positive(n, "k_dep_per_s", *k_dep_per_s, false)?,
                    max_es: positive(n, "max_es", *max_es, false)?.min(1.0),
                    k_sat: positive(n, "k_sat_per_s", *k_sat_per_s, false)?,
                    dt,
                };
                (law, k_sat_per_s * max_es)
            }
            ControlLaw::AutonomicStress => (Law::Stress, 0.5 / dt),
            ControlLaw::Anger => (Law::Anger, 1.0 / dt),
            ControlLaw::Fear => (Law::Fear, 1.0 / dt),
        };
        let rate = positive(
            n,
            "es_rate_max_per_s",
            d.es_rate_max_per_s.unwrap_or(default_rate_per_s),
            false,
        )?;
        let stress_weight = d.stress_weight.unwrap_or(params.stress_weight);
        if !(0.0..=1.0).contains(&stress_weight) {
            return Err(SpecError::BadValue {
                owner: n.to_string(),
                key: "stress_weight",
                value: stress_weight,
                allowed: "a value in [0, 1]",
            });
        }
        Ok(Drive {
            law,
            stress_weight,
            es_dot_max: (rate * dt).max(1e-6),
        })
    }

    /// Whether ES of this drive is computed after gut feel (AS, anger, fear).
    pub(crate) fn is_derived(&self) -> bool {
        matches!(self.law, Law::Stress | Law::Anger | Law::Fear)
    }

    /// A fresh state for this drive at birth.
    pub(crate) fn initial_state(&self, initial_cv: f32) -> DriveState {
        let cv = match &self.law {
            Law::Multi { weights, .. } => vec![initial_cv; weights.len()],
            _ => vec![initial_cv],
        };
        let mut s = DriveState {
            cv,
            es: 0.0,
            es_prev: 0.0,
            des_prev: 0.0,
            hold_cycles: 0,
            absence_s: 0.0,
            recognition: 0.0,
        };
        s.es = self.es_of_cv(&s);
        s.es_prev = s.es;
        s
    }

    fn es_of_cv(&self, s: &DriveState) -> f32 {
        match &self.law {
            Law::Multi { weights, .. } => weights.iter().zip(&s.cv).map(|(w, c)| w * c).sum(),
            Law::Level { .. } | Law::Bonding { .. } | Law::Stress | Law::Anger | Law::Fear => s.es,
            _ => s.cv[0],
        }
        .clamp(0.0, 1.0)
    }

    /// Advance a non-derived drive by one cycle and set its raw ES (before coupling).
    pub(crate) fn update(&self, s: &mut DriveState, body: &[f32], sensory: &[f32]) {
        match &self.law {
            Law::Level {
                channel,
                set_point,
                cv_max,
                side,
            } => {
                let cv = body[*channel];
                s.cv[0] = cv;
                let dev = match side {
                    Side::Both => (cv - set_point).abs(),
                    Side::Below => (set_point - cv).max(0.0),
                    Side::Above => (cv - set_point).max(0.0),
                };
                s.es = (dev / cv_max).clamp(0.0, 1.0); // S0 Eq. 1
            }
            Law::Proxy {
                intake,
                rise,
                fall,
                delay_cycles,
            } => {
                let take = body[*intake].clamp(0.0, 1.0);
                step_proxy(&mut s.cv[0], &mut s.hold_cycles, take, *rise, *fall, *delay_cycles);
                s.es = s.cv[0];
            }
            Law::Multi {
                intake,
                weights,
                rise,
                fall,
                delay_cycles,
            } => {
                let take = body[*intake].clamp(0.0, 1.0);
                let mut hold = s.hold_cycles;
                for k in 0..weights.len() {
                    let mut h = s.hold_cycles;
                    step_proxy(&mut s.cv[k], &mut h, take, rise[k], fall[k], *delay_cycles);
                    hold = h;
                }
                s.hold_cycles = hold;
                s.es = self.es_of_cv(s); // S0 Eq. 2
            }
            Law::Integrator {
                input,
                gain,
                recovery,
                recovery_gain,
                decay,
            } => {
                let up = gain * body[*input].clamp(0.0, 1.0);
                let down = recovery.map_or(0.0, |r| recovery_gain * body[r].clamp(0.0, 1.0));
                let cv = &mut s.cv[0];
                *cv = (*cv + up - down - decay * *cv).clamp(0.0, 1.0);
                s.es = *cv;
            }
            Law::Bonding {
                recognition,
                theta_cs,
                contact,
                k_dep,
                max_es,
                k_sat,
                dt,
            } => {
                let cs_sb = recognition.iter().map(|&i| sensory[i]).fold(0.0, f32::max);
                s.recognition = cs_sb;
                if cs_sb >= *theta_cs && sensory[*contact] >= 0.5 {
                    // S1.3: exponential satiation on recognition and contact.
                    s.es = (s.es * (1.0 - k_sat * dt)).max(0.0);
                    s.absence_s = s.es / k_dep;
                } else {
                    // S1.2: linear accumulation with absence time.
                    s.absence_s += dt;
                    s.es = (k_dep * s.absence_s).min(*max_es);
                }
                s.cv[0] = s.es;
            }
            Law::Stress | Law::Anger | Law::Fear => {}
        }
    }
}

/// One cycle of a proxy CV: fall with intake, hold during the gustatory delay, else rise.
fn step_proxy(cv: &mut f32, hold: &mut u32, take: f32, rise: f32, fall: f32, delay: u32) {
    if take > 0.0 {
        *cv -= take * fall;
        *hold = delay;
    } else if *hold > 0 {
        *hold -= 1;
    } else {
        *cv += rise;
    }
    *cv = cv.clamp(0.0, 1.0);
}

/// The drive term of the Autonomic Stress error signal: S0 Eq. 3 (max) or Eq. 29 (weighted sum
/// with weights normalised to sum to 1), over every non-derived drive's ES.
pub(crate) fn stress_drive_term(drives: &[Drive], states: &[DriveState], coupling: StressCoupling) -> f32 {
    let pairs = drives.iter().zip(states).filter(|(d, _)| !d.is_derived());
    match coupling {
        StressCoupling::Max => pairs.map(|(d, s)| d.stress_weight * s.es).fold(0.0, f32::max),
        StressCoupling::WeightedSum => {
            let (mut num, mut den) = (0.0, 0.0);
            for (d, s) in pairs {
                num += d.stress_weight * s.es;
                den += d.stress_weight;
            }
            if den > 0.0 { num / den } else { 0.0 }
        }
    }
}

/// S0 Eq. 3 / Eq. 29: ES_AS = clip₀¹(drive term + gain · recalled stress). The recalled stress
/// is −GF: negative gut feel (aversive memories) raises stress, positive gut feel relieves it.
pub fn autonomic_stress(drive_term: f32, gut_feel: f32, recall_gain: f32) -> f32 {
    (drive_term - recall_gain * gut_feel).clamp(0.0, 1.0)
}

/// S0 Eq. 4: ES_anger = min(2·ES_AS, 1) · 1[ES_AS < 0.5].
pub fn anger(es_as: f32) -> f32 {
    if es_as < 0.5 { (2.0 * es_as).min(1.0) } else { 0.0 }
}

/// S0 Eq. 5: ES_fear = min(2·(ES_AS − 0.5), 1) · 1[ES_AS ≥ 0.5].
pub fn fear(es_as: f32) -> f32 {
    if es_as >= 0.5 {
        (2.0 * (es_as - 0.5)).min(1.0)
    } else {
        0.0
    }
}

/// S0 M2.5-i: ES_i ← ES_i · (1 − α_ij · ES_j).
pub fn suppress(es_i: f32, alpha_ij: f32, es_j: f32) -> f32 {
    (es_i * (1.0 - alpha_ij * es_j)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{ChannelSpec, Modality};

    #[test]
    fn drive_spec_round_trips_through_json_and_rejects_unknown_keys() {
        let spec = crate::presets::troopy(crate::presets::Bonding::Naturalistic);
        for d in &spec.drives {
            let text = serde_json::to_string(d).unwrap();
            let back: DriveSpec = serde_json::from_str(&text).unwrap();
            assert_eq!(&back, d);
            // FIXME: serde lets a unit law (`autonomic_stress`, `anger`, `fear`) ignore extra
            // keys even under `deny_unknown_fields`; laws with fields reject them.
            let unit = matches!(
                d.law,
                ControlLaw::AutonomicStress | ControlLaw::Anger | ControlLaw::Fear
            );
            let bad = text.replacen('{', "{\"colour\":1,", 1);
            assert_eq!(serde_json::from_str::<DriveSpec>(&bad).is_err(), !unit, "{bad}");
        }
    }

    fn spec() -> PerceptSpec {
        PerceptSpec {
            sensory: vec![
                ChannelSpec::new("camera.0.blue", "blue", Modality::Visual, "eyes"),
                ChannelSpec::new("camera.1.blue", "blue", Modality::Visual, "eyes"),
                ChannelSpec::new("floor.green", "green floor", Modality::Tactile, "underside"),
            ],
            body: vec![
                ChannelSpec::new("body.intake.food", "food", Modality::Interoceptive, "gut"),
                ChannelSpec::new("body.nociception.front", "pain", Modality::Nociceptive, "front"),
            ],
        }
    }

    fn resolve(law: ControlLaw) -> Drive {
        let d = DriveSpec {
            name: "d".into(),
            class: DriveClass::Homeostatic,
            region: "gut".into(),
            law,
            stress_weight: None,
            es_rate_max_per_s: None,
            initial_cv: 0.0,
        };
        Drive::resolve(&d, &spec(), &Params::default()).unwrap()
    }

    #[test]
    fn eq1_error_signal_is_normalised_deviation_clipped() {
        let d = resolve(ControlLaw::Level {
            channel: "body.nociception.front".into(),
            set_point: 0.2,
            cv_max: 0.5,
            side: Side::Both,
        });
        let mut s = d.initial_state(0.0);
        d.update(&mut s, &[0.0, 0.45], &[0.0; 3]);
        assert!((s.es - 0.5).abs() < 1e-6, "|0.45 − 0.2| / 0.5 = 0.5, got {}", s.es);
        d.update(&mut s, &[0.0, 0.0], &[0.0; 3]);
        assert!((s.es - 0.4).abs() < 1e-6, "|0 − 0.2| / 0.5 = 0.4");
        d.update(&mut s, &[0.0, 1.0], &[0.0; 3]);
        assert_eq!(s.es, 1.0, "|1 − 0.2| / 0.5 = 1.6 clips to 1");
    }

    #[test]
    fn eq1_one_sided_level_drive() {
        let d = resolve(ControlLaw::Level {
            channel: "body.nociception.front".into(),
            set_point: 0.5,
            cv_max: 0.5,
            side: Side::Below,
        });
        let mut s = d.initial_state(0.0);
        d.update(&mut s, &[0.0, 0.9], &[0.0; 3]);
        assert_eq!(s.es, 0.0, "above the set-point is no error for a Below drive");
        d.update(&mut s, &[0.0, 0.1], &[0.0; 3]);
        assert!((s.es - 0.8).abs() < 1e-6);
    }

    #[test]
    fn eq2_multi_variable_drive_is_weighted_sum() {
        let d = resolve(ControlLaw::MultiVariable {
            intake_channel: "body.intake.food".into(),
            components: vec![
                Component {
                    name: "o".into(),
                    weight: 0.5,
                    rise_per_s: 1.0,
                    intake_per_s: 1.0,
                },
                Component {
                    name: "v".into(),
                    weight: 0.3,
                    rise_per_s: 0.5,
                    intake_per_s: 1.0,
                },
                Component {
                    name: "a".into(),
                    weight: 0.2,
                    rise_per_s: 0.0,
                    intake_per_s: 1.0,
                },
            ],
            gustatory_delay_s: 0.0,
        });
        let mut s = d.initial_state(0.0);
        d.update(&mut s, &[0.0, 0.0], &[0.0; 3]);
        // one cycle of 0.1 s: CVs (0.1, 0.05, 0) → ES = 0.5·0.1 + 0.3·0.05 + 0.2·0 = 0.065
        assert!((s.es - 0.065).abs() < 1e-6, "{}", s.es);
    }

    #[test]
    fn weights_not_summing_to_one_are_rejected() {
        let d = DriveSpec {
            name: "thirst".into(),
            class: DriveClass::Homeostatic,
            region: "throat".into(),
            law: ControlLaw::MultiVariable {
                intake_channel: "body.intake.food".into(),
                components: vec![Component {
                    name: "o".into(),
                    weight: 0.7,
                    rise_per_s: 1.0,
                    intake_per_s: 1.0,
                }],
                gustatory_delay_s: 0.0,
            },
            stress_weight: None,
            es_rate_max_per_s: None,
            initial_cv: 0.0,
        };
        let err = Drive::resolve(&d, &spec(), &Params::default()).unwrap_err();
        assert!(
            err.to_string().contains("thirst") && err.to_string().contains("summing to 1"),
            "{err}"
        );
    }

    #[test]
    fn unknown_channel_is_named() {
        let d = DriveSpec {
            name: "hunger".into(),
            class: DriveClass::Homeostatic,
            region: "gut".into(),
            law: ControlLaw::Proxy {
                intake_channel: "body.intake.fod".into(),
                rise_per_s: 0.01,
                intake_per_s: 0.2,
                gustatory_delay_s: 0.0,
            },
            stress_weight: None,
            es_rate_max_per_s: None,
            initial_cv: 0.0,
        };
        let err = Drive::resolve(&d, &spec(), &Params::default()).unwrap_err().to_string();
        assert!(err.contains("hunger") && err.contains("body.intake.fod"), "{err}");
    }

    #[test]
    fn proxy_rises_with_time_falls_with_intake_and_holds_for_gustatory_delay() {
        let d = resolve(ControlLaw::Proxy {
            intake_channel: "body.intake.food".into(),
            rise_per_s: 0.1,
            intake_per_s: 1.0,
            gustatory_delay_s: 0.3,
        });
        let mut s = d.initial_state(0.5);
        d.update(&mut s, &[0.0, 0.0], &[0.0; 3]);
        assert!((s.es - 0.51).abs() < 1e-6);
        d.update(&mut s, &[1.0, 0.0], &[0.0; 3]);
        assert!((s.es - 0.41).abs() < 1e-6);
        for _ in 0..3 {
            d.update(&mut s, &[0.0, 0.0], &[0.0; 3]);
            assert!((s.es - 0.41).abs() < 1e-6, "holds for 3 cycles of gustatory delay");
        }
        d.update(&mut s, &[0.0, 0.0], &[0.0; 3]);
        assert!((s.es - 0.42).abs() < 1e-6, "rises again after the delay");
    }

    #[test]
    fn social_bonding_accumulates_linearly_and_satiates_exponentially() {
        let d = resolve(ControlLaw::SocialBonding {
            recognition_channels: "camera.*.blue".into(),
            theta_cs: 0.9,
            contact_channel: "floor.green".into(),
            k_dep_per_s: 0.2,
            max_es: 1.0,
            k_sat_per_s: 1.0,
        });
        let mut s = d.initial_state(0.0);
        for _ in 0..25 {
            d.update(&mut s, &[0.0, 0.0], &[0.0, 0.0, 0.0]);
        }
        // S1.2: ES = min(1, 0.2 · 2.5 s) = 0.5
        assert!((s.es - 0.5).abs() < 1e-4, "{}", s.es);
        for _ in 0..100 {
            d.update(&mut s, &[0.0, 0.0], &[0.0, 0.0, 0.0]);
        }
        assert_eq!(s.es, 1.0, "reaches 1 within 5 s and clips");
        // Recognised (0.95 ≥ 0.9) but no contact: still deprivation.
        d.update(&mut s, &[0.0, 0.0], &[0.0, 0.95, 0.0]);
        assert_eq!(s.es, 1.0);
        // S1.3: recognition and contact: ES ← ES · (1 − κ_sat·dt) = 0.9
        d.update(&mut s, &[0.0, 0.0], &[0.0, 0.95, 1.0]);
        assert!((s.es - 0.9).abs() < 1e-6);
        d.update(&mut s, &[0.0, 0.0], &[0.0, 0.95, 1.0]);
        assert!((s.es - 0.81).abs() < 1e-6);
        // Departure resumes linear accumulation from the current level.
        d.update(&mut s, &[0.0, 0.0], &[0.0, 0.0, 0.0]);
        assert!((s.es - 0.83).abs() < 1e-5, "{}", s.es);
    }

    #[test]
    fn eq3_eq4_eq5_stress_anger_fear() {
        assert_eq!(autonomic_stress(0.3, 0.0, 1.0), 0.3);
        assert_eq!(autonomic_stress(0.3, -0.5, 1.0), 0.8, "aversive gut feel raises stress");
        assert_eq!(autonomic_stress(0.3, 0.5, 1.0), 0.0, "clipped at 0");
        assert_eq!(autonomic_stress(0.9, -0.5, 1.0), 1.0, "clipped at 1");
        assert_eq!(anger(0.2), 0.4);
        assert_eq!(anger(0.49), 0.98);
        assert_eq!(anger(0.5), 0.0, "anger only below 0.5");
        assert_eq!(fear(0.49), 0.0);
        assert_eq!(fear(0.5), 0.0);
        assert_eq!(fear(0.75), 0.5);
        assert_eq!(fear(1.0), 1.0);
    }

    #[test]
    fn m25i_suppressive_coupling() {
        // Reference: thirst → hunger 0.10; hunger 0.8, thirst 0.5 → 0.8 · (1 − 0.05) = 0.76.
        assert!((suppress(0.8, 0.10, 0.5) - 0.76).abs() < 1e-6);
        assert_eq!(suppress(0.8, 0.0, 1.0), 0.8);
        assert_eq!(suppress(0.8, 1.0, 1.0), 0.0);
    }

    #[test]
    fn stress_max_and_weighted_sum() {
        let d = resolve(ControlLaw::Proxy {
            intake_channel: "body.intake.food".into(),
            rise_per_s: 0.0,
            intake_per_s: 1.0,
            gustatory_delay_s: 0.0,
        });
        let drives = vec![d.clone(), d];
        let mut a = drives[0].initial_state(0.5);
        let b = drives[1].initial_state(0.1);
        a.es = 0.5;
        let states = vec![a, b];
        assert!((stress_drive_term(&drives, &states, StressCoupling::Max) - 0.4 * 0.5).abs() < 1e-6);
        assert!((stress_drive_term(&drives, &states, StressCoupling::WeightedSum) - 0.3).abs() < 1e-6);
    }

    #[test]
    fn pattern_matching() {
        assert!(matches_pattern("camera.*.blue", "camera.3.blue"));
        assert!(!matches_pattern("camera.*.blue", "camera.3.red"));
        assert!(matches_pattern("floor.green", "floor.green"));
        assert!(matches_pattern("*", "anything"));
        assert!(!matches_pattern("a*b*c", "ab"));
    }
}
