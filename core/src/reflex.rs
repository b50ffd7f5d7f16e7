//! The Reflex Algorithm (S0 M4): pre-programmed motor responses triggered by a sensory state
//! (Eq. 11) or a drive (Eq. 12) crossing a threshold, in the four types of involuntary /
//! learn-modifiable × deprivation / satiation. Anger approach and fear withdrawal are
//! learn-modifiable deprivation reflexes; so are crying (S1.7) and the hunger distress reflex
//! (S1 §5.5). Learn-modifiable reflexes yield to a learned association strong enough to have
//! overwritten them (the Motion Algorithm applies that rule).

use serde::{Deserialize, Serialize};

use crate::drive::matches_pattern;
use crate::error::SpecError;
use crate::world::{MotorAction, PerceptSpec};

/// The four reflex types of S0 M4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReflexKind {
    /// (1) Involuntary deprivation reflex (shivering, pupil dilation).
    InvoluntaryDeprivation,
    /// (2) Learn-modifiable deprivation reflex (pain withdrawal, fear, anger, crying).
    LearnModifiableDeprivation,
    /// (3) Involuntary satiation reflex (swallowing, stop-and-contact).
    InvoluntarySatiation,
    /// (4) Learn-modifiable satiation reflex (suckling).
    LearnModifiableSatiation,
}

impl ReflexKind {
    /// Whether associations may override it.
    pub fn is_learn_modifiable(self) -> bool {
        matches!(
            self,
            ReflexKind::LearnModifiableDeprivation | ReflexKind::LearnModifiableSatiation
        )
    }

    /// Whether a drive trigger fires on deprivation (D < 0) rather than satiation (D > 0).
    pub fn is_deprivation(self) -> bool {
        matches!(
            self,
            ReflexKind::InvoluntaryDeprivation | ReflexKind::LearnModifiableDeprivation
        )
    }
}

/// What fires a reflex.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "trigger", rename_all = "snake_case", deny_unknown_fields)]
pub enum Trigger {
    /// S0 Eq. 11: the largest of the matching sensory channels S_k(t) ≥ θ_k.
    Sensory {
        /// Channel name or `*` pattern.
        channels: String,
        /// θ_k.
        threshold: f32,
    },
    /// S0 Eq. 12: |D_i(t)| ≥ θ_i, in the regime of the reflex's kind.
    Drive {
        /// Drive name.
        drive: String,
        /// θ_i.
        threshold: f32,
    },
}

/// The motor response of a reflex.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "response", rename_all = "snake_case", deny_unknown_fields)]
pub enum Response {
    /// A fixed action.
    Action {
        /// The action.
        action: MotorAction,
    },
    /// The innate navigation reflex of S1 §5.4: rotational search until the stimulus is
    /// recognised (the matching channels reach `threshold`), then approach.
    SearchThenApproach {
        /// Channel name or `*` pattern of the stimulus.
        channels: String,
        /// Recognition threshold (θ_CS).
        threshold: f32,
    },
}

/// One reflex.
///
/// No `deny_unknown_fields` here: serde cannot combine it with the flattened `trigger` (no
/// spec would deserialise); [`Trigger`] rejects the keys this struct does not know.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReflexSpec {
    /// Name, for traces.
    pub name: String,
    /// Type.
    pub kind: ReflexKind,
    /// What fires it.
    #[serde(flatten)]
    pub trigger: Trigger,
    /// What it does.
    pub response: Response,
    /// Fire only while the triggering drive is the prime drive (distress calls: crying,
    /// S1.7, and the hunger distress reflex, S1 §5.5, signal the agent's most urgent need).
    #[serde(default)]
    pub only_when_prime: bool,
}

#[derive(Clone, Debug)]
enum ResolvedTrigger {
    Sensory(Vec<usize>, f32),
    Drive(usize, f32),
}

#[derive(Clone, Debug)]
enum ResolvedResponse {
    Action(MotorAction),
    SearchThenApproach(Vec<usize>, f32),
}

/// A reflex resolved against the world's channels and the agent's drives.
#[derive(Clone, Debug)]
pub(crate) struct Reflex {
    pub(crate) kind: ReflexKind,
    only_when_prime: bool,
    trigger: ResolvedTrigger,
    response: ResolvedResponse,
}

fn channels(owner: &str, key: &'static str, pattern: &str, spec: &PerceptSpec) -> Result<Vec<usize>, SpecError> {
    let found: Vec<usize> = spec
        .sensory
        .iter()
        .enumerate()
        .filter(|(_, c)| matches_pattern(pattern, &c.name))
        .map(|(i, _)| i)
        .collect();
    if found.is_empty() {
        return Err(SpecError::UnknownChannel {
            drive: owner.to_string(),
            key,
            channel: pattern.to_string(),
            kind: "sensory",
        });
    }
    Ok(found)
}

fn max_of(idx: &[usize], sensory: &[f32]) -> f32 {
    idx.iter().map(|&i| sensory[i]).fold(0.0, f32::max)
}

impl Reflex {
    pub(crate) fn resolve(r: &ReflexSpec, spec: &PerceptSpec, drive_names: &[String]) -> Result<Self, SpecError> {
        let trigger = match &r.trigger {
            Trigger::Sensory { channels: c, threshold } => {
                ResolvedTrigger::Sensory(channels(&r.name, "channels", c, spec)?, *threshold)
            }
            Trigger::Drive { drive, threshold } => {
                let i = drive_names
                    .iter()
                    .position(|n| n == drive)
                    .ok_or_else(|| SpecError::UnknownDrive {
                        owner: r.name.clone(),
                        key: "drive",
                        drive: drive.clone(),
                    })?;
                ResolvedTrigger::Drive(i, *threshold)
            }
        };
        let response = match &r.response {
            Response::Action { action } => ResolvedResponse::Action(*action),
            Response::SearchThenApproach { channels: c, threshold } => {
                ResolvedResponse::SearchThenApproach(channels(&r.name, "response.channels", c, spec)?, *threshold)
            }
        };
        Ok(Self {
            only_when_prime: r.only_when_prime,
            kind: r.kind,
            trigger,
            response,
        })
    }

    /// Eq. 11 / Eq. 12: the response if the trigger holds (`prime` is the prime drive).
    pub(crate) fn fire(&self, sensory: &[f32], drives: &[f32], prime: usize) -> Option<MotorAction> {
        let triggered = match &self.trigger {
            ResolvedTrigger::Sensory(idx, theta) => max_of(idx, sensory) >= *theta,
            ResolvedTrigger::Drive(i, _) if self.only_when_prime && *i != prime => false,
            ResolvedTrigger::Drive(i, theta) => {
                let d = drives[*i];
                let in_regime = if self.kind.is_deprivation() { d < 0.0 } else { d > 0.0 };
                in_regime && d.abs() >= *theta
            }
        };
        if !triggered {
            return None;
        }
        Some(match &self.response {
            ResolvedResponse::Action(a) => *a,
            ResolvedResponse::SearchThenApproach(idx, theta) => {
                if max_of(idx, sensory) >= *theta {
                    MotorAction::Approach
                } else {
                    MotorAction::RotationalSearch
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{ChannelSpec, Modality};

    fn spec() -> PerceptSpec {
        PerceptSpec {
            sensory: vec![
                ChannelSpec::new("camera.0.blue", "", Modality::Visual, "eyes"),
                ChannelSpec::new("camera.1.blue", "", Modality::Visual, "eyes"),
                ChannelSpec::new("floor.black", "", Modality::Tactile, "underside"),
            ],
            body: vec![],
        }
    }

    fn reflex(kind: ReflexKind, trigger: Trigger, response: Response) -> Reflex {
        let names = vec!["pain".to_string(), "bonding".to_string()];
        Reflex::resolve(
            &ReflexSpec {
                name: "r".into(),
                kind,
                trigger,
                response,
                only_when_prime: false,
            },
            &spec(),
            &names,
        )
        .unwrap()
    }

    #[test]
    fn eq11_sensory_trigger_at_threshold() {
        let r = reflex(
            ReflexKind::InvoluntaryDeprivation,
            Trigger::Sensory {
                channels: "floor.black".into(),
                threshold: 0.5,
            },
            Response::Action {
                action: MotorAction::Reverse,
            },
        );
        assert_eq!(r.fire(&[0.0, 0.0, 0.49], &[0.0, 0.0], 0), None);
        assert_eq!(r.fire(&[0.0, 0.0, 0.5], &[0.0, 0.0], 0), Some(MotorAction::Reverse));
    }

    #[test]
    fn eq12_drive_trigger_respects_regime() {
        let dep = reflex(
            ReflexKind::LearnModifiableDeprivation,
            Trigger::Drive {
                drive: "pain".into(),
                threshold: 0.5,
            },
            Response::Action {
                action: MotorAction::Withdraw,
            },
        );
        assert_eq!(dep.fire(&[0.0; 3], &[-0.6, 0.0], 0), Some(MotorAction::Withdraw));
        assert_eq!(
            dep.fire(&[0.0; 3], &[0.6, 0.0], 0),
            None,
            "satiation does not fire a deprivation reflex"
        );
        assert_eq!(dep.fire(&[0.0; 3], &[-0.4, 0.0], 0), None);
        let sat = reflex(
            ReflexKind::InvoluntarySatiation,
            Trigger::Drive {
                drive: "pain".into(),
                threshold: 0.05,
            },
            Response::Action {
                action: MotorAction::Stop,
            },
        );
        assert_eq!(sat.fire(&[0.0; 3], &[0.1, 0.0], 0), Some(MotorAction::Stop));
        assert_eq!(sat.fire(&[0.0; 3], &[-0.1, 0.0], 0), None);
    }

    #[test]
    fn innate_navigation_searches_then_approaches() {
        let r = reflex(
            ReflexKind::LearnModifiableDeprivation,
            Trigger::Drive {
                drive: "bonding".into(),
                threshold: 0.1,
            },
            Response::SearchThenApproach {
                channels: "camera.*.blue".into(),
                threshold: 0.9,
            },
        );
        assert_eq!(
            r.fire(&[0.2, 0.0, 0.0], &[0.0, -0.5], 0),
            Some(MotorAction::RotationalSearch)
        );
        assert_eq!(r.fire(&[0.2, 0.95, 0.0], &[0.0, -0.5], 0), Some(MotorAction::Approach));
        assert!(r.kind.is_learn_modifiable());
    }

    #[test]
    fn distress_reflex_fires_only_for_the_prime_drive() {
        let names = vec!["pain".to_string(), "bonding".to_string()];
        let spec_ = ReflexSpec {
            name: "cry".into(),
            kind: ReflexKind::LearnModifiableDeprivation,
            trigger: Trigger::Drive {
                drive: "bonding".into(),
                threshold: 0.2,
            },
            response: Response::Action {
                action: MotorAction::Vocalise,
            },
            only_when_prime: true,
        };
        let r = Reflex::resolve(&spec_, &spec(), &names).unwrap();
        assert_eq!(r.fire(&[0.0; 3], &[-0.8, -0.3], 0), None, "pain is prime: no crying");
        assert_eq!(r.fire(&[0.0; 3], &[-0.1, -0.3], 1), Some(MotorAction::Vocalise));
    }

    #[test]
    fn unknown_drive_is_named() {
        let err = Reflex::resolve(
            &ReflexSpec {
                name: "cry".into(),
                kind: ReflexKind::LearnModifiableDeprivation,
                trigger: Trigger::Drive {
                    drive: "bondage".into(),
                    threshold: 0.2,
                },
                response: Response::Action {
                    action: MotorAction::Vocalise,
                },
                only_when_prime: false,
            },
            &spec(),
            &["pain".to_string()],
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("bondage") && err.to_string().contains("cry"),
            "{err}"
        );
    }
}
